//! Whole-body LQR design about a static pose in contact (Mason, Righetti &
//! Schaal 2014, §II): [`super::linearize`] (eqs. (8)–(14)), the minimal
//! realization ([`tauforge_linalg::realization`], §II-C) and the LQR
//! ([`tauforge_linalg::lqr`], eqs. (15)–(16)), giving `τ = τ₀ − Kx` with
//! `x = [Δθ; Δθ̇]`, `Δθ = q ⊖ q₀` (see [`super::linearize`] for the
//! conventions).
//!
//! The state cost is either the joint-space `Q = diag(q_pos·I, q_vel·I)`
//! or the LQR-momentum cost of eqs. (19)–(27) ([`super::costs`]), with
//! `R = r·I`. The gain is either the continuous CARE gain checked on the
//! ZOH-sampled loop, or designed directly in discrete time (DARE on the
//! ZOH-sampled minimal realization, [`tauforge_linalg::lqr::lqr_sampled`]).

use super::cop::{centers_of_pressure, CenterOfPressure, CopError, SoleGeometry};
use super::costs::{momentum_cost, MomentumWeights};
use super::linearize::{
    kinetic_energy_projection, linearize, static_feedforward, FeedForward, Linearization, LinearizeError, Projection,
    DEFAULT_EPSILON,
};
use super::wrench::{linearize_wrench, wrench_cost, WrenchCost, WrenchWeights};
use crate::engine::contact::Contact;
use crate::engine::data::Data;
use crate::model::Model;
use nalgebra::{DMatrix, DVector};
use std::time::{Duration, Instant};
use tauforge_linalg::discretize::eigenvalues;
use tauforge_linalg::lqr::{
    condition_numbers, lqr_continuous, lqr_sampled, lqr_sampled_cross, LqrDesign, SampledDesign, SampledLqr,
};
use tauforge_linalg::realization::{controllable_subspace, RankTolerance, Realization};
use tauforge_linalg::svd::singular_values;

/// The state cost `Q` of the LQR (eq. (15)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StateCost {
    /// Joint-space cost `Q = diag(q_pos·I, q_vel·I)` on `x = [Δθ; Δθ̇]`
    /// (base coordinates included).
    Joint {
        /// Weight on every `Δθ` coordinate (`Q₁₁ = q_pos·I`), `> 0`.
        q_pos: f64,
        /// Weight on every `Δθ̇` coordinate (`Q₂₂ = q_vel·I`), `> 0`.
        q_vel: f64,
    },
    /// The LQR-momentum cost `Q = blkdiag(A_G1ᵀQ_comA_G1/m², A_GᵀQ_GA_G) + Q_R`
    /// (eqs. (19)–(27), [`momentum_cost`]).
    Momentum(MomentumWeights),
}

impl StateCost {
    /// The joint-space default, `q_pos = 100`, `q_vel = 0.01` (see
    /// [`DesignOptions::default`]).
    pub const JOINT_DEFAULT: StateCost = StateCost::Joint {
        q_pos: 100.0,
        q_vel: 0.01,
    };

    /// The LQR-momentum cost with [`MomentumWeights::default`].
    pub fn momentum_default() -> StateCost {
        StateCost::Momentum(MomentumWeights::default())
    }
}

/// Options of [`design_lqr`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct DesignOptions {
    /// The state cost `Q`.
    pub cost: StateCost,
    /// Weight on every torque (`R = r·I`), `> 0`.
    pub r: f64,
    /// Per-torque factors on `r` (`R = r·diag(r_scale)`, NU entries, each
    /// `> 0`); empty: all 1. A large factor makes the LQR use that joint
    /// little (the contact switch weights the stance ankle, whose high
    /// single-support gains shake the foot on the compliant ground).
    pub r_scale: Vec<f64>,
    /// Finite-difference step of [`linearize`].
    pub epsilon: f64,
    /// The controller period. With [`SampledDesign::ContinuousChecked`] the
    /// continuous gain is checked on the ZOH-sampled loop at this period
    /// (`ρ(A_d − B_dK) < 1`, else an error); with [`SampledDesign::Dare`] it
    /// is the sampling period of the discrete design (required).
    pub dt: Option<f64>,
    /// Continuous CARE gain (checked at `dt`, the default) or discrete
    /// DARE gain on the ZOH-sampled minimal realization at `dt`
    /// (`Q_d = Q·dt`, `R_d = R·dt`).
    pub method: SampledDesign,
    /// Rank decisions of the staircase.
    pub rank_tol: RankTolerance,
    /// Support polygons of the [`Contact::Flat6D`] contacts, in contact
    /// order, for the centre-of-pressure report
    /// ([`WholeBodyLqr::cop`]); empty to skip it.
    pub soles: Vec<SoleGeometry>,
    /// Cost on the linearized contact wrench of the flat contacts (sole
    /// moments and tangential forces, [`super::wrench`]), added to `Q`, `R`
    /// with the cross term `N`; zero (the default) leaves the design as it
    /// was. Needs `dt`.
    pub wrench: WrenchWeights,
}

