//! Estimators of the lecture's "Estimation" slide, on the stacked
//! projected equation `Ā φ = b̄` ([`super::partial::stack`]):
//!
//! - "least square": ignore the unreliable parameter space — omit the small
//!   singular values of `Ā` (those below `σ_max / κ_max` for a maximum
//!   condition number `κ_max`, the table's 1e6, 1e3, 1e2) and use the
//!   pseudo-inverse, `φ = Ā^# b̄` ([`tsvd`]);
//! - "gradient": prevent inconsistent results (negative masses) by
//!   optimization with lower and upper bounds ([`bounded`]: a projected
//!   Newton method, Bertsekas 1982, on the bounded least squares, with the
//!   same truncation of the free subspace);
//! - both with and without a left/right symmetry constraint ([`Symmetry`],
//!   a linear reparametrization `φ = T ψ`: the lecture's "L" and "LS"
//!   parameter sets, 92 and 56 parameters on its robot).
//!
//! `Ā` (thousands of rows) is first reduced by a QR factorization,
//! `Ā = Q R`, `β = Qᵀ b̄`: `‖Āφ − b̄‖² = ‖Rφ − β‖² + const`, and the
//! singular values and right singular vectors of `Ā` are those of `R`
//! (square, len φ), from the one-sided Jacobi SVD of
//! [`tauforge_linalg::svd`] (nalgebra 0.33's SVD is not trusted there).
//! [`results_table`] reproduces the lecture's table: condition number of
//! the regressor, and the force-estimation errors on direct validation and
//! cross-validation, "n/a: negative mass" where it happens.

use super::partial::Projected;
use super::regressor::ParamLayout;
use super::IdentifyError;
use nalgebra::{DMatrix, DVector};
use tauforge::model::Model;
use tauforge_linalg::svd::left_singular;

/// `Ā` reduced to its triangular factor: `‖Āφ − b̄‖² = ‖Rφ − β‖² + rss0`.
#[derive(Clone, Debug)]
pub struct Factored {
    /// `R` (len φ × len φ; zero-padded when there are fewer rows).
    pub r: DMatrix<f64>,
    /// `β = Qᵀ b̄`.
    pub beta: DVector<f64>,
    /// Rows of `Ā`.
    pub rows: usize,
    /// Singular values of `Ā`, descending.
    pub sigma: Vec<f64>,
    /// Right singular vectors of `Ā` (columns, in the order of `sigma`).
    pub v: DMatrix<f64>,
}

impl Factored {
    /// QR and SVD of `a`, with right-hand side `b`.
    pub fn new(a: &DMatrix<f64>, b: &DVector<f64>) -> Result<Self, IdentifyError> {
        let (rows, n) = a.shape();
        if n == 0 || rows == 0 {
            return Err(IdentifyError::Empty(format!("regressor is {rows}×{n}")));
        }
        if b.len() != rows {
            return Err(IdentifyError::Length {
                what: "right-hand side".into(),
                expected: rows,
                got: b.len(),
            });
        }
        if a.iter().chain(b.iter()).any(|x| !x.is_finite()) {
            return Err(IdentifyError::NonFinite("regressor or forces".into()));
        }
        let qr = a.clone().qr();
        let k = rows.min(n);
        let mut r = DMatrix::zeros(n, n);
        r.rows_mut(0, k).copy_from(&qr.r());
        let mut beta = DVector::zeros(n);
        beta.rows_mut(0, k).copy_from(&(qr.q().transpose() * b));
        // Right singular vectors of R = left singular vectors of Rᵀ.
        let (sigma, v) = left_singular(&r.transpose())?;
        Ok(Factored {
            r,
            beta,
            rows,
            sigma,
            v,
        })
    }

    /// Condition number `σ_max / σ_min` of `Ā` (∞ when rank deficient).
    pub fn condition_number(&self) -> f64 {
        let smax = self.sigma.first().copied().unwrap_or(0.0);
        let smin = self.sigma.last().copied().unwrap_or(0.0);
        if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        }
    }

    /// Number of singular values with `σ ≥ σ_max / max_cond`.
    pub fn kept(&self, max_cond: f64) -> usize {
        let smax = self.sigma.first().copied().unwrap_or(0.0);
        self.sigma.iter().filter(|&&s| s > 0.0 && s >= smax / max_cond).count()
    }

    /// The right singular vectors kept at `max_cond` (len φ × kept).
    pub fn kept_directions(&self, max_cond: f64) -> DMatrix<f64> {
        self.v.columns(0, self.kept(max_cond)).clone_owned()
    }
}

/// Result of [`tsvd`].
#[derive(Clone, Debug)]
pub struct TsvdFit {
    /// The estimate.
    pub phi: DVector<f64>,
    /// Singular values kept.
    pub kept: usize,
    /// Condition number of the kept part, `σ_max / σ_kept,min`.
    pub cond_kept: f64,
}

fn check_cond(max_cond: f64) -> Result<(), IdentifyError> {
    if !(max_cond >= 1.0 && max_cond.is_finite()) {
        return Err(IdentifyError::InvalidOption(format!(
            "maximum condition number {max_cond} must be finite and ≥ 1"
        )));
    }
    Ok(())
}

/// "Least square": `φ = φ₀ + Σ_{σ_k ≥ σ_max/κ} v_k v_kᵀ Rᵀ(β − Rφ₀) / σ_k²`,
/// the truncated pseudo-inverse. With `prior = None`, `φ₀ = 0` (the
/// lecture's `φ = Ā^# F̄`: dropped directions are zero); with a prior
/// (e.g. the CAD values) the dropped directions keep the prior.
pub fn tsvd(f: &Factored, max_cond: f64, prior: Option<&DVector<f64>>) -> Result<TsvdFit, IdentifyError> {
    check_cond(max_cond)?;
    let n = f.r.ncols();
    let x0 = match prior {
        Some(p) if p.len() == n => p.clone(),
        Some(p) => {
            return Err(IdentifyError::Length {
                what: "prior".into(),
                expected: n,
                got: p.len(),
            })
        }
        None => DVector::zeros(n),
    };
    let kept = f.kept(max_cond);
    let g = f.r.transpose() * (&f.beta - &f.r * &x0);
    let mut phi = x0;
    for k in 0..kept {
        let vk = f.v.column(k);
        phi += vk * (vk.dot(&g) / (f.sigma[k] * f.sigma[k]));
    }
    let cond_kept = if kept > 0 {
        f.sigma[0] / f.sigma[kept - 1]
    } else {
        f64::INFINITY
    };
    Ok(TsvdFit { phi, kept, cond_kept })
}

