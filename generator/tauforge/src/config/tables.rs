//! The controller part of a config file: contacts, contact sets, nominal
//! poses and the controller's kind and weights (the `[[contacts]]`,
//! `[[contact_sets]]`, `[[poses]]` and `[controller]` tables of a TOML
//! config; see docs/config.md), and its resolution against
//! a loaded model into frame indices, `q` vectors and design options.
//!
//! Every error names the config file, the table entry and the reason.

use crate::control::costs::MomentumWeights;
use crate::control::design::{DesignOptions, StateCost};
use crate::control::resolved::{ResolvedContact, ResolvedController, ResolvedPose};
use crate::engine::contact::Contact;
use crate::model::{JointKind, Model};
use crate::reduce::design::ResolvedReduced;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use tauforge_linalg::lqr::SampledDesign;

/// Kind of a contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactKind {
    /// A flat 6-D contact (a sole): position and orientation held.
    Flat,
    /// A 3-D point contact: position held (world-aligned rows).
    Point,
}

/// `[[contacts]]`: one contact the robot can make.
///
/// Built with [`ContactSpec::flat`] or [`ContactSpec::point`] outside this
/// crate (it is `#[non_exhaustive]`, so a new key is not a breaking change).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct ContactSpec {
    /// Name used by `[[contact_sets]]`.
    pub name: String,
    /// The frame (link or joint frame of the URDF); default: `name`.
    #[serde(default)]
    pub frame: Option<String>,
    /// `"flat"` (6-D) or `"point"` (3-D).
    pub kind: ContactKind,
    /// Flat contacts: the sole's corner points in the contact frame (m), in
    /// order around the sole, at least three; used for the CoP report.
    /// Empty: no CoP check.
    #[serde(default)]
    pub corners: Vec<[f64; 3]>,
}

impl ContactSpec {
    fn new(name: impl Into<String>, kind: ContactKind) -> Self {
        ContactSpec {
            name: name.into(),
            frame: None,
            kind,
            corners: Vec::new(),
        }
    }

    /// A flat 6-D contact named `name`, on the frame of that name, without
    /// corners (`kind = "flat"`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::{ContactKind, ContactSpec};
    /// let sole = ContactSpec::flat("l_sole");
    /// assert_eq!((sole.name.as_str(), sole.kind, sole.frame), ("l_sole", ContactKind::Flat, None));
    /// ```
    pub fn flat(name: impl Into<String>) -> Self {
        Self::new(name, ContactKind::Flat)
    }

    /// A 3-D point contact named `name`, on the frame of that name
    /// (`kind = "point"`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::{ContactKind, ContactSpec};
    /// assert_eq!(ContactSpec::point("l_sole_fl").kind, ContactKind::Point);
    /// ```
    pub fn point(name: impl Into<String>) -> Self {
        Self::new(name, ContactKind::Point)
    }

    /// The frame of the contact when it differs from its name (`frame`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ContactSpec;
    /// let left = ContactSpec::flat("left").frame("l_sole");
    /// assert_eq!(left.frame.as_deref(), Some("l_sole"));
    /// ```
    pub fn frame(mut self, frame: impl Into<String>) -> Self {
        self.frame = Some(frame.into());
        self
    }

    /// The sole's corners in the contact frame (m), in order around the
    /// sole (`corners`; flat contacts only, at least three).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ContactSpec;
    /// let (x, y) = (0.123485941, 0.04675);
    /// let sole = ContactSpec::flat("l_sole").corners([[x, y, 0.0], [-x, y, 0.0], [-x, -y, 0.0], [x, -y, 0.0]]);
    /// assert_eq!(sole.corners.len(), 4);
    /// ```
    pub fn corners(mut self, corners: impl IntoIterator<Item = [f64; 3]>) -> Self {
        self.corners = corners.into_iter().collect();
        self
    }
}

/// `[[contact_sets]]`: contacts held together (double support, …). Built
/// with [`ContactSetSpec::new`] outside this crate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct ContactSetSpec {
    /// Name of the set; the emitted crate gets a `controller::set::NAME`.
    pub name: String,
    /// Names of `[[contacts]]`; the first is the anchor of the nominal
    /// pose (its frame is put flat at the world origin's height).
    pub contacts: Vec<String>,
}

impl ContactSetSpec {
    /// The set `name` of the `[[contacts]]` named in `contacts`, the first
    /// the anchor.
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ContactSetSpec;
    /// let double = ContactSetSpec::new("double", ["l_sole", "r_sole"]);
    /// assert_eq!(double.contacts, ["l_sole", "r_sole"]);
    /// ```
    pub fn new<I, S>(name: impl Into<String>, contacts: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        ContactSetSpec {
            name: name.into(),
            contacts: contacts.into_iter().map(Into::into).collect(),
        }
    }
}

/// `[[poses]]`: one nominal pose, one entry of the gain table. Built with
/// [`PoseSpec::new`] outside this crate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct PoseSpec {
    /// Name of the pose (reports, `controller.json`).
    pub name: String,
    /// The contact set held at this pose.
    pub set: String,
    /// Value of the scheduling variable at this pose (default 0); the
    /// entries of one set must have distinct values.
    #[serde(default)]
    pub schedule: f64,
    /// Joint angles (rad or m) by joint name; unnamed joints are 0.
    #[serde(default)]
    pub joints: BTreeMap<String, f64>,
}

impl PoseSpec {
    /// The pose `name` holding the contact set `set`, at schedule 0 with
    /// every joint at 0.
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::PoseSpec;
    /// let stand = PoseSpec::new("stand", "double");
    /// assert!(stand.schedule == 0.0 && stand.joints.is_empty());
    /// ```
    pub fn new(name: impl Into<String>, set: impl Into<String>) -> Self {
        PoseSpec {
            name: name.into(),
            set: set.into(),
            schedule: 0.0,
            joints: BTreeMap::new(),
        }
    }

