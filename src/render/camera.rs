//! The orbit camera and its pixel rays.
//!
//! The camera orbits the domain centre `c` with **z up**. With azimuth `φ` and elevation `θ`
//! (degrees, converted to radians), the unit vector from the centre to the eye is
//!
//! ```text
//! w = (cos θ cos φ, cos θ sin φ, sin θ)        eye = c + D·R·w
//! ```
//!
//! so `φ = 0, θ = 0` puts the eye on `+x` looking toward `−x`, `φ = 90°` on `+y`, and `θ = 90°`
//! straight above. `D` is [`Camera::distance`] in units of the domain's bounding-sphere radius
//! `R` (half the box diagonal), so a scene frames any volume the same way.
//!
//! The view basis is `forward = −w`, `right = (−sin φ, cos φ, 0)` and `up = right × forward`.
//! `right` does not depend on the elevation, so the basis is orthonormal and continuous for every
//! `θ`, including the poles `θ = ±90°` where `forward ∥ z` and the usual `forward × z` would
//! vanish. At `θ = 0`, `up = +z`.
//!
//! Pixel `(x, y)` (y down in the image) is sampled at its centre; its screen coordinates are
//!
//! ```text
//! u = (2(x + ½)/W − 1)·W/H        v = 1 − 2(y + ½)/H        (u, v) ∈ [−W/H, W/H] × [−1, 1]
//! ```
//!
//! * Perspective (vertical field of view `α`): origin = eye,
//!   `dir = normalize(forward + tan(α/2)·(u·right + v·up))`.
//! * Orthographic: parallel rays `dir = forward` from `eye + h·(u·right + v·up)` with the view
//!   half-height `h = D·R·tan(α/2)`, which frames the volume as the perspective view does at the
//!   centre plane.
//!
//! **Far cameras.** Both ray families pass through the centre plane (through `c`, normal to
//! `forward`) at `P = c + h·(u·right + v·up)`. When the eye is more than `2R` from the centre,
//! the ray starts at `o = P − dir·2R/(dir·forward)` instead (on the plane at depth `2R` in front
//! of `c`: still outside the bounding sphere, so no part of the volume is lost) rather than at the
//! eye. The line is the same, but `o` and the ray parameters stay of the size of `R`. A ray from
//! an eye at `10⁶ R` would otherwise have `t ≈ 10⁶ R`, where `f32` steps are `2⁻⁴ R` apart: its
//! samples would be rounded onto a coarse grid, and the `f32` error of `dir`, `10⁻⁷`, would move
//! it sideways by `0.1 R` at the volume. Rebased, both errors are about `10⁻⁷ R`
//! (docs/STABILITY.md). An eye within `2R` (near or inside the volume) is the origin itself.

use glam::Vec3;

use super::Domain;
use super::ray::Ray;

crate::named_enum! {
    /// How pixel rays are formed.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
    pub enum Projection("projection") {
        /// Rays from the eye through the image plane (vertical field of view `fov_deg`).
        #[default]
        Perspective = "perspective" | "persp" => "rays from the eye (field of view --fov)",
        /// Parallel rays along the view direction.
        Orthographic = "orthographic" | "ortho" => "parallel rays along the view direction",
    }
}

/// An orbit camera about the domain centre (see the module documentation for the geometry).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Rotation about `+z`, degrees; 0 = eye on `+x`.
    pub azimuth_deg: f32,
    /// Angle above the xy plane, degrees; ±90 = straight above / below.
    pub elevation_deg: f32,
    /// Eye distance from the centre, in bounding-sphere radii.
    pub distance: f32,
    /// Vertical field of view, degrees (orthographic: sets the view height, see module docs).
    pub fov_deg: f32,
    pub projection: Projection,
    /// Rotation of the image about the viewing direction, degrees (180 = `−z` up, as for volumes
    /// whose slices run from head to feet).
    pub roll_deg: f32,
}

impl Default for Camera {
    /// A three-quarter view: azimuth 30°, elevation 20°, distance 3 R, fov 40°, perspective.
    fn default() -> Self {
        Camera {
            azimuth_deg: 30.0,
            elevation_deg: 20.0,
            distance: 3.0,
            fov_deg: 40.0,
            projection: Projection::Perspective,
            roll_deg: 0.0,
        }
    }
}

