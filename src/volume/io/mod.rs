//! Readers for the volume files people have, and the NRRD writer.
//!
//! | format | module | files |
//! |---|---|---|
//! | NRRD | [`nrrd`] | `.nrrd` (attached or detached data), `.nhdr`; also bravais BCC/FCC volumes |
//! | NIfTI-1 / NIfTI-2 | [`nifti`] | `.nii`, `.nii.gz`, `.hdr` + `.img` pairs |
//! | legacy VTK | [`vtk`] | `.vtk` `STRUCTURED_POINTS`, binary or ascii |
//! | MetaImage | [`mhd`] | `.mhd` + data file, `.mha` |
//! | Voreen / Inviwo | [`dat`] | `.dat` + raw data file |
//! | numpy | [`npy`] | `.npy`, `.npz` |
//! | DICOM | [`dicom`] | a folder of slice files (one series), `.dcm`, any file with the `DICM` marker |
//! | Zarr v2/v3, OME-Zarr 0.4/0.5 | [`zarr`] | a `.zarr` directory (or any directory with Zarr metadata), an array inside one |
//! | headerless raw | [`raw`] | any name, with [`RawSpec`] (`--dims X,Y,Z --type T`) |
//!
//! [`load`] picks the reader from the file name (case-insensitive extension; a [`RawSpec`]
//! always means headerless raw) and builds a [`Volume`]; [`load_raw`] stops one step earlier and
//! returns the samples as stored in the file ([`RawVolume`]), which is what the cross-checks
//! against Teem and nibabel compare. [`write`] writes NRRD ([`write::write_nrrd`]).
//!
//! Each reader parses its own header in its own file; what they share is beside them:
//! [`decode`] (element types, size checks before allocating, opening data files, exact payload
//! sizes, size errors reported for the whole file, sample decoding) and `header` (the fields,
//! header lines and `LIST`/numbered data files of the text headers: NRRD, MetaImage, `.dat`).
//! `RawVolume::placed` builds what a header declares. The readers' unit tests share
//! `test_support`.
//!
//! Common rules of every reader:
//!
//! * Axis order is x fastest, then y, then z, exactly as stored; no axis is permuted.
//! * Geometry: spacing per axis, origin, and the axis directions ([`RawVolume::direction`], unit
//!   vectors in world space). The renderer keeps the volume box axis-aligned in its own frame and
//!   turns the camera into that frame instead ([`crate::render::Domain::frame`]), so a rotated or
//!   flipped volume appears where its file says it is. Shear cannot be rendered that way: the
//!   nearest rotation is used and [`RawVolume::shear_deg`] reports what was dropped.
//! * 64-bit integer samples are converted to `f64`; they are exact up to 2^53 and the volume
//!   stores `f32` anyway.
//! * Sizes are checked before anything is allocated ([`decode::check_size`]): a volume may hold
//!   at most 2^31 − 1 samples and fit the memory limit [`ReadOptions::max_bytes`]; buffers grow
//!   only with the bytes actually present in the file (a header that claims more than the file
//!   holds fails with [`IoError::TooShort`], never with an out-of-memory abort).
//! * The payload must have exactly the size the header implies; missing bytes are
//!   [`IoError::TooShort`], extra bytes [`IoError::TooLong`] (extra bytes almost always mean the
//!   header's type or sizes are wrong), unless a format defines trailing bytes as allowed.
//! * Gzip streams are decompressed while they are read, never loaded twice.
//! * Every error is one line that names the file, says what is wrong and what to do.

pub mod dat;
pub mod decode;
pub mod dicom;
mod dicom_bounds;
mod header;
mod jpeg12;
pub mod mhd;
pub mod nifti;
pub mod npy;
pub mod nrrd;
pub mod raw;
#[cfg(test)]
mod test_support;
pub mod vtk;
pub mod write;
pub mod zarr;
mod zarr_bombs;

pub use decode::Elem;
pub(crate) use decode::{MAX_DEFLATE_RATIO, check_size, decode, describe, read_exact_stream};
pub use raw::RawSpec;

use std::fmt;
use std::io;
use std::path::Path;

use crate::lattice::Lattice;
pub use crate::volume::frame::Space;
use crate::volume::frame::{self, IDENTITY};
pub use crate::volume::{FrameAxis, Frames};
use crate::volume::{Layout, Normalize, RawSamples, Volume, VolumeError};

