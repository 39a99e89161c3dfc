//! `tauforge eval`: run the f64 engine on JSON samples, print JSON.

use super::RobotArgs;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use std::path::Path;
use tauforge::engine::centroidal::centroidal_momentum_matrix;
use tauforge::engine::com::center_of_mass;
use tauforge::engine::crba::crba;
use tauforge::engine::jacobian::{frame_jacobian_after_fk, ReferenceFrame};
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::rnea::{generalized_gravity, nonlinear_effects, rnea};
use tauforge::engine::Data;
use tauforge::model::urdf::load;

/// One input sample.
#[derive(Deserialize, Serialize, Debug, Clone)]
pub struct Sample {
    /// Configuration (dim NQ).
    pub q: Vec<f64>,
    /// Velocity (dim NV).
    pub v: Vec<f64>,
    /// Acceleration (dim NV).
    pub a: Vec<f64>,
}

/// The input file.
#[derive(Deserialize, Serialize, Debug, Clone)]
pub struct Samples {
    /// The samples.
    pub samples: Vec<Sample>,
}

fn rows(flat: &[f64], ncols: usize) -> Vec<Vec<f64>> {
    if ncols == 0 {
        return Vec::new();
    }
    flat.chunks(ncols).map(|r| r.to_vec()).collect()
}

/// Runs `eval` and prints the result.
pub fn run(robot: &RobotArgs, input: &Path, frames: &[String]) -> Result<(), Box<dyn std::error::Error>> {
    let model = load(&robot.urdf, &robot.load_options())?;
    let text = std::fs::read_to_string(input).map_err(|e| format!("{}: cannot read: {e}", input.display()))?;
    let samples: Samples = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", input.display()))?;
    let mut frame_ids = Vec::new();
    for name in frames.iter().filter(|n| !n.is_empty()) {
        let id = model.frame_id(name).ok_or_else(|| {
            format!(
                "{}: --frames: no frame named \"{name}\" in robot \"{}\"",
                robot.urdf.display(),
                model.name
            )
        })?;
        frame_ids.push((name.clone(), id));
    }
    let nv = model.nv;
    let mut data = Data::<f64>::new(&model);
    let mut out_samples = Vec::new();
    let mut jac = vec![0.0; 6 * nv];
    for (k, s) in samples.samples.iter().enumerate() {
        let bad = |what: &str, got: usize, want: usize| {
            format!(
                "{}: samples[{k}].{what}: has {got} values, the robot needs {want}",
                input.display()
            )
        };
        if s.q.len() != model.nq {
            return Err(bad("q", s.q.len(), model.nq).into());
        }
        if s.v.len() != nv {
            return Err(bad("v", s.v.len(), nv).into());
        }
        if s.a.len() != nv {
            return Err(bad("a", s.a.len(), nv).into());
        }
        let tau = rnea(&model, &mut data, &s.q, &s.v, &s.a).to_vec();
        let nle = nonlinear_effects(&model, &mut data, &s.q, &s.v).to_vec();
        let g = generalized_gravity(&model, &mut data, &s.q).to_vec();
        let com = center_of_mass(&model, &mut data, &s.q);
        let m = rows(crba(&model, &mut data, &s.q), nv);
        let ag = rows(centroidal_momentum_matrix(&model, &mut data, &s.q), nv);
        let mut fr = Map::new();
        if !frame_ids.is_empty() {
            forward_kinematics(&model, &mut data, &s.q);
            for (name, id) in &frame_ids {
                let x = frame_placement(&model, &data, *id);
                frame_jacobian_after_fk(&model, &data, *id, ReferenceFrame::Local, &mut jac);
                fr.insert(
                    name.clone(),
                    json!({"translation": x.trans, "rotation": x.rot, "jacobian": rows(&jac, nv)}),
                );
            }
        }
        let mut obj = json!({
            "tau": tau, "nle": nle, "gravity": g, "com": com,
            "mass_matrix": m, "centroidal_momentum_matrix": ag,
        });
        if !frame_ids.is_empty() {
            obj["frames"] = Value::Object(fr);
        }
        out_samples.push(obj);
    }
    let out = json!({
        "joint_names": model.joint_names(),
        "nq": model.nq, "nv": nv, "mass": model.total_mass(),
        "samples": out_samples,
    });
    println!("{}", serde_json::to_string(&out)?);
    Ok(())
}
