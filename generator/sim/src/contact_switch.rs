//! The `contact-switch` scenario: from double to single support and back
//! with the gain table's contact sets (the lecture's "Combine Multiple
//! Controllers": manually designed nominal poses and contact constraints,
//! one controller each, handed over in sequence).
//!
//! **Poses.** The double-support entry (the table's first) and a
//! single-support entry on its anchor foot. A config without a
//! single-support set (humanoid38, talos_reduced) gets one for the run
//! ([`single_support_config`]): the set `single` of the anchor contact and
//! the pose `single_stand`, the IK pose with both feet where they stand,
//! the base upright (free in height) and the CoM above the anchor sole's origin,
//! re-designed by the same LQR design as the config's other poses.
//!
//! **Stance-ankle weight.** Every design of the run (the example configs
//! are unchanged) weights the torques of the stance foot's ankle, the two
//! joints nearest its sole, by [`STANCE_ANKLE_R`] × r. With the uniform
//! r the single-support entry does not hold its own nominal pose in the
//! simulator (measured, 3 s from its q₀ at rest, table τ₀): its stance
//! ankle saturates at the effort limit and the sole chatters on the
//! compliant ground (corner loads of thousands of newtons), sliding 1 cm
//! in 0.09 s on lower_body16 and putting the CoP on the edge at 0.85 s on
//! humanoid38. The LQR assumes a rigid contact, where any ankle torque is
//! available; the factor makes it balance with the hip and the rest of the
//! body instead. 100: both hold (CoM drift 0.14 mm and 0.36 mm); 30:
//! lower_body16 holds, humanoid38 tilts 30° at 0.21 s (test
//! `contact_switch_single_support_entry_holds_its_pose`); 3 and 10 on
//! both feet's ankles fell on both robots.
//!
//! **Timeline** (s): settle to 0.5; weight shift 0.5–3.5 (reference from
//! the double pose to the single-support IK pose, both feet held, under the
//! double-support gains); hand-over 3.5–3.8 (the gains blend min-jerk from
//! the double to the single entry while the swing foot's floor share goes
//! to zero); swing foot up [`LIFT_HEIGHT`] 3.8–4.3, held to 5.3, down to
//! 5.8 (single law, reference: the IK pose with the swing sole raised, the
//! CoM kept above the stance sole, the base upright; feed-forward: the
//! stance foot's static inverse dynamics of it); shift back 5.8–8.8 with
//! the hand-over back 5.8–6.1; hold to 10.3.
//!
//! **Feed-forward of the shift** ([`super::feedforward::distributed_feedforward`]):
//! the inverse dynamics of the reference (q, v, a: the path's tangent and
//! curvature with the min-jerk ṡ, s̈) with both feet, the contact forces
//! closest to a prescribed split, the swing foot's share of the weight by
//! the lever rule ([`swing_share`]: ½ → 0 as the CoM moves above the stance
//! sole), floored at [`SWING_FLOOR`] under the double-support law. It
//! replaces the minimum-‖τ‖ blend of the two entries' inverse dynamics,
//! with which humanoid38 slid a sole 0.37 s into the shift and lower_body16
//! and talos_reduced rolled the unloading sole's CoP onto its edge
//! (measured).
//!
//! **Measured before this version** (2 s shift, static feed-forward,
//! uniform r, the hand-over a switch at the lift): as the swing foot
//! unloads to ~5 % its CoP goes to the inner/toe corner and the foot
//! pivots and slides (lower_body16 2.42 s) or the law goes unstable
//! (humanoid38 2.05 s, talos_reduced 1.99 s), before the hand-over; the
//! static feed-forward leaves the CoM up to 7.5 mm behind the reference
//! (humanoid38) as the shift decelerates. A hand-over by the swing load
//! during the shift (blends starting at 0.12–0.30 of the weight, done
//! at 0.10–0.20) fell earlier on all three (1.61–2.41 s, a sole sliding
//! under the single law), and so did (earlier measurement) an inset
//! stance load point ([`INSET`] 0.5). A 3 s shift with the static feed-forward reached the
//! hand-over only on lower_body16 and fell there; the dynamic feed-forward
//! with a 2 s shift fell at 0.80 s on humanoid38.
//!
//! **Measured now** (`tauforge simulate CONFIG --scenario contact-switch`):
//! the shift and the hand-over pass on all three robots, the single law
//! lifts the swing foot (max lift 3.4 and 3.0 cm on humanoid38 and
//! talos_reduced, the 2 cm reference overshot; peak CoM error over the run
//! 6.0 and 1.9 mm), but none completes: humanoid38's swing foot oscillates
//! in the air up to 13 cm from its start (period ≈ 0.8 s, lightly damped;
//! probably the single law balancing with the free leg) and lands 10.8 cm
//! off (fall at 5.85 s); talos_reduced's lands 8 mm off on its inner edge and slides as
//! it reloads (6.07 s); lower_body16 tilts 30° during the lift (4.21 s, the
//! swing foot 17 cm up). With the stance-ankle factor 30 instead of 100
//! talos_reduced completes (final CoM error 2.1 mm, ‖θ̇‖∞ 0.002 rad/s,
//! touchdown 6.4 mm off) but humanoid38 falls at the hand-over (3.84 s)
//! and its single-support entry does not hold its pose (above); 20, 40,
//! 50, 70, 150 and 300 complete none.
//!
//! **With the contact-wrench cost** (`q_slide`, [`tauforge::control::wrench`]):
//! talos_reduced's example config (`q_slide = 3e6`) completes the switch
//! (no fall, swing sole up 34.5 mm, peak CoM error 6.9 mm, final 0.5 mm;
//! test `contact_switch_talos_reduced_completes`); humanoid38 (`5e4`)
//! still falls at 5.85 s (the swing sole lands 11.8 cm off and slides;
//! 12.0 cm with the ankle-roll weight ×30 in `r_joints`; measured also
//! with the whole config's `q_slide` = 3e5, 1e6 (13.2, 12.8 cm), `q_vel`
//! = 0.03, 0.1 (12.0 cm) and the swing hip/knee torque weights (every
//! pose) ×0.1 (12.6 cm), all falling at 5.85 s; `q_slide` = 3e6 falls at
//! 3.56 s, swing hip/knee ×10 at 5.20 s). The trace ([`ContactSwitch::trace`],
//! `tauforge simulate --trace`; ×30 config): the swing sole's horizontal
//! offset from its start is 1.4 mm at the lift (3.8 s), 23 mm at 3.9 s, 119 mm at 4.2 s, back to
//! 10 mm at 4.6 s, 113 mm at 4.9 s, 9 mm at 5.4 s, 113 mm at the
//! touch-down (5.8 s), with the CoM's x error swinging ±3.5 mm
//! with it: the oscillation starts at the lift, before the hold.
//!
//! **Completed:** no fall (the swing foot exempt from the lift to 0.05 s
//! after the touch-down) and at the end the CoM within
//! [`super::scenario::COM_TOL`] of nominal and ‖θ̇‖∞ <
//! [`super::scenario::JOINT_RATE_TOL`].

