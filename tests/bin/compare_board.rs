//! Compares a board's output (targets/README.md, format version 2; 1 is
//! read too) with the tauforge engine run on the host on the same inputs, in
//! the same scalar type: bit for bit, except the sign of an exact zero; a
//! NaN or inf output from finite inputs fails (`tauforge::verify::Tally`),
//! NaN payloads may differ only in the controller's injected-fault inputs. The `controller_*` lines are checked against the
//! engine-side law (`tauforge::control::law::EngineController`) on the
//! schedule designed from the config, statuses included.
//!
//! `compare-board CONFIG.toml|URDF BOARD.txt`: exits 0 when equivalent, 1
//! otherwise, and prints the per-function table. A board that ran the
//! controller needs the TOML config it was generated from.

use std::collections::BTreeMap;
use std::process::ExitCode;
use tauforge::control::law::EngineController;
use tauforge::engine::centroidal::centroidal_momentum_matrix;
use tauforge::engine::com::center_of_mass;
use tauforge::engine::crba::crba;
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::rnea::{generalized_gravity, nonlinear_effects, rnea};
use tauforge::engine::{Data, Scalar};
use tauforge::model::urdf::{load, LoadOptions};
use tauforge::model::Model;
use tauforge::verify::{inputs, Bits, Tally};
use tauforge::Config;
use tauforge_runtime::control::Status;

/// One parsed board run.
struct Board {
    scalar: String,
    nq: usize,
    nv: usize,
    samples: usize,
    frames: Vec<String>,
    /// Controller calls (header `controller=`; 0 in version 1).
    controller: usize,
    lines: BTreeMap<(String, usize), Vec<u64>>,
}

fn parse(text: &str) -> Result<Board, String> {
    let mut lines = text.lines();
    let header = lines.next().ok_or("empty board output")?;
    let mut words = header.split(' ');
    if words.next() != Some("tauforge-board") || !matches!(words.next(), Some("1" | "2")) {
        return Err(format!("not a version-1 or -2 board output: {header}"));
    }
    let mut kv = BTreeMap::new();
    for w in words {
        if let Some((k, v)) = w.split_once('=') {
            kv.insert(k.to_string(), v.to_string());
        }
    }
    let get = |k: &str| kv.get(k).cloned().ok_or(format!("header has no {k}="));
    let num = |k: &str| get(k)?.parse::<usize>().map_err(|e| format!("{k}: {e}"));
    let mut board = Board {
        scalar: get("scalar")?,
        nq: num("nq")?,
        nv: num("nv")?,
        samples: num("samples")?,
        frames: get("frames")?
            .split(',')
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect(),
        controller: if kv.contains_key("controller") {
            num("controller")?
        } else {
            0
        },
        lines: BTreeMap::new(),
    };
    let mut done = false;
    for line in lines {
        if line == "done" {
            done = true;
            break;
        }
        let mut w = line.split(' ');
        let name = w.next().ok_or("empty line")?.to_string();
        let k: usize = w
            .next()
            .ok_or(format!("{name}: no sample"))?
            .parse()
            .map_err(|e| format!("{name}: {e}"))?;
        let bits: Result<Vec<u64>, _> = w.map(|h| u64::from_str_radix(h, 16)).collect();
        board
            .lines
            .insert((name.clone(), k), bits.map_err(|e| format!("{name} {k}: {e}"))?);
    }
    if !done {
        return Err("board output does not end with `done`".into());
    }
    Ok(board)
}

trait FromBits: Scalar + Bits + tauforge_runtime::control::Real + inputs::Draw {
    fn from_bits64(b: u64) -> Self;
}
impl FromBits for f32 {
    fn from_bits64(b: u64) -> Self {
        f32::from_bits(b as u32)
    }
}
impl FromBits for f64 {
    fn from_bits64(b: u64) -> Self {
        f64::from_bits(b)
    }
}

