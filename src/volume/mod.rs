//! Volumes: lattice geometry, sample storage and value range.
//!
//! A [`Volume`] holds the samples of one lattice (CC, BCC or FCC), read as values normalised to
//! `[0, 1]` — stored compactly for 8- and 16-bit sources and as `f32` otherwise ([`samples`]) —
//! in one of the two storage schemes compared in Morén's thesis (RECONSTRUCTION.md §1.4):
//!
//! * [`Layout::Separate`]: one x-fastest array per coset, the arrays one after another.
//! * [`Layout::Interleaved`]: the cosets of one index adjacent (`[c0, c1]` for BCC,
//!   `[c0, c1, c2, c3]` for FCC), so a filter that reads several cosets at nearby indices touches
//!   fewer cache lines.
//!
//! Sample `j = (i, j, k)` of coset `c` sits at world position
//! `origin + spacing ⊙ (j + o_c)` with `o_c` the coset offset of [`Lattice::offsets`].
//! CC volumes may be anisotropic (`spacing` per axis); BCC and FCC volumes are isotropic.
//!
//! Normalisation ([`Normalize`]): integer and float samples are mapped linearly to `[0, 1]`,
//! by default from the data's own `[min, max]`; with [`Normalize::TypeRange`] integer types map
//! their full type range (`u8` 0..255, `u16` 0..65535, `i16` −32768..32767, …). The mapping is
//! kept in [`Volume::raw_range`] so values can be converted back with [`Volume::to_raw`].
//! Reads outside the stored index range clamp to the nearest edge sample of the coset
//! (OpenGL's `CLAMP_TO_EDGE`).

pub mod frame;
pub mod histogram;
pub mod io;
pub mod records;
pub mod samples;
pub mod synth;
pub mod window;

use std::fmt;

use serde::Serialize;

use crate::lattice::Lattice;
pub use samples::{Decode, SampleSlice, Samples};

crate::named_enum! {
    /// How the cosets are stored (thesis terms, RECONSTRUCTION.md §1.4).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
    pub enum Layout("layout") {
        /// One contiguous x-fastest array per coset.
        #[default]
        Separate = "separate" => "one array per coset",
        /// The coset samples of one index adjacent.
        Interleaved = "interleaved" => "the cosets' samples of one index side by side",
    }
}

impl Layout {
    /// The storage a scene gets when it names none, by measurement (`benches/layouts.sh`,
    /// BENCHMARKS.md): interleaved for FCC, whose DC-spline reads all four cosets at nearby
    /// indices; separate otherwise (no difference beyond noise on BCC; CC has one coset).
    pub fn default_for(lattice: Lattice) -> Layout {
        match lattice {
            Lattice::Fcc => Layout::Interleaved,
            Lattice::Cc | Lattice::Bcc => Layout::Separate,
        }
    }
}

/// The element type the samples had in their source (file or synthetic signal).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VoxelType {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    F32,
    F64,
}

impl VoxelType {
    /// The type samples of a file element type are held in (64-bit integers as `f64`).
    pub fn from_elem(e: io::Elem) -> VoxelType {
        match e {
            io::Elem::U8 => VoxelType::U8,
            io::Elem::I8 => VoxelType::I8,
            io::Elem::U16 => VoxelType::U16,
            io::Elem::I16 => VoxelType::I16,
            io::Elem::U32 => VoxelType::U32,
            io::Elem::I32 => VoxelType::I32,
            io::Elem::F32 => VoxelType::F32,
            io::Elem::U64 | io::Elem::I64 | io::Elem::F64 => VoxelType::F64,
        }
    }

    /// Size of one sample in bytes.
    pub fn size(self) -> usize {
        match self {
            VoxelType::U8 | VoxelType::I8 => 1,
            VoxelType::U16 | VoxelType::I16 => 2,
            VoxelType::U32 | VoxelType::I32 | VoxelType::F32 => 4,
            VoxelType::F64 => 8,
        }
    }

    /// The representable range of an integer type; `None` for floats.
    pub fn type_range(self) -> Option<(f64, f64)> {
        match self {
            VoxelType::U8 => Some((0.0, u8::MAX as f64)),
            VoxelType::I8 => Some((i8::MIN as f64, i8::MAX as f64)),
            VoxelType::U16 => Some((0.0, u16::MAX as f64)),
            VoxelType::I16 => Some((i16::MIN as f64, i16::MAX as f64)),
            VoxelType::U32 => Some((0.0, u32::MAX as f64)),
            VoxelType::I32 => Some((i32::MIN as f64, i32::MAX as f64)),
            VoxelType::F32 | VoxelType::F64 => None,
        }
    }

    /// Lowercase name (`u8`, `i16`, `f32`, …).
    pub fn name(self) -> &'static str {
        match self {
            VoxelType::U8 => "u8",
            VoxelType::I8 => "i8",
            VoxelType::U16 => "u16",
            VoxelType::I16 => "i16",
            VoxelType::U32 => "u32",
            VoxelType::I32 => "i32",
            VoxelType::F32 => "f32",
            VoxelType::F64 => "f64",
        }
    }
}

impl fmt::Display for VoxelType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Samples as read from a source, before normalisation, coset-major and x-fastest
/// (coset 0 first, the [`Layout::Separate`] order).
#[derive(Clone, Debug)]
pub enum RawSamples {
    U8(Vec<u8>),
    I8(Vec<i8>),
    U16(Vec<u16>),
    I16(Vec<i16>),
    U32(Vec<u32>),
    I32(Vec<i32>),
    F32(Vec<f32>),
    F64(Vec<f64>),
    /// Integers standing for `slope·v + intercept` (a DICOM Modality LUT, PS3.3 C.11.1.1.2),
    /// kept in their own type: a CT series of `i16` with intercept −1024 takes 2 bytes per
    /// sample here, not the 8 of its `f64` values. [`RawSamples::get`] returns the value.
    Rescaled(Rescaled),
}

