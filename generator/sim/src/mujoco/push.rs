//! The push scenarios of [`crate::scenario`] on MuJoCo ([`super::backend`]),
//! with physical fall criteria only (docs/mujoco.md):
//!
//! **Fall** (any of, checked after every control tick):
//! - a sole corner lifts more than [`FOOT_MOTION`] above, or slides more
//!   than [`FOOT_MOTION`] horizontally from, where it is at q₀;
//! - the base tilts more than [`MAX_TILT`];
//! - the base origin drops more than [`BASE_DROP`] below its height at q₀.
//!
//! **Recovered** as in the in-house simulator: no fall, and at the end of
//! the window ([`RECOVERY_WINDOW`] after the push) the CoM is within
//! [`COM_TOL`] of that of q₀ and ‖θ̇‖∞ < [`JOINT_RATE_TOL`].
//!
//! The robot starts at q₀ at rest and settles [`SETTLE`] under the
//! controller before the push, like the in-house benchmark.

use super::backend::{MjSim, Sensing};
use crate::controllers::SimPolicy;
use crate::integrator::{Foot, Push};
use crate::mjcf::{MjcfContact, MjcfOptions};
use crate::scenario::{
    Outcome, RunReport, Scenario, COM_TOL, FOOT_MOTION, JOINT_RATE_TOL, MAX_TILT, RECOVERY_WINDOW, SETTLE,
};
use tauforge::engine::com::center_of_mass;
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::Data;
use tauforge::model::Model;

/// Largest drop of the base origin (m).
pub const BASE_DROP: f64 = 0.10;

/// World positions of every foot's corners at q.
fn corners_at(model: &Model, data: &mut Data<f64>, feet: &[Foot], q: &[f64]) -> Vec<Vec<[f64; 3]>> {
    forward_kinematics(model, data, q);
    feet.iter()
        .map(|f| {
            let m = frame_placement(model, data, f.frame);
            f.corners
                .iter()
                .map(|c| {
                    let r = &m.rot;
                    [
                        r[0][0] * c[0] + r[0][1] * c[1] + r[0][2] * c[2] + m.trans[0],
                        r[1][0] * c[0] + r[1][1] * c[1] + r[1][2] * c[2] + m.trans[1],
                        r[2][0] * c[0] + r[2][1] * c[1] + r[2][2] * c[2] + m.trans[2],
                    ]
                })
                .collect()
        })
        .collect()
}

/// A robot settled in MuJoCo, ready to be pushed.
#[derive(Clone, Debug)]
pub struct MjBench<'m> {
    /// The settled simulation.
    pub sim: MjSim<'m>,
    /// The policy (cloned per run).
    pub policy: SimPolicy<'m>,
    /// The feet watched.
    pub feet: Vec<Foot>,
    /// Nominal CoM (that of q₀).
    pub com_nominal: [f64; 3],
    /// Sole corners at q₀ (world).
    pub corners0: Vec<Vec<[f64; 3]>>,
    /// Base height at q₀.
    pub base_z0: f64,
    /// Wall time of the settling (s).
    pub settle_wall: f64,
    /// The fall of the settling, if it fell.
    pub settle_fall: Option<(f64, String)>,
    /// The nominal q₀.
    pub q0: Vec<f64>,
}

