//! Value and gradient errors of a sampler against the exact signal at probe points.
//!
//! For probe points `p_i` (uniform in `[−0.9, 0.9]³`), reconstructed values `f_i`, gradients
//! `g_i`, and the exact `f*_i`, `g*_i` (f64, [`Signal::value`], [`Signal::gradient`]):
//!
//! ```text
//! RMSE      = √( Σ (f_i − f*_i)² / M )            max error = max |f_i − f*_i|
//! angle     = √( Σ_G θ_i² / |G| ),   θ_i = acos( g_i·g*_i / (|g_i| |g*_i|) ) in degrees
//! magnitude = √( Σ_G (|g_i| − |g*_i|)² / Σ_G |g*_i|² )
//! ```
//!
//! over `G`, the points where `|g*_i| ≥ 0.01 · √(Σ|g*|²/M)`: where the exact gradient vanishes
//! the angle is undefined and a shading normal means nothing. A reconstructed gradient of zero
//! length counts as 90° (it gives no direction). Values and gradients come from the 8-lane
//! kernels (`value8`, `gradient8`), the path the renderer takes.

use glam::{DVec3, Vec3};

use crate::recon::Sampler;
use crate::recon::build::SamplerVisitor;
use crate::recon::simd::{LANES, P8};
use crate::volume::synth::Signal;

/// The exact signal at the probe points.
pub struct Exact {
    pub values: Vec<f64>,
    pub gradients: Vec<DVec3>,
    /// `0.01 · RMS |g*|`: the smallest exact gradient whose angle is measured.
    pub min_gradient: f64,
}

impl Exact {
    /// Evaluates `signal` at `points`.
    pub fn at(signal: Signal, points: &[Vec3]) -> Exact {
        let values: Vec<f64> = points
            .iter()
            .map(|p| signal.value(p.as_dvec3().to_array()))
            .collect();
        let gradients: Vec<DVec3> = points
            .iter()
            .map(|p| DVec3::from(signal.gradient(p.as_dvec3().to_array())))
            .collect();
        let ms = gradients.iter().map(|g| g.length_squared()).sum::<f64>()
            / gradients.len().max(1) as f64;
        Exact {
            values,
            gradients,
            min_gradient: 0.01 * ms.sqrt(),
        }
    }
}

/// The measured errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorReport {
    pub rmse: f64,
    pub max_error: f64,
    pub gradient_points: usize,
    pub angle_rms_deg: f64,
    pub magnitude_rel: f64,
}

/// Measures a sampler's errors at `points` against `exact`.
pub struct Errors<'a> {
    pub points: &'a [Vec3],
    pub exact: &'a Exact,
}

impl SamplerVisitor for Errors<'_> {
    type Output = ErrorReport;
    fn visit<S: Sampler>(self, s: &S) -> ErrorReport {
        let mut values = Vec::with_capacity(self.points.len());
        let mut grads = Vec::with_capacity(self.points.len());
        for p in self.points.chunks(LANES) {
            // A short tail is padded with its last point.
            let lanes: [Vec3; LANES] = std::array::from_fn(|i| p[i.min(p.len() - 1)]);
            let packet = P8::from_points(&lanes);
            let v = s.value8(&packet).to_array();
            let g = s.gradient8(&packet).points();
            values.extend_from_slice(&v[..p.len()]);
            grads.extend_from_slice(&g[..p.len()]);
        }
        errors(&values, &grads, self.exact)
    }
}

/// The formulas of the module documentation.
pub fn errors(values: &[f32], gradients: &[Vec3], exact: &Exact) -> ErrorReport {
    let m = values.len().max(1) as f64;
    let (mut se, mut max_error) = (0.0f64, 0.0f64);
    for (v, e) in values.iter().zip(&exact.values) {
        let d = (*v as f64 - e).abs();
        se += d * d;
        max_error = max_error.max(d);
    }
    let (mut n, mut angle2, mut mag2, mut ref2) = (0usize, 0.0f64, 0.0f64, 0.0f64);
    for (g, e) in gradients.iter().zip(&exact.gradients) {
        let le = e.length();
        if le < exact.min_gradient {
            continue;
        }
        let g = g.as_dvec3();
        let lg = g.length();
        let theta = if lg > 0.0 {
            (g.dot(*e) / (lg * le)).clamp(-1.0, 1.0).acos().to_degrees()
        } else {
            90.0
        };
        n += 1;
        angle2 += theta * theta;
        mag2 += (lg - le) * (lg - le);
        ref2 += le * le;
    }
    ErrorReport {
        rmse: (se / m).sqrt(),
        max_error,
        gradient_points: n,
        angle_rms_deg: if n > 0 {
            (angle2 / n as f64).sqrt()
        } else {
            0.0
        },
        magnitude_rel: if ref2 > 0.0 {
            (mag2 / ref2).sqrt()
        } else {
            0.0
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exact(values: Vec<f64>, gradients: Vec<DVec3>) -> Exact {
        Exact {
            values,
            gradients,
            min_gradient: 0.1,
        }
    }

    #[test]
    fn formulas_on_known_errors() {
        let e = exact(
            vec![0.0, 1.0, 0.5, 0.25],
            vec![DVec3::X, DVec3::Y * 2.0, DVec3::Z, DVec3::ZERO],
        );
        // Value errors 0.1, −0.2, 0, 0: RMSE = √(0.05/4).
        let v = [0.1f32, 0.8, 0.5, 0.25];
        // Gradients: exact; rotated 90° at the same length; half length, same direction; the
        // last point's exact gradient is zero and does not count.
        let g = [Vec3::X, Vec3::X * 2.0, Vec3::Z * 0.5, Vec3::X];
        let r = errors(&v, &g, &e);
        assert!((r.rmse - (0.05f64 / 4.0).sqrt()).abs() < 1e-7, "{r:?}");
        assert!((r.max_error - 0.2).abs() < 1e-7);
        assert_eq!(r.gradient_points, 3);
        assert!((r.angle_rms_deg - (8100.0f64 / 3.0).sqrt()).abs() < 1e-9);
        // Σ(|g|−|g*|)² = 0 + 0 + 0.25; Σ|g*|² = 1 + 4 + 1.
        assert!((r.magnitude_rel - (0.25f64 / 6.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_zero_gradient_has_no_direction() {
        let e = exact(vec![0.0], vec![DVec3::X]);
        let r = errors(&[0.0], &[Vec3::ZERO], &e);
        assert_eq!(r.angle_rms_deg, 90.0);
        assert_eq!(r.magnitude_rel, 1.0);
    }
}
