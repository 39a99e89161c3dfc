//! Stick-figure pictures of the reduced modes (lecture 6, slides "1st
//! singular vector" and "2nd 3rd 4th 5th"): the poses `θ₀ ⊞ (±α·Ū_i)`,
//! drawn as lines between the world origins of each body and its parent
//! (forward kinematics), front view (`y` right, `z` up, seen from `+x`) and
//! side view (`x` right, `z` up, seen from `−y`), side by side.
//! The nominal pose is grey, `+α` red, `−α` blue dashes (so that red shows
//! where the two coincide, as the side view of a mode that swings the arms
//! in opposition does), the ground `z = 0` a thin line. Both displaced poses are projected back onto the contact manifold
//! as the [`tauforge::reduce::stiffness`] samples are, so the soles stay where they
//! are and only the constraint-consistent motion of the mode shows.
//!
//! Drawn with `plotters` ([`crate::plots`] has the shared pieces): each
//! view has axes in metres on one common scale (equal in both directions
//! and both views), a title, a legend of the poses under the views and
//! a caption line naming the command that made the figure.

use crate::plots::{self, draw_error, legend_row, text, Area, Dash, Rgb, FONT, TITLE_H};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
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

/// Width of one view of a mode figure (pixels).
pub const PANEL_W: usize = 360;
/// Height of one view of a mode figure (pixels).
pub const PANEL_H: usize = 480;
/// Size of one view in a frame strip ([`strip`]).
pub const STRIP_PANEL: (usize, usize) = (260, 400);
/// Height of the legend row under the views (pixels).
pub const LEGEND_H: usize = 26;
/// Space around the plot box of a view (pixels).
const MARGIN: u32 = 8;
/// Height of a view's own title (pixels).
const SUBTITLE_H: u32 = 20;
/// Label area left of (z axis) and under (horizontal axis) a view.
const Y_LABELS: u32 = 54;
const X_LABELS: u32 = 40;
/// Free space around the figure in each view (m).
const PAD: f64 = 0.05;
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

/// One pose to draw: configuration, colour, legend entry.
#[derive(Clone, Copy, Debug)]
pub struct Pose<'a> {
    /// The configuration (NQ).
    pub q: &'a [f64],
    /// Line colour.
    pub colour: [u8; 3],
    /// Line pattern (a dashed pose lets one drawn before it show where
    /// the two coincide).
    pub dash: Dash,
    /// Legend entry (a legend is drawn when there is more than one pose).
    pub label: &'a str,
}

/// World-frame bounding box `(lo, hi)` of the segments of `qs`, the
/// ground `z = 0` included.
pub fn bounds(model: &Model, qs: &[&[f64]]) -> Result<([f64; 3], [f64; 3]), ReduceError> {
    let mut data = Data::<f64>::new(model);
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for q in qs {
        tauforge::reduce::check_len("pose", q, model.nq)?;
        for (a, b) in segments(model, &mut data, q) {
            for p in [a, b] {
                for i in 0..3 {
                    lo[i] = lo[i].min(p[i]);
                    hi[i] = hi[i].max(p[i]);
                }
            }
        }
    }
    if !(lo.iter().chain(&hi).all(|x| x.is_finite())) {
        return Err(ReduceError::Picture("no segments to draw".into()));
    }
    lo[2] = lo[2].min(0.0);
    hi[2] = hi[2].max(0.0);
    Ok((lo, hi))
}

/// The plot box of a `pw`×`ph` view (pixels): what the chart's margins,
/// title and label areas leave.
fn plot_box((pw, ph): (usize, usize)) -> (f64, f64) {
    (
        pw as f64 - 2.0 * MARGIN as f64 - Y_LABELS as f64,
        ph as f64 - 2.0 * MARGIN as f64 - X_LABELS as f64 - SUBTITLE_H as f64,
    )
}

