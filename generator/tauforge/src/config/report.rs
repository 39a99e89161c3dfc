//! `controller.json`: the designed gain schedule for humans and other tools
//! (the SciPy / Pinocchio check in `tests/oracle/controller.py` reads it).
//!
//! Per entry: the minimal realization `A`, `B`, `Q`, `R`, `K` (the Riccati
//! check is made there, because the full-coordinate system has
//! uncontrollable constrained modes at zero), `basis` (rank × 2NV, the map
//! `x_r = basis·x` from full states to the realization), `K_full`
//! (NU × 2NV), `tau0`, `q0`, the unprojected `phi0` (Φ₀, eq. (5)) and
//! `B_full` (eq. (12)), and diagnostics. Matrices are arrays of rows.
//! Numbers are printed so that they parse back to the same `f64`.
//! The content is deterministic (no times, no paths but the URDF's as
//! given).

use super::tables::ControllerSpec;
use crate::control::resolved::ResolvedController;
use crate::control::schedule::GainSchedule;
use crate::engine::contact::Contact;
use crate::model::{JointKind, Model};
use nalgebra::DMatrix;
use serde_json::{json, Value};

fn mat(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| Value::Array((0..m.ncols()).map(|j| json!(m[(i, j)])).collect()))
            .collect(),
    )
}

/// The conventions, spelled out in the file.
pub fn conventions() -> Value {
    json!({
        "q": "[x y z qx qy qz qw, joints]: base position and unit quaternion (scalar last) in the world, then joints in depth-first order, siblings by joint name (Pinocchio's)",
        "v": "[v_local, omega_local, joint rates]: base twist in the base frame, then joint rates",
        "x": "[q ⊖ q0; v] (dim 2NV); v0 = 0 at a static pose",
        "difference": "q ⊖ q0: base [R0ᵀ(p − p0); log(R0ᵀ R)], joints q − q0 (tauforge_runtime::control::difference)",
        "law": "tau = tau0 − K_full·x (actuated joints, v order after the base); saturated at the effort limits",
        "realization": "x_r = basis·x; A, B, Q, R, K are the minimal realization's; K_full = K·basis",
        "contacts": "flat: 6 rows [linear; angular] in the sole frame (LOCAL); point: 3 rows world-aligned (LOCAL_WORLD_ALIGNED)",
        "interpolation": "between the two entries of the same set bracketing the clamped schedule value, linearly on their torques",
    })
}

/// Builds `controller.json`'s content.
pub fn controller_json(
    model: &Model,
    rc: &ResolvedController,
    spec: Option<&ControllerSpec>,
    s: &GainSchedule,
    urdf: &str,
) -> Value {
    controller_json_with_reduced(model, rc, spec, s, &[], urdf)
}

/// [`controller_json`] with the reduced controllers (`reduced`: per
/// controller Ū, M̂, Ĝ, K̂, T, the singular values of Φ₀, the kinetic-energy
/// share, the Ĝ fit residual and ρ of the full robot under it).
pub fn controller_json_with_reduced(
    model: &Model,
    rc: &ResolvedController,
    spec: Option<&ControllerSpec>,
    s: &GainSchedule,
    reduced: &[crate::reduce::design::ReducedDesign],
    urdf: &str,
) -> Value {
    let reduced: Vec<Value> = reduced
        .iter()
        .map(|d| {
            let c = &d.controller;
            let r = &c.reduction;
            json!({
                "name": d.name,
                "pose": d.pose,
                "k": r.k,
                "sigma": r.sigma,
                "rank": r.rank,
                "kinetic_energy_share": r.ke_share,
                "U_bar": mat(&r.u_bar),
                "M_hat": mat(&r.m_hat),
                "G_hat": mat(&c.stiffness.g_hat),
                "G_hat_fit_residual_rel": c.stiffness.residual_rel,
                "G_hat_fit_poses": c.stiffness.poses,
                "G_hat_settled_after": c.stiffness.settled_after,
                "K_hat": mat(&c.k_hat),
                "T": mat(&c.torque_map.t),
                "K_full": mat(&c.k_full),
                "full_spectral_radius": d.full_spectral_radius,
                "riccati_residual_rel": c.riccati_residual,
            })
        })
        .collect();
    let mut v = controller_json_base(model, rc, spec, s, urdf);
    if let Some(o) = v.as_object_mut() {
        o.insert("reduced".into(), Value::Array(reduced));
    }
    v
}

