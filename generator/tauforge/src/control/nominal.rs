//! Nominal pose with every contact flat on the ground (the static pose
//! `θ₀` about which Mason, Righetti & Schaal 2014 linearize, §II-B, eqs.
//! (8)–(12), requires all contacts to hold: `J_c θ̇ = 0`, eq. (3)).
//!
//! [`nominal_pose_flat`] starts from
//! [`super::linearize::nominal_pose_on_ground`] (the first contact, the
//! *anchor*, flat at `z = 0`) and, if another contact is off the ground,
//! corrects the joints that move only that contact with a damped
//! Gauss–Newton (minimum-norm, Levenberg–Marquardt) inverse kinematics.
//!
//! Constraints, per non-anchor contact:
//! - [`Contact::Flat6D`]: the height `z` of the frame origin and the two
//!   tilt components `(e_x, e_y)` of the frame's z axis `e = R_world,frame ẑ`
//!   in world axes (flat ⇔ `e = ẑ`, also checked `e_z > 0`: z axis up);
//! - [`Contact::Point3D`]: the height `z`.
//!
//! The frame's yaw and `x, y` are free. Unknowns: the joints on the
//! kinematic path from the base to each non-anchor contact that are not on
//! the anchor's path (so the base, which is re-derived from the anchor at
//! every iteration, does not move with them).

use super::linearize::{nominal_pose_on_ground, LinearizeError};
use crate::engine::contact::Contact;
use crate::engine::data::Data;
use crate::engine::jacobian::{frame_jacobian, ReferenceFrame};
use crate::engine::kinematics::{forward_kinematics, frame_placement};
use crate::model::{JointKind, Model};
use nalgebra::{DMatrix, DVector};

/// Options of [`nominal_pose_flat`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct NominalOptions {
    /// A contact whose height (m) and tilt components are all below this
    /// is already on the ground: no IK is run if every contact is (default
    /// `1e-9`).
    pub on_ground_tol: f64,
    /// The IK stops when every height and tilt component is below this
    /// (default `1e-10`).
    pub converge_tol: f64,
    /// Gauss–Newton iterations before [`NominalError::NotConverged`]
    /// (default 50).
    pub max_iterations: usize,
    /// Largest accepted total correction of one joint, rad or m (default
    /// 0.5); beyond it [`NominalError::CorrectionTooLarge`].
    pub max_correction: f64,
    /// Largest step of one joint in one iteration (default 0.1): longer
    /// steps are scaled down as a whole (direction kept).
    pub max_step: f64,
    /// Levenberg–Marquardt damping `λ²` of `Δ = Jᵀ(JJᵀ + λ²I)⁻¹(−r)`
    /// (default `1e-12`; the Gauss–Newton limit, still well defined when
    /// `J` is rank deficient).
    pub damping: f64,
}

impl Default for NominalOptions {
    fn default() -> Self {
        NominalOptions {
            on_ground_tol: 1e-9,
            converge_tol: 1e-10,
            max_iterations: 50,
            max_correction: 0.5,
            max_step: 0.1,
            damping: 1e-12,
        }
    }
}

/// Why [`nominal_pose_flat`] failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NominalError {
    /// Bad model, lengths or frames (from the anchor placement).
    #[error("{0}")]
    Linearize(#[from] LinearizeError),
    /// An option is out of range.
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// A flat contact's z axis points down (upside-down sole).
    #[error("contact frame {name} (#{frame}) has its z axis pointing down (e_z = {ez})")]
    UpsideDown {
        /// Frame index.
        frame: usize,
        /// Frame name.
        name: String,
        /// World z component of the frame's z axis.
        ez: f64,
    },
    /// The IK did not converge.
    #[error("contact frame {name} (#{frame}) not flat after {iterations} iterations: height {height:e} m, tilt ({tilt_x:e}, {tilt_y:e})")]
    NotConverged {
        /// The worst frame.
        frame: usize,
        /// Its name.
        name: String,
        /// Iterations done.
        iterations: usize,
        /// Remaining height (m).
        height: f64,
        /// Remaining x tilt component (0 for point contacts).
        tilt_x: f64,
        /// Remaining y tilt component (0 for point contacts).
        tilt_y: f64,
    },
    /// A joint moved more than [`NominalOptions::max_correction`].
    #[error("joint {name} (q index {q_index}) needs a correction of {delta} rad, more than the bound {bound}")]
    CorrectionTooLarge {
        /// Joint name.
        name: String,
        /// Index in `q`.
        q_index: usize,
        /// The correction reached.
        delta: f64,
        /// The bound.
        bound: f64,
    },
}

