//! `tauforge export-mjcf INPUT --out robot.xml`: the robot as a MuJoCo
//! model (MJCF, [`tauforge_sim::mjcf`]) with the config's contacts as
//! collision geometry, a floor, a motor per actuated joint and, when the
//! config has poses, a keyframe `nominal` at the first pose's q₀ (feet on
//! the ground, as the controller design places them). Needs no MuJoCo.

use std::path::Path;
use tauforge::config::tables::resolve;
use tauforge::config::Config;
use tauforge::control::nominal::{nominal_pose_flat, NominalOptions};
use tauforge_sim::mjcf::{contacts_of, urdf_joint_dynamics, write, MjcfOptions};

/// Runs `export-mjcf`.
pub fn run(input: &Path, out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let cfg = Config::from_input(input)?;
    let model = cfg.load_model()?;
    let file = input.display();
    let contacts = contacts_of(&cfg, &model).map_err(|e| format!("{file}: {e}"))?;
    let keyframe = match (&cfg.controller, cfg.poses.is_empty()) {
        (Some(spec), false) => {
            let rc = resolve(&model, spec, &cfg.contacts, &cfg.contact_sets, &cfg.poses)
                .map_err(|e| format!("{file}: {e}"))?;
            let p = &rc.poses[0];
            let cs: Vec<_> = rc.sets[p.set].1.iter().map(|&i| rc.contacts[i].contact).collect();
            let pose = nominal_pose_flat(&model, &p.joints, &cs, &NominalOptions::default())
                .map_err(|e| format!("{file}: pose \"{}\": {e}", p.name))?;
            Some(pose.q)
        }
        _ => None,
    };
    let o = MjcfOptions {
        dynamics: urdf_joint_dynamics(&cfg.urdf)?,
        keyframe,
        ..MjcfOptions::default()
    };
    let xml = write(&model, &contacts, &o).map_err(|e| format!("{file}: {e}"))?;
    std::fs::write(out, xml).map_err(|e| format!("{}: {e}", out.display()))?;
    println!(
        "wrote {} ({} bodies, {} contacts{})",
        out.display(),
        model.nbodies(),
        contacts.len(),
        if o.keyframe.is_some() {
            ", keyframe \"nominal\""
        } else {
            ""
        }
    );
    Ok(())
}
