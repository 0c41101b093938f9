//! The Kuhn-tetrahedron location that the BCC box splines share (RECONSTRUCTION.md §3, §9).
//!
//! In half-units `U = 2(p − o)/h`, the BCC points are the integer vectors with all coordinates
//! of one parity, i.e. the integer combinations of the generators `g_a = (1,1,−1)`,
//! `g_b = (1,−1,1)`, `g_c = (−1,1,1)`. Write `U = a·g_a + b·g_b + c·g_c` with
//! `a = (U_x+U_y)/2`, `b = (U_x+U_z)/2`, `c = (U_y+U_z)/2`. The unit cell of `(a,b,c)` splits
//! into 6 Kuhn simplices by the order of the fractions `t_max ≥ t_mid ≥ t_min` (ties broken in
//! the stable order a, b, c); the simplex has the corner `P₁ = ⌊a⌋g_a + ⌊b⌋g_b + ⌊c⌋g_c` and
//! the generators `g_max, g_mid, g_min` of the sorted fractions. The knot planes of both the
//! linear ([`super::box_spline`]) and the quintic ([`super::box_quintic`]) box spline are
//! these simplices' faces, so both locate a point this way and then read their own stencil
//! around `P₁`.
//!
//! A derivative by the sorted fractions, `(∂f/∂t_max, ∂f/∂t_mid, ∂f/∂t_min)`, goes back to
//! `(f_a, f_b, f_c)` through the sort, then `∂f/∂U = ((f_a+f_b)/2, (f_a+f_c)/2, (f_b+f_c)/2)`
//! and `∇_p f = (2/h) ∇_U f`.
//!
//! The packet form ([`Kuhn8`]) sorts without branches: three compares give each fraction's rank
//! as lane masks, `t_max`, `t_mid`, `t_min` come from min/max, and the generator of rank `r` has
//! the component `−1` exactly where it is `g_c`, `g_b`, `g_a` for x, y, z (with a mask `m`, −1
//! or 0, the component is `1 + 2m`). The scalar form ([`Kuhn`]) sorts with `total_cmp`, the
//! reference the packet form is tested against through both filters.

use glam::Vec3;

use super::grid::Grid8;
use super::simd::{self, F8, I8, P8, mask_i};

/// The generators `g_a, g_b, g_c` in half-units.
pub const GEN: [[i64; 3]; 3] = [[1, 1, -1], [1, -1, 1], [-1, 1, 1]];

/// A packet's Kuhn simplices, lane by lane (see the module documentation).
pub struct Kuhn8 {
    /// The corner `P₁` in half-units.
    pub p1: [I8; 3],
    /// The sorted fractions `(t_max, t_mid, t_min)`.
    pub t: [F8; 3],
    /// Per generator a, b, c: whether its fraction is the largest (all bits) or not (0).
    is_max: [I8; 3],
    /// Per generator a, b, c: whether its fraction is the smallest.
    is_min: [I8; 3],
}

impl Kuhn8 {
    /// The simplices of the points `u` in index units of `g` (`Grid8::to_index`).
    #[inline(always)]
    pub fn locate(u: &P8) -> Kuhn8 {
        let two = F8::splat(2.0);
        let half = F8::splat(0.5);
        let uu = [u.x * two, u.y * two, u.z * two];
        let abc = [
            half * (uu[0] + uu[1]),
            half * (uu[0] + uu[2]),
            half * (uu[1] + uu[2]),
        ];
        let fl = simd::map3(abc, |v| v.floor());
        let [ta, tb, tc] = [abc[0] - fl[0], abc[1] - fl[1], abc[2] - fl[2]];
        let [fa, fb, fc] = simd::map3(fl, Grid8::int);
        // stable descending order of (a, b, c): `ab` = a before b, etc.
        let ab = mask_i(ta.simd_ge(tb));
        let ac = mask_i(ta.simd_ge(tc));
        let bc = mask_i(tb.simd_ge(tc));
        Kuhn8 {
            p1: [fa + fb - fc, fa - fb + fc, -fa + fb + fc],
            t: [
                ta.max(tb).max(tc),
                ta.min(tb).max(ta.max(tb).min(tc)),
                ta.min(tb).min(tc),
            ],
            is_max: [ab & ac, !ab & bc, !(ac | bc)],
            is_min: [!(ab | ac), ab & !bc, ac & bc],
        }
    }

