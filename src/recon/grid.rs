//! World ↔ index mapping shared by the filters.
//!
//! A filter works in coset-0 index space `u = (p − o) / h` (per axis), in which coset `c`'s
//! sample `j` sits at `u = j + o_c`. Lattice points in *half-units* `U = 2u` are integer vectors;
//! for BCC and FCC a half-unit point `P` belongs to the coset given by its parity pattern and has
//! coset index `⌊P/2⌋` per axis (RECONSTRUCTION.md §1.1).
//!
//! [`Grid8`] is the packet form for the SIMD kernels: the same world → index map on 8 points,
//! and the storage address of clamped integer indices in either [`Layout`].

use std::ops::{Add, Mul, Sub};

use glam::Vec3;

use super::simd::{
    F8, I8, P8, gather, gather_compact, gather_pairs, gather_pairs_compact, gather_quads,
    gather_quads_compact, mask_f,
};
use crate::lattice::{Lattice, fcc_coset_of};
use crate::volume::{Layout, SampleSlice, Volume};

/// Origin and spacing of a volume, in `f32` for the hot path.
#[derive(Clone, Copy, Debug)]
pub struct Grid {
    pub origin: Vec3,
    pub h: Vec3,
    pub inv_h: Vec3,
}

impl Grid {
    /// The grid of `vol`.
    pub fn of(vol: &Volume) -> Grid {
        let o = vol.origin();
        let h = vol.spacing();
        let origin = Vec3::new(o[0] as f32, o[1] as f32, o[2] as f32);
        let h = Vec3::new(h[0] as f32, h[1] as f32, h[2] as f32);
        Grid {
            origin,
            h,
            inv_h: h.recip(),
        }
    }

    /// Coset-0 index coordinates of world point `p`.
    #[inline(always)]
    pub fn to_index(&self, p: Vec3) -> Vec3 {
        (p - self.origin) * self.inv_h
    }
}

