//! The robot as a MuJoCo model (MJCF), written from the engine's [`Model`]
//! so that MuJoCo simulates the same rigid-body system the controllers are
//! designed on (docs/mujoco.md):
//!
//! - the same tree: one `<body>` per engine body, in the engine's body
//!   order (depth first, siblings by joint name), so MuJoCo's `qpos`/`qvel`
//!   joint order is the engine's; the floating base is a `<freejoint>`;
//! - the same placements (joint frame in the parent body, `pos` + `quat`),
//!   joint axes, and the lumped inertias (mass, CoM, full 3×3 inertia about
//!   the CoM, `fullinertia`), with `inertiafromgeom="false"` so that no
//!   geometry adds mass;
//! - joint ranges from the URDF limits, `damping` and `frictionloss` from
//!   the URDF's `<dynamics>` (which the engine ignores, docs/conventions.md;
//!   they are passive forces, not in M or the bias forces);
//! - one `<motor>` (gear 1, `ctrlrange` = the effort limit) per actuated
//!   joint, in the engine's joint order: `ctrl` is τ of the emitted `step`;
//! - collision geometry for the config's contacts only: a box per flat
//!   contact spanning its corners (bottom face in the sole plane) and a
//!   small sphere per point contact, plus a floor plane at z = 0; thin
//!   capsules between body origins (no collision, no mass) for the viewer.
//!
//! Writing MJCF needs no MuJoCo: `tauforge export-mjcf` works without the
//! `mujoco` feature. [`state`] maps the engine's (q, v) to MuJoCo's
//! (qpos, qvel) and back.

pub mod state;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use tauforge::config::tables::ContactKind;
use tauforge::config::Config;
use tauforge::engine::configuration::rot_to_quat;
use tauforge::model::{BaseKind, JointKind, Model, Pose};

/// A contact's collision shape.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A flat contact: a box spanning these corners (in the contact frame,
    /// z = 0 the sole plane) and [`MjcfOptions::sole_thickness`] thick,
    /// above the sole plane.
    Flat {
        /// Corners in the contact frame (m).
        corners: Vec<[f64; 3]>,
    },
    /// A point contact: a sphere of [`MjcfOptions::point_radius`] centred
    /// on the frame origin.
    Point,
}

/// A contact of the config, resolved to a frame of the model.
#[derive(Clone, Debug, PartialEq)]
pub struct MjcfContact {
    /// Name (the geom's).
    pub name: String,
    /// Frame index in the model.
    pub frame: usize,
    /// Shape.
    pub shape: Shape,
}

/// URDF `<dynamics>` of one joint.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointDynamics {
    /// Viscous damping (N·m·s/rad or N·s/m).
    pub damping: f64,
    /// Dry friction (N·m or N).
    pub friction: f64,
}

/// What the MJCF gets beyond the model.
#[derive(Clone, Debug, PartialEq)]
pub struct MjcfOptions {
    /// Physics step (s).
    pub timestep: f64,
    /// Coulomb friction coefficient of every contact geom and the floor.
    pub mu: f64,
    /// Height of the sole boxes (m).
    pub sole_thickness: f64,
    /// Radius of the point-contact spheres (m).
    pub point_radius: f64,
    /// Per joint name, the URDF's `<dynamics>` (see [`urdf_joint_dynamics`]).
    pub dynamics: BTreeMap<String, JointDynamics>,
    /// A keyframe `nominal` at this engine configuration q (NQ), if any.
    pub keyframe: Option<Vec<f64>>,
}

impl Default for MjcfOptions {
    /// 0.5 ms step, μ = 0.8 (the in-house simulator's), 2 cm soles,
    /// 5 mm spheres, no joint dynamics, no keyframe.
    fn default() -> Self {
        MjcfOptions {
            timestep: 5e-4,
            mu: 0.8,
            sole_thickness: 0.02,
            point_radius: 0.005,
            dynamics: BTreeMap::new(),
            keyframe: None,
        }
    }
}

