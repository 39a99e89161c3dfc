//! Kalman decomposition by the orthogonal controllability staircase.
//!
//! The constrained robot model (Mason et al. 2014, §II-C) has
//! uncontrollable modes at zero along the contact-constraint directions, so
//! the Riccati equation has no stabilizing solution on the full state. The
//! staircase (Van Dooren 1981, "The generalized eigenstructure problem in
//! linear system theory", IEEE TAC 26(1); Varga 1981, "Numerically stable
//! algorithm for standard controllability form determination", Electron.
//! Lett. 17(2); SLICOT `AB01ND`) finds an orthogonal `Z = [V W]` with
//!
//! ```text
//! Zᵀ A Z = [[A_r, A_rc], [0, A_u]],   Zᵀ B = [[B_r], [0]]
//! ```
//!
//! where `(A_r, B_r)` is controllable, `V` (n×r) is an orthonormal basis of
//! the controllable subspace and `A_u` holds the uncontrollable modes.
//!
//! Each step takes the current block (first `B`, then the subdiagonal block
//! of the transformed `A`), computes its SVD (one-sided Jacobi,
//! [`super::svd`]), keeps the singular directions
//! above the rank tolerance and rotates them to the top; the staircase stops
//! when a block has rank zero (the rest is uncontrollable) or every state
//! is reached. Only orthogonal transformations are used, so the result is
//! backward stable; the rank decisions are the only judgement calls, and
//! each step reports the gap between the smallest kept and the largest
//! dropped singular value so that the caller can see how clear they were.
//!
//! The observable part of `(A, C)` follows by duality
//! ([`observable_subspace`]): the controllable subspace of `(Aᵀ, Cᵀ)` is the
//! orthogonal complement of the unobservable subspace of `(A, C)`.

use super::svd::left_singular;
use super::{check_finite, check_shape, check_square, LinalgError};
use nalgebra::DMatrix;

/// How the staircase decides the numerical rank of each block.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum RankTolerance {
    /// `σ ≤ 10 · max(n, m) · ε · max(‖A‖_F, ‖B‖_F)` counts as zero: a
    /// backward-error tolerance (as MATLAB's `ctrbf`), right for models
    /// whose zero structure is exact up to rounding and whose staircase is
    /// shallow (the robot of eq. (14) takes two or three steps). Each step
    /// amplifies the rounding error of the subspace by about `‖A‖/σ_kept`,
    /// so deep staircases (few inputs, many steps) need [`Self::Relative`];
    /// [`Realization::steps`] shows the gap to place it in.
    #[default]
    Default,
    /// `σ ≤ rel · max(‖A‖_F, ‖B‖_F)` counts as zero; use a larger `rel`
    /// (e.g. `1e-8`) for models whose "zero" couplings carry the error of a
    /// numerical linearization.
    Relative(f64),
    /// `σ ≤ tol` counts as zero.
    Absolute(f64),
}

/// One step of the staircase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaircaseStep {
    /// Rank of the block (states added to the controllable part).
    pub rank: usize,
    /// Smallest singular value kept (`∞` if none).
    pub sigma_kept_min: f64,
    /// Largest singular value dropped as zero (`0` if none).
    pub sigma_dropped_max: f64,
}

/// The controllable part of `(A, B)` and the decomposition around it.
#[derive(Clone, Debug)]
pub struct Realization {
    /// Dimension `r` of the controllable subspace.
    pub rank: usize,
    /// Orthonormal basis `V` (n×r) of the controllable subspace.
    pub basis: DMatrix<f64>,
    /// Orthonormal basis `W` (n×(n−r)) of its orthogonal complement.
    pub complement: DMatrix<f64>,
    /// `A_r = VᵀAV` (r×r).
    pub a_r: DMatrix<f64>,
    /// `B_r = VᵀB` (r×m).
    pub b_r: DMatrix<f64>,
    /// `A_rc = VᵀAW`: how the uncontrollable states drive the controllable ones.
    pub a_coupling: DMatrix<f64>,
    /// `A_u = WᵀAW`: the uncontrollable dynamics (its eigenvalues are the
    /// uncontrollable modes; the full pair is stabilizable iff they are stable).
    pub a_uncontrollable: DMatrix<f64>,
    /// `‖WᵀAV‖_F + ‖WᵀB‖_F`: what the decomposition neglected (zero up to
    /// the dropped singular values and rounding).
    pub neglected: f64,
    /// The absolute rank tolerance used.
    pub tolerance: f64,
    /// The staircase steps.
    pub steps: Vec<StaircaseStep>,
}

