//! Clipping: up to [`MAX_PLANES`] clip planes and a crop box, in world units.
//!
//! Every clip is a half-space `n·p ≥ c` (the normal points into the part that is kept), and a
//! crop box is the six half-spaces of its faces, so the region kept is convex: the intersection
//! of the domain box with the half-spaces. A ray `r(t) = o + t·d` meets it in one interval,
//! found per ray without a sample (the slab method of [`super::ray::clip_box`] extended to any
//! plane): each half-space with `n·d ≠ 0` bounds `t` at `t* = (c − n·o)/(n·d)` from below
//! (`n·d > 0`) or above (`n·d < 0`); one with `n·d = 0` keeps the whole ray or none of it. The
//! march then samples only the interval, so clipped space costs nothing.
//!
//! The renderer works in the volume's own frame ([`super::Domain`]): a world plane `n_w·x ≥ c`
//! is `(Fᵀ n_w)·p ≥ c` there, `F` the orthogonal frame ([`Clip::in_frame`]).
//!
//! **Caps.** Where a clip plane or crop face, not the domain box, starts a ray's interval,
//! [`Clip::apply`] reports that plane's normal: an isosurface whose inside (`f ≥ iso`) the plane cuts is then
//! drawn as a solid cap on the plane ([`super::iso`]), lit with the plane's normal, instead of
//! showing the far wall of the hollow surface.

use glam::{Mat3, Vec3};

use super::ray::Ray;

/// Most clip planes a scene may name (the crop box's six faces come on top).
pub const MAX_PLANES: usize = 6;

/// A half-space `normal·p ≥ offset` (`normal` of unit length).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfSpace {
    pub normal: Vec3,
    pub offset: f32,
}

impl HalfSpace {
    /// The half-space on the side `normal` points to of the plane through `point`.
    pub fn through(point: Vec3, normal: Vec3) -> HalfSpace {
        let n = normal.normalize();
        HalfSpace {
            normal: n,
            offset: n.dot(point),
        }
    }

    /// Whether `p` is kept.
    #[inline]
    pub fn keeps(&self, p: Vec3) -> bool {
        self.normal.dot(p) >= self.offset
    }
}

/// A convex clip region: clip planes and crop-box faces (empty: nothing is clipped).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Clip {
    /// The scene's clip planes, then the crop box's faces.
    pub half_spaces: Vec<HalfSpace>,
    /// How many of [`Clip::half_spaces`] are clip planes (the rest are crop faces).
    pub planes: usize,
}

impl Clip {
    /// The region of `planes` (at most [`MAX_PLANES`]) and the crop box `[min, max]`.
    pub fn new(planes: &[HalfSpace], crop: Option<(Vec3, Vec3)>) -> Clip {
        let mut half_spaces = planes.to_vec();
        if let Some((lo, hi)) = crop {
            for (k, axis) in [Vec3::X, Vec3::Y, Vec3::Z].into_iter().enumerate() {
                half_spaces.push(HalfSpace {
                    normal: axis,
                    offset: lo[k],
                });
                half_spaces.push(HalfSpace {
                    normal: -axis,
                    offset: -hi[k],
                });
            }
        }
        Clip {
            half_spaces,
            planes: planes.len(),
        }
    }

    /// Whether nothing is clipped.
    pub fn is_empty(&self) -> bool {
        self.half_spaces.is_empty()
    }

    /// The same region in a volume frame whose world axes are the columns of `frame`
    /// (orthogonal), moved by `shift` ([`super::Domain::shift`]): a world point `x` is
    /// `p = Fᵀx − shift` there, so `n·x ≥ c` becomes `(Fᵀn)·p ≥ c − (Fᵀn)·shift`.
    pub fn in_frame(&self, frame: Mat3, shift: Vec3) -> Clip {
        let t = frame.transpose();
        Clip {
            half_spaces: self
                .half_spaces
                .iter()
                .map(|h| {
                    let normal = t * h.normal;
                    HalfSpace {
                        normal,
                        offset: h.offset - normal.dot(shift),
                    }
                })
                .collect(),
            planes: self.planes,
        }
    }

