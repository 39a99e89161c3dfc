//! A cost on the contact wrench for the whole-body LQR.
//!
//! Mason, Righetti & Schaal 2014 design the LQR with the contacts held
//! rigidly and bilaterally (eqs. (5)–(7)): nothing in eq. (15) keeps the
//! contact wrench inside what a flat sole can transmit, so the gain resists
//! a push with ankle moments that drive the centre of pressure to the sole
//! edge (or with tangential forces that exceed friction). This module
//! linearizes the contact force of the same constrained dynamics,
//!
//! ```text
//! f_c = −(J_c M⁻¹ J_cᵀ)⁺ (J̇_cθ̇ + J_c M⁻¹ (Sᵀτ − Cθ̇ − g))   (eqs. (2), (4))
//! Δf_c ≈ C_f x + D_f u,   x = [Δθ; Δθ̇],  u = Δτ,
//! ```
//!
//! by central differences on the manifold as [`super::linearize::linearize`]
//! does for `θ̈` (eq. (30)); `D_f = −(J_cM⁻¹J_cᵀ)⁺J_cM⁻¹Sᵀ` is exact. For
//! every [`Contact::Flat6D`] its rows are the wrench `[f; τ]` in sole axes
//! about the sole origin ([`super::cop`]), so `τ_x = Δp_y f_z`,
//! `τ_y = −Δp_x f_z`: a CoP displacement times the normal force.
//!
//! [`wrench_cost`] selects, per flat contact, the sole moments `τ_x, τ_y`
//! and the tangential forces `f_x, f_y`, normalized by the nominal normal
//! force `f_z0` (so `τ/f_z0` is the linearized CoP displacement in m and
//! `f_t/f_z0` the linearized friction ratio), and returns the cost
//! `‖C x + D u‖²_W = xᵀCᵀWCx + 2xᵀCᵀWDu + uᵀDᵀWDu` as its three blocks
//! `(CᵀWC, DᵀWD, N = CᵀWD)`, added to the `Q`, `R` and cross term of the
//! LQR ([`tauforge_linalg::lqr::lqr_sampled_cross`]).

use super::linearize::{central_differences, check_q, floating_base, LinearizeError};
use crate::engine::constrained::{constrained_dynamics, ConstrainedError};
use crate::engine::contact::Contact;
use crate::engine::data::Data;
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// The linearized contact force `Δf_c ≈ C x + D u` about `(q₀, v₀, τ₀)`.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct WrenchLinearization {
    /// The nominal contact force `f_c(q₀, v₀, τ₀)` (m).
    pub f0: DVector<f64>,
    /// `∂f_c/∂x` (m × 2NV).
    pub c: DMatrix<f64>,
    /// `∂f_c/∂u` (m × (NV − 6)), exact.
    pub d: DMatrix<f64>,
}

/// Weights of the contact-wrench cost (both `≥ 0`; zero skips the term).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct WrenchWeights {
    /// Weight on each flat contact's `(τ_x, τ_y)/f_z0`, the linearized CoP
    /// displacement (m⁻²).
    pub q_cop: f64,
    /// Weight on each flat contact's `(f_x, f_y)/f_z0`, the linearized
    /// tangential-to-normal force ratio.
    pub q_slide: f64,
}

impl WrenchWeights {
    /// Both weights zero: no wrench cost.
    pub fn is_zero(&self) -> bool {
        self.q_cop == 0.0 && self.q_slide == 0.0
    }

    /// Both weights finite and `≥ 0`.
    pub fn validate(&self) -> Result<(), LinearizeError> {
        for (what, w) in [("q_cop", self.q_cop), ("q_slide", self.q_slide)] {
            if !(w >= 0.0 && w.is_finite()) {
                return Err(LinearizeError::InvalidArgument(format!(
                    "{what} = {w} must be finite and ≥ 0"
                )));
            }
        }
        Ok(())
    }
}

/// The cost blocks of [`wrench_cost`].
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct WrenchCost {
    /// `CᵀWC` (2NV × 2NV), added to `Q`.
    pub q: DMatrix<f64>,
    /// `DᵀWD` (NU × NU), added to `R`.
    pub r: DMatrix<f64>,
    /// `N = CᵀWD` (2NV × NU), the cross term.
    pub n: DMatrix<f64>,
    /// The selected, normalized rows `C` (k × 2NV).
    pub c: DMatrix<f64>,
    /// The selected, normalized rows `D` (k × NU).
    pub d: DMatrix<f64>,
    /// The diagonal of `W` (k).
    pub w: DVector<f64>,
}

