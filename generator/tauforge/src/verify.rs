//! Bit-for-bit verification of emitted code against the engine.
//!
//! *Equivalent* means `to_bits()` equal for every output, given the same
//! finite input and scalar type, with no inf or NaN in the intermediates;
//! the only differences allowed are the sign of an exact zero and the sign
//! or payload of a NaN. A [`Tally`] counts compared values, zero-sign
//! differences and mismatches; anything else fails.
//!
//! From finite inputs a NaN or infinite output can only come from a NaN or
//! inf intermediate, which is outside the definition: [`Tally::compare`]
//! counts such a value as `non_finite` and fails the check even when both
//! sides agree (otherwise a function that returns NaN everywhere would
//! pass). Deliberately non-finite inputs (the fault cases of the controller
//! and the safe-output tests) go through [`Tally::compare_bad_input`],
//! where both sides NaN is the allowed NaN difference and an infinity must
//! have the same bits.
//!
//! An emitted crate's tests (`equivalence/tests/equivalence.rs` of its
//! companion crate) use this module through the companion's `tauforge`
//! dev-dependency, with [`Spec::from_manifest`] reading the robot it was
//! generated from out of the companion's `Cargo.toml`.

use crate::model::urdf::{load, LoadOptions};
use crate::model::Model;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The board-run input generator, shared with the firmware crates.
#[allow(missing_docs, clippy::all)]
pub mod inputs {
    include!("../../../targets/inputs.rs");
}

/// A float whose bits can be compared.
pub trait Bits: Copy {
    /// The IEEE bits, widened to u64.
    fn bits(self) -> u64;
    /// True for ±0.
    fn is_zero(self) -> bool;
    /// True for NaN.
    fn is_nan(self) -> bool;
    /// As f64, for messages.
    fn as_f64(self) -> f64;
}

impl Bits for f64 {
    fn bits(self) -> u64 {
        self.to_bits()
    }
    fn is_zero(self) -> bool {
        self == 0.0
    }
    fn is_nan(self) -> bool {
        self.is_nan()
    }
    fn as_f64(self) -> f64 {
        self
    }
}

impl Bits for f32 {
    fn bits(self) -> u64 {
        self.to_bits() as u64
    }
    fn is_zero(self) -> bool {
        self == 0.0
    }
    fn is_nan(self) -> bool {
        self.is_nan()
    }
    fn as_f64(self) -> f64 {
        self as f64
    }
}

/// Per-function counts of a comparison run.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Count {
    /// Values compared.
    pub values: u64,
    /// Values equal except for the sign of an exact zero.
    pub zero_sign: u64,
    /// Values that are both NaN, from deliberately non-finite inputs
    /// ([`Tally::compare_bad_input`]; allowed).
    pub both_nan: u64,
    /// NaN or infinite values from finite inputs ([`Tally::compare`]), on
    /// either side: a NaN or inf intermediate, outside the definition of
    /// equivalence, so a failure.
    pub non_finite: u64,
    /// Values that differ otherwise: a failure.
    pub mismatches: u64,
}

/// Comparison results, by function name.
#[derive(Clone, Debug, Default)]
pub struct Tally {
    /// Counts per function.
    pub counts: BTreeMap<String, Count>,
    /// The first few mismatches, for the failure message.
    pub first_mismatches: Vec<String>,
}

impl Tally {
    /// Compares `generated` with `engine` value by value, for an output of
    /// finite inputs: bits equal or both an exact zero; a NaN or infinity on
    /// either side fails (`non_finite`).
    pub fn compare<T: Bits>(&mut self, function: &str, sample: usize, generated: &[T], engine: &[T]) {
        self.compare_with(function, sample, generated, engine, false);
    }

    /// As [`Tally::compare`], for an output of deliberately non-finite
    /// inputs: both sides NaN is allowed (counted in `both_nan`), an
    /// infinity must have the same bits on both sides.
    pub fn compare_bad_input<T: Bits>(&mut self, function: &str, sample: usize, generated: &[T], engine: &[T]) {
        self.compare_with(function, sample, generated, engine, true);
    }

