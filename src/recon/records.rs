//! CC trilinear over voxel records (`volume::records`): the value and the precomputed gradient
//! reconstructed from one load per x-pair of cell corners.
//!
//! The cell, its local coordinates `t` and the clamped corner indices are those of
//! [`Trilinear`]. Each of the cell's 4 x-rows is one load per lane — 8 bytes (two 4-byte
//! records) or 16 bytes (two 8-byte records) — split in registers into the four channels of both
//! corners. The value channel is blended as stored and decoded once (`u·scale + bias`) in
//! [`Trilinear`]'s packet order, so packet values are bit-identical to [`Trilinear`]'s packet
//! values, and the scalar value is [`Trilinear`]'s scalar reference. Gradient component `k` is
//! blended from the integer codes and scaled once, `g_k = q_k · trilinear(n_k)`: within
//! [`Records::gradient_bound`] of [`Precomputed`](super::Precomputed) over [`Trilinear`] (the
//! same blend of the unquantised components), and bit-identical between
//! [`RecordTrilinear::gradient`] and the packet kernel.

use glam::Vec3;

use super::grid::{Grid, Grid8, trilinear_corners, trilinear_corners8};
use super::simd::{F8, I8, P8, gather_pairs, gather_quads};
use super::trilinear::Trilinear;
use super::{Field, Sampler};
use crate::volume::Volume;
use crate::volume::records::{RecordData, Records};

/// Trilinear value and record gradient of a CC volume with [`Records`].
pub struct RecordTrilinear<'a> {
    value: Trilinear<'a>,
    vol: &'a Volume,
    rec: &'a Records,
    grid: Grid,
    g8: Grid8<'a>,
    q: [f32; 3],
}

/// The four channels of a record word (or word pair), as integer codes in `i32` lanes:
/// `[value, g_x, g_y, g_z]`.
#[inline(always)]
fn channels4(w: I8) -> [I8; 4] {
    [
        w & I8::splat(0xff),
        (w << 16) >> 24,
        (w << 8) >> 24,
        w >> 24,
    ]
}

/// [`channels4`] for an 8-byte record split into its low word `lo` and high word `hi`.
#[inline(always)]
fn channels8(lo: I8, hi: I8) -> [I8; 4] {
    [lo & I8::splat(0xffff), lo >> 16, (hi << 16) >> 16, hi >> 16]
}

/// Scalar [`channels4`].
#[inline(always)]
fn scalar4(w: u32) -> [i32; 4] {
    let w = w as i32;
    [w & 0xff, (w << 16) >> 24, (w << 8) >> 24, w >> 24]
}

/// Scalar [`channels8`].
#[inline(always)]
fn scalar8(r: u64) -> [i32; 4] {
    let (lo, hi) = (r as u32 as i32, (r >> 32) as u32 as i32);
    [lo & 0xffff, lo >> 16, (hi << 16) >> 16, hi >> 16]
}

impl<'a> RecordTrilinear<'a> {
    /// The sampler of `vol` (CC, linear storage) and its `records`.
    pub fn new(vol: &'a Volume, records: &'a Records) -> Self {
        let g8 = Grid8::of(vol);
        assert!(
            g8.has_pairs(),
            "records need x-pairs (Records::build checks)"
        );
        RecordTrilinear {
            value: Trilinear::new(vol),
            vol,
            rec: records,
            grid: Grid::of(vol),
            g8,
            q: records.grad_scale(),
        }
    }

