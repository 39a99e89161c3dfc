//! Unit tests of the recorder: every simplification rule (structurally and
//! numerically), folding precision, scoping, errors, DCE and determinism.

use super::*;
use tauforge_runtime::Scalar;

/// Records `f` over `n` inputs named `x` in `F`, one output group `y`.
fn rec<F: TraceFloat>(n: usize, f: impl FnOnce(&[Sym]) -> Vec<Sym>) -> Graph {
    record::<F, _>(|ctx| {
        let x = ctx.inputs("x", n);
        vec![("y", f(&x))]
    })
    .unwrap()
}

fn c(x: f64) -> Sym {
    Sym::from_f64(x)
}

/// The single output's op after DCE, with operands resolved to ops.
fn out_op(g: &Graph) -> Op {
    g.node(g.outputs()[0].values[0])
}

fn input(g: &Graph, k: u32) -> NodeId {
    NodeId(
        g.nodes()
            .iter()
            .position(|op| *op == Op::Input { group: 0, index: k })
            .unwrap() as u32,
    )
}

/// Equal bits, or both zero (sign of zero may differ), or both NaN.
fn same<F: TraceFloat>(a: F, b: F) -> bool {
    a.bits() == b.bits() || (a.is_zero() && b.is_zero()) || (a.is_nan() && b.is_nan())
}

// ---------------------------------------------------------------------------
// Structure of each rule.

#[test]
fn trace_rule_mul_by_one_and_minus_one() {
    let g = rec::<f64>(1, |x| vec![x[0] * c(1.0), c(1.0) * x[0], x[0] / c(1.0)]);
    let xid = input(&g, 0);
    assert!(g.outputs()[0].values.iter().all(|&v| v == xid));

    let g = rec::<f64>(1, |x| vec![x[0] * c(-1.0), c(-1.0) * x[0], x[0] / c(-1.0), -x[0]]);
    let v = &g.outputs()[0].values;
    assert_eq!(g.node(v[0]), Op::Un(UnOp::Neg, input(&g, 0)));
    assert!(v.iter().all(|&n| n == v[0]), "all four are the same −x node");
}

#[test]
fn trace_rule_mul_by_zero() {
    let g = rec::<f64>(1, |x| {
        vec![x[0] * c(0.0), c(0.0) * x[0], x[0] * c(-0.0), c(-0.0) * x[0]]
    });
    for &v in &g.outputs()[0].values {
        assert_eq!(g.const_value(v).map(f64::to_bits), Some(0.0f64.to_bits()));
    }
    assert_eq!(g.op_counts().total(), 0);
}

#[test]
fn trace_rule_add_sub_zero() {
    let g = rec::<f64>(1, |x| {
        vec![
            x[0] + c(0.0),
            c(0.0) + x[0],
            x[0] + c(-0.0),
            x[0] - c(0.0),
            x[0] - c(-0.0),
        ]
    });
    let xid = input(&g, 0);
    assert!(g.outputs()[0].values.iter().all(|&v| v == xid));
    let g = rec::<f64>(1, |x| vec![c(0.0) - x[0], c(-0.0) - x[0]]);
    for &v in &g.outputs()[0].values {
        assert_eq!(g.node(v), Op::Un(UnOp::Neg, input(&g, 0)));
    }
}

#[test]
fn trace_rule_double_negation_and_negated_difference() {
    let g = rec::<f64>(2, |x| vec![-(-x[0]), -(x[0] - x[1])]);
    let (x0, x1) = (input(&g, 0), input(&g, 1));
    let v = &g.outputs()[0].values;
    assert_eq!(v[0], x0);
    assert_eq!(g.node(v[1]), Op::Bin(BinOp::Sub, x1, x0));
    assert_eq!(g.op_counts().neg, 0);
}

#[test]
fn trace_rule_negation_absorbed_by_add_and_sub() {
    let g = rec::<f64>(2, |x| vec![x[0] + (-x[1]), (-x[0]) + x[1], x[0] - (-x[1])]);
    let (x0, x1) = (input(&g, 0), input(&g, 1));
    let v = &g.outputs()[0].values;
    assert_eq!(g.node(v[0]), Op::Bin(BinOp::Sub, x0, x1));
    assert_eq!(g.node(v[1]), Op::Bin(BinOp::Sub, x1, x0));
    assert_eq!(g.node(v[2]), Op::Bin(BinOp::Add, x0, x1));
    assert_eq!(g.op_counts().neg, 0, "the negations are dead after absorption");
}

