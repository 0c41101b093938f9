//! What the unit tests of every reader share: files in a temporary folder, compressed payloads,
//! samples as numbers, encoded test values, the promise every error message keeps (one line
//! that names the file), the checks every reader gets (non-finite samples, overlong header
//! lines) and the fuzz tests of the file readers.

use std::io::Write;
use std::path::{Path, PathBuf};

use flate2::Compression;
use flate2::write::ZlibEncoder;
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::TestRunner;

use super::{IoError, LoadOptions, NonFinite, RawVolume, ReadOptions, load};
use crate::volume::RawSamples;

/// A reader's entry point, e.g. `nrrd::read`.
pub(crate) type Reader = fn(&Path, &ReadOptions) -> Result<RawVolume, IoError>;

/// `bytes` gzip-compressed in memory (the fuzzing harness makes its `.gz` inputs the same way).
pub(crate) use crate::harness::gzip as gz;
/// A zip archive of `(name, bytes)` members, each stored or deflated as `method` says.
pub(crate) use crate::harness::zip_of;

/// Writes `bytes` to `dir/name` and returns the path.
pub(crate) fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// `bytes` as one zlib stream (MetaImage's `CompressedData`).
pub(crate) fn zlib(b: &[u8]) -> Vec<u8> {
    let mut e = ZlibEncoder::new(Vec::new(), Compression::fast());
    e.write_all(b).unwrap();
    e.finish().unwrap()
}

/// Every sample as `f64`, in storage order.
pub(crate) fn values(s: &RawSamples) -> Vec<f64> {
    (0..s.len()).map(|i| s.get(i)).collect()
}

/// The samples `read` gives for `p` with default options, as numbers in storage order.
pub(crate) fn samples(read: Reader, p: &Path) -> Vec<f64> {
    values(&read(p, &ReadOptions::default()).unwrap().samples)
}

/// `0, 1, …, n − 1` as numbers: the samples of a file of `n` bytes `0..n` read as `u8`.
pub(crate) fn ramp(n: u8) -> Vec<f64> {
    (0..n).map(f64::from).collect()
}

/// Default read options with the memory limit `max_bytes`.
pub(crate) fn limited(max_bytes: u64) -> ReadOptions {
    ReadOptions {
        max_bytes,
        raw: None,
        non_finite: Default::default(),
        frame: None,
        series: None,
        acquisition: None,
        level: None,
    }
}

/// The message of the error `read` (a reader's entry point, e.g. `nrrd::read`) must give for
/// `p` with default options: it is one line and names the file.
pub(crate) fn err(
    read: impl Fn(&Path, &ReadOptions) -> Result<RawVolume, IoError>,
    p: &Path,
) -> String {
    err_with(read, p, &ReadOptions::default())
}

/// [`err`] with the read options `o`.
pub(crate) fn err_with(
    read: impl Fn(&Path, &ReadOptions) -> Result<RawVolume, IoError>,
    p: &Path,
    o: &ReadOptions,
) -> String {
    match read(p, o) {
        Ok(_) => panic!("{} read without error", p.display()),
        Err(e) => {
            let m = e.to_string();
            assert!(!m.contains('\n'), "multi-line message: {m}");
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            assert!(m.contains(&name), "message does not name {name}: {m}");
            m
        }
    }
}

/// A sample type of the test files: its bytes in either order, and its value.
pub(crate) trait Sample: Copy {
    fn bytes(self, big: bool) -> Vec<u8>;
    fn value(self) -> f64;
}

macro_rules! sample {
    ($($t:ty),*) => {$(
        impl Sample for $t {
            fn bytes(self, big: bool) -> Vec<u8> {
                if big {
                    self.to_be_bytes().to_vec()
                } else {
                    self.to_le_bytes().to_vec()
                }
            }
            fn value(self) -> f64 {
                self as f64
            }
        }
    )*};
}
sample!(u8, i8, u16, i16, u32, i32, u64, i64, f32, f64);

/// The values `v` as numbers, and as the bytes a file holds them in (`big`: big-endian).
pub(crate) fn encoded<T: Sample>(v: Vec<T>, big: bool) -> (Vec<f64>, Vec<u8>) {
    (
        v.iter().map(|x| x.value()).collect(),
        v.iter().flat_map(|x| x.bytes(big)).collect(),
    )
}