/// Box bounds `lo ≤ φ ≤ hi`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    /// Lower bounds.
    pub lo: DVector<f64>,
    /// Upper bounds.
    pub hi: DVector<f64>,
}

impl Bounds {
    /// Bounds from a prior model: every mass in
    /// `[min_mass, max_factor · max(m_prior, min_mass)]`, every first
    /// moment `|m·c|_k ≤ m_hi · com_radius`, inertia entries (if in the
    /// layout) within `±max_factor · (trace of the prior's I_o + 1e-3)`,
    /// diagonal ones non-negative. The box on `m·c` does not bound the
    /// centre of mass of a light body (`|c| ≤ m_hi·r / m`), and the mass
    /// bound ignores the links fixed to a body: `tauforge identify` uses
    /// [`Bounds::for_bodies`] and [`ComBox`] instead.
    pub fn from_prior(model: &Model, layout: &ParamLayout, min_mass: f64, max_factor: f64, com_radius: f64) -> Self {
        let n = layout.len();
        let mut lo = DVector::zeros(n);
        let mut hi = DVector::zeros(n);
        for (b, body) in model.bodies.iter().enumerate() {
            let m_hi = max_factor * body.inertia.mass.max(min_mass);
            lo[layout.mass(b)] = min_mass;
            hi[layout.mass(b)] = m_hi;
            for k in 0..3 {
                lo[layout.h(b, k)] = -m_hi * com_radius;
                hi[layout.h(b, k)] = m_hi * com_radius;
            }
            if layout.with_inertia {
                let io = &body.inertia.inertia_o;
                let tr = max_factor * (io[0][0] + io[1][1] + io[2][2] + 1e-3);
                for k in 0..6 {
                    let diag = matches!(k, 0 | 3 | 5);
                    lo[b * 10 + 4 + k] = if diag { 0.0 } else { -tr };
                    hi[b * 10 + 4 + k] = tr;
                }
            }
        }
        Bounds { lo, hi }
    }

    /// Bounds on the bodies of `model` (links merged by fixed joints):
    /// every body mass in `[min_mass + fixed_mass[b], max_factor ·
    /// max(m_prior, min_mass + fixed_mass[b])]`, where `fixed_mass[b]` is
    /// the prior mass of the links fixed to body `b` other than its own
    /// link ([`crate::urdf_write::merged_link_masses`]): the URDF writer
    /// keeps those links' values and gives the body's own link the rest,
    /// so that rest is at least `min_mass` (a body at its lower bound with
    /// a 10 g sole fixed to it made the writer's link mass negative). The
    /// first moments get a wide box `|m·c|_k ≤ m_hi · 10 m` here; the real
    /// bound on the centre of mass is [`ComBox`] in [`bounded_com`].
    pub fn for_bodies(
        model: &Model,
        layout: &ParamLayout,
        min_mass: f64,
        max_factor: f64,
        fixed_mass: &[f64],
    ) -> Result<Self, IdentifyError> {
        if fixed_mass.len() != model.nbodies() {
            return Err(IdentifyError::Length {
                what: "fixed-link masses".into(),
                expected: model.nbodies(),
                got: fixed_mass.len(),
            });
        }
        let mut b = Bounds::from_prior(model, layout, min_mass, max_factor, 10.0);
        for (i, body) in model.bodies.iter().enumerate() {
            let lo = min_mass + fixed_mass[i].max(0.0);
            let hi = max_factor * body.inertia.mass.max(lo);
            b.lo[layout.mass(i)] = lo;
            b.hi[layout.mass(i)] = hi;
            for k in 0..3 {
                b.lo[layout.h(i, k)] = -hi * 10.0;
                b.hi[layout.h(i, k)] = hi * 10.0;
            }
        }
        Ok(b)
    }

    fn project(&self, x: &DVector<f64>) -> DVector<f64> {
        DVector::from_iterator(
            x.len(),
            x.iter().enumerate().map(|(i, v)| v.clamp(self.lo[i], self.hi[i])),
        )
    }
}

/// Result of [`bounded`].
#[derive(Clone, Debug)]
pub struct BoundedFit {
    /// The estimate, within the bounds.
    pub phi: DVector<f64>,
    /// Projected Newton iterations.
    pub iterations: usize,
    /// Parameters at a bound at the end.
    pub active: usize,
    /// `‖Rφ − β‖²` at the end (residual sum of squares minus `rss0`).
    pub cost: f64,
}

/// Truncated pseudo-inverse solve `min ‖M d − r‖` on the directions of `M`
/// with `σ ≥ σ_max / κ`.
pub(crate) fn tsvd_solve(m: &DMatrix<f64>, r: &DVector<f64>, max_cond: f64) -> Result<DVector<f64>, IdentifyError> {
    let (sigma, v) = left_singular(&m.transpose())?;
    let smax = sigma.first().copied().unwrap_or(0.0);
    let g = m.transpose() * r;
    let mut d = DVector::zeros(m.ncols());
    for (k, s) in sigma.iter().enumerate().take(m.ncols()) {
        if *s > 0.0 && *s >= smax / max_cond {
            let vk = v.column(k);
            d += vk * (vk.dot(&g) / (s * s));
        }
    }
    Ok(d)
}

