//! From a scene's choices (volume, filter, gradient method) to one monomorphised [`Sampler`].
//!
//! The renderer and the accuracy probe are generic over the sampler, so each combination of
//! filter and gradient method compiles to its own loop with no per-sample dispatch; this module
//! is the one `match` that picks the combination and hands it to a [`SamplerVisitor`].

use crate::lattice::Lattice;
use crate::volume::Volume;
use crate::volume::synth::Signal;

use super::analytic::Analytic;
use super::box_spline::BccBoxSpline;
use super::cubic::Tricubic;
use super::dc_spline::{BccDcSpline, FccDcSpline};
use super::nearest::Nearest;
use super::trilinear::Trilinear;
use super::{CentralDifferences, FilterGradient, FilterKind, GradientMethod, Precomputed, Sampler};

/// Work to run with a concrete sampler type.
pub trait SamplerVisitor {
    /// What the work returns.
    type Output;
    /// Runs the work with sampler `s`.
    fn visit<S: Sampler>(self, s: &S) -> Self::Output;
}

/// A filter that cannot be built for the given input.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ReconError {
    #[error("filter '{filter}' does not exist on the {lattice} lattice; available on {lattice}: {}", FilterKind::names_for(*.lattice).join(", "))]
    NotOnLattice {
        filter: FilterKind,
        lattice: Lattice,
    },
    #[error(
        "filter 'analytic' needs a synthetic signal (--signal ml|sphere|ramp), not a volume file"
    )]
    AnalyticNeedsSignal,
}

/// Checks that `filter` can be built on `lattice` (and has a signal when it is `analytic`).
pub fn check(filter: FilterKind, lattice: Lattice, has_signal: bool) -> Result<(), ReconError> {
    if !filter.supports(lattice) {
        return Err(ReconError::NotOnLattice { filter, lattice });
    }
    if filter == FilterKind::Analytic && !has_signal {
        return Err(ReconError::AnalyticNeedsSignal);
    }
    Ok(())
}

/// The inputs of a reconstruction.
pub struct Inputs<'a> {
    /// The sampled volume.
    pub volume: &'a Volume,
    /// The exact signal, when the volume is synthetic.
    pub signal: Option<Signal>,
    /// Precomputed gradient components (needed for [`GradientMethod::Precomputed`]).
    pub gradients: Option<&'a [Volume; 3]>,
}

/// Builds the sampler for `filter` and `gradient` and runs `v` with it.
///
/// The central-difference step is the volume's CC-equivalent spacing. For `analytic`, the
/// `filter` and `precomputed` gradient methods both give the exact gradient of the signal.
///
/// # Panics
/// If `gradient` is `Precomputed` and `inputs.gradients` is `None` (a caller bug).
pub fn dispatch<V: SamplerVisitor>(
    inputs: &Inputs<'_>,
    filter: FilterKind,
    gradient: GradientMethod,
    v: V,
) -> Result<V::Output, ReconError> {
    let vol = inputs.volume;
    check(filter, vol.lattice(), inputs.signal.is_some())?;
    let delta = vol.cc_equivalent_spacing() as f32;
    macro_rules! with_gradient {
        ($make:path) => {
            match gradient {
                GradientMethod::Filter => v.visit(&FilterGradient($make(vol))),
                GradientMethod::Central => v.visit(&CentralDifferences {
                    field: $make(vol),
                    delta,
                }),
                GradientMethod::Precomputed => {
                    let g = inputs
                        .gradients
                        .expect("precomputed gradients requested but not computed");
                    v.visit(&Precomputed {
                        value: $make(vol),
                        components: [$make(&g[0]), $make(&g[1]), $make(&g[2])],
                    })
                }
            }
        };
    }
    Ok(match filter {
        FilterKind::Nearest => with_gradient!(Nearest::new),
        FilterKind::Trilinear => with_gradient!(Trilinear::new),
        FilterKind::Tricubic => with_gradient!(Tricubic::new),
        FilterKind::DcSpline if vol.lattice() == Lattice::Bcc => with_gradient!(BccDcSpline::new),
        FilterKind::DcSpline => with_gradient!(FccDcSpline::new),
        FilterKind::BoxSpline => with_gradient!(BccBoxSpline::new),
        FilterKind::Analytic => {
            let field = Analytic(inputs.signal.expect("checked above"));
            match gradient {
                GradientMethod::Central => v.visit(&CentralDifferences { field, delta }),
                _ => v.visit(&FilterGradient(field)),
            }
        }
    })
}