#[test]
fn trace_rule_negation_pulled_out_of_products() {
    let g = rec::<f64>(2, |x| {
        vec![
            (-x[0]) * x[1],
            x[0] * (-x[1]),
            (-x[0]) * (-x[1]),
            (-x[0]) / x[1],
            x[0] / (-x[1]),
            (-x[0]) / (-x[1]),
        ]
    });
    let (x0, x1) = (input(&g, 0), input(&g, 1));
    let v = &g.outputs()[0].values;
    let m = g.node(v[2]);
    assert_eq!(m, Op::Bin(BinOp::Mul, x0, x1));
    let Op::Un(UnOp::Neg, p) = g.node(v[0]) else {
        panic!("{:?}", g.node(v[0]))
    };
    assert_eq!(g.node(p), m);
    assert_eq!(v[0], v[1]);
    assert_eq!(g.node(v[5]), Op::Bin(BinOp::Div, x0, x1));
    let Op::Un(UnOp::Neg, d) = g.node(v[3]) else { panic!() };
    assert_eq!(d, v[5]);
    assert_eq!(v[3], v[4]);
    // With a constant the negation moves into the constant.
    let g = rec::<f64>(1, |x| {
        vec![(-x[0]) * c(2.5), c(2.5) * (-x[0]), (-x[0]) / c(4.0), c(3.0) / (-x[0])]
    });
    let x0 = input(&g, 0);
    let v = &g.outputs()[0].values;
    let Op::Bin(BinOp::Mul, a, b) = g.node(v[0]) else {
        panic!()
    };
    assert_eq!((a, g.const_value(b)), (x0, Some(-2.5)));
    assert_eq!(v[0], v[1]);
    let Op::Bin(BinOp::Div, a, b) = g.node(v[2]) else {
        panic!()
    };
    assert_eq!((a, g.const_value(b)), (x0, Some(-4.0)));
    let Op::Bin(BinOp::Div, a, b) = g.node(v[3]) else {
        panic!()
    };
    assert_eq!((g.const_value(a), b), (Some(-3.0), x0));
    assert_eq!(g.op_counts().neg, 0);
}

#[test]
fn trace_rule_self_difference_is_zero() {
    let g = rec::<f64>(1, |x| vec![x[0] - x[0]]);
    assert_eq!(out_op(&g), Op::Const(0.0));
}

#[test]
fn trace_rule_commutative_sharing_only() {
    let g = rec::<f64>(2, |x| {
        vec![
            x[0] + x[1],
            x[1] + x[0],
            x[0] * x[1],
            x[1] * x[0],
            x[0] - x[1],
            x[1] - x[0],
        ]
    });
    let v = &g.outputs()[0].values;
    assert_eq!(v[0], v[1]);
    assert_eq!(v[2], v[3]);
    assert_ne!(v[4], v[5], "subtraction does not commute");
    let g = rec::<f64>(2, |x| vec![x[0] / x[1], x[1] / x[0]]);
    let v = &g.outputs()[0].values;
    assert_ne!(v[0], v[1], "division does not commute");
    // Identical subexpressions are one node.
    let g = rec::<f64>(2, |x| vec![(x[0] * x[1]).sin(), (x[1] * x[0]).sin()]);
    let v = &g.outputs()[0].values;
    assert_eq!(v[0], v[1]);
    assert_eq!(g.op_counts().mul, 1);
    assert_eq!(g.op_counts().sin, 1);
}

