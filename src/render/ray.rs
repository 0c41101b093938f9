//! Rays and the ray/box slab clip.
//!
//! A ray is `r(t) = o + t·d` with `|d| = 1`, so the parameter `t` is world length along the ray.

use glam::{Vec3, Vec3A};

/// A ray `r(t) = origin + t·dir`; `dir` is unit length, so `t` is world distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
}

impl Ray {
    /// The point at parameter `t`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// The parameter interval `[t_near, t_far]` of the part of `ray` inside the closed box
/// `[min, max]`, restricted to `t ≥ 0` (in front of the origin), or `None` if the ray misses.
///
/// Slab method (Kay & Kajiya): per axis `k` the ray is inside the slab `min_k ≤ o_k + t d_k ≤ max_k`
/// for `t` between `(min_k − o_k)/d_k` and `(max_k − o_k)/d_k`; the box is the intersection of the
/// three slabs, so `t_near` is the largest entry and `t_far` the smallest exit.
///
/// Robustness: an axis with `d_k = 0` (either sign of zero) is parallel to its slab, which then
/// contains the whole ray when `min_k ≤ o_k ≤ max_k` and none of it otherwise — decided directly,
/// never through `0 · ∞ = NaN`. The bounds are computed by division, not by multiplying with
/// `1/d_k`, so a subnormal `d_k` gives `±∞` or `0`, never NaN. The box is closed: a ray that grazes
/// a face, edge or corner is kept (possibly with `t_near == t_far`). Non-finite rays miss.
#[inline]
pub fn clip_box(ray: &Ray, min: Vec3, max: Vec3) -> Option<(f32, f32)> {
    if !ray.origin.is_finite() || !ray.dir.is_finite() {
        return None;
    }
    // The three slabs at once (one division per bound for all axes; once per ray, this was
    // an eighth of the per-ray setup as a scalar loop). Per axis with `d_k ≠ 0` the bounds are
    // finite or infinite, never NaN, so `min`/`max` order them as the comparison did; the
    // largest entry and smallest exit do not depend on the order of the axes, and an empty
    // interval found at any axis stays empty, so this equals the axis-by-axis loop.
    let (o, d) = (Vec3A::from(ray.origin), Vec3A::from(ray.dir));
    let (lo, hi) = (Vec3A::from(min), Vec3A::from(max));
    let parallel = d.cmpeq(Vec3A::ZERO);
    if (parallel & (o.cmplt(lo) | o.cmpgt(hi))).any() {
        return None;
    }
    let (a, b) = ((lo - o) / d, (hi - o) / d);
    let enter = Vec3A::select(parallel, Vec3A::NEG_INFINITY, a.min(b));
    let exit = Vec3A::select(parallel, Vec3A::INFINITY, a.max(b));
    let t_near = enter.max_element().max(0.0);
    let t_far = exit.min_element();
    (t_near <= t_far).then_some((t_near, t_far))
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: Vec3 = Vec3::splat(-1.0);
    const MAX: Vec3 = Vec3::splat(1.0);

    fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
        Ray {
            origin: Vec3::from(o),
            dir: Vec3::from(d).normalize(),
        }
    }

    /// The axis-by-axis slab loop `clip_box` replaced (the definition it is held to).
    fn clip_box_by_axis(ray: &Ray, min: Vec3, max: Vec3) -> Option<(f32, f32)> {
        if !ray.origin.is_finite() || !ray.dir.is_finite() {
            return None;
        }
        let (mut t_near, mut t_far) = (0.0f32, f32::INFINITY);
        for k in 0..3 {
            let (o, d) = (ray.origin[k], ray.dir[k]);
            if d == 0.0 {
                if o < min[k] || o > max[k] {
                    return None;
                }
                continue;
            }
            let (a, b) = ((min[k] - o) / d, (max[k] - o) / d);
            let (enter, exit) = if a <= b { (a, b) } else { (b, a) };
            t_near = t_near.max(enter);
            t_far = t_far.min(exit);
            if t_near > t_far {
                return None;
            }
        }
        Some((t_near, t_far))
    }

