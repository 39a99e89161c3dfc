//! Tracing the engine into the emitted functions: one [`Program`] per
//! public function of the emitted module, each recorded from the very
//! engine entry point the equivalence test compares it with.

use super::ir::{Arg, Op, Program, Shape};
use super::names::fn_suffixes;
use super::ScalarType;
use crate::engine::centroidal::centroidal_momentum_matrix;
use crate::engine::com::center_of_mass;
use crate::engine::crba::crba;
use crate::engine::kinematics::{forward_kinematics, frame_placement};
use crate::engine::rnea::{generalized_gravity, nonlinear_effects, rnea};
use crate::engine::Data;
use crate::model::{BaseKind, Model};
use crate::trace::{self, record_in, BinOp, Ctx, Precision, Sym, TraceError, UnOp};

fn precision(s: ScalarType) -> Precision {
    match s {
        ScalarType::F32 => Precision::F32,
        ScalarType::F64 => Precision::F64,
    }
}

/// Converts the tracer's schedule into the emitter's program.
fn to_program(name: &str, doc: &str, p: &trace::Program, inputs: Vec<Arg>, outputs: Vec<Arg>) -> Program {
    let nodes = p
        .instrs
        .iter()
        .map(|ins| match ins.op {
            trace::Op::Input { group, index } => Op::Input {
                arg: group as usize,
                index: index as usize,
            },
            trace::Op::Const(c) => Op::Const(c),
            trace::Op::Bin(o, a, b) => {
                let (a, b) = (a.index(), b.index());
                match o {
                    BinOp::Add => Op::Add(a, b),
                    BinOp::Sub => Op::Sub(a, b),
                    BinOp::Mul => Op::Mul(a, b),
                    BinOp::Div => Op::Div(a, b),
                }
            }
            trace::Op::Un(o, a) => {
                let a = a.index();
                match o {
                    UnOp::Neg => Op::Neg(a),
                    UnOp::Sqrt => Op::Sqrt(a),
                    UnOp::Sin => Op::Sin(a),
                    UnOp::Cos => Op::Cos(a),
                    UnOp::SinOfSinCos => Op::SinOfSinCos(a),
                    UnOp::CosOfSinCos => Op::CosOfSinCos(a),
                }
            }
        })
        .collect();
    let results = p
        .outputs
        .iter()
        .map(|o| o.values.iter().map(|v| v.index()).collect())
        .collect();
    Program {
        name: name.to_string(),
        doc: doc.to_string(),
        inputs,
        outputs,
        nodes,
        results,
    }
}

fn arg(name: &str, len_expr: &str, shape: Shape, doc: &str) -> Arg {
    Arg {
        name: name.into(),
        len_expr: len_expr.into(),
        shape,
        doc: doc.into(),
    }
}

/// One emitted function: name, summary, inputs, outputs, and the engine
/// code that computes it on `Sym`.
struct Spec<'a> {
    name: String,
    summary: String,
    inputs: Vec<Arg>,
    outputs: Vec<Arg>,
    body: Box<dyn Fn(&mut Ctx, &Model) -> Vec<(String, Vec<Sym>)> + 'a>,
}

fn inputs_qva(nq: usize, nv: usize, k: usize, q_doc: &str) -> Vec<Arg> {
    let all = [
        arg("q", "NQ", Shape::Vector(nq), q_doc),
        arg(
            "v",
            "NV",
            Shape::Vector(nv),
            "velocity (dim NV): [v_local, ω_local, joint rates] for a floating base",
        ),
        arg(
            "a",
            "NV",
            Shape::Vector(nv),
            "acceleration (dim NV), the time derivative of v",
        ),
    ];
    all.into_iter().take(k).collect()
}

