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
use super::effects::{LIT, SHADE};
use super::integrate::{Integrator, Radiance};
use super::lighting::Lighting;
use super::march::Segment;
use super::shade::Phong;
use crate::recon::Sampler;
use crate::recon::simd::P8;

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
    /// The cap's normal, when the hit is on a clip plane through the surface's inside
    /// ([`cap`]); the surface is then lit with it instead of the gradient.
    pub normal: Option<Vec3>,
}

/// A cap ([`super::clip`]): where a clip plane starts `seg` (its normal in [`Segment::cap`])
/// and the field there is inside the surface (`f ≥ iso`), the ray hits the cut face at
/// `t_near`. One sample, counted.
#[inline]
pub fn cap<S: Sampler>(sampler: &S, seg: &Segment, iso: f32, stats: &mut Stats) -> Option<Hit> {
    let normal = seg.cap?;
    let point = seg.ray.at(seg.t_near);
    stats.samples += 1;
    (sampler.value(point) >= iso).then_some(Hit {
        t: seg.t_near,
        point,
        normal: Some(normal),
    })
}

/// The first crossing of `iso` along `seg` (see the module documentation), counting samples.
pub fn first_crossing<S: Sampler>(
    sampler: &S,
    seg: &Segment,
    iso: f32,
    stats: &mut Stats,
) -> Option<Hit> {
    if let Some(hit) = cap(sampler, seg, iso, stats) {
        return Some(hit);
    }
    let mut prev: Option<(f32, bool)> = None;
    for (t, p) in seg.samples() {
        stats.samples += 1;
        let v = sampler.value(p);
        if v.is_nan() {
            // no data: no crossing into, out of or across it
            prev = None;
            continue;
        }
        let below = v - iso < 0.0;
        if let Some((t_prev, below_prev)) = prev
            && below != below_prev
        {
            let t = bisect(sampler, seg, iso, (t_prev, below_prev), t, stats);
            return Some(Hit {
                t,
                point: seg.ray.at(t),
                normal: None,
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

/// [`bisect`] on 8-lane packets, with the same result wherever `value8` equals `value` (every
/// filter on `f32` storage; compact storage differs by the decode's rounding,
/// `recon/trilinear.rs`).
///
/// Each packet holds every midpoint that the next three halvings of `[a, b]` can visit: the
/// midpoint `m`, the midpoints of `[a, m]` and `[m, b]`, and the four of their halves, each
/// computed with the same expression `½(lo + hi)` as [`bisect`] would, so the walk down this
/// tree takes the same three decisions on the same values. [`BISECTION_STEPS`] = 12 halvings
/// are 4 packets instead of 12 scalar evaluations: the scalar refinement was 29–38 % of the
/// headsq-iso frame (tricubic; BENCHMARKS.md §8). `stats.samples` still counts one sample per
/// halving.
pub(crate) fn bisect8<S: Sampler>(
    sampler: &S,
    seg: &Segment,
    iso: f32,
    (mut a, below_a): (f32, bool),
    mut b: f32,
    stats: &mut Stats,
) -> f32 {
    const LEVELS: u32 = 3;
    const _: () = assert!(BISECTION_STEPS.is_multiple_of(LEVELS));
    for _ in 0..BISECTION_STEPS / LEVELS {
        // The tree in heap order: node 1 is [a, b]'s midpoint, node n's halves are 2n and 2n + 1.
        let mut lo = [0.0f32; 8];
        let mut hi = [0.0f32; 8];
        let mut t = [0.0f32; 8];
        (lo[1], hi[1]) = (a, b);
        for n in 1..8 {
            t[n] = 0.5 * (lo[n] + hi[n]);
            if n < 4 {
                (lo[2 * n], hi[2 * n]) = (lo[n], t[n]);
                (lo[2 * n + 1], hi[2 * n + 1]) = (t[n], hi[n]);
            }
        }
        t[0] = t[1]; // an unused lane
        let points: [Vec3; 8] = std::array::from_fn(|n| seg.ray.at(t[n]));
        let v = sampler.value8(&P8::from_points(&points)).to_array();
        let mut n = 1;
        for _ in 0..LEVELS {
            stats.samples += 1;
            if (v[n] - iso < 0.0) == below_a {
                a = t[n];
                n = 2 * n + 1;
            } else {
                b = t[n];
                n *= 2;
            }
        }
    }
    0.5 * (a + b)
}

/// Isosurface rendering (see the module documentation); the `SHADE` kernel bit of `FX` selects
/// Phong lighting.
pub struct Iso<'a, const FX: u32> {
    pub iso: f32,
    pub color: Vec3,
    /// Used only with the `SHADE` kernel bit.
    pub phong: Phong,
    /// Required with the `LIT` kernel bit.
    pub lighting: Option<&'a Lighting<'a>>,
}

impl<const FX: u32> Integrator for Iso<'_, FX> {
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        match first_crossing(sampler, seg, self.iso, stats) {
            Some(hit) => shade_hit::<FX, S>(
                sampler,
                &hit,
                seg,
                (self.color, &self.phong, self.lighting),
                stats,
            ),
            None => Radiance::EMPTY,
        }
    }
}

/// The colour of an isosurface hit: lit `color` with one gradient evaluation (or the cap's
/// normal) when the `SHADE` kernel bit is set — by the headlight, or with the `LIT` bit by the
/// frame's lighting stages — flat `color` otherwise; opaque. Counts the hit (and the gradient).
#[inline]
pub(crate) fn shade_hit<const FX: u32, S: Sampler>(
    sampler: &S,
    hit: &Hit,
    seg: &Segment,
    (color, phong, lighting): (Vec3, &Phong, Option<&Lighting>),
    stats: &mut Stats,
) -> Radiance {
    stats.iso_hits += 1;
    if hit.normal.is_some() {
        stats.capped_rays += 1;
    }
    let g = if FX & SHADE != 0 {
        match hit.normal {
            Some(n) => n,
            None => {
                stats.gradient_evals += 1;
                sampler.gradient(hit.point)
            }
        }
    } else {
        Vec3::ZERO
    };
    let rgb = if FX & LIT != 0 {
        let lit = lighting.expect("LIT needs the lighting stages");
        lit.shade(sampler, color, g, hit.point, seg.to_eye(), stats)
    } else if FX & SHADE != 0 {
        phong.headlight(color, g, seg.to_eye())
    } else {
        color
    };
    Radiance::straight(rgb, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accuracy::SplitMix64;
    use crate::lattice::Lattice;
    use crate::recon::FilterGradient;
    use crate::recon::{cubic::Tricubic, dc_spline::BccDcSpline};
    use crate::render::ray::Ray;
    use crate::volume::Layout;
    use crate::volume::synth::{Signal, sample_cube};

    /// [`bisect8`] takes the same decisions as [`bisect`] wherever `value8` equals `value`
    /// (`f32` storage): the same hit, bit for bit, on random brackets of random rays through
    /// Marschner–Lobb, and the same sample count.
    fn same_as_scalar<S: Sampler>(s: &S) {
        let mut r = SplitMix64(11);
        let mut rnd = |a: f32, b: f32| a + (b - a) * r.next_f64() as f32;
        let mut crossings = 0;
        for _ in 0..3000 {
            let origin = Vec3::new(rnd(-0.8, 0.8), rnd(-0.8, 0.8), rnd(-0.8, 0.8));
            let dir =
                Vec3::new(rnd(-1.0, 1.0), rnd(-1.0, 1.0), rnd(-1.0, 1.0)).normalize_or(Vec3::X);
            let seg = Segment {
                ray: Ray { origin, dir },
                t_near: 0.0,
                t_far: 0.6,
                step: 0.05,
                offset: 0.0,
                cap: None,
            };
            let iso = 0.5;
            let (a, b) = (rnd(0.0, 0.3), rnd(0.3, 0.6));
            let below = |t: f32| s.value(seg.ray.at(t)) - iso < 0.0;
            if below(a) == below(b) {
                continue;
            }
            crossings += 1;
            let (mut s1, mut s8) = (Stats::default(), Stats::default());
            let t1 = bisect(s, &seg, iso, (a, below(a)), b, &mut s1);
            let t8 = bisect8(s, &seg, iso, (a, below(a)), b, &mut s8);
            assert_eq!(t1.to_bits(), t8.to_bits(), "bracket [{a}, {b}] on {seg:?}");
            assert_eq!(s1.samples, s8.samples);
        }
        assert!(crossings > 200, "only {crossings} brackets held a crossing");
    }

    #[test]
    fn packet_bisection_equals_scalar_bisection() {
        let cc = sample_cube(Signal::ML, Lattice::Cc, 40_000, Layout::Separate).unwrap();
        same_as_scalar(&FilterGradient(Tricubic::new(&cc)));
        let bcc = sample_cube(Signal::ML, Lattice::Bcc, 40_000, Layout::Interleaved).unwrap();
        same_as_scalar(&FilterGradient(BccDcSpline::new(&bcc)));
    }
}
