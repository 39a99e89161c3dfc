//! tauforge tick cost under QEMU: every controller kind of one robot, one
//! tick at a time between two marker functions, with the stack painted.
//!
//! targets/tick-cost.sh builds this once per (robot, board), runs it under
//! QEMU with the instruction-counting plugin (`targets/insn-count/`) and makes the table
//! of docs/boards.md. For each measured call the firmware prints one line
//!
//! ```text
//! tick KIND CASE STATUS STACK_BYTES MULTIPLY_ADDS
//! ```
//!
//! (MULTIPLY_ADDS: those of K·x in a scheduled-LQR tick, NU·2NV per table
//! entry it evaluates; 0 for the other kinds).
//!
//! in the order of the marker pairs, so the plugin's k-th count belongs to
//! the k-th `tick` line (the first pair is the empty call the script
//! subtracts). Then one `data KIND BYTES` line per kind (the bytes of the
//! constants its tick reads), `stack-floor BYTES` (the painted depth) and
//! `done`.

#![no_std]
#![no_main]

use core::hint::black_box;
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hio};

/// The robot's module with `controller` (kind `lqr`) and `reduced` (k2, k5).
#[allow(clippy::all, dead_code, unused)]
mod dynamics {
    include!(concat!(env!("OUT_DIR"), "/module.rs"));
}

/// The same config with `kind = "lqr-momentum"` (its `controller` only is used).
#[allow(clippy::all, dead_code, unused)]
mod momentum {
    include!(concat!(env!("OUT_DIR"), "/momentum.rs"));
}

#[allow(dead_code)]
mod inputs {
    include!("../../inputs.rs");
}

use dynamics::controller::{self, Status, TickError, NU};
use dynamics::{Real, NQ, NV};
use inputs::Draw as _;

const FLOATING_BASE: bool = NQ == NV + 1;

/// Marks the start of a measured call. `#[no_mangle]` so the script finds
/// its address; the empty `asm!` (which may touch memory) keeps LLVM from
/// deleting the call or moving loads and stores across it.
#[no_mangle]
#[inline(never)]
pub extern "C" fn tf_mark_begin() {
    // SAFETY: no instruction. The comment differs from tf_mark_end's, so
    // the two functions are not merged into one address.
    unsafe { core::arch::asm!("/* tf_mark_begin */", options(nostack, preserves_flags)) }
}

/// Marks the end of a measured call (see [`tf_mark_begin`]).
#[no_mangle]
#[inline(never)]
pub extern "C" fn tf_mark_end() {
    // SAFETY: no instruction (see tf_mark_begin).
    unsafe { core::arch::asm!("/* tf_mark_end */", options(nostack, preserves_flags)) }
}

/// One measured call's inputs.
struct State {
    set: u16,
    schedule: Real,
    q: [Real; NQ],
    v: [Real; NV],
    a: [Real; NV],
}

/// Output of any tick: τ (the first NU) or, for inverse dynamics, NV values.
type Out = [Real; NV];

/// A tick under test. Called through a function pointer hidden from the
/// optimizer, so it runs in its own frame below the measuring one.
type Tick = fn(&State, &mut Out) -> u32;

fn code(r: Result<Status, TickError>) -> u32 {
    match r {
        Ok(Status::Ok) => 0,
        Ok(Status::Saturated) => 1,
        Ok(Status::SafeTorqueOffInput) => 2,
        Ok(Status::SafeTorqueOffOutput) => 3,
        Err(_) => 4,
    }
}

/// τ as the first NU values of `out`.
fn tau(out: &mut Out) -> Option<&mut [Real; NU]> {
    out.get_mut(..NU).and_then(|s| <&mut [Real; NU]>::try_from(s).ok())
}

#[inline(never)]
fn tick_empty(_: &State, _: &mut Out) -> u32 {
    0
}

#[inline(never)]
fn tick_lqr(s: &State, out: &mut Out) -> u32 {
    tau(out).map_or(9, |t| code(controller::step(s.set, s.schedule, &s.q, &s.v, t)))
}

#[inline(never)]
fn tick_lqr_momentum(s: &State, out: &mut Out) -> u32 {
    tau(out).map_or(9, |t| {
        code(momentum::controller::step(s.set, s.schedule, &s.q, &s.v, t))
    })
}

#[inline(never)]
fn tick_k2(s: &State, out: &mut Out) -> u32 {
    tau(out).map_or(9, |t| code(dynamics::reduced::k2::Controller.step(&s.q, &s.v, t)))
}

