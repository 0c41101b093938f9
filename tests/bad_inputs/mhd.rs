//! Malformed MetaImage files.

use std::io::Write;

use super::{expect_bad, expect_bad_named, put, scratch};

/// An `.mha`: the header `fields`, `ElementDataFile = LOCAL`, then `data`.
fn mha(dir: &std::path::Path, name: &str, fields: &str, data: &[u8]) -> std::path::PathBuf {
    let mut b = format!("ObjectType = Image\n{fields}\nElementDataFile = LOCAL\n").into_bytes();
    b.extend_from_slice(data);
    put(dir, name, &b)
}

const GOOD: &str = "NDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementSpacing = 1 1 1";

fn zlib(b: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(b).unwrap();
    e.finish().unwrap()
}

#[test]
fn truncated_data() {
    let d = scratch();
    expect_bad(
        &mha(d.path(), "t.mha", GOOD, &[1u8; 63]),
        &[],
        "need 64 bytes, got 63",
    );
    put(d.path(), "short.raw", &[1u8; 10]);
    let h = put(
        d.path(),
        "short.mhd",
        format!("{GOOD}\nElementDataFile = short.raw\n").as_bytes(),
    );
    expect_bad_named(
        &h,
        &d.path().join("short.raw"),
        &[],
        "need 64 bytes, got 10",
    );
}

#[test]
fn wrong_sizes() {
    let d = scratch();
    expect_bad(
        &mha(d.path(), "l.mha", GOOD, &[1u8; 65]),
        &[],
        "data too long",
    );
    let f = GOOD.replace("DimSize = 4 4 4", "DimSize = 4 4");
    expect_bad(
        &mha(d.path(), "d.mha", &f, &[1u8; 16]),
        &[],
        "has 2 entries but 'NDims' is 3",
    );
    let f = GOOD.replace("NDims = 3\nDimSize = 4 4 4", "NDims = 2\nDimSize = 8 8");
    expect_bad(&mha(d.path(), "2d.mha", &f, &[1u8; 64]), &[], "a 2D image");
}

#[test]
fn bad_first_line() {
    let d = scratch();
    expect_bad(
        &put(d.path(), "b.mhd", b"\x89PNG\r\n\x1a\n"),
        &[],
        "not a MetaImage header",
    );
    expect_bad(&put(d.path(), "e.mhd", b""), &[], "the file is empty");
    expect_bad(
        &put(d.path(), "n.mhd", b"ObjectType = Image\nNDims = 3\n"),
        &[],
        "'ElementDataFile' is missing",
    );
}

#[test]
fn unknown_type() {
    let d = scratch();
    let f = GOOD.replace("MET_UCHAR", "MET_QUAD");
    expect_bad(
        &mha(d.path(), "t.mha", &f, &[1u8; 64]),
        &[],
        "unknown type 'MET_QUAD'",
    );
    let f = format!("{GOOD}\nElementNumberOfChannels = 3");
    expect_bad(
        &mha(d.path(), "c.mha", &f, &[1u8; 192]),
        &[],
        "3 channels per voxel",
    );
}

#[test]
fn huge_declared_dims_hit_the_memory_limit() {
    let d = scratch();
    let f = "NDims = 3\nDimSize = 1000 1000 1000\nElementType = MET_FLOAT";
    expect_bad(
        &mha(d.path(), "h.mha", f, &[0u8; 16]),
        &["--max-memory", "1M"],
        "memory",
    );
    let f = "NDims = 3\nDimSize = 100000 100000 100000\nElementType = MET_FLOAT";
    expect_bad(
        &mha(d.path(), "i.mha", f, &[0u8; 16]),
        &[],
        "more than the 2147483647",
    );
}

#[test]
fn missing_data_file() {
    let d = scratch();
    let h = put(
        d.path(),
        "m.mhd",
        format!("{GOOD}\nElementDataFile = nowhere.raw\n").as_bytes(),
    );
    expect_bad_named(&h, &d.path().join("nowhere.raw"), &[], "cannot open");
    let h = put(
        d.path(),
        "p.mhd",
        format!("{GOOD}\nElementDataFile = slice%02d.raw 1 4 1\n").as_bytes(),
    );
    expect_bad_named(&h, &d.path().join("slice01.raw"), &[], "cannot open");
}

#[test]
fn bad_compressed_stream() {
    let d = scratch();
    let f = format!("{GOOD}\nCompressedData = True");
    expect_bad(
        &mha(d.path(), "z.mha", &f, b"this is not zlib"),
        &[],
        "corrupt or truncated",
    );
    expect_bad(
        &mha(d.path(), "s.mha", &f, &zlib(&[1u8; 60])),
        &[],
        "need 64 bytes, got 60",
    );
    let f = format!("{GOOD}\nCompressedData = True\nCompressedDataSize = 5000");
    expect_bad(
        &mha(d.path(), "c.mha", &f, &zlib(&[1u8; 64])),
        &[],
        "CompressedDataSize = 5000",
    );
}

#[test]
fn non_numeric_fields() {
    let d = scratch();
    let f = GOOD.replace("DimSize = 4 4 4", "DimSize = 4 four 4");
    expect_bad(
        &mha(d.path(), "d.mha", &f, &[1u8; 64]),
        &[],
        "is not a positive integer",
    );
    let f = GOOD.replace("ElementSpacing = 1 1 1", "ElementSpacing = 1 x 1");
    expect_bad(
        &mha(d.path(), "s.mha", &f, &[1u8; 64]),
        &[],
        "is not a finite number",
    );
    let f = format!("{GOOD}\nHeaderSize = lots");
    expect_bad(
        &mha(d.path(), "h.mha", &f, &[1u8; 64]),
        &[],
        "must be -1 or a byte count",
    );
    let f = format!("{GOOD}\nTransformMatrix = 1 0 0 0 0 0 0 0 1");
    expect_bad(&mha(d.path(), "r.mha", &f, &[1u8; 64]), &[], "degenerate");
}
