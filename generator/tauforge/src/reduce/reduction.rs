//! The reduced inertia and the state and input maps (Yamane 2012 §III;
//! lecture 6, slides "Kinetic Energy of the Constrained System",
//! "Approximating Kinetic Energy" and "Input Mapping").
//!
//! `Φ₀ = Φ(θ₀) = M⁻¹ − M⁻¹J_cᵀ(J_cM⁻¹J_cᵀ)⁻¹J_cM⁻¹` is symmetric positive
//! semidefinite, so its SVD is its eigendecomposition `Φ₀ = UΣUᵀ`
//! (computed by the one-sided Jacobi SVD of
//! [`tauforge_linalg::svd::left_singular`]; nalgebra 0.33's SVD is not used,
//! see there). Its `NV − l` zero singular values come from the constraints:
//! `Φ₀J_cᵀ = 0`, so `null(Φ₀) = range(J_cᵀ)` and `range(Φ₀) = null(J_c)`.
//!
//! **The metric.** With `Z` an orthonormal basis of `null(J_c)`, the
//! constrained dynamics are `θ̈ = Z(ZᵀMZ)⁻¹Zᵀ·(generalized force)`, so
//! `Φ₀ = Z(ZᵀMZ)⁻¹Zᵀ` and its pseudo-inverse is
//! `Φ̄₀⁻¹ = ŪΣ̄⁻¹Ūᵀ = PMP` with `P = ZZᵀ` (lecture: "Inertia matrix
//! `Φ̄₀⁻¹ = ŪΣ̄⁻¹Ūᵀ`"). For constraint-consistent velocities
//! (`J_cθ̇ = 0`, i.e. `θ̇ = Pθ̇`) the lecture's kinetic energy
//! `T = ½θ̇ᵀΦ̄₀⁻¹θ̇` is therefore the physical `½θ̇ᵀM(θ₀)θ̇`, and for
//! `θ̇ = Ūq̇` in the span of the kept modes it is exactly
//! `T̂ = ½q̇ᵀM̂q̇`, `M̂ = Σ̂⁻¹` (tested against the mass matrix of the CRBA).
//!
//! **Which modes.** The `k` directions with the largest `1/σ` (the smallest
//! non-zero `σ`): they carry the most kinetic energy per unit velocity.
//! Columns of `Ū` are ordered by descending `1/σ`, so `Ū_1` is the
//! lecture's "1st singular vector".
//!
//! **Kinetic-energy share.** `share(k) = Σ_{i≤k} 1/σ_i / Σ_{i≤l} 1/σ_i
//! = tr(M̂) / tr(Φ̄₀⁻¹)`: the fraction of the expected kinetic energy of an
//! isotropic random constraint-consistent velocity (`E[θ̇θ̇ᵀ] = P`, so
//! `E[T] = ½tr(PMP)`) that the `k` kept modes carry.
//!
//! **Maps.** `q = ŪᵀΔθ`, `q̇ = ŪᵀΔθ̇` with `Δθ = q ⊖ q₀` the one chart of
//! the linearization, the tick and the simulator
//! (`tauforge_runtime::control::difference`), and `u = ŪᵀSᵀΔτ`, which
//! preserves power: `q̇ᵀu = (Ūq̇)ᵀSᵀΔτ` (lecture slide "Input Mapping").

use super::{check_len, ReduceError};
use crate::control::linearize::layout;
use crate::control::linearize::{Linearization, PHI_RTOL};
use crate::model::Model;
use nalgebra::{DMatrix, DVector};
use tauforge_linalg::svd::left_singular;
use tauforge_runtime::control::Coord;

