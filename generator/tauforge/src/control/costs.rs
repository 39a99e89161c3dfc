//! LQR state costs (Mason, Righetti & Schaal 2014, §II-D).
//!
//! - [`task_space_cost`]: a cost `x̂ᵀQ̂x̂` on task variables `x̂ = Tx`
//!   becomes `Q = TᵀQ̂T` on the state (eqs. (17)–(18)).
//! - [`momentum_cost`]: the LQR-momentum cost, eqs. (19)–(27): with the
//!   centroidal momentum matrix `A_G = [A_G1; A_G2]` at `θ₀` (rows: linear
//!   momentum, angular momentum about the CoM; [`crate::engine::centroidal`])
//!   and the total mass `m`, `Δx_com = A_G1 Δθ / m` (eq. (21)) and
//!   `h_G = A_G θ̇` (eq. (19)), so
//!
//! ```text
//! Q₁ = A_G1ᵀ Q_com A_G1 / m²        (eq. (23)),  on Δθ
//! Q₂ = A_Gᵀ Q_G A_G                 (eq. (25)),  on Δθ̇
//! Q  = blkdiag(Q₁, Q₂) + Q_R        (eq. (27)).
//! ```
//!
//! The state is `x = [Δθ; Δθ̇]` of [`super::linearize`] (`Δθ = q ⊖ q₀`
//! with the base part in its local axes, `Δθ̇ = v` the engine's
//! generalized velocity), for which `A_G` (defined on `v`) is also the
//! derivative of `m·x_com` along `Δθ`, so eq. (20) holds as written.

use super::linearize::{check_q, floating_base, LinearizeError};
use crate::engine::centroidal::centroidal_momentum_matrix;
use crate::engine::data::Data;
use crate::model::Model;
use nalgebra::{DMatrix, DVector};
use tauforge_linalg::{check_finite, symmetrized, LinalgError};

/// `Q = TᵀQ̂T` (eqs. (17)–(18)) for a task map `T` (k × n) and a symmetric
/// task weight `Q̂` (k × k). The result is exactly symmetric.
pub fn task_space_cost(t: &DMatrix<f64>, q_hat: &DMatrix<f64>) -> Result<DMatrix<f64>, LinalgError> {
    check_finite("T", t)?;
    check_finite("Q̂", q_hat)?;
    tauforge_linalg::check_shape("Q̂", q_hat, (t.nrows(), t.nrows()))?;
    let q_hat = symmetrized("Q̂", q_hat)?;
    let q = t.transpose() * q_hat * t;
    Ok(tauforge_linalg::sym(&q))
}

/// Weights of the LQR-momentum cost ([`momentum_cost`]); all diagonal.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct MomentumWeights {
    /// `Q_com = diag(q_com)` on `Δx_com` (m⁻²), eq. (24).
    pub q_com: [f64; 3],
    /// `Q_G = diag(q_g)` on `h_G = [linear; angular]` momentum, eq. (26).
    pub q_g: [f64; 6],
    /// `Q_R` on the base part of `Δθ` (6 entries: translation, rotation).
    pub reg_base_pos: f64,
    /// `Q_R` on the joint part of `Δθ`.
    pub reg_joint_pos: f64,
    /// `Q_R` on the base part of `Δθ̇`.
    pub reg_base_vel: f64,
    /// `Q_R` on the joint part of `Δθ̇`.
    pub reg_joint_vel: f64,
}

impl Default for MomentumWeights {
    /// `Q_com = diag(1e4, 1e4, 1e3)`, `Q_G = diag(0.1, 0.1, 0.1, 10, 10,
    /// 10)`, `Q_R = diag(100·I, 1e-2·I)` on positions and velocities (base
    /// and joints alike), for `R = I`.
    ///
    /// Rationale (tuned in the push simulator, `tauforge simulate
    /// --controller lqr-momentum --max`, on humanoid38 and talos_reduced in
    /// double support): the horizontal CoM carries the heaviest weight, as
    /// in the paper's experiments (§III): 1 cm of CoM error costs like
    /// 1 N·m of torque (10× more: every push rejects less). `Q_R` on
    /// positions equals the joint-space default (`q_pos = 100`): it is what
    /// holds the posture modes that move neither the CoM nor the momentum,
    /// and with 10 (the earlier default) they decay so slowly that 3 s
    /// after a 4 N·s push ‖θ̇‖∞ was still above the 0.05 rad/s of
    /// "recovered" (humanoid38 push-back 3.9 N·s, talos_reduced push-front
    /// 2.5 N·s; with 100: 18.9 and 15.1 N·s). A larger `Q_R` (300) makes the
    /// posture stiffer and the front pushes worse (humanoid38 8.9 → 8.1
    /// N·s). The angular-momentum weight 10 damps the slow arm swing that
    /// limits the joint-space LQR on talos_reduced's front push; the linear
    /// momentum weight 0.1 (1 before) leaves the CoM free to move with the
    /// push (humanoid38 side 4.9 → 5.6 N·s, front 8.6 → 8.9 N·s at
    /// `Q_R = 100`). The velocity weight bounds the fastest closed-loop
    /// pole, `|λ|_max ≈ σ_max(Φ₀)·√(q_vel,eff/r)` (see
    /// [`super::design::DesignOptions::default`]): the fast modes are the
    /// light distal links, whose momentum is small, so `Q_G` adds little
    /// there and the regularization `1e-2` keeps the 1 kHz loop stable
    /// (`tauforge generate` with `kind = "lqr-momentum"`: humanoid38
    /// `|λ|_max ≈ 210 rad/s`, slowest decay 2.3 s⁻¹; talos_reduced 96 rad/s
    /// and 0.96 s⁻¹).
    fn default() -> Self {
        MomentumWeights {
            q_com: [1e4, 1e4, 1e3],
            q_g: [0.1, 0.1, 0.1, 10.0, 10.0, 10.0],
            reg_base_pos: 100.0,
            reg_joint_pos: 100.0,
            reg_base_vel: 1e-2,
            reg_joint_vel: 1e-2,
        }
    }
}

