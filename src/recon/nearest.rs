//! Nearest neighbour on CC, BCC and FCC (RECONSTRUCTION.md §4).
//!
//! The value at `p` is the sample whose Voronoi cell contains `p`:
//! * **CC**: `round(u)` with `u = (p − o)/h` per axis (cell: the cube).
//! * **BCC**: round in both cosets, `v₀ = round(u)` and `v₁ = round(u − ½) + ½`, and keep the
//!   closer (cell: the truncated octahedron).
//! * **FCC**: in half-units `U = 2u`, round; if the coordinate sum is odd, move the coordinate
//!   with the largest rounding error one step the other way (Conway–Sloane's rule for D₃; cell:
//!   the rhombic dodecahedron). The coset follows from the parity pattern and the coset index is
//!   `⌊U/2⌋` per axis.
//!
//! The reconstruction is piecewise constant, so its gradient is zero almost everywhere; scenes
//! that shade a nearest-neighbour volume pick `central` or `precomputed` gradients.
//!
//! The packet kernel ([`Field::value8`]) makes the same choices with masks instead of branches
//! and the same operation order (rounding half away from zero, [`simd::round`]), so it picks the
//! same sample as the scalar reference, ties included: one load per point.

use glam::Vec3;

use super::Field;
use super::grid::Grid8;
use super::simd::{self, F8, I8, P8, mask_i};
use crate::lattice::{Lattice, fcc_coset_of};

super::grid::grid_filter! {
    /// Voronoi-nearest sample.
    Nearest,
    "Nearest neighbour on `vol` (any lattice)."
}

impl<'a> Nearest<'a> {
    /// The nearest samples of 8 points (the packet form of [`Nearest::nearest_sample`]).
    #[inline(always)]
    fn value8_kernel<const K: u8>(&self, p: &P8) -> F8 {
        let g = &self.g8;
        let u = g.to_index(p);
        let (c, r) = match self.vol.lattice() {
            Lattice::Cc => (
                I8::ZERO,
                [simd::round(u.x), simd::round(u.y), simd::round(u.z)],
            ),
            Lattice::Bcc => {
                let half = F8::splat(0.5);
                let v0 = [simd::round(u.x), simd::round(u.y), simd::round(u.z)];
                let v1 = [
                    simd::round(u.x - half) + half,
                    simd::round(u.y - half) + half,
                    simd::round(u.z - half) + half,
                ];
                let d2 = |v: &[F8; 3]| {
                    let (dx, dy, dz) = (u.x - v[0], u.y - v[1], u.z - v[2]);
                    dx * dx + dy * dy + dz * dz
                };
                let one = d2(&v1).simd_lt(d2(&v0));
                (
                    mask_i(one) & I8::ONE,
                    [0, 1, 2].map(|k| one.select(v1[k] - half, v0[k])),
                )
            }
            Lattice::Fcc => {
                let two = F8::splat(2.0);
                let uu = [u.x * two, u.y * two, u.z * two];
                let mut r = uu.map(simd::round);
                // rem_euclid(sum, 2) == 1, exactly as the scalar code computes it
                let sum = r[0] + r[1] + r[2];
                let half_sum = sum * F8::splat(0.5);
                let odd = (sum - half_sum.floor() * two).simd_eq(F8::ONE);
                let e = [uu[0] - r[0], uu[1] - r[1], uu[2] - r[2]];
                let a = e.map(|v| v.abs());
                // the first axis with the largest |e| (the scalar tie order)
                let kx = a[0].simd_ge(a[1]) & a[0].simd_ge(a[2]);
                let ky = !kx & a[1].simd_ge(a[2]);
                let kz = !(kx | ky);
                for (k, pick) in [kx, ky, kz].into_iter().enumerate() {
                    let step = e[k].simd_gt(F8::ZERO).select(F8::ONE, -F8::ONE);
                    r[k] += (odd & pick).select(step, F8::ZERO);
                }
                // index ⌊r/2⌋ and parity r − 2⌊r/2⌋ per axis, in float (exact for integers)
                let idx = r.map(|v| (v * F8::splat(0.5)).floor());
                let par = [0, 1, 2].map(|k| mask_i((r[k] - idx[k] * two).simd_eq(F8::ONE)));
                // (even,even,even) → 0, (even,odd,odd) → 1, (odd,even,odd) → 2, (odd,odd,even) → 3
                let c = (par[1] & I8::ONE) + (par[0] & I8::splat(2));
                return g.load::<K>(
                    g.coset(c),
                    g.ax::<0>(Grid8::int(idx[0])),
                    g.ax::<1>(Grid8::int(idx[1])),
                    g.ax::<2>(Grid8::int(idx[2])),
                );
            }
        };
        g.load::<K>(
            g.coset(c),
            g.ax::<0>(Grid8::int(r[0])),
            g.ax::<1>(Grid8::int(r[1])),
            g.ax::<2>(Grid8::int(r[2])),
        )
    }

    /// The coset and index of the sample nearest to `p`.
    pub fn nearest_sample(&self, p: Vec3) -> (usize, [i64; 3]) {
        let u = self.grid.to_index(p);
        match self.vol.lattice() {
            Lattice::Cc => (0, u.round().as_i64vec3().to_array()),
            Lattice::Bcc => {
                let v0 = u.round();
                let v1 = (u - 0.5).round() + 0.5;
                if (u - v1).length_squared() < (u - v0).length_squared() {
                    (1, (v1 - 0.5).as_i64vec3().to_array())
                } else {
                    (0, v0.as_i64vec3().to_array())
                }
            }
            Lattice::Fcc => {
                let uu = u * 2.0;
                let mut r = uu.round();
                if (r.x + r.y + r.z).rem_euclid(2.0) == 1.0 {
                    let e = uu - r;
                    let a = e.abs();
                    let k = if a.x >= a.y && a.x >= a.z {
                        0
                    } else if a.y >= a.z {
                        1
                    } else {
                        2
                    };
                    r[k] += if e[k] > 0.0 { 1.0 } else { -1.0 };
                }
                let ri = r.as_i64vec3().to_array();
                (fcc_coset_of(ri), ri.map(|c| c.div_euclid(2)))
            }
        }
    }
}

impl Field for Nearest<'_> {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        let (c, [i, j, k]) = self.nearest_sample(p);
        self.vol.at(c, i, j, k)
    }
    #[inline]
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        (self.value(p), Vec3::ZERO)
    }
    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        super::grid::by_kind!(self.g8.kind(), K => self.value8_kernel::<K>(p))
    }
    #[inline]
    fn value_gradient8(&self, p: &P8) -> (F8, P8) {
        (
            super::grid::by_kind!(self.g8.kind(), K => self.value8_kernel::<K>(p)),
            P8::splat(Vec3::ZERO),
        )
    }
}