/// An orthographic camera that looks at the plane through `domain` with `normal` (in the
/// volume's axes) head-on, with a field of view in which the box's extent across the image fits
/// with a 5 % margin: the default view of a slice ([`super::slice`]). The three axis normals keep the
/// volume's axes upright: a z slice shows x to the right and y up, an x slice y right and z up,
/// a y slice x right and z up.
pub fn facing(normal: Vec3, domain: &Domain) -> Camera {
    let world = |v: Vec3| domain.frame * v;
    // Looking along −w: w is the normal (for y, its opposite, so that x runs to the right).
    let w = if normal == Vec3::Y {
        world(-normal)
    } else {
        world(normal)
    };
    let elevation = w.z.clamp(-1.0, 1.0).asin().to_degrees();
    let azimuth = if w.z.abs() > 0.9999 {
        -90.0
    } else {
        w.y.atan2(w.x).to_degrees()
    };
    let mut camera = Camera {
        azimuth_deg: azimuth,
        elevation_deg: elevation,
        distance: 3.0,
        projection: Projection::Orthographic,
        ..Camera::default()
    };
    // The box's half-extent along the image's right and up directions (in the volume's axes).
    fit(&mut camera, domain);
    camera
}

/// The camera whose eye lies along world direction `eye` from the centre (unit or not), with
/// world direction `up` as the image's up, as near as a view along `−eye` allows (`up` is
/// projected onto the image plane): azimuth and elevation from `eye` (the module documentation's
/// `w`), and the roll `r = atan2(−right₀·u, up₀·u)` that turns the unrolled basis
/// `(right₀, up₀)` so that `up = up₀ cos r − right₀ sin r` is the projected `u`. Other fields
/// are [`Camera::default`]'s. `None` when `eye` is zero or `up` is parallel to it.
pub fn looking(eye: Vec3, up: Vec3) -> Option<Camera> {
    let w = eye.try_normalize()?;
    let u = (up - w * up.dot(w)).try_normalize()?;
    let elevation = w.z.clamp(-1.0, 1.0).asin().to_degrees();
    let azimuth = if w.z.abs() > 0.99999 {
        0.0
    } else {
        w.y.atan2(w.x).to_degrees()
    };
    let mut camera = Camera {
        azimuth_deg: azimuth,
        elevation_deg: elevation,
        ..Camera::default()
    };
    let (sp, cp) = azimuth.to_radians().sin_cos();
    let right0 = Vec3::new(-sp, cp, 0.0);
    let up0 = right0.cross(-camera.orbit_direction());
    camera.roll_deg = (-right0.dot(u)).atan2(up0.dot(u)).to_degrees();
    if camera.roll_deg.abs() < 1e-4 {
        camera.roll_deg = 0.0;
    }
    Some(camera)
}

/// The orthographic camera looking at the plane through `domain` with `normal` (volume axes)
/// head-on from world direction `eye` (a multiple of the plane's world normal), `up` as near up
/// as the plane allows, and the field of view fitted to the box as [`facing`] fits it: a slice
/// of a volume with a patient frame ([`super::anatomy`]).
pub fn facing_with(eye: Vec3, up: Vec3, domain: &Domain) -> Option<Camera> {
    let mut camera = Camera {
        distance: 3.0,
        projection: Projection::Orthographic,
        ..looking(eye, up)?
    };
    fit(&mut camera, domain);
    Some(camera)
}

/// Sets an orthographic camera's field of view so the box's extent across the image fits with a
/// 5 % margin (the eye stays outside the bounding sphere, `D = 3`; the field of view sets the
/// scale: the image's half-height is `D·R·tan(fov/2)`).
fn fit(camera: &mut Camera, domain: &Domain) {
    let view = camera.view(domain, 1, 1);
    let half = 0.5 * (domain.max - domain.min);
    let across = |u: Vec3| (u.abs() * half).element_sum();
    let needed = 1.05 * across(view.right).max(across(view.up));
    let tan_half = needed / (camera.distance * domain.radius());
    if tan_half.is_finite() && tan_half > 0.0 {
        camera.fov_deg = (2.0 * tan_half.atan().to_degrees()).clamp(1e-3, 179.0);
    }
}

impl Camera {
    /// Unit vector from the domain centre toward the eye: `(cos θ cos φ, cos θ sin φ, sin θ)`.
    pub fn orbit_direction(&self) -> Vec3 {
        let (sp, cp) = self.azimuth_deg.to_radians().sin_cos();
        let (st, ct) = self.elevation_deg.to_radians().sin_cos();
        Vec3::new(ct * cp, ct * sp, st)
    }

