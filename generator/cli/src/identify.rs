//! `tauforge identify CAD.urdf --log LOG.json --out IDENTIFIED.urdf
//! [--report report.md] [--validate LOG…] [--max-cond 1e3] [--symmetric]
//! [--cutoff-hz 4 | --half-window K] [--com-bound 0.1] [--no-calibrate]
//! [--imu-frame imu]`: identify body masses and first mass moments from a
//! log (format: [`tauforge_identify::log`]) and write an updated URDF that
//! `tauforge generate` takes as it is.
//!
//! Pipeline: first the kinematic calibration of the joint offsets between
//! the base and the contact frames — from the logged base pose and the
//! log's known contact `placements` when it has them
//! ([`tauforge_identify::placement_calibration`]), otherwise from the IMU
//! (`--imu-frame`, an error when the model has no such frame) and the
//! feet-flat / feet-parallel constraints over the log's `calibration`
//! poses or its samples with an `imu`
//! ([`tauforge_identify::calibration`]); truncated at condition number
//! 1e3; the offsets are added to the logged joint angles of every log.
//! Then the samples (velocities and accelerations by filtered
//! differentiation when not logged, the window chosen from the sampling
//! rate for a second-derivative cut-off of `--cutoff-hz`,
//! [`tauforge_identify::log::half_window_for_cutoff`]), partial force
//! measurement with the logged wrenches and torques (unlogged ones
//! unmeasured), the "gradient" estimator truncated at `--max-cond`, with
//! bounds on the bodies (links merged by fixed joints): masses ≥ 1 g plus
//! the masses of the links fixed to the body and ≤ 3× CAD, each body's
//! centre of mass within `--com-bound` of its CAD one per axis
//! ([`tauforge_identify::estimate::bounded_com`]); optionally the
//! left/right symmetry constraint, the pairs found from the tree's mirror
//! structure (the report says when there is none). With `--validate` the
//! whole log identifies and each validation log cross-validates; without,
//! the first two thirds of the samples identify and the last third
//! cross-validates (all samples identify when there are fewer than 30).
//! The written URDF carries the identified inertials and the offsets
//! folded into the joint origins
//! ([`tauforge_identify::urdf_write::write_joint_offsets`]), so its `q` is
//! the sensors' reading. The report holds the calibration, the
//! differentiation window, the lecture's results table and a per-link
//! table.

use super::RobotArgs;
use nalgebra::DVector;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tauforge::model::urdf::load;
use tauforge::model::Model;
use tauforge_identify::calibration::{calibrate, samples_from_log, Calibration, CalibrationProblem};
use tauforge_identify::estimate::{bounded_com, results_table, rms_error, Bounds, ComBox, Factored, Symmetry};
use tauforge_identify::log::Log;
use tauforge_identify::log::{half_window_for_cutoff, read_log, to_samples};
use tauforge_identify::partial::{stack, ForceSplit, Projected};
use tauforge_identify::placement_calibration::{calibrate_from_placements, PlacementCalibration};
use tauforge_identify::regressor::{com_of, parameters, with_parameters, ParamLayout};
use tauforge_identify::urdf_write::{merged_link_masses, write_inertials, write_joint_offsets};

/// Options of `tauforge identify`.
#[derive(Clone, Debug)]
pub struct IdentifyOptions {
    /// Maximum condition number of the estimate.
    pub max_cond: f64,
    /// Enforce left/right symmetry.
    pub symmetric: bool,
    /// Half window of the filtered differentiation (samples); `None`: from
    /// `cutoff_hz` and the sampling rate.
    pub half_window: Option<usize>,
    /// Cut-off (Hz) of the differentiated accelerations when `half_window`
    /// is `None`.
    pub cutoff_hz: f64,
    /// Calibrate the joint offsets first.
    pub calibrate: bool,
    /// Model frame of the IMU (IMU-based calibration).
    pub imu_frame: String,
    /// Bound (m, per axis) on each body's centre of mass about its CAD one.
    pub com_bound: f64,
    /// Separate cross-validation logs.
    pub validate: Vec<PathBuf>,
}

/// Maximum condition number of the calibration's Gauss–Newton steps.
pub const CALIBRATION_MAX_COND: f64 = 1e3;

/// Samples of a log the placement calibration uses at most.
pub const PLACEMENT_SAMPLES: usize = 200;

/// Smallest body mass of the estimate (kg), on top of the links fixed to it.
pub const MIN_MASS: f64 = 1e-3;

/// Largest body mass of the estimate, relative to the CAD mass.
pub const MAX_MASS_FACTOR: f64 = 3.0;

/// How the offsets were calibrated, or why not.
enum Calibrated {
    /// From the IMU and feet constraints: problem, result, poses.
    Imu(CalibrationProblem, Calibration, usize),
    /// From the logged base pose and known contact placements.
    Placements(PlacementCalibration),
    /// Not calibrated (`--no-calibrate`).
    Skipped(String),
}

impl Calibrated {
    /// `(q index, δ)` of the estimated offsets.
    fn offsets(&self) -> Vec<(usize, f64)> {
        match self {
            Calibrated::Imu(p, c, _) => p.unknowns.iter().copied().zip(c.offsets.iter().copied()).collect(),
            Calibrated::Placements(c) => c.unknowns.iter().copied().zip(c.offsets.iter().copied()).collect(),
            Calibrated::Skipped(_) => Vec::new(),
        }
    }
}

