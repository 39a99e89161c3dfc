//! Infinite-horizon LQR design (Mason et al. 2014, eqs. (15)–(16)):
//! minimize `∫ xᵀQx + uᵀRu dt` subject to `ẋ = Ax + Bu`, giving `u = −Kx`
//! (the robot applies `τ = τ₀ − Kx`).
//!
//! - [`lqr_continuous`]: `K` from the CARE ([`super::care`]).
//! - [`lqr_continuous_reduced`]: first the controllable part
//!   ([`super::realization`]), which removes the contact-constraint zero
//!   modes (§II-C); `K = K_r Vᵀ` acts on the controllable coordinates only.
//! - [`lqr_sampled`]: for a controller running at period `dt`, either the
//!   continuous gain checked on the zero-order-hold closed loop
//!   `ρ(A_d − B_d K) < 1`, or a gain designed directly on the sampled
//!   system with the DARE ([`super::dare`]).
//!
//! Every design reports its closed-loop spectrum, the fastest closed-loop
//! pole (which bounds the usable sampling period), the SVD condition number
//! of `A` and the Riccati residual. (§II-C reports cond(A) 2e20 before and
//! ~1e3 after the kinetic-energy projection; tauforge does not reproduce
//! that: on humanoid38 the projection puts the constraint singular values
//! at roundoff but the ratio over the non-roundoff ones goes from 8.3e12 to
//! 1.6e13, see `tauforge::control::design` and docs/controller.md.)

use super::care::solve_care;
use super::dare::solve_dare;
use super::discretize::{eigenvalues, spectral_radius, zoh};
use super::realization::{controllable_subspace, RankTolerance, Realization};
use super::svd::singular_values;
use super::{check_shape, check_square, LinalgError};
use nalgebra::{Complex, DMatrix};

/// A continuous-time LQR design and its diagnostics.
#[derive(Clone, Debug)]
pub struct LqrDesign {
    /// The gain `K` (m×n), `u = −Kx`.
    pub k: DMatrix<f64>,
    /// The CARE solution `X` (cost-to-go `xᵀXx`).
    pub x: DMatrix<f64>,
    /// Eigenvalues of `A − BK`.
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
    /// `max Re λ(A − BK) < 0`.
    pub closed_loop_max_real: f64,
    /// The fastest closed-loop pole, `max |λ(A − BK)|` (rad/s).
    pub fastest_pole: f64,
    /// `σ_max(A)/σ_min(A)` (`∞` for singular `A`).
    pub cond_a: f64,
    /// `σ_max(A)` over the smallest singular value above
    /// `n·ε·σ_max(A)` (the paper's "ratio between the largest and smallest
    /// non-zero singular value"); `∞` if `A = 0`.
    pub cond_a_nonzero: f64,
    /// Relative CARE residual ([`super::care::CareSolution::residual_rel`]).
    pub residual_rel: f64,
}

/// [`LqrDesign`] on the controllable part, lifted to the full state.
#[derive(Clone, Debug)]
pub struct ReducedLqrDesign {
    /// The full-state gain `K = K_r Vᵀ` (m×n); it is zero on the
    /// uncontrollable directions `W`.
    pub k: DMatrix<f64>,
    /// The design on `(A_r, B_r, VᵀQV, R)` (its `k` is `K_r`, r columns).
    pub reduced: LqrDesign,
    /// The Kalman decomposition used.
    pub realization: Realization,
}

/// How [`lqr_sampled`] designs the gain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampledDesign {
    /// The continuous CARE gain, verified on the ZOH-sampled plant.
    ContinuousChecked,
    /// The DARE on the ZOH-sampled plant with `Q_d = Q·dt`, `R_d = R·dt`
    /// (the rectangle-rule sampling of the cost, which omits the `O(dt²)`
    /// intersample and cross terms of the exact sampled cost of Van Loan
    /// 1978); tends to the continuous design as `dt → 0`.
    Dare,
}

