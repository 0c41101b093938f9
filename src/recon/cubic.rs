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

use glam::Vec3;

use super::Field;
use super::grid::Grid;
use crate::volume::Volume;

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

/// Tricubic Catmull-Rom on a CC volume.
pub struct Tricubic<'a> {
    vol: &'a Volume,
    grid: Grid,
}

impl<'a> Tricubic<'a> {
    /// Tricubic Catmull-Rom on `vol`, which must be CC.
    pub fn new(vol: &'a Volume) -> Self {
        Tricubic {
            vol,
            grid: Grid::of(vol),
        }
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
        let mut f = 0.0f32;
        let mut g = Vec3::ZERO;
        for c in 0..4 {
            let mut fz = 0.0f32;
            let mut gx = 0.0f32;
            let mut gy = 0.0f32;
            for b in 0..4 {
                let mut row = 0.0f32;
                let mut drow = 0.0f32;
                for a in 0..4 {
                    let v = self
                        .vol
                        .at(0, x0 - 1 + a as i64, y0 - 1 + b as i64, z0 - 1 + c as i64);
                    row += wx[a] * v;
                    if GRAD {
                        drow += dwx[a] * v;
                    }
                }
                fz += wy[b] * row;
                if GRAD {
                    gx += wy[b] * drow;
                    gy += dwy[b] * row;
                }
            }
            f += wz[c] * fz;
            if GRAD {
                g += Vec3::new(wz[c] * gx, wz[c] * gy, dwz[c] * fz);
            }
        }
        (f, g * self.grid.inv_h)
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
}
