//! The BCC quintic box spline: the 8-direction box spline (the linear 4-direction one convolved
//! with itself; degree 5, C², approximation order 4, 32 coefficients per point) of Entezari,
//! Van De Ville and Möller ("Practical box splines for reconstruction on the body centered cubic
//! lattice", IEEE TVCG 14(2), 2008), evaluated from its piecewise-polynomial form (Finkbeiner,
//! Entezari, Van De Ville, Möller, Computers & Graphics 2010). RECONSTRUCTION.md §3, §9.
//!
//! It does not interpolate: it reads coefficients (`recon::prefilter`), and its weights are
//! non-negative, so the field stays within the range of the coefficients it reads.
//!
//! **Evaluation.** Its knot planes are those of the linear box spline (`x±y, x±z, y±z` even in
//! half-units), so the point is located exactly as there ([`super::box_spline`]): in half-units
//! `U = 2(p − o)/h`, generator coordinates `a = (U_x+U_y)/2`, `b = (U_x+U_z)/2`,
//! `c = (U_y+U_z)/2`, `P₁ = ⌊a⌋g_a + ⌊b⌋g_b + ⌊c⌋g_c`, and the sorted fractions
//! `t = (t_max, t_mid, t_min)` with the generators `g_max, g_mid, g_min`. Permuting the generators
//! is an axis permutation, a symmetry of the spline, so one table (`tables::bcc_quintic`, one
//! polynomial of degree 5 per contributing point) serves every tetrahedron:
//!
//! ```text
//! f(U) = Σ_j F(P₁ + n_j,1 g_max + n_j,2 g_mid + n_j,3 g_min) · W_j(t),   j = 0 … 31
//! ```
//!
//! The gradient is `∂f/∂t` mapped back to `(f_a, f_b, f_c)` by the sort, then
//! `∂f/∂U = ((f_a+f_b)/2, (f_a+f_c)/2, (f_b+f_c)/2)` and `∇_p f = (2/h) ∇_U f`, as for the linear
//! box spline.
//!
//! The packet kernel finds the generators per lane without branches (the linear box spline's
//! rank masks), loads the 32 coefficients, and sums the piece's own polynomial coefficients
//! first ([`super::local_poly`]: 626 non-zero table entries of 1792); the scalar reference sums
//! the 32 weights in `f64`. They agree to rounding.

use glam::Vec3;

use super::grid::{Grid8, at_half_units};
use super::local_poly::{self, Terms};
use super::simd::{F8, I8, P8, mask_f, mask_i};
use super::tables::bcc_quintic as tab;

const GEN: [[i64; 3]; 3] = [[1, 1, -1], [1, -1, 1], [-1, 1, 1]];

const NZ: usize = local_poly::nonzero(&tab::COEFFS);
static TERMS: Terms<NZ, 57> = local_poly::compact(&tab::COEFFS, tab::DENOM);

super::grid::grid_filter! {
    /// The quintic box spline on a BCC coefficient volume.
    BccQuinticBoxSpline,
    "The quintic box spline on `vol`, which must be BCC (its coefficients)."
}

/// `v · n` for a small constant `n` (the table's offsets are −1 … 2).
#[inline(always)]
fn times(v: I8, n: i32) -> I8 {
    match n {
        0 => I8::ZERO,
        1 => v,
        -1 => I8::ZERO - v,
        2 => v + v,
        -2 => I8::ZERO - v - v,
        _ => v * I8::splat(n),
    }
}

