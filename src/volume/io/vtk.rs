//! Legacy VTK reader (`# vtk DataFile Version 1.0` to `5.x`), `DATASET STRUCTURED_POINTS` only.
//!
//! What is read, and how (keywords are matched case-insensitively, as VTK does):
//!
//! * Line 1 is the magic `# vtk DataFile Version x.y` (major version 1 to 5; an XML VTK file
//!   such as `.vti` is refused with a conversion hint), line 2 the title (ignored), then the
//!   keyword `ASCII` or `BINARY`. Empty lines between keyword lines are skipped. Each keyword
//!   line carries its arguments on the same line, as every VTK writer writes them.
//! * `DATASET STRUCTURED_POINTS`; other datasets (`STRUCTURED_GRID`, `RECTILINEAR_GRID`,
//!   `POLYDATA`, `UNSTRUCTURED_GRID`, …) are refused with a hint to resample them to image data.
//! * Geometry: `DIMENSIONS nx ny nz` (or `EXTENT x0 x1 y0 y1 z0 z1`, whose lower corner shifts
//!   the origin by `x0·sx` etc.), `SPACING sx sy sz` (or its old name `ASPECT_RATIO`; default
//!   1; a negative spacing is read as its magnitude along a flipped axis direction, zero is an
//!   error) and `ORIGIN x y z` (default 0). Dataset-level `FIELD` data are skipped.
//! * Data: the first `SCALARS name type [numComp]` array of the `POINT_DATA n` section (`n` must
//!   equal `nx·ny·nz`), optionally followed by a `LOOKUP_TABLE name` line (VTK requires it,
//!   bravais does not; the table is ignored). `numComp` must be 1. Types: `unsigned_char`,
//!   `char`/`signed_char`, `unsigned_short`, `short`, `unsigned_int`, `int`, `vtkIdType` (32-bit
//!   in legacy files), `unsigned_long`/`long` and `unsigned_long_long`/`long_long` (64-bit,
//!   converted to `f64`), `float`, `double`, and the version-5 names `vtktypeint8` …
//!   `vtktypeuint64`, `vtktypefloat32`, `vtktypefloat64`. `bit` and string arrays are refused.
//! * Other arrays before the scalars (`CELL_DATA` sections and, within `POINT_DATA`,
//!   `COLOR_SCALARS`, `VECTORS`, `NORMALS`, `TENSORS`, `TEXTURE_COORDINATES`, `LOOKUP_TABLE`,
//!   `GLOBAL_IDS`, `PEDIGREE_IDS`, `FIELD` arrays and `METADATA` blocks) are skipped. A file with
//!   only cell data is refused: bravais samples values at grid points.
//! * `BINARY` data are big-endian, as VTK writes them, and start right after the newline of the
//!   last header line. `ASCII` data are whitespace-separated numbers.
//! * Anything after the scalars (a trailing newline, further arrays) is allowed, as legacy VTK
//!   files routinely have it; fewer bytes than the scalars need are [`IoError::TooShort`].

