//! MetaImage reader (ITK's MetaIO format): `.mhd` headers with detached data and `.mha` files
//! with the data attached.
//!
//! What is read, and how (keys are case-sensitive in the MetaIO specification; bravais accepts
//! them in any case):
//!
//! * Header: `Key = Value` lines up to and including `ElementDataFile`, which must be the last
//!   field. Empty lines are skipped. A key given twice must have the same value both times
//!   (the same holds for the aliases below). Keys bravais does not use (`Comment`,
//!   `TransformType`, `CenterOfRotation`, `ElementMin`, `Modality`, `DistanceUnits`, …) are
//!   skipped. `AnatomicalOrientation` places nothing (the axes come from `TransformMatrix`
//!   alone, as ITK does), but it or a `TransformMatrix` marks the world as ITK's patient LPS+,
//!   which the reader turns into bravais' RAS+ ([`frame::Space`]); a header with neither stays
//!   in index space.
//! * `ObjectType` must be `Image` when given. `NDims` must be 3, or 4 with a last `DimSize` of 1
//!   (that axis is dropped); 2D images are refused. `ElementNumberOfChannels` must be 1.
//! * `ElementType`: `MET_UCHAR`, `MET_CHAR`, `MET_USHORT`, `MET_SHORT`, `MET_UINT`, `MET_INT`,
//!   `MET_ULONG`/`MET_LONG` (4 bytes in MetaIO), `MET_ULONG_LONG`/`MET_LONG_LONG` (converted to
//!   `f64`), `MET_FLOAT`, `MET_DOUBLE`. Array and matrix element types are refused.
//! * Byte order: `BinaryDataByteOrderMSB` or its older name `ElementByteOrderMSB` (`True`:
//!   big-endian; default little-endian). `BinaryData = False` (text samples) is refused.
//! * Geometry: spacing is `ElementSpacing`, or `ElementSize` when no spacing is given, else 1 (a
//!   negative spacing is read as its magnitude along the flipped axis direction). The origin is
//!   `Offset` (aliases `Origin`, `Position`), default 0. The axis directions are
//!   `TransformMatrix` (aliases `Rotation`, `Orientation`), `NDims²` numbers in ITK's order:
//!   the `i`-th group of `NDims` numbers is the world direction of file axis `i` (ITK's
//!   `MetaImageIO` passes `TransformMatrix[i·NDims + j]` as component `j` of axis `i`, i.e. the
//!   matrix as written is the transpose of ITK's direction matrix, whose columns are the axes).
//!   Each direction is scaled to unit length; degenerate directions are an error.
//! * Data location, `ElementDataFile`: `LOCAL` (right after the header line), one file name
//!   (relative names are relative to the header's folder), `LIST [subdim]` with one file name per
//!   following line, or ITK's printf form `name%03d.raw min max step [subdim]`. Each listed file
//!   holds `DimSize[0]·…·DimSize[subdim−1]` samples; `subdim` defaults to `NDims − 1` (one slice
//!   per file).
//! * `HeaderSize = n` skips `n` bytes at the start of each data file (for `LOCAL` data it is, as
//!   in MetaIO, an absolute offset in the `.mha`); `HeaderSize = -1` means the data are the
//!   last bytes of the file (uncompressed data only).
//! * `CompressedData = True`: each data file holds one zlib stream (a gzip stream is accepted
//!   too, as MetaIO does), decompressed while it is read. `CompressedDataSize` (optional) is the
//!   compressed size of a single data file; with several files each file is one whole stream.

use std::fs::File;
use std::io::{self, BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use flate2::read::{MultiGzDecoder, ZlibDecoder};

use super::decode::{check_length, excerpt, last_bytes, malformed, open_sized, unsupported};
use super::header::{DataFiles, Field, HeaderLines};
use super::{
    Elem, Geometry, IoError, MAX_DEFLATE_RATIO, RawVolume, ReadOptions, Space, check_size, decode,
    describe, read_exact_stream,
};
use crate::volume::frame::{self, IDENTITY};

/// Longest header bravais reads (a `LIST` of many file names stays far below this).
const MAX_HEADER_BYTES: u64 = 16 << 20;

/// Longest header line.
const MAX_LINE: u64 = 64 << 10;

/// The hint for features that ITK converts away.
const CONVERT_HINT: &str = "convert the image, e.g. with SimpleITK: \
    sitk.WriteImage(sitk.ReadImage('IN.mhd'), 'OUT.mha')";

/// The canonical key of a header key, `None` for keys bravais skips.
fn canonical(name: &str) -> Option<&'static str> {
    Some(match name.to_ascii_lowercase().as_str() {
        "objecttype" => "objecttype",
        "ndims" => "ndims",
        "dimsize" => "dimsize",
        "elementtype" => "elementtype",
        "elementspacing" => "elementspacing",
        "elementsize" => "elementsize",
        "offset" | "origin" | "position" => "offset",
        "transformmatrix" | "rotation" | "orientation" => "transformmatrix",
        "binarydata" => "binarydata",
        "binarydatabyteordermsb" | "elementbyteordermsb" => "msb",
        "compresseddata" => "compresseddata",
        "compresseddatasize" => "compresseddatasize",
        "headersize" => "headersize",
        "elementnumberofchannels" => "elementnumberofchannels",
        "elementdatafile" => "elementdatafile",
        _ => return None,
    })
}

/// The parsed header: fields, `LIST` names and the offset just after the `ElementDataFile` line.
struct Header {
    fields: Vec<Field>,
    list: Vec<String>,
    data_offset: u64,
}