    /// The value of the scheduling variable at this pose (`schedule`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::PoseSpec;
    /// assert_eq!(PoseSpec::new("squat", "double").schedule(0.3).schedule, 0.3);
    /// ```
    pub fn schedule(mut self, schedule: f64) -> Self {
        self.schedule = schedule;
        self
    }

    /// One joint angle (rad or m), added to `joints` (replacing an earlier
    /// value of that joint).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::PoseSpec;
    /// let bent = PoseSpec::new("bent", "double").joint("l_knee_pitch", 0.3).joint("r_knee_pitch", 0.3);
    /// assert_eq!(bent.joints["r_knee_pitch"], 0.3);
    /// ```
    pub fn joint(mut self, name: impl Into<String>, angle: f64) -> Self {
        self.joints.insert(name.into(), angle);
        self
    }

    /// The joint angles by name (`joints`), replacing any given before.
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::PoseSpec;
    /// let a = 0.15;
    /// let squat = PoseSpec::new("squat_0.3", "double")
    ///     .schedule(0.3)
    ///     .joints([("l_hip_pitch", -a), ("l_knee_pitch", 2.0 * a), ("l_ankle_pitch", -a)]);
    /// assert_eq!(squat.joints.len(), 3);
    /// ```
    pub fn joints<I, S>(mut self, joints: I) -> Self
    where
        I: IntoIterator<Item = (S, f64)>,
        S: Into<String>,
    {
        self.joints = joints.into_iter().map(|(n, a)| (n.into(), a)).collect();
        self
    }
}

/// Which controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Joint-space costs `Q = diag(q_pos, q_vel)` (Mason 2014, §II-D).
    #[default]
    Lqr,
    /// Costs on the CoM and the centroidal momentum, eqs. (19)–(27).
    LqrMomentum,
}

/// Continuous LQR checked on the sampled loop, or a discrete LQR.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DesignKind {
    /// CARE, then `ρ(A_d − B_d K) < 1` at `dt` is required.
    #[default]
    Continuous,
    /// DARE on the ZOH-discretized realization at `dt`.
    Discrete,
}

/// `[controller]`: kind and weights. Every field has a default
/// ([`ControllerSpec::default`], an `lqr` with every weight at its
/// default); the setters below set one key each.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct ControllerSpec {
    /// `"lqr"` (default) or `"lqr-momentum"`.
    #[serde(default)]
    pub kind: ControllerKind,
    /// `"continuous"` (default) or `"discrete"`.
    #[serde(default)]
    pub design: DesignKind,
    /// Control period (s); default 0.001.
    #[serde(default)]
    pub dt: Option<f64>,
    /// Finite-difference step of the linearization; default 1e-4.
    #[serde(default)]
    pub epsilon: Option<f64>,
    /// Joint-space weight on every `Δθ` (`lqr`); default 100.
    #[serde(default)]
    pub q_pos: Option<f64>,
    /// Joint-space weight on every `Δθ̇` (`lqr`); default 0.01.
    #[serde(default)]
    pub q_vel: Option<f64>,
    /// Weight on every torque; default 1.
    #[serde(default)]
    pub r: Option<f64>,
    /// Per-joint factor on `r` for that joint's torque (`R = r·diag`),
    /// by joint name; default 1 for every joint.
    #[serde(default)]
    pub r_joints: Option<BTreeMap<String, f64>>,
    /// `lqr-momentum`: diagonal of `Q_com` (on the CoM position, m⁻²).
    #[serde(default)]
    pub q_com: Option<[f64; 3]>,
    /// `lqr-momentum`: diagonal of `Q_G` on `h_G = [linear; angular]`.
    #[serde(default)]
    pub q_momentum: Option<[f64; 6]>,
    /// `lqr-momentum`: regularization `Q_R` on every `Δθ`.
    #[serde(default)]
    pub q_reg_pos: Option<f64>,
    /// `lqr-momentum`: regularization `Q_R` on every `Δθ̇`.
    #[serde(default)]
    pub q_reg_vel: Option<f64>,
    /// Weight on each flat contact's linearized sole moments `(τ_x, τ_y)`
    /// divided by the nominal normal force, i.e. the CoP displacement in m
    /// ([`crate::control::wrench`]); default 0 (no term). Either kind.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_cop: Option<f64>,
    /// Weight on each flat contact's linearized tangential forces
    /// `(f_x, f_y)` divided by the nominal normal force; default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_slide: Option<f64>,
}

impl ControllerSpec {
    /// A joint-space LQR (`kind = "lqr"`) with every weight at its default:
    /// the same as [`ControllerSpec::default`].
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::{ControllerKind, ControllerSpec};
    /// let c = ControllerSpec::lqr().q_pos(200.0).q_vel(0.01);
    /// assert_eq!(c.kind, ControllerKind::Lqr);
    /// ```
    pub fn lqr() -> Self {
        Self::default()
    }

    /// An LQR-momentum controller (`kind = "lqr-momentum"`) with every
    /// weight at its default.
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::{ControllerKind, ControllerSpec};
    /// let c = ControllerSpec::lqr_momentum().q_com([1.0, 1.0, 10.0]);
    /// assert_eq!(c.kind, ControllerKind::LqrMomentum);
    /// ```
    pub fn lqr_momentum() -> Self {
        Self::default().kind(ControllerKind::LqrMomentum)
    }