/// Largest sample count a file may declare (the [`Volume`] index limit).
pub const MAX_SAMPLES: u64 = i32::MAX as u64;

/// Errors reading a volume file. The `file` of each variant is the path as given (or the data
/// file a header points to), so the message is usable on its own.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The file could not be opened.
    #[error("{file}: cannot open: {source}; check the path and the file permissions")]
    Open {
        file: String,
        #[source]
        source: io::Error,
    },
    /// The path is a FIFO, socket or device where a regular file is needed: opening it could
    /// block for ever, or read without end.
    #[error(
        "{file}: is {kind}, not a regular file; give the file itself (bravais does not read volumes from pipes or devices)"
    )]
    NotRegular { file: String, kind: &'static str },
    /// A header's detached data file is not where the header says (`folder`, absolute).
    #[error(
        "{header}: data file '{name}' not found in {folder}; a relative data file is looked up in the folder of the header as named (beside a symlink, not its target), as Teem does: put the data there or fix the header's data file name"
    )]
    DataFileMissing {
        header: String,
        name: String,
        folder: String,
    },
    /// The file opened but reading it failed.
    #[error("{file}: cannot read: {source}; check that the file is complete and readable")]
    Read {
        file: String,
        #[source]
        source: io::Error,
    },
    /// The extension names no supported format.
    #[error(
        "{file}: unknown volume format {ext}; bravais reads .nrrd/.nhdr, .nii/.nii.gz, .hdr/.img (Analyze/NIfTI pairs, also .gz), .vtk, .mhd/.mha, .dat, .npy/.npz, DICOM (.dcm/.dicom, or a folder), .zarr (Zarr/OME-Zarr directories), and headerless .raw (or any name) with --dims X,Y,Z --type T"
    )]
    UnknownFormat { file: String, ext: String },
    /// The header is not valid (`place` is a line and field, or a header field).
    #[error("{file}: {place}: {reason}; fix the header")]
    Malformed {
        file: String,
        place: String,
        reason: String,
    },
    /// The file is valid but uses something bravais does not read.
    #[error("{file}: unsupported: {feature}; {hint}")]
    Unsupported {
        file: String,
        feature: String,
        hint: String,
    },
    /// Fewer data bytes than the header implies.
    #[error(
        "{file}: data too short: {what} need {expected} bytes, got {got}; the file is truncated or the header's sizes/type are wrong"
    )]
    TooShort {
        file: String,
        what: String,
        expected: u64,
        got: u64,
    },
    /// More data bytes than the header implies.
    #[error(
        "{file}: data too long: {what} need {expected} bytes, got {got}; the header's sizes/type do not match the data"
    )]
    TooLong {
        file: String,
        what: String,
        expected: u64,
        got: u64,
    },
    /// The gzip stream is corrupt or truncated.
    #[error(
        "{file}: gzip data is corrupt or truncated: {source}; re-compress or re-download the file"
    )]
    Gzip {
        file: String,
        #[source]
        source: io::Error,
    },
    /// `--frame` names a frame the file does not have.
    #[error(
        "{file}: has {count} {}(s), numbered 0 to {}, so there is no {} {frame}; pick one with --frame",
        axis.one(),
        count.saturating_sub(1),
        axis.one()
    )]
    NoSuchFrame {
        file: String,
        frame: u64,
        count: u64,
        axis: FrameAxis,
    },
    /// The declared size would need more memory than the limit allows.
    #[error(
        "{file}: {what} need {need} bytes of memory, over the limit of {limit}; raise it with --max-memory or BRAVAIS_MAX_MEMORY (e.g. 16G), or crop the volume"
    )]
    MemoryLimit {
        file: String,
        what: String,
        need: u64,
        limit: u64,
    },
    /// A file could not be written.
    #[error("{file}: cannot write: {source}; check the folder exists and is writable")]
    Write {
        file: String,
        #[source]
        source: io::Error,
    },
    /// A folder without volume files of its own, or a DICOMDIR, with series below it: one
    /// line for the folder, then one per series with the command that opens it.
    #[error("{file}: {what}; open one of them:{}", list.iter().map(|l| format!("\n  {l}")).collect::<String>())]
    SeriesBelow {
        file: String,
        what: String,
        list: Vec<String>,
    },
    /// The samples were read but do not make a valid volume (e.g. NaN samples).
    #[error("{file}: {source}")]
    Volume {
        file: String,
        #[source]
        source: VolumeError,
    },
}

