//! tauforge: URDF → robot model → generic dynamics engine → trace → emitted
//! `no_std` crate.
//!
//! This crate is the library behind the `tauforge` binary:
//! - [`model`]: the immutable kinematic tree, built from a URDF;
//! - [`engine`]: the reference dynamics algorithms (RNEA, CRBA, CoM,
//!   centroidal momentum, Jacobians, contact-constrained dynamics), generic
//!   over [`tauforge_runtime::Scalar`] so that `f32`, `f64` and the symbolic
//!   tracer run the very same code;
//! - [`reduce`]: automatic model reduction (Yamane 2012): `k`-DoF models
//!   from the constrained inverse inertia `Φ₀`, their stiffness and LQR.
//! - [`identify`]: inertial-parameter identification from logged data
//!   (Yamane 2011).
//!
//! ```no_run
//! use tauforge::model::urdf::{load, LoadOptions};
//! use tauforge::engine::{Data, rnea::rnea};
//! let model = load("examples/robots/humanoid38.urdf", &LoadOptions::default()).unwrap();
//! let mut data = Data::<f64>::new(&model);
//! let q = model.neutral();
//! let v = vec![0.0; model.nv];
//! let a = vec![0.0; model.nv];
//! let tau = rnea(&model, &mut data, &q, &v, &a);
//! println!("{tau:?}");
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod cli;
pub mod config;
pub mod control;
pub mod emit;
pub mod engine;
pub mod identify;
pub mod model;
pub mod reduce;
pub mod sim;
pub mod trace;
pub mod verify;

pub use config::Config;
pub use emit::ScalarType;