/// Shown ranges `(horizontal of the front view, of the side view, z)` for
/// `bounds` in views of `panel` pixels: one scale (pixels per metre) in
/// both directions and both views, the figure centred, the ground at the
/// bottom.
fn view_ranges((lo, hi): ([f64; 3], [f64; 3]), panel: (usize, usize)) -> Result<[(f64, f64); 3], ReduceError> {
    let (bw, bh) = plot_box(panel);
    let span = |i: usize| (hi[i] - lo[i]).max(1e-3) + 2.0 * PAD;
    let scale = (bw / span(0).max(span(1))).min(bh / span(2));
    if !(scale.is_finite() && scale > 0.0 && bw > 0.0 && bh > 0.0) {
        return Err(ReduceError::Picture("no room to draw".into()));
    }
    let around = |i: usize| {
        let mid = 0.5 * (lo[i] + hi[i]);
        (mid - 0.5 * bw / scale, mid + 0.5 * bw / scale)
    };
    let z0 = lo[2] - PAD;
    Ok([around(1), around(0), (z0, z0 + bh / scale)])
}

/// Draws one view into `area`: `axis` (1: y, front; 0: x, side) against z.
fn view(
    area: &Area<'_>,
    all: &[(Vec<([f64; 3], [f64; 3])>, [u8; 3], Dash)],
    axis: usize,
    ranges: [(f64, f64); 3],
    title: &str,
) -> Result<(), String> {
    let (h0, h1) = if axis == 1 { ranges[0] } else { ranges[1] };
    let (z0, z1) = ranges[2];
    let (sub, body) = area.split_vertically(SUBTITLE_H as i32);
    let (w, _) = sub.dim_in_pixel();
    sub.draw_text(
        title,
        &text(14, BLACK, HPos::Center, VPos::Center),
        (
            (MARGIN + Y_LABELS) as i32 + (w - MARGIN * 2 - Y_LABELS) as i32 / 2,
            SUBTITLE_H as i32 / 2 + 2,
        ),
    )
    .map_err(draw_error)?;
    let mut chart = ChartBuilder::on(&body)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(h0..h1, z0..z1)
        .map_err(draw_error)?;
    let (fx, fz) = (plots::tick_formatter(h1 - h0, 6), plots::tick_formatter(z1 - z0, 8));
    chart
        .configure_mesh()
        .x_desc(if axis == 1 { "y (m)" } else { "x (m)" })
        .y_desc("z (m)")
        .x_label_formatter(&fx)
        .y_label_formatter(&fz)
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 12))
        .x_labels(6)
        .y_labels(8)
        .bold_line_style(RGBColor(232, 232, 232))
        .light_line_style(RGBColor(247, 247, 247))
        .draw()
        .map_err(draw_error)?;
    // The ground z = 0.
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(h0, 0.0), (h1, 0.0)],
            ShapeStyle::from(&RGBColor(170, 170, 170)).stroke_width(1),
        )))
        .map_err(draw_error)?;
    for (segs, c, dash) in all {
        let style = ShapeStyle::from(&RGBColor(c[0], c[1], c[2])).stroke_width(2);
        for (a, b) in segs {
            let pts = [(a[axis], a[2]), (b[axis], b[2])];
            match dash {
                Dash::Solid => chart.draw_series(std::iter::once(PathElement::new(pts, style))),
                _ => chart.draw_series(std::iter::once(DashedPathElement::new(pts, 6, 4, style))),
            }
            .map_err(draw_error)?;
        }
    }
    Ok(())
}

