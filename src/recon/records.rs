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

use super::grid::{Grid, Grid8, lerp, trilinear_corners};
use super::simd::{F8, I8, P8, gather_pairs, gather_pairs_at, gather_quads};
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

/// A corner's record as loaded: one 32-bit word per lane (4-byte records, `[I8; 1]`) or the
/// low and high words of an 8-byte record (`[I8; 2]`).
trait Word: Copy {
    /// Channel `K` (0 = value, 1–3 = `n_x`, `n_y`, `n_z`) as integer codes in `i32` lanes.
    fn channel<const K: usize>(self) -> I8;
}

/// 4-byte records: `u8` value in the low byte, then three `i8` gradient codes.
impl Word for [I8; 1] {
    #[inline(always)]
    fn channel<const K: usize>(self) -> I8 {
        let w = self[0];
        match K {
            0 => w & I8::splat(0xff),
            1 => (w << 16) >> 24,
            2 => (w << 8) >> 24,
            _ => w >> 24,
        }
    }
}

/// 8-byte records: `u16` value, then three `i16` gradient codes.
impl Word for [I8; 2] {
    #[inline(always)]
    fn channel<const K: usize>(self) -> I8 {
        let [lo, hi] = self;
        match K {
            0 => lo & I8::splat(0xffff),
            1 => lo >> 16,
            2 => (hi << 16) >> 16,
            _ => hi >> 16,
        }
    }
}

/// The record words of the 8 corners of each lane's cell, `[x, x + 1]` per row, the rows in
/// the order `(y, z)`, `(y + 1, z)`, `(y, z + 1)`, `(y + 1, z + 1)`, with the local coordinates
/// `t`: what [`RecordTrilinear::rows8`] loads, blended by [`Rows::blend`].
struct Rows<W> {
    rows: [[W; 2]; 4],
    t: P8,
}

impl<W: Word> Rows<W> {
    /// Channel `K` blended trilinearly from its integer codes, in the order of
    /// [`trilinear_corners8`](super::grid::trilinear_corners8) (along x per row, then y, then
    /// z; each a fused [`lerp`]), so the result is bit-identical to it on the
    /// corners' codes. Each channel is extracted from
    /// the words in registers where it is used: no array of per-channel corners is built.
    #[inline(always)]
    fn blend<const K: usize>(&self) -> F8 {
        let t = &self.t;
        let x = |r: usize| {
            let [a, b] = self.rows[r];
            lerp(
                a.channel::<K>().round_float(),
                b.channel::<K>().round_float(),
                t.x,
            )
        };
        let (x00, x10, x01, x11) = (x(0), x(1), x(2), x(3));
        lerp(lerp(x00, x10, t.y), lerp(x01, x11, t.y), t.z)
    }
}

/// Scalar channels of a 4-byte record (as `Word for [I8; 1]`).
#[inline(always)]
fn scalar4(w: u32) -> [i32; 4] {
    let w = w as i32;
    [w & 0xff, (w << 16) >> 24, (w << 8) >> 24, w >> 24]
}