fn controller_json_base(
    model: &Model,
    rc: &ResolvedController,
    spec: Option<&ControllerSpec>,
    s: &GainSchedule,
    urdf: &str,
) -> Value {
    let joints: Vec<&str> = model
        .bodies
        .iter()
        .filter(|b| b.kind != JointKind::FreeFlyer && b.mimic.is_none())
        .map(|b| b.joint_name.as_str())
        .collect();
    let contacts: Vec<Value> = rc
        .contacts
        .iter()
        .map(|c| {
            let (kind, frame) = match c.contact {
                Contact::Flat6D { frame } => ("flat", frame),
                Contact::Point3D { frame } => ("point", frame),
            };
            json!({"name": c.name, "frame": model.frames[frame].name, "kind": kind, "corners": c.corners})
        })
        .collect();
    let sets: Vec<Value> = rc
        .sets
        .iter()
        .map(
            |(n, c)| json!({"name": n, "contacts": c.iter().map(|&k| rc.contacts[k].name.clone()).collect::<Vec<_>>()}),
        )
        .collect();
    let entries: Vec<Value> = s
        .entries
        .iter()
        .map(|e| {
            let d = &e.design;
            let v = &d.realization.basis;
            let q_r = v.transpose() * &d.q_cost * v;
            let q_r = (&q_r + q_r.transpose()) * 0.5;
            let mut entry = json!({
                "pose": e.pose,
                "set": s.sets[e.set],
                "schedule": e.schedule,
                "q0": e.q0,
                "tau0": e.tau0,
                "contact_force": d.feedforward.force.iter().copied().collect::<Vec<f64>>(),
                "ik_corrections": e.nominal.corrections.iter().map(|c| json!({"joint": c.name, "q_index": c.q_index, "delta": c.delta, "within_limits": c.within_limits})).collect::<Vec<_>>(),
                "cop": d.cop.iter().map(|c| json!({"frame": model.frames[c.frame].name, "fz": c.fz, "cop": c.cop, "margin": c.margin, "inside": c.inside, "unilateral": c.unilateral})).collect::<Vec<_>>(),
                "A": mat(&d.realization.a_r),
                "B": mat(&d.realization.b_r),
                "Q": mat(&q_r),
                "R": mat(&d.r_cost),
                "K": mat(&d.k_reduced),
                "basis": mat(&v.transpose()),
                "K_full": mat(&e.k),
                "phi0": mat(&d.linearization.phi0),
                "B_full": mat(&d.linearization.b),
                "diagnostics": {
                    "rank": d.realization.rank,
                    "riccati_residual_rel": d.riccati_residual,
                    "closed_loop_max_real": d.closed_loop_max_real,
                    "fastest_pole": d.fastest_pole,
                    "sampled_spectral_radius": d.sampled_spectral_radius,
                    "cond_A_unprojected": d.cond_a_unprojected.0,
                    "cond_A_unprojected_nonzero": d.cond_a_unprojected.1,
                    "cond_A_projected": d.cond_a_projected.0,
                    "cond_A_projected_nonzero": d.cond_a_projected.1,
                    "cond_A_realization": d.cond_a_reduced,
                    "feedforward_residual": d.feedforward.residual,
                    "lambda_max_abs": d.linearization.lambda.amax(),
                    "epsilon": d.linearization.epsilon,
                },
            });
            // The cross term of a contact-wrench cost (on the realization,
            // like Q): K = R⁻¹(BᵀX + Nᵀ). Absent without one.
            if let Some(w) = &d.wrench {
                entry["N"] = mat(&(v.transpose() * &w.n));
            }
            entry
        })
        .collect();
    json!({
        "generator": format!("tauforge {}", env!("CARGO_PKG_VERSION")),
        "robot": model.name,
        "urdf": urdf,
        "nq": model.nq,
        "nv": model.nv,
        "nu": model.nv - 6,
        "joint_names": joints,
        "effort_limit": s.effort_limit,
        "conventions": conventions(),
        "controller": spec,
        "dt": rc.options.dt,
        "contacts": contacts,
        "sets": sets,
        "entries": entries,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::schedule::tests::humanoid38_standing;

    #[test]
    fn report_round_trips_the_gains() {
        let (m, rc, s) = humanoid38_standing();
        let text = serde_json::to_string(&controller_json(&m, &rc, None, &s, "humanoid38.urdf")).unwrap();
        let back: Value = serde_json::from_str(&text).unwrap();
        let e = &back["entries"][0];
        let k = &s.entries[0].k;
        assert_eq!(e["K_full"].as_array().unwrap().len(), k.nrows());
        for i in 0..k.nrows() {
            for j in 0..k.ncols() {
                assert_eq!(e["K_full"][i][j].as_f64().unwrap().to_bits(), k[(i, j)].to_bits());
            }
        }
        // K_full = K · basis.
        let kr = &s.entries[0].design.k_reduced;
        let v = &s.entries[0].design.realization.basis;
        assert!((kr * v.transpose() - k).amax() <= 1e-12 * k.amax());
        assert_eq!(back["joint_names"].as_array().unwrap().len(), m.nv - 6);
        // Deterministic.
        let again = serde_json::to_string(&controller_json(&m, &rc, None, &s, "humanoid38.urdf")).unwrap();
        assert_eq!(text, again);
    }
}
