//! The `analytic` filter: the exact synthetic signal, evaluated in `f64` — the ground truth that
//! reconstructions are compared against.

use glam::Vec3;

use super::Field;
use crate::volume::synth::Signal;

/// The continuous signal itself.
pub struct Analytic(pub Signal);

impl Field for Analytic {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        self.0.value(p.as_dvec3().to_array()) as f32
    }
    #[inline]
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        let q = p.as_dvec3().to_array();
        let g = self.0.gradient(q);
        (
            self.0.value(q) as f32,
            Vec3::new(g[0] as f32, g[1] as f32, g[2] as f32),
        )
    }
}
