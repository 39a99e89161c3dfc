//! Recursive Newton–Euler inverse dynamics (Featherstone 2008, Table 5.1,
//! in Pinocchio's local-frame form), and the quantities derived from it:
//! nonlinear effects C(q,v)·v + g(q) and generalized gravity g(q).

use super::data::Data;
use super::spatial::{Force, Motion};
use crate::model::Model;
use tauforge_runtime::Scalar;

/// τ = M(q)·a + C(q,v)·v + g(q) − Σ J_iᵀ f_ext,i.
///
/// `q` (dim NQ), `v` and `a` (dim NV). `fext`, when given, holds one
/// spatial force per body, expressed in that body's local frame (as in
/// Pinocchio). Returns `data.tau` (dim NV). For a floating base, τ[0..6] is
/// the base wrench [force; moment] in the base frame about its origin.
pub fn rnea<'d, T: Scalar>(model: &Model, data: &'d mut Data<T>, q: &[T], v: &[T], a: &[T]) -> &'d [T] {
    rnea_impl(model, data, q, v, a, None)
}

/// [`rnea`] with external forces, one per body in its local frame.
pub fn rnea_with_fext<'d, T: Scalar>(
    model: &Model,
    data: &'d mut Data<T>,
    q: &[T],
    v: &[T],
    a: &[T],
    fext: &[Force<T>],
) -> &'d [T] {
    rnea_impl(model, data, q, v, a, Some(fext))
}

/// C(q,v)·v + g(q): RNEA with a = 0.
pub fn nonlinear_effects<'d, T: Scalar>(model: &Model, data: &'d mut Data<T>, q: &[T], v: &[T]) -> &'d [T] {
    let zero = core::mem::take(&mut data.zero_nv);
    rnea_impl(model, data, q, v, &zero, None);
    data.zero_nv = zero;
    &data.tau
}

/// g(q): RNEA with v = a = 0.
pub fn generalized_gravity<'d, T: Scalar>(model: &Model, data: &'d mut Data<T>, q: &[T]) -> &'d [T] {
    let zero = core::mem::take(&mut data.zero_nv);
    rnea_impl(model, data, q, &zero, &zero, None);
    data.zero_nv = zero;
    &data.tau
}

fn rnea_impl<'d, T: Scalar>(
    model: &Model,
    data: &'d mut Data<T>,
    q: &[T],
    v: &[T],
    a: &[T],
    fext: Option<&[Force<T>]>,
) -> &'d [T] {
    debug_assert_eq!(q.len(), model.nq);
    debug_assert_eq!(v.len(), model.nv);
    debug_assert_eq!(a.len(), model.nv);
    let nb = data.nbodies();
    // The world's acceleration is −g: gravity enters as a fictitious upward
    // acceleration of the base (Featherstone's trick, as Pinocchio does).
    let a_world = Motion {
        lin: [-data.gravity[0], -data.gravity[1], -data.gravity[2]],
        ang: [T::zero(); 3],
    };
    for t in data.tau.iter_mut() {
        *t = T::zero();
    }
    // Forward pass: velocities, accelerations, body forces.
    for i in 0..nb {
        let qj = data.joint_q(i, q);
        let li = data.joint_placement(i, &qj);
        data.li_m_i[i] = li;
        let joint = data.joints[i];
        let vj = joint.s_mul(&data.joint_v(i, v));
        let aj = joint.s_mul(&data.joint_v(i, a));
        let (vi, ai) = match data.parents[i] {
            Some(p) => {
                let vi = li.act_inv_motion(&data.v[p]).add(&vj);
                // a_i = X a_p + S a_J + v_i × v_J   (S constant: c_J = 0).
                let ai = li.act_inv_motion(&data.a[p]).add(&aj).add(&vi.cross_motion(&vj));
                (vi, ai)
            }
            None => {
                // v_i = v_J, so v_i × v_J is exactly zero and is dropped.
                (vj, li.act_inv_motion(&a_world).add(&aj))
            }
        };
        data.v[i] = vi;
        data.a[i] = ai;
        // f_i = I_i a_i + v_i ×* I_i v_i, in centre-of-mass form.
        let mut fi = data.com_inertias[i].body_force(&vi, &ai);
        if let Some(fx) = fext {
            fi = fi.sub(&fx[i]);
        }
        data.f[i] = fi;
    }
    // Backward pass: project onto the joints, accumulate into parents.
    for i in (0..nb).rev() {
        let joint = data.joints[i];
        let fi = data.f[i];
        let iv = data.idx_v[i];
        let mut out = [T::zero(); 6];
        joint.s_tr_mul(&fi, &mut out);
        match data.mimic[i] {
            None if !data.any_mimic => data.tau[iv..iv + joint.nv()].copy_from_slice(&out[..joint.nv()]),
            None => {
                for k in 0..joint.nv() {
                    data.tau[iv + k] = data.tau[iv + k] + out[k];
                }
            }
            // A coupled mimic joint adds its share to the master's torque.
            Some((m, _)) => data.tau[iv] = data.tau[iv] + m * out[0],
        }
        if let Some(p) = data.parents[i] {
            let fp = data.li_m_i[i].act_force(&fi);
            data.f[p] = data.f[p].add(&fp);
        }
    }
    &data.tau
}
