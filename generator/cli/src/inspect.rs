//! `tauforge inspect`: print the kinematic tree.

use super::RobotArgs;
use serde_json::json;
use tauforge::model::urdf::load;
use tauforge::model::{FrameKind, JointKind, Model};

fn kind_str(k: &JointKind) -> (&'static str, Option<[f64; 3]>) {
    match k {
        JointKind::FreeFlyer => ("free_flyer", None),
        JointKind::Revolute {
            axis,
            continuous: false,
        } => ("revolute", Some(*axis)),
        JointKind::Revolute { axis, continuous: true } => ("continuous", Some(*axis)),
        JointKind::Prismatic { axis } => ("prismatic", Some(*axis)),
    }
}

/// The tree as JSON.
pub fn to_json(model: &Model) -> serde_json::Value {
    let joints: Vec<_> = model
        .bodies
        .iter()
        .map(|b| {
            let (kind, axis) = kind_str(&b.kind);
            let mass = b.inertia.mass;
            let com = if mass > 0.0 {
                Some(b.inertia.h.map(|h| h / mass))
            } else {
                None
            };
            json!({
                "name": b.joint_name, "link": b.link_name, "type": kind, "axis": axis,
                "parent": b.parent.map(|p| model.bodies[p].link_name.clone()),
                "idx_q": b.idx_q, "idx_v": b.idx_v, "mass": mass, "com": com,
                "lower": b.limits.lower, "upper": b.limits.upper,
                "velocity": b.limits.velocity, "effort": b.limits.effort,
                "mimic": b.mimic.map(|m| json!({"master": model.bodies[m.master].joint_name,
                    "multiplier": m.multiplier, "offset": m.offset})),
            })
        })
        .collect();
    let frames: Vec<_> = model
        .frames
        .iter()
        .map(|f| {
            json!({
                "name": f.name,
                "kind": match f.kind { FrameKind::Link => "link", FrameKind::Joint => "joint" },
                "body": f.body.map(|b| model.bodies[b].link_name.clone()),
                "translation": f.placement.trans,
            })
        })
        .collect();
    json!({
        "name": model.name, "nq": model.nq, "nv": model.nv, "mass": model.total_mass(),
        "base": match model.base { tauforge::model::BaseKind::Floating => "floating", tauforge::model::BaseKind::Fixed => "fixed" },
        "joints": joints, "frames": frames, "warnings": model.warnings,
    })
}

fn opt(x: Option<f64>) -> String {
    x.map(|v| format!("{v:.4}")).unwrap_or_else(|| "-".into())
}

/// Runs `inspect` and prints the result.
pub fn run(robot: &RobotArgs, as_json: bool) -> Result<(), Box<dyn std::error::Error>> {
    let model = load(&robot.urdf, &robot.load_options())?;
    if as_json {
        println!("{}", serde_json::to_string_pretty(&to_json(&model))?);
        return Ok(());
    }
    println!(
        "robot \"{}\": nq {}, nv {}, {} bodies, {} frames, total mass {:.4} kg",
        model.name,
        model.nq,
        model.nv,
        model.bodies.len(),
        model.frames.len(),
        model.total_mass()
    );
    println!(
        "{:>3} {:<28} {:<11} {:<22} {:>9} {:>9} {:>9} {:>8} {:>8}  parent link -> link",
        "#", "joint", "type", "axis", "mass", "lower", "upper", "vel", "effort"
    );
    for (i, b) in model.bodies.iter().enumerate() {
        let (kind, axis) = kind_str(&b.kind);
        let axis = axis
            .map(|a| format!("({:.3} {:.3} {:.3})", a[0], a[1], a[2]))
            .unwrap_or_else(|| "-".into());
        let parent = b.parent.map(|p| model.bodies[p].link_name.as_str()).unwrap_or("world");
        println!(
            "{:>3} {:<28} {:<11} {:<22} {:>9.4} {:>9} {:>9} {:>8} {:>8}  {} -> {}",
            i,
            b.joint_name,
            kind,
            axis,
            b.inertia.mass,
            opt(b.limits.lower),
            opt(b.limits.upper),
            opt(b.limits.velocity),
            opt(b.limits.effort),
            parent,
            b.link_name
        );
    }
    println!("frames:");
    for f in &model.frames {
        let body = f.body.map(|b| model.bodies[b].link_name.as_str()).unwrap_or("world");
        let kind = match f.kind {
            FrameKind::Link => "link",
            FrameKind::Joint => "joint",
        };
        let t = f.placement.trans;
        println!(
            "  {:<32} {:<5} on {:<24} at ({:.4} {:.4} {:.4})",
            f.name, kind, body, t[0], t[1], t[2]
        );
    }
    for w in &model.warnings {
        eprintln!("warning: {w}");
    }
    Ok(())
}
