//! DC-splines on BCC and FCC (Domonkos & Csébfalvi, VMV 2010; RECONSTRUCTION.md §2).
//!
//! A DC-spline is a **D**iscrete filter followed by a **C**ontinuous one: the lattice is refined
//! to the half-spacing Cartesian lattice `R = (h/2)Z³`, which contains BCC (¼ of its points) and
//! FCC (½ of its points); the missing points of `R` are filled by averaging nearest lattice
//! samples; then `R` is interpolated trilinearly. Both variants interpolate the samples, reproduce
//! linear functions (approximation order 2), are C⁰, and need no prefilter.
//!
//! The analytic gradient is the trilinear derivative in the octant, `∂f/∂p_k = s_k (2/h) ∂f/∂t_k`:
//! piecewise bilinear, discontinuous across octant faces (as for CC trilinear).
//!
//! The packet kernels ([`Field::value8`]) are the scalar computations on 8 points with the same
//! operation order (bit-identical results): the octant from [`simd::round`] (half away from zero,
//! as `f32::round`), per-axis clamped integer indices, and only the distinct samples loaded — 8
//! per point on BCC, 16 on FCC.

use glam::Vec3;

use super::grid::{Grid8, at_half_units, trilinear_corners, trilinear_corners8};
use super::simd::{self, F8, I8, P8, mask_i};

/// The octant of [`octant`] for 8 points, with the integer forms the kernels index with.
struct Octant8 {
    /// `v₀ = round(u)`, as integers ([`Grid8::int`]).
    v0: [I8; 3],
    /// The orientation `s` as `±1`.
    s: [F8; 3],
    /// `s` as integer `±1`.
    si: [I8; 3],
    /// All ones where `s = −1`.
    neg: [I8; 3],
    /// Local coordinates `t`.
    t: P8,
}

impl Octant8 {
    /// Packet form of [`octant`] at world points `p`, same operation order.
    #[inline(always)]
    fn of(g: &Grid8, p: &P8) -> Octant8 {
        let u = g.to_index(p);
        let v0 = [simd::round(u.x), simd::round(u.y), simd::round(u.z)];
        let d = [u.x - v0[0], u.y - v0[1], u.z - v0[2]];
        let neg = simd::map3(d, |d| d.simd_lt(F8::ZERO));
        let s = simd::map3(neg, |n| n.select(-F8::ONE, F8::ONE));
        let two = F8::splat(2.0);
        let t = P8 {
            x: (d[0] * two).abs(),
            y: (d[1] * two).abs(),
            z: (d[2] * two).abs(),
        };
        let neg = simd::map3(neg, mask_i);
        Octant8 {
            v0: simd::map3(v0, Grid8::int),
            s,
            // 1 + 2·neg (neg = −1 where s < 0)
            si: simd::map3(neg, |n| I8::ONE + n + n),
            neg,
            t,
        }
    }

    /// The trilinear blend of corners `c[x + 2y + 4z]` and, with `GRAD`, its world gradient
    /// `dt ⊙ s · 2 ⊙ (1/h)` (the scalar operation order).
    #[inline(always)]
    fn blend<const GRAD: bool>(&self, c: &[F8; 8], inv_h: &P8) -> (F8, P8) {
        let (f, dt) = trilinear_corners8::<GRAD>(c, &self.t);
        if !GRAD {
            return (f, dt);
        }
        let (s, two) = (&self.s, F8::splat(2.0));
        let g = P8 {
            x: dt.x * s[0] * two * inv_h.x,
            y: dt.y * s[1] * two * inv_h.y,
            z: dt.z * s[2] * two * inv_h.z,
        };
        (f, g)
    }
}

/// Octant of the half-spacing lattice containing `u` (coset-0 index units), around the nearest
/// coset-0 sample `v₀ = round(u)`: the orientation `s = sign(u − v₀)` (+1 at 0) and local
/// coordinates `t = 2|u − v₀| ∈ [0,1]³` (0 at `v₀`, 1 at the opposite corner `v₀ + s/2`).
#[inline(always)]
fn octant(u: Vec3) -> (Vec3, Vec3, Vec3) {
    let v0 = u.round();
    let d = u - v0;
    let s = Vec3::select(d.cmplt(Vec3::ZERO), Vec3::NEG_ONE, Vec3::ONE);
    (v0, s, (d * 2.0).abs())
}

super::grid::grid_filter! {
    /// BCC DC-spline, evaluated with 8 loads (§2.2).
    ///
    /// In the octant from `v₀` (coset 0) to `v₁ = v₀ + s/2` (coset 1, index `i₁ = v₀ + (s − 1)/2`),
    /// the corners are: `A = C₀[v₀]` at `t = 0`; `B = C₁[i₁]` at `t = (1,1,1)`; the three mixed
    /// points next to `v₀`, `X_k = ½(A + C₀[v₀ + s_k e_k])` at `t = e_k`; and the three next to
    /// `v₁`, `Y_k = ½(B + C₁[i₁ − s_k e_k])` at `t = (1,1,1) − e_k`. Each mixed point is the mean of
    /// its two nearest BCC samples, at distance `h/2` along one axis.
    BccDcSpline,
    "The DC-spline on `vol`, which must be BCC."
}

