//! LQR on the reduced model and the torque map back to the joints
//! (Yamane 2012 §IV; lecture 6, slides "Control" and "Simulation").
//!
//! The reduced model `M̂q̈ + Ĉq̇ + Ĝq = u` ([`super::reduction`],
//! [`super::stiffness`]) in state-space form, `x̂ = [q; q̇]`:
//!
//! ```text
//! A = [[0, I], [−M̂⁻¹Ĝ, −M̂⁻¹Ĉ]],   B = [[0], [M̂⁻¹]]
//! ```
//!
//! and the LQR of the lecture, `J = ∫ qᵀQ₁q + q̇ᵀQ₂q̇ + uᵀRu dt` with the
//! defaults `Q₁ = 100·I`, `Q₂ = 1e-3·I`, `R = 1e-2·I` (lecture slide
//! "Simulation"), solved by [`tauforge_linalg::lqr`] (continuous CARE gain
//! checked on the ZOH-sampled loop at `dt`, or a DARE gain), `u = −K̂x̂`.
//!
//! **Torques.** `u = ŪᵀSᵀΔτ` has `k` rows against `NU = NV − 6` torques.
//! The closed-form map is the weighted minimum-norm solution
//! `Δτ = argmin ‖Δτ − Δτ_d‖²_W s.t. ŪᵀSᵀΔτ = u`, i.e.
//! `Δτ = T·u + N·Δτ_d` with `T = W⁻¹Bᵤᵀ(BᵤW⁻¹Bᵤᵀ)⁻¹`, `N = I − T·Bᵤ`,
//! `Bᵤ = ŪᵀSᵀ` — fixed matrices, computed once ([`TorqueMap`]). `Δτ_d` is
//! the optional term toward desired joint trajectories (the lecture's
//! "desired joint trajectories" cost): here a joint PD toward `θ₀`,
//! `Δτ_d = −diag(I)·(k_p·Δθ_j + k_d·Δθ̇_j)` ([`ReducedLqrOptions::joint_pd`]), which
//! acts only in the null space of the input map and so leaves `u` exact.
//! The controller is `τ = τ₀ − K_full·[Δθ; Δθ̇]` with
//! `K_full = T·K̂·blkdiag(Ūᵀ, Ūᵀ) + N·diag(I)·[k_p·S, k_d·S]`, the joint
//! gains scaled by each joint's effective inertia `I_j = 1/(M⁻¹)_jj`
//! ([`DEFAULT_JOINT_PD`]).

use super::reduction::{reduce, Reduction};
use super::stiffness::{fit_stiffness, StiffnessFit, StiffnessOptions};
use super::{check_len, ReduceError};
use crate::control::linearize::{linearize, static_feedforward, Linearization, DEFAULT_EPSILON};
use crate::engine::contact::Contact;
use crate::engine::data::Data;
use crate::model::Model;
use nalgebra::{DMatrix, DVector};
use tauforge_linalg::discretize::{eigenvalues, spectral_radius, zoh};
use tauforge_linalg::lqr::{lqr_continuous, lqr_sampled, SampledDesign};
use tauforge_linalg::realization::Realization;
use tauforge_linalg::svd::singular_values;