impl IoError {
    /// A failed read of `file`'s byte stream: a gzip error when the stream is compressed, a
    /// plain read error otherwise.
    pub(crate) fn stream(file: &str, gzip: bool, source: io::Error) -> IoError {
        let file = file.to_string();
        if gzip {
            IoError::Gzip { file, source }
        } else {
            IoError::Read { file, source }
        }
    }
}

/// How the readers read: the memory limit, and the layout of headerless raw files.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// Most bytes the samples of one volume may take once decoded; checked against the header's
    /// declared sizes before anything is allocated.
    pub max_bytes: u64,
    /// Read the file as headerless raw data with this layout, whatever its name.
    pub raw: Option<RawSpec>,
    /// What to do with NaN and infinite samples.
    pub non_finite: NonFinite,
    /// Which 3D frame of a 4D (or multi-component) file to read; `None` reads frame 0.
    pub frame: Option<usize>,
    /// DICOM: the series to open in a folder of several, by SeriesInstanceUID or 0-based index.
    pub series: Option<String>,
    /// DICOM: the acquisition (AcquisitionNumber) to open when slices of several share
    /// positions.
    pub acquisition: Option<i64>,
    /// Which level of a multiscale pyramid to read (OME-Zarr; 0 is the finest); `None` takes the
    /// finest whose frame fits [`ReadOptions::max_bytes`].
    pub level: Option<usize>,
}

/// What loading does with non-finite (NaN, ±∞) samples of a floating-point file.
///
/// Resampling and registration tools write NaN outside the field of view, so by default a
/// non-finite sample means *no data* ([`NonFinite::NoData`]): it is left out of the value range
/// (an infinity would otherwise flatten it), and the renderer treats every reconstruction that
/// reads it as no data — transparent in DVR, left out of MIP/MinIP/average, never an isosurface
/// crossing (`render` module documentation). The command line reports the count once. Refusing
/// (`--non-finite error`) and replacing (`zero`, `min`, `max`, a value) are explicit choices
/// (`--non-finite`, or `volume.non_finite` in a scene).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum NonFinite {
    /// Keep them as no data (NaN; infinities become NaN too).
    #[default]
    NoData,
    /// Refuse the file ([`crate::volume::VolumeError::NonFinite`]).
    Reject,
    /// Replace each with this raw value.
    Value(f64),
    /// Replace each with the smallest finite sample.
    Min,
    /// Replace each with the largest finite sample.
    Max,
}

impl std::str::FromStr for NonFinite {
    type Err = String;
    /// `no-data`, `error`, `zero`, `min`, `max` or a finite number.
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            // (not `nan`: NaN is what is replaced, never a replacement)
            "no-data" | "nodata" => Ok(NonFinite::NoData),
            "error" | "reject" => Ok(NonFinite::Reject),
            "zero" => Ok(NonFinite::Value(0.0)),
            "min" => Ok(NonFinite::Min),
            "max" => Ok(NonFinite::Max),
            t => match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(NonFinite::Value(v)),
                _ => Err(format!(
                    "'{s}' is not a replacement for non-finite samples (expected no-data, error, zero, min, max or a finite number)"
                )),
            },
        }
    }
}

impl NonFinite {
    /// `samples` with every non-finite value replaced as `self` says, and how many were; the
    /// samples untouched for [`NonFinite::Reject`], for integer types, or when all are finite.
    /// A volume with no finite sample at all takes 0 for `min`/`max`; [`NonFinite::NoData`]
    /// makes every non-finite sample NaN.
    pub fn apply(self, samples: RawSamples) -> (RawSamples, usize) {
        fn fix<T: Copy + PartialOrd>(v: &mut [T], ok: impl Fn(T) -> bool, with: T) -> usize {
            let mut n = 0;
            for x in v.iter_mut().filter(|x| !ok(**x)) {
                *x = with;
                n += 1;
            }
            n
        }
        fn pick<T: Copy + PartialOrd + Into<f64>>(
            v: &[T],
            ok: impl Fn(T) -> bool,
            how: NonFinite,
        ) -> f64 {
            let finite = v.iter().copied().filter(|x| ok(*x)).map(Into::into);
            match how {
                NonFinite::NoData => f64::NAN,
                NonFinite::Value(x) => x,
                NonFinite::Min => finite
                    .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.min(x))))
                    .unwrap_or(0.0),
                NonFinite::Max => finite
                    .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
                    .unwrap_or(0.0),
                NonFinite::Reject => unreachable!("reject replaces nothing"),
            }
        }
        match (self, samples) {
            (NonFinite::Reject, s) => (s, 0),
            (how, RawSamples::F32(mut v)) => {
                if v.iter().all(|x| x.is_finite()) {
                    return (RawSamples::F32(v), 0);
                }
                let with = pick(&v, f32::is_finite, how) as f32;
                let n = fix(&mut v, f32::is_finite, with);
                (RawSamples::F32(v), n)
            }
            (how, RawSamples::F64(mut v)) => {
                if v.iter().all(|x| x.is_finite()) {
                    return (RawSamples::F64(v), 0);
                }
                let with = pick(&v, f64::is_finite, how);
                let n = fix(&mut v, f64::is_finite, with);
                (RawSamples::F64(v), n)
            }
            (_, s) => (s, 0),
        }
    }
}

