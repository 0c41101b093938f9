//! The FCC six-direction box spline: the box spline of the six nearest-neighbour directions
//! `(1,±1,0), (1,0,±1), (0,1,±1)` (degree 3, C¹, approximation order 3, 16 coefficients per
//! point) of Kim, Entezari and Peters ("Box spline reconstruction on the face-centered cubic
//! lattice", IEEE Vis 2008; fast piecewise-polynomial evaluation after Kim & Peters, Numerical
//! Algorithms 2009). RECONSTRUCTION.md §9.
//!
//! It does not interpolate: it reads coefficients (`recon::prefilter`), and its weights are
//! non-negative.
//!
//! **Evaluation.** Its knot planes are `x, y, z ∈ ℤ` and `±x ± y ± z` odd (half-units), which cut
//! space into the octants of the octahedra around the lattice points (cell A) and regular
//! tetrahedra (cell C); no symmetry maps one onto the other, so there are two tables
//! (`tables::fcc_six`). With `U = 2(p − o)/h`, `f = ⌊U⌋` and `t = U − f`:
//!
//! 1. if `f_x + f_y + f_z` is odd, the local lattice point is `f + (1,0,0)` and the x axis is
//!    flipped (`t_x ← 1 − t_x`), so `U = base + s⊙t` with `base` a lattice point and `s = ±1`;
//! 2. if one of `t_x+t_y−t_z`, `t_x−t_y+t_z`, `−t_x+t_y+t_z` exceeds 1 (at most one can), the
//!    point is reflected about that corner lattice point (`(1,1,0)`, `(1,0,1)`, `(0,1,1)`: the
//!    two axes involved are flipped);
//! 3. the point is in cell A if `t_x+t_y+t_z ≤ 1`, else in cell C, and
//!    `f(U) = Σ_j F(base + s⊙m_j) · W_j(t)` over the cell's 16 points `m_j`.
//!
//! The gradient is `∂f/∂U_i = s_i ∂f/∂t_i`, then `∇_p f = (2/h) ∇_U f`.
//!
//! The packet kernel does steps 1–2 with lane masks, loads the 19 points of both cells, and sums
//! each cell's polynomial coefficients ([`super::local_poly`]), choosing per lane; the scalar
//! reference sums the weights of its own cell in `f64`. They agree to rounding.

use glam::Vec3;

use super::grid::{Grid8, at_half_units};
use super::local_poly::{self, Terms};
use super::simd::{F8, I8, P8, mask_f, mask_i};
use super::tables::fcc_six as tab;

const NZ_A: usize = local_poly::nonzero(&tab::COEFFS_A);
const NZ_C: usize = local_poly::nonzero(&tab::COEFFS_C);
static TERMS_A: Terms<NZ_A, 21> = local_poly::compact(&tab::COEFFS_A, tab::DENOM);
static TERMS_C: Terms<NZ_C, 21> = local_poly::compact(&tab::COEFFS_C, tab::DENOM);

super::grid::grid_filter! {
    /// The six-direction box spline on an FCC coefficient volume.
    FccSixBoxSpline,
    "The six-direction box spline on `vol`, which must be FCC (its coefficients)."
}

/// The corners of step 2, in the order they are tested.
const CORNERS: [[i64; 3]; 3] = [[1, 1, 0], [1, 0, 1], [0, 1, 1]];

impl<'a> FccSixBoxSpline<'a> {
    /// The coefficient at half-unit FCC points `P` of each lane (coset `2(P_x & 1) + (P_y & 1)`).
    #[inline(always)]
    fn at8<const K: u8>(&self, p: &[I8; 3]) -> F8 {
        let g = &self.g8;
        let c = ((p[0] & I8::ONE) << 1) | (p[1] & I8::ONE);
        g.load::<K>(
            g.coset(c),
            g.ax::<0>(p[0] >> 1),
            g.ax::<1>(p[1] >> 1),
            g.ax::<2>(p[2] >> 1),
        )
    }

    /// Packet kernel (see the module documentation). Not inlined: at a few hundred cycles per
    /// packet a call costs nothing, and one copy per storage kind serves the value, the
    /// central differences and the precomputed components alike.
    #[inline(never)]
    fn eval8<const GRAD: bool, const K: u8>(&self, p: &P8) -> (F8, P8) {
        let g = &self.g8;
        let u = g.to_index(p);
        let two = F8::splat(2.0);
        let one = F8::ONE;
        let uu = [u.x * two, u.y * two, u.z * two];
        let fl = uu.map(|v| v.floor());
        let mut t = [uu[0] - fl[0], uu[1] - fl[1], uu[2] - fl[2]];
        let mut base = fl.map(Grid8::int);
        // step 1: an odd cell corner moves to the lattice point f + (1,0,0), x flipped
        let odd = ((base[0] + base[1] + base[2]) & I8::ONE).simd_eq(I8::ONE);
        let mut s = [I8::ONE; 3];
        base[0] += odd & I8::ONE;
        s[0] = odd.select(I8::ZERO - I8::ONE, I8::ONE);
        t[0] = mask_f(odd).select(one - t[0], t[0]);
        // step 2: at most one corner reflection, tested on the same t
        let c1 = mask_i((t[0] + t[1] - t[2]).simd_gt(one));
        let c2 = !c1 & mask_i((t[0] - t[1] + t[2]).simd_gt(one));
        let c3 = !(c1 | c2) & mask_i((t[1] + t[2] - t[0]).simd_gt(one));
        let flip = [c1 | c2, c1 | c3, c2 | c3];
        for x in 0..3 {
            base[x] += flip[x] & s[x];
            s[x] = flip[x].select(I8::ZERO - s[x], s[x]);
            t[x] = mask_f(flip[x]).select(one - t[x], t[x]);
        }
        let in_a = mask_f(mask_i((t[0] + t[1] + t[2]).simd_le(one)));
        // A plain loop, as the quintic's (BENCHMARKS.md §9).
        let mut f = [F8::ZERO; 19];
        for (fj, m) in f.iter_mut().zip(&tab::OFFSETS) {
            let mut q = base;
            for (x, qx) in q.iter_mut().enumerate() {
                *qx += match m[x] {
                    0 => I8::ZERO,
                    1 => s[x],
                    -1 => I8::ZERO - s[x],
                    n => s[x] * I8::splat(n),
                };
            }
            *fj = self.at8::<K>(&q);
        }
        let ba: [F8; 20] = local_poly::coefficients8(&TERMS_A, &f);
        let bc: [F8; 20] = local_poly::coefficients8(&TERMS_C, &f);
        let b: [F8; 20] = std::array::from_fn(|k| in_a.select(ba[k], bc[k]));
        let (v, dt) = local_poly::eval8::<20, 4, GRAD>(&b, &tab::EXPONENTS, t);
        if !GRAD {
            return (v, P8::splat(Vec3::ZERO));
        }
        let sf = s.map(|x| x.round_float());
        let inv = g.inv_h();
        (
            v,
            P8 {
                x: dt[0] * sf[0] * two * inv.x,
                y: dt[1] * sf[1] * two * inv.y,
                z: dt[2] * sf[2] * two * inv.z,
            },
        )
    }

