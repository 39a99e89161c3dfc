//! A PNG heatmap of a gain matrix, like Fig. 7 of Mason et al. 2014: one
//! cell per entry, torques by rows, states by columns, a diverging colour
//! scale symmetric about zero (blue negative, white zero, red positive;
//! the magnitude is scaled by `max |K|`, sign-preserving square root so
//! that small couplings stay visible). A grey line separates the base
//! columns (the first `split` states) from the joints.
//!
//! Drawn with `plotters` ([`crate::plots`] has the shared pieces): a
//! title, the row and column names with the axes' quantities, a colour
//! bar whose ticks give the values (and the unit) of the colours, and a
//! caption line naming the command that made the figure.

use crate::plots::{self, draw_error, text, Rgb, TITLE_H};
use nalgebra::DMatrix;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use std::io::Write;

/// Pixels per matrix entry.
pub const CELL: usize = 14;

/// Why a heatmap could not be written.
#[derive(Debug, thiserror::Error)]
pub enum HeatmapError {
    /// The matrix is empty or has a non-finite entry.
    #[error("heatmap: {0}")]
    Matrix(String),
    /// Drawing or PNG encoding failed.
    #[error("heatmap: {0}")]
    Draw(String),
}

/// The text of a heatmap.
#[derive(Clone, Debug, Default)]
pub struct Labels {
    /// Title, e.g. "position gain K_p, pose stand".
    pub title: String,
    /// Row names (empty: row numbers).
    pub rows: Vec<String>,
    /// Column names (empty: column numbers).
    pub cols: Vec<String>,
    /// What the rows are, e.g. "torque τ of joint".
    pub row_axis: String,
    /// What the columns are.
    pub col_axis: String,
    /// Quantity and unit of the entries (the colour bar's label).
    pub unit: String,
    /// The caption line: the command that made the figure.
    pub caption: String,
}

/// A rendered heatmap and where its cells are.
#[derive(Clone, Debug)]
pub struct Heatmap {
    /// The image.
    pub img: Rgb,
    /// Pixel of the top-left corner of cell (0, 0); cell (i, j) spans
    /// `origin + (j, i)·CELL` to `origin + (j + 1, i + 1)·CELL`.
    pub origin: (usize, usize),
    /// Left pixel column of the colour bar (its rows are the matrix's).
    pub bar_x: usize,
}

/// The colour of `t` in [-1, 1] (an entry over `max |K|`).
pub fn colour(t: f64) -> [u8; 3] {
    let a = t.abs().sqrt().min(1.0);
    let fade = (255.0 * (1.0 - a)).round() as u8;
    if t >= 0.0 {
        [255, fade, fade]
    } else {
        [fade, fade, 255]
    }
}

/// `v` to three significant digits (all the integer digits below 10⁴),
/// plain or with an exponent.
fn fmt_value(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if (-2..4).contains(&e) {
        format!("{:.*}", (2 - e).max(0) as usize, v)
    } else {
        format!("{v:.2e}")
    }
}

/// The name of row or column `i` (`names[i]`, or the number).
fn name(names: &[String], i: usize) -> String {
    names.get(i).cloned().unwrap_or_else(|| i.to_string())
}

