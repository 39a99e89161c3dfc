//! Synthetic validation data for any floating-base robot held at its
//! contacts (the generalization of [`super::synthetic`]'s humanoid38
//! excitation): a robot standing on its contact frames, which stay at their
//! initial placements, while the base sways and every joint not between the
//! base and a contact moves.
//!
//! - [`Rig`]: the robot's contacts (frame names, flat or point), its IMU
//!   frame, the initial joint angles, the base and joint amplitudes;
//! - [`held_trajectory`]: the base follows `T_base(t) = T_base,0 · (p(t),
//!   exp(ω(t)))`, `p`, `ω` sums of two sinusoids per axis with the
//!   [`Rig::base_amp`] amplitudes; every free joint (movable, not on a
//!   contact chain) a sum of two sinusoids of amplitude [`Rig::joint_amp`]
//!   (at most half its range less [`Rig::limit_margin`]) about its initial
//!   angle, or, when that would cross a limit, about a centre inside the
//!   range; both faded in by a smootherstep ramp over the first second; each contact chain by Newton inverse kinematics to its
//!   contact's fixed placement (6-D for flat contacts, 3-D for points),
//!   every sample. Every joint is checked against its URDF limits; a
//!   failure names the joint and the time. `(q, v, θ̈)` come from central
//!   differences at `dt / substeps` on the configuration manifold;
//! - [`rig_trial`]: the true model's inverse dynamics with the contact
//!   split of [`super::synthetic::contact_split`], with seeded noise on the
//!   torques and wrenches; [`rig_log`]: the log the robot writes of it
//!   (motion-capture base pose, encoders with offsets and noise, IMU, the
//!   contacts' known placements).
//!
//! Not checked here: self-collision (the amplitudes are the caller's
//! choice) and the centres of pressure (the tests print them).

use super::log::{Log, LogSample};
use super::partial::Sample;
use super::synthetic::{contact_split, Noise, SplitMix, Trial, TrueRobot};
use super::IdentifyError;
use nalgebra::{DMatrix, DVector};
use tauforge::control::nominal::{nominal_pose_flat, NominalOptions};
use tauforge::engine::configuration::{difference, exp_se3, log_se3, rot_to_quat};
use tauforge::engine::contact::Contact;
use tauforge::engine::data::Data;
use tauforge::engine::jacobian::{frame_jacobian, ReferenceFrame};
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::spatial::{mul_mm, mul_mtm, mul_mtv, quat_to_rot, sub3, Se3};
use tauforge::model::{JointKind, Model};

/// A robot's synthetic set-up (module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    /// Contact frames, held at their initial placements; the first one
    /// anchors the initial pose on the ground.
    pub contacts: Vec<String>,
    /// Point contacts (3-D) instead of flat ones (6-D).
    pub point_feet: bool,
    /// Frame of the IMU, whose orientation the log carries (`None`: none).
    pub imu: Option<String>,
    /// Initial joint angles by joint name (others 0), before the base is
    /// placed and the contacts put on the ground.
    pub initial: Vec<(String, f64)>,
    /// Amplitudes of the base motion: x, y, z (m), then roll, pitch, yaw
    /// (rad) of its axes.
    pub base_amp: [f64; 6],
    /// Amplitude (rad or m) of every free joint.
    pub joint_amp: f64,
    /// Distance (rad or m) the free joints keep from their limits.
    pub limit_margin: f64,
    /// Frequency range (Hz) of the sinusoids.
    pub freq: [f64; 2],
}

/// Duration and sampling of a trial.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigExcitation {
    /// Duration (s).
    pub duration: f64,
    /// Log period (s).
    pub dt: f64,
    /// Trajectory steps per log period (the derivatives are central
    /// differences at `dt / substeps`).
    pub substeps: usize,
    /// Seed of the frequencies and phases.
    pub seed: u64,
}

