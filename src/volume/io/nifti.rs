//! NIfTI reader: NIfTI-1 and NIfTI-2, single files (`.nii`, `.nii.gz`) and header/image pairs
//! (`.hdr` + `.img`, either or both gzip-compressed), and Analyze 7.5 pairs.
//!
//! Rules:
//!
//! * Version and byte order come from `sizeof_hdr`: 348 is NIfTI-1 (or Analyze 7.5), 540
//!   NIfTI-2; whichever byte order reads it as 348 or 540 is the byte order of the header and
//!   the data. NIfTI-2 has the same fields as NIfTI-1 at other offsets and widths: 64-bit
//!   dimensions and `vox_offset`, `f64` pixdim, scaling, quaternion, offsets and sform rows.
//! * The magic says where the samples are: `n+1` / `n+2` in the same file at `vox_offset`
//!   (at least 352 / 544, the header plus the 4-byte extension flag; the extensions before it
//!   are skipped), `ni1` / `ni2` in a separate image file at `vox_offset` (any integer ≥ 0,
//!   normally 0). The NIfTI-2 magic must end in `\r\n\x1a\n`; other bytes there mean the file
//!   went through a line-end converting (text mode) transfer and is refused. A `.nii` name needs a
//!   single-file magic; a `.hdr` with a single-file magic holds its own samples. Whichever of `x.hdr` or `x.img` is opened, the other is looked for beside
//!   it: the same letter case first (`X.HDR` goes with `X.IMG`, `x.Hdr` with `x.Img`), then lower
//!   and upper case, each plain, `.gz` and `.GZ`; the header and the image may be compressed
//!   independently.
//! * **Analyze 7.5**: a 348-byte header without a NIfTI magic, in a pair (`.hdr`/`.img`), is read
//!   as Analyze 7.5, as the NIfTI-1 standard prescribes for such files: dimensions, datatype,
//!   pixdim and `vox_offset` as in NIfTI-1, the SPM scale factor (`funused1`, `funused2` at the
//!   NIfTI `scl_slope`/`scl_inter` offsets; a non-finite intercept counts as 0, like SPM2 and
//!   nibabel), identity orientation and origin 0. Analyze's orientation is ambiguous (the `orient`
//!   byte and SPM's `originator` are not reliable, and tools disagree on a left/right flip), so
//!   the volume is shown in file axis order; nibabel's Analyze affine (x flipped, origin at the
//!   centre) and SPM2's `glmax`/`cal_max` scaling fallback are not used. A `.nii` without a
//!   NIfTI magic is refused.
//! * `datatype`: 2 u8, 4 i16, 8 i32, 16 f32, 64 f64, 256 i8, 512 u16, 768 u32; 1024 i64 and
//!   1280 u64 are converted to `f64`. Complex, RGB and 128-bit types are refused.
//! * `dim[0]` is 3 to 7. `dim[1..=3]` are the sizes, x fastest. The dimensions past the third
//!   (time points, then components) make `dim[4]·…·dim[7]` frames, consecutive 3D blocks in the
//!   file; [`ReadOptions::frame`] picks one (frame 0 by default), the others are skipped while
//!   the stream is read and only one frame is ever in memory. They are called time points,
//!   channels (`dim[5]` and up, or a vector/RGB `intent_code`) or frames by [`frame_axis`].
//! * Geometry comes from **one** affine, chosen as nibabel's `get_best_affine` (`img.affine`)
//!   chooses it, so origin, spacing and direction always agree with each other and with nibabel:
//!   1. `sform_code > 0`: the sform (NIfTI-1 method 3). Origin = `srow_x[3], srow_y[3],
//!      srow_z[3]`; spacing of axis `i` = the length of column `i` of the 3×3 part; direction
//!      = that column divided by its length (it may be sheared: the renderer then uses the
//!      nearest rotation, see [`RawVolume::shear_deg`]).
//!   2. else `qform_code > 0`: the qform (method 2). Origin = `qoffset_x/y/z`; spacing =
//!      `|pixdim[1..=3]|`; direction = the columns of the rotation of the unit quaternion
//!      `(a, quatern_b, quatern_c, quatern_d)`, `a = √(1 − b² − c² − d²)`, with the z column
//!      negated when `qfac = pixdim[0]` is negative (a `qfac` of 0 counts as 1, as the standard
//!      says). `b² + c² + d²` may exceed 1 by rounding (up to 1e-6; `a` is then 0), not more.
//!   3. else: method 1, origin 0, spacing `|pixdim[1..=3]|`, identity directions. Here nibabel
//!      differs on purpose: its `img.affine` is then the Analyze-style base affine (x flipped,
//!      origin at the centre of the volume), a guess meant for Analyze files.
//!
//!   Negative codes are not defined by the standard and count as 0, as in the reference library
//!   nifti1_io (nibabel tests `!= 0` and would use such a transform). The standard leaves the
//!   choice between qform and sform to the reader; nibabel prefers the sform, and so does
//!   bravais (before NIfTI-2 support it took the origin from the qform first: the two choices
//!   differ only in files where both codes are set and the transforms disagree, which none of
//!   the shared test volumes does). The rotation is computed like nibabel's `quat2mat`, in
//!   `f64`. The world space is NIfTI's RAS+
//!   (x to the right, y anterior, z superior, in mm; scanner or template space as the code
//!   says). An affine whose axes are degenerate (a zero column, linearly dependent or
//!   non-finite columns, [`frame::validate`]), a non-finite origin, or a zero or non-finite
//!   pixdim that the chosen method uses is an error naming the field. `xyzt_units` are ignored.
//! * Scaling: when `scl_slope` is finite and non-zero, samples become `slope·v + inter` as `f64`
//!   (unless slope is 1 and inter 0, which keeps the stored type); a NaN or zero slope means no
//!   scaling (NaN is what many writers store for "unset"). A non-finite `scl_inter` with a valid
//!   slope is an error, as in nibabel.
//! * Gzip files may hold several concatenated gzip members (read with `MultiGzDecoder`). Of a
//!   `.hdr` only the header is read; anything after it (extensions) is ignored.

use std::io::{self, BufReader, Read};
use std::path::{Path, PathBuf};

use flate2::read::MultiGzDecoder;

use super::decode::read_frame_stream;
use super::decode::{open_sized, past_header, read_full};
use super::{
    Elem, IoError, MAX_DEFLATE_RATIO, RawVolume, ReadOptions, check_size, decode, describe,
};
use crate::volume::frame::{self, Axes, IDENTITY, Space};
use crate::volume::{FrameAxis, Frames};

/// Size of the NIfTI-1 (and Analyze 7.5) header.
const NIFTI1_BYTES: usize = 348;
/// Size of the NIfTI-2 header.
const NIFTI2_BYTES: usize = 540;
/// The 4 bytes after `n+2\0` / `ni2\0` that catch line-end conversions.
const NIFTI2_MAGIC_TAIL: &[u8; 4] = b"\r\n\x1a\n";
/// How far `b² + c² + d²` of the qform quaternion may exceed 1 (rounding of stored values).
const QUATERNION_SLACK: f64 = 1e-6;

/// The header's format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Version {
    Nifti1,
    Nifti2,
    Analyze,
}

impl Version {
    fn name(self) -> &'static str {
        match self {
            Version::Nifti1 => "NIfTI-1",
            Version::Nifti2 => "NIfTI-2",
            Version::Analyze => "Analyze 7.5",
        }
    }

    fn header_bytes(self) -> u64 {
        match self {
            Version::Nifti2 => NIFTI2_BYTES as u64,
            _ => NIFTI1_BYTES as u64,
        }
    }
}

/// What the opened file name says it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    /// `.nii`, `.nii.gz` (or any other name): header and samples in one file.
    Single,
    /// `.hdr`, `.hdr.gz`.
    Header,
    /// `.img`, `.img.gz`.
    Image,
}

impl Role {
    fn of(path: &Path) -> Role {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let name = name.strip_suffix(".gz").unwrap_or(&name);
        if name.ends_with(".hdr") {
            Role::Header
        } else if name.ends_with(".img") {
            Role::Image
        } else {
            Role::Single
        }
    }
}

/// One opened file: its byte stream (decompressed when the name ends in `.gz`).
struct Source {
    file: String,
    r: Box<dyn Read>,
    gz: bool,
    /// Most bytes the stream can hold: the file size, or the gzip expansion limit.
    max_len: u64,
}

fn open(path: &Path) -> Result<Source, IoError> {
    let file = path.display().to_string();
    let (f, len) = open_sized(path, &file)?;
    let gz = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase().ends_with(".gz"))
        .unwrap_or(false);
    let r = BufReader::with_capacity(1 << 16, f);
    Ok(if gz {
        Source {
            file,
            r: Box::new(MultiGzDecoder::new(r)),
            gz,
            max_len: len.saturating_mul(MAX_DEFLATE_RATIO),
        }
    } else {
        Source {
            file,
            r: Box::new(r),
            gz,
            max_len: len,
        }
    })
}

