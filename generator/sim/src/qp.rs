//! The constrained torque map of the reduced controllers: a QP per tick
//! (Yamane 2012 §IV; lecture 6, slide "Control": "Optimization — cost
//! function: input mapping error, desired joint trajectories; constraints:
//! dynamic, friction, and COP").
//!
//! The closed-form map of [`tauforge::reduce::reduced_lqr`] (`Δτ = T·u + N·Δτ_d`)
//! reproduces the reduced input `u = ŪᵀSᵀΔτ` exactly but knows nothing of
//! the ground: the torques it returns may ask for a sole wrench whose CoP
//! lies outside the sole or whose tangential force leaves the friction
//! cone, and the foot rolls or slides. This map solves, at every tick, on
//! the host, with the interior-point solver `clarabel`:
//!
//! ```text
//! x = [θ̈ (NV); Δτ (NU); f (3·n_c)]        f: world force at each sole corner
//!
//! min  w_u‖ŪᵀSᵀΔτ − u‖²                   input-mapping error
//!    + w_a‖θ̈_j − θ̈_des‖²                  desired joint trajectories
//!    + ε_τ‖Δτ‖² + ε_f‖f‖²                  regularization
//! s.t. M θ̈ + h = Sᵀ(τ₀ + Δτ) + J_cᵀ G f    full-body dynamics (M, h at (q, v))
//!      J_c θ̈ + J̇_c θ̇ = 0                   the contacts hold
//!      f_z ≥ 0, |f_x| ≤ μ′f_z, |f_y| ≤ μ′f_z   unilateral, friction pyramid
//!      |τ₀ + Δτ| ≤ τ_max                    effort limits
//! ```
//!
//! - `M` from the CRBA, `h = C·θ̇ + g` from the RNEA, `J_c` and `J̇_cθ̇` from
//!   [`tauforge::engine::contact::contact_jacobian`], all the engine's `f64`
//!   functions at the measured `(q, v)`: no linearization.
//! - `G` maps the corner forces to the contact wrench: for a flat (6-D)
//!   contact, whose `J_c` rows are the sole's LOCAL spatial velocity, the
//!   wrench in the sole axes is `Σ_c [Rᵀf_c; p_c × Rᵀf_c]` (`R` the sole's
//!   world rotation, `p_c` the corner in the sole frame); for a point
//!   (3-D) contact, whose rows are world-aligned, one force at the origin.
//! - **CoP inside the soles.** It is implied by the corner forces: with
//!   every `f_z ≥ 0` the CoP `Σ f_z,c·p_c / Σ f_z,c` is a convex combination
//!   of the corners, inside their convex hull, the sole. No separate CoP
//!   row is needed. [`QpOptions::cop_margin`] moves each corner towards
//!   the sole's centre first, so the CoP keeps that distance from the edge
//!   (the simulator's fall detector calls a CoP within 1 mm of the edge
//!   for 20 ms a fall).
//! - **Friction.** The Coulomb cone `‖f_t‖ ≤ μf_z` is linearized by the
//!   inscribed pyramid `μ′ = μ/√2`, so a pyramid force is inside the cone.
//!   `μ` is the simulator's (`ContactParams::default().mu = 0.8`).
//! - **Desired joint trajectories** (the lecture's second cost): a PD
//!   toward the nominal pose in acceleration, `θ̈_des = −k_p·Δθ_j − k_d·θ̇_j`.
//!   In acceleration rather than in torque the term is inertia-scaled by
//!   the dynamics row: the closed-form map's torque PD (200 N·m/rad,
//!   0.8 N·m·s/rad) on the 4.7·10⁻⁴ kg·m² wrists has `k_d·dt/I ≈ 1.7` and
//!   chatters at 1 kHz; `k_d·dt = 0.02` here does not.
//! - **Weights.** `w_u ≫ w_a` makes the mapping error nearly a hard
//!   constraint while the ground allows it: without active inequalities
//!   the optimum has `ŪᵀSᵀΔτ − u = O(1/w_u)` and the joint term acts in
//!   what `u` leaves free, like `N` in the closed form. When a sole would
//!   tip or slip, the mapping error is what gives.
//! - The QP assumes rigid contacts, like the design; the simulator's are
//!   stiff springs (10⁶ N/m per corner), so the applied corner loads
//!   follow the QP's only approximately, hence the CoP margin.
//!
//! Size for `n_c` corners and `l` limited joints: `NV + NU + 3n_c`
//! variables, `NV + m` equalities (`m` contact rows), `5n_c + 2l`
//! inequalities; humanoid38 in double support: 94 variables, 50
//! equalities, 104 inequalities.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};
use tauforge::engine::contact::{contact_jacobian, Contact};
use tauforge::engine::crba::crba;
use tauforge::engine::kinematics::frame_placement;
use tauforge::engine::rnea::nonlinear_effects;
use tauforge::engine::Data;
use tauforge::model::Model;
use tauforge::reduce::reduced_lqr::ReducedController;
use tauforge::reduce::{check_len, ReduceError};

