//! The `squat` scenario (Mason 2014, Fig. 6): the base height follows a
//! sinusoid of ±[`SQUAT_AMPLITUDE`] at 0.25, 0.5 and 1 Hz, tracked by the
//! gain table without relinearization (one entry's constant K and τ₀) and
//! with the gain schedule.
//!
//! **Reference.** Depth d below the nominal base height z₀ (that of the
//! table entry's q₀):
//!
//! d(t) = [`SQUAT_TOP`] + A·(1 − cos 2πf(t − t_s)),  A = [`SQUAT_AMPLITUDE`],
//!
//! i.e. the base moves between 1 cm and 11 cm below z₀ (±5 cm about 6 cm);
//! the top is 1 cm down because humanoid38 stands with straight knees,
//! where depth is not differentiable in the joint angles. It starts at rest
//! at the top (ḋ(t_s) = 0) after [`super::scenario::SETTLE`] of holding it.
//! Each depth's pose is a [`super::reference`] IK pose: both feet where
//! they stand, the base at z₀ − d with zero roll and yaw (pitch free), the
//! CoM's ground projection where it is at q₀, every joint inside its
//! limits (the humanoid's ankle pitch, −0.35 rad at most, makes it lean its
//! torso below ≈ 5 cm). The family is solved on a 0.5 mm grid and
//! v_ref = dq/dd·ḋ.
//!
//! **Gains.** Fixed: the entry's (the standing pose's) K and τ₀, the base
//! of the gain table. Scheduled: the runtime's interpolation of the
//! entry's contact set at a scheduling value σ(d), piecewise linear in the
//! depth between the depths of the set's table poses (clamped beyond them).
//!
//! **Metrics** (every control tick from t_s on, over a whole number of
//! periods, at least 5 s): RMS and peak of the base-height error
//! z − z_ref, and RMS of the base position error ‖p − p_ref‖. Falls are the
//! push scenarios' rules.

use super::feedforward::inverse_dynamics_feedforward;
use super::integrator::{Foot, Sim, SimError, SimOptions};
use super::reference::{com_of, placements, reanchor, PoseFamily, Targets};
use super::scenario::{FallDetector, SETTLE};
use super::tracking::{Gains, RefState, Tracking};
use serde::Serialize;
use tauforge::config::Controller;
use tauforge::engine::contact::Contact;
use tauforge::engine::Data;
use tauforge::model::Model;

/// Top of the squat below the nominal base height (m).
pub const SQUAT_TOP: f64 = 0.01;
/// Amplitude of the base-height sinusoid (m).
pub const SQUAT_AMPLITUDE: f64 = 0.05;
/// Frequencies (Hz).
pub const SQUAT_FREQUENCIES: [f64; 3] = [0.25, 0.5, 1.0];

/// The prepared squat of one table entry.
#[derive(Clone, Debug)]
pub struct Squat {
    /// Reference poses by depth.
    pub family: PoseFamily,
    /// Table entry of the fixed gains.
    pub entry: usize,
    /// Its contact set.
    pub set: u16,
    /// (depth, schedule) of the set's table poses, by depth.
    pub schedule: Vec<(f64, f64)>,
    /// The feet.
    pub feet: Vec<Foot>,
    /// Amplitude of the sinusoid (m).
    pub amplitude: f64,
}

/// σ(d): piecewise linear through `pts` (sorted by depth), clamped.
pub fn interpolate(pts: &[(f64, f64)], d: f64) -> f64 {
    match pts {
        [] => 0.0,
        [p] => p.1,
        _ => {
            if d <= pts[0].0 {
                return pts[0].1;
            }
            for w in pts.windows(2) {
                if d <= w[1].0 {
                    let u = (d - w[0].0) / (w[1].0 - w[0].0);
                    return w[0].1 + u * (w[1].1 - w[0].1);
                }
            }
            pts[pts.len() - 1].1
        }
    }
}

