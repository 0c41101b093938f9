//! Malformed NIfTI files (NIfTI-1, NIfTI-2, header/image pairs): each makes `bravais info` exit 2
//! with one line that names the file and the problem.

use std::io::Write;

use super::*;

/// A little-endian single-file NIfTI-1 header of a 2×3×2 u8 volume, with the 4-byte extension
/// flag (352 bytes).
fn nifti1() -> Vec<u8> {
    let mut h = vec![0u8; 352];
    h[0..4].copy_from_slice(&348i32.to_le_bytes());
    for (i, d) in [3i16, 2, 3, 2, 1, 1, 1, 1].iter().enumerate() {
        set_i16(&mut h, 40 + 2 * i, *d);
    }
    set_i16(&mut h, 70, 2); // datatype u8
    for i in 0..4 {
        set_f32(&mut h, 76 + 4 * i, 1.0); // pixdim
    }
    set_f32(&mut h, 108, 352.0); // vox_offset
    h[344..348].copy_from_slice(b"n+1\0");
    h
}

/// The same volume as a little-endian single-file NIfTI-2 header (544 bytes).
fn nifti2() -> Vec<u8> {
    let mut h = vec![0u8; 544];
    h[0..4].copy_from_slice(&540i32.to_le_bytes());
    h[4..12].copy_from_slice(b"n+2\0\r\n\x1a\n");
    h[12..14].copy_from_slice(&2i16.to_le_bytes());
    for (i, d) in [3i64, 2, 3, 2, 1, 1, 1, 1].iter().enumerate() {
        h[16 + 8 * i..24 + 8 * i].copy_from_slice(&d.to_le_bytes());
    }
    for i in 0..4 {
        h[104 + 8 * i..112 + 8 * i].copy_from_slice(&1f64.to_le_bytes());
    }
    h[168..176].copy_from_slice(&544i64.to_le_bytes());
    h
}

fn set_i16(h: &mut [u8], off: usize, v: i16) {
    h[off..off + 2].copy_from_slice(&v.to_le_bytes());
}

fn set_f32(h: &mut [u8], off: usize, v: f32) {
    h[off..off + 4].copy_from_slice(&v.to_le_bytes());
}

/// `header` followed by `n` data bytes.
fn with_data(mut header: Vec<u8>, n: usize) -> Vec<u8> {
    header.extend((0..n).map(|i| i as u8));
    header
}

fn gz(b: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(b).unwrap();
    e.finish().unwrap()
}

#[test]
fn truncated_header() {
    let d = scratch();
    let p = put(d.path(), "short.nii", &nifti1()[..100]);
    expect_bad(&p, &[], "header fields need 348 bytes, got 100");
    let p = put(d.path(), "short2.nii", &nifti2()[..400]);
    expect_bad(&p, &[], "NIfTI-2 header fields need 540 bytes, got 400");
}

#[test]
fn bad_sizeof_hdr() {
    let d = scratch();
    let mut h = nifti1();
    h[0..4].copy_from_slice(&349i32.to_le_bytes());
    let p = put(d.path(), "sizeof.nii", &with_data(h, 12));
    expect_bad(
        &p,
        &[],
        "'sizeof_hdr': is 349, not 348 (NIfTI-1) or 540 (NIfTI-2)",
    );
}

#[test]
fn bad_magic() {
    let d = scratch();
    let mut h = nifti1();
    h[344..348].copy_from_slice(b"abc\0");
    let p = put(d.path(), "magic.nii", &with_data(h, 12));
    expect_bad(&p, &[], "'magic': is \"abc\"");
    // A NIfTI-2 magic damaged by a line-end conversion.
    let mut h = nifti2();
    h[8..12].copy_from_slice(b"\n\x1a\n\0");
    let p = put(d.path(), "magic2.nii", &with_data(h, 12));
    expect_bad(&p, &[], "text-mode");
    // A pair header named as a single file.
    let mut h = nifti1();
    h[344..348].copy_from_slice(b"ni1\0");
    let p = put(d.path(), "pair.nii", &h[..348]);
    expect_bad(&p, &[], "header/image pair");
}

#[test]
fn unknown_datatype() {
    let d = scratch();
    let mut h = nifti1();
    set_i16(&mut h, 70, 3);
    let p = put(d.path(), "datatype.nii", &with_data(h, 12));
    expect_bad(&p, &[], "'datatype': 3 is not a NIfTI datatype code");
    let mut h = nifti1();
    set_i16(&mut h, 70, 32);
    let p = put(d.path(), "complex.nii", &with_data(h, 96));
    expect_bad(&p, &[], "unsupported: datatype 32 (complex64)");
}

#[test]
fn dim0_out_of_range() {
    let d = scratch();
    for (v, name) in [
        (0i16, "dim0_0.nii"),
        (8, "dim0_8.nii"),
        (-1, "dim0_neg.nii"),
    ] {
        let mut h = nifti1();
        set_i16(&mut h, 40, v);
        let p = put(d.path(), name, &with_data(h, 12));
        expect_bad(&p, &[], &format!("dim[0] is {v}; it must be 1 to 7"));
    }
}