impl Default for ReadOptions {
    /// The memory limit from `BRAVAIS_MAX_MEMORY` when it is set and valid, else
    /// [`default_memory_limit`].
    fn default() -> Self {
        let max_bytes = std::env::var("BRAVAIS_MAX_MEMORY")
            .ok()
            .and_then(|v| parse_bytes(&v).ok())
            .unwrap_or_else(default_memory_limit);
        ReadOptions {
            max_bytes,
            raw: None,
            non_finite: NonFinite::NoData,
            frame: None,
            series: None,
            acquisition: None,
            level: None,
        }
    }
}

/// Half the machine's physical memory (`MemTotal` of `/proc/meminfo`), at least 1 GiB; 8 GiB
/// where the total cannot be read.
pub fn default_memory_limit() -> u64 {
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
        m.lines()
            .find_map(|l| l.strip_prefix("MemTotal:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            .map(|kb| kb * 1024)
    });
    total.map_or(8 << 30, |t| (t / 2).max(1 << 30))
}

/// Parses a byte count: a plain number, or one with a `K`, `M`, `G` or `T` suffix (powers of
/// 1024; an optional trailing `B` or `iB` is accepted), e.g. `512M`, `16G`, `1.5GiB`.
pub fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let upper = t.to_ascii_uppercase();
    let body = upper
        .strip_suffix("IB")
        .or_else(|| upper.strip_suffix('B'))
        .unwrap_or(&upper);
    let (num, mult) = match body.chars().last() {
        Some('K') => (&body[..body.len() - 1], 1u64 << 10),
        Some('M') => (&body[..body.len() - 1], 1 << 20),
        Some('G') => (&body[..body.len() - 1], 1 << 30),
        Some('T') => (&body[..body.len() - 1], 1 << 40),
        _ => (body, 1),
    };
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a byte count (expected e.g. 4G, 512M or 1000000)"))?;
    if !(v.is_finite() && v > 0.0) || v * mult as f64 > u64::MAX as f64 {
        return Err(format!("'{s}' is not a positive byte count"));
    }
    Ok((v * mult as f64) as u64)
}

/// How [`load`] turns samples into a [`Volume`].
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LoadOptions {
    /// Mapping of raw values to `[0, 1]`.
    pub normalize: Normalize,
    /// Storage scheme of the volume in memory (irrelevant for CC); `None` takes the measured
    /// default of the volume's lattice ([`Layout::default_for`]), whatever the file's scheme.
    pub layout: Option<Layout>,
    /// How the file is read.
    pub read: ReadOptions,
}

/// A file format bravais reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// NRRD, attached (`.nrrd`) or detached header (`.nhdr`); CC, or BCC/FCC with bravais keys.
    Nrrd,
    /// NIfTI-1 or NIfTI-2: single file (`.nii`, `.nii.gz`) or header/image pair (`.hdr`, `.img`).
    Nifti,
    /// Legacy VTK `STRUCTURED_POINTS` (`.vtk`).
    Vtk,
    /// MetaImage (`.mhd` with a data file, `.mha` attached).
    MetaImage,
    /// Voreen / Inviwo `.dat` header with a raw data file.
    Dat,
    /// numpy `.npy` or `.npz` (the first array, or the only one).
    Npy,
    /// Headerless raw samples described by a [`RawSpec`].
    Raw,
    /// DICOM: a folder (one series), a `.dcm` file, or a file with the `DICM` marker.
    Dicom,
    /// A Zarr (v2 or v3) or OME-Zarr store: a directory.
    Zarr,
}