use super::feedforward::{distributed_feedforward, inverse_dynamics_feedforward};
use super::integrator::{SimError, SimOptions};
use super::reference::{com_of, min_jerk, path, placements, solve_pose, PoseFamily, Targets};
use super::scenario::{feet_of, COM_TOL, JOINT_RATE_TOL, SETTLE};
use super::tracking::{run_tracking, Gains, RefState, Tracking};
use serde::Serialize;
use tauforge::config::tables::PoseSpec;
use tauforge::config::{Config, Controller};
use tauforge::engine::Data;
use tauforge::model::{JointKind, Model};

/// Swing-foot lift (m).
pub const LIFT_HEIGHT: f64 = 0.02;
/// Weight-shift duration (s): 2.0 fell in the shift on all three robots
/// (module doc), 3.0 reaches the hand-over.
const SHIFT: f64 = 3.0;
/// Hand-over (s) at the end of the shift: the gains blend from the double-
/// to the single-support entry while the swing foot's floor share
/// ([`SWING_FLOOR`]) goes to zero (module doc).
const HOLD: f64 = 0.3;
const T_SHIFT_END: f64 = SETTLE + SHIFT;
const T_LIFT: f64 = T_SHIFT_END + HOLD;
/// The stance load point's inset as a fraction of the stance sole's extent
/// toward the swing sole (0.5 measured worse, module doc).
const INSET: f64 = 0.0;
/// The swing foot's least share of the weight under the double-support law
/// (0.15 measured: the same falls, lower_body16's at 2.55 s), released to
/// zero over the hand-over.
const SWING_FLOOR: f64 = 0.08;
/// Factor on the torque weight r of the stance foot's ankle joints (the two
/// joints nearest its sole) in the designs of the run: with 1 the
/// single-support entry does not hold its own nominal pose (the stance
/// ankle saturates and the foot chatters on the compliant ground: slid 1 cm
/// in 0.09 s on lower_body16, CoP on the edge at 0.85 s on humanoid38);
/// 30 holds it 3 s on lower_body16, 100 on both (measured, module doc).
pub const STANCE_ANKLE_R: f64 = 100.0;
const T_DOWN: f64 = T_LIFT + 1.5;
const T_BACK: f64 = T_DOWN + 0.5;
const T_END: f64 = T_BACK + SHIFT + 1.5;

