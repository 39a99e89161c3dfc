//! Synthetic validation data for the identification (the lecture's
//! situation: the hydraulic humanoid weighed ~90 kg against a 60 kg CAD
//! model, and its excitation is limited because it must balance).
//!
//! - [`true_robot`]: a "true" robot from a CAD model: masses scaled
//!   unevenly (factors in `[1.2, 1.8]`, ≈1.5× in total), centres of mass
//!   shifted by a few mm to 2 cm, rotational inertias about the CoM scaled
//!   with the mass. The perturbation of a body depends only on its name
//!   with the side prefix removed (y mirrored for the right side), so the
//!   truth stays left/right symmetric, as a real robot built from mirrored
//!   parts would be, and the symmetry constraint is tested on a robot that
//!   satisfies it.
//! - [`held_feet_trajectory`]: constraint-consistent excitation with both
//!   feet held flat at fixed poses: squats, sways and arm/torso motions.
//!   The left leg and upper body follow smooth sums of sinusoids; the base
//!   follows from the left sole's fixed pose; the right leg is resolved by
//!   a 6-D Newton inverse kinematics to the right sole's fixed pose, every
//!   sample. Velocities and accelerations are central differences of the
//!   trajectory on the configuration manifold at a tenth of the log period.
//! - [`contact_split`]: the "true" model's inverse dynamics with contact
//!   forces. The base rows `J_bᵀ f = F_b` fix the net wrench; the internal
//!   forces between the feet are the minimum weighted-norm ones (moments
//!   weighted by `1/ρ`), a documented choice that keeps both centres of
//!   pressure inside the soles (tested).
//! - [`log_trial`]: the true state and forces of a trial, with seeded
//!   Gaussian noise on the torques and wrenches; [`to_log`]: the log the
//!   robot writes of it — joint angles as the sensors read them (true
//!   minus the offsets, plus encoder noise), the pelvis IMU's orientation
//!   with noise, no velocities (they come by filtered differentiation);
//! - [`calibration_poses`], [`calibration_log`]: static poses with both
//!   soles flat and parallel at different spots, and their measured
//!   angles and IMU readings, for the kinematic calibration.

use super::estimate::tsvd_solve;
use super::log::{CalibrationPose, Log, LogSample};
use super::partial::Sample;
use super::IdentifyError;
use nalgebra::{DMatrix, DVector};
use tauforge::control::nominal::{nominal_pose_flat, NominalOptions};
use tauforge::engine::configuration::{difference, log_se3};
use tauforge::engine::contact::{contact_jacobian, Contact};
use tauforge::engine::data::Data;
use tauforge::engine::jacobian::{frame_jacobian, ReferenceFrame};
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::rnea::rnea;
use tauforge::engine::spatial::{mul_mtm, mul_mtv, sub3, Se3};
use tauforge::model::{BodyInertia, JointKind, Model};

/// The seeded generator of the synthetic data: the workspace's one
/// SplitMix64, under the name this crate's API has always used (its `new`
/// takes the seed as these draws always did).
pub use tauforge::rng::SplitMix64 as SplitMix;

fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// `(name without side, is right side)`.
fn side_key(name: &str) -> (String, bool) {
    if let Some(r) = name.strip_prefix("r_") {
        (format!("l_{r}"), true)
    } else if let Some(r) = name.strip_prefix("right_") {
        (format!("left_{r}"), true)
    } else {
        (name.to_string(), false)
    }
}

/// The "true" robot and how it differs from the CAD model.
#[derive(Clone, Debug)]
pub struct TrueRobot {
    /// The true model (same kinematics).
    pub model: Model,
    /// Mass factor per body.
    pub mass_scale: Vec<f64>,
    /// CoM shift per body (m, body frame).
    pub com_shift: Vec<[f64; 3]>,
    /// Joint-angle offsets (rad, dim NQ − 7, `q[7..]` order): the sensors
    /// read `θ_measured = θ_true − δ` (the lecture's potentiometer zero
    /// drift). Non-zero on the leg joints between the base and the soles
    /// only (the joints the feet-flat / feet-parallel calibration reaches).
    pub joint_offsets: Vec<f64>,
}

/// A "true" robot from `cad` (see the module doc): per body a mass factor
/// uniform in `[1.2, 1.8]` and a CoM shift with components uniform in
/// `±max_shift`, drawn from `seed` and the body's side-free name; per leg
/// joint (on the paths from the base to `l_sole` and `r_sole`, when both
/// frames exist) an offset of 1° to 3° of random sign, drawn from `seed`
/// and the joint name (not mirrored: zero drifts are independent).
pub fn true_robot(cad: &Model, seed: u64, max_shift: f64) -> TrueRobot {
    let mut joint_offsets = vec![0.0; cad.nq.saturating_sub(7)];
    for iq in leg_joints(cad) {
        let name = &joint_body(cad, iq).map(|b| b.joint_name.clone()).unwrap_or_default();
        let mut g = SplitMix::new(seed ^ fnv(name) ^ 0x0FF5E7);
        let mag = g.uniform(1.0, 3.0).to_radians();
        joint_offsets[iq - 7] = if g.uniform(0.0, 1.0) < 0.5 { -mag } else { mag };
    }
    let mut model = cad.clone();
    let mut mass_scale = Vec::new();
    let mut com_shift = Vec::new();
    for body in model.bodies.iter_mut() {
        let (key, right) = side_key(&body.link_name);
        let mut g = SplitMix::new(seed ^ fnv(&key));
        let s = g.uniform(1.2, 1.8);
        let mut d = [
            g.uniform(-max_shift, max_shift),
            g.uniform(-max_shift, max_shift),
            g.uniform(-max_shift, max_shift),
        ];
        if right {
            d[1] = -d[1];
        }
        let old = body.inertia;
        if let Some(c) = old.com() {
            let ic = old.inertia_com();
            let m = s * old.mass;
            let ic_true = ic.map(|row| row.map(|x| s * x));
            let c_true = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
            body.inertia = BodyInertia::from_urdf_inertial(m, c_true, [0.0; 3], &ic_true);
            mass_scale.push(s);
            com_shift.push(d);
        } else {
            mass_scale.push(1.0);
            com_shift.push([0.0; 3]);
        }
    }
    TrueRobot {
        model,
        mass_scale,
        com_shift,
        joint_offsets,
    }
}

/// `q` indices of the joints on the paths from the base to `l_sole` and
/// `r_sole` (empty when a frame is missing).
pub fn leg_joints(model: &Model) -> Vec<usize> {
    match super::calibration::CalibrationProblem::for_feet(model, "imu", ["l_sole", "r_sole"])
        .or_else(|_| super::calibration::CalibrationProblem::for_feet(model, "l_sole", ["l_sole", "r_sole"]))
    {
        Ok(p) => p.unknowns,
        Err(_) => Vec::new(),
    }
}

/// One excitation trial with both feet held.
#[derive(Clone, Debug, PartialEq)]
pub struct Excitation {
    /// Duration (s).
    pub duration: f64,
    /// Log period (s).
    pub dt: f64,
    /// Squat amplitude: added knee flexion (rad); hip and ankle pitch take
    /// half each, so the pelvis stays above the ankles (humanoid38's ankle
    /// pitch stops at −0.349 rad: knee flexion ≲ 0.7 rad in all).
    pub squat: f64,
    /// Sway amplitude: hip roll (rad), compensated at the ankle.
    pub sway: f64,
    /// Forward lean amplitude: hip pitch against ankle pitch (rad).
    pub lean: f64,
    /// Amplitude of the arm joints (rad); torso and neck take 30 %.
    pub arms: f64,
    /// Seed of the frequencies and phases.
    pub seed: u64,
    /// Steps of the trajectory per log period: `v`, `θ̈` are central
    /// differences at `dt / substeps` (close to the continuous
    /// derivatives), so the logged forces do not favour one
    /// differentiation scheme at the log period.
    pub substeps: usize,
}

impl Excitation {
    /// A default trial: 12 s at 50 Hz, moderate squats/sways/arm motions.
    pub fn trial(seed: u64) -> Self {
        Excitation {
            duration: 12.0,
            dt: 0.02,
            squat: 0.34,
            sway: 0.035,
            lean: 0.04,
            arms: 0.6,
            seed,
            substeps: 10,
        }
    }
}

