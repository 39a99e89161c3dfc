//! The controllers under test, as simulator [`Policy`]s:
//!
//! - `lqr`: the full whole-body LQR, [`EngineController`] (the engine-side
//!   law, bit-identical to the emitted crate's `step`) at one gain-table
//!   entry;
//! - a reduced controller by its config name (`k2`, `k5`):
//!   [`EngineReduced`], likewise bit-identical to the emitted crate;
//! - `NAME-qp` for a reduced controller `NAME`: its reduced LQR with the
//!   host-side QP torque map [`crate::qp`] (dynamics, friction,
//!   CoP) instead of the closed-form map; not emitted;
//! - `pd`: the diagonal-PD baseline, τ = τ₀ − K_pp,ii·δθ_i − K_pv,ii·θ̇_i with
//!   the gains the diagonal of the same LQR gain's joint columns (Mason
//!   2014's baseline), saturated at the same effort limits.
//!
//! A safe-torque-off status of the law is an error: the simulator stops.

use super::integrator::Policy;
use tauforge::config::Controller;
use tauforge::control::law::EngineController;
use tauforge::engine::configuration::difference;
use tauforge::model::Model;
use tauforge::reduce::law::EngineReduced;
use tauforge_runtime::control::Status;

/// A policy the benchmark can clone per run.
#[derive(Clone, Debug)]
pub enum SimPolicy<'m> {
    /// The full LQR at a gain-table entry.
    Lqr {
        /// The law.
        law: EngineController<f64>,
        /// Contact set.
        set: u16,
        /// Scheduling value.
        schedule: f64,
    },
    /// The full LQR as an f32 board runs it (`lqr-f32`, not in [`names`]):
    /// [`crate::f32_law`].
    LqrF32(crate::f32_law::F32Lqr),
    /// A reduced controller.
    Reduced(EngineReduced<f64>),
    /// A reduced controller with the QP torque map.
    ReducedQp(Box<crate::qp::QpPolicy<'m>>),
    /// Diagonal PD about (q₀, τ₀).
    Pd {
        /// The model (for q ⊖ q₀).
        model: &'m Model,
        /// q₀.
        q0: Vec<f64>,
        /// τ₀.
        tau0: Vec<f64>,
        /// Position gains (NU).
        kp: Vec<f64>,
        /// Velocity gains (NU).
        kd: Vec<f64>,
        /// Effort limits (NU; 0: none).
        limit: Vec<f64>,
    },
}

fn status(s: Status) -> Result<(), String> {
    match s {
        Status::Ok | Status::Saturated => Ok(()),
        other => Err(format!("{other:?}")),
    }
}

impl Policy for SimPolicy<'_> {
    fn tau(&mut self, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<(), String> {
        match self {
            SimPolicy::Lqr { law, set, schedule } => {
                status(law.step(*set, *schedule, q, v, tau).map_err(|e| format!("{e:?}"))?)
            }
            SimPolicy::LqrF32(law) => status(law.tick(q, v, tau)?),
            SimPolicy::Reduced(law) => status(law.step(q, v, tau).map_err(|e| format!("{e:?}"))?),
            SimPolicy::ReducedQp(p) => p.tau(q, v, tau),
            SimPolicy::Pd {
                model,
                q0,
                tau0,
                kp,
                kd,
                limit,
            } => {
                let x = difference(model, q0, q);
                for i in 0..tau.len() {
                    let mut t = tau0[i] - kp[i] * x[6 + i] - kd[i] * v[6 + i];
                    if limit[i] > 0.0 {
                        t = t.clamp(-limit[i], limit[i]);
                    }
                    tau[i] = t;
                }
                if tau.iter().all(|t| t.is_finite()) {
                    Ok(())
                } else {
                    Err("non-finite torque".into())
                }
            }
        }
    }
}

/// The controller names [`policy`] knows for `c`: `lqr`, `pd`, then the
/// reduced controllers.
pub fn names(c: &Controller) -> Vec<String> {
    let mut v = vec!["lqr".to_string(), "pd".to_string()];
    v.extend(c.reduced.iter().map(|r| r.name.clone()));
    v
}

/// The QP-map variants `NAME-qp` of the reduced controllers, which
/// [`policy`] also knows. Not in [`names`], so `tauforge benchmark` keeps
/// its table and its cost (a QP tick costs ≈ 1.5 ms on the host).
pub fn qp_names(c: &Controller) -> Vec<String> {
    c.reduced.iter().map(|r| format!("{}-qp", r.name)).collect()
}

