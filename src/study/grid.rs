//! The image grid, `grid-ml.png`: Marschner–Lobb rendered by every method beside the analytic
//! ground truth, each render above its error heatmap, isosurface and DVR (after the thesis's
//! Figure 4.3, with every method and a common error scale).
//!
//! Heatmap: per pixel the largest channel difference `d` (0..255) from the ground truth of the
//! method's own lattice, through one colour ramp for all tiles (black 0, then purple, orange,
//! yellow, white at [`HEAT_FULL`] levels and above), so tiles compare at a glance. When tiles
//! are halved (renders of 512 pixels and more), renders are box-averaged over 2×2 pixels and
//! heatmaps keep the 2×2 maximum, so an isolated wrong pixel stays visible.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::draw::{FONT, label, write_png};
use super::error::StudyError;
use super::files::GRID;
use super::grid_images::{GridImages, HEAT_FULL};
use super::names::count_label;
use crate::compare::Rgb8;

/// Writes the grid of `images` ([`GRID`]) into `dir` (nothing when empty); `count` is the
/// sample count they were rendered at.
pub fn write(images: &GridImages, dir: &Path, count: usize) -> Result<Option<PathBuf>, StudyError> {
    let Some(first) = images.columns().first() else {
        return Ok(None);
    };
    let size = first.iso.width;
    let half = size >= 512;
    let tile = if half { size / 2 } else { size };
    let (head, side, gap) = (34u32, 110u32, 4u32);
    let cols = images.columns().len() as u32;
    let w = side + cols * (tile + gap);
    let h = head + 4 * (tile + gap) + 30;
    let mut img = Rgb8::filled(w, h, [255, 255, 255]);
    for (c, col) in images.columns().iter().enumerate() {
        let x0 = side + c as u32 * (tile + gap);
        let tiles = [
            shrink(&col.iso, half),
            heat(&col.iso, col.iso_truth.as_ref(), half),
            shrink(&col.dvr, half),
            heat(&col.dvr, col.dvr_truth.as_ref(), half),
        ];
        for (r, t) in tiles.iter().enumerate() {
            blit(&mut img, t, x0, head + r as u32 * (tile + gap));
        }
    }
    let path = dir.join(GRID);
    let err = |e: String| StudyError::Plot {
        path: path.clone(),
        message: e,
    };
    label(&mut img, |root| {
        let font = (FONT, 17).into_font().color(&BLACK);
        for (c, col) in images.columns().iter().enumerate() {
            let x = (side + c as u32 * (tile + gap) + 4) as i32;
            root.draw_text(&col.label, &font, (x, 8)).map_err(|e| e.to_string())?;
        }
        let rows = ["iso", "iso error", "DVR", "DVR error"];
        for (r, name) in rows.iter().enumerate() {
            let y = (head + r as u32 * (tile + gap) + tile / 2) as i32;
            root.draw_text(name, &font, (8, y)).map_err(|e| e.to_string())?;
        }
        let note = format!(
            "Marschner–Lobb, {} samples per lattice, {size}×{size} renders{}; error: largest channel difference, black 0 to white ≥ {HEAT_FULL} of 255",
            count_label(count as f64),
            if half { " shown at half size" } else { "" }
        );
        root.draw_text(&note, &font, (8, (h - 24) as i32))
            .map_err(|e| e.to_string())
    })
    .map_err(err)?;
    write_png(&path, img.width, img.height, &img.data)?;
    Ok(Some(path))
}

/// The render at tile size: itself, or 2×2 box-averaged.
fn shrink(a: &Rgb8, half: bool) -> Rgb8 {
    if !half {
        return a.clone();
    }
    let (w, h) = (a.width / 2, a.height / 2);
    let mut out = Rgb8::filled(w, h, [0, 0, 0]);
    for y in 0..h {
        for x in 0..w {
            let mut s = [0u32; 3];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let p = a.get(2 * x + dx, 2 * y + dy);
                for c in 0..3 {
                    s[c] += u32::from(p[c]);
                }
            }
            out.set(x, y, s.map(|v| ((v + 2) / 4) as u8));
        }
    }
    out
}

/// The error heatmap of `a` against `truth` (all black for the truth column), at tile size.
fn heat(a: &Rgb8, truth: Option<&Rgb8>, half: bool) -> Rgb8 {
    let d = |x: u32, y: u32| -> u8 {
        truth.map_or(0, |t| {
            let (p, q) = (a.get(x, y), t.get(x, y));
            (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0)
        })
    };
    let f = if half { 2 } else { 1 };
    let (w, h) = (a.width / f, a.height / f);
    let mut out = Rgb8::filled(w, h, [0, 0, 0]);
    for y in 0..h {
        for x in 0..w {
            let mut m = 0u8;
            for dy in 0..f {
                for dx in 0..f {
                    m = m.max(d(f * x + dx, f * y + dy));
                }
            }
            out.set(x, y, ramp(m));
        }
    }
    out
}

/// The heatmap colour of a difference of `d` levels: black, purple, orange, yellow, white at
/// [`HEAT_FULL`].
pub fn ramp(d: u8) -> [u8; 3] {
    const STOPS: [[f32; 3]; 5] = [
        [0.0, 0.0, 0.0],
        [110.0, 20.0, 140.0],
        [230.0, 90.0, 40.0],
        [250.0, 220.0, 50.0],
        [255.0, 255.0, 255.0],
    ];
    if d == 0 {
        return [0, 0, 0];
    }
    let t = (f32::from(d) / f32::from(HEAT_FULL)).min(1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f32;
    std::array::from_fn(|c| (STOPS[i][c] + f * (STOPS[i + 1][c] - STOPS[i][c])).round() as u8)
}

fn blit(dst: &mut Rgb8, src: &Rgb8, x0: u32, y0: u32) {
    for y in 0..src.height.min(dst.height.saturating_sub(y0)) {
        for x in 0..src.width.min(dst.width.saturating_sub(x0)) {
            dst.set(x0 + x, y0 + y, src.get(x, y));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_is_black_at_zero_and_white_when_full() {
        assert_eq!(ramp(0), [0, 0, 0]);
        assert_eq!(ramp(HEAT_FULL), [255, 255, 255]);
        assert_eq!(ramp(255), [255, 255, 255]);
        // Brighter with the difference (sum of channels increases).
        let sum = |c: [u8; 3]| c.iter().map(|v| u32::from(*v)).sum::<u32>();
        for d in 1..HEAT_FULL {
            assert!(sum(ramp(d + 1)) >= sum(ramp(d)), "{d}");
        }
    }

    #[test]
    fn halving_keeps_the_worst_error_and_averages_the_render() {
        let mut a = Rgb8::filled(4, 4, [100, 100, 100]);
        let t = a.clone();
        a.set(1, 1, [100, 140, 100]);
        let h = heat(&a, Some(&t), true);
        assert_eq!((h.width, h.height), (2, 2));
        assert_eq!(h.get(0, 0), ramp(40));
        assert_eq!(h.get(1, 1), [0, 0, 0]);
        assert_eq!(shrink(&a, true).get(0, 0), [100, 110, 100]);
    }
}
