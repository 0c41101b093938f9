//! A method of the study: a filter on a lattice, with the gradient it shades with.

use crate::lattice::Lattice;
use crate::recon::{FilterKind, GradientMethod};

/// One reconstruction method of the study: a filter on a lattice, with the gradient the study
/// shades with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Method {
    pub lattice: Lattice,
    pub filter: FilterKind,
    pub gradient: GradientMethod,
}

impl Method {
    /// Every filter on every lattice (without `analytic`, the ground truth), in the order of
    /// [`Lattice::ALL`] and [`FilterKind::ALL`].
    pub fn all() -> Vec<Method> {
        Lattice::ALL
            .into_iter()
            .flat_map(|lattice| {
                FilterKind::ALL
                    .into_iter()
                    .filter(move |f| f.supports(lattice) && *f != FilterKind::Analytic)
                    .map(move |filter| Method::new(lattice, filter))
            })
            .collect()
    }

    /// `filter` on `lattice`; nearest neighbour shades with central differences (its own
    /// derivative is zero), every other filter with its analytic derivative.
    pub fn new(lattice: Lattice, filter: FilterKind) -> Method {
        let gradient = if filter == FilterKind::Nearest {
            GradientMethod::Central
        } else {
            GradientMethod::Filter
        };
        Method {
            lattice,
            filter,
            gradient,
        }
    }

    /// A label such as `BCC DC-spline`.
    pub fn label(&self) -> String {
        let f = match self.filter {
            FilterKind::Nearest => "nearest",
            FilterKind::Trilinear => "trilinear",
            FilterKind::Tricubic => "tricubic",
            FilterKind::DcSpline => "DC-spline",
            FilterKind::BoxSpline => "box spline",
            FilterKind::Analytic => "analytic",
        };
        format!("{} {f}", self.lattice.to_string().to_uppercase())
    }
}
