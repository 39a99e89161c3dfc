//! Linearization of the contact-constrained dynamics of a floating-base
//! robot about a static pose (Mason, Righetti & Schaal 2014, §II-B/C,
//! eqs. (8)–(14) and appendix eq. (30)).
//!
//! The pipeline, one function per step:
//!
//! 1. [`nominal_pose_on_ground`]: joint angles → a configuration `q₀` whose
//!    anchor sole lies flat on the ground at `z = 0`; the other soles'
//!    distance from flat is reported (no IK).
//! 2. [`static_feedforward`]: the minimum-norm gravity-compensating joint
//!    torques `τ₀` (the paper's `τ₀` for `θ̇₀ = 0`, §II-B).
//! 3. [`linearize`]: `A = [[0, I], [Γ, Λ]]`, `B = [[0], [Φ₀Sᵀ]]` (eq. (12))
//!    by central finite differences on the configuration manifold (eq. (30)).
//! 4. [`kinetic_energy_projection`]: `P = U Î Uᵀ` from `Φ₀ = U Σ Uᵀ` and the
//!    projected `A = [[0, I], [PΓ, PΛ]]` (eqs. (13)–(14)).
//!
//! [`super::design`] chains them with the minimal realization and the LQR.
//!
//! Conventions. The state is `x = [Δθ; Δθ̇]` (dim 2·NV) with
//! `Δθ = q ⊖ q₀ = difference(q₀, q)`, i.e. `q = q₀ ⊕ Δθ = integrate(q₀, Δθ)`
//! (the base part is `log(q₀⁻¹q)` in the base's local axes), and
//! `Δθ̇ = v − v₀` with `v` the engine's generalized velocity (base twist in
//! local axes). At a static pose `d/dt Δθ = J_r⁻¹(Δθ) v = v + O(|Δθ||v|)`,
//! so the top block row `[0, I]` of eq. (12) is exact to first order. The
//! input is `u = Δτ` (dim NV − 6, the actuated joints, `S = [0, I]`).

use crate::engine::configuration::rot_to_quat;
use crate::engine::configuration::{integrate, log_so3};
use crate::engine::constrained::{constrained_dynamics, ConstrainedDynamics, ConstrainedError};
use crate::engine::contact::Contact;
use crate::engine::data::Data;
use crate::engine::kinematics::{forward_kinematics, frame_placement};
use crate::engine::rnea::generalized_gravity;
use crate::engine::spatial::{mul_mv, quat_to_rot, Se3};
use crate::model::{BaseKind, JointKind, Model};
use nalgebra::{DMatrix, DVector};
use tauforge_linalg::svd::left_singular;
use tauforge_linalg::LinalgError;
use tauforge_runtime::control::Coord;

/// The configuration layout of `model` for the runtime, one block per
/// joint with coordinates, in q order.
pub fn layout(model: &Model) -> Vec<Coord> {
    model
        .bodies
        .iter()
        .filter(|b| b.mimic.is_none())
        .map(|b| match b.kind {
            JointKind::FreeFlyer => Coord::FreeFlyer,
            _ => Coord::Scalar,
        })
        .collect()
}

/// Why a linearization or design step failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinearizeError {
    /// The model has no free-flyer base (the pipeline assumes one).
    #[error("the model must have a floating (free-flyer) base as body 0")]
    NotFloatingBase,
    /// A vector argument has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A frame index is out of range.
    #[error("frame index {0} is out of range")]
    BadFrame(usize),
    /// No contacts were given (a floating robot without contact has no
    /// static equilibrium).
    #[error("at least one contact is required")]
    NoContacts,
    /// An argument is non-finite, out of range or inconsistent.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// The contacts cannot balance gravity on the base (`J_c,baseᵀ f = g_base`
    /// has no solution), e.g. a single point contact.
    #[error("no static equilibrium: base-row residual {residual:e} (relative)")]
    NoEquilibrium {
        /// `‖J_c,baseᵀ f − g_base‖ / ‖g‖`.
        residual: f64,
    },
    /// The numerical rank of `Φ₀` is ambiguous: the threshold count and
    /// `NV − rank(J_c)` disagree.
    #[error(
        "rank of Φ₀ is ambiguous: {by_threshold} singular values above the threshold, but NV − rank(J_c) = {expected}"
    )]
    AmbiguousRank {
        /// Count above the threshold.
        by_threshold: usize,
        /// `NV − rank(J_c M⁻¹ J_cᵀ)`.
        expected: usize,
    },
    /// The constrained dynamics failed.
    #[error("constrained dynamics: {0}")]
    Constrained(#[from] ConstrainedError),
    /// A linear-algebra / control routine failed.
    #[error("control: {0}")]
    Control(#[from] LinalgError),
}

/// Distance of a sole frame from lying flat on the ground `z = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatnessError {
    /// Frame index.
    pub frame: usize,
    /// Height of the frame origin above the ground (m).
    pub height: f64,
    /// Angle between the frame's z axis and the world z axis (rad).
    pub tilt: f64,
    /// World position of the frame origin.
    pub position: [f64; 3],
}