/// The truncated Gauss–Newton step `min ‖M d − r‖` of the free
/// sub-problem from the symmetric eigendecomposition of `MᵀM` (eigenvalues
/// below `λ_max / κ²` dropped, `κ = max_cond`): cheaper than an SVD per
/// iteration, and only a search direction (the line search and the
/// convergence test use the exact cost).
fn gram_solve(m: &DMatrix<f64>, r: &DVector<f64>, max_cond: f64) -> DVector<f64> {
    let g = m.transpose() * r;
    let eig = (m.transpose() * m).symmetric_eigen();
    let lmax = eig.eigenvalues.iter().cloned().fold(0.0, f64::max);
    let mut d = DVector::zeros(m.ncols());
    for (k, &l) in eig.eigenvalues.iter().enumerate() {
        if l > 0.0 && l >= lmax / (max_cond * max_cond) {
            let vk = eig.eigenvectors.column(k);
            d += vk * (vk.dot(&g) / l);
        }
    }
    d
}

/// "Gradient": `min ‖Rφ − β‖²` subject to `lo ≤ φ ≤ hi`, by projected
/// Newton (Bertsekas 1982): at each iterate the ε-binding bounds (at a
/// bound with the gradient pushing outwards) are frozen, the free
/// parameters take the truncated Gauss–Newton step of the free
/// sub-problem (truncated at `max_cond`, so unreliable directions stay at
/// the start, as in [`tsvd`] with a prior), and the step is projected on
/// the box with an Armijo backtracking line search. `start` (clamped into
/// the box) is typically the prior model.
pub fn bounded(
    f: &Factored,
    bounds: &Bounds,
    max_cond: f64,
    start: &DVector<f64>,
) -> Result<BoundedFit, IdentifyError> {
    check_cond(max_cond)?;
    let n = f.r.ncols();
    for (what, v) in [
        ("lower bounds", &bounds.lo),
        ("upper bounds", &bounds.hi),
        ("start", start),
    ] {
        if v.len() != n {
            return Err(IdentifyError::Length {
                what: what.into(),
                expected: n,
                got: v.len(),
            });
        }
    }
    if (0..n).any(|i| !(bounds.lo[i] <= bounds.hi[i])) {
        return Err(IdentifyError::InvalidOption(
            "a lower bound exceeds its upper bound".into(),
        ));
    }
    let cost = |x: &DVector<f64>| (&f.r * x - &f.beta).norm_squared();
    let mut x = bounds.project(start);
    let mut fx = cost(&x);
    let mut iterations = 0;
    const MAX_IT: usize = 200;
    while iterations < MAX_IT {
        iterations += 1;
        let res = &f.beta - &f.r * &x;
        let grad = -2.0 * f.r.transpose() * &res;
        let eps = |i: usize| 1e-12 * (1.0 + bounds.hi[i].abs().max(bounds.lo[i].abs()));
        let free: Vec<usize> = (0..n)
            .filter(|&i| {
                !((x[i] <= bounds.lo[i] + eps(i) && grad[i] > 0.0) || (x[i] >= bounds.hi[i] - eps(i) && grad[i] < 0.0))
            })
            .collect();
        if free.is_empty() {
            break;
        }
        let rf = DMatrix::from_columns(&free.iter().map(|&i| f.r.column(i).clone_owned()).collect::<Vec<_>>());
        let df = gram_solve(&rf, &res, max_cond);
        let mut d = DVector::zeros(n);
        for (k, &i) in free.iter().enumerate() {
            d[i] = df[k];
        }
        // Projected Armijo backtracking.
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..40 {
            let xn = bounds.project(&(&x + &d * alpha));
            let fxn = cost(&xn);
            if fxn <= fx + 1e-4 * grad.dot(&(&xn - &x)) {
                accepted = Some((xn, fxn));
                break;
            }
            alpha *= 0.5;
        }
        let Some((xn, fxn)) = accepted else { break };
        let step = (&xn - &x).norm();
        let decrease = fx - fxn;
        x = xn;
        fx = fxn;
        if step <= 1e-12 * (1.0 + x.norm()) || decrease <= 1e-15 * (1.0 + fx) {
            break;
        }
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(IdentifyError::NonFinite("bounded estimate".into()));
    }
    let active = (0..n).filter(|&i| x[i] <= bounds.lo[i] || x[i] >= bounds.hi[i]).count();
    Ok(BoundedFit {
        phi: x,
        iterations,
        active,
        cost: fx,
    })
}

/// A bound on each body's centre of mass: `|c_k − center_k| ≤ radius`
/// per axis (body frame), `c = (m·c)/m`. The first moments are linear in
/// φ but this bound is not a box on them (`|h_k − m·center_k| ≤ radius·m`
/// couples `h` with `m`); [`bounded_com`] enforces it.
#[derive(Clone, Debug, PartialEq)]
pub struct ComBox {
    /// Centre of the box per body (m, body frame).
    pub center: Vec<[f64; 3]>,
    /// Half size of the box (m).
    pub radius: f64,
}

impl ComBox {
    /// Boxes about the prior model's centres of mass (the body origin for
    /// a massless body).
    pub fn from_prior(model: &Model, radius: f64) -> Self {
        ComBox {
            center: model
                .bodies
                .iter()
                .map(|b| b.inertia.com().unwrap_or([0.0; 3]))
                .collect(),
            radius,
        }
    }

    /// The largest `|c_k − center_k|` over the bodies of `phi` with a
    /// positive mass, and its body.
    pub fn worst(&self, layout: &ParamLayout, phi: &DVector<f64>) -> (f64, usize) {
        let mut worst = (0.0f64, 0);
        for b in 0..layout.nbodies {
            if let Some(c) = super::regressor::com_of(layout, phi, b) {
                for k in 0..3 {
                    let d = (c[k] - self.center[b][k]).abs();
                    if d > worst.0 {
                        worst = (d, b);
                    }
                }
            }
        }
        worst
    }
}