    fn compare_with<T: Bits>(&mut self, function: &str, sample: usize, generated: &[T], engine: &[T], bad_input: bool) {
        let c = self.counts.entry(function.to_string()).or_default();
        if generated.len() != engine.len() {
            c.mismatches += 1;
            self.first_mismatches.push(format!(
                "{function}: sample {sample}: {} values generated, {} from the engine",
                generated.len(),
                engine.len()
            ));
            return;
        }
        for (k, (g, e)) in generated.iter().zip(engine).enumerate() {
            c.values += 1;
            let finite = g.as_f64().is_finite() && e.as_f64().is_finite();
            let why = if !finite && !bad_input {
                c.non_finite += 1;
                "non-finite output from finite inputs (a NaN or inf intermediate)"
            } else if g.bits() == e.bits() {
                continue;
            } else if g.is_zero() && e.is_zero() {
                c.zero_sign += 1;
                continue;
            } else if g.is_nan() && e.is_nan() {
                c.both_nan += 1;
                continue;
            } else {
                c.mismatches += 1;
                "differ"
            };
            if self.first_mismatches.len() < 10 {
                self.first_mismatches.push(format!(
                    "{function}: sample {sample}, element {k}: {why}: generated {:e} ({:#x}), engine {:e} ({:#x})",
                    g.as_f64(),
                    g.bits(),
                    e.as_f64(),
                    e.bits()
                ));
            }
        }
    }

    /// Total failures: mismatches and non-finite values from finite inputs.
    pub fn mismatches(&self) -> u64 {
        self.counts.values().map(|c| c.mismatches + c.non_finite).sum()
    }

    /// A table of the counts.
    pub fn report(&self) -> String {
        let mut s = format!(
            "{:<32} {:>12} {:>10} {:>9} {:>10} {:>10}\n",
            "function", "values", "zero-sign", "both-NaN", "non-finite", "mismatch"
        );
        for (f, c) in &self.counts {
            s += &format!(
                "{:<32} {:>12} {:>10} {:>9} {:>10} {:>10}\n",
                f, c.values, c.zero_sign, c.both_nan, c.non_finite, c.mismatches
            );
        }
        s
    }

    /// `Err` with the report and first mismatches unless every value is
    /// equivalent.
    pub fn check(&self) -> Result<(), String> {
        if self.mismatches() == 0 && !self.counts.is_empty() {
            Ok(())
        } else {
            Err(format!(
                "not bit-for-bit equivalent:\n{}{}",
                self.report(),
                self.first_mismatches.join("\n")
            ))
        }
    }
}

/// What an emitted crate was generated from, as recorded in its
/// `Cargo.toml` under `[package.metadata.tauforge]`.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
pub struct Spec {
    /// The URDF (absolute, or relative to the manifest's directory).
    pub urdf: PathBuf,
    /// Fixed base.
    #[serde(default)]
    pub fixed_base: bool,
    /// Mimic coupling.
    #[serde(default)]
    pub couple_mimic: bool,
    /// Lenient loading ([`LoadOptions::lenient`]).
    #[serde(default)]
    pub lenient: bool,
    /// "f32" or "f64".
    pub scalar: String,
    /// Frames with a `frame_placement_*` function.
    #[serde(default)]
    pub frames: Vec<String>,
    /// The controller config (TOML), for crates with a controller.
    #[serde(default)]
    pub config: Option<PathBuf>,
}

#[derive(serde::Deserialize)]
struct Manifest {
    package: Package,
}
#[derive(serde::Deserialize)]
struct Package {
    metadata: Metadata,
}
#[derive(serde::Deserialize)]
struct Metadata {
    tauforge: Spec,
}

impl Spec {
    /// Reads the spec from a `Cargo.toml`'s text; relative paths are taken
    /// from `manifest_dir`.
    pub fn from_manifest(manifest: &str, manifest_dir: &Path) -> Result<Spec, String> {
        let m: Manifest =
            toml::from_str(manifest).map_err(|e| format!("Cargo.toml: [package.metadata.tauforge]: {e}"))?;
        let mut spec = m.package.metadata.tauforge;
        if spec.urdf.is_relative() {
            spec.urdf = manifest_dir.join(&spec.urdf);
        }
        if let Some(c) = &spec.config {
            if c.is_relative() {
                spec.config = Some(manifest_dir.join(c));
            }
        }
        Ok(spec)
    }

    /// Designs the controller of the crate's config (`config` in the
    /// metadata) for `model`, as the generator did.
    pub fn design_controller(&self, model: &Model) -> Result<crate::config::Controller, String> {
        let path = self
            .config
            .as_ref()
            .ok_or("[package.metadata.tauforge] has no `config`: this crate has no controller")?;
        let config = crate::config::Config::from_toml_file(path).map_err(|e| e.to_string())?;
        config
            .design_controller(model)
            .map_err(|e| e.to_string())?
            .ok_or_else(|| format!("{}: no [controller] table", path.display()))
    }

    /// Loads the robot the crate was generated from.
    pub fn load_model(&self) -> Result<Model, String> {
        let opts = LoadOptions::from_flags(self.fixed_base, self.couple_mimic, self.lenient);
        load(&self.urdf, &opts).map_err(|e| e.to_string())
    }
}

