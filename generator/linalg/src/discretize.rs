//! Zero-order-hold discretization and spectra.
//!
//! - [`expm`]: the matrix exponential by scaling and squaring with Padé
//!   approximants of degree 3, 5, 7, 9 or 13 chosen from the 1-norm
//!   (Higham 2005, "The scaling and squaring method for the matrix
//!   exponential revisited", SIAM J. Matrix Anal. Appl. 26(4), Alg. 2.3,
//!   the algorithm behind MATLAB's `expm` of that era).
//! - [`zoh`]: `(A, B, dt) → (A_d, B_d)` with
//!   `exp([[A, B], [0, 0]]·dt) = [[A_d, B_d], [0, I]]` (Van Loan 1978), so
//!   `A_d = e^{A dt}` and `B_d = ∫₀^dt e^{As} ds · B` without inverting `A`.
//! - [`eigenvalues`], [`spectral_radius`]: from nalgebra's real Schur form.

use super::{check_finite, check_shape, check_square, real_schur, LinalgError};
use nalgebra::{Complex, DMatrix};

/// Padé coefficients `b_k` (Higham 2005, Table 10.4 / eq. (2.2)).
const PADE3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const PADE5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
const PADE7: [f64; 8] = [17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0];
const PADE9: [f64; 10] = [
    17643225600.0,
    8821612800.0,
    2075673600.0,
    302702400.0,
    30270240.0,
    2162160.0,
    110880.0,
    3960.0,
    90.0,
    1.0,
];
const PADE13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];

// The published constants, digit for digit.
/// `θ_m`: the largest 1-norm for which the degree-m Padé approximant
/// meets unit roundoff in backward error (Higham 2005, Table 2.3).
const THETA: [(usize, f64); 4] = [
    (3, 1.495585217958292e-2),
    (5, 2.539398330063230e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
];
const THETA13: f64 = 5.371920351148152e0;

/// Matrix exponential `e^A` (Higham 2005, scaling and squaring, Padé 13).
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    check_finite("A", a)?;
    let n = check_square("A", a)?;
    let norm1 = a
        .column_iter()
        .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let ident = DMatrix::<f64>::identity(n, n);
    for &(m, theta) in &THETA {
        if norm1 <= theta {
            let coeffs: &[f64] = match m {
                3 => &PADE3,
                5 => &PADE5,
                7 => &PADE7,
                _ => &PADE9,
            };
            return pade_low(a, coeffs, &ident);
        }
    }
    // s = max(0, ⌈log₂(‖A‖₁/θ₁₃)⌉).
    let s = (norm1 / THETA13).log2().ceil().max(0.0) as i32;
    if s > 1000 {
        return Err(LinalgError::InvalidArgument(format!(
            "‖A‖₁ = {norm1:e} too large for expm"
        )));
    }
    let scaled = a * 2f64.powi(-s);
    let mut x = pade13(&scaled, &ident)?;
    for _ in 0..s {
        x = &x * &x;
    }
    if !x.iter().all(|v| v.is_finite()) {
        return Err(LinalgError::NonFinite {
            what: "expm result (overflow)",
        });
    }
    Ok(x)
}

/// `r_m(A) = (V − U)⁻¹(V + U)` for `m ≤ 9`, with
/// `U = A Σ_{k odd} b_k A^{k−1}` and `V = Σ_{k even} b_k A^k`.
fn pade_low(a: &DMatrix<f64>, b: &[f64], ident: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    let m = b.len() - 1;
    let a2 = a * a;
    let mut u = ident * b[1];
    let mut v = ident * b[0];
    let mut p = ident.clone(); // A^{2j}
    for j in 1..=m / 2 {
        p = &p * &a2;
        u += &p * b[2 * j + 1];
        v += &p * b[2 * j];
    }
    let u = a * u;
    solve_pade(&u, &v)
}

/// `r₁₃(A)` with Higham's evaluation scheme (6 matrix products).
fn pade13(a: &DMatrix<f64>, ident: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    let b = &PADE13;
    let a2 = a * a;
    let a4 = &a2 * &a2;
    let a6 = &a4 * &a2;
    let u_inner = &a6 * (&a6 * b[13] + &a4 * b[11] + &a2 * b[9]) + &a6 * b[7] + &a4 * b[5] + &a2 * b[3] + ident * b[1];
    let u = a * u_inner;
    let v = &a6 * (&a6 * b[12] + &a4 * b[10] + &a2 * b[8]) + &a6 * b[6] + &a4 * b[4] + &a2 * b[2] + ident * b[0];
    solve_pade(&u, &v)
}

