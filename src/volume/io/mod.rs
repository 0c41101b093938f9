//! Readers for volume files: NRRD ([`nrrd`], `.nrrd`, `.nhdr`) and NIfTI-1 ([`nifti`], `.nii`,
//! `.nii.gz`).
//!
//! [`load`] picks the reader from the file extension (case-insensitive) and builds a CC
//! [`Volume`]; [`load_raw`] stops one step earlier and returns the samples as stored in the file
//! ([`RawVolume`]), which is what the cross-checks against Teem and nibabel compare.
//!
//! Common rules of both readers:
//!
//! * Axis order is x fastest, then y, then z, exactly as stored; no axis is flipped or permuted.
//! * Geometry is axis-aligned: bravais keeps a spacing per axis and an origin. Where a file stores
//!   a rotation or shear (NRRD `space directions`, NIfTI qform/sform) the spacing is the length of
//!   each axis vector and the rotation is ignored (see each module for the exact rule).
//! * 64-bit integer samples (NRRD `int64`/`uint64`, NIfTI datatypes 1024/1280) are converted to
//!   `f64`; they are exact up to 2^53 and the volume stores `f32` anyway.
//! * Sizes are checked before anything is allocated: a volume may hold at most 2^31 − 1 samples,
//!   and buffers grow only with the bytes actually present in the file (a header that claims more
//!   than the file holds fails with [`IoError::TooShort`], never with an out-of-memory abort).
//! * The payload must have exactly the size the header implies; missing bytes are
//!   [`IoError::TooShort`], extra bytes [`IoError::TooLong`] (extra bytes almost always mean the
//!   header's type or sizes are wrong). NRRD `byte skip: -1` is the one way to ignore leading bytes.
//! * Every error is one line that names the file, says what is wrong and what to do.

pub mod nifti;
pub mod nrrd;

use std::fmt;
use std::io::{self, Read};
use std::path::Path;

use crate::lattice::Lattice;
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
    /// The file opened but reading it failed.
    #[error("{file}: cannot read: {source}; check that the file is complete and readable")]
    Read {
        file: String,
        #[source]
        source: io::Error,
    },
    /// The extension names no supported format.
    #[error(
        "{file}: unknown volume format {ext}; supported are .nrrd and .nhdr (NRRD), .nii and .nii.gz (NIfTI-1)"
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

/// How [`load`] turns samples into a [`Volume`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LoadOptions {
    /// Mapping of raw values to `[0, 1]`.
    pub normalize: Normalize,
    /// Storage scheme of the volume (irrelevant for CC, kept for symmetry with BCC/FCC).
    pub layout: Layout,
}

/// A file format bravais reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// NRRD, attached (`.nrrd`) or detached header (`.nhdr`).
    Nrrd,
    /// NIfTI-1 single file, plain (`.nii`) or gzip-compressed (`.nii.gz`).
    Nifti,
}

impl Format {
    /// The format implied by the file name's extension (case-insensitive).
    pub fn from_path(path: &Path) -> Option<Format> {
        let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
        if name.ends_with(".nrrd") || name.ends_with(".nhdr") {
            Some(Format::Nrrd)
        } else if name.ends_with(".nii") || name.ends_with(".nii.gz") {
            Some(Format::Nifti)
        } else {
            None
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Nrrd => "NRRD",
            Format::Nifti => "NIfTI-1",
        })
    }
}

/// A CC volume as stored in a file: samples in file order (x fastest) and axis-aligned geometry.
#[derive(Clone, Debug)]
pub struct RawVolume {
    /// Samples per axis.
    pub dims: [usize; 3],
    /// Sample spacing per axis (positive, finite).
    pub spacing: [f64; 3],
    /// World position of sample (0, 0, 0).
    pub origin: [f64; 3],
    /// The samples, x fastest, after any rescale the format defines (NIfTI `scl_slope`).
    pub samples: RawSamples,
}

impl RawVolume {
    /// Builds the CC [`Volume`]; `file` names the source in errors.
    pub fn into_volume(self, file: &Path, opts: &LoadOptions) -> Result<Volume, IoError> {
        Volume::new(
            Lattice::Cc,
            self.dims,
            self.spacing,
            self.origin,
            opts.layout,
            &self.samples,
            opts.normalize,
        )
        .map_err(|source| IoError::Volume {
            file: file.display().to_string(),
            source,
        })
    }
}

/// Reads a volume file (format from the extension) into a CC [`Volume`].
pub fn load(path: &Path, opts: &LoadOptions) -> Result<Volume, IoError> {
    load_raw(path)?.into_volume(path, opts)
}

/// Reads a volume file (format from the extension) without normalising it.
pub fn load_raw(path: &Path) -> Result<RawVolume, IoError> {
    match Format::from_path(path) {
        Some(Format::Nrrd) => nrrd::read(path),
        Some(Format::Nifti) => nifti::read(path),
        None => Err(IoError::UnknownFormat {
            file: path.display().to_string(),
            ext: match path.extension() {
                Some(e) => format!("'.{}'", e.to_string_lossy()),
                None => "(the name has no extension)".to_string(),
            },
        }),
    }
}

// ---------------------------------------------------------------------------------------------
// Shared helpers for the readers.

/// Sample element types as they occur in files (64-bit integers are converted to `f64`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Elem {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    U64,
    I64,
    F32,
    F64,
}

impl Elem {
    pub(crate) fn size(self) -> usize {
        match self {
            Elem::U8 | Elem::I8 => 1,
            Elem::U16 | Elem::I16 => 2,
            Elem::U32 | Elem::I32 | Elem::F32 => 4,
            Elem::U64 | Elem::I64 | Elem::F64 => 8,
        }
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Elem::U8 => "u8",
            Elem::I8 => "i8",
            Elem::U16 => "u16",
            Elem::I16 => "i16",
            Elem::U32 => "u32",
            Elem::I32 => "i32",
            Elem::U64 => "u64",
            Elem::I64 => "i64",
            Elem::F32 => "f32",
            Elem::F64 => "f64",
        }
    }
}