/// Stored integers and the affine map to their values, [`RawSamples::Rescaled`].
#[derive(Clone, Debug)]
pub struct Rescaled {
    /// The stored samples (an integer variant, never `Rescaled` itself).
    pub stored: Box<RawSamples>,
    pub slope: f64,
    pub intercept: f64,
}

impl Rescaled {
    /// The same map over `f(stored)`.
    fn map(self, f: impl FnOnce(RawSamples) -> RawSamples) -> RawSamples {
        RawSamples::Rescaled(Rescaled {
            stored: Box::new(f(*self.stored)),
            ..self
        })
    }
}

macro_rules! each_raw {
    ($raw:expr, $v:ident => $body:expr, $r:ident => $rescaled:expr) => {
        match $raw {
            RawSamples::U8($v) => $body,
            RawSamples::I8($v) => $body,
            RawSamples::U16($v) => $body,
            RawSamples::I16($v) => $body,
            RawSamples::U32($v) => $body,
            RawSamples::I32($v) => $body,
            RawSamples::F32($v) => $body,
            RawSamples::F64($v) => $body,
            RawSamples::Rescaled($r) => $rescaled,
        }
    };
}

/// Rebuilds a [`RawSamples`] of the same variant from each variant's vector.
macro_rules! map_raw {
    ($s:expr, $v:ident => $body:expr, $r:ident => $rescaled:expr) => {
        match $s {
            RawSamples::U8($v) => RawSamples::U8($body),
            RawSamples::I8($v) => RawSamples::I8($body),
            RawSamples::U16($v) => RawSamples::U16($body),
            RawSamples::I16($v) => RawSamples::I16($body),
            RawSamples::U32($v) => RawSamples::U32($body),
            RawSamples::I32($v) => RawSamples::I32($body),
            RawSamples::F32($v) => RawSamples::F32($body),
            RawSamples::F64($v) => RawSamples::F64($body),
            RawSamples::Rescaled(r) => r.map(|$r| $rescaled),
        }
    };
}

/// `cosets` blocks one after another (coset-major) from coset-fastest order, or back.
fn reorder<T: Copy>(v: &[T], cosets: usize, to_separate: bool) -> Vec<T> {
    let per = v.len() / cosets.max(1);
    (0..v.len())
        .map(|s| {
            if to_separate {
                v[(s % per) * cosets + s / per]
            } else {
                v[(s % cosets) * per + s / cosets]
            }
        })
        .collect()
}

impl RawSamples {
    /// Coset-fastest (interleaved) samples reordered coset-major (separate), as
    /// [`Volume::new`] takes them.
    pub fn deinterleaved(self, cosets: usize) -> RawSamples {
        map_raw!(self, v => reorder(&v, cosets, true), s => s.deinterleaved(cosets))
    }

    /// Coset-major (separate) samples reordered coset-fastest (interleaved).
    /// Frame `index` of `count` frames: with `fastest`, the frame axis is the fastest one
    /// (sample `j` of the frame is sample `j·count + index`, e.g. a vector component), else the
    /// slowest (the frame is the `index`-th of `count` consecutive blocks, e.g. a time point).
    /// `len()` must be a multiple of `count`.
    pub fn frame(self, count: usize, index: usize, fastest: bool) -> RawSamples {
        map_raw!(self, v => {
            let n = v.len() / count;
            if fastest {
                v.iter().skip(index).step_by(count).copied().collect()
            } else {
                v[index * n..(index + 1) * n].to_vec()
            }
        }, s => s.frame(count, index, fastest))
    }

    pub fn interleaved(self, cosets: usize) -> RawSamples {
        map_raw!(self, v => reorder(&v, cosets, false), s => s.interleaved(cosets))
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        each_raw!(self, v => v.len(), r => r.stored.len())
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The element type.
    pub fn voxel_type(&self) -> VoxelType {
        match self {
            RawSamples::U8(_) => VoxelType::U8,
            RawSamples::I8(_) => VoxelType::I8,
            RawSamples::U16(_) => VoxelType::U16,
            RawSamples::I16(_) => VoxelType::I16,
            RawSamples::U32(_) => VoxelType::U32,
            RawSamples::I32(_) => VoxelType::I32,
            RawSamples::F32(_) => VoxelType::F32,
            // The values of a rescale are real numbers, whatever the stored type.
            RawSamples::F64(_) | RawSamples::Rescaled(_) => VoxelType::F64,
        }
    }

    /// The type the samples are held in: [`RawSamples::voxel_type`], except for
    /// [`RawSamples::Rescaled`], whose stored integers' type this is.
    pub fn stored_type(&self) -> VoxelType {
        match self {
            RawSamples::Rescaled(r) => r.stored.voxel_type(),
            s => s.voxel_type(),
        }
    }

    /// Sample `i` as `f64` (for [`RawSamples::Rescaled`], `v·slope + intercept`, rounded once
    /// in `f64` as [`RawSamples::rescaled`] rounds it).
    #[allow(clippy::unnecessary_cast)] // the F64 arm casts f64 to f64
    pub fn get(&self, i: usize) -> f64 {
        each_raw!(self, v => v[i] as f64, r => r.stored.get(i) * r.slope + r.intercept)
    }

    /// Applies a linear rescale `slope·v + inter` (NIfTI `scl_slope`/`scl_inter`), turning the
    /// samples into `f64`.
    #[allow(clippy::unnecessary_cast)] // the F64 arm casts f64 to f64
    pub fn rescaled(self, slope: f64, inter: f64) -> RawSamples {
        RawSamples::F64(each_raw!(
            self,
            v => v.into_iter().map(|x| x as f64 * slope + inter).collect(),
            r => (0..r.stored.len())
                .map(|i| (r.stored.get(i) * r.slope + r.intercept) * slope + inter)
                .collect()
        ))
    }

    /// Integer samples standing for `slope·v + intercept`: [`RawSamples::Rescaled`], or the
    /// samples themselves for the identity map (`1`, `0`). Floating-point samples (and
    /// already rescaled ones) are rescaled into `f64` instead.
    pub fn with_rescale(self, slope: f64, intercept: f64) -> RawSamples {
        if slope == 1.0 && intercept == 0.0 {
            return self;
        }
        match self {
            RawSamples::F32(_) | RawSamples::F64(_) | RawSamples::Rescaled(_) => {
                self.rescaled(slope, intercept)
            }
            s => RawSamples::Rescaled(Rescaled {
                stored: Box::new(s),
                slope,
                intercept,
            }),
        }
    }
}

/// How stored values are mapped to `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Normalize {
    /// The data's own `[min, max]` maps to `[0, 1]` (a constant volume maps to 0).
    #[default]
    DataRange,
    /// An integer type's full range maps to `[0, 1]`; floats fall back to the data range.
    TypeRange,
    /// The given raw range maps to `[0, 1]`; values outside are not clamped.
    Fixed(f64, f64),
}

