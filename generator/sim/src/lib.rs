//! tauforge-sim: the nonlinear simulator, the scenarios of Mason, Righetti
//! & Schaal 2014 (pushes, squat, pose change, contact switch), the
//! push-recovery benchmark, the figures, and the host-side QP torque map of
//! the reduced controllers (Yamane 2012). It runs on the `tauforge` engine
//! and never feeds back into it: nothing in `tauforge` depends on this.
//!
//! One algorithm per file, each with tests of the same name:
//! [`contact`] (compliant sole-corner contact with Coulomb friction),
//! [`integrator`] (full floating-base dynamics, semi-implicit Euler on the
//! manifold, controller at 1 kHz with a zero-order hold), [`controllers`]
//! (the policies under test), [`f32_law`] (the LQR tick in f32 in the
//! f64 loop), [`f32_tick`] (it against f64), [`scenario`] (pushes, outcome detector,
//! bisection, capture-point bound), [`benchmark`] (the results table),
//! [`reference`] (consistent reference poses by whole-body IK),
//! [`feedforward`] (inverse dynamics of a reference with contacts),
//! [`tracking`] (the gain table tracking a time-varying reference),
//! [`squat`] (Mason 2014 Fig. 6), [`pose_change`] (a move to a new
//! nominal pose), [`contact_switch`] (double → single → double support),
//! [`qp`] (the QP torque map), [`plots`], [`heatmap`] and [`figures`]
//! (the PNGs of the benchmark, the gain tables and the reduced modes),
//! [`mjcf`] (the robot as a MuJoCo model) and, with the `mujoco` feature,
//! `mujoco` (the controllers and pushes on MuJoCo 3.17.0).
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod benchmark;
pub mod contact;
pub mod contact_switch;
pub mod controllers;
pub mod crate_figures;
pub mod f32_law;
pub mod f32_tick;
pub mod feedforward;
pub mod figures;
pub mod heatmap;
pub mod integrator;
pub mod mjcf;
#[cfg(feature = "mujoco")]
pub mod mujoco;
pub mod plots;
pub mod pose_change;
pub mod qp;
pub mod reference;
pub mod scenario;
pub mod squat;
pub mod tracking;
