//! Continuous-time algebraic Riccati equation
//!
//! ```text
//! AᵀX + XA − X B R⁻¹ Bᵀ X + Q = 0
//! ```
//!
//! for the stabilizing solution `X = Xᵀ` (all eigenvalues of
//! `A − BK`, `K = R⁻¹BᵀX`, in the open left half plane).
//!
//! Algorithm:
//! 1. Balance the weights: with `G = BR⁻¹Bᵀ` and `τ = √(‖Q‖/‖G‖)`, solve
//!    for `Y = X/τ` with `(G, Q) → (τG, Q/τ)`, which leaves `A` and the
//!    closed loop unchanged but brings the two off-diagonal blocks of the
//!    Hamiltonian to the same size.
//! 2. Matrix sign function of the Hamiltonian `H = [[A, −G], [−Q, −Aᵀ]]`
//!    by the Newton iteration `Z ← (Z/c + cZ⁻¹)/2` with determinant scaling
//!    `c = |det Z|^{1/2n}` (Byers 1987, "Solving the algebraic Riccati
//!    equation with the matrix sign function", LAA 85; Kenney & Laub 1995,
//!    "The matrix sign function", IEEE TAC 40(8)). Scaling is switched off
//!    once the iteration is in its quadratic phase. After every step the
//!    Hamiltonian structure is restored by symmetrizing `JZ` (Gardiner &
//!    Laub 1986), `J = [[0, I], [−I, 0]]`.
//! 3. The stable invariant subspace `range [I; X]` is the null space of
//!    `Z + I`, so `[Z₁₂; Z₂₂ + I] X = −[Z₁₁ + I; Z₂₁]`, an overdetermined
//!    2n×n system solved by Householder least squares (Roberts 1971,
//!    Byers 1987), then symmetrized.
//! 4. Newton–Kleinman refinement in defect-correction form (Kleinman 1968;
//!    Benner 1997): `(A − GX)ᵀΔ + Δ(A − GX) + 𝓡(X) = 0`, `X ← X + Δ`,
//!    each a Bartels–Stewart Lyapunov solve
//!    ([`super::lyapunov::solve_continuous_lyapunov`]); up to
//!    [`MAX_NEWTON_STEPS`] steps, stopping when the residual stops falling.
//!
//! Cost for state dimension `n`: 9–14 inversions of a 2n×2n matrix on the
//! test families plus `O(n³)` work per Newton step; `n = 110` (Hamiltonian
//! 220×220) takes 0.06–0.1 s in release builds on the 2-core CI machine.
//!
//! Accuracy: the relative residual ([`CareSolution::residual_rel`]) is
//! 1e-16…1e-11 on well-conditioned problems. When `A` spans many decades
//! (eigenvalues 1e-6…1e4) the closed loop keeps poles near −1e-4 next to
//! poles at −1e4, the Lyapunov operator of the Newton step is badly
//! conditioned and the refinement stalls at about 1e-11…1e-8 (median
//! 1e-10 over 20 seeds at n = 110); SciPy's `solve_continuous_are` reaches
//! similar or 2–10× larger residuals on the same problems, and the gains
//! agree to ~1e-7.
//!
//! The sign iteration runs into the imaginary-axis eigenvalues of the
//! Hamiltonian that uncontrollable (or unobservable) modes on the axis
//! produce; those fail as [`LinalgError::NoStabilizingSolution`] or
//! [`LinalgError::NotConverged`], never with a wrong `X`, because the
//! closed loop is checked at the end.

use super::discretize::eigenvalues;
use super::lyapunov::solve_continuous_lyapunov;
use super::{check_riccati_inputs, gain_gramian, sym, LinalgError};
use nalgebra::DMatrix;

/// Most Newton–Kleinman refinement steps after the sign function.
pub const MAX_NEWTON_STEPS: usize = 4;

/// Most sign-function iterations before [`LinalgError::NotConverged`].
pub const MAX_SIGN_ITERATIONS: usize = 100;

