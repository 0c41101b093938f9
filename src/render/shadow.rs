//! Shadows and ambient occlusion: transmittance through the volume's own opacity.
//!
//! Both are products of `(1 − a'_j)` over samples along a ray that starts at the shaded point:
//!
//! * **shadow** toward light `i`: `S_i(x) = Π_j (1 − a'(f(x + t_j·L_i)))`, `t_j = b + (j + ½)·Δs`
//!   while `t_j` stays inside the domain, the clip region and (point light) short of the light;
//!   `Δs` is the frame's step, `a'` the opacity corrected for it, and `b` a bias (one step in
//!   DVR: the sample's own interval is not in front of it; two on an isosurface, so that the
//!   surface does not shadow itself). The march stops once
//!   `S < ` [`SHADOW_CUTOFF`] (an error below it). This is Beer–Lambert's law: through a
//!   uniform medium of opacity `α` per unit `u`, `S = (1 − α)^(d/u) = e^{−σd}`.
//! * **ambient occlusion** (local, Hernell et al., "Local Ambient Occlusion in Direct Volume
//!   Rendering", IEEE TVCG 2010): the mean transmittance over `K` directions `ω_k` within a
//!   radius `R`, `A(x) = (1/K) Σ_k Π_{j<8} (1 − a'(f(x + (j + ½)(R/8)·ω_k)))`, `a'` corrected for
//!   the step `R/8`. The directions come in antipodal pairs ([`directions`]), so a point on the
//!   face of an opaque half-space sees exactly half of them blocked: `A = ½`, the model's
//!   half-space value. (Over the whole sphere, not a hemisphere: a volume sample has no normal.)
//!
//! What absorbs ([`Medium`]) is the transfer function's opacity in DVR, and in iso mode the solid
//! `f ≥ iso` (opacity 1 inside, 0 outside: hard shadows from the surface itself).
//!
//! Two methods, chosen per scene: **rays** marches these rays at every shaded sample (the exact
//! reference), **volume** evaluates them once at the nodes of a [`LightGrid`] — rebuilt when the
//! light, the transfer function, the step or the clip region changes — and interpolates
//! trilinearly per sample. BENCHMARKS.md §10 gives what each costs and the volume's error
//! against the rays.

use glam::Vec3;
use rayon::prelude::*;

use super::clip::Clip;
use super::integrate::OpacityCorrection;
use super::march::Segment;
use super::ray::{Ray, clip_box};
use super::transfer::TransferFunction;
use crate::recon::Sampler;
use crate::recon::simd::{F8, LANES, P8};

/// A shadow ray stops once its transmittance falls below this.
pub const SHADOW_CUTOFF: f32 = 1.0 / 1024.0;

/// What absorbs light on shadow and occlusion rays.
#[derive(Clone, Copy, Debug)]
pub enum Medium<'a> {
    /// The transfer function's opacity (per [`super::RenderSettings::opacity_unit`]).
    Transfer(&'a TransferFunction),
    /// The isosurface's inside: opacity 1 where `f ≥ iso`.
    Solid { iso: f32 },
}

/// The medium with the domain and clip region its rays stay in.
#[derive(Clone, Copy, Debug)]
pub struct Absorber<'a> {
    pub medium: Medium<'a>,
    pub min: Vec3,
    pub max: Vec3,
    pub clip: &'a Clip,
}

impl Absorber<'_> {
    /// Corrected opacities of values `v` (no data: 0).
    #[inline(always)]
    fn alpha8(&self, v: F8, corr: &OpacityCorrection) -> F8 {
        let data = v.simd_eq(v);
        let a = match self.medium {
            Medium::Transfer(tf) => corr.apply8(tf.alpha8(data.select(v, F8::ZERO))),
            Medium::Solid { iso } => v.simd_ge(F8::splat(iso)).select(F8::ONE, F8::ZERO),
        };
        data.select(a, F8::ZERO)
    }

    /// The part of the ray from `from` along `dir` that is inside the domain and the clip
    /// region and within `reach`, starting at `bias`; `None` when empty.
    #[inline]
    fn segment(&self, from: Vec3, dir: Vec3, bias: f32, reach: f32, step: f32) -> Option<Segment> {
        let ray = Ray { origin: from, dir };
        let (t0, t1) = clip_box(&ray, self.min, self.max)?;
        let (t0, t1, _) = self.clip.apply(&ray, t0, t1)?;
        Some(Segment {
            ray,
            t_near: t0.max(bias),
            t_far: t1.min(reach),
            step,
            offset: 0.5,
            cap: None,
        })
    }

    /// `Π (1 − a')` over the samples of `seg`, 8 at a time, stopping below `cutoff`; adds the
    /// samples taken to `samples`.
    #[inline]
    fn march<S: Sampler>(
        &self,
        s: &S,
        seg: &Segment,
        corr: &OpacityCorrection,
        cutoff: f32,
        samples: &mut u64,
    ) -> f32 {
        let n = seg.count();
        let mut t = 1.0f32;
        let mut i0 = 0;
        while i0 < n {
            let lanes = (n - i0).min(LANES as u32) as usize;
            let (_, p) = seg.packet(i0);
            i0 += LANES as u32;
            *samples += lanes as u64;
            let a = self.alpha8(s.value8(&p), corr).to_array();
            t *= a[..lanes].iter().map(|a| 1.0 - a).product::<f32>();
            if t < cutoff {
                break;
            }
        }
        t
    }
}

