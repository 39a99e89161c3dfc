//! The engine's state (Pinocchio's convention) and MuJoCo's, for the MJCF
//! of [`super::write`] (same joint order). Only the floating base differs:
//!
//! | | engine (Pinocchio) | MuJoCo free joint |
//! |---|---|---|
//! | position | q = [p, (x, y, z, w)] | qpos = [p, (w, x, y, z)] |
//! | linear velocity | v_lin = Rᵀ·ṗ (base frame) | qvel_lin = ṗ (world frame) |
//! | angular velocity | ω (base frame) | ω (base frame) |
//!
//! with R the base rotation and p the base origin. So qvel = T(q)·v with
//! T = blockdiag(R, 1₃, 1), and, differentiating ṗ = R·v_lin,
//! qacc = T·v̇ + Ṫ·v, Ṫ·v = [R·(ω × v_lin); 0; 0].
//!
//! Equal kinetic energy and power give the engine's M and generalized
//! forces from MuJoCo's: M = Tᵀ·M_mj·T, and from
//! Tᵀ(M_mj·qacc + h_mj) = M·v̇ + Tᵀ(M_mj·Ṫ·v + h_mj) the bias
//! h = RNEA(q, v, 0) = Tᵀ·(h_mj + M_mj·Ṫ·v).

use tauforge::engine::spatial::quat_to_rot;
use tauforge::model::{JointKind, Model};

/// The base rotation R of the free-flyer body `b` at q.
fn base_rot(q: &[f64], iq: usize) -> [[f64; 3]; 3] {
    quat_to_rot(q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6])
}

fn free_bodies(model: &Model) -> impl Iterator<Item = (usize, usize)> + '_ {
    model
        .bodies
        .iter()
        .filter(|b| b.kind == JointKind::FreeFlyer)
        .map(|b| (b.idx_q, b.idx_v))
}

/// MuJoCo's qpos of the engine's q.
pub fn qpos_from_q(model: &Model, q: &[f64]) -> Vec<f64> {
    let mut out = q.to_vec();
    for (iq, _) in free_bodies(model) {
        out[iq + 3] = q[iq + 6];
        out[iq + 4] = q[iq + 3];
        out[iq + 5] = q[iq + 4];
        out[iq + 6] = q[iq + 5];
    }
    out
}

/// The engine's q of MuJoCo's qpos (the quaternion normalized).
pub fn q_from_qpos(model: &Model, qpos: &[f64]) -> Vec<f64> {
    let mut out = qpos.to_vec();
    for (iq, _) in free_bodies(model) {
        let (w, x, y, z) = (qpos[iq + 3], qpos[iq + 4], qpos[iq + 5], qpos[iq + 6]);
        let n = (w * w + x * x + y * y + z * z).sqrt();
        out[iq + 3] = x / n;
        out[iq + 4] = y / n;
        out[iq + 5] = z / n;
        out[iq + 6] = w / n;
    }
    out
}

/// MuJoCo's qvel of the engine's (q, v): qvel = T(q)·v.
pub fn qvel_from_v(model: &Model, q: &[f64], v: &[f64]) -> Vec<f64> {
    let mut out = v.to_vec();
    for (iq, iv) in free_bodies(model) {
        let r = base_rot(q, iq);
        for i in 0..3 {
            out[iv + i] = r[i][0] * v[iv] + r[i][1] * v[iv + 1] + r[i][2] * v[iv + 2];
        }
    }
    out
}

/// The engine's v of MuJoCo's qvel at q: v = T(q)⁻¹·qvel (R⁻¹ = Rᵀ).
pub fn v_from_qvel(model: &Model, q: &[f64], qvel: &[f64]) -> Vec<f64> {
    let mut out = qvel.to_vec();
    for (iq, iv) in free_bodies(model) {
        let r = base_rot(q, iq);
        for i in 0..3 {
            out[iv + i] = r[0][i] * qvel[iv] + r[1][i] * qvel[iv + 1] + r[2][i] * qvel[iv + 2];
        }
    }
    out
}