impl Rig {
    /// The contacts of `model`.
    pub fn contact_list(&self, model: &Model) -> Result<Vec<Contact>, IdentifyError> {
        self.contacts
            .iter()
            .map(|n| {
                let frame = model.frame_id(n).ok_or_else(|| IdentifyError::UnknownFrame {
                    model: model.name.clone(),
                    frame: n.clone(),
                })?;
                Ok(if self.point_feet {
                    Contact::Point3D { frame }
                } else {
                    Contact::Flat6D { frame }
                })
            })
            .collect()
    }

    /// `q` indices of the joints between the base and each contact.
    pub fn chain_joints(&self, model: &Model) -> Result<Vec<Vec<usize>>, IdentifyError> {
        let mut out = Vec::new();
        for c in self.contact_list(model)? {
            let mut chain = Vec::new();
            let mut cursor = model.frames[c.frame()].body;
            while let Some(b) = cursor {
                let body = &model.bodies[b];
                if body.kind != JointKind::FreeFlyer && body.mimic.is_none() {
                    chain.push(body.idx_q);
                }
                cursor = body.parent;
            }
            chain.reverse();
            out.push(chain);
        }
        Ok(out)
    }
}

/// The body of joint `q` index `iq`.
fn joint_body(model: &Model, iq: usize) -> Option<&tauforge::model::Body> {
    model
        .bodies
        .iter()
        .find(|b| b.idx_q == iq && b.kind != JointKind::FreeFlyer)
}

/// A "true" robot from `cad` as [`super::synthetic::true_robot`] (mass
/// factors in `[1.2, 1.8]`, CoM shifts up to `max_shift` per axis), with
/// joint offsets of 1° to `max_offset_deg` of random sign on the joints
/// between the base and the rig's contacts.
pub fn rig_true_robot(
    cad: &Model,
    rig: &Rig,
    seed: u64,
    max_shift: f64,
    max_offset_deg: f64,
) -> Result<TrueRobot, IdentifyError> {
    let mut t = super::synthetic::true_robot(cad, seed, max_shift);
    t.joint_offsets.iter_mut().for_each(|x| *x = 0.0);
    for chain in rig.chain_joints(cad)? {
        for iq in chain {
            let name = joint_body(cad, iq).map(|b| b.joint_name.clone()).unwrap_or_default();
            let mut g = SplitMix::new(seed ^ fnv(&name) ^ 0x0FF5E7);
            let mag = g.uniform(1.0, max_offset_deg.max(1.0)).to_radians();
            t.joint_offsets[iq - 7] = if g.uniform(0.0, 1.0) < 0.5 { -mag } else { mag };
        }
    }
    Ok(t)
}

fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// `a/4 (sin(2π f₀ t + φ₀) − sin φ₀ + sin(2π f₁ t + φ₁) − sin φ₁)`, within `±a`.
#[derive(Clone, Copy)]
struct Wave {
    amp: f64,
    freq: [f64; 2],
    phase: [f64; 2],
}

impl Wave {
    fn draw(g: &mut SplitMix, amp: f64, freq: [f64; 2]) -> Self {
        Wave {
            amp,
            freq: [g.uniform(freq[0], freq[1]), g.uniform(freq[0], freq[1])],
            phase: [g.uniform(0.0, 6.3), g.uniform(0.0, 6.3)],
        }
    }
    fn at(&self, t: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI;
        // Zero at t = 0 (the initial pose): each sine minus its value
        // there, so |at(t)| ≤ amp.
        0.25 * self.amp
            * ((w * self.freq[0] * t + self.phase[0]).sin() - self.phase[0].sin()
                + (w * self.freq[1] * t + self.phase[1]).sin()
                - self.phase[1].sin())
    }
}

/// Time (s) over which a free joint starting near a limit moves to the
/// centre of its motion.
const RAMP_S: f64 = 1.0;

