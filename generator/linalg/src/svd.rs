//! Singular values and left singular vectors by one-sided Jacobi
//! (Hestenes 1958; Demmel & Veselić 1992, "Jacobi's method is more accurate
//! than QR", SIAM J. Matrix Anal. Appl. 13(4)).
//!
//! The rank decisions of [`super::realization`] and the condition numbers
//! of [`super::lqr`] rest on singular values, so they must be right even for
//! rank-deficient blocks. nalgebra 0.33's bidiagonal SVD is not: when
//! singular vectors are requested it can return wrong singular values and a
//! factorization that does not reproduce its input (nalgebra issue #1172;
//! e.g. a rank-one 4×2 block, padded to 4×4, came back with
//! `‖UΣVᵀ − M‖ = 1.4e-3·‖M‖`), which silently broke the staircase. Jacobi
//! is simple, builds `U` as a product of plane rotations (orthogonal to
//! rounding by construction) and is at least as accurate.
//!
//! For `M` (r×c) the rotations act on the columns of `N = Mᵀ`:
//! `N ← N·J(i, j, θ)` with `θ` chosen to make columns `i`, `j` orthogonal,
//! sweeping all pairs until every pair is orthogonal to working precision.
//! Then `MᵀU = N` with orthogonal columns, i.e. `UᵀM` has orthogonal rows
//! whose norms are the singular values, and `U` (r×r) holds the left
//! singular vectors, completed to a full orthogonal basis.
//!
//! **Re-checked against faer** (scratch crate outside the repository,
//! `cargo run --release`, rustc 1.95: faer 0.24.4 with
//! `default-features = false, features = ["std", "linalg"]`, one thread;
//! nalgebra 0.33.3; this crate). Singular values of 15 matrices — seeded
//! Gaussian 40×40, 76×76, 100×60, 60×100; known spectra of cond 1e12 and
//! 1e16 (40×40); columns graded 1…1e-12; rank 20 of 60×60 and 50 of
//! 76×76; the padded rank-one block above; all-ones 3×5; a 76×76
//! controllability matrix `[B, AB/‖A‖, A²B/‖A‖², …]` of a 38-DoF
//! second-order model; a 38×38 Φ₀-like SPD of rank 26 — against one-sided
//! Jacobi in double-double (≈ 106 bits) on the same input. Worst normwise
//! error `max|σ̂ − σ|/σ₁`: this Jacobi 44 ε (53 ε with `U`), faer 33 ε,
//! nalgebra without vectors 18 ε; nalgebra with vectors still fails
//! (#1172 is not fixed in 0.33.3): on all-ones 3×5 an error of 0.17·σ₁ and
//! `‖UΣVᵀ − M‖ = 0.61‖M‖`, on the padded block `7.0e-3‖M‖`. Every method
//! (nalgebra with vectors included) finds the reference rank at
//! `max(r, c)·ε·σ₁` in every case. Relative errors over `σ ≥ 1e-8·σ₁` are
//! alike on unstructured input (cond 1e12: 5.1e-10 here, 1.3e-10 faer,
//! 5.8e-11 nalgebra, all at the normwise bound), but Jacobi keeps its
//! relative accuracy on graded and Krylov-type input: 1.2e-14 on the
//! controllability matrix against 2.7e-12 (faer) and 3.6e-12 (nalgebra),
//! 1.5e-15 on the smallest σ of the graded one against 2.2e-14 (faer).
//! Time (best of 5, one thread, shared machine): 76×76 values 3.1–3.7 ms
//! here, 0.35–0.50 ms faer, 0.30–0.42 ms nalgebra; with vectors 4.0–4.4 ms
//! against 0.61–0.89 ms (faer); 38×38 0.58 against 0.09 ms. So this
//! Jacobi SVD stays: as correct as faer on every case, more accurate on the
//! staircase's Krylov blocks, milliseconds in an offline design, and no new
//! dependency (faer 0.24 also needs rustc ≥ 1.84, above the workspace's
//! 1.80). Should an SVD ever dominate design time, faer is the
//! replacement; nalgebra's SVD with vectors is not.

