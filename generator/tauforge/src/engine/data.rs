//! The per-model workspace (Pinocchio's `Data`): model constants cast to the
//! scalar type once, plus preallocated scratch so repeated calls allocate
//! nothing.

use super::joint::JointT;
use super::spatial::{ComInertia, Force, Inertia, Motion, Se3, V3};
use crate::model::{Model, Pose};
use tauforge_runtime::Scalar;

/// Workspace for one [`Model`] in scalar type `T`.
///
/// [`Data::new`] is **the** cast point: every `f64` model constant becomes
/// a `T` here, through [`Scalar::from_f64`], and nowhere else. The numeric
/// engine and the tracer share it.
#[derive(Clone, Debug)]
pub struct Data<T> {
    /// Joint models (kind, axis) per body; read by the identification
    /// regressor.
    pub joints: Vec<JointT<T>>,
    /// Joint placements in the parent body (constant).
    pub(crate) placements: Vec<Se3<T>>,
    /// True where the placement rotation is exactly the identity, so the
    /// product with it is skipped (a model constant, not a value test).
    pub(crate) placement_rot_identity: Vec<bool>,
    pub(crate) inertias: Vec<Inertia<T>>,
    /// The same inertias in centre-of-mass form (RNEA body forces).
    pub(crate) com_inertias: Vec<ComInertia<T>>,
    /// Frame placements in their body (constant).
    pub frame_placements: Vec<Se3<T>>,
    pub(crate) gravity: V3<T>,
    /// (multiplier, offset) of coupled mimic joints.
    pub mimic: Vec<Option<(T, T)>>,
    /// Parent body of each body (`None` at the root).
    pub parents: Vec<Option<usize>>,
    pub(crate) idx_q: Vec<usize>,
    /// First velocity index of each body's joint.
    pub idx_v: Vec<usize>,
    /// True when some joint is a coupled mimic: joint outputs then
    /// accumulate instead of being assigned.
    pub(crate) any_mimic: bool,
    /// A zero vector (dim NV) for calls that fix v or a to zero.
    pub(crate) zero_nv: Vec<T>,

    /// Body placements in their parent body, `li_m_i`.
    pub li_m_i: Vec<Se3<T>>,
    /// Body placements in the world, `o_m_i`.
    pub o_m_i: Vec<Se3<T>>,
    /// Frame placements in the world, `o_m_f`.
    pub o_m_f: Vec<Se3<T>>,
    /// Body spatial velocities, local.
    pub v: Vec<Motion<T>>,
    /// Body spatial accelerations, local (gravity included in RNEA).
    pub a: Vec<Motion<T>>,
    /// Body forces, local.
    pub f: Vec<Force<T>>,
    /// Composite inertias (CRBA: local; centroidal: world).
    pub ycrb: Vec<Inertia<T>>,
    /// Joint torques (dim NV).
    pub tau: Vec<T>,
    /// Mass matrix, row-major (dim NV×NV).
    pub mass_matrix: Vec<T>,
    /// Centroidal momentum matrix, row-major (dim 6×NV).
    pub ag: Vec<T>,
    /// Centre of mass, world.
    pub com: V3<T>,
    /// Total mass.
    pub mass: T,
}

fn is_identity(p: &Pose) -> bool {
    p.rot == Pose::IDENTITY.rot
}

impl<T: Scalar> Data<T> {
    /// Replaces body `b`'s inertia in both forms the algorithms read: the
    /// spatial one (CRBA, CoM, A_G) and the centre-of-mass one (RNEA).
    /// For identification, which perturbs the parameters φ; `inertia` must
    /// have a positive mass or `h = 0` for the RNEA form to be exact.
    pub fn set_inertia(&mut self, b: usize, inertia: &crate::model::BodyInertia) {
        if let (Some(s), Some(c)) = (self.inertias.get_mut(b), self.com_inertias.get_mut(b)) {
            *s = Inertia::from_body(inertia);
            *c = ComInertia::from_body(inertia);
        }
    }