fn compare<T: FromBits>(model: &Model, board: &Board) -> Result<Tally, String> {
    let mut tally = Tally::default();
    let mut data = Data::<T>::new(model);
    let floating = model.nq == model.nv + 1;
    let mut rng = inputs::XorShift64::new(inputs::SEED);
    let frames: Vec<usize> = board
        .frames
        .iter()
        .map(|n| model.frame_id(n).ok_or(format!("board frame {n} not in the model")))
        .collect::<Result<_, _>>()?;
    for k in 0..board.samples {
        let (mut q, mut v, mut a) = (
            vec![T::zero(); model.nq],
            vec![T::zero(); model.nv],
            vec![T::zero(); model.nv],
        );
        T::fill(&mut rng, floating, &mut q, &mut v, &mut a);
        let line = |name: &str| -> Result<Vec<T>, String> {
            board
                .lines
                .get(&(name.to_string(), k))
                .map(|b| b.iter().map(|x| T::from_bits64(*x)).collect())
                .ok_or(format!("board output has no `{name} {k}` line"))
        };
        // The board made its inputs itself: they must be ours, exactly.
        tally.compare("inputs q", k, &line("q")?, &q);
        tally.compare("inputs v", k, &line("v")?, &v);
        tally.compare("inputs a", k, &line("a")?, &a);
        tally.compare(
            "inverse_dynamics",
            k,
            &line("inverse_dynamics")?,
            rnea(model, &mut data, &q, &v, &a),
        );
        tally.compare(
            "nonlinear_effects",
            k,
            &line("nonlinear_effects")?,
            nonlinear_effects(model, &mut data, &q, &v),
        );
        tally.compare(
            "gravity",
            k,
            &line("gravity")?,
            generalized_gravity(model, &mut data, &q),
        );
        tally.compare("mass_matrix", k, &line("mass_matrix")?, crba(model, &mut data, &q));
        tally.compare(
            "center_of_mass",
            k,
            &line("center_of_mass")?,
            &center_of_mass(model, &mut data, &q),
        );
        tally.compare(
            "centroidal_momentum_matrix",
            k,
            &line("centroidal_momentum_matrix")?,
            centroidal_momentum_matrix(model, &mut data, &q),
        );
        forward_kinematics(model, &mut data, &q);
        for (name, &f) in board.frames.iter().zip(&frames) {
            let x = frame_placement(model, &data, f);
            let mut want: Vec<T> = x.rot.iter().flatten().copied().collect();
            want.extend_from_slice(&x.trans);
            tally.compare(
                &format!("frame_placement_{name}"),
                k,
                &line(&format!("frame_placement_{name}"))?,
                &want,
            );
        }
    }
    Ok(tally)
}

/// The board's `controller_*` lines against the engine-side law on the same
/// inputs (made from the engine's entries, as the board makes them from its
/// `controller::TABLE`, which equals them bit for bit).
fn compare_controller<T: FromBits>(
    model: &Model,
    engine: &EngineController<T>,
    board: &Board,
    tally: &mut Tally,
) -> Result<BTreeMap<u64, usize>, String> {
    let floating = model.nq == model.nv + 1;
    let n_entries = engine.entries.len();
    let calls = inputs::controller_calls(n_entries);
    if board.controller != calls {
        return Err(format!(
            "board made {} controller calls, the designed table ({n_entries} entries) gives {calls}",
            board.controller
        ));
    }
    let nu = engine.effort_limit.len();
    let mut rng = inputs::XorShift64::new(inputs::CONTROLLER_SEED);
    let mut statuses = BTreeMap::new();
    for k in 0..calls {
        let (e, kind, fault) = inputs::controller_case(k, n_entries);
        let entry = &engine.entries[e];
        let (mut lo, mut hi) = (entry.schedule, entry.schedule);
        for x in engine.entries.iter().filter(|x| x.set == entry.set) {
            if x.schedule < lo {
                lo = x.schedule;
            }
            if x.schedule > hi {
                hi = x.schedule;
            }
        }
        let (mut q, mut v) = (vec![T::zero(); model.nq], vec![T::zero(); model.nv]);
        let mut sched = T::controller_state(
            &mut rng,
            floating,
            kind,
            &entry.q0,
            entry.schedule,
            lo,
            hi,
            &mut q,
            &mut v,
        );
        let mut set = entry.set;
        if let Some(f) = fault {
            T::controller_fault(f, &mut q, &mut v, &mut sched, &mut set);
        }
        let mut tau = vec![T::zero(); nu];
        let status: u64 = match engine.step(set, sched, &q, &v, &mut tau) {
            Ok(Status::Ok) => 0,
            Ok(Status::Saturated) => 1,
            Ok(Status::SafeTorqueOffInput) => 2,
            Ok(Status::SafeTorqueOffOutput) => 3,
            Err(_) => 4,
        };
        let raw = |name: &str| -> Result<&Vec<u64>, String> {
            board
                .lines
                .get(&(name.to_string(), k))
                .ok_or(format!("board output has no `{name} {k}` line"))
        };
        let line =
            |name: &str| -> Result<Vec<T>, String> { Ok(raw(name)?.iter().map(|x| T::from_bits64(*x)).collect()) };
        // The fault cases put a NaN or an infinity in the inputs on purpose;
        // the torques stay finite (safe torque off), so they are compared
        // strictly either way.
        if fault.is_some() {
            tally.compare_bad_input("controller inputs q", k, &line("controller_q")?, &q);
            tally.compare_bad_input("controller inputs v", k, &line("controller_v")?, &v);
            tally.compare_bad_input("controller inputs schedule", k, &line("controller_schedule")?, &[sched]);
        } else {
            tally.compare("controller inputs q", k, &line("controller_q")?, &q);
            tally.compare("controller inputs v", k, &line("controller_v")?, &v);
            tally.compare("controller inputs schedule", k, &line("controller_schedule")?, &[sched]);
        }
        // Set and status code, compared as exact small integers.
        let got: Vec<f64> = raw("controller_status")?.iter().map(|&x| x as f64).collect();
        tally.compare("controller set+status", k, &got, &[set as f64, status as f64]);
        tally.compare("controller::step", k, &line("controller_step")?, &tau);
        *statuses.entry(status).or_default() += 1;
    }
    Ok(statuses)
}