/// Solves `(V − U) X = V + U`.
fn solve_pade(u: &DMatrix<f64>, v: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    (v - u).lu().solve(&(v + u)).ok_or(LinalgError::Singular {
        what: "Padé denominator",
    })
}

/// Zero-order-hold discretization with period `dt > 0`: returns
/// `(A_d, B_d) = (e^{A dt}, ∫₀^dt e^{As} ds B)` from the exponential of the
/// block matrix `[[A, B], [0, 0]]·dt`.
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> Result<(DMatrix<f64>, DMatrix<f64>), LinalgError> {
    check_finite("A", a)?;
    check_finite("B", b)?;
    let n = check_square("A", a)?;
    check_shape("B", b, (n, b.ncols()))?;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(LinalgError::InvalidArgument(format!(
            "sampling period dt = {dt} must be positive and finite"
        )));
    }
    let m = b.ncols();
    let mut blk = DMatrix::<f64>::zeros(n + m, n + m);
    blk.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    blk.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = expm(&blk)?;
    Ok((
        e.view((0, 0), (n, n)).clone_owned(),
        e.view((0, n), (n, m)).clone_owned(),
    ))
}

/// All eigenvalues of a square matrix, from its real Schur form (nalgebra's
/// Francis double-shift QR, without balancing), in Schur order. `what`
/// names the matrix in an error.
pub fn eigenvalues(what: &'static str, m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, LinalgError> {
    check_finite(what, m)?;
    let n = check_square(what, m)?;
    let (_, t) = real_schur(what, m)?;
    let mut out = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            let (p, q, r, s) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
            let half_tr = 0.5 * (p + s);
            let half_diff = 0.5 * (p - s);
            let disc = half_diff * half_diff + q * r;
            if disc >= 0.0 {
                let sq = disc.sqrt();
                out.push(Complex::new(half_tr + sq, 0.0));
                out.push(Complex::new(half_tr - sq, 0.0));
            } else {
                let sq = (-disc).sqrt();
                out.push(Complex::new(half_tr, sq));
                out.push(Complex::new(half_tr, -sq));
            }
            i += 2;
        } else {
            out.push(Complex::new(t[(i, i)], 0.0));
            i += 1;
        }
    }
    Ok(out)
}

