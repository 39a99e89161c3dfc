//! The gain schedule: one whole-body LQR design ([`super::design`]) per
//! nominal pose of the config, run in parallel across poses (rayon), sorted
//! into the table the emitted crate carries (by contact set, then by the
//! scheduling variable). The lecture's "combine multiple controllers" and
//! Mason 2014's switching of contact configurations: entries carry their
//! contact set, and the runtime ([`tauforge_runtime::control`]) interpolates
//! only between entries of the same set.

use super::cop::SoleGeometry;
use super::design::{design_lqr, WholeBodyLqr};
use super::linearize::LinearizeError;
use super::nominal::{nominal_pose_flat, FlatPose, NominalOptions};
use super::resolved::{ResolvedContact, ResolvedController};
use crate::engine::contact::Contact;
use crate::model::{JointKind, Model};
use nalgebra::DMatrix;
use rayon::prelude::*;
use std::time::Instant;

/// One entry of the gain table.
#[derive(Clone, Debug)]
pub struct ScheduleEntry {
    /// Pose name.
    pub pose: String,
    /// Index of its contact set.
    pub set: usize,
    /// Scheduling value.
    pub schedule: f64,
    /// The nominal configuration `q₀` (dim NQ).
    pub q0: Vec<f64>,
    /// The feed-forward `τ₀` (dim NU = NV − 6).
    pub tau0: Vec<f64>,
    /// The full-coordinate gain (NU × 2NV) on `x = [q ⊖ q₀; v]`.
    pub k: DMatrix<f64>,
    /// The nominal pose: IK corrections of the joints given in the config
    /// (if any contact was off the ground) and the final flatness.
    pub nominal: FlatPose,
    /// The design and its diagnostics.
    pub design: WholeBodyLqr,
    /// Wall-clock time of this design (s); reports only, never emitted.
    pub seconds: f64,
}

/// The designed table.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct GainSchedule {
    /// Contact-set names, by index.
    pub sets: Vec<String>,
    /// Contacts of each set (engine contacts).
    pub set_contacts: Vec<Vec<Contact>>,
    /// Entries sorted by `(set, schedule)`.
    pub entries: Vec<ScheduleEntry>,
    /// Effort limit per actuated coordinate (NU); `0` means unlimited.
    pub effort_limit: Vec<f64>,
    /// Warnings for the user (e.g. joints without an effort limit).
    pub warnings: Vec<String>,
    /// Wall-clock time of the whole schedule (s).
    pub seconds: f64,
}

/// Why a schedule could not be designed.
#[derive(Clone, Debug, thiserror::Error)]
#[error("poses[{index}] \"{pose}\": {reason}")]
#[non_exhaustive]
pub struct ScheduleError {
    /// Config index of the pose.
    pub index: usize,
    /// Its name.
    pub pose: String,
    /// Why.
    pub reason: String,
}

/// Effort limits per actuated coordinate (`v` order after the base; `0`:
/// unlimited) and [`effort_warnings`].
pub fn effort_limits(model: &Model) -> (Vec<f64>, Vec<String>) {
    let nu = model.nv.saturating_sub(6);
    let mut lim = vec![0.0; nu];
    for b in &model.bodies {
        if b.kind == JointKind::FreeFlyer || b.mimic.is_some() || b.idx_v < 6 {
            continue;
        }
        if let (Some(e), Some(slot)) = (b.limits.effort, lim.get_mut(b.idx_v - 6)) {
            if e > 0.0 && e.is_finite() {
                *slot = e;
            }
        }
    }
    (lim, effort_warnings(model))
}

/// One warning per joint whose effort limit is missing or ≤ 0: such a
/// joint's torque is not saturated (the limit means "unlimited").
pub fn effort_warnings(model: &Model) -> Vec<String> {
    model
        .bodies
        .iter()
        .filter(|b| b.kind != JointKind::FreeFlyer && b.mimic.is_none())
        .filter_map(|b| match b.limits.effort {
            Some(e) if e > 0.0 && e.is_finite() => None,
            Some(e) => Some(format!(
                "joint \"{}\": effort limit {e} ≤ 0: unlimited, its torque is not saturated",
                b.joint_name
            )),
            None => Some(format!(
                "joint \"{}\": no effort limit: unlimited, its torque is not saturated",
                b.joint_name
            )),
        })
        .collect()
}