impl<'a> BccQuinticBoxSpline<'a> {
    /// The coefficient at half-unit BCC points `P` of each lane.
    #[inline(always)]
    fn at8<const K: u8>(&self, p: &[I8; 3]) -> F8 {
        let g = &self.g8;
        g.load::<K>(
            g.coset(p[0] & I8::ONE),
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
        let half = F8::splat(0.5);
        let uu = [u.x * two, u.y * two, u.z * two];
        let abc = [
            half * (uu[0] + uu[1]),
            half * (uu[0] + uu[2]),
            half * (uu[1] + uu[2]),
        ];
        let fl = abc.map(|v| v.floor());
        let [ta, tb, tc] = [abc[0] - fl[0], abc[1] - fl[1], abc[2] - fl[2]];
        let [fa, fb, fc] = fl.map(Grid8::int);
        let p1 = [fa + fb - fc, fa - fb + fc, -fa + fb + fc];
        // stable descending order of (a, b, c), as the linear box spline
        let ab = mask_i(ta.simd_ge(tb));
        let ac = mask_i(ta.simd_ge(tc));
        let bc = mask_i(tb.simd_ge(tc));
        let a_max = ab & ac;
        let b_max = !ab & bc;
        let c_max = !(ac | bc);
        let c_min = ac & bc;
        let b_min = ab & !bc;
        let a_min = !(ab | ac);
        let (a_mid, b_mid, c_mid) = (!(a_max | a_min), !(b_max | b_min), !(c_max | c_min));
        let tmax = ta.max(tb).max(tc);
        let tmin = ta.min(tb).min(tc);
        let tmid = ta.min(tb).max(ta.max(tb).min(tc));
        // g_a = (1,1,−1), g_b = (1,−1,1), g_c = (−1,1,1): −1 in x for c, in y for b, in z for a
        let generator =
            |ma: I8, mb: I8, mc: I8| [I8::ONE + mc + mc, I8::ONE + mb + mb, I8::ONE + ma + ma];
        let gs = [
            generator(a_max, b_max, c_max),
            generator(a_mid, b_mid, c_mid),
            generator(a_min, b_min, c_min),
        ];
        let f: [F8; 32] = std::array::from_fn(|j| {
            let n = tab::OFFSETS[j];
            let q: [I8; 3] = std::array::from_fn(|x| {
                p1[x] + times(gs[0][x], n[0]) + times(gs[1][x], n[1]) + times(gs[2][x], n[2])
            });
            self.at8::<K>(&q)
        });
        let b: [F8; 56] = local_poly::coefficients8(&TERMS, &f);
        let (v, dt) = local_poly::eval8::<56, 6, GRAD>(&b, &tab::EXPONENTS, [tmax, tmid, tmin]);
        if !GRAD {
            return (v, P8::splat(Vec3::ZERO));
        }
        let pick = |is_max: I8, is_min: I8| {
            mask_f(is_max).select(dt[0], mask_f(is_min).select(dt[2], dt[1]))
        };
        let (da, db, dc) = (pick(a_max, a_min), pick(b_max, b_min), pick(c_max, c_min));
        let s = g.inv_h();
        (
            v,
            P8 {
                x: half * (da + db) * two * s.x,
                y: half * (da + dc) * two * s.y,
                z: half * (db + dc) * two * s.z,
            },
        )
    }

    /// Scalar reference (see the module documentation).
    #[inline(never)]
    fn eval(&self, p: Vec3) -> (f32, Vec3) {
        let uu = self.grid.to_index(p) * 2.0;
        let abc = Vec3::new(
            0.5 * (uu.x + uu.y),
            0.5 * (uu.x + uu.z),
            0.5 * (uu.y + uu.z),
        );
        let fl = abc.floor();
        let t = abc - fl;
        let [fa, fb, fc] = fl.as_i64vec3().to_array();
        let p1 = [fa + fb - fc, fa - fb + fc, -fa + fb + fc];
        let mut order = [0usize, 1, 2];
        let tv = t.to_array();
        order.sort_by(|&i, &j| tv[j].total_cmp(&tv[i]));
        let gens = order.map(|i| GEN[i]);
        let ts = order.map(|i| tv[i] as f64);
        let w = local_poly::weights(&tab::COEFFS, tab::DENOM, &tab::EXPONENTS, ts);
        let mut f = 0.0f64;
        let mut dt = [0.0f64; 3];
        for (n, (wj, gj)) in tab::OFFSETS.iter().zip(w) {
            let q: [i64; 3] = std::array::from_fn(|x| {
                p1[x] + (0..3).map(|r| n[r] as i64 * gens[r][x]).sum::<i64>()
            });
            let c = at_half_units(self.vol, q) as f64;
            f += c * wj;
            for i in 0..3 {
                dt[i] += c * gj[i];
            }
        }
        let mut dabc = [0.0f64; 3];
        for r in 0..3 {
            dabc[order[r]] = dt[r];
        }
        let [da, db, dc] = dabc;
        let du = Vec3::new(
            (0.5 * (da + db)) as f32,
            (0.5 * (da + dc)) as f32,
            (0.5 * (db + dc)) as f32,
        );
        (f as f32, du * 2.0 * self.grid.inv_h)
    }
}

super::field_from_eval!(BccQuinticBoxSpline);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Lattice;
    use crate::recon::Field;
    use crate::recon::box_oracle::{BCC_QUINTIC, Plan};
    use crate::volume::Layout;
    use crate::volume::synth::sample_fn;

    /// The fast path against the exact recursion: a volume that is 1 at one coefficient and 0
    /// elsewhere reconstructs that coefficient's weight `4·M(U − k + c)`, at random points.
    #[test]
    fn the_fast_path_equals_the_oracle() {
        let n = 8;
        let vol = sample_fn(Lattice::Bcc, 1.0, [0.0; 3], [n; 3], Layout::Separate, |p| {
            // the coefficient at half-units (8, 8, 8) (coset 0, index 4) and (7, 9, 7) (coset 1)
            let u = [p[0] * 2.0, p[1] * 2.0, p[2] * 2.0];
            let at = |k: [f64; 3]| (0..3).all(|i| (u[i] - k[i]).abs() < 1e-9);
            if at([8.0; 3]) {
                1.0
            } else if at([7.0, 9.0, 7.0]) {
                0.5
            } else {
                0.0
            }
        })
        .unwrap();
        let f = BccQuinticBoxSpline::new(&vol);
        let oracle = Plan::new(BCC_QUINTIC);
        let w = |u: [f64; 3], k: [f64; 3]| {
            4.0 * oracle.eval_centred([u[0] - k[0], u[1] - k[1], u[2] - k[2]])
        };
        let mut rng = 0x9e3779b97f4a7c15u64;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0.0f64;
        for _ in 0..300 {
            let u = [4.0 + 8.0 * next(), 4.0 + 8.0 * next(), 4.0 + 8.0 * next()];
            let want = w(u, [8.0; 3]) + 0.5 * w(u, [7.0, 9.0, 7.0]);
            let p = Vec3::new(u[0] as f32, u[1] as f32, u[2] as f32) * 0.5;
            let got = f.value(p) as f64;
            worst = worst.max((got - want).abs());
            let got8 = f.value8(&P8::splat(p)).to_array()[0] as f64;
            worst = worst.max((got8 - want).abs());
        }
        assert!(worst < 1e-5, "largest difference to the oracle {worst:e}");
    }
}