/// Default null-space joint PD `(k_p, k_d)` of [`ReducedLqrOptions`], per
/// unit of effective joint inertia: joint `j` gets `k_p·I_j` and `k_d·I_j`
/// with `I_j = 1/(M⁻¹)_jj` the free-body effective inertia ([`joint_inertia`]), i.e. `k_p = ω²`,
/// `k_d = 2ζω` with `ω = 100 rad/s`, `ζ = 1`.
///
/// Why a joint term at all: the full projected model of humanoid38 in double
/// support has ten open-loop unstable modes (real eigenvalues of `A_r` from
/// 3.0 to 25.9 s⁻¹: every mode with negative stiffness, modal `Ĝ_ii`
/// −200, −99, −84, −79, −38, −34, … in the full-rank Galerkin stiffness).
/// A pure `k`-DoF controller neither senses nor acts on the unstable
/// modes outside `span(Ū)`, so for `k = 2` and `k = 5` it leaves the full
/// loop unstable (`ρ ≈ 1.026 = e^{25.9·dt}` at 1 ms, printed by the
/// `reduced_lqr` tests) — the lecture's "2 DOF models don't work … due to
/// unmodeled dynamics". Scanned without the joint term: `k = 2…6, 8, 10…14` give
/// `ρ ≈ 1.024–1.026`, `k = 15, 16` give `1.0006`, `1.00003`, and
/// `k = 18…25` give `ρ = 1` to six digits (the last, lightest modes have
/// zero gravity stiffness and stay undamped double integrators); only
/// `k = l = 26` is stable by itself (`ρ ≈ 0.99687`, tested).
/// The lecture's controller adds a desired-joint-trajectory term; here it
/// is a joint PD toward `θ₀` filtered by `N`, so `u` is reproduced exactly.
///
/// Why per unit inertia: a sampled PD on a joint of effective inertia `I`
/// is stable only for `k_d·dt/I < 2` (ZOH double integrator, Jury), and the
/// joints of humanoid38 span `I = 4.2e-4` (wrist yaw) to `0.25 kg·m²` (hip
/// roll). The former uniform `(200, 0.8)` put the wrist yaws at
/// `k_d·dt/I ≈ 1.9`: the exact-ZOH check still passed (single joint
/// `ρ ≈ 0.88`), but the simulator's plant (semi-implicit Euler, two 0.5 ms
/// substeps per 1 ms hold) moves the same joint to `ρ ≈ 1.01`, and the
/// wrists chattered at their ±20 N·m limit. Scaled by `I_j`, every joint
/// has the same `k_d·dt/I = 2ζω·dt = 0.2` and `ω·dt = 0.1`, far from both
/// edges, whatever the integrator.
pub const DEFAULT_JOINT_PD: (f64, f64) = (1.0e4, 200.0);

/// Effective inertia of each joint of the free body at `q0`,
/// `I_j = 1/(M⁻¹)_{6+j,6+j}` (NU): the inertia a torque on joint `j` alone
/// sees with the rest of the body (base included) free. Holding contacts
/// only adds inertia, so this is the smallest a joint can have and bounds
/// its sampled PD gains safely. (The constrained `1/(Φ₀)_jj` was tried
/// first: the closed leg chain of double support gives hip and ankle roll
/// `≈ 21.6 kg·m²`, so `k_p ≈ 2e5` there, and the robot fell in the
/// simulator's first step.) Errors if `M(q0)` is not positive definite.
pub fn joint_inertia(model: &Model, q0: &[f64]) -> Result<DVector<f64>, ReduceError> {
    check_len("q0", q0, model.nq)?;
    let nv = model.nv;
    let nu = nv.saturating_sub(6);
    let mut data = Data::<f64>::new(model);
    let m = DMatrix::from_row_slice(nv, nv, crate::engine::crba::crba(model, &mut data, q0));
    let minv = m
        .cholesky()
        .ok_or_else(|| ReduceError::InvalidArgument("M(q0) is not positive definite".into()))?
        .inverse();
    let mut out = DVector::zeros(nu);
    for j in 0..nu {
        let d = minv[(6 + j, 6 + j)];
        if !(d > 0.0 && d.is_finite()) {
            return Err(ReduceError::InvalidArgument(format!(
                "(M⁻¹) of joint {j} is {d:e}: no effective inertia"
            )));
        }
        out[j] = 1.0 / d;
    }
    Ok(out)
}