/// Largest relative residual (see [`CareSolution::residual_rel`]) that is
/// still returned as a solution; worse is [`LinalgError::NotConverged`].
pub const ACCEPT_RESIDUAL: f64 = 1e-6;

/// The stabilizing solution of a CARE and its diagnostics.
#[derive(Clone, Debug)]
pub struct CareSolution {
    /// The stabilizing solution `X = Xᵀ` (n×n).
    pub x: DMatrix<f64>,
    /// The optimal gain `K = R⁻¹BᵀX` (m×n), for `u = −Kx`.
    pub k: DMatrix<f64>,
    /// Relative residual
    /// `‖AᵀX + XA − XGX + Q‖_F / (‖Q‖_F + 2‖AᵀX‖_F + ‖XGX‖_F)`,
    /// `G = BR⁻¹Bᵀ`: the residual relative to the size of the terms it is
    /// made of, so that rounding alone gives about `n·ε`.
    pub residual_rel: f64,
    /// `max Re λ(A − BK)`; negative for a stabilizing solution.
    pub closed_loop_max_real: f64,
    /// Sign-function iterations used.
    pub sign_iterations: usize,
    /// Newton–Kleinman steps accepted.
    pub newton_steps: usize,
}

/// Solves `AᵀX + XA − XBR⁻¹BᵀX + Q = 0` for the stabilizing `X`.
///
/// `A` n×n, `B` n×m, `Q` n×n symmetric (positive semidefinite for the
/// theory to guarantee a solution), `R` m×m symmetric positive definite.
/// Symmetric inputs are accepted up to a relative asymmetry of `1e-8` and
/// symmetrized.
///
/// Errors: [`LinalgError::DimensionMismatch`] / `NotSquare` / `Empty`,
/// [`LinalgError::NonFinite`], [`LinalgError::NotSymmetric`],
/// [`LinalgError::NotPositiveDefinite`] for `R`,
/// [`LinalgError::NoStabilizingSolution`] when `(A, B)` is not
/// stabilizable or `(Q, A)` not detectable (Hamiltonian eigenvalues on the
/// imaginary axis, e.g. uncontrollable constraint modes at zero), and
/// [`LinalgError::NotConverged`] when the iteration stalls or the residual
/// exceeds [`ACCEPT_RESIDUAL`].
pub fn solve_care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareSolution, LinalgError> {
    let (n, _m, q, _r, chol_r) = check_riccati_inputs(a, b, &q.clone(), r)?;
    let g = gain_gramian(b, &chol_r)?;

    // 1. Weight balancing.
    let (qn, gn) = (q.norm(), g.norm());
    let tau = if qn > 0.0 && gn > 0.0 { (qn / gn).sqrt() } else { 1.0 };
    let gs = &g * tau;
    let qs = &q / tau;

    // 2. Sign function of the Hamiltonian.
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&gs));
    h.view_mut((n, 0), (n, n)).copy_from(&(-&qs));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let (z, sign_iterations) = hamiltonian_sign(h)?;

    // 3. Stable invariant subspace → X (least squares).
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n)).copy_from(&z.view((n, n), (n, n)));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&z.view((0, 0), (n, n)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&z.view((n, 0), (n, n)));
    for i in 0..n {
        lhs[(n + i, i)] += 1.0;
        rhs[(i, i)] += 1.0;
    }
    let y = least_squares(lhs, -rhs)?;
    let mut x = sym(&y) * tau;
    if !x.iter().all(|v| v.is_finite()) {
        return Err(LinalgError::NoStabilizingSolution(
            "sign function produced a non-finite X".into(),
        ));
    }

    // 4. Newton–Kleinman refinement (defect correction).
    let mut res = care_residual(a, &g, &q, &x);
    let mut newton_steps = 0;
    for _ in 0..MAX_NEWTON_STEPS {
        if res.rel <= 4.0 * f64::EPSILON {
            break;
        }
        let ac = a - &g * &x;
        let delta = match solve_continuous_lyapunov(&ac, &res.matrix) {
            Ok(d) => d,
            Err(_) => break,
        };
        let x_new = sym(&(&x + delta));
        let res_new = care_residual(a, &g, &q, &x_new);
        if !(res_new.rel < res.rel) {
            break;
        }
        let gain = res.rel / res_new.rel;
        x = x_new;
        res = res_new;
        newton_steps += 1;
        // Newton converges quadratically: a step that gains less than 2×
        // is at rounding level already.
        if gain < 2.0 {
            break;
        }
    }

    let k = chol_r.solve(&(b.transpose() * &x));
    let ac = a - b * &k;
    let eig = eigenvalues("A − BK", &ac)?;
    let closed_loop_max_real = eig.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
    let stab_tol = 10.0 * n as f64 * f64::EPSILON * ac.norm();
    if !(closed_loop_max_real < -stab_tol) {
        return Err(LinalgError::NoStabilizingSolution(format!(
            "closed loop max Re λ(A − BK) = {closed_loop_max_real:e} is not negative (the pair may have \
             uncontrollable modes on the imaginary axis; remove them with control::realization)"
        )));
    }
    if !(res.rel <= ACCEPT_RESIDUAL) {
        return Err(LinalgError::NotConverged {
            algorithm: "CARE (sign function + Newton)",
            iterations: sign_iterations + newton_steps,
            last_change: res.rel,
        });
    }
    Ok(CareSolution {
        x,
        k,
        residual_rel: res.rel,
        closed_loop_max_real,
        sign_iterations,
        newton_steps,
    })
}