/// The observable part of `(A, C)`.
#[derive(Clone, Debug)]
pub struct ObservableRealization {
    /// Dimension of the observable part.
    pub rank: usize,
    /// Orthonormal basis `V` (n×r) of the orthogonal complement of the
    /// unobservable subspace.
    pub basis: DMatrix<f64>,
    /// Orthonormal basis (n×(n−r)) of the unobservable subspace.
    pub unobservable: DMatrix<f64>,
    /// `A_o = VᵀAV`.
    pub a_o: DMatrix<f64>,
    /// `C_o = CV`.
    pub c_o: DMatrix<f64>,
    /// The absolute rank tolerance used.
    pub tolerance: f64,
    /// The staircase steps (of the dual pair).
    pub steps: Vec<StaircaseStep>,
}

/// The controllable subspace of `(A, B)` by the orthogonal staircase.
pub fn controllable_subspace(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    tol: RankTolerance,
) -> Result<Realization, LinalgError> {
    check_finite("A", a)?;
    check_finite("B", b)?;
    let n = check_square("A", a)?;
    check_shape("B", b, (n, b.ncols()))?;
    let m = b.ncols();
    let scale = a.norm().max(b.norm());
    let tolerance = match tol {
        RankTolerance::Default => 10.0 * n.max(m) as f64 * f64::EPSILON * scale,
        RankTolerance::Relative(rel) if rel >= 0.0 && rel.is_finite() => rel * scale,
        RankTolerance::Absolute(t) if t >= 0.0 && t.is_finite() => t,
        other => return Err(LinalgError::InvalidArgument(format!("rank tolerance {other:?}"))),
    };

    let mut at = a.clone();
    let mut bt = b.clone();
    let mut z = DMatrix::<f64>::identity(n, n);
    let mut steps = Vec::new();
    let mut offset = 0usize; // states already in the staircase
    let mut prev_offset = 0usize;
    while offset < n {
        let nrem = n - offset;
        let block = if offset == 0 {
            bt.clone()
        } else {
            at.view((offset, prev_offset), (nrem, offset - prev_offset))
                .clone_owned()
        };
        let w = block.ncols();
        if w == 0 {
            break;
        }
        let (sv, u) = left_singular(&block)?;
        let rank = sv.iter().take(w.min(nrem)).filter(|&&s| s > tolerance).count();
        let sigma_kept_min = if rank > 0 { sv[rank - 1] } else { f64::INFINITY };
        let sigma_dropped_max = if rank < sv.len() { sv[rank] } else { 0.0 };
        steps.push(StaircaseStep {
            rank,
            sigma_kept_min,
            sigma_dropped_max,
        });
        if rank == 0 {
            break;
        }
        // Z ← Z·diag(I, U), A ← diag(I, U)ᵀ A diag(I, U), B ← diag(I, U)ᵀ B.
        let u_t = u.transpose();
        let rows = &u_t * at.rows(offset, nrem);
        at.rows_mut(offset, nrem).copy_from(&rows);
        let cols = at.columns(offset, nrem) * &u;
        at.columns_mut(offset, nrem).copy_from(&cols);
        let brows = &u_t * bt.rows(offset, nrem);
        bt.rows_mut(offset, nrem).copy_from(&brows);
        let zc = z.columns(offset, nrem) * &u;
        z.columns_mut(offset, nrem).copy_from(&zc);
        prev_offset = offset;
        offset += rank;
    }
    let r = offset;
    let basis = z.columns(0, r).clone_owned();
    let complement = z.columns(r, n - r).clone_owned();
    let av = a * &basis;
    let a_r = basis.transpose() * &av;
    let b_r = basis.transpose() * b;
    let a_coupling = basis.transpose() * a * &complement;
    let a_uncontrollable = complement.transpose() * a * &complement;
    let neglected = (complement.transpose() * &av).norm() + (complement.transpose() * b).norm();
    Ok(Realization {
        rank: r,
        basis,
        complement,
        a_r,
        b_r,
        a_coupling,
        a_uncontrollable,
        neglected,
        tolerance,
        steps,
    })
}

