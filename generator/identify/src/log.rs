//! The log format of the identification, and filtered differentiation.
//!
//! A log is one JSON document:
//!
//! ```json
//! {
//!   "contacts": ["l_sole", "r_sole"],
//!   "measured_joints": ["l_hip_yaw", "l_knee_pitch"],
//!   "samples": [
//!     { "t": 0.0, "q": [x, y, z, qx, qy, qz, qw, θ₁, …],
//!       "v": [..], "tau": [..], "wrenches": [[fx, fy, fz, nx, ny, nz], [..]],
//!       "imu": [qx, qy, qz, qw] }
//!   ],
//!   "calibration": [ { "joints": [θ₁, …], "imu": [qx, qy, qz, qw] } ],
//!   "placements": [[x, y, z, qx, qy, qz, qw], [..]]
//! }
//! ```
//!
//! - `t` (s), strictly increasing; `q` (dim NQ) in the model's order
//!   (Pinocchio's: base position and quaternion, then the joints);
//! - `v` (dim NV, optional, Pinocchio's local base velocity): when absent,
//!   velocities come by filtered differentiation of `q`; accelerations
//!   always do (see [`differentiate`]);
//! - `tau` (dim NV − 6, optional): joint torques; only those of
//!   `measured_joints` (default: all joints when `tau` is present) are
//!   used, the others are unmeasured (partial force measurement);
//! - `wrenches` (optional): one 6-vector per frame of `contacts`, the
//!   force and moment of the ground on the sole, in the sole frame about
//!   its origin;
//! - `imu` (optional): the orientation of the model frame `imu` in the
//!   world (z up), as the IMU's attitude filter gives it (for the
//!   kinematic calibration);
//! - `q` holds the joint angles as the sensors read them (zero offsets
//!   included: the calibration estimates `δ` with `θ = θ_measured + δ`)
//!   and the base pose as the robot's state estimator gives it;
//! - `calibration` (optional): static poses with both soles flat on the
//!   floor and parallel (same yaw), at different spots, each with its
//!   measured joint angles (dim NQ − 7) and IMU orientation. When absent,
//!   the calibration uses the `samples` that have an `imu` (held feet:
//!   flat and parallel too, but one placement only, which leaves most
//!   offsets unidentifiable, see [`super::calibration`]);
//! - `point_contacts` (optional, default false): the contacts are points;
//!   only the force part of each wrench is used;
//! - `placements` (optional): the known world placement of each
//!   `contacts` frame, held throughout the log (feet at marked spots);
//!   with the base pose in `q` from motion capture the offsets follow
//!   from the kinematics ([`super::placement_calibration`]).
//!
//! Filtered differentiation: at each sample a quadratic is fitted by least
//! squares to `q_j ⊖ q_c` over the `2k + 1` samples around it (a
//! Savitzky–Golay filter, written for non-uniform time stamps); its first
//! and second derivatives at `t_c` are `v` and `θ̈`. The `k` samples at
//! each end are dropped.

use super::partial::{ForceSplit, Sample};
use super::IdentifyError;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;
use tauforge::engine::configuration::difference;
use tauforge::engine::contact::Contact;
use tauforge::model::{JointKind, Model};

/// One logged sample (see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogSample {
    /// Time (s).
    pub t: f64,
    /// Configuration (dim NQ).
    pub q: Vec<f64>,
    /// Velocity (dim NV), optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<Vec<f64>>,
    /// Joint torques (dim NV − 6), optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau: Option<Vec<f64>>,
    /// One wrench per contact, optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrenches: Option<Vec<[f64; 6]>>,
    /// IMU orientation quaternion (x, y, z, w), optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub imu: Option<[f64; 4]>,
}

/// A static calibration pose (see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationPose {
    /// Measured joint angles (dim NQ − 7).
    pub joints: Vec<f64>,
    /// IMU orientation quaternion (x, y, z, w).
    pub imu: [f64; 4],
}

