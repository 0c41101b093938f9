//! Malformed files for this reader (filled in with the reader).

use super::*;

#[test]
fn truncated_nifti_fails_cleanly() {
    let d = scratch();
    let p = put(d.path(), "short.nii", &[0u8; 100]);
    expect_bad(&p, &[], "");
}
