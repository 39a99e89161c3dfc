//! The nonlinear floating-base simulator: the engine's full dynamics,
//! never a linearization,
//!
//! M(q)·v̇ = Sᵀτ + Σ J_iᵀ f_i + J_pushᵀ f_push − h(q, v),
//!
//! with M from [`crba`], h = C(q,v)·v + g(q) from [`nonlinear_effects`], the
//! corner forces f_i of [`super::contact`] and their point Jacobians J_i
//! (3×NV, from the sole frame's `LOCAL_WORLD_ALIGNED` Jacobian shifted to
//! the corner).
//!
//! **Step** (fixed dt, semi-implicit Euler on the manifold): the contact
//! forces are taken linearly-implicitly in v⁺ (Baraff & Witkin 1998), so
//! the stiff corner dampers don't bound dt through the light feet:
//!
//! (M + dt·Σ JᵢᵀDᵢJᵢ + dt²·Σ JᵢᵀKᵢJᵢ)·Δv = dt·(F − dt·Σ JᵢᵀKᵢJᵢ·v),
//! v⁺ = v + Δv, q⁺ = q ⊕ v⁺·dt ([`integrate`]),
//!
//! where F is the right-hand side above at (q, v) and Dᵢ, Kᵢ the corner's
//! active damping and stiffness ([`CornerForce`]). With no contact this is
//! plain symplectic Euler. The solve is a Cholesky factorization.
//!
//! **Controller:** a [`Policy`] runs every `control_dt` (1 kHz) on the
//! measured state, optionally with seeded Gaussian sensor noise, and its
//! torque is held (zero-order hold), optionally one tick late.

use super::contact::{corner_force, ContactParams, CornerForce, CornerState};
use nalgebra::{DMatrix, DVector};
use tauforge::engine::com::center_of_mass;
use tauforge::engine::configuration::integrate;
use tauforge::engine::crba::crba;
use tauforge::engine::jacobian::{frame_jacobian_after_fk, ReferenceFrame};
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::rnea::nonlinear_effects;
use tauforge::engine::spatial::Se3;
use tauforge::engine::Data;
use tauforge::model::Model;
use tauforge::rng::SplitMix64;

/// A foot: a frame and its corner points in that frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Foot {
    /// Name (the contact's).
    pub name: String,
    /// Frame index.
    pub frame: usize,
    /// Corners in the frame (m).
    pub corners: Vec<[f64; 3]>,
}

/// An external force at a point of a frame, constant in world axes, on
/// `[start, start + duration)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Push {
    /// Frame index.
    pub frame: usize,
    /// Point in the frame (m).
    pub point: [f64; 3],
    /// World force (N).
    pub force: [f64; 3],
    /// Start time (s).
    pub start: f64,
    /// Duration (s).
    pub duration: f64,
}

/// Seeded Gaussian sensor noise (standard deviations).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// On joint positions (rad).
    pub q: f64,
    /// On all velocities (rad/s, m/s).
    pub v: f64,
    /// Seed.
    pub seed: u64,
}

/// Simulator options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Integration step (s), ≤ 1 ms.
    pub dt: f64,
    /// Controller period (s), a multiple of `dt`.
    pub control_dt: f64,
    /// Apply each tick's torque one tick late.
    pub delay: bool,
    /// Sensor noise.
    pub noise: Option<Noise>,
    /// Contact parameters.
    pub contact: ContactParams,
    /// Ground contact on (off: a free-floating robot).
    pub ground: bool,
    /// Joint limits on: the applied torque is clamped to the URDF effort
    /// limits (whatever the controller asks) and each position limit is a
    /// unilateral spring-damper, [`JointStop`].
    pub limits: bool,
}

/// A joint's position stop: past a limit, τ = k·δ − d·θ̇ pushing back
/// (never pulling), δ the overshoot, taken linearly-implicitly like the
/// contacts. k = 10⁴ N·m/rad, d = 50 N·m·s/rad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointStop {
    /// Stiffness (N·m/rad).
    pub k: f64,
    /// Damping (N·m·s/rad).
    pub d: f64,
}

