//! numpy reader: `.npy` arrays and `.npz` archives of them.
//!
//! What is read, and how:
//!
//! * The file kind comes from its first bytes, as in `np.load`: `\x93NUMPY` is a `.npy` array,
//!   `PK` a `.npz` zip archive, whatever the name.
//! * `.npy` format versions 1.0, 2.0 and 3.0: the magic, the two version bytes, the header
//!   length (2 bytes little-endian in 1.0, 4 bytes in 2.0 and 3.0), then the header, a Python
//!   dict literal (latin-1 in 1.0 and 2.0, UTF-8 in 3.0) of at most [`MAX_HEADER_BYTES`]. The
//!   dict must hold `'descr'`, `'fortran_order'` and `'shape'`; other keys are ignored, a key
//!   given twice is an error. The data follow the header directly and must have exactly the size
//!   the header implies (the header's 64-byte alignment padding is not required).
//! * `descr` is a type string: a byte order (`<` little, `>` big; `|`, `=` or none mean native,
//!   as in numpy) and `u1 i1 u2 i2 u4 i4 u8 i8 f4 f8`. `u8`/`i8` (64-bit integers) are converted
//!   to `f64`. Bool (`b1`), float16, long double, complex, object (pickled), string, void,
//!   datetime and structured (list) dtypes are refused with a hint how to convert the array.
//! * Axis mapping: the numpy axis that varies fastest in the stored bytes becomes x, and no
//!   byte is moved:
//!   - C order (`'fortran_order': False`, numpy's default): shape `(Z, Y, X)` gives dims
//!     `[X, Y, Z]`, so `arr[z, y, x]` is sample `(x, y, z)`;
//!   - Fortran order (`'fortran_order': True`): shape `(X, Y, Z)` gives dims `[X, Y, Z]`, so
//!     `arr[x, y, z]` is sample `(x, y, z)`.
//! * The shape must be 3-D, or 4-D when the fastest or the slowest axis has size 1 (C order
//!   `(Z, Y, X, 1)` or `(1, Z, Y, X)`, one component or one time point); that axis is dropped,
//!   the fastest one first when both are 1. An axis of length 0 is refused.
//! * Geometry: npy stores none, so spacing is 1 and the origin 0.
//! * `.npz` (`np.savez`, stored, or `np.savez_compressed`, deflate): the member `arr_0.npy`
//!   when there is one (what `np.savez(path, arr)` writes), else the first file member of the
//!   zip's central directory; the other members are not read. The member is decompressed while
//!   it is read, once, straight into the sample buffer; its CRC is checked. Errors name the
//!   member: `file.npz (member arr_0.npy): …`. Other zip compression methods and encrypted
//!   members are refused.

use std::io::{self, BufReader, Read, Seek, SeekFrom};
use std::path::Path;

use zip::result::ZipError;
use zip::{CompressionMethod, ZipArchive};

use super::decode::{open_sized, past_header, read_full};
use super::{
    Elem, IoError, MAX_DEFLATE_RATIO, RawVolume, ReadOptions, check_size, decode, describe,
    read_exact_stream,
};

/// Longest `.npy` header read (numpy itself refuses headers over 10,000 bytes by default; a
/// numeric array's header is under 200).
pub const MAX_HEADER_BYTES: usize = 1 << 16;

/// The `.npy` magic.
const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// Deepest nesting of brackets the header parser follows.
const MAX_DEPTH: usize = 16;

/// The hint for refused dtypes.
const CONVERT_HINT: &str = "save a numeric array, e.g. np.save(path, arr.astype(np.float32))";

/// Reads a `.npy` file or the first array (`arr_0.npy`) of a `.npz` archive.
pub fn read(path: &Path, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    let file = path.display().to_string();
    let (mut f, len) = open_sized(path, &file)?;
    let read_err = |source| IoError::Read {
        file: file.clone(),
        source,
    };
    let mut head = [0u8; 6];
    let got = read_full(&mut f, &mut head).map_err(read_err)?;
    let head = &head[..got];
    f.seek(SeekFrom::Start(0)).map_err(read_err)?;
    let r = BufReader::with_capacity(1 << 16, f);
    if head.starts_with(b"PK") {
        return read_npz(r, &file, len, opts);
    }
    let npz = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npz"));
    if npz && head != MAGIC {
        return Err(malformed(
            &file,
            "start of file",
            format!(
                "not a .npz file: a zip archive starts with \"PK\", found {}",
                excerpt(head)
            ),
        ));
    }
    read_npy(r, &file, len, false, opts)
}

fn malformed(file: &str, place: impl Into<String>, reason: impl Into<String>) -> IoError {
    IoError::Malformed {
        file: file.to_string(),
        place: place.into(),
        reason: reason.into(),
    }
}

fn unsupported(file: &str, feature: impl Into<String>, hint: impl Into<String>) -> IoError {
    IoError::Unsupported {
        file: file.to_string(),
        feature: feature.into(),
        hint: hint.into(),
    }
}

/// A short, printable excerpt of some bytes for messages.
fn excerpt(b: &[u8]) -> String {
    let t: String = b
        .iter()
        .take(16)
        .flat_map(|&c| c.escape_ascii())
        .map(char::from)
        .collect();
    if b.len() > 16 {
        format!("\"{t}\"…")
    } else {
        format!("\"{t}\"")
    }
}

/// A message text on one line (zip and io errors are not ours).
fn one_line(s: impl std::fmt::Display) -> String {
    s.to_string().replace(['\n', '\r'], " ")
}

// ---------------------------------------------------------------------------------------------
// npz

/// A zip member's stream, whose read errors say that the member's data are corrupt.
struct Member<R> {
    inner: R,
    deflated: bool,
}

impl<R: Read> Read for Member<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.inner.read(buf).map_err(|e| {
            io::Error::new(
                e.kind(),
                format!(
                    "the zip member's {} is corrupt or truncated ({})",
                    if self.deflated {
                        "deflate stream"
                    } else {
                        "data"
                    },
                    one_line(&e)
                ),
            )
        })
    }
}

