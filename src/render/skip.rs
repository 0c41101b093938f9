//! Empty-space skipping: which macrocells a ray may pass without sampling.
//!
//! A [`SkipGrid`] classifies each macrocell by the value range `[lo, hi]` that any reconstruction
//! inside it can take (`prepare::macrocell`):
//!
//! * for DVR, a cell is [`EMPTY`] when the transfer function's opacity is zero on all of
//!   `[lo, hi]` — a piecewise-linear opacity is zero on an interval exactly when it is zero at
//!   both ends and at every control point inside, so the test is exact;
//! * for iso, a cell is [`BELOW`] (`hi < iso`) or [`ABOVE`] (`lo ≥ iso`) when the isosurface
//!   cannot pass through it; the sign of `f − iso` is then known without sampling.
//!
//! The marcher looks up the cell of every sample of a packet and skips the packet when the
//! class decides it: skipped DVR samples would contribute `a' = 0`, and skipped iso samples have
//! a known sign, so the image is exactly the one without skipping. The classes depend only on
//! the ranges and the transfer function (or isovalue): a new transfer function re-derives them
//! from the same ranges without touching the volume.

use glam::Vec3;

use super::transfer::TransferFunction;
use crate::recon::simd::{F8, I8, P8};

/// The cell's samples matter (or the class is not known).
pub const MIXED: u8 = 0;
/// DVR: zero opacity everywhere in the cell.
pub const EMPTY: u8 = 1;
/// Iso: every value in the cell is below the isovalue.
pub const BELOW: u8 = 2;
/// Iso: every value in the cell is at or above the isovalue.
pub const ABOVE: u8 = 3;

/// Macrocell classes in world geometry.
#[derive(Clone, Debug)]
pub struct SkipGrid {
    origin: Vec3,
    cell: Vec3,
    inv_cell: Vec3,
    dims: [i32; 3],
    class: Vec<u8>,
    /// DVR: per cell, the Chebyshev distance in cells to the nearest cell that is not
    /// [`EMPTY`] (0 for those cells themselves, at most [`MAX_DISTANCE`]); see
    /// [`SkipGrid::distance_at`]. All zero for iso grids.
    distance: Vec<u8>,
}

/// The largest distance [`SkipGrid::distance_at`] reports (runs of empty cells longer than this
/// are jumped in several steps).
pub const MAX_DISTANCE: u8 = 64;

impl SkipGrid {
    fn with(origin: Vec3, cell: Vec3, dims: [u32; 3], class: Vec<u8>) -> SkipGrid {
        let n = class.len();
        SkipGrid {
            origin,
            cell,
            inv_cell: cell.recip(),
            dims: dims.map(|d| d as i32),
            class,
            distance: vec![0; n],
        }
    }

    /// Fills [`SkipGrid::distance`] from the classes: the chessboard distance transform by the
    /// two-pass chamfer method with the 3×3×3 mask of unit weights (Rosenfeld & Pfaltz 1966;
    /// exact for the L∞ metric). A forward raster pass takes `d(c) = min(d(c), 1 + d(n))` over
    /// the 13 neighbours `n` that precede `c`, a backward pass over the 13 that follow; cells
    /// outside the grid count as empty (no ray samples there).
    fn with_distances(mut self) -> SkipGrid {
        let [nx, ny, nz] = self.dims;
        let at = |x: i32, y: i32, z: i32| (x + nx * (y + ny * z)) as usize;
        let mut d: Vec<u8> = self
            .class
            .iter()
            .map(|&c| if c == EMPTY { MAX_DISTANCE } else { 0 })
            .collect();
        let offsets: Vec<(i32, i32, i32)> = (-1..=1)
            .flat_map(|z| (-1..=1).flat_map(move |y| (-1..=1).map(move |x| (x, y, z))))
            .filter(|&(x, y, z)| (z, y, x) < (0, 0, 0))
            .collect();
        let mut pass = |cells: &mut dyn Iterator<Item = (i32, i32, i32)>, sign: i32| {
            for (x, y, z) in cells {
                let mut best = d[at(x, y, z)];
                for &(dx, dy, dz) in &offsets {
                    let (a, b, c) = (x + sign * dx, y + sign * dy, z + sign * dz);
                    if (0..nx).contains(&a) && (0..ny).contains(&b) && (0..nz).contains(&c) {
                        best = best.min(d[at(a, b, c)].saturating_add(1));
                    }
                }
                d[at(x, y, z)] = best;
            }
        };
        let forward =
            (0..nz).flat_map(|z| (0..ny).flat_map(move |y| (0..nx).map(move |x| (x, y, z))));
        pass(&mut forward.clone(), 1);
        let mut backward = forward.collect::<Vec<_>>().into_iter().rev();
        pass(&mut backward, -1);
        self.distance = d;
        self
    }

