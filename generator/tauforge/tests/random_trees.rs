//! Property-based tests (proptest) of the engine on random kinematic trees,
//! generated as URDF text and loaded by the ordinary loader: random size,
//! depth and branching (each link hangs from a random earlier one), joint
//! types revolute, continuous, prismatic, fixed and mimic, random axes
//! (aligned, negative or oblique), random placements and inertias (a random
//! box's, turned by a random inertial rpy), floating or fixed base, mimic
//! coupled or independent. On each tree and a random state:
//!
//! - M(q) is symmetric and positive definite (Cholesky);
//! - RNEA(q, v, a) = M(q)·a + h(q, v), h the nonlinear effects;
//! - each body frame's LOCAL_WORLD_ALIGNED Jacobian times v equals the
//!   central finite difference of its placement along v (position and
//!   rotation);
//! - d/dt of the kinetic energy ½vᵀMv along the motion a = M⁻¹(τ − h) of a
//!   random τ equals vᵀ(τ − g) (central difference over ±10 µs);
//! - the centroidal momentum A_G·v equals the sum of the bodies' spatial
//!   momenta about the centre of mass, in world axes;
//! - the tracer equals the engine bit for bit (every traced function, f64
//!   and f32; only an exact zero's sign may differ, and no NaN or ∞).
//!
//! A failing case is shrunk by proptest and its URDF printed: keep it as a
//! fixture, a `#[test]` here that parses that text and calls `check_model`
//! (none so far: 3,000 cases found no failure). `PROPTEST_CASES` overrides
//! the case count (default 500: about 1.5 s in release).

mod common;
use common::*;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use tauforge::engine::configuration::integrate;
use tauforge::engine::crba::crba;
use tauforge::engine::jacobian::{frame_jacobian, ReferenceFrame};
use tauforge::engine::kinematics::{frame_placement, frames_forward_kinematics};
use tauforge::engine::rnea::{nonlinear_effects, rnea};
use tauforge::engine::Data;
use tauforge::model::urdf::{parse, LoadOptions};
use tauforge::model::Model;
use tauforge::trace::{trace, Evaluator, Function, TraceFloat};

/// One link and the joint that carries it.
#[derive(Clone, Debug)]
struct Link {
    /// Parent: link `floor(parent · i)` of the links before it (0 = root).
    parent: f64,
    /// 0 revolute, 1 continuous, 2 prismatic, 3 fixed, 4 mimic.
    kind: u8,
    /// Axis: 0–5 ±x, ±y, ±z; 6 oblique (`oblique`, normalized).
    axis: u8,
    oblique: [f64; 3],
    xyz: [f64; 3],
    rpy: [f64; 3],
    mass: f64,
    /// Box dimensions (m) giving the principal moments.
    dims: [f64; 3],
    com: [f64; 3],
    inertial_rpy: [f64; 3],
    /// Mimic: master `floor(master · n)` of the earlier revolute joints,
    /// multiplier, offset.
    master: f64,
    multiplier: f64,
    offset: f64,
}

#[derive(Clone, Debug)]
struct Tree {
    root: Link,
    links: Vec<Link>,
    floating: bool,
    couple_mimic: bool,
    seed: u64,
}

fn v3(lo: f64, hi: f64) -> impl Strategy<Value = [f64; 3]> {
    [lo..hi, lo..hi, lo..hi]
}

fn link() -> impl Strategy<Value = Link> {
    (
        (0.0f64..1.0, 0u8..5, 0u8..7, v3(-1.0, 1.0)),
        (v3(-0.3, 0.3), v3(-3.2, 3.2)),
        (0.1f64..5.0, v3(0.02, 0.5), v3(-0.1, 0.1), v3(-3.2, 3.2)),
        (0.0f64..1.0, -2.0f64..2.0, -0.5f64..0.5),
    )
        .prop_map(
            |(
                (parent, kind, axis, oblique),
                (xyz, rpy),
                (mass, dims, com, inertial_rpy),
                (master, multiplier, offset),
            )| Link {
                parent,
                kind,
                axis,
                oblique,
                xyz,
                rpy,
                mass,
                dims,
                com,
                inertial_rpy,
                master,
                multiplier,
                offset,
            },
        )
}