/// A `k`-DoF reduction of the constrained dynamics at `θ₀`.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct Reduction {
    /// Reduced DoF `k`.
    pub k: usize,
    /// `NV`.
    pub nv: usize,
    /// Actuated joints `NV − 6`.
    pub nu: usize,
    /// `l = rank(Φ₀)` (checked against `NV − rank(J_c)`).
    pub rank: usize,
    /// All `NV` singular values of `Φ₀`, descending (the last `NV − l` are
    /// the constraint zeros).
    pub sigma: Vec<f64>,
    /// The rank threshold used: `σ > threshold` is non-zero.
    pub threshold: f64,
    /// The `l` non-zero singular values, ascending (largest `1/σ` first):
    /// `modal_sigma[i]` belongs to column `i` of [`Self::modes`].
    pub modal_sigma: Vec<f64>,
    /// All `l` non-zero directions (NV × l), ordered as `modal_sigma`.
    pub modes: DMatrix<f64>,
    /// `Ū` (NV × k): the first `k` columns of `modes`, orthonormal.
    pub u_bar: DMatrix<f64>,
    /// `M̂ = Σ̂⁻¹` (k × k, diagonal).
    pub m_hat: DMatrix<f64>,
    /// The input map `ŪᵀSᵀ` (k × NU): `u = ŪᵀSᵀΔτ`.
    pub input_map: DMatrix<f64>,
    /// Kinetic-energy share of the `k` modes (see the module doc).
    pub ke_share: f64,
    /// The nominal configuration `q₀` (NQ).
    pub q0: Vec<f64>,
    /// The configuration layout for `difference`.
    pub layout: Vec<Coord>,
}

/// Reduces the linearization `lin` about `q0` (dim NQ) to `k` DoF.
///
/// Rank threshold: `σ > PHI_RTOL·NV·σ_max`
/// ([`crate::control::linearize::PHI_RTOL`], the same scale-aware rule as
/// the kinetic-energy projection: the constraint zeros of `Φ₀` sit at
/// rounding level `≈ u·cond(M)·σ_max`, the smallest physical one at
/// `≈ 1e-5·σ_max` for humanoid38). The count must equal
/// `lin.phi0_rank_expected = NV − rank(J_c)`, else
/// [`ReduceError::AmbiguousRank`]. `k` must be in `1..=l`.
pub fn reduce(model: &Model, q0: &[f64], lin: &Linearization, k: usize) -> Result<Reduction, ReduceError> {
    let nv = model.nv;
    if nv < 6 {
        return Err(ReduceError::InvalidArgument(
            "the model needs a floating base (NV ≥ 6)".into(),
        ));
    }
    check_len("q0", q0, model.nq)?;
    if lin.phi0.shape() != (nv, nv) {
        return Err(ReduceError::Length {
            what: "Φ₀ rows",
            expected: nv,
            got: lin.phi0.nrows(),
        });
    }
    let nu = nv - 6;
    let (sigma, u) = left_singular(&lin.phi0)?;
    let smax = sigma.first().copied().unwrap_or(0.0);
    let threshold = PHI_RTOL * nv as f64 * smax;
    let rank = sigma.iter().filter(|&&s| s > threshold).count();
    if rank != lin.phi0_rank_expected {
        return Err(ReduceError::AmbiguousRank {
            by_threshold: rank,
            expected: lin.phi0_rank_expected,
        });
    }
    if k == 0 || k > rank {
        return Err(ReduceError::BadDimension { k, rank });
    }
    // Non-zero directions, smallest σ (largest 1/σ) first.
    let order: Vec<usize> = (0..rank).rev().collect();
    let modal_sigma: Vec<f64> = order.iter().map(|&i| sigma[i]).collect();
    let cols: Vec<DVector<f64>> = order.iter().map(|&i| u.column(i).clone_owned()).collect();
    let modes = DMatrix::from_columns(&cols);
    let u_bar = modes.columns(0, k).clone_owned();
    let m_hat = DMatrix::from_diagonal(&DVector::from_iterator(k, modal_sigma[..k].iter().map(|s| 1.0 / s)));
    let input_map = u_bar.rows(6, nu).transpose();
    let ke_share = share(&modal_sigma, k);
    Ok(Reduction {
        k,
        nv,
        nu,
        rank,
        sigma,
        threshold,
        modal_sigma,
        modes,
        u_bar,
        m_hat,
        input_map,
        ke_share,
        q0: q0.to_vec(),
        layout: layout(model),
    })
}

/// `Σ_{i≤k} 1/σ_i / Σ 1/σ_i` for `modal` ascending.
fn share(modal: &[f64], k: usize) -> f64 {
    let total: f64 = modal.iter().map(|s| 1.0 / s).sum();
    let kept: f64 = modal.iter().take(k).map(|s| 1.0 / s).sum();
    kept / total
}

impl Reduction {
    /// Kinetic-energy share of the first `j` modes (`j ≤ l`; see the module
    /// doc); [`Self::ke_share`] is `ke_share_of(k)`.
    pub fn ke_share_of(&self, j: usize) -> f64 {
        share(&self.modal_sigma, j.min(self.rank))
    }