/// Spectral radius `ρ(M) = max |λ(M)|`.
pub fn spectral_radius(m: &DMatrix<f64>) -> Result<f64, LinalgError> {
    Ok(eigenvalues("M", m)?.iter().map(|l| l.norm()).fold(0.0, f64::max))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::*;

    fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        (a - b).norm() / b.norm()
    }

    #[test]
    fn discretize_expm_trivial() {
        let z = DMatrix::<f64>::zeros(3, 3);
        assert_eq!(expm(&z).unwrap(), DMatrix::identity(3, 3));
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![-2.0, 0.5, 7.0]));
        let e = expm(&d).unwrap();
        for (i, &l) in [-2.0f64, 0.5, 7.0].iter().enumerate() {
            assert!((e[(i, i)] - l.exp()).abs() < 1e-14 * l.exp(), "{}", e[(i, i)]);
        }
        // Nilpotent: exp([[0, 1], [0, 0]]) = [[1, 1], [0, 1]].
        let n = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        assert_eq!(expm(&n).unwrap(), DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 1.0]));
    }

    #[test]
    fn discretize_expm_rotation_large_norm() {
        // exp([[0, w], [−w, 0]]) is a rotation by w; w = 100 needs 5 squarings.
        for &w in &[0.1f64, 1.0, 10.0, 100.0] {
            let a = DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]);
            let e = expm(&a).unwrap();
            let expect = DMatrix::from_row_slice(2, 2, &[w.cos(), w.sin(), -w.sin(), w.cos()]);
            assert!(rel(&e, &expect) < 1e-13 * w.max(1.0), "w={w}: {:e}", rel(&e, &expect));
        }
    }

    #[test]
    fn discretize_expm_diagonalizable_closed_form() {
        let mut g = rng(31);
        for &(n, scale) in &[(6usize, 1e-3), (10, 0.1), (10, 1.0), (20, 5.0), (40, 30.0)] {
            let v = rand_orth(&mut g, n) + DMatrix::identity(n, n) * 0.5; // non-orthogonal, well conditioned
            let vinv = v.clone().try_inverse().unwrap();
            let lam: Vec<f64> = (0..n).map(|k| scale * (k as f64 / n as f64 * 2.0 - 1.5)).collect();
            let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(lam.clone()));
            let a = &v * &d * &vinv;
            let ed = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(lam.iter().map(|l| l.exp()).collect()));
            let expect = &v * ed * &vinv;
            let e = expm(&a).unwrap();
            let cond = v.norm() * vinv.norm();
            let err = rel(&e, &expect);
            assert!(err < 1e-13 * cond * scale.max(1.0), "n={n} scale={scale}: {err:e}");
        }
    }

    #[test]
    fn discretize_expm_taylor_small_norm() {
        let mut g = rng(32);
        for &s in &[1e-4f64, 1e-2, 0.2, 0.9, 2.0] {
            let a0 = rand_mat(&mut g, 8, 8);
            let a = &a0 * (s / a0.norm());
            let mut term = DMatrix::<f64>::identity(8, 8);
            let mut sum = term.clone();
            for k in 1..40 {
                term = &term * &a / k as f64;
                sum += &term;
            }
            let err = rel(&expm(&a).unwrap(), &sum);
            assert!(err < 2e-15, "norm {s}: {err:e}");
        }
    }

    #[test]
    fn discretize_zoh_closed_forms() {
        // Double integrator: A_d = [[1, dt], [0, 1]], B_d = [dt²/2, dt].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let dt = 0.01;
        let (ad, bd) = zoh(&a, &b, dt).unwrap();
        assert!(rel(&ad, &DMatrix::from_row_slice(2, 2, &[1.0, dt, 0.0, 1.0])) < 1e-15);
        assert!(rel(&bd, &DMatrix::from_row_slice(2, 1, &[dt * dt / 2.0, dt])) < 1e-15);
        // Scalar: a_d = e^{a dt}, b_d = (e^{a dt} − 1)/a · b.
        let (av, bv, dt) = (-3.0f64, 2.0, 0.37);
        let (ad, bd) = zoh(&DMatrix::from_element(1, 1, av), &DMatrix::from_element(1, 1, bv), dt).unwrap();
        assert!((ad[(0, 0)] - (av * dt).exp()).abs() < 1e-15);
        assert!((bd[(0, 0)] - ((av * dt).exp() - 1.0) / av * bv).abs() < 1e-15);
    }

    #[test]
    fn discretize_zoh_integral_identity() {
        // A·B_d = (A_d − I)·B for any A.
        let mut g = rng(33);
        let a = ill_conditioned_a(&mut g, 20) * 1e-2;
        let b = rand_mat(&mut g, 20, 4);
        let (ad, bd) = zoh(&a, &b, 0.01).unwrap();
        let lhs = &a * &bd;
        let rhs = (&ad - DMatrix::identity(20, 20)) * &b;
        assert!(
            (&lhs - &rhs).norm() < 1e-12 * (a.norm() * bd.norm()),
            "{:e}",
            (&lhs - &rhs).norm()
        );
        assert!(rel(&ad, &expm(&(&a * 0.01)).unwrap()) < 1e-14);
    }

    #[test]
    fn discretize_spectral_radius_and_eigenvalues() {
        let mut g = rng(34);
        let a = with_spectrum(&mut g, &[0.5, -0.9, 0.1], &[(0.3, 0.4), (-1.2, 0.5)]);
        let rho = spectral_radius(&a).unwrap();
        let expect = (1.2f64 * 1.2 + 0.25).sqrt();
        assert!((rho - expect).abs() < 1e-12, "{rho} vs {expect}");
        let mut ev = eigenvalues("A", &a).unwrap();
        ev.sort_by(|x, y| x.re.partial_cmp(&y.re).unwrap().then(x.im.partial_cmp(&y.im).unwrap()));
        let want = [
            (-1.2, -0.5),
            (-1.2, 0.5),
            (-0.9, 0.0),
            (0.1, 0.0),
            (0.3, -0.4),
            (0.3, 0.4),
            (0.5, 0.0),
        ];
        for (l, &(re, im)) in ev.iter().zip(&want) {
            assert!(
                (l.re - re).abs() < 1e-12 && (l.im - im).abs() < 1e-12,
                "{l} vs {re}+{im}i"
            );
        }
    }

    #[test]
    fn discretize_input_errors() {
        let a = DMatrix::<f64>::identity(2, 2);
        let b = DMatrix::<f64>::zeros(2, 1);
        assert!(matches!(zoh(&a, &b, 0.0), Err(LinalgError::InvalidArgument(_))));
        assert!(matches!(zoh(&a, &b, f64::NAN), Err(LinalgError::InvalidArgument(_))));
        assert!(matches!(
            zoh(&a, &DMatrix::zeros(3, 1), 0.1),
            Err(LinalgError::DimensionMismatch { .. })
        ));
        let mut bad = a.clone();
        bad[(1, 1)] = f64::INFINITY;
        assert!(matches!(expm(&bad), Err(LinalgError::NonFinite { .. })));
        assert!(matches!(
            expm(&DMatrix::zeros(2, 3)),
            Err(LinalgError::NotSquare { .. })
        ));
    }
}