impl<'m> MjBench<'m> {
    /// MuJoCo at q₀ at rest on the MJCF of `model` with `contacts` and
    /// options `o`, the policy ticking every `control_dt`, settled for
    /// [`SETTLE`], seeing the state through `sensing` (noise, delay).
    pub fn new(
        model: &'m Model,
        q0: &[f64],
        feet: Vec<Foot>,
        contacts: &[MjcfContact],
        o: &MjcfOptions,
        control_dt: f64,
        sensing: Sensing,
        policy: SimPolicy<'m>,
    ) -> Result<Self, String> {
        let t0 = std::time::Instant::now();
        let mut data = Data::<f64>::new(model);
        let com_nominal = center_of_mass(model, &mut data, q0);
        let corners0 = corners_at(model, &mut data, &feet, q0);
        let mut sim = MjSim::new(model, contacts, o, control_dt, q0, &vec![0.0; model.nv])?;
        sim.set_sensing(sensing);
        let mut b = MjBench {
            sim,
            policy,
            feet,
            com_nominal,
            corners0,
            base_z0: q0[2],
            settle_wall: 0.0,
            settle_fall: None,
            q0: q0.to_vec(),
        };
        let mut pol = b.policy.clone();
        let mut data = Data::<f64>::new(model);
        while b.sim.t < SETTLE - 0.5 * control_dt {
            b.sim.tick(&mut pol)?;
            if b.settle_fall.is_none() {
                let (q, _) = b.sim.state();
                if let Some(r) = b.fall(&mut data, &q) {
                    b.settle_fall = Some((b.sim.t, r));
                }
            }
        }
        b.settle_wall = t0.elapsed().as_secs_f64();
        Ok(b)
    }

    /// The reason of a fall at q, if any.
    pub fn fall(&self, data: &mut Data<f64>, q: &[f64]) -> Option<String> {
        // Base tilt: the base z axis against the world's.
        let (x, y) = (q[3], q[4]);
        let r22 = 1.0 - 2.0 * (x * x + y * y);
        if r22 < MAX_TILT.cos() {
            return Some(format!("base tilt {:.1}°", r22.clamp(-1.0, 1.0).acos().to_degrees()));
        }
        if self.base_z0 - q[2] > BASE_DROP {
            return Some(format!("base dropped {:.1} cm", (self.base_z0 - q[2]) * 1e2));
        }
        let now = corners_at(self.sim.model, data, &self.feet, q);
        for (fi, (cs, cs0)) in now.iter().zip(&self.corners0).enumerate() {
            for (ci, (c, c0)) in cs.iter().zip(cs0).enumerate() {
                let lift = c[2] - c0[2];
                let slide = ((c[0] - c0[0]).powi(2) + (c[1] - c0[1]).powi(2)).sqrt();
                if lift > FOOT_MOTION || slide > FOOT_MOTION {
                    return Some(format!(
                        "{} corner {ci} lifted {:.1} mm / slid {:.1} mm",
                        self.feet[fi].name,
                        lift * 1e3,
                        slide * 1e3
                    ));
                }
            }
        }
        None
    }

