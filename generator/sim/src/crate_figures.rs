//! The figures `tauforge generate` writes beside an emitted crate: one gain
//! heatmap per gain-table entry (`heatmaps/POSE.png`, [`crate::heatmap`])
//! and, per reduced controller, its first five modes `θ₀ ± α·Ū_i`
//! (`modes/NAME/`, [`crate::figures`]). Each carries a caption line naming
//! the command that made it. Kept out of `tauforge` so that a `build.rs`
//! needs no image library.

use crate::figures::write_mode_pngs;
use crate::heatmap::{write_png, Labels};
use std::path::Path;
use tauforge::config::{write_bytes_if_changed, GenerateError, Generated};
use tauforge::model::Model;

/// Names of the NV position states of `model`: the base's six (position
/// x, y, z, rotation rx, ry, rz, in the base frame) if it floats, then
/// the joints.
pub fn state_names(model: &Model) -> Vec<String> {
    let joints = model.joint_names();
    let base = model.nv.saturating_sub(joints.len());
    let mut out: Vec<String> = if base == 6 {
        ["x", "y", "z", "rx", "ry", "rz"]
            .iter()
            .map(|a| format!("base {a}"))
            .collect()
    } else {
        (0..base).map(|i| format!("base {i}")).collect()
    };
    out.extend(joints.iter().map(|j| j.to_string()));
    out
}

/// Writes the heatmaps and mode figures of `g` into the crate directory
/// `dir`; `file` names the config in errors, `command` (e.g.
/// `tauforge generate examples/humanoid38.toml`) goes into the captions.
/// Nothing without a controller.
pub fn write_crate_figures(dir: &Path, g: &Generated, file: &str, command: &str) -> Result<(), GenerateError> {
    let Some(c) = &g.controller else {
        return Ok(());
    };
    for d in &c.reduced {
        // The first five modes θ₀ ± α·Ū_i, front and side views.
        let set = c
            .schedule
            .entries
            .iter()
            .find(|e| e.pose == d.pose)
            .map(|e| e.set)
            .unwrap_or(0);
        let contacts = c.schedule.set_contacts.get(set).cloned().unwrap_or_default();
        write_mode_pngs(
            &dir.join("modes").join(&d.name),
            &g.model,
            &d.controller.reduction,
            &contacts,
            5,
            0.3,
            &d.name,
            command,
        )
        .map_err(|e| GenerateError::Config {
            file: file.into(),
            reason: format!("reduced \"{}\": {e}", d.name),
        })?;
    }
    let states = state_names(&g.model);
    let base = g.model.nv - g.model.joint_names().len();
    let torques: Vec<String> = g.model.joint_names().iter().map(|j| j.to_string()).collect();
    for e in &c.schedule.entries {
        let mut png = Vec::new();
        // Position gains: torques by the NV position states.
        let kp = e.k.columns(0, g.model.nv).clone_owned();
        let set = c.schedule.sets.get(e.set).map(String::as_str).unwrap_or("?");
        let labels = Labels {
            title: format!("position gain K_p, pose {} (contacts {set})", e.pose),
            rows: if torques.len() == kp.nrows() {
                torques.clone()
            } else {
                Vec::new()
            },
            cols: states.clone(),
            row_axis: "torque τ of joint".into(),
            col_axis: if base > 0 {
                "position state θ ⊖ θ₀ (base, then joints)".into()
            } else {
                "position state θ − θ₀ (joints)".into()
            },
            unit: if base > 0 {
                "K_p (N·m/rad; base x, y, z: N·m/m), colour ∝ √|K_p|".into()
            } else {
                "K_p (N·m/rad), colour ∝ √|K_p|".into()
            },
            caption: format!("{command} — gain K_p, pose {}", e.pose),
        };
        write_png(&mut png, &kp, base, &labels).map_err(|err| GenerateError::Config {
            file: file.into(),
            reason: format!("poses \"{}\": {err}", e.pose),
        })?;
        let name: String = e
            .pose
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "._-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        write_bytes_if_changed(&dir.join("heatmaps").join(format!("{name}.png")), &png)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::{decode_png, inked, CAPTION_H};
    use tauforge::config::Config;

    /// humanoid38's config: one heatmap per pose and five modes of k5, two
    /// of k2, each a PNG with its caption band and the cells / views drawn.
    #[test]
    fn crate_figures_heatmaps_and_modes_humanoid38() {
        let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/humanoid38.toml");
        let cfg = Config::from_toml_file(Path::new(file)).unwrap();
        let g = cfg.generate().unwrap();
        let dir = std::env::temp_dir().join(format!("tauforge-crate-figures-{}", std::process::id()));
        write_crate_figures(&dir, &g, file, "tauforge generate examples/humanoid38.toml").unwrap();
        let c = g.controller.as_ref().unwrap();
        assert!(!c.schedule.entries.is_empty());
        let states = state_names(&g.model);
        assert_eq!(states.len(), g.model.nv);
        assert_eq!(&states[..2], ["base x", "base y"]);
        for e in &c.schedule.entries {
            let img = decode_png(&std::fs::read(dir.join("heatmaps").join(format!("{}.png", e.pose))).unwrap());
            let (w, h) = (img.0, img.1);
            // Cells of 14 px for NU × NV entries, plus names, colour bar, caption.
            assert!(w > g.model.nv * crate::heatmap::CELL + 150 && h > (g.model.nv - 6) * crate::heatmap::CELL + 150);
            assert!(
                inked(&img, (0, w / 2), (h - CAPTION_H, h)) > 300,
                "{}: no caption",
                e.pose
            );
            let strong = img.2.chunks(3).filter(|p| p[0] == 255 && p[1] < 60).count();
            assert!(strong > 14 * 14, "{}: no saturated cells", e.pose);
        }
        for d in &c.reduced {
            for i in 1..=d.controller.reduction.k.min(5) {
                let p = dir.join("modes").join(&d.name).join(format!("mode_{i}.png"));
                let img = decode_png(&std::fs::read(&p).unwrap());
                assert_eq!(img.0, 2 * crate::figures::PANEL_W, "{}", p.display());
            }
            assert!(!dir.join("modes").join(&d.name).join("mode_6.png").exists());
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
