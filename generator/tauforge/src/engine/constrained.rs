//! Contact-constrained dynamics of Mason, Righetti & Schaal 2014,
//! eq. (5)–(7), derived from eq. (2) and (4):
//!
//!   M θ̈ + C θ̇ + g = Sᵀ τ + J_cᵀ f_c,      J_c θ̈ + J̇_c θ̇ = 0
//!   ⇒ θ̈ = Φ Sᵀ τ + φ, with
//!   Φ = M⁻¹ − J̄_c J_c M⁻¹,   J̄_c = M⁻¹ J_cᵀ (J_c M⁻¹ J_cᵀ)⁻¹,
//!   φ = −J̄_c J̇_c θ̇ − Φ (C θ̇ + g).
//!
//! The printed eq. (7) has `+J̄_c J̇_c θ̇`; substituting θ̈ into eq. (4)
//! shows the sign must be negative (checked by `constrained` tests:
//! J_c θ̈ + J̇_c θ̇ = 0).
//!
//! This is offline linear algebra in `f64` with nalgebra (no bit-exactness
//! needed: its results become constants). Redundant contacts (e.g. four
//! point contacts per sole) make J_c M⁻¹ J_cᵀ singular; it is inverted by
//! an SVD pseudo-inverse with the rank threshold below, which is exact on
//! the range of J_c, and the numerical rank is reported.

use super::contact::{contact_jacobian, Contact};
use super::crba::crba;
use super::data::Data;
use super::rnea::nonlinear_effects;
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// Result of [`constrained_dynamics`].
#[derive(Clone, Debug)]
pub struct ConstrainedDynamics {
    /// Φ (NV×NV).
    pub phi_mat: DMatrix<f64>,
    /// φ (NV).
    pub phi_vec: DVector<f64>,
    /// Mass matrix M (NV×NV).
    pub mass_matrix: DMatrix<f64>,
    /// M⁻¹.
    pub mass_inv: DMatrix<f64>,
    /// Stacked contact Jacobian J_c (m×NV).
    pub jc: DMatrix<f64>,
    /// Drift J̇_c·v (m).
    pub drift: DVector<f64>,
    /// C·v + g (NV).
    pub nle: DVector<f64>,
    /// Numerical rank of J_c M⁻¹ J_cᵀ.
    pub rank: usize,
    /// The pseudo-inverse `(J_c M⁻¹ J_cᵀ)⁺` (m×m) used for J̄_c.
    pub lambda_pinv: DMatrix<f64>,
}

/// Why the constrained dynamics could not be formed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConstrainedError {
    /// M is not positive definite at this configuration.
    #[error("mass matrix is not positive definite at this configuration")]
    MassNotPositiveDefinite,
    /// A non-finite number appeared.
    #[error("non-finite value in the constrained dynamics")]
    NonFinite,
}

/// Relative rank threshold for J_c M⁻¹ J_cᵀ: singular values below
/// `RANK_RTOL · m · σ_max` are treated as zero (m the number of
/// constraint rows), the usual scale-aware choice (cf. numpy's
/// `matrix_rank`) with margin for the conditioning of M.
pub const RANK_RTOL: f64 = 1e-10;

/// Φ and φ at (q, v) with the given contacts.
pub fn constrained_dynamics(
    model: &Model,
    data: &mut Data<f64>,
    q: &[f64],
    v: &[f64],
    contacts: &[Contact],
) -> Result<ConstrainedDynamics, ConstrainedError> {
    let nv = model.nv;
    let m = DMatrix::from_row_slice(nv, nv, crba(model, data, q));
    let nle = DVector::from_column_slice(nonlinear_effects(model, data, q, v));
    let mut jc_flat = Vec::new();
    let mut drift_flat = Vec::new();
    contact_jacobian(model, data, q, v, contacts, &mut jc_flat, &mut drift_flat);
    let rows = drift_flat.len();
    let jc = DMatrix::from_row_slice(rows, nv, &jc_flat);
    let drift = DVector::from_column_slice(&drift_flat);
    let chol = m.clone().cholesky().ok_or(ConstrainedError::MassNotPositiveDefinite)?;
    let minv = chol.inverse();
    let minv_jt = &minv * jc.transpose();
    let lambda = &jc * &minv_jt;
    let (lambda_pinv, rank) = if rows == 0 {
        (DMatrix::zeros(0, 0), 0)
    } else {
        let svd = lambda.clone().svd(true, true);
        let smax = svd.singular_values.iter().cloned().fold(0.0, f64::max);
        let tol = RANK_RTOL * rows as f64 * smax;
        let rank = svd.singular_values.iter().filter(|&&s| s > tol).count();
        let pinv = svd.pseudo_inverse(tol).map_err(|_| ConstrainedError::NonFinite)?;
        (pinv, rank)
    };
    let jbar = &minv_jt * &lambda_pinv;
    let phi_mat = &minv - &jbar * &jc * &minv;
    let phi_vec = -(&jbar * &drift) - &phi_mat * &nle;
    if phi_mat.iter().chain(phi_vec.iter()).any(|x| !x.is_finite()) {
        return Err(ConstrainedError::NonFinite);
    }
    Ok(ConstrainedDynamics {
        phi_mat,
        phi_vec,
        mass_matrix: m,
        mass_inv: minv,
        jc,
        drift,
        nle,
        rank,
        lambda_pinv,
    })
}

impl ConstrainedDynamics {
    /// θ̈ = Φ Sᵀ τ + φ for actuated torques `tau` (dim NV − 6 for a
    /// floating base, NV for a fixed one).
    pub fn forward(&self, tau: &[f64]) -> DVector<f64> {
        let nv = self.phi_vec.len();
        let off = nv - tau.len();
        let mut st = DVector::zeros(nv);
        for (k, t) in tau.iter().enumerate() {
            st[off + k] = *t;
        }
        &self.phi_mat * st + &self.phi_vec
    }

    /// The contact force `f_c` (m, on the robot, in J_c's rows) that goes
    /// with θ̈ = Φ Sᵀ τ + φ: from eq. (2), `θ̈ = M⁻¹(Sᵀτ + J_cᵀf_c − Cθ̇ − g)`,
    /// and eq. (4), `J_cθ̈ + J̇_cθ̇ = 0`,
    /// `f_c = −(J_c M⁻¹ J_cᵀ)⁺ (J̇_cθ̇ + J_c M⁻¹ (Sᵀτ − Cθ̇ − g))`
    /// (the minimum-norm force for redundant contacts).
    pub fn force(&self, tau: &[f64]) -> DVector<f64> {
        let nv = self.phi_vec.len();
        let off = nv - tau.len();
        let mut st = -&self.nle;
        for (k, t) in tau.iter().enumerate() {
            st[off + k] += *t;
        }
        -(&self.lambda_pinv * (&self.drift + &self.jc * (&self.mass_inv * st)))
    }
}
