//! Nearest neighbour on CC, BCC and FCC (RECONSTRUCTION.md §4).
//!
//! The value at `p` is the sample whose Voronoi cell contains `p`:
//! * **CC**: `round(u)` with `u = (p − o)/h` per axis (cell: the cube).
//! * **BCC**: round in both cosets, `v₀ = round(u)` and `v₁ = round(u − ½) + ½`, and keep the
//!   closer (cell: the truncated octahedron).
//! * **FCC**: in half-units `U = 2u`, round; if the coordinate sum is odd, move the coordinate
//!   with the largest rounding error one step the other way (Conway–Sloane's rule for D₃; cell:
//!   the rhombic dodecahedron). The coset follows from the parity pattern and the coset index is
//!   `⌊U/2⌋` per axis.
//!
//! The reconstruction is piecewise constant, so its gradient is zero almost everywhere; scenes
//! that shade a nearest-neighbour volume pick `central` or `precomputed` gradients.

use glam::Vec3;

use super::Field;
use super::grid::Grid;
use crate::lattice::{Lattice, fcc_coset_of};
use crate::volume::Volume;

/// Voronoi-nearest sample.
pub struct Nearest<'a> {
    vol: &'a Volume,
    grid: Grid,
}

impl<'a> Nearest<'a> {
    /// Nearest neighbour on `vol` (any lattice).
    pub fn new(vol: &'a Volume) -> Self {
        Nearest {
            vol,
            grid: Grid::of(vol),
        }
    }

    /// The coset and index of the sample nearest to `p`.
    pub fn nearest_sample(&self, p: Vec3) -> (usize, [i64; 3]) {
        let u = self.grid.to_index(p);
        match self.vol.lattice() {
            Lattice::Cc => (0, u.round().as_i64vec3().to_array()),
            Lattice::Bcc => {
                let v0 = u.round();
                let v1 = (u - 0.5).round() + 0.5;
                if (u - v1).length_squared() < (u - v0).length_squared() {
                    (1, (v1 - 0.5).as_i64vec3().to_array())
                } else {
                    (0, v0.as_i64vec3().to_array())
                }
            }
            Lattice::Fcc => {
                let uu = u * 2.0;
                let mut r = uu.round();
                if (r.x + r.y + r.z).rem_euclid(2.0) == 1.0 {
                    let e = uu - r;
                    let a = e.abs();
                    let k = if a.x >= a.y && a.x >= a.z {
                        0
                    } else if a.y >= a.z {
                        1
                    } else {
                        2
                    };
                    r[k] += if e[k] > 0.0 { 1.0 } else { -1.0 };
                }
                let ri = r.as_i64vec3().to_array();
                (fcc_coset_of(ri), ri.map(|c| c.div_euclid(2)))
            }
        }
    }
}

impl Field for Nearest<'_> {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        let (c, [i, j, k]) = self.nearest_sample(p);
        self.vol.at(c, i, j, k)
    }
    #[inline]
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        (self.value(p), Vec3::ZERO)
    }
}
