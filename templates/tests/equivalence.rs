//! Bit-for-bit equivalence of every emitted function with the tauforge
//! engine, on seeded random states. Equivalent: `to_bits()` equal, except
//! the sign of an exact zero (counted and reported); the inputs are finite,
//! so a NaN or inf output fails even where both sides agree
//! (`tauforge::verify::Tally::compare`).

use robot as generated;
use tauforge::engine::centroidal::centroidal_momentum_matrix;
use tauforge::engine::com::center_of_mass;
use tauforge::engine::crba::crba;
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::rnea::{generalized_gravity, nonlinear_effects, rnea};
use tauforge::engine::Data;
use tauforge::verify::{Spec, States, Tally};

type Real = generated::Real;

/// Number of random states (at least 10,000; `TAUFORGE_SAMPLES` overrides).
fn samples() -> usize {
    std::env::var("TAUFORGE_SAMPLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000)
}

fn next_state(states: &mut States) -> (Vec<Real>, Vec<Real>, Vec<Real>) {
    // `Real` is f32 or f64; pick the generator of the same type so the
    // inputs are the same values on both sides.
    let (q, v, a) = if core::mem::size_of::<Real>() == 4 {
        let (q, v, a) = states.next_f32();
        (
            q.iter().map(|x| *x as f64).collect(),
            v.iter().map(|x| *x as f64).collect(),
            a.iter().map(|x| *x as f64).collect(),
        )
    } else {
        states.next_f64()
    };
    let cast = |x: Vec<f64>| x.into_iter().map(|x| x as Real).collect::<Vec<Real>>();
    (cast(q), cast(v), cast(a))
}

#[test]
fn equivalence_with_the_engine() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let spec = Spec::from_manifest(include_str!("../Cargo.toml"), dir).expect("tauforge metadata");
    let model = spec.load_model().expect("the robot this crate was generated from");
    assert_eq!(
        (model.nq, model.nv),
        (generated::NQ, generated::NV),
        "crate and URDF disagree"
    );
    let frames: Vec<usize> = generated::FRAME_NAMES
        .iter()
        .map(|n| model.frame_id(n).expect("frame of the crate in the URDF"))
        .collect();
    let mut data = Data::<Real>::new(&model);
    let mut states = States::new(&model, 0x7A0F_0E01_0000_0001);
    let mut tally = Tally::default();
    let n = samples();
    for s in 0..n {
        let (q, v, a) = next_state(&mut states);
        let qa: &[Real; generated::NQ] = q.as_slice().try_into().expect("nq");
        let va: &[Real; generated::NV] = v.as_slice().try_into().expect("nv");
        let aa: &[Real; generated::NV] = a.as_slice().try_into().expect("nv");

        let mut out = [0.0; generated::NV];
        generated::inverse_dynamics(qa, va, aa, &mut out);
        tally.compare("inverse_dynamics", s, &out, rnea(&model, &mut data, &q, &v, &a));

        generated::nonlinear_effects(qa, va, &mut out);
        tally.compare(
            "nonlinear_effects",
            s,
            &out,
            nonlinear_effects(&model, &mut data, &q, &v),
        );

        generated::gravity(qa, &mut out);
        tally.compare("gravity", s, &out, generalized_gravity(&model, &mut data, &q));

        let mut m = [[0.0; generated::NV]; generated::NV];
        generated::mass_matrix(qa, &mut m);
        tally.compare("mass_matrix", s, m.as_flattened(), crba(&model, &mut data, &q));

        let mut c = [0.0; 3];
        generated::center_of_mass(qa, &mut c);
        tally.compare("center_of_mass", s, &c, &center_of_mass(&model, &mut data, &q));

        let mut ag = [[0.0; generated::NV]; 6];
        generated::centroidal_momentum_matrix(qa, &mut ag);
        tally.compare(
            "centroidal_momentum_matrix",
            s,
            ag.as_flattened(),
            centroidal_momentum_matrix(&model, &mut data, &q),
        );

        forward_kinematics(&model, &mut data, &q);
        for (k, &f) in frames.iter().enumerate() {
            let (mut rot, mut trans) = ([[0.0; 3]; 3], [0.0; 3]);
            assert!(generated::frame_placement(k, qa, &mut rot, &mut trans));
            let x = frame_placement(&model, &data, f);
            let name = format!("frame_placement({})", generated::FRAME_NAMES[k]);
            tally.compare(&name, s, rot.as_flattened(), x.rot.as_flattened());
            tally.compare(&name, s, &trans, &x.trans);
        }
    }
    eprintln!(
        "{n} random states, scalar {}:\n{}",
        core::any::type_name::<Real>(),
        tally.report()
    );
    if let Err(e) = tally.check() {
        panic!("{e}");
    }
}
