//! Empty-space skipping: which samples a ray may pass without reconstructing them.
//!
//! A [`SkipGrid`] classifies each macrocell by the value range `[lo, hi]` that any reconstruction
//! inside it can take (`prepare::macrocell`: the range of exactly the samples the filter reads
//! from a point of the cell, its [`Footprint`](crate::recon::footprint::Footprint)):
//!
//! * for DVR, a cell is [`EMPTY`] when the classification's opacity is zero on all of
//!   `[lo, hi]` — a piecewise-linear opacity (the transfer function, or the table that stands
//!   for it, `TransferTable::transparent_on`) is zero on an interval exactly when it is zero at
//!   both ends and at every control point (or table entry) inside, so the test is exact;
//! * for iso, a cell is [`BELOW`] (`hi < iso`) or [`ABOVE`] (`lo ≥ iso`) when the isosurface
//!   cannot pass through it; the sign of `f − iso` is then known without sampling.
//!
//! Two levels: the classes of the fine cells ([`CELL`]³ index units, the macrocells), looked up
//! for the 8 samples of a packet at once, and for DVR a Chebyshev distance field over coarse
//! cells of 2×2×2 fine ones (a coarse cell is empty when all its fine cells are), read once per
//! packet to jump whole runs of empty space. A cell is found from the point's coset-0 index
//! coordinates `u = (p − o)·(1/h)`, computed exactly as the samplers compute them
//! (`recon::grid::Grid`), as `⌊u/C⌋` (the division by a power of two is exact), so a sample
//! lies in the cell of the `⌊u⌋` its filter reads around.
//!
//! Skipped DVR samples would contribute `a' = 0`, and skipped iso samples have a known sign, so
//! the image is exactly the one without skipping. The classes depend only on the ranges and the
//! classification (or isovalue): a new transfer function re-derives them from the same ranges
//! without touching the volume.

use glam::Vec3;

use super::transfer::TransferFunction;
use crate::prepare::macrocell::{CELL, MacrocellGrid};
use crate::recon::simd::{F8, I8, P8};

/// The cell's samples matter (or the class is not known).
pub const MIXED: u8 = 0;
/// DVR: zero opacity everywhere in the cell.
pub const EMPTY: u8 = 1;
/// Iso: every value in the cell is below the isovalue.
pub const BELOW: u8 = 2;
/// Iso: every value in the cell is at or above the isovalue.
pub const ABOVE: u8 = 3;
/// DVR with the adaptive step: not empty, but the corrected opacity stays at most
/// [`SPARSE_OPACITY`] everywhere in the cell, so the march may take every
/// [`STRIDE`]-th sample there ([`super::packet`]). Only a grid built with
/// [`SkipGrid::with_sparse`] has such cells; to occupancy and distances they count as
/// [`MIXED`].
pub const SPARSE: u8 = 4;

/// The adaptive step's threshold: a cell whose corrected opacity (per base step) is at most
/// this everywhere is [`SPARSE`]. A sample there standing for [`STRIDE`] steps has an opacity
/// of at most `1 − (1 − 1/64)⁴ ≈ 6 %`, so however its value varies within those steps, the
/// colour it composites is off by at most that fraction of what the steps would add.
pub const SPARSE_OPACITY: f32 = 1.0 / 64.0;

/// The adaptive step's stride in [`SPARSE`] cells, in base steps (a divisor of 8: a run of 8
/// samples holds whole groups of it).
pub const STRIDE: u32 = 4;

/// The projections' bounds are raised by this much of the range's magnitude
/// ([`SkipGrid::for_extremum`]): `2⁻¹⁴`, far above the rounding of a weighted sum of at most 64
/// samples (each product and sum within `2⁻²⁴` relative, about `64 · 2⁻²⁴ = 2⁻¹⁸` in all, for
/// weights of absolute sum up to 2), and far below any difference a transfer function shows.
pub const EXTREMUM_MARGIN: f32 = 1.0 / 16384.0;