/// Weights and limits of the QP (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct QpOptions {
    /// `w_u`, on the input-mapping error (default 1e4).
    pub input_weight: f64,
    /// `w_a`, on the joint-acceleration error (default 1).
    pub joint_weight: f64,
    /// `k_p` of `θ̈_des` (1/s², default 100).
    pub joint_kp: f64,
    /// `k_d` of `θ̈_des` (1/s, default 20: critically damped at 10 rad/s).
    pub joint_kd: f64,
    /// `ε_τ` (default 1e-2): also fixes the internal-force torques (the
    /// squeeze between the two soles, `ŪᵀSᵀΔτ = 0` and no motion), which
    /// no other term sees.
    pub torque_reg: f64,
    /// `ε_f` (default 1e-4).
    pub force_reg: f64,
    /// Coulomb friction coefficient `μ` (default 0.8, the simulator's).
    pub mu: f64,
    /// Corners moved this far (m) towards the sole centre along x and y
    /// before they carry the forces (default 5 mm).
    pub cop_margin: f64,
    /// Iteration cap of the solver (default 50).
    pub max_iter: u32,
    /// The unilateral, friction and CoP rows (default on); off only for
    /// the ablation that tells what they contribute.
    pub ground_constraints: bool,
}

impl Default for QpOptions {
    fn default() -> Self {
        QpOptions {
            input_weight: 1e4,
            joint_weight: 1.0,
            joint_kp: 100.0,
            joint_kd: 20.0,
            torque_reg: 1e-2,
            force_reg: 1e-4,
            mu: 0.8,
            cop_margin: 5e-3,
            max_iter: 50,
            ground_constraints: true,
        }
    }
}

/// One contact of the QP: the engine's contact and the points that carry
/// its force (sole corners in the frame; a point contact uses its origin).
#[derive(Clone, Debug, PartialEq)]
pub struct QpContact {
    /// The engine contact (its `J_c` rows).
    pub contact: Contact,
    /// Force points in the contact frame (m), after the CoP margin.
    pub points: Vec<[f64; 3]>,
}

