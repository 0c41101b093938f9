//! Ray marching: where along a clipped ray the field is sampled, and the per-pixel jitter.
//!
//! A ray clipped to the domain covers `[t_near, t_far]`. With the world step
//! `Δs = step · h_cc` and a per-ray offset `j ∈ [0, 1)`, the samples are
//!
//! ```text
//! t_i = t_near + (i + j)·Δs,   i = 0, 1, …   while t_i ≤ t_far
//! ```
//!
//! Sample `i` stands for the interval `[t_near + iΔs, t_near + (i + 1)Δs)`; with `j = ½`
//! (jitter off) it sits at the interval's midpoint (the midpoint rule), and the jittered offsets,
//! uniform on `[0, 1)`, average to the same. `t_i` is computed from `i`, never accumulated, so
//! there is no drift along long rays.
//!
//! The jitter is a pure function of `(pixel x, pixel y, frame)` — the `pcg3d` hash of Jarzynski &
//! Olano, "Hash Functions for GPU Rendering" (JCGT 2020) — so every run, thread count and the WGSL
//! twin produce the same offsets.

use std::cmp::Ordering;

use glam::Vec3;

use super::composite::LANE_INDEX;
use super::ray::Ray;
use crate::recon::simd::{F8, P8};

/// The most samples [`Segment::count`] gives one segment (2²⁴: beyond it `f32` sample indices
/// are no longer exact, and no ray of a frame takes more than 65 537).
pub const MAX_COUNT: u32 = 1 << 24;

/// The jitter offset used when jitter is off: sample at interval midpoints.
pub const UNJITTERED_OFFSET: f32 = 0.5;

/// `pcg3d`: a 3D → 3D integer hash with full avalanche (Jarzynski & Olano 2020):
///
/// ```text
/// v = v·1664525 + 1013904223
/// v.x += v.y·v.z;  v.y += v.z·v.x;  v.z += v.x·v.y
/// v ^= v >> 16
/// v.x += v.y·v.z;  v.y += v.z·v.x;  v.z += v.x·v.y
/// ```
///
/// (all arithmetic wrapping mod 2³²).
#[inline]
pub fn pcg3d(x: u32, y: u32, z: u32) -> [u32; 3] {
    let lcg = |v: u32| v.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
    let (mut a, mut b, mut c) = (lcg(x), lcg(y), lcg(z));
    a = a.wrapping_add(b.wrapping_mul(c));
    b = b.wrapping_add(c.wrapping_mul(a));
    c = c.wrapping_add(a.wrapping_mul(b));
    a ^= a >> 16;
    b ^= b >> 16;
    c ^= c >> 16;
    a = a.wrapping_add(b.wrapping_mul(c));
    b = b.wrapping_add(c.wrapping_mul(a));
    c = c.wrapping_add(a.wrapping_mul(b));
    [a, b, c]
}