/// Result of [`nominal_pose_on_ground`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct NominalPose {
    /// The configuration `q₀` (dim NQ).
    pub q: Vec<f64>,
    /// The frame placed flat on the ground (identity rotation, `z = 0`).
    pub anchor: usize,
    /// How far every other requested frame is from flat on the ground.
    pub others: Vec<FlatnessError>,
}

/// Checks that the model has a free-flyer body 0 with `v` indices 0..6 and
/// returns the number of actuated coordinates `NV − 6`.
pub(crate) fn floating_base(model: &Model) -> Result<usize, LinearizeError> {
    match (model.base, model.bodies.first()) {
        (BaseKind::Floating, Some(b))
            if b.kind == JointKind::FreeFlyer && b.idx_q == 0 && b.idx_v == 0 && model.nv >= 6 =>
        {
            Ok(model.nv - 6)
        }
        _ => Err(LinearizeError::NotFloatingBase),
    }
}

fn check_len(what: &'static str, x: &[f64], expected: usize) -> Result<(), LinearizeError> {
    if x.len() != expected {
        return Err(LinearizeError::Length {
            what,
            expected,
            got: x.len(),
        });
    }
    if !x.iter().all(|v| v.is_finite()) {
        return Err(LinearizeError::InvalidArgument(format!(
            "{what} has a non-finite entry"
        )));
    }
    Ok(())
}

/// Validates a configuration: length NQ, finite, unit base quaternion.
pub(crate) fn check_q(model: &Model, q: &[f64]) -> Result<(), LinearizeError> {
    check_len("q", q, model.nq)?;
    let n = (q[3] * q[3] + q[4] * q[4] + q[5] * q[5] + q[6] * q[6]).sqrt();
    if !((n - 1.0).abs() < 1e-9) {
        return Err(LinearizeError::InvalidArgument(format!(
            "base quaternion has norm {n}, expected 1"
        )));
    }
    Ok(())
}

fn check_contacts(model: &Model, contacts: &[Contact]) -> Result<(), LinearizeError> {
    if contacts.is_empty() {
        return Err(LinearizeError::NoContacts);
    }
    for c in contacts {
        if c.frame() >= model.frames.len() {
            return Err(LinearizeError::BadFrame(c.frame()));
        }
    }
    Ok(())
}

/// Step 1 — the nominal configuration for joint angles `joints` (dim NQ − 7,
/// in `q` order): the base is oriented so that frame `anchor` has identity
/// world rotation (`R_world,base = R_base,anchor(joints)ᵀ`) and lifted so
/// that the anchor's origin is at `z = 0`; the base origin stays above the
/// world origin (`x = y = 0`), so the anchor lies somewhere on the ground
/// plane. The soles of the bundled
/// robots have z up, so this puts the anchor sole flat on the ground at
/// `z = 0`. No IK: the other frames in `others` are only measured
/// ([`FlatnessError`]); for humanoid38 at zero joint angles they are flat
/// too, and the base lands at `(0, 0, 0.890284)` with identity orientation.
pub fn nominal_pose_on_ground(
    model: &Model,
    joints: &[f64],
    anchor: usize,
    others: &[usize],
) -> Result<NominalPose, LinearizeError> {
    floating_base(model)?;
    check_len("joint angles", joints, model.nq - 7)?;
    for &f in std::iter::once(&anchor).chain(others) {
        if f >= model.frames.len() {
            return Err(LinearizeError::BadFrame(f));
        }
    }
    let mut q = model.neutral();
    q[7..].copy_from_slice(joints);
    let mut data = Data::<f64>::new(model);
    forward_kinematics(model, &mut data, &q);
    // With the base at the identity, world = base coordinates.
    let b_m_a = frame_placement(model, &data, anchor);
    // R_base = R_rel⁻¹ makes the anchor's world rotation the identity; the
    // base stays above the world origin and is lifted so the anchor is at z = 0.
    let rot = b_m_a.inv_compose(&Se3::identity()).rot;
    let lever = mul_mv(&rot, &b_m_a.trans);
    let quat = rot_to_quat(&rot);
    q[..3].copy_from_slice(&[0.0, 0.0, -lever[2]]);
    q[3..7].copy_from_slice(&quat);
    forward_kinematics(model, &mut data, &q);
    let others = others
        .iter()
        .map(|&f| {
            let m = frame_placement(model, &data, f);
            // Angle of the frame's z axis (third column) from world z.
            let s = (m.rot[0][2] * m.rot[0][2] + m.rot[1][2] * m.rot[1][2]).sqrt();
            FlatnessError {
                frame: f,
                height: m.trans[2],
                tilt: s.atan2(m.rot[2][2]),
                position: m.trans,
            }
        })
        .collect();
    Ok(NominalPose { q, anchor, others })
}

