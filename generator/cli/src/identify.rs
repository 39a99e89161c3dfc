//! `tauforge identify CAD.urdf --log LOG.json --out IDENTIFIED.urdf
//! [--report report.md] [--max-cond 1e3] [--symmetric] [--half-window 3]`:
//! identify link masses and first mass moments from a log (format:
//! [`tauforge_identify::log`]) and write an updated URDF that `tauforge
//! generate` takes as it is.
//!
//! Pipeline: first the kinematic calibration
//! ([`tauforge_identify::calibration`]) of the joint offsets between the base
//! and the two contact frames, from the IMU and the feet-flat /
//! feet-parallel constraints over the log's `calibration` poses (or its
//! samples with an `imu`), truncated at condition number 1e3; the offsets
//! are added to the logged joint angles. Then the log's samples
//! (velocities and accelerations by filtered
//! differentiation when not logged), partial force measurement with the
//! logged wrenches and torques (unlogged ones unmeasured), the "gradient"
//! estimator (bounded, from the CAD values, masses ≥ 1 g and ≤ 3× CAD,
//! |c| ≤ 0.5 m) truncated at `--max-cond`, optionally with the left/right
//! symmetry constraint. The first two thirds of the samples identify, the
//! last third cross-validates (all samples identify when there are fewer
//! than 30). The written URDF carries the identified inertials and the
//! offsets folded into the joint origins
//! ([`tauforge_identify::urdf_write::write_joint_offsets`]), so its `q` is
//! the sensors' reading. The report holds the calibration (offsets, cost
//! before and after, identifiability), the lecture's results table and a
//! per-link table.

use super::RobotArgs;
use nalgebra::DVector;
use std::fmt::Write as _;
use std::path::Path;
use tauforge::model::urdf::load;
use tauforge::model::Model;
use tauforge_identify::calibration::{calibrate, samples_from_log, Calibration, CalibrationProblem};
use tauforge_identify::estimate::{bounded, results_table, rms_error, Bounds, Factored, Symmetry};
use tauforge_identify::log::Log;
use tauforge_identify::log::{read_log, to_samples};
use tauforge_identify::partial::{stack, ForceSplit, Projected};
use tauforge_identify::regressor::{com_of, parameters, with_parameters, ParamLayout};
use tauforge_identify::urdf_write::{write_inertials, write_joint_offsets};

/// Options of `tauforge identify`.
#[derive(Clone, Debug)]
pub struct IdentifyOptions {
    /// Maximum condition number of the estimate.
    pub max_cond: f64,
    /// Enforce left/right symmetry.
    pub symmetric: bool,
    /// Half window of the filtered differentiation (samples).
    pub half_window: usize,
    /// Calibrate the joint offsets first (needs IMU data and the IMU frame).
    pub calibrate: bool,
    /// Model frame of the IMU.
    pub imu_frame: String,
}

/// Maximum condition number of the calibration's Gauss–Newton steps.
pub const CALIBRATION_MAX_COND: f64 = 1e3;

/// What [`calibrate_log`] found: the problem, its solution and the number
/// of poses, or why there is no calibration.
type CalibrationResult = Result<(CalibrationProblem, Calibration, usize), String>;