fn tree() -> impl Strategy<Value = Tree> {
    (
        link(),
        prop::collection::vec(link(), 1..9),
        any::<bool>(),
        any::<bool>(),
        any::<u64>(),
    )
        .prop_map(|(root, links, floating, couple_mimic, seed)| Tree {
            root,
            links,
            floating,
            couple_mimic,
            seed,
        })
}

fn inertial(l: &Link) -> String {
    let [a, b, c] = l.dims;
    let m = l.mass;
    let (ixx, iyy, izz) = (
        m * (b * b + c * c) / 12.0,
        m * (a * a + c * c) / 12.0,
        m * (a * a + b * b) / 12.0,
    );
    format!(
        "<inertial><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><mass value=\"{m}\"/>\
         <inertia ixx=\"{ixx}\" ixy=\"0\" ixz=\"0\" iyy=\"{iyy}\" iyz=\"0\" izz=\"{izz}\"/></inertial>",
        l.com[0], l.com[1], l.com[2], l.inertial_rpy[0], l.inertial_rpy[1], l.inertial_rpy[2]
    )
}

/// The tree as URDF text.
fn urdf(t: &Tree) -> String {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<robot name=\"random\">\n");
    s += &format!("  <link name=\"l0\">{}</link>\n", inertial(&t.root));
    let mut revolute: Vec<usize> = Vec::new();
    for (k, l) in t.links.iter().enumerate() {
        let i = k + 1;
        let parent = ((l.parent * i as f64) as usize).min(i - 1);
        s += &format!("  <link name=\"l{i}\">{}</link>\n", inertial(l));
        let axis = match l.axis {
            0 => [1.0, 0.0, 0.0],
            1 => [-1.0, 0.0, 0.0],
            2 => [0.0, 1.0, 0.0],
            3 => [0.0, -1.0, 0.0],
            4 => [0.0, 0.0, 1.0],
            5 => [0.0, 0.0, -1.0],
            _ => {
                let n = l.oblique.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-3);
                let mut a = l.oblique.map(|x| x / n);
                if n <= 1e-3 {
                    a = [0.0, 0.0, 1.0];
                }
                a
            }
        };
        let mimic = if l.kind == 4 && !revolute.is_empty() {
            let m = revolute[((l.master * revolute.len() as f64) as usize).min(revolute.len() - 1)];
            Some(format!(
                "<mimic joint=\"j{m}\" multiplier=\"{}\" offset=\"{}\"/>",
                l.multiplier, l.offset
            ))
        } else {
            None
        };
        let kind = match (l.kind, &mimic) {
            (0, _) | (4, _) => "revolute",
            (1, _) => "continuous",
            (2, _) => "prismatic",
            _ => "fixed",
        };
        if kind == "revolute" && mimic.is_none() {
            revolute.push(i);
        }
        s += &format!(
            "  <joint name=\"j{i}\" type=\"{kind}\"><parent link=\"l{parent}\"/><child link=\"l{i}\"/>\
             <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><axis xyz=\"{} {} {}\"/>\
             <limit lower=\"-2\" upper=\"2\" effort=\"100\" velocity=\"10\"/>{}</joint>\n",
            l.xyz[0],
            l.xyz[1],
            l.xyz[2],
            l.rpy[0],
            l.rpy[1],
            l.rpy[2],
            axis[0],
            axis[1],
            axis[2],
            mimic.unwrap_or_default()
        );
    }
    s + "</robot>\n"
}

fn options(t: &Tree) -> LoadOptions {
    LoadOptions::from_flags(!t.floating, t.couple_mimic, false)
}

/// max |a − b| / max(1, ‖b‖∞), NaN-safe (a NaN gives ∞).
fn err(a: &[f64], b: &[f64]) -> f64 {
    let e = rel_err(a, b);
    if e.is_nan() {
        f64::INFINITY
    } else {
        e
    }
}

fn mat_vec(m: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..m.len() / n)
        .map(|r| (0..n).map(|c| m[r * n + c] * x[c]).sum())
        .collect()
}

