//! `tauforge benchmark CONFIG [--out DIR] [--quick]`: every controller
//! (full LQR, LQR-momentum, the config's reduced controllers, the
//! diagonal-PD baseline) against every push scenario at the first pose;
//! the squat (±5 cm and a shallower ±1.8 cm, 0.25/0.5/1 Hz, fixed,
//! scheduled and inverse-dynamics feed-forward), the pose change, the
//! contact switch and the real-time factor of 5 s of standing under the
//! full LQR (measured, reported, never asserted). Writes `results.md`,
//! `results.json` and the plots into DIR (default `target/benchmark`).
//! `--quick` (the CI version): push-back at 10 N resolution, the 1 Hz
//! squat with the feed-forward, the real-time factor; no plots.

use super::simulate::design;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::path::Path;
use tauforge::config::{Config, Controller};
use tauforge::control::schedule::ScheduleEntry;
use tauforge::model::Model;
use tauforge_sim::benchmark::{markdown, run as run_table, Row};
use tauforge_sim::contact_switch::{self, ContactSwitch, ContactSwitchReport};
use tauforge_sim::controllers::{names, policy, SimPolicy};
use tauforge_sim::figures::strip;
use tauforge_sim::integrator::{Foot, Sim, SimOptions};
use tauforge_sim::plots::{captioned, line_plot, stacked_plots, write_png, Axes, Dash, Series, PALETTE};
use tauforge_sim::pose_change::{self, PoseChange, PoseChangeReport};
use tauforge_sim::scenario::{feet_of, Bench, Scenario, SCENARIOS};
use tauforge_sim::squat::{self, Squat, SquatGains, SquatReport, SQUAT_AMPLITUDE, SQUAT_FREQUENCIES};

/// The shallower squat amplitude (m): inside humanoid38's ankle-pitch
/// limit with an upright torso.
pub const SQUAT_SHALLOW: f64 = 0.018;

/// Simulated seconds of the real-time-factor run.
pub const RTF_SECONDS: f64 = 5.0;

fn fmt_fall(f: &Option<(f64, String)>) -> String {
    match f {
        None => "no".into(),
        Some((t, r)) => format!("at {:.2} s ({r})", t),
    }
}

/// One squat run: amplitude, frequency, gains, and its report or why there
/// is none.
type SquatRun = (f64, f64, SquatGains, Result<SquatReport, String>);

/// What runs: the push scenarios and the bisection's resolution (N), the
/// squat amplitudes, frequencies and gain variants; `--quick` keeps few.
struct Plan {
    scen: Vec<&'static Scenario>,
    tol: f64,
    amps: Vec<f64>,
    freqs: Vec<f64>,
    variants: Vec<SquatGains>,
}

impl Plan {
    fn new(quick: bool) -> Self {
        let scen: Vec<&Scenario> = if quick {
            SCENARIOS.iter().filter(|s| s.name == "push-back").collect()
        } else {
            SCENARIOS.iter().collect()
        };
        let tol = if quick { 10.0 } else { 1.0 };
        let amps: Vec<f64> = if quick {
            vec![SQUAT_AMPLITUDE]
        } else {
            vec![SQUAT_AMPLITUDE, SQUAT_SHALLOW]
        };
        let freqs: Vec<f64> = if quick { vec![1.0] } else { SQUAT_FREQUENCIES.to_vec() };
        let variants: Vec<SquatGains> = if quick {
            vec![SquatGains::FixedInverseDynamics]
        } else {
            SquatGains::ALL.to_vec()
        };
        Plan {
            scen,
            tol,
            amps,
            freqs,
            variants,
        }
    }
}

