//! Voxel decoding and size checks shared by every reader.
//!
//! Each reader parses its own header, then hands the element type, byte order and sizes to the
//! helpers here: [`check_size`] refuses a declared size over the index limit ([`MAX_SAMPLES`])
//! or over the memory limit ([`ReadOptions::max_bytes`]) *before* anything is allocated;
//! [`read_exact_stream`] reads exactly the payload (growing its buffer only with bytes actually
//! read, so a lying header cannot make it allocate) and checks that nothing follows; [`decode`]
//! turns the bytes into [`RawSamples`] in either byte order.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

use super::{IoError, MAX_SAMPLES, ReadOptions};
use crate::volume::RawSamples;

/// Sample element types as they occur in files (64-bit integers are converted to `f64`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Elem {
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
    /// Bytes per element in the file.
    pub fn size(self) -> usize {
        match self {
            Elem::U8 | Elem::I8 => 1,
            Elem::U16 | Elem::I16 => 2,
            Elem::U32 | Elem::I32 | Elem::F32 => 4,
            Elem::U64 | Elem::I64 | Elem::F64 => 8,
        }
    }

    /// The short name (`u8`, `i16`, `f32`, …) used in messages and on the command line.
    pub fn name(self) -> &'static str {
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

/// Reads into `buf` until it is full or the stream ends; returns the bytes read (fewer than
/// `buf.len()` only at the end of the stream).
pub(crate) fn read_full<R: Read>(r: &mut R, buf: &mut [u8]) -> io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}

/// Reads exactly `need` bytes from a decompressing reader, then checks that the stream ends.
/// `cap_hint` bounds the initial allocation (the buffer grows only with bytes actually read).
pub(crate) fn read_exact_stream<R: Read>(
    r: R,
    need: u64,
    cap_hint: u64,
    file: &str,
    what: &str,
    gzip: bool,
) -> Result<Vec<u8>, IoError> {
    read_frame_stream(r, need, (0, 1), cap_hint, file, what, gzip)
}

/// Reads frame `frame` of `frames` consecutive frames of `frame_bytes` bytes each from a
/// decompressing reader: the frames before it are skipped without being kept, the frame is
/// read, and the frames after it are read through to check that the stream holds exactly
/// `frames · frame_bytes` bytes (sizes in errors are those of the whole stream). Only one
/// frame is ever in memory. `cap_hint` bounds the initial allocation.
pub(crate) fn read_frame_stream<R: Read>(
    mut r: R,
    frame_bytes: u64,
    (frame, frames): (u64, u64),
    cap_hint: u64,
    file: &str,
    what: &str,
    gzip: bool,
) -> Result<Vec<u8>, IoError> {
    let err = |source| IoError::stream(file, gzip, source);
    let total = frame_bytes.saturating_mul(frames);
    let short = |got: u64| IoError::TooShort {
        file: file.to_string(),
        what: what.to_string(),
        expected: total,
        got,
    };
    let before = frame_bytes.saturating_mul(frame);
    let skipped = io::copy(&mut (&mut r).take(before), &mut io::sink()).map_err(err)?;
    if skipped < before {
        return Err(short(skipped));
    }
    let cap = frame_bytes.min(cap_hint).min(MAX_SAMPLES * 8);
    let mut buf = Vec::with_capacity(usize::try_from(cap).unwrap_or(0));
    (&mut r)
        .take(frame_bytes)
        .read_to_end(&mut buf)
        .map_err(err)?;
    let got = before + buf.len() as u64;
    if (buf.len() as u64) < frame_bytes {
        return Err(short(got));
    }
    let rest = io::copy(&mut r, &mut io::sink()).map_err(err)?;
    let got = got.saturating_add(rest);
    if got < total {
        return Err(short(got));
    }
    if got > total {
        return Err(IoError::TooLong {
            file: file.to_string(),
            what: what.to_string(),
            expected: total,
            got,
        });
    }
    Ok(buf)
}

/// What kind of thing `path` is when it is neither a regular file nor a folder (a FIFO, a
/// socket, a device), from its metadata (which never blocks); `None` for a regular file, a
/// folder, or a path that does not exist (opening it reports that).
pub fn special_kind(path: &Path) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    let t = std::fs::metadata(path).ok()?.file_type();
    if t.is_file() || t.is_dir() {
        None
    } else if t.is_fifo() {
        Some("a FIFO (named pipe)")
    } else if t.is_socket() {
        Some("a socket")
    } else if t.is_block_device() || t.is_char_device() {
        Some("a device")
    } else {
        Some("not a file")
    }
}

/// Refuses `path` (named `shown`) when it is a FIFO, socket or device
/// ([`IoError::NotRegular`]): opening a FIFO blocks until a writer comes, a device may never
/// end. Every reader checks before it opens.
pub fn regular(path: &Path, shown: &str) -> Result<(), IoError> {
    match special_kind(path) {
        Some(kind) => Err(IoError::NotRegular {
            file: shown.to_string(),
            kind,
        }),
        None => Ok(()),
    }
}