/// Options of [`design_reduced`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct ReducedLqrOptions {
    /// Reduced DoF `k`.
    pub k: usize,
    /// `Q₁ = q1·I` on `q` (default 100).
    pub q1: f64,
    /// `Q₂ = q2·I` on `q̇` (default `1e-3`).
    pub q2: f64,
    /// `R = r·I` on `u` (default `1e-2`).
    pub r: f64,
    /// Controller period (default 1 ms): the continuous gain is checked on
    /// the ZOH-sampled reduced loop, or the DARE is solved at it; `None`
    /// for a purely continuous design.
    pub dt: Option<f64>,
    /// Continuous-checked (default) or DARE gain.
    pub method: SampledDesign,
    /// Diagonal of the torque weight `W` (dim NU, all `> 0`); empty for
    /// `W = I` (default).
    pub torque_weight: Vec<f64>,
    /// Optional joint PD `(k_p, k_d)` toward `θ₀` in the null space of the
    /// input map, per unit of effective joint inertia (s⁻², s⁻¹: joint `j`
    /// gets `k_p·I_j`, `k_d·I_j` N·m/rad, N·m·s/rad); `None` for the pure
    /// reduced controller. Default `Some((1e4, 200))`, see [`DEFAULT_JOINT_PD`].
    pub joint_pd: Option<(f64, f64)>,
    /// The `Ĝ` fit.
    pub stiffness: StiffnessOptions,
    /// Finite-difference step of the linearization.
    pub epsilon: f64,
}

impl Default for ReducedLqrOptions {
    fn default() -> Self {
        ReducedLqrOptions {
            k: 2,
            q1: 100.0,
            q2: 1e-3,
            r: 1e-2,
            dt: Some(1e-3),
            method: SampledDesign::ContinuousChecked,
            torque_weight: Vec::new(),
            joint_pd: Some(DEFAULT_JOINT_PD),
            stiffness: StiffnessOptions::default(),
            epsilon: DEFAULT_EPSILON,
        }
    }
}

/// The fixed torque map `Δτ = T·u + N·Δτ_d` (see the module doc).
#[derive(Clone, Debug)]
pub struct TorqueMap {
    /// `T = W⁻¹Bᵤᵀ(BᵤW⁻¹Bᵤᵀ)⁻¹` (NU × k), `Bᵤ·T = I`.
    pub t: DMatrix<f64>,
    /// `N = I − T·Bᵤ` (NU × NU), `Bᵤ·N = 0`.
    pub null: DMatrix<f64>,
    /// Diagonal of `W`.
    pub weight: DVector<f64>,
    /// Singular values of `Bᵤ = ŪᵀSᵀ`, descending.
    pub input_sigma: Vec<f64>,
}

impl TorqueMap {
    /// `Δτ = T·u + N·Δτ_d` (`tau_desired` `None` for `Δτ_d = 0`).
    pub fn torque(&self, u: &DVector<f64>, tau_desired: Option<&DVector<f64>>) -> Result<DVector<f64>, ReduceError> {
        if u.len() != self.t.ncols() {
            return Err(ReduceError::Length {
                what: "u",
                expected: self.t.ncols(),
                got: u.len(),
            });
        }
        let mut out = &self.t * u;
        if let Some(d) = tau_desired {
            if d.len() != self.t.nrows() {
                return Err(ReduceError::Length {
                    what: "Δτ_d",
                    expected: self.t.nrows(),
                    got: d.len(),
                });
            }
            out += &self.null * d;
        }
        Ok(out)
    }
}

