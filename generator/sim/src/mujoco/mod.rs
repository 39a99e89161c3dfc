//! The MuJoCo backend (feature `mujoco`; docs/mujoco.md): MuJoCo 3.17.0
//! through mujoco-rs 7.0.0 on the MJCF of [`crate::mjcf`].
//!
//! [`backend`] (MuJoCo driven by a controller tick with a zero-order
//! hold) and [`push`] (the push scenarios on it, with the physical fall
//! criteria).

pub mod backend;
pub mod push;