    /// The controller kind (`kind`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::{ControllerKind, ControllerSpec};
    /// let c = ControllerSpec::default().kind(ControllerKind::LqrMomentum);
    /// assert_eq!(c, ControllerSpec::lqr_momentum());
    /// ```
    pub fn kind(mut self, kind: ControllerKind) -> Self {
        self.kind = kind;
        self
    }

    /// Continuous LQR checked at `dt`, or a discrete LQR (`design`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::{ControllerSpec, DesignKind};
    /// let c = ControllerSpec::lqr().design(DesignKind::Discrete).dt(0.002);
    /// assert_eq!(c.design, DesignKind::Discrete);
    /// ```
    pub fn design(mut self, design: DesignKind) -> Self {
        self.design = design;
        self
    }

    /// The control period in s (`dt`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// assert_eq!(ControllerSpec::lqr().dt(0.001).dt, Some(0.001));
    /// ```
    pub fn dt(mut self, dt: f64) -> Self {
        self.dt = Some(dt);
        self
    }

    /// The finite-difference step of the linearization (`epsilon`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// assert_eq!(ControllerSpec::lqr().epsilon(1e-5).epsilon, Some(1e-5));
    /// ```
    pub fn epsilon(mut self, epsilon: f64) -> Self {
        self.epsilon = Some(epsilon);
        self
    }

    /// The `lqr` weight on every `Δθ` (`q_pos`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// assert_eq!(ControllerSpec::lqr().q_pos(200.0).q_pos, Some(200.0));
    /// ```
    pub fn q_pos(mut self, q_pos: f64) -> Self {
        self.q_pos = Some(q_pos);
        self
    }

    /// The `lqr` weight on every `Δθ̇` (`q_vel`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// assert_eq!(ControllerSpec::lqr().q_vel(0.01).q_vel, Some(0.01));
    /// ```
    pub fn q_vel(mut self, q_vel: f64) -> Self {
        self.q_vel = Some(q_vel);
        self
    }

    /// The weight on every torque (`r`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// assert_eq!(ControllerSpec::lqr().r(1.0).r, Some(1.0));
    /// ```
    pub fn r(mut self, r: f64) -> Self {
        self.r = Some(r);
        self
    }

    /// The `lqr-momentum` diagonal of `Q_com` (`q_com`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// let c = ControllerSpec::lqr_momentum().q_com([1e3, 1e3, 1e4]);
    /// assert_eq!(c.q_com, Some([1e3, 1e3, 1e4]));
    /// ```
    pub fn q_com(mut self, q_com: [f64; 3]) -> Self {
        self.q_com = Some(q_com);
        self
    }

    /// The `lqr-momentum` diagonal of `Q_G` on `[linear; angular]`
    /// momentum (`q_momentum`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// let c = ControllerSpec::lqr_momentum().q_momentum([1.0, 1.0, 1.0, 0.1, 0.1, 0.1]);
    /// assert_eq!(c.q_momentum.map(|q| q[3]), Some(0.1));
    /// ```
    pub fn q_momentum(mut self, q_momentum: [f64; 6]) -> Self {
        self.q_momentum = Some(q_momentum);
        self
    }

    /// The `lqr-momentum` regularization on every `Δθ` (`q_reg_pos`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// assert_eq!(ControllerSpec::lqr_momentum().q_reg_pos(1e-2).q_reg_pos, Some(1e-2));
    /// ```
    pub fn q_reg_pos(mut self, q_reg_pos: f64) -> Self {
        self.q_reg_pos = Some(q_reg_pos);
        self
    }

    /// The `lqr-momentum` regularization on every `Δθ̇` (`q_reg_vel`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// assert_eq!(ControllerSpec::lqr_momentum().q_reg_vel(1e-3).q_reg_vel, Some(1e-3));
    /// ```
    pub fn q_reg_vel(mut self, q_reg_vel: f64) -> Self {
        self.q_reg_vel = Some(q_reg_vel);
        self
    }

    /// The weight on each flat contact's centre-of-pressure displacement
    /// (`q_cop`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// assert_eq!(ControllerSpec::lqr().q_cop(1e4).q_cop, Some(1e4));
    /// ```
    pub fn q_cop(mut self, q_cop: f64) -> Self {
        self.q_cop = Some(q_cop);
        self
    }

    /// The weight on each flat contact's tangential force over its
    /// normal force (`q_slide`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// assert_eq!(ControllerSpec::lqr().q_slide(5e4).q_slide, Some(5e4));
    /// ```
    pub fn q_slide(mut self, q_slide: f64) -> Self {
        self.q_slide = Some(q_slide);
        self
    }

    /// One joint's factor on `r` (`r_joints = { name = factor }`), added to
    /// those given before (replacing an earlier factor of that joint).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// let c = ControllerSpec::lqr().r_joint("l_ankle_roll", 30.0).r_joint("r_ankle_roll", 30.0);
    /// assert_eq!(c.r_joints.map(|m| m.len()), Some(2));
    /// ```
    pub fn r_joint(mut self, name: impl Into<String>, factor: f64) -> Self {
        self.r_joints
            .get_or_insert_with(BTreeMap::new)
            .insert(name.into(), factor);
        self
    }

    /// The per-joint factors on `r` by joint name (`r_joints`), replacing
    /// any given before.
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ControllerSpec;
    /// let c = ControllerSpec::lqr().r_joints([("l_ankle_roll", 30.0), ("r_ankle_roll", 30.0)]);
    /// assert_eq!(c, ControllerSpec::lqr().r_joint("r_ankle_roll", 30.0).r_joint("l_ankle_roll", 30.0));
    /// ```
    pub fn r_joints<I, S>(mut self, factors: I) -> Self
    where
        I: IntoIterator<Item = (S, f64)>,
        S: Into<String>,
    {
        self.r_joints = Some(factors.into_iter().map(|(n, f)| (n.into(), f)).collect());
        self
    }
}

