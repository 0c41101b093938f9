//! CC tensor-product B-splines: the prefiltered tricubic B-spline (order 4, C², 64 coefficients)
//! and the prefiltered triquadratic B-spline (order 3, C¹, 27 coefficients), the Cartesian
//! baselines of the BCC quintic and the FCC six-direction box splines (RECONSTRUCTION.md §9;
//! Unser, "Splines: a perfect fit for signal and image processing", IEEE SPM 1999).
//!
//! A B-spline does not interpolate its coefficients: the field is `f(p) = Σ_k c_k β(u − k)` with
//! `c` computed once from the samples so that `f` interpolates them (`recon::prefilter`), and
//! the kernel reads `c`, not the samples. It is then exact for polynomials of degree `< order`
//! (away from the faces, see the prefilter) and its error falls as `h^order`.
//!
//! * **Cubic** `β³`, taps `⌊u⌋ − 1 … ⌊u⌋ + 2`, `t = u − ⌊u⌋`, `s = 1 − t`:
//!   `w = (s³, 4 − 6t² + 3t³, 4 − 6s² + 3s³, t³)/6`, `w′ = (−s²/2, t(3t − 4)/2, −s(3s − 4)/2, t²/2)`.
//!   At the samples the weights are `(1, 4, 1)/6`.
//! * **Quadratic** `β²`, centred on the nearest index: taps `⌊u + ½⌋ − 1 … + 1`,
//!   `t = u − ⌊u + ½⌋ ∈ [−½, ½)`: `w = ((½ − t)²/2, ¾ − t², (½ + t)²/2)`,
//!   `w′ = (t − ½, −2t, t + ½)`. At the samples the weights are `(1, 6, 1)/8`.
//!
//! Both weight sets are non-negative and sum to 1, so the field stays within the range of the
//! coefficients it reads (the macrocells of a B-spline are built on its coefficients).

use super::simd::F8;
use super::tensor::{Tensor, Weights};

/// The cubic B-spline `β³`: taps `⌊u⌋ − 1 … ⌊u⌋ + 2`.
pub struct Cubic;

impl Weights<4> for Cubic {
    #[inline(always)]
    fn base(u: f32) -> f32 {
        u.floor()
    }
    #[inline(always)]
    fn base8(u: F8) -> F8 {
        u.floor()
    }
    #[inline(always)]
    fn at(t: f32) -> ([f32; 4], [f32; 4]) {
        let s = 1.0 - t;
        let (t2, s2) = (t * t, s * s);
        let k = 1.0 / 6.0;
        (
            [
                k * (s2 * s),
                k * (4.0 - 6.0 * t2 + 3.0 * t2 * t),
                k * (4.0 - 6.0 * s2 + 3.0 * s2 * s),
                k * (t2 * t),
            ],
            [
                -0.5 * s2,
                0.5 * (t * (3.0 * t - 4.0)),
                -0.5 * (s * (3.0 * s - 4.0)),
                0.5 * t2,
            ],
        )
    }
    #[inline(always)]
    fn at8(t: F8) -> ([F8; 4], [F8; 4]) {
        let c = F8::splat;
        let s = c(1.0) - t;
        let (t2, s2) = (t * t, s * s);
        let k = c(1.0 / 6.0);
        (
            [
                k * (s2 * s),
                k * (c(4.0) - c(6.0) * t2 + c(3.0) * t2 * t),
                k * (c(4.0) - c(6.0) * s2 + c(3.0) * s2 * s),
                k * (t2 * t),
            ],
            [
                c(-0.5) * s2,
                c(0.5) * (t * (c(3.0) * t - c(4.0))),
                c(-0.5) * (s * (c(3.0) * s - c(4.0))),
                c(0.5) * t2,
            ],
        )
    }
}

/// The quadratic B-spline `β²`, centred on the nearest index: taps `⌊u + ½⌋ − 1 … + 1`.
pub struct Quadratic;

impl Weights<3> for Quadratic {
    #[inline(always)]
    fn base(u: f32) -> f32 {
        (u + 0.5).floor()
    }
    #[inline(always)]
    fn base8(u: F8) -> F8 {
        (u + F8::splat(0.5)).floor()
    }
    #[inline(always)]
    fn at(t: f32) -> ([f32; 3], [f32; 3]) {
        let (a, b) = (0.5 - t, 0.5 + t);
        (
            [0.5 * (a * a), 0.75 - t * t, 0.5 * (b * b)],
            [-a, -2.0 * t, b],
        )
    }
    #[inline(always)]
    fn at8(t: F8) -> ([F8; 3], [F8; 3]) {
        let c = F8::splat;
        let (a, b) = (c(0.5) - t, c(0.5) + t);
        (
            [c(0.5) * (a * a), c(0.75) - t * t, c(0.5) * (b * b)],
            [-a, c(-2.0) * t, b],
        )
    }
}

/// The tricubic B-spline on a CC coefficient volume.
pub type TricubicBSpline<'a> = Tensor<'a, Cubic, 4>;
/// The triquadratic B-spline on a CC coefficient volume.
pub type TriquadraticBSpline<'a> = Tensor<'a, Quadratic, 3>;

#[cfg(test)]
mod tests {
    use super::*;

    /// The weights against the B-spline pieces written out independently: `β³(x)` and `β²(x)`
    /// of the centred kernels at the tap distances, and the derivatives against differences.
    #[test]
    fn weights_are_the_b_spline_pieces() {
        fn b3(x: f64) -> f64 {
            let a = x.abs();
            if a < 1.0 {
                2.0 / 3.0 - a * a + a * a * a / 2.0
            } else if a < 2.0 {
                (2.0 - a).powi(3) / 6.0
            } else {
                0.0
            }
        }
        fn b2(x: f64) -> f64 {
            let a = x.abs();
            if a < 0.5 {
                0.75 - a * a
            } else if a < 1.5 {
                (1.5 - a).powi(2) / 2.0
            } else {
                0.0
            }
        }
        for n in 0..100 {
            let t = n as f32 / 100.0;
            let (w, dw) = Cubic::at(t);
            let (w8, dw8) = Cubic::at8(F8::splat(t));
            for a in 0..4 {
                let x = t as f64 - (a as f64 - 1.0);
                assert!((w[a] as f64 - b3(x)).abs() < 1e-6, "cubic t={t} a={a}");
                let e = 1e-4;
                let d = (b3(x + e) - b3(x - e)) / (2.0 * e);
                assert!((dw[a] as f64 - d).abs() < 1e-4, "cubic' t={t} a={a}");
                assert_eq!(w8[a].to_array()[3], w[a]);
                assert_eq!(dw8[a].to_array()[5], dw[a]);
            }
            let t = t - 0.5;
            let (w, dw) = Quadratic::at(t);
            let (w8, dw8) = Quadratic::at8(F8::splat(t));
            for a in 0..3 {
                let x = t as f64 - (a as f64 - 1.0);
                assert!((w[a] as f64 - b2(x)).abs() < 1e-6, "quadratic t={t} a={a}");
                let e = 1e-4;
                let d = (b2(x + e) - b2(x - e)) / (2.0 * e);
                assert!((dw[a] as f64 - d).abs() < 1e-3, "quadratic' t={t} a={a}");
                assert_eq!(w8[a].to_array()[1], w[a]);
                assert_eq!(dw8[a].to_array()[6], dw[a]);
            }
        }
    }
}