/// The index of a single-support set of `c` whose contact is the anchor of
/// entry 0's set, and its entry.
fn single_entry(c: &Controller) -> Option<(usize, usize)> {
    let e0 = c.schedule.entries.first()?;
    let anchor = *c.resolved.sets.get(e0.set)?.1.first()?;
    c.schedule.entries.iter().enumerate().find_map(|(i, e)| {
        let set = &c.resolved.sets.get(e.set)?.1;
        (set.len() == 1 && set[0] == anchor).then_some((e.set, i))
    })
}

/// The joints of `q` by name (revolute and prismatic joints).
fn joint_map(model: &Model, q: &[f64]) -> Result<std::collections::BTreeMap<String, f64>, String> {
    let mut m = std::collections::BTreeMap::new();
    for b in model.bodies.iter().filter(|b| b.mimic.is_none()) {
        match b.kind {
            JointKind::FreeFlyer => {}
            _ if b.kind.nq() != 1 => return Err(format!("joint \"{}\": only 1-coordinate joints", b.joint_name)),
            _ => {
                m.insert(b.joint_name.clone(), q[b.idx_q]);
            }
        }
    }
    Ok(m)
}

/// The IK single-support pose about entry 0: both feet held, base height
/// kept, CoM above the anchor sole's origin.
pub fn single_support_pose(model: &Model, c: &Controller) -> Result<Vec<f64>, String> {
    let e = c.schedule.entries.first().ok_or("empty gain table")?;
    let frames: Vec<usize> = feet_of(c, e.set)?.iter().map(|f| f.frame).collect();
    let f0 = placements(model, &e.q0, &frames);
    let a = f0[0].1.trans;
    solve_pose(
        model,
        &e.q0,
        &Targets {
            feet: f0.clone(),
            base_z: None,
            com_xy: Some([a[0], a[1]]),
            upright: true,
        },
    )
}

/// The two joints nearest the sole frame of contact `contact` (its ankle).
fn ankle_joints(model: &Model, c: &Controller, contact: usize) -> Vec<String> {
    let frame = c.resolved.contacts[contact].contact.frame();
    let mut out = Vec::new();
    let mut b = model.frames.get(frame).and_then(|f| f.body);
    while let Some(i) = b {
        let body = &model.bodies[i];
        if out.len() == 2 || body.kind == JointKind::FreeFlyer {
            break;
        }
        if body.mimic.is_none() && body.kind.nv() == 1 {
            out.push(body.joint_name.clone());
        }
        b = body.parent;
    }
    out
}

/// The config of the run: `cfg` with the stance ankle's torque weight
/// ([`STANCE_ANKLE_R`]) and, if it has none, a single-support set and pose
/// on entry 0's anchor (module doc); `c` is `cfg`'s design. Design it for
/// the run (always `Some`; an `Option` for the callers' fallback).
pub fn single_support_config(cfg: &Config, model: &Model, c: &Controller) -> Result<Option<Config>, String> {
    let e = c.schedule.entries.first().ok_or("empty gain table")?;
    let anchor_idx = *c
        .resolved
        .sets
        .get(e.set)
        .and_then(|s| s.1.first())
        .ok_or("the first entry's set has no contact")?;
    let mut out = cfg.clone();
    out.reduced.clear();
    let spec = out.controller.as_mut().ok_or("no [controller] table")?;
    let rj = spec.r_joints.get_or_insert_with(Default::default);
    for j in ankle_joints(model, c, anchor_idx) {
        *rj.entry(j).or_insert(1.0) *= STANCE_ANKLE_R;
    }
    if single_entry(c).is_none() {
        let anchor = c.resolved.contacts[anchor_idx].name.clone();
        let q = single_support_pose(model, c)?;
        out.contact_set("single", [anchor])
            .pose(PoseSpec::new("single_stand", "single").joints(joint_map(model, &q)?));
    }
    Ok(Some(out))
}