/// The observable part of `(A, C)`, by the staircase on the dual pair
/// `(Aᵀ, Cᵀ)`.
pub fn observable_subspace(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
    tol: RankTolerance,
) -> Result<ObservableRealization, LinalgError> {
    check_finite("C", c)?;
    let n = check_square("A", a)?;
    check_shape("C", c, (c.nrows(), n))?;
    let dual = controllable_subspace(&a.transpose(), &c.transpose(), tol)?;
    let a_o = dual.basis.transpose() * a * &dual.basis;
    let c_o = c * &dual.basis;
    Ok(ObservableRealization {
        rank: dual.rank,
        basis: dual.basis,
        unobservable: dual.complement,
        a_o,
        c_o,
        tolerance: dual.tolerance,
        steps: dual.steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::discretize::eigenvalues;
    use crate::testutil::*;

    /// `A = T [[A11, A12], [0, A22]] Tᵀ`, `B = T [B1; 0]` with `T`
    /// orthogonal: `nu` uncontrollable modes with the given eigenvalues.
    fn with_uncontrollable(
        g: &mut rand_chacha::ChaCha8Rng,
        n: usize,
        m: usize,
        unc: &[f64],
    ) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let nu = unc.len();
        let nc = n - nu;
        let real: Vec<f64> = (0..nc).map(|k| (k as f64 - nc as f64 / 2.0) / 4.0).collect();
        let a11 = with_spectrum(g, &real, &[]);
        let a22 = with_spectrum(g, unc, &[]);
        let mut blk = DMatrix::<f64>::zeros(n, n);
        blk.view_mut((0, 0), (nc, nc)).copy_from(&a11);
        blk.view_mut((0, nc), (nc, nu)).copy_from(&rand_mat(g, nc, nu));
        blk.view_mut((nc, nc), (nu, nu)).copy_from(&a22);
        let mut bb = DMatrix::<f64>::zeros(n, m);
        bb.view_mut((0, 0), (nc, m)).copy_from(&rand_mat(g, nc, m));
        let t = rand_orth(g, n);
        (&t * blk * t.transpose(), &t * bb, t)
    }

    #[test]
    fn realization_removes_constructed_uncontrollable_part() {
        let mut g = rng(51);
        for &(n, m, nu) in &[(10usize, 2usize, 3usize), (40, 6, 7), (110, 20, 20)] {
            let unc: Vec<f64> = (0..nu).map(|k| -0.5 - k as f64 * 0.3).collect();
            let (a, b, t) = with_uncontrollable(&mut g, n, m, &unc);
            let real = controllable_subspace(&a, &b, RankTolerance::Default).unwrap();
            assert_eq!(real.rank, n - nu, "n={n}: steps {:?}", real.steps);
            // Same subspace as constructed: the constructed controllable
            // basis has no component outside span(V).
            let t1 = t.columns(0, n - nu);
            let outside = (t1 - &real.basis * (real.basis.transpose() * t1)).norm();
            assert!(outside < 1e-10, "n={n}: subspace error {outside:e}");
            assert!(
                real.neglected < 1e-10 * a.norm(),
                "n={n}: neglected {:e}",
                real.neglected
            );
            // Orthonormal [V W].
            let z = DMatrix::from_columns(
                &real
                    .basis
                    .column_iter()
                    .chain(real.complement.column_iter())
                    .map(|c| c.clone_owned())
                    .collect::<Vec<_>>(),
            );
            assert!((z.transpose() * &z - DMatrix::identity(n, n)).norm() < 1e-12 * n as f64);
            // The uncontrollable modes are the constructed ones.
            let mut ev: Vec<f64> = eigenvalues("Au", &real.a_uncontrollable)
                .unwrap()
                .iter()
                .map(|l| l.re)
                .collect();
            ev.sort_by(|x, y| y.partial_cmp(x).unwrap());
            for (e, u) in ev.iter().zip(&unc) {
                assert!((e - u).abs() < 1e-9, "n={n}: {e} vs {u}");
            }
            // The reduced pair is controllable: a second pass keeps it all.
            assert_eq!(
                controllable_subspace(&real.a_r, &real.b_r, RankTolerance::Default)
                    .unwrap()
                    .rank,
                n - nu
            );
        }
    }

    #[test]
    fn realization_fully_controllable_and_zero_b() {
        let mut g = rng(52);
        let a = rand_mat(&mut g, 12, 12);
        let b = rand_mat(&mut g, 12, 3);
        let real = controllable_subspace(&a, &b, RankTolerance::Default).unwrap();
        assert_eq!(real.rank, 12);
        assert_eq!(real.steps.iter().map(|s| s.rank).collect::<Vec<_>>(), vec![3, 3, 3, 3]);
        let real = controllable_subspace(&a, &DMatrix::zeros(12, 2), RankTolerance::Default).unwrap();
        assert_eq!(real.rank, 0);
        assert_eq!(real.complement.ncols(), 12);
    }

    #[test]
    fn realization_robot_constraint_modes() {
        let mut g = rng(53);
        let (ndof, nc) = (20, 12);
        let (a, b) = robot_like(&mut g, ndof, nc);
        let real = controllable_subspace(&a, &b, RankTolerance::Default).unwrap();
        assert_eq!(real.rank, 2 * (ndof - nc), "steps {:?}", real.steps);
        // Clear rank decisions: a gap of many orders of magnitude.
        for s in &real.steps {
            assert!(s.sigma_dropped_max < 1e-12 * s.sigma_kept_min.min(1e300), "{s:?}");
        }
        // The removed modes are the constraint zero modes.
        let ev = eigenvalues("Au", &real.a_uncontrollable).unwrap();
        assert!(ev.iter().all(|l| l.norm() < 1e-6), "{ev:?}");
    }

    #[test]
    fn realization_observable_by_duality() {
        let mut g = rng(54);
        let (n, p, nu) = (30usize, 4usize, 6usize);
        // (Aᵀ, Cᵀ) with an uncontrollable part is (A, C) with an unobservable one.
        let unc: Vec<f64> = (0..nu).map(|k| 0.2 + k as f64).collect();
        let (at, ct, t) = with_uncontrollable(&mut g, n, p, &unc);
        let (a, c) = (at.transpose(), ct.transpose());
        // Six staircase steps of rank 4: each step amplifies the rounding
        // error by about ‖A‖/σ (here ~10×), so the dropped block reaches
        // ~1e-11 and the backward-error default tolerance keeps it; a
        // relative tolerance of 1e-9 sits in the clear gap.
        let obs = observable_subspace(&a, &c, RankTolerance::Relative(1e-9)).unwrap();
        assert_eq!(obs.rank, n - nu, "{:?}", obs.steps);
        let last = obs.steps.last().unwrap();
        assert_eq!(last.rank, 0);
        assert!(
            last.sigma_dropped_max < 1e-9 * a.norm() && obs.steps.iter().all(|s| s.rank == 0 || s.sigma_kept_min > 0.1)
        );
        // C annihilates the unobservable subspace, which is A-invariant.
        assert!((&c * &obs.unobservable).norm() < 1e-12 * c.norm());
        let au = &a * &obs.unobservable;
        let leak = (&au - &obs.unobservable * (obs.unobservable.transpose() * &au)).norm();
        assert!(leak < 1e-10 * a.norm(), "{leak:e}");
        let t2 = t.columns(n - nu, nu);
        assert!((t2 - &obs.unobservable * (obs.unobservable.transpose() * t2)).norm() < 1e-10);
    }

    #[test]
    fn realization_tolerance_options_and_errors() {
        let mut g = rng(55);
        // A weakly controllable direction (coupling 1e-9) is kept by the
        // default tolerance and dropped by a relative 1e-6.
        let mut a = DMatrix::<f64>::zeros(3, 3);
        a[(0, 0)] = -1.0;
        a[(1, 1)] = -2.0;
        a[(2, 2)] = -3.0;
        a[(1, 0)] = 1.0;
        let mut b = DMatrix::<f64>::zeros(3, 1);
        b[(0, 0)] = 1.0;
        b[(2, 0)] = 1e-9;
        assert_eq!(controllable_subspace(&a, &b, RankTolerance::Default).unwrap().rank, 3);
        assert_eq!(
            controllable_subspace(&a, &b, RankTolerance::Relative(1e-6))
                .unwrap()
                .rank,
            2
        );
        assert_eq!(
            controllable_subspace(&a, &b, RankTolerance::Absolute(10.0))
                .unwrap()
                .rank,
            0
        );
        assert!(matches!(
            controllable_subspace(&a, &b, RankTolerance::Relative(-1.0)),
            Err(LinalgError::InvalidArgument(_))
        ));
        assert!(matches!(
            controllable_subspace(&a, &rand_mat(&mut g, 4, 1), RankTolerance::Default),
            Err(LinalgError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            observable_subspace(&a, &rand_mat(&mut g, 1, 4), RankTolerance::Default),
            Err(LinalgError::DimensionMismatch { .. })
        ));
        b[(1, 0)] = f64::NAN;
        assert!(matches!(
            controllable_subspace(&a, &b, RankTolerance::Default),
            Err(LinalgError::NonFinite { .. })
        ));
    }
}