/// One joint corrected by the IK.
#[derive(Clone, Debug, PartialEq)]
pub struct JointCorrection {
    /// Index in `q` (the joint angle is `joints[q_index − 7]`).
    pub q_index: usize,
    /// Index in `v`.
    pub v_index: usize,
    /// Joint name.
    pub name: String,
    /// `θ_final − θ_given` (rad, or m for prismatic joints).
    pub delta: f64,
    /// The corrected angle is within the URDF position limits (true when
    /// the joint has none). Not enforced by the IK, only reported.
    pub within_limits: bool,
}

/// How flat one contact is at the final pose.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactFlatness {
    /// Frame index.
    pub frame: usize,
    /// Frame name.
    pub name: String,
    /// Height of the frame origin (m).
    pub height: f64,
    /// `(e_x, e_y)` of the frame's z axis in world axes.
    pub tilt_xy: [f64; 2],
    /// Angle between the frame's z axis and world z (rad).
    pub tilt: f64,
    /// World position of the frame origin.
    pub position: [f64; 3],
}

/// Result of [`nominal_pose_flat`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct FlatPose {
    /// The configuration `q₀` (dim NQ): anchor at the identity at `z = 0`.
    pub q: Vec<f64>,
    /// The corrected joint angles (dim NQ − 7), `q[7..]`.
    pub joints: Vec<f64>,
    /// The anchor frame (the first contact).
    pub anchor: usize,
    /// The joints the IK could move, with their corrections (empty if no
    /// IK was needed).
    pub corrections: Vec<JointCorrection>,
    /// Flatness of every contact (the anchor's included), in contact order.
    pub flatness: Vec<ContactFlatness>,
    /// Gauss–Newton iterations done (0 if every contact was on the ground).
    pub iterations: usize,
}

impl FlatPose {
    /// `max |δθ|` over the corrections.
    pub fn max_correction(&self) -> f64 {
        self.corrections.iter().fold(0.0, |m, c| f64::max(m, c.delta.abs()))
    }
}

/// Bodies on the path from `frame` to the root.
fn path(model: &Model, frame: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut cursor = model.frames[frame].body;
    while let Some(b) = cursor {
        out.push(b);
        cursor = model.bodies[b].parent;
    }
    out
}

/// The residual rows of one contact at the current kinematics.
fn residual(model: &Model, data: &Data<f64>, c: &Contact) -> (Vec<f64>, ContactFlatness) {
    let f = c.frame();
    let m = frame_placement(model, data, f);
    let e = [m.rot[0][2], m.rot[1][2], m.rot[2][2]];
    let flat = ContactFlatness {
        frame: f,
        name: model.frames[f].name.clone(),
        height: m.trans[2],
        tilt_xy: [e[0], e[1]],
        tilt: (e[0] * e[0] + e[1] * e[1]).sqrt().atan2(e[2]),
        position: m.trans,
    };
    let r = match c {
        Contact::Flat6D { .. } => vec![m.trans[2], e[0], e[1]],
        Contact::Point3D { .. } => vec![m.trans[2]],
    };
    (r, flat)
}

