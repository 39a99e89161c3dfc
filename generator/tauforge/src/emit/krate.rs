//! The complete emitted crate, from the hand-written parts in `templates/`
//! (real, compiled, tested Rust) plus the generated module:
//!
//! - `Cargo.toml`, `src/lib.rs`, `src/dynamics.rs`: the crate a firmware
//!   builds. Its manifest names nothing outside its directory, so it can be
//!   committed and built anywhere with only crates.io (libm).
//! - `tauforge-runtime/` (crates with a controller): a copy of the
//!   `tauforge-runtime` crate the emitted `controller` module calls, with its
//!   workspace-inherited keys written out ([`vendored_runtime`]), as
//!   svd2rust copies its `generic.rs`.
//! - `equivalence/`: a companion crate that compiles the same `src/lib.rs`
//!   against the engine and runs `tests/equivalence.rs` (and, with a
//!   controller, `tests/controller.rs`, `tests/reduced.rs` and
//!   `tests/runtime.rs`). Cargo resolves path dev-dependencies even for
//!   `cargo build`, so the engine cannot be a dev-dependency of the crate
//!   itself. The companion's manifest holds the only machine-specific lines:
//!   the paths of the engine and of its runtime, and of the URDF and config
//!   (relative to `equivalence/` when the generator could make them so).

use super::ScalarType;

/// The template manifest (`templates/emitted.Cargo.toml`).
const CARGO_TEMPLATE: &str = include_str!("../../../../templates/emitted.Cargo.toml");
/// The companion's template manifest (`templates/equivalence.Cargo.toml`).
const EQUIVALENCE_CARGO_TEMPLATE: &str = include_str!("../../../../templates/equivalence.Cargo.toml");
/// The lib.rs skeleton (`templates/src/lib.rs`).
const LIB_TEMPLATE: &str = include_str!("../../../../templates/src/lib.rs");
/// The equivalence test (`templates/tests/equivalence.rs`).
const TEST_TEMPLATE: &str = include_str!("../../../../templates/tests/equivalence.rs");
const CONTROLLER_TEST_TEMPLATE: &str = include_str!("../../../../templates/tests/controller.rs");
const REDUCED_TEST_TEMPLATE: &str = include_str!("../../../../templates/tests/reduced.rs");

/// The workspace manifest, for the values `runtime/Cargo.toml` inherits.
const WORKSPACE_MANIFEST: &str = include_str!("../../../../Cargo.toml");
/// `runtime/Cargo.toml` as written (with `workspace = true` keys).
const RUNTIME_MANIFEST: &str = include_str!("../../../../runtime/Cargo.toml");
/// Every source file of `runtime/src`, relative to `runtime/`: the copy
/// in an emitted crate is these bytes, the very ones this engine was built
/// with (a test below fails when a file is added to runtime/src and not
/// here).
pub const RUNTIME_SOURCES: &[(&str, &str)] = &[
    ("src/lib.rs", include_str!("../../../../runtime/src/lib.rs")),
    ("src/rotation.rs", include_str!("../../../../runtime/src/rotation.rs")),
    ("src/scalar.rs", include_str!("../../../../runtime/src/scalar.rs")),
    ("src/control.rs", include_str!("../../../../runtime/src/control.rs")),
    (
        "src/control/difference.rs",
        include_str!("../../../../runtime/src/control/difference.rs"),
    ),
    (
        "src/control/law.rs",
        include_str!("../../../../runtime/src/control/law.rs"),
    ),
    (
        "src/control/lookup.rs",
        include_str!("../../../../runtime/src/control/lookup.rs"),
    ),
    (
        "src/control/real.rs",
        include_str!("../../../../runtime/src/control/real.rs"),
    ),
    (
        "src/control/reduced.rs",
        include_str!("../../../../runtime/src/control/reduced.rs"),
    ),
    (
        "src/control/test_rng.rs",
        include_str!("../../../../runtime/src/control/test_rng.rs"),
    ),
];

/// The companion's check that `../tauforge-runtime/` is the runtime it
/// compiles the crate against (crates with a controller).
const RUNTIME_TEST: &str = r#"//! The vendored `../tauforge-runtime/` (what a firmware links) is, file
//! for file, the runtime these tests compile the crate against (the
//! engine's): otherwise they would test other code than the firmware runs.

#[test]
fn vendored_runtime_is_the_engines() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    if let Err(e) = tauforge::verify::check_vendored_runtime(&dir) {
        panic!("{e}");
    }
}
"#;