/// Declares filter `$name<'a>` on a volume: the volume `vol` with its scalar [`Grid`] `grid` and
/// packet [`Grid8`] `g8` (what the kernels and `field_from_eval!` read), and `new(vol)` with the
/// doc line `$new_doc`. The attributes (the filter's documentation) go on the struct.
macro_rules! grid_filter {
    ($(#[$attr:meta])* $name:ident, $new_doc:literal) => {
        $(#[$attr])*
        pub struct $name<'a> {
            vol: &'a $crate::volume::Volume,
            grid: $crate::recon::grid::Grid,
            g8: $crate::recon::grid::Grid8<'a>,
        }

        impl<'a> $name<'a> {
            #[doc = $new_doc]
            pub fn new(vol: &'a $crate::volume::Volume) -> Self {
                $name {
                    vol,
                    grid: $crate::recon::grid::Grid::of(vol),
                    g8: $crate::recon::grid::Grid8::of(vol),
                }
            }
        }
    };
}
pub(crate) use grid_filter;

/// The sample at half-unit lattice point `p` of a BCC or FCC volume (CC: all-even `p`).
#[inline(always)]
pub fn at_half_units(vol: &Volume, p: [i64; 3]) -> f32 {
    let coset = match vol.lattice() {
        Lattice::Cc => 0,
        Lattice::Bcc => (p[0].rem_euclid(2)) as usize,
        Lattice::Fcc => fcc_coset_of(p),
    };
    vol.at(
        coset,
        p[0].div_euclid(2),
        p[1].div_euclid(2),
        p[2].div_euclid(2),
    )
}

/// A number type with a fused multiply-add, `a·b + c` rounded once: `f32::mul_add` for scalars,
/// `vfmadd` on 8 lanes (the crate's `x86-64-v3` baseline has FMA), so the two forms of a kernel
/// written with [`lerp`] round alike and stay bit-identical lane by lane.
pub trait Fma: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> {
    fn fma(self, b: Self, c: Self) -> Self;
}

impl Fma for f32 {
    #[inline(always)]
    fn fma(self, b: f32, c: f32) -> f32 {
        self.mul_add(b, c)
    }
}

impl Fma for F8 {
    #[inline(always)]
    fn fma(self, b: F8, c: F8) -> F8 {
        self.mul_add(b, c)
    }
}

/// `a + (b − a)·s` with one rounding for the product and the sum (`fma(b − a, s, a)`): two
/// operations instead of three, and within half an ulp of the exact `a + (b − a)·s` once
/// `b − a` is formed (which is exact for integer codes, as in voxel records).
#[inline(always)]
pub fn lerp<T: Fma>(a: T, b: T, s: T) -> T {
    (b - a).fma(s, a)
}

/// Trilinear interpolation of corner values `c[x + 2y + 4z]` at local coordinates `t ∈ [0,1]³`,
/// and with `GRAD` its gradient with respect to `t`: `∂f/∂t_x` is the bilinear `(t_y, t_z)`
/// interpolation of the x-differences, and likewise. One operation order for scalars and packets
/// (each blend a fused [`lerp`]), so [`trilinear_corners`] and [`trilinear_corners8`] are
/// bit-identical lane by lane.
#[inline(always)]
fn trilinear<T: Fma, const GRAD: bool>(c: &[T; 8], t: [T; 3]) -> (T, Option<[T; 3]>) {
    // along x
    let x00 = lerp(c[0], c[1], t[0]);
    let x10 = lerp(c[2], c[3], t[0]);
    let x01 = lerp(c[4], c[5], t[0]);
    let x11 = lerp(c[6], c[7], t[0]);
    // along y
    let y0 = lerp(x00, x10, t[1]);
    let y1 = lerp(x01, x11, t[1]);
    let f = lerp(y0, y1, t[2]);
    if !GRAD {
        return (f, None);
    }
    let dx00 = c[1] - c[0];
    let dx10 = c[3] - c[2];
    let dx01 = c[5] - c[4];
    let dx11 = c[7] - c[6];
    let dx = lerp(lerp(dx00, dx10, t[1]), lerp(dx01, dx11, t[1]), t[2]);
    let dy = lerp(x10 - x00, x11 - x01, t[2]);
    let dz = y1 - y0;
    (f, Some([dx, dy, dz]))
}

/// Trilinear interpolation of corner values `c[x + 2y + 4z]` at local coordinates `t ∈ [0,1]³`,
/// with its gradient with respect to `t`.
#[inline(always)]
pub fn trilinear_corners(c: &[f32; 8], t: Vec3) -> (f32, Vec3) {
    let (f, d) = trilinear::<f32, true>(c, t.to_array());
    (f, d.map_or(Vec3::ZERO, Vec3::from_array))
}

/// Packet form of [`trilinear_corners`], with the same operation order (so the results are
/// bit-identical lane by lane). The gradient is only computed when `GRAD` is set (zero if not).
#[inline(always)]
pub fn trilinear_corners8<const GRAD: bool>(c: &[F8; 8], t: &P8) -> (F8, P8) {
    let (f, d) = trilinear::<F8, GRAD>(c, [t.x, t.y, t.z]);
    let [x, y, z] = d.unwrap_or([F8::ZERO; 3]);
    (f, P8 { x, y, z })
}

/// Storage kind `f32` (the `K` parameter of [`Grid8`]'s loads).
pub const F32: u8 = 0;
/// Storage kind `u8`.
pub const U8: u8 = 1;
/// Storage kind `u16`.
pub const U16: u8 = 2;

/// Evaluates `$e` with `$K` a const equal to the storage kind `$kind` ([`Grid8::kind`]), so
/// that `$e` can call a kernel generic over `const K: u8`.
macro_rules! by_kind {
    ($kind:expr, $K:ident => $e:expr) => {
        match $kind {
            $crate::recon::grid::F32 => {
                const $K: u8 = $crate::recon::grid::F32;
                $e
            }
            $crate::recon::grid::U8 => {
                const $K: u8 = $crate::recon::grid::U8;
                $e
            }
            _ => {
                const $K: u8 = $crate::recon::grid::U16;
                $e
            }
        }
    };
}
pub(crate) use by_kind;

/// Largest magnitude an integer lattice coordinate is given before conversion to `i32`.
///
/// Points farther out than this (2²⁸ coset spacings) would overflow `i32` index arithmetic; a
/// coordinate beyond it is clamped first. Per axis that changes nothing (any index below 0 or
/// above `dims − 1` reads the edge sample either way), so the kernels equal the scalar references
/// for every point closer than 2²⁸ spacings, and stay in bounds for every input, NaN included.
pub const INDEX_LIMIT: f32 = (1 << 28) as f32;

/// The storage offset contributed by an index along axis `A` (0 = x, 1 = y, 2 = z), already
/// clamped to `0..dims` by [`Grid8::ax`]; only `Grid8` makes one, so loads built from them stay
/// in bounds.
#[derive(Clone, Copy, Debug)]
pub struct Ax<const A: usize>(I8);

/// The storage offset of a coset (per lane), from [`Grid8::coset`] or [`Grid8::coset_const`].
#[derive(Clone, Copy, Debug)]
pub struct CosetOff(I8);

/// World ↔ index mapping and storage addressing of a volume, for 8-lane packets.
///
/// The storage index of sample `(i, j, k)` of coset `c`, each index clamped to `0..dims`, is
/// `c·coset_stride + (i << x_shift) + j·y_stride + k·z_stride`:
/// * [`Layout::Separate`]: `coset_stride = n_x n_y n_z`, `x_shift = 0`, `y_stride = n_x`,
///   `z_stride = n_x n_y`;
/// * [`Layout::Interleaved`]: `coset_stride = 1`, and the spatial strides are multiplied by the
///   coset count (1, 2 or 4, hence a shift for x).
///
/// This is [`Volume::index`] with [`Volume::at`]'s per-axis clamp-to-edge. In bricked storage
/// (edge `B = 2^b`, [`Volume::spatial_index`]) the axis terms become
/// `(⌊v/B⌋ · S_A + (v mod B) · B^A) · unit` with brick strides `S_A` (`B³`, `N_x B³`,
/// `N_x N_y B³`); x-neighbours are then not always adjacent, so the pair and quad loads are off.
///
/// Compact (`u8`/`u16`) samples are read natively and decoded in registers, `u·scale + bias`,
/// the same two roundings as [`Volume::value`] (`volume::samples`). The storage type is a const
/// parameter `K` of the loads ([`F32`], [`U8`], [`U16`]): each filter's packet kernel is compiled
/// once per type and [`by_kind!`] picks one per call, so a kernel holds no per-load branch (one
/// per load measured up to 1.7× slower on the 16-load FCC DC-spline).
#[derive(Clone, Copy, Debug)]
pub struct Grid8<'a> {
    /// The samples of the volume's storage type ([`Grid8::kind`]); the other two are empty.
    f32s: &'a [f32],
    u8s: &'a [u8],
    u16s: &'a [u16],
    kind: u8,
    scale: F8,
    bias: F8,
    origin: P8,
    inv_h: P8,
    /// `dims − 1` per axis.
    max: [I8; 3],
    x_shift: u32,
    y_stride: I8,
    z_stride: I8,
    /// `log2` of the brick edge (0: linear storage).
    brick_shift: u32,
    /// `B³`, `N_x B³`, `N_x N_y B³` (bricked storage only).
    brick_stride: [I8; 3],
    coset_stride: I8,
    coset_mask: I8,
    nx: i32,
    /// The storage distance of the next row and the next slice (linear storage).
    row_step: usize,
    slice_step: usize,
    /// x-neighbours adjacent in memory (one coset, or separate storage) and at least 2 per row.
    pairs: bool,
    /// As `pairs`, with at least 4 samples per row.
    quads: bool,
}