/// Nominal pose with every contact on the ground: the anchor
/// (`contacts[0]`) is placed by [`nominal_pose_on_ground`] (identity world
/// rotation, origin at `z = 0`, base above the world origin); if any other
/// contact is off the ground by more than
/// [`NominalOptions::on_ground_tol`], the joints that move it but not the
/// anchor are corrected by damped Gauss–Newton,
/// `δ = Jᵀ(JJᵀ + λ²I)⁻¹(−r)` (the minimum-norm correction in the
/// Gauss–Newton limit), with `r` the stacked heights and z-axis tilt
/// components (see the module doc) and `J = ∂r/∂θ` from the
/// `LOCAL_WORLD_ALIGNED` frame Jacobian: `∂z = J_lin,z`, `∂e = ω × e`.
/// The base is re-derived from the anchor after every step. The result is
/// the static pose `θ₀` of the linearization, eqs. (8)–(12), at which every
/// contact of eq. (3) can hold.
///
/// `joints` (dim NQ − 7, `q` order) are the given angles. Errors:
/// [`NominalError::NotConverged`] (naming the worst contact and what is
/// left), [`NominalError::CorrectionTooLarge`],
/// [`NominalError::UpsideDown`], and bad input.
pub fn nominal_pose_flat(
    model: &Model,
    joints: &[f64],
    contacts: &[Contact],
    opts: &NominalOptions,
) -> Result<FlatPose, NominalError> {
    check_options(opts)?;
    let anchor = contacts.first().ok_or(LinearizeError::NoContacts)?.frame();
    let others: Vec<usize> = contacts[1..].iter().map(|c| c.frame()).collect();
    let pose0 = nominal_pose_on_ground(model, joints, anchor, &others)?;
    let mut q = pose0.q;
    let mut data = Data::<f64>::new(model);
    let (mut r, mut flat) = residuals(model, &mut data, &q, contacts);
    check_upright(model, &data, contacts)?;
    if !(worst(&r) > opts.on_ground_tol) {
        return Ok(FlatPose {
            joints: q[7..].to_vec(),
            q,
            anchor,
            corrections: Vec::new(),
            flatness: flat,
            iterations: 0,
        });
    }
    let unknowns = ik_unknowns(model, anchor, contacts);
    let mut jbuf = vec![0.0; 6 * model.nv];
    let mut iterations = 0;
    let mut current = joints.to_vec();
    while worst(&r) >= opts.converge_tol {
        if iterations == opts.max_iterations {
            return Err(not_converged(contacts, &r, &flat, iterations));
        }
        iterations += 1;
        let delta = gauss_newton_step(model, &mut data, &q, contacts, &r, &flat, &unknowns, &mut jbuf, opts)?;
        for (col, &b) in unknowns.iter().enumerate() {
            current[model.bodies[b].idx_q - 7] += delta[col];
        }
        q = nominal_pose_on_ground(model, &current, anchor, &[])?.q;
        (r, flat) = residuals(model, &mut data, &q, contacts);
        check_corrections(model, &unknowns, &current, joints, opts)?;
    }
    check_upright(model, &data, contacts)?;
    let corrections = unknowns
        .iter()
        .map(|&b| {
            let body = &model.bodies[b];
            let x = current[body.idx_q - 7];
            JointCorrection {
                q_index: body.idx_q,
                v_index: body.idx_v,
                name: body.joint_name.clone(),
                delta: x - joints[body.idx_q - 7],
                within_limits: body.limits.lower.is_none_or(|lo| x >= lo) && body.limits.upper.is_none_or(|hi| x <= hi),
            }
        })
        .collect();
    Ok(FlatPose {
        joints: current,
        q,
        anchor,
        corrections,
        flatness: flat,
        iterations,
    })
}

/// The tolerances and step bounds positive and finite, the damping
/// non-negative and finite.
fn check_options(opts: &NominalOptions) -> Result<(), NominalError> {
    for (what, x) in [
        ("on_ground_tol", opts.on_ground_tol),
        ("converge_tol", opts.converge_tol),
        ("max_correction", opts.max_correction),
        ("max_step", opts.max_step),
    ] {
        if !(x > 0.0 && x.is_finite()) {
            return Err(NominalError::InvalidOption(format!(
                "{what} = {x} must be positive and finite"
            )));
        }
    }
    if !(opts.damping >= 0.0 && opts.damping.is_finite()) {
        return Err(NominalError::InvalidOption(format!(
            "damping = {} must be non-negative and finite",
            opts.damping
        )));
    }
    Ok(())
}

/// The residual rows and flatness of every contact at `q` (runs the
/// forward kinematics into `data`).
fn residuals(
    model: &Model,
    data: &mut Data<f64>,
    q: &[f64],
    contacts: &[Contact],
) -> (Vec<Vec<f64>>, Vec<ContactFlatness>) {
    forward_kinematics(model, data, q);
    let mut r = Vec::new();
    let mut flat = Vec::new();
    for c in contacts {
        let (ri, fi) = residual(model, data, c);
        r.push(ri);
        flat.push(fi);
    }
    (r, flat)
}

/// [`NominalError::UpsideDown`] if a flat contact's z axis points down at
/// the kinematics in `data`.
fn check_upright(model: &Model, data: &Data<f64>, contacts: &[Contact]) -> Result<(), NominalError> {
    for c in contacts {
        if let Contact::Flat6D { frame } = *c {
            let ez = frame_placement(model, data, frame).rot[2][2];
            if !(ez > 0.0) {
                return Err(NominalError::UpsideDown {
                    frame,
                    name: model.frames[frame].name.clone(),
                    ez,
                });
            }
        }
    }
    Ok(())
}

