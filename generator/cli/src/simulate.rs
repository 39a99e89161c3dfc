//! `tauforge simulate CONFIG --scenario NAME [--controller NAME] [--json]`:
//! designs the config's controller, settles the robot at the first pose
//! (or `--pose`), pushes it and prints the outcome, the peak CoM error and
//! the simulated-time / wall-time ratio. `--max` also bisects the largest
//! rejected force and compares its impulse with the capture-point bound.
//! For a `NAME-qp` controller it also prints the QP's cost per tick.
//! `squat` (`--frequency`, `--amplitude`; `--controller lqr`,
//! `lqr-scheduled` or `lqr-id`), `pose-change` (`lqr`, `lqr-id`) and
//! `contact-switch` run the tracking scenarios and print their reports;
//! `--trace` prints the contact switch's per-tick loads to stderr.

use serde_json::json;
use std::path::Path;
use tauforge::config::{Config, Controller};
use tauforge_sim::controllers::policy;
use tauforge_sim::integrator::{Noise, SimOptions};
use tauforge_sim::scenario::{capture_bound, feet_of, scenario, Bench, SCENARIOS};

/// Options of `simulate`.
#[derive(Clone, Debug)]
pub struct SimulateArgs {
    /// Scenario name.
    pub scenario: String,
    /// Controller name.
    pub controller: String,
    /// Pose (default: the first of the table).
    pub pose: Option<String>,
    /// Force override (N).
    pub force: Option<f64>,
    /// Bisect the largest rejected force.
    pub max: bool,
    /// Integration step (s).
    pub dt: f64,
    /// One-tick delay.
    pub delay: bool,
    /// Sensor noise standard deviation on joint positions (rad); velocities get 10×.
    pub noise: Option<f64>,
    /// JSON output.
    pub json: bool,
    /// Squat frequency (Hz).
    pub frequency: f64,
    /// Squat amplitude (m).
    pub amplitude: f64,
    /// Contact switch: print the CoM error and the feet's loads every 20th
    /// control tick to stderr ([`tauforge_sim::contact_switch::ContactSwitch::trace`]).
    pub trace: bool,
    /// The simulator of the push scenarios: `internal` or `mujoco`.
    pub sim: String,
}

/// The tracking scenarios (not pushes): `squat`, `pose-change`,
/// `contact-switch`, each with the full LQR's gain table.
pub const TRACKING: [&str; 3] = ["squat", "pose-change", "contact-switch"];

/// The simulator options of `--dt`, `--delay` and `--noise` (seed 1;
/// velocities get 10× the position noise), the rest default: the same for
/// the push and the tracking scenarios.
fn sim_options(a: &SimulateArgs) -> SimOptions {
    SimOptions {
        dt: a.dt,
        delay: a.delay,
        noise: a.noise.map(|q| Noise {
            q,
            v: 10.0 * q,
            seed: 1,
        }),
        ..SimOptions::default()
    }
}

fn run_tracking(config: &Path, a: &SimulateArgs) -> Result<(), Box<dyn std::error::Error>> {
    use tauforge_sim::{contact_switch, pose_change, squat};
    let cfg = Config::from_toml_file(config)?;
    let model = cfg.load_model()?;
    let c = design(&cfg, &model, false, config)?;
    let opts = sim_options(a);
    let v = match a.scenario.as_str() {
        "squat" => {
            let g = match a.controller.as_str() {
                "lqr" => squat::SquatGains::Fixed,
                "lqr-scheduled" => squat::SquatGains::Scheduled,
                "lqr-id" => squat::SquatGains::FixedInverseDynamics,
                o => return Err(format!("--controller {o}: the squat runs lqr (fixed K, τ₀), lqr-scheduled or lqr-id (fixed K, inverse-dynamics feed-forward)").into()),
            };
            let sq = squat::Squat::prepare(&model, &c, 0, a.amplitude)?;
            serde_json::to_value(squat::run(&model, &c, &sq, opts, a.frequency, g)?)?
        }
        "pose-change" => {
            let id = match a.controller.as_str() {
                "lqr" => false,
                "lqr-id" => true,
                o => return Err(format!("--controller {o}: pose-change runs lqr (the table) or lqr-id").into()),
            };
            let pc = pose_change::PoseChange::prepare(&model, &c, 0)?;
            serde_json::to_value(pose_change::run(&model, &c, &pc, opts, id)?)?
        }
        _ => {
            let c2 = match contact_switch::single_support_config(&cfg, &model, &c)? {
                Some(cfg2) => cfg2.design_controller(&model)?.ok_or("no controller")?,
                None => c,
            };
            let cs = contact_switch::ContactSwitch {
                trace: a.trace,
                ..contact_switch::ContactSwitch::prepare(&model, &c2)?
            };
            serde_json::to_value(contact_switch::run(&model, &c2, &cs, opts)?)?
        }
    };
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({ "scenario": a.scenario, "controller": a.controller, "report": v }))?
        );
    } else {
        println!("scenario {}, controller {}", a.scenario, a.controller);
        if let Some(o) = v.as_object() {
            for (k, x) in o {
                println!("{k}: {x}");
            }
        }
    }
    Ok(())
}

