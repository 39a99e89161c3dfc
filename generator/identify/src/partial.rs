//! Partial force measurement (Mistry et al. 2009, generalizing Ayusawa et
//! al. 2009), the lecture's "Partial Force Measurement" slide:
//!
//!   F̄ = H̄_aᵀ (τ̄_a; f̄_ca) + H̄_uᵀ (τ̄_u; f̄_cu),
//!   N̄_u: null-space basis of H̄_uᵀ (N̄_u H̄_uᵀ = 0),
//!   F̄_N = N̄_u F̄ = N̄_u H̄_aᵀ (τ̄_a; f̄_ca),
//!   N̄_u Ā φ = F̄_N  — only measurable forces.
//!
//! Per sample, `H_aᵀ` and `H_uᵀ` are columns of `[Sᵀ  J_cᵀ]`: a joint
//! torque's column is a unit vector, a contact wrench's column is its block
//! of `J_cᵀ` (the engine's contact Jacobian, LOCAL rows for flat contacts,
//! so measured sole wrenches are in the sole frame about its origin, as a
//! foot force sensor reports them once moved to the sole).
//!
//! When only joint torques are unmeasured, `N_u` is the exact selection of
//! the other rows (the base rows and the measured joints); otherwise it is
//! the left null space of `H_uᵀ` from the Jacobi SVD. The base-only case of
//! Ayusawa et al. (no torques, contact wrenches measured) keeps the six
//! floating-base rows.

use super::regressor::{regressor, ParamLayout};
use super::{check_len, IdentifyError};
use nalgebra::{DMatrix, DVector};
use tauforge::engine::contact::{contact_jacobian, Contact};
use tauforge::engine::data::Data;
use tauforge::model::{BaseKind, JointKind, Model};
use tauforge_linalg::svd::left_singular;

/// Which forces are measured.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceSplit {
    /// The contacts, in the order of [`Sample::wrenches`].
    pub contacts: Vec<Contact>,
    /// Per contact: its wrench is measured.
    pub measured_contacts: Vec<bool>,
    /// Per actuated joint (dim NV − 6): its torque is measured.
    pub measured_joints: Vec<bool>,
}

impl ForceSplit {
    /// Contact wrenches measured, no joint torques: the base-only case
    /// (Ayusawa et al. 2009).
    pub fn base_only(model: &Model, contacts: Vec<Contact>) -> Self {
        let n = contacts.len();
        ForceSplit {
            contacts,
            measured_contacts: vec![true; n],
            measured_joints: vec![false; model.nv.saturating_sub(6)],
        }
    }

    /// Contact wrenches measured, and the torques of the joints whose names
    /// satisfy `measured` (e.g. the legs, while the position-controlled
    /// upper body's torques are not available, as in the lecture).
    pub fn with_joints(model: &Model, contacts: Vec<Contact>, measured: impl Fn(&str) -> bool) -> Self {
        let n = contacts.len();
        let mut mj = vec![false; model.nv.saturating_sub(6)];
        for b in &model.bodies {
            if b.kind != JointKind::FreeFlyer && b.mimic.is_none() && b.idx_v >= 6 {
                mj[b.idx_v - 6] = measured(&b.joint_name);
            }
        }
        ForceSplit {
            contacts,
            measured_contacts: vec![true; n],
            measured_joints: mj,
        }
    }

    /// Rows of the stacked contact wrench.
    pub fn wrench_dim(&self) -> usize {
        self.contacts.iter().map(|c| c.dim()).sum()
    }
}

/// One logged sample.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Configuration (dim NQ).
    pub q: Vec<f64>,
    /// Velocity (dim NV).
    pub v: Vec<f64>,
    /// Acceleration (dim NV).
    pub a: Vec<f64>,
    /// Joint torques (dim NV − 6); entries of unmeasured joints are ignored.
    pub tau: Vec<f64>,
    /// Stacked contact wrenches (dim Σ contact dims), in the contact
    /// Jacobian's rows; entries of unmeasured contacts are ignored.
    pub wrenches: Vec<f64>,
}

/// The projected equation `N_u A φ = F_N` of one or many samples.
#[derive(Clone, Debug)]
pub struct Projected {
    /// `N_u A` (rows × len φ).
    pub a: DMatrix<f64>,
    /// `F_N − N_u·fixed` (rows).
    pub b: DVector<f64>,
    /// Rows contributed by each sample.
    pub rows_per_sample: Vec<usize>,
}