/// Reads a MetaImage file (`.mhd` with detached data, or `.mha`).
pub fn read(path: &Path, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    let file = path.display().to_string();
    let f = File::open(path).map_err(|source| IoError::Open {
        file: file.clone(),
        source,
    })?;
    let header = read_header(&mut BufReader::new(f), &file)?;
    Parser {
        path,
        file: &file,
        h: header,
        opts,
    }
    .finish()
}

fn read_header<R: BufRead>(r: &mut R, file: &str) -> Result<Header, IoError> {
    let too_long = format!("the header is longer than {MAX_HEADER_BYTES} bytes");
    let mut lines = HeaderLines::new(
        r,
        file,
        MAX_HEADER_BYTES,
        &too_long,
        Some((MAX_LINE, "a MetaImage header")),
    );

    let mut fields: Vec<Field> = Vec::new();
    loop {
        let Some(line) = lines.next_line()? else {
            let line_no = lines.line_no();
            return Err(malformed(
                file,
                "header",
                if line_no == 0 {
                    "the file is empty; a MetaImage header starts with lines like 'ObjectType = Image'"
                        .to_string()
                } else {
                    "'ElementDataFile' is missing (it must be the last header line)".to_string()
                },
            ));
        };
        let line_no = lines.line_no();
        if line.trim().is_empty() {
            continue;
        }
        let Some(eq) = line.find('=') else {
            let reason = if fields.is_empty() {
                format!(
                    "not a MetaImage header: expected 'Key = Value' lines like 'ObjectType = Image', found {}",
                    excerpt(&line)
                )
            } else {
                format!("expected 'Key = Value', found {}", excerpt(&line))
            };
            return Err(malformed(file, format!("line {line_no}"), reason));
        };
        let name = line[..eq].trim().to_string();
        let value = line[eq + 1..].trim().to_string();
        let Some(key) = canonical(&name) else {
            continue;
        };
        if let Some(prev) = fields.iter().find(|f| f.key == key) {
            if !prev.value.eq_ignore_ascii_case(&value) {
                return Err(malformed(
                    file,
                    format!("line {line_no}"),
                    format!(
                        "'{name} = {value}' contradicts '{} = {}' on line {}",
                        prev.name, prev.value, prev.line
                    ),
                ));
            }
            continue;
        }
        let last = key == "elementdatafile";
        fields.push(Field {
            line: line_no,
            key: key.to_string(),
            name,
            value,
        });
        if last {
            break;
        }
    }
    let data_offset = lines.consumed();
    let mut list = Vec::new();
    let is_list = fields
        .last()
        .and_then(|f| f.value.split_whitespace().next())
        .is_some_and(|t| t.eq_ignore_ascii_case("list"));
    if is_list {
        while let Some(line) = lines.next_line()? {
            let name = line.trim();
            if !name.is_empty() {
                list.push(name.to_string());
            }
        }
    }
    Ok(Header {
        fields,
        list,
        data_offset,
    })
}

/// The element type of an `ElementType` value; `Err` for types bravais cannot read.
fn parse_type(v: &str) -> Result<Option<Elem>, ()> {
    Ok(Some(match v.to_ascii_uppercase().as_str() {
        "MET_UCHAR" => Elem::U8,
        "MET_CHAR" => Elem::I8,
        "MET_USHORT" => Elem::U16,
        "MET_SHORT" => Elem::I16,
        "MET_UINT" | "MET_ULONG" => Elem::U32,
        "MET_INT" | "MET_LONG" => Elem::I32,
        "MET_ULONG_LONG" => Elem::U64,
        "MET_LONG_LONG" => Elem::I64,
        "MET_FLOAT" => Elem::F32,
        "MET_DOUBLE" => Elem::F64,
        t if t.ends_with("_ARRAY") || t == "MET_FLOAT_MATRIX" || t == "MET_STRING" => {
            return Err(());
        }
        _ => return Ok(None),
    }))
}

/// Where the data bytes are.
enum Data {
    /// In the header file, after the header.
    Local,
    /// Data files, each holding `sizes[0..subdim]` samples.
    Files { paths: Vec<PathBuf>, subdim: usize },
}

struct Parser<'a> {
    path: &'a Path,
    file: &'a str,
    h: Header,
    opts: &'a ReadOptions,
}

