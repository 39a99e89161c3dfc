//! The reference dynamics engine, generic over [`Scalar`].
//!
//! One algorithm per file, each with tests of the same name:
//! [`kinematics`] (forward kinematics and frames), [`rnea`] (inverse
//! dynamics, nonlinear effects, gravity), [`crba`] (mass matrix), [`com`]
//! (centre of mass), [`centroidal`] (A_G), [`jacobian`] (frame Jacobians),
//! [`contact`] (contact Jacobians and drift), [`constrained`] (Mason 2014
//! contact-constrained dynamics, f64).
//!
//! Everything but [`constrained`] is generic over [`Scalar`] and branches
//! only on model constants, never on scalar values, so the symbolic tracer
//! records exactly the operations the numeric engine performs.

pub mod centroidal;
pub mod com;
pub mod configuration;
pub mod constrained;
pub mod contact;
pub mod crba;
pub mod data;
pub mod jacobian;
pub mod joint;
pub mod kinematics;
pub mod rnea;
pub mod spatial;

pub use data::Data;
pub use tauforge_runtime::Scalar;