impl Format {
    /// The format implied by the file name's extension (case-insensitive); `.raw` is
    /// headerless raw, which needs a [`RawSpec`]. A name ending in `.zarr`, or a directory with
    /// Zarr metadata in it, is Zarr ([`zarr::is_zarr`]); any other folder is DICOM, and so is a
    /// file of another name with the DICOM marker ([`dicom::has_marker`]).
    pub fn from_path(path: &Path) -> Option<Format> {
        if zarr::is_zarr(path) {
            return Some(Format::Zarr);
        }
        if path.is_dir() {
            return Some(Format::Dicom);
        }
        Format::from_name(path).or_else(|| dicom::has_marker(path).then_some(Format::Dicom))
    }

    /// [`Format::from_path`] by the name alone.
    fn from_name(path: &Path) -> Option<Format> {
        let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
        let name = name
            .strip_suffix(".gz")
            .filter(|n| n.ends_with(".nii") || n.ends_with(".hdr") || n.ends_with(".img"))
            .unwrap_or(&name);
        let ext = name.rsplit_once('.')?.1;
        Some(match ext {
            "nrrd" | "nhdr" => Format::Nrrd,
            "nii" | "hdr" | "img" => Format::Nifti,
            "vtk" => Format::Vtk,
            "mhd" | "mha" => Format::MetaImage,
            "dat" => Format::Dat,
            "npy" | "npz" => Format::Npy,
            "raw" => Format::Raw,
            "dcm" | "dicom" => Format::Dicom,
            _ => return None,
        })
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Nrrd => "NRRD",
            Format::Nifti => "NIfTI",
            Format::Vtk => "legacy VTK",
            Format::MetaImage => "MetaImage",
            Format::Dat => "Voreen/Inviwo .dat",
            Format::Npy => "numpy",
            Format::Raw => "headerless raw",
            Format::Dicom => "DICOM",
            Format::Zarr => "Zarr",
        })
    }
}

/// Spacing, origin and axis directions (row `a`: the world-space unit vector of file axis `a`)
/// of a volume, as a reader takes them from its header.
pub(crate) type Geometry = ([f64; 3], [f64; 3], [[f64; 3]; 3]);

/// A volume as stored in a file: samples in file order and the geometry the file declares.
#[derive(Clone, Debug)]
pub struct RawVolume {
    /// The lattice (CC unless a bravais NRRD says otherwise).
    pub lattice: Lattice,
    /// How the cosets are ordered in [`RawVolume::samples`] (CC: irrelevant).
    pub layout: Layout,
    /// Samples per axis (per coset for BCC/FCC).
    pub dims: [usize; 3],
    /// Sample spacing per axis (positive, finite); the coset spacing for BCC/FCC.
    pub spacing: [f64; 3],
    /// World position of sample (0, 0, 0) of coset 0.
    pub origin: [f64; 3],
    /// `direction[a]` is the world-space unit vector of file axis `a` ([`IDENTITY`] when the
    /// format stores none). Not necessarily orthogonal (sheared files).
    pub direction: [[f64; 3]; 3],
    /// What `origin` and `direction` are coordinates of: the patient frame (always RAS+: a
    /// reader converts LPS and LAS files), a physical frame, or index space ([`Space`]).
    pub space: Space,
    /// When the samples are in units the file defines (a DICOM Modality LUT: `HU` for CT;
    /// NIfTI `scl_slope`/`scl_inter`): the unit's name, empty when the file names none. Such a
    /// volume's iso values, windows and transfer functions are given and shown in those units
    /// by default (scene `values = "raw"`).
    pub units: Option<String>,
    /// The display windows the file recommends, in raw values (DICOM WindowCenter and
    /// WindowWidth, first of several first; [`crate::volume::window`]).
    pub windows: Vec<crate::volume::window::ValueWindow>,
    /// The samples, x fastest, after any rescale the format defines (NIfTI `scl_slope`).
    pub samples: RawSamples,
    /// The frames the file holds (time points, components: every axis past the three spatial
    /// ones, flattened in file order) and the one read, [`ReadOptions::frame`]; `(1, 0)` for
    /// a 3D file.
    pub frames: Frames,
    /// When the samples are the coefficients of a spline rather than samples of a field
    /// (`bravais convert --prefilter SPLINE`; the NRRD keys `bravais.coefficients` and
    /// `bravais.sample_range`).
    pub coefficients: Option<CoefficientsOf>,
    /// What a person should know about how the file was read (a DICOM series' time axis,
    /// acquisitions, dose units, sibling slices); `info` prints them, the renderer warns them.
    pub notes: Vec<String>,
}