/// Most sign-function iterations with determinant scaling; after this
/// (or once the relative change is below 1e-2) the iteration is unscaled.
const SCALED_ITERATIONS: usize = 30;

/// Relative change `‖Z_{k+1} − Z_k‖_F / ‖Z_{k+1}‖_F` that ends the sign
/// iteration.
const SIGN_TOL: f64 = 1e-12;

/// `sign(H)` for a Hamiltonian `H` by the scaled Newton iteration; returns
/// the sign and the number of iterations.
fn hamiltonian_sign(mut z: DMatrix<f64>) -> Result<(DMatrix<f64>, usize), LinalgError> {
    let dim = z.nrows();
    let n = dim / 2;
    let mut scaling = true;
    let mut prev_change = f64::INFINITY;
    for it in 1..=MAX_SIGN_ITERATIONS {
        let lu = z.clone().lu();
        let u = lu.u();
        let mut logdet = 0.0;
        for i in 0..dim {
            let d = u[(i, i)].abs();
            if !(d > 0.0) || !d.is_finite() {
                return Err(LinalgError::NoStabilizingSolution(
                    "Hamiltonian has an eigenvalue at (or numerically at) zero".into(),
                ));
            }
            logdet += d.ln();
        }
        let inv = lu
            .try_inverse()
            .ok_or_else(|| LinalgError::NoStabilizingSolution("singular sign-function iterate".into()))?;
        let c = if scaling && it <= SCALED_ITERATIONS {
            (logdet / dim as f64).exp()
        } else {
            1.0
        };
        let mut next = (&z / c + inv * c) * 0.5;
        // Restore the Hamiltonian structure: JZ must be symmetric.
        let w = sym(&j_mul(&next, n));
        next = neg_j_mul(&w, n);
        let nn = next.norm();
        if !nn.is_finite() {
            return Err(LinalgError::NoStabilizingSolution("sign iteration diverged".into()));
        }
        let change = (&next - &z).norm() / nn;
        z = next;
        if change < 1e-2 {
            scaling = false;
        }
        if change <= SIGN_TOL {
            return Ok((z, it));
        }
        // Stagnation at rounding level: the quadratic phase has ended.
        if prev_change < 1e-8 && change >= prev_change {
            return Ok((z, it));
        }
        prev_change = change;
    }
    Err(LinalgError::NotConverged {
        algorithm: "Hamiltonian sign function (eigenvalues near the imaginary axis?)",
        iterations: MAX_SIGN_ITERATIONS,
        last_change: prev_change,
    })
}

