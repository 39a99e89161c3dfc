//! Discrete-time algebraic Riccati equation
//!
//! ```text
//! X = AᵀXA − AᵀXB (R + BᵀXB)⁻¹ BᵀXA + Q
//! ```
//!
//! for the stabilizing solution (`ρ(A − BK) < 1`, `K = (R + BᵀXB)⁻¹BᵀXA`).
//!
//! Algorithm:
//! 1. Weight balancing as in [`super::care`]: `X = τY` with
//!    `(R, Q) → (R/τ, Q/τ)`, `τ = √(‖Q‖/‖BR⁻¹Bᵀ‖)`.
//! 2. Structure-preserving doubling, SDA-1 (Chu, Fan, Lin & Wang 2004,
//!    "Structure-preserving algorithms for periodic discrete-time algebraic
//!    Riccati equations", Int. J. Control 77(8); Huang, Li & Lin 2018,
//!    "Structure-Preserving Doubling Algorithms for Nonlinear Matrix
//!    Equations", SIAM, ch. 2): with `A₀ = A`, `G₀ = BR⁻¹Bᵀ`, `H₀ = Q`,
//!    `W = I + GₖHₖ`,
//!    `Aₖ₊₁ = AₖW⁻¹Aₖ`, `Gₖ₊₁ = Gₖ + AₖW⁻¹GₖAₖᵀ`, `Hₖ₊₁ = Hₖ + AₖᵀHₖW⁻¹Aₖ`.
//!    `Hₖ → X` quadratically (error `O(ρ(A − BK)^{2^{k+1}})`). It never
//!    inverts `A`, so singular or badly conditioned `A` is fine, and
//!    `I + GH` is invertible for positive semidefinite `G`, `H`.
//! 3. Hewer's (1971) Newton refinement in defect-correction form:
//!    `A_cᵀ Δ A_c − Δ + 𝓡(X) = 0`, `X ← X + Δ`, each a Stein equation
//!    ([`super::lyapunov::solve_discrete_lyapunov`]).
//!
//! Range: tested to n = 110 with singular `A`, random unstable `A`, and
//! ZOH samplings of `A` with eigenvalues 1e-6…1e4 at `dt` = 1e-4 and 1e-5
//! (closed-loop modes at 1 − 1e-9, 33–36 doubling steps); residuals
//! ~1e-16, gains equal to SciPy's `solve_discrete_are` to 1e-14 on
//! well-conditioned problems. Limitation: without balancing, the doubling
//! loses the solution when the sampled plant has modes that grow by far
//! more than e⁵ per sample (`|λ|·dt ≫ 1`, e.g. `dt` = 1e-3 for
//! `|λ|` = 1e4, growth e¹⁰): that ends in
//! [`LinalgError::NoStabilizingSolution`] or
//! [`LinalgError::NotPositiveDefinite`] (`R + BᵀXB`), not in a wrong `X`.
//! Sample faster, or design in continuous time.

use super::discretize::spectral_radius;
use super::lyapunov::solve_discrete_lyapunov;
use super::{check_riccati_inputs, cholesky, gain_gramian, sym, LinalgError};
use nalgebra::DMatrix;

/// Most doubling steps before [`LinalgError::NotConverged`]; step `k`
/// covers a horizon of `2ᵏ` samples, so 100 is never the limit for a
/// stabilizable problem with `ρ(A − BK) < 1 − 1e-25`.
pub const MAX_DOUBLING_STEPS: usize = 100;

/// Most Hewer refinement steps.
pub const MAX_NEWTON_STEPS: usize = 3;

/// Largest relative residual that is still returned as a solution.
pub const ACCEPT_RESIDUAL: f64 = 1e-6;

/// The stabilizing solution of a DARE and its diagnostics.
#[derive(Clone, Debug)]
pub struct DareSolution {
    /// The stabilizing solution `X = Xᵀ`.
    pub x: DMatrix<f64>,
    /// `K = (R + BᵀXB)⁻¹BᵀXA`, for `u = −Kx`.
    pub k: DMatrix<f64>,
    /// `‖AᵀXA − X − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q‖_F` divided by
    /// `‖Q‖_F + ‖X‖_F + ‖AᵀXA‖_F + ‖AᵀXB(R + BᵀXB)⁻¹BᵀXA‖_F`.
    pub residual_rel: f64,
    /// `ρ(A − BK) < 1`.
    pub spectral_radius: f64,
    /// Doubling steps used.
    pub doubling_steps: usize,
    /// Hewer steps accepted.
    pub newton_steps: usize,
}

