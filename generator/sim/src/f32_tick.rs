//! The f32 tick against the f64 one, in the f64 simulator, with
//! [`F32Lqr`] ([`super::f32_law`]: the full LQR as an f32 board runs it).
//! Used to measure whether
//! f32 is good enough (docs/boards.md "f32 is good enough"): the f32 tick
//! against the f64 one on the states of an f64 push trajectory
//! ([`push_tick_error`]) and of the f64 squat ([`squat_tick_error`],
//! through [`tracking_tick_f32`], [`Tracking`]'s steps in f32), and, as [`crate::controllers::SimPolicy::LqrF32`]
//! (`lqr-f32`), the f32 controller in the loop of the push bisection.

use super::controllers::SimPolicy;
use super::f32_law::F32Lqr;
use super::integrator::SimOptions;
use super::integrator::{Policy, Push, SimError};
use super::scenario::SETTLE;
use super::scenario::{Bench, Scenario, RECOVERY_WINDOW};
use super::squat::{Squat, SquatGains, SQUAT_TOP};
use super::tracking::{run_tracking, Gains, RefState, Tracking};
use tauforge::config::Controller;
use tauforge::control::law::EngineController;
use tauforge::engine::contact::Contact;
use tauforge::engine::Data;
use tauforge::model::Model;
use tauforge_runtime::control::{law as kernel, lookup, saturate, GainEntry, Status};

/// The worst difference between the f32 and the f64 tick over the ticks
/// of a trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct TickError {
    /// Ticks compared.
    pub ticks: usize,
    /// Worst |τ₃₂ − τ₆₄| over ticks and joints (N·m).
    pub worst_abs: f64,
    /// Its joint (actuated index).
    pub worst_abs_joint: usize,
    /// Worst |τ₃₂ − τ₆₄| / effort limit over ticks and the limited joints.
    pub worst_rel: f64,
    /// Its joint.
    pub worst_rel_joint: usize,
    /// Largest |τ₆₄| seen (N·m), for scale.
    pub max_tau: f64,
}

/// Runs the f64 policy and evaluates the f32 one on the same inputs.
struct Compare<'a, 'm> {
    f64: SimPolicy<'m>,
    f32: &'a F32Lqr,
    limit: &'a [f64],
    err: TickError,
}

impl TickError {
    fn new() -> Self {
        TickError {
            ticks: 0,
            worst_abs: 0.0,
            worst_abs_joint: 0,
            worst_rel: 0.0,
            worst_rel_joint: 0,
            max_tau: 0.0,
        }
    }

    /// Adds one tick: `t64` the f64 torques, `t32` the f32 ones widened.
    fn record(&mut self, limit: &[f64], t64: &[f64], t32: &[f64]) -> Result<(), String> {
        self.ticks += 1;
        for (i, (&a, &b)) in t64.iter().zip(t32).enumerate() {
            let d = (a - b).abs();
            if !d.is_finite() {
                return Err(format!("joint {i}: f64 τ {a}, f32 τ {b}"));
            }
            self.max_tau = self.max_tau.max(a.abs());
            if d > self.worst_abs {
                self.worst_abs = d;
                self.worst_abs_joint = i;
            }
            if limit[i] > 0.0 && d / limit[i] > self.worst_rel {
                self.worst_rel = d / limit[i];
                self.worst_rel_joint = i;
            }
        }
        Ok(())
    }
}