/// Smallest sample spacing a volume may have (world units).
pub const MIN_SPACING: f64 = 1e-12;
/// Largest sample spacing a volume may have (world units).
pub const MAX_SPACING: f64 = 1e12;
/// Largest extent along an axis, and largest origin coordinate (world units): `f32` squares of
/// it stay finite (`1e30 < 3.4e38`).
pub const MAX_EXTENT: f64 = 1e15;

/// Errors constructing a volume.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum VolumeError {
    #[error(
        "volume dims {dims:?} hold {expected} samples per coset × {cosets} cosets, but {got} samples were given"
    )]
    SampleCount {
        dims: [usize; 3],
        cosets: usize,
        expected: usize,
        got: usize,
    },
    #[error("volume dims {0:?} must be at least 1 along every axis")]
    EmptyDims([usize; 3]),
    #[error("volume has {0} samples, more than bravais can index (2^31)")]
    TooLarge(usize),
    #[error(
        "spacing {0:?} must be finite, positive and between 1e-12 and 1e12 on every axis (rendering is in f32; give the file other units)"
    )]
    BadSpacing([f64; 3]),
    #[error("origin {0:?} must be finite and within ±1e15")]
    BadOrigin([f64; 3]),
    #[error(
        "volume spans {0:e} world units along an axis, more than the 1e15 bravais renders in f32; give the file other units"
    )]
    TooWide(f64),
    #[error("{lattice} volumes need isotropic spacing, got {spacing:?}")]
    Anisotropic { lattice: Lattice, spacing: [f64; 3] },
    #[error(
        "volume holds {count} non-finite samples (NaN or infinity); the first, {value}, is sample ({}, {}, {}){} (index {first} in file order); replace them with --non-finite zero|min|max|VALUE",
        at[0], at[1], at[2],
        if *cosets > 1 { format!(" of coset {coset}") } else { String::new() }
    )]
    NonFinite {
        count: usize,
        /// Index of the first in the samples as given (coset-major, x fastest).
        first: usize,
        /// Its value (NaN, inf or -inf).
        value: f64,
        /// Its coset and sample coordinates.
        coset: usize,
        at: [usize; 3],
        cosets: usize,
    },
}

/// Which of a file's 3D frames (time points, components) a volume holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Frames {
    /// Frames in the file (at least 1).
    pub count: usize,
    /// The frame held, `0 ≤ index < count`.
    pub index: usize,
    /// What the file's frame axis is, as its header says.
    pub axis: FrameAxis,
    /// Whether the frame was asked for (`--frame`, `volume.frame`) rather than taken by default.
    pub asked: bool,
}

impl Frames {
    /// A 3D file: one frame.
    pub const ONE: Frames = Frames {
        count: 1,
        index: 0,
        axis: FrameAxis::Frame,
        asked: false,
    };
}

/// What a file's fourth (and further) axis holds, as its header says: time points (NIfTI
/// `dim[4]`, NRRD kind `time`, OME-Zarr axis type `time`), channels or components (NIfTI
/// `dim[5]` or a vector intent, NRRD kinds such as `RGB-color` or `vector`, OME-Zarr axis type
/// `channel`), or frames when the header does not say.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FrameAxis {
    #[default]
    Frame,
    Time,
    Channel,
}

impl FrameAxis {
    /// One entry along the axis: `frame`, `time point` or `channel`.
    pub fn one(self) -> &'static str {
        match self {
            FrameAxis::Frame => "frame",
            FrameAxis::Time => "time point",
            FrameAxis::Channel => "channel",
        }
    }

    /// Several entries: `frames`, `time points` or `channels`.
    pub fn many(self) -> &'static str {
        match self {
            FrameAxis::Frame => "frames",
            FrameAxis::Time => "time points",
            FrameAxis::Channel => "channels",
        }
    }
}

/// Samples of one lattice with their geometry and value range.
#[derive(Clone, Debug)]
pub struct Volume {
    lattice: Lattice,
    dims: [usize; 3],
    spacing: [f64; 3],
    origin: [f64; 3],
    layout: Layout,
    voxel_type: VoxelType,
    /// Raw value mapped to 0 and to 1.
    raw_range: (f64, f64),
    /// Smallest and largest raw sample value.
    data_range: (f64, f64),
    /// Samples in `layout` order: compact for 8- and 16-bit sources ([`samples`]).
    data: Samples,
    /// Compact sample → normalised value.
    decode: Decode,
    /// `log2` of the brick edge; 0 for linear (x-fastest) storage within each coset.
    brick_shift: u32,
    /// World-space directions of the axes ([`frame`]); the identity for axis-aligned volumes.
    frame: frame::Axes,
    /// What the world coordinates mean ([`frame::Space`]).
    space: frame::Space,
    /// The unit of the raw values when the file defines them ([`Volume::units`]).
    units: Option<String>,
    /// The display windows the file recommends, in raw values ([`Volume::windows`]).
    windows: Vec<window::ValueWindow>,
    /// Which frame of its file (a 4D series) the volume is.
    frames: Frames,
    /// Samples that are no data (NaN; [`Volume::with_no_data`]).
    no_data: usize,
    /// The spline (a filter name) whose coefficients the samples are, when they are not
    /// samples of a field (`bravais convert --prefilter`; [`Volume::coefficients_of`]).
    coefficients_of: Option<String>,
    /// What the reader said about how the file was read ([`crate::volume::io::RawVolume::notes`]).
    notes: Vec<String>,
}

