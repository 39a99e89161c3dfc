//! The target floating-point types a graph is recorded in, and the one
//! definition of what each operation computes.
//!
//! Constant folding (at record time) and the interpreter (at evaluation
//! time) both go through [`apply_bin`] and [`apply_un`], which call the
//! runtime's `Scalar` impls of `f32` / `f64`. So a folded constant, an
//! interpreted node and the numeric engine run literally the same code for
//! each operation, and cannot drift apart.

use super::ops::{BinOp, UnOp};
use core::fmt::Debug;
use tauforge_runtime::Scalar;

/// The floating-point type a graph is recorded in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Precision {
    /// IEEE binary32.
    F32,
    /// IEEE binary64.
    F64,
}

impl Precision {
    /// The Rust type name, `"f32"` or `"f64"` (handy for an emitter).
    pub fn type_name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        }
    }

    /// Rounds a model constant into this precision, exactly as
    /// `Scalar::from_f64` does (`x as f32` for [`Precision::F32`]), and
    /// returns it widened back to `f64` (exact, since every `f32` is an
    /// `f64`). This is how constants are stored in a graph.
    pub fn round(self, x: f64) -> f64 {
        match self {
            Precision::F32 => <f32 as Scalar>::from_f64(x) as f64,
            Precision::F64 => x,
        }
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// `f32` or `f64`: a type a graph can be recorded in and evaluated in.
///
/// Graph constants are stored as `f64` values that are exactly
/// representable in the recording type, so the conversions here are exact.
pub trait TraceFloat: Scalar + PartialEq + Debug + Default + Send + Sync + 'static + sealed::Sealed {
    /// The matching [`Precision`].
    const PRECISION: Precision;
    /// A stored constant as `Self`. Exact for values produced by
    /// [`Precision::round`] with `Self::PRECISION`.
    fn from_stored(x: f64) -> Self;
    /// Widens to `f64`, exactly.
    fn to_stored(self) -> f64;
    /// The IEEE bit pattern, zero-extended to 64 bits.
    fn bits(self) -> u64;
    /// True for ±0.
    fn is_zero(self) -> bool;
    /// True for NaN.
    fn is_nan(self) -> bool;
}

impl TraceFloat for f64 {
    const PRECISION: Precision = Precision::F64;
    #[inline(always)]
    fn from_stored(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_stored(self) -> f64 {
        self
    }
    #[inline(always)]
    fn bits(self) -> u64 {
        self.to_bits()
    }
    #[inline(always)]
    fn is_zero(self) -> bool {
        self == 0.0
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
}

impl TraceFloat for f32 {
    const PRECISION: Precision = Precision::F32;
    #[inline(always)]
    fn from_stored(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_stored(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn bits(self) -> u64 {
        self.to_bits() as u64
    }
    #[inline(always)]
    fn is_zero(self) -> bool {
        self == 0.0
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
}

/// One binary operation in `F`: a single IEEE operation, never fused.
#[inline(always)]
pub fn apply_bin<F: TraceFloat>(op: BinOp, a: F, b: F) -> F {
    match op {
        BinOp::Add => a + b,
        BinOp::Sub => a - b,
        BinOp::Mul => a * b,
        BinOp::Div => a / b,
    }
}

/// One unary operation in `F`; transcendentals through the runtime's
/// `Scalar` impl, i.e. `libm`, as the numeric engine does.
#[inline(always)]
pub fn apply_un<F: TraceFloat>(op: UnOp, a: F) -> F {
    match op {
        UnOp::Neg => -a,
        UnOp::Sqrt => Scalar::sqrt(a),
        UnOp::Sin => Scalar::sin(a),
        UnOp::Cos => Scalar::cos(a),
        UnOp::SinOfSinCos => Scalar::sin_cos(a).0,
        UnOp::CosOfSinCos => Scalar::sin_cos(a).1,
    }
}

/// Folds a binary operation on two stored constants in precision `p`.
pub(crate) fn fold_bin(p: Precision, op: BinOp, a: f64, b: f64) -> f64 {
    match p {
        Precision::F64 => apply_bin::<f64>(op, a, b),
        Precision::F32 => apply_bin::<f32>(op, a as f32, b as f32) as f64,
    }
}

/// Folds a unary operation on a stored constant in precision `p`.
pub(crate) fn fold_un(p: Precision, op: UnOp, a: f64) -> f64 {
    match p {
        Precision::F64 => apply_un::<f64>(op, a),
        Precision::F32 => apply_un::<f32>(op, a as f32) as f64,
    }
}