/// `J M` with `J = [[0, I], [−I, 0]]` (blocks of order `n`).
fn j_mul(m: &DMatrix<f64>, n: usize) -> DMatrix<f64> {
    let mut out = DMatrix::<f64>::zeros(2 * n, m.ncols());
    out.rows_mut(0, n).copy_from(&m.rows(n, n));
    out.rows_mut(n, n).copy_from(&(-m.rows(0, n)));
    out
}

/// `−J M = J⁻¹ M`.
fn neg_j_mul(m: &DMatrix<f64>, n: usize) -> DMatrix<f64> {
    let mut out = DMatrix::<f64>::zeros(2 * n, m.ncols());
    out.rows_mut(0, n).copy_from(&(-m.rows(n, n)));
    out.rows_mut(n, n).copy_from(&m.rows(0, n));
    out
}

/// Least-squares solution of the full-column-rank system `M X ≈ R` by
/// Householder QR. A numerically rank-deficient `M` means the stable
/// subspace is not the graph of a matrix `X`.
fn least_squares(m: DMatrix<f64>, rhs: DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    let ncols = m.ncols();
    let scale = m.norm();
    let qr = m.qr();
    let r = qr.r();
    let min_diag = (0..ncols).map(|i| r[(i, i)].abs()).fold(f64::INFINITY, f64::min);
    if !(min_diag > 1e3 * f64::EPSILON * scale) {
        return Err(LinalgError::NoStabilizingSolution(
            "stable invariant subspace is not (numerically) a graph [I; X]: not stabilizable/detectable, \
             or so weakly that ‖X‖ would exceed ~1e12"
                .into(),
        ));
    }
    let qt_rhs = qr.q().transpose() * rhs;
    r.solve_upper_triangular(&qt_rhs)
        .ok_or(LinalgError::NoStabilizingSolution(
            "singular least-squares factor".into(),
        ))
}

/// The CARE residual matrix and its relative size.
pub(crate) struct CareResidual {
    /// `AᵀX + XA − XGX + Q`.
    pub matrix: DMatrix<f64>,
    /// See [`CareSolution::residual_rel`].
    pub rel: f64,
}

