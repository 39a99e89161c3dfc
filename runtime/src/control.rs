//! The control tick τ = τ₀ − K·x, shared by the engine (host, `f64`/`f32`)
//! and the emitted crates (board).
//!
//! Both sides call this same generic code on the same IEEE type, so their
//! torques are bit-for-bit equal by construction: no `std` math (only
//! `libm` through [`Real`] and [`Scalar`](crate::Scalar)), no fused or
//! reassociated operations, and every sum is a plain left-to-right loop.
//!
//! # Conventions
//!
//! The configuration `q` (dim NQ) and velocity `v` (dim NV) are laid out by
//! a [`Coord`] slice, one element per joint in `q` order:
//!
//! | [`Coord`]            | `q` part                     | `v` part                    |
//! |----------------------|------------------------------|-----------------------------|
//! | `FreeFlyer`          | `[x y z qx qy qz qw]` (7)    | `[v_lin_local; ω_local]` (6)|
//! | `Scalar`             | angle or position (1)        | rate (1)                    |
//! | `Unit2` (continuous) | `[cos θ, sin θ]` (2)         | θ̇ (1)                      |
//!
//! The free flyer is Pinocchio's: world position, then a unit quaternion
//! with the scalar last (Eigen's `coeffs()` order, Hamilton product), and
//! the velocity of the base in its own (local) axes.
//!
//! # The chart ⊖ (state difference)
//!
//! [`difference`] computes Δθ = q ⊖ q₀ (dim NV). It is *the* chart: the one
//! used by the linearization, by the tick and by the simulator, so the
//! gains are applied in the coordinates they were designed in.
//!
//! - free flyer: Δ = [R₀ᵀ(p − p₀); log(R₀ᵀR)] with R₀, R the rotations of
//!   q₀'s and q's quaternions. The translation is expressed in the nominal
//!   base axes (this is the R³ × SO(3) chart, not the SE(3) logarithm; the
//!   two agree to first order at Δ = 0, so the linearization's Jacobian is
//!   the same). The rotation part is computed on quaternions,
//!   log(q̄₀ ⊗ q̂) with q̂ = q/‖q‖: q's quaternion is normalized by its norm
//!   before use (zero or overflowing norm → [`TickError::DegenerateRotation`]),
//!   q₀'s is assumed unit ([`check_table`] checks it). The logarithm
//!   returns the rotation vector with angle in [0, π]: the quaternion is
//!   first made `w ≥ 0`, then ω = 2·atan2(‖u‖, w)·u/‖u‖ (u the vector part),
//!   with a series near 0; atan2 is well conditioned near π, so there is no
//!   NaN for any finite nonzero quaternion;
//! - `Scalar`: q − q₀;
//! - `Unit2`: atan2(c₀·s − s₀·c, c₀·c + s₀·s) ∈ [−π, π], so a continuous
//!   joint wraps across ±π.
//!
//! [`integrate_chart`] is its inverse, q = q₀ ⊕ Δ: p = p₀ + R₀·Δp,
//! R = R₀·exp(ω) (output quaternion normalized, sign chosen with `qw ≥ 0`),
//! q = q₀ + Δ, and the continuous joint rotated by Δ. For |ω| < π and
//! |Δ_unit2| < π, `difference(q₀, integrate_chart(q₀, Δ)) = Δ` to rounding.
//!
//! # Gain table and lookup
//!
//! A table is a `&[`[`GainEntry`]`]`: each entry has a `set` (e.g. a
//! contact mode), a scheduling value, its own nominal `q0`, feed-forward
//! `tau0` (NU) and gain `k` (row-major NU × 2·NV on x = [Δθ; v]; v₀ = 0 at a
//! static pose). Within one set, entries are sorted by strictly ascending
//! schedule ([`check_table`] validates this and everything else once, at
//! start-up). [`lookup`] takes the entries of the requested set, clamps the
//! scheduling variable s to [min, max] of their schedules and returns the
//! bracketing pair (i, j) with w = (s − s_i)/(s_j − s_i); at an exact
//! schedule point, or for a single entry, w = 0 and j = i.
//!
//! # The law and the interpolation
//!
//! τ = (1 − w)·τ_i + w·τ_j with τ_k = τ0_k − K_k·x_k, x_k = [q ⊖ q0_k; v]:
//! the outputs of the two bracketing laws are interpolated, each law with
//! its own nominal. Interpolating outputs needs no interpolation of
//! quaternions (nominals are never blended) and every x_k is measured in the
//! chart its K_k was designed in; when the two nominals coincide it equals
//! the law with interpolated τ₀ and K (the law is affine in (τ₀, K) for a
//! fixed x). When w == 0 exactly, the second law is skipped, so a single
//! entry, or s exactly at a schedule point, gives exactly τ0 − K·x.
//!
//! Summation order (fixed, part of the bit-for-bit contract): for each row
//! r, `acc = 0; for c in 0..2NV { acc = acc + K[r][c]·x[c] }`, then
//! `τ_k[r] = τ0_k[r] − acc`, then `τ[r] = (1 − w)·τ_i[r] + w·τ_j[r]`.
//!
//! # Saturation
//!
//! `effort_limit` (NU): a limit L > 0 and finite clamps τ to [−L, L]; a
//! limit ≤ 0 or non-finite means unlimited. [`Status::Saturated`] reports
//! that at least one component was clamped.
//!
//! # NaN policy: safe torque off
//!
//! If any input (q, v or the scheduling value) is NaN or ±∞, or q's
//! quaternion is degenerate, or the computed τ is non-finite (overflow, or
//! non-finite table values that [`check_table`] would have rejected), the
//! output is all-zero torques and the status is
//! [`Status::SafeTorqueOffInput`] / [`Status::SafeTorqueOffOutput`]. Zero
//! torque is not a stabilizing command: the caller decides what to do
//! (brake, hold, fall back). Structural errors (slice lengths, unknown set,
//! a malformed selected entry) return `Err(TickError)`, and `tau` is also
//! zero-filled then, so a stale torque is never left in the output.
//!
//! # Safety
//!
//! No `std`, no allocation, no `unsafe`, and no panic path: slices are
//! accessed through iterators, `zip`, `chunks_exact` and `split_at_checked`,
//! lengths are checked up front, and `usize` arithmetic uses checked
//! operations.

