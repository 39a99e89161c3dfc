//! The emitted module: constants, names, limits, index modules and the
//! straight-line functions, as one formatted Rust file that can be
//! `include!`d (it carries no inner attributes).

use super::ir::Program;
use super::names::{const_idents, fn_suffixes};
use super::rust::{emit_program, float_lit, EmitError};
use super::ScalarType;
use crate::model::{BaseKind, JointKind, Model};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// The version stamped into the header.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

fn limit_array(vals: impl Iterator<Item = Option<f64>>, none: TokenStream, scalar: ScalarType) -> TokenStream {
    let items = vals.map(|v| match v {
        Some(x) if x.is_finite() => {
            let (neg, lit) = float_lit(x, scalar);
            if neg {
                quote!(-#lit)
            } else {
                quote!(#lit)
            }
        }
        _ => none.clone(),
    });
    quote!([#(#items),*])
}

/// Builds the module source. `frames` are the frame ids that got a
/// `frame_placement_*` program (in `programs`, after the fixed ones).
pub fn emit_module(
    model: &Model,
    scalar: ScalarType,
    frames: &[usize],
    programs: &[(Program, String)],
) -> Result<String, EmitError> {
    let real = format_ident!("{}", scalar.as_str());
    let nq = model.nq;
    let nv = model.nv;
    let joints: Vec<_> = model
        .bodies
        .iter()
        .filter(|b| b.kind != JointKind::FreeFlyer && b.mimic.is_none())
        .collect();
    let nj = joints.len();
    let names: Vec<&str> = joints.iter().map(|b| b.joint_name.as_str()).collect();
    let idents: Vec<_> = const_idents(&names)
        .into_iter()
        .map(|s| format_ident!("{}", s))
        .collect();
    let jidx = 0..nj;
    let qidx = joints.iter().map(|b| b.idx_q);
    let vidx = joints.iter().map(|b| b.idx_v);
    let jdocs = names.iter().map(|n| format!(" Joint `{n}`."));
    let jdocs2 = jdocs.clone();
    let jdocs3 = jdocs.clone();
    let lower = limit_array(
        joints.iter().map(|b| b.limits.lower),
        quote!(Real::NEG_INFINITY),
        scalar,
    );
    let upper = limit_array(joints.iter().map(|b| b.limits.upper), quote!(Real::INFINITY), scalar);
    let vel = limit_array(joints.iter().map(|b| b.limits.velocity), quote!(Real::INFINITY), scalar);
    // An effort limit of zero or less means unlimited (double_pendulum.urdf
    // of example-robot-data has effort="0"); generation warns about it.
    let eff = limit_array(
        joints.iter().map(|b| b.limits.effort.filter(|e| *e > 0.0)),
        quote!(Real::INFINITY),
        scalar,
    );

    let fnames: Vec<&str> = frames.iter().map(|&f| model.frames[f].name.as_str()).collect();
    let nf = fnames.len();
    let fidents: Vec<_> = const_idents(&fnames)
        .into_iter()
        .map(|s| format_ident!("{}", s))
        .collect();
    let fsuffix = fn_suffixes(&fnames);
    let fidx = 0..nf;
    let fdocs = fnames.iter().map(|n| format!(" Frame `{n}`."));
    let dispatch = fsuffix.iter().enumerate().map(|(k, s)| {
        let f = format_ident!("frame_placement_{}", s);
        let k = proc_macro2::Literal::usize_unsuffixed(k);
        quote!(#k => { #f(q, rot, trans); true })
    });

    let mut fns = Vec::new();
    for (p, doc) in programs {
        fns.push(emit_program(p, scalar, doc)?);
    }
    let floating = model.base == BaseKind::Floating;
    let base_doc = if floating {
        " q = [x y z qx qy qz qw, joints] (world position and unit quaternion of the base, scalar last)."
    } else {
        " The base is fixed: q holds the joints only."
    };
    let robot = &model.name;
    let lit = |n: usize| proc_macro2::Literal::usize_unsuffixed(n);
    let (nq, nv, nj, nf) = (lit(nq), lit(nv), lit(nj), lit(nf));
    let jidx = jidx.map(lit);
    let qidx = qidx.map(lit);
    let vidx = vidx.map(lit);
    let fidx = fidx.map(lit);
    let tokens = quote! {
        /// Scalar type of every function in this module.
        pub type Real = #real;
        /// Name of the robot (`<robot name>` in the URDF).
        pub const ROBOT: &str = #robot;
        /// Configuration size.
        #[doc = #base_doc]
        pub const NQ: usize = #nq;
        /// Velocity size. v = [v_local, ω_local, joint rates] for a floating base.
        pub const NV: usize = #nv;
        /// Number of joints with coordinates of their own (the base excluded).
        pub const NJ: usize = #nj;
        /// Joint names, in q/v order (depth-first, siblings by name).
        pub const JOINT_NAMES: [&str; NJ] = [#(#names),*];
        /// Lower position limits (rad or m), `-inf` where none, by joint.
        pub const POSITION_LOWER: [Real; NJ] = #lower;
        /// Upper position limits (rad or m), `inf` where none, by joint.
        pub const POSITION_UPPER: [Real; NJ] = #upper;
        /// Velocity limits (rad/s or m/s), `inf` where none, by joint.
        pub const VELOCITY_LIMIT: [Real; NJ] = #vel;
        /// Effort limits (N·m or N), `inf` where none or ≤ 0 (unlimited), by joint.
        pub const EFFORT_LIMIT: [Real; NJ] = #eff;
        /// Names of the frames with a `frame_placement_*` function.
        pub const FRAME_NAMES: [&str; #nf] = [#(#fnames),*];

        /// Joint indices into [`JOINT_NAMES`] and the limit arrays.
        pub mod joint {
            #( #[doc = #jdocs] pub const #idents: usize = #jidx; )*
        }
        /// Index of each joint's coordinate in q.
        pub mod q_index {
            #( #[doc = #jdocs2] pub const #idents: usize = #qidx; )*
        }
        /// Index of each joint's rate in v (and of its torque in τ).
        pub mod v_index {
            #( #[doc = #jdocs3] pub const #idents: usize = #vidx; )*
        }
        /// Frame indices into [`FRAME_NAMES`], for [`frame_placement`].
        pub mod frame {
            #( #[doc = #fdocs] pub const #fidents: usize = #fidx; )*
        }

        #(#fns)*

        /// World placement of frame number `frame` (see [`frame`]): writes
        /// the rotation (row-major) and translation and returns `true`, or
        /// returns `false` and writes nothing for an unknown index.
        pub fn frame_placement(frame: usize, q: &[Real; NQ], rot: &mut [[Real; 3]; 3], trans: &mut [Real; 3]) -> bool {
            match frame {
                #(#dispatch)*
                _ => { let _ = (q, rot, trans); false }
            }
        }
    };
    let file: syn::File = syn::parse2(tokens).map_err(|e| EmitError::Syntax(e.to_string()))?;
    let body = prettyplease::unparse(&file);
    Ok(format!(
        "// @generated by tauforge {VERSION}; do not edit\n// Robot \"{robot}\", scalar {}.\n\n{body}",
        scalar.as_str()
    ))
}