/// The calibration of `log` (module doc).
fn calibrate_log(
    cad: &Model,
    urdf: &str,
    log: &Log,
    source: &str,
    imu_frame: &str,
) -> Result<Calibrated, Box<dyn std::error::Error>> {
    if log.placements.is_some() {
        let c = calibrate_from_placements(cad, log, source, CALIBRATION_MAX_COND, PLACEMENT_SAMPLES)?;
        return Ok(Calibrated::Placements(c));
    }
    if cad.frame_id(imu_frame).is_none() {
        return Err(format!(
            "URDF {urdf}: model {} has no IMU frame {imu_frame:?} (--imu-frame) for the calibration of log {source}: \
             name the IMU's frame with --imu-frame, give the log the contact `placements`, or pass --no-calibrate",
            cad.name
        )
        .into());
    }
    let soles: Vec<&str> = if log.contacts.len() == 2 {
        log.contacts.iter().map(|s| s.as_str()).collect()
    } else {
        vec!["l_sole", "r_sole"]
    };
    let problem = CalibrationProblem::for_feet(cad, imu_frame, [soles[0], soles[1]])
        .map_err(|e| format!("URDF {urdf}: calibration of log {source}: {e} (or pass --no-calibrate)"))?;
    let samples = samples_from_log(cad, log, source)?;
    if samples.is_empty() {
        return Err(format!(
            "log {source}: no IMU orientation, calibration poses or contact placements to calibrate from (pass --no-calibrate)"
        )
        .into());
    }
    let c = calibrate(cad, &problem, &samples, CALIBRATION_MAX_COND)?;
    Ok(Calibrated::Imu(problem, c, samples.len()))
}

/// Adds the offsets to the logged joint angles.
fn apply_offsets(log: &mut Log, offsets: &[(usize, f64)]) {
    for s in log.samples.iter_mut() {
        for &(iq, d) in offsets {
            if let Some(x) = s.q.get_mut(iq) {
                *x += d;
            }
        }
    }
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
    let urdf_name = robot.urdf.display().to_string();
    let mut log = read_log(log_path)?;
    let source = log_path.display().to_string();
    let calibration = if opts.calibrate {
        calibrate_log(&cad, &urdf_name, &log, &source, &opts.imu_frame)?
    } else {
        Calibrated::Skipped("--no-calibrate".to_string())
    };
    let q_offsets = calibration.offsets();
    apply_offsets(&mut log, &q_offsets);
    let mut validation = Vec::new();
    for p in &opts.validate {
        let mut v = read_log(p)?;
        apply_offsets(&mut v, &q_offsets);
        validation.push((p.display().to_string(), v));
    }
    let offsets = named_offsets(&cad, &q_offsets);
    let fixed_mass = merged_link_masses(&text, &urdf_name, &cad)?;
    let fit = fit(&cad, &log, &source, &validation, &fixed_mass, opts)?;
    let identified = with_parameters(&cad, &fit.layout, &fit.phi)?;
    let written = write_inertials(&text, &urdf_name, &cad, &identified, false)?;
    let written = write_joint_offsets(&written, &urdf_name, &cad, &offsets)?;
    std::fs::write(out, written).map_err(|e| format!("{}: {e}", out.display()))?;
    let md = report_markdown(&cad, &identified, &source, opts, &calibration, &offsets, &fit)?;
    if let Some(r) = report {
        std::fs::write(r, &md).map_err(|e| format!("{}: {e}", r.display()))?;
    }
    println!(
        "identified {}: total mass {:.3} kg (CAD {:.3} kg), differentiation half window {} ({:.2} Hz cut-off), wrote {}",
        cad.name,
        identified.total_mass(),
        cad.total_mass(),
        fit.half_window,
        fit.cutoff_hz,
        out.display()
    );
    Ok(())
}

/// The calibrated offsets by joint name.
fn named_offsets(cad: &Model, offsets: &[(usize, f64)]) -> Vec<(String, f64)> {
    let joint_name = |iq: usize| {
        cad.bodies
            .iter()
            .find(|b| b.idx_q == iq && b.kind != tauforge::model::JointKind::FreeFlyer)
            .map(|b| b.joint_name.clone())
            .unwrap_or_default()
    };
    offsets.iter().map(|&(iq, d)| (joint_name(iq), d)).collect()
}

/// The estimate and what the report shows of it.
struct Fit {
    layout: ParamLayout,
    split: ForceSplit,
    /// Samples of the identified log, of them identifying.
    samples: (usize, usize),
    /// Differentiation half window and its cut-off (Hz).
    half_window: usize,
    cutoff_hz: f64,
    train: Projected,
    /// Cross-validation sets: name, samples, rows.
    val: Vec<(String, usize, Projected)>,
    prior: DVector<f64>,
    bounds: Bounds,
    com: ComBox,
    sym: Symmetry,
    phi: DVector<f64>,
    /// Per body, the share `‖V_kᵀ e_m‖²` of its mass direction in the
    /// directions kept at the maximum condition number (1: identifiable).
    mass_score: Vec<f64>,
}