use std::fs::File;
use std::io::{self, BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use super::decode::{excerpt, malformed, open_sized, read_bytes, unsupported};
use super::{Elem, IoError, MAX_SAMPLES, RawVolume, ReadOptions, check_size, decode, describe};
use crate::volume::RawSamples;
use crate::volume::frame::IDENTITY;

/// Longest header line bravais reads.
const MAX_LINE: u64 = 64 << 10;

/// Most header bytes (keyword lines, not data) bravais reads.
const MAX_HEADER_BYTES: u64 = 16 << 20;

/// Longest ASCII number.
const MAX_TOKEN: usize = 256;

/// The hint for datasets that are not regular grids.
const RESAMPLE_HINT: &str = "bravais reads regular grids only; resample the data onto image data \
    (e.g. ParaView's 'Resample To Image' or vtkResampleToImage) and save it as legacy VTK \
    STRUCTURED_POINTS, NRRD or MetaImage";

/// Reads a legacy VTK `STRUCTURED_POINTS` file.
pub fn read(path: &Path, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    let file = path.display().to_string();
    let (f, len) = open_sized(path, &file)?;
    let mut lx = Lexer {
        r: BufReader::with_capacity(1 << 16, f),
        file,
        len,
        pos: 0,
        line_no: 0,
        header_bytes: 0,
        after_binary: false,
        place: String::new(),
    };
    let binary = lx.preamble()?;
    Reader {
        lx,
        path,
        opts,
        binary,
        dims: None,
        spacing: None,
        origin: None,
        extent_min: None,
    }
    .finish()
}

/// Reads header lines and data tokens, keeping track of the byte position.
struct Lexer {
    r: BufReader<File>,
    file: String,
    /// File length.
    len: u64,
    /// Bytes consumed so far.
    pos: u64,
    /// Number of the last line read (exact until binary data were skipped).
    line_no: usize,
    header_bytes: u64,
    /// Binary data were skipped, so line numbers are unknown: places name byte offsets.
    after_binary: bool,
    /// Where the last keyword line was, for messages.
    place: String,
}

impl Lexer {
    fn read_err(&self, source: io::Error) -> IoError {
        IoError::Read {
            file: self.file.clone(),
            source,
        }
    }

    fn avail(&self) -> u64 {
        self.len.saturating_sub(self.pos)
    }

    /// The next line (without its line ending), `None` at the end of the file.
    fn line(&mut self) -> Result<Option<String>, IoError> {
        let start = self.pos;
        let mut raw = Vec::new();
        let res = (&mut self.r).take(MAX_LINE + 1).read_until(b'\n', &mut raw);
        let n = res.map_err(|e| self.read_err(e))?;
        if n == 0 {
            return Ok(None);
        }
        self.pos += n as u64;
        self.line_no += 1;
        self.place = if self.after_binary {
            format!("the line at byte {start}")
        } else {
            format!("line {}", self.line_no)
        };
        if raw.last() != Some(&b'\n') && n as u64 > MAX_LINE {
            return Err(malformed(
                &self.file,
                self.place.clone(),
                format!("is longer than {MAX_LINE} bytes; this is not a legacy VTK header"),
            ));
        }
        self.header_bytes += n as u64;
        if self.header_bytes > MAX_HEADER_BYTES {
            return Err(malformed(
                &self.file,
                "header",
                format!("the header lines exceed {MAX_HEADER_BYTES} bytes"),
            ));
        }
        let mut s = &raw[..];
        if s.last() == Some(&b'\n') {
            s = &s[..s.len() - 1];
        }
        if s.last() == Some(&b'\r') {
            s = &s[..s.len() - 1];
        }
        Ok(Some(String::from_utf8_lossy(s).into_owned()))
    }

    /// The next non-empty line split into tokens, `None` at the end of the file.
    fn keyword_line(&mut self) -> Result<Option<Vec<String>>, IoError> {
        loop {
            let Some(l) = self.line()? else {
                return Ok(None);
            };
            let toks: Vec<String> = l.split_whitespace().map(str::to_string).collect();
            if !toks.is_empty() {
                return Ok(Some(toks));
            }
        }
    }

    /// Whether the next line starts with `word` (ASCII case-insensitive); consumes nothing.
    fn next_line_starts_with(&mut self, word: &str) -> Result<bool, IoError> {
        let mut b = Vec::with_capacity(word.len());
        let res = (&mut self.r).take(word.len() as u64).read_to_end(&mut b);
        res.map_err(|e| self.read_err(e))?;
        self.r
            .seek(SeekFrom::Start(self.pos))
            .map_err(|e| self.read_err(e))?;
        Ok(b.eq_ignore_ascii_case(word.as_bytes()))
    }

    /// The next whitespace-separated token of ASCII data into `tok`; `false` at the end.
    fn token(&mut self, tok: &mut Vec<u8>) -> Result<bool, IoError> {
        tok.clear();
        loop {
            let buf = match self.r.fill_buf() {
                Ok(b) => b,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(source) => {
                    return Err(IoError::Read {
                        file: self.file.clone(),
                        source,
                    });
                }
            };
            if buf.is_empty() {
                return Ok(!tok.is_empty());
            }
            let mut i = 0;
            let mut ended = false;
            while i < buf.len() {
                let b = buf[i];
                if b.is_ascii_whitespace() {
                    if !tok.is_empty() {
                        ended = true;
                        break;
                    }
                    if b == b'\n' {
                        self.line_no += 1;
                    }
                } else {
                    if tok.len() >= MAX_TOKEN {
                        return Err(malformed(
                            &self.file,
                            format!("ASCII data at byte {}", self.pos + i as u64),
                            format!("a value is longer than {MAX_TOKEN} characters"),
                        ));
                    }
                    tok.push(b);
                }
                i += 1;
            }
            self.r.consume(i);
            self.pos += i as u64;
            if ended {
                return Ok(true);
            }
        }
    }

    /// Skips `n` bytes of binary data of `what`.
    fn skip_bytes(&mut self, n: u64, what: &str) -> Result<(), IoError> {
        if self.avail() < n {
            return Err(IoError::TooShort {
                file: self.file.clone(),
                what: what.to_string(),
                expected: n,
                got: self.avail(),
            });
        }
        let off = i64::try_from(n).map_err(|_| malformed(&self.file, "data", "too large"))?;
        self.r.seek_relative(off).map_err(|e| self.read_err(e))?;
        self.pos += n;
        self.after_binary = true;
        Ok(())
    }

    /// Skips `n` ASCII values of `what`.
    fn skip_tokens(&mut self, n: u64, what: &str) -> Result<(), IoError> {
        let mut tok = Vec::new();
        for i in 0..n {
            if !self.token(&mut tok)? {
                return Err(malformed(
                    &self.file,
                    "ASCII data",
                    format!("the file ends after {i} of the {n} values of {what}"),
                ));
            }
        }
        Ok(())
    }

    /// Reads `count` ASCII values of type `elem` for `what`.
    fn ascii(&mut self, count: u64, elem: Elem, what: &str) -> Result<RawSamples, IoError> {
        let cap = usize::try_from(count.min(self.avail() / 2 + 1).min(MAX_SAMPLES)).unwrap_or(0);
        let mut tok = Vec::new();
        let file = self.file.clone();
        let short = |i: u64| {
            malformed(
                &file,
                "ASCII data",
                format!("the file ends after {i} of the {count} values of {what}"),
            )
        };
        let bad = |i: u64, tok: &[u8], kind: &str| {
            malformed(
                &file,
                "ASCII data",
                format!(
                    "value {} of {what} ({}) is not {kind}",
                    i + 1,
                    excerpt(&String::from_utf8_lossy(tok))
                ),
            )
        };
        macro_rules! parse_as {
            ($t:ty, $kind:expr) => {{
                let mut v: Vec<$t> = Vec::with_capacity(cap);
                for i in 0..count {
                    if !self.token(&mut tok)? {
                        return Err(short(i));
                    }
                    let x = std::str::from_utf8(&tok)
                        .ok()
                        .and_then(|s| s.parse::<$t>().ok())
                        .ok_or_else(|| bad(i, &tok, $kind))?;
                    v.push(x);
                }
                v
            }};
        }
        Ok(match elem {
            Elem::U8 => RawSamples::U8(parse_as!(u8, "an integer from 0 to 255")),
            Elem::I8 => RawSamples::I8(parse_as!(i8, "an integer from -128 to 127")),
            Elem::U16 => RawSamples::U16(parse_as!(u16, "an integer from 0 to 65535")),
            Elem::I16 => RawSamples::I16(parse_as!(i16, "an integer from -32768 to 32767")),
            Elem::U32 => RawSamples::U32(parse_as!(u32, "a 32-bit unsigned integer")),
            Elem::I32 => RawSamples::I32(parse_as!(i32, "a 32-bit integer")),
            Elem::U64 => RawSamples::F64(
                parse_as!(u64, "a 64-bit unsigned integer")
                    .into_iter()
                    .map(|v| v as f64)
                    .collect(),
            ),
            Elem::I64 => RawSamples::F64(
                parse_as!(i64, "a 64-bit integer")
                    .into_iter()
                    .map(|v| v as f64)
                    .collect(),
            ),
            Elem::F32 => RawSamples::F32(parse_as!(f32, "a number")),
            Elem::F64 => RawSamples::F64(parse_as!(f64, "a number")),
        })
    }

    /// Reads the magic, the title and the file type; returns whether the data are binary.
    fn preamble(&mut self) -> Result<bool, IoError> {
        let magic = self.line()?.unwrap_or_default();
        let m = magic.trim();
        let lower = m.to_ascii_lowercase();
        if lower.starts_with("<?xml") || lower.starts_with("<vtkfile") {
            return Err(unsupported(
                &self.file,
                "an XML VTK file (e.g. ImageData .vti), not a legacy .vtk file",
                "save it as legacy VTK STRUCTURED_POINTS (vtkStructuredPointsWriter, or ParaView \
                 'Save Data' as legacy VTK), NRRD or MetaImage",
            ));
        }
        let Some(rest) = lower.strip_prefix("# vtk datafile version") else {
            return Err(malformed(
                &self.file,
                "line 1",
                format!(
                    "not a legacy VTK file: it must start with '# vtk DataFile Version x.y', found {}",
                    excerpt(m)
                ),
            ));
        };
        let version = rest.trim();
        let major = version
            .split('.')
            .next()
            .and_then(|v| v.trim().parse::<u32>().ok());
        match major {
            Some(1..=5) => {}
            Some(_) => {
                return Err(unsupported(
                    &self.file,
                    format!("legacy VTK file version {version:?} (bravais reads 1.0 to 5.x)"),
                    "save the file with VTK 9 or earlier, or as NRRD or MetaImage",
                ));
            }
            None => {
                return Err(malformed(
                    &self.file,
                    "line 1",
                    format!("the version {} is not a number like 3.0", excerpt(version)),
                ));
            }
        }
        if self.line()?.is_none() {
            return Err(malformed(
                &self.file,
                "line 2",
                "the file ends after the first line; a title line and ASCII or BINARY must follow",
            ));
        }
        let Some(toks) = self.keyword_line()? else {
            return Err(malformed(
                &self.file,
                "header",
                "the file ends before the ASCII or BINARY line",
            ));
        };
        match toks[0].to_ascii_lowercase().as_str() {
            "binary" if toks.len() == 1 => Ok(true),
            "ascii" if toks.len() == 1 => Ok(false),
            _ => Err(malformed(
                &self.file,
                self.place.clone(),
                format!(
                    "expected ASCII or BINARY, found {}",
                    excerpt(&toks.join(" "))
                ),
            )),
        }
    }
}

/// The element type of a VTK data type name (`None`: unknown); `Err` names types bravais
/// cannot read at all.
fn vtk_type(name: &str) -> Result<Option<Elem>, &'static str> {
    Ok(Some(match name.to_ascii_lowercase().as_str() {
        "unsigned_char" | "vtktypeuint8" => Elem::U8,
        "char" | "signed_char" | "vtktypeint8" => Elem::I8,
        "unsigned_short" | "vtktypeuint16" => Elem::U16,
        "short" | "vtktypeint16" => Elem::I16,
        "unsigned_int" | "vtktypeuint32" => Elem::U32,
        "int" | "vtktypeint32" | "vtkidtype" => Elem::I32,
        "unsigned_long" | "unsigned_long_long" | "vtktypeuint64" => Elem::U64,
        "long" | "long_long" | "vtktypeint64" => Elem::I64,
        "float" | "vtktypefloat32" => Elem::F32,
        "double" | "vtktypefloat64" => Elem::F64,
        "bit" => return Err("bit"),
        "string" | "utf8_string" | "variant" => return Err("string"),
        _ => return Ok(None),
    }))
}