/// The two sole frames `l_sole`, `r_sole` as flat contacts.
pub fn soles(model: &Model) -> Result<Vec<Contact>, IdentifyError> {
    ["l_sole", "r_sole"]
        .iter()
        .map(|n| {
            model
                .frame_id(n)
                .map(|frame| Contact::Flat6D { frame })
                .ok_or_else(|| IdentifyError::UnknownFrame {
                    model: model.name.clone(),
                    frame: n.to_string(),
                })
        })
        .collect()
}

/// The body whose (non-free-flyer) joint has configuration index `iq`.
fn joint_body(model: &Model, iq: usize) -> Option<&tauforge::model::Body> {
    model
        .bodies
        .iter()
        .find(|b| b.idx_q == iq && b.kind != JointKind::FreeFlyer)
}

fn joint_q(model: &Model, name: &str) -> Result<usize, IdentifyError> {
    model
        .bodies
        .iter()
        .find(|b| b.joint_name == name && b.kind != JointKind::FreeFlyer)
        .map(|b| b.idx_q)
        .ok_or_else(|| IdentifyError::Synthetic(format!("model {} has no joint {name}", model.name)))
}

/// A configuration trajectory with both soles held at their initial poses
/// (`l_sole`, `r_sole`, legs `{l,r}_{hip_yaw, hip_roll, hip_pitch,
/// knee_pitch, ankle_pitch, ankle_roll}` as in the bundled humanoids), and
/// `(q, v, θ̈)` every `dt` from central differences at `h = dt / substeps`:
/// `v_k = (q_{k+1} ⊖ q_k − q_{k−1} ⊖ q_k) / 2h`,
/// `θ̈_k = (q_{k+1} ⊖ q_k + q_{k−1} ⊖ q_k) / h²`.
pub fn held_feet_trajectory(
    model: &Model,
    exc: &Excitation,
) -> Result<Vec<(Vec<f64>, Vec<f64>, Vec<f64>)>, IdentifyError> {
    if !(exc.dt > 0.0 && exc.duration > 2.0 * exc.dt) {
        return Err(IdentifyError::InvalidOption(format!(
            "duration {} and dt {} give no samples",
            exc.duration, exc.dt
        )));
    }
    let contacts = soles(model)?;
    let legs = Legs::of(model)?;
    let flat = initial_pose(model, &contacts)?;
    let mut data = Data::<f64>::new(model);
    forward_kinematics(model, &mut data, &flat.q);
    let (fl, fr) = (contacts[0].frame(), contacts[1].frame());
    let t_l = frame_placement(model, &data, fl);
    let t_r = frame_placement(model, &data, fr);
    let motion = Motion::draw(model, exc, &legs);
    let sub = exc.substeps.max(1);
    let h = exc.dt / sub as f64;
    let n = (exc.duration / h).round() as usize + 1;
    let mut qs: Vec<Vec<f64>> = Vec::with_capacity(n);
    let mut q = flat.q.clone();
    let mut jbuf = vec![0.0; 6 * model.nv];
    for k in 0..n {
        let t = k as f64 * h;
        motion.set_joints(exc, &legs, &flat.q, t, &mut q);
        place_base_on_left_sole(model, &mut data, fl, &t_l, &mut q);
        solve_right_leg(model, &mut data, fr, &t_r, &legs, t, &mut jbuf, &mut q)?;
        check_limits(model, &q, t)?;
        qs.push(q.clone());
    }
    Ok(central_differences(model, &qs, sub, h))
}

/// The leg joints [`held_feet_trajectory`] drives or solves for.
struct Legs {
    // `q` indices of the left hip pitch, knee pitch, ankle pitch, hip roll
    // and ankle roll (the squat, lean and sway).
    lhp: usize,
    lkn: usize,
    lap: usize,
    lhr: usize,
    lar: usize,
    // `q` and `v` indices of the right leg, hip yaw to ankle roll (the
    // inverse kinematics' unknowns).
    right: Vec<usize>,
    right_v: Vec<usize>,
    /// `q` indices of the left leg, hip yaw to ankle roll.
    left: Vec<usize>,
}

impl Legs {
    fn of(model: &Model) -> Result<Self, IdentifyError> {
        let leg = |side: &str, j: &str| joint_q(model, &format!("{side}_{j}"));
        let (lhp, lkn, lap, lhr, lar) = (
            leg("l", "hip_pitch")?,
            leg("l", "knee_pitch")?,
            leg("l", "ankle_pitch")?,
            leg("l", "hip_roll")?,
            leg("l", "ankle_roll")?,
        );
        let right: Vec<usize> = [
            "hip_yaw",
            "hip_roll",
            "hip_pitch",
            "knee_pitch",
            "ankle_pitch",
            "ankle_roll",
        ]
        .iter()
        .map(|j| leg("r", j))
        .collect::<Result<_, _>>()?;
        let right_v: Vec<usize> = right
            .iter()
            .map(|&iq| joint_body(model, iq).map(|b| b.idx_v).unwrap_or(0))
            .collect();
        let left: Vec<usize> = [
            "hip_yaw",
            "hip_roll",
            "hip_pitch",
            "knee_pitch",
            "ankle_pitch",
            "ankle_roll",
        ]
        .iter()
        .map(|j| leg("l", j))
        .collect::<Result<_, _>>()?;
        Ok(Legs {
            lhp,
            lkn,
            lap,
            lhr,
            lar,
            right,
            right_v,
            left,
        })
    }
}

/// The initial pose: knees bent, both soles flat.
fn initial_pose(model: &Model, contacts: &[Contact]) -> Result<tauforge::control::nominal::FlatPose, IdentifyError> {
    let leg = |side: &str, j: &str| joint_q(model, &format!("{side}_{j}"));
    let mut joints0 = vec![0.0; model.nq - 7];
    for side in ["l", "r"] {
        joints0[leg(side, "hip_pitch")? - 7] = -0.12;
        joints0[leg(side, "knee_pitch")? - 7] = 0.24;
        joints0[leg(side, "ankle_pitch")? - 7] = -0.12;
    }
    nominal_pose_flat(model, &joints0, contacts, &NominalOptions::default())
        .map_err(|e| IdentifyError::Synthetic(format!("initial pose: {e}")))
}

/// One upper-body joint's motion: `center + amp·(sin(2πf₀t + φ₀) + sin(2πf₁t + φ₁))`.
struct Wave {
    iq: usize,
    center: f64,
    amp: f64,
    freq: [f64; 2],
    phase: [f64; 2],
}

/// The seeded frequencies and phases of a trial.
struct Motion {
    /// Upper-body joints: every movable joint not on a leg.
    waves: Vec<Wave>,
    /// Frequencies of the squat, sway and lean.
    fs: [f64; 3],
    /// Phases of the sway and lean.
    ph: [f64; 2],
}

impl Motion {
    fn draw(model: &Model, exc: &Excitation, legs: &Legs) -> Self {
        let mut g = SplitMix::new(exc.seed);
        let mut waves = Vec::new();
        for b in &model.bodies {
            if b.kind == JointKind::FreeFlyer
                || b.mimic.is_some()
                || legs.left.contains(&b.idx_q)
                || legs.right.contains(&b.idx_q)
            {
                continue;
            }
            let arm =
                b.joint_name.contains("shoulder") || b.joint_name.contains("elbow") || b.joint_name.contains("wrist");
            let mut amp = if arm { exc.arms } else { 0.3 * exc.arms };
            let (lo, hi) = (b.limits.lower.unwrap_or(-3.0), b.limits.upper.unwrap_or(3.0));
            amp = amp.min(0.5 * (hi - lo) - 0.1).max(0.0);
            let center = 0.0f64.clamp(lo + amp + 0.05, (hi - amp - 0.05).max(lo + amp + 0.05));
            waves.push(Wave {
                iq: b.idx_q,
                center,
                amp: amp / 2.0,
                freq: [g.uniform(0.1, 0.4), g.uniform(0.2, 0.6)],
                phase: [g.uniform(0.0, 6.3), g.uniform(0.0, 6.3)],
            });
        }
        let fs = [g.uniform(0.15, 0.35), g.uniform(0.2, 0.45), g.uniform(0.25, 0.5)];
        let ph = [g.uniform(0.0, 6.3), g.uniform(0.0, 6.3)];
        Motion { waves, fs, ph }
    }