/// `[[reduced]]`: a reduced-model controller (Yamane 2012) about one pose.
/// Built with [`ReducedSpec::new`] outside this crate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct ReducedSpec {
    /// Name; the crate gets `reduced::NAME` (a type with `step`).
    pub name: String,
    /// The `[[poses]]` entry it is designed about (its contact set held).
    pub pose: String,
    /// Reduced DoF k (1 ≤ k ≤ rank Φ₀).
    pub k: usize,
    /// Weight on the reduced positions (default 100, the lecture's).
    #[serde(default)]
    pub q1: Option<f64>,
    /// Weight on the reduced velocities (default 1e-3).
    #[serde(default)]
    pub q2: Option<f64>,
    /// Weight on the reduced inputs (default 1e-2).
    #[serde(default)]
    pub r: Option<f64>,
    /// `[k_p, k_d]` per unit of joint inertia (`[ω², 2ζω]`) of the joint-space
    /// term toward the nominal pose in the torque map's null space; joint j
    /// gets `k_p·I_j`, `k_d·I_j` with I_j = 1/(M⁻¹(q₀))_jj (default `[1e4, 200]`:
    /// ω = 100 rad/s, ζ = 1; `[0, 0]`: none).
    #[serde(default)]
    pub joint_pd: Option<[f64; 2]>,
}

impl ReducedSpec {
    /// The `k`-DoF reduced controller `name` about the pose `pose`, every
    /// weight at its default.
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ReducedSpec;
    /// let k2 = ReducedSpec::new("k2", "stand", 2);
    /// assert_eq!((k2.k, k2.q1), (2, None));
    /// ```
    pub fn new(name: impl Into<String>, pose: impl Into<String>, k: usize) -> Self {
        ReducedSpec {
            name: name.into(),
            pose: pose.into(),
            k,
            q1: None,
            q2: None,
            r: None,
            joint_pd: None,
        }
    }

    /// The weight on the reduced positions (`q1`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ReducedSpec;
    /// assert_eq!(ReducedSpec::new("k2", "stand", 2).q1(50.0).q1, Some(50.0));
    /// ```
    pub fn q1(mut self, q1: f64) -> Self {
        self.q1 = Some(q1);
        self
    }

    /// The weight on the reduced velocities (`q2`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ReducedSpec;
    /// assert_eq!(ReducedSpec::new("k2", "stand", 2).q2(1e-2).q2, Some(1e-2));
    /// ```
    pub fn q2(mut self, q2: f64) -> Self {
        self.q2 = Some(q2);
        self
    }

    /// The weight on the reduced inputs (`r`).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ReducedSpec;
    /// assert_eq!(ReducedSpec::new("k2", "stand", 2).r(1e-3).r, Some(1e-3));
    /// ```
    pub fn r(mut self, r: f64) -> Self {
        self.r = Some(r);
        self
    }

    /// The null-space joint PD `[k_p, k_d]` per unit of joint inertia
    /// (`joint_pd`; `[0, 0]`: none).
    ///
    /// # Example
    ///
    /// ```
    /// use tauforge::config::tables::ReducedSpec;
    /// let k5 = ReducedSpec::new("k5", "stand", 5).joint_pd([0.0, 0.0]);
    /// assert_eq!(k5.joint_pd, Some([0.0, 0.0]));
    /// ```
    pub fn joint_pd(mut self, kp_kd: [f64; 2]) -> Self {
        self.joint_pd = Some(kp_kd);
        self
    }
}

/// Why the controller part of a config is wrong: `element` names the table
/// entry (e.g. `poses[2] "squat_3"`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{element}: {reason}")]
#[non_exhaustive]
pub struct SpecError {
    /// The entry.
    pub element: String,
    /// Why.
    pub reason: String,
}

fn err(element: impl Into<String>, reason: impl Into<String>) -> SpecError {
    SpecError {
        element: element.into(),
        reason: reason.into(),
    }
}

fn positive(element: &str, what: &str, x: Option<f64>, default: f64) -> Result<f64, SpecError> {
    let v = x.unwrap_or(default);
    if !(v > 0.0 && v.is_finite()) {
        return Err(err(element, format!("{what} = {v} must be positive and finite")));
    }
    Ok(v)
}

/// Resolves the controller tables of a config against `model`.
pub fn resolve(
    model: &Model,
    controller: &ControllerSpec,
    contacts: &[ContactSpec],
    sets: &[ContactSetSpec],
    poses: &[PoseSpec],
) -> Result<ResolvedController, SpecError> {
    resolve_with_reduced(model, controller, contacts, sets, poses, &[]).map(|r| r.controller)
}

/// A config's controller tables resolved against a model: the full
/// controller's design inputs and the `[[reduced]]` controllers.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct Resolved {
    /// Contacts, contact sets, poses and design options.
    pub controller: ResolvedController,
    /// The `[[reduced]]` controllers, in config order.
    pub reduced: Vec<ResolvedReduced>,
}

/// [`resolve`] with `[[reduced]]` controllers.
pub fn resolve_with_reduced(
    model: &Model,
    controller: &ControllerSpec,
    contacts: &[ContactSpec],
    sets: &[ContactSetSpec],
    poses: &[PoseSpec],
    reduced: &[ReducedSpec],
) -> Result<Resolved, SpecError> {
    if poses.is_empty() {
        return Err(err("poses", "a [controller] needs at least one [[poses]] entry"));
    }
    if sets.is_empty() {
        return Err(err(
            "contact_sets",
            "a [controller] needs at least one [[contact_sets]] entry",
        ));
    }
    // Table by table, in the order they refer to each other: a set names
    // contacts, a pose a set, a reduced controller a pose.
    let rc = resolve_contacts(model, contacts)?;
    let rs = resolve_sets(&rc, sets)?;
    let rp = resolve_poses(model, &rs, poses)?;
    let options = design_options(model, controller)?;
    let rr = resolve_reduced(controller, &rp, reduced, &options)?;
    Ok(Resolved {
        controller: ResolvedController {
            contacts: rc,
            sets: rs,
            poses: rp,
            options,
        },
        reduced: rr,
    })
}

