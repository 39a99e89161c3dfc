//! Forward kinematics: every body and frame placement in the world.

use super::data::Data;
use super::spatial::Se3;
use crate::model::Model;
use tauforge_runtime::Scalar;

/// Computes `li_m_i` and `o_m_i` for every body at configuration `q`
/// (dim NQ).
pub fn forward_kinematics<T: Scalar>(model: &Model, data: &mut Data<T>, q: &[T]) {
    debug_assert_eq!(q.len(), model.nq);
    for i in 0..data.nbodies() {
        let qj = data.joint_q(i, q);
        let li = data.joint_placement(i, &qj);
        data.li_m_i[i] = li;
        data.o_m_i[i] = match data.parents[i] {
            Some(p) => data.o_m_i[p].compose(&li),
            None => li,
        };
    }
}

/// Computes `o_m_f` for every frame from the current `o_m_i` (call
/// [`forward_kinematics`] first).
pub fn update_frame_placements<T: Scalar>(model: &Model, data: &mut Data<T>) {
    for (k, f) in model.frames.iter().enumerate() {
        data.o_m_f[k] = match f.body {
            Some(b) => data.o_m_i[b].compose(&data.frame_placements[k]),
            None => data.frame_placements[k],
        };
    }
}

/// World placement of one frame (call [`forward_kinematics`] first).
pub fn frame_placement<T: Scalar>(model: &Model, data: &Data<T>, frame: usize) -> Se3<T> {
    match model.frames[frame].body {
        Some(b) => data.o_m_i[b].compose(&data.frame_placements[frame]),
        None => data.frame_placements[frame],
    }
}

/// Forward kinematics followed by every frame placement.
pub fn frames_forward_kinematics<T: Scalar>(model: &Model, data: &mut Data<T>, q: &[T]) {
    forward_kinematics(model, data, q);
    update_frame_placements(model, data);
}
