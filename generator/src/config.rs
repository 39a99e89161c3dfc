//! [`Config`]: what to generate, shared by `build.rs`, the CLI and TOML
//! config files (one plain struct, so they cannot drift apart).
//!
//! In a `build.rs`, in the style of prost-build:
//!
//! ```no_run
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     tauforge::Config::new("robots/humanoid38.urdf")
//!         .scalar(tauforge::ScalarType::F32)
//!         .frames(["l_sole", "r_sole"])
//!         .compile()?; // writes $OUT_DIR/humanoid38.rs
//!     Ok(())
//! }
//! ```
//!
//! and in the crate: `mod robot { include!(concat!(env!("OUT_DIR"), "/humanoid38.rs")); }`
//! (the crate needs `libm = "0.2"`).

use crate::control::heatmap::write_png;
use crate::control::report::controller_json_with_reduced;
use crate::control::schedule::{design_schedule, GainSchedule};
use crate::control::spec::{
    resolve_with_reduced, ContactSetSpec, ContactSpec, ControllerSpec, PoseSpec, ReducedSpec, ResolvedController,
};
use crate::emit::controller::emit_controller;
use crate::emit::krate::{cargo_toml, controller_rs, equivalence_rs, lib_rs, reduced_rs, CrateSpec};
use crate::emit::{module::emit_module, programs, ScalarType};
use crate::model::urdf::{load, LoadOptions};
use crate::model::{FrameKind, Model};
use crate::reduce::design::{design_reduced_set, ReducedDesign};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What to generate. Every field has a default except `urdf`.
///
/// As a TOML file (paths relative to the file):
///
/// ```toml
/// urdf = "robots/humanoid38.urdf"
/// fixed_base = false
/// couple_mimic = false
/// scalar = "f64"
/// frames = ["l_sole", "r_sole"]
/// lenient = false
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The robot's URDF.
    pub urdf: PathBuf,
    /// Attach the root link to the world instead of a free-flyer base.
    #[serde(default)]
    pub fixed_base: bool,
    /// Couple mimic joints to their masters.
    #[serde(default)]
    pub couple_mimic: bool,
    /// Scalar type of the emitted code.
    #[serde(default)]
    pub scalar: ScalarType,
    /// Frames that get a `frame_placement_*` function. Empty: the default
    /// set, every link frame whose name contains "sole" or "foot" (case
    /// insensitive), or, if there is none, every leaf link.
    #[serde(default)]
    pub frames: Vec<String>,
    /// Load the URDF leniently ([`LoadOptions::lenient`]): inertias that
    /// break the triangle inequality and a singular mass matrix are
    /// warnings, as in Pinocchio, instead of errors.
    #[serde(default)]
    pub lenient: bool,
    /// Cargo package / module name; default: the robot name, sanitised.
    #[serde(default)]
    pub name: Option<String>,
    /// Contacts the robot can make (`[[contacts]]`).
    #[serde(default)]
    pub contacts: Vec<ContactSpec>,
    /// Named sets of contacts held together (`[[contact_sets]]`).
    #[serde(default)]
    pub contact_sets: Vec<ContactSetSpec>,
    /// Nominal poses, one gain-table entry each (`[[poses]]`).
    #[serde(default)]
    pub poses: Vec<PoseSpec>,
    /// The whole-body controller (`[controller]`); none: dynamics only.
    #[serde(default)]
    pub controller: Option<ControllerSpec>,
    /// Reduced-model controllers (`[[reduced]]`, Yamane 2012).
    #[serde(default)]
    pub reduced: Vec<ReducedSpec>,
    /// Where `compile()` writes (default: `$OUT_DIR`).
    #[serde(skip)]
    pub out_dir: Option<PathBuf>,
    /// The TOML file this config was read from, if any (for errors and
    /// `cargo:rerun-if-changed`).
    #[serde(skip)]
    pub source: Option<PathBuf>,
}

