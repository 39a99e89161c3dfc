//! Bit-for-bit equivalence of the emitted reduced-model controllers
//! (`reduced::*`, Yamane 2012) with the engine side: the generator's design,
//! re-run here from the crate's config and cast to `Real` through
//! `Scalar::from_f64`, must equal every emitted constant, and each
//! `reduced::NAME::Controller::step` (through `reduced::CONTROLLERS`) must
//! equal the engine-side tick (`tauforge::reduce::law`) on seeded random
//! states around its pose, including non-finite ones. Equivalent:
//! `to_bits()` equal, except the sign of an exact zero (counted).

use generated::{controller, reduced};
use robot as generated;
use tauforge::reduce::law::EngineReduced;
use tauforge::verify::{Spec, Tally};

type Real = generated::Real;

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
}

fn bits(xs: &[Real]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits() as u64).collect()
}

#[test]
fn reduced_equivalence_with_the_engine() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let spec = Spec::from_manifest(include_str!("../Cargo.toml"), dir).expect("tauforge metadata");
    let model = spec.load_model().expect("the robot this crate was generated from");
    let designed = spec
        .design_controller(&model)
        .expect("the controller this crate was generated from");
    assert_eq!(
        designed.reduced.len(),
        reduced::CONTROLLERS.len(),
        "reduced controllers"
    );
    let n = samples();
    let mut tally = Tally::default();
    for (i, d) in designed.reduced.iter().enumerate() {
        assert_eq!(reduced::NAMES[i], d.name);
        let engine = EngineReduced::<Real>::new(
            &model,
            &d.controller,
            d.options.joint_pd,
            &designed.schedule.effort_limit,
        );
        let g = &reduced::CONTROLLERS[i];
        assert_eq!(engine.k, g.k, "{}: k", d.name);
        assert_eq!(bits(&engine.q0), bits(g.q0), "{}: q0", d.name);
        assert_eq!(bits(&engine.tau0), bits(g.tau0), "{}: tau0", d.name);
        assert_eq!(bits(&engine.u_bar_t), bits(g.u_bar_t), "{}: U_BAR_T", d.name);
        assert_eq!(bits(&engine.k_hat), bits(g.k_hat), "{}: K_HAT", d.name);
        assert_eq!(bits(&engine.t_map), bits(g.t_map), "{}: T_MAP", d.name);
        assert_eq!(bits(&engine.null), bits(g.null), "{}: NULL", d.name);
        assert_eq!(
            (engine.kp.to_bits(), engine.kd.to_bits()),
            (g.kp.to_bits(), g.kd.to_bits()),
            "{}: joint term",
            d.name
        );
        assert_eq!(
            bits(&engine.effort_limit),
            bits(g.effort_limit),
            "{}: effort limits",
            d.name
        );
        let mut rng = Rng(0x7A0F_5EED_0000_0001 ^ i as u64);
        let name = format!("reduced::{}", d.name);
        let nu = controller::NU;
        for s in 0..n {
            let mut q = d.controller.reduction.q0.clone();
            for x in q.iter_mut().take(3) {
                *x += 0.05 * rng.next();
            }
            for x in q.iter_mut().skip(7) {
                *x += 0.1 * rng.next();
            }
            for x in q.iter_mut().skip(3).take(4) {
                *x += 0.05 * rng.next();
            }
            let norm = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
            for x in q.iter_mut().skip(3).take(4) {
                *x /= norm;
            }
            let mut q: Vec<Real> = q.into_iter().map(|x| x as Real).collect();
            let mut v: Vec<Real> = (0..generated::NV).map(|_| (0.5 * rng.next()) as Real).collect();
            if s % 101 == 100 {
                if s % 2 == 0 {
                    q[s % generated::NQ] = Real::NAN;
                } else {
                    v[s % generated::NV] = Real::INFINITY;
                }
            }
            let mut out = vec![0.0 as Real; nu];
            let got = g.step(
                &q,
                &v,
                &mut [0.0; generated::NV],
                &mut vec![0.0; 2 * g.k],
                &mut vec![0.0; g.k],
                &mut out,
            );
            let mut want = vec![0.0 as Real; nu];
            let expect = engine.step(&q, &v, &mut want);
            assert_eq!(got, expect, "{name}, state {s}: status");
            tally.compare(&name, s, &out, &want);
        }
    }
    eprintln!(
        "{n} random states per controller, scalar {}:\n{}",
        core::any::type_name::<Real>(),
        tally.report()
    );
    if let Err(e) = tally.check() {
        panic!("{e}");
    }
}