/// Scalar channels of an 8-byte record (as `Word for [I8; 2]`).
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

    /// The record words of the 8 corners of each lane's cell ([`Rows`]): one load per lane
    /// and row, a pair of words at `x`, `x + 1` ([`gather_pairs`] for 4-byte records,
    /// [`gather_quads`] for 8-byte ones), resolved at the x-edges on the words.
    ///
    /// A packet whose cells are all inside the grid ([`Grid8::interior_rows`], nearly every
    /// packet) reads its 4 rows at constant offsets from one index vector (`load_at`), without
    /// the per-row clamps and edge selects; the others take the clamping path (`load`). Both
    /// read the same words.
    #[inline(always)]
    fn rows8<const N: usize>(
        &self,
        p: &P8,
        load: impl Fn(I8) -> ([I8; N], [I8; N]),
        load_at: impl Fn(&[i32; 8], usize) -> ([I8; N], [I8; N]),
    ) -> Rows<[I8; N]> {
        let g = &self.g8;
        let u = g.to_index(p);
        let (fx, fy, fz) = (u.x.floor(), u.y.floor(), u.z.floor());
        let (ix, iy, iz) = (Grid8::int(fx), Grid8::int(fy), Grid8::int(fz));
        if let Some((idx, offsets)) = g.interior_rows(ix, iy, iz) {
            let i = idx.to_array();
            let row = |off| {
                let (a, b) = load_at(&i, off);
                [a, b]
            };
            let t = P8 {
                x: u.x - fx,
                y: u.y - fy,
                z: u.z - fz,
            };
            let [o0, o1, o2, o3] = offsets;
            // (each row by name: `offsets.map(row)` was left a call per row)
            return Rows {
                rows: [row(o0), row(o1), row(o2), row(o3)],
                t,
            };
        }
        let (x, [y0, y1], [z0, z1], t) = g.cell8(p);
        let row = |ys, zs| {
            let (a, b) = load(g.x_pair_index(x, ys, zs));
            let (a, b) = g.x_pair_edges(x, a, b);
            [a, b]
        };
        Rows {
            rows: [row(y0, z0), row(y1, z0), row(y0, z1), row(y1, z1)],
            t,
        }
    }

    /// Runs `f` on the packet's [`Rows`] of whichever record size the volume has: one branch
    /// per packet, on a constant of the frame.
    #[inline(always)]
    fn with_rows<R>(&self, p: &P8, f: impl RowsFn<R>) -> R {
        // SAFETY: `x_pair_index` starts a pair of in-range samples of a contiguous row, and
        // so does `interior_rows`'s index plus any of its row offsets (every lane's cell is
        // inside the grid, so its farthest pair ends at the last sample at most); the records
        // are in the volume's storage order (one record per sample), so the pair (4-byte
        // records) or the four words of the pair (8-byte records) are in bounds.
        match self.rec.data() {
            RecordData::R4(d) => {
                let d: &[f32] = wide::bytemuck::cast_slice(d);
                // (Two hardware gathers, `vpgatherdd` at `idx` and `idx + 1`, measured 7 %
                // slower per frame on Zen 3: BENCHMARKS.md §8.)
                let c = wide::bytemuck::cast::<F8, I8>;
                f.call(self.rows8(
                    p,
                    |idx| {
                        let (a, b) = unsafe { gather_pairs(d, idx) };
                        ([c(a)], [c(b)])
                    },
                    |i, off| {
                        let (a, b) = unsafe { gather_pairs_at(d, i, off) };
                        ([c(a)], [c(b)])
                    },
                ))
            }
            RecordData::R8(d) => {
                let d: &[f32] = wide::bytemuck::cast_slice(d);
                let c = wide::bytemuck::cast::<F8, I8>;
                let quads = |idx: I8| {
                    let [a0, a1, b0, b1] = unsafe { gather_quads(d, idx << 1) };
                    ([c(a0), c(a1)], [c(b0), c(b1)])
                };
                f.call(self.rows8(p, quads, |i, off| {
                    quads(I8::new(*i) + I8::splat(off as i32))
                }))
            }
        }
    }

    /// The value from the value codes, in [`Trilinear`]'s packet order (blend, then decode).
    #[inline(always)]
    fn value_of<W: Word>(&self, rows: &Rows<W>) -> F8 {
        let d = self.rec.value_decode();
        rows.blend::<0>() * F8::splat(d.scale) + F8::splat(d.bias)
    }

    /// The gradient from the gradient codes: blend, then scale by `q_k`.
    #[inline(always)]
    fn gradient_of<W: Word>(&self, rows: &Rows<W>) -> P8 {
        P8 {
            x: rows.blend::<1>() * F8::splat(self.q[0]),
            y: rows.blend::<2>() * F8::splat(self.q[1]),
            z: rows.blend::<3>() * F8::splat(self.q[2]),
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
        self.with_rows(p, Value(self))
    }

    #[inline]
    fn gradient8(&self, p: &P8) -> P8 {
        self.with_rows(p, Gradient(self))
    }

    const FUSED: bool = true;

    /// Value and gradient from one set of loads. Inlined into the integrator, so that the
    /// gradient's decoding and blending, used only by packets that turn out opaque, are moved
    /// by the compiler into that branch.
    #[inline(always)]
    fn value_gradient8(&self, p: &P8) -> (F8, P8) {
        self.with_rows(p, Both(self))
    }
}

/// What [`RecordTrilinear::with_rows`] computes from a packet's [`Rows`], for either record
/// size (a closure cannot be generic over the word type).
trait RowsFn<R> {
    fn call<W: Word>(self, rows: Rows<W>) -> R;
}

struct Value<'s, 'a>(&'s RecordTrilinear<'a>);
struct Gradient<'s, 'a>(&'s RecordTrilinear<'a>);
struct Both<'s, 'a>(&'s RecordTrilinear<'a>);

impl RowsFn<F8> for Value<'_, '_> {
    #[inline(always)]
    fn call<W: Word>(self, rows: Rows<W>) -> F8 {
        self.0.value_of(&rows)
    }
}

impl RowsFn<P8> for Gradient<'_, '_> {
    #[inline(always)]
    fn call<W: Word>(self, rows: Rows<W>) -> P8 {
        self.0.gradient_of(&rows)
    }
}

impl RowsFn<(F8, P8)> for Both<'_, '_> {
    #[inline(always)]
    fn call<W: Word>(self, rows: Rows<W>) -> (F8, P8) {
        (self.0.value_of(&rows), self.0.gradient_of(&rows))
    }
}