fn design_one(model: &Model, rc: &ResolvedController, index: usize) -> Result<ScheduleEntry, ScheduleError> {
    let t = Instant::now();
    let p = &rc.poses[index];
    let fail = |reason: String| ScheduleError {
        index,
        pose: p.name.clone(),
        reason,
    };
    let lin = |e: LinearizeError| fail(e.to_string());
    let contacts: Vec<Contact> = rc.sets[p.set].1.iter().map(|&c| rc.contacts[c].contact).collect();
    if contacts.is_empty() {
        return Err(fail("empty contact set".into()));
    }
    // Every contact on the ground; the other legs corrected by IK if needed.
    let nominal =
        nominal_pose_flat(model, &p.joints, &contacts, &NominalOptions::default()).map_err(|e| fail(e.to_string()))?;
    // Sole geometry for the CoP report, if every flat contact of the set has corners.
    let flat: Vec<&ResolvedContact> = rc.sets[p.set]
        .1
        .iter()
        .map(|&c| &rc.contacts[c])
        .filter(|c| matches!(c.contact, Contact::Flat6D { .. }))
        .collect();
    let mut options = rc.options.clone();
    if flat.iter().all(|c| !c.corners.is_empty()) {
        options.soles = flat
            .iter()
            .map(|c| SoleGeometry {
                corners: c.corners.clone(),
            })
            .collect();
    }
    let design = design_lqr(model, &nominal.q, &contacts, &options).map_err(lin)?;
    Ok(ScheduleEntry {
        pose: p.name.clone(),
        set: p.set,
        schedule: p.schedule,
        q0: nominal.q.clone(),
        tau0: design.feedforward.tau.iter().copied().collect(),
        k: design.k.clone(),
        nominal: nominal.clone(),
        design,
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// Designs every pose of `rc` (in parallel) and sorts the table.
pub fn design_schedule(model: &Model, rc: &ResolvedController) -> Result<GainSchedule, ScheduleError> {
    let t = Instant::now();
    let results: Vec<Result<ScheduleEntry, ScheduleError>> = (0..rc.poses.len())
        .into_par_iter()
        .map(|i| design_one(model, rc, i))
        .collect();
    let mut entries = Vec::with_capacity(results.len());
    for r in results {
        entries.push(r?);
    }
    // Stable: equal keys cannot occur (spec::resolve rejects them).
    entries.sort_by(|a, b| a.set.cmp(&b.set).then(a.schedule.total_cmp(&b.schedule)));
    let (effort_limit, warnings) = effort_limits(model);
    Ok(GainSchedule {
        sets: rc.sets.iter().map(|(n, _)| n.clone()).collect(),
        set_contacts: rc
            .sets
            .iter()
            .map(|(_, c)| c.iter().map(|&k| rc.contacts[k].contact).collect())
            .collect(),
        entries,
        effort_limit,
        warnings,
        seconds: t.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::config::tables::{resolve, ContactKind, ContactSetSpec, ContactSpec, ControllerSpec, PoseSpec};
    use crate::model::urdf::{load, LoadOptions};

    /// humanoid38's two soles as flat contacts without corners.
    pub(crate) fn flat_soles() -> Vec<ContactSpec> {
        ["l_sole", "r_sole"]
            .iter()
            .map(|n| ContactSpec {
                name: n.to_string(),
                frame: None,
                kind: ContactKind::Flat,
                corners: vec![],
            })
            .collect()
    }

    /// humanoid38 standing on both soles: the model, the one-pose
    /// controller (pose `stand`, set `double`, default weights) and its
    /// designed schedule, the fixture of the law and report tests.
    pub(crate) fn humanoid38_standing() -> (Model, ResolvedController, GainSchedule) {
        let (m, _, _) = crate::control::linearize::tests::humanoid();
        let sets = vec![ContactSetSpec {
            name: "double".into(),
            contacts: vec!["l_sole".into(), "r_sole".into()],
        }];
        let poses = vec![PoseSpec {
            name: "stand".into(),
            set: "double".into(),
            schedule: 0.0,
            joints: Default::default(),
        }];
        let rc = resolve(&m, &ControllerSpec::default(), &flat_soles(), &sets, &poses).unwrap();
        let s = design_schedule(&m, &rc).unwrap();
        (m, rc, s)
    }

    #[test]
    fn schedule_effort_limit_zero_or_missing_is_unlimited_with_a_warning() {
        let urdf = r#"<robot name="arm"><link name="base"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<link name="a"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<link name="b"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<link name="c"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="j0" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="0" velocity="1"/></joint>
<joint name="j1" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0 0 -1"/><axis xyz="1 0 0"/></joint>
<joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0 0 -1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="5" velocity="1"/></joint></robot>"#;
        let path = std::env::temp_dir().join(format!("tauforge-effort-{}.urdf", std::process::id()));
        std::fs::write(&path, urdf).unwrap();
        let m = load(&path, &LoadOptions::default()).unwrap();
        let w = effort_warnings(&m);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            w[0].contains("\"j0\"")
                && w[0].contains("≤ 0")
                && w[1].contains("\"j1\"")
                && w[1].contains("no effort limit"),
            "{w:?}"
        );
        let (lim, _) = effort_limits(&m);
        assert_eq!(lim, vec![0.0, 0.0, 5.0]);
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn schedule_humanoid38_two_sets_sorted() {
        let (m, _, _) = crate::control::linearize::tests::humanoid();
        let contacts = flat_soles();
        let sets = vec![
            ContactSetSpec {
                name: "double".into(),
                contacts: vec!["l_sole".into(), "r_sole".into()],
            },
            ContactSetSpec {
                name: "left".into(),
                contacts: vec!["l_sole".into()],
            },
        ];
        let pose = |name: &str, set: &str, s: f64| PoseSpec {
            name: name.into(),
            set: set.into(),
            schedule: s,
            joints: Default::default(),
        };
        let poses = vec![
            pose("b", "double", 1.0),
            pose("l", "left", 0.0),
            pose("a", "double", -1.0),
        ];
        let rc = resolve(&m, &ControllerSpec::default(), &contacts, &sets, &poses).unwrap();
        let s = design_schedule(&m, &rc).unwrap();
        let order: Vec<&str> = s.entries.iter().map(|e| e.pose.as_str()).collect();
        assert_eq!(order, ["a", "b", "l"]);
        let nu = m.nv - 6;
        for e in &s.entries {
            assert_eq!(e.k.shape(), (nu, 2 * m.nv));
            assert_eq!(e.tau0.len(), nu);
            assert!(e.design.riccati_residual <= 1e-9);
            assert!(e.design.sampled_spectral_radius.unwrap() < 1.0);
        }
        // Same pose, same set: the same design, whatever the thread.
        assert_eq!(s.entries[0].k, s.entries[1].k);
        assert_eq!(s.effort_limit.len(), nu);
        assert!(
            s.effort_limit.iter().all(|&l| l > 0.0),
            "humanoid38 has effort limits everywhere"
        );
    }
}