/// The held-contact trajectory of `model` (module doc): `(q, v, θ̈)` every
/// `exc.dt`.
pub fn held_trajectory(
    model: &Model,
    rig: &Rig,
    exc: &RigExcitation,
) -> Result<Vec<(Vec<f64>, Vec<f64>, Vec<f64>)>, IdentifyError> {
    if !(exc.dt > 0.0 && exc.duration > 2.0 * exc.dt) {
        return Err(IdentifyError::InvalidOption(format!(
            "duration {} and dt {} give no samples",
            exc.duration, exc.dt
        )));
    }
    let contacts = rig.contact_list(model)?;
    let chains = rig.chain_joints(model)?;
    let mut joints0 = vec![0.0; model.nq - 7];
    for (name, x) in &rig.initial {
        let b = model
            .bodies
            .iter()
            .find(|b| &b.joint_name == name && b.kind != JointKind::FreeFlyer)
            .ok_or_else(|| IdentifyError::Synthetic(format!("model {} has no joint {name}", model.name)))?;
        joints0[b.idx_q - 7] = *x;
    }
    let q0 = nominal_pose_flat(model, &joints0, &contacts, &NominalOptions::default())
        .map_err(|e| IdentifyError::Synthetic(format!("initial pose: {e}")))?
        .q;
    let mut data = Data::<f64>::new(model);
    forward_kinematics(model, &mut data, &q0);
    let targets: Vec<Se3<f64>> = contacts
        .iter()
        .map(|c| frame_placement(model, &data, c.frame()))
        .collect();
    let on_chain: Vec<usize> = chains.iter().flatten().copied().collect();
    let mut g = SplitMix::new(exc.seed);
    let base_waves: Vec<Wave> = rig.base_amp.iter().map(|&a| Wave::draw(&mut g, a, rig.freq)).collect();
    let mut joint_waves = Vec::new();
    for b in &model.bodies {
        if b.kind == JointKind::FreeFlyer || b.mimic.is_some() || on_chain.contains(&b.idx_q) {
            continue;
        }
        let c0 = q0[b.idx_q];
        let (lo, hi) = (
            b.limits.lower.unwrap_or(f64::NEG_INFINITY) + rig.limit_margin,
            b.limits.upper.unwrap_or(f64::INFINITY) - rig.limit_margin,
        );
        // A joint starting at (or near) a limit moves about a centre moved
        // inside its range (reached over RAMP_S), so it moves too.
        let amp = rig.joint_amp.min((0.5 * (hi - lo)).max(0.0));
        let center = if lo + amp <= hi - amp {
            c0.clamp(lo + amp, hi - amp)
        } else {
            0.5 * (lo + hi)
        };
        joint_waves.push((b.idx_q, center - c0, Wave::draw(&mut g, amp, rig.freq)));
    }
    let base0 = Se3 {
        rot: quat_to_rot(q0[3], q0[4], q0[5], q0[6]),
        trans: [q0[0], q0[1], q0[2]],
    };
    let sub = exc.substeps.max(1);
    let h = exc.dt / sub as f64;
    let n = (exc.duration / h).round() as usize + 1;
    let mut qs = Vec::with_capacity(n);
    let mut q = q0.clone();
    let mut jbuf = vec![0.0; 6 * model.nv];
    for k in 0..n {
        let t = k as f64 * h;
        let w: Vec<f64> = base_waves.iter().map(|w| w.at(t)).collect();
        let (dr, _) = exp_se3(&[0.0; 3], &[w[3], w[4], w[5]]);
        let rot = mul_mm(&base0.rot, &dr);
        q[0..3].copy_from_slice(&[base0.trans[0] + w[0], base0.trans[1] + w[1], base0.trans[2] + w[2]]);
        q[3..7].copy_from_slice(&rot_to_quat(&rot));
        // Smootherstep ramp: position, velocity and acceleration continuous.
        let tau = (t / RAMP_S).min(1.0);
        let ramp = tau * tau * tau * (10.0 + tau * (6.0 * tau - 15.0));
        // (1 − ramp)·q0 + ramp·(centre + wave): between two angles inside
        // the limits while the ramp runs.
        for (iq, shift, wave) in &joint_waves {
            q[*iq] = q0[*iq] + ramp * (shift + wave.at(t));
        }
        for ((c, target), chain) in contacts.iter().zip(&targets).zip(&chains) {
            solve_chain(model, &mut data, c, target, chain, t, &mut jbuf, &mut q)?;
        }
        check_limits(model, &q, t)?;
        qs.push(q.clone());
    }
    let mut out = Vec::with_capacity(n / sub);
    for k in (sub..n - 1).step_by(sub) {
        let dp = difference(model, &qs[k], &qs[k + 1]);
        let dm = difference(model, &qs[k], &qs[k - 1]);
        let v: Vec<f64> = (0..model.nv).map(|i| (dp[i] - dm[i]) / (2.0 * h)).collect();
        let a: Vec<f64> = (0..model.nv).map(|i| (dp[i] + dm[i]) / (h * h)).collect();
        out.push((qs[k].clone(), v, a));
    }
    Ok(out)
}

