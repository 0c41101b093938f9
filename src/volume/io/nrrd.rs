//! NRRD reader (Teem's "nearly raw raster data", format versions `NRRD0001`..`NRRD0005`).
//!
//! What is read, and how (field names are matched case-insensitively, with spaces and
//! underscores ignored, so `data file`, `datafile` and `byte_skip` are accepted):
//!
//! * Header: the magic line, then `field: value` lines up to the first empty line (attached data
//!   follows it) or the end of the file (detached header). `#` comments, `key:=value` pairs and
//!   fields bravais does not use (`content`, `kinds`, `units`, `centers`, `labels`, …) are
//!   skipped. A field given twice is an error.
//! * `type`: every NRRD spelling of the 8-, 16-, 32- and 64-bit integers and `float`/`double`.
//!   `int64`/`uint64` (`long long`, …) are converted to `f64`; `block` is refused.
//! * `dimension` must be 3, or 4 when the first or the last axis has size 1 (a single scalar
//!   component or time point); that axis is dropped.
//! * `encoding`: `raw`, `gzip`/`gz`, `ascii`/`text`/`txt`. `bzip2` and `hex` are refused with a
//!   conversion hint. `endian` is required for raw and gzip data wider than one byte.
//! * Geometry: spacing is `spacings` (a `nan` entry means unknown, i.e. 1; a negative spacing is
//!   taken by magnitude), or the length of each `space directions` vector (a `none` entry means
//!   spacing 1). The unit `space directions` are kept as the volume's axis directions
//!   (`volume::frame`: snapped to the nearest rotation, a flip kept a flip, shear dropped); the
//!   samples stay in file order in an axis-aligned box and the renderer turns the camera into
//!   that frame. The origin
//!   is `space origin` (its first three components; `nan` components count as 0), default 0.
//!   `spacings` together with `space directions` is refused, as Teem does. Units are ignored.
//! * Data location: attached after the header, or `data file` in its three forms: one file name
//!   (relative names are relative to the header's folder), `LIST [subdim]` with one name per
//!   following header line, and the printf form `fmt min max step [subdim]` (e.g.
//!   `quarter.%d 1 93 1`). Each file holds `sizes[0]·…·sizes[subdim−1]` samples; `subdim`
//!   defaults to `dimension − 1` (one slice per file). With `subdim` equal to the dimension,
//!   `N` files split the slowest axis into `N` equal slabs (`N` must divide its size), as
//!   Teem's `nrrdLoad` reads them.
//! * `line skip` lines and then `byte skip` bytes are skipped in each data file; `byte skip: -1`
//!   (raw only) means the data are the last bytes of the file. For gzip, the line skip applies to
//!   the compressed file and the byte skip to the decompressed stream, as in Teem.

use std::fs::File;
use std::io::{self, BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use flate2::read::MultiGzDecoder;

use super::decode::{
    check_length, excerpt, last_bytes, malformed, open_sized, read_bytes, unsupported,
};
use super::header::{self, Field, HeaderLines};
use super::{
    CoefficientsOf, Elem, Geometry, IoError, MAX_DEFLATE_RATIO, MAX_SAMPLES, RawVolume,
    ReadOptions, Space, check_size, decode, describe, read_exact_stream,
};
use crate::lattice::Lattice;
use crate::volume::frame;
use crate::volume::{FrameAxis, Layout, RawSamples};

/// Longest header bravais reads (a `LIST` of many file names stays far below this).
const MAX_HEADER_BYTES: u64 = 16 << 20;

/// The hint for features that `unu` can convert away.
const CONVERT_HINT: &str = "convert the file, e.g. `unu save -f nrrd -e gzip -i IN -o OUT.nrrd`";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Raw,
    Gzip,
    Ascii,
}

/// Where the data bytes are.
#[derive(Debug)]
enum DataFiles {
    /// After the header's empty line, at this byte offset of the header file (`None`: the
    /// header ran to the end of the file, so there are no data).
    Attached(Option<u64>),
    /// Separate files, each holding `sizes[0..subdim]` samples.
    Files { paths: Vec<PathBuf>, subdim: usize },
}

/// Reads a NRRD file (`.nrrd` with attached or detached data, or a `.nhdr` detached header).
pub fn read(path: &Path, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    let hfile = path.display().to_string();
    let f = File::open(path).map_err(|source| IoError::Open {
        file: hfile.clone(),
        source,
    })?;
    let mut r = BufReader::new(f);
    let (fields, list, data_offset) = read_header(&mut r, &hfile)?;
    drop(r);
    let p = Parser {
        path,
        file: &hfile,
        fields,
        opts,
    };
    p.finish(list, data_offset)
}

/// Lower-case, spaces and underscores removed: the key fields are matched on.
fn field_key(name: &str) -> String {
    name.chars()
        .filter(|c| !c.is_whitespace() && *c != '_')
        .flat_map(char::to_lowercase)
        .collect()
}

/// The LIST form's file names with the line they came from, when present.
type ListNames = Option<(usize, Vec<String>)>;

/// Reads the magic and the header lines. Returns the fields, the `LIST` file names (when the
/// `data file` field is a `LIST`) and the byte offset just after the header's empty line
/// (`None` when the header ran to the end of the file).
fn read_header<R: BufRead>(
    r: &mut R,
    file: &str,
) -> Result<(Vec<Field>, ListNames, Option<u64>), IoError> {
    let too_long =
        format!("no empty line ends the header within its first {MAX_HEADER_BYTES} bytes");
    let mut lines = HeaderLines::new(r, file, MAX_HEADER_BYTES, &too_long, None);

    let magic = lines.next_line()?.unwrap_or_default();
    let version = magic
        .strip_prefix("NRRD000")
        .and_then(|v| v.parse::<u8>().ok());
    match version {
        Some(1..=5) if magic.len() == 8 => {}
        Some(_) if magic.len() == 8 => {
            return Err(unsupported(
                file,
                format!("NRRD format version {magic:?} (bravais reads NRRD0001 to NRRD0005)"),
                "save the file with a current Teem (`unu save`)",
            ));
        }
        _ => {
            return Err(malformed(
                file,
                "line 1",
                format!(
                    "not a NRRD file: it must start with the magic 'NRRD0001'..'NRRD0005', found {}",
                    excerpt(&magic)
                ),
            ));
        }
    }

    let mut fields: Vec<Field> = Vec::new();
    let mut list: Option<(usize, Vec<String>)> = None;
    loop {
        let Some(line) = lines.next_line()? else {
            return Ok((fields, list, None));
        };
        let line_no = lines.line_no();
        if line.is_empty() {
            return Ok((fields, list, Some(lines.consumed())));
        }
        if let Some((_, names)) = list.as_mut() {
            // After `data file: LIST`, every line up to the end of the header is a file name.
            let name = line.trim();
            if !name.is_empty() {
                names.push(name.to_string());
            }
            continue;
        }
        if line.starts_with('#') {
            continue;
        }
        let Some(colon) = line.find(':') else {
            return Err(malformed(
                file,
                format!("line {line_no}"),
                format!("expected 'field: value', found {}", excerpt(&line)),
            ));
        };
        let (name, rest) = line.split_at(colon);
        let rest = &rest[1..];
        // A `key:=value` pair is kept under the key `=key` (case as written, so it never
        // collides with a field); only bravais's own keys are read.
        let (key, value) = match rest.strip_prefix('=') {
            Some(v) => (format!("={}", name.trim()), v.trim().to_string()),
            None => (field_key(name), rest.trim().to_string()),
        };
        if let Some(prev) = fields.iter().find(|f| f.key == key) {
            return Err(malformed(
                file,
                format!("line {line_no}"),
                format!(
                    "'{}' is given twice (first on line {})",
                    name.trim(),
                    prev.line
                ),
            ));
        }
        if key == "datafile" {
            let mut toks = value.split_whitespace();
            if toks.next() == Some("LIST") {
                list = Some((line_no, Vec::new()));
            }
        }
        fields.push(Field {
            line: line_no,
            key,
            name: name.trim().to_string(),
            value,
        });
    }
}

/// The element type for a NRRD `type` value.
fn parse_type(v: &str) -> Option<Elem> {
    let norm = v
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .to_ascii_lowercase();
    Some(match norm.as_str() {
        "signed char" | "int8" | "int8_t" => Elem::I8,
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => Elem::U8,
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => {
            Elem::I16
        }
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => Elem::U16,
        "int" | "signed int" | "int32" | "int32_t" => Elem::I32,
        "uint" | "unsigned int" | "uint32" | "uint32_t" => Elem::U32,
        "longlong"
        | "long long"
        | "long long int"
        | "signed long long"
        | "signed long long int"
        | "int64"
        | "int64_t" => Elem::I64,
        "ulonglong" | "unsigned long long" | "unsigned long long int" | "uint64" | "uint64_t" => {
            Elem::U64
        }
        "float" => Elem::F32,
        "double" => Elem::F64,
        _ => return None,
    })
}

/// Space names and their dimension.
const SPACES: [(&str, usize); 16] = [
    ("right-anterior-superior", 3),
    ("ras", 3),
    ("left-anterior-superior", 3),
    ("las", 3),
    ("left-posterior-superior", 3),
    ("lps", 3),
    ("right-anterior-superior-time", 4),
    ("rast", 4),
    ("left-anterior-superior-time", 4),
    ("last", 4),
    ("left-posterior-superior-time", 4),
    ("lpst", 4),
    ("scanner-xyz", 3),
    ("scanner-xyz-time", 4),
    ("3d-right-handed", 3),
    ("3d-left-handed", 3),
];