impl<'a> BccDcSpline<'a> {
    /// Packet kernel: the 8 loads of [`BccDcSpline::eval`] per lane, then the same trilinear
    /// blend. Coset-0 indices are `v₀` and `v₀ + s_k e_k`, coset-1 indices `i₁ = v₀ + (s − 1)/2`
    /// (`v₀` plus the `s < 0` mask) and `i₁ − s_k e_k`.
    #[inline(always)]
    fn eval8<const GRAD: bool, const K: u8>(&self, p: &P8) -> (F8, P8) {
        let g = &self.g8;
        let o = Octant8::of(g, p);
        let (v0, s, neg) = (o.v0, o.si, o.neg);
        let i1 = [v0[0] + neg[0], v0[1] + neg[1], v0[2] + neg[2]];
        let (ax0, ay0, az0) = (g.ax::<0>(v0[0]), g.ax::<1>(v0[1]), g.ax::<2>(v0[2]));
        let (ax1, ay1, az1) = (
            g.ax::<0>(v0[0] + s[0]),
            g.ax::<1>(v0[1] + s[1]),
            g.ax::<2>(v0[2] + s[2]),
        );
        let (bx0, by0, bz0) = (g.ax::<0>(i1[0]), g.ax::<1>(i1[1]), g.ax::<2>(i1[2]));
        let (bx1, by1, bz1) = (
            g.ax::<0>(i1[0] - s[0]),
            g.ax::<1>(i1[1] - s[1]),
            g.ax::<2>(i1[2] - s[2]),
        );
        let (c0, c1) = (g.coset_const(0), g.coset_const(1));
        let a = g.load::<K>(c0, ax0, ay0, az0);
        let b = g.load::<K>(c1, bx0, by0, bz0);
        let half = F8::splat(0.5);
        let xx = half * (a + g.load::<K>(c0, ax1, ay0, az0));
        let xy = half * (a + g.load::<K>(c0, ax0, ay1, az0));
        let xz = half * (a + g.load::<K>(c0, ax0, ay0, az1));
        let yx = half * (b + g.load::<K>(c1, bx1, by0, bz0));
        let yy = half * (b + g.load::<K>(c1, bx0, by1, bz0));
        let yz = half * (b + g.load::<K>(c1, bx0, by0, bz1));
        let c = [a, xx, xy, yz, xz, yy, yx, b];
        o.blend::<GRAD>(&c, g.inv_h())
    }

    #[inline(always)]
    fn eval(&self, p: Vec3) -> (f32, Vec3) {
        let u = self.grid.to_index(p);
        let (v0f, sf, t) = octant(u);
        let v0 = v0f.as_i64vec3();
        let s = sf.as_i64vec3();
        let i1 = v0 + (s - 1) / 2;
        let c0 = |q: glam::I64Vec3| self.vol.at(0, q.x, q.y, q.z);
        let c1 = |q: glam::I64Vec3| self.vol.at(1, q.x, q.y, q.z);
        let a = c0(v0);
        let b = c1(i1);
        let (ex, ey, ez) = (glam::I64Vec3::X, glam::I64Vec3::Y, glam::I64Vec3::Z);
        let xx = 0.5 * (a + c0(v0 + ex * s.x));
        let xy = 0.5 * (a + c0(v0 + ey * s.y));
        let xz = 0.5 * (a + c0(v0 + ez * s.z));
        let yx = 0.5 * (b + c1(i1 - ex * s.x));
        let yy = 0.5 * (b + c1(i1 - ey * s.y));
        let yz = 0.5 * (b + c1(i1 - ez * s.z));
        // corners c[x + 2y + 4z] in local t coordinates
        let c = [a, xx, xy, yz, xz, yy, yx, b];
        let (f, dt) = trilinear_corners(&c, t);
        (f, dt * sf * 2.0 * self.grid.inv_h)
    }
}

super::field_from_eval!(BccDcSpline);

super::grid::grid_filter! {
    /// FCC DC-spline (§2.3).
    ///
    /// In half-units `U = 2u`, the octant from the nearest coset-0 point `v₀ = 2·round(U/2)` has
    /// corners `P = v₀ + s ⊙ q`, `q ∈ {0,1}³`. Even-sum corners are FCC samples; odd-sum corners are
    /// the octahedral holes, each the mean of its 6 axis neighbours at distance `h/2`, all FCC
    /// samples: `H(P) = ⅙ Σ_{±e_k} F(P ± e_k)`. The 4 holes touch 16 distinct samples, 4 per coset.
    FccDcSpline,
    "The DC-spline on `vol`, which must be FCC."
}