/// Checks that `crate_dir/tauforge-runtime/` (the copy of the runtime an
/// emitted crate with a controller builds with) is file for file the
/// runtime this engine was built with, which the companion `equivalence/`
/// compiles the crate against: otherwise its tests would not test the code
/// a firmware runs. The error names the first file that differs.
pub fn check_vendored_runtime(crate_dir: &Path) -> Result<(), String> {
    let dir = crate_dir.join("tauforge-runtime");
    let expected = crate::emit::krate::vendored_runtime().map_err(|e| e.to_string())?;
    for (path, text) in &expected {
        let file = dir.join(path);
        match std::fs::read_to_string(&file) {
            Ok(found) if found == *text => {}
            Ok(_) => {
                return Err(format!(
                    "{}: differs from the runtime of the engine these tests use (tauforge {}): regenerate the crate \
                     with this engine, or point equivalence/Cargo.toml at the tauforge checkout that generated it",
                    file.display(),
                    crate::emit::module::VERSION
                ))
            }
            Err(e) => return Err(format!("{}: {e}", file.display())),
        }
    }
    Ok(())
}

/// Seeded random states (q, v, a) in f64: base position and joints in
/// [−1, 1), a unit quaternion, v and a in [−1, 1) — the board-run draw
/// order of [`inputs`], for any number of samples.
pub struct States {
    rng: inputs::XorShift64,
    floating: bool,
    nq: usize,
    nv: usize,
}

impl States {
    /// A generator for `model`.
    pub fn new(model: &Model, seed: u64) -> Self {
        States {
            rng: inputs::XorShift64::new(seed),
            floating: model.base == crate::model::BaseKind::Floating,
            nq: model.nq,
            nv: model.nv,
        }
    }

    /// The next state, in f64.
    pub fn next_f64(&mut self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (mut q, mut v, mut a) = (vec![0.0; self.nq], vec![0.0; self.nv], vec![0.0; self.nv]);
        inputs::fill_f64(&mut self.rng, self.floating, &mut q, &mut v, &mut a);
        (q, v, a)
    }

    /// The next state, in f32.
    pub fn next_f32(&mut self) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
        let (mut q, mut v, mut a) = (vec![0.0; self.nq], vec![0.0; self.nv], vec![0.0; self.nv]);
        inputs::fill_f32(&mut self.rng, self.floating, &mut q, &mut v, &mut a);
        (q, v, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verify_tally_allows_only_zero_sign() {
        let mut t = Tally::default();
        t.compare("f", 0, &[0.0f64, 1.0], &[-0.0f64, 1.0]);
        assert!(t.check().is_ok());
        assert_eq!(t.counts["f"].zero_sign, 1);
        t.compare("g", 0, &[1.0f32], &[f32::from_bits(1.0f32.to_bits() + 1)]);
        assert!(t.check().is_err());
    }

    /// A function that returns NaN (or inf) for every finite input is not
    /// equivalent to anything, itself included.
    #[test]
    fn verify_tally_fails_an_all_nan_function() {
        for bad in [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut t = Tally::default();
            for s in 0..100 {
                t.compare("all_nan", s, &[bad; 3], &[bad; 3]);
            }
            assert_eq!(t.counts["all_nan"].non_finite, 300, "{bad}");
            let e = t.check().unwrap_err();
            assert!(e.contains("non-finite output from finite inputs"), "{e}");
        }
        // One NaN among finite values fails too, in f32.
        let mut t = Tally::default();
        t.compare("f", 0, &[1.0f32, f32::NAN], &[1.0f32, f32::NAN]);
        assert!(t.check().is_err());
    }

    /// Deliberately non-finite inputs: NaN on both sides (any sign or
    /// payload) is allowed, infinities must match, a NaN against a number
    /// fails.
    #[test]
    fn verify_tally_bad_input_allows_both_nan_only() {
        let mut t = Tally::default();
        t.compare_bad_input(
            "f",
            0,
            &[f64::NAN, f64::INFINITY, 0.0],
            &[-f64::NAN, f64::INFINITY, -0.0],
        );
        assert!(t.check().is_ok(), "{:?}", t.check());
        assert_eq!((t.counts["f"].both_nan, t.counts["f"].zero_sign), (1, 1));
        t.compare_bad_input("g", 0, &[f64::NAN], &[0.0]);
        assert!(t.check().is_err());
        let mut t = Tally::default();
        t.compare_bad_input("h", 0, &[f64::INFINITY], &[f64::NEG_INFINITY]);
        assert!(t.check().is_err());
    }
}