/// Runs `benchmark`.
pub fn run(config: &Path, out: &Path, quick: bool, sim: &str) -> Result<(), Box<dyn std::error::Error>> {
    match sim {
        "internal" => {}
        "mujoco" if cfg!(feature = "mujoco") => {}
        "mujoco" => return Err("--sim mujoco: this tauforge was built without MuJoCo; build it with `eval \"$(bash tests/mujoco/env.sh)\" && cargo build --release -p tauforge-cli --features mujoco` (docs/mujoco.md)".into()),
        o => return Err(format!("--sim {o}: internal or mujoco").into()),
    }
    let cfg = Config::from_toml_file(config)?;
    let model = cfg.load_model()?;
    let c = design(&cfg, &model, false, config)?;
    let cm = design(&cfg, &model, true, config)?;
    let entry = c.schedule.entries.first().ok_or("empty gain table")?;
    let feet = feet_of(&c, entry.set)?;
    let ctrls = controllers(&model, &c, &cm, &entry.pose)?;
    let plan = Plan::new(quick);
    let n_squat = plan.amps.len() * plan.freqs.len() * plan.variants.len();
    let on_mujoco = sim == "mujoco";
    let total = ctrls.len() * plan.scen.len() * if on_mujoco { 2 } else { 1 } + n_squat + 1 + if quick { 0 } else { 3 };
    let pb = ProgressBar::new(total as u64);
    pb.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}").map_err(|e| e.to_string())?);
    let opts = SimOptions::default();

    // Pushes.
    let rows: Vec<Row> = run_table(&model, &entry.q0, &feet, opts, &ctrls, &plan.scen, plan.tol, |r| {
        pb.set_message(format!("{} {}: {:.1} N·s", r.scenario, r.controller, r.max_impulse));
        pb.inc(1);
    })?;

    // The same table on MuJoCo (docs/mujoco.md).
    let mj_rows = if on_mujoco {
        Some(mujoco_table(&cfg, &model, &c, entry, &feet, &ctrls, &plan, &pb)?)
    } else {
        None
    };

    // Real-time factor: 5 s of standing under the full LQR, one core.
    pb.set_message("real-time factor");
    let rtf_wall = standing_wall_time(&model, &c, entry, &feet, opts)?;
    let rtf = RTF_SECONDS / rtf_wall;
    pb.inc(1);

    let squats = run_squats(&model, &c, &plan, opts, &pb);

    // Pose change, contact switch.
    let mut poses = Vec::new();
    let mut switch = None;
    if !quick {
        poses = run_pose_changes(&model, &c, opts, &pb);
        pb.set_message("contact switch");
        switch = Some(run_contact_switch(&cfg, &model, &c, opts));
        pb.inc(1);
    }
    pb.finish_and_clear();

    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut md = format!(
        "Push recovery on {} (pose {}, dt {} s, contact k = {:.0e} N/m, d = {:.0e} N·s/m, μ = {} per corner); largest rejected impulse by bisection on the force at 0.1 s ({} N resolution).\n\n{}",
        model.name, entry.pose, opts.dt, opts.contact.k, opts.contact.d, opts.contact.mu, plan.tol, markdown(&rows)
    );
    if let Some(mj) = &mj_rows {
        md.push_str(&format!(
            "\nThe same pushes in MuJoCo 3.17.0 (the exported MJCF, 0.5 ms step, 1 kHz zero-order hold, μ = 0.8, MuJoCo's default contact softness; fall = a sole corner lifting or sliding > 1 cm, tilt > 30°, base drop > 10 cm; docs/mujoco.md), side by side with the table above:\n\n{}",
            side_by_side(&rows, mj)
        ));
    }
    md.push_str(&format!(
        "\nReal-time factor: {RTF_SECONDS} s of standing under the full LQR simulated in {rtf_wall:.2} s wall = {rtf:.1}× real time (one core, dt {} s, 1 kHz control).\n",
        opts.dt
    ));
    md.push_str(&squat_table(&squats));
    md.push_str(&pose_change_table(&poses));
    if let Some(s) = &switch {
        md.push_str(&contact_switch_line(s));
    }
    if !quick {
        let cmd = format!("tauforge benchmark {}", config.display());
        md.push_str(&write_figures(
            out, &model, entry, &feet, opts, &ctrls, &plan.scen, &squats, &cmd,
        )?);
    }

    std::fs::write(out.join("results.md"), &md).map_err(|e| format!("{}: {e}", out.display()))?;
    let js = json!({
        "robot": model.name, "pose": entry.pose, "push": rows, "push_mujoco": mj_rows,
        "real_time_factor": { "simulated_s": RTF_SECONDS, "wall_s": rtf_wall, "factor": rtf },
        "squat": squats.iter().map(|(a, f, g, r)| json!({ "amplitude": a, "frequency": f, "controller": g.name(),
            "report": r.as_ref().ok(), "error": r.as_ref().err() })).collect::<Vec<_>>(),
        "pose_change": poses.iter().map(|r| json!({ "report": r.as_ref().ok(), "error": r.as_ref().err() })).collect::<Vec<_>>(),
        "contact_switch": switch.as_ref().map(|r| json!({ "report": r.as_ref().ok(), "error": r.as_ref().err() })),
    });
    std::fs::write(out.join("results.json"), serde_json::to_string_pretty(&js)? + "\n")
        .map_err(|e| format!("{}: {e}", out.display()))?;
    print!("{md}");
    Ok(())
}