    /// The generator of rank `r` (0: `g_max`, 1: `g_mid`, 2: `g_min`), lane by lane.
    #[inline(always)]
    pub fn generator(&self, r: usize) -> [I8; 3] {
        let m = match r {
            0 => self.is_max,
            2 => self.is_min,
            _ => std::array::from_fn(|i| !(self.is_max[i] | self.is_min[i])),
        };
        // −1 in x for g_c, in y for g_b, in z for g_a
        [
            I8::ONE + m[2] + m[2],
            I8::ONE + m[1] + m[1],
            I8::ONE + m[0] + m[0],
        ]
    }

    /// `∇_p f` from the derivatives by the sorted fractions `dt`, with `inv_h` the grid's
    /// `1/h` per axis.
    #[inline(always)]
    pub fn gradient(&self, dt: [F8; 3], inv_h: &P8) -> P8 {
        let pick = |i: usize| self.is_max[i].select(dt[0], self.is_min[i].select(dt[2], dt[1]));
        let (da, db, dc) = (pick(0), pick(1), pick(2));
        let (two, half) = (F8::splat(2.0), F8::splat(0.5));
        P8 {
            x: half * (da + db) * two * inv_h.x,
            y: half * (da + dc) * two * inv_h.y,
            z: half * (db + dc) * two * inv_h.z,
        }
    }
}

/// The samples at half-unit BCC points `p` (all coordinates of one parity) of each lane:
/// coset `p_x & 1`, index `p >> 1`.
#[inline(always)]
pub fn at8<const K: u8>(g: &Grid8, p: &[I8; 3]) -> F8 {
    g.load::<K>(
        g.coset(p[0] & I8::ONE),
        g.ax::<0>(p[0] >> 1),
        g.ax::<1>(p[1] >> 1),
        g.ax::<2>(p[2] >> 1),
    )
}

/// One point's Kuhn simplex, the scalar reference (see the module documentation).
pub struct Kuhn {
    /// The corner `P₁` in half-units.
    pub p1: [i64; 3],
    /// The generators' indices (0 a, 1 b, 2 c) sorted by their fractions, largest first.
    pub order: [usize; 3],
    /// The fractions of a, b, c (unsorted).
    pub t: [f32; 3],
}

impl Kuhn {
    /// The simplex of the point `u` in index units (`Grid::to_index`).
    #[inline(always)]
    pub fn locate(u: Vec3) -> Kuhn {
        let uu = u * 2.0;
        let abc = Vec3::new(
            0.5 * (uu.x + uu.y),
            0.5 * (uu.x + uu.z),
            0.5 * (uu.y + uu.z),
        );
        let fl = abc.floor();
        let t = (abc - fl).to_array();
        let [fa, fb, fc] = fl.as_i64vec3().to_array();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&i, &j| t[j].total_cmp(&t[i]));
        Kuhn {
            p1: [fa + fb - fc, fa - fb + fc, -fa + fb + fc],
            order,
            t,
        }
    }

    /// The sorted fractions `(t_max, t_mid, t_min)`.
    #[inline(always)]
    pub fn sorted(&self) -> [f32; 3] {
        self.order.map(|i| self.t[i])
    }

    /// The derivatives by the sorted fractions `dt` (max, mid, min) as `(f_a, f_b, f_c)`; then
    /// `∂f/∂U = ((f_a+f_b)/2, (f_a+f_c)/2, (f_b+f_c)/2)`, in each filter's own precision.
    #[inline(always)]
    pub fn unsort<T: Copy + Default>(&self, dt: [T; 3]) -> [T; 3] {
        let mut dabc = [T::default(); 3];
        for r in 0..3 {
            dabc[self.order[r]] = dt[r];
        }
        dabc
    }
}
