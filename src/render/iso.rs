//! The isosurface integrator: first crossing of `f = iso` along the ray.
//!
//! With `d_i = f(t_i) − iso` at the march samples, the first crossing is the first `i ≥ 1` with
//! `sign(d_{i−1}) ≠ sign(d_i)` (either direction; `d = 0` counts as positive). The root in
//! `[t_{i−1}, t_i]` is refined by bisection: each of [`BISECTION_STEPS`] iterations samples the
//! midpoint and keeps the half whose ends still differ in sign, shrinking the bracket to
//! `Δs / 2^12`; the hit is the final bracket's midpoint, within `Δs / 2^13` of a root of the
//! reconstructed field. A surface that the ray is already inside at its first sample (cut open by
//! the domain box) has no crossing there and is not drawn.
//!
//! At the hit the gradient is evaluated once (when shading) and the surface is lit with the
//! [`Phong`] headlight with base colour `iso_color`; unshaded, it is flat `iso_color`. Alpha is 1.

use glam::Vec3;

use super::Stats;
use super::effects::SHADE;
use super::integrate::{Integrator, Radiance};
use super::march::Segment;
use super::shade::Phong;
use crate::recon::Sampler;

/// Bisection iterations refining a crossing (each one sample).
pub const BISECTION_STEPS: u32 = 12;

/// A ray's first isosurface hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter (world distance from the ray's origin, which for a far camera lies in
    /// front of the eye: [`super::camera`], "Far cameras").
    pub t: f32,
    /// World position `r(t)`.
    pub point: Vec3,
}

/// The first crossing of `iso` along `seg` (see the module documentation), counting samples.
pub fn first_crossing<S: Sampler>(
    sampler: &S,
    seg: &Segment,
    iso: f32,
    stats: &mut Stats,
) -> Option<Hit> {
    let mut prev: Option<(f32, bool)> = None;
    for (t, p) in seg.samples() {
        stats.samples += 1;
        let below = sampler.value(p) - iso < 0.0;
        if let Some((t_prev, below_prev)) = prev
            && below != below_prev
        {
            let t = bisect(sampler, seg, iso, (t_prev, below_prev), t, stats);
            return Some(Hit {
                t,
                point: seg.ray.at(t),
            });
        }
        prev = Some((t, below));
    }
    None
}

/// Bisection on `[a, b]` where `f(r(a)) − iso` has sign `below_a` and `f(r(b)) − iso` the other.
pub(crate) fn bisect<S: Sampler>(
    sampler: &S,
    seg: &Segment,
    iso: f32,
    (mut a, below_a): (f32, bool),
    mut b: f32,
    stats: &mut Stats,
) -> f32 {
    for _ in 0..BISECTION_STEPS {
        let m = 0.5 * (a + b);
        stats.samples += 1;
        if (sampler.value(seg.ray.at(m)) - iso < 0.0) == below_a {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Isosurface rendering (see the module documentation); the `SHADE` kernel bit of `FX` selects
/// Phong lighting.
pub struct Iso<const FX: u32> {
    pub iso: f32,
    pub color: Vec3,
    /// Used only with the `SHADE` kernel bit.
    pub phong: Phong,
}

impl<const FX: u32> Integrator for Iso<FX> {
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        match first_crossing(sampler, seg, self.iso, stats) {
            Some(hit) => shade_hit::<FX, S>(sampler, &hit, seg, self.color, &self.phong, stats),
            None => Radiance::EMPTY,
        }
    }
}

/// The colour of an isosurface hit: Phong-lit `color` with one gradient evaluation when
/// the `SHADE` kernel bit set, flat `color` otherwise; opaque. Counts the hit (and the gradient).
#[inline]
pub(crate) fn shade_hit<const FX: u32, S: Sampler>(
    sampler: &S,
    hit: &Hit,
    seg: &Segment,
    color: Vec3,
    phong: &Phong,
    stats: &mut Stats,
) -> Radiance {
    stats.iso_hits += 1;
    let rgb = if FX & SHADE != 0 {
        stats.gradient_evals += 1;
        phong.headlight(color, sampler.gradient(hit.point), seg.to_eye())
    } else {
        color
    };
    Radiance::straight(rgb, 1.0)
}
