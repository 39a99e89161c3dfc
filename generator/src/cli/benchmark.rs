//! `tauforge benchmark CONFIG [--out DIR] [--quick]`: every controller
//! (full LQR, LQR-momentum, the config's reduced controllers, the
//! diagonal-PD baseline) against every push scenario at the first pose;
//! writes `results.md` and `results.json` into DIR (default
//! `target/benchmark`).

use super::simulate::design;
use crate::config::Config;
use crate::sim::benchmark::{markdown, run as run_table};
use crate::sim::controllers::{names, policy, SimPolicy};
use crate::sim::integrator::SimOptions;
use crate::sim::scenario::{feet_of, Scenario, SCENARIOS};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;

/// Runs `benchmark`.
pub fn run(config: &Path, out: &Path, quick: bool) -> Result<(), Box<dyn std::error::Error>> {
    let cfg = Config::from_toml_file(config)?;
    let model = cfg.load_model()?;
    let c = design(&cfg, &model, false, config)?;
    let cm = design(&cfg, &model, true, config)?;
    let entry = c.schedule.entries.first().ok_or("empty gain table")?;
    let feet = feet_of(&c, entry.set)?;
    let mut ctrls: Vec<(String, SimPolicy)> = Vec::new();
    for n in names(&c) {
        ctrls.push((n.clone(), policy(&model, &c, &n, &entry.pose)?));
        if n == "lqr" {
            ctrls.push(("lqr-momentum".into(), policy(&model, &cm, "lqr", &entry.pose)?));
        }
    }
    let scen: Vec<&Scenario> = if quick { SCENARIOS.iter().filter(|s| s.name == "push-back").collect() } else { SCENARIOS.iter().collect() };
    let tol = if quick { 10.0 } else { 1.0 };
    let pb = ProgressBar::new((ctrls.len() * scen.len()) as u64);
    pb.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}").map_err(|e| e.to_string())?);
    let rows = run_table(&model, &entry.q0, &feet, SimOptions::default(), &ctrls, &scen, tol, |r| {
        pb.set_message(format!("{} {}: {:.1} N·s", r.scenario, r.controller, r.max_impulse));
        pb.inc(1);
    })?;
    pb.finish_and_clear();
    let md = format!(
        "Push recovery on {} (pose {}, dt {} s, contact k = {:.0e} N/m, d = {:.0e} N·s/m, μ = {} per corner); largest rejected impulse by bisection on the force at 0.1 s ({} N resolution).\n\n{}",
        model.name,
        entry.pose,
        SimOptions::default().dt,
        SimOptions::default().contact.k,
        SimOptions::default().contact.d,
        SimOptions::default().contact.mu,
        tol,
        markdown(&rows)
    );
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    std::fs::write(out.join("results.md"), &md).map_err(|e| format!("{}: {e}", out.display()))?;
    let json = serde_json::to_string_pretty(&rows)?;
    std::fs::write(out.join("results.json"), json + "\n").map_err(|e| format!("{}: {e}", out.display()))?;
    print!("{md}");
    Ok(())
}
