//! Malformed Zarr and OME-Zarr stores (directories; the corpus in `tests/data/bad/` holds more).

use super::*;

const ZARRAY: &str = r#"{"zarr_format": 2, "shape": [2, 3, 4], "chunks": [2, 3, 4],
    "dtype": "|u1", "compressor": null, "fill_value": 0, "order": "C", "filters": null}"#;

/// An OME-NGFF 0.4 group `name` with the given `.zattrs`, its dataset `0` a valid array.
fn ome(d: &Path, name: &str, zattrs: &str) -> PathBuf {
    let g = d.join(name);
    std::fs::create_dir_all(g.join("0")).unwrap();
    put(&g, ".zgroup", br#"{"zarr_format": 2}"#);
    put(&g, ".zattrs", zattrs.as_bytes());
    put(&g.join("0"), ".zarray", ZARRAY.as_bytes());
    g
}

const AXES: &str = r#"[{"name": "z", "type": "space"}, {"name": "y", "type": "space"}, {"name": "x", "type": "space"}]"#;

#[test]
fn a_file_named_zarr_is_not_a_store() {
    let d = scratch();
    let p = put(d.path(), "flat.zarr", b"not a directory");
    expect_bad(&p, &[], "a Zarr store is a directory");
}

#[test]
fn a_dataset_path_without_an_array() {
    let d = scratch();
    let zattrs = format!(
        r#"{{"multiscales": [{{"version": "0.4", "axes": {AXES}, "datasets": [{{"path": "0"}}, {{"path": "missing"}}]}}]}}"#
    );
    let g = ome(d.path(), "g.zarr", &zattrs);
    expect_bad_named(&g, &g.join("missing"), &[], "no Zarr metadata");
}

#[test]
fn a_non_positive_scale() {
    let d = scratch();
    let zattrs = format!(
        r#"{{"multiscales": [{{"version": "0.4", "axes": {AXES}, "datasets": [{{"path": "0", "coordinateTransformations": [{{"type": "scale", "scale": [1, 0, 1]}}]}}]}}]}}"#
    );
    let g = ome(d.path(), "g.zarr", &zattrs);
    expect_bad_named(&g, &g.join(".zattrs"), &[], "scales must be positive");
}

#[test]
fn axes_that_are_not_spatial_last() {
    let d = scratch();
    let zattrs = r#"{"multiscales": [{"version": "0.4", "axes": [{"name": "y", "type": "space"}, {"name": "x", "type": "space"}, {"name": "c", "type": "channel"}], "datasets": [{"path": "0"}]}]}"#;
    let g = ome(d.path(), "g.zarr", zattrs);
    expect_bad(&g, &[], "three spatial axes");
}

#[test]
fn a_level_that_does_not_exist() {
    let d = scratch();
    let zattrs = format!(
        r#"{{"multiscales": [{{"version": "0.4", "axes": {AXES}, "datasets": [{{"path": "0"}}]}}]}}"#
    );
    let g = ome(d.path(), "g.zarr", &zattrs);
    expect_bad(&g, &["--level", "1"], "the store has 1 level (0 to 0)");
    // The array itself is level 0; asking it for another is refused too.
    expect_bad(&g.join("0"), &["--level", "1"], "level 0 of its pyramid");
    let out = bravais(&["info", s(&g.join("0"))]);
    assert!(ok(&out).contains("OME-NGFF 0.4"));
}

#[test]
fn a_huge_chunk_is_refused_before_decoding() {
    let d = scratch();
    let a = d.path().join("big.zarr");
    std::fs::create_dir_all(&a).unwrap();
    let meta = ZARRAY.replace("\"chunks\": [2, 3, 4]", "\"chunks\": [512, 512, 512]");
    put(&a, ".zarray", meta.as_bytes());
    expect_bad(&a, &["--max-memory", "1M"], "memory");
}

#[test]
fn several_channels_and_time_points() {
    let d = scratch();
    let a = d.path().join("tc.zarr");
    std::fs::create_dir_all(&a).unwrap();
    let meta = ZARRAY.replace(
        "[2, 3, 4], \"chunks\": [2, 3, 4]",
        "[2, 3, 2, 3, 4], \"chunks\": [1, 1, 2, 3, 4]",
    );
    put(&a, ".zarray", meta.as_bytes());
    let out = bravais(&["info", s(&a)]);
    refused(&out, "5-D plain array");
    let line = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(line.contains("axis 'dim_1' has 3 entries"), "{line}");
}