/// Result of [`static_feedforward`].
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct FeedForward {
    /// `τ₀` (dim NV − 6).
    pub tau: DVector<f64>,
    /// The contact wrench `f` that goes with it (dim m, in the contact
    /// Jacobian's rows: LOCAL for 6-D, world-aligned for 3-D contacts).
    pub force: DVector<f64>,
    /// `‖Sᵀτ₀ + J_cᵀf − g‖ / ‖g‖`.
    pub residual: f64,
    /// `‖Φ₀Sᵀτ₀ + φ₀‖` at `v = 0` (m/s², rad/s²): the constrained
    /// acceleration, zero at an equilibrium.
    pub acceleration: f64,
    /// Dimension of the internal-force space left free by the base rows
    /// (`m − rank J_c,base`), fixed by minimizing `‖τ‖`.
    pub internal_dim: usize,
}

/// Relative singular-value threshold of the small least-squares solves of
/// [`static_feedforward`] (`σ ≤ LSQ_RTOL · σ_max` is zero).
const LSQ_RTOL: f64 = 1e-12;

/// `(pinv(M)·b, rank, basis of the left null space of M)` via the Jacobi
/// SVD: with `UᵀM = [Σ₁V₁ᵀ; 0]`, `pinv(M) b = Σ_k Mᵀu_k (u_kᵀb)/σ_k²`
/// where only `u_k` left of the rank enter; `U`'s remaining columns span
/// `null(Mᵀ)`.
fn lsq(m: &DMatrix<f64>, b: &DVector<f64>) -> Result<(DVector<f64>, usize, DMatrix<f64>), LinearizeError> {
    let (sv, u) = left_singular(m)?;
    let smax = sv.first().copied().unwrap_or(0.0);
    let tol = LSQ_RTOL * smax * (m.nrows().max(m.ncols()) as f64);
    let rank = sv.iter().take(m.nrows().min(m.ncols())).filter(|&&s| s > tol).count();
    let mut x = DVector::zeros(m.ncols());
    let mt = m.transpose();
    for (k, s) in sv.iter().take(rank).enumerate() {
        let uk = u.column(k);
        let coef = uk.dot(b) / (s * s);
        x += &mt * uk * coef;
    }
    let null = u.columns(rank, m.nrows() - rank).clone_owned();
    Ok((x, rank, null))
}

