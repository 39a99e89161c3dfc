//! [`Program`] → Rust tokens (`proc-macro2` + `quote`).
//!
//! Every node becomes one `let`, in topological order, with exactly the
//! operation the tracer recorded: no reassociation, no `mul_add`, and
//! transcendentals from `libm`. Constants are printed as the shortest
//! decimal that parses back to the same value in the target type (Rust's
//! `{:?}` for that type), so `rustc` reproduces their bits exactly.

use super::ir::{Op, Program, Shape};
use super::ScalarType;
use proc_macro2::{Ident, Span, TokenStream};
use quote::{format_ident, quote};

/// Why a program cannot be emitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EmitError {
    /// A constant is NaN or infinite: the model would produce it at run time.
    #[error("function `{function}`: constant {value} is not finite")]
    NonFiniteConstant {
        /// Function name.
        function: String,
        /// The value.
        value: f64,
    },
    /// The assembled tokens did not parse back (a bug in the emitter).
    #[error("emitted code does not parse: {0}")]
    Syntax(String),
}

/// Pair levels between two SLP seeds (LLVM's SLP trees stop 12 deep). Of
/// 7, 10 and 14, 10 gave the fewest callgrind instructions on talos_full_v2
/// and hyq_no_sensors together.
const SEED_DEPTH: usize = 10;

/// Values declared per `let [..]: [Real; N];` statement.
const DECL_CHUNK: usize = 128;

fn var(i: usize) -> Ident {
    format_ident!("x{}", i)
}

/// The float literal of `|v|` in the target type (the shortest decimal
/// that parses back to the same value there) and whether `v` is negative:
/// the one place every emitted constant is printed.
pub(crate) fn float_lit(v: f64, scalar: ScalarType) -> (bool, syn::LitFloat) {
    let a = v.abs();
    let text = match scalar {
        ScalarType::F64 => format!("{a:?}"),
        ScalarType::F32 => format!("{:?}", a as f32),
    };
    // `{:?}` prints e.g. `0.25`, `1e-7` or `2.0`: all valid float literals.
    (v.is_sign_negative(), syn::LitFloat::new(&text, Span::call_site()))
}

