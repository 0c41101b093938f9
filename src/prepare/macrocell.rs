//! Macrocell value ranges for empty-space skipping (after Open VKL's macrocell grid), cut to
//! each filter's exact footprint.
//!
//! The coset-0 index space is cut into cubes of [`CELL`]³ index units: cell `c` holds the points
//! whose `⌊u⌋` lies in `[C·c, C·c + C − 1]` on every axis. A filter with footprint `lo ..= hi`
//! ([`Footprint`], RECONSTRUCTION.md §2–§4; trilinear `0 ..= 1`) reads, from a point of the cell,
//! only samples of any coset whose indices lie in `[C·c + lo, C·c + C − 1 + hi]` (clamped to the
//! volume, as the filters clamp), so the smallest and largest of those samples bound every
//! value a convex filter (non-negative weights) reconstructs there; one that overshoots
//! declares by how much ([`Bound::Overshoot`], Catmull-Rom's ⅛ of the local spread per axis),
//! and [`MacrocellGrid::ranges_for`] widens the range by it. Cells exactly as wide as the
//! footprint skip every sample a wider cell would and more: on the engine CT, trilinear 8³ cells
//! widened by 2 units on every side (issue 16) leave 13.8 M reconstructed samples of the
//! engine-dvr frame; exact 8³ cells 11.7 M; exact 4³ cells under an 8³ distance field 8.8 M
//! (BENCHMARKS.md §8).
//!
//! The ranges of a box are separable: the minimum over `[a_x, b_x] × [a_y, b_y] × [a_z, b_z]` is
//! the minimum over z of the minima over y of the minima over x, so the grid is built in three
//! passes, each over the previous one's output ([`MacrocellGrid::build`]).
//!
//! The grid depends on the volume and the footprint alone; which cells are empty depends on the
//! transfer function (or isovalue) and is derived from it in `render::skip`, so a new transfer
//! function needs no pass over the volume.

use crate::recon::footprint::Footprint;
use crate::recon::grid::Grid;
use crate::recon::{Bound, FilterKind};
use crate::volume::Volume;

/// Macrocell edge in coset index units (the fine level of `render::skip`; measured against 8
/// and 2 on the engine scene, BENCHMARKS.md §8).
pub const CELL: usize = 4;

/// Per-macrocell `[min, max]` of the normalised samples a filter with one footprint reads.
#[derive(Clone, Debug)]
pub struct MacrocellGrid {
    /// The volume's origin and spacing, as the samplers hold them: cells are found from the
    /// same `u = (p − o)·(1/h)` the filters compute, so a point's cell is that of its `⌊u⌋`.
    pub grid: Grid,
    /// The footprint the ranges cover.
    pub footprint: Footprint,
    /// Cells per axis.
    pub dims: [u32; 3],
    /// `[min, max]` per cell, x fastest, of the samples with data.
    pub ranges: Vec<[f32; 2]>,
    /// Whether the footprint of a cell holds a sample without data (NaN,
    /// [`Volume::no_data`]); empty for a volume without.
    pub holes: Vec<bool>,
}

/// A running `[min, max]` and whether a sample without data was seen.
#[derive(Clone, Copy)]
struct Acc {
    lo: f32,
    hi: f32,
    hole: bool,
}

impl Acc {
    const EMPTY: Acc = Acc {
        lo: f32::INFINITY,
        hi: f32::NEG_INFINITY,
        hole: false,
    };
    #[inline]
    fn add(&mut self, o: Acc) {
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
        self.hole |= o.hole;
    }
    #[inline]
    fn of(v: f32) -> Acc {
        if v.is_nan() {
            // No data (and, were a decode ever to give NaN where the volume counts none, the
            // same: a cell that is never skipped, not an index out of range).
            Acc {
                hole: true,
                ..Acc::EMPTY
            }
        } else {
            Acc {
                lo: v,
                hi: v,
                hole: false,
            }
        }
    }
}

/// One separable pass: `out[c + cells·line]` is the union of `get(line, i)` over the indices
/// `i` that cell `c` reads (`[C·c + lo, C·c + C − 1 + hi]` clamped to `0 .. n`), for each of `m`
/// lines of `n` entries.
fn pass(n: usize, m: usize, get: impl Fn(usize, usize) -> Acc, fp: Footprint) -> Vec<Acc> {
    let cells = n.div_ceil(CELL).max(1);
    let mut out = vec![Acc::EMPTY; cells * m];
    for line in 0..m {
        for c in 0..cells {
            let a = (c as i64 * CELL as i64 + fp.lo).max(0) as usize;
            let b = ((c as i64 * CELL as i64 + CELL as i64 - 1 + fp.hi).max(0) as usize).min(n - 1);
            let acc = &mut out[c + cells * line];
            for i in a..=b {
                acc.add(get(line, i));
            }
        }
    }
    out
}