/// Newton on the chain's joints to the contact's fixed placement: the
/// LOCAL error `log(T_cur⁻¹ T*)` (its translation part only for a point).
#[allow(clippy::too_many_arguments)]
fn solve_chain(
    model: &Model,
    data: &mut Data<f64>,
    contact: &Contact,
    target: &Se3<f64>,
    chain: &[usize],
    t: f64,
    jbuf: &mut [f64],
    q: &mut [f64],
) -> Result<(), IdentifyError> {
    let f = contact.frame();
    let rows = contact.dim();
    let cols: Vec<usize> = chain
        .iter()
        .map(|&iq| joint_body(model, iq).map(|b| b.idx_v).unwrap_or(0))
        .collect();
    for _ in 0..30 {
        forward_kinematics(model, data, q);
        let cur = frame_placement(model, data, f);
        let dr = mul_mtm(&cur.rot, &target.rot);
        let dp = mul_mtv(&cur.rot, &sub3(&target.trans, &cur.trans));
        let (ev, ew) = log_se3(&dr, &dp);
        let e6 = [ev[0], ev[1], ev[2], ew[0], ew[1], ew[2]];
        let e = DVector::from_column_slice(&e6[..rows]);
        if e.amax() < 1e-12 {
            return Ok(());
        }
        frame_jacobian(model, data, q, f, ReferenceFrame::Local, jbuf);
        let full = DMatrix::from_row_slice(6, model.nv, jbuf);
        let jc = DMatrix::from_fn(rows, cols.len(), |r, c| full[(r, cols[c])]);
        let step = jc
            .svd(true, true)
            .solve(&e, 1e-12)
            .map_err(|m| IdentifyError::Synthetic(format!("contact chain singular at t = {t}: {m}")))?;
        for (i, &iq) in chain.iter().enumerate() {
            q[iq] += step[i];
        }
    }
    Err(IdentifyError::Synthetic(format!(
        "inverse kinematics of contact {} did not converge at t = {t}",
        model.frames[f].name
    )))
}

/// Every joint of `q` within its URDF limits (1e-9 slack).
fn check_limits(model: &Model, q: &[f64], t: f64) -> Result<(), IdentifyError> {
    for b in &model.bodies {
        if let (Some(lo), Some(hi)) = (b.limits.lower, b.limits.upper) {
            if b.kind != JointKind::FreeFlyer && !(q[b.idx_q] >= lo - 1e-9 && q[b.idx_q] <= hi + 1e-9) {
                return Err(IdentifyError::Synthetic(format!(
                    "joint {} at {} outside [{lo}, {hi}] at t = {t}",
                    b.joint_name, q[b.idx_q]
                )));
            }
        }
    }
    Ok(())
}

/// `truth` through the rig's excitation, logged with `noise` on the
/// torques and wrenches (flat contacts: 3 force then 3 moment components;
/// point contacts: 3 force components).
pub fn rig_trial(truth: &Model, rig: &Rig, exc: &RigExcitation, noise: &Noise) -> Result<Trial, IdentifyError> {
    let contacts = rig.contact_list(truth)?;
    let traj = held_trajectory(truth, rig, exc)?;
    let mut g = SplitMix::new(noise.seed);
    let (mut samples, mut clean) = (Vec::with_capacity(traj.len()), Vec::with_capacity(traj.len()));
    let mut max_residual: f64 = 0.0;
    let per = if rig.point_feet { 3 } else { 6 };
    for (q, v, a) in traj {
        let (tau, w, res) = contact_split(truth, &q, &v, &a, &contacts)?;
        max_residual = max_residual.max(res);
        let s = Sample {
            q,
            v,
            a,
            tau,
            wrenches: w,
        };
        let mut n = s.clone();
        for t in n.tau.iter_mut() {
            *t += noise.torque * g.normal();
        }
        for (i, x) in n.wrenches.iter_mut().enumerate() {
            let sd = if i % per < 3 { noise.force } else { noise.moment };
            *x += sd * g.normal();
        }
        clean.push(s);
        samples.push(n);
    }
    Ok(Trial {
        samples,
        clean,
        max_residual,
    })
}

