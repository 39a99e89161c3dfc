//! Where the workspace's tests find example-robot-data, and what a test does
//! when it is missing: in CI (`CI` set, and not `false` or `0`) it fails
//! loudly; elsewhere it is skipped with a `SKIPPED` line on the terminal.
//!
//! Every test that needs a third-party robot goes through
//! [`require_example_robot_data`], so that a CI machine without the data
//! cannot report them as passed.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The example-robot-data `robots/` directory: `$EXAMPLE_ROBOT_DATA` if it
/// is a directory, else the one in the oracle venv (`tests/oracle/.venv`,
/// created by `bash tests/oracle/run.sh --robots-dir`). `None` if neither.
pub fn example_robot_data() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("EXAMPLE_ROBOT_DATA") {
        let p = PathBuf::from(p);
        if p.is_dir() {
            return Some(p);
        }
    }
    let lib = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/oracle/.venv/lib");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&lib)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("python3"))
        })
        .collect();
    dirs.sort();
    dirs.into_iter()
        .map(|d| d.join("site-packages/cmeel.prefix/share/example-robot-data/robots"))
        .find(|p| p.is_dir())
}

/// True when running in CI: `CI` is set to anything but an empty string,
/// `false` or `0` (`.ci/run` runs with `CI=true`).
pub fn in_ci() -> bool {
    ci_value(std::env::var("CI").ok().as_deref())
}

fn ci_value(v: Option<&str>) -> bool {
    v.is_some_and(|v| !matches!(v.trim(), "" | "false" | "0"))
}

/// What a test does about missing data.
#[derive(Debug, PartialEq)]
enum Decision {
    Run(PathBuf),
    Skip(String),
    Fail(String),
}

fn decide(test: &str, found: Option<PathBuf>, env: Option<&Path>, ci: bool) -> Decision {
    if let Some(p) = found {
        return Decision::Run(p);
    }
    if let Some(v) = env {
        return Decision::Fail(format!(
            "{test}: EXAMPLE_ROBOT_DATA={} is not a directory (it must be example-robot-data's `robots/`; \
             `bash tests/oracle/run.sh --robots-dir` prints it)",
            v.display()
        ));
    }
    let how = "set EXAMPLE_ROBOT_DATA=$(bash tests/oracle/run.sh --robots-dir), which creates tests/oracle/.venv";
    if ci {
        Decision::Fail(format!(
            "{test}: example-robot-data not found and CI is set: this test must run in CI ({how})"
        ))
    } else {
        Decision::Skip(format!("SKIPPED {test}: example-robot-data not found ({how})"))
    }
}

/// [`example_robot_data`] for the test `test`. Missing data: in CI a panic
/// naming the test and how to provide the data; elsewhere `None`, after a
/// `SKIPPED` line written straight to the terminal's stderr (not through
/// `eprintln!`, which the test harness captures and hides for a passing
/// test), so the caller returns and the skip is visible.
///
/// If `EXAMPLE_ROBOT_DATA` is set but is not a directory, that is an error
/// everywhere: whoever set it meant the test to run. If it is unset and the
/// venv's copy is used, it is set to that directory for the rest of the
/// process.
pub fn require_example_robot_data(test: &str) -> Option<PathBuf> {
    let env = std::env::var_os("EXAMPLE_ROBOT_DATA").map(PathBuf::from);
    match decide(test, example_robot_data(), env.as_deref(), in_ci()) {
        Decision::Run(p) => {
            if env.is_none() {
                // Found in the venv: configs that name
                // `${EXAMPLE_ROBOT_DATA}/…` (examples/talos_reduced.toml)
                // must find it too. std's env functions take a lock, so
                // this is safe against the other test threads' reads.
                std::env::set_var("EXAMPLE_ROBOT_DATA", &p);
            }
            Some(p)
        }
        Decision::Fail(why) => panic!("{why}"),
        Decision::Skip(line) => {
            let _ = writeln!(std::io::stderr().lock(), "{line}");
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn testdata_missing_data_fails_in_ci_and_skips_elsewhere() {
        assert!(ci_value(Some("true")) && ci_value(Some("1")) && ci_value(Some("yes")));
        assert!(!ci_value(None) && !ci_value(Some("")) && !ci_value(Some("false")) && !ci_value(Some("0")));
        let p = PathBuf::from("/x");
        assert_eq!(decide("t", Some(p.clone()), None, true), Decision::Run(p));
        assert!(matches!(decide("t", None, None, true), Decision::Fail(m) if m.contains("CI is set")));
        assert!(matches!(decide("t", None, None, false), Decision::Skip(m) if m.starts_with("SKIPPED t:")));
        let bad = Path::new("/nonexistent");
        assert!(matches!(decide("t", None, Some(bad), false), Decision::Fail(m) if m.contains("not a directory")));
    }
}