    /// Equal to the axis-by-axis loop (as values: `±0` compare equal) on random rays, rays
    /// with zero, subnormal and negative-zero components, origins on faces and non-finite rays.
    #[test]
    fn the_vector_clip_equals_the_axis_loop() {
        let mut r = crate::test_rng::uniform(5);
        let specials = [0.0, -0.0, 1e-40, -1e-40, 1.0, -1.0, f32::NAN, f32::INFINITY];
        for case in 0..50_000 {
            let mut o = Vec3::new(r(), r(), r()) * 6.0 - 3.0;
            let mut d = Vec3::new(r(), r(), r()) * 2.0 - 1.0;
            if case % 3 == 0 {
                d[case % 3] = specials[(case / 3) % specials.len()];
            }
            if case % 5 == 0 {
                o[(case / 5) % 3] = if case % 2 == 0 { 1.0 } else { -1.0 };
            }
            if case % 7 == 0 {
                d = Vec3::new(0.0, d.y, 0.0);
            }
            let ray = Ray { origin: o, dir: d };
            assert_eq!(
                clip_box(&ray, MIN, MAX),
                clip_box_by_axis(&ray, MIN, MAX),
                "{ray:?}"
            );
        }
    }

    #[test]
    fn axis_parallel_rays_hit_and_miss_without_nan() {
        let (a, b) = clip_box(&ray([5.0, 0.0, 0.0], [-1.0, 0.0, 0.0]), MIN, MAX).unwrap();
        assert_eq!((a, b), (4.0, 6.0));
        // Negative zero components are parallel too.
        let r = Ray {
            origin: Vec3::new(0.5, -0.5, 5.0),
            dir: Vec3::new(-0.0, 0.0, -1.0),
        };
        assert_eq!(clip_box(&r, MIN, MAX), Some((4.0, 6.0)));
        // Parallel and outside one slab: miss.
        assert_eq!(
            clip_box(&ray([5.0, 1.5, 0.0], [-1.0, 0.0, 0.0]), MIN, MAX),
            None
        );
        // Pointing away: miss.
        assert_eq!(
            clip_box(&ray([5.0, 0.0, 0.0], [1.0, 0.0, 0.0]), MIN, MAX),
            None
        );
        // Subnormal component with the origin on the slab plane: no NaN. Moving inward the ray
        // stays in the slab; moving outward it leaves at once (t = 0, before the x slab).
        let sub = |dy: f32| Ray {
            origin: Vec3::new(5.0, 1.0, 0.0),
            dir: Vec3::new(-1.0, dy, 0.0),
        };
        assert_eq!(clip_box(&sub(-1e-40), MIN, MAX), Some((4.0, 6.0)));
        assert_eq!(clip_box(&sub(1e-40), MIN, MAX), None);
    }

    #[test]
    fn grazing_rays_along_faces_edges_and_corners_are_kept() {
        // Along the face z = 1.
        assert_eq!(
            clip_box(&ray([5.0, 0.0, 1.0], [-1.0, 0.0, 0.0]), MIN, MAX),
            Some((4.0, 6.0))
        );
        // Along the edge y = z = 1.
        assert_eq!(
            clip_box(&ray([5.0, 1.0, 1.0], [-1.0, 0.0, 0.0]), MIN, MAX),
            Some((4.0, 6.0))
        );
        // Touching only the corner (1, 1, 1): a degenerate interval.
        let (a, b) = clip_box(&ray([2.0, 2.0, 0.0], [-1.0, -1.0, 1.0]), MIN, MAX).unwrap();
        assert!((a - b).abs() < 1e-5 && (a - 3f32.sqrt()).abs() < 1e-5);
        // Just outside the face: miss.
        assert_eq!(
            clip_box(&ray([5.0, 0.0, 1.0001], [-1.0, 0.0, 0.0]), MIN, MAX),
            None
        );
    }

    #[test]
    fn origin_inside_clips_at_zero_and_diagonal_matches_geometry() {
        assert_eq!(
            clip_box(&ray([0.0; 3], [0.0, 0.0, 1.0]), MIN, MAX),
            Some((0.0, 1.0))
        );
        let (a, b) = clip_box(&ray([-3.0; 3], [1.0, 1.0, 1.0]), MIN, MAX).unwrap();
        assert!((a - 2.0 * 3f32.sqrt()).abs() < 1e-5);
        assert!((b - 4.0 * 3f32.sqrt()).abs() < 1e-5);
        let nan = Ray {
            origin: Vec3::NAN,
            dir: Vec3::X,
        };
        assert_eq!(clip_box(&nan, MIN, MAX), None);
    }
}
