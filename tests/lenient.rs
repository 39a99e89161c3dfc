//! `--lenient` (`LoadOptions::lenient`): files that break the triangle
//! inequality, have a singular mass matrix or an uncoupled mimic of an
//! unknown joint, rejected by default (see `bad_urdf.rs`), load with a
//! warning, as do non-PSD inertia tensors (Pinocchio loads all of them:
//! romeo_laas_small has one); negative masses are rejected either way.
//! Default errors name the flag.

use std::path::{Path, PathBuf};

use tauforge::model::urdf::{load, LoadOptions};

fn corpus(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("bad_urdf").join(file)
}

fn lenient() -> LoadOptions {
    LoadOptions {
        lenient: true,
        ..LoadOptions::default()
    }
}

/// Rejected by default with a hint at `--lenient`; loaded leniently with a
/// warning on `element` that contains `reason`.
fn waived(file: &str, element: &str, reason: &str) {
    let err = match load(corpus(file), &LoadOptions::default()) {
        Ok(_) => panic!("{file} loaded by default"),
        Err(e) => e,
    };
    assert!(err.reason.contains(reason), "{file}: {err}");
    assert!(
        err.reason.contains("--lenient"),
        "{file}: the error does not mention --lenient: {err}"
    );
    let model = match load(corpus(file), &lenient()) {
        Ok(m) => m,
        Err(e) => panic!("{file} not loaded with --lenient: {e}"),
    };
    assert!(
        model
            .warnings
            .iter()
            .any(|w| w.starts_with(element) && w.contains(reason) && w.contains("--lenient")),
        "{file}: no warning on {element} about {reason:?}: {:?}",
        model.warnings
    );
}

#[test]
fn lenient_loads_triangle_violation_with_warning() {
    waived(
        "inertia_triangle.urdf",
        "link \"arm\" <inertial>",
        "triangle inequality",
    );
    let m = load(corpus("inertia_triangle.urdf"), &lenient()).expect("lenient load");
    // The tensor is kept as written.
    assert_eq!((m.nq, m.nv, m.nbodies()), (8, 7, 2));
    assert_eq!(m.bodies[1].inertia.inertia_o[2][2], 3.0);
}

#[test]
fn lenient_loads_merged_triangle_violation_with_warning() {
    waived(
        "merged_body_bad_inertia.urdf",
        "body of joint \"j\"",
        "merged inertia: the inertia tensor breaks the triangle inequality",
    );
}

#[test]
fn lenient_loads_singular_mass_matrices_with_warning() {
    waived(
        "singular_subtree.urdf",
        "joint \"wrist\"",
        "zero inertia about its axis",
    );
    waived(
        "singular_point_mass_on_axis.urdf",
        "joint \"spin\"",
        "zero inertia about its axis",
    );
    waived("singular_prismatic.urdf", "joint \"slide\"", "zero mass");
    waived("singular_coaxial.urdf", "joint \"j1\"", "not resisted");
    waived("massless_floating_base.urdf", "joint \"root_joint\"", "zero total mass");
    waived(
        "point_mass_floating_base.urdf",
        "joint \"root_joint\"",
        "rotation about x is not resisted",
    );
}

#[test]
fn lenient_ignores_uncoupled_mimic_of_unknown_joint() {
    waived(
        "mimic_unknown_master.urdf",
        "joint \"right_finger\" <mimic>",
        "mimics unknown joint \"left_fingr\"",
    );
    // Coupled, there is nothing to couple to: an error either way.
    let opts = LoadOptions {
        couple_mimic: true,
        ..lenient()
    };
    let e = load(corpus("mimic_unknown_master.urdf"), &opts).expect_err("coupled mimic of an unknown joint");
    assert!(
        e.reason.contains("mimics unknown joint") && !e.reason.contains("--lenient"),
        "{e}"
    );
}

#[test]
fn lenient_waives_non_psd_inertia() {
    waived(
        "inertia_not_psd.urdf",
        "link \"arm\" <inertial>",
        "not positive semi-definite",
    );
}

#[test]
fn lenient_still_rejects_negative_mass() {
    for (file, reason) in [("negative_mass.urdf", "negative mass")] {
        for opts in [LoadOptions::default(), lenient()] {
            match load(corpus(file), &opts) {
                Ok(_) => panic!("{file} loaded with {opts:?}"),
                Err(e) => {
                    assert!(e.reason.contains(reason), "{file}: {e}");
                    assert!(
                        !e.reason.contains("--lenient"),
                        "{file}: --lenient cannot help, yet the error names it: {e}"
                    );
                }
            }
        }
    }
}

#[test]
fn lenient_flag_reaches_the_emitted_crate() {
    let out = std::env::temp_dir().join(format!("tauforge-lenient-{}", std::process::id()));
    let urdf = corpus("inertia_triangle.urdf");
    let args = |extra: &[&str]| {
        let mut a = vec![
            "tauforge".to_string(),
            "generate".into(),
            urdf.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ];
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let e = tauforge_cli::run(args(&[])).expect_err("generate without --lenient must fail");
    assert!(e.to_string().contains("--lenient"), "{e}");
    tauforge_cli::run(args(&["--lenient"])).expect("generate --lenient");
    let manifest = std::fs::read_to_string(out.join("Cargo.toml")).expect("emitted Cargo.toml");
    let spec = tauforge::verify::Spec::from_manifest(&manifest, &out).expect("spec");
    assert!(
        spec.lenient,
        "lenient not recorded in [package.metadata.tauforge]:\n{manifest}"
    );
    let model = spec.load_model().expect("the test reloads the robot leniently");
    assert!(!model.warnings.is_empty());
    // inspect and eval take the flag too.
    let path = urdf.display().to_string();
    assert!(tauforge_cli::run(["tauforge", "inspect", &path, "--json"]).is_err());
    tauforge_cli::run(["tauforge", "inspect", &path, "--lenient", "--json"]).expect("inspect --lenient");
    let _ = std::fs::remove_dir_all(&out);
}
