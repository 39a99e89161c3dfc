//! Offline linear algebra for controller design, model reduction and
//! identification: Riccati, Lyapunov, `expm`/ZOH, controllability
//! realization, one-sided Jacobi SVD and the LQR designs built on them.
//!
//! Everything is `f64` on `nalgebra::DMatrix`, runs offline, and makes no
//! claim of bit-exactness: its results become constants of the emitted
//! code. One algorithm per file:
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
//!
//! No function panics on bad input; all return [`LinalgError`].
//!
//! Two nalgebra 0.33 defects are worked around here: its SVD can return
//! wrong singular values when vectors are requested (nalgebra issue #1172),
//! so singular values come from [`svd`] instead; and its Francis QR (real
//! Schur form) has no exceptional shifts and can cycle, so the Schur form
//! is retried on a reflected matrix (see [`real_schur`]).
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod care;
pub mod dare;
pub mod discretize;
pub mod error;
pub mod lqr;
pub mod lyapunov;
pub mod realization;
pub mod svd;

/// Seeded random test matrices for the unit tests of this crate and of the
/// crates that use it (feature `testutil`).
#[cfg(any(test, feature = "testutil"))]
pub mod testutil;

pub use care::{solve_care, CareSolution};
pub use dare::{solve_dare, DareSolution};
pub use discretize::{eigenvalues, expm, spectral_radius, zoh};
pub use error::LinalgError;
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
pub fn check_finite(what: &'static str, m: &DMatrix<f64>) -> Result<(), LinalgError> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(LinalgError::NonFinite { what })
    }
}

/// Fails unless `m` is square and non-empty; returns its order.
pub fn check_square(what: &'static str, m: &DMatrix<f64>) -> Result<usize, LinalgError> {
    let (r, c) = m.shape();
    if r != c {
        return Err(LinalgError::NotSquare { what, rows: r, cols: c });
    }
    if r == 0 {
        return Err(LinalgError::Empty { what });
    }
    Ok(r)
}

/// Fails unless `m` has shape `expected`.
pub fn check_shape(what: &'static str, m: &DMatrix<f64>, expected: (usize, usize)) -> Result<(), LinalgError> {
    if m.shape() != expected {
        return Err(LinalgError::DimensionMismatch {
            what,
            expected,
            got: m.shape(),
        });
    }
    Ok(())
}

/// Checks that `m` is symmetric up to [`SYMMETRY_TOL`] (relative, Frobenius)
/// and returns the exactly symmetric `(m + mᵀ)/2`.
pub fn symmetrized(what: &'static str, m: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    let asym = (m - m.transpose()).norm();
    let scale = m.norm();
    if asym > SYMMETRY_TOL * scale {
        return Err(LinalgError::NotSymmetric {
            what,
            rel_asymmetry: asym / scale,
        });
    }
    Ok(sym(m))
}

/// `(m + mᵀ)/2`.
pub fn sym(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Cholesky factor of a symmetric positive definite matrix, or
/// [`LinalgError::NotPositiveDefinite`].
pub fn cholesky(what: &'static str, m: &DMatrix<f64>) -> Result<Cholesky<f64, Dyn>, LinalgError> {
    Cholesky::new(m.clone()).ok_or(LinalgError::NotPositiveDefinite { what })
}

/// Validated `(A, B, Q, R)` of a Riccati problem: `A` n×n, `B` n×m, `Q`
/// n×n symmetric, `R` m×m symmetric positive definite, all finite.
/// Returns `(n, m, Q_sym, R_sym, chol(R))`.
pub fn check_riccati_inputs(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(usize, usize, DMatrix<f64>, DMatrix<f64>, Cholesky<f64, Dyn>), LinalgError> {
    for (what, m) in [("A", a), ("B", b), ("Q", q), ("R", r)] {
        check_finite(what, m)?;
    }
    let n = check_square("A", a)?;
    check_shape("B", b, (n, b.ncols()))?;
    let m = b.ncols();
    if m == 0 {
        return Err(LinalgError::Empty { what: "B" });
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
pub fn gain_gramian(b: &DMatrix<f64>, chol_r: &Cholesky<f64, Dyn>) -> Result<DMatrix<f64>, LinalgError> {
    let lt_bt = chol_r
        .l()
        .solve_lower_triangular(&b.transpose())
        .ok_or(LinalgError::NotPositiveDefinite { what: "R" })?;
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
pub fn real_schur(what: &'static str, m: &DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>), LinalgError> {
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
    Err(LinalgError::EigenFailure { what })
}
