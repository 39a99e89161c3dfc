//! The scheduled law τ = (1 − w)·τ_i + w·τ_j, τ_k = τ0_k − K_k·[q ⊖ q0_k; v],
//! saturation and the safe-torque-off policy (see [`crate::control`]).

use super::difference::difference;
use super::lookup::{check_entry_lengths, check_table, lookup, GainEntry};
use super::real::{all_finite, Real};
use super::{check_len, dims, Coord, Status, TickError};

/// Columns per pass of [`dot2_from`]'s loop.
const BLOCK: usize = 4;

/// `acc + k[0]·x[0] + k[1]·x[1] + …` over the shorter slice, added one
/// product at a time from left to right: the order of the plain loop over
/// the row, which fixes the bits.
#[inline(always)]
fn dot_from<T: Real>(mut acc: T, k: &[T], x: &[T]) -> T {
    for (a, b) in k.iter().zip(x) {
        acc = acc + *a * *b;
    }
    acc
}

/// [`dot_from`] for two rows at once, `(acc0 + k0·x, acc1 + k1·x)` over the
/// shortest slice. Each row keeps its own accumulator and adds its
/// products from left to right exactly as [`dot_from`] does (the same
/// bits); only the two rows are interleaved. Each load of `x` serves both
/// rows and the loop runs [`BLOCK`] columns a pass, so that a board pays
/// mostly for the arithmetic: on the Cortex-M7 each product goes into a
/// non-fused multiply-accumulate (`vmla.f64`, whose product is rounded
/// before the add: the bits of a multiply, then an add).
#[inline(always)]
fn dot2_from<T: Real>(acc: (T, T), k0: &[T], k1: &[T], x: &[T]) -> (T, T) {
    let (mut a0, mut a1) = acc;
    let n = k0.len().min(k1.len()).min(x.len());
    let (k0, k1, x) = (
        k0.get(..n).unwrap_or(&[]),
        k1.get(..n).unwrap_or(&[]),
        x.get(..n).unwrap_or(&[]),
    );
    let (c0, c1, cx) = (k0.chunks_exact(BLOCK), k1.chunks_exact(BLOCK), x.chunks_exact(BLOCK));
    let (r0, r1, rx) = (c0.remainder(), c1.remainder(), cx.remainder());
    for ((p, q), y) in c0.zip(c1).zip(cx) {
        if let (Ok(p), Ok(q), Ok(y)) = (
            <&[T; BLOCK]>::try_from(p),
            <&[T; BLOCK]>::try_from(q),
            <&[T; BLOCK]>::try_from(y),
        ) {
            a0 = a0 + p[0] * y[0];
            a1 = a1 + q[0] * y[0];
            a0 = a0 + p[1] * y[1];
            a1 = a1 + q[1] * y[1];
            a0 = a0 + p[2] * y[2];
            a1 = a1 + q[2] * y[2];
            a0 = a0 + p[3] * y[3];
            a1 = a1 + q[3] * y[3];
        }
    }
    for ((p, q), y) in r0.iter().zip(r1).zip(rx) {
        a0 = a0 + *p * *y;
        a1 = a1 + *q * *y;
    }
    (a0, a1)
}