/// Designs `cfg`'s controller for `model`; with `momentum`, the same
/// config re-designed as `kind = "lqr-momentum"` with that kind's default
/// weights (Mason 2014, eqs. (19)-(27)) and without its reduced
/// controllers.
pub fn design(
    cfg: &Config,
    model: &tauforge::model::Model,
    momentum: bool,
    config: &Path,
) -> Result<Controller, Box<dyn std::error::Error>> {
    let mut cfg = cfg.clone();
    if momentum {
        let spec = cfg
            .controller
            .as_mut()
            .ok_or_else(|| format!("{}: no [controller] table", config.display()))?;
        spec.kind = tauforge::config::tables::ControllerKind::LqrMomentum;
        spec.q_pos = None;
        spec.q_vel = None;
        cfg.reduced.clear();
    }
    Ok(cfg
        .design_controller(model)?
        .ok_or_else(|| format!("{}: no [controller] table", config.display()))?)
}

/// Runs `simulate`.
pub fn run(config: &Path, a: &SimulateArgs) -> Result<(), Box<dyn std::error::Error>> {
    if a.trace && a.scenario != "contact-switch" {
        return Err(format!(
            "--trace: only the contact-switch scenario has a trace, not {}",
            a.scenario
        )
        .into());
    }
    if TRACKING.contains(&a.scenario.as_str()) {
        if a.sim != "internal" {
            return Err(format!(
                "--sim {}: the {} scenario runs on the internal simulator only",
                a.sim, a.scenario
            )
            .into());
        }
        return run_tracking(config, a);
    }
    let s = scenario(&a.scenario).ok_or_else(|| {
        format!(
            "--scenario {}: unknown (known: {}, {})",
            a.scenario,
            SCENARIOS.iter().map(|s| s.name).collect::<Vec<_>>().join("../.."),
            TRACKING.join("../..")
        )
    })?;
    let momentum = a.controller == "lqr-momentum";
    let cfg = Config::from_toml_file(config)?;
    let model = cfg.load_model()?;
    let c = design(&cfg, &model, momentum, config)?;
    let law = if momentum { "lqr" } else { a.controller.as_str() };
    let entry = match &a.pose {
        Some(p) => c
            .schedule
            .entries
            .iter()
            .find(|e| &e.pose == p)
            .ok_or_else(|| format!("--pose {p}: not in the gain table"))?,
        None => c.schedule.entries.first().ok_or("empty gain table")?,
    };
    let pol = policy(&model, &c, law, &entry.pose).map_err(|e| format!("--controller {}: {e}", a.controller))?;
    let feet = feet_of(&c, entry.set)?;
    match a.sim.as_str() {
        "internal" => {}
        "mujoco" => return run_mujoco(&cfg, &model, &c, entry, pol, feet, s, a),
        o => return Err(format!("--sim {o}: internal or mujoco").into()),
    }
    let opts = sim_options(a);
    let bench = Bench::new(&model, &entry.q0, feet.clone(), opts, pol)?;
    let force = a.force.unwrap_or(s.force);
    let r = bench.run(s, force)?;
    let rtf = r.sim_time / (r.wall_time + bench.settle_wall).max(1e-12);
    let cp = capture_bound(&model, &entry.q0, &feet, s.direction);
    let max = if a.max {
        let (f, runs) = bench.max_rejected_force(s, 1.0)?;
        Some((f, runs))
    } else {
        None
    };
    if a.json {
        let mut v = json!({
            "scenario": s, "controller": a.controller, "pose": entry.pose, "force": force,
            "impulse": force * s.duration, "report": r, "real_time_factor": rtf,
            "capture_bound": cp, "dt": a.dt, "contact": {
                "k": opts.contact.k, "d": opts.contact.d, "kt": opts.contact.kt, "dt": opts.contact.dt, "mu": opts.contact.mu },
        });
        if let tauforge_sim::controllers::SimPolicy::ReducedQp(p) = &bench.policy {
            let st = p.stats();
            v["qp"] = json!({ "ticks": st.tick_seconds.len(), "tick_seconds": st.tick_seconds, "solver_seconds": st.solver_seconds, "setup_seconds": st.setup_seconds,
                "iterations": st.iterations, "active": st.active, "fallbacks": st.fallbacks, "size": p.map.size() });
        }
        if let Some((f, runs)) = max {
            v["max_rejected"] = json!({ "force": f, "impulse": f * s.duration, "fraction_of_jcp": f * s.duration / cp.impulse, "runs": runs });
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "scenario {} ({:.0} N × {:.2} s = {:.1} N·s at {}), controller {}, pose {}",
            s.name,
            force,
            s.duration,
            force * s.duration,
            s.frame(&model).map(|f| model.frames[f].name.as_str()).unwrap_or("?"),
            a.controller,
            entry.pose
        );
        println!("outcome: {:?}", r.outcome);
        println!(
            "peak CoM error: {:.2} mm, final {:.2} mm",
            r.peak_com_error * 1e3,
            r.final_com_error * 1e3
        );
        println!(
            "simulated {:.2} s in {:.2} s wall: {:.1}× real time",
            r.sim_time,
            r.wall_time + bench.settle_wall,
            rtf
        );
        println!(
            "capture-point bound: J_cp = m·ω·d = {:.1} kg · {:.2} /s · {:.3} m = {:.1} N·s",
            cp.mass, cp.omega, cp.d, cp.impulse
        );
        if let Some((f, runs)) = max {
            println!(
                "largest rejected: {:.0} N → {:.1} N·s = {:.2} J_cp ({runs} runs)",
                f,
                f * s.duration,
                f * s.duration / cp.impulse
            );
        }
        if let tauforge_sim::controllers::SimPolicy::ReducedQp(p) = &bench.policy {
            let (n, eq, ineq) = p.map.size();
            println!(
                "QP torque map ({n} variables, {eq} equalities, {ineq} inequalities), all runs: {}",
                p.stats()
            );
        }
    }
    Ok(())
}

