//! Writing identified inertial parameters back into a URDF.
//!
//! The writer keeps the input text byte for byte except the `<inertial>`
//! elements of the links whose body changed: it replaces each of those
//! elements (a link without one gets one before `</link>`).
//!
//! A body of the model may lump several URDF links (fixed joints). The
//! change `δ = identified − CAD` of the body's `(m, m·c)` goes to the
//! body's own link (whose frame is the body frame); merged links keep their
//! CAD values, so an identified body must weigh more than its merged links
//! ([`merged_link_masses`]; the estimator's bounds are on bodies,
//! [`crate::estimate::Bounds::for_bodies`]). The new link inertial is written with its centre of mass
//! `c = (m·c)/m` and `rpy = 0`; its rotational inertia about the CoM is
//! the CAD one scaled by the mass ratio when the inertias were not
//! identified (the lecture omits them), or else the one implied by the
//! identified inertia about the body origin.

use super::IdentifyError;
use tauforge::model::pose::{inertia_tensor, mat_add, mat_scale};
use tauforge::model::{BodyInertia, Model};

fn urdf_err(file: &str, element: &str, reason: impl Into<String>) -> IdentifyError {
    IdentifyError::Urdf {
        file: file.to_string(),
        element: element.to_string(),
        reason: reason.into(),
    }
}

fn parse3(s: Option<&str>, file: &str, element: &str) -> Result<[f64; 3], IdentifyError> {
    let Some(s) = s else { return Ok([0.0; 3]) };
    let v: Vec<f64> = s
        .split_whitespace()
        .map(|x| {
            x.parse::<f64>()
                .map_err(|e| urdf_err(file, element, format!("{s:?}: {e}")))
        })
        .collect::<Result<_, _>>()?;
    if v.len() != 3 {
        return Err(urdf_err(file, element, format!("{s:?} must have 3 numbers")));
    }
    Ok([v[0], v[1], v[2]])
}

fn num(n: roxmltree::Node, attr: &str, file: &str, element: &str) -> Result<f64, IdentifyError> {
    let s = n.attribute(attr).unwrap_or("0");
    s.parse::<f64>()
        .map_err(|e| urdf_err(file, element, format!("{attr}={s:?}: {e}")))
}

/// The `<inertial>` of a link as a [`BodyInertia`] about the link origin.
fn link_inertia(
    link: roxmltree::Node,
    file: &str,
    name: &str,
) -> Result<Option<(BodyInertia, std::ops::Range<usize>)>, IdentifyError> {
    let Some(inertial) = link.children().find(|c| c.has_tag_name("inertial")) else {
        return Ok(None);
    };
    let el = format!("link {name} <inertial>");
    let origin = inertial.children().find(|c| c.has_tag_name("origin"));
    let xyz = parse3(origin.and_then(|o| o.attribute("xyz")), file, &el)?;
    let rpy = parse3(origin.and_then(|o| o.attribute("rpy")), file, &el)?;
    let mass = match inertial.children().find(|c| c.has_tag_name("mass")) {
        Some(m) => num(m, "value", file, &el)?,
        None => 0.0,
    };
    let i = match inertial.children().find(|c| c.has_tag_name("inertia")) {
        Some(n) => inertia_tensor(
            num(n, "ixx", file, &el)?,
            num(n, "ixy", file, &el)?,
            num(n, "ixz", file, &el)?,
            num(n, "iyy", file, &el)?,
            num(n, "iyz", file, &el)?,
            num(n, "izz", file, &el)?,
        ),
        None => [[0.0; 3]; 3],
    };
    Ok(Some((
        BodyInertia::from_urdf_inertial(mass, xyz, rpy, &i),
        inertial.range(),
    )))
}

/// Per body of `model` (parsed from `text`, named `file`), the total URDF
/// mass of the links merged into it by fixed joints other than its own
/// link: the part of the body's mass the writer leaves where it is
/// ([`write_inertials`]), so a body's identified mass must exceed it
/// ([`crate::estimate::Bounds::for_bodies`]).
pub fn merged_link_masses(text: &str, file: &str, model: &Model) -> Result<Vec<f64>, IdentifyError> {
    use tauforge::model::FrameKind;
    let doc = roxmltree::Document::parse(text).map_err(|e| urdf_err(file, "robot", e.to_string()))?;
    let mut out = vec![0.0; model.nbodies()];
    for frame in &model.frames {
        let Some(b) = frame.body else { continue };
        if frame.kind != FrameKind::Link || model.bodies[b].link_name == frame.name {
            continue;
        }
        let Some(link) = doc
            .descendants()
            .find(|x| x.has_tag_name("link") && x.attribute("name") == Some(frame.name.as_str()))
        else {
            continue;
        };
        if let Some((i, _)) = link_inertia(link, file, &frame.name)? {
            out[b] += i.mass;
        }
    }
    Ok(out)
}