/// What a zip error means for the reader of `file`.
fn zip_error(file: &str, e: ZipError) -> IoError {
    let resave = "re-save it with np.savez or np.savez_compressed";
    match e {
        ZipError::Io(source) => IoError::Read {
            file: file.to_string(),
            source: io::Error::new(
                source.kind(),
                format!("the zip archive is unreadable ({})", one_line(&source)),
            ),
        },
        ZipError::InvalidArchive(m) => malformed(
            file,
            "zip archive",
            format!(
                "not a valid zip file ({}); {resave} or re-download it",
                one_line(m)
            ),
        ),
        ZipError::UnsupportedArchive(m) => unsupported(file, one_line(m), resave),
        ZipError::CompressionMethodNotSupported(m) => unsupported(
            file,
            format!("zip compression method {m} (bravais reads stored and deflate members)"),
            resave,
        ),
        ZipError::InvalidPassword => unsupported(file, "an encrypted zip member", resave),
        e => malformed(file, "zip archive", one_line(e)),
    }
}

/// Reads the first array of a `.npz` zip archive from `r` (`len` bytes).
fn read_npz<R: Read + Seek>(
    r: R,
    file: &str,
    len: u64,
    opts: &ReadOptions,
) -> Result<RawVolume, IoError> {
    let mut zip = ZipArchive::new(r).map_err(|e| zip_error(file, e))?;
    let index = zip.index_for_name("arr_0.npy").or_else(|| {
        (0..zip.len()).find(|&i| {
            zip.name_for_index(i)
                .and_then(Result::ok)
                .is_some_and(|n| !n.ends_with('/'))
        })
    });
    let Some(index) = index else {
        return Err(malformed(
            file,
            "zip archive",
            "holds no array (no file member); save one with np.savez(path, arr)",
        ));
    };
    let member = zip.by_index(index).map_err(|e| zip_error(file, e))?;
    let name = member.name().map_or_else(
        |_| format!("#{}", index + 1),
        |n| n.escape_debug().to_string(),
    );
    let shown = format!("{file} (member {name})");
    let deflated = match member.compression() {
        CompressionMethod::Stored => false,
        CompressionMethod::Deflated => true,
        m => {
            return Err(unsupported(
                &shown,
                format!("zip compression method {m} (bravais reads stored and deflate members)"),
                "re-save it with np.savez or np.savez_compressed",
            ));
        }
    };
    let max_len =
        member
            .size()
            .min(len.saturating_mul(if deflated { MAX_DEFLATE_RATIO } else { 1 }));
    let r = Member {
        inner: member,
        deflated,
    };
    read_npy(r, &shown, max_len, false, opts)
}

// ---------------------------------------------------------------------------------------------
// npy

/// Reads one `.npy` array from a stream. `max_len` bounds what the stream can hold, and so the
/// first allocation; `gzip` says whether its read errors are decompression errors.
fn read_npy<R: Read>(
    mut r: R,
    file: &str,
    max_len: u64,
    gzip: bool,
    opts: &ReadOptions,
) -> Result<RawVolume, IoError> {
    let stream_err = |e| IoError::stream(file, gzip, e);
    let too_short = |what: &str, expected: usize, got: usize| IoError::TooShort {
        file: file.to_string(),
        what: what.to_string(),
        expected: expected as u64,
        got: got as u64,
    };

    // Magic and version.
    let mut pre = [0u8; 8];
    let got = read_full(&mut r, &mut pre).map_err(stream_err)?;
    let n = got.min(6);
    if got == 0 || pre[..n] != MAGIC[..n] {
        return Err(malformed(
            file,
            "start of file",
            format!(
                "not a .npy file: it must start with the magic \"\\x93NUMPY\", found {}",
                excerpt(&pre[..got])
            ),
        ));
    }
    if got < 8 {
        return Err(too_short("the .npy magic and version", 8, got));
    }
    let (major, minor) = (pre[6], pre[7]);
    let len_bytes = match (major, minor) {
        (1, 0) => 2,
        (2, 0) | (3, 0) => 4,
        _ => {
            return Err(unsupported(
                file,
                format!(".npy format version {major}.{minor} (bravais reads 1.0, 2.0 and 3.0)"),
                "re-save the array with np.save",
            ));
        }
    };
    let mut lb = [0u8; 4];
    let got = read_full(&mut r, &mut lb[..len_bytes]).map_err(stream_err)?;
    if got < len_bytes {
        return Err(too_short("the .npy header length", 8 + len_bytes, 8 + got));
    }
    let header_len = u32::from_le_bytes(lb) as usize;
    if header_len > MAX_HEADER_BYTES {
        return Err(malformed(
            file,
            "header length",
            format!(
                "is {header_len} bytes, over the {MAX_HEADER_BYTES} bravais reads (a numeric array's header is under 200)"
            ),
        ));
    }
    let data_offset = 8 + len_bytes + header_len;
    let mut hb = vec![0u8; header_len];
    let got = read_full(&mut r, &mut hb).map_err(stream_err)?;
    if got < header_len {
        return Err(too_short(
            &format!("the .npy {major}.0 header"),
            data_offset,
            8 + len_bytes + got,
        ));
    }
    let text: String = if major == 3 {
        String::from_utf8(hb).map_err(|e| {
            malformed(
                file,
                "header",
                format!(
                    "is not UTF-8 (byte {}), as format 3.0 requires",
                    e.utf8_error().valid_up_to()
                ),
            )
        })?
    } else {
        hb.iter().map(|&b| char::from(b)).collect()
    };
    let h = parse_header(file, &text)?;

    let what = describe(&h.dims, h.elem);
    let count = check_size(
        Path::new(file),
        &h.dims,
        h.elem,
        opts,
        "crop or downsample the array before saving it, e.g. np.save(path, arr[::2, ::2, ::2])",
    )?;
    let need = count * h.elem.size() as u64;
    let off = data_offset as u64;
    let cap = max_len.saturating_sub(off);
    // Sizes are reported for the whole array file, header included.
    let bytes = read_exact_stream(r, need, cap, file, &what, gzip)
        .map_err(|e| past_header(e, off, &format!("the {off}-byte header and {what}")))?;
    let samples = decode(&bytes, h.elem, h.big_endian);
    drop(bytes);
    Ok(RawVolume::cc(
        h.dims.map(|d| d as usize),
        [1.0; 3],
        [0.0; 3],
        samples,
    ))
}