/// Step 2 — feed-forward torques at a static pose (`v = 0`): the
/// minimum-norm `τ` (dim NV − 6) such that `Sᵀτ + J_cᵀf = g(q₀)` for some
/// contact force `f` (the paper's `τ₀`, "gravity compensation", §II-B).
///
/// The choice: split the rows into the base (first 6) and the joints. The
/// base rows do not contain `τ`: `J_bᵀ f = g_b` (`J_b = J_c[:, 0..6]`), so
/// `f = f_p + N z` with `f_p = pinv(J_bᵀ) g_b` and `N` a basis of
/// `null(J_bᵀ)` (the internal forces between the contacts, 6-dim in double
/// support). The joint rows give `τ = g_j − J_jᵀ f`, and `z` is the least
/// squares solution of `min ‖g_j − J_jᵀ f_p − J_jᵀ N z‖` (minimum-norm `z`
/// if `J_jᵀN` is rank deficient). This is the least-squares solution of
/// `[Sᵀ J_cᵀ][τ; f] = g` with the smallest `‖τ‖` — the base rows are
/// satisfied exactly and no weight is put on `f`. Friction cones and
/// unilaterality are not considered (a later slice).
///
/// Errors: [`LinearizeError::NoEquilibrium`] if the base rows cannot be
/// satisfied (relative residual above `1e-9`).
pub fn static_feedforward(
    model: &Model,
    data: &mut Data<f64>,
    q0: &[f64],
    contacts: &[Contact],
) -> Result<FeedForward, LinearizeError> {
    let nu = floating_base(model)?;
    check_q(model, q0)?;
    check_contacts(model, contacts)?;
    let nv = model.nv;
    let zero = vec![0.0; nv];
    let g = DVector::from_column_slice(generalized_gravity(model, data, q0));
    let cd = constrained_dynamics(model, data, q0, &zero, contacts)?;
    let jc = &cd.jc;
    let jb_t = jc.columns(0, 6).transpose(); // 6×m
    let jj_t = jc.columns(6, nu).transpose(); // nu×m
    let g_b = g.rows(0, 6).clone_owned();
    let g_j = g.rows(6, nu).clone_owned();
    let gscale = g.norm().max(f64::MIN_POSITIVE);
    // Left null space of J_b (= null(J_bᵀ)) from the SVD of J_b (m×6).
    let jb = jb_t.transpose();
    let (f_p, _, _) = lsq(&jb_t, &g_b)?;
    let (_, _, null) = lsq(&jb, &DVector::zeros(jb.nrows()))?;
    let base_res = (&jb_t * &f_p - &g_b).norm() / gscale;
    if !(base_res < 1e-9) {
        return Err(LinearizeError::NoEquilibrium { residual: base_res });
    }
    let rhs = &g_j - &jj_t * &f_p;
    let force = if null.ncols() > 0 {
        let jn = &jj_t * &null;
        let (z, _, _) = lsq(&jn, &rhs)?;
        &f_p + &null * z
    } else {
        f_p
    };
    let tau = &g_j - &jj_t * &force;
    let mut st_tau = DVector::zeros(nv);
    st_tau.rows_mut(6, nu).copy_from(&tau);
    let residual = (&st_tau + jc.transpose() * &force - &g).norm() / gscale;
    let acceleration = (&cd.phi_mat * &st_tau + &cd.phi_vec).norm();
    Ok(FeedForward {
        tau,
        force,
        residual,
        acceleration,
        internal_dim: null.ncols(),
    })
}

/// Result of [`linearize`]: eq. (8)–(12).
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct Linearization {
    /// `A = [[0, I], [Γ, Λ]]` (2NV × 2NV), eq. (12).
    pub a: DMatrix<f64>,
    /// `B = [[0], [Φ₀Sᵀ]]` (2NV × (NV − 6)), eq. (12).
    pub b: DMatrix<f64>,
    /// `Γ = ∂(ΦSᵀτ₀ + φ)/∂θ` (NV × NV), eq. (9).
    pub gamma: DMatrix<f64>,
    /// `Λ = ∂φ/∂θ̇` (NV × NV), eq. (10)–(11); zero at a static pose.
    pub lambda: DMatrix<f64>,
    /// `Φ₀ = Φ(θ₀)` (NV × NV), symmetrized.
    pub phi0: DMatrix<f64>,
    /// `NV − rank(J_c M⁻¹ J_cᵀ)`: the expected rank of `Φ₀`.
    pub phi0_rank_expected: usize,
    /// The finite-difference step.
    pub epsilon: f64,
}

/// Default finite-difference step of [`linearize`]. Central differences
/// have truncation error `O(ε²)` and rounding error `O(u/ε)`, balanced near
/// `ε ≈ u^{1/3} ≈ 6e-6`; `1e-4` keeps the rounding part well below the
/// truncation part for the humanoid while the gain still converges to
/// 1e-4 relative (see the `design` tests).
pub const DEFAULT_EPSILON: f64 = 1e-4;