    /// Scalar reference (see the module documentation).
    #[inline(never)]
    fn eval(&self, p: Vec3) -> (f32, Vec3) {
        let uu = self.grid.to_index(p) * 2.0;
        let fl = uu.floor();
        let mut t = (uu - fl).to_array();
        let mut base = fl.as_i64vec3().to_array();
        let mut s = [1i64; 3];
        if (base[0] + base[1] + base[2]).rem_euclid(2) == 1 {
            base[0] += 1;
            s[0] = -1;
            t[0] = 1.0 - t[0];
        }
        let sums = [t[0] + t[1] - t[2], t[0] - t[1] + t[2], -t[0] + t[1] + t[2]];
        if let Some(c) = (0..3).find(|&c| sums[c] > 1.0) {
            for x in 0..3 {
                if CORNERS[c][x] == 1 {
                    base[x] += s[x];
                    s[x] = -s[x];
                    t[x] = 1.0 - t[x];
                }
            }
        }
        let (table, points): (&[[f64; 20]; 19], Vec<usize>) = if t[0] + t[1] + t[2] <= 1.0 {
            (&tab::COEFFS_A, (0..tab::A_END).collect())
        } else {
            (
                &tab::COEFFS_C,
                (0..tab::BOTH_END)
                    .chain(tab::A_END..tab::OFFSETS.len())
                    .collect(),
            )
        };
        let w = local_poly::weights(table, tab::DENOM, &tab::EXPONENTS, t.map(f64::from));
        let mut f = 0.0f64;
        let mut dt = [0.0f64; 3];
        for j in points {
            let m = tab::OFFSETS[j];
            let q: [i64; 3] = std::array::from_fn(|x| base[x] + s[x] * m[x] as i64);
            let c = at_half_units(self.vol, q) as f64;
            f += c * w[j].0;
            for (d, wj) in dt.iter_mut().zip(w[j].1) {
                *d += c * wj;
            }
        }
        let du = Vec3::new(
            (dt[0] * s[0] as f64) as f32,
            (dt[1] * s[1] as f64) as f32,
            (dt[2] * s[2] as f64) as f32,
        );
        (f as f32, du * 2.0 * self.grid.inv_h)
    }
}

super::field_from_eval!(FccSixBoxSpline);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Lattice;
    use crate::recon::Field;
    use crate::recon::box_oracle::{FCC_SIX, Plan};
    use crate::volume::Layout;
    use crate::volume::synth::sample_fn;

    /// The fast path against the exact recursion: coefficients 1 and ½ at two lattice points
    /// (cosets 0 and 2) and 0 elsewhere reconstruct their weights `2·M(U − k + c)`.
    #[test]
    fn the_fast_path_equals_the_oracle() {
        let vol = sample_fn(Lattice::Fcc, 1.0, [0.0; 3], [8; 3], Layout::Separate, |p| {
            let u = [p[0] * 2.0, p[1] * 2.0, p[2] * 2.0];
            let at = |k: [f64; 3]| (0..3).all(|i| (u[i] - k[i]).abs() < 1e-9);
            if at([8.0; 3]) {
                1.0
            } else if at([7.0, 8.0, 9.0]) {
                0.5
            } else {
                0.0
            }
        })
        .unwrap();
        let f = FccSixBoxSpline::new(&vol);
        let oracle = Plan::new(FCC_SIX);
        let w = |u: [f64; 3], k: [f64; 3]| {
            2.0 * oracle.eval_centred([u[0] - k[0], u[1] - k[1], u[2] - k[2]])
        };
        let mut rng = 0x2545f4914f6cdd1du64;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0.0f64;
        for _ in 0..1000 {
            let u = [5.0 + 6.0 * next(), 5.0 + 6.0 * next(), 5.0 + 6.0 * next()];
            let want = w(u, [8.0; 3]) + 0.5 * w(u, [7.0, 8.0, 9.0]);
            let p = Vec3::new(u[0] as f32, u[1] as f32, u[2] as f32) * 0.5;
            worst = worst.max((f.value(p) as f64 - want).abs());
            worst = worst.max((f.value8(&P8::splat(p)).to_array()[0] as f64 - want).abs());
        }
        assert!(worst < 1e-5, "largest difference to the oracle {worst:e}");
    }
}
