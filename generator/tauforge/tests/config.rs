//! The `Config` builder against the TOML schema: `examples/humanoid38.toml`
//! rebuilt with the setters (from outside the crate, as a `build.rs` would,
//! so the `#[non_exhaustive]` structs are built through their constructors)
//! is the same `Config` as the file parsed, table by table.

use std::path::{Path, PathBuf};
use tauforge::config::tables::{ContactSpec, ControllerKind, ControllerSpec, DesignKind, PoseSpec, ReducedSpec};
use tauforge::{Config, ScalarType};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// The `frames` of humanoid38.toml.
const FRAMES: [&str; 11] = [
    "l_sole",
    "r_sole",
    "l_sole_fl",
    "l_sole_fr",
    "l_sole_rl",
    "l_sole_rr",
    "r_sole_fl",
    "r_sole_fr",
    "r_sole_rl",
    "r_sole_rr",
    "imu",
];

/// `examples/humanoid38.toml`, key by key.
fn humanoid38_by_builder() -> Config {
    // Each sole's support polygon, in order around the sole.
    let (x, y) = (0.123485941, 0.04675);
    let corners = [[x, y, 0.0], [-x, y, 0.0], [-x, -y, 0.0], [x, -y, 0.0]];
    // Hip −a, knee 2a, ankle −a on both legs.
    let squat = |a: f64| {
        ["l", "r"].into_iter().flat_map(move |side| {
            [("hip_pitch", -a), ("knee_pitch", 2.0 * a), ("ankle_pitch", -a)]
                .map(|(joint, angle)| (format!("{side}_{joint}"), angle))
        })
    };
    let mut config = Config::new(examples().join("robots/humanoid38.urdf"));
    config
        .source(examples().join("humanoid38.toml"))
        .fixed_base(false)
        .couple_mimic(false)
        .scalar(ScalarType::F64)
        .frames(FRAMES)
        .controller(
            ControllerSpec::default()
                .kind(ControllerKind::Lqr)
                .design(DesignKind::Continuous)
                .dt(0.001)
                .q_pos(200.0)
                .q_vel(0.01)
                .r(1.0)
                .q_slide(5e4)
                .r_joints([("l_ankle_roll", 30.0), ("r_ankle_roll", 30.0)]),
        )
        .contact(ContactSpec::flat("l_sole").corners(corners))
        .contact(ContactSpec::flat("r_sole").corners(corners))
        .contact_set("double", ["l_sole", "r_sole"])
        .pose(PoseSpec::new("stand", "double").schedule(0.0))
        .pose(PoseSpec::new("squat_0.3", "double").schedule(0.3).joints(squat(0.15)))
        .pose(PoseSpec::new("squat_0.6", "double").schedule(0.6).joints(squat(0.3)))
        .reduced(ReducedSpec::new("k2", "stand", 2))
        .reduced(ReducedSpec::new("k5", "stand", 5));
    config
}

#[test]
fn builder_makes_humanoid38_toml() {
    let file = Config::from_toml_file(&examples().join("humanoid38.toml")).expect("humanoid38.toml parses");
    let built = humanoid38_by_builder();
    // Table by table first, so that a difference is named.
    assert_eq!(built.urdf, file.urdf);
    assert_eq!(
        (built.fixed_base, built.couple_mimic, built.scalar, built.lenient),
        (file.fixed_base, file.couple_mimic, file.scalar, file.lenient)
    );
    assert_eq!(built.frames, file.frames);
    assert_eq!(built.name, file.name);
    assert_eq!(built.controller, file.controller);
    assert_eq!(built.contacts, file.contacts);
    assert_eq!(built.contact_sets, file.contact_sets);
    assert_eq!(built.poses, file.poses);
    assert_eq!(built.reduced, file.reduced);
    assert_eq!((&built.out_dir, &built.source), (&file.out_dir, &file.source));
    // And whole, so that a field the comparisons above miss is caught too.
    assert_eq!(built, file);
}

#[test]
fn spec_setters_match_their_toml_keys() {
    // The keys humanoid38.toml leaves at their defaults, each set once.
    let controller: ControllerSpec = toml::from_str(
        r#"kind = "lqr-momentum"
        design = "discrete"
        epsilon = 1e-5
        q_com = [1.0, 2.0, 3.0]
        q_momentum = [1.0, 1.0, 1.0, 0.5, 0.5, 0.5]
        q_reg_pos = 0.01
        q_reg_vel = 0.001
        q_cop = 1e4"#,
    )
    .unwrap();
    let built = ControllerSpec::lqr_momentum()
        .design(DesignKind::Discrete)
        .epsilon(1e-5)
        .q_com([1.0, 2.0, 3.0])
        .q_momentum([1.0, 1.0, 1.0, 0.5, 0.5, 0.5])
        .q_reg_pos(0.01)
        .q_reg_vel(0.001)
        .q_cop(1e4);
    assert_eq!(built, controller);
    let contact: ContactSpec = toml::from_str("name = \"toe\"\nframe = \"l_sole_fl\"\nkind = \"point\"").unwrap();
    assert_eq!(ContactSpec::point("toe").frame("l_sole_fl"), contact);
    let reduced: ReducedSpec =
        toml::from_str("name = \"k3\"\npose = \"stand\"\nk = 3\nq1 = 50.0\nq2 = 0.01\nr = 0.1\njoint_pd = [0.0, 0.0]")
            .unwrap();
    assert_eq!(
        ReducedSpec::new("k3", "stand", 3)
            .q1(50.0)
            .q2(0.01)
            .r(0.1)
            .joint_pd([0.0, 0.0]),
        reduced
    );
    let mut config = Config::new("robot.urdf");
    config.lenient(true).name("robot_f32").out_dir("out");
    assert!(config.lenient);
    assert_eq!(config.name.as_deref(), Some("robot_f32"));
    assert_eq!(config.out_dir.as_deref(), Some(Path::new("out")));
}
