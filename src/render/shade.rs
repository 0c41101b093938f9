//! Blinn–Phong headlight shading.
//!
//! The light sits at the camera, so the light and view directions coincide: `L = V = −dir`
//! (toward the eye along the ray), and the half vector `H = normalize(L + V) = L`. With the
//! surface normal taken from the field gradient,
//!
//! ```text
//! n = −∇f / |∇f|      (points out of high values, i.e. out of the "object")
//! n ← n · sign(n·V)   (two-sided: flipped toward the viewer, so n·V ≥ 0)
//! c = k_a·base + k_d·max(0, n·L)·base + k_s·max(0, n·H)^shininess · (1, 1, 1)
//! ```
//!
//! Because of the flip and `L = V = H`, `max(0, n·L) = |∇f·V| / |∇f|`. Where the gradient vanishes
//! (or is not finite) there is no normal; the sample is then lit as if facing the light without
//! highlight, `c = (k_a + k_d)·base`, so flat regions keep their unshaded colour.

use glam::Vec3;

use crate::recon::simd::{F8, P8};

/// Blinn–Phong coefficients for a headlight (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Phong {
    /// Ambient weight `k_a`.
    pub ambient: f32,
    /// Diffuse weight `k_d`.
    pub diffuse: f32,
    /// Specular weight `k_s` (white highlight).
    pub specular: f32,
    /// Specular exponent.
    pub shininess: f32,
}

impl Default for Phong {
    /// `k_a = 0.3, k_d = 0.7, k_s = 0.25, shininess = 32`: `k_a + k_d = 1`, so a surface facing
    /// the viewer keeps its transfer-function colour, plus a highlight.
    fn default() -> Self {
        Phong {
            ambient: 0.3,
            diffuse: 0.7,
            specular: 0.25,
            shininess: 32.0,
        }
    }
}

impl Phong {
    /// The shaded colour of `base` at a point with field gradient `gradient`, seen along a ray
    /// whose unit vector toward the eye is `to_eye`.
    #[inline]
    pub fn headlight(&self, base: Vec3, gradient: Vec3, to_eye: Vec3) -> Vec3 {
        let len = gradient.length();
        if !(len > 0.0 && len.is_finite()) {
            return base * (self.ambient + self.diffuse);
        }
        // n = −∇f/|∇f| flipped toward the viewer: n·L = |∇f·V|/|∇f|.
        let n_dot_l = (gradient.dot(to_eye) / len).abs().min(1.0);
        base * (self.ambient + self.diffuse * n_dot_l)
            + Vec3::splat(self.specular * n_dot_l.powf(self.shininess))
    }

    /// [`Phong::headlight`] on 8 lanes (`wide`'s `pow`, within a few ulp of `powf`).
    #[inline]
    pub fn headlight8(&self, base: [F8; 3], g: &P8, to_eye: Vec3) -> [F8; 3] {
        let len = (g.x * g.x + g.y * g.y + g.z * g.z).sqrt();
        let dot = g.x * F8::splat(to_eye.x) + g.y * F8::splat(to_eye.y) + g.z * F8::splat(to_eye.z);
        let n_dot_l = (dot / len).abs().min(F8::ONE);
        let degenerate = !(len.simd_gt(F8::ZERO) & len.is_finite());
        let n_dot_l = degenerate.select(F8::ZERO, n_dot_l);
        let spec = F8::splat(self.specular) * n_dot_l.powf_simd(F8::splat(self.shininess));
        let spec = degenerate.select(F8::ZERO, spec);
        let lit = degenerate.select(
            F8::splat(self.ambient + self.diffuse),
            F8::splat(self.ambient) + F8::splat(self.diffuse) * n_dot_l,
        );
        base.map(|b| b * lit + spec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: Phong = Phong {
        ambient: 0.2,
        diffuse: 0.5,
        specular: 0.3,
        shininess: 8.0,
    };

    #[test]
    fn facing_the_light_gives_full_diffuse_and_highlight() {
        let base = Vec3::new(0.5, 0.25, 1.0);
        let c = P.headlight(base, Vec3::new(0.0, 0.0, -3.0), Vec3::Z);
        assert!((c - (base * 0.7 + Vec3::splat(0.3))).abs().max_element() < 1e-6);
        // Two-sided: the opposite gradient gives the same colour.
        let c2 = P.headlight(base, Vec3::new(0.0, 0.0, 3.0), Vec3::Z);
        assert_eq!(c, c2);
    }

    #[test]
    fn oblique_and_degenerate_normals() {
        let base = Vec3::ONE;
        // 60° between n and L: n·L = 0.5.
        let g = Vec3::new(3f32.sqrt() / 2.0, 0.0, 0.5);
        let c = P.headlight(base, g, Vec3::Z);
        let e = 0.2 + 0.5 * 0.5 + 0.3 * 0.5f32.powi(8);
        assert!((c - Vec3::splat(e)).abs().max_element() < 1e-6);
        // Grazing: only ambient.
        let c = P.headlight(base, Vec3::X, Vec3::Z);
        assert!((c - Vec3::splat(0.2)).abs().max_element() < 1e-6);
        // No gradient: ambient + diffuse, no highlight, no NaN.
        assert_eq!(P.headlight(base, Vec3::ZERO, Vec3::Z), Vec3::splat(0.7));
        assert_eq!(P.headlight(base, Vec3::NAN, Vec3::Z), Vec3::splat(0.7));
    }
}
