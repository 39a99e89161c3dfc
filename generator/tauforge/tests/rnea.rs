//! RNEA against the other algorithms: τ = M·a + nle, gravity, external
//! forces, and the power balance d/dt(½vᵀMv) = vᵀ(τ − g).

mod common;
use common::*;
use tauforge::engine::configuration::integrate;
use tauforge::engine::crba::crba;
use tauforge::engine::jacobian::{frame_jacobian, ReferenceFrame};
use tauforge::engine::rnea::{generalized_gravity, nonlinear_effects, rnea, rnea_with_fext};
use tauforge::engine::spatial::Force;
use tauforge::engine::Data;
use tauforge::model::FrameKind;

#[test]
fn rnea_equals_mass_matrix_times_a_plus_nle() {
    for (name, model) in robots() {
        let mut data = Data::<f64>::new(&model);
        let mut r = rng(1);
        for _ in 0..20 {
            let q = random_q(&model, &mut r);
            let v = random_vec(model.nv, 2.0, &mut r);
            let a = random_vec(model.nv, 2.0, &mut r);
            let tau = rnea(&model, &mut data, &q, &v, &a).to_vec();
            let nle = nonlinear_effects(&model, &mut data, &q, &v).to_vec();
            let m = crba(&model, &mut data, &q).to_vec();
            let nv = model.nv;
            let ma: Vec<f64> = (0..nv)
                .map(|i| (0..nv).map(|j| m[i * nv + j] * a[j]).sum::<f64>() + nle[i])
                .collect();
            let e = rel_err(&tau, &ma);
            assert!(e < 1e-11, "{name}: rnea vs M a + nle: {e:e}");
        }
    }
}

#[test]
fn rnea_gravity_is_rnea_at_rest() {
    let model = humanoid();
    let mut data = Data::<f64>::new(&model);
    let mut r = rng(2);
    let q = random_q(&model, &mut r);
    let g = generalized_gravity(&model, &mut data, &q).to_vec();
    let z = vec![0.0; model.nv];
    let tau = rnea(&model, &mut data, &q, &z, &z).to_vec();
    assert_eq!(g, tau);
    // The base wrench of a floating robot at rest carries its whole weight.
    let mass = model.total_mass();
    let f = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    assert!((f - mass * 9.81).abs() < 1e-9 * mass, "{f} vs {}", mass * 9.81);
}

#[test]
fn rnea_external_forces_enter_through_the_body_jacobian() {
    let model = humanoid();
    let mut data = Data::<f64>::new(&model);
    let mut r = rng(3);
    let nv = model.nv;
    let q = random_q(&model, &mut r);
    let v = random_vec(nv, 1.0, &mut r);
    let a = random_vec(nv, 1.0, &mut r);
    let mut fext = vec![Force::zero(); model.nbodies()];
    let mut expect = rnea(&model, &mut data, &q, &v, &a).to_vec();
    let mut jac = vec![0.0; 6 * nv];
    for (b, fx) in fext.iter_mut().enumerate().step_by(5) {
        let f = random_vec(6, 10.0, &mut r);
        *fx = Force {
            lin: [f[0], f[1], f[2]],
            ang: [f[3], f[4], f[5]],
        };
        // The body's own link frame has identity placement: its LOCAL
        // Jacobian maps v to the body's local twist.
        let frame = model
            .frames
            .iter()
            .position(|fr| fr.kind == FrameKind::Link && fr.body == Some(b) && fr.name == model.bodies[b].link_name)
            .expect("body link frame");
        frame_jacobian(&model, &mut data, &q, frame, ReferenceFrame::Local, &mut jac);
        for (k, e) in expect.iter_mut().enumerate() {
            for row in 0..6 {
                *e -= jac[row * nv + k] * f[row];
            }
        }
    }
    let tau = rnea_with_fext(&model, &mut data, &q, &v, &a, &fext).to_vec();
    let e = rel_err(&tau, &expect);
    assert!(e < 1e-11, "rnea with fext: {e:e}");
}

/// ½ vᵀ M(q) v.
fn kinetic_energy(model: &tauforge::model::Model, data: &mut Data<f64>, q: &[f64], v: &[f64]) -> f64 {
    let nv = model.nv;
    let m = crba(model, data, q);
    let mut e = 0.0;
    for i in 0..nv {
        for j in 0..nv {
            e += 0.5 * v[i] * m[i * nv + j] * v[j];
        }
    }
    e
}

#[test]
fn rnea_power_balance_without_contact() {
    // Along q(t) = q ⊕ (t v + ½ t² a), whose velocity and acceleration at
    // t = 0 are v and a, d/dt(½ vᵀMv) = vᵀ(τ − g) with τ = rnea(q, v, a).
    for (name, model) in robots() {
        let mut data = Data::<f64>::new(&model);
        let mut r = rng(4);
        let nv = model.nv;
        for _ in 0..5 {
            let q = random_q(&model, &mut r);
            let v = random_vec(nv, 1.0, &mut r);
            let a = random_vec(nv, 1.0, &mut r);
            let tau = rnea(&model, &mut data, &q, &v, &a).to_vec();
            let g = generalized_gravity(&model, &mut data, &q).to_vec();
            let power: f64 = (0..nv).map(|k| v[k] * (tau[k] - g[k])).sum();
            let h = 1e-4;
            let at = |t: f64, data: &mut Data<f64>| {
                let d: Vec<f64> = (0..nv).map(|k| t * v[k] + 0.5 * t * t * a[k]).collect();
                let qt = integrate(&model, &q, &d);
                let vt: Vec<f64> = (0..nv).map(|k| v[k] + t * a[k]).collect();
                kinetic_energy(&model, data, &qt, &vt)
            };
            let dke = (at(h, &mut data) - at(-h, &mut data)) / (2.0 * h);
            let scale = power.abs().max(1.0);
            assert!(
                (dke - power).abs() < 1e-5 * scale,
                "{name}: dKE/dt {dke} vs vᵀ(τ−g) {power}"
            );
        }
    }
}
