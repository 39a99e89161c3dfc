//! The benchmark's pictures, drawn with `plotters` (bitmap backend) and
//! written as PNGs: line plots of time series (CoM error against time, as
//! in Mason 2014 Figs. 2–4; joint errors and torques, as Fig. 3), and the
//! drawing primitives the stick figures of `crate::figures` (mode
//! pictures, frame strips of a push) are made of. Every plot has a title, axes with
//! their quantities and units, a legend beside the plot when it has more
//! than one series, and a caption line naming the command that made it.
//!
//! Text is set in DejaVu Sans, embedded in the binary from the `dejavu`
//! crate and registered with plotters' `ab_glyph` renderer
//! ([`register_fonts`]): no system font, fontconfig or font file is read
//! at run time. The shared pieces of all figures (drawing into a pixel
//! buffer, title and caption bands, legends, PNG encoding) live here.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;
use std::io::Write;
use std::path::Path;
use std::sync::OnceLock;

/// An RGB image: width, height and the row-major pixels, 3 bytes each.
pub type Rgb = (usize, usize, Vec<u8>);

/// A drawing area over an RGB pixel buffer.
pub type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// The font family every figure uses (DejaVu Sans, see [`register_fonts`]).
pub const FONT: &str = "sans-serif";

/// Height of the caption band under a figure (pixels).
pub const CAPTION_H: usize = 22;

/// Height of the title band over a figure (pixels).
pub const TITLE_H: usize = 28;

/// Line colours, in series order.
pub const PALETTE: [[u8; 3]; 8] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
];

/// How a series' line is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Dash {
    /// Solid.
    #[default]
    Solid,
    /// Long dashes.
    Long,
    /// Short dashes.
    Short,
    /// Dots.
    Dotted,
}

impl Dash {
    /// The dash of series `i` when colours cycle through [`PALETTE`]:
    /// solid for the first eight, then long, short and dotted, so that
    /// up to 32 series stay distinguishable.
    pub fn cycle(i: usize) -> Dash {
        [Dash::Solid, Dash::Long, Dash::Short, Dash::Dotted][(i / PALETTE.len()) % 4]
    }

    /// (dash, gap) in pixels; `None` for solid.
    fn pattern(self) -> Option<(i32, i32)> {
        match self {
            Dash::Solid => None,
            Dash::Long => Some((9, 4)),
            Dash::Short => Some((4, 3)),
            Dash::Dotted => Some((1, 3)),
        }
    }
}

/// One line of a plot.
#[derive(Clone, Debug)]
pub struct Series {
    /// Its legend entry.
    pub label: String,
    /// (x, y) points; a non-finite y breaks the line.
    pub points: Vec<(f64, f64)>,
    /// Line colour.
    pub colour: [u8; 3],
    /// Line pattern.
    pub dash: Dash,
    /// Line width in pixels (1 is antialiased; a wider line drawn first
    /// stays visible around a thin one on top of it).
    pub width: u32,
}

impl Default for Series {
    fn default() -> Self {
        Series {
            label: String::new(),
            points: Vec::new(),
            colour: PALETTE[0],
            dash: Dash::Solid,
            width: 1,
        }
    }
}

/// What the axes of a line plot show.
#[derive(Clone, Debug, Default)]
pub struct Axes<'a> {
    /// Plot title.
    pub title: &'a str,
    /// x axis: quantity and unit, e.g. "time (s)".
    pub x_label: &'a str,
    /// y axis: quantity and unit.
    pub y_label: &'a str,
    /// Heading of the legend (may be empty).
    pub legend_title: &'a str,
    /// Shown x range.
    pub x_range: (f64, f64),
    /// Shown y range; `None`: from the data, padded 5 %.
    pub y_range: Option<(f64, f64)>,
}

/// A plotters error as text.
pub fn draw_error<E: std::fmt::Display>(e: E) -> String {
    format!("drawing: {e}")
}

/// Registers DejaVu Sans (regular and bold, from the `dejavu` crate) as
/// plotters' [`FONT`]; once per process, before any text is drawn.
pub fn register_fonts() -> Result<(), String> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("the embedded DejaVu Sans font did not load".into())
    }
}

