//! Lyapunov equations, the linear inner step of the Newton refinements in
//! [`super::care`] (Kleinman 1968) and [`super::dare`] (Hewer 1971).
//!
//! - Continuous, `AᵀX + XA + Q = 0`: Bartels & Stewart (1972, "Solution of
//!   the matrix equation AX + XB = C", CACM 15(9)) on the real Schur form
//!   of `A`, which is backward stable and needs only `λᵢ + λⱼ ≠ 0`. If the
//!   Schur iteration fails and `A` is Hurwitz, the matrix sign function
//!   iteration (Roberts 1971; Benner & Quintana-Ortí 1999) is used instead.
//! - Discrete (Stein), `AᵀXA − X + Q = 0` for `ρ(A) < 1`: the squared Smith
//!   iteration (Smith 1968), `X ← X + AᵀXA`, `A ← A²`, which sums the
//!   series `Σ (Aᵀ)ᵏ Q Aᵏ` in `log₂` steps.

use super::{check_finite, check_shape, check_square, real_schur, LinalgError};
use nalgebra::{DMatrix, FullPivLU};

/// Solves `AᵀX + XA + Q = 0` for `X` (Bartels–Stewart).
///
/// `Q` need not be symmetric; if it is, so is `X` up to rounding. Fails with
/// [`LinalgError::Singular`] when `A` and `−A` share an eigenvalue
/// (`λᵢ + λⱼ ≈ 0`), where the solution is not unique.
pub fn solve_continuous_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    check_finite("A", a)?;
    check_finite("Q", q)?;
    let n = check_square("A", a)?;
    check_shape("Q", q, (n, n))?;
    match real_schur("A", a) {
        Ok((u, t)) => {
            let c = -(u.transpose() * q * &u);
            let y = solve_schur_sylvester(&t, &c)?;
            Ok(&u * y * u.transpose())
        }
        Err(e) => {
            // Francis QR stalled: fall back to the sign function, valid
            // only for a Hurwitz `A` (it reports otherwise).
            lyapunov_sign(a, q).map_err(|_| e)
        }
    }
}

/// Solves `TᵀY + YT = C` for quasi-upper-triangular `T` (real Schur form),
/// block column by block column (Bartels & Stewart 1972).
///
/// For diagonal blocks `i` (rows) and `j` (columns):
/// `T_iiᵀ Y_ij + Y_ij T_jj = C_ij − Σ_{k<i} T_kiᵀ Y_kj − Σ_{k<j} Y_ik T_kj`,
/// each a Sylvester equation of order ≤ 2×2 solved through its Kronecker
/// form with full pivoting.
fn solve_schur_sylvester(t: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    let n = t.nrows();
    let blocks = schur_blocks(t);
    let scale = t.norm().max(f64::MIN_POSITIVE);
    let mut y = DMatrix::<f64>::zeros(n, n);
    for &(cj, qj) in &blocks {
        for &(ri, pi) in &blocks {
            let mut rhs = c.view((ri, cj), (pi, qj)).clone_owned();
            if ri > 0 {
                rhs -= t.view((0, ri), (ri, pi)).transpose() * y.view((0, cj), (ri, qj));
            }
            if cj > 0 {
                rhs -= y.view((ri, 0), (pi, cj)) * t.view((0, cj), (cj, qj));
            }
            let tii = t.view((ri, ri), (pi, pi));
            let tjj = t.view((cj, cj), (qj, qj));
            // (I_q ⊗ T_iiᵀ + T_jjᵀ ⊗ I_p) vec(Y) = vec(rhs), column-major vec.
            let dim = pi * qj;
            let mut kron = DMatrix::<f64>::zeros(dim, dim);
            for col in 0..qj {
                for r in 0..pi {
                    let row = col * pi + r;
                    for r2 in 0..pi {
                        kron[(row, col * pi + r2)] += tii[(r2, r)];
                    }
                    for col2 in 0..qj {
                        kron[(row, col2 * pi + r)] += tjj[(col2, col)];
                    }
                }
            }
            let lu = FullPivLU::new(kron);
            // λᵢ + λⱼ ≈ 0 relative to ‖T‖: the equation is singular.
            let min_piv = (0..dim).map(|k| lu.u()[(k, k)].abs()).fold(f64::INFINITY, f64::min);
            if !(min_piv > 1e2 * f64::EPSILON * scale) {
                return Err(LinalgError::Singular {
                    what: "Lyapunov operator (λᵢ + λⱼ ≈ 0)",
                });
            }
            let v = DMatrix::from_column_slice(dim, 1, rhs.as_slice());
            let sol = lu.solve(&v).ok_or(LinalgError::Singular {
                what: "Lyapunov operator",
            })?;
            for col in 0..qj {
                for r in 0..pi {
                    y[(ri + r, cj + col)] = sol[col * pi + r];
                }
            }
        }
    }
    Ok(y)
}

