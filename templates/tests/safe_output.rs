//! A controller that sees bad state stays safe: property tests (proptest)
//! of every emitted entry point on random bad inputs — NaN, ±∞, huge finite
//! values, joint angles far outside their limits, a zero or non-unit
//! quaternion, out-of-range schedule values and unknown sets — against the
//! policy documented in docs/emitted.md ("Bad inputs"):
//!
//! - **Dynamics** (`inverse_dynamics`, `nonlinear_effects`, `gravity`,
//!   `mass_matrix`, `center_of_mass`, `centroidal_momentum_matrix`,
//!   `frame_placement`): total functions, no check, no panic. Where the
//!   engine's output is finite the emitted one has its bits; where the
//!   engine's is NaN/∞ the emitted one is NaN/∞ too, or finite where the
//!   bad input reached it only through a product with an exact zero that
//!   the tracer folded (`x·0 → 0`, exact for finite x only: a NaN base
//!   position gives finite joint torques, which do not depend on it). The
//!   equivalence is defined for finite inputs; with bad ones the emitted
//!   code is never worse than the engine. The caller validates.
//! - **`controller::step`** and **`reduced::*::step`**: never a non-finite
//!   or stale torque. A NaN/∞ in q, v or the schedule, or a degenerate
//!   quaternion (squared norm zero or overflowing):
//!   `Ok(SafeTorqueOffInput)` and every torque +0 or −0; an
//!   unknown set: `Err` and zero torques (`SafeTorqueOffInput` if the
//!   input is bad too: that check comes first); a finite state, however far out
//!   of range: finite torques within the effort limits, or
//!   `Ok(SafeTorqueOffOutput)` and zero torques if the law overflowed.
//!
//! The template crate runs this on lower_body16 (f32, with its controller
//! and reduced controller); it is not copied into emitted crates.
//! `PROPTEST_CASES` overrides the case counts.

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use robot as generated;
use tauforge::engine::centroidal::centroidal_momentum_matrix;
use tauforge::engine::com::center_of_mass;
use tauforge::engine::crba::crba;
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::rnea::{generalized_gravity, nonlinear_effects, rnea};
use tauforge::engine::Data;
use tauforge::verify::Spec;

type Real = generated::Real;
const NQ: usize = generated::NQ;
const NV: usize = generated::NV;
const NU: usize = generated::controller::NU;

/// A bad value.
fn bad_value() -> impl Strategy<Value = Real> {
    prop_oneof![
        Just(Real::NAN),
        Just(-Real::NAN),
        Just(Real::INFINITY),
        Just(Real::NEG_INFINITY),
        Just(Real::MAX),
        Just(-Real::MAX),
        Just(1e30 as Real),
        Just(-1e30 as Real),
        (-1e4 as Real..1e4 as Real),
    ]
}

/// Where the bad values go: (index into q ‖ v ‖ a ‖ [schedule], value).
fn corruption(n: usize) -> impl Strategy<Value = Vec<(usize, Real)>> {
    prop::collection::vec((0..n, bad_value()), 1..4)
}

/// A state near q0 (given as f64), in Real, with v and a in [−1, 1].
fn state_near(q0: Vec<f64>) -> impl Strategy<Value = (Vec<Real>, Vec<Real>, Vec<Real>)> {
    (
        prop::collection::vec(-0.1f64..0.1, NQ),
        prop::collection::vec(-1.0f64..1.0, NV),
        prop::collection::vec(-1.0f64..1.0, NV),
    )
        .prop_map(move |(dq, v, a)| {
            let mut q: Vec<f64> = q0.iter().zip(&dq).map(|(x, d)| x + d).collect();
            let n = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
            for x in &mut q[3..7] {
                *x /= n;
            }
            let cast = |x: Vec<f64>| x.into_iter().map(|x| x as Real).collect::<Vec<Real>>();
            (cast(q), cast(v), cast(a))
        })
}

fn runner(default_cases: u32) -> TestRunner {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default_cases);
    TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    })
}

fn model_and_spec() -> (tauforge::model::Model, Spec) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let spec = Spec::from_manifest(include_str!("../Cargo.toml"), dir).expect("tauforge metadata");
    let model = spec.load_model().expect("the robot this crate was generated from");
    (model, spec)
}

