// Deterministic test inputs for the board runs: ONE implementation, used by
// the firmware (targets/common/run.rs includes it) and by host-side tests
// (`mod inputs { include!("../targets/inputs.rs"); }`).
//
// Plain `//` comments only: this file is pulled in with `include!`, where
// inner attributes and `//!` docs are not allowed. It is `no_std`-clean and
// needs the `libm` crate (for `sqrt`/`sqrtf`) in the including crate.
//
// Bit-exactness: the random bits are integers; they become floats only
// through exact operations (an integer of at most 24/53 bits converted to
// f32/f64, a multiplication by a power of two, and `- 1`, all exact). The
// only rounded operations are in the quaternion normalisation, which uses
// IEEE mul/add/div and a correctly rounded sqrt, in the same order
// everywhere, with no fused multiply-add. So every machine gets the same bits.
//
// Draw order for one sample, each draw consuming exactly one `next_u64()`:
//   1. floating base (only when `floating_base` and q.len() >= 7):
//      q[0], q[1], q[2]  (base position, uniform in [-1, 1))
//      then the quaternion (x, y, z, w) = (q[3], q[4], q[5], q[6]):
//        repeat: draw x, y, z, w uniform in [-1, 1);
//                n2 = ((x*x + y*y) + z*z) + w*w
//        until 1/16 <= n2 <= 1 (rejection sampling; both bounds inclusive);
//        n = sqrt(n2); q[3..7] = x/n, y/n, z/n, w/n
//   2. every remaining entry of q (the joints), in index order
//   3. every entry of v, in index order
//   4. every entry of a, in index order
// K samples come from one generator seeded with SEED, one after the other.

/// Seed of the board runs.
pub const SEED: u64 = 0x5EED_7A0F_0D6E_2026;

/// Number of samples each board computes and prints.
pub const SAMPLES: usize = 16;

/// Marsaglia's xorshift64 (shifts 13, 7, 17). The state must not be 0.
#[derive(Clone, Debug)]
pub struct XorShift64 {
    state: u64,
}

impl XorShift64 {
    /// A generator; a zero seed (the one fixed point) is replaced by SEED.
    pub const fn new(seed: u64) -> Self {
        XorShift64 {
            state: if seed == 0 { SEED } else { seed },
        }
    }

    /// Advances the state and returns it.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.state;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.state = x;
        x
    }

    /// Uniform f64 in [-1, 1): the top 53 bits, exactly scaled.
    #[inline]
    pub fn unit_f64(&mut self) -> f64 {
        // 2^-53 as an exact literal; (x >> 11) < 2^53 converts exactly.
        ((self.next_u64() >> 11) as f64) * (1.0 / 9_007_199_254_740_992.0) * 2.0 - 1.0
    }

    /// Uniform f32 in [-1, 1): the top 24 bits, exactly scaled.
    #[inline]
    pub fn unit_f32(&mut self) -> f32 {
        // 2^-24 as an exact literal; (x >> 40) < 2^24 converts exactly.
        ((self.next_u64() >> 40) as f32) * (1.0 / 16_777_216.0) * 2.0 - 1.0
    }
}

/// Fills one sample (q, v, a) in f64, in the documented draw order.
pub fn fill_f64(rng: &mut XorShift64, floating_base: bool, q: &mut [f64], v: &mut [f64], a: &mut [f64]) {
    let joints: &mut [f64] = match (floating_base, q) {
        (true, [px, py, pz, qx, qy, qz, qw, joints @ ..]) => {
            *px = rng.unit_f64();
            *py = rng.unit_f64();
            *pz = rng.unit_f64();
            loop {
                let x = rng.unit_f64();
                let y = rng.unit_f64();
                let z = rng.unit_f64();
                let w = rng.unit_f64();
                let n2 = ((x * x + y * y) + z * z) + w * w;
                if (0.0625..=1.0).contains(&n2) {
                    let n = libm::sqrt(n2);
                    *qx = x / n;
                    *qy = y / n;
                    *qz = z / n;
                    *qw = w / n;
                    break;
                }
            }
            joints
        }
        (_, all) => all,
    };
    for x in joints.iter_mut().chain(v.iter_mut()).chain(a.iter_mut()) {
        *x = rng.unit_f64();
    }
}

