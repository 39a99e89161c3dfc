//! MuJoCo 3.17.0 (through mujoco-rs 7.0.0) running the MJCF of
//! [`crate::mjcf`], driven by a controller [`Policy`] at the control
//! period with a zero-order hold:
//!
//! every `control_dt` the engine-convention state (q, v) is read from
//! MuJoCo's (qpos, qvel) ([`crate::mjcf::state`]), the policy's torque is
//! written to `ctrl` (one motor per joint, gear 1, clamped by MuJoCo to the
//! effort limits) and held for `control_dt / timestep` MuJoCo steps
//! (`mj_step`, the MJCF's integrator and contact model). As in the
//! in-house simulator, [`Sensing`] optionally adds seeded Gaussian noise to
//! the measured joint positions and velocities and applies each tick's
//! torque one tick late. Pushes are
//! `xfrc_applied` on the pushed link's body: the world force at its CoM
//! plus the moment (p − c) × f of the force applied at the point p.

use crate::integrator::{Noise, Policy, Push, Rng};
use crate::mjcf::state::{q_from_qpos, qpos_from_q, qvel_from_v, v_from_qvel};
use crate::mjcf::{self, MjcfContact, MjcfOptions};
use mujoco_rs::prelude::{MjData, MjModel, MjtObjBase};
use std::sync::Arc;
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::spatial::Se3;
use tauforge::engine::Data;
use tauforge::model::{JointKind, Model};

/// What the controller sees: as [`crate::integrator::SimOptions`]'s
/// `delay` and `noise`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sensing {
    /// Apply each tick's torque one tick late.
    pub delay: bool,
    /// Seeded Gaussian noise on the joint positions (q[7..]) and on all of
    /// v (engine convention).
    pub noise: Option<Noise>,
}

/// A MuJoCo simulation of an engine model.
pub struct MjSim<'m> {
    /// The engine model the MJCF was written from.
    pub model: &'m Model,
    /// The MJCF text.
    pub xml: String,
    data: MjData<Arc<MjModel>>,
    /// Simulated time (s).
    pub t: f64,
    /// Controller period (s).
    pub control_dt: f64,
    /// MuJoCo steps per control tick.
    pub substeps: usize,
    /// The torque held (NU).
    pub tau: Vec<f64>,
    /// Pushes (world force at a point of a frame over a time window).
    pub pushes: Vec<Push>,
    /// Per push: the MuJoCo body id of its frame's body.
    push_bodies: Vec<usize>,
    engine: Data<f64>,
    /// Noise and delay of the measurement and the torque.
    pub sensing: Sensing,
    pending: Vec<f64>,
    rng: Rng,
}

impl Clone for MjSim<'_> {
    fn clone(&self) -> Self {
        MjSim {
            model: self.model,
            xml: self.xml.clone(),
            data: self.data.clone(),
            t: self.t,
            control_dt: self.control_dt,
            substeps: self.substeps,
            tau: self.tau.clone(),
            pushes: self.pushes.clone(),
            push_bodies: self.push_bodies.clone(),
            engine: self.engine.clone(),
            sensing: self.sensing,
            pending: self.pending.clone(),
            rng: self.rng.clone(),
        }
    }
}

impl std::fmt::Debug for MjSim<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MjSim")
            .field("model", &self.model.name)
            .field("t", &self.t)
            .field("substeps", &self.substeps)
            .finish()
    }
}

