//! Push scenarios, the outcome detector, the bisection for the largest
//! rejected push and the capture-point bound.
//!
//! **Run.** The robot starts at the nominal pose q₀ at rest, settles for
//! [`SETTLE`] under the controller, is pushed, and is watched for
//! [`RECOVERY_WINDOW`] after the push ends.
//!
//! **Fall** (any of, checked every step):
//! - the CoP of a loaded foot (normal load > [`LOADED_FRACTION`] of the
//!   weight) sits within [`COP_EDGE`] of its sole edge for more than
//!   [`EDGE_TIME`] (the foot is rolling about the edge);
//! - a sole origin lifts or slides more than [`FOOT_MOTION`] from where it
//!   started;
//! - the base tilts more than [`MAX_TILT`].
//!
//! **Recovered:** no fall, and at the end of the window the CoM is within
//! [`COM_TOL`] of the nominal CoM (that of q₀) and ‖θ̇‖∞ < [`JOINT_RATE_TOL`].
//! Otherwise **NotRecovered**.

use super::controllers::SimPolicy;
use super::integrator::{Foot, Push, Sim, SimError, SimOptions};
use serde::Serialize;
use tauforge::engine::com::center_of_mass;
use tauforge::engine::kinematics::frames_forward_kinematics;
use tauforge::engine::Data;
use tauforge::model::Model;

/// Settling time before the push (s).
pub const SETTLE: f64 = 0.5;
/// Window after the push in which the robot must recover (s).
pub const RECOVERY_WINDOW: f64 = 3.0;
/// A foot's CoP is checked against its edge only when it carries more than
/// this fraction of the weight. The edge rule detects the robot tipping
/// about a sole edge, which needs that sole to carry the robot; a foot
/// carrying a few percent of it is not what the robot stands on, and its
/// CoP is ill-conditioned: on lower_body16's unloading foot (27 N, 5 % of
/// the weight) an ankle moment of about 1 N·m puts it on the edge (measured
/// in the contact switch). Such a foot's motion is still watched by the
/// lift/slide rule ([`FOOT_MOTION`]), and a foot carrying more than 10 % is
/// checked as before (the 2 % used before this also exempted only the
/// unloaded foot, but not one a few newtons above it).
pub const LOADED_FRACTION: f64 = 0.1;
/// CoP margin counted as "on the edge" (m).
pub const COP_EDGE: f64 = 1e-3;
/// Longest time the CoP may sit on an edge (s).
pub const EDGE_TIME: f64 = 0.02;
/// Largest sole lift or slide (m).
pub const FOOT_MOTION: f64 = 0.01;
/// Largest base tilt (rad): 30°.
pub const MAX_TILT: f64 = 30.0 * core::f64::consts::PI / 180.0;
/// CoM tolerance of recovery (m).
pub const COM_TOL: f64 = 0.01;
/// Joint-rate tolerance of recovery (rad/s).
pub const JOINT_RATE_TOL: f64 = 0.05;

/// A named push.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scenario {
    /// Name.
    pub name: &'static str,
    /// Links (frames) that may be pushed: the first the robot has.
    pub links: &'static [&'static str],
    /// Point in the link frame (m).
    pub point: [f64; 3],
    /// Unit direction of the force, world.
    pub direction: [f64; 3],
    /// Force magnitude (N).
    pub force: f64,
    /// Duration (s).
    pub duration: f64,
}

/// Torso links: humanoid38's, TALOS's.
const TORSO: &[&str] = &["torso", "torso_2_link"];
/// Right-shoulder links: humanoid38's, TALOS's.
const RIGHT_SHOULDER: &[&str] = &["r_shoulder_pitch_link", "arm_right_1_link"];