#[test]
fn trace_never_reassociates_or_distributes() {
    let g = rec::<f64>(3, |x| {
        vec![
            (x[0] + x[1]) + x[2],
            x[0] + (x[1] + x[2]),
            x[0] * (x[1] + x[2]),
            x[0] * x[1] + x[0] * x[2],
        ]
    });
    let v = &g.outputs()[0].values;
    assert_ne!(v[0], v[1]);
    assert_ne!(v[2], v[3]);
    // Each expression keeps exactly its own operations.
    assert_eq!(g.op_counts_for(&["y"]).unwrap().add, 5);
    // No rewrite of the transcendentals beyond folding.
    let g = rec::<f64>(1, |x| {
        vec![
            (-x[0]).sin(),
            -(x[0].sin()),
            (-x[0]).cos(),
            x[0].cos(),
            (x[0] * x[0]).sqrt(),
        ]
    });
    let v = &g.outputs()[0].values;
    assert_ne!(v[0], v[1]);
    assert_ne!(v[2], v[3]);
    assert_eq!(g.op_counts().sqrt, 1);
}

#[test]
fn trace_no_unsafe_division_rules() {
    let g = rec::<f64>(1, |x| vec![x[0] / x[0], c(0.0) / x[0]]);
    let v = &g.outputs()[0].values;
    assert!(matches!(g.node(v[0]), Op::Bin(BinOp::Div, ..)), "x/x is NaN at 0: kept");
    assert!(matches!(g.node(v[1]), Op::Bin(BinOp::Div, ..)), "0/x is NaN at 0: kept");
}

// ---------------------------------------------------------------------------
// Every rule, checked numerically against plain IEEE arithmetic.

/// One expression per rule (and a few compositions), generic so that the
/// very same code runs on `f64`, `f32` and `Sym`.
#[allow(clippy::eq_op)] // `a - a` is a rule under test
fn rule_zoo<T: Scalar>(x: &[T]) -> Vec<T> {
    let k = |v: f64| T::from_f64(v);
    let (a, b, d) = (x[0], x[1], x[2]);
    vec![
        a * k(1.0),
        k(1.0) * a,
        a * k(-1.0),
        k(-1.0) * a,
        a / k(1.0),
        a / k(-1.0),
        a * k(0.0),
        k(-0.0) * a,
        a + k(0.0),
        k(0.0) + a,
        a + k(-0.0),
        a - k(0.0),
        a - k(-0.0),
        k(0.0) - a,
        k(-0.0) - a,
        -(-a),
        -(a - b),
        a + (-b),
        (-a) + b,
        a - (-b),
        (-a) * b,
        a * (-b),
        (-a) * (-b),
        (-a) / b,
        a / (-b),
        (-a) / (-b),
        (-a) * k(0.3),
        k(0.3) * (-a),
        (-a) / k(0.7),
        k(0.7) / (-b),
        a - a,
        (a + b) + d,
        a + (b + d),
        b * a + d * a,
        (a - b) * (b - a),
        -((-a) * b - d) + (-(a / (-d))),
        (a * k(0.1) + k(0.2) * k(0.3)).sin() * (b * b).sqrt() - d.cos(),
        (k(2.0).sqrt() * a) / k(3.0),
    ]
}

fn check_zoo<F: TraceFloat>() {
    let g = record::<F, _>(|ctx| {
        let x = ctx.inputs("x", 3);
        vec![("y", rule_zoo(&x))]
    })
    .unwrap();
    let p = g.program();
    let mut ev = Evaluator::<F>::new(&p).unwrap();
    let specials = [0.0, -0.0, 1.0, -1.0, 0.5, -2.25, 1e-300, 3.7, -1e10, 0.1];
    let mut inputs = Vec::new();
    for &x in &specials {
        for &y in &specials {
            for &z in &[0.0, -0.0, 1.0, -0.7, 123.456] {
                inputs.push([x, y, z]);
            }
        }
    }
    let mut zero_sign = 0;
    for xs in &inputs {
        let xf: Vec<F> = xs.iter().map(|&v| F::from_f64(v)).collect();
        ev.run(&[&xf]).unwrap();
        let got = ev.output("y").unwrap();
        let want = rule_zoo(&xf);
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            // Inputs may be 0 here, so 0/0 and friends produce NaN on both sides.
            assert!(
                same(*g, *w),
                "{:?} rule {k} at {xs:?}: traced {g:?}, direct {w:?}",
                F::PRECISION
            );
            if g.bits() != w.bits() {
                zero_sign += 1;
            }
        }
    }
    eprintln!(
        "{:?} rule zoo: {} cases, {zero_sign} zero-sign differences",
        F::PRECISION,
        inputs.len() * 38
    );
}