impl Squat {
    /// Solves the reference family about table entry `entry` of `c`, for
    /// a sinusoid of `amplitude` (m; the scenario's default,
    /// [`SQUAT_AMPLITUDE`], moves the base ±5 cm).
    pub fn prepare(model: &Model, c: &Controller, entry: usize, amplitude: f64) -> Result<Self, String> {
        let e = c
            .schedule
            .entries
            .get(entry)
            .ok_or_else(|| format!("no gain-table entry {entry}"))?;
        let feet = super::scenario::feet_of(c, e.set)?;
        let frames: Vec<usize> = feet.iter().map(|f| f.frame).collect();
        let f0 = placements(model, &e.q0, &frames);
        let com0 = com_of(model, &e.q0);
        let z0 = e.q0[2];
        // Depth of each pose of the set, re-anchored at the standing feet.
        let mut poses: Vec<(f64, f64, Vec<f64>)> = c
            .schedule
            .entries
            .iter()
            .filter(|x| x.set == e.set)
            .map(|x| {
                let q = reanchor(model, &x.q0, &e.q0, frames[0]);
                (z0 - q[2], x.schedule, q)
            })
            .collect();
        poses.sort_by(|a, b| a.0.total_cmp(&b.0));
        // Start the continuation from the table pose nearest the top (a
        // bent pose when the nominal one has straight knees).
        let seed = poses
            .iter()
            .min_by(|a, b| (a.0 - SQUAT_TOP).abs().total_cmp(&(b.0 - SQUAT_TOP).abs()))
            .map(|p| p.2.clone())
            .unwrap_or_else(|| e.q0.clone());
        let targets = |d: f64| Targets {
            feet: f0.clone(),
            base_z: Some(z0 - d),
            com_xy: Some([com0[0], com0[1]]),
            upright: true,
        };
        let family = PoseFamily::solve(
            model,
            &seed,
            SQUAT_TOP,
            SQUAT_TOP + 2.0 * amplitude,
            (4000.0 * amplitude).ceil().max(4.0) as usize,
            targets,
        )?;
        Ok(Squat {
            family,
            entry,
            set: e.set as u16,
            schedule: poses.iter().map(|p| (p.0, p.1)).collect(),
            feet,
            amplitude,
        })
    }

    /// The reference at time `t` for a squat at `f` Hz starting at `ts`;
    /// with `ff` (a workspace and the set's contacts) its inverse-dynamics
    /// feed-forward.
    pub fn reference(
        &self,
        model: &Model,
        f: f64,
        ts: f64,
        t: f64,
        gains: SquatGains,
        ff: Option<(&mut Data<f64>, &[Contact])>,
    ) -> Result<RefState, String> {
        let w = 2.0 * core::f64::consts::PI * f;
        let (d, dd, ddd) = if t < ts {
            (SQUAT_TOP, 0.0, 0.0)
        } else {
            let p = w * (t - ts);
            (
                SQUAT_TOP + self.amplitude * (1.0 - p.cos()),
                self.amplitude * w * p.sin(),
                self.amplitude * w * w * p.cos(),
            )
        };
        let (q, dq) = self.family.at(model, d);
        let v: Vec<f64> = dq.iter().map(|x| x * dd).collect();
        let tau_ff = match (gains, ff) {
            (SquatGains::FixedInverseDynamics, Some((data, contacts))) => {
                let c = self.family.curvature(model, d);
                let a: Vec<f64> = dq.iter().zip(&c).map(|(x, y)| x * ddd + y * dd * dd).collect();
                Some(inverse_dynamics_feedforward(model, data, &q, &v, &a, contacts)?)
            }
            _ => None,
        };
        Ok(RefState {
            q,
            v,
            schedule: interpolate(&self.schedule, d),
            gains: if gains == SquatGains::Scheduled {
                Gains::Scheduled(self.set)
            } else {
                Gains::Fixed(self.entry)
            },
            tau_ff,
        })
    }
}

/// The squat's controller variants.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum SquatGains {
    /// The entry's constant K and τ₀ (Mason Fig. 6).
    Fixed,
    /// The table's gain schedule (K and τ₀ blended by σ(d)).
    Scheduled,
    /// The entry's constant K with the reference's inverse-dynamics
    /// feed-forward ([`super::feedforward`]) instead of τ₀.
    FixedInverseDynamics,
}

impl SquatGains {
    /// All, in report order.
    pub const ALL: [SquatGains; 3] = [
        SquatGains::Fixed,
        SquatGains::Scheduled,
        SquatGains::FixedInverseDynamics,
    ];

    /// Report name.
    pub fn name(self) -> &'static str {
        match self {
            SquatGains::Fixed => "fixed K, τ₀",
            SquatGains::Scheduled => "scheduled K, τ₀",
            SquatGains::FixedInverseDynamics => "fixed K, ID feed-forward",
        }
    }
}

