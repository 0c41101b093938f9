//! `bravais convert`: a volume resampled to another lattice or sample count, ready to write.
//!
//! [`convert`] picks the target count (explicit, a ratio, or the equal-quality count of
//! [`resample::equal_quality_samples`]), low-passes the source when asked
//! ([`resample::Prefilter`]), reconstructs it with a filter of the source lattice (default: the
//! most accurate interpolating one, tricubic Catmull–Rom on CC and the DC-spline on BCC/FCC) at
//! every target point ([`resample::resample`]), and stores the values in the source's voxel type
//! (rounded and clamped for integer types) or the one asked for. With `report`, the written
//! samples are read back as a volume and compared with the source at every source sample
//! ([`resample::round_trip`]).

use std::time::Instant;

use serde::Serialize;

use crate::lattice::Lattice;
use crate::prepare::resample::{self, Grid, Prefilter, ResampleError, RoundTrip};
use crate::recon::FilterKind;
use crate::volume::io::{Frames, IoError, LoadOptions, RawVolume};
use crate::volume::{Layout, Normalize, RawSamples, Volume, VoxelType};

/// What to convert to.
#[derive(Clone, Debug, Default)]
pub struct ConvertOptions {
    /// Target lattice (default: the source's).
    pub lattice: Option<Lattice>,
    /// Target sample count (exclusive with `ratio`).
    pub samples: Option<usize>,
    /// Target count as a multiple of the source's.
    pub ratio: Option<f64>,
    /// Reconstruction filter on the source lattice.
    pub filter: Option<FilterKind>,
    /// Low-pass before resampling.
    pub prefilter: Prefilter,
    /// Storage scheme of the written BCC/FCC volume (default: the lattice's measured default).
    pub layout: Option<Layout>,
    /// Voxel type written (default: the source's).
    pub voxel_type: Option<VoxelType>,
    /// Measure the round-trip error.
    pub report: bool,
}