impl QpContact {
    /// A contact with its sole `corners` (frame coordinates; at least 3 for
    /// a flat contact, ignored for a point contact) shrunk by `margin`
    /// towards their centroid along x and y.
    pub fn new(contact: Contact, corners: &[[f64; 3]], margin: f64) -> Result<Self, ReduceError> {
        match contact {
            Contact::Point3D { .. } => Ok(QpContact {
                contact,
                points: vec![[0.0; 3]],
            }),
            Contact::Flat6D { frame } => {
                if corners.len() < 3 {
                    return Err(ReduceError::InvalidArgument(format!(
                        "flat contact at frame {frame}: the QP needs at least 3 sole corners, got {}",
                        corners.len()
                    )));
                }
                let n = corners.len() as f64;
                let c = corners.iter().fold([0.0; 2], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
                let mut points = Vec::with_capacity(corners.len());
                for p in corners {
                    let mut s = *p;
                    for a in 0..2 {
                        let d = p[a] - c[a];
                        if d.abs() <= margin {
                            return Err(ReduceError::InvalidArgument(format!(
                                "flat contact at frame {frame}: CoP margin {margin} m leaves no sole (corner {p:?})"
                            )));
                        }
                        s[a] = p[a] - margin * d.signum();
                    }
                    points.push(s);
                }
                Ok(QpContact { contact, points })
            }
        }
    }
}

/// One tick's solution.
#[derive(Clone, Debug)]
pub struct QpSolution {
    /// The torque `τ = τ₀ + Δτ` (NU).
    pub tau: DVector<f64>,
    /// `Δτ` (NU).
    pub dtau: DVector<f64>,
    /// `θ̈` (NV).
    pub accel: DVector<f64>,
    /// World force at each force point, contacts in order (3 per point).
    pub forces: DVector<f64>,
    /// The reduced input asked for.
    pub u: DVector<f64>,
    /// `‖ŪᵀSᵀΔτ − u‖`.
    pub mapping_error: f64,
    /// Solver status.
    pub status: SolverStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// The solver's own time (s, clarabel's `solve_time`): setup,
    /// factorizations, iterations.
    pub solver_seconds: f64,
    /// The solver's setup (s): `DefaultSolver::new` (equilibration, KKT
    /// ordering and symbolic factorization), part of `solver_seconds`.
    pub setup_seconds: f64,
    /// The whole tick (s): dynamics, assembly, setup and solve.
    pub tick_seconds: f64,
    /// Smallest inequality slack `b − Ax` (N or N·m): ≈ 0 when a friction,
    /// unilateral/CoP or effort constraint is active.
    pub min_slack: f64,
}

/// The dense problem of one tick (kept for the tests' residual checks).
#[derive(Clone, Debug)]
pub struct QpProblem {
    /// `P` (n × n, full symmetric): cost `½xᵀPx + cᵀx`.
    pub p: DMatrix<f64>,
    /// `c` (n).
    pub c: DVector<f64>,
    /// Equality rows `A_eq x = b_eq`.
    pub a_eq: DMatrix<f64>,
    /// `b_eq`.
    pub b_eq: DVector<f64>,
    /// Inequality rows `A_in x ≤ b_in`.
    pub a_in: DMatrix<f64>,
    /// `b_in`.
    pub b_in: DVector<f64>,
}

/// The QP torque map of one reduced controller.
#[derive(Clone, Debug)]
pub struct QpTorqueMap {
    /// The reduced controller (`Ū`, `K̂`, `τ₀`, `q₀`).
    pub controller: ReducedController,
    /// The contacts and their force points.
    pub contacts: Vec<QpContact>,
    /// Effort limits (NU; 0 = unlimited).
    pub effort_limit: Vec<f64>,
    /// Options.
    pub opts: QpOptions,
    data: Data<f64>,
}

/// `(variables, equalities, inequalities)`.
pub type QpSize = (usize, usize, usize);

impl QpTorqueMap {
    /// The QP map of `controller` (designed for `model`) with `contacts`
    /// (the set it was designed for) and `effort_limit` (NU; 0 = none).
    pub fn new(
        model: &Model,
        controller: ReducedController,
        contacts: Vec<QpContact>,
        effort_limit: &[f64],
        opts: QpOptions,
    ) -> Result<Self, ReduceError> {
        check_len("effort limits", effort_limit, controller.reduction.nu)?;
        if controller.reduction.nv != model.nv {
            return Err(ReduceError::Length {
                what: "controller NV",
                expected: model.nv,
                got: controller.reduction.nv,
            });
        }
        for (what, w) in [
            ("input_weight", opts.input_weight),
            ("joint_weight", opts.joint_weight),
            ("joint_kp", opts.joint_kp),
            ("joint_kd", opts.joint_kd),
            ("torque_reg", opts.torque_reg),
            ("force_reg", opts.force_reg),
            ("mu", opts.mu),
        ] {
            if !(w >= 0.0 && w.is_finite()) {
                return Err(ReduceError::InvalidArgument(format!(
                    "QP option {what} = {w} must be non-negative and finite"
                )));
            }
        }
        if !(opts.input_weight > 0.0 && opts.mu > 0.0) {
            return Err(ReduceError::InvalidArgument(
                "QP options input_weight and mu must be positive".into(),
            ));
        }
        if contacts.is_empty() {
            return Err(ReduceError::InvalidArgument(
                "the QP torque map needs at least one contact".into(),
            ));
        }
        Ok(QpTorqueMap {
            controller,
            contacts,
            effort_limit: effort_limit.to_vec(),
            opts,
            data: Data::new(model),
        })
    }

    /// Number of force variables `3·n_c`.
    fn nf(&self) -> usize {
        3 * self.contacts.iter().map(|c| c.points.len()).sum::<usize>()
    }

    /// `(variables, equalities, inequalities)` of the QP.
    pub fn size(&self) -> QpSize {
        let (nv, nu) = (self.controller.reduction.nv, self.controller.reduction.nu);
        let m: usize = self.contacts.iter().map(|c| c.contact.dim()).sum();
        let limited = self.effort_limit.iter().filter(|&&l| l > 0.0).count();
        let ground = if self.opts.ground_constraints {
            5 * self.nf() / 3
        } else {
            0
        };
        (nv + nu + self.nf(), nv + m, ground + 2 * limited)
    }

    /// The reduced LQR input `u = −K̂·[ŪᵀΔθ; Ūᵀθ̇]` at `(q, v)`.
    pub fn reduced_input(&self, q: &[f64], v: &[f64]) -> Result<DVector<f64>, ReduceError> {
        let (qr, vr) = self.controller.reduction.state(q, v)?;
        let k = qr.len();
        let mut x = DVector::zeros(2 * k);
        x.rows_mut(0, k).copy_from(&qr);
        x.rows_mut(k, k).copy_from(&vr);
        Ok(-(&self.controller.k_hat * x))
    }

