//! Offline linear algebra for whole-body LQR design (Mason, Righetti &
//! Schaal 2014, "Full Dynamics LQR Control of a Humanoid Robot", eqs. (8)–(16)).
//!
//! The robot's constraint-consistent dynamics, linearized about a pose,
//! give `ẋ = Ax + Bu` (eq. (12)/(14)). Because of the contact constraints
//! the pair has uncontrollable modes at zero, so the design first extracts
//! the controllable part ([`realization`]), then solves the algebraic
//! Riccati equation ([`care`] or, sampled, [`dare`] after [`discretize`]),
//! and [`lqr`] ties it together into the gain `K` of `τ = τ₀ − Kx` (eq. (16)).
//!
//! Everything is `f64` on `nalgebra::DMatrix`, runs offline, and makes no
//! claim of bit-exactness. One algorithm per file:
//!
//! | file | algorithm |
//! | --- | --- |
//! | [`care`] | matrix sign function of the Hamiltonian + Newton–Kleinman refinement |
//! | [`dare`] | structure-preserving doubling (SDA) + Hewer (Newton) refinement |
//! | [`lyapunov`] | Bartels–Stewart (continuous) and squared Smith (discrete) Lyapunov solvers |
//! | [`discretize`] | `expm` by scaling and squaring with Padé 13 (Higham 2005), ZOH, spectra |
//! | [`realization`] | orthogonal controllability staircase (Kalman decomposition) |
//! | [`svd`] | one-sided Jacobi SVD (rank decisions, condition numbers) |
//! | [`lqr`] | continuous and sampled LQR design with diagnostics (and a state–input cross term) |
//! | [`linearize`] | nominal pose, feed-forward `τ₀`, eq. (8)–(12) by central differences, projection eq. (13)–(14) |
//! | [`nominal`] | nominal pose with every contact flat: anchor placement + damped Gauss–Newton IK of the other legs |
//! | [`cop`] | centre of pressure of each flat contact from the static wrench, support-polygon check |
//! | [`costs`] | task-space cost `TᵀQ̂T` (eqs. (17)–(18)) and the LQR-momentum cost (eqs. (19)–(27)) |
//! | [`wrench`] | linearized contact wrench `Δf_c ≈ Cx + Du` and the cost on the sole moments / tangential forces (`Q += CᵀWC`, `R += DᵀWD`, cross term `N`) |
//! | [`design`] | the whole-body pipeline: linearize, project, realize, LQR |
//!
//! No function panics on bad input; all return [`ControlError`].
//!
//! Two nalgebra 0.33 defects are worked around here: its SVD can return
//! wrong singular values when vectors are requested (issue #1172), so
//! singular values come from [`svd`] instead; and its Francis QR (real
//! Schur form) has no exceptional shifts and can cycle, so the Schur form
//! is retried on a reflected matrix (see `real_schur`).

// Checks are written as `!(x < tol)` on purpose: a NaN must fail them.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod care;
pub mod cop;
pub mod costs;
pub mod dare;
pub mod design;
pub mod discretize;
pub mod error;
pub mod heatmap;
pub mod law;
pub mod linearize;
pub mod lqr;
pub mod lyapunov;
pub mod nominal;
pub mod realization;
pub mod report;
pub mod schedule;
pub mod spec;
pub mod svd;
pub mod wrench;

#[cfg(test)]
pub(crate) mod testutil;

pub use care::{solve_care, CareSolution};
pub use dare::{solve_dare, DareSolution};
pub use discretize::{eigenvalues, expm, spectral_radius, zoh};
pub use error::ControlError;
pub use lqr::{
    condition_numbers, lqr_continuous, lqr_continuous_reduced, lqr_sampled, lqr_sampled_cross, LqrDesign,
    ReducedLqrDesign, SampledDesign, SampledLqr,
};
pub use lyapunov::{solve_continuous_lyapunov, solve_discrete_lyapunov};
pub use realization::{
    controllable_subspace, observable_subspace, ObservableRealization, RankTolerance, Realization, StaircaseStep,
};

use nalgebra::{Cholesky, DMatrix, Dyn};

/// Relative asymmetry above which a "symmetric" input is rejected.
const SYMMETRY_TOL: f64 = 1e-8;

/// Fails unless every entry of `m` is finite.
pub(crate) fn check_finite(what: &'static str, m: &DMatrix<f64>) -> Result<(), ControlError> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ControlError::NonFinite { what })
    }
}

/// Fails unless `m` is square and non-empty; returns its order.
pub(crate) fn check_square(what: &'static str, m: &DMatrix<f64>) -> Result<usize, ControlError> {
    let (r, c) = m.shape();
    if r != c {
        return Err(ControlError::NotSquare { what, rows: r, cols: c });
    }
    if r == 0 {
        return Err(ControlError::Empty { what });
    }
    Ok(r)
}