/// [`bounded`] with the centre-of-mass bound `com` as well: a fixed-point
/// iteration on box problems. With the masses `m̄` of the current
/// estimate, `|h_k − m·center_k| ≤ radius·m` becomes the box `h_k ∈
/// [m̄(center_k − radius), m̄(center_k + radius)]` (intersected with
/// `bounds`), which [`bounded`] solves; `m̄` is updated and the loop ends
/// when no mass moves by more than 1e-6 of itself (at most 20 rounds; on
/// humanoid38's logs it settles to ~1e-7 in 8 rounds, then alternates).
/// The last estimate's first moments are then clamped into the box of its
/// own masses, so the bound holds exactly (the clamp moves them by the
/// last round's mass change times the box size). With `sym`, `f` is the
/// factorization of `Ā·T`, the boxes are mapped to ψ and the result is
/// `T ψ`. `start` is a full φ (e.g. the prior).
pub fn bounded_com(
    f: &Factored,
    bounds: &Bounds,
    layout: &ParamLayout,
    com: &ComBox,
    max_cond: f64,
    start: &DVector<f64>,
    sym: Option<&Symmetry>,
) -> Result<BoundedFit, IdentifyError> {
    let nb = layout.nbodies;
    if com.center.len() != nb {
        return Err(IdentifyError::Length {
            what: "centre-of-mass boxes".into(),
            expected: nb,
            got: com.center.len(),
        });
    }
    if !(com.radius > 0.0 && com.radius.is_finite()) {
        return Err(IdentifyError::InvalidOption(format!(
            "centre-of-mass bound (--com-bound) {} m must be positive",
            com.radius
        )));
    }
    if start.len() != layout.len() || bounds.lo.len() != layout.len() {
        return Err(IdentifyError::Length {
            what: "start or bounds".into(),
            expected: layout.len(),
            got: start.len().min(bounds.lo.len()),
        });
    }
    let boxes = |phi: &DVector<f64>| {
        let mut b = bounds.clone();
        for body in 0..nb {
            let im = layout.mass(body);
            let m = phi[im].clamp(bounds.lo[im], bounds.hi[im]);
            for k in 0..3 {
                let i = layout.h(body, k);
                let (lo, hi) = (
                    m * (com.center[body][k] - com.radius),
                    m * (com.center[body][k] + com.radius),
                );
                b.lo[i] = bounds.lo[i].max(lo);
                b.hi[i] = bounds.hi[i].min(hi);
                if b.lo[i] > b.hi[i] {
                    (b.lo[i], b.hi[i]) = (lo, hi);
                }
            }
        }
        b
    };
    let mut phi = bounds.project(start);
    let (mut iterations, mut fit) = (0, None);
    for _ in 0..20 {
        let b = boxes(&phi);
        let (next, g) = match sym {
            Some(s) => {
                let mut bs = s.bounds(&b);
                for j in 0..bs.lo.len() {
                    if bs.lo[j] > bs.hi[j] {
                        let mid = 0.5 * (bs.lo[j] + bs.hi[j]);
                        (bs.lo[j], bs.hi[j]) = (mid, mid);
                    }
                }
                let g = bounded(f, &bs, max_cond, &s.reduce(&phi))?;
                (&s.t * &g.phi, g)
            }
            None => {
                let g = bounded(f, &b, max_cond, &phi)?;
                (g.phi.clone(), g)
            }
        };
        iterations += g.iterations;
        let change = (0..nb)
            .map(|body| {
                let i = layout.mass(body);
                (next[i] - phi[i]).abs() / phi[i].abs().max(f64::MIN_POSITIVE)
            })
            .fold(0.0, f64::max);
        phi = next;
        fit = Some(g);
        if change < 1e-6 {
            break;
        }
    }
    let fit = fit.ok_or_else(|| IdentifyError::Empty("no round of the bounded estimate".into()))?;
    let last = boxes(&phi);
    for body in 0..nb {
        for k in 0..3 {
            let i = layout.h(body, k);
            phi[i] = phi[i].clamp(last.lo[i], last.hi[i]);
        }
    }
    let x = match sym {
        Some(s) => s.reduce(&phi),
        None => phi.clone(),
    };
    let cost = (&f.r * &x - &f.beta).norm_squared();
    Ok(BoundedFit {
        phi,
        iterations,
        active: fit.active,
        cost,
    })
}

/// The left/right symmetry constraint as a reparametrization `φ = T ψ`.
///
/// Bodies are paired by the kinematic tree's mirror structure
/// ([`mirror_pairs`]), or by link name when it has none. A pair shares its mass; each first
/// moment (and inertia entry) component is either equal or opposite in the
/// two bodies (mirror images): the sign is read from the prior model, `−1`
/// when `|a + b| < |a − b|`, and when both are zero (ambiguous) the mirror
/// through the sagittal x–z plane is assumed (`m·c_y`, `I_xy`, `I_yz`
/// flip).
#[derive(Clone, Debug)]
pub struct Symmetry {
    /// `T` (len φ × len ψ), one ±1 per row.
    pub t: DMatrix<f64>,
    /// Paired bodies (left, right).
    pub pairs: Vec<(usize, usize)>,
}

fn mirror_name(name: &str) -> Option<String> {
    for (a, b) in [("l_", "r_"), ("left_", "right_")] {
        if let Some(rest) = name.strip_prefix(a) {
            return Some(format!("{b}{rest}"));
        }
    }
    for (a, b) in [("_l", "_r"), ("_left", "_right")] {
        if let Some(rest) = name.strip_suffix(a) {
            return Some(format!("{rest}{b}"));
        }
    }
    None
}

/// Tolerance (m) of the mirror test of joint placements in [`mirror_pairs`].
const MIRROR_TOL: f64 = 1e-4;

