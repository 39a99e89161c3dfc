//! Reference tracking with the designed gain table: the policy of the
//! squat, pose-change and contact-switch scenarios,
//!
//! τ = Σ_k w_k · (τ₀,k − K_k · [q ⊖ q_ref(t); v − v_ref(t)]),
//!
//! saturated at the effort limits. The nominal q₀ of each table entry is
//! replaced by the time-varying reference q_ref(t) of a
//! [`super::reference`] family; the feed-forward τ₀ and the gains K are the
//! table's. The weights w_k are either
//!
//! - [`Gains::Fixed`]: one entry, w = 1 — "without relinearization (i.e.
//!   constant gains and feed-forward torques)", Mason 2014 Fig. 6;
//! - [`Gains::Scheduled`]: the runtime's own [`lookup`] of (set, schedule)
//!   with the reference's scheduling value, (1 − w, w) on the bracketing
//!   entries, exactly as the emitted crate's `step` blends them;
//! - [`Gains::Blend`]: two entries with a weight given by the reference
//!   (the hand-over between contact sets, "Combine Multiple Controllers").
//!
//! With [`RefState::tau_ff`] the feed-forward τ₀ of every entry is
//! replaced by the reference's own (its inverse dynamics).
//!
//! Each law is the runtime's [`law`] kernel (the one the emitted `step`
//! runs) on an entry whose q₀ is q_ref and on the velocity error; at
//! q_ref = q₀, v_ref = 0 and a fixed entry this is the emitted `step`.

use super::integrator::Policy;
use tauforge::control::law::EngineController;
use tauforge::model::Model;
use tauforge_runtime::control::{law, lookup, saturate, GainEntry};

/// Which entries of the table act, and with what weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gains {
    /// One table entry.
    Fixed(usize),
    /// The table's interpolation in this contact set at the reference's
    /// scheduling value.
    Scheduled(u16),
    /// (1 − w)·entry a + w·entry b, w from the reference.
    Blend(usize, usize),
}

/// The reference at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct RefState {
    /// q_ref (NQ).
    pub q: Vec<f64>,
    /// v_ref (NV).
    pub v: Vec<f64>,
    /// Scheduling value ([`Gains::Scheduled`]) or blend weight
    /// ([`Gains::Blend`]).
    pub schedule: f64,
    /// Gains of this instant.
    pub gains: Gains,
    /// Feed-forward replacing the entries' τ₀ (e.g. the inverse dynamics
    /// of the reference, [`super::feedforward`]); None: the table's τ₀.
    pub tau_ff: Option<Vec<f64>>,
}

/// The tracking policy: the reference as a function of time, sampled at
/// each control tick (tick n at `t0 + n·control_dt`).
pub struct Tracking<'m> {
    /// The table.
    pub law: EngineController<f64>,
    /// The reference.
    pub reference: Box<dyn FnMut(f64) -> Result<RefState, String> + 'm>,
    /// Time of the first tick.
    pub t0: f64,
    /// Control period.
    pub control_dt: f64,
    ticks: u64,
    /// The reference of the last tick.
    pub last: Option<RefState>,
}

impl<'m> Tracking<'m> {
    /// The gain table of `c` (designed for `model`) tracking `reference`.
    pub fn new(
        model: &Model,
        s: &tauforge::control::schedule::GainSchedule,
        t0: f64,
        control_dt: f64,
        reference: Box<dyn FnMut(f64) -> Result<RefState, String> + 'm>,
    ) -> Self {
        Tracking {
            law: EngineController::new(model, s),
            reference,
            t0,
            control_dt,
            ticks: 0,
            last: None,
        }
    }

    fn one(
        &self,
        k: usize,
        r: &RefState,
        q: &[f64],
        verr: &[f64],
        scratch: &mut [f64],
        out: &mut [f64],
    ) -> Result<(), String> {
        let e = self
            .law
            .entries
            .get(k)
            .ok_or_else(|| format!("no gain-table entry {k}"))?;
        let tau0 = r.tau_ff.as_deref().unwrap_or(&e.tau0);
        let g = GainEntry {
            set: e.set,
            schedule: e.schedule,
            q0: &r.q,
            tau0,
            k: &e.k,
        };
        law(&g, &self.law.layout, q, verr, scratch, out).map_err(|e| format!("{e:?}"))
    }
}

impl Policy for Tracking<'_> {
    fn tau(&mut self, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<(), String> {
        let t = self.t0 + self.ticks as f64 * self.control_dt;
        self.ticks += 1;
        let r = (self.reference)(t)?;
        let verr: Vec<f64> = v.iter().zip(&r.v).map(|(a, b)| a - b).collect();
        let mut scratch = vec![0.0; v.len()];
        let (a, b, w) = match r.gains {
            Gains::Fixed(k) => (k, k, 0.0),
            Gains::Blend(a, b) => (a, b, r.schedule.clamp(0.0, 1.0)),
            Gains::Scheduled(set) => {
                let table = self.law.table();
                let br = lookup(&table, set, r.schedule).map_err(|e| format!("{e:?}"))?;
                (br.lo, br.hi, br.w)
            }
        };
        self.one(a, &r, q, &verr, &mut scratch, tau)?;
        if w != 0.0 {
            let mut hi = vec![0.0; tau.len()];
            self.one(b, &r, q, &verr, &mut scratch, &mut hi)?;
            for (t, h) in tau.iter_mut().zip(&hi) {
                *t = (1.0 - w) * *t + w * h;
            }
        }
        saturate(tau, &self.law.effort_limit);
        self.last = Some(r);
        if tau.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err("non-finite torque".into())
        }
    }
}