impl MomentumWeights {
    /// Fails unless every weight is finite and `≥ 0`.
    pub fn validate(&self) -> Result<(), LinearizeError> {
        let named = self
            .q_com
            .iter()
            .map(|&w| ("q_com", w))
            .chain(self.q_g.iter().map(|&w| ("q_g", w)))
            .chain([
                ("reg_base_pos", self.reg_base_pos),
                ("reg_joint_pos", self.reg_joint_pos),
                ("reg_base_vel", self.reg_base_vel),
                ("reg_joint_vel", self.reg_joint_vel),
            ]);
        for (what, w) in named {
            if !(w >= 0.0 && w.is_finite()) {
                return Err(LinearizeError::InvalidArgument(format!(
                    "momentum weight {what} = {w} must be finite and ≥ 0"
                )));
            }
        }
        Ok(())
    }
}

/// The centroidal momentum matrix at `q`: `(A_G (6 × NV, rows [linear;
/// angular about the CoM]), total mass, CoM)`.
pub fn centroidal_momentum(model: &Model, q: &[f64]) -> Result<(DMatrix<f64>, f64, [f64; 3]), LinearizeError> {
    check_q(model, q)?;
    let mut data = Data::<f64>::new(model);
    let ag = centroidal_momentum_matrix(model, &mut data, q);
    let ag = DMatrix::from_row_slice(6, model.nv, ag);
    Ok((ag, data.mass, data.com))
}

/// Result of [`momentum_cost`].
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct MomentumCost {
    /// `Q = blkdiag(Q₁, Q₂) + Q_R` (2NV × 2NV), eq. (27).
    pub q: DMatrix<f64>,
    /// `Q₁ = A_G1ᵀ Q_com A_G1 / m²` (NV × NV), eq. (23).
    pub q1: DMatrix<f64>,
    /// `Q₂ = A_Gᵀ Q_G A_G` (NV × NV), eq. (25).
    pub q2: DMatrix<f64>,
    /// The diagonal of `Q_R` (2NV).
    pub q_r: DVector<f64>,
    /// `A_G(θ₀)` (6 × NV).
    pub a_g: DMatrix<f64>,
    /// Total mass `m`.
    pub mass: f64,
    /// CoM at `θ₀`.
    pub com: [f64; 3],
}

impl MomentumCost {
    /// The CoM Jacobian `A_G1 / m` (3 × NV), eq. (21).
    pub fn com_jacobian(&self) -> DMatrix<f64> {
        self.a_g.rows(0, 3) / self.mass
    }
}

