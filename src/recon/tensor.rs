//! Tensor-product kernels on a CC volume: the one scalar reference and 8-lane kernel shared by
//! every separable filter with `N` taps per axis (RECONSTRUCTION.md §9): Catmull-Rom
//! ([`super::cubic`]) and the cubic and quadratic B-splines ([`super::bspline`]).
//!
//! With `u = (p − o)/h`, a kernel picks a base index `i = base(u)` per axis (`⌊u⌋` for the
//! cubics, `⌊u + ½⌋` for the quadratic) and `t = u − i`; the taps are `i − 1 … i − 2 + N`, weighted
//! by `w_a(t)`, and
//!
//! ```text
//! f(p) = Σ_c w_c(t_z) Σ_b w_b(t_y) Σ_a w_a(t_x) F(i_x − 1 + a, i_y − 1 + b, i_z − 1 + c)
//! ```
//!
//! The gradient uses the weight derivatives `w′` on one axis at a time, scaled by `1/h`. `F` is
//! the volume the filter reads: samples for an interpolating kernel, spline coefficients for a
//! B-spline (`recon::prefilter`). Indices are clamped to the volume (clamp-to-edge), the
//! boundary every bravais filter uses and the one the B-spline prefilter solves for.
//!
//! The packet kernel computes the weights in `F8` with the same formulas and sums in the same
//! order as the scalar reference. Each of the `N²` rows `(y, z)` reads its x-taps with one
//! 128-bit load per lane ([`Grid8::load_x_quad_raw`]) starting at
//! `s = clamp(i − 1, 0, n_x − 4)`. Where the row is clamped at an edge, tap `i − 1 + a` is
//! element `clamp(i − 1 + a) − s` of the quad, so the weights are folded onto the four loaded
//! elements once per packet instead of shuffling the samples in every row: bit-identical inside
//! an `f32` volume, a few ulps off at the clamped edges (the folded weights are summed first).
//! Compact (`u8`/`u16`) samples are blended as stored and decoded once per point
//! ([`Grid8::decode`]: the weights sum to 1, their derivatives to 0), which differs from the
//! reference's decode-then-blend by rounding only.

use std::marker::PhantomData;
use std::ops::{AddAssign, Mul};

use glam::Vec3;

use super::Field;
use super::grid::{Grid, Grid8};
use super::simd::{F8, I8, P8, mask_f};
use crate::volume::Volume;

/// The weights of an `N`-tap separable kernel (`N ≤ 4`, taps `base − 1 …`).
pub trait Weights<const N: usize> {
    /// The base index of `u` (an integral value).
    fn base(u: f32) -> f32;
    /// [`Weights::base`] of 8 lanes (the same operations).
    fn base8(u: F8) -> F8;
    /// The weights at `t = u − base(u)` and their derivatives.
    fn at(t: f32) -> ([f32; N], [f32; N]);
    /// [`Weights::at`] of 8 lanes (the same operation order).
    fn at8(t: F8) -> ([F8; N], [F8; N]);
}

/// The y and z sums of the tensor product, shared by the scalar and packet kernels (one
/// operation order): `f = Σ_c w_z[c] Σ_b w_y[b] r(b, c)` over the x-row sums `(r, r′) = row(b, c)`
/// (`Σ_a w_a v_a`, `Σ_a w′_a v_a`), and with `GRAD` the index-space gradient
/// `(Σ_c w_z Σ_b w_y r′, Σ_c w_z Σ_b w′_y r, Σ_c w′_z Σ_b w_y r)` (zero without).
/// `w = [w_y, w′_y, w_z, w′_z]`.
#[inline(always)]
fn blend_yz<T, const N: usize, const GRAD: bool>(
    w: [[T; N]; 4],
    mut row: impl FnMut(usize, usize) -> (T, T),
) -> (T, [T; 3])
where
    T: Copy + Default + AddAssign + Mul<Output = T>,
{
    let [wy, dwy, wz, dwz] = w;
    let mut f = T::default();
    let mut gr = [T::default(); 3];
    for c in 0..N {
        let mut fz = T::default();
        let mut gx = T::default();
        let mut gy = T::default();
        for b in 0..N {
            let (r, dr) = row(b, c);
            fz += wy[b] * r;
            if GRAD {
                gx += wy[b] * dr;
                gy += dwy[b] * r;
            }
        }
        f += wz[c] * fz;
        if GRAD {
            gr[0] += wz[c] * gx;
            gr[1] += wz[c] * gy;
            gr[2] += dwz[c] * fz;
        }
    }
    (f, gr)
}

/// A separable `N`-tap kernel `W` on a CC volume (samples or coefficients).
pub struct Tensor<'a, W, const N: usize> {
    vol: &'a Volume,
    grid: Grid,
    g8: Grid8<'a>,
    weights: PhantomData<fn() -> W>,
}

impl<'a, W: Weights<N>, const N: usize> Tensor<'a, W, N> {
    /// The kernel on `vol`, which must be CC.
    pub fn new(vol: &'a Volume) -> Self {
        Tensor {
            vol,
            grid: Grid::of(vol),
            g8: Grid8::of(vol),
            weights: PhantomData,
        }
    }

