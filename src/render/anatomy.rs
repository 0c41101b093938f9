//! Views and slices in patient terms, for volumes with a patient frame (RAS+,
//! [`crate::volume::frame::Space`]): the six standard views of a 3D render, the three
//! anatomical slice planes with their display convention, and the orientation letters of an
//! image's edges.
//!
//! **Views** (`--view`, as 3D Slicer's view buttons): the eye sits on the named side of the
//! patient, the image's up is superior, or anterior for the views from above and below. With
//! the orbit camera's conventions ([`super::camera`]: `w = (cos θ cos φ, cos θ sin φ, sin θ)`,
//! `right = (−sin φ, cos φ, 0)`), they are fixed angles:
//!
//! | view | eye `w` | φ | θ | screen right | screen up |
//! |---|---|---|---|---|---|
//! | anterior | `+A` | 90° | 0 | L | S |
//! | posterior | `−A` | −90° | 0 | R | S |
//! | left | `−R` | 180° | 0 | P | S |
//! | right | `+R` | 0 | 0 | A | S |
//! | superior | `+S` | −90° | 90° | R | A |
//! | inferior | `−S` | 90° | −90° | L | A |
//!
//! **Slices** are drawn in the **radiological** convention, as DICOM viewers, Slicer and
//! Horos draw them: an axial slice is seen from the feet (patient right on the screen's left,
//! anterior up), a coronal slice from the front (patient right on the left, superior up), a
//! sagittal slice from the patient's left (anterior on the screen's left, superior up).
//! `--neurological` mirrors left and right: axial seen from above, coronal from behind; a
//! sagittal slice has no left-right axis in its plane and is drawn the same way in both.
//! A plane normal to a volume axis (`--slice x|y|z`) is drawn as the anatomical plane its world
//! normal is nearest to, facing it head-on, with that plane's up projected onto it.
//!
//! **Labels**: each edge of the image is named by the anatomical direction it points to,
//! [`letters`] of the world vector (one letter on an aligned view, two or three on an oblique
//! one), as the corner letters of a DICOM viewer.

use glam::Vec3;

use super::Domain;
use super::camera::{self, Camera};
use crate::volume::frame;

crate::named_enum! {
    /// A standard view of a volume with a patient frame.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum View("view") {
        Anterior = "anterior" | "a" => "from the front, superior up",
        Posterior = "posterior" | "p" => "from behind, superior up",
        Left = "left" | "l" => "from the patient's left, superior up",
        Right = "right" | "r" => "from the patient's right, superior up",
        Superior = "superior" | "s" => "from above, anterior up",
        Inferior = "inferior" | "i" => "from below, anterior up",
    }
}

impl View {
    /// Azimuth, elevation and roll of the view (degrees; the module documentation's table).
    pub fn angles(self) -> [f32; 3] {
        match self {
            View::Anterior => [90.0, 0.0, 0.0],
            View::Posterior => [-90.0, 0.0, 0.0],
            View::Left => [180.0, 0.0, 0.0],
            View::Right => [0.0, 0.0, 0.0],
            View::Superior => [-90.0, 90.0, 0.0],
            View::Inferior => [90.0, -90.0, 0.0],
        }
    }
}

crate::named_enum! {
    /// An anatomical slice plane.
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Plane("plane") {
        Axial = "axial" | "transverse" => "normal to superior",
        Coronal = "coronal" | "frontal" => "normal to anterior",
        Sagittal = "sagittal" => "normal to the patient's right",
    }
}

impl Plane {
    /// The plane's world normal (RAS+): `S`, `A` or `R`.
    pub fn normal(self) -> Vec3 {
        match self {
            Plane::Axial => Vec3::Z,
            Plane::Coronal => Vec3::Y,
            Plane::Sagittal => Vec3::X,
        }
    }

    /// The anatomical plane a world normal is nearest to (its largest component).
    pub fn nearest(n: Vec3) -> Plane {
        let a = n.abs();
        if a.z >= a.x && a.z >= a.y {
            Plane::Axial
        } else if a.y >= a.x {
            Plane::Coronal
        } else {
            Plane::Sagittal
        }
    }

    /// Where the viewer stands (world direction from the plane toward the eye) and the image's
    /// up, in the radiological convention or, with `neurological`, mirrored (module
    /// documentation).
    pub fn eye_and_up(self, neurological: bool) -> (Vec3, Vec3) {
        let mirror = if neurological { -1.0 } else { 1.0 };
        match self {
            Plane::Axial => (-Vec3::Z * mirror, Vec3::Y),
            Plane::Coronal => (Vec3::Y * mirror, Vec3::Z),
            Plane::Sagittal => (-Vec3::X, Vec3::Z),
        }
    }
}

/// The camera that shows the plane with normal `normal` (the volume's axes) of `domain` as its
/// anatomical plane is drawn: head-on, from the side [`Plane::eye_and_up`] names, with that
/// plane's up projected onto the slice; the field of view fits the box.
pub fn slice_camera(normal: Vec3, domain: &Domain, neurological: bool) -> Camera {
    let n = domain.frame * normal;
    let plane = Plane::nearest(n);
    let (eye, up) = plane.eye_and_up(neurological);
    let toward = if n.dot(eye) >= 0.0 { n } else { -n };
    camera::facing_with(toward, up, domain)
        .or_else(|| camera::facing_with(toward, eye.cross(up), domain))
        .unwrap_or_else(|| camera::facing(normal, domain))
}

