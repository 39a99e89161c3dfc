//! Joint-offset calibration from a logged base pose and known contact
//! placements (Yamane 2011, "Kinematic Parameters": the offsets are the
//! kinematic parameters that make the measured kinematics consistent with
//! what is known of the robot's placement).
//!
//! When the log has the base pose from motion capture (or any state
//! estimator independent of the joint encoders) and the contact frames
//! are held at known world placements (the feet on the floor at marked
//! spots), each sample gives, per contact `c`, the placement the
//! kinematics predict, `T_c(δ) = T_base · base_T_c(θ_measured + δ)`, to be
//! compared with the known `T*_c`: the residual is
//! `log_SE3(T_c(δ)⁻¹ T*_c)`, 6 rows per contact (translation, m; rotation,
//! rad); for point contacts (`point_contacts`) the position difference
//! only, 3 rows (a 3-joint leg to a 3-D point: observable too). With 6 joints per leg and a 6-D pose per foot every offset on the
//! paths from the base to the contacts is observable from one sample; the
//! many samples of a log average the encoder and motion-capture noise.
//! This is what the IMU-based calibration ([`super::calibration`]) cannot
//! do with held feet (one placement leaves most offsets unobservable to
//! the IMU vertical and feet-flat constraints).
//!
//! `δ` minimizes the sum of squared residuals by Gauss–Newton with a
//! central-difference Jacobian, truncated at a maximum condition number
//! (as [`super::calibration::calibrate`]).

use super::log::Log;
use super::IdentifyError;
use nalgebra::{DMatrix, DVector};
use tauforge::engine::configuration::log_se3;
use tauforge::engine::data::Data;
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::spatial::{mul_mtm, mul_mtv, quat_to_rot, sub3, Se3};
use tauforge::model::{JointKind, Model};

/// Result of [`calibrate_from_placements`].
#[derive(Clone, Debug)]
pub struct PlacementCalibration {
    /// `q` indices of the joints whose offsets are estimated (the paths
    /// from the base to the contact frames).
    pub unknowns: Vec<usize>,
    /// Estimated offsets (rad), `θ_true = θ_measured + δ`.
    pub offsets: Vec<f64>,
    /// Samples used.
    pub samples: usize,
    /// Sum of squared residuals at `δ = 0`.
    pub cost_before: f64,
    /// At the estimate.
    pub cost_after: f64,
    /// Singular values of the final Jacobian.
    pub sigma: Vec<f64>,
    /// Singular values kept at the maximum condition number.
    pub kept: usize,
    /// Gauss–Newton iterations.
    pub iterations: usize,
}

/// A world placement `[x, y, z, qx, qy, qz, qw]` as an [`Se3`]; `what`
/// names it in errors.
fn pose(p: &[f64; 7], what: &str) -> Result<Se3<f64>, String> {
    let n = (p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]).sqrt();
    if !p.iter().all(|x| x.is_finite()) || !(n > 0.5 && n < 1.5) {
        return Err(format!("{what}: {p:?} is not a position and unit quaternion"));
    }
    Ok(Se3 {
        rot: quat_to_rot(p[3] / n, p[4] / n, p[5] / n, p[6] / n),
        trans: [p[0], p[1], p[2]],
    })
}

/// Residuals of the samples `qs` (logged configurations, base pose
/// included) at offsets `delta` on `unknowns`.
fn residuals(
    model: &Model,
    frames: &[usize],
    targets: &[Se3<f64>],
    qs: &[&Vec<f64>],
    unknowns: &[usize],
    delta: &[f64],
    point: bool,
) -> Vec<f64> {
    let mut data = Data::<f64>::new(model);
    let mut out = Vec::with_capacity(6 * frames.len() * qs.len());
    for q in qs {
        let mut q = (*q).clone();
        for (i, &iq) in unknowns.iter().enumerate() {
            q[iq] += delta[i];
        }
        forward_kinematics(model, &mut data, &q);
        for (f, t) in frames.iter().zip(targets) {
            let cur = frame_placement(model, &data, *f);
            let dr = mul_mtm(&cur.rot, &t.rot);
            let dp = mul_mtv(&cur.rot, &sub3(&t.trans, &cur.trans));
            if point {
                // A point foot: its position only (m, world axes).
                out.extend_from_slice(&sub3(&cur.trans, &t.trans));
            } else {
                let (ev, ew) = log_se3(&dr, &dp);
                out.extend_from_slice(&ev);
                out.extend_from_slice(&ew);
            }
        }
    }
    out
}