/// Fills one sample (q, v, a) in f32, in the documented draw order.
pub fn fill_f32(rng: &mut XorShift64, floating_base: bool, q: &mut [f32], v: &mut [f32], a: &mut [f32]) {
    let joints: &mut [f32] = match (floating_base, q) {
        (true, [px, py, pz, qx, qy, qz, qw, joints @ ..]) => {
            *px = rng.unit_f32();
            *py = rng.unit_f32();
            *pz = rng.unit_f32();
            loop {
                let x = rng.unit_f32();
                let y = rng.unit_f32();
                let z = rng.unit_f32();
                let w = rng.unit_f32();
                let n2 = ((x * x + y * y) + z * z) + w * w;
                if (0.0625..=1.0).contains(&n2) {
                    let n = libm::sqrtf(n2);
                    *qx = x / n;
                    *qy = y / n;
                    *qz = z / n;
                    *qw = w / n;
                    break;
                }
            }
            joints
        }
        (_, all) => all,
    };
    for x in joints.iter_mut().chain(v.iter_mut()).chain(a.iter_mut()) {
        *x = rng.unit_f32();
    }
}

// ---------------------------------------------------------------------------
// Controller inputs (the emitted `controller::step`), format version 2.
//
// CONTROLLER_PER_ENTRY calls per gain-table entry, in table order, then
// CONTROLLER_EXTRA calls on entry 0's state with a fault injected; one
// generator seeded with CONTROLLER_SEED for all of them. Case `kind` of an
// entry (set `set`, schedule `own`, nominal `q0`; `lo`/`hi` the smallest and
// largest schedule of its set), all in the board's scalar:
//   state: q = q0; q[0..3] += 0.05*u (base position);
//          q[3..7] += 0.05*u each, then renormalised exactly as in
//          fill_*: n2 = ((x*x + y*y) + z*z) + w*w, n = sqrt(n2), x/n ...;
//          every joint q[7..] += 0.1*u; then v[j] = 0.5*u for every j
//          (u: one draw each, in index order; the base only with a
//          floating base, else every q[j] += 0.1*u)
//   schedule: kind 0: lo - 0.25 (below the range, clamped)
//             kind 1: own + 0.05*u (near the entry)
//             kind 2: hi + 0.25 (above the range, clamped)
//             kind 3: lo + (hi - lo) * (0.5*u + 0.5) (inside the range)
// Extra calls (kind 1 state of entry 0, then): 0: q[NQ-1] = NaN;
// 1: v[0] = +inf; 2: schedule = NaN (these three: safe torque off);
// 3: set = u16::MAX (an unknown set: an error, zero torques).

/// Seed of the controller inputs.
pub const CONTROLLER_SEED: u64 = 0xC0DE_5EED_0F0D_2026;
/// Controller calls per gain-table entry.
pub const CONTROLLER_PER_ENTRY: usize = 4;
/// Controller calls with an injected fault, after the per-entry ones.
pub const CONTROLLER_EXTRA: usize = 4;

/// Number of controller calls for a table of `n_entries` entries.
pub const fn controller_calls(n_entries: usize) -> usize {
    n_entries * CONTROLLER_PER_ENTRY + CONTROLLER_EXTRA
}

/// Call `k`: (entry index, case kind, injected fault if any).
pub const fn controller_case(k: usize, n_entries: usize) -> (usize, usize, Option<usize>) {
    if k < n_entries * CONTROLLER_PER_ENTRY {
        (k / CONTROLLER_PER_ENTRY, k % CONTROLLER_PER_ENTRY, None)
    } else {
        (0, 1, Some(k - n_entries * CONTROLLER_PER_ENTRY))
    }
}