/// The tracer against the engine on one state, in `F`.
fn tracer_matches<F: TraceFloat>(model: &Model, q: &[f64], v: &[f64], a: &[f64]) -> Result<(), String> {
    let cast = |x: &[f64]| x.iter().map(|&y| F::from_f64(y)).collect::<Vec<F>>();
    let (q, v, a) = (cast(q), cast(v), cast(a));
    let mut data = Data::<F>::new(model);
    for f in Function::ALL {
        let graph = trace(f, model, F::PRECISION).map_err(|e| format!("{f:?}: trace: {e}"))?;
        let program = graph.program();
        let mut ev = Evaluator::<F>::new(&program).map_err(|e| format!("{f:?}: {e}"))?;
        let args: Vec<&[F]> = match f.inputs(model).len() {
            3 => vec![&q, &v, &a],
            2 => vec![&q, &v],
            _ => vec![&q],
        };
        ev.run(&args).map_err(|e| format!("{f:?}: {e}"))?;
        let got = ev.output(f.output_name()).ok_or(format!("{f:?}: no output"))?;
        let want = tauforge::trace::functions::run(f, model, &mut data, &args);
        if got.len() != want.len() {
            return Err(format!(
                "{f:?} {:?}: {} values traced, {} from the engine",
                F::PRECISION,
                got.len(),
                want.len()
            ));
        }
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            let finite = g.to_stored().is_finite() && w.to_stored().is_finite();
            if !finite || (g.bits() != w.bits() && !(g.is_zero() && w.is_zero())) {
                return Err(format!(
                    "{f:?} {:?}: output {k}: traced {g:?}, engine {w:?}",
                    F::PRECISION
                ));
            }
        }
    }
    Ok(())
}

/// Every property on one tree; `Err` names the first that fails.
fn check_tree(t: &Tree) -> Result<(), String> {
    let model = parse(&urdf(t), "random.urdf", &options(t)).map_err(|e| format!("load: {e}"))?;
    check_model(&model, t.seed)
}