/// What a file of spline coefficients holds: the spline (a filter name, checked when a filter
/// is built: `recon::build::check_volume`) and the raw range of the samples they were solved
/// from, which normalises the volume as the samples would have been (coefficients overshoot
/// the samples' range near edges, so their own range would shift every transfer function).
#[derive(Clone, Debug, PartialEq)]
pub struct CoefficientsOf {
    pub spline: String,
    pub sample_range: (f64, f64),
}

/// Frame [`ReadOptions::frame`] (0 when not given) of the `count` frames of `file` along an
/// `axis` of that kind, or [`IoError::NoSuchFrame`].
pub(crate) fn pick_frame(
    file: &Path,
    (count, axis): (u64, FrameAxis),
    opts: &ReadOptions,
) -> Result<Frames, IoError> {
    let index = opts.frame.unwrap_or(0) as u64;
    if index >= count {
        return Err(IoError::NoSuchFrame {
            file: file.display().to_string(),
            frame: index,
            count,
            axis,
        });
    }
    Ok(Frames {
        count: count as usize,
        index: index as usize,
        axis,
        asked: opts.frame.is_some(),
    })
}

impl RawVolume {
    /// A CC volume with axis-aligned geometry.
    pub fn cc(dims: [usize; 3], spacing: [f64; 3], origin: [f64; 3], samples: RawSamples) -> Self {
        RawVolume {
            lattice: Lattice::Cc,
            layout: Layout::Separate,
            dims,
            spacing,
            origin,
            direction: IDENTITY,
            space: Space::Index,
            units: None,
            windows: Vec::new(),
            samples,
            frames: Frames::ONE,
            coefficients: None,
            notes: Vec::new(),
        }
    }

    /// A CC volume of the sizes a header declares, placed as its `geometry` says.
    pub(crate) fn placed(dims: [u64; 3], geometry: Geometry, samples: RawSamples) -> Self {
        let (spacing, origin, direction) = geometry;
        RawVolume {
            direction,
            ..RawVolume::cc(dims.map(|d| d as usize), spacing, origin, samples)
        }
    }

    /// The rotation (or rotation with reflection) the renderer uses for [`RawVolume::direction`]:
    /// the orthogonal matrix nearest to it (polar decomposition), as rows of world-space axis
    /// vectors.
    pub fn frame(&self) -> [[f64; 3]; 3] {
        frame::nearest_orthogonal(self.direction)
    }

    /// How far [`RawVolume::direction`] is from orthogonal: the largest deviation from 90° between
    /// two axes, in degrees (0 for every unsheared file).
    pub fn shear_deg(&self) -> f64 {
        frame::shear_deg(self.direction)
    }

    /// Builds the [`Volume`]; `file` names the source in errors.
    pub fn into_volume(self, file: &Path, opts: &LoadOptions) -> Result<Volume, IoError> {
        let frame = self.frame();
        let layout = opts.layout.unwrap_or(Layout::default_for(self.lattice));
        let samples = match self.layout {
            Layout::Interleaved if self.lattice != Lattice::Cc => {
                self.samples.deinterleaved(self.lattice.cosets())
            }
            _ => self.samples,
        };
        let (samples, replaced) = opts.read.non_finite.apply(samples);
        // Coefficients are normalised by the range of the samples they came from, unless the
        // reader asked for a range of its own.
        let normalize = match (&self.coefficients, opts.normalize) {
            (Some(c), Normalize::DataRange | Normalize::TypeRange)
                if c.sample_range.1 > c.sample_range.0 =>
            {
                Normalize::Fixed(c.sample_range.0, c.sample_range.1)
            }
            (_, n) => n,
        };
        let spline = self.coefficients.map(|c| c.spline);
        let no_data = opts.read.non_finite == NonFinite::NoData && replaced > 0;
        let build = if no_data {
            Volume::with_no_data
        } else {
            Volume::new
        };
        build(
            self.lattice,
            self.dims,
            self.spacing,
            self.origin,
            layout,
            &samples,
            normalize,
        )
        .map(|v| {
            v.with_frame(frame)
                .with_space(self.space)
                .with_units(self.units)
                .with_windows(self.windows)
                .with_frames(self.frames)
                .with_coefficients_of(spline)
                .with_notes(self.notes)
        })
        .map_err(|source| IoError::Volume {
            file: file.display().to_string(),
            source,
        })
    }
}