/// A sampled-data LQR design.
#[derive(Clone, Debug)]
pub struct SampledLqr {
    /// Which design was used.
    pub method: SampledDesign,
    /// The sampling period.
    pub dt: f64,
    /// The gain, `u_k = −K x_k` held over each period.
    pub k: DMatrix<f64>,
    /// The Riccati solution (continuous or discrete, per `method`).
    pub x: DMatrix<f64>,
    /// The ZOH-sampled `A_d = e^{A dt}`.
    pub a_d: DMatrix<f64>,
    /// The ZOH-sampled `B_d`.
    pub b_d: DMatrix<f64>,
    /// `ρ(A_d − B_d K) < 1`.
    pub spectral_radius: f64,
    /// Relative residual of the Riccati equation that was solved.
    pub residual_rel: f64,
    /// The continuous design, for [`SampledDesign::ContinuousChecked`].
    pub continuous: Option<LqrDesign>,
    /// `max |λ(A − BK)| · dt` for the continuous loop with this `K`; well
    /// below 1 (e.g. < 0.2) for the sampled loop to track the continuous one.
    pub fastest_pole_dt: f64,
    /// `σ_max(A)/σ_min(A)` of the continuous `A`.
    pub cond_a: f64,
}

/// Continuous LQR: `K = R⁻¹BᵀX` from the stabilizing CARE solution.
/// Errors as in [`solve_care`].
pub fn lqr_continuous(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<LqrDesign, LinalgError> {
    let sol = solve_care(a, b, q, r)?;
    let ac = a - b * &sol.k;
    let eig = eigenvalues("A − BK", &ac)?;
    let (cond_a, cond_a_nonzero) = condition_numbers(a)?;
    Ok(LqrDesign {
        closed_loop_max_real: eig.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max),
        fastest_pole: eig.iter().map(|l| l.norm()).fold(0.0, f64::max),
        closed_loop_eigenvalues: eig,
        k: sol.k,
        x: sol.x,
        cond_a,
        cond_a_nonzero,
        residual_rel: sol.residual_rel,
    })
}

/// Continuous LQR on the controllable part of `(A, B)` (rank decisions by
/// `tol`), lifted back: `K = K_r Vᵀ`. Use this for the constrained robot
/// model, whose uncontrollable constraint modes at zero make the full CARE
/// unsolvable. The uncontrollable part is not checked for stability (for
/// the robot it is the constraint directions, which do not move); inspect
/// `realization.a_uncontrollable` if that matters.
pub fn lqr_continuous_reduced(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    tol: RankTolerance,
) -> Result<ReducedLqrDesign, LinalgError> {
    let realization = controllable_subspace(a, b, tol)?;
    let n = a.nrows();
    check_shape("Q", q, (n, n))?;
    if realization.rank == 0 {
        return Err(LinalgError::NoStabilizingSolution(
            "(A, B) has no controllable part".into(),
        ));
    }
    let v = &realization.basis;
    let q_r = v.transpose() * q * v;
    let reduced = lqr_continuous(&realization.a_r, &realization.b_r, &q_r, r)?;
    let k = &reduced.k * v.transpose();
    Ok(ReducedLqrDesign {
        k,
        reduced,
        realization,
    })
}

/// Sampled-data LQR at period `dt` (see [`SampledDesign`]). With
/// [`SampledDesign::ContinuousChecked`] a ZOH closed loop with
/// `ρ(A_d − B_d K) ≥ 1` is [`LinalgError::SampledUnstable`]; use a smaller
/// `dt` or [`SampledDesign::Dare`].
pub fn lqr_sampled(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    dt: f64,
    method: SampledDesign,
) -> Result<SampledLqr, LinalgError> {
    let (a_d, b_d) = zoh(a, b, dt)?;
    let (k, x, residual_rel, continuous, cond_a) = match method {
        SampledDesign::ContinuousChecked => {
            let d = lqr_continuous(a, b, q, r)?;
            (d.k.clone(), d.x.clone(), d.residual_rel, Some(d.clone()), d.cond_a)
        }
        SampledDesign::Dare => {
            let sol = solve_dare(&a_d, &b_d, &(q * dt), &(r * dt))?;
            (sol.k, sol.x, sol.residual_rel, None, condition_numbers(a)?.0)
        }
    };
    sampled_checked(
        a,
        b,
        a_d,
        b_d,
        dt,
        method,
        SampledGain {
            k,
            x,
            residual_rel,
            continuous,
            cond_a,
        },
    )
}