impl<'m> MjSim<'m> {
    /// MuJoCo on the MJCF of `model` with `contacts` and options `o`, at
    /// (q, v) (engine convention), controller period `control_dt` (a
    /// multiple of `o.timestep`).
    pub fn new(
        model: &'m Model,
        contacts: &[MjcfContact],
        o: &MjcfOptions,
        control_dt: f64,
        q: &[f64],
        v: &[f64],
    ) -> Result<Self, String> {
        let xml = mjcf::write(model, contacts, o)?;
        let mj =
            MjModel::from_xml_string(&xml).map_err(|e| format!("MuJoCo rejected the MJCF of {}: {e}", model.name))?;
        // The MJCF keeps the engine's joint order; check it against
        // MuJoCo's own addresses so that a reordering is an error, not a
        // silent permutation of the state.
        for b in &model.bodies {
            let id = mj
                .name_to_id(MjtObjBase::mjOBJ_JOINT, &b.joint_name)
                .ok_or_else(|| format!("MuJoCo model: no joint \"{}\"", b.joint_name))?;
            let (qa, va) = (mj.jnt_qposadr()[id] as usize, mj.jnt_dofadr()[id] as usize);
            if qa != b.idx_q || va != b.idx_v {
                return Err(format!(
                    "MuJoCo model: joint \"{}\" at qpos {qa}, qvel {va}; the engine has it at q {}, v {}",
                    b.joint_name, b.idx_q, b.idx_v
                ));
            }
        }
        let nv = mj.ffi().nv as usize;
        if nv != model.nv
            || mj.ffi().nu as usize + 6 * usize::from(model.bodies.iter().any(|b| b.kind == JointKind::FreeFlyer)) != nv
        {
            return Err(format!(
                "MuJoCo model: nv {nv}, nu {}; the engine has nv {}",
                mj.ffi().nu,
                model.nv
            ));
        }
        let ratio = control_dt / o.timestep;
        let substeps = ratio.round() as usize;
        if substeps == 0 || (ratio - substeps as f64).abs() > 1e-9 {
            return Err(format!(
                "control period {control_dt} s is not a multiple of the MuJoCo step {} s",
                o.timestep
            ));
        }
        let data = MjData::new(Arc::new(mj));
        let nu = model.nv - 6 * usize::from(model.bodies.iter().any(|b| b.kind == JointKind::FreeFlyer));
        let mut s = MjSim {
            model,
            xml,
            data,
            t: 0.0,
            control_dt,
            substeps,
            tau: vec![0.0; nu],
            pushes: Vec::new(),
            push_bodies: Vec::new(),
            engine: Data::new(model),
            sensing: Sensing::default(),
            pending: vec![0.0; nu],
            rng: Rng::seeded(0),
        };
        s.set_state(q, v);
        Ok(s)
    }

    /// Sets the noise and delay (the noise generator restarts at its seed).
    pub fn set_sensing(&mut self, sensing: Sensing) {
        self.sensing = sensing;
        self.rng = Rng::seeded(sensing.noise.map_or(0, |n| n.seed));
    }

    /// Sets the state (engine convention) and runs `mj_forward`.
    pub fn set_state(&mut self, q: &[f64], v: &[f64]) {
        let qpos = qpos_from_q(self.model, q);
        let qvel = qvel_from_v(self.model, q, v);
        self.data.qpos_mut().copy_from_slice(&qpos);
        self.data.qvel_mut().copy_from_slice(&qvel);
        self.data.forward();
    }

    /// The state (engine convention): (q, v).
    pub fn state(&self) -> (Vec<f64>, Vec<f64>) {
        let q = q_from_qpos(self.model, self.data.qpos());
        let v = v_from_qvel(self.model, &q, self.data.qvel());
        (q, v)
    }

    /// MuJoCo's dense mass matrix (`mj_fullM`, row-major NV×NV) and bias
    /// forces (`qfrc_bias`) at the current state, in MuJoCo's coordinates
    /// (after `mj_forward`).
    pub fn mass_matrix_and_bias(&mut self) -> (Vec<f64>, Vec<f64>) {
        self.data.forward();
        let nv = self.model.nv;
        let mut m = vec![0.0; nv * nv];
        // The buffer is nv² long: `full_m` cannot fail.
        let _ = self.data.full_m(&mut m);
        (m, self.data.qfrc_bias().to_vec())
    }

    /// Adds a push.
    pub fn push(&mut self, p: Push) -> Result<(), String> {
        let f = self
            .model
            .frames
            .get(p.frame)
            .ok_or_else(|| format!("push: no frame {}", p.frame))?;
        let body = f
            .body
            .ok_or_else(|| format!("push: frame \"{}\" is on the world", f.name))?;
        let name = &self.model.bodies[body].link_name;
        let id = self
            .data
            .model()
            .name_to_id(MjtObjBase::mjOBJ_BODY, name)
            .ok_or_else(|| format!("MuJoCo model: no body \"{name}\""))?;
        self.pushes.push(p);
        self.push_bodies.push(id);
        Ok(())
    }

    /// The world placement of engine frame `f` at the current state.
    pub fn frame(&mut self, f: usize) -> Se3<f64> {
        let (q, _) = self.state();
        forward_kinematics(self.model, &mut self.engine, &q);
        frame_placement(self.model, &self.engine, f)
    }

    /// The engine's centre of mass at the current state.
    pub fn com(&mut self) -> [f64; 3] {
        let (q, _) = self.state();
        tauforge::engine::com::center_of_mass(self.model, &mut self.engine, &q)
    }