impl Parser<'_> {
    fn get(&self, key: &str) -> Option<&Field> {
        self.h.fields.iter().find(|f| f.key == key)
    }

    fn bad(&self, f: &Field, reason: impl Into<String>) -> IoError {
        f.bad(self.file, reason)
    }

    fn missing(&self, what: &str) -> IoError {
        malformed(self.file, "header", format!("'{what}' is missing"))
    }

    /// A `True`/`False` field (default `default`).
    fn flag(&self, key: &str, default: bool) -> Result<bool, IoError> {
        match self.get(key) {
            None => Ok(default),
            Some(f) => match f.value.to_ascii_lowercase().as_str() {
                "true" | "1" => Ok(true),
                "false" | "0" => Ok(false),
                v => Err(self.bad(f, format!("is '{v}', neither True nor False"))),
            },
        }
    }

    /// `n` finite numbers.
    fn numbers(&self, f: &Field, n: usize) -> Result<Vec<f64>, IoError> {
        f.numbers(self.file, &f.value, n)
    }

    fn finish(self) -> Result<RawVolume, IoError> {
        let file = self.file;
        if let Some(f) = self.get("objecttype")
            && !f.value.eq_ignore_ascii_case("image")
        {
            return Err(unsupported(
                file,
                format!("'ObjectType = {}'", f.value),
                "bravais reads MetaImage images ('ObjectType = Image')",
            ));
        }
        // NDims and DimSize
        let nf = self.get("ndims").ok_or_else(|| self.missing("NDims"))?;
        let ndims: usize = nf
            .value
            .parse()
            .map_err(|_| self.bad(nf, format!("is '{}', not a positive integer", nf.value)))?;
        if ndims != 3 && ndims != 4 {
            return Err(unsupported(
                file,
                format!("a {ndims}D image ('NDims = {ndims}')"),
                "bravais renders 3D volumes; give a MetaImage with 'NDims = 3'",
            ));
        }
        let sf = self.get("dimsize").ok_or_else(|| self.missing("DimSize"))?;
        let toks: Vec<&str> = sf.value.split_whitespace().collect();
        if toks.len() != ndims {
            return Err(self.bad(
                sf,
                format!("has {} entries but 'NDims' is {ndims}", toks.len()),
            ));
        }
        let sizes = toks
            .iter()
            .enumerate()
            .map(|(i, t)| match t.parse::<u64>() {
                Ok(v) if v > 0 => Ok(v),
                _ => Err(self.bad(
                    sf,
                    format!("entry {} ({}) is not a positive integer", i + 1, excerpt(t)),
                )),
            })
            .collect::<Result<Vec<u64>, IoError>>()?;
        if ndims == 4 && sizes[3] != 1 {
            return Err(unsupported(
                file,
                format!("a 4D image with sizes {} (several volumes)", sf.value),
                "bravais reads one 3D volume; the 4th size must be 1 (extract one volume, e.g. \
                 with SimpleITK's image[:, :, :, t])",
            ));
        }
        if let Some(f) = self.get("elementnumberofchannels") {
            match f.value.parse::<u64>() {
                Ok(1) => {}
                Ok(n) => {
                    return Err(unsupported(
                        file,
                        format!("{n} channels per voxel ('ElementNumberOfChannels = {n}')"),
                        "bravais reads one value per voxel; extract one channel, e.g. with \
                         SimpleITK's VectorIndexSelectionCast",
                    ));
                }
                Err(_) => {
                    return Err(self.bad(f, format!("is '{}', not a positive integer", f.value)));
                }
            }
        }
        // ElementType
        let tf = self
            .get("elementtype")
            .ok_or_else(|| self.missing("ElementType"))?;
        let elem = match parse_type(&tf.value) {
            Ok(Some(e)) => e,
            Ok(None) => {
                return Err(self.bad(
                    tf,
                    format!(
                        "names an unknown type '{}' (expected MET_UCHAR, MET_CHAR, MET_USHORT, \
                         MET_SHORT, MET_UINT, MET_INT, MET_FLOAT or MET_DOUBLE)",
                        tf.value
                    ),
                ));
            }
            Err(()) => {
                return Err(unsupported(
                    file,
                    format!("'ElementType = {}'", tf.value),
                    "bravais needs one scalar per voxel",
                ));
            }
        };
        let count = check_size(
            self.path,
            &sizes,
            elem,
            self.opts,
            "crop or downsample the volume (e.g. SimpleITK's Shrink or an index slice)",
        )?;

        if !self.flag("binarydata", true)? {
            return Err(unsupported(
                file,
                "'BinaryData = False' (samples stored as text)",
                CONVERT_HINT,
            ));
        }
        let big_endian = self.flag("msb", false)?;
        let compressed = self.flag("compresseddata", false)?;
        let compressed_size = match self.get("compresseddatasize") {
            None => None,
            Some(f) => Some(
                f.value
                    .parse::<u64>()
                    .map_err(|_| self.bad(f, format!("is '{}', not a byte count", f.value)))?,
            ),
        };
        let header_size = match self.get("headersize") {
            None => 0,
            Some(f) => match f.value.parse::<i64>() {
                Ok(v) if v >= -1 => v,
                _ => {
                    return Err(self.bad(
                        f,
                        format!("is '{}'; it must be -1 or a byte count", f.value),
                    ));
                }
            },
        };
        if header_size == -1 && compressed {
            return Err(unsupported(
                file,
                "'HeaderSize = -1' with compressed data",
                "give the actual header size of the data file",
            ));
        }

        let geometry = self.geometry(ndims)?;
        let data = self.data_files(ndims, &sizes)?;
        let what = describe(&sizes[..3], elem);
        let src = Source {
            compressed,
            compressed_size,
            header_size,
        };
        let need = count * elem.size() as u64; // count ≤ 2^31: no overflow
        let mut bytes = Vec::new();
        match data {
            Data::Local => {
                let start = if header_size > 0 {
                    header_size as u64
                } else {
                    self.h.data_offset
                };
                src.read_into(&mut bytes, self.path, file, start, need, &what)?;
            }
            Data::Files { paths, subdim } => {
                let per: u64 = sizes[..subdim].iter().product();
                let what = if paths.len() > 1 {
                    format!(
                        "one of {} files, each of {}",
                        paths.len(),
                        describe(&sizes[..subdim], elem)
                    )
                } else {
                    what
                };
                let src = Source {
                    compressed_size: if paths.len() > 1 {
                        None
                    } else {
                        compressed_size
                    },
                    ..src
                };
                let start = header_size.max(0) as u64;
                for p in &paths {
                    let shown = format!("{} (data file of {file})", p.display());
                    src.read_into(
                        &mut bytes,
                        p,
                        &shown,
                        start,
                        per * elem.size() as u64,
                        &what,
                    )?;
                }
            }
        }
        let samples = decode(&bytes, elem, big_endian);
        // MetaImage's physical space is ITK's, patient LPS+; bravais' patient frame is RAS+
        // (`frame::Space`). A header with neither a TransformMatrix nor an AnatomicalOrientation
        // places nothing anatomically and stays in index space.
        let (spacing, origin, direction) = geometry;
        let oriented = ["transformmatrix", "anatomicalorientation"]
            .iter()
            .any(|k| self.get(k).is_some());
        let (origin, direction, space) = if oriented {
            let lps = frame::signs_to_ras("LPS").expect("known code");
            let (o, d) = frame::to_ras(lps, origin, direction);
            (
                o,
                d,
                Space::Patient {
                    from: "MetaImage (ITK patient LPS)",
                },
            )
        } else {
            (origin, direction, Space::Index)
        };
        Ok(RawVolume {
            space,
            ..RawVolume::placed(
                [sizes[0], sizes[1], sizes[2]],
                (spacing, origin, direction),
                samples,
            )
        })
    }

    /// Spacing, origin and axis directions of the first three axes.
    fn geometry(&self, ndims: usize) -> Result<Geometry, IoError> {
        let mut spacing = [1.0; 3];
        if let Some(f) = self
            .get("elementspacing")
            .or_else(|| self.get("elementsize"))
        {
            let v = self.numbers(f, ndims)?;
            for (k, s) in spacing.iter_mut().enumerate() {
                if v[k] == 0.0 {
                    return Err(self.bad(
                        f,
                        format!("value {} is 0; a spacing must be non-zero", k + 1),
                    ));
                }
                *s = v[k];
            }
        }
        let mut origin = [0.0; 3];
        if let Some(f) = self.get("offset") {
            let v = self.numbers(f, ndims)?;
            origin.copy_from_slice(&v[..3]);
        }
        let mut direction = IDENTITY;
        if let Some(f) = self.get("transformmatrix") {
            let v = self.numbers(f, ndims * ndims)?;
            for (a, row) in direction.iter_mut().enumerate() {
                for (c, x) in row.iter_mut().enumerate() {
                    *x = v[a * ndims + c];
                }
            }
            frame::validate(&direction).map_err(|e| self.bad(f, format!("is degenerate: {e}")))?;
            for row in direction.iter_mut() {
                let n = row.iter().map(|x| x * x).sum::<f64>().sqrt();
                for x in row.iter_mut() {
                    *x /= n;
                }
            }
        }
        for (s, row) in spacing.iter_mut().zip(direction.iter_mut()) {
            if *s < 0.0 {
                *s = -*s;
                *row = row.map(|x| -x);
            }
        }
        Ok((spacing, origin, direction))
    }

    /// Resolves `ElementDataFile`.
    fn data_files(&self, ndims: usize, sizes: &[u64]) -> Result<Data, IoError> {
        let f = self
            .get("elementdatafile")
            .ok_or_else(|| self.missing("ElementDataFile"))?;
        let dir = self.path.parent().unwrap_or(Path::new(""));
        let toks: Vec<&str> = f.value.split_whitespace().collect();
        let files = DataFiles {
            file: self.file,
            field: f,
            dir,
            sizes,
            subdim_word: "file dimension",
            sizes_need: "DimSize needs",
            split_slowest: false,
        };
        match toks.first() {
            None => return Err(self.bad(f, "gives no file name")),
            Some(t) if t.eq_ignore_ascii_case("local") && toks.len() == 1 => {
                return Ok(Data::Local);
            }
            Some(t) if t.eq_ignore_ascii_case("list") => {
                let (paths, subdim) = files.listed(&toks, &self.h.list)?;
                return Ok(Data::Files { paths, subdim });
            }
            _ => {}
        }
        if f.value.contains('%') {
            let ints: Vec<Option<i64>> = toks
                .iter()
                .skip(1)
                .take(3)
                .map(|t| t.parse().ok())
                .collect();
            let range = match ints.as_slice() {
                [Some(a), Some(b), Some(c)] if (4..=5).contains(&toks.len()) => (*a, *b, *c),
                _ => {
                    return Err(self.bad(
                        f,
                        "holds '%' but is not the form 'name%03d.raw min max step [file dimension]'",
                    ));
                }
            };
            let (paths, subdim) = files.numbered(toks[0], range, toks.get(4))?;
            return Ok(Data::Files { paths, subdim });
        }
        Ok(Data::Files {
            paths: vec![dir.join(&f.value)],
            subdim: ndims,
        })
    }
}