/// The weighted pseudo-inverse torque map of `red`'s input map for the
/// diagonal weight `weight` (dim NU, empty for `W = I`). Errors if
/// `ŪᵀSᵀ` is not of full row rank `k`.
pub fn torque_map(red: &Reduction, weight: &[f64]) -> Result<TorqueMap, ReduceError> {
    let nu = red.nu;
    let w = if weight.is_empty() {
        DVector::from_element(nu, 1.0)
    } else {
        check_len("torque weight", weight, nu)?;
        if !weight.iter().all(|&x| x > 0.0) {
            return Err(ReduceError::InvalidArgument("torque weights must be positive".into()));
        }
        DVector::from_column_slice(weight)
    };
    let bu = &red.input_map;
    let input_sigma = singular_values(bu)?;
    let smax = input_sigma.first().copied().unwrap_or(0.0);
    let tol = 1e-10 * smax * nu as f64;
    let rank = input_sigma.iter().filter(|&&s| s > tol).count();
    if rank < red.k {
        return Err(ReduceError::InputRankDeficient {
            rank,
            k: red.k,
            sigma_min: input_sigma.last().copied().unwrap_or(0.0),
        });
    }
    let winv = DMatrix::from_diagonal(&w.map(|x| 1.0 / x));
    let winv_bt = &winv * bu.transpose();
    let gram = bu * &winv_bt;
    let ch = gram.cholesky().ok_or(ReduceError::InputRankDeficient {
        rank,
        k: red.k,
        sigma_min: input_sigma.last().copied().unwrap_or(0.0),
    })?;
    let t = winv_bt * ch.inverse();
    let null = DMatrix::identity(nu, nu) - &t * bu;
    Ok(TorqueMap {
        t,
        null,
        weight: w,
        input_sigma,
    })
}

/// `(A, B)` of `M̂q̈ + Ĉq̇ + Ĝq = u` (2k × 2k, 2k × k); see the module doc.
pub fn reduced_model(
    m_hat: &DMatrix<f64>,
    g_hat: &DMatrix<f64>,
    c_hat: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), ReduceError> {
    let k = m_hat.nrows();
    for (what, m) in [("M̂", m_hat), ("Ĝ", g_hat), ("Ĉ", c_hat)] {
        if m.shape() != (k, k) {
            return Err(ReduceError::Length {
                what,
                expected: k,
                got: m.nrows(),
            });
        }
    }
    let minv = m_hat
        .clone()
        .cholesky()
        .ok_or_else(|| ReduceError::InvalidArgument("M̂ is not positive definite".into()))?
        .inverse();
    let mut a = DMatrix::zeros(2 * k, 2 * k);
    a.view_mut((0, k), (k, k)).fill_with_identity();
    a.view_mut((k, 0), (k, k)).copy_from(&(-(&minv * g_hat)));
    a.view_mut((k, k), (k, k)).copy_from(&(-(&minv * c_hat)));
    let mut b = DMatrix::zeros(2 * k, k);
    b.view_mut((k, 0), (k, k)).copy_from(&minv);
    Ok((a, b))
}

/// A reduced-model LQR controller and its diagnostics.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct ReducedController {
    /// The reduction (`Ū`, `M̂`, maps, singular values, KE share).
    pub reduction: Reduction,
    /// The `Ĝ` fit and `Ĉ`.
    pub stiffness: StiffnessFit,
    /// Reduced `A` (2k × 2k).
    pub a: DMatrix<f64>,
    /// Reduced `B` (2k × k).
    pub b: DMatrix<f64>,
    /// `K̂` (k × 2k): `u = −K̂[q; q̇]`.
    pub k_hat: DMatrix<f64>,
    /// Relative Riccati residual.
    pub riccati_residual: f64,
    /// `max Re λ(A − BK̂)`.
    pub closed_loop_max_real: f64,
    /// `ρ(A_d − B_dK̂)` of the sampled reduced loop, if `dt` was given.
    pub reduced_spectral_radius: Option<f64>,
    /// The torque map.
    pub torque_map: TorqueMap,
    /// Effective joint inertias `I_j` ([`joint_inertia`], NU).
    pub joint_inertia: DVector<f64>,
    /// `N·diag(I_j)` (NU × NU): the null-space projector with the joint
    /// PD's per-joint scale folded in, the constant the tick multiplies by
    /// `k_p·Δθ_j + k_d·Δθ̇_j`.
    pub null_scaled: DMatrix<f64>,
    /// `K_full` (NU × 2NV) on `x = [Δθ; Δθ̇]`: `τ = τ₀ − K_full·x`.
    pub k_full: DMatrix<f64>,
    /// `τ₀` (NU).
    pub tau0: DVector<f64>,
}