    /// Builds the workspace, casting every model constant to `T`.
    pub fn new(model: &Model) -> Self {
        let nb = model.bodies.len();
        let nv = model.nv;
        let mimic = model
            .bodies
            .iter()
            .map(|b| b.mimic.map(|m| (T::from_f64(m.multiplier), T::from_f64(m.offset))))
            .collect();
        Data {
            joints: model.bodies.iter().map(|b| JointT::from_kind(&b.kind)).collect(),
            placements: model.bodies.iter().map(|b| Se3::from_pose(&b.placement)).collect(),
            placement_rot_identity: model.bodies.iter().map(|b| is_identity(&b.placement)).collect(),
            inertias: model.bodies.iter().map(|b| Inertia::from_body(&b.inertia)).collect(),
            com_inertias: model.bodies.iter().map(|b| ComInertia::from_body(&b.inertia)).collect(),
            frame_placements: model.frames.iter().map(|f| Se3::from_pose(&f.placement)).collect(),
            gravity: model.gravity.map(T::from_f64),
            mimic,
            parents: model.bodies.iter().map(|b| b.parent).collect(),
            idx_q: model.bodies.iter().map(|b| b.idx_q).collect(),
            idx_v: model.bodies.iter().map(|b| b.idx_v).collect(),
            any_mimic: model.bodies.iter().any(|b| b.mimic.is_some()),
            zero_nv: vec![T::zero(); nv],
            li_m_i: vec![Se3::identity(); nb],
            o_m_i: vec![Se3::identity(); nb],
            o_m_f: vec![Se3::identity(); model.frames.len()],
            v: vec![Motion::zero(); nb],
            a: vec![Motion::zero(); nb],
            f: vec![Force::zero(); nb],
            ycrb: vec![Inertia::zero(); nb],
            tau: vec![T::zero(); nv],
            mass_matrix: vec![T::zero(); nv * nv],
            ag: vec![T::zero(); 6 * nv],
            com: [T::zero(); 3],
            mass: T::zero(),
        }
    }

    /// Number of bodies.
    pub fn nbodies(&self) -> usize {
        self.joints.len()
    }

    /// The joint configuration of body `i` (1 value, or 7 for a free flyer),
    /// applying mimic coupling.
    #[inline(always)]
    pub(crate) fn joint_q(&self, i: usize, q: &[T]) -> [T; 7] {
        let mut out = [T::zero(); 7];
        let n = if matches!(self.joints[i], JointT::FreeFlyer) {
            7
        } else {
            1
        };
        let iq = self.idx_q[i];
        out[..n].copy_from_slice(&q[iq..iq + n]);
        if let Some((m, o)) = self.mimic[i] {
            out[0] = m * out[0] + o;
        }
        out
    }

    /// The joint velocity (or acceleration) of body `i` (1 or 6 values),
    /// applying mimic coupling.
    #[inline(always)]
    pub(crate) fn joint_v(&self, i: usize, v: &[T]) -> [T; 6] {
        let mut out = [T::zero(); 6];
        let n = self.joints[i].nv();
        let iv = self.idx_v[i];
        out[..n].copy_from_slice(&v[iv..iv + n]);
        if let Some((m, _)) = self.mimic[i] {
            out[0] = m * out[0];
        }
        out
    }

    /// `li_m_i` of body `i` at joint configuration `qj`.
    #[inline(always)]
    pub(crate) fn joint_placement(&self, i: usize, qj: &[T]) -> Se3<T> {
        let xj = self.joints[i].transform(qj);
        let pl = &self.placements[i];
        if self.placement_rot_identity[i] {
            Se3 {
                rot: xj.rot,
                trans: super::spatial::add3(&pl.trans, &xj.trans),
            }
        } else {
            pl.compose(&xj)
        }
    }
}
