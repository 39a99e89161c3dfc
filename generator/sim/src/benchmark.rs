//! The push-recovery benchmark table: every controller against every push
//! direction, the largest rejected impulse by bisection on the force at the
//! scenario's 0.1 s duration, and its fraction of the capture-point bound.

use super::controllers::SimPolicy;
use super::integrator::{Foot, SimError, SimOptions};
use super::scenario::{capture_bound, Bench, Outcome, Scenario};
use serde::Serialize;
use tauforge::model::Model;

/// One cell of the table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Scenario.
    pub scenario: String,
    /// Controller.
    pub controller: String,
    /// Outcome at the scenario's own force.
    pub outcome: Outcome,
    /// Peak CoM error at the scenario's force (m).
    pub peak_com_error: f64,
    /// Largest rejected force (N).
    pub max_force: f64,
    /// Its impulse (N·s).
    pub max_impulse: f64,
    /// The capture-point bound (N·s).
    pub j_cp: f64,
    /// max_impulse / j_cp.
    pub fraction_of_jcp: f64,
    /// Simulated / wall time over the row's runs.
    pub real_time_factor: f64,
    /// Runs.
    pub runs: usize,
}

/// Runs the table: each controller settles once, then each scenario is run
/// at its force and bisected to `tol` N. `progress` is called after each
/// cell.
pub fn run<'m>(
    model: &'m Model,
    q0: &[f64],
    feet: &[Foot],
    opts: SimOptions,
    controllers: &[(String, SimPolicy<'m>)],
    scenarios: &[&Scenario],
    tol: f64,
    mut progress: impl FnMut(&Row),
) -> Result<Vec<Row>, SimError> {
    let mut rows = Vec::new();
    for (name, pol) in controllers {
        let bench = Bench::new(model, q0, feet.to_vec(), opts, pol.clone())?;
        for s in scenarios {
            let t0 = std::time::Instant::now();
            let r = bench.run(s, s.force)?;
            let (f, runs) = bench.max_rejected_force(s, tol)?;
            let wall = t0.elapsed().as_secs_f64();
            let cp = capture_bound(model, q0, feet, s.direction);
            // Simulated time: each run settles in `bench` (not re-run) and
            // simulates at most duration + window.
            let row = Row {
                scenario: s.name.to_string(),
                controller: name.clone(),
                outcome: r.outcome,
                peak_com_error: r.peak_com_error,
                max_force: f,
                max_impulse: f * s.duration,
                j_cp: cp.impulse,
                fraction_of_jcp: f * s.duration / cp.impulse,
                real_time_factor: (r.sim_time - bench.sim.t) / r.wall_time.max(1e-12),
                runs: runs + 1,
            };
            let _ = wall;
            progress(&row);
            rows.push(row);
        }
    }
    Ok(rows)
}

/// The table in markdown.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| scenario | controller | at nominal force | peak CoM error (mm) | max rejected (N·s) | J_cp (N·s) | fraction of J_cp |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let o = match &r.outcome {
            Outcome::Recovered => "recovered".to_string(),
            Outcome::Fall { t, reason } => format!("fall at {:.0} ms ({reason})", t * 1e3),
            Outcome::NotRecovered { com_error, joint_rate } => {
                format!(
                    "not recovered (CoM {:.1} mm, ‖θ̇‖∞ {:.2} rad/s)",
                    com_error * 1e3,
                    joint_rate
                )
            }
        };
        s.push_str(&format!(
            "| {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.2} |\n",
            r.scenario,
            r.controller,
            o,
            r.peak_com_error * 1e3,
            r.max_impulse,
            r.j_cp,
            r.fraction_of_jcp
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controllers::policy;
    use crate::scenario::{feet_of, scenario, tests::setup};

    /// The CI version of the benchmark: push-back only, full LQR and the PD
    /// baseline, 25 N resolution.
    #[test]
    fn benchmark_short_push_back_table() {
        let (model, c) = setup();
        let e = &c.schedule.entries[0];
        let feet = feet_of(c, e.set).unwrap();
        let ctrls: Vec<(String, SimPolicy)> = ["lqr", "pd"]
            .iter()
            .map(|n| (n.to_string(), policy(model, c, n, &e.pose).unwrap()))
            .collect();
        let s = scenario("push-back").unwrap();
        let rows = run(model, &e.q0, &feet, SimOptions::default(), &ctrls, &[s], 25.0, |_| {}).unwrap();
        let md = markdown(&rows);
        println!("{md}");
        assert_eq!(rows.len(), 2);
        // push-back-150 is recovered by the full LQR (its own test), so the
        // bisection must find at least that; the baseline does worse.
        assert!(rows[0].max_force >= 150.0, "{:?}", rows[0]);
        assert!(rows[1].max_force < rows[0].max_force, "{:?}", rows[1]);
        assert!(rows[0].fraction_of_jcp > 0.0 && rows[0].fraction_of_jcp < 1.5);
        assert!(md.lines().count() == 4 && md.contains("| push-back | lqr |"));
    }
}