impl ReducedController {
    /// `τ = τ₀ − T·K̂·[ŪᵀΔθ; ŪᵀΔθ̇] − N·diag(I)·(k_p·Δθ_j + k_d·Δθ̇_j)` for a robot
    /// state `(q, v)` (dims NQ, NV).
    pub fn torque(&self, q: &[f64], v: &[f64]) -> Result<DVector<f64>, ReduceError> {
        check_len("v", v, self.reduction.nv)?;
        let dq = self.reduction.delta(q)?;
        let mut x = DVector::zeros(2 * self.reduction.nv);
        x.rows_mut(0, self.reduction.nv).copy_from(&dq);
        x.rows_mut(self.reduction.nv, self.reduction.nv).copy_from_slice(v);
        Ok(&self.tau0 - &self.k_full * x)
    }

    /// `ρ(A_d − B_d·K_full·V)` of the full model's minimal realization
    /// `(A_r, B_r, V)` (e.g. [`crate::control::design::WholeBodyLqr::realization`])
    /// ZOH-sampled at `dt`: whether the reduced controller, mapped back to
    /// torques, stabilizes the full linearized robot, unmodelled modes
    /// included.
    pub fn full_spectral_radius(&self, real: &Realization, dt: f64) -> Result<f64, ReduceError> {
        if real.basis.nrows() != self.k_full.ncols() || real.b_r.ncols() != self.k_full.nrows() {
            return Err(ReduceError::Length {
                what: "realization basis rows",
                expected: self.k_full.ncols(),
                got: real.basis.nrows(),
            });
        }
        let (ad, bd) = zoh(&real.a_r, &real.b_r, dt)?;
        let kv = &self.k_full * &real.basis;
        Ok(spectral_radius(&(ad - bd * kv))?)
    }
}

/// Reduced LQR about `q0` with the `contacts` held (feed-forward,
/// linearization, reduction, `Ĝ` fit, LQR, torque map).
pub fn design_reduced(
    model: &Model,
    q0: &[f64],
    contacts: &[Contact],
    opts: &ReducedLqrOptions,
) -> Result<ReducedController, ReduceError> {
    let mut data = Data::<f64>::new(model);
    let ff = static_feedforward(model, &mut data, q0, contacts)?;
    let tau0: Vec<f64> = ff.tau.iter().copied().collect();
    let v0 = vec![0.0; model.nv];
    let lin = linearize(model, &mut data, q0, &v0, &tau0, contacts, opts.epsilon)?;
    design_reduced_from(model, q0, contacts, &tau0, &lin, opts)
}