/// `[[contacts]]`: each frame by name, the corners checked.
fn resolve_contacts(model: &Model, contacts: &[ContactSpec]) -> Result<Vec<ResolvedContact>, SpecError> {
    let mut rc = Vec::new();
    for (i, c) in contacts.iter().enumerate() {
        let el = format!("contacts[{i}] \"{}\"", c.name);
        if rc.iter().any(|r: &ResolvedContact| r.name == c.name) {
            return Err(err(el, "duplicate contact name"));
        }
        let fname = c.frame.as_deref().unwrap_or(&c.name);
        let frame = model
            .frame_id(fname)
            .ok_or_else(|| err(&el, format!("no frame named \"{fname}\" in robot \"{}\"", model.name)))?;
        let contact = match c.kind {
            ContactKind::Flat => Contact::Flat6D { frame },
            ContactKind::Point => Contact::Point3D { frame },
        };
        if c.kind == ContactKind::Point && !c.corners.is_empty() {
            return Err(err(el, "corners are for flat contacts only"));
        }
        if !c.corners.is_empty() && c.corners.len() < 3 {
            return Err(err(
                el,
                format!("a sole needs at least 3 corners, got {}", c.corners.len()),
            ));
        }
        if c.corners.iter().flatten().any(|x| !x.is_finite()) {
            return Err(err(el, "a corner coordinate is not finite"));
        }
        rc.push(ResolvedContact {
            name: c.name.clone(),
            contact,
            corners: c.corners.clone(),
        });
    }
    Ok(rc)
}

/// `[[contact_sets]]`: each set as indices into the resolved contacts.
fn resolve_sets(rc: &[ResolvedContact], sets: &[ContactSetSpec]) -> Result<Vec<(String, Vec<usize>)>, SpecError> {
    let mut rs: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, s) in sets.iter().enumerate() {
        let el = format!("contact_sets[{i}] \"{}\"", s.name);
        if rs.iter().any(|(n, _)| *n == s.name) {
            return Err(err(el, "duplicate set name"));
        }
        if s.contacts.is_empty() {
            return Err(err(el, "a contact set needs at least one contact"));
        }
        let mut idx = Vec::new();
        for n in &s.contacts {
            let k = rc
                .iter()
                .position(|c| c.name == *n)
                .ok_or_else(|| err(&el, format!("no [[contacts]] entry named \"{n}\"")))?;
            if idx.contains(&k) {
                return Err(err(&el, format!("contact \"{n}\" listed twice")));
            }
            idx.push(k);
        }
        rs.push((s.name.clone(), idx));
    }
    if rs.len() > u16::MAX as usize {
        return Err(err("contact_sets", "too many sets"));
    }
    Ok(rs)
}

/// `[[poses]]`: each pose's set by name and its joint angles (dim NQ − 7,
/// the neutral configuration's where not given); the robot needs a
/// free-flyer base.
fn resolve_poses(
    model: &Model,
    rs: &[(String, Vec<usize>)],
    poses: &[PoseSpec],
) -> Result<Vec<ResolvedPose>, SpecError> {
    // Joint name → (q index, kind), over the joints with coordinates.
    let joints: BTreeMap<&str, (usize, JointKind)> = model
        .bodies
        .iter()
        .filter(|b| b.kind != JointKind::FreeFlyer && b.mimic.is_none())
        .map(|b| (b.joint_name.as_str(), (b.idx_q, b.kind)))
        .collect();
    let base_nq = if model.nq >= 7 && model.bodies.first().map(|b| b.kind) == Some(JointKind::FreeFlyer) {
        7
    } else {
        return Err(err(
            "controller",
            format!(
                "robot \"{}\" has no free-flyer base: the controller design needs one (fixed_base = false)",
                model.name
            ),
        ));
    };
    let neutral = model.neutral();
    let mut rp: Vec<ResolvedPose> = Vec::new();
    for (i, p) in poses.iter().enumerate() {
        let el = format!("poses[{i}] \"{}\"", p.name);
        if rp.iter().any(|r| r.name == p.name) {
            return Err(err(el, "duplicate pose name"));
        }
        let set = rs
            .iter()
            .position(|(n, _)| *n == p.set)
            .ok_or_else(|| err(&el, format!("no [[contact_sets]] entry named \"{}\"", p.set)))?;
        if !p.schedule.is_finite() {
            return Err(err(el, format!("schedule = {} is not finite", p.schedule)));
        }
        if let Some(o) = rp.iter().find(|r| r.set == set && r.schedule == p.schedule) {
            return Err(err(
                el,
                format!(
                    "schedule = {} repeats that of pose \"{}\" of the same set; entries of a set need distinct values",
                    p.schedule, o.name
                ),
            ));
        }
        let mut q = neutral.clone();
        for (name, &angle) in &p.joints {
            let &(iq, kind) = joints.get(name.as_str()).ok_or_else(|| {
                err(
                    &el,
                    format!(
                        "joints: \"{name}\" is not a joint of robot \"{}\" with a coordinate of its own",
                        model.name
                    ),
                )
            })?;
            if !angle.is_finite() {
                return Err(err(&el, format!("joints: \"{name}\" = {angle} is not finite")));
            }
            // Continuous joints have one angle coordinate too (docs/conventions.md).
            let _ = kind;
            q[iq] = angle;
        }
        rp.push(ResolvedPose {
            name: p.name.clone(),
            set,
            schedule: p.schedule,
            joints: q[base_nq..].to_vec(),
        });
    }
    Ok(rp)
}