    /// DVR classes: [`EMPTY`] where `transfer` has zero opacity over the cell's range.
    pub fn for_transfer(
        origin: Vec3,
        cell: Vec3,
        dims: [u32; 3],
        ranges: &[[f32; 2]],
        transfer: &TransferFunction,
    ) -> SkipGrid {
        let class = ranges
            .iter()
            .map(|&[lo, hi]| {
                // A cell with no sample with data (`MacrocellGrid::holes`; an empty range)
                // reconstructs no data everywhere, which is transparent.
                if lo > hi || transparent_on(transfer, lo, hi) {
                    EMPTY
                } else {
                    MIXED
                }
            })
            .collect();
        SkipGrid::with(origin, cell, dims, class).with_distances()
    }

    /// Iso classes: [`BELOW`] / [`ABOVE`] where the isosurface cannot cross the cell.
    pub fn for_iso(
        origin: Vec3,
        cell: Vec3,
        dims: [u32; 3],
        ranges: &[[f32; 2]],
        iso: f32,
    ) -> SkipGrid {
        let class = ranges
            .iter()
            .map(|&[lo, hi]| {
                if hi < iso {
                    BELOW
                } else if lo >= iso {
                    ABOVE
                } else {
                    MIXED
                }
            })
            .collect();
        SkipGrid::with(origin, cell, dims, class)
    }

    /// Fraction of cells with a class other than [`MIXED`].
    pub fn decided_fraction(&self) -> f64 {
        self.class.iter().filter(|&&c| c != MIXED).count() as f64 / self.class.len().max(1) as f64
    }

    /// The class of the cell containing each lane of `p` (lanes outside the grid clamp to it).
    #[inline(always)]
    pub fn classes(&self, p: &P8) -> [u8; 8] {
        self.cells(p).to_array().map(|i| self.class[i as usize])
    }

    /// The index of the cell containing each lane of `p` (clamped to the grid).
    #[inline(always)]
    fn cells(&self, p: &P8) -> I8 {
        let cell = |v: F8, o: f32, inv: f32, n: i32| {
            ((v - F8::splat(o)) * F8::splat(inv))
                .floor()
                .trunc_int()
                .max(I8::splat(0))
                .min(I8::splat(n - 1))
        };
        let cx = cell(p.x, self.origin.x, self.inv_cell.x, self.dims[0]);
        let cy = cell(p.y, self.origin.y, self.inv_cell.y, self.dims[1]);
        let cz = cell(p.z, self.origin.z, self.inv_cell.z, self.dims[2]);
        cx + I8::splat(self.dims[0]) * (cy + I8::splat(self.dims[1]) * cz)
    }

    /// The distance (in cells, Chebyshev) from the cell containing lane 0 of `p` — the cell
    /// [`SkipGrid::classes`] finds for it — to the nearest cell that is not [`EMPTY`]: every
    /// cell whose index differs from this one's by less than the distance on every axis is
    /// empty, and distance 0 means lane 0's own cell is not empty.
    #[inline(always)]
    pub fn distance_lane0(&self, p: &P8) -> u8 {
        self.distance[self.cells(p).as_array()[0] as usize]
    }

    /// Samples a ray with unit direction `dir` and world step `step` can advance while moving
    /// less than one cell along every axis: `min_a(cell_a / |dir_a|) / step`. From a sample in
    /// a cell at distance `d ≥ 1`, the next `⌊(d − 1)·reach⌋` samples stay within `d − 1` cells
    /// on every axis, so in empty cells.
    #[inline]
    pub fn reach(&self, dir: Vec3, step: f32) -> f32 {
        (self.cell / dir.abs()).min_element() / step
    }

    /// The class of the cell containing `p`.
    pub fn class_at(&self, p: Vec3) -> u8 {
        self.classes(&P8::splat(p))[0]
    }