/// Errors of a conversion.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    #[error("{0}")]
    Options(String),
    #[error(transparent)]
    Resample(#[from] ResampleError),
    #[error(transparent)]
    Io(#[from] IoError),
}

/// What a conversion did.
#[derive(Clone, Debug, Serialize)]
pub struct ConvertReport {
    pub from_lattice: Lattice,
    pub from_samples: usize,
    pub to_lattice: Lattice,
    pub to_samples: usize,
    pub dims: [usize; 3],
    pub coset_spacing: f64,
    /// The resampling filter's name.
    pub filter: &'static str,
    /// Gaussian prefilter width (world units; 0 = none).
    pub prefilter_sigma: f64,
    pub layout: Layout,
    pub voxel_type: VoxelType,
    pub seconds: f64,
    /// Round trip: RMSE and max error in raw units, and the source's data range.
    pub round_trip: Option<RoundTrip>,
    /// The filter the round trip reconstructs the converted volume with.
    pub round_trip_filter: Option<&'static str>,
}

/// The default resampling filter of a lattice: the most accurate one in the filter table
/// ([`FilterKind::most_accurate`]: tricubic on CC, the DC-spline on BCC and FCC).
pub fn default_filter(lattice: Lattice) -> FilterKind {
    FilterKind::most_accurate(lattice)
}

/// The target grid `opts` asks for from `src`.
///
/// A volume with no data ([`Volume::no_data`]) is refused: the resampling filters and the
/// Gaussian prefilter would spread every NaN over their support.
pub fn plan(src: &Volume, opts: &ConvertOptions) -> Result<Grid, ConvertError> {
    if src.no_data() > 0 {
        return Err(ConvertError::Options(format!(
            "the volume has {} samples without data (NaN or infinite), which resampling would spread; replace them with --non-finite zero|min|max|VALUE",
            src.no_data()
        )));
    }
    let to = opts.lattice.unwrap_or(src.lattice());
    let n = src.sample_count();
    let samples = match (opts.samples, opts.ratio) {
        (Some(_), Some(_)) => {
            return Err(ConvertError::Options(
                "give --samples or --ratio, not both".into(),
            ));
        }
        (Some(s), None) => s,
        (None, Some(r)) if r.is_finite() && r > 0.0 => (n as f64 * r).round() as usize,
        (None, Some(r)) => {
            return Err(ConvertError::Options(format!(
                "--ratio {r} must be a positive number"
            )));
        }
        (None, None) => resample::equal_quality_samples(src.lattice(), to, n),
    };
    Ok(resample::target_grid(src, to, samples)?)
}

/// Stores normalised values of `src`'s range as `ty` (rounded and clamped for integers).
fn store(values: Vec<f32>, src: &Volume, ty: VoxelType) -> RawSamples {
    let raw = |v: f32| src.to_raw(v as f64);
    macro_rules! int {
        ($t:ty, $variant:ident) => {
            RawSamples::$variant(
                values
                    .iter()
                    .map(|&v| raw(v).round().clamp(<$t>::MIN as f64, <$t>::MAX as f64) as $t)
                    .collect(),
            )
        };
    }
    match ty {
        VoxelType::U8 => int!(u8, U8),
        VoxelType::I8 => int!(i8, I8),
        VoxelType::U16 => int!(u16, U16),
        VoxelType::I16 => int!(i16, I16),
        VoxelType::U32 => int!(u32, U32),
        VoxelType::I32 => int!(i32, I32),
        VoxelType::F32 => RawSamples::F32(values.iter().map(|&v| raw(v) as f32).collect()),
        VoxelType::F64 => RawSamples::F64(values.iter().map(|&v| raw(v)).collect()),
    }
}

/// Converts `src` as `opts` says; `progress(done)` is called as samples are finished (out of
/// [`Grid::samples`] of [`plan`]). Returns the volume to write (samples in file order of its
/// layout) and what was done.
pub fn convert(
    src: &Volume,
    opts: &ConvertOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(RawVolume, ConvertReport), ConvertError> {
    let t0 = Instant::now();
    let grid = plan(src, opts)?;
    let filter = opts.filter.unwrap_or(default_filter(src.lattice()));
    crate::recon::build::check(filter, src.lattice(), false).map_err(ResampleError::from)?;
    let sigma = opts.prefilter.sigma(src, &grid);
    let smoothed;
    let source = if sigma > 0.0 {
        smoothed = resample::gaussian(src, sigma);
        &smoothed
    } else {
        src
    };
    let values = resample::resample(source, &grid, filter, progress)?;
    let ty = opts.voxel_type.unwrap_or(src.voxel_type());
    let layout = if grid.lattice == Lattice::Cc {
        Layout::Separate
    } else {
        opts.layout.unwrap_or(Layout::default_for(grid.lattice))
    };
    let mut samples = store(values, src, ty);
    if layout == Layout::Interleaved {
        samples = samples.interleaved(grid.lattice.cosets());
    }
    let out = RawVolume {
        lattice: grid.lattice,
        layout,
        dims: grid.dims,
        spacing: [grid.h; 3],
        origin: grid.origin,
        direction: src.frame(),
        samples,
        frames: Frames::ONE,
    };
    let (round_trip, round_trip_filter) = if opts.report {
        let back = out.clone().into_volume(
            std::path::Path::new("converted volume"),
            &LoadOptions {
                normalize: Normalize::DataRange,
                ..LoadOptions::default()
            },
        )?;
        let f = default_filter(grid.lattice);
        (Some(resample::round_trip(src, &back, f)?), Some(f.name()))
    } else {
        (None, None)
    };
    let report = ConvertReport {
        from_lattice: src.lattice(),
        from_samples: src.sample_count(),
        to_lattice: grid.lattice,
        to_samples: grid.samples(),
        dims: grid.dims,
        coset_spacing: grid.h,
        filter: filter.name(),
        prefilter_sigma: sigma,
        layout,
        voxel_type: ty,
        seconds: t0.elapsed().as_secs_f64(),
        round_trip,
        round_trip_filter,
    };
    Ok((out, report))
}
