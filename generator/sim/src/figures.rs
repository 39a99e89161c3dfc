//! Stick-figure pictures of the reduced modes (lecture 6, slides "1st
//! singular vector" and "2nd 3rd 4th 5th"): the poses `θ₀ ⊞ (±α·Ū_i)`,
//! drawn as lines between the world origins of each body and its parent
//! (forward kinematics), front view (`y` right, `z` up, seen from `+x`) and
//! side view (`x` right, `z` up, seen from `−y`), side by side.
//! The nominal pose is grey, `+α` red, `−α` blue, the ground `z = 0` a thin
//! line. Both displaced poses are projected back onto the contact manifold
//! as the [`tauforge::reduce::stiffness`] samples are, so the soles stay where they
//! are and only the constraint-consistent motion of the mode shows.

use std::io::Write;
use std::path::{Path, PathBuf};
use tauforge::engine::contact::Contact;
use tauforge::engine::data::Data;
use tauforge::engine::kinematics::{forward_kinematics, frame_placement};
use tauforge::engine::spatial::Se3;
use tauforge::model::Model;
use tauforge::reduce::reduction::Reduction;
use tauforge::reduce::stiffness::{hold_contacts, StiffnessOptions};
use tauforge::reduce::ReduceError;

/// Width of one view (pixels).
pub const PANEL_W: usize = 320;
/// Height of the picture (pixels).
pub const PANEL_H: usize = 480;
const MARGIN: f64 = 16.0;
/// Colour of the nominal pose.
pub const GREY: [u8; 3] = [150, 150, 150];
/// Colour of `+α`.
pub const RED: [u8; 3] = [210, 30, 30];
/// Colour of `−α`.
pub const BLUE: [u8; 3] = [30, 60, 210];

/// The poses `θ₀ ⊞ (±α·Ū_mode)` with the contacts held (`mode` is 0-based,
/// `< k`).
pub fn mode_poses(
    model: &Model,
    red: &Reduction,
    contacts: &[Contact],
    mode: usize,
    alpha: f64,
) -> Result<[Vec<f64>; 2], ReduceError> {
    if mode >= red.k {
        return Err(ReduceError::BadDimension {
            k: mode + 1,
            rank: red.k,
        });
    }
    if !(alpha > 0.0 && alpha <= 1.0) {
        return Err(ReduceError::InvalidArgument(format!(
            "mode amplitude {alpha} must be in (0, 1]"
        )));
    }
    let mut data = Data::<f64>::new(model);
    forward_kinematics(model, &mut data, &red.q0);
    let mut targets: Vec<Se3<f64>> = Vec::new();
    for c in contacts {
        if c.frame() >= model.frames.len() {
            return Err(ReduceError::InvalidArgument(format!(
                "contact frame {} out of range",
                c.frame()
            )));
        }
        targets.push(frame_placement(model, &data, c.frame()));
    }
    let opts = StiffnessOptions {
        max_iterations: 50,
        contact_tol: 1e-10,
        ..Default::default()
    };
    let mut out = [Vec::new(), Vec::new()];
    for (slot, sign) in out.iter_mut().zip([1.0, -1.0]) {
        let d = red.u_bar.column(mode) * (sign * alpha);
        let mut q = vec![0.0; model.nq];
        tauforge_runtime::control::integrate_chart(&red.layout, &red.q0, d.as_slice(), &mut q)
            .map_err(|e| ReduceError::InvalidArgument(format!("q0 ⊞ Δθ: {e}")))?;
        let (q, err, iterations) = hold_contacts(model, &mut data, q, contacts, &targets, &opts);
        if !(err <= opts.contact_tol) {
            return Err(ReduceError::ContactProjection {
                pose: mode,
                residual: err,
                iterations,
            });
        }
        *slot = q;
    }
    Ok(out)
}

/// Segments `(parent origin, body origin)` in world coordinates at `q`.
fn segments(model: &Model, data: &mut Data<f64>, q: &[f64]) -> Vec<([f64; 3], [f64; 3])> {
    forward_kinematics(model, data, q);
    model
        .bodies
        .iter()
        .enumerate()
        .filter_map(|(i, b)| b.parent.map(|p| (data.o_m_i[p].trans, data.o_m_i[i].trans)))
        .collect()
}

