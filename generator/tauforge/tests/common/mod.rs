//! Shared helpers for the engine tests: the reference robots and seeded
//! random states.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;
use tauforge::model::urdf::{load, LoadOptions};
use tauforge::model::{JointKind, Model};

/// Path of a bundled reference robot.
pub fn robot_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/robots")
        .join(name)
}

/// The 38-DoF reference humanoid, floating base.
pub fn humanoid() -> Model {
    load(robot_path("humanoid38.urdf"), &LoadOptions::default()).expect("humanoid38 loads")
}

/// The 16-joint lower body, floating base.
pub fn lower_body() -> Model {
    load(robot_path("lower_body16.urdf"), &LoadOptions::default()).expect("lower_body16 loads")
}

/// Both reference robots, plus the humanoid with a fixed base.
pub fn robots() -> Vec<(&'static str, Model)> {
    let fixed = LoadOptions {
        floating_base: false,
        ..LoadOptions::default()
    };
    vec![
        ("humanoid38", humanoid()),
        ("lower_body16", lower_body()),
        (
            "humanoid38-fixed",
            load(robot_path("humanoid38.urdf"), &fixed).expect("loads fixed"),
        ),
    ]
}

/// A seeded generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random configuration: base anywhere near the origin with a random unit
/// quaternion, joints uniform in [−1.2, 1.2] rad.
pub fn random_q(model: &Model, r: &mut ChaCha8Rng) -> Vec<f64> {
    let mut q = vec![0.0; model.nq];
    for b in &model.bodies {
        match b.kind {
            JointKind::FreeFlyer => {
                for k in 0..3 {
                    q[b.idx_q + k] = r.gen_range(-1.0..1.0);
                }
                let mut quat = [0.0f64; 4];
                loop {
                    for x in quat.iter_mut() {
                        *x = r.gen_range(-1.0..1.0);
                    }
                    let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if n > 0.1 && n <= 1.0 {
                        for x in quat.iter_mut() {
                            *x /= n;
                        }
                        break;
                    }
                }
                q[b.idx_q + 3..b.idx_q + 7].copy_from_slice(&quat);
            }
            _ if b.mimic.is_none() => q[b.idx_q] = r.gen_range(-1.2..1.2),
            _ => {}
        }
    }
    q
}

/// A random vector with entries uniform in [−s, s].
pub fn random_vec(n: usize, s: f64, r: &mut ChaCha8Rng) -> Vec<f64> {
    (0..n).map(|_| r.gen_range(-s..s)).collect()
}

/// max |a − b| / max(1, ‖b‖∞).
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

/// Mimic coupling (multiplier −1 with offset, 0.5 on an oblique axis),
/// prismatic joints, a non-axis-aligned revolute axis and an rpy placement:
/// the engine paths the reference robots do not take (the trace and mimic
/// tests' gripper).
pub const GRIPPER: &str = r#"<robot name="gripper">
  <link name="base"><inertial><mass value="2"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.04"/></inertial></link>
  <link name="palm"><inertial><origin xyz="0 0 0.05"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="finger_a"><inertial><origin xyz="0.02 0 0.03"/><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="5e-5"/></inertial></link>
  <link name="finger_b"><inertial><origin xyz="-0.02 0 0.03"/><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="5e-5"/></inertial></link>
  <link name="tip_b"><inertial><origin xyz="0 0 0.02"/><mass value="0.05"/><inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="wrist" type="revolute"><parent link="base"/><child link="palm"/><origin xyz="0 0 0.1" rpy="0.1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <joint name="a_finger" type="prismatic"><parent link="palm"/><child link="finger_a"/><origin xyz="0.03 0 0.1"/><axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="10" velocity="1"/></joint>
  <joint name="b_finger" type="prismatic"><parent link="palm"/><child link="finger_b"/><origin xyz="-0.03 0 0.1"/><axis xyz="1 0 0"/><limit lower="-0.04" upper="0" effort="10" velocity="1"/>
    <mimic joint="a_finger" multiplier="-1" offset="0.001"/></joint>
  <joint name="b_tip" type="revolute"><parent link="finger_b"/><child link="tip_b"/><origin xyz="0 0 0.05"/><axis xyz="0 1 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="wrist" multiplier="0.5"/></joint>
</robot>"#;