impl<'a> Grid8<'a> {
    /// The packet grid of `vol`.
    pub fn of(vol: &'a Volume) -> Grid8<'a> {
        let g = Grid::of(vol);
        let [nx, ny, nz] = vol.dims().map(|n| n as i32);
        let cosets = vol.lattice().cosets() as i32;
        let (unit, coset_stride) = match vol.layout() {
            Layout::Separate => (1, vol.coset_stride() as i32),
            Layout::Interleaved => (cosets, 1),
        };
        let _ = nz;
        let b = vol.brick().trailing_zeros();
        let [bx, by, _] = vol.brick_dims().map(|n| n as i32);
        let cube = 1i32 << (3 * b);
        let (data, decode) = vol.samples();
        let (mut f32s, mut u8s, mut u16s): (&[f32], &[u8], &[u16]) = (&[], &[], &[]);
        let kind = match data {
            SampleSlice::F32(d) => {
                f32s = d;
                F32
            }
            SampleSlice::U8(d) => {
                u8s = d;
                U8
            }
            SampleSlice::U16(d) => {
                u16s = d;
                U16
            }
        };
        Grid8 {
            f32s,
            u8s,
            u16s,
            kind,
            scale: F8::splat(decode.scale),
            bias: F8::splat(decode.bias),
            origin: P8::splat(g.origin),
            inv_h: P8::splat(g.inv_h),
            max: [nx - 1, ny - 1, nz - 1].map(I8::splat),
            x_shift: unit.trailing_zeros(),
            y_stride: I8::splat(unit * nx),
            z_stride: I8::splat(unit * nx * ny),
            brick_shift: b,
            brick_stride: [cube, bx * cube, bx * by * cube].map(I8::splat),
            coset_stride: I8::splat(coset_stride),
            coset_mask: I8::splat(cosets - 1),
            nx,
            row_step: (unit * nx) as usize,
            slice_step: (unit * nx * ny) as usize,
            pairs: unit == 1 && nx >= 2 && b == 0,
            quads: unit == 1 && nx >= 4 && b == 0,
        }
    }

    /// The storage type, for [`by_kind!`].
    #[inline(always)]
    pub fn kind(&self) -> u8 {
        self.kind
    }

    /// Whether [`Grid8::load_x_pair_raw`] may be used.
    #[inline(always)]
    pub fn has_pairs(&self) -> bool {
        self.pairs
    }

    /// Whether [`Grid8::load_x_quad_raw`] may be used.
    #[inline(always)]
    pub fn has_quads(&self) -> bool {
        self.quads
    }

    /// Coset-0 index coordinates `(p − o)/h` of the 8 points (the scalar operation order).
    #[inline(always)]
    pub fn to_index(&self, p: &P8) -> P8 {
        P8 {
            x: (p.x - self.origin.x) * self.inv_h.x,
            y: (p.y - self.origin.y) * self.inv_h.y,
            z: (p.z - self.origin.z) * self.inv_h.z,
        }
    }

    /// The trilinear cell of each lane: `u = (p − o)/h`, the integer x-index `⌊u_x⌋`, the
    /// storage offsets of the rows `⌊u_y⌋ + {0, 1}` and slices `⌊u_z⌋ + {0, 1}` (clamped), and
    /// the local coordinates `t = u − ⌊u⌋` (the scalar references' operation order).
    #[inline(always)]
    pub fn cell8(&self, p: &P8) -> (I8, [Ax<1>; 2], [Ax<2>; 2], P8) {
        let u = self.to_index(p);
        let i = P8 {
            x: u.x.floor(),
            y: u.y.floor(),
            z: u.z.floor(),
        };
        let t = P8 {
            x: u.x - i.x,
            y: u.y - i.y,
            z: u.z - i.z,
        };
        let (x, y, z) = (Grid8::int(i.x), Grid8::int(i.y), Grid8::int(i.z));
        let ys = [self.ax::<1>(y), self.ax::<1>(y + I8::ONE)];
        let zs = [self.ax::<2>(z), self.ax::<2>(z + I8::ONE)];
        (x, ys, zs, t)
    }

    /// The world-space scale `1/h` per axis.
    #[inline(always)]
    pub fn inv_h(&self) -> &P8 {
        &self.inv_h
    }

    /// An integral float coordinate as `i32`, limited to `±`[`INDEX_LIMIT`] first.
    #[inline(always)]
    pub fn int(v: F8) -> I8 {
        v.fast_max(F8::splat(-INDEX_LIMIT))
            .fast_min(F8::splat(INDEX_LIMIT))
            .fast_round_int()
    }

    /// Index `v` along axis `A` clamped to `0..dims` (clamp-to-edge).
    #[inline(always)]
    pub fn clamp<const A: usize>(&self, v: I8) -> I8 {
        v.max(I8::ZERO).min(self.max[A])
    }

    /// The storage offset of index `v` along axis `A`, after clamping it to `0..dims`.
    #[inline(always)]
    pub fn ax<const A: usize>(&self, v: I8) -> Ax<A> {
        let v = self.clamp::<A>(v);
        let b = self.brick_shift;
        if b != 0 {
            let m = I8::splat((1 << b) - 1);
            let local = (v & m) << (A as u32 * b);
            return Ax(((v >> b as i32) * self.brick_stride[A] + local) << self.x_shift);
        }
        Ax(match A {
            0 => v << self.x_shift,
            1 => v * self.y_stride,
            _ => v * self.z_stride,
        })
    }

    /// The storage offset of coset `c` per lane (`c` is taken modulo the coset count, which is
    /// 1, 2 or 4).
    #[inline(always)]
    pub fn coset(&self, c: I8) -> CosetOff {
        CosetOff((c & self.coset_mask) * self.coset_stride)
    }

    /// The storage offset of coset `c` in every lane (modulo the coset count).
    #[inline(always)]
    pub fn coset_const(&self, c: i32) -> CosetOff {
        self.coset(I8::splat(c))
    }

    /// The 8 samples at the given coset and clamped indices (scalar loads, [`gather`]).
    #[inline(always)]
    pub fn load<const K: u8>(&self, c: CosetOff, x: Ax<0>, y: Ax<1>, z: Ax<2>) -> F8 {
        self.decode::<K>(self.load_raw::<K>(c, x, y, z))
    }

    /// [`Grid8::load`] without the decoding: the stored values ([`Grid8::decode`]).
    #[inline(always)]
    pub fn load_raw<const K: u8>(&self, c: CosetOff, x: Ax<0>, y: Ax<1>, z: Ax<2>) -> F8 {
        debug_assert_eq!(K, self.kind);
        // SAFETY: every term is a clamped index times its stride, or a coset below the coset
        // count times the coset stride, so the sum is `Volume::index` of an in-range sample.
        let idx = (y.0 + z.0) + (c.0 + x.0);
        // (`K` is the kind of the one non-empty slice: [`by_kind!`] passes `self.kind`.)
        unsafe {
            match K {
                F32 => gather(self.f32s, idx),
                U8 => gather_compact(self.u8s, idx),
                _ => gather_compact(self.u16s, idx),
            }
        }
    }

    /// Stored values → normalised values, `u·scale + bias` (the identity for `f32` storage).
    ///
    /// Decoding is affine, so a filter whose weights sum to 1 may blend the stored values and
    /// decode once: `Σ w_i (s u_i + b) = s Σ w_i u_i + b` (and a derivative, whose weights sum
    /// to 0, is `s Σ w′_i u_i`, [`Grid8::decode_slope`]). Trilinear and tricubic do, which
    /// saves one multiply-add per corner (8 and 64 per point); the result differs from decoding
    /// each corner by rounding only.
    #[inline(always)]
    pub fn decode<const K: u8>(&self, u: F8) -> F8 {
        if K == F32 {
            u
        } else {
            u * self.scale + self.bias
        }
    }

    /// The derivative form of [`Grid8::decode`]: `u·scale` (the identity for `f32` storage).
    #[inline(always)]
    pub fn decode_slope<const K: u8>(&self, u: F8) -> F8 {
        if K == F32 { u } else { u * self.scale }
    }

    /// Coset-0 samples at x-indices `x` and `x + 1` (each clamped to `0..n_x`, as `Volume::at`
    /// does) of the rows `y`, `z`, read as one 64-bit pair per lane ([`gather_pairs`]), as
    /// stored: the caller decodes the blend ([`Grid8::decode`]).
    ///
    /// The pair starts at `clamp(x, 0, n_x − 2)`; at the edges, where the two clamped indices
    /// coincide, the lane takes the one element of the pair both of them name.
    ///
    /// # Panics
    /// Unless [`Grid8::has_pairs`].
    #[inline(always)]
    pub fn load_x_pair_raw<const K: u8>(&self, x: I8, y: Ax<1>, z: Ax<2>) -> (F8, F8) {
        debug_assert_eq!(K, self.kind);
        let idx = self.x_pair_index(x, y, z);
        // SAFETY: `x_pair_index` names two in-range samples of a contiguous row.
        let (lo, hi) = unsafe {
            match K {
                F32 => gather_pairs(self.f32s, idx),
                U8 => gather_pairs_compact(self.u8s, idx),
                _ => gather_pairs_compact(self.u16s, idx),
            }
        };
        let below = mask_f(x.simd_lt(I8::ZERO));
        let above = mask_f(x.simd_ge(I8::splat(self.nx - 1)));
        (above.select(hi, lo), below.select(lo, hi))
    }

    /// The storage index of the x-pair [`Grid8::load_x_pair_raw`] reads for x-index `x` of the rows
    /// `y`, `z`: the pair starts at `clamp(x, 0, n_x − 2)`, so it and its successor are in-range
    /// samples of the row (what another array in the same storage order, such as voxel records,
    /// may read at this index).
    ///
    /// # Panics
    /// Unless [`Grid8::has_pairs`].
    #[inline(always)]
    pub fn x_pair_index(&self, x: I8, y: Ax<1>, z: Ax<2>) -> I8 {
        assert!(self.pairs);
        (y.0 + z.0) + x.max(I8::ZERO).min(I8::splat(self.nx - 2))
    }

    /// For a packet whose cells all lie inside the grid (`0 ≤ x ≤ n_x − 2` and likewise for
    /// `y` and `z`, in every lane), the storage index of each lane's corner `(x, y, z)` and the
    /// offsets of its rows `(y, z)`, `(y + 1, z)`, `(y, z + 1)`, `(y + 1, z + 1)`: there no
    /// index is clamped and no x-edge resolved, so the pairs at `index + offset` are exactly
    /// [`Grid8::x_pair_index`]'s with [`Grid8::x_pair_edges`] a no-op. `None` when any lane's
    /// cell touches the far faces or lies outside (the clamping path), or without pairs.
    #[inline(always)]
    pub fn interior_rows(&self, x: I8, y: I8, z: I8) -> Option<(I8, [usize; 4])> {
        if !self.pairs {
            return None;
        }
        // `0 ≤ v ≤ max − 1` as one signed comparison of the sign-flipped values (an unsigned
        // `v < max`)
        let flip = I8::splat(i32::MIN);
        let below = |v: I8, max: I8| (max ^ flip).simd_gt(v ^ flip);
        let inside = below(x, self.max[0]) & below(y, self.max[1]) & below(z, self.max[2]);
        if inside.to_bitmask() != 0xff {
            return None;
        }
        let (r, s) = (self.row_step, self.slice_step);
        Some((x + y * self.y_stride + z * self.z_stride, [0, r, s, r + s]))
    }

    /// The corners at `x` and `x + 1` from the pair read at [`Grid8::x_pair_index`] (`lo`, `hi`,
    /// any number of channels): at the edges, where the two clamped indices coincide, both
    /// take the one element of the pair they name (as [`Grid8::load_x_pair_raw`] does).
    #[inline(always)]
    pub fn x_pair_edges<const N: usize>(
        &self,
        x: I8,
        lo: [I8; N],
        hi: [I8; N],
    ) -> ([I8; N], [I8; N]) {
        let below = x.simd_lt(I8::ZERO);
        let above = x.simd_ge(I8::splat(self.nx - 1));
        (
            std::array::from_fn(|k| above.select(hi[k], lo[k])),
            std::array::from_fn(|k| below.select(lo[k], hi[k])),
        )
    }

    /// Coset-0 samples at x-indices `s .. s + 4` of the rows `y`, `z`, with
    /// `s = clamp(x, 0, n_x − 4)`, read as one 128-bit load per lane ([`gather_quads`]), as
    /// stored: the caller decodes the blend ([`Grid8::decode`]). The caller maps clamped
    /// indices onto these four (see the tricubic kernel).
    ///
    /// # Panics
    /// Unless [`Grid8::has_quads`].
    #[inline(always)]
    pub fn load_x_quad_raw<const K: u8>(&self, x: I8, y: Ax<1>, z: Ax<2>) -> [F8; 4] {
        assert!(self.quads);
        debug_assert_eq!(K, self.kind);
        let start = self.quad_start(x);
        // SAFETY: `start + 3 ≤ n_x − 1` and x is contiguous (`quads`).
        let idx = (y.0 + z.0) + start;
        unsafe {
            match K {
                F32 => gather_quads(self.f32s, idx),
                U8 => gather_quads_compact(self.u8s, idx),
                _ => gather_quads_compact(self.u16s, idx),
            }
        }
    }

    /// The first x-index [`Grid8::load_x_quad_raw`] reads for `x`.
    #[inline(always)]
    pub fn quad_start(&self, x: I8) -> I8 {
        x.max(I8::ZERO).min(I8::splat(self.nx - 4))
    }
}