/// A log (see the module doc).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Log {
    /// Frames of the wrenches, in order.
    #[serde(default)]
    pub contacts: Vec<String>,
    /// Joints whose logged torque is measured (default: all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measured_joints: Option<Vec<String>>,
    /// The samples.
    pub samples: Vec<LogSample>,
    /// Static calibration poses, optional.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub calibration: Vec<CalibrationPose>,
    /// Known world placements `[x, y, z, qx, qy, qz, qw]` of the
    /// `contacts` frames, held during the whole log (optional; with a
    /// logged base pose they make the offsets observable from the
    /// kinematics alone, see [`crate::placement_calibration`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placements: Option<Vec<[f64; 7]>>,
    /// The contacts are points (feet of a quadruped): each wrench's force
    /// (first 3 entries, in the contact frame) is used, its moment entries
    /// are ignored; the placements' orientations too.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub point_contacts: bool,
}

fn log_err(source: &str, reason: impl Into<String>) -> IdentifyError {
    IdentifyError::Log {
        file: source.to_string(),
        reason: reason.into(),
    }
}

/// Parses a log; `source` names it in errors.
pub fn parse_log(text: &str, source: &str) -> Result<Log, IdentifyError> {
    serde_json::from_str(text).map_err(|e| log_err(source, e.to_string()))
}

/// Reads and parses a log file.
pub fn read_log(path: impl AsRef<Path>) -> Result<Log, IdentifyError> {
    let p = path.as_ref();
    let name = p.display().to_string();
    let text = std::fs::read_to_string(p).map_err(|e| log_err(&name, e.to_string()))?;
    parse_log(&text, &name)
}

/// `(v, θ̈)` at every sample with a full window, by the quadratic fit of
/// the module doc over `2·half_window + 1` samples. Returns the index of
/// the first kept sample and the derivatives.
pub fn differentiate(
    model: &Model,
    t: &[f64],
    q: &[Vec<f64>],
    half_window: usize,
) -> Result<(usize, Vec<(Vec<f64>, Vec<f64>)>), IdentifyError> {
    let n = t.len();
    if half_window == 0 || n < 2 * half_window + 1 || q.len() != n {
        return Err(IdentifyError::InvalidOption(format!(
            "{n} samples cannot be differentiated with a half window of {half_window}"
        )));
    }
    let mut out = Vec::with_capacity(n - 2 * half_window);
    for c in half_window..n - half_window {
        // Normal equations of the fit d(τ) = b0 + b1 τ + b2 τ², τ = t − t_c.
        let mut g = Matrix3::<f64>::zeros();
        let mut rhs = vec![Vector3::<f64>::zeros(); model.nv];
        for j in c - half_window..=c + half_window {
            let tau = t[j] - t[c];
            let phi = Vector3::new(1.0, tau, tau * tau);
            g += phi * phi.transpose();
            let d = difference(model, &q[c], &q[j]);
            for (r, x) in rhs.iter_mut().zip(d) {
                *r += phi * x;
            }
        }
        let chol = g
            .cholesky()
            .ok_or_else(|| IdentifyError::InvalidOption(format!("time stamps around sample {c} are degenerate")))?;
        let (mut v, mut a) = (Vec::with_capacity(model.nv), Vec::with_capacity(model.nv));
        for r in rhs {
            let b = chol.solve(&r);
            v.push(b[1]);
            a.push(2.0 * b[2]);
        }
        out.push((v, a));
    }
    Ok((half_window, out))
}

/// Default cut-off (Hz) of the filtered differentiation
/// ([`half_window_for_cutoff`]): a decade above the excitation of the
/// synthetic trials (squats, sways and arm motions of 0.1–0.6 Hz), where
/// the fit's second derivative is still within 1 % of the true one.
pub const DEFAULT_CUTOFF_HZ: f64 = 4.0;