/// yᵀ = xᵀ·T(q) for a row vector x (NV): applies Tᵀ to a column vector.
fn apply_t_transpose(model: &Model, q: &[f64], x: &mut [f64]) {
    for (iq, iv) in free_bodies(model) {
        let r = base_rot(q, iq);
        let f = [x[iv], x[iv + 1], x[iv + 2]];
        for i in 0..3 {
            x[iv + i] = r[0][i] * f[0] + r[1][i] * f[1] + r[2][i] * f[2];
        }
    }
}

/// The engine's mass matrix M = Tᵀ·M_mj·T from MuJoCo's dense one
/// (`mj_fullM`, row-major NV×NV), row-major.
pub fn mass_matrix_from_mj(model: &Model, q: &[f64], m_mj: &[f64]) -> Vec<f64> {
    let nv = model.nv;
    let mut m = m_mj.to_vec();
    // Columns: M_mj·T (T acts on the column index), then rows: Tᵀ·(…).
    for r in 0..nv {
        // Row r of M_mj·T is (Tᵀ·row r of M_mj ᵀ)ᵀ.
        apply_t_transpose(model, q, &mut m[r * nv..(r + 1) * nv]);
    }
    for c in 0..nv {
        let mut col: Vec<f64> = (0..nv).map(|r| m[r * nv + c]).collect();
        apply_t_transpose(model, q, &mut col);
        for r in 0..nv {
            m[r * nv + c] = col[r];
        }
    }
    m
}

/// The engine's bias h = RNEA(q, v, 0) = Tᵀ·(h_mj + M_mj·Ṫ·v) from
/// MuJoCo's `qfrc_bias` and dense M at the same state.
pub fn bias_from_mj(model: &Model, q: &[f64], v: &[f64], m_mj: &[f64], bias_mj: &[f64]) -> Vec<f64> {
    let nv = model.nv;
    let mut tdot_v = vec![0.0; nv];
    for (iq, iv) in free_bodies(model) {
        let r = base_rot(q, iq);
        let (l, w) = ([v[iv], v[iv + 1], v[iv + 2]], [v[iv + 3], v[iv + 4], v[iv + 5]]);
        let c = [
            w[1] * l[2] - w[2] * l[1],
            w[2] * l[0] - w[0] * l[2],
            w[0] * l[1] - w[1] * l[0],
        ];
        for i in 0..3 {
            tdot_v[iv + i] = r[i][0] * c[0] + r[i][1] * c[1] + r[i][2] * c[2];
        }
    }
    let mut h: Vec<f64> = (0..nv)
        .map(|r| bias_mj[r] + (0..nv).map(|c| m_mj[r * nv + c] * tdot_v[c]).sum::<f64>())
        .collect();
    apply_t_transpose(model, q, &mut h);
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use tauforge::model::urdf::{load, LoadOptions};

    fn humanoid() -> Model {
        let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        load(p, &LoadOptions::default()).expect("humanoid38 loads")
    }

    #[test]
    fn state_maps_round_trip_and_rotate_the_linear_velocity() {
        let model = humanoid();
        let mut q = model.neutral();
        // A base rotated 90° about z: (x, y, z, w) = (0, 0, sin 45°, cos 45°).
        let s = std::f64::consts::FRAC_1_SQRT_2;
        q[5] = s;
        q[6] = s;
        let mut v = vec![0.0; model.nv];
        v[0] = 1.0; // forward in the base frame = +y in the world
        let qvel = qvel_from_v(&model, &q, &v);
        assert!(
            (qvel[0]).abs() < 1e-15 && (qvel[1] - 1.0).abs() < 1e-15,
            "{:?}",
            &qvel[..3]
        );
        let back = v_from_qvel(&model, &q, &qvel);
        assert!(back.iter().zip(&v).all(|(a, b)| (a - b).abs() < 1e-15));
        let qpos = qpos_from_q(&model, &q);
        assert_eq!(qpos[3..7], [s, 0.0, 0.0, s]);
        assert_eq!(q_from_qpos(&model, &qpos)[3..7], q[3..7]);
    }
}
