//! The MuJoCo backend (feature `mujoco`; docs/mujoco.md): MuJoCo 3.17.0
//! through mujoco-rs 7.0.0 on the MJCF of [`crate::mjcf`].
//!
//! [`backend`] (MuJoCo driven by a controller tick with a zero-order
//! hold), [`push`] (the push scenarios on it, with the physical fall
//! criteria) and [`table`] (the push table on MuJoCo, side by side with
//! the in-house one).

pub mod backend;
pub mod push;
pub mod table;