/// What the header says, axes already in x-fastest order.
#[derive(Debug, PartialEq)]
struct Header {
    elem: Elem,
    big_endian: bool,
    dims: [u64; 3],
}

/// Parses and checks the header dict.
fn parse_header(file: &str, text: &str) -> Result<Header, IoError> {
    let bad = |reason: String| malformed(file, "header", reason);
    let dict = match Parser::new(text).whole() {
        Ok(Py::Dict(d)) => d,
        Ok(v) => return Err(bad(format!("is {}, not a dict", v.kind()))),
        Err(e) => return Err(bad(format!("is not a Python dict literal: {e}"))),
    };
    let mut descr = None;
    let mut fortran = None;
    let mut shape = None;
    for (k, v) in dict {
        let slot = match &k {
            Py::Str(s) if s == "descr" => &mut descr,
            Py::Str(s) if s == "fortran_order" => &mut fortran,
            Py::Str(s) if s == "shape" => &mut shape,
            _ => continue,
        };
        if slot.is_some() {
            return Err(bad(format!("the key {} is given twice", k.show())));
        }
        *slot = Some(v);
    }
    let missing = |key: &str| bad(format!("the key '{key}' is missing"));
    let descr = descr.ok_or_else(|| missing("descr"))?;
    let fortran = fortran.ok_or_else(|| missing("fortran_order"))?;
    let shape = shape.ok_or_else(|| missing("shape"))?;

    let field = |key: &str| format!("header key '{key}'");
    let (elem, big_endian) = match &descr {
        Py::Str(s) => parse_descr(file, s)?,
        Py::List(_) => {
            return Err(unsupported(
                file,
                format!("a structured dtype ('descr': {})", descr.show()),
                "save one scalar field, e.g. np.save(path, arr['name'])",
            ));
        }
        v => {
            return Err(malformed(
                file,
                field("descr"),
                format!("is {}, not a type string like '<i2'", v.kind()),
            ));
        }
    };
    let fortran = match fortran {
        Py::Bool(b) => b,
        v => {
            return Err(malformed(
                file,
                field("fortran_order"),
                format!("is {}, not True or False", v.kind()),
            ));
        }
    };
    let entries = match &shape {
        Py::Tuple(e) | Py::List(e) => e,
        v => {
            return Err(malformed(
                file,
                field("shape"),
                format!("is {}, not a tuple of integers", v.kind()),
            ));
        }
    };
    let mut sizes = Vec::with_capacity(entries.len());
    for (i, e) in entries.iter().enumerate() {
        match e {
            Py::Int(n) if *n >= 0 => sizes.push(u64::try_from(*n).unwrap_or(u64::MAX)),
            v => {
                return Err(malformed(
                    file,
                    field("shape"),
                    format!(
                        "entry {} is {}, not a non-negative integer",
                        i + 1,
                        v.show()
                    ),
                ));
            }
        }
    }
    let shown = shape.show();
    if sizes.len() < 3 || sizes.len() > 4 {
        return Err(unsupported(
            file,
            format!("a {}-D array (shape {shown})", sizes.len()),
            "bravais renders 3-D volumes; save a 3-D array of shape (Z, Y, X)",
        ));
    }
    if sizes.contains(&0) {
        return Err(unsupported(
            file,
            format!("an empty array (shape {shown} has an axis of length 0)"),
            "a volume needs at least one sample per axis; save a non-empty array",
        ));
    }
    // Fastest axis first.
    if !fortran {
        sizes.reverse();
    }
    if sizes.len() == 4 {
        if sizes[0] == 1 {
            sizes.remove(0);
        } else if sizes[3] == 1 {
            sizes.pop();
        } else {
            return Err(unsupported(
                file,
                format!(
                    "a 4-D array of shape {shown} (several values per voxel or several volumes)"
                ),
                "save one 3-D volume; in C order its first or last axis may have size 1, e.g. np.save(path, arr[..., 0])",
            ));
        }
    }
    Ok(Header {
        elem,
        big_endian,
        dims: [sizes[0], sizes[1], sizes[2]],
    })
}

/// Parses a numpy type string (`'<i2'`, `'|u1'`, `'>f8'`, …): the element and whether it is
/// big-endian.
fn parse_descr(file: &str, s: &str) -> Result<(Elem, bool), IoError> {
    let (order, rest) = match s.chars().next() {
        Some(c @ ('<' | '>' | '|' | '=')) => (c, &s[1..]),
        _ => ('=', s),
    };
    let big_endian = match order {
        '<' => false,
        '>' => true,
        _ => cfg!(target_endian = "big"),
    };
    let kind = rest.chars().next().unwrap_or(' ');
    let size = &rest[kind.len_utf8().min(rest.len())..];
    let elem = match (kind, size) {
        ('u', "1") => Elem::U8,
        ('i', "1") => Elem::I8,
        ('u', "2") => Elem::U16,
        ('i', "2") => Elem::I16,
        ('u', "4") => Elem::U32,
        ('i', "4") => Elem::I32,
        ('u', "8") => Elem::U64,
        ('i', "8") => Elem::I64,
        ('f', "4") => Elem::F32,
        ('f', "8") => Elem::F64,
        _ => {
            let d = s.escape_debug();
            let (what, hint) = match kind {
                'b' | '?' => (
                    "boolean samples",
                    "save them as bytes: np.save(path, arr.astype(np.uint8))",
                ),
                'f' if size == "2" => (
                    "float16 samples",
                    "save them as float32: np.save(path, arr.astype(np.float32))",
                ),
                'f' => (
                    "long double samples",
                    "save them as float64: np.save(path, arr.astype(np.float64))",
                ),
                'c' => (
                    "complex samples",
                    "save the magnitude or one part, e.g. np.save(path, np.abs(arr).astype(np.float32))",
                ),
                'O' => ("Python objects (a pickled object array)", CONVERT_HINT),
                'S' | 'a' | 'U' => ("strings", CONVERT_HINT),
                'V' => ("raw void records", CONVERT_HINT),
                'M' | 'm' => ("dates or time spans", CONVERT_HINT),
                _ => {
                    return Err(malformed(
                        file,
                        "header key 'descr'",
                        format!(
                            "'{d}' is not a numpy type string (expected e.g. '<i2', '|u1', '<f4')"
                        ),
                    ));
                }
            };
            return Err(unsupported(file, format!("{what} (dtype '{d}')"), hint));
        }
    };
    Ok((elem, big_endian))
}