    /// `Δθ = q ⊖ q₀` (dim NV) in the runtime's chart.
    pub fn delta(&self, q: &[f64]) -> Result<DVector<f64>, ReduceError> {
        check_len("q", q, self.q0.len())?;
        let mut out = vec![0.0; self.nv];
        tauforge_runtime::control::difference(&self.layout, &self.q0, q, &mut out)
            .map_err(|e| ReduceError::InvalidArgument(format!("q ⊖ q0: {e}")))?;
        Ok(DVector::from_vec(out))
    }

    /// The reduced state `(q̂, q̂̇) = (ŪᵀΔθ, ŪᵀΔθ̇)` of a robot state
    /// `(q, v)` (dims NQ, NV; `Δθ̇ = v`, the nominal velocity being zero).
    pub fn state(&self, q: &[f64], v: &[f64]) -> Result<(DVector<f64>, DVector<f64>), ReduceError> {
        check_len("v", v, self.nv)?;
        let dq = self.delta(q)?;
        let vt = DVector::from_column_slice(v);
        Ok((self.u_bar.tr_mul(&dq), self.u_bar.tr_mul(&vt)))
    }

    /// The reduced input `u = ŪᵀSᵀΔτ` of a torque change `Δτ` (dim NU).
    pub fn input(&self, dtau: &[f64]) -> Result<DVector<f64>, ReduceError> {
        check_len("Δτ", dtau, self.nu)?;
        Ok(&self.input_map * DVector::from_column_slice(dtau))
    }

    /// `Ūq` (dim NV): a reduced coordinate vector lifted to `Δθ` (or a
    /// reduced velocity to `Δθ̇`).
    pub fn lift(&self, q: &DVector<f64>) -> Result<DVector<f64>, ReduceError> {
        if q.len() != self.k {
            return Err(ReduceError::Length {
                what: "reduced vector",
                expected: self.k,
                got: q.len(),
            });
        }
        Ok(&self.u_bar * q)
    }