#[inline(never)]
fn tick_k5(s: &State, out: &mut Out) -> u32 {
    tau(out).map_or(9, |t| code(dynamics::reduced::k5::Controller.step(&s.q, &s.v, t)))
}

#[inline(never)]
fn tick_inverse_dynamics(s: &State, out: &mut Out) -> u32 {
    dynamics::inverse_dynamics(&s.q, &s.v, &s.a, out);
    0
}

/// The scheduled LQR tick, then inverse dynamics at the same (q, v) and the
/// state's a (the RNEA a feed-forward needs; the contact-force split of the
/// host's `lqr-id` is not emitted).
#[inline(never)]
fn tick_lqr_id(s: &State, out: &mut Out) -> u32 {
    let st = tick_lqr(s, out);
    let mut id = [0.0; NV];
    dynamics::inverse_dynamics(&s.q, &s.v, &s.a, &mut id);
    black_box(&id);
    st
}

/// Stack paint.
const PATTERN: u32 = 0xC5AC_CE55;
/// Deepest stack painted below the measuring frame.
const PAINT: usize = 256 * 1024;
/// Unpainted gap just below the measuring frame: room for `paint`'s own
/// frame (it is a leaf; it keeps its state in registers).
const GUARD: usize = 64;

extern "C" {
    /// End of .bss/.data: the lowest address the stack may reach (cortex-m-rt's link.x).
    static __sheap: u32;
}

#[inline(never)]
fn paint(lo: usize, hi: usize) {
    let mut p = lo;
    while p < hi {
        // SAFETY: [lo, hi) is free stack below the caller's frame (see measure).
        unsafe { (p as *mut u32).write_volatile(PATTERN) };
        p += 4;
    }
}

/// The lowest word in [lo, hi) that is no longer the pattern (hi if none).
fn high_water(lo: usize, hi: usize) -> usize {
    let mut p = lo;
    // SAFETY: reads of the region `paint` wrote.
    while p < hi && unsafe { (p as *const u32).read_volatile() } == PATTERN {
        p += 4;
    }
    p
}

/// Runs `f(s, out)` between the markers with the stack painted below this
/// frame; returns (status, bytes of stack the call used).
#[inline(never)]
fn measure(f: Tick, s: &State, out: &mut Out) -> (u32, usize) {
    let f = black_box(f);
    let sp = cortex_m::register::msp::read() as usize;
    let floor = core::ptr::addr_of!(__sheap) as usize;
    let lo = sp.saturating_sub(PAINT).max(floor);
    let hi = sp - GUARD;
    paint(lo, hi);
    tf_mark_begin();
    let status = f(black_box(s), out);
    tf_mark_end();
    black_box(&*out);
    (status, sp - high_water(lo, hi))
}

struct Host(Option<hio::HostStream>);

impl Host {
    fn bytes(&mut self, b: &[u8]) {
        if let Some(h) = self.0.as_mut() {
            let _ = h.write_all(b);
        }
    }

    fn dec(&mut self, mut x: usize) {
        let mut d = [0u8; 20];
        let mut n = d.len();
        loop {
            n -= 1;
            if let Some(c) = d.get_mut(n) {
                *c = b'0' + (x % 10) as u8;
            }
            x /= 10;
            if x == 0 || n == 0 {
                break;
            }
        }
        if let Some(s) = d.get(n..) {
            self.bytes(s);
        }
    }

    fn tick(&mut self, kind: &str, case: usize, (status, stack): (u32, usize), macs: usize) {
        self.bytes(b"tick ");
        self.bytes(kind.as_bytes());
        self.bytes(b" ");
        self.dec(case);
        self.bytes(b" ");
        self.dec(status as usize);
        self.bytes(b" ");
        self.dec(stack);
        self.bytes(b" ");
        self.dec(macs);
        self.bytes(b"\n");
    }

    fn data(&mut self, kind: &str, scalars: usize) {
        self.bytes(b"data ");
        self.bytes(kind.as_bytes());
        self.bytes(b" ");
        self.dec(scalars * core::mem::size_of::<Real>());
        self.bytes(b"\n");
    }
}

