//! Voreen / Inviwo `.dat` reader: a small text header naming a headerless raw data file.
//!
//! What is read, and how (keys are matched case-insensitively, as Inviwo does; the key names
//! and their meaning follow Inviwo's `DatVolumeSequenceReader` and Voreen's `DatVolumeReader`):
//!
//! * Header: `Key: value` lines. Empty lines, lines starting with `#` or `/`, and everything
//!   after a `#` are skipped; so are lines with an empty value and keys bravais does not use
//!   (Voreen's `TaggedFileName`, `NbrTags`, `ObjectType`, `GridType`, `BitsStored`, `Unit`,
//!   `Modality`, …; Inviwo's `DataRange`, `ValueRange`, `ValueUnit`, `ValueName`, `SwizzleMask`,
//!   `Interpolation`, `Wrapping`, axis names and units). `DataRange`/`ValueRange` do not set the
//!   normalisation: bravais maps the data's own range (see `--normalize`). A key given twice
//!   must have the same value.
//! * `ObjectFileName` or `RawFile`: the data file, relative to the header's folder.
//! * `Resolution` or `Dimensions`: three positive sizes, x fastest.
//! * `Format`: `UCHAR`/`UINT8`, `CHAR`/`INT8`, `USHORT`/`UINT16`, `USHORT_12` (16-bit),
//!   `SHORT`/`INT16`, `UINT`/`UINT32`, `INT`/`INT32`, `UINT64`, `INT64` (64-bit converted to
//!   `f64`), `FLOAT`/`FLOAT32`, `DOUBLE`/`FLOAT64`. Multi-component formats (`Vec3UINT8`, …),
//!   `FLOAT16` and Voreen's `ObjectModel` other than `I` are refused.
//! * `ByteOrder`: `LittleEndian` (default) or `BigEndian`. `ByteOffset`: bytes skipped at the
//!   start of the data file. The file must then hold exactly the samples. `Sequences` above 1
//!   and `DatFile` (sequences of volumes) are refused.
//! * Geometry, as Inviwo defines it: the volume box is spanned by the basis matrix `B` whose
//!   rows are `BasisVector1..3` (so, exactly as in Inviwo's reader and writer, the world vector
//!   of file axis `a` is column `a` of `B`: `(BasisVector1[a], BasisVector2[a],
//!   BasisVector3[a])`; the two readings agree for the usual diagonal bases), spanning the whole
//!   box, i.e. `dims[a]` samples; without basis vectors the box is `Spacing` (alias
//!   `SliceThickness`, default 1) times the resolution along the axes. A sample sits at the
//!   centre of its cell, so bravais' origin (the position of sample 0) is `Offset` (the box
//!   corner) plus half a step along each axis; without `Offset` the origin is 0 (Inviwo would
//!   centre the box on the origin instead). `WorldVector1..4` (the rows of Inviwo's world
//!   matrix) then map the box to world space. Voreen's `TransformMatrix: rowN a b c d` lines
//!   (rows of its physical-to-world matrix, applied to `index · SliceThickness`) are applied
//!   the same way; mixing them with Inviwo's basis, offset or world vectors is refused.
//!   Spacing is the length of each axis step, the direction its unit vector.
//! * The old volvis `.dat` volumes (three little-endian `u16` sizes, then `u16` samples, as
//!   Voreen recognises them: by the file size being exactly `6 + 2·x·y·z`) are read as well.

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use super::decode::{check_length, excerpt, malformed, open_sized, read_bytes, unsupported};
use super::header::Field;
use super::{Elem, Geometry, IoError, RawVolume, ReadOptions, check_size, decode, describe};
use crate::volume::frame;

/// Longest text header bravais reads.
const MAX_HEADER_BYTES: u64 = 1 << 20;

/// Reads a `.dat` file: a Voreen/Inviwo text header, or an old volvis binary `.dat` volume.
pub fn read(path: &Path, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    let file = path.display().to_string();
    let (mut f, len) = open_sized(path, &file)?;
    let mut head = Vec::new();
    (&mut f)
        .take(MAX_HEADER_BYTES + 1)
        .read_to_end(&mut head)
        .map_err(|source| IoError::Read {
            file: file.clone(),
            source,
        })?;
    if let Some(v) = binary_volume(path, &file, &mut f, &head, len, opts)? {
        return Ok(v);
    }
    drop(f);
    if head.len() as u64 > MAX_HEADER_BYTES {
        return Err(malformed(
            &file,
            "header",
            format!(
                "the file is over {MAX_HEADER_BYTES} bytes, too long for a .dat text header \
                 (and not a volvis binary .dat volume); is this the raw data file?"
            ),
        ));
    }
    let fields = parse_header(&head, &file)?;
    Parser {
        path,
        file: &file,
        fields,
        opts,
    }
    .finish()
}

