//! The scalar abstraction the engine is generic over.
//!
//! Bit-for-bit rules (see docs/conventions.md):
//! - transcendental functions come from the `libm` crate, never from `std`,
//!   because glibc and `libm` differ by one ulp on a few percent of inputs;
//! - no operation is fused (`mul_add` is never called) or reassociated;
//! - `from_f64` is the single point where a model constant (parsed once to
//!   `f64` from the URDF) becomes a `T`. For `f32` it is the IEEE
//!   round-to-nearest conversion `x as f32`.

use core::fmt::Debug;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// A real number type the dynamics engine can run on.
///
/// Implementations must be plain IEEE arithmetic (or a faithful recording of
/// it): `a + b` is one rounded addition, and so on.
pub trait Scalar:
    Copy + Debug + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// Converts a model constant. The one documented cast point.
    fn from_f64(x: f64) -> Self;
    /// Additive identity.
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
    /// Multiplicative identity.
    fn one() -> Self {
        Self::from_f64(1.0)
    }
    /// Square root (correctly rounded in IEEE, so `libm` and hardware agree).
    fn sqrt(self) -> Self;
    /// Sine, from `libm`.
    fn sin(self) -> Self;
    /// Cosine, from `libm`.
    fn cos(self) -> Self;
    /// Sine and cosine of the same argument in one call, from `libm`'s
    /// `sincos`: one argument reduction instead of two. Its own operation,
    /// not `(self.sin(), self.cos())`, so the engine and the code emitted
    /// from a recording of it call the same function.
    fn sin_cos(self) -> (Self, Self);
    /// Best-effort conversion back to `f64`, for reports and tests. A
    /// symbolic scalar that is not a constant returns `None`.
    fn to_f64(self) -> Option<f64>;
}

impl Scalar for f64 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn zero() -> Self {
        0.0
    }
    #[inline(always)]
    fn one() -> Self {
        1.0
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        libm::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        libm::cos(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        libm::sincos(self)
    }
    #[inline(always)]
    fn to_f64(self) -> Option<f64> {
        Some(self)
    }
}

impl Scalar for f32 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn zero() -> Self {
        0.0
    }
    #[inline(always)]
    fn one() -> Self {
        1.0
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        libm::sqrtf(self)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        libm::sinf(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        libm::cosf(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        libm::sincosf(self)
    }
    #[inline(always)]
    fn to_f64(self) -> Option<f64> {
        Some(self as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn generic_hypot<T: Scalar>(a: T, b: T) -> T {
        (a * a + b * b).sqrt()
    }

    #[test]
    fn scalar_f64_and_f32_run_the_same_generic_code() {
        assert_eq!(generic_hypot(3.0f64, 4.0), 5.0);
        assert_eq!(generic_hypot(3.0f32, 4.0), 5.0);
    }

    #[test]
    fn scalar_transcendentals_are_libm() {
        let x = 0.7f64;
        assert_eq!(Scalar::sin(x).to_bits(), libm::sin(x).to_bits());
        assert_eq!(Scalar::cos(0.7f32).to_bits(), libm::cosf(0.7).to_bits());
        let (s, c) = Scalar::sin_cos(x);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (libm::sincos(x).0.to_bits(), libm::sincos(x).1.to_bits())
        );
        let (s, c) = Scalar::sin_cos(0.7f32);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (libm::sincosf(0.7).0.to_bits(), libm::sincosf(0.7).1.to_bits())
        );
    }
}