impl MacrocellGrid {
    /// Builds the grid of `vol` for a filter with footprint `fp`: per coset, a pass along x
    /// over the samples, one along y over its output and one along z over that (each reads
    /// its input once per cell that covers it).
    pub fn build(vol: &Volume, fp: Footprint) -> MacrocellGrid {
        let d = vol.dims();
        let cd = d.map(|n| n.div_ceil(CELL).max(1));
        let mut cells = vec![Acc::EMPTY; cd[0] * cd[1] * cd[2]];
        for c in 0..vol.lattice().cosets() {
            // x: line (j, k) = j + d1·k → cx + cd0·(j + d1·k)
            let x = pass(
                d[0],
                d[1] * d[2],
                |l, i| Acc::of(vol.value(vol.index(c, i, l % d[1], l / d[1]))),
                fp,
            );
            // y: line (cx, k) = cx + cd0·k → cy + cd1·(cx + cd0·k)
            let y = pass(
                d[1],
                cd[0] * d[2],
                |l, j| x[l % cd[0] + cd[0] * (j + d[1] * (l / cd[0]))],
                fp,
            );
            // z: line (cx, cy) = cy + cd1·cx → cz + cd2·(cy + cd1·cx)
            let z = pass(
                d[2],
                cd[0] * cd[1],
                |l, k| y[l % cd[1] + cd[1] * (l / cd[1] + cd[0] * k)],
                fp,
            );
            for cz in 0..cd[2] {
                for cy in 0..cd[1] {
                    for cx in 0..cd[0] {
                        cells[cx + cd[0] * (cy + cd[1] * cz)]
                            .add(z[cz + cd[2] * (cy + cd[1] * cx)]);
                    }
                }
            }
        }
        let holes = if cells.iter().any(|a| a.hole) {
            cells.iter().map(|a| a.hole).collect()
        } else {
            Vec::new()
        };
        MacrocellGrid {
            grid: Grid::of(vol),
            footprint: fp,
            dims: cd.map(|n| n as u32),
            ranges: cells.iter().map(|a| [a.lo, a.hi]).collect(),
            holes,
        }
    }

    /// The ranges widened for `filter` by its [`Bound`]: unchanged for a convex filter,
    /// `[lo − k·w, hi + k·w]` with `w = hi − lo` for one that overshoots by `k` spreads.
    ///
    /// # Panics
    /// For a filter the samples do not bound ([`Bound::None`]: the exact signal), which no plan
    /// skips for.
    pub fn ranges_for(&self, filter: FilterKind) -> Vec<[f32; 2]> {
        match filter.def().bound {
            Bound::Convex => self.ranges.clone(),
            Bound::Overshoot(k) => self
                .ranges
                .iter()
                .map(|&[lo, hi]| {
                    let w = k * (hi - lo);
                    [lo - w, hi + w]
                })
                .collect(),
            Bound::None => panic!("filter '{filter}' is not bounded by its samples"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Lattice;
    use crate::volume::Layout;
    use crate::volume::synth::{Signal, sample_box};

    /// Each cell's range is the range of exactly the samples its footprint covers (clamped to
    /// the volume), on every lattice and for several footprints: the separable passes against
    /// the direct definition.
    #[test]
    fn every_cell_holds_the_range_of_its_footprint() {
        for l in Lattice::ALL {
            let dims = [21, 19, 17];
            let vol =
                sample_box(Signal::ML, l, 0.05, [-1.0; 3], dims, Layout::Interleaved).unwrap();
            for fp in [
                Footprint::new(0, 1),
                Footprint::new(-1, 2),
                Footprint::new(-2, 2),
            ] {
                let g = MacrocellGrid::build(&vol, fp);
                let cd = dims.map(|n| n.div_ceil(CELL));
                assert_eq!(g.dims, cd.map(|n| n as u32));
                for ck in 0..cd[2] {
                    for cj in 0..cd[1] {
                        for ci in 0..cd[0] {
                            let span = |c: usize, n: usize| {
                                let a = (c as i64 * CELL as i64 + fp.lo).max(0);
                                let b = (c as i64 * CELL as i64 + CELL as i64 - 1 + fp.hi)
                                    .min(n as i64 - 1);
                                a..=b
                            };
                            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                            for c in 0..l.cosets() {
                                for k in span(ck, dims[2]) {
                                    for j in span(cj, dims[1]) {
                                        for i in span(ci, dims[0]) {
                                            let v = vol.at(c, i, j, k);
                                            lo = lo.min(v);
                                            hi = hi.max(v);
                                        }
                                    }
                                }
                            }
                            let r = g.ranges[ci + cd[0] * (cj + cd[1] * ck)];
                            assert_eq!(r, [lo, hi], "{l} {fp:?} cell {ci},{cj},{ck}");
                        }
                    }
                }
            }
        }
    }
}