/// Reads an old volvis binary `.dat` volume when the file is one (`None` otherwise).
fn binary_volume(
    path: &Path,
    file: &str,
    f: &mut File,
    head: &[u8],
    len: u64,
    opts: &ReadOptions,
) -> Result<Option<RawVolume>, IoError> {
    let Some(h) = head.get(..6) else {
        return Ok(None);
    };
    let d = [0, 2, 4].map(|i| u64::from(u16::from_le_bytes([h[i], h[i + 1]])));
    if d.contains(&0) || d.iter().product::<u64>() * 2 + 6 != len {
        return Ok(None);
    }
    let count = check_size(path, &d, Elem::U16, opts, "crop the volume")?;
    f.seek(SeekFrom::Start(6)).map_err(|source| IoError::Read {
        file: file.to_string(),
        source,
    })?;
    // The size equals the file length.
    let samples = decode(&read_bytes(f, count * 2, file)?, Elem::U16, false);
    Ok(Some(RawVolume::cc(
        d.map(|x| x as usize),
        [1.0; 3],
        [0.0; 3],
        samples,
    )))
}

fn parse_header(head: &[u8], file: &str) -> Result<Vec<Field>, IoError> {
    if head.contains(&0) {
        return Err(malformed(
            file,
            "header",
            "the file holds NUL bytes; a .dat header is text like 'ObjectFileName: x.raw' \
             (is this the raw data file?)",
        ));
    }
    let text = String::from_utf8_lossy(head);
    let mut fields: Vec<Field> = Vec::new();
    for (i, raw) in text.split('\n').enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with('/') {
            continue;
        }
        let content = line.split('#').next().unwrap_or("");
        let Some((name, value)) = content.split_once(':') else {
            let reason = if fields.is_empty() {
                format!(
                    "not a .dat header: expected 'Key: value' lines like 'ObjectFileName: x.raw', found {}",
                    excerpt(line)
                )
            } else {
                format!("expected 'Key: value', found {}", excerpt(line))
            };
            return Err(malformed(file, format!("line {}", i + 1), reason));
        };
        let (name, value) = (name.trim(), value.trim());
        if value.is_empty() {
            continue;
        }
        let mut key = name.to_ascii_lowercase();
        // Voreen's four TransformMatrix lines are told apart by their row name.
        if key == "transformmatrix"
            && let Some(row) = value.split_whitespace().next()
        {
            key = format!("transformmatrix {}", row.to_ascii_lowercase());
        }
        if let Some(prev) = fields.iter().find(|f| f.key == key) {
            if prev.value != value {
                return Err(malformed(
                    file,
                    format!("line {}", i + 1),
                    format!(
                        "'{name}: {value}' contradicts '{}: {}' on line {}",
                        prev.name, prev.value, prev.line
                    ),
                ));
            }
            continue;
        }
        fields.push(Field {
            line: i + 1,
            key,
            name: name.to_string(),
            value: value.to_string(),
        });
    }
    Ok(fields)
}

/// The element type of a `Format` value; `Err` for formats bravais cannot read.
fn parse_format(v: &str) -> Result<Option<Elem>, ()> {
    Ok(Some(match v.to_ascii_uppercase().as_str() {
        "UCHAR" | "UINT8" => Elem::U8,
        "CHAR" | "INT8" => Elem::I8,
        "USHORT" | "USHORT_12" | "UINT16" => Elem::U16,
        "SHORT" | "INT16" => Elem::I16,
        "UINT" | "UINT32" => Elem::U32,
        "INT" | "INT32" => Elem::I32,
        "UINT64" => Elem::U64,
        "INT64" => Elem::I64,
        "FLOAT" | "FLOAT32" => Elem::F32,
        "DOUBLE" | "FLOAT64" => Elem::F64,
        t if t == "FLOAT16" || t.starts_with("VEC") => return Err(()),
        _ => return Ok(None),
    }))
}

type V3 = [f64; 3];