/// The −3 dB frequency (Hz) of the second derivative of the quadratic fit
/// of [`differentiate`] over `2k + 1` samples at period `dt`: the
/// frequency `f` at which the fit's `θ̈` of `cos(2πf t)` at the window
/// centre is `1/√2` of the true `−(2πf)²`. Computed from the fit's own
/// weights, `θ̈ = Σ_j w_j q_j` with `w_j = 2 (j² − k(k+1)/3) / (dt² S)`,
/// `S = Σ_j (j² − k(k+1)/3)²` (the Savitzky–Golay second-derivative
/// filter), by bisection on the response `Σ_j w_j cos(2πf j dt) / (−(2πf)²)`,
/// which decreases from 1 at `f = 0`.
pub fn second_derivative_cutoff(k: usize, dt: f64) -> f64 {
    let kk = k as f64;
    let mean = kk * (kk + 1.0) / 3.0;
    let s: f64 = (-(k as i64)..=k as i64).map(|j| ((j * j) as f64 - mean).powi(2)).sum();
    let response = |f: f64| {
        let w = 2.0 * std::f64::consts::PI * f;
        let est: f64 = (-(k as i64)..=k as i64)
            .map(|j| 2.0 * ((j * j) as f64 - mean) / (dt * dt * s) * (w * j as f64 * dt).cos())
            .sum();
        est / (-w * w)
    };
    let target = std::f64::consts::FRAC_1_SQRT_2;
    // The response first falls below 1/√2 before the fit's window spans
    // one period of f (f < 1 / (2k·dt)).
    let (mut lo, mut hi) = (1e-9 / dt, 1.0 / (2.0 * kk.max(1.0) * dt));
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if response(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The smallest half window `k ≥ 1` whose second-derivative cut-off
/// ([`second_derivative_cutoff`]) is at or below `cutoff_hz` at the
/// median sampling period of `t` (or the longest the log allows, `(len − 1)/2`,
/// whose cut-off is then above `cutoff_hz`: the report says so): the window follows the sampling rate,
/// so the differentiated noise does not grow with it (at 500 Hz a half
/// window of 3 passes noise up to ~100 Hz into θ̈). Errors name `source`.
pub fn half_window_for_cutoff(t: &[f64], cutoff_hz: f64, source: &str) -> Result<usize, IdentifyError> {
    if !(cutoff_hz > 0.0 && cutoff_hz.is_finite()) {
        return Err(IdentifyError::InvalidOption(format!(
            "differentiation cut-off (--cutoff-hz) {cutoff_hz} Hz must be positive and finite"
        )));
    }
    let mut d: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if d.is_empty() || d.iter().any(|x| !(*x > 0.0)) {
        return Err(log_err(source, "needs at least two samples with increasing times"));
    }
    d.sort_by(f64::total_cmp);
    let dt = d[d.len() / 2];
    let max_k = (t.len().saturating_sub(1) / 2).max(1);
    let mut k = 1;
    while k < max_k && second_derivative_cutoff(k, dt) > cutoff_hz {
        k += 1;
    }
    Ok(k)
}

/// The identification samples and force split of a log: `v` from the log
/// when given, else differentiated, `θ̈` differentiated
/// ([`differentiate`]); unlogged torques or wrenches are unmeasured.
pub fn to_samples(
    model: &Model,
    log: &Log,
    half_window: usize,
    source: &str,
) -> Result<(Vec<Sample>, ForceSplit), IdentifyError> {
    let nu = model
        .nv
        .checked_sub(6)
        .ok_or_else(|| IdentifyError::NotFloatingBase(model.name.clone()))?;
    let contacts: Vec<Contact> = log
        .contacts
        .iter()
        .map(|n| {
            model
                .frame_id(n)
                .map(|frame| {
                    if log.point_contacts {
                        Contact::Point3D { frame }
                    } else {
                        Contact::Flat6D { frame }
                    }
                })
                .ok_or_else(|| log_err(source, format!("unknown contact frame {n}")))
        })
        .collect::<Result<_, _>>()?;
    let per_contact = if log.point_contacts { 3 } else { 6 };
    let mut prev = f64::NEG_INFINITY;
    for (k, s) in log.samples.iter().enumerate() {
        let bad = |what: &str, exp: usize, got: usize| {
            log_err(source, format!("sample {k}: {what} has {got} entries, expected {exp}"))
        };
        if !(s.t > prev) || !s.t.is_finite() {
            return Err(log_err(source, format!("sample {k}: time {} does not increase", s.t)));
        }
        prev = s.t;
        if s.q.len() != model.nq {
            return Err(bad("q", model.nq, s.q.len()));
        }
        if let Some(v) = &s.v {
            if v.len() != model.nv {
                return Err(bad("v", model.nv, v.len()));
            }
        }
        if let Some(tau) = &s.tau {
            if tau.len() != nu {
                return Err(bad("tau", nu, tau.len()));
            }
        }
        if let Some(w) = &s.wrenches {
            if w.len() != contacts.len() {
                return Err(bad("wrenches", contacts.len(), w.len()));
            }
        }
        let finite =
            s.q.iter()
                .chain(s.v.iter().flatten())
                .chain(s.tau.iter().flatten())
                .chain(s.wrenches.iter().flatten().flatten());
        if finite.into_iter().any(|x| !x.is_finite()) {
            return Err(log_err(source, format!("sample {k}: non-finite value")));
        }
    }
    let all = |f: &dyn Fn(&LogSample) -> bool| !log.samples.is_empty() && log.samples.iter().all(f);
    let has_tau = all(&|s| s.tau.is_some());
    let has_w = all(&|s| s.wrenches.is_some());
    let mut split = ForceSplit::with_joints(model, contacts, |name| {
        has_tau && log.measured_joints.as_ref().is_none_or(|m| m.iter().any(|x| x == name))
    });
    if let Some(m) = &log.measured_joints {
        for name in m {
            if !model
                .bodies
                .iter()
                .any(|b| &b.joint_name == name && b.kind != JointKind::FreeFlyer)
            {
                return Err(log_err(
                    source,
                    format!("measured joint {name} is not in model {}", model.name),
                ));
            }
        }
    }
    split.measured_contacts = vec![has_w; split.contacts.len()];
    let t: Vec<f64> = log.samples.iter().map(|s| s.t).collect();
    let q: Vec<Vec<f64>> = log.samples.iter().map(|s| s.q.clone()).collect();
    let (first, der) = differentiate(model, &t, &q, half_window).map_err(|e| log_err(source, e.to_string()))?;
    let samples = der
        .into_iter()
        .enumerate()
        .map(|(k, (v, a))| {
            let s = &log.samples[first + k];
            Sample {
                q: s.q.clone(),
                v: s.v.clone().unwrap_or(v),
                a,
                tau: s.tau.clone().unwrap_or_else(|| vec![0.0; nu]),
                wrenches: s
                    .wrenches
                    .as_ref()
                    .map(|w| w.iter().flat_map(|x| x[..per_contact].to_vec()).collect())
                    .unwrap_or_else(|| vec![0.0; per_contact * split.contacts.len()]),
            }
        })
        .collect();
    Ok((samples, split))
}

/// Replaces the base pose of every sample by the one the leg kinematics
/// give when the contact frame `frame` is held flat at the world origin
/// (`T_base = T_frame · (base_T_frame(θ))⁻¹`, `T_frame` the identity):
/// with both feet held the base pose is a function of the (calibrated)
/// joint angles, up to a constant translation and yaw, to which the
/// dynamics are blind (gravity along z, wrenches in the sole frames). Use
/// it when the logged base pose is missing or noisy; call it after the
/// offsets have been added to the angles. `source` names the log.
///
/// Caveat (measured on the synthetic humanoid38 data): the encoder noise
/// then enters the base pose coherently and, differentiated, the whole
/// regressor; with 2e-5 rad it raises the whole-body CoM error of the
/// identification from 2–4 mm to 72–94 mm at half window 3 (7.5–11 mm at
/// half window 8). It is not used by `tauforge identify`.
pub fn base_from_held_frame(model: &Model, log: &mut Log, frame: &str, source: &str) -> Result<(), IdentifyError> {
    use tauforge::engine::data::Data;
    use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
    use tauforge::engine::spatial::Se3;
    let f = model
        .frame_id(frame)
        .ok_or_else(|| log_err(source, format!("unknown held frame {frame}")))?;
    if model.bodies.first().map(|b| b.kind) != Some(JointKind::FreeFlyer) {
        return Err(IdentifyError::NotFloatingBase(model.name.clone()));
    }
    let mut data = Data::<f64>::new(model);
    for (k, s) in log.samples.iter_mut().enumerate() {
        if s.q.len() != model.nq {
            return Err(log_err(
                source,
                format!("sample {k}: q has {} entries, expected {}", s.q.len(), model.nq),
            ));
        }
        let mut qb = s.q.clone();
        qb[0..7].copy_from_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        forward_kinematics(model, &mut data, &qb);
        let b_t_f = frame_placement(model, &data, f);
        let t = Se3::identity().compose(&b_t_f.inv_compose(&Se3::identity()));
        s.q[0..3].copy_from_slice(&t.trans);
        s.q[3..7].copy_from_slice(&tauforge::engine::configuration::rot_to_quat(&t.rot));
        // A logged base velocity belongs to the replaced pose: drop it.
        s.v = None;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::regressor::tests::humanoid;
    use crate::synthetic::{held_feet_trajectory, Excitation, SplitMix};

    fn rms(x: impl Iterator<Item = f64>) -> f64 {
        let (s, n) = x.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
        (s / n.max(1) as f64).sqrt()
    }

    #[test]
    fn log_filtered_differentiation_beats_raw_differences_on_noisy_q() {
        let model = humanoid();
        let exc = Excitation {
            duration: 3.0,
            dt: 0.005,
            substeps: 1,
            ..Excitation::trial(4)
        };
        let traj = held_feet_trajectory(&model, &exc).unwrap();
        // Noisy joint encoders (1e-4 rad); the base stays exact.
        let mut g = SplitMix::new(9);
        let t: Vec<f64> = (0..traj.len()).map(|k| k as f64 * exc.dt).collect();
        let mut q: Vec<Vec<f64>> = traj.iter().map(|x| x.0.clone()).collect();
        for qk in q.iter_mut() {
            for x in qk.iter_mut().skip(7) {
                *x += 1e-4 * g.normal();
            }
        }
        let (first, der) = differentiate(&model, &t, &q, 6).unwrap();
        let filt = rms(der.iter().enumerate().flat_map(|(k, (_, a))| {
            let truth = &traj[first + k].2;
            (6..model.nv).map(move |i| a[i] - truth[i])
        }));
        let (first1, raw) = differentiate(&model, &t, &q, 1).unwrap();
        let raw_err = rms(raw.iter().enumerate().flat_map(|(k, (_, a))| {
            let truth = &traj[first1 + k].2;
            (6..model.nv).map(move |i| a[i] - truth[i])
        }));
        let scale = rms(traj.iter().flat_map(|x| x.2[6..].to_vec()));
        println!("log: joint accel RMS {scale:.3} rad/s²; error filtered (k = 6) {filt:.3}, raw central (k = 1) {raw_err:.3}");
        assert!(filt < 0.2 * raw_err, "{filt} vs {raw_err}");
        // Noise-free: the k = 1 fit is exactly the central difference.
        let q0: Vec<Vec<f64>> = traj.iter().map(|x| x.0.clone()).collect();
        let (_, exact) = differentiate(&model, &t, &q0, 1).unwrap();
        let e = (0..model.nv)
            .map(|i| (exact[10].1[i] - traj[11].2[i]).abs())
            .fold(0.0, f64::max);
        assert!(e < 1e-6, "{e}");
    }

    #[test]
    fn log_roundtrip_and_samples() {
        let model = humanoid();
        let exc = Excitation {
            duration: 0.5,
            ..Excitation::trial(4)
        };
        let traj = held_feet_trajectory(&model, &exc).unwrap();
        let log = Log {
            placements: None,
            point_contacts: false,
            contacts: vec!["l_sole".into(), "r_sole".into()],
            measured_joints: Some(vec!["l_knee_pitch".into()]),
            calibration: vec![CalibrationPose {
                joints: vec![0.5; model.nq - 7],
                imu: [0.0, 0.0, 0.0, 1.0],
            }],
            samples: traj
                .iter()
                .enumerate()
                .map(|(k, (q, _, _))| LogSample {
                    t: k as f64 * exc.dt,
                    q: q.clone(),
                    v: None,
                    tau: Some(vec![1.0; model.nv - 6]),
                    wrenches: Some(vec![[0.0, 0.0, 400.0, 0.0, 0.0, 0.0]; 2]),
                    imu: None,
                })
                .collect(),
        };
        let text = serde_json::to_string(&log).unwrap();
        let back = parse_log(&text, "mem.json").unwrap();
        assert_eq!(back, log);
        let (samples, split) = to_samples(&model, &back, 2, "mem.json").unwrap();
        assert_eq!(samples.len(), traj.len() - 4);
        assert_eq!(split.measured_joints.iter().filter(|&&m| m).count(), 1);
        assert!(split.measured_contacts.iter().all(|&m| m));
        assert_eq!(samples[0].wrenches.len(), 12);
    }

    #[test]
    fn log_base_from_held_sole_matches_truth_up_to_a_constant() {
        let model = humanoid();
        let exc = Excitation {
            duration: 1.0,
            ..Excitation::trial(4)
        };
        let traj = held_feet_trajectory(&model, &exc).unwrap();
        let mut log = Log {
            placements: None,
            point_contacts: false,
            contacts: vec![],
            measured_joints: None,
            calibration: vec![],
            samples: traj
                .iter()
                .enumerate()
                .map(|(k, (q, _, _))| {
                    let mut q = q.clone();
                    // A wrong logged base: it must not matter.
                    q[0..7].copy_from_slice(&[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0]);
                    LogSample {
                        t: k as f64 * exc.dt,
                        q,
                        v: None,
                        tau: None,
                        wrenches: None,
                        imu: None,
                    }
                })
                .collect(),
        };
        base_from_held_frame(&model, &mut log, "l_sole", "mem.json").unwrap();
        // Relative motion of the base, truth vs rebuilt: equal.
        let d0 = difference(&model, &traj[0].0, &traj[traj.len() - 1].0);
        let d1 = difference(&model, &log.samples[0].q, &log.samples[traj.len() - 1].q);
        let e = (0..model.nv).map(|i| (d0[i] - d1[i]).abs()).fold(0.0, f64::max);
        // And the base velocities the differentiation gives.
        let (der, _) = to_samples(&model, &log, 1, "mem.json").unwrap();
        let ev = der
            .iter()
            .enumerate()
            .flat_map(|(k, s)| {
                let t = &traj[k + 1].1;
                (0..6).map(move |i| (s.v[i] - t[i]).abs())
            })
            .fold(0.0, f64::max);
        println!("log base from l_sole: relative base motion error {e:.1e}, base velocity error {ev:.1e} m/s");
        assert!(e < 1e-9, "{e}");
        assert!(ev < 1e-2, "{ev}");
        let e = base_from_held_frame(&model, &mut log, "nope", "mem.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("mem.json") && e.contains("nope"), "{e}");
    }

    #[test]
    fn log_errors_name_file_and_sample() {
        let model = humanoid();
        let mut q = model.neutral();
        let log = Log {
            placements: None,
            point_contacts: false,
            contacts: vec![],
            measured_joints: None,
            calibration: vec![],
            samples: vec![
                LogSample {
                    t: 0.0,
                    q: q.clone(),
                    v: None,
                    tau: None,
                    wrenches: None,
                    imu: None,
                },
                LogSample {
                    t: 0.0,
                    q: q.clone(),
                    v: None,
                    tau: None,
                    wrenches: None,
                    imu: None,
                },
            ],
        };
        let e = to_samples(&model, &log, 1, "run.json").unwrap_err().to_string();
        assert!(e.contains("run.json") && e.contains("sample 1"), "{e}");
        q.pop();
        let log = Log {
            placements: None,
            point_contacts: false,
            samples: vec![LogSample {
                t: 0.0,
                q,
                v: None,
                tau: None,
                wrenches: None,
                imu: None,
            }],
            ..log
        };
        let e = to_samples(&model, &log, 1, "run.json").unwrap_err().to_string();
        assert!(e.contains("sample 0: q has"), "{e}");
        let e = read_log("/nonexistent/x.json").unwrap_err().to_string();
        assert!(e.contains("/nonexistent/x.json"), "{e}");
        let e = parse_log("{\"samples\": 3}", "bad.json").unwrap_err().to_string();
        assert!(e.contains("bad.json"), "{e}");
    }
}