impl Volume {
    /// Builds a volume from raw samples given coset-major, x-fastest (coset 0 first); a
    /// non-finite sample is [`VolumeError::NonFinite`].
    pub fn new(
        lattice: Lattice,
        dims: [usize; 3],
        spacing: [f64; 3],
        origin: [f64; 3],
        layout: Layout,
        raw: &RawSamples,
        normalize: Normalize,
    ) -> Result<Volume, VolumeError> {
        Volume::build(
            lattice, dims, spacing, origin, layout, raw, normalize, false,
        )
    }

    /// [`Volume::new`], keeping non-finite samples as *no data*: they are left out of the value
    /// range and stored as NaN (floating-point samples are stored as `f32`, which keeps them),
    /// so every reconstruction that reads one is NaN, which the integrators treat as no data
    /// ([`crate::render`]). [`Volume::no_data`] counts them.
    pub fn with_no_data(
        lattice: Lattice,
        dims: [usize; 3],
        spacing: [f64; 3],
        origin: [f64; 3],
        layout: Layout,
        raw: &RawSamples,
        normalize: Normalize,
    ) -> Result<Volume, VolumeError> {
        Volume::build(lattice, dims, spacing, origin, layout, raw, normalize, true)
    }

    #[allow(clippy::too_many_arguments)]
    fn build(
        lattice: Lattice,
        dims: [usize; 3],
        spacing: [f64; 3],
        origin: [f64; 3],
        layout: Layout,
        raw: &RawSamples,
        normalize: Normalize,
        no_data: bool,
    ) -> Result<Volume, VolumeError> {
        if dims.contains(&0) {
            return Err(VolumeError::EmptyDims(dims));
        }
        // The renderer works in f32: these ranges keep every box corner, the squared box
        // diagonal (radius) and h_cc = (volume per sample)^(1/3) finite and normal
        // (docs/STABILITY.md); fuzzing found NIfTI and raw files outside them.
        if spacing
            .iter()
            .any(|s| !(MIN_SPACING..=MAX_SPACING).contains(s))
        {
            return Err(VolumeError::BadSpacing(spacing));
        }
        if origin
            .iter()
            .any(|o| !(o.is_finite() && o.abs() <= MAX_EXTENT))
        {
            return Err(VolumeError::BadOrigin(origin));
        }
        if let Some(w) = (0..3)
            .map(|k| spacing[k] * dims[k] as f64)
            .find(|w| *w > MAX_EXTENT)
        {
            return Err(VolumeError::TooWide(w));
        }
        if lattice != Lattice::Cc
            && ((spacing[0] - spacing[1]).abs() > 1e-9 * spacing[0]
                || (spacing[0] - spacing[2]).abs() > 1e-9 * spacing[0])
        {
            return Err(VolumeError::Anisotropic { lattice, spacing });
        }
        let per = dims
            .iter()
            .try_fold(1usize, |a, &d| a.checked_mul(d))
            .ok_or(VolumeError::TooLarge(usize::MAX))?;
        let cosets = lattice.cosets();
        let total = per
            .checked_mul(cosets)
            .ok_or(VolumeError::TooLarge(usize::MAX))?;
        if total > i32::MAX as usize {
            return Err(VolumeError::TooLarge(total));
        }
        if raw.len() != total {
            return Err(VolumeError::SampleCount {
                dims,
                cosets,
                expected: per,
                got: raw.len(),
            });
        }
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        let mut bad = 0usize;
        let mut first_bad = 0usize;
        for i in 0..total {
            let v = raw.get(i);
            if !v.is_finite() {
                if bad == 0 {
                    first_bad = i;
                }
                bad += 1;
                continue;
            }
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if bad == total {
            // nothing but no data: an empty range at 0, every sample NaN
            (lo, hi) = (0.0, 0.0);
        }
        if bad > 0 && !no_data {
            let r = first_bad % per;
            return Err(VolumeError::NonFinite {
                count: bad,
                first: first_bad,
                value: raw.get(first_bad),
                coset: first_bad / per,
                at: [
                    r % dims[0],
                    (r / dims[0]) % dims[1],
                    r / (dims[0] * dims[1]),
                ],
                cosets,
            });
        }
        let voxel_type = raw.voxel_type();
        let raw_range = match normalize {
            Normalize::DataRange => (lo, hi),
            Normalize::TypeRange => voxel_type.type_range().unwrap_or((lo, hi)),
            Normalize::Fixed(a, b) => (a, b),
        };
        let (a, b) = raw_range;
        let order = samples::source_index(layout, per, cosets);
        // 8- and 16-bit sources stay compact, as offsets from the data minimum (`samples`).
        let lo_i = lo as i64;
        fn fill<T: Copy + Default>(n: usize, f: impl Fn(usize) -> T) -> Vec<T> {
            let mut v = samples::page_backed(n, T::default());
            v.iter_mut().enumerate().for_each(|(s, x)| *x = f(s));
            v
        }
        // `raw.get` is exact for these types; the offset from the minimum fits the 8/16 bits.
        let compact = Decode::for_range(lo, hi - lo, a, b);
        let offset = |s: usize| raw.get(order(s)) as i64 - lo_i;
        let (data, decode) = match raw {
            RawSamples::U8(_) | RawSamples::I8(_) => {
                (Samples::U8(fill(total, |s| offset(s) as u8)), compact)
            }
            RawSamples::U16(_) | RawSamples::I16(_) => {
                (Samples::U16(fill(total, |s| offset(s) as u16)), compact)
            }
            // Rescaled 8/16-bit integers stay compact too: `u = v − v_min` of the stored `v`
            // decodes to `(slope·(v_min + u) + intercept − a)/(b − a)`.
            RawSamples::Rescaled(r)
                if matches!(
                    r.stored.voxel_type(),
                    VoxelType::U8 | VoxelType::I8 | VoxelType::U16 | VoxelType::I16
                ) =>
            {
                let st = &*r.stored;
                let (smin, smax) = (0..total).fold((i64::MAX, i64::MIN), |(a, b), i| {
                    let v = st.get(i) as i64;
                    (a.min(v), b.max(v))
                });
                let first = smin as f64 * r.slope + r.intercept;
                let decode = Decode::for_affine(first, r.slope, (smax - smin) as f64, a, b);
                let off = |s: usize| st.get(order(s)) as i64 - smin;
                let data = if st.voxel_type().size() == 1 {
                    Samples::U8(fill(total, |s| off(s) as u8))
                } else {
                    Samples::U16(fill(total, |s| off(s) as u16))
                };
                (data, decode)
            }
            _ => {
                // (v − a)/(b − a) in f64, guarded for spans that overflow (±f64::MAX) or are
                // subnormal (`samples::unit_of`), so every finite sample maps into [0, 1]
                let norm = |i: usize| {
                    if b > a {
                        samples::unit_of(raw.get(i), a, b) as f32
                    } else {
                        0.0
                    }
                };
                (
                    Samples::F32(fill(total, |s| norm(order(s)))),
                    Decode::IDENTITY,
                )
            }
        };
        Ok(Volume {
            lattice,
            dims,
            spacing,
            origin,
            layout,
            voxel_type,
            raw_range,
            data_range: (lo, hi),
            data,
            decode,
            brick_shift: 0,
            no_data: bad,
            frame: frame::IDENTITY,
            space: frame::Space::Index,
            units: None,
            windows: Vec::new(),
            frames: Frames::ONE,
            coefficients_of: None,
            notes: Vec::new(),
        })
    }

    /// The lattice.
    pub fn lattice(&self) -> Lattice {
        self.lattice
    }
    /// Samples per axis of one coset.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }
    /// Coset spacing per axis (world units).
    pub fn spacing(&self) -> [f64; 3] {
        self.spacing
    }
    /// World position of coset-0 sample (0,0,0).
    pub fn origin(&self) -> [f64; 3] {
        self.origin
    }
    /// Storage scheme.
    pub fn layout(&self) -> Layout {
        self.layout
    }
    /// Element type of the source.
    pub fn voxel_type(&self) -> VoxelType {
        self.voxel_type
    }
    /// Raw values that map to 0 and 1.
    pub fn raw_range(&self) -> (f64, f64) {
        self.raw_range
    }
    /// Smallest and largest raw value present.
    pub fn data_range(&self) -> (f64, f64) {
        self.data_range
    }
    /// Total number of samples over all cosets.
    pub fn sample_count(&self) -> usize {
        self.coset_len() * self.lattice.cosets()
    }
    /// Bytes the source samples occupy (`sample_count × voxel size`).
    pub fn source_bytes(&self) -> usize {
        self.sample_count() * self.voxel_type.size()
    }
    /// Bytes the stored samples occupy in memory.
    pub fn storage_bytes(&self) -> usize {
        self.data.len() * self.data.bytes_per_sample()
    }
    /// Samples per coset.
    #[inline(always)]
    pub fn coset_len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Normalised value → raw value.
    pub fn to_raw(&self, v: f64) -> f64 {
        samples::from_unit(v, self.raw_range.0, self.raw_range.1)
    }
    /// Raw value → normalised value (0 for a constant volume).
    pub fn to_normalized(&self, raw: f64) -> f64 {
        let (a, b) = self.raw_range;
        if b > a {
            samples::unit_of(raw, a, b)
        } else {
            0.0
        }
    }

    /// CC-equivalent spacing `(volume per sample)^(1/3)` (§1.3).
    pub fn cc_equivalent_spacing(&self) -> f64 {
        (self.spacing[0] * self.spacing[1] * self.spacing[2] / self.lattice.cosets() as f64).cbrt()
    }

    /// World-space box spanned by coset 0: `[origin, origin + spacing ⊙ (dims − 1)]`.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let hi = [0, 1, 2].map(|k| self.origin[k] + self.spacing[k] * (self.dims[k] - 1) as f64);
        (self.origin, hi)
    }

