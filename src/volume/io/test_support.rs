//! What the unit tests of every reader share: files in a temporary folder, compressed payloads,
//! samples as numbers, encoded test values, and the promise every error message keeps (one line
//! that names the file).

use std::io::Write;
use std::path::{Path, PathBuf};

use flate2::Compression;
use flate2::write::ZlibEncoder;

use super::{IoError, RawVolume, ReadOptions};
use crate::volume::RawSamples;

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

/// Default read options with the memory limit `max_bytes`.
pub(crate) fn limited(max_bytes: u64) -> ReadOptions {
    ReadOptions {
        max_bytes,
        raw: None,
        non_finite: Default::default(),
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
