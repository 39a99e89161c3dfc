//! Whole-body LQR design about a static pose in contact (Mason, Righetti &
//! Schaal 2014, §II): [`super::linearize`] (eqs. (8)–(14)), the minimal
//! realization ([`super::realization`], §II-C) and the LQR
//! ([`super::lqr`], eqs. (15)–(16)), giving `τ = τ₀ − Kx` with
//! `x = [Δθ; Δθ̇]`, `Δθ = q ⊖ q₀` (see [`super::linearize`] for the
//! conventions).
//!
//! This slice uses the joint-space cost `Q = diag(q_pos·I, q_vel·I)`,
//! `R = r·I`; the momentum cost of eqs. (19)–(27) is not in yet.

use super::linearize::{
    kinetic_energy_projection, linearize, static_feedforward, FeedForward, Linearization,
    LinearizeError, Projection, DEFAULT_EPSILON,
};
use super::lqr::{condition_numbers, lqr_continuous, lqr_sampled, LqrDesign, SampledDesign};
use super::realization::{controllable_subspace, RankTolerance, Realization};
use super::svd::singular_values;
use crate::engine::contact::Contact;
use crate::engine::data::Data;
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// Options of [`design_lqr`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignOptions {
    /// Weight on every `Δθ` coordinate (`Q₁₁ = q_pos·I`).
    pub q_pos: f64,
    /// Weight on every `Δθ̇` coordinate (`Q₂₂ = q_vel·I`).
    pub q_vel: f64,
    /// Weight on every torque (`R = r·I`).
    pub r: f64,
    /// Finite-difference step of [`linearize`].
    pub epsilon: f64,
    /// If set, the continuous gain is checked on the ZOH-sampled loop at
    /// this period (`ρ(A_d − B_dK) < 1`, else an error).
    pub dt: Option<f64>,
    /// Rank decisions of the staircase.
    pub rank_tol: RankTolerance,
}

impl Default for DesignOptions {
    /// `q_pos = 100`, `q_vel = 0.01`, `r = 1`, `ε = 1e-4`, `dt = 1 ms`.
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
            q_pos: 100.0,
            q_vel: 0.01,
            r: 1.0,
            epsilon: DEFAULT_EPSILON,
            dt: Some(1e-3),
            rank_tol: RankTolerance::Default,
        }
    }
}

/// A whole-body LQR design and its diagnostics.
#[derive(Clone, Debug)]
pub struct WholeBodyLqr {
    /// The nominal configuration `q₀`.
    pub q0: Vec<f64>,
    /// The feed-forward `τ₀` and its equilibrium checks.
    pub feedforward: FeedForward,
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
    /// The continuous LQR on the realization (`k` is `K_r`).
    pub reduced: LqrDesign,
    /// The state cost `Q` in full coordinates (2NV × 2NV); the realization's
    /// is `VᵀQV` with `V` = `realization.basis`.
    pub q_cost: DMatrix<f64>,
    /// The input cost `R` (NU × NU).
    pub r_cost: DMatrix<f64>,
    /// `ρ(A_d − B_dK_r)` of the sampled realization, if `dt` was given.
    pub sampled_spectral_radius: Option<f64>,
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
}

/// Where the singular values of a numerically computed `A` fall (§II-C:
/// "singular values of A that should be 0 due to the constraints are small
/// but not zero"), relative to `σ_max`: roundoff `σ ≤ n·u·σ_max`, small
/// `n·u·σ_max < σ ≤ SIGNIFICANT_RTOL·σ_max` (finite-difference noise and
/// O(ε²) truncation), significant above.
#[derive(Clone, Copy, Debug, PartialEq)]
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
    /// `σ_max / min{σ > SIGNIFICANT_RTOL·σ_max}`.
    pub cond_significant: f64,
}

/// Relative level separating finite-difference noise from physical
/// singular values in [`SingularCensus`].
pub const SIGNIFICANT_RTOL: f64 = 1e-6;