    /// Pushes with scenario `s` at `force` N (0: no push, the robot just
    /// stands for the window) and watches for the window.
    pub fn run(&self, s: &Scenario, force: f64) -> Result<RunReport, String> {
        let t0 = std::time::Instant::now();
        let mut sim = self.sim.clone();
        let model = sim.model;
        let frame = s
            .frame(model)
            .ok_or_else(|| format!("scenario {}: the robot has none of the links {:?}", s.name, s.links))?;
        let start = sim.t;
        if force != 0.0 {
            sim.push(Push {
                frame,
                point: s.point,
                force: [force * s.direction[0], force * s.direction[1], force * s.direction[2]],
                start,
                duration: s.duration,
            })?;
        }
        let mut policy = self.policy.clone();
        let mut data = Data::<f64>::new(model);
        let nominal = self.com_nominal;
        let err = |c: [f64; 3]| {
            ((c[0] - nominal[0]).powi(2) + (c[1] - nominal[1]).powi(2) + (c[2] - nominal[2]).powi(2)).sqrt()
        };
        let end = start + s.duration + RECOVERY_WINDOW;
        let (mut peak, mut trace, mut fall) = (0.0f64, Vec::new(), None);
        let mut frames = Vec::new();
        let q0j = &self.q0[7..];
        let mut k = 0u64;
        while sim.t < end - 0.5 * sim.control_dt {
            sim.tick(&mut policy)?;
            let (q, _) = sim.state();
            if let Some(r) = self.fall(&mut data, &q) {
                fall = Some((sim.t - start, r));
                break;
            }
            let e = err(center_of_mass(model, &mut data, &q));
            peak = peak.max(e);
            trace.push((sim.t - start, e));
            k += 1;
            if k.is_multiple_of(10) {
                frames.push((
                    sim.t - start,
                    q.clone(),
                    q[7..].iter().zip(q0j).map(|(a, b)| a - b).collect(),
                    sim.tau.clone(),
                ));
            }
        }
        let (q, v) = sim.state();
        let final_err = err(center_of_mass(model, &mut data, &q));
        peak = peak.max(final_err);
        let joint_rate = v[6..].iter().fold(0.0f64, |a, x| a.max(x.abs()));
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
}

impl MjBench<'_> {
    /// The largest force (N) at the scenario's duration whose push is
    /// recovered, by the in-house benchmark's bisection
    /// ([`crate::scenario::Bench::max_rejected_force`]): doubling from the
    /// scenario's force until a push is not recovered, then halving the
    /// bracket to `tol` N. Returns (force, number of runs).
    pub fn max_rejected_force(&self, s: &Scenario, tol: f64) -> Result<(f64, usize), String> {
        crate::scenario::bisect_recovered(s.force, tol, |f| Ok(self.run(s, f)?.outcome == Outcome::Recovered))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mjcf::contacts_of;
    use crate::scenario::{feet_of, scenario};

    /// humanoid38's config re-designed as `kind = "lqr-momentum"` with that
    /// kind's default weights and no reduced controllers (as
    /// `tauforge simulate --controller lqr-momentum` does).
    fn momentum_setup() -> &'static (Model, tauforge::config::Controller) {
        static S: std::sync::OnceLock<(Model, tauforge::config::Controller)> = std::sync::OnceLock::new();
        S.get_or_init(|| {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/humanoid38.toml");
            let mut cfg = tauforge::config::Config::from_toml_file(std::path::Path::new(path)).expect("config");
            let model = cfg.load_model().expect("model");
            let spec = cfg.controller.as_mut().expect("[controller]");
            spec.kind = tauforge::config::tables::ControllerKind::LqrMomentum;
            spec.q_pos = None;
            spec.q_vel = None;
            cfg.reduced.clear();
            let c = cfg.design_controller(&model).expect("design").expect("controller");
            (model, c)
        })
    }

