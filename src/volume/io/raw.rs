//! Headerless raw samples, described on the command line (`--dims X,Y,Z --type T [--endian E]`).

use std::path::Path;

use super::{Elem, IoError, RawVolume, ReadOptions};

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

/// Reads the file (not written yet).
pub fn read(path: &Path, _spec: &RawSpec, _opts: &ReadOptions) -> Result<RawVolume, IoError> {
    Err(IoError::Unsupported {
        file: path.display().to_string(),
        feature: "this format".into(),
        hint: "not implemented yet".into(),
    })
}
