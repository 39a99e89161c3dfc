//! Configuration-space operations on the floating-base manifold, in `f64`:
//! q ⊕ δ (integrate) and q₁ ⊖ q₀ (difference).
//!
//! The free-flyer base follows Pinocchio: `integrate` moves on SE(3) on the
//! right (local) side, q·exp(δ), with δ = [v_local; ω_local]; `difference`
//! is its inverse, log(q₀⁻¹·q₁). Joints are Euclidean.

use super::spatial::{mul_mm, mul_mtm, mul_mtv, mul_mv, quat_to_rot, sub3, M3, V3};
use crate::model::{JointKind, Model};

fn skew(w: &V3<f64>) -> M3<f64> {
    [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]]
}

fn mat_add(a: &M3<f64>, b: &M3<f64>, s: f64) -> M3<f64> {
    let mut o = *a;
    for i in 0..3 {
        for j in 0..3 {
            o[i][j] += s * b[i][j];
        }
    }
    o
}

const EYE: M3<f64> = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// SO(3) exponential and the SE(3) left Jacobian V (so exp([v; ω]) =
/// (exp ω, V·v)).
pub fn exp_se3(v: &V3<f64>, w: &V3<f64>) -> (M3<f64>, V3<f64>) {
    let th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    let th = th2.sqrt();
    let k = skew(w);
    let k2 = mul_mm(&k, &k);
    let (a, b, c) = if th < 1e-6 {
        (1.0 - th2 / 6.0, 0.5 - th2 / 24.0, 1.0 / 6.0 - th2 / 120.0)
    } else {
        (
            libm::sin(th) / th,
            (1.0 - libm::cos(th)) / th2,
            (th - libm::sin(th)) / (th2 * th),
        )
    };
    let r = mat_add(&mat_add(&EYE, &k, a), &k2, b);
    let vm = mat_add(&mat_add(&EYE, &k, b), &k2, c);
    (r, mul_mv(&vm, v))
}

/// SO(3) logarithm.
pub fn log_so3(r: &M3<f64>) -> V3<f64> {
    let tr = r[0][0] + r[1][1] + r[2][2];
    let cos = ((tr - 1.0) / 2.0).clamp(-1.0, 1.0);
    let th = libm::acos(cos);
    let vee = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]];
    if th < 1e-6 {
        return [vee[0] / 2.0, vee[1] / 2.0, vee[2] / 2.0];
    }
    if std::f64::consts::PI - th < 1e-6 {
        // Near π: axis from the symmetric part.
        let mut k = 0;
        for i in 1..3 {
            if r[i][i] > r[k][k] {
                k = i;
            }
        }
        let mut ax = [0.0; 3];
        let d = ((r[k][k] + 1.0) / 2.0).max(0.0).sqrt();
        ax[k] = d;
        for i in 0..3 {
            if i != k {
                ax[i] = (r[i][k] + r[k][i]) / (4.0 * d);
            }
        }
        let n = (ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]).sqrt();
        let s = if ax[0] * vee[0] + ax[1] * vee[1] + ax[2] * vee[2] < 0.0 {
            -1.0
        } else {
            1.0
        };
        return [s * th * ax[0] / n, s * th * ax[1] / n, s * th * ax[2] / n];
    }
    let f = th / (2.0 * libm::sin(th));
    [f * vee[0], f * vee[1], f * vee[2]]
}

/// SE(3) logarithm: (v, ω) with exp_se3(v, ω) = (r, p).
pub fn log_se3(r: &M3<f64>, p: &V3<f64>) -> (V3<f64>, V3<f64>) {
    let w = log_so3(r);
    // Solve V·v = p by V⁻¹ = 1 − ½K + (1/θ²)(1 − (θ sinθ)/(2(1 − cosθ)))K².
    let th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    let th = th2.sqrt();
    let k = skew(&w);
    let k2 = mul_mm(&k, &k);
    let c = if th < 1e-6 {
        1.0 / 12.0 + th2 / 720.0
    } else {
        (1.0 - th * libm::sin(th) / (2.0 * (1.0 - libm::cos(th)))) / th2
    };
    let vinv = mat_add(&mat_add(&EYE, &k, -0.5), &k2, c);
    (mul_mv(&vinv, p), w)
}