/// Is body `j`'s subtree the mirror image of body `i`'s: same joint
/// types, the pair's joint origins `(x, ±y, z)` in the common parent
/// (`top`) and equal joint-to-joint distances below, children pairwise
/// mirrored (matched greedily)? Appends the pairs.
fn mirrored(
    model: &Model,
    children: &[Vec<usize>],
    i: usize,
    j: usize,
    top: bool,
    out: &mut Vec<(usize, usize)>,
) -> bool {
    let (a, b) = (&model.bodies[i], &model.bodies[j]);
    let (pa, pb) = (a.placement.trans, b.placement.trans);
    let norm = |p: [f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    // At the root of the pair the origins mirror through the common
    // parent's x–z plane; inside the limbs, whose frames may be turned
    // differently on each side, the joint-to-joint distances agree.
    let placed = if top {
        (pa[0] - pb[0]).abs() <= MIRROR_TOL
            && (pa[1] + pb[1]).abs() <= MIRROR_TOL
            && (pa[2] - pb[2]).abs() <= MIRROR_TOL
    } else {
        (norm(pa) - norm(pb)).abs() <= MIRROR_TOL
    };
    if !placed
        || std::mem::discriminant(&a.kind) != std::mem::discriminant(&b.kind)
        || a.mimic.is_some() != b.mimic.is_some()
        || children[i].len() != children[j].len()
    {
        return false;
    }
    let start = out.len();
    out.push((i, j));
    let mut used = vec![false; children[j].len()];
    for &ci in &children[i] {
        let mut found = false;
        for (u, &cj) in children[j].iter().enumerate() {
            if used[u] {
                continue;
            }
            let mark = out.len();
            if mirrored(model, children, ci, cj, false, out) {
                used[u] = true;
                found = true;
                break;
            }
            out.truncate(mark);
        }
        if !found {
            out.truncate(start);
            return false;
        }
    }
    true
}

/// Left/right body pairs `(left, right)` from the kinematic tree's mirror
/// structure: two children of one body whose joint origins are mirror
/// images through its x–z plane (`y` of opposite sign, `|y| > 0.1 mm`;
/// the left one has `y > 0`), with the same joint types and mirrored
/// subtrees, pair with all their descendants. This needs no naming
/// convention (Talos: `leg_left_1_link`/`leg_right_1_link`,
/// `arm_left_7_link`/`arm_right_7_link`). Joint axes and frame rotations
/// are not compared: URDFs of mirrored limbs often flip them.
pub fn mirror_pairs(model: &Model) -> Vec<(usize, usize)> {
    let nb = model.nbodies();
    let mut children = vec![Vec::new(); nb];
    let mut roots = Vec::new();
    for (b, body) in model.bodies.iter().enumerate() {
        match body.parent {
            Some(p) => children[p].push(b),
            None => roots.push(b),
        }
    }
    let mut pairs = Vec::new();
    let mut paired = vec![false; nb];
    for sibs in children.iter().chain(std::iter::once(&roots)) {
        for &i in sibs {
            for &j in sibs {
                let yi = model.bodies[i].placement.trans[1];
                if i == j || paired[i] || paired[j] || yi <= MIRROR_TOL {
                    continue;
                }
                let mut found = Vec::new();
                if mirrored(model, &children, i, j, true, &mut found) {
                    for &(l, r) in &found {
                        paired[l] = true;
                        paired[r] = true;
                    }
                    pairs.extend(found);
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

/// Left/right body pairs by link name (`l_X`/`r_X`, `left_X`/`right_X`,
/// `X_l`/`X_r`, `X_left`/`X_right`).
pub fn name_pairs(model: &Model) -> Vec<(usize, usize)> {
    let mut pairs = Vec::new();
    for (i, b) in model.bodies.iter().enumerate() {
        if let Some(m) = mirror_name(&b.link_name) {
            if let Some(j) = model.bodies.iter().position(|x| x.link_name == m) {
                pairs.push((i, j));
            }
        }
    }
    pairs
}

impl Symmetry {
    /// Pairs the bodies of `model` by the tree's mirror structure
    /// ([`mirror_pairs`]); when that finds none, by name ([`name_pairs`]).
    /// No pair at all gives `T = I` (`pairs` empty: callers report it).
    pub fn new(model: &Model, layout: &ParamLayout) -> Self {
        let nb = model.nbodies();
        let mut pairs = mirror_pairs(model);
        if pairs.is_empty() {
            pairs = name_pairs(model);
        }
        let pb = layout.per_body();
        let n = layout.len();
        let mut col_of = vec![usize::MAX; n];
        let mut sign = vec![1.0; n];
        let mut ncols = 0;
        let right: Vec<Option<usize>> = (0..nb).map(|j| pairs.iter().find(|p| p.1 == j).map(|p| p.0)).collect();
        for b in 0..nb {
            if right[b].is_some() {
                continue;
            }
            for k in 0..pb {
                col_of[b * pb + k] = ncols + k;
            }
            ncols += pb;
        }
        let params = |b: usize| {
            super::regressor::parameters(model, layout)
                .rows(b * pb, pb)
                .clone_owned()
        };
        for (b, left) in right.iter().enumerate() {
            if let Some(l) = *left {
                let (pl, pr) = (params(l), params(b));
                for k in 0..pb {
                    col_of[b * pb + k] = col_of[l * pb + k];
                    let (a, c) = (pl[k], pr[k]);
                    let scale = 1e-12 * (1.0 + a.abs().max(c.abs()));
                    let flips_by_default = matches!(k, 2 | 5 | 8); // m·c_y, I_xy, I_yz
                    sign[b * pb + k] = if (a + c).abs() < (a - c).abs() - scale {
                        -1.0
                    } else if (a - c).abs() < (a + c).abs() - scale || k == 0 {
                        1.0
                    } else if flips_by_default {
                        -1.0
                    } else {
                        1.0
                    };
                }
            }
        }
        let mut t = DMatrix::zeros(n, ncols);
        for i in 0..n {
            t[(i, col_of[i])] = sign[i];
        }
        Symmetry { t, pairs }
    }

    /// `ψ` of a symmetric `φ` (the left body's values of each pair).
    pub fn reduce(&self, phi: &DVector<f64>) -> DVector<f64> {
        // T has orthogonal columns with 1 or 2 entries ±1: least squares.
        let tt = self.t.transpose();
        let counts = DVector::from_iterator(self.t.ncols(), self.t.column_iter().map(|c| c.norm_squared()));
        (tt * phi).component_div(&counts)
    }

    /// Bounds on ψ implied by bounds on φ = Tψ (their intersection per ψ).
    pub fn bounds(&self, b: &Bounds) -> Bounds {
        let m = self.t.ncols();
        let mut lo = DVector::from_element(m, f64::NEG_INFINITY);
        let mut hi = DVector::from_element(m, f64::INFINITY);
        for i in 0..self.t.nrows() {
            for j in 0..m {
                let s = self.t[(i, j)];
                if s != 0.0 {
                    let (l, h) = if s > 0.0 {
                        (b.lo[i], b.hi[i])
                    } else {
                        (-b.hi[i], -b.lo[i])
                    };
                    lo[j] = lo[j].max(l);
                    hi[j] = hi[j].min(h);
                }
            }
        }
        Bounds { lo, hi }
    }
}

/// RMS of `Āφ − b̄` over the rows: the force-estimation error of a
/// parameter set on a data set (N and N·m mixed, as the projected rows
/// are).
pub fn rms_error(p: &Projected, phi: &DVector<f64>) -> f64 {
    let r = &p.a * phi - &p.b;
    (r.norm_squared() / r.len().max(1) as f64).sqrt()
}

/// The first body with a negative (or zero) mass, if any.
pub fn negative_mass(layout: &ParamLayout, phi: &DVector<f64>) -> Option<usize> {
    (0..layout.nbodies).find(|&b| !(phi[layout.mass(b)] > 0.0))
}

/// Estimator of a row of the [`ResultsTable`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// [`tsvd`] with no prior (the lecture's pseudo-inverse).
    LeastSquares,
    /// [`bounded`] from the prior.
    Gradient,
}

/// One estimate in the table.
#[derive(Clone, Debug)]
pub struct Entry {
    /// Estimator.
    pub method: Method,
    /// With the symmetry constraint.
    pub symmetric: bool,
    /// Maximum condition number.
    pub max_cond: f64,
    /// The estimate φ (always full length).
    pub phi: DVector<f64>,
    /// The body with a negative mass, if any (the table's "n/a").
    pub negative_mass: Option<usize>,
    /// RMS force error on the identification set and each validation set.
    pub errors: Vec<f64>,
}

/// The lecture's results table.
#[derive(Clone, Debug)]
pub struct ResultsTable {
    /// Number of parameters without / with the symmetry constraint.
    pub nparams: [usize; 2],
    /// Condition number of the regressor without / with symmetry.
    pub cond: [f64; 2],
    /// The maximum condition numbers of the columns.
    pub max_conds: Vec<f64>,
    /// Every estimate.
    pub entries: Vec<Entry>,
}

/// Identifies on `train`, evaluates on `train` (direct validation) and on
/// each of `validation` (cross-validation), for both methods, every
/// `max_conds`, and without/with `symmetry`. `prior` is the start of the
/// gradient method; with `com` the gradient method also bounds the
/// centres of mass ([`bounded_com`]).
#[allow(clippy::too_many_arguments)]
pub fn results_table(
    layout: &ParamLayout,
    train: &Projected,
    validation: &[&Projected],
    prior: &DVector<f64>,
    bounds: &Bounds,
    com: Option<&ComBox>,
    symmetry: &Symmetry,
    max_conds: &[f64],
) -> Result<ResultsTable, IdentifyError> {
    let full = Factored::new(&train.a, &train.b)?;
    let reduced = Factored::new(&(&train.a * &symmetry.t), &train.b)?;
    let sym_bounds = symmetry.bounds(bounds);
    let sym_prior = symmetry.reduce(prior);
    let mut entries = Vec::new();
    for symmetric in [false, true] {
        let f = if symmetric { &reduced } else { &full };
        for method in [Method::LeastSquares, Method::Gradient] {
            for &max_cond in max_conds {
                let phi = match (method, symmetric, com) {
                    (Method::LeastSquares, false, _) => tsvd(f, max_cond, None)?.phi,
                    (Method::LeastSquares, true, _) => &symmetry.t * tsvd(f, max_cond, None)?.phi,
                    (Method::Gradient, false, None) => bounded(f, bounds, max_cond, prior)?.phi,
                    (Method::Gradient, true, None) => &symmetry.t * bounded(f, &sym_bounds, max_cond, &sym_prior)?.phi,
                    (Method::Gradient, false, Some(c)) => bounded_com(f, bounds, layout, c, max_cond, prior, None)?.phi,
                    (Method::Gradient, true, Some(c)) => {
                        bounded_com(f, bounds, layout, c, max_cond, prior, Some(symmetry))?.phi
                    }
                };
                let errors = std::iter::once(train)
                    .chain(validation.iter().copied())
                    .map(|p| rms_error(p, &phi))
                    .collect();
                entries.push(Entry {
                    method,
                    symmetric,
                    max_cond,
                    negative_mass: negative_mass(layout, &phi),
                    phi,
                    errors,
                });
            }
        }
    }
    Ok(ResultsTable {
        nparams: [full.r.ncols(), reduced.r.ncols()],
        cond: [full.condition_number(), reduced.condition_number()],
        max_conds: max_conds.to_vec(),
        entries,
    })
}

impl ResultsTable {
    /// The entry for these settings.
    pub fn get(&self, method: Method, symmetric: bool, max_cond: f64) -> Option<&Entry> {
        self.entries
            .iter()
            .find(|e| e.method == method && e.symmetric == symmetric && e.max_cond == max_cond)
    }

    /// Markdown, shaped like the lecture's table.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let nc = self.max_conds.len();
        s.push_str("| | |");
        for sym in ["without symmetry", "with symmetry"] {
            for _ in 0..nc {
                s.push_str(&format!(" {sym} |"));
            }
        }
        s.push('\n');
        s.push_str(&"|---".repeat(2 + 2 * nc));
        s.push_str("|\n");
        s.push_str("| parameters | |");
        for k in 0..2 {
            for _ in 0..nc {
                s.push_str(&format!(" {} |", self.nparams[k]));
            }
        }
        s.push('\n');
        s.push_str("| condition number of regressor | |");
        for k in 0..2 {
            for _ in 0..nc {
                s.push_str(&format!(" {:.3e} |", self.cond[k]));
            }
        }
        s.push('\n');
        s.push_str("| maximum condition number | |");
        for _ in 0..2 {
            for c in &self.max_conds {
                s.push_str(&format!(" {c:.0e} |"));
            }
        }
        s.push('\n');
        let nsets = self.entries.first().map(|e| e.errors.len()).unwrap_or(0);
        for method in [Method::LeastSquares, Method::Gradient] {
            for set in 0..nsets {
                let label = if set == 0 {
                    "direct validation".to_string()
                } else {
                    format!("cross validation ({set})")
                };
                let m = match method {
                    Method::LeastSquares => "least square",
                    Method::Gradient => "gradient",
                };
                s.push_str(&format!("| {m} | {label} |"));
                for sym in [false, true] {
                    for &c in &self.max_conds {
                        match self.get(method, sym, c) {
                            Some(e) if e.negative_mass.is_some() => s.push_str(" n/a |"),
                            Some(e) => s.push_str(&format!(" {:.3e} |", e.errors[set])),
                            None => s.push_str(" – |"),
                        }
                    }
                }
                s.push('\n');
            }
        }
        s.push_str("\nn/a: resulted in negative mass. Errors: RMS of N_u·A·φ − F_N over the rows (N, N·m).\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::regressor::tests::humanoid;
    use tauforge_linalg::testutil::{rand_mat, rng};

    fn problem(seed: u64, rows: usize, n: usize, spread: f64) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
        let mut g = rng(seed);
        let mut a = rand_mat(&mut g, rows, n);
        // Graded column scales: condition number ≈ spread.
        for j in 0..n {
            let s = spread.powf(-(j as f64) / (n as f64 - 1.0));
            a.column_mut(j).scale_mut(s);
        }
        let x = DVector::from_iterator(n, (0..n).map(|i| 1.0 + 0.1 * i as f64));
        let b = &a * &x;
        (a, b, x)
    }

    #[test]
    fn estimate_tsvd_exact_on_well_conditioned() {
        let (a, b, x) = problem(1, 60, 8, 10.0);
        let f = Factored::new(&a, &b).unwrap();
        let cond = f.condition_number();
        let sv = tauforge_linalg::svd::singular_values(&a).unwrap();
        assert!(
            (cond - sv[0] / sv[sv.len() - 1]).abs() < 1e-9 * cond,
            "{cond} vs {sv:?}"
        );
        let fit = tsvd(&f, 1e6, None).unwrap();
        assert_eq!(fit.kept, 8);
        assert!((&fit.phi - &x).norm() < 1e-10, "{}", (&fit.phi - &x).norm());
    }

    #[test]
    fn estimate_tsvd_truncates_and_keeps_prior() {
        let (a, b, x) = problem(2, 60, 8, 1e5);
        let f = Factored::new(&a, &b).unwrap();
        assert!(f.condition_number() > 1e3);
        let k = f.kept(1e2);
        assert!(k < 8, "kept {k}");
        let prior = DVector::from_element(8, 0.5);
        let fit = tsvd(&f, 1e2, Some(&prior)).unwrap();
        // The kept directions match the truth, the dropped ones the prior.
        let vk = f.kept_directions(1e2);
        let vd = f.v.columns(k, 8 - k).clone_owned();
        assert!((vk.transpose() * (&fit.phi - &x)).norm() < 1e-9);
        assert!((vd.transpose() * (&fit.phi - &prior)).norm() < 1e-9);
        assert!(fit.cond_kept <= 1e2);
    }

    #[test]
    fn estimate_bounded_matches_unconstrained_inside_and_respects_bounds() {
        let (a, b, x) = problem(3, 60, 8, 100.0);
        let f = Factored::new(&a, &b).unwrap();
        let wide = Bounds {
            lo: DVector::from_element(8, -10.0),
            hi: DVector::from_element(8, 10.0),
        };
        let fit = bounded(&f, &wide, 1e6, &DVector::zeros(8)).unwrap();
        assert!((&fit.phi - &x).norm() < 1e-8, "{}", (&fit.phi - &x).norm());
        assert_eq!(fit.active, 0);
        // Force x_7 (truth 1.7) below 1.2: the bound must be active, and the
        // result must satisfy the KKT conditions of the box QP.
        let mut hi = wide.hi.clone();
        hi[7] = 1.2;
        let tight = Bounds {
            lo: wide.lo.clone(),
            hi,
        };
        let fit = bounded(&f, &tight, 1e6, &DVector::zeros(8)).unwrap();
        assert!((fit.phi[7] - 1.2).abs() < 1e-12, "{}", fit.phi[7]);
        let grad = 2.0 * f.r.transpose() * (&f.r * &fit.phi - &f.beta);
        for i in 0..7 {
            assert!(grad[i].abs() < 1e-8 * (1.0 + grad.norm()), "grad[{i}] = {}", grad[i]);
        }
        assert!(grad[7] < 0.0, "pushing against the upper bound");
    }

    #[test]
    fn estimate_symmetry_pairs_humanoid() {
        let model = humanoid();
        let layout = ParamLayout::new(&model, false);
        let sym = Symmetry::new(&model, &layout);
        println!(
            "estimate symmetry: {} pairs, {} → {} parameters",
            sym.pairs.len(),
            layout.len(),
            sym.t.ncols()
        );
        assert_eq!(sym.pairs.len(), 13, "6 leg + 7 arm links per side");
        assert_eq!(sym.t.ncols(), layout.len() - 4 * sym.pairs.len());
        // The CAD humanoid is mirror-symmetric: φ = T·reduce(φ).
        let phi = crate::regressor::parameters(&model, &layout);
        let back = &sym.t * sym.reduce(&phi);
        assert!((&back - &phi).norm() < 1e-9 * phi.norm(), "{}", (&back - &phi).norm());
    }

    #[test]
    fn estimate_symmetry_pairs_talos_by_mirror_structure() {
        let Some((_, _, model)) = crate::regressor::tests::talos_reduced() else {
            return;
        };
        let layout = ParamLayout::new(&model, false);
        let by_name = name_pairs(&model);
        let sym = Symmetry::new(&model, &layout);
        let name = |b: usize| model.bodies[b].link_name.clone();
        let pairs: Vec<(String, String)> = sym.pairs.iter().map(|&(l, r)| (name(l), name(r))).collect();
        println!(
            "estimate symmetry talos_reduced: {} pairs by name (the matching before the mirror structure), {} by mirror structure, {} → {} parameters: {pairs:?}",
            by_name.len(),
            sym.pairs.len(),
            layout.len(),
            sym.t.ncols()
        );
        assert!(by_name.is_empty(), "Talos' names are leg_left_1_link, not l_…");
        for (l, r) in [
            ("leg_left_1_link", "leg_right_1_link"),
            ("leg_left_6_link", "leg_right_6_link"),
            ("arm_left_1_link", "arm_right_1_link"),
            ("arm_left_7_link", "arm_right_7_link"),
        ] {
            assert!(pairs.contains(&(l.into(), r.into())), "{l}/{r} paired: {pairs:?}");
        }
        // Every pair is left/right by name too (the structure finds no
        // wrong pair), and no body is in two pairs.
        for (l, r) in &pairs {
            assert_eq!(l.replace("left", "right"), *r);
        }
        let mut seen: Vec<usize> = sym.pairs.iter().flat_map(|&(l, r)| [l, r]).collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 2 * sym.pairs.len());
        assert_eq!(sym.t.ncols(), layout.len() - 4 * sym.pairs.len());
    }

    #[test]
    fn estimate_com_bound_is_a_bound_on_the_com() {
        // Two bodies; the data put body 1 (10 g) with its CoM 2 m from its
        // box centre. A box on m·c scaled by the mass bound (the old
        // `Bounds::from_prior` radius) lets it through; `bounded_com` keeps
        // |c − centre| ≤ radius per axis.
        let layout = ParamLayout {
            nbodies: 2,
            with_inertia: false,
        };
        let mut g = rng(7);
        let a = rand_mat(&mut g, 40, 8);
        let truth = DVector::from_vec(vec![5.0, 0.5, 0.1, -0.2, 0.01, 0.02, 0.0, 0.0]);
        let b = &a * &truth;
        let f = Factored::new(&a, &b).unwrap();
        let mut lo = DVector::from_element(8, -10.0);
        let mut hi = DVector::from_element(8, 10.0);
        (lo[0], hi[0], lo[4], hi[4]) = (1e-3, 15.0, 1e-3, 3.0);
        // The old radius bound, |m·c|_k ≤ m_hi · 0.5.
        for k in 1..4 {
            (lo[k], hi[k], lo[4 + k], hi[4 + k]) = (-7.5, 7.5, -1.5, 1.5);
        }
        let bounds = Bounds { lo, hi };
        let prior = DVector::from_vec(vec![4.0, 0.4, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0]);
        let com = ComBox {
            center: vec![[0.1, 0.0, 0.0], [0.0; 3]],
            radius: 0.5,
        };
        let old = bounded(&f, &bounds, 1e6, &prior).unwrap();
        let new = bounded_com(&f, &bounds, &layout, &com, 1e6, &prior, None).unwrap();
        let (w_old, w_new) = (com.worst(&layout, &old.phi), com.worst(&layout, &new.phi));
        println!(
            "estimate CoM bound: box on m·c gives |c − centre| up to {:.3} m (body {}), bounded_com {:.6} m; cost {:.3e} vs {:.3e}",
            w_old.0, w_old.1, w_new.0, old.cost, new.cost
        );
        assert!(w_old.0 > 1.0, "the data pull the CoM out: {}", w_old.0);
        assert!(w_new.0 <= 0.5 + 1e-12, "{}", w_new.0);
        assert!(new.phi[0] > 4.9 && new.phi[0] < 5.1, "body 0 fits: {}", new.phi[0]);
        // A bound that does not bind changes nothing.
        let wide = ComBox {
            center: com.center.clone(),
            radius: 3.0,
        };
        let free = bounded_com(&f, &bounds, &layout, &wide, 1e6, &prior, None).unwrap();
        assert!((&free.phi - &truth).norm() < 1e-8, "{}", (&free.phi - &truth).norm());
    }

    #[test]
    fn estimate_table_marks_negative_mass() {
        // Two bodies; the first estimate has a negative mass on body 1.
        let layout = ParamLayout {
            nbodies: 2,
            with_inertia: false,
        };
        let good = DVector::from_vec(vec![1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0]);
        let mut bad = good.clone();
        bad[4] = -0.5;
        assert_eq!(negative_mass(&layout, &bad), Some(1));
        assert_eq!(negative_mass(&layout, &good), None);
        let entry = |method, phi: &DVector<f64>, e: f64| Entry {
            method,
            symmetric: false,
            max_cond: 1e3,
            negative_mass: negative_mass(&layout, phi),
            phi: phi.clone(),
            errors: vec![e, 2.0 * e],
        };
        let table = ResultsTable {
            nparams: [8, 8],
            cond: [1e4, 1e4],
            max_conds: vec![1e3],
            entries: vec![
                entry(Method::LeastSquares, &bad, 0.5),
                entry(Method::Gradient, &good, 0.25),
            ],
        };
        let md = table.markdown();
        println!("{md}");
        let ls: Vec<&str> = md.lines().filter(|l| l.starts_with("| least square")).collect();
        assert_eq!(ls.len(), 2);
        assert!(ls.iter().all(|l| l.contains("n/a")), "{md}");
        assert!(md.contains("| gradient | cross validation (1) | 5.000e-1 |"), "{md}");
    }
}
