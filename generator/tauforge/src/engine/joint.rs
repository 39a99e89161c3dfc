//! Joint models: the transform a joint applies for a given q, and its
//! motion subspace S.
//!
//! Axis-aligned revolute joints (±x, ±y, ±z, exactly) get the closed-form
//! rotation with `cos θ` on the diagonal; other axes use Rodrigues' formula
//! R = 1 + sin θ [a]× + (1 − cos θ) [a]×². Which form a joint uses is a
//! property of the model, never of the scalar value, so the tracer follows
//! the same branch as the numeric engine.

use super::spatial::{quat_to_rot, Motion, Se3, M3, V3};
use tauforge_runtime::Scalar;

/// A joint's type with its constants cast to `T`.
#[derive(Clone, Copy, Debug)]
pub enum JointT<T> {
    /// Free flyer: q = [p; quat(x,y,z,w)], v = [v_local; ω_local], S = 1₆.
    FreeFlyer,
    /// Revolute about a coordinate axis `k` (0, 1, 2), `negative` for −e_k.
    RevoluteAligned {
        /// Axis index.
        k: usize,
        /// True for a −e_k axis.
        negative: bool,
    },
    /// Revolute about an arbitrary unit axis.
    Revolute {
        /// Unit axis.
        axis: V3<T>,
    },
    /// Prismatic along a unit axis.
    Prismatic {
        /// Unit axis.
        axis: V3<T>,
    },
}

impl<T: Scalar> JointT<T> {
    /// Casts a model joint kind.
    pub fn from_kind(kind: &crate::model::JointKind) -> Self {
        use crate::model::JointKind as K;
        match *kind {
            K::FreeFlyer => JointT::FreeFlyer,
            K::Revolute { axis, .. } => {
                for k in 0..3 {
                    let mut e = [0.0; 3];
                    e[k] = 1.0;
                    if axis == e {
                        return JointT::RevoluteAligned { k, negative: false };
                    }
                    e[k] = -1.0;
                    if axis == e {
                        return JointT::RevoluteAligned { k, negative: true };
                    }
                }
                JointT::Revolute {
                    axis: axis.map(T::from_f64),
                }
            }
            K::Prismatic { axis } => JointT::Prismatic {
                axis: axis.map(T::from_f64),
            },
        }
    }

    /// The joint's own transform X_J(q) (joint frame → child body frame
    /// coordinates, i.e. the child expressed in the joint frame).
    #[inline(always)]
    pub fn transform(&self, q: &[T]) -> Se3<T> {
        let z = T::zero();
        let o = T::one();
        match *self {
            JointT::FreeFlyer => Se3 {
                rot: quat_to_rot(q[3], q[4], q[5], q[6]),
                trans: [q[0], q[1], q[2]],
            },
            JointT::RevoluteAligned { k, negative } => {
                let (s0, c) = q[0].sin_cos();
                let s = if negative { -s0 } else { s0 };
                let rot = match k {
                    0 => [[o, z, z], [z, c, -s], [z, s, c]],
                    1 => [[c, z, s], [z, o, z], [-s, z, c]],
                    _ => [[c, -s, z], [s, c, z], [z, z, o]],
                };
                Se3 { rot, trans: [z; 3] }
            }
            JointT::Revolute { axis: a } => {
                let (s, c) = q[0].sin_cos();
                let t = o - c;
                // R = c·1 + s[a]× + (1 − c) a aᵀ (Rodrigues, unit a).
                let rot: M3<T> = [
                    [
                        c + t * a[0] * a[0],
                        t * a[0] * a[1] - s * a[2],
                        t * a[0] * a[2] + s * a[1],
                    ],
                    [
                        t * a[1] * a[0] + s * a[2],
                        c + t * a[1] * a[1],
                        t * a[1] * a[2] - s * a[0],
                    ],
                    [
                        t * a[2] * a[0] - s * a[1],
                        t * a[2] * a[1] + s * a[0],
                        c + t * a[2] * a[2],
                    ],
                ];
                Se3 { rot, trans: [z; 3] }
            }
            JointT::Prismatic { axis: a } => Se3 {
                rot: [[o, z, z], [z, o, z], [z, z, o]],
                trans: [a[0] * q[0], a[1] * q[0], a[2] * q[0]],
            },
        }
    }

    /// Column `c` of the motion subspace S.
    #[inline(always)]
    pub fn s_col(&self, c: usize) -> Motion<T> {
        let z = T::zero();
        let o = T::one();
        let mut m = Motion::zero();
        match *self {
            JointT::FreeFlyer => {
                if c < 3 {
                    m.lin[c] = o;
                } else {
                    m.ang[c - 3] = o;
                }
            }
            JointT::RevoluteAligned { k, negative } => m.ang[k] = if negative { -o } else { o },
            JointT::Revolute { axis } => m.ang = axis,
            JointT::Prismatic { axis } => m.lin = axis,
        }
        let _ = z;
        m
    }

    /// S · qd for a 1-DoF joint (`qd` one value) or the free flyer (6 values).
    #[inline(always)]
    pub fn s_mul(&self, qd: &[T]) -> Motion<T> {
        let z = T::zero();
        match *self {
            JointT::FreeFlyer => Motion {
                lin: [qd[0], qd[1], qd[2]],
                ang: [qd[3], qd[4], qd[5]],
            },
            JointT::RevoluteAligned { k, negative } => {
                let mut ang = [z; 3];
                ang[k] = if negative { -qd[0] } else { qd[0] };
                Motion { lin: [z; 3], ang }
            }
            JointT::Revolute { axis: a } => Motion {
                lin: [z; 3],
                ang: [a[0] * qd[0], a[1] * qd[0], a[2] * qd[0]],
            },
            JointT::Prismatic { axis: a } => Motion {
                lin: [a[0] * qd[0], a[1] * qd[0], a[2] * qd[0]],
                ang: [z; 3],
            },
        }
    }

    /// Sᵀ · f, written into `out` (1 or 6 values).
    #[inline(always)]
    pub fn s_tr_mul(&self, f: &super::spatial::Force<T>, out: &mut [T]) {
        match *self {
            JointT::FreeFlyer => {
                out[..3].copy_from_slice(&f.lin);
                out[3..6].copy_from_slice(&f.ang);
            }
            JointT::RevoluteAligned { k, negative } => out[0] = if negative { -f.ang[k] } else { f.ang[k] },
            JointT::Revolute { axis: a } => out[0] = a[0] * f.ang[0] + a[1] * f.ang[1] + a[2] * f.ang[2],
            JointT::Prismatic { axis: a } => out[0] = a[0] * f.lin[0] + a[1] * f.lin[1] + a[2] * f.lin[2],
        }
    }

    /// Velocity size.
    pub fn nv(&self) -> usize {
        match self {
            JointT::FreeFlyer => 6,
            _ => 1,
        }
    }
}