/// The LQR-momentum state cost at the static pose `q0` (eqs. (19)–(27),
/// see the module doc). Requires a free-flyer model; weights finite and
/// `≥ 0` (the input weight `R > 0` is checked by the design).
pub fn momentum_cost(model: &Model, q0: &[f64], w: &MomentumWeights) -> Result<MomentumCost, LinearizeError> {
    floating_base(model)?;
    w.validate()?;
    let (a_g, mass, com) = centroidal_momentum(model, q0)?;
    if !(mass > 0.0 && mass.is_finite()) {
        return Err(LinearizeError::InvalidArgument(format!(
            "total mass {mass} must be positive"
        )));
    }
    let nv = model.nv;
    let qcom = DMatrix::from_diagonal(&DVector::from_column_slice(&w.q_com));
    let qg = DMatrix::from_diagonal(&DVector::from_column_slice(&w.q_g));
    let ag1 = a_g.rows(0, 3).clone_owned();
    let q1 = task_space_cost(&ag1, &qcom)? / (mass * mass);
    let q2 = task_space_cost(&a_g, &qg)?;
    let mut q_r = DVector::zeros(2 * nv);
    for i in 0..nv {
        let base = i < 6;
        q_r[i] = if base { w.reg_base_pos } else { w.reg_joint_pos };
        q_r[nv + i] = if base { w.reg_base_vel } else { w.reg_joint_vel };
    }
    let mut q = DMatrix::from_diagonal(&q_r);
    {
        let mut b = q.view_mut((0, 0), (nv, nv));
        b += &q1;
    }
    {
        let mut b = q.view_mut((nv, nv), (nv, nv));
        b += &q2;
    }
    Ok(MomentumCost {
        q,
        q1,
        q2,
        q_r,
        a_g,
        mass,
        com,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::linearize::nominal_pose_on_ground;
    use crate::control::linearize::tests::humanoid;
    use crate::engine::com::center_of_mass;
    use crate::engine::configuration::integrate;
    use tauforge_linalg::svd::left_singular;

    #[test]
    fn costs_task_space_and_momentum_humanoid38() {
        // Eq. (17)–(18) on a small example: x̂ = Tx.
        let t = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 0.0, 0.0, 1.0, -1.0]);
        let qh = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]);
        let q = task_space_cost(&t, &qh).unwrap();
        let x = DVector::from_column_slice(&[0.3, -0.7, 1.1]);
        let xh = &t * &x;
        assert!(((x.transpose() * &q * &x)[0] - (xh.transpose() * &qh * &xh)[0]).abs() < 1e-14);
        assert!(task_space_cost(&t, &DMatrix::zeros(3, 3)).is_err());
        assert!(task_space_cost(&t, &DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 1.0])).is_err());

        // A bent pose with a tilted base.
        let (model, l, r) = humanoid();
        let joints: Vec<f64> = (0..model.nq - 7).map(|i| 0.3 * ((i as f64) * 1.7).sin()).collect();
        let q0 = nominal_pose_on_ground(&model, &joints, l, &[r]).unwrap().q;
        let nv = model.nv;
        let c = momentum_cost(&model, &q0, &MomentumWeights::default()).unwrap();
        assert_eq!(c.q.shape(), (2 * nv, 2 * nv));
        assert!((&c.q - c.q.transpose()).amax() == 0.0);
        // PSD (PD with the regularization): smallest eigenvalue ≥ min Q_R.
        let eig = c.q.clone().symmetric_eigen().eigenvalues;
        let emin = eig.min();
        println!(
            "Q eigenvalues in [{emin:.4e}, {:.4e}], mass {:.3}, com {:?}",
            eig.max(),
            c.mass,
            c.com
        );
        assert!(emin >= 1e-2 * (1.0 - 1e-9));
        let e1 = c.q1.clone().symmetric_eigen().eigenvalues;
        assert!(e1.min() > -1e-9 * e1.max());
        // J_com = A_G1/m by central differences of the engine's CoM.
        let jcom = c.com_jacobian();
        let mut data = Data::<f64>::new(&model);
        let eps = 1e-6;
        let mut err: f64 = 0.0;
        for i in 0..nv {
            let mut d = vec![0.0; nv];
            d[i] = eps;
            let cp = center_of_mass(&model, &mut data, &integrate(&model, &q0, &d));
            d[i] = -eps;
            let cm = center_of_mass(&model, &mut data, &integrate(&model, &q0, &d));
            for k in 0..3 {
                err = err.max(((cp[k] - cm[k]) / (2.0 * eps) - jcom[(k, i)]).abs());
            }
        }
        println!("max |J_com(FD) − A_G1/m| = {err:.3e}");
        assert!(err < 1e-7, "{err}");
        // Q₁ annihilates the directions that do not move the CoM.
        let (sv, u) = left_singular(&jcom.transpose()).unwrap();
        assert!(sv[2] > 1e-3);
        let null = u.columns(3, nv - 3);
        let q1n = &c.q1 * null;
        println!("|Q1·null(J_com)|max = {:.3e}", q1n.amax());
        assert!(q1n.amax() < 1e-10 * c.q1.amax());
        // Bad weights.
        let bad = MomentumWeights {
            reg_joint_vel: -1.0,
            ..Default::default()
        };
        assert!(momentum_cost(&model, &q0, &bad).is_err());
        let bad = MomentumWeights {
            q_com: [f64::NAN, 1.0, 1.0],
            ..Default::default()
        };
        assert!(momentum_cost(&model, &q0, &bad).is_err());
        assert!(momentum_cost(&model, &q0[1..], &MomentumWeights::default()).is_err());
    }
}