/// Rows of τ₀ − K·x into `tau` (`blend = None`), or blended into it as
/// `tau[r] = (1 − w)·tau[r] + w·(τ₀ − K·x)[r]` (`blend = Some(w)`).
/// x = [dtheta; v]; each row of K·x is one sum from left to right, first
/// over the Δθ half, then over the v half (Mason et al.'s τ = τ₀ − K·x;
/// the order of the loop over the chained x this replaces), computed two
/// rows at a time. Lengths were checked by the caller (a mismatch would
/// only shorten the sums, never panic).
fn apply_law<T: Real>(e: &GainEntry<'_, T>, dtheta: &[T], v: &[T], width: usize, tau: &mut [T], blend: Option<T>) {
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
    let nd = dtheta.len().min(width);
    let z = T::zero();
    let mut rows = e.k.chunks_exact(width);
    let mut taus = tau.iter_mut().zip(e.tau0);
    while let Some((t, t0)) = taus.next() {
        let Some(k0) = rows.next() else { break };
        // nd ≤ width = k0.len(), so this never fails; the checked form keeps
        // the emitted code free of a panic path whatever the optimization level.
        let Some((k0d, k0v)) = k0.split_at_checked(nd) else {
            break;
        };
        match (taus.next(), rows.next()) {
            (Some((u, u0)), Some(k1)) => {
                let Some((k1d, k1v)) = k1.split_at_checked(nd) else {
                    break;
                };
                let (a0, a1) = dot2_from(dot2_from((z, z), k0d, k1d, dtheta), k0v, k1v, v);
                put(t, *t0 - a0);
                put(u, *u0 - a1);
            }
            // An odd row count leaves one row.
            _ => put(t, *t0 - dot_from(dot_from(z, k0d, dtheta), k0v, v)),
        }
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

/// Clamps each `τ[r]` to `[−L[r], L[r]]` where `L[r] > 0` and finite (L ≤ 0 or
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
    let r = step_unguarded(table, layout, set, schedule, q, v, effort_limit, scratch, tau);
    if !matches!(r, Ok(Status::Ok | Status::Saturated)) {
        zero(tau);
    }
    r
}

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

#[cfg(test)]
mod tests {
    use super::super::integrate_chart;
    use super::super::test_rng::Rng;
    use super::*;
    use std::vec::Vec;

    const LAYOUT: [Coord; 3] = [Coord::FreeFlyer, Coord::Scalar, Coord::Unit2];
    const NQ: usize = 10;
    const NV: usize = 8;
    const NU: usize = 2;
    const W: usize = 2 * NV;
    const UNLIMITED: [f64; NU] = [0.0, f64::INFINITY];

    /// Owned data for one random entry.
    struct Data {
        q0: [f64; NQ],
        tau0: [f64; NU],
        k: [f64; NU * W],
    }

    fn random_q(rng: &mut Rng) -> [f64; NQ] {
        let a = rng.quat();
        let t = rng.range(-3.0, 3.0);
        [
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            rng.range(0.5, 1.0),
            a[0],
            a[1],
            a[2],
            a[3],
            rng.range(-1.0, 1.0),
            libm::cos(t),
            libm::sin(t),
        ]
    }

    fn random_data(rng: &mut Rng) -> Data {
        let mut tau0 = [0.0; NU];
        tau0.iter_mut().for_each(|x| *x = rng.range(-5.0, 5.0));
        let mut k = [0.0; NU * W];
        k.iter_mut().for_each(|x| *x = rng.range(-20.0, 20.0));
        Data {
            q0: random_q(rng),
            tau0,
            k,
        }
    }

    fn entry(set: u16, schedule: f64, d: &Data) -> GainEntry<'_, f64> {
        GainEntry {
            set,
            schedule,
            q0: &d.q0,
            tau0: &d.tau0,
            k: &d.k,
        }
    }

    /// A state near the nominal of `d`.
    fn near(rng: &mut Rng, q0: &[f64; NQ]) -> ([f64; NQ], [f64; NV]) {
        let mut dq = [0.0; NV];
        dq.iter_mut().for_each(|x| *x = rng.range(-0.3, 0.3));
        let mut q = [0.0; NQ];
        integrate_chart(&LAYOUT, q0, &dq, &mut q).unwrap();
        let mut v = [0.0; NV];
        v.iter_mut().for_each(|x| *x = rng.range(-1.0, 1.0));
        (q, v)
    }

    fn plain(e: &GainEntry<'_, f64>, q: &[f64], v: &[f64]) -> [f64; NU] {
        let mut tau = [0.0; NU];
        law(e, &LAYOUT, q, v, &mut [0.0; NV], &mut tau).unwrap();
        tau
    }

    fn run(
        table: &[GainEntry<'_, f64>],
        s: f64,
        q: &[f64],
        v: &[f64],
        lim: &[f64],
    ) -> (Result<Status, TickError>, [f64; NU]) {
        let mut tau = [7.0; NU];
        let r = step(table, &LAYOUT, 0, s, q, v, lim, &mut [0.0; NV], &mut tau);
        (r, tau)
    }

    fn bits(t: &[f64]) -> Vec<u64> {
        t.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    // The reference is written with indices on purpose.
    fn law_single_entry_is_tau0_minus_kx() {
        let mut rng = Rng::new(1);
        let d = random_data(&mut rng);
        let table = [entry(0, 0.3, &d)];
        for s in [-1.0, 0.3, 2.0] {
            let (q, v) = near(&mut rng, &d.q0);
            let (r, tau) = run(&table, s, &q, &v, &UNLIMITED);
            assert_eq!(r, Ok(Status::Ok));
            // Independent evaluation: x = [q ⊖ q0; v], τ0 − K·x left to right.
            let mut dth = [0.0; NV];
            difference(&LAYOUT, &d.q0, &q, &mut dth).unwrap();
            let x: Vec<f64> = dth.iter().chain(&v).copied().collect();
            for (row, t) in tau.iter().enumerate() {
                let mut acc = 0.0;
                for c in 0..W {
                    acc += d.k[row * W + c] * x[c];
                }
                assert_eq!(t.to_bits(), (d.tau0[row] - acc).to_bits());
            }
            assert_eq!(bits(&tau), bits(&plain(&table[0], &q, &v)));
        }
    }

    /// The law's blocked K·x against the plain loop over the chained x,
    /// τ₀ − Σ_c K[r][c]·x[c] from c = 0 up (the loop it replaced), bit for
    /// bit, in f64 and f32, on widths that leave every remainder of the
    /// unrolled loop (NV = 1 + 6 … 6 + 16: Δθ and v halves of 7 to 22).
    #[test]
    fn law_blocked_sum_is_the_plain_left_to_right_sum() {
        fn check<T: Real + core::fmt::Debug>(
            rng: &mut Rng,
            joints: usize,
            of: impl Fn(f64) -> T,
            bits: impl Fn(T) -> u64,
        ) {
            let mut layout = std::vec![Coord::FreeFlyer];
            layout.extend(core::iter::repeat_n(Coord::Scalar, joints));
            let (nq, nv, nu) = (7 + joints, 6 + joints, joints);
            let w = 2 * nv;
            let mut q0: Vec<T> = std::vec![of(0.0); nq];
            q0[6] = of(1.0);
            let tau0: Vec<T> = (0..nu).map(|_| of(rng.range(-5.0, 5.0))).collect();
            let k: Vec<T> = (0..nu * w).map(|_| of(rng.range(-20.0, 20.0))).collect();
            let e = GainEntry {
                set: 0,
                schedule: of(0.0),
                q0: &q0,
                tau0: &tau0,
                k: &k,
            };
            // A random unit quaternion, so no Δθ column of the base rotation
            // is an exact zero (a reordering there would not show otherwise).
            let quat: [f64; 4] = core::array::from_fn(|_| rng.range(-1.0, 1.0));
            let norm = libm::sqrt(quat.iter().map(|c| c * c).sum::<f64>()).max(1e-3);
            let q: Vec<T> = (0..nq)
                .map(|i| {
                    if (3..7).contains(&i) {
                        of(quat[i - 3] / norm)
                    } else {
                        of(rng.range(-1.0, 1.0))
                    }
                })
                .collect();
            let v: Vec<T> = (0..nv).map(|_| of(rng.range(-1.0, 1.0))).collect();
            let mut tau = std::vec![of(0.0); nu];
            law(&e, &layout, &q, &v, &mut std::vec![of(0.0); nv], &mut tau).unwrap();
            let mut dth = std::vec![of(0.0); nv];
            difference(&layout, &q0, &q, &mut dth).unwrap();
            for r in 0..nu {
                let mut acc = T::zero();
                for (kc, xc) in k[r * w..r * w + w].iter().zip(dth.iter().chain(&v)) {
                    acc = acc + *kc * *xc;
                }
                assert_eq!(bits(tau[r]), bits(tau0[r] - acc), "joints {joints}, row {r}");
            }
        }
        let mut rng = Rng::new(10);
        for joints in 1..=16 {
            check(&mut rng, joints, |x| x, f64::to_bits);
            check(&mut rng, joints, |x| x as f32, |x: f32| x.to_bits() as u64);
        }
    }

    #[test]
    fn law_exact_schedule_points_equal_the_plain_law() {
        let mut rng = Rng::new(2);
        let ds: Vec<Data> = (0..3).map(|_| random_data(&mut rng)).collect();
        let table = [entry(0, -1.0, &ds[0]), entry(0, 0.5, &ds[1]), entry(0, 2.0, &ds[2])];
        assert_eq!(check_table(&table, &LAYOUT, NU), Ok(()));
        for (e, d) in table.iter().zip(&ds) {
            let (q, v) = near(&mut rng, &d.q0);
            let (r, tau) = run(&table, e.schedule, &q, &v, &UNLIMITED);
            assert_eq!(r, Ok(Status::Ok));
            assert_eq!(bits(&tau), bits(&plain(e, &q, &v)));
        }
        // Clamped ends are the end laws exactly.
        let (q, v) = near(&mut rng, &ds[2].q0);
        assert_eq!(
            bits(&run(&table, 9.0, &q, &v, &UNLIMITED).1),
            bits(&plain(&table[2], &q, &v))
        );
        assert_eq!(
            bits(&run(&table, -9.0, &q, &v, &UNLIMITED).1),
            bits(&plain(&table[0], &q, &v))
        );
    }

    #[test]
    fn law_interpolates_the_two_laws_outputs() {
        let mut rng = Rng::new(3);
        let ds: Vec<Data> = (0..2).map(|_| random_data(&mut rng)).collect();
        let table = [entry(0, 1.0, &ds[0]), entry(0, 3.0, &ds[1])];
        let (q, v) = near(&mut rng, &ds[0].q0);
        let (ti, tj) = (plain(&table[0], &q, &v), plain(&table[1], &q, &v));
        for (s, w) in [(1.5, 0.25), (2.0, 0.5), (2.9, (2.9 - 1.0) / 2.0)] {
            let (r, tau) = run(&table, s, &q, &v, &UNLIMITED);
            assert_eq!(r, Ok(Status::Ok));
            for r in 0..NU {
                assert_eq!(tau[r].to_bits(), ((1.0 - w) * ti[r] + w * tj[r]).to_bits(), "s = {s}");
            }
        }
    }

    #[test]
    fn law_equals_interpolated_gains_when_nominals_coincide() {
        let mut rng = Rng::new(4);
        let a = random_data(&mut rng);
        let mut b = random_data(&mut rng);
        b.q0 = a.q0;
        let w = 0.3;
        let mut m = Data {
            q0: a.q0,
            tau0: [0.0; NU],
            k: [0.0; NU * W],
        };
        for i in 0..NU {
            m.tau0[i] = (1.0 - w) * a.tau0[i] + w * b.tau0[i];
        }
        for i in 0..NU * W {
            m.k[i] = (1.0 - w) * a.k[i] + w * b.k[i];
        }
        let table = [entry(0, 0.0, &a), entry(0, 1.0, &b)];
        let (q, v) = near(&mut rng, &a.q0);
        let (r, tau) = run(&table, w, &q, &v, &UNLIMITED);
        assert_eq!(r, Ok(Status::Ok));
        let tm = plain(&entry(0, 0.0, &m), &q, &v);
        for i in 0..NU {
            assert!(libm::fabs(tau[i] - tm[i]) < 1e-12, "{tau:?} {tm:?}");
        }
    }

    #[test]
    fn law_saturation_clamps_to_limits() {
        let d = Data {
            q0: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0],
            tau0: [5.0, -5.0],
            k: [0.0; NU * W],
        };
        let table = [entry(0, 0.0, &d)];
        let (q, v) = (d.q0, [0.0; NV]);
        assert_eq!(
            run(&table, 0.0, &q, &v, &[2.0, 3.0]),
            (Ok(Status::Saturated), [2.0, -3.0])
        );
        assert_eq!(
            run(&table, 0.0, &q, &v, &[10.0, 3.0]),
            (Ok(Status::Saturated), [5.0, -3.0])
        );
        assert_eq!(run(&table, 0.0, &q, &v, &[5.0, 5.0]), (Ok(Status::Ok), [5.0, -5.0]));
        for lim in [[0.0, -1.0], [f64::NAN, f64::INFINITY], [f64::NEG_INFINITY, 0.0]] {
            assert_eq!(run(&table, 0.0, &q, &v, &lim), (Ok(Status::Ok), [5.0, -5.0]), "{lim:?}");
        }
        let mut t = [3.0f32, -3.0, 9.0];
        assert!(saturate(&mut t, &[1.0, 1.0]));
        assert_eq!(t, [1.0, -1.0, 9.0]);
    }

    #[test]
    fn law_nonfinite_input_is_safe_torque_off() {
        let mut rng = Rng::new(5);
        let d = random_data(&mut rng);
        let table = [entry(0, 0.0, &d), entry(0, 1.0, &d)];
        let (q, v) = near(&mut rng, &d.q0);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in 0..NQ {
                let mut qb = q;
                qb[i] = bad;
                assert_eq!(
                    run(&table, 0.5, &qb, &v, &UNLIMITED),
                    (Ok(Status::SafeTorqueOffInput), [0.0; NU])
                );
            }
            for i in 0..NV {
                let mut vb = v;
                vb[i] = bad;
                assert_eq!(
                    run(&table, 0.5, &q, &vb, &UNLIMITED),
                    (Ok(Status::SafeTorqueOffInput), [0.0; NU])
                );
            }
            assert_eq!(
                run(&table, bad, &q, &v, &UNLIMITED),
                (Ok(Status::SafeTorqueOffInput), [0.0; NU])
            );
        }
        // A zero quaternion in q names no rotation.
        let mut qz = q;
        qz[3..7].copy_from_slice(&[0.0; 4]);
        assert_eq!(
            run(&table, 0.5, &qz, &v, &UNLIMITED),
            (Ok(Status::SafeTorqueOffInput), [0.0; NU])
        );
        assert!(Status::SafeTorqueOffInput.is_safe_torque_off());
    }

    #[test]
    fn law_nonfinite_output_is_safe_torque_off() {
        let mut rng = Rng::new(6);
        let mut d = random_data(&mut rng);
        d.k[W - 1] = 1e308; // × v of 1 … overflows when summed with more
        d.k[W - 2] = 1e308;
        let table = [entry(0, 0.0, &d)];
        let (q, _) = near(&mut rng, &d.q0);
        let v = [1.0; NV];
        assert_eq!(
            run(&table, 0.0, &q, &v, &[1.0, 1.0]),
            (Ok(Status::SafeTorqueOffOutput), [0.0; NU])
        );
        // A NaN that check_table would reject also ends in safe torque off.
        let mut d = random_data(&mut rng);
        d.tau0[1] = f64::NAN;
        let d2 = random_data(&mut rng);
        let table = [entry(0, 0.0, &d), entry(0, 1.0, &d2)];
        assert_eq!(
            check_table(&table, &LAYOUT, NU),
            Err(TickError::NonFiniteEntry { index: 0 })
        );
        let (q, v) = near(&mut rng, &d.q0);
        // Also at w = 1 − ε, where (1 − w)·NaN still poisons the output.
        assert_eq!(
            run(&table, 0.999, &q, &v, &UNLIMITED),
            (Ok(Status::SafeTorqueOffOutput), [0.0; NU])
        );
    }

    #[test]
    fn law_length_mismatch_and_unknown_set_are_errors_with_zero_torque() {
        let mut rng = Rng::new(7);
        let d = random_data(&mut rng);
        let table = [entry(0, 0.0, &d)];
        let (q, v) = near(&mut rng, &d.q0);
        let z = [0.0; NU];
        let e = |what, expected, got| Err(TickError::Length { what, expected, got });
        assert_eq!(run(&table, 0.0, &q[..NQ - 1], &v, &UNLIMITED), (e("q", NQ, NQ - 1), z));
        assert_eq!(
            run(&table, 0.0, &q, &[0.0; NV + 1], &UNLIMITED),
            (e("v", NV, NV + 1), z)
        );
        assert_eq!(run(&table, 0.0, &q, &v, &[0.0; 3]), (e("tau", 3, NU), z));
        let mut tau = [7.0; NU];
        let r = step(&table, &LAYOUT, 0, 0.0, &q, &v, &UNLIMITED, &mut [0.0; 2], &mut tau);
        assert_eq!((r, tau), (e("scratch", NV, 2), z));
        let r = step(&table, &LAYOUT, 4, 0.0, &q, &v, &UNLIMITED, &mut [0.0; NV], &mut tau);
        assert_eq!((r, tau), (Err(TickError::UnknownSet(4)), z));
        let short = GainEntry {
            k: &d.k[1..],
            ..table[0]
        };
        assert_eq!(
            run(&[short], 0.0, &q, &v, &UNLIMITED),
            (
                Err(TickError::EntryLength {
                    index: 0,
                    what: "k",
                    expected: NU * W,
                    got: NU * W - 1
                }),
                z
            )
        );
        let short = GainEntry {
            schedule: 1.0,
            q0: &d.q0[..3],
            ..table[0]
        };
        assert_eq!(
            run(&[table[0], short], 0.5, &q, &v, &UNLIMITED),
            (
                Err(TickError::EntryLength {
                    index: 1,
                    what: "q0",
                    expected: NQ,
                    got: 3
                }),
                z
            )
        );
        // Errors take precedence over non-finite inputs (both give zeros).
        let mut qn = q;
        qn[0] = f64::NAN;
        assert_eq!(run(&table, 0.0, &qn, &v[..1], &UNLIMITED), (e("v", NV, 1), z));
        // law() checks too.
        let mut tau = [0.0; NU];
        assert_eq!(
            law(&table[0], &LAYOUT, &q, &v, &mut [0.0; NV], &mut tau[..1]),
            Err(TickError::EntryLength {
                index: 0,
                what: "tau0",
                expected: 1,
                got: NU
            })
        );
    }

    #[test]
    fn law_f32_and_f64_agree() {
        let mut rng = Rng::new(8);
        let ds: Vec<Data> = (0..2).map(|_| random_data(&mut rng)).collect();
        let table = [entry(0, 0.0, &ds[0]), entry(0, 1.0, &ds[1])];
        let f = |x: &[f64]| x.iter().map(|y| *y as f32).collect::<Vec<f32>>();
        let fs: Vec<(Vec<f32>, Vec<f32>, Vec<f32>)> = ds.iter().map(|d| (f(&d.q0), f(&d.tau0), f(&d.k))).collect();
        let t32: Vec<GainEntry<'_, f32>> = fs
            .iter()
            .zip(&table)
            .map(|((q0, t0, k), e)| GainEntry {
                set: 0,
                schedule: e.schedule as f32,
                q0,
                tau0: t0,
                k,
            })
            .collect();
        assert_eq!(check_table(&t32, &LAYOUT, NU), Ok(()));
        for s in [0.0, 0.4, 1.0] {
            let (q, v) = near(&mut rng, &ds[0].q0);
            let (r, t64) = run(&table, s, &q, &v, &[0.0, 0.0]);
            assert_eq!(r, Ok(Status::Ok));
            let mut t = [9.0f32; NU];
            let r32 = step(
                &t32,
                &LAYOUT,
                0,
                s as f32,
                &f(&q),
                &f(&v),
                &[0.0, 0.0],
                &mut [0.0; NV],
                &mut t,
            );
            assert_eq!(r32, Ok(Status::Ok));
            for i in 0..NU {
                assert!(libm::fabs(t[i] as f64 - t64[i]) < 1e-3, "{t:?} {t64:?}");
            }
        }
    }

    #[test]
    fn law_fixed_wrapper_matches_slice_step() {
        let mut rng = Rng::new(9);
        let ds: Vec<Data> = (0..2).map(|_| random_data(&mut rng)).collect();
        let table = [entry(0, 0.0, &ds[0]), entry(0, 1.0, &ds[1])];
        let lim = [3.0, 0.0];
        let c = Controller {
            table: &table,
            layout: &LAYOUT,
            effort_limit: &lim,
        };
        assert_eq!(c.check(), Ok(()));
        let (q, v) = near(&mut rng, &ds[1].q0);
        let (r, tau) = run(&table, 0.7, &q, &v, &lim);
        let mut tf = [7.0; NU];
        assert_eq!(c.step_fixed::<NQ, NV, NU>(0, 0.7, &q, &v, &mut tf), r);
        assert_eq!(bits(&tf), bits(&tau));
        // Mismatched array sizes are a run-time error, not a panic.
        let mut t3 = [7.0; 3];
        assert!(c.step_fixed::<NQ, NV, 3>(0, 0.7, &q, &v, &mut t3).is_err());
        assert_eq!(t3, [0.0; 3]);
    }

    #[test]
    fn law_without_state_is_tau0() {
        let table = [GainEntry {
            set: 3,
            schedule: 0.0f32,
            q0: &[],
            tau0: &[1.5, -2.0],
            k: &[],
        }];
        let mut tau = [0.0f32; 2];
        let r = step(&table, &[], 3, 0.0, &[], &[], &[0.0, 0.0], &mut [], &mut tau);
        assert_eq!((r, tau), (Ok(Status::Ok), [1.5, -2.0]));
    }
}