/// Step 3 — the linearization of `θ̈ = f(θ, θ̇, τ) = Φ(θ)Sᵀτ + φ(θ, θ̇)` with
/// the `contacts` held, about `(q0, v0, tau0)` (eq. (8)–(12)), by central
/// differences with step `epsilon` on the manifold (appendix eq. (30)):
///
/// ```text
/// Γ e_i = [f(q₀ ⊕ εe_i, v₀, τ₀) − f(q₀ ⊕ (−εe_i), v₀, τ₀)] / 2ε
/// Λ e_i = [f(q₀, v₀ + εe_i, τ₀) − f(q₀, v₀ − εe_i, τ₀)] / 2ε
/// ```
///
/// where `⊕` is [`integrate`] (for the base, `q·exp(δ)`, the paper's
/// quaternion `⊞` of eq. (30) extended to SE(3)). `B` is exact: `Φ₀Sᵀ`.
/// `Λ` is quadratic-in-`θ̇` terms differentiated (eq. (11)), so at `v₀ = 0`
/// the central difference is zero up to rounding.
pub fn linearize(
    model: &Model,
    data: &mut Data<f64>,
    q0: &[f64],
    v0: &[f64],
    tau0: &[f64],
    contacts: &[Contact],
    epsilon: f64,
) -> Result<Linearization, LinearizeError> {
    let nu = floating_base(model)?;
    check_q(model, q0)?;
    check_len("v0", v0, model.nv)?;
    check_len("tau0", tau0, nu)?;
    check_contacts(model, contacts)?;
    if !(epsilon > 0.0 && epsilon < 0.1) {
        return Err(LinearizeError::InvalidArgument(format!(
            "finite-difference step {epsilon} must be in (0, 0.1)"
        )));
    }
    let nv = model.nv;
    let (gamma, lambda) = central_differences(model, data, q0, v0, contacts, epsilon, nv, |cd| cd.forward(tau0))?;
    let cd0 = constrained_dynamics(model, data, q0, v0, contacts)?;
    let phi0 = (&cd0.phi_mat + cd0.phi_mat.transpose()) * 0.5;
    let n2 = 2 * nv;
    let mut a = DMatrix::zeros(n2, n2);
    a.view_mut((0, nv), (nv, nv)).fill_with_identity();
    a.view_mut((nv, 0), (nv, nv)).copy_from(&gamma);
    a.view_mut((nv, nv), (nv, nv)).copy_from(&lambda);
    let mut b = DMatrix::zeros(n2, nu);
    b.view_mut((nv, 0), (nv, nu)).copy_from(&phi0.columns(6, nu));
    if !(a.iter().chain(b.iter()).all(|x| x.is_finite())) {
        return Err(LinearizeError::Constrained(ConstrainedError::NonFinite));
    }
    Ok(Linearization {
        a,
        b,
        gamma,
        lambda,
        phi0,
        phi0_rank_expected: nv - cd0.rank,
        epsilon,
    })
}

/// Central differences, with step `epsilon`, of `g(constrained dynamics at
/// (q, v))` (`rows` entries) about `(q₀, v₀)`: `(∂g/∂q, ∂g/∂v)`, each
/// `rows × NV`, the `q` directions on the manifold (`q₀ ⊕ ±ε eᵢ`, eq. (30)).
/// Shared by [`linearize`] (`g` = θ̈, eqs. (10)–(11)) and
/// [`super::wrench::linearize_wrench`] (`g` = the contact force).
pub(crate) fn central_differences(
    model: &Model,
    data: &mut Data<f64>,
    q0: &[f64],
    v0: &[f64],
    contacts: &[Contact],
    epsilon: f64,
    rows: usize,
    g: impl Fn(&ConstrainedDynamics) -> DVector<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), LinearizeError> {
    let nv = model.nv;
    let mut d_q = DMatrix::zeros(rows, nv);
    let mut d_v = DMatrix::zeros(rows, nv);
    let mut dq = vec![0.0; nv];
    let mut vp = v0.to_vec();
    let inv2e = 0.5 / epsilon;
    for i in 0..nv {
        dq[i] = epsilon;
        let qp = integrate(model, q0, &dq);
        dq[i] = -epsilon;
        let qm = integrate(model, q0, &dq);
        dq[i] = 0.0;
        let fp = g(&constrained_dynamics(model, data, &qp, v0, contacts)?);
        let fm = g(&constrained_dynamics(model, data, &qm, v0, contacts)?);
        d_q.set_column(i, &((fp - fm) * inv2e));
        vp[i] = v0[i] + epsilon;
        let fp = g(&constrained_dynamics(model, data, q0, &vp, contacts)?);
        vp[i] = v0[i] - epsilon;
        let fm = g(&constrained_dynamics(model, data, q0, &vp, contacts)?);
        vp[i] = v0[i];
        d_v.set_column(i, &((fp - fm) * inv2e));
    }
    Ok((d_q, d_v))
}

