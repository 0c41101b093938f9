//! Reconstruction filters: from lattice samples to a continuous field (RECONSTRUCTION.md §2–§5).
//!
//! Every filter implements [`Field`]: the reconstructed value at a world point, and the filter's
//! own analytic derivative. Each is a plain scalar reference, tested against the mathematics
//! (interpolation at lattice points, exact reproduction of linear functions, continuity,
//! convergence order on Marschner–Lobb); faster versions are tested equal to these.
//!
//! The renderer sees a [`Sampler`]: a field plus a gradient method, chosen by the scene
//! ([`GradientMethod`]):
//! * [`GradientMethod::Filter`] — the filter's analytic derivative;
//! * [`GradientMethod::Central`] — central differences of the *reconstructed* field at
//!   `p ± δ e_k` with `δ` the CC-equivalent spacing (6 extra reconstructions);
//! * [`GradientMethod::Precomputed`] — a gradient estimated on the lattice itself (CC central
//!   differences, BCC 8-neighbour, FCC 12-neighbour, §5.2) and reconstructed with the same filter.

/// Implements [`Field`] for a filter type with `eval(p) -> (f32, Vec3)` (scalar value and
/// gradient) and `eval8::<GRAD, K>(p) -> (F8, P8)` (the 8-lane kernel for storage kind `K`, read
/// from the filter's `g8` grid).
macro_rules! field_from_eval {
    ($t:ident) => {
        impl $crate::recon::Field for $t<'_> {
            #[inline]
            fn value(&self, p: glam::Vec3) -> f32 {
                self.eval(p).0
            }
            #[inline]
            fn value_gradient(&self, p: glam::Vec3) -> (f32, glam::Vec3) {
                self.eval(p)
            }
            #[inline]
            fn value8(&self, p: &$crate::recon::simd::P8) -> $crate::recon::simd::F8 {
                $crate::recon::grid::by_kind!(self.g8.kind(), K => self.eval8::<false, K>(p).0)
            }
            #[inline]
            fn value_gradient8(
                &self,
                p: &$crate::recon::simd::P8,
            ) -> ($crate::recon::simd::F8, $crate::recon::simd::P8) {
                $crate::recon::grid::by_kind!(self.g8.kind(), K => self.eval8::<true, K>(p))
            }
        }
    };
}
pub(crate) use field_from_eval;

pub mod analytic;
pub mod box_spline;
pub mod build;
pub mod cubic;
pub mod dc_spline;
pub mod grid;
pub mod nearest;
pub mod simd;
pub mod trilinear;

use std::fmt;
use std::str::FromStr;

use glam::Vec3;

use crate::lattice::Lattice;
use simd::{F8, P8};

/// A reconstructed scalar field.
pub trait Field: Sync {
    /// Value at world point `p`.
    fn value(&self, p: Vec3) -> f32;
    /// Value and the filter's analytic gradient at `p` (zero for nearest neighbour).
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3);
    /// Values at 8 points (SIMD kernels override the lane-by-lane default).
    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        simd::lanewise(p, |q| self.value(q))
    }
    /// Values and analytic gradients at 8 points.
    #[inline]
    fn value_gradient8(&self, p: &P8) -> (F8, P8) {
        let r = p.points().map(|q| self.value_gradient(q));
        (F8::new(r.map(|v| v.0)), P8::from_points(&r.map(|v| v.1)))
    }
}

/// What the renderer samples: a value, and a gradient by whichever method the scene chose.
pub trait Sampler: Sync {
    /// Value at `p`.
    fn value(&self, p: Vec3) -> f32;
    /// Gradient at `p`.
    fn gradient(&self, p: Vec3) -> Vec3;
    /// Values at 8 points.
    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        simd::lanewise(p, |q| self.value(q))
    }
    /// Gradients at 8 points.
    #[inline]
    fn gradient8(&self, p: &P8) -> P8 {
        simd::lanewise3(p, |q| self.gradient(q))
    }
}

/// A field whose gradient is the filter's analytic derivative.
pub struct FilterGradient<F>(pub F);

impl<F: Field> Sampler for FilterGradient<F> {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        self.0.value(p)
    }
    #[inline]
    fn gradient(&self, p: Vec3) -> Vec3 {
        self.0.value_gradient(p).1
    }
    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        self.0.value8(p)
    }
    #[inline]
    fn gradient8(&self, p: &P8) -> P8 {
        self.0.value_gradient8(p).1
    }
}

/// A field whose gradient is the central difference of the reconstruction:
/// `g_k = (f(p + δe_k) − f(p − δe_k)) / 2δ`.
pub struct CentralDifferences<F> {
    pub field: F,
    pub delta: f32,
}