/// [`design_reduced`] from an existing feed-forward `tau0` and
/// linearization `lin` at `q0`.
pub fn design_reduced_from(
    model: &Model,
    q0: &[f64],
    contacts: &[Contact],
    tau0: &[f64],
    lin: &Linearization,
    opts: &ReducedLqrOptions,
) -> Result<ReducedController, ReduceError> {
    for (what, w) in [("q1", opts.q1), ("q2", opts.q2), ("r", opts.r)] {
        if !(w > 0.0 && w.is_finite()) {
            return Err(ReduceError::InvalidArgument(format!(
                "{what} = {w} must be positive and finite"
            )));
        }
    }
    if let Some((kp, kd)) = opts.joint_pd {
        if !(kp >= 0.0 && kd >= 0.0 && kp.is_finite() && kd.is_finite()) {
            return Err(ReduceError::InvalidArgument(format!(
                "joint PD gains ({kp}, {kd}) must be non-negative and finite"
            )));
        }
    }
    let red = reduce(model, q0, lin, opts.k)?;
    let fit = fit_stiffness(model, &red, contacts, tau0, &lin.lambda, &opts.stiffness)?;
    let (a, b) = reduced_model(&red.m_hat, &fit.g_hat, &fit.c_hat)?;
    let k = red.k;
    let mut qd = DVector::from_element(2 * k, opts.q2);
    qd.rows_mut(0, k).fill(opts.q1);
    let q = DMatrix::from_diagonal(&qd);
    let r = DMatrix::identity(k, k) * opts.r;
    let (k_hat, riccati_residual, reduced_spectral_radius) = match opts.dt {
        Some(dt) => {
            let s = lqr_sampled(&a, &b, &q, &r, dt, opts.method)?;
            (s.k, s.residual_rel, Some(s.spectral_radius))
        }
        None => {
            let d = lqr_continuous(&a, &b, &q, &r)?;
            (d.k, d.residual_rel, None)
        }
    };
    let closed_loop_max_real = eigenvalues("A − BK̂", &(&a - &b * &k_hat))?
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let tm = torque_map(&red, &opts.torque_weight)?;
    let nv = red.nv;
    let nu = red.nu;
    let mut e = DMatrix::zeros(2 * k, 2 * nv);
    e.view_mut((0, 0), (k, nv)).copy_from(&red.u_bar.transpose());
    e.view_mut((k, nv), (k, nv)).copy_from(&red.u_bar.transpose());
    let mut k_full = &tm.t * &k_hat * e;
    let inertia = joint_inertia(model, q0)?;
    let null_scaled = &tm.null * DMatrix::from_diagonal(&inertia);
    if let Some((kp, kd)) = opts.joint_pd {
        let mut pd = DMatrix::zeros(nu, 2 * nv);
        for j in 0..nu {
            pd[(j, 6 + j)] = kp;
            pd[(j, nv + 6 + j)] = kd;
        }
        k_full += &null_scaled * pd;
    }
    Ok(ReducedController {
        reduction: red,
        stiffness: fit,
        a,
        b,
        k_hat,
        riccati_residual,
        closed_loop_max_real,
        reduced_spectral_radius,
        torque_map: tm,
        joint_inertia: inertia,
        null_scaled,
        k_full,
        tau0: DVector::from_column_slice(tau0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::design::{design_lqr, DesignOptions};
    use crate::control::linearize::kinetic_energy_projection;
    use crate::reduce::reduction::tests::{pseudo_random, setup};
    use crate::reduce::stiffness::projected_stiffness;

    #[test]
    fn reduced_lqr_stabilizes_full_model_humanoid38() {
        let (model, q0, contacts, tau0, lin) = setup();
        let nv = model.nv;
        let full = design_lqr(&model, &q0, &contacts, &DesignOptions::default()).unwrap();
        let real = &full.realization;
        println!(
            "full model: minimal realization rank {} of {}, full-LQR ρ at 1 ms {:?}",
            real.rank,
            2 * nv,
            full.sampled_spectral_radius
        );
        let dt = 1e-3;
        for k in [2, 5] {
            let opts = ReducedLqrOptions {
                k,
                ..Default::default()
            };
            let c = design_reduced_from(&model, &q0, &contacts, &tau0, &lin, &opts).unwrap();
            let rho = c.full_spectral_radius(real, dt).unwrap();
            let pure = ReducedLqrOptions {
                joint_pd: None,
                ..opts.clone()
            };
            let cp = design_reduced_from(&model, &q0, &contacts, &tau0, &lin, &pure).unwrap();
            let rho_pure = cp.full_spectral_radius(real, dt).unwrap();
            println!("k = {k}: pure reduced controller (no joint term) on the full model: ρ = {rho_pure:.6}");
            // Without the joint term the map is T·K̂·Ē exactly.
            let mut e = DMatrix::zeros(2 * k, 2 * nv);
            e.view_mut((0, 0), (k, nv)).copy_from(&cp.reduction.u_bar.transpose());
            e.view_mut((k, nv), (k, nv)).copy_from(&cp.reduction.u_bar.transpose());
            assert!((&cp.k_full - &cp.torque_map.t * &cp.k_hat * e).amax() < 1e-9);
            println!(
                "k = {k}: KE share {:.4}, Ĝ residual {:.2e}, reduced ρ {:?}, max Re λ {:.3e}, \
                 K̂ = {:.4}\n  full-model ρ(A_d − B_d K_full V) at 1 ms with joint PD {:?} = {rho:.9}",
                c.reduction.ke_share,
                c.stiffness.residual_rel,
                c.reduced_spectral_radius,
                c.closed_loop_max_real,
                c.k_hat,
                opts.joint_pd
            );
            // Torque map: Bᵤ T = I, Bᵤ N = 0.
            let bu = &c.reduction.input_map;
            assert!((bu * &c.torque_map.t - DMatrix::identity(k, k)).amax() < 1e-10);
            assert!((bu * &c.torque_map.null).amax() < 1e-10);
            // T u is the minimum-norm solution: adding a null-space part
            // only increases ‖Δτ‖.
            let u = pseudo_random(k, 7);
            let t0 = c.torque_map.torque(&u, None).unwrap();
            let d = pseudo_random(c.reduction.nu, 9);
            let t1 = c.torque_map.torque(&u, Some(&d)).unwrap();
            assert!((bu * &t1 - &u).amax() < 1e-10);
            assert!(t1.norm() >= t0.norm());
            // The controller equals the documented formula.
            let mut q = vec![0.0; model.nq];
            let dth = pseudo_random(nv, 3) * 1e-3;
            tauforge_runtime::control::integrate_chart(&c.reduction.layout, &q0, dth.as_slice(), &mut q).unwrap();
            let v = pseudo_random(nv, 4) * 1e-2;
            let (qr, vr) = c.reduction.state(&q, v.as_slice()).unwrap();
            let mut xr = DVector::zeros(2 * k);
            xr.rows_mut(0, k).copy_from(&qr);
            xr.rows_mut(k, k).copy_from(&vr);
            let (kp, kd) = opts.joint_pd.unwrap();
            let pd = dth.rows(6, c.reduction.nu) * kp + v.rows(6, c.reduction.nu) * kd;
            let pd = pd.component_mul(&c.joint_inertia);
            let expect = &c.tau0 - &c.torque_map.t * (&c.k_hat * xr) - &c.torque_map.null * pd;
            let got = c.torque(&q, v.as_slice()).unwrap();
            assert!((got - expect).amax() < 1e-9);
            assert!(c.closed_loop_max_real < 0.0);
            assert!(
                rho < 1.0,
                "k = {k}: the reduced controller does not stabilize the full model (ρ = {rho})"
            );
        }
        // The joint term's scan (per unit inertia, k_p = ω², k_d = 2ζω):
        // printed, so the default's margin can be read off.
        for k in [2, 5] {
            for (w, z) in [(30.0, 1.0), (50.0, 1.0), (100.0, 0.7), (100.0, 1.0), (200.0, 1.0)] {
                let opts = ReducedLqrOptions {
                    k,
                    joint_pd: Some((w * w, 2.0 * z * w)),
                    ..Default::default()
                };
                let c = design_reduced_from(&model, &q0, &contacts, &tau0, &lin, &opts).unwrap();
                println!(
                    "scan k = {k}, ω = {w}, ζ = {z}: ρ = {:.6}",
                    c.full_spectral_radius(real, dt).unwrap()
                );
            }
        }
        // A non-uniform weight W: still Bᵤ·T = I, and T·u is the W-weighted
        // minimum: W·T·u ∈ range(Bᵤᵀ), i.e. N-orthogonal (NᵀW T u = 0).
        let red = reduce(&model, &q0, &lin, 5).unwrap();
        let w: Vec<f64> = (0..red.nu).map(|j| 1.0 + j as f64).collect();
        let tm = torque_map(&red, &w).unwrap();
        let bu = &red.input_map;
        assert!((bu * &tm.t - DMatrix::identity(5, 5)).amax() < 1e-10);
        let u = pseudo_random(5, 11);
        let wt = DMatrix::from_diagonal(&tm.weight) * (&tm.t * &u);
        let kkt = (tm.null.transpose() * &wt).amax() / wt.amax();
        assert!(kkt < 1e-10, "{kkt:e}");
        assert!(torque_map(&red, &[1.0; 3]).is_err());
        let mut neg = w.clone();
        neg[0] = -1.0;
        assert!(torque_map(&red, &neg).is_err());
        // Bad input.
        let bad = ReducedLqrOptions {
            r: 0.0,
            ..Default::default()
        };
        assert!(design_reduced_from(&model, &q0, &contacts, &tau0, &lin, &bad).is_err());
        let bad = ReducedLqrOptions {
            torque_weight: vec![1.0; 3],
            ..Default::default()
        };
        assert!(design_reduced_from(&model, &q0, &contacts, &tau0, &lin, &bad).is_err());
    }

    #[test]
    fn reduced_lqr_full_rank_reproduces_projected_model_humanoid38() {
        let (model, q0, contacts, tau0, lin) = setup();
        let nv = model.nv;
        let l = lin.phi0_rank_expected;
        let proj = kinetic_energy_projection(&lin).unwrap();
        let red = reduce(&model, &q0, &lin, l).unwrap();
        let fit = crate::reduce::stiffness::fit_stiffness(
            &model,
            &red,
            &contacts,
            &tau0,
            &lin.lambda,
            &StiffnessOptions::default(),
        )
        .unwrap();
        let galerkin = projected_stiffness(&red, &lin.gamma).unwrap();
        let (a, b) = reduced_model(&red.m_hat, &fit.g_hat, &fit.c_hat).unwrap();
        // Ē = blkdiag(Ū, Ū): the projected model restricted to span(Ē) is
        // the reduced one, A_proj Ē = Ē A, and ĒᵀB_proj = B·ŪᵀSᵀ.
        let mut e = DMatrix::zeros(2 * nv, 2 * l);
        e.view_mut((0, 0), (nv, l)).copy_from(&red.u_bar);
        e.view_mut((nv, l), (nv, l)).copy_from(&red.u_bar);
        let inv = (&proj.a * &e - &e * &a).norm() / proj.a.norm();
        let bdiff = (e.transpose() * &proj.b - &b * &red.input_map).norm() / proj.b.norm();
        // ŪŪᵀ = P at full rank.
        let pdiff = (&red.u_bar * red.u_bar.transpose() - &proj.p).amax();
        println!(
            "k = l = {l}: |A_proj Ē − Ē Â|/|A_proj| = {inv:.3e}, |ĒᵀB_proj − B̂Bᵤ|/|B| = {bdiff:.3e}, \
             |ŪŪᵀ − P| = {pdiff:.1e}, fit residual {:.2e} ({} poses, settled after {:?}), \
             |Ĝ_fit − Ĝ_Galerkin|/|Ĝ| = {:.2e}, KE share {:.6}",
            fit.residual_rel,
            fit.poses,
            fit.settled_after,
            (&fit.g_hat - &galerkin).norm() / galerkin.norm(),
            red.ke_share
        );
        assert!(pdiff < 1e-10);
        assert!(inv < 1e-5, "{inv:e}");
        assert!(bdiff < 1e-10, "{bdiff:e}");
        assert!((red.ke_share - 1.0).abs() < 1e-12);
        // With every mode kept, the pure reduced controller (no joint
        // term) sees and acts on all constraint-consistent modes and
        // stabilizes the full model by itself.
        let full = design_lqr(&model, &q0, &contacts, &DesignOptions::default()).unwrap();
        let opts = ReducedLqrOptions {
            k: l,
            joint_pd: None,
            ..Default::default()
        };
        let c = design_reduced_from(&model, &q0, &contacts, &tau0, &lin, &opts).unwrap();
        let rho = c.full_spectral_radius(&full.realization, 1e-3).unwrap();
        println!(
            "k = l = {l}, pure reduced controller on the full model: ρ = {rho:.9} \
             (full-body LQR: {:?})",
            full.sampled_spectral_radius
        );
        assert!(rho < 1.0, "{rho}");
    }
}