/// The bounded gradient estimate from the (calibrated) logs (module doc).
fn fit(
    cad: &Model,
    log: &Log,
    source: &str,
    validation: &[(String, Log)],
    fixed_mass: &[f64],
    opts: &IdentifyOptions,
) -> Result<Fit, Box<dyn std::error::Error>> {
    let t: Vec<f64> = log.samples.iter().map(|s| s.t).collect();
    let half_window = match opts.half_window {
        Some(k) => k,
        None => half_window_for_cutoff(&t, opts.cutoff_hz, source)?,
    };
    let mut dts: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    dts.sort_by(f64::total_cmp);
    let dt = dts.get(dts.len() / 2).copied().unwrap_or(f64::NAN);
    let cutoff_hz = tauforge_identify::log::second_derivative_cutoff(half_window, dt);
    let (samples, split) = to_samples(cad, log, half_window, source)?;
    let layout = ParamLayout::new(cad, false);
    let n = samples.len();
    let (train_s, val_s) = if !validation.is_empty() || n < 30 {
        (&samples[..], &samples[..0])
    } else {
        samples.split_at(2 * n / 3)
    };
    let train = stack(cad, &layout, &split, train_s)?;
    let mut val = Vec::new();
    if !val_s.is_empty() {
        val.push((
            format!("{source}, last third"),
            val_s.len(),
            stack(cad, &layout, &split, val_s)?,
        ));
    }
    for (name, v) in validation {
        let (vs, vsplit) = to_samples(cad, v, half_window, name)?;
        if vsplit != split {
            return Err(format!(
                "validation log {name}: its contacts or measured forces differ from those of {source}"
            )
            .into());
        }
        val.push((name.clone(), vs.len(), stack(cad, &layout, &split, &vs)?));
    }
    let prior = parameters(cad, &layout);
    let bounds = Bounds::for_bodies(cad, &layout, MIN_MASS, MAX_MASS_FACTOR, fixed_mass)?;
    let com = ComBox::from_prior(cad, opts.com_bound);
    let sym = Symmetry::new(cad, &layout);
    let full = Factored::new(&train.a, &train.b)?;
    let vk = full.kept_directions(opts.max_cond);
    let mass_score = (0..layout.nbodies)
        .map(|b| vk.row(layout.mass(b)).norm_squared())
        .collect();
    let phi = if opts.symmetric {
        let f = Factored::new(&(&train.a * &sym.t), &train.b)?;
        bounded_com(&f, &bounds, &layout, &com, opts.max_cond, &prior, Some(&sym))?.phi
    } else {
        bounded_com(&full, &bounds, &layout, &com, opts.max_cond, &prior, None)?.phi
    };
    Ok(Fit {
        layout,
        split,
        samples: (n, train_s.len()),
        half_window,
        cutoff_hz,
        train,
        val,
        prior,
        bounds,
        com,
        sym,
        phi,
        mass_score,
    })
}

/// The report: the summary, the calibration, the results table and the
/// per-link table.
fn report_markdown(
    cad: &Model,
    identified: &Model,
    source: &str,
    opts: &IdentifyOptions,
    calibration: &Calibrated,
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
        com,
        sym,
        phi,
        ..
    } = fit;
    let (n, n_train) = fit.samples;
    let mut md = String::new();
    writeln!(md, "# Identification of {}\n", cad.name)?;
    writeln!(md, "- log: {source} ({n} samples used, {n_train} identification)")?;
    for (name, k, _) in val {
        writeln!(md, "- cross-validation: {name} ({k} samples)")?;
    }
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
        "- differentiation: quadratic fit over {} samples (half window {}{}), second-derivative cut-off {:.2} Hz",
        2 * fit.half_window + 1,
        fit.half_window,
        if opts.half_window.is_some() {
            " from --half-window".to_string()
        } else if fit.cutoff_hz > opts.cutoff_hz {
            // The log is too short for a window that reaches the cut-off.
            format!(
                ", the longest the log allows: its cut-off is above --cutoff-hz {}",
                opts.cutoff_hz
            )
        } else {
            format!(", the smallest whose cut-off is ≤ --cutoff-hz {}", opts.cutoff_hz)
        },
        fit.cutoff_hz
    )?;
    writeln!(
        md,
        "- estimator: gradient (bounded), maximum condition number {:e}; body masses ≥ {MIN_MASS} kg plus the links fixed to the body, ≤ {MAX_MASS_FACTOR}× CAD; centres of mass within {} m of the CAD ones per axis (worst {:.4} m, {})",
        opts.max_cond,
        com.radius,
        com.worst(layout, phi).0,
        cad.bodies[com.worst(layout, phi).1].link_name
    )?;
    if opts.symmetric && sym.pairs.is_empty() {
        writeln!(md, "- symmetry: requested, but no left/right pair of bodies was found (mirror structure or names): not applied, {} parameters", layout.len())?;
    } else {
        writeln!(
            md,
            "- symmetry: {} ({} left/right body pairs found, {} → {} parameters)",
            opts.symmetric,
            sym.pairs.len(),
            layout.len(),
            sym.t.ncols()
        )?;
    }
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
    for (name, _, v) in val {
        writeln!(
            md,
            "  cross-validation {:.4e} (CAD model: {:.4e}) on {name}",
            rms_error(v, phi),
            rms_error(v, prior)
        )?;
    }
    calibration_section(&mut md, calibration, offsets)?;
    writeln!(md, "\n## Results table\n")?;
    let vals: Vec<_> = val.iter().map(|v| &v.2).collect();
    let table = results_table(layout, train, &vals, prior, bounds, Some(com), sym, &[1e6, 1e3, 1e2])?;
    md.push_str(&table.markdown());
    links_table(&mut md, cad, layout, prior, phi, &fit.mass_score)?;
    Ok(md)
}

