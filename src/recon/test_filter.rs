//! A filter that exists only in the library's tests, declared by the recipe of
//! docs/ARCHITECTURE.md ("Adding a filter"): this file (the field), one [`FilterDef`] in the
//! table and one arm in [`dispatch`](super::dispatch). The tests below then find it in the CLI
//! help, the scene parser, and the SIMD-vs-scalar matrix, none of which were edited for it.
//!
//! It is CC nearest neighbour written the plain way, `f(p) = F(round((p − o)/h))`, with the
//! lane-by-lane 8-wide default of [`Field`], and no GPU function.

use glam::Vec3;

use super::grid::Grid;
use super::{Bound, Derivative, Field, FilterDef, FilterKind, OnLattice};
use crate::lattice::Lattice;
use crate::volume::Volume;

/// The table entry.
pub const DEF: FilterDef = FilterDef {
    kind: FilterKind::TestNearest,
    name: "test-nearest",
    label: "test nearest",
    help: "CC nearest neighbour, for the library's own tests",
    on: &[OnLattice {
        lattice: Lattice::Cc,
        wgsl: None,
    }],
    default_on: &[],
    order: 1,
    margin: 1,
    bound: Bound::Convex,
    prefilter: false,
    derivative: Derivative::Zero,
    needs_signal: false,
};

/// CC nearest neighbour.
pub struct TestNearest<'a> {
    vol: &'a Volume,
    grid: Grid,
}

impl<'a> TestNearest<'a> {
    pub fn new(vol: &'a Volume) -> Self {
        TestNearest {
            vol,
            grid: Grid::of(vol),
        }
    }
}

impl Field for TestNearest<'_> {
    fn value(&self, p: Vec3) -> f32 {
        let u = self.grid.to_index(p).round();
        self.vol.at(0, u.x as i64, u.y as i64, u.z as i64)
    }
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        (self.value(p), Vec3::ZERO)
    }
}