/// Opens `path` (named `shown` in messages: the path, or a data file with its header) and
/// returns it with its length; a FIFO or device is refused first ([`regular`]).
pub(crate) fn open_sized(path: &Path, shown: &str) -> Result<(File, u64), IoError> {
    regular(path, shown)?;
    let f = File::open(path).map_err(|source| IoError::Open {
        file: shown.to_string(),
        source,
    })?;
    let len = f
        .metadata()
        .map_err(|source| IoError::Read {
            file: shown.to_string(),
            source,
        })?
        .len();
    Ok((f, len))
}

/// Checks that `got` bytes of `file` are the `expected` bytes of `what`: fewer are
/// [`IoError::TooShort`], more [`IoError::TooLong`].
pub(crate) fn check_length(
    file: &str,
    what: String,
    expected: u64,
    got: u64,
) -> Result<(), IoError> {
    if got < expected {
        return Err(IoError::TooShort {
            file: file.to_string(),
            what,
            expected,
            got,
        });
    }
    if got > expected {
        return Err(IoError::TooLong {
            file: file.to_string(),
            what,
            expected,
            got,
        });
    }
    Ok(())
}

/// Where the last `need` of `avail` bytes of `file` start (NRRD's `byte skip: -1`, MetaImage's
/// `HeaderSize = -1`: the data are the end of the file, after a header of unknown size).
pub(crate) fn last_bytes(file: &str, what: &str, need: u64, avail: u64) -> Result<u64, IoError> {
    if avail < need {
        return Err(IoError::TooShort {
            file: file.to_string(),
            what: what.to_string(),
            expected: need,
            got: avail,
        });
    }
    Ok(avail - need)
}

/// Reads the next `need` bytes of `file`, which the caller has checked the file holds (so the
/// allocation is bounded by the file's size).
pub(crate) fn read_bytes<R: Read>(r: &mut R, need: u64, file: &str) -> Result<Vec<u8>, IoError> {
    let mut buf = vec![0u8; need as usize];
    r.read_exact(&mut buf).map_err(|source| IoError::Read {
        file: file.to_string(),
        source,
    })?;
    Ok(buf)
}

/// A size error of a payload that follows `skip` bytes of its file (a header, an offset) made
/// into one for the whole file: sizes count the skipped bytes too and `what` names both.
/// Other errors pass unchanged.
pub(crate) fn past_header(e: IoError, skip: u64, what: &str) -> IoError {
    match e {
        IoError::TooShort {
            file,
            expected,
            got,
            ..
        } => IoError::TooShort {
            file,
            what: what.to_string(),
            expected: expected + skip,
            got: got + skip,
        },
        IoError::TooLong {
            file,
            expected,
            got,
            ..
        } => IoError::TooLong {
            file,
            what: what.to_string(),
            expected: expected + skip,
            got: got.saturating_add(skip),
        },
        e => e,
    }
}

/// Largest expansion factor of deflate (about 1032:1); bounds what a gzip file can hold.
pub(crate) const MAX_DEFLATE_RATIO: u64 = 1032;

impl Elem {
    /// Bytes per sample once decoded ([`RawSamples`] holds 64-bit integers as `f64`).
    pub fn decoded_size(self) -> usize {
        self.size()
    }

    /// Parses the short names `u8 i8 u16 i16 u32 i32 u64 i64 f32 f64` (also `uint8`, `int16`,
    /// `float32`, `float`, `double`, … as numpy and most tools spell them).
    pub fn parse(s: &str) -> Option<Elem> {
        Some(match s.to_ascii_lowercase().as_str() {
            "u8" | "uint8" | "uchar" => Elem::U8,
            "i8" | "int8" | "char" => Elem::I8,
            "u16" | "uint16" | "ushort" => Elem::U16,
            "i16" | "int16" | "short" => Elem::I16,
            "u32" | "uint32" | "uint" => Elem::U32,
            "i32" | "int32" | "int" => Elem::I32,
            "u64" | "uint64" => Elem::U64,
            "i64" | "int64" => Elem::I64,
            "f32" | "float32" | "float" => Elem::F32,
            "f64" | "float64" | "double" => Elem::F64,
            _ => return None,
        })
    }
}

/// Checks a declared array before anything is allocated: the sample count must fit the index
/// limit ([`MAX_SAMPLES`]) and `count × decoded size` the memory limit of `opts`. Returns the
/// sample count. `hint` says what to do when the volume is too large.
pub(crate) fn check_size(
    file: &Path,
    sizes: &[u64],
    elem: Elem,
    opts: &ReadOptions,
    hint: &str,
) -> Result<u64, IoError> {
    let count = sample_count(file, sizes, hint)?;
    let need = count.saturating_mul(elem.decoded_size() as u64);
    if need > opts.max_bytes {
        return Err(IoError::MemoryLimit {
            file: file.display().to_string(),
            what: describe(sizes, elem),
            need,
            limit: opts.max_bytes,
        });
    }
    Ok(count)
}

