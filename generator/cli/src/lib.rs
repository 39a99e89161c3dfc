//! The command-line interface, as a library module so it can be tested.
//!
//! - `tauforge inspect URDF [--fixed-base] [--couple-mimic] [--lenient] [--json]`
//! - `tauforge generate INPUT --out DIR [--fixed-base] [--lenient] [--scalar f32|f64] [--frames A,B] [--name NAME]`
//! - `tauforge simulate CONFIG --scenario NAME [--controller NAME] [--frequency F] [--amplitude A] [--json]`
//! - `tauforge benchmark CONFIG [--out DIR] [--quick] [--sim internal|mujoco]`
//! - `tauforge export-mjcf INPUT --out robot.xml`
//! - `tauforge eval URDF [--fixed-base] [--couple-mimic] [--lenient] --input SAMPLES.json [--frames A,B]`
//! - `tauforge identify CAD.urdf --log LOG.json --out IDENTIFIED.urdf [--report report.md] [--validate LOG…] [--max-cond 1e3] [--symmetric] [--cutoff-hz 4 | --half-window K] [--com-bound 0.1] [--no-calibrate] [--imu-frame imu]`

pub mod benchmark;
pub mod eval;
pub mod export_mjcf;
pub mod generate;
pub mod identify;
pub mod inspect;
pub mod simulate;

use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::path::PathBuf;

use tauforge::model::urdf::LoadOptions;

/// tauforge: URDF to verified no_std whole-body dynamics and controllers.
#[derive(Parser, Debug)]
#[command(name = "tauforge", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Options shared by every command that loads a robot.
#[derive(clap::Args, Debug, Clone)]
pub struct RobotArgs {
    /// The robot's URDF file.
    pub urdf: PathBuf,
    /// Attach the root link to the world instead of a free-flyer base.
    #[arg(long)]
    pub fixed_base: bool,
    /// Couple mimic joints to their masters (default: independent DoF, as in Pinocchio).
    #[arg(long)]
    pub couple_mimic: bool,
    /// Load what Pinocchio loads: inertias that break the triangle inequality
    /// and a singular mass matrix are warnings instead of errors.
    #[arg(long)]
    pub lenient: bool,
}

