//! Headerless raw samples, described on the command line (`--dims X,Y,Z --type T [--endian E]
//! [--offset N] [--spacing X,Y,Z]`).
//!
//! What is read, and how:
//!
//! * The file holds `offset` bytes bravais skips (a header it does not parse), then exactly
//!   `X·Y·Z` samples of the given type and byte order, x fastest, then y, then z. Fewer bytes are
//!   [`IoError::TooShort`]; more are [`IoError::TooLong`], whose message says how many bytes are
//!   extra, in case they are a header that `--offset` should skip.
//! * A name ending in `.gz` (e.g. `.raw.gz`) whose file starts with the gzip magic is
//!   decompressed while it is read (concatenated gzip members too); the offset then counts bytes
//!   of the decompressed stream. Any other file is read as it is.
//! * Every axis needs at least one sample; the spacing must be positive and finite. The origin
//!   is 0 and the axes are axis-aligned.

use std::io::{self, BufRead, BufReader, Read};
use std::path::Path;

use flate2::read::MultiGzDecoder;

use super::decode::{open_sized, unsupported};
use super::{
    Elem, IoError, MAX_DEFLATE_RATIO, RawVolume, ReadOptions, check_size, decode, describe,
    read_exact_stream,
};

/// The layout of a headerless raw file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawSpec {
    /// Samples per axis, x fastest.
    pub dims: [usize; 3],
    /// Element type.
    pub elem: Elem,
    /// Byte order of multi-byte elements.
    pub big_endian: bool,
    /// Bytes to skip at the start of the file (a header bravais does not parse).
    pub offset: u64,
    /// Sample spacing per axis.
    pub spacing: [f64; 3],
}

/// Reads a headerless raw file laid out as `spec` says.
pub fn read(path: &Path, spec: &RawSpec, opts: &ReadOptions) -> Result<RawVolume, IoError> {
    let file = path.display().to_string();
    // Layouts no file can have: (refused, option, its value, why, what to do).
    let refusals = [
        (
            spec.dims.contains(&0),
            "--dims",
            spec.dims.map(|d| d.to_string()),
            "an axis of 0 samples",
            "give every axis at least 1 sample",
        ),
        (
            spec.spacing.iter().any(|s| !(s.is_finite() && *s > 0.0)),
            "--spacing",
            spec.spacing.map(|s| s.to_string()),
            "a spacing that is not positive and finite",
            "give positive sample spacings, e.g. --spacing 1,1,2.5",
        ),
    ];
    for (refused, option, value, why, hint) in refusals {
        if refused {
            let feature = format!("{option} {} ({why})", value.join(","));
            return Err(unsupported(&file, feature, hint));
        }
    }
    let sizes = spec.dims.map(|d| d as u64);
    let count = check_size(
        path,
        &sizes,
        spec.elem,
        opts,
        "crop the volume, or read a part of it with a smaller --dims and an --offset",
    )?;
    let need = count * spec.elem.size() as u64;
    let desc = describe(&sizes, spec.elem);
    let off = spec.offset;
    let expected = off.checked_add(need).ok_or_else(|| IoError::Unsupported {
        file: file.clone(),
        feature: format!("--offset {off} (past any file size)"),
        hint: "give the size of the header to skip in bytes".into(),
    })?;

    let (f, len) = open_sized(path, &file)?;
    let read_err = |source| IoError::Read {
        file: file.clone(),
        source,
    };
    let mut r = BufReader::with_capacity(1 << 16, f);
    let gz_name = path
        .file_name()
        .is_some_and(|n| n.to_string_lossy().to_ascii_lowercase().ends_with(".gz"));
    let gzip = gz_name && r.fill_buf().map_err(read_err)?.starts_with(&[0x1f, 0x8b]);

    let short = |got: u64| IoError::TooShort {
        file: file.clone(),
        what: if off > 0 {
            format!("--offset {off} and {desc}")
        } else {
            desc.clone()
        },
        expected,
        got,
    };
    let long = |got: u64| IoError::TooLong {
        file: file.clone(),
        what: format!(
            "{desc} after --offset {off} (if the file starts with a {n}-byte header, skip it with --offset {n}; else check --dims and --type)",
            n = got - need
        ),
        expected,
        got,
    };
    // Sizes in messages count the offset too.
    let whole_file = |e| match e {
        IoError::TooShort { got, .. } => short(got + off),
        IoError::TooLong { got, .. } => long(got.saturating_add(off)),
        e => e,
    };

    if !gzip {
        // The size is known: refuse a wrong one before reading anything.
        if len < expected {
            return Err(short(len));
        }
        if len > expected {
            return Err(long(len));
        }
        io::copy(&mut (&mut r).take(off), &mut io::sink()).map_err(read_err)?;
        let bytes = read_exact_stream(r, need, need, &file, &desc, false).map_err(whole_file)?;
        return Ok(volume(spec, &bytes));
    }

    let mut z = MultiGzDecoder::new(r);
    let skipped = io::copy(&mut (&mut z).take(off), &mut io::sink())
        .map_err(|e| IoError::stream(&file, true, e))?;
    if skipped < off {
        return Err(short(skipped));
    }
    let cap = len.saturating_mul(MAX_DEFLATE_RATIO);
    let bytes = read_exact_stream(z, need, cap, &file, &desc, true).map_err(whole_file)?;
    Ok(volume(spec, &bytes))
}