/// The names the partner of `path` may have (`want`: `"hdr"` or `"img"`), most likely first:
/// the extension in the letter case of `path`'s, then lower and upper case; each with the
/// compression suffix of `path`, then plain, `.gz` and `.GZ`.
fn partner_names(path: &Path, want: &str) -> Vec<PathBuf> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let lower = name.to_ascii_lowercase();
    let (body, gz) = if lower.ends_with(".gz") {
        (&name[..name.len() - 3], &name[name.len() - 3..])
    } else {
        (&name[..], "")
    };
    if body.len() < 4 || !body.is_char_boundary(body.len() - 4) {
        return Vec::new();
    }
    let (stem, ext) = body.split_at(body.len() - 4); // ext includes the dot
    let same_case: String = ext
        .chars()
        .skip(1)
        .zip(want.chars())
        .map(|(e, w)| {
            if e.is_ascii_uppercase() {
                w.to_ascii_uppercase()
            } else {
                w
            }
        })
        .collect();
    let mut out: Vec<PathBuf> = Vec::new();
    for e in [same_case, want.to_string(), want.to_ascii_uppercase()] {
        for z in [gz, "", ".gz", ".GZ"] {
            let p = path.with_file_name(format!("{stem}.{e}{z}"));
            if !out.contains(&p) {
                out.push(p);
            }
        }
    }
    out
}

/// The existing partner file of `path`, or an [`IoError::Open`] for the most likely name that
/// says why it is needed.
fn find_partner(path: &Path, want: &str, why: &str) -> Result<PathBuf, IoError> {
    let names = partner_names(path, want);
    if let Some(p) = names.iter().find(|p| p.is_file()) {
        return Ok(p.clone());
    }
    let first = names
        .first()
        .cloned()
        .unwrap_or_else(|| path.with_extension(want));
    Err(IoError::Open {
        file: first.display().to_string(),
        source: io::Error::new(
            io::ErrorKind::NotFound,
            format!(
                "no such file ({why}; also looked for upper/lower case and .gz variants of the name)"
            ),
        ),
    })
}

/// The header fields bravais uses, widened to the NIfTI-2 types.
#[derive(Clone, Debug)]
struct Header {
    version: Version,
    /// The samples are in a separate image file (magic `ni1`/`ni2`, or Analyze).
    pair: bool,
    big: bool,
    dim: [i64; 8],
    datatype: i16,
    /// `intent_code` (0 for Analyze, which keeps other fields there).
    intent: i32,
    pixdim: [f64; 8],
    vox_offset: f64,
    slope: f64,
    inter: f64,
    qform_code: i32,
    sform_code: i32,
    quatern: [f64; 3],
    qoffset: [f64; 3],
    srow: [[f64; 4]; 3],
}

/// Header bytes read in the file's byte order.
struct Fields<'a> {
    b: &'a [u8],
    big: bool,
}

macro_rules! field {
    ($name:ident, $t:ty) => {
        fn $name(&self, off: usize) -> $t {
            const N: usize = std::mem::size_of::<$t>();
            let mut a = [0u8; N];
            a.copy_from_slice(&self.b[off..off + N]);
            if self.big {
                <$t>::from_be_bytes(a)
            } else {
                <$t>::from_le_bytes(a)
            }
        }
    };
}

impl Fields<'_> {
    field!(i16, i16);
    field!(i32, i32);
    field!(i64, i64);
    field!(f32, f32);
    field!(f64, f64);
}

/// Reads into `buf` until it is full or the stream ends ([`read_full`]); returns the bytes read.
fn fill<R: Read>(r: &mut R, buf: &mut [u8], file: &str, gz: bool) -> Result<usize, IoError> {
    read_full(r, buf).map_err(|e| IoError::stream(file, gz, e))
}

fn malformed(file: &str, field: &str, reason: String) -> IoError {
    IoError::Malformed {
        file: file.to_string(),
        place: format!("header field '{field}'"),
        reason,
    }
}

fn unsupported(file: &str, feature: String, hint: &str) -> IoError {
    IoError::Unsupported {
        file: file.to_string(),
        feature,
        hint: hint.to_string(),
    }
}

fn show_magic(m: &[u8]) -> String {
    let s: String = m
        .iter()
        .map(|&c| {
            if (0x20..0x7f).contains(&c) {
                (c as char).to_string()
            } else {
                format!("\\x{c:02x}")
            }
        })
        .collect();
    format!("\"{}\"", s.trim_end_matches("\\x00"))
}

/// Reads and decodes the header. `pair_name`: the file is named `.hdr`/`.img`, where a header
/// without NIfTI magic is Analyze 7.5 (in a `.nii` it is an error).
fn read_header<R: Read>(
    r: &mut R,
    file: &str,
    gz: bool,
    pair_name: bool,
) -> Result<Header, IoError> {
    let mut b = [0u8; NIFTI2_BYTES];
    let mut got = fill(r, &mut b[..NIFTI1_BYTES], file, gz)?;
    let sizeof = |big: bool| {
        let a = [b[0], b[1], b[2], b[3]];
        if big {
            i32::from_be_bytes(a)
        } else {
            i32::from_le_bytes(a)
        }
    };
    let kind = if got < 4 {
        None
    } else {
        match (sizeof(false), sizeof(true)) {
            (348, _) => Some((false, false)),
            (_, 348) => Some((false, true)),
            (540, _) => Some((true, false)),
            (_, 540) => Some((true, true)),
            _ => None,
        }
    };
    let Some((v2, big)) = kind else {
        if got < NIFTI1_BYTES {
            return Err(IoError::TooShort {
                file: file.to_string(),
                what: "NIfTI-1 header fields".to_string(),
                expected: NIFTI1_BYTES as u64,
                got: got as u64,
            });
        }
        return Err(malformed(
            file,
            "sizeof_hdr",
            format!(
                "is {}, not 348 (NIfTI-1) or 540 (NIfTI-2) in either byte order: this is not a NIfTI or Analyze file",
                sizeof(false)
            ),
        ));
    };
    if v2 && got == NIFTI1_BYTES {
        got += fill(r, &mut b[NIFTI1_BYTES..], file, gz)?;
    }
    let need = if v2 { NIFTI2_BYTES } else { NIFTI1_BYTES };
    if got < need {
        return Err(IoError::TooShort {
            file: file.to_string(),
            what: format!("{} header fields", if v2 { "NIfTI-2" } else { "NIfTI-1" }),
            expected: need as u64,
            got: got as u64,
        });
    }
    let f = Fields { b: &b[..need], big };
    if v2 {
        let magic = &b[4..12];
        let pair = match &magic[..4] {
            b"n+2\0" => false,
            b"ni2\0" => true,
            _ => {
                return Err(malformed(
                    file,
                    "magic",
                    format!(
                        "is {}, not \"n+2\" or \"ni2\", which a header with sizeof_hdr 540 (NIfTI-2) needs",
                        show_magic(&magic[..4])
                    ),
                ));
            }
        };
        if &magic[4..] != NIFTI2_MAGIC_TAIL {
            return Err(malformed(
                file,
                "magic",
                format!(
                    "ends in {} instead of \"\\r\\n\\x1a\\n\": the file was altered by a text-mode (line-end converting) transfer, so its data are damaged too; copy it again in binary mode",
                    show_magic(&magic[4..])
                ),
            ));
        }
        return Ok(Header {
            version: Version::Nifti2,
            pair,
            big,
            dim: std::array::from_fn(|i| f.i64(16 + 8 * i)),
            datatype: f.i16(12),
            intent: f.i32(504),
            pixdim: std::array::from_fn(|i| f.f64(104 + 8 * i)),
            vox_offset: f.i64(168) as f64,
            slope: f.f64(176),
            inter: f.f64(184),
            qform_code: f.i32(344),
            sform_code: f.i32(348),
            quatern: [352, 360, 368].map(|o| f.f64(o)),
            qoffset: [376, 384, 392].map(|o| f.f64(o)),
            srow: std::array::from_fn(|r| std::array::from_fn(|c| f.f64(400 + 32 * r + 8 * c))),
        });
    }
    let magic = &b[344..348];
    let version = match magic {
        b"n+1\0" | b"ni1\0" => Version::Nifti1,
        _ if pair_name => Version::Analyze,
        _ => {
            return Err(malformed(
                file,
                "magic",
                format!(
                    "is {}, not \"n+1\": this is not a single-file NIfTI-1 (an Analyze 7.5 header must be named .hdr, beside its .img)",
                    show_magic(magic)
                ),
            ));
        }
    };
    let nifti = version == Version::Nifti1;
    Ok(Header {
        version,
        pair: magic != b"n+1\0",
        big,
        dim: std::array::from_fn(|i| f.i16(40 + 2 * i) as i64),
        datatype: f.i16(70),
        intent: if nifti { f.i16(68) as i32 } else { 0 },
        pixdim: std::array::from_fn(|i| f.f32(76 + 4 * i) as f64),
        vox_offset: f.f32(108) as f64,
        slope: f.f32(112) as f64,
        inter: f.f32(116) as f64,
        // Analyze keeps other fields there (orient, originator).
        qform_code: if nifti { f.i16(252) as i32 } else { 0 },
        sform_code: if nifti { f.i16(254) as i32 } else { 0 },
        quatern: [256, 260, 264].map(|o| f.f32(o) as f64),
        qoffset: [268, 272, 276].map(|o| f.f32(o) as f64),
        srow: std::array::from_fn(|r| std::array::from_fn(|c| f.f32(280 + 16 * r + 4 * c) as f64)),
    })
}