fn space_dim(name: &str) -> Option<usize> {
    let n = name.trim().to_ascii_lowercase();
    match n.as_str() {
        "3d-right-handed-time" | "3d-left-handed-time" => Some(4),
        _ => SPACES.iter().find(|(s, _)| *s == n).map(|&(_, d)| d),
    }
}

/// Parses `(x,y,z) none (a,b,c)`: vectors in parentheses or the word `none`.
fn parse_vectors(v: &str) -> Result<Vec<Option<Vec<f64>>>, String> {
    let mut out = Vec::new();
    let mut s = v.trim_start();
    while !s.is_empty() {
        if let Some(rest) = s.strip_prefix("none") {
            out.push(None);
            s = rest.trim_start();
        } else if let Some(rest) = s.strip_prefix('(') {
            let Some(close) = rest.find(')') else {
                return Err("a vector has no closing ')'".to_string());
            };
            let comps = rest[..close]
                .split(',')
                .map(|c| {
                    let c = c.trim();
                    c.parse::<f64>()
                        .map_err(|_| format!("'{c}' is not a number"))
                })
                .collect::<Result<Vec<f64>, String>>()?;
            out.push(Some(comps));
            s = rest[close + 1..].trim_start();
        } else {
            return Err(format!(
                "expected '(x,y,z)' or 'none', found {}",
                excerpt(s)
            ));
        }
    }
    Ok(out)
}

struct Parser<'a> {
    path: &'a Path,
    file: &'a str,
    fields: Vec<Field>,
    opts: &'a ReadOptions,
}