impl<'a> FccDcSpline<'a> {
    /// Packet kernel: the 16 distinct samples of [`FccDcSpline::eval`] per lane (4 per coset;
    /// RECONSTRUCTION.md §2.3), the holes as the same pairwise sums, then the same trilinear
    /// blend.
    ///
    /// With `v₀ = 2m` (half-units) and `q ∈ {−1, 0, 1, 2}` per axis in s-scaled half-units, the
    /// point `P = 2m + s·q` has coset index `⌊P/2⌋` (an arithmetic shift) and a coset fixed by
    /// the parity pattern of `q`, so every load has a constant coset.
    #[inline(always)]
    fn eval8<const GRAD: bool, const K: u8>(&self, p: &P8) -> (F8, P8) {
        let g = &self.g8;
        let o = Octant8::of(g, p);
        let (m, s) = (o.v0, o.si);
        // coset index of 2m + s·q along each axis, for q = -1, 0, 1, 2
        let at = |k: usize, q: i32| {
            let pk = m[k] + m[k] + s[k] * I8::splat(q);
            pk >> 1
        };
        let qs = [-1, 0, 1, 2];
        let xs = simd::map4(qs, |q| g.ax::<0>(at(0, q)));
        let ys = simd::map4(qs, |q| g.ax::<1>(at(1, q)));
        let zs = simd::map4(qs, |q| g.ax::<2>(at(2, q)));
        let cs = simd::map4([0, 1, 2, 3], |c| g.coset_const(c));
        // F(q) for an FCC point q (s-scaled half-units relative to v₀)
        let f = |c: usize, q: [i32; 3]| {
            let ix = |q: i32| (q + 1) as usize;
            g.load::<K>(cs[c], xs[ix(q[0])], ys[ix(q[1])], zs[ix(q[2])])
        };
        let c000 = f(0, [0, 0, 0]);
        let c200 = f(0, [2, 0, 0]);
        let c020 = f(0, [0, 2, 0]);
        let c002 = f(0, [0, 0, 2]);
        let c011 = f(1, [0, 1, 1]);
        let c01m = f(1, [0, 1, -1]);
        let c0m1 = f(1, [0, -1, 1]);
        let c211 = f(1, [2, 1, 1]);
        let c101 = f(2, [1, 0, 1]);
        let c10m = f(2, [1, 0, -1]);
        let cm01 = f(2, [-1, 0, 1]);
        let c121 = f(2, [1, 2, 1]);
        let c110 = f(3, [1, 1, 0]);
        let c1m0 = f(3, [1, -1, 0]);
        let cm10 = f(3, [-1, 1, 0]);
        let c112 = f(3, [1, 1, 2]);
        let sixth = F8::splat(1.0 / 6.0);
        // holes: (x pair + y pair + z pair) / 6, as in the scalar code
        let h100 = ((c200 + c000) + (c110 + c1m0) + (c101 + c10m)) * sixth;
        let h010 = ((c110 + cm10) + (c020 + c000) + (c011 + c01m)) * sixth;
        let h001 = ((c101 + cm01) + (c011 + c0m1) + (c002 + c000)) * sixth;
        let h111 = ((c211 + c011) + (c121 + c101) + (c112 + c110)) * sixth;
        let c = [c000, h100, h010, c110, h001, c101, c011, h111];
        o.blend::<GRAD>(&c, g.inv_h())
    }

    #[inline(always)]
    fn eval(&self, p: Vec3) -> (f32, Vec3) {
        let u = self.grid.to_index(p);
        let (v0f, sf, t) = octant(u);
        let v0 = (v0f * 2.0).as_i64vec3();
        let s = sf.as_i64vec3();
        let f = |q: glam::I64Vec3| at_half_units(self.vol, q.to_array());
        let mut c = [0.0f32; 8];
        for (n, cn) in c.iter_mut().enumerate() {
            let q = glam::I64Vec3::new((n & 1) as i64, ((n >> 1) & 1) as i64, (n >> 2) as i64);
            let pt = v0 + s * q;
            *cn = if (q.x + q.y + q.z) % 2 == 0 {
                f(pt)
            } else {
                let (ex, ey, ez) = (glam::I64Vec3::X, glam::I64Vec3::Y, glam::I64Vec3::Z);
                // summed pairwise, so the result does not depend on the octant's orientation
                ((f(pt + ex) + f(pt - ex)) + (f(pt + ey) + f(pt - ey)) + (f(pt + ez) + f(pt - ez)))
                    * (1.0 / 6.0)
            };
        }
        let (val, dt) = trilinear_corners(&c, t);
        (val, dt * sf * 2.0 * self.grid.inv_h)
    }
}

super::field_from_eval!(FccDcSpline);