/// What the frames of `h` are: time points when only `dim[4]` (time) has more than one entry
/// and the intent is not a per-voxel tuple; channels (components) when only the dimensions from
/// `dim[5]` (the NIfTI component dimension) have, or `dim[4]` under a vector, matrix,
/// quaternion or RGB(A) intent (1004 to 1007, 1010, 2003, 2004); frames when both have.
fn frame_axis(h: &Header) -> FrameAxis {
    let nd = (h.dim[0].clamp(0, 7)) as usize;
    let time = nd >= 4 && h.dim[4] > 1;
    let components = (5..=nd).any(|i| h.dim[i] > 1);
    let tuple_intent = matches!(h.intent, 1004..=1007 | 1010 | 2003 | 2004);
    match (time, components) {
        (true, true) => FrameAxis::Frame,
        (true, false) if !tuple_intent => FrameAxis::Time,
        (false, false) => FrameAxis::Frame,
        _ => FrameAxis::Channel,
    }
}

/// A checked header: everything needed to read the samples.
#[derive(Debug)]
struct Plan {
    version: Version,
    pair: bool,
    big: bool,
    sizes: [u64; 3],
    elem: Elem,
    /// Sample count (checked against the limits).
    count: u64,
    /// The frames of a 4D+ file and the one read (`count` samples each).
    frames: Frames,
    vox: u64,
    scale: Option<(f64, f64)>,
    spacing: [f64; 3],
    origin: [f64; 3],
    direction: Axes,
    space: Space,
}

/// Checks every field of `h`, and the declared size against the limits of `opts`.
fn plan(h: &Header, file: &str, opts: &ReadOptions) -> Result<Plan, IoError> {
    let bad = |field: &str, reason: String| malformed(file, field, reason);
    let dim = &h.dim;
    let nd = dim[0];
    if !(1..=7).contains(&nd) {
        return Err(bad("dim", format!("dim[0] is {nd}; it must be 1 to 7")));
    }
    let nd = nd as usize;
    if nd < 3 {
        return Err(unsupported(
            file,
            format!("a {nd}D image (dim[0] = {nd})"),
            "bravais renders 3D volumes; give a 3D NIfTI file",
        ));
    }
    if let Some((i, d)) = dim
        .iter()
        .enumerate()
        .take(nd + 1)
        .skip(1)
        .find(|(_, d)| **d < 1)
    {
        return Err(bad(
            "dim",
            format!("dim[{i}] is {d}; every dimension needs at least 1 sample"),
        ));
    }
    // Every dimension past the third (time, then components) is a frame axis; the frames are
    // consecutive 3D blocks in file order (dim[4] fastest among them).
    // (checked: NIfTI-2 dims are 64-bit, and a wrapped product printed a wrong frame count)
    let Some(frame_count) = (4..=nd).try_fold(1u64, |n, i| n.checked_mul(dim[i] as u64)) else {
        return Err(bad(
            "dim",
            format!(
                "dim[4..{nd}] = {:?} multiply to more than 2^64 frames",
                &dim[4..=nd]
            ),
        ));
    };
    let frames = super::pick_frame(Path::new(file), (frame_count, frame_axis(h)), opts)?;
    let sizes = [dim[1] as u64, dim[2] as u64, dim[3] as u64];

    let code = h.datatype;
    let elem = match code {
        2 => Elem::U8,
        4 => Elem::I16,
        8 => Elem::I32,
        16 => Elem::F32,
        64 => Elem::F64,
        256 => Elem::I8,
        512 => Elem::U16,
        768 => Elem::U32,
        1024 => Elem::I64,
        1280 => Elem::U64,
        _ => {
            let name = match code {
                1 => "binary (1 bit)",
                32 => "complex64",
                128 => "RGB24",
                1536 => "float128",
                1792 => "complex128",
                2048 => "complex256",
                2304 => "RGBA32",
                _ => {
                    return Err(bad(
                        "datatype",
                        format!("{code} is not a NIfTI datatype code"),
                    ));
                }
            };
            return Err(unsupported(
                file,
                format!("datatype {code} ({name})"),
                "convert the image to a scalar integer or float type",
            ));
        }
    };

    let vox = h.vox_offset;
    let min_vox = if h.pair {
        0
    } else {
        h.version.header_bytes() + 4
    };
    if !(vox.is_finite() && vox.fract() == 0.0 && vox >= min_vox as f64 && vox < 1e15) {
        let need = if h.pair {
            "a header/image pair needs a non-negative integer (the byte offset of the samples in the image file)"
                .to_string()
        } else {
            format!(
                "a single-file {} needs an integer of at least {min_vox}",
                h.version.name()
            )
        };
        return Err(bad("vox_offset", format!("is {vox}; {need}")));
    }
    let vox = vox as u64;

    let (slope, inter) = (h.slope, h.inter);
    let scale = if slope.is_finite() && slope != 0.0 {
        let inter = if inter.is_finite() {
            inter
        } else if h.version == Version::Analyze {
            0.0
        } else {
            return Err(bad(
                "scl_inter",
                format!("is {inter} while scl_slope is {slope}; the intercept must be finite"),
            ));
        };
        (slope != 1.0 || inter != 0.0).then_some((slope, inter))
    } else {
        None
    };

    let (spacing, origin, direction) = geometry(h, file)?;
    let space = space_of(h);

    let count = check_size(
        Path::new(file),
        &sizes,
        elem,
        opts,
        "crop or downsample the volume before loading it",
    )?;
    Ok(Plan {
        version: h.version,
        pair: h.pair,
        big: h.big,
        sizes,
        elem,
        count,
        frames,
        vox,
        scale,
        spacing,
        origin,
        direction,
        space,
    })
}

/// `|pixdim[1..=3]|`, refusing zero and non-finite entries.
fn pixdim_spacing(h: &Header, file: &str) -> Result<[f64; 3], IoError> {
    let mut spacing = [1.0f64; 3];
    for (k, s) in spacing.iter_mut().enumerate() {
        let v = h.pixdim[k + 1];
        if v == 0.0 || !v.is_finite() {
            return Err(malformed(
                file,
                &format!("pixdim[{}]", k + 1),
                format!("is {v}; a voxel size must be finite and non-zero"),
            ));
        }
        *s = v.abs();
    }
    Ok(spacing)
}

/// The rotation of the qform quaternion `(b, c, d)` (rows are world rows, as in the standard),
/// computed as nibabel's `quat2mat(fillpositive(bcd))`; `None` for a non-finite quaternion or
/// one with `b² + c² + d²` over 1.
fn quaternion_rotation(bcd: [f64; 3]) -> Option<[[f64; 3]; 3]> {
    let [x, y, z] = bcd;
    let n = x * x + y * y + z * z;
    if !n.is_finite() || n > 1.0 + QUATERNION_SLACK {
        return None;
    }
    let w = (1.0 - n).max(0.0).sqrt();
    let s = 2.0 / (w * w + n);
    let (xs, ys, zs) = (x * s, y * s, z * s);
    let (wx, wy, wz) = (w * xs, w * ys, w * zs);
    let (xx, xy, xz) = (x * xs, x * ys, x * zs);
    let (yy, yz, zz) = (y * ys, y * zs, z * zs);
    Some([
        [1.0 - (yy + zz), xy - wz, xz + wy],
        [xy + wz, 1.0 - (xx + zz), yz - wx],
        [xz - wy, yz + wx, 1.0 - (xx + yy)],
    ])
}

/// What the chosen affine's coordinates are (NIfTI-1 `xform_code`, nifti1.h): the sform's or
/// else the qform's code names a RAS+ space: 1 scanner, 2 aligned to another scan, 3 Talairach,
/// 4 MNI-152, 5 another template. Both codes 0 (NIfTI-1 method 1, the Analyze fallback) is no
/// orientation at all: index space scaled by `pixdim`.
fn space_of(h: &Header) -> Space {
    let code = if h.sform_code > 0 {
        h.sform_code
    } else {
        h.qform_code
    };
    let form = if h.sform_code > 0 { "sform" } else { "qform" };
    let from = match (form, code) {
        (_, c) if c <= 0 => return Space::Index,
        ("sform", 1) => "NIfTI sform, scanner",
        ("sform", 2) => "NIfTI sform, aligned",
        ("sform", 3) => "NIfTI sform, Talairach",
        ("sform", 4) => "NIfTI sform, MNI-152",
        ("sform", 5) => "NIfTI sform, template",
        ("sform", _) => "NIfTI sform",
        (_, 1) => "NIfTI qform, scanner",
        (_, 2) => "NIfTI qform, aligned",
        (_, 3) => "NIfTI qform, Talairach",
        (_, 4) => "NIfTI qform, MNI-152",
        (_, 5) => "NIfTI qform, template",
        _ => "NIfTI qform",
    };
    Space::Patient { from }
}