    /// The channels `[value code, n_x, n_y, n_z]` of the 8 corners `x + 2y + 4z` of each
    /// lane's cell, and the lanes' local coordinates.
    #[inline(always)]
    fn corners8(&self, p: &P8) -> ([[F8; 8]; 4], P8) {
        let g = &self.g8;
        let (x, [y0, y1], [z0, z1], t) = g.cell8(p);
        let mut c = [[F8::ZERO; 8]; 4];
        for (row, (ys, zs)) in [(y0, z0), (y1, z0), (y0, z1), (y1, z1)]
            .into_iter()
            .enumerate()
        {
            let idx = g.x_pair_index(x, ys, zs);
            // SAFETY: `x_pair_index` starts a pair of in-range samples of a contiguous row, and
            // the records are in the volume's storage order (one record per sample).
            let (lo, hi) = unsafe {
                match self.rec.data() {
                    RecordData::R4(d) => {
                        // (Two hardware gathers, `vpgatherdd` at `idx` and `idx + 1`, measured
                        // 7 % slower per frame on Zen 3: BENCHMARKS.md §8.)
                        let (a, b) = gather_pairs(wide::bytemuck::cast_slice(d), idx);
                        let w = |v: F8| channels4(wide::bytemuck::cast(v));
                        (w(a), w(b))
                    }
                    RecordData::R8(d) => {
                        let [a0, a1, b0, b1] =
                            gather_quads(wide::bytemuck::cast_slice(d), idx << 1);
                        let w = |l: F8, h: F8| {
                            channels8(wide::bytemuck::cast(l), wide::bytemuck::cast(h))
                        };
                        (w(a0, a1), w(b0, b1))
                    }
                }
            };
            let (lo, hi) = g.x_pair_edges(x, lo, hi);
            for k in 0..4 {
                c[k][2 * row] = lo[k].round_float();
                c[k][2 * row + 1] = hi[k].round_float();
            }
        }
        (c, t)
    }

    /// The value from the value codes, in [`Trilinear`]'s packet order (blend, then decode).
    #[inline(always)]
    fn value_of(&self, codes: &[F8; 8], t: &P8) -> F8 {
        let d = self.rec.value_decode();
        let (s, b) = (F8::splat(d.scale), F8::splat(d.bias));
        trilinear_corners8::<false>(codes, t).0 * s + b
    }

    /// The gradient from the gradient codes: blend, then scale by `q_k`.
    #[inline(always)]
    fn gradient_of(&self, c: &[[F8; 8]; 4], t: &P8) -> P8 {
        let g = |k: usize| trilinear_corners8::<false>(&c[k + 1], t).0 * F8::splat(self.q[k]);
        P8 {
            x: g(0),
            y: g(1),
            z: g(2),
        }
    }

    /// The record channels of sample `(x, y, z)`, each index clamped to the volume.
    #[inline(always)]
    fn record_at(&self, x: i64, y: i64, z: i64) -> [i32; 4] {
        let d = self.vol.dims();
        let c = |v: i64, n: usize| v.clamp(0, n as i64 - 1) as usize;
        let i = self.vol.spatial_index(c(x, d[0]), c(y, d[1]), c(z, d[2]));
        match self.rec.data() {
            RecordData::R4(r) => scalar4(r[i]),
            RecordData::R8(r) => scalar8(r[i]),
        }
    }
}

impl Sampler for RecordTrilinear<'_> {
    /// [`Trilinear`]'s scalar value (the records hold the same codes).
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        self.value.value(p)
    }

    /// The scalar reference of the record gradient: the 8 corner records, each component's
    /// codes blended trilinearly and scaled by `q_k` (the packet kernel's order).
    #[inline]
    fn gradient(&self, p: Vec3) -> Vec3 {
        let u = self.grid.to_index(p);
        let i = u.floor();
        let t = u - i;
        let [x, y, z] = i.as_i64vec3().to_array();
        let r: [[i32; 4]; 8] = std::array::from_fn(|n| {
            let (dx, dy, dz) = ((n & 1) as i64, ((n >> 1) & 1) as i64, (n >> 2) as i64);
            self.record_at(x + dx, y + dy, z + dz)
        });
        let g = |k: usize| {
            let c: [f32; 8] = std::array::from_fn(|n| r[n][k + 1] as f32);
            trilinear_corners(&c, t).0 * self.q[k]
        };
        Vec3::new(g(0), g(1), g(2))
    }

    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        let (c, t) = self.corners8(p);
        self.value_of(&c[0], &t)
    }

    #[inline]
    fn gradient8(&self, p: &P8) -> P8 {
        let (c, t) = self.corners8(p);
        self.gradient_of(&c, &t)
    }

    const FUSED: bool = true;

    /// Value and gradient from one set of loads. Inlined into the integrator, so that the
    /// gradient's decoding and blending, used only by packets that turn out opaque, are moved
    /// by the compiler into that branch.
    #[inline(always)]
    fn value_gradient8(&self, p: &P8) -> (F8, P8) {
        let (c, t) = self.corners8(p);
        (self.value_of(&c[0], &t), self.gradient_of(&c, &t))
    }
}
