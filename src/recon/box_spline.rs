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
//!
//! The packet kernel ([`Field::value8`]) sorts the fractions without branches: three compares
//! give each fraction's rank (ties broken by the scalar's stable order a, b, c), `t_max`, `t_mid`,
//! `t_min` come from min/max, and the generator of rank `r` has the component `−1` exactly where
//! the generator is `g_c`, `g_b`, `g_a` for x, y, z. Then `P₃ = P₁ + g_max`, `P₄ = P₂ − g_min`,
//! four loads per point (coset `P_x & 1`, index `P >> 1`), the same operation order as the scalar
//! reference, and the constant gradient of the tetrahedron.

use glam::Vec3;

use super::grid::at_half_units;
use super::kuhn::{self, GEN, Kuhn, Kuhn8};
use super::simd::{F8, P8};

super::grid::grid_filter! {
    /// Linear box spline on a BCC volume.
    BccBoxSpline,
    "The linear box spline on `vol`, which must be BCC."
}

impl<'a> BccBoxSpline<'a> {
    /// Packet kernel (see the module documentation; the location is [`Kuhn8`]).
    #[inline(always)]
    fn eval8<const GRAD: bool, const K: u8>(&self, p: &P8) -> (F8, P8) {
        let g = &self.g8;
        let k = Kuhn8::locate(&g.to_index(p));
        let [tmax, tmid, tmin] = k.t;
        let (gmax, gmin) = (k.generator(0), k.generator(2));
        let p1 = k.p1;
        let p3 = [p1[0] + gmax[0], p1[1] + gmax[1], p1[2] + gmax[2]];
        let p2 = super::simd::map3(p1, |v| v + super::simd::I8::ONE);
        let p4 = [p2[0] - gmin[0], p2[1] - gmin[1], p2[2] - gmin[2]];
        let (f1, f3, f4, f2) = (
            kuhn::at8::<K>(g, &p1),
            kuhn::at8::<K>(g, &p3),
            kuhn::at8::<K>(g, &p4),
            kuhn::at8::<K>(g, &p2),
        );
        let f = (F8::ONE - tmax) * f1 + (tmax - tmid) * f3 + (tmid - tmin) * f4 + tmin * f2;
        if !GRAD {
            return (f, P8::splat(Vec3::ZERO));
        }
        // the gradient is constant in the tetrahedron
        (f, k.gradient([f3 - f1, f4 - f3, f2 - f4], g.inv_h()))
    }

    #[inline(always)]
    fn eval(&self, p: Vec3) -> (f32, Vec3) {
        let k = Kuhn::locate(self.grid.to_index(p));
        let [imax, imid, _] = k.order;
        let add = |a: [i64; 3], g: [i64; 3]| [a[0] + g[0], a[1] + g[1], a[2] + g[2]];
        let p1 = k.p1;
        let p3 = add(p1, GEN[imax]);
        let p4 = add(p3, GEN[imid]);
        let p2 = add(p1, [1, 1, 1]);
        let (f1, f3, f4, f2) = (
            at_half_units(self.vol, p1),
            at_half_units(self.vol, p3),
            at_half_units(self.vol, p4),
            at_half_units(self.vol, p2),
        );
        let [tmax, tmid, tmin] = k.sorted();
        let f = (1.0 - tmax) * f1 + (tmax - tmid) * f3 + (tmid - tmin) * f4 + tmin * f2;
        let [da, db, dc] = k.unsort([f3 - f1, f4 - f3, f2 - f4]);
        let du = Vec3::new(0.5 * (da + db), 0.5 * (da + dc), 0.5 * (db + dc));
        (f, du * 2.0 * self.grid.inv_h)
    }
}

super::field_from_eval!(BccBoxSpline);