impl Parser<'_> {
    fn get(&self, key: &str) -> Option<&Field> {
        self.fields.iter().find(|f| f.key == key)
    }

    fn bad(&self, f: &Field, reason: impl Into<String>) -> IoError {
        f.bad(self.file, reason)
    }

    /// Splits a per-axis field and checks it has `dim` entries.
    fn per_axis<'f>(&self, f: &'f Field, dim: usize) -> Result<Vec<&'f str>, IoError> {
        let toks: Vec<&str> = f.value.split_whitespace().collect();
        if toks.len() != dim {
            return Err(self.bad(
                f,
                format!("has {} entries but 'dimension' is {dim}", toks.len()),
            ));
        }
        Ok(toks)
    }

    fn int_field(&self, key: &str, default: i64) -> Result<(i64, Option<&Field>), IoError> {
        match self.get(key) {
            None => Ok((default, None)),
            Some(f) => f
                .value
                .parse::<i64>()
                .map(|v| (v, Some(f)))
                .map_err(|_| self.bad(f, format!("is '{}', not an integer", f.value))),
        }
    }

    fn finish(&self, list: ListNames, data_offset: Option<u64>) -> Result<RawVolume, IoError> {
        let file = self.file;
        let missing = |what: &str| malformed(file, "header", format!("'{what}' is missing"));

        // type
        let tf = self.get("type").ok_or_else(|| missing("type"))?;
        let elem = match parse_type(&tf.value) {
            Some(e) => e,
            None if tf.value.trim().eq_ignore_ascii_case("block") => {
                return Err(unsupported(
                    file,
                    "'type: block' (opaque blocks of bytes)",
                    "bravais needs scalar samples; convert the data to a scalar type",
                ));
            }
            None => {
                return Err(self.bad(
                    tf,
                    format!(
                        "names an unknown type '{}' (expected e.g. uchar, short, ushort, int, uint, float, double)",
                        tf.value
                    ),
                ));
            }
        };

        // dimension and sizes
        let df = self.get("dimension").ok_or_else(|| missing("dimension"))?;
        let dim: usize = df
            .value
            .parse()
            .map_err(|_| self.bad(df, format!("is '{}', not a positive integer", df.value)))?;
        if dim == 0 {
            return Err(self.bad(df, "must be at least 1"));
        }
        if dim < 3 {
            return Err(unsupported(
                file,
                format!("a {dim}D array ('dimension: {dim}')"),
                "bravais renders 3D volumes; give a NRRD with 'dimension: 3'",
            ));
        }
        if dim > 4 {
            return Err(unsupported(
                file,
                format!("a {dim}D array ('dimension: {dim}')"),
                "bravais reads 3D scalar volumes; extract one 3D volume, e.g. with `unu slice`",
            ));
        }
        let sf = self.get("sizes").ok_or_else(|| missing("sizes"))?;
        let sizes = self
            .per_axis(sf, dim)?
            .iter()
            .enumerate()
            .map(|(i, t)| match t.parse::<u64>() {
                Ok(0) => Err(self.bad(
                    sf,
                    format!("entry {} is 0; every axis needs at least one sample", i + 1),
                )),
                Ok(v) => Ok(v),
                Err(_) => Err(self.bad(
                    sf,
                    format!("entry {} ('{t}') is not a positive integer", i + 1),
                )),
            })
            .collect::<Result<Vec<u64>, IoError>>()?;
        // The three axes kept: a bravais BCC/FCC volume drops its coset axis (last: separate
        // storage, first: interleaved); any other 4D array a first or last axis of size 1.
        let (lattice, layout) = self.lattice(dim, &sizes)?;
        let kept: [usize; 3] = if lattice != Lattice::Cc {
            match layout {
                Layout::Separate => [0, 1, 2],
                Layout::Interleaved => [1, 2, 3],
            }
        } else if dim == 3 {
            [0, 1, 2]
        } else if self.frame_axis(&sizes) == 0 {
            [1, 2, 3]
        } else {
            [0, 1, 2]
        };
        // A CC 4D array holds frames along its remaining axis (one frame when it has size 1).
        let frame_axis = (0..dim).find(|a| !kept.contains(a));
        let frames = match frame_axis {
            Some(a) if lattice == Lattice::Cc => {
                super::pick_frame(self.path, (sizes[a], self.frame_kind(a)), self.opts)?
            }
            _ => super::pick_frame(self.path, (1, FrameAxis::Frame), self.opts)?,
        };
        let total = check_size(
            self.path,
            &sizes,
            elem,
            self.opts,
            "crop or downsample the volume (e.g. `unu resample`)",
        )?;

        // encoding and endian
        let encoding = match self.get("encoding") {
            None => return Err(missing("encoding")),
            Some(f) => match f.value.to_ascii_lowercase().as_str() {
                "raw" => Encoding::Raw,
                "gzip" | "gz" => Encoding::Gzip,
                "ascii" | "text" | "txt" => Encoding::Ascii,
                e @ ("bzip2" | "bz2" | "hex" | "zrl") => {
                    return Err(unsupported(file, format!("'encoding: {e}'"), CONVERT_HINT));
                }
                e => {
                    return Err(self.bad(
                        f,
                        format!("names an unknown encoding '{e}' (expected raw, gzip or ascii)"),
                    ));
                }
            },
        };
        let big_endian = match self.get("endian") {
            Some(f) => match f.value.to_ascii_lowercase().as_str() {
                "little" => false,
                "big" => true,
                e => return Err(self.bad(f, format!("is '{e}', neither 'little' nor 'big'"))),
            },
            None if elem.size() > 1 && encoding != Encoding::Ascii => {
                return Err(malformed(
                    file,
                    "header",
                    format!(
                        "'endian' is missing, but {}-byte samples in {} encoding need it",
                        elem.size(),
                        if encoding == Encoding::Raw {
                            "raw"
                        } else {
                            "gzip"
                        }
                    ),
                ));
            }
            None => false,
        };

        let (spacing, origin, direction) = self.geometry(dim, &kept)?;
        let (origin, direction, space) = self.space(origin, direction);
        self.check_bravais_geometry(lattice, spacing, origin)?;
        let coefficients = self.coefficients()?;

        // skips
        let (line_skip, lsf) = self.int_field("lineskip", 0)?;
        if line_skip < 0 {
            return Err(self.bad(lsf.unwrap_or(tf), "must be 0 or more"));
        }
        let (byte_skip, bsf) = self.int_field("byteskip", 0)?;
        if byte_skip < -1 {
            return Err(self.bad(bsf.unwrap_or(tf), "must be -1 or more"));
        }
        if byte_skip == -1 && encoding != Encoding::Raw {
            return Err(unsupported(
                file,
                "'byte skip: -1' with gzip or ascii encoding",
                "give the actual number of bytes to skip",
            ));
        }

        // data location
        let data = self.data_files(list, data_offset, dim, &sizes)?;
        let dims_kept = kept.map(|a| sizes[a]);
        let what = describe(&dims_kept, elem);
        let mut src = Source {
            header: self.file,
            elem,
            encoding,
            line_skip: line_skip as u64,
            byte_skip,
            what: what.clone(),
        };
        let samples = match &data {
            DataFiles::Attached(off) => {
                let Some(off) = *off else {
                    return Err(IoError::TooShort {
                        file: file.to_string(),
                        what,
                        expected: total * elem.size() as u64,
                        got: 0,
                    });
                };
                src.read(self.path, file, off, total)?
            }
            DataFiles::Files { paths, subdim } => {
                let shape = header::file_shape(&sizes, *subdim, paths.len());
                let per: u64 = shape.iter().product();
                if paths.len() > 1 {
                    src.what = format!(
                        "one of {} files, each of {}",
                        paths.len(),
                        describe(&shape, elem)
                    );
                }
                let mut parts = Vec::with_capacity(paths.len());
                for p in paths {
                    let shown = format!("{} (data file of {})", p.display(), file);
                    if !p.exists() {
                        // Resolved from the header's path as given, as Teem does (`data_files`).
                        let folder = match p.parent() {
                            Some(f) if !f.as_os_str().is_empty() => f.to_path_buf(),
                            _ => PathBuf::from("."),
                        };
                        let folder = std::path::absolute(&folder).unwrap_or(folder);
                        return Err(IoError::DataFileMissing {
                            header: file.to_string(),
                            name: p.file_name().unwrap_or_default().to_string_lossy().into(),
                            folder: folder.display().to_string(),
                        });
                    }
                    parts.push(src.read(p, &shown, 0, per)?);
                }
                concat(parts)
            }
        };
        let samples = match samples {
            Payload::Bytes(b) => decode(&b, elem, big_endian),
            Payload::Samples(s) => s,
        };
        let samples = match frame_axis {
            Some(a) if frames.count > 1 => samples.frame(frames.count, frames.index, a == 0),
            _ => samples,
        };
        let dims = dims_kept.map(|d| d as usize);
        Ok(RawVolume {
            lattice,
            layout,
            dims,
            spacing,
            origin,
            direction,
            space,
            units: None,
            windows: Vec::new(),
            samples,
            frames,
            coefficients,
            notes: Vec::new(),
        })
    }

    /// The world frame that `space` names, with origin and axes turned into RAS+ for the three
    /// anatomical spaces ([`frame::Space`]: `left-posterior-superior` negates x and y,
    /// `left-anterior-superior` x). `scanner-xyz`, the `3D-…-handed` spaces and a bare `space
    /// dimension` are physical without anatomical axes; neither (per-axis `spacings`) is index
    /// space.
    fn space(&self, origin: [f64; 3], direction: frame::Axes) -> ([f64; 3], frame::Axes, Space) {
        let Some(f) = self.get("space") else {
            let space = match self.get("spacedimension") {
                Some(_) => Space::Physical {
                    from: "NRRD space dimension",
                },
                None => Space::Index,
            };
            return (origin, direction, space);
        };
        let name = f.value.trim().to_ascii_lowercase();
        let (code, from) = match name.as_str() {
            "right-anterior-superior" | "ras" | "right-anterior-superior-time" | "rast" => {
                ("RAS", "NRRD space right-anterior-superior")
            }
            "left-anterior-superior" | "las" | "left-anterior-superior-time" | "last" => {
                ("LAS", "NRRD space left-anterior-superior")
            }
            "left-posterior-superior" | "lps" | "left-posterior-superior-time" | "lpst" => {
                ("LPS", "NRRD space left-posterior-superior")
            }
            n if n.starts_with("scanner") => {
                return (
                    origin,
                    direction,
                    Space::Physical {
                        from: "NRRD space scanner-xyz",
                    },
                );
            }
            _ => {
                return (
                    origin,
                    direction,
                    Space::Physical {
                        from: "NRRD 3D space",
                    },
                );
            }
        };
        let signs = frame::signs_to_ras(code).expect("known code");
        let (o, d) = frame::to_ras(signs, origin, direction);
        (o, d, Space::Patient { from })
    }

    /// The frame axis of a CC 4D array, the first or the last: the one whose `space directions`
    /// entry is `none`; else the one whose `kinds` entry is not spatial (`domain`, `space`; e.g.
    /// `vector`, `list`, `time`); else the first if it has size 1 (a single frame); else
    /// the last (slowest) axis, where a series of volumes keeps its time points.
    fn frame_axis(&self, sizes: &[u64]) -> usize {
        if let Some(f) = self.get("spacedirections")
            && let Ok(vecs) = parse_vectors(&f.value)
            && vecs.len() == 4
        {
            match (vecs[0].is_none(), vecs[3].is_none()) {
                (true, false) => return 0,
                (false, true) => return 3,
                _ => {}
            }
        }
        if let Some(f) = self.get("kinds") {
            let toks: Vec<String> = f
                .value
                .split_whitespace()
                .map(|t| t.to_ascii_lowercase())
                .collect();
            let spatial = |t: &String| matches!(t.as_str(), "domain" | "space");
            if toks.len() == 4 {
                match (spatial(&toks[0]), spatial(&toks[3])) {
                    (false, true) => return 0,
                    (true, false) => return 3,
                    _ => {}
                }
            }
        }
        if sizes[0] == 1 {
            return 0;
        }
        3
    }

    /// What the frame axis `a` holds by its `kinds` entry: `time`; a channel or component for
    /// the kinds of per-sample tuples (`vector`, `RGB-color`, `3-vector`, `quaternion`, the
    /// matrices, …); frames for the others (`list`, `domain`, `space`, `stub`, `???`) or no
    /// `kinds` field.
    fn frame_kind(&self, a: usize) -> FrameAxis {
        let Some(f) = self.get("kinds") else {
            return FrameAxis::Frame;
        };
        match f
            .value
            .split_whitespace()
            .nth(a)
            .map(str::to_ascii_lowercase)
        {
            Some(k) if k == "time" => FrameAxis::Time,
            Some(k)
                if !matches!(
                    k.as_str(),
                    "domain" | "space" | "list" | "stub" | "scalar" | "none" | "???"
                ) =>
            {
                FrameAxis::Channel
            }
            _ => FrameAxis::Frame,
        }
    }

    /// The value of the bravais key `bravais.NAME`, when given.
    fn key(&self, name: &str) -> Option<&Field> {
        self.get(&format!("=bravais.{name}"))
    }

    /// The lattice and storage scheme from the bravais keys (see the module documentation):
    /// CC when `bravais.lattice` is absent. A BCC/FCC volume must be 4D with its coset axis
    /// first (interleaved) or last (separate), of size 2 (BCC) or 4 (FCC).
    fn lattice(&self, dim: usize, sizes: &[u64]) -> Result<(Lattice, Layout), IoError> {
        let Some(lf) = self.key("lattice") else {
            return Ok((Lattice::Cc, Layout::Separate));
        };
        let lattice: Lattice = lf.value.parse().map_err(|e: String| self.bad(lf, e))?;
        let layout = match self.key("storage") {
            Some(f) => Some(f.value.parse::<Layout>().map_err(|e| self.bad(f, e))?),
            None => None,
        };
        if lattice == Lattice::Cc {
            return Ok((lattice, Layout::Separate));
        }
        let n = lattice.cosets() as u64;
        if dim != 4 {
            return Err(self.bad(
                lf,
                format!(
                    "is {lattice}, which needs 'dimension: 4' (three space axes and a coset axis of size {n}), not {dim}"
                ),
            ));
        }
        let layout = match layout {
            Some(l) => l,
            None if sizes[3] == n => Layout::Separate,
            None => Layout::Interleaved,
        };
        let axis = match layout {
            Layout::Separate => 3,
            Layout::Interleaved => 0,
        };
        if sizes[axis] != n {
            return Err(self.bad(
                lf,
                format!(
                    "is {lattice} with {layout} storage, so axis {} of 'sizes' must be the {n} cosets, but it is {}",
                    axis + 1,
                    sizes[axis]
                ),
            ));
        }
        Ok((lattice, layout))
    }

    /// `bravais.coefficients` and `bravais.sample_range`, both or neither: a file of spline
    /// coefficients (see `write.rs`). The spline's name is checked when a filter is built.
    fn coefficients(&self) -> Result<Option<CoefficientsOf>, IoError> {
        match (self.key("coefficients"), self.key("sample_range")) {
            (None, None) => Ok(None),
            (Some(c), None) => Err(self.bad(
                c,
                "is given without 'bravais.sample_range:=lo hi', the raw range of the samples the coefficients were solved from; add it, or convert the samples again",
            )),
            (None, Some(r)) => Err(self.bad(
                r,
                "is given without 'bravais.coefficients', the spline whose coefficients the file holds",
            )),
            (Some(c), Some(r)) => {
                let v: Vec<f64> = r
                    .value
                    .split_whitespace()
                    .map(str::parse)
                    .collect::<Result<_, _>>()
                    .unwrap_or_default();
                match v[..] {
                    [lo, hi] if lo.is_finite() && hi.is_finite() && lo <= hi => {
                        Ok(Some(CoefficientsOf {
                            spline: c.value.trim().to_string(),
                            sample_range: (lo, hi),
                        }))
                    }
                    _ => Err(self.bad(
                        r,
                        format!("is '{}', not two finite numbers 'lo hi' with lo <= hi", r.value),
                    )),
                }
            }
        }
    }

    /// `bravais.coset_spacing` and `bravais.origin`, when given, must agree with the standard
    /// geometry fields, which stay the source of truth for other NRRD tools.
    fn check_bravais_geometry(
        &self,
        lattice: Lattice,
        spacing: [f64; 3],
        origin: [f64; 3],
    ) -> Result<(), IoError> {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300);
        if let Some(f) = self.key("coset_spacing") {
            let h: f64 = f
                .value
                .parse()
                .map_err(|_| self.bad(f, format!("is '{}', not a number", f.value)))?;
            if lattice != Lattice::Cc && !spacing.iter().all(|&s| close(s, h)) {
                return Err(self.bad(
                    f,
                    format!("is {h} but the space axes have spacings {spacing:?}; they must agree"),
                ));
            }
        }
        if let Some(f) = self.key("origin") {
            let v = parse_vectors(&f.value)
                .ok()
                .and_then(|v| match v.as_slice() {
                    [Some(v)] if v.len() == 3 => Some([v[0], v[1], v[2]]),
                    _ => None,
                })
                .ok_or_else(|| self.bad(f, "must be one vector '(x,y,z)'"))?;
            if !(0..3).all(|k| close(v[k], origin[k]) || (v[k] - origin[k]).abs() < 1e-12) {
                return Err(self.bad(
                    f,
                    format!("is {v:?} but 'space origin' is {origin:?}; they must agree"),
                ));
            }
        }
        Ok(())
    }

    /// Spacing, origin and axis directions of the kept axes.
    fn geometry(&self, dim: usize, kept: &[usize; 3]) -> Result<Geometry, IoError> {
        let spacings = self.get("spacings");
        let dirs = self.get("spacedirections");
        if let (Some(_), Some(d)) = (spacings, dirs) {
            return Err(malformed(
                self.file,
                format!("line {}", d.line),
                "'spacings' and 'space directions' are both given; NRRD allows only one, remove one",
            ));
        }
        // Space dimension from `space` or `space dimension`.
        let mut sdim = None;
        if let Some(f) = self.get("space") {
            sdim = Some(space_dim(&f.value).ok_or_else(|| {
                self.bad(
                    f,
                    format!(
                        "names an unknown space '{}' (expected e.g. right-anterior-superior, \
                         left-posterior-superior, scanner-xyz, 3D-right-handed)",
                        f.value
                    ),
                )
            })?);
        }
        if let Some(f) = self.get("spacedimension") {
            let d: usize =
                f.value.parse().ok().filter(|&d| d > 0).ok_or_else(|| {
                    self.bad(f, format!("is '{}', not a positive integer", f.value))
                })?;
            if let Some(s) = sdim
                && s != d
            {
                return Err(self.bad(f, format!("is {d} but 'space' implies {s}")));
            }
            sdim = Some(d);
        }

        let mut spacing = [1.0f64; 3];
        let mut direction = frame::IDENTITY;
        if let Some(f) = spacings {
            let toks = self.per_axis(f, dim)?;
            for (k, &a) in kept.iter().enumerate() {
                let t = toks[a];
                let v: f64 = t
                    .parse()
                    .map_err(|_| self.bad(f, format!("entry {} ('{t}') is not a number", a + 1)))?;
                if v.is_nan() {
                    continue; // unknown: default 1
                }
                if v == 0.0 || !v.is_finite() {
                    return Err(self.bad(
                        f,
                        format!(
                            "entry {} is {t}; a spacing must be finite and non-zero",
                            a + 1
                        ),
                    ));
                }
                spacing[k] = v.abs();
            }
        }
        if let Some(f) = dirs {
            let vecs =
                parse_vectors(&f.value).map_err(|e| self.bad(f, format!("is not valid: {e}")))?;
            if vecs.len() != dim {
                return Err(self.bad(
                    f,
                    format!("has {} entries but 'dimension' is {dim}", vecs.len()),
                ));
            }
            let want = sdim.or_else(|| vecs.iter().flatten().next().map(Vec::len));
            for (i, v) in vecs.iter().enumerate() {
                if let (Some(v), Some(w)) = (v, want)
                    && v.len() != w
                {
                    return Err(self.bad(
                        f,
                        format!(
                            "vector {} has {} components but the space dimension is {w}",
                            i + 1,
                            v.len()
                        ),
                    ));
                }
            }
            for (k, &a) in kept.iter().enumerate() {
                if let Some(v) = &vecs[a] {
                    let n = v.iter().map(|c| c * c).sum::<f64>().sqrt();
                    if n == 0.0 || !n.is_finite() {
                        return Err(self.bad(
                            f,
                            format!(
                                "vector {} has length {n}; it must be finite and non-zero",
                                a + 1
                            ),
                        ));
                    }
                    spacing[k] = n;
                    if v.len() == 3 {
                        direction[k] = [v[0] / n, v[1] / n, v[2] / n];
                    }
                }
            }
            frame::validate(&direction).map_err(|e| self.bad(f, format!("is not usable: {e}")))?;
        }
        let mut origin = [0.0f64; 3];
        if let Some(f) = self.get("spaceorigin") {
            let vecs =
                parse_vectors(&f.value).map_err(|e| self.bad(f, format!("is not valid: {e}")))?;
            let v = match vecs.as_slice() {
                [Some(v)] => v,
                _ => return Err(self.bad(f, "must be one vector '(x,y,z)'")),
            };
            if let Some(w) = sdim
                && v.len() != w
            {
                return Err(self.bad(
                    f,
                    format!("has {} components but the space dimension is {w}", v.len()),
                ));
            }
            for (k, c) in v.iter().take(3).enumerate() {
                if c.is_infinite() {
                    return Err(self.bad(f, "must have finite components (or nan for unknown)"));
                }
                origin[k] = if c.is_nan() { 0.0 } else { *c };
            }
        }
        Ok((spacing, origin, direction))
    }

    /// Resolves `data file` (or attached data). A relative name is relative to the folder of
    /// the header's path as given, symlinks not followed, as Teem's `nrrdLoad` does: a header
    /// linked from elsewhere reads the data beside the link.
    fn data_files(
        &self,
        list: ListNames,
        data_offset: Option<u64>,
        dim: usize,
        sizes: &[u64],
    ) -> Result<DataFiles, IoError> {
        let Some(f) = self.get("datafile") else {
            return Ok(DataFiles::Attached(data_offset));
        };
        let dir = self.path.parent().unwrap_or(Path::new(""));
        let toks: Vec<&str> = f.value.split_whitespace().collect();
        let files = header::DataFiles {
            file: self.file,
            field: f,
            dir,
            sizes,
            subdim_word: "subdim",
            sizes_need: "the sizes need",
            split_slowest: true,
        };
        if let Some((_, names)) = list {
            let (paths, subdim) = files.listed(&toks, &names)?;
            return Ok(DataFiles::Files { paths, subdim });
        }
        let ints: Vec<Option<i64>> = toks
            .iter()
            .skip(1)
            .take(3)
            .map(|t| t.parse().ok())
            .collect();
        if (4..=5).contains(&toks.len()) && ints.iter().all(Option::is_some) {
            let range = match ints.as_slice() {
                [Some(a), Some(b), Some(c)] => (*a, *b, *c),
                _ => return Err(self.bad(f, "must be 'format min max step [subdim]'")),
            };
            let (paths, subdim) = files.numbered(toks[0], range, toks.get(4))?;
            return Ok(DataFiles::Files { paths, subdim });
        }
        if f.value.is_empty() {
            return Err(self.bad(f, "gives no file name"));
        }
        Ok(DataFiles::Files {
            paths: vec![dir.join(&f.value)],
            subdim: dim,
        })
    }
}