/// The prepared switch.
#[derive(Clone, Debug)]
pub struct ContactSwitch {
    /// Double-support entry.
    pub double: usize,
    /// Single-support entry.
    pub single: usize,
    /// Weight shift, s ∈ [0, 1].
    pub shift: PoseFamily,
    /// Swing-foot lift, h ∈ [0, LIFT_HEIGHT].
    pub lift: PoseFamily,
    /// Index of the swing foot in the double set's feet.
    pub swing: usize,
    /// Where the stance foot's load point sits on the segment from its
    /// origin to the swing origin ([`swing_share`]).
    pub inset: f64,
    /// Print one line to stderr every 20th control tick: the time (s), the
    /// CoM error from the reference (m) and per foot the normal force (N),
    /// the CoP in the sole frame (m) and the sole's horizontal slide from
    /// where it started (mm). For studying a fall (the module doc's
    /// oscillation measurement); `false` from [`ContactSwitch::prepare`],
    /// `tauforge simulate --scenario contact-switch --trace` sets it.
    pub trace: bool,
}

impl ContactSwitch {
    /// Prepares the switch on `c` (which must have a single-support entry,
    /// see [`single_support_config`]).
    pub fn prepare(model: &Model, c: &Controller) -> Result<Self, String> {
        let (_, single) = single_entry(c).ok_or("the gain table has no single-support set on the anchor foot")?;
        let e = &c.schedule.entries[0];
        let feet = feet_of(c, e.set)?;
        if feet.len() != 2 {
            return Err(format!(
                "contact-switch needs two feet in the first set, it has {}",
                feet.len()
            ));
        }
        let frames: Vec<usize> = feet.iter().map(|f| f.frame).collect();
        let f0 = placements(model, &e.q0, &frames);
        let q1 = single_support_pose(model, c)?;
        let shift = path(model, &e.q0, &q1, 50, |_| Targets {
            feet: f0.clone(),
            base_z: None,
            com_xy: None,
            upright: false,
        })?;
        let a = f0[0].1.trans;
        let lift = PoseFamily::solve(model, &q1, 0.0, LIFT_HEIGHT, 40, |h| {
            let mut up = f0[1].1;
            up.trans[2] += h;
            Targets {
                feet: vec![f0[0], (f0[1].0, up)],
                base_z: None,
                com_xy: Some([a[0], a[1]]),
                upright: true,
            }
        })?;
        // The stance sole's extent toward the swing sole: half of it is the
        // inset of its load point (the CoM inside the stance sole by half its
        // half-width when the swing foot is fully unloaded).
        let (pa, pb) = (f0[0].1, f0[1].1.trans);
        let d = [pb[0] - pa.trans[0], pb[1] - pa.trans[1]];
        let l = d[0].hypot(d[1]);
        if l <= 1e-6 {
            return Err("contact-switch: the two soles coincide".into());
        }
        let ext = feet[0]
            .corners
            .iter()
            .map(|k| {
                let w = [0, 1].map(|i| pa.rot[i][0] * k[0] + pa.rot[i][1] * k[1] + pa.rot[i][2] * k[2]);
                (w[0] * d[0] + w[1] * d[1]) / l
            })
            .fold(0.0f64, f64::max);
        let inset = (INSET * ext / l).clamp(0.0, 0.5);
        Ok(ContactSwitch {
            double: 0,
            single,
            shift,
            lift,
            swing: 1,
            inset,
            trace: false,
        })
    }

