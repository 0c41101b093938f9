//! The BCC linear 4-direction box spline (Entezari, Dyer & Möller 2004; evaluation after
//! Finkbeiner et al.; RECONSTRUCTION.md §3).
//!
//! The box spline of the four BCC principal directions has degree 1 and a rhombic-dodecahedral
//! support; its knot planes `x±y, x±z, y±z = const` cut space into the BCC Delaunay tetrahedra, so
//! reconstruction is linear interpolation over the tetrahedron containing `p`: 4 samples,
//! interpolating, C⁰, order 2.
//!
//! In half-units `U = 2(p − o)/h`, the BCC points are the integer vectors with all coordinates of
//! one parity, i.e. the integer combinations of the generators `g_a = (1,1,−1)`,
//! `g_b = (1,−1,1)`, `g_c = (−1,1,1)`. Write `U = a·g_a + b·g_b + c·g_c` with
//! `a = (U_x+U_y)/2`, `b = (U_x+U_z)/2`, `c = (U_y+U_z)/2`; the unit cell of `(a,b,c)` splits into
//! 6 Kuhn simplices by the order of the fractions `t_max ≥ t_mid ≥ t_min`, whose vertices are
//! `P₁ = ⌊a⌋g_a + ⌊b⌋g_b + ⌊c⌋g_c`, `P₃ = P₁ + g_max`, `P₄ = P₃ + g_mid`, `P₂ = P₁ + (1,1,1)`:
//!
//! ```text
//! f = (1 − t_max) F(P₁) + (t_max − t_mid) F(P₃) + (t_mid − t_min) F(P₄) + t_min F(P₂)
//! ```
//!
//! The gradient is constant in each tetrahedron: `∂f/∂t_max = F(P₃) − F(P₁)`,
//! `∂f/∂t_mid = F(P₄) − F(P₃)`, `∂f/∂t_min = F(P₂) − F(P₄)`, mapped back to `(f_a, f_b, f_c)`;
//! then `∂f/∂U = ((f_a+f_b)/2, (f_a+f_c)/2, (f_b+f_c)/2)` and `∇_p f = (2/h) ∇_U f`.

use glam::Vec3;

use super::Field;
use super::grid::{Grid, at_half_units};
use crate::volume::Volume;

const GEN: [[i64; 3]; 3] = [[1, 1, -1], [1, -1, 1], [-1, 1, 1]];

/// Linear box spline on a BCC volume.
pub struct BccBoxSpline<'a> {
    vol: &'a Volume,
    grid: Grid,
}

impl<'a> BccBoxSpline<'a> {
    /// The linear box spline on `vol`, which must be BCC.
    pub fn new(vol: &'a Volume) -> Self {
        BccBoxSpline {
            vol,
            grid: Grid::of(vol),
        }
    }

    #[inline(always)]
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
        // sort the three fractions, largest first, keeping their generator indices
        let mut order = [0usize, 1, 2];
        let tv = t.to_array();
        order.sort_by(|&i, &j| tv[j].total_cmp(&tv[i]));
        let [imax, imid, imin] = order;
        let add = |a: [i64; 3], g: [i64; 3]| [a[0] + g[0], a[1] + g[1], a[2] + g[2]];
        let p3 = add(p1, GEN[imax]);
        let p4 = add(p3, GEN[imid]);
        let p2 = add(p1, [1, 1, 1]);
        let (f1, f3, f4, f2) = (
            at_half_units(self.vol, p1),
            at_half_units(self.vol, p3),
            at_half_units(self.vol, p4),
            at_half_units(self.vol, p2),
        );
        let (tmax, tmid, tmin) = (tv[imax], tv[imid], tv[imin]);
        let f = (1.0 - tmax) * f1 + (tmax - tmid) * f3 + (tmid - tmin) * f4 + tmin * f2;
        let mut dabc = [0.0f32; 3];
        dabc[imax] = f3 - f1;
        dabc[imid] = f4 - f3;
        dabc[imin] = f2 - f4;
        let [da, db, dc] = dabc;
        let du = Vec3::new(0.5 * (da + db), 0.5 * (da + dc), 0.5 * (db + dc));
        (f, du * 2.0 * self.grid.inv_h)
    }
}

impl Field for BccBoxSpline<'_> {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        self.eval(p).0
    }
    #[inline]
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        self.eval(p)
    }
}