/// Why generation failed.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// The robot did not load.
    #[error(transparent)]
    Model(#[from] crate::model::urdf::ModelError),
    /// A config file was bad.
    #[error("{file}: {reason}")]
    Config {
        /// The file.
        file: String,
        /// Why.
        reason: String,
    },
    /// A frame named in the config is not in the robot.
    #[error("{file}: frames: no frame named \"{frame}\" in robot \"{robot}\"")]
    UnknownFrame {
        /// The URDF.
        file: String,
        /// The frame.
        frame: String,
        /// The robot.
        robot: String,
    },
    /// Tracing failed.
    #[error("tracing: {0}")]
    Trace(#[from] crate::trace::TraceError),
    /// Emission failed.
    #[error(transparent)]
    Emit(#[from] crate::emit::rust::EmitError),
    /// A template is broken.
    #[error(transparent)]
    Crate(#[from] crate::emit::krate::CrateError),
    /// Writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// `compile()` outside a build script without `out_dir`.
    #[error("OUT_DIR is not set: call Config::out_dir or run from build.rs")]
    NoOutDir,
}

/// The generated module, in memory.
#[derive(Clone, Debug)]
pub struct Generated {
    /// The model it was generated from.
    pub model: Model,
    /// Module / package name.
    pub name: String,
    /// The module source (`include!`-able).
    pub source: String,
    /// The frames with functions.
    pub frames: Vec<String>,
    /// Per-function operation counts.
    pub op_counts: Vec<(String, crate::emit::OpCounts)>,
    /// The designed controller, if the config has one.
    pub controller: Option<Controller>,
    /// Warnings of generation (the model's loader warnings are in `model`).
    pub warnings: Vec<String>,
}

/// A designed controller: the resolved config tables and the gain schedule.
#[derive(Clone, Debug)]
pub struct Controller {
    /// The config's controller tables, resolved against the model.
    pub resolved: ResolvedController,
    /// The designed table.
    pub schedule: GainSchedule,
    /// The reduced-model controllers, in config order.
    pub reduced: Vec<ReducedDesign>,
}

/// Expands `${VAR}` in a config path (e.g. `${EXAMPLE_ROBOT_DATA}/talos_data/…`
/// for URDFs installed by pip, which are never copied into a repository).
fn expand_env(p: &Path, file: &str) -> Result<PathBuf, GenerateError> {
    let s = p.to_string_lossy();
    let mut out = String::new();
    let mut rest: &str = &s;
    while let Some(i) = rest.find("${") {
        out.push_str(&rest[..i]);
        let tail = &rest[i + 2..];
        let j = tail.find('}').ok_or_else(|| GenerateError::Config {
            file: file.into(),
            reason: format!("urdf = \"{s}\": unclosed ${{"),
        })?;
        let var = &tail[..j];
        let val = std::env::var(var).map_err(|_| GenerateError::Config {
            file: file.into(),
            reason: format!("urdf = \"{s}\": environment variable {var} is not set"),
        })?;
        out.push_str(&val);
        rest = &tail[j + 1..];
    }
    out.push_str(rest);
    Ok(PathBuf::from(out))
}

impl Config {
    /// A config for `urdf` with every default.
    pub fn new(urdf: impl Into<PathBuf>) -> Self {
        Config {
            urdf: urdf.into(),
            fixed_base: false,
            couple_mimic: false,
            scalar: ScalarType::F64,
            frames: Vec::new(),
            lenient: false,
            name: None,
            contacts: Vec::new(),
            contact_sets: Vec::new(),
            poses: Vec::new(),
            controller: None,
            reduced: Vec::new(),
            out_dir: None,
            source: None,
        }
    }

    /// Reads a TOML config; relative paths are taken from its directory.
    pub fn from_toml_file(path: &Path) -> Result<Self, GenerateError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| GenerateError::Io {
            path: file.clone(),
            source: e,
        })?;
        let mut c: Config = toml::from_str(&text).map_err(|e| GenerateError::Config {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        c.urdf = expand_env(&c.urdf, &file)?;
        if c.urdf.is_relative() {
            c.urdf = path.parent().unwrap_or(Path::new(".")).join(&c.urdf);
        }
        c.source = Some(path.to_path_buf());
        Ok(c)
    }

    /// A URDF (`*.urdf`) with defaults, or a TOML config naming one: how
    /// every command takes its input.
    pub fn from_input(path: &Path) -> Result<Self, GenerateError> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("toml") => Self::from_toml_file(path),
            _ => Ok(Self::new(path)),
        }
    }

    /// Sets the scalar type.
    pub fn scalar(&mut self, s: ScalarType) -> &mut Self {
        self.scalar = s;
        self
    }
    /// Fixed or floating base.
    pub fn fixed_base(&mut self, fixed: bool) -> &mut Self {
        self.fixed_base = fixed;
        self
    }
    /// Mimic coupling.
    pub fn couple_mimic(&mut self, couple: bool) -> &mut Self {
        self.couple_mimic = couple;
        self
    }
    /// Lenient loading ([`LoadOptions::lenient`]).
    pub fn lenient(&mut self, lenient: bool) -> &mut Self {
        self.lenient = lenient;
        self
    }
    /// Frames with a `frame_placement_*` function.
    pub fn frames<I, S>(&mut self, frames: I) -> &mut Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        self.frames = frames.into_iter().map(Into::into).collect();
        self
    }
    /// Module / package name.
    pub fn name(&mut self, name: impl Into<String>) -> &mut Self {
        self.name = Some(name.into());
        self
    }
    /// Output directory of [`Config::compile`].
    pub fn out_dir(&mut self, dir: impl Into<PathBuf>) -> &mut Self {
        self.out_dir = Some(dir.into());
        self
    }

    /// Loader options.
    pub fn load_options(&self) -> LoadOptions {
        LoadOptions {
            floating_base: !self.fixed_base,
            couple_mimic: self.couple_mimic,
            lenient: self.lenient,
            ..LoadOptions::default()
        }
    }

    /// Loads the robot.
    pub fn load_model(&self) -> Result<Model, GenerateError> {
        Ok(load(&self.urdf, &self.load_options())?)
    }

    fn frame_ids(&self, model: &Model) -> Result<Vec<usize>, GenerateError> {
        if !self.frames.is_empty() {
            return self
                .frames
                .iter()
                .map(|n| {
                    model.frame_id(n).ok_or_else(|| GenerateError::UnknownFrame {
                        file: self.urdf.display().to_string(),
                        frame: n.clone(),
                        robot: model.name.clone(),
                    })
                })
                .collect();
        }
        let links: Vec<usize> = (0..model.frames.len())
            .filter(|&k| model.frames[k].kind == FrameKind::Link)
            .collect();
        let feet: Vec<usize> = links
            .iter()
            .copied()
            .filter(|&k| {
                let n = model.frames[k].name.to_lowercase();
                n.contains("sole") || n.contains("foot")
            })
            .collect();
        if !feet.is_empty() {
            return Ok(feet);
        }
        // Leaf links: link frames no other frame's link hangs off. A link
        // frame is a leaf when no body has it as its own link and no other
        // frame shares its body... approximated by bodies without children.
        let has_child: Vec<bool> = {
            let mut v = vec![false; model.bodies.len()];
            for b in &model.bodies {
                if let Some(p) = b.parent {
                    v[p] = true;
                }
            }
            v
        };
        Ok(links
            .into_iter()
            .filter(|&k| match model.frames[k].body {
                Some(b) => !has_child[b] && model.frames[k].name == model.bodies[b].link_name,
                None => false,
            })
            .collect())
    }

    /// The package / module name.
    pub fn package_name(&self, model: &Model) -> String {
        let raw = self.name.clone().unwrap_or_else(|| model.name.clone());
        let mut s: String = raw
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() {
                    c.to_ascii_lowercase()
                } else {
                    '_'
                }
            })
            .collect();
        if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
            s.insert_str(0, "robot_");
        }
        s
    }

    fn config_file(&self) -> String {
        self.source.as_ref().unwrap_or(&self.urdf).display().to_string()
    }

    /// Resolves and designs the controller, if the config has one.
    pub fn design_controller(&self, model: &Model) -> Result<Option<Controller>, GenerateError> {
        let Some(spec) = &self.controller else {
            if !self.poses.is_empty() || !self.contact_sets.is_empty() || !self.reduced.is_empty() {
                return Err(GenerateError::Config {
                    file: self.config_file(),
                    reason: "[[poses]], [[contact_sets]] or [[reduced]] given without a [controller] table".into(),
                });
            }
            return Ok(None);
        };
        let file = self.config_file();
        let resolved = resolve_with_reduced(
            model,
            spec,
            &self.contacts,
            &self.contact_sets,
            &self.poses,
            &self.reduced,
        )
        .map_err(|e| GenerateError::Config {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        let schedule = design_schedule(model, &resolved).map_err(|e| GenerateError::Config {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        let reduced =
            design_reduced_set(model, &resolved, &schedule).map_err(|e| GenerateError::Config { file, reason: e })?;
        Ok(Some(Controller {
            resolved,
            schedule,
            reduced,
        }))
    }

    /// Generates the module in memory.
    pub fn generate(&self) -> Result<Generated, GenerateError> {
        let model = self.load_model()?;
        if !(model.total_mass() > 0.0) {
            // The centre of mass (and A_G's shift to it) divides by the mass.
            return Err(GenerateError::Config {
                file: self.urdf.display().to_string(),
                reason: format!(
                    "robot \"{}\" has no moving mass (nv {}): its centre of mass is undefined, nothing to generate",
                    model.name, model.nv
                ),
            });
        }
        let frames = self.frame_ids(&model)?;
        let controller = self.design_controller(&model)?;
        let warnings = crate::control::schedule::effort_warnings(&model);
        let progs = programs::build(&model, self.scalar, &frames)?;
        let mut source = emit_module(&model, self.scalar, &frames, &progs)?;
        if let Some(c) = &controller {
            source.push('\n');
            source.push_str(&emit_controller(&model, self.scalar, &c.schedule)?);
            if !c.reduced.is_empty() {
                let designs: Vec<_> = c
                    .reduced
                    .iter()
                    .zip(&c.resolved.reduced)
                    .map(|(d, r)| (d.clone(), r.options.joint_pd))
                    .collect();
                source.push('\n');
                source.push_str(&crate::emit::reduced::emit_reduced(
                    &model,
                    self.scalar,
                    &designs,
                    &c.schedule.effort_limit,
                )?);
            }
        }
        let op_counts = progs.iter().map(|(p, _)| (p.name.clone(), p.op_counts())).collect();
        Ok(Generated {
            name: self.package_name(&model),
            frames: frames.iter().map(|&f| model.frames[f].name.clone()).collect(),
            model,
            source,
            op_counts,
            controller,
            warnings,
        })
    }

    /// For `build.rs`: generates into `$OUT_DIR/<name>.rs` (or
    /// [`Config::out_dir`]), writing only if the content changed, and
    /// prints `cargo:rerun-if-changed` for the URDF.
    pub fn compile(&self) -> Result<PathBuf, GenerateError> {
        let dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => PathBuf::from(std::env::var_os("OUT_DIR").ok_or(GenerateError::NoOutDir)?),
        };
        println!("cargo:rerun-if-changed={}", self.urdf.display());
        if let Some(src) = &self.source {
            println!("cargo:rerun-if-changed={}", src.display());
        }
        let g = self.generate()?;
        let path = dir.join(format!("{}.rs", g.name));
        write_file_if_changed(&path, &g.source)?;
        Ok(path)
    }

    /// For the CLI: writes a complete crate into `dir` (Cargo.toml, src/,
    /// tests/), each file only if its content changed.
    pub fn write_crate(&self, dir: &Path) -> Result<Generated, GenerateError> {
        let g = self.generate()?;
        let urdf = std::fs::canonicalize(&self.urdf).map_err(|e| GenerateError::Io {
            path: self.urdf.display().to_string(),
            source: e,
        })?;
        let urdf = urdf.display().to_string();
        let engine = env!("CARGO_MANIFEST_DIR");
        let runtime = concat!(env!("CARGO_MANIFEST_DIR"), "/../runtime");
        let runtime = std::fs::canonicalize(runtime)
            .map(|p| p.display().to_string())
            .unwrap_or_else(|_| runtime.to_string());
        let config = match (&g.controller, &self.source) {
            (Some(_), Some(src)) => Some(
                std::fs::canonicalize(src)
                    .map_err(|e| GenerateError::Io { path: src.display().to_string(), source: e })?
                    .display()
                    .to_string(),
            ),
            (Some(_), None) => {
                return Err(GenerateError::Config {
                    file: self.urdf.display().to_string(),
                    reason: "a crate with a controller must be generated from a TOML config (its test re-designs the controller from it)".into(),
                })
            }
            _ => None,
        };
        let spec = CrateSpec {
            package: &g.name,
            robot: &g.model.name,
            urdf: &urdf,
            fixed_base: self.fixed_base,
            couple_mimic: self.couple_mimic,
            lenient: self.lenient,
            scalar: self.scalar,
            frames: &g.frames,
            engine_path: engine,
            config: config.as_deref(),
            runtime_path: &runtime,
        };
        write_file_if_changed(&dir.join("Cargo.toml"), &cargo_toml(&spec)?)?;
        write_file_if_changed(&dir.join("src/lib.rs"), &lib_rs(&spec)?)?;
        write_file_if_changed(&dir.join("src/dynamics.rs"), &g.source)?;
        write_file_if_changed(&dir.join("tests/equivalence.rs"), &equivalence_rs(&spec)?)?;
        if let Some(c) = &g.controller {
            write_file_if_changed(&dir.join("tests/controller.rs"), &controller_rs(&spec)?)?;
            if !c.reduced.is_empty() {
                write_file_if_changed(&dir.join("tests/reduced.rs"), &reduced_rs(&spec)?)?;
            }
            for d in &c.reduced {
                // The first five modes θ₀ ± α·Ū_i, front and side views.
                let set = c
                    .schedule
                    .entries
                    .iter()
                    .find(|e| e.pose == d.pose)
                    .map(|e| e.set)
                    .unwrap_or(0);
                let contacts = c.schedule.set_contacts.get(set).cloned().unwrap_or_default();
                crate::reduce::figures::write_mode_pngs(
                    &dir.join("modes").join(&d.name),
                    &g.model,
                    &d.controller.reduction,
                    &contacts,
                    5,
                    0.3,
                )
                .map_err(|e| GenerateError::Config {
                    file: self.config_file(),
                    reason: format!("reduced \"{}\": {e}", d.name),
                })?;
            }
            let json = controller_json_with_reduced(&g.model, &c.resolved, &c.schedule, &c.reduced, &urdf);
            let text = serde_json::to_string_pretty(&json).map_err(|e| GenerateError::Config {
                file: self.config_file(),
                reason: format!("controller.json: {e}"),
            })?;
            write_file_if_changed(&dir.join("controller.json"), &(text + "\n"))?;
            for e in &c.schedule.entries {
                let mut png = Vec::new();
                // Position gains: torques by the NV position states.
                let kp = e.k.columns(0, g.model.nv).clone_owned();
                write_png(&mut png, &kp, 6).map_err(|err| GenerateError::Config {
                    file: self.config_file(),
                    reason: format!("poses \"{}\": {err}", e.pose),
                })?;
                let file: String = e
                    .pose
                    .chars()
                    .map(|c| {
                        if c.is_ascii_alphanumeric() || "._-".contains(c) {
                            c
                        } else {
                            '_'
                        }
                    })
                    .collect();
                write_bytes_if_changed(&dir.join("heatmaps").join(format!("{file}.png")), &png)?;
            }
        }
        Ok(g)
    }
}

/// Writes `content` to `path` unless it already holds exactly that, so
/// builds that depend on the file don't rerun (prost-build's habit).
pub fn write_file_if_changed(path: &Path, content: &str) -> Result<(), GenerateError> {
    write_bytes_if_changed(path, content.as_bytes())
}

/// [`write_file_if_changed`] for bytes.
pub fn write_bytes_if_changed(path: &Path, content: &[u8]) -> Result<(), GenerateError> {
    let io = |e| GenerateError::Io {
        path: path.display().to_string(),
        source: e,
    };
    if let Ok(old) = std::fs::read(path) {
        if old == content {
            return Ok(());
        }
    }
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io)?;
    }
    std::fs::write(path, content).map_err(io)
}
