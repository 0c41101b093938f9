//! Malformed volume files, one module per reader: each must make `bravais info` exit with code 2
//! and one error line that names the file and the problem, never a panic, and never allocate
//! past the memory limit (`--max-memory`).

use std::path::{Path, PathBuf};

mod common;
use common::run::{bravais, file_error, ok, refused, s};

#[path = "bad_inputs/dat.rs"]
mod dat;
#[path = "bad_inputs/mhd.rs"]
mod mhd;
#[path = "bad_inputs/nifti.rs"]
mod nifti;
#[path = "bad_inputs/npy.rs"]
mod npy;
#[path = "bad_inputs/nrrd.rs"]
mod nrrd;
#[path = "bad_inputs/raw.rs"]
mod raw;
#[path = "bad_inputs/vtk.rs"]
mod vtk;
#[path = "bad_inputs/zarr.rs"]
mod zarr;

/// A fresh temporary folder for one test's files.
pub fn scratch() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary folder")
}

/// Writes `bytes` to `dir/name` and returns the path.
pub fn put(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("write test file");
    p
}

/// Runs `bravais info FILE EXTRA…` and checks that it fails cleanly: exit code 2, exactly one
/// line on stderr, `bravais: error: ` followed by the file's path (`names`, default `file`),
/// containing `needle` (case-insensitive), and nothing on stdout.
pub fn expect_bad_named(file: &Path, names: &Path, extra: &[&str], needle: &str) {
    let out = bravais(&[&["info", s(file)], extra].concat());
    file_error(
        &out,
        &format!("{} {extra:?}", file.display()),
        names,
        needle,
    );
}

/// [`expect_bad_named`] where the message names `file` itself.
pub fn expect_bad(file: &Path, extra: &[&str], needle: &str) {
    expect_bad_named(file, file, extra, needle);
}