    /// The dense QP at `(q, v)` for the reduced input `u`.
    pub fn problem(&mut self, model: &Model, q: &[f64], v: &[f64], u: &DVector<f64>) -> Result<QpProblem, ReduceError> {
        let red = &self.controller.reduction;
        let (nv, nu, k) = (red.nv, red.nu, red.k);
        check_len("q", q, model.nq)?;
        check_len("v", v, nv)?;
        check_len("u", u.as_slice(), k)?;
        let nf = self.nf();
        let n = nv + nu + nf;
        let (it, ifo) = (nv, nv + nu);
        let o = &self.opts;
        // Dynamics at the measured state.
        let mm = DMatrix::from_row_slice(nv, nv, crba(model, &mut self.data, q));
        let h = DVector::from_column_slice(nonlinear_effects(model, &mut self.data, q, v));
        let contacts: Vec<Contact> = self.contacts.iter().map(|c| c.contact).collect();
        let (mut jflat, mut drift) = (Vec::new(), Vec::new());
        contact_jacobian(model, &mut self.data, q, v, &contacts, &mut jflat, &mut drift);
        let rows = drift.len();
        let jc = DMatrix::from_row_slice(rows, nv, &jflat);
        // G: corner forces (world) → contact rows' dual (wrench).
        let mut g = DMatrix::zeros(rows, nf);
        let (mut r0, mut f0) = (0, 0);
        for c in &self.contacts {
            let pl = frame_placement(model, &self.data, c.contact.frame());
            match c.contact {
                Contact::Flat6D { .. } => {
                    for p in &c.points {
                        for a in 0..3 {
                            // Rᵀe_a: world axis a in sole axes.
                            let e = [pl.rot[a][0], pl.rot[a][1], pl.rot[a][2]];
                            let m = [
                                p[1] * e[2] - p[2] * e[1],
                                p[2] * e[0] - p[0] * e[2],
                                p[0] * e[1] - p[1] * e[0],
                            ];
                            for b in 0..3 {
                                g[(r0 + b, f0 + a)] = e[b];
                                g[(r0 + 3 + b, f0 + a)] = m[b];
                            }
                        }
                        f0 += 3;
                    }
                }
                Contact::Point3D { .. } => {
                    for a in 0..3 {
                        g[(r0 + a, f0 + a)] = 1.0;
                    }
                    f0 += 3;
                }
            }
            r0 += c.contact.dim();
        }
        let jtg = jc.transpose() * &g;
        // Cost.
        let bu = &red.input_map;
        let mut p = DMatrix::zeros(n, n);
        let mut cv = DVector::zeros(n);
        let btb = bu.transpose() * bu * (2.0 * o.input_weight);
        p.view_mut((it, it), (nu, nu)).copy_from(&btb);
        cv.rows_mut(it, nu)
            .copy_from(&(bu.transpose() * u * (-2.0 * o.input_weight)));
        let dq = red.delta(q)?;
        for j in 0..nu {
            let des = -o.joint_kp * dq[6 + j] - o.joint_kd * v[6 + j];
            p[(6 + j, 6 + j)] += 2.0 * o.joint_weight;
            cv[6 + j] -= 2.0 * o.joint_weight * des;
            p[(it + j, it + j)] += 2.0 * o.torque_reg;
        }
        for i in 0..nf {
            p[(ifo + i, ifo + i)] += 2.0 * o.force_reg;
        }
        // Equalities: M θ̈ − SᵀΔτ − JᵀG f = Sᵀτ₀ − h;  J_c θ̈ = −J̇_cθ̇.
        let mut a_eq = DMatrix::zeros(nv + rows, n);
        let mut b_eq = DVector::zeros(nv + rows);
        a_eq.view_mut((0, 0), (nv, nv)).copy_from(&mm);
        for j in 0..nu {
            a_eq[(6 + j, it + j)] = -1.0;
        }
        a_eq.view_mut((0, ifo), (nv, nf)).copy_from(&(-&jtg));
        for i in 0..nv {
            b_eq[i] = -h[i] + if i >= 6 { self.controller.tau0[i - 6] } else { 0.0 };
        }
        a_eq.view_mut((nv, 0), (rows, nv)).copy_from(&jc);
        for r in 0..rows {
            b_eq[nv + r] = -drift[r];
        }
        // Inequalities A x ≤ b.
        let (_, _, nin) = self.size();
        let mut a_in = DMatrix::zeros(nin, n);
        let mut b_in = DVector::zeros(nin);
        let mu = o.mu / std::f64::consts::SQRT_2;
        let mut r = 0;
        for c in 0..if o.ground_constraints { nf / 3 } else { 0 } {
            let (x, y, z) = (ifo + 3 * c, ifo + 3 * c + 1, ifo + 3 * c + 2);
            a_in[(r, z)] = -1.0;
            r += 1;
            for (t, s) in [(x, 1.0), (x, -1.0), (y, 1.0), (y, -1.0)] {
                a_in[(r, t)] = s;
                a_in[(r, z)] = -mu;
                r += 1;
            }
        }
        for j in 0..nu {
            let l = self.effort_limit[j];
            if l > 0.0 {
                let t0 = self.controller.tau0[j];
                a_in[(r, it + j)] = 1.0;
                b_in[r] = l - t0;
                a_in[(r + 1, it + j)] = -1.0;
                b_in[r + 1] = l + t0;
                r += 2;
            }
        }
        for (what, m) in [("M", &mm), ("J_c", &jc)] {
            if m.iter().any(|x| !x.is_finite()) {
                return Err(ReduceError::InvalidArgument(format!(
                    "QP: non-finite {what} at this state"
                )));
            }
        }
        Ok(QpProblem {
            p,
            c: cv,
            a_eq,
            b_eq,
            a_in,
            b_in,
        })
    }

