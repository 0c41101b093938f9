//! Tile-parallel image loop.
//!
//! The image is cut into [`TILE`]×[`TILE`] tiles (row-major; edge tiles are clipped). Tiles are
//! rendered in parallel with rayon on the current pool (the caller installs one for `--threads`);
//! each tile owns its pixels and its own [`Stats`]. The tiles are then copied into the framebuffer
//! and their stats summed — integer sums only, no floating-point reduction across tiles — so the
//! image is bit-identical for any number of threads.

use rayon::prelude::*;

use super::Stats;
use super::film::Framebuffer;

/// Tile edge length in pixels.
pub const TILE: u32 = 16;

/// Renders `width × height` pixels with `pixel(x, y, &mut stats)`, tile-parallel.
pub fn render_tiles<F>(width: u32, height: u32, pixel: F) -> (Framebuffer, Stats)
where
    F: Fn(u32, u32, &mut Stats) -> [f32; 4] + Sync,
{
    let tiles_x = width.div_ceil(TILE);
    let tiles_y = height.div_ceil(TILE);
    let tiles: Vec<(Vec<[f32; 4]>, Stats)> = (0..tiles_x * tiles_y)
        .into_par_iter()
        .map(|index| {
            let (x0, y0) = ((index % tiles_x) * TILE, (index / tiles_x) * TILE);
            let (x1, y1) = ((x0 + TILE).min(width), (y0 + TILE).min(height));
            let mut stats = Stats::default();
            let mut pixels = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
            for y in y0..y1 {
                for x in x0..x1 {
                    pixels.push(pixel(x, y, &mut stats));
                }
            }
            (pixels, stats)
        })
        .collect();

    let mut fb = Framebuffer::new(width, height);
    let mut stats = Stats::default();
    for (index, (pixels, tile_stats)) in tiles.into_iter().enumerate() {
        let index = index as u32;
        let (x0, y0) = ((index % tiles_x) * TILE, (index / tiles_x) * TILE);
        let w = (x0 + TILE).min(width) - x0;
        for (row, chunk) in pixels.chunks_exact(w as usize).enumerate() {
            let start = (y0 as usize + row) * width as usize + x0 as usize;
            fb.pixels[start..start + w as usize].copy_from_slice(chunk);
        }
        stats += tile_stats;
    }
    (fb, stats)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pixel_is_rendered_once_in_place() {
        for (w, h) in [(1, 1), (16, 16), (17, 5), (40, 33)] {
            let (fb, stats) = render_tiles(w, h, |x, y, s| {
                s.rays += 1;
                [x as f32, y as f32, 0.0, 1.0]
            });
            assert_eq!(stats.rays, (w * h) as u64);
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(fb.pixel(x, y), [x as f32, y as f32, 0.0, 1.0]);
                }
            }
        }
        let (fb, _) = render_tiles(0, 7, |_, _, _| [1.0; 4]);
        assert!(fb.pixels.is_empty());
    }
}