/// The offsets of the joints between the base and the log's contact
/// frames from its base poses and `placements` (module doc), using at
/// most `max_samples` samples evenly spread over the log, truncated at
/// `max_cond`. Errors name `source`.
pub fn calibrate_from_placements(
    model: &Model,
    log: &Log,
    source: &str,
    max_cond: f64,
    max_samples: usize,
) -> Result<PlacementCalibration, IdentifyError> {
    let bad = |reason: String| IdentifyError::Log {
        file: source.to_string(),
        reason,
    };
    let placements = log
        .placements
        .as_ref()
        .ok_or_else(|| bad("has no contact placements".into()))?;
    if placements.len() != log.contacts.len() || placements.is_empty() {
        return Err(bad(format!(
            "placements has {} entries for {} contacts",
            placements.len(),
            log.contacts.len()
        )));
    }
    if model.bodies.first().map(|b| b.kind) != Some(JointKind::FreeFlyer) {
        return Err(IdentifyError::NotFloatingBase(model.name.clone()));
    }
    let mut frames = Vec::new();
    let mut targets = Vec::new();
    for (name, p) in log.contacts.iter().zip(placements) {
        frames.push(
            model
                .frame_id(name)
                .ok_or_else(|| bad(format!("unknown contact frame {name}")))?,
        );
        targets.push(pose(p, &format!("placement of {name}")).map_err(bad)?);
    }
    let mut unknowns = Vec::new();
    for &f in &frames {
        let mut cursor = model.frames[f].body;
        while let Some(b) = cursor {
            let body = &model.bodies[b];
            if body.kind != JointKind::FreeFlyer && body.mimic.is_none() && !unknowns.contains(&body.idx_q) {
                unknowns.push(body.idx_q);
            }
            cursor = body.parent;
        }
    }
    unknowns.sort_unstable();
    if unknowns.is_empty() {
        return Err(bad("no joint between the base and the contact frames".into()));
    }
    let n = log.samples.len();
    if n == 0 || max_samples == 0 {
        return Err(bad("no samples to calibrate from".into()));
    }
    let stride = n.div_ceil(max_samples).max(1);
    let mut qs = Vec::new();
    for (k, s) in log.samples.iter().enumerate().step_by(stride) {
        if s.q.len() != model.nq || !s.q.iter().all(|x| x.is_finite()) {
            return Err(bad(format!("sample {k}: q must have {} finite entries", model.nq)));
        }
        qs.push(&s.q);
    }
    let nu = unknowns.len();
    let res = |d: &[f64]| residuals(model, &frames, &targets, &qs, &unknowns, d, log.point_contacts);
    let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
    let mut delta = vec![0.0; nu];
    let mut r = res(&delta);
    let cost_before = cost(&r);
    let (mut sigma, mut kept, mut iterations) = (Vec::new(), 0, 0);
    const H: f64 = 1e-7;
    for _ in 0..30 {
        iterations += 1;
        let mut jac = DMatrix::zeros(r.len(), nu);
        for i in 0..nu {
            let mut d = delta.clone();
            d[i] += H;
            let rp = res(&d);
            d[i] -= 2.0 * H;
            let rm = res(&d);
            for k in 0..r.len() {
                jac[(k, i)] = (rp[k] - rm[k]) / (2.0 * H);
            }
        }
        let (sv, v) = tauforge_linalg::svd::left_singular(&jac.transpose())?;
        let smax = sv.first().copied().unwrap_or(0.0);
        kept = sv.iter().take(nu).filter(|&&s| s > 0.0 && s >= smax / max_cond).count();
        // The residual is log(T_c(δ)⁻¹ T*): it decreases as T_c(δ) moves
        // towards T*, so the Gauss–Newton step solves J·step = −r.
        let g = jac.transpose() * DVector::from_column_slice(&r);
        let mut step = DVector::zeros(nu);
        for k in 0..kept {
            let vk = v.column(k);
            step -= vk * (vk.dot(&g) / (sv[k] * sv[k]));
        }
        sigma = sv.iter().take(nu).copied().collect();
        // Backtracking: halve a step that raises the cost, and keep the
        // previous iterate if no halving helps, so the result is never worse
        // than the iterate before it (nor than the uncalibrated start).
        let c0 = cost(&r);
        let mut accepted = None;
        let mut scale = 1.0;
        for _ in 0..12 {
            let trial: Vec<f64> = delta.iter().zip(step.iter()).map(|(d, s)| d + scale * s).collect();
            let rt = res(&trial);
            if cost(&rt) <= c0 {
                accepted = Some((trial, rt));
                break;
            }
            scale *= 0.5;
        }
        let Some((trial, rt)) = accepted else { break };
        delta = trial;
        r = rt;
        // Converged: a tiny step, or no decrease left (the noise floor of
        // the central-difference Jacobian).
        if scale * step.amax() < 1e-10 || cost(&r) > c0 * (1.0 - 1e-9) {
            break;
        }
    }
    if !delta.iter().all(|x| x.is_finite()) {
        return Err(IdentifyError::NonFinite("placement calibration".into()));
    }
    Ok(PlacementCalibration {
        unknowns,
        offsets: delta,
        samples: qs.len(),
        cost_before,
        cost_after: cost(&r),
        sigma,
        kept,
        iterations,
    })
}
