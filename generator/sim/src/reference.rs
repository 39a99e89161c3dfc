//! Consistent reference trajectories for the tracking scenarios (squat,
//! pose change, contact switch): whole-body inverse kinematics on the
//! nonlinear kinematics, so every reference pose holds its feet exactly
//! where they stand and is a pose the robot can be in.
//!
//! **Pose IK** ([`solve_pose`]): Gauss–Newton with a damped minimum-norm
//! step, δ = Jᵀ(JJᵀ + λ²I)⁻¹(−r), q ← q ⊕ δ, on the residual r(q) of the
//! [`Targets`]: each foot's placement (position and SO(3) log, 6 rows), the
//! base height, the CoM's ground projection and the base's roll and yaw
//! (the base may pitch: a deep squat on the humanoid needs the torso to
//! lean once the ankles are at their limits). J = ∂r/∂δ is taken by central
//! differences on the manifold (offline, exactness not needed). Joints are
//! kept `LIMIT_MARGIN` inside their position limits: a joint that hits its
//! bound is clamped and its column dropped (a simple active set), so the
//! other joints take over.
//!
//! **Families** ([`PoseFamily`]): a one-parameter family of such poses
//! (squat depth, pose-change progress), solved by continuation on a grid
//! (each solve starts from the previous pose) and evaluated between grid
//! points by geodesic interpolation, q(s) = q_i ⊕ ((s − s_i)/Δs)·(q_{i+1} ⊖
//! q_i), with dq/ds = (q_{i+1} ⊖ q_i)/Δs. The reference velocity of a
//! trajectory s(t) is v_ref = dq/ds·ṡ.

use nalgebra::{DMatrix, DVector};
use tauforge::engine::com::center_of_mass;
use tauforge::engine::configuration::{difference, integrate, log_so3};
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::spatial::{mul_mtm, quat_to_rot, Se3};
use tauforge::engine::Data;
use tauforge::model::{JointKind, Model};

/// Distance kept from the joint position limits (rad or m).
pub const LIMIT_MARGIN: f64 = 0.02;

/// What a reference pose must satisfy.
#[derive(Clone, Debug, PartialEq)]
pub struct Targets {
    /// Frames held at world placements (the feet).
    pub feet: Vec<(usize, Se3<f64>)>,
    /// World height of the base origin.
    pub base_z: Option<f64>,
    /// World x, y of the CoM.
    pub com_xy: Option<[f64; 2]>,
    /// Base roll and yaw (the x and z components of log R_base) zero.
    pub upright: bool,
}

fn residual(model: &Model, data: &mut Data<f64>, q: &[f64], t: &Targets) -> Vec<f64> {
    forward_kinematics(model, data, q);
    let mut r = Vec::new();
    for (f, m0) in &t.feet {
        let m = frame_placement(model, data, *f);
        r.extend((0..3).map(|k| m.trans[k] - m0.trans[k]));
        r.extend(log_so3(&mul_mtm(&m0.rot, &m.rot)));
    }
    if let Some(z) = t.base_z {
        r.push(q[2] - z);
    }
    if t.upright {
        let w = log_so3(&quat_to_rot(q[3], q[4], q[5], q[6]));
        r.push(w[0]);
        r.push(w[2]);
    }
    if let Some(c) = t.com_xy {
        let com = center_of_mass(model, data, q);
        r.push(com[0] - c[0]);
        r.push(com[1] - c[1]);
    }
    r
}

/// Velocity index, lower and upper position limit of every limited
/// joint.
pub fn position_limits(model: &Model) -> Vec<(usize, usize, f64, f64)> {
    model
        .bodies
        .iter()
        .filter(|b| b.mimic.is_none() && !matches!(b.kind, JointKind::FreeFlyer))
        .filter_map(|b| match (b.limits.lower, b.limits.upper) {
            (Some(lo), Some(hi)) if lo < hi => Some((b.idx_q, b.idx_v, lo, hi)),
            _ => None,
        })
        .collect()
}

