//! The scheduled law τ = (1 − w)·τ_i + w·τ_j, τ_k = τ0_k − K_k·[q ⊖ q0_k; v],
//! saturation and the safe-torque-off policy (see [`crate::control`]).

use super::difference::difference;
use super::lookup::{check_entry_lengths, check_table, lookup, GainEntry};
use super::real::{all_finite, Real};
use super::{dims, Coord, Status, TickError};

fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), TickError> {
    if expected == got {
        Ok(())
    } else {
        Err(TickError::Length {
            what,
            expected,
            got,
        })
    }
}

/// Rows of τ₀ − K·x into `tau` (`blend = None`), or blended into it as
/// `tau[r] = (1 − w)·tau[r] + w·(τ₀ − K·x)[r]` (`blend = Some(w)`).
/// x = [dtheta; v]; lengths were checked by the caller (a mismatch would
/// only shorten the zips, never panic).
fn apply_law<T: Real>(
    e: &GainEntry<'_, T>,
    dtheta: &[T],
    v: &[T],
    width: usize,
    tau: &mut [T],
    blend: Option<T>,
) {
    let put = |t: &mut T, tk: T| {
        *t = match blend {
            None => tk,
            Some(w) => (T::one() - w) * *t + w * tk,
        }
    };
    if width == 0 {
        // No state: K·x is the empty sum, 0.
        for (t, t0) in tau.iter_mut().zip(e.tau0) {
            put(t, *t0 - T::zero());
        }
        return;
    }
    for ((t, t0), row) in tau.iter_mut().zip(e.tau0).zip(e.k.chunks_exact(width)) {
        let mut acc = T::zero();
        for (kc, xc) in row.iter().zip(dtheta.iter().chain(v)) {
            acc = acc + *kc * *xc;
        }
        put(t, *t0 - acc);
    }
}

/// One plain law, τ = τ₀ − K·[q ⊖ q₀; v] into `tau`, with no lookup,
/// saturation or finiteness policy (the building block of [`step`], also
/// the reference its tests compare against). `scratch` holds Δθ (NV).
/// Errors: lengths, degenerate quaternion in q.
pub fn law<T: Real>(
    entry: &GainEntry<'_, T>,
    layout: &[Coord],
    q: &[T],
    v: &[T],
    scratch: &mut [T],
    tau: &mut [T],
) -> Result<(), TickError> {
    let (nq, nv) = dims(layout)?;
    let width = nv.checked_mul(2).ok_or(TickError::Overflow)?;
    check_len("v", nv, v.len())?;
    check_len("scratch", nv, scratch.len())?;
    check_entry_lengths(0, entry, nq, tau.len(), width)?;
    difference(layout, entry.q0, q, scratch)?;
    apply_law(entry, scratch, v, width, tau, None);
    Ok(())
}

/// Clamps each τ[r] to [−L[r], L[r]] where L[r] > 0 and finite (L ≤ 0 or
/// non-finite: unlimited). Returns true if any component was clamped.
/// Pairs beyond the shorter slice are left alone.
pub fn saturate<T: Real>(tau: &mut [T], effort_limit: &[T]) -> bool {
    let mut clamped = false;
    for (t, l) in tau.iter_mut().zip(effort_limit) {
        let l = *l;
        if l > T::zero() && l.is_finite() {
            if *t > l {
                *t = l;
                clamped = true;
            } else if *t < -l {
                *t = -l;
                clamped = true;
            }
        }
    }
    clamped
}

fn zero<T: Real>(tau: &mut [T]) {
    for t in tau.iter_mut() {
        *t = T::zero();
    }
}

