//! Kinematic calibration of joint-angle offsets (the lecture's "Kinematic
//! Parameters": potentiometer zero drift; "IMU for global information",
//! "easily enforced kinematic constraints (e.g., flat on floor, parallel
//! feet)").
//!
//! The true angle is `θ = θ_measured + δ`. At every static pose with both
//! feet flat on the floor the IMU (on the base) gives the world vertical in
//! its frame, `g = R_world,imuᵀ ẑ`; with the base at the identity and
//! `z_b = R_base,imu g` the vertical in base axes, the residuals are
//! - left and right sole flat: the x, y components of `R_base,soleᵀ z_b`
//!   (4 rows);
//! - feet parallel: the yaw entry `(R_base,lᵀ R_base,r)[1][0]` (1 row);
//! - both on the floor: the height `z_bᵀ (p_r − p_l)` (1 row).
//!
//! `δ` (the joints between the base and the soles) minimizes the sum of
//! squares by Gauss–Newton with a finite-difference Jacobian, truncated at
//! a maximum condition number: directions the constraints cannot see (e.g.
//! equal offsets on both hip yaws, which turn both feet together) stay at
//! zero and are reported by their share of the kept subspace.
//!
//! Identifiability is a matter of the poses (the test prints the tables):
//! - on the held-feet excitation (one foot placement, pelvis nearly
//!   upright) the Jacobian has three singular values below 2e-5·σ_max,
//!   whose directions are left/right-mirrored combinations of the roll and
//!   pitch offsets (e.g. `l_hip_pitch − 1.6 l_knee + 0.6 l_ankle_pitch`
//!   and its mirror: both feet keep their orientation and move alike);
//! - on designed static poses ([`super::synthetic::calibration_poses`]:
//!   squats, pelvis tilts, each foot put down flat at a different spot,
//!   parallel) the condition number is ≈ 1e2 from 5 poses on and all 12
//!   offsets of humanoid38's legs come out to 0.01–0.06° (IMU 0.01°) or
//!   0.1° from 40 poses (IMU 0.1°).
//!
//! Offsets of joints not between the base and the soles (torso, arms,
//! head) do not enter these constraints and are not estimated.

use super::IdentifyError;
use nalgebra::{DMatrix, DVector};
use tauforge::engine::data::Data;
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::spatial::{mul_mtm, mul_mtv, mul_mv, sub3};
use tauforge::model::Model;

/// One static calibration pose.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationSample {
    /// Measured joint angles (dim NQ − 7, `q[7..]` order).
    pub joints: Vec<f64>,
    /// The world vertical in the IMU frame (unit).
    pub imu_vertical: [f64; 3],
}

impl CalibrationSample {
    /// From measured joints and the IMU's world orientation `(x, y, z, w)`:
    /// the vertical in IMU axes is `R_world,imuᵀ ẑ`, the third row of `R`.
    /// `what` names the pose in errors.
    pub fn from_imu(joints: Vec<f64>, imu: [f64; 4], what: &str) -> Result<Self, IdentifyError> {
        let n = imu.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(n > 0.5 && n < 1.5) || !imu.iter().all(|x| x.is_finite()) {
            return Err(IdentifyError::InvalidOption(format!(
                "{what}: IMU quaternion {imu:?} is not a unit quaternion"
            )));
        }
        if !joints.iter().all(|x| x.is_finite()) {
            return Err(IdentifyError::NonFinite(format!("{what} joints")));
        }
        let r = tauforge::engine::spatial::quat_to_rot(imu[0] / n, imu[1] / n, imu[2] / n, imu[3] / n);
        Ok(CalibrationSample {
            joints,
            imu_vertical: r[2],
        })
    }
}