/// Solves the DARE for the stabilizing `X`. Same inputs and errors as
/// [`super::care::solve_care`]; a stabilizing solution needs `(A, B)`
/// stabilizable and no unobservable mode of `(Q, A)` on the unit circle.
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DareSolution, LinalgError> {
    let (n, _m, q, r, chol_r) = check_riccati_inputs(a, b, q, r)?;
    let g = gain_gramian(b, &chol_r)?;
    let (qn, gn) = (q.norm(), g.norm());
    let tau = if qn > 0.0 && gn > 0.0 { (qn / gn).sqrt() } else { 1.0 };

    let (h, doubling_steps) = sda(a, &g * tau, &q / tau, n)?;
    let mut x = h * tau;

    let mut res = dare_residual(a, b, &q, &r, &x)?;
    let mut newton_steps = 0;
    for _ in 0..MAX_NEWTON_STEPS {
        if res.rel <= 4.0 * f64::EPSILON {
            break;
        }
        let ac = a - b * &res.k;
        let delta = match solve_discrete_lyapunov(&ac, &res.matrix) {
            Ok(d) => d,
            Err(_) => break,
        };
        let x_new = sym(&(&x + delta));
        let res_new = match dare_residual(a, b, &q, &r, &x_new) {
            Ok(rn) => rn,
            Err(_) => break,
        };
        if !(res_new.rel < res.rel) {
            break;
        }
        let gain = res.rel / res_new.rel;
        x = x_new;
        res = res_new;
        newton_steps += 1;
        if gain < 2.0 {
            break;
        }
    }

    let ac = a - b * &res.k;
    let rho = spectral_radius(&ac)?;
    let stab_tol = 10.0 * n as f64 * f64::EPSILON * ac.norm().max(1.0);
    if !(rho < 1.0 - stab_tol) {
        return Err(LinalgError::NoStabilizingSolution(format!(
            "closed loop spectral radius ρ(A − BK) = {rho} is not below 1 (uncontrollable modes on or \
             outside the unit circle?)"
        )));
    }
    if !(res.rel <= ACCEPT_RESIDUAL) {
        return Err(LinalgError::NotConverged {
            algorithm: "DARE (SDA + Hewer)",
            iterations: doubling_steps + newton_steps,
            last_change: res.rel,
        });
    }
    Ok(DareSolution {
        x,
        k: res.k,
        residual_rel: res.rel,
        spectral_radius: rho,
        doubling_steps,
        newton_steps,
    })
}

/// SDA-1 from `(A, G, H)`; returns `H_∞` and the steps used.
fn sda(
    a: &DMatrix<f64>,
    mut g: DMatrix<f64>,
    mut h: DMatrix<f64>,
    n: usize,
) -> Result<(DMatrix<f64>, usize), LinalgError> {
    let ident = DMatrix::<f64>::identity(n, n);
    let mut ak = a.clone();
    let a_scale = 1.0 + a.norm();
    let mut prev_change = f64::INFINITY;
    for it in 1..=MAX_DOUBLING_STEPS {
        let w = &ident + &g * &h;
        let lu = w.lu();
        let w_a = lu.solve(&ak).ok_or(LinalgError::Singular { what: "I + GH in SDA" })?;
        let w_g = lu.solve(&g).ok_or(LinalgError::Singular { what: "I + GH in SDA" })?;
        let h_next = sym(&(&h + ak.transpose() * &h * &w_a));
        g = sym(&(&g + &ak * w_g * ak.transpose()));
        ak = &ak * w_a;
        let hn = h_next.norm();
        if !hn.is_finite() || !g.iter().all(|v| v.is_finite()) {
            return Err(LinalgError::NoStabilizingSolution("doubling iteration diverged".into()));
        }
        let change = if hn > 0.0 { (&h_next - &h).norm() / hn } else { 0.0 };
        h = h_next;
        // `Aₖ` decays like `ρ(A − BK)^{2ᵏ}` and carries what `Hₖ` still
        // misses, so the iteration has converged once `Aₖ` is negligible.
        // Neither a small relative change of `H` nor a merely small `Aₖ`
        // suffices: with closed-loop modes at 1 − 1e-7 (a fine sampling of
        // slow dynamics) both occur while those modes are still being
        // summed, and stopping there returns a non-stabilizing `X`. `Aₖ`
        // falls quadratically, so the strict test costs one or two steps.
        let ak_norm = ak.norm();
        if ak_norm <= f64::EPSILON * a_scale || change == 0.0 {
            return Ok((h, it));
        }
        prev_change = change;
    }
    Err(LinalgError::NotConverged {
        algorithm: "structured doubling (DARE)",
        iterations: MAX_DOUBLING_STEPS,
        last_change: prev_change,
    })
}