impl Policy for Compare<'_, '_> {
    fn tau(&mut self, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<(), String> {
        self.f64.tau(q, v, tau)?;
        let mut t32 = vec![0.0; tau.len()];
        match self.f32.tick(q, v, &mut t32)? {
            Status::Ok | Status::Saturated => {}
            other => return Err(format!("f32 tick: {other:?}")),
        }
        self.err.record(self.limit, tau, &t32)
    }
}

/// Pushes the settled `bench` (whose policy is the f64 law) with scenario
/// `s` at `force` N and, at every control tick over the push and
/// [`RECOVERY_WINDOW`], evaluates `f32` on the f64 trajectory's state; the
/// f64 torques drive the robot. `limit` is the effort limit (NU; 0: none).
pub fn push_tick_error(
    bench: &Bench<'_>,
    f32: &F32Lqr,
    limit: &[f64],
    s: &Scenario,
    force: f64,
) -> Result<TickError, SimError> {
    let mut sim = bench.sim.clone();
    let frame = s
        .frame(sim.model())
        .ok_or_else(|| SimError::Setup(format!("scenario {}: none of the links {:?}", s.name, s.links)))?;
    let start = sim.t;
    sim.pushes.push(Push {
        frame,
        point: s.point,
        force: [force * s.direction[0], force * s.direction[1], force * s.direction[2]],
        start,
        duration: s.duration,
    });
    let mut cmp = Compare {
        f64: bench.policy.clone(),
        f32,
        limit,
        err: TickError::new(),
    };
    let end = start + s.duration + RECOVERY_WINDOW;
    while sim.t < end - 0.5 * sim.opts.dt {
        sim.step(&mut cmp)?;
    }
    Ok(cmp.err)
}

/// [`Tracking`]'s tick in f32 on the reference `r` of its f64 tick: the
/// state, the reference (q_ref, v_ref, the scheduling value, the
/// feed-forward) rounded to f32 as an f32 board would hold them, then the
/// same steps as [`Tracking`]'s (the runtime's `lookup`, `law`, blend and
/// `saturate`) in f32; τ widened to f64.
pub fn tracking_tick_f32(
    law: &EngineController<f32>,
    r: &RefState,
    q: &[f64],
    v: &[f64],
    tau: &mut [f64],
) -> Result<(), String> {
    let c = |x: &[f64]| -> Vec<f32> { x.iter().map(|&y| y as f32).collect() };
    let (q32, qref, tau_ff) = (c(q), c(&r.q), r.tau_ff.as_deref().map(c));
    let verr: Vec<f32> = v.iter().zip(&r.v).map(|(&a, &b)| a as f32 - b as f32).collect();
    let mut scratch = vec![0.0f32; v.len()];
    let schedule = r.schedule as f32;
    let (a, b, w) = match r.gains {
        Gains::Fixed(k) => (k, k, 0.0f32),
        Gains::Blend(a, b) => (a, b, schedule.clamp(0.0, 1.0)),
        Gains::Scheduled(set) => {
            let table = law.table();
            let br = lookup(&table, set, schedule).map_err(|e| format!("{e:?}"))?;
            (br.lo, br.hi, br.w)
        }
    };
    let one = |k: usize, scratch: &mut [f32], out: &mut [f32]| -> Result<(), String> {
        let e = law.entries.get(k).ok_or_else(|| format!("no gain-table entry {k}"))?;
        let g = GainEntry {
            set: e.set,
            schedule: e.schedule,
            q0: &qref,
            tau0: tau_ff.as_deref().unwrap_or(&e.tau0),
            k: &e.k,
        };
        kernel(&g, &law.layout, &q32, &verr, scratch, out).map_err(|e| format!("{e:?}"))
    };
    let mut t32 = vec![0.0f32; tau.len()];
    one(a, &mut scratch, &mut t32)?;
    if w != 0.0 {
        let mut hi = vec![0.0f32; tau.len()];
        one(b, &mut scratch, &mut hi)?;
        for (t, h) in t32.iter_mut().zip(&hi) {
            *t = (1.0 - w) * *t + w * h;
        }
    }
    saturate(&mut t32, &law.effort_limit);
    for (t, &x) in tau.iter_mut().zip(&t32) {
        *t = f64::from(x);
    }
    Ok(())
}

/// Runs [`Tracking`] (f64) and evaluates [`tracking_tick_f32`] on its
/// inputs and reference.
struct TrackCompare<'a, 'm> {
    f64: Tracking<'m>,
    f32: &'a EngineController<f32>,
    limit: &'a [f64],
    err: TickError,
}

impl Policy for TrackCompare<'_, '_> {
    fn tau(&mut self, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<(), String> {
        self.f64.tau(q, v, tau)?;
        let r = self.f64.last.as_ref().ok_or("no reference")?;
        let mut t32 = vec![0.0; tau.len()];
        tracking_tick_f32(self.f32, r, q, v, &mut t32)?;
        self.err.record(self.limit, tau, &t32)
    }
}

/// The squat `sq` at `f` Hz with `gains` ([`crate::squat::run`]'s
/// reference and duration) under the f64 tracking law, evaluating its f32
/// tick on every tick's state. Errors if the f64 run falls.
pub fn squat_tick_error(
    model: &Model,
    c: &Controller,
    sq: &Squat,
    opts: SimOptions,
    f: f64,
    gains: SquatGains,
) -> Result<TickError, SimError> {
    let ts = SETTLE;
    let periods = (5.0 * f).ceil().max(2.0);
    let t_end = ts + periods / f;
    let (q0, _) = sq.family.at(model, SQUAT_TOP);
    let contacts: &[Contact] = &c.schedule.set_contacts[sq.set as usize];
    let mut ws = Data::<f64>::new(model);
    let track = Tracking::new(
        model,
        &c.schedule,
        0.0,
        opts.control_dt,
        Box::new(move |t| sq.reference(model, f, ts, t, gains, Some((&mut ws, contacts)))),
    );
    let law32 = EngineController::<f32>::new(model, &c.schedule);
    let mut cmp = TrackCompare {
        f64: track,
        f32: &law32,
        limit: &c.schedule.effort_limit,
        err: TickError::new(),
    };
    let run = run_tracking(
        model,
        q0,
        sq.feet.clone(),
        opts,
        t_end,
        &mut cmp,
        |_| vec![false; sq.feet.len()],
        |_| {},
    )?;
    if let Some((t, why)) = run.fall {
        return Err(SimError::Setup(format!("the f64 squat fell at {t:.3} s: {why}")));
    }
    Ok(cmp.err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::scenario;
    use crate::scenario::tests::{bench, setup};

    fn f32_law() -> F32Lqr {
        let (model, c) = setup();
        F32Lqr::new(model, c, &c.schedule.entries[0].pose).unwrap()
    }

    /// Measured (docs/boards.md "f32 is good enough"): over the 3,100
    /// ticks of the f64 LQR's push-back-150 (150 N × 0.1 s) trajectory of
    /// examples/humanoid38.toml, the f32 tick differs from the f64 one by at
    /// most 2.9·10⁻⁵ N·m (joint 10), 1.5·10⁻⁷ of its effort limit, with
    /// |τ| up to 42.9 N·m. The bounds are ~2.7× that.
    #[test]
    fn f32_tick_along_the_push_back_150_trajectory() {
        let (_, c) = setup();
        let b = bench("lqr", 5e-4);
        let s = scenario("push-back-150").unwrap();
        let e = push_tick_error(&b, &f32_law(), &c.schedule.effort_limit, s, s.force).unwrap();
        println!("{e:?}");
        assert!(e.ticks >= 3000 && e.max_tau > 10.0, "{e:?}");
        assert!(e.worst_abs < BOUND_ABS && e.worst_rel < BOUND_REL, "{e:?}");
    }

    /// The bound catches a wrong f32 table: one gain of the f32 law off by
    /// 10⁻³ (relative) exceeds it.
    #[test]
    fn f32_tick_bound_catches_one_perturbed_gain() {
        let (_, c) = setup();
        let b = bench("lqr", 5e-4);
        let s = scenario("push-back-150").unwrap();
        let mut law = f32_law();
        let k = &mut law.law.entries[0].k;
        let (j, _) = k.iter().enumerate().fold(
            (0, 0.0f32),
            |(bj, bv), (j, &x)| if x.abs() > bv { (j, x.abs()) } else { (bj, bv) },
        );
        k[j] *= 1.001;
        let e = push_tick_error(&b, &law, &c.schedule.effort_limit, s, s.force).unwrap();
        println!("{e:?}");
        assert!(e.worst_abs > BOUND_ABS || e.worst_rel > BOUND_REL, "{e:?}");
    }

    /// The largest rejected push-back (0.1 s, bisected to 0.5 N) of
    /// humanoid38 with the f32 LQR in the loop against the f64 one. Goal
    /// (issue 20 item 7): ≥ 0.98 of it.
    #[test]
    fn f32_in_the_loop_rejects_push_back_within_2_percent_of_f64() {
        let (model, c) = setup();
        let e = &c.schedule.entries[0];
        let s = scenario("push-back").unwrap();
        let f = |name: &str| {
            let pol = crate::controllers::policy(model, c, name, &e.pose).unwrap();
            let feet = crate::scenario::feet_of(c, e.set).unwrap();
            let opts = crate::integrator::SimOptions {
                dt: 5e-4,
                ..Default::default()
            };
            let b = Bench::new(model, &e.q0, feet, opts, pol).unwrap();
            b.max_rejected_force(s, 0.5).unwrap()
        };
        let (f64_max, n64) = f("lqr");
        let (f32_max, n32) = f("lqr-f32");
        let ratio = f32_max / f64_max;
        println!(
            "push-back max rejected: f64 {f64_max:.2} N ({n64} runs), f32 {f32_max:.2} N ({n32} runs), ratio {ratio:.4}"
        );
        assert!(ratio >= 0.98, "ratio {ratio}");
    }

    /// The squat (1 Hz, ±1.8 cm: the amplitude humanoid38 tracks, see
    /// `squat::tests`) with the scheduled gains and with the
    /// inverse-dynamics feed-forward: the f32 tracking tick on the f64
    /// trajectory's states (5,500 ticks, settling included), within the
    /// same bounds as the push. Measured: 2.4·10⁻⁵ N·m, 1.1·10⁻⁷ of the
    /// effort limit (scheduled) and 1.4·10⁻⁵ N·m, 7.0·10⁻⁸ (feed-forward),
    /// with |τ| up to 56.4 and 50.2 N·m.
    #[test]
    fn f32_tick_along_the_squat_trajectories() {
        let (model, c) = setup();
        let sq = Squat::prepare(model, c, 0, 0.018).unwrap();
        for g in [SquatGains::Scheduled, SquatGains::FixedInverseDynamics] {
            let e = squat_tick_error(model, c, &sq, SimOptions::default(), 1.0, g).unwrap();
            println!("squat 1 Hz ±1.8 cm, {}: {e:?}", g.name());
            assert!(e.ticks >= 5000 && e.max_tau > 10.0, "{e:?}");
            assert!(
                e.worst_abs < BOUND_ABS && e.worst_rel < BOUND_REL,
                "{}: {e:?}",
                g.name()
            );
        }
    }

    const BOUND_ABS: f64 = 8e-5;
    const BOUND_REL: f64 = 4e-7;
}