/// The URDF text `text` (named `file` in errors) with the inertials of
/// `identified` in place of those of `cad` (same kinematics; see the module
/// doc). `inertia_identified` selects how the rotational inertia is
/// written.
pub fn write_inertials(
    text: &str,
    file: &str,
    cad: &Model,
    identified: &Model,
    inertia_identified: bool,
) -> Result<String, IdentifyError> {
    if cad.nbodies() != identified.nbodies() {
        return Err(urdf_err(
            file,
            "robot",
            "identified model has a different number of bodies",
        ));
    }
    let doc = roxmltree::Document::parse(text).map_err(|e| urdf_err(file, "robot", e.to_string()))?;
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    for (b, body) in cad.bodies.iter().enumerate() {
        let (c, n) = (&body.inertia, &identified.bodies[b].inertia);
        let dm = n.mass - c.mass;
        let dh = [n.h[0] - c.h[0], n.h[1] - c.h[1], n.h[2] - c.h[2]];
        let mut dio = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                dio[i][j] = n.inertia_o[i][j] - c.inertia_o[i][j];
            }
        }
        if dm == 0.0 && dh == [0.0; 3] && dio == [[0.0; 3]; 3] {
            continue;
        }
        let name = &body.link_name;
        let link = doc
            .descendants()
            .find(|x| x.has_tag_name("link") && x.attribute("name") == Some(name.as_str()))
            .ok_or_else(|| urdf_err(file, &format!("link {name}"), "not found"))?;
        let (old, range) = match link_inertia(link, file, name)? {
            Some((i, r)) => (i, Some(r)),
            None => (BodyInertia::ZERO, None),
        };
        let m = old.mass + dm;
        if !(m > 0.0 && m.is_finite()) {
            return Err(urdf_err(
                file,
                &format!("link {name}"),
                format!(
                    "identified body mass {} leaves {m} kg for the link after the {} kg of the links fixed to it \
                     (bound the body masses by the fixed links' masses: Bounds::for_bodies)",
                    n.mass,
                    c.mass - old.mass
                ),
            ));
        }
        let h = [old.h[0] + dh[0], old.h[1] + dh[1], old.h[2] + dh[2]];
        let com = h.map(|x| x / m);
        let ic = if inertia_identified {
            let new = BodyInertia {
                mass: m,
                h,
                inertia_o: mat_add(&old.inertia_o, &dio),
            };
            new.inertia_com()
        } else if old.mass > 0.0 {
            mat_scale(m / old.mass, &old.inertia_com())
        } else {
            // A massless link gets a small sphere-like inertia (r = 5 cm).
            mat_scale(
                0.4 * m * 0.05 * 0.05,
                &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            )
        };
        let el = format!(
            "<inertial>\n      <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>\n      <mass value=\"{m}\"/>\n      \
             <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>",
            com[0], com[1], com[2], ic[0][0], ic[0][1], ic[0][2], ic[1][1], ic[1][2], ic[2][2]
        );
        match range {
            Some(r) => edits.push((r, el)),
            None => {
                let r = link.range();
                let inner = &text[r.clone()];
                if !inner.ends_with("</link>") {
                    return Err(urdf_err(
                        file,
                        &format!("link {name}"),
                        "has no <inertial> and is self-closing",
                    ));
                }
                let at = r.end - "</link>".len();
                edits.push((at..at, format!("  {el}\n  ")));
            }
        }
    }
    edits.sort_by_key(|e| std::cmp::Reverse(e.0.start));
    let mut out = text.to_string();
    for (r, s) in edits {
        out.replace_range(r, &s);
    }
    Ok(out)
}

/// URDF `rpy` of a rotation `R = Rz(y)·Ry(p)·Rx(r)` (the inverse of
/// [`tauforge::model::pose::rpy_to_rot`]; at `|p| = π/2` the roll is 0).
pub fn rot_to_rpy(r: &[[f64; 3]; 3]) -> [f64; 3] {
    let p = (-r[2][0]).clamp(-1.0, 1.0).asin();
    if (r[2][1].abs() + r[2][2].abs()) > 1e-12 {
        [r[2][1].atan2(r[2][2]), p, r[1][0].atan2(r[0][0])]
    } else {
        [0.0, p, (-r[0][1]).atan2(r[1][1])]
    }
}