/// The gain method of a `design` key.
fn sampled_design(design: DesignKind) -> SampledDesign {
    match design {
        DesignKind::Continuous => SampledDesign::ContinuousChecked,
        DesignKind::Discrete => SampledDesign::Dare,
    }
}

/// `[controller]`: the design options, every weight checked.
fn design_options(model: &Model, controller: &ControllerSpec) -> Result<DesignOptions, SpecError> {
    let el = "controller";
    let mut options = DesignOptions::default();
    options.r = positive(el, "r", controller.r, options.r)?;
    if let Some(rj) = &controller.r_joints {
        options.r_scale = r_scale(model, rj)?;
    }
    options.cost = state_cost(controller)?;
    options.method = sampled_design(controller.design);
    for (what, w) in [("q_cop", controller.q_cop), ("q_slide", controller.q_slide)] {
        if let Some(w) = w {
            if !(w >= 0.0 && w.is_finite()) {
                return Err(err(el, format!("{what} = {w} must be finite and ≥ 0")));
            }
        }
    }
    options.wrench = crate::control::wrench::WrenchWeights {
        q_cop: controller.q_cop.unwrap_or(0.0),
        q_slide: controller.q_slide.unwrap_or(0.0),
    };
    options.epsilon = positive(el, "epsilon", controller.epsilon, options.epsilon)?;
    options.dt = Some(positive(el, "dt", controller.dt, options.dt.unwrap_or(1e-3))?);
    Ok(options)
}

/// `r_joints`: the factor on `r` of every torque (dim NV − 6), 1 where
/// not given.
fn r_scale(model: &Model, rj: &BTreeMap<String, f64>) -> Result<Vec<f64>, SpecError> {
    let el = "controller";
    let nu = model.nv - 6;
    let mut scale = vec![1.0; nu];
    for (name, &f) in rj {
        let b = model
            .bodies
            .iter()
            .find(|b| b.joint_name == *name && b.kind != JointKind::FreeFlyer && b.mimic.is_none() && b.kind.nv() == 1)
            .ok_or_else(|| {
                err(
                    el,
                    format!("r_joints: \"{name}\" is not a 1-DoF joint of robot \"{}\"", model.name),
                )
            })?;
        if !(f > 0.0 && f.is_finite()) {
            return Err(err(el, format!("r_joints: \"{name}\" = {f} must be finite and > 0")));
        }
        scale[b.idx_v - 6] = f;
    }
    Ok(scale)
}

/// The state cost of the controller's kind, from the weights of that kind
/// (the other kind's weights are an error).
fn state_cost(controller: &ControllerSpec) -> Result<StateCost, SpecError> {
    let el = "controller";
    Ok(match controller.kind {
        ControllerKind::Lqr => {
            if controller.q_com.is_some()
                || controller.q_momentum.is_some()
                || controller.q_reg_pos.is_some()
                || controller.q_reg_vel.is_some()
            {
                return Err(err(
                    el,
                    "q_com, q_momentum, q_reg_pos and q_reg_vel are weights of kind = \"lqr-momentum\"",
                ));
            }
            let StateCost::Joint { q_pos, q_vel } = StateCost::JOINT_DEFAULT else {
                return Err(err(el, "internal: joint default"));
            };
            StateCost::Joint {
                q_pos: positive(el, "q_pos", controller.q_pos, q_pos)?,
                q_vel: positive(el, "q_vel", controller.q_vel, q_vel)?,
            }
        }
        ControllerKind::LqrMomentum => {
            if controller.q_pos.is_some() || controller.q_vel.is_some() {
                return Err(err(el, "q_pos and q_vel are weights of kind = \"lqr\"; lqr-momentum takes q_com, q_momentum, q_reg_pos, q_reg_vel"));
            }
            let d = MomentumWeights::default();
            let w = MomentumWeights {
                q_com: controller.q_com.unwrap_or(d.q_com),
                q_g: controller.q_momentum.unwrap_or(d.q_g),
                reg_base_pos: positive(el, "q_reg_pos", controller.q_reg_pos, d.reg_base_pos)?,
                reg_joint_pos: positive(el, "q_reg_pos", controller.q_reg_pos, d.reg_joint_pos)?,
                reg_base_vel: positive(el, "q_reg_vel", controller.q_reg_vel, d.reg_base_vel)?,
                reg_joint_vel: positive(el, "q_reg_vel", controller.q_reg_vel, d.reg_joint_vel)?,
            };
            if w.q_com
                .iter()
                .chain(w.q_g.iter())
                .any(|x| !(x.is_finite() && *x >= 0.0))
            {
                return Err(err(el, "q_com and q_momentum must be finite and ≥ 0"));
            }
            StateCost::Momentum(w)
        }
    })
}