/// Macrocell classes (fine) and, for DVR, distances (coarse), in coset-0 index coordinates.
#[derive(Clone, Debug)]
pub struct SkipGrid {
    origin: Vec3,
    inv_h: Vec3,
    /// World size of a coarse cell per axis.
    coarse_cell: Vec3,
    /// Per axis, broadcast for the packet loop ([`SkipGrid::fine_coords`]): the origin, the
    /// scale `(1/h)/CELL` from world to fine cells, and the last fine cell as `f32`.
    fine_origin: [F8; 3],
    fine_scale: [F8; 3],
    fine_last: [F8; 3],
    /// Fine cells along x and y, broadcast ([`SkipGrid::fine_index`]).
    fine_strides: [I8; 2],
    /// Fine cells per axis.
    dims: [i32; 3],
    /// Per fine cell, its class; followed by [`CLASS_PAD`] bytes that belong to no cell, so that
    /// a 32-bit load at any cell stays in bounds ([`SkipGrid::occupied`]).
    class: Vec<u8>,
    /// Coarse cells per axis (`⌈fine / 2⌉`).
    coarse_dims: [i32; 3],
    /// DVR: per coarse cell, the Chebyshev distance in coarse cells to the nearest one that is
    /// not empty (0 for those cells themselves, at most [`MAX_DISTANCE`]); see
    /// [`SkipGrid::distance_at`]. All zero for iso grids.
    distance: Vec<u8>,
    /// MIP and MinIP ([`SkipGrid::for_extremum`]): per fine cell, `σ·hi` (MIP, `σ = 1`) or
    /// `σ·lo` (MinIP, `σ = −1`) of its range plus [`EXTREMUM_MARGIN`] of its magnitude, `−∞`
    /// for a cell without data; empty otherwise.
    bound: Vec<f32>,
    /// The largest of `bound` (`−∞` when it is empty).
    bound_max: f32,
}

/// The largest distance [`SkipGrid::distance_at`] reports (runs of empty cells longer than this
/// are jumped in several steps).
pub const MAX_DISTANCE: u8 = 64;

/// Bytes after the last fine cell's class (see [`SkipGrid::occupied`]).
const CLASS_PAD: usize = 3;

/// Relative margin on a jump ([`SkipGrid::reach`]) for the rounding of sample positions: a jump
/// of `d − 1` coarse cells is shortened by `d − 1` thousandths of a cell (8 thousandths of an
/// index unit per cell: 16 ulp of `u` in a volume of 8 192 samples a side, where an ulp of `u`
/// is at most 2⁻¹¹).
pub const REACH_MARGIN: f32 = 1e-3;

impl SkipGrid {
    fn with(m: &MacrocellGrid, mut class: Vec<u8>) -> SkipGrid {
        class.extend([MIXED; CLASS_PAD]);
        let dims = m.dims.map(|d| d as i32);
        let coarse_dims = dims.map(|d| (d + 1) / 2);
        let axes = |v: [f32; 3]| v.map(F8::splat);
        SkipGrid {
            origin: m.grid.origin,
            inv_h: m.grid.inv_h,
            coarse_cell: m.grid.h * (2 * CELL) as f32,
            fine_origin: axes(m.grid.origin.to_array()),
            fine_scale: axes((m.grid.inv_h * (1.0 / CELL as f32)).to_array()),
            fine_last: axes(dims.map(|d| (d - 1) as f32)),
            fine_strides: [I8::splat(dims[0]), I8::splat(dims[1])],
            dims,
            class,
            coarse_dims,
            distance: vec![0; (coarse_dims[0] * coarse_dims[1] * coarse_dims[2]) as usize],
            bound: Vec::new(),
            bound_max: f32::NEG_INFINITY,
        }
    }