/// The DARE residual matrix, its relative size and the gain at `X`.
pub(crate) struct DareResidual {
    /// `AᵀXA − X − AᵀXB(R + BᵀXB)⁻¹BᵀXA + Q`.
    pub matrix: DMatrix<f64>,
    /// See [`DareSolution::residual_rel`].
    pub rel: f64,
    /// `(R + BᵀXB)⁻¹BᵀXA`.
    pub k: DMatrix<f64>,
}

/// Residual of the DARE at a symmetric `X`.
pub(crate) fn dare_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Result<DareResidual, LinalgError> {
    let xa = x * a;
    let xb = x * b;
    let s = sym(&(r + b.transpose() * &xb));
    let chol = cholesky("R + BᵀXB", &s)?;
    let btxa = b.transpose() * &xa;
    let k = chol.solve(&btxa);
    let atxa = a.transpose() * &xa;
    let corr = sym(&(btxa.transpose() * &k));
    let matrix = sym(&(&atxa - x - &corr + q));
    let denom = q.norm() + x.norm() + atxa.norm() + corr.norm();
    let rel = if denom > 0.0 {
        matrix.norm() / denom
    } else {
        matrix.norm()
    };
    Ok(DareResidual { matrix, rel, k })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::care::solve_care;
    use crate::discretize::zoh;
    use crate::testutil::*;

    fn scalar(v: f64) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, v)
    }

    #[test]
    fn dare_scalar_closed_form() {
        for &(a, b, q, r) in &[
            (0.5f64, 1.0f64, 1.0f64, 1.0f64),
            (2.0, 0.3, 1.0, 4.0),
            (-1.5, 2.0, 0.1, 0.01),
            (1.0, 1.0, 1.0, 1.0),
        ] {
            // b²x² + (r − a²r − qb²)x − qr = 0, positive root.
            let p: f64 = r - a * a * r - q * b * b;
            let x = (-p + (p * p + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b);
            let sol = solve_dare(&scalar(a), &scalar(b), &scalar(q), &scalar(r)).unwrap();
            assert!((sol.x[(0, 0)] - x).abs() < 1e-13 * x, "{} vs {x}", sol.x[(0, 0)]);
            let k = b * x * a / (r + b * b * x);
            assert!((sol.k[(0, 0)] - k).abs() < 1e-13 * k.abs().max(1.0));
            assert!((sol.spectral_radius - (a - b * k).abs()).abs() < 1e-13);
        }
    }

    #[test]
    fn dare_random_sizes() {
        let mut g = rng(41);
        for &n in &[10usize, 40, 110] {
            let m = (n / 5).max(1);
            // Eigenvalues inside and outside the unit circle.
            let real: Vec<f64> = (0..n - 4).map(|k| 1.6 * (k as f64 / n as f64) - 0.7).collect();
            let a = with_spectrum(&mut g, &real, &[(0.9, 0.6), (-0.2, 1.1)]);
            let b = rand_mat(&mut g, n, m);
            let c = rand_mat(&mut g, n / 2, n);
            let q = c.transpose() * c + DMatrix::identity(n, n) * 1e-3;
            let r = rand_spd(&mut g, m);
            let sol = solve_dare(&a, &b, &q, &r).unwrap();
            assert!(sol.residual_rel < 1e-12, "n={n} residual {:e}", sol.residual_rel);
            assert!(sol.spectral_radius < 1.0);
            let min_eig = sol.x.clone().symmetric_eigen().eigenvalues.min();
            assert!(min_eig > -1e-10 * sol.x.norm(), "X not PSD: {min_eig:e}");
        }
    }

    #[test]
    fn dare_singular_and_ill_conditioned_a() {
        for &n in &[10usize, 40, 110] {
            let mut g = rng(42 + n as u64);
            // A sampled ill-conditioned continuous system (|λ| 1e-6 … 1e4)
            // at dt = 1e-4 and 1e-5 (|λ|max·dt ≤ 1): eigenvalues of A_d
            // from e^{−1} to e^{1}, dozens within 1e-9 of the unit circle,
            // closed-loop modes at 1 − 1e-9 that need 35 doubling steps.
            // (n = 40 at 1e-5 also makes nalgebra's Schur QR cycle on
            // A − BK, exercising the retry in `real_schur`.)
            let ac = ill_conditioned_a(&mut g, n);
            let b = rand_mat(&mut g, n, (n / 4).max(1));
            let q = DMatrix::identity(n, n);
            let r = DMatrix::identity(b.ncols(), b.ncols());
            for &dt in &[1e-4, 1e-5] {
                let (ad, bd) = zoh(&ac, &b, dt).unwrap();
                let sol = solve_dare(&ad, &bd, &q, &r).unwrap();
                assert!(
                    sol.residual_rel < 1e-12,
                    "n={n} dt={dt}: residual {:e}",
                    sol.residual_rel
                );
                assert!(sol.spectral_radius < 1.0);
            }
            // A singular A (a zero column): SDA never inverts A.
            let mut a_sing = rand_mat(&mut g, n, n);
            a_sing.column_mut(0).fill(0.0);
            let sol = solve_dare(&a_sing, &b, &q, &r).unwrap();
            assert!(
                sol.residual_rel < 1e-12,
                "n={n} singular residual {:e}",
                sol.residual_rel
            );
            assert!(sol.spectral_radius < 1.0);
        }
    }

    #[test]
    fn dare_consistent_with_care_as_dt_vanishes() {
        // With Q_d = Q·dt, R_d = R·dt the sampled problem tends to the
        // continuous one: X_d → X_c, K_d → K_c with O(dt) error.
        let mut g = rng(43);
        let n = 12;
        let a = with_spectrum(
            &mut g,
            &[1.0, 0.5, -0.3, -2.0, -5.0, 0.01, -0.1, 3.0],
            &[(0.1, 2.0), (-1.0, 4.0)],
        );
        let b = rand_mat(&mut g, n, 3);
        let q = rand_spd(&mut g, n);
        let r = rand_spd(&mut g, 3);
        let c = solve_care(&a, &b, &q, &r).unwrap();
        let mut prev = f64::INFINITY;
        for &dt in &[1e-2, 1e-3, 1e-4] {
            let (ad, bd) = zoh(&a, &b, dt).unwrap();
            let d = solve_dare(&ad, &bd, &(&q * dt), &(&r * dt)).unwrap();
            let ek = (&d.k - &c.k).norm() / c.k.norm();
            let ex = (&d.x - &c.x).norm() / c.x.norm();
            assert!(ek < 20.0 * dt && ex < 20.0 * dt, "dt={dt}: K err {ek:e}, X err {ex:e}");
            assert!(ek < prev / 5.0, "no O(dt) convergence: {ek:e} after {prev:e}");
            prev = ek;
        }
    }

    #[test]
    fn dare_not_stabilizable_rejected() {
        // Mode 1.0 (on the unit circle) is uncontrollable: no stabilizing
        // solution.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.5]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let e = solve_dare(&a, &b, &q, &scalar(1.0)).unwrap_err();
        assert!(
            matches!(
                e,
                LinalgError::NoStabilizingSolution(_) | LinalgError::NotConverged { .. }
            ),
            "{e}"
        );
        // Uncontrollable unstable mode.
        let a = DMatrix::from_row_slice(2, 2, &[1.2, 0.0, 0.0, 0.5]);
        assert!(solve_dare(&a, &b, &q, &scalar(1.0)).is_err());
    }

    #[test]
    fn dare_input_errors() {
        let a = DMatrix::<f64>::identity(2, 2);
        let b = DMatrix::<f64>::zeros(2, 1);
        let q = DMatrix::<f64>::identity(2, 2);
        assert!(matches!(
            solve_dare(&a, &b, &q, &scalar(-1.0)),
            Err(LinalgError::NotPositiveDefinite { .. })
        ));
        assert!(matches!(
            solve_dare(&a, &b, &q, &DMatrix::identity(2, 2)),
            Err(LinalgError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            solve_dare(&a, &DMatrix::zeros(3, 1), &q, &scalar(1.0)),
            Err(LinalgError::DimensionMismatch { .. })
        ));
        let mut qn = q.clone();
        qn[(0, 0)] = f64::NAN;
        assert!(matches!(
            solve_dare(&a, &b, &qn, &scalar(1.0)),
            Err(LinalgError::NonFinite { .. })
        ));
    }
}
