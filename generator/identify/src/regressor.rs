//! The inertial-parameter regressor of the lecture's "Inertial Parameters"
//! slide:
//!
//!   M(θ, φ)θ̈ + c(θ, θ̇, φ) + g(θ, φ) = Sᵀτ + J_cᵀ(θ) f_c,
//!   F(θ, θ̇, θ̈, φ) = A(θ, θ̇, θ̈)·φ          [Mayeda et al. 1984].
//!
//! φ holds, per body `i` (in body order), `(m_i, m_i·c_i)` — 4 numbers — and
//! optionally the 6 entries `(Ixx, Ixy, Ixz, Iyy, Iyz, Izz)` of the
//! rotational inertia about the body origin (10 numbers). The dynamics are
//! linear in these, not in `c_i`: identify `h_i = m_i·c_i`, then recover
//! `c_i = h_i / m_i` ([`com_of`]).
//!
//! "Computing the Regressor": `A` comes from numerical inverse dynamics
//! (the engine's RNEA) and finite differences in φ. Because `F` is exactly
//! linear in φ, a **unit** perturbation of one parameter about `φ = 0`
//! gives that parameter's column with no truncation error:
//! `A[:, k] = RNEA(θ, θ̇, θ̈; φ₀ + e_k) − RNEA(θ, θ̇, θ̈; φ₀)`. No symbolic
//! derivation, any tree.
//!
//! When the inertias are left out (as in the lecture: "Omit moments of
//! inertia"), the rotational inertias about the body origins are held at
//! the prior model's values; their contribution is the known column
//! [`Regressor::fixed`], so `F = A·φ + fixed` holds exactly.

use super::{check_len, IdentifyError};
use nalgebra::{DMatrix, DVector};
use tauforge::engine::data::Data;
use tauforge::engine::rnea::rnea;
use tauforge::engine::spatial::Inertia;
use tauforge::model::{BodyInertia, Model};

/// Which inertial parameters φ holds, per body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParamLayout {
    /// Number of bodies.
    pub nbodies: usize,
    /// Include the 6 inertia entries about each body origin.
    pub with_inertia: bool,
}

/// Names of the per-body parameters, in φ order.
pub const PARAM_NAMES: [&str; 10] = ["m", "mcx", "mcy", "mcz", "ixx", "ixy", "ixz", "iyy", "iyz", "izz"];

impl ParamLayout {
    /// The layout for `model`.
    pub fn new(model: &Model, with_inertia: bool) -> Self {
        ParamLayout {
            nbodies: model.nbodies(),
            with_inertia,
        }
    }
    /// Parameters per body: 4, or 10 with inertias.
    pub fn per_body(&self) -> usize {
        if self.with_inertia {
            10
        } else {
            4
        }
    }
    /// Length of φ.
    pub fn len(&self) -> usize {
        self.nbodies * self.per_body()
    }
    /// True when φ is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Index of body `b`'s mass in φ.
    pub fn mass(&self, b: usize) -> usize {
        b * self.per_body()
    }
    /// Index of component `k` (0..3) of body `b`'s `m·c` in φ.
    pub fn h(&self, b: usize, k: usize) -> usize {
        b * self.per_body() + 1 + k
    }
    /// `(body, index within the body)` of parameter `i`.
    pub fn split(&self, i: usize) -> (usize, usize) {
        (i / self.per_body(), i % self.per_body())
    }
    /// A readable name of parameter `i`: `link.m`, `link.mcx`, ….
    pub fn name(&self, model: &Model, i: usize) -> String {
        let (b, k) = self.split(i);
        let link = model.bodies.get(b).map(|x| x.link_name.as_str()).unwrap_or("?");
        format!("{link}.{}", PARAM_NAMES[k])
    }
}

/// φ of `model`'s bodies.
pub fn parameters(model: &Model, layout: &ParamLayout) -> DVector<f64> {
    let mut phi = DVector::zeros(layout.len());
    for (b, body) in model.bodies.iter().enumerate() {
        let p = body_params(&body.inertia);
        for k in 0..layout.per_body() {
            phi[b * layout.per_body() + k] = p[k];
        }
    }
    phi
}