/// Traces every function of the emitted module.
pub fn build(model: &Model, scalar: ScalarType, frames: &[usize]) -> Result<Vec<(Program, String)>, TraceError> {
    let (nq, nv) = (model.nq, model.nv);
    let q_doc = if model.base == BaseKind::Floating {
        "configuration (dim NQ): [x y z qx qy qz qw, joints], unit quaternion"
    } else {
        "configuration (dim NQ): joint positions"
    };
    let vec_nv = |name: &str, doc: &str| arg(name, "NV", Shape::Vector(nv), doc);
    let mut specs: Vec<Spec> = vec![
        Spec {
            name: "inverse_dynamics".into(),
            summary: "Inverse dynamics (RNEA): τ = M(q)·a + C(q, v)·v + g(q).".into(),
            inputs: inputs_qva(nq, nv, 3, q_doc),
            outputs: vec![vec_nv("tau", "joint torques (dim NV); for a floating base τ[0..6] is the base wrench [force; moment] in the base frame")],
            body: Box::new(|ctx, m| {
                let (q, v, a) = (ctx.inputs("q", m.nq), ctx.inputs("v", m.nv), ctx.inputs("a", m.nv));
                let mut d = Data::<Sym>::new(m);
                vec![("tau".into(), rnea(m, &mut d, &q, &v, &a).to_vec())]
            }),
        },
        Spec {
            name: "nonlinear_effects".into(),
            summary: "Nonlinear effects C(q, v)·v + g(q) (RNEA with a = 0).".into(),
            inputs: inputs_qva(nq, nv, 2, q_doc),
            outputs: vec![vec_nv("out", "C(q, v)·v + g(q) (dim NV)")],
            body: Box::new(|ctx, m| {
                let (q, v) = (ctx.inputs("q", m.nq), ctx.inputs("v", m.nv));
                let mut d = Data::<Sym>::new(m);
                vec![("out".into(), nonlinear_effects(m, &mut d, &q, &v).to_vec())]
            }),
        },
        Spec {
            name: "gravity".into(),
            summary: "Generalized gravity g(q) (RNEA with v = a = 0).".into(),
            inputs: inputs_qva(nq, nv, 1, q_doc),
            outputs: vec![vec_nv("out", "g(q) (dim NV)")],
            body: Box::new(|ctx, m| {
                let q = ctx.inputs("q", m.nq);
                let mut d = Data::<Sym>::new(m);
                vec![("out".into(), generalized_gravity(m, &mut d, &q).to_vec())]
            }),
        },
        Spec {
            name: "mass_matrix".into(),
            summary: "Joint-space mass matrix M(q) (CRBA), symmetric, both triangles written.".into(),
            inputs: inputs_qva(nq, nv, 1, q_doc),
            outputs: vec![arg("out", "NV, NV", Shape::Matrix { rows: nv, cols: nv }, "M(q) (dim NV×NV), out[i][j] = M_ij")],
            body: Box::new(|ctx, m| {
                let q = ctx.inputs("q", m.nq);
                let mut d = Data::<Sym>::new(m);
                vec![("out".into(), crba(m, &mut d, &q).to_vec())]
            }),
        },
        Spec {
            name: "center_of_mass".into(),
            summary: "Centre of mass in the world frame.".into(),
            inputs: inputs_qva(nq, nv, 1, q_doc),
            outputs: vec![arg("out", "3", Shape::Vector(3), "CoM (dim 3), world frame, m")],
            body: Box::new(|ctx, m| {
                let q = ctx.inputs("q", m.nq);
                let mut d = Data::<Sym>::new(m);
                vec![("out".into(), center_of_mass(m, &mut d, &q).to_vec())]
            }),
        },
        Spec {
            name: "centroidal_momentum_matrix".into(),
            summary: "Centroidal momentum matrix A_G(q) (Orin et al.): h_G = A_G·v.".into(),
            inputs: inputs_qva(nq, nv, 1, q_doc),
            outputs: vec![arg(
                "out",
                "6, NV",
                Shape::Matrix { rows: 6, cols: nv },
                "A_G (dim 6×NV): rows [linear; angular momentum about the CoM], world axes",
            )],
            body: Box::new(|ctx, m| {
                let q = ctx.inputs("q", m.nq);
                let mut d = Data::<Sym>::new(m);
                vec![("out".into(), centroidal_momentum_matrix(m, &mut d, &q).to_vec())]
            }),
        },
    ];
    let names: Vec<&str> = frames.iter().map(|&f| model.frames[f].name.as_str()).collect();
    for (k, suffix) in fn_suffixes(&names).into_iter().enumerate() {
        let f = frames[k];
        specs.push(Spec {
            name: format!("frame_placement_{suffix}"),
            summary: format!("World placement of frame `{}`.", names[k]),
            inputs: inputs_qva(nq, nv, 1, q_doc),
            outputs: vec![
                arg(
                    "rot",
                    "3, 3",
                    Shape::Matrix { rows: 3, cols: 3 },
                    "rotation (dim 3×3, row-major), frame axes in the world",
                ),
                arg(
                    "trans",
                    "3",
                    Shape::Vector(3),
                    "origin of the frame in the world (dim 3), m",
                ),
            ],
            body: Box::new(move |ctx, m| {
                let q = ctx.inputs("q", m.nq);
                let mut d = Data::<Sym>::new(m);
                forward_kinematics(m, &mut d, &q);
                let x = frame_placement(m, &d, f);
                let rot: Vec<Sym> = x.rot.iter().flatten().copied().collect();
                vec![("rot".into(), rot), ("trans".into(), x.trans.to_vec())]
            }),
        });
    }
    let prec = precision(scalar);
    let mut out = Vec::with_capacity(specs.len());
    for s in specs {
        let graph = record_in(prec, |ctx| (s.body)(ctx, model))?;
        let p = graph.program();
        let prog = to_program(&s.name, "", &p, s.inputs.clone(), s.outputs.clone());
        let doc = function_doc(&s, &prog);
        out.push((prog, doc));
    }
    Ok(out)
}

fn function_doc(s: &Spec, p: &Program) -> String {
    let c = p.op_counts();
    let mut d = format!("{}\n\n# Inputs\n", s.summary);
    for a in &s.inputs {
        d += &format!("- `{}`: {}\n", a.name, a.doc);
    }
    d += "\n# Outputs\n";
    for a in &s.outputs {
        d += &format!("- `{}`: {}\n", a.name, a.doc);
    }
    d += &format!("\nTotal ops: {} ({c}).", c.total());
    d
}
