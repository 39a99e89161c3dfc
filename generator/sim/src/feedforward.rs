//! Inverse-dynamics feed-forward of a reference trajectory with contacts:
//! the torque that realizes (q_ref, v_ref, a_ref) with the contacts held,
//!
//! M(q)·a + h(q, v) = Sᵀτ + J_cᵀ f,
//!
//! (Mason 2014 eq. (2); τ₀ of §II-B is this at v = a = 0). The base rows,
//! J_bᵀ f = (M a + h)_base, leave the internal forces free in double
//! support; as in the design's τ₀ (`control::linearize::static_feedforward`)
//! they are fixed by minimizing ‖τ‖ = ‖(M a + h)_joints − J_jᵀ f‖, here by
//! the KKT system of that constrained least-squares problem,
//!
//! [J_j J_jᵀ  J_b; J_bᵀ  0]·[f; λ] = [J_j·(M a + h)_j; (M a + h)_b].
//!
//! The reference family keeps the feet fixed, so a_ref is consistent with
//! J_c a + J̇_c v = 0 to the family's discretization.
//!
//! [`distributed_feedforward`] fixes the internal forces differently: by a
//! prescribed share of the weight per contact (the weight shift of the
//! contact switch, which must unload one foot smoothly; the minimum-‖τ‖
//! forces keep both feet loaded and put their CoPs wherever the joints
//! are cheapest). It is the contact forces closest to the prescribed ones,
//!
//! min Σ_k ‖W_k (f_k − f_k,des)‖²  s.t.  J_bᵀ f = (M a + h)_b,
//!
//! f_k,des = σ_k·(m g ẑ, 0) in the contact's axes (the CoP at the sole's
//! origin, no tangential force), W_k² = diag(1, 1, 1, 1/L², 1/L², 1/L²)/σ_k,
//! by its KKT system
//! [W² J_b; J_bᵀ 0]·[f; λ] = [W² f_des; (M a + h)_b], then
//! τ = (M a + h)_j − J_jᵀ f.

use nalgebra::{DMatrix, DVector};
use tauforge::engine::contact::{contact_jacobian, Contact};
use tauforge::engine::crba::crba;
use tauforge::engine::rnea::nonlinear_effects;
use tauforge::engine::Data;
use tauforge::model::Model;

/// τ (NU) realizing (q, v, a) with `contacts` held, minimum norm.
pub fn inverse_dynamics_feedforward(
    model: &Model,
    data: &mut Data<f64>,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    contacts: &[Contact],
) -> Result<Vec<f64>, String> {
    let nv = model.nv;
    let nu = nv - 6;
    let m = DMatrix::from_row_slice(nv, nv, crba(model, data, q));
    let h = DVector::from_column_slice(nonlinear_effects(model, data, q, v));
    let b = m * DVector::from_column_slice(a) + h;
    let (mut jf, mut drift) = (Vec::new(), Vec::new());
    contact_jacobian(model, data, q, v, contacts, &mut jf, &mut drift);
    let rows = drift.len();
    let jc = DMatrix::from_row_slice(rows, nv, &jf);
    let jb = jc.columns(0, 6).clone_owned(); // m×6
    let jj = jc.columns(6, nu).clone_owned(); // m×nu
    let bb = b.rows(0, 6).clone_owned();
    let bj = b.rows(6, nu).clone_owned();
    let n = rows + 6;
    let mut kkt = DMatrix::<f64>::zeros(n, n);
    let jjt = &jj * jj.transpose();
    kkt.view_mut((0, 0), (rows, rows)).copy_from(&jjt);
    kkt.view_mut((0, rows), (rows, 6)).copy_from(&jb);
    kkt.view_mut((rows, 0), (6, rows)).copy_from(&jb.transpose());
    let mut rhs = DVector::<f64>::zeros(n);
    rhs.rows_mut(0, rows).copy_from(&(&jj * &bj));
    rhs.rows_mut(rows, 6).copy_from(&bb);
    let x = kkt
        .lu()
        .solve(&rhs)
        .ok_or("feed-forward: singular KKT system (contacts cannot carry the base)")?;
    let f = x.rows(0, rows).clone_owned();
    let tau = bj - jj.transpose() * f;
    if tau.iter().all(|t| t.is_finite()) {
        Ok(tau.iter().copied().collect())
    } else {
        Err("feed-forward: non-finite torque".into())
    }
}