fn arr<const N: usize>(x: &[Real]) -> &[Real; N] {
    x.try_into().expect("length")
}

#[test]
fn safe_output_dynamics_propagate_bad_inputs_as_the_engine_does() {
    let (model, _) = model_and_spec();
    let q0: Vec<f64> = generated::controller::TABLE[0].q0.iter().map(|&x| x as f64).collect();
    let frames: Vec<usize> = generated::FRAME_NAMES
        .iter()
        .map(|n| model.frame_id(n).expect("frame of the crate in the URDF"))
        .collect();
    let strategy = (state_near(q0), corruption(NQ + 2 * NV));
    let total = std::cell::RefCell::new(Counts::default());
    runner(5000)
        .run(&strategy, |((mut q, mut v, mut a), bad)| {
            for &(i, x) in &bad {
                match i {
                    i if i < NQ => q[i] = x,
                    i if i < NQ + NV => v[i - NQ] = x,
                    i => a[i - NQ - NV] = x,
                }
            }
            let mut data = Data::<Real>::new(&model);
            let mut t = Counts::default();
            let (qa, va, aa) = (arr::<NQ>(&q), arr::<NV>(&v), arr::<NV>(&a));
            let mut out = [0.0; NV];
            generated::inverse_dynamics(qa, va, aa, &mut out);
            t.compare("inverse_dynamics", &out, rnea(&model, &mut data, &q, &v, &a))?;
            generated::nonlinear_effects(qa, va, &mut out);
            t.compare("nonlinear_effects", &out, nonlinear_effects(&model, &mut data, &q, &v))?;
            generated::gravity(qa, &mut out);
            t.compare("gravity", &out, generalized_gravity(&model, &mut data, &q))?;
            let mut m = [[0.0; NV]; NV];
            generated::mass_matrix(qa, &mut m);
            t.compare("mass_matrix", m.as_flattened(), crba(&model, &mut data, &q))?;
            let mut c = [0.0; 3];
            generated::center_of_mass(qa, &mut c);
            t.compare("center_of_mass", &c, &center_of_mass(&model, &mut data, &q))?;
            let mut ag = [[0.0; NV]; 6];
            generated::centroidal_momentum_matrix(qa, &mut ag);
            t.compare(
                "centroidal_momentum_matrix",
                ag.as_flattened(),
                centroidal_momentum_matrix(&model, &mut data, &q),
            )?;
            forward_kinematics(&model, &mut data, &q);
            for (k, &f) in frames.iter().enumerate() {
                let (mut rot, mut trans) = ([[0.0; 3]; 3], [0.0; 3]);
                prop_assert!(generated::frame_placement(k, qa, &mut rot, &mut trans));
                let x = frame_placement(&model, &data, f);
                t.compare("frame_placement", rot.as_flattened(), x.rot.as_flattened())?;
                t.compare("frame_placement", &trans, &x.trans)?;
            }
            // An out-of-range frame index is refused and writes nothing.
            let (mut rot, mut trans) = ([[7.0; 3]; 3], [7.0; 3]);
            prop_assert!(!generated::frame_placement(frames.len(), qa, &mut rot, &mut trans));
            prop_assert!(rot.as_flattened().iter().chain(&trans).all(|&x| x == 7.0));
            let mut total = total.borrow_mut();
            for (k, x) in t.0.iter().enumerate() {
                total.0[k] += x;
            }
            Ok(())
        })
        .unwrap();
    let [values, equal, both_bad, folded] = total.into_inner().0;
    eprintln!(
        "bad inputs to the dynamics: {values} values, {equal} equal to the engine's finite ones, {both_bad} \
         non-finite on both sides, {folded} finite where the engine's are not (a product with an exact \
         zero the tracer folded)"
    );
    // The corruptions did reach the outputs, both ways.
    assert!(both_bad > 0 && folded > 0 && equal > 0);
}

/// Counts of a bad-input comparison: values, equal to the engine's finite
/// value, non-finite on both sides, emitted finite where the engine's is
/// not.
#[derive(Default)]
struct Counts([u64; 4]);

