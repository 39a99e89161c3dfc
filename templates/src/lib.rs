//! Robot dynamics emitted by tauforge.
//!
//! Straight-line, fixed-size functions specialised to one robot, verified
//! bit for bit against the tauforge engine (`tests/equivalence.rs`).
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

include!(concat!(env!("OUT_DIR"), "/robot.rs"));