/// Weight on a contact moment relative to a force in the distributed
/// problem: 1/L² with L = 0.1 m, so a moment moving the CoP by L costs as
/// much as the whole normal force (the solution prefers changing the
/// tangential forces and the split over moving the CoPs off the sole origins).
const MOMENT_WEIGHT2: f64 = 100.0;

/// τ (NU) realizing (q, v, a) with `contacts` held and contact k carrying
/// about `share[k]` of the weight, CoP at its origin (module doc).
pub fn distributed_feedforward(
    model: &Model,
    data: &mut Data<f64>,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    contacts: &[Contact],
    share: &[f64],
) -> Result<Vec<f64>, String> {
    if share.len() != contacts.len() {
        return Err(format!(
            "feed-forward: {} shares for {} contacts",
            share.len(),
            contacts.len()
        ));
    }
    let nv = model.nv;
    let nu = nv - 6;
    let m = DMatrix::from_row_slice(nv, nv, crba(model, data, q));
    let h = DVector::from_column_slice(nonlinear_effects(model, data, q, v));
    let b = m * DVector::from_column_slice(a) + h;
    let _ = tauforge::engine::com::center_of_mass(model, data, q);
    let mg = data.mass * model.gravity[2].abs();
    let (mut jf, mut drift) = (Vec::new(), Vec::new());
    contact_jacobian(model, data, q, v, contacts, &mut jf, &mut drift);
    let rows = drift.len();
    let jc = DMatrix::from_row_slice(rows, nv, &jf);
    let jb = jc.columns(0, 6).clone_owned();
    let jj = jc.columns(6, nu).clone_owned();
    let frames: Vec<usize> = contacts.iter().map(|c| c.frame()).collect();
    let pl = super::reference::placements(model, q, &frames);
    let (mut w2, mut fdes) = (DVector::<f64>::zeros(rows), DVector::<f64>::zeros(rows));
    let mut r = 0;
    for (k, c) in contacts.iter().enumerate() {
        let rot = pl[k].1.rot;
        let up = match c {
            // Local axes: Rᵀ ẑ is R's third row.
            Contact::Flat6D { .. } => [rot[2][0], rot[2][1], rot[2][2]],
            Contact::Point3D { .. } => [0.0, 0.0, 1.0],
        };
        // A contact's deviation costs more the less it is meant to carry
        // (1/share): the unloading foot's wrench goes to zero with its
        // share, continuously into the single-contact solution.
        let wk = 1.0 / share[k].max(1e-3);
        for i in 0..3 {
            fdes[r + i] = share[k] * mg * up[i];
            w2[r + i] = wk;
        }
        for i in 3..c.dim() {
            w2[r + i] = wk * MOMENT_WEIGHT2;
        }
        r += c.dim();
    }
    let n = rows + 6;
    let mut kkt = DMatrix::<f64>::zeros(n, n);
    kkt.view_mut((0, 0), (rows, rows))
        .copy_from(&DMatrix::from_diagonal(&w2));
    kkt.view_mut((0, rows), (rows, 6)).copy_from(&jb);
    kkt.view_mut((rows, 0), (6, rows)).copy_from(&jb.transpose());
    let mut rhs = DVector::<f64>::zeros(n);
    rhs.rows_mut(0, rows).copy_from(&w2.component_mul(&fdes));
    rhs.rows_mut(rows, 6).copy_from(&b.rows(0, 6));
    let x = kkt
        .lu()
        .solve(&rhs)
        .ok_or("feed-forward: singular KKT system (contacts cannot carry the base)")?;
    let f = x.rows(0, rows).clone_owned();
    let tau = b.rows(6, nu) - jj.transpose() * f;
    if tau.iter().all(|t| t.is_finite()) {
        Ok(tau.iter().copied().collect())
    } else {
        Err("feed-forward: non-finite torque".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::tests::setup;
    use tauforge::control::linearize::static_feedforward;

    /// At rest it is the design's τ₀ (the same minimum-norm problem); with
    /// an acceleration the equation of motion holds with some contact force.
    #[test]
    fn feedforward_is_the_static_tau0_at_rest_and_solves_the_dynamics() {
        let (model, c) = setup();
        let mut data = Data::<f64>::new(model);
        for e in &c.schedule.entries {
            let contacts = &c.schedule.set_contacts[e.set];
            let z = vec![0.0; model.nv];
            let t = inverse_dynamics_feedforward(model, &mut data, &e.q0, &z, &z, contacts).unwrap();
            let s = static_feedforward(model, &mut data, &e.q0, contacts).unwrap();
            let err = t
                .iter()
                .zip(s.tau.iter())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f64, f64::max);
            assert!(err < 1e-6 * (1.0 + s.tau.amax()), "pose {}: {err:e}", e.pose);
            assert_eq!(e.tau0.len(), t.len());
            let err0 = t.iter().zip(&e.tau0).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max);
            assert!(
                err0 < 1e-6 * (1.0 + s.tau.amax()),
                "pose {}: vs table τ₀ {err0:e}",
                e.pose
            );
        }
        // Dynamic: base rows balanced by some f, joint rows by τ.
        let e = &c.schedule.entries[1];
        let contacts = &c.schedule.set_contacts[e.set];
        let v: Vec<f64> = (0..model.nv).map(|i| 0.1 * (i as f64).cos()).collect();
        let a: Vec<f64> = (0..model.nv).map(|i| 0.5 * (i as f64 * 0.7).sin()).collect();
        let t = inverse_dynamics_feedforward(model, &mut data, &e.q0, &v, &a, contacts).unwrap();
        let t0 = inverse_dynamics_feedforward(
            model,
            &mut data,
            &e.q0,
            &vec![0.0; model.nv],
            &vec![0.0; model.nv],
            contacts,
        )
        .unwrap();
        let d = t.iter().zip(&t0).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max);
        assert!(d > 1e-3, "the dynamics changed nothing");
    }

    /// The distributed split: with the CoM above one sole's origin and the
    /// whole weight on it, it is that sole's own (unique) inverse dynamics,
    /// the other foot unloaded; an even split at the double pose differs
    /// from it.
    #[test]
    fn feedforward_distributed_unloads_the_other_foot() {
        use crate::contact_switch::{single_support_config, single_support_pose};
        let path = format!("{}/../../examples/humanoid38.toml", env!("CARGO_MANIFEST_DIR"));
        let cfg = tauforge::config::Config::from_toml_file(std::path::Path::new(&path)).unwrap();
        let model = cfg.load_model().unwrap();
        let c = cfg.design_controller(&model).unwrap().unwrap();
        let c2 = single_support_config(&cfg, &model, &c)
            .unwrap()
            .map(|g| g.design_controller(&model).unwrap().unwrap())
            .unwrap_or(c);
        let e = &c2.schedule.entries[0];
        let both = &c2.schedule.set_contacts[e.set];
        let q1 = single_support_pose(&model, &c2).unwrap();
        let mut data = Data::<f64>::new(&model);
        let z = vec![0.0; model.nv];
        let d = distributed_feedforward(&model, &mut data, &q1, &z, &z, both, &[1.0, 0.0]).unwrap();
        let one = inverse_dynamics_feedforward(&model, &mut data, &q1, &z, &z, &both[..1]).unwrap();
        let err = d.iter().zip(&one).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max);
        let big = one.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        assert!(err < 1e-3 * big, "{err:e} of {big}");
        let even = distributed_feedforward(&model, &mut data, &q1, &z, &z, both, &[0.5, 0.5]).unwrap();
        let diff = even.iter().zip(&one).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max);
        assert!(diff > 1.0, "the split changed nothing: {diff}");
        assert!(distributed_feedforward(&model, &mut data, &q1, &z, &z, both, &[1.0]).is_err());
    }
}
