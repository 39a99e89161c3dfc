//! `tauforge identify CAD.urdf --log LOG.json --out IDENTIFIED.urdf
//! [--report report.md] [--max-cond 1e3] [--symmetric] [--half-window 3]`:
//! identify link masses and first mass moments from a log (format:
//! [`crate::identify::log`]) and write an updated URDF that `tauforge
//! generate` takes as it is.
//!
//! Pipeline: the log's samples (velocities and accelerations by filtered
//! differentiation when not logged), partial force measurement with the
//! logged wrenches and torques (unlogged ones unmeasured), the "gradient"
//! estimator (bounded, from the CAD values, masses ≥ 1 g and ≤ 3× CAD,
//! |c| ≤ 0.5 m) truncated at `--max-cond`, optionally with the left/right
//! symmetry constraint. The first two thirds of the samples identify, the
//! last third cross-validates (all samples identify when there are fewer
//! than 30). The report holds the lecture's results table and a per-link
//! table.

use super::RobotArgs;
use crate::identify::estimate::{bounded, results_table, rms_error, Bounds, Factored, Symmetry};
use crate::identify::log::{read_log, to_samples};
use crate::identify::partial::stack;
use crate::identify::regressor::{com_of, parameters, with_parameters, ParamLayout};
use crate::identify::urdf_write::write_inertials;
use crate::model::urdf::load;
use std::fmt::Write as _;
use std::path::Path;

/// Options of `tauforge identify`.
#[derive(Clone, Debug)]
pub struct IdentifyOptions {
    /// Maximum condition number of the estimate.
    pub max_cond: f64,
    /// Enforce left/right symmetry.
    pub symmetric: bool,
    /// Half window of the filtered differentiation (samples).
    pub half_window: usize,
}