/// `∂f_c/∂x`, `∂f_c/∂u` of the contact force with the `contacts` held, by
/// central differences with step `epsilon` on the manifold (as
/// [`super::linearize::linearize`]).
pub fn linearize_wrench(
    model: &Model,
    data: &mut Data<f64>,
    q0: &[f64],
    v0: &[f64],
    tau0: &[f64],
    contacts: &[Contact],
    epsilon: f64,
) -> Result<WrenchLinearization, LinearizeError> {
    let nu = floating_base(model)?;
    check_q(model, q0)?;
    let nv = model.nv;
    if v0.len() != nv || tau0.len() != nu {
        return Err(LinearizeError::InvalidArgument(format!(
            "v0 / tau0 have lengths {} / {}, expected {nv} / {nu}",
            v0.len(),
            tau0.len()
        )));
    }
    if contacts.is_empty() {
        return Err(LinearizeError::NoContacts);
    }
    if !(epsilon > 0.0 && epsilon < 0.1) {
        return Err(LinearizeError::InvalidArgument(format!(
            "finite-difference step {epsilon} must be in (0, 0.1)"
        )));
    }
    let cd0 = constrained_dynamics(model, data, q0, v0, contacts)?;
    let f0 = cd0.force(tau0);
    let m = f0.len();
    let (c_q, c_v) = central_differences(model, data, q0, v0, contacts, epsilon, m, |cd| cd.force(tau0))?;
    let mut c = DMatrix::zeros(m, 2 * nv);
    c.columns_mut(0, nv).copy_from(&c_q);
    c.columns_mut(nv, nv).copy_from(&c_v);
    // D = −Λ⁺ J_c M⁻¹ Sᵀ: the columns of M⁻¹ of the actuated joints.
    let jm = &cd0.jc * cd0.mass_inv.columns(nv - nu, nu);
    let d = -(&cd0.lambda_pinv * jm);
    if !(c.iter().chain(d.iter()).chain(f0.iter()).all(|x| x.is_finite())) {
        return Err(LinearizeError::Constrained(ConstrainedError::NonFinite));
    }
    Ok(WrenchLinearization { f0, c, d })
}

