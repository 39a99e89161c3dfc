//! The pipeline: design the controller (gain schedule, reduced models),
//! trace and emit the module, and write the crate or `$OUT_DIR` file.

use super::error::GenerateError;
use super::report::controller_json_with_reduced;
use super::schema::Config;
use super::tables::resolve_with_reduced;
use crate::control::resolved::ResolvedController;
use crate::control::schedule::{design_schedule, GainSchedule};
use crate::emit::controller::emit_controller;
use crate::emit::krate::{cargo_toml, controller_rs, equivalence_rs, lib_rs, reduced_rs, CrateSpec};
use crate::emit::{module::emit_module, programs};
use crate::model::Model;
use crate::reduce::design::{design_reduced_set, ReducedDesign};
use std::path::{Path, PathBuf};

/// The generated module, in memory.
#[derive(Clone, Debug)]
#[non_exhaustive]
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
#[non_exhaustive]
pub struct Controller {
    /// The config's controller tables, resolved against the model.
    pub resolved: ResolvedController,
    /// The designed table.
    pub schedule: GainSchedule,
    /// The reduced-model controllers, in config order.
    pub reduced: Vec<ReducedDesign>,
}

impl Config {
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
        let schedule = design_schedule(model, &resolved.controller).map_err(|e| GenerateError::Config {
            file: file.clone(),
            reason: e.to_string(),
        })?;
        let reduced = design_reduced_set(model, &resolved.controller, &resolved.reduced, &schedule)
            .map_err(|e| GenerateError::Config { file, reason: e })?;
        Ok(Some(Controller {
            resolved: resolved.controller,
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
                let designs: Vec<_> = c.reduced.iter().map(|d| (d.clone(), d.options.joint_pd)).collect();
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
    /// tests/ and, with a controller, controller.json), each file only if
    /// its content changed. The figures (gain heatmaps, reduced modes) are
    /// `tauforge_sim::crate_figures::write_crate_figures`'s, so that this crate
    /// needs no image library.
    pub fn write_crate(&self, dir: &Path) -> Result<Generated, GenerateError> {
        let g = self.generate()?;
        let urdf = std::fs::canonicalize(&self.urdf).map_err(|e| GenerateError::Io {
            path: self.urdf.display().to_string(),
            source: e,
        })?;
        let urdf = urdf.display().to_string();
        let engine = env!("CARGO_MANIFEST_DIR");
        let runtime = concat!(env!("CARGO_MANIFEST_DIR"), "/../../runtime");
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
            let json = controller_json_with_reduced(
                &g.model,
                &c.resolved,
                self.controller.as_ref(),
                &c.schedule,
                &c.reduced,
                &urdf,
            );
            let text = serde_json::to_string_pretty(&json).map_err(|e| GenerateError::Config {
                file: self.config_file(),
                reason: format!("controller.json: {e}"),
            })?;
            write_file_if_changed(&dir.join("controller.json"), &(text + "\n"))?;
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
