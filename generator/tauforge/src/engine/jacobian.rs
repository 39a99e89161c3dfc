//! Frame Jacobians (6×NV): v_frame = J(q)·v.

use super::data::Data;
use super::kinematics::{forward_kinematics, frame_placement};
use super::spatial::{cross, scale3, sub3, Motion};
use crate::model::Model;
use tauforge_runtime::Scalar;

/// The frame in which a Jacobian expresses the frame's velocity
/// (Pinocchio's `ReferenceFrame`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// Spatial velocity of the frame, in the frame's own axes, at its origin.
    Local,
    /// Spatial velocity in world axes, linear part at the world origin.
    World,
    /// Linear velocity of the frame origin and angular velocity, world axes.
    LocalWorldAligned,
}

/// The 6×NV Jacobian of frame `frame` at `q`, row-major, rows
/// [linear; angular], written into `out` (len 6·NV). Runs forward
/// kinematics.
pub fn frame_jacobian<T: Scalar>(
    model: &Model,
    data: &mut Data<T>,
    q: &[T],
    frame: usize,
    rf: ReferenceFrame,
    out: &mut [T],
) {
    forward_kinematics(model, data, q);
    frame_jacobian_after_fk(model, data, frame, rf, out);
}

/// [`frame_jacobian`] from the current `data.o_m_i` (forward kinematics
/// already run).
pub fn frame_jacobian_after_fk<T: Scalar>(
    model: &Model,
    data: &Data<T>,
    frame: usize,
    rf: ReferenceFrame,
    out: &mut [T],
) {
    let nv = model.nv;
    debug_assert_eq!(out.len(), 6 * nv);
    for x in out.iter_mut() {
        *x = T::zero();
    }
    let o_m_f = frame_placement(model, data, frame);
    let mut cursor = model.frames[frame].body;
    while let Some(j) = cursor {
        let joint = data.joints[j];
        let g = data.mimic[j].map(|(m, _)| m);
        for k in 0..joint.nv() {
            // Column in world coordinates at the world origin.
            let sw = data.o_m_i[j].act_motion(&joint.s_col(k));
            let col = match rf {
                ReferenceFrame::World => sw,
                ReferenceFrame::Local => o_m_f.act_inv_motion(&sw),
                ReferenceFrame::LocalWorldAligned => Motion {
                    lin: sub3(&sw.lin, &cross(&o_m_f.trans, &sw.ang)),
                    ang: sw.ang,
                },
            };
            let col = match g {
                Some(g) => Motion {
                    lin: scale3(g, &col.lin),
                    ang: scale3(g, &col.ang),
                },
                None => col,
            };
            let c = data.idx_v[j] + k;
            let vals = col.to_array();
            for (r, val) in vals.iter().enumerate() {
                // Accumulate: a coupled mimic may share its master's column.
                out[r * nv + c] = out[r * nv + c] + *val;
            }
        }
        cursor = data.parents[j];
    }
}