/// The literal of a constant in the target type, sign separate.
fn literal(v: f64, scalar: ScalarType) -> TokenStream {
    let (neg, lit) = float_lit(v, scalar);
    if neg {
        quote!((-#lit))
    } else {
        quote!(#lit)
    }
}

/// A node used as an operand: its variable, or an inline literal.
fn operand(p: &Program, i: usize, scalar: ScalarType) -> TokenStream {
    match p.nodes[i] {
        Op::Const(v) => literal(v, scalar),
        _ => {
            let x = var(i);
            quote!(#x)
        }
    }
}

/// The function body and signature.
pub fn emit_program(p: &Program, scalar: ScalarType, doc: &str) -> Result<TokenStream, EmitError> {
    check_constants(p)?;
    let name = format_ident!("{}", p.name);
    let (mut params, unpack, unused_inputs) = input_params(p);
    params.extend(output_params(p));
    let decls = declarations(p);
    let stmts = statements(p, scalar);
    let writes = output_writes(p, scalar);
    let doc_lines = doc.lines().map(|l| {
        let l = format!(" {l}");
        quote!(#[doc = #l])
    });
    Ok(quote! {
        #(#doc_lines)*
        #[allow(clippy::all, clippy::pedantic, unused_parens, unused_variables)]
        pub fn #name(#(#params),*) {
            #(let _ = #unused_inputs;)*
            #(#unpack)*
            #(#decls)*
            #(#stmts)*
            #(#writes)*
        }
    })
}

/// Every constant must be finite: a NaN or infinity in the trace is one
/// the model would produce at run time.
fn check_constants(p: &Program) -> Result<(), EmitError> {
    for op in &p.nodes {
        if let Op::Const(v) = op {
            if !v.is_finite() {
                return Err(EmitError::NonFiniteConstant {
                    function: p.name.clone(),
                    value: *v,
                });
            }
        }
    }
    Ok(())
}

/// The input parameters (`name: &[Real; N]`), the statements that unpack
/// them and the inputs no node reads.
fn input_params(p: &Program) -> (Vec<TokenStream>, Vec<TokenStream>, Vec<Ident>) {
    // Inputs: destructure each array once, binding used elements to the
    // variable of their Input node and ignoring the rest (no indexing).
    let mut used = vec![Vec::<Option<usize>>::new(); p.inputs.len()];
    for (k, a) in p.inputs.iter().enumerate() {
        used[k] = vec![None; a.shape.len()];
    }
    for (i, op) in p.nodes.iter().enumerate() {
        if let Op::Input { arg, index } = *op {
            used[arg][index] = Some(i);
        }
    }
    let mut params = Vec::new();
    let mut unpack = Vec::new();
    for (k, a) in p.inputs.iter().enumerate() {
        let an = format_ident!("{}", a.name);
        let len: TokenStream = a.len_expr.parse().unwrap_or_else(|_| quote!(0));
        params.push(quote!(#an: &[Real; #len]));
        if used[k].iter().any(|u| u.is_some()) {
            let pats = used[k].iter().map(|u| match u {
                Some(i) => {
                    let x = var(*i);
                    quote!(#x)
                }
                None => quote!(_),
            });
            unpack.push(quote!(let [#(#pats),*] = *#an;));
        } else {
            let _ = &an;
        }
    }
    let unused_inputs: Vec<Ident> = p
        .inputs
        .iter()
        .enumerate()
        .filter(|(k, _)| used[*k].iter().all(|u| u.is_none()))
        .map(|(_, a)| format_ident!("{}", a.name))
        .collect();
    (params, unpack, unused_inputs)
}

/// The output parameters (`name: &mut [Real; N]` or `&mut [[Real; C]; R]`).
fn output_params(p: &Program) -> Vec<TokenStream> {
    let mut params = Vec::new();
    for (a, _) in p.outputs.iter().zip(&p.results) {
        let an = format_ident!("{}", a.name);
        let ty = match a.shape {
            Shape::Vector(_) => {
                let len: TokenStream = a.len_expr.parse().unwrap_or_else(|_| quote!(0));
                quote!([Real; #len])
            }
            Shape::Matrix { rows, cols } => {
                let (r, c) = split_len(&a.len_expr, rows, cols);
                quote!([[Real; #c]; #r])
            }
        };
        params.push(quote!(#an: &mut #ty));
    }
    params
}

/// The declarations of the computed values.
fn declarations(p: &Program) -> Vec<TokenStream> {
    // Computed values are declared up front, uninitialised, in a few array
    // patterns, then assigned once each. One `let` per value would nest one
    // lexical scope per value, and LLVM's debug-info emission recurses over
    // that nesting: thousands of `let`s overflow rustc's stack in any build
    // with debug info. Deferred initialisation compiles to the same SSA.
    let computed: Vec<Ident> = p
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, op)| !matches!(op, Op::Input { .. } | Op::Const(_)))
        .map(|(i, _)| var(i))
        .collect();
    computed
        .chunks(DECL_CHUNK)
        .map(|c| {
            let n = proc_macro2::Literal::usize_unsuffixed(c.len());
            quote!(let [#(#c),*]: [Real; #n];)
        })
        .collect()
}

/// The `libm` functions of the scalar type.
struct Libm {
    sin: TokenStream,
    cos: TokenStream,
    sqrt: TokenStream,
    sincos: TokenStream,
}

impl Libm {
    fn of(scalar: ScalarType) -> Self {
        let (sin, cos, sqrt, sincos) = match scalar {
            ScalarType::F64 => (
                quote!(libm::sin),
                quote!(libm::cos),
                quote!(libm::sqrt),
                quote!(libm::sincos),
            ),
            ScalarType::F32 => (
                quote!(libm::sinf),
                quote!(libm::cosf),
                quote!(libm::sqrtf),
                quote!(libm::sincosf),
            ),
        };
        Libm { sin, cos, sqrt, sincos }
    }
}

/// The right-hand side of node `i` (None for inputs, constants and the
/// two halves of a sincos, which are written as one statement).
fn rhs(p: &Program, i: usize, scalar: ScalarType, libm: &Libm) -> Option<TokenStream> {
    let o = |j: usize| operand(p, j, scalar);
    let Libm { sin, cos, sqrt, .. } = libm;
    Some(match p.nodes[i] {
        Op::Input { .. } | Op::Const(_) | Op::SinOfSinCos(_) | Op::CosOfSinCos(_) => return None,
        Op::Add(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a + #b)
        }
        Op::Sub(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a - #b)
        }
        Op::Mul(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a * #b)
        }
        Op::Div(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a / #b)
        }
        Op::Neg(a) => {
            let a = o(a);
            quote!(-#a)
        }
        Op::Sqrt(a) => {
            let a = o(a);
            quote!(#sqrt(#a))
        }
        Op::Sin(a) => {
            let a = o(a);
            quote!(#sin(#a))
        }
        Op::Cos(a) => {
            let a = o(a);
            quote!(#cos(#a))
        }
    })
}

/// The assignments of the computed values, in [`call_first_order`] with
/// the mirrored pairs as tuple assignments.
fn statements(p: &Program, scalar: ScalarType) -> Vec<TokenStream> {
    let libm = Libm::of(scalar);
    // The two halves of one `sincos(a)` (either may be dead), keyed by `a`:
    // written as one call where the first of them comes.
    let mut sincos_of: std::collections::HashMap<usize, (Option<usize>, Option<usize>)> = Default::default();
    for (i, op) in p.nodes.iter().enumerate() {
        match *op {
            Op::SinOfSinCos(a) => sincos_of.entry(a).or_default().0 = Some(i),
            Op::CosOfSinCos(a) => sincos_of.entry(a).or_default().1 = Some(i),
            _ => {}
        }
    }
    let half = |h: Option<usize>| match h {
        Some(i) => {
            let x = var(i);
            quote!(#x)
        }
        None => quote!(_),
    };
    let mut stmts = Vec::with_capacity(p.nodes.len());
    let o = |j: usize| operand(p, j, scalar);
    let expr = |i: usize| rhs(p, i, scalar, &libm);
    // Mirrored limbs as 2-lane statements (see `pairs`): each pair is
    // written as one tuple assignment, and on x86-64 the pairs LLVM's SLP
    // vectorizer should grow its vector trees from go through a 2-element
    // `black_box` store, its seed. Per lane a packed SSE2 operation is the
    // scalar one, so the bits stay the same; elsewhere the tuples compile to
    // the scalar code. Callgrind, inverse_dynamics on x86-64 (SSE2):
    // talos_full_v2 and hyq_no_sensors fewer instructions, ur5_robot the same
    // (docs/results.md, benchmark).
    let partner = super::pairs::find_pairs(p);
    let seed = super::pairs::seeds(p, &partner, SEED_DEPTH);
    for (i, pb) in super::pairs::pair_order(p, &partner, &call_first_order(p)) {
        if let Some(j) = pb {
            let (xi, xj) = (var(i), var(j));
            let (Some(ei), Some(ej)) = (expr(i), expr(j)) else {
                continue;
            };
            stmts.push(quote!((#xi, #xj) = (#ei, #ej);));
            if seed[i] {
                stmts.push(quote!(#[cfg(target_arch = "x86_64")] core::hint::black_box([#xi, #xj]);));
            }
            continue;
        }
        match p.nodes[i] {
            Op::SinOfSinCos(a) | Op::CosOfSinCos(a) => {
                // The first half reached writes both; the second is done.
                let Some((s, c)) = sincos_of.remove(&a) else { continue };
                let (s, c, a) = (half(s), half(c), o(a));
                let sincos = &libm.sincos;
                stmts.push(quote!((#s, #c) = #sincos(#a);));
            }
            _ => {
                let Some(e) = expr(i) else { continue };
                let x = var(i);
                stmts.push(quote!(#x = #e;));
            }
        }
    }
    stmts
}

/// The stores into the output parameters.
fn output_writes(p: &Program, scalar: ScalarType) -> Vec<TokenStream> {
    let mut writes = Vec::new();
    for (a, res) in p.outputs.iter().zip(&p.results) {
        let an = format_ident!("{}", a.name);
        let vals: Vec<TokenStream> = res.iter().map(|&i| operand(p, i, scalar)).collect();
        match a.shape {
            // One element at a time, plain stores. (Until the quarter-turn
            // rule made Talos' two arms trace alike, each went through
            // `black_box`, so LLVM's SLP vectorizer would not seed vector
            // trees at these consecutive stores: then talos_full_v2 −7 %.
            // Now the plain stores are fewer instructions on callgrind,
            // inverse_dynamics: talos_full_v2 14,754 → 14,662, ur5_robot
            // 1,436 → 1,401, hyq_no_sensors 3,766 → 3,787.)
            Shape::Vector(_) => {
                for (k, v) in vals.iter().enumerate() {
                    let k = proc_macro2::Literal::usize_unsuffixed(k);
                    writes.push(quote!(#an[#k] = #v;));
                }
            }
            Shape::Matrix { rows, cols } => {
                let rows_ts = (0..rows).map(|r| {
                    let row = &vals[r * cols..(r + 1) * cols];
                    quote!([#(#row),*])
                });
                writes.push(quote!(*#an = [#(#rows_ts),*];));
            }
        }
    }
    writes
}

/// The order the statements are written in: every library call (sin, cos,
/// sincos)
/// and what it depends on first, then the rest, each part in program
/// order. Still a topological order, and only the order of independent
/// statements changes, so every value is the same to the bit. Why: a call
/// clobbers every vector register (all are caller-saved on x86-64 and
/// AArch64), so a call in the middle of the arithmetic makes the compiler
/// spill and reload everything live across it; before the arithmetic
/// starts, almost nothing is.
fn call_first_order(p: &Program) -> Vec<usize> {
    let n = p.nodes.len();
    let mut first = vec![false; n];
    for i in (0..n).rev() {
        let op = p.nodes[i];
        if matches!(op, Op::Sin(_) | Op::Cos(_) | Op::SinOfSinCos(_) | Op::CosOfSinCos(_)) {
            first[i] = true;
        }
        if first[i] {
            for a in op.operands() {
                first[a] = true;
            }
        }
    }
    let (mut order, rest): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| first[i]);
    order.extend(rest);
    order
}

/// `len_expr` of a matrix is "ROWS, COLS" (e.g. "NV, NV" or "6, NV").
fn split_len(expr: &str, rows: usize, cols: usize) -> (TokenStream, TokenStream) {
    let mut it = expr.split(',').map(|s| s.trim().parse::<TokenStream>().ok());
    match (it.next().flatten(), it.next().flatten()) {
        (Some(r), Some(c)) => (r, c),
        _ => {
            let (r, c) = (
                proc_macro2::Literal::usize_unsuffixed(rows),
                proc_macro2::Literal::usize_unsuffixed(cols),
            );
            (quote!(#r), quote!(#c))
        }
    }
}
