//! The tracer against the numeric engine: every traced function, on the
//! reference robots (floating and fixed base) and on a mimic / prismatic /
//! oblique-axis gripper, evaluated by the interpreter on ≥ 1,000 seeded
//! random states in f64 and in f32, must give `to_bits()`-equal outputs to
//! `Data::<f64>` / `Data::<f32>`, except the sign of an exact zero (counted
//! and printed). A NaN or infinite output fails even where both sides
//! agree (the inputs are finite). Any other difference fails.
//!
//! Run with `--nocapture` to see op counts, trace times and zero-sign
//! counts; `--release` makes the heavy tests fast.

mod common;
use common::*;
use std::time::Instant;
use tauforge::engine::centroidal::centroidal_momentum_matrix;
use tauforge::engine::com::center_of_mass;
use tauforge::engine::crba::crba;
use tauforge::engine::kinematics::frames_forward_kinematics;
use tauforge::engine::rnea::{generalized_gravity, nonlinear_effects, rnea};
use tauforge::engine::Data;
use tauforge::model::urdf::{parse, LoadOptions};
use tauforge::model::Model;
use tauforge::trace::{trace, trace_many, Evaluator, Function, Precision, TraceFloat};

/// Random states per (robot, function, precision).
const SAMPLES: usize = 1000;

/// A state in f64: (q, v, a).
type State = (Vec<f64>, Vec<f64>, Vec<f64>);

/// A few special states (exact zeros everywhere: the zero-sign paths) and
/// then seeded random ones: unit base quaternion, joints in ±1.2 rad,
/// v and a in ±2.
fn states(model: &Model, seed: u64, n: usize) -> Vec<State> {
    let mut r = rng(seed);
    let neutral = model.neutral();
    let z = vec![0.0; model.nv];
    let mut out = vec![
        (neutral.clone(), z.clone(), z.clone()),
        (
            neutral.clone(),
            random_vec(model.nv, 2.0, &mut r),
            random_vec(model.nv, 2.0, &mut r),
        ),
        (random_q(model, &mut r), z.clone(), z.clone()),
    ];
    while out.len() < n {
        let q = random_q(model, &mut r);
        let v = random_vec(model.nv, 2.0, &mut r);
        let a = random_vec(model.nv, 2.0, &mut r);
        out.push((q, v, a));
    }
    out
}

/// The numeric engine, called directly (not through `trace::functions`),
/// with one `Data<F>` reused across calls as a user would.
fn numeric<F: TraceFloat>(f: Function, model: &Model, data: &mut Data<F>, q: &[F], v: &[F], a: &[F]) -> Vec<F> {
    match f {
        Function::Rnea => rnea(model, data, q, v, a).to_vec(),
        Function::Crba => crba(model, data, q).to_vec(),
        Function::NonlinearEffects => nonlinear_effects(model, data, q, v).to_vec(),
        Function::GeneralizedGravity => generalized_gravity(model, data, q).to_vec(),
        Function::CenterOfMass => center_of_mass(model, data, q).to_vec(),
        Function::CentroidalMomentumMatrix => centroidal_momentum_matrix(model, data, q).to_vec(),
        Function::FramePlacements => {
            frames_forward_kinematics(model, data, q);
            data.o_m_f
                .iter()
                .flat_map(|x| {
                    x.rot
                        .iter()
                        .flatten()
                        .copied()
                        .chain(x.trans.iter().copied())
                        .collect::<Vec<_>>()
                })
                .collect()
        }
    }
}

#[derive(Default, Debug, Clone, Copy)]
struct Stats {
    samples: usize,
    values: usize,
    zero_sign: usize,
    nan: usize,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.samples += o.samples;
        self.values += o.values;
        self.zero_sign += o.zero_sign;
        self.nan += o.nan;
    }
}

