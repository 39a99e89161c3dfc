//! The benchmark's pictures, as PNGs with the repository's own writer
//! (`png` crate, no plotting dependency): line plots of time series (CoM
//! error against time, as in Mason 2014 Figs. 2–4; joint errors and
//! torques, as Fig. 3) and stick-figure frame strips of a push (the
//! [`crate::figures::render`] front + side views, one panel per
//! frame). Plots carry no text: the axes are a box with a zero line and
//! light grid lines at round values; scales and colours go in the caption
//! (the benchmark's markdown).

use std::path::Path;
use tauforge::model::Model;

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

fn put(px: &mut [u8], w: usize, h: usize, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
        let o = 3 * (y as usize * w + x as usize);
        px[o..o + 3].copy_from_slice(&c);
    }
}

fn line(px: &mut [u8], w: usize, h: usize, a: (f64, f64), b: (f64, f64), c: [u8; 3]) {
    let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
    for s in 0..=n {
        let t = s as f64 / n as f64;
        put(
            px,
            w,
            h,
            (a.0 + (b.0 - a.0) * t).round() as i64,
            (a.1 + (b.1 - a.1) * t).round() as i64,
            c,
        );
    }
}

/// A line plot of `series` ((x, y) points, colour) in a `w`×`h` image,
/// x from `x_range`, y from `y_range` (None: from the data, padded 5 %). Returns the image and the y range used.
pub fn line_plot(
    series: &[(Vec<(f64, f64)>, [u8; 3])],
    w: usize,
    h: usize,
    x_range: (f64, f64),
    y_range: Option<(f64, f64)>,
) -> ((usize, usize, Vec<u8>), (f64, f64)) {
    let (mut lo, mut hi) = y_range.unwrap_or((f64::INFINITY, f64::NEG_INFINITY));
    if y_range.is_none() {
        for (s, _) in series {
            for &(_, y) in s {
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
        lo -= pad;
        hi += pad;
    }
    let mut px = vec![255u8; 3 * w * h];
    let m = 8.0;
    let tx = |x: f64| m + (x - x_range.0) / (x_range.1 - x_range.0).max(1e-12) * (w as f64 - 2.0 * m);
    let ty = |y: f64| h as f64 - m - (y - lo) / (hi - lo).max(1e-12) * (h as f64 - 2.0 * m);
    // Grid: every 0.5 s in x.
    let mut gx = (x_range.0 / 0.5).ceil() * 0.5;
    while gx <= x_range.1 {
        line(&mut px, w, h, (tx(gx), m), (tx(gx), h as f64 - m), [235, 235, 235]);
        gx += 0.5;
    }
    if lo < 0.0 && hi > 0.0 {
        line(&mut px, w, h, (m, ty(0.0)), (w as f64 - m, ty(0.0)), [160, 160, 160]);
    }
    let (x0, x1, y0, y1) = (m, w as f64 - m, m, h as f64 - m);
    for (a, b) in [
        ((x0, y0), (x1, y0)),
        ((x1, y0), (x1, y1)),
        ((x1, y1), (x0, y1)),
        ((x0, y1), (x0, y0)),
    ] {
        line(&mut px, w, h, a, b, [0, 0, 0]);
    }
    for (s, c) in series {
        for p in s.windows(2) {
            if p[0].1.is_finite() && p[1].1.is_finite() {
                line(
                    &mut px,
                    w,
                    h,
                    (tx(p[0].0), ty(p[0].1.clamp(lo, hi))),
                    (tx(p[1].0), ty(p[1].1.clamp(lo, hi))),
                    *c,
                );
            }
        }
    }
    ((w, h, px), (lo, hi))
}

/// Stick figures of `poses`, one front + side panel pair each, side by
/// side (a frame strip).
pub fn strip(model: &Model, poses: &[&[f64]]) -> Result<(usize, usize, Vec<u8>), String> {
    let mut pics = Vec::new();
    for q in poses {
        pics.push(crate::figures::render(model, &[(q, [40, 40, 40])]).map_err(|e| e.to_string())?);
    }
    let (w1, h) = pics.first().map(|p| (p.0, p.1)).ok_or("no frames")?;
    let w = w1 * pics.len();
    let mut px = vec![255u8; 3 * w * h];
    for (k, p) in pics.iter().enumerate() {
        for y in 0..h {
            let src = &p.2[3 * y * w1..3 * (y + 1) * w1];
            px[3 * (y * w + k * w1)..3 * (y * w + (k + 1) * w1)].copy_from_slice(src);
        }
    }
    Ok((w, h, px))
}

/// Stacks images (same width) vertically.
pub fn stack(pics: &[(usize, usize, Vec<u8>)]) -> Result<(usize, usize, Vec<u8>), String> {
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

/// Writes an RGB image as a PNG; errors name the file.
pub fn write_png(path: &Path, img: &(usize, usize, Vec<u8>)) -> Result<(), String> {
    let f = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let err = |e: png::EncodingError| format!("{}: {e}", path.display());
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), img.0 as u32, img.1 as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc.write_header().map_err(err)?;
    wr.write_image_data(&img.2).map_err(err)?;
    wr.finish().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rising line is drawn from the lower left to the upper right, in
    /// its colour, inside the box; a PNG round-trips.
    #[test]
    fn plots_line_plot_draws_and_writes() {
        let s = vec![(
            (0..=10).map(|i| (i as f64 * 0.1, i as f64)).collect::<Vec<_>>(),
            [255, 0, 0],
        )];
        let ((w, h, px), (lo, hi)) = line_plot(&s, 200, 100, (0.0, 1.0), None);
        assert!(lo < 0.0 && hi > 10.0);
        let red = |x: usize, y: usize| {
            (y.saturating_sub(2)..(y + 3).min(h)).any(|yy| px[3 * (yy * w + x)..3 * (yy * w + x) + 3] == [255, 0, 0])
        };
        assert!(red(12, 88) && red(188, 12) && !red(188, 88));
        let path = std::env::temp_dir().join(format!("tauforge-plot-{}.png", std::process::id()));
        write_png(&path, &(w, h, px.clone())).unwrap();
        let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut r = dec.read_info().unwrap();
        let mut img = vec![0; r.output_buffer_size()];
        r.next_frame(&mut img).unwrap();
        assert_eq!(img, px);
        let _ = std::fs::remove_file(&path);
        assert_eq!(stack(&[(w, h, px.clone()), (w, h, px)]).unwrap().1, 2 * h);
    }
}
