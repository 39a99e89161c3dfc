// The board run: generates the inputs, calls every generated function and
// prints every output's bits. Shared by the firmware crates (each main.rs
// includes it), so the
// output format has one implementation. targets/README.md specifies it.
//
// The including crate root must define, before `include!`-ing this file,
//   mod dynamics { include!(concat!(env!("OUT_DIR"), "/humanoid38.rs")); }
// and then call `run(&mut sink)` with a `Sink`. The scalar is the module's
// `dynamics::Real` (f32 or f64), chosen in the crate's build.rs.
//
// Everything here is panic-free by construction (no slice indexing with
// unchecked lengths, no core::fmt), which targets/check-no-panic.sh checks
// on the linked firmware.

pub mod inputs {
    include!("../inputs.rs");
}

use crate::dynamics::controller::{self, Status};
use crate::dynamics::{Real, NQ, NV};
use inputs::Draw as _;

/// A floating base has a quaternion (4 coordinates) for its 3 rotational
/// DoF; every other joint of a tauforge model has nq == nv.
const FLOATING_BASE: bool = NQ == NV + 1;

/// Format version printed in the header line.
pub const FORMAT_VERSION: u32 = 2;

/// Calls of `controller::step` (see inputs.rs).
const CONTROLLER_CALLS: usize = inputs::controller_calls(controller::N_ENTRIES);

/// Where the output bytes go (semihosting on the boards).
pub trait Sink {
    fn write(&mut self, bytes: &[u8]);
}

/// A scalar the board can run: bits for printing, sentinel; its inputs
/// come from [`inputs::Draw`].
pub trait BoardScalar: inputs::Draw {
    const NAME: &'static str;
    /// Hex digits printed per value (8 for f32, 16 for f64).
    const HEX_DIGITS: u32;
    /// Pre-fill of every output: a quiet NaN with payload 0xdead, so an
    /// output the function did not write shows up in the comparison.
    const SENTINEL: Self;
    fn bits(self) -> u64;
}

impl BoardScalar for f32 {
    const NAME: &'static str = "f32";
    const HEX_DIGITS: u32 = 8;
    const SENTINEL: f32 = f32::from_bits(0x7fc0_dead);
    #[inline]
    fn bits(self) -> u64 {
        self.to_bits() as u64
    }
}

impl BoardScalar for f64 {
    const NAME: &'static str = "f64";
    const HEX_DIGITS: u32 = 16;
    const SENTINEL: f64 = f64::from_bits(0x7ff8_0000_0000_dead);
    #[inline]
    fn bits(self) -> u64 {
        self.to_bits()
    }
}

/// Batches writes into 1 KiB chunks (one semihosting call per chunk).
struct Out<'a, S: Sink> {
    sink: &'a mut S,
    buf: [u8; 1024],
    len: usize,
}

impl<'a, S: Sink> Out<'a, S> {
    fn new(sink: &'a mut S) -> Self {
        Out { sink, buf: [0; 1024], len: 0 }
    }

    fn flush(&mut self) {
        if let Some(filled) = self.buf.get(..self.len) {
            self.sink.write(filled);
        }
        self.len = 0;
    }

    fn byte(&mut self, b: u8) {
        if self.len >= self.buf.len() {
            self.flush();
        }
        if let Some(slot) = self.buf.get_mut(self.len) {
            *slot = b;
            self.len += 1;
        }
    }

    fn bytes(&mut self, s: &[u8]) {
        for &b in s {
            self.byte(b);
        }
    }

    /// `digits` lowercase hex digits of `x`, zero-padded.
    fn hex(&mut self, x: u64, digits: u32) {
        const HEX: &[u8; 16] = b"0123456789abcdef";
        let mut i = digits;
        while i > 0 {
            i -= 1;
            self.byte(HEX[((x >> (4 * i)) & 0xf) as usize]);
        }
    }

    /// Decimal, no padding.
    fn dec(&mut self, mut x: usize) {
        let mut d = [0u8; 20];
        let mut n = 0;
        loop {
            if let Some(slot) = d.get_mut(n) {
                *slot = b'0' + (x % 10) as u8;
            }
            n += 1;
            x /= 10;
            if x == 0 || n >= d.len() {
                break;
            }
        }
        while n > 0 {
            n -= 1;
            if let Some(&c) = d.get(n) {
                self.byte(c);
            }
        }
    }

    /// One output line: `NAME SAMPLE HEX HEX ...\n`.
    fn line<'v>(&mut self, name: &str, sample: usize, values: impl IntoIterator<Item = &'v Real>) {
        self.bytes(name.as_bytes());
        self.byte(b' ');
        self.dec(sample);
        for &x in values {
            self.byte(b' ');
            self.hex(x.bits(), Real::HEX_DIGITS);
        }
        self.byte(b'\n');
    }
}

/// Frames whose placements are printed (each `dynamics::frame_placement_<name>`).
const FRAMES: &str = "l_sole,r_sole";

