//! The lighting stage of a frame: scene lights, shadows, ambient occlusion and gradient-aware
//! opacity, evaluated per packet of 8 samples from constants of the frame.
//!
//! These effects share one kernel bit, `LIT` ([`super::effects`]): an integrator compiled with
//! it calls [`Lighting`] for every packet that has an opaque sample, and `Lighting` runs only
//! the stages the scene asked for. Which stages run is decided by fields fixed for the frame
//! (`Option`s and the number of lights), so each test is one branch per packet, always
//! predicted, never one per sample; and adding an effect adds a stage here, not a kernel per
//! combination of flags. A scene that asks for none of them runs the kernels without `LIT`, in
//! which none of this code exists.
//!
//! The work is counted per frame ([`super::Stats`]): `light_evals` (lanes × lights lit),
//! `shadow_lookups` and `shadow_samples` (transmittance evaluations, and the samples their rays
//! took: zero with a light volume), `ao_lookups` and `ao_samples`, `tf2d_lookups`.

use glam::Vec3;

use super::Stats;
use super::light::{LightKind, Rig};
use super::shadow::{Absorber, LightGrid, Occlusion, ShadowRays};
use super::tf2d::Tf2d;
use crate::recon::Sampler;
use crate::recon::simd::{F8, LANES, P8};

/// Where a transmittance comes from.
#[derive(Clone, Copy, Debug)]
pub enum Source<'a> {
    /// Interpolated from a volume built before the frame.
    Grid(&'a LightGrid),
    /// Marched at each sample (the exact reference).
    Rays,
}

