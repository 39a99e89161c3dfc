//! A PNG heatmap of a gain matrix, like Fig. 7 of Mason et al. 2014: one
//! cell per entry, torques by rows, states by columns, a diverging colour
//! scale symmetric about zero (blue negative, white zero, red positive;
//! the magnitude is scaled by `max |K|`, sign-preserving square root so
//! that small couplings stay visible). A grey line separates the base
//! columns (the first `split` states) from the joints.

use nalgebra::DMatrix;
use std::io::Write;

/// Pixels per matrix entry.
pub const CELL: usize = 8;

/// Why a heatmap could not be written.
#[derive(Debug, thiserror::Error)]
pub enum HeatmapError {
    /// The matrix is empty or has a non-finite entry.
    #[error("heatmap: {0}")]
    Matrix(String),
    /// PNG encoding failed.
    #[error("heatmap: {0}")]
    Png(#[from] png::EncodingError),
}

fn colour(t: f64) -> [u8; 3] {
    // t in [-1, 1].
    let a = t.abs().sqrt().min(1.0);
    let fade = (255.0 * (1.0 - a)).round() as u8;
    if t >= 0.0 {
        [255, fade, fade]
    } else {
        [fade, fade, 255]
    }
}

/// RGB pixels (row-major, width × height × 3) of the heatmap of `k`.
pub fn render(k: &DMatrix<f64>, split: usize) -> Result<(usize, usize, Vec<u8>), HeatmapError> {
    if k.is_empty() {
        return Err(HeatmapError::Matrix("empty matrix".into()));
    }
    if k.iter().any(|x| !x.is_finite()) {
        return Err(HeatmapError::Matrix("non-finite entry".into()));
    }
    let scale = k.amax();
    let (w, h) = (k.ncols() * CELL, k.nrows() * CELL);
    let mut px = vec![0u8; w * h * 3];
    for y in 0..h {
        for x in 0..w {
            let (i, j) = (y / CELL, x / CELL);
            let c = if split > 0 && j == split && x % CELL == 0 {
                [128, 128, 128]
            } else if scale > 0.0 {
                colour(k[(i, j)] / scale)
            } else {
                [255, 255, 255]
            };
            px[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&c);
        }
    }
    Ok((w, h, px))
}

/// Writes the heatmap of `k` as a PNG.
pub fn write_png<W: Write>(out: W, k: &DMatrix<f64>, split: usize) -> Result<(), HeatmapError> {
    let (w, h, px) = render(k, split)?;
    let mut enc = png::Encoder::new(out, w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header()?;
    writer.write_image_data(&px)?;
    writer.finish()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heatmap_png_decodes_with_the_right_colours() {
        let k = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, -1.0, 0.25, -0.25, 0.0]);
        let mut buf = Vec::new();
        write_png(&mut buf, &k, 1).unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(buf));
        let mut reader = dec.read_info().unwrap();
        let mut img = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut img).unwrap();
        assert_eq!((info.width as usize, info.height as usize), (3 * CELL, 2 * CELL));
        let at = |i: usize, j: usize| {
            let (y, x) = (i * CELL + CELL / 2, j * CELL + CELL / 2);
            let o = (y * info.width as usize + x) * 3;
            [img[o], img[o + 1], img[o + 2]]
        };
        assert_eq!(at(0, 0), [255, 0, 0]);
        assert_eq!(at(0, 2), [0, 0, 255]);
        assert_eq!(at(0, 1), [255, 255, 255]);
        assert_eq!(at(1, 0), [255, 128, 128]);
        // The separator before column 1.
        let o = (CELL / 2 * info.width as usize + CELL) * 3;
        assert_eq!(&img[o..o + 3], &[128, 128, 128]);
        assert!(render(&DMatrix::from_element(1, 1, f64::NAN), 0).is_err());
    }
}
