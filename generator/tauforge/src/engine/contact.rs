//! Contact Jacobians J_c and drift terms J̇_c·v.
//!
//! - A 6-D (flat-foot) contact constrains the frame's whole spatial
//!   velocity, in the frame's LOCAL axes: J_c = J_local, and J̇_c·v is the
//!   frame's spatial acceleration at a = 0 without gravity.
//! - A 3-D (point) contact constrains the world velocity of the frame
//!   origin, in world axes (LOCAL_WORLD_ALIGNED rows 0..3): J̇_c·v is the
//!   point's classical acceleration at a = 0, R·(a_lin + ω × v_lin).
//!
//! Both drifts are the exact time derivative of J_c·v at a = 0.

use super::data::Data;
use super::jacobian::{frame_jacobian_after_fk, ReferenceFrame};
use super::joint::JointT;
use super::spatial::{add3, cross, mul_mv, Motion};
use crate::model::Model;
use tauforge_runtime::Scalar;

/// One contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// A 6-D flat contact at a frame (a sole).
    Flat6D {
        /// Frame index.
        frame: usize,
    },
    /// A 3-D point contact at a frame origin.
    Point3D {
        /// Frame index.
        frame: usize,
    },
}

impl Contact {
    /// Rows this contact contributes.
    pub fn dim(&self) -> usize {
        match self {
            Contact::Flat6D { .. } => 6,
            Contact::Point3D { .. } => 3,
        }
    }
    /// Frame index.
    pub fn frame(&self) -> usize {
        match *self {
            Contact::Flat6D { frame } | Contact::Point3D { frame } => frame,
        }
    }
}

/// Stacked contact Jacobian (dim m×NV row-major, m = Σ dims) and drift
/// (dim m), at (q, v).
pub fn contact_jacobian<T: Scalar>(
    model: &Model,
    data: &mut Data<T>,
    q: &[T],
    v: &[T],
    contacts: &[Contact],
    jc: &mut Vec<T>,
    drift: &mut Vec<T>,
) {
    let nv = model.nv;
    // Velocities and accelerations at a = 0, without gravity.
    let nb = data.nbodies();
    for i in 0..nb {
        let qj = data.joint_q(i, q);
        let li = data.joint_placement(i, &qj);
        data.li_m_i[i] = li;
        let vj = data.joints[i].s_mul(&data.joint_v(i, v));
        let (oi, vi, ai) = match data.parents[i] {
            Some(p) => {
                let vi = li.act_inv_motion(&data.v[p]).add(&vj);
                let ai = li.act_inv_motion(&data.a[p]).add(&vi.cross_motion(&vj));
                (data.o_m_i[p].compose(&li), vi, ai)
            }
            None => (li, vj, Motion::zero()),
        };
        data.o_m_i[i] = oi;
        data.v[i] = vi;
        data.a[i] = ai;
    }
    let _ = JointT::<T>::FreeFlyer;
    let m: usize = contacts.iter().map(|c| c.dim()).sum();
    jc.clear();
    jc.resize(m * nv, T::zero());
    drift.clear();
    let mut buf = vec![T::zero(); 6 * nv];
    let mut row = 0;
    for c in contacts {
        let f = c.frame();
        let fr = &model.frames[f];
        let b_m_f = data.frame_placements[f];
        // Frame velocity/acceleration in the frame's local axes.
        let (vf, af) = match fr.body {
            Some(b) => (b_m_f.act_inv_motion(&data.v[b]), b_m_f.act_inv_motion(&data.a[b])),
            None => (Motion::zero(), Motion::zero()),
        };
        match *c {
            Contact::Flat6D { .. } => {
                frame_jacobian_after_fk(model, data, f, ReferenceFrame::Local, &mut buf);
                jc[row * nv..(row + 6) * nv].copy_from_slice(&buf);
                drift.extend_from_slice(&af.to_array());
                row += 6;
            }
            Contact::Point3D { .. } => {
                frame_jacobian_after_fk(model, data, f, ReferenceFrame::LocalWorldAligned, &mut buf);
                jc[row * nv..(row + 3) * nv].copy_from_slice(&buf[..3 * nv]);
                let o_m_f = super::kinematics::frame_placement(model, data, f);
                let classical = add3(&af.lin, &cross(&vf.ang, &vf.lin));
                drift.extend_from_slice(&mul_mv(&o_m_f.rot, &classical));
                row += 3;
            }
        }
    }
}