/// A push scenario on MuJoCo (feature `mujoco`): the same policy, the
/// config's control period with a zero-order hold, MuJoCo's 0.5 ms step on
/// the exported MJCF, the physical fall criteria (docs/mujoco.md).
#[cfg(feature = "mujoco")]
fn run_mujoco(
    cfg: &Config,
    model: &tauforge::model::Model,
    c: &Controller,
    entry: &tauforge::control::schedule::ScheduleEntry,
    pol: tauforge_sim::controllers::SimPolicy<'_>,
    feet: Vec<tauforge_sim::integrator::Foot>,
    s: &tauforge_sim::scenario::Scenario,
    a: &SimulateArgs,
) -> Result<(), Box<dyn std::error::Error>> {
    use tauforge_sim::mjcf::{contacts_of, urdf_joint_dynamics, MjcfOptions};
    use tauforge_sim::mujoco::{backend::Sensing, push::MjBench};
    let opts = sim_options(a);
    let sensing = Sensing {
        delay: opts.delay,
        noise: opts.noise,
    };
    let contacts = contacts_of(cfg, model)?;
    let o = MjcfOptions {
        timestep: a.dt,
        dynamics: urdf_joint_dynamics(&cfg.urdf)?,
        ..MjcfOptions::default()
    };
    let control_dt = c.resolved.options.dt.unwrap_or(1e-3);
    let bench = MjBench::new(model, &entry.q0, feet.clone(), &contacts, &o, control_dt, sensing, pol)?;
    if let Some((t, r)) = &bench.settle_fall {
        return Err(format!("MuJoCo: fell while settling at {t:.3} s ({r})").into());
    }
    let force = a.force.unwrap_or(s.force);
    let r = bench.run(s, force)?;
    let cp = capture_bound(model, &entry.q0, &feet, s.direction);
    let max = if a.max {
        Some(bench.max_rejected_force(s, 1.0)?)
    } else {
        None
    };
    let rtf = r.sim_time / (r.wall_time + bench.settle_wall).max(1e-12);
    if a.json {
        let mut v = json!({
            "sim": "mujoco", "scenario": s, "controller": a.controller, "pose": entry.pose, "force": force,
            "impulse": force * s.duration, "report": r, "real_time_factor": rtf, "capture_bound": cp,
            "dt": a.dt, "control_dt": control_dt, "mu": o.mu,
        });
        if let Some((f, runs)) = max {
            v["max_rejected"] = json!({ "force": f, "impulse": f * s.duration, "fraction_of_jcp": f * s.duration / cp.impulse, "runs": runs });
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "MuJoCo 3.17.0: scenario {} ({:.0} N × {:.2} s = {:.1} N·s at {}), controller {}, pose {}",
            s.name,
            force,
            s.duration,
            force * s.duration,
            s.frame(model).map(|f| model.frames[f].name.as_str()).unwrap_or("?"),
            a.controller,
            entry.pose
        );
        println!("outcome: {:?}", r.outcome);
        println!(
            "peak CoM error: {:.2} mm, final {:.2} mm",
            r.peak_com_error * 1e3,
            r.final_com_error * 1e3
        );
        println!(
            "simulated {:.2} s in {:.2} s wall: {:.1}× real time",
            r.sim_time,
            r.wall_time + bench.settle_wall,
            rtf
        );
        println!(
            "capture-point bound: J_cp = m·ω·d = {:.1} kg · {:.2} /s · {:.3} m = {:.1} N·s",
            cp.mass, cp.omega, cp.d, cp.impulse
        );
        if let Some((f, runs)) = max {
            println!(
                "largest rejected: {:.0} N → {:.1} N·s = {:.2} J_cp ({runs} runs)",
                f,
                f * s.duration,
                f * s.duration / cp.impulse
            );
        }
    }
    Ok(())
}

