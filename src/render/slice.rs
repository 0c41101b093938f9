//! Slices: the reconstruction on one plane through the volume ([`super::Mode::Slice`]).
//!
//! A slice shows the filter itself, one evaluation per pixel and nothing integrated along the
//! ray, which makes it the view where filters are easiest to compare by eye (a trilinear
//! slice's creases along the cell faces, a DC-spline's smoothness, nearest neighbour's Voronoi
//! cells on BCC and FCC).
//!
//! The plane is given in the volume's own axes (the domain box, before its orientation frame):
//! a unit normal `n` and a position `s ∈ [0, 1]` across the box along `n`. With `[a, b]` the
//! range of `n · p` over the box's eight corners, the plane is
//!
//! ```text
//! n · p = a + s (b − a)
//! ```
//!
//! so for an axis normal, `s = 0` is the first face, `s = 1` the last and `s = ½` the middle.
//! A ray `o + t d` meets it at `t = (a + s (b − a) − n · o) / (n · d)`; when that lies within the
//! ray's clipped segment the pixel is `tf(f(o + t d))`, composited over the background with the
//! function's opacity (the default grey ramp is opaque). A ray parallel to the plane, a hit
//! outside the box, or no data (NaN) shows the background.

use glam::Vec3;

use super::integrate::{Integrator, Radiance};
use super::march::Segment;
use super::transfer::TransferFunction;
use super::{Domain, Stats};
use crate::recon::Sampler;

/// A plane through the volume: unit `normal` in the volume's axes and `position` in `[0, 1]`
/// across the box along it (module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlicePlane {
    pub normal: Vec3,
    pub position: f32,
}

impl Default for SlicePlane {
    /// The middle z slice.
    fn default() -> Self {
        SlicePlane {
            normal: Vec3::Z,
            position: 0.5,
        }
    }
}

impl SlicePlane {
    /// The plane normal to volume axis `axis` (0, 1, 2 = x, y, z) at `position`.
    pub fn axis(axis: usize, position: f32) -> SlicePlane {
        SlicePlane {
            normal: Vec3::AXES[axis],
            position,
        }
    }

    /// The axis the plane is normal to, when it is axis-aligned.
    pub fn aligned_axis(&self) -> Option<usize> {
        (0..3).find(|&a| self.normal == Vec3::AXES[a])
    }

    /// Whether the normal is a finite non-zero vector of unit length (to 1e-4) and the position
    /// lies in `[0, 1]`.
    pub fn is_valid(&self) -> bool {
        self.normal.is_finite()
            && (self.normal.length() - 1.0).abs() < 1e-4
            && (0.0..=1.0).contains(&self.position)
    }

    /// The range `[a, b]` of `n · p` over the corners of `domain`.
    pub fn extent(&self, domain: &Domain) -> (f32, f32) {
        let n = self.normal;
        // n·p over a box is extremal at the corner picked per axis by the sign of n.
        let lo = Vec3::select(n.cmpge(Vec3::ZERO), domain.min, domain.max);
        let hi = Vec3::select(n.cmpge(Vec3::ZERO), domain.max, domain.min);
        (n.dot(lo), n.dot(hi))
    }

    /// The plane's offset `c` in `n · p = c` inside `domain`.
    pub fn offset(&self, domain: &Domain) -> f32 {
        let (a, b) = self.extent(domain);
        a + self.position * (b - a)
    }

    /// The plane moved by `d` world units along its normal, kept within the box.
    pub fn moved(&self, domain: &Domain, d: f32) -> SlicePlane {
        let (a, b) = self.extent(domain);
        let width = (b - a).max(f32::MIN_POSITIVE);
        SlicePlane {
            position: (self.position + d / width).clamp(0.0, 1.0),
            ..*self
        }
    }
}

/// The slice integrator: one reconstruction where the ray meets the plane (the scalar
/// reference; the fast path takes 8 rays' points at once, `render::packet::SlicePacket`).
pub struct Slice<'a> {
    transfer: &'a TransferFunction,
    normal: Vec3,
    offset: f32,
}