/// The named scenarios. Points are on the torso link (origin at the waist,
/// x forward, z up; humanoid38's trunk is ≈ 0.44 m tall and ≈ 0.2 m deep)
/// and at the right shoulder joint, by the link names in [`Scenario::links`].
pub const SCENARIOS: &[Scenario] = &[
    Scenario {
        name: "push-back",
        links: TORSO,
        point: [-0.1, 0.0, 0.3],
        direction: [1.0, 0.0, 0.0],
        force: 200.0,
        duration: 0.1,
    },
    Scenario {
        name: "push-back-150",
        links: TORSO,
        point: [-0.1, 0.0, 0.3],
        direction: [1.0, 0.0, 0.0],
        force: 150.0,
        duration: 0.1,
    },
    Scenario {
        name: "push-front",
        links: TORSO,
        point: [0.1, 0.0, 0.3],
        direction: [-1.0, 0.0, 0.0],
        force: 150.0,
        duration: 0.1,
    },
    Scenario {
        name: "push-side",
        links: TORSO,
        point: [0.0, 0.15, 0.3],
        direction: [0.0, -1.0, 0.0],
        force: 150.0,
        duration: 0.1,
    },
    Scenario {
        name: "push-shoulder",
        links: RIGHT_SHOULDER,
        point: [-0.05, 0.0, 0.0],
        direction: [1.0, 0.0, 0.0],
        force: 200.0,
        duration: 0.1,
    },
];

impl Scenario {
    /// The frame pushed on `model`: the first of [`Scenario::links`] it has.
    pub fn frame(&self, model: &Model) -> Option<usize> {
        self.links.iter().find_map(|l| model.frame_id(l))
    }
}

/// The scenario called `name`.
pub fn scenario(name: &str) -> Option<&'static Scenario> {
    SCENARIOS.iter().find(|s| s.name == name)
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "outcome")]
pub enum Outcome {
    /// Fell at `t` (s after the push start), for `reason`.
    Fall {
        /// Time after the push start (s).
        t: f64,
        /// Which criterion.
        reason: String,
    },
    /// Recovered.
    Recovered,
    /// No fall, but not back within tolerance in the window.
    NotRecovered {
        /// Final CoM error (m).
        com_error: f64,
        /// Final ‖θ̇‖∞ (rad/s).
        joint_rate: f64,
    },
}

/// One run's report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunReport {
    /// Outcome.
    pub outcome: Outcome,
    /// Peak ‖c − c_nom‖ (m).
    pub peak_com_error: f64,
    /// Final ‖c − c_nom‖ (m).
    pub final_com_error: f64,
    /// Simulated time (s), settling included.
    pub sim_time: f64,
    /// Wall time (s).
    pub wall_time: f64,
    /// CoM error against time after the push start: (t, ‖c − c_nom‖).
    #[serde(skip)]
    pub com_trace: Vec<(f64, f64)>,
    /// Every 10 ms after the push start: (t, q, θ − θ₀ (NU), τ (NU)), for
    /// the plots.
    #[serde(skip)]
    pub frames: Vec<(f64, Vec<f64>, Vec<f64>, Vec<f64>)>,
}

/// The sole frames and corners of the contacts of `set`, from the
/// controller's resolved contacts.
pub fn feet_of(c: &tauforge::config::Controller, set: usize) -> Result<Vec<Foot>, String> {
    let idx = &c
        .resolved
        .sets
        .get(set)
        .ok_or_else(|| format!("no contact set {set}"))?
        .1;
    idx.iter()
        .map(|&i| {
            let rc = &c.resolved.contacts[i];
            if rc.corners.len() < 3 {
                return Err(format!(
                    "contact \"{}\": the simulator needs its sole corners ([[contacts]] corners)",
                    rc.name
                ));
            }
            Ok(Foot {
                name: rc.name.clone(),
                frame: rc.contact.frame(),
                corners: rc.corners.clone(),
            })
        })
        .collect()
}

/// Signed distance of 2-D point `p` to the boundary of the convex polygon
/// `poly` (any orientation): positive inside.
pub fn polygon_margin(poly: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = poly.len();
    let c = poly
        .iter()
        .fold([0.0, 0.0], |a, x| [a[0] + x[0] / n as f64, a[1] + x[1] / n as f64]);
    let mut m = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
        if len == 0.0 {
            continue;
        }
        let mut nrm = [-e[1] / len, e[0] / len];
        if nrm[0] * (c[0] - a[0]) + nrm[1] * (c[1] - a[1]) < 0.0 {
            nrm = [-nrm[0], -nrm[1]];
        }
        m = m.min(nrm[0] * (p[0] - a[0]) + nrm[1] * (p[1] - a[1]));
    }
    m
}