/// `[[reduced]]`: each controller's pose by name and its options, `dt`,
/// `epsilon` and the gain method those of the full controller.
fn resolve_reduced(
    controller: &ControllerSpec,
    rp: &[ResolvedPose],
    reduced: &[ReducedSpec],
    options: &DesignOptions,
) -> Result<Vec<ResolvedReduced>, SpecError> {
    let mut rr: Vec<ResolvedReduced> = Vec::new();
    for (i, r) in reduced.iter().enumerate() {
        let el = format!("reduced[{i}] \"{}\"", r.name);
        if rr.iter().any(|x| x.name == r.name) {
            return Err(err(el, "duplicate reduced controller name"));
        }
        if r.name.is_empty()
            || !r.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            || r.name.starts_with(|c: char| c.is_ascii_digit())
        {
            return Err(err(
                el,
                "name must be an identifier: ASCII letters, digits and '_', not starting with a digit",
            ));
        }
        let pose = rp
            .iter()
            .position(|p| p.name == r.pose)
            .ok_or_else(|| err(&el, format!("no [[poses]] entry named \"{}\"", r.pose)))?;
        if r.k == 0 {
            return Err(err(el, "k must be at least 1"));
        }
        let d = crate::reduce::ReducedLqrOptions::default();
        let joint_pd = match r.joint_pd {
            None => d.joint_pd,
            Some([kp, kd]) if kp == 0.0 && kd == 0.0 => None,
            Some([kp, kd]) if kp >= 0.0 && kd >= 0.0 && kp.is_finite() && kd.is_finite() => Some((kp, kd)),
            Some(pd) => return Err(err(el, format!("joint_pd = {pd:?} must be finite and ≥ 0"))),
        };
        let options = crate::reduce::ReducedLqrOptions {
            k: r.k,
            q1: positive(&el, "q1", r.q1, d.q1)?,
            q2: positive(&el, "q2", r.q2, d.q2)?,
            r: positive(&el, "r", r.r, d.r)?,
            dt: options.dt,
            method: sampled_design(controller.design),
            joint_pd,
            epsilon: options.epsilon,
            ..d
        };
        rr.push(ResolvedReduced {
            name: r.name.clone(),
            pose,
            options,
        });
    }
    Ok(rr)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::schedule::tests::flat_soles as soles;

    fn humanoid() -> Model {
        crate::control::linearize::tests::humanoid().0
    }

    fn double() -> Vec<ContactSetSpec> {
        vec![ContactSetSpec {
            name: "double".into(),
            contacts: vec!["l_sole".into(), "r_sole".into()],
        }]
    }

    fn pose(name: &str, schedule: f64, joints: &[(&str, f64)]) -> PoseSpec {
        PoseSpec {
            name: name.into(),
            set: "double".into(),
            schedule,
            joints: joints.iter().map(|(n, a)| (n.to_string(), *a)).collect(),
        }
    }

    /// Every key of the spec tables has a setter: each is set away from its
    /// default, and the destructurings (no `..`) stop compiling when a key
    /// is added, until it gets a setter here too.
    #[test]
    fn every_key_has_a_setter() {
        let ContactSpec {
            name,
            frame,
            kind,
            corners,
        } = ContactSpec::point("c").frame("f").corners([[1.0; 3]]);
        assert_eq!(
            (name.as_str(), frame.as_deref(), kind, corners),
            ("c", Some("f"), ContactKind::Point, vec![[1.0; 3]])
        );
        let ContactSetSpec { name, contacts } = ContactSetSpec::new("s", ["c"]);
        assert_eq!((name.as_str(), contacts), ("s", vec!["c".to_string()]));
        let PoseSpec {
            name,
            set,
            schedule,
            joints,
        } = PoseSpec::new("p", "s").schedule(1.0).joint("j", 2.0);
        assert_eq!((name.as_str(), set.as_str(), schedule), ("p", "s", 1.0));
        assert_eq!(joints, [("j".to_string(), 2.0)].into_iter().collect());
        let ControllerSpec {
            kind,
            design,
            dt,
            epsilon,
            q_pos,
            q_vel,
            r,
            r_joints,
            q_com,
            q_momentum,
            q_reg_pos,
            q_reg_vel,
            q_cop,
            q_slide,
        } = ControllerSpec::lqr_momentum()
            .design(DesignKind::Discrete)
            .dt(1.0)
            .epsilon(2.0)
            .q_pos(3.0)
            .q_vel(4.0)
            .r(5.0)
            .r_joint("j", 6.0)
            .q_com([7.0; 3])
            .q_momentum([8.0; 6])
            .q_reg_pos(9.0)
            .q_reg_vel(10.0)
            .q_cop(11.0)
            .q_slide(12.0);
        assert_eq!((kind, design), (ControllerKind::LqrMomentum, DesignKind::Discrete));
        assert_eq!(
            [dt, epsilon, q_pos, q_vel, r, q_reg_pos, q_reg_vel, q_cop, q_slide],
            [1.0, 2.0, 3.0, 4.0, 5.0, 9.0, 10.0, 11.0, 12.0].map(Some)
        );
        assert_eq!(r_joints, Some([("j".to_string(), 6.0)].into_iter().collect()));
        assert_eq!((q_com, q_momentum), (Some([7.0; 3]), Some([8.0; 6])));
        let ReducedSpec {
            name,
            pose,
            k,
            q1,
            q2,
            r,
            joint_pd,
        } = ReducedSpec::new("r", "p", 3)
            .q1(1.0)
            .q2(2.0)
            .r(3.0)
            .joint_pd([4.0, 5.0]);
        assert_eq!((name.as_str(), pose.as_str(), k), ("r", "p", 3));
        assert_eq!(
            (q1, q2, r, joint_pd),
            (Some(1.0), Some(2.0), Some(3.0), Some([4.0, 5.0]))
        );
    }

    #[test]
    fn spec_resolves_humanoid38() {
        let m = humanoid();
        let r = resolve(
            &m,
            &ControllerSpec::default(),
            &soles(),
            &double(),
            &[pose("stand", 0.0, &[])],
        )
        .unwrap();
        assert_eq!(r.sets, vec![("double".to_string(), vec![0, 1])]);
        assert_eq!(r.poses[0].joints.len(), m.nq - 7);
        assert_eq!(r.options, DesignOptions::default());
        let mom = ControllerSpec {
            kind: ControllerKind::LqrMomentum,
            q_com: Some([1.0, 2.0, 3.0]),
            ..Default::default()
        };
        let r = resolve(&m, &mom, &soles(), &double(), &[pose("stand", 0.0, &[])]).unwrap();
        assert!(matches!(r.options.cost, StateCost::Momentum(w) if w.q_com == [1.0, 2.0, 3.0]));
        let bad = ControllerSpec {
            q_pos: Some(1.0),
            ..mom
        };
        assert!(resolve(&m, &bad, &soles(), &double(), &[pose("stand", 0.0, &[])])
            .unwrap_err()
            .reason
            .contains("lqr-momentum"));
        let knee = m.bodies.iter().find(|b| b.joint_name.contains("knee")).unwrap();
        let r = resolve(
            &m,
            &ControllerSpec::default(),
            &soles(),
            &double(),
            &[pose("bent", 1.0, &[(&knee.joint_name, 0.4)])],
        )
        .unwrap();
        assert_eq!(r.poses[0].joints[knee.idx_q - 7], 0.4);
        // r_joints: the factor at the joint's torque index, 1 elsewhere.
        let rj = ControllerSpec {
            r_joints: Some([(knee.joint_name.clone(), 100.0)].into_iter().collect()),
            ..Default::default()
        };
        let r = resolve(&m, &rj, &soles(), &double(), &[pose("stand", 0.0, &[])]).unwrap();
        assert_eq!(r.options.r_scale.len(), m.nv - 6);
        assert_eq!(r.options.r_scale[knee.idx_v - 6], 100.0);
        assert_eq!(r.options.r_scale.iter().filter(|x| **x == 1.0).count(), m.nv - 7);
    }

    #[test]
    fn spec_errors_name_the_entry() {
        let m = humanoid();
        let c = ControllerSpec::default();
        let e = resolve(
            &m,
            &c,
            &soles(),
            &double(),
            &[pose("p", 0.0, &[("no_such_joint", 0.1)])],
        )
        .unwrap_err();
        assert!(
            e.element == "poses[0] \"p\"" && e.reason.contains("no_such_joint"),
            "{e}"
        );
        let e = resolve(&m, &c, &soles(), &double(), &[pose("a", 0.0, &[]), pose("b", 0.0, &[])]).unwrap_err();
        assert!(e.reason.contains("distinct"), "{e}");
        let mut bad = soles();
        bad[1].frame = Some("r_soel".into());
        let e = resolve(&m, &c, &bad, &double(), &[pose("p", 0.0, &[])]).unwrap_err();
        assert!(
            e.element.starts_with("contacts[1]") && e.reason.contains("r_soel"),
            "{e}"
        );
        let sets = vec![ContactSetSpec {
            name: "double".into(),
            contacts: vec!["l_sole".into(), "left".into()],
        }];
        let e = resolve(&m, &c, &soles(), &sets, &[pose("p", 0.0, &[])]).unwrap_err();
        assert!(e.reason.contains("\"left\""), "{e}");
        let e = resolve(
            &m,
            &ControllerSpec {
                r: Some(-1.0),
                ..c.clone()
            },
            &soles(),
            &double(),
            &[pose("p", 0.0, &[])],
        )
        .unwrap_err();
        assert!(e.reason.contains("r = -1"), "{e}");
        let bad_rj = |n: &str, f: f64| ControllerSpec {
            r_joints: Some([(n.to_string(), f)].into_iter().collect()),
            ..Default::default()
        };
        let e = resolve(
            &m,
            &bad_rj("no_such_joint", 2.0),
            &soles(),
            &double(),
            &[pose("p", 0.0, &[])],
        )
        .unwrap_err();
        assert!(
            e.element == "controller" && e.reason.contains("r_joints") && e.reason.contains("no_such_joint"),
            "{e}"
        );
        let knee = m
            .bodies
            .iter()
            .find(|b| b.joint_name.contains("knee"))
            .unwrap()
            .joint_name
            .clone();
        let e = resolve(&m, &bad_rj(&knee, 0.0), &soles(), &double(), &[pose("p", 0.0, &[])]).unwrap_err();
        assert!(e.reason.contains("> 0"), "{e}");
        let e = resolve(&m, &c, &soles(), &double(), &[]).unwrap_err();
        assert!(e.reason.contains("[[poses]]"), "{e}");
        let mut two = soles();
        two[0].corners = vec![[0.0; 3]; 2];
        let e = resolve(&m, &c, &two, &double(), &[pose("p", 0.0, &[])]).unwrap_err();
        assert!(e.reason.contains("3 corners"), "{e}");
        // The contact-wrench weights: default 0, ≥ 0, either kind.
        let ok = resolve(&m, &c, &soles(), &double(), &[pose("p", 0.0, &[])]).unwrap();
        assert!(ok.options.wrench.is_zero());
        let w = ControllerSpec {
            q_cop: Some(1e4),
            q_slide: Some(2.0),
            ..c.clone()
        };
        let ok = resolve(&m, &w, &soles(), &double(), &[pose("p", 0.0, &[])]).unwrap();
        assert_eq!((ok.options.wrench.q_cop, ok.options.wrench.q_slide), (1e4, 2.0));
        let e = resolve(
            &m,
            &ControllerSpec {
                q_slide: Some(-1.0),
                ..c.clone()
            },
            &soles(),
            &double(),
            &[pose("p", 0.0, &[])],
        )
        .unwrap_err();
        assert!(e.reason.contains("q_slide = -1"), "{e}");
    }
}