/// The config's `[[contacts]]`, resolved to frames of `model`.
pub fn contacts_of(cfg: &Config, model: &Model) -> Result<Vec<MjcfContact>, String> {
    cfg.contacts
        .iter()
        .map(|c| {
            let frame_name = c.frame.as_deref().unwrap_or(&c.name);
            let frame = model.frame_id(frame_name).ok_or_else(|| {
                format!(
                    "[[contacts]] \"{}\": the robot has no frame \"{frame_name}\"",
                    c.name
                )
            })?;
            let shape = match c.kind {
                ContactKind::Flat => {
                    if c.corners.len() < 3 {
                        return Err(format!(
                            "[[contacts]] \"{}\": a flat contact needs its sole corners (corners = [...], at least 3) for its MuJoCo box",
                            c.name
                        ));
                    }
                    Shape::Flat {
                        corners: c.corners.clone(),
                    }
                }
                ContactKind::Point => Shape::Point,
            };
            Ok(MjcfContact {
                name: c.name.clone(),
                frame,
                shape,
            })
        })
        .collect()
}

/// The `<dynamics damping friction>` of every joint of the URDF at `path`
/// that has one.
pub fn urdf_joint_dynamics(path: &Path) -> Result<BTreeMap<String, JointDynamics>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let doc = roxmltree::Document::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = BTreeMap::new();
    for j in doc.root_element().children().filter(|n| n.has_tag_name("joint")) {
        let Some(d) = j.children().find(|n| n.has_tag_name("dynamics")) else {
            continue;
        };
        let name = j.attribute("name").unwrap_or("");
        let num = |a: &str| -> Result<f64, String> {
            match d.attribute(a) {
                None => Ok(0.0),
                Some(s) => s.trim().parse::<f64>().map_err(|_| {
                    format!(
                        "{}: joint \"{name}\" <dynamics {a}=\"{s}\">: not a number",
                        path.display()
                    )
                }),
            }
        };
        out.insert(
            name.to_string(),
            JointDynamics {
                damping: num("damping")?,
                friction: num("friction")?,
            },
        );
    }
    Ok(out)
}

/// XML attribute text.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Numbers as Rust prints f64: the shortest text that parses back to the
/// same bits, so the MJCF carries the model's numbers exactly.
fn nums(x: &[f64]) -> String {
    x.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(" ")
}

/// `pos="…" quat="w x y z"` of a pose (MuJoCo's quaternions are scalar
/// first).
fn pose_attrs(p: &Pose) -> String {
    let q = rot_to_quat(&p.rot);
    format!(
        "pos=\"{}\" quat=\"{}\"",
        nums(&p.trans),
        nums(&[q[3], q[0], q[1], q[2]])
    )
}

fn apply(p: &Pose, x: &[f64; 3]) -> [f64; 3] {
    let r = &p.rot;
    [
        r[0][0] * x[0] + r[0][1] * x[1] + r[0][2] * x[2] + p.trans[0],
        r[1][0] * x[0] + r[1][1] * x[1] + r[1][2] * x[2] + p.trans[1],
        r[2][0] * x[0] + r[2][1] * x[1] + r[2][2] * x[2] + p.trans[2],
    ]
}

/// The `<inertial>` of a body: the engine stores (m, h = m·c, I_o about
/// the body origin); MJCF wants the CoM and the inertia about it,
/// I_c = I_o − m·(|c|²·1 − c·cᵀ) (parallel-axis theorem).
fn inertial(b: &tauforge::model::Body) -> Option<String> {
    let m = b.inertia.mass;
    if !(m > 0.0) {
        return None;
    }
    let c = [b.inertia.h[0] / m, b.inertia.h[1] / m, b.inertia.h[2] / m];
    let cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
    let io = &b.inertia.inertia_o;
    let ic = |i: usize, j: usize| {
        let d = if i == j { cc } else { 0.0 };
        io[i][j] - m * (d - c[i] * c[j])
    };
    Some(format!(
        "<inertial pos=\"{}\" mass=\"{m}\" fullinertia=\"{}\"/>",
        nums(&c),
        nums(&[ic(0, 0), ic(1, 1), ic(2, 2), ic(0, 1), ic(0, 2), ic(1, 2)])
    ))
}