/// A [`IoError::Malformed`] for `file`: what is wrong (`reason`) and where (`place`).
pub(crate) fn malformed(
    file: &str,
    place: impl Into<String>,
    reason: impl Into<String>,
) -> IoError {
    IoError::Malformed {
        file: file.to_string(),
        place: place.into(),
        reason: reason.into(),
    }
}

/// A [`IoError::Unsupported`] for `file`: the feature bravais does not read, and what to do.
pub(crate) fn unsupported(
    file: &str,
    feature: impl Into<String>,
    hint: impl Into<String>,
) -> IoError {
    IoError::Unsupported {
        file: file.to_string(),
        feature: feature.into(),
        hint: hint.into(),
    }
}

/// A short, printable excerpt of a header line for messages.
pub(crate) fn excerpt(s: &str) -> String {
    let t: String = s.chars().take(60).collect();
    if t.len() < s.len() {
        format!("{t:?}…")
    } else {
        format!("{t:?}")
    }
}

/// Expands a printf-style file name with one integer conversion (`%d`, `%03d`, `%i`, `%u`).
pub(crate) fn printf_name(fmt: &str, n: i64) -> Result<String, String> {
    let mut out = String::new();
    let mut chars = fmt.chars().peekable();
    let mut conversions = 0;
    while let Some(c) = chars.next() {
        if c != '%' {
            out.push(c);
            continue;
        }
        if chars.peek() == Some(&'%') {
            chars.next();
            out.push('%');
            continue;
        }
        let (mut zero, mut left) = (false, false);
        while let Some(&f) = chars.peek() {
            match f {
                '0' => zero = true,
                '-' => left = true,
                '+' | ' ' => {}
                _ => break,
            }
            chars.next();
        }
        let mut width = 0usize;
        while let Some(d) = chars.peek().and_then(|c| c.to_digit(10)) {
            width = width.saturating_mul(10).saturating_add(d as usize).min(64);
            chars.next();
        }
        while matches!(chars.peek(), Some('l' | 'h')) {
            chars.next();
        }
        match chars.next() {
            Some('d' | 'i' | 'u') => {}
            other => {
                return Err(format!(
                    "the file name format has an unsupported conversion '%{}' (use %d, e.g. %03d)",
                    other.map(String::from).unwrap_or_default()
                ));
            }
        }
        conversions += 1;
        let digits = n.unsigned_abs().to_string();
        let sign = if n < 0 { "-" } else { "" };
        let len = sign.len() + digits.len();
        let pad = width.saturating_sub(len);
        if left {
            out.push_str(sign);
            out.push_str(&digits);
            out.extend(std::iter::repeat_n(' ', pad));
        } else if zero {
            out.push_str(sign);
            out.extend(std::iter::repeat_n('0', pad));
            out.push_str(&digits);
        } else {
            out.extend(std::iter::repeat_n(' ', pad));
            out.push_str(sign);
            out.push_str(&digits);
        }
    }
    if conversions != 1 {
        return Err(format!(
            "the file name format must hold exactly one integer conversion like %d, it holds {conversions}"
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn printf_names() {
        assert_eq!(printf_name("q.%d", 7).unwrap(), "q.7");
        assert_eq!(printf_name("q%03d.raw", 7).unwrap(), "q007.raw");
        assert_eq!(printf_name("q%3d", -7).unwrap(), "q -7");
        assert_eq!(printf_name("q%-3d|", 7).unwrap(), "q7  |");
        assert_eq!(printf_name("100%%_%i", 2).unwrap(), "100%_2");
        assert!(printf_name("none", 2).is_err());
        assert!(printf_name("%d%d", 2).is_err());
        assert!(printf_name("%", 2).is_err());
        assert_eq!(printf_name("a%-4db", 7).unwrap(), "a7   b");
        assert_eq!(printf_name("a%4d%%", -7).unwrap(), "a  -7%");
        assert!(printf_name("a%d%d", 1).is_err());
    }

    #[test]
    fn absurd_sizes_are_refused() {
        let p = Path::new("h.nhdr");
        assert!(sample_count(p, &[1 << 40, 1 << 40, 1 << 40], "x").is_err());
        assert!(sample_count(p, &[2048, 2048, 1024], "x").is_err());
        assert_eq!(sample_count(p, &[2, 3, 4], "x").unwrap(), 24);
    }

    #[test]
    fn memory_limit_is_checked_before_reading() {
        let p = Path::new("h.nhdr");
        let opts = ReadOptions {
            max_bytes: 1000,
            raw: None,
            non_finite: Default::default(),
            frame: None,
            series: None,
            acquisition: None,
            level: None,
        };
        assert_eq!(
            check_size(p, &[10, 10, 10], Elem::U8, &opts, "x").unwrap(),
            1000
        );
        let e = check_size(p, &[10, 10, 10], Elem::U16, &opts, "x").unwrap_err();
        assert!(
            matches!(
                e,
                IoError::MemoryLimit {
                    need: 2000,
                    limit: 1000,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("--max-memory"), "{e}");
    }
}