#[test]
fn trace_rules_are_bit_exact_f64() {
    check_zoo::<f64>();
}

#[test]
fn trace_rules_are_bit_exact_f32() {
    check_zoo::<f32>();
}

// ---------------------------------------------------------------------------
// Folding precision.

#[test]
fn trace_folding_happens_in_the_recording_precision() {
    // 1 + (2^-24 + 2^-50): in f64 the sum is exact and rounds up to f32's
    // 1 + 2^-23; in f32 the addend rounds to 2^-24 first, and 1 + 2^-24 is a
    // tie that rounds to even, i.e. 1. The engine on f32 computes the latter.
    let tiny = libm::ldexp(1.0, -24) + libm::ldexp(1.0, -50);
    let expr = |ctx: &mut Ctx| {
        let _ = ctx;
        vec![("y", vec![Sym::from_f64(1.0) + Sym::from_f64(tiny)])]
    };
    let g32 = record::<f32, _>(expr).unwrap();
    let g64 = record::<f64, _>(expr).unwrap();
    let v32 = g32.const_value(g32.outputs()[0].values[0]).unwrap();
    let v64 = g64.const_value(g64.outputs()[0].values[0]).unwrap();
    let engine32 = <f32 as Scalar>::from_f64(1.0) + <f32 as Scalar>::from_f64(tiny);
    assert_eq!(v32, 1.0);
    assert_eq!((v32 as f32).to_bits(), engine32.to_bits());
    assert_eq!(v64, 1.0 + tiny);
    assert_ne!(
        (v64 as f32).to_bits(),
        engine32.to_bits(),
        "double rounding would be wrong"
    );

    // 0.1 + 0.2, and the transcendentals: f32 folding uses sinf/sqrtf.
    let expr = |_: &mut Ctx| {
        let (a, b) = (Sym::from_f64(0.1), Sym::from_f64(0.2));
        vec![("y", vec![a + b, a.sin(), b.cos(), a.sqrt(), a / b, a * b])]
    };
    let g32 = record::<f32, _>(expr).unwrap();
    let g64 = record::<f64, _>(expr).unwrap();
    let (a32, b32) = (0.1f64 as f32, 0.2f64 as f32);
    let want32 = [
        a32 + b32,
        libm::sinf(a32),
        libm::cosf(b32),
        libm::sqrtf(a32),
        a32 / b32,
        a32 * b32,
    ];
    let want64 = [
        0.1 + 0.2,
        libm::sin(0.1),
        libm::cos(0.2),
        libm::sqrt(0.1),
        0.1 / 0.2,
        0.1 * 0.2,
    ];
    for k in 0..6 {
        let v32 = g32.const_value(g32.outputs()[0].values[k]).unwrap();
        let v64 = g64.const_value(g64.outputs()[0].values[k]).unwrap();
        assert_eq!((v32 as f32).to_bits(), want32[k].to_bits(), "f32 fold {k}");
        assert_eq!(v32, (v32 as f32) as f64, "stored f32 constants are exact f32 values");
        assert_eq!(v64.to_bits(), want64[k].to_bits(), "f64 fold {k}");
    }
    assert_ne!(g32.const_value(g32.outputs()[0].values[0]), Some(0.1 + 0.2));
    assert_eq!(g32.op_counts().total() + g64.op_counts().total(), 0);
}

#[test]
fn trace_constants_round_on_entry_and_to_f64_reports_them() {
    record::<f32, _>(|ctx| {
        let k = Sym::from_f64(0.1);
        assert_eq!(k.to_f64(), Some(0.1f32 as f64));
        assert_eq!(k.to_f64(), <f32 as Scalar>::from_f64(0.1).to_f64());
        let x = ctx.inputs("x", 1)[0];
        assert_eq!(x.to_f64(), None);
        assert_eq!((x * Sym::zero()).to_f64(), Some(0.0));
        assert_eq!(ctx.constant(2.0), Sym::from_f64(2.0), "constants are shared");
        assert_eq!(ctx.precision(), Precision::F32);
    })
    .unwrap();
    // -0 and +0 are distinct constants (their bits differ).
    record::<f64, _>(|_| assert_ne!(Sym::from_f64(0.0), Sym::from_f64(-0.0))).unwrap();
}