/// The calibration poses of a log: its `calibration` entries, or, when it
/// has none, every sample with an `imu` (held feet are flat and parallel
/// too). `source` names the log in errors.
pub fn samples_from_log(
    model: &Model,
    log: &crate::log::Log,
    source: &str,
) -> Result<Vec<CalibrationSample>, IdentifyError> {
    let nj = model.nq.saturating_sub(7);
    let bad = |reason: String| IdentifyError::Log {
        file: source.to_string(),
        reason,
    };
    let mut out = Vec::new();
    if !log.calibration.is_empty() {
        for (k, c) in log.calibration.iter().enumerate() {
            if c.joints.len() != nj {
                return Err(bad(format!(
                    "calibration pose {k}: joints has {} entries, expected {nj}",
                    c.joints.len()
                )));
            }
            out.push(
                CalibrationSample::from_imu(c.joints.clone(), c.imu, &format!("calibration pose {k}"))
                    .map_err(|e| bad(e.to_string()))?,
            );
        }
    } else {
        for (k, s) in log.samples.iter().enumerate() {
            if let Some(imu) = s.imu {
                if s.q.len() != model.nq {
                    return Err(bad(format!(
                        "sample {k}: q has {} entries, expected {}",
                        s.q.len(),
                        model.nq
                    )));
                }
                out.push(
                    CalibrationSample::from_imu(s.q[7..].to_vec(), imu, &format!("sample {k}"))
                        .map_err(|e| bad(e.to_string()))?,
                );
            }
        }
    }
    Ok(out)
}

/// The frames and unknowns of a calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationProblem {
    /// IMU frame.
    pub imu: usize,
    /// Left and right sole frames.
    pub soles: [usize; 2],
    /// `q` indices of the joints whose offsets are estimated.
    pub unknowns: Vec<usize>,
}

/// Result of [`calibrate`].
#[derive(Clone, Debug)]
pub struct Calibration {
    /// Estimated offsets, one per unknown (rad).
    pub offsets: Vec<f64>,
    /// Sum of squared residuals at δ = 0.
    pub cost_before: f64,
    /// At the estimate.
    pub cost_after: f64,
    /// Singular values of the final Jacobian.
    pub sigma: Vec<f64>,
    /// Per unknown, its share `‖V_kᵀ e_i‖²` of the kept directions.
    pub identifiability: Vec<f64>,
    /// Right singular vectors of the final Jacobian (columns, in the order
    /// of `sigma`); those past `kept` span the directions left at zero.
    pub v: DMatrix<f64>,
    /// Singular values kept at the maximum condition number.
    pub kept: usize,
    /// Gauss–Newton iterations.
    pub iterations: usize,
}

impl CalibrationProblem {
    /// `imu`, `l_sole`, `r_sole` frames and every joint on the paths from
    /// the base to the soles.
    pub fn for_feet(model: &Model, imu: &str, soles: [&str; 2]) -> Result<Self, IdentifyError> {
        let id = |n: &str| {
            model.frame_id(n).ok_or_else(|| IdentifyError::UnknownFrame {
                model: model.name.clone(),
                frame: n.to_string(),
            })
        };
        let (imu, l, r) = (id(imu)?, id(soles[0])?, id(soles[1])?);
        let mut unknowns = Vec::new();
        for f in [l, r] {
            let mut cursor = model.frames[f].body;
            while let Some(b) = cursor {
                let body = &model.bodies[b];
                if body.kind != tauforge::model::JointKind::FreeFlyer && body.mimic.is_none() {
                    unknowns.push(body.idx_q);
                }
                cursor = body.parent;
            }
        }
        unknowns.sort_unstable();
        Ok(CalibrationProblem {
            imu,
            soles: [l, r],
            unknowns,
        })
    }

    /// The 6 residuals per sample at offsets `delta`, stacked.
    pub fn residuals(
        &self,
        model: &Model,
        samples: &[CalibrationSample],
        delta: &[f64],
    ) -> Result<Vec<f64>, IdentifyError> {
        super::check_len("offsets", delta, self.unknowns.len())?;
        let mut data = Data::<f64>::new(model);
        let mut out = Vec::with_capacity(6 * samples.len());
        for (k, s) in samples.iter().enumerate() {
            super::check_len(&format!("calibration sample {k} joints"), &s.joints, model.nq - 7)?;
            let mut q = model.neutral();
            q[7..].copy_from_slice(&s.joints);
            for (i, &iq) in self.unknowns.iter().enumerate() {
                q[iq] += delta[i];
            }
            forward_kinematics(model, &mut data, &q);
            let mi = frame_placement(model, &data, self.imu);
            let ml = frame_placement(model, &data, self.soles[0]);
            let mr = frame_placement(model, &data, self.soles[1]);
            let zb = mul_mv(&mi.rot, &s.imu_vertical);
            let zl = mul_mtv(&ml.rot, &zb);
            let zr = mul_mtv(&mr.rot, &zb);
            let rel = mul_mtm(&ml.rot, &mr.rot);
            let dp = sub3(&mr.trans, &ml.trans);
            out.extend_from_slice(&[
                zl[0],
                zl[1],
                zr[0],
                zr[1],
                rel[1][0],
                zb[0] * dp[0] + zb[1] * dp[1] + zb[2] * dp[2],
            ]);
        }
        Ok(out)
    }
}

