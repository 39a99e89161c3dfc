//! The emitted `controller` module: the gain schedule as fixed-size `const`
//! tables and the control tick `step`, a thin wrapper over
//! `tauforge_runtime::control` (the same kernel the engine side runs, so
//! the two agree bit for bit once the constants do; the crate's
//! `tests/controller.rs` checks both).
//!
//! Constants are the `f64` design values printed so that they parse back
//! to the same value in the crate's scalar type (`x as f32` for `f32`: the
//! engine's `Scalar::from_f64`).

use super::names::const_idents;
use super::rust::{float_lit, EmitError};
use super::ScalarType;
use crate::control::linearize::layout;
use crate::control::schedule::GainSchedule;
use crate::model::Model;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use tauforge_runtime::control::Coord;

pub(crate) fn lit(x: f64, scalar: ScalarType) -> Result<TokenStream, EmitError> {
    if !x.is_finite() {
        return Err(EmitError::Syntax(format!("non-finite controller constant {x}")));
    }
    if scalar == ScalarType::F32 && !(x as f32).is_finite() {
        return Err(EmitError::Syntax(format!("controller constant {x} overflows f32")));
    }
    let (neg, l) = float_lit(x, scalar);
    Ok(if neg { quote!(-#l) } else { quote!(#l) })
}

pub(crate) fn array(xs: impl IntoIterator<Item = f64>, scalar: ScalarType) -> Result<TokenStream, EmitError> {
    let items = xs.into_iter().map(|x| lit(x, scalar)).collect::<Result<Vec<_>, _>>()?;
    Ok(quote!([#(#items),*]))
}

/// The `controller` module's source (formatted), to append to the
/// dynamics module.
pub fn emit_controller(model: &Model, scalar: ScalarType, s: &GainSchedule) -> Result<String, EmitError> {
    let usize_lit = |n: usize| proc_macro2::Literal::usize_unsuffixed(n);
    let nu = model.nv - 6;
    let ne = s.entries.len();
    let ns = s.sets.len();
    let set_names: Vec<&str> = s.sets.iter().map(String::as_str).collect();
    let set_idents: Vec<_> = const_idents(&set_names)
        .into_iter()
        .map(|n| format_ident!("{}", n))
        .collect();
    let set_vals = (0..ns).map(|k| proc_macro2::Literal::u16_unsuffixed(k as u16));
    let set_docs = set_names.iter().map(|n| format!(" Contact set `{n}`."));
    let pose_names: Vec<&str> = s.entries.iter().map(|e| e.pose.as_str()).collect();
    let coords = layout(model);
    let nl = coords.len();
    let layout = coords.iter().map(|c| match c {
        Coord::FreeFlyer => quote!(Coord::FreeFlyer),
        Coord::Scalar => quote!(Coord::Scalar),
        Coord::Unit2 => quote!(Coord::Unit2),
    });
    let effort = array(s.effort_limit.iter().copied(), scalar)?;
    let mut entries = Vec::with_capacity(ne);
    for e in &s.entries {
        let set = proc_macro2::Literal::u16_unsuffixed(e.set as u16);
        let sched = lit(e.schedule, scalar)?;
        let q0 = array(e.q0.iter().copied(), scalar)?;
        let tau0 = array(e.tau0.iter().copied(), scalar)?;
        // Row-major NU × 2NV.
        let k = array(
            (0..e.k.nrows())
                .flat_map(|i| (0..e.k.ncols()).map(move |j| (i, j)))
                .map(|(i, j)| e.k[(i, j)]),
            scalar,
        )?;
        entries.push(quote!(GainEntry { set: #set, schedule: #sched, q0: &#q0, tau0: &#tau0, k: &#k }));
    }
    let (nu_l, ne_l, ns_l, nl_l) = (usize_lit(nu), usize_lit(ne), usize_lit(ns), usize_lit(nl));
    let tokens = quote! {
        /// The whole-body controller designed by tauforge (Mason, Righetti &
        /// Schaal 2014): `τ = τ₀ − K·x` with `x = [q ⊖ q₀; v]`, one entry
        /// per nominal pose, looked up by contact set and scheduling
        /// variable (see `tauforge_runtime::control` for the chart ⊖, the
        /// interpolation, the saturation and the non-finite policy).
        pub mod controller {
            use super::{Real, NQ, NV};
            pub use tauforge_runtime::control::{Status, TickError};
            use tauforge_runtime::control::{Controller, Coord, GainEntry};

            /// Actuated coordinates (`NV − 6`): τ is in `v` order after the base.
            pub const NU: usize = #nu_l;
            /// Entries of [`TABLE`].
            pub const N_ENTRIES: usize = #ne_l;
            /// Names of the contact sets, by index.
            pub const SET_NAMES: [&str; #ns_l] = [#(#set_names),*];
            /// Contact-set indices for [`step`].
            pub mod set {
                #( #[doc = #set_docs] pub const #set_idents: u16 = #set_vals; )*
            }
            /// Pose name of each entry of [`TABLE`].
            pub const POSE_NAMES: [&str; N_ENTRIES] = [#(#pose_names),*];
            /// The configuration layout, one coordinate block per joint in q order.
            pub const LAYOUT: [Coord; #nl_l] = [#(#layout),*];
            /// Saturation per actuated coordinate (N·m or N); `0` means unlimited.
            pub const EFFORT_LIMIT: [Real; NU] = #effort;
            /// The gain table, sorted by set, then by schedule value.
            pub const TABLE: [GainEntry<'static, Real>; N_ENTRIES] = [#(#entries),*];

            /// The table, layout and limits together.
            pub const CONTROLLER: Controller<'static, Real> = Controller { table: &TABLE, layout: &LAYOUT, effort_limit: &EFFORT_LIMIT };

            /// One control tick: writes the torques `τ` (NU, `v` order after
            /// the base) for the state `(q, v)` under contact set `set` (see
            /// [`set`]) at scheduling value `schedule` (clamped to the set's
            /// range). `Ok(Status::Ok | Status::Saturated)` with the torques;
            /// on a non-finite input or result, `Ok(Status::SafeTorqueOff…)`
            /// with all-zero torques; `Err` (zeros too) for an unknown set.
            pub fn step(set: u16, schedule: Real, q: &[Real; NQ], v: &[Real; NV], tau: &mut [Real; NU]) -> Result<Status, TickError> {
                CONTROLLER.step_fixed::<NQ, NV, NU>(set, schedule, q, v, tau)
            }
        }
    };
    let file: syn::File = syn::parse2(tokens).map_err(|e| EmitError::Syntax(e.to_string()))?;
    Ok(prettyplease::unparse(&file))
}