    /// The reference at `t` (`ws` a workspace for the feed-forward).
    pub fn reference(&self, model: &Model, c: &Controller, t: f64, ws: &mut Data<f64>) -> Result<RefState, String> {
        let cd = &c.schedule.set_contacts[c.schedule.entries[self.double].set];
        let cs = &c.schedule.set_contacts[c.schedule.entries[self.single].set];
        let sw = self.swing;
        let inset = self.inset;
        // The shift's feed-forward is the inverse dynamics of the
        // reference with its velocity and acceleration (the static one
        // left the CoM 7 mm behind the reference on humanoid38 as the
        // shift decelerated, while the swing foot unloaded).
        let mut blend = |s: f64, sd: f64, sdd: f64, w: f64| -> Result<RefState, String> {
            let (q, dq) = self.shift.at(model, s);
            let curv = self.shift.curvature(model, s);
            let v: Vec<f64> = dq.iter().map(|x| x * sd).collect();
            let a: Vec<f64> = dq.iter().zip(&curv).map(|(x, c)| c * sd * sd + x * sdd).collect();
            let share = swing_share(model, &q, cd, sw, inset).max(SWING_FLOOR * (1.0 - w));
            let tau_ff = if share > 0.0 {
                let shares: Vec<f64> = (0..cd.len())
                    .map(|k| if k == sw { share } else { 1.0 - share })
                    .collect();
                distributed_feedforward(model, ws, &q, &v, &a, cd, &shares)?
            } else {
                inverse_dynamics_feedforward(model, ws, &q, &v, &a, cs)?
            };
            Ok(RefState {
                q,
                v,
                schedule: w,
                gains: Gains::Blend(self.double, self.single),
                tau_ff: Some(tau_ff),
            })
        };
        // s̈ of the minimum-jerk progress.
        let sdd = |t: f64, t0: f64, p: f64| -> f64 {
            let u = (t - t0) / p;
            if u > 0.0 && u < 1.0 {
                60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (p * p)
            } else {
                0.0
            }
        };
        if t < T_LIFT {
            // Hand-over in time over HOLD, once the CoM is above the
            // stance sole (a hand-over by the swing load during the shift,
            // 0.10–0.30 of the weight, fell earlier: module doc).
            let (s, sd) = min_jerk(t, SETTLE, SHIFT);
            blend(s, sd, sdd(t, SETTLE, SHIFT), min_jerk(t, T_SHIFT_END, HOLD).0)
        } else if t < T_BACK {
            let (u, ud) = min_jerk(t, T_LIFT, 0.5);
            let (w, wd) = min_jerk(t, T_DOWN, 0.5);
            let (h, hd) = (LIFT_HEIGHT * (u - w), LIFT_HEIGHT * (ud - wd));
            let (q, dq) = self.lift.at(model, h);
            // The stance foot's static inverse dynamics of the lift pose
            // (the table's τ₀ is that of the single-support entry's own pose).
            let z = vec![0.0; model.nv];
            let tau_ff = inverse_dynamics_feedforward(model, ws, &q, &z, &z, cs)?;
            Ok(RefState {
                q,
                v: dq.iter().map(|x| x * hd).collect(),
                schedule: 0.0,
                gains: Gains::Fixed(self.single),
                tau_ff: Some(tau_ff),
            })
        } else {
            // Back: the double-support gains return over HOLD after the
            // touch-down, the swing foot reloaded from the floor share.
            let (s, sd) = min_jerk(t, T_BACK, SHIFT);
            blend(1.0 - s, -sd, -sdd(t, T_BACK, SHIFT), 1.0 - min_jerk(t, T_BACK, HOLD).0)
        }
    }
}

/// The swing foot's share of the weight at `q` by the lever rule between
/// two load points: the swing sole's origin and the point at `inset` of the
/// way from the stance sole's origin to it (inside the stance sole). The
/// CoM's ground projection on that segment gives the share, clamped to
/// [0, 1]. Over the shift it goes from about ½ to 0 while the CoM is still
/// inside the stance sole, short of the single-support pose (CoM above the
/// stance origin), so the swing foot unloads smoothly, is unloaded for the
/// rest of the shift, and the CoPs stay near the sole origins instead of
/// rolling to an edge.
pub fn swing_share(
    model: &Model,
    q: &[f64],
    contacts: &[tauforge::engine::contact::Contact],
    swing: usize,
    inset: f64,
) -> f64 {
    let frames: Vec<usize> = contacts.iter().map(|c| c.frame()).collect();
    let p = placements(model, q, &frames);
    let (a, b) = (p[1 - swing.min(1)].1.trans, p[swing].1.trans);
    let c = com_of(model, q);
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    if l2 <= 0.0 {
        return 0.5;
    }
    let lambda = ((c[0] - a[0]) * d[0] + (c[1] - a[1]) * d[1]) / l2;
    ((lambda - inset) / (1.0 - inset)).clamp(0.0, 1.0)
}