/// The bytes (raw, gzip) or already parsed samples (ascii) of one data file.
enum Payload {
    Bytes(Vec<u8>),
    Samples(RawSamples),
}

fn concat(parts: Vec<Payload>) -> Payload {
    let mut it = parts.into_iter();
    let Some(first) = it.next() else {
        return Payload::Bytes(Vec::new());
    };
    match first {
        Payload::Bytes(mut b) => {
            for p in it {
                if let Payload::Bytes(x) = p {
                    b.extend_from_slice(&x);
                }
            }
            Payload::Bytes(b)
        }
        Payload::Samples(mut s) => {
            for p in it {
                if let Payload::Samples(x) = p {
                    append(&mut s, x);
                }
            }
            Payload::Samples(s)
        }
    }
}

fn append(a: &mut RawSamples, b: RawSamples) {
    match (a, b) {
        (RawSamples::U8(a), RawSamples::U8(b)) => a.extend(b),
        (RawSamples::I8(a), RawSamples::I8(b)) => a.extend(b),
        (RawSamples::U16(a), RawSamples::U16(b)) => a.extend(b),
        (RawSamples::I16(a), RawSamples::I16(b)) => a.extend(b),
        (RawSamples::U32(a), RawSamples::U32(b)) => a.extend(b),
        (RawSamples::I32(a), RawSamples::I32(b)) => a.extend(b),
        (RawSamples::F32(a), RawSamples::F32(b)) => a.extend(b),
        (RawSamples::F64(a), RawSamples::F64(b)) => a.extend(b),
        _ => {}
    }
}

/// How to read each data file.
struct Source<'a> {
    header: &'a str,
    elem: Elem,
    encoding: Encoding,
    line_skip: u64,
    byte_skip: i64,
    what: String,
}

