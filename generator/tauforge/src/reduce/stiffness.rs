//! The reduced stiffness `Ĝ` and damping `Ĉ` (Yamane 2012 §III-C; lecture 6,
//! slide "Computing Ĝ and Ĉ"): inverse dynamics at many static poses
//! `θ₀ ⊞ Δθᵢ` give torques `τᵢ = τ₀ + δτᵢ`, and with `qᵢ = ŪᵀΔθᵢ`,
//! `uᵢ = ŪᵀSᵀδτᵢ` the static reduced model `Ĝqᵢ = uᵢ` is fitted by least
//! squares.
//!
//! **Statically consistent poses with the contacts held.** A sample starts
//! from `q⁽⁰⁾ = q₀ ⊞ Δθ⁽⁰⁾` (`⊞` the runtime chart's inverse
//! `integrate_chart`) with `Δθ⁽⁰⁾` in `null(J_c(θ₀))`: either in the span
//! of `Ū` ([`PoseSampling::Modal`]) or in the whole constraint-consistent
//! space `range(Φ₀)` ([`PoseSampling::ConstraintNullSpace`], where the
//! unmodelled modes act as noise on the fit). Such a step keeps the
//! contacts only to first order, so the pose is then projected back onto
//! the constraint manifold by Gauss–Newton on the contact error — for a
//! 6-D contact `[Rᵀ(p − p₀); log(R₀ᵀR)]` (the frame back at its nominal
//! placement `(R₀, p₀)`), for a 3-D one `p − p₀` — with the minimum-norm
//! step `δ = −J_cᵀ(J_cJ_cᵀ)⁻¹e` (LOCAL / world-aligned rows as in
//! [`crate::engine::contact`]), to `max|e| ≤ contact_tol`. The torques are
//! [`static_feedforward`] at the projected pose: the minimum-norm `τᵢ` with
//! `Sᵀτᵢ + J_cᵀfᵢ = g(θᵢ)`. Which internal force `fᵢ` is chosen does not
//! matter to first order: `ŪᵀJ_c(θ₀)ᵀ = 0`. `Δθᵢ = qᵢ ⊖ q₀` is measured
//! after the projection.
//!
//! Samples come in antithetic pairs `±Δθ⁽⁰⁾`, which cancels the even
//! (second-order) terms of the fit, so the fitted `Ĝ` is the tangent
//! stiffness to `O(α²)` for amplitude `α`.
//!
//! **Consistency with the linearization.** Statically,
//! `Φ₀Sᵀδτᵢ + ΓΔθᵢ = 0` (eq. (9), `θ̈ = 0`); multiplying by `M̂Ūᵀ` and using
//! `ŪᵀΦ₀ = Σ̂Ūᵀ` gives `uᵢ = −M̂ŪᵀΓΔθᵢ`, so for `Δθᵢ ∈ span(Ū)` the fit
//! reproduces the Galerkin projection `Ĝ = −M̂ŪᵀΓŪ`
//! ([`projected_stiffness`]; tested).
//!
//! **Ĉ.** The same projection of the velocity term gives
//! `Ĉ = −M̂ŪᵀΛŪ` ([`projected_damping`]). `Λ = ∂φ/∂θ̇` consists of
//! velocity-quadratic terms differentiated (eq. (11)), so it vanishes at a
//! static pose `θ̇₀ = 0` and `Ĉ` is zero up to finite-difference rounding.
//! It is kept (not forced to zero) so that a non-static linearization
//! would carry through.

use super::reduction::Reduction;
use super::{check_len, ReduceError};
use crate::control::linearize::static_feedforward;
use crate::engine::configuration::{integrate, log_so3};
use crate::engine::contact::{contact_jacobian, Contact};
use crate::engine::data::Data;
use crate::engine::kinematics::{forward_kinematics, frame_placement};
use crate::engine::spatial::{mul_mtm, mul_mtv, sub3, Se3};
use crate::model::Model;
use crate::rng::SplitMix64;
use nalgebra::{DMatrix, DVector};
use tauforge_linalg::svd::singular_values;