/// The report's calibration section: offsets, cost before and after,
/// identifiability.
fn calibration_section(md: &mut String, calibration: &Calibrated, offsets: &[(String, f64)]) -> std::fmt::Result {
    writeln!(md, "\n## Kinematic calibration\n")?;
    let cond = |s: &[f64]| s.first().copied().unwrap_or(0.0) / s.last().copied().unwrap_or(f64::MIN_POSITIVE);
    let shares: Vec<Option<f64>> = match calibration {
        Calibrated::Imu(_, c, n) => {
            writeln!(
                md,
                "- {n} poses (IMU vertical, both soles flat, parallel, at one height); Gauss–Newton, {} iterations, truncated at condition number {CALIBRATION_MAX_COND:e}: {} of {} directions kept, Jacobian condition number {:.3e}",
                c.iterations,
                c.kept,
                c.offsets.len(),
                cond(&c.sigma)
            )?;
            writeln!(
                md,
                "- cost (sum of squared residuals): before {:.4e}, after {:.4e}",
                c.cost_before, c.cost_after
            )?;
            c.identifiability.iter().map(|&x| Some(x)).collect()
        }
        Calibrated::Placements(c) => {
            writeln!(
                md,
                "- {} samples (logged base pose, known contact placements: 6 residuals per flat contact, 3 per point); Gauss–Newton, {} iterations, truncated at condition number {CALIBRATION_MAX_COND:e}: {} of {} directions kept, Jacobian condition number {:.3e}",
                c.samples,
                c.iterations,
                c.kept,
                c.offsets.len(),
                cond(&c.sigma)
            )?;
            writeln!(
                md,
                "- cost (sum of squared residuals): before {:.4e}, after {:.4e}",
                c.cost_before, c.cost_after
            )?;
            vec![None; c.offsets.len()]
        }
        Calibrated::Skipped(why) => {
            writeln!(md, "- not calibrated: {why}")?;
            return Ok(());
        }
    };
    writeln!(
        md,
        "\n| joint | offset δ (°) | share in kept directions |\n|---|---|---|"
    )?;
    for ((name, d), share) in offsets.iter().zip(&shares) {
        let s = share.map(|x| format!("{x:.4}")).unwrap_or("–".into());
        writeln!(md, "| {name} | {:.4} | {s} |", d.to_degrees())?;
    }
    writeln!(md, "\nθ_true = θ_measured + δ; the offsets are folded into the joint origins of the written URDF (its q is the sensors' reading).")?;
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
    mass_score: &[f64],
) -> std::fmt::Result {
    writeln!(md, "\n## Bodies\n\nScore: the share ‖V_kᵀe_m‖² of the body's mass direction in the directions kept at the maximum condition number (1: its mass is identifiable from this log; near 0: it stays near the CAD value).\n\n| body (link) | CAD mass (kg) | identified (kg) | CAD CoM (m) | identified CoM (m) | score |\n|---|---|---|---|---|---|")?;
    for (b, body) in cad.bodies.iter().enumerate() {
        let c0 = com_of(layout, prior, b);
        let c1 = com_of(layout, phi, b);
        let f = |c: Option<[f64; 3]>| {
            c.map(|c| format!("{:.4} {:.4} {:.4}", c[0], c[1], c[2]))
                .unwrap_or("–".into())
        };
        writeln!(
            md,
            "| {} | {:.3} | {:.3} | {} | {} | {:.4} |",
            body.link_name,
            prior[layout.mass(b)],
            phi[layout.mass(b)],
            f(c0),
            f(c1),
            mass_score[b]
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

    /// The worst error (°) of the offsets read back from the written joint
    /// origins (`R_CADᵀ R_new = Rot(axis, δ)`) and the number of true
    /// offsets.
    fn written_offset_error(
        cad: &tauforge::model::Model,
        back: &tauforge::model::Model,
        truth: &tauforge_identify::synthetic::TrueRobot,
    ) -> (f64, usize) {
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
        (worst, moved)
    }

    /// Three held-feet logs of humanoid38's true robot (motion capture
    /// 1e-4 m / 1e-4 rad, encoders 1e-4 rad, no calibration poses), written
    /// to `dir`: one to identify, two to validate.
    fn held_feet_logs(dir: &std::path::Path) -> (tauforge_identify::synthetic::TrueRobot, Vec<std::path::PathBuf>) {
        let cad = humanoid();
        let truth = true_robot(&cad, 1, 0.02);
        let mut paths = Vec::new();
        for k in 0..3 {
            let exc = Excitation {
                duration: 4.0,
                ..Excitation::trial(31 + k)
            };
            let noise = Noise {
                force: 2.0,
                moment: 0.2,
                torque: 0.5,
                encoder: 1e-4,
                imu: 1.7e-4,
                base: 1e-4,
                seed: 40 + k,
            };
            let trial = log_trial(&truth.model, &exc, &noise).unwrap();
            let log = to_log(&truth, &trial, exc.dt, &noise, None).unwrap();
            assert!(log.placements.is_some() && log.calibration.is_empty());
            let p = dir.join(format!("held{k}.json"));
            std::fs::write(&p, serde_json::to_string(&log).unwrap()).unwrap();
            paths.push(p);
        }
        (truth, paths)
    }

    /// Held feet at known placements and a logged base pose: the offsets
    /// come from the kinematics (the IMU path on the same log leaves most
    /// of them unobservable: over 1° off). `--validate` takes the two
    /// held-out logs; the report names them and the chosen window.
    #[test]
    fn identify_cli_calibrates_from_placements_and_validates_on_separate_logs() {
        let dir = std::env::temp_dir().join(format!("tauforge-identify-pl-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (truth, logs) = held_feet_logs(&dir);
        let cad = humanoid();
        let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        let (out, rep) = (dir.join("identified.urdf"), dir.join("report.md"));
        let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
        crate::run([
            "tauforge".to_string(),
            "identify".into(),
            urdf.into(),
            "--log".into(),
            s(&logs[0]),
            "--validate".into(),
            s(&logs[1]),
            s(&logs[2]),
            "--out".into(),
            s(&out),
            "--report".into(),
            s(&rep),
        ])
        .unwrap();
        let back = load(&out, &LoadOptions::default()).unwrap();
        let (worst, moved) = written_offset_error(&cad, &back, &truth);
        let report = std::fs::read_to_string(&rep).unwrap();
        let line = |key: &str| report.lines().find(|l| l.contains(key)).unwrap_or("").to_string();
        let held: Vec<String> = report
            .lines()
            .filter(|l| l.trim_start().starts_with("cross-validation ") && l.contains("(CAD model"))
            .map(|l| l.trim().to_string())
            .collect();
        println!(
            "identify CLI, placements: {moved} offsets, worst written-offset error {worst:.4}°; {}; {}; mass {:.3} kg vs true {:.3}; {held:?}",
            line("known contact placements"),
            line("differentiation"),
            back.total_mass(),
            truth.model.total_mass()
        );
        assert_eq!(moved, 12);
        assert!(worst < 0.1, "offsets within 0.1°: {worst}");
        // Injected sole-wrench noise RMS: 2 N on 3 rows, 0.2 N·m on 3.
        let noise = ((3.0 * 2.0f64.powi(2) + 3.0 * 0.2f64.powi(2)) / 6.0).sqrt();
        for h in &held {
            let x: f64 = h.split_whitespace().nth(1).and_then(|x| x.parse().ok()).unwrap();
            assert!(x <= 1.5 * noise, "held-out RMS {x} within 1.5× the noise {noise}");
        }
        let (m, mt) = (back.total_mass(), truth.model.total_mass());
        assert!((m - mt).abs() < 0.01 * mt, "total mass within 1 %: {m} vs {mt}");
        assert_eq!(report.matches("- cross-validation: ").count(), 2, "{report}");
        assert!(report.contains(&format!("on {}", s(&logs[2]))), "{report}");
        assert!(report.contains("cross validation (2)"), "{report}");
        assert!(line("differentiation").contains("cut-off"), "{report}");
        // The same log without the placements goes the IMU way: worse.
        let mut log: tauforge_identify::log::Log =
            serde_json::from_str(&std::fs::read_to_string(&logs[0]).unwrap()).unwrap();
        log.placements = None;
        let imu_log = dir.join("imu.json");
        std::fs::write(&imu_log, serde_json::to_string(&log).unwrap()).unwrap();
        crate::run(["tauforge", "identify", urdf, "--log", &s(&imu_log), "--out", &s(&out)]).unwrap();
        let back = load(&out, &LoadOptions::default()).unwrap();
        let (worst_imu, _) = written_offset_error(&cad, &back, &truth);
        println!("identify CLI, same log by the IMU: worst written-offset error {worst_imu:.4}°");
        assert!(worst_imu > 10.0 * worst, "{worst_imu} vs {worst}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A URDF of example-robot-data (`$EXAMPLE_ROBOT_DATA`, else the oracle
    /// venv), by its path under `robots/`; in CI (`CI` set) its absence
    /// fails the test, elsewhere the test is skipped loudly.
    fn robot_path(rel: &str) -> Option<String> {
        let mut dirs: Vec<std::path::PathBuf> = std::env::var_os("EXAMPLE_ROBOT_DATA")
            .map(Into::into)
            .into_iter()
            .collect();
        let lib = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/oracle/.venv/lib");
        if let Ok(rd) = std::fs::read_dir(&lib) {
            for e in rd.flatten() {
                dirs.push(
                    e.path()
                        .join("site-packages/cmeel.prefix/share/example-robot-data/robots"),
                );
            }
        }
        let found = dirs.iter().map(|d| d.join(rel)).find(|p| p.is_file());
        if found.is_none() {
            assert!(std::env::var_os("CI").is_none(), "example-robot-data not found in CI");
            eprintln!("\n!!!!!!!! SKIPPED: example-robot-data not found (set EXAMPLE_ROBOT_DATA) — {rel} identification NOT RUN !!!!!!!!\n");
        }
        found.map(|p| p.to_str().expect("utf-8 path").to_string())
    }

    /// One robot's synthetic identification through `tauforge identify`.
    struct RigCase {
        name: &'static str,
        urdf: String,
        rig: tauforge_identify::rig::Rig,
        noise: Noise,
        /// Joints whose torque is logged: names starting with this.
        measured_prefix: Vec<&'static str>,
        duration: f64,
        dt: f64,
        /// Seed of the true robot.
        truth_seed: u64,
        /// Trial `k`'s motion seed is `10·seed + k`, its noise seed
        /// `10·seed + 10 + k`.
        seed: u64,
    }

    /// What [`rig_case`] measured.
    struct RigOutcome {
        cad: tauforge::model::Model,
        truth: tauforge_identify::synthetic::TrueRobot,
        back: tauforge::model::Model,
        report: String,
        mass_error: f64,
        worst_offset: f64,
        moved: usize,
        held: Vec<f64>,
        noise_rms: Vec<f64>,
        /// (body, report score), best first.
        scores: Vec<(usize, f64)>,
        /// Largest |CoP| (x, y) of the true wrenches (flat feet) and the
        /// smallest normal force.
        cop: [f64; 2],
        min_fz: f64,
        /// Largest |c − c_CAD| of a written body.
        worst_com_bound: f64,
    }

    /// A true robot (mass ×1.2–1.8, CoMs shifted ≤ 2 cm, offsets 1°–3° on
    /// the contact chains), three held-contact trials (one identifies, two
    /// `--validate`), `tauforge identify` with default flags, the written
    /// URDF against the truth. `TRIAL_S` overrides the trial length and
    /// `KEEP_DIR` keeps the files.
    fn rig_case(case: &RigCase) -> RigOutcome {
        use tauforge_identify::rig::{rig_log, rig_trial, rig_true_robot, RigExcitation};
        let started = std::time::Instant::now();
        let cad = load(&case.urdf, &LoadOptions::default()).unwrap();
        let truth = rig_true_robot(&cad, &case.rig, case.truth_seed, 0.02, 3.0).unwrap();
        let duration: f64 = std::env::var("TRIAL_S")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(case.duration);
        let keep = std::env::var_os("KEEP_DIR").map(std::path::PathBuf::from);
        let dir = keep.clone().unwrap_or_else(|| {
            std::env::temp_dir().join(format!("tauforge-identify-{}-{}", case.name, std::process::id()))
        });
        std::fs::create_dir_all(&dir).unwrap();
        let measured: Vec<String> = cad
            .joint_names()
            .iter()
            .filter(|n| case.measured_prefix.iter().any(|p| n.starts_with(p)))
            .map(|s| s.to_string())
            .collect();
        let (mut logs, mut noise_rms) = (Vec::new(), Vec::new());
        let (mut cop, mut min_fz) = ([0.0f64; 2], f64::MAX);
        let per = if case.rig.point_feet { 3 } else { 6 };
        for k in 0..3u64 {
            let exc = RigExcitation {
                duration,
                dt: case.dt,
                substeps: 2,
                seed: case.seed * 10 + k,
            };
            let noise = Noise {
                seed: case.seed * 10 + 10 + k,
                ..case.noise
            };
            let trial = rig_trial(&truth.model, &case.rig, &exc, &noise).unwrap();
            // The injected wrench noise RMS, over the logged wrench rows.
            let (mut ss, mut n) = (0.0, 0usize);
            for (a, b) in trial.samples.iter().zip(&trial.clean) {
                for (x, y) in a.wrenches.iter().zip(&b.wrenches) {
                    ss += (x - y).powi(2);
                    n += 1;
                }
                for w in b.wrenches.chunks(per) {
                    min_fz = min_fz.min(w[2]);
                    if per == 6 {
                        let (p, _) = tauforge_identify::synthetic::cop(w);
                        cop = [cop[0].max(p[0].abs()), cop[1].max(p[1].abs())];
                    }
                }
            }
            noise_rms.push((ss / n as f64).sqrt());
            let log = rig_log(&truth, &case.rig, &trial, exc.dt, &noise, Some(measured.clone())).unwrap();
            let p = dir.join(format!("{}{k}.json", case.name));
            std::fs::write(&p, serde_json::to_string(&log).unwrap()).unwrap();
            logs.push(p);
        }
        let generated = started.elapsed().as_secs_f64();
        let (out, rep) = (dir.join("identified.urdf"), dir.join("report.md"));
        let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
        crate::run([
            "tauforge".to_string(),
            "identify".into(),
            case.urdf.clone(),
            "--log".into(),
            s(&logs[0]),
            "--validate".into(),
            s(&logs[1]),
            s(&logs[2]),
            "--out".into(),
            s(&out),
            "--report".into(),
            s(&rep),
        ])
        .unwrap();
        let report = std::fs::read_to_string(&rep).unwrap();
        let back = load(&out, &LoadOptions::default()).unwrap();
        let (m, mt) = (back.total_mass(), truth.model.total_mass());
        let (worst_offset, moved) = written_offset_error(&cad, &back, &truth);
        let held: Vec<f64> = report
            .lines()
            .filter(|l| l.trim_start().starts_with("cross-validation ") && l.contains("(CAD model"))
            .filter_map(|l| l.split_whitespace().nth(1).and_then(|x| x.parse().ok()))
            .collect();
        let mut scores = Vec::new();
        for line in report
            .lines()
            .filter(|l| l.starts_with("| ") && l.matches('|').count() == 7)
        {
            let cells: Vec<&str> = line.split('|').map(|c| c.trim()).collect();
            if let (Some(b), Ok(score)) = (
                cad.bodies.iter().position(|b| b.link_name == cells[1]),
                cells[6].parse::<f64>(),
            ) {
                scores.push((b, score));
            }
        }
        scores.sort_by(|a, b| b.1.total_cmp(&a.1));
        let worst_com_bound = (0..cad.nbodies())
            .filter_map(|b| Some((back.bodies[b].inertia.com()?, cad.bodies[b].inertia.com()?)))
            .map(|(c, c0)| (0..3).map(|k| (c[k] - c0[k]).abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        let top: Vec<String> = scores
            .iter()
            .take(8)
            .map(|&(b, sc)| {
                let (i, t) = (&back.bodies[b].inertia, &truth.model.bodies[b].inertia);
                format!(
                    "{} {sc:.3} {:+.1}%",
                    cad.bodies[b].link_name,
                    100.0 * (i.mass - t.mass) / t.mass
                )
            })
            .collect();
        let line = |key: &str| report.lines().find(|l| l.contains(key)).unwrap_or("").to_string();
        println!(
            "identify {} ({duration} s trials at {} Hz, {generated:.1} s to generate, {:.1} s in all): total mass {m:.4} kg vs true {mt:.4} (CAD {:.4}), \
             error {:.3} %; {moved} offsets, worst error {:.4}°; held-out force RMS {held:.4?} vs injected wrench noise RMS {:.4?}; \
             max |CoP| ({:.3}, {:.3}) m, min f_z {min_fz:.2} N; largest |c − c_CAD| {worst_com_bound:.4} m; best mass scores (score, mass error) {top:?}; {}; {}",
            case.name,
            1.0 / case.dt,
            started.elapsed().as_secs_f64(),
            cad.total_mass(),
            100.0 * (m - mt).abs() / mt,
            worst_offset,
            &noise_rms[1..],
            cop[0],
            cop[1],
            line("differentiation"),
            line("symmetry")
        );
        if keep.is_none() {
            std::fs::remove_dir_all(&dir).ok();
        }
        RigOutcome {
            mass_error: (m - mt).abs() / mt,
            cad,
            truth,
            back,
            report,
            worst_offset,
            moved,
            held,
            noise_rms,
            scores,
            cop,
            min_fz,
            worst_com_bound,
        }
    }

    /// Issue 17's data set, on a robot the pipeline was not tuned on:
    /// talos_reduced as CAD; a true robot ≈1.5× heavier; feet flat and held
    /// at known placements; 500 Hz logs with motion-capture base pose (1e-4
    /// m, 1e-4 rad), IMU, joint angles (1e-4 rad), leg torques (0.5 N·m),
    /// sole wrenches (2 N, 0.2 N·m); default flags. `TRIAL_S=20` runs the
    /// issue's 20 s trials (default 6 s).
    #[test]
    fn identify_cli_talos_reduced_targets() {
        let Some(urdf) = robot_path("talos_data/robots/talos_reduced.urdf") else {
            return;
        };
        let half_sitting = [
            ("arm_left_1_joint", 0.25847),
            ("arm_left_2_joint", 0.173046),
            ("arm_left_4_joint", -0.525366),
            ("arm_left_7_joint", 0.1),
            ("arm_right_1_joint", -0.25847),
            ("arm_right_2_joint", -0.173046),
            ("arm_right_4_joint", -0.525366),
            ("arm_right_7_joint", 0.1),
            ("leg_left_3_joint", -0.411354),
            ("leg_left_4_joint", 0.859395),
            ("leg_left_5_joint", -0.448041),
            ("leg_right_3_joint", -0.411354),
            ("leg_right_4_joint", 0.859395),
            ("leg_right_5_joint", -0.448041),
        ];
        let o = rig_case(&RigCase {
            name: "talos",
            urdf,
            rig: tauforge_identify::rig::Rig {
                contacts: vec!["left_sole_link".into(), "right_sole_link".into()],
                point_feet: false,
                imu: Some("imu_link".into()),
                initial: half_sitting.iter().map(|(n, x)| (n.to_string(), *x)).collect(),
                base_amp: [0.02, 0.03, 0.04, 0.03, 0.05, 0.05],
                joint_amp: 0.4,
                limit_margin: 0.05,
                freq: [0.1, 0.6],
            },
            noise: Noise {
                force: 2.0,
                moment: 0.2,
                torque: 0.5,
                encoder: 1e-4,
                imu: 1.7e-4,
                base: 1e-4,
                seed: 0,
            },
            measured_prefix: vec!["leg_"],
            duration: 6.0,
            dt: 0.002,
            truth_seed: 1,
            seed: 7,
        });
        let torso = o.cad.bodies.iter().position(|b| b.link_name == "torso_2_link").unwrap();
        let (ti, tt) = (&o.back.bodies[torso].inertia, &o.truth.model.bodies[torso].inertia);
        let (ci, ct) = (ti.com().unwrap(), tt.com().unwrap());
        println!(
            "identify talos: torso_2_link mass {:.2} kg vs true {:.2}, CoM error {:.1} mm",
            ti.mass,
            tt.mass,
            1e3 * (0..3).map(|k| (ci[k] - ct[k]).abs()).fold(0.0, f64::max)
        );
        assert_eq!(o.scores.len(), o.cad.nbodies(), "every body has a score in the report");
        assert!(o.mass_error < 0.01, "total mass within 1 %: {}", o.mass_error);
        assert_eq!(o.moved, 12);
        assert!(o.worst_offset < 0.1, "offsets within 0.1°: {}", o.worst_offset);
        assert_eq!(o.held.len(), 2, "{}", o.report);
        for (h, n) in o.held.iter().zip(&o.noise_rms[1..]) {
            assert!(*h <= 1.5 * n, "held-out RMS {h} within 1.5× the noise {n}");
        }
        // Inside a sole rectangle of ±0.10 m fore-aft, ±0.069 m sideways of
        // the sole frame (smaller than Talos' foot), with the feet loaded.
        assert!(
            o.cop[0] < 0.10 && o.cop[1] < 0.069 && o.min_fz > 20.0,
            "{:?}, {}",
            o.cop,
            o.min_fz
        );
        // The CoM bound (--com-bound 0.1 m about the CAD CoMs) holds.
        assert!(o.worst_com_bound <= 0.1 + 1e-9, "{}", o.worst_com_bound);
        // What this data cannot recover: no body's mass direction is near
        // the kept subspace (best 0.16, the ankles), so the per-body
        // targets (mass ≤ 25 %, CoM ≤ 10 mm) have no body to apply to.
        assert!(o.scores[0].1 < 0.2, "{:?}", &o.scores[..3]);
    }

    /// The quadruped: solo12 (example-robot-data), four point feet held,
    /// 500 Hz, all 12 joint torques logged; noise scaled to its 2.5 kg:
    /// forces 0.2 N, torques 0.02 N·m, encoders and motion capture 1e-4.
    #[test]
    fn identify_cli_solo12_point_feet_targets() {
        let Some(urdf) = robot_path("solo_description/robots/solo12.urdf") else {
            return;
        };
        let mut initial = Vec::new();
        // Knees bent, shanks vertical: HFE + KFE = 0 keeps the foot frames
        // level (the initial pose levels the anchor foot's frame).
        for (leg, s) in [("FL", 1.0), ("FR", 1.0), ("HL", -1.0), ("HR", -1.0)] {
            initial.push((format!("{leg}_HFE"), 0.8 * s));
            initial.push((format!("{leg}_KFE"), -0.8 * s));
        }
        let o = rig_case(&RigCase {
            name: "solo12",
            urdf,
            rig: tauforge_identify::rig::Rig {
                contacts: ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
                    .iter()
                    .map(|s| s.to_string())
                    .collect(),
                point_feet: true,
                imu: None,
                initial,
                base_amp: [0.02, 0.02, 0.03, 0.05, 0.05, 0.05],
                joint_amp: 0.0,
                limit_margin: 0.05,
                freq: [0.2, 1.0],
            },
            noise: Noise {
                force: 0.2,
                moment: 0.0,
                torque: 0.02,
                encoder: 1e-4,
                imu: 0.0,
                base: 1e-4,
                seed: 0,
            },
            measured_prefix: vec!["FL_", "FR_", "HL_", "HR_"],
            duration: 6.0,
            dt: 0.002,
            truth_seed: 1,
            seed: 3,
        });
        assert!(o.mass_error < 0.01, "total mass within 1 %: {}", o.mass_error);
        assert_eq!(o.moved, 12);
        assert!(o.worst_offset < 0.1, "offsets within 0.1°: {}", o.worst_offset);
        assert!(o.min_fz > 0.5, "feet loaded: {}", o.min_fz);
        // No body mass is identifiable here either (best 0.221, the lower
        // legs).
        assert!(o.scores[0].1 < 0.3, "{:?}", &o.scores[..3]);
        assert!(o.worst_com_bound <= 0.1 + 1e-9, "{}", o.worst_com_bound);
        for (h, n) in o.held.iter().zip(&o.noise_rms[1..]) {
            assert!(*h <= 1.5 * n, "held-out RMS {h} within 1.5× the noise {n}");
        }
    }

    /// A missing IMU frame is an error naming it (it used to skip the
    /// calibration with one line in the report), unless `--no-calibrate`.
    #[test]
    fn identify_cli_missing_imu_frame_is_an_error() {
        let dir = std::env::temp_dir().join(format!("tauforge-identify-imu-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cad = humanoid();
        let truth = true_robot(&cad, 1, 0.02);
        let exc = Excitation {
            duration: 1.0,
            ..Excitation::trial(5)
        };
        let noise = Noise {
            force: 2.0,
            moment: 0.2,
            torque: 0.5,
            encoder: 1e-4,
            imu: 1.7e-4,
            base: 1e-4,
            seed: 3,
        };
        let trial = log_trial(&truth.model, &exc, &noise).unwrap();
        let mut log = to_log(&truth, &trial, exc.dt, &noise, None).unwrap();
        log.placements = None;
        let (lp, out) = (dir.join("log.json"), dir.join("identified.urdf"));
        std::fs::write(&lp, serde_json::to_string(&log).unwrap()).unwrap();
        let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        let (l, o) = (lp.to_str().unwrap(), out.to_str().unwrap());
        let e = crate::run([
            "tauforge",
            "identify",
            urdf,
            "--log",
            l,
            "--out",
            o,
            "--imu-frame",
            "nope",
        ])
        .unwrap_err()
        .to_string();
        println!("identify CLI, missing IMU frame: {e}");
        assert!(
            e.contains("humanoid38.urdf") && e.contains("\"nope\"") && e.contains("--no-calibrate"),
            "{e}"
        );
        assert!(!out.exists());
        crate::run([
            "tauforge",
            "identify",
            urdf,
            "--log",
            l,
            "--out",
            o,
            "--imu-frame",
            "nope",
            "--no-calibrate",
        ])
        .unwrap();
        assert!(out.exists());
        std::fs::remove_dir_all(&dir).ok();
    }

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
            base: 0.0,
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
        // The IMU path: no known contact placements.
        log.placements = None;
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
        let (worst, moved) = written_offset_error(&cad, &back, &truth);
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