/// Convex hull (counter-clockwise, Andrew's monotone chain).
pub fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let mut h: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &x in iter {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], x) <= 0.0 {
                h.pop();
            }
            h.push(x);
        }
        h.pop();
    }
    h
}

/// The capture-point bound of a push in `direction` at `q0`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CaptureBound {
    /// J_cp = m·ω·d (N·s).
    pub impulse: f64,
    /// Mass (kg).
    pub mass: f64,
    /// ω = √(g / z_com) (1/s).
    pub omega: f64,
    /// Distance from the CoM's ground projection to the support-polygon
    /// edge along the push (m).
    pub d: f64,
}

/// J_cp = m·ω·d: the impulse that puts the instantaneous capture point
/// (linear inverted pendulum, CoM at rest) on the support-polygon edge.
pub fn capture_bound(model: &Model, q0: &[f64], feet: &[Foot], direction: [f64; 3]) -> CaptureBound {
    let mut data = Data::<f64>::new(model);
    let c = center_of_mass(model, &mut data, q0);
    let mass = data.mass;
    frames_forward_kinematics(model, &mut data, q0);
    let pts: Vec<[f64; 2]> = feet
        .iter()
        .flat_map(|f| f.corners.iter().map(move |k| (f.frame, *k)))
        .map(|(fr, k)| {
            let p = data.o_m_f[fr].act_point(&k);
            [p[0], p[1]]
        })
        .collect();
    let hull = convex_hull(&pts);
    let g = (model.gravity[0].powi(2) + model.gravity[1].powi(2) + model.gravity[2].powi(2)).sqrt();
    // Height above the ground plane z = 0 of the simulator.
    let omega = (g / c[2]).sqrt();
    // Ray c + s·u against each hull edge; the nearest exit.
    let n = (direction[0].powi(2) + direction[1].powi(2)).sqrt();
    let u = [direction[0] / n, direction[1] / n];
    let mut d = f64::INFINITY;
    for i in 0..hull.len() {
        let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let den = u[0] * e[1] - u[1] * e[0];
        if den.abs() < 1e-15 {
            continue;
        }
        let w = [a[0] - c[0], a[1] - c[1]];
        let s = (w[0] * e[1] - w[1] * e[0]) / den;
        let r = (w[0] * u[1] - w[1] * u[0]) / den;
        if s >= 0.0 && (-1e-12..=1.0 + 1e-12).contains(&r) {
            d = d.min(s);
        }
    }
    CaptureBound {
        impulse: mass * omega * d,
        mass,
        omega,
        d,
    }
}

/// The fall rules of the module doc, checked step by step against the
/// sole placements and polygons of a [`Bench`] (or any start). A foot whose
/// `swing` flag is set is skipped (a lifted swing foot is not a fall).
#[derive(Clone, Debug)]
pub struct FallDetector {
    /// Sole origins at the start.
    pub soles0: Vec<[f64; 3]>,
    /// Sole polygons in their frames.
    pub polygons: Vec<Vec<[f64; 2]>>,
    /// Robot weight (N).
    pub weight: f64,
    /// Feet not checked (in the air by design).
    pub swing: Vec<bool>,
    edge_since: Vec<Option<f64>>,
}

impl FallDetector {
    /// Watching the feet of `b`.
    pub fn new(b: &Bench<'_>) -> Self {
        Self::from_parts(b.soles0.clone(), b.polygons.clone(), b.weight)
    }

    /// From sole origins, polygons and the weight.
    pub fn from_parts(soles0: Vec<[f64; 3]>, polygons: Vec<Vec<[f64; 2]>>, weight: f64) -> Self {
        let n = soles0.len();
        FallDetector {
            soles0,
            polygons,
            weight,
            swing: vec![false; n],
            edge_since: vec![None; n],
        }
    }