    /// The box rays are clipped to: [`Volume::bounds`], except that an axis with a single
    /// sample, where that box has no thickness, spans one spacing centred on the sample,
    /// `[o − h/2, o + h/2]`. So a single slice renders as a slab one spacing thick and a
    /// 1×1×1 volume as a cube of its one value (clamp-to-edge reconstruction), instead of a box
    /// of zero volume that no ray can see (docs/STABILITY.md).
    pub fn render_bounds(&self) -> ([f64; 3], [f64; 3]) {
        let (mut lo, mut hi) = self.bounds();
        for k in 0..3 {
            if self.dims[k] == 1 {
                lo[k] -= 0.5 * self.spacing[k];
                hi[k] += 0.5 * self.spacing[k];
            }
        }
        (lo, hi)
    }

    /// The stored samples (compact or `f32`, [`samples`]) and their decoding.
    pub fn samples(&self) -> (SampleSlice<'_>, Decode) {
        (self.data.slice(), self.decode)
    }

    /// Normalised sample at storage index `i`.
    #[inline(always)]
    pub fn value(&self, i: usize) -> f32 {
        self.data.decoded(i, self.decode)
    }

    /// Every normalised sample in source order (coset-major, x-fastest), whatever the storage.
    pub fn values(&self) -> Vec<f32> {
        let mut out = Vec::with_capacity(self.sample_count());
        self.for_each_index(|c, i, j, k| out.push(self.value(self.index(c, i, j, k))));
        out
    }

    /// Brick edge in samples (1 for linear storage).
    pub fn brick(&self) -> usize {
        1 << self.brick_shift
    }

    /// Bricks per axis (`dims` for linear storage).
    pub fn brick_dims(&self) -> [usize; 3] {
        self.dims.map(|n| n.div_ceil(self.brick()))
    }

    /// Stored positions per coset: `coset_len` for linear storage, the padded brick count times
    /// the brick size when bricked.
    #[inline(always)]
    pub fn coset_stride(&self) -> usize {
        if self.brick_shift == 0 {
            return self.coset_len();
        }
        let [bx, by, bz] = self.brick_dims();
        (bx * by * bz) << (3 * self.brick_shift)
    }