/// `NAME-qp`: the reduced controller `NAME` with the QP torque map, about
/// its own design pose, with the simulator's friction coefficient.
fn qp_policy<'m>(model: &'m Model, c: &Controller, name: &str) -> Option<Result<SimPolicy<'m>, String>> {
    use crate::qp::{QpContact, QpOptions, QpPolicy, QpTorqueMap};
    let base = name.strip_suffix("-qp")?;
    let (i, d) = c.reduced.iter().enumerate().find(|(_, r)| r.name == base)?;
    Some((|| {
        let e = c
            .schedule
            .entries
            .iter()
            .find(|e| e.pose == d.pose)
            .ok_or_else(|| format!("{name}: pose \"{}\" not designed", d.pose))?;
        let opts = QpOptions {
            mu: super::contact::ContactParams::default().mu,
            ..QpOptions::default()
        };
        let idx = &c
            .resolved
            .sets
            .get(e.set)
            .ok_or_else(|| format!("{name}: no contact set {}", e.set))?
            .1;
        let contacts = idx
            .iter()
            .map(|&k| {
                let rc = &c.resolved.contacts[k];
                QpContact::new(rc.contact, &rc.corners, opts.cop_margin)
                    .map_err(|err| format!("{name}: contact \"{}\": {err}", rc.name))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let map = QpTorqueMap::new(model, d.controller.clone(), contacts, &c.schedule.effort_limit, opts)
            .map_err(|err| format!("{name}: {err}"))?;
        let joint_pd = c.reduced.get(i).and_then(|r| r.options.joint_pd);
        let fallback = EngineReduced::new(model, &d.controller, joint_pd, &c.schedule.effort_limit);
        Ok(SimPolicy::ReducedQp(Box::new(QpPolicy {
            model,
            map,
            fallback,
            stats: Default::default(),
        })))
    })())
}

/// The policy `name` about pose `pose` of `c` (designed for `model`).
pub fn policy<'m>(model: &'m Model, c: &Controller, name: &str, pose: &str) -> Result<SimPolicy<'m>, String> {
    let entry = c
        .schedule
        .entries
        .iter()
        .find(|e| e.pose == pose)
        .ok_or_else(|| format!("no pose \"{pose}\" in the gain table"))?;
    let nv = model.nv;
    match name {
        "lqr" => Ok(SimPolicy::Lqr {
            law: EngineController::new(model, &c.schedule),
            set: entry.set as u16,
            schedule: entry.schedule,
        }),
        "lqr-f32" => Ok(SimPolicy::LqrF32(crate::f32_law::F32Lqr::new(model, c, pose)?)),
        "pd" => {
            let nu = nv - 6;
            Ok(SimPolicy::Pd {
                model,
                q0: entry.q0.clone(),
                tau0: entry.tau0.clone(),
                kp: (0..nu).map(|i| entry.k[(i, 6 + i)]).collect(),
                kd: (0..nu).map(|i| entry.k[(i, nv + 6 + i)]).collect(),
                limit: c.schedule.effort_limit.clone(),
            })
        }
        _ => {
            if let Some(p) = qp_policy(model, c, name) {
                return p;
            }
            let (i, d) = c
                .reduced
                .iter()
                .enumerate()
                .find(|(_, r)| r.name == name)
                .ok_or_else(|| {
                    format!(
                        "no controller \"{name}\" (known: {})",
                        [names(c), qp_names(c)].concat().join(", ")
                    )
                })?;
            let joint_pd = c.reduced.get(i).and_then(|r| r.options.joint_pd);
            Ok(SimPolicy::Reduced(EngineReduced::new(
                model,
                &d.controller,
                joint_pd,
                &c.schedule.effort_limit,
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::tests::setup;

    /// Every name [`names`] and [`qp_names`] list resolves at the standing
    /// pose; the PD baseline is exactly the diagonal of the LQR gain's joint
    /// columns; `lqr` at the nominal state gives τ₀; unknown names and poses
    /// are errors that say what exists.
    #[test]
    fn controllers_names_resolve_and_errors_list_the_choices() {
        let (model, c) = setup();
        let e = &c.schedule.entries[0];
        for n in names(c).iter().chain(&qp_names(c)) {
            assert!(policy(model, c, n, &e.pose).is_ok(), "{n}");
        }
        let nv = model.nv;
        match policy(model, c, "pd", &e.pose).unwrap() {
            SimPolicy::Pd { kp, kd, .. } => {
                assert_eq!(kp.len(), nv - 6);
                for i in 0..nv - 6 {
                    assert_eq!(kp[i], e.k[(i, 6 + i)]);
                    assert_eq!(kd[i], e.k[(i, nv + 6 + i)]);
                }
            }
            _ => panic!("pd is not the PD baseline"),
        }
        let mut p = policy(model, c, "lqr", &e.pose).unwrap();
        let mut tau = vec![0.0; nv - 6];
        p.tau(&e.q0, &vec![0.0; nv], &mut tau).unwrap();
        for (t, t0) in tau.iter().zip(&e.tau0) {
            assert_eq!(t.to_bits(), t0.to_bits());
        }
        let err = policy(model, c, "nope", &e.pose).err().unwrap();
        assert!(
            err.contains("\"nope\"") && err.contains("lqr") && err.contains("k5-qp"),
            "{err}"
        );
        let err = policy(model, c, "lqr", "nowhere").err().unwrap();
        assert!(err.contains("\"nowhere\""), "{err}");
    }
}