/// The jitter offset `j ∈ [0, 1)` for pixel `(x, y)` of frame `frame`: the top 24 bits of
/// `pcg3d(x, y, frame).x`, divided by `2²⁴` (exact in `f32`).
#[inline]
pub fn jitter(x: u32, y: u32, frame: u32) -> f32 {
    (pcg3d(x, y, frame)[0] >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// A clipped ray with its sampling rule (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub ray: Ray,
    pub t_near: f32,
    pub t_far: f32,
    /// World step `Δs > 0`.
    pub step: f32,
    /// Offset `j ∈ [0, 1)` in steps.
    pub offset: f32,
    /// The normal of the clip plane that starts the segment, where one does
    /// ([`super::clip`]): an isosurface cut open there is capped.
    pub cap: Option<Vec3>,
}

impl Segment {
    /// The parameter of sample `i`: `t_near + (i + j)·Δs`.
    #[inline]
    pub fn t(&self, i: u32) -> f32 {
        self.t_near + (i as f32 + self.offset) * self.step
    }

    /// The samples `(t_i, r(t_i))` in front-to-back order.
    #[inline]
    pub fn samples(&self) -> Samples {
        Samples { seg: *self, i: 0 }
    }

    /// The unit vector from a sample toward the eye, `−dir` (the headlight's `L = V`).
    /// Number of samples: the `i ≥ 0` with `t(i) ≤ t_far` (what [`Segment::samples`] yields).
    pub fn count(&self) -> u32 {
        let inside = |i: u32| {
            matches!(
                self.t(i).partial_cmp(&self.t_far),
                Some(Ordering::Less | Ordering::Equal)
            )
        };
        let guess = ((self.t_far - self.t_near) / self.step - self.offset).floor();
        let mut n = if guess.is_finite() && guess >= 0.0 {
            (guess as u32).saturating_add(1)
        } else {
            0
        };
        // The guess is off by rounding only, a step or two; but where `t_near` is so large
        // that `t_near + Δs` rounds back to `t_near` (a light at 10²⁰ with a step of 1), every
        // `t_i` is `t_near` and the count would run to 2³². The correction is bounded, and a
        // segment whose samples do not advance in f32 has none worth taking: it gets the
        // guess (capped at `MAX_COUNT`), which the callers' caps bound further.
        const FIXES: u32 = 4;
        let mut fixes = 0;
        while n > 0 && !inside(n - 1) && fixes < FIXES {
            n -= 1;
            fixes += 1;
        }
        while inside(n) && fixes < 2 * FIXES {
            n += 1;
            fixes += 1;
        }
        n.min(MAX_COUNT)
    }

    /// Samples `i0 … i0 + 7`: their ray parameters and positions, computed exactly as
    /// [`Segment::t`] and [`Ray::at`] do (lanes past [`Segment::count`] lie beyond `t_far`).
    /// The sample indices are `i0 as f32 + k`: exact, and so equal to `(i0 + k) as f32`, for
    /// every live lane, whose index is below [`MAX_COUNT`] `= 2²⁴` (one broadcast and one add
    /// instead of eight conversions).
    #[inline(always)]
    pub fn packet(&self, i0: u32) -> (F8, P8) {
        let i = F8::splat(i0 as f32) + F8::new(LANE_INDEX);
        let t = F8::splat(self.t_near) + (i + F8::splat(self.offset)) * F8::splat(self.step);
        (t, P8::along(self.ray.origin, self.ray.dir, t))
    }

    #[inline]
    pub fn to_eye(&self) -> Vec3 {
        -self.ray.dir
    }
}

/// Iterator over the samples of a [`Segment`].
#[derive(Clone, Debug)]
pub struct Samples {
    seg: Segment,
    i: u32,
}

impl Iterator for Samples {
    type Item = (f32, Vec3);

    #[inline]
    fn next(&mut self) -> Option<(f32, Vec3)> {
        let t = self.seg.t(self.i);
        // Stops on NaN as well.
        if !matches!(
            t.partial_cmp(&self.seg.t_far),
            Some(Ordering::Less | Ordering::Equal)
        ) {
            return None;
        }
        self.i += 1;
        Some((t, self.seg.ray.at(t)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(t_near: f32, t_far: f32, step: f32, offset: f32) -> Segment {
        Segment {
            ray: Ray {
                origin: Vec3::ZERO,
                dir: Vec3::X,
            },
            t_near,
            t_far,
            step,
            offset,
            cap: None,
        }
    }

    #[test]
    fn samples_follow_the_rule_and_stay_inside() {
        let ts: Vec<f32> = seg(1.0, 2.0, 0.25, 0.5).samples().map(|s| s.0).collect();
        assert_eq!(ts, vec![1.125, 1.375, 1.625, 1.875]);
        let ts: Vec<f32> = seg(1.0, 2.0, 0.25, 0.0).samples().map(|s| s.0).collect();
        assert_eq!(ts, vec![1.0, 1.25, 1.5, 1.75, 2.0]);
        // A degenerate (grazing) interval keeps only a sample exactly on it.
        assert_eq!(seg(1.0, 1.0, 0.25, 0.5).samples().count(), 0);
        assert_eq!(seg(1.0, 1.0, 0.25, 0.0).samples().count(), 1);
        for (t, p) in seg(0.3, 5.0, 0.07, 0.93).samples() {
            assert!((0.3..=5.0).contains(&t) && p.x == t);
        }
    }

    #[test]
    fn jitter_is_deterministic_in_range_and_varies() {
        let mut seen = std::collections::HashSet::new();
        let mut sum = 0.0f64;
        let n = 64 * 64;
        for y in 0..64 {
            for x in 0..64 {
                let j = jitter(x, y, 3);
                assert!((0.0..1.0).contains(&j));
                assert_eq!(j, jitter(x, y, 3));
                seen.insert(j.to_bits());
                sum += j as f64;
            }
        }
        assert!(seen.len() > n * 99 / 100, "offsets repeat: {}", seen.len());
        assert!((sum / n as f64 - 0.5).abs() < 0.02);
        assert_ne!(jitter(5, 7, 0), jitter(5, 7, 1));
        // Reference values (computed independently) pin the hash for the WGSL twin.
        assert_eq!(
            pcg3d(0, 0, 0),
            [2_611_992_518, 2_833_812_075, 1_058_359_340]
        );
        assert_eq!(
            pcg3d(1, 2, 3),
            [4_204_755_366, 1_223_881_804, 1_500_469_937]
        );
        assert_eq!(
            jitter(1, 2, 3),
            (4_204_755_366u32 >> 8) as f32 / 16_777_216.0
        );
    }
}