    /// The eye position `c + D·R·w` for `domain`, in the domain's frame.
    pub fn eye(&self, domain: &Domain) -> Vec3 {
        domain.center()
            + domain.frame.transpose() * self.orbit_direction() * (self.distance * domain.radius())
    }

    /// The camera placed for `domain` and an image of `width × height` pixels.
    ///
    /// The basis is built in the world as the module documentation says, then turned into the
    /// volume's frame by `Fᵀ` (`F = domain.frame`, orthogonal), so the rays of the returned view
    /// are the world rays expressed in volume coordinates.
    pub fn view(&self, domain: &Domain, width: u32, height: u32) -> View {
        let to_volume = domain.frame.transpose();
        let w = self.orbit_direction();
        let forward = -w;
        let (sp, cp) = self.azimuth_deg.to_radians().sin_cos();
        let right0 = Vec3::new(-sp, cp, 0.0);
        let up0 = right0.cross(forward);
        // roll: rotate (right, up) about the viewing direction
        let (sr, cr) = self.roll_deg.to_radians().sin_cos();
        let right = right0 * cr + up0 * sr;
        let up = up0 * cr - right0 * sr;
        let tan_half = (0.5 * self.fov_deg.to_radians()).tan();
        let dist = self.distance * domain.radius();
        View {
            eye: domain.center() + to_volume * w * dist,
            center: domain.center(),
            rebase: if dist > 2.0 * domain.radius() {
                2.0 * domain.radius()
            } else {
                0.0
            },
            forward: to_volume * forward,
            right: to_volume * right,
            up: to_volume * up,
            projection: self.projection,
            tan_half,
            half_height: dist * tan_half,
            width: width.max(1) as f32,
            height: height.max(1) as f32,
            aspect: width.max(1) as f32 / height.max(1) as f32,
        }
    }
}

/// A camera placed for one domain and image size: generates pixel rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub eye: Vec3,
    pub forward: Vec3,
    pub right: Vec3,
    pub up: Vec3,
    pub projection: Projection,
    /// `tan(fov/2)`.
    pub tan_half: f32,
    /// Orthographic view half-height `D·R·tan(fov/2)` (world units); for both projections the
    /// half-height of the image at the centre plane.
    pub half_height: f32,
    /// The domain centre `c`.
    pub center: Vec3,
    /// `2R` when the eye is farther than that from `c` (rays then start on the plane at depth
    /// `2R` in front of `c`, see the module documentation), else 0 (rays start at the eye).
    pub rebase: f32,
    pub(super) width: f32,
    pub(super) height: f32,
    /// `width / height`, divided once per view rather than per ray (the same quotient).
    pub(super) aspect: f32,
}

impl View {
    /// The ray through the centre of pixel `(x, y)` (y down).
    #[inline]
    pub fn pixel_ray(&self, x: u32, y: u32) -> Ray {
        self.ray_through(x as f32 + 0.5, y as f32 + 0.5)
    }