/// The control tick: look up (`set`, `schedule`) in `table`, evaluate the
/// one or two bracketing laws at (q, v), interpolate, saturate.
///
/// Lengths: q NQ and v NV from `layout`, NU = `effort_limit.len()`, `tau`
/// NU, `scratch` NV (holds Δθ; the v half of x is read in place).
///
/// Returns `Ok(Status::Ok | Status::Saturated)` with τ in `tau`;
/// `Ok(Status::SafeTorqueOffInput)` (non-finite q, v or schedule, or a
/// degenerate quaternion in q) or `Ok(Status::SafeTorqueOffOutput)`
/// (non-finite τ) with `tau` all zero; `Err` for wrong lengths, an unknown
/// set or a malformed selected entry, also with `tau` all zero.
#[allow(clippy::too_many_arguments)]
pub fn step<T: Real>(
    table: &[GainEntry<'_, T>],
    layout: &[Coord],
    set: u16,
    schedule: T,
    q: &[T],
    v: &[T],
    effort_limit: &[T],
    scratch: &mut [T],
    tau: &mut [T],
) -> Result<Status, TickError> {
    let r = step_unguarded(
        table,
        layout,
        set,
        schedule,
        q,
        v,
        effort_limit,
        scratch,
        tau,
    );
    if !matches!(r, Ok(Status::Ok | Status::Saturated)) {
        zero(tau);
    }
    r
}

#[allow(clippy::too_many_arguments)]
fn step_unguarded<T: Real>(
    table: &[GainEntry<'_, T>],
    layout: &[Coord],
    set: u16,
    schedule: T,
    q: &[T],
    v: &[T],
    effort_limit: &[T],
    scratch: &mut [T],
    tau: &mut [T],
) -> Result<Status, TickError> {
    let (nq, nv) = dims(layout)?;
    let nu = effort_limit.len();
    let width = nv.checked_mul(2).ok_or(TickError::Overflow)?;
    check_len("q", nq, q.len())?;
    check_len("v", nv, v.len())?;
    check_len("scratch", nv, scratch.len())?;
    check_len("tau", nu, tau.len())?;
    if !(schedule.is_finite() && all_finite(q) && all_finite(v)) {
        return Ok(Status::SafeTorqueOffInput);
    }
    let b = lookup(table, set, schedule)?;
    let lo = table.get(b.lo).ok_or(TickError::UnknownSet(set))?;
    check_entry_lengths(b.lo, lo, nq, nu, width)?;
    let blend = if b.w == T::zero() {
        None
    } else {
        let hi = table.get(b.hi).ok_or(TickError::UnknownSet(set))?;
        check_entry_lengths(b.hi, hi, nq, nu, width)?;
        Some((hi, b.w))
    };
    let chart = |e: &GainEntry<'_, T>, dtheta: &mut [T]| match difference(layout, e.q0, q, dtheta) {
        Ok(()) => Ok(true),
        Err(TickError::DegenerateRotation) => Ok(false),
        Err(other) => Err(other),
    };
    if !chart(lo, scratch)? {
        return Ok(Status::SafeTorqueOffInput);
    }
    apply_law(lo, scratch, v, width, tau, None);
    if let Some((hi, w)) = blend {
        if !chart(hi, scratch)? {
            return Ok(Status::SafeTorqueOffInput);
        }
        apply_law(hi, scratch, v, width, tau, Some(w));
    }
    if !all_finite(tau) {
        return Ok(Status::SafeTorqueOffOutput);
    }
    Ok(if saturate(tau, effort_limit) {
        Status::Saturated
    } else {
        Status::Ok
    })
}

/// A table, its layout and the effort limits, bundled so an emitted crate
/// can hold its whole controller in one `const`:
///
/// ```
/// use tauforge_runtime::control::{Controller, Coord, GainEntry, Status};
/// const CTRL: Controller<'static, f32> = Controller {
///     table: &[GainEntry { set: 0, schedule: 0.0, q0: &[0.0], tau0: &[1.0], k: &[2.0, 0.5] }],
///     layout: &[Coord::Scalar],
///     effort_limit: &[10.0],
/// };
/// let mut tau = [0.0f32; 1];
/// let status = CTRL.step_fixed::<1, 1, 1>(0, 0.0, &[0.5], &[0.0], &mut tau);
/// assert_eq!((status, tau), (Ok(Status::Ok), [0.0]));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller<'a, T> {
    /// The gain table.
    pub table: &'a [GainEntry<'a, T>],
    /// Joint layout of q and v.
    pub layout: &'a [Coord],
    /// Per-actuator effort limit (NU); ≤ 0 or non-finite: unlimited.
    pub effort_limit: &'a [T],
}

impl<T: Real> Controller<'_, T> {
    /// [`check_table`] with this layout and NU = `effort_limit.len()`.
    pub fn check(&self) -> Result<(), TickError> {
        check_table(self.table, self.layout, self.effort_limit.len())
    }

    /// [`step`] with this controller's table, layout and limits.
    pub fn step(
        &self,
        set: u16,
        schedule: T,
        q: &[T],
        v: &[T],
        scratch: &mut [T],
        tau: &mut [T],
    ) -> Result<Status, TickError> {
        step(
            self.table,
            self.layout,
            set,
            schedule,
            q,
            v,
            self.effort_limit,
            scratch,
            tau,
        )
    }

    /// [`step`] on fixed-size arrays, with the Δθ scratch on the stack.
    /// The sizes are still checked against the layout and limits at run
    /// time (an `Err`, never a panic); assert them at compile time with
    /// [`dims`](super::dims) in the emitted crate.
    pub fn step_fixed<const NQ: usize, const NV: usize, const NU: usize>(
        &self,
        set: u16,
        schedule: T,
        q: &[T; NQ],
        v: &[T; NV],
        tau: &mut [T; NU],
    ) -> Result<Status, TickError> {
        let mut scratch = [T::zero(); NV];
        self.step(set, schedule, q, v, &mut scratch, tau)
    }
}
