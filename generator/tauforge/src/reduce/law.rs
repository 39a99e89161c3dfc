//! The engine-side reduced tick: a [`ReducedController`] cast to `T`
//! through `Scalar::from_f64` (what the emitted constants parse back to)
//! and run by `tauforge_runtime::control::ReducedGains::step`, the kernel
//! the emitted crates call. Compared bit for bit by the crates'
//! `tests/reduced.rs`.

use super::reduced_lqr::ReducedController;
use crate::control::linearize::layout;
use crate::model::Model;
use nalgebra::DMatrix;
use tauforge_runtime::control::{Coord, Real, ReducedGains, Status, TickError};

fn rows<T: Real>(m: &DMatrix<f64>) -> Vec<T> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| T::from_f64(m[(i, j)]))
        .collect()
}

/// Owned constants of one reduced controller in `T`.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineReduced<T> {
    /// k.
    pub k: usize,
    /// q₀ (NQ).
    pub q0: Vec<T>,
    /// τ₀ (NU).
    pub tau0: Vec<T>,
    /// Ūᵀ (k × NV, row-major).
    pub u_bar_t: Vec<T>,
    /// M̂ (k × k).
    pub m_hat: Vec<T>,
    /// Ĝ (k × k).
    pub g_hat: Vec<T>,
    /// K̂ (k × 2k).
    pub k_hat: Vec<T>,
    /// T (NU × k).
    pub t_map: Vec<T>,
    /// N·diag(I_j) (NU × NU, the joint PD's per-joint inertia folded in) or empty.
    pub null: Vec<T>,
    /// k_p.
    pub kp: T,
    /// k_d.
    pub kd: T,
    /// Layout.
    pub layout: Vec<Coord>,
    /// Effort limits (NU; 0 = unlimited).
    pub effort_limit: Vec<T>,
}

impl<T: Real> EngineReduced<T> {
    /// Casts `c` (designed for `model`) to `T`; `effort_limit` as in the
    /// gain schedule, `joint_pd` as designed.
    pub fn new(model: &Model, c: &ReducedController, joint_pd: Option<(f64, f64)>, effort_limit: &[f64]) -> Self {
        let (kp, kd, null) = match joint_pd {
            Some((kp, kd)) => (kp, kd, rows(&c.null_scaled)),
            None => (0.0, 0.0, Vec::new()),
        };
        EngineReduced {
            k: c.reduction.k,
            q0: c.reduction.q0.iter().map(|x| T::from_f64(*x)).collect(),
            tau0: c.tau0.iter().map(|x| T::from_f64(*x)).collect(),
            u_bar_t: rows(&c.reduction.u_bar.transpose()),
            m_hat: rows(&c.reduction.m_hat),
            g_hat: rows(&c.stiffness.g_hat),
            k_hat: rows(&c.k_hat),
            t_map: rows(&c.torque_map.t),
            null,
            kp: T::from_f64(kp),
            kd: T::from_f64(kd),
            layout: layout(model),
            effort_limit: effort_limit.iter().map(|x| T::from_f64(*x)).collect(),
        }
    }

    /// The runtime's view.
    pub fn gains(&self) -> ReducedGains<'_, T> {
        ReducedGains {
            k: self.k,
            q0: &self.q0,
            tau0: &self.tau0,
            u_bar_t: &self.u_bar_t,
            k_hat: &self.k_hat,
            t_map: &self.t_map,
            null: &self.null,
            kp: self.kp,
            kd: self.kd,
            layout: &self.layout,
            effort_limit: &self.effort_limit,
        }
    }

    /// One tick.
    pub fn step(&self, q: &[T], v: &[T], tau: &mut [T]) -> Result<Status, TickError> {
        let mut scratch = vec![T::zero(); v.len()];
        let mut z = vec![T::zero(); 2 * self.k];
        let mut u = vec![T::zero(); self.k];
        self.gains().step(q, v, &mut scratch, &mut z, &mut u, tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reduce::reduced_lqr::{design_reduced_from, ReducedLqrOptions};
    use crate::reduce::reduction::tests::setup;

    #[test]
    fn law_reduced_tick_equals_the_folded_gain() {
        let (model, q0, contacts, tau0, lin) = setup();
        let _ = contacts.len();
        for joint_pd in [None, Some(crate::reduce::reduced_lqr::DEFAULT_JOINT_PD)] {
            let opts = ReducedLqrOptions {
                k: 5,
                joint_pd,
                ..Default::default()
            };
            let c = design_reduced_from(&model, &q0, &contacts, &tau0, &lin, &opts).unwrap();
            let e = EngineReduced::<f64>::new(&model, &c, joint_pd, &vec![0.0; model.nv - 6]);
            let mut q = q0.clone();
            q[7 + 2] += 0.01;
            q[0] += 0.002;
            let v: Vec<f64> = (0..model.nv).map(|i| 0.01 * ((i as f64) * 0.7).cos()).collect();
            let mut tau = vec![0.0; model.nv - 6];
            let st = e.step(&q, &v, &mut tau).unwrap();
            assert_eq!(st, Status::Ok);
            let want = c.torque(&q, &v).unwrap();
            let err = (nalgebra::DVector::from_column_slice(&tau) - &want).amax();
            assert!(err <= 1e-9 * want.amax().max(1.0), "{joint_pd:?}: {err}");
            // Without the joint term the factored tick is far cheaper than K·x.
            if joint_pd.is_none() {
                assert!(
                    e.gains().ops_per_tick() < (model.nv - 6) * 2 * model.nv / 2,
                    "{}",
                    e.gains().ops_per_tick()
                );
            }
        }
    }
}