/// Without the `mujoco` feature: an error saying how to build with it.
#[cfg(not(feature = "mujoco"))]
fn run_mujoco(
    _: &Config,
    _: &tauforge::model::Model,
    _: &Controller,
    _: &tauforge::control::schedule::ScheduleEntry,
    _: tauforge_sim::controllers::SimPolicy<'_>,
    _: Vec<tauforge_sim::integrator::Foot>,
    _: &tauforge_sim::scenario::Scenario,
    _: &SimulateArgs,
) -> Result<(), Box<dyn std::error::Error>> {
    Err("--sim mujoco: this tauforge was built without MuJoCo; build it with `eval \"$(bash tests/mujoco/env.sh)\" && cargo build --release -p tauforge-cli --features mujoco` (docs/mujoco.md)".into())
}

#[cfg(test)]
mod tests {
    fn cli(args: &[&str]) -> Result<(), Box<dyn std::error::Error>> {
        let cfg = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/humanoid38.toml");
        let mut v = vec!["tauforge", "simulate", cfg];
        v.extend_from_slice(args);
        crate::run(v)
    }

    #[test]
    fn simulate_cli_runs_and_names_bad_input() {
        cli(&["--scenario", "push-back-150", "--json"]).unwrap();
        let e = cli(&["--scenario", "push-nowhere"]).unwrap_err().to_string();
        assert!(e.contains("push-nowhere") && e.contains("push-back"), "{e}");
        let e = cli(&["--scenario", "push-back", "--controller", "k9"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("k9") && e.contains("k5"), "{e}");
        let e = cli(&["--scenario", "push-back", "--dt", "0.002"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("dt"), "{e}");
        let e = cli(&["--scenario", "squat", "--controller", "k5"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("k5") && e.contains("lqr-id"), "{e}");
        let e = cli(&["--scenario", "squat", "--trace"]).unwrap_err().to_string();
        assert!(e.contains("--trace") && e.contains("contact-switch"), "{e}");
    }
}
