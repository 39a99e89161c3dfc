//! Engine speed next to Pinocchio's figures (not a timed test).
//!
//! `cargo bench -p tauforge --bench engine` prints ns per call of RNEA and
//! CRBA on talos_full_v2, hyq_no_sensors and ur5_robot (from the
//! pip-installed example-robot-data: set `TAUFORGE_ERD_ROBOTS` to its
//! `robots/` folder, or run `tests/oracle/run.sh` once so that
//! `tests/oracle/.venv` has it), beside the Pinocchio 4.1 figures measured on
//! this machine kind. Times are noisy: read the ratios within one run.
//!
//! Stable figures come from callgrind: `generator/benches/callgrind.sh`
//! runs `engine --loop ALGO ROBOT N` under valgrind, counting only the
//! `call_loop` function, and prints instructions per call.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;
use tauforge::engine::crba::crba;
use tauforge::engine::rnea::rnea;
use tauforge::engine::Data;
use tauforge::model::urdf::{load, LoadOptions};
use tauforge::model::{JointKind, Model};

/// (name, path under robots/, floating, Pinocchio RNEA ns, instr, CRBA ns, instr)
const ROBOTS: &[(&str, &str, bool, f64, f64, f64, f64)] = &[
    (
        "talos_full_v2",
        "talos_data/robots/talos_full_v2.urdf",
        true,
        6650.0,
        44230.0,
        4280.0,
        59871.0,
    ),
    (
        "hyq_no_sensors",
        "hyq_description/robots/hyq_no_sensors.urdf",
        true,
        1760.0,
        12872.0,
        870.0,
        12318.0,
    ),
    (
        "ur5_robot",
        "ur_description/urdf/ur5_robot.urdf",
        false,
        840.0,
        5966.0,
        410.0,
        5677.0,
    ),
];

fn robots_dir() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("TAUFORGE_ERD_ROBOTS") {
        return Some(PathBuf::from(p));
    }
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/oracle/.venv/lib");
    for entry in std::fs::read_dir(venv).ok()?.flatten() {
        let p = entry
            .path()
            .join("site-packages/cmeel.prefix/share/example-robot-data/robots");
        if p.is_dir() {
            return Some(p);
        }
    }
    None
}

/// Deterministic pseudo-random inputs (xorshift), no dependency needed.
fn inputs(model: &Model, n: usize) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let mut s: u64 = 0x9E3779B97F4A7C15;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    (0..n)
        .map(|_| {
            let mut q: Vec<f64> = (0..model.nq).map(|_| next()).collect();
            for b in &model.bodies {
                if b.kind == JointKind::FreeFlyer {
                    let quat = &mut q[b.idx_q + 3..b.idx_q + 7];
                    let n = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
                    quat.iter_mut().for_each(|x| *x /= n);
                }
            }
            let v = (0..model.nv).map(|_| next()).collect();
            let a = (0..model.nv).map(|_| next()).collect();
            (q, v, a)
        })
        .collect()
}

#[inline(never)]
fn call_loop(algo: &str, model: &Model, data: &mut Data<f64>, xs: &[(Vec<f64>, Vec<f64>, Vec<f64>)], n: usize) {
    for k in 0..n {
        let (q, v, a) = &xs[k % xs.len()];
        if algo == "rnea" {
            black_box(rnea(model, data, black_box(q), black_box(v), black_box(a)));
        } else {
            black_box(crba(model, data, black_box(q)));
        }
    }
}

fn time_ns(algo: &str, model: &Model, data: &mut Data<f64>, xs: &[(Vec<f64>, Vec<f64>, Vec<f64>)]) -> f64 {
    let n = 2000;
    call_loop(algo, model, data, xs, n);
    let mut best = Vec::new();
    for _ in 0..15 {
        let t = Instant::now();
        call_loop(algo, model, data, xs, n);
        best.push(t.elapsed().as_nanos() as f64 / n as f64);
    }
    best.sort_by(|a, b| a.total_cmp(b));
    best[best.len() / 2]
}

fn load_robot(dir: &std::path::Path, rel: &str, floating: bool) -> Model {
    let opts = LoadOptions {
        floating_base: floating,
        ..LoadOptions::default()
    };
    match load(dir.join(rel), &opts) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1)
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(dir) = robots_dir() else {
        eprintln!("engine bench: example-robot-data not found; set TAUFORGE_ERD_ROBOTS or run tests/oracle/run.sh");
        return;
    };
    if let Some(i) = args.iter().position(|a| a == "--loop") {
        // callgrind mode: engine --loop ALGO ROBOT N
        let algo = args.get(i + 1).map(String::as_str).unwrap_or("rnea");
        let robot = args.get(i + 2).map(String::as_str).unwrap_or("talos_full_v2");
        let n: usize = args.get(i + 3).and_then(|s| s.parse().ok()).unwrap_or(1000);
        let Some(&(_, rel, floating, ..)) = ROBOTS.iter().find(|r| r.0 == robot) else {
            eprintln!("unknown robot {robot}");
            std::process::exit(2)
        };
        let model = load_robot(&dir, rel, floating);
        let mut data = Data::<f64>::new(&model);
        let xs = inputs(&model, 64);
        call_loop(algo, &model, &mut data, &xs, n);
        return;
    }
    println!(
        "{:<16} {:>4} {:>10} {:>10} {:>7} {:>10} {:>10} {:>7}",
        "robot", "nv", "RNEA ns", "pin ns", "ratio", "CRBA ns", "pin ns", "ratio"
    );
    for &(name, rel, floating, p_rnea, _, p_crba, _) in ROBOTS {
        let model = load_robot(&dir, rel, floating);
        let mut data = Data::<f64>::new(&model);
        let xs = inputs(&model, 64);
        let r = time_ns("rnea", &model, &mut data, &xs);
        let c = time_ns("crba", &model, &mut data, &xs);
        println!(
            "{:<16} {:>4} {:>10.0} {:>10.0} {:>7.2} {:>10.0} {:>10.0} {:>7.2}",
            name,
            model.nv,
            r,
            p_rnea,
            r / p_rnea,
            c,
            p_crba,
            c / p_crba
        );
    }
    println!("(pin ns: Pinocchio 4.1, g++ -O3, same machine kind; compare ratios, not absolute times across runs)");
}
