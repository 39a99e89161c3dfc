//! The full LQR tick in f32, as an f32 board (Cortex-M4F) runs it, inside
//! the f64 simulator: the gain table cast to f32 by
//! [`EngineController::<f32>::new`] (the emitted f32 crate's constants,
//! bit for bit), the measured state rounded to f32 at the tick's input, the
//! f32 torques widened back to f64 at its output. The simulator's policy
//! `lqr-f32`; the measurements are in the `f32_tick` module.

use tauforge::config::Controller;
use tauforge::control::law::EngineController;
use tauforge::model::Model;
use tauforge_runtime::control::Status;

/// The full LQR in f32 at one gain-table entry.
#[derive(Clone, Debug)]
pub struct F32Lqr {
    /// The law in f32.
    pub law: EngineController<f32>,
    /// Contact set.
    pub set: u16,
    /// Scheduling value (in f32, as the board holds it).
    pub schedule: f32,
}

impl F32Lqr {
    /// The f32 law of `c` (designed for `model`) at pose `pose`.
    pub fn new(model: &Model, c: &Controller, pose: &str) -> Result<Self, String> {
        let e = c
            .schedule
            .entries
            .iter()
            .find(|e| e.pose == pose)
            .ok_or_else(|| format!("no pose \"{pose}\" in the gain table"))?;
        Ok(F32Lqr {
            law: EngineController::new(model, &c.schedule),
            set: e.set as u16,
            schedule: e.schedule as f32,
        })
    }

    /// One f32 tick on the f64 state: q, v rounded to f32 (`as f32`, round
    /// to nearest), τ widened to f64 (exact).
    pub fn tick(&self, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<Status, String> {
        let q32: Vec<f32> = q.iter().map(|&x| x as f32).collect();
        let v32: Vec<f32> = v.iter().map(|&x| x as f32).collect();
        let mut t32 = vec![0.0f32; tau.len()];
        let s = self
            .law
            .step(self.set, self.schedule, &q32, &v32, &mut t32)
            .map_err(|e| format!("{e:?}"))?;
        for (t, &x) in tau.iter_mut().zip(&t32) {
            *t = f64::from(x);
        }
        Ok(s)
    }
}
