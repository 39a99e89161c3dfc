//! Mason 2014 eq. (5)–(7): Φ annihilates the contact Jacobian, and the
//! constrained accelerations satisfy J_c θ̈ + J̇_c θ̇ = 0 (which fixes the
//! sign the printed eq. (7) has wrong). Also checks the contact drift
//! against finite differences of J_c·v.

mod common;
use common::*;
use nalgebra::DVector;
use tauforge::engine::configuration::integrate;
use tauforge::engine::constrained::constrained_dynamics;
use tauforge::engine::contact::{contact_jacobian, Contact};
use tauforge::engine::Data;

fn contacts(model: &tauforge::model::Model, points: bool) -> Vec<Contact> {
    if points {
        // Four point contacts per sole: redundant with each other.
        [
            "l_sole_fl",
            "l_sole_fr",
            "l_sole_rl",
            "l_sole_rr",
            "r_sole_fl",
            "r_sole_fr",
            "r_sole_rl",
            "r_sole_rr",
        ]
        .iter()
        .map(|n| Contact::Point3D {
            frame: model.frame_id(n).expect("corner frame"),
        })
        .collect()
    } else {
        ["l_sole", "r_sole"]
            .iter()
            .map(|n| Contact::Flat6D {
                frame: model.frame_id(n).expect("sole"),
            })
            .collect()
    }
}

#[test]
fn constrained_phi_annihilates_the_contact_jacobian() {
    let model = humanoid();
    let mut data = Data::<f64>::new(&model);
    let mut r = rng(50);
    for points in [false, true] {
        let c = contacts(&model, points);
        let q = random_q(&model, &mut r);
        // A velocity the contacts allow (J_c v = 0): with redundant point
        // contacts, the drift of an inconsistent v (relative motion of
        // points on one rigid sole) is outside the range of J_c.
        let v0 = DVector::from_vec(random_vec(model.nv, 1.0, &mut r));
        let (mut jc, mut drift) = (Vec::new(), Vec::new());
        contact_jacobian(&model, &mut data, &q, v0.as_slice(), &c, &mut jc, &mut drift);
        let j = nalgebra::DMatrix::from_row_slice(drift.len(), model.nv, &jc);
        let jpinv = j.clone().pseudo_inverse(1e-12).expect("pinv");
        let v = (&v0 - &jpinv * (&j * &v0)).as_slice().to_vec();
        let cd = constrained_dynamics(&model, &mut data, &q, &v, &c).expect("constrained dynamics");
        assert!((&cd.jc * DVector::from_column_slice(&v)).amax() < 1e-12);
        let pj = &cd.phi_mat * cd.jc.transpose();
        let jp = &cd.jc * &cd.phi_mat;
        let scale = cd.phi_mat.amax() * cd.jc.amax();
        assert!(pj.amax() < 1e-9 * scale, "points={points}: |Φ Jᵀ| = {:e}", pj.amax());
        assert!(jp.amax() < 1e-9 * scale, "points={points}: |J Φ| = {:e}", jp.amax());
        // Two soles: 12 independent rows, as 6-D contacts or as 4 corner points each.
        let expect_rank = 12;
        assert_eq!(cd.rank, expect_rank, "points={points}");
        // Any torque: J θ̈ + J̇ θ̇ = 0.
        let tau = random_vec(model.nv - 6, 50.0, &mut r);
        let qdd = cd.forward(&tau);
        let res = &cd.jc * &qdd + &cd.drift;
        assert!(
            res.amax() < 1e-8 * (1.0 + cd.drift.amax()),
            "points={points}: J θ̈ + J̇ θ̇ = {:e}",
            res.amax()
        );
    }
}

#[test]
fn contact_drift_is_the_derivative_of_jc_v() {
    let model = humanoid();
    let mut data = Data::<f64>::new(&model);
    let mut r = rng(51);
    let nv = model.nv;
    for points in [false, true] {
        let c = contacts(&model, points);
        let q = random_q(&model, &mut r);
        let v = random_vec(nv, 1.0, &mut r);
        let (mut jc, mut drift) = (Vec::new(), Vec::new());
        contact_jacobian(&model, &mut data, &q, &v, &c, &mut jc, &mut drift);
        // d/dt (J_c(q(t)) v) along q(t) = q ⊕ t v with a = 0.
        let h = 1e-6;
        let jv_at = |t: f64, data: &mut Data<f64>| {
            let qt = integrate(&model, &q, &v.iter().map(|x| x * t).collect::<Vec<_>>());
            let (mut j, mut d) = (Vec::new(), Vec::new());
            contact_jacobian(&model, data, &qt, &v, &c, &mut j, &mut d);
            let m = d.len();
            (0..m)
                .map(|row| (0..nv).map(|k| j[row * nv + k] * v[k]).sum::<f64>())
                .collect::<Vec<f64>>()
        };
        let p = jv_at(h, &mut data);
        let m = jv_at(-h, &mut data);
        let fd: Vec<f64> = p.iter().zip(&m).map(|(a, b)| (a - b) / (2.0 * h)).collect();
        let e = rel_err(&drift, &fd);
        assert!(e < 1e-6, "points={points}: drift vs finite difference: {e:e}");
    }
}