mod difference;
mod law;
mod lookup;
mod real;
mod reduced;
#[cfg(test)]
mod test_rng;

pub use difference::{difference, exp_quat, integrate_chart, log_quat};
pub use law::{law, saturate, step, Controller};
pub use lookup::{check_table, lookup, Bracket, GainEntry};
pub use real::Real;
pub use reduced::ReducedGains;

/// How one joint's coordinates sit in `q` and `v`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coord {
    /// Floating base: q = [x y z qx qy qz qw] (7), v = [v_lin_local;
    /// ω_local] (6), Pinocchio's convention.
    FreeFlyer,
    /// Revolute or prismatic joint: q and v of dimension 1.
    Scalar,
    /// Continuous joint: q = [cos θ, sin θ] (2), v = θ̇ (1).
    Unit2,
}

impl Coord {
    /// Dimension of this joint's part of `q`.
    pub const fn nq(self) -> usize {
        match self {
            Coord::FreeFlyer => 7,
            Coord::Scalar => 1,
            Coord::Unit2 => 2,
        }
    }
    /// Dimension of this joint's part of `v` (and of Δθ).
    pub const fn nv(self) -> usize {
        match self {
            Coord::FreeFlyer => 6,
            Coord::Scalar | Coord::Unit2 => 1,
        }
    }
}

/// `Ok` if a slice has its expected length, else [`TickError::Length`].
pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), TickError> {
    if expected == got {
        Ok(())
    } else {
        Err(TickError::Length { what, expected, got })
    }
}

/// `(NQ, NV)` of a layout. `const`, so an emitted crate can assert its
/// array sizes at compile time.
pub const fn dims(layout: &[Coord]) -> Result<(usize, usize), TickError> {
    let mut nq: usize = 0;
    let mut nv: usize = 0;
    let mut rest = layout;
    // A slice pattern rather than indexing (const fn cannot use iterators).
    while let [c, tail @ ..] = rest {
        rest = tail;
        nq = match nq.checked_add(c.nq()) {
            Some(n) => n,
            None => return Err(TickError::Overflow),
        };
        nv = match nv.checked_add(c.nv()) {
            Some(n) => n,
            None => return Err(TickError::Overflow),
        };
    }
    Ok((nq, nv))
}

