//! The engine-side control law: a designed [`GainSchedule`] cast to the
//! scalar type `T` (through [`Scalar::from_f64`], the engine's one cast
//! point, which is what the emitted constants parse back to) and run by the
//! same `tauforge_runtime::control` kernel the emitted crates call. The
//! emitted crate's `tests/controller.rs` compares its `const` tables and
//! its `step` with this, bit for bit.

use super::linearize::layout;
use super::schedule::GainSchedule;
use crate::model::Model;
use tauforge_runtime::control::{Controller, Coord, GainEntry, Real, Status, TickError};

/// One entry, owned, in `T`.
#[derive(Clone, Debug, PartialEq)]
pub struct OwnedEntry<T> {
    /// Contact-set index.
    pub set: u16,
    /// Scheduling value.
    pub schedule: T,
    /// `q₀` (NQ).
    pub q0: Vec<T>,
    /// `τ₀` (NU).
    pub tau0: Vec<T>,
    /// `K` row-major (NU × 2NV).
    pub k: Vec<T>,
}

/// The schedule in `T`, ready to run.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineController<T> {
    /// The entries, in table order.
    pub entries: Vec<OwnedEntry<T>>,
    /// The layout.
    pub layout: Vec<Coord>,
    /// Effort limits (NU; 0 = unlimited).
    pub effort_limit: Vec<T>,
}

impl<T: Real> EngineController<T> {
    /// Casts `s` (designed for `model`) to `T`.
    pub fn new(model: &Model, s: &GainSchedule) -> Self {
        let c = |x: &f64| T::from_f64(*x);
        let entries = s
            .entries
            .iter()
            .map(|e| OwnedEntry {
                set: e.set as u16,
                schedule: T::from_f64(e.schedule),
                q0: e.q0.iter().map(c).collect(),
                tau0: e.tau0.iter().map(c).collect(),
                k: (0..e.k.nrows())
                    .flat_map(|i| (0..e.k.ncols()).map(move |j| (i, j)))
                    .map(|(i, j)| T::from_f64(e.k[(i, j)]))
                    .collect(),
            })
            .collect();
        EngineController {
            entries,
            layout: layout(model),
            effort_limit: s.effort_limit.iter().map(c).collect(),
        }
    }

    /// The runtime's view of the table.
    pub fn table(&self) -> Vec<GainEntry<'_, T>> {
        self.entries
            .iter()
            .map(|e| GainEntry {
                set: e.set,
                schedule: e.schedule,
                q0: &e.q0,
                tau0: &e.tau0,
                k: &e.k,
            })
            .collect()
    }

    /// One tick (see `tauforge_runtime::control::step`).
    pub fn step(&self, set: u16, schedule: T, q: &[T], v: &[T], tau: &mut [T]) -> Result<Status, TickError> {
        let table = self.table();
        let ctrl = Controller {
            table: &table,
            layout: &self.layout,
            effort_limit: &self.effort_limit,
        };
        let mut scratch = vec![T::zero(); v.len()];
        ctrl.step(set, schedule, q, v, &mut scratch, tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::schedule::tests::humanoid38_standing;
    use nalgebra::DVector;

    #[test]
    fn law_matches_the_design_near_the_nominal_pose() {
        let (m, _, s) = humanoid38_standing();
        let ctrl = EngineController::<f64>::new(&m, &s);
        let e = &s.entries[0];
        let nu = m.nv - 6;
        // At the nominal state the law gives τ₀ exactly (x = 0).
        let mut tau = vec![0.0; nu];
        let st = ctrl.step(0, 0.0, &e.q0, &vec![0.0; m.nv], &mut tau).unwrap();
        assert!(matches!(st, Status::Ok | Status::Saturated));
        assert_eq!(tau, e.tau0);
        // A joint perturbation: τ₀ − K x with x = [δ; v].
        let mut q = e.q0.clone();
        q[7 + 3] += 1e-3;
        let v: Vec<f64> = (0..m.nv).map(|i| 1e-3 * (i as f64).sin()).collect();
        let mut x = DVector::zeros(2 * m.nv);
        x[6 + 3] = 1e-3;
        for i in 0..m.nv {
            x[m.nv + i] = v[i];
        }
        let expect = DVector::from_column_slice(&e.tau0) - &e.k * x;
        // Inside every effort limit: computed, nothing clamped.
        assert_eq!(
            ctrl.step(0, 0.0, &q, &v, &mut tau).unwrap(),
            tauforge_runtime::control::Status::Ok
        );
        let err = (DVector::from_column_slice(&tau) - &expect).amax();
        assert!(err < 1e-9 * expect.amax(), "{err}");
        // Unknown set → error, zeros.
        assert!(ctrl.step(7, 0.0, &q, &v, &mut tau).is_err());
        assert!(tau.iter().all(|&t| t == 0.0));
        // f32 casts go through from_f64.
        let c32 = EngineController::<f32>::new(&m, &s);
        assert_eq!(c32.entries[0].k[5].to_bits(), (e.k[(0, 5)] as f32).to_bits());
    }
}
