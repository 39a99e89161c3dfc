//! The [`Config`] struct: what to generate, as a TOML file, a `build.rs`
//! builder or the CLI's flags (one plain struct, so they cannot drift
//! apart). The controller tables it holds are in [`super::tables`].

use super::error::GenerateError;
use super::tables::{ContactSetSpec, ContactSpec, ControllerSpec, PoseSpec, ReducedSpec};
use crate::emit::ScalarType;
use crate::model::urdf::{load, LoadOptions};
use crate::model::{FrameKind, Model};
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
        LoadOptions::from_flags(self.fixed_base, self.couple_mimic, self.lenient)
    }

    /// Loads the robot.
    pub fn load_model(&self) -> Result<Model, GenerateError> {
        Ok(load(&self.urdf, &self.load_options())?)
    }

    /// The frames that get a `frame_placement_*` function.
    pub fn frame_ids(&self, model: &Model) -> Result<Vec<usize>, GenerateError> {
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

    /// The file errors name: the TOML config, else the URDF.
    pub fn config_file(&self) -> String {
        self.source.as_ref().unwrap_or(&self.urdf).display().to_string()
    }
}