/// The diagonal blocks `(start, size)` of a quasi-upper-triangular `T`: a
/// nonzero subdiagonal entry `T[i+1, i]` opens a 2×2 block.
fn schur_blocks(t: &DMatrix<f64>) -> Vec<(usize, usize)> {
    let n = t.nrows();
    let mut blocks = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            blocks.push((i, 2));
            i += 2;
        } else {
            blocks.push((i, 1));
            i += 1;
        }
    }
    blocks
}

/// Solves `AᵀX + XA + Q = 0` for a Hurwitz `A` by the matrix sign function
/// with determinant scaling (Roberts 1971; Byers 1987):
/// `A ← (A/c + cA⁻¹)/2`, `Q ← (Q/c + c A⁻ᵀQA⁻¹)/2`, so that `A → −I` and
/// `X = Q_∞/2`.
pub(crate) fn lyapunov_sign(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    let n = a.nrows();
    let mut ak = a.clone();
    let mut qk = q.clone();
    let mut scaling = true;
    for _ in 0..100 {
        let lu = ak.clone().lu();
        let logdet: f64 = (0..n).map(|i| lu.u()[(i, i)].abs().ln()).sum();
        let inv = lu.try_inverse().ok_or(LinalgError::Singular {
            what: "Lyapunov sign iterate",
        })?;
        let c = if scaling { (logdet / n as f64).exp() } else { 1.0 };
        if !c.is_finite() || c == 0.0 {
            return Err(LinalgError::Singular {
                what: "Lyapunov sign iterate",
            });
        }
        let next = (&ak / c + &inv * c) * 0.5;
        qk = (&qk / c + inv.transpose() * &qk * &inv * c) * 0.5;
        let change = (&next - &ak).norm() / next.norm();
        ak = next;
        if change < 1e-2 {
            scaling = false;
        }
        if change < 1e-13 {
            // sign(A) must be −I for a Hurwitz A.
            let dev = (&ak + DMatrix::<f64>::identity(n, n)).norm();
            if dev > 1e-6 * (n as f64).sqrt() {
                return Err(LinalgError::InvalidArgument("A is not Hurwitz".into()));
            }
            return Ok(qk * 0.5);
        }
    }
    Err(LinalgError::NotConverged {
        algorithm: "Lyapunov sign iteration",
        iterations: 100,
        last_change: f64::NAN,
    })
}