/// Spacing, origin and axis directions from the chosen affine (see the module documentation).
fn geometry(h: &Header, file: &str) -> Result<([f64; 3], [f64; 3], Axes), IoError> {
    let check_origin = |field: &str, origin: [f64; 3]| {
        if origin.iter().all(|o| o.is_finite()) {
            Ok(origin)
        } else {
            Err(malformed(
                file,
                field,
                format!("the origin {origin:?} is not finite"),
            ))
        }
    };
    if h.sform_code > 0 {
        let field = "srow_x/srow_y/srow_z";
        let cols: Axes = std::array::from_fn(|a| std::array::from_fn(|r| h.srow[r][a]));
        let degenerate = |reason: String| {
            malformed(
                file,
                field,
                format!(
                    "the sform (sform_code {}, the affine bravais and nibabel use) is degenerate: {reason}; correct it, or set sform_code to 0 to use the qform",
                    h.sform_code
                ),
            )
        };
        frame::validate(&cols).map_err(degenerate)?;
        let spacing = cols.map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt());
        if let Some(a) = (0..3).find(|&a| !(spacing[a].is_finite() && spacing[a] > 0.0)) {
            return Err(degenerate(format!(
                "axis {a} has the length {}, which is no voxel size",
                spacing[a]
            )));
        }
        let direction = std::array::from_fn(|a| cols[a].map(|v| v / spacing[a]));
        let origin = check_origin(field, [0, 1, 2].map(|r| h.srow[r][3]))?;
        return Ok((spacing, origin, direction));
    }
    let spacing = pixdim_spacing(h, file)?;
    if h.qform_code > 0 {
        let field = "quatern_b/quatern_c/quatern_d";
        let r = quaternion_rotation(h.quatern).ok_or_else(|| {
            malformed(
                file,
                field,
                format!(
                    "{:?} is not the vector part of a unit quaternion (b² + c² + d² must be finite and at most 1); correct it, or set qform_code to 0",
                    h.quatern
                ),
            )
        })?;
        let qfac = if h.pixdim[0] < 0.0 { -1.0 } else { 1.0 };
        let direction: Axes = std::array::from_fn(|a| {
            let sign = if a == 2 { qfac } else { 1.0 };
            std::array::from_fn(|row| sign * r[row][a])
        });
        frame::validate(&direction).map_err(|reason| {
            malformed(file, field, format!("the qform is degenerate: {reason}"))
        })?;
        let origin = check_origin("qoffset_x/qoffset_y/qoffset_z", h.qoffset)?;
        return Ok((spacing, origin, direction));
    }
    Ok((spacing, [0.0; 3], IDENTITY))
}

/// Reads the samples of `p` from `r`, of which `consumed` bytes (the header of a single file)
/// were read already. `file` is the data file, for messages.
fn read_samples<R: Read>(
    p: &Plan,
    mut r: R,
    consumed: u64,
    file: &str,
    max_len: u64,
    gz: bool,
) -> Result<RawVolume, IoError> {
    let need = p.count * p.elem.size() as u64;
    let frames = p.frames.count as u64;
    let what = match frames {
        1 => describe(&p.sizes, p.elem),
        n => format!("{n} frames of {}", describe(&p.sizes, p.elem)),
    };
    let vox = p.vox;
    let skip = vox - consumed;
    let skipped = io::copy(&mut (&mut r).take(skip), &mut io::sink())
        .map_err(|e| IoError::stream(file, gz, e))?;
    if skipped < skip {
        return Err(IoError::TooShort {
            file: file.to_string(),
            what: format!("vox_offset {vox} and {what}"),
            expected: vox.saturating_add(need.saturating_mul(frames)),
            got: consumed + skipped,
        });
    }
    let cap = max_len.saturating_sub(vox);
    // Sizes are reported for the whole file, not just the data part.
    let frame = (p.frames.index as u64, frames);
    let bytes = read_frame_stream(r, need, frame, cap, file, &what, gz)
        .map_err(|e| past_header(e, vox, &format!("vox_offset {vox} and {what}")))?;
    let mut samples = decode(&bytes, p.elem, p.big);
    drop(bytes);
    if let Some((s, i)) = p.scale {
        samples = samples.rescaled(s, i);
    }
    Ok(RawVolume {
        frames: p.frames,
        space: p.space,
        units: p.scale.map(|_| String::new()),
        windows: Vec::new(),
        ..RawVolume::placed(p.sizes, (p.spacing, p.origin, p.direction), samples)
    })
}