    /// The driven joints of `q` at time `t`, about the initial pose `q0`.
    fn set_joints(&self, exc: &Excitation, legs: &Legs, q0: &[f64], t: f64, q: &mut [f64]) {
        let (fs, ph) = (&self.fs, &self.ph);
        let two_pi = 2.0 * std::f64::consts::PI;
        let sq = exc.squat * 0.5 * (1.0 - (two_pi * fs[0] * t).cos());
        let sw = exc.sway * (two_pi * fs[1] * t + ph[0]).sin();
        let le = exc.lean * (two_pi * fs[2] * t + ph[1]).sin();
        q[legs.lkn] = q0[legs.lkn] + sq;
        // Squat with the pelvis above the ankles: hip and ankle take half.
        q[legs.lhp] = q0[legs.lhp] - 0.5 * sq + le;
        q[legs.lap] = q0[legs.lap] - 0.5 * sq - le;
        q[legs.lhr] = q0[legs.lhr] + sw;
        q[legs.lar] = q0[legs.lar] - sw;
        for w in &self.waves {
            q[w.iq] = w.center
                + w.amp * ((two_pi * w.freq[0] * t + w.phase[0]).sin() + (two_pi * w.freq[1] * t + w.phase[1]).sin());
        }
    }
}

/// The base of `q` from the left sole's fixed pose `t_l`:
/// `T_base = T_L · (base_T_L)⁻¹`.
fn place_base_on_left_sole(model: &Model, data: &mut Data<f64>, fl: usize, t_l: &Se3<f64>, q: &mut [f64]) {
    let mut qb = q.to_vec();
    qb[0..7].copy_from_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    forward_kinematics(model, data, &qb);
    let b_t_l = frame_placement(model, data, fl);
    let t_base = t_l.compose(&b_t_l.inv_compose(&Se3::identity()));
    let quat = tauforge::engine::configuration::rot_to_quat(&t_base.rot);
    q[0..3].copy_from_slice(&t_base.trans);
    q[3..7].copy_from_slice(&quat);
}