/// Every property on `model` at a random state drawn from `seed`.
fn check_model(model: &Model, seed: u64) -> Result<(), String> {
    let model = model.clone();
    let nv = model.nv;
    if nv == 0 {
        return Ok(());
    }
    let mut r = rng(seed);
    let q = random_q(&model, &mut r);
    let v = random_vec(nv, 1.0, &mut r);
    let a = random_vec(nv, 1.0, &mut r);
    let mut data = Data::<f64>::new(&model);

    // M symmetric positive definite.
    let m = crba(&model, &mut data, &q).to_vec();
    let scale = m.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    for i in 0..nv {
        for j in 0..i {
            if !((m[i * nv + j] - m[j * nv + i]).abs() <= 1e-12 * scale) {
                return Err(format!(
                    "M not symmetric at ({i}, {j}): {} vs {}",
                    m[i * nv + j],
                    m[j * nv + i]
                ));
            }
        }
    }
    if nalgebra::DMatrix::from_row_slice(nv, nv, &m).cholesky().is_none() {
        return Err("M is not positive definite".into());
    }

    // RNEA = M·a + h.
    let h = nonlinear_effects(&model, &mut data, &q, &v).to_vec();
    let tau = rnea(&model, &mut data, &q, &v, &a).to_vec();
    let ma_h: Vec<f64> = mat_vec(&m, &a).iter().zip(&h).map(|(x, y)| x + y).collect();
    let e = err(&tau, &ma_h);
    if !(e < 1e-10) {
        return Err(format!("RNEA − (M·a + h): relative {e:e}"));
    }

    // Frame Jacobians against finite differences of the placements.
    let step = 1e-6;
    let qp = integrate(&model, &q, &v.iter().map(|x| x * step).collect::<Vec<_>>());
    let qm = integrate(&model, &q, &v.iter().map(|x| -x * step).collect::<Vec<_>>());
    let mut jac = vec![0.0; 6 * nv];
    for (fid, f) in model.frames.iter().enumerate() {
        if f.body.is_none() {
            continue;
        }
        frame_jacobian(&model, &mut data, &q, fid, ReferenceFrame::LocalWorldAligned, &mut jac);
        let jv = mat_vec(&jac, &v);
        frames_forward_kinematics(&model, &mut data, &qp);
        let xp = frame_placement(&model, &data, fid);
        frames_forward_kinematics(&model, &mut data, &qm);
        let xm = frame_placement(&model, &data, fid);
        let dp: Vec<f64> = (0..3).map(|k| (xp.trans[k] - xm.trans[k]) / (2.0 * step)).collect();
        // ω in world axes: log(R₊R₋ᵀ)/(2h).
        let mut rr = [[0.0; 3]; 3];
        for (i, row) in rr.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = (0..3).map(|k| xp.rot[i][k] * xm.rot[j][k]).sum::<f64>();
            }
        }
        let w = tauforge::engine::configuration::log_so3(&rr);
        let dw: Vec<f64> = (0..3).map(|k| w[k] / (2.0 * step)).collect();
        let (el, ea) = (err(&jv[..3], &dp), err(&jv[3..], &dw));
        if !(el < 1e-6 && ea < 1e-6) {
            return Err(format!(
                "frame {}: J·v − finite difference: linear {el:e}, angular {ea:e}",
                f.name
            ));
        }
    }

    // Energy: with a = M⁻¹(τ − h) for a random τ, d/dt(½vᵀMv) = vᵀ(τ − g)
    // (central difference over ±1e-5 s of that motion).
    let tau_in = random_vec(nv, 5.0, &mut r);
    let rhs = nalgebra::DVector::from_iterator(nv, tau_in.iter().zip(&h).map(|(t, h)| t - h));
    let acc = nalgebra::DMatrix::from_row_slice(nv, nv, &m)
        .cholesky()
        .ok_or("M is not positive definite")?
        .solve(&rhs);
    let dt = 1e-5;
    let mut kinetic = |sign: f64| {
        let qs = integrate(&model, &q, &v.iter().map(|x| sign * dt * x).collect::<Vec<_>>());
        let vs: Vec<f64> = v.iter().zip(acc.iter()).map(|(v, a)| v + sign * dt * a).collect();
        let ms = crba(&model, &mut data, &qs).to_vec();
        0.5 * vs.iter().zip(mat_vec(&ms, &vs)).map(|(x, y)| x * y).sum::<f64>()
    };
    let dke = (kinetic(1.0) - kinetic(-1.0)) / (2.0 * dt);
    let g = tauforge::engine::rnea::generalized_gravity(&model, &mut data, &q).to_vec();
    let power: f64 = v.iter().zip(tau_in.iter().zip(&g)).map(|(v, (t, g))| v * (t - g)).sum();
    if !((dke - power).abs() <= 1e-6 * power.abs().max(1.0)) {
        return Err(format!("d/dt kinetic energy {dke:e} but vᵀ(τ − g) = {power:e}"));
    }

    // Centroidal momentum: A_G·v = the sum of the bodies' momenta, taken
    // about the centre of mass in world axes.
    let ag = tauforge::engine::centroidal::centroidal_momentum_matrix(&model, &mut data, &q).to_vec();
    let com = tauforge::engine::com::center_of_mass(&model, &mut data, &q);
    rnea(&model, &mut data, &q, &v, &vec![0.0; nv]); // body twists data.v
    let (mut p, mut l) = ([0.0; 3], [0.0; 3]);
    for (b, body) in model.bodies.iter().enumerate() {
        let f = tauforge::engine::spatial::Inertia::<f64>::from_body(&body.inertia).mul_motion(&data.v[b]);
        let w = data.o_m_i[b].act_force(&f);
        for k in 0..3 {
            p[k] += w.lin[k];
            l[k] += w.ang[k];
        }
    }
    let lg = [
        l[0] - (com[1] * p[2] - com[2] * p[1]),
        l[1] - (com[2] * p[0] - com[0] * p[2]),
        l[2] - (com[0] * p[1] - com[1] * p[0]),
    ];
    let want: Vec<f64> = p.iter().chain(&lg).copied().collect();
    let e = err(&mat_vec(&ag, &v), &want);
    if !(e < 1e-10) {
        return Err(format!("A_G·v − Σ body momenta: relative {e:e}"));
    }

    // The tracer ≡ the engine.
    tracer_matches::<f64>(&model, &q, &v, &a)?;
    tracer_matches::<f32>(&model, &q, &v, &a)?;
    Ok(())
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(500)
}

#[test]
fn random_trees_satisfy_the_dynamics_identities() {
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    });
    let seen = std::cell::RefCell::new([0usize; 5]);
    let result = runner.run(&tree(), |t| {
        for l in &t.links {
            seen.borrow_mut()[l.kind as usize] += 1;
        }
        check_tree(&t).map_err(|e| TestCaseError::fail(format!("{e}\n--- URDF ({:?}) ---\n{}", options(&t), urdf(&t))))
    });
    eprintln!(
        "joint kinds generated (revolute, continuous, prismatic, fixed, mimic): {:?}",
        seen.borrow()
    );
    if let Err(e) = result {
        panic!("{e}\n(keep the URDF above as a fixture test calling check_model)");
    }
}
