//! The emitted `inverse_dynamics` of talos_full_v2, hyq_no_sensors and
//! ur5_robot with the inputs of `generator/benches/generated` (same
//! xorshift sequence, unit quaternion in q[3..7] for the free-flyers), and
//! nothing else: no engine and no URDF parsing, whose own code built for
//! a newer CPU valgrind may not decode. Run by
//! `generator/benches/generated_cpu.sh`.
//!
//! - `bench-cpu --loop ROBOT N`: N calls in `call_loop`, for callgrind's
//!   `--toggle-collect='*call_loop*'`;
//! - `bench-cpu bits`: one line per robot with a digest of every output
//!   bit on the 64 inputs, to compare two builds bit for bit.

use std::hint::black_box;

type Input<const NQ: usize, const NV: usize> = ([f64; NQ], [f64; NV], [f64; NV]);
type GenFn<const NQ: usize, const NV: usize> = fn(&[f64; NQ], &[f64; NV], &[f64; NV], &mut [f64; NV]);

/// As `inputs` of generator/benches/generated (64 of them).
fn inputs<const NQ: usize, const NV: usize>(free_flyer: bool) -> Vec<Input<NQ, NV>> {
    let mut s: u64 = 0x9E3779B97F4A7C15;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..64)
        .map(|_| {
            let mut q = [0.0; NQ];
            q.iter_mut().for_each(|x| *x = next());
            if free_flyer {
                let n = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
                q[3..7].iter_mut().for_each(|x| *x /= n);
            }
            let mut v = [0.0; NV];
            v.iter_mut().for_each(|x| *x = next());
            let mut a = [0.0; NV];
            a.iter_mut().for_each(|x| *x = next());
            (q, v, a)
        })
        .collect()
}

#[inline(never)]
fn call_loop<const NQ: usize, const NV: usize>(f: GenFn<NQ, NV>, xs: &[Input<NQ, NV>], n: usize) {
    let mut tau = [0.0; NV];
    for k in 0..n {
        let (q, v, a) = &xs[k % xs.len()];
        f(black_box(q), black_box(v), black_box(a), black_box(&mut tau));
        black_box(&tau);
    }
}

/// FNV-1a over the bits of every output on every input.
fn digest<const NQ: usize, const NV: usize>(f: GenFn<NQ, NV>, xs: &[Input<NQ, NV>]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for (q, v, a) in xs {
        let mut tau = [0.0; NV];
        f(q, v, a, &mut tau);
        for t in tau {
            h = (h ^ t.to_bits()).wrapping_mul(0x100000001b3);
        }
    }
    h
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("--loop") => {
            let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
            match args.get(1).map(String::as_str) {
                Some("talos_full_v2") => call_loop(gen_talos::inverse_dynamics, &inputs(true), n),
                Some("hyq_no_sensors") => call_loop(gen_hyq::inverse_dynamics, &inputs(true), n),
                Some("ur5_robot") => call_loop(gen_ur5::inverse_dynamics, &inputs(false), n),
                other => {
                    eprintln!("unknown robot {other:?}");
                    std::process::exit(2)
                }
            }
        }
        Some("bits") => {
            println!("talos_full_v2 {:016x}", digest(gen_talos::inverse_dynamics, &inputs(true)));
            println!("hyq_no_sensors {:016x}", digest(gen_hyq::inverse_dynamics, &inputs(true)));
            println!("ur5_robot {:016x}", digest(gen_ur5::inverse_dynamics, &inputs(false)));
        }
        _ => {
            eprintln!("usage: bench-cpu --loop ROBOT N | bits");
            std::process::exit(2)
        }
    }
}