fn body_params(i: &BodyInertia) -> [f64; 10] {
    let io = &i.inertia_o;
    [
        i.mass, i.h[0], i.h[1], i.h[2], io[0][0], io[0][1], io[0][2], io[1][1], io[1][2], io[2][2],
    ]
}

fn body_inertia(p: &[f64; 10]) -> BodyInertia {
    BodyInertia {
        mass: p[0],
        h: [p[1], p[2], p[3]],
        inertia_o: [[p[4], p[5], p[6]], [p[5], p[7], p[8]], [p[6], p[8], p[9]]],
    }
}

/// A copy of `model` with the parameters φ. Without inertias in the layout
/// the rotational inertia about each body origin is kept from `model` (the
/// convention of [`Regressor::fixed`]), so the returned model's inverse
/// dynamics is exactly `A·φ + fixed`.
pub fn with_parameters(model: &Model, layout: &ParamLayout, phi: &DVector<f64>) -> Result<Model, IdentifyError> {
    check_len("φ", phi.as_slice(), layout.len())?;
    if layout.nbodies != model.nbodies() {
        return Err(IdentifyError::Length {
            what: "layout bodies".into(),
            expected: model.nbodies(),
            got: layout.nbodies,
        });
    }
    let mut out = model.clone();
    for (b, body) in out.bodies.iter_mut().enumerate() {
        let mut p = body_params(&body.inertia);
        for k in 0..layout.per_body() {
            p[k] = phi[b * layout.per_body() + k];
        }
        body.inertia = body_inertia(&p);
    }
    Ok(out)
}

/// Centre of mass `c_i = (m·c)_i / m_i` of body `b` from φ, `None` when
/// the mass is not positive.
pub fn com_of(layout: &ParamLayout, phi: &DVector<f64>, b: usize) -> Option<[f64; 3]> {
    let m = phi[layout.mass(b)];
    if m > 0.0 {
        Some([
            phi[layout.h(b, 0)] / m,
            phi[layout.h(b, 1)] / m,
            phi[layout.h(b, 2)] / m,
        ])
    } else {
        None
    }
}

/// `F = A·φ + fixed` at one sample (dim NV rows, [`ParamLayout::len`]
/// columns). `F` is the generalized force of the equation of motion, `Sᵀτ
/// + J_cᵀf_c`; for a floating base rows 0..6 are the base wrench in the
/// base frame, as [`rnea`] returns it.
#[derive(Clone, Debug)]
pub struct Regressor {
    /// `A(θ, θ̇, θ̈)` (NV × len φ).
    pub a: DMatrix<f64>,
    /// The contribution of the parameters not in φ (the prior inertias
    /// about the body origins when the layout omits them; zero otherwise).
    pub fixed: DVector<f64>,
}

fn check_inputs(prior: &Model, layout: &ParamLayout, q: &[f64], v: &[f64], a: &[f64]) -> Result<(), IdentifyError> {
    check_len("q", q, prior.nq)?;
    check_len("v", v, prior.nv)?;
    check_len("a", a, prior.nv)?;
    if layout.nbodies != prior.nbodies() {
        return Err(IdentifyError::Length {
            what: "layout bodies".into(),
            expected: prior.nbodies(),
            got: layout.nbodies,
        });
    }
    Ok(())
}

/// The base point φ₀ of the differences: zero for the identified
/// parameters, the prior's values for the others.
fn base_params(prior: &Model, layout: &ParamLayout) -> Vec<[f64; 10]> {
    prior
        .bodies
        .iter()
        .map(|b| {
            let mut p = body_params(&b.inertia);
            for x in p.iter_mut().take(layout.per_body()) {
                *x = 0.0;
            }
            p
        })
        .collect()
}

