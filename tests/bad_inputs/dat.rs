//! Malformed Voreen/Inviwo `.dat` files.

use super::{expect_bad, expect_bad_named, put, scratch};

/// A `.dat` header `text` beside a data file `v.raw` of `raw` bytes.
fn dat(dir: &std::path::Path, name: &str, text: &str, raw: usize) -> std::path::PathBuf {
    put(dir, "v.raw", &vec![1u8; raw]);
    put(dir, name, text.as_bytes())
}

const GOOD: &str =
    "ObjectFileName: v.raw\nResolution: 4 4 4\nSliceThickness: 1 1 1\nFormat: UCHAR\n";

#[test]
fn truncated_data() {
    let d = scratch();
    let h = dat(d.path(), "t.dat", GOOD, 63);
    expect_bad_named(&h, &d.path().join("v.raw"), &[], "need 64 bytes, got 63");
    let h = dat(d.path(), "u.dat", &GOOD.replace("UCHAR", "USHORT"), 64);
    expect_bad_named(
        &h,
        &d.path().join("v.raw"),
        &[],
        "4×4×4 u16 samples need 128 bytes",
    );
}

#[test]
fn wrong_sizes() {
    let d = scratch();
    let h = dat(d.path(), "l.dat", GOOD, 65);
    expect_bad_named(&h, &d.path().join("v.raw"), &[], "data too long");
    let h = dat(d.path(), "r.dat", &GOOD.replace("4 4 4", "4 4"), 64);
    expect_bad(&h, &[], "'Resolution' has 2 values, expected 3");
    let h = dat(d.path(), "z.dat", &GOOD.replace("4 4 4", "4 0 4"), 64);
    expect_bad(&h, &[], "is not a positive integer");
}

#[test]
fn bad_first_line() {
    let d = scratch();
    expect_bad(
        &dat(d.path(), "b.dat", "ObjectFileName v.raw\n", 64),
        &[],
        "not a .dat header",
    );
    expect_bad(
        &put(d.path(), "n.dat", b"\x00\x00\x00\x01binary"),
        &[],
        "NUL bytes",
    );
}

#[test]
fn unknown_format() {
    let d = scratch();
    let h = dat(d.path(), "f.dat", &GOOD.replace("UCHAR", "UCHAR24"), 64);
    expect_bad(&h, &[], "unknown format 'UCHAR24'");
    let h = dat(d.path(), "v.dat", &GOOD.replace("UCHAR", "Vec4UINT8"), 256);
    expect_bad(&h, &[], "unsupported: 'Format: Vec4UINT8'");
    let h = dat(d.path(), "o.dat", &format!("{GOOD}ByteOrder: PDP\n"), 64);
    expect_bad(&h, &[], "neither LittleEndian nor BigEndian");
}

#[test]
fn huge_declared_dims_hit_the_memory_limit() {
    let d = scratch();
    let h = dat(
        d.path(),
        "h.dat",
        &GOOD.replace("4 4 4", "1000 1000 1000"),
        64,
    );
    expect_bad(&h, &["--max-memory", "1M"], "memory");
    let h = dat(
        d.path(),
        "i.dat",
        &GOOD.replace("4 4 4", "100000 100000 100000"),
        64,
    );
    expect_bad(&h, &[], "more than the 2147483647");
}

#[test]
fn missing_data_file() {
    let d = scratch();
    let h = put(
        d.path(),
        "m.dat",
        GOOD.replace("v.raw", "nowhere.raw").as_bytes(),
    );
    expect_bad_named(&h, &d.path().join("nowhere.raw"), &[], "cannot open");
    let h = put(d.path(), "k.dat", b"Resolution: 4 4 4\nFormat: UCHAR\n");
    expect_bad(&h, &[], "'ObjectFileName' is missing");
}

#[test]
fn non_numeric_fields() {
    let d = scratch();
    let h = dat(
        d.path(),
        "s.dat",
        &GOOD.replace("SliceThickness: 1 1 1", "SliceThickness: 1 thin 1"),
        64,
    );
    expect_bad(&h, &[], "(\"thin\") is not a finite number");
    let h = dat(d.path(), "o.dat", &format!("{GOOD}ByteOffset: some\n"), 64);
    expect_bad(&h, &[], "is 'some', not a byte count");
    let h = dat(
        d.path(),
        "b.dat",
        &format!("{GOOD}BasisVector1: 4 0 0\nBasisVector2: 0 4 0\n"),
        64,
    );
    expect_bad(&h, &[], "'BasisVector3' is missing");
}
