//! From a scene's choices (volume, filter, gradient method) to one monomorphised [`Sampler`].
//!
//! The renderer and the accuracy probe are generic over the sampler, so each combination of
//! filter and gradient method compiles to its own loop with no per-sample dispatch; this module
//! is the one `match` that picks the combination and hands it to a [`SamplerVisitor`].

use crate::lattice::Lattice;
use crate::volume::Volume;
use crate::volume::records::Records;
use crate::volume::synth::Signal;

use super::{FilterKind, GradientMethod, Sampler};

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
    #[error(
        "the volume holds coefficients of '{spline}', which is no prefiltered spline on the {lattice} lattice here (those are: {}); convert the original samples again",
        FilterKind::all().filter(|f| f.supports(*.lattice) && f.def().prefilter.is_some()).map(|f| f.name()).collect::<Vec<_>>().join(", ")
    )]
    UnknownCoefficients { spline: String, lattice: Lattice },
    #[error(
        "the volume holds {spline} coefficients (bravais convert --prefilter {spline}), not samples: only filter '{spline}' reconstructs it, not '{filter}'"
    )]
    CoefficientsOfAnother {
        spline: FilterKind,
        filter: FilterKind,
    },
    #[error(
        "the volume holds {spline} coefficients, from which gradients cannot be precomputed on the lattice; use gradient 'filter' or 'central'"
    )]
    PrecomputedOnCoefficients { spline: FilterKind },
}

/// Checks that `filter` can be built on `lattice` (and has a signal when it is `analytic`).
pub fn check(filter: FilterKind, lattice: Lattice, has_signal: bool) -> Result<(), ReconError> {
    if !filter.supports(lattice) {
        return Err(ReconError::NotOnLattice { filter, lattice });
    }
    if filter.def().needs_signal && !has_signal {
        return Err(ReconError::AnalyticNeedsSignal);
    }
    Ok(())
}

/// The spline whose coefficients `volume` holds, when it holds coefficients rather than samples
/// (`bravais convert --prefilter`; [`Volume::coefficients_of`]): a prefiltered filter of its
/// lattice, or an error naming those there are.
pub fn coefficients_spline(volume: &Volume) -> Result<Option<FilterKind>, ReconError> {
    let Some(name) = volume.coefficients_of() else {
        return Ok(None);
    };
    match crate::named::parse::<FilterKind>(name) {
        Ok(f) if f.supports(volume.lattice()) && f.def().prefilter.is_some() => Ok(Some(f)),
        _ => Err(ReconError::UnknownCoefficients {
            spline: name.to_string(),
            lattice: volume.lattice(),
        }),
    }
}

/// Checks that `filter`, with gradients by `gradient`, can reconstruct `volume`: a volume of
/// spline coefficients only with that spline (any other filter would read coefficients as
/// samples: a silently wrong image), and without precomputed gradients (differences of
/// coefficients on the lattice are not gradient samples).
pub fn check_volume(
    filter: FilterKind,
    gradient: GradientMethod,
    volume: &Volume,
) -> Result<(), ReconError> {
    match coefficients_spline(volume)? {
        Some(spline) if spline != filter => {
            Err(ReconError::CoefficientsOfAnother { spline, filter })
        }
        Some(spline) if gradient == GradientMethod::Precomputed => {
            Err(ReconError::PrecomputedOnCoefficients { spline })
        }
        _ => Ok(()),
    }
}

/// The inputs of a reconstruction.
pub struct Inputs<'a> {
    /// The sampled volume.
    pub volume: &'a Volume,
    /// The exact signal, when the volume is synthetic.
    pub signal: Option<Signal>,
    /// Precomputed gradient components (needed for [`GradientMethod::Precomputed`]).
    pub gradients: Option<&'a [Volume; 3]>,
    /// Voxel records of the volume and its precomputed gradients: the trilinear sampler with
    /// precomputed gradients reads these instead of four arrays.
    pub records: Option<&'a Records>,
    /// The spline coefficients of the volume for the filter dispatched, when it prefilters
    /// ([`FilterDef::prefilter`](super::FilterDef)); with precomputed gradients, `gradients`
    /// must then hold the coefficients of the gradient components. Without them, `dispatch`
    /// solves for them on every call.
    pub coefficients: Option<&'a Volume>,
}

impl<'a> Inputs<'a> {
    /// The inputs of `volume` alone: no signal, gradients, records or coefficients.
    pub fn of(volume: &'a Volume) -> Inputs<'a> {
        Inputs {
            volume,
            signal: None,
            gradients: None,
            records: None,
            coefficients: None,
        }
    }
}

/// The sampler of field constructor `$make` (`fn(&Volume) -> impl Field`, on `$vol`, by default
/// the inputs' volume) under `$gradient`, handed to visitor `$v`: the filter's derivative,
/// central differences with step `$delta`, or the precomputed gradient components of `$inputs`
/// reconstructed with the same filter. With `erased` first, the visitor gets the sampler behind
/// a vtable ([`Erased`](super::sampler::Erased)): one copy of its loops for every filter so
/// built.
macro_rules! with_gradient {
    ($inputs:expr, $gradient:expr, $delta:expr, $v:expr, $make:path) => {
        $crate::recon::build::with_gradient!(
            @visit |s| $v.visit(s), $inputs, $gradient, $delta, $make, $inputs.volume)
    };
    (erased $inputs:expr, $gradient:expr, $delta:expr, $v:expr, $make:path, $vol:expr) => {
        $crate::recon::build::with_gradient!(
            @visit |s| $v.visit(&$crate::recon::sampler::Erased(s)),
            $inputs, $gradient, $delta, $make, $vol)
    };
    (@visit |$s:ident| $visit:expr, $inputs:expr, $gradient:expr, $delta:expr, $make:path,
     $vol:expr) => {{
        let vol: &$crate::volume::Volume = $vol;
        match $gradient {
            $crate::recon::GradientMethod::Filter => {
                let $s = &$crate::recon::FilterGradient($make(vol));
                $visit
            }
            $crate::recon::GradientMethod::Central => {
                let $s = &$crate::recon::CentralDifferences {
                    field: $make(vol),
                    delta: $delta,
                };
                $visit
            }
            $crate::recon::GradientMethod::Precomputed => {
                let g = $inputs
                    .gradients
                    .expect("precomputed gradients requested but not computed");
                let $s = &$crate::recon::Precomputed {
                    value: $make(vol),
                    components: [$make(&g[0]), $make(&g[1]), $make(&g[2])],
                };
                $visit
            }
        }
    }};
}
pub(crate) use with_gradient;

pub use super::dispatch;