/// Renders `poses` (drawn in order) as front view (left) and side view
/// (right), each `panel` pixels, under `title`, on the scale of `bounds`
/// (`None`: the poses' own, see [`bounds`]); a legend row under the views
/// when there is more than one pose.
pub fn render_with(
    model: &Model,
    poses: &[Pose<'_>],
    title: &str,
    bounds_: Option<([f64; 3], [f64; 3])>,
    panel: (usize, usize),
) -> Result<Rgb, ReduceError> {
    let qs: Vec<&[f64]> = poses.iter().map(|p| p.q).collect();
    let b = match bounds_ {
        Some(b) => b,
        None => bounds(model, &qs)?,
    };
    let ranges = view_ranges(b, panel)?;
    let mut data = Data::<f64>::new(model);
    let mut all = Vec::new();
    for p in poses {
        tauforge::reduce::check_len("pose", p.q, model.nq)?;
        all.push((segments(model, &mut data, p.q), p.colour, p.dash));
    }
    let legend = poses.len() > 1;
    let (pw, ph) = panel;
    let h = TITLE_H + ph + if legend { LEGEND_H } else { 0 };
    plots::draw(2 * pw, h, |root| {
        root.fill(&WHITE).map_err(draw_error)?;
        let (top, rest) = root.split_vertically(TITLE_H as i32);
        top.draw_text(
            title,
            &text(16, BLACK, HPos::Center, VPos::Center),
            (pw as i32, TITLE_H as i32 / 2),
        )
        .map_err(draw_error)?;
        let (views, leg) = rest.split_vertically(ph as i32);
        let (front, side) = views.split_horizontally(pw as i32);
        view(&front, &all, 1, ranges, "front view (from +x)")?;
        view(&side, &all, 0, ranges, "side view (from −y)")?;
        if legend {
            let entries: Vec<(&str, [u8; 3], Dash)> = poses.iter().map(|p| (p.label, p.colour, p.dash)).collect();
            legend_row(&leg, &entries)?;
        }
        Ok(())
    })
    .map_err(ReduceError::Picture)
}

/// [`render_with`] at the mode-figure size ([`PANEL_W`] × [`PANEL_H`] per
/// view), on the poses' own scale.
pub fn render(model: &Model, poses: &[Pose<'_>], title: &str) -> Result<Rgb, ReduceError> {
    render_with(model, poses, title, None, (PANEL_W, PANEL_H))
}

/// Subscript digits of `n` (`12` → `₁₂`).
fn subscript(n: usize) -> String {
    n.to_string()
        .chars()
        .map(|c| char::from_u32(0x2080 + c.to_digit(10).unwrap_or(0)).unwrap_or(c))
        .collect()
}

/// The picture of mode `mode` (0-based) of the reduced controller `name`,
/// with the caption line `command — reduced NAME, mode i`.
pub fn mode_picture(
    model: &Model,
    red: &Reduction,
    contacts: &[Contact],
    mode: usize,
    alpha: f64,
    name: &str,
    command: &str,
) -> Result<Rgb, ReduceError> {
    let [plus, minus] = mode_poses(model, red, contacts, mode, alpha)?;
    let i = subscript(mode + 1);
    let (lp, lm) = (format!("θ₀ + α·Ū{i}"), format!("θ₀ − α·Ū{i}"));
    let poses = [
        Pose {
            q: &red.q0,
            colour: GREY,
            dash: Dash::Solid,
            label: "θ₀ (nominal)",
        },
        Pose {
            q: &plus,
            colour: RED,
            dash: Dash::Solid,
            label: &lp,
        },
        Pose {
            q: &minus,
            colour: BLUE,
            dash: Dash::Short,
            label: &lm,
        },
    ];
    let title = format!(
        "reduced {name}: mode {} of {}, θ₀ ± α·Ū{i}, α = {alpha}, contacts held",
        mode + 1,
        red.k
    );
    let img = render(model, &poses, &title)?;
    plots::captioned(&img, &format!("{command} — reduced {name}, mode {}", mode + 1)).map_err(ReduceError::Picture)
}

/// Writes the picture of mode `mode` (0-based, see [`mode_picture`]) as a
/// PNG to `out`.
pub fn write_mode_png<W: Write>(
    out: W,
    model: &Model,
    red: &Reduction,
    contacts: &[Contact],
    mode: usize,
    alpha: f64,
    name: &str,
    command: &str,
) -> Result<(), ReduceError> {
    let img = mode_picture(model, red, contacts, mode, alpha, name, command)?;
    plots::encode_png(out, &img).map_err(ReduceError::Picture)
}

/// Writes `mode_1.png … mode_n.png` (`n = min(count, k)`) of the reduced
/// controller `name` into `dir`; returns the paths.
pub fn write_mode_pngs(
    dir: &Path,
    model: &Model,
    red: &Reduction,
    contacts: &[Contact],
    count: usize,
    alpha: f64,
    name: &str,
    command: &str,
) -> Result<Vec<PathBuf>, ReduceError> {
    std::fs::create_dir_all(dir).map_err(|e| ReduceError::Picture(format!("{}: {e}", dir.display())))?;
    let mut out = Vec::new();
    for i in 0..count.min(red.k) {
        let path = dir.join(format!("mode_{}.png", i + 1));
        let f = std::fs::File::create(&path).map_err(|e| ReduceError::Picture(format!("{}: {e}", path.display())))?;
        write_mode_png(
            std::io::BufWriter::new(f),
            model,
            red,
            contacts,
            i,
            alpha,
            name,
            command,
        )?;
        out.push(path);
    }
    Ok(out)
}

/// Stick figures of `frames` ((time, pose)), one front + side pair each,
/// side by side on one common scale, under the title `title`.
pub fn strip(model: &Model, frames: &[(f64, &[f64])], title: &str) -> Result<Rgb, String> {
    let qs: Vec<&[f64]> = frames.iter().map(|f| f.1).collect();
    let bounds = bounds(model, &qs).map_err(|e| e.to_string())?;
    let mut pics = Vec::new();
    for (t, q) in frames {
        let pose = Pose {
            q,
            colour: [40, 40, 40],
            dash: Dash::Solid,
            label: "",
        };
        pics.push(
            render_with(model, &[pose], &format!("t = {t:.2} s"), Some(bounds), STRIP_PANEL)
                .map_err(|e| e.to_string())?,
        );
    }
    plots::titled(&plots::side_by_side(&pics)?, title)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::{decode_png, inked, CAPTION_H};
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
        let paths = write_mode_pngs(&dir, &model, &red, &contacts, 5, 0.3, "k5", "tauforge test").unwrap();
        println!("mode pictures: {paths:?}");
        assert_eq!(paths.len(), 5);
        let (w, h) = (2 * PANEL_W, TITLE_H + PANEL_H + LEGEND_H + CAPTION_H);
        for (i, p) in paths.iter().enumerate() {
            let img = decode_png(&std::fs::read(p).unwrap());
            assert_eq!((img.0, img.1), (w, h));
            let count = |c: [u8; 3]| img.2.chunks(3).filter(|x| *x == c).count();
            let (r, b) = (count(RED), count(BLUE));
            println!("mode {}: {r} red, {b} blue pixels", i + 1);
            // Both displaced poses are visible (a mode moves the robot).
            assert!(r > 100 && b > 100, "mode {}: {r} red, {b} blue", i + 1);
            // Title, axis labels of both views, legend and caption carry text.
            assert!(inked(&img, (0, w), (0, TITLE_H)) > 200, "mode {}: no title", i + 1);
            for x0 in [0, PANEL_W] {
                assert!(
                    inked(&img, (x0, x0 + 40), (TITLE_H + 40, TITLE_H + 400)) > 100,
                    "no z labels"
                );
            }
            assert!(
                inked(&img, (0, w), (h - CAPTION_H - LEGEND_H, h - CAPTION_H)) > 200,
                "no legend"
            );
            assert!(inked(&img, (0, w / 2), (h - CAPTION_H, h)) > 200, "no caption");
        }
        // ± poses keep the soles and differ from θ₀.
        let [p, m] = mode_poses(&model, &red, &contacts, 0, 0.3).unwrap();
        let dp = red.delta(&p).unwrap();
        let dm = red.delta(&m).unwrap();
        assert!(dp.norm() > 0.2 && dm.norm() > 0.2);
        assert!(mode_poses(&model, &red, &contacts, 5, 0.3).is_err());
        assert!(mode_poses(&model, &red, &contacts, 0, -1.0).is_err());
    }

    /// One scale in both directions: a pose's 1 m tall stick is as many
    /// pixels as a 1 m wide one would be, and the plot box of the chart
    /// is the one [`view_ranges`] assumes.
    #[test]
    fn figures_views_have_equal_scales() {
        let b = ([-0.2, -0.3, 0.0], [0.2, 0.3, 1.5]);
        let panel = (PANEL_W, PANEL_H);
        let r = view_ranges(b, panel).unwrap();
        let (bw, bh) = plot_box(panel);
        let sx = bw / (r[0].1 - r[0].0);
        let sz = bh / (r[2].1 - r[2].0);
        assert!((sx - sz).abs() < 1e-9 * sx && (bw / (r[1].1 - r[1].0) - sz).abs() < 1e-9 * sz);
        // The chart's plotting area is that box.
        let img = plots::draw(PANEL_W, PANEL_H, |root| {
            let (_, body) = root.split_vertically(SUBTITLE_H as i32);
            let chart = ChartBuilder::on(&body)
                .margin(MARGIN)
                .x_label_area_size(X_LABELS)
                .y_label_area_size(Y_LABELS)
                .build_cartesian_2d(r[0].0..r[0].1, r[2].0..r[2].1)
                .map_err(draw_error)?;
            let (pw, ph) = chart.plotting_area().dim_in_pixel();
            assert_eq!((pw as f64, ph as f64), (bw, bh));
            Ok(())
        });
        assert!(img.is_ok());
    }
}
