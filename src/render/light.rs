//! Lights: directional and point lights with colour and intensity, lit by Blinn–Phong one light
//! at a time; the headlight ([`super::shade`]) stays the default when a scene names none.
//!
//! A scene gives lights in world units; the renderer turns them into the volume frame once per
//! frame ([`Rig::new`]). With `E_i = intensity_i · colour_i`, `S_i ∈ [0, 1]` the light's
//! transmittance to the sample (1 without shadows, [`super::shadow`]) and `A ∈ [0, 1]` the
//! ambient visibility (1 without ambient occlusion, [`super::shadow::occlusion`]):
//!
//! ```text
//! shaded   (gradient normal n = −∇f/|∇f| flipped toward the eye, L_i toward light i, V toward
//!           the eye, H_i = normalize(L_i + V)):
//!   c = base·(k_a·A + k_d·Σ_i E_i·S_i·max(0, n·L_i)) + k_s·Σ_i E_i·S_i·max(0, n·H_i)^shininess
//!           (the highlight only where n·L_i > 0)
//! degenerate gradient (zero or not finite): lit as facing every light, no highlight,
//!   c = base·(k_a·A + k_d·Σ_i E_i·S_i)
//! unshaded (shading none, with shadows or occlusion: a scattering medium, no normal):
//!   c = base·(k_a·A + k_d·Σ_i E_i·S_i) / (k_a + k_d)
//! ```
//!
//! The headlight is the light with `L = V` and `E = 1`: then `H = V`, `n·L = n·H = |∇f·V|/|∇f|`,
//! and the shaded form is exactly [`Phong::headlight`]. Unshaded, an unshadowed, unoccluded
//! sample under the headlight keeps its colour.

use glam::{Mat3, Vec3};

use super::shade::Phong;
use crate::recon::simd::{F8, P8};

/// Most lights a scene may name.
pub const MAX_LIGHTS: usize = 8;

/// Where a light is, in the frame it is given in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// At the eye: `L = V` (the default light).
    Headlight,
    /// Infinitely far: light travels along `direction` (unit), so `L = −direction`.
    Directional { direction: Vec3 },
    /// At `position`: `L = normalize(position − p)`, no fall-off.
    Point { position: Vec3 },
}

/// A light: where it is, its linear RGB colour and its intensity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub color: [f32; 3],
    pub intensity: f32,
}

impl Light {
    /// The headlight of intensity 1, white.
    pub const HEADLIGHT: Light = Light {
        kind: LightKind::Headlight,
        color: [1.0; 3],
        intensity: 1.0,
    };

    /// `E = intensity · colour`.
    pub fn energy(&self) -> Vec3 {
        Vec3::from(self.color) * self.intensity
    }

    /// The light in a volume frame whose world axes are the columns of `frame` (orthogonal),
    /// moved by `shift` ([`super::Domain::shift`]): directions are turned by `Fᵀ`, positions
    /// become `Fᵀx − shift`.
    pub fn in_frame(&self, frame: Mat3, shift: Vec3) -> Light {
        let t = frame.transpose();
        let kind = match self.kind {
            LightKind::Headlight => LightKind::Headlight,
            LightKind::Directional { direction } => LightKind::Directional {
                direction: t * direction,
            },
            LightKind::Point { position } => LightKind::Point {
                position: t * position - shift,
            },
        };
        Light { kind, ..*self }
    }

    /// The unit vector from `p` toward the light and the distance to it (infinite for the
    /// headlight and a directional light).
    #[inline]
    pub fn toward(&self, p: Vec3, to_eye: Vec3) -> (Vec3, f32) {
        match self.kind {
            LightKind::Headlight => (to_eye, f32::INFINITY),
            LightKind::Directional { direction } => (-direction, f32::INFINITY),
            LightKind::Point { position } => {
                let d = position - p;
                let len = d.length();
                (d / len, len)
            }
        }
    }

    /// [`Light::toward`]'s direction on 8 lanes.
    #[inline(always)]
    pub fn toward8(&self, p: &P8, to_eye: Vec3) -> P8 {
        match self.kind {
            LightKind::Headlight => P8::splat(to_eye),
            LightKind::Directional { direction } => P8::splat(-direction),
            LightKind::Point { position } => {
                let (x, y, z) = (
                    F8::splat(position.x) - p.x,
                    F8::splat(position.y) - p.y,
                    F8::splat(position.z) - p.z,
                );
                let inv = F8::ONE / (x * x + y * y + z * z).sqrt();
                P8 {
                    x: x * inv,
                    y: y * inv,
                    z: z * inv,
                }
            }
        }
    }
}

/// The lights of a frame in the volume frame, with the Blinn–Phong weights, and whether the
/// samples are shaded with a gradient normal (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    pub phong: Phong,
    pub lights: Vec<Light>,
    /// Gradient normals (shading on); `false`: the unshaded form.
    pub shaded: bool,
}

