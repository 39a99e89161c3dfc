//! The figures `tauforge generate` writes beside an emitted crate: one gain
//! heatmap per gain-table entry (`heatmaps/POSE.png`, [`crate::heatmap`])
//! and, per reduced controller, its first five modes `θ₀ ± α·Ū_i`
//! (`modes/NAME/`, [`crate::figures`]). Kept out of `tauforge` so that a
//! `build.rs` needs no image library.

use crate::figures::write_mode_pngs;
use crate::heatmap::write_png;
use std::path::Path;
use tauforge::config::{write_bytes_if_changed, GenerateError, Generated};

/// Writes the heatmaps and mode figures of `g` into the crate directory
/// `dir`; `file` names the config in errors. Nothing without a controller.
pub fn write_crate_figures(dir: &Path, g: &Generated, file: &str) -> Result<(), GenerateError> {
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
        )
        .map_err(|e| GenerateError::Config {
            file: file.into(),
            reason: format!("reduced \"{}\": {e}", d.name),
        })?;
    }
    for e in &c.schedule.entries {
        let mut png = Vec::new();
        // Position gains: torques by the NV position states.
        let kp = e.k.columns(0, g.model.nv).clone_owned();
        write_png(&mut png, &kp, 6).map_err(|err| GenerateError::Config {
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