impl Counts {
    /// Where the engine's value is finite the emitted one has its bits (or
    /// is the other zero); where it is not, the emitted one is non-finite
    /// too, or finite because the tracer folded `x·0 → 0` (exact for finite
    /// x only). A non-finite emitted value where the engine's is finite
    /// fails.
    fn compare(&mut self, function: &str, generated: &[Real], engine: &[Real]) -> Result<(), TestCaseError> {
        prop_assert_eq!(generated.len(), engine.len());
        for (k, (g, e)) in generated.iter().zip(engine).enumerate() {
            self.0[0] += 1;
            if e.is_finite() {
                prop_assert!(
                    g.to_bits() == e.to_bits() || (*g == 0.0 && *e == 0.0),
                    "{function}[{k}]: generated {g:e}, engine {e:e}"
                );
                self.0[1] += 1;
            } else if !g.is_finite() {
                prop_assert!(
                    !g.is_nan() || e.is_nan(),
                    "{function}[{k}]: generated {g:e}, engine {e:e}"
                );
                self.0[2] += 1;
            } else {
                self.0[3] += 1;
            }
        }
        Ok(())
    }
}

/// A tick's outcome without its error's payload, for the counts.
fn status_name(got: &Result<tauforge_runtime::control::Status, tauforge_runtime::control::TickError>) -> String {
    match got {
        Ok(s) => format!("{s:?}"),
        Err(e) => format!("Err({})", format!("{e:?}").split('(').next().unwrap_or("")),
    }
}

/// q's quaternion is degenerate for the chart: its squared norm is zero,
/// NaN or overflows in `Real` (`tauforge_runtime::control::difference`).
fn degenerate(q: &[Real]) -> bool {
    let n2 = q[3..7].iter().fold(0.0 as Real, |a, x| a + x * x);
    !(n2 > 0.0 && n2.is_finite())
}

/// The safe-output checks shared by the controller and the reduced
/// controllers: `got` for a state with (`input_bad`) or without a
/// non-finite value.
fn check_tick(
    got: Result<tauforge_runtime::control::Status, tauforge_runtime::control::TickError>,
    input_bad: bool,
    tau: &[Real],
    limit: &[Real],
) -> Result<(), TestCaseError> {
    use tauforge_runtime::control::Status;
    prop_assert!(tau.iter().all(|t| t.is_finite()), "{got:?}: non-finite torque {tau:?}");
    match got {
        Ok(Status::SafeTorqueOffInput) => prop_assert!(input_bad, "finite input gave {got:?}"),
        Ok(Status::SafeTorqueOffOutput) => prop_assert!(!input_bad, "{got:?}"),
        Ok(Status::Ok | Status::Saturated) => {
            prop_assert!(!input_bad, "a non-finite input gave {got:?}");
            for (t, l) in tau.iter().zip(limit) {
                prop_assert!(!(*l > 0.0 && l.is_finite()) || t.abs() <= *l, "|τ| {t} > limit {l}");
            }
        }
        Err(_) => {}
    }
    if !matches!(got, Ok(Status::Ok | Status::Saturated)) {
        prop_assert!(tau.iter().all(|&t| t == 0.0), "{got:?}: torques {tau:?}");
    }
    Ok(())
}