impl Rig {
    /// `lights` (world; the headlight when empty) turned into the volume `frame`.
    pub fn new(phong: Phong, lights: &[Light], shaded: bool, frame: Mat3, shift: Vec3) -> Rig {
        let lights = if lights.is_empty() {
            vec![Light::HEADLIGHT]
        } else {
            lights.iter().map(|l| l.in_frame(frame, shift)).collect()
        };
        Rig {
            phong,
            lights,
            shaded,
        }
    }

    /// `1/(k_a + k_d)` of the unshaded form (1 when both are zero).
    fn unshaded_scale(&self) -> f32 {
        let s = self.phong.ambient + self.phong.diffuse;
        if s > 0.0 { 1.0 / s } else { 1.0 }
    }

    /// The lit colour of `base` at `p` (module documentation), with gradient `g` (used when
    /// shaded), light transmittances `shadow[i]` and ambient visibility `ao`.
    pub fn shade(
        &self,
        base: Vec3,
        g: Vec3,
        p: Vec3,
        to_eye: Vec3,
        shadow: &[f32],
        ao: f32,
    ) -> Vec3 {
        let Phong {
            ambient: ka,
            diffuse: kd,
            specular: ks,
            ..
        } = self.phong;
        let lit = |i: usize| self.lights[i].energy() * shadow[i];
        let len = g.length();
        if !(self.shaded && len > 0.0 && len.is_finite()) {
            let e: Vec3 = (0..self.lights.len()).map(lit).sum();
            let c = base * (ka * ao + kd * e);
            return if self.shaded {
                c
            } else {
                c * self.unshaded_scale()
            };
        }
        let mut n = -g / len;
        if n.dot(to_eye) < 0.0 {
            n = -n;
        }
        let power = self.phong.power();
        let (mut diffuse, mut spec) = (Vec3::ZERO, Vec3::ZERO);
        for (i, light) in self.lights.iter().enumerate() {
            let (l, _) = light.toward(p, to_eye);
            let n_dot_l = n.dot(l).min(1.0);
            if n_dot_l > 0.0 {
                let e = lit(i);
                let h = (l + to_eye).normalize_or_zero();
                let n_dot_h = n.dot(h).clamp(0.0, 1.0);
                diffuse += e * n_dot_l;
                spec += e * (ks * power.pow(n_dot_h));
            }
        }
        base * (ka * ao + kd * diffuse) + spec
    }

