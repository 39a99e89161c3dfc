//! The `[[reduced]]` controllers of a config: each designed about the
//! nominal pose of its `[[poses]]` entry (the same `q₀`, contacts and
//! linearization settings as the full LQR there), in parallel, and checked
//! on the full robot: mapped back to torques and applied to the full
//! linearized model's minimal realization sampled at `dt`, the loop must
//! have ρ < 1 (the unmodelled modes count too), else generation fails with
//! the measured ρ.

use super::reduced_lqr::{design_reduced, ReducedController};
use crate::control::resolved::ResolvedController;
use crate::control::schedule::GainSchedule;
use crate::model::Model;
use rayon::prelude::*;
use std::time::Instant;

/// A reduced controller resolved against the model.
#[derive(Clone, Debug)]
pub struct ResolvedReduced {
    /// Its name.
    pub name: String,
    /// Index into [`ResolvedController::poses`].
    pub pose: usize,
    /// Design options (`dt`, `epsilon` from `[controller]`).
    pub options: super::ReducedLqrOptions,
}

/// A designed reduced controller.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct ReducedDesign {
    /// Its name.
    pub name: String,
    /// The pose it was designed about.
    pub pose: String,
    /// The design.
    pub controller: ReducedController,
    /// The options it was designed with.
    pub options: super::ReducedLqrOptions,
    /// ρ of the full linearized robot under this controller at `dt`.
    pub full_spectral_radius: f64,
    /// ρ of the full LQR at the same pose, for comparison.
    pub full_lqr_spectral_radius: Option<f64>,
    /// Wall-clock seconds of the design (reports only).
    pub seconds: f64,
}

/// Designs every `[[reduced]]` controller of `rc`; errors name the entry.
pub fn design_reduced_set(
    model: &Model,
    rc: &ResolvedController,
    reduced: &[ResolvedReduced],
    s: &GainSchedule,
) -> Result<Vec<ReducedDesign>, String> {
    reduced
        .par_iter()
        .enumerate()
        .map(|(i, r)| {
            let t = Instant::now();
            let el = format!("reduced[{i}] \"{}\"", r.name);
            let pose = &rc.poses[r.pose];
            let entry = s
                .entries
                .iter()
                .find(|e| e.pose == pose.name)
                .ok_or_else(|| format!("{el}: pose \"{}\" was not designed", pose.name))?;
            let contacts = &s.set_contacts[entry.set];
            let controller = design_reduced(model, &entry.q0, contacts, &r.options).map_err(|e| format!("{el}: {e}"))?;
            let dt = r.options.dt.unwrap_or(1e-3);
            let rho = controller
                .full_spectral_radius(&entry.design.realization, dt)
                .map_err(|e| format!("{el}: {e}"))?;
            if !(rho < 1.0) {
                return Err(format!(
                    "{el}: the k = {} controller does not stabilize the full robot sampled at dt = {dt} s (ρ = {rho:.6}); raise joint_pd or k",
                    r.options.k
                ));
            }
            Ok(ReducedDesign {
                name: r.name.clone(),
                pose: pose.name.clone(),
                controller,
                options: r.options.clone(),
                full_spectral_radius: rho,
                full_lqr_spectral_radius: entry.design.sampled_spectral_radius,
                seconds: t.elapsed().as_secs_f64(),
            })
        })
        .collect()
}
