//! The pipeline: design the controller (gain schedule, reduced models),
//! trace and emit the module, and write the crate or `$OUT_DIR` file.

use super::error::GenerateError;
use super::report::controller_json_with_reduced;
use super::schema::Config;
use super::tables::resolve_with_reduced;
use crate::control::resolved::ResolvedController;
use crate::control::schedule::{design_schedule, GainSchedule};
use crate::emit::controller::emit_controller;
use crate::emit::krate::{
    cargo_toml, controller_rs, equivalence_cargo_toml, equivalence_rs, lib_rs, reduced_rs, runtime_rs,
    vendored_runtime, CrateSpec,
};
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
    /// with a controller tauforge-runtime/ and controller.json, and the
    /// companion equivalence/ with the tests), each file only if its
    /// content changed. The crate's own manifest names nothing outside
    /// `dir`; the companion's names the engine and the robot's files by
    /// paths relative to it where they share a directory below the root
    /// (see `emit::krate`). The figures (gain heatmaps, reduced modes) are
    /// `tauforge_sim::crate_figures::write_crate_figures`'s, so that this crate
    /// needs no image library.
    pub fn write_crate(&self, dir: &Path) -> Result<Generated, GenerateError> {
        let g = self.generate()?;
        let canonical = |p: &Path| {
            std::fs::canonicalize(p).map_err(|e| GenerateError::Io {
                path: p.display().to_string(),
                source: e,
            })
        };
        let urdf_abs = canonical(&self.urdf)?;
        let urdf = urdf_abs.display().to_string();
        std::fs::create_dir_all(dir).map_err(|e| GenerateError::Io {
            path: dir.display().to_string(),
            source: e,
        })?;
        let crate_dir = canonical(dir)?;
        let companion = crate_dir.join("equivalence");
        // The engine this generator was built from, and its runtime: the
        // companion's tests compile against them. Where the sources are
        // gone (an installed binary), the literal path lets cargo name it.
        let engine = Path::new(env!("CARGO_MANIFEST_DIR"));
        let engine = std::fs::canonicalize(engine).unwrap_or_else(|_| engine.to_path_buf());
        let runtime = engine.join("../../runtime");
        let runtime = std::fs::canonicalize(&runtime).unwrap_or(runtime);
        let config = match (&g.controller, &self.source) {
            (Some(_), Some(src)) => Some(canonical(src)?),
            (Some(_), None) => {
                return Err(GenerateError::Config {
                    file: self.urdf.display().to_string(),
                    reason: "a crate with a controller must be generated from a TOML config (its test re-designs the controller from it)".into(),
                })
            }
            _ => None,
        };
        let urdf_rel = relative_path(&urdf_abs, &crate_dir);
        let config_rel = config.as_deref().map(|c| relative_path(c, &crate_dir));
        let engine_rel = relative_path(&engine, &companion);
        let runtime_rel = relative_path(&runtime, &companion);
        let spec = CrateSpec {
            package: &g.name,
            robot: &g.model.name,
            urdf: &urdf_rel,
            fixed_base: self.fixed_base,
            couple_mimic: self.couple_mimic,
            lenient: self.lenient,
            scalar: self.scalar,
            frames: &g.frames,
            engine_path: &engine_rel,
            config: config_rel.as_deref(),
            runtime_path: &runtime_rel,
        };
        write_file_if_changed(&dir.join("Cargo.toml"), &cargo_toml(&spec)?)?;
        write_file_if_changed(&dir.join("src/lib.rs"), &lib_rs(&spec)?)?;
        write_file_if_changed(&dir.join("src/dynamics.rs"), &g.source)?;
        write_file_if_changed(&dir.join(".gitignore"), GITIGNORE)?;
        let vendored = dir.join("tauforge-runtime");
        if g.controller.is_some() {
            for (path, text) in vendored_runtime()? {
                write_file_if_changed(&vendored.join(path), &text)?;
            }
        } else if is_generated(&vendored.join("Cargo.toml")) {
            // A copy left by an earlier generation with a controller.
            for (path, _) in vendored_runtime()? {
                remove_file(&vendored.join(path))?;
            }
            remove_empty_dirs(&vendored.join("src/control"), dir);
        }
        // The tests of earlier versions, which lived in the crate itself
        // (with the engine as a dev-dependency): left there, `cargo test`
        // in the crate would try to build them without the engine.
        for old in ["equivalence.rs", "controller.rs", "reduced.rs"] {
            let old = dir.join("tests").join(old);
            if is_generated(&old) {
                remove_file(&old)?;
            }
        }
        remove_empty_dirs(&dir.join("tests"), dir);
        let eq = dir.join("equivalence");
        write_file_if_changed(&eq.join("Cargo.toml"), &equivalence_cargo_toml(&spec)?)?;
        // The engine workspace's lock file: the engine's dependencies at the
        // versions its own build used, so that a shared target directory
        // reuses them (cargo drops the entries the companion does not use).
        if let Ok(lock) = std::fs::read_to_string(engine.join("../../Cargo.lock")) {
            write_file_if_changed(&eq.join("Cargo.lock"), &lock)?;
        }
        let tests: [(&str, Option<String>); 4] = [
            ("equivalence.rs", Some(equivalence_rs(&spec)?)),
            (
                "controller.rs",
                g.controller.as_ref().map(|_| controller_rs(&spec)).transpose()?,
            ),
            (
                "reduced.rs",
                g.controller
                    .as_ref()
                    .filter(|c| !c.reduced.is_empty())
                    .map(|_| reduced_rs(&spec))
                    .transpose()?,
            ),
            ("runtime.rs", g.controller.as_ref().map(|_| runtime_rs())),
        ];
        for (name, text) in tests {
            let path = eq.join("tests").join(name);
            match text {
                Some(text) => write_file_if_changed(&path, &text)?,
                None if is_generated(&path) => remove_file(&path)?,
                None => {}
            }
        }
        if let Some(c) = &g.controller {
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

/// The emitted crate's `.gitignore`: its build outputs and the companion's.
const GITIGNORE: &str = "# @generated by tauforge; do not edit\n/target/\n/equivalence/target/\n";

/// `path` relative to the directory `base` (both absolute, canonical),
/// with `/` separators, when they share a directory below the root (a
/// crate generated inside a checkout names the checkout's files so, and
/// keeps working wherever the checkout is cloned); else `path` as it is.
fn relative_path(path: &Path, base: &Path) -> String {
    use std::path::Component;
    let p: Vec<Component> = path.components().collect();
    let b: Vec<Component> = base.components().collect();
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let below_root = p[..common].iter().any(|c| matches!(c, Component::Normal(_)));
    if !below_root {
        return path.display().to_string();
    }
    let mut parts: Vec<String> = vec!["..".to_string(); b.len() - common];
    parts.extend(p[common..].iter().map(|c| c.as_os_str().to_string_lossy().into_owned()));
    if parts.is_empty() {
        ".".to_string()
    } else {
        parts.join("/")
    }
}

/// True if `path` is a file the generator wrote (its `@generated` header).
fn is_generated(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .map(|t| t.starts_with("// @generated by tauforge") || t.starts_with("# @generated by tauforge"))
        .unwrap_or(false)
}

fn remove_file(path: &Path) -> Result<(), GenerateError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(GenerateError::Io {
            path: path.display().to_string(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Removes `dir` and its parents up to (not including) `stop` while they
/// are empty; a directory that is not empty (or missing) ends it.
fn remove_empty_dirs(dir: &Path, stop: &Path) {
    let mut d = Some(dir);
    while let Some(p) = d {
        if p == stop || std::fs::remove_dir(p).is_err() {
            break;
        }
        d = p.parent();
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