// ---------------------------------------------------------------------------------------------
// The header's Python literal

/// A Python literal of the kinds a `.npy` header holds.
#[derive(Clone, Debug, PartialEq)]
enum Py {
    Str(String),
    Bool(bool),
    None,
    Int(i128),
    Tuple(Vec<Py>),
    List(Vec<Py>),
    Dict(Vec<(Py, Py)>),
}

impl Py {
    /// What kind of value this is, with the value when short.
    fn kind(&self) -> String {
        match self {
            Py::Str(_) | Py::Bool(_) | Py::None | Py::Int(_) => self.show(),
            Py::Tuple(_) => format!("the tuple {}", self.show()),
            Py::List(_) => format!("the list {}", self.show()),
            Py::Dict(_) => "a dict".to_string(),
        }
    }

    /// A Python-like rendering, cut at 60 characters.
    fn show(&self) -> String {
        let s = self.render();
        if s.chars().count() > 60 {
            format!("{}…", s.chars().take(60).collect::<String>())
        } else {
            s
        }
    }

    fn render(&self) -> String {
        let join = |v: &[Py]| v.iter().map(Py::render).collect::<Vec<_>>().join(", ");
        match self {
            Py::Str(s) => format!("'{}'", s.escape_debug()),
            Py::Bool(true) => "True".into(),
            Py::Bool(false) => "False".into(),
            Py::None => "None".into(),
            Py::Int(n) => n.to_string(),
            Py::Tuple(v) if v.len() == 1 => format!("({},)", v[0].render()),
            Py::Tuple(v) => format!("({})", join(v)),
            Py::List(v) => format!("[{}]", join(v)),
            Py::Dict(_) => "{…}".into(),
        }
    }
}

/// A recursive-descent parser for the literals of [`Py`].
struct Parser {
    c: Vec<char>,
    pos: usize,
}

impl Parser {
    fn new(s: &str) -> Parser {
        Parser {
            c: s.chars().collect(),
            pos: 0,
        }
    }

    /// One value, then only whitespace.
    fn whole(&mut self) -> Result<Py, String> {
        let v = self.value(0)?;
        self.skip_ws();
        if self.pos < self.c.len() {
            return Err(self.unexpected("the end of the header"));
        }
        Ok(v)
    }