/// Rotation to a unit quaternion (x, y, z, w), w ≥ 0.
pub fn rot_to_quat(r: &M3<f64>) -> [f64; 4] {
    let tr = r[0][0] + r[1][1] + r[2][2];
    let q = if tr > 0.0 {
        let s = (tr + 1.0).sqrt() * 2.0;
        [
            (r[2][1] - r[1][2]) / s,
            (r[0][2] - r[2][0]) / s,
            (r[1][0] - r[0][1]) / s,
            0.25 * s,
        ]
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt() * 2.0;
        [
            0.25 * s,
            (r[0][1] + r[1][0]) / s,
            (r[0][2] + r[2][0]) / s,
            (r[2][1] - r[1][2]) / s,
        ]
    } else if r[1][1] > r[2][2] {
        let s = (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt() * 2.0;
        [
            (r[0][1] + r[1][0]) / s,
            0.25 * s,
            (r[1][2] + r[2][1]) / s,
            (r[0][2] - r[2][0]) / s,
        ]
    } else {
        let s = (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt() * 2.0;
        [
            (r[0][2] + r[2][0]) / s,
            (r[1][2] + r[2][1]) / s,
            0.25 * s,
            (r[1][0] - r[0][1]) / s,
        ]
    };
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let sgn = if q[3] < 0.0 { -1.0 } else { 1.0 };
    [sgn * q[0] / n, sgn * q[1] / n, sgn * q[2] / n, sgn * q[3] / n]
}

/// q ⊕ δ (dim NQ ⊕ NV → NQ): base q·exp(δ_base) on SE(3), joints q + δ.
pub fn integrate(model: &Model, q: &[f64], dv: &[f64]) -> Vec<f64> {
    let mut out = q.to_vec();
    for b in &model.bodies {
        if b.mimic.is_some() {
            continue;
        }
        match b.kind {
            JointKind::FreeFlyer => {
                let (iq, iv) = (b.idx_q, b.idx_v);
                let r0 = quat_to_rot(q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]);
                let p0 = [q[iq], q[iq + 1], q[iq + 2]];
                let (dr, dp) = exp_se3(&[dv[iv], dv[iv + 1], dv[iv + 2]], &[dv[iv + 3], dv[iv + 4], dv[iv + 5]]);
                let r = mul_mm(&r0, &dr);
                let p = mul_mv(&r0, &dp);
                let qu = rot_to_quat(&r);
                out[iq] = p0[0] + p[0];
                out[iq + 1] = p0[1] + p[1];
                out[iq + 2] = p0[2] + p[2];
                out[iq + 3..iq + 7].copy_from_slice(&qu);
            }
            _ => out[b.idx_q] = q[b.idx_q] + dv[b.idx_v],
        }
    }
    out
}

/// q₁ ⊖ q₀ (dim NV): base log(q₀⁻¹·q₁) on SE(3), joints q₁ − q₀.
pub fn difference(model: &Model, q0: &[f64], q1: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; model.nv];
    for b in &model.bodies {
        if b.mimic.is_some() {
            continue;
        }
        match b.kind {
            JointKind::FreeFlyer => {
                let (iq, iv) = (b.idx_q, b.idx_v);
                let r0 = quat_to_rot(q0[iq + 3], q0[iq + 4], q0[iq + 5], q0[iq + 6]);
                let r1 = quat_to_rot(q1[iq + 3], q1[iq + 4], q1[iq + 5], q1[iq + 6]);
                let dr = mul_mtm(&r0, &r1);
                let dp = mul_mtv(
                    &r0,
                    &sub3(&[q1[iq], q1[iq + 1], q1[iq + 2]], &[q0[iq], q0[iq + 1], q0[iq + 2]]),
                );
                let (v, w) = log_se3(&dr, &dp);
                out[iv..iv + 3].copy_from_slice(&v);
                out[iv + 3..iv + 6].copy_from_slice(&w);
            }
            _ => out[b.idx_v] = q1[b.idx_q] - q0[b.idx_q],
        }
    }

    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn configuration_exp_log_roundtrip() {
        let v = [0.3, -0.2, 0.5];
        let w = [0.4, 0.9, -0.7];
        let (r, p) = exp_se3(&v, &w);
        let (v2, w2) = log_se3(&r, &p);
        for k in 0..3 {
            assert!((v[k] - v2[k]).abs() < 1e-12, "{v:?} {v2:?}");
            assert!((w[k] - w2[k]).abs() < 1e-12, "{w:?} {w2:?}");
        }
        let q = rot_to_quat(&r);
        let r2 = quat_to_rot(q[0], q[1], q[2], q[3]);
        for i in 0..3 {
            for j in 0..3 {
                assert!((r[i][j] - r2[i][j]).abs() < 1e-14);
            }
        }
    }
}