/// The right leg of `q` to the right sole's fixed pose `t_r`: Newton on
/// `log(T_cur⁻¹ T_R)` with the LOCAL Jacobian.
fn solve_right_leg(
    model: &Model,
    data: &mut Data<f64>,
    fr: usize,
    t_r: &Se3<f64>,
    legs: &Legs,
    t: f64,
    jbuf: &mut [f64],
    q: &mut [f64],
) -> Result<(), IdentifyError> {
    for _ in 0..30 {
        forward_kinematics(model, data, q);
        let cur = frame_placement(model, data, fr);
        let dr = mul_mtm(&cur.rot, &t_r.rot);
        let dp = mul_mtv(&cur.rot, &sub3(&t_r.trans, &cur.trans));
        let (ev, ew) = log_se3(&dr, &dp);
        let e = DVector::from_column_slice(&[ev[0], ev[1], ev[2], ew[0], ew[1], ew[2]]);
        if e.amax() < 1e-12 {
            return Ok(());
        }
        frame_jacobian(model, data, q, fr, ReferenceFrame::Local, jbuf);
        let full = DMatrix::from_row_slice(6, model.nv, jbuf);
        let jr = DMatrix::from_columns(
            &legs
                .right_v
                .iter()
                .map(|&c| full.column(c).clone_owned())
                .collect::<Vec<_>>(),
        );
        let step = jr
            .lu()
            .solve(&e)
            .ok_or_else(|| IdentifyError::Synthetic(format!("right leg singular at t = {t}")))?;
        for (i, &iq) in legs.right.iter().enumerate() {
            q[iq] += step[i];
        }
    }
    Err(IdentifyError::Synthetic(format!(
        "right-leg IK did not converge at t = {t}"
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

/// `(q, v, θ̈)` every `sub` samples of `qs` (step `h`), from central
/// differences on the configuration manifold.
fn central_differences(model: &Model, qs: &[Vec<f64>], sub: usize, h: f64) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let n = qs.len();
    let mut out = Vec::with_capacity(n / sub);
    for k in (sub..n - 1).step_by(sub) {
        let dp = difference(model, &qs[k], &qs[k + 1]);
        let dm = difference(model, &qs[k], &qs[k - 1]);
        let v: Vec<f64> = (0..model.nv).map(|i| (dp[i] - dm[i]) / (2.0 * h)).collect();
        let a: Vec<f64> = (0..model.nv).map(|i| (dp[i] + dm[i]) / (h * h)).collect();
        out.push((qs[k].clone(), v, a));
    }
    out
}

/// Length scale `ρ` (m) of the wrench distribution of [`contact_split`].
pub const MOMENT_ARM: f64 = 0.05;

/// Joint torques (dim NV − 6) and stacked contact wrenches of `model` at
/// `(q, v, θ̈)`, `M θ̈ + C θ̇ + g = Sᵀτ + J_cᵀ f`: the wrenches are the
/// minimum weighted-norm solution of the base rows `J_bᵀ f = F_b`, with
/// weight 1 on force components (N) and `1/(ρ²α_i)` on the moment
/// components of contact `i` ([`MOMENT_ARM`] ρ; `α_i` its share of the
/// normal load from a first, unweighted pass, at least 2 %), so the net
/// wrench is carried mostly by the feet's forces and an unloaded foot
/// carries little moment (a minimum-‖τ‖ split instead drives the centres
/// of pressure far outside the soles); the torques follow from the joint
/// rows. Returns also the relative
/// residual of the equation of motion.
pub fn contact_split(
    model: &Model,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    contacts: &[Contact],
) -> Result<(Vec<f64>, Vec<f64>, f64), IdentifyError> {
    let nv = model.nv;
    let mut data = Data::<f64>::new(model);
    let f = DVector::from_column_slice(rnea(model, &mut data, q, v, a));
    let (mut jc, mut drift) = (Vec::new(), Vec::new());
    contact_jacobian(model, &mut data, q, v, contacts, &mut jc, &mut drift);
    let m = drift.len();
    let jc = DMatrix::from_row_slice(m, nv, &jc);
    let jjt = jc.columns(6, nv - 6).transpose();
    let fb = f.rows(0, 6).clone_owned();
    let fj = f.rows(6, nv - 6).clone_owned();
    // f = D g, min ‖g‖ subject to J_bᵀ D g = F_b, with D = diag(1, 1, 1,
    // ρ√α, ρ√α, ρ√α) per flat contact: α = 1 in a first pass, then the
    // contact's share of the normal load.
    let jbt = jc.columns(0, 6).transpose();
    let solve = |alpha: &[f64]| -> Result<DVector<f64>, IdentifyError> {
        let mut d = DMatrix::identity(m, m);
        let mut row = 0;
        for (c, contact) in contacts.iter().enumerate() {
            if let Contact::Flat6D { .. } = contact {
                for k in 3..6 {
                    d[(row + k, row + k)] = MOMENT_ARM * alpha[c].sqrt();
                }
            }
            row += contact.dim();
        }
        Ok(&d * tsvd_solve(&(&jbt * &d), &fb, 1e12)?)
    };
    let w1 = solve(&vec![1.0; contacts.len()])?;
    let mut normal = Vec::with_capacity(contacts.len());
    let mut row = 0;
    for contact in contacts {
        normal.push(match contact {
            Contact::Flat6D { .. } => w1[row + 2].max(0.0),
            Contact::Point3D { .. } => 0.0,
        });
        row += contact.dim();
    }
    let total: f64 = normal.iter().sum();
    let alpha: Vec<f64> = normal
        .iter()
        .map(|n| if total > 0.0 { (n / total).max(0.02) } else { 1.0 })
        .collect();
    let w = solve(&alpha)?;
    let tau = &fj - &jjt * &w;
    let mut st = DVector::zeros(nv);
    st.rows_mut(6, nv - 6).copy_from(&tau);
    let res = (&st + jc.transpose() * &w - &f).norm() / f.norm().max(f64::MIN_POSITIVE);
    Ok((tau.as_slice().to_vec(), w.as_slice().to_vec(), res))
}

/// Noise levels of a logged trial (standard deviations).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// Contact force components (N).
    pub force: f64,
    /// Contact moment components (N·m).
    pub moment: f64,
    /// Joint torques (N·m).
    pub torque: f64,
    /// Joint-angle sensors (rad), on the logged (measured) angles.
    pub encoder: f64,
    /// IMU orientation (rad): the logged orientation is the true one
    /// times `exp(n)`, `n` with this standard deviation per axis.
    pub imu: f64,
    /// Logged base pose (motion capture): position (m) and orientation
    /// (rad, `R·exp(n)`) with this standard deviation per axis.
    pub base: f64,
    /// Seed.
    pub seed: u64,
}

/// A logged trial: noisy samples and the clean ones they came from.
#[derive(Clone, Debug)]
pub struct Trial {
    /// What the robot logs (noisy torques and wrenches).
    pub samples: Vec<Sample>,
    /// The same without noise.
    pub clean: Vec<Sample>,
    /// Largest relative residual of the true equation of motion.
    pub max_residual: f64,
}

/// Runs `truth` through the excitation and logs it with `noise` (flat
/// contacts: 3 force then 3 moment components per contact).
pub fn log_trial(truth: &Model, exc: &Excitation, noise: &Noise) -> Result<Trial, IdentifyError> {
    let contacts = soles(truth)?;
    let traj = held_feet_trajectory(truth, exc)?;
    let mut g = SplitMix::new(noise.seed);
    let mut samples = Vec::with_capacity(traj.len());
    let mut clean = Vec::with_capacity(traj.len());
    let mut max_residual: f64 = 0.0;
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
            let sd = if i % 6 < 3 { noise.force } else { noise.moment };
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

/// The robot's world orientation of frame `imu` at the true `q`, rotated
/// by the noise `exp(n)` in its own axes, as a quaternion `(x, y, z, w)`.
fn imu_reading(model: &Model, data: &mut Data<f64>, q: &[f64], imu: usize, sd: f64, g: &mut SplitMix) -> [f64; 4] {
    forward_kinematics(model, data, q);
    let m = frame_placement(model, data, imu);
    let n = [sd * g.normal(), sd * g.normal(), sd * g.normal()];
    let (dr, _) = tauforge::engine::configuration::exp_se3(&[0.0; 3], &n);
    tauforge::engine::configuration::rot_to_quat(&tauforge::engine::spatial::mul_mm(&m.rot, &dr))
}

fn imu_frame(model: &Model) -> Result<usize, IdentifyError> {
    model.frame_id("imu").ok_or_else(|| IdentifyError::UnknownFrame {
        model: model.name.clone(),
        frame: "imu".into(),
    })
}

/// The log a robot with sensors `noise` writes of `trial` (log period
/// `dt`): `q` with the joint angles as measured, `θ_true − δ` plus
/// encoder noise, and the base pose as the robot's state estimator gives
/// it (the true one plus `noise.base`: motion capture); the sole
/// placements (held, so those of the first sample); the noisy
/// torques and sole wrenches of the trial; the pelvis IMU's orientation
/// with noise. `measured_joints` names the joints whose torque is
/// measured (`None`: all).
pub fn to_log(
    truth: &TrueRobot,
    trial: &Trial,
    dt: f64,
    noise: &Noise,
    measured_joints: Option<Vec<String>>,
) -> Result<Log, IdentifyError> {
    let model = &truth.model;
    let imu = imu_frame(model)?;
    let mut g = SplitMix::new(noise.seed ^ 0x5E45_0A5E);
    let mut data = Data::<f64>::new(model);
    let mut samples = Vec::with_capacity(trial.samples.len());
    let contacts = soles(model)?;
    let placements = match trial.samples.first() {
        Some(s0) => {
            forward_kinematics(model, &mut data, &s0.q);
            Some(
                contacts
                    .iter()
                    .map(|c| {
                        let m = frame_placement(model, &data, c.frame());
                        let r = tauforge::engine::configuration::rot_to_quat(&m.rot);
                        [m.trans[0], m.trans[1], m.trans[2], r[0], r[1], r[2], r[3]]
                    })
                    .collect(),
            )
        }
        None => None,
    };
    for (k, s) in trial.samples.iter().enumerate() {
        let reading = imu_reading(model, &mut data, &s.q, imu, noise.imu, &mut g);
        let mut q = s.q.clone();
        if noise.base > 0.0 {
            for x in q.iter_mut().take(3) {
                *x += noise.base * g.normal();
            }
            let n = [
                noise.base * g.normal(),
                noise.base * g.normal(),
                noise.base * g.normal(),
            ];
            let (dr, _) = tauforge::engine::configuration::exp_se3(&[0.0; 3], &n);
            let r = tauforge::engine::spatial::quat_to_rot(q[3], q[4], q[5], q[6]);
            let quat = tauforge::engine::configuration::rot_to_quat(&tauforge::engine::spatial::mul_mm(&r, &dr));
            q[3..7].copy_from_slice(&quat);
        }
        for (j, x) in q.iter_mut().skip(7).enumerate() {
            *x -= truth.joint_offsets[j];
            *x += noise.encoder * g.normal();
        }
        samples.push(LogSample {
            t: k as f64 * dt,
            q,
            v: None,
            tau: Some(s.tau.clone()),
            wrenches: Some(
                s.wrenches
                    .chunks(6)
                    .map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]])
                    .collect(),
            ),
            imu: Some(reading),
        });
    }
    Ok(Log {
        contacts: vec!["l_sole".into(), "r_sole".into()],
        measured_joints,
        calibration: Vec::new(),
        samples,
        placements,
        point_contacts: false,
    })
}

/// Ranges of the static calibration poses of [`calibration_poses`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseRanges {
    /// Squat: the floor raised towards the pelvis by up to this (m).
    pub squat: f64,
    /// Pelvis roll and pitch, each uniform in `±tilt` (rad).
    pub tilt: f64,
    /// Common yaw of both (parallel) feet relative to the pelvis (rad).
    pub yaw: f64,
    /// Fore-aft displacement of each foot from its nominal spot (m).
    pub step: f64,
    /// Lateral displacement of each foot, outward, in `[−step_in, step_out]` (m).
    pub step_in: f64,
    /// See `step_in`.
    pub step_out: f64,
}

impl Default for PoseRanges {
    fn default() -> Self {
        PoseRanges {
            squat: 0.12,
            tilt: 0.12,
            yaw: 0.2,
            step: 0.12,
            step_in: 0.02,
            step_out: 0.10,
        }
    }
}