fn volume(spec: &RawSpec, bytes: &[u8]) -> RawVolume {
    RawVolume::cc(
        spec.dims,
        spec.spacing,
        [0.0; 3],
        decode(bytes, spec.elem, spec.big_endian),
    )
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::volume::VoxelType;
    use crate::volume::io::test_support::{
        encoded, err_with as one_line_err, gz, limited, values, write,
    };

    fn spec(dims: [usize; 3], elem: Elem, big_endian: bool) -> RawSpec {
        RawSpec {
            dims,
            elem,
            big_endian,
            offset: 0,
            spacing: [1.0; 3],
        }
    }

    /// The error of reading `p` as `s` says: one line that starts with the file's name.
    fn err(p: &Path, s: &RawSpec, opts: &ReadOptions) -> String {
        let m = one_line_err(|p, o| read(p, s, o), p, opts);
        assert!(m.starts_with(&p.display().to_string()), "{m}");
        m
    }

    /// 24 values of each type and their bytes.
    fn typed(elem: Elem, big: bool) -> (Vec<f64>, Vec<u8>) {
        macro_rules! enc {
            ($t:ty) => {
                encoded((0..24).map(|i| (i * 5 % 24) as $t).collect(), big)
            };
        }
        match elem {
            Elem::U8 => enc!(u8),
            Elem::I8 => enc!(i8),
            Elem::U16 => enc!(u16),
            Elem::I16 => enc!(i16),
            Elem::U32 => enc!(u32),
            Elem::I32 => enc!(i32),
            Elem::U64 => enc!(u64),
            Elem::I64 => enc!(i64),
            Elem::F32 => enc!(f32),
            Elem::F64 => enc!(f64),
        }
    }

    use Elem::*;
    const ELEMS: [Elem; 10] = [U8, I8, U16, I16, U32, I32, U64, I64, F32, F64];

    #[test]
    fn every_type_both_byte_orders_plain_and_gzip_with_offset() {
        let d = tempfile::tempdir().unwrap();
        for elem in ELEMS {
            for big in [false, true] {
                for offset in [0u64, 7] {
                    let (want, bytes) = typed(elem, big);
                    let mut b = vec![0xaa; offset as usize];
                    b.extend(&bytes);
                    let s = RawSpec {
                        offset,
                        spacing: [0.5, 1.0, 2.0],
                        ..spec([4, 3, 2], elem, big)
                    };
                    for (name, file) in [("v.raw", b.clone()), ("v.raw.gz", gz(&b))] {
                        let p = write(d.path(), name, &file);
                        let v = read(&p, &s, &ReadOptions::default())
                            .unwrap_or_else(|e| panic!("{elem:?} {big} {name}: {e}"));
                        assert_eq!(v.dims, [4, 3, 2]);
                        assert_eq!(v.spacing, [0.5, 1.0, 2.0]);
                        assert_eq!(v.origin, [0.0; 3]);
                        assert_eq!(values(&v.samples), want, "{elem:?} {big} {name}");
                    }
                }
            }
        }
        // A .gz name without the gzip magic is read as it is; a gzip file without a .gz name
        // is raw bytes too.
        let (want, bytes) = typed(Elem::U8, false);
        let p = write(d.path(), "plain.gz", &bytes);
        let s = spec([4, 3, 2], Elem::U8, false);
        assert_eq!(
            values(&read(&p, &s, &ReadOptions::default()).unwrap().samples),
            want
        );
        let z = gz(&bytes);
        let p = write(d.path(), "packed.raw", &z);
        let n = z.len();
        let v = read(
            &p,
            &spec([n, 1, 1], Elem::U8, false),
            &ReadOptions::default(),
        )
        .unwrap();
        assert_eq!(v.samples.voxel_type(), VoxelType::U8);
        // Concatenated gzip members.
        let mut two = gz(&bytes[..10]);
        two.extend(gz(&bytes[10..]));
        let p = write(d.path(), "two.raw.gz", &two);
        assert_eq!(
            values(&read(&p, &s, &ReadOptions::default()).unwrap().samples),
            want
        );
    }

    #[test]
    fn wrong_sizes_are_clear_errors() {
        let d = tempfile::tempdir().unwrap();
        let o = ReadOptions::default();
        let s = spec([4, 3, 2], Elem::U16, false);
        let (_, bytes) = typed(Elem::U16, false);
        for name in ["w.raw", "w.raw.gz"] {
            let pack = |b: &[u8]| {
                if name.ends_with(".gz") {
                    gz(b)
                } else {
                    b.to_vec()
                }
            };
            let p = write(d.path(), name, &pack(&bytes[..47]));
            let m = err(&p, &s, &o);
            assert!(
                m.contains("data too short: 4×3×2 u16 samples need 48 bytes, got 47"),
                "{m}"
            );
            let mut long = vec![0u8; 100];
            long.extend(&bytes);
            let p = write(d.path(), name, &pack(&long));
            let m = err(&p, &s, &o);
            assert!(
                m.contains("data too long: 4×3×2 u16 samples after --offset 0 (if the file starts with a 100-byte header, skip it with --offset 100; else check --dims and --type) need 48 bytes, got 148"),
                "{m}"
            );
            let with_offset = RawSpec { offset: 60, ..s };
            let m = err(&p, &with_offset, &o);
            assert!(
                m.contains("skip it with --offset 100;") && m.contains("got 148"),
                "{m}"
            );
            let with_offset = RawSpec { offset: 120, ..s };
            let m = err(&p, &with_offset, &o);
            assert!(
                m.contains("--offset 120 and 4×3×2 u16 samples need 168 bytes, got 148"),
                "{m}"
            );
            let with_offset = RawSpec { offset: 1000, ..s };
            assert!(err(&p, &with_offset, &o).contains("need 1048 bytes, got 148"));
        }
        let p = write(d.path(), "x.raw", &bytes);
        let cases = [
            (
                spec([4, 0, 2], Elem::U16, false),
                "--dims 4,0,2 (an axis of 0 samples)",
            ),
            (
                RawSpec {
                    spacing: [1.0, 0.0, 1.0],
                    ..s
                },
                "--spacing 1,0,1",
            ),
            (
                RawSpec {
                    spacing: [1.0, f64::NAN, -1.0],
                    ..s
                },
                "not positive and finite",
            ),
            (
                spec([1 << 20, 1 << 20, 1 << 20], Elem::U8, false),
                "more than the 2147483647",
            ),
            (
                RawSpec {
                    offset: u64::MAX,
                    ..s
                },
                "--offset 18446744073709551615",
            ),
        ];
        for (sp, want) in cases {
            let m = err(&p, &sp, &o);
            assert!(m.contains(want), "want '{want}': {m}");
        }
        let small = limited(1 << 20);
        let m = err(&p, &spec([1024, 1024, 1024], Elem::F32, false), &small);
        assert!(
            m.contains("over the limit of 1048576") && m.contains("--max-memory"),
            "{m}"
        );
        // A corrupt or truncated gzip stream.
        let p = write(d.path(), "c.raw.gz", b"\x1f\x8b\x08\x00garbage garbage");
        assert!(err(&p, &s, &o).contains("gzip data is corrupt"));
        let z = gz(&bytes);
        let p = write(d.path(), "t.raw.gz", &z[..z.len() - 6]);
        err(&p, &s, &o);
        let p = d.path().join("missing.raw");
        assert!(err(&p, &s, &o).contains("cannot open"));
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 100, ..ProptestConfig::default() })]

        #[test]
        fn random_files_and_specs_never_panic(
            bytes in proptest::collection::vec(any::<u8>(), 0..300),
            dims in [1usize..12, 1usize..12, 1usize..12],
            elem in 0usize..10,
            offset in 0u64..64,
            gzip in any::<bool>(),
        ) {
            let d = tempfile::tempdir().unwrap();
            let mut b = if gzip { vec![0x1f, 0x8b] } else { Vec::new() };
            b.extend(bytes);
            let p = write(d.path(), "r.raw.gz", &b);
            let s = RawSpec { offset, ..spec(dims, ELEMS[elem], false) };
            let _ = read(&p, &s, &ReadOptions::default());
        }
    }
}