    /// Fills [`SkipGrid::distance`]: a coarse cell is empty when every fine cell in it is
    /// [`EMPTY`]; then the chessboard distance transform by the two-pass chamfer method with the
    /// 3×3×3 mask of unit weights (Rosenfeld & Pfaltz 1966; exact for the L∞ metric). A forward
    /// raster pass takes `d(c) = min(d(c), 1 + d(n))` over the 13 neighbours `n` that precede
    /// `c`, a backward pass over the 13 that follow; cells outside the grid count as empty (no
    /// ray samples there).
    fn with_distances(mut self) -> SkipGrid {
        let [nx, ny, nz] = self.coarse_dims;
        let at = |x: i32, y: i32, z: i32| (x + nx * (y + ny * z)) as usize;
        let mut d = vec![MAX_DISTANCE; self.distance.len()];
        let [fx, fy, fz] = self.dims;
        for z in 0..fz {
            for y in 0..fy {
                for x in 0..fx {
                    if self.class[(x + fx * (y + fy * z)) as usize] != EMPTY {
                        d[at(x / 2, y / 2, z / 2)] = 0;
                    }
                }
            }
        }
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

    /// DVR classes: [`EMPTY`] where `transparent(lo, hi)` holds for the cell's range (the
    /// classification in use has zero opacity on it, [`transparent_on`] for the transfer
    /// function).
    pub fn for_transfer(
        m: &MacrocellGrid,
        ranges: &[[f32; 2]],
        transparent: impl Fn(f32, f32) -> bool,
    ) -> SkipGrid {
        let class = ranges
            .iter()
            .map(|&[lo, hi]| {
                // A cell with no sample with data (`MacrocellGrid::holes`; an empty range)
                // reconstructs no data everywhere, which is transparent.
                if lo > hi || transparent(lo, hi) {
                    EMPTY
                } else {
                    MIXED
                }
            })
            .collect();
        SkipGrid::with(m, class).with_distances()
    }

    /// Marks the [`MIXED`] cells whose range `sparse(lo, hi)` accepts (the corrected opacity
    /// stays at most [`SPARSE_OPACITY`] on it) as [`SPARSE`], for the adaptive step. `ranges`
    /// are the ones the grid was built from. The distances do not change: a sparse cell is not
    /// empty.
    pub fn with_sparse(
        mut self,
        ranges: &[[f32; 2]],
        sparse: impl Fn(f32, f32) -> bool,
    ) -> SkipGrid {
        for (c, &[lo, hi]) in self.class.iter_mut().zip(ranges) {
            if *c == MIXED && sparse(lo, hi) {
                *c = SPARSE;
            }
        }
        self
    }

    /// Fraction of cells that are [`SPARSE`].
    pub fn sparse_fraction(&self) -> f64 {
        let cells = &self.class[..self.class.len() - CLASS_PAD];
        cells.iter().filter(|&&c| c == SPARSE).count() as f64 / cells.len().max(1) as f64
    }

    /// Iso classes: [`BELOW`] / [`ABOVE`] where the isosurface cannot cross the cell.
    pub fn for_iso(m: &MacrocellGrid, ranges: &[[f32; 2]], iso: f32) -> SkipGrid {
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
        SkipGrid::with(m, class)
    }

    /// Projection bounds (MIP with `sign = 1`, MinIP with `sign = −1`): per fine cell `σ·hi`
    /// or `σ·lo` of its range, the largest value `σ·f` any reconstruction in the cell can
    /// take. A packet whose cells' bounds are all at most the ray's running `max σ·f` cannot
    /// change it, so it is passed unreconstructed ([`SkipGrid::cannot_exceed`]); the extremum,
    /// and so the image, is exactly the one without skipping (max and min are exact in any
    /// order). A cell without data (an empty range) reconstructs no data (NaN, left out of the
    /// extremum), so its bound is `−∞`.
    ///
    /// The bound is raised by [`EXTREMUM_MARGIN`] of the range's magnitude: a filter's weighted
    /// sum is rounded, so a value it reconstructs from samples of at most `hi` can exceed `hi`
    /// by a few ulp, and a ray whose maximum so far is exactly `hi` must still see it.
    pub fn for_extremum(m: &MacrocellGrid, ranges: &[[f32; 2]], sign: f32) -> SkipGrid {
        let bound: Vec<f32> = ranges
            .iter()
            .map(|&[lo, hi]| {
                let margin = lo.abs().max(hi.abs()) * EXTREMUM_MARGIN;
                match () {
                    _ if lo > hi => f32::NEG_INFINITY,
                    _ if sign > 0.0 => hi + margin,
                    _ => -lo + margin,
                }
            })
            .collect();
        let mut grid = SkipGrid::with(m, vec![MIXED; ranges.len()]);
        grid.bound_max = bound.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        grid.bound = bound;
        grid
    }

    /// Whether the grid holds projection bounds ([`SkipGrid::for_extremum`]).
    pub fn is_projection(&self) -> bool {
        !self.bound.is_empty()
    }

    /// The largest projection bound of any cell: once a ray's running `max σ·f` reaches it, no
    /// later sample can change the extremum.
    #[inline(always)]
    pub fn bound_max(&self) -> f32 {
        self.bound_max
    }

    /// Whether the projection bound of every lane's fine cell is at most `best` (a grid from
    /// [`SkipGrid::for_extremum`]).
    #[inline(always)]
    pub fn cannot_exceed(&self, p: &P8, best: f32) -> bool {
        debug_assert!(!self.bound.is_empty(), "not a projection grid");
        let cells = self.cells(p);
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        {
            use std::arch::x86_64::*;
            let i: __m256i = wide::bytemuck::cast(cells);
            // SAFETY: `cells` clamps every index into the grid, which has one bound per cell;
            // AVX2 is enabled at compile time (the `cfg` above).
            unsafe {
                let b = _mm256_i32gather_ps::<4>(self.bound.as_ptr(), i);
                let above = _mm256_cmp_ps::<_CMP_GT_OQ>(b, _mm256_set1_ps(best));
                _mm256_movemask_ps(above) == 0
            }
        }
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
        {
            // SAFETY: `cells` clamps every index into the grid.
            cells
                .to_array()
                .iter()
                .all(|&i| unsafe { *self.bound.get_unchecked(i as usize) } <= best)
        }
    }

    /// Fraction of cells with a class other than [`MIXED`].
    pub fn decided_fraction(&self) -> f64 {
        let cells = &self.class[..self.class.len() - CLASS_PAD];
        cells.iter().filter(|&&c| c != MIXED).count() as f64 / cells.len().max(1) as f64
    }

    /// The class of the fine cell containing each lane of `p` (lanes outside the grid clamp to
    /// it).
    #[inline(always)]
    pub fn classes(&self, p: &P8) -> [u8; 8] {
        let i = self.cells(p).to_array();
        // SAFETY: `cells` clamps every index into the grid.
        i.map(|i| unsafe { *self.class.get_unchecked(i as usize) })
    }

    /// The bit mask of the lanes of `p` whose fine cell is not [`EMPTY`].
    #[inline(always)]
    pub fn occupied(&self, p: &P8) -> u32 {
        self.occupied_cells(self.cells(p))
    }

    /// [`SkipGrid::distance_at`] of lane 0 and the fine cells of all lanes ([`SkipGrid::cells`]),
    /// from one vector computation of the fine cell coordinates: lane 0's coarse cell is its
    /// fine cell halved per axis, `⌊⌊u/4⌋/2⌋ = ⌊u/8⌋` (the scalings by `1/4` and `1/8` are exact,
    /// and clamping to the fine grid then halving clamps to the coarse grid, whose size is
    /// `⌈fine/2⌉`), so the distance is [`SkipGrid::distance_at`]'s bit for bit (a test holds
    /// them equal). Pass the cells to [`SkipGrid::occupied_cells`].
    #[inline(always)]
    pub fn locate(&self, p: &P8) -> (u8, I8) {
        let coords = self.fine_coords(p);
        let fine = self.fine_index(coords);
        let [cx, cy, cz] = coords;
        let [nx, ny, _] = self.coarse_dims;
        let c = |v: I8| v.as_array()[0] >> 1;
        let i = c(cx) + nx * (c(cy) + ny * c(cz));
        // SAFETY: the fine coordinates are clamped into the fine grid, so their halves are
        // inside the coarse grid.
        (unsafe { *self.distance.get_unchecked(i as usize) }, fine)
    }

    /// The bit mask of the lanes whose fine cell (an index from [`SkipGrid::locate`]) is not
    /// [`EMPTY`].
    #[inline(always)]
    pub fn occupied_cells(&self, cells: I8) -> u32 {
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        {
            use std::arch::x86_64::*;
            let i: __m256i = wide::bytemuck::cast(cells);
            // SAFETY: `cells` clamps every index into the grid, and `class` has `CLASS_PAD`
            // bytes past its last cell, so the 4 bytes read at each index are in bounds; AVX2
            // is enabled at compile time (the `cfg` above). One `vpgatherdd` of the 8 cells'
            // bytes (and the 3 after each, masked off) instead of 8 scalar loads and a merge.
            unsafe {
                let w = _mm256_i32gather_epi32::<1>(self.class.as_ptr() as *const i32, i);
                let c = _mm256_and_si256(w, _mm256_set1_epi32(0xff));
                let empty = _mm256_cmpeq_epi32(c, _mm256_set1_epi32(EMPTY as i32));
                !(_mm256_movemask_ps(_mm256_castsi256_ps(empty)) as u32) & 0xff
            }
        }
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
        {
            let i = cells.to_array();
            // SAFETY: the cells are indices into the grid (`cells`, `locate`).
            let classes = i.map(|i| unsafe { *self.class.get_unchecked(i as usize) });
            let c = u64::from_le_bytes(classes) ^ (EMPTY as u64 * 0x0101_0101_0101_0101);
            // a byte is nonzero exactly when its class is not EMPTY; gather each byte's "any
            // bit" into its top bit, then one bit per byte
            let any =
                (c | ((c & 0x7f7f_7f7f_7f7f_7f7f) + 0x7f7f_7f7f_7f7f_7f7f)) & 0x8080_8080_8080_8080;
            ((any >> 7).wrapping_mul(0x0102_0408_1020_4080) >> 56) as u32
        }
    }

    /// The bit masks of the lanes whose fine cell (an index from [`SkipGrid::locate`]) is not
    /// [`EMPTY`], and of those whose cell is [`SPARSE`] (the adaptive step's loop).
    #[inline(always)]
    pub fn occupied_sparse_cells(&self, cells: I8) -> (u32, u32) {
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        {
            use std::arch::x86_64::*;
            let i: __m256i = wide::bytemuck::cast(cells);
            // SAFETY: as in `occupied_cells`: the indices are clamped into the grid, `class`
            // has `CLASS_PAD` bytes past its last cell, and AVX2 is enabled at compile time.
            unsafe {
                let w = _mm256_i32gather_epi32::<1>(self.class.as_ptr() as *const i32, i);
                let c = _mm256_and_si256(w, _mm256_set1_epi32(0xff));
                let mask = |class: u8| {
                    let eq = _mm256_cmpeq_epi32(c, _mm256_set1_epi32(class as i32));
                    _mm256_movemask_ps(_mm256_castsi256_ps(eq)) as u32
                };
                (!mask(EMPTY) & 0xff, mask(SPARSE))
            }
        }
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
        {
            let i = cells.to_array();
            // SAFETY: the cells are indices into the grid (`cells`, `locate`).
            let classes = i.map(|i| unsafe { *self.class.get_unchecked(i as usize) });
            let mask = |class: u8| {
                classes
                    .iter()
                    .enumerate()
                    .fold(0u32, |m, (l, &c)| m | (((c == class) as u32) << l))
            };
            (!mask(EMPTY) & 0xff, mask(SPARSE))
        }
    }

    /// The index of the fine cell containing each lane of `p` (clamped to the grid).
    #[inline(always)]
    fn cells(&self, p: &P8) -> I8 {
        self.fine_index(self.fine_coords(p))
    }

    /// The index into `class` of fine cell coordinates (x fastest).
    #[inline(always)]
    fn fine_index(&self, [cx, cy, cz]: [I8; 3]) -> I8 {
        let [nx, ny] = self.fine_strides;
        cx + nx * (cy + ny * cz)
    }

    /// The fine cell coordinates of each lane of `p`, `⌊u/4⌋` per axis clamped to the grid.
    ///
    /// `u/4 = (p − o)·((1/h)/4)`: a scaling by a power of two commutes with rounding, so this is
    /// `((p − o)·(1/h))/4` bit for bit, the samplers' `u` divided exactly. The clamp is done on
    /// the float, `min(max(u/4, 0), n − 1)` (a NaN lane becomes 0, as `max` returns its second
    /// operand then), and the truncation of a value in `[0, n − 1]` is its floor: the same cell
    /// as `⌊u/4⌋` converted and then clamped, for every input (±∞ and NaN included), in 5
    /// operations per axis instead of 11 with the saturating conversion.
    #[inline(always)]
    fn fine_coords(&self, p: &P8) -> [I8; 3] {
        let cell = |v: F8, a: usize| {
            clamped_trunc(
                (v - self.fine_origin[a]) * self.fine_scale[a],
                self.fine_last[a],
            )
        };
        [cell(p.x, 0), cell(p.y, 1), cell(p.z, 2)]
    }

    /// The distance (in coarse cells, Chebyshev) from the coarse cell containing `p` to the
    /// nearest one that is not empty: every coarse cell whose index differs from this one's by
    /// less than the distance on every axis is empty, and distance 0 means this one is not.
    /// One scalar lookup (the integrator passes a packet's first sample).
    #[inline(always)]
    pub fn distance_at(&self, p: Vec3) -> u8 {
        let u = (p - self.origin) * self.inv_h * (1.0 / (2 * CELL) as f32);
        // `as` saturates and maps NaN to 0; the clamp keeps the index in the grid
        let c = |v: f32, n: i32| (v.floor() as i32).clamp(0, n - 1);
        let [nx, ny, nz] = self.coarse_dims;
        let i = c(u.x, nx) + nx * (c(u.y, ny) + ny * c(u.z, nz));
        // SAFETY: every coordinate is clamped into the grid.
        unsafe { *self.distance.get_unchecked(i as usize) }
    }

    /// Samples a ray with unit direction `dir` and world step `step` can advance while moving
    /// less than one coarse cell along every axis: `min_a(cell_a / |dir_a|) / step`, shortened
    /// by [`REACH_MARGIN`]. From a sample in a coarse cell at distance `d ≥ 1`, the next
    /// `⌊(d − 1)·reach⌋` samples stay within `d − 1` coarse cells on every axis, so in empty
    /// cells.
    #[inline]
    pub fn reach(&self, dir: Vec3, step: f32) -> f32 {
        // The three quotients in one vector division (the same IEEE quotients as three scalar
        // ones, on the chain of divisions that sets up each ray).
        let per_axis = glam::Vec3A::from(self.coarse_cell) / glam::Vec3A::from(dir).abs();
        per_axis.min_element() / step * (1.0 - REACH_MARGIN)
    }

    /// The class of the cell containing `p`.
    pub fn class_at(&self, p: Vec3) -> u8 {
        self.classes(&P8::splat(p))[0]
    }
}

/// `⌊min(max(x, 0), last)⌋` as integers (`last` a whole number; NaN lanes give 0).
#[inline(always)]
fn clamped_trunc(x: F8, last: F8) -> I8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::*;
        // SAFETY: register-only intrinsics; AVX2 is enabled at compile time (the `cfg` above).
        // `vmaxps` returns its second operand (0) when the first is NaN.
        unsafe {
            let x = _mm256_max_ps(wide::bytemuck::cast(x), _mm256_setzero_ps());
            let x = _mm256_min_ps(x, wide::bytemuck::cast(last));
            wide::bytemuck::cast(_mm256_cvttps_epi32(x))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        let (x, last) = (x.to_array(), last.to_array());
        I8::new(std::array::from_fn(|l| {
            let v = if x[l] > 0.0 { x[l] } else { 0.0 };
            (if v < last[l] { v } else { last[l] }) as i32
        }))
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

/// The largest opacity (alpha) of the piecewise-linear `tf` on `[lo, hi]`: at an end or at a
/// control point inside (a piecewise-linear function takes its maximum at one of them). 1 for
/// an empty or NaN range, so that such a cell is never sparse.
pub fn max_alpha_on(tf: &TransferFunction, lo: f32, hi: f32) -> f32 {
    if lo.partial_cmp(&hi).is_none_or(|o| o.is_gt()) {
        return 1.0;
    }
    tf.points
        .iter()
        .filter(|p| p.value > lo && p.value < hi)
        .map(|p| p.rgba[3])
        .fold(tf.eval(lo)[3].max(tf.eval(hi)[3]), f32::max)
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

    fn macrocells(dims: [u32; 3], ranges: Vec<[f32; 2]>) -> MacrocellGrid {
        MacrocellGrid {
            grid: crate::recon::grid::Grid {
                origin: Vec3::ZERO,
                h: Vec3::splat(0.5),
                inv_h: Vec3::splat(2.0),
            },
            footprint: crate::recon::footprint::Footprint::new(0, 1),
            dims,
            ranges,
            holes: Vec::new(),
        }
    }

    #[test]
    fn classes_follow_the_cells() {
        // cells of 4 index units of 0.5: 2 world units
        let ranges = vec![[0.0, 0.1], [0.2, 0.9], [0.6, 0.8], [0.0, 1.0]];
        let m = macrocells([2, 2, 1], ranges.clone());
        let g = SkipGrid::for_iso(&m, &ranges, 0.5);
        assert_eq!(g.class_at(Vec3::new(1.0, 1.0, 0.5)), BELOW);
        assert_eq!(g.class_at(Vec3::new(3.0, 1.0, 0.5)), MIXED);
        assert_eq!(g.class_at(Vec3::new(1.0, 3.0, 0.5)), ABOVE);
        assert_eq!(g.class_at(Vec3::new(9.0, 9.0, 9.0)), MIXED); // clamped to the last cell
        assert_eq!(g.class_at(Vec3::new(1.999_999, 1.0, 0.5)), BELOW);
        assert_eq!(g.class_at(Vec3::new(2.0, 1.0, 0.5)), MIXED);
        assert_eq!(g.decided_fraction(), 0.5);
    }

    #[test]
    fn occupancy_masks_and_distances_follow_the_classes() {
        // 8 fine cells along x (4 coarse), only fine cell 5 holds content
        let ranges: Vec<[f32; 2]> = (0..8)
            .map(|i| if i == 5 { [0.5, 0.6] } else { [0.0, 0.1] })
            .collect();
        let m = macrocells([8, 1, 1], ranges.clone());
        let g = SkipGrid::for_transfer(&m, &ranges, |_, hi| hi < 0.2);
        // lane l at x = 2l + 1 (fine cell l)
        let p = P8::from_points(&std::array::from_fn(|l| {
            Vec3::new(2.0 * l as f32 + 1.0, 0.5, 0.5)
        }));
        assert_eq!(g.occupied(&p), 1 << 5);
        // coarse cell 2 (fine 4, 5) holds content; distances 2, 1, 0, 1
        let d: Vec<u8> = (0..4)
            .map(|c| g.distance_at(Vec3::new(4.0 * c as f32 + 0.1, 0.5, 0.5)))
            .collect();
        assert_eq!(d, vec![2, 1, 0, 1]);
        let all = SkipGrid::for_transfer(&m, &ranges, |_, _| false);
        assert_eq!(all.occupied(&p), 0xff);
    }

    /// The adaptive step's classes: [`SPARSE`] only where a cell is occupied and its range is
    /// accepted; the occupancy and the distances are those of the grid without them; the
    /// gathered masks are the classes lane by lane.
    #[test]
    fn sparse_cells_keep_occupancy_and_distances() {
        // 8 fine cells along x: 0–1 empty, 2–4 faint, 5–7 dense
        let ranges: Vec<[f32; 2]> = (0..8)
            .map(|i| match i {
                0 | 1 => [0.0, 0.1],
                2..=4 => [0.3, 0.4],
                _ => [0.7, 0.9],
            })
            .collect();
        let m = macrocells([8, 1, 1], ranges.clone());
        let plain = SkipGrid::for_transfer(&m, &ranges, |_, hi| hi < 0.2);
        let g = plain.clone().with_sparse(&ranges, |_, hi| hi < 0.5);
        assert_eq!(g.sparse_fraction(), 3.0 / 8.0);
        let p = P8::from_points(&std::array::from_fn(|l| {
            Vec3::new(2.0 * l as f32 + 1.0, 0.5, 0.5)
        }));
        let (_, cells) = g.locate(&p);
        assert_eq!(g.occupied_sparse_cells(cells), (0b1111_1100, 0b0001_1100));
        assert_eq!(g.occupied(&p), plain.occupied(&p));
        for c in 0..4 {
            let q = Vec3::new(4.0 * c as f32 + 0.1, 0.5, 0.5);
            assert_eq!(g.distance_at(q), plain.distance_at(q));
        }
        // lane by lane, at random points of a random grid
        let mut r = crate::test_rng::uniform(5);
        let ranges: Vec<[f32; 2]> = (0..8)
            .map(|_| {
                let v = r();
                [v, v + 0.1]
            })
            .collect();
        let m = macrocells([8, 1, 1], ranges.clone());
        let g = SkipGrid::for_transfer(&m, &ranges, |_, hi| hi < 0.3)
            .with_sparse(&ranges, |lo, _| lo < 0.6);
        for _ in 0..1000 {
            let p = P8::from_points(&std::array::from_fn(|_| {
                Vec3::new(20.0 * r() - 2.0, 0.5, 0.5)
            }));
            let classes = g.classes(&p);
            let want =
                |f: &dyn Fn(u8) -> bool| (0..8).fold(0, |m, l| m | ((f(classes[l]) as u32) << l));
            let (_, cells) = g.locate(&p);
            assert_eq!(
                g.occupied_sparse_cells(cells),
                (want(&|c| c != EMPTY), want(&|c| c == SPARSE))
            );
        }
    }

    /// `locate` is `distance_at` of lane 0 and `occupied` of the packet, bit for bit, at cell
    /// boundaries, outside the grid and for NaN, on a grid whose sizes are odd (a last coarse
    /// cell that holds one fine cell) and whose origin and spacing are not round.
    #[test]
    fn locate_equals_the_distance_and_occupancy_lookups() {
        let dims = [7u32, 5, 3];
        let n = (dims[0] * dims[1] * dims[2]) as usize;
        let mut r = crate::test_rng::uniform(11);
        let ranges: Vec<[f32; 2]> = (0..n)
            .map(|_| if r() < 0.15 { [0.5, 0.6] } else { [0.0, 0.1] })
            .collect();
        let mut m = macrocells(dims, ranges.clone());
        m.grid.origin = Vec3::new(-3.3, 0.7, 1.9);
        m.grid.h = Vec3::new(0.37, 1.1, 2.3);
        m.grid.inv_h = Vec3::ONE / m.grid.h;
        let g = SkipGrid::for_transfer(&m, &ranges, |_, hi| hi < 0.2);
        let extent = m.grid.h * Vec3::new(28.0, 20.0, 12.0);
        for case in 0..20_000 {
            let pts: [Vec3; 8] = std::array::from_fn(|l| {
                let u = Vec3::new(r(), r(), r()) * 1.4 - 0.2;
                let q = m.grid.origin + u * extent;
                match (case + l) % 7 {
                    // exactly on a fine-cell boundary
                    0 => {
                        let k = ((q - m.grid.origin) * m.grid.inv_h / 4.0).floor();
                        m.grid.origin + k * 4.0 * m.grid.h
                    }
                    1 if case % 97 == 0 => Vec3::NAN,
                    _ => q,
                }
            });
            let p = P8::from_points(&pts);
            let (d, cells) = g.locate(&p);
            assert_eq!(d, g.distance_at(pts[0]), "{:?}", pts[0]);
            assert_eq!(g.occupied_cells(cells), g.occupied(&p));
            assert_eq!(cells.to_array(), g.cells(&p).to_array());
        }
    }
}