impl Default for DesignOptions {
    /// Joint cost `q_pos = 100`, `q_vel = 0.01`, `r = 1`, `ε = 1e-4`,
    /// `dt = 1 ms`, continuous gain checked at `dt`.
    ///
    /// The fastest closed-loop pole is set by the velocity weight:
    /// `|λ|_max ≈ σ_max(Φ₀)·√(q_vel/r)` (the lightest link; σ_max(Φ₀) ≈ 2.4e3
    /// for humanoid38), so a 1 kHz loop needs `q_vel/r ≲ 1e-2`. On humanoid38
    /// in double support these give `|λ|_max ≈ 2.1e2 rad/s` (`|λ|·dt ≈ 0.21`),
    /// slowest decay rate ≈ 2.1 s⁻¹, and `ρ(A_d − B_dK) ≈ 0.9979` at 1 kHz;
    /// `q_vel/r = 1e-1` already gives `|λ|·dt ≈ 0.75`, and `1` is unstable
    /// when sampled (`ρ ≈ 1.4`). Only the ratios matter (`K` is invariant to
    /// scaling `Q` and `R` together).
    fn default() -> Self {
        DesignOptions {
            cost: StateCost::JOINT_DEFAULT,
            r: 1.0,
            r_scale: Vec::new(),
            epsilon: DEFAULT_EPSILON,
            dt: Some(1e-3),
            method: SampledDesign::ContinuousChecked,
            rank_tol: RankTolerance::Default,
            soles: Vec::new(),
            wrench: WrenchWeights::default(),
        }
    }
}

/// A whole-body LQR design and its diagnostics.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct WholeBodyLqr {
    /// The nominal configuration `q₀`.
    pub q0: Vec<f64>,
    /// The feed-forward `τ₀` and its equilibrium checks.
    pub feedforward: FeedForward,
    /// Centre of pressure of each flat contact under `τ₀`'s contact wrench
    /// (empty unless [`DesignOptions::soles`] was given).
    pub cop: Vec<CenterOfPressure>,
    /// The full state cost `Q` (2NV × 2NV) used (with the wrench cost's
    /// `CᵀWC` if any).
    pub q_cost: DMatrix<f64>,
    /// The full-state gain `K` ((NV − 6) × 2NV) on `x = [Δθ; Δθ̇]`:
    /// `K = K_r Vᵀ`, zero on the uncontrollable (constraint-violating)
    /// directions.
    pub k: DMatrix<f64>,
    /// The unprojected linearization (eq. (12)).
    pub linearization: Linearization,
    /// The projection (eqs. (13)–(14)).
    pub projection: Projection,
    /// The minimal realization of the projected pair.
    pub realization: Realization,
    /// The input cost `R` (NU × NU) (with the wrench cost's `DᵀWD` if any).
    pub r_cost: DMatrix<f64>,
    /// The contact-wrench cost ([`DesignOptions::wrench`]) if its weights
    /// are not zero; its cross term `N` (full state) enters the design as
    /// `VᵀN` on the realization.
    pub wrench: Option<WrenchCost>,
    /// The gain method used.
    pub method: SampledDesign,
    /// The gain on the realization, `K_r` (`k = K_r Vᵀ`).
    pub k_reduced: DMatrix<f64>,
    /// The continuous LQR on the realization (`k` is `K_r`); `None` for a
    /// discrete ([`SampledDesign::Dare`]) design.
    pub reduced: Option<LqrDesign>,
    /// The sampled design or check at `dt`, if `dt` was given.
    pub sampled: Option<SampledLqr>,
    /// `ρ(A_d − B_dK_r)` of the sampled realization, if `dt` was given.
    pub sampled_spectral_radius: Option<f64>,
    /// Relative residual of the Riccati equation solved (CARE or DARE).
    pub riccati_residual: f64,
    /// `max Re λ(A_r − B_rK_r)` of the continuous closed loop (for a DARE
    /// gain too).
    pub closed_loop_max_real: f64,
    /// `max |λ(A_r − B_rK_r)|` (rad/s).
    pub fastest_pole: f64,
    /// `min |Re λ(A_r − B_rK_r)|`: the slowest decay rate (s⁻¹).
    pub slowest_decay: f64,
    /// `(cond, cond_nonzero)` of the unprojected `A` (eq. (12)).
    pub cond_a_unprojected: (f64, f64),
    /// `(cond, cond_nonzero)` of the projected `A` (eq. (14)).
    pub cond_a_projected: (f64, f64),
    /// `cond(A_r)` of the minimal realization (`∞`-like when `Γ` has exact
    /// zero-stiffness directions, e.g. vertical-axis joints).
    pub cond_a_reduced: f64,
    /// Singular-value census of the unprojected `A` ([`SingularCensus`]).
    pub census_unprojected: SingularCensus,
    /// Singular-value census of the projected `A`.
    pub census_projected: SingularCensus,
    /// `‖(I − P)Γ‖_F / ‖Γ‖_F`: the constraint-violating part of the
    /// numerical `Γ` that the projection removes (zero in exact arithmetic
    /// at an equilibrium, since `J_cΓ = −(∂J_c/∂θ)(ΦSᵀτ₀ + φ) = 0`).
    pub constraint_leak: f64,
    /// Wall-clock time of each step.
    pub timings: DesignTimings,
}

/// Wall-clock time of each step of [`design_lqr`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[non_exhaustive]
pub struct DesignTimings {
    /// [`static_feedforward`] (and the CoP).
    pub feedforward: Duration,
    /// [`linearize`] (4·NV constrained-dynamics evaluations).
    pub linearize: Duration,
    /// [`kinetic_energy_projection`].
    pub projection: Duration,
    /// The controllability staircase.
    pub realization: Duration,
    /// Building `Q` (and `VᵀQV`).
    pub cost: Duration,
    /// The CARE or DARE, and the sampled check.
    pub riccati: Duration,
    /// Closed-loop spectrum, condition numbers and singular-value censuses.
    pub diagnostics: Duration,
}

impl DesignTimings {
    /// The sum of the steps.
    pub fn total(&self) -> Duration {
        self.feedforward
            + self.linearize
            + self.projection
            + self.realization
            + self.cost
            + self.riccati
            + self.diagnostics
    }
}