#[test]
fn zero_or_negative_dims() {
    let d = scratch();
    let mut h = nifti1();
    set_i16(&mut h, 44, 0);
    let p = put(d.path(), "zero_dim.nii", &with_data(h, 12));
    expect_bad(&p, &[], "dim[2] is 0");
    let mut h = nifti2();
    h[40..48].copy_from_slice(&(-5i64).to_le_bytes());
    let p = put(d.path(), "neg_dim.nii", &with_data(h, 12));
    expect_bad(&p, &[], "dim[3] is -5");
}

#[test]
fn zero_pixdim() {
    let d = scratch();
    let mut h = nifti1();
    set_f32(&mut h, 80, 0.0);
    let p = put(d.path(), "pixdim.nii", &with_data(h, 12));
    expect_bad(&p, &[], "'pixdim[1]': is 0");
}

#[test]
fn degenerate_sform() {
    let d = scratch();
    let mut h = nifti1();
    set_i16(&mut h, 254, 2); // sform_code
    // srow_x = (1, 0, 0), srow_y = (0, 1, 0), srow_z = (0, 0, 0): axis z has no direction
    set_f32(&mut h, 280, 1.0);
    set_f32(&mut h, 296 + 4, 1.0);
    let p = put(d.path(), "sform.nii", &with_data(h, 12));
    expect_bad(&p, &[], "the sform (sform_code 2");
}

#[test]
fn vox_offset_beyond_the_file() {
    let d = scratch();
    let mut h = nifti1();
    set_f32(&mut h, 108, 100_000.0);
    let p = put(d.path(), "vox.nii", &with_data(h, 12));
    expect_bad(
        &p,
        &[],
        "data too short: vox_offset 100000 and 2×3×2 u8 samples need 100012 bytes, got 364",
    );
    let mut h = nifti1();
    set_f32(&mut h, 108, 10.0);
    let p = put(d.path(), "vox_small.nii", &with_data(h, 12));
    expect_bad(&p, &[], "'vox_offset': is 10");
}

#[test]
fn truncated_data() {
    let d = scratch();
    let p = put(d.path(), "data.nii", &with_data(nifti1(), 11));
    expect_bad(&p, &[], "data too short");
    let p = put(d.path(), "data2.nii.gz", &gz(&with_data(nifti2(), 5)));
    expect_bad(&p, &[], "need 556 bytes, got 549");
    let p = put(d.path(), "long.nii", &with_data(nifti1(), 13));
    expect_bad(&p, &[], "data too long");
}

#[test]
fn bad_gzip() {
    let d = scratch();
    let p = put(
        d.path(),
        "garbage.nii.gz",
        b"\x1f\x8b\x08\x00 not deflate at all",
    );
    expect_bad(&p, &[], "gzip data is corrupt");
    let z = gz(&with_data(nifti1(), 12));
    let p = put(d.path(), "cut.nii.gz", &z[..z.len() - 9]);
    expect_bad(&p, &[], "cut.nii.gz");
}

#[test]
fn huge_dims_stop_at_the_memory_limit() {
    let d = scratch();
    let mut h = nifti1();
    for (i, v) in [1000i16, 1000, 100].iter().enumerate() {
        set_i16(&mut h, 42 + 2 * i, *v);
    }
    let p = put(d.path(), "huge.nii", &with_data(h, 12));
    expect_bad(&p, &["--max-memory", "1M"], "memory");
    let mut h = nifti2();
    for k in 0..3 {
        h[24 + 8 * k..32 + 8 * k].copy_from_slice(&(1i64 << 40).to_le_bytes());
    }
    let p = put(d.path(), "huge2.nii", &with_data(h, 12));
    expect_bad(&p, &[], "more than the 2147483647");
}

#[test]
fn pairs_with_a_missing_or_short_partner() {
    let d = scratch();
    let mut h = nifti1();
    h[344..348].copy_from_slice(b"ni1\0");
    set_f32(&mut h, 108, 0.0);
    let h = &h[..348];
    let hdr = put(d.path(), "alone.hdr", h);
    expect_bad_named(
        &hdr,
        &d.path().join("alone.img"),
        &[],
        "cannot open: no such file",
    );
    let img = put(d.path(), "orphan.img", &[0u8; 12]);
    expect_bad_named(
        &img,
        &d.path().join("orphan.hdr"),
        &[],
        "needs its .hdr header",
    );
    let hdr = put(d.path(), "short.hdr", h);
    let img = put(d.path(), "short.img", &[0u8; 7]);
    expect_bad_named(&hdr, &img, &[], "need 12 bytes, got 7");
    let hdr = put(d.path(), "bad.hdr.gz", &gz(h));
    let img = put(d.path(), "bad.img.gz", b"\x1f\x8b\x08\x00 not deflate");
    expect_bad_named(&hdr, &img, &[], "gzip data is corrupt");
}