use super::{check_finite, LinalgError};
use nalgebra::DMatrix;

/// Most Jacobi sweeps; convergence is quadratic and typically takes 6–12.
const MAX_SWEEPS: usize = 80;

/// Singular values of `m` (r×c), descending, with `r` entries (the last
/// `r − min(r, c)` are zero), and an orthogonal `U` (r×r) with
/// `UᵀM = [Σ₁V₁ᵀ; 0]`: column `k` of `U` is the left singular vector of the
/// `k`-th singular value.
pub fn left_singular(m: &DMatrix<f64>) -> Result<(Vec<f64>, DMatrix<f64>), LinalgError> {
    check_finite("SVD input", m)?;
    let r = m.nrows();
    let mut n = m.transpose(); // c×r; its r columns get rotated
    let mut u = DMatrix::<f64>::identity(r, r);
    jacobi_columns(&mut n, Some(&mut u))?;
    let norms: Vec<f64> = n.column_iter().map(|c| c.norm()).collect();
    let mut idx: Vec<usize> = (0..r).collect();
    idx.sort_by(|&i, &j| norms[j].total_cmp(&norms[i]));
    let sv = idx.iter().map(|&i| norms[i]).collect();
    let cols: Vec<_> = idx.iter().map(|&i| u.column(i).clone_owned()).collect();
    let u = if r > 0 { DMatrix::from_columns(&cols) } else { u };
    Ok((sv, u))
}

/// The `min(r, c)` singular values of `m`, descending.
pub fn singular_values(m: &DMatrix<f64>) -> Result<Vec<f64>, LinalgError> {
    check_finite("SVD input", m)?;
    // Rotate the columns of whichever of M, Mᵀ has fewer of them.
    let mut n = if m.nrows() >= m.ncols() {
        m.clone()
    } else {
        m.transpose()
    };
    jacobi_columns(&mut n, None)?;
    let mut sv: Vec<f64> = n.column_iter().map(|c| c.norm()).collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    Ok(sv)
}

/// One-sided Jacobi on the columns of `n`, accumulating the rotations in
/// `acc` (whose columns are rotated alongside).
fn jacobi_columns(n: &mut DMatrix<f64>, mut acc: Option<&mut DMatrix<f64>>) -> Result<(), LinalgError> {
    let cols = n.ncols();
    let len = n.nrows();
    // Pairs count as orthogonal when |cos| ≤ tol. The computed inner
    // product carries an error of up to `len·ε·‖xᵢ‖‖xⱼ‖`, so a smaller
    // threshold would let rounding trigger rotations forever on
    // rank-deficient input (rounding-level columns against large ones).
    let tol = 4.0 * f64::EPSILON * (len.max(1) as f64);
    // Columns below rounding level (ε‖M‖_F) carry no information; rotating
    // them against large ones only shrinks them into subnormals, where the
    // orthogonality test can never pass. They are left alone.
    let floor = (f64::EPSILON * n.norm()).powi(2);
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for i in 0..cols {
            for j in i + 1..cols {
                let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                {
                    let ci = n.column(i);
                    let cj = n.column(j);
                    for k in 0..len {
                        alpha += ci[k] * ci[k];
                        beta += cj[k] * cj[k];
                        gamma += ci[k] * cj[k];
                    }
                }
                if gamma == 0.0 || alpha <= floor || beta <= floor || !(gamma.abs() > tol * (alpha * beta).sqrt()) {
                    continue;
                }
                rotated = true;
                // Rutishauser's stable rotation: tan θ = t.
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                rotate(n, i, j, c, s);
                if let Some(a) = acc.as_deref_mut() {
                    rotate(a, i, j, c, s);
                }
            }
        }
        if !rotated {
            return Ok(());
        }
    }
    Err(LinalgError::NotConverged {
        algorithm: "one-sided Jacobi SVD",
        iterations: MAX_SWEEPS,
        last_change: f64::NAN,
    })
}