const TYPES: &str = "unsigned_char, char, unsigned_short, short, unsigned_int, int, \
    unsigned_long, long, float or double";

/// The section the attribute arrays belong to.
#[derive(Clone, Copy, PartialEq)]
enum Section {
    Points(u64),
    Cells(u64),
}

struct Reader<'a> {
    lx: Lexer,
    path: &'a Path,
    opts: &'a ReadOptions,
    binary: bool,
    dims: Option<[u64; 3]>,
    spacing: Option<[f64; 3]>,
    origin: Option<[f64; 3]>,
    extent_min: Option<[i64; 3]>,
}

impl Reader<'_> {
    fn file(&self) -> &str {
        &self.lx.file
    }

    fn bad(&self, reason: impl Into<String>) -> IoError {
        malformed(self.file(), self.lx.place.clone(), reason)
    }

    /// The arguments of a keyword line, which must have `n` of them.
    fn args<'t>(&self, toks: &'t [String], n: usize) -> Result<&'t [String], IoError> {
        if toks.len() != n + 1 {
            return Err(self.bad(format!(
                "'{}' needs {n} values, found {}",
                toks[0],
                toks.len() - 1
            )));
        }
        Ok(&toks[1..])
    }

    fn three_floats(&self, toks: &[String]) -> Result<[f64; 3], IoError> {
        let a = self.args(toks, 3)?;
        let mut out = [0.0; 3];
        for (k, t) in a.iter().enumerate() {
            out[k] = t
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    self.bad(format!(
                        "'{}' value {} ({}) is not a finite number",
                        toks[0],
                        k + 1,
                        excerpt(t)
                    ))
                })?;
        }
        Ok(out)
    }

    /// A count argument (`POINT_DATA n`, `numComp`, …).
    fn count(&self, kw: &str, t: &str) -> Result<u64, IoError> {
        t.parse::<u64>().map_err(|_| {
            self.bad(format!(
                "'{kw}' has {}, not a non-negative integer",
                excerpt(t)
            ))
        })
    }

    fn once<T>(&self, slot: &Option<T>, kw: &str) -> Result<(), IoError> {
        if slot.is_some() {
            return Err(self.bad(format!("'{kw}' is given twice")));
        }
        Ok(())
    }

    fn finish(mut self) -> Result<RawVolume, IoError> {
        // DATASET
        let Some(toks) = self.lx.keyword_line()? else {
            return Err(malformed(
                self.file(),
                "header",
                "the file ends before the DATASET line",
            ));
        };
        if !toks[0].eq_ignore_ascii_case("dataset") {
            return Err(self.bad(format!(
                "expected 'DATASET STRUCTURED_POINTS', found {}",
                excerpt(&toks.join(" "))
            )));
        }
        let kind = toks
            .get(1)
            .map(|k| k.to_ascii_uppercase())
            .unwrap_or_default();
        match kind.as_str() {
            "STRUCTURED_POINTS" if toks.len() == 2 => {}
            "" => return Err(self.bad("'DATASET' names no dataset type")),
            "STRUCTURED_GRID" | "RECTILINEAR_GRID" | "POLYDATA" | "UNSTRUCTURED_GRID" | "FIELD" => {
                return Err(unsupported(
                    self.file(),
                    format!("DATASET {kind}"),
                    RESAMPLE_HINT,
                ));
            }
            _ => {
                return Err(self.bad(format!(
                    "names an unknown dataset type {} (expected STRUCTURED_POINTS)",
                    excerpt(&toks[1..].join(" "))
                )));
            }
        }

        // Geometry, up to the first attribute section.
        let mut section = loop {
            let Some(toks) = self.lx.keyword_line()? else {
                return Err(malformed(
                    self.file(),
                    "header",
                    "the file ends before POINT_DATA; it holds no samples",
                ));
            };
            let kw = toks[0].to_ascii_lowercase();
            match kw.as_str() {
                "dimensions" => {
                    self.once(&self.dims, "DIMENSIONS")?;
                    if self.extent_min.is_some() {
                        return Err(self.bad("'DIMENSIONS' and 'EXTENT' are both given"));
                    }
                    let a = self.args(&toks, 3)?;
                    let mut d = [0u64; 3];
                    for (k, t) in a.iter().enumerate() {
                        d[k] = t.parse::<u64>().ok().filter(|&v| v > 0).ok_or_else(|| {
                            self.bad(format!(
                                "'DIMENSIONS' value {} ({}) is not a positive integer",
                                k + 1,
                                excerpt(t)
                            ))
                        })?;
                    }
                    self.dims = Some(d);
                }
                "extent" => {
                    self.once(&self.extent_min, "EXTENT")?;
                    if self.dims.is_some() {
                        return Err(self.bad("'DIMENSIONS' and 'EXTENT' are both given"));
                    }
                    let a = self.args(&toks, 6)?;
                    let mut e = [0i64; 6];
                    for (k, t) in a.iter().enumerate() {
                        e[k] = t.parse::<i64>().map_err(|_| {
                            self.bad(format!(
                                "'EXTENT' value {} ({}) is not an integer",
                                k + 1,
                                excerpt(t)
                            ))
                        })?;
                    }
                    let mut d = [0u64; 3];
                    for a in 0..3 {
                        let (lo, hi) = (e[2 * a], e[2 * a + 1]);
                        let n = (hi as i128) - (lo as i128) + 1;
                        if n < 1 {
                            return Err(self.bad(format!(
                                "'EXTENT' axis {} runs from {lo} to {hi}; the end must not be below the start",
                                a + 1
                            )));
                        }
                        d[a] = u64::try_from(n).unwrap_or(u64::MAX);
                    }
                    self.dims = Some(d);
                    self.extent_min = Some([e[0], e[2], e[4]]);
                }
                "spacing" | "aspect_ratio" => {
                    self.once(&self.spacing, "SPACING")?;
                    let s = self.three_floats(&toks)?;
                    if let Some(k) = s.iter().position(|&v| v == 0.0) {
                        return Err(self.bad(format!(
                            "'{}' value {} is 0; a spacing must be non-zero",
                            toks[0],
                            k + 1
                        )));
                    }
                    self.spacing = Some(s);
                }
                "origin" => {
                    self.once(&self.origin, "ORIGIN")?;
                    self.origin = Some(self.three_floats(&toks)?);
                }
                "field" => self.skip_field(&toks, "dataset FIELD data")?,
                "point_data" => {
                    let n = self.count("POINT_DATA", self.args(&toks, 1)?[0].as_str())?;
                    break Section::Points(n);
                }
                "cell_data" => {
                    let n = self.count("CELL_DATA", self.args(&toks, 1)?[0].as_str())?;
                    break Section::Cells(n);
                }
                _ => {
                    return Err(self.bad(format!(
                        "unknown keyword {} (expected DIMENSIONS, SPACING, ORIGIN or POINT_DATA)",
                        excerpt(&toks[0])
                    )));
                }
            }
        };

        let Some(dims) = self.dims else {
            return Err(malformed(
                self.file(),
                "header",
                "'DIMENSIONS' is missing before the data",
            ));
        };
        let npts = dims
            .iter()
            .try_fold(1u64, |a, &d| a.checked_mul(d))
            .unwrap_or(u64::MAX);
        let mut saw_points = false;
        loop {
            if let Section::Points(n) = section {
                if !saw_points && n != npts {
                    return Err(self.bad(format!(
                        "'POINT_DATA {n}' does not match DIMENSIONS {}×{}×{} ({npts} points)",
                        dims[0], dims[1], dims[2]
                    )));
                }
                saw_points = true;
            }
            let Some(toks) = self.lx.keyword_line()? else {
                return Err(if saw_points {
                    unsupported(
                        self.file(),
                        "POINT_DATA without a SCALARS array",
                        "bravais reads the first SCALARS array of the point data; add one (e.g. \
                         with ParaView's Calculator) or convert vectors to a magnitude",
                    )
                } else {
                    unsupported(
                        self.file(),
                        "only CELL_DATA (values per cell, not per grid point)",
                        "bravais samples values at grid points; convert them with VTK's \
                         vtkCellDataToPointData (ParaView 'Cell Data to Point Data')",
                    )
                });
            };
            let kw = toks[0].to_ascii_lowercase();
            let n = match section {
                Section::Points(n) | Section::Cells(n) => n,
            };
            match kw.as_str() {
                "point_data" => {
                    let m = self.count("POINT_DATA", self.args(&toks, 1)?[0].as_str())?;
                    if saw_points {
                        return Err(self.bad("'POINT_DATA' is given twice"));
                    }
                    section = Section::Points(m);
                }
                "cell_data" => {
                    let m = self.count("CELL_DATA", self.args(&toks, 1)?[0].as_str())?;
                    section = Section::Cells(m);
                }
                "scalars" => {
                    if !(3..=4).contains(&toks.len()) {
                        return Err(self.bad("expected 'SCALARS name type [numComp]'"));
                    }
                    let comps = match toks.get(3) {
                        Some(t) => self.count("SCALARS", t)?,
                        None => 1,
                    };
                    if comps == 0 {
                        return Err(self.bad("'SCALARS' has 0 components"));
                    }
                    self.lookup_table_line()?;
                    if matches!(section, Section::Points(_)) {
                        return self.read_scalars(&toks, comps, dims);
                    }
                    let elem = self.skip_type(&toks[2])?;
                    self.skip_values(n, comps, elem, &format!("cell SCALARS '{}'", toks[1]))?;
                }
                "color_scalars" => {
                    let a = self.args(&toks, 2)?;
                    let comps = self.count("COLOR_SCALARS", &a[1])?;
                    let what = format!("COLOR_SCALARS '{}'", a[0]);
                    // Binary colour scalars are bytes, ASCII ones floats in [0, 1].
                    self.skip_values(n, comps, Some(Elem::U8), &what)?;
                }
                "lookup_table" => {
                    let a = self.args(&toks, 2)?;
                    let size = self.count("LOOKUP_TABLE", &a[1])?;
                    let what = format!("LOOKUP_TABLE '{}'", a[0]);
                    self.skip_values(size, 4, Some(Elem::U8), &what)?;
                }
                "vectors" | "normals" | "tensors" | "tensors6" => {
                    let a = self.args(&toks, 2)?;
                    let comps = match kw.as_str() {
                        "tensors" => 9,
                        "tensors6" => 6,
                        _ => 3,
                    };
                    let elem = self.skip_type(&a[1])?;
                    self.skip_values(n, comps, elem, &format!("{} '{}'", toks[0], a[0]))?;
                }
                "texture_coordinates" => {
                    let a = self.args(&toks, 3)?;
                    let comps = self.count("TEXTURE_COORDINATES", &a[1])?;
                    let elem = self.skip_type(&a[2])?;
                    self.skip_values(n, comps, elem, &format!("TEXTURE_COORDINATES '{}'", a[0]))?;
                }
                "global_ids" | "pedigree_ids" => {
                    let a = self.args(&toks, 2)?;
                    let elem = self.skip_type(&a[1])?;
                    self.skip_values(n, 1, elem, &format!("{} '{}'", toks[0], a[0]))?;
                }
                "field" => self.skip_field(&toks, "FIELD data")?,
                "metadata" => self.skip_metadata()?,
                _ => {
                    return Err(self.bad(format!(
                        "unknown keyword {} in the {} data (expected SCALARS, VECTORS, FIELD, …)",
                        excerpt(&toks[0]),
                        if matches!(section, Section::Points(_)) {
                            "point"
                        } else {
                            "cell"
                        }
                    )));
                }
            }
        }
    }

    /// After a `SCALARS` line: consumes an optional `LOOKUP_TABLE name` line.
    fn lookup_table_line(&mut self) -> Result<(), IoError> {
        if self.binary {
            if !self.lx.next_line_starts_with("lookup_table")? {
                return Ok(());
            }
            let toks = self.lx.keyword_line()?.unwrap_or_default();
            if toks.len() != 2 || !toks[0].eq_ignore_ascii_case("lookup_table") {
                return Err(self.bad("expected 'LOOKUP_TABLE name' after SCALARS"));
            }
            return Ok(());
        }
        // ASCII: look at the next token and rewind when it is a value.
        let (pos, line_no) = (self.lx.pos, self.lx.line_no);
        let mut tok = Vec::new();
        if self.lx.token(&mut tok)? && tok.eq_ignore_ascii_case(b"lookup_table") {
            if !self.lx.token(&mut tok)? {
                return Err(self.bad("'LOOKUP_TABLE' names no table"));
            }
            return Ok(());
        }
        self.lx
            .r
            .seek(SeekFrom::Start(pos))
            .map_err(|e| self.lx.read_err(e))?;
        self.lx.pos = pos;
        self.lx.line_no = line_no;
        Ok(())
    }

    /// The element type of an array to skip (`None`: a bit array).
    fn skip_type(&self, name: &str) -> Result<Option<Elem>, IoError> {
        match vtk_type(name) {
            Ok(Some(e)) => Ok(Some(e)),
            Err("bit") => Ok(None),
            Err(_) => Err(unsupported(
                self.file(),
                format!("a {} array before the scalars", name.to_ascii_lowercase()),
                "bravais cannot skip string arrays; remove the array or put the SCALARS first",
            )),
            Ok(None) => Err(self.bad(format!(
                "names an unknown data type {} (expected {TYPES})",
                excerpt(name)
            ))),
        }
    }

    /// Skips `tuples × comps` values of type `elem` (`None`: bits).
    fn skip_values(
        &mut self,
        tuples: u64,
        comps: u64,
        elem: Option<Elem>,
        what: &str,
    ) -> Result<(), IoError> {
        let values = tuples
            .checked_mul(comps)
            .ok_or_else(|| self.bad(format!("{what} declares more than 2^64 values")))?;
        if !self.binary {
            return self.lx.skip_tokens(values, what);
        }
        let bytes = match elem {
            Some(e) => values.checked_mul(e.size() as u64),
            None => Some(values.div_ceil(8)),
        }
        .ok_or_else(|| self.bad(format!("{what} declares more than 2^64 bytes")))?;
        self.lx.skip_bytes(bytes, what)
    }

    /// Skips `FIELD name numArrays` and its arrays.
    fn skip_field(&mut self, toks: &[String], what: &str) -> Result<(), IoError> {
        let a = self.args(toks, 2)?;
        let arrays = self.count("FIELD", &a[1])?;
        for _ in 0..arrays {
            let Some(t) = self.lx.keyword_line()? else {
                return Err(malformed(
                    self.file(),
                    "header",
                    format!("the file ends inside the {what}"),
                ));
            };
            if t[0].eq_ignore_ascii_case("metadata") {
                self.skip_metadata()?;
                continue;
            }
            if t[0].eq_ignore_ascii_case("null_array") {
                continue;
            }
            if t.len() != 4 {
                return Err(self.bad(format!(
                    "expected 'arrayName numComponents numTuples type' in the {what}, found {}",
                    excerpt(&t.join(" "))
                )));
            }
            let comps = self.count("FIELD array", &t[1])?;
            let tuples = self.count("FIELD array", &t[2])?;
            let elem = self.skip_type(&t[3])?;
            self.skip_values(tuples, comps, elem, &format!("FIELD array '{}'", t[0]))?;
        }
        Ok(())
    }

    /// Skips a `METADATA` block: lines up to the next empty line.
    fn skip_metadata(&mut self) -> Result<(), IoError> {
        while let Some(l) = self.lx.line()? {
            if l.trim().is_empty() {
                break;
            }
        }
        Ok(())
    }

    /// Reads the scalars (the `SCALARS` line and an optional table line are consumed).
    fn read_scalars(
        mut self,
        toks: &[String],
        comps: u64,
        dims: [u64; 3],
    ) -> Result<RawVolume, IoError> {
        let name = &toks[1];
        let elem = match vtk_type(&toks[2]) {
            Ok(Some(e)) => e,
            Ok(None) => {
                return Err(self.bad(format!(
                    "SCALARS '{name}' has an unknown data type {} (expected {TYPES})",
                    excerpt(&toks[2])
                )));
            }
            Err(kind) => {
                return Err(unsupported(
                    self.file(),
                    format!("SCALARS '{name}' of type {}", toks[2].to_ascii_lowercase()),
                    if kind == "bit" {
                        "bravais needs numeric samples; convert the bits to unsigned_char"
                    } else {
                        "bravais needs numeric samples"
                    },
                ));
            }
        };
        if comps != 1 {
            return Err(unsupported(
                self.file(),
                format!("SCALARS '{name}' with {comps} components per point"),
                "bravais reads one value per point; extract one component (vtkImageExtractComponents, \
                 ParaView 'Extract Component') or compute a magnitude",
            ));
        }
        let count = check_size(
            self.path,
            &dims,
            elem,
            self.opts,
            "crop or downsample the volume (e.g. vtkExtractVOI or vtkImageResample)",
        )?;
        let what = describe(&dims, elem);
        let samples = if self.binary {
            let need = count * elem.size() as u64; // count ≤ 2^31: no overflow
            let avail = self.lx.avail();
            if avail < need {
                return Err(IoError::TooShort {
                    file: self.file().to_string(),
                    what,
                    expected: need,
                    got: avail,
                });
            }
            decode(
                &read_bytes(&mut self.lx.r, need, &self.lx.file)?,
                elem,
                true,
            )
        } else {
            self.lx
                .ascii(count, elem, &format!("SCALARS '{name}' ({what})"))?
        };

        // Geometry: negative spacings flip their axis.
        let mut spacing = self.spacing.unwrap_or([1.0; 3]);
        let mut direction = IDENTITY;
        let mut origin = self.origin.unwrap_or([0.0; 3]);
        if let Some(lo) = self.extent_min {
            for a in 0..3 {
                origin[a] += lo[a] as f64 * spacing[a];
            }
            if origin.iter().any(|o| !o.is_finite()) {
                return Err(malformed(
                    self.file(),
                    "'EXTENT'",
                    "the extent moves the origin out of the finite range",
                ));
            }
        }
        for a in 0..3 {
            if spacing[a] < 0.0 {
                spacing[a] = -spacing[a];
                direction[a][a] = -1.0;
            }
        }
        Ok(RawVolume::placed(
            dims,
            (spacing, origin, direction),
            samples,
        ))
    }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;

    use super::*;
    use crate::volume::io::test_support::{
        err, err_with, fuzz_mutated, fuzz_random_bytes, limited, ramp, refuses_long_line,
        refuses_non_finite, values, write,
    };

    /// A binary file with header lines `mid` between the dataset line and the data.
    fn binary(dir: &Path, name: &str, mid: &str, data: &[u8]) -> PathBuf {
        let mut b = format!(
            "# vtk DataFile Version 3.0\ntest volume\nBINARY\nDATASET STRUCTURED_POINTS\n{mid}"
        )
        .into_bytes();
        b.extend_from_slice(data);
        write(dir, name, &b)
    }

    /// Values and their big-endian bytes for each VTK type name.
    fn typed(ty: &str) -> (Vec<f64>, Vec<u8>, Vec<String>) {
        macro_rules! enc {
            ($t:ty, $vals:expr) => {{
                let v: Vec<$t> = $vals;
                let b = v.iter().flat_map(|x| x.to_be_bytes()).collect();
                let s = v.iter().map(|x| x.to_string()).collect();
                (v.iter().map(|&x| x as f64).collect(), b, s)
            }};
        }
        match ty {
            "unsigned_char" | "vtktypeuint8" => enc!(u8, vec![0, 1, 128, 255, 7, 9, 3, 2]),
            "char" | "signed_char" | "vtktypeint8" => {
                enc!(i8, vec![-128, -1, 0, 127, 5, 6, 7, 8])
            }
            "unsigned_short" | "vtktypeuint16" => {
                enc!(u16, vec![0, 1, 256, 65535, 1000, 2, 3, 4])
            }
            "short" | "vtktypeint16" => enc!(i16, vec![-32768, -1, 0, 32767, 300, 2, 3, 4]),
            "unsigned_int" | "vtktypeuint32" => {
                enc!(u32, vec![0, 1, 1 << 20, u32::MAX, 5, 6, 7, 8])
            }
            "int" | "vtktypeint32" | "vtkidtype" => {
                enc!(i32, vec![i32::MIN, -1, 0, i32::MAX, 5, 6, 7, 8])
            }
            "unsigned_long" | "unsigned_long_long" | "vtktypeuint64" => {
                enc!(u64, vec![0, 1, 1 << 40, 1 << 52, 5, 6, 7, 8])
            }
            "long" | "long_long" | "vtktypeint64" => {
                enc!(i64, vec![-(1 << 50), -1, 0, 1 << 50, 5, 6, 7, 8])
            }
            "float" | "vtktypefloat32" => {
                enc!(f32, vec![-1.5, 0.0, 0.25, 3.0e8, 5.0, 6.0, 7.0, 8.0])
            }
            "double" | "vtktypefloat64" => {
                enc!(f64, vec![-1.5e-3, 0.0, 0.1, 1.0e30, 5.0, 6.0, 7.0, 8.0])
            }
            _ => unreachable!("{ty}"),
        }
    }

    const ALL_TYPES: [&str; 24] = [
        "unsigned_char",
        "char",
        "signed_char",
        "unsigned_short",
        "short",
        "unsigned_int",
        "int",
        "vtkIdType",
        "unsigned_long",
        "long",
        "unsigned_long_long",
        "long_long",
        "float",
        "double",
        "vtktypeuint8",
        "vtktypeint8",
        "vtktypeuint16",
        "vtktypeint16",
        "vtktypeuint32",
        "vtktypeint32",
        "vtktypeuint64",
        "vtktypeint64",
        "vtktypefloat32",
        "vtktypefloat64",
    ];

    #[test]
    fn every_type_binary_and_ascii() {
        let d = tempfile::tempdir().unwrap();
        for ty in ALL_TYPES {
            let (want, bytes, text) = typed(&ty.to_ascii_lowercase());
            let head = format!(
                "DIMENSIONS 2 2 2\nSPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 8\nSCALARS v {ty} 1\nLOOKUP_TABLE default\n"
            );
            let p = binary(d.path(), &format!("{ty}.vtk"), &head, &bytes);
            let v = read(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{ty}: {e}"));
            assert_eq!(v.dims, [2, 2, 2], "{ty}");
            assert_eq!(values(&v.samples), want, "{ty} binary");
            // ASCII, values spread over lines, without lookup table
            let body = format!(
                "# vtk DataFile Version 2.0\nascii\nASCII\n\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS v {ty}\n{}\n{}\n",
                text[..3].join(" "),
                text[3..].join("\t ")
            );
            let p = write(d.path(), &format!("{ty}_a.vtk"), body.as_bytes());
            let v = read(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{ty}: {e}"));
            let got = values(&v.samples);
            for (g, w) in got.iter().zip(&want) {
                // f32 text round trip
                assert!(
                    (g - w).abs() <= w.abs() * 1e-6,
                    "{ty} ascii: {got:?} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn geometry_and_sections() {
        let d = tempfile::tempdir().unwrap();
        let data: Vec<u8> = (0..24).collect();
        // Old names, lower case, origin before spacing, negative spacing, CRLF lines.
        let p = binary(
            d.path(),
            "g.vtk",
            "dimensions 2 3 4\r\norigin 1 -2 3.5\r\naspect_ratio 0.5 -2 3\r\npoint_data 24\r\nscalars s unsigned_char\r\nlookup_table default\r\n",
            &data,
        );
        let v = read(&p, &ReadOptions::default()).unwrap();
        assert_eq!(v.dims, [2, 3, 4]);
        assert_eq!(v.spacing, [0.5, 2.0, 3.0]);
        assert_eq!(v.origin, [1.0, -2.0, 3.5]);
        assert_eq!(
            v.direction,
            [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]
        );
        assert_eq!(values(&v.samples), ramp(24));
        // EXTENT shifts the origin; data without a lookup table line; trailing arrays.
        let mut tail = data.clone();
        tail.extend_from_slice(b"\nVECTORS v float\n");
        tail.extend_from_slice(&[0u8; 24 * 12]);
        let p = binary(
            d.path(),
            "e.vtk",
            "EXTENT 1 2 0 2 -1 2\nSPACING 2 2 2\nORIGIN 0 0 0\nPOINT_DATA 24\nSCALARS s unsigned_char 1\n",
            &tail,
        );
        let v = read(&p, &ReadOptions::default()).unwrap();
        assert_eq!((v.dims, v.origin), ([2, 3, 4], [2.0, 0.0, -2.0]));
        assert_eq!(v.samples.get(23), 23.0);
        // Cell data, field data, vectors and metadata before the point scalars are skipped.
        let mut b = Vec::new();
        b.extend_from_slice(&[9u8; 6 * 4]); // cell SCALARS float, 6 cells
        b.extend_from_slice(b"\nFIELD FieldData 2\nids 1 6 int\n");
        b.extend_from_slice(&[0u8; 24]);
        b.extend_from_slice(b"\nmask 1 6 bit\n");
        b.push(0);
        b.extend_from_slice(b"\nMETADATA\nINFORMATION 0\n\nPOINT_DATA 24\nVECTORS vel double\n");
        b.extend_from_slice(&[0u8; 24 * 24]);
        b.extend_from_slice(b"\nSCALARS s short 1\nLOOKUP_TABLE default\n");
        for i in 0..24i16 {
            b.extend_from_slice(&(i * 100).to_be_bytes());
        }
        b.push(b'\n');
        let p = binary(
            d.path(),
            "c.vtk",
            "FIELD FieldData 1\ntime 1 1 double\n\0\0\0\0\0\0\0\0\nDIMENSIONS 2 3 4\nCELL_DATA 6\nSCALARS c float\nLOOKUP_TABLE default\n",
            &b,
        );
        let v = read(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(v.samples.get(5), 500.0);
        assert_eq!(v.samples.len(), 24);
        // The same in ASCII.
        let p = write(
            d.path(),
            "c_a.vtk",
            b"# vtk DataFile Version 4.2\nt\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 1 1 3\nCELL_DATA 1\nSCALARS c float 1\nLOOKUP_TABLE default\n2.5\nPOINT_DATA 3\nNORMALS n float\n0 0 1 0 0 1 0 0 1\nCOLOR_SCALARS rgb 3\n0.1 0.2 0.3 0.1 0.2 0.3 0.1 0.2 0.3\nSCALARS s double\n-1 0.5 1e3\n",
        );
        let v = read(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(values(&v.samples), vec![-1.0, 0.5, 1000.0]);
        assert_eq!(v.spacing, [1.0; 3]);
    }

    #[test]
    fn bad_inputs_are_clear_errors() {
        let d = tempfile::tempdir().unwrap();
        let good =
            "DIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS s unsigned_char 1\nLOOKUP_TABLE default\n";
        let cases: [(&str, &str, &[u8], &str); 19] = [
            ("trunc.vtk", good, &[0u8; 7], "need 8 bytes, got 7"),
            (
                "nodims.vtk",
                "POINT_DATA 8\nSCALARS s unsigned_char\n",
                &[0u8; 8],
                "'DIMENSIONS' is missing",
            ),
            (
                "zero.vtk",
                "DIMENSIONS 2 0 2\nPOINT_DATA 0\n",
                &[],
                "value 2 (\"0\") is not a positive integer",
            ),
            (
                "word.vtk",
                "DIMENSIONS 2 two 2\n",
                &[],
                "value 2 (\"two\") is not a positive integer",
            ),
            (
                "count.vtk",
                "DIMENSIONS 2 2 2\nPOINT_DATA 9\nSCALARS s unsigned_char\n",
                &[0u8; 9],
                "'POINT_DATA 9' does not match DIMENSIONS 2×2×2 (8 points)",
            ),
            (
                "huge.vtk",
                "DIMENSIONS 100000 100000 100000\nPOINT_DATA 1000000000000000\nSCALARS s float\n",
                &[0u8; 8],
                "more than the 2147483647",
            ),
            (
                "type.vtk",
                "DIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS s quaternion\n",
                &[0u8; 8],
                "unknown data type \"quaternion\"",
            ),
            (
                "bit.vtk",
                "DIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS s bit\n",
                &[0u8; 1],
                "unsupported: SCALARS 's' of type bit",
            ),
            (
                "comps.vtk",
                "DIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS rgb unsigned_char 3\n",
                &[0u8; 24],
                "with 3 components per point",
            ),
            (
                "cells.vtk",
                "DIMENSIONS 2 2 2\nCELL_DATA 1\nSCALARS c unsigned_char\n",
                &[0u8; 1],
                "only CELL_DATA",
            ),
            (
                "novalues.vtk",
                "DIMENSIONS 2 2 2\nPOINT_DATA 8\nVECTORS v unsigned_char\n",
                &[0u8; 24],
                "POINT_DATA without a SCALARS array",
            ),
            (
                "nopoints.vtk",
                "DIMENSIONS 2 2 2\nSPACING 1 1 1\n",
                &[],
                "ends before POINT_DATA",
            ),
            (
                "spacing.vtk",
                "DIMENSIONS 2 2 2\nSPACING 1 0 1\n",
                &[],
                "value 2 is 0",
            ),
            (
                "nan.vtk",
                "DIMENSIONS 2 2 2\nORIGIN 1 nan 1\n",
                &[],
                "is not a finite number",
            ),
            (
                "args.vtk",
                "DIMENSIONS 2 2\n",
                &[],
                "'DIMENSIONS' needs 3 values, found 2",
            ),
            (
                "twice.vtk",
                "DIMENSIONS 2 2 2\nDIMENSIONS 2 2 2\n",
                &[],
                "'DIMENSIONS' is given twice",
            ),
            (
                "keyword.vtk",
                "DIMENSIONS 2 2 2\nCOLOUR 1\n",
                &[],
                "line 6: unknown keyword \"COLOUR\"",
            ),
            (
                "skipshort.vtk",
                "DIMENSIONS 2 2 2\nPOINT_DATA 8\nVECTORS v float\n",
                &[0u8; 10],
                "VECTORS 'v' need 96 bytes, got 10",
            ),
            (
                "extent.vtk",
                "EXTENT 0 1 5 2 0 1\n",
                &[],
                "runs from 5 to 2",
            ),
        ];
        for (name, mid, data, want) in cases {
            let p = binary(d.path(), name, mid, data);
            let m = err(read, &p);
            assert!(m.contains(want), "{name}: {m}");
        }
        let opts = limited(1 << 20);
        let p = binary(
            d.path(),
            "mem.vtk",
            "DIMENSIONS 1000 1000 1000\nPOINT_DATA 1000000000\nSCALARS s float\n",
            &[0u8; 8],
        );
        let m = err_with(read, &p, &opts);
        assert!(m.contains("over the limit of 1048576"), "{m}");
        // Preamble errors.
        let cases: [(&str, &[u8], &str); 9] = [
            ("empty.vtk", b"", "not a legacy VTK file"),
            (
                "magic.vtk",
                b"# vtk DataFile\nx\nBINARY\n",
                "not a legacy VTK file",
            ),
            (
                "xml.vtk",
                b"<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\">\n",
                "an XML VTK file",
            ),
            (
                "v9.vtk",
                b"# vtk DataFile Version 9.1\nx\n",
                "version \"9.1\"",
            ),
            (
                "vx.vtk",
                b"# vtk DataFile Version x\nx\n",
                "is not a number",
            ),
            (
                "title.vtk",
                b"# vtk DataFile Version 3.0\n",
                "ends after the first line",
            ),
            (
                "format.vtk",
                b"# vtk DataFile Version 3.0\nt\nBINARIES\n",
                "expected ASCII or BINARY",
            ),
            (
                "grid.vtk",
                b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_GRID\n",
                "unsupported: DATASET STRUCTURED_GRID; bravais reads regular grids only",
            ),
            (
                "rect.vtk",
                b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET RECTILINEAR_GRID\n",
                "Resample To Image",
            ),
        ];
        for (name, bytes, want) in cases {
            let p = write(d.path(), name, bytes);
            let m = err(read, &p);
            assert!(m.contains(want), "{name}: {m}");
        }
        // ASCII errors.
        let asc = |name: &str, body: &str| {
            write(
                d.path(),
                name,
                format!(
                    "# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 1 1\nPOINT_DATA 2\nSCALARS s unsigned_char\n{body}"
                )
                .as_bytes(),
            )
        };
        assert!(err(read, &asc("a1.vtk", "1\n")).contains("ends after 1 of the 2 values"));
        assert!(err(read, &asc("a2.vtk", "1 256\n")).contains("value 2 of SCALARS 's'"));
        assert!(
            err(read, &asc("a3.vtk", "1 x\n")).contains("(\"x\") is not an integer from 0 to 255")
        );
        assert!(err(read, &asc("a4.vtk", "LOOKUP_TABLE\n")).contains("names no table"));
        let long = "7".repeat(300);
        assert!(err(read, &asc("a5.vtk", &long)).contains("longer than 256 characters"));
        // A line longer than the cap.
        refuses_long_line(read, d.path(), "longline.vtk", "# vtk DataFile Version 3.0");
        // Non-finite samples are a volume error naming the file.
        let p = binary(
            d.path(),
            "nanvals.vtk",
            "DIMENSIONS 2 1 1\nPOINT_DATA 2\nSCALARS s float\n",
            &[0x7f, 0xc0, 0, 0, 0, 0, 0, 0],
        );
        refuses_non_finite(&p);
    }

    const VALID: &str = "# vtk DataFile Version 3.0\nvalid\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 3 2\nSPACING 1 2 3\nORIGIN 1 2 3\nCELL_DATA 2\nVECTORS v float\n";

    #[test]
    fn fuzzed_files_never_panic() {
        let heads: [&[u8]; 3] = [
            b"",
            b"# vtk DataFile Version 3.0\nt\nBINARY\nDATASET STRUCTURED_POINTS\n",
            b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\n",
        ];
        fuzz_random_bytes(read, "r.vtk", &heads, |_| {});
        // The whole file is mutated, header and data.
        fuzz_mutated(read, "m.vtk", 30, |ascii, extra, _| {
            let mut h;
            if ascii {
                h = VALID.replace("BINARY", "ASCII").into_bytes();
                h.extend(
                    b"1 2 3 4 5 6\nPOINT_DATA 12\nSCALARS s short\n1 2 3 4 5 6 7 8 9 10 11 12 13\n",
                );
            } else {
                h = VALID.as_bytes().to_vec();
                h.extend([0u8; 24]);
                h.extend(b"\nPOINT_DATA 12\nSCALARS s short 1\nLOOKUP_TABLE default\n");
                h.extend(std::iter::repeat_n(7u8, 24 + extra));
            }
            (h, Vec::new())
        });
    }
}