/// The world direction of the volume axis that a plane normal `normal` (volume axes) of
/// `domain` is along, and one sample spacing along it: how far a slice moves per step
/// ([`spacing_along`]).
pub fn world_normal(normal: Vec3, domain: &Domain) -> Vec3 {
    domain.frame * normal
}

/// One sample spacing along the unit direction `n` (volume axes) of a grid with per-axis
/// `spacing`: the distance between neighbouring planes of samples normal to `n` when `n` is
/// an axis, and for an oblique `n` the spacing of the projection `1/√(Σ (nₐ/hₐ)²)`, the step
/// at which the plane crosses one sample layer along each axis in proportion.
pub fn spacing_along(n: Vec3, spacing: [f64; 3]) -> f32 {
    let s: f64 = (0..3)
        .map(|a| (n[a] as f64 / spacing[a]).powi(2))
        .sum::<f64>();
    if s > 0.0 {
        (1.0 / s.sqrt()) as f32
    } else {
        1.0
    }
}

/// The letters of the four image edges `[left, right, top, bottom]` for a camera's screen
/// `right` and `up` given in the volume's axes ([`camera::View`]), turned into the world by the
/// domain frame.
pub fn edge_letters(right: Vec3, up: Vec3, domain: &Domain) -> [String; 4] {
    let w = |v: Vec3| {
        let v = domain.frame * v;
        frame::letters([v.x as f64, v.y as f64, v.z as f64])
    };
    [w(-right), w(right), w(up), w(-up)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn domain(frame: frame::Axes) -> Domain {
        Domain::new(Vec3::ZERO, Vec3::new(4.0, 3.0, 2.0), 1.0).with_frame(frame)
    }

    fn edges(c: &Camera, d: &Domain) -> [String; 4] {
        let v = c.view(d, 64, 64);
        edge_letters(v.right, v.up, d)
    }

    #[test]
    fn views_put_their_side_toward_the_eye_and_superior_up() {
        let d = domain(frame::IDENTITY);
        let want = [
            (View::Anterior, ["R", "L", "S", "I"]),
            (View::Posterior, ["L", "R", "S", "I"]),
            (View::Left, ["A", "P", "S", "I"]),
            (View::Right, ["P", "A", "S", "I"]),
            (View::Superior, ["L", "R", "A", "P"]),
            (View::Inferior, ["R", "L", "A", "P"]),
        ];
        for (view, letters) in want {
            let [azimuth_deg, elevation_deg, roll_deg] = view.angles();
            let c = Camera {
                azimuth_deg,
                elevation_deg,
                roll_deg,
                ..Camera::default()
            };
            assert_eq!(edges(&c, &d), letters.map(String::from), "{view:?}");
        }
    }

    #[test]
    fn slices_are_radiological_unless_neurological() {
        // A DICOM axial series in RAS+: rows toward the left, columns posterior.
        let lps_axial = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]];
        for f in [frame::IDENTITY, lps_axial] {
            let d = domain(f);
            let axial = slice_camera(Vec3::Z, &d, false);
            assert_eq!(edges(&axial, &d), ["R", "L", "A", "P"].map(String::from));
            let neuro = slice_camera(Vec3::Z, &d, true);
            assert_eq!(edges(&neuro, &d), ["L", "R", "A", "P"].map(String::from));
            let coronal = slice_camera(Vec3::Y, &d, false);
            assert_eq!(edges(&coronal, &d), ["R", "L", "S", "I"].map(String::from));
            let sagittal = slice_camera(Vec3::X, &d, false);
            assert_eq!(edges(&sagittal, &d), ["A", "P", "S", "I"].map(String::from));
            // head-on: the view looks along the plane normal
            let v = axial.view(&d, 8, 8);
            assert!(v.forward.cross(Vec3::Z).length() < 1e-5, "{:?}", v.forward);
        }
    }

    #[test]
    fn an_oblique_axis_is_shown_as_its_nearest_plane_with_two_letter_edges() {
        let (s, c) = 30f64.to_radians().sin_cos();
        let f = [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]];
        let d = domain(f);
        let cam = slice_camera(Vec3::Z, &d, false);
        let [l, r, t, b] = edges(&cam, &d);
        assert_eq!((l.as_str(), r.as_str()), ("R", "L"));
        assert_eq!((t.as_str(), b.as_str()), ("A", "P"));
        // a sagittal-ish x axis 30° off: head-on along it, edges name both directions
        let cam = slice_camera(Vec3::Y, &d, false);
        let v = cam.view(&d, 8, 8);
        assert!(v.forward.cross(Vec3::Y).length() < 1e-5);
        assert_eq!(
            edges(&cam, &d),
            ["RA", "LP", "S", "I"].map(String::from),
            "the y axis points 30° from anterior toward the left"
        );
    }

    #[test]
    fn the_step_along_a_normal_is_one_sample_spacing() {
        assert_eq!(spacing_along(Vec3::Z, [0.5, 0.5, 2.5]), 2.5);
        assert_eq!(spacing_along(Vec3::X, [0.5, 0.5, 2.5]), 0.5);
        let d = spacing_along(Vec3::new(1.0, 1.0, 0.0).normalize(), [1.0, 1.0, 1.0]);
        assert!((d - 1.0).abs() < 1e-6, "{d}");
    }
}
