//! `no_std` kernels shared by the tauforge engine and the crates it emits.
//!
//! The [`Scalar`] trait is the contract between the generic dynamics engine
//! (in the `tauforge` crate) and the number types it runs on: `f32`, `f64`
//! and the symbolic tracer. Everything the engine does to a number goes
//! through this trait, so the tracer sees every operation in the order the
//! engine performs it.
//!
//! [`control`] is the control tick τ = τ₀ − K·x (chart, gain-table lookup,
//! interpolation, saturation, safe torque off) that the engine side and the
//! emitted crates both call, on [`Real`] (`f32`/`f64`) only.
//!
//! [`rotation`] is the quaternion → rotation matrix both sides use.
#![no_std]
#![deny(missing_docs)]
#![forbid(unsafe_code)]

#[cfg(test)]
extern crate std;

pub mod control;
pub mod rotation;
pub mod scalar;

pub use control::Real;
pub use scalar::Scalar;