    fn apply_pushes(&mut self) {
        let t = self.t;
        let nb = self.data.xfrc_applied().len();
        let mut xfrc = vec![[0.0f64; 6]; nb];
        for (p, &id) in self.pushes.iter().zip(&self.push_bodies) {
            if !(t >= p.start && t < p.start + p.duration) {
                continue;
            }
            // World point of the push from MuJoCo's body pose (x_world =
            // xpos + xmat·(placement·point)), moment about the body CoM.
            let fr = &self.model.frames[p.frame];
            let r = &fr.placement.rot;
            let pl = [
                r[0][0] * p.point[0] + r[0][1] * p.point[1] + r[0][2] * p.point[2] + fr.placement.trans[0],
                r[1][0] * p.point[0] + r[1][1] * p.point[1] + r[1][2] * p.point[2] + fr.placement.trans[1],
                r[2][0] * p.point[0] + r[2][1] * p.point[1] + r[2][2] * p.point[2] + fr.placement.trans[2],
            ];
            let xm = self.data.xmat()[id];
            let xp = self.data.xpos()[id];
            let c = self.data.xipos()[id];
            let pw = [
                xp[0] + xm[0] * pl[0] + xm[1] * pl[1] + xm[2] * pl[2],
                xp[1] + xm[3] * pl[0] + xm[4] * pl[1] + xm[5] * pl[2],
                xp[2] + xm[6] * pl[0] + xm[7] * pl[1] + xm[8] * pl[2],
            ];
            let d = [pw[0] - c[0], pw[1] - c[1], pw[2] - c[2]];
            let f = p.force;
            let w = &mut xfrc[id];
            w[0] += f[0];
            w[1] += f[1];
            w[2] += f[2];
            w[3] += d[1] * f[2] - d[2] * f[1];
            w[4] += d[2] * f[0] - d[0] * f[2];
            w[5] += d[0] * f[1] - d[1] * f[0];
        }
        self.data.xfrc_applied_mut().copy_from_slice(&xfrc);
    }

    /// One control tick: the policy on the measured state (with
    /// [`Sensing`]'s noise), its torque (or, with the delay, the previous
    /// tick's) held for [`MjSim::substeps`] MuJoCo steps.
    pub fn tick(&mut self, policy: &mut dyn Policy) -> Result<(), String> {
        let (mut q, mut v) = self.state();
        if let Some(n) = self.sensing.noise {
            for x in q.iter_mut().skip(7) {
                *x += n.q * self.rng.normal();
            }
            for x in v.iter_mut() {
                *x += n.v * self.rng.normal();
            }
        }
        let mut out = vec![0.0; self.tau.len()];
        policy.tau(&q, &v, &mut out)?;
        if !out.iter().all(|x| x.is_finite()) {
            return Err(format!("t = {:.4} s: non-finite torque", self.t));
        }
        self.tau = if self.sensing.delay {
            core::mem::replace(&mut self.pending, out)
        } else {
            out
        };
        self.data.ctrl_mut().copy_from_slice(&self.tau);
        for _ in 0..self.substeps {
            self.apply_pushes();
            self.data.step();
            self.t += self.control_dt / self.substeps as f64;
        }
        let qpos = self.data.qpos();
        if !qpos.iter().chain(self.data.qvel()).all(|x| x.is_finite()) {
            return Err(format!("t = {:.4} s: MuJoCo state is not finite", self.t));
        }
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::mjcf::{contacts_of, state, urdf_joint_dynamics};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use tauforge::config::Config;
    use tauforge::engine::crba::crba;
    use tauforge::engine::rnea::nonlinear_effects;

    /// The example config `name` (examples/NAME.toml), its model, its
    /// contacts and MJCF options (URDF joint dynamics included); `None`
    /// when it names example-robot-data and that is not installed
    /// (outside CI only: with CI set, a missing robot is a failure).
    pub(crate) fn example(name: &str) -> Option<(Config, Model, Vec<MjcfContact>, MjcfOptions)> {
        let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).expect("example config");
        if text.contains("${EXAMPLE_ROBOT_DATA}") && std::env::var_os("EXAMPLE_ROBOT_DATA").is_none() {
            assert!(
                std::env::var_os("CI").is_none(),
                "EXAMPLE_ROBOT_DATA is not set (tests/run.sh sets it)"
            );
            eprintln!("!!!!!!!! EXAMPLE_ROBOT_DATA not set — {name} MuJoCo test NOT RUN !!!!!!!!");
            return None;
        }
        let cfg = Config::from_toml_file(std::path::Path::new(&path)).expect("config");
        let model = cfg.load_model().expect("model");
        let contacts = contacts_of(&cfg, &model).expect("contacts");
        let o = MjcfOptions {
            dynamics: urdf_joint_dynamics(&cfg.urdf).expect("URDF dynamics"),
            ..MjcfOptions::default()
        };
        Some((cfg, model, contacts, o))
    }