    /// The reason of a fall at this step, if any.
    pub fn check(&mut self, sim: &Sim<'_>) -> Option<String> {
        let t = sim.t;
        // Base tilt: the base z axis against the world's.
        let (x, y) = (sim.q[3], sim.q[4]);
        let r22 = 1.0 - 2.0 * (x * x + y * y);
        if r22 < MAX_TILT.cos() {
            return Some(format!("base tilt {:.1}°", r22.clamp(-1.0, 1.0).acos().to_degrees()));
        }
        for (fi, sole) in sim.info.soles.iter().enumerate() {
            if self.swing.get(fi).copied().unwrap_or(false) {
                self.edge_since[fi] = None;
                continue;
            }
            let d = [
                sole.trans[0] - self.soles0[fi][0],
                sole.trans[1] - self.soles0[fi][1],
                sole.trans[2] - self.soles0[fi][2],
            ];
            let slide = (d[0] * d[0] + d[1] * d[1]).sqrt();
            if d[2] > FOOT_MOTION || slide > FOOT_MOTION {
                return Some(format!(
                    "{} lifted {:.1} mm / slid {:.1} mm",
                    sim.feet[fi].name,
                    d[2] * 1e3,
                    slide * 1e3
                ));
            }
            let fs = &sim.info.forces[fi];
            let total: f64 = fs.iter().map(|f| f[2]).sum();
            let on_edge = if total > LOADED_FRACTION * self.weight {
                let corners = &sim.feet[fi].corners;
                let mut cop = [0.0, 0.0];
                for (f, c) in fs.iter().zip(corners) {
                    cop[0] += f[2] * c[0] / total;
                    cop[1] += f[2] * c[1] / total;
                }
                polygon_margin(&self.polygons[fi], cop) <= COP_EDGE
            } else {
                false
            };
            match (on_edge, self.edge_since[fi]) {
                (true, None) => self.edge_since[fi] = Some(t),
                (true, Some(t1)) if t - t1 > EDGE_TIME => {
                    return Some(format!(
                        "CoP on the edge of {} for > {} ms",
                        sim.feet[fi].name,
                        EDGE_TIME * 1e3
                    ));
                }
                (false, _) => self.edge_since[fi] = None,
                _ => {}
            }
        }
        None
    }
}

/// A settled robot ready to be pushed: the simulator after [`SETTLE`] and
/// the nominal references.
#[derive(Clone, Debug)]
pub struct Bench<'m> {
    /// The settled simulator.
    pub sim: Sim<'m>,
    /// The policy (cloned per run).
    pub policy: SimPolicy<'m>,
    /// Nominal CoM (that of q₀).
    pub com_nominal: [f64; 3],
    /// Sole origins at q₀.
    pub soles0: Vec<[f64; 3]>,
    /// Sole corner polygons in their frames (x, y).
    pub polygons: Vec<Vec<[f64; 2]>>,
    /// Robot weight (N).
    pub weight: f64,
    /// Wall time of the settling (s).
    pub settle_wall: f64,
    /// The nominal q₀.
    pub sim_q0: Vec<f64>,
}

impl<'m> Bench<'m> {
    /// Starts at q₀ at rest and settles for [`SETTLE`] under `policy`.
    pub fn new(
        model: &'m Model,
        q0: &[f64],
        feet: Vec<Foot>,
        opts: SimOptions,
        policy: SimPolicy<'m>,
    ) -> Result<Self, SimError> {
        let t0 = std::time::Instant::now();
        let mut data = Data::<f64>::new(model);
        let com_nominal = center_of_mass(model, &mut data, q0);
        let weight = data.mass * (model.gravity[2].abs());
        frames_forward_kinematics(model, &mut data, q0);
        let soles0 = feet.iter().map(|f| data.o_m_f[f.frame].trans).collect();
        let polygons = feet
            .iter()
            .map(|f| f.corners.iter().map(|c| [c[0], c[1]]).collect())
            .collect();
        let mut sim = Sim::new(model, q0.to_vec(), vec![0.0; model.nv], feet, opts)?;
        let mut pol = policy.clone();
        sim.run_until(SETTLE, &mut pol, |_| true)?;
        Ok(Bench {
            sim,
            policy,
            com_nominal,
            soles0,
            polygons,
            weight,
            settle_wall: t0.elapsed().as_secs_f64(),
            sim_q0: q0.to_vec(),
        })
    }