/// The stops of [`SimOptions::limits`].
pub const JOINT_STOP: JointStop = JointStop { k: 1.0e4, d: 50.0 };

impl Default for SimOptions {
    /// dt = 0.5 ms, 1 kHz control, no delay, no noise, default contact,
    /// joint limits on.
    fn default() -> Self {
        SimOptions {
            dt: 5e-4,
            control_dt: 1e-3,
            delay: false,
            noise: None,
            contact: ContactParams::default(),
            ground: true,
            limits: true,
        }
    }
}

/// A controller under test: torque (NU = NV − 6) from the measured state.
pub trait Policy {
    /// One tick.
    fn tau(&mut self, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<(), String>;
}

/// Zero torque.
#[derive(Clone, Copy, Debug, Default)]
pub struct Passive;

impl Policy for Passive {
    fn tau(&mut self, _q: &[f64], _v: &[f64], tau: &mut [f64]) -> Result<(), String> {
        tau.iter_mut().for_each(|t| *t = 0.0);
        Ok(())
    }
}

/// Why a step failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// Bad options or state.
    #[error("simulator: {0}")]
    Setup(String),
    /// The controller refused.
    #[error("controller at t = {t:.4} s: {reason}")]
    Controller {
        /// Time.
        t: f64,
        /// Why.
        reason: String,
    },
    /// M + dt·D + dt²·K not positive definite, or the state is not finite.
    #[error("dynamics at t = {0:.4} s: singular or non-finite")]
    Diverged(f64),
}

/// What one step saw, for the outcome detector.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepInfo {
    /// Per foot, per corner: the world force.
    pub forces: Vec<Vec<[f64; 3]>>,
    /// Per foot: the sole frame's world placement.
    pub soles: Vec<Se3<f64>>,
}

/// The noise source: the workspace's SplitMix64 (state = the seed) and
/// its Box–Muller pairs, the second normal of each pair kept for the next
/// call, so noise is reproducible without a dependency.
/// Shared with the MuJoCo backend, so a seed means the same draws in both.
#[derive(Clone, Debug)]
pub(crate) struct Rng {
    bits: SplitMix64,
    spare: Option<f64>,
}

impl Rng {
    pub(crate) fn seeded(seed: u64) -> Self {
        Self {
            bits: SplitMix64::from_state(seed),
            spare: None,
        }
    }

    pub(crate) fn normal(&mut self) -> f64 {
        if let Some(x) = self.spare.take() {
            return x;
        }
        let (c, s) = self.bits.normal_pair();
        self.spare = Some(s);
        c
    }
}

/// The simulator state and workspace.
#[derive(Clone, Debug)]
pub struct Sim<'m> {
    model: &'m Model,
    data: Data<f64>,
    /// The feet.
    pub feet: Vec<Foot>,
    /// Options.
    pub opts: SimOptions,
    /// Configuration (NQ).
    pub q: Vec<f64>,
    /// Velocity (NV).
    pub v: Vec<f64>,
    /// Time (s).
    pub t: f64,
    /// Pushes.
    pub pushes: Vec<Push>,
    /// What the last step saw.
    pub info: StepInfo,
    /// The torque being applied (NU).
    pub tau: Vec<f64>,
    pending: Vec<f64>,
    corners: Vec<Vec<CornerState>>,
    steps: u64,
    ratio: u64,
    rng: Rng,
    jbuf: Vec<f64>,
    jc: Vec<f64>,
    a: DMatrix<f64>,
    /// Effort limits (NU; 0: none), from the URDF.
    pub effort_limit: Vec<f64>,
    /// Position limits: (q index, v index, lower, upper).
    pub position_limits: Vec<(usize, usize, f64, f64)>,
}

/// The 3×NV point Jacobian (row-major) of world point `p` rigidly attached
/// to a frame whose LOCAL_WORLD_ALIGNED Jacobian is `j6` and origin `o`:
/// J_lin − [p − o]×·J_ang.
fn point_jacobian(j6: &[f64], nv: usize, o: &[f64; 3], p: &[f64; 3], out: &mut [f64]) {
    let r = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    for c in 0..nv {
        let (w0, w1, w2) = (j6[3 * nv + c], j6[4 * nv + c], j6[5 * nv + c]);
        out[c] = j6[c] - (r[1] * w2 - r[2] * w1);
        out[nv + c] = j6[nv + c] - (r[2] * w0 - r[0] * w2);
        out[2 * nv + c] = j6[2 * nv + c] - (r[0] * w1 - r[1] * w0);
    }
}

