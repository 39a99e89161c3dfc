//! The `pose-change` scenario: move from the nominal pose of a table entry
//! to a new nominal pose and hold it.
//!
//! **Target.** The entry of the same contact set farthest in the schedule
//! (humanoid38: stand → squat_0.6), re-anchored at the standing feet; if the
//! set has one entry (talos_reduced), the IK pose 3 cm lower with the CoM
//! projection kept ([`super::reference`]).
//!
//! **Reference.** The geodesic q₀ ⊕ s·(q₁ ⊖ q₀), projected at each of 50
//! points onto "both feet where they stand" ([`super::reference::path`]),
//! with minimum-jerk progress s(t) over [`MOVE_TIME`] after
//! [`super::scenario::SETTLE`]; then held for [`HOLD_TIME`].
//!
//! **Controllers.** The table: its schedule interpolated along s between
//! the two entries' scheduling values (a single entry: fixed), with the
//! table's τ₀; and the start entry's fixed K with the reference's
//! inverse-dynamics feed-forward ([`super::feedforward`]).
//!
//! **Reached:** no fall, and at the end the CoM within
//! [`super::scenario::COM_TOL`] of the target's and ‖θ̇‖∞ <
//! [`super::scenario::JOINT_RATE_TOL`].

use super::feedforward::inverse_dynamics_feedforward;
use super::integrator::{SimError, SimOptions};
use super::reference::{com_of, min_jerk, path, placements, reanchor, solve_pose, PoseFamily, Targets};
use super::scenario::{feet_of, COM_TOL, JOINT_RATE_TOL, SETTLE};
use super::tracking::{run_tracking, Gains, RefState, Tracking};
use serde::Serialize;
use tauforge::config::Controller;
use tauforge::engine::Data;
use tauforge::model::Model;

/// Duration of the move (s).
pub const MOVE_TIME: f64 = 1.5;
/// Hold after the move (s).
pub const HOLD_TIME: f64 = 2.5;

/// The prepared move.
#[derive(Clone, Debug)]
pub struct PoseChange {
    /// Start entry.
    pub entry: usize,
    /// Target entry, if the target is a table pose.
    pub target_entry: Option<usize>,
    /// Target name.
    pub target: String,
    /// The path, s ∈ [0, 1].
    pub path: PoseFamily,
}

impl PoseChange {
    /// The move from entry `entry` of `c`.
    pub fn prepare(model: &Model, c: &Controller, entry: usize) -> Result<Self, String> {
        let e = c
            .schedule
            .entries
            .get(entry)
            .ok_or_else(|| format!("no gain-table entry {entry}"))?;
        let frames: Vec<usize> = feet_of(c, e.set)?.iter().map(|f| f.frame).collect();
        let f0 = placements(model, &e.q0, &frames);
        let other = c
            .schedule
            .entries
            .iter()
            .enumerate()
            .filter(|(i, x)| *i != entry && x.set == e.set)
            .max_by(|a, b| {
                (a.1.schedule - e.schedule)
                    .abs()
                    .total_cmp(&(b.1.schedule - e.schedule).abs())
            });
        let (q1, target_entry, target) = match other {
            Some((i, x)) => (reanchor(model, &x.q0, &e.q0, frames[0]), Some(i), x.pose.clone()),
            None => {
                let com = com_of(model, &e.q0);
                let t = Targets {
                    feet: f0.clone(),
                    base_z: Some(e.q0[2] - 0.03),
                    com_xy: Some([com[0], com[1]]),
                    upright: true,
                };
                (solve_pose(model, &e.q0, &t)?, None, format!("{} 3 cm lower", e.pose))
            }
        };
        let feet_only = |_s: f64| Targets {
            feet: f0.clone(),
            base_z: None,
            com_xy: None,
            upright: false,
        };
        let path = path(model, &e.q0, &q1, 50, feet_only)?;
        Ok(PoseChange {
            entry,
            target_entry,
            target,
            path,
        })
    }

    /// The reference at `t`.
    pub fn reference(
        &self,
        model: &Model,
        c: &Controller,
        t: f64,
        id: Option<(&mut Data<f64>, &[tauforge::engine::contact::Contact])>,
    ) -> Result<RefState, String> {
        let (s, sd) = min_jerk(t, SETTLE, MOVE_TIME);
        let (q, dq) = self.path.at(model, s);
        let v: Vec<f64> = dq.iter().map(|x| x * sd).collect();
        let e = &c.schedule.entries[self.entry];
        let (gains, schedule) = match (self.target_entry, &id) {
            (Some(j), None) => (
                Gains::Scheduled(e.set as u16),
                e.schedule + s * (c.schedule.entries[j].schedule - e.schedule),
            ),
            _ => (Gains::Fixed(self.entry), 0.0),
        };
        let tau_ff = match id {
            Some((data, contacts)) => {
                // a = dq/ds·s̈ + d²q/ds²·ṡ², s̈ by a central difference.
                let h = 1e-4;
                let sdd = (min_jerk(t + h, SETTLE, MOVE_TIME).1 - min_jerk(t - h, SETTLE, MOVE_TIME).1) / (2.0 * h);
                let cv = self.path.curvature(model, s);
                let a: Vec<f64> = dq.iter().zip(&cv).map(|(x, y)| x * sdd + y * sd * sd).collect();
                Some(inverse_dynamics_feedforward(model, data, &q, &v, &a, contacts)?)
            }
            None => None,
        };
        Ok(RefState {
            q,
            v,
            schedule,
            gains,
            tau_ff,
        })
    }
}