macro_rules! controller_inputs {
    ($state:ident, $fault:ident, $t:ty, $unit:ident, $sqrt:path) => {
        /// One controller call's state and schedule value (see above).
        #[allow(clippy::too_many_arguments)]
        pub fn $state(
            rng: &mut XorShift64,
            floating_base: bool,
            kind: usize,
            q0: &[$t],
            own: $t,
            lo: $t,
            hi: $t,
            q: &mut [$t],
            v: &mut [$t],
        ) -> $t {
            for (x, &x0) in q.iter_mut().zip(q0) {
                *x = x0;
            }
            let joints: &mut [$t] = match (floating_base, q) {
                (true, [px, py, pz, qx, qy, qz, qw, joints @ ..]) => {
                    *px += 0.05 * rng.$unit();
                    *py += 0.05 * rng.$unit();
                    *pz += 0.05 * rng.$unit();
                    let x = *qx + 0.05 * rng.$unit();
                    let y = *qy + 0.05 * rng.$unit();
                    let z = *qz + 0.05 * rng.$unit();
                    let w = *qw + 0.05 * rng.$unit();
                    let n = $sqrt(((x * x + y * y) + z * z) + w * w);
                    *qx = x / n;
                    *qy = y / n;
                    *qz = z / n;
                    *qw = w / n;
                    joints
                }
                (_, all) => all,
            };
            for x in joints.iter_mut() {
                *x += 0.1 * rng.$unit();
            }
            for x in v.iter_mut() {
                *x = 0.5 * rng.$unit();
            }
            match kind {
                0 => lo - 0.25,
                1 => own + 0.05 * rng.$unit(),
                2 => hi + 0.25,
                _ => lo + (hi - lo) * (0.5 * rng.$unit() + 0.5),
            }
        }

        /// Injects fault `fault` (see above) into a controller call.
        pub fn $fault(fault: usize, q: &mut [$t], v: &mut [$t], schedule: &mut $t, set: &mut u16) {
            match fault {
                0 => {
                    if let Some(x) = q.last_mut() {
                        *x = <$t>::NAN;
                    }
                }
                1 => {
                    if let Some(x) = v.first_mut() {
                        *x = <$t>::INFINITY;
                    }
                }
                2 => *schedule = <$t>::NAN,
                _ => *set = u16::MAX,
            }
        }
    };
}

controller_inputs!(controller_state_f64, controller_fault_f64, f64, unit_f64, libm::sqrt);
controller_inputs!(controller_state_f32, controller_fault_f32, f32, unit_f32, libm::sqrtf);

/// The draws above under one name per scalar, for code generic over the
/// board's `f32`/`f64` (the firmware's run and the host's board
/// comparison): each method is the matching `_f32`/`_f64` function.
pub trait Draw: Copy {
    /// One sample (q, v, a): [`fill_f64`] / [`fill_f32`].
    fn fill(rng: &mut XorShift64, floating_base: bool, q: &mut [Self], v: &mut [Self], a: &mut [Self]);
    /// One controller call's state and schedule value:
    /// [`controller_state_f64`] / [`controller_state_f32`].
    #[allow(clippy::too_many_arguments)]
    fn controller_state(
        rng: &mut XorShift64,
        floating_base: bool,
        kind: usize,
        q0: &[Self],
        own: Self,
        lo: Self,
        hi: Self,
        q: &mut [Self],
        v: &mut [Self],
    ) -> Self;
    /// An injected fault: [`controller_fault_f64`] / [`controller_fault_f32`].
    fn controller_fault(fault: usize, q: &mut [Self], v: &mut [Self], schedule: &mut Self, set: &mut u16);
}

macro_rules! draw_impl {
    ($t:ty, $fill:ident, $state:ident, $fault:ident) => {
        impl Draw for $t {
            #[inline]
            fn fill(rng: &mut XorShift64, floating_base: bool, q: &mut [$t], v: &mut [$t], a: &mut [$t]) {
                $fill(rng, floating_base, q, v, a)
            }
            #[inline]
            fn controller_state(
                rng: &mut XorShift64,
                floating_base: bool,
                kind: usize,
                q0: &[$t],
                own: $t,
                lo: $t,
                hi: $t,
                q: &mut [$t],
                v: &mut [$t],
            ) -> $t {
                $state(rng, floating_base, kind, q0, own, lo, hi, q, v)
            }
            #[inline]
            fn controller_fault(fault: usize, q: &mut [$t], v: &mut [$t], schedule: &mut $t, set: &mut u16) {
                $fault(fault, q, v, schedule, set)
            }
        }
    };
}

draw_impl!(f64, fill_f64, controller_state_f64, controller_fault_f64);
draw_impl!(f32, fill_f32, controller_state_f32, controller_fault_f32);
