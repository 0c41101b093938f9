//! CC tricubic Catmull-Rom: the tensor product of the Catmull-Rom cubic (interpolating, C¹,
//! approximation order 3; 64 samples). RECONSTRUCTION.md §9.
//!
//! With `u = (p − o)/h`, `i = ⌊u⌋`, `t = u − i`, each axis blends the samples `i−1 … i+2` with
//! the weights
//!
//! ```text
//! w₀ = (−t³ + 2t² − t)/2     w₁ = (3t³ − 5t² + 2)/2
//! w₂ = (−3t³ + 4t² + t)/2    w₃ = (t³ − t²)/2
//! ```
//!
//! They sum to 1 and reproduce `t` and `t²`, so polynomials up to degree 2 are reproduced and the
//! error falls as `h³`. The gradient uses the weight derivatives `w′ₖ`, scaled by `1/h`; it is
//! continuous (the kernel is C¹).
//!
//! The packet kernel ([`Field::value8`]) computes the weights in `F8` with the same formulas and
//! sums in the same order as the scalar reference. Each of the 16 rows `(y, z)` reads its four
//! x-samples with one 128-bit load per lane ([`Grid8::load_x_quad_raw`]) starting at
//! `s = clamp(i − 1, 0, n_x − 4)`. Where the row is clamped at an edge, sample `i − 1 + a` is
//! element `clamp(i − 1 + a) − s` of the quad, so the weights are folded onto the four loaded
//! elements once per packet instead of shuffling the samples in every row: bit-identical inside
//! an `f32` volume, a few ulps off at the clamped edges (the folded weights are summed first).
//! Compact (`u8`/`u16`) samples are blended as stored and decoded once per point
//! ([`Grid8::decode`]: the weights sum to 1, their derivatives to 0), which differs from the
//! reference's decode-then-blend by rounding only.

use std::ops::{AddAssign, Mul};

use glam::Vec3;

use super::Field;
use super::grid::Grid8;
use super::simd::{F8, I8, P8, mask_f};

/// Catmull-Rom weights and their derivatives at `t ∈ [0,1)`.
#[inline(always)]
pub fn catmull_rom(t: f32) -> ([f32; 4], [f32; 4]) {
    let t2 = t * t;
    let t3 = t2 * t;
    (
        [
            0.5 * (-t3 + 2.0 * t2 - t),
            0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
            0.5 * (-3.0 * t3 + 4.0 * t2 + t),
            0.5 * (t3 - t2),
        ],
        [
            0.5 * (-3.0 * t2 + 4.0 * t - 1.0),
            0.5 * (9.0 * t2 - 10.0 * t),
            0.5 * (-9.0 * t2 + 8.0 * t + 1.0),
            0.5 * (3.0 * t2 - 2.0 * t),
        ],
    )
}

/// Packet form of [`catmull_rom`] (the same operation order).
#[inline(always)]
pub fn catmull_rom8(t: F8) -> ([F8; 4], [F8; 4]) {
    let k = F8::splat;
    let t2 = t * t;
    let t3 = t2 * t;
    (
        [
            k(0.5) * (-t3 + k(2.0) * t2 - t),
            k(0.5) * (k(3.0) * t3 - k(5.0) * t2 + k(2.0)),
            k(0.5) * (k(-3.0) * t3 + k(4.0) * t2 + t),
            k(0.5) * (t3 - t2),
        ],
        [
            k(0.5) * (k(-3.0) * t2 + k(4.0) * t - k(1.0)),
            k(0.5) * (k(9.0) * t2 - k(10.0) * t),
            k(0.5) * (k(-9.0) * t2 + k(8.0) * t + k(1.0)),
            k(0.5) * (k(3.0) * t2 - k(2.0) * t),
        ],
    )
}