    /// Solves the QP at `(q, v)` for the reduced input `u`.
    pub fn solve(&mut self, model: &Model, q: &[f64], v: &[f64], u: &DVector<f64>) -> Result<QpSolution, ReduceError> {
        let t0 = std::time::Instant::now();
        let pr = self.problem(model, q, v, u)?;
        let n = pr.c.len();
        let (neq, nin) = (pr.b_eq.len(), pr.b_in.len());
        let p = csc(&pr.p, true);
        let mut a_all = DMatrix::zeros(neq + nin, n);
        a_all.view_mut((0, 0), (neq, n)).copy_from(&pr.a_eq);
        a_all.view_mut((neq, 0), (nin, n)).copy_from(&pr.a_in);
        let a = csc(&a_all, false);
        let b: Vec<f64> = pr.b_eq.iter().chain(pr.b_in.iter()).copied().collect();
        let cones = [SupportedConeT::ZeroConeT(neq), SupportedConeT::NonnegativeConeT(nin)];
        let settings = DefaultSettings {
            verbose: false,
            max_iter: self.opts.max_iter,
            ..DefaultSettings::default()
        };
        let t_setup = std::time::Instant::now();
        let mut solver = DefaultSolver::new(&p, pr.c.as_slice(), &a, &b, &cones, settings)
            .map_err(|e| ReduceError::InvalidArgument(format!("QP setup: {e}")))?;
        let setup_seconds = t_setup.elapsed().as_secs_f64();
        solver.solve();
        let sol = &solver.solution;
        if !matches!(sol.status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
            return Err(ReduceError::InvalidArgument(format!(
                "QP not solved: {:?} after {} iterations",
                sol.status, sol.iterations
            )));
        }
        let x = DVector::from_column_slice(&sol.x);
        if x.iter().any(|v| !v.is_finite()) {
            return Err(ReduceError::InvalidArgument("QP: non-finite solution".into()));
        }
        let red = &self.controller.reduction;
        let (nv, nu) = (red.nv, red.nu);
        let dtau = x.rows(nv, nu).clone_owned();
        let slack = &pr.b_in - &pr.a_in * &x;
        Ok(QpSolution {
            tau: &self.controller.tau0 + &dtau,
            mapping_error: (&red.input_map * &dtau - u).norm(),
            accel: x.rows(0, nv).clone_owned(),
            forces: x.rows(nv + nu, n - nv - nu).clone_owned(),
            dtau,
            u: u.clone(),
            status: sol.status,
            iterations: sol.iterations,
            solver_seconds: sol.solve_time,
            setup_seconds,
            tick_seconds: t0.elapsed().as_secs_f64(),
            min_slack: slack.iter().copied().fold(f64::INFINITY, f64::min),
        })
    }

    /// One tick: `u` of the reduced LQR at `(q, v)`, then the QP.
    pub fn step(&mut self, model: &Model, q: &[f64], v: &[f64]) -> Result<QpSolution, ReduceError> {
        let u = self.reduced_input(q, v)?;
        self.solve(model, q, v, &u)
    }
}

/// Per-tick cost figures of a [`QpPolicy`], shared by its clones.
#[derive(Clone, Debug, Default)]
pub struct QpStats {
    /// Whole-tick seconds (dynamics, assembly, solve).
    pub tick_seconds: Vec<f64>,
    /// The solver's own seconds.
    pub solver_seconds: Vec<f64>,
    /// The solver setup's seconds.
    pub setup_seconds: Vec<f64>,
    /// Iterations.
    pub iterations: Vec<u32>,
    /// Ticks with an active inequality (min slack < 1e-6).
    pub active: usize,
    /// Ticks the QP failed and the closed-form map was used.
    pub fallbacks: usize,
}

fn median<T: Copy + PartialOrd>(x: &[T]) -> Option<T> {
    let mut v = x.to_vec();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    v.get(v.len() / 2).copied()
}

impl std::fmt::Display for QpStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.tick_seconds.len();
        let max_it = self.iterations.iter().copied().max().unwrap_or(0);
        write!(
            f,
            "{n} QP ticks: median tick {:.1} µs (solver {:.1} µs, of which setup {:.1} µs), iterations median {} max {max_it}, \
             {} with an active constraint, {} fallbacks",
            median(&self.tick_seconds).unwrap_or(0.0) * 1e6,
            median(&self.solver_seconds).unwrap_or(0.0) * 1e6,
            median(&self.setup_seconds).unwrap_or(0.0) * 1e6,
            median(&self.iterations).unwrap_or(0),
            self.active,
            self.fallbacks
        )
    }
}