/// Columns `(x_i, x_j) ← (c·x_i − s·x_j, s·x_i + c·x_j)`.
fn rotate(m: &mut DMatrix<f64>, i: usize, j: usize, c: f64, s: f64) {
    let rows = m.nrows();
    for k in 0..rows {
        let xi = m[(k, i)];
        let xj = m[(k, j)];
        m[(k, i)] = c * xi - s * xj;
        m[(k, j)] = s * xi + c * xj;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::*;

    fn check_factorization(m: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
        let (sv, u) = left_singular(m).unwrap();
        let r = m.nrows();
        assert!((u.transpose() * &u - DMatrix::<f64>::identity(r, r)).norm() < 1e-14 * r as f64);
        // UᵀM has orthogonal rows with norms σ.
        let utm = u.transpose() * m;
        let gram = &utm * utm.transpose();
        let scale = m.norm().max(1e-300);
        for i in 0..r {
            assert!((gram[(i, i)].sqrt() - sv[i]).abs() < 1e-13 * scale, "row {i}");
            for j in 0..r {
                if i != j {
                    assert!(
                        gram[(i, j)].abs() < 1e-13 * scale * scale,
                        "rows {i},{j}: {:e}",
                        gram[(i, j)]
                    );
                }
            }
        }
        assert!(sv.windows(2).all(|w| w[0] >= w[1]));
        (sv, u)
    }

    #[test]
    fn svd_nalgebra_failure_cases() {
        // The padded rank-one block on which nalgebra 0.33's SVD returned a
        // 1.4e-3 reconstruction error.
        let d = [
            0.006976837161613711,
            0.02032782328313631,
            0.07594190168496001,
            -0.008288272949747199,
            -0.016902573016862467,
            -0.04924760451734389,
            -0.18398215531413256,
            0.02007974895667274,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ];
        let m = DMatrix::from_column_slice(4, 4, &d);
        let (sv, _) = check_factorization(&m);
        assert!((sv[0] - m.norm()).abs() < 1e-15, "{} vs {}", sv[0], m.norm());
        assert!(sv[1] < 1e-14);
        // All-ones 3×5 (nalgebra #1172): σ₁ = √15, the rest 0.
        let ones = DMatrix::from_element(3, 5, 1.0);
        let (sv, _) = check_factorization(&ones);
        assert!((sv[0] - 15f64.sqrt()).abs() < 1e-14);
        assert!(sv[1] < 1e-14 && sv[2] < 1e-14);
        let sv = singular_values(&DMatrix::from_row_slice(
            3,
            3,
            &[1.0, 2.0, 2.0, 2.0, -1.0, -1.0, 2.0, 1.0, -1.0],
        ))
        .unwrap();
        assert!((sv.iter().map(|s| s * s).sum::<f64>() - 21.0).abs() < 1e-13);
    }

    #[test]
    fn svd_random_and_known_spectrum() {
        let mut g = rng(71);
        for &(r, c) in &[(1usize, 1usize), (5, 3), (3, 5), (20, 20), (40, 7), (110, 110)] {
            check_factorization(&rand_mat(&mut g, r, c));
        }
        // Known singular values spanning 1e-10..1e4 (cond 1e14).
        let n = 30;
        let want: Vec<f64> = (0..n)
            .map(|k| 10f64.powf(4.0 - 14.0 * k as f64 / (n - 1) as f64))
            .collect();
        let m = rand_orth(&mut g, n)
            * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(want.clone()))
            * rand_orth(&mut g, n);
        let sv = singular_values(&m).unwrap();
        for (s, w) in sv.iter().zip(&want) {
            assert!((s - w).abs() < 1e-11 * want[0], "{s:e} vs {w:e}");
        }
        assert!((sv[0] / sv[n - 1] / 1e14 - 1.0).abs() < 0.1);
        assert!(left_singular(&DMatrix::from_element(2, 2, f64::NAN)).is_err());
    }
}