/// Checks that [`load`] of `p` (a file whose samples include a NaN or an infinity) keeps them as
/// no data by default, and with [`NonFinite::Reject`] refuses the file with a volume error that
/// starts with the file's path and says `non-finite`.
pub(crate) fn refuses_non_finite(p: &Path) {
    let v = load(p, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(v.no_data() > 0, "{}: no sample without data", p.display());
    let (lo, hi) = v.data_range();
    assert!(lo.is_finite() && hi.is_finite(), "range {lo}..{hi}");
    let reject = LoadOptions {
        read: ReadOptions {
            non_finite: NonFinite::Reject,
            ..ReadOptions::default()
        },
        ..LoadOptions::default()
    };
    let m = load(p, &reject).unwrap_err().to_string();
    assert!(
        m.starts_with(&p.display().to_string()) && m.contains("non-finite"),
        "{m}"
    );
}

/// Checks that `read` refuses `dir/name`, the line `first` followed by a 70 KiB line, at line 2
/// for being longer than the header line cap.
pub(crate) fn refuses_long_line(read: Reader, dir: &Path, name: &str, first: &str) {
    let mut b = format!("{first}\n").into_bytes();
    b.extend(std::iter::repeat_n(b'x', 70 << 10));
    let m = err(read, &write(dir, name, &b));
    assert!(m.contains("line 2: is longer than"), "{m}");
}

/// Writes `bytes` to `dir/name` and reads it with `read` and with [`load`]: whatever the bytes,
/// both must return, never panic.
fn survives(read: Reader, dir: &Path, name: &str, bytes: &[u8]) {
    let p = write(dir, name, bytes);
    let _ = read(&p, &ReadOptions::default());
    let _ = load(&p, &LoadOptions::default());
}

/// A property test of 200 cases over the inputs `strategy` draws, each run by `case` in a fresh
/// temporary folder; panics with the smallest failing input found.
fn fuzz<S: Strategy>(strategy: S, case: impl Fn(S::Value, &Path)) {
    TestRunner::new(ProptestConfig::with_cases(200))
        .run(&strategy, |v| {
            let d = tempfile::tempdir().unwrap();
            case(v, d.path());
            Ok(())
        })
        .unwrap();
}

/// Fuzzes a file reader with random bytes (0 to 399 of them) after one of `heads` (include
/// `b""` for pure noise), written as `name` in a folder `setup` prepares (e.g. with the data
/// file a header names).
pub(crate) fn fuzz_random_bytes(read: Reader, name: &str, heads: &[&[u8]], setup: fn(&Path)) {
    fuzz(
        (vec(any::<u8>(), 0..400), 0..heads.len()),
        |(bytes, h), dir| {
            setup(dir);
            survives(read, dir, name, &[heads[h], &bytes].concat());
        },
    );
}

/// Fuzzes a file reader with mutated good files, written as `name`: `valid(variant, extra,
/// dir)` makes a good file as the bytes to mutate and a tail kept as it is (`extra` in
/// `0..max_extra` varies the data's length; `dir` is the folder, for data files the header
/// names), and 1 to 5 edits each overwrite, remove or insert a byte of the first part (at a
/// position `0..400` modulo its length plus one).
pub(crate) fn fuzz_mutated(
    read: Reader,
    name: &str,
    max_extra: usize,
    valid: impl Fn(bool, usize, &Path) -> (Vec<u8>, Vec<u8>),
) {
    let edits = vec((0usize..400, any::<u8>(), 0u8..3), 1..6);
    fuzz(
        (edits, 0..max_extra, any::<bool>()),
        |(edits, extra, variant), dir| {
            let (mut h, tail) = valid(variant, extra, dir);
            for (pos, byte, kind) in edits {
                let pos = pos % (h.len() + 1);
                match kind {
                    0 if pos < h.len() => h[pos] = byte,
                    1 if pos < h.len() => {
                        h.remove(pos);
                    }
                    _ => h.insert(pos, byte),
                }
            }
            h.extend(tail);
            survives(read, dir, name, &h);
        },
    );
}
