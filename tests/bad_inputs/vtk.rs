//! Malformed legacy VTK files.

use super::{expect_bad, put, scratch};

/// A binary STRUCTURED_POINTS file: the header lines `mid` after the DATASET line, then `data`.
fn vtk(dir: &std::path::Path, name: &str, mid: &str, data: &[u8]) -> std::path::PathBuf {
    let mut b =
        format!("# vtk DataFile Version 3.0\nbad input\nBINARY\nDATASET STRUCTURED_POINTS\n{mid}")
            .into_bytes();
    b.extend_from_slice(data);
    put(dir, name, &b)
}

const GOOD: &str = "DIMENSIONS 4 4 4\nSPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 64\nSCALARS s unsigned_char 1\nLOOKUP_TABLE default\n";

#[test]
fn truncated_data() {
    let d = scratch();
    expect_bad(
        &vtk(d.path(), "t.vtk", GOOD, &[1u8; 63]),
        &[],
        "need 64 bytes, got 63",
    );
    let short_type = GOOD.replace("unsigned_char", "float");
    expect_bad(
        &vtk(d.path(), "f.vtk", &short_type, &[1u8; 64]),
        &[],
        "4×4×4 f32 samples need 256 bytes, got 64",
    );
}

#[test]
fn wrong_sizes() {
    let d = scratch();
    let mid = GOOD.replace("POINT_DATA 64", "POINT_DATA 65");
    expect_bad(
        &vtk(d.path(), "n.vtk", &mid, &[1u8; 65]),
        &[],
        "does not match DIMENSIONS",
    );
    let mid = GOOD.replace("DIMENSIONS 4 4 4", "DIMENSIONS 4 4");
    expect_bad(
        &vtk(d.path(), "d.vtk", &mid, &[1u8; 64]),
        &[],
        "needs 3 values, found 2",
    );
    let mid = GOOD.replace("DIMENSIONS 4 4 4", "DIMENSIONS 4 0 4");
    expect_bad(
        &vtk(d.path(), "z.vtk", &mid, &[]),
        &[],
        "is not a positive integer",
    );
}

#[test]
fn bad_magic_and_first_lines() {
    let d = scratch();
    expect_bad(
        &put(d.path(), "m.vtk", b"# vtk Data File\nx\nBINARY\n"),
        &[],
        "not a legacy VTK file",
    );
    expect_bad(&put(d.path(), "e.vtk", b""), &[], "not a legacy VTK file");
    expect_bad(
        &put(
            d.path(),
            "x.vtk",
            b"<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\">\n",
        ),
        &[],
        "XML VTK file",
    );
    expect_bad(
        &put(
            d.path(),
            "f.vtk",
            b"# vtk DataFile Version 3.0\nt\nBINARYX\n",
        ),
        &[],
        "expected ASCII or BINARY",
    );
    expect_bad(
        &put(
            d.path(),
            "g.vtk",
            b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n",
        ),
        &[],
        "unsupported: DATASET UNSTRUCTURED_GRID",
    );
}

#[test]
fn unknown_type_and_components() {
    let d = scratch();
    let mid = GOOD.replace("unsigned_char", "complex");
    expect_bad(
        &vtk(d.path(), "t.vtk", &mid, &[1u8; 64]),
        &[],
        "unknown data type",
    );
    let mid = GOOD.replace("unsigned_char 1", "unsigned_char 3");
    expect_bad(
        &vtk(d.path(), "c.vtk", &mid, &[1u8; 192]),
        &[],
        "3 components per point",
    );
    let mid = "DIMENSIONS 4 4 4\nCELL_DATA 27\nSCALARS c unsigned_char\nLOOKUP_TABLE default\n";
    expect_bad(
        &vtk(d.path(), "cells.vtk", mid, &[1u8; 27]),
        &[],
        "only CELL_DATA",
    );
}

#[test]
fn huge_declared_dims_hit_the_memory_limit() {
    let d = scratch();
    let mid = "DIMENSIONS 1000 1000 1000\nPOINT_DATA 1000000000\nSCALARS s float\n";
    expect_bad(
        &vtk(d.path(), "h.vtk", mid, &[0u8; 16]),
        &["--max-memory", "1M"],
        "memory",
    );
    let mid = "DIMENSIONS 100000 100000 100000\nPOINT_DATA 1000000000000000\nSCALARS s float\n";
    expect_bad(
        &vtk(d.path(), "i.vtk", mid, &[0u8; 16]),
        &[],
        "more than the 2147483647",
    );
}

#[test]
fn non_numeric_fields() {
    let d = scratch();
    let mid = GOOD.replace("SPACING 1 1 1", "SPACING 1 one 1");
    expect_bad(
        &vtk(d.path(), "s.vtk", &mid, &[1u8; 64]),
        &[],
        "(\"one\") is not a finite number",
    );
    let mid = GOOD.replace("POINT_DATA 64", "POINT_DATA many");
    expect_bad(
        &vtk(d.path(), "p.vtk", &mid, &[1u8; 64]),
        &[],
        "not a non-negative integer",
    );
    let ascii = b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 1 1\nPOINT_DATA 2\nSCALARS s short\n1 x\n";
    expect_bad(&put(d.path(), "a.vtk", ascii), &[], "is not an integer");
    let ascii = b"# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 1 1\nPOINT_DATA 2\nSCALARS s short\n1\n";
    expect_bad(
        &put(d.path(), "b.vtk", ascii),
        &[],
        "ends after 1 of the 2 values",
    );
}

#[test]
fn missing_file() {
    let d = scratch();
    expect_bad(&d.path().join("nowhere.vtk"), &[], "cannot open");
}