/// The log the robot writes of `trial` (period `dt`): the base pose from
/// motion capture (true plus `noise.base` per axis), the joint angles as
/// measured (`θ_true − δ` plus `noise.encoder`), the noisy torques and
/// wrenches (point feet: the force and zero moments, `point_contacts`), the
/// IMU's orientation (`noise.imu`) when the rig has one, and the contacts'
/// known placements. `measured_joints` names the joints whose torque is
/// measured (`None`: all).
pub fn rig_log(
    truth: &TrueRobot,
    rig: &Rig,
    trial: &Trial,
    dt: f64,
    noise: &Noise,
    measured_joints: Option<Vec<String>>,
) -> Result<Log, IdentifyError> {
    let model = &truth.model;
    let contacts = rig.contact_list(model)?;
    let imu = match &rig.imu {
        Some(n) => Some(model.frame_id(n).ok_or_else(|| IdentifyError::UnknownFrame {
            model: model.name.clone(),
            frame: n.clone(),
        })?),
        None => None,
    };
    let mut g = SplitMix::new(noise.seed ^ 0x5E45_0A5E);
    let mut data = Data::<f64>::new(model);
    let placements = trial.samples.first().map(|s0| {
        forward_kinematics(model, &mut data, &s0.q);
        contacts
            .iter()
            .map(|c| {
                let m = frame_placement(model, &data, c.frame());
                let r = rot_to_quat(&m.rot);
                [m.trans[0], m.trans[1], m.trans[2], r[0], r[1], r[2], r[3]]
            })
            .collect()
    });
    let mut samples = Vec::with_capacity(trial.samples.len());
    for (k, s) in trial.samples.iter().enumerate() {
        let reading = imu.map(|f| {
            forward_kinematics(model, &mut data, &s.q);
            let m = frame_placement(model, &data, f);
            let n = [noise.imu * g.normal(), noise.imu * g.normal(), noise.imu * g.normal()];
            let (dr, _) = exp_se3(&[0.0; 3], &n);
            rot_to_quat(&mul_mm(&m.rot, &dr))
        });
        let mut q = s.q.clone();
        for x in q.iter_mut().take(3) {
            *x += noise.base * g.normal();
        }
        let n = [
            noise.base * g.normal(),
            noise.base * g.normal(),
            noise.base * g.normal(),
        ];
        let (dr, _) = exp_se3(&[0.0; 3], &n);
        let r = quat_to_rot(q[3], q[4], q[5], q[6]);
        q[3..7].copy_from_slice(&rot_to_quat(&mul_mm(&r, &dr)));
        for (j, x) in q.iter_mut().skip(7).enumerate() {
            *x -= truth.joint_offsets[j];
            *x += noise.encoder * g.normal();
        }
        samples.push(LogSample {
            t: k as f64 * dt,
            q,
            v: None,
            tau: Some(s.tau.clone()),
            wrenches: Some(if rig.point_feet {
                s.wrenches
                    .chunks(3)
                    .map(|c| [c[0], c[1], c[2], 0.0, 0.0, 0.0])
                    .collect()
            } else {
                s.wrenches
                    .chunks(6)
                    .map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]])
                    .collect()
            }),
            imu: reading,
        });
    }
    Ok(Log {
        contacts: rig.contacts.clone(),
        measured_joints,
        calibration: Vec::new(),
        samples,
        placements,
        point_contacts: rig.point_feet,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::regressor::tests::humanoid;
    use tauforge::engine::contact::contact_jacobian;

    /// humanoid38 as a generic rig: the soles stay at their placements to
    /// the IK tolerance, the velocities are consistent with the contacts to
    /// O(h²), every free joint moves, and a bad joint name or an amplitude
    /// past the limits is named.
    #[test]
    fn rig_holds_the_contacts_of_any_robot() {
        let model = humanoid();
        let rig = Rig {
            contacts: vec!["l_sole".into(), "r_sole".into()],
            point_feet: false,
            imu: Some("imu".into()),
            initial: vec![
                ("l_hip_pitch".into(), -0.12),
                ("l_knee_pitch".into(), 0.24),
                ("l_ankle_pitch".into(), -0.12),
                ("r_hip_pitch".into(), -0.12),
                ("r_knee_pitch".into(), 0.24),
                ("r_ankle_pitch".into(), -0.12),
            ],
            base_amp: [0.01, 0.02, 0.02, 0.02, 0.03, 0.03],
            joint_amp: 0.3,
            limit_margin: 0.05,
            freq: [0.1, 0.6],
        };
        let exc = RigExcitation {
            duration: 2.0,
            dt: 0.01,
            substeps: 4,
            seed: 3,
        };
        let traj = held_trajectory(&model, &rig, &exc).unwrap();
        let contacts = rig.contact_list(&model).unwrap();
        let mut data = Data::<f64>::new(&model);
        forward_kinematics(&model, &mut data, &traj[0].0);
        let p0: Vec<Se3<f64>> = contacts
            .iter()
            .map(|c| frame_placement(&model, &data, c.frame()))
            .collect();
        let (mut drift, mut jv, mut vmax) = (0.0f64, 0.0f64, 0.0f64);
        let free: Vec<usize> = {
            let chains: Vec<usize> = rig.chain_joints(&model).unwrap().into_iter().flatten().collect();
            model
                .bodies
                .iter()
                .filter(|b| b.kind != JointKind::FreeFlyer && b.mimic.is_none() && !chains.contains(&b.idx_q))
                .map(|b| b.idx_q)
                .collect()
        };
        let mut moved = vec![0.0f64; free.len()];
        for (q, v, _) in &traj {
            forward_kinematics(&model, &mut data, q);
            for (c, p) in contacts.iter().zip(&p0) {
                let m = frame_placement(&model, &data, c.frame());
                for i in 0..3 {
                    drift = drift.max((m.trans[i] - p.trans[i]).abs());
                }
            }
            let (mut jc, mut dr) = (Vec::new(), Vec::new());
            contact_jacobian(&model, &mut data, q, v, &contacts, &mut jc, &mut dr);
            let jc = DMatrix::from_row_slice(12, model.nv, &jc);
            jv = jv.max((&jc * DVector::from_column_slice(v)).amax());
            vmax = vmax.max(v.iter().map(|x| x.abs()).fold(0.0, f64::max));
            for (k, &iq) in free.iter().enumerate() {
                moved[k] = moved[k].max((q[iq] - traj[0].0[iq]).abs());
            }
        }
        println!(
            "rig humanoid38: {} samples, sole drift {drift:.1e} m, max |J_c v| {jv:.1e} (max rate {vmax:.2}), {} free joints, least moved {:.3}",
            traj.len(),
            free.len(),
            moved.iter().cloned().fold(f64::MAX, f64::min)
        );
        assert!(drift < 1e-9, "{drift}");
        assert!(jv < 1e-2 * vmax, "{jv}");
        assert!(moved.iter().all(|&m| m > 1e-3), "every free joint moves: {moved:?}");
        let mut bad = rig.clone();
        bad.initial.push(("nope".into(), 0.1));
        let e = held_trajectory(&model, &bad, &exc).unwrap_err().to_string();
        assert!(e.contains("nope"), "{e}");
        let mut wide = rig.clone();
        wide.limit_margin = -1.0;
        wide.joint_amp = 3.0;
        let e = held_trajectory(&model, &wide, &exc).unwrap_err().to_string();
        assert!(e.contains("outside"), "{e}");
    }
}