/// [`lqr_sampled`] for the cost `∫ xᵀQx + 2xᵀNu + uᵀRu dt` with a cross
/// term `N` (n×m), e.g. a cost `‖Cx + Du‖²_W` on an output (`N = CᵀWD`).
/// The standard change of variables `u = ū − Fx`, `F = R⁻¹Nᵀ`, removes it:
/// `A' = A − BF`, `Q' = Q − NR⁻¹Nᵀ` (PSD when the joint cost
/// `[[Q, N], [Nᵀ, R]]` is), and the design on `(A', B, Q', R)` gives `K̄`,
/// so `K = K̄ + F` (continuous: `K = R⁻¹(BᵀX + Nᵀ)`). For
/// [`SampledDesign::Dare`] the change is made on the ZOH-sampled pair
/// (`A_d' = A_d − B_dF`, `Q_d' = Q'dt`, `R_d = R dt`, the rectangle rule
/// of [`SampledDesign::Dare`] with `N_d = N dt`), which is exact for that
/// sampled cost. The sampled check `ρ(A_d − B_dK) < 1` and the diagnostics
/// are on the original `(A, B)` with the total `K`. `N = 0` is exactly
/// [`lqr_sampled`].
pub fn lqr_sampled_cross(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n: &DMatrix<f64>,
    dt: f64,
    method: SampledDesign,
) -> Result<SampledLqr, LinalgError> {
    check_shape("N", n, (a.nrows(), b.ncols()))?;
    if n.iter().all(|&x| x == 0.0) {
        return lqr_sampled(a, b, q, r, dt, method);
    }
    let chol = r
        .clone()
        .cholesky()
        .ok_or_else(|| LinalgError::NoStabilizingSolution("R is not positive definite".into()))?;
    let f = chol.solve(&n.transpose());
    let qp = q - n * &f;
    let qp = (&qp + qp.transpose()) * 0.5;
    let (a_d, b_d) = zoh(a, b, dt)?;
    let (k, x, residual_rel, continuous, cond_a) = match method {
        SampledDesign::ContinuousChecked => {
            let ap = a - b * &f;
            let d = lqr_continuous(&ap, b, &qp, r)?;
            let k = &d.k + &f;
            let eig = eigenvalues("A − BK", &(a - b * &k))?;
            let (cond_a, cond_a_nonzero) = condition_numbers(a)?;
            let full = LqrDesign {
                closed_loop_max_real: eig.iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max),
                fastest_pole: eig.iter().map(|l| l.norm()).fold(0.0, f64::max),
                closed_loop_eigenvalues: eig,
                k: k.clone(),
                x: d.x.clone(),
                cond_a,
                cond_a_nonzero,
                residual_rel: d.residual_rel,
            };
            (k, d.x, d.residual_rel, Some(full), cond_a)
        }
        SampledDesign::Dare => {
            let adp = &a_d - &b_d * &f;
            let sol = solve_dare(&adp, &b_d, &(&qp * dt), &(r * dt))?;
            (&sol.k + &f, sol.x, sol.residual_rel, None, condition_numbers(a)?.0)
        }
    };
    sampled_checked(
        a,
        b,
        a_d,
        b_d,
        dt,
        method,
        SampledGain {
            k,
            x,
            residual_rel,
            continuous,
            cond_a,
        },
    )
}

/// A sampled design's gain before its check: what [`lqr_sampled`] and
/// [`lqr_sampled_cross`] hand to [`sampled_checked`].
struct SampledGain {
    k: DMatrix<f64>,
    x: DMatrix<f64>,
    residual_rel: f64,
    continuous: Option<LqrDesign>,
    cond_a: f64,
}