/// Where the sample poses' displacements `Δθ⁽⁰⁾` are drawn from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PoseSampling {
    /// `Δθ⁽⁰⁾ = Ūs`, `s` uniform in `[−α, α]ᵏ`.
    #[default]
    Modal,
    /// `Δθ⁽⁰⁾ = U_l s`, `s` uniform in `[−α, α]ˡ` over all `l` non-zero
    /// directions of `Φ₀` (every constraint-consistent direction).
    ConstraintNullSpace,
}

/// Options of [`fit_stiffness`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StiffnessOptions {
    /// Number of static poses (rounded up to an even number: antithetic
    /// pairs); at least `k`. Default 64.
    pub poses: usize,
    /// Amplitude `α` of each coordinate of `s` (rad-like). Default `1e-3`.
    pub amplitude: f64,
    /// Where the displacements come from. Default [`PoseSampling::Modal`].
    pub sampling: PoseSampling,
    /// State of the deterministic generator ([`SplitMix64::from_state`]), uniform
    /// draws in `[−1, 1)`. Default 1.
    pub seed: u64,
    /// [`StiffnessFit::settled_after`] is the first pose count from which
    /// every fit is within this relative distance of the final one.
    /// Default `1e-2`.
    pub settle_rtol: f64,
    /// Contact error (m, rad; max norm) of the projection. Default `1e-12`.
    pub contact_tol: f64,
    /// Gauss–Newton iterations of the projection. Default 20.
    pub max_iterations: usize,
}

impl Default for StiffnessOptions {
    fn default() -> Self {
        StiffnessOptions {
            poses: 64,
            amplitude: 1e-3,
            sampling: PoseSampling::Modal,
            seed: 1,
            settle_rtol: 1e-2,
            contact_tol: 1e-12,
            max_iterations: 20,
        }
    }
}

/// Result of [`fit_stiffness`].
#[derive(Clone, Debug)]
pub struct StiffnessFit {
    /// The fitted `Ĝ` (k × k).
    pub g_hat: DMatrix<f64>,
    /// `Ĉ = −M̂ŪᵀΛŪ` (k × k), zero at a static pose up to rounding.
    pub c_hat: DMatrix<f64>,
    /// `‖QĜᵀ − U‖_F / ‖U‖_F` over all samples (rows `qᵢᵀ`, `uᵢᵀ`).
    pub residual_rel: f64,
    /// Poses used.
    pub poses: usize,
    /// `(n, ‖Ĝ_n − Ĝ‖_F/‖Ĝ‖_F, residual_n)` for the fit on the first `n`
    /// poses, `n = 2, 4, …` once the samples span `ℝᵏ`.
    pub history: Vec<(usize, f64, f64)>,
    /// The first `n` from which every `Ĝ_n` is within
    /// [`StiffnessOptions::settle_rtol`] of the final `Ĝ`.
    pub settled_after: Option<usize>,
    /// `‖Ĝ − Ĝᵀ‖_F / ‖Ĝ‖_F` (a conservative stiffness is symmetric in
    /// an energy-consistent chart; reported, not enforced).
    pub asymmetry: f64,
    /// Largest contact error left after projection.
    pub contact_residual_max: f64,
    /// Largest number of projection iterations.
    pub projection_iterations_max: usize,
    /// Largest relative static residual of [`static_feedforward`].
    pub static_residual_max: f64,
    /// The samples `qᵢ` (n × k rows).
    pub q_samples: DMatrix<f64>,
    /// The samples `uᵢ` (n × k rows).
    pub u_samples: DMatrix<f64>,
}

/// The Galerkin stiffness `−M̂ŪᵀΓŪ` (k × k) of the linearization's `Γ`.
pub fn projected_stiffness(red: &Reduction, gamma: &DMatrix<f64>) -> Result<DMatrix<f64>, ReduceError> {
    project(red, gamma, "Γ")
}

/// `Ĉ = −M̂ŪᵀΛŪ` (k × k) of the linearization's `Λ`.
pub fn projected_damping(red: &Reduction, lambda: &DMatrix<f64>) -> Result<DMatrix<f64>, ReduceError> {
    project(red, lambda, "Λ")
}