/// Where the singular values of a numerically computed `A` fall (§II-C:
/// "singular values of A that should be 0 due to the constraints are small
/// but not zero"), relative to `σ_max`: roundoff `σ ≤ n·u·σ_max`, small
/// `n·u·σ_max < σ ≤ SIGNIFICANT_RTOL·σ_max` (finite-difference noise and
/// O(ε²) truncation), significant above.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct SingularCensus {
    /// `σ_max`.
    pub sigma_max: f64,
    /// Count at roundoff level.
    pub roundoff: usize,
    /// Count in the "small but not zero" band.
    pub small: usize,
    /// Count of significant singular values.
    pub significant: usize,
    /// `σ_max / min{σ > n·u·σ_max}` (the paper's "ratio between the
    /// largest and smallest non-zero singular value").
    pub cond_nonzero: f64,
    /// `σ_max / min{σ > SIGNIFICANT_RTOL·σ_max}`: at most
    /// `1 / SIGNIFICANT_RTOL` by construction, and for the linearized `A`
    /// (whose identity block contributes singular values 1) just
    /// `σ_max(Γ)` when that exceeds 1 — a size, not a test of the
    /// projection.
    pub cond_significant: f64,
}

/// Relative level separating finite-difference noise from physical
/// singular values in [`SingularCensus`].
pub const SIGNIFICANT_RTOL: f64 = 1e-6;

/// The [`SingularCensus`] of a square matrix.
pub fn singular_census(a: &DMatrix<f64>) -> Result<SingularCensus, LinearizeError> {
    Ok(census_of(&singular_values(a)?, a.nrows()))
}

/// [`SingularCensus`] and `(cond, cond_nonzero)` (as
/// [`condition_numbers`]) from one SVD of the square `a`.
fn census_and_cond(a: &DMatrix<f64>) -> Result<(SingularCensus, (f64, f64)), LinearizeError> {
    tauforge_linalg::check_square("A", a)?;
    let sv = singular_values(a)?;
    let c = census_of(&sv, a.nrows());
    let smin = sv.last().copied().unwrap_or(0.0);
    let cond = if smin > 0.0 { c.sigma_max / smin } else { f64::INFINITY };
    let cond_nz = if c.cond_nonzero.is_finite() && c.sigma_max > 0.0 {
        c.cond_nonzero
    } else {
        f64::INFINITY
    };
    Ok((c, (cond, cond_nz)))
}

/// The census of descending singular values `sv` of an `n × n` matrix.
fn census_of(sv: &[f64], n: usize) -> SingularCensus {
    let smax = sv.first().copied().unwrap_or(0.0);
    let floor = n as f64 * f64::EPSILON * smax;
    let sig = SIGNIFICANT_RTOL * smax;
    let roundoff = sv.iter().filter(|&&s| s <= floor).count();
    let significant = sv.iter().filter(|&&s| s > sig).count();
    let min_above = |t: f64| sv.iter().copied().filter(|&s| s > t).fold(f64::INFINITY, f64::min);
    SingularCensus {
        sigma_max: smax,
        roundoff,
        small: sv.len() - roundoff - significant,
        significant,
        cond_nonzero: smax / min_above(floor),
        cond_significant: smax / min_above(sig),
    }
}

impl WholeBodyLqr {
    /// `τ = τ₀ − K x` for a state error `x = [Δθ; Δθ̇]` (dim 2NV).
    pub fn torque(&self, x: &DVector<f64>) -> Result<DVector<f64>, LinearizeError> {
        if x.len() != self.k.ncols() {
            return Err(LinearizeError::Length {
                what: "x",
                expected: self.k.ncols(),
                got: x.len(),
            });
        }
        Ok(&self.feedforward.tau - &self.k * x)
    }
}

