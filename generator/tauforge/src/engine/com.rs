//! Centre of mass and total mass.

use super::data::Data;
use super::kinematics::forward_kinematics;
use super::spatial::{add3, mul_mv, scale3, V3};
use crate::model::Model;
use tauforge_runtime::Scalar;

/// World centre of mass at `q`, into `data.com` (and `data.mass`).
///
/// c = Σ (R_i h_i + m_i p_i) / Σ m_i, with h_i = m_i c_i the body's first
/// mass moment. For a fixed base the root link is the world and is left
/// out, as in Pinocchio.
pub fn center_of_mass<T: Scalar>(model: &Model, data: &mut Data<T>, q: &[T]) -> V3<T> {
    forward_kinematics(model, data, q);
    let mut m = T::zero();
    let mut mc = [T::zero(); 3];
    for i in 0..data.nbodies() {
        let x = &data.o_m_i[i];
        let y = &data.inertias[i];
        let hi = add3(&mul_mv(&x.rot, &y.h), &scale3(y.m, &x.trans));
        mc = add3(&mc, &hi);
        m = m + y.m;
    }
    data.mass = m;
    data.com = [mc[0] / m, mc[1] / m, mc[2] / m];
    data.com
}

/// Total mass of the moving bodies.
pub fn total_mass<T: Scalar>(data: &Data<T>) -> T {
    let mut m = T::zero();
    for y in &data.inertias {
        m = m + y.m;
    }
    m
}