/// Static calibration poses of `model` (true configurations), the
/// lecture's "easily enforced kinematic constraints": both soles flat on
/// one horizontal floor and parallel (same yaw), at different spots — a
/// squat, a sway or lean of the pelvis, one foot stepped forward, back or
/// out and put down flat. Per pose, drawn from `seed`: floor height, pelvis
/// roll and pitch, common foot yaw and each foot's spot (`ranges`); both
/// legs by a 12-D Newton inverse kinematics from knees-bent. A pose is kept
/// when it converges, every joint stays 5° inside its limits, and the
/// whole-body CoM projects inside the support (inside a sole rectangle
/// swept along the segment between the soles, a subset of the convex hull;
/// the sole half-sizes from the `{sole}_{fl,fr,rl,rr}` corner frames). The
/// variety of configurations is what makes the offsets identifiable: with
/// the feet held at one placement (the excitation trials) they are not
/// (see the calibration test).
pub fn calibration_poses(
    model: &Model,
    count: usize,
    seed: u64,
    ranges: &PoseRanges,
) -> Result<Vec<Vec<f64>>, IdentifyError> {
    let contacts = soles(model)?;
    let (fl, fr) = (contacts[0].frame(), contacts[1].frame());
    let names = [
        "hip_yaw",
        "hip_roll",
        "hip_pitch",
        "knee_pitch",
        "ankle_pitch",
        "ankle_roll",
    ];
    let mut legs_q = Vec::new();
    for side in ["l", "r"] {
        for j in names {
            legs_q.push(joint_q(model, &format!("{side}_{j}"))?);
        }
    }
    let legs_v: Vec<usize> = legs_q
        .iter()
        .map(|&iq| joint_body(model, iq).map(|b| b.idx_v).unwrap_or(0))
        .collect();
    let mut q0 = model.neutral();
    for side in ["l", "r"] {
        q0[joint_q(model, &format!("{side}_hip_pitch"))?] = -0.12;
        q0[joint_q(model, &format!("{side}_knee_pitch"))?] = 0.24;
        q0[joint_q(model, &format!("{side}_ankle_pitch"))?] = -0.12;
    }
    let mut data = Data::<f64>::new(model);
    forward_kinematics(model, &mut data, &q0);
    let (l0, r0) = (frame_placement(model, &data, fl), frame_placement(model, &data, fr));
    // Sole half-sizes from the corner frames.
    let mut half = [f64::MAX; 2];
    for (sole, base) in [("l_sole", &l0), ("r_sole", &r0)] {
        let (mut hx, mut hy) = (0.0f64, 0.0f64);
        for c in ["fl", "fr", "rl", "rr"] {
            let id = model
                .frame_id(&format!("{sole}_{c}"))
                .ok_or_else(|| IdentifyError::UnknownFrame {
                    model: model.name.clone(),
                    frame: format!("{sole}_{c}"),
                })?;
            let p = frame_placement(model, &data, id);
            let d = mul_mtv(&base.rot, &sub3(&p.trans, &base.trans));
            hx = hx.max(d[0].abs());
            hy = hy.max(d[1].abs());
        }
        half = [half[0].min(hx), half[1].min(hy)];
    }
    let mut g = SplitMix::new(seed);
    let mut out = Vec::with_capacity(count);
    let mut jbuf = vec![0.0; 6 * model.nv];
    let mut attempts = 0;
    while out.len() < count {
        attempts += 1;
        if attempts > 50 * count + 100 {
            return Err(IdentifyError::Synthetic(format!(
                "only {} of {count} calibration poses found in {attempts} attempts",
                out.len()
            )));
        }
        let floor = l0.trans[2] + g.uniform(0.0, ranges.squat);
        let rp = tauforge::model::pose::rpy_to_rot([
            g.uniform(-ranges.tilt, ranges.tilt),
            g.uniform(-ranges.tilt, ranges.tilt),
            0.0,
        ]);
        let rf = tauforge::model::pose::rpy_to_rot([0.0, 0.0, g.uniform(-ranges.yaw, ranges.yaw)]);
        let spot = |g: &mut SplitMix, p: &[f64; 3], out_sign: f64| {
            [
                p[0] + g.uniform(-ranges.step, ranges.step),
                p[1] + out_sign * g.uniform(-ranges.step_in, ranges.step_out),
                floor,
            ]
        };
        let targets = [
            Se3 {
                rot: rf,
                trans: spot(&mut g, &l0.trans, 1.0),
            },
            Se3 {
                rot: rf,
                trans: spot(&mut g, &r0.trans, -1.0),
            },
        ];
        let mut q = q0.clone();
        q[3..7].copy_from_slice(&tauforge::engine::configuration::rot_to_quat(&rp));
        let mut converged = false;
        for _ in 0..40 {
            forward_kinematics(model, &mut data, &q);
            let mut e = DVector::zeros(12);
            for (s, (f, t)) in [fl, fr].iter().zip(&targets).enumerate() {
                let cur = frame_placement(model, &data, *f);
                let dr = mul_mtm(&cur.rot, &t.rot);
                let dp = mul_mtv(&cur.rot, &sub3(&t.trans, &cur.trans));
                let (ev, ew) = log_se3(&dr, &dp);
                for k in 0..3 {
                    e[6 * s + k] = ev[k];
                    e[6 * s + 3 + k] = ew[k];
                }
            }
            if e.amax() < 1e-12 {
                converged = true;
                break;
            }
            let mut jac = DMatrix::zeros(12, 12);
            for (s, f) in [fl, fr].iter().enumerate() {
                frame_jacobian(model, &mut data, &q, *f, ReferenceFrame::Local, &mut jbuf);
                let full = DMatrix::from_row_slice(6, model.nv, &jbuf);
                for (c, &iv) in legs_v.iter().enumerate() {
                    jac.view_mut((6 * s, c), (6, 1)).copy_from(&full.column(iv));
                }
            }
            let Some(step) = jac.lu().solve(&e) else {
                break;
            };
            let scale = (0.3 / step.amax()).min(1.0);
            for (c, &iq) in legs_q.iter().enumerate() {
                q[iq] += scale * step[c];
            }
        }
        if !converged {
            continue;
        }
        let margin = 5f64.to_radians();
        let inside = legs_q.iter().all(
            |&iq| match joint_body(model, iq).map(|b| (b.limits.lower, b.limits.upper)) {
                Some((Some(lo), Some(hi))) => q[iq] > lo + margin && q[iq] < hi - margin,
                _ => true,
            },
        );
        if !inside {
            continue;
        }
        // Static balance: CoM inside the swept sole rectangle.
        let c = tauforge::engine::com::center_of_mass(model, &mut data, &q);
        let (pl, pr) = (&targets[0].trans, &targets[1].trans);
        let cl = mul_mtv(&rf, &sub3(&c, pl));
        let d = mul_mtv(&rf, &sub3(pr, pl));
        let balanced = (0..=20).any(|k| {
            let s = k as f64 / 20.0;
            (cl[0] - s * d[0]).abs() < half[0] - 0.02 && (cl[1] - s * d[1]).abs() < half[1] - 0.01
        });
        if !balanced {
            continue;
        }
        out.push(q);
    }
    Ok(out)
}

/// The calibration entries a robot with sensors `noise` logs at the static
/// true poses `poses`: measured joint angles `θ_true − δ` plus encoder
/// noise, and the pelvis IMU orientation with noise.
pub fn calibration_log(
    truth: &TrueRobot,
    poses: &[Vec<f64>],
    noise: &Noise,
) -> Result<Vec<CalibrationPose>, IdentifyError> {
    let model = &truth.model;
    let imu = imu_frame(model)?;
    let mut g = SplitMix::new(noise.seed ^ 0xCA11_B4A7);
    let mut data = Data::<f64>::new(model);
    let mut out = Vec::with_capacity(poses.len());
    for q in poses {
        let reading = imu_reading(model, &mut data, q, imu, noise.imu, &mut g);
        let joints = q[7..]
            .iter()
            .zip(&truth.joint_offsets)
            .map(|(x, d)| x - d + noise.encoder * g.normal())
            .collect();
        out.push(CalibrationPose { joints, imu: reading });
    }
    Ok(out)
}