    /// Position of sample `(i, j, k)` within its coset's storage.
    ///
    /// Linear: `i + n_x (j + n_y k)`. Bricked with edge `B = 2^b`: bricks are stored x-fastest
    /// over the brick grid `⌈n/B⌉`, each brick's `B³` samples x-fastest, so that
    /// `(⌊i/B⌋ + N_x (⌊j/B⌋ + N_y ⌊k/B⌋)) B³ + (i mod B) + B (j mod B) + B² (k mod B)`. Both are
    /// a sum of one term per axis, which is what the packet kernels add up (`recon::grid`).
    #[inline(always)]
    pub fn spatial_index(&self, i: usize, j: usize, k: usize) -> usize {
        if self.brick_shift == 0 {
            i + self.dims[0] * (j + self.dims[1] * k)
        } else {
            self.bricked_index(i, j, k)
        }
    }

    /// [`Volume::spatial_index`] in bricked storage, out of line so that the linear case stays
    /// small enough for the scalar filters' corner loops to be inlined and unrolled (inline, it
    /// made the scalar references up to 4× slower).
    #[cold]
    #[inline(never)]
    fn bricked_index(&self, i: usize, j: usize, k: usize) -> usize {
        let b = self.brick_shift;
        let m = (1 << b) - 1;
        let [bx, by, _] = self.brick_dims();
        ((((i >> b) + bx * ((j >> b) + by * (k >> b))) << (3 * b)) + (i & m))
            + ((j & m) << b)
            + ((k & m) << (2 * b))
    }

    /// Storage index of sample `(i, j, k)` of `coset`, each index already inside `0..dims`.
    #[inline(always)]
    pub fn index(&self, coset: usize, i: usize, j: usize, k: usize) -> usize {
        let lin = self.spatial_index(i, j, k);
        match self.layout {
            Layout::Separate => coset * self.coset_stride() + lin,
            Layout::Interleaved => lin * self.lattice.cosets() + coset,
        }
    }

    /// Sample `(i, j, k)` of `coset`, clamping each index to `0..dims` (clamp-to-edge).
    #[inline(always)]
    pub fn at(&self, coset: usize, i: i64, j: i64, k: i64) -> f32 {
        self.value(self.clamped_index(coset, i, j, k))
    }

    /// The storage index of sample `(i, j, k)` of `coset` with each index clamped to `0..dims`
    /// (clamp-to-edge): what [`Volume::at`] reads.
    #[inline(always)]
    pub fn clamped_index(&self, coset: usize, i: i64, j: i64, k: i64) -> usize {
        let c = |v: i64, n: usize| v.clamp(0, n as i64 - 1) as usize;
        self.index(
            coset,
            c(i, self.dims[0]),
            c(j, self.dims[1]),
            c(k, self.dims[2]),
        )
    }

    /// The storage offset that index `v` along `axis` (0 = x, 1 = y, 2 = z), clamped to
    /// `0..dims`, contributes to [`Volume::index`]: the storage index of `(c, i, j, k)` is
    /// `coset_offset(c) + axis_offset(0, i) + axis_offset(1, j) + axis_offset(2, k)` in every
    /// layout and brick size (the sums of [`Volume::spatial_index`], scaled by the coset count
    /// when interleaved). The scalar filters compute each axis's few offsets once and add them
    /// per corner, instead of clamping and indexing every corner (8 and 64 of them for
    /// trilinear and tricubic).
    #[inline(always)]
    pub fn axis_offset(&self, axis: usize, v: i64) -> usize {
        let v = v.clamp(0, self.dims[axis] as i64 - 1) as usize;
        let unit = match self.layout {
            Layout::Separate => 1,
            Layout::Interleaved => self.lattice.cosets(),
        };
        let b = self.brick_shift;
        let term = if b == 0 {
            match axis {
                0 => v,
                1 => v * self.dims[0],
                _ => v * self.dims[0] * self.dims[1],
            }
        } else {
            let [bx, by, _] = self.brick_dims();
            let bricks = match axis {
                0 => 1,
                1 => bx,
                _ => bx * by,
            };
            (((v >> b) * bricks) << (3 * b)) + ((v & ((1 << b) - 1)) << (axis as u32 * b))
        };
        term * unit
    }

    /// The storage offset of coset `c` (see [`Volume::axis_offset`]); 0 for coset 0.
    #[inline(always)]
    pub fn coset_offset(&self, c: usize) -> usize {
        match self.layout {
            Layout::Separate => c * self.coset_stride(),
            Layout::Interleaved => c,
        }
    }

    /// Normalised samples at the storage indices `idx` ([`Volume::clamped_index`],
    /// [`Volume::axis_offset`]), with the storage type matched once for all of them. The scalar
    /// filters read their corners this way: per-corner clamping, indexing and a storage match
    /// per read (as [`Volume::at`] does) kept the compiler from unrolling their corner loops and
    /// made the CC references 2.7–6× slower (BENCHMARKS.md §8).
    #[inline(always)]
    pub fn values_at<const N: usize>(&self, idx: [usize; N]) -> [f32; N] {
        self.data.decoded_n(idx, self.decode)
    }