fn mat_vec(m: &[V3; 3], v: V3) -> V3 {
    [0, 1, 2].map(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

/// An affine map `x ↦ m·x + t`.
struct Affine {
    m: [V3; 3],
    t: V3,
}

struct Parser<'a> {
    path: &'a Path,
    file: &'a str,
    fields: Vec<Field>,
    opts: &'a ReadOptions,
}

impl Parser<'_> {
    fn get(&self, keys: &[&str]) -> Result<Option<&Field>, IoError> {
        let found: Vec<&Field> = self
            .fields
            .iter()
            .filter(|f| keys.contains(&f.key.as_str()))
            .collect();
        match found.as_slice() {
            [] => Ok(None),
            [f] => Ok(Some(f)),
            [a, b, ..] => Err(self.bad(
                b,
                format!(
                    "and '{}' on line {} are both given; keep one",
                    a.name, a.line
                ),
            )),
        }
    }

    fn bad(&self, f: &Field, reason: impl Into<String>) -> IoError {
        f.bad(self.file, reason)
    }

    /// `value` (of `f`) as `n` finite numbers.
    fn numbers(&self, f: &Field, value: &str, n: usize) -> Result<Vec<f64>, IoError> {
        f.numbers(self.file, value, n)
    }

    fn vec3(&self, keys: &[&str]) -> Result<Option<V3>, IoError> {
        match self.get(keys)? {
            None => Ok(None),
            Some(f) => {
                let v = self.numbers(f, &f.value, 3)?;
                Ok(Some([v[0], v[1], v[2]]))
            }
        }
    }

    fn finish(self) -> Result<RawVolume, IoError> {
        let file = self.file;
        let missing = |what: &str| malformed(file, "header", format!("'{what}' is missing"));
        if let Some(f) = self.get(&["datfile"])? {
            return Err(unsupported(
                file,
                format!("a sequence of .dat files ('{}: {}')", f.name, f.value),
                "open one of the listed .dat files",
            ));
        }
        if let Some(f) = self.get(&["sequences"])? {
            match f.value.parse::<u64>() {
                Ok(1) => {}
                Ok(0) | Err(_) => {
                    return Err(self.bad(f, format!("is '{}', not a positive integer", f.value)));
                }
                Ok(n) => {
                    return Err(unsupported(
                        file,
                        format!("{n} volumes in one file ('Sequences: {n}')"),
                        "bravais reads one volume; split the raw file into one file per volume",
                    ));
                }
            }
        }
        if let Some(f) = self.get(&["objectmodel"])?
            && !f.value.eq_ignore_ascii_case("i")
        {
            return Err(unsupported(
                file,
                format!("'ObjectModel: {}' (several values per voxel)", f.value),
                "bravais reads intensity volumes ('ObjectModel: I'); extract one channel",
            ));
        }
        let name_f = self
            .get(&["objectfilename", "rawfile"])?
            .ok_or_else(|| missing("ObjectFileName"))?;
        let rf = self
            .get(&["resolution", "dimensions"])?
            .ok_or_else(|| missing("Resolution"))?;
        let toks: Vec<&str> = rf.value.split_whitespace().collect();
        if toks.len() != 3 {
            return Err(self.bad(rf, format!("has {} values, expected 3", toks.len())));
        }
        let mut dims = [0u64; 3];
        for (k, t) in toks.iter().enumerate() {
            dims[k] = t.parse::<u64>().ok().filter(|&v| v > 0).ok_or_else(|| {
                self.bad(
                    rf,
                    format!("value {} ({}) is not a positive integer", k + 1, excerpt(t)),
                )
            })?;
        }
        let ff = self.get(&["format"])?.ok_or_else(|| missing("Format"))?;
        let elem = match parse_format(&ff.value) {
            Ok(Some(e)) => e,
            Ok(None) => {
                return Err(self.bad(
                    ff,
                    format!(
                        "names an unknown format '{}' (expected e.g. UCHAR, USHORT, SHORT, UINT8, \
                         UINT16, INT16, FLOAT32 or FLOAT64)",
                        ff.value
                    ),
                ));
            }
            Err(()) => {
                return Err(unsupported(
                    file,
                    format!("'Format: {}'", ff.value),
                    "bravais reads one 8-, 16-, 32- or 64-bit integer or 32/64-bit float per voxel",
                ));
            }
        };
        let count = check_size(
            self.path,
            &dims,
            elem,
            self.opts,
            "crop or downsample the volume",
        )?;
        let big_endian = match self.get(&["byteorder"])? {
            None => false,
            Some(f) => match f.value.to_ascii_lowercase().as_str() {
                "littleendian" => false,
                "bigendian" => true,
                _ => {
                    return Err(self.bad(
                        f,
                        format!("is '{}', neither LittleEndian nor BigEndian", f.value),
                    ));
                }
            },
        };
        let offset = match self.get(&["byteoffset"])? {
            None => 0,
            Some(f) => f
                .value
                .parse::<u64>()
                .map_err(|_| self.bad(f, format!("is '{}', not a byte count", f.value)))?,
        };
        let geometry = self.geometry(dims)?;

        // The data file.
        let dir = self.path.parent().unwrap_or(Path::new(""));
        let data_path = dir.join(&name_f.value);
        let shown = format!("{} (data file of {file})", data_path.display());
        let (mut f, len) = open_sized(&data_path, &shown)?;
        let need = count * elem.size() as u64; // count ≤ 2^31: no overflow
        let what = if offset > 0 {
            format!("{} after a ByteOffset of {offset}", describe(&dims, elem))
        } else {
            describe(&dims, elem)
        };
        check_length(&shown, what, offset.saturating_add(need), len)?;
        f.seek(SeekFrom::Start(offset))
            .map_err(|source| IoError::Read {
                file: shown.clone(),
                source,
            })?;
        let samples = decode(&read_bytes(&mut f, need, &shown)?, elem, big_endian);
        Ok(RawVolume::placed(dims, geometry, samples))
    }

    /// Spacing, origin and axis directions (see the module documentation).
    fn geometry(&self, dims: [u64; 3]) -> Result<Geometry, IoError> {
        let basis = [
            self.vec3(&["basisvector1"])?,
            self.vec3(&["basisvector2"])?,
            self.vec3(&["basisvector3"])?,
        ];
        let spacing_f = self.get(&["spacing", "slicethickness"])?;
        let offset = self.vec3(&["offset"])?;
        // Step vectors per file axis (rows).
        let mut steps: [V3; 3] = match basis {
            [Some(a), Some(b), Some(c)] => {
                // Rows of B are the basis vectors; column k of B is file axis k.
                std::array::from_fn(|k| [a[k], b[k], c[k]].map(|x| x / dims[k] as f64))
            }
            [None, None, None] => {
                let s = match spacing_f {
                    None => [1.0; 3],
                    Some(f) => {
                        let v = self.numbers(f, &f.value, 3)?;
                        if let Some(k) = v.iter().position(|&x| x == 0.0) {
                            return Err(self.bad(
                                f,
                                format!("value {} is 0; a spacing must be non-zero", k + 1),
                            ));
                        }
                        [v[0], v[1], v[2]]
                    }
                };
                std::array::from_fn(|k| {
                    let mut r = [0.0; 3];
                    r[k] = s[k];
                    r
                })
            }
            _ => {
                let k = basis.iter().position(Option::is_none).unwrap_or(0);
                return Err(malformed(
                    self.file,
                    "header",
                    format!("'BasisVector{}' is missing; give all three or none", k + 1),
                ));
            }
        };
        let mut origin = match offset {
            None => [0.0; 3],
            Some(o) => [0, 1, 2].map(|c| o[c] + 0.5 * (steps[0][c] + steps[1][c] + steps[2][c])),
        };

        // Inviwo's world matrix (rows WorldVector1..4), Voreen's TransformMatrix (rows row0..3).
        let inviwo = basis.iter().any(Option::is_some) || offset.is_some();
        let world = self.matrix("worldvector", ["1", "2", "3", "4"])?;
        let voreen = self.matrix("transformmatrix ", ["row0", "row1", "row2", "row3"])?;
        if let Some((f, _)) = &voreen
            && (inviwo || world.is_some())
        {
            return Err(self.bad(
                f,
                "is Voreen's transform, but the header also has Inviwo's BasisVector, Offset or \
                 WorldVector keys; keep one of the two",
            ));
        }
        if let Some((_, a)) = world.or(voreen) {
            steps = steps.map(|s| mat_vec(&a.m, s));
            let o = mat_vec(&a.m, origin);
            origin = [0, 1, 2].map(|c| o[c] + a.t[c]);
        }
        if origin.iter().any(|x| !x.is_finite()) {
            return Err(malformed(
                self.file,
                "header",
                "the geometry puts the origin out of the finite range",
            ));
        }
        frame::validate(&steps).map_err(|e| {
            malformed(
                self.file,
                "header",
                format!(
                    "the axis vectors (from the basis, spacing or transform) are degenerate: {e}"
                ),
            )
        })?;
        let spacing = steps.map(|s| s.iter().map(|x| x * x).sum::<f64>().sqrt());
        if spacing.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(malformed(
                self.file,
                "header",
                format!("the axis steps {steps:?} do not give finite, positive spacings"),
            ));
        }
        let direction = std::array::from_fn(|k| steps[k].map(|x| x / spacing[k]));
        Ok((spacing, origin, direction))
    }

    /// A 4×4 affine matrix given as rows `prefix+names[i]` (each 4 numbers after an optional row
    /// name); missing rows are those of the identity. `None` when no row is given.
    fn matrix(&self, prefix: &str, names: [&str; 4]) -> Result<Option<(&Field, Affine)>, IoError> {
        let mut rows = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        let mut first = None;
        for (r, n) in names.iter().enumerate() {
            let key = format!("{prefix}{n}");
            let Some(f) = self.get(&[key.as_str()])? else {
                continue;
            };
            // Voreen's lines start with the row name.
            let value = if prefix.ends_with(' ') {
                f.value
                    .split_once(char::is_whitespace)
                    .map_or("", |(_, v)| v)
            } else {
                f.value.as_str()
            };
            let v = self.numbers(f, value, 4)?;
            rows[r] = [v[0], v[1], v[2], v[3]];
            first.get_or_insert(f);
        }
        let Some(f) = first else {
            return Ok(None);
        };
        if rows[3] != [0.0, 0.0, 0.0, 1.0] {
            return Err(unsupported(
                self.file,
                format!("a projective '{}' (last row {:?})", f.name, rows[3]),
                "bravais needs an affine transform; its last row must be 0 0 0 1",
            ));
        }
        Ok(Some((
            f,
            Affine {
                m: std::array::from_fn(|r| [rows[r][0], rows[r][1], rows[r][2]]),
                t: [rows[0][3], rows[1][3], rows[2][3]],
            },
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::frame::IDENTITY;
    use crate::volume::io::test_support::{
        encoded, err, err_with, fuzz_mutated, fuzz_random_bytes, limited, ramp, refuses_non_finite,
        values, write,
    };

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    /// Values and their encoding for each format name.
    fn typed(ty: &str, big: bool) -> (Vec<f64>, Vec<u8>) {
        macro_rules! enc {
            ($t:ty, $vals:expr) => {
                encoded::<$t>($vals, big)
            };
        }
        match ty {
            "UCHAR" | "UINT8" => enc!(u8, vec![0, 1, 128, 255, 7, 9, 3, 2]),
            "CHAR" | "INT8" => enc!(i8, vec![-128, -1, 0, 127, 5, 6, 7, 8]),
            "USHORT" | "USHORT_12" | "UINT16" => enc!(u16, vec![0, 1, 256, 65535, 1000, 2, 3, 4]),
            "SHORT" | "INT16" => enc!(i16, vec![-32768, -1, 0, 32767, 300, 2, 3, 4]),
            "UINT" | "UINT32" => enc!(u32, vec![0, 1, 1 << 20, u32::MAX, 5, 6, 7, 8]),
            "INT" | "INT32" => enc!(i32, vec![i32::MIN, -1, 0, i32::MAX, 5, 6, 7, 8]),
            "UINT64" => enc!(u64, vec![0, 1, 1 << 40, 1 << 52, 5, 6, 7, 8]),
            "INT64" => enc!(i64, vec![-(1 << 50), -1, 0, 1 << 50, 5, 6, 7, 8]),
            "FLOAT" | "FLOAT32" => enc!(f32, vec![-1.5, 0.0, 0.25, 3.0e8, 5.0, 6.0, 7.0, 8.0]),
            "DOUBLE" | "FLOAT64" => {
                enc!(f64, vec![-1.5e-3, 0.0, 0.1, 1.0e300, 5.0, 6.0, 7.0, 8.0])
            }
            _ => unreachable!(),
        }
    }

    #[test]
    fn every_format_both_byte_orders() {
        let d = tempfile::tempdir().unwrap();
        let formats = [
            "UCHAR",
            "UINT8",
            "CHAR",
            "INT8",
            "USHORT",
            "USHORT_12",
            "UINT16",
            "SHORT",
            "INT16",
            "UINT",
            "UINT32",
            "INT",
            "INT32",
            "UINT64",
            "INT64",
            "FLOAT",
            "FLOAT32",
            "DOUBLE",
            "FLOAT64",
        ];
        for ty in formats {
            for big in [false, true] {
                let (want, bytes) = typed(ty, big);
                let tag = format!("{ty}_{big}");
                write(d.path(), &format!("{tag}.raw"), &bytes);
                let order = if big { "BigEndian" } else { "littleendian" };
                let p = write(
                    d.path(),
                    &format!("{tag}.dat"),
                    format!(
                        "RawFile: {tag}.raw\nResolution: 2 2 2\nFormat: {}\nByteOrder: {order}\n",
                        ty.to_lowercase()
                    )
                    .as_bytes(),
                );
                let v = read(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{tag}: {e}"));
                assert_eq!(values(&v.samples), want, "{tag}");
                assert_eq!(
                    (v.dims, v.spacing, v.origin),
                    ([2, 2, 2], [1.0; 3], [0.0; 3])
                );
            }
        }
    }

    #[test]
    fn voreen_header_and_byte_offset() {
        let d = tempfile::tempdir().unwrap();
        let sub = d.path().join("data");
        std::fs::create_dir(&sub).unwrap();
        let mut raw = b"SKIPME".to_vec();
        raw.extend(0u8..24);
        write(&sub, "v.raw", &raw);
        let p = write(
            d.path(),
            "v.dat",
            b"ObjectFileName:\tdata/v.raw\r\nTaggedFileName: ---\r\nResolution:  2 3 4\r\nSliceThickness: 0.5 -1 2\r\nFormat: UCHAR\r\nNbrTags: 0\r\nObjectType: TEXTURE_VOLUME_OBJECT\r\nObjectModel: I\r\nGridType: EQUIDISTANT\r\nByteOffset: 6 # after the preamble\r\n\r\n# comment\r\n// another\r\nDataRange: 0 23\r\nEmpty:\r\n",
        );
        let v = read(&p, &ReadOptions::default()).unwrap();
        assert_eq!(v.dims, [2, 3, 4]);
        assert_eq!(v.spacing, [0.5, 1.0, 2.0]);
        assert_eq!(
            v.direction,
            [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]
        );
        assert_eq!(values(&v.samples), ramp(24));
        // Voreen's TransformMatrix: rows of the physical-to-world matrix.
        let p = write(
            d.path(),
            "t.dat",
            b"ObjectFileName: data/v.raw\nByteOffset: 6\nResolution: 2 3 4\nSliceThickness: 2 2 2\nFormat: UCHAR\nTransformMatrix: row0 0 -1 0 10\nTransformMatrix: row1 1 0 0 20\nTransformMatrix: row2 0 0 1 30\nTransformMatrix: row3 0 0 0 1\n",
        );
        let v = read(&p, &ReadOptions::default()).unwrap();
        assert_eq!((v.spacing, v.origin), ([2.0; 3], [10.0, 20.0, 30.0]));
        assert_eq!(
            v.direction,
            [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
        );
    }

    #[test]
    fn inviwo_geometry() {
        let d = tempfile::tempdir().unwrap();
        write(d.path(), "g.raw", &[0u8; 24 * 2]);
        let head = "RawFile: g.raw\nDimensions: 2 3 4\nFormat: UINT16\n";
        let dat =
            |name: &str, extra: &str| write(d.path(), name, format!("{head}{extra}").as_bytes());
        let o = ReadOptions::default();
        // Diagonal basis (extent = dims · spacing) and an offset of the box corner.
        let v = read(
            &dat("b.dat", "BasisVector1: 1 0 0\nBasisVector2: 0 6 0\nBasisVector3: 0 0 2\nOffset: -1 -3 -1\nSpacing: 9 9 9\n"),
            &o,
        )
        .unwrap();
        assert!(close(&v.spacing, &[0.5, 2.0, 0.5]), "{:?}", v.spacing);
        assert!(close(&v.origin, &[-0.75, -2.0, -0.75]), "{:?}", v.origin);
        assert_eq!(v.direction, IDENTITY);
        // A rotated basis: the rows of B are the BasisVector lines, its columns the axes.
        // Axis x along +y (length 2 over 2 samples), axis y along -x (3 over 3), z along z.
        let v = read(
            &dat(
                "r.dat",
                "BasisVector1: 0 -3 0\nBasisVector2: 2 0 0\nBasisVector3: 0 0 4\nOffset: 0 0 0\n",
            ),
            &o,
        )
        .unwrap();
        assert!(close(&v.spacing, &[1.0, 1.0, 1.0]), "{:?}", v.spacing);
        assert_eq!(
            v.direction,
            [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
        );
        assert!(close(&v.origin, &[-0.5, 0.5, 0.5]), "{:?}", v.origin);
        // World vectors (rows of the world matrix) translate and scale.
        let v = read(
            &dat("w.dat", "Spacing: 1 1 1\nWorldVector1: 2 0 0 5\nWorldVector2: 0 2 0 6\nWorldVector3: 0 0 2 7\nWorldVector4: 0 0 0 1\n"),
            &o,
        )
        .unwrap();
        assert_eq!((v.spacing, v.origin), ([2.0; 3], [5.0, 6.0, 7.0]));
        // Errors.
        assert!(
            err(
                read,
                &dat("e1.dat", "BasisVector1: 1 0 0\nBasisVector3: 0 0 1\n")
            )
            .contains("'BasisVector2' is missing")
        );
        assert!(
            err(
                read,
                &dat(
                    "e2.dat",
                    "BasisVector1: 1 0 0\nBasisVector2: 2 0 0\nBasisVector3: 0 0 1\n"
                )
            )
            .contains("degenerate")
        );
        assert!(err(read, &dat("e3.dat", "WorldVector4: 0 0 1 1\n")).contains("projective"));
        assert!(err(read, &dat("e4.dat", "Offset: 1 2\n")).contains("has 2 values, expected 3"));
        assert!(err(read, &dat("e5.dat", "Spacing: 1 0 1\n")).contains("value 2 is 0"));
        assert!(
            err(
                read,
                &dat("e6.dat", "Spacing: 1 1 1\nSliceThickness: 2 2 2\n")
            )
            .contains("are both given")
        );
        assert!(
            err(
                read,
                &dat("e7.dat", "Offset: 0 0 0\nTransformMatrix: row0 1 0 0 0\n")
            )
            .contains("keep one of the two")
        );
        assert!(
            err(read, &dat("e8.dat", "Offset: 0 x 0\n"))
                .contains("value 2 (\"x\") is not a finite number")
        );
    }

    #[test]
    fn old_binary_volumes() {
        let d = tempfile::tempdir().unwrap();
        let mut b = Vec::new();
        for x in [2u16, 3, 1] {
            b.extend(x.to_le_bytes());
        }
        for i in 0..6u16 {
            b.extend((i * 1000).to_le_bytes());
        }
        let p = write(d.path(), "beetle.dat", &b);
        let v = read(&p, &ReadOptions::default()).unwrap();
        assert_eq!(v.dims, [2, 3, 1]);
        assert_eq!(
            values(&v.samples),
            vec![0.0, 1000.0, 2000.0, 3000.0, 4000.0, 5000.0]
        );
        let m = err_with(read, &p, &limited(4));
        assert!(m.contains("over the limit of 4"), "{m}");
    }

    #[test]
    fn bad_inputs_are_clear_errors() {
        let d = tempfile::tempdir().unwrap();
        write(d.path(), "eight.raw", &[0u8; 8]);
        let cases: [(&str, &str, &str); 18] = [
            (
                "noname.dat",
                "Resolution: 2 2 2\nFormat: UCHAR\n",
                "'ObjectFileName' is missing",
            ),
            (
                "nores.dat",
                "ObjectFileName: eight.raw\nFormat: UCHAR\n",
                "'Resolution' is missing",
            ),
            (
                "nofmt.dat",
                "ObjectFileName: eight.raw\nResolution: 2 2 2\n",
                "'Format' is missing",
            ),
            (
                "res2.dat",
                "ObjectFileName: eight.raw\nResolution: 2 2\nFormat: UCHAR\n",
                "has 2 values, expected 3",
            ),
            (
                "res0.dat",
                "ObjectFileName: eight.raw\nResolution: 2 0 2\nFormat: UCHAR\n",
                "value 2 (\"0\") is not a positive integer",
            ),
            (
                "resx.dat",
                "ObjectFileName: eight.raw\nResolution: 2 two 2\nFormat: UCHAR\n",
                "value 2 (\"two\") is not a positive integer",
            ),
            (
                "fmt.dat",
                "ObjectFileName: eight.raw\nResolution: 2 2 2\nFormat: QUAD\n",
                "unknown format 'QUAD'",
            ),
            (
                "vec.dat",
                "ObjectFileName: eight.raw\nResolution: 2 2 2\nFormat: Vec3UINT8\n",
                "unsupported: 'Format: Vec3UINT8'",
            ),
            (
                "half.dat",
                "ObjectFileName: eight.raw\nResolution: 2 2 2\nFormat: FLOAT16\n",
                "unsupported: 'Format: FLOAT16'",
            ),
            (
                "rgb.dat",
                "ObjectFileName: eight.raw\nResolution: 2 2 2\nFormat: UCHAR\nObjectModel: RGB\n",
                "'ObjectModel: RGB'",
            ),
            (
                "order.dat",
                "ObjectFileName: eight.raw\nResolution: 2 2 2\nFormat: UCHAR\nByteOrder: Middle\n",
                "neither LittleEndian nor BigEndian",
            ),
            (
                "seq.dat",
                "ObjectFileName: eight.raw\nResolution: 2 2 2\nFormat: UCHAR\nSequences: 3\n",
                "3 volumes in one file",
            ),
            (
                "datfile.dat",
                "DatFile: a.dat\n",
                "a sequence of .dat files",
            ),
            (
                "trunc.dat",
                "ObjectFileName: eight.raw\nResolution: 3 3 3\nFormat: UCHAR\n",
                "need 27 bytes, got 8",
            ),
            (
                "long.dat",
                "ObjectFileName: eight.raw\nResolution: 2 2 1\nFormat: UCHAR\n",
                "data too long",
            ),
            (
                "offs.dat",
                "ObjectFileName: eight.raw\nResolution: 2 2 2\nFormat: UCHAR\nByteOffset: 4\n",
                "after a ByteOffset of 4 need 12 bytes, got 8",
            ),
            (
                "huge.dat",
                "ObjectFileName: eight.raw\nResolution: 100000 100000 100000\nFormat: UCHAR\n",
                "more than the 2147483647",
            ),
            (
                "twice.dat",
                "ObjectFileName: eight.raw\nResolution: 2 2 2\nFormat: UCHAR\nformat: USHORT\n",
                "'format: USHORT' contradicts 'Format: UCHAR' on line 3",
            ),
        ];
        for (name, text, want) in cases {
            let p = write(d.path(), name, text.as_bytes());
            let m = err(read, &p);
            assert!(m.contains(want), "{name}: {m}");
        }
        let p = write(
            d.path(),
            "mem.dat",
            b"ObjectFileName: eight.raw\nResolution: 1000 1000 1000\nFormat: FLOAT\n",
        );
        let m = err_with(read, &p, &limited(1 << 20));
        assert!(m.contains("over the limit of 1048576"), "{m}");
        let p = write(
            d.path(),
            "missing.dat",
            b"ObjectFileName: nowhere.raw\nResolution: 2 2 2\nFormat: UCHAR\n",
        );
        let m = err(read, &p);
        assert!(
            m.contains("nowhere.raw (data file of") && m.contains("cannot open"),
            "{m}"
        );
        let p = write(d.path(), "nocolon.dat", b"ObjectFileName eight.raw\n");
        assert!(err(read, &p).contains("line 1: not a .dat header"));
        let p = write(
            d.path(),
            "nocolon2.dat",
            b"Format: UCHAR\nResolution 2 2 2\n",
        );
        assert!(err(read, &p).contains("line 2: expected 'Key: value'"));
        let p = write(d.path(), "nul.dat", b"ObjectFileName: a\0b\n");
        assert!(err(read, &p).contains("NUL bytes"));
        let p = write(d.path(), "empty.dat", b"");
        assert!(err(read, &p).contains("'ObjectFileName' is missing"));
        let big = vec![b'a'; (1 << 20) + 10];
        assert!(
            err(read, &write(d.path(), "big.dat", &big))
                .contains("too long for a .dat text header")
        );
        // Non-finite samples are a volume error naming the file.
        write(d.path(), "nan.raw", &[0, 0, 0xc0, 0x7f, 0, 0, 0, 0]);
        let p = write(
            d.path(),
            "nan.dat",
            b"ObjectFileName: nan.raw\nResolution: 1 1 2\nFormat: FLOAT\n",
        );
        refuses_non_finite(&p);
    }

    const VALID: &str = "RawFile: d.raw\nResolution: 2 3 2\nFormat: UINT16\nByteOrder: BigEndian\nByteOffset: 2\nBasisVector1: 2 0 0\nBasisVector2: 0 3 0\nBasisVector3: 0 0 2\nOffset: -1 -1 -1\nWorldVector1: 1 0 0 0\nWorldVector4: 0 0 0 1\nSequences: 1\n";

    #[test]
    fn fuzzed_files_never_panic() {
        fuzz_random_bytes(read, "r.dat", &[b"", b"RawFile: d.raw\n"], |d| {
            write(d, "d.raw", &[1u8; 26]);
        });
        fuzz_mutated(read, "m.dat", 4, |_, extra, d| {
            write(d, "d.raw", &vec![1u8; 26 + extra]);
            (VALID.as_bytes().to_vec(), Vec::new())
        });
    }
}
