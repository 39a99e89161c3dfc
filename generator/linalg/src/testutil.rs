//! Seeded random test matrices shared by the unit tests of [`super`].

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Entries uniform in [-1, 1].
pub fn rand_mat(rng: &mut ChaCha8Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| rng.gen_range(-1.0..1.0))
}

/// A random orthogonal matrix (Q factor of a random matrix).
pub fn rand_orth(rng: &mut ChaCha8Rng, n: usize) -> DMatrix<f64> {
    rand_mat(rng, n, n).qr().q()
}

/// A random symmetric positive definite matrix, eigenvalues in about [0.1, n].
pub fn rand_spd(rng: &mut ChaCha8Rng, n: usize) -> DMatrix<f64> {
    let m = rand_mat(rng, n, n);
    m.transpose() * &m + DMatrix::identity(n, n) * 0.1
}

/// `V D V⁻¹` where `D` is block diagonal with the given real eigenvalues
/// and complex pairs `(σ, ω)` (blocks `[[σ, ω], [−ω, σ]]`), and `V` is a
/// mildly non-normal well-conditioned basis (orthogonal · diag(0.5..2) ·
/// orthogonal). Order: reals, then pairs.
pub fn with_spectrum(rng: &mut ChaCha8Rng, real: &[f64], pairs: &[(f64, f64)]) -> DMatrix<f64> {
    let n = real.len() + 2 * pairs.len();
    let mut d = DMatrix::zeros(n, n);
    for (i, &l) in real.iter().enumerate() {
        d[(i, i)] = l;
    }
    for (k, &(s, w)) in pairs.iter().enumerate() {
        let i = real.len() + 2 * k;
        d[(i, i)] = s;
        d[(i + 1, i + 1)] = s;
        d[(i, i + 1)] = w;
        d[(i + 1, i)] = -w;
    }
    let u1 = rand_orth(rng, n);
    let u2 = rand_orth(rng, n);
    let s = DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            2f64.powf(rng.gen_range(-1.0..1.0))
        } else {
            0.0
        }
    });
    let v = &u1 * &s * &u2;
    let vinv = v.clone().try_inverse().unwrap();
    &v * d * vinv
}

/// An ill-conditioned `A` of order `n` whose eigenvalue magnitudes are
/// log-spaced over 1e-6..1e4 with mixed signs (about a third unstable) and
/// a few complex pairs.
pub fn ill_conditioned_a(rng: &mut ChaCha8Rng, n: usize) -> DMatrix<f64> {
    let npairs = n / 10;
    let nreal = n - 2 * npairs;
    let mags = |k: usize, count: usize| -> f64 {
        let t = if count > 1 { k as f64 / (count - 1) as f64 } else { 0.5 };
        10f64.powf(-6.0 + 10.0 * t)
    };
    let real: Vec<f64> = (0..nreal)
        .map(|k| {
            let sign = if rng.gen_range(0.0..1.0) < 0.35 { 1.0 } else { -1.0 };
            sign * mags(k, nreal)
        })
        .collect();
    let pairs: Vec<(f64, f64)> = (0..npairs)
        .map(|k| {
            let m = mags(k, npairs);
            let sign = if k % 3 == 0 { 1.0 } else { -1.0 };
            (sign * 0.2 * m, m)
        })
        .collect();
    with_spectrum(rng, &real, &pairs)
}

/// The robot structure of Mason et al. eqs. (6), (12), (14): `ndof`
/// generalized velocities, the first 6 unactuated (floating base),
/// `nc` contact constraints. The projected system has exactly `2·nc`
/// uncontrollable modes (at zero) along the constraint directions.
pub fn robot_like(g: &mut ChaCha8Rng, ndof: usize, nc: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let mass = rand_spd(g, ndof);
    let minv = mass.clone().try_inverse().unwrap();
    let jc = rand_mat(g, nc, ndof);
    // Φ = M⁻¹ − M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹JM⁻¹ (eq. (6) times M⁻¹).
    let jmj = &jc * &minv * jc.transpose();
    let phi = &minv - &minv * jc.transpose() * jmj.try_inverse().unwrap() * &jc * &minv;
    let phi = (&phi + phi.transpose()) * 0.5;
    let eig = phi.clone().symmetric_eigen();
    // P = U Î Uᵀ keeping the ndof − nc nonzero eigen-directions.
    let mut idx: Vec<usize> = (0..ndof).collect();
    idx.sort_by(|&i, &j| eig.eigenvalues[j].abs().partial_cmp(&eig.eigenvalues[i].abs()).unwrap());
    let mut p = DMatrix::<f64>::zeros(ndof, ndof);
    for &i in idx.iter().take(ndof - nc) {
        let u = eig.eigenvectors.column(i);
        p += u * u.transpose();
    }
    let gamma = rand_spd(g, ndof) * 5.0 - DMatrix::identity(ndof, ndof) * 10.0;
    let s_t = DMatrix::<f64>::identity(ndof, ndof).columns(6, ndof - 6).clone_owned();
    let mut a = DMatrix::<f64>::zeros(2 * ndof, 2 * ndof);
    a.view_mut((0, ndof), (ndof, ndof))
        .copy_from(&DMatrix::identity(ndof, ndof));
    a.view_mut((ndof, 0), (ndof, ndof)).copy_from(&(&p * gamma));
    let mut b = DMatrix::<f64>::zeros(2 * ndof, ndof - 6);
    b.view_mut((ndof, 0), (ndof, ndof - 6)).copy_from(&(&phi * s_t));
    (a, b)
}
