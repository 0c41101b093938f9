//! CC trilinear interpolation: the tensor product of linear B-splines (order 2, C⁰,
//! interpolating; 8 samples).
//!
//! With `u = (p − o)/h`, `i = ⌊u⌋` and `t = u − i`, the value is the trilinear blend of the 8
//! samples of the cell `i + {0,1}³`; its gradient is `(1/h) ⊙ ∂f/∂t`, piecewise bilinear and
//! discontinuous across cell faces.

use glam::Vec3;

use super::Field;
use super::grid::{Grid, trilinear_corners};
use crate::volume::Volume;

/// Trilinear on a CC volume.
pub struct Trilinear<'a> {
    vol: &'a Volume,
    grid: Grid,
}

impl<'a> Trilinear<'a> {
    /// Trilinear on `vol`, which must be CC.
    pub fn new(vol: &'a Volume) -> Self {
        Trilinear {
            vol,
            grid: Grid::of(vol),
        }
    }

    #[inline(always)]
    fn eval(&self, p: Vec3) -> (f32, Vec3) {
        let u = self.grid.to_index(p);
        let i = u.floor();
        let t = u - i;
        let [x, y, z] = i.as_i64vec3().to_array();
        let mut c = [0.0f32; 8];
        for (n, cn) in c.iter_mut().enumerate() {
            let (dx, dy, dz) = ((n & 1) as i64, ((n >> 1) & 1) as i64, (n >> 2) as i64);
            *cn = self.vol.at(0, x + dx, y + dy, z + dz);
        }
        let (f, g) = trilinear_corners(&c, t);
        (f, g * self.grid.inv_h)
    }
}

impl Field for Trilinear<'_> {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        self.eval(p).0
    }
    #[inline]
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        self.eval(p)
    }
}
