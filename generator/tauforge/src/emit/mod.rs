//! The emitter: traced [`Program`]s → a `no_std` Rust module and crate.
//!
//! - [`ir`]: the straight-line program handed over by the tracer;
//! - [`rust`]: one program → one Rust function (`quote`);
//! - [`module`]: the whole module (constants, names, limits, functions),
//!   formatted with `prettyplease`;
//! - [`krate`]: the complete crate around it, from the hand-written parts
//!   in `templates/`.

pub mod controller;
pub mod ir;
pub mod krate;
pub mod module;
pub mod names;
mod pairs;
pub mod programs;
pub mod reduced;
pub mod rust;

pub use ir::{Op, OpCounts, Program, Shape};

/// Scalar type of the emitted code.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ScalarType {
    /// `f32`, checked against the engine run in f32.
    F32,
    /// `f64` (the default).
    #[default]
    F64,
}

impl ScalarType {
    /// `"f32"` or `"f64"`.
    pub fn as_str(&self) -> &'static str {
        match self {
            ScalarType::F32 => "f32",
            ScalarType::F64 => "f64",
        }
    }
}

impl std::str::FromStr for ScalarType {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "f32" => Ok(ScalarType::F32),
            "f64" => Ok(ScalarType::F64),
            other => Err(format!("scalar must be \"f32\" or \"f64\", not \"{other}\"")),
        }
    }
}