/// One squat run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SquatReport {
    /// Frequency (Hz).
    pub frequency: f64,
    /// Amplitude (m).
    pub amplitude: f64,
    /// "fixed" or "scheduled".
    pub gains: String,
    /// Fall reason and time after t_s, if it fell.
    pub fall: Option<(f64, String)>,
    /// RMS base-height error (m).
    pub rms_z: f64,
    /// Peak |base-height error| (m).
    pub peak_z: f64,
    /// RMS base position error (m).
    pub rms_base: f64,
    /// Peak |τ| / effort limit over the joints.
    pub peak_effort_ratio: f64,
    /// The joint of the peak effort ratio.
    pub peak_effort_joint: String,
    /// Simulated time (s), settling included.
    pub sim_time: f64,
    /// Wall time (s).
    pub wall_time: f64,
    /// (t − t_s, z, z_ref) every control tick.
    #[serde(skip)]
    pub trace: Vec<(f64, f64, f64)>,
}

/// Runs the squat at `f` Hz.
pub fn run(
    model: &Model,
    c: &Controller,
    sq: &Squat,
    opts: SimOptions,
    f: f64,
    gains: SquatGains,
) -> Result<SquatReport, SimError> {
    let t_wall = std::time::Instant::now();
    let ts = SETTLE;
    let periods = (5.0 * f).ceil().max(2.0);
    let t_end = ts + periods / f;
    let (q0, _) = sq.family.at(model, SQUAT_TOP);
    let mut data = Data::<f64>::new(model);
    let _ = tauforge::engine::com::center_of_mass(model, &mut data, &q0);
    let weight = data.mass * model.gravity[2].abs();
    let soles0 = placements(model, &q0, &sq.feet.iter().map(|x| x.frame).collect::<Vec<_>>())
        .iter()
        .map(|p| p.1.trans)
        .collect();
    let polygons = sq
        .feet
        .iter()
        .map(|x| x.corners.iter().map(|k| [k[0], k[1]]).collect())
        .collect();
    let mut det = FallDetector::from_parts(soles0, polygons, weight);
    let mut sim = Sim::new(model, q0, vec![0.0; model.nv], sq.feet.clone(), opts)?;
    let contacts: &[Contact] = &c.schedule.set_contacts[sq.set as usize];
    let mut ws = Data::<f64>::new(model);
    let mut pol = Tracking::new(
        model,
        &c.schedule,
        0.0,
        opts.control_dt,
        Box::new(move |t| sq.reference(model, f, ts, t, gains, Some((&mut ws, contacts)))),
    );
    let every = (opts.control_dt / opts.dt).round().max(1.0) as u64;
    let (mut n, mut sz, mut sb, mut peak, mut eff) = (0usize, 0.0, 0.0, 0.0f64, 0.0f64);
    let lim = c.schedule.effort_limit.clone();
    let mut trace = Vec::new();
    let mut eff_joint = 0usize;
    let mut fall = None;
    let mut k = 0u64;
    while sim.t < t_end - 0.5 * opts.dt {
        sim.step(&mut pol)?;
        if let Some(r) = det.check(&sim) {
            fall = Some((sim.t - ts, r));
            break;
        }
        k += 1;
        if sim.t < ts || !k.is_multiple_of(every) {
            continue;
        }
        let r = sq
            .reference(model, f, ts, sim.t, gains, None)
            .map_err(SimError::Setup)?;
        let ez = sim.q[2] - r.q[2];
        let eb = (0..3).map(|i| (sim.q[i] - r.q[i]).powi(2)).sum::<f64>();
        n += 1;
        sz += ez * ez;
        sb += eb;
        peak = peak.max(ez.abs());
        for (j, (t, l)) in sim.tau.iter().zip(&lim).enumerate() {
            if *l > 0.0 && t.abs() / l > eff {
                eff = t.abs() / l;
                eff_joint = j;
            }
        }
        trace.push((sim.t - ts, sim.q[2], r.q[2]));
    }
    let n = n.max(1) as f64;
    Ok(SquatReport {
        frequency: f,
        amplitude: sq.amplitude,
        gains: gains.name().into(),
        fall,
        rms_z: (sz / n).sqrt(),
        peak_z: peak,
        rms_base: (sb / n).sqrt(),
        peak_effort_ratio: eff,
        peak_effort_joint: model
            .bodies
            .iter()
            .find(|b| b.idx_v == 6 + eff_joint && b.mimic.is_none())
            .map(|b| b.joint_name.clone())
            .unwrap_or_default(),
        sim_time: sim.t,
        wall_time: t_wall.elapsed().as_secs_f64(),
        trace,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::tests::setup;

    #[test]
    fn squat_interpolate_is_piecewise_linear_and_clamped() {
        let p = [(0.0, 0.0), (0.01, 0.3), (0.04, 0.6)];
        assert_eq!(interpolate(&p, -1.0), 0.0);
        assert!((interpolate(&p, 0.005) - 0.15).abs() < 1e-12);
        assert!((interpolate(&p, 0.025) - 0.45).abs() < 1e-12);
        assert_eq!(interpolate(&p, 1.0), 0.6);
        assert_eq!(interpolate(&p[..1], 5.0), 0.0);
    }

    /// The 1 Hz squat on humanoid38, the cells of the docs/results.md
    /// "Squat" table at 1 Hz: at ±1.8 cm the fixed K with τ₀ falls
    /// (0.53 s), the scheduled K tracks (RMS / peak 4.42 / 6.95 mm), the
    /// fixed K with the inverse-dynamics feed-forward tracks best
    /// (0.09 / 0.16 mm, below [`SQUAT_BOUND`]); at ±5 cm even that falls
    /// (0.26 s: the ankle-pitch stop, README "Status"). Fall times to
    /// ±0.02 s, RMS errors to ±10 %.
    #[test]
    fn squat_1hz_humanoid38_tracks_without_falling() {
        let (model, c) = setup();
        let mut bad = Vec::new();
        for (amplitude, g, want) in SQUAT_CELLS {
            let sq = Squat::prepare(model, c, 0, amplitude).unwrap();
            let r = run(model, c, &sq, SimOptions::default(), 1.0, g).unwrap();
            println!(
                "1 Hz ±{:.1} cm squat, {} gains: RMS z {:.3} mm, peak {:.3} mm, RMS base {:.2} mm, peak |τ|/limit {:.2} ({}), fall {:?}, {:.1}× real time",
                amplitude * 1e2, r.gains, r.rms_z * 1e3, r.peak_z * 1e3, r.rms_base * 1e3, r.peak_effort_ratio, r.peak_effort_joint, r.fall, r.sim_time / r.wall_time
            );
            let ok = match (want, &r.fall) {
                (SquatCell::Falls(t), Some((tf, _))) => (tf - t).abs() <= 0.02,
                (SquatCell::Tracks(rms), None) => (r.rms_z / rms - 1.0).abs() <= 0.1 && r.trace.len() > 4900,
                _ => false,
            };
            if !ok {
                bad.push(format!(
                    "±{amplitude} m, {}: {:?}, RMS {:.3} mm; expected {want:?}",
                    r.gains,
                    r.fall,
                    r.rms_z * 1e3
                ));
            }
            if g == SquatGains::FixedInverseDynamics && amplitude == SQUAT_REACHABLE {
                assert!(r.rms_z < SQUAT_BOUND, "RMS {:.2} mm", r.rms_z * 1e3);
            }
        }
        assert!(bad.is_empty(), "{bad:?}");
    }

    /// What a squat run of the table gives: a fall at (s after the squat
    /// starts) or tracking with an RMS base-height error (m).
    #[derive(Clone, Copy, Debug)]
    enum SquatCell {
        Falls(f64),
        Tracks(f64),
    }

    /// The 1 Hz cells of docs/results.md's squat table the test checks.
    const SQUAT_CELLS: [(f64, SquatGains, SquatCell); 4] = [
        (SQUAT_REACHABLE, SquatGains::Fixed, SquatCell::Falls(0.53)),
        (SQUAT_REACHABLE, SquatGains::Scheduled, SquatCell::Tracks(4.42e-3)),
        (
            SQUAT_REACHABLE,
            SquatGains::FixedInverseDynamics,
            SquatCell::Tracks(0.09e-3),
        ),
        (0.05, SquatGains::FixedInverseDynamics, SquatCell::Falls(0.26)),
    ];

    /// The humanoid's upright squat is bounded by its ankle-pitch limit
    /// (−0.35 rad: ≈ 4.9 cm of depth); the test's amplitude stays inside.
    const SQUAT_REACHABLE: f64 = 0.018;

    /// Upper bound of the tests' RMS base-height error (m).
    const SQUAT_BOUND: f64 = 1e-3;
}