// ---------------------------------------------------------------------------
// Scoping and errors.

#[test]
fn trace_nested_recordings_are_independent() {
    let outer = record::<f64, _>(|ctx| {
        let x = ctx.inputs("x", 1)[0];
        let y = x * Sym::from_f64(3.0);
        let before = ctx.nodes_recorded();
        let inner = record::<f32, _>(|ictx| {
            let z = ictx.inputs("z", 2);
            // The inner recording's constants go to the inner graph.
            vec![("w", vec![z[0] + z[1] * Sym::from_f64(0.1)])]
        })
        .unwrap();
        assert_eq!(inner.precision(), Precision::F32);
        assert_eq!(inner.op_counts().mul, 1);
        assert_eq!(ctx.nodes_recorded(), before, "the inner recording wrote nothing here");
        // The outer Syms still work once the inner recording is over, and
        // constants go to the outer graph again.
        vec![("y", vec![y + Sym::from_f64(1.0)])]
    })
    .unwrap();
    let p = outer.program();
    assert_eq!(p.eval::<f64>(&[&[2.0]]).unwrap(), vec![vec![7.0]]);
    // Outer Syms keep working even while an inner recording is active.
    record::<f64, _>(|ctx| {
        let x = ctx.inputs("x", 1)[0];
        let mut y = x;
        record::<f64, _>(|_| {
            y = x * x;
        })
        .unwrap();
        vec![("y", vec![y])]
    })
    .unwrap();
}

fn panics(f: impl FnOnce() + std::panic::UnwindSafe) -> String {
    let e = std::panic::catch_unwind(f).expect_err("expected a panic");
    e.downcast_ref::<String>()
        .cloned()
        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap()
}

#[test]
fn trace_misuse_panics_clearly_and_leaves_the_thread_clean() {
    let msg = panics(|| {
        let _ = Sym::from_f64(1.0);
    });
    assert!(msg.contains("no trace::record active"), "{msg}");

    let mut leaked = None;
    record::<f64, _>(|ctx| leaked = Some(ctx.inputs("x", 1)[0])).unwrap();
    let x = leaked.unwrap();
    let msg = panics(move || {
        let _ = x + x;
    });
    assert!(msg.contains("outside its recording"), "{msg}");
    assert_eq!(x.to_f64(), None);

    let msg = panics(|| {
        let _ = record::<f64, _>(|ctx| {
            let a = ctx.inputs("a", 1)[0];
            let _ = record::<f64, _>(|ictx| {
                let b = ictx.inputs("b", 1)[0];
                let _ = a + b;
            });
        });
    });
    assert!(msg.contains("two different recordings"), "{msg}");

    // A panic inside the closure pops the recording.
    let _ = panics(|| {
        let _ = record::<f64, ()>(|_| panic!("boom"));
    });
    let msg = panics(|| {
        let _ = Sym::from_f64(1.0);
    });
    assert!(msg.contains("no trace::record active"), "stack left clean: {msg}");
    let g = record::<f64, _>(|ctx| vec![("y", ctx.inputs("x", 1))]).unwrap();
    assert_eq!(g.nodes().len(), 1);
}