/// The URDF text `text` (named `file`) with the joint-angle offsets
/// `offsets` (pairs of a joint name and `δ`, `θ_true = θ_measured + δ`)
/// folded into the joints, so that the written model's `q` is what the
/// sensors read: a revolute joint's `<origin>` rotation becomes
/// `R_o·Rot(axis, δ)` (then `X(θ_m) = X_CAD(θ_m + δ)`), a prismatic one's
/// `xyz` moves by `δ·R_o·axis`; the position limits, physical stops at the
/// CAD's true angles, become `[lo − δ, hi − δ]`. Everything else is kept
/// byte for byte.
pub fn write_joint_offsets(
    text: &str,
    file: &str,
    model: &Model,
    offsets: &[(String, f64)],
) -> Result<String, IdentifyError> {
    use tauforge::model::JointKind;
    let doc = roxmltree::Document::parse(text).map_err(|e| urdf_err(file, "robot", e.to_string()))?;
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    for (name, delta) in offsets {
        if !delta.is_finite() {
            return Err(urdf_err(file, &format!("joint {name}"), "non-finite offset"));
        }
        if *delta == 0.0 {
            continue;
        }
        let el = format!("joint {name}");
        let body = model
            .bodies
            .iter()
            .find(|b| &b.joint_name == name && b.kind != JointKind::FreeFlyer)
            .ok_or_else(|| urdf_err(file, &el, "not a movable joint of the model"))?;
        let joint = doc
            .descendants()
            .find(|x| x.has_tag_name("joint") && x.attribute("name") == Some(name.as_str()))
            .ok_or_else(|| urdf_err(file, &el, "not found"))?;
        let origin = joint.children().find(|c| c.has_tag_name("origin"));
        let xyz = parse3(origin.and_then(|o| o.attribute("xyz")), file, &el)?;
        let rpy = parse3(origin.and_then(|o| o.attribute("rpy")), file, &el)?;
        let ro = tauforge::model::pose::rpy_to_rot(rpy);
        let (new_xyz, new_rpy) = match body.kind {
            JointKind::Revolute { axis, .. } => {
                let (rd, _) = tauforge::engine::configuration::exp_se3(
                    &[0.0; 3],
                    &[delta * axis[0], delta * axis[1], delta * axis[2]],
                );
                (xyz, rot_to_rpy(&tauforge::model::pose::mat_mul(&ro, &rd)))
            }
            JointKind::Prismatic { axis } => {
                let d = tauforge::model::pose::mat_vec(&ro, &axis);
                (
                    [xyz[0] + delta * d[0], xyz[1] + delta * d[1], xyz[2] + delta * d[2]],
                    rpy,
                )
            }
            _ => {
                return Err(urdf_err(
                    file,
                    &el,
                    "offsets apply to revolute and prismatic joints only",
                ))
            }
        };
        let new_origin = format!(
            "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
            new_xyz[0], new_xyz[1], new_xyz[2], new_rpy[0], new_rpy[1], new_rpy[2]
        );
        match origin {
            Some(o) => edits.push((o.range(), new_origin)),
            None => {
                let r = joint.range();
                if !text[r.clone()].ends_with("</joint>") {
                    return Err(urdf_err(file, &el, "is self-closing"));
                }
                let at = r.end - "</joint>".len();
                edits.push((at..at, format!("  {new_origin}\n  ")));
            }
        }
        if let Some(limit) = joint.children().find(|c| c.has_tag_name("limit")) {
            let mut s = String::from("<limit");
            for a in limit.attributes() {
                let v = match a.name() {
                    "lower" | "upper" => {
                        let x: f64 = a
                            .value()
                            .parse()
                            .map_err(|e| urdf_err(file, &format!("{el} <limit>"), format!("{}: {e}", a.name())))?;
                        format!("{}", x - delta)
                    }
                    _ => a.value().to_string(),
                };
                s.push_str(&format!(" {}=\"{}\"", a.name(), v));
            }
            s.push_str("/>");
            if limit.has_children() {
                return Err(urdf_err(file, &format!("{el} <limit>"), "has children"));
            }
            edits.push((limit.range(), s));
        }
    }
    edits.sort_by_key(|e| std::cmp::Reverse(e.0.start));
    let mut out = text.to_string();
    for (r, s) in edits {
        out.replace_range(r, &s);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::true_robot;
    use tauforge::model::urdf::{parse, LoadOptions};

    #[test]
    fn urdf_write_roundtrip_of_true_robot() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        let text = std::fs::read_to_string(path).unwrap();
        let cad = parse(&text, path, &LoadOptions::default()).unwrap();
        let truth = true_robot(&cad, 1, 0.02);
        let out = write_inertials(&text, path, &cad, &truth.model, false).unwrap();
        let back = parse(&out, "identified.urdf", &LoadOptions::default()).unwrap();
        for (b, body) in back.bodies.iter().enumerate() {
            let t = &truth.model.bodies[b].inertia;
            assert!((body.inertia.mass - t.mass).abs() < 1e-9, "{}", body.link_name);
            for k in 0..3 {
                assert!((body.inertia.h[k] - t.h[k]).abs() < 1e-9, "{}", body.link_name);
            }
        }
        // Kinematics untouched: everything outside <inertial> is identical.
        let strip = |s: &str| {
            let mut out = String::new();
            let mut rest = s;
            while let Some(i) = rest.find("<inertial>") {
                out.push_str(&rest[..i]);
                let j = rest[i..].find("</inertial>").unwrap() + i + "</inertial>".len();
                rest = &rest[j..];
            }
            out.push_str(rest);
            out
        };
        assert_eq!(strip(&out), strip(&text));
        assert_eq!(back.nq, cad.nq);
    }

    #[test]
    fn urdf_write_joint_offsets_fold_into_origins() {
        use tauforge::engine::data::Data;
        use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        let text = std::fs::read_to_string(path).unwrap();
        let cad = parse(&text, path, &LoadOptions::default()).unwrap();
        let truth = true_robot(&cad, 1, 0.02);
        let offsets: Vec<(String, f64)> = cad
            .bodies
            .iter()
            .filter(|b| b.kind != tauforge::model::JointKind::FreeFlyer && b.mimic.is_none())
            .map(|b| (b.joint_name.clone(), truth.joint_offsets[b.idx_q - 7]))
            .collect();
        assert_eq!(offsets.iter().filter(|o| o.1 != 0.0).count(), 12);
        let out = write_joint_offsets(&text, path, &cad, &offsets).unwrap();
        let back = parse(&out, "calibrated.urdf", &LoadOptions::default()).unwrap();
        assert_eq!((back.nq, back.nv), (cad.nq, cad.nv));
        // The written model at the measured angles is the CAD model at the
        // true ones, frame by frame.
        let (mut dc, mut db) = (Data::<f64>::new(&cad), Data::<f64>::new(&back));
        let mut worst = 0.0f64;
        let mut g = crate::synthetic::SplitMix::new(4);
        for _ in 0..5 {
            let mut q_true = cad.neutral();
            for x in q_true.iter_mut().skip(7) {
                *x = g.uniform(-0.5, 0.5);
            }
            let mut q_meas = q_true.clone();
            for (j, x) in q_meas.iter_mut().skip(7).enumerate() {
                *x -= truth.joint_offsets[j];
            }
            forward_kinematics(&cad, &mut dc, &q_true);
            forward_kinematics(&back, &mut db, &q_meas);
            for (f, frame) in cad.frames.iter().enumerate() {
                let fb = back.frame_id(&frame.name).unwrap();
                let (a, b) = (frame_placement(&cad, &dc, f), frame_placement(&back, &db, fb));
                for i in 0..3 {
                    worst = worst.max((a.trans[i] - b.trans[i]).abs());
                    for j in 0..3 {
                        worst = worst.max((a.rot[i][j] - b.rot[i][j]).abs());
                    }
                }
            }
        }
        println!("urdf_write joint offsets: worst frame difference {worst:.1e}");
        assert!(worst < 1e-12, "{worst}");
        // Limits follow: the stops stay at the same true angles.
        for (b, body) in cad.bodies.iter().enumerate() {
            if body.kind == tauforge::model::JointKind::FreeFlyer {
                continue;
            }
            let d = truth.joint_offsets[body.idx_q - 7];
            if let (Some(lo), Some(lo2)) = (body.limits.lower, back.bodies[b].limits.lower) {
                assert!((lo - d - lo2).abs() < 1e-12, "{}", body.joint_name);
            }
        }
        // Unchanged joints: text identical; a bad name is named.
        let none = write_joint_offsets(&text, path, &cad, &[("l_knee_pitch".into(), 0.0)]).unwrap();
        assert_eq!(none, text);
        let e = write_joint_offsets(&text, path, &cad, &[("nope".into(), 0.1)])
            .unwrap_err()
            .to_string();
        assert!(e.contains("joint nope") && e.contains(path), "{e}");
    }

    /// Every body of talos_reduced at its lower mass bound (the estimate of
    /// issue 17 put leg_right_6_link at 1 g, with its 10 g sole fixed to
    /// it): link-wise bounds make the writer fail, body-wise bounds write a
    /// URDF whose every link mass is positive and whose bodies have the
    /// bound masses.
    #[test]
    fn urdf_write_body_bounds_keep_every_link_mass_positive() {
        use crate::estimate::Bounds;
        use crate::regressor::{parameters, with_parameters, ParamLayout};
        let Some((path, text, cad)) = crate::regressor::tests::talos_reduced() else {
            return;
        };
        let layout = ParamLayout::new(&cad, false);
        let fixed = merged_link_masses(&text, &path, &cad).unwrap();
        let name = |b: usize| cad.bodies[b].link_name.as_str();
        let heavy: Vec<(&str, f64)> = (0..cad.nbodies())
            .filter(|&b| fixed[b] > 0.0)
            .map(|b| (name(b), fixed[b]))
            .collect();
        println!("urdf_write: talos_reduced bodies with massive fixed links: {heavy:?}");
        let r6 = cad
            .bodies
            .iter()
            .position(|b| b.link_name == "leg_right_6_link")
            .unwrap();
        assert!(
            (fixed[r6] - 0.01).abs() < 1e-12,
            "right_sole_link's 10 g: {}",
            fixed[r6]
        );
        let at_lower = |b: &Bounds| {
            let mut phi = parameters(&cad, &layout);
            for i in 0..cad.nbodies() {
                let m0 = phi[layout.mass(i)];
                let m = b.lo[layout.mass(i)];
                for k in 0..3 {
                    // Keep each body's CoM.
                    phi[layout.h(i, k)] *= if m0 > 0.0 { m / m0 } else { 0.0 };
                }
                phi[layout.mass(i)] = m;
            }
            with_parameters(&cad, &layout, &phi).unwrap()
        };
        let old = Bounds::from_prior(&cad, &layout, 1e-3, 3.0, 0.5);
        let e = write_inertials(&text, &path, &cad, &at_lower(&old), false)
            .unwrap_err()
            .to_string();
        println!("urdf_write with link-wise bounds: {e}");
        assert!(e.contains("leaves"), "{e}");
        let new = Bounds::for_bodies(&cad, &layout, 1e-3, 3.0, &fixed).unwrap();
        let ident = at_lower(&new);
        let out = write_inertials(&text, &path, &cad, &ident, false).unwrap();
        let doc = roxmltree::Document::parse(&out).unwrap();
        // The bodies' own links, which take the change (the fixed links
        // keep their CAD masses, some of them zero).
        let min_link = cad
            .bodies
            .iter()
            .map(|b| {
                let link = doc
                    .descendants()
                    .find(|x| x.has_tag_name("link") && x.attribute("name") == Some(b.link_name.as_str()))
                    .unwrap();
                link_inertia(link, &path, &b.link_name)
                    .unwrap()
                    .map(|i| i.0.mass)
                    .unwrap_or(0.0)
            })
            .fold(f64::MAX, f64::min);
        let back = parse(
            &out,
            "identified.urdf",
            &LoadOptions {
                lenient: true,
                ..Default::default()
            },
        )
        .unwrap();
        let worst = (0..cad.nbodies())
            .map(|b| (back.bodies[b].inertia.mass - ident.bodies[b].inertia.mass).abs())
            .fold(0.0, f64::max);
        println!("urdf_write with body bounds: smallest written mass of a body's own link {min_link} kg, worst body mass error {worst:.1e}");
        assert!(min_link > 0.0);
        assert!(worst < 1e-12, "{worst}");
    }

    #[test]
    fn urdf_write_rejects_negative_mass() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        let text = std::fs::read_to_string(path).unwrap();
        let cad = parse(&text, path, &LoadOptions::default()).unwrap();
        let mut bad = cad.clone();
        bad.bodies[3].inertia.mass = -1.0;
        let e = write_inertials(&text, path, &cad, &bad, false).unwrap_err().to_string();
        assert!(e.contains(&cad.bodies[3].link_name) && e.contains("leaves"), "{e}");
    }
}