/// Text style of `size` pixels in [`FONT`], colour `c`, anchored at
/// `(h, v)`. Sizes are even: plotters' `ab_glyph` renderer places each
/// glyph at `size / 2 + top` truncated to a pixel, so an odd size puts
/// small glyphs (`.`, `,`) a pixel off the line of the others. Every
/// figure uses 12, 14 or 16.
pub fn text(size: u32, c: RGBColor, h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle {
        font: (FONT, size + size % 2).into_font(),
        color: c.to_backend_color(),
        pos: Pos::new(h, v),
    }
}

/// A `w`×`h` white image drawn by `f`.
pub fn draw<F>(w: usize, h: usize, f: F) -> Result<Rgb, String>
where
    F: FnOnce(&Area<'_>) -> Result<(), String>,
{
    register_fonts()?;
    if w == 0 || h == 0 {
        return Err("empty image".into());
    }
    let mut px = vec![255u8; 3 * w * h];
    {
        let root = BitMapBackend::with_buffer(&mut px, (w as u32, h as u32)).into_drawing_area();
        f(&root)?;
        root.present().map_err(draw_error)?;
    }
    Ok((w, h, px))
}

/// `img` with a band of `band` pixels holding one line of text added
/// above (`top`, centred) or below it (left-aligned).
fn with_band(img: &Rgb, line: &str, band: usize, top: bool, style: TextStyle<'static>) -> Result<Rgb, String> {
    register_fonts()?;
    let (w, h, px) = img;
    let (w, h) = (*w, *h);
    let mut out = vec![255u8; 3 * w * (h + band)];
    let at = if top { 3 * w * band } else { 0 };
    out[at..at + px.len()].copy_from_slice(px);
    {
        let root = BitMapBackend::with_buffer(&mut out, (w as u32, (h + band) as u32)).into_drawing_area();
        let (y, x) = if top {
            (band as i32 / 2, w as i32 / 2)
        } else {
            ((h + band / 2) as i32, 8)
        };
        root.draw_text(line, &style, (x, y)).map_err(draw_error)?;
        root.present().map_err(draw_error)?;
    }
    Ok((w, h + band, out))
}

/// `img` with a title line centred above it.
pub fn titled(img: &Rgb, title: &str) -> Result<Rgb, String> {
    with_band(img, title, TITLE_H, true, text(16, BLACK, HPos::Center, VPos::Center))
}

/// `img` with a caption line under it, left-aligned: the command that
/// made the figure and what it shows.
pub fn captioned(img: &Rgb, caption: &str) -> Result<Rgb, String> {
    with_band(
        img,
        caption,
        CAPTION_H,
        false,
        text(12, RGBColor(90, 90, 90), HPos::Left, VPos::Center),
    )
}

/// Draws a sample of a line (`dash`, colour `c`, width `width`) from
/// `(x, y)` to `(x + len, y)`, pixel coordinates of `area`.
pub fn legend_sample(
    area: &Area<'_>,
    x: i32,
    y: i32,
    len: i32,
    c: [u8; 3],
    dash: Dash,
    width: u32,
) -> Result<(), String> {
    let style = ShapeStyle::from(&RGBColor(c[0], c[1], c[2])).stroke_width(width);
    let pts = [(x, y), (x + len, y)];
    match dash.pattern() {
        None => area.draw(&PathElement::new(pts, style)),
        Some((d, g)) => area.draw(&DashedPathElement::new(pts, d, g, style)),
    }
    .map_err(draw_error)
}

/// Legend entries in a vertical list in `area` (columns as needed):
/// a heading, then per entry a line sample and its label. Returns the
/// width used.
fn legend_columns(
    area: &Area<'_>,
    heading: &str,
    entries: &[(&str, [u8; 3], Dash)],
    draw_it: bool,
) -> Result<u32, String> {
    const ROW: i32 = 16;
    const SAMPLE: i32 = 24;
    let style = text(12, BLACK, HPos::Left, VPos::Center);
    let (_, h) = area.dim_in_pixel();
    let top = if heading.is_empty() { 8 } else { 28 };
    let rows = ((h as i32 - top - 4) / ROW).max(1) as usize;
    let mut label_w = 0;
    for (l, _, _) in entries {
        label_w = label_w.max(area.estimate_text_size(l, &style).map_err(draw_error)?.0 as i32);
    }
    let col_w = SAMPLE + 6 + label_w + 12;
    let cols = entries.len().div_ceil(rows).max(1) as i32;
    let heading_w = area.estimate_text_size(heading, &style).map_err(draw_error)?.0 as i32 + 12;
    let width = (cols * col_w).max(heading_w) + 8;
    if draw_it {
        if !heading.is_empty() {
            area.draw_text(heading, &text(12, BLACK, HPos::Left, VPos::Center), (6, 14))
                .map_err(draw_error)?;
        }
        for (k, (l, c, d)) in entries.iter().enumerate() {
            let (col, row) = ((k / rows) as i32, (k % rows) as i32);
            let x = 6 + col * col_w;
            let y = top + row * ROW + ROW / 2;
            legend_sample(area, x, y, SAMPLE, *c, *d, 2)?;
            area.draw_text(l, &style, (x + SAMPLE + 6, y)).map_err(draw_error)?;
        }
    }
    Ok(width as u32)
}

/// Legend entries in one centred row in `area`.
pub fn legend_row(area: &Area<'_>, entries: &[(&str, [u8; 3], Dash)]) -> Result<(), String> {
    const SAMPLE: i32 = 24;
    let style = text(12, BLACK, HPos::Left, VPos::Center);
    let (w, h) = area.dim_in_pixel();
    let mut widths = Vec::new();
    for (l, _, _) in entries {
        widths.push(area.estimate_text_size(l, &style).map_err(draw_error)?.0 as i32);
    }
    let total: i32 = widths.iter().map(|lw| SAMPLE + 6 + lw + 20).sum::<i32>() - 20;
    let mut x = ((w as i32 - total) / 2).max(4);
    let y = h as i32 / 2;
    for ((l, c, d), lw) in entries.iter().zip(widths) {
        legend_sample(area, x, y, SAMPLE, *c, *d, 2)?;
        area.draw_text(l, &style, (x + SAMPLE + 6, y)).map_err(draw_error)?;
        x += SAMPLE + 6 + lw + 20;
    }
    Ok(())
}

/// Tick labels for an axis spanning `span` with at most `n` labels: as
/// many decimals as plotters' tick step (the smallest 1, 2 or 5 × 10ᵏ
/// giving at most `n` ticks) needs, and no "-0".
pub fn tick_formatter(span: f64, n: usize) -> impl Fn(&f64) -> String {
    let mut step = 10f64.powf((span.abs().max(1e-12)).log10().floor() - 3.0);
    'find: for _ in 0..12 {
        for m in [1.0, 2.0, 5.0] {
            if ((span / (m * step)).floor() as usize) < n.max(1) {
                step *= m;
                break 'find;
            }
        }
        step *= 10.0;
    }
    let decimals = (-step.log10().floor()).clamp(0.0, 9.0) as usize;
    move |v: &f64| {
        let t = format!("{v:.decimals$}");
        if t.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
            "0".into()
        } else {
            t
        }
    }
}