/// The largest residual component of the non-anchor contacts.
fn worst(r: &[Vec<f64>]) -> f64 {
    r.iter()
        .skip(1)
        .flat_map(|x| x.iter())
        .fold(0.0, |m: f64, v| m.max(v.abs()))
}

/// The bodies whose joints the IK moves: on a non-anchor contact's path,
/// not on the anchor's, neither the free flyer nor a mimic joint; sorted.
fn ik_unknowns(model: &Model, anchor: usize, contacts: &[Contact]) -> Vec<usize> {
    let anchor_path = path(model, anchor);
    let mut unknowns: Vec<usize> = contacts[1..]
        .iter()
        .flat_map(|c| path(model, c.frame()))
        .filter(|b| !anchor_path.contains(b))
        .filter(|&b| {
            let body = &model.bodies[b];
            body.kind != JointKind::FreeFlyer && body.mimic.is_none()
        })
        .collect();
    unknowns.sort_unstable();
    unknowns.dedup();
    unknowns
}

/// One damped Gauss–Newton step `δ = Jᵀ(JJᵀ + λ²I)⁻¹(−r)` of the unknowns
/// at `q` (residuals `r`, flatness `flat`), scaled down as a whole to
/// [`NominalOptions::max_step`].
fn gauss_newton_step(
    model: &Model,
    data: &mut Data<f64>,
    q: &[f64],
    contacts: &[Contact],
    r: &[Vec<f64>],
    flat: &[ContactFlatness],
    unknowns: &[usize],
    jbuf: &mut [f64],
    opts: &NominalOptions,
) -> Result<DVector<f64>, NominalError> {
    let nv = model.nv;
    // Stacked Jacobian of the non-anchor residuals w.r.t. the unknowns.
    let rows: usize = r.iter().skip(1).map(|x| x.len()).sum();
    let mut jac = DMatrix::zeros(rows, unknowns.len());
    let mut rhs = DVector::zeros(rows);
    let mut row = 0;
    for (k, c) in contacts.iter().enumerate().skip(1) {
        let f = c.frame();
        frame_jacobian(model, data, q, f, ReferenceFrame::LocalWorldAligned, jbuf);
        let e = [flat[k].tilt_xy[0], flat[k].tilt_xy[1], {
            let m = frame_placement(model, data, f);
            m.rot[2][2]
        }];
        for (col, &b) in unknowns.iter().enumerate() {
            let iv = model.bodies[b].idx_v;
            let w = [jbuf[3 * nv + iv], jbuf[4 * nv + iv], jbuf[5 * nv + iv]];
            jac[(row, col)] = jbuf[2 * nv + iv];
            if let Contact::Flat6D { .. } = c {
                // d e = ω × e, its x and y components.
                jac[(row + 1, col)] = w[1] * e[2] - w[2] * e[1];
                jac[(row + 2, col)] = w[2] * e[0] - w[0] * e[2];
            }
        }
        for (i, v) in r[k].iter().enumerate() {
            rhs[row + i] = -v;
        }
        row += r[k].len();
    }
    let jjt = &jac * jac.transpose() + DMatrix::identity(rows, rows) * opts.damping;
    let y = match jjt.clone().cholesky() {
        Some(ch) => ch.solve(&rhs),
        None => {
            // Singular JJᵀ without damping: minimum-norm pseudo-inverse.
            let svd = jjt.svd(true, true);
            svd.solve(&rhs, 1e-14)
                .map_err(|_| NominalError::InvalidOption("IK normal equations are singular".into()))?
        }
    };
    let mut delta = jac.transpose() * y;
    let amax = delta.amax();
    if amax > opts.max_step {
        delta *= opts.max_step / amax;
    }
    Ok(delta)
}

/// [`NominalError::CorrectionTooLarge`] if an unknown has moved more than
/// [`NominalOptions::max_correction`] from its given angle.
fn check_corrections(
    model: &Model,
    unknowns: &[usize],
    current: &[f64],
    joints: &[f64],
    opts: &NominalOptions,
) -> Result<(), NominalError> {
    for &b in unknowns {
        let body = &model.bodies[b];
        let d = current[body.idx_q - 7] - joints[body.idx_q - 7];
        if !(d.abs() <= opts.max_correction) {
            return Err(NominalError::CorrectionTooLarge {
                name: body.joint_name.clone(),
                q_index: body.idx_q,
                delta: d,
                bound: opts.max_correction,
            });
        }
    }
    Ok(())
}