impl Source<'_> {
    /// Reads `count` samples from `path` starting at byte `start` (then line skip, byte skip).
    fn read(&self, path: &Path, shown: &str, start: u64, count: u64) -> Result<Payload, IoError> {
        let read_err = |source: io::Error| IoError::Read {
            file: shown.to_string(),
            source,
        };
        let (f, len) = open_sized(path, shown)?;
        let mut r = BufReader::with_capacity(1 << 16, f);
        r.seek(SeekFrom::Start(start)).map_err(read_err)?;
        for i in 0..self.line_skip {
            if r.skip_until(b'\n').map_err(read_err)? == 0 {
                return Err(malformed(
                    self.header,
                    "'line skip'",
                    format!(
                        "{shown} ends after {i} of the {} lines to skip",
                        self.line_skip
                    ),
                ));
            }
        }
        let pos = r.stream_position().map_err(read_err)?;
        let avail = len.saturating_sub(pos);
        let need = count * self.elem.size() as u64; // count ≤ 2^31, no overflow
        match self.encoding {
            Encoding::Raw => {
                let skip = if self.byte_skip < 0 {
                    last_bytes(shown, &self.what, need, avail)?
                } else {
                    let bs = self.byte_skip as u64;
                    let what = if bs > 0 {
                        format!("{} after a byte skip of {bs}", self.what)
                    } else {
                        self.what.to_string()
                    };
                    check_length(shown, what, bs.saturating_add(need), avail)?;
                    bs
                };
                r.seek(SeekFrom::Current(skip as i64)).map_err(read_err)?;
                Ok(Payload::Bytes(read_bytes(&mut r, need, shown)?))
            }
            Encoding::Gzip => {
                let mut dec = MultiGzDecoder::new(r);
                let bs = self.byte_skip.max(0) as u64;
                let skipped = io::copy(&mut (&mut dec).take(bs), &mut io::sink())
                    .map_err(|source| IoError::stream(shown, true, source))?;
                if skipped < bs {
                    return Err(IoError::TooShort {
                        file: shown.to_string(),
                        what: format!("a byte skip of {bs} before {}", self.what),
                        expected: bs.saturating_add(need),
                        got: skipped,
                    });
                }
                let buf = read_exact_stream(
                    dec,
                    need,
                    avail.saturating_mul(MAX_DEFLATE_RATIO),
                    shown,
                    &self.what,
                    true,
                )?;
                Ok(Payload::Bytes(buf))
            }
            Encoding::Ascii => {
                let bs = self.byte_skip.max(0) as u64;
                if avail < bs {
                    return Err(IoError::TooShort {
                        file: shown.to_string(),
                        what: "the byte skip".to_string(),
                        expected: bs,
                        got: avail,
                    });
                }
                r.seek(SeekFrom::Current(bs as i64)).map_err(read_err)?;
                let mut text = Vec::new();
                r.read_to_end(&mut text).map_err(read_err)?;
                let text = String::from_utf8_lossy(&text);
                let s = parse_ascii(&text, self.elem, count)
                    .map_err(|reason| malformed(shown, "ascii data", reason))?;
                Ok(Payload::Samples(s))
            }
        }
    }
}