/// Per foot: total normal force (N) and CoP in the sole frame (m; NaN
/// when unloaded).
fn foot_loads(sim: &super::integrator::Sim<'_>) -> Vec<(f64, [f64; 2])> {
    sim.info
        .forces
        .iter()
        .zip(&sim.feet)
        .map(|(fs, foot)| {
            let total: f64 = fs.iter().map(|f| f[2]).sum();
            let mut cop = [f64::NAN; 2];
            if total > 1e-9 {
                cop = [0.0; 2];
                for (f, k) in fs.iter().zip(&foot.corners) {
                    cop[0] += f[2] * k[0] / total;
                    cop[1] += f[2] * k[1] / total;
                }
            }
            (total, cop)
        })
        .collect()
}

/// One switch run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactSwitchReport {
    /// Fall time (s) and reason.
    pub fall: Option<(f64, String)>,
    /// Completed (module doc).
    pub completed: bool,
    /// Highest swing-sole lift seen (m).
    pub max_lift: f64,
    /// Peak ‖c − c_ref‖ (m).
    pub peak_com_error: f64,
    /// Final ‖c − c_nominal‖ (m).
    pub final_com_error: f64,
    /// Final ‖θ̇‖∞ (rad/s).
    pub final_joint_rate: f64,
    /// Swing foot's normal force at the hand-over to the single-support
    /// gains (N).
    pub handover_swing_force: f64,
    /// The robot's weight (N).
    pub weight: f64,
    /// Swing foot's final slide from where it started (m).
    pub touchdown_offset: f64,
    /// Simulated time (s).
    pub sim_time: f64,
    /// Wall time (s).
    pub wall_time: f64,
}

