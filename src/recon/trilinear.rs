//! CC trilinear interpolation: the tensor product of linear B-splines (order 2, C⁰,
//! interpolating; 8 samples).
//!
//! With `u = (p − o)/h`, `i = ⌊u⌋` and `t = u − i`, the value is the trilinear blend of the 8
//! samples of the cell `i + {0,1}³`; its gradient is `(1/h) ⊙ ∂f/∂t`, piecewise bilinear and
//! discontinuous across cell faces.
//!
//! The packet kernel ([`Field::value8`]) is the same computation on 8 points with the same
//! operation order, so on an `f32` volume it is bit-identical to the scalar reference: floor in
//! `F8`, per-axis clamped indices in `I8`, and the two x-neighbours of each of the 4 rows read
//! as one 64-bit pair per lane ([`Grid8::load_x_pair_raw`](super::grid::Grid8::load_x_pair_raw); 4 loads
//! per point instead of 8). Compact (`u8`/`u16`) corners are blended as stored and decoded once
//! per point ([`Grid8::decode`](super::grid::Grid8::decode): the blend's weights sum to 1), which
//! differs from the reference's decode-then-blend by rounding only.

use glam::Vec3;

use super::Field;
use super::grid::{trilinear_corners, trilinear_corners8};
use super::simd::{F8, I8, P8};

super::grid::grid_filter! {
    /// Trilinear on a CC volume.
    Trilinear,
    "Trilinear on `vol`, which must be CC."
}

impl<'a> Trilinear<'a> {
    /// The 8 cell corners `c[x + 2y + 4z]` (stored values, [`Grid8::decode`] undone) and local
    /// coordinates of each lane.
    ///
    /// [`Grid8::decode`]: super::grid::Grid8::decode
    #[inline(always)]
    fn corners8<const K: u8>(&self, p: &P8) -> ([F8; 8], P8) {
        let g = &self.g8;
        let (x, [y0, y1], [z0, z1], t) = g.cell8(p);
        let one = I8::ONE;
        let mut c = [F8::ZERO; 8];
        if g.has_pairs() {
            (c[0], c[1]) = g.load_x_pair_raw::<K>(x, y0, z0);
            (c[2], c[3]) = g.load_x_pair_raw::<K>(x, y1, z0);
            (c[4], c[5]) = g.load_x_pair_raw::<K>(x, y0, z1);
            (c[6], c[7]) = g.load_x_pair_raw::<K>(x, y1, z1);
        } else {
            let c0 = g.coset_const(0);
            let (x0, x1) = (g.ax::<0>(x), g.ax::<0>(x + one));
            for (n, cn) in c.iter_mut().enumerate() {
                let xs = if n & 1 == 0 { x0 } else { x1 };
                let ys = if n & 2 == 0 { y0 } else { y1 };
                let zs = if n & 4 == 0 { z0 } else { z1 };
                *cn = g.load_raw::<K>(c0, xs, ys, zs);
            }
        }
        (c, t)
    }

    #[inline(always)]
    fn value8_kernel<const K: u8>(&self, p: &P8) -> F8 {
        let (c, t) = self.corners8::<K>(p);
        self.g8.decode::<K>(trilinear_corners8::<false>(&c, &t).0)
    }

    #[inline(always)]
    fn value_gradient8_kernel<const K: u8>(&self, p: &P8) -> (F8, P8) {
        let g = &self.g8;
        let (c, t) = self.corners8::<K>(p);
        let (f, d) = trilinear_corners8::<true>(&c, &t);
        let s = g.inv_h();
        (
            g.decode::<K>(f),
            P8 {
                x: g.decode_slope::<K>(d.x) * s.x,
                y: g.decode_slope::<K>(d.y) * s.y,
                z: g.decode_slope::<K>(d.z) * s.z,
            },
        )
    }

    #[inline(always)]
    fn eval(&self, p: Vec3) -> (f32, Vec3) {
        let u = self.grid.to_index(p);
        let i = u.floor();
        let t = u - i;
        let [x, y, z] = i.as_i64vec3().to_array();
        // Two clamped offsets per axis, their 8 sums, and one read of all 8 corners
        // (`Volume::axis_offset`, `Volume::values_at`).
        let v = self.vol;
        let xs = [v.axis_offset(0, x), v.axis_offset(0, x + 1)];
        let ys = [v.axis_offset(1, y), v.axis_offset(1, y + 1)];
        let zs = [v.axis_offset(2, z), v.axis_offset(2, z + 1)];
        let c: [f32; 8] = v.values_at(std::array::from_fn(|n| {
            xs[n & 1] + ys[(n >> 1) & 1] + zs[n >> 2]
        }));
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
    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        super::grid::by_kind!(self.g8.kind(), K => self.value8_kernel::<K>(p))
    }
    #[inline]
    fn value_gradient8(&self, p: &P8) -> (F8, P8) {
        super::grid::by_kind!(self.g8.kind(), K => self.value_gradient8_kernel::<K>(p))
    }
}