    /// Packet kernel (see the module documentation).
    #[inline(always)]
    fn eval8<const GRAD: bool, const K: u8>(&self, p: &P8) -> (F8, P8) {
        let g = &self.g8;
        let u = g.to_index(p);
        let i = [W::base8(u.x), W::base8(u.y), W::base8(u.z)];
        let (wx, dwx) = W::at8(u.x - i[0]);
        let (wy, dwy) = W::at8(u.y - i[1]);
        let (wz, dwz) = W::at8(u.z - i[2]);
        let [x0, y0, z0] = i.map(Grid8::int);
        let off: [I8; N] = std::array::from_fn(|a| I8::splat(a as i32 - 1));
        let ys = off.map(|o| g.ax::<1>(y0 + o));
        let zs = off.map(|o| g.ax::<2>(z0 + o));
        // One row: Σ_a w_a v_a and Σ_a w′_a v_a, either from a quad load with folded weights
        // or from N scalar loads per lane.
        let quads = g.has_quads();
        let fold = |w: &[F8; N], rel: &[I8; N]| -> [F8; 4] {
            [0, 1, 2, 3].map(|j| {
                let j = I8::splat(j);
                (0..N).fold(F8::ZERO, |acc, a| acc + (mask_f(rel[a].simd_eq(j)) & w[a]))
            })
        };
        let (qw, qdw) = if quads {
            let start = g.quad_start(x0 + off[0]);
            let rel = off.map(|o| g.clamp::<0>(x0 + o) - start);
            (
                fold(&wx, &rel),
                if GRAD {
                    fold(&dwx, &rel)
                } else {
                    [F8::ZERO; 4]
                },
            )
        } else {
            ([F8::ZERO; 4], [F8::ZERO; 4])
        };
        let xs = off.map(|o| g.ax::<0>(x0 + o));
        let c0 = g.coset_const(0);
        let row = |y, z| {
            // stored values, decoded once after the blend (`Grid8::decode`)
            let mut r = F8::ZERO;
            let mut dr = F8::ZERO;
            if quads {
                let v = g.load_x_quad_raw::<K>(x0 + off[0], y, z);
                for a in 0..4 {
                    r += qw[a] * v[a];
                    if GRAD {
                        dr += qdw[a] * v[a];
                    }
                }
            } else {
                for a in 0..N {
                    let v = g.load_raw::<K>(c0, xs[a], y, z);
                    r += wx[a] * v;
                    if GRAD {
                        dr += dwx[a] * v;
                    }
                }
            }
            (r, dr)
        };
        let (f, gr) = blend_yz::<F8, N, GRAD>([wy, dwy, wz, dwz], |b, c| row(ys[b], zs[c]));
        let s = g.inv_h();
        let d = |v: F8| g.decode_slope::<K>(v);
        (
            g.decode::<K>(f),
            P8 {
                x: d(gr[0]) * s.x,
                y: d(gr[1]) * s.y,
                z: d(gr[2]) * s.z,
            },
        )
    }

    /// Scalar reference (see the module documentation).
    #[inline(always)]
    fn eval<const GRAD: bool>(&self, p: Vec3) -> (f32, Vec3) {
        let u = self.grid.to_index(p);
        let i = Vec3::new(W::base(u.x), W::base(u.y), W::base(u.z));
        let t = u - i;
        let [x0, y0, z0] = i.as_i64vec3().to_array();
        let (wx, dwx) = W::at(t.x);
        let (wy, dwy) = W::at(t.y);
        let (wz, dwz) = W::at(t.z);
        // The taps `x0 − 1 + a`, `y0 − 1 + b`, `z0 − 1 + c`: N clamped offsets per axis
        // (`Volume::axis_offset`), summed per tap and read a row at a time
        // (`Volume::values_at`).
        let v = self.vol;
        let xs: [usize; N] = std::array::from_fn(|a| v.axis_offset(0, x0 - 1 + a as i64));
        let ys: [usize; N] = std::array::from_fn(|b| v.axis_offset(1, y0 - 1 + b as i64));
        let zs: [usize; N] = std::array::from_fn(|c| v.axis_offset(2, z0 - 1 + c as i64));
        let row = |b: usize, c: usize| {
            let s: [f32; N] = v.values_at(xs.map(|x| x + ys[b] + zs[c]));
            let mut row = 0.0f32;
            let mut drow = 0.0f32;
            for a in 0..N {
                row += wx[a] * s[a];
                if GRAD {
                    drow += dwx[a] * s[a];
                }
            }
            (row, drow)
        };
        let (f, g) = blend_yz::<f32, N, GRAD>([wy, dwy, wz, dwz], row);
        (f, Vec3::from_array(g) * self.grid.inv_h)
    }
}

impl<W: Weights<N>, const N: usize> Field for Tensor<'_, W, N> {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        self.eval::<false>(p).0
    }
    #[inline]
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        self.eval::<true>(p)
    }
    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        super::grid::by_kind!(self.g8.kind(), K => self.eval8::<false, K>(p).0)
    }
    #[inline]
    fn value_gradient8(&self, p: &P8) -> (F8, P8) {
        super::grid::by_kind!(self.g8.kind(), K => self.eval8::<true, K>(p))
    }
}