/// The pose nearest (in Gauss–Newton continuation) to `start` satisfying
/// `t`, within the joint limits less [`LIMIT_MARGIN`]. Errors name the
/// residual left.
pub fn solve_pose(model: &Model, start: &[f64], t: &Targets) -> Result<Vec<f64>, String> {
    let nv = model.nv;
    let mut data = Data::<f64>::new(model);
    let limits = position_limits(model);
    let mut q = start.to_vec();
    let mut active = vec![false; nv];
    let h = 1e-6;
    let mut last = f64::INFINITY;
    for _ in 0..60 {
        let r = residual(model, &mut data, &q, t);
        let norm = r.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        last = norm;
        if norm < 1e-10 {
            return Ok(q);
        }
        let m = r.len();
        let mut j = DMatrix::<f64>::zeros(m, nv);
        for c in 0..nv {
            if active[c] {
                continue;
            }
            let mut e = vec![0.0; nv];
            e[c] = h;
            let rp = residual(model, &mut data, &integrate(model, &q, &e), t);
            e[c] = -h;
            let rm = residual(model, &mut data, &integrate(model, &q, &e), t);
            for i in 0..m {
                j[(i, c)] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        let mut a = &j * j.transpose();
        for i in 0..m {
            a[(i, i)] += 1e-10;
        }
        let y = a
            .cholesky()
            .ok_or("IK: singular Jacobian")?
            .solve(&(-DVector::from_vec(r)));
        let d = j.transpose() * y;
        q = integrate(model, &q, d.as_slice());
        for &(iq, iv, lo, hi) in &limits {
            let (lo, hi) = (lo + LIMIT_MARGIN, hi - LIMIT_MARGIN);
            if q[iq] < lo || q[iq] > hi {
                q[iq] = q[iq].clamp(lo, hi);
                active[iv] = true;
            }
        }
    }
    Err(format!(
        "IK did not converge: residual {last:.2e} left (joint limits or an unreachable target)"
    ))
}

/// A one-parameter family of reference poses on a uniform grid.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseFamily {
    /// First parameter value.
    pub s0: f64,
    /// Grid step.
    pub ds: f64,
    /// The poses (NQ each).
    pub q: Vec<Vec<f64>>,
}

impl PoseFamily {
    /// Solves the family on `n` + 1 grid points from `s0` to `s1` by
    /// continuation from `start`, with `targets(s)` at each point.
    pub fn solve(
        model: &Model,
        start: &[f64],
        s0: f64,
        s1: f64,
        n: usize,
        mut targets: impl FnMut(f64) -> Targets,
    ) -> Result<Self, String> {
        let ds = (s1 - s0) / n as f64;
        let mut q = Vec::with_capacity(n + 1);
        let mut prev = start.to_vec();
        for i in 0..=n {
            let s = s0 + ds * i as f64;
            prev = solve_pose(model, &prev, &targets(s)).map_err(|e| format!("reference pose at s = {s:.4}: {e}"))?;
            q.push(prev.clone());
        }
        Ok(PoseFamily { s0, ds, q })
    }

    /// The last parameter value.
    pub fn s1(&self) -> f64 {
        self.s0 + self.ds * (self.q.len() - 1) as f64
    }

    /// (q(s), dq/ds) with s clamped to the family's range.
    pub fn at(&self, model: &Model, s: f64) -> (Vec<f64>, Vec<f64>) {
        let n = self.q.len() - 1;
        if n == 0 {
            return (self.q[0].clone(), vec![0.0; model.nv]);
        }
        let x = ((s - self.s0) / self.ds).clamp(0.0, n as f64);
        let i = (x.floor() as usize).min(n - 1);
        let u = x - i as f64;
        let d = difference(model, &self.q[i], &self.q[i + 1]);
        let step: Vec<f64> = d.iter().map(|y| u * y).collect();
        (
            integrate(model, &self.q[i], &step),
            d.iter().map(|y| y / self.ds).collect(),
        )
    }
}

impl PoseFamily {
    /// d²q/ds² by central differences of dq/ds one grid step either side.
    pub fn curvature(&self, model: &Model, s: f64) -> Vec<f64> {
        let (_, a) = self.at(model, s - self.ds);
        let (_, b) = self.at(model, s + self.ds);
        a.iter().zip(&b).map(|(x, y)| (y - x) / (2.0 * self.ds)).collect()
    }
}

/// Minimum-jerk progress from 0 to 1 over [t0, t0 + T]: (s, ṡ), with
/// s = 10u³ − 15u⁴ + 6u⁵, u = (t − t0)/T clamped (zero velocity and
/// acceleration at both ends).
pub fn min_jerk(t: f64, t0: f64, period: f64) -> (f64, f64) {
    let u = ((t - t0) / period).clamp(0.0, 1.0);
    let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
    let ds = if (t - t0) / period > 0.0 && (t - t0) / period < 1.0 {
        30.0 * u * u * (1.0 - u) * (1.0 - u) / period
    } else {
        0.0
    };
    (s, ds)
}

/// The path from `qa` to `qb` on `n` + 1 points: the geodesic
/// interpolation q_a ⊕ s·(q_b ⊖ q_a), each point projected by [`solve_pose`]
/// onto `targets(s)` (minimum-norm correction from the interpolation, not
/// continuation, so the path stays near the straight line).
pub fn path(
    model: &Model,
    qa: &[f64],
    qb: &[f64],
    n: usize,
    mut targets: impl FnMut(f64) -> Targets,
) -> Result<PoseFamily, String> {
    let d = difference(model, qa, qb);
    let mut q = Vec::with_capacity(n + 1);
    for i in 0..=n {
        let s = i as f64 / n as f64;
        let guess = integrate(model, qa, &d.iter().map(|x| s * x).collect::<Vec<_>>());
        q.push(solve_pose(model, &guess, &targets(s)).map_err(|e| format!("path point s = {s:.3}: {e}"))?);
    }
    Ok(PoseFamily {
        s0: 0.0,
        ds: 1.0 / n as f64,
        q,
    })
}

/// The world placements of `frames` at `q`.
pub fn placements(model: &Model, q: &[f64], frames: &[usize]) -> Vec<(usize, Se3<f64>)> {
    let mut data = Data::<f64>::new(model);
    forward_kinematics(model, &mut data, q);
    frames.iter().map(|&f| (f, frame_placement(model, &data, f))).collect()
}

/// The world CoM at `q`.
pub fn com_of(model: &Model, q: &[f64]) -> [f64; 3] {
    let mut data = Data::<f64>::new(model);
    center_of_mass(model, &mut data, q)
}

/// `q` translated so frame `f` is where it is at `q_ref` (the table's
/// poses each put the base above the world origin; this re-anchors one at
/// the standing feet). Rotations are left alone.
pub fn reanchor(model: &Model, q: &[f64], q_ref: &[f64], f: usize) -> Vec<f64> {
    let a = placements(model, q_ref, &[f])[0].1.trans;
    let b = placements(model, q, &[f])[0].1.trans;
    let mut out = q.to_vec();
    for k in 0..3 {
        out[k] += a[k] - b[k];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::tests::setup;

    /// A squat family on the humanoid: every pose keeps both feet and the
    /// CoM's projection, sits at its depth, and stays inside the joint
    /// limits; interpolation hits the grid poses and its derivative matches
    /// a finite difference.
    #[test]
    fn reference_squat_family_keeps_feet_com_and_limits() {
        let (model, c) = setup();
        let e = &c.schedule.entries[0];
        let feet: Vec<usize> = crate::scenario::feet_of(c, e.set)
            .unwrap()
            .iter()
            .map(|f| f.frame)
            .collect();
        let f0 = placements(model, &e.q0, &feet);
        let com0 = com_of(model, &e.q0);
        let z0 = e.q0[2];
        let seed = reanchor(model, &c.schedule.entries[1].q0, &e.q0, feet[0]);
        let t = |d: f64| Targets {
            feet: f0.clone(),
            base_z: Some(z0 - d),
            com_xy: Some([com0[0], com0[1]]),
            upright: true,
        };
        let fam = PoseFamily::solve(model, &seed, 0.01, 0.11, 40, t).unwrap();
        let mut data = Data::<f64>::new(model);
        for (i, q) in fam.q.iter().enumerate() {
            let r = residual(model, &mut data, q, &t(0.01 + 0.0025 * i as f64));
            assert!(r.iter().all(|x| x.abs() < 1e-9), "pose {i}: {r:?}");
            for &(iq, _, lo, hi) in &position_limits(model) {
                assert!(
                    q[iq] >= lo && q[iq] <= hi,
                    "pose {i} joint at q[{iq}] = {} outside [{lo}, {hi}]",
                    q[iq]
                );
            }
        }
        let (qa, _) = fam.at(model, 0.01 + 0.0025 * 7.0);
        assert!(difference(model, &qa, &fam.q[7]).iter().all(|x| x.abs() < 1e-12));
        let s = 0.0333;
        let (q1, dq) = fam.at(model, s);
        let (q2, _) = fam.at(model, s + 1e-7);
        let fd = difference(model, &q1, &q2);
        for k in 0..model.nv {
            assert!(
                (fd[k] / 1e-7 - dq[k]).abs() < 1e-5 * (1.0 + dq[k].abs()),
                "coordinate {k}"
            );
        }
        println!(
            "squat family: base pitch at 11 cm {:.3} rad",
            log_so3(&quat_to_rot(fam.q[40][3], fam.q[40][4], fam.q[40][5], fam.q[40][6]))[1]
        );
    }
}
