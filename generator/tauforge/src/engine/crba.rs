//! Composite rigid-body algorithm: the joint-space mass matrix M(q)
//! (Featherstone 2008, Table 6.2, local frames).

use super::data::Data;
use super::spatial::Force;
use crate::model::Model;
use tauforge_runtime::Scalar;

/// M(q), row-major (dim NV×NV), symmetric, into `data.mass_matrix`.
///
/// Each entry M[j][i] (j an ancestor of i, or i itself) is Sⱼᵀ·(ⁱXⱼ* ·
/// I^c_i · S_i), computed once and mirrored to M[i][j].
pub fn crba<'d, T: Scalar>(model: &Model, data: &'d mut Data<T>, q: &[T]) -> &'d [T] {
    debug_assert_eq!(q.len(), model.nq);
    let nb = data.nbodies();
    let nv = model.nv;
    for i in 0..nb {
        let qj = data.joint_q(i, q);
        data.li_m_i[i] = data.joint_placement(i, &qj);
        data.ycrb[i] = data.inertias[i];
    }
    for x in data.mass_matrix.iter_mut() {
        *x = T::zero();
    }
    let accumulate = data.any_mimic;
    for i in (0..nb).rev() {
        let ji = data.joints[i];
        let gi = data.mimic[i].map(|(m, _)| m);
        let ni = ji.nv();
        // F = I^c_i · S_i, one force per column of S_i.
        let mut fcols = [Force::zero(); 6];
        for (c, fc) in fcols.iter_mut().enumerate().take(ni) {
            let f = data.ycrb[i].mul_motion(&ji.s_col(c));
            *fc = f;
        }
        // Walk up from i to the root, writing S_jᵀ F into row block j.
        let mut j = i;
        loop {
            let jj = data.joints[j];
            let gj = data.mimic[j].map(|(m, _)| m);
            let nj = jj.nv();
            for (c, fc) in fcols.iter().enumerate().take(ni) {
                let mut out = [T::zero(); 6];
                jj.s_tr_mul(fc, &mut out);
                let col = data.idx_v[i] + c;
                for (r, &val) in out.iter().enumerate().take(nj) {
                    // Within a joint's own block, compute the upper triangle
                    // only and mirror it, so M is exactly symmetric.
                    if j == i && r > c {
                        continue;
                    }
                    let row = data.idx_v[j] + r;
                    let mut val = val;
                    if let Some(g) = gi {
                        val = g * val;
                    }
                    if let Some(g) = gj {
                        val = g * val;
                    }
                    if accumulate {
                        data.mass_matrix[row * nv + col] = data.mass_matrix[row * nv + col] + val;
                        if !(j == i && r == c) {
                            data.mass_matrix[col * nv + row] = data.mass_matrix[col * nv + row] + val;
                        }
                    } else {
                        data.mass_matrix[row * nv + col] = val;
                        data.mass_matrix[col * nv + row] = val;
                    }
                }
            }
            match data.parents[j] {
                Some(p) => {
                    for fc in fcols.iter_mut().take(ni) {
                        *fc = data.li_m_i[j].act_force(fc);
                    }
                    j = p;
                }
                None => break,
            }
        }
        if let Some(p) = data.parents[i] {
            let yi = data.ycrb[i].act(&data.li_m_i[i]);
            data.ycrb[p] = data.ycrb[p].add(&yi);
        }
    }
    &data.mass_matrix
}