/// What goes into one emitted crate besides the module.
#[derive(Clone, Debug)]
pub struct CrateSpec<'a> {
    /// Cargo package name (also the library name).
    pub package: &'a str,
    /// Robot name, for docs.
    pub robot: &'a str,
    /// The URDF the tests reload, relative to the crate's directory (or
    /// absolute when no relative path leads there).
    pub urdf: &'a str,
    /// Fixed base.
    pub fixed_base: bool,
    /// Mimic coupling.
    pub couple_mimic: bool,
    /// Lenient loading (recorded so that the test reloads the robot the same way).
    pub lenient: bool,
    /// Scalar type.
    pub scalar: ScalarType,
    /// Frame names with functions.
    pub frames: &'a [String],
    /// The `tauforge` crate (the engine), relative to the companion
    /// `equivalence/` directory (or absolute).
    pub engine_path: &'a str,
    /// The controller config, relative to the crate's directory (or
    /// absolute), if the crate has a controller.
    pub config: Option<&'a str>,
    /// The engine's `tauforge-runtime` crate, relative to `equivalence/`
    /// (or absolute): the companion compiles the crate against it.
    pub runtime_path: &'a str,
}

/// Why a crate could not be assembled (a broken template: a bug).
#[derive(Debug, thiserror::Error)]
pub enum CrateError {
    /// A template did not parse.
    #[error("template {0}: {1}")]
    Template(&'static str, String),
}

fn parse_template(name: &'static str, text: &str) -> Result<toml::Table, CrateError> {
    toml::from_str(text).map_err(|e| CrateError::Template(name, e.to_string()))
}

/// `doc[key]` as a table, or a [`CrateError`] naming the template.
fn table<'t>(doc: &'t mut toml::Table, key: &str, name: &'static str) -> Result<&'t mut toml::Table, CrateError> {
    doc.get_mut(key)
        .and_then(|t| t.as_table_mut())
        .ok_or_else(|| CrateError::Template(name, format!("missing [{key}]")))
}

/// Fills `[package.metadata.tauforge]` of `pkg`; relative paths get `prefix`
/// (the way from the manifest's directory to the crate's).
fn fill_metadata(pkg: &mut toml::Table, spec: &CrateSpec, prefix: &str, name: &'static str) -> Result<(), CrateError> {
    let meta = table(table(pkg, "metadata", name)?, "tauforge", name)?;
    let rel = |p: &str| {
        if std::path::Path::new(p).is_absolute() {
            p.to_string()
        } else {
            format!("{prefix}{p}")
        }
    };
    meta.insert("urdf".into(), rel(spec.urdf).into());
    meta.insert("fixed_base".into(), spec.fixed_base.into());
    meta.insert("couple_mimic".into(), spec.couple_mimic.into());
    meta.insert("lenient".into(), spec.lenient.into());
    meta.insert("scalar".into(), spec.scalar.as_str().into());
    meta.insert(
        "frames".into(),
        toml::Value::Array(spec.frames.iter().map(|f| f.as_str().into()).collect()),
    );
    if let Some(config) = spec.config {
        meta.insert("config".into(), rel(config).into());
    }
    Ok(())
}

fn path_dep(path: &str) -> toml::Value {
    let mut t = toml::Table::new();
    t.insert("path".into(), path.into());
    toml::Value::Table(t)
}

/// The emitted `Cargo.toml`: no path outside the crate's directory in any
/// dependency, so that the crate builds wherever it is copied.
pub fn cargo_toml(spec: &CrateSpec) -> Result<String, CrateError> {
    const NAME: &str = "emitted.Cargo.toml";
    let mut doc = parse_template(NAME, CARGO_TEMPLATE)?;
    let pkg = table(&mut doc, "package", NAME)?;
    pkg.insert("name".into(), spec.package.into());
    pkg.insert(
        "description".into(),
        format!(
            "Dynamics of robot \"{}\" emitted by tauforge: no_std, no alloc, no unsafe, no panics",
            spec.robot
        )
        .into(),
    );
    fill_metadata(pkg, spec, "", NAME)?;
    if spec.config.is_some() {
        table(&mut doc, "dependencies", NAME)?.insert("tauforge-runtime".into(), path_dep("tauforge-runtime"));
    }
    let body = toml::to_string(&doc).map_err(|e| CrateError::Template(NAME, e.to_string()))?;
    let runtime = if spec.config.is_some() {
        "# tauforge-runtime/ is a copy of the runtime the `controller` module calls.\n"
    } else {
        ""
    };
    Ok(format!(
        "# @generated by tauforge {}; do not edit\n\
         # Self-contained: every dependency is on crates.io or inside this directory,\n\
         # e.g. `cargo build --release --lib --target thumbv7em-none-eabihf`.\n\
         {runtime}\
         # The bit-for-bit equivalence tests against the engine are the companion crate\n\
         # equivalence/ (see its Cargo.toml). [package.metadata.tauforge] records what\n\
         # this crate was generated from (paths relative to this directory).\n\
         {body}\n",
        super::module::VERSION
    ))
}

/// The companion `equivalence/Cargo.toml`: the crate's `src/lib.rs`
/// compiled against the engine named by [`CrateSpec::engine_path`], with
/// the engine workspace's release profile (`profile`, its `[profile]`
/// table) so that a target directory shared with the engine's workspace
/// reuses the engine's dependencies.
pub fn equivalence_cargo_toml(spec: &CrateSpec) -> Result<String, CrateError> {
    const NAME: &str = "equivalence.Cargo.toml";
    let mut doc = parse_template(NAME, EQUIVALENCE_CARGO_TEMPLATE)?;
    let companion = format!("{}-equivalence", spec.package);
    let pkg = table(&mut doc, "package", NAME)?;
    pkg.insert("name".into(), companion.as_str().into());
    pkg.insert(
        "description".into(),
        format!(
            "Bit-for-bit equivalence tests of the emitted crate {} (robot \"{}\") against the tauforge engine",
            spec.package, spec.robot
        )
        .into(),
    );
    fill_metadata(pkg, spec, "../", NAME)?;
    table(&mut doc, "lib", NAME)?.insert("name".into(), spec.package.replace('-', "_").into());
    table(&mut doc, "dev-dependencies", NAME)?.insert("tauforge".into(), path_dep(spec.engine_path));
    if spec.config.is_some() {
        // The engine's runtime, not the vendored copy: the tests compare
        // the crate's tables and ticks with the engine's, which are of the
        // engine's runtime types (and one package name cannot come from
        // two paths in one build). tests/runtime.rs checks the copy.
        table(&mut doc, "dependencies", NAME)?.insert("tauforge-runtime".into(), path_dep(spec.runtime_path));
    }
    // The engine workspace's profiles: cargo reuses a dependency built in a
    // shared target directory only if it was built with the same profile.
    let ws = parse_template("Cargo.toml (workspace)", WORKSPACE_MANIFEST)?;
    let mut profile = ws
        .get("profile")
        .and_then(|p| p.as_table())
        .cloned()
        .unwrap_or_default();
    let mine = table(&mut doc, "profile", NAME)?;
    for (k, v) in std::mem::take(mine) {
        profile.entry(k).or_insert(v);
    }
    // The emitted code itself without debug info: it is long straight-line
    // code, and the engine's debug info is what a failing test needs.
    let release = profile
        .entry("release")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .ok_or_else(|| CrateError::Template("Cargo.toml (workspace)", "[profile.release] is not a table".into()))?;
    let mut own = toml::Table::new();
    own.insert("debug".into(), 0.into());
    release
        .entry("package")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .ok_or_else(|| {
            CrateError::Template(
                "Cargo.toml (workspace)",
                "[profile.release.package] is not a table".into(),
            )
        })?
        .insert(companion.clone(), toml::Value::Table(own));
    doc.insert("profile".into(), toml::Value::Table(profile));
    let body = toml::to_string(&doc).map_err(|e| CrateError::Template(NAME, e.to_string()))?;
    Ok(format!(
        "# @generated by tauforge {version}; do not edit\n\
         # The equivalence tests of the crate in `..`: its src/lib.rs built against the\n\
         # tauforge engine and compared with it bit for bit. Run from a tauforge checkout:\n\
         #   cargo test --release --manifest-path CRATE/equivalence/Cargo.toml --target-dir target\n\
         # (`--target-dir target`: the checkout's target directory, where `cargo run\n\
         # --release -p tauforge-cli` built the engine's dependencies, reused here).\n\
         # Machine-specific: [dev-dependencies] tauforge.path, [dependencies]\n\
         # tauforge-runtime.path (with a controller) and [package.metadata.tauforge]\n\
         # urdf and config, relative to this directory where the generator could make\n\
         # them so (a config's ${{VAR}} paths need VAR set). Elsewhere, point the first\n\
         # two at generator/tauforge and runtime of a tauforge checkout (of the version\n\
         # that generated this crate: tests/runtime.rs checks that) and the others at\n\
         # the robot's files. Nothing here is needed to build the crate itself.\n\
         {body}\n",
        version = super::module::VERSION,
    ))
}

/// The companion's `tests/runtime.rs` (crates with a controller).
pub fn runtime_rs() -> String {
    format!(
        "// @generated by tauforge {}; do not edit\n{RUNTIME_TEST}",
        super::module::VERSION
    )
}

/// The vendored `tauforge-runtime/`: its files relative to that directory
/// and their contents. The sources are [`RUNTIME_SOURCES`] byte for byte;
/// the manifest is `runtime/Cargo.toml` with every `workspace = true` key
/// replaced by the workspace's value, since the copy has no workspace.
pub fn vendored_runtime() -> Result<Vec<(&'static str, String)>, CrateError> {
    let mut files = vec![("Cargo.toml", vendored_runtime_manifest()?)];
    files.extend(RUNTIME_SOURCES.iter().map(|&(p, s)| (p, s.to_string())));
    Ok(files)
}

fn vendored_runtime_manifest() -> Result<String, CrateError> {
    const NAME: &str = "runtime/Cargo.toml";
    let bad = |why: String| CrateError::Template(NAME, why);
    let mut doc = parse_template(NAME, RUNTIME_MANIFEST)?;
    let ws = parse_template("Cargo.toml (workspace)", WORKSPACE_MANIFEST)?;
    let ws = ws
        .get("workspace")
        .and_then(|w| w.as_table())
        .ok_or_else(|| bad("the workspace manifest has no [workspace]".into()))?;
    let inherited = |v: &toml::Value| v.get("workspace").and_then(|w| w.as_bool()) == Some(true);
    let ws_table = |key: &str| ws.get(key).and_then(|t| t.as_table());
    for (key, value) in table(&mut doc, "package", NAME)?.iter_mut() {
        if inherited(value) {
            *value = ws_table("package")
                .and_then(|p| p.get(key))
                .cloned()
                .ok_or_else(|| bad(format!("package.{key}: not in [workspace.package]")))?;
        }
    }
    for section in ["dependencies", "build-dependencies", "dev-dependencies"] {
        let Some(deps) = doc.get_mut(section).and_then(|d| d.as_table_mut()) else {
            continue;
        };
        for (name, dep) in deps.iter_mut() {
            if !inherited(dep) {
                continue;
            }
            let mut resolved = match ws_table("dependencies").and_then(|d| d.get(name)) {
                Some(toml::Value::String(version)) => {
                    let mut t = toml::Table::new();
                    t.insert("version".into(), version.as_str().into());
                    t
                }
                Some(toml::Value::Table(t)) => t.clone(),
                _ => return Err(bad(format!("{section}.{name}: not in [workspace.dependencies]"))),
            };
            if resolved.contains_key("path") || resolved.contains_key("git") {
                // Only crates.io dependencies keep the copy self-contained.
                return Err(bad(format!(
                    "{section}.{name}: a path or git dependency cannot be vendored into an emitted crate"
                )));
            }
            // The member's own keys (features, optional) add to the workspace's.
            if let Some(own) = dep.as_table() {
                for (k, v) in own {
                    match (k.as_str(), resolved.get_mut(k)) {
                        ("workspace", _) => {}
                        ("features", Some(toml::Value::Array(fs))) => {
                            fs.extend(v.as_array().cloned().unwrap_or_default());
                        }
                        _ => {
                            resolved.insert(k.clone(), v.clone());
                        }
                    }
                }
            }
            *dep = match (resolved.len(), resolved.get("version")) {
                (1, Some(v)) => v.clone(),
                _ => toml::Value::Table(resolved),
            };
        }
    }
    if doc.get("lints").is_some_and(inherited) {
        let lints = ws_table("lints").cloned().unwrap_or_default();
        doc.insert("lints".into(), toml::Value::Table(lints));
    }
    table(&mut doc, "package", NAME)?.insert("publish".into(), false.into());
    let body = toml::to_string(&doc).map_err(|e| bad(e.to_string()))?;
    Ok(format!(
        "# @generated by tauforge {}; do not edit\n\
         # A copy of the tauforge-runtime crate of that version (the control kernels the\n\
         # emitted `controller` module calls), with the workspace's values written out.\n\
         {body}",
        super::module::VERSION
    ))
}

/// The emitted `src/lib.rs`: the template with its `include!` pointed at
/// `dynamics.rs` and a crate doc naming the robot.
pub fn lib_rs(spec: &CrateSpec) -> Result<String, CrateError> {
    let mut file = syn::parse_file(LIB_TEMPLATE).map_err(|e| CrateError::Template("src/lib.rs", e.to_string()))?;
    let mut found = false;
    for item in &mut file.items {
        if let syn::Item::Macro(m) = item {
            if m.mac.path.is_ident("include") {
                m.mac.tokens = quote::quote!("dynamics.rs");
                found = true;
            }
        }
    }
    if !found {
        return Err(CrateError::Template("src/lib.rs", "no include! of the module".into()));
    }
    let doc = format!(
        " Dynamics of robot \"{}\" ({}), emitted by tauforge.",
        spec.robot,
        spec.scalar.as_str()
    );
    let attr: syn::Attribute = syn::parse_quote!(#![doc = #doc]);
    file.attrs.insert(0, attr);
    Ok(format!(
        "// @generated by tauforge {}; do not edit\n{}",
        super::module::VERSION,
        prettyplease::unparse(&file)
    ))
}

/// The emitted `tests/equivalence.rs`: the template with `use robot as
/// generated;` pointed at this crate's library.
pub fn equivalence_rs(spec: &CrateSpec) -> Result<String, CrateError> {
    test_rs(spec, "tests/equivalence.rs", TEST_TEMPLATE)
}

/// The emitted `tests/controller.rs` (crates with a controller).
pub fn controller_rs(spec: &CrateSpec) -> Result<String, CrateError> {
    test_rs(spec, "tests/controller.rs", CONTROLLER_TEST_TEMPLATE)
}

/// The emitted `tests/reduced.rs` (crates with reduced controllers).
pub fn reduced_rs(spec: &CrateSpec) -> Result<String, CrateError> {
    test_rs(spec, "tests/reduced.rs", REDUCED_TEST_TEMPLATE)
}

fn test_rs(spec: &CrateSpec, name: &'static str, template: &str) -> Result<String, CrateError> {
    let mut file = syn::parse_file(template).map_err(|e| CrateError::Template(name, e.to_string()))?;
    let lib = spec.package.replace('-', "_");
    let lib_ident = quote::format_ident!("{}", lib);
    let mut found = false;
    for item in &mut file.items {
        if let syn::Item::Use(u) = item {
            if let syn::UseTree::Rename(r) = &mut u.tree {
                if r.ident == "robot" {
                    r.ident = lib_ident.clone();
                    found = true;
                }
            }
        }
    }
    if !found {
        return Err(CrateError::Template(name, "no `use robot as …;`".into()));
    }
    Ok(format!(
        "// @generated by tauforge {}; do not edit\n{}",
        super::module::VERSION,
        prettyplease::unparse(&file)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec<'a>(frames: &'a [String], config: Option<&'a str>) -> CrateSpec<'a> {
        CrateSpec {
            package: "my-robot",
            robot: "r",
            urdf: "../robots/r.urdf",
            fixed_base: false,
            couple_mimic: false,
            lenient: true,
            scalar: ScalarType::F32,
            frames,
            engine_path: "../../tauforge/generator/tauforge",
            config,
            runtime_path: "/abs/tauforge/runtime",
        }
    }

    /// Every `path` key of every dependency table of a manifest.
    fn dep_paths(doc: &toml::Table) -> Vec<String> {
        let mut out = Vec::new();
        for section in ["dependencies", "dev-dependencies", "build-dependencies"] {
            for dep in doc
                .get(section)
                .and_then(|d| d.as_table())
                .into_iter()
                .flat_map(|d| d.values())
            {
                if let Some(p) = dep.get("path").and_then(|p| p.as_str()) {
                    out.push(p.to_string());
                }
            }
        }
        out
    }

    #[test]
    fn runtime_sources_are_all_of_runtime_src() {
        fn walk(dir: &std::path::Path, base: &std::path::Path, out: &mut Vec<String>) {
            for e in std::fs::read_dir(dir).expect("runtime/src") {
                let p = e.expect("entry").path();
                if p.is_dir() {
                    walk(&p, base, out);
                } else {
                    out.push(p.strip_prefix(base).expect("prefix").display().to_string());
                }
            }
        }
        let base = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../runtime"));
        let mut on_disk = Vec::new();
        walk(&base.join("src"), base, &mut on_disk);
        on_disk.sort();
        let mut listed: Vec<String> = RUNTIME_SOURCES.iter().map(|(p, _)| p.to_string()).collect();
        listed.sort();
        assert_eq!(listed, on_disk, "RUNTIME_SOURCES must list every file of runtime/src");
        for (p, text) in RUNTIME_SOURCES {
            assert_eq!(
                std::fs::read_to_string(base.join(p)).expect("read").as_str(),
                *text,
                "{p}"
            );
        }
    }

    #[test]
    fn vendored_runtime_manifest_inherits_nothing() {
        let files = vendored_runtime().expect("vendored runtime");
        let manifest = &files.iter().find(|(p, _)| *p == "Cargo.toml").expect("Cargo.toml").1;
        let keys: String = manifest.lines().filter(|l| !l.starts_with('#')).collect();
        assert!(!keys.contains("workspace"), "{manifest}");
        let doc: toml::Table = toml::from_str(manifest).expect("parses");
        let ws: toml::Table = toml::from_str(WORKSPACE_MANIFEST).expect("workspace");
        let pkg = doc["package"].as_table().expect("package");
        assert_eq!(pkg["name"].as_str(), Some("tauforge-runtime"));
        assert_eq!(pkg["version"], ws["workspace"]["package"]["version"]);
        assert_eq!(pkg["edition"], ws["workspace"]["package"]["edition"]);
        assert_eq!(doc["dependencies"]["libm"], ws["workspace"]["dependencies"]["libm"]);
        assert!(dep_paths(&doc).is_empty(), "{manifest}");
        assert_eq!(doc["lints"], ws["workspace"]["lints"]);
    }

    #[test]
    fn emitted_manifest_names_nothing_outside_the_crate() {
        let frames = vec!["sole".to_string()];
        for config in [None, Some("../configs/r.toml")] {
            let text = cargo_toml(&spec(&frames, config)).expect("Cargo.toml");
            let doc: toml::Table = toml::from_str(&text).expect("parses");
            let paths = dep_paths(&doc);
            assert_eq!(
                paths,
                config
                    .map(|_| "tauforge-runtime".to_string())
                    .into_iter()
                    .collect::<Vec<_>>()
            );
            assert!(doc.get("dev-dependencies").is_none(), "{text}");
            let meta = &doc["package"]["metadata"]["tauforge"];
            assert_eq!(meta["urdf"].as_str(), Some("../robots/r.urdf"));
            assert_eq!(meta.get("config").and_then(|c| c.as_str()), config);
            assert_eq!(meta["lenient"].as_bool(), Some(true));
        }
    }

    #[test]
    fn companion_manifest_builds_the_crate_against_the_engine() {
        let frames = vec!["sole".to_string()];
        let text = equivalence_cargo_toml(&spec(&frames, Some("/abs/r.toml"))).expect("Cargo.toml");
        let doc: toml::Table = toml::from_str(&text).expect("parses");
        assert_eq!(doc["package"]["name"].as_str(), Some("my-robot-equivalence"));
        assert_eq!(doc["lib"]["name"].as_str(), Some("my_robot"));
        assert_eq!(doc["lib"]["path"].as_str(), Some("../src/lib.rs"));
        assert_eq!(
            doc["dev-dependencies"]["tauforge"]["path"].as_str(),
            Some("../../tauforge/generator/tauforge")
        );
        assert_eq!(
            doc["dependencies"]["tauforge-runtime"]["path"].as_str(),
            Some("/abs/tauforge/runtime")
        );
        let meta = &doc["package"]["metadata"]["tauforge"];
        assert_eq!(meta["urdf"].as_str(), Some("../../robots/r.urdf"));
        assert_eq!(meta["config"].as_str(), Some("/abs/r.toml"));
        // The workspace's release profile, so that a shared target dir reuses the engine's dependencies.
        let ws: toml::Table = toml::from_str(WORKSPACE_MANIFEST).expect("workspace");
        for (k, v) in ws["profile"]["release"].as_table().expect("[profile.release]") {
            if k == "package" {
                continue;
            }
            assert_eq!(&doc["profile"]["release"][k], v, "profile.release.{k}");
        }
        let spec = crate::verify::Spec::from_manifest(&text, std::path::Path::new("/x/c/equivalence")).expect("spec");
        assert_eq!(spec.urdf, std::path::Path::new("/x/c/equivalence/../../robots/r.urdf"));
        let plain = equivalence_cargo_toml(&super::tests::spec(&frames, None)).expect("Cargo.toml");
        let doc: toml::Table = toml::from_str(&plain).expect("parses");
        assert!(doc["dependencies"].get("tauforge-runtime").is_none(), "{plain}");
    }
}