impl<'a> Slice<'a> {
    /// The slice of `plane` in `domain`, coloured by `transfer`.
    pub fn new(transfer: &'a TransferFunction, plane: SlicePlane, domain: &Domain) -> Slice<'a> {
        Slice {
            transfer,
            normal: plane.normal,
            offset: plane.offset(domain),
        }
    }

    /// The ray parameter where `seg`'s ray meets the plane, when it does inside the segment.
    /// The segment is widened by a relative 1e-5 of its far end, so that a plane on a face of
    /// the box (position 0 or 1) is not lost to the rounding of the box clip.
    #[inline]
    pub fn hit(&self, seg: &Segment) -> Option<f32> {
        let along = self.normal.dot(seg.ray.dir);
        if along == 0.0 {
            return None;
        }
        let t = (self.offset - self.normal.dot(seg.ray.origin)) / along;
        let slack = 1e-5 * seg.t_far.abs().max(1.0);
        (t >= seg.t_near - slack && t <= seg.t_far + slack).then_some(t)
    }

    /// The pixel of a reconstructed value `v` (the background for no data).
    #[inline]
    pub fn color(&self, v: f32) -> Radiance {
        if v.is_nan() {
            return Radiance::EMPTY;
        }
        let c = self.transfer.eval_vec(v);
        Radiance::straight(c.truncate(), c.w)
    }
}

impl Integrator for Slice<'_> {
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        let Some(t) = self.hit(seg) else {
            return Radiance::EMPTY;
        };
        stats.samples += 1;
        self.color(sampler.value(seg.ray.at(t)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::camera::facing;
    use crate::render::transfer::ControlPoint;
    use crate::render::{Mode, RenderSettings, render};

    /// `f(p) = a · p + b`.
    struct Linear(Vec3, f32);
    impl Sampler for Linear {
        fn value(&self, p: Vec3) -> f32 {
            self.0.dot(p) + self.1
        }
        fn gradient(&self, _: Vec3) -> Vec3 {
            self.0
        }
    }

    /// Opaque grey: `rgb = v`, alpha 1.
    fn grey() -> TransferFunction {
        let cp = |value: f32, g: f32| ControlPoint {
            value,
            rgba: [g, g, g, 1.0],
        };
        TransferFunction::new(vec![cp(0.0, 0.0), cp(1.0, 1.0)]).unwrap()
    }

    fn slice_of(f: &Linear, plane: SlicePlane, domain: &Domain) -> crate::render::Framebuffer {
        let mut s = RenderSettings::new(48, 40, grey());
        s.mode = Mode::Slice;
        s.slice = plane;
        s.camera = facing(plane.normal, domain);
        render(f, domain, &s).0
    }

    /// The values of the pixels the plane covers (alpha 1; the background is black, alpha 0).
    fn covered(img: &crate::render::Framebuffer) -> Vec<f32> {
        (0..img.height)
            .flat_map(|y| (0..img.width).map(move |x| (x, y)))
            .map(|(x, y)| img.pixel(x, y))
            .filter(|p| p[3] > 0.5)
            .map(|p| p[0])
            .collect()
    }

    #[test]
    fn an_axis_slice_lies_at_its_position_across_the_box() {
        // f = z on [0,1]×[0,2]×[0,4]: every pixel of the z slice at s shows 4s.
        let d = Domain::new(Vec3::ZERO, Vec3::new(1.0, 2.0, 4.0), 0.1);
        for s in [0.0, 0.1, 0.5, 1.0] {
            let img = slice_of(&Linear(Vec3::Z * 0.25, 0.0), SlicePlane::axis(2, s), &d);
            let v = covered(&img);
            assert!(
                v.len() > 200,
                "s = {s}: the slice covers {} pixels",
                v.len()
            );
            for x in v {
                assert!((x - s).abs() < 1e-5, "s = {s}: {x}");
            }
        }
    }

    #[test]
    fn an_oblique_slice_is_the_plane_through_the_middle() {
        // Normal (1,1,0)/√2 at ½ on the unit cube: the plane x + y = 1, where f = (x+y)/2 = ½.
        let d = Domain::new(Vec3::ZERO, Vec3::ONE, 0.05);
        let plane = SlicePlane {
            normal: Vec3::new(1.0, 1.0, 0.0).normalize(),
            position: 0.5,
        };
        let v = covered(&slice_of(&Linear(Vec3::new(0.5, 0.5, 0.0), 0.0), plane, &d));
        assert!(v.len() > 200);
        assert!(v.iter().all(|x| (x - 0.5).abs() < 1e-5), "{v:?}");
    }

    #[test]
    fn a_z_slice_shows_x_to_the_right_and_y_up() {
        // f = x/2 + y/4 on the unit cube: along a row the value rises with the column, down a
        // column it falls with the row (image rows run top to bottom).
        let d = Domain::new(Vec3::ZERO, Vec3::ONE, 0.05);
        let img = slice_of(
            &Linear(Vec3::new(0.5, 0.25, 0.0), 0.0),
            SlicePlane::axis(2, 0.5),
            &d,
        );
        let (cx, cy) = (img.width / 2, img.height / 2);
        let at = |x, y| img.pixel(x, y)[0];
        assert!(at(cx + 5, cy) > at(cx, cy) && at(cx, cy) > at(cx - 5, cy));
        assert!(at(cx, cy - 5) > at(cx, cy) && at(cx, cy) > at(cx, cy + 5));
        // The middle pixel is the middle of the face: f(½, ½) = 3/8.
        assert!((at(cx, cy) - 0.375).abs() < 0.03, "{}", at(cx, cy));
    }

    #[test]
    fn a_ray_along_the_plane_or_outside_the_box_shows_the_background() {
        let d = Domain::new(Vec3::ZERO, Vec3::ONE, 0.05);
        let mut s = RenderSettings::new(16, 16, grey());
        s.mode = Mode::Slice;
        // Viewed edge-on (camera in the plane z = ½, looking along x): no pixel hits it inside.
        s.camera = facing(Vec3::X, &d);
        let img = render(&Linear(Vec3::ZERO, 0.7), &d, &s).0;
        let hit = covered(&img).len();
        assert!(hit <= 16, "an edge-on slice covers at most one row: {hit}");
        // No data on the plane shows the background.
        struct Nan;
        impl Sampler for Nan {
            fn value(&self, _: Vec3) -> f32 {
                f32::NAN
            }
            fn gradient(&self, _: Vec3) -> Vec3 {
                Vec3::ZERO
            }
        }
        s.camera = facing(Vec3::Z, &d);
        assert!(covered(&render(&Nan, &d, &s).0).is_empty());
    }

    #[test]
    fn moving_stays_in_the_box_and_validity_needs_a_unit_normal() {
        let d = Domain::new(Vec3::ZERO, Vec3::new(1.0, 1.0, 10.0), 0.1);
        let p = SlicePlane::axis(2, 0.5).moved(&d, 1.0);
        assert!((p.position - 0.6).abs() < 1e-6);
        assert_eq!(p.moved(&d, 100.0).position, 1.0);
        assert!(
            !SlicePlane {
                normal: Vec3::new(0.0, 0.0, 2.0),
                position: 0.5
            }
            .is_valid()
        );
        assert!(
            !SlicePlane {
                normal: Vec3::Z,
                position: 1.5
            }
            .is_valid()
        );
    }
}