/// Renders the heatmap of `k` (see the module doc).
pub fn render(k: &DMatrix<f64>, split: usize, labels: &Labels) -> Result<Heatmap, HeatmapError> {
    if k.is_empty() {
        return Err(HeatmapError::Matrix("empty matrix".into()));
    }
    if k.iter().any(|x| !x.is_finite()) {
        return Err(HeatmapError::Matrix("non-finite entry".into()));
    }
    plots::register_fonts().map_err(HeatmapError::Draw)?;
    let (nr, nc) = k.shape();
    let scale = k.amax();
    let name_style = text(12, BLACK, HPos::Right, VPos::Center);
    // Text sizes, measured on a scratch canvas.
    let (mut row_w, mut col_h, mut tick_w) = (0u32, 0u32, 0u32);
    plots::draw(8, 8, |a| {
        for i in 0..nr {
            row_w = row_w.max(
                a.estimate_text_size(&name(&labels.rows, i), &name_style)
                    .map_err(draw_error)?
                    .0,
            );
        }
        for j in 0..nc {
            col_h = col_h.max(
                a.estimate_text_size(&name(&labels.cols, j), &name_style)
                    .map_err(draw_error)?
                    .0,
            );
        }
        for t in [-scale, scale, -scale / 4.0] {
            tick_w = tick_w.max(a.estimate_text_size(&fmt_value(t), &name_style).map_err(draw_error)?.0);
        }
        Ok(())
    })
    .map_err(HeatmapError::Draw)?;
    const AXIS: usize = 22; // room for an axis description
    const BAR: usize = 16; // colour bar width
    let (mw, mh) = (nc * CELL, nr * CELL);
    let x0 = 8 + AXIS + row_w as usize + 6;
    let y0 = TITLE_H + 6;
    let bar_x = x0 + mw + 24;
    let w = (bar_x + BAR + 6 + tick_w as usize + 8 + AXIS + 8).max(x0 + mw + 8);
    let h = y0 + mh + 6 + col_h as usize + 6 + AXIS + 4;
    let img = plots::draw(w, h, |root| {
        root.fill(&WHITE).map_err(draw_error)?;
        let grey = RGBColor(128, 128, 128);
        root.draw_text(
            &labels.title,
            &text(16, BLACK, HPos::Center, VPos::Center),
            ((x0 + mw / 2) as i32, TITLE_H as i32 / 2),
        )
        .map_err(draw_error)?;
        // Cells.
        for i in 0..nr {
            for j in 0..nc {
                let c = if scale > 0.0 {
                    colour(k[(i, j)] / scale)
                } else {
                    [255, 255, 255]
                };
                let (x, y) = ((x0 + j * CELL) as i32, (y0 + i * CELL) as i32);
                root.draw(&Rectangle::new(
                    [(x, y), (x + CELL as i32, y + CELL as i32)],
                    RGBColor(c[0], c[1], c[2]).filled(),
                ))
                .map_err(draw_error)?;
            }
        }
        // Frame and the base / joint separator.
        let (x1, y1) = ((x0 + mw) as i32, (y0 + mh) as i32);
        root.draw(&Rectangle::new([(x0 as i32 - 1, y0 as i32 - 1), (x1, y1)], grey))
            .map_err(draw_error)?;
        if split > 0 && split < nc {
            let x = (x0 + split * CELL) as i32;
            root.draw(&PathElement::new(vec![(x, y0 as i32), (x, y1 - 1)], grey))
                .map_err(draw_error)?;
        }
        // Row names left of the rows, column names under the columns (rotated).
        for i in 0..nr {
            root.draw_text(
                &name(&labels.rows, i),
                &name_style,
                (x0 as i32 - 5, (y0 + i * CELL + CELL / 2) as i32),
            )
            .map_err(draw_error)?;
        }
        let col_style = text(12, BLACK, HPos::Right, VPos::Center).transform(FontTransform::Rotate270);
        for j in 0..nc {
            root.draw_text(
                &name(&labels.cols, j),
                &col_style,
                ((x0 + j * CELL + CELL / 2) as i32, y1 + 5),
            )
            .map_err(draw_error)?;
        }
        let desc = text(14, BLACK, HPos::Center, VPos::Center);
        root.draw_text(
            &labels.row_axis,
            &desc.transform(FontTransform::Rotate270),
            (8 + AXIS as i32 / 2, (y0 + mh / 2) as i32),
        )
        .map_err(draw_error)?;
        root.draw_text(
            &labels.col_axis,
            &desc,
            ((x0 + mw / 2) as i32, (h - 4 - AXIS / 2) as i32),
        )
        .map_err(draw_error)?;
        // Colour bar: linear in the colour coordinate u = sign·√|K/max|,
        // top +max, bottom −max; ticks at K = 0, ±max/4, ±max.
        let (by0, by1) = (y0 as i32, y1);
        let bh = (by1 - by0) as f64;
        for y in by0..by1 {
            let u = 1.0 - 2.0 * (y - by0) as f64 / (bh - 1.0).max(1.0);
            let c = colour(u.signum() * u * u);
            root.draw(&PathElement::new(
                vec![(bar_x as i32, y), ((bar_x + BAR) as i32 - 1, y)],
                RGBColor(c[0], c[1], c[2]),
            ))
            .map_err(draw_error)?;
        }
        root.draw(&Rectangle::new(
            [(bar_x as i32 - 1, by0 - 1), ((bar_x + BAR) as i32, by1)],
            grey,
        ))
        .map_err(draw_error)?;
        let tick_style = text(12, BLACK, HPos::Left, VPos::Center);
        for u in [1.0, 0.5, 0.0, -0.5, -1.0f64] {
            let y = by0 + ((1.0 - u) / 2.0 * (bh - 1.0)).round() as i32;
            let xb = (bar_x + BAR) as i32;
            root.draw(&PathElement::new(vec![(xb, y), (xb + 4, y)], BLACK))
                .map_err(draw_error)?;
            root.draw_text(&fmt_value(u.signum() * u * u * scale), &tick_style, (xb + 6, y))
                .map_err(draw_error)?;
        }
        root.draw_text(
            &labels.unit,
            &text(12, BLACK, HPos::Center, VPos::Center).transform(FontTransform::Rotate270),
            ((w - 8 - AXIS / 2) as i32, (y0 + mh / 2) as i32),
        )
        .map_err(draw_error)?;
        Ok(())
    })
    .map_err(HeatmapError::Draw)?;
    let img = if labels.caption.is_empty() {
        img
    } else {
        plots::captioned(&img, &labels.caption).map_err(HeatmapError::Draw)?
    };
    Ok(Heatmap {
        img,
        origin: (x0, y0),
        bar_x,
    })
}

