//! Headerless raw files that do not match their `--dims --type`, and bad raw flags.

use std::io::Write;

use flate2::Compression;
use flate2::write::GzEncoder;

use super::*;

/// Runs `bravais info ARGS…` and checks that it fails with exit code 2 and one stderr line
/// containing `needle`, for flag errors that are not about a file.
fn expect_flag_error(args: &[&str], needle: &str) {
    let err = refused(&bravais(&[&["info"], args].concat()), &format!("{args:?}"));
    let line = err.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    assert!(
        line.contains("error") && line.contains(needle),
        "{args:?}: the first line must say '{needle}': {err}"
    );
}

#[test]
fn too_short() {
    let d = scratch();
    let p = put(d.path(), "short.raw", &[0u8; 1000]);
    expect_bad(
        &p,
        &["--dims", "10,10,10", "--type", "u16"],
        "data too short",
    );
}

#[test]
fn too_long_suggests_offset() {
    let d = scratch();
    let p = put(d.path(), "long.raw", &[0u8; 1100]);
    expect_bad(
        &p,
        &["--dims", "10,10,10", "--type", "u8"],
        "skip it with --offset 100",
    );
    // With the offset it reads.
    ok(&bravais(&[
        "info",
        s(&p),
        "--dims",
        "10,10,10",
        "--type",
        "u8",
        "--offset",
        "100",
    ]));
}

#[test]
fn corrupt_gzip() {
    let d = scratch();
    let mut e = GzEncoder::new(Vec::new(), Compression::fast());
    e.write_all(&[5u8; 1000]).unwrap();
    let z = e.finish().unwrap();
    let p = put(d.path(), "cut.raw.gz", &z[..z.len() - 8]);
    expect_bad(
        &p,
        &["--dims", "10,10,10", "--type", "u8"],
        "gzip data is corrupt",
    );
}

#[test]
fn zero_dims() {
    let d = scratch();
    let p = put(d.path(), "zero.raw", &[0u8; 100]);
    expect_bad(
        &p,
        &["--dims", "10,0,10", "--type", "u8"],
        "--dims 10,0,10 (an axis of 0 samples)",
    );
}

#[test]
fn huge_dims_over_the_memory_limit() {
    let d = scratch();
    let p = put(d.path(), "huge.raw", &[0u8; 100]);
    expect_bad(
        &p,
        &[
            "--dims",
            "1000,1000,1000",
            "--type",
            "f32",
            "--max-memory",
            "1M",
        ],
        "bytes of memory, over the limit of 1048576",
    );
    expect_bad(
        &p,
        &["--dims", "100000,100000,100000", "--type", "u8"],
        "more than the 2147483647",
    );
}

#[test]
fn bad_raw_flags() {
    let d = scratch();
    let p = put(d.path(), "x.raw", &[0u8; 8]);
    let f = p.to_str().unwrap();
    expect_flag_error(
        &[f, "--dims", "2,2,2"],
        "needs both --dims X,Y,Z and --type T",
    );
    expect_flag_error(&[f, "--type", "u8"], "needs both --dims X,Y,Z and --type T");
    expect_flag_error(&[f, "--offset", "4"], "give --dims X,Y,Z and --type T");
    expect_flag_error(
        &[f, "--dims", "2,2,2", "--type", "q7"],
        "unknown voxel type 'q7'",
    );
    expect_flag_error(
        &[f, "--dims", "2,2", "--type", "u8"],
        "exactly three numbers",
    );
    // A .raw file without any description.
    expect_bad(&p, &[], "--dims X,Y,Z --type");
}
