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
//!
//! With [`ConvertOptions::coefficients`], the resampled samples are then solved for the
//! coefficients of a prefiltered spline of the target lattice ([`prefilter::coefficients`],
//! RECONSTRUCTION.md §9) and those are written, as floats, with the spline's name and the
//! samples' range (see `volume/io/write.rs`): a renderer of that file skips the solve. A source
//! that holds coefficients is resampled with its spline.

use std::time::Instant;

use serde::Serialize;

use crate::lattice::Lattice;
use crate::prepare::resample::{self, Grid, Prefilter, ResampleError, RoundTrip};
use crate::recon::{FilterKind, GradientMethod, build, prefilter};
use crate::volume::io::{CoefficientsOf, Frames, IoError, LoadOptions, RawVolume};
use crate::volume::{Layout, Normalize, RawSamples, Volume, VolumeError, VoxelType};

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
    /// Write the coefficients of this prefiltered spline of the target lattice instead of
    /// samples.
    pub coefficients: Option<FilterKind>,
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
    #[error(transparent)]
    Volume(#[from] VolumeError),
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
    /// The spline whose coefficients were written, when they were.
    pub coefficients: Option<&'static str>,
    /// Their solve: wall time (s) and corrections of the iterative solve (0: exact).
    pub solve_seconds: Option<f64>,
    pub solve_iterations: Option<usize>,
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
    let source_spline = build::coefficients_spline(src).map_err(ResampleError::from)?;
    let filter = opts
        .filter
        .or(source_spline)
        .unwrap_or(default_filter(src.lattice()));
    build::check(filter, src.lattice(), false)
        .and_then(|()| build::check_volume(filter, GradientMethod::Filter, src))
        .map_err(ResampleError::from)?;
    let sigma = opts.prefilter.sigma(src, &grid);
    if let Some(s) = source_spline {
        if sigma > 0.0 {
            return Err(ConvertError::Options(format!(
                "the volume holds {s} coefficients, which a Gaussian low-pass would not smooth as samples; convert the original samples"
            )));
        }
        if opts.report {
            return Err(ConvertError::Options(format!(
                "the volume holds {s} coefficients, not samples to measure a round trip against; convert the original samples with --report"
            )));
        }
    }
    let ty = opts.voxel_type.unwrap_or(src.voxel_type());
    if let Some(spline) = opts.coefficients {
        if spline.def().prefilter.is_none() || !spline.supports(grid.lattice) {
            return Err(ConvertError::Options(format!(
                "--prefilter {spline}: not a prefiltered spline of the {} lattice; those are: {}",
                grid.lattice,
                prefiltered_names(grid.lattice)
            )));
        }
        if opts
            .voxel_type
            .is_some_and(|t| !matches!(t, VoxelType::F32 | VoxelType::F64))
        {
            return Err(ConvertError::Options(format!(
                "--prefilter {spline} writes coefficients, which integers would round and clamp (losing the spline's order); give --output-type f32 or f64, or leave it out"
            )));
        }
    }
    let smoothed;
    let source = if sigma > 0.0 {
        smoothed = resample::gaussian(src, sigma);
        &smoothed
    } else {
        src
    };
    let mut values = resample::resample(source, &grid, filter, progress)?;
    let mut ty = ty;
    let mut solve = None;
    if let Some(spline) = opts.coefficients {
        (values, solve) = coefficients(&grid, values, spline, src)?;
        if !matches!(ty, VoxelType::F64) {
            ty = VoxelType::F32;
        }
    }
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
        space: src.space(),
        units: src.units().map(str::to_string),
        windows: src.windows().to_vec(),
        samples,
        frames: Frames::ONE,
        coefficients: solve.as_ref().map(|s: &Solve| s.of.clone()),
        notes: Vec::new(),
    };
    let (round_trip, round_trip_filter) = if opts.report {
        let back = out.clone().into_volume(
            std::path::Path::new("converted volume"),
            &LoadOptions {
                normalize: Normalize::DataRange,
                ..LoadOptions::default()
            },
        )?;
        let f = opts.coefficients.unwrap_or(default_filter(grid.lattice));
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
        coefficients: opts.coefficients.map(FilterKind::name),
        solve_seconds: solve.as_ref().map(|s| s.seconds),
        solve_iterations: solve.as_ref().map(|s| s.iterations),
    };
    Ok((out, report))
}

/// The prefiltered splines of `lattice`, by name.
fn prefiltered_names(lattice: Lattice) -> String {
    FilterKind::all()
        .filter(|f| f.supports(lattice) && f.def().prefilter.is_some())
        .map(FilterKind::name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// A solve for coefficients: what the file records, and its cost.
struct Solve {
    of: CoefficientsOf,
    seconds: f64,
    iterations: usize,
}

/// The coefficients of `spline` for the resampled `values` (normalised to `src`'s range, in
/// the separate order of `grid`), in the same units, with the samples' raw range.
fn coefficients(
    grid: &Grid,
    values: Vec<f32>,
    spline: FilterKind,
    src: &Volume,
) -> Result<(Vec<f32>, Option<Solve>), ConvertError> {
    let p = spline
        .def()
        .prefilter
        .expect("checked: a prefiltered spline");
    let (lo, hi) = values
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let samples = Volume::new(
        grid.lattice,
        grid.dims,
        [grid.h; 3],
        grid.origin,
        Layout::Separate,
        &RawSamples::F32(values),
        Normalize::Fixed(0.0, 1.0),
    )?;
    let c = prefilter::coefficients(&samples, p);
    let solve = Solve {
        of: CoefficientsOf {
            spline: spline.name().to_string(),
            sample_range: (src.to_raw(lo as f64), src.to_raw(hi as f64)),
        },
        seconds: c.build_ms / 1e3,
        iterations: c.iterations,
    };
    Ok((c.volume.values(), Some(solve)))
}