/// One pose-change run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PoseChangeReport {
    /// Target.
    pub target: String,
    /// "table" or "ID feed-forward".
    pub controller: String,
    /// Fall time (s after the move starts) and reason.
    pub fall: Option<(f64, String)>,
    /// Reached the target (see the module doc).
    pub reached: bool,
    /// Peak ‖c − c_ref‖ during the run (m).
    pub peak_com_error: f64,
    /// Final ‖c − c_target‖ (m).
    pub final_com_error: f64,
    /// Final ‖θ − θ_target‖∞ (rad).
    pub final_joint_error: f64,
    /// Final ‖θ̇‖∞ (rad/s).
    pub final_joint_rate: f64,
    /// Simulated time (s).
    pub sim_time: f64,
    /// Wall time (s).
    pub wall_time: f64,
}

/// Runs the move, with the table's τ₀ (`id` false) or the inverse-dynamics
/// feed-forward.
pub fn run(
    model: &Model,
    c: &Controller,
    pc: &PoseChange,
    opts: SimOptions,
    id: bool,
) -> Result<PoseChangeReport, SimError> {
    let e = &c.schedule.entries[pc.entry];
    let feet = feet_of(c, e.set).map_err(SimError::Setup)?;
    let contacts = &c.schedule.set_contacts[e.set];
    let mut ws = Data::<f64>::new(model);
    let mut pol = Tracking::new(
        model,
        &c.schedule,
        0.0,
        opts.control_dt,
        Box::new(move |t| {
            pc.reference(
                model,
                c,
                t,
                if id { Some((&mut ws, contacts.as_slice())) } else { None },
            )
        }),
    );
    let t_end = SETTLE + MOVE_TIME + HOLD_TIME;
    let mut peak = 0.0f64;
    let mut data = Data::<f64>::new(model);
    let r = run_tracking(
        model,
        e.q0.clone(),
        feet,
        opts,
        t_end,
        &mut pol,
        |_| vec![false; 2],
        |sim| {
            let (qr, _) = pc.path.at(model, min_jerk(sim.t, SETTLE, MOVE_TIME).0);
            let cr = tauforge::engine::com::center_of_mass(model, &mut data, &qr);
            let c = sim.com();
            peak = peak.max(((c[0] - cr[0]).powi(2) + (c[1] - cr[1]).powi(2) + (c[2] - cr[2]).powi(2)).sqrt());
        },
    )?;
    let mut sim = r.sim;
    let q1 = pc
        .path
        .q
        .last()
        .ok_or_else(|| SimError::Setup(format!("pose change to \"{}\": empty reference path", pc.target)))?;
    let c1 = com_of(model, q1);
    let c = sim.com();
    let final_com_error = ((c[0] - c1[0]).powi(2) + (c[1] - c1[1]).powi(2) + (c[2] - c1[2]).powi(2)).sqrt();
    let final_joint_error = sim.q[7..]
        .iter()
        .zip(&q1[7..])
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    let final_joint_rate = sim.v[6..].iter().fold(0.0f64, |a, x| a.max(x.abs()));
    Ok(PoseChangeReport {
        target: pc.target.clone(),
        controller: if id {
            "fixed K, ID feed-forward"
        } else {
            "table (scheduled K, τ₀)"
        }
        .into(),
        reached: r.fall.is_none() && final_com_error < COM_TOL && final_joint_rate < JOINT_RATE_TOL,
        fall: r.fall.map(|(t, s)| (t - SETTLE, s)),
        peak_com_error: peak,
        final_com_error,
        final_joint_error,
        final_joint_rate,
        sim_time: sim.t,
        wall_time: r.wall_time,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::tests::setup;

    /// humanoid38 stand → squat_0.6: the path keeps the feet; both the
    /// table (docs/results.md: final CoM error 0.22 mm) and the
    /// inverse-dynamics feed-forward (0.21 mm) get there, each with a final
    /// CoM error below [`POSE_CHANGE_COM_BOUND`].
    #[test]
    fn pose_change_humanoid38_stand_to_squat() {
        let (model, c) = setup();
        let pc = PoseChange::prepare(model, c, 0).unwrap();
        assert_eq!(pc.target, "squat_0.6");
        let frames: Vec<usize> = feet_of(c, 0).unwrap().iter().map(|f| f.frame).collect();
        let f0 = placements(model, &pc.path.q[0], &frames);
        for q in &pc.path.q {
            let f = placements(model, q, &frames);
            for (a, b) in f.iter().zip(&f0) {
                assert!((0..3).all(|k| (a.1.trans[k] - b.1.trans[k]).abs() < 1e-9));
            }
        }
        for id in [false, true] {
            let r = run(model, c, &pc, SimOptions::default(), id).unwrap();
            println!("{r:?}");
            assert!(r.reached && r.fall.is_none(), "{r:?}");
            assert!(r.final_com_error < POSE_CHANGE_COM_BOUND, "{r:?}");
        }
    }

    /// Bound of the final CoM error (m) of the pose-change test.
    const POSE_CHANGE_COM_BOUND: f64 = 0.5e-3;
}
