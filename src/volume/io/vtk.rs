//! Reader in progress (issue 7).

use std::path::Path;

use super::{IoError, RawVolume, ReadOptions};

/// Reads the file (not written yet).
pub fn read(path: &Path, _opts: &ReadOptions) -> Result<RawVolume, IoError> {
    Err(IoError::Unsupported {
        file: path.display().to_string(),
        feature: "this format".into(),
        hint: "not implemented yet".into(),
    })
}