/// Decodes `bytes` (a whole number of elements) into samples.
pub(crate) fn decode(bytes: &[u8], elem: Elem, big_endian: bool) -> RawSamples {
    macro_rules! conv {
        ($t:ty, $n:literal) => {
            bytes
                .chunks_exact($n)
                .map(|c| {
                    let mut a = [0u8; $n];
                    a.copy_from_slice(c);
                    if big_endian {
                        <$t>::from_be_bytes(a)
                    } else {
                        <$t>::from_le_bytes(a)
                    }
                })
                .collect::<Vec<$t>>()
        };
    }
    match elem {
        Elem::U8 => RawSamples::U8(bytes.to_vec()),
        Elem::I8 => RawSamples::I8(bytes.iter().map(|&b| b as i8).collect()),
        Elem::U16 => RawSamples::U16(conv!(u16, 2)),
        Elem::I16 => RawSamples::I16(conv!(i16, 2)),
        Elem::U32 => RawSamples::U32(conv!(u32, 4)),
        Elem::I32 => RawSamples::I32(conv!(i32, 4)),
        Elem::U64 => RawSamples::F64(conv!(u64, 8).into_iter().map(|v| v as f64).collect()),
        Elem::I64 => RawSamples::F64(conv!(i64, 8).into_iter().map(|v| v as f64).collect()),
        Elem::F32 => RawSamples::F32(conv!(f32, 4)),
        Elem::F64 => RawSamples::F64(conv!(f64, 8)),
    }
}

/// Product of `sizes` as a sample count, refusing more than [`MAX_SAMPLES`].
pub(crate) fn sample_count(file: &Path, sizes: &[u64], hint: &str) -> Result<u64, IoError> {
    let total = sizes.iter().try_fold(1u64, |a, &s| a.checked_mul(s));
    match total {
        Some(t) if t <= MAX_SAMPLES => Ok(t),
        _ => Err(IoError::Unsupported {
            file: file.display().to_string(),
            feature: format!(
                "sizes {} make {} samples, more than the {MAX_SAMPLES} bravais can hold",
                sizes
                    .iter()
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>()
                    .join("×"),
                total.map_or_else(|| "over 2^64".to_string(), |t| t.to_string())
            ),
            hint: hint.to_string(),
        }),
    }
}

/// A description like `103×94×161 u16 samples` for size errors.
pub(crate) fn describe(dims: &[u64], elem: Elem) -> String {
    format!(
        "{} {} samples",
        dims.iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join("×"),
        elem.name()
    )
}

/// Reads exactly `need` bytes from a decompressing reader, then checks that the stream ends.
/// `cap_hint` bounds the initial allocation (the buffer grows only with bytes actually read).
pub(crate) fn read_exact_stream<R: Read>(
    mut r: R,
    need: u64,
    cap_hint: u64,
    file: &str,
    what: &str,
    gzip: bool,
) -> Result<Vec<u8>, IoError> {
    let err = |source| IoError::stream(file, gzip, source);
    let cap = need.min(cap_hint).min(MAX_SAMPLES * 8);
    let mut buf = Vec::with_capacity(usize::try_from(cap).unwrap_or(0));
    (&mut r).take(need).read_to_end(&mut buf).map_err(err)?;
    let got = buf.len() as u64;
    if got < need {
        return Err(IoError::TooShort {
            file: file.to_string(),
            what: what.to_string(),
            expected: need,
            got,
        });
    }
    let extra = io::copy(&mut r, &mut io::sink()).map_err(err)?;
    if extra > 0 {
        return Err(IoError::TooLong {
            file: file.to_string(),
            what: what.to_string(),
            expected: need,
            got: need.saturating_add(extra),
        });
    }
    Ok(buf)
}

/// Largest expansion factor of deflate (about 1032:1); bounds what a gzip file can hold.
pub(crate) const MAX_DEFLATE_RATIO: u64 = 1032;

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
        assert_eq!(Format::from_path(Path::new("b.raw")), None);
        assert_eq!(Format::from_path(Path::new("b.gz")), None);
        let e = load(Path::new("dir/volume.vtk"), &LoadOptions::default()).unwrap_err();
        let m = e.to_string();
        assert!(matches!(e, IoError::UnknownFormat { .. }));
        assert!(
            m.starts_with("dir/volume.vtk: unknown volume format '.vtk'"),
            "{m}"
        );
        assert!(m.contains(".nrrd") && m.contains(".nii.gz"), "{m}");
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

    #[test]
    fn decode_endianness() {
        let b = [0x01, 0x02, 0x03, 0x04];
        match decode(&b, Elem::U16, true) {
            RawSamples::U16(v) => assert_eq!(v, vec![0x0102, 0x0304]),
            _ => panic!(),
        }
        match decode(&b, Elem::U16, false) {
            RawSamples::U16(v) => assert_eq!(v, vec![0x0201, 0x0403]),
            _ => panic!(),
        }
        match decode(&(-3i64).to_be_bytes(), Elem::I64, true) {
            RawSamples::F64(v) => assert_eq!(v, vec![-3.0]),
            _ => panic!(),
        }
    }

    #[test]
    fn absurd_sizes_are_refused() {
        let p = Path::new("h.nhdr");
        assert!(sample_count(p, &[1 << 40, 1 << 40, 1 << 40], "x").is_err());
        assert!(sample_count(p, &[2048, 2048, 1024], "x").is_err());
        assert_eq!(sample_count(p, &[2, 3, 4], "x").unwrap(), 24);
    }
}
