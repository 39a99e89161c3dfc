//! [`Config`]: what to generate, shared by `build.rs`, the CLI and TOML
//! config files (one plain struct, so they cannot drift apart).
//!
//! In a `build.rs`, in the style of prost-build:
//!
//! ```no_run
//! fn main() -> Result<(), Box<dyn std::error::Error>> {
//!     tauforge::Config::new("robots/humanoid38.urdf")
//!         .scalar(tauforge::ScalarType::F32)
//!         .frames(["l_sole", "r_sole"])
//!         .compile()?; // writes $OUT_DIR/humanoid38.rs
//!     Ok(())
//! }
//! ```
//!
//! and in the crate: `mod robot { include!(concat!(env!("OUT_DIR"), "/humanoid38.rs")); }`
//! (the crate needs `libm = "0.2"`). Every key of a TOML config has a
//! setter of its name, the controller tables included ([`Config::contact`],
//! [`Config::contact_set`], [`Config::pose`], [`Config::controller`],
//! [`Config::reduced`]; their entries are built by [`tables::ContactSpec::flat`],
//! [`tables::PoseSpec::new`], …).

pub mod error;
pub mod pipeline;
pub mod report;
pub mod schema;
pub mod tables;

pub use error::GenerateError;
pub use pipeline::{write_bytes_if_changed, write_file_if_changed, Controller, Generated};
pub use schema::Config;