/// Runs the identification and writes `out` (and `report`).
pub fn run(
    robot: &RobotArgs,
    log_path: &Path,
    out: &Path,
    report: Option<&Path>,
    opts: &IdentifyOptions,
) -> Result<(), Box<dyn std::error::Error>> {
    let cad = load(&robot.urdf, &robot.load_options())?;
    let text = std::fs::read_to_string(&robot.urdf)
        .map_err(|e| format!("{}: {e}", robot.urdf.display()))?;
    let log = read_log(log_path)?;
    let source = log_path.display().to_string();
    let (samples, split) = to_samples(&cad, &log, opts.half_window, &source)?;
    let layout = ParamLayout::new(&cad, false);
    let n = samples.len();
    let (train_s, val_s) = if n >= 30 {
        samples.split_at(2 * n / 3)
    } else {
        (&samples[..], &samples[..0])
    };
    let train = stack(&cad, &layout, &split, train_s)?;
    let val = if val_s.is_empty() {
        None
    } else {
        Some(stack(&cad, &layout, &split, val_s)?)
    };
    let prior = parameters(&cad, &layout);
    let bounds = Bounds::from_prior(&cad, &layout, 1e-3, 3.0, 0.5);
    let sym = Symmetry::new(&cad, &layout);
    let phi = if opts.symmetric {
        let f = Factored::new(&(&train.a * &sym.t), &train.b)?;
        let psi = bounded(&f, &sym.bounds(&bounds), opts.max_cond, &sym.reduce(&prior))?.phi;
        &sym.t * psi
    } else {
        let f = Factored::new(&train.a, &train.b)?;
        bounded(&f, &bounds, opts.max_cond, &prior)?.phi
    };
    let identified = with_parameters(&cad, &layout, &phi)?;
    let written = write_inertials(
        &text,
        &robot.urdf.display().to_string(),
        &cad,
        &identified,
        false,
    )?;
    std::fs::write(out, written).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut md = String::new();
    writeln!(md, "# Identification of {}\n", cad.name)?;
    writeln!(
        md,
        "- log: {} ({} samples used, {} identification, {} cross-validation)",
        source,
        n,
        train_s.len(),
        val_s.len()
    )?;
    writeln!(
        md,
        "- measured: {} of {} joint torques, {} of {} contact wrenches",
        split.measured_joints.iter().filter(|&&m| m).count(),
        split.measured_joints.len(),
        split.measured_contacts.iter().filter(|&&m| m).count(),
        split.contacts.len()
    )?;
    writeln!(
        md,
        "- estimator: gradient (bounded), maximum condition number {:e}, symmetry {}",
        opts.max_cond, opts.symmetric
    )?;
    writeln!(
        md,
        "- total mass: CAD {:.3} kg, identified {:.3} kg",
        cad.total_mass(),
        identified.total_mass()
    )?;
    writeln!(
        md,
        "- force error (RMS, N and N·m): identification {:.4e}",
        rms_error(&train, &phi)
    )?;
    if let Some(v) = &val {
        writeln!(
            md,
            "  cross-validation {:.4e} (CAD model: {:.4e})",
            rms_error(v, &phi),
            rms_error(v, &prior)
        )?;
    }
    writeln!(md, "\n## Results table\n")?;
    let vals: Vec<_> = val.iter().collect();
    let table = results_table(
        &layout,
        &train,
        &vals,
        &prior,
        &bounds,
        &sym,
        &[1e6, 1e3, 1e2],
    )?;
    md.push_str(&table.markdown());
    writeln!(md, "\n## Links\n\n| link | CAD mass (kg) | identified (kg) | CAD CoM (m) | identified CoM (m) |\n|---|---|---|---|---|")?;
    for (b, body) in cad.bodies.iter().enumerate() {
        let c0 = com_of(&layout, &prior, b);
        let c1 = com_of(&layout, &phi, b);
        let f = |c: Option<[f64; 3]>| {
            c.map(|c| format!("{:.4} {:.4} {:.4}", c[0], c[1], c[2]))
                .unwrap_or("–".into())
        };
        writeln!(
            md,
            "| {} | {:.3} | {:.3} | {} | {} |",
            body.link_name,
            prior[layout.mass(b)],
            phi[layout.mass(b)],
            f(c0),
            f(c1)
        )?;
    }
    if let Some(r) = report {
        std::fs::write(r, &md).map_err(|e| format!("{}: {e}", r.display()))?;
    }
    println!(
        "identified {}: total mass {:.3} kg (CAD {:.3} kg), wrote {}",
        cad.name,
        identified.total_mass(),
        cad.total_mass(),
        out.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::identify::log::{Log, LogSample};
    use crate::identify::regressor::tests::humanoid;
    use crate::identify::synthetic::{log_trial, true_robot, Excitation, Noise};
    use crate::model::urdf::{load, LoadOptions};

    #[test]
    fn identify_cli_writes_heavier_urdf() {
        let cad = humanoid();
        let truth = true_robot(&cad, 1, 0.02);
        let exc = Excitation {
            duration: 4.0,
            ..Excitation::trial(21)
        };
        let trial = log_trial(
            &truth.model,
            &exc,
            &Noise {
                force: 2.0,
                moment: 0.2,
                torque: 0.2,
                encoder: 2e-5,
                imu: 1.7e-4,
                seed: 5,
            },
        )
        .unwrap();
        let log = Log {
            calibration: vec![],
            contacts: vec!["l_sole".into(), "r_sole".into()],
            measured_joints: Some(
                cad.joint_names()
                    .iter()
                    .filter(|n| ["hip", "knee", "ankle"].iter().any(|k| n.contains(k)))
                    .map(|s| s.to_string())
                    .collect(),
            ),
            samples: trial
                .samples
                .iter()
                .enumerate()
                .map(|(k, s)| LogSample {
                    t: k as f64 * exc.dt,
                    q: s.q.clone(),
                    v: None,
                    tau: Some(s.tau.clone()),
                    wrenches: Some(
                        s.wrenches
                            .chunks(6)
                            .map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]])
                            .collect(),
                    ),
                    imu: None,
                })
                .collect(),
        };
        let dir = std::env::temp_dir().join(format!("tauforge-identify-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (lp, out, rep) = (
            dir.join("log.json"),
            dir.join("identified.urdf"),
            dir.join("report.md"),
        );
        std::fs::write(&lp, serde_json::to_string(&log).unwrap()).unwrap();
        let urdf = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../examples/robots/humanoid38.urdf"
        );
        crate::cli::run([
            "tauforge",
            "identify",
            urdf,
            "--log",
            lp.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--report",
            rep.to_str().unwrap(),
        ])
        .unwrap();
        let back = load(&out, &LoadOptions::default()).unwrap();
        let (m, mt) = (back.total_mass(), truth.model.total_mass());
        println!(
            "identify CLI: written URDF mass {m:.3} kg, truth {mt:.3} kg, CAD {:.3} kg",
            cad.total_mass()
        );
        assert!((m - mt).abs() < 0.01 * mt, "{m} vs {mt}");
        let report = std::fs::read_to_string(&rep).unwrap();
        assert!(
            report.contains("condition number of regressor") && report.contains("cross-validation"),
            "{report}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
