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

use super::grid::{Grid8, at_half_units};
use super::simd::{F8, I8, P8, mask_i};

const GEN: [[i64; 3]; 3] = [[1, 1, -1], [1, -1, 1], [-1, 1, 1]];

super::grid::grid_filter! {
    /// Linear box spline on a BCC volume.
    BccBoxSpline,
    "The linear box spline on `vol`, which must be BCC."
}

impl<'a> BccBoxSpline<'a> {
    /// The sample at half-unit BCC points `P` (all coordinates of one parity) of each lane.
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

    /// Packet kernel (see the module documentation).
    #[inline(always)]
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
        // stable descending order of (a, b, c): `ab` = a before b, etc.
        let ab = mask_i(ta.simd_ge(tb));
        let ac = mask_i(ta.simd_ge(tc));
        let bc = mask_i(tb.simd_ge(tc));
        let a_max = ab & ac;
        let b_max = !ab & bc;
        let c_max = !(ac | bc);
        let c_min = ac & bc;
        let b_min = ab & !bc;
        let a_min = !(ab | ac);
        let tmax = ta.max(tb).max(tc);
        let tmin = ta.min(tb).min(tc);
        let tmid = ta.min(tb).max(ta.max(tb).min(tc));
        // g_a = (1,1,−1), g_b = (1,−1,1), g_c = (−1,1,1): −1 in x for c, in y for b, in z for a;
        // with a mask m (−1/0) the component is 1 + 2m.
        let generator =
            |ma: I8, mb: I8, mc: I8| [I8::ONE + mc + mc, I8::ONE + mb + mb, I8::ONE + ma + ma];
        let gmax = generator(a_max, b_max, c_max);
        let gmin = generator(a_min, b_min, c_min);
        let p3 = [p1[0] + gmax[0], p1[1] + gmax[1], p1[2] + gmax[2]];
        let p2 = p1.map(|v| v + I8::ONE);
        let p4 = [p2[0] - gmin[0], p2[1] - gmin[1], p2[2] - gmin[2]];
        let (f1, f3, f4, f2) = (
            self.at8::<K>(&p1),
            self.at8::<K>(&p3),
            self.at8::<K>(&p4),
            self.at8::<K>(&p2),
        );
        let f = (F8::ONE - tmax) * f1 + (tmax - tmid) * f3 + (tmid - tmin) * f4 + tmin * f2;
        if !GRAD {
            return (f, P8::splat(Vec3::ZERO));
        }
        let (dmax, dmid, dmin) = (f3 - f1, f4 - f3, f2 - f4);
        let pick = |is_max: I8, is_min: I8| is_max.select(dmax, is_min.select(dmin, dmid));
        let (da, db, dc) = (pick(a_max, a_min), pick(b_max, b_min), pick(c_max, c_min));
        let s = g.inv_h();
        (
            f,
            P8 {
                x: half * (da + db) * two * s.x,
                y: half * (da + dc) * two * s.y,
                z: half * (db + dc) * two * s.z,
            },
        )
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

super::field_from_eval!(BccBoxSpline);