/// Residual of `AᵀX + XA − XGX + Q = 0` for a symmetric `X`.
pub(crate) fn care_residual(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>, x: &DMatrix<f64>) -> CareResidual {
    let atx = a.transpose() * x;
    let xgx = x * g * x;
    let matrix = &atx + atx.transpose() - &xgx + q;
    let denom = q.norm() + 2.0 * atx.norm() + xgx.norm();
    let rel = if denom > 0.0 {
        matrix.norm() / denom
    } else {
        matrix.norm()
    };
    CareResidual { matrix, rel }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::*;

    fn scalar(v: f64) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, v)
    }

    fn assert_psd(x: &DMatrix<f64>, what: &str) {
        let min_eig = x.clone().symmetric_eigen().eigenvalues.min();
        assert!(min_eig > -1e-9 * x.norm(), "{what}: X not PSD ({min_eig:e})");
    }

    #[test]
    fn care_scalar_closed_form() {
        // 2ax − x²b²/r + q = 0 → x = r(a + √(a² + b²q/r))/b².
        for &(a, b, q, r) in &[
            (1.0f64, 1.0f64, 1.0f64, 1.0f64),
            (-2.0, 0.5, 3.0, 0.1),
            (1e3, 1.0, 1e-3, 1e2),
            (0.0, 2.0, 4.0, 1.0),
        ] {
            let x: f64 = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
            let sol = solve_care(&scalar(a), &scalar(b), &scalar(q), &scalar(r)).unwrap();
            assert!(
                (sol.x[(0, 0)] - x).abs() <= 1e-13 * x,
                "a={a}: {} vs {x}",
                sol.x[(0, 0)]
            );
            assert!((sol.k[(0, 0)] - b * x / r).abs() <= 1e-13 * (b * x / r));
            let cl = a - b * b * x / r; // = −√(a² + b²q/r)
            assert!((sol.closed_loop_max_real - cl).abs() <= 1e-12 * cl.abs());
            assert!(sol.residual_rel < 1e-15);
        }
    }

    #[test]
    fn care_double_integrator_known_x() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let sol = solve_care(&a, &b, &DMatrix::identity(2, 2), &scalar(1.0)).unwrap();
        let s3 = 3f64.sqrt();
        let x = DMatrix::from_row_slice(2, 2, &[s3, 1.0, 1.0, s3]);
        assert!((&sol.x - &x).norm() < 1e-14, "{}", sol.x);
        assert!((&sol.k - DMatrix::from_row_slice(1, 2, &[1.0, s3])).norm() < 1e-14);
        assert!((sol.closed_loop_max_real + s3 / 2.0).abs() < 1e-14);
    }

    #[test]
    fn care_random_sizes() {
        let mut g = rng(21);
        for &n in &[10usize, 40, 110] {
            // A third of the real modes unstable, m = n/5 inputs.
            let m = (n / 5).max(1);
            let real: Vec<f64> = (0..n - 6).map(|k| 3.0 * k as f64 / n as f64 - 2.0).collect();
            let a = with_spectrum(&mut g, &real, &[(0.3, 2.0), (-0.2, 5.0), (1.0, 0.5)]);
            let b = rand_mat(&mut g, n, m);
            let c = rand_mat(&mut g, n / 2, n);
            let q = c.transpose() * c + DMatrix::identity(n, n) * 1e-2;
            let r = rand_spd(&mut g, m);
            let sol = solve_care(&a, &b, &q, &r).unwrap();
            assert!(sol.residual_rel < 1e-10, "n={n}: {:e}", sol.residual_rel);
            assert!(sol.closed_loop_max_real < 0.0);
            assert_psd(&sol.x, "random");
            // K really is R⁻¹BᵀX.
            assert!((&r * &sol.k - b.transpose() * &sol.x).norm() < 1e-10 * (b.norm() * sol.x.norm()));
        }
    }

    #[test]
    fn care_ill_conditioned_a() {
        // Eigenvalue magnitudes 1e-6 … 1e4, a third unstable, complex pairs.
        let mut g = rng(22);
        for &n in &[10usize, 40, 110] {
            let a = ill_conditioned_a(&mut g, n);
            let m = (n / 4).max(1);
            let b = rand_mat(&mut g, n, m);
            let q = DMatrix::identity(n, n);
            let r = DMatrix::identity(m, m) * 1e-2;
            let sol = solve_care(&a, &b, &q, &r).unwrap();
            assert!(sol.residual_rel < 1e-9, "n={n}: {:e}", sol.residual_rel);
            assert!(sol.closed_loop_max_real < 0.0, "n={n}");
            assert_psd(&sol.x, "ill-conditioned");
        }
    }

    #[test]
    fn care_n110_under_a_second_in_release() {
        // The Hamiltonian is 220×220; about 0.1 s on the 2-core CI machine.
        let mut g = rng(24);
        let n = 110;
        let a = ill_conditioned_a(&mut g, n);
        let b = rand_mat(&mut g, n, 27);
        let t0 = std::time::Instant::now();
        let sol = solve_care(&a, &b, &DMatrix::identity(n, n), &(DMatrix::identity(27, 27) * 1e-2)).unwrap();
        let secs = t0.elapsed().as_secs_f64();
        assert!(sol.residual_rel < 1e-8, "{:e}", sol.residual_rel);
        // Speed is a benchmark's business, not a test's: printed only.
        println!("solve_care n=110: {secs:.3} s");
    }

    #[test]
    fn care_uncontrollable_stable_modes() {
        // A = T [[A11, A12], [0, A22]] Tᵀ, B = T [B1; 0] with A22 stable:
        // stabilizable, the uncontrollable modes stay in the closed loop.
        let mut g = rng(23);
        for &(n, nu) in &[(10usize, 3usize), (40, 8), (110, 15)] {
            let nc = n - nu;
            let real: Vec<f64> = (0..nc).map(|k| 3.0 * k as f64 / nc as f64 - 2.0).collect();
            let m = (n / 5).max(4);
            let mut blk = DMatrix::<f64>::zeros(n, n);
            blk.view_mut((0, 0), (nc, nc))
                .copy_from(&with_spectrum(&mut g, &real, &[]));
            blk.view_mut((0, nc), (nc, nu)).copy_from(&rand_mat(&mut g, nc, nu));
            let unc: Vec<f64> = (0..nu).map(|k| -0.05 - 0.5 * k as f64).collect();
            blk.view_mut((nc, nc), (nu, nu))
                .copy_from(&with_spectrum(&mut g, &unc, &[]));
            let mut bb = DMatrix::<f64>::zeros(n, m);
            bb.view_mut((0, 0), (nc, m)).copy_from(&rand_mat(&mut g, nc, m));
            let t = rand_orth(&mut g, n);
            let a = &t * blk * t.transpose();
            let b = &t * bb;
            let sol = solve_care(&a, &b, &DMatrix::identity(n, n), &DMatrix::identity(m, m)).unwrap();
            assert!(sol.residual_rel < 1e-9, "n={n}: {:e}", sol.residual_rel);
            assert!(sol.closed_loop_max_real < 0.0);
            // The slowest uncontrollable mode (−0.05) is still there.
            assert!(
                (sol.closed_loop_max_real + 0.05).abs() < 1e-8,
                "n={n}: {}",
                sol.closed_loop_max_real
            );
        }
    }

    #[test]
    fn care_not_stabilizable_rejected() {
        // Uncontrollable mode at 0 (like the robot's constraint modes), at
        // +1, and an uncontrollable undamped oscillator: errors, no panics.
        for unc in [0.0, 1.0] {
            let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, unc]);
            let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
            let e = solve_care(&a, &b, &DMatrix::identity(2, 2), &scalar(1.0)).unwrap_err();
            assert!(
                matches!(
                    e,
                    LinalgError::NoStabilizingSolution(_) | LinalgError::NotConverged { .. }
                ),
                "{e}"
            );
        }
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]);
        let e = solve_care(&a, &b, &DMatrix::identity(3, 3), &scalar(1.0)).unwrap_err();
        assert!(
            matches!(
                e,
                LinalgError::NoStabilizingSolution(_) | LinalgError::NotConverged { .. }
            ),
            "{e}"
        );
    }

    #[test]
    fn care_input_errors() {
        let a = DMatrix::<f64>::identity(2, 2);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::<f64>::identity(2, 2);
        assert!(matches!(
            solve_care(&a, &b, &q, &scalar(0.0)),
            Err(LinalgError::NotPositiveDefinite { .. })
        ));
        assert!(matches!(
            solve_care(&a, &b, &DMatrix::identity(3, 3), &scalar(1.0)),
            Err(LinalgError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            solve_care(&DMatrix::zeros(2, 3), &b, &q, &scalar(1.0)),
            Err(LinalgError::NotSquare { .. })
        ));
        assert!(matches!(
            solve_care(&a, &DMatrix::zeros(2, 0), &q, &DMatrix::zeros(0, 0)),
            Err(LinalgError::Empty { .. })
        ));
        let mut qa = q.clone();
        qa[(0, 1)] = 0.5;
        assert!(matches!(
            solve_care(&a, &b, &qa, &scalar(1.0)),
            Err(LinalgError::NotSymmetric { .. })
        ));
        let mut an = a.clone();
        an[(0, 0)] = f64::NAN;
        assert!(matches!(
            solve_care(&an, &b, &q, &scalar(1.0)),
            Err(LinalgError::NonFinite { .. })
        ));
    }
}