    /// Calls `f(coset, i, j, k)` for every sample, coset-major and x-fastest.
    fn for_each_index(&self, mut f: impl FnMut(usize, usize, usize, usize)) {
        let [nx, ny, nz] = self.dims;
        for c in 0..self.lattice.cosets() {
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        f(c, i, j, k);
                    }
                }
            }
        }
    }

    /// The same volume stored in `layout` (same stored type, decoding and bricks).
    pub fn with_layout(&self, layout: Layout) -> Volume {
        self.restored(layout, self.brick_shift)
    }

    /// The same volume stored in bricks of edge `brick` samples (a power of two; 1 = linear).
    ///
    /// # Panics
    /// If `brick` is not a power of two up to 64.
    pub fn with_bricks(&self, brick: usize) -> Volume {
        assert!(
            brick.is_power_of_two() && brick <= 64,
            "brick edge {brick} must be a power of two up to 64"
        );
        self.restored(self.layout, brick.trailing_zeros())
    }

    /// The samples moved to another storage scheme and brick size; padding positions of
    /// partial bricks (never read: indices are clamped to `dims` first) hold 0.
    fn restored(&self, layout: Layout, brick_shift: u32) -> Volume {
        let mut out = Volume {
            layout,
            brick_shift,
            coefficients_of: self.coefficients_of.clone(),
            ..self.with_data(Samples::F32(Vec::new()), self.decode, self.voxel_type)
        };
        let len = out.coset_stride() * self.lattice.cosets();
        fn moved<T: Copy + Default>(src: &[T], len: usize, from: &Volume, to: &Volume) -> Vec<T> {
            let mut dst = samples::page_backed(len, T::default());
            from.for_each_index(|c, i, j, k| {
                dst[to.index(c, i, j, k)] = src[from.index(c, i, j, k)]
            });
            dst
        }
        out.data = match &self.data {
            Samples::F32(v) => Samples::F32(moved(v, len, self, &out)),
            Samples::U8(v) => Samples::U8(moved(v, len, self, &out)),
            Samples::U16(v) => Samples::U16(moved(v, len, self, &out)),
        };
        out
    }

    /// A volume with the same geometry and layout whose samples are `f(coset, i, j, k)`,
    /// stored as-is (no normalisation). Used for precomputed gradient components; with
    /// `compact`, they are stored as 16-bit quantised values over their own range
    /// ([`samples::quantize_u16`]).
    pub fn map_samples(&self, compact: bool, f: impl Fn(usize, i64, i64, i64) -> f32) -> Volume {
        let mut values = samples::page_backed(self.data.len(), 0.0f32);
        self.for_each_index(|c, i, j, k| {
            values[self.index(c, i, j, k)] = f(c, i as i64, j as i64, k as i64);
        });
        let (data, decode, voxel_type) = if compact {
            let (d, dec) = samples::quantize_u16(&values);
            (d, dec, VoxelType::U16)
        } else {
            (Samples::F32(values), Decode::IDENTITY, VoxelType::F32)
        };
        self.with_data(data, decode, voxel_type)
    }

    /// Whether the samples are stored compactly (8 or 16 bits).
    pub fn is_compact(&self) -> bool {
        !matches!(self.data, Samples::F32(_))
    }

    /// This volume's geometry and ranges with other samples (no copy of the old ones).
    fn with_data(&self, data: Samples, decode: Decode, voxel_type: VoxelType) -> Volume {
        Volume {
            lattice: self.lattice,
            dims: self.dims,
            spacing: self.spacing,
            origin: self.origin,
            layout: self.layout,
            voxel_type,
            raw_range: self.raw_range,
            data_range: self.data_range,
            data,
            decode,
            brick_shift: self.brick_shift,
            frame: self.frame,
            space: self.space,
            units: self.units.clone(),
            windows: self.windows.clone(),
            frames: self.frames,
            coefficients_of: None,
            no_data: self.no_data,
            notes: self.notes.clone(),
        }
    }

    /// World-space unit vectors of the volume axes (rows; orthogonal). The box of
    /// [`Volume::bounds`] lives in this frame: the world position of local point `p` is
    /// `origin + Σₐ (p − origin)ₐ · frame[a]`.
    pub fn frame(&self) -> frame::Axes {
        self.frame
    }

    /// What the world coordinates mean: the patient frame (RAS+), a physical frame, or index
    /// space ([`frame::Space`]).
    pub fn space(&self) -> frame::Space {
        self.space
    }

    /// The unit of the raw values when the file defines one (`HU` for a CT series; empty for
    /// a NIfTI `scl_slope` or a DICOM rescale of unnamed unit); `None` for plain samples.
    pub fn units(&self) -> Option<&str> {
        self.units.as_deref()
    }

    /// The same volume with raw values in `units`.
    pub fn with_units(mut self, units: Option<String>) -> Volume {
        self.units = units;
        self
    }

    /// The display windows the file recommends (DICOM WindowCenter/WindowWidth, in raw
    /// values; [`window`]), the first the one a slice's first look shows.
    pub fn windows(&self) -> &[window::ValueWindow] {
        &self.windows
    }

    /// The same volume with the file's display windows.
    pub fn with_windows(mut self, windows: Vec<window::ValueWindow>) -> Volume {
        self.windows = windows;
        self
    }

    /// The same volume with world coordinates meaning `space`.
    pub fn with_space(mut self, space: frame::Space) -> Volume {
        self.space = space;
        self
    }

    /// Which frame of its file the volume is ([`Frames::ONE`] for a 3D file or a synthetic
    /// signal).
    pub fn frames(&self) -> Frames {
        self.frames
    }

    /// How many samples are no data (NaN; [`Volume::with_no_data`]); 0 for almost every volume.
    pub fn no_data(&self) -> usize {
        self.no_data
    }

    /// The spline whose coefficients the samples are (a filter name), when they are
    /// coefficients rather than samples of a field: only that filter reconstructs them
    /// (`recon::build::check_volume`). Other volumes made from this one (resampled, mapped)
    /// hold samples again; only a change of storage keeps it.
    pub fn coefficients_of(&self) -> Option<&str> {
        self.coefficients_of.as_deref()
    }

    /// The same samples, marked as the coefficients of `spline` (or unmarked).
    pub fn with_coefficients_of(mut self, spline: Option<String>) -> Volume {
        self.coefficients_of = spline;
        self
    }

    /// The same volume, marked as frame `frames.index` of `frames.count`.
    pub fn with_frames(mut self, frames: Frames) -> Volume {
        self.frames = frames;
        self
    }

    /// The same volume with the reader's notes about it.
    pub fn with_notes(mut self, notes: Vec<String>) -> Volume {
        self.notes = notes;
        self
    }

    /// The reader's notes ([`crate::volume::io::RawVolume::notes`]).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// The same volume oriented by `axes` (made orthogonal with [`frame::nearest_orthogonal`]).
    pub fn with_frame(mut self, axes: frame::Axes) -> Volume {
        self.frame = frame::nearest_orthogonal(axes);
        self
    }

    /// The same samples with coset-0 sample (0,0,0) at `origin` (a translation: the lattice,
    /// its spacing and frame stay).
    pub fn with_origin(mut self, origin: [f64; 3]) -> Volume {
        self.origin = origin;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Volume::new` with separate storage at the origin.
    fn separate(
        lattice: Lattice,
        dims: [usize; 3],
        spacing: [f64; 3],
        raw: &RawSamples,
        normalize: Normalize,
    ) -> Result<Volume, VolumeError> {
        Volume::new(
            lattice,
            dims,
            spacing,
            [0.0; 3],
            Layout::Separate,
            raw,
            normalize,
        )
    }

    #[test]
    fn layouts_hold_the_same_samples() {
        let raw = RawSamples::U16((0..2 * 3 * 4 * 5).map(|v| v as u16).collect());
        let sep = separate(
            Lattice::Bcc,
            [3, 4, 5],
            [1.0; 3],
            &raw,
            Normalize::Fixed(0.0, 1.0),
        )
        .unwrap();
        let int = sep.with_layout(Layout::Interleaved);
        for c in 0..2 {
            for k in 0..5 {
                for j in 0..4 {
                    for i in 0..3 {
                        let want = (c * 60 + i + 3 * (j + 4 * k)) as f32;
                        assert_eq!(sep.at(c, i as i64, j as i64, k as i64), want);
                        assert_eq!(int.at(c, i as i64, j as i64, k as i64), want);
                    }
                }
            }
        }
        assert_eq!(int.value(1), 60.0);
        // Bricks of 2 and 4 (partial bricks padded), in both layouts, hold the same samples.
        for brick in [2, 4] {
            for v in [sep.with_bricks(brick), int.with_bricks(brick)] {
                assert_eq!(v.brick(), brick);
                assert_eq!(v.values(), sep.values());
                assert_eq!(v.brick_dims(), [3, 4, 5].map(|n: usize| n.div_ceil(brick)));
                assert!(v.storage_bytes() >= sep.storage_bytes());
                let back = v.with_bricks(1).with_layout(Layout::Separate);
                assert_eq!(back.samples().0.len(), 120);
                assert_eq!(back.values(), sep.values());
            }
        }
        // Within a brick x is fastest, then y, then z; bricks follow in the same order.
        let b = sep.with_bricks(2);
        assert_eq!(b.spatial_index(1, 0, 0), 1);
        assert_eq!(b.spatial_index(0, 1, 0), 2);
        assert_eq!(b.spatial_index(0, 0, 1), 4);
        assert_eq!(b.spatial_index(2, 0, 0), 8);
        assert_eq!(b.spatial_index(0, 2, 0), 2 * 8);
        assert_eq!(b.spatial_index(0, 0, 2), 2 * 2 * 8);
        // clamp-to-edge
        assert_eq!(sep.at(1, -4, 9, 2), sep.at(1, 0, 3, 2));
        // The per-axis offsets add up to the clamped storage index in every layout and brick
        // size, in range and out of it.
        for brick in [1, 2, 4] {
            for v in [sep.with_bricks(brick), int.with_bricks(brick)] {
                for c in 0..2 {
                    for k in -2..7 {
                        for j in -1..6 {
                            for i in -2..5 {
                                let sum = v.coset_offset(c)
                                    + v.axis_offset(0, i)
                                    + v.axis_offset(1, j)
                                    + v.axis_offset(2, k);
                                assert_eq!(sum, v.clamped_index(c, i, j, k));
                                assert_eq!(v.values_at([sum])[0], v.at(c, i, j, k));
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn normalisation_modes() {
        let raw = RawSamples::U8(vec![10, 20, 30, 40]);
        let v = separate(Lattice::Cc, [4, 1, 1], [1.0; 3], &raw, Normalize::DataRange).unwrap();
        assert!(v.is_compact());
        let want = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
        for (got, want) in v.values().iter().zip(want) {
            assert!((got - want).abs() <= f32::EPSILON, "{got} vs {want}");
        }
        // The ends decode exactly.
        assert_eq!((v.value(0), v.value(3)), (0.0, 1.0));
        assert_eq!(v.to_raw(1.0), 40.0);
        let t = separate(Lattice::Cc, [4, 1, 1], [1.0; 3], &raw, Normalize::TypeRange).unwrap();
        assert!((t.value(3) - 40.0 / 255.0).abs() < 1e-7);
    }

    #[test]
    fn rejects_bad_geometry() {
        let raw = RawSamples::F32(vec![0.0; 8]);
        let mk = |l, d, s: [f64; 3]| separate(l, d, s, &raw, Normalize::DataRange);
        assert!(matches!(
            mk(Lattice::Cc, [2, 2, 3], [1.0; 3]),
            Err(VolumeError::SampleCount { .. })
        ));
        assert!(matches!(
            mk(Lattice::Cc, [2, 2, 2], [1.0, 0.0, 1.0]),
            Err(VolumeError::BadSpacing(_))
        ));
        assert!(matches!(
            mk(Lattice::Bcc, [2, 2, 1], [1.0, 2.0, 1.0]),
            Err(VolumeError::Anisotropic { .. })
        ));
        let nan = RawSamples::F32(vec![0.0, 1.0, 1.0, 2.0, 0.0, f32::INFINITY, f32::NAN, 2.0]);
        let e = separate(
            Lattice::Bcc,
            [2, 2, 1],
            [1.0; 3],
            &nan,
            Normalize::DataRange,
        )
        .unwrap_err();
        assert_eq!(
            e,
            VolumeError::NonFinite {
                count: 2,
                first: 5,
                value: f64::INFINITY,
                coset: 1,
                at: [1, 0, 0],
                cosets: 2
            }
        );
        let msg = e.to_string();
        assert!(
            msg.contains("2 non-finite")
                && msg.contains("inf, is sample (1, 0, 0) of coset 1 (index 5")
                && msg.contains("--non-finite"),
            "{msg}"
        );
    }
}