/// The y range of `series` (finite points), padded 5 %; (0, 1) if none.
fn data_range(series: &[Series]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &(_, y) in &s.points {
            if y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    if lo > hi {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-12);
    (lo - pad, hi + pad)
}

/// Draws a line plot of `series` into `area`: title, axes with labels
/// and a light grid, a zero line if zero is in range, and a legend to
/// the right when there is more than one series. Returns the y range used.
pub fn line_plot_on(area: &Area<'_>, series: &[Series], axes: &Axes<'_>) -> Result<(f64, f64), String> {
    plot_on(area, series, axes, series.len() > 1)
}

fn plot_on(area: &Area<'_>, series: &[Series], axes: &Axes<'_>, legend: bool) -> Result<(f64, f64), String> {
    let (lo, hi) = axes.y_range.unwrap_or_else(|| data_range(series));
    let (x0, x1) = axes.x_range;
    if !(x1 > x0 && hi > lo) {
        return Err(format!("empty plot range x {x0}..{x1}, y {lo}..{hi}"));
    }
    area.fill(&WHITE).map_err(draw_error)?;
    let entries: Vec<(&str, [u8; 3], Dash)> = series.iter().map(|s| (s.label.as_str(), s.colour, s.dash)).collect();
    let plot_area = if legend {
        let lw = legend_columns(area, axes.legend_title, &entries, false)?;
        let (w, _) = area.dim_in_pixel();
        let (p, l) = area.split_horizontally(w.saturating_sub(lw) as i32);
        legend_columns(&l.margin(TITLE_H as i32, 0, 0, 0), axes.legend_title, &entries, true)?;
        p
    } else {
        area.clone()
    };
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(axes.title, (FONT, 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, lo..hi)
        .map_err(draw_error)?;
    let (fx, fy) = (tick_formatter(x1 - x0, 10), tick_formatter(hi - lo, 10));
    chart
        .configure_mesh()
        .x_desc(axes.x_label)
        .y_desc(axes.y_label)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 14))
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(RGBColor(245, 245, 245))
        .draw()
        .map_err(draw_error)?;
    if lo < 0.0 && hi > 0.0 {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(x0, 0.0), (x1, 0.0)],
                RGBColor(150, 150, 150),
            )))
            .map_err(draw_error)?;
    }
    for s in series {
        let style = ShapeStyle::from(&RGBColor(s.colour[0], s.colour[1], s.colour[2])).stroke_width(s.width.max(1));
        // Finite runs, clamped to the shown range.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                runs.last_mut()
                    .expect("one run")
                    .push((x.clamp(x0, x1), y.clamp(lo, hi)));
            } else if !runs.last().expect("one run").is_empty() {
                runs.push(Vec::new());
            }
        }
        for run in runs.into_iter().filter(|r| r.len() > 1) {
            match s.dash.pattern() {
                None => chart.draw_series(LineSeries::new(run, style)).map(|_| ()),
                Some((d, g)) => chart.draw_series(DashedLineSeries::new(run, d, g, style)).map(|_| ()),
            }
            .map_err(draw_error)?;
        }
    }
    Ok((lo, hi))
}