/// Fails unless `m` has shape `expected`.
pub(crate) fn check_shape(what: &'static str, m: &DMatrix<f64>, expected: (usize, usize)) -> Result<(), ControlError> {
    if m.shape() != expected {
        return Err(ControlError::DimensionMismatch {
            what,
            expected,
            got: m.shape(),
        });
    }
    Ok(())
}

/// Checks that `m` is symmetric up to [`SYMMETRY_TOL`] (relative, Frobenius)
/// and returns the exactly symmetric `(m + mᵀ)/2`.
pub(crate) fn symmetrized(what: &'static str, m: &DMatrix<f64>) -> Result<DMatrix<f64>, ControlError> {
    let asym = (m - m.transpose()).norm();
    let scale = m.norm();
    if asym > SYMMETRY_TOL * scale {
        return Err(ControlError::NotSymmetric {
            what,
            rel_asymmetry: asym / scale,
        });
    }
    Ok(sym(m))
}

/// `(m + mᵀ)/2`.
pub(crate) fn sym(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Cholesky factor of a symmetric positive definite matrix, or
/// [`ControlError::NotPositiveDefinite`].
pub(crate) fn cholesky(what: &'static str, m: &DMatrix<f64>) -> Result<Cholesky<f64, Dyn>, ControlError> {
    Cholesky::new(m.clone()).ok_or(ControlError::NotPositiveDefinite { what })
}

/// Validated `(A, B, Q, R)` of a Riccati problem: `A` n×n, `B` n×m, `Q`
/// n×n symmetric, `R` m×m symmetric positive definite, all finite.
/// Returns `(n, m, Q_sym, R_sym, chol(R))`.
#[allow(clippy::type_complexity)]
pub(crate) fn check_riccati_inputs(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(usize, usize, DMatrix<f64>, DMatrix<f64>, Cholesky<f64, Dyn>), ControlError> {
    for (what, m) in [("A", a), ("B", b), ("Q", q), ("R", r)] {
        check_finite(what, m)?;
    }
    let n = check_square("A", a)?;
    if b.nrows() != n {
        return Err(ControlError::DimensionMismatch {
            what: "B",
            expected: (n, b.ncols()),
            got: b.shape(),
        });
    }
    let m = b.ncols();
    if m == 0 {
        return Err(ControlError::Empty { what: "B" });
    }
    check_shape("Q", q, (n, n))?;
    check_shape("R", r, (m, m))?;
    let q = symmetrized("Q", q)?;
    let r = symmetrized("R", r)?;
    let chol = cholesky("R", &r)?;
    Ok((n, m, q, r, chol))
}

/// `G = B R⁻¹ Bᵀ`, computed as `(L⁻¹Bᵀ)ᵀ(L⁻¹Bᵀ)` with `R = LLᵀ` so that it
/// is exactly symmetric and positive semidefinite.
pub(crate) fn gain_gramian(b: &DMatrix<f64>, chol_r: &Cholesky<f64, Dyn>) -> Result<DMatrix<f64>, ControlError> {
    let lt_bt = chol_r
        .l()
        .solve_lower_triangular(&b.transpose())
        .ok_or(ControlError::NotPositiveDefinite { what: "R" })?;
    Ok(lt_bt.transpose() * lt_bt)
}

/// Real Schur form `M = U T Uᵀ` (`T` quasi-upper-triangular with 1×1 and
/// 2×2 diagonal blocks) by nalgebra's Francis double-shift QR, with an
/// iteration cap so that a stalling iteration becomes an error rather than
/// a hang. nalgebra's QR has no exceptional shifts and can cycle on some
/// matrices (seen on sampled closed loops `A_d − B_dK` with eigenvalues
/// clustered at 1); on failure the decomposition is retried on `HMH` for a
/// few fixed Householder reflectors `H`, which changes the Hessenberg form
/// and so the shift sequence, and `U` is mapped back (`M = (HU)T(HU)ᵀ`).
/// Returns `(U, T)`.
pub(crate) fn real_schur(what: &'static str, m: &DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>), ControlError> {
    let n = m.nrows();
    let max_iter = 200 * n.max(10);
    if let Some(s) = nalgebra::Schur::try_new(m.clone(), f64::EPSILON, max_iter) {
        return Ok(s.unpack());
    }
    for attempt in 1..=4u32 {
        // A deterministic, non-special reflector.
        let v = nalgebra::DVector::from_fn(n, |i, _| {
            ((i as f64 + 1.0) * (0.7548776662 * attempt as f64 + 0.5698402910)).sin() + 0.1
        });
        let h = DMatrix::<f64>::identity(n, n) - (&v * v.transpose()) * (2.0 / v.norm_squared());
        let hmh = &h * m * &h;
        if let Some(s) = nalgebra::Schur::try_new(hmh, f64::EPSILON, max_iter) {
            let (u, t) = s.unpack();
            return Ok((h * u, t));
        }
    }
    Err(ControlError::EigenFailure { what })
}