    /// [`Rig::shade`] on 8 lanes of premultiplied colour `a·base` with opacity `a`:
    /// `(a·base)·lit + a·spec`, per channel.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn shade8_premultiplied(
        &self,
        premult: [F8; 3],
        alpha: F8,
        g: &P8,
        p: &P8,
        to_eye: Vec3,
        shadow: &[F8],
        ao: F8,
    ) -> [F8; 3] {
        let Phong {
            ambient: ka,
            diffuse: kd,
            specular: ks,
            ..
        } = self.phong;
        let (ka, kd, ks) = (F8::splat(ka), F8::splat(kd), F8::splat(ks));
        let energy = |i: usize| self.lights[i].energy().to_array().map(F8::splat);
        let ambient = ka * ao;
        if !self.shaded {
            let mut e = [F8::ZERO; 3];
            for (i, s) in shadow.iter().enumerate().take(self.lights.len()) {
                let en = energy(i);
                for c in 0..3 {
                    e[c] += en[c] * *s;
                }
            }
            let scale = F8::splat(self.unshaded_scale());
            return std::array::from_fn(|c| premult[c] * ((ambient + kd * e[c]) * scale));
        }
        let len = (g.x * g.x + g.y * g.y + g.z * g.z).sqrt();
        let degenerate = !(len.simd_gt(F8::ZERO) & len.is_finite());
        let inv = -F8::ONE / len;
        let (mut nx, mut ny, mut nz) = (g.x * inv, g.y * inv, g.z * inv);
        let v = P8::splat(to_eye);
        let facing = (nx * v.x + ny * v.y + nz * v.z).simd_lt(F8::ZERO);
        nx = facing.select(-nx, nx);
        ny = facing.select(-ny, ny);
        nz = facing.select(-nz, nz);
        let power = self.phong.power();
        let (mut diffuse, mut spec) = ([F8::ZERO; 3], [F8::ZERO; 3]);
        for (i, light) in self.lights.iter().enumerate() {
            let l = light.toward8(p, to_eye);
            let n_dot_l = (nx * l.x + ny * l.y + nz * l.z).min(F8::ONE);
            let (hx, hy, hz) = (l.x + v.x, l.y + v.y, l.z + v.z);
            let hl = (hx * hx + hy * hy + hz * hz).sqrt();
            let hl = hl.simd_gt(F8::ZERO).select(F8::ONE / hl, F8::ZERO);
            let n_dot_h = ((nx * hx + ny * hy + nz * hz) * hl)
                .max(F8::ZERO)
                .min(F8::ONE);
            let on = n_dot_l.simd_gt(F8::ZERO) & !degenerate;
            // A degenerate lane faces every light: n·L = 1, no highlight.
            let d = degenerate.select(F8::ONE, on.select(n_dot_l, F8::ZERO));
            let sp = on.select(ks * power.pow8(n_dot_h), F8::ZERO);
            let en = energy(i);
            for c in 0..3 {
                let e = en[c] * shadow[i];
                diffuse[c] += e * d;
                spec[c] += e * sp;
            }
        }
        std::array::from_fn(|c| premult[c] * (ambient + kd * diffuse[c]) + alpha * spec[c])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_headlight_rig_is_the_headlight() {
        let phong = Phong::default();
        let rig = Rig::new(phong, &[], true, Mat3::IDENTITY, Vec3::ZERO);
        let base = Vec3::new(0.8, 0.5, 0.2);
        let to_eye = Vec3::new(0.3, -0.2, 0.9).normalize();
        for g in [
            Vec3::new(0.1, 0.4, -0.7),
            Vec3::new(-2.0, 0.1, 0.3),
            Vec3::ZERO,
            Vec3::NAN,
        ] {
            let a = rig.shade(base, g, Vec3::ZERO, to_eye, &[1.0], 1.0);
            let b = phong.headlight(base, g, to_eye);
            assert!((a - b).abs().max_element() < 1e-5, "{g}: {a} vs {b}");
        }
        // unshaded, unoccluded: the colour as it is
        let flat = Rig::new(phong, &[], false, Mat3::IDENTITY, Vec3::ZERO);
        let c = flat.shade(base, Vec3::X, Vec3::ZERO, to_eye, &[1.0], 1.0);
        assert!((c - base).abs().max_element() < 1e-6);
    }

    #[test]
    fn a_light_behind_the_surface_leaves_ambient_and_shadow_scales_the_rest() {
        let phong = Phong::default();
        let down = Light {
            kind: LightKind::Directional {
                direction: -Vec3::Z,
            },
            color: [1.0, 0.5, 0.25],
            intensity: 2.0,
        };
        let rig = Rig::new(phong, &[down], true, Mat3::IDENTITY, Vec3::ZERO);
        let base = Vec3::ONE;
        let to_eye = Vec3::Z;
        // field increasing downward: normal +z, facing the light
        let g = -Vec3::Z;
        let lit = rig.shade(base, g, Vec3::ZERO, to_eye, &[1.0], 1.0);
        let e = Vec3::new(2.0, 1.0, 0.5);
        let want = Vec3::splat(phong.ambient) + e * phong.diffuse + e * phong.specular;
        assert!((lit - want).abs().max_element() < 1e-5, "{lit} vs {want}");
        let half = rig.shade(base, g, Vec3::ZERO, to_eye, &[0.5], 0.5);
        let want = Vec3::splat(0.5 * phong.ambient) + 0.5 * e * (phong.diffuse + phong.specular);
        assert!((half - want).abs().max_element() < 1e-5);
        // seen from below, the light is behind the surface: ambient only
        let under = rig.shade(base, g, Vec3::ZERO, -Vec3::Z, &[1.0], 1.0);
        assert!((under - Vec3::splat(phong.ambient)).abs().max_element() < 1e-6);
    }

    #[test]
    fn eight_lanes_equal_the_scalar_rig() {
        let mut r = crate::accuracy::SplitMix64(5);
        let mut rnd = || r.next_f64() as f32 * 2.0 - 1.0;
        let lights = [
            Light {
                kind: LightKind::Point {
                    position: Vec3::new(2.0, 1.0, 3.0),
                },
                color: [1.0, 0.9, 0.8],
                intensity: 0.7,
            },
            Light {
                kind: LightKind::Directional {
                    direction: Vec3::new(0.3, -1.0, 0.2).normalize(),
                },
                color: [0.2, 0.4, 1.0],
                intensity: 1.5,
            },
        ];
        for shaded in [true, false] {
            let rig = Rig::new(
                Phong::default(),
                &lights,
                shaded,
                Mat3::IDENTITY,
                Vec3::ZERO,
            );
            for _ in 0..200 {
                let pts: [Vec3; 8] = std::array::from_fn(|_| Vec3::new(rnd(), rnd(), rnd()));
                let gs: [Vec3; 8] = std::array::from_fn(|l| {
                    if l == 3 {
                        Vec3::ZERO
                    } else {
                        Vec3::new(rnd(), rnd(), rnd())
                    }
                });
                let to_eye = Vec3::new(rnd(), rnd(), rnd() + 2.0).normalize();
                let s = [F8::splat(0.7), F8::splat(0.3)];
                let ao = F8::splat(0.6);
                let alpha = F8::splat(0.5);
                let base = Vec3::new(0.9, 0.6, 0.3);
                let premult = base.to_array().map(|c| F8::splat(0.5 * c));
                let got = rig.shade8_premultiplied(
                    premult,
                    alpha,
                    &P8::from_points(&gs),
                    &P8::from_points(&pts),
                    to_eye,
                    &s,
                    ao,
                );
                for l in 0..8 {
                    let want = 0.5 * rig.shade(base, gs[l], pts[l], to_eye, &[0.7, 0.3], 0.6);
                    let got = Vec3::new(
                        got[0].as_array()[l],
                        got[1].as_array()[l],
                        got[2].as_array()[l],
                    );
                    assert!((got - want).abs().max_element() < 1e-5, "{got} vs {want}");
                }
            }
        }
    }
}
