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
///
/// or, the same, with the builder: every key of the file has a setter of
/// its name ([`Config::contact`], [`Config::pose`], [`Config::controller`],
/// … for the controller tables).
///
/// ```
/// # fn main() -> Result<(), tauforge::config::GenerateError> {
/// use tauforge::{Config, ScalarType};
/// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
/// config.fixed_base(false).couple_mimic(false).scalar(ScalarType::F64).frames(["l_sole", "r_sole"]);
/// assert_eq!(config.frame_ids(&config.load_model()?)?.len(), 2);
/// # Ok(())
/// # }
/// ```
///
/// It is `#[non_exhaustive]`: outside this crate it is made by
/// [`Config::new`] or read by [`Config::from_toml_file`], so that a new key
/// is not a breaking change.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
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

    /// The robot's URDF (`urdf`), replacing the one given to [`Config::new`].
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::Config;
    /// let mut config = Config::new("robots/old.urdf");
    /// config.urdf("../../examples/robots/lower_body16.urdf");
    /// assert!(config.load_model().is_ok());
    /// ```
    pub fn urdf(&mut self, urdf: impl Into<PathBuf>) -> &mut Self {
        self.urdf = urdf.into();
        self
    }

    /// The scalar type of the emitted code (`scalar`; default `f64`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::{Config, ScalarType};
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// config.scalar(ScalarType::F32);
    /// assert_eq!(config.scalar, ScalarType::F32);
    /// ```
    pub fn scalar(&mut self, s: ScalarType) -> &mut Self {
        self.scalar = s;
        self
    }

    /// Attaches the root link to the world instead of a free-flyer base
    /// (`fixed_base`; default `false`).
    ///
    /// # Example
    ///
    /// ```
    /// # fn main() -> Result<(), tauforge::config::GenerateError> {
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// let floating = config.load_model()?.nv;
    /// assert_eq!(config.fixed_base(true).load_model()?.nv, floating - 6);
    /// # Ok(())
    /// # }
    /// ```
    pub fn fixed_base(&mut self, fixed: bool) -> &mut Self {
        self.fixed_base = fixed;
        self
    }

    /// Couples mimic joints to their masters (`couple_mimic`; default
    /// `false`: a mimic joint is a joint of its own).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// assert!(config.couple_mimic(true).load_options().couple_mimic);
    /// ```
    pub fn couple_mimic(&mut self, couple: bool) -> &mut Self {
        self.couple_mimic = couple;
        self
    }

    /// Loads the URDF leniently (`lenient`, [`LoadOptions::lenient`];
    /// default `false`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// assert!(config.lenient(true).load_options().lenient);
    /// ```
    pub fn lenient(&mut self, lenient: bool) -> &mut Self {
        self.lenient = lenient;
        self
    }

    /// The frames that get a `frame_placement_*` function (`frames`),
    /// replacing any given before; none: the default set
    /// ([`Config::frame_ids`]).
    ///
    /// # Example
    ///
    /// ```
    /// # fn main() -> Result<(), tauforge::config::GenerateError> {
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// config.frames(["l_sole", "r_sole", "imu"]);
    /// let model = config.load_model()?;
    /// let imu = model.frame_id("imu").unwrap();
    /// assert_eq!(config.frame_ids(&model)?.last(), Some(&imu));
    /// # Ok(())
    /// # }
    /// ```
    pub fn frames<I, S>(&mut self, frames: I) -> &mut Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        self.frames = frames.into_iter().map(Into::into).collect();
        self
    }

    /// The Cargo package / module name (`name`; default: the robot's name,
    /// sanitised).
    ///
    /// # Example
    ///
    /// ```
    /// # fn main() -> Result<(), tauforge::config::GenerateError> {
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// let model = config.load_model()?;
    /// assert_eq!(config.name("Humanoid-38 f32").package_name(&model), "humanoid_38_f32");
    /// # Ok(())
    /// # }
    /// ```
    pub fn name(&mut self, name: impl Into<String>) -> &mut Self {
        self.name = Some(name.into());
        self
    }

    /// Adds a contact the robot can make (one `[[contacts]]` entry).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ContactSpec;
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// config.contact(ContactSpec::flat("l_sole")).contact(ContactSpec::flat("r_sole"));
    /// assert_eq!(config.contacts.len(), 2);
    /// ```
    pub fn contact(&mut self, contact: ContactSpec) -> &mut Self {
        self.contacts.push(contact);
        self
    }

    /// The contacts the robot can make (every `[[contacts]]` entry),
    /// replacing any given before.
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ContactSpec;
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// config.contacts(["l_sole", "r_sole"].map(ContactSpec::flat));
    /// assert_eq!(config.contacts[1].name, "r_sole");
    /// ```
    pub fn contacts(&mut self, contacts: impl IntoIterator<Item = ContactSpec>) -> &mut Self {
        self.contacts = contacts.into_iter().collect();
        self
    }

    /// Adds a set of contacts held together (one `[[contact_sets]]`
    /// entry): the set `name` of the contacts named `contacts`, the first
    /// the anchor of its poses.
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ContactSpec;
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// config
    ///     .contacts(["l_sole", "r_sole"].map(ContactSpec::flat))
    ///     .contact_set("double", ["l_sole", "r_sole"])
    ///     .contact_set("left", ["l_sole"]);
    /// assert_eq!(config.contact_sets[1].contacts, ["l_sole"]);
    /// ```
    pub fn contact_set<I, S>(&mut self, name: impl Into<String>, contacts: I) -> &mut Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        self.contact_sets.push(ContactSetSpec::new(name, contacts));
        self
    }

    /// The contact sets (every `[[contact_sets]]` entry), replacing any
    /// given before.
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ContactSetSpec;
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// config.contact_sets([ContactSetSpec::new("double", ["l_sole", "r_sole"])]);
    /// assert_eq!(config.contact_sets[0].name, "double");
    /// ```
    pub fn contact_sets(&mut self, sets: impl IntoIterator<Item = ContactSetSpec>) -> &mut Self {
        self.contact_sets = sets.into_iter().collect();
        self
    }

    /// Adds a nominal pose, one entry of the gain table (one `[[poses]]`
    /// entry).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::PoseSpec;
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// config
    ///     .pose(PoseSpec::new("stand", "double"))
    ///     .pose(PoseSpec::new("bent", "double").schedule(0.3).joint("l_knee_pitch", 0.3).joint("r_knee_pitch", 0.3));
    /// assert_eq!(config.poses[1].schedule, 0.3);
    /// ```
    pub fn pose(&mut self, pose: PoseSpec) -> &mut Self {
        self.poses.push(pose);
        self
    }

    /// The nominal poses (every `[[poses]]` entry), replacing any given
    /// before.
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::PoseSpec;
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// config.poses((0..3).map(|i| {
    ///     let a = 0.15 * i as f64;
    ///     PoseSpec::new(format!("squat_{i}"), "double")
    ///         .schedule(2.0 * a)
    ///         .joints([("l_knee_pitch", 2.0 * a), ("r_knee_pitch", 2.0 * a)])
    /// }));
    /// assert_eq!(config.poses.len(), 3);
    /// ```
    pub fn poses(&mut self, poses: impl IntoIterator<Item = PoseSpec>) -> &mut Self {
        self.poses = poses.into_iter().collect();
        self
    }

    /// The whole-body controller (`[controller]`): with it, the module
    /// gets a `controller` designed about every pose; without (the
    /// default), dynamics only.
    ///
    /// # Example
    ///
    /// A double-support LQR on humanoid38 about two poses, resolved against
    /// the robot (what [`Config::generate`] designs from):
    ///
    /// ```
    /// # fn main() -> Result<(), Box<dyn std::error::Error>> {
    /// use tauforge::config::tables::{resolve, ContactSpec, ControllerSpec, PoseSpec};
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// config
    ///     .controller(ControllerSpec::lqr().dt(0.001).q_pos(200.0).q_vel(0.01).r(1.0))
    ///     .contacts(["l_sole", "r_sole"].map(ContactSpec::flat))
    ///     .contact_set("double", ["l_sole", "r_sole"])
    ///     .pose(PoseSpec::new("stand", "double"))
    ///     .pose(PoseSpec::new("bent", "double").schedule(0.3).joints([("l_knee_pitch", 0.3), ("r_knee_pitch", 0.3)]));
    /// let model = config.load_model()?;
    /// let spec = config.controller.as_ref().unwrap();
    /// let resolved = resolve(&model, spec, &config.contacts, &config.contact_sets, &config.poses)?;
    /// assert_eq!(resolved.poses.len(), 2);
    /// assert_eq!(resolved.options.dt, Some(0.001));
    /// # Ok(())
    /// # }
    /// ```
    pub fn controller(&mut self, controller: ControllerSpec) -> &mut Self {
        self.controller = Some(controller);
        self
    }

    /// Adds a reduced-model controller (Yamane 2012) about one of the poses
    /// (one `[[reduced]]` entry; needs a [`Config::controller`]).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ReducedSpec;
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// config.reduced(ReducedSpec::new("k2", "stand", 2)).reduced(ReducedSpec::new("k5", "stand", 5).q1(50.0));
    /// assert_eq!(config.reduced[1].k, 5);
    /// ```
    pub fn reduced(&mut self, reduced: ReducedSpec) -> &mut Self {
        self.reduced.push(reduced);
        self
    }

    /// The output directory of [`Config::compile`] (default: `$OUT_DIR`).
    ///
    /// # Example
    ///
    /// ```no_run
    /// # fn main() -> Result<(), tauforge::config::GenerateError> {
    /// use tauforge::Config;
    /// let path = Config::new("../../examples/robots/humanoid38.urdf").out_dir("target/generated").compile()?;
    /// assert!(path.ends_with("humanoid38.rs"));
    /// # Ok(())
    /// # }
    /// ```
    pub fn out_dir(&mut self, dir: impl Into<PathBuf>) -> &mut Self {
        self.out_dir = Some(dir.into());
        self
    }

    /// The TOML file the config stands for (set by
    /// [`Config::from_toml_file`]): errors name it, [`Config::compile`]
    /// prints a `cargo:rerun-if-changed` for it, and the test of a crate
    /// with a controller re-designs the controller from it.
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::Config;
    /// let mut config = Config::new("../../examples/robots/humanoid38.urdf");
    /// config.source("../../examples/humanoid38.toml");
    /// assert_eq!(config.config_file(), "../../examples/humanoid38.toml");
    /// ```
    pub fn source(&mut self, file: impl Into<PathBuf>) -> &mut Self {
        self.source = Some(file.into());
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every field of [`Config`] has a setter: each is set away from its
    /// default, and the destructuring (no `..`) stops compiling when a
    /// field is added, until the new field gets a setter here too.
    #[test]
    fn every_field_has_a_setter() {
        let mut c = Config::new("a.urdf");
        c.urdf("b.urdf")
            .fixed_base(true)
            .couple_mimic(true)
            .scalar(ScalarType::F32)
            .frames(["f"])
            .lenient(true)
            .name("n")
            .contacts([ContactSpec::flat("c")])
            .contact(ContactSpec::point("d"))
            .contact_sets([ContactSetSpec::new("s", ["c"])])
            .contact_set("t", ["d"])
            .poses([PoseSpec::new("p", "s")])
            .pose(PoseSpec::new("q", "t"))
            .controller(ControllerSpec::lqr())
            .reduced(ReducedSpec::new("r", "p", 1))
            .out_dir("o")
            .source("s.toml");
        let Config {
            urdf,
            fixed_base,
            couple_mimic,
            scalar,
            frames,
            lenient,
            name,
            contacts,
            contact_sets,
            poses,
            controller,
            reduced,
            out_dir,
            source,
        } = c;
        assert_eq!(urdf, Path::new("b.urdf"));
        assert!(fixed_base && couple_mimic && lenient);
        assert_eq!(scalar, ScalarType::F32);
        assert_eq!(frames, ["f"]);
        assert_eq!(name.as_deref(), Some("n"));
        assert_eq!(contacts, [ContactSpec::flat("c"), ContactSpec::point("d")]);
        assert_eq!(
            contact_sets,
            [ContactSetSpec::new("s", ["c"]), ContactSetSpec::new("t", ["d"])]
        );
        assert_eq!(poses, [PoseSpec::new("p", "s"), PoseSpec::new("q", "t")]);
        assert_eq!(controller, Some(ControllerSpec::default()));
        assert_eq!(reduced, [ReducedSpec::new("r", "p", 1)]);
        assert_eq!(out_dir.as_deref(), Some(Path::new("o")));
        assert_eq!(source.as_deref(), Some(Path::new("s.toml")));
    }
}
