//! tauforge: URDF → robot model → generic dynamics engine → trace → emitted
//! `no_std` crate.
//!
//! This is the crate a firmware project's `build.rs` depends on (see
//! [`Config`]); the simulator (`tauforge-sim`), identification
//! (`tauforge-identify`) and the `tauforge` binary (`tauforge-cli`) sit
//! beside and on top of it, and the generic offline linear algebra is
//! `tauforge-linalg`. Its modules, in the order data flows:
//! - [`model`]: the immutable kinematic tree, built from a URDF;
//! - [`engine`]: the reference dynamics algorithms (RNEA, CRBA, CoM,
//!   centroidal momentum, Jacobians, contact-constrained dynamics), generic
//!   over [`tauforge_runtime::Scalar`] so that `f32`, `f64` and the symbolic
//!   tracer run the very same code;
//! - [`trace`]: the symbolic scalar the engine runs on to record a
//!   straight-line program;
//! - [`emit`]: that program as Rust, and the emitted crate around it;
//! - [`control`]: whole-body LQR / LQR-momentum design and gain schedules
//!   (Mason, Righetti & Schaal 2014);
//! - [`reduce`]: automatic model reduction (Yamane 2012): `k`-DoF models
//!   from the constrained inverse inertia `Φ₀`, their stiffness and LQR;
//! - [`config`]: what to generate ([`Config`], the TOML schema) and the
//!   pipeline design → trace → emit → write;
//! - [`verify`]: the bit-for-bit comparison the emitted crates' tests run;
//! - [`rng`]: the seeded SplitMix64 of the stiffness fit, the simulator's
//!   noise and the synthetic identification data;
//! - [`testdata`]: where tests find example-robot-data (missing: a failure
//!   in CI, a printed skip elsewhere).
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

pub mod config;
pub mod control;
pub mod emit;
pub mod engine;
pub mod model;
pub mod reduce;
pub mod rng;
pub mod testdata;
pub mod trace;
pub mod verify;

pub use config::Config;
pub use emit::ScalarType;