/// A frame's lighting stages (module documentation).
#[derive(Clone, Debug)]
pub struct Lighting<'a> {
    pub rig: Rig,
    /// What shadow and occlusion rays march through.
    pub absorber: Absorber<'a>,
    /// Shadows: how their rays march, and one source per light of the rig.
    pub shadows: Option<(ShadowRays, Vec<Source<'a>>)>,
    /// Ambient occlusion.
    pub ao: Option<(Occlusion, Source<'a>)>,
    /// Gradient-aware opacity (DVR).
    pub tf2d: Option<&'a Tf2d>,
    /// The CC-equivalent spacing, the unit of the 2D function's gradient magnitude.
    pub h_cc: f32,
    /// A light-transmittance volume is read this many of its node spacings toward the light
    /// (1 in DVR, 1.5 on an isosurface): nodes inside the opaque matter a lit sample sits on
    /// have transmittance near 0, and interpolating them in would shadow the surface itself.
    /// The price is that a shadow's edge moves by up to that distance.
    pub shadow_offset: f32,
    /// The occlusion volume is read this many node spacings toward the eye (1.5 on an
    /// isosurface, whose inside is fully occluded; 0 in DVR).
    pub ao_offset: f32,
}

impl Lighting<'_> {
    /// The transmittance of light `i` at `p` (1 without shadows).
    #[inline]
    fn shadow1<S: Sampler>(&self, s: &S, i: usize, p: Vec3, to_eye: Vec3, st: &mut Stats) -> f32 {
        let Some((rays, sources)) = &self.shadows else {
            return 1.0;
        };
        let light = &self.rig.lights[i];
        if light.kind == LightKind::Headlight {
            return 1.0;
        }
        st.shadow_lookups += 1;
        match sources[i] {
            Source::Grid(g) => {
                let (l, _) = light.toward(p, to_eye);
                g.at(p + l * (self.shadow_offset * g.h))
            }
            Source::Rays => {
                let (l, reach) = light.toward(p, to_eye);
                rays.transmittance(s, &self.absorber, p, l, reach, &mut st.shadow_samples)
            }
        }
    }

    /// The ambient visibility at `p` (1 without occlusion).
    #[inline]
    fn ao1<S: Sampler>(&self, s: &S, p: Vec3, to_eye: Vec3, st: &mut Stats) -> f32 {
        let Some((occ, source)) = &self.ao else {
            return 1.0;
        };
        st.ao_lookups += 1;
        match source {
            Source::Grid(g) => g.at(p + to_eye * (self.ao_offset * g.h)),
            Source::Rays => occ.visibility(s, &self.absorber, p, &mut st.ao_samples),
        }
    }

    /// The lit colour of `base` at `p` with gradient `g` (scalar: an isosurface hit, the
    /// reference integrators).
    pub fn shade<S: Sampler>(
        &self,
        s: &S,
        base: Vec3,
        g: Vec3,
        p: Vec3,
        to_eye: Vec3,
        st: &mut Stats,
    ) -> Vec3 {
        if self.plain() {
            return if self.rig.shaded {
                self.rig.phong.headlight(base, g, to_eye)
            } else {
                base
            };
        }
        let n = self.rig.lights.len();
        let mut shadow = [1.0f32; super::light::MAX_LIGHTS];
        for (i, sh) in shadow.iter_mut().enumerate().take(n) {
            *sh = self.shadow1(s, i, p, to_eye, st);
        }
        let ao = self.ao1(s, p, to_eye, st);
        st.light_evals += n as u64;
        self.rig.shade(base, g, p, to_eye, &shadow[..n], ao)
    }

    /// A source on the `lanes` live lanes of `p` whose `alpha` is positive: a grid everywhere
    /// at once, rays lane by lane (a transparent lane needs none).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn lanes8(
        &self,
        source: Source,
        p: &P8,
        offset: impl Fn(f32) -> P8,
        alpha: F8,
        lanes: usize,
        lookups: &mut u64,
        mut ray: impl FnMut(Vec3) -> f32,
    ) -> F8 {
        match source {
            Source::Grid(g) => {
                *lookups += lanes as u64;
                let d = offset(g.h);
                g.at8(&P8 {
                    x: p.x + d.x,
                    y: p.y + d.y,
                    z: p.z + d.z,
                })
            }
            Source::Rays => {
                let a = alpha.to_array();
                let mut out = [1.0f32; LANES];
                for l in 0..lanes {
                    if a[l] > 0.0 {
                        *lookups += 1;
                        out[l] = ray(p.lane(l));
                    }
                }
                F8::new(out)
            }
        }
    }

    /// The lit premultiplied colour of a packet ([`Rig::shade8_premultiplied`]), with the
    /// shadow and occlusion stages the frame runs; `g` is the gradient when the rig shades.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn shade8<S: Sampler>(
        &self,
        s: &S,
        premult: [F8; 3],
        alpha: F8,
        g: &P8,
        p: &P8,
        to_eye: Vec3,
        lanes: usize,
        st: &mut Stats,
    ) -> [F8; 3] {
        if self.plain() {
            return if self.rig.shaded {
                self.rig
                    .phong
                    .headlight8_premultiplied(premult, alpha, g, to_eye)
            } else {
                premult
            };
        }
        let n = self.rig.lights.len();
        let mut shadow = [F8::ONE; super::light::MAX_LIGHTS];
        if let Some((rays, sources)) = &self.shadows {
            for (i, light) in self.rig.lights.iter().enumerate() {
                if light.kind == LightKind::Headlight {
                    continue;
                }
                let Stats {
                    shadow_lookups,
                    shadow_samples,
                    ..
                } = st;
                let along = |h: f32| {
                    let l = light.toward8(p, to_eye);
                    let k = F8::splat(self.shadow_offset * h);
                    P8 {
                        x: l.x * k,
                        y: l.y * k,
                        z: l.z * k,
                    }
                };
                shadow[i] = self.lanes8(sources[i], p, along, alpha, lanes, shadow_lookups, |q| {
                    let (l, reach) = light.toward(q, to_eye);
                    rays.transmittance(s, &self.absorber, q, l, reach, shadow_samples)
                });
            }
        }
        let ao = match &self.ao {
            None => F8::ONE,
            Some((occ, source)) => {
                let Stats {
                    ao_lookups,
                    ao_samples,
                    ..
                } = st;
                let toward_eye = |h: f32| P8::splat(to_eye * (self.ao_offset * h));
                self.lanes8(*source, p, toward_eye, alpha, lanes, ao_lookups, |q| {
                    occ.visibility(s, &self.absorber, q, ao_samples)
                })
            }
        };
        st.light_evals += (n * lanes) as u64;
        self.rig
            .shade8_premultiplied(premult, alpha, g, p, to_eye, &shadow[..n], ao)
    }

    /// Gradient-aware classification of a packet: the 1D opacity `a` and colour `rgb` times the
    /// 2D function at `(v, |g|·h_cc)` ([`super::tf2d`]); unchanged without one.
    #[inline]
    pub fn classify8(
        &self,
        v: F8,
        g: &P8,
        a: F8,
        rgb: [F8; 3],
        lanes: usize,
        st: &mut Stats,
    ) -> (F8, [F8; 3]) {
        let Some(t) = self.tf2d else {
            return (a, rgb);
        };
        st.tf2d_lookups += lanes as u64;
        let m = (g.x * g.x + g.y * g.y + g.z * g.z).sqrt() * F8::splat(self.h_cc);
        let m = m.is_finite().select(m, F8::ZERO);
        let [r, gg, b, w] = t.eval8(v, m);
        (a * w, [rgb[0] * r, rgb[1] * gg, rgb[2] * b])
    }

    /// [`Lighting::classify8`] of one sample.
    pub fn classify(&self, v: f32, g: Vec3, rgba: glam::Vec4, st: &mut Stats) -> glam::Vec4 {
        let Some(t) = self.tf2d else {
            return rgba;
        };
        st.tf2d_lookups += 1;
        let m = g.length() * self.h_cc;
        let m = if m.is_finite() { m } else { 0.0 };
        rgba * glam::Vec4::from(t.eval(v, m))
    }

    /// One light-transmittance volume per light of the rig, `resolution` nodes along the
    /// longest side of the domain, each node's value a shadow ray ([`ShadowRays`]); and the
    /// samples their rays took. Empty without shadows.
    pub fn shadow_volumes<S: Sampler>(&self, s: &S, resolution: usize) -> (Vec<LightGrid>, u64) {
        let Some((rays, _)) = &self.shadows else {
            return (Vec::new(), 0);
        };
        let mut total = 0;
        let grids = self
            .rig
            .lights
            .iter()
            .map(|light| {
                let (g, n) =
                    LightGrid::build(self.absorber.min, self.absorber.max, resolution, |p, n| {
                        if light.kind == LightKind::Headlight {
                            return 1.0;
                        }
                        let (l, reach) = light.toward(p, Vec3::Z);
                        rays.transmittance(s, &self.absorber, p, l, reach, n)
                    });
                total += n;
                g
            })
            .collect();
        (grids, total)
    }

    /// The ambient-visibility volume ([`Occlusion::visibility`] at each node), and the samples
    /// it took; `None` without occlusion.
    pub fn occlusion_volume<S: Sampler>(
        &self,
        s: &S,
        resolution: usize,
    ) -> Option<(LightGrid, u64)> {
        let (occ, _) = self.ao.as_ref()?;
        Some(LightGrid::build(
            self.absorber.min,
            self.absorber.max,
            resolution,
            |p, n| occ.visibility(s, &self.absorber, p, n),
        ))
    }

    /// Whether the lighting is the plain headlight (no scene light, shadow or occlusion: only a
    /// 2D transfer function brought the frame here), which [`Phong::headlight`] computes with
    /// no per-light work.
    ///
    /// [`Phong::headlight`]: super::shade::Phong::headlight
    #[inline]
    pub fn plain(&self) -> bool {
        self.shadows.is_none()
            && self.ao.is_none()
            && self.rig.lights.len() == 1
            && self.rig.lights[0] == super::light::Light::HEADLIGHT
    }

    /// Whether the frame needs the gradient of every opaque sample: for shading, or for the 2D
    /// function.
    pub fn needs_gradient(&self) -> bool {
        self.rig.shaded || self.tf2d.is_some()
    }
}
