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
//! The kernel itself (scalar reference and packet form) is the shared tensor product of
//! [`super::tensor`].

use super::simd::F8;
use super::tensor::{Tensor, Weights};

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

/// The Catmull-Rom kernel: taps `⌊u⌋ − 1 … ⌊u⌋ + 2`.
pub struct CatmullRom;

impl Weights<4> for CatmullRom {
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
        catmull_rom(t)
    }
    #[inline(always)]
    fn at8(t: F8) -> ([F8; 4], [F8; 4]) {
        catmull_rom8(t)
    }
}

/// Tricubic Catmull-Rom on a CC volume (`Tricubic::new(vol)`; `vol` must be CC).
pub type Tricubic<'a> = Tensor<'a, CatmullRom, 4>;