/// Why a tick, a lookup or a table check could not run. These are
/// structural (programming or table) errors, as opposed to the runtime
/// faults reported by [`Status`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TickError {
    /// A slice argument has the wrong length.
    Length {
        /// Which argument (`"q"`, `"v"`, `"tau"`, ...).
        what: &'static str,
        /// Length implied by the layout / effort limits.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A table entry's slice has the wrong length.
    EntryLength {
        /// Index of the entry in the table.
        index: usize,
        /// Which field (`"q0"`, `"tau0"`, `"k"`).
        what: &'static str,
        /// Length implied by the layout and NU.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// No table entry has the requested set.
    UnknownSet(u16),
    /// The table has no entries.
    EmptyTable,
    /// Within one set, this entry's schedule is not strictly greater than
    /// the previous entry's (unsorted or duplicate).
    Unsorted {
        /// Index of the offending entry in the table.
        index: usize,
    },
    /// A table entry holds a NaN or infinite value.
    NonFiniteEntry {
        /// Index of the entry in the table.
        index: usize,
    },
    /// A table entry's nominal rotation (free-flyer quaternion or
    /// continuous-joint (cos, sin) pair) is not unit (|‖·‖² − 1| > 1e-4).
    NotUnit {
        /// Index of the entry in the table.
        index: usize,
    },
    /// A configuration's free-flyer quaternion has zero, NaN or overflowing
    /// norm, so it names no rotation (also: a degenerate q₀ in
    /// [`integrate_chart`]).
    DegenerateRotation,
    /// The scheduling value given to [`lookup`] is NaN or infinite.
    NonFiniteSchedule,
    /// A size computation overflowed `usize`.
    Overflow,
}

impl core::fmt::Display for TickError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            TickError::Length { what, expected, got } => {
                write!(f, "{what} has length {got}, expected {expected}")
            }
            TickError::EntryLength {
                index,
                what,
                expected,
                got,
            } => {
                write!(f, "table entry {index}: {what} has length {got}, expected {expected}")
            }
            TickError::UnknownSet(s) => write!(f, "no table entry has set {s}"),
            TickError::EmptyTable => write!(f, "the gain table is empty"),
            TickError::Unsorted { index } => {
                write!(f, "table entry {index}: schedule not strictly ascending within its set")
            }
            TickError::NonFiniteEntry { index } => {
                write!(f, "table entry {index}: non-finite value")
            }
            TickError::NotUnit { index } => {
                write!(f, "table entry {index}: nominal rotation is not unit")
            }
            TickError::DegenerateRotation => write!(f, "quaternion with zero or non-finite norm"),
            TickError::NonFiniteSchedule => write!(f, "non-finite scheduling value"),
            TickError::Overflow => write!(f, "size overflow"),
        }
    }
}

/// Outcome of a tick that ran. The two `SafeTorqueOff*` outcomes have set
/// every torque to zero; see the module's NaN policy.
#[must_use]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// τ computed, finite, no component clamped.
    Ok,
    /// τ computed and finite; at least one component was clamped to its
    /// effort limit.
    Saturated,
    /// Safe torque off: q, v or the scheduling value was NaN/±∞, or q's
    /// quaternion was degenerate. τ = 0.
    SafeTorqueOffInput,
    /// Safe torque off: the computed τ was NaN/±∞. τ = 0.
    SafeTorqueOffOutput,
}

impl Status {
    /// True for the two safe-torque-off outcomes (τ = 0).
    pub const fn is_safe_torque_off(self) -> bool {
        matches!(self, Status::SafeTorqueOffInput | Status::SafeTorqueOffOutput)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_dims_of_layout() {
        const L: [Coord; 3] = [Coord::FreeFlyer, Coord::Scalar, Coord::Unit2];
        const D: Result<(usize, usize), TickError> = dims(&L);
        assert_eq!(D, Ok((10, 8)));
        assert_eq!(dims(&[]), Ok((0, 0)));
        assert!(Status::SafeTorqueOffOutput.is_safe_torque_off());
        assert!(!Status::Saturated.is_safe_torque_off());
    }
}