/// Reads a NIfTI-1, NIfTI-2 or Analyze 7.5 file: a single file (`.nii`, `.nii.gz`) or either
/// file of a header/image pair (`.hdr`, `.img`, each optionally `.gz`).
pub fn read(path: &Path, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    match Role::of(path) {
        Role::Single => {
            let s = open(path)?;
            read_from(s.r, &s.file, s.max_len, s.gz, opts)
        }
        Role::Header => {
            let mut h = open(path)?;
            let p = plan(&read_header(&mut h.r, &h.file, h.gz, true)?, &h.file, opts)?;
            if !p.pair {
                return read_samples(&p, h.r, p.version.header_bytes(), &h.file, h.max_len, h.gz);
            }
            let why = format!(
                "the {} header {} keeps its samples in a separate image file",
                p.version.name(),
                file_name(path)
            );
            let img = open(&find_partner(path, "img", &why)?)?;
            read_samples(&p, img.r, 0, &img.file, img.max_len, img.gz)
        }
        Role::Image => {
            let why = format!(
                "{} is the image file of a header/image pair and needs its .hdr header",
                file_name(path)
            );
            let mut h = open(&find_partner(path, "hdr", &why)?)?;
            let p = plan(&read_header(&mut h.r, &h.file, h.gz, true)?, &h.file, opts)?;
            if !p.pair {
                // The header's magic says its samples are in the header file itself.
                return read_samples(&p, h.r, p.version.header_bytes(), &h.file, h.max_len, h.gz);
            }
            let img = open(path)?;
            read_samples(&p, img.r, 0, &img.file, img.max_len, img.gz)
        }
    }
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// Reads a single-file NIfTI-1/NIfTI-2 (header and samples) from a stream. `max_len` bounds
/// what the stream can hold (the file size, or the gzip expansion limit) and so the first
/// allocation.
fn read_from<R: Read>(
    mut r: R,
    file: &str,
    max_len: u64,
    gz: bool,
    opts: &ReadOptions,
) -> Result<RawVolume, IoError> {
    let h = read_header(&mut r, file, gz, false)?;
    if h.pair {
        let m = if h.version == Version::Nifti2 {
            "ni2"
        } else {
            "ni1"
        };
        return Err(malformed(
            file,
            "magic",
            format!(
                "is \"{m}\", which marks the header of a header/image pair (samples in a separate .img file), but the file is named like a single file; name it .hdr, beside its .img"
            ),
        ));
    }
    let p = plan(&h, file, opts)?;
    read_samples(&p, r, p.version.header_bytes(), file, max_len, gz)
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_1_SQRT_2;
    use std::path::PathBuf;

    use proptest::prelude::*;

    use super::*;
    use crate::volume::VoxelType;
    use crate::volume::io::test_support::{
        encoded, gz, limited, refuses_non_finite, values, write,
    };
    use crate::volume::io::{LoadOptions, load};

    /// The header fields the tests vary, for NIfTI-1 (narrowed on writing) and NIfTI-2.
    #[derive(Clone)]
    struct Spec {
        v2: bool,
        pair: bool,
        big: bool,
        dim: [i64; 8],
        datatype: i16,
        intent: i32,
        pixdim: [f64; 4],
        vox_offset: f64,
        slope: f64,
        inter: f64,
        qform: i32,
        quatern: [f64; 3],
        qoffset: [f64; 3],
        sform: i32,
        srow: [[f64; 4]; 3],
        /// `None`: the version's magic (single file or pair).
        magic: Option<&'static [u8]>,
        sizeof_hdr: i32,
    }

    const SROW_ID: [[f64; 4]; 3] = [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ];

    impl Default for Spec {
        fn default() -> Spec {
            Spec {
                v2: false,
                pair: false,
                big: false,
                dim: [3, 2, 3, 2, 1, 1, 1, 1],
                datatype: 2,
                intent: 0,
                pixdim: [1.0, 1.0, 1.0, 1.0],
                vox_offset: 352.0,
                slope: f64::NAN,
                inter: 0.0,
                qform: 0,
                quatern: [0.0; 3],
                qoffset: [0.0; 3],
                sform: 0,
                srow: SROW_ID,
                magic: None,
                sizeof_hdr: 348,
            }
        }
    }

    /// sform rows with the identity 3×3 part and translation `t`.
    fn srow_t(t: [f64; 3]) -> [[f64; 4]; 3] {
        let mut s = SROW_ID;
        for r in 0..3 {
            s[r][3] = t[r];
        }
        s
    }

    impl Spec {
        /// The same fields in a NIfTI-2 header.
        fn nifti2(self) -> Spec {
            Spec {
                v2: true,
                sizeof_hdr: 540,
                vox_offset: if self.pair { 0.0 } else { 544.0 },
                ..self
            }
        }

        /// The same fields in a pair header (magic `ni1`/`ni2`, vox_offset 0).
        fn pair(self) -> Spec {
            Spec {
                pair: true,
                vox_offset: 0.0,
                ..self
            }
        }

        /// Header bytes; a single-file header is followed by the 4-byte extension flag.
        fn header(&self) -> Vec<u8> {
            let size = if self.v2 { 540 } else { 348 };
            let mut h = vec![0u8; size + if self.pair { 0 } else { 4 }];
            let big = self.big;
            macro_rules! put {
                ($off:expr, $v:expr) => {{
                    let v = $v;
                    let b = if big {
                        v.to_be_bytes()
                    } else {
                        v.to_le_bytes()
                    };
                    h[$off..$off + b.len()].copy_from_slice(&b);
                }};
            }
            put!(0, self.sizeof_hdr);
            let magic: &[u8] = self.magic.unwrap_or(match (self.v2, self.pair) {
                (false, false) => b"n+1\0",
                (false, true) => b"ni1\0",
                (true, false) => b"n+2\0\r\n\x1a\n",
                (true, true) => b"ni2\0\r\n\x1a\n",
            });
            if self.v2 {
                h[4..4 + magic.len()].copy_from_slice(magic);
                put!(12, self.datatype);
                put!(504, self.intent);
                for (i, d) in self.dim.iter().enumerate() {
                    put!(16 + 8 * i, *d);
                }
                for (i, p) in self.pixdim.iter().enumerate() {
                    put!(104 + 8 * i, *p);
                }
                put!(168, self.vox_offset as i64);
                put!(176, self.slope);
                put!(184, self.inter);
                put!(344, self.qform);
                put!(348, self.sform);
                for k in 0..3 {
                    put!(352 + 8 * k, self.quatern[k]);
                    put!(376 + 8 * k, self.qoffset[k]);
                    for c in 0..4 {
                        put!(400 + 32 * k + 8 * c, self.srow[k][c]);
                    }
                }
            } else {
                h[344..344 + magic.len()].copy_from_slice(magic);
                for (i, d) in self.dim.iter().enumerate() {
                    put!(40 + 2 * i, *d as i16);
                }
                put!(68, self.intent as i16);
                put!(70, self.datatype);
                for (i, p) in self.pixdim.iter().enumerate() {
                    put!(76 + 4 * i, *p as f32);
                }
                put!(108, self.vox_offset as f32);
                put!(112, self.slope as f32);
                put!(116, self.inter as f32);
                put!(252, self.qform as i16);
                put!(254, self.sform as i16);
                for k in 0..3 {
                    put!(256 + 4 * k, self.quatern[k] as f32);
                    put!(268 + 4 * k, self.qoffset[k] as f32);
                    for c in 0..4 {
                        put!(280 + 16 * k + 4 * c, self.srow[k][c] as f32);
                    }
                }
            }
            h
        }

        /// A single file: header, then `data`.
        fn write(&self, dir: &Path, name: &str, data: &[u8]) -> PathBuf {
            let mut b = self.header();
            b.extend_from_slice(data);
            put_file(dir, name, &b)
        }

        /// A pair: the header in `hdr`, `data` in `img`; returns both paths.
        fn write_pair(&self, dir: &Path, hdr: &str, img: &str, data: &[u8]) -> (PathBuf, PathBuf) {
            (put_file(dir, hdr, &self.header()), put_file(dir, img, data))
        }
    }

    /// Writes `bytes` to `dir/name`, gzip-compressed when the name ends in `.gz` (any case).
    fn put_file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
        if name.to_ascii_lowercase().ends_with(".gz") {
            write(dir, name, &gz(bytes))
        } else {
            write(dir, name, bytes)
        }
    }

    fn ok(p: &Path) -> RawVolume {
        read(p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
    }

    /// The one-line error of reading `p`, which must name `names`.
    fn err_naming(p: &Path, names: &Path) -> String {
        match read(p, &ReadOptions::default()) {
            Ok(_) => panic!("{} read without error", p.display()),
            Err(e) => {
                let m = e.to_string();
                assert!(!m.contains('\n'), "{m}");
                let name = names.display().to_string();
                assert!(
                    m.starts_with(&name),
                    "message does not start with {name}: {m}"
                );
                m
            }
        }
    }

    fn err(p: &Path) -> String {
        err_naming(p, p)
    }

    fn close(a: &Axes, b: &Axes, tol: f64) -> bool {
        (0..3).all(|r| (0..3).all(|c| (a[r][c] - b[r][c]).abs() <= tol))
    }

    fn near3(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        (0..3).all(|k| (a[k] - b[k]).abs() <= tol * b[k].abs().max(1.0))
    }

    /// Rotation by `angle` about `axis` (Rodrigues), rows are world rows.
    fn rotation(axis: [f64; 3], angle: f64) -> [[f64; 3]; 3] {
        let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        let u = axis.map(|v| v / n);
        let (s, c) = angle.sin_cos();
        let k = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]];
        std::array::from_fn(|r| {
            std::array::from_fn(|col| {
                let id = if r == col { 1.0 } else { 0.0 };
                id * c + s * k[r][col] + (1.0 - c) * u[r] * u[col]
            })
        })
    }

    /// The quaternion (b, c, d) of that rotation.
    fn quatern(axis: [f64; 3], angle: f64) -> [f64; 3] {
        let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        axis.map(|v| v / n * (angle / 2.0).sin())
    }

    /// Rows: the columns of `m` (world vectors of the file axes).
    fn columns(m: &[[f64; 3]; 3]) -> Axes {
        std::array::from_fn(|a| std::array::from_fn(|r| m[r][a]))
    }

    /// 12 values of each datatype and their bytes.
    fn typed(code: i16, big: bool) -> (Vec<f64>, Vec<u8>, VoxelType) {
        macro_rules! enc {
            ($t:ty, $vt:expr) => {{
                let (v, b) = encoded((0..12).map(|i| (i * 11 % 7) as $t).collect(), big);
                (v, b, $vt)
            }};
        }
        match code {
            2 => enc!(u8, VoxelType::U8),
            4 => enc!(i16, VoxelType::I16),
            8 => enc!(i32, VoxelType::I32),
            16 => enc!(f32, VoxelType::F32),
            64 => enc!(f64, VoxelType::F64),
            256 => enc!(i8, VoxelType::I8),
            512 => enc!(u16, VoxelType::U16),
            768 => enc!(u32, VoxelType::U32),
            1024 => enc!(i64, VoxelType::F64),
            1280 => enc!(u64, VoxelType::F64),
            _ => unreachable!(),
        }
    }

    #[test]
    fn every_datatype_version_endianness_and_file_form() {
        let d = tempfile::tempdir().unwrap();
        for v2 in [false, true] {
            for code in [2, 4, 8, 16, 64, 256, 512, 768, 1024, 1280] {
                for big in [false, true] {
                    let (want, bytes, vt) = typed(code, big);
                    let s = Spec {
                        big,
                        datatype: code,
                        ..Spec::default()
                    };
                    let s = if v2 { s.nifti2() } else { s };
                    let tag = format!("{code}{big}{v2}");
                    let mut files = Vec::new();
                    for name in ["v.nii", "v.nii.gz"] {
                        files.push(s.write(d.path(), &format!("{tag}{name}"), &bytes));
                    }
                    let p = s.clone().pair();
                    let p = if v2 { p.nifti2() } else { p };
                    for (h, i) in [("p.hdr", "p.img"), ("z.hdr.gz", "z.img.gz")] {
                        let (h, i) = p.write_pair(
                            d.path(),
                            &format!("{tag}{h}"),
                            &format!("{tag}{i}"),
                            &bytes,
                        );
                        files.push(h);
                        files.push(i);
                    }
                    for f in &files {
                        let v = ok(f);
                        assert_eq!(v.dims, [2, 3, 2], "{}", f.display());
                        assert_eq!(values(&v.samples), want, "{}", f.display());
                        assert_eq!(v.samples.voxel_type(), vt, "{}", f.display());
                        assert_eq!(v.direction, IDENTITY);
                    }
                }
            }
        }
    }

    #[test]
    fn frames_are_time_points_channels_or_frames() {
        let d = tempfile::tempdir().unwrap();
        let cases = [
            // dim[4] alone is time; dim[5] (the component dimension) is channels, as is dim[4]
            // under a vector or RGB intent; both together are frames.
            ([5, 1, 1, 1, 3, 1, 1, 1], 0, FrameAxis::Time),
            ([5, 1, 1, 1, 1, 3, 1, 1], 1007, FrameAxis::Channel),
            ([5, 1, 1, 1, 1, 3, 1, 1], 0, FrameAxis::Channel),
            ([4, 1, 1, 1, 3, 1, 1, 1], 2003, FrameAxis::Channel),
            ([5, 1, 1, 1, 3, 2, 1, 1], 0, FrameAxis::Frame),
            ([3, 1, 1, 1, 1, 1, 1, 1], 0, FrameAxis::Frame),
        ];
        for (i, (dim, intent, axis)) in cases.into_iter().enumerate() {
            for v2 in [false, true] {
                let spec = Spec {
                    dim,
                    intent,
                    ..Spec::default()
                };
                let spec = if v2 { spec.nifti2() } else { spec };
                let n: i64 = dim[1..=dim[0] as usize].iter().product();
                let p = spec.write(d.path(), &format!("f{i}-{v2}.nii"), &vec![1; n as usize]);
                let v = read(&p, &ReadOptions::default()).unwrap();
                assert_eq!((v.frames.count as i64, v.frames.axis), (n, axis), "{dim:?}");
            }
        }
        // A channel past the last is named as one.
        let spec = Spec {
            dim: [5, 1, 1, 1, 1, 3, 1, 1],
            ..Spec::default()
        };
        let p = spec.write(d.path(), "c.nii", &[1, 2, 3]);
        let opts = ReadOptions {
            frame: Some(3),
            ..ReadOptions::default()
        };
        let m = read(&p, &opts).unwrap_err().to_string();
        assert!(
            m.contains("has 3 channel(s), numbered 0 to 2, so there is no channel 3"),
            "{m}"
        );
    }

    #[test]
    fn geometry_and_scaling() {
        let d = tempfile::tempdir().unwrap();
        let (raw, bytes, _) = typed(4, true);
        for v2 in [false, true] {
            // Both codes set: the sform wins, for origin, spacing and direction alike.
            let mut srow = srow_t([-90.0, -126.0, -72.0]);
            srow[0][0] = 0.5;
            srow[1][1] = -2.0;
            srow[2][2] = 3.0;
            let s = Spec {
                big: true,
                datatype: 4,
                dim: [5, 2, 3, 2, 1, 1, 1, 1],
                pixdim: [-1.0, 0.25, -2.0, 3.0],
                qform: 1,
                qoffset: [1.0, 2.0, 3.0],
                sform: 2,
                srow,
                slope: 2.0,
                inter: -1.0,
                ..Spec::default()
            };
            let s = if v2 { s.nifti2() } else { s };
            let p = s.write(d.path(), &format!("g{v2}.nii.gz"), &bytes);
            let v = ok(&p);
            assert_eq!(v.spacing, [0.5, 2.0, 3.0]);
            assert_eq!(v.origin, [-90.0, -126.0, -72.0]);
            assert_eq!(
                v.direction,
                [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]
            );
            assert_eq!(v.samples.voxel_type(), VoxelType::F64);
            assert_eq!(
                values(&v.samples),
                raw.iter().map(|x| 2.0 * x - 1.0).collect::<Vec<_>>()
            );
            // qform only: |pixdim|, qoffset, and qfac = pixdim[0] = -1 flips z.
            for sform in [0, -3] {
                let p = Spec { sform, ..s.clone() }.write(d.path(), &format!("q{v2}.nii"), &bytes);
                let v = ok(&p);
                assert_eq!(v.origin, [1.0, 2.0, 3.0]);
                assert_eq!(v.spacing, [0.25, 2.0, 3.0]);
                assert_eq!(
                    v.direction,
                    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]
                );
            }
            // neither: origin 0, |pixdim|, identity; slope 0, slope 1/inter 0 and NaN slope are
            // no scaling (type kept).
            for (slope, inter) in [(0.0, 5.0), (1.0, 0.0), (f64::NAN, 3.0)] {
                let p = Spec {
                    qform: 0,
                    sform: 0,
                    slope,
                    inter,
                    ..s.clone()
                }
                .write(d.path(), &format!("n{v2}.nii"), &bytes);
                let v = ok(&p);
                assert_eq!(v.origin, [0.0; 3]);
                assert_eq!(v.spacing, [0.25, 2.0, 3.0]);
                assert_eq!(v.direction, IDENTITY);
                assert_eq!(v.samples.voxel_type(), VoxelType::I16);
                assert_eq!(values(&v.samples), raw);
            }
        }
        // extensions between the header and vox_offset are skipped
        // (the header writes the 4 extension-flag bytes; 32 bytes of extension follow)
        let (raw8, b8, _) = typed(2, false);
        let mut data = vec![9u8; 32];
        data.extend(&b8);
        for s in [Spec::default(), Spec::default().nifti2()] {
            let s = Spec {
                vox_offset: s.vox_offset + 32.0,
                ..s
            };
            let p = s.write(d.path(), "e.nii", &data);
            assert_eq!(values(&ok(&p).samples), raw8);
            // load() builds a CC volume
            let v = load(&p, &LoadOptions::default()).unwrap();
            assert_eq!(v.dims(), [2, 3, 2]);
        }
    }

    #[test]
    fn nifti2_has_64_bit_dims_and_f64_geometry() {
        let d = tempfile::tempdir().unwrap();
        let n = 40_000usize; // over the i16 range of NIfTI-1
        let data: Vec<u8> = (0..2 * n).map(|i| (i % 251) as u8).collect();
        for big in [false, true] {
            let s = Spec {
                big,
                dim: [3, n as i64, 1, 2, 1, 1, 1, 1],
                pixdim: [1.0, 0.1, 0.3, 1e-3],
                qform: 1,
                qoffset: [1e-3, 12345.678901234, -0.1],
                ..Spec::default()
            }
            .nifti2();
            let p = s.write(d.path(), &format!("big{big}.nii"), &data);
            let v = ok(&p);
            assert_eq!(v.dims, [n, 1, 2]);
            assert_eq!(v.spacing, [0.1, 0.3, 1e-3]);
            assert_eq!(v.origin, [1e-3, 12345.678901234, -0.1]);
            assert_eq!(v.samples.get(n + 7), ((n + 7) % 251) as f64);
        }
    }

    #[test]
    fn orientation_from_the_qform() {
        let d = tempfile::tempdir().unwrap();
        let (_, bytes, _) = typed(2, false);
        for v2 in [false, true] {
            let tol = if v2 { 1e-12 } else { 1e-6 };
            let base = Spec {
                qform: 1,
                qoffset: [-10.0, 20.0, 30.5],
                pixdim: [-1.0, 2.0, 3.0, 4.0],
                ..Spec::default()
            };
            let base = if v2 { base.nifti2() } else { base };
            // 90° about z with qfac −1: x → +y, y → −x, z → −z.
            let s = Spec {
                quatern: [0.0, 0.0, FRAC_1_SQRT_2],
                ..base.clone()
            };
            let v = ok(&s.write(d.path(), "z90.nii", &bytes));
            let want = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]];
            assert!(close(&v.direction, &want, tol), "{:?}", v.direction);
            assert_eq!(v.spacing, [2.0, 3.0, 4.0]);
            assert_eq!(v.origin, [-10.0, 20.0, 30.5]);
            assert!(v.shear_deg() < 1e-4);
            // 180° about x (a = 0), qfac 0 counts as +1.
            let s = Spec {
                quatern: [1.0, 0.0, 0.0],
                pixdim: [0.0, 2.0, 3.0, 4.0],
                ..base.clone()
            };
            let v = ok(&s.write(d.path(), "x180.nii", &bytes));
            let want = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]];
            assert!(close(&v.direction, &want, tol), "{:?}", v.direction);
            // A general rotation, against Rodrigues' formula; b² + c² + d² a hair over 1 is
            // rounding.
            for (axis, angle) in [([1.0, 2.0, 3.0], 0.7), ([-0.3, 0.1, 1.0], 2.9)] {
                let s = Spec {
                    quatern: quatern(axis, angle),
                    pixdim: [1.0, 2.0, 3.0, 4.0],
                    ..base.clone()
                };
                let v = ok(&s.write(d.path(), "rot.nii", &bytes));
                let want = columns(&rotation(axis, angle));
                assert!(
                    close(&v.direction, &want, tol),
                    "{:?} vs {want:?}",
                    v.direction
                );
            }
            let s = Spec {
                quatern: [1.0 + 3e-7, 0.0, 0.0],
                ..base.clone()
            };
            let v = ok(&s.write(d.path(), "over.nii", &bytes));
            assert!(close(
                &v.direction,
                &[[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
                1e-6
            ));
        }
    }

    #[test]
    fn orientation_from_a_rotated_or_sheared_sform() {
        let d = tempfile::tempdir().unwrap();
        let (_, bytes, _) = typed(2, false);
        for v2 in [false, true] {
            let tol = if v2 { 1e-12 } else { 1e-6 };
            let r = rotation([0.0, 1.0, 1.0], 0.4);
            let zoom = [0.8, 1.5, 2.5];
            let t = [12.5, -40.0, 7.25];
            let srow: [[f64; 4]; 3] = std::array::from_fn(|row| {
                std::array::from_fn(|c| if c < 3 { r[row][c] * zoom[c] } else { t[row] })
            });
            // A qform that says something else (and a pixdim the sform does not use) loses.
            let s = Spec {
                qform: 1,
                quatern: quatern([1.0, 0.0, 0.0], 1.0),
                qoffset: [1.0, 2.0, 3.0],
                sform: 4,
                srow,
                pixdim: [1.0, 0.0, 9.0, 9.0],
                ..Spec::default()
            };
            let s = if v2 { s.nifti2() } else { s };
            let v = ok(&s.write(d.path(), "rot.nii.gz", &bytes));
            assert!(near3(v.spacing, zoom, tol), "{:?}", v.spacing);
            assert!(near3(v.origin, t, tol), "{:?}", v.origin);
            assert!(close(&v.direction, &columns(&r), tol), "{:?}", v.direction);
            assert!(v.shear_deg() < 1e-4);
            // the rendered frame is that rotation
            assert!(close(&v.frame(), &columns(&r), 1e-5));
            // Shear: directions are the normalised columns, and the shear is reported.
            let mut sheared = SROW_ID;
            sheared[0][1] = 1.0; // axis y = (1, 1, 0)
            let v = ok(&Spec {
                sform: 1,
                srow: sheared,
                ..s.clone()
            }
            .write(d.path(), "shear.nii", &bytes));
            assert!(near3(v.spacing, [1.0, 2f64.sqrt(), 1.0], tol));
            assert!(close(
                &v.direction,
                &[
                    [1.0, 0.0, 0.0],
                    [FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0],
                    [0.0, 0.0, 1.0]
                ],
                tol
            ));
            assert!((v.shear_deg() - 45.0).abs() < 1e-4, "{}", v.shear_deg());
        }
    }

    #[test]
    fn degenerate_affines_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let (_, bytes, _) = typed(2, false);
        let mut zero_col = SROW_ID;
        zero_col[1][1] = 0.0;
        let mut parallel = SROW_ID;
        parallel[0][2] = 1.0;
        parallel[2][2] = 0.0; // axis z = (1, 0, 0) = axis x
        let mut nan = SROW_ID;
        nan[2][0] = f64::NAN;
        let diag =
            |v: f64| std::array::from_fn(|r| std::array::from_fn(|c| if r == c { v } else { 0.0 }));
        for v2 in [false, true] {
            let sform = |srow, name: &str, want: &str| {
                let s = Spec {
                    sform: 2,
                    srow,
                    ..Spec::default()
                };
                let s = if v2 { s.nifti2() } else { s };
                let m = err(&s.write(d.path(), name, &bytes));
                assert!(m.contains("'srow_x/srow_y/srow_z'"), "{m}");
                assert!(m.contains(want), "{m}");
            };
            sform(zero_col, "zero.nii", "axis 1 has a zero direction vector");
            sform(parallel, "par.nii", "linearly dependent");
            sform(nan, "nan.nii", "not finite");
            sform(srow_t([0.0, f64::INFINITY, 0.0]), "inf.nii", "origin");
            if v2 {
                // lengths that overflow or underflow f64
                sform(diag(1e200), "huge.nii", "is degenerate");
                sform(diag(1e-200), "tiny.nii", "axis 0 has the length 0");
            }
            for (q, name) in [
                ([0.8, 0.8, 0.0], "long.nii"),
                ([f64::NAN, 0.0, 0.0], "qnan.nii"),
            ] {
                let s = Spec {
                    qform: 1,
                    quatern: q,
                    ..Spec::default()
                };
                let s = if v2 { s.nifti2() } else { s };
                let m = err(&s.write(d.path(), name, &bytes));
                assert!(
                    m.contains("'quatern_b/quatern_c/quatern_d'") && m.contains("unit quaternion"),
                    "{m}"
                );
            }
        }
    }

    #[test]
    fn header_image_pairs() {
        let d = tempfile::tempdir().unwrap();
        let (want, bytes, _) = typed(512, true);
        let s = Spec {
            big: true,
            datatype: 512,
            ..Spec::default()
        }
        .pair();
        // Letter case and compression variants, opened by either name.
        for (h, i) in [
            ("UP.HDR", "UP.IMG"),
            ("Mix.Hdr", "Mix.Img"),
            ("low.hdr", "low.IMG"),
            ("m.hdr", "m.img.gz"),
            ("n.HDR.GZ", "n.IMG"),
            ("o.hdr.gz", "o.img.GZ"),
        ] {
            for v2 in [false, true] {
                let s = if v2 { s.clone().nifti2() } else { s.clone() };
                let sub = d.path().join(format!("{h}{v2}"));
                std::fs::create_dir(&sub).unwrap();
                let (hp, ip) = s.write_pair(&sub, h, i, &bytes);
                for p in [&hp, &ip] {
                    assert_eq!(values(&ok(p).samples), want, "{}", p.display());
                }
            }
        }
        // vox_offset counts in the image file.
        let mut data = vec![7u8; 16];
        data.extend(&bytes);
        let (h, _) = Spec {
            vox_offset: 16.0,
            ..s.clone()
        }
        .write_pair(d.path(), "off.hdr", "off.img", &data);
        assert_eq!(values(&ok(&h).samples), want);
        // A missing partner names the file looked for.
        let lonely = put_file(d.path(), "lonely.hdr", &s.header());
        let m = err_naming(&lonely, &d.path().join("lonely.img"));
        assert!(
            m.contains("cannot open: no such file") && m.contains("lonely.hdr keeps its samples"),
            "{m}"
        );
        let orphan = put_file(d.path(), "orphan.img.gz", &bytes);
        let m = err_naming(&orphan, &d.path().join("orphan.hdr.gz"));
        assert!(m.contains("needs its .hdr header"), "{m}");
        // Truncated, overlong and corrupt image files name the image file.
        let (h, i) = s.write_pair(d.path(), "t.hdr", "t.img", &bytes[..23]);
        let m = err_naming(&h, &i);
        assert!(m.contains("need 24 bytes, got 23"), "{m}");
        let (h, i) = s.write_pair(d.path(), "l.hdr", "l.img", &[0u8; 25]);
        assert!(err_naming(&h, &i).contains("data too long"));
        let (h, i) = s.write_pair(d.path(), "c.hdr", "c.img.gz", &bytes);
        let gz = std::fs::read(&i).unwrap();
        std::fs::write(&i, &gz[..gz.len() - 6]).unwrap();
        err_naming(&h, &i);
        std::fs::write(&i, b"\x1f\x8b\x08\x00garbage garbage").unwrap();
        assert!(err_naming(&h, &i).contains("gzip data is corrupt"));
        let (h, _) = Spec {
            vox_offset: -4.0,
            ..s.clone().nifti2()
        }
        .write_pair(d.path(), "neg.hdr", "neg.img", &bytes);
        assert!(err(&h).contains("'vox_offset': is -4; a header/image pair needs"));
        // A pair header named .nii is refused; a single-file header named .hdr keeps its
        // samples inside.
        for v2 in [false, true] {
            let p = if v2 { s.clone().nifti2() } else { s.clone() };
            let m = err(&put_file(d.path(), "pair.nii", &p.header()));
            assert!(
                m.contains("header/image pair") && m.contains("name it .hdr"),
                "{m}"
            );
            let single = Spec {
                big: true,
                datatype: 512,
                ..Spec::default()
            };
            let single = if v2 { single.nifti2() } else { single };
            let h = single.write(d.path(), "inside.hdr", &bytes);
            assert_eq!(values(&ok(&h).samples), want);
        }
    }

    #[test]
    fn analyze_pairs_read_in_file_axis_order() {
        let d = tempfile::tempdir().unwrap();
        let (raw, bytes, _) = typed(4, false);
        // No magic: Analyze 7.5. Bytes where NIfTI keeps qform/sform are Analyze's orient and
        // originator fields and change nothing; funused1/2 are SPM's scale and intercept.
        let s = Spec {
            datatype: 4,
            pixdim: [0.0, 1.5, 2.0, 2.5],
            magic: Some(b"\0\0\0\0"),
            qform: 1,
            qoffset: [5.0, 6.0, 7.0],
            sform: 1,
            srow: srow_t([8.0, 9.0, 10.0]),
            slope: 2.0,
            inter: f64::NAN,
            ..Spec::default()
        }
        .pair();
        let (h, i) = s.write_pair(d.path(), "an.hdr", "an.img", &bytes);
        for p in [&h, &i] {
            let v = ok(p);
            assert_eq!(v.spacing, [1.5, 2.0, 2.5]);
            assert_eq!(v.origin, [0.0; 3]);
            assert_eq!(v.direction, IDENTITY);
            assert_eq!(
                values(&v.samples),
                raw.iter().map(|x| 2.0 * x).collect::<Vec<_>>()
            );
        }
        // The same header in a .nii is not NIfTI.
        let m = err(&put_file(d.path(), "an.nii", &s.header()));
        assert!(
            m.contains("'magic': is \"\"") && m.contains("Analyze 7.5"),
            "{m}"
        );
        // Analyze needs a pixdim (it has no other geometry).
        let (h, _) = Spec {
            pixdim: [0.0, 1.0, f64::NAN, 1.0],
            ..s.clone()
        }
        .write_pair(d.path(), "nan.hdr", "nan.img", &bytes);
        assert!(err(&h).contains("'pixdim[2]': is NaN"));
    }

    #[test]
    fn bad_inputs_are_clear_errors() {
        let d = tempfile::tempdir().unwrap();
        let ok = [0u8; 12];
        for v2 in [false, true] {
            let base = if v2 {
                Spec::default().nifti2()
            } else {
                Spec::default()
            };
            let hb = if v2 { 544 } else { 352 };
            let huge_dim = if v2 { 1 << 40 } else { 32767 };
            let with = |f: &dyn Fn(&mut Spec)| {
                let mut s = base.clone();
                f(&mut s);
                s
            };
            let cases: Vec<(Spec, &[u8], String)> = vec![
                (
                    with(&|s| s.sizeof_hdr = 100),
                    &ok,
                    "is 100, not 348 (NIfTI-1) or 540 (NIfTI-2) in either byte order".into(),
                ),
                (
                    with(&|s| s.magic = Some(b"xyz\0")),
                    &ok,
                    "'magic': is \"xyz\"".into(),
                ),
                (
                    with(&|s| s.dim = [2, 4, 3, 1, 1, 1, 1, 1]),
                    &ok,
                    "a 2D image".into(),
                ),
                (
                    with(&|s| s.dim = [9, 4, 3, 1, 1, 1, 1, 1]),
                    &ok,
                    "dim[0] is 9".into(),
                ),
                (
                    with(&|s| s.dim = [3, 2, 0, 2, 1, 1, 1, 1]),
                    &ok,
                    "dim[2] is 0".into(),
                ),
                (
                    with(&|s| s.dim = [3, 2, -3, 2, 1, 1, 1, 1]),
                    &ok,
                    "dim[2] is -3".into(),
                ),
                (
                    with(&|s| s.dim = [4, 2, 3, 1, 3, 1, 1, 1]),
                    &ok,
                    "data too short: vox_offset".into(),
                ),
                (
                    with(&|s| s.dim = [5, 2, 3, 1, 1, 3, 1, 1]),
                    &ok,
                    "3 frames of 2×3×1 ".into(),
                ),
                (
                    with(&|s| s.dim = [3, huge_dim, huge_dim, huge_dim, 1, 1, 1, 1]),
                    &ok,
                    "more than the 2147483647".into(),
                ),
                (
                    with(&|s| s.datatype = 32),
                    &ok,
                    "datatype 32 (complex64)".into(),
                ),
                (
                    with(&|s| s.datatype = 3),
                    &ok,
                    "3 is not a NIfTI datatype".into(),
                ),
                (
                    with(&|s| s.pixdim = [1.0, 1.0, 0.0, 1.0]),
                    &ok,
                    "'pixdim[2]': is 0".into(),
                ),
                (
                    with(&|s| s.pixdim = [1.0, 1.0, 1.0, f64::INFINITY]),
                    &ok,
                    "'pixdim[3]': is inf".into(),
                ),
                (
                    with(&|s| s.vox_offset = 100.0),
                    &ok,
                    format!(
                        "'vox_offset': is 100; a single-file NIfTI-{} needs an integer of at least {hb}",
                        if v2 { 2 } else { 1 }
                    ),
                ),
                (
                    with(&|s| {
                        s.slope = 2.0;
                        s.inter = f64::NAN;
                    }),
                    &ok,
                    "'scl_inter': is NaN".into(),
                ),
                (
                    with(&|s| {
                        s.qform = 1;
                        s.qoffset = [f64::INFINITY, 0.0, 0.0];
                    }),
                    &ok,
                    "'qoffset_x/qoffset_y/qoffset_z': the origin [inf, 0.0, 0.0] is not finite"
                        .into(),
                ),
                (
                    base.clone(),
                    &ok[..11],
                    format!("need {} bytes, got {}", hb + 12, hb + 11),
                ),
                (base.clone(), &[0u8; 13], "data too long".into()),
                (
                    with(&|s| s.vox_offset = 1000.0),
                    &ok,
                    format!("need 1012 bytes, got {}", hb + 12),
                ),
            ];
            for (i, (s, data, want)) in cases.iter().enumerate() {
                for name in [format!("bad{v2}{i}.nii"), format!("bad{v2}{i}.nii.gz")] {
                    let p = s.write(d.path(), &name, data);
                    let m = err(&p);
                    assert!(m.contains(want.as_str()), "{name}: {m}");
                }
            }
        }
        // NIfTI-1 only: a non-integer vox_offset; NIfTI-2 only: its magic.
        let p = Spec {
            vox_offset: 352.5,
            ..Spec::default()
        }
        .write(d.path(), "half.nii", &ok);
        assert!(err(&p).contains("'vox_offset': is 352.5"));
        for (magic, want) in [
            (&b"n+2\0\n\x1a\n\0"[..], "text-mode"),
            (
                b"n+1\0\r\n\x1a\n",
                "'magic': is \"n+1\", not \"n+2\" or \"ni2\"",
            ),
        ] {
            let p = Spec {
                magic: Some(magic),
                ..Spec::default().nifti2()
            }
            .write(d.path(), "magic2.nii", &ok);
            let m = err(&p);
            assert!(m.contains(want), "{m}");
        }
        // Short files, a corrupt gzip stream.
        let p = d.path().join("short.nii");
        std::fs::write(&p, [0u8; 100]).unwrap();
        assert!(err(&p).contains("NIfTI-1 header fields need 348 bytes, got 100"));
        let p = d.path().join("short2.nii");
        std::fs::write(&p, &Spec::default().nifti2().header()[..400]).unwrap();
        assert!(err(&p).contains("NIfTI-2 header fields need 540 bytes, got 400"));
        let p = d.path().join("corrupt.nii.gz");
        std::fs::write(&p, b"\x1f\x8b\x08\x00garbage garbage").unwrap();
        assert!(err(&p).contains("gzip data is corrupt"));
        let good = Spec::default().write(d.path(), "t.nii.gz", &ok);
        let b = std::fs::read(&good).unwrap();
        let p = d.path().join("trunc.nii.gz");
        std::fs::write(&p, &b[..b.len() - 10]).unwrap();
        err(&p);
        // The memory limit is checked before anything is read.
        let p = Spec {
            dim: [3, 1000, 1000, 100, 1, 1, 1, 1],
            ..Spec::default().nifti2()
        }
        .write(d.path(), "mem.nii", &ok);
        let e = read(&p, &limited(1 << 20)).unwrap_err();
        assert!(matches!(e, IoError::MemoryLimit { .. }), "{e}");
        // NaN samples are a volume error naming the file.
        let nan: Vec<u8> = (0..12).flat_map(|_| f32::NAN.to_le_bytes()).collect();
        let p = Spec {
            datatype: 16,
            ..Spec::default()
        }
        .write(d.path(), "nan.nii", &nan);
        refuses_non_finite(&p);
    }

    /// Reads a pair from bytes, the way [`read`] does from files.
    fn read_pair_bytes(hdr: &[u8], img: &[u8]) -> Result<RawVolume, IoError> {
        let mut r = hdr;
        let opts = ReadOptions::default();
        let p = plan(&read_header(&mut r, "m.hdr", false, true)?, "m.hdr", &opts)?;
        if p.pair {
            read_samples(&p, img, 0, "m.img", img.len() as u64, false)
        } else {
            read_samples(
                &p,
                r,
                p.version.header_bytes(),
                "m.hdr",
                hdr.len() as u64,
                false,
            )
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..800)) {
            let _ = read_from(&bytes[..], "random.nii", bytes.len() as u64, false, &ReadOptions::default());
            let _ = read_pair_bytes(&bytes, &bytes);
        }

        #[test]
        fn random_nifti2_bodies_never_panic(
            bytes in proptest::collection::vec(any::<u8>(), 0..700),
            big in any::<bool>(),
        ) {
            let mut b = bytes;
            b.resize(b.len().max(4), 0);
            let sizeof = if big { 540i32.to_be_bytes() } else { 540i32.to_le_bytes() };
            b[..4].copy_from_slice(&sizeof);
            let _ = read_from(&b[..], "random2.nii", b.len() as u64, false, &ReadOptions::default());
        }

        #[test]
        fn mutated_headers_never_panic(
            edits in proptest::collection::vec((0usize..548, any::<u8>()), 1..8),
            big in any::<bool>(),
            v2 in any::<bool>(),
            pair in any::<bool>(),
            extra in 0usize..40,
        ) {
            let mut s = Spec { big, datatype: 4, qform: 1, sform: 1, ..Spec::default() };
            if pair {
                s = s.pair();
            }
            if v2 {
                s = s.nifti2();
            }
            let mut b = s.header();
            let len = b.len();
            for (pos, byte) in edits {
                b[pos % len] = byte;
            }
            let data = vec![3u8; 24 + extra];
            if pair {
                let _ = read_pair_bytes(&b, &data);
            } else {
                b.extend(&data);
                let _ = read_from(&b[..], "mutated.nii", b.len() as u64, false, &ReadOptions::default());
            }
        }
    }
}