/// Maps decompression errors to a message that names the zlib stream.
struct Inflate<R>(R);

impl<R: Read> Read for Inflate<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.0.read(buf).map_err(|e| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "the compressed data (CompressedData = True) are corrupt or truncated: {e}"
                ),
            )
        })
    }
}

/// How each data file is read.
#[derive(Clone, Copy)]
struct Source {
    compressed: bool,
    compressed_size: Option<u64>,
    header_size: i64,
}

impl Source {
    /// Appends `need` data bytes of `path` (shown as `shown`) to `out`; `start` is the offset of
    /// the data (ignored for `HeaderSize = -1`).
    fn read_into(
        &self,
        out: &mut Vec<u8>,
        path: &Path,
        shown: &str,
        start: u64,
        need: u64,
        what: &str,
    ) -> Result<(), IoError> {
        let read_err = |source: io::Error| IoError::Read {
            file: shown.to_string(),
            source,
        };
        let (f, len) = open_sized(path, shown)?;
        let mut r = BufReader::with_capacity(1 << 16, f);
        if !self.compressed {
            let start = if self.header_size == -1 {
                last_bytes(shown, what, need, len)?
            } else {
                let what = if self.header_size > 0 {
                    format!("{what} after a header of {start} bytes")
                } else {
                    what.to_string()
                };
                check_length(shown, what, need, len.saturating_sub(start))?;
                start
            };
            r.seek(SeekFrom::Start(start)).map_err(read_err)?;
            // need ≤ the bytes in the file: the allocation is bounded by the file's size.
            let old = out.len();
            out.resize(old + need as usize, 0);
            r.read_exact(&mut out[old..]).map_err(read_err)?;
            return Ok(());
        }
        let avail = len.saturating_sub(start);
        let clen = match self.compressed_size {
            Some(c) if c > avail => {
                return Err(IoError::TooShort {
                    file: shown.to_string(),
                    what: format!("the compressed data (CompressedDataSize = {c})"),
                    expected: c,
                    got: avail,
                });
            }
            Some(c) if c < avail => {
                return Err(IoError::TooLong {
                    file: shown.to_string(),
                    what: format!("the compressed data (CompressedDataSize = {c})"),
                    expected: c,
                    got: avail,
                });
            }
            _ => avail,
        };
        r.seek(SeekFrom::Start(start)).map_err(read_err)?;
        let gzip = r.fill_buf().map_err(read_err)?.starts_with(&[0x1f, 0x8b]);
        let stream = r.take(clen);
        let cap = clen.saturating_mul(MAX_DEFLATE_RATIO);
        let buf = if gzip {
            read_exact_stream(MultiGzDecoder::new(stream), need, cap, shown, what, true)?
        } else {
            read_exact_stream(
                Inflate(ZlibDecoder::new(stream)),
                need,
                cap,
                shown,
                what,
                false,
            )?
        };
        if out.is_empty() {
            *out = buf; // a single data file: no second copy of the payload
        } else {
            out.extend_from_slice(&buf);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::io::test_support::{
        encoded, err, err_with, fuzz_mutated, fuzz_random_bytes, gz, limited, refuses_long_line,
        refuses_non_finite, samples, values, write, zlib,
    };

    /// An `.mha` with header `fields` (without ElementDataFile) and attached `data`.
    fn mha(dir: &Path, name: &str, fields: &str, data: &[u8]) -> PathBuf {
        let mut b = format!("ObjectType = Image\n{fields}\nElementDataFile = LOCAL\n").into_bytes();
        b.extend_from_slice(data);
        write(dir, name, &b)
    }

    /// Values and their encoding for each MetaIO type.
    fn typed(ty: &str, big: bool) -> (Vec<f64>, Vec<u8>) {
        macro_rules! enc {
            ($t:ty, $vals:expr) => {
                encoded::<$t>($vals, big)
            };
        }
        match ty {
            "MET_UCHAR" => enc!(u8, vec![0, 1, 128, 255, 7, 9, 3, 2]),
            "MET_CHAR" => enc!(i8, vec![-128, -1, 0, 127, 5, 6, 7, 8]),
            "MET_USHORT" => enc!(u16, vec![0, 1, 256, 65535, 1000, 2, 3, 4]),
            "MET_SHORT" => enc!(i16, vec![-32768, -1, 0, 32767, 300, 2, 3, 4]),
            "MET_UINT" | "MET_ULONG" => enc!(u32, vec![0, 1, 1 << 20, u32::MAX, 5, 6, 7, 8]),
            "MET_INT" | "MET_LONG" => enc!(i32, vec![i32::MIN, -1, 0, i32::MAX, 5, 6, 7, 8]),
            "MET_ULONG_LONG" => enc!(u64, vec![0, 1, 1 << 40, 1 << 52, 5, 6, 7, 8]),
            "MET_LONG_LONG" => enc!(i64, vec![-(1 << 50), -1, 0, 1 << 50, 5, 6, 7, 8]),
            "MET_FLOAT" => enc!(f32, vec![-1.5, 0.0, 0.25, 3.0e8, 5.0, 6.0, 7.0, 8.0]),
            "MET_DOUBLE" => enc!(f64, vec![-1.5e-3, 0.0, 0.1, 1.0e300, 5.0, 6.0, 7.0, 8.0]),
            _ => unreachable!(),
        }
    }

    const TYPES: [&str; 12] = [
        "MET_UCHAR",
        "MET_CHAR",
        "MET_USHORT",
        "MET_SHORT",
        "MET_UINT",
        "MET_INT",
        "MET_ULONG",
        "MET_LONG",
        "MET_ULONG_LONG",
        "MET_LONG_LONG",
        "MET_FLOAT",
        "MET_DOUBLE",
    ];

    #[test]
    fn every_type_both_byte_orders_attached_detached_compressed() {
        let d = tempfile::tempdir().unwrap();
        for ty in TYPES {
            for big in [false, true] {
                let (want, bytes) = typed(ty, big);
                let msb = if big { "True" } else { "False" };
                let fields = format!(
                    "NDims = 3\nDimSize = 2 2 2\nElementType = {ty}\nBinaryData = True\nBinaryDataByteOrderMSB = {msb}"
                );
                let tag = format!("{ty}_{big}");
                let p = mha(d.path(), &format!("{tag}.mha"), &fields, &bytes);
                let v = read(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{tag}: {e}"));
                assert_eq!(values(&v.samples), want, "{tag} attached");
                // detached
                write(d.path(), &format!("{tag}.raw"), &bytes);
                let p = write(
                    d.path(),
                    &format!("{tag}.mhd"),
                    format!("{fields}\nElementDataFile = {tag}.raw\n").as_bytes(),
                );
                let v = read(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{tag}: {e}"));
                assert_eq!(values(&v.samples), want, "{tag} detached");
                // compressed, attached, with and without CompressedDataSize
                let z = zlib(&bytes);
                let p = mha(
                    d.path(),
                    &format!("{tag}_z.mha"),
                    &format!(
                        "{fields}\nCompressedData = True\nCompressedDataSize = {}",
                        z.len()
                    ),
                    &z,
                );
                let v = read(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{tag}: {e}"));
                assert_eq!(values(&v.samples), want, "{tag} compressed");
                let p = mha(
                    d.path(),
                    &format!("{tag}_z2.mha"),
                    &format!("{fields}\nCompressedData = True"),
                    &z,
                );
                assert_eq!(samples(read, &p), want);
            }
        }
    }

    #[test]
    fn geometry_fields() {
        let d = tempfile::tempdir().unwrap();
        let data = [0u8; 8];
        let base = "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR";
        let o = ReadOptions::default();
        // ITK writes this set; keys in other cases; the rows of TransformMatrix are the axes.
        let p = mha(
            d.path(),
            "g.mha",
            &format!(
                "{base}\nTransformMatrix = 0 1 0 -1 0 0 0 0 1\noffset = 1.5 -2 3\nCenterOfRotation = 0 0 0\nAnatomicalOrientation = RAI\nelementspacing = 0.5 2 3\nElementSize = 9 9 9\nCompressedData = False"
            ),
            &data,
        );
        // The header's LPS coordinates come out in RAS+: x and y negated.
        let v = read(&p, &o).unwrap();
        assert_eq!(v.spacing, [0.5, 2.0, 3.0]);
        assert_eq!(v.origin, [-1.5, 2.0, 3.0]);
        assert_eq!(
            v.direction,
            [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
        );
        assert!(v.space.is_patient());
        // Aliases, ElementSize without spacing, a negative spacing flips its axis,
        // unnormalised direction rows.
        let p = mha(
            d.path(),
            "a.mha",
            &format!(
                "{base}\nRotation = 2 0 0 0 2 0 0 0 2\nPosition = 1 2 3\nElementSize = 4 -5 6\nElementByteOrderMSB = False\nBinaryDataByteOrderMSB = false"
            ),
            &data,
        );
        let v = read(&p, &o).unwrap();
        assert_eq!((v.spacing, v.origin), ([4.0, 5.0, 6.0], [-1.0, -2.0, 3.0]));
        assert_eq!(
            v.direction,
            [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        );
        // 4D with a last size of 1: 16 matrix entries, the 3×3 block is used.
        let p = mha(
            d.path(),
            "four.mha",
            "NDims = 4\nDimSize = 2 2 2 1\nElementType = MET_UCHAR\nElementSpacing = 1 2 3 1\nOffset = 4 5 6 0\nTransformMatrix = 0 0 1 0 0 1 0 0 1 0 0 0 0 0 0 1",
            &data,
        );
        let v = read(&p, &o).unwrap();
        assert_eq!(
            (v.dims, v.spacing, v.origin),
            ([2, 2, 2], [1.0, 2.0, 3.0], [-4.0, -5.0, 6.0])
        );
        assert_eq!(
            v.direction,
            [[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]]
        );
        // Defaults.
        let p = mha(d.path(), "def.mha", base, &data);
        let v = read(&p, &o).unwrap();
        assert_eq!(
            (v.spacing, v.origin, v.direction),
            ([1.0; 3], [0.0; 3], IDENTITY)
        );
        // Errors.
        let bad = |name: &str, extra: &str| {
            err(
                read,
                &mha(d.path(), name, &format!("{base}\n{extra}"), &data),
            )
        };
        assert!(bad("d1.mha", "TransformMatrix = 1 0 0 1 0 0 0 0 1").contains("is degenerate"));
        assert!(
            bad("d2.mha", "TransformMatrix = 1 0 0 0 1 0").contains("has 6 values, expected 9")
        );
        assert!(bad("d3.mha", "ElementSpacing = 1 0 1").contains("value 2 is 0"));
        assert!(bad("d4.mha", "Offset = 1 inf 1").contains("not a finite number"));
        assert!(
            bad("d5.mha", "Offset = 1 2 3\nOrigin = 1 2 4")
                .contains("contradicts 'Offset = 1 2 3'")
        );
    }

    #[test]
    fn list_printf_and_header_size() {
        let d = tempfile::tempdir().unwrap();
        let sub = d.path().join("slices");
        std::fs::create_dir(&sub).unwrap();
        let base = "ObjectType = Image\nNDims = 3\nDimSize = 2 1 3\nElementType = MET_SHORT\nBinaryDataByteOrderMSB = True";
        for k in 0..3i16 {
            let b: Vec<u8> = [k * 10, k * 10 + 1]
                .iter()
                .flat_map(|x| x.to_be_bytes())
                .collect();
            write(&sub, &format!("s{:03}.raw", k + 1), &b);
            write(&sub, &format!("z{k}.raw"), &zlib(&b));
        }
        let want = vec![0.0, 1.0, 10.0, 11.0, 20.0, 21.0];
        let o = ReadOptions::default();
        let p = write(
            d.path(),
            "list.mhd",
            format!("{base}\nElementDataFile = LIST\nslices/s001.raw\n\nslices/s002.raw\r\nslices/s003.raw\n").as_bytes(),
        );
        assert_eq!(values(&read(&p, &o).unwrap().samples), want);
        let p = write(
            d.path(),
            "list2.mhd",
            format!("{base}\nElementDataFile = LIST 2\nslices/s001.raw\nslices/s002.raw\nslices/s003.raw\n").as_bytes(),
        );
        assert_eq!(values(&read(&p, &o).unwrap().samples), want);
        let p = write(
            d.path(),
            "printf.mhd",
            format!("{base}\nElementDataFile = slices/s%03d.raw 1 3 1\n").as_bytes(),
        );
        assert_eq!(values(&read(&p, &o).unwrap().samples), want);
        let p = write(
            d.path(),
            "printfz.mhd",
            format!("{base}\nCompressedData = True\nCompressedDataSize = 5\nElementDataFile = slices/z%d.raw 0 2 1 2\n").as_bytes(),
        );
        assert_eq!(values(&read(&p, &o).unwrap().samples), want);
        // HeaderSize skips a preamble; -1 takes the last bytes.
        let all: Vec<u8> = [0i16, 1, 10, 11, 20, 21]
            .iter()
            .flat_map(|x| x.to_be_bytes())
            .collect();
        let mut pre = b"PREAMBLE".to_vec();
        pre.extend_from_slice(&all);
        write(d.path(), "pre.raw", &pre);
        let p = write(
            d.path(),
            "hs.mhd",
            format!("{base}\nHeaderSize = 8\nElementDataFile = pre.raw\n").as_bytes(),
        );
        assert_eq!(values(&read(&p, &o).unwrap().samples), want);
        let p = write(
            d.path(),
            "hs1.mhd",
            format!("{base}\nHeaderSize = -1\nElementDataFile = pre.raw\n").as_bytes(),
        );
        assert_eq!(values(&read(&p, &o).unwrap().samples), want);
        // A gzip stream where zlib is expected is accepted, as MetaIO does.
        let p = mha(
            d.path(),
            "gz.mha",
            "NDims = 3\nDimSize = 2 1 3\nElementType = MET_SHORT\nBinaryDataByteOrderMSB = True\nCompressedData = True",
            &gz(&all),
        );
        assert_eq!(values(&read(&p, &o).unwrap().samples), want);
        // Errors.
        let e = |name: &str, edf: &str| {
            err(
                read,
                &write(
                    d.path(),
                    name,
                    format!("{base}\nElementDataFile = {edf}\n").as_bytes(),
                ),
            )
        };
        assert!(
            e("l1.mhd", "LIST\nslices/s001.raw")
                .contains("lists 1 file names, but DimSize needs 3")
        );
        assert!(e("l2.mhd", "LIST 7").contains("file dimension '7'"));
        assert!(e("p1.mhd", "slices/s%03d.raw 1 4 1").contains("names 4 files"));
        assert!(e("p2.mhd", "slices/s%03d.raw 1 3").contains("is not the form"));
        assert!(e("p3.mhd", "slices/s%03d.raw 1 3 0").contains("step 0"));
        assert!(e("p4.mhd", "slices/s%s.raw 1 3 1").contains("unsupported conversion"));
        assert!(e("p5.mhd", "slices/s%03d.raw 3 1 1").contains("gives no file"));
        let m = e("p6.mhd", "slices/s%03d.raw 2 4 1");
        assert!(
            m.contains("s004.raw (data file of") && m.contains("cannot open"),
            "{m}"
        );
        assert!(e("h1.mhd", "pre.raw").contains("data too long"));
        let with_header_size = |name: &str, size: i64| {
            let h = format!("{base}\nHeaderSize = {size}\nElementDataFile = pre.raw\n");
            err(read, &write(d.path(), name, h.as_bytes()))
        };
        let m = with_header_size("h2.mhd", -2);
        assert!(m.contains("it must be -1 or a byte count"), "{m}");
        let m = with_header_size("h3.mhd", 100);
        assert!(
            m.contains("after a header of 100 bytes need 12 bytes, got 0"),
            "{m}"
        );
    }

    #[test]
    fn bad_inputs_are_clear_errors() {
        let d = tempfile::tempdir().unwrap();
        let good = "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR";
        let cases: [(&str, &str, &[u8], &str); 18] = [
            ("trunc.mha", good, &[0u8; 7], "need 8 bytes, got 7"),
            ("long.mha", good, &[0u8; 9], "data too long"),
            (
                "nondims.mha",
                "DimSize = 2 2 2\nElementType = MET_UCHAR",
                &[0u8; 8],
                "'NDims' is missing",
            ),
            (
                "twod.mha",
                "NDims = 2\nDimSize = 2 2\nElementType = MET_UCHAR",
                &[0u8; 4],
                "a 2D image",
            ),
            (
                "fourd.mha",
                "NDims = 4\nDimSize = 2 2 2 2\nElementType = MET_UCHAR",
                &[0u8; 16],
                "several volumes",
            ),
            (
                "dims.mha",
                "NDims = 3\nDimSize = 2 2\nElementType = MET_UCHAR",
                &[0u8; 4],
                "has 2 entries but 'NDims' is 3",
            ),
            (
                "dimzero.mha",
                "NDims = 3\nDimSize = 2 0 2\nElementType = MET_UCHAR",
                &[],
                "entry 2 (\"0\") is not a positive integer",
            ),
            (
                "dimword.mha",
                "NDims = 3\nDimSize = 2 x 2\nElementType = MET_UCHAR",
                &[],
                "entry 2 (\"x\") is not a positive integer",
            ),
            (
                "ndimsword.mha",
                "NDims = three\nDimSize = 2 2 2\nElementType = MET_UCHAR",
                &[],
                "'NDims' is 'three', not a positive integer",
            ),
            (
                "type.mha",
                "NDims = 3\nDimSize = 2 2 2\nElementType = MET_QUAT",
                &[0u8; 8],
                "unknown type 'MET_QUAT'",
            ),
            (
                "array.mha",
                "NDims = 3\nDimSize = 2 2 2\nElementType = MET_FLOAT_ARRAY",
                &[0u8; 8],
                "unsupported: 'ElementType = MET_FLOAT_ARRAY'",
            ),
            (
                "notype.mha",
                "NDims = 3\nDimSize = 2 2 2",
                &[0u8; 8],
                "'ElementType' is missing",
            ),
            (
                "chan.mha",
                "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementNumberOfChannels = 3",
                &[0u8; 24],
                "3 channels per voxel",
            ),
            (
                "ascii.mha",
                "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nBinaryData = False",
                b"1 2 3 4 5 6 7 8",
                "'BinaryData = False'",
            ),
            (
                "msb.mha",
                "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nBinaryDataByteOrderMSB = maybe",
                &[0u8; 8],
                "neither True nor False",
            ),
            (
                "huge.mha",
                "NDims = 3\nDimSize = 100000 100000 100000\nElementType = MET_UCHAR",
                &[0u8; 8],
                "more than the 2147483647",
            ),
            (
                "zbad.mha",
                "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nCompressedData = True",
                b"not zlib data",
                "are corrupt or truncated",
            ),
            (
                "zsize.mha",
                "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nCompressedData = True\nCompressedDataSize = 1000",
                b"xx",
                "CompressedDataSize = 1000) need 1000 bytes, got 2",
            ),
        ];
        for (name, fields, data, want) in cases {
            let p = mha(d.path(), name, fields, data);
            let m = err(read, &p);
            assert!(m.contains(want), "{name}: {m}");
        }
        // Compressed stream with too few or too many bytes once inflated, truncated stream.
        let p = mha(
            d.path(),
            "zshort.mha",
            &format!("{good}\nCompressedData = True"),
            &zlib(&[1u8; 5]),
        );
        assert!(err(read, &p).contains("need 8 bytes, got 5"));
        let p = mha(
            d.path(),
            "zlong.mha",
            &format!("{good}\nCompressedData = True"),
            &zlib(&[1u8; 9]),
        );
        assert!(err(read, &p).contains("data too long"));
        let z = zlib(&[3u8; 8]);
        let p = mha(
            d.path(),
            "ztrunc.mha",
            &format!("{good}\nCompressedData = True"),
            &z[..3],
        );
        err(read, &p);
        let p = mha(
            d.path(),
            "zextra.mha",
            &format!(
                "{good}\nCompressedData = True\nCompressedDataSize = {}",
                z.len()
            ),
            &[&z[..], b"junk"].concat(),
        );
        assert!(err(read, &p).contains("data too long"));
        let p = mha(
            d.path(),
            "hsz.mha",
            &format!("{good}\nCompressedData = True\nHeaderSize = -1"),
            &z,
        );
        assert!(err(read, &p).contains("'HeaderSize = -1' with compressed data"));
        // Memory limit.
        let p = mha(
            d.path(),
            "mem.mha",
            "NDims = 3\nDimSize = 1000 1000 1000\nElementType = MET_FLOAT",
            &[0u8; 8],
        );
        let m = err_with(read, &p, &limited(1 << 20));
        assert!(m.contains("over the limit of 1048576"), "{m}");
        // Header-level errors.
        let cases: [(&str, &[u8], &str); 6] = [
            ("empty.mhd", b"", "the file is empty"),
            (
                "binary.mhd",
                b"\x00\x01\x02 not a header\n",
                "line 1: not a MetaImage header",
            ),
            (
                "noedf.mhd",
                b"ObjectType = Image\nNDims = 3\n",
                "'ElementDataFile' is missing",
            ),
            (
                "noeq.mhd",
                b"ObjectType = Image\nNDims 3\n",
                "line 2: expected 'Key = Value'",
            ),
            (
                "obj.mhd",
                b"ObjectType = Tube\nElementDataFile = LOCAL\n",
                "'ObjectType = Tube'",
            ),
            (
                "nofile.mhd",
                b"NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = \n",
                "gives no file name",
            ),
        ];
        for (name, bytes, want) in cases {
            let m = err(read, &write(d.path(), name, bytes));
            assert!(m.contains(want), "{name}: {m}");
        }
        refuses_long_line(read, d.path(), "longline.mhd", "NDims = 3");
        // A missing detached data file names the data file and the header.
        let p = write(
            d.path(),
            "missing.mhd",
            format!("{good}\nElementDataFile = nowhere.raw\n").as_bytes(),
        );
        let m = err(read, &p);
        assert!(
            m.contains("nowhere.raw (data file of") && m.contains("cannot open"),
            "{m}"
        );
        // Non-finite samples are a volume error naming the file.
        let p = mha(
            d.path(),
            "nan.mha",
            "NDims = 3\nDimSize = 1 1 2\nElementType = MET_FLOAT",
            &[0, 0, 0xc0, 0x7f, 0, 0, 0, 0],
        );
        refuses_non_finite(&p);
    }

    const VALID: &str = "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\nCompressedData = False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = 0 0 0\nElementSpacing = 1 2 3\nDimSize = 2 3 2\nElementType = MET_SHORT\nElementDataFile = LOCAL\n";

    #[test]
    fn fuzzed_files_never_panic() {
        fuzz_random_bytes(
            read,
            "r.mha",
            &[b"", b"ObjectType = Image\nNDims = 3\n"],
            |_| {},
        );
        fuzz_mutated(read, "m.mha", 30, |compressed, extra, _| {
            let data = vec![7u8; 24 + extra];
            if compressed {
                let h = VALID.replace("CompressedData = False", "CompressedData = True");
                (h.into_bytes(), zlib(&data))
            } else {
                (VALID.as_bytes().to_vec(), data)
            }
        });
    }
}
