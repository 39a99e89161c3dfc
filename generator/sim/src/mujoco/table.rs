//! The push-recovery table ([`crate::benchmark`]) on MuJoCo, and the two
//! simulators' tables side by side with the relative difference per cell.

use super::backend::Sensing;
use super::push::MjBench;
use crate::benchmark::Row;
use crate::controllers::SimPolicy;
use crate::integrator::Foot;
use crate::mjcf::{MjcfContact, MjcfOptions};
use crate::scenario::{capture_bound, Outcome, Scenario};
use tauforge::model::Model;

/// Runs the table on MuJoCo: each controller settles once, then each
/// scenario is run at its force and bisected to `tol` N
/// ([`MjBench::max_rejected_force`]). `progress` is called after each cell.
pub fn run<'m>(
    model: &'m Model,
    q0: &[f64],
    feet: &[Foot],
    contacts: &[MjcfContact],
    o: &MjcfOptions,
    control_dt: f64,
    sensing: Sensing,
    controllers: &[(String, SimPolicy<'m>)],
    scenarios: &[&Scenario],
    tol: f64,
    mut progress: impl FnMut(&Row),
) -> Result<Vec<Row>, String> {
    let mut rows = Vec::new();
    for (name, pol) in controllers {
        let bench = MjBench::new(model, q0, feet.to_vec(), contacts, o, control_dt, sensing, pol.clone())?;
        for s in scenarios {
            let r = match &bench.settle_fall {
                Some((t, reason)) => {
                    // Fell before the push: nothing is rejected.
                    let cp = capture_bound(model, q0, feet, s.direction);
                    let row = Row {
                        scenario: s.name.to_string(),
                        controller: name.clone(),
                        outcome: Outcome::Fall {
                            t: *t,
                            reason: format!("while settling: {reason}"),
                        },
                        peak_com_error: f64::NAN,
                        max_force: 0.0,
                        max_impulse: 0.0,
                        j_cp: cp.impulse,
                        fraction_of_jcp: 0.0,
                        real_time_factor: f64::NAN,
                        runs: 0,
                    };
                    progress(&row);
                    rows.push(row);
                    continue;
                }
                None => bench.run(s, s.force)?,
            };
            let (f, runs) = bench.max_rejected_force(s, tol)?;
            let cp = capture_bound(model, q0, feet, s.direction);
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
            progress(&row);
            rows.push(row);
        }
    }
    Ok(rows)
}

fn outcome(o: &Outcome) -> String {
    match o {
        Outcome::Recovered => "recovered".into(),
        Outcome::Fall { t, .. } => format!("fall at {:.0} ms", t * 1e3),
        Outcome::NotRecovered { .. } => "not recovered".into(),
    }
}

/// The in-house and MuJoCo tables side by side, matched by (scenario,
/// controller): the outcome at the scenario's force, the largest rejected
/// impulse and its fraction of J_cp in each, and (MuJoCo − in-house) /
/// in-house.
pub fn side_by_side(internal: &[Row], mujoco: &[Row]) -> String {
    let mut s = String::from(
        "| scenario | controller | in-house at nominal | MuJoCo at nominal | in-house max (N·s) | MuJoCo max (N·s) | J_cp (N·s) | MuJoCo vs in-house |\n|---|---|---|---|---|---|---|---|\n",
    );
    for a in internal {
        let Some(b) = mujoco
            .iter()
            .find(|b| b.scenario == a.scenario && b.controller == a.controller)
        else {
            continue;
        };
        let rel = if a.max_impulse > 0.0 {
            format!("{:+.0} %", 100.0 * (b.max_impulse - a.max_impulse) / a.max_impulse)
        } else {
            "—".into()
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {:.1} ({:.2} J_cp) | {:.1} ({:.2} J_cp) | {:.1} | {} |\n",
            a.scenario,
            a.controller,
            outcome(&a.outcome),
            outcome(&b.outcome),
            a.max_impulse,
            a.fraction_of_jcp,
            b.max_impulse,
            b.fraction_of_jcp,
            a.j_cp,
            rel
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(scenario: &str, impulse: f64) -> Row {
        Row {
            scenario: scenario.into(),
            controller: "lqr".into(),
            outcome: Outcome::Recovered,
            peak_com_error: 0.01,
            max_force: impulse * 10.0,
            max_impulse: impulse,
            j_cp: 40.0,
            fraction_of_jcp: impulse / 40.0,
            real_time_factor: 1.0,
            runs: 1,
        }
    }

    /// Cells are matched by scenario and controller and the difference is
    /// relative to the in-house value.
    #[test]
    fn table_side_by_side_matches_cells_and_gives_the_relative_difference() {
        let md = side_by_side(
            &[row("push-back", 20.0), row("push-front", 10.0)],
            &[row("push-front", 12.5), row("push-back", 15.0)],
        );
        assert!(
            md.contains(
                "| push-back | lqr | recovered | recovered | 20.0 (0.50 J_cp) | 15.0 (0.38 J_cp) | 40.0 | -25 % |"
            ),
            "{md}"
        );
        assert!(
            md.contains(
                "| push-front | lqr | recovered | recovered | 10.0 (0.25 J_cp) | 12.5 (0.31 J_cp) | 40.0 | +25 % |"
            ),
            "{md}"
        );
    }
}
