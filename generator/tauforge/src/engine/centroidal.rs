//! The centroidal momentum matrix A_G (Orin, Goswami & Lee 2013): h_G =
//! A_G(q)·v, the robot's linear momentum and angular momentum about its
//! centre of mass, in world axes.

use super::data::Data;
use super::kinematics::forward_kinematics;
use super::spatial::{add3, cross, mul_mv, scale3, sub3, Force};
use crate::model::Model;
use tauforge_runtime::Scalar;

/// A_G at `q`, row-major (dim 6×NV, rows [linear; angular about the CoM]),
/// into `data.ag`; also sets `data.com` and `data.mass`.
///
/// Column k is the momentum, about the world origin, of the composite body
/// moved by DoF k at unit rate: I^c_i(world)·S_k(world); its moment is then
/// shifted to the CoM, n_G = n_O − c × f.
pub fn centroidal_momentum_matrix<'d, T: Scalar>(model: &Model, data: &'d mut Data<T>, q: &[T]) -> &'d [T] {
    forward_kinematics(model, data, q);
    let nb = data.nbodies();
    let nv = model.nv;
    for i in 0..nb {
        data.ycrb[i] = data.inertias[i].act(&data.o_m_i[i]);
    }
    // World-frame composites: children into parents, no transform needed.
    for i in (0..nb).rev() {
        if let Some(p) = data.parents[i] {
            let yi = data.ycrb[i];
            data.ycrb[p] = data.ycrb[p].add(&yi);
        }
    }
    // Total mass and CoM from the root composites.
    let mut m = T::zero();
    let mut h = [T::zero(); 3];
    for i in 0..nb {
        if data.parents[i].is_none() {
            m = m + data.ycrb[i].m;
            h = add3(&h, &data.ycrb[i].h);
        }
    }
    data.mass = m;
    data.com = [h[0] / m, h[1] / m, h[2] / m];
    let c = data.com;
    for x in data.ag.iter_mut() {
        *x = T::zero();
    }
    for i in 0..nb {
        let joint = data.joints[i];
        let g = data.mimic[i].map(|(mult, _)| mult);
        for k in 0..joint.nv() {
            let s = data.o_m_i[i].act_motion(&joint.s_col(k));
            let f: Force<T> = data.ycrb[i].mul_motion(&s);
            let ng = sub3(&f.ang, &cross(&c, &f.lin));
            let (lin, ang) = match g {
                Some(g) => (scale3(g, &f.lin), scale3(g, &ng)),
                None => (f.lin, ng),
            };
            let col = data.idx_v[i] + k;
            for r in 0..3 {
                if data.any_mimic {
                    data.ag[r * nv + col] = data.ag[r * nv + col] + lin[r];
                    data.ag[(r + 3) * nv + col] = data.ag[(r + 3) * nv + col] + ang[r];
                } else {
                    data.ag[r * nv + col] = lin[r];
                    data.ag[(r + 3) * nv + col] = ang[r];
                }
            }
        }
    }
    let _ = mul_mv::<T>;
    &data.ag
}
