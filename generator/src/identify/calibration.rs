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
//! Status: on held-feet poses whose base orientation does not change (the
//! excitation of [`super::synthetic`]), only the two hip-yaw offsets of
//! humanoid38 are strictly identifiable; the other ten are recovered to
//! about 1° only (see the test's printout). Poses that tilt the base, and
//! position constraints beyond equal sole heights, are still to be added.

use super::IdentifyError;
use crate::engine::data::Data;
use crate::engine::kinematics::{forward_kinematics, frame_placement};
use crate::engine::spatial::{mul_mtm, mul_mtv, mul_mv, sub3};
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// One static calibration pose.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationSample {
    /// Measured joint angles (dim NQ − 7, `q[7..]` order).
    pub joints: Vec<f64>,
    /// The world vertical in the IMU frame (unit).
    pub imu_vertical: [f64; 3],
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
    /// Gauss–Newton iterations.
    pub iterations: usize,
}

impl CalibrationProblem {
    /// `imu`, `l_sole`, `r_sole` frames and every joint on the paths from
    /// the base to the soles.
    pub fn for_feet(model: &Model, imu: &str, soles: [&str; 2]) -> Result<Self, IdentifyError> {
        let id = |n: &str| {
            model
                .frame_id(n)
                .ok_or_else(|| IdentifyError::UnknownFrame {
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
                if body.kind != crate::model::JointKind::FreeFlyer && body.mimic.is_none() {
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
            super::check_len(
                &format!("calibration sample {k} joints"),
                &s.joints,
                model.nq - 7,
            )?;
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

/// Gauss–Newton on the offsets (module doc), truncated at `max_cond`.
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
        let (sv, v) = crate::control::svd::left_singular(&jac.transpose())?;
        let smax = sv.first().copied().unwrap_or(0.0);
        let kept = sv
            .iter()
            .take(n)
            .filter(|&&s| s > 0.0 && s >= smax / max_cond)
            .count();
        let rv = DVector::from_column_slice(&r);
        let g = jac.transpose() * &rv;
        let mut step = DVector::zeros(n);
        for k in 0..kept {
            let vk = v.column(k);
            step -= vk * (vk.dot(&g) / (sv[k] * sv[k]));
        }
        sigma = sv.iter().take(n).copied().collect();
        ident = (0..n)
            .map(|i| v.row(i).columns(0, kept).norm_squared())
            .collect();
        for i in 0..n {
            delta[i] += step[i];
        }
        r = problem.residuals(model, samples, &delta)?;
        if step.amax() < 1e-12 {
            break;
        }
    }
    Ok(Calibration {
        offsets: delta,
        cost_before,
        cost_after: cost(&r),
        sigma,
        identifiability: ident,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::regressor::tests::humanoid;
    use crate::identify::synthetic::{held_feet_trajectory, Excitation, SplitMix};

    /// Poses from several held-feet trials of the true robot; measured
    /// angles are the true ones minus the offsets, the IMU vertical is the
    /// true one with 0.01° noise.
    fn poses(
        model: &Model,
        p: &CalibrationProblem,
        offsets: &[f64],
        count: usize,
    ) -> Vec<CalibrationSample> {
        let mut g = SplitMix::new(17);
        let mut data = Data::<f64>::new(model);
        let mut out = Vec::new();
        let mut seed = 0;
        while out.len() < count {
            seed += 1;
            let exc = Excitation {
                duration: 8.0,
                dt: 0.1,
                sway: 0.035,
                ..Excitation::trial(seed)
            };
            for (q, _, _) in held_feet_trajectory(model, &exc).unwrap().iter().step_by(7) {
                forward_kinematics(model, &mut data, q);
                let mi = frame_placement(model, &data, p.imu);
                let mut vz = [mi.rot[2][0], mi.rot[2][1], mi.rot[2][2]]; // R_world,imuᵀ ẑ
                for x in vz.iter_mut() {
                    *x += 1.7e-4 * g.normal();
                }
                let nrm = (vz[0] * vz[0] + vz[1] * vz[1] + vz[2] * vz[2]).sqrt();
                let mut joints = q[7..].to_vec();
                for (i, &iq) in p.unknowns.iter().enumerate() {
                    joints[iq - 7] -= offsets[i];
                }
                out.push(CalibrationSample {
                    joints,
                    imu_vertical: vz.map(|x| x / nrm),
                });
                if out.len() == count {
                    break;
                }
            }
        }
        out
    }

    #[test]
    fn calibration_reduces_cost_and_recovers_identifiable_offsets() {
        let model = humanoid();
        let p = CalibrationProblem::for_feet(&model, "imu", ["l_sole", "r_sole"]).unwrap();
        assert_eq!(p.unknowns.len(), 12);
        let mut g = SplitMix::new(3);
        let truth: Vec<f64> = (0..12).map(|_| g.uniform(-3.0, 3.0).to_radians()).collect();
        for count in [5, 10, 20, 40] {
            let samples = poses(&model, &p, &truth, count);
            let c = calibrate(&model, &p, &samples, 1e3).unwrap();
            let deg: Vec<f64> = c
                .offsets
                .iter()
                .zip(&truth)
                .map(|(a, b)| (a - b).to_degrees())
                .collect();
            let ident: Vec<usize> = (0..12).filter(|&i| c.identifiability[i] > 0.999).collect();
            let worst = ident.iter().map(|&i| deg[i].abs()).fold(0.0, f64::max);
            println!(
                "calibration, {count} poses: cost {:.3e} → {:.3e} in {} iterations; σ {:.2e}..{:.2e}; {} of 12 offsets identifiable, worst error {:.3}°; all errors (°) {:.2?}",
                c.cost_before,
                c.cost_after,
                c.iterations,
                c.sigma[0],
                c.sigma[11],
                ident.len(),
                worst,
                deg
            );
            assert!(c.cost_after < 1e-3 * c.cost_before);
            if count >= 20 {
                assert!(worst < 0.2, "identifiable offsets within 0.2°: {worst}");
            }
        }
    }
}
