//! Model identification after Yamane 2011 (lecture "model reduction and
//! identification", part "Model Identification"): the inertial parameters
//! φ (link masses and first mass moments, optionally the inertias about the
//! link origins) from logged motion and forces.
//!
//! One algorithm per file, each with tests of the same name:
//! - [`regressor`]: `F(θ, θ̇, θ̈, φ) = A(θ, θ̇, θ̈)·φ` (lecture: "F is a linear
//!   function of φ [Mayeda et al. 1984]"), computed by numerical inverse
//!   dynamics and finite differences in φ ("Computing the Regressor");
//! - [`partial`]: partial force measurement (Mistry et al. 2009; Ayusawa et
//!   al. 2009), `N̄_u Ā φ = F̄_N = N̄_u H̄_aᵀ (τ̄_a; f̄_ca)`;
//! - [`estimate`]: "least square" (truncated SVD with a maximum condition
//!   number) and "gradient" (bounded optimization), with an optional
//!   left/right symmetry constraint, and the lecture's results table;
//! - [`calibration`]: joint-angle offsets from IMU and feet-flat,
//!   feet-parallel constraints;
//! - [`placement_calibration`]: joint-angle offsets from a logged base
//!   pose and known contact placements;
//! - [`log`]: the JSON log format and filtered differentiation;
//! - [`synthetic`]: a "true" humanoid and constraint-consistent excitation
//!   with both feet held, for validation;
//! - [`rig`]: the same for any floating-base robot and contacts (base
//!   sway, free joints within limits, contact chains by inverse
//!   kinematics, offsets and noise levels as options);
//! - [`urdf_write`]: the identified inertials written back into the URDF.

#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod calibration;
pub mod estimate;
pub mod log;
pub mod partial;
pub mod placement_calibration;
pub mod regressor;
pub mod rig;
pub mod synthetic;
pub mod urdf_write;

/// Why an identification step failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IdentifyError {
    /// A vector or matrix has the wrong size.
    #[error("{what}: expected length {expected}, got {got}")]
    Length {
        /// What was checked.
        what: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A non-finite number in the input or a result.
    #[error("non-finite value in {0}")]
    NonFinite(String),
    /// The model has no free-flyer base at body 0.
    #[error("model {0} has no floating base: identification needs the free-flyer rows")]
    NotFloatingBase(String),
    /// A frame name is unknown.
    #[error("model {model} has no frame named {frame}")]
    UnknownFrame {
        /// Robot name.
        model: String,
        /// Requested frame.
        frame: String,
    },
    /// Nothing left to identify from (no rows or no parameters).
    #[error("empty problem: {0}")]
    Empty(String),
    /// An option is out of range.
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// A linear-algebra step failed.
    #[error("linear algebra: {0}")]
    LinearAlgebra(String),
    /// A log file is unreadable or inconsistent.
    #[error("log {file}: {reason}")]
    Log {
        /// The file (or source name).
        file: String,
        /// What is wrong, naming the sample.
        reason: String,
    },
    /// A URDF element could not be read or written.
    #[error("URDF {file}: {element}: {reason}")]
    Urdf {
        /// The file.
        file: String,
        /// The element.
        element: String,
        /// What is wrong.
        reason: String,
    },
    /// Generating synthetic data failed.
    #[error("synthetic data: {0}")]
    Synthetic(String),
}

impl From<tauforge_linalg::LinalgError> for IdentifyError {
    fn from(e: tauforge_linalg::LinalgError) -> Self {
        IdentifyError::LinearAlgebra(e.to_string())
    }
}

pub(crate) fn check_len(what: &str, x: &[f64], expected: usize) -> Result<(), IdentifyError> {
    if x.len() != expected {
        return Err(IdentifyError::Length {
            what: what.to_string(),
            expected,
            got: x.len(),
        });
    }
    if !x.iter().all(|v| v.is_finite()) {
        return Err(IdentifyError::NonFinite(what.to_string()));
    }
    Ok(())
}
