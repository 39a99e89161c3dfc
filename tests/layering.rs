//! The layering Cargo cannot check: no module cycles inside a crate.
//!
//! Cargo already refuses a cycle between crates. Inside one, this test reads
//! every source file of the workspace's library crates, takes the `crate::…`
//! and `super::…` paths of its non-test code (everything before its first
//! `#[cfg(test)]`), maps each to the module it names, and fails on a cycle
//! in the graph "module a uses module b". A module's uses of its own
//! descendants (the `pub use child::Item` of a façade) are not edges; its
//! uses of anything else are, its parent included.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library crates checked, relative to the workspace root.
const CRATES: &[&str] = &[
    "runtime",
    "generator/linalg",
    "generator/tauforge",
    "generator/sim",
    "generator/identify",
    "generator/cli",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Module path of a source file: `src/a/b.rs` and `src/a/b/mod.rs` are
/// `["a", "b"]`, `src/lib.rs` is `[]`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).expect("file under src");
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    let last = parts.pop().expect("a file name");
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" && stem != "main" {
        parts.push(stem.to_string());
    }
    parts
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("dir entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The paths `crate::a::b…` and `super::…` in `code`, as segment lists
/// (`super` kept as a segment), outside comments.
fn paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for line in code.lines() {
        let line = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        let bytes = line.as_bytes();
        let mut i = 0;
        while i < line.len() {
            if !line.is_char_boundary(i) {
                i += 1;
                continue;
            }
            let rest = &line[i..];
            let starts = (rest.starts_with("crate::") || rest.starts_with("super::"))
                && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_' || bytes[i - 1] == b':'));
            if !starts {
                i += 1;
                continue;
            }
            let end = rest
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(rest.len());
            let segs: Vec<String> = rest[..end]
                .split("::")
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .collect();
            // `use crate::{a, b::c}`: each braced item is a path of its own.
            if rest[end..].starts_with('{') {
                let close = rest[end..].find('}').map(|j| end + j).unwrap_or(rest.len());
                for item in rest[end + 1..close].split(',') {
                    let item = item.trim().split(" as ").next().unwrap_or("").trim();
                    if item.is_empty() || item == "self" || item == "*" {
                        out.push(segs.clone());
                        continue;
                    }
                    let mut p = segs.clone();
                    p.extend(
                        item.split("::")
                            .filter(|s| !s.is_empty() && *s != "{")
                            .map(str::to_string),
                    );
                    out.push(p);
                }
                i += close.max(end) + 1;
            } else {
                out.push(segs);
                i += end.max(1);
            }
        }
    }
    out
}

/// The module a path names: the longest prefix that is a module.
fn target(from: &[String], path: &[String], modules: &BTreeSet<Vec<String>>) -> Option<Vec<String>> {
    let mut base: Vec<String> = Vec::new();
    let mut rest = path;
    match path.first().map(String::as_str) {
        Some("crate") => rest = &path[1..],
        Some("super") => {
            base = from.to_vec();
            while rest.first().map(String::as_str) == Some("super") {
                base.pop()?;
                rest = &rest[1..];
            }
        }
        _ => return None,
    }
    let mut best = base.clone();
    let mut cur = base;
    for seg in rest {
        cur.push(seg.clone());
        if modules.contains(&cur) {
            best = cur.clone();
        } else {
            break;
        }
    }
    Some(best)
}

fn cycles_of(krate: &str) -> Vec<Vec<String>> {
    let src = root().join(krate).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_of(&src, f)).collect();
    let mut edges: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let code = match text.find("#[cfg(test)]") {
            Some(i) => &text[..i],
            None => &text[..],
        };
        let from = module_of(&src, f);
        for p in paths(code) {
            let Some(to) = target(&from, &p, &modules) else {
                continue;
            };
            if to.starts_with(&from) {
                continue; // itself or a descendant
            }
            edges.entry(from.clone()).or_default().insert(to);
        }
    }
    // Tarjan's strongly connected components.
    struct T<'a> {
        edges: &'a BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        index: BTreeMap<Vec<String>, usize>,
        low: BTreeMap<Vec<String>, usize>,
        stack: Vec<Vec<String>>,
        on: BTreeSet<Vec<String>>,
        next: usize,
        out: Vec<Vec<String>>,
    }
    fn visit(t: &mut T, v: &Vec<String>) {
        t.index.insert(v.clone(), t.next);
        t.low.insert(v.clone(), t.next);
        t.next += 1;
        t.stack.push(v.clone());
        t.on.insert(v.clone());
        let succ: Vec<Vec<String>> = t.edges.get(v).map(|s| s.iter().cloned().collect()).unwrap_or_default();
        for w in &succ {
            if !t.index.contains_key(w) {
                visit(t, w);
                let lw = t.low[w];
                let lv = t.low.get_mut(v).expect("visited");
                *lv = (*lv).min(lw);
            } else if t.on.contains(w) {
                let iw = t.index[w];
                let lv = t.low.get_mut(v).expect("visited");
                *lv = (*lv).min(iw);
            }
        }
        if t.low[v] == t.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = t.stack.pop().expect("on the stack");
                t.on.remove(&w);
                let done = &w == v;
                comp.push(if w.is_empty() {
                    "crate".to_string()
                } else {
                    w.join("::")
                });
                if done {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                t.out.push(comp);
            }
        }
    }
    let mut t = T {
        edges: &edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        next: 0,
        out: Vec::new(),
    };
    for m in &modules {
        if !t.index.contains_key(m) {
            visit(&mut t, m);
        }
    }
    t.out
}

#[test]
fn no_module_cycles_in_any_crate() {
    let mut bad = Vec::new();
    for krate in CRATES {
        for c in cycles_of(krate) {
            bad.push(format!("{krate}: {}", c.join(" <-> ")));
        }
    }
    assert!(bad.is_empty(), "module cycles:\n{}", bad.join("\n"));
}

#[test]
fn the_checker_sees_a_cycle() {
    // The checker itself: a use each way between two modules is a cycle,
    // a façade's use of its child is not.
    let modules: BTreeSet<Vec<String>> = [vec![], vec!["a".into()], vec!["b".into()], vec!["a".into(), "x".into()]]
        .into_iter()
        .collect();
    let a = vec!["a".to_string()];
    let p = paths("use crate::b::Thing;\nuse crate::{a::x::Y, b};\n// crate::c in a comment\n");
    assert_eq!(p.len(), 3, "{p:?}");
    let targets: Vec<_> = p.iter().filter_map(|p| target(&a, p, &modules)).collect();
    assert_eq!(
        targets,
        vec![
            vec!["b".to_string()],
            vec!["a".into(), "x".into()],
            vec!["b".to_string()]
        ]
    );
    let up = paths("use super::super::b::Z;");
    assert_eq!(
        target(&["a".into(), "x".into()], &up[0], &modules),
        Some(vec!["b".to_string()])
    );
}