/// The sampled check `ρ(A_d − B_dK) < 1` ([`LinalgError::SampledUnstable`]
/// otherwise) and the fastest closed-loop pole of `(A, B)` with the total
/// gain, shared by both sampled designs.
fn sampled_checked(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    a_d: DMatrix<f64>,
    b_d: DMatrix<f64>,
    dt: f64,
    method: SampledDesign,
    g: SampledGain,
) -> Result<SampledLqr, LinalgError> {
    let SampledGain {
        k,
        x,
        residual_rel,
        continuous,
        cond_a,
    } = g;
    let rho = spectral_radius(&(&a_d - &b_d * &k))?;
    if !(rho < 1.0) {
        return Err(LinalgError::SampledUnstable { spectral_radius: rho });
    }
    let fastest = match &continuous {
        Some(d) => d.fastest_pole,
        None => eigenvalues("A − BK", &(a - b * &k))?
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max),
    };
    Ok(SampledLqr {
        method,
        dt,
        k,
        x,
        a_d,
        b_d,
        spectral_radius: rho,
        residual_rel,
        continuous,
        fastest_pole_dt: fastest * dt,
        cond_a,
    })
}

/// `(σ_max/σ_min, σ_max/σ_min,nonzero)` of a square matrix by the Jacobi
/// SVD ([`super::svd`]); see [`LqrDesign::cond_a_nonzero`] for the second.
pub fn condition_numbers(a: &DMatrix<f64>) -> Result<(f64, f64), LinalgError> {
    let n = check_square("A", a)?;
    let sv = singular_values(a)?;
    let smax = sv[0];
    let smin = sv[n - 1];
    let cond = if smin > 0.0 { smax / smin } else { f64::INFINITY };
    let floor = n as f64 * f64::EPSILON * smax;
    let smin_nz = sv.iter().copied().filter(|&s| s > floor).fold(f64::INFINITY, f64::min);
    let cond_nz = if smin_nz.is_finite() && smax > 0.0 {
        smax / smin_nz
    } else {
        f64::INFINITY
    };
    Ok((cond, cond_nz))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::*;

    #[test]
    fn lqr_sampled_cross_term() {
        // A random unstable plant and a cost ‖Cx + Du‖² + xᵀQx + uᵀRu.
        let mut g = rng(7);
        let (n, m, p) = (6, 2, 3);
        let a = rand_mat(&mut g, n, n);
        let b = rand_mat(&mut g, n, m);
        let c = rand_mat(&mut g, p, n);
        let d = rand_mat(&mut g, p, m);
        let q0 = DMatrix::identity(n, n);
        let r0 = DMatrix::identity(m, m) * 0.5;
        let q = &q0 + c.transpose() * &c;
        let r = &r0 + d.transpose() * &d;
        let nx = c.transpose() * &d;
        let dt = 1e-3;
        let s = lqr_sampled_cross(&a, &b, &q, &r, &nx, dt, SampledDesign::ContinuousChecked).unwrap();
        // The CARE with a cross term: AᵀX + XA − (XB + N)R⁻¹(BᵀX + Nᵀ) + Q = 0,
        // K = R⁻¹(BᵀX + Nᵀ).
        let x = &s.x;
        let xb_n = x * &b + &nx;
        let rinv = r.clone().try_inverse().unwrap();
        let res = a.transpose() * x + x * &a - &xb_n * &rinv * xb_n.transpose() + &q;
        println!(
            "cross CARE residual {:.3e}, ρ {:.6}",
            res.norm() / q.norm(),
            s.spectral_radius
        );
        assert!(res.norm() < 1e-9 * (q.norm() + x.norm()), "{}", res.norm());
        assert!((&s.k - &rinv * xb_n.transpose()).norm() < 1e-9 * s.k.norm());
        let cl = s.continuous.as_ref().unwrap();
        assert!(cl.closed_loop_max_real < 0.0 && s.spectral_radius < 1.0);
        assert_eq!(cl.k, s.k);
        // Dropping N changes the gain (the test can tell the two apart).
        let s0 = lqr_sampled(&a, &b, &q, &r, dt, SampledDesign::ContinuousChecked).unwrap();
        assert!((&s.k - &s0.k).norm() > 1e-3 * s.k.norm());
        // N = 0 is exactly lqr_sampled.
        let z = lqr_sampled_cross(&a, &b, &q, &r, &(&nx * 0.0), dt, SampledDesign::ContinuousChecked).unwrap();
        assert_eq!(z.k, s0.k);
        // The discrete design with N_d = N dt satisfies the DARE with a cross term:
        // X = A_dᵀXA_d − (A_dᵀXB_d + N_d)(R_d + B_dᵀXB_d)⁻¹(B_dᵀXA_d + N_dᵀ) + Q_d.
        let sd = lqr_sampled_cross(&a, &b, &q, &r, &nx, dt, SampledDesign::Dare).unwrap();
        let (ad, bd, xd) = (&sd.a_d, &sd.b_d, &sd.x);
        let g1 = ad.transpose() * xd * bd + &nx * dt;
        let h = (&r * dt + bd.transpose() * xd * bd).try_inverse().unwrap();
        let resd = ad.transpose() * xd * ad - &g1 * &h * g1.transpose() + &q * dt - xd;
        println!(
            "cross DARE residual {:.3e}, ‖K_d − K_c‖/‖K_c‖ {:.3e}",
            resd.norm() / xd.norm(),
            (&sd.k - &s.k).norm() / s.k.norm()
        );
        assert!(resd.norm() < 1e-9 * xd.norm(), "{}", resd.norm());
        assert!((&sd.k - &h * g1.transpose()).norm() < 1e-8 * sd.k.norm());
        assert!((&sd.k - &s.k).norm() < 1e-2 * s.k.norm());
        assert!(lqr_sampled_cross(&a, &b, &q, &r, &DMatrix::zeros(n, m + 1), dt, SampledDesign::Dare).is_err());
    }

    #[test]
    fn lqr_double_integrator_poles() {
        // X = [[√3, 1], [1, √3]], K = [1, √3]: poles −√3/2 ± i/2, |λ| = 1.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let d = lqr_continuous(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap();
        let s3 = 3f64.sqrt();
        assert!(
            (d.k[(0, 0)] - 1.0).abs() < 1e-14 && (d.k[(0, 1)] - s3).abs() < 1e-14,
            "{}",
            d.k
        );
        assert!((d.closed_loop_max_real + s3 / 2.0).abs() < 1e-14);
        assert!((d.fastest_pole - 1.0).abs() < 1e-14);
        assert!(d.cond_a.is_infinite());
        assert!((d.cond_a_nonzero - 1.0).abs() < 1e-15);
    }

    #[test]
    fn lqr_continuous_ill_conditioned_sizes() {
        let mut g = rng(61);
        for &n in &[10usize, 40, 110] {
            // A = U diag(±1e-6 … ±1e4) Uᵀ: cond(A) = 1e10 exactly.
            let mags: Vec<f64> = (0..n)
                .map(|k| 10f64.powf(-6.0 + 10.0 * k as f64 / (n - 1) as f64))
                .collect();
            let diag: Vec<f64> = mags
                .iter()
                .enumerate()
                .map(|(k, &m)| if k % 3 == 0 { m } else { -m })
                .collect();
            let u = rand_orth(&mut g, n);
            let a = &u * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(diag)) * u.transpose();
            let b = rand_mat(&mut g, n, n / 5);
            let q = DMatrix::identity(n, n);
            let r = DMatrix::identity(n / 5, n / 5);
            let d = lqr_continuous(&a, &b, &q, &r).unwrap();
            assert!(d.residual_rel < 1e-9, "n={n}: {:e}", d.residual_rel);
            assert!(d.closed_loop_max_real < 0.0);
            assert!((d.cond_a / 1e10 - 1.0).abs() < 1e-3, "n={n}: cond {:e}", d.cond_a);
            assert!(d.fastest_pole >= 1e4 * 0.999, "n={n}: fastest {:e}", d.fastest_pole);
        }
    }

    #[test]
    fn lqr_sampled_methods() {
        let mut g = rng(62);
        let n = 8;
        let a = with_spectrum(&mut g, &[2.0, 0.5, -1.0, -3.0], &[(0.2, 3.0), (-0.5, 1.0)]);
        let b = rand_mat(&mut g, n, 2);
        let q = DMatrix::identity(n, n) * 100.0;
        let r = DMatrix::identity(2, 2) * 0.01;
        // Fine sampling: both designs stable and close to each other.
        let c = lqr_sampled(&a, &b, &q, &r, 1e-4, SampledDesign::ContinuousChecked).unwrap();
        let d = lqr_sampled(&a, &b, &q, &r, 1e-4, SampledDesign::Dare).unwrap();
        assert!(c.spectral_radius < 1.0 && d.spectral_radius < 1.0);
        assert!(c.residual_rel < 1e-9 && d.residual_rel < 1e-9);
        assert!(
            (&c.k - &d.k).norm() < 0.05 * c.k.norm(),
            "{:e}",
            (&c.k - &d.k).norm() / c.k.norm()
        );
        // Coarse sampling of the fast continuous design: the continuous gain
        // destabilizes the sampled loop, the DARE gain does not.
        let fast = c.continuous.as_ref().unwrap().fastest_pole;
        let dt = 3.0 / fast;
        match lqr_sampled(&a, &b, &q, &r, dt, SampledDesign::ContinuousChecked) {
            Err(LinalgError::SampledUnstable { spectral_radius }) => {
                assert!(spectral_radius >= 1.0)
            }
            other => panic!("expected SampledUnstable, got {other:?}"),
        }
        let d = lqr_sampled(&a, &b, &q, &r, dt, SampledDesign::Dare).unwrap();
        assert!(d.spectral_radius < 1.0);
        assert!(lqr_sampled(&a, &b, &q, &r, -1.0, SampledDesign::Dare).is_err());
    }

    #[test]
    fn lqr_reduced_robot_model() {
        let mut g = rng(63);
        let (ndof, nc) = (20, 12);
        let (a, b) = robot_like(&mut g, ndof, nc);
        let n = 2 * ndof;
        let q = DMatrix::identity(n, n);
        let r = DMatrix::identity(ndof - 6, ndof - 6) * 0.1;
        // The full pair has uncontrollable zero modes: no stabilizing CARE solution.
        let full = lqr_continuous(&a, &b, &q, &r);
        assert!(
            matches!(
                full,
                Err(LinalgError::NoStabilizingSolution(_)) | Err(LinalgError::NotConverged { .. })
            ),
            "{full:?}"
        );
        let d = lqr_continuous_reduced(&a, &b, &q, &r, RankTolerance::Default).unwrap();
        assert_eq!(d.realization.rank, 2 * (ndof - nc));
        assert!(d.reduced.residual_rel < 1e-9, "{:e}", d.reduced.residual_rel);
        assert!(d.reduced.closed_loop_max_real < 0.0);
        assert_eq!(d.k.shape(), (ndof - 6, n));
        // No feedback on the constraint directions.
        assert!((&d.k * &d.realization.complement).norm() < 1e-12 * d.k.norm());
        // The full closed loop: reduced poles plus the untouched zero modes.
        let ev = eigenvalues("A − BK", &(&a - &b * &d.k)).unwrap();
        let stable = ev.iter().filter(|l| l.re < -1e-6).count();
        assert_eq!(stable, d.realization.rank);
        assert!(d.reduced.cond_a.is_finite() && d.reduced.cond_a_nonzero.is_finite());
    }

    #[test]
    fn lqr_condition_numbers() {
        let a = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1e3, -2.0, 0.0, 1e-3]));
        let (c, cnz) = condition_numbers(&a).unwrap();
        assert!(c.is_infinite());
        assert!((cnz - 1e6).abs() < 1e-6);
        assert!(condition_numbers(&DMatrix::zeros(2, 3)).is_err());
    }
}