/// Writes the whole run to `sink`: header, SAMPLES blocks, `done`.
pub fn run<S: Sink>(sink: &mut S) {
    let mut out = Out::new(sink);
    out.bytes(b"tauforge-board ");
    out.dec(FORMAT_VERSION as usize);
    out.bytes(b" scalar=");
    out.bytes(Real::NAME.as_bytes());
    out.bytes(b" nq=");
    out.dec(NQ);
    out.bytes(b" nv=");
    out.dec(NV);
    out.bytes(b" samples=");
    out.dec(inputs::SAMPLES);
    out.bytes(b" seed=");
    out.hex(inputs::SEED, 16);
    out.bytes(b" frames=");
    out.bytes(FRAMES.as_bytes());
    out.bytes(b" controller=");
    out.dec(CONTROLLER_CALLS);
    out.byte(b'\n');

    let s = Real::SENTINEL;
    let mut rng = inputs::XorShift64::new(inputs::SEED);
    for k in 0..inputs::SAMPLES {
        let (mut q, mut v, mut a) = ([s; NQ], [s; NV], [s; NV]);
        Real::fill(&mut rng, FLOATING_BASE, &mut q, &mut v, &mut a);

        #[cfg(feature = "deliberate-panic")]
        {
            // An index the compiler cannot prove in bounds: brings in
            // core::panicking::panic_bounds_check. For the check's self-test.
            let i = (rng.next_u64() % 64) as usize;
            q[0] = q[i];
        }

        out.line("q", k, &q);
        out.line("v", k, &v);
        out.line("a", k, &a);

        let mut tau = [s; NV];
        dynamics::inverse_dynamics(&q, &v, &a, &mut tau);
        out.line("inverse_dynamics", k, &tau);

        let mut nle = [s; NV];
        dynamics::nonlinear_effects(&q, &v, &mut nle);
        out.line("nonlinear_effects", k, &nle);

        let mut g = [s; NV];
        dynamics::gravity(&q, &mut g);
        out.line("gravity", k, &g);

        let mut m = [[s; NV]; NV];
        dynamics::mass_matrix(&q, &mut m);
        out.line("mass_matrix", k, m.iter().flatten());

        let mut com = [s; 3];
        dynamics::center_of_mass(&q, &mut com);
        out.line("center_of_mass", k, &com);

        let mut ag = [[s; NV]; 6];
        dynamics::centroidal_momentum_matrix(&q, &mut ag);
        out.line("centroidal_momentum_matrix", k, ag.iter().flatten());

        let (mut rot, mut trans) = ([[s; 3]; 3], [s; 3]);
        dynamics::frame_placement_l_sole(&q, &mut rot, &mut trans);
        out.line("frame_placement_l_sole", k, rot.iter().flatten().chain(&trans));

        let (mut rot, mut trans) = ([[s; 3]; 3], [s; 3]);
        dynamics::frame_placement_r_sole(&q, &mut rot, &mut trans);
        out.line("frame_placement_r_sole", k, rot.iter().flatten().chain(&trans));
    }

    // The controller: CONTROLLER_CALLS ticks on inputs made from the gain
    // table's own entries (inputs.rs), each printed with its status.
    let mut rng = inputs::XorShift64::new(inputs::CONTROLLER_SEED);
    let table = &controller::TABLE;
    for k in 0..CONTROLLER_CALLS {
        let (e, kind, fault) = inputs::controller_case(k, controller::N_ENTRIES);
        let Some(entry) = table.get(e) else { break };
        let (mut lo, mut hi) = (entry.schedule, entry.schedule);
        for x in table.iter().filter(|x| x.set == entry.set) {
            if x.schedule < lo {
                lo = x.schedule;
            }
            if x.schedule > hi {
                hi = x.schedule;
            }
        }
        let (mut q, mut v) = ([s; NQ], [s; NV]);
        let mut sched = Real::controller_state(&mut rng, FLOATING_BASE, kind, entry.q0, entry.schedule, lo, hi, &mut q, &mut v);
        let mut set = entry.set;
        if let Some(f) = fault {
            Real::controller_fault(f, &mut q, &mut v, &mut sched, &mut set);
        }
        let mut tau = [s; controller::NU];
        let status: u64 = match controller::step(set, sched, &q, &v, &mut tau) {
            Ok(Status::Ok) => 0,
            Ok(Status::Saturated) => 1,
            Ok(Status::SafeTorqueOffInput) => 2,
            Ok(Status::SafeTorqueOffOutput) => 3,
            Err(_) => 4,
        };
        out.line("controller_q", k, &q);
        out.line("controller_v", k, &v);
        out.line("controller_schedule", k, &[sched]);
        out.bytes(b"controller_status ");
        out.dec(k);
        out.byte(b' ');
        out.hex(set as u64, 4);
        out.byte(b' ');
        out.hex(status, 1);
        out.byte(b'\n');
        out.line("controller_step", k, &tau);
    }
    out.bytes(b"done\n");
    out.flush();
}