fn project(red: &Reduction, m: &DMatrix<f64>, what: &'static str) -> Result<DMatrix<f64>, ReduceError> {
    if m.shape() != (red.nv, red.nv) {
        return Err(ReduceError::Length {
            what,
            expected: red.nv,
            got: m.nrows(),
        });
    }
    super::check_finite(what, m.as_slice())?;
    Ok(-(&red.m_hat * red.u_bar.transpose() * m * &red.u_bar))
}

/// Contact error of `q` against the nominal placements `targets`.
fn contact_error(
    model: &Model,
    data: &mut Data<f64>,
    q: &[f64],
    contacts: &[Contact],
    targets: &[Se3<f64>],
) -> DVector<f64> {
    forward_kinematics(model, data, q);
    let mut e = Vec::new();
    for (c, t) in contacts.iter().zip(targets) {
        let m = frame_placement(model, data, c.frame());
        let dp = sub3(&m.trans, &t.trans);
        match c {
            Contact::Flat6D { .. } => {
                e.extend_from_slice(&mul_mtv(&m.rot, &dp));
                e.extend_from_slice(&log_so3(&mul_mtm(&t.rot, &m.rot)));
            }
            Contact::Point3D { .. } => e.extend_from_slice(&dp),
        }
    }
    DVector::from_vec(e)
}

/// Gauss–Newton projection of `q` onto the constraint manifold (see the
/// module doc). Returns the projected pose, the error left and the
/// iterations.
pub fn hold_contacts(
    model: &Model,
    data: &mut Data<f64>,
    q: Vec<f64>,
    contacts: &[Contact],
    targets: &[Se3<f64>],
    opts: &StiffnessOptions,
) -> (Vec<f64>, f64, usize) {
    let nv = model.nv;
    let zero = vec![0.0; nv];
    let mut q = q;
    let mut jflat = Vec::new();
    let mut drift = Vec::new();
    for it in 0..=opts.max_iterations {
        let e = contact_error(model, data, &q, contacts, targets);
        let err = e.amax();
        if !(err > opts.contact_tol) || it == opts.max_iterations {
            return (q, err, it);
        }
        contact_jacobian(model, data, &q, &zero, contacts, &mut jflat, &mut drift);
        let j = DMatrix::from_row_slice(e.len(), nv, &jflat);
        let mut jjt = &j * j.transpose();
        let damp = 1e-14 * jjt.diagonal().amax().max(f64::MIN_POSITIVE);
        for i in 0..jjt.nrows() {
            jjt[(i, i)] += damp;
        }
        let Some(ch) = jjt.cholesky() else {
            return (q, err, it);
        };
        let step = -(j.transpose() * ch.solve(&e));
        q = integrate(model, &q, step.as_slice());
    }
    let err = contact_error(model, data, &q, contacts, targets).amax();
    (q, err, opts.max_iterations)
}

/// Least squares `Ĝ` with `QĜᵀ ≈ U` (normal equations; `Q` is
/// well-conditioned by construction). Returns `(Ĝ, residual_rel)`, or `None`
/// if `Q` does not have rank `k`.
fn lstsq(q: &DMatrix<f64>, u: &DMatrix<f64>) -> Result<Option<(DMatrix<f64>, f64)>, ReduceError> {
    let k = q.ncols();
    let sv = singular_values(q)?;
    let smax = sv.first().copied().unwrap_or(0.0);
    let rank = sv
        .iter()
        .filter(|&&s| s > 1e-10 * smax * q.nrows().max(k) as f64)
        .count();
    if rank < k {
        return Ok(None);
    }
    let qtq = q.transpose() * q;
    let Some(ch) = qtq.cholesky() else {
        return Ok(None);
    };
    let gt = ch.solve(&(q.transpose() * u));
    let res = (q * &gt - u).norm() / u.norm().max(f64::MIN_POSITIVE);
    Ok(Some((gt.transpose(), res)))
}