/// The QP map as a simulator controller: `u` of the reduced LQR, the QP,
/// and, should a tick's QP fail (infeasible, iteration cap), the
/// closed-form law for that tick (counted in [`QpStats::fallbacks`]).
#[derive(Clone, Debug)]
pub struct QpPolicy<'m> {
    /// The model.
    pub model: &'m Model,
    /// The QP map.
    pub map: QpTorqueMap,
    /// The closed-form law, the fallback.
    pub fallback: tauforge::reduce::law::EngineReduced<f64>,
    /// Cost figures, shared by clones.
    pub stats: std::sync::Arc<std::sync::Mutex<QpStats>>,
}

impl QpPolicy<'_> {
    /// One tick into `tau` (NU).
    pub fn tau(&mut self, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<(), String> {
        match self.map.step(self.model, q, v) {
            Ok(s) => {
                tau.copy_from_slice(s.tau.as_slice());
                if let Ok(mut st) = self.stats.lock() {
                    st.tick_seconds.push(s.tick_seconds);
                    st.solver_seconds.push(s.solver_seconds);
                    st.setup_seconds.push(s.setup_seconds);
                    st.iterations.push(s.iterations);
                    if s.min_slack < 1e-6 {
                        st.active += 1;
                    }
                }
                Ok(())
            }
            Err(_) => {
                if let Ok(mut st) = self.stats.lock() {
                    st.fallbacks += 1;
                }
                use tauforge_runtime::control::Status;
                match self.fallback.step(q, v, tau) {
                    Ok(Status::Ok | Status::Saturated) => Ok(()),
                    other => Err(format!("QP failed and the closed-form fallback refused: {other:?}")),
                }
            }
        }
    }

    /// A snapshot of the cost figures.
    pub fn stats(&self) -> QpStats {
        self.stats.lock().map(|s| s.clone()).unwrap_or_default()
    }
}