#[test]
fn safe_output_controller_step_never_gives_a_bad_torque() {
    use generated::controller;
    let entries = controller::TABLE.len();
    let strategy = (
        0..entries,
        prop_oneof![9 => Just(None), 1 => any::<u16>().prop_map(Some)],
        -2.0f64..2.0,
        prop::collection::vec(-0.1f64..0.1, NQ),
        prop::collection::vec(-1.0f64..1.0, NV),
        corruption(NQ + NV + 1),
        prop_oneof![8 => Just(0u8), 1 => Just(1u8), 1 => Just(2u8)],
    );
    let statuses = std::cell::RefCell::new(std::collections::BTreeMap::<String, usize>::new());
    runner(20000)
        .run(&strategy, |(e, set_override, sched, dq, v, bad, quat)| {
            let entry = &controller::TABLE[e];
            let mut q: Vec<Real> = entry.q0.iter().zip(&dq).map(|(x, d)| *x + *d as Real).collect();
            let mut v: Vec<Real> = v.into_iter().map(|x| x as Real).collect();
            let mut sched = entry.schedule + sched as Real;
            for &(i, x) in &bad {
                match i {
                    i if i < NQ => q[i] = x,
                    i if i < NQ + NV => v[i - NQ] = x,
                    _ => sched = x,
                }
            }
            match quat {
                1 => q[3..7].fill(0.0),                           // degenerate
                2 => q[3..7].iter_mut().for_each(|x| *x *= 10.0), // not unit
                _ => {}
            }
            let set = set_override.unwrap_or(entry.set);
            let input_bad = q.iter().chain(&v).any(|x| !x.is_finite()) || !sched.is_finite() || degenerate(&q);
            let mut tau = [Real::NAN; NU];
            let got = controller::step(set, sched, arr::<NQ>(&q), arr::<NV>(&v), &mut tau);
            *statuses.borrow_mut().entry(status_name(&got)).or_default() += 1;
            let known = controller::TABLE.iter().any(|x| x.set == set);
            // The input check comes first: an unknown set with a bad input is
            // safe torque off, with a good one an error.
            prop_assert!(
                known
                    || got.is_err()
                    || (input_bad && got == Ok(tauforge_runtime::control::Status::SafeTorqueOffInput)),
                "unknown set {set}: {got:?}"
            );
            if quat == 1 && known {
                prop_assert!(
                    got == Ok(tauforge_runtime::control::Status::SafeTorqueOffInput),
                    "{got:?}"
                );
            }
            check_tick(got, input_bad, &tau, &controller::EFFORT_LIMIT)
        })
        .unwrap();
    let statuses = statuses.into_inner();
    eprintln!("controller::step on bad inputs: {statuses:?}");
    for s in ["SafeTorqueOffInput", "Err"] {
        assert!(statuses.keys().any(|k| k.contains(s)), "no {s} case: {statuses:?}");
    }
}

#[test]
fn safe_output_reduced_step_never_gives_a_bad_torque() {
    use generated::reduced;
    assert!(
        !reduced::CONTROLLERS.is_empty(),
        "lower_body16's config has a reduced controller"
    );
    let strategy = (
        0..reduced::CONTROLLERS.len(),
        prop::collection::vec(-0.1f64..0.1, NQ),
        prop::collection::vec(-1.0f64..1.0, NV),
        corruption(NQ + NV),
        prop_oneof![8 => Just(0u8), 1 => Just(1u8), 1 => Just(2u8)],
    );
    let statuses = std::cell::RefCell::new(std::collections::BTreeMap::<String, usize>::new());
    runner(20000)
        .run(&strategy, |(i, dq, v, bad, quat)| {
            let g = &reduced::CONTROLLERS[i];
            let mut q: Vec<Real> = g.q0.iter().zip(&dq).map(|(x, d)| *x + *d as Real).collect();
            let mut v: Vec<Real> = v.into_iter().map(|x| x as Real).collect();
            for &(j, x) in &bad {
                if j < NQ {
                    q[j] = x;
                } else {
                    v[j - NQ] = x;
                }
            }
            match quat {
                1 => q[3..7].fill(0.0),
                2 => q[3..7].iter_mut().for_each(|x| *x *= 10.0),
                _ => {}
            }
            let input_bad = q.iter().chain(&v).any(|x| !x.is_finite()) || degenerate(&q);
            let mut tau = vec![Real::NAN; NU];
            let got = g.step(
                &q,
                &v,
                &mut [0.0; NV],
                &mut vec![0.0; 2 * g.k],
                &mut vec![0.0; g.k],
                &mut tau,
            );
            *statuses.borrow_mut().entry(status_name(&got)).or_default() += 1;
            if quat == 1 {
                prop_assert!(
                    got == Ok(tauforge_runtime::control::Status::SafeTorqueOffInput),
                    "{got:?}"
                );
            }
            check_tick(got, input_bad, &tau, g.effort_limit)
        })
        .unwrap();
    let statuses = statuses.into_inner();
    eprintln!("reduced step on bad inputs: {statuses:?}");
    assert!(
        statuses.keys().any(|k| k.contains("SafeTorqueOffInput")),
        "{statuses:?}"
    );
}