/// Parses `count` whitespace- or comma-separated numbers of type `elem`.
fn parse_ascii(text: &str, elem: Elem, count: u64) -> Result<RawSamples, String> {
    let toks = text
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty());
    let cap = usize::try_from(count.min(MAX_SAMPLES))
        .unwrap_or(0)
        .min(text.len() / 2 + 1);
    let mut ints: Vec<i128> = Vec::new();
    let mut floats: Vec<f64> = Vec::new();
    let float = matches!(elem, Elem::F32 | Elem::F64);
    if float {
        floats.reserve(cap);
    } else {
        ints.reserve(cap);
    }
    let (lo, hi): (i128, i128) = match elem {
        Elem::U8 => (0, u8::MAX as i128),
        Elem::I8 => (i8::MIN as i128, i8::MAX as i128),
        Elem::U16 => (0, u16::MAX as i128),
        Elem::I16 => (i16::MIN as i128, i16::MAX as i128),
        Elem::U32 => (0, u32::MAX as i128),
        Elem::I32 => (i32::MIN as i128, i32::MAX as i128),
        Elem::U64 => (0, u64::MAX as i128),
        Elem::I64 => (i64::MIN as i128, i64::MAX as i128),
        Elem::F32 | Elem::F64 => (0, 0),
    };
    let mut n = 0u64;
    for t in toks {
        if n == count {
            return Err(format!(
                "holds more than the {count} values the header's sizes need"
            ));
        }
        if float {
            let v: f64 = t
                .parse()
                .map_err(|_| format!("value {} ('{t}') is not a number", n + 1))?;
            floats.push(v);
        } else {
            let v: i128 = t
                .parse()
                .map_err(|_| format!("value {} ('{t}') is not an integer", n + 1))?;
            if v < lo || v > hi {
                return Err(format!(
                    "value {} ({v}) is out of range for {}",
                    n + 1,
                    elem.name()
                ));
            }
            ints.push(v);
        }
        n += 1;
    }
    if n < count {
        return Err(format!(
            "holds {n} values, but the header's sizes need {count}"
        ));
    }
    Ok(match elem {
        Elem::U8 => RawSamples::U8(ints.into_iter().map(|v| v as u8).collect()),
        Elem::I8 => RawSamples::I8(ints.into_iter().map(|v| v as i8).collect()),
        Elem::U16 => RawSamples::U16(ints.into_iter().map(|v| v as u16).collect()),
        Elem::I16 => RawSamples::I16(ints.into_iter().map(|v| v as i16).collect()),
        Elem::U32 => RawSamples::U32(ints.into_iter().map(|v| v as u32).collect()),
        Elem::I32 => RawSamples::I32(ints.into_iter().map(|v| v as i32).collect()),
        Elem::U64 | Elem::I64 => RawSamples::F64(ints.into_iter().map(|v| v as f64).collect()),
        Elem::F32 => RawSamples::F32(floats.into_iter().map(|v| v as f32).collect()),
        Elem::F64 => RawSamples::F64(floats),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::io::test_support::{
        encoded, err, err_with, fuzz_mutated, fuzz_random_bytes, gz, ramp, refuses_non_finite,
        samples, values, write,
    };
    use crate::volume::io::{LoadOptions, load};

    /// An attached NRRD: `fields` (one per line) then the data.
    fn attached(dir: &Path, name: &str, fields: &str, data: &[u8]) -> PathBuf {
        let mut b = format!("NRRD0004\n# a comment\nkey:=value\n{fields}\n\n").into_bytes();
        b.extend_from_slice(data);
        write(dir, name, &b)
    }

    /// Values and their encoding for each type name.
    fn typed(ty: &str, big: bool) -> (Vec<f64>, Vec<u8>) {
        macro_rules! enc {
            ($t:ty, $vals:expr) => {
                encoded::<$t>($vals, big)
            };
        }
        match ty {
            "uchar" | "unsigned char" | "uint8" | "uint8_t" => {
                enc!(u8, vec![0, 1, 128, 255, 7, 9, 3, 2])
            }
            "signed char" | "int8" | "int8_t" => enc!(i8, vec![0, -1, -128, 127, 7, 9, 3, 2]),
            "short" | "short int" | "signed short" | "int16" => {
                enc!(i16, vec![0, -1, i16::MIN, i16::MAX, 700, 9, 3, 258])
            }
            "ushort" | "unsigned short" | "uint16" => {
                enc!(u16, vec![0, 1, 65535, 256, 700, 9, 3, 258])
            }
            "int" | "int32" => enc!(i32, vec![0, -1, i32::MIN, i32::MAX, 70000, 9, 3, 258]),
            "uint" | "uint32" => enc!(u32, vec![0, 1, u32::MAX, 1 << 24, 70000, 9, 3, 258]),
            "int64" | "long long" => enc!(i64, vec![0, -1, -(1 << 40), 1 << 50, 70000, 9, 3, 258]),
            "uint64" | "unsigned long long" => {
                enc!(u64, vec![0, 1, 1 << 40, 1 << 50, 70000, 9, 3, 258])
            }
            "float" => enc!(f32, vec![0.0, -1.5, 1e30, 3.25, 7.0, 9.0, 3.0, 2.0]),
            "double" => enc!(f64, vec![0.0, -1.5, 1e300, 3.25, 7.0, 9.0, 3.0, 2.0]),
            _ => unreachable!(),
        }
    }

    const TYPES: [&str; 26] = [
        "uchar",
        "unsigned char",
        "uint8",
        "uint8_t",
        "signed char",
        "int8",
        "int8_t",
        "short",
        "short int",
        "signed short",
        "int16",
        "ushort",
        "unsigned short",
        "uint16",
        "int",
        "int32",
        "uint",
        "uint32",
        "int64",
        "long long",
        "uint64",
        "unsigned long long",
        "float",
        "double",
        "float",
        "double",
    ];

    #[test]
    fn every_type_endianness_and_encoding() {
        let d = tempfile::tempdir().unwrap();
        for ty in TYPES {
            for big in [false, true] {
                for enc in ["raw", "gzip", "gz"] {
                    let (want, bytes) = typed(ty, big);
                    let data = if enc == "raw" {
                        bytes.clone()
                    } else {
                        gz(&bytes)
                    };
                    let endian = if big { "big" } else { "little" };
                    let fields = format!(
                        "type: {ty}\ndimension: 3\nsizes: 2 2 2\nendian: {endian}\nencoding: {enc}"
                    );
                    let p = attached(d.path(), "t.nrrd", &fields, &data);
                    let v = read(&p, &ReadOptions::default())
                        .unwrap_or_else(|e| panic!("{ty} {enc} {endian}: {e}"));
                    assert_eq!(v.dims, [2, 2, 2]);
                    assert_eq!(v.spacing, [1.0; 3]);
                    assert_eq!(v.origin, [0.0; 3]);
                    assert_eq!(values(&v.samples), want, "{ty} {enc} {endian}");
                    // Detached: the same data in a separate file.
                    write(d.path(), "t.data", &data);
                    let h = write(
                        d.path(),
                        "t.nhdr",
                        format!("NRRD0005\n{fields}\ndata file: t.data\n").as_bytes(),
                    );
                    assert_eq!(samples(read, &h), want, "{ty} {enc} detached");
                }
            }
        }
        // The volume keeps the voxel type (64-bit integers become f64).
        let (_, bytes) = typed("ushort", true);
        let p = attached(
            d.path(),
            "u.nrrd",
            "type: ushort\ndimension: 3\nsizes: 2 2 2\nendian: big\nencoding: raw",
            &bytes,
        );
        let v = load(&p, &LoadOptions::default()).unwrap();
        assert_eq!(v.voxel_type(), crate::volume::VoxelType::U16);
        assert_eq!(v.data_range(), (0.0, 65535.0));
    }

    #[test]
    fn ascii_encoding() {
        let d = tempfile::tempdir().unwrap();
        let p = attached(
            d.path(),
            "a.nrrd",
            "type: short\ndimension: 3\nsizes: 2 2 1\nencoding: ascii",
            b"1 -2\n3,  4\n",
        );
        assert_eq!(samples(read, &p), vec![1.0, -2.0, 3.0, 4.0]);
        let p = attached(
            d.path(),
            "f.nrrd",
            "type: float\ndimension: 3\nsizes: 3 1 1\nencoding: text",
            b"1.5 2e3 -0.25",
        );
        assert_eq!(samples(read, &p), vec![1.5, 2000.0, -0.25]);
        let p = attached(
            d.path(),
            "s.nrrd",
            "type: uchar\ndimension: 3\nsizes: 3 1 1\nencoding: txt",
            b"1 2",
        );
        assert!(err(read, &p).contains("holds 2 values"));
        let p = attached(
            d.path(),
            "l.nrrd",
            "type: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: ascii",
            b"1 2",
        );
        assert!(err(read, &p).contains("more than the 1 values"));
        let p = attached(
            d.path(),
            "r.nrrd",
            "type: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: ascii",
            b"256",
        );
        assert!(err(read, &p).contains("out of range for u8"));
        let p = attached(
            d.path(),
            "x.nrrd",
            "type: int\ndimension: 3\nsizes: 1 1 1\nencoding: ascii",
            b"1.5",
        );
        assert!(err(read, &p).contains("not an integer"));
    }

    #[test]
    fn the_frame_axis_is_named_by_its_kind() {
        let d = tempfile::tempdir().unwrap();
        let data: Vec<u8> = (0..12).collect();
        for (i, (kinds, axis)) in [
            ("RGB-color domain domain domain", FrameAxis::Channel),
            ("vector domain domain domain", FrameAxis::Channel),
            ("3-vector domain domain domain", FrameAxis::Channel),
            ("domain domain domain time", FrameAxis::Time),
            ("domain domain domain list", FrameAxis::Frame),
            ("", FrameAxis::Frame),
        ]
        .into_iter()
        .enumerate()
        {
            let sizes = if axis == FrameAxis::Channel {
                "3 2 2 1"
            } else {
                "2 2 1 3"
            };
            let kinds = if kinds.is_empty() {
                String::new()
            } else {
                format!("kinds: {kinds}\n")
            };
            let p = attached(
                d.path(),
                &format!("{i}.nrrd"),
                &format!("type: uchar\ndimension: 4\nsizes: {sizes}\n{kinds}encoding: raw"),
                &data,
            );
            let v = read(&p, &ReadOptions::default()).unwrap();
            assert_eq!((v.frames.count, v.frames.axis), (3, axis), "{kinds}");
            assert!(!v.frames.asked);
        }
    }

    #[test]
    fn four_d_frames_along_the_axis_the_header_marks() {
        let d = tempfile::tempdir().unwrap();
        let data: Vec<u8> = (0..12).collect();
        let frame = |p: &Path, k: usize| {
            let o = ReadOptions {
                frame: Some(k),
                ..ReadOptions::default()
            };
            let v = read(p, &o).unwrap_or_else(|e| panic!("{e}"));
            (values(&v.samples), v.frames.count, v.dims)
        };
        // No hint: the last (slowest) axis, consecutive blocks.
        let p = attached(
            d.path(),
            "t.nrrd",
            "type: uchar\ndimension: 4\nsizes: 2 2 1 3\nencoding: raw",
            &data,
        );
        assert_eq!(samples(read, &p), ramp(4));
        assert_eq!(frame(&p, 2), (vec![8.0, 9.0, 10.0, 11.0], 3, [2, 2, 1]));
        let m = err_with(
            read,
            &p,
            &ReadOptions {
                frame: Some(3),
                ..ReadOptions::default()
            },
        );
        assert!(
            m.contains("has 3 frame(s), numbered 0 to 2, so there is no frame 3"),
            "{m}"
        );
        // `kinds` marks the first axis as the components: every third sample.
        let p = attached(
            d.path(),
            "k.nrrd",
            "type: uchar\ndimension: 4\nsizes: 3 2 2 1\nkinds: 3-vector domain domain domain\nencoding: raw",
            &data,
        );
        assert_eq!(frame(&p, 1), (vec![1.0, 4.0, 7.0, 10.0], 3, [2, 2, 1]));
        // A `none` space direction marks it too, and the geometry is that of the other axes.
        let p = attached(
            d.path(),
            "n.nrrd",
            "type: uchar\ndimension: 4\nsizes: 2 3 2 1\nspace dimension: 3\nspace directions: none (2,0,0) (0,3,0) (0,0,4)\nencoding: raw",
            &data,
        );
        assert_eq!(frame(&p, 1).0, vec![1.0, 3.0, 5.0, 7.0, 9.0, 11.0]);
        let o = ReadOptions {
            frame: Some(1),
            ..ReadOptions::default()
        };
        assert_eq!(read(&p, &o).unwrap().spacing, [2.0, 3.0, 4.0]);
        // A 3D file has one frame.
        let p = attached(
            d.path(),
            "3.nrrd",
            "type: uchar\ndimension: 3\nsizes: 2 3 2\nencoding: raw",
            &data,
        );
        assert_eq!(frame(&p, 0).1, 1);
        assert!(err_with(read, &p, &o).contains("has 1 frame(s)"));
    }

    #[test]
    fn multi_file_list_and_printf() {
        let d = tempfile::tempdir().unwrap();
        let sub = d.path().join("slices");
        std::fs::create_dir(&sub).unwrap();
        // 2×2×3 u16 LE, one slice per file, slice k holds 10k..10k+3.
        let slice =
            |k: u16| -> Vec<u8> { (0..4u16).flat_map(|i| (10 * k + i).to_le_bytes()).collect() };
        let want: Vec<f64> = (0..3u16)
            .flat_map(|k| (0..4u16).map(move |i| (10 * k + i) as f64))
            .collect();
        for k in 0..3u16 {
            write(&sub, &format!("s{:03}.raw", k + 1), &slice(k));
            write(
                &sub,
                &format!("g{}.raw.gz", 5 - 2 * k as i32),
                &gz(&slice(k)),
            );
        }
        let base = "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 2 2 3\nendian: little\n";
        let h = write(
            d.path(),
            "p.nhdr",
            format!("{base}encoding: raw\ndata file: slices/s%03d.raw 1 3 1\n").as_bytes(),
        );
        assert_eq!(samples(read, &h), want);
        // Counting down, gzip, explicit subdim 2.
        let h = write(
            d.path(),
            "q.nhdr",
            format!("{base}encoding: gzip\ndatafile: slices/g%d.raw.gz 5 1 -2 2\n").as_bytes(),
        );
        assert_eq!(samples(read, &h), want);
        // LIST form, names on the following lines; an absolute name too.
        let abs = sub.join("s003.raw");
        let h = write(
            d.path(),
            "l.nhdr",
            format!(
                "{base}encoding: raw\ndata file: LIST\nslices/s001.raw\nslices/s002.raw\n{}\n",
                abs.display()
            )
            .as_bytes(),
        );
        assert_eq!(samples(read, &h), want);
        // LIST with subdim 3: one file holding everything.
        let all: Vec<u8> = (0..3).flat_map(slice).collect();
        write(&sub, "all.raw", &all);
        let h = write(
            d.path(),
            "l3.nhdr",
            format!("{base}encoding: raw\ndata file: LIST 3\nslices/all.raw\n").as_bytes(),
        );
        assert_eq!(samples(read, &h), want);
        // Wrong counts and missing files are errors naming the file.
        let h = write(
            d.path(),
            "bad1.nhdr",
            format!("{base}encoding: raw\ndata file: slices/s%03d.raw 1 2 1\n").as_bytes(),
        );
        assert!(err(read, &h).contains("names 2 files, but the sizes need 3"));
        let h = write(
            d.path(),
            "bad2.nhdr",
            format!("{base}encoding: raw\ndata file: slices/s%03d.raw 1 4 1 3\n").as_bytes(),
        );
        let m = err(read, &h);
        assert!(
            m.contains("names 4 files of 3D data") && m.contains("divides 3"),
            "{m}"
        );
        // Files of the full dimension split the slowest axis into equal slabs (Teem).
        let h = write(
            d.path(),
            "slabs.nhdr",
            format!(
                "{base}encoding: raw\ndata file: LIST 3\nslices/s001.raw\nslices/s002.raw\nslices/s003.raw\n"
            )
            .as_bytes(),
        );
        assert_eq!(samples(read, &h), want);
        let h = write(
            d.path(),
            "bad3.nhdr",
            format!("{base}encoding: raw\ndata file: slices/x%d.raw 1 3 1\n").as_bytes(),
        );
        let m = err(read, &h);
        let folder = std::path::absolute(d.path().join("slices")).unwrap();
        assert!(
            m.contains(&format!(
                "data file 'x1.raw' not found in {}",
                folder.display()
            )),
            "{m}"
        );
        let h = write(
            d.path(),
            "bad4.nhdr",
            format!("{base}encoding: raw\ndata file: LIST\nslices/s001.raw\n").as_bytes(),
        );
        assert!(err(read, &h).contains("lists 1 file names"));
        let h = write(
            d.path(),
            "bad5.nhdr",
            format!("{base}encoding: raw\ndata file: s%s 1 3 1\n").as_bytes(),
        );
        assert!(err(read, &h).contains("unsupported conversion '%s'"));
        let h = write(
            d.path(),
            "bad6.nhdr",
            format!("{base}encoding: raw\ndata file: s%d 1 3 0\n").as_bytes(),
        );
        assert!(err(read, &h).contains("has step 0"));
    }

    #[test]
    fn short_slice_file_is_named() {
        let d = tempfile::tempdir().unwrap();
        for k in 1..=3 {
            write(
                d.path(),
                &format!("q.{k}"),
                &[0u8; 8][..if k == 2 { 6 } else { 8 }],
            );
        }
        let h = write(
            d.path(),
            "q.nhdr",
            b"NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 3\nendian: little\nencoding: raw\ndata file: q.%d 1 3 1\n",
        );
        let m = err(read, &h);
        assert!(
            m.contains("q.2 (data file of")
                && m.contains("one of 3 files, each of 2×2 i16 samples need 8 bytes, got 6"),
            "{m}"
        );
    }

    #[test]
    fn skips() {
        let d = tempfile::tempdir().unwrap();
        let base = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 1 2\n";
        // line skip then byte skip in the raw file
        write(d.path(), "a.raw", b"junk line\nsecond\nXY\x01\x02\x03\x04");
        let h = write(
            d.path(),
            "a.nhdr",
            format!("{base}encoding: raw\nline skip: 2\nbyte skip: 2\ndata file: a.raw\n")
                .as_bytes(),
        );
        assert_eq!(samples(read, &h), vec![1.0, 2.0, 3.0, 4.0]);
        // byte skip -1: the data are the last bytes
        write(
            d.path(),
            "b.raw",
            b"some preamble of any length\x01\x02\x03\x04",
        );
        let h = write(
            d.path(),
            "b.nhdr",
            format!("{base}encoding: raw\nbyte skip: -1\ndata file: b.raw\n").as_bytes(),
        );
        assert_eq!(samples(read, &h), vec![1.0, 2.0, 3.0, 4.0]);
        // gzip: the line skip is in the file, the byte skip in the decompressed stream
        let mut c = b"text line\n".to_vec();
        c.extend(gz(b"SKIP\x01\x02\x03\x04"));
        write(d.path(), "c.raw.gz", &c);
        let h = write(
            d.path(),
            "c.nhdr",
            format!("{base}encoding: gzip\nlineskip: 1\nbyteskip: 4\ndatafile: c.raw.gz\n")
                .as_bytes(),
        );
        assert_eq!(samples(read, &h), vec![1.0, 2.0, 3.0, 4.0]);
        // attached with byte skip
        let p = attached(
            d.path(),
            "d.nrrd",
            &format!("{}encoding: raw\nbyte skip: 3", &base[9..]),
            b"abc\x01\x02\x03\x04",
        );
        assert_eq!(samples(read, &p), vec![1.0, 2.0, 3.0, 4.0]);
        // errors
        let h = write(
            d.path(),
            "e.nhdr",
            format!("{base}encoding: raw\nline skip: 5\ndata file: a.raw\n").as_bytes(),
        );
        assert!(err(read, &h).contains("ends after 3 of the 5 lines"));
        let h = write(
            d.path(),
            "f.nhdr",
            format!("{base}encoding: gzip\nbyte skip: -1\ndata file: c.raw.gz\n").as_bytes(),
        );
        assert!(err(read, &h).contains("byte skip: -1"));
        let h = write(
            d.path(),
            "g.nhdr",
            format!("{base}encoding: raw\nbyte skip: -2\ndata file: a.raw\n").as_bytes(),
        );
        assert!(err(read, &h).contains("must be -1 or more"));
        let h = write(
            d.path(),
            "h.nhdr",
            format!("{base}encoding: raw\nbyte skip: 100\ndata file: a.raw\n").as_bytes(),
        );
        assert!(err(read, &h).contains("data too short"));
    }

    #[test]
    fn geometry_fields() {
        let d = tempfile::tempdir().unwrap();
        let data = [0u8; 8];
        let with = |name: &str, f: &str| {
            attached(
                d.path(),
                name,
                &format!("type: uchar\nsizes: 2 2 2\nencoding: raw\n{f}"),
                &data,
            )
        };
        let o = ReadOptions::default();
        let v = read(&with("s.nrrd", "dimension: 3\nspacings: 0.5 -2 nan"), &o).unwrap();
        assert_eq!(v.spacing, [0.5, 2.0, 1.0]);
        // Rotated directions: spacing is each vector's length (the unit directions go to the
        // volume's frame).
        let v = read(&with(
            "r.nrrd",
            "dimension: 3\nspace: right-anterior-superior\nspace directions: (0,0.6,0.8) ( -3 , 0 , 0 ) (0,0,1.5)\nspace origin: (1.5,-2,nan)",
        ), &o)
        .unwrap();
        assert!((v.spacing[0] - 1.0).abs() < 1e-12);
        assert_eq!(&v.spacing[1..], &[3.0, 1.5]);
        assert_eq!(v.origin, [1.5, -2.0, 0.0]);
        // 4D with a first axis of size 1 ('none' direction), space dimension given as a number.
        let p = attached(
            d.path(),
            "four.nrrd",
            "type: uchar\ndimension: 4\nsizes: 1 2 2 2\nencoding: raw\nspace dimension: 3\nspace directions: none (2,0,0) (0,2,0) (0,0,2)\nspace origin: (10,20,30)",
            &data,
        );
        let v = read(&p, &ReadOptions::default()).unwrap();
        assert_eq!(
            (v.dims, v.spacing, v.origin),
            ([2, 2, 2], [2.0; 3], [10.0, 20.0, 30.0])
        );
        // 4D with a last axis of size 1, spacings.
        let p = attached(
            d.path(),
            "four2.nrrd",
            "type: uchar\ndimension: 4\nsizes: 2 2 2 1\nencoding: raw\nspacings: 3 4 5 nan",
            &data,
        );
        assert_eq!(
            read(&p, &ReadOptions::default()).unwrap().spacing,
            [3.0, 4.0, 5.0]
        );
        // Errors.
        assert!(
            err(read, &with("b1.nrrd", "dimension: 3\nspacings: 1 0 1"))
                .contains("finite and non-zero")
        );
        assert!(err(read, &with("b2.nrrd", "dimension: 3\nspacings: 1 1 1\nspace dimension: 3\nspace directions: (1,0,0) (0,1,0) (0,0,1)")).contains("both given"));
        assert!(
            err(
                read,
                &with(
                    "b3.nrrd",
                    "dimension: 3\nspace: LPS\nspace directions: (1,0) (0,1,0) (0,0,1)"
                )
            )
            .contains("vector 1 has 2 components")
        );
        assert!(
            err(
                read,
                &with(
                    "b4.nrrd",
                    "dimension: 3\nspace: mars\nspace origin: (0,0,0)"
                )
            )
            .contains("unknown space 'mars'")
        );
        assert!(
            err(
                read,
                &with("b5.nrrd", "dimension: 3\nspace directions: (1,0,0) (0,1,0)")
            )
            .contains("has 2 entries but 'dimension' is 3")
        );
        assert!(
            err(
                read,
                &with(
                    "b6.nrrd",
                    "dimension: 3\nspace directions: (1,0,0) (0,0,0) (0,0,1)"
                )
            )
            .contains("length 0")
        );
        assert!(
            err(
                read,
                &with("b7.nrrd", "dimension: 3\nspace origin: (0,0,inf)")
            )
            .contains("finite")
        );
        assert!(
            err(
                read,
                &with(
                    "b8.nrrd",
                    "dimension: 3\nspace directions: (1,0,0 (0,1,0) (0,0,1)"
                )
            )
            .contains("not a number")
        );
        assert!(
            err(
                read,
                &with("b9.nrrd", "dimension: 3\nspace: RAS\nspace dimension: 2")
            )
            .contains("'space' implies 3")
        );
        let p = attached(
            d.path(),
            "four3.nrrd",
            "type: uchar\ndimension: 4\nsizes: 3 2 2 2\nencoding: raw",
            &[0u8; 24],
        );
        // No hint: frames along the last axis.
        let v = read(&p, &ReadOptions::default()).unwrap();
        assert_eq!((v.dims, v.frames.count), ([3, 2, 2], 2));
    }

    #[test]
    fn bad_inputs_are_clear_errors() {
        let d = tempfile::tempdir().unwrap();
        let good = "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw";
        let cases: [(&str, &str, &[u8], &str); 17] = [
            ("trunc.nrrd", good, &[0u8; 7], "need 8 bytes, got 7"),
            ("long.nrrd", good, &[0u8; 9], "data too long"),
            (
                "nosizes.nrrd",
                "type: uchar\ndimension: 3\nencoding: raw",
                &[0u8; 8],
                "'sizes' is missing",
            ),
            (
                "zero.nrrd",
                "type: uchar\ndimension: 3\nsizes: 2 0 2\nencoding: raw",
                &[],
                "entry 2 is 0",
            ),
            (
                "neg.nrrd",
                "type: uchar\ndimension: 3\nsizes: 2 -2 2\nencoding: raw",
                &[],
                "entry 2 ('-2') is not a positive integer",
            ),
            (
                "huge.nrrd",
                "type: uchar\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw",
                &[0u8; 8],
                "more than the 2147483647",
            ),
            (
                "overflow.nrrd",
                "type: uchar\ndimension: 3\nsizes: 18446744073709551615 3 3\nencoding: raw",
                &[0u8; 8],
                "over 2^64",
            ),
            (
                "entries.nrrd",
                "type: uchar\ndimension: 3\nsizes: 2 2\nencoding: raw",
                &[0u8; 4],
                "'sizes' has 2 entries but 'dimension' is 3; fix the header",
            ),
            (
                "twod.nrrd",
                "type: uchar\ndimension: 2\nsizes: 2 2\nencoding: raw",
                &[0u8; 4],
                "a 2D array",
            ),
            (
                "bz.nrrd",
                "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2",
                &[0u8; 8],
                "unsupported: 'encoding: bzip2'",
            ),
            (
                "hex.nrrd",
                "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: hex",
                &[0u8; 8],
                "unsupported: 'encoding: hex'",
            ),
            (
                "block.nrrd",
                "type: block\ndimension: 3\nsizes: 2 2 2\nencoding: raw",
                &[0u8; 8],
                "type: block",
            ),
            (
                "type.nrrd",
                "type: quaternion\ndimension: 3\nsizes: 2 2 2\nencoding: raw",
                &[0u8; 8],
                "unknown type 'quaternion'",
            ),
            (
                "endian.nrrd",
                "type: short\ndimension: 3\nsizes: 2 2 2\nencoding: raw",
                &[0u8; 16],
                "'endian' is missing",
            ),
            (
                "twice.nrrd",
                "type: uchar\ndimension: 3\ndimension: 3\nsizes: 2 2 2\nencoding: raw",
                &[0u8; 8],
                "given twice (first on line 5)",
            ),
            (
                "noenc.nrrd",
                "type: uchar\ndimension: 3\nsizes: 2 2 2",
                &[0u8; 8],
                "'encoding' is missing",
            ),
            (
                "gzbad.nrrd",
                "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip",
                b"not gzip at all",
                "gzip data is corrupt",
            ),
        ];
        for (name, fields, data, want) in cases {
            let p = attached(d.path(), name, fields, data);
            let m = err(read, &p);
            assert!(m.contains(want), "{name}: {m}");
        }
        // A truncated gzip stream.
        let z = gz(&[5u8; 8]);
        let p = attached(
            d.path(),
            "manyfiles.nrrd",
            "type: uchar\ndimension: 3\nsizes: 1 1 2000000000\nencoding: raw\ndata file: f%d 1 2000000000 1",
            &[],
        );
        assert!(err(read, &p).contains("2000000000 data files"));
        let p = attached(
            d.path(),
            "gztrunc.nrrd",
            "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip",
            &z[..z.len() - 6],
        );
        err(read, &p);
        // A gzip stream holding too few bytes.
        let p = attached(
            d.path(),
            "gzshort.nrrd",
            "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip",
            &gz(&[1u8; 5]),
        );
        assert!(err(read, &p).contains("need 8 bytes, got 5"));
        // Bad magic, an empty file, a header without data, a line without colon.
        let p = write(d.path(), "magic.nrrd", b"NRRX0004\ntype: uchar\n");
        assert!(err(read, &p).contains("not a NRRD file"));
        let p = write(d.path(), "v9.nrrd", b"NRRD0009\n");
        assert!(err(read, &p).contains("NRRD format version"));
        let p = write(d.path(), "empty.nhdr", b"");
        assert!(err(read, &p).contains("not a NRRD file"));
        let p = write(
            d.path(),
            "nodata.nhdr",
            format!("NRRD0004\n{good}\n").as_bytes(),
        );
        assert!(err(read, &p).contains("need 8 bytes, got 0"));
        let p = write(d.path(), "colon.nhdr", b"NRRD0004\ntype uchar\n");
        assert!(err(read, &p).contains("line 2: expected 'field: value'"));
        // A missing detached data file names the header, the data file and the folder searched.
        let p = write(
            d.path(),
            "missing.nhdr",
            format!("NRRD0004\n{good}\ndata file: nowhere.raw\n").as_bytes(),
        );
        let m = err(read, &p);
        let folder = std::path::absolute(d.path()).unwrap();
        assert!(
            m.starts_with(&p.display().to_string())
                && m.contains(&format!(
                    "data file 'nowhere.raw' not found in {}",
                    folder.display()
                )),
            "{m}"
        );
        // A data file shorter than the header needs.
        write(d.path(), "short.raw", &[1, 2, 3]);
        let p = write(
            d.path(),
            "short.nhdr",
            format!("NRRD0004\n{good}\ndata file: short.raw\n").as_bytes(),
        );
        let m = err(read, &p);
        assert!(
            m.contains("short.raw (data file of")
                && m.contains("2×2×2 u8 samples need 8 bytes, got 3"),
            "{m}"
        );
        // A directory as data file.
        std::fs::create_dir(d.path().join("adir")).unwrap();
        let p = write(
            d.path(),
            "dir.nhdr",
            format!("NRRD0004\n{good}\ndata file: adir\n").as_bytes(),
        );
        err(read, &p);
        // Non-finite samples are a volume error naming the file.
        let p = attached(
            d.path(),
            "nan.nrrd",
            "type: float\ndimension: 3\nsizes: 1 1 2\nendian: little\nencoding: raw",
            &[0, 0, 0xc0, 0x7f, 0, 0, 0, 0],
        );
        refuses_non_finite(&p);
    }

    #[test]
    fn crlf_headers() {
        let d = tempfile::tempdir().unwrap();
        let p = write(
            d.path(),
            "crlf.nrrd",
            b"NRRD0004\r\ntype: uchar\r\ndimension: 3\r\nsizes: 1 1 2\r\nencoding: raw\r\n\r\n\x05\x06",
        );
        assert_eq!(samples(read, &p), vec![5.0, 6.0]);
    }

    #[cfg(unix)]
    #[test]
    fn a_symlinked_header_reads_the_data_beside_the_link() {
        // As Teem's nrrdLoad (tests/peers.rs checks unu agrees): the data file is relative to
        // the folder of the header's path as given, not to the link's target.
        let d = tempfile::tempdir().unwrap();
        let (real, links) = (d.path().join("real"), d.path().join("links"));
        std::fs::create_dir_all(&real).unwrap();
        std::fs::create_dir_all(&links).unwrap();
        let h = write(
            &real,
            "h.nhdr",
            b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 2\nencoding: raw\ndata file: d.raw\n",
        );
        write(&real, "d.raw", &[1, 2]);
        write(&links, "d.raw", &[7, 8]);
        let link = links.join("h.nhdr");
        std::os::unix::fs::symlink(&h, &link).unwrap();
        assert_eq!(samples(read, &h), vec![1.0, 2.0]);
        assert_eq!(samples(read, &link), vec![7.0, 8.0]);
        // Without data beside the link, the error names that folder (not the target's).
        std::fs::remove_file(links.join("d.raw")).unwrap();
        let m = err(read, &link);
        assert!(
            m.contains(&format!(
                "data file 'd.raw' not found in {}",
                links.display()
            )),
            "{m}"
        );
    }

    const VALID: &str = "NRRD0004\ntype: short\ndimension: 3\nsizes: 2 3 2\nspace: RAS\nspace directions: (1,0,0) (0,2,0) (0,0,3)\nspace origin: (1,2,3)\nendian: big\nencoding: raw\nbyte skip: 0\n\n";

    #[test]
    fn fuzzed_files_never_panic() {
        fuzz_random_bytes(read, "r.nrrd", &[b"", b"NRRD0004\n"], |_| {});
        fuzz_mutated(read, "m.nrrd", 30, |_, extra, _| {
            (VALID.as_bytes().to_vec(), vec![7u8; 24 + extra])
        });
    }
}
