//! [`Real`]: the extra operations the control tick needs on top of
//! [`Scalar`], for the two IEEE types only.
//!
//! `Scalar` is also implemented by the generator's symbolic tracer, so it
//! must not grow required methods; the tick needs comparisons and a few
//! more functions, and it only ever runs on `f32` and `f64`, so they live in
//! this separate trait. Same rules as `Scalar`: transcendentals come from
//! `libm` (never `std`), nothing is fused or reassociated.

use crate::Scalar;

/// A real IEEE type the control tick runs on: `f32` or `f64`.
pub trait Real: Scalar + PartialOrd {
    /// Four-quadrant arctangent of `self / x` (`self` is y), in [−π, π],
    /// from `libm`.
    fn atan2(self, x: Self) -> Self;
    /// Absolute value (`libm::fabs`).
    fn abs(self) -> Self;
    /// True unless NaN or ±∞.
    fn is_finite(self) -> bool;
    /// IEEE minNum (`libm::fmin`): the smaller value; a NaN operand is
    /// ignored.
    fn min(self, other: Self) -> Self;
    /// IEEE maxNum (`libm::fmax`): the larger value; a NaN operand is
    /// ignored.
    fn max(self, other: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        libm::atan2(self, x)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        libm::fabs(self)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        libm::fmin(self, other)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        libm::fmax(self, other)
    }
}

impl Real for f32 {
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        libm::atan2f(self, x)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        libm::fabsf(self)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        libm::fminf(self, other)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        libm::fmaxf(self, other)
    }
}

/// True when every element is finite.
#[inline]
pub(crate) fn all_finite<T: Real>(xs: &[T]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_atan2_is_libm() {
        let (y, x) = (0.3f64, -0.8f64);
        assert_eq!(Real::atan2(y, x).to_bits(), libm::atan2(y, x).to_bits());
        assert_eq!(
            Real::atan2(0.3f32, -0.8f32).to_bits(),
            libm::atan2f(0.3, -0.8).to_bits()
        );
    }

    #[test]
    fn real_abs_min_max_is_finite() {
        assert_eq!(Real::abs(-2.5f64), 2.5);
        assert_eq!(Real::abs(-2.5f32), 2.5);
        assert_eq!(Real::min(1.0f64, f64::NAN), 1.0);
        assert_eq!(Real::max(f32::NAN, -1.0f32), -1.0);
        assert_eq!(Real::min(-1.0f32, 2.0), -1.0);
        assert_eq!(Real::max(-1.0f64, 2.0), 2.0);
        assert!(Real::is_finite(1.0f64));
        assert!(!Real::is_finite(f64::INFINITY));
        assert!(!Real::is_finite(f32::NAN));
        assert!(all_finite(&[1.0f32, 2.0]));
        assert!(!all_finite(&[1.0f64, f64::NEG_INFINITY]));
    }
}