/// Fits `Ĝ` (see the module doc) for the reduction `red` about its `q₀`
/// with the `contacts` held and nominal torques `tau0` (dim NU, the
/// [`static_feedforward`] at `q₀`); `lambda` is the linearization's `Λ`
/// (NV × NV) for `Ĉ`.
pub fn fit_stiffness(
    model: &Model,
    red: &Reduction,
    contacts: &[Contact],
    tau0: &[f64],
    lambda: &DMatrix<f64>,
    opts: &StiffnessOptions,
) -> Result<StiffnessFit, ReduceError> {
    check_len("τ0", tau0, red.nu)?;
    if !(opts.amplitude > 0.0 && opts.amplitude < 0.1) {
        return Err(ReduceError::InvalidArgument(format!(
            "amplitude {} must be in (0, 0.1)",
            opts.amplitude
        )));
    }
    if !(opts.settle_rtol > 0.0 && opts.contact_tol > 0.0) {
        return Err(ReduceError::InvalidArgument(
            "settle_rtol and contact_tol must be positive".into(),
        ));
    }
    let k = red.k;
    let pairs = opts.poses.max(k).div_ceil(2);
    let n = 2 * pairs;
    let c_hat = projected_damping(red, lambda)?;
    let mut data = Data::<f64>::new(model);
    forward_kinematics(model, &mut data, &red.q0);
    let targets: Vec<Se3<f64>> = contacts
        .iter()
        .map(|c| {
            if c.frame() >= model.frames.len() {
                Err(ReduceError::InvalidArgument(format!(
                    "contact frame {} out of range",
                    c.frame()
                )))
            } else {
                Ok(frame_placement(model, &data, c.frame()))
            }
        })
        .collect::<Result<_, _>>()?;
    let basis = match opts.sampling {
        PoseSampling::Modal => red.u_bar.clone(),
        PoseSampling::ConstraintNullSpace => red.modes.clone(),
    };
    let t0 = DVector::from_column_slice(tau0);
    let mut rng = SplitMix64::from_state(opts.seed);
    let mut qs = DMatrix::zeros(n, k);
    let mut us = DMatrix::zeros(n, k);
    let (mut contact_max, mut it_max, mut static_max) = (0.0f64, 0usize, 0.0f64);
    let mut start = vec![0.0; model.nq];
    for p in 0..pairs {
        let s = DVector::from_fn(basis.ncols(), |_, _| opts.amplitude * rng.uniform(-1.0, 1.0));
        let d = &basis * s;
        for (j, sign) in [1.0, -1.0].into_iter().enumerate() {
            let i = 2 * p + j;
            let dq = &d * sign;
            tauforge_runtime::control::integrate_chart(&red.layout, &red.q0, dq.as_slice(), &mut start)
                .map_err(|e| ReduceError::InvalidArgument(format!("q0 ⊞ Δθ: {e}")))?;
            let (qi, err, its) = hold_contacts(model, &mut data, start.clone(), contacts, &targets, opts);
            if !(err <= opts.contact_tol) {
                return Err(ReduceError::ContactProjection {
                    pose: i,
                    residual: err,
                    iterations: its,
                });
            }
            contact_max = contact_max.max(err);
            it_max = it_max.max(its);
            let ff = static_feedforward(model, &mut data, &qi, contacts)?;
            static_max = static_max.max(ff.residual);
            let dth = red.delta(&qi)?;
            let qr = red.u_bar.tr_mul(&dth);
            let ur = &red.input_map * (&ff.tau - &t0);
            qs.set_row(i, &qr.transpose());
            us.set_row(i, &ur.transpose());
        }
    }
    let Some((g_hat, residual_rel)) = lstsq(&qs, &us)? else {
        return Err(ReduceError::Underdetermined {
            poses: n,
            k,
            rank: singular_values(&qs)?.iter().filter(|&&s| s > 0.0).count(),
        });
    };
    let gn = g_hat.norm().max(f64::MIN_POSITIVE);
    let mut history = Vec::new();
    for m in (2..=n).step_by(2) {
        let qm = qs.rows(0, m).clone_owned();
        let um = us.rows(0, m).clone_owned();
        if let Some((gm, rm)) = lstsq(&qm, &um)? {
            history.push((m, (&gm - &g_hat).norm() / gn, rm));
        }
    }
    let mut settled_after = None;
    for &(m, d, _) in history.iter().rev() {
        if d < opts.settle_rtol {
            settled_after = Some(m);
        } else {
            break;
        }
    }
    let asymmetry = (&g_hat - g_hat.transpose()).norm() / gn;
    Ok(StiffnessFit {
        g_hat,
        c_hat,
        residual_rel,
        poses: n,
        history,
        settled_after,
        asymmetry,
        contact_residual_max: contact_max,
        projection_iterations_max: it_max,
        static_residual_max: static_max,
        q_samples: qs,
        u_samples: us,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reduce::reduction::reduce;
    use crate::reduce::reduction::tests::setup;

    fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        (a - b).norm() / b.norm()
    }

    #[test]
    fn stiffness_fit_matches_projection_humanoid38() {
        let (model, q0, contacts, tau0, lin) = setup();
        for k in [2, 5] {
            let red = reduce(&model, &q0, &lin, k).unwrap();
            let galerkin = projected_stiffness(&red, &lin.gamma).unwrap();
            for sampling in [PoseSampling::Modal, PoseSampling::ConstraintNullSpace] {
                let opts = StiffnessOptions {
                    sampling,
                    poses: if sampling == PoseSampling::Modal { 32 } else { 256 },
                    ..Default::default()
                };
                let fit = fit_stiffness(&model, &red, &contacts, &tau0, &lin.lambda, &opts).unwrap();
                let d = rel(&fit.g_hat, &galerkin);
                println!(
                    "k = {k}, {sampling:?}: {} poses, residual {:.3e}, settled after {:?} (rtol {:.0e}), \
                     |Ĝ − (−M̂ŪᵀΓŪ)|/|Ĝ| = {d:.3e}, asym {:.3e}, contact err {:.1e} ({} it), \
                     static res {:.1e}, |Ĉ|max {:.1e}",
                    fit.poses,
                    fit.residual_rel,
                    fit.settled_after,
                    opts.settle_rtol,
                    fit.asymmetry,
                    fit.contact_residual_max,
                    fit.projection_iterations_max,
                    fit.static_residual_max,
                    fit.c_hat.amax()
                );
                println!("  Ĝ = {:.4}", fit.g_hat);
                let h: Vec<String> = fit
                    .history
                    .iter()
                    .filter(|(m, _, _)| m.is_power_of_two() || *m == fit.poses)
                    .map(|(m, dd, r)| format!("n={m}: Δ={dd:.2e} res={r:.2e}"))
                    .collect();
                println!("  settling: {}", h.join("; "));
                assert!(fit.contact_residual_max <= 1e-12);
                assert!(fit.static_residual_max < 1e-10);
                assert!(fit.settled_after.is_some());
                match sampling {
                    PoseSampling::Modal => {
                        // Samples in span(Ū): the fit is the tangent
                        // stiffness; what is left per sample is the
                        // even (second-order) part, O(α) relative.
                        assert!(fit.residual_rel < 10.0 * opts.amplitude, "{}", fit.residual_rel);
                        assert!(d < 1e-4, "fit vs Galerkin {d:e}");
                    }
                    PoseSampling::ConstraintNullSpace => {
                        // Unmodelled modes are noise: a worse but finite fit.
                        assert!(fit.residual_rel < 1.0, "{}", fit.residual_rel);
                    }
                }
                // Ĉ from Λ vanishes at a static pose.
                assert!(fit.c_hat.amax() < 1e-6 * fit.g_hat.amax().max(1.0));
            }
        }
        // Bad input.
        let red = reduce(&model, &q0, &lin, 2).unwrap();
        let o = StiffnessOptions {
            amplitude: -1.0,
            ..Default::default()
        };
        assert!(fit_stiffness(&model, &red, &contacts, &tau0, &lin.lambda, &o).is_err());
        assert!(fit_stiffness(
            &model,
            &red,
            &contacts,
            &tau0[1..],
            &lin.lambda,
            &StiffnessOptions::default()
        )
        .is_err());
        assert!(projected_stiffness(&red, &DMatrix::zeros(3, 3)).is_err());
    }
}
