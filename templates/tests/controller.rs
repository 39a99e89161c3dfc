//! Bit-for-bit equivalence of the emitted controller with the engine side:
//! the generator's design (re-run here from the crate's config) cast to
//! `Real` through the engine's `Scalar::from_f64` must equal the emitted
//! `const` tables, and `controller::step` must equal the engine-side law
//! (`tauforge::control::law`) on seeded random states around every nominal
//! pose, including non-finite ones (safe torque off). Equivalent: `to_bits()`
//! equal, except the sign of an exact zero (counted and reported).

use generated::controller;
use robot as generated;
use tauforge::control::law::EngineController;
use tauforge::verify::{Spec, Tally};

type Real = generated::Real;

/// Number of random states (at least 10,000; `TAUFORGE_SAMPLES` overrides).
fn samples() -> usize {
    std::env::var("TAUFORGE_SAMPLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000)
}

/// xorshift64*, uniform in [−1, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn below(&mut self, n: usize) -> usize {
        (((self.next() + 1.0) * 0.5 * n as f64) as usize).min(n - 1)
    }
}

fn bits(xs: &[Real]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits() as u64).collect()
}

#[test]
fn controller_equivalence_with_the_engine() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let spec = Spec::from_manifest(include_str!("../Cargo.toml"), dir).expect("tauforge metadata");
    let model = spec.load_model().expect("the robot this crate was generated from");
    let designed = spec
        .design_controller(&model)
        .expect("the controller this crate was generated from");
    let engine = EngineController::<Real>::new(&model, &designed.schedule);

    // 1. The tables, bit for bit.
    assert_eq!(engine.entries.len(), controller::N_ENTRIES, "entries");
    assert_eq!(engine.layout.as_slice(), controller::LAYOUT.as_slice(), "layout");
    assert_eq!(
        bits(&engine.effort_limit),
        bits(&controller::EFFORT_LIMIT),
        "effort limits"
    );
    for (k, (e, g)) in engine.entries.iter().zip(controller::TABLE.iter()).enumerate() {
        assert_eq!(e.set, g.set, "entry {k}: set");
        assert_eq!(e.schedule.to_bits(), g.schedule.to_bits(), "entry {k}: schedule");
        assert_eq!(bits(&e.q0), bits(g.q0), "entry {k}: q0");
        assert_eq!(bits(&e.tau0), bits(g.tau0), "entry {k}: tau0");
        assert_eq!(bits(&e.k), bits(g.k), "entry {k}: K");
    }

    // 2. The tick.
    let (nq, nv, nu) = (generated::NQ, generated::NV, controller::NU);
    let mut rng = Rng(0x7A0F_C0DE_0000_0001);
    let mut tally = Tally::default();
    let mut statuses = std::collections::BTreeMap::<String, usize>::new();
    let n = samples();
    for s in 0..n {
        let e = &designed.schedule.entries[rng.below(designed.schedule.entries.len())];
        let set = e.set as u16;
        let (lo, hi) = designed
            .schedule
            .entries
            .iter()
            .filter(|x| x.set == e.set)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x.schedule), b.max(x.schedule))
            });
        // Inside the range and past both ends (clamped).
        let sched = lo + (hi - lo + 0.4) * (rng.next() + 1.0) * 0.5 - 0.2;
        let mut q = e.q0.clone();
        for x in q.iter_mut().take(3) {
            *x += 0.05 * rng.next();
        }
        for x in q.iter_mut().skip(7) {
            *x += 0.1 * rng.next();
        }
        // A small base rotation: perturb the quaternion and renormalize.
        for x in q.iter_mut().skip(3).take(4) {
            *x += 0.05 * rng.next();
        }
        let norm = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        for x in q.iter_mut().skip(3).take(4) {
            *x /= norm;
        }
        let v: Vec<f64> = (0..nv).map(|_| 0.5 * rng.next()).collect();
        let mut q: Vec<Real> = q.into_iter().map(|x| x as Real).collect();
        let mut v: Vec<Real> = v.into_iter().map(|x| x as Real).collect();
        let mut sched = sched as Real;
        // Every 101st state carries a non-finite value somewhere.
        if s % 101 == 100 {
            match rng.below(3) {
                0 => q[rng.below(nq)] = Real::NAN,
                1 => v[rng.below(nv)] = Real::INFINITY,
                _ => sched = Real::NAN,
            }
        }
        let qa: &[Real; generated::NQ] = q.as_slice().try_into().expect("nq");
        let va: &[Real; generated::NV] = v.as_slice().try_into().expect("nv");
        let mut out = [0.0 as Real; controller::NU];
        let got = controller::step(set, sched, qa, va, &mut out);
        let mut want = vec![0.0 as Real; nu];
        let expect = engine.step(set, sched, &q, &v, &mut want);
        assert_eq!(got, expect, "state {s}: status");
        *statuses.entry(format!("{got:?}")).or_default() += 1;
        tally.compare("controller::step", s, &out, &want);
    }
    // An unknown set is an error with zero torques.
    let e = &engine.entries[0];
    let qa: &[Real; generated::NQ] = e.q0.as_slice().try_into().expect("nq");
    let mut out = [1.0 as Real; controller::NU];
    assert!(controller::step(u16::MAX, 0.0, qa, &[0.0; generated::NV], &mut out).is_err());
    assert!(out.iter().all(|&t| t == 0.0));
    eprintln!(
        "{n} random states, scalar {}, statuses {statuses:?}:\n{}",
        core::any::type_name::<Real>(),
        tally.report()
    );
    if let Err(e) = tally.check() {
        panic!("{e}");
    }
}
