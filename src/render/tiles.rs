//! Tile-parallel image loop.
//!
//! The image is cut into [`TILE`]×[`TILE`] tiles (row-major; edge tiles are clipped). Tiles are
//! rendered in parallel with rayon on the current pool (the caller installs one for `--threads`);
//! each tile writes its own pixels straight into the framebuffer and counts its own [`Stats`],
//! and the stats are summed — integer sums only, no floating-point reduction across tiles — so
//! the image is bit-identical for any number of threads. (Tiles rendered into their own buffers
//! and copied into the framebuffer afterwards left a serial copy of the whole image, 4 MiB at
//! 512², behind every parallel frame: BENCHMARKS.md §14.)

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
    render_tile_rows(width, height, |x0, y, out, stats| {
        for (x, p) in (x0..).zip(out.iter_mut()) {
            *p = pixel(x, y, stats);
        }
    })
}

/// The framebuffer's pixels, shared by the tiles that write them: each tile writes the pixels
/// of its own rectangle only.
struct Pixels {
    ptr: *mut [f32; 4],
    width: usize,
    len: usize,
}

// SAFETY: the pointer is only used to write the disjoint row segments of distinct tiles
// (`Pixels::row`), each tile visited once, while the framebuffer is borrowed by
// `render_tile_rows` alone.
unsafe impl Sync for Pixels {}

impl Pixels {
    /// Pixels `x0 … x0 + n − 1` of row `y`.
    ///
    /// # Safety
    /// The segment must lie in the image, and no other live slice may overlap it.
    #[allow(clippy::mut_from_ref)]
    unsafe fn row(&self, x0: u32, y: u32, n: u32) -> &mut [[f32; 4]] {
        let start = y as usize * self.width + x0 as usize;
        assert!(
            start + n as usize <= self.len,
            "row segment inside the image"
        );
        // SAFETY: in bounds (checked above), and not aliased (the caller's guarantee).
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(start), n as usize) }
    }
}

/// Renders `width × height` pixels a tile row at a time, tile-parallel: `row(x0, y, out,
/// &mut stats)` writes pixels `x0 … x0 + out.len() − 1` of row `y` (at most [`TILE`] of them)
/// into `out`, so that a caller can set up a row's rays before integrating any of them.
pub fn render_tile_rows<F>(width: u32, height: u32, row: F) -> (Framebuffer, Stats)
where
    F: Fn(u32, u32, &mut [[f32; 4]], &mut Stats) + Sync,
{
    let tiles_x = width.div_ceil(TILE);
    let tiles_y = height.div_ceil(TILE);
    let mut fb = Framebuffer::new(width, height);
    let pixels = Pixels {
        ptr: fb.pixels.as_mut_ptr(),
        width: width as usize,
        len: fb.pixels.len(),
    };
    let stats = (0..tiles_x * tiles_y)
        .into_par_iter()
        .map(|index| {
            let (x0, y0) = ((index % tiles_x) * TILE, (index / tiles_x) * TILE);
            let (x1, y1) = ((x0 + TILE).min(width), (y0 + TILE).min(height));
            let mut stats = Stats::default();
            for y in y0..y1 {
                // SAFETY: tile `index` is visited once, and its row segments `[x0, x1) × {y}`
                // for `y` in `[y0, y1)` lie in the image and in no other tile.
                let out = unsafe { pixels.row(x0, y, x1 - x0) };
                row(x0, y, out, &mut stats);
            }
            stats
        })
        .reduce(Stats::default, |a, b| a + b);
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