fn check_model(model: &Model) -> Result<(), IdentifyError> {
    match (model.base, model.bodies.first()) {
        (BaseKind::Floating, Some(b)) if b.kind == JointKind::FreeFlyer && b.idx_v == 0 => Ok(()),
        _ => Err(IdentifyError::NotFloatingBase(model.name.clone())),
    }
}

/// `N_u` (rows × NV) and `H_aᵀ y_a` (NV) at one sample.
pub fn projection(
    model: &Model,
    split: &ForceSplit,
    sample: &Sample,
) -> Result<(DMatrix<f64>, DVector<f64>), IdentifyError> {
    check_model(model)?;
    let nv = model.nv;
    let nu = nv - 6;
    check_len("sample q", &sample.q, model.nq)?;
    check_len("sample v", &sample.v, nv)?;
    check_len("sample tau", &sample.tau, nu)?;
    check_len("sample wrenches", &sample.wrenches, split.wrench_dim())?;
    if split.measured_joints.len() != nu || split.measured_contacts.len() != split.contacts.len() {
        return Err(IdentifyError::Length {
            what: "force split".into(),
            expected: nu,
            got: split.measured_joints.len(),
        });
    }
    let m = split.wrench_dim();
    let mut data = Data::<f64>::new(model);
    let (mut jc, mut drift) = (Vec::new(), Vec::new());
    contact_jacobian(
        model,
        &mut data,
        &sample.q,
        &sample.v,
        &split.contacts,
        &mut jc,
        &mut drift,
    );
    let jc = DMatrix::from_row_slice(m, nv, &jc);
    // Measured part H_aᵀ y_a.
    let mut fa = DVector::zeros(nv);
    for j in 0..nu {
        if split.measured_joints[j] {
            fa[6 + j] += sample.tau[j];
        }
    }
    let mut unmeasured_cols: Vec<DVector<f64>> = Vec::new();
    let mut row = 0;
    for (c, contact) in split.contacts.iter().enumerate() {
        let d = contact.dim();
        let block = jc.rows(row, d).transpose(); // NV × d
        if split.measured_contacts[c] {
            let w = DVector::from_column_slice(&sample.wrenches[row..row + d]);
            fa += &block * w;
        } else {
            for k in 0..d {
                unmeasured_cols.push(block.column(k).clone_owned());
            }
        }
        row += d;
    }
    let nu_mat = if unmeasured_cols.is_empty() {
        // Exact selection of the rows free of unmeasured torques.
        let keep: Vec<usize> = (0..nv).filter(|&r| r < 6 || split.measured_joints[r - 6]).collect();
        let mut n = DMatrix::zeros(keep.len(), nv);
        for (i, &r) in keep.iter().enumerate() {
            n[(i, r)] = 1.0;
        }
        n
    } else {
        for j in 0..nu {
            if !split.measured_joints[j] {
                let mut e = DVector::zeros(nv);
                e[6 + j] = 1.0;
                unmeasured_cols.push(e);
            }
        }
        let hu_t = DMatrix::from_columns(&unmeasured_cols); // NV × n_u
        let (sv, u) = left_singular(&hu_t)?;
        let smax = sv.first().copied().unwrap_or(0.0);
        let tol = 1e-10 * smax * nv as f64;
        let rank = sv.iter().take(hu_t.ncols().min(nv)).filter(|&&s| s > tol).count();
        u.columns(rank, nv - rank).transpose()
    };
    Ok((nu_mat, fa))
}