/// The [`SingularCensus`] of a square matrix.
pub fn singular_census(a: &DMatrix<f64>) -> Result<SingularCensus, LinearizeError> {
    let sv = singular_values(a)?;
    let smax = sv.first().copied().unwrap_or(0.0);
    let floor = a.nrows() as f64 * f64::EPSILON * smax;
    let sig = SIGNIFICANT_RTOL * smax;
    let roundoff = sv.iter().filter(|&&s| s <= floor).count();
    let significant = sv.iter().filter(|&&s| s > sig).count();
    let min_above = |t: f64| {
        sv.iter()
            .copied()
            .filter(|&s| s > t)
            .fold(f64::INFINITY, f64::min)
    };
    Ok(SingularCensus {
        sigma_max: smax,
        roundoff,
        small: sv.len() - roundoff - significant,
        significant,
        cond_nonzero: smax / min_above(floor),
        cond_significant: smax / min_above(sig),
    })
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
    for (what, w) in [("q_pos", opts.q_pos), ("q_vel", opts.q_vel), ("r", opts.r)] {
        if !(w > 0.0 && w.is_finite()) {
            return Err(LinearizeError::InvalidArgument(format!(
                "{what} = {w} must be positive and finite"
            )));
        }
    }
    let mut data = Data::<f64>::new(model);
    let feedforward = static_feedforward(model, &mut data, q0, contacts)?;
    let nv = model.nv;
    let v0 = vec![0.0; nv];
    let tau0: Vec<f64> = feedforward.tau.iter().copied().collect();
    let lin = linearize(model, &mut data, q0, &v0, &tau0, contacts, opts.epsilon)?;
    let proj = kinetic_energy_projection(&lin)?;
    let realization = controllable_subspace(&proj.a, &proj.b, opts.rank_tol)?;
    if realization.rank == 0 {
        return Err(LinearizeError::InvalidArgument(
            "the projected pair has no controllable part".into(),
        ));
    }
    let nu = lin.b.ncols();
    let mut qd = DVector::from_element(2 * nv, opts.q_vel);
    qd.rows_mut(0, nv).fill(opts.q_pos);
    let q = DMatrix::from_diagonal(&qd);
    let r = DMatrix::identity(nu, nu) * opts.r;
    let v = &realization.basis;
    let q_r = v.transpose() * &q * v;
    let q_r = (&q_r + q_r.transpose()) * 0.5;
    let (reduced, rho) = match opts.dt {
        Some(dt) => {
            let s = lqr_sampled(
                &realization.a_r,
                &realization.b_r,
                &q_r,
                &r,
                dt,
                SampledDesign::ContinuousChecked,
            )?;
            let c = s.continuous.ok_or_else(|| {
                LinearizeError::InvalidArgument("sampled design lost its continuous part".into())
            })?;
            (c, Some(s.spectral_radius))
        }
        None => (
            lqr_continuous(&realization.a_r, &realization.b_r, &q_r, &r)?,
            None,
        ),
    };
    let k = &reduced.k * v.transpose();
    let cond_a_unprojected = condition_numbers(&lin.a)?;
    let cond_a_projected = condition_numbers(&proj.a)?;
    let cond_a_reduced = reduced.cond_a;
    let census_unprojected = singular_census(&lin.a)?;
    let census_projected = singular_census(&proj.a)?;
    let g = &lin.gamma;
    let constraint_leak = (g - &proj.p * g).norm() / g.norm().max(f64::MIN_POSITIVE);
    Ok(WholeBodyLqr {
        q0: q0.to_vec(),
        feedforward,
        k,
        linearization: lin,
        projection: proj,
        realization,
        reduced,
        q_cost: q,
        r_cost: r,
        sampled_spectral_radius: rho,
        cond_a_unprojected,
        cond_a_projected,
        cond_a_reduced,
        census_unprojected,
        census_projected,
        constraint_leak,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::linearize::tests::double_support;
    use std::time::Instant;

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
            d.cond_a_unprojected.0, d.cond_a_unprojected.1, d.cond_a_projected.0, d.cond_a_projected.1, d.cond_a_reduced
        );
        println!("census unprojected {:?}\ncensus projected   {:?}\nconstraint leak ‖(I−P)Γ‖/‖Γ‖ = {:.3e}", d.census_unprojected, d.census_projected, d.constraint_leak);
        // The projection removes the "small but not zero" singular values
        // that are constraint noise: what stays small is the physical
        // zero-stiffness directions of Γ inside null(J_c).
        assert!(d.census_projected.small < d.census_unprojected.small);
        assert!(d.census_projected.cond_significant < 1e4);
        assert!(d.constraint_leak < 1e-6);
        println!(
            "CARE residual {:.3e}, max Re λ {:.3e}, fastest pole {:.3e} rad/s, ρ(1 kHz) {:.6}, neglected {:.3e}",
            d.reduced.residual_rel,
            d.reduced.closed_loop_max_real,
            d.reduced.fastest_pole,
            d.sampled_spectral_radius.unwrap(),
            d.realization.neglected
        );
        assert!(ff.residual < 1e-12);
        assert!(ff.acceleration < 1e-9);
        assert!(lam < 1e-9, "{lam}");
        assert_eq!(d.realization.rank, 2 * (nv - 12));
        assert!(d.reduced.residual_rel <= 1e-9, "{}", d.reduced.residual_rel);
        assert!(d.reduced.closed_loop_max_real < 0.0);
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
            d.reduced.residual_rel,
            d.reduced.fastest_pole,
            d.sampled_spectral_radius.unwrap()
        );
        assert_eq!(d.realization.rank, 2 * (nv - 6));
        assert!(d.reduced.residual_rel <= 1e-9 && d.reduced.closed_loop_max_real < 0.0);
        // A bent pose (both soles held where the joints put them).
        let (_, l, r) = crate::control::linearize::tests::humanoid();
        let joints: Vec<f64> = (0..model.nq - 7)
            .map(|i| 0.3 * ((i as f64) * 1.7).sin())
            .collect();
        let qb = crate::control::linearize::nominal_pose_on_ground(&model, &joints, l, &[r])
            .unwrap()
            .q;
        let d = design_lqr(&model, &qb, &contacts, &DesignOptions::default()).unwrap();
        println!(
            "bent double support: |τ0| {:.3e}, rank {}, CARE {:.2e}, fastest {:.3e}, ρ {:.6}, |Λ| {:.2e}",
            d.feedforward.tau.norm(),
            d.realization.rank,
            d.reduced.residual_rel,
            d.reduced.fastest_pole,
            d.sampled_spectral_radius.unwrap(),
            d.linearization.lambda.amax()
        );
        assert_eq!(d.realization.rank, 2 * (nv - 12));
        assert!(d.feedforward.residual < 1e-12 && d.feedforward.acceleration < 1e-9);
        assert!(d.linearization.lambda.amax() < 1e-9);
        assert!(d.reduced.residual_rel <= 1e-9 && d.reduced.closed_loop_max_real < 0.0);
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
        assert!(design_lqr(&model, &q0[1..], &contacts, &DesignOptions::default()).is_err());
        assert!(design_lqr(&model, &q0, &[], &DesignOptions::default()).is_err());
    }
}