/// The MJCF of `model` with `contacts` (see the module doc).
pub fn write(model: &Model, contacts: &[MjcfContact], o: &MjcfOptions) -> Result<String, String> {
    if let Some(b) = model.bodies.iter().find(|b| b.mimic.is_some()) {
        return Err(format!(
            "joint \"{}\": coupled mimic joints have no MJCF export (load without couple_mimic)",
            b.joint_name
        ));
    }
    if !(o.timestep > 0.0) {
        return Err(format!("MJCF timestep {}: must be positive", o.timestep));
    }
    if let Some(q) = &o.keyframe {
        if q.len() != model.nq {
            return Err(format!(
                "keyframe: {} coordinates, the model has nq = {}",
                q.len(),
                model.nq
            ));
        }
    }
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); model.nbodies()];
    let mut roots = Vec::new();
    for (i, b) in model.bodies.iter().enumerate() {
        match b.parent {
            Some(p) => children[p].push(i),
            None => roots.push(i),
        }
    }
    // Contact geoms by body (frames on the world are left out: the world
    // does not move).
    let mut geoms: Vec<Vec<String>> = vec![Vec::new(); model.nbodies()];
    for c in contacts {
        let f = model
            .frames
            .get(c.frame)
            .ok_or_else(|| format!("contact \"{}\": no frame {}", c.name, c.frame))?;
        let Some(body) = f.body else { continue };
        let g = match &c.shape {
            Shape::Flat { corners } => {
                let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
                for k in corners {
                    for a in 0..2 {
                        lo[a] = lo[a].min(k[a]);
                        hi[a] = hi[a].max(k[a]);
                    }
                }
                let z0 = corners.iter().map(|k| k[2]).fold(f64::INFINITY, f64::min);
                let h = 0.5 * o.sole_thickness;
                if !(hi[0] > lo[0] && hi[1] > lo[1]) {
                    return Err(format!("contact \"{}\": its corners span no area", c.name));
                }
                // Centre in the contact frame, then into the body frame;
                // the box's axes are the contact frame's.
                let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), z0 + h];
                let p = apply(&f.placement, &centre);
                let q = rot_to_quat(&f.placement.rot);
                format!(
                    "<geom name=\"{}\" class=\"contact\" type=\"box\" size=\"{}\" pos=\"{}\" quat=\"{}\"/>",
                    esc(&c.name),
                    nums(&[0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]), h]),
                    nums(&p),
                    nums(&[q[3], q[0], q[1], q[2]])
                )
            }
            Shape::Point => format!(
                "<geom name=\"{}\" class=\"contact\" type=\"sphere\" size=\"{}\" pos=\"{}\"/>",
                esc(&c.name),
                o.point_radius,
                nums(&f.placement.trans)
            ),
        };
        geoms[body].push(g);
    }
    let mut s = String::new();
    let _ = writeln!(s, "<mujoco model=\"{}\">", esc(&model.name));
    let _ = writeln!(
        s,
        "  <!-- Written by tauforge (docs/mujoco.md) from the engine's model of the URDF. -->"
    );
    let _ = writeln!(
        s,
        "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"false\" balanceinertia=\"false\" boundmass=\"0\" boundinertia=\"0\"/>"
    );
    let _ = writeln!(
        s,
        "  <option timestep=\"{}\" gravity=\"{}\" integrator=\"implicitfast\"/>",
        o.timestep,
        nums(&model.gravity)
    );
    let _ = writeln!(s, "  <default>");
    let _ = writeln!(
        s,
        "    <geom contype=\"0\" conaffinity=\"0\" density=\"0\" group=\"1\" rgba=\"0.6 0.6 0.7 1\"/>"
    );
    let _ = writeln!(
        s,
        "    <default class=\"contact\"><geom contype=\"1\" conaffinity=\"1\" condim=\"3\" friction=\"{} 0.005 0.0001\" group=\"0\" rgba=\"0.8 0.3 0.2 1\"/></default>",
        o.mu
    );
    let _ = writeln!(s, "  </default>");
    let _ = writeln!(s, "  <worldbody>");
    let _ = writeln!(
        s,
        "    <light pos=\"0 0 3\" dir=\"0 0 -1\" directional=\"true\"/>\n    <geom name=\"floor\" type=\"plane\" size=\"0 0 1\" contype=\"1\" conaffinity=\"1\" condim=\"3\" friction=\"{} 0.005 0.0001\" group=\"0\" rgba=\"0.9 0.9 0.9 1\"/>",
        o.mu
    );
    fn body(
        s: &mut String,
        model: &Model,
        children: &[Vec<usize>],
        geoms: &[Vec<String>],
        o: &MjcfOptions,
        i: usize,
        depth: usize,
    ) {
        let b = &model.bodies[i];
        let pad = "  ".repeat(depth);
        // A free body's pose only sets its qpos0: at the keyframe's, the
        // viewer opens with the robot standing.
        let placement = match (&o.keyframe, b.kind) {
            (Some(q), JointKind::FreeFlyer) => Pose {
                rot: tauforge::engine::spatial::quat_to_rot(
                    q[b.idx_q + 3],
                    q[b.idx_q + 4],
                    q[b.idx_q + 5],
                    q[b.idx_q + 6],
                ),
                trans: [q[b.idx_q], q[b.idx_q + 1], q[b.idx_q + 2]],
            },
            _ => b.placement,
        };
        let _ = writeln!(
            s,
            "{pad}<body name=\"{}\" {}>",
            esc(&b.link_name),
            pose_attrs(&placement)
        );
        match b.kind {
            JointKind::FreeFlyer => {
                let _ = writeln!(s, "{pad}  <freejoint name=\"{}\"/>", esc(&b.joint_name));
            }
            JointKind::Revolute { axis, continuous } => {
                let _ = write!(
                    s,
                    "{pad}  <joint name=\"{}\" type=\"hinge\" axis=\"{}\"",
                    esc(&b.joint_name),
                    nums(&axis)
                );
                if !continuous {
                    range(s, b);
                }
                dynamics(s, o, b);
                let _ = writeln!(s, "/>");
            }
            JointKind::Prismatic { axis } => {
                let _ = write!(
                    s,
                    "{pad}  <joint name=\"{}\" type=\"slide\" axis=\"{}\"",
                    esc(&b.joint_name),
                    nums(&axis)
                );
                range(s, b);
                dynamics(s, o, b);
                let _ = writeln!(s, "/>");
            }
        }
        if let Some(x) = inertial(b) {
            let _ = writeln!(s, "{pad}  {x}");
        }
        for g in &geoms[i] {
            let _ = writeln!(s, "{pad}  {g}");
        }
        for &c in &children[i] {
            let t = model.bodies[c].placement.trans;
            if (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt() > 1e-3 {
                let _ = writeln!(
                    s,
                    "{pad}  <geom type=\"capsule\" size=\"0.01\" fromto=\"0 0 0 {}\"/>",
                    nums(&t)
                );
            }
        }
        for &c in &children[i] {
            body(s, model, children, geoms, o, c, depth + 1);
        }
        let _ = writeln!(s, "{pad}</body>");
    }
    fn range(s: &mut String, b: &tauforge::model::Body) {
        if let (Some(lo), Some(hi)) = (b.limits.lower, b.limits.upper) {
            if lo < hi {
                let _ = write!(s, " limited=\"true\" range=\"{}\"", nums(&[lo, hi]));
                return;
            }
        }
        let _ = write!(s, " limited=\"false\"");
    }
    fn dynamics(s: &mut String, o: &MjcfOptions, b: &tauforge::model::Body) {
        if let Some(d) = o.dynamics.get(&b.joint_name) {
            if d.damping > 0.0 {
                let _ = write!(s, " damping=\"{}\"", d.damping);
            }
            if d.friction > 0.0 {
                let _ = write!(s, " frictionloss=\"{}\"", d.friction);
            }
        }
    }
    for &r in &roots {
        body(&mut s, model, &children, &geoms, o, r, 2);
    }
    let _ = writeln!(s, "  </worldbody>");
    let _ = writeln!(s, "  <actuator>");
    for b in model.bodies.iter().filter(|b| b.kind != JointKind::FreeFlyer) {
        let _ = write!(
            s,
            "    <motor name=\"{}\" joint=\"{}\" gear=\"1\"",
            esc(&b.joint_name),
            esc(&b.joint_name)
        );
        match b.limits.effort {
            Some(e) if e > 0.0 => {
                let _ = writeln!(s, " ctrllimited=\"true\" ctrlrange=\"{}\"/>", nums(&[-e, e]));
            }
            _ => {
                let _ = writeln!(s, " ctrllimited=\"false\"/>");
            }
        }
    }
    let _ = writeln!(s, "  </actuator>");
    if let Some(q) = &o.keyframe {
        let _ = writeln!(
            s,
            "  <keyframe><key name=\"nominal\" qpos=\"{}\"/></keyframe>",
            nums(&state::qpos_from_q(model, q))
        );
    }
    let _ = writeln!(s, "</mujoco>");
    if model.base == BaseKind::Fixed && roots.is_empty() {
        return Err("the model has no moving body".into());
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// humanoid38's MJCF: one free joint, a hinge and a motor per joint
    /// (with its effort limit), two sole boxes spanning the config's
    /// corners, the floor, and the keyframe.
    #[test]
    fn mjcf_of_humanoid38_has_the_tree_motors_and_soles() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/humanoid38.toml");
        let cfg = Config::from_toml_file(Path::new(path)).expect("config");
        let model = cfg.load_model().expect("model");
        let contacts = contacts_of(&cfg, &model).expect("contacts");
        let o = MjcfOptions {
            keyframe: Some(model.neutral()),
            ..MjcfOptions::default()
        };
        let xml = write(&model, &contacts, &o).expect("MJCF");
        let doc = roxmltree::Document::parse(&xml).expect("well-formed XML");
        let count = |tag: &str| doc.descendants().filter(|n| n.has_tag_name(tag)).count();
        assert_eq!(count("freejoint"), 1);
        assert_eq!(count("joint"), model.nbodies() - 1);
        assert_eq!(count("motor"), model.nv - 6);
        assert_eq!(count("body"), model.nbodies());
        assert_eq!(count("key"), 1);
        let boxes: Vec<_> = doc
            .descendants()
            .filter(|n| n.attribute("type") == Some("box"))
            .collect();
        assert_eq!(boxes.len(), 2);
        assert_eq!(boxes[0].attribute("size"), Some("0.123485941 0.04675 0.01"));
        let knee = doc
            .descendants()
            .find(|n| n.has_tag_name("motor") && n.attribute("joint") == Some("l_knee_pitch"))
            .expect("knee motor");
        let e = model
            .bodies
            .iter()
            .find(|b| b.joint_name == "l_knee_pitch")
            .unwrap()
            .limits
            .effort
            .unwrap();
        assert_eq!(knee.attribute("ctrlrange"), Some(format!("{} {e}", -e).as_str()));
        // The inertial of each body is the model's, back through the
        // parallel-axis theorem: m, and I_o = I_c + m(|c|²1 − ccᵀ).
        let pelvis = doc.descendants().find(|n| n.has_tag_name("inertial")).unwrap();
        let m: f64 = pelvis.attribute("mass").unwrap().parse().unwrap();
        assert_eq!(m, model.bodies[0].inertia.mass);
        assert!(write(
            &model,
            &contacts,
            &MjcfOptions {
                keyframe: Some(vec![0.0; 3]),
                ..o
            }
        )
        .is_err());
    }
}
