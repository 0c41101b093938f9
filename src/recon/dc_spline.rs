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

use glam::Vec3;

use super::Field;
use super::grid::{Grid, at_half_units, trilinear_corners};
use crate::volume::Volume;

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

/// BCC DC-spline, evaluated with 8 loads (§2.2).
///
/// In the octant from `v₀` (coset 0) to `v₁ = v₀ + s/2` (coset 1, index `i₁ = v₀ + (s − 1)/2`),
/// the corners are: `A = C₀[v₀]` at `t = 0`; `B = C₁[i₁]` at `t = (1,1,1)`; the three mixed
/// points next to `v₀`, `X_k = ½(A + C₀[v₀ + s_k e_k])` at `t = e_k`; and the three next to
/// `v₁`, `Y_k = ½(B + C₁[i₁ − s_k e_k])` at `t = (1,1,1) − e_k`. Each mixed point is the mean of
/// its two nearest BCC samples, at distance `h/2` along one axis.
pub struct BccDcSpline<'a> {
    vol: &'a Volume,
    grid: Grid,
}

impl<'a> BccDcSpline<'a> {
    /// The DC-spline on `vol`, which must be BCC.
    pub fn new(vol: &'a Volume) -> Self {
        BccDcSpline {
            vol,
            grid: Grid::of(vol),
        }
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

impl Field for BccDcSpline<'_> {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        self.eval(p).0
    }
    #[inline]
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        self.eval(p)
    }
}

/// FCC DC-spline (§2.3).
///
/// In half-units `U = 2u`, the octant from the nearest coset-0 point `v₀ = 2·round(U/2)` has
/// corners `P = v₀ + s ⊙ q`, `q ∈ {0,1}³`. Even-sum corners are FCC samples; odd-sum corners are
/// the octahedral holes, each the mean of its 6 axis neighbours at distance `h/2`, all FCC
/// samples: `H(P) = ⅙ Σ_{±e_k} F(P ± e_k)`. The 4 holes touch 16 distinct samples, 4 per coset.
pub struct FccDcSpline<'a> {
    vol: &'a Volume,
    grid: Grid,
}

impl<'a> FccDcSpline<'a> {
    /// The DC-spline on `vol`, which must be FCC.
    pub fn new(vol: &'a Volume) -> Self {
        FccDcSpline {
            vol,
            grid: Grid::of(vol),
        }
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

impl Field for FccDcSpline<'_> {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        self.eval(p).0
    }
    #[inline]
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        self.eval(p)
    }
}
