//! The emitted `reduced` module: one submodule per `[[reduced]]` controller
//! (Yamane 2012) with its matrices Ū, M̂, Ĝ, K̂, the torque map T and its
//! null-space projector N as `const` fixed-size arrays, a unit type
//! `Controller` with a no_std `step`, and `reduced::CONTROLLERS` (the same
//! constants as `tauforge_runtime::control::ReducedGains`, for the crate's
//! `tests/reduced.rs`).

use super::controller::{array, lit};
use super::rust::EmitError;
use super::ScalarType;
use crate::model::Model;
use crate::reduce::design::ReducedDesign;
use crate::reduce::law::EngineReduced;
use quote::{format_ident, quote};

/// The `reduced` module's source (formatted).
pub fn emit_reduced(
    model: &Model,
    scalar: ScalarType,
    designs: &[(ReducedDesign, Option<(f64, f64)>)],
    effort_limit: &[f64],
) -> Result<String, EmitError> {
    let n = proc_macro2::Literal::usize_unsuffixed(designs.len());
    let names: Vec<&str> = designs.iter().map(|(d, _)| d.name.as_str()).collect();
    let nv = model.nv;
    let nu = nv - 6;
    let mut mods = Vec::new();
    let mut entries = Vec::new();
    for (d, pd) in designs {
        // f64 values; the cast to the crate's type happens in `lit`.
        let e = EngineReduced::<f64>::new(model, &d.controller, *pd, effort_limit);
        let m = format_ident!("{}", d.name);
        let k = e.k;
        let lit_n = |x: usize| proc_macro2::Literal::usize_unsuffixed(x);
        let (kl, kv, kk, k2k, nuk, nunu) = (
            lit_n(k),
            lit_n(k * nv),
            lit_n(k * k),
            lit_n(2 * k * k),
            lit_n(nu * k),
            lit_n(if e.null.is_empty() { 0 } else { nu * nu }),
        );
        let q0 = array(e.q0.iter().copied(), scalar)?;
        let tau0 = array(e.tau0.iter().copied(), scalar)?;
        let ubt = array(e.u_bar_t.iter().copied(), scalar)?;
        let mh = array(e.m_hat.iter().copied(), scalar)?;
        let gh = array(e.g_hat.iter().copied(), scalar)?;
        let kh = array(e.k_hat.iter().copied(), scalar)?;
        let tm = array(e.t_map.iter().copied(), scalar)?;
        let nm = array(e.null.iter().copied(), scalar)?;
        let (kp, kd) = (lit(e.kp, scalar)?, lit(e.kd, scalar)?);
        let doc = format!(
            " Reduced controller `{}`: k = {k} modes about pose `{}` ({:.1} % of the kinetic energy), ρ of the full robot under it at the control period {:.6} (full LQR {}).",
            d.name,
            d.pose,
            100.0 * d.controller.reduction.ke_share,
            d.full_spectral_radius,
            d.full_lqr_spectral_radius.map(|r| format!("{r:.6}")).unwrap_or_else(|| "-".into())
        );
        mods.push(quote! {
            #[doc = #doc]
            pub mod #m {
                use super::super::{Real, NQ, NV};
                use super::super::controller::{NU, EFFORT_LIMIT, LAYOUT};
                use tauforge_runtime::control::{ReducedGains, Status, TickError};
                /// Reduced DoF.
                pub const K: usize = #kl;
                /// Nominal configuration q₀.
                pub const Q0: [Real; NQ] = #q0;
                /// Feed-forward τ₀.
                pub const TAU0: [Real; NU] = #tau0;
                /// Ūᵀ (K × NV, row-major): q = Ūᵀ·(q ⊖ q₀), q̇ = Ūᵀ·v.
                pub const U_BAR_T: [Real; #kv] = #ubt;
                /// M̂ (K × K, row-major), the reduced inertia Σ̂⁻¹.
                pub const M_HAT: [Real; #kk] = #mh;
                /// Ĝ (K × K, row-major), the fitted stiffness.
                pub const G_HAT: [Real; #kk] = #gh;
                /// K̂ (K × 2K, row-major), the reduced LQR gain.
                pub const K_HAT: [Real; #k2k] = #kh;
                /// T (NU × K, row-major): Δτ = T·u, the minimum-norm torque map.
                pub const T_MAP: [Real; #nuk] = #tm;
                /// N (NU × NU, row-major; empty: no joint term), the null-space projector.
                pub const NULL: [Real; #nunu] = #nm;
                /// The constants for `tauforge_runtime::control::ReducedGains`.
                pub const GAINS: ReducedGains<'static, Real> = ReducedGains {
                    k: K, q0: &Q0, tau0: &TAU0, u_bar_t: &U_BAR_T, k_hat: &K_HAT, t_map: &T_MAP,
                    null: &NULL, kp: #kp, kd: #kd, layout: &LAYOUT, effort_limit: &EFFORT_LIMIT,
                };
                /// This controller, as a type.
                #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
                pub struct Controller;
                impl Controller {
                    /// One tick: τ = τ₀ − (T·K̂·[Ūᵀ(q ⊖ q₀); Ūᵀv] + N·(k_p·Δθ_j + k_d·v_j)), saturated;
                    /// zero torques and `SafeTorqueOff…` on a non-finite input or result.
                    pub fn step(&self, q: &[Real; NQ], v: &[Real; NV], tau: &mut [Real; NU]) -> Result<Status, TickError> {
                        GAINS.step_fixed::<NQ, NV, NU, K>(q, v, tau)
                    }
                }
            }
        });
        entries.push(quote!(#m::GAINS));
    }
    let tokens = quote! {
        /// Reduced-model controllers (Yamane 2012), one submodule each.
        pub mod reduced {
            use super::Real;
            use tauforge_runtime::control::ReducedGains;
            /// Names of the reduced controllers, in [`CONTROLLERS`] order.
            pub const NAMES: [&str; #n] = [#(#names),*];
            /// Every reduced controller's constants.
            pub const CONTROLLERS: [ReducedGains<'static, Real>; #n] = [#(#entries),*];
            #(#mods)*
        }
    };
    let file: syn::File = syn::parse2(tokens).map_err(|e| EmitError::Syntax(e.to_string()))?;
    Ok(prettyplease::unparse(&file))
}