/// A `w`×`h` line plot of `series` (see [`line_plot_on`]). Returns the
/// image and the y range used.
pub fn line_plot(series: &[Series], axes: &Axes<'_>, w: usize, h: usize) -> Result<(Rgb, (f64, f64)), String> {
    let mut range = (0.0, 0.0);
    let img = draw(w, h, |root| {
        range = line_plot_on(root, series, axes)?;
        Ok(())
    })?;
    Ok((img, range))
}

/// Line plots stacked vertically, `h` pixels each, sharing one legend
/// (the first plot's series, headed `legend_title`) on the right.
/// Returns the image and the y range of each plot.
pub fn stacked_plots(
    plots: &[(&[Series], Axes<'_>)],
    legend_title: &str,
    w: usize,
    h: usize,
) -> Result<(Rgb, Vec<(f64, f64)>), String> {
    let first = plots.first().ok_or("no plots")?.0;
    let entries: Vec<(&str, [u8; 3], Dash)> = first.iter().map(|s| (s.label.as_str(), s.colour, s.dash)).collect();
    let mut ranges = Vec::new();
    let img = draw(w, h * plots.len(), |root| {
        root.fill(&WHITE).map_err(draw_error)?;
        let lw = legend_columns(root, legend_title, &entries, false)?;
        let (left, right) = root.split_horizontally(w.saturating_sub(lw as usize) as i32);
        legend_columns(&right.margin(TITLE_H as i32, 0, 0, 0), legend_title, &entries, true)?;
        let areas = left.split_evenly((plots.len(), 1));
        for ((series, axes), a) in plots.iter().zip(&areas) {
            ranges.push(plot_on(a, series, axes, false)?);
        }
        Ok(())
    })?;
    Ok((img, ranges))
}

/// Puts images of the same height side by side.
pub fn side_by_side(pics: &[Rgb]) -> Result<Rgb, String> {
    let h = pics.first().ok_or("no images")?.1;
    if pics.iter().any(|p| p.1 != h) {
        return Err("images of different heights".into());
    }
    let w: usize = pics.iter().map(|p| p.0).sum();
    let mut px = Vec::with_capacity(3 * w * h);
    for y in 0..h {
        for p in pics {
            px.extend_from_slice(&p.2[3 * y * p.0..3 * (y + 1) * p.0]);
        }
    }
    Ok((w, h, px))
}

/// Stacks images (same width) vertically.
pub fn stack(pics: &[Rgb]) -> Result<Rgb, String> {
    let w = pics.first().ok_or("nothing to stack")?.0;
    if pics.iter().any(|p| p.0 != w) {
        return Err("images of different widths".into());
    }
    let h = pics.iter().map(|p| p.1).sum();
    let mut px = Vec::with_capacity(3 * w * h);
    for p in pics {
        px.extend_from_slice(&p.2);
    }
    Ok((w, h, px))
}

/// Encodes an RGB image as a PNG into `out`.
pub fn encode_png<W: Write>(out: W, img: &Rgb) -> Result<(), String> {
    let err = |e: png::EncodingError| format!("PNG: {e}");
    let mut enc = png::Encoder::new(out, img.0 as u32, img.1 as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // Figures are mostly flat colour: the best deflate with a filter chosen
    // per row makes them 5–10× smaller than the fast default.
    enc.set_compression(png::Compression::Best);
    enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut wr = enc.write_header().map_err(err)?;
    wr.write_image_data(&img.2).map_err(err)?;
    wr.finish().map_err(err)
}

/// Writes an RGB image as a PNG file; errors name the file.
pub fn write_png(path: &Path, img: &Rgb) -> Result<(), String> {
    let f = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    encode_png(std::io::BufWriter::new(f), img).map_err(|e| format!("{}: {e}", path.display()))
}

/// Decodes a PNG (tests of the figures).
#[cfg(test)]
pub(crate) fn decode_png(bytes: &[u8]) -> Rgb {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut r = dec.read_info().expect("PNG header");
    let mut img = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut img).expect("PNG data");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    img.truncate(info.buffer_size());
    (info.width as usize, info.height as usize, img)
}

/// Pixels of `img` in the rectangle `x0..x1` × `y0..y1` that differ from white.
#[cfg(test)]
pub(crate) fn inked(img: &Rgb, (x0, x1): (usize, usize), (y0, y1): (usize, usize)) -> usize {
    let (w, _, px) = img;
    (y0..y1)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .filter(|&(x, y)| px[3 * (y * w + x)..3 * (y * w + x) + 3] != [255, 255, 255])
        .count()
}

/// Whether pixel `p` is colour `c` blended over white with a weight of at
/// least ½ (width-1 lines are antialiased).
#[cfg(test)]
pub(crate) fn tinted(p: &[u8], c: [u8; 3]) -> bool {
    let k = (0..3).max_by_key(|&k| 255 - c[k] as i32).unwrap_or(0);
    if c[k] == 255 {
        return p == c;
    }
    let a = (255.0 - p[k] as f64) / (255.0 - c[k] as f64);
    (0.5..=1.0).contains(&a) && (0..3).all(|i| (p[i] as f64 - (a * c[i] as f64 + (1.0 - a) * 255.0)).abs() <= 3.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(img: &Rgb, c: [u8; 3]) -> usize {
        img.2.chunks(3).filter(|p| tinted(p, c)).count()
    }

    /// A rising red line and a falling blue one: both drawn, the red one
    /// from the lower left to the upper right of the plot box; the legend
    /// and the axis labels put text (dark pixels) beside the box; a PNG
    /// round-trips; a caption adds its band.
    #[test]
    fn plots_line_plot_draws_and_writes() {
        let red = [255, 0, 0];
        let blue = [0, 0, 255];
        let s = vec![
            Series {
                label: "rising".into(),
                points: (0..=10).map(|i| (i as f64 * 0.1, i as f64)).collect(),
                colour: red,
                ..Default::default()
            },
            Series {
                label: "falling".into(),
                points: (0..=10).map(|i| (i as f64 * 0.1, 10.0 - i as f64)).collect(),
                colour: blue,
                dash: Dash::Long,
                width: 1,
            },
        ];
        let axes = Axes {
            title: "test plot",
            x_label: "time (s)",
            y_label: "value (mm)",
            legend_title: "series",
            x_range: (0.0, 1.0),
            y_range: None,
        };
        let (img, (lo, hi)) = line_plot(&s, &axes, 600, 300).unwrap();
        assert_eq!((img.0, img.1), (600, 300));
        assert!(lo < 0.0 && hi > 10.0);
        let (w, h, px) = &img;
        let at = |x: usize, y: usize| [px[3 * (y * w + x)], px[3 * (y * w + x) + 1], px[3 * (y * w + x) + 2]];
        // Red pixels in the plot (left of the legend, x < 500): the
        // leftmost is low, the rightmost high.
        let reds: Vec<(usize, usize)> = (0..*h)
            .flat_map(|y| (0..500).map(move |x| (x, y)))
            .filter(|&(x, y)| tinted(&at(x, y), red))
            .collect();
        assert!(reds.len() > 200, "{} red pixels", reds.len());
        let left = reds.iter().min_by_key(|p| p.0).unwrap();
        let right = reds.iter().max_by_key(|p| p.0).unwrap();
        assert!(left.1 > right.1 + 100, "rising line {left:?} → {right:?}");
        assert!(count(&img, blue) > 100);
        // Text: the y-axis label area (left), the x labels (bottom), the legend (right).
        assert!(inked(&img, (0, 60), (40, 260)) > 100, "no y axis labels");
        assert!(inked(&img, (80, 400), (h - 40, *h)) > 100, "no x axis labels");
        let legend = |img: &Rgb, c| {
            (28..100)
                .flat_map(|y| (510..600).map(move |x| (x, y)))
                .filter(|&(x, y)| tinted(&img.2[3 * (y * 600 + x)..3 * (y * 600 + x) + 3], c))
                .count()
        };
        assert!(inked(&img, (510, *w), (28, 100)) > 200, "no legend");
        assert!(legend(&img, red) > 20 && legend(&img, blue) > 20, "legend samples");
        let img = captioned(&img, "tauforge test — a caption").unwrap();
        assert_eq!(img.1, 300 + CAPTION_H);
        assert!(inked(&img, (0, 200), (300, 300 + CAPTION_H)) > 100, "no caption text");
        let mut buf = Vec::new();
        encode_png(&mut buf, &img).unwrap();
        assert_eq!(decode_png(&buf), img);
        let path = std::env::temp_dir().join(format!("tauforge-plot-{}.png", std::process::id()));
        write_png(&path, &img).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), buf);
        let _ = std::fs::remove_file(&path);
        assert_eq!(stack(&[img.clone(), img.clone()]).unwrap().1, 2 * img.1);
        assert_eq!(side_by_side(&[img.clone(), img.clone()]).unwrap().0, 2 * img.0);
        // One series: no legend, the plot takes the width.
        let (one, _) = line_plot(&s[..1], &axes, 600, 300).unwrap();
        let reds = one
            .2
            .chunks(3)
            .enumerate()
            .filter(|(_, p)| tinted(p, red))
            .map(|(i, _)| i % 600);
        assert!(reds.max().unwrap() > 560);
        assert_eq!(legend(&one, blue), 0);
        assert!(line_plot(
            &s,
            &Axes {
                x_range: (1.0, 1.0),
                ..axes
            },
            600,
            300
        )
        .is_err());
        let f = tick_formatter(0.93, 10);
        assert_eq!(
            (f(&-0.0001), f(&0.6), f(&-0.2)),
            ("0".into(), "0.6".into(), "-0.2".into())
        );
        assert_eq!(tick_formatter(160.0, 10)(&140.0), "140");
        assert_eq!(tick_formatter(0.45, 10)(&0.05), "0.05");
        assert_eq!(tick_formatter(3.1, 10)(&2.5), "2.5");
    }
}