    /// humanoid38's controller `name` in MuJoCo (`lqr-momentum`: the
    /// re-designed table's law), settled at the first table pose.
    fn humanoid_bench(name: &str) -> MjBench<'static> {
        let (model, c) = if name == "lqr-momentum" {
            momentum_setup()
        } else {
            crate::scenario::tests::setup()
        };
        let name = if name == "lqr-momentum" { "lqr" } else { name };
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/humanoid38.toml");
        let cfg = tauforge::config::Config::from_toml_file(std::path::Path::new(path)).expect("config");
        let contacts = contacts_of(&cfg, model).expect("contacts");
        let e = &c.schedule.entries[0];
        let feet = feet_of(c, e.set).expect("feet");
        let pol = crate::controllers::policy(model, c, name, &e.pose).expect("policy");
        let dt = c.resolved.options.dt.unwrap_or(1e-3);
        MjBench::new(
            model,
            &e.q0,
            feet,
            &contacts,
            &MjcfOptions::default(),
            dt,
            Sensing::default(),
            pol,
        )
        .expect("MuJoCo bench")
    }

    /// The emitted tick (the engine-side law, the runtime's `step`) in
    /// MuJoCo at the config's 1 kHz, ZOH, 0.5 ms physics: humanoid38's full
    /// LQR settles without a fall, stands 3.1 s unpushed (recovered: CoM
    /// within 1 cm of q₀'s), and recovers 100 N × 0.1 s on the back of the
    /// torso. A 300 N × 0.1 s push falls (the stance sole slides 1 cm), so
    /// the criteria can fail.
    #[test]
    fn mujoco_full_lqr_stands_and_recovers_a_100n_back_push() {
        let b = humanoid_bench("lqr");
        assert_eq!(b.settle_fall, None);
        let s = scenario("push-back").expect("push-back");
        let stand = b.run(s, 0.0).expect("run");
        println!(
            "unpushed: {:?}, CoM error peak {:.2} mm",
            stand.outcome,
            stand.peak_com_error * 1e3
        );
        assert_eq!(stand.outcome, Outcome::Recovered);
        assert!(stand.sim_time - SETTLE >= 2.0);
        let r = b.run(s, 100.0).expect("run");
        println!(
            "100 N back: {:?}, CoM error peak {:.1} mm",
            r.outcome,
            r.peak_com_error * 1e3
        );
        assert_eq!(r.outcome, Outcome::Recovered);
        let big = b.run(s, 300.0).expect("run");
        println!("300 N back: {:?}", big.outcome);
        assert!(matches!(big.outcome, Outcome::Fall { .. }), "{:?}", big.outcome);
    }

    /// Runs humanoid38's `ctrl` in MuJoCo against scenario `name` at
    /// 150 N × 0.1 s; returns whether it recovered, printing the outcome.
    fn mason_run(ctrl: &str, name: &str) -> bool {
        let b = humanoid_bench(ctrl);
        let r = b.run(scenario(name).expect("scenario"), 150.0).expect("run");
        println!(
            "{ctrl} {name} 150 N: {:?} (peak CoM error {:.1} mm)",
            r.outcome,
            r.peak_com_error * 1e3
        );
        r.outcome == Outcome::Recovered
    }

    /// Mason, Righetti & Schaal 2014 (full-humanoid simulation, Fig. 5),
    /// from the back: the full-dynamics LQR and the LQR-momentum recover
    /// 150 N × 0.1 s on the torso; the PD from the LQR diagonal does not.
    /// One fixed-force run each, in MuJoCo.
    #[test]
    fn mujoco_mason2014_150n_back_recovered_by_lqr_and_momentum_not_by_pd() {
        let lqr = mason_run("lqr", "push-back-150");
        let momentum = mason_run("lqr-momentum", "push-back-150");
        let pd = mason_run("pd", "push-back-150");
        assert!(lqr && momentum && !pd, "lqr {lqr}, lqr-momentum {momentum}, pd {pd}");
    }

    /// The same claim from the front. Not reproduced on humanoid38
    /// (docs/mujoco.md): 150 N × 0.1 s = 15 N·s is above the robot's
    /// capture-point bound for a push from the front (J_cp = 14.1 N·s: the
    /// CoM stands 6.3 cm in front of the heel edge); both controllers fall
    /// (the toes lift 1 cm), so the test is ignored until a controller
    /// beats the ankle-strategy bound.
    #[test]
    #[ignore = "Mason 2014's 150 N front push is not reproduced on humanoid38 (docs/mujoco.md)"]
    fn mujoco_mason2014_150n_front_recovered_by_lqr_and_momentum() {
        let lqr = mason_run("lqr", "push-front");
        let momentum = mason_run("lqr-momentum", "push-front");
        assert!(lqr && momentum, "lqr {lqr}, lqr-momentum {momentum}");
    }

    /// Yamane 2012: the 2- and 5-DoF reduced controllers recover a 200 N ×
    /// 0.1 s push on the back of the torso (push-back's own force). One
    /// fixed-force run each, in MuJoCo. (In the in-house simulator both
    /// fall on its CoP-edge rule, docs/results.md.)
    #[test]
    fn mujoco_yamane2012_200n_back_recovered_by_k2_and_k5() {
        let s = scenario("push-back").expect("push-back");
        assert_eq!(s.force, 200.0);
        let mut out = Vec::new();
        for ctrl in ["k2", "k5"] {
            let b = humanoid_bench(ctrl);
            let r = b.run(s, s.force).expect("run");
            println!(
                "{ctrl} push-back 200 N: {:?} (peak CoM error {:.1} mm)",
                r.outcome,
                r.peak_com_error * 1e3
            );
            out.push((ctrl, r.outcome));
        }
        assert!(out.iter().all(|(_, o)| *o == Outcome::Recovered), "{out:?}");
    }

    /// talos_reduced (example-robot-data) with its example config: the
    /// full-LQR tick in MuJoCo settles, stands unpushed and recovers
    /// 150 N × 0.1 s on the back of the torso; 300 N falls.
    #[test]
    fn mujoco_talos_reduced_full_lqr_stands_and_recovers_150n_back() {
        let Some((cfg, model, contacts, o)) = crate::mujoco::backend::tests::example("talos_reduced") else {
            return;
        };
        let c = cfg.design_controller(&model).expect("design").expect("controller");
        let e = &c.schedule.entries[0];
        let feet = feet_of(&c, e.set).expect("feet");
        let pol = crate::controllers::policy(&model, &c, "lqr", &e.pose).expect("policy");
        let dt = c.resolved.options.dt.unwrap_or(1e-3);
        let b = MjBench::new(&model, &e.q0, feet, &contacts, &o, dt, Sensing::default(), pol).expect("MuJoCo bench");
        assert_eq!(b.settle_fall, None);
        let s = scenario("push-back-150").expect("scenario");
        let stand = b.run(s, 0.0).expect("run");
        let push = b.run(s, 150.0).expect("run");
        let big = b.run(s, 300.0).expect("run");
        println!(
            "talos_reduced: unpushed {:?}, 150 N back {:?}, 300 N back {:?}",
            stand.outcome, push.outcome, big.outcome
        );
        assert_eq!(stand.outcome, Outcome::Recovered);
        assert_eq!(push.outcome, Outcome::Recovered);
        assert!(matches!(big.outcome, Outcome::Fall { .. }), "{:?}", big.outcome);
    }

    /// Sensing on MuJoCo as in the in-house simulator: the same noise seed
    /// gives the same run, another seed or the one-tick delay a different
    /// one; humanoid38's full LQR still recovers 100 N from the back with
    /// the delay and with 1 mrad / 10 mrad/s noise.
    #[test]
    fn mujoco_noise_is_seeded_and_delay_changes_the_run() {
        let (model, c) = crate::scenario::tests::setup();
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/humanoid38.toml");
        let cfg = tauforge::config::Config::from_toml_file(std::path::Path::new(path)).expect("config");
        let contacts = contacts_of(&cfg, model).expect("contacts");
        let e = &c.schedule.entries[0];
        let s = scenario("push-back").expect("push-back");
        let run = |sensing: Sensing| {
            let feet = feet_of(c, e.set).expect("feet");
            let pol = crate::controllers::policy(model, c, "lqr", &e.pose).expect("policy");
            let b = MjBench::new(
                model,
                &e.q0,
                feet,
                &contacts,
                &MjcfOptions::default(),
                1e-3,
                sensing,
                pol,
            )
            .expect("bench");
            b.run(s, 100.0).expect("run")
        };
        let noise = |seed| Sensing {
            delay: false,
            noise: Some(crate::integrator::Noise { q: 1e-3, v: 1e-2, seed }),
        };
        let (a, b, other) = (run(noise(1)), run(noise(1)), run(noise(2)));
        let delayed = run(Sensing {
            delay: true,
            noise: None,
        });
        let plain = run(Sensing::default());
        println!("noise: {:?}; delay: {:?}", a.outcome, delayed.outcome);
        assert_eq!(a.com_trace, b.com_trace);
        assert_ne!(a.com_trace, other.com_trace);
        assert_ne!(delayed.com_trace, plain.com_trace);
        assert_eq!(a.outcome, Outcome::Recovered);
        assert_eq!(delayed.outcome, Outcome::Recovered);
    }

    #[test]
    #[ignore = "exploration: cargo test --features mujoco -- --ignored mujoco_push_sweep --nocapture"]
    fn mujoco_push_sweep() {
        let b = humanoid_bench("lqr");
        println!("settle fall: {:?}", b.settle_fall);
        for name in ["push-back", "push-front", "push-side", "push-shoulder"] {
            let s = scenario(name).unwrap();
            for f in [0.0, 100.0, 150.0, 200.0, 250.0, 300.0] {
                let r = b.run(s, f).unwrap();
                println!(
                    "{name} {f} N: {:?} peak {:.1} mm final {:.1} mm wall {:.1} s",
                    r.outcome,
                    r.peak_com_error * 1e3,
                    r.final_com_error * 1e3,
                    r.wall_time
                );
            }
        }
    }
}
