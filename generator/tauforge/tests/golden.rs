//! Golden tests of the emitter: small fixtures with their expected emitted
//! module checked in under `tests/golden/expected/`. A mismatch fails with
//! a diff; `BLESS=1 cargo test -p tauforge --test golden` rewrites them.
//! The expected pendulum is also the module the `templates/` crate
//! compiles and tests against.

use std::path::PathBuf;
use tauforge::{Config, ScalarType};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// (fixture, expected file, fixed base, scalar, frames)
const CASES: &[(&str, &str, bool, ScalarType, &[&str])] = &[
    ("pendulum.urdf", "pendulum.rs", true, ScalarType::F64, &["tip"]),
    (
        "double_pendulum.urdf",
        "double_pendulum.rs",
        true,
        ScalarType::F64,
        &["tip"],
    ),
    (
        "floating_chain3.urdf",
        "floating_chain3.rs",
        false,
        ScalarType::F64,
        &["foot"],
    ),
    (
        "floating_chain3.urdf",
        "floating_chain3_f32.rs",
        false,
        ScalarType::F32,
        &["foot"],
    ),
];

fn diff(expected: &str, got: &str) -> String {
    let (e, g): (Vec<&str>, Vec<&str>) = (expected.lines().collect(), got.lines().collect());
    let mut out = String::new();
    let n = e.len().max(g.len());
    let mut shown = 0;
    for i in 0..n {
        let (a, b) = (e.get(i).copied(), g.get(i).copied());
        if a != b {
            out += &format!(
                "line {}:\n- {}\n+ {}\n",
                i + 1,
                a.unwrap_or("<end>"),
                b.unwrap_or("<end>")
            );
            shown += 1;
            if shown == 20 {
                out += "…\n";
                break;
            }
        }
    }
    out
}

#[test]
fn golden_emitted_modules_match() {
    let bless = std::env::var_os("BLESS").is_some_and(|v| v == "1");
    let mut failures = Vec::new();
    for &(urdf, expected, fixed, scalar, frames) in CASES {
        let mut cfg = Config::new(root().join("tests/golden").join(urdf));
        cfg.fixed_base(fixed).scalar(scalar).frames(frames.iter().copied());
        let got = cfg.generate().expect("fixture generates").source;
        let path = root().join("tests/golden/expected").join(expected);
        if bless {
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, &got).unwrap();
            continue;
        }
        match std::fs::read_to_string(&path) {
            Ok(want) if want == got => {}
            Ok(want) => failures.push(format!(
                "{expected} differs (BLESS=1 to accept):\n{}",
                diff(&want, &got)
            )),
            Err(e) => failures.push(format!("{}: {e} (BLESS=1 to create)", path.display())),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("../.."));
}

#[test]
fn golden_generation_is_deterministic() {
    let mut cfg = Config::new(root().join("examples/robots/humanoid38.urdf"));
    cfg.frames(["l_sole", "r_sole"]);
    let a = cfg.generate().expect("generates").source;
    let b = cfg.generate().expect("generates").source;
    assert_eq!(a, b);
}