/// Linearize + project + realize + LQR about the static pose `q0` with
/// the `contacts` held (see [`DesignOptions`]).
pub fn design_lqr(
    model: &Model,
    q0: &[f64],
    contacts: &[Contact],
    opts: &DesignOptions,
) -> Result<WholeBodyLqr, LinearizeError> {
    check_options(opts)?;
    let mut data = Data::<f64>::new(model);
    let t0 = Instant::now();
    let feedforward = static_feedforward(model, &mut data, q0, contacts)?;
    let cop = if opts.soles.is_empty() {
        Vec::new()
    } else {
        centers_of_pressure(contacts, feedforward.force.as_slice(), &opts.soles)
            .map_err(|e: CopError| LinearizeError::InvalidArgument(e.to_string()))?
    };
    let nv = model.nv;
    let v0 = vec![0.0; nv];
    let tau0: Vec<f64> = feedforward.tau.iter().copied().collect();
    let t1 = Instant::now();
    let lin = linearize(model, &mut data, q0, &v0, &tau0, contacts, opts.epsilon)?;
    let t2 = Instant::now();
    let proj = kinetic_energy_projection(&lin)?;
    let t3 = Instant::now();
    let realization = controllable_subspace(&proj.a, &proj.b, opts.rank_tol)?;
    let t4 = Instant::now();
    if realization.rank == 0 {
        return Err(LinearizeError::InvalidArgument(
            "the projected pair has no controllable part".into(),
        ));
    }
    let nu = lin.b.ncols();
    let q = state_cost_matrix(model, q0, &opts.cost)?;
    let mut r = input_cost_matrix(opts, nu)?;
    let wrench = if opts.wrench.is_zero() {
        None
    } else {
        let wl = linearize_wrench(model, &mut data, q0, &v0, &tau0, contacts, opts.epsilon)?;
        Some(wrench_cost(&wl, contacts, &opts.wrench)?)
    };
    let mut q = q;
    if let Some(w) = &wrench {
        q += &w.q;
        r += &w.r;
    }
    let v = &realization.basis;
    // The realized state is z = Vᵀx (x = Vz on the controllable part), so
    // the cost maps as Q: VᵀQV and the cross term as N: VᵀN.
    let q_r = v.transpose() * &q * v;
    let q_r = (&q_r + q_r.transpose()) * 0.5;
    let t5 = Instant::now();
    let (reduced, sampled) = riccati(&realization, &q_r, &r, wrench.as_ref(), opts)?;
    let (k_reduced, riccati_residual) = match (&reduced, &sampled) {
        (Some(c), _) => (c.k.clone(), c.residual_rel),
        (None, Some(s)) => (s.k.clone(), s.residual_rel),
        (None, None) => return Err(LinearizeError::InvalidArgument("design produced no gain".into())),
    };
    let t6 = Instant::now();
    let (closed_loop_max_real, fastest_pole, slowest_decay) =
        closed_loop_poles(&realization, reduced.as_ref(), &k_reduced)?;
    let k = &k_reduced * v.transpose();
    let (census_unprojected, cond_a_unprojected) = census_and_cond(&lin.a)?;
    let (census_projected, cond_a_projected) = census_and_cond(&proj.a)?;
    let cond_a_reduced = match (&reduced, &sampled) {
        (Some(c), _) => c.cond_a,
        (None, Some(s)) => s.cond_a,
        (None, None) => condition_numbers(&realization.a_r)?.0,
    };
    let g = &lin.gamma;
    let constraint_leak = (g - &proj.p * g).norm() / g.norm().max(f64::MIN_POSITIVE);
    let t7 = Instant::now();
    let timings = DesignTimings {
        feedforward: t1 - t0,
        linearize: t2 - t1,
        projection: t3 - t2,
        realization: t4 - t3,
        cost: t5 - t4,
        riccati: t6 - t5,
        diagnostics: t7 - t6,
    };
    Ok(WholeBodyLqr {
        q0: q0.to_vec(),
        feedforward,
        cop,
        q_cost: q,
        k,
        linearization: lin,
        projection: proj,
        realization,
        method: opts.method,
        k_reduced,
        sampled_spectral_radius: sampled.as_ref().map(|s| s.spectral_radius),
        reduced,
        r_cost: r,
        wrench,
        sampled,
        riccati_residual,
        closed_loop_max_real,
        fastest_pole,
        slowest_decay,
        cond_a_unprojected,
        cond_a_projected,
        cond_a_reduced,
        census_unprojected,
        census_projected,
        constraint_leak,
        timings,
    })
}

/// The weights positive and finite, and a `dt` where the design needs one.
fn check_options(opts: &DesignOptions) -> Result<(), LinearizeError> {
    let mut positive = vec![("r", opts.r)];
    match &opts.cost {
        StateCost::Joint { q_pos, q_vel } => {
            positive.push(("q_pos", *q_pos));
            positive.push(("q_vel", *q_vel));
        }
        StateCost::Momentum(w) => w.validate()?,
    }
    opts.wrench.validate()?;
    if !opts.wrench.is_zero() && opts.dt.is_none() {
        return Err(LinearizeError::InvalidArgument(
            "a contact-wrench cost (q_cop, q_slide) needs a sampling period dt".into(),
        ));
    }
    for (what, w) in positive {
        if !(w > 0.0 && w.is_finite()) {
            return Err(LinearizeError::InvalidArgument(format!(
                "{what} = {w} must be positive and finite"
            )));
        }
    }
    if opts.method == SampledDesign::Dare && opts.dt.is_none() {
        return Err(LinearizeError::InvalidArgument(
            "a discrete (DARE) design needs a sampling period dt".into(),
        ));
    }
    Ok(())
}

/// The state cost `Q` (2NV × 2NV) at `q0`, before the wrench cost.
fn state_cost_matrix(model: &Model, q0: &[f64], cost: &StateCost) -> Result<DMatrix<f64>, LinearizeError> {
    let nv = model.nv;
    Ok(match cost {
        StateCost::Joint { q_pos, q_vel } => {
            let mut qd = DVector::from_element(2 * nv, *q_vel);
            qd.rows_mut(0, nv).fill(*q_pos);
            DMatrix::from_diagonal(&qd)
        }
        StateCost::Momentum(w) => momentum_cost(model, q0, w)?.q,
    })
}

/// The input cost `R = r·diag(r_scale)` (NU × NU), before the wrench cost.
fn input_cost_matrix(opts: &DesignOptions, nu: usize) -> Result<DMatrix<f64>, LinearizeError> {
    if !opts.r_scale.is_empty()
        && (opts.r_scale.len() != nu || opts.r_scale.iter().any(|x| !(*x > 0.0 && x.is_finite())))
    {
        return Err(LinearizeError::InvalidArgument(format!(
            "r_scale: {} factors for {nu} torques, each must be finite and > 0",
            opts.r_scale.len()
        )));
    }
    Ok(if opts.r_scale.is_empty() {
        DMatrix::identity(nu, nu) * opts.r
    } else {
        DMatrix::from_diagonal(&DVector::from_iterator(nu, opts.r_scale.iter().map(|x| x * opts.r)))
    })
}

/// The LQR on the realization: the continuous design and the sampled one
/// (or check) at `dt`, with the wrench cost's cross term `VᵀN` if any.
fn riccati(
    realization: &Realization,
    q_r: &DMatrix<f64>,
    r: &DMatrix<f64>,
    wrench: Option<&WrenchCost>,
    opts: &DesignOptions,
) -> Result<(Option<LqrDesign>, Option<SampledLqr>), LinearizeError> {
    let v = &realization.basis;
    Ok(match opts.dt {
        Some(dt) => {
            let s = match wrench {
                None => lqr_sampled(&realization.a_r, &realization.b_r, q_r, r, dt, opts.method)?,
                Some(w) => lqr_sampled_cross(
                    &realization.a_r,
                    &realization.b_r,
                    q_r,
                    r,
                    &(v.transpose() * &w.n),
                    dt,
                    opts.method,
                )?,
            };
            (s.continuous.clone(), Some(s))
        }
        None => (Some(lqr_continuous(&realization.a_r, &realization.b_r, q_r, r)?), None),
    })
}