    /// The ray through continuous image position `(sx, sy)` in pixels (`(0, 0)` = top-left corner).
    #[inline]
    pub fn ray_through(&self, sx: f32, sy: f32) -> Ray {
        let u = (2.0 * sx / self.width - 1.0) * self.aspect;
        let v = 1.0 - 2.0 * sy / self.height;
        let offset = self.right * u + self.up * v;
        let dir = match self.projection {
            Projection::Perspective => (self.forward + offset * self.tan_half).normalize(),
            Projection::Orthographic => self.forward,
        };
        let origin = if self.rebase > 0.0 {
            // P on the centre plane, then back along the ray to depth 2R in front of c.
            let p = self.center + offset * self.half_height;
            p - dir * (self.rebase / dir.dot(self.forward))
        } else {
            match self.projection {
                Projection::Perspective => self.eye,
                Projection::Orthographic => self.eye + offset * self.half_height,
            }
        };
        Ray { origin, dir }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn domain() -> Domain {
        Domain::new(Vec3::new(1.0, -2.0, 0.0), Vec3::new(3.0, 2.0, 2.0), 0.1)
    }

    fn close(a: Vec3, b: Vec3, eps: f32) -> bool {
        (a - b).abs().max_element() <= eps
    }

    #[test]
    fn centre_pixel_ray_passes_through_the_domain_centre() {
        let d = domain();
        for projection in [Projection::Perspective, Projection::Orthographic] {
            for (az, el) in [
                (0.0, 0.0),
                (37.0, 21.0),
                (200.0, -60.0),
                (10.0, 90.0),
                (0.0, -90.0),
            ] {
                let cam = Camera {
                    azimuth_deg: az,
                    elevation_deg: el,
                    projection,
                    ..Camera::default()
                };
                // Odd size: the centre pixel's centre is the image centre.
                let view = cam.view(&d, 33, 17);
                let r = view.pixel_ray(16, 8);
                // Distance from the centre to the ray line.
                let to_c = d.center() - r.origin;
                let miss = (to_c - r.dir * to_c.dot(r.dir)).length();
                assert!(miss < 1e-5, "{projection:?} az {az} el {el}: {miss}");
                assert!(to_c.dot(r.dir) > 0.0, "centre is in front");
                assert!(r.dir.is_finite() && (r.dir.length() - 1.0).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn orbit_positions_at_known_angles() {
        let d = domain();
        let r = d.radius();
        let c = d.center();
        let at = |az: f32, el: f32| {
            Camera {
                azimuth_deg: az,
                elevation_deg: el,
                distance: 2.0,
                ..Camera::default()
            }
            .view(&d, 8, 8)
        };
        let v = at(0.0, 0.0);
        assert!(close(v.eye, c + Vec3::X * 2.0 * r, 1e-5));
        assert!(close(v.forward, -Vec3::X, 1e-6) && close(v.up, Vec3::Z, 1e-6));
        assert!(close(v.right, Vec3::Y, 1e-6));
        let v = at(90.0, 0.0);
        assert!(close(v.eye, c + Vec3::Y * 2.0 * r, 1e-5));
        assert!(close(v.right, -Vec3::X, 1e-6));
        let v = at(180.0, 45.0);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        assert!(close(v.eye, c + Vec3::new(-s, 0.0, s) * 2.0 * r, 1e-5));
        // The poles: a stable, orthonormal basis, no NaN.
        for el in [90.0, -90.0] {
            let v = at(0.0, el);
            assert!(close(v.eye, c + Vec3::Z * el.signum() * 2.0 * r, 1e-5));
            assert!(close(v.right, Vec3::Y, 1e-6));
            assert!(v.up.is_finite() && (v.up.length() - 1.0).abs() < 1e-6);
            assert!(v.up.dot(v.forward).abs() < 1e-6 && v.right.dot(v.forward).abs() < 1e-6);
        }
    }

    #[test]
    fn roll_turns_the_image_about_the_view_direction() {
        let d = domain();
        let base = Camera::default().view(&d, 8, 8);
        let rolled = Camera {
            roll_deg: 180.0,
            ..Camera::default()
        }
        .view(&d, 8, 8);
        assert!(close(rolled.up, -base.up, 1e-6) && close(rolled.right, -base.right, 1e-6));
        assert!(close(rolled.forward, base.forward, 1e-7));
        let quarter = Camera {
            roll_deg: 90.0,
            ..Camera::default()
        }
        .view(&d, 8, 8);
        assert!(close(quarter.right, base.up, 1e-6) && close(quarter.up, -base.right, 1e-6));
    }

    #[test]
    fn image_orientation_and_orthographic_extent() {
        let d = domain();
        let cam = Camera {
            projection: Projection::Orthographic,
            azimuth_deg: 0.0,
            elevation_deg: 0.0,
            ..Camera::default()
        };
        let v = cam.view(&d, 10, 10);
        // Top edge of the image is at +half_height along up (+z), rays parallel.
        let top = v.ray_through(5.0, 0.0);
        let bottom = v.ray_through(5.0, 10.0);
        assert!((top.origin.z - d.center().z - v.half_height).abs() < 1e-5);
        assert!((bottom.origin.z - d.center().z + v.half_height).abs() < 1e-5);
        assert_eq!(top.dir, bottom.dir);
        let expected = cam.distance * d.radius() * (20f32).to_radians().tan();
        assert!((v.half_height - expected).abs() < 1e-5);
        // Perspective: the top edge ray makes half the fov with the forward axis.
        let p = Camera {
            projection: Projection::Perspective,
            ..cam
        }
        .view(&d, 10, 10);
        let angle = p
            .ray_through(5.0, 0.0)
            .dir
            .dot(p.forward)
            .acos()
            .to_degrees();
        assert!((angle - 20.0).abs() < 1e-3);
    }
}