fn draw_line(px: &mut [u8], w: usize, h: usize, a: (f64, f64), b: (f64, f64), c: [u8; 3]) {
    let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
    for s in 0..=n {
        let t = s as f64 / n as f64;
        let x = a.0 + (b.0 - a.0) * t;
        let y = a.1 + (b.1 - a.1) * t;
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let xi = x.floor() as i64 + dx;
            let yi = y.floor() as i64 + dy;
            if xi >= 0 && yi >= 0 && (xi as usize) < w && (yi as usize) < h {
                let o = 3 * (yi as usize * w + xi as usize);
                px[o..o + 3].copy_from_slice(&c);
            }
        }
    }
}

/// Renders `poses` (drawn in order, each with its colour) as an RGB image
/// `(width, height, pixels)`: front view left, side view right, one
/// common scale.
pub fn render(model: &Model, poses: &[(&[f64], [u8; 3])]) -> Result<(usize, usize, Vec<u8>), ReduceError> {
    let mut data = Data::<f64>::new(model);
    let mut all = Vec::new();
    for (q, c) in poses {
        tauforge::reduce::check_len("pose", q, model.nq)?;
        all.push((segments(model, &mut data, q), *c));
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for (segs, _) in &all {
        for (a, b) in segs {
            for p in [a, b] {
                for i in 0..3 {
                    lo[i] = lo[i].min(p[i]);
                    hi[i] = hi[i].max(p[i]);
                }
            }
        }
    }
    lo[2] = lo[2].min(0.0);
    hi[2] = hi[2].max(0.0);
    let span = |i: usize| (hi[i] - lo[i]).max(1e-3);
    let scale = ((PANEL_W as f64 - 2.0 * MARGIN) / span(0).max(span(1))).min((PANEL_H as f64 - 2.0 * MARGIN) / span(2));
    if !scale.is_finite() {
        return Err(ReduceError::Picture("no segments to draw".into()));
    }
    let w = 2 * PANEL_W;
    let h = PANEL_H;
    let mut px = vec![255u8; 3 * w * h];
    // Centre of each view's horizontal axis: y (front), x (side).
    let mid = |i: usize| 0.5 * (lo[i] + hi[i]);
    let to_px = |panel: usize, horiz: f64, axis: usize, z: f64| {
        (
            panel as f64 * PANEL_W as f64 + PANEL_W as f64 / 2.0 + (horiz - mid(axis)) * scale,
            PANEL_H as f64 - MARGIN - (z - lo[2]) * scale,
        )
    };
    for panel in 0..2 {
        let axis = if panel == 0 { 1 } else { 0 };
        let g0 = to_px(panel, lo[axis] - 0.1, axis, 0.0);
        let g1 = to_px(panel, hi[axis] + 0.1, axis, 0.0);
        draw_line(&mut px, w, h, g0, g1, [200, 200, 200]);
        // Panel separator.
        if panel == 1 {
            let x = PANEL_W as f64 - 1.0;
            draw_line(&mut px, w, h, (x, 0.0), (x, h as f64 - 1.0), [230, 230, 230]);
        }
        for (segs, c) in &all {
            for (a, b) in segs {
                let pa = to_px(panel, a[axis], axis, a[2]);
                let pb = to_px(panel, b[axis], axis, b[2]);
                draw_line(&mut px, w, h, pa, pb, *c);
            }
        }
    }
    Ok((w, h, px))
}

/// Writes the picture of mode `mode` (0-based) as a PNG to `out`.
pub fn write_mode_png<W: Write>(
    out: W,
    model: &Model,
    red: &Reduction,
    contacts: &[Contact],
    mode: usize,
    alpha: f64,
) -> Result<(), ReduceError> {
    let [plus, minus] = mode_poses(model, red, contacts, mode, alpha)?;
    let (w, h, px) = render(model, &[(&red.q0, GREY), (&plus, RED), (&minus, BLUE)])?;
    let pic = |e: png::EncodingError| ReduceError::Picture(e.to_string());
    let mut enc = png::Encoder::new(out, w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(pic)?;
    writer.write_image_data(&px).map_err(pic)?;
    writer.finish().map_err(pic)?;
    Ok(())
}

/// Writes `mode_1.png … mode_n.png` (`n = min(count, k)`) into `dir`;
/// returns the paths.
pub fn write_mode_pngs(
    dir: &Path,
    model: &Model,
    red: &Reduction,
    contacts: &[Contact],
    count: usize,
    alpha: f64,
) -> Result<Vec<PathBuf>, ReduceError> {
    std::fs::create_dir_all(dir).map_err(|e| ReduceError::Picture(format!("{}: {e}", dir.display())))?;
    let mut out = Vec::new();
    for i in 0..count.min(red.k) {
        let path = dir.join(format!("mode_{}.png", i + 1));
        let f = std::fs::File::create(&path).map_err(|e| ReduceError::Picture(format!("{}: {e}", path.display())))?;
        write_mode_png(std::io::BufWriter::new(f), model, red, contacts, i, alpha)?;
        out.push(path);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tauforge::control::linearize::{
        linearize, nominal_pose_on_ground, static_feedforward, Linearization, DEFAULT_EPSILON,
    };
    use tauforge::engine::contact::Contact;
    use tauforge::engine::data::Data;
    use tauforge::model::urdf::{load, LoadOptions};
    use tauforge::reduce::reduction::reduce;

    /// humanoid38 in double support: model, q0, contacts, τ0, linearization.
    fn setup() -> (Model, Vec<f64>, Vec<Contact>, Vec<f64>, Linearization) {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/robots/humanoid38.urdf");
        let model = load(path, &LoadOptions::default()).expect("humanoid38 loads");
        let l = model.frame_id("l_sole").expect("l_sole");
        let r = model.frame_id("r_sole").expect("r_sole");
        let q0 = nominal_pose_on_ground(&model, &vec![0.0; model.nq - 7], l, &[r])
            .unwrap()
            .q;
        let contacts = vec![Contact::Flat6D { frame: l }, Contact::Flat6D { frame: r }];
        let mut data = Data::<f64>::new(&model);
        let ff = static_feedforward(&model, &mut data, &q0, &contacts).unwrap();
        let tau0: Vec<f64> = ff.tau.iter().copied().collect();
        let v0 = vec![0.0; model.nv];
        let lin = linearize(&model, &mut data, &q0, &v0, &tau0, &contacts, DEFAULT_EPSILON).unwrap();
        (model, q0, contacts, tau0, lin)
    }

    #[test]
    fn figures_first_five_modes_humanoid38() {
        let (model, q0, contacts, _, lin) = setup();
        let red = reduce(&model, &q0, &lin, 5).unwrap();
        let dir = std::env::var_os("TAUFORGE_MODE_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| std::env::temp_dir().join("tauforge-reduce-modes"));
        let paths = write_mode_pngs(&dir, &model, &red, &contacts, 5, 0.3).unwrap();
        println!("mode pictures: {paths:?}");
        assert_eq!(paths.len(), 5);
        for (i, p) in paths.iter().enumerate() {
            let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(p).unwrap()));
            let mut reader = dec.read_info().unwrap();
            let mut img = vec![0; reader.output_buffer_size()];
            let info = reader.next_frame(&mut img).unwrap();
            assert_eq!((info.width as usize, info.height as usize), (2 * PANEL_W, PANEL_H));
            let count = |c: [u8; 3]| img.chunks(3).filter(|x| *x == c).count();
            let (r, b) = (count(RED), count(BLUE));
            println!("mode {}: {r} red, {b} blue pixels", i + 1);
            // Both displaced poses are visible (a mode moves the robot).
            assert!(r > 100 && b > 100, "mode {}: {r} red, {b} blue", i + 1);
        }
        // ± poses keep the soles and differ from θ₀.
        let [p, m] = mode_poses(&model, &red, &contacts, 0, 0.3).unwrap();
        let dp = red.delta(&p).unwrap();
        let dm = red.delta(&m).unwrap();
        assert!(dp.norm() > 0.2 && dm.norm() > 0.2);
        assert!(mode_poses(&model, &red, &contacts, 5, 0.3).is_err());
        assert!(mode_poses(&model, &red, &contacts, 0, -1.0).is_err());
    }
}