/// Writes the heatmap of `k` as a PNG.
pub fn write_png<W: Write>(out: W, k: &DMatrix<f64>, split: usize, labels: &Labels) -> Result<(), HeatmapError> {
    let hm = render(k, split, labels)?;
    plots::encode_png(out, &hm.img).map_err(HeatmapError::Draw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::{decode_png, inked, CAPTION_H};

    #[test]
    fn heatmap_png_decodes_with_the_right_colours() {
        let k = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, -1.0, 0.25, -0.25, 0.0]);
        let labels = Labels {
            title: "test gain".into(),
            rows: vec!["tau_a".into(), "tau_b".into()],
            cols: vec!["base".into(), "j1".into(), "j2".into()],
            row_axis: "torque".into(),
            col_axis: "state".into(),
            unit: "K (N·m/rad)".into(),
            caption: "tauforge test — a caption".into(),
        };
        let mut buf = Vec::new();
        write_png(&mut buf, &k, 1, &labels).unwrap();
        let img = decode_png(&buf);
        let hm = render(&k, 1, &labels).unwrap();
        assert_eq!(img, hm.img);
        let (w, h, px) = &img;
        let (ox, oy) = hm.origin;
        assert!(*w > ox + 3 * CELL + 40 && *h > oy + 2 * CELL + CAPTION_H);
        let at = |i: usize, j: usize| {
            let (y, x) = (oy + i * CELL + CELL / 2, ox + j * CELL + CELL / 2);
            let o = (y * w + x) * 3;
            [px[o], px[o + 1], px[o + 2]]
        };
        assert_eq!(at(0, 0), [255, 0, 0]);
        assert_eq!(at(0, 2), [0, 0, 255]);
        assert_eq!(at(0, 1), [255, 255, 255]);
        assert_eq!(at(1, 0), [255, 128, 128]);
        assert_eq!(at(1, 1), [128, 128, 255]);
        // The separator before column 1.
        let o = ((oy + CELL / 2) * w + ox + CELL) * 3;
        assert_eq!(&px[o..o + 3], &[128, 128, 128]);
        // Row names left of the matrix, column names under it, the colour
        // bar (saturated red at the top, blue at the bottom) right of it,
        // title and caption.
        assert!(inked(&img, (0, ox), (oy, oy + 2 * CELL)) > 30, "no row names");
        assert!(
            inked(&img, (ox, ox + 3 * CELL), (oy + 2 * CELL + 2, h - CAPTION_H - 24)) > 30,
            "no column names"
        );
        let bar = hm.bar_x + 8;
        assert!(bar > ox + 3 * CELL);
        let c = |x: usize, y: usize| [px[3 * (y * w + x)], px[3 * (y * w + x) + 1], px[3 * (y * w + x) + 2]];
        assert_eq!(c(bar, oy), [255, 0, 0]);
        assert_eq!(c(bar, oy + 2 * CELL - 1), [0, 0, 255]);
        assert!(c(bar, oy + CELL).iter().all(|&v| v > 200), "the bar is white at zero");
        assert!(
            inked(&img, (bar + 10, *w), (oy, oy + 2 * CELL)) > 30,
            "no colour-bar ticks"
        );
        assert!(inked(&img, (0, *w), (0, oy - 4)) > 30, "no title");
        assert!(inked(&img, (0, *w), (h - CAPTION_H, *h)) > 30, "no caption");
        assert!(render(&DMatrix::from_element(1, 1, f64::NAN), 0, &labels).is_err());
        assert_eq!(fmt_value(1234.6), "1235");
        assert_eq!(fmt_value(-0.25), "-0.250");
        assert_eq!(fmt_value(3.0e5), "3.00e5");
    }
}
