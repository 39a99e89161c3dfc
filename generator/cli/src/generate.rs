//! `tauforge generate`: write a complete emitted crate.

use std::path::Path;
use std::time::{Duration, Instant};
use tauforge::config::Config;
use tauforge::emit::ScalarType;

/// The options of `generate`; each, when given, overrides the config.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// `--fixed-base`.
    pub fixed_base: bool,
    /// `--couple-mimic`.
    pub couple_mimic: bool,
    /// `--lenient`.
    pub lenient: bool,
    /// `--scalar`.
    pub scalar: Option<ScalarType>,
    /// `--frames`.
    pub frames: Vec<String>,
    /// `--name`.
    pub name: Option<String>,
}

/// The command line of `generate` as the figure captions name it: the
/// input and the options that change the design (not `--out`, so that
/// regenerating elsewhere writes the same figures).
fn command(input: &Path, over: &Overrides) -> String {
    let mut c = format!("tauforge generate {}", input.display());
    for (on, flag) in [
        (over.fixed_base, "--fixed-base"),
        (over.couple_mimic, "--couple-mimic"),
        (over.lenient, "--lenient"),
    ] {
        if on {
            c.push(' ');
            c.push_str(flag);
        }
    }
    if let Some(s) = over.scalar {
        c.push_str(&format!(" --scalar {}", s.as_str()));
    }
    c
}

/// Runs `generate`.
pub fn run(input: &Path, out: &Path, over: &Overrides) -> Result<(), Box<dyn std::error::Error>> {
    let mut cfg = Config::from_input(input)?;
    if over.fixed_base {
        cfg.fixed_base(true);
    }
    if over.couple_mimic {
        cfg.couple_mimic(true);
    }
    if over.lenient {
        cfg.lenient(true);
    }
    if let Some(s) = over.scalar {
        cfg.scalar(s);
    }
    let frames: Vec<&String> = over.frames.iter().filter(|f| !f.is_empty()).collect();
    if !frames.is_empty() {
        cfg.frames(frames.into_iter().cloned());
    }
    if let Some(name) = &over.name {
        cfg.name(name.clone());
    }
    let t0 = Instant::now();
    // A spinner on stderr for generations that take longer than a second
    // (hidden when stderr is not a terminal).
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_message(format!("tracing and emitting {}", cfg.urdf.display()));
    let handle = {
        let bar = bar.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs(1));
            if !bar.is_finished() {
                bar.enable_steady_tick(Duration::from_millis(120));
            }
        })
    };
    let result = cfg.write_crate(out).and_then(|g| {
        tauforge_sim::crate_figures::write_crate_figures(out, &g, &cfg.config_file(), &command(input, over))?;
        Ok(g)
    });
    let elapsed = t0.elapsed();
    bar.finish_and_clear();
    drop(handle); // the spinner thread only sleeps; no need to wait for it
    let g = result?;
    for w in g.model.warnings.iter().chain(&g.warnings) {
        eprintln!("warning: {w}");
    }
    eprintln!(
        "generated {} ({} / {}, nq {}, nv {}, {} frames) into {} in {:.2} s",
        g.name,
        g.model.name,
        cfg.scalar.as_str(),
        g.model.nq,
        g.model.nv,
        g.frames.len(),
        out.display(),
        elapsed.as_secs_f64()
    );
    for (f, c) in &g.op_counts {
        eprintln!("  {f:<34} {:>7} ops ({c})", c.total());
    }
    if let Some(c) = &g.controller {
        let s = &c.schedule;
        eprintln!(
            "controller: {} entries over {} contact set(s), designed in {:.2} s (wall, {} threads); controller.json and heatmaps/ written",
            s.entries.len(),
            s.sets.len(),
            s.seconds,
            rayon::current_num_threads()
        );
        for e in &s.entries {
            let d = &e.design;
            eprintln!(
                "  {:<16} [{}] s={:<6} rank {:>3}, Riccati residual {:.1e}, max Re λ {:.3}, fastest pole {:.1} rad/s, ρ(dt) {:.6}, cond(A) over nonzero σ {:.1e} → {:.1e} (projection), |τ0| {:.1} N·m, {:.2} s",
                e.pose,
                s.sets[e.set],
                e.schedule,
                d.realization.rank,
                d.riccati_residual,
                d.closed_loop_max_real,
                d.fastest_pole,
                d.sampled_spectral_radius.unwrap_or(f64::NAN),
                d.cond_a_unprojected.1,
                d.cond_a_projected.1,
                e.tau0.iter().fold(0.0f64, |m, x| m.max(x.abs())),
                e.seconds
            );
            for c in &e.nominal.corrections {
                eprintln!(
                    "    IK correction {:<20} {:+.3e} rad{}",
                    c.name,
                    c.delta,
                    if c.within_limits {
                        ""
                    } else {
                        " (OUTSIDE its URDF limits)"
                    }
                );
            }
            for c in &d.cop {
                eprintln!(
                    "    CoP {:<16} ({:+.4}, {:+.4}) m, fz {:.1} N, margin {:+.4} m{}",
                    g.model.frames[c.frame].name,
                    c.cop[0],
                    c.cop[1],
                    c.fz,
                    c.margin,
                    if c.inside && c.unilateral {
                        ""
                    } else {
                        " — OUTSIDE the sole or pulling: not a physical equilibrium"
                    }
                );
            }
        }
        let nu = g.model.nv - 6;
        // Multiply-adds of the full LQR tick past the chart: K·x (NU × 2NV), τ₀ −.
        let full_ops = 2 * nu * 2 * g.model.nv + nu;
        for d in &c.reduced {
            let red = &d.controller.reduction;
            let e = tauforge_runtime_gains(&g.model, d, &s.effort_limit);
            eprintln!(
                "reduced {:<8} k = {} about \"{}\": kinetic-energy share {:.4}, 1/σ of the kept modes {:?}, Ĝ fit residual {:.1e} ({} poses, settled after {:?}), ρ of the full robot {:.6} (full LQR {}), {} ops/tick vs {} for the full LQR tick",
                d.name,
                red.k,
                d.pose,
                red.ke_share,
                red.m_hat.diagonal().iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>(),
                d.controller.stiffness.residual_rel,
                d.controller.stiffness.poses,
                d.controller.stiffness.settled_after,
                d.full_spectral_radius,
                d.full_lqr_spectral_radius.map(|x| format!("{x:.6}")).unwrap_or_else(|| "-".into()),
                e,
                full_ops
            );
        }
    }
    Ok(())
}

fn tauforge_runtime_gains(
    model: &tauforge::model::Model,
    d: &tauforge::reduce::design::ReducedDesign,
    effort: &[f64],
) -> usize {
    tauforge::reduce::law::EngineReduced::<f64>::new(model, &d.controller, d.options.joint_pd, effort)
        .gains()
        .ops_per_tick()
}