/// Traces `f` in `F`, evaluates it on every state and compares bits.
fn check<F: TraceFloat>(robot: &str, model: &Model, f: Function, states: &[State]) -> Stats {
    let t0 = Instant::now();
    let graph = trace(f, model, F::PRECISION).expect("trace");
    let t_trace = t0.elapsed();
    let program = graph.program();
    let counts = program.op_counts();
    let mut ev = Evaluator::<F>::new(&program).expect("evaluator");
    let mut data = Data::<F>::new(model);
    let mut st = Stats::default();
    let cast = |x: &[f64]| x.iter().map(|&y| F::from_f64(y)).collect::<Vec<F>>();
    for (s, (q, v, a)) in states.iter().enumerate() {
        let (q, v, a) = (cast(q), cast(v), cast(a));
        let args: Vec<&[F]> = match f.inputs(model).len() {
            3 => vec![&q, &v, &a],
            2 => vec![&q, &v],
            _ => vec![&q],
        };
        ev.run(&args).expect("run");
        let got = ev.output(f.output_name()).expect("output");
        let want = numeric(f, model, &mut data, &q, &v, &a);
        assert_eq!(got.len(), want.len(), "{robot} {f:?}: output length");
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            // From finite inputs a NaN or ∞ is a NaN/inf intermediate,
            // outside the equivalence: counted (and failed by the caller)
            // even when both sides have the same bits.
            if !(g.to_stored().is_finite() && w.to_stored().is_finite()) {
                st.nan += 1;
                continue;
            }
            if g.bits() == w.bits() {
                continue;
            }
            if g.is_zero() && w.is_zero() {
                st.zero_sign += 1;
            } else {
                panic!(
                    "{robot} {} {:?}: output {k} of sample {s} differs: traced {g:?} ({:#x}), engine {w:?} ({:#x})",
                    f.name(),
                    F::PRECISION,
                    g.bits(),
                    w.bits()
                );
            }
        }
        st.samples += 1;
        st.values += want.len();
    }
    eprintln!(
        "{robot:>18} {:<27} {:?}: {} samples × {} values, {} zero-sign, {} NaN | traced in {:.1} ms, {} nodes \
         recorded, {} live | {counts}",
        f.name(),
        F::PRECISION,
        st.samples,
        want_len(&program),
        st.zero_sign,
        st.nan,
        t_trace.as_secs_f64() * 1e3,
        graph.nodes().len(),
        program.instrs.len(),
    );
    st
}

fn want_len(p: &tauforge::trace::Program) -> usize {
    p.outputs.iter().map(|o| o.values.len()).sum()
}

fn check_robot(robot: &str, model: &Model, seed: u64, n: usize) {
    let st = states(model, seed, n);
    let mut total = [Stats::default(); 2];
    for f in Function::ALL {
        total[0] += check::<f64>(robot, model, f, &st);
        total[1] += check::<f32>(robot, model, f, &st);
    }
    for (p, t) in [Precision::F64, Precision::F32].iter().zip(total) {
        eprintln!(
            "{robot:>18} all functions {p:?}: {} (function, sample) pairs, {} values bit-equal except {} zero-sign \
             and {} NaN",
            t.samples, t.values, t.zero_sign, t.nan
        );
        assert_eq!(t.nan, 0, "{robot}: finite inputs gave NaN or inf");
    }
}

#[test]
fn trace_equals_engine_bit_for_bit_humanoid38() {
    check_robot("humanoid38", &humanoid(), 101, SAMPLES);
}

#[test]
fn trace_equals_engine_bit_for_bit_lower_body16() {
    check_robot("lower_body16", &lower_body(), 102, SAMPLES);
}

#[test]
fn trace_equals_engine_bit_for_bit_humanoid38_fixed_base() {
    let fixed = LoadOptions {
        floating_base: false,
        ..LoadOptions::default()
    };
    let model = tauforge::model::urdf::load(robot_path("humanoid38.urdf"), &fixed).expect("loads fixed");
    check_robot("humanoid38-fixed", &model, 103, SAMPLES);
}

#[test]
fn trace_equals_engine_bit_for_bit_gripper_mimic_prismatic_oblique() {
    for floating in [false, true] {
        for couple in [false, true] {
            let opts = LoadOptions {
                floating_base: floating,
                couple_mimic: couple,
                ..LoadOptions::default()
            };
            let model = parse(GRIPPER, "gripper.urdf", &opts).expect("gripper");
            let name = format!(
                "gripper{}{}",
                if floating { "-float" } else { "" },
                if couple { "-mimic" } else { "" }
            );
            check_robot(&name, &model, 104, SAMPLES);
        }
    }
}