    /// The class of the cell containing `ray.at(t)`, and the ray parameter at which the ray
    /// leaves that cell (the nearest far face of the cell's slabs; `+∞` along an axis the ray
    /// does not move on). Points rounded just past the exit are still covered by the cell's
    /// range: the ranges include a margin of 2 index units around every cell.
    #[inline]
    pub fn cell_exit(&self, ray: &super::Ray, inv_dir: Vec3, t: f32) -> (u8, f32) {
        let p = ray.at(t);
        let c = ((p - self.origin) * self.inv_cell)
            .floor()
            .as_ivec3()
            .clamp(glam::IVec3::ZERO, glam::IVec3::from(self.dims) - 1);
        let lin = c.x + self.dims[0] * (c.y + self.dims[1] * c.z);
        let lo = self.origin + c.as_vec3() * self.cell;
        let far = Vec3::select(ray.dir.cmpgt(Vec3::ZERO), lo + self.cell, lo);
        // an axis the ray does not move along never ends the cell
        let t_axis = Vec3::select(
            ray.dir.cmpne(Vec3::ZERO),
            (far - ray.origin) * inv_dir,
            Vec3::INFINITY,
        );
        let exit = t_axis.x.min(t_axis.y).min(t_axis.z);
        (self.class[lin as usize], exit)
    }
}

/// Whether the piecewise-linear opacity of `tf` is zero on all of `[lo, hi]`.
pub fn transparent_on(tf: &TransferFunction, lo: f32, hi: f32) -> bool {
    if lo.partial_cmp(&hi).is_none_or(|o| o.is_gt()) {
        return false; // empty or NaN range
    }
    tf.eval(lo)[3] == 0.0
        && tf.eval(hi)[3] == 0.0
        && tf
            .points
            .iter()
            .filter(|p| p.value > lo && p.value < hi)
            .all(|p| p.rgba[3] == 0.0)
}

/// Whether `tf` has any interval of zero opacity within `[lo, hi]` worth a skip grid.
pub fn has_transparent_range(tf: &TransferFunction, lo: f32, hi: f32) -> bool {
    // Zero at an end of the data range, or at any control point inside it.
    tf.eval(lo)[3] == 0.0
        || tf.eval(hi)[3] == 0.0
        || tf
            .points
            .iter()
            .any(|p| p.value > lo && p.value < hi && p.rgba[3] == 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::transfer::ControlPoint;

    fn tf(points: &[(f32, f32)]) -> TransferFunction {
        TransferFunction::new(
            points
                .iter()
                .map(|&(value, a)| ControlPoint {
                    value,
                    rgba: [1.0, 1.0, 1.0, a],
                })
                .collect(),
        )
        .unwrap()
    }

    #[test]
    fn transparency_test_is_exact_for_piecewise_linear_opacity() {
        let t = tf(&[(0.0, 0.0), (0.3, 0.0), (0.5, 0.4), (0.7, 0.0), (1.0, 0.0)]);
        assert!(transparent_on(&t, 0.0, 0.3));
        assert!(transparent_on(&t, 0.7, 1.0));
        assert!(!transparent_on(&t, 0.29, 0.31));
        assert!(!transparent_on(&t, 0.2, 0.8)); // endpoints transparent, the peak inside is not
        assert!(has_transparent_range(&t, 0.0, 1.0));
        let opaque = tf(&[(0.0, 0.1), (1.0, 0.5)]);
        assert!(!has_transparent_range(&opaque, 0.0, 1.0));
    }

    #[test]
    fn classes_follow_the_cells() {
        let ranges = [[0.0, 0.1], [0.2, 0.9], [0.6, 0.8], [0.0, 1.0]];
        let g = SkipGrid::for_iso(Vec3::ZERO, Vec3::splat(2.0), [2, 2, 1], &ranges, 0.5);
        assert_eq!(g.class_at(Vec3::new(1.0, 1.0, 0.5)), BELOW);
        assert_eq!(g.class_at(Vec3::new(3.0, 1.0, 0.5)), MIXED);
        assert_eq!(g.class_at(Vec3::new(1.0, 3.0, 0.5)), ABOVE);
        assert_eq!(g.class_at(Vec3::new(9.0, 9.0, 9.0)), MIXED); // clamped to the last cell
        assert_eq!(g.decided_fraction(), 0.5);
    }
}