/// A dense matrix as CSC, zeros dropped; `upper` keeps only `i ≤ j`
/// (clarabel takes the upper triangle of `P`).
fn csc(m: &DMatrix<f64>, upper: bool) -> CscMatrix<f64> {
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..m.ncols() {
        let last = if upper { (j + 1).min(m.nrows()) } else { m.nrows() };
        for i in 0..last {
            let x = m[(i, j)];
            if x != 0.0 {
                rowval.push(i);
                nzval.push(x);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m.nrows(), m.ncols(), colptr, rowval, nzval)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::tests::{bench, setup};

    /// The QP map of the config's reduced controller `name` on humanoid38.
    fn qp_map(name: &str, opts: QpOptions) -> (&'static Model, QpTorqueMap, Vec<f64>) {
        let (model, c) = setup();
        let d = c.reduced.iter().find(|r| r.name == name).unwrap();
        let e = c.schedule.entries.iter().find(|e| e.pose == d.pose).unwrap();
        let idx = &c.resolved.sets[e.set].1;
        let contacts = idx
            .iter()
            .map(|&i| {
                QpContact::new(
                    c.resolved.contacts[i].contact,
                    &c.resolved.contacts[i].corners,
                    opts.cop_margin,
                )
                .unwrap()
            })
            .collect();
        let m = QpTorqueMap::new(model, d.controller.clone(), contacts, &c.schedule.effort_limit, opts).unwrap();
        (model, m, e.q0.clone())
    }

    /// The equality-only optimum by the dense KKT system.
    fn kkt(pr: &QpProblem) -> DVector<f64> {
        let (n, m) = (pr.c.len(), pr.b_eq.len());
        let mut k = DMatrix::zeros(n + m, n + m);
        k.view_mut((0, 0), (n, n)).copy_from(&pr.p);
        k.view_mut((0, n), (n, m)).copy_from(&pr.a_eq.transpose());
        k.view_mut((n, 0), (m, n)).copy_from(&pr.a_eq);
        let mut r = DVector::zeros(n + m);
        r.rows_mut(0, n).copy_from(&(-&pr.c));
        r.rows_mut(n, m).copy_from(&pr.b_eq);
        // The dynamics rows include the contact rows' redundancy only
        // through f, which ε_f makes unique: the KKT matrix is regular.
        k.lu().solve(&r).unwrap().rows(0, n).clone_owned()
    }

    /// A state near q₀: small joint offsets and velocities.
    fn near(model: &Model, q0: &[f64], s: f64) -> (Vec<f64>, Vec<f64>) {
        let dth = DVector::from_fn(model.nv, |i, _| if i < 6 { 0.0 } else { s * ((i as f64) * 0.7).sin() });
        let mut q = vec![0.0; model.nq];
        tauforge_runtime::control::integrate_chart(&tauforge_runtime_layout(model), q0, dth.as_slice(), &mut q)
            .unwrap();
        let v: Vec<f64> = (0..model.nv)
            .map(|i| {
                if i < 6 {
                    0.0
                } else {
                    10.0 * s * ((i as f64) * 1.3).cos()
                }
            })
            .collect();
        (q, v)
    }

    fn tauforge_runtime_layout(model: &Model) -> Vec<tauforge_runtime::control::Coord> {
        tauforge::control::linearize::layout(model)
    }

    /// Residuals of the dynamics, contact and friction rows of `s`.
    fn check(pr: &QpProblem, s: &QpSolution, mu: f64) -> (f64, f64) {
        let x = DVector::from_iterator(
            pr.c.len(),
            s.accel.iter().chain(s.dtau.iter()).chain(s.forces.iter()).copied(),
        );
        let eq = (&pr.a_eq * &x - &pr.b_eq).amax() / pr.b_eq.amax().max(1.0);
        let mut worst: f64 = 0.0;
        for f in s.forces.as_slice().chunks(3) {
            // Unilateral and inside the pyramid, i.e. inside the cone.
            worst = worst.max(-f[2]);
            worst = worst.max(f[0].abs() - mu / 2f64.sqrt() * f[2]);
            worst = worst.max(f[1].abs() - mu / 2f64.sqrt() * f[2]);
            worst = worst.max((f[0] * f[0] + f[1] * f[1]).sqrt() - mu * f[2]);
        }
        (eq, worst)
    }

    #[test]
    fn qp_satisfies_dynamics_and_friction_and_reproduces_u_humanoid38() {
        let (model, mut m, q0) = qp_map("k5", QpOptions::default());
        let (nv, nu) = (model.nv, m.controller.reduction.nu);
        let size = m.size();
        println!("QP size (variables, equalities, inequalities) = {size:?}");
        assert_eq!(size, (nv + nu + 24, nv + 12, 5 * 8 + 2 * nu));
        let (q, v) = near(model, &q0, 2e-3);
        let u = m.reduced_input(&q, &v).unwrap();
        let pr = m.problem(model, &q, &v, &u).unwrap();
        let s = m.solve(model, &q, &v, &u).unwrap();
        let nnz = |x: &DMatrix<f64>| x.iter().filter(|v| **v != 0.0).count();
        let p_upper = (0..pr.p.ncols())
            .map(|j| (0..=j).filter(|&i| pr.p[(i, j)] != 0.0).count())
            .sum::<usize>();
        println!(
            "nonzeros: P upper {p_upper}, A_eq {}, A_in {}",
            nnz(&pr.a_eq),
            nnz(&pr.a_in)
        );
        let (eq, fr) = check(&pr, &s, m.opts.mu);
        println!(
            "small u = {:.4?}: status {:?}, {} iterations, equality residual {eq:.2e}, friction {fr:.2e}, \
             mapping error {:.3e} (|u| {:.3e}), min slack {:.3}",
            u.as_slice(),
            s.status,
            s.iterations,
            s.mapping_error,
            u.norm(),
            s.min_slack
        );
        assert!(eq < 1e-7, "dynamics/contact residual {eq:e}");
        assert!(fr < 1e-6, "friction/unilateral violation {fr:e}");
        // No inequality is active: the QP is the equality-constrained
        // optimum, which the KKT system gives independently.
        assert!(s.min_slack > 1.0, "{}", s.min_slack);
        let xk = kkt(&pr);
        let dk = xk.rows(nv, nu);
        let rel = (&s.dtau - dk).amax() / dk.amax();
        // The interior point stops at a relative gap of 1e-8; the torque
        // directions that only the regularization sees settle to ≈ 1e-4.
        println!("QP vs KKT optimum: max |ΔΔτ| / max |Δτ| = {rel:.2e}");
        assert!(rel < 1e-3, "QP vs KKT Δτ: {rel:e}");
        // ... and reproduces u: ŪᵀSᵀΔτ = u up to O(1/w_u).
        assert!(u.norm() > 1.0, "the test state asks for nothing: {u}");
        assert!(
            s.mapping_error < 1e-3 * u.norm(),
            "{} vs |u| {}",
            s.mapping_error,
            u.norm()
        );
        // The CoP of each sole lies inside its (shrunk) corners.
        let fz: Vec<f64> = s.forces.as_slice().chunks(3).map(|f| f[2]).collect();
        let total: f64 = fz.iter().sum();
        let mut d = Data::<f64>::new(model);
        tauforge::engine::com::center_of_mass(model, &mut d, &q);
        let weight = 9.81 * d.mass;
        assert!(
            (total / weight - 1.0).abs() < 0.2,
            "normal load {total} N vs weight {weight} N"
        );

        // A large fore–aft push on mode 1: the unconstrained optimum would
        // tip the soles (a negative corner load); the QP keeps every
        // corner loaded and inside the pyramid and gives up on u.
        let mut big = DVector::zeros(u.len());
        big[0] = 3000.0;
        let pr = m.problem(model, &q0, &vec![0.0; nv], &big).unwrap();
        let xk = kkt(&pr);
        let fk = xk.rows(nv + nu, 24);
        let min_fz = fk.as_slice().chunks(3).map(|f| f[2]).fold(f64::INFINITY, f64::min);
        let s = m.solve(model, &q0, &vec![0.0; nv], &big).unwrap();
        let (eq, fr) = check(&pr, &s, m.opts.mu);
        println!(
            "large u = {:.1?}: unconstrained min corner f_z {min_fz:.1} N; QP: {:?}, {} iterations, residual {eq:.2e}, \
             friction {fr:.2e}, mapping error {:.1} (|u| {:.1}), min slack {:.2e}",
            big.as_slice(),
            s.status,
            s.iterations,
            s.mapping_error,
            big.norm(),
            s.min_slack
        );
        assert!(min_fz < 0.0, "the large u does not tip the soles: {min_fz}");
        assert!(eq < 1e-7, "dynamics/contact residual {eq:e}");
        assert!(fr < 1e-6, "friction/unilateral violation {fr:e}");
        assert!(s.min_slack < 1e-3, "no constraint active: {}", s.min_slack);
        assert!(
            s.mapping_error > 1e-2 * big.norm(),
            "u reproduced although the soles would tip"
        );
        // Bad input.
        assert!(m.solve(model, &q0[1..], &vec![0.0; nv], &big).is_err());
        assert!(m.solve(model, &q0, &vec![0.0; nv], &DVector::zeros(2)).is_err());
        assert!(QpContact::new(Contact::Flat6D { frame: 0 }, &[[0.0; 3]; 2], 0.0).is_err());
        assert!(QpContact::new(
            Contact::Flat6D { frame: 0 },
            &[[0.01, 0.01, 0.0], [-0.01, 0.01, 0.0], [0.0, -0.01, 0.0]],
            0.02
        )
        .is_err());
        let bad = QpOptions {
            mu: -1.0,
            ..QpOptions::default()
        };
        let (_, c) = setup();
        assert!(QpTorqueMap::new(
            model,
            c.reduced[0].controller.clone(),
            m.contacts.clone(),
            &c.schedule.effort_limit,
            bad
        )
        .is_err());
    }

    #[test]
    fn qp_simulator_holds_the_pose_unpushed_k5() {
        let b = bench("k5-qp", 5e-4);
        let mut sim = b.sim.clone();
        let mut pol = b.policy.clone();
        let c0 = b.com_nominal;
        let worst = crate::scenario::tests::worst_com_drift(&mut sim, &mut pol, c0, 2.0);
        let rate = sim.v[6..].iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let stats = match &pol {
            crate::controllers::SimPolicy::ReducedQp(p) => p.stats(),
            _ => unreachable!(),
        };
        println!(
            "k5-qp unpushed, 0.5 s settle + 2 s: worst CoM error {:.3} mm, final ‖θ̇‖∞ {rate:.4} rad/s; {stats}",
            worst * 1e3
        );
        assert!(worst < 5e-3, "CoM drifted {:.2} mm", worst * 1e3);
        assert!(rate < 0.05, "joints still moving: ‖θ̇‖∞ = {rate}");
        let r = b.run(crate::scenario::scenario("push-back").unwrap(), 0.0).unwrap();
        assert!(!matches!(r.outcome, crate::scenario::Outcome::Fall { .. }), "{r:?}");
    }

    /// What the ground rows contribute: the largest rejected `push-back`
    /// of `k5-qp` with and without the unilateral/friction/CoP rows.
    #[test]
    #[ignore = "minutes of CPU: cargo test --release --lib reduce::qp -- --ignored --nocapture"]
    fn qp_push_back_with_and_without_the_ground_rows() {
        use crate::controllers::{policy, SimPolicy};
        use crate::integrator::SimOptions;
        use crate::scenario::{feet_of, scenario, Bench, Outcome};
        let (model, c) = setup();
        let e = &c.schedule.entries[0];
        let s = scenario("push-back").unwrap();
        for ground in [true, false] {
            let mut pol = policy(model, c, "k5-qp", &e.pose).unwrap();
            let SimPolicy::ReducedQp(p) = &mut pol else {
                panic!("not a QP policy")
            };
            p.map.opts.ground_constraints = ground;
            let b = Bench::new(model, &e.q0, feet_of(c, e.set).unwrap(), SimOptions::default(), pol).unwrap();
            let at = b.run(s, s.force).unwrap();
            let (f, runs) = b.max_rejected_force(s, 1.0).unwrap();
            let SimPolicy::ReducedQp(p) = &b.policy else {
                panic!("not a QP policy")
            };
            println!(
                "k5-qp, ground rows {ground}: at 200 N {}; largest rejected {f:.0} N = {:.1} N·s ({runs} runs); {}",
                match &at.outcome {
                    Outcome::Recovered => "recovers".to_string(),
                    o => format!("{o:?}"),
                },
                f * s.duration,
                p.stats()
            );
            if ground {
                assert_eq!(at.outcome, Outcome::Recovered);
            }
        }
    }
}