/// Result of [`kinetic_energy_projection`]: eqs. (13)–(14).
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct Projection {
    /// `P = U Î Uᵀ` (NV × NV): the orthogonal projector onto `range(Φ₀)`
    /// (= `null(J_c)`), with `PΦ₀ = Φ₀`.
    pub p: DMatrix<f64>,
    /// The projected `A = [[0, I], [PΓ, PΛ]]`, eq. (14).
    pub a: DMatrix<f64>,
    /// `[[0], [PΦ₀Sᵀ]]` (equal to `B` up to rounding, since `PΦ₀ = Φ₀`).
    pub b: DMatrix<f64>,
    /// Singular values of `Φ₀`, descending.
    pub sigma: Vec<f64>,
    /// The threshold used: `σ > threshold` is non-zero.
    pub threshold: f64,
    /// `rank(Φ₀)` = number of ones in `Î`.
    pub rank: usize,
    /// `‖PB − B‖_F / ‖B‖_F`.
    pub b_change: f64,
}

/// Relative threshold for the rank of `Φ₀`: `σ_k > PHI_RTOL · NV · σ_max`
/// is non-zero. `Φ₀`'s zero singular values come from cancellation in
/// `M⁻¹ − J̄_cJ_cM⁻¹` and sit near `u·cond(M)·σ_max`, while its non-zero ones
/// are inverse constrained inertias (humanoid38 in double support: smallest
/// non-zero `1.9e-5·σ_max`, largest zero `5e-16·σ_max`); `1e-10·NV` lies in
/// the gap with margin both ways (the same
/// scale-aware rule as [`crate::engine::constrained::RANK_RTOL`]). The
/// count must agree with `NV − rank(J_c)`, else
/// [`LinearizeError::AmbiguousRank`].
pub const PHI_RTOL: f64 = 1e-10;

/// Step 4 — the kinetic-energy projection (eqs. (13)–(14)): with the SVD
/// `Φ₀ = U Σ Uᵀ` (`Φ₀` symmetric PSD, so its SVD is its eigendecomposition;
/// computed by the one-sided Jacobi SVD of [`tauforge_linalg::svd`]),
/// `P = U Î Uᵀ` where `Î` keeps the singular values above [`PHI_RTOL`].
/// Returns the projected `A = [[0, I], [PΓ, PΛ]]` and `B`.
pub fn kinetic_energy_projection(lin: &Linearization) -> Result<Projection, LinearizeError> {
    let nv = lin.phi0.nrows();
    let (sigma, u) = left_singular(&lin.phi0)?;
    let smax = sigma.first().copied().unwrap_or(0.0);
    let threshold = PHI_RTOL * nv as f64 * smax;
    let rank = sigma.iter().filter(|&&s| s > threshold).count();
    if rank != lin.phi0_rank_expected {
        return Err(LinearizeError::AmbiguousRank {
            by_threshold: rank,
            expected: lin.phi0_rank_expected,
        });
    }
    let u1 = u.columns(0, rank);
    let p = u1 * u1.transpose();
    let mut a = lin.a.clone();
    let pg = &p * &lin.gamma;
    let pl = &p * &lin.lambda;
    a.view_mut((nv, 0), (nv, nv)).copy_from(&pg);
    a.view_mut((nv, nv), (nv, nv)).copy_from(&pl);
    let nu = lin.b.ncols();
    let mut b = DMatrix::zeros(2 * nv, nu);
    let pb = &p * lin.b.rows(nv, nv);
    b.view_mut((nv, 0), (nv, nu)).copy_from(&pb);
    let bn = lin.b.norm().max(f64::MIN_POSITIVE);
    let b_change = (&b - &lin.b).norm() / bn;
    Ok(Projection {
        p,
        a,
        b,
        sigma,
        threshold,
        rank,
        b_change,
    })
}

/// `Δθ = q ⊖ q₀` (dim NV), the position part of the state `x`.
pub fn state_error(model: &Model, q0: &[f64], q: &[f64]) -> Result<Vec<f64>, LinearizeError> {
    check_q(model, q0)?;
    check_q(model, q)?;
    // The one chart ⊖ of the linearization, the tick and the simulator:
    // tauforge_runtime::control::difference (base [R₀ᵀ(p − p₀); log(R₀ᵀR)]).
    // The central differences perturb single coordinates with q·exp(ε·e_i),
    // which coincides with that chart's inverse on single coordinates.
    let layout = layout(model);
    let mut out = vec![0.0; model.nv];
    tauforge_runtime::control::difference(&layout, q0, q, &mut out)
        .map_err(|e| LinearizeError::InvalidArgument(format!("q ⊖ q0: {e}")))?;
    Ok(out)
}