    /// Whether `p` is kept by every half-space.
    #[inline]
    pub fn keeps(&self, p: Vec3) -> bool {
        self.half_spaces.iter().all(|h| h.keeps(p))
    }

    /// The part of `[t_near, t_far]` of `ray` that the region keeps, and the normal of the clip
    /// plane that starts it when one does (the cap normal; see the module documentation);
    /// `None` when nothing is kept.
    #[inline]
    pub fn apply(&self, ray: &Ray, t_near: f32, t_far: f32) -> Option<(f32, f32, Option<Vec3>)> {
        let (mut t0, mut t1) = (t_near, t_far);
        let mut cap = None;
        for h in &self.half_spaces {
            let along = h.normal.dot(ray.dir);
            let inside = h.normal.dot(ray.origin) - h.offset;
            if along == 0.0 {
                if inside < 0.0 {
                    return None;
                }
                continue;
            }
            let t = -inside / along;
            if along > 0.0 {
                if t > t0 {
                    t0 = t;
                    cap = Some(h.normal);
                }
            } else {
                t1 = t1.min(t);
            }
        }
        // NaN compares false: a degenerate ray keeps nothing.
        (t0 <= t1).then_some((t0, t1, cap))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
        Ray {
            origin: Vec3::from(o),
            dir: Vec3::from(d).normalize(),
        }
    }

    #[test]
    fn a_plane_cuts_the_interval_and_caps_only_where_it_starts_it() {
        // keep x ≥ 0.25
        let c = Clip::new(
            &[HalfSpace::through(Vec3::new(0.25, 0.0, 0.0), Vec3::X)],
            None,
        );
        let r = ray([-2.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
        let (t0, t1, cap) = c.apply(&r, 1.0, 3.0).unwrap();
        assert_eq!((t0, t1), (2.25, 3.0));
        assert_eq!(cap, Some(Vec3::X));
        // the other way the plane ends the interval: no cap
        let r = ray([2.0, 0.0, 0.0], [-1.0, 0.0, 0.0]);
        let (t0, t1, cap) = c.apply(&r, 1.0, 3.0).unwrap();
        assert_eq!((t0, t1, cap), (1.0, 1.75, None));
        // parallel to the plane: all or nothing
        assert!(
            c.apply(&ray([0.0, -2.0, 0.0], [0.0, 1.0, 0.0]), 1.0, 3.0)
                .is_none()
        );
        assert_eq!(
            c.apply(&ray([0.5, -2.0, 0.0], [0.0, 1.0, 0.0]), 1.0, 3.0),
            Some((1.0, 3.0, None))
        );
    }

    #[test]
    fn a_crop_box_is_its_six_faces() {
        let c = Clip::new(&[], Some((Vec3::splat(-0.5), Vec3::splat(0.5))));
        assert_eq!(c.half_spaces.len(), 6);
        let r = ray([-2.0, 0.1, 0.2], [1.0, 0.0, 0.0]);
        assert_eq!(c.apply(&r, 1.0, 3.0), Some((1.5, 2.5, Some(Vec3::X))));
        // a ray starting inside the crop box is not capped
        assert_eq!(c.apply(&r, 1.75, 3.0), Some((1.75, 2.5, None)));
        assert!(c.keeps(Vec3::ZERO) && !c.keeps(Vec3::new(0.6, 0.0, 0.0)));
        // a ray that misses the crop box keeps nothing
        assert!(
            c.apply(&ray([-2.0, 0.7, 0.0], [1.0, 0.0, 0.0]), 1.0, 3.0)
                .is_none()
        );
    }

    #[test]
    fn a_world_plane_turns_with_the_volume_frame() {
        // volume x axis along world y
        let frame = Mat3::from_cols(Vec3::Y, -Vec3::X, Vec3::Z);
        let c = Clip::new(
            &[HalfSpace::through(Vec3::new(0.0, 0.3, 0.0), Vec3::Y)],
            None,
        );
        let v = c.in_frame(frame, Vec3::ZERO);
        // world point frame·p: p = (0.4, 0, 0) is world (0, 0.4, 0), kept
        assert!(v.keeps(Vec3::new(0.4, 0.0, 0.0)) && !v.keeps(Vec3::new(0.2, 0.0, 0.0)));
    }
}