/// The calibration of `log` (module doc), or why there is none; the
/// estimated offsets are added to the logged joint angles.
fn calibrate_log(
    cad: &Model,
    log: &mut Log,
    source: &str,
    imu_frame: &str,
) -> Result<CalibrationResult, Box<dyn std::error::Error>> {
    if cad.frame_id(imu_frame).is_none() {
        return Ok(Err(format!("model has no IMU frame {imu_frame}")));
    }
    let soles: Vec<&str> = if log.contacts.len() == 2 {
        log.contacts.iter().map(|s| s.as_str()).collect()
    } else {
        vec!["l_sole", "r_sole"]
    };
    let problem = match CalibrationProblem::for_feet(cad, imu_frame, [soles[0], soles[1]]) {
        Ok(p) => p,
        Err(e) => return Ok(Err(e.to_string())),
    };
    let samples = samples_from_log(cad, log, source)?;
    if samples.is_empty() {
        return Ok(Err("the log has no IMU data".into()));
    }
    let c = calibrate(cad, &problem, &samples, CALIBRATION_MAX_COND)?;
    for s in log.samples.iter_mut() {
        for (i, &iq) in problem.unknowns.iter().enumerate() {
            if let Some(x) = s.q.get_mut(iq) {
                *x += c.offsets[i];
            }
        }
    }
    Ok(Ok((problem, c, samples.len())))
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
    let text = std::fs::read_to_string(&robot.urdf).map_err(|e| format!("{}: {e}", robot.urdf.display()))?;
    let mut log = read_log(log_path)?;
    let source = log_path.display().to_string();
    let calibration = if opts.calibrate {
        calibrate_log(&cad, &mut log, &source, &opts.imu_frame)?
    } else {
        Err("--no-calibrate".to_string())
    };
    let offsets = named_offsets(&cad, &calibration);
    let fit = fit(&cad, &log, &source, opts)?;
    let identified = with_parameters(&cad, &fit.layout, &fit.phi)?;
    let urdf_name = robot.urdf.display().to_string();
    let written = write_inertials(&text, &urdf_name, &cad, &identified, false)?;
    let written = write_joint_offsets(&written, &urdf_name, &cad, &offsets)?;
    std::fs::write(out, written).map_err(|e| format!("{}: {e}", out.display()))?;
    let md = report_markdown(&cad, &identified, &source, opts, &calibration, &offsets, &fit)?;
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

/// The calibrated offsets by joint name (none without a calibration).
fn named_offsets(cad: &Model, calibration: &CalibrationResult) -> Vec<(String, f64)> {
    let joint_name = |iq: usize| {
        cad.bodies
            .iter()
            .find(|b| b.idx_q == iq && b.kind != tauforge::model::JointKind::FreeFlyer)
            .map(|b| b.joint_name.clone())
            .unwrap_or_default()
    };
    match calibration {
        Ok((p, c, _)) => p
            .unknowns
            .iter()
            .zip(&c.offsets)
            .map(|(&iq, &d)| (joint_name(iq), d))
            .collect(),
        Err(_) => Vec::new(),
    }
}

/// The estimate and what the report shows of it.
struct Fit {
    layout: ParamLayout,
    split: ForceSplit,
    /// Samples used, of them identifying, cross-validating.
    samples: (usize, usize, usize),
    train: Projected,
    val: Option<Projected>,
    prior: DVector<f64>,
    bounds: Bounds,
    sym: Symmetry,
    phi: DVector<f64>,
}

/// The bounded gradient estimate from the (calibrated) log (module doc).
fn fit(cad: &Model, log: &Log, source: &str, opts: &IdentifyOptions) -> Result<Fit, Box<dyn std::error::Error>> {
    let (samples, split) = to_samples(cad, log, opts.half_window, source)?;
    let layout = ParamLayout::new(cad, false);
    let n = samples.len();
    let (train_s, val_s) = if n >= 30 {
        samples.split_at(2 * n / 3)
    } else {
        (&samples[..], &samples[..0])
    };
    let train = stack(cad, &layout, &split, train_s)?;
    let val = if val_s.is_empty() {
        None
    } else {
        Some(stack(cad, &layout, &split, val_s)?)
    };
    let prior = parameters(cad, &layout);
    let bounds = Bounds::from_prior(cad, &layout, 1e-3, 3.0, 0.5);
    let sym = Symmetry::new(cad, &layout);
    let phi = if opts.symmetric {
        let f = Factored::new(&(&train.a * &sym.t), &train.b)?;
        let psi = bounded(&f, &sym.bounds(&bounds), opts.max_cond, &sym.reduce(&prior))?.phi;
        &sym.t * psi
    } else {
        let f = Factored::new(&train.a, &train.b)?;
        bounded(&f, &bounds, opts.max_cond, &prior)?.phi
    };
    Ok(Fit {
        layout,
        split,
        samples: (n, train_s.len(), val_s.len()),
        train,
        val,
        prior,
        bounds,
        sym,
        phi,
    })
}

/// The report: the summary, the calibration, the results table and the
/// per-link table.
fn report_markdown(
    cad: &Model,
    identified: &Model,
    source: &str,
    opts: &IdentifyOptions,
    calibration: &CalibrationResult,
    offsets: &[(String, f64)],
    fit: &Fit,
) -> Result<String, Box<dyn std::error::Error>> {
    let Fit {
        layout,
        split,
        train,
        val,
        prior,
        bounds,
        sym,
        phi,
        ..
    } = fit;
    let (n, n_train, n_val) = fit.samples;
    let mut md = String::new();
    writeln!(md, "# Identification of {}\n", cad.name)?;
    writeln!(
        md,
        "- log: {} ({} samples used, {} identification, {} cross-validation)",
        source, n, n_train, n_val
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
        rms_error(train, phi)
    )?;
    if let Some(v) = val {
        writeln!(
            md,
            "  cross-validation {:.4e} (CAD model: {:.4e})",
            rms_error(v, phi),
            rms_error(v, prior)
        )?;
    }
    calibration_section(&mut md, calibration, offsets)?;
    writeln!(md, "\n## Results table\n")?;
    let vals: Vec<_> = val.iter().collect();
    let table = results_table(layout, train, &vals, prior, bounds, sym, &[1e6, 1e3, 1e2])?;
    md.push_str(&table.markdown());
    links_table(&mut md, cad, layout, prior, phi)?;
    Ok(md)
}

/// The report's calibration section: offsets, cost before and after,
/// identifiability.
fn calibration_section(
    md: &mut String,
    calibration: &CalibrationResult,
    offsets: &[(String, f64)],
) -> std::fmt::Result {
    writeln!(md, "\n## Kinematic calibration\n")?;
    match calibration {
        Ok((_, c, n)) => {
            writeln!(
                md,
                "- {n} poses (IMU vertical, both soles flat, parallel, at one height); Gauss–Newton, {} iterations, truncated at condition number {CALIBRATION_MAX_COND:e}: {} of {} directions kept, Jacobian condition number {:.3e}",
                c.iterations,
                c.kept,
                c.offsets.len(),
                c.sigma.first().copied().unwrap_or(0.0) / c.sigma.last().copied().unwrap_or(f64::MIN_POSITIVE)
            )?;
            writeln!(
                md,
                "- cost (sum of squared residuals): before {:.4e}, after {:.4e}",
                c.cost_before, c.cost_after
            )?;
            writeln!(
                md,
                "\n| joint | offset δ (°) | share in kept directions |\n|---|---|---|"
            )?;
            for ((name, d), share) in offsets.iter().zip(&c.identifiability) {
                writeln!(md, "| {name} | {:.4} | {share:.4} |", d.to_degrees())?;
            }
            writeln!(md, "\nθ_true = θ_measured + δ; the offsets are folded into the joint origins of the written URDF (its q is the sensors' reading).")?;
        }
        Err(why) => writeln!(md, "- not calibrated: {why}")?,
    }
    Ok(())
}

/// The report's per-link table: CAD and identified masses and centres of
/// mass.
fn links_table(
    md: &mut String,
    cad: &Model,
    layout: &ParamLayout,
    prior: &DVector<f64>,
    phi: &DVector<f64>,
) -> std::fmt::Result {
    writeln!(md, "\n## Links\n\n| link | CAD mass (kg) | identified (kg) | CAD CoM (m) | identified CoM (m) |\n|---|---|---|---|---|")?;
    for (b, body) in cad.bodies.iter().enumerate() {
        let c0 = com_of(layout, prior, b);
        let c1 = com_of(layout, phi, b);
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
    Ok(())
}

#[cfg(test)]
mod tests {

    fn humanoid() -> tauforge::model::Model {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        tauforge::model::urdf::load(path, &tauforge::model::urdf::LoadOptions::default()).expect("humanoid38 loads")
    }
    use tauforge::model::urdf::{load, LoadOptions};
    use tauforge::model::JointKind;
    use tauforge_identify::synthetic::{
        calibration_log, calibration_poses, log_trial, to_log, true_robot, Excitation, Noise, PoseRanges,
    };

    /// The whole workflow on a true robot with joint offsets: a log with
    /// measured (offset, noisy) angles, the pelvis IMU and 40 calibration
    /// poses → `tauforge identify` → a URDF whose offsets, read back from
    /// its joint origins, are within 0.2° of the truth and whose mass is
    /// within 1 % → `tauforge generate` takes it.
    #[test]
    fn identify_cli_calibrates_writes_offsets_and_heavier_urdf() {
        let cad = humanoid();
        let truth = true_robot(&cad, 1, 0.02);
        let exc = Excitation {
            duration: 4.0,
            ..Excitation::trial(21)
        };
        let noise = Noise {
            force: 2.0,
            moment: 0.2,
            torque: 0.2,
            encoder: 2e-5,
            imu: 1.7e-4,
            seed: 5,
        };
        let trial = log_trial(&truth.model, &exc, &noise).unwrap();
        let legs: Vec<String> = cad
            .joint_names()
            .iter()
            .filter(|n| ["hip", "knee", "ankle"].iter().any(|k| n.contains(k)))
            .map(|s| s.to_string())
            .collect();
        let mut log = to_log(&truth, &trial, exc.dt, &noise, Some(legs)).unwrap();
        let poses = calibration_poses(&truth.model, 40, 3, &PoseRanges::default()).unwrap();
        log.calibration = calibration_log(&truth, &poses, &noise).unwrap();
        let dir = std::env::temp_dir().join(format!("tauforge-identify-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (lp, out, rep) = (dir.join("log.json"), dir.join("identified.urdf"), dir.join("report.md"));
        std::fs::write(&lp, serde_json::to_string(&log).unwrap()).unwrap();
        let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        crate::run([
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
        // δ read back from the written joint origins: R_CADᵀ R_new = Rot(axis, δ).
        let mut worst = 0.0f64;
        let mut moved = 0;
        for (b, body) in cad.bodies.iter().enumerate() {
            if let JointKind::Revolute { axis, .. } = body.kind {
                let (r0, r1) = (&body.placement.rot, &back.bodies[b].placement.rot);
                let rel = tauforge::engine::spatial::mul_mtm(r0, r1);
                let w = tauforge::engine::configuration::log_so3(&rel);
                let d = w[0] * axis[0] + w[1] * axis[1] + w[2] * axis[2];
                let t = truth.joint_offsets[body.idx_q - 7];
                if t != 0.0 {
                    moved += 1;
                }
                worst = worst.max((d - t).abs().to_degrees());
            }
        }
        println!(
            "identify CLI: written URDF mass {m:.3} kg, truth {mt:.3} kg, CAD {:.3} kg; {moved} offsets, worst written-offset error {worst:.4}°",
            cad.total_mass()
        );
        assert_eq!(moved, 12);
        assert!(worst < 0.2, "offsets in the URDF within 0.2°: {worst}");
        assert!((m - mt).abs() < 0.01 * mt, "{m} vs {mt}");
        let report = std::fs::read_to_string(&rep).unwrap();
        let cal = report
            .split("## Kinematic calibration")
            .nth(1)
            .and_then(|r| r.split("## Results table").next())
            .unwrap_or("");
        println!("report, calibration section:{cal}");
        assert!(
            report.contains("condition number of regressor")
                && report.contains("cross-validation")
                && report.contains("## Kinematic calibration")
                && report.contains("12 of 12 directions kept"),
            "{report}"
        );
        // `tauforge generate` takes the written URDF as it is.
        let gen = dir.join("crate");
        crate::run([
            "tauforge",
            "generate",
            out.to_str().unwrap(),
            "--out",
            gen.to_str().unwrap(),
        ])
        .unwrap();
        assert!(gen.join("Cargo.toml").exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
