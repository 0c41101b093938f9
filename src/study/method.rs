//! A method of the study: a filter on a lattice, with the gradient it shades with.

use crate::lattice::Lattice;
use crate::recon::{Derivative, FilterKind, GradientMethod};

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
    /// [`Lattice::ALL`] and the filter table.
    pub fn all() -> Vec<Method> {
        Lattice::ALL
            .into_iter()
            .flat_map(|lattice| {
                FilterKind::on_lattice(lattice).map(move |filter| Method::new(lattice, filter))
            })
            .collect()
    }

    /// `filter` on `lattice`; a filter whose own derivative is zero (nearest neighbour) shades
    /// with central differences, every other filter with its analytic derivative.
    pub fn new(lattice: Lattice, filter: FilterKind) -> Method {
        let gradient = if filter.def().derivative == Derivative::Zero {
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

    /// A label such as `BCC DC-spline` (the lattice, and the filter's label in the table).
    pub fn label(&self) -> String {
        format!(
            "{} {}",
            self.lattice.to_string().to_uppercase(),
            self.filter.label()
        )
    }
}