    fn peek(&self) -> Option<char> {
        self.c.get(self.pos).copied()
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.pos += 1;
        }
    }

    fn unexpected(&self, want: &str) -> String {
        match self.peek() {
            None => format!("expected {want}, but the header ends"),
            Some(c) => format!(
                "expected {want} at character {}, found '{}'",
                self.pos + 1,
                c.escape_debug()
            ),
        }
    }

    fn value(&mut self, depth: usize) -> Result<Py, String> {
        if depth > MAX_DEPTH {
            return Err(format!("brackets nest deeper than {MAX_DEPTH}"));
        }
        self.skip_ws();
        match self.peek() {
            Some('{') => {
                self.pos += 1;
                let mut items = Vec::new();
                loop {
                    self.skip_ws();
                    if self.peek() == Some('}') {
                        self.pos += 1;
                        return Ok(Py::Dict(items));
                    }
                    let k = self.value(depth + 1)?;
                    self.skip_ws();
                    if self.peek() != Some(':') {
                        return Err(self.unexpected("':'"));
                    }
                    self.pos += 1;
                    let v = self.value(depth + 1)?;
                    items.push((k, v));
                    if !self.separator('}')? {
                        self.pos += 1;
                        return Ok(Py::Dict(items));
                    }
                }
            }
            Some(open @ ('(' | '[')) => {
                let close = if open == '(' { ')' } else { ']' };
                self.pos += 1;
                let mut items = Vec::new();
                let mut trailing_comma = false;
                loop {
                    self.skip_ws();
                    if self.peek() == Some(close) {
                        self.pos += 1;
                        break;
                    }
                    items.push(self.value(depth + 1)?);
                    trailing_comma = self.separator(close)?;
                    if !trailing_comma {
                        self.pos += 1;
                        break;
                    }
                }
                Ok(match open {
                    // `(5)` is just 5 in Python; `(5,)` a tuple.
                    '(' if items.len() == 1 && !trailing_comma => items.remove(0),
                    '(' => Py::Tuple(items),
                    _ => Py::List(items),
                })
            }
            Some(q @ ('\'' | '"')) => {
                self.pos += 1;
                let mut s = String::new();
                loop {
                    match self.peek() {
                        None => return Err("a string is not closed".into()),
                        Some(c) if c == q => {
                            self.pos += 1;
                            return Ok(Py::Str(s));
                        }
                        Some('\\') => {
                            self.pos += 1;
                            match self.peek() {
                                None => return Err("a string is not closed".into()),
                                Some(c @ ('\\' | '\'' | '"')) => s.push(c),
                                Some(c) => {
                                    s.push('\\');
                                    s.push(c);
                                }
                            }
                            self.pos += 1;
                        }
                        Some(c) => {
                            s.push(c);
                            self.pos += 1;
                        }
                    }
                }
            }
            Some(c) if c.is_ascii_digit() || c == '-' || c == '+' => {
                let neg = c == '-';
                if c == '-' || c == '+' {
                    self.pos += 1;
                }
                let start = self.pos;
                let mut n: i128 = 0;
                while let Some(d) = self.peek().and_then(|c| c.to_digit(10)) {
                    n = n
                        .checked_mul(10)
                        .and_then(|n| n.checked_add(d as i128))
                        .ok_or_else(|| {
                            format!("the number at character {} is too large", start + 1)
                        })?;
                    self.pos += 1;
                }
                if self.pos == start {
                    return Err(self.unexpected("a digit"));
                }
                // Python 2 wrote long integers with an L suffix.
                if matches!(self.peek(), Some('L' | 'l')) {
                    self.pos += 1;
                }
                if self.peek().is_some_and(|c| c.is_alphanumeric() || c == '.') {
                    return Err(self.unexpected("an integer"));
                }
                Ok(Py::Int(if neg { -n } else { n }))
            }
            Some(c) if c.is_alphabetic() || c == '_' => {
                let start = self.pos;
                while self.peek().is_some_and(|c| c.is_alphanumeric() || c == '_') {
                    self.pos += 1;
                }
                let word: String = self.c[start..self.pos].iter().collect();
                match word.as_str() {
                    "True" => Ok(Py::Bool(true)),
                    "False" => Ok(Py::Bool(false)),
                    "None" => Ok(Py::None),
                    _ => Err(format!(
                        "unexpected name '{}' at character {}",
                        word.chars().take(30).collect::<String>().escape_debug(),
                        start + 1
                    )),
                }
            }
            _ => Err(self.unexpected("a value")),
        }
    }

    /// After an item: `,` (returns `true`, consumed) or `close` (returns `false`, not consumed).
    fn separator(&mut self, close: char) -> Result<bool, String> {
        self.skip_ws();
        match self.peek() {
            Some(',') => {
                self.pos += 1;
                Ok(true)
            }
            Some(c) if c == close => Ok(false),
            _ => Err(self.unexpected(&format!("',' or '{close}'"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::io::{Cursor, Write};

    use proptest::prelude::*;
    use zip::write::SimpleFileOptions;

    use super::*;
    use crate::volume::VoxelType;
    use crate::volume::io::test_support::{
        encoded, err_with as one_line_err, limited, samples, values, write, zip_of,
    };
    use crate::volume::io::{LoadOptions, load};

    /// A `.npy` file of format `major`.0 with header dict `dict` (padded like numpy) and `data`.
    fn npy(major: u8, dict: &str, data: &[u8]) -> Vec<u8> {
        let len_bytes = if major == 1 { 2 } else { 4 };
        let mut h = dict.as_bytes().to_vec();
        let unpadded = 8 + len_bytes + h.len() + 1;
        h.extend(std::iter::repeat_n(b' ', (64 - unpadded % 64) % 64));
        h.push(b'\n');
        let mut b = MAGIC.to_vec();
        b.extend([major, 0]);
        if major == 1 {
            b.extend((h.len() as u16).to_le_bytes());
        } else {
            b.extend((h.len() as u32).to_le_bytes());
        }
        b.extend(h);
        b.extend(data);
        b
    }

    fn dict(descr: &str, fortran: bool, shape: &str) -> String {
        let f = if fortran { "True" } else { "False" };
        format!("{{'descr': '{descr}', 'fortran_order': {f}, 'shape': {shape}, }}")
    }

    fn err(p: &Path) -> String {
        err_with(p, &ReadOptions::default())
    }

    fn err_with(p: &Path, opts: &ReadOptions) -> String {
        let m = one_line_err(read, p, opts);
        assert!(
            m.starts_with(&p.display().to_string()),
            "message does not start with the file: {m}"
        );
        m
    }

    /// 60 distinct values of a numpy type (negative ones for signed types) and their bytes.
    fn typed(descr: &str, big: bool) -> (Vec<f64>, Vec<u8>, VoxelType) {
        macro_rules! enc {
            ($t:ty, $vt:expr, $f:expr) => {{
                let (v, b) = encoded((0..60).map(|i| $f(i) as $t).collect(), big);
                (v, b, $vt)
            }};
        }
        let u = |i: i32| i * 3 + 1;
        let s = |i: i32| i * 2 - 50;
        let f = |i: i32| i as f64 * 0.25 - 3.0;
        match descr {
            "u1" => enc!(u8, VoxelType::U8, u),
            "i1" => enc!(i8, VoxelType::I8, s),
            "u2" => enc!(u16, VoxelType::U16, |i| u(i) * 300),
            "i2" => enc!(i16, VoxelType::I16, |i| s(i) * 300),
            "u4" => enc!(u32, VoxelType::U32, |i| u(i) as u32 * 20_000_000),
            "i4" => enc!(i32, VoxelType::I32, |i| s(i) * 30_000_000),
            "u8" => enc!(u64, VoxelType::F64, |i| u(i) as u64 * (1 << 40)),
            "i8" => enc!(i64, VoxelType::F64, |i| s(i) as i64 * (1 << 40)),
            "f4" => enc!(f32, VoxelType::F32, f),
            "f8" => enc!(f64, VoxelType::F64, f),
            _ => unreachable!(),
        }
    }

    const DESCRS: [&str; 10] = ["u1", "i1", "u2", "i2", "u4", "i4", "u8", "i8", "f4", "f8"];

    #[test]
    fn every_dtype_both_byte_orders_and_versions() {
        let d = tempfile::tempdir().unwrap();
        for descr in DESCRS {
            for big in [false, true] {
                for major in [1, 2, 3] {
                    let (want, bytes, vt) = typed(descr, big);
                    let order = match (descr.ends_with('1'), big) {
                        (true, false) => "|",
                        (true, true) => "<", // any order is fine for one byte
                        (false, false) => "<",
                        (false, true) => ">",
                    };
                    let h = dict(&format!("{order}{descr}"), false, "(5, 4, 3)");
                    let p = write(d.path(), "v.npy", &npy(major, &h, &bytes));
                    let v = read(&p, &ReadOptions::default())
                        .unwrap_or_else(|e| panic!("{descr} {big} {major}: {e}"));
                    assert_eq!(v.dims, [3, 4, 5], "{descr}");
                    assert_eq!(v.spacing, [1.0; 3]);
                    assert_eq!(v.origin, [0.0; 3]);
                    assert_eq!(values(&v.samples), want, "{descr} {big} {major}");
                    assert_eq!(v.samples.voxel_type(), vt, "{descr}");
                }
            }
        }
        // '=', '|' and no prefix mean native order.
        let (want, bytes, _) = typed("i2", cfg!(target_endian = "big"));
        for descr in ["=i2", "|i2", "i2"] {
            let p = write(
                d.path(),
                "n.npy",
                &npy(1, &dict(descr, false, "(5, 4, 3)"), &bytes),
            );
            assert_eq!(samples(read, &p), want);
        }
    }

    #[test]
    fn axis_order_c_fortran_and_4d() {
        let d = tempfile::tempdir().unwrap();
        let (want, bytes, _) = typed("u2", false);
        // C order (Z, Y, X) = (5, 4, 3): dims [3, 4, 5]; Fortran (X, Y, Z) = (5, 4, 3): [5, 4, 3].
        for (fortran, shape, dims) in [
            (false, "(5, 4, 3)", [3usize, 4, 5]),
            (true, "(5, 4, 3)", [5, 4, 3]),
            // 4-D: the fastest axis of size 1 is dropped first, else the slowest.
            (false, "(5, 4, 3, 1)", [3, 4, 5]),
            (false, "(1, 5, 4, 3)", [3, 4, 5]),
            (true, "(1, 5, 4, 3)", [5, 4, 3]),
            (true, "(5, 4, 3, 1)", [5, 4, 3]),
            (false, "(1, 60, 1, 1)", [1, 60, 1]),
            // Python 2 long integers, spaces and a list instead of a tuple.
            (false, "( 5L,4L , 3L )", [3, 4, 5]),
            (false, "[5, 4, 3]", [3, 4, 5]),
        ] {
            let p = write(
                d.path(),
                "a.npy",
                &npy(1, &dict("<u2", fortran, shape), &bytes),
            );
            let v = read(&p, &ReadOptions::default())
                .unwrap_or_else(|e| panic!("{shape} {fortran}: {e}"));
            assert_eq!(v.dims, dims, "{shape} fortran {fortran}");
            assert_eq!(values(&v.samples), want, "bytes are never permuted");
        }
        // Key order, double quotes and extra keys do not matter.
        let h = "{\"shape\": (5, 4, 3), \"fortran_order\": False, 'extra': [1, (2,), None], \"descr\": \"<u2\"}";
        let p = write(d.path(), "k.npy", &npy(2, h, &bytes));
        assert_eq!(read(&p, &ReadOptions::default()).unwrap().dims, [3, 4, 5]);
        // load() builds a CC volume.
        assert_eq!(load(&p, &LoadOptions::default()).unwrap().dims(), [3, 4, 5]);
    }

    #[test]
    fn npz_stored_and_deflated() {
        let d = tempfile::tempdir().unwrap();
        let (want, bytes, vt) = typed("i2", false);
        let a = npy(1, &dict("<i2", false, "(5, 4, 3)"), &bytes);
        let (_, other, _) = typed("u1", false);
        let b = npy(1, &dict("|u1", false, "(3, 4, 5)"), &other);
        for method in [CompressionMethod::Stored, CompressionMethod::Deflated] {
            // The only member, whatever its name.
            let p = write(d.path(), "one.npz", &zip_of(&[("volume.npy", &a)], method));
            let v = read(&p, &ReadOptions::default()).unwrap();
            assert_eq!((v.dims, v.samples.voxel_type()), ([3, 4, 5], vt));
            assert_eq!(values(&v.samples), want);
            // arr_0.npy is preferred, wherever it is.
            let p = write(
                d.path(),
                "two.npz",
                &zip_of(&[("arr_1.npy", &b), ("arr_0.npy", &a)], method),
            );
            assert_eq!(samples(read, &p), want);
            // Else the first file member.
            let p = write(
                d.path(),
                "first.npz",
                &zip_of(&[("x.npy", &a), ("y.npy", &b)], method),
            );
            assert_eq!(samples(read, &p), want);
            // The kind comes from the content: a zip named .npy, an npy named .npz.
            let p = write(d.path(), "zip.npy", &zip_of(&[("arr_0.npy", &a)], method));
            assert_eq!(read(&p, &ReadOptions::default()).unwrap().dims, [3, 4, 5]);
        }
        let p = write(d.path(), "plain.npz", &a);
        assert_eq!(read(&p, &ReadOptions::default()).unwrap().dims, [3, 4, 5]);
        // A directory entry is skipped.
        let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
        w.add_directory("dir/", SimpleFileOptions::default())
            .unwrap();
        w.start_file("dir/a.npy", SimpleFileOptions::default())
            .unwrap();
        w.write_all(&a).unwrap();
        let p = write(d.path(), "dir.npz", &w.finish().unwrap().into_inner());
        assert_eq!(samples(read, &p), want);
    }

    #[test]
    fn bad_npy_headers_are_clear_errors() {
        let d = tempfile::tempdir().unwrap();
        let ok = typed("i2", false).1;
        let good = |descr: &str, shape: &str| npy(1, &dict(descr, false, shape), &ok);
        let mut v9 = good("<i2", "(5, 4, 3)");
        v9[6] = 9;
        let mut huge_len = good("<i2", "(5, 4, 3)");
        huge_len[6] = 2;
        huge_len.splice(8..10, [0, 0, 0, 1]);
        let cases: Vec<(Vec<u8>, &str)> = vec![
            (b"\x93NUMPZ\x01\x00".to_vec(), "not a .npy file"),
            (b"hello world".to_vec(), "found \"hello wo\""),
            (vec![], "not a .npy file"),
            (b"\x93NUM".to_vec(), "need 8 bytes, got 4"),
            (
                b"\x93NUMPY\x01\x00\x10".to_vec(),
                "header length need 10 bytes, got 9",
            ),
            (v9, "format version 9.0"),
            (huge_len, "over the 65536"),
            (
                good("<i2", "(5, 4, 3)")[..40].to_vec(),
                "header need 128 bytes, got 40",
            ),
            (
                npy(1, "{'descr': '<i2', 'fortran_order': False}", &ok),
                "'shape' is missing",
            ),
            (
                npy(1, "{'descr': '<i2', 'shape': (5, 4, 3)}", &ok),
                "'fortran_order' is missing",
            ),
            (
                npy(1, "{'fortran_order': False, 'shape': (5, 4, 3)}", &ok),
                "'descr' is missing",
            ),
            (
                npy(
                    1,
                    "{'descr': '<i2', 'descr': '<i2', 'fortran_order': False, 'shape': (5, 4, 3)}",
                    &ok,
                ),
                "'descr' is given twice",
            ),
            (
                npy(
                    1,
                    "{'descr': '<i2', 'fortran_order': False, 'shape': (5, 4, 3)",
                    &ok,
                ),
                "header ends",
            ),
            (
                npy(1, "{'descr': '<i2' 'fortran_order': False}", &ok),
                "expected ',' or '}'",
            ),
            (
                npy(1, "{'descr': <i2}", &ok),
                "expected a value at character 11",
            ),
            (npy(1, "[1, 2]", &ok), "not a dict"),
            (
                npy(1, "{'descr': '<i2'} trailing", &ok),
                "expected the end of the header",
            ),
            (
                npy(1, "{'descr': '<i2, 'x': 1}", &ok),
                "expected ',' or '}' at character 18, found 'x'",
            ),
            (
                npy(1, "{'descr': float32}", &ok),
                "unexpected name 'float32'",
            ),
            (npy(1, &"[".repeat(100), &ok), "deeper than 16"),
            (
                npy(
                    1,
                    "{'shape': (99999999999999999999999999999999999999999,)}",
                    &ok,
                ),
                "too large",
            ),
            (good("<i3", "(5, 4, 3)"), "'<i3' is not a numpy type string"),
            (good("<x4", "(5, 4, 3)"), "'<x4' is not a numpy type string"),
            (good("", "(5, 4, 3)"), "'' is not a numpy type string"),
            (good("|b1", "(5, 4, 3)"), "boolean samples (dtype '|b1')"),
            (good("|b1", "(5, 4, 3)"), "astype(np.uint8)"),
            (good("<f2", "(5, 4, 3)"), "float16"),
            (good("<f16", "(5, 4, 3)"), "long double"),
            (good("<c8", "(5, 4, 3)"), "complex"),
            (good("|O", "(5, 4, 3)"), "pickled object array"),
            (good("<U4", "(5, 4, 3)"), "strings"),
            (good("<M8[ns]", "(5, 4, 3)"), "dates"),
            (
                npy(
                    1,
                    "{'descr': [('a', '<i2')], 'fortran_order': False, 'shape': (5, 4, 3)}",
                    &ok,
                ),
                "structured dtype",
            ),
            (
                npy(
                    1,
                    "{'descr': 2, 'fortran_order': False, 'shape': (5, 4, 3)}",
                    &ok,
                ),
                "'descr': is 2, not a type string",
            ),
            (
                npy(
                    1,
                    "{'descr': '<i2', 'fortran_order': 'no', 'shape': (5, 4, 3)}",
                    &ok,
                ),
                "'fortran_order': is 'no', not True",
            ),
            (
                npy(
                    1,
                    "{'descr': '<i2', 'fortran_order': False, 'shape': 60}",
                    &ok,
                ),
                "'shape': is 60, not a tuple",
            ),
            (good("<i2", "(5, -4, 3)"), "entry 2 is -4"),
            (good("<i2", "(5, 'a', 3)"), "entry 2 is 'a'"),
            (good("<i2", "(60,)"), "a 1-D array (shape (60,))"),
            (good("<i2", "(6, 10)"), "a 2-D array"),
            (good("<i2", "()"), "a 0-D array"),
            (good("<i2", "(1, 5, 4, 3, 1)"), "a 5-D array"),
            (
                good("<i2", "(2, 5, 2, 3)"),
                "a 4-D array of shape (2, 5, 2, 3)",
            ),
            (good("<i2", "(5, 0, 3)"), "axis of length 0"),
            (
                good("<i2", "(65536, 65536, 65536)"),
                "more than the 2147483647",
            ),
            (
                good("<i2", "(5, 4, 2)"),
                "data too long: the 128-byte header and 2×4×5 i16 samples need 208 bytes, got 248",
            ),
            (
                good("<i2", "(5, 4, 4)"),
                "the 128-byte header and 4×4×5 i16 samples need 288 bytes, got 248",
            ),
        ];
        for (i, (bytes, want)) in cases.iter().enumerate() {
            let p = write(d.path(), &format!("bad{i}.npy"), bytes);
            let m = err(&p);
            assert!(m.contains(want), "case {i}: want '{want}': {m}");
        }
        // v3 headers must be UTF-8; v1 headers are latin-1 (any byte).
        let mut b = npy(3, &dict("<i2", false, "(5, 4, 3)"), &ok);
        b[20] = 0xff;
        let p = write(d.path(), "utf8.npy", &b);
        assert!(err(&p).contains("is not UTF-8"));
        let h = "{'descr': '<i2', 'fortran_order': False, 'shape': (5, 4, 3), 'n': '\u{e9}'}";
        let mut b = npy(1, h, &ok);
        let at = b.iter().position(|&c| c == 0xc3).unwrap();
        b.splice(at..at + 2, [0xe9, b' ']);
        let p = write(d.path(), "latin1.npy", &b);
        assert_eq!(read(&p, &ReadOptions::default()).unwrap().dims, [3, 4, 5]);
    }

    #[test]
    fn huge_shape_fails_before_allocating() {
        let d = tempfile::tempdir().unwrap();
        let b = npy(1, &dict("<f8", false, "(10000, 10000, 10000)"), &[0; 16]);
        let p = write(d.path(), "huge.npy", &b);
        assert!(err(&p).contains("more than the 2147483647"));
        let b = npy(1, &dict("<f8", false, "(1000, 1000, 1000)"), &[0; 16]);
        let p = write(d.path(), "big.npy", &b);
        let small = limited(1 << 20);
        let m = err_with(&p, &small);
        assert!(
            m.contains("over the limit of 1048576") && m.contains("--max-memory"),
            "{m}"
        );
        // Within the limit, a file far too short is TooShort, not an allocation of its claim.
        let big = limited(1 << 40);
        assert!(err_with(&p, &big).contains("data too short"));
        let z = zip_of(&[("arr_0.npy", &b)], CompressionMethod::Deflated);
        let p = write(d.path(), "big.npz", &z);
        let m = err_with(&p, &small);
        assert!(
            m.contains("(member arr_0.npy)") && m.contains("--max-memory"),
            "{m}"
        );
    }

    #[test]
    fn bad_npz_files_are_clear_errors() {
        let d = tempfile::tempdir().unwrap();
        let ok = typed("i2", false).1;
        let a = npy(1, &dict("<i2", false, "(5, 4, 3)"), &ok);
        let empty = zip_of(&[], CompressionMethod::Stored);
        let dirs_only = {
            let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
            w.add_directory("d/", SimpleFileOptions::default()).unwrap();
            w.finish().unwrap().into_inner()
        };
        let deflated = zip_of(&[("arr_0.npy", &a)], CompressionMethod::Deflated);
        let stored = zip_of(&[("arr_0.npy", &a)], CompressionMethod::Stored);
        // Corrupt the end of the deflate stream (the samples; the central directory follows).
        let mut corrupt = deflated.clone();
        let cd = corrupt.windows(4).position(|w| w == b"PK\x01\x02").unwrap();
        for b in &mut corrupt[cd - 12..cd - 2] {
            *b ^= 0x5a;
        }
        // Flip a data byte of a stored member: the CRC catches it.
        let mut bad_crc = stored.clone();
        let at = bad_crc.len() / 2;
        bad_crc[at] ^= 1;
        let short = zip_of(
            &[("arr_0.npy", &a[..a.len() - 2])],
            CompressionMethod::Deflated,
        );
        let mut long = a.clone();
        long.push(0);
        let long = zip_of(&[("arr_0.npy", &long)], CompressionMethod::Stored);
        let inner_bad = zip_of(
            &[("arr_0.npy", b"not an array")],
            CompressionMethod::Deflated,
        );
        let cases: Vec<(Vec<u8>, &str)> = vec![
            (empty, "holds no array"),
            (dirs_only, "holds no array"),
            (b"PK\x03\x04 garbage".to_vec(), "not a valid zip file"),
            (
                deflated[..deflated.len() - 30].to_vec(),
                "not a valid zip file",
            ),
            (
                b"hello".to_vec(),
                "not a .npz file: a zip archive starts with \"PK\"",
            ),
            (vec![], "not a .npz file"),
            (
                corrupt,
                "(member arr_0.npy): cannot read: the zip member's deflate stream is corrupt",
            ),
            (
                bad_crc,
                "(member arr_0.npy): cannot read: the zip member's data is corrupt",
            ),
            (short, "(member arr_0.npy): data too short"),
            (long, "(member arr_0.npy): data too long"),
            (
                inner_bad,
                "(member arr_0.npy): start of file: not a .npy file",
            ),
        ];
        for (i, (bytes, want)) in cases.iter().enumerate() {
            let p = write(d.path(), &format!("bad{i}.npz"), bytes);
            let m = err(&p);
            assert!(m.contains(want), "case {i}: want '{want}': {m}");
        }
        // A compression method bravais does not read (bzip2 = 12), patched into the headers.
        let mut m12 = stored.clone();
        for sig in [&b"PK\x03\x04"[..], &b"PK\x01\x02"[..]] {
            let at = m12.windows(4).position(|w| w == sig).unwrap();
            let off = if sig[2] == 3 { 8 } else { 10 };
            m12[at + off] = 12;
        }
        let p = write(d.path(), "bzip2.npz", &m12);
        let m = err(&p);
        assert!(m.contains("unsupported") && m.contains("np.savez"), "{m}");
    }

    #[test]
    fn stent_reads_as_documented() {
        let p = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/data/stent/stent.npz"
        ));
        if !p.exists() {
            eprintln!(
                "stent_reads_as_documented: skipped, {} is absent",
                p.display()
            );
            return;
        }
        let v = read(p, &ReadOptions::default()).unwrap();
        assert_eq!(v.dims, [128, 128, 256]);
        assert_eq!(v.samples.voxel_type(), VoxelType::I16);
        let s = values(&v.samples);
        let (lo, hi) = s
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        assert_eq!((lo, hi), (0.0, 2000.0));
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600), magic in any::<bool>()) {
            let mut b = if magic { b"\x93NUMPY\x01\x00".to_vec() } else { Vec::new() };
            b.extend(bytes);
            let _ = read_npy(&b[..], "random.npy", b.len() as u64, false, &ReadOptions::default());
            let _ = read_npz(Cursor::new(&b), "random.npz", b.len() as u64, &ReadOptions::default());
        }

        #[test]
        fn mutated_headers_never_panic(
            edits in proptest::collection::vec((0usize..128, any::<u8>()), 1..8),
            major in 1u8..4,
            extra in 0usize..21,
        ) {
            let (_, data, _) = typed("i2", false);
            let mut b = npy(major, &dict("<i2", false, "(5, 4, 3)"), &data[..100 + extra]);
            for (pos, byte) in edits {
                b[pos] = byte;
            }
            let _ = read_npy(&b[..], "mutated.npy", b.len() as u64, false, &ReadOptions::default());
        }

        #[test]
        fn mutated_npz_never_panic(
            edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
            deflate in any::<bool>(),
        ) {
            let (_, data, _) = typed("u1", false);
            let a = npy(1, &dict("|u1", false, "(5, 4, 3)"), &data);
            let method = if deflate { CompressionMethod::Deflated } else { CompressionMethod::Stored };
            let mut z = zip_of(&[("arr_0.npy", &a)], method);
            for (pos, byte) in edits {
                let i = pos.index(z.len());
                z[i] = byte;
            }
            let _ = read_npz(Cursor::new(&z), "mutated.npz", z.len() as u64, &ReadOptions::default());
        }
    }
}