/// The cost `‖C x + D u‖²_W` on the sole moments and tangential forces of
/// every [`Contact::Flat6D`] (rows `τ_x, τ_y` weighted `q_cop/f_z0²`, rows
/// `f_x, f_y` weighted `q_slide/f_z0²`); point contacts get no term.
/// Errors if a weighted flat contact has `f_z0 ≤ 0` (no CoP).
pub fn wrench_cost(
    lin: &WrenchLinearization,
    contacts: &[Contact],
    weights: &WrenchWeights,
) -> Result<WrenchCost, LinearizeError> {
    weights.validate()?;
    let total: usize = contacts.iter().map(|c| c.dim()).sum();
    if total != lin.f0.len() {
        return Err(LinearizeError::InvalidArgument(format!(
            "the wrench linearization has {} rows, the contacts need {total}",
            lin.f0.len()
        )));
    }
    let mut rows: Vec<(usize, f64)> = Vec::new();
    let mut off = 0;
    for (i, c) in contacts.iter().enumerate() {
        if let Contact::Flat6D { .. } = c {
            let fz = lin.f0[off + 2];
            if !weights.is_zero() && !(fz > 0.0) {
                return Err(LinearizeError::InvalidArgument(format!(
                    "contact #{i} (frame {}) has nominal normal force {fz} N ≤ 0: no centre of pressure to weight",
                    c.frame()
                )));
            }
            let s = 1.0 / (fz * fz);
            for (k, w) in [
                (0, weights.q_slide),
                (1, weights.q_slide),
                (3, weights.q_cop),
                (4, weights.q_cop),
            ] {
                if w > 0.0 {
                    rows.push((off + k, w * s));
                }
            }
        }
        off += c.dim();
    }
    let (n2, nu) = (lin.c.ncols(), lin.d.ncols());
    let mut c = DMatrix::zeros(rows.len(), n2);
    let mut d = DMatrix::zeros(rows.len(), nu);
    let mut w = DVector::zeros(rows.len());
    for (j, &(row, wt)) in rows.iter().enumerate() {
        c.set_row(j, &lin.c.row(row));
        d.set_row(j, &lin.d.row(row));
        w[j] = wt;
    }
    let wm = DMatrix::from_diagonal(&w);
    let q = c.transpose() * &wm * &c;
    let r = d.transpose() * &wm * &d;
    let n = c.transpose() * &wm * &d;
    Ok(WrenchCost {
        q: (&q + q.transpose()) * 0.5,
        r: (&r + r.transpose()) * 0.5,
        n,
        c,
        d,
        w,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::linearize::{static_feedforward, tests::double_support};

    #[test]
    fn wrench_linearization_humanoid38() {
        let (model, q0, contacts) = double_support();
        let nv = model.nv;
        let mut data = Data::new(&model);
        let ff = static_feedforward(&model, &mut data, &q0, &contacts).unwrap();
        let tau0: Vec<f64> = ff.tau.iter().copied().collect();
        let v0 = vec![0.0; nv];
        let lin = linearize_wrench(&model, &mut data, &q0, &v0, &tau0, &contacts, 1e-4).unwrap();
        // The force of the constrained dynamics is the feed-forward's wrench.
        let e = (&lin.f0 - &ff.force).amax();
        println!("|f_c(τ₀) − f_ff| = {e:.3e}, |f|max {:.3e}", ff.force.amax());
        assert!(e < 1e-8 * ff.force.amax(), "{e}");
        // Eq. (2) holds with it: M θ̈ + Cθ̇ + g = Sᵀτ + J_cᵀf at a perturbed state.
        let mut q = q0.clone();
        q[7] += 0.05;
        let v: Vec<f64> = (0..nv).map(|i| 0.1 * (i as f64).cos()).collect();
        let tau: Vec<f64> = (0..nv - 6).map(|i| tau0[i] + (i as f64).sin()).collect();
        let cd = constrained_dynamics(&model, &mut data, &q, &v, &contacts).unwrap();
        let acc = cd.forward(&tau);
        let f = cd.force(&tau);
        let mut st = DVector::zeros(nv);
        st.rows_mut(6, nv - 6).copy_from(&DVector::from_column_slice(&tau));
        let res = &cd.mass_matrix * &acc + &cd.nle - st - cd.jc.transpose() * &f;
        println!("eq. (2) residual {:.3e}", res.amax());
        assert!(res.amax() < 1e-8 * cd.nle.amax(), "{}", res.amax());
        // D is the exact derivative: compare with a finite difference in u.
        let mut tp = tau0.clone();
        tp[3] += 1.0;
        let cd0 = constrained_dynamics(&model, &mut data, &q0, &v0, &contacts).unwrap();
        let fd = cd0.force(&tp) - cd0.force(&tau0);
        assert!((fd - lin.d.column(3)).amax() < 1e-9 * lin.d.amax());
        // C by a step 10× larger agrees to O(ε²).
        let lin2 = linearize_wrench(&model, &mut data, &q0, &v0, &tau0, &contacts, 1e-3).unwrap();
        let rel = (&lin2.c - &lin.c).norm() / lin.c.norm();
        println!("‖C(1e-3) − C(1e-4)‖/‖C‖ = {rel:.3e}");
        assert!(rel < 1e-4, "{rel}");
        // The cost blocks: Q, R PSD; zero weights give zero blocks.
        let w = WrenchWeights {
            q_cop: 1e3,
            q_slide: 10.0,
        };
        let cost = wrench_cost(&lin, &contacts, &w).unwrap();
        assert_eq!(cost.c.nrows(), 8);
        assert!((&cost.n - cost.c.transpose() * DMatrix::from_diagonal(&cost.w) * &cost.d).amax() == 0.0);
        let zero = wrench_cost(&lin, &contacts, &WrenchWeights::default()).unwrap();
        assert_eq!(zero.c.nrows(), 0);
        assert!(zero.q.amax() == 0.0 && zero.r.amax() == 0.0);
        let bad = WrenchWeights {
            q_cop: -1.0,
            q_slide: 0.0,
        };
        assert!(wrench_cost(&lin, &contacts, &bad).is_err());
        assert!(wrench_cost(&lin, &contacts[..1], &w).is_err());
    }
}