impl<'m> Sim<'m> {
    /// A simulator at (q, v) with zero torque applied until the first tick.
    pub fn new(
        model: &'m Model,
        q: Vec<f64>,
        v: Vec<f64>,
        feet: Vec<Foot>,
        opts: SimOptions,
    ) -> Result<Self, SimError> {
        if q.len() != model.nq || v.len() != model.nv || model.nv < 6 {
            return Err(SimError::Setup(format!(
                "state dims {}/{} for nq {} nv {} (floating base needed)",
                q.len(),
                v.len(),
                model.nq,
                model.nv
            )));
        }
        if !(opts.dt > 0.0 && opts.dt <= 1e-3) {
            return Err(SimError::Setup(format!("dt = {} s: must be in (0, 1 ms]", opts.dt)));
        }
        let r = opts.control_dt / opts.dt;
        if !(r >= 1.0 - 1e-9) || (r - r.round()).abs() > 1e-6 {
            return Err(SimError::Setup(format!(
                "control_dt = {} s is not a multiple of dt = {} s",
                opts.control_dt, opts.dt
            )));
        }
        for f in &feet {
            if f.frame >= model.frames.len() {
                return Err(SimError::Setup(format!("foot \"{}\": no frame {}", f.name, f.frame)));
            }
        }
        let nu = model.nv - 6;
        let corners = feet
            .iter()
            .map(|f| vec![CornerState::default(); f.corners.len()])
            .collect();
        let seed = opts.noise.map(|n| n.seed).unwrap_or(0);
        Ok(Sim {
            model,
            data: Data::new(model),
            feet,
            opts,
            q,
            v,
            t: 0.0,
            pushes: Vec::new(),
            info: StepInfo::default(),
            tau: vec![0.0; nu],
            pending: vec![0.0; nu],
            corners,
            steps: 0,
            ratio: r.round() as u64,
            rng: Rng::seeded(seed),
            jbuf: vec![0.0; 6 * model.nv],
            jc: vec![0.0; 3 * model.nv],
            a: DMatrix::zeros(model.nv, model.nv),
            effort_limit: if opts.limits {
                tauforge::control::schedule::effort_limits(model).0
            } else {
                vec![0.0; nu]
            },
            position_limits: if opts.limits {
                super::reference::position_limits(model)
            } else {
                Vec::new()
            },
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        self.model
    }

    /// Runs the policy if this step is a control tick.
    fn control(&mut self, policy: &mut dyn Policy) -> Result<(), SimError> {
        if !self.steps.is_multiple_of(self.ratio) {
            return Ok(());
        }
        let (mut qm, mut vm) = (self.q.clone(), self.v.clone());
        if let Some(n) = self.opts.noise {
            for x in qm.iter_mut().skip(7) {
                *x += n.q * self.rng.normal();
            }
            for x in vm.iter_mut() {
                *x += n.v * self.rng.normal();
            }
        }
        let mut out = vec![0.0; self.tau.len()];
        policy
            .tau(&qm, &vm, &mut out)
            .map_err(|reason| SimError::Controller { t: self.t, reason })?;
        if self.opts.delay {
            self.tau = core::mem::replace(&mut self.pending, out);
        } else {
            self.tau = out;
        }
        Ok(())
    }

    /// One step of dt.
    pub fn step(&mut self, policy: &mut dyn Policy) -> Result<(), SimError> {
        self.control(policy)?;
        let model = self.model;
        let nv = model.nv;
        let dt = self.opts.dt;
        let (q, v) = (&self.q, &self.v);
        forward_kinematics(model, &mut self.data, q);
        let mut gen = DVector::<f64>::zeros(nv);
        self.a.fill(0.0);
        let mut kv = DVector::<f64>::zeros(nv);
        self.info.forces.clear();
        self.info.soles.clear();
        if self.opts.ground {
            for (fi, foot) in self.feet.iter().enumerate() {
                let o_m_f = frame_placement(model, &self.data, foot.frame);
                frame_jacobian_after_fk(
                    model,
                    &self.data,
                    foot.frame,
                    ReferenceFrame::LocalWorldAligned,
                    &mut self.jbuf,
                );
                let mut fs = Vec::with_capacity(foot.corners.len());
                for (ci, c) in foot.corners.iter().enumerate() {
                    let p = o_m_f.act_point(c);
                    point_jacobian(&self.jbuf, nv, &o_m_f.trans, &p, &mut self.jc);
                    let jc = &self.jc;
                    let mut pd = [0.0; 3];
                    for (r, pdr) in pd.iter_mut().enumerate() {
                        *pdr = (0..nv).map(|k| jc[r * nv + k] * v[k]).sum();
                    }
                    let cf: CornerForce = corner_force(&self.opts.contact, &p, &pd, &mut self.corners[fi][ci]);
                    fs.push(cf.f);
                    if cf.f == [0.0; 3] {
                        continue;
                    }
                    for r in 0..3 {
                        let (dr, kr) = (cf.damping[r], cf.stiffness[r]);
                        let row = &jc[r * nv..(r + 1) * nv];
                        for i in 0..nv {
                            gen[i] += row[i] * cf.f[r];
                        }
                        let w = dt * dr + dt * dt * kr;
                        if w == 0.0 {
                            continue;
                        }
                        let jv: f64 = (0..nv).map(|k| row[k] * v[k]).sum();
                        for i in 0..nv {
                            if row[i] == 0.0 {
                                continue;
                            }
                            kv[i] += kr * row[i] * jv;
                            let wi = w * row[i];
                            for j in 0..nv {
                                self.a[(i, j)] += wi * row[j];
                            }
                        }
                    }
                }
                self.info.forces.push(fs);
                self.info.soles.push(o_m_f);
            }
        }
        for p in &self.pushes {
            if self.t + 1e-12 < p.start || self.t >= p.start + p.duration - 1e-12 {
                continue;
            }
            let o_m_f = frame_placement(model, &self.data, p.frame);
            frame_jacobian_after_fk(
                model,
                &self.data,
                p.frame,
                ReferenceFrame::LocalWorldAligned,
                &mut self.jbuf,
            );
            let x = o_m_f.act_point(&p.point);
            point_jacobian(&self.jbuf, nv, &o_m_f.trans, &x, &mut self.jc);
            for r in 0..3 {
                for i in 0..nv {
                    gen[i] += self.jc[r * nv + i] * p.force[r];
                }
            }
        }
        let h = nonlinear_effects(model, &mut self.data, q, v);
        for i in 0..nv {
            gen[i] -= h[i];
        }
        for (i, t) in self.tau.iter().enumerate() {
            let l = self.effort_limit.get(i).copied().unwrap_or(0.0);
            gen[6 + i] += if l > 0.0 { t.clamp(-l, l) } else { *t };
        }
        for &(iq, iv, lo, hi) in &self.position_limits {
            let (x, w) = (self.q[iq], self.v[iv]);
            let (depth, sign) = if x < lo {
                (lo - x, 1.0)
            } else if x > hi {
                (x - hi, -1.0)
            } else {
                continue;
            };
            // Along the stop's normal (sign·θ̇ is the rate into the joint range).
            let f = JOINT_STOP.k * depth + -(JOINT_STOP.d * sign * w);
            if f <= 0.0 {
                continue;
            }
            gen[iv] += sign * f;
            self.a[(iv, iv)] += dt * JOINT_STOP.d + dt * dt * JOINT_STOP.k;
            kv[iv] += JOINT_STOP.k * w;
        }
        let m = crba(model, &mut self.data, q);
        for i in 0..nv {
            for j in 0..nv {
                self.a[(i, j)] += m[i * nv + j];
            }
        }
        let rhs = (gen - kv * dt) * dt;
        let chol = self.a.clone().cholesky().ok_or(SimError::Diverged(self.t))?;
        let dv = chol.solve(&rhs);
        for i in 0..nv {
            self.v[i] += dv[i];
        }
        let step: Vec<f64> = self.v.iter().map(|x| x * dt).collect();
        self.q = integrate(model, &self.q, &step);
        if !self.q.iter().chain(self.v.iter()).all(|x| x.is_finite()) {
            return Err(SimError::Diverged(self.t));
        }
        self.t += dt;
        self.steps += 1;
        Ok(())
    }

    /// Runs until `t_end`, calling `observe` after each step.
    pub fn run_until(
        &mut self,
        t_end: f64,
        policy: &mut dyn Policy,
        mut observe: impl FnMut(&Sim<'m>) -> bool,
    ) -> Result<(), SimError> {
        while self.t < t_end - 0.5 * self.opts.dt {
            self.step(policy)?;
            if !observe(self) {
                break;
            }
        }
        Ok(())
    }

    /// World centre of mass.
    pub fn com(&mut self) -> [f64; 3] {
        center_of_mass(self.model, &mut self.data, &self.q)
    }

    /// Kinetic energy ½vᵀMv plus gravity potential −m·g·c (no contact
    /// energy).
    pub fn energy(&mut self) -> f64 {
        let nv = self.model.nv;
        let m = crba(self.model, &mut self.data, &self.q).to_vec();
        let mut ke = 0.0;
        for i in 0..nv {
            for j in 0..nv {
                ke += 0.5 * self.v[i] * m[i * nv + j] * self.v[j];
            }
        }
        let c = self.com();
        let g = self.model.gravity;
        let mass = self.data.mass;
        ke - mass * (g[0] * c[0] + g[1] * c[1] + g[2] * c[2])
    }

    /// World placement of frame `f` at the current q.
    pub fn frame(&mut self, f: usize) -> Se3<f64> {
        forward_kinematics(self.model, &mut self.data, &self.q);
        frame_placement(self.model, &self.data, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tauforge::model::urdf::{load, LoadOptions};

    fn humanoid() -> Model {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        load(path, &LoadOptions::default()).unwrap()
    }

    /// Worst relative drift of ½vᵀMv over 5 s of free, torque-free,
    /// contact-free flight without gravity, at dt = 0.05 ms (symplectic
    /// Euler: the drift is O(dt), 9.4e-5 at 0.1 ms, too close to the bound). (With gravity
    /// the base's free fall adds symplectic Euler's O(dt) drift of a
    /// constant force, ½g·dt·t in height, which says nothing about the
    /// multibody dynamics: in free fall they are gravity-free.)
    fn free_flight_drift(model: &mut Model) -> f64 {
        model.gravity = [0.0; 3];
        let q = model.neutral();
        let v: Vec<f64> = (0..model.nv).map(|i| 0.3 * ((i as f64) * 1.3).sin()).collect();
        let opts = SimOptions {
            dt: 5e-5,
            control_dt: 5e-5,
            ground: false,
            limits: false,
            ..Default::default()
        };
        let mut sim = Sim::new(model, q, v, vec![], opts).unwrap();
        let e0 = sim.energy();
        let mut worst = 0.0f64;
        let mut k = 0;
        while sim.t < 5.0 - 1e-9 {
            sim.step(&mut Passive).unwrap();
            k += 1;
            if k % 100 == 0 {
                worst = worst.max((sim.energy() - e0).abs() / e0.abs());
            }
        }
        worst
    }

    #[test]
    fn integrator_energy_drift_free_floating_no_gravity() {
        let mut m = humanoid();
        let d = free_flight_drift(&mut m);
        println!("relative energy drift over 5 s: {d:e}");
        assert!(d < 1e-4, "relative energy drift {d:e}");
    }

    /// Commands far above a 5 N·m knee limit, pushing it toward its upper
    /// stop: with the limits on, the applied torque is clamped and the stop
    /// holds the knee within 0.05 rad of the limit (measured 0.025 at the
    /// impact; 1e4 N·m unclamped would
    /// sink 1 rad into the stop); off, 5 N·m runs it past.
    #[test]
    fn integrator_joint_limits_stop_and_effort_clamp() {
        struct Push(usize, f64);
        impl Policy for Push {
            fn tau(&mut self, _q: &[f64], _v: &[f64], tau: &mut [f64]) -> Result<(), String> {
                tau.iter_mut().for_each(|t| *t = 0.0);
                tau[self.0] = self.1;
                Ok(())
            }
        }
        let mut m = humanoid();
        m.gravity = [0.0; 3];
        // A 5 N·m knee, so the free-floating leg stays slow.
        let k = m.bodies.iter().position(|b| b.joint_name == "l_knee_pitch").unwrap();
        m.bodies[k].limits.effort = Some(5.0);
        let knee = &m.bodies[k];
        let (iq, iv, hi) = (knee.idx_q, knee.idx_v, knee.limits.upper.unwrap());
        let run = |limits: bool, cmd: f64| {
            let opts = SimOptions {
                ground: false,
                limits,
                ..Default::default()
            };
            let mut sim = Sim::new(&m, m.neutral(), vec![0.0; m.nv], vec![], opts).unwrap();
            let mut worst = f64::NEG_INFINITY;
            while sim.t < 2.0 {
                sim.step(&mut Push(iv - 6, cmd)).unwrap();
                worst = worst.max(sim.q[iq]);
            }
            worst
        };
        // Off: the 5 N·m the clamp lets through, with no stop.
        let (on, off) = (run(true, 1e4), run(false, 5.0));
        println!("knee peak: {on:.4} rad with limits (upper {hi}), {off:.1} rad without");
        assert!(on <= hi + 0.05, "{on} vs {hi}");
        assert!(on > hi - 0.05, "the knee should reach its stop: {on}");
        assert!(off > hi + 1.0, "{off}");
    }

    #[test]
    fn integrator_rejects_bad_steps() {
        let m = humanoid();
        let bad = SimOptions {
            dt: 2e-3,
            ..Default::default()
        };
        assert!(Sim::new(&m, m.neutral(), vec![0.0; m.nv], vec![], bad).is_err());
        let bad = SimOptions {
            dt: 3e-4,
            control_dt: 1e-3,
            ..Default::default()
        };
        assert!(Sim::new(&m, m.neutral(), vec![0.0; m.nv], vec![], bad).is_err());
    }

    /// Outputs its tick count and records what it was shown.
    struct Counter(f64, Vec<Vec<f64>>);
    impl Policy for Counter {
        fn tau(&mut self, q: &[f64], _v: &[f64], tau: &mut [f64]) -> Result<(), String> {
            self.0 += 1.0;
            self.1.push(q.to_vec());
            tau.iter_mut().for_each(|t| *t = self.0);
            Ok(())
        }
    }

    #[test]
    fn integrator_zero_order_hold_delay_and_seeded_noise() {
        let m = humanoid();
        let run = |delay: bool, noise: Option<Noise>| {
            let opts = SimOptions {
                dt: 2.5e-4,
                control_dt: 1e-3,
                delay,
                noise,
                ground: false,
                ..Default::default()
            };
            let mut sim = Sim::new(&m, m.neutral(), vec![0.0; m.nv], vec![], opts).unwrap();
            let mut c = Counter(0.0, vec![]);
            let mut applied = vec![];
            for _ in 0..12 {
                sim.step(&mut c).unwrap();
                applied.push(sim.tau[0]);
            }
            (applied, c.1)
        };
        // 4 steps per tick, held; with the delay, one tick late.
        let (a, _) = run(false, None);
        assert_eq!(a, vec![1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0, 3.0]);
        let (a, _) = run(true, None);
        assert_eq!(a, vec![0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0]);
        // Noise: on the joints only, reproducible by seed, different across seeds.
        let n = |seed| Some(Noise { q: 1e-3, v: 1e-2, seed });
        let (_, s1) = run(false, n(7));
        let (_, s2) = run(false, n(7));
        let (_, s3) = run(false, n(8));
        assert_eq!(s1, s2);
        assert_ne!(s1, s3);
        let q0 = m.neutral();
        assert_eq!(&s1[0][..7], &q0[..7]);
        let dev = s1[0][7..]
            .iter()
            .zip(&q0[7..])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f64, f64::max);
        assert!(dev > 1e-5 && dev < 1e-2, "{dev}");
    }
}