    /// The reduced kinetic energy `T̂ = ½q̇ᵀM̂q̇`.
    pub fn kinetic_energy(&self, qdot: &DVector<f64>) -> Result<f64, ReduceError> {
        if qdot.len() != self.k {
            return Err(ReduceError::Length {
                what: "reduced velocity",
                expected: self.k,
                got: qdot.len(),
            });
        }
        Ok(0.5 * qdot.dot(&(&self.m_hat * qdot)))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::control::linearize::tests::double_support;
    use crate::control::linearize::{linearize, static_feedforward, DEFAULT_EPSILON};
    use crate::engine::constrained::constrained_dynamics;
    use crate::engine::contact::Contact;
    use crate::engine::data::Data;

    /// humanoid38 in double support: model, q0, contacts, τ0, linearization.
    pub(crate) fn setup() -> (Model, Vec<f64>, Vec<Contact>, Vec<f64>, Linearization) {
        let (model, q0, contacts) = double_support();
        let mut data = Data::<f64>::new(&model);
        let ff = static_feedforward(&model, &mut data, &q0, &contacts).unwrap();
        let tau0: Vec<f64> = ff.tau.iter().copied().collect();
        let v0 = vec![0.0; model.nv];
        let lin = linearize(&model, &mut data, &q0, &v0, &tau0, &contacts, DEFAULT_EPSILON).unwrap();
        (model, q0, contacts, tau0, lin)
    }

    /// A deterministic pseudo-random vector in [−1, 1].
    pub(crate) fn pseudo_random(n: usize, seed: u64) -> DVector<f64> {
        DVector::from_fn(n, |i, _| {
            ((i as f64 + 1.0) * (0.754_877_666 * seed as f64 + 0.569_840_291)).sin()
        })
    }

    #[test]
    fn reduction_orthonormal_energy_power_humanoid38() {
        let (model, q0, contacts, _, lin) = setup();
        let nv = model.nv;
        let mut data = Data::<f64>::new(&model);
        let cd = constrained_dynamics(&model, &mut data, &q0, &vec![0.0; nv], &contacts).unwrap();
        let full = reduce(&model, &q0, &lin, lin.phi0_rank_expected).unwrap();
        println!(
            "Φ0: NV {nv}, rank {} (threshold {:.3e}); σ descending: {:?}",
            full.rank,
            full.threshold,
            full.sigma.iter().map(|s| format!("{s:.4e}")).collect::<Vec<_>>()
        );
        println!(
            "modal 1/σ (largest first, = M̂ diagonal): {:?}",
            full.modal_sigma
                .iter()
                .map(|s| format!("{:.4e}", 1.0 / s))
                .collect::<Vec<_>>()
        );
        for j in [1, 2, 3, 5, 10, full.rank] {
            println!("KE share of {j} modes: {:.4}", full.ke_share_of(j));
        }
        assert_eq!(full.rank, nv - cd.rank);
        assert!((full.ke_share_of(full.rank) - 1.0).abs() < 1e-12);
        for k in [2, 5] {
            let red = reduce(&model, &q0, &lin, k).unwrap();
            println!("k = {k}: KE share {:.4}", red.ke_share);
            let u = &red.u_bar;
            assert_eq!(u.shape(), (nv, k));
            // Ū is orthonormal.
            let e = (u.transpose() * u - DMatrix::identity(k, k)).amax();
            assert!(e < 1e-12, "ŪᵀŪ − I = {e:e}");
            // Ū lies in null(J_c): its velocities keep the contacts.
            let jc_u = (&cd.jc * u).amax();
            assert!(jc_u < 1e-9 * cd.jc.amax(), "J_c Ū = {jc_u:e}");
            // Ū_i are eigenvectors of Φ₀ with the smallest σ.
            let res =
                (&lin.phi0 * u - u * DMatrix::from_diagonal(&DVector::from_column_slice(&red.modal_sigma[..k]))).amax();
            assert!(res < 1e-9 * lin.phi0.amax(), "Φ₀Ū − ŪΣ̂ = {res:e}");
            assert!(red.modal_sigma.windows(2).all(|w| w[0] <= w[1]));
            assert!(red.ke_share > 0.0 && red.ke_share < 1.0);
            for s in 0..4u64 {
                let qd = pseudo_random(k, s + 1);
                let thd = red.lift(&qd).unwrap();
                // Reduced KE vs the full ½θ̇ᵀMθ̇ with the CRBA mass matrix.
                let t_hat = red.kinetic_energy(&qd).unwrap();
                let t_full = 0.5 * thd.dot(&(&cd.mass_matrix * &thd));
                assert!((t_hat - t_full).abs() < 1e-9 * t_full, "T̂ = {t_hat}, T = {t_full}");
                // Power: u·q̇ = Δτᵀ S Δθ̇ for any Δτ.
                let dtau = pseudo_random(red.nu, 100 + s) * 10.0;
                let u_red = red.input(dtau.as_slice()).unwrap();
                let p_red = u_red.dot(&qd);
                let p_full = dtau.dot(&thd.rows(6, red.nu));
                assert!(
                    (p_red - p_full).abs() < 1e-12 * dtau.norm() * thd.norm(),
                    "{p_red} vs {p_full}"
                );
                // The state map inverts the lift on span(Ū).
                let mut q = vec![0.0; model.nq];
                let small = &thd * 1e-3;
                tauforge_runtime::control::integrate_chart(&red.layout, &q0, small.as_slice(), &mut q).unwrap();
                let (qr, vr) = red.state(&q, thd.as_slice()).unwrap();
                assert!((qr - &qd * 1e-3).amax() < 1e-12);
                assert!((vr - &qd).amax() < 1e-12);
            }
        }
        // The KE share grows with k.
        assert!(full.ke_share_of(2) < full.ke_share_of(5));
        // Bad input.
        assert!(matches!(
            reduce(&model, &q0, &lin, 0),
            Err(ReduceError::BadDimension { .. })
        ));
        assert!(reduce(&model, &q0, &lin, full.rank + 1).is_err());
        assert!(reduce(&model, &q0[1..], &lin, 2).is_err());
        let mut bad = lin.clone();
        bad.phi0_rank_expected += 1;
        assert!(matches!(
            reduce(&model, &q0, &bad, 2),
            Err(ReduceError::AmbiguousRank { .. })
        ));
        let red = reduce(&model, &q0, &lin, 2).unwrap();
        assert!(red.input(&[1.0]).is_err());
        assert!(red.state(&q0, &[0.0]).is_err());
        assert!(red.kinetic_energy(&DVector::zeros(3)).is_err());
    }
}
