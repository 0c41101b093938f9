//! The SIMD-vs-scalar check every filter must pass, as a [`SamplerVisitor`]: the test matrices
//! (tests/simd.rs, and the library's own test of the test-only filter) run it over the filter
//! table, so a new filter is checked without editing them.
//!
//! At every point of a set (a multiple of 8, taken 8 at a time as one packet) the packet value
//! must be within `1e-5` of the scalar value, and, when gradients are compared, the packet
//! gradient within `tol · max(|g|, 1)` of the scalar gradient `g` (`tol = 1e-5` times the
//! caller's factor: central differences divide value differences by `2δ`).

use glam::Vec3;

use super::Sampler;
use super::build::SamplerVisitor;
use super::simd::P8;

/// Compares a sampler's packet paths with its scalar paths at `points`.
pub struct PacketsMatchScalar<'a> {
    pub points: &'a [Vec3],
    /// What is checked, for the message.
    pub what: String,
    /// Whether gradients are compared too (not across cell faces, where they jump).
    pub gradients: bool,
    /// Factor on the gradient tolerance.
    pub gradient_factor: f32,
}

impl SamplerVisitor for PacketsMatchScalar<'_> {
    /// The first disagreement, described.
    type Output = Result<(), String>;
    fn visit<S: Sampler>(self, s: &S) -> Result<(), String> {
        if !self.points.len().is_multiple_of(8) {
            return Err(format!(
                "{}: {} points, not packets of 8",
                self.what,
                self.points.len()
            ));
        }
        for chunk in self.points.chunks_exact(8) {
            let pk = P8::from_points(chunk.try_into().expect("8 points"));
            let v8 = s.value8(&pk).to_array();
            let g8 = self.gradients.then(|| s.gradient8(&pk));
            for (i, &p) in chunk.iter().enumerate() {
                let v = s.value(p);
                let close = (v8[i] - v).abs() <= 1e-5;
                if !close {
                    return Err(format!(
                        "{}: value8 {} != value {v} at {p:?} (lane {i})",
                        self.what, v8[i]
                    ));
                }
                if let Some(g8) = &g8 {
                    let g = s.gradient(p);
                    let gs = g8.lane(i);
                    let tol = 1e-5 * self.gradient_factor * g.length().max(1.0);
                    let close = (gs - g).abs().max_element() <= tol;
                    if !close {
                        return Err(format!(
                            "{}: gradient8 {gs:?} != gradient {g:?} at {p:?} (lane {i})",
                            self.what
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}