fn not_converged(contacts: &[Contact], r: &[Vec<f64>], flat: &[ContactFlatness], iterations: usize) -> NominalError {
    let mut k_worst = 1;
    let mut w = -1.0;
    for (k, rk) in r.iter().enumerate().skip(1) {
        let m = rk.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        if m > w {
            w = m;
            k_worst = k;
        }
    }
    let f = &flat[k_worst];
    let (tilt_x, tilt_y) = match contacts[k_worst] {
        Contact::Flat6D { .. } => (f.tilt_xy[0], f.tilt_xy[1]),
        Contact::Point3D { .. } => (0.0, 0.0),
    };
    NominalError::NotConverged {
        frame: f.frame,
        name: f.name.clone(),
        iterations,
        height: f.height,
        tilt_x,
        tilt_y,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::control::linearize::tests::humanoid;
    use crate::model::urdf::{load, LoadOptions};

    /// talos_reduced and its half-sitting joint angles (example-robot-data's
    /// talos srdf), with the left and right sole frames; `None` (after a
    /// printed skip) if example-robot-data is not installed; in CI a missing
    /// install fails ([`crate::testdata::require_example_robot_data`]).
    pub(crate) fn talos_half_sitting(test: &str) -> Option<(Model, Vec<f64>, usize, usize)> {
        let dir = crate::testdata::require_example_robot_data(test)?;
        let path = dir.join("talos_data/robots/talos_reduced.urdf");
        let path = path.to_str().expect("utf-8 path");
        let model = load(path, &LoadOptions::default())
            .or_else(|_| {
                load(
                    path,
                    &LoadOptions {
                        lenient: true,
                        ..Default::default()
                    },
                )
            })
            .expect("talos_reduced loads");
        println!(
            "talos_reduced: nq {}, nv {}, mass {:.3} kg, {} load warnings",
            model.nq,
            model.nv,
            model.total_mass(),
            model.warnings.len()
        );
        let leg = [0.0, 0.0, -0.411354, 0.859395, -0.448041, -0.001708];
        let arm_l = [0.25847, 0.173046, -0.0002, -0.525366, 0.0, 0.0, 0.1];
        let arm_r = [-0.25847, -0.173046, 0.0002, -0.525366, 0.0, 0.0, 0.1];
        let mut named: Vec<(String, f64)> = Vec::new();
        for (i, v) in leg.iter().enumerate() {
            named.push((format!("leg_left_{}_joint", i + 1), *v));
            named.push((format!("leg_right_{}_joint", i + 1), *v));
        }
        for (i, (vl, vr)) in arm_l.iter().zip(&arm_r).enumerate() {
            named.push((format!("arm_left_{}_joint", i + 1), *vl));
            named.push((format!("arm_right_{}_joint", i + 1), *vr));
        }
        named.push(("torso_1_joint".into(), 0.0));
        named.push(("torso_2_joint".into(), 0.006761));
        let mut joints = vec![0.0; model.nq - 7];
        let mut set = 0;
        for b in &model.bodies {
            if let Some((_, v)) = named.iter().find(|(n, _)| *n == b.joint_name) {
                joints[b.idx_q - 7] = *v;
                set += 1;
            }
        }
        assert_eq!(set, named.len(), "every half-sitting joint is in the URDF");
        let l = model.frame_id("left_sole_link").expect("left_sole_link");
        let r = model.frame_id("right_sole_link").expect("right_sole_link");
        Some((model, joints, l, r))
    }

    fn print_pose(what: &str, p: &FlatPose) {
        println!("{what}: {} iterations", p.iterations);
        for c in &p.corrections {
            let lim = if c.within_limits { "" } else { " (outside limits)" };
            println!("  q[{}] {:<22} Δ = {:+.6e} rad{lim}", c.q_index, c.name, c.delta);
        }
        for f in &p.flatness {
            println!(
                "  {:<16} height {:+.3e} m, tilt ({:+.3e}, {:+.3e}) = {:.3e} rad, at {:?}",
                f.name, f.height, f.tilt_xy[0], f.tilt_xy[1], f.tilt, f.position
            );
        }
    }

    #[test]
    fn nominal_humanoid38_tilted_sole() {
        let (model, l, r) = humanoid();
        let contacts = [Contact::Flat6D { frame: l }, Contact::Flat6D { frame: r }];
        let names = model.joint_names();
        let idx = |n: &str| names.iter().position(|&x| x == n).expect("joint");
        // Zero pose: already flat, no IK.
        let zero = vec![0.0; model.nq - 7];
        let p = nominal_pose_flat(&model, &zero, &contacts, &NominalOptions::default()).unwrap();
        assert_eq!(p.iterations, 0);
        assert!(p.corrections.is_empty());
        // Bent knees and equal-sign ankle rolls (the right axis is −x, so
        // the right sole tilts).
        let mut joints = zero.clone();
        for s in ["l_", "r_"] {
            joints[idx(&format!("{s}hip_pitch"))] = -0.3;
            joints[idx(&format!("{s}knee_pitch"))] = 0.6;
            joints[idx(&format!("{s}ankle_pitch"))] = -0.3;
            joints[idx(&format!("{s}ankle_roll"))] = 0.05;
        }
        let before = nominal_pose_on_ground(&model, &joints, l, &[r]).unwrap();
        println!("before: right sole {:?}", before.others[0]);
        assert!(before.others[0].tilt > 0.09);
        let p = nominal_pose_flat(&model, &joints, &contacts, &NominalOptions::default()).unwrap();
        print_pose("humanoid38 bent, ankle rolls +0.05", &p);
        for f in &p.flatness {
            assert!(f.height.abs() < 1e-10 && f.tilt < 1e-10, "{f:?}");
        }
        // Only right-leg joints move; the anchor leg and the rest are kept.
        for c in &p.corrections {
            assert!(c.name.starts_with("r_"), "{}", c.name);
        }
        for (i, (a, b)) in joints.iter().zip(&p.joints).enumerate() {
            if !names[i].starts_with("r_") {
                assert_eq!(a, b, "{}", names[i]);
            }
        }
        assert!(p.max_correction() < 0.5 && p.max_correction() > 0.05);
        assert_eq!(p.q[7..], p.joints[..]);
        // A tight bound is a clear error, as is an iteration cap.
        let tight = NominalOptions {
            max_correction: 1e-3,
            ..Default::default()
        };
        let e = nominal_pose_flat(&model, &joints, &contacts, &tight).unwrap_err();
        println!("{e}");
        assert!(matches!(e, NominalError::CorrectionTooLarge { .. }));
        let one = NominalOptions {
            max_iterations: 1,
            ..Default::default()
        };
        let e = nominal_pose_flat(&model, &joints, &contacts, &one).unwrap_err();
        println!("{e}");
        assert!(matches!(e, NominalError::NotConverged { frame, .. } if frame == r));
        // A point contact only constrains the height.
        let pc = [Contact::Flat6D { frame: l }, Contact::Point3D { frame: r }];
        let p = nominal_pose_flat(&model, &joints, &pc, &NominalOptions::default()).unwrap();
        assert!(p.flatness[1].height.abs() < 1e-10);
        // Bad input.
        assert!(nominal_pose_flat(&model, &joints, &[], &NominalOptions::default()).is_err());
        assert!(nominal_pose_flat(&model, &joints[1..], &contacts, &NominalOptions::default()).is_err());
        let bad = NominalOptions {
            converge_tol: f64::NAN,
            ..Default::default()
        };
        assert!(nominal_pose_flat(&model, &joints, &contacts, &bad).is_err());
    }

    #[test]
    fn nominal_talos_reduced_half_sitting() {
        let Some((model, joints, l, r)) = talos_half_sitting("nominal_talos_reduced_half_sitting") else {
            return;
        };
        let contacts = [Contact::Flat6D { frame: l }, Contact::Flat6D { frame: r }];
        let before = nominal_pose_on_ground(&model, &joints, l, &[r]).unwrap();
        println!(
            "talos half-sitting before IK: base z {:.6}, right sole {:?}",
            before.q[2], before.others[0]
        );
        let p = nominal_pose_flat(&model, &joints, &contacts, &NominalOptions::default()).unwrap();
        print_pose("talos_reduced half-sitting", &p);
        for f in &p.flatness {
            assert!(f.height.abs() < 1e-10 && f.tilt < 1e-10, "{f:?}");
        }
        assert!(p.max_correction() < 0.5);
        for c in &p.corrections {
            assert!(c.name.starts_with("leg_right"), "{}", c.name);
            assert!(c.within_limits, "{c:?}");
        }
    }
}