/// `N_u A φ = F_N − N_u·fixed` for every sample, stacked (the barred
/// quantities of the slide). `prior` gives the regressor's fixed part.
pub fn stack(
    prior: &Model,
    layout: &ParamLayout,
    split: &ForceSplit,
    samples: &[Sample],
) -> Result<Projected, IdentifyError> {
    if samples.is_empty() {
        return Err(IdentifyError::Empty("no samples".into()));
    }
    let mut blocks = Vec::with_capacity(samples.len());
    let mut rows = 0;
    for s in samples {
        let (n, fa) = projection(prior, split, s)?;
        let reg = regressor(prior, layout, &s.q, &s.v, &s.a)?;
        let a = &n * &reg.a;
        let b = &n * (fa - &reg.fixed);
        rows += a.nrows();
        blocks.push((a, b));
    }
    let mut a = DMatrix::zeros(rows, layout.len());
    let mut b = DVector::zeros(rows);
    let mut r = 0;
    let mut rows_per_sample = Vec::with_capacity(blocks.len());
    for (ai, bi) in blocks {
        let k = ai.nrows();
        a.rows_mut(r, k).copy_from(&ai);
        b.rows_mut(r, k).copy_from(&bi);
        rows_per_sample.push(k);
        r += k;
    }
    Ok(Projected { a, b, rows_per_sample })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::regressor::parameters;
    use crate::regressor::tests::humanoid;
    use rand::Rng;
    use tauforge::engine::rnea::rnea;

    /// A dynamically consistent sample at an arbitrary state: the contact
    /// wrenches are the minimum-norm solution of the base rows
    /// `J_bᵀ w = F_b`, the torques the joint rows `τ = F_j − J_jᵀ w`.
    fn consistent_sample(model: &Model, contacts: &[Contact], seed: u64) -> Sample {
        let mut g = tauforge_linalg::testutil::rng(seed);
        let mut q = model.neutral();
        for x in q.iter_mut().skip(7) {
            *x = g.gen_range(-0.3..0.3);
        }
        q[2] = 0.9;
        let v: Vec<f64> = (0..model.nv).map(|_| g.gen_range(-0.5..0.5)).collect();
        let a: Vec<f64> = (0..model.nv).map(|_| g.gen_range(-1.0..1.0)).collect();
        let mut data = Data::<f64>::new(model);
        let f = DVector::from_column_slice(rnea(model, &mut data, &q, &v, &a));
        let (mut jc, mut drift) = (Vec::new(), Vec::new());
        contact_jacobian(model, &mut data, &q, &v, contacts, &mut jc, &mut drift);
        let m = drift.len();
        let jc = DMatrix::from_row_slice(m, model.nv, &jc);
        // Base rows: J_bᵀ w = F_b, minimum-norm w.
        let jbt = jc.columns(0, 6).transpose();
        let w = jbt.clone().pseudo_inverse(1e-12).unwrap() * f.rows(0, 6);
        let tau = f.rows(6, model.nv - 6) - jc.columns(6, model.nv - 6).transpose() * &w;
        Sample {
            q,
            v,
            a,
            tau: tau.as_slice().to_vec(),
            wrenches: w.as_slice().to_vec(),
        }
    }

    fn soles(model: &Model) -> Vec<Contact> {
        ["l_sole", "r_sole"]
            .iter()
            .map(|n| Contact::Flat6D {
                frame: model.frame_id(n).unwrap(),
            })
            .collect()
    }

    fn check(model: &Model, split: &ForceSplit, expect_rows: usize) {
        let layout = ParamLayout::new(model, false);
        let phi = parameters(model, &layout);
        let samples: Vec<Sample> = (0..3)
            .map(|s| consistent_sample(model, &split.contacts, 20 + s))
            .collect();
        let p = stack(model, &layout, split, &samples).unwrap();
        assert_eq!(p.rows_per_sample, vec![expect_rows; 3]);
        let r = (&p.a * &phi - &p.b).norm() / p.b.norm();
        println!("partial rows/sample {expect_rows}: |N_u A φ − F_N|/|F_N| = {r:.2e}");
        assert!(r < 1e-9, "{r}");
        // A wrong φ must not satisfy it.
        let wrong = &phi * 1.1;
        assert!((&p.a * &wrong - &p.b).norm() / p.b.norm() > 1e-3);
    }

    #[test]
    fn partial_base_only() {
        let model = humanoid();
        let split = ForceSplit::base_only(&model, soles(&model));
        check(&model, &split, 6);
    }

    #[test]
    fn partial_legs_measured() {
        let model = humanoid();
        let split = ForceSplit::with_joints(&model, soles(&model), |n| {
            n.contains("hip") || n.contains("knee") || n.contains("ankle")
        });
        check(&model, &split, 6 + 12);
    }

    #[test]
    fn partial_unmeasured_contact_uses_null_space() {
        // Right sole's wrench unmeasured, all torques measured: N_u is the
        // (NV − 6)-row left null space of H_uᵀ = J_rᵀ.
        let model = humanoid();
        let mut split = ForceSplit::with_joints(&model, soles(&model), |_| true);
        split.measured_contacts[1] = false;
        check(&model, &split, model.nv - 6);
        let s = consistent_sample(&model, &split.contacts, 1);
        let (n, _) = projection(&model, &split, &s).unwrap();
        let (mut jc, mut d) = (Vec::new(), Vec::new());
        contact_jacobian(
            &model,
            &mut Data::new(&model),
            &s.q,
            &s.v,
            &split.contacts[1..],
            &mut jc,
            &mut d,
        );
        let jr = DMatrix::from_row_slice(6, model.nv, &jc);
        assert!((&n * jr.transpose()).norm() < 1e-10);
    }
}