/// The controller states of `table` (inputs.rs: four per entry, below,
/// near, above and inside its set's schedule range; no faults), with a
/// from the sample generator.
fn controller_states(
    table: &[tauforge_runtime::control::GainEntry<'static, Real>],
    mut each: impl FnMut(usize, &State),
) {
    let mut rng = inputs::XorShift64::new(inputs::CONTROLLER_SEED);
    let mut arng = inputs::XorShift64::new(inputs::SEED);
    let n = table.len();
    for k in 0..n * inputs::CONTROLLER_PER_ENTRY {
        let (e, kind, _) = inputs::controller_case(k, n);
        let Some(entry) = table.get(e) else { break };
        let (mut lo, mut hi) = (entry.schedule, entry.schedule);
        for x in table.iter().filter(|x| x.set == entry.set) {
            lo = if x.schedule < lo { x.schedule } else { lo };
            hi = if x.schedule > hi { x.schedule } else { hi };
        }
        let mut s = State {
            set: entry.set,
            schedule: 0.0,
            q: [0.0; NQ],
            v: [0.0; NV],
            a: [0.0; NV],
        };
        let (mut q, mut v) = ([0.0; NQ], [0.0; NV]);
        Real::fill(&mut arng, FLOATING_BASE, &mut q, &mut v, &mut s.a);
        s.schedule = Real::controller_state(
            &mut rng,
            FLOATING_BASE,
            kind,
            entry.q0,
            entry.schedule,
            lo,
            hi,
            &mut s.q,
            &mut s.v,
        );
        each(k, &s);
    }
}

/// Multiply-adds of K·x in one scheduled-LQR tick at `s`: NU·2NV per
/// entry the lookup selects (two when it blends).
fn multiply_adds(table: &[tauforge_runtime::control::GainEntry<'static, Real>], s: &State) -> usize {
    let entries = match tauforge_runtime::control::lookup(table, s.set, s.schedule) {
        Ok(b) if b.w == 0.0 => 1,
        Ok(_) => 2,
        Err(_) => 0,
    };
    entries * NU * 2 * NV
}

fn table_scalars(table: &[tauforge_runtime::control::GainEntry<'static, Real>]) -> usize {
    table
        .iter()
        .map(|e| 1 + e.q0.len() + e.tau0.len() + e.k.len())
        .sum::<usize>()
        + controller::EFFORT_LIMIT.len()
}

fn reduced_scalars(g: &tauforge_runtime::control::ReducedGains<'static, Real>) -> usize {
    g.q0.len()
        + g.tau0.len()
        + g.u_bar_t.len()
        + g.k_hat.len()
        + g.t_map.len()
        + g.null.len()
        + 2
        + g.effort_limit.len()
}

#[entry]
fn main() -> ! {
    let mut host = Host(hio::hstdout().ok());
    let mut out: Out = [0.0; NV];
    let blank = State {
        set: 0,
        schedule: 0.0,
        q: [0.0; NQ],
        v: [0.0; NV],
        a: [0.0; NV],
    };
    host.tick("empty", 0, measure(tick_empty, &blank, &mut out), 0);

    let kinds: [(&str, Tick); 5] = [
        ("lqr", tick_lqr),
        ("lqr+inverse_dynamics", tick_lqr_id),
        ("k2", tick_k2),
        ("k5", tick_k5),
        ("lqr-momentum", tick_lqr_momentum),
    ];
    for (name, f) in kinds {
        let table: &[_] = if name == "lqr-momentum" {
            &momentum::controller::TABLE
        } else {
            &controller::TABLE
        };
        controller_states(table, |k, s| {
            let macs = if name.starts_with("lqr") {
                multiply_adds(table, s)
            } else {
                0
            };
            host.tick(name, k, measure(f, s, &mut out), macs)
        });
    }
    let mut rng = inputs::XorShift64::new(inputs::SEED);
    for k in 0..inputs::SAMPLES {
        let mut s = State {
            set: 0,
            schedule: 0.0,
            q: [0.0; NQ],
            v: [0.0; NV],
            a: [0.0; NV],
        };
        Real::fill(&mut rng, FLOATING_BASE, &mut s.q, &mut s.v, &mut s.a);
        host.tick("inverse_dynamics", k, measure(tick_inverse_dynamics, &s, &mut out), 0);
    }

    host.data("lqr", table_scalars(&controller::TABLE));
    host.data("lqr-momentum", table_scalars(&momentum::controller::TABLE));
    host.data("k2", reduced_scalars(&dynamics::reduced::k2::GAINS));
    host.data("k5", reduced_scalars(&dynamics::reduced::k5::GAINS));
    host.bytes(b"stack-floor ");
    host.dec(PAINT - GUARD);
    host.bytes(b"\ndone\n");
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}

#[exception]
unsafe fn HardFault(_frame: &ExceptionFrame) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