/// Reads a volume file into a [`Volume`].
pub fn load(path: &Path, opts: &LoadOptions) -> Result<Volume, IoError> {
    load_raw(path, &opts.read)?.into_volume(path, opts)
}

/// Reads a volume file without normalising it: the format from [`ReadOptions::raw`] (headerless
/// raw) or else from the file name.
pub fn load_raw(path: &Path, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    // A FIFO or device named like a volume would block the reader on open.
    decode::regular(path, &path.display().to_string())?;
    if let Some(spec) = &opts.raw {
        return raw::read(path, spec, opts);
    }
    match Format::from_path(path) {
        Some(Format::Nrrd) => nrrd::read(path, opts),
        Some(Format::Nifti) => nifti::read(path, opts),
        Some(Format::Vtk) => vtk::read(path, opts),
        Some(Format::MetaImage) => mhd::read(path, opts),
        Some(Format::Dat) => dat::read(path, opts),
        Some(Format::Npy) => npy::read(path, opts),
        Some(Format::Dicom) => dicom::read(path, opts),
        Some(Format::Zarr) => zarr::read(path, opts),
        Some(Format::Raw) => Err(IoError::Unsupported {
            file: path.display().to_string(),
            feature: "headerless raw data without a description".into(),
            hint: "give its layout: --dims X,Y,Z --type u8|i8|u16|i16|u32|i32|f32|f64 [--endian little|big]".into(),
        }),
        None => Err(IoError::UnknownFormat {
            file: path.display().to_string(),
            ext: match path.extension() {
                Some(e) => format!("'.{}'", e.to_string_lossy()),
                None => "(the name has no extension)".to_string(),
            },
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dispatch_on_extension() {
        assert_eq!(Format::from_path(Path::new("a/b.NRRD")), Some(Format::Nrrd));
        assert_eq!(Format::from_path(Path::new("b.nhdr")), Some(Format::Nrrd));
        assert_eq!(Format::from_path(Path::new("b.nii")), Some(Format::Nifti));
        assert_eq!(
            Format::from_path(Path::new("b.Nii.Gz")),
            Some(Format::Nifti)
        );
        assert_eq!(
            Format::from_path(Path::new("b.hdr.gz")),
            Some(Format::Nifti)
        );
        assert_eq!(Format::from_path(Path::new("b.VTK")), Some(Format::Vtk));
        assert_eq!(
            Format::from_path(Path::new("b.mha")),
            Some(Format::MetaImage)
        );
        assert_eq!(Format::from_path(Path::new("b.npz")), Some(Format::Npy));
        assert_eq!(Format::from_path(Path::new("b.dat")), Some(Format::Dat));
        assert_eq!(Format::from_path(Path::new("b.raw")), Some(Format::Raw));
        assert_eq!(Format::from_path(Path::new("b.ZARR")), Some(Format::Zarr));
        assert_eq!(Format::from_path(Path::new("b.zarr/")), Some(Format::Zarr));
        assert_eq!(Format::from_path(Path::new("b.gz")), None);
        assert_eq!(Format::from_path(Path::new("b.vtk.gz")), None);
        let e = load(Path::new("dir/volume.tif"), &LoadOptions::default()).unwrap_err();
        let m = e.to_string();
        assert!(matches!(e, IoError::UnknownFormat { .. }));
        assert!(
            m.starts_with("dir/volume.tif: unknown volume format '.tif'"),
            "{m}"
        );
        let e = load(Path::new("dir/v.raw"), &LoadOptions::default()).unwrap_err();
        assert!(e.to_string().contains("--dims X,Y,Z --type"), "{e}");
        assert!(
            m.contains(".nrrd") && m.contains(".nii.gz") && m.contains(".npz"),
            "{m}"
        );
        let e = load(Path::new("noext"), &LoadOptions::default()).unwrap_err();
        assert!(e.to_string().contains("no extension"), "{e}");
    }

    #[test]
    fn missing_file_names_the_file() {
        let e = load(Path::new("/nonexistent/x.nii.gz"), &LoadOptions::default()).unwrap_err();
        assert!(matches!(e, IoError::Open { .. }));
        assert!(
            e.to_string()
                .starts_with("/nonexistent/x.nii.gz: cannot open"),
            "{e}"
        );
    }
}