    /// Pushes with scenario `s` at `force` N (its direction, point,
    /// duration) and watches for the window.
    pub fn run(&self, s: &Scenario, force: f64) -> Result<RunReport, SimError> {
        let t0 = std::time::Instant::now();
        let mut sim = self.sim.clone();
        let model = sim.model();
        let frame = s.frame(model).ok_or_else(|| {
            SimError::Setup(format!(
                "scenario {}: the robot has none of the links {:?}",
                s.name, s.links
            ))
        })?;
        let start = sim.t;
        sim.pushes.push(Push {
            frame,
            point: s.point,
            force: [force * s.direction[0], force * s.direction[1], force * s.direction[2]],
            start,
            duration: s.duration,
        });
        let mut policy = self.policy.clone();
        let mut det = FallDetector::new(self);
        let mut fall: Option<(f64, String)> = None;
        let mut peak = 0.0f64;
        let mut trace = Vec::new();
        let mut frames = Vec::new();
        let end = start + s.duration + RECOVERY_WINDOW;
        let nominal = self.com_nominal;
        let err = |c: [f64; 3]| {
            ((c[0] - nominal[0]).powi(2) + (c[1] - nominal[1]).powi(2) + (c[2] - nominal[2]).powi(2)).sqrt()
        };
        let mut k = 0u64;
        let every = (sim.opts.control_dt / sim.opts.dt).round().max(1.0) as u64;
        let mut check = |sim: &Sim<'m>| -> bool {
            match det.check(sim) {
                Some(reason) => {
                    fall = Some((sim.t - start, reason));
                    false
                }
                None => true,
            }
        };
        while sim.t < end - 0.5 * sim.opts.dt {
            sim.step(&mut policy)?;
            if !check(&sim) {
                break;
            }
            k += 1;
            if k.is_multiple_of(every) {
                let e = err(sim.com());
                peak = peak.max(e);
                trace.push((sim.t - start, e));
                if k.is_multiple_of(10 * every) {
                    let q0 = &self.sim_q0;
                    frames.push((
                        sim.t - start,
                        sim.q.clone(),
                        sim.q[7..].iter().zip(&q0[7..]).map(|(a, b)| a - b).collect(),
                        sim.tau.clone(),
                    ));
                }
            }
        }
        let final_err = err(sim.com());
        peak = peak.max(final_err);
        let joint_rate = sim.v[6..].iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let outcome = match fall {
            Some((t, reason)) => Outcome::Fall { t, reason },
            None if final_err < COM_TOL && joint_rate < JOINT_RATE_TOL => Outcome::Recovered,
            None => Outcome::NotRecovered {
                com_error: final_err,
                joint_rate,
            },
        };
        Ok(RunReport {
            outcome,
            peak_com_error: peak,
            final_com_error: final_err,
            sim_time: sim.t,
            wall_time: t0.elapsed().as_secs_f64(),
            com_trace: trace,
            frames,
        })
    }

    /// The largest force (N) at the scenario's duration whose push is
    /// recovered, by bisection to `tol` N: doubling from the scenario's
    /// force until a push is not recovered, then halving the bracket.
    /// Returns (force, number of runs).
    pub fn max_rejected_force(&self, s: &Scenario, tol: f64) -> Result<(f64, usize), SimError> {
        bisect_recovered(s.force, tol, |f| Ok(self.run(s, f)?.outcome == Outcome::Recovered))
    }
}