/// Runs the switch.
pub fn run(
    model: &Model,
    c: &Controller,
    cs: &ContactSwitch,
    opts: SimOptions,
) -> Result<ContactSwitchReport, SimError> {
    let e = &c.schedule.entries[cs.double];
    let feet = feet_of(c, e.set).map_err(SimError::Setup)?;
    let swing_frame = feet[cs.swing].frame;
    let start = placements(model, &e.q0, &[swing_frame])[0].1.trans;
    let mut ws = Data::<f64>::new(model);
    let mut pol = Tracking::new(
        model,
        &c.schedule,
        0.0,
        opts.control_dt,
        Box::new(move |t| cs.reference(model, c, t, &mut ws)),
    );
    let mut ws2 = Data::<f64>::new(model);
    let (mut peak, mut lift) = (0.0f64, 0.0f64);
    let mut data = tauforge::engine::Data::<f64>::new(model);
    let n = feet.len();
    let sw = cs.swing;
    let mut handover = f64::NAN;
    let weight = {
        let mut d = Data::<f64>::new(model);
        let _ = tauforge::engine::com::center_of_mass(model, &mut d, &e.q0);
        d.mass * model.gravity[2].abs()
    };
    let mut tick = 0u64;
    let r = run_tracking(
        model,
        e.q0.clone(),
        feet,
        opts,
        T_END,
        &mut pol,
        |t| {
            (0..n)
                .map(|i| i == sw && (T_LIFT..T_BACK + 0.05).contains(&t))
                .collect()
        },
        |sim| {
            let qr = cs
                .reference(model, c, sim.t, &mut ws2)
                .map(|r| r.q)
                .unwrap_or_else(|_| sim.q.clone());
            let cr = tauforge::engine::com::center_of_mass(model, &mut data, &qr);
            let c = sim.com();
            let err = ((c[0] - cr[0]).powi(2) + (c[1] - cr[1]).powi(2) + (c[2] - cr[2]).powi(2)).sqrt();
            peak = peak.max(err);
            let p = sim.frame(swing_frame).trans;
            lift = lift.max(p[2] - start[2]);
            let loads = foot_loads(sim);
            if handover.is_nan() && sim.t >= T_LIFT - 1e-9 {
                handover = loads[sw].0;
            }
            tick += 1;
            if cs.trace && tick.is_multiple_of(20) {
                let mut line = format!(
                    "t {:.3} com_err {:+.4} {:+.4} {:+.4}",
                    sim.t,
                    c[0] - cr[0],
                    c[1] - cr[1],
                    c[2] - cr[2]
                );
                for (i, (f, cop)) in loads.iter().enumerate() {
                    let s = sim.info.soles[i].trans;
                    let s0 = placements(model, &e.q0, &[sim.feet[i].frame])[0].1.trans;
                    line += &format!(
                        " | foot{i} fz {f:7.1} cop ({:+.3},{:+.3}) slide {:.2}mm",
                        cop[0],
                        cop[1],
                        1e3 * ((s[0] - s0[0]).hypot(s[1] - s0[1]))
                    );
                }
                eprintln!("{line}");
            }
        },
    )?;
    let mut sim = r.sim;
    let c0 = com_of(model, &e.q0);
    let c = sim.com();
    let final_com_error = ((c[0] - c0[0]).powi(2) + (c[1] - c0[1]).powi(2) + (c[2] - c0[2]).powi(2)).sqrt();
    let final_joint_rate = sim.v[6..].iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let p = sim.frame(swing_frame).trans;
    Ok(ContactSwitchReport {
        completed: r.fall.is_none() && final_com_error < COM_TOL && final_joint_rate < JOINT_RATE_TOL,
        fall: r.fall,
        max_lift: lift,
        peak_com_error: peak,
        final_com_error,
        final_joint_rate,
        handover_swing_force: handover,
        weight,
        touchdown_offset: ((p[0] - start[0]).powi(2) + (p[1] - start[1]).powi(2)).sqrt(),
        sim_time: sim.t,
        wall_time: r.wall_time,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn design(name: &str) -> (Config, Model, Controller) {
        let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let cfg = Config::from_toml_file(std::path::Path::new(&path)).unwrap();
        let model = cfg.load_model().unwrap();
        let c = cfg.design_controller(&model).unwrap().unwrap();
        (cfg, model, c)
    }

    /// `name`'s config designed, with the single-support set added for the
    /// run when the config has none.
    fn design_with_single_support(name: &str) -> (Model, Controller) {
        let (cfg, model, c) = design(name);
        let c = match single_support_config(&cfg, &model, &c).unwrap() {
            Some(cfg2) => cfg2.design_controller(&model).unwrap().unwrap(),
            None => c,
        };
        (model, c)
    }

    /// The references: the single-support pose has the CoM above the
    /// stance sole with both feet held; the lift raises the swing sole by
    /// LIFT_HEIGHT with the stance sole held.
    #[test]
    fn contact_switch_references_shift_the_com_and_lift_the_foot() {
        for name in ["lower_body16", "humanoid38"] {
            let (model, c) = design_with_single_support(name);
            let cs = ContactSwitch::prepare(&model, &c).unwrap();
            let frames: Vec<usize> = feet_of(&c, 0).unwrap().iter().map(|f| f.frame).collect();
            let f0 = placements(&model, &c.schedule.entries[0].q0, &frames);
            let q1 = cs.shift.q.last().unwrap();
            let com = com_of(&model, q1);
            assert!(
                (com[0] - f0[0].1.trans[0]).abs() < 1e-8 && (com[1] - f0[0].1.trans[1]).abs() < 1e-8,
                "{name}: {com:?}"
            );
            let top = cs.lift.q.last().unwrap();
            let f = placements(&model, top, &frames);
            assert!(
                (f[1].1.trans[2] - f0[1].1.trans[2] - LIFT_HEIGHT).abs() < 1e-8,
                "{name}"
            );
            assert!(
                (0..3).all(|k| (f[0].1.trans[k] - f0[0].1.trans[k]).abs() < 1e-8),
                "{name}"
            );
        }
    }

    /// lower_body16 has its own left-support set; humanoid38 gets one.
    /// Both switch double → single (swing foot up) → double. Ignored: it
    /// does not complete yet. Measured (module doc): both pass the shift
    /// and the hand-over; humanoid38's swing foot oscillates in the air and
    /// lands 10.8 cm off (5.85 s), lower_body16 tilts 30° during the lift
    /// (4.21 s).
    #[test]
    #[ignore]
    fn contact_switch_double_single_double() {
        for name in ["lower_body16", "humanoid38"] {
            let (model, c) = design_with_single_support(name);
            let cs = ContactSwitch::prepare(&model, &c).unwrap();
            let r = run(&model, &c, &cs, SimOptions::default()).unwrap();
            println!("{name}: {r:?}");
            assert!(r.completed, "{name}: {r:?}");
            assert!(
                r.max_lift > 0.5 * LIFT_HEIGHT,
                "{name}: the swing foot did not lift: {r:?}"
            );
        }
    }

    /// Where the switch fails on the bundled robots (README "Status",
    /// docs/results.md): lower_body16 falls during the lift, with the swing
    /// foot still up (measured 4.21 s; lift 3.8–5.3 s, touch-down at
    /// `T_BACK` = 5.8 s), humanoid38 just after the touch-down (5.85 s).
    /// Each fall time is asserted to ±0.02 s, and its phase.
    #[test]
    fn contact_switch_where_the_bundled_robots_fall() {
        let mut bad = Vec::new();
        for (name, t_fall) in SWITCH_FALLS {
            let (model, c) = design_with_single_support(name);
            let cs = ContactSwitch::prepare(&model, &c).unwrap();
            let r = run(&model, &c, &cs, SimOptions::default()).unwrap();
            println!("{name}: {r:?}");
            match &r.fall {
                Some((t, _)) if (t - t_fall).abs() <= 0.02 => {}
                other => bad.push(format!("{name}: fall {other:?}, expected at {t_fall} s")),
            }
        }
        assert!(bad.is_empty(), "{bad:?}");
        assert!(SWITCH_FALLS[0].1 > T_LIFT && SWITCH_FALLS[0].1 < T_DOWN);
        assert!(SWITCH_FALLS[1].1 > T_BACK);
    }

    /// (robot, measured fall time in s) of
    /// [`contact_switch_where_the_bundled_robots_fall`].
    const SWITCH_FALLS: [(&str, f64); 2] = [("lower_body16", 4.21), ("humanoid38", 5.85)];

    /// talos_reduced (example-robot-data) completes the switch with its
    /// example config (`q_slide = 3e6`, the contact-wrench cost); with
    /// `q_slide = 0` it falls at touch-down (6.07 s, the sole sliding on its
    /// inner edge, module doc), so the test can fail.
    #[test]
    fn contact_switch_talos_reduced_completes() {
        if tauforge::testdata::require_example_robot_data("contact_switch_talos_reduced_completes").is_none() {
            return;
        }
        let (model, c) = design_with_single_support("talos_reduced");
        let cs = ContactSwitch::prepare(&model, &c).unwrap();
        let r = run(&model, &c, &cs, SimOptions::default()).unwrap();
        println!("talos_reduced: {r:?}");
        assert!(r.completed, "{r:?}");
        assert!(r.max_lift > 0.5 * LIFT_HEIGHT, "the swing foot did not lift: {r:?}");
    }

    /// The single-support entry of the run, started at its own q₀ at rest
    /// with the stance foot only, holds it for 3 s under its own gains and
    /// τ₀: no fall, CoM within 1 mm. With the stance ankle's torque weight
    /// at 1 (no [`STANCE_ANKLE_R`]) it falls on both robots (measured: the
    /// ankle saturates, the foot chatters and slides or its CoP sits on
    /// the edge, within 0.09 s on lower_body16, 0.85 s on humanoid38).
    #[test]
    fn contact_switch_single_support_entry_holds_its_pose() {
        for name in ["lower_body16", "humanoid38"] {
            let (model, c) = design_with_single_support(name);
            let cs = ContactSwitch::prepare(&model, &c).unwrap();
            let k = cs.single;
            let e = &c.schedule.entries[k];
            let feet = feet_of(&c, e.set).unwrap();
            assert_eq!(feet.len(), 1, "{name}");
            let r0 = RefState {
                q: e.q0.clone(),
                v: vec![0.0; model.nv],
                schedule: 0.0,
                gains: Gains::Fixed(k),
                tau_ff: None,
            };
            let mut pol = Tracking::new(&model, &c.schedule, 0.0, 1e-3, Box::new(move |_| Ok(r0.clone())));
            let mut r = run_tracking(
                &model,
                e.q0.clone(),
                feet,
                SimOptions::default(),
                3.0,
                &mut pol,
                |_| vec![false],
                |_| {},
            )
            .unwrap();
            let (c1, c0) = (r.sim.com(), com_of(&model, &e.q0));
            let drift = ((c1[0] - c0[0]).powi(2) + (c1[1] - c0[1]).powi(2) + (c1[2] - c0[2]).powi(2)).sqrt();
            println!("{name}: fall {:?}, CoM drift {:.3} mm", r.fall, drift * 1e3);
            assert!(r.fall.is_none(), "{name}: {:?}", r.fall);
            assert!(drift < 1e-3, "{name}: CoM drift {:.3} mm", drift * 1e3);
        }
    }
}