/// Everything, and the controller's status codes seen (0 Ok, 1 Saturated,
/// 2/3 safe torque off on input/output, 4 error).
fn compare_all<T: FromBits>(
    model: &Model,
    board: &Board,
    config: &Config,
) -> Result<(Tally, BTreeMap<u64, usize>), String> {
    let mut tally = compare::<T>(model, board)?;
    let mut statuses = BTreeMap::new();
    if board.controller > 0 {
        let designed = config
            .design_controller(model)
            .map_err(|e| e.to_string())?
            .ok_or("the board ran a controller but the config has no [controller] table (pass the TOML config)")?;
        let engine = EngineController::<T>::new(model, &designed.schedule);
        statuses = compare_controller(model, &engine, board, &mut tally)?;
    }
    Ok((tally, statuses))
}

fn run(args: &[String]) -> Result<(), String> {
    let [input, board_file] = args else {
        return Err("usage: compare-board CONFIG.toml|URDF BOARD.txt".into());
    };
    let text = std::fs::read_to_string(board_file).map_err(|e| format!("{board_file}: {e}"))?;
    let board = parse(&text).map_err(|e| format!("{board_file}: {e}"))?;
    let config = Config::from_input(std::path::Path::new(input)).map_err(|e| e.to_string())?;
    let model = if input.ends_with(".toml") {
        config.load_model().map_err(|e| e.to_string())?
    } else {
        load(input, &LoadOptions::default()).map_err(|e| e.to_string())?
    };
    if (model.nq, model.nv) != (board.nq, board.nv) {
        return Err(format!(
            "board nq/nv {}/{} but the model has {}/{}",
            board.nq, board.nv, model.nq, model.nv
        ));
    }
    let (tally, statuses) = match board.scalar.as_str() {
        "f32" => compare_all::<f32>(&model, &board, &config)?,
        "f64" => compare_all::<f64>(&model, &board, &config)?,
        s => return Err(format!("unknown scalar {s}")),
    };
    println!(
        "{board_file}: board vs engine, scalar {}, {} samples",
        board.scalar, board.samples
    );
    print!("{}", tally.report());
    if board.controller > 0 {
        let values = tally.counts.get("controller::step").map_or(0, |c| c.values);
        println!(
            "controller: {} calls, {values} torque values compared, statuses {:?} (0 Ok, 1 Saturated, 2 SafeTorqueOffInput, 3 SafeTorqueOffOutput, 4 Err)",
            board.controller, statuses
        );
    }
    tally.check()
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