/// How shadow rays are marched.
#[derive(Clone, Copy, Debug)]
pub struct ShadowRays {
    /// World step.
    pub step: f32,
    /// The opacity correction for that step.
    pub corr: OpacityCorrection,
    /// World distance skipped at the start.
    pub bias: f32,
}

impl ShadowRays {
    /// `S(x)` toward a light in direction `to_light` at distance `reach` (module documentation).
    #[inline]
    pub fn transmittance<S: Sampler>(
        &self,
        s: &S,
        a: &Absorber,
        x: Vec3,
        to_light: Vec3,
        reach: f32,
        samples: &mut u64,
    ) -> f32 {
        match a.segment(x, to_light, self.bias, reach, self.step) {
            Some(seg) => a.march(s, &seg, &self.corr, SHADOW_CUTOFF, samples),
            None => 1.0,
        }
    }
}

/// `2·pairs` directions in antipodal pairs: a Fibonacci spiral over the upper hemisphere
/// (`z_k = (k + ½)/pairs`, azimuth `k·π(3 − √5)`) and the negation of each.
pub fn directions(pairs: usize) -> Vec<Vec3> {
    let golden = std::f32::consts::PI * (3.0 - 5f32.sqrt());
    let half: Vec<Vec3> = (0..pairs)
        .map(|k| {
            let z = (k as f32 + 0.5) / pairs as f32;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * k as f32;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect();
    half.iter()
        .copied()
        .chain(half.iter().map(|d| -*d))
        .collect()
}

/// Local ambient occlusion: radius, directions, and the opacity correction for the step `R/8`.
#[derive(Clone, Debug)]
pub struct Occlusion {
    pub radius: f32,
    pub directions: Vec<Vec3>,
    pub corr: OpacityCorrection,
}

impl Occlusion {
    /// Occlusion within `radius` over `directions` (an even number, in antipodal pairs), for the
    /// opacity unit `unit`.
    pub fn new(radius: f32, directions: usize, unit: f32) -> Occlusion {
        Occlusion {
            radius,
            directions: self::directions(directions / 2),
            corr: OpacityCorrection::new(radius / LANES as f32, unit),
        }
    }

    /// `A(x)` (module documentation): one 8-sample packet per direction.
    #[inline]
    pub fn visibility<S: Sampler>(&self, s: &S, a: &Absorber, x: Vec3, samples: &mut u64) -> f32 {
        let step = self.radius / LANES as f32;
        let mut sum = 0.0;
        for &d in &self.directions {
            sum += match a.segment(x, d, 0.0, self.radius, step) {
                Some(seg) => a.march(s, &seg, &self.corr, 0.0, samples),
                None => 1.0,
            };
        }
        sum / self.directions.len() as f32
    }
}

/// A scalar field on a regular grid of nodes over a box, interpolated trilinearly: a light
/// transmittance or an ambient-visibility volume.
#[derive(Clone, Debug, PartialEq)]
pub struct LightGrid {
    /// The first node.
    pub min: Vec3,
    /// Node spacing.
    pub h: f32,
    /// Nodes per axis (at least 2 each).
    pub dims: [usize; 3],
    /// Node values, x fastest.
    pub data: Vec<f32>,
}

impl LightGrid {
    /// Nodes over `[min, max]` with spacing `(longest side)/(resolution − 1)`, each set to `f`
    /// of its position (in parallel); `f` adds the samples it takes to its counter. Returns the
    /// grid and the samples taken.
    pub fn build(
        min: Vec3,
        max: Vec3,
        resolution: usize,
        f: impl Fn(Vec3, &mut u64) -> f32 + Sync,
    ) -> (LightGrid, u64) {
        let ext = max - min;
        let h = ext.max_element().max(f32::MIN_POSITIVE) / (resolution.max(2) - 1) as f32;
        let dims = [0, 1, 2].map(|k| ((ext[k] / h).ceil() as usize + 1).max(2));
        let mut data = vec![0.0f32; dims[0] * dims[1] * dims[2]];
        let samples: u64 = data
            .par_chunks_mut(dims[0])
            .enumerate()
            .map(|(row, out)| {
                let (j, k) = (row % dims[1], row / dims[1]);
                let mut n = 0;
                for (i, o) in out.iter_mut().enumerate() {
                    let p = min + h * Vec3::new(i as f32, j as f32, k as f32);
                    *o = f(p.min(max), &mut n);
                }
                n
            })
            .sum();
        (LightGrid { min, h, dims, data }, samples)
    }

    /// The trilinear interpolation at `p` (clamped to the grid).
    #[inline]
    pub fn at(&self, p: Vec3) -> f32 {
        let u = (p - self.min) / self.h;
        let mut i = [0usize; 3];
        let mut w = [0.0f32; 3];
        for k in 0..3 {
            let n = self.dims[k];
            let x = u[k].clamp(0.0, (n - 1) as f32);
            let c = (x.floor() as usize).min(n - 2);
            i[k] = c;
            w[k] = x - c as f32;
        }
        let [nx, ny, _] = self.dims;
        let idx = |a: usize, b: usize, c: usize| self.data[(c * ny + b) * nx + a];
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let [x, y, z] = i;
        let c00 = lerp(idx(x, y, z), idx(x + 1, y, z), w[0]);
        let c10 = lerp(idx(x, y + 1, z), idx(x + 1, y + 1, z), w[0]);
        let c01 = lerp(idx(x, y, z + 1), idx(x + 1, y, z + 1), w[0]);
        let c11 = lerp(idx(x, y + 1, z + 1), idx(x + 1, y + 1, z + 1), w[0]);
        lerp(lerp(c00, c10, w[1]), lerp(c01, c11, w[1]), w[2])
    }

    /// [`LightGrid::at`] on 8 lanes (lane by lane: the same value bit for bit).
    #[inline]
    pub fn at8(&self, p: &P8) -> F8 {
        crate::recon::simd::lanewise(p, |q| self.at(q))
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        4 * self.data.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `1` below the plane `x = 0` (the opaque half-space), `0` above; or a slab.
    struct Field(fn(Vec3) -> f32);
    impl Sampler for Field {
        fn value(&self, p: Vec3) -> f32 {
            (self.0)(p)
        }
        fn gradient(&self, _: Vec3) -> Vec3 {
            Vec3::ZERO
        }
    }

    fn absorber<'a>(medium: Medium<'a>, clip: &'a Clip) -> Absorber<'a> {
        Absorber {
            medium,
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
            clip,
        }
    }

    #[test]
    fn a_uniform_slab_gives_beer_lambert_transmittance() {
        // value 0.5 in the slab 0 ≤ z ≤ 0.4, 0 elsewhere; opacity 0.1 per unit 0.05 at 0.5
        let f = Field(|p| if (0.0..=0.4).contains(&p.z) { 0.5 } else { 0.0 });
        let tf = TransferFunction::new(vec![
            super::super::ControlPoint {
                value: 0.0,
                rgba: [1.0, 1.0, 1.0, 0.0],
            },
            super::super::ControlPoint {
                value: 0.5,
                rgba: [1.0, 1.0, 1.0, 0.1],
            },
            super::super::ControlPoint {
                value: 1.0,
                rgba: [1.0, 1.0, 1.0, 0.1],
            },
        ])
        .unwrap();
        let clip = Clip::default();
        let a = absorber(Medium::Transfer(&tf), &clip);
        let unit = 0.05;
        let step = 0.004;
        let rays = ShadowRays {
            step,
            corr: OpacityCorrection::new(step, unit),
            bias: 0.0,
        };
        // σ = −ln(1 − α)/u, straight up through 0.4 of slab, and at 30° off vertical
        for dir in [Vec3::Z, Vec3::new(0.5, 0.0, 0.75f32.sqrt())] {
            let mut n = 0;
            let s = rays.transmittance(
                &f,
                &a,
                Vec3::new(0.0, 0.0, -0.5),
                dir,
                f32::INFINITY,
                &mut n,
            );
            let d = 0.4 / dir.z;
            let exact = (1.0f32 - 0.1).powf(d / unit);
            assert!((s - exact).abs() <= 0.01 * exact, "{dir}: {s} vs {exact}");
            assert!(n > 0);
        }
    }

    #[test]
    fn a_point_on_an_opaque_half_space_sees_half_the_sky() {
        let f = Field(|p| if p.x < 0.0 { 1.0 } else { 0.0 });
        let clip = Clip::default();
        for medium in [Medium::Solid { iso: 0.5 }] {
            let a = absorber(medium, &clip);
            for k in [8, 16, 32] {
                let occ = Occlusion::new(0.2, k, 0.01);
                let mut n = 0;
                let v = occ.visibility(&f, &a, Vec3::new(0.0, 0.1, -0.2), &mut n);
                assert!((v - 0.5).abs() < 1e-6, "{k} directions: {v}");
                assert_eq!(n, 8 * k as u64);
                // far from the wall, nothing occludes
                let v = occ.visibility(&f, &a, Vec3::new(0.5, 0.1, -0.2), &mut n);
                assert_eq!(v, 1.0);
            }
        }
    }

    #[test]
    fn the_grid_interpolates_linear_fields_exactly() {
        let (g, n) = LightGrid::build(Vec3::splat(-1.0), Vec3::new(1.0, 0.5, 1.0), 9, |p, n| {
            *n += 1;
            0.25 + 0.1 * p.x - 0.2 * p.y + 0.05 * p.z
        });
        assert_eq!(n as usize, g.data.len());
        for p in [Vec3::new(0.13, -0.27, 0.61), Vec3::new(-0.9, 0.44, 0.99)] {
            let want = 0.25 + 0.1 * p.x - 0.2 * p.y + 0.05 * p.z;
            assert!((g.at(p) - want).abs() < 1e-5);
            assert_eq!(g.at8(&P8::splat(p)).as_array()[3], g.at(p));
        }
    }
}