/// The y and z sums of the tensor product, shared by the scalar and packet kernels (one
/// operation order): `f = Σ_c w_z[c] Σ_b w_y[b] r(b, c)` over the x-row sums `(r, r′) = row(b, c)`
/// (`Σ_a w_a v_a`, `Σ_a w′_a v_a`), and with `GRAD` the index-space gradient
/// `(Σ_c w_z Σ_b w_y r′, Σ_c w_z Σ_b w′_y r, Σ_c w′_z Σ_b w_y r)` (zero without).
/// `w = [w_y, w′_y, w_z, w′_z]`.
#[inline(always)]
fn blend_yz<T, const GRAD: bool>(
    w: [[T; 4]; 4],
    mut row: impl FnMut(usize, usize) -> (T, T),
) -> (T, [T; 3])
where
    T: Copy + Default + AddAssign + Mul<Output = T>,
{
    let [wy, dwy, wz, dwz] = w;
    let mut f = T::default();
    let mut gr = [T::default(); 3];
    for c in 0..4 {
        let mut fz = T::default();
        let mut gx = T::default();
        let mut gy = T::default();
        for b in 0..4 {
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

super::grid::grid_filter! {
    /// Tricubic Catmull-Rom on a CC volume.
    Tricubic,
    "Tricubic Catmull-Rom on `vol`, which must be CC."
}

impl<'a> Tricubic<'a> {
    /// Packet kernel (see the module documentation).
    #[inline(always)]
    fn eval8<const GRAD: bool, const K: u8>(&self, p: &P8) -> (F8, P8) {
        let g = &self.g8;
        let u = g.to_index(p);
        let i = [u.x.floor(), u.y.floor(), u.z.floor()];
        let (wx, dwx) = catmull_rom8(u.x - i[0]);
        let (wy, dwy) = catmull_rom8(u.y - i[1]);
        let (wz, dwz) = catmull_rom8(u.z - i[2]);
        let [x0, y0, z0] = i.map(Grid8::int);
        let off = [-1, 0, 1, 2].map(I8::splat);
        let ys = off.map(|o| g.ax::<1>(y0 + o));
        let zs = off.map(|o| g.ax::<2>(z0 + o));
        // One row: Σ_a w_a v_a and Σ_a w′_a v_a, either from a quad load with folded weights
        // or from 4 scalar loads per lane.
        let quads = g.has_quads();
        let (qw, qdw) = if quads {
            let start = g.quad_start(x0 + off[0]);
            let rel = off.map(|o| g.clamp::<0>(x0 + o) - start);
            let fold = |w: &[F8; 4]| {
                [0, 1, 2, 3].map(|j| {
                    let j = I8::splat(j);
                    (0..4).fold(F8::ZERO, |acc, a| acc + (mask_f(rel[a].simd_eq(j)) & w[a]))
                })
            };
            (fold(&wx), if GRAD { fold(&dwx) } else { dwx })
        } else {
            (wx, dwx)
        };
        let xs = off.map(|o| g.ax::<0>(x0 + o));
        let c0 = g.coset_const(0);
        let row = |y, z| {
            // stored values, decoded once after the blend (`Grid8::decode`)
            let v = if quads {
                g.load_x_quad_raw::<K>(x0 + off[0], y, z)
            } else {
                xs.map(|x| g.load_raw::<K>(c0, x, y, z))
            };
            let mut r = F8::ZERO;
            let mut dr = F8::ZERO;
            for a in 0..4 {
                r += qw[a] * v[a];
                if GRAD {
                    dr += qdw[a] * v[a];
                }
            }
            (r, dr)
        };
        let (f, gr) = blend_yz::<F8, GRAD>([wy, dwy, wz, dwz], |b, c| row(ys[b], zs[c]));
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

    #[inline(always)]
    fn eval<const GRAD: bool>(&self, p: Vec3) -> (f32, Vec3) {
        let u = self.grid.to_index(p);
        let i = u.floor();
        let t = u - i;
        let [x0, y0, z0] = i.as_i64vec3().to_array();
        let (wx, dwx) = catmull_rom(t.x);
        let (wy, dwy) = catmull_rom(t.y);
        let (wz, dwz) = catmull_rom(t.z);
        // The 64 samples `x0 − 1 + a`, `y0 − 1 + b`, `z0 − 1 + c` at `a + 4b + 16c`: four clamped
        // offsets per axis (`Volume::axis_offset`), summed per sample and read at once
        // (`Volume::values_at`).
        let v = self.vol;
        let xs: [usize; 4] = std::array::from_fn(|a| v.axis_offset(0, x0 - 1 + a as i64));
        let ys: [usize; 4] = std::array::from_fn(|b| v.axis_offset(1, y0 - 1 + b as i64));
        let zs: [usize; 4] = std::array::from_fn(|c| v.axis_offset(2, z0 - 1 + c as i64));
        let s: [f32; 64] = v.values_at(std::array::from_fn(|n| {
            xs[n & 3] + ys[(n >> 2) & 3] + zs[n >> 4]
        }));
        let row = |b: usize, c: usize| {
            let mut row = 0.0f32;
            let mut drow = 0.0f32;
            for a in 0..4 {
                let v = s[a + 4 * b + 16 * c];
                row += wx[a] * v;
                if GRAD {
                    drow += dwx[a] * v;
                }
            }
            (row, drow)
        };
        let (f, g) = blend_yz::<f32, GRAD>([wy, dwy, wz, dwz], row);
        (f, Vec3::from_array(g) * self.grid.inv_h)
    }
}

impl Field for Tricubic<'_> {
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
