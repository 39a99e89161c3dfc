//! The robot model: an immutable kinematic tree built once from a URDF.
//!
//! Pinocchio's Model/Data split: [`Model`] holds everything fixed (tree,
//! placements, inertias, limits, frames), in `f64` exactly as parsed; the
//! engine's [`crate::engine::Data`] holds per-call scratch in the scalar type.
//!
//! Conventions (Pinocchio's, see docs/conventions.md):
//! - bodies are numbered in depth-first order from the root, siblings sorted
//!   by joint name (byte order); a body's parent always has a smaller index;
//! - a floating base is body 0 with a [`JointKind::FreeFlyer`] joint,
//!   q = [x y z qx qy qz qw], v = [v_local; ω_local];
//! - fixed joints are merged into their parent body, inertia lumped;
//! - continuous joints take **one** angle coordinate (Pinocchio uses
//!   (cos θ, sin θ)); this is the one documented deviation.

pub mod error;
pub mod pose;
pub mod urdf;

pub use error::ModelError;

/// A rigid transform in `f64`: `x_parent = rot · x_child + trans`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Row-major rotation matrix, child axes expressed in the parent.
    pub rot: [[f64; 3]; 3],
    /// Origin of the child frame in the parent frame.
    pub trans: [f64; 3],
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Pose = Pose {
        rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        trans: [0.0; 3],
    };
}

/// Spatial inertia of a body about **its own frame origin**, in `f64`.
///
/// Stored as (m, h = m·c, I_o) rather than (m, c, I_c): sums of inertias are
/// then plain additions with no division by the mass, which keeps massless
/// links well defined and keeps the traced code free of divisions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyInertia {
    /// Mass (kg).
    pub mass: f64,
    /// First mass moment m·c (kg·m), c the centre of mass in the body frame.
    pub h: [f64; 3],
    /// Rotational inertia about the body origin, body axes (kg·m²),
    /// row-major and symmetric.
    pub inertia_o: [[f64; 3]; 3],
}

impl BodyInertia {
    /// A body with no mass.
    pub const ZERO: BodyInertia = BodyInertia {
        mass: 0.0,
        h: [0.0; 3],
        inertia_o: [[0.0; 3]; 3],
    };
}

/// What a movable joint does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// 6-DoF floating base (nq 7, nv 6).
    FreeFlyer,
    /// Rotation about a unit axis in the joint frame (nq 1, nv 1).
    /// `continuous` joints are revolute joints without position limits.
    Revolute {
        /// Unit axis (normalised from the URDF's `<axis xyz>`).
        axis: [f64; 3],
        /// True for URDF `continuous` joints.
        continuous: bool,
    },
    /// Translation along a unit axis in the joint frame (nq 1, nv 1).
    Prismatic {
        /// Unit axis.
        axis: [f64; 3],
    },
}

impl JointKind {
    /// Configuration size.
    pub fn nq(&self) -> usize {
        match self {
            JointKind::FreeFlyer => 7,
            _ => 1,
        }
    }
    /// Velocity size.
    pub fn nv(&self) -> usize {
        match self {
            JointKind::FreeFlyer => 6,
            _ => 1,
        }
    }
}

/// Coupling of a mimic joint to its master, when coupling is enabled:
/// q_self = multiplier · q_master + offset, with no DoF of its own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mimic {
    /// Body index of the master joint.
    pub master: usize,
    /// Multiplier.
    pub multiplier: f64,
    /// Offset (rad or m).
    pub offset: f64,
}

/// Position, velocity and effort limits of one joint, from `<limit>`.
/// Absent values are `None` (continuous joints have no position limits).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Limits {
    /// Lower position limit.
    pub lower: Option<f64>,
    /// Upper position limit.
    pub upper: Option<f64>,
    /// Velocity limit.
    pub velocity: Option<f64>,
    /// Effort limit.
    pub effort: Option<f64>,
}

/// One moving body: the joint that moves it and the links lumped into it.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Name of the joint that moves this body (`"root_joint"` for a floating base).
    pub joint_name: String,
    /// Name of the URDF link whose frame is this body's frame.
    pub link_name: String,
    /// Parent body, `None` for a body attached to the world.
    pub parent: Option<usize>,
    /// Joint frame in the parent body frame (at q = 0).
    pub placement: Pose,
    /// The joint.
    pub kind: JointKind,
    /// Lumped inertia (this link plus every link merged by fixed joints),
    /// about this body's origin in its axes.
    pub inertia: BodyInertia,
    /// First index of this joint in q.
    pub idx_q: usize,
    /// First index of this joint in v. For a coupled mimic joint, the
    /// master's index.
    pub idx_v: usize,
    /// Coupling, when mimic coupling is on and this joint mimics another.
    pub mimic: Option<Mimic>,
    /// Limits from the URDF.
    pub limits: Limits,
}

/// A named frame attached to a body (or to the world).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Frame name: the URDF link name, or joint name for joint frames.
    pub name: String,
    /// Body the frame is rigidly attached to; `None` for the world (links
    /// merged into the fixed root of a fixed-base robot).
    pub body: Option<usize>,
    /// Frame placement in the body frame.
    pub placement: Pose,
    /// What the frame marks.
    pub kind: FrameKind,
}

/// The origin of a [`Frame`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// A URDF link frame.
    Link,
    /// A joint frame (movable or fixed joint).
    Joint,
}

/// How the root link is attached to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaseKind {
    /// Free-flyer root joint.
    Floating,
    /// The root link is the world; its inertia is left out, as in Pinocchio.
    Fixed,
}

/// The immutable kinematic tree. Build it with [`urdf::load`] or
/// [`urdf::parse`].
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// `<robot name>`.
    pub name: String,
    /// Base attachment.
    pub base: BaseKind,
    /// Bodies in depth-first order; `bodies[i].parent < Some(i)`.
    pub bodies: Vec<Body>,
    /// Every link frame (merged ones included) and joint frame.
    pub frames: Vec<Frame>,
    /// Configuration size.
    pub nq: usize,
    /// Velocity size.
    pub nv: usize,
    /// Gravity in the world frame, (0, 0, −9.81) by default.
    pub gravity: [f64; 3],
    /// Non-fatal findings from loading (e.g. near-massless subtrees).
    pub warnings: Vec<String>,
}

impl Model {
    /// Number of bodies.
    pub fn nbodies(&self) -> usize {
        self.bodies.len()
    }

    /// Index of the frame with this name.
    pub fn frame_id(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Names of the non-base joints that own coordinates, in order (coupled
    /// mimic joints, which own none, are left out).
    pub fn joint_names(&self) -> Vec<&str> {
        self.bodies
            .iter()
            .filter(|b| b.kind != JointKind::FreeFlyer && b.mimic.is_none())
            .map(|b| b.joint_name.as_str())
            .collect()
    }

    /// The neutral configuration: zero joints, identity base quaternion.
    pub fn neutral(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq];
        for b in &self.bodies {
            if b.kind == JointKind::FreeFlyer {
                q[b.idx_q + 6] = 1.0;
            }
        }
        q
    }

    /// Total mass of the moving bodies.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().fold(0.0, |m, b| m + b.inertia.mass)
    }
}
