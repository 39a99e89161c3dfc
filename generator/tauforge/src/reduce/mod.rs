//! Automatic model reduction for humanoid robots (Yamane 2012, "Systematic
//! derivation of simplified dynamics for humanoid robots", Humanoids 2012;
//! lecture 6, "Automatic Model Reduction for Humanoid Robots").
//!
//! Given a nominal pose `θ₀`, the contact constraints and a number of
//! reduced degrees of freedom `k`, the method derives a linear `k`-DoF model
//! `M̂q̈ + Ĉq̇ + Ĝq = u` from the linearized constrained dynamics
//! `δθ̈ = Φ₀Sᵀδτ + Γδθ + Λδθ̇` (lecture slide "Linearization"; Mason et al.
//! 2014 eqs. (8)–(12), [`crate::control::linearize`]) with the same state and
//! input mapping code for every model. One algorithm per file:
//!
//! | file | algorithm |
//! | --- | --- |
//! | [`reduction`] | SVD `Φ₀ = UΣUᵀ`, `M̂ = Σ̂⁻¹`, `Ū`, state map `q = ŪᵀΔθ`, input map `u = ŪᵀSᵀΔτ` |
//! | [`stiffness`] | least-squares fit of `Ĝ` from inverse dynamics at static poses with the contacts held; `Ĉ` from `Λ` |
//! | [`reduced_lqr`] | LQR on the reduced model and the fixed weighted pseudo-inverse torque map |
//! | [`design`] | every `[[reduced]]` controller of a config, checked on the full robot |
//! | [`law`] | the reduced controller on the host (the emitted crate's, through `tauforge-runtime`) |
//!
//! The constrained QP torque map and the mode figures are host-side and
//! live in `tauforge-sim` (`qp`, `figures`).
//!
//! No function panics on bad input; all return [`ReduceError`].

pub mod design;
pub mod law;
pub mod reduced_lqr;
pub mod reduction;
pub mod stiffness;

pub use reduced_lqr::{design_reduced, ReducedController, ReducedLqrOptions, TorqueMap};
pub use reduction::{reduce, Reduction};
pub use stiffness::{fit_stiffness, PoseSampling, StiffnessFit, StiffnessOptions};

use crate::control::linearize::LinearizeError;
use crate::control::LinalgError;
use crate::engine::constrained::ConstrainedError;

/// Why a model reduction step failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReduceError {
    /// The requested number of reduced DoF is not in `1..=rank(Φ₀)`.
    #[error("k = {k} reduced DoF requested, but Φ₀ has rank {rank} (need 1 ≤ k ≤ rank)")]
    BadDimension {
        /// Requested `k`.
        k: usize,
        /// `rank(Φ₀)`.
        rank: usize,
    },
    /// The numerical rank of `Φ₀` by the threshold disagrees with
    /// `NV − rank(J_c)`.
    #[error(
        "rank of Φ₀ is ambiguous: {by_threshold} singular values above the threshold, but NV − rank(J_c) = {expected}"
    )]
    AmbiguousRank {
        /// Count above the threshold.
        by_threshold: usize,
        /// `NV − rank(J_c M⁻¹ J_cᵀ)`.
        expected: usize,
    },
    /// A vector or matrix argument has the wrong size.
    #[error("{what} has size {got}, expected {expected}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Actual size.
        got: usize,
    },
    /// An argument is non-finite, out of range or inconsistent.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// The input map `ŪᵀSᵀ` does not have full row rank `k`, so the torque
    /// map cannot reproduce every reduced input.
    #[error("input map ŪᵀSᵀ has rank {rank} < k = {k} (smallest singular value {sigma_min:e})")]
    InputRankDeficient {
        /// Numerical rank.
        rank: usize,
        /// `k`.
        k: usize,
        /// Smallest singular value of `ŪᵀSᵀ`.
        sigma_min: f64,
    },
    /// The contact-holding projection of a sample pose did not converge.
    #[error(
        "sample pose {pose}: contact projection did not converge (residual {residual:e} after {iterations} iterations)"
    )]
    ContactProjection {
        /// Index of the sample.
        pose: usize,
        /// Remaining contact residual (m or rad, max norm).
        residual: f64,
        /// Iterations taken.
        iterations: usize,
    },
    /// The least-squares fit is underdetermined (the sampled `q` do not
    /// span `ℝᵏ`).
    #[error("the {poses} sampled poses do not span the {k} reduced coordinates (rank {rank})")]
    Underdetermined {
        /// Poses sampled.
        poses: usize,
        /// `k`.
        k: usize,
        /// Rank of the sampled `q`.
        rank: usize,
    },
    /// Writing a picture failed.
    #[error("picture: {0}")]
    Picture(String),
    /// Linearization or feed-forward failed.
    #[error("linearize: {0}")]
    Linearize(#[from] LinearizeError),
    /// A linear-algebra / control routine failed.
    #[error("control: {0}")]
    Control(#[from] LinalgError),
    /// The constrained dynamics failed.
    #[error("constrained dynamics: {0}")]
    Constrained(#[from] ConstrainedError),
}

/// Fails unless every entry of `x` is finite.
pub fn check_finite(what: &'static str, x: &[f64]) -> Result<(), ReduceError> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ReduceError::InvalidArgument(format!("{what} has a non-finite entry")))
    }
}

/// Fails unless `x` has length `expected`.
pub fn check_len(what: &'static str, x: &[f64], expected: usize) -> Result<(), ReduceError> {
    if x.len() != expected {
        return Err(ReduceError::Length {
            what,
            expected,
            got: x.len(),
        });
    }
    check_finite(what, x)
}
