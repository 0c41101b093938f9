//! World ↔ index mapping shared by the filters.
//!
//! A filter works in coset-0 index space `u = (p − o) / h` (per axis), in which coset `c`'s
//! sample `j` sits at `u = j + o_c`. Lattice points in *half-units* `U = 2u` are integer vectors;
//! for BCC and FCC a half-unit point `P` belongs to the coset given by its parity pattern and has
//! coset index `⌊P/2⌋` per axis (RECONSTRUCTION.md §1.1).

use glam::Vec3;

use crate::lattice::{Lattice, fcc_coset_of};
use crate::volume::Volume;

/// Origin and spacing of a volume, in `f32` for the hot path.
#[derive(Clone, Copy, Debug)]
pub struct Grid {
    pub origin: Vec3,
    pub h: Vec3,
    pub inv_h: Vec3,
}

impl Grid {
    /// The grid of `vol`.
    pub fn of(vol: &Volume) -> Grid {
        let o = vol.origin();
        let h = vol.spacing();
        let origin = Vec3::new(o[0] as f32, o[1] as f32, o[2] as f32);
        let h = Vec3::new(h[0] as f32, h[1] as f32, h[2] as f32);
        Grid {
            origin,
            h,
            inv_h: h.recip(),
        }
    }

    /// Coset-0 index coordinates of world point `p`.
    #[inline(always)]
    pub fn to_index(&self, p: Vec3) -> Vec3 {
        (p - self.origin) * self.inv_h
    }
}

/// The sample at half-unit lattice point `p` of a BCC or FCC volume (CC: all-even `p`).
#[inline(always)]
pub fn at_half_units(vol: &Volume, p: [i64; 3]) -> f32 {
    let coset = match vol.lattice() {
        Lattice::Cc => 0,
        Lattice::Bcc => (p[0].rem_euclid(2)) as usize,
        Lattice::Fcc => fcc_coset_of(p),
    };
    vol.at(
        coset,
        p[0].div_euclid(2),
        p[1].div_euclid(2),
        p[2].div_euclid(2),
    )
}

/// Trilinear interpolation of corner values `c[x + 2y + 4z]` at local coordinates `t ∈ [0,1]³`,
/// with its gradient with respect to `t`.
#[inline(always)]
pub fn trilinear_corners(c: &[f32; 8], t: Vec3) -> (f32, Vec3) {
    let lerp = |a: f32, b: f32, s: f32| a + (b - a) * s;
    // along x
    let x00 = lerp(c[0], c[1], t.x);
    let x10 = lerp(c[2], c[3], t.x);
    let x01 = lerp(c[4], c[5], t.x);
    let x11 = lerp(c[6], c[7], t.x);
    // along y
    let y0 = lerp(x00, x10, t.y);
    let y1 = lerp(x01, x11, t.y);
    let f = lerp(y0, y1, t.z);
    // ∂f/∂t_x: bilinear (t_y, t_z) interpolation of the x-differences, and likewise.
    let dx00 = c[1] - c[0];
    let dx10 = c[3] - c[2];
    let dx01 = c[5] - c[4];
    let dx11 = c[7] - c[6];
    let dx = lerp(lerp(dx00, dx10, t.y), lerp(dx01, dx11, t.y), t.z);
    let dy = lerp(x10 - x00, x11 - x01, t.z);
    let dz = y1 - y0;
    (f, Vec3::new(dx, dy, dz))
}