impl RobotArgs {
    /// The loader options these flags select.
    pub fn load_options(&self) -> LoadOptions {
        LoadOptions::from_flags(self.fixed_base, self.couple_mimic, self.lenient)
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print the kinematic tree: joints in order, types, axes, masses, limits and frames.
    Inspect {
        #[command(flatten)]
        robot: RobotArgs,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Emit a no_std crate for a robot: Cargo.toml and src/ (self-contained) and the companion equivalence/ with its tests.
    Generate {
        /// A URDF (with defaults) or a TOML config naming one.
        input: PathBuf,
        /// Output directory of the crate.
        #[arg(long)]
        out: PathBuf,
        /// Attach the root link to the world (overrides the config).
        #[arg(long)]
        fixed_base: bool,
        /// Couple mimic joints (overrides the config).
        #[arg(long)]
        couple_mimic: bool,
        /// Load leniently, as Pinocchio does (overrides the config): inertias that
        /// break the triangle inequality and a singular mass matrix are warnings.
        #[arg(long)]
        lenient: bool,
        /// Scalar type: f32 or f64 (overrides the config; default f64).
        #[arg(long)]
        scalar: Option<tauforge::emit::ScalarType>,
        /// Comma-separated frames with a frame_placement function (overrides the config).
        #[arg(long, value_delimiter = ',')]
        frames: Vec<String>,
        /// Package name of the crate (overrides the config; default: the robot's name, sanitised).
        /// Crates sharing a CARGO_TARGET_DIR need distinct names.
        #[arg(long)]
        name: Option<String>,
    },
    /// Write the robot as a MuJoCo model (MJCF): same tree, inertias and limits, motors, contact geometry, floor (docs/mujoco.md).
    ExportMjcf {
        /// A URDF or a TOML config (its [[contacts]] become collision geometry, its first pose a keyframe).
        input: PathBuf,
        /// The MJCF file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Evaluate the engine on samples and print JSON (see docs/cli.md for the format).
    Eval {
        #[command(flatten)]
        robot: RobotArgs,
        /// JSON file `{"samples": [{"q": [...], "v": [...], "a": [...]}]}`.
        #[arg(long)]
        input: PathBuf,
        /// Comma-separated frame names whose placement and LOCAL Jacobian to add.
        #[arg(long, value_delimiter = ',')]
        frames: Vec<String>,
    },
    /// Identify link masses and centres of mass from a log; write an updated URDF.
    Identify {
        #[command(flatten)]
        robot: RobotArgs,
        /// JSON log (see docs/identification.md / `identify::log` for the format).
        #[arg(long)]
        log: PathBuf,
        /// The identified URDF to write.
        #[arg(long)]
        out: PathBuf,
        /// Markdown report (results table, per-link values).
        #[arg(long)]
        report: Option<PathBuf>,
        /// Maximum condition number of the estimate.
        #[arg(long, default_value_t = 1e3)]
        max_cond: f64,
        /// Enforce left/right symmetry of paired links.
        #[arg(long)]
        symmetric: bool,
        /// Half window (samples) of the filtered differentiation (default: from --cutoff-hz).
        #[arg(long)]
        half_window: Option<usize>,
        /// Cut-off (Hz) of the differentiated accelerations; sets the half window from the sampling rate.
        #[arg(long, default_value_t = tauforge_identify::log::DEFAULT_CUTOFF_HZ)]
        cutoff_hz: f64,
        /// Bound (m, per axis) on each body's centre of mass about its CAD one.
        #[arg(long, default_value_t = 0.1)]
        com_bound: f64,
        /// Separate logs to cross-validate on (the whole --log then identifies).
        #[arg(long, num_args = 1..)]
        validate: Vec<PathBuf>,
        /// Skip the kinematic calibration of the joint offsets.
        #[arg(long)]
        no_calibrate: bool,
        /// Model frame of the IMU (IMU-based calibration; an error if missing unless --no-calibrate).
        #[arg(long, default_value = "imu")]
        imu_frame: String,
    },
    /// Every controller against every push: results.md and results.json.
    Benchmark {
        /// A TOML config with a [controller] table and sole corners.
        config: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "target/benchmark")]
        out: PathBuf,
        /// push-back only, 10 N resolution.
        #[arg(long)]
        quick: bool,
        /// Also run the push table in MuJoCo and write both side by side (`mujoco`; needs the `mujoco` feature).
        #[arg(long, default_value = "internal")]
        sim: String,
    },
    /// Push the robot in the nonlinear simulator under a designed controller.
    Simulate {
        /// A TOML config with a [controller] table and sole corners.
        config: PathBuf,
        /// push-back, push-back-150, push-front, push-side, push-shoulder, squat, pose-change or contact-switch.
        #[arg(long)]
        scenario: String,
        /// lqr, lqr-momentum (the config re-designed with that kind), pd, a [[reduced]] name, or NAME-qp (that reduced controller with the QP torque map);
        /// squat: lqr (fixed K, τ₀), lqr-scheduled or lqr-id (inverse-dynamics feed-forward); pose-change: lqr or lqr-id.
        #[arg(long, default_value = "lqr")]
        controller: String,
        /// Gain-table pose (default: the first).
        #[arg(long)]
        pose: Option<String>,
        /// Push force (N), overriding the scenario's.
        #[arg(long)]
        force: Option<f64>,
        /// Also bisect the largest rejected force (1 N resolution).
        #[arg(long)]
        max: bool,
        /// Integration step (s).
        #[arg(long, default_value_t = 5e-4)]
        dt: f64,
        /// Apply each tick's torque one tick late.
        #[arg(long)]
        delay: bool,
        /// Sensor noise std on joint positions (rad; velocities 10×), seeded.
        #[arg(long)]
        noise: Option<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Squat frequency (Hz).
        #[arg(long, default_value_t = 1.0)]
        frequency: f64,
        /// Squat amplitude (m).
        #[arg(long, default_value_t = tauforge_sim::squat::SQUAT_AMPLITUDE)]
        amplitude: f64,
        /// Simulator of the push scenarios: internal, or mujoco (needs the `mujoco` feature; docs/mujoco.md).
        #[arg(long, default_value = "internal")]
        sim: String,
        /// contact-switch: print the CoM error and each foot's load, CoP and slide every 20th control tick to stderr.
        #[arg(long)]
        trace: bool,
    },
}

/// Runs the CLI on `args` (program name first).
pub fn run<I, T>(args: I) -> Result<(), Box<dyn std::error::Error>>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = Cli::try_parse_from(args).inspect_err(|e| {
        // Help and version are not errors.
        if matches!(
            e.kind(),
            clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
        ) {
            let _ = e.print();
            std::process::exit(0);
        }
    })?;
    match cli.command {
        Command::Inspect { robot, json } => inspect::run(&robot, json),
        Command::Benchmark {
            config,
            out,
            quick,
            sim,
        } => benchmark::run(&config, &out, quick, &sim),
        Command::Simulate {
            config,
            scenario,
            controller,
            pose,
            force,
            max,
            dt,
            delay,
            noise,
            json,
            frequency,
            amplitude,
            trace,
            sim,
        } => simulate::run(
            &config,
            &simulate::SimulateArgs {
                scenario,
                controller,
                pose,
                force,
                max,
                dt,
                delay,
                noise,
                json,
                frequency,
                amplitude,
                trace,
                sim,
            },
        ),
        Command::ExportMjcf { input, out } => export_mjcf::run(&input, &out),
        Command::Eval { robot, input, frames } => eval::run(&robot, &input, &frames),
        Command::Identify {
            robot,
            log,
            out,
            report,
            max_cond,
            symmetric,
            half_window,
            cutoff_hz,
            com_bound,
            validate,
            no_calibrate,
            imu_frame,
        } => {
            let opts = identify::IdentifyOptions {
                max_cond,
                symmetric,
                half_window,
                cutoff_hz,
                calibrate: !no_calibrate,
                imu_frame,
                com_bound,
                validate,
            };
            identify::run(&robot, &log, &out, report.as_deref(), &opts)
        }
        Command::Generate {
            input,
            out,
            fixed_base,
            couple_mimic,
            lenient,
            scalar,
            frames,
            name,
        } => {
            let over = generate::Overrides {
                fixed_base,
                couple_mimic,
                lenient,
                scalar,
                frames,
                name,
            };
            generate::run(&input, &out, &over)
        }
    }
}