#[test]
fn trace_op_counts_rnea_humanoid38() {
    let model = humanoid();
    for p in [Precision::F64, Precision::F32] {
        let t0 = Instant::now();
        let g = trace(Function::Rnea, &model, p).unwrap();
        let dt = t0.elapsed();
        let c = g.op_counts();
        eprintln!(
            "humanoid38 rnea {p:?}: {c} | {} nodes recorded, traced in {:.1} ms",
            g.nodes().len(),
            dt.as_secs_f64() * 1e3
        );
        assert!(
            c.mul > 0 && c.add > 0 && c.sin == c.cos && c.div == 0 && c.sqrt == 0,
            "{c}"
        );
        // One sin and one cos per revolute joint (the free flyer has none).
        assert_eq!(c.sin, model.nv - 6);
    }
    // All functions at once, sharing subexpressions, and per output set.
    let g = trace_many(&Function::ALL, &model, Precision::F64).unwrap();
    for f in Function::ALL {
        eprintln!(
            "humanoid38 {:<27} f64: {}",
            f.name(),
            g.op_counts_for(&[f.output_name()]).unwrap()
        );
    }
    eprintln!("humanoid38 {:<27} f64: {}", "all (shared)", g.op_counts());
    assert_eq!(
        g.op_counts_for(&["tau"]).unwrap(),
        trace(Function::Rnea, &model, Precision::F64).unwrap().op_counts(),
        "DCE of a shared graph gives the single-function program"
    );
}

#[test]
fn trace_is_deterministic() {
    let model = lower_body();
    let a = trace_many(&[Function::Rnea, Function::Crba], &model, Precision::F32)
        .unwrap()
        .program();
    let b = trace_many(&[Function::Rnea, Function::Crba], &model, Precision::F32)
        .unwrap()
        .program();
    assert_eq!(a.instrs, b.instrs);
    assert_eq!(a.outputs, b.outputs);
}

/// A 50-DoF robot: a free-flyer torso with four 11-joint limbs, axes
/// cycling through x, y, z and an oblique one, rpy placements.
fn robot50() -> Model {
    let inertial = |m: f64| {
        format!(
            r#"<inertial><origin xyz="0.01 0.02 -0.1" rpy="0.1 0.2 0.3"/><mass value="{m}"/><inertia ixx="0.02" ixy="0.001" ixz="0.002" iyy="0.03" iyz="0.003" izz="0.025"/></inertial>"#
        )
    };
    let mut s = format!(r#"<robot name="r50"><link name="torso">{}</link>"#, inertial(10.0));
    let axes = ["1 0 0", "0 1 0", "0 0 1", "0.3 -0.5 0.8"];
    for limb in 0..4 {
        let mut parent = "torso".to_string();
        for j in 0..11 {
            let link = format!("l{limb}_{j}");
            s += &format!(r#"<link name="{link}">{}</link>"#, inertial(1.0 + 0.1 * j as f64));
            s += &format!(
                r#"<joint name="j{limb}_{j}" type="revolute"><parent link="{parent}"/><child link="{link}"/><origin xyz="0.05 {} -0.2" rpy="0.{j} 0.0{limb} 0.1"/><axis xyz="{}"/><limit lower="-2" upper="2" effort="100" velocity="10"/></joint>"#,
                0.1 * limb as f64 - 0.15,
                axes[(j + limb) % 4]
            );
            parent = link;
        }
    }
    s += "</robot>";
    parse(&s, "r50.urdf", &LoadOptions::default()).expect("r50")
}

#[test]
fn trace_rnea_and_crba_of_50_dof_in_well_under_a_second() {
    let model = robot50();
    assert_eq!(model.nv, 50);
    for p in [Precision::F64, Precision::F32] {
        let t0 = Instant::now();
        let g = trace_many(&[Function::Rnea, Function::Crba], &model, p).unwrap();
        let dt = t0.elapsed();
        let t1 = Instant::now();
        let prog = g.program();
        let dt_prog = t1.elapsed();
        eprintln!(
            "r50 rnea+crba {p:?}: traced in {:.1} ms ({} nodes recorded, {} live, program in {:.1} ms) | {}",
            dt.as_secs_f64() * 1e3,
            g.nodes().len(),
            prog.instrs.len(),
            dt_prog.as_secs_f64() * 1e3,
            prog.op_counts()
        );
        if !cfg!(debug_assertions) {
            assert!(dt.as_secs_f64() < 0.5, "tracing took {dt:?}");
        }
    }
    // And it is right.
    let st = states(&model, 105, 50);
    assert_eq!(check::<f64>("r50", &model, Function::Rnea, &st).nan, 0);
    assert_eq!(check::<f32>("r50", &model, Function::Crba, &st).nan, 0);
}
