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
//! half-units), so the point is located exactly as there ([`super::kuhn`]): in half-units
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

use super::grid::at_half_units;
use super::kuhn::{self, GEN, Kuhn, Kuhn8};
use super::local_poly::{self, Terms};
use super::simd::{F8, I8, P8};
use super::tables::bcc_quintic as tab;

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
    /// Packet kernel (see the module documentation; the location is [`Kuhn8`]). Not inlined:
    /// at a few hundred cycles per packet a call costs nothing, and one copy per storage kind
    /// serves the value, the central differences and the precomputed components alike.
    #[inline(never)]
    fn eval8<const GRAD: bool, const K: u8>(&self, p: &P8) -> (F8, P8) {
        let g = &self.g8;
        let k = Kuhn8::locate(&g.to_index(p));
        let gs = [k.generator(0), k.generator(1), k.generator(2)];
        // A plain loop: built by `array::from_fn`, the loads went through a closure that was
        // not inlined (BENCHMARKS.md §9).
        let mut f = [F8::ZERO; 32];
        for (fj, n) in f.iter_mut().zip(&tab::OFFSETS) {
            let mut q = k.p1;
            for (x, qx) in q.iter_mut().enumerate() {
                *qx += times(gs[0][x], n[0]) + times(gs[1][x], n[1]) + times(gs[2][x], n[2]);
            }
            *fj = kuhn::at8::<K>(g, &q);
        }
        let b: [F8; 56] = local_poly::coefficients8(&TERMS, &f);
        let (v, dt) = local_poly::eval8::<56, 6, GRAD>(&b, &tab::EXPONENTS, k.t);
        if !GRAD {
            return (v, P8::splat(Vec3::ZERO));
        }
        (v, k.gradient(dt, g.inv_h()))
    }

    /// Scalar reference (see the module documentation).
    #[inline(never)]
    fn eval(&self, p: Vec3) -> (f32, Vec3) {
        let k = Kuhn::locate(self.grid.to_index(p));
        let gens = k.order.map(|i| GEN[i]);
        let ts = k.sorted().map(f64::from);
        let w = local_poly::weights(&tab::COEFFS, tab::DENOM, &tab::EXPONENTS, ts);
        let mut f = 0.0f64;
        let mut dt = [0.0f64; 3];
        for (n, (wj, gj)) in tab::OFFSETS.iter().zip(w) {
            let q: [i64; 3] = std::array::from_fn(|x| {
                k.p1[x] + (0..3).map(|r| n[r] as i64 * gens[r][x]).sum::<i64>()
            });
            let c = at_half_units(self.vol, q) as f64;
            f += c * wj;
            for i in 0..3 {
                dt[i] += c * gj[i];
            }
        }
        let [da, db, dc] = k.unsort(dt);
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
