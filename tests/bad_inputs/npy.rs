//! Malformed numpy `.npy` and `.npz` files.

use std::io::{Cursor, Write};

use zip::CompressionMethod;
use zip::write::SimpleFileOptions;

use super::*;

/// A format 1.0 `.npy` file with this header dict and data.
fn npy(dict: &str, data: &[u8]) -> Vec<u8> {
    let mut h = dict.as_bytes().to_vec();
    h.extend(std::iter::repeat_n(
        b' ',
        (64 - (10 + h.len() + 1) % 64) % 64,
    ));
    h.push(b'\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend((h.len() as u16).to_le_bytes());
    b.extend(h);
    b.extend(data);
    b
}

fn header(descr: &str, shape: &str) -> String {
    format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}")
}

fn zip_of(members: &[(&str, &[u8])], method: CompressionMethod) -> Vec<u8> {
    let mut w = zip::ZipWriter::new(Cursor::new(Vec::new()));
    for (name, bytes) in members {
        w.start_file(
            *name,
            SimpleFileOptions::default().compression_method(method),
        )
        .unwrap();
        w.write_all(bytes).unwrap();
    }
    w.finish().unwrap().into_inner()
}

/// 5×4×3 little-endian i16 samples.
const DATA: [u8; 120] = [7; 120];

#[test]
fn bad_magic() {
    let d = scratch();
    let p = put(d.path(), "magic.npy", b"PNG\x0d\x0a\x1a\x0a and more bytes");
    expect_bad(&p, &[], "not a .npy file");
}

#[test]
fn truncated_header() {
    let d = scratch();
    let b = npy(&header("<i2", "(5, 4, 3)"), &DATA);
    let p = put(d.path(), "header.npy", &b[..50]);
    expect_bad(&p, &[], "header need 128 bytes, got 50");
}

#[test]
fn header_dict_garbage() {
    let d = scratch();
    let p = put(d.path(), "dict.npy", &npy("{'descr': <i2 ?? }", &DATA));
    expect_bad(&p, &[], "not a Python dict literal");
    let p = put(d.path(), "nokey.npy", &npy("{'descr': '<i2'}", &DATA));
    expect_bad(&p, &[], "'fortran_order' is missing");
}

#[test]
fn unknown_dtype() {
    let d = scratch();
    let p = put(
        d.path(),
        "dtype.npy",
        &npy(&header("<q3", "(5, 4, 3)"), &DATA),
    );
    expect_bad(&p, &[], "'<q3' is not a numpy type string");
}

#[test]
fn object_and_bool_dtypes() {
    let d = scratch();
    let p = put(
        d.path(),
        "object.npy",
        &npy(&header("|O", "(5, 4, 3)"), &DATA),
    );
    expect_bad(&p, &[], "pickled object array");
    let p = put(
        d.path(),
        "bool.npy",
        &npy(&header("|b1", "(5, 4, 3)"), &DATA),
    );
    expect_bad(&p, &[], "astype(np.uint8)");
}

#[test]
fn two_d_shape() {
    let d = scratch();
    let p = put(d.path(), "flat.npy", &npy(&header("<i2", "(6, 10)"), &DATA));
    expect_bad(&p, &[], "a 2-D array (shape (6, 10))");
}

#[test]
fn truncated_and_overlong_data() {
    let d = scratch();
    let p = put(
        d.path(),
        "short.npy",
        &npy(&header("<i2", "(5, 4, 3)"), &DATA[..99]),
    );
    expect_bad(&p, &[], "data too short");
    let mut long = DATA.to_vec();
    long.push(0);
    let p = put(
        d.path(),
        "long.npy",
        &npy(&header("<i2", "(5, 4, 3)"), &long),
    );
    expect_bad(&p, &[], "data too long");
}

#[test]
fn huge_shape_over_the_memory_limit() {
    let d = scratch();
    let b = npy(&header("<f8", "(1000, 1000, 1000)"), &DATA);
    let p = put(d.path(), "huge.npy", &b);
    expect_bad(
        &p,
        &["--max-memory", "1M"],
        "bytes of memory, over the limit",
    );
    let p = put(
        d.path(),
        "huge.npz",
        &zip_of(&[("arr_0.npy", &b)], CompressionMethod::Deflated),
    );
    expect_bad(
        &p,
        &["--max-memory", "1M"],
        "(member arr_0.npy): 1000×1000×1000 f64 samples need 8000000000 bytes of memory",
    );
    let p = put(
        d.path(),
        "vast.npy",
        &npy(&header("<u1", "(10000, 10000, 10000)"), &DATA),
    );
    expect_bad(&p, &[], "more than the 2147483647");
}

#[test]
fn corrupt_zip_and_deflate() {
    let d = scratch();
    let a = npy(&header("<i2", "(5, 4, 3)"), &DATA);
    let z = zip_of(&[("arr_0.npy", &a)], CompressionMethod::Deflated);
    let p = put(d.path(), "cut.npz", &z[..z.len() - 25]);
    expect_bad(&p, &[], "not a valid zip file");
    let p = put(d.path(), "notzip.npz", b"just some text");
    expect_bad(&p, &[], "a zip archive starts with \"PK\"");
    let mut bad = z.clone();
    let cd = bad.windows(4).position(|w| w == b"PK\x01\x02").unwrap();
    for b in &mut bad[cd - 12..cd - 2] {
        *b ^= 0x5a;
    }
    let p = put(d.path(), "deflate.npz", &bad);
    expect_bad(
        &p,
        &[],
        "(member arr_0.npy): cannot read: the zip member's deflate stream is corrupt",
    );
    let inner = zip_of(&[("arr_0.npy", &a[..100])], CompressionMethod::Stored);
    let p = put(d.path(), "inner.npz", &inner);
    expect_bad(&p, &[], "(member arr_0.npy): data too short");
}

#[test]
fn empty_zip() {
    let d = scratch();
    let p = put(
        d.path(),
        "empty.npz",
        &zip_of(&[], CompressionMethod::Stored),
    );
    expect_bad(&p, &[], "holds no array");
}
