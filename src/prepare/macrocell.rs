//! Macrocell value ranges for empty-space skipping (after Open VKL's macrocell grid).
//!
//! The coset-0 index space is cut into cubes of [`CELL`]³ index units. For each cube the grid
//! stores the smallest and largest sample that *any* filter can read while reconstructing at a
//! point inside it: every coset's samples whose index lies within the cube widened by
//! [`MARGIN`] index units on every side, the largest support margin in the filter table
//! ([`FilterDef::margin`](crate::recon::FilterDef), RECONSTRUCTION.md §2–§4: trilinear reads
//! `⌊u⌋ … ⌊u⌋+1`, Catmull-Rom `⌊u⌋−1 … ⌊u⌋+2`, the BCC DC-spline `round(u) ± 1` on coset 0 and
//! `round(u) − 1 ± 1` on coset 1). A convex filter (non-negative weights) stays within that
//! range; one that overshoots declares by how much ([`Bound::Overshoot`], Catmull-Rom's ⅛ of
//! the local spread per axis), and [`MacrocellGrid::ranges_for`] widens the range by it.
//!
//! The grid depends on the volume alone; which cells are empty depends on the transfer function
//! (or isovalue) and is derived from it in `render::skip`, so a new transfer function needs no
//! pass over the volume.

use glam::Vec3;

use crate::recon::{Bound, FilterKind, MAX_MARGIN};
use crate::volume::Volume;

/// Macrocell edge in coset index units.
pub const CELL: usize = 8;
/// Extra index units read around each macrocell (covers every filter's support).
pub const MARGIN: i64 = MAX_MARGIN;

/// Per-macrocell `[min, max]` of the normalised samples, in world geometry.
#[derive(Clone, Debug)]
pub struct MacrocellGrid {
    /// World position of the corner of cell (0,0,0).
    pub origin: Vec3,
    /// World size of one cell per axis.
    pub cell: Vec3,
    /// Cells per axis.
    pub dims: [u32; 3],
    /// `[min, max]` per cell, x fastest, of the samples with data.
    pub ranges: Vec<[f32; 2]>,
    /// Whether the footprint of a cell holds a sample without data (NaN,
    /// [`Volume::no_data`]); empty for a volume without.
    pub holes: Vec<bool>,
}

impl MacrocellGrid {
    /// Builds the grid of `vol` (one pass over the samples).
    pub fn build(vol: &Volume) -> MacrocellGrid {
        let d = vol.dims();
        let cd = d.map(|n| n.div_ceil(CELL).max(1));
        let mut ranges = vec![[f32::INFINITY, f32::NEG_INFINITY]; cd[0] * cd[1] * cd[2]];
        let mut holes = vec![false; if vol.no_data() > 0 { ranges.len() } else { 0 }];
        // Each sample widens every cell whose widened footprint contains its index.
        let cells_of = |i: usize, n_cells: usize| {
            let lo = (i as i64 - MARGIN).div_euclid(CELL as i64).max(0) as usize;
            let hi = ((i as i64 + MARGIN).div_euclid(CELL as i64) as usize).min(n_cells - 1);
            lo..=hi
        };
        for c in 0..vol.lattice().cosets() {
            for k in 0..d[2] {
                for j in 0..d[1] {
                    for i in 0..d[0] {
                        let v = vol.value(vol.index(c, i, j, k));
                        for ck in cells_of(k, cd[2]) {
                            for cj in cells_of(j, cd[1]) {
                                for ci in cells_of(i, cd[0]) {
                                    let cell = ci + cd[0] * (cj + cd[1] * ck);
                                    if v.is_nan() {
                                        // No data (and, were a decode ever to give NaN
                                        // where the volume counts none, the same: a cell
                                        // that is never skipped, not an index out of range).
                                        if holes.is_empty() {
                                            holes = vec![false; ranges.len()];
                                        }
                                        holes[cell] = true;
                                        continue;
                                    }
                                    let r = &mut ranges[cell];
                                    r[0] = r[0].min(v);
                                    r[1] = r[1].max(v);
                                }
                            }
                        }
                    }
                }
            }
        }
        let h = vol.spacing();
        let o = vol.origin();
        MacrocellGrid {
            origin: Vec3::new(o[0] as f32, o[1] as f32, o[2] as f32),
            cell: Vec3::new(h[0] as f32, h[1] as f32, h[2] as f32) * CELL as f32,
            dims: cd.map(|n| n as u32),
            ranges,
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

    #[test]
    fn every_cell_bounds_the_samples_in_its_widened_footprint() {
        for l in Lattice::ALL {
            let vol = sample_box(
                Signal::ML,
                l,
                0.05,
                [-1.0; 3],
                [21, 19, 17],
                Layout::Interleaved,
            )
            .unwrap();
            let g = MacrocellGrid::build(&vol);
            assert_eq!(g.dims, [3, 3, 3]);
            for ck in 0..3i64 {
                for cj in 0..3i64 {
                    for ci in 0..3i64 {
                        let r = g.ranges[(ci + 3 * (cj + 3 * ck)) as usize];
                        for c in 0..l.cosets() {
                            for dk in -MARGIN..CELL as i64 + MARGIN {
                                for dj in -MARGIN..CELL as i64 + MARGIN {
                                    for di in -MARGIN..CELL as i64 + MARGIN {
                                        let v = vol.at(c, ci * 8 + di, cj * 8 + dj, ck * 8 + dk);
                                        assert!(r[0] <= v && v <= r[1], "{l} cell {ci},{cj},{ck}");
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}