/// The regressor at `(q, v, a)` by RNEA and unit finite differences in φ,
/// literally: `1 + len φ` full RNEA calls (the reference for
/// [`regressor`]). `prior` supplies the inertias held fixed when the
/// layout omits them.
pub fn regressor_by_differences(
    prior: &Model,
    layout: &ParamLayout,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<Regressor, IdentifyError> {
    check_inputs(prior, layout, q, v, a)?;
    let mut data = Data::<f64>::new(prior);
    let base = base_params(prior, layout);
    for (b, p) in base.iter().enumerate() {
        data.set_inertia(b, &body_inertia(p));
    }
    let f0 = DVector::from_column_slice(rnea(prior, &mut data, q, v, a));
    let mut amat = DMatrix::zeros(prior.nv, layout.len());
    for b in 0..layout.nbodies {
        // The RNEA evaluates body forces in centre-of-mass form, exact for
        // a positive mass: around a massless body, difference between
        // φ₀ + e_m and φ₀ + e_m + e_k instead (the same column: F is
        // linear in φ).
        let mut lo = base[b];
        if !(lo[0] > 0.0) {
            lo[0] += 1.0;
        }
        data.set_inertia(b, &body_inertia(&lo));
        let f_lo = rnea(prior, &mut data, q, v, a).to_vec();
        for k in 0..layout.per_body() {
            let mut p = lo;
            p[k] += 1.0; // unit perturbation: exact, F is linear in φ
            data.set_inertia(b, &body_inertia(&p));
            let f = rnea(prior, &mut data, q, v, a);
            let col = b * layout.per_body() + k;
            for r in 0..prior.nv {
                amat[(r, col)] = f[r] - f_lo[r];
            }
        }
        data.set_inertia(b, &body_inertia(&base[b]));
    }
    if amat.iter().chain(f0.iter()).any(|x| !x.is_finite()) {
        return Err(IdentifyError::NonFinite("regressor".into()));
    }
    Ok(Regressor { a: amat, fixed: f0 })
}

/// The regressor at `(q, v, a)`: the same unit finite differences as
/// [`regressor_by_differences`], evaluated without redundant work. The
/// RNEA forward pass (body velocities and accelerations) does not depend
/// on φ, and a unit perturbation of body `b`'s parameters changes only
/// body `b`'s force `f_b = I_k a_b + v_b ×* I_k v_b` (`I_k` the unit
/// inertia of parameter `k`), which the backward pass carries to `b`'s
/// ancestors only. So one forward pass, then per parameter the backward
/// pass along one branch: the difference `RNEA(φ₀ + e_k) − RNEA(φ₀)`
/// exactly (tested against [`regressor_by_differences`]).
pub fn regressor(
    prior: &Model,
    layout: &ParamLayout,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<Regressor, IdentifyError> {
    check_inputs(prior, layout, q, v, a)?;
    let mut data = Data::<f64>::new(prior);
    let base = base_params(prior, layout);
    for (b, p) in base.iter().enumerate() {
        data.set_inertia(b, &body_inertia(p));
    }
    // Forward pass (and the fixed part) with φ₀.
    let f0 = DVector::from_column_slice(rnea(prior, &mut data, q, v, a));
    let mut amat = DMatrix::zeros(prior.nv, layout.len());
    let mut out = [0.0; 6];
    for b in 0..layout.nbodies {
        for k in 0..layout.per_body() {
            let mut p = [0.0; 10];
            p[k] = 1.0;
            let unit = Inertia::<f64>::from_body(&body_inertia(&p));
            let (vb, ab) = (data.v[b], data.a[b]);
            let mut f = unit.mul_motion(&ab).add(&vb.cross_force(&unit.mul_motion(&vb)));
            let col = b * layout.per_body() + k;
            let mut cursor = Some(b);
            while let Some(j) = cursor {
                let joint = data.joints[j];
                joint.s_tr_mul(&f, &mut out);
                let iv = data.idx_v[j];
                match data.mimic[j] {
                    None => {
                        for (r, o) in out.iter().enumerate().take(joint.nv()) {
                            amat[(iv + r, col)] += o;
                        }
                    }
                    Some((m, _)) => amat[(iv, col)] += m * out[0],
                }
                if data.parents[j].is_some() {
                    f = data.li_m_i[j].act_force(&f);
                }
                cursor = data.parents[j];
            }
        }
    }
    if amat.iter().chain(f0.iter()).any(|x| !x.is_finite()) {
        return Err(IdentifyError::NonFinite("regressor".into()));
    }
    Ok(Regressor { a: amat, fixed: f0 })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use rand::Rng;
    use tauforge::engine::contact::{contact_jacobian, Contact};
    use tauforge::engine::rnea::rnea_with_fext;
    use tauforge::engine::spatial::Force;
    use tauforge::model::urdf::{load, LoadOptions};

    pub(crate) fn humanoid() -> Model {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        load(path, &LoadOptions::default()).expect("humanoid38 loads")
    }

    /// talos_reduced from example-robot-data (`$EXAMPLE_ROBOT_DATA`, else
    /// the oracle venv of `tests/oracle`): its path, text and model. In CI
    /// (`CI` set) a missing data set fails the test; elsewhere the test is
    /// skipped with a loud message.
    pub(crate) fn talos_reduced() -> Option<(String, String, Model)> {
        let mut dirs: Vec<std::path::PathBuf> = std::env::var_os("EXAMPLE_ROBOT_DATA")
            .map(Into::into)
            .into_iter()
            .collect();
        let lib = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/oracle/.venv/lib");
        if let Ok(rd) = std::fs::read_dir(&lib) {
            for e in rd.flatten() {
                dirs.push(
                    e.path()
                        .join("site-packages/cmeel.prefix/share/example-robot-data/robots"),
                );
            }
        }
        let Some(path) = dirs
            .iter()
            .map(|d| d.join("talos_data/robots/talos_reduced.urdf"))
            .find(|p| p.is_file())
        else {
            assert!(
                std::env::var_os("CI").is_none(),
                "example-robot-data not found in CI (set EXAMPLE_ROBOT_DATA)"
            );
            eprintln!("\n!!!!!!!! SKIPPED: example-robot-data not found (set EXAMPLE_ROBOT_DATA) — talos_reduced test NOT RUN !!!!!!!!\n");
            return None;
        };
        let path = path.to_str().expect("utf-8 path").to_string();
        let text = std::fs::read_to_string(&path).expect("talos_reduced.urdf reads");
        let model = load(&path, &LoadOptions::default())
            .or_else(|_| {
                load(
                    &path,
                    &LoadOptions {
                        lenient: true,
                        ..Default::default()
                    },
                )
            })
            .expect("talos_reduced loads");
        Some((path, text, model))
    }

    fn random_state(model: &Model, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut g = tauforge_linalg::testutil::rng(seed);
        let mut q = model.neutral();
        for x in q.iter_mut().skip(7) {
            *x = g.gen_range(-0.5..0.5);
        }
        let quat: [f64; 4] = [0.1, -0.2, 0.3, 0.9];
        let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
        for k in 0..4 {
            q[3 + k] = quat[k] / n;
        }
        q[0..3].copy_from_slice(&[0.1, -0.2, 0.8]);
        let v: Vec<f64> = (0..model.nv).map(|_| g.gen_range(-1.0..1.0)).collect();
        let a: Vec<f64> = (0..model.nv).map(|_| g.gen_range(-2.0..2.0)).collect();
        (q, v, a)
    }

    fn rel_err(x: &DVector<f64>, y: &[f64]) -> f64 {
        let y = DVector::from_column_slice(y);
        (x - &y).norm() / y.norm()
    }

    #[test]
    fn regressor_matches_rnea_with_and_without_inertias() {
        let model = humanoid();
        let (q, v, a) = random_state(&model, 7);
        let tau = rnea(&model, &mut Data::new(&model), &q, &v, &a).to_vec();
        for with_inertia in [false, true] {
            let layout = ParamLayout::new(&model, with_inertia);
            let reg = regressor(&model, &layout, &q, &v, &a).unwrap();
            let phi = parameters(&model, &layout);
            let f = &reg.a * &phi + &reg.fixed;
            let e = rel_err(&f, &tau);
            println!("regressor with_inertia={with_inertia}: |A·φ + fixed − RNEA|/|RNEA| = {e:.2e}");
            assert!(e < 1e-9, "{e}");
            if with_inertia {
                assert!(
                    reg.fixed.norm() < 1e-12 * f.norm(),
                    "fixed part must vanish with all parameters"
                );
            }
        }
    }

    #[test]
    fn regressor_equals_plain_finite_differences() {
        let model = humanoid();
        for with_inertia in [false, true] {
            let layout = ParamLayout::new(&model, with_inertia);
            let (q, v, a) = random_state(&model, 9);
            let fast = regressor(&model, &layout, &q, &v, &a).unwrap();
            let slow = regressor_by_differences(&model, &layout, &q, &v, &a).unwrap();
            let e = (&fast.a - &slow.a).norm() / slow.a.norm();
            assert!(e < 1e-12, "{e}");
            assert!((&fast.fixed - &slow.fixed).norm() <= 1e-12 * (1.0 + slow.fixed.norm()));
        }
    }

    #[test]
    fn regressor_linear_in_phi_for_another_model() {
        // A·φ' equals RNEA of a model with different parameters φ', with the
        // regressor built from the prior: A does not depend on φ.
        let model = humanoid();
        let layout = ParamLayout::new(&model, true);
        let (q, v, a) = random_state(&model, 11);
        let reg = regressor(&model, &layout, &q, &v, &a).unwrap();
        let mut phi = parameters(&model, &layout);
        let mut g = tauforge_linalg::testutil::rng(3);
        for x in phi.iter_mut() {
            *x *= g.gen_range(0.5..2.0);
        }
        let other = with_parameters(&model, &layout, &phi).unwrap();
        let tau = rnea(&other, &mut Data::new(&other), &q, &v, &a).to_vec();
        let e = rel_err(&(&reg.a * &phi + &reg.fixed), &tau);
        assert!(e < 1e-9, "{e}");
    }

    #[test]
    fn regressor_with_contact_wrenches_as_inputs() {
        // RNEA with the sole wrenches as external forces equals
        // A·φ + fixed − J_cᵀ f (the LOCAL contact Jacobian), the convention
        // partial force measurement relies on.
        let model = humanoid();
        let layout = ParamLayout::new(&model, false);
        let (q, v, a) = random_state(&model, 5);
        let soles = ["l_sole", "r_sole"].map(|n| model.frame_id(n).unwrap());
        let contacts: Vec<Contact> = soles.iter().map(|&frame| Contact::Flat6D { frame }).collect();
        let wrench = [
            [10.0, -20.0, 300.0, 4.0, -7.0, 1.5],
            [-5.0, 12.0, 250.0, -3.0, 6.0, -0.5],
        ];
        let mut data = Data::<f64>::new(&model);
        let mut fext = vec![Force::zero(); model.nbodies()];
        for (c, &f) in soles.iter().enumerate() {
            let b = model.frames[f].body.unwrap();
            let w = Force {
                lin: [wrench[c][0], wrench[c][1], wrench[c][2]],
                ang: [wrench[c][3], wrench[c][4], wrench[c][5]],
            };
            fext[b] = fext[b].add(&data.frame_placements[f].act_force(&w));
        }
        let tau = rnea_with_fext(&model, &mut data, &q, &v, &a, &fext).to_vec();
        let (mut jc, mut drift) = (Vec::new(), Vec::new());
        contact_jacobian(&model, &mut data, &q, &v, &contacts, &mut jc, &mut drift);
        let jc = DMatrix::from_row_slice(12, model.nv, &jc);
        let f = DVector::from_iterator(12, wrench.iter().flatten().copied());
        let reg = regressor(&model, &layout, &q, &v, &a).unwrap();
        let phi = parameters(&model, &layout);
        let pred = &reg.a * &phi + &reg.fixed - jc.transpose() * f;
        let e = rel_err(&pred, &tau);
        println!("regressor with contact wrenches: rel err {e:.2e}");
        assert!(e < 1e-9, "{e}");
    }

    #[test]
    fn regressor_com_recovered_from_first_moment() {
        let model = humanoid();
        let layout = ParamLayout::new(&model, false);
        let phi = parameters(&model, &layout);
        for (b, body) in model.bodies.iter().enumerate() {
            match (com_of(&layout, &phi, b), body.inertia.com()) {
                (Some(c), Some(c0)) => {
                    for k in 0..3 {
                        assert!((c[k] - c0[k]).abs() < 1e-15);
                    }
                }
                (None, None) => {}
                other => panic!("body {b}: {other:?}"),
            }
        }
        let back = with_parameters(&model, &layout, &phi).unwrap();
        assert_eq!(back, model);
    }

    #[test]
    fn regressor_rejects_bad_lengths() {
        let model = humanoid();
        let layout = ParamLayout::new(&model, false);
        let q = model.neutral();
        let err = regressor(&model, &layout, &q, &[0.0; 3], &vec![0.0; model.nv]).unwrap_err();
        assert!(matches!(err, IdentifyError::Length { .. }), "{err}");
    }
}