/// The push table on MuJoCo (feature `mujoco`).
#[cfg(feature = "mujoco")]
fn mujoco_table<'m>(
    cfg: &Config,
    model: &'m Model,
    c: &Controller,
    entry: &ScheduleEntry,
    feet: &[Foot],
    ctrls: &[(String, SimPolicy<'m>)],
    plan: &Plan,
    pb: &ProgressBar,
) -> Result<Vec<Row>, Box<dyn std::error::Error>> {
    use tauforge_sim::mjcf::{contacts_of, urdf_joint_dynamics, MjcfOptions};
    let contacts = contacts_of(cfg, model)?;
    let o = MjcfOptions {
        dynamics: urdf_joint_dynamics(&cfg.urdf)?,
        ..MjcfOptions::default()
    };
    let control_dt = c.resolved.options.dt.unwrap_or(1e-3);
    Ok(tauforge_sim::mujoco::table::run(
        model,
        &entry.q0,
        feet,
        &contacts,
        &o,
        control_dt,
        Default::default(),
        ctrls,
        &plan.scen,
        plan.tol,
        |r| {
            pb.set_message(format!(
                "MuJoCo {} {}: {:.1} N·s",
                r.scenario, r.controller, r.max_impulse
            ));
            pb.inc(1);
        },
    )?)
}

#[cfg(feature = "mujoco")]
fn side_by_side(internal: &[Row], mujoco: &[Row]) -> String {
    tauforge_sim::mujoco::table::side_by_side(internal, mujoco)
}

#[cfg(not(feature = "mujoco"))]
fn side_by_side(_: &[Row], _: &[Row]) -> String {
    String::new()
}

/// Without the `mujoco` feature `run` stops before this.
#[cfg(not(feature = "mujoco"))]
fn mujoco_table<'m>(
    _: &Config,
    _: &'m Model,
    _: &Controller,
    _: &ScheduleEntry,
    _: &[Foot],
    _: &[(String, SimPolicy<'m>)],
    _: &Plan,
    _: &ProgressBar,
) -> Result<Vec<Row>, Box<dyn std::error::Error>> {
    Err("built without the mujoco feature".into())
}

/// Every controller of the config at `pose`, the LQR-momentum one after
/// the full LQR.
fn controllers<'m>(
    model: &'m Model,
    c: &Controller,
    cm: &Controller,
    pose: &str,
) -> Result<Vec<(String, SimPolicy<'m>)>, String> {
    let mut ctrls: Vec<(String, SimPolicy)> = Vec::new();
    for n in names(c) {
        ctrls.push((n.clone(), policy(model, c, &n, pose)?));
        if n == "lqr" {
            ctrls.push(("lqr-momentum".into(), policy(model, cm, "lqr", pose)?));
        }
    }
    Ok(ctrls)
}

/// The wall-clock seconds of [`RTF_SECONDS`] of standing under the full
/// LQR.
fn standing_wall_time(
    model: &Model,
    c: &Controller,
    entry: &ScheduleEntry,
    feet: &[Foot],
    opts: SimOptions,
) -> Result<f64, Box<dyn std::error::Error>> {
    let mut pol = policy(model, c, "lqr", &entry.pose)?;
    let mut sim = Sim::new(model, entry.q0.clone(), vec![0.0; model.nv], feet.to_vec(), opts)?;
    let t0 = std::time::Instant::now();
    sim.run_until(RTF_SECONDS, &mut pol, |_| true)?;
    Ok(t0.elapsed().as_secs_f64())
}

/// Every squat of the plan about the first table entry.
fn run_squats(model: &Model, c: &Controller, plan: &Plan, opts: SimOptions, pb: &ProgressBar) -> Vec<SquatRun> {
    let mut squats = Vec::new();
    for &a in &plan.amps {
        let sq = Squat::prepare(model, c, 0, a);
        for &f in &plan.freqs {
            for &g in &plan.variants {
                pb.set_message(format!("squat ±{:.1} cm {f} Hz {}", a * 100.0, g.name()));
                let r = match &sq {
                    Ok(sq) => squat::run(model, c, sq, opts, f, g).map_err(|e| e.to_string()),
                    Err(e) => Err(e.clone()),
                };
                squats.push((a, f, g, r));
                pb.inc(1);
            }
        }
    }
    squats
}

/// The pose change from the first entry, with the table's τ₀ and with the
/// inverse-dynamics feed-forward.
fn run_pose_changes(
    model: &Model,
    c: &Controller,
    opts: SimOptions,
    pb: &ProgressBar,
) -> Vec<Result<PoseChangeReport, String>> {
    let mut poses = Vec::new();
    match PoseChange::prepare(model, c, 0) {
        Ok(pc) => {
            for id in [false, true] {
                pb.set_message(format!("pose change to {}", pc.target));
                poses.push(pose_change::run(model, c, &pc, opts, id).map_err(|e| e.to_string()));
                pb.inc(1);
            }
        }
        Err(e) => {
            poses.push(Err(e));
            pb.inc(2);
        }
    }
    poses
}

/// The contact switch, designed with the single-support set and pose the
/// config may lack.
fn run_contact_switch(
    cfg: &Config,
    model: &Model,
    c: &Controller,
    opts: SimOptions,
) -> Result<ContactSwitchReport, String> {
    let c2 = match contact_switch::single_support_config(cfg, model, c)? {
        Some(cfg2) => cfg2
            .design_controller(model)
            .map_err(|e| e.to_string())?
            .ok_or("no controller")?,
        None => c.clone(),
    };
    let cs = ContactSwitch::prepare(model, &c2)?;
    contact_switch::run(model, &c2, &cs, opts).map_err(|e| e.to_string())
}

/// The squat section of `results.md`.
fn squat_table(squats: &[SquatRun]) -> String {
    let mut md = String::from("\nSquat (base height d(t) = 1 cm + A·(1 − cos 2πft) below nominal; RMS over whole periods, ≥ 5 s):\n\n| amplitude | f (Hz) | controller | fall | RMS z (mm) | peak z (mm) | RMS base (mm) | peak abs(τ)/limit |\n|---|---|---|---|---|---|---|---|\n");
    for (a, f, g, r) in squats {
        match r {
            Ok(r) => md.push_str(&format!(
                "| ±{:.1} cm | {f} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} ({}) |\n",
                a * 100.0,
                g.name(),
                fmt_fall(&r.fall),
                r.rms_z * 1e3,
                r.peak_z * 1e3,
                r.rms_base * 1e3,
                r.peak_effort_ratio,
                r.peak_effort_joint
            )),
            Err(e) => md.push_str(&format!(
                "| ±{:.1} cm | {f} | {} | error: {e} | | | | |\n",
                a * 100.0,
                g.name()
            )),
        }
    }
    md
}

/// The pose-change section of `results.md` (empty without runs).
fn pose_change_table(poses: &[Result<PoseChangeReport, String>]) -> String {
    let mut md = String::new();
    if !poses.is_empty() {
        md.push_str("\nPose change (minimum-jerk over 1.5 s, held 2.5 s):\n\n| target | controller | fall | reached | peak CoM error (mm) | final CoM error (mm) | final joint error (rad) |\n|---|---|---|---|---|---|---|\n");
        for r in poses {
            match r {
                Ok(r) => md.push_str(&format!(
                    "| {} | {} | {} | {} | {:.2} | {:.2} | {:.4} |\n",
                    r.target,
                    r.controller,
                    fmt_fall(&r.fall),
                    r.reached,
                    r.peak_com_error * 1e3,
                    r.final_com_error * 1e3,
                    r.final_joint_error
                )),
                Err(e) => md.push_str(&format!("| | | error: {e} | | | | |\n")),
            }
        }
    }
    md
}

/// The contact-switch section of `results.md`.
fn contact_switch_line(s: &Result<ContactSwitchReport, String>) -> String {
    let mut md = String::from("\nContact switch (double → single → double, swing foot lifted 2 cm):\n\n");
    match s {
        Ok(r) => {
            md.push_str(&format!(
            "fall {}, completed {}, swing sole lifted {:.1} mm, peak CoM error {:.1} mm, final CoM error {:.1} mm.\n",
            fmt_fall(&r.fall), r.completed, r.max_lift * 1e3, r.peak_com_error * 1e3, r.final_com_error * 1e3
        ))
        }
        Err(e) => md.push_str(&format!("error: {e}\n")),
    }
    md
}

/// Writes the plots into `out` and returns their section of `results.md`.
fn write_figures(
    out: &Path,
    model: &Model,
    entry: &ScheduleEntry,
    feet: &[Foot],
    opts: SimOptions,
    ctrls: &[(String, SimPolicy)],
    scen: &[&Scenario],
    squats: &[SquatRun],
    cmd: &str,
) -> Result<String, Box<dyn std::error::Error>> {
    // The caption line of every figure names the command that made it (`cmd`).
    let mut figs = String::from("\nFigures:\n\n");
    // The caption line of every figure names the command that made it.
    let push_back = SCENARIOS.iter().find(|s| s.name == "push-back").ok_or("no push-back")?;
    let mut series = Vec::new();
    let mut legend = Vec::new();
    let mut lqr_report = None;
    for (i, (n, p)) in ctrls.iter().enumerate() {
        let b = Bench::new(model, &entry.q0, feet.to_vec(), opts, p.clone())?;
        let r = b.run(push_back, 150.0)?;
        series.push(Series {
            label: n.clone(),
            points: r.com_trace.iter().map(|&(t, e)| (t, e * 1e3)).collect(),
            colour: PALETTE[i % PALETTE.len()],
            dash: Dash::cycle(i),
            width: 1,
        });
        legend.push(format!("{n} {:?}", PALETTE[i % PALETTE.len()]));
        if n == "lqr" {
            lqr_report = Some(r);
        }
    }
    let axes = Axes {
        title: "CoM error after a 150 N × 0.1 s push-back",
        x_label: "time since the push start (s)",
        y_label: "CoM error ‖c − c_nom‖ (mm)",
        legend_title: "controller",
        x_range: (0.0, 3.1),
        y_range: None,
    };
    let (img, (lo, hi)) = line_plot(&series, &axes, 900, 360)?;
    let caption = format!("{cmd} — pose {}, push-back 150 N × 0.1 s", entry.pose);
    write_png(&out.join("com_error.png"), &captioned(&img, &caption)?)?;
    figs.push_str(&format!(
        "- `com_error.png`: CoM error ‖c − c_nom‖ (mm, {lo:.1} to {hi:.1}) against time (0 to 3.1 s) after a 150 N × 0.1 s push-back, per controller (legend; RGB): {}.\n",
        legend.join(", ")
    ));
    if let Some(r) = &lqr_report {
        let nu = model.nv - 6;
        let names = model.joint_names();
        let per_joint = |value: &dyn Fn(&(f64, Vec<f64>, Vec<f64>, Vec<f64>), usize) -> f64| -> Vec<Series> {
            (0..nu)
                .map(|j| Series {
                    label: names
                        .get(j)
                        .map(|n| n.to_string())
                        .unwrap_or_else(|| format!("joint {j}")),
                    points: r.frames.iter().map(|f| (f.0, value(f, j))).collect(),
                    colour: PALETTE[j % PALETTE.len()],
                    dash: Dash::cycle(j),
                    width: 1,
                })
                .collect()
        };
        let errs = per_joint(&|f, j| f.2[j]);
        let taus = per_joint(&|f, j| f.3[j] - entry.tau0[j]);
        let axes = |title, y_label| Axes {
            title,
            x_label: "time since the push start (s)",
            y_label,
            legend_title: "joint",
            x_range: (0.0, 3.1),
            y_range: None,
        };
        let (img, ranges) = stacked_plots(
            &[
                (&errs, axes("full LQR, 150 N push-back: joint errors", "θ − θ₀ (rad)")),
                (&taus, axes("full LQR, 150 N push-back: joint torques", "τ − τ₀ (N·m)")),
            ],
            "joint",
            1000,
            320,
        )?;
        let [(alo, ahi), (blo, bhi)] = [ranges[0], ranges[1]];
        let caption = format!("{cmd} — full LQR, pose {}, push-back 150 N × 0.1 s", entry.pose);
        write_png(&out.join("joints.png"), &captioned(&img, &caption)?)?;
        figs.push_str(&format!(
            "- `joints.png`: full LQR, 150 N push-back: joint errors θ − θ₀ (top, {alo:.3} to {ahi:.3} rad) and torques τ − τ₀ (bottom, {blo:.0} to {bhi:.0} N·m) against time, every joint (legend; colours cycle every 8 joints, then long dashes, short dashes, dots, in joint order: {}).\n",
            names.join(", ")
        ));
    }
    for s in scen {
        let p = &ctrls[0].1;
        let b = Bench::new(model, &entry.q0, feet.to_vec(), opts, p.clone())?;
        let r = b.run(s, s.force)?;
        let times = [0.0, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0];
        let picks: Vec<(f64, &[f64])> = times
            .iter()
            .filter_map(|t| {
                r.frames
                    .iter()
                    .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
                    .map(|f| (f.0, f.1.as_slice()))
            })
            .collect();
        let title = format!(
            "full LQR, {} at {:.0} N: front and side views, t after the push start",
            s.name, s.force
        );
        let img = strip(model, &picks, &title)?;
        let caption = format!("{cmd} — full LQR, pose {}, {} at {:.0} N", entry.pose, s.name, s.force);
        write_png(&out.join(format!("strip_{}.png", s.name)), &captioned(&img, &caption)?)?;
        figs.push_str(&format!(
            "- `strip_{}.png`: full LQR, {} at {:.0} N: front and side views at t = 0, 0.1, 0.2, 0.3, 0.5, 1, 2 s after the push start (nearest 10 ms frame; the run may end earlier at a fall: {:?}).\n",
            s.name, s.name, s.force, r.outcome
        ));
    }
    if let Some((_, _, _, Ok(r))) = squats
        .iter()
        .find(|(a, f, g, _)| *a == SQUAT_SHALLOW && *f == 1.0 && *g == SquatGains::FixedInverseDynamics)
    {
        let z: Vec<(f64, f64)> = r.trace.iter().map(|x| (x.0, x.1 * 1e3)).collect();
        let zr: Vec<(f64, f64)> = r.trace.iter().map(|x| (x.0, x.2 * 1e3)).collect();
        let series = [
            Series {
                label: "desired".into(),
                points: zr,
                colour: [160, 160, 160],
                dash: Dash::Solid,
                // Drawn first and wider: visible around the actual height.
                width: 4,
            },
            Series {
                label: "actual".into(),
                points: z,
                colour: PALETTE[0],
                dash: Dash::Solid,
                width: 1,
            },
        ];
        let axes = Axes {
            title: "1 Hz squat ±1.8 cm, fixed K with the inverse-dynamics feed-forward",
            x_label: "time since the squat start (s)",
            y_label: "base height z (mm)",
            legend_title: "base height",
            x_range: (0.0, 5.0),
            y_range: None,
        };
        let (img, (lo, hi)) = line_plot(&series, &axes, 900, 320)?;
        let caption = format!("{cmd} — pose {}, squat ±1.8 cm at 1 Hz", entry.pose);
        write_png(&out.join("squat.png"), &captioned(&img, &caption)?)?;
        figs.push_str(&format!("- `squat.png`: 1 Hz squat ±1.8 cm, fixed K with the ID feed-forward: base height (mm, {lo:.0} to {hi:.0}), actual blue, desired grey, 0 to 5 s (Mason Fig. 6).\n"));
    }
    Ok(figs)
}