impl<F: Field> Sampler for CentralDifferences<F> {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        self.field.value(p)
    }
    #[inline]
    fn gradient(&self, p: Vec3) -> Vec3 {
        let d = self.delta;
        let f = |q: Vec3| self.field.value(q);
        Vec3::new(
            f(p + Vec3::X * d) - f(p - Vec3::X * d),
            f(p + Vec3::Y * d) - f(p - Vec3::Y * d),
            f(p + Vec3::Z * d) - f(p - Vec3::Z * d),
        ) / (2.0 * d)
    }
    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        self.field.value8(p)
    }
    #[inline]
    fn gradient8(&self, p: &P8) -> P8 {
        let d = F8::splat(self.delta);
        let f = |q: P8| self.field.value8(&q);
        // The same operation order as the scalar path: (f(+) − f(−)) / 2δ.
        let two_d = F8::splat(2.0 * self.delta);
        P8 {
            x: (f(P8 { x: p.x + d, ..*p }) - f(P8 { x: p.x - d, ..*p })) / two_d,
            y: (f(P8 { y: p.y + d, ..*p }) - f(P8 { y: p.y - d, ..*p })) / two_d,
            z: (f(P8 { z: p.z + d, ..*p }) - f(P8 { z: p.z - d, ..*p })) / two_d,
        }
    }
}

/// A field whose gradient components are three further fields: a gradient precomputed on the
/// lattice and reconstructed with the same filter as the value.
pub struct Precomputed<F> {
    pub value: F,
    pub components: [F; 3],
}

impl<F: Field> Sampler for Precomputed<F> {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        self.value.value(p)
    }
    #[inline]
    fn gradient(&self, p: Vec3) -> Vec3 {
        Vec3::new(
            self.components[0].value(p),
            self.components[1].value(p),
            self.components[2].value(p),
        )
    }
    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        self.value.value8(p)
    }
    #[inline]
    fn gradient8(&self, p: &P8) -> P8 {
        P8 {
            x: self.components[0].value8(p),
            y: self.components[1].value8(p),
            z: self.components[2].value8(p),
        }
    }
}

/// Reconstruction filters by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FilterKind {
    /// Voronoi-nearest sample (any lattice).
    Nearest,
    /// CC trilinear.
    Trilinear,
    /// CC tricubic Catmull-Rom (interpolating, C¹, order 3).
    Tricubic,
    /// BCC or FCC DC-spline (Domonkos & Csébfalvi 2010).
    DcSpline,
    /// BCC linear 4-direction box spline.
    BoxSpline,
    /// The exact synthetic signal (ground truth).
    Analytic,
}

impl FilterKind {
    /// Every filter name.
    pub const ALL: [FilterKind; 6] = [
        FilterKind::Nearest,
        FilterKind::Trilinear,
        FilterKind::Tricubic,
        FilterKind::DcSpline,
        FilterKind::BoxSpline,
        FilterKind::Analytic,
    ];

    /// Command-line name.
    pub fn name(self) -> &'static str {
        match self {
            FilterKind::Nearest => "nearest",
            FilterKind::Trilinear => "trilinear",
            FilterKind::Tricubic => "tricubic",
            FilterKind::DcSpline => "dc-spline",
            FilterKind::BoxSpline => "box-spline",
            FilterKind::Analytic => "analytic",
        }
    }

    /// Whether the filter exists on `lattice` (`analytic` needs a synthetic signal as well).
    pub fn supports(self, lattice: Lattice) -> bool {
        match self {
            FilterKind::Nearest | FilterKind::Analytic => true,
            FilterKind::Trilinear | FilterKind::Tricubic => lattice == Lattice::Cc,
            FilterKind::DcSpline => lattice != Lattice::Cc,
            FilterKind::BoxSpline => lattice == Lattice::Bcc,
        }
    }

    /// The filters available on `lattice`, by name.
    pub fn names_for(lattice: Lattice) -> Vec<&'static str> {
        FilterKind::ALL
            .iter()
            .filter(|f| f.supports(lattice))
            .map(|f| f.name())
            .collect()
    }

    /// The filter a scene gets when it names none: trilinear on CC, the DC-spline on BCC and FCC.
    pub fn default_for(lattice: Lattice) -> FilterKind {
        match lattice {
            Lattice::Cc => FilterKind::Trilinear,
            Lattice::Bcc | Lattice::Fcc => FilterKind::DcSpline,
        }
    }

    /// Approximation order (how fast the error falls with the spacing), for tests and reports.
    pub fn order(self) -> u32 {
        match self {
            FilterKind::Nearest => 1,
            FilterKind::Trilinear | FilterKind::DcSpline | FilterKind::BoxSpline => 2,
            FilterKind::Tricubic => 3,
            FilterKind::Analytic => u32::MAX,
        }
    }
}

impl fmt::Display for FilterKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for FilterKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        FilterKind::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown filter '{s}' (expected one of: {})",
                    FilterKind::ALL.map(|f| f.name()).join(", ")
                )
            })
    }
}

/// How gradients are computed (§5.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum GradientMethod {
    /// The filter's analytic derivative.
    #[default]
    Filter,
    /// Central differences of the reconstructed field.
    Central,
    /// Precomputed on the lattice, reconstructed with the filter.
    Precomputed,
}

impl GradientMethod {
    /// Name in scenes and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            GradientMethod::Filter => "filter",
            GradientMethod::Central => "central",
            GradientMethod::Precomputed => "precomputed",
        }
    }
}

impl FromStr for GradientMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "filter" | "analytic" => Ok(GradientMethod::Filter),
            "central" => Ok(GradientMethod::Central),
            "precomputed" => Ok(GradientMethod::Precomputed),
            _ => Err(format!(
                "unknown gradient method '{s}' (expected filter, central or precomputed)"
            )),
        }
    }
}