/// Centre of pressure `(x, y)` in the sole frame of a sole wrench
/// `[f; n]` about the sole origin, and its normal force: `x = −n_y/f_z`,
/// `y = n_x/f_z`.
pub fn cop(w: &[f64]) -> ([f64; 2], f64) {
    let fz = w[2];
    ([-w[4] / fz, w[3] / fz], fz)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibration::{calibrate, CalibrationProblem, CalibrationSample};
    use crate::estimate::{bounded, results_table, rms_error, tsvd, Bounds, Factored, Method, Symmetry};
    use crate::log::to_samples;
    use crate::partial::{stack, ForceSplit, Projected};
    use crate::regressor::{com_of, parameters, tests::humanoid, with_parameters, ParamLayout};

    const NOISE: Noise = Noise {
        force: 2.0,
        moment: 0.2,
        torque: 0.2,
        encoder: 2e-5,
        imu: 1.7e-4,
        base: 0.0,
        seed: 0,
    };

    fn short(seed: u64) -> Excitation {
        Excitation {
            duration: 4.0,
            ..Excitation::trial(seed)
        }
    }

    #[test]
    fn synthetic_true_robot_heavier_shifted_symmetric() {
        let cad = humanoid();
        let truth = true_robot(&cad, 1, 0.02);
        let ratio = truth.model.total_mass() / cad.total_mass();
        println!(
            "synthetic: CAD {:.2} kg, truth {:.2} kg (×{ratio:.3})",
            cad.total_mass(),
            truth.model.total_mass()
        );
        assert!((1.35..1.65).contains(&ratio), "{ratio}");
        let (lo, hi) = truth
            .mass_scale
            .iter()
            .fold((f64::MAX, 0.0f64), |(l, h), &s| (l.min(s), h.max(s)));
        assert!(hi - lo > 0.2, "uneven scaling: [{lo}, {hi}]");
        let layout = ParamLayout::new(&cad, false);
        let sym = Symmetry::new(&cad, &layout);
        let phi = parameters(&truth.model, &layout);
        let back = &sym.t * sym.reduce(&phi);
        assert!(
            (&back - &phi).norm() < 1e-9 * phi.norm(),
            "truth is left/right symmetric"
        );
        for (b, body) in truth.model.bodies.iter().enumerate() {
            let (c, c0) = (body.inertia.com().unwrap(), cad.bodies[b].inertia.com().unwrap());
            let d = (0..3).map(|k| (c[k] - c0[k]).abs()).fold(0.0, f64::max);
            assert!(d <= 0.02 + 1e-12);
            let ev = tauforge::model::pose::sym3_eigenvalues(&body.inertia.inertia_com());
            assert!(ev.iter().all(|&e| e > 0.0), "{}: {ev:?}", body.link_name);
        }
    }

    #[test]
    fn synthetic_trajectory_holds_feet_cop_inside() {
        let cad = humanoid();
        let truth = true_robot(&cad, 1, 0.02);
        let exc = short(3);
        let traj = held_feet_trajectory(&truth.model, &exc).unwrap();
        let contacts = soles(&truth.model).unwrap();
        let mut data = Data::<f64>::new(&truth.model);
        forward_kinematics(&truth.model, &mut data, &traj[0].0);
        let p0: Vec<Se3<f64>> = contacts
            .iter()
            .map(|c| frame_placement(&truth.model, &data, c.frame()))
            .collect();
        let (mut max_pose, mut max_jv, mut max_cop, mut min_fz, mut max_res) =
            (0.0f64, 0.0f64, [0.0f64; 2], f64::MAX, 0.0f64);
        let mut max_vel = 0.0f64;
        for (q, v, a) in &traj {
            forward_kinematics(&truth.model, &mut data, q);
            for (c, p) in contacts.iter().zip(&p0) {
                let m = frame_placement(&truth.model, &data, c.frame());
                for i in 0..3 {
                    max_pose = max_pose.max((m.trans[i] - p.trans[i]).abs());
                    for j in 0..3 {
                        max_pose = max_pose.max((m.rot[i][j] - p.rot[i][j]).abs());
                    }
                }
            }
            let (mut jc, mut drift) = (Vec::new(), Vec::new());
            contact_jacobian(&truth.model, &mut data, q, v, &contacts, &mut jc, &mut drift);
            let jc = DMatrix::from_row_slice(12, truth.model.nv, &jc);
            let vv = DVector::from_column_slice(v);
            max_jv = max_jv.max((&jc * &vv).amax());
            max_vel = max_vel.max(vv.rows(6, truth.model.nv - 6).amax());
            let (_, w, res) = contact_split(&truth.model, q, v, a, &contacts).unwrap();
            max_res = max_res.max(res);
            for c in 0..2 {
                let (p, fz) = cop(&w[6 * c..6 * c + 6]);
                min_fz = min_fz.min(fz);
                max_cop[0] = max_cop[0].max(p[0].abs());
                max_cop[1] = max_cop[1].max(p[1].abs());
            }
        }
        println!(
            "synthetic trajectory: {} samples, sole drift {max_pose:.1e}, max |J_c v| {max_jv:.1e} m/s (max joint rate {max_vel:.2} rad/s), \
             EOM residual {max_res:.1e}, min f_z {min_fz:.1} N, max |CoP| ({:.3}, {:.3}) m",
            traj.len(),
            max_cop[0],
            max_cop[1]
        );
        assert!(max_pose < 1e-9, "soles held: {max_pose}");
        assert!(
            max_jv < 1e-2 * max_vel.max(1e-3),
            "constraint-consistent to O(dt²): {max_jv}"
        );
        assert!(max_res < 1e-9);
        assert!(min_fz > 20.0, "unilateral: {min_fz}");
        // Sole half-sizes of humanoid38 (corner frames at ±0.1235, ±0.04675).
        assert!(max_cop[0] < 0.1235 && max_cop[1] < 0.04675, "{max_cop:?}");
    }

    struct Setup {
        cad: Model,
        truth: TrueRobot,
        layout: ParamLayout,
        train: Projected,
        held_out: Vec<Projected>,
        held_out_q: Vec<Vec<f64>>,
        noise_rms: Vec<f64>,
        /// The same sets from the logs left uncalibrated.
        uncalibrated: Vec<Projected>,
    }

    /// Half window of the filtered differentiation of the logged angles.
    const HALF_WINDOW: usize = 3;

    /// The robot's logs of `exc` (measured angles with the offsets, the
    /// pelvis IMU, noisy forces), calibrated from 40 designed static poses,
    /// differentiated and projected: the workflow of `tauforge identify`.
    fn setup(split_of: impl Fn(&Model) -> ForceSplit, exc: &[Excitation]) -> Setup {
        let cad = humanoid();
        let truth = true_robot(&cad, 1, 0.02);
        let layout = ParamLayout::new(&cad, false);
        let split = split_of(&cad);
        let problem = CalibrationProblem::for_feet(&cad, "imu", ["l_sole", "r_sole"]).unwrap();
        let poses = calibration_poses(&truth.model, 40, 3, &PoseRanges::default()).unwrap();
        let cal: Vec<CalibrationSample> = calibration_log(&truth, &poses, &NOISE)
            .unwrap()
            .into_iter()
            .map(|c| CalibrationSample::from_imu(c.joints, c.imu, "pose").unwrap())
            .collect();
        let c = calibrate(&cad, &problem, &cal, 1e3).unwrap();
        let worst_offset = problem
            .unknowns
            .iter()
            .zip(&c.offsets)
            .map(|(&iq, d)| (d - truth.joint_offsets[iq - 7]).abs().to_degrees())
            .fold(0.0, f64::max);
        println!(
            "calibration from 40 poses: cost {:.3e} → {:.3e}, worst offset error {worst_offset:.4}°",
            c.cost_before, c.cost_after
        );
        assert!(worst_offset < 0.2);
        let mut sets = Vec::new();
        let mut uncalibrated = Vec::new();
        let mut noise_rms = Vec::new();
        let mut held_out_q = Vec::new();
        for (k, e) in exc.iter().enumerate() {
            let noise = Noise {
                seed: 100 + k as u64,
                ..NOISE
            };
            let trial = log_trial(&truth.model, e, &noise).unwrap();
            let raw = to_log(&truth, &trial, e.dt, &noise, None).unwrap();
            let mut log = raw.clone();
            for smp in log.samples.iter_mut() {
                for (i, &iq) in problem.unknowns.iter().enumerate() {
                    smp.q[iq] += c.offsets[i];
                }
            }
            let (samples, _) = to_samples(&cad, &log, HALF_WINDOW, "synthetic").unwrap();
            let (raw_samples, _) = to_samples(&cad, &raw, HALF_WINDOW, "synthetic").unwrap();
            let n = trial.samples.len();
            let window = HALF_WINDOW..n - HALF_WINDOW;
            // Injected force noise, projected: noisy minus clean forces at
            // the true configurations.
            let noisy_f = stack(&cad, &layout, &split, &trial.samples[window.clone()]).unwrap();
            let clean = stack(&cad, &layout, &split, &trial.clean[window.clone()]).unwrap();
            let d = &noisy_f.b - &clean.b;
            noise_rms.push((d.norm_squared() / d.len() as f64).sqrt());
            if k > 0 {
                held_out_q.extend(trial.samples.iter().step_by(10).map(|x| x.q.clone()));
            }
            sets.push(stack(&cad, &layout, &split, &samples).unwrap());
            uncalibrated.push(stack(&cad, &layout, &split, &raw_samples).unwrap());
        }
        let train = sets.remove(0);
        Setup {
            cad,
            truth,
            layout,
            train,
            held_out: sets,
            held_out_q,
            noise_rms,
            uncalibrated,
        }
    }

    /// `‖V_kᵀ e_i‖²` per parameter: the share of parameter `i` in the
    /// directions kept at `max_cond` (1 = strictly identifiable).
    fn identifiability(f: &Factored, max_cond: f64, n: usize) -> Vec<f64> {
        let vk = f.kept_directions(max_cond);
        (0..n).map(|i| vk.row(i).norm_squared()).collect()
    }

    /// Tolerance of "identifiable": a parameter `i` counts when
    /// `‖V_kᵀ e_i‖² ≥ 1 − IDENT_TOL`, i.e. at most √1e-3 ≈ 3 % of its unit
    /// direction lies outside the directions kept at the maximum condition
    /// number (so at most 3 % of the prior's error there reaches it).
    const IDENT_TOL: f64 = 1e-3;

    /// What held-feet data of humanoid38 cannot recover: no single body's
    /// mass direction is near the kept subspace. The best score
    /// `‖V_kᵀe_m‖²` is 0.268 (the forearms) at condition number 1e3, so
    /// the "identifiable" set is empty; this bound asserts that claim (the
    /// docs state it), and fails if the data start identifying a body.
    const HUMANOID38_BEST_MASS_SCORE: f64 = 0.3;

    /// Compares an estimate with the truth. What it can recover, asserted:
    /// total mass within 1 %, the kept directions as a whole within 25 %,
    /// the whole-body CoM over held-out poses within `com_tol` (`None`:
    /// printed only), held-out force residuals within 1.1× the injected
    /// noise's. What it cannot: individual body masses — every mass's
    /// identifiability score is below `max_mass_score` (then the
    /// "identifiable" set is empty and asserted to be); with
    /// `max_mass_score ≥ 1 − IDENT_TOL` the set must be non-empty and its
    /// masses within 25 %, their identifiable CoM components within 10 mm
    /// (a check over an empty set fails).
    fn check_against_truth(
        s: &Setup,
        phi: &DVector<f64>,
        f: &Factored,
        max_cond: f64,
        what: &str,
        com_tol: Option<f64>,
        max_mass_score: f64,
    ) {
        let l = &s.layout;
        let tm: f64 = (0..l.nbodies).map(|b| phi[l.mass(b)]).sum();
        let tm_true = s.truth.model.total_mass();
        let score = identifiability(f, max_cond, l.len());
        let phi_true = parameters(&s.truth.model, l);
        let name = |b: usize| s.cad.bodies[b].link_name.clone();
        // Link masses and CoM components whose own direction lies in the
        // kept subspace (IDENT_TOL): the ones counted as identifiable.
        let (mut qualify, mut worst_m, mut nc, mut worst_c) = (Vec::new(), 0.0f64, 0, 0.0f64);
        for b in 0..l.nbodies {
            if score[l.mass(b)] >= 1.0 - IDENT_TOL {
                qualify.push(name(b));
                let e = (phi[l.mass(b)] - phi_true[l.mass(b)]).abs() / phi_true[l.mass(b)];
                worst_m = worst_m.max(e);
                for k in 0..3 {
                    if score[l.h(b, k)] >= 1.0 - IDENT_TOL {
                        nc += 1;
                        let c = com_of(l, phi, b).expect("identifiable mass is positive");
                        let ct = com_of(l, &phi_true, b).unwrap();
                        worst_c = worst_c.max((c[k] - ct[k]).abs());
                    }
                }
            }
        }
        let mut by_score: Vec<usize> = (0..l.nbodies).collect();
        by_score.sort_by(|&a, &b| score[l.mass(b)].total_cmp(&score[l.mass(a)]));
        let best: Vec<String> = by_score
            .iter()
            .take(3)
            .map(|&b| format!("{} {:.3}", name(b), score[l.mass(b)]))
            .collect();
        // The kept directions themselves: estimate and truth projected on
        // V_k, as a whole and per link mass (e_mᵀ V_k V_kᵀ (φ̂ − φ), the
        // identifiable part of each mass error, relative to the true mass).
        let vk = f.kept_directions(max_cond);
        let dk = vk.transpose() * (phi - &phi_true);
        let kept_err = dk.norm() / (vk.transpose() * &phi_true).norm();
        let pd = &vk * &dk;
        let (mut worst_pm, mut worst_pm_link) = (0.0f64, String::new());
        for b in 0..l.nbodies {
            let e = pd[l.mass(b)].abs() / phi_true[l.mass(b)];
            if e > worst_pm {
                worst_pm = e;
                worst_pm_link = name(b);
            }
        }
        // Whole-body CoM of the identified model over the held-out poses.
        let ident = with_parameters(&s.cad, l, phi).unwrap();
        let (mut di, mut dt) = (Data::<f64>::new(&ident), Data::<f64>::new(&s.truth.model));
        let mut worst_com = 0.0f64;
        for q in &s.held_out_q {
            let ci = tauforge::engine::com::center_of_mass(&ident, &mut di, q);
            let ct = tauforge::engine::com::center_of_mass(&s.truth.model, &mut dt, q);
            worst_com = worst_com.max((0..3).map(|k| (ci[k] - ct[k]).abs()).fold(0.0, f64::max));
        }
        let held: Vec<f64> = s.held_out.iter().map(|p| rms_error(p, phi)).collect();
        println!(
            "{what}: total mass {tm:.3} kg vs true {tm_true:.3} (CAD {:.3}), err {:.4} %; kept {} of {} directions, \
             their relative error {:.2e}, kept-subspace part of the link-mass errors up to {:.2} % ({worst_pm_link}; not a per-link accuracy: the kept directions mix links); whole-body CoM err on \
             held-out poses {:.2} mm; identifiable (‖V_kᵀe_i‖² ≥ 1 − {IDENT_TOL:e}): {} link masses {qualify:?} (worst {:.2} %; \
             best scores {best:?}), {nc} CoM components (worst {:.2} mm); held-out RMS {held:.3?} vs noise RMS {:.3?}",
            s.cad.total_mass(),
            100.0 * (tm - tm_true).abs() / tm_true,
            vk.ncols(),
            l.len(),
            kept_err,
            100.0 * worst_pm,
            1e3 * worst_com,
            qualify.len(),
            100.0 * worst_m,
            1e3 * worst_c,
            &s.noise_rms[1..]
        );
        assert!((tm - tm_true).abs() < 0.01 * tm_true, "total mass within 1 %");
        // Loose: the weakest kept directions (σ down to σ_max/κ) carry the
        // noise amplified by up to κ and the error of the inertias held at
        // the CAD values.
        assert!(kept_err < 0.25, "kept directions: {kept_err}");
        if let Some(tol) = com_tol {
            assert!(worst_com < tol, "whole-body CoM within {tol} m: {worst_com}");
        }
        let best_score = (0..l.nbodies).map(|b| score[l.mass(b)]).fold(0.0, f64::max);
        if max_mass_score < 1.0 - IDENT_TOL {
            assert!(
                best_score < max_mass_score && qualify.is_empty(),
                "no body mass identifiable: best score {best_score} (bound {max_mass_score}), {qualify:?}"
            );
        } else {
            assert!(!qualify.is_empty(), "a check over no identifiable body");
            assert!(worst_m < 0.25, "identifiable masses within 25 %: {worst_m}");
            assert!(worst_c < 0.010, "identifiable CoMs within 10 mm: {worst_c}");
        }
        for (h, n) in held.iter().zip(&s.noise_rms[1..]) {
            assert!(*h <= 1.1 * n, "held-out error {h} > 1.1 × noise {n}");
        }
    }

    /// The score can say "identifiable" and "not": on a regressor that sees
    /// parameter 0 alone and parameters 1, 2 only through their sum, 0
    /// scores 1 and 1, 2 score 0.5 each (so the humanoid38 bound above is
    /// not met by a score that is always 0).
    #[test]
    fn synthetic_identifiability_score_separates_seen_and_unseen() {
        let a = DMatrix::from_row_slice(4, 3, &[1.0, 0.0, 0.0, 2.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0]);
        let b = DVector::from_column_slice(&[1.0, 2.0, 3.0, 4.0]);
        let f = Factored::new(&a, &b).unwrap();
        let score = identifiability(&f, 1e3, 3);
        assert!((score[0] - 1.0).abs() < 1e-9, "{score:?}");
        assert!(
            (score[1] - 0.5).abs() < 1e-9 && (score[2] - 0.5).abs() < 1e-9,
            "{score:?}"
        );
    }

    fn legs(model: &Model) -> ForceSplit {
        ForceSplit::with_joints(model, soles(model).unwrap(), |n| {
            ["hip", "knee", "ankle"].iter().any(|k| n.contains(k))
        })
    }

    fn trials() -> Vec<Excitation> {
        vec![Excitation::trial(11), Excitation::trial(12), Excitation::trial(13)]
    }

    #[test]
    fn synthetic_identify_legs_measured() {
        let s = setup(legs, &trials());
        let prior = parameters(&s.cad, &s.layout);
        let f = Factored::new(&s.train.a, &s.train.b).unwrap();
        println!(
            "regressor {}×{}, condition number {:.3e}",
            s.train.a.nrows(),
            s.train.a.ncols(),
            f.condition_number()
        );
        let fit = tsvd(&f, 1e3, Some(&prior)).unwrap();
        check_against_truth(
            &s,
            &fit.phi,
            &f,
            1e3,
            "legs measured, least squares (prior CAD), cond 1e3",
            None,
            HUMANOID38_BEST_MASS_SCORE,
        );
        let bounds = Bounds::from_prior(&s.cad, &s.layout, 0.05, 3.0, 0.3);
        let g = bounded(&f, &bounds, 1e3, &prior).unwrap();
        println!("gradient: {} iterations, {} at bounds", g.iterations, g.active);
        check_against_truth(
            &s,
            &g.phi,
            &f,
            1e3,
            "legs measured, gradient, cond 1e3",
            Some(0.005),
            HUMANOID38_BEST_MASS_SCORE,
        );
        // The same from the uncalibrated logs: the offsets bias the fit.
        let fu = Factored::new(&s.uncalibrated[0].a, &s.uncalibrated[0].b).unwrap();
        let gu = bounded(&fu, &bounds, 1e3, &prior).unwrap();
        let held_cal: Vec<f64> = s.held_out.iter().map(|p| rms_error(p, &g.phi)).collect();
        let held_unc: Vec<f64> = s.uncalibrated[1..].iter().map(|p| rms_error(p, &gu.phi)).collect();
        println!("held-out RMS, calibrated {held_cal:.3?} vs uncalibrated logs {held_unc:.3?}");
        for (c, u) in held_cal.iter().zip(&held_unc) {
            assert!(c < u, "calibration must help: {c} vs {u}");
        }
        let sym = Symmetry::new(&s.cad, &s.layout);
        let held: Vec<&Projected> = s.held_out.iter().collect();
        let table = results_table(
            &s.layout,
            &s.train,
            &held,
            &prior,
            &bounds,
            None,
            &sym,
            &[1e6, 1e3, 1e2],
        )
        .unwrap();
        println!("{}", table.markdown());
        for e in &table.entries {
            if e.method == Method::Gradient {
                assert!(
                    e.negative_mass.is_none(),
                    "bounded estimates never have negative masses"
                );
            }
        }
        let e = table.get(Method::Gradient, true, 1e3).unwrap();
        for (h, n) in e.errors[1..].iter().zip(&s.noise_rms[1..]) {
            assert!(*h <= 1.1 * n, "symmetric gradient held-out {h} vs noise {n}");
        }
    }

    /// Issue 17's second item on humanoid38: logs at 500 Hz with 1e-4 rad
    /// encoder noise and a motion-capture base pose (1e-4 m, 1e-4 rad). The old default half window of 3 samples passes the
    /// differentiated noise into θ̈ (cut-off ~100 Hz) and biases the total
    /// mass; the window from the default 4 Hz cut-off does not.
    #[test]
    fn synthetic_differentiation_window_follows_the_sampling_rate() {
        use crate::log::{half_window_for_cutoff, second_derivative_cutoff, DEFAULT_CUTOFF_HZ};
        let cad = humanoid();
        let mut truth = true_robot(&cad, 1, 0.02);
        truth.joint_offsets.iter_mut().for_each(|x| *x = 0.0);
        let exc = Excitation {
            duration: 6.0,
            dt: 0.002,
            substeps: 2,
            ..Excitation::trial(11)
        };
        let noise = Noise {
            encoder: 1e-4,
            base: 1e-4,
            seed: 9,
            ..NOISE
        };
        let trial = log_trial(&truth.model, &exc, &noise).unwrap();
        let log = to_log(&truth, &trial, exc.dt, &noise, None).unwrap();
        let t: Vec<f64> = log.samples.iter().map(|s| s.t).collect();
        let auto = half_window_for_cutoff(&t, DEFAULT_CUTOFF_HZ, "synthetic").unwrap();
        let at50 = half_window_for_cutoff(
            &[0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.14, 0.16, 0.18, 0.2],
            DEFAULT_CUTOFF_HZ,
            "x",
        )
        .unwrap();
        let layout = ParamLayout::new(&cad, false);
        let prior = parameters(&cad, &layout);
        let split = legs(&cad);
        let bounds = Bounds::from_prior(&cad, &layout, 0.05, 3.0, 0.3);
        let total_mass_error = |k: usize| {
            let (samples, _) = to_samples(&cad, &log, k, "synthetic").unwrap();
            let p = stack(&cad, &layout, &split, &samples).unwrap();
            let f = Factored::new(&p.a, &p.b).unwrap();
            let g = bounded(&f, &bounds, 1e3, &prior).unwrap();
            let tm: f64 = (0..layout.nbodies).map(|b| g.phi[layout.mass(b)]).sum();
            (tm - truth.model.total_mass()).abs() / truth.model.total_mass()
        };
        let (e3, ea) = (total_mass_error(3), total_mass_error(auto));
        println!(
            "synthetic differentiation at 500 Hz, encoders 1e-4 rad, base 1e-4 m / rad: half window 3 (cut-off {:.1} Hz) total mass error {:.2} %; \
             half window {auto} from the {DEFAULT_CUTOFF_HZ} Hz cut-off ({:.2} Hz) {:.3} %; at 50 Hz the cut-off gives half window {at50}",
            second_derivative_cutoff(3, exc.dt),
            100.0 * e3,
            second_derivative_cutoff(auto, exc.dt),
            100.0 * ea
        );
        assert!(second_derivative_cutoff(auto, exc.dt) <= DEFAULT_CUTOFF_HZ);
        assert!(second_derivative_cutoff(auto - 1, exc.dt) > DEFAULT_CUTOFF_HZ);
        assert!(ea < 0.01, "total mass within 1 % with the chosen window: {ea}");
        assert!(e3 > 0.01, "the old default is biased by the noise: {e3}");
    }

    #[test]
    fn synthetic_identify_base_only() {
        let s = setup(|m| ForceSplit::base_only(m, soles(m).unwrap()), &trials());
        let prior = parameters(&s.cad, &s.layout);
        let f = Factored::new(&s.train.a, &s.train.b).unwrap();
        println!(
            "base-only regressor {}×{}, condition number {:.3e}",
            s.train.a.nrows(),
            s.train.a.ncols(),
            f.condition_number()
        );
        let bounds = Bounds::from_prior(&s.cad, &s.layout, 0.05, 3.0, 0.3);
        let g = bounded(&f, &bounds, 1e3, &prior).unwrap();
        check_against_truth(
            &s,
            &g.phi,
            &f,
            1e3,
            "base only, gradient, cond 1e3",
            Some(0.005),
            HUMANOID38_BEST_MASS_SCORE,
        );
    }
}