/// Solves the Stein equation `AᵀXA − X + Q = 0` for a Schur-stable `A`
/// (`ρ(A) < 1`) by the squared Smith iteration.
///
/// Fails with [`LinalgError::NotConverged`] if `ρ(A) ≥ 1` (the series
/// diverges) or the tail does not fall below rounding in 80 squarings
/// (which covers `ρ(A)` up to `1 − 1e-20`).
pub fn solve_discrete_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    check_finite("A", a)?;
    check_finite("Q", q)?;
    let n = check_square("A", a)?;
    check_shape("Q", q, (n, n))?;
    let mut x = q.clone();
    let mut ak = a.clone();
    let mut last = f64::INFINITY;
    for _ in 0..80 {
        let term = ak.transpose() * &x * &ak;
        x += &term;
        let xn = x.norm();
        let change = if xn > 0.0 { term.norm() / xn } else { 0.0 };
        if !change.is_finite() || !xn.is_finite() {
            break;
        }
        last = change;
        if change <= f64::EPSILON {
            return Ok(x);
        }
        ak = &ak * &ak;
        if ak.norm() == 0.0 {
            return Ok(x);
        }
    }
    Err(LinalgError::NotConverged {
        algorithm: "squared Smith (Stein equation)",
        iterations: 80,
        last_change: last,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::*;

    fn ct_residual(a: &DMatrix<f64>, q: &DMatrix<f64>, x: &DMatrix<f64>) -> f64 {
        let r = a.transpose() * x + x * a + q;
        r.norm() / (2.0 * (a.transpose() * x).norm() + q.norm())
    }

    #[test]
    fn lyapunov_scalar_closed_form() {
        // a x + x a + q = 0 → x = −q / (2a).
        let a = DMatrix::from_element(1, 1, -3.0);
        let q = DMatrix::from_element(1, 1, 2.0);
        let x = solve_continuous_lyapunov(&a, &q).unwrap();
        assert!((x[(0, 0)] - 1.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn lyapunov_oscillator_closed_form() {
        // Damped oscillator A = [[0, 1], [−w², −2ζw]], Q = I: the known
        // solution of AᵀX + XA + I = 0.
        let (w, z) = (2.0, 0.3);
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]);
        let x = solve_continuous_lyapunov(&a, &DMatrix::identity(2, 2)).unwrap();
        let x12 = 1.0 / (2.0 * w * w);
        let x22 = (1.0 + 2.0 * x12) / (4.0 * z * w);
        let x11 = 2.0 * z * w * x12 + w * w * x22;
        let expect = DMatrix::from_row_slice(2, 2, &[x11, x12, x12, x22]);
        assert!((&x - &expect).norm() < 1e-14 * expect.norm(), "{x} vs {expect}");
    }

    #[test]
    fn lyapunov_random_sizes_residual() {
        let mut g = rng(11);
        for &n in &[10usize, 40, 110] {
            // Stable with complex pairs, and a non-stable nonsingular case.
            let npairs = n / 5;
            let real: Vec<f64> = (0..n - 2 * npairs).map(|k| -0.1 - k as f64).collect();
            let pairs: Vec<(f64, f64)> = (0..npairs).map(|k| (-0.5 - k as f64 * 0.1, 1.0 + k as f64)).collect();
            let a = with_spectrum(&mut g, &real, &pairs);
            let q = rand_spd(&mut g, n);
            let x = solve_continuous_lyapunov(&a, &q).unwrap();
            let res = ct_residual(&a, &q, &x);
            assert!(res < 1e-12, "n={n} residual {res:e}");
            assert!((&x - x.transpose()).norm() < 1e-10 * x.norm());

            let mixed: Vec<f64> = (0..n)
                .map(|k| if k % 2 == 0 { 1.0 + k as f64 } else { -0.5 - k as f64 })
                .collect();
            let a = with_spectrum(&mut g, &mixed, &[]);
            let x = solve_continuous_lyapunov(&a, &q).unwrap();
            let res = ct_residual(&a, &q, &x);
            assert!(res < 1e-12, "n={n} mixed residual {res:e}");
        }
    }

    #[test]
    fn lyapunov_sign_agrees_with_bartels_stewart() {
        let mut g = rng(12);
        let a = with_spectrum(&mut g, &[-1.0, -2.0, -10.0, -0.01], &[(-0.3, 4.0), (-1.0, 0.5)]);
        let q = rand_spd(&mut g, 8);
        let x1 = solve_continuous_lyapunov(&a, &q).unwrap();
        let x2 = lyapunov_sign(&a, &q).unwrap();
        assert!(
            (&x1 - &x2).norm() < 1e-10 * x1.norm(),
            "{:e}",
            (&x1 - &x2).norm() / x1.norm()
        );
        // Not Hurwitz: the sign route refuses.
        let unstable = with_spectrum(&mut g, &[1.0, -2.0], &[]);
        assert!(lyapunov_sign(&unstable, &DMatrix::identity(2, 2)).is_err());
    }

    #[test]
    fn lyapunov_singular_operator_detected() {
        // Eigenvalues 1 and −1: λ₁ + λ₂ = 0.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 3.0, 0.0, -1.0]);
        let e = solve_continuous_lyapunov(&a, &DMatrix::identity(2, 2)).unwrap_err();
        assert!(matches!(e, LinalgError::Singular { .. }), "{e}");
    }

    #[test]
    fn lyapunov_input_errors() {
        let a = DMatrix::<f64>::zeros(2, 3);
        assert!(matches!(
            solve_continuous_lyapunov(&a, &DMatrix::identity(2, 2)),
            Err(LinalgError::NotSquare { .. })
        ));
        let a = DMatrix::from_element(2, 2, -1.0);
        assert!(matches!(
            solve_continuous_lyapunov(&a, &DMatrix::identity(3, 3)),
            Err(LinalgError::DimensionMismatch { .. })
        ));
        let mut q = DMatrix::identity(2, 2);
        q[(0, 1)] = f64::NAN;
        assert!(matches!(
            solve_discrete_lyapunov(&a, &q),
            Err(LinalgError::NonFinite { .. })
        ));
    }

    #[test]
    fn lyapunov_discrete_smith() {
        // Scalar: a² x − x + q = 0 → x = q / (1 − a²).
        let a = DMatrix::from_element(1, 1, 0.9);
        let x = solve_discrete_lyapunov(&a, &DMatrix::from_element(1, 1, 1.0)).unwrap();
        assert!((x[(0, 0)] - 1.0 / (1.0 - 0.81)).abs() < 1e-12);
        let mut g = rng(13);
        for &n in &[10usize, 40, 110] {
            let real: Vec<f64> = (0..n - 4).map(|k| 0.99 * (k as f64 / n as f64 * 2.0 - 1.0)).collect();
            let a = with_spectrum(&mut g, &real, &[(0.5, 0.5), (-0.1, 0.9)]);
            let q = rand_spd(&mut g, n);
            let x = solve_discrete_lyapunov(&a, &q).unwrap();
            let r = a.transpose() * &x * &a - &x + &q;
            let rel = r.norm() / (x.norm() + q.norm());
            assert!(rel < 1e-12, "n={n} {rel:e}");
        }
        // ρ(A) > 1 diverges and is reported.
        let a = DMatrix::from_element(1, 1, 1.5);
        assert!(solve_discrete_lyapunov(&a, &DMatrix::from_element(1, 1, 1.0)).is_err());
    }
}
