//! The error type shared by every solver in this crate.
//!
//! No routine of the module panics on bad input: dimension mismatches,
//! non-finite entries, an indefinite `R`, a pair without a stabilizing
//! solution and an iteration that does not converge are all reported here.

/// Why a control-design computation failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinalgError {
    /// A matrix has the wrong shape.
    #[error("dimension mismatch for {what}: expected {expected:?}, got {got:?}")]
    DimensionMismatch {
        /// Which argument (e.g. `"B"`).
        what: &'static str,
        /// The expected `(rows, cols)`.
        expected: (usize, usize),
        /// The actual `(rows, cols)`.
        got: (usize, usize),
    },
    /// A matrix that must be square is not.
    #[error("{what} must be square, got {rows}x{cols}")]
    NotSquare {
        /// Which argument.
        what: &'static str,
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// A matrix that must have at least one row and column is empty.
    #[error("{what} is empty")]
    Empty {
        /// Which argument.
        what: &'static str,
    },
    /// An entry is NaN or infinite.
    #[error("{what} has a non-finite entry")]
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// A matrix that must be symmetric is not, beyond the tolerance
    /// `‖M − Mᵀ‖_F ≤ 1e-8 · ‖M‖_F`.
    #[error("{what} is not symmetric (relative asymmetry {rel_asymmetry:e})")]
    NotSymmetric {
        /// Which argument.
        what: &'static str,
        /// `‖M − Mᵀ‖_F / ‖M‖_F`.
        rel_asymmetry: f64,
    },
    /// A matrix that must be symmetric positive definite (the input weight
    /// `R`, or `R + BᵀXB`) has no Cholesky factor.
    #[error("{what} is not positive definite")]
    NotPositiveDefinite {
        /// Which argument.
        what: &'static str,
    },
    /// A scalar argument is out of range (e.g. a sampling period `dt ≤ 0`).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// A matrix that had to be inverted is numerically singular.
    #[error("{what} is numerically singular")]
    Singular {
        /// Which matrix (e.g. `"sign iterate"`).
        what: &'static str,
    },
    /// The Riccati equation has no stabilizing solution that the solver
    /// could find: the pair is not stabilizable/detectable (e.g. an
    /// uncontrollable mode on or to the right of the imaginary axis, such as
    /// the zero modes of contact constraints — remove them first with
    /// [`crate::realization`]), or the computed closed loop is not
    /// stable.
    #[error("no stabilizing solution: {0}")]
    NoStabilizingSolution(String),
    /// An iteration did not reach its tolerance.
    #[error("{algorithm} did not converge in {iterations} iterations (last relative change {last_change:e})")]
    NotConverged {
        /// Which iteration.
        algorithm: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// The last relative change (or residual) seen.
        last_change: f64,
    },
    /// The eigenvalue (real Schur) iteration did not converge.
    #[error("eigenvalue computation did not converge for {what}")]
    EigenFailure {
        /// Which matrix.
        what: &'static str,
    },
    /// A sampled closed loop is not Schur stable: `ρ(A_d − B_d K) ≥ 1`.
    #[error("sampled closed loop is unstable: spectral radius {spectral_radius}")]
    SampledUnstable {
        /// `ρ(A_d − B_d K)`.
        spectral_radius: f64,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_messages_name_the_argument() {
        let e = LinalgError::DimensionMismatch {
            what: "B",
            expected: (4, 2),
            got: (3, 2),
        };
        assert_eq!(e.to_string(), "dimension mismatch for B: expected (4, 2), got (3, 2)");
        let e = LinalgError::SampledUnstable { spectral_radius: 1.25 };
        assert!(e.to_string().contains("1.25"));
        let e = LinalgError::NotPositiveDefinite { what: "R" };
        assert_eq!(e.to_string(), "R is not positive definite");
    }
}