/// Gauss–Newton on the offsets (module doc), truncated at `max_cond`; it
/// stops when the largest step is below 1e-10 rad (the central-difference
/// Jacobian leaves steps of ~1e-11 at the minimum) or after 30 iterations.
pub fn calibrate(
    model: &Model,
    problem: &CalibrationProblem,
    samples: &[CalibrationSample],
    max_cond: f64,
) -> Result<Calibration, IdentifyError> {
    if samples.is_empty() {
        return Err(IdentifyError::Empty("no calibration samples".into()));
    }
    let n = problem.unknowns.len();
    let mut delta = vec![0.0; n];
    let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
    let mut r = problem.residuals(model, samples, &delta)?;
    let cost_before = cost(&r);
    let mut iterations = 0;
    let mut sigma = Vec::new();
    let mut ident = vec![0.0; n];
    let mut vmat = DMatrix::zeros(n, n);
    let mut kept_final = 0;
    const H: f64 = 1e-7;
    for _ in 0..30 {
        iterations += 1;
        let mut jac = DMatrix::zeros(r.len(), n);
        for i in 0..n {
            let mut d = delta.clone();
            d[i] += H;
            let rp = problem.residuals(model, samples, &d)?;
            d[i] -= 2.0 * H;
            let rm = problem.residuals(model, samples, &d)?;
            for k in 0..r.len() {
                jac[(k, i)] = (rp[k] - rm[k]) / (2.0 * H);
            }
        }
        let (sv, v) = tauforge_linalg::svd::left_singular(&jac.transpose())?;
        let smax = sv.first().copied().unwrap_or(0.0);
        let kept = sv.iter().take(n).filter(|&&s| s > 0.0 && s >= smax / max_cond).count();
        let rv = DVector::from_column_slice(&r);
        let g = jac.transpose() * &rv;
        let mut step = DVector::zeros(n);
        for k in 0..kept {
            let vk = v.column(k);
            step -= vk * (vk.dot(&g) / (sv[k] * sv[k]));
        }
        sigma = sv.iter().take(n).copied().collect();
        ident = (0..n).map(|i| v.row(i).columns(0, kept).norm_squared()).collect();
        vmat = v.clone();
        kept_final = kept;
        for i in 0..n {
            delta[i] += step[i];
        }
        r = problem.residuals(model, samples, &delta)?;
        if step.amax() < 1e-10 {
            break;
        }
    }
    Ok(Calibration {
        offsets: delta,
        cost_before,
        cost_after: cost(&r),
        sigma,
        identifiability: ident,
        v: vmat,
        kept: kept_final,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::regressor::tests::humanoid;
    use crate::synthetic::{
        calibration_log, calibration_poses, held_feet_trajectory, true_robot, Excitation, Noise, PoseRanges,
    };

    /// Encoders 2e-5 rad, IMU 1.7e-4 rad (0.01°) per axis.
    const SENSORS: Noise = Noise {
        force: 0.0,
        moment: 0.0,
        torque: 0.0,
        encoder: 2e-5,
        imu: 1.7e-4,
        base: 0.0,
        seed: 31,
    };

    fn measured(truth: &crate::synthetic::TrueRobot, poses: &[Vec<f64>]) -> Vec<CalibrationSample> {
        measured_with(truth, poses, &SENSORS)
    }

    fn measured_with(
        truth: &crate::synthetic::TrueRobot,
        poses: &[Vec<f64>],
        sensors: &Noise,
    ) -> Vec<CalibrationSample> {
        calibration_log(truth, poses, sensors)
            .unwrap()
            .into_iter()
            .enumerate()
            .map(|(k, c)| CalibrationSample::from_imu(c.joints, c.imu, &format!("pose {k}")).unwrap())
            .collect()
    }

    fn errors_deg(c: &Calibration, p: &CalibrationProblem, truth: &[f64]) -> Vec<f64> {
        c.offsets
            .iter()
            .zip(&p.unknowns)
            .map(|(a, &iq)| (a - truth[iq - 7]).to_degrees())
            .collect()
    }

    #[test]
    fn calibration_designed_poses_recover_all_offsets() {
        let cad = humanoid();
        let truth = true_robot(&cad, 1, 0.02);
        let p = CalibrationProblem::for_feet(&cad, "imu", ["l_sole", "r_sole"]).unwrap();
        assert_eq!(p.unknowns.len(), 12);
        let true_deg: Vec<f64> = p
            .unknowns
            .iter()
            .map(|&iq| truth.joint_offsets[iq - 7].to_degrees())
            .collect();
        println!("calibration: true offsets (°) {true_deg:.2?}");
        assert!(true_deg.iter().all(|d| (1.0..=3.0).contains(&d.abs())));
        let all = calibration_poses(&truth.model, 160, 7, &PoseRanges::default()).unwrap();
        println!("| poses | cost before | cost after | cond of J | kept at 1e3 | worst error (°) | RMS error (°) |");
        println!("|---|---|---|---|---|---|---|");
        let mut worst_at = Vec::new();
        for count in [5, 10, 20, 40, 80, 160] {
            let samples = measured(&truth, &all[..count]);
            let c = calibrate(&cad, &p, &samples, 1e3).unwrap();
            let e = errors_deg(&c, &p, &truth.joint_offsets);
            let worst = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
            println!(
                "| {count} | {:.3e} | {:.3e} | {:.2e} | {} of 12 | {worst:.4} | {rms:.4} |",
                c.cost_before,
                c.cost_after,
                c.sigma[0] / c.sigma[11],
                c.kept
            );
            assert!(c.cost_after < 1e-2 * c.cost_before, "cost must drop");
            worst_at.push((count, worst, c.kept));
        }
        for &(count, worst, kept) in &worst_at {
            if count >= 20 {
                assert_eq!(kept, 12, "{count} designed poses: all 12 offsets identifiable");
                assert!(worst < 0.2, "{count} poses: worst offset error {worst}° ≥ 0.2°");
            }
        }
        // More poses, smaller error (noise-limited), from 20 to 160.
        assert!(worst_at[5].1 < worst_at[2].1, "{worst_at:?}");
        // A ten times noisier IMU (0.1° per axis, a plain attitude filter).
        let noisy = Noise { imu: 1.7e-3, ..SENSORS };
        println!("IMU noise 0.1°:\n| poses | cost before | cost after | worst error (°) | RMS error (°) |\n|---|---|---|---|---|");
        let mut worst_noisy = 0.0;
        for count in [10, 20, 40, 80, 160] {
            let c = calibrate(&cad, &p, &measured_with(&truth, &all[..count], &noisy), 1e3).unwrap();
            let e = errors_deg(&c, &p, &truth.joint_offsets);
            let worst = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
            println!(
                "| {count} | {:.3e} | {:.3e} | {worst:.4} | {rms:.4} |",
                c.cost_before, c.cost_after
            );
            worst_noisy = worst;
        }
        assert!(worst_noisy < 0.2, "160 poses, IMU 0.1°: {worst_noisy}° ≥ 0.2°");
    }

    #[test]
    fn calibration_held_feet_poses_leave_a_null_space() {
        // The poses of the inertial excitation: both feet held at one
        // placement, pelvis nearly upright. The Jacobian at the truth has
        // singular values far below σ_max: the constraints cannot separate
        // the offsets there; the smallest directions are printed.
        let cad = humanoid();
        let truth = true_robot(&cad, 1, 0.02);
        let p = CalibrationProblem::for_feet(&cad, "imu", ["l_sole", "r_sole"]).unwrap();
        let exc = Excitation {
            duration: 8.0,
            dt: 0.1,
            ..Excitation::trial(11)
        };
        let poses: Vec<Vec<f64>> = held_feet_trajectory(&truth.model, &exc)
            .unwrap()
            .into_iter()
            .map(|x| x.0)
            .collect();
        let held = measured(&truth, &poses);
        let c = calibrate(&cad, &p, &held, 1e3).unwrap();
        let e = errors_deg(&c, &p, &truth.joint_offsets);
        let names: Vec<String> = p
            .unknowns
            .iter()
            .map(|&iq| {
                cad.bodies
                    .iter()
                    .find(|b| b.idx_q == iq && b.kind != tauforge::model::JointKind::FreeFlyer)
                    .unwrap()
                    .joint_name
                    .clone()
            })
            .collect();
        println!(
            "calibration on {} held-feet poses: σ/σ_max [{}]; kept {} of 12 at 1e3; errors (°) {e:.3?}",
            held.len(),
            c.sigma
                .iter()
                .map(|s| format!("{:.1e}", s / c.sigma[0]))
                .collect::<Vec<_>>()
                .join(", "),
            c.kept
        );
        for k in c.kept..12 {
            let dir: Vec<String> = (0..12)
                .filter(|&i| c.v[(i, k)].abs() > 0.1)
                .map(|i| format!("{:+.2} {}", c.v[(i, k)], names[i]))
                .collect();
            println!(
                "  weak direction σ/σ_max {:.1e}: {}",
                c.sigma[k] / c.sigma[0],
                dir.join(", ")
            );
        }
        assert!(c.kept < 12, "held feet must leave weak directions");
        // The designed poses of the same number leave none.
        let designed = calibration_poses(&truth.model, held.len(), 7, &PoseRanges::default()).unwrap();
        let d = calibrate(&cad, &p, &measured(&truth, &designed), 1e3).unwrap();
        println!(
            "designed poses ({}): cond {:.2e}, kept {} of 12",
            designed.len(),
            d.sigma[0] / d.sigma[11],
            d.kept
        );
        assert_eq!(d.kept, 12);
    }

    #[test]
    fn calibration_log_entries_and_errors() {
        let cad = humanoid();
        let q = vec![0.0; cad.nq - 7];
        let s = CalibrationSample::from_imu(q.clone(), [0.0, 0.0, 0.0, 1.0], "pose 0").unwrap();
        assert_eq!(s.imu_vertical, [0.0, 0.0, 1.0]);
        let e = CalibrationSample::from_imu(q.clone(), [0.0; 4], "pose 3")
            .unwrap_err()
            .to_string();
        assert!(e.contains("pose 3") && e.contains("unit quaternion"), "{e}");
        let log = crate::log::Log {
            placements: None,
            point_contacts: false,
            contacts: vec![],
            measured_joints: None,
            samples: vec![],
            calibration: vec![crate::log::CalibrationPose {
                joints: vec![0.0; 3],
                imu: [0.0, 0.0, 0.0, 1.0],
            }],
        };
        let e = samples_from_log(&cad, &log, "cal.json").unwrap_err().to_string();
        assert!(e.contains("cal.json") && e.contains("calibration pose 0"), "{e}");
        // Without calibration entries, the samples with an IMU are used.
        let mut q_full = cad.neutral();
        q_full[7] = 0.25;
        let sample = |imu| crate::log::LogSample {
            t: 0.0,
            q: q_full.clone(),
            v: None,
            tau: None,
            wrenches: None,
            imu,
        };
        let log = crate::log::Log {
            placements: None,
            point_contacts: false,
            calibration: vec![],
            samples: vec![sample(Some([0.0, 0.0, 0.0, 1.0])), sample(None)],
            ..log
        };
        let from = samples_from_log(&cad, &log, "cal.json").unwrap();
        assert_eq!(from.len(), 1);
        assert_eq!(from[0].joints, q_full[7..].to_vec());
        let p = CalibrationProblem::for_feet(&cad, "imu", ["l_sole", "r_sole"]).unwrap();
        let e = calibrate(&cad, &p, &[], 1e3).unwrap_err().to_string();
        assert!(e.contains("no calibration samples"), "{e}");
    }
}