    /// A random state: base anywhere in [−1, 1]³ with a random unit
    /// quaternion, joints uniform within their limits (±π without), v
    /// uniform in [−2, 2].
    fn random_state(model: &Model, rng: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>) {
        let mut q = model.neutral();
        for b in &model.bodies {
            match b.kind {
                JointKind::FreeFlyer => {
                    for i in 0..3 {
                        q[b.idx_q + i] = rng.gen_range(-1.0..1.0);
                    }
                    let x: [f64; 4] = std::array::from_fn(|_| rng.gen_range(-1.0..1.0));
                    let n = x.iter().map(|a| a * a).sum::<f64>().sqrt();
                    for i in 0..4 {
                        q[b.idx_q + 3 + i] = x[i] / n;
                    }
                }
                _ => {
                    let (lo, hi) = match (b.limits.lower, b.limits.upper) {
                        (Some(l), Some(h)) if l < h => (l, h),
                        _ => (-std::f64::consts::PI, std::f64::consts::PI),
                    };
                    q[b.idx_q] = rng.gen_range(lo..hi);
                }
            }
        }
        let v = (0..model.nv).map(|_| rng.gen_range(-2.0..2.0)).collect();
        (q, v)
    }

    fn rel(a: &[f64], b: &[f64]) -> f64 {
        let d = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        d / a.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    }

    /// The largest relative differences (M, h) between MuJoCo on the MJCF
    /// of `model` and the engine (CRBA, RNEA(q, v, 0)) over `n` random
    /// states, after the floating-base map of [`state`].
    fn model_error(model: &Model, contacts: &[MjcfContact], o: &MjcfOptions, n: usize) -> (f64, f64) {
        let mut rng = ChaCha8Rng::seed_from_u64(19);
        let mut data = Data::<f64>::new(model);
        let (mut em, mut eh) = (0.0f64, 0.0f64);
        let q0 = model.neutral();
        let mut sim =
            MjSim::new(model, contacts, o, o.timestep, &q0, &vec![0.0; model.nv]).expect("MuJoCo loads the MJCF");
        for _ in 0..n {
            let (q, v) = random_state(model, &mut rng);
            sim.set_state(&q, &v);
            let (m_mj, h_mj) = sim.mass_matrix_and_bias();
            let m = state::mass_matrix_from_mj(model, &q, &m_mj);
            let h = state::bias_from_mj(model, &q, &v, &m_mj, &h_mj);
            em = em.max(rel(crba(model, &mut data, &q), &m));
            eh = eh.max(rel(nonlinear_effects(model, &mut data, &q, &v), &h));
        }
        (em, eh)
    }

    /// MuJoCo's mass matrix (mj_fullM) and bias forces (qfrc_bias) on the
    /// exported MJCF equal the engine's CRBA and RNEA(q, v, 0) to 1e-10
    /// (relative to the largest entry) at 20 random states, on humanoid38
    /// and talos_reduced. A 0.1 % heavier torso in the engine model is
    /// caught (> 1e-5), so the comparison can fail.
    #[test]
    fn mujoco_mass_matrix_and_bias_match_the_engine() {
        for name in ["humanoid38", "talos_reduced"] {
            let Some((_, model, contacts, o)) = example(name) else {
                continue;
            };
            let (em, eh) = model_error(&model, &contacts, &o, 20);
            println!("{name}: MuJoCo vs engine, max relative error M {em:.2e}, h {eh:.2e}");
            assert!(em < 1e-10 && eh < 1e-10, "{name}: M {em:.2e}, h {eh:.2e}");
            // Negative control: MuJoCo on a model whose base is 0.1 %
            // heavier than the engine's.
            let mut heavier = model.clone();
            let b = &mut heavier.bodies[0].inertia;
            b.mass *= 1.001;
            b.h = b.h.map(|x| x * 1.001);
            b.inertia_o = b.inertia_o.map(|r| r.map(|x| x * 1.001));
            let xml_model = MjSim::new(
                &heavier,
                &contacts,
                &o,
                o.timestep,
                &heavier.neutral(),
                &vec![0.0; model.nv],
            )
            .expect("MuJoCo loads the MJCF");
            let mut rng = ChaCha8Rng::seed_from_u64(19);
            let (q, v) = random_state(&model, &mut rng);
            let mut sim = xml_model;
            sim.set_state(&q, &v);
            let (m_mj, h_mj) = sim.mass_matrix_and_bias();
            let mut data = Data::<f64>::new(&model);
            let m = state::mass_matrix_from_mj(&model, &q, &m_mj);
            let h = state::bias_from_mj(&model, &q, &v, &m_mj, &h_mj);
            let (dm, dh) = (
                rel(crba(&model, &mut data, &q), &m),
                rel(nonlinear_effects(&model, &mut data, &q, &v), &h),
            );
            println!("{name}: with a 0.1 % heavier base, M {dm:.2e}, h {dh:.2e}");
            assert!(
                dm > 1e-5 && dh > 1e-5,
                "{name}: the check missed a mass error: M {dm:.2e}, h {dh:.2e}"
            );
        }
    }
}
