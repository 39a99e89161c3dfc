//! The nonlinear simulator and the push-recovery benchmark (issue 6).
//!
//! One algorithm per file, each with tests of the same name:
//! [`contact`] (compliant sole-corner contact with Coulomb friction),
//! [`integrator`] (full floating-base dynamics, semi-implicit Euler on the
//! manifold, controller at 1 kHz with a zero-order hold), [`controllers`]
//! (the policies under test), [`scenario`] (pushes, outcome detector,
//! bisection, capture-point bound), [`benchmark`] (the results table),
//! [`reference`] (consistent reference poses by whole-body IK),
//! [`feedforward`] (inverse dynamics of a reference with contacts),
//! [`tracking`] (the gain table tracking a time-varying reference),
//! [`squat`] (Mason 2014 Fig. 6), [`pose_change`] (a move to a new
//! nominal pose), [`contact_switch`] (double → single → double support).

pub mod benchmark;
pub mod contact;
pub mod contact_switch;
pub mod controllers;
pub mod feedforward;
pub mod integrator;
pub mod plots;
pub mod pose_change;
pub mod reference;
pub mod scenario;
pub mod squat;
pub mod tracking;