#[test]
fn trace_errors_are_reported() {
    let e = record::<f64, _>(|ctx| {
        ctx.inputs("q", 1);
        ctx.inputs("q", 2);
    })
    .unwrap_err();
    assert_eq!(e, TraceError::DuplicateInput("q".into()));

    let e = record::<f64, _>(|ctx| {
        let x = ctx.inputs("x", 1);
        ctx.output("y", &x);
        vec![("y", x)]
    })
    .unwrap_err();
    assert_eq!(e, TraceError::DuplicateOutput("y".into()));

    let e = record::<f64, _>(|ctx| {
        let x = ctx.inputs("x", 1)[0];
        let mut inner_sym = None;
        record::<f64, _>(|i| inner_sym = Some(i.inputs("z", 1)[0])).unwrap();
        vec![("y", vec![x, inner_sym.unwrap()])]
    })
    .unwrap_err();
    assert_eq!(e, TraceError::ForeignSym("y".into()));

    let g = rec::<f64>(2, |x| vec![x[0] * x[1]]);
    assert_eq!(
        g.program_for(&["nope"]).unwrap_err(),
        TraceError::UnknownOutput("nope".into())
    );
    let p = g.program();
    assert!(matches!(
        Evaluator::<f32>::new(&p).unwrap_err(),
        TraceError::PrecisionMismatch { .. }
    ));
    assert_eq!(
        p.eval::<f64>(&[&[1.0]]).unwrap_err(),
        TraceError::InputShape {
            expected: vec![2],
            got: vec![1]
        }
    );
    assert!(p.eval::<f64>(&[]).is_err());
}

#[test]
fn trace_parallel_threads_record_identical_programs() {
    let handles: Vec<_> = (0..8)
        .map(|t| {
            std::thread::spawn(move || {
                let g = rec::<f64>(3, |x| {
                    let mut acc = x[0];
                    for k in 0..2000 {
                        acc = acc * x[1] + Sym::from_f64(k as f64 * 0.5) - x[2].sin();
                    }
                    vec![acc]
                });
                let p = g.program();
                (t, p.instrs.clone(), p.eval::<f64>(&[&[0.3, 0.9, -0.2]]).unwrap())
            })
        })
        .collect();
    let results: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    for (_, instrs, out) in &results[1..] {
        assert_eq!(instrs, &results[0].1);
        assert_eq!(out[0][0].to_bits(), results[0].2[0][0].to_bits());
    }
}

// ---------------------------------------------------------------------------
// Programs.

#[test]
fn trace_program_is_dce_d_dense_and_flags_outputs() {
    let g = record::<f64, _>(|ctx| {
        let x = ctx.inputs("x", 3);
        let _dead = x[0].sin() * x[2];
        let s = x[0] * x[1];
        ctx.output("s", &[s]);
        vec![("t", vec![s + x[0], s, Sym::from_f64(4.0)])]
    })
    .unwrap();
    assert!(g.nodes().len() > 7);
    let p = g.program();
    // x0, x1, s, s + x0, 4.0 (creation order) — no x2, no sin, no dead product.
    assert_eq!(p.instrs.len(), 5);
    for (k, ins) in p.instrs.iter().enumerate() {
        assert!(ins.op.operands().all(|a| a.index() < k), "topological");
    }
    let flags: Vec<bool> = p.instrs.iter().map(|i| i.is_output).collect();
    assert_eq!(flags, [false, false, true, true, true]);
    assert_eq!(
        p.inputs,
        vec![InputGroup {
            name: "x".into(),
            len: 3
        }]
    );
    let c = p.op_counts();
    assert_eq!((c.add, c.mul, c.sin, c.consts, c.inputs), (1, 1, 0, 1, 2));
    let ps = g.program_for(&["s"]).unwrap();
    assert_eq!(ps.op_counts().total(), 1);
    assert_eq!(ps.outputs.len(), 1);
    let out = p.eval::<f64>(&[&[2.0, 3.0, 5.0]]).unwrap();
    assert_eq!(out, vec![vec![6.0], vec![8.0, 6.0, 4.0]]);
    let last = p.last_uses();
    assert_eq!(last[0], Some(3));
    assert_eq!(last[2], Some(3));
    assert_eq!(last[3], None);
}

#[test]
fn trace_record_in_matches_record() {
    let f = |ctx: &mut Ctx| {
        let x = ctx.inputs("x", 1)[0];
        vec![("y", vec![x * Sym::from_f64(0.1)])]
    };
    let a = record_in(Precision::F32, f).unwrap().program();
    let b = record::<f32, _>(f).unwrap().program();
    assert_eq!(a.instrs, b.instrs);
    assert_eq!(a.precision, Precision::F32);
    assert_eq!(Precision::F32.type_name(), "f32");
}