/// `(max Re λ, max |λ|, min |Re λ|)` of the continuous closed loop
/// `A_r − B_rK_r`.
fn closed_loop_poles(
    realization: &Realization,
    reduced: Option<&LqrDesign>,
    k_reduced: &DMatrix<f64>,
) -> Result<(f64, f64, f64), LinearizeError> {
    let cl = match reduced {
        Some(c) => c.closed_loop_eigenvalues.clone(),
        None => eigenvalues("A_r − B_rK_r", &(&realization.a_r - &realization.b_r * k_reduced))?,
    };
    let closed_loop_max_real = cl.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    let fastest_pole = cl.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let slowest_decay = cl.iter().map(|l| l.re.abs()).fold(f64::INFINITY, f64::min);
    Ok((closed_loop_max_real, fastest_pole, slowest_decay))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::linearize::tests::double_support;

    fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        (a - b).norm() / b.norm()
    }

    #[test]
    fn design_humanoid38_double_support() {
        let (model, q0, contacts) = double_support();
        let nv = model.nv;
        let opts = DesignOptions::default();
        let t = Instant::now();
        let d = design_lqr(&model, &q0, &contacts, &opts).unwrap();
        let elapsed = t.elapsed();
        println!("design (linearize + project + realize + CARE + 1 kHz check): {elapsed:?}");
        let ff = &d.feedforward;
        let lam = d.linearization.lambda.amax();
        println!(
            "τ0 residual {:.3e}, Φ0Sᵀτ0+φ {:.3e}, |Λ|max {:.3e}, realization rank {} (steps {:?})",
            ff.residual,
            ff.acceleration,
            lam,
            d.realization.rank,
            d.realization
                .steps
                .iter()
                .map(|s| (s.rank, s.sigma_kept_min, s.sigma_dropped_max))
                .collect::<Vec<_>>()
        );
        println!(
            "cond(A) unprojected (full, nonzero) = {:.3e}, {:.3e}; projected = {:.3e}, {:.3e}; cond(A_r) = {:.3e}",
            d.cond_a_unprojected.0,
            d.cond_a_unprojected.1,
            d.cond_a_projected.0,
            d.cond_a_projected.1,
            d.cond_a_reduced
        );
        println!(
            "census unprojected {:?}\ncensus projected   {:?}\nconstraint leak ‖(I−P)Γ‖/‖Γ‖ = {:.3e}",
            d.census_unprojected, d.census_projected, d.constraint_leak
        );
        // What the projection does here (Mason 2014 §II-C; measured, and
        // docs/controller.md). A = [[0, I], [Γ, 0]] (Λ = 0 at rest), so A's
        // singular values are NV ones and Γ's. Γ has rank ≤ NV − 12 in exact
        // arithmetic (J_cΓ = 0 at an equilibrium); the numerical Γ's 18
        // near-zero singular values spread from 1.8e-6 down to 4e-14, 13 of
        // them above the roundoff floor n·u·σ_max ≈ 1.3e-11. PΓ puts 16 at
        // roundoff (≤ 3e-13: the 12 constraint directions and 4 exact
        // zero-stiffness ones); 2 stay, 4.4e-8 and 5.1e-11, physical
        // zero-stiffness directions inside null(J_c) measured through the
        // O(ε²) finite differences. So the projection cleans the rank
        // decision (the gap below Γ's smallest significant value, 10.1,
        // grows from 5.7e6 to 2.3e8) but does not make A well conditioned:
        // σ_max/σ_min over the values above roundoff goes from 8.3e12 to
        // 1.6e13, not Mason's 2e20 → ~1e3. Over the significant values
        // (> 1e-6·σ_max) the ratio is σ_max(Γ)/1 = 794 (the identity
        // block's 1 is the smallest) before and after: it matches Mason's
        // ~1e3 in size but cannot tell the two apart, so it is not asserted.
        let gap = |c: &SingularCensus, sv: &[f64]| {
            let small_max = sv
                .iter()
                .copied()
                .filter(|&s| s <= SIGNIFICANT_RTOL * c.sigma_max)
                .fold(0.0, f64::max);
            let sig_min = sv
                .iter()
                .copied()
                .filter(|&s| s > SIGNIFICANT_RTOL * c.sigma_max && s != 1.0)
                .fold(f64::INFINITY, f64::min);
            sig_min / small_max
        };
        let sv_g = singular_values(&d.linearization.gamma).unwrap();
        let sv_pg = singular_values(&(&d.projection.p * &d.linearization.gamma)).unwrap();
        let (gap_before, gap_after) = (gap(&d.census_unprojected, &sv_g), gap(&d.census_projected, &sv_pg));
        println!("gap below Γ's smallest significant singular value: {gap_before:.3e} → {gap_after:.3e}");
        assert_eq!(d.census_unprojected.significant, 2 * nv - 18);
        assert_eq!(d.census_projected.significant, 2 * nv - 18);
        assert!(d.census_unprojected.roundoff < 12, "{:?}", d.census_unprojected);
        assert!(
            d.census_projected.roundoff >= 12 && d.census_projected.small <= 2,
            "{:?}",
            d.census_projected
        );
        assert!(gap_after > 1e8 && gap_before < 1e7 && gap_after > 10.0 * gap_before);
        // Not Mason's ~1e3: a regression test of what the docs say, which
        // fails (and the docs must change) if the projection starts to fix
        // the conditioning.
        assert!(d.cond_a_unprojected.1 > 1e12 && d.cond_a_projected.1 > 1e12);
        assert!(d.constraint_leak < 1e-6);
        println!(
            "CARE residual {:.3e}, max Re λ {:.3e}, fastest pole {:.3e} rad/s, ρ(1 kHz) {:.6}, neglected {:.3e}",
            d.riccati_residual,
            d.closed_loop_max_real,
            d.fastest_pole,
            d.sampled_spectral_radius.unwrap(),
            d.realization.neglected
        );
        assert!(ff.residual < 1e-12);
        assert!(ff.acceleration < 1e-9);
        assert!(lam < 1e-9, "{lam}");
        assert_eq!(d.realization.rank, 2 * (nv - 12));
        assert!(d.riccati_residual <= 1e-9, "{}", d.riccati_residual);
        assert!(d.closed_loop_max_real < 0.0);
        assert!(d.sampled_spectral_radius.unwrap() < 1.0);
        assert_eq!(d.k.shape(), (nv - 6, 2 * nv));
        // K vanishes on the constraint-violating directions (J_c rows).
        let jc = crate::engine::constrained::constrained_dynamics(
            &model,
            &mut Data::new(&model),
            &q0,
            &vec![0.0; nv],
            &contacts,
        )
        .unwrap()
        .jc;
        let kp = d.k.columns(0, nv) * jc.transpose();
        assert!(kp.amax() < 1e-8 * d.k.amax(), "{}", kp.amax());
        // τ = τ₀ − Kx.
        let x = DVector::from_element(2 * nv, 1e-3);
        assert!((d.torque(&x).unwrap() - (&ff.tau - &d.k * &x)).norm() == 0.0);
        assert!(d.torque(&DVector::zeros(3)).is_err());
        // No wall-clock assertion: speed is a benchmark's job (the time is printed above).
    }

    #[test]
    fn design_step_size_convergence_humanoid38() {
        let (model, q0, contacts) = double_support();
        let eps = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6];
        let ks: Vec<DMatrix<f64>> = eps
            .iter()
            .map(|&e| {
                design_lqr(
                    &model,
                    &q0,
                    &contacts,
                    &DesignOptions {
                        epsilon: e,
                        ..Default::default()
                    },
                )
                .unwrap()
                .k
            })
            .collect();
        for i in 0..eps.len() - 1 {
            println!(
                "ε = {:.0e} → {:.0e}: ‖ΔK‖/‖K‖ = {:.3e}",
                eps[i],
                eps[i + 1],
                rel(&ks[i], &ks[i + 1])
            );
        }
        // The default ε and ε/10.
        assert!(rel(&ks[2], &ks[3]) <= 1e-4, "{}", rel(&ks[2], &ks[3]));
        assert!(rel(&ks[1], &ks[2]) <= 1e-4, "{}", rel(&ks[1], &ks[2]));
    }

    #[test]
    fn design_humanoid38_single_support_and_bent_pose() {
        let (model, q0, contacts) = double_support();
        let nv = model.nv;
        let single = &contacts[..1];
        let d = design_lqr(&model, &q0, single, &DesignOptions::default()).unwrap();
        println!(
            "single support: rank {}, CARE {:.2e}, fastest {:.3e}, ρ {:.6}",
            d.realization.rank,
            d.riccati_residual,
            d.fastest_pole,
            d.sampled_spectral_radius.unwrap()
        );
        assert_eq!(d.realization.rank, 2 * (nv - 6));
        assert!(d.riccati_residual <= 1e-9 && d.closed_loop_max_real < 0.0);
        // A bent pose (both soles held where the joints put them).
        let (_, l, r) = crate::control::linearize::tests::humanoid();
        let joints: Vec<f64> = (0..model.nq - 7).map(|i| 0.3 * ((i as f64) * 1.7).sin()).collect();
        let qb = crate::control::linearize::nominal_pose_on_ground(&model, &joints, l, &[r])
            .unwrap()
            .q;
        let d = design_lqr(&model, &qb, &contacts, &DesignOptions::default()).unwrap();
        println!(
            "bent double support: |τ0| {:.3e}, rank {}, CARE {:.2e}, fastest {:.3e}, ρ {:.6}, |Λ| {:.2e}",
            d.feedforward.tau.norm(),
            d.realization.rank,
            d.riccati_residual,
            d.fastest_pole,
            d.sampled_spectral_radius.unwrap(),
            d.linearization.lambda.amax()
        );
        assert_eq!(d.realization.rank, 2 * (nv - 12));
        assert!(d.feedforward.residual < 1e-12 && d.feedforward.acceleration < 1e-9);
        assert!(d.linearization.lambda.amax() < 1e-9);
        assert!(d.riccati_residual <= 1e-9 && d.closed_loop_max_real < 0.0);
    }

    fn report(what: &str, d: &WholeBodyLqr, elapsed: std::time::Duration) {
        println!(
            "{what}: {elapsed:?}; rank {}; Riccati residual {:.3e}; max Re λ {:.4e}; slowest decay {:.4e} s⁻¹; fastest pole {:.4e} rad/s; ρ(dt) {:.6}",
            d.realization.rank,
            d.riccati_residual,
            d.closed_loop_max_real,
            d.slowest_decay,
            d.fastest_pole,
            d.sampled_spectral_radius.unwrap_or(f64::NAN)
        );
        println!("  timings {:?}", d.timings);
        for c in &d.cop {
            println!(
                "  CoP frame #{}: fz {:.3} N, ({:+.5e}, {:+.5e}) m, margin {:.4e} m, inside {}",
                c.frame, c.fz, c.cop[0], c.cop[1], c.margin, c.inside
            );
        }
    }

    fn check(d: &WholeBodyLqr, nv: usize, contact_rows: usize) {
        assert!(d.feedforward.residual < 1e-12 && d.feedforward.acceleration < 1e-9);
        assert_eq!(d.realization.rank, 2 * (nv - contact_rows));
        assert!(d.riccati_residual <= 1e-9, "{}", d.riccati_residual);
        assert!(d.closed_loop_max_real < 0.0, "{}", d.closed_loop_max_real);
        assert!(d.sampled_spectral_radius.unwrap() < 1.0);
        assert_eq!(d.k.shape(), (nv - 6, 2 * nv));
    }

    #[test]
    fn design_momentum_humanoid38_double_support() {
        let (model, q0, contacts) = double_support();
        let nv = model.nv;
        let soles = crate::control::cop::tests::humanoid_soles(&model);
        let opts = DesignOptions {
            cost: StateCost::momentum_default(),
            soles,
            ..Default::default()
        };
        let t = Instant::now();
        let d = design_lqr(&model, &q0, &contacts, &opts).unwrap();
        report("humanoid38 LQR-momentum (CARE, 1 kHz check)", &d, t.elapsed());
        check(&d, nv, 12);
        assert!(d.reduced.is_some() && d.method == SampledDesign::ContinuousChecked);
        assert_eq!(d.cop.len(), 2);
        assert!(d.cop.iter().all(|c| c.inside && c.unilateral));
        // The momentum cost differs from the joint cost, and so does K.
        let dj = design_lqr(&model, &q0, &contacts, &DesignOptions::default()).unwrap();
        assert!(rel(&d.k, &dj.k) > 1e-2);
        // Discrete-time design: DARE at 1 ms on the ZOH-sampled realization.
        let opts = DesignOptions {
            method: SampledDesign::Dare,
            ..opts
        };
        let t = Instant::now();
        let dd = design_lqr(&model, &q0, &contacts, &opts).unwrap();
        report("humanoid38 LQR-momentum (DARE at 1 ms)", &dd, t.elapsed());
        check(&dd, nv, 12);
        assert!(dd.reduced.is_none() && dd.sampled.is_some());
        // The sampled design tends to the continuous one as dt → 0.
        println!("‖K_dare − K_care‖/‖K_care‖ = {:.3e}", rel(&dd.k, &d.k));
        assert!(rel(&dd.k, &d.k) < 0.1);
        // The DARE needs dt.
        let no_dt = DesignOptions { dt: None, ..opts };
        assert!(design_lqr(&model, &q0, &contacts, &no_dt).is_err());
    }

    #[test]
    fn design_talos_reduced_half_sitting() {
        use crate::control::nominal::{nominal_pose_flat, tests::talos_half_sitting, NominalOptions};
        let Some((model, joints, l, r)) = talos_half_sitting("design_talos_reduced_half_sitting") else {
            return;
        };
        let nv = model.nv;
        let contacts = vec![Contact::Flat6D { frame: l }, Contact::Flat6D { frame: r }];
        let pose = nominal_pose_flat(&model, &joints, &contacts, &NominalOptions::default()).unwrap();
        // Talos's sole: 0.2 m × 0.13 m about the sole frame (the common
        // TSID/Crocoddyl values lxp = lxn = 0.1, lyp = lyn = 0.065).
        let sole = crate::control::cop::SoleGeometry::rectangle(0.2, 0.13);
        for (what, cost) in [
            ("joint", StateCost::JOINT_DEFAULT),
            ("momentum", StateCost::momentum_default()),
        ] {
            let opts = DesignOptions {
                cost,
                soles: vec![sole.clone(), sole.clone()],
                ..Default::default()
            };
            let t = Instant::now();
            let d = design_lqr(&model, &pose.q, &contacts, &opts).unwrap();
            let elapsed = t.elapsed();
            report(&format!("talos_reduced half-sitting, {what} cost"), &d, elapsed);
            check(&d, nv, 12);
            assert!(d.cop.iter().all(|c| c.inside && c.unilateral));
            // Target ≤ 1 s per pose: reported (here and by `tauforge
            // generate`), not asserted; wall-clock tests are noise.
        }
    }

    /// The sampled closed-loop response of the realization to a push `p`
    /// (N·s) along the base's x axis, `Δθ̇(0⁺) = Φ₀ e_x p`, over 3 s:
    /// `(peak max(|τ_x|, |τ_y|) (N·m), ∫ τ_x² + τ_y² dt, ∫ f_x² + f_y² dt)`
    /// over the flat contacts, with the wrench of the linearization `lin`.
    fn impulse_wrench(
        d: &WholeBodyLqr,
        lin: &super::super::wrench::WrenchLinearization,
        contacts: &[Contact],
        p: f64,
    ) -> (f64, f64, f64) {
        let nv = d.linearization.phi0.nrows();
        let mut x = DVector::zeros(2 * nv);
        x.rows_mut(nv, nv).copy_from(&(d.linearization.phi0.column(0) * p));
        let v = &d.realization.basis;
        let s = d.sampled.as_ref().unwrap();
        let dt = s.dt;
        let mut z = v.transpose() * x;
        let cz = &lin.c * v;
        let (mut peak, mut moment, mut slide) = (0.0f64, 0.0, 0.0);
        for _ in 0..(3.0 / dt).round() as usize {
            let u = -(&d.k_reduced * &z);
            let f = &cz * &z + &lin.d * &u;
            let mut off = 0;
            for c in contacts {
                if let Contact::Flat6D { .. } = c {
                    let w = f.rows(off, 6);
                    peak = peak.max(w[3].abs()).max(w[4].abs());
                    moment += (w[3] * w[3] + w[4] * w[4]) * dt;
                    slide += (w[0] * w[0] + w[1] * w[1]) * dt;
                }
                off += c.dim();
            }
            z = &s.a_d * &z + &s.b_d * &u;
        }
        (peak, moment, slide)
    }

    #[test]
    fn design_wrench_cost_lowers_the_sole_moment() {
        let (model, q0, contacts) = double_support();
        let nv = model.nv;
        let d0 = design_lqr(&model, &q0, &contacts, &DesignOptions::default()).unwrap();
        // Zero weights are the default design, bit for bit.
        let z = DesignOptions {
            wrench: WrenchWeights {
                q_cop: 0.0,
                q_slide: 0.0,
            },
            ..Default::default()
        };
        let dz = design_lqr(&model, &q0, &contacts, &z).unwrap();
        assert!(dz.wrench.is_none());
        assert!(dz.k.iter().zip(d0.k.iter()).all(|(a, b)| a.to_bits() == b.to_bits()));
        let mut data = Data::new(&model);
        let tau0: Vec<f64> = d0.feedforward.tau.iter().copied().collect();
        let lin = linearize_wrench(
            &model,
            &mut data,
            &q0,
            &vec![0.0; nv],
            &tau0,
            &contacts,
            DEFAULT_EPSILON,
        )
        .unwrap();
        let r0 = impulse_wrench(&d0, &lin, &contacts, 10.0);
        println!(
            "q = 0: peak sole moment {:.3} N·m, ∫τ² {:.3}, ∫f_t² {:.3}",
            r0.0, r0.1, r0.2
        );
        let mut last = r0;
        for (q_cop, q_slide, method) in [
            (1e5, 0.0, SampledDesign::ContinuousChecked),
            (1e7, 0.0, SampledDesign::ContinuousChecked),
            (1e7, 0.0, SampledDesign::Dare),
            (0.0, 1e6, SampledDesign::ContinuousChecked),
        ] {
            let opts = DesignOptions {
                wrench: WrenchWeights { q_cop, q_slide },
                method,
                ..Default::default()
            };
            let d = design_lqr(&model, &q0, &contacts, &opts).unwrap();
            let r = impulse_wrench(&d, &lin, &contacts, 10.0);
            println!(
                "q_cop = {q_cop:e}, q_slide = {q_slide:e} ({method:?}): ‖ΔK‖/‖K‖ = {:.3e}, peak sole moment {:.3} N·m, ∫τ² {:.3}, ∫f_t² {:.3}, ρ(1 kHz) {:.6}, fastest pole {:.3e} rad/s, residual {:.2e}",
                rel(&d.k, &d0.k),
                r.0,
                r.1,
                r.2,
                d.sampled_spectral_radius.unwrap(),
                d.fastest_pole,
                d.riccati_residual
            );
            // Stable at 1 kHz, K still zero on the constraint directions.
            check(&d, nv, 12);
            assert!(d.wrench.is_some());
            if q_slide > 0.0 {
                assert!(r.2 < r0.2, "∫f_t²: {} ≥ {}", r.2, r0.2);
                continue;
            }
            // The weighted quantity falls with the weight.
            assert!(r.1 < r0.1, "∫τ²: {} ≥ {}", r.1, r0.1);
            if method == SampledDesign::ContinuousChecked {
                assert!(r.1 < last.1, "∫τ²: {} ≥ {}", r.1, last.1);
                last = r;
            }
            // The peak only falls for a heavy weight: the moment that the
            // velocity gain makes right after the impulse dominates it.
            if q_cop >= 1e7 {
                assert!(r.0 < 0.6 * r0.0, "peak: {} vs {}", r.0, r0.0);
            }
        }
        // Negative weights and a wrench cost without dt are errors.
        let bad = DesignOptions {
            wrench: WrenchWeights {
                q_cop: -1.0,
                q_slide: 0.0,
            },
            ..Default::default()
        };
        assert!(design_lqr(&model, &q0, &contacts, &bad).is_err());
        let bad = DesignOptions {
            wrench: WrenchWeights {
                q_cop: 1.0,
                q_slide: 0.0,
            },
            dt: None,
            ..Default::default()
        };
        assert!(design_lqr(&model, &q0, &contacts, &bad).is_err());
    }

    #[test]
    fn design_rejects_bad_input() {
        let (model, q0, contacts) = double_support();
        let bad = DesignOptions {
            r: 0.0,
            ..Default::default()
        };
        assert!(design_lqr(&model, &q0, &contacts, &bad).is_err());
        let bad = DesignOptions {
            epsilon: f64::NAN,
            ..Default::default()
        };
        assert!(design_lqr(&model, &q0, &contacts, &bad).is_err());
        // r_scale: NU factors, each > 0.
        let bad = DesignOptions {
            r_scale: vec![1.0; 3],
            ..Default::default()
        };
        assert!(design_lqr(&model, &q0, &contacts, &bad).is_err());
        let bad = DesignOptions {
            r_scale: vec![-1.0; model.nv - 6],
            ..Default::default()
        };
        assert!(design_lqr(&model, &q0, &contacts, &bad).is_err());
        assert!(design_lqr(&model, &q0[1..], &contacts, &DesignOptions::default()).is_err());
        assert!(design_lqr(&model, &q0, &[], &DesignOptions::default()).is_err());
        let bad = DesignOptions {
            cost: StateCost::Joint {
                q_pos: 1.0,
                q_vel: -1.0,
            },
            ..Default::default()
        };
        assert!(design_lqr(&model, &q0, &contacts, &bad).is_err());
        let bad = DesignOptions {
            cost: StateCost::Momentum(MomentumWeights {
                q_com: [f64::INFINITY, 0.0, 0.0],
                ..Default::default()
            }),
            ..Default::default()
        };
        assert!(design_lqr(&model, &q0, &contacts, &bad).is_err());
        let bad = DesignOptions {
            soles: vec![SoleGeometry::rectangle(0.1, 0.1)],
            ..Default::default()
        };
        assert!(design_lqr(&model, &q0, &contacts, &bad).is_err());
    }
}