/// The largest force whose push `recovered` says is recovered: doubling from
/// `start` until one is not (giving up above 1e5 N), then halving the bracket
/// to `tol`. Returns (force, number of runs). Shared by the in-house and the
/// MuJoCo benchmarks, so both bisect alike.
pub fn bisect_recovered<E>(
    start: f64,
    tol: f64,
    mut recovered: impl FnMut(f64) -> Result<bool, E>,
) -> Result<(f64, usize), E> {
    let mut runs = 0;
    let mut ok = |f: f64| -> Result<bool, E> {
        runs += 1;
        recovered(f)
    };
    let (mut lo, mut hi) = (0.0, start);
    while ok(hi)? {
        lo = hi;
        hi *= 2.0;
        if hi > 1e5 {
            return Ok((lo, runs));
        }
    }
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        if ok(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((lo, runs))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::sync::OnceLock;
    use tauforge::config::{Config, Controller};
    use tauforge::model::Model;

    pub(crate) fn setup() -> &'static (Model, Controller) {
        static S: OnceLock<(Model, Controller)> = OnceLock::new();
        S.get_or_init(|| {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/humanoid38.toml");
            let cfg = Config::from_toml_file(std::path::Path::new(path)).unwrap();
            let model = cfg.load_model().unwrap();
            let c = cfg.design_controller(&model).unwrap().unwrap();
            (model, c)
        })
    }

    /// Runs `sim` under `pol` for `secs` and returns the largest distance
    /// of the CoM from `c0`, sampled every 20 steps.
    pub(crate) fn worst_com_drift(sim: &mut Sim<'_>, pol: &mut SimPolicy<'_>, c0: [f64; 3], secs: f64) -> f64 {
        let mut worst = 0.0f64;
        let t_end = sim.t + secs;
        let mut k = 0;
        while sim.t < t_end {
            sim.step(pol).unwrap();
            k += 1;
            if k % 20 == 0 {
                let c = sim.com();
                worst = worst.max(((c[0] - c0[0]).powi(2) + (c[1] - c0[1]).powi(2) + (c[2] - c0[2]).powi(2)).sqrt());
            }
        }
        worst
    }

    pub(crate) fn bench(name: &str, dt: f64) -> Bench<'static> {
        let (model, c) = setup();
        let e = &c.schedule.entries[0];
        let feet = feet_of(c, e.set).unwrap();
        let pol = crate::controllers::policy(model, c, name, &e.pose).unwrap();
        Bench::new(
            model,
            &e.q0,
            feet,
            SimOptions {
                dt,
                ..Default::default()
            },
            pol,
        )
        .unwrap()
    }

    #[test]
    fn scenario_full_lqr_holds_the_pose_com_drift_below_1mm_over_10s() {
        let b = bench("lqr", 5e-4);
        let mut sim = b.sim.clone();
        let mut pol = b.policy.clone();
        let c0 = sim.com();
        let worst = worst_com_drift(&mut sim, &mut pol, c0, 10.0);
        println!("CoM drift over 10 s: {:.4} mm", worst * 1e3);
        assert!(worst < 1e-3, "CoM drift {:.3} mm", worst * 1e3);
    }

    /// Every gain-table entry of examples/humanoid38.toml, started at its
    /// own q₀ at rest, holds it unpushed for 2 s under its own LQR: no fall,
    /// CoM within 1 mm of q₀'s, ‖θ̇‖∞ < [`JOINT_RATE_TOL`] at the end.
    ///
    /// `squat_0.6` held only once the example config weights both ankle
    /// rolls' torques ×30 (`r_joints`). With r = 1 on them it fell 0.318 s
    /// in (r_sole lifted −11.6 mm / slid 28.7 mm, ‖θ̇‖∞ 384 rad/s): an
    /// ankle-roll oscillation against the compliant sole (k = 10⁶ N/m,
    /// d = 5·10³ N·s/m per corner) growing from 0.07 s, which the design,
    /// rigid-contact, does not see. ×1.5 already holds; measured with ×30:
    /// CoM drift 0.34 / 0.30 / 0.22 mm (stand / squat_0.3 / squat_0.6),
    /// ‖θ̇‖∞ ≤ 4.6·10⁻⁵ rad/s at 2 s.
    #[test]
    fn scenario_every_table_entry_holds_its_pose_unpushed_2s() {
        let (model, c) = setup();
        let mut bad = Vec::new();
        for e in &c.schedule.entries {
            let feet = feet_of(c, e.set).unwrap();
            let mut pol = crate::controllers::policy(model, c, "lqr", &e.pose).unwrap();
            let mut sim = Sim::new(model, e.q0.clone(), vec![0.0; model.nv], feet, SimOptions::default()).unwrap();
            let c0 = sim.com();
            let mut data = Data::<f64>::new(model);
            frames_forward_kinematics(model, &mut data, &e.q0);
            let soles0 = sim.feet.iter().map(|f| data.o_m_f[f.frame].trans).collect();
            let polygons = sim
                .feet
                .iter()
                .map(|f| f.corners.iter().map(|k| [k[0], k[1]]).collect())
                .collect();
            let mut det = FallDetector::from_parts(soles0, polygons, data.mass * model.gravity[2].abs());
            let mut fall = None;
            while sim.t < 2.0 {
                if let Err(err) = sim.step(&mut pol) {
                    fall = Some(format!("{err}"));
                    break;
                }
                if let Some(r) = det.check(&sim) {
                    fall = Some(format!("t = {:.3} s: {r}", sim.t));
                    break;
                }
            }
            let cc = sim.com();
            let drift = ((cc[0] - c0[0]).powi(2) + (cc[1] - c0[1]).powi(2) + (cc[2] - c0[2]).powi(2)).sqrt();
            let rate = sim.v[6..].iter().fold(0.0f64, |a, x| a.max(x.abs()));
            println!(
                "{}: {:?}, CoM drift {:.4} mm, ‖θ̇‖∞ {:.2e} rad/s",
                e.pose,
                fall,
                drift * 1e3,
                rate
            );
            if fall.is_some() || drift > 1e-3 || rate > JOINT_RATE_TOL {
                bad.push(format!(
                    "{}: {:?}, drift {:.3} mm, rate {:.3}",
                    e.pose,
                    fall,
                    drift * 1e3,
                    rate
                ));
            }
        }
        assert!(bad.is_empty(), "{bad:?}");
    }

    #[test]
    fn scenario_full_lqr_recovers_push_back_150() {
        let b = bench("lqr", 5e-4);
        let s = scenario("push-back-150").unwrap();
        let r = b.run(s, s.force).unwrap();
        assert_eq!(r.outcome, Outcome::Recovered, "{r:?}");
        assert!(r.peak_com_error > 1e-3, "the push did nothing: {r:?}");
    }

    /// The headline push figure (README "Status", docs/results.md "Push
    /// recovery"): the full LQR of examples/humanoid38.toml recovers the
    /// scenario's own 200 N × 0.1 s push-back, and its largest rejected
    /// push is 20.4 N·s — recovered at 200, 202 and 204 N, falls at 205 N:
    /// the margin above 200 N is 2.0–2.5 %, resolved to 1 N (0.5 %).
    #[test]
    fn scenario_full_lqr_push_back_200_n_and_its_margin() {
        let b = bench("lqr", 5e-4);
        let s = scenario("push-back").unwrap();
        assert_eq!(s.force, 200.0);
        let mut bad = Vec::new();
        for (f, recovered) in PUSH_BACK_MARGIN {
            let r = b.run(s, f).unwrap();
            println!(
                "push-back {f} N: {:?}, peak CoM error {:.1} mm",
                r.outcome,
                r.peak_com_error * 1e3
            );
            if (r.outcome == Outcome::Recovered) != recovered {
                bad.push(format!("{f} N: {:?}", r.outcome));
            }
        }
        assert!(bad.is_empty(), "{bad:?}");
    }

    /// Forces (N) of [`scenario_full_lqr_push_back_200_n_and_its_margin`]
    /// and whether each is recovered.
    const PUSH_BACK_MARGIN: [(f64, bool); 4] = [(200.0, true), (202.0, true), (204.0, true), (205.0, false)];

    /// The talos_reduced figure of README "Status" and docs/results.md:
    /// the full LQR of examples/talos_reduced.toml rejects 17.8 N·s on the
    /// back — recovered at 178 N, falls at 179 N (1 N resolution).
    #[test]
    fn scenario_full_lqr_push_back_margin_talos_reduced() {
        if tauforge::testdata::require_example_robot_data("scenario_full_lqr_push_back_margin_talos_reduced").is_none()
        {
            return;
        }
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/talos_reduced.toml");
        let cfg = Config::from_toml_file(std::path::Path::new(path)).unwrap();
        let model = cfg.load_model().unwrap();
        let c = cfg.design_controller(&model).unwrap().unwrap();
        let e = &c.schedule.entries[0];
        let pol = crate::controllers::policy(&model, &c, "lqr", &e.pose).unwrap();
        let b = Bench::new(&model, &e.q0, feet_of(&c, e.set).unwrap(), SimOptions::default(), pol).unwrap();
        let s = scenario("push-back").unwrap();
        let mut bad = Vec::new();
        for (f, recovered) in PUSH_BACK_MARGIN_TALOS {
            let r = b.run(s, f).unwrap();
            println!(
                "talos_reduced push-back {f} N: {:?}, peak CoM error {:.1} mm",
                r.outcome,
                r.peak_com_error * 1e3
            );
            if (r.outcome == Outcome::Recovered) != recovered {
                bad.push(format!("{f} N: {:?}", r.outcome));
            }
        }
        assert!(bad.is_empty(), "{bad:?}");
    }

    /// Forces (N) of [`scenario_full_lqr_push_back_margin_talos_reduced`].
    const PUSH_BACK_MARGIN_TALOS: [(f64, bool); 2] = [(178.0, true), (179.0, false)];

    #[test]
    fn scenario_fall_detector_triggers_far_above_the_bound() {
        let (model, c) = setup();
        let e = &c.schedule.entries[0];
        let s = scenario("push-back").unwrap();
        let cp = capture_bound(model, &e.q0, &feet_of(c, e.set).unwrap(), s.direction);
        // Plausible bound: 70 kg, ω ≈ 3.2 /s, d of the order of the half foot.
        assert!(cp.impulse > 10.0 && cp.impulse < 100.0, "{cp:?}");
        let b = bench("lqr", 5e-4);
        let r = b.run(s, 4.0 * cp.impulse / s.duration).unwrap();
        assert!(matches!(r.outcome, Outcome::Fall { .. }), "{r:?}");
    }

    #[test]
    fn scenario_geometry_margin_and_hull() {
        let sq = [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]];
        assert!((polygon_margin(&sq, [0.0, 0.0]) - 1.0).abs() < 1e-12);
        assert!((polygon_margin(&sq, [0.9, 0.0]) - 0.1).abs() < 1e-12);
        assert!(polygon_margin(&sq, [1.5, 0.0]) < 0.0);
        let mut pts = sq.to_vec();
        pts.push([0.2, 0.3]);
        assert_eq!(convex_hull(&pts).len(), 4);
    }

    /// The emitted-equivalent tick in the nonlinear simulator, unpushed:
    /// with the former uniform joint PD (200, 0.8) the wrist yaws
    /// (I ≈ 4.2e-4 kg·m²) chattered at their ±20 N·m limit, ‖θ̇‖∞ ≈ 24
    /// rad/s, so this run was NotRecovered; per-unit-inertia gains hold it.
    #[test]
    fn reduced_law_tick_holds_the_pose_in_the_simulator() {
        for name in ["k2", "k5"] {
            let b = bench(name, 5e-4);
            let r = b.run(scenario("push-back").unwrap(), 0.0).unwrap();
            println!("{name} unpushed: {:?}", r.outcome);
            assert_eq!(r.outcome, Outcome::Recovered, "{name}");
        }
    }
}