/// How a tracking run ended.
pub struct TrackRun<'m> {
    /// Time and reason of a fall.
    pub fall: Option<(f64, String)>,
    /// The simulator at the end.
    pub sim: super::integrator::Sim<'m>,
    /// Wall time (s).
    pub wall_time: f64,
}

/// Runs `policy` from `q0` at rest until `t_end` with the push scenarios'
/// fall rules (feet flagged by `swing(t)` are not checked), calling
/// `sample` every control tick.
pub fn run_tracking<'m>(
    model: &'m Model,
    q0: Vec<f64>,
    feet: Vec<super::integrator::Foot>,
    opts: super::integrator::SimOptions,
    t_end: f64,
    policy: &mut dyn Policy,
    mut swing: impl FnMut(f64) -> Vec<bool>,
    mut sample: impl FnMut(&mut super::integrator::Sim<'m>),
) -> Result<TrackRun<'m>, super::integrator::SimError> {
    use super::integrator::Sim;
    use super::reference::placements;
    use super::scenario::FallDetector;
    let t_wall = std::time::Instant::now();
    let mut data = tauforge::engine::Data::<f64>::new(model);
    let _ = tauforge::engine::com::center_of_mass(model, &mut data, &q0);
    let weight = data.mass * model.gravity[2].abs();
    let soles0 = placements(model, &q0, &feet.iter().map(|x| x.frame).collect::<Vec<_>>())
        .iter()
        .map(|p| p.1.trans)
        .collect();
    let polygons = feet
        .iter()
        .map(|x| x.corners.iter().map(|k| [k[0], k[1]]).collect())
        .collect();
    let mut det = FallDetector::from_parts(soles0, polygons, weight);
    let mut sim = Sim::new(model, q0, vec![0.0; model.nv], feet, opts)?;
    let every = (opts.control_dt / opts.dt).round().max(1.0) as u64;
    let mut k = 0u64;
    let mut fall = None;
    while sim.t < t_end - 0.5 * opts.dt {
        sim.step(policy)?;
        det.swing = swing(sim.t);
        if let Some(r) = det.check(&sim) {
            fall = Some((sim.t, r));
            break;
        }
        k += 1;
        if k.is_multiple_of(every) {
            sample(&mut sim);
        }
    }
    Ok(TrackRun {
        fall,
        sim,
        wall_time: t_wall.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::tests::setup;

    /// At q_ref = q₀, v_ref = 0 and a fixed entry the tracking law is the
    /// table's own tick (`EngineController::step`, bit-identical to the
    /// emitted `step`): the same torques bit for bit, on perturbed states
    /// around every entry. A blend with weight 0 is the first entry, and a
    /// moving reference changes the torque (the reference is used at all).
    #[test]
    fn tracking_constant_reference_is_the_table_tick() {
        let (model, c) = setup();
        let s = &c.schedule;
        let table = EngineController::<f64>::new(model, s);
        for (k, e) in s.entries.iter().enumerate() {
            let q0 = e.q0.clone();
            let nv = model.nv;
            let fixed = RefState {
                q: q0.clone(),
                v: vec![0.0; nv],
                schedule: 0.0,
                gains: Gains::Fixed(k),
                tau_ff: None,
            };
            let r = fixed.clone();
            let mut tr = Tracking::new(model, s, 0.0, 1e-3, Box::new(move |_| Ok(r.clone())));
            let mut q = q0.clone();
            for (i, x) in q.iter_mut().enumerate().skip(7) {
                *x += 1e-3 * ((i * 7 + k) as f64).sin();
            }
            let v: Vec<f64> = (0..nv).map(|i| 1e-2 * ((i + 3 * k) as f64).cos()).collect();
            let (mut a, mut b) = (vec![0.0; nv - 6], vec![0.0; nv - 6]);
            tr.tau(&q, &v, &mut a).unwrap();
            let st = table.step(s.entries[k].set as u16, e.schedule, &q, &v, &mut b).unwrap();
            assert!(
                matches!(
                    st,
                    tauforge_runtime::control::Status::Ok | tauforge_runtime::control::Status::Saturated
                ),
                "{st:?}"
            );
            for (j, (x, y)) in a.iter().zip(&b).enumerate() {
                assert_eq!(x.to_bits(), y.to_bits(), "entry {k} ({}), τ[{j}]: {x} vs {y}", e.pose);
            }
            // Blend at w = 0 is its first entry.
            let r0 = RefState {
                gains: Gains::Blend(k, (k + 1) % s.entries.len()),
                ..fixed.clone()
            };
            let mut tb = Tracking::new(model, s, 0.0, 1e-3, Box::new(move |_| Ok(r0.clone())));
            let mut c0 = vec![0.0; nv - 6];
            tb.tau(&q, &v, &mut c0).unwrap();
            assert_eq!(c0, a);
            // A reference velocity enters as v − v_ref.
            let rv = RefState {
                v: vec![0.1; nv],
                ..fixed.clone()
            };
            let mut tv = Tracking::new(model, s, 0.0, 1e-3, Box::new(move |_| Ok(rv.clone())));
            let mut d = vec![0.0; nv - 6];
            tv.tau(&q, &v, &mut d).unwrap();
            assert_ne!(d, a, "v_ref ignored");
            // And q_ref replaces q₀.
            let mut qr = q0.clone();
            qr[7] += 1e-2;
            let rq = RefState { q: qr, ..fixed.clone() };
            let mut tq = Tracking::new(model, s, 0.0, 1e-3, Box::new(move |_| Ok(rq.clone())));
            tq.tau(&q, &v, &mut d).unwrap();
            assert_ne!(d, a, "q_ref ignored");
        }
    }
}