/// World rotation of the base of `q` (for diagnostics).
pub fn base_rotation(q: &[f64]) -> Option<[[f64; 3]; 3]> {
    if q.len() < 7 {
        return None;
    }
    Some(quat_to_rot(q[3], q[4], q[5], q[6]))
}

/// Rotation angle of the base of `q` away from the identity (rad).
pub fn base_tilt(q: &[f64]) -> Option<f64> {
    base_rotation(q).map(|r| {
        let w = log_so3(&r);
        (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt()
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::urdf::{load, LoadOptions};

    pub(crate) fn humanoid() -> (Model, usize, usize) {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        let model = load(path, &LoadOptions::default()).expect("humanoid38 loads");
        let l = model.frame_id("l_sole").expect("l_sole");
        let r = model.frame_id("r_sole").expect("r_sole");
        (model, l, r)
    }

    pub(crate) fn double_support() -> (Model, Vec<f64>, Vec<Contact>) {
        let (model, l, r) = humanoid();
        let pose = nominal_pose_on_ground(&model, &vec![0.0; model.nq - 7], l, &[r]).unwrap();
        let contacts = vec![Contact::Flat6D { frame: l }, Contact::Flat6D { frame: r }];
        (model, pose.q, contacts)
    }

    #[test]
    fn linearize_nominal_pose_humanoid38() {
        let (model, l, r) = humanoid();
        let pose = nominal_pose_on_ground(&model, &vec![0.0; model.nq - 7], l, &[r]).unwrap();
        let q = &pose.q;
        println!("base {:?}, right sole {:?}", &q[..7], pose.others[0]);
        assert!((q[0]).abs() < 1e-9 && (q[1]).abs() < 1e-9, "{:?}", &q[..3]);
        assert!((q[2] - 0.890284).abs() < 1e-6, "{}", q[2]);
        assert!(q[3].abs() < 1e-12 && q[4].abs() < 1e-12 && q[5].abs() < 1e-12 && (q[6] - 1.0).abs() < 1e-12);
        let e = pose.others[0];
        assert!(e.height.abs() < 1e-9 && e.tilt < 1e-9, "{e:?}");
        // Any joint angles: the anchor sole is exactly at the identity.
        let mut joints = vec![0.0; model.nq - 7];
        joints[3] = 0.3;
        let bent = nominal_pose_on_ground(&model, &joints, l, &[r]).unwrap();
        let mut data = Data::<f64>::new(&model);
        forward_kinematics(&model, &mut data, &bent.q);
        let m = frame_placement(&model, &data, l);
        assert!(m.trans[2].abs() < 1e-12, "{:?}", m.trans);
        assert!(bent.q[0] == 0.0 && bent.q[1] == 0.0);
        for i in 0..3 {
            for j in 0..3 {
                assert!((m.rot[i][j] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        // Bad input is an error, not a panic.
        assert!(nominal_pose_on_ground(&model, &[0.0; 3], l, &[r]).is_err());
        assert!(nominal_pose_on_ground(&model, &vec![0.0; model.nq - 7], 100_000, &[r]).is_err());
    }

    #[test]
    fn linearize_static_feedforward_humanoid38() {
        let (model, q0, contacts) = double_support();
        let mut data = Data::<f64>::new(&model);
        let ff = static_feedforward(&model, &mut data, &q0, &contacts).unwrap();
        println!(
            "tau0 |.|={:.4e}, f={:?}, residual={:.3e}, accel={:.3e}, internal dim={}",
            ff.tau.norm(),
            ff.force.as_slice(),
            ff.residual,
            ff.acceleration,
            ff.internal_dim
        );
        assert!(ff.residual < 1e-12, "{}", ff.residual);
        assert!(ff.acceleration < 1e-9, "{}", ff.acceleration);
        assert_eq!(ff.internal_dim, 6);
        // Total vertical force = weight (LOCAL rows; soles are flat, z up).
        let fz = ff.force[2] + ff.force[8];
        let w = model.total_mass() * 9.81;
        assert!((fz - w).abs() < 1e-6 * w, "{fz} vs {w}");
        // Straight legs and hanging arms need no torque.
        assert!(ff.tau.norm() < 1e-9, "{}", ff.tau.norm());
        // A bent pose (both soles held where they are): equilibrium, and
        // minimum norm — any other internal force gives a larger ‖τ‖.
        let (_, l, r) = humanoid();
        let joints: Vec<f64> = (0..model.nq - 7).map(|i| 0.3 * ((i as f64) * 1.7).sin()).collect();
        let q0 = nominal_pose_on_ground(&model, &joints, l, &[r]).unwrap().q;
        let ff = static_feedforward(&model, &mut data, &q0, &contacts).unwrap();
        println!(
            "bent: |tau0|={:.4e}, residual={:.3e}, accel={:.3e}",
            ff.tau.norm(),
            ff.residual,
            ff.acceleration
        );
        assert!(ff.tau.norm() > 1.0);
        assert!(ff.residual < 1e-12, "{}", ff.residual);
        assert!(ff.acceleration < 1e-9, "{}", ff.acceleration);
        let jc = constrained_dynamics(&model, &mut data, &q0, &vec![0.0; model.nv], &contacts)
            .unwrap()
            .jc;
        let (_, _, null) = lsq(&jc.columns(0, 6).clone_owned(), &DVector::zeros(12)).unwrap();
        let nu = model.nv - 6;
        for k in 0..null.ncols() {
            for s in [-1e-3, 1e-3] {
                let df = null.column(k) * s;
                let tau2 = &ff.tau - jc.columns(6, nu).transpose() * df;
                assert!(tau2.norm() >= ff.tau.norm());
            }
        }
        // One point contact cannot hold the robot.
        let single = [Contact::Point3D {
            frame: contacts[0].frame(),
        }];
        assert!(matches!(
            static_feedforward(&model, &mut data, &q0, &single),
            Err(LinearizeError::NoEquilibrium { .. })
        ));
        assert!(static_feedforward(&model, &mut data, &q0, &[]).is_err());
        assert!(static_feedforward(&model, &mut data, &q0[..5], &contacts).is_err());
    }

    #[test]
    fn linearize_lambda_vanishes_and_projection_humanoid38() {
        let (model, q0, contacts) = double_support();
        let mut data = Data::<f64>::new(&model);
        let ff = static_feedforward(&model, &mut data, &q0, &contacts).unwrap();
        let tau0: Vec<f64> = ff.tau.iter().copied().collect();
        let nv = model.nv;
        let lin = linearize(&model, &mut data, &q0, &vec![0.0; nv], &tau0, &contacts, 1e-4).unwrap();
        let lam = lin.lambda.amax();
        let gam = lin.gamma.amax();
        println!("|Λ|max = {lam:.3e}, |Γ|max = {gam:.3e}");
        assert!(lam < 1e-9 * gam.max(1.0), "{lam}");
        let proj = kinetic_energy_projection(&lin).unwrap();
        println!(
            "Φ0 rank {} (threshold {:.3e}); σ around the gap: {:?}; PB-B {:.3e}",
            proj.rank,
            proj.threshold,
            &proj.sigma[proj.rank.saturating_sub(2)..(proj.rank + 2).min(nv)],
            proj.b_change
        );
        assert_eq!(proj.rank, nv - 12);
        assert!(proj.b_change < 1e-10);
        // P is an orthogonal projector with PΦ₀ = Φ₀ and J_c P = 0.
        let p = &proj.p;
        assert!((p * p - p).amax() < 1e-12);
        assert!((p * &lin.phi0 - &lin.phi0).amax() < 1e-10 * lin.phi0.amax());
        let jc = constrained_dynamics(&model, &mut data, &q0, &vec![0.0; nv], &contacts)
            .unwrap()
            .jc;
        assert!((&jc * p).amax() < 1e-10 * jc.amax());
        // Bad input.
        assert!(linearize(&model, &mut data, &q0, &vec![0.0; nv], &tau0, &contacts, -1.0).is_err());
        assert!(linearize(&model, &mut data, &q0, &vec![0.0; nv], &tau0[1..], &contacts, 1e-4).is_err());
        let mut qbad = q0.clone();
        qbad[6] = f64::NAN;
        assert!(linearize(&model, &mut data, &qbad, &vec![0.0; nv], &tau0, &contacts, 1e-4).is_err());
    }
}
