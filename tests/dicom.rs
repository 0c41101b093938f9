//! The DICOM reader against pydicom, value for value: `tests/peers/pydicom_dump.py` writes
//! series with pydicom (signed and unsigned, oblique, rescaled per slice, RLE, two series in one
//! folder, an enhanced multi-frame object, files out of order and without extension, a gap and
//! uneven spacing) and dumps what pydicom reads, from these and from pydicom's bundled test
//! files: pixel arrays with the rescale applied, and the geometry computed independently from the
//! DICOM rules (see the script). Files pydicom or bravais cannot decode must fail with one clear
//! line. A missing pydicom skips with a message, except under `CI=true`, where it fails.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use bravais::volume::io::{ReadOptions, load_raw};
use bravais::volume::{RawSamples, VoxelType};

mod common;
use common::available;
use common::run::{bravais, file_error, ok, s};

const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/pydicom_dump.py");

fn pydicom(test: &str) -> bool {
    let ok = Command::new("python3")
        .args(["-c", "import pydicom, numpy"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    available(
        test,
        ok,
        "python3 with pydicom and numpy is not available (pip install pydicom numpy)",
    )
}

fn python(args: &[&str]) -> Vec<u8> {
    let out = Command::new("python3")
        .arg(SCRIPT)
        .args(args)
        .output()
        .expect("run python3");
    assert!(
        out.status.success(),
        "pydicom_dump.py {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn opts(series: Option<&str>) -> ReadOptions {
    ReadOptions {
        series: series.map(str::to_string),
        ..ReadOptions::default()
    }
}

fn samples(s: &RawSamples) -> Vec<f64> {
    (0..s.len()).map(|i| s.get(i)).collect()
}

/// Dumps `inputs` (path, series) with pydicom and returns each dump's JSON and samples.
fn dump(
    inputs: &[(PathBuf, Option<String>)],
    scratch: &Path,
) -> Vec<(serde_json::Value, Vec<f64>)> {
    let mut args: Vec<String> = vec!["dump".into()];
    let outs: Vec<PathBuf> = (0..inputs.len())
        .map(|i| scratch.join(format!("d{i}")))
        .collect();
    for ((p, series), o) in inputs.iter().zip(&outs) {
        args.push(p.display().to_string());
        args.push(o.display().to_string());
        args.push(series.clone().unwrap_or("-".into()));
    }
    python(&args.iter().map(String::as_str).collect::<Vec<_>>());
    outs.iter()
        .map(|o| {
            let meta: serde_json::Value =
                serde_json::from_slice(&std::fs::read(o.with_extension("json")).unwrap()).unwrap();
            let data = std::fs::read(o.with_extension("f64"))
                .unwrap_or_default()
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect();
            (meta, data)
        })
        .collect()
}

fn nums(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .flat_map(|x| match x.as_array() {
            Some(a) => a.iter().map(|y| y.as_f64().unwrap()).collect(),
            None => vec![x.as_f64().unwrap()],
        })
        .collect()
}

/// Compares what bravais reads from `path` with pydicom's dump.
fn compare(name: &str, path: &Path, series: Option<&str>, meta: &serde_json::Value, want: &[f64]) {
    let raw = load_raw(path, &opts(series)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let dims: Vec<usize> = nums(&meta["dims"]).iter().map(|&d| d as usize).collect();
    assert_eq!(raw.dims.to_vec(), dims, "{name}: dims");
    let close = |a: &[f64], b: &[f64]| {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x - y).abs() <= 1e-9 * x.abs().max(1.0))
    };
    assert!(
        close(&raw.spacing, &nums(&meta["spacing"])),
        "{name}: spacing {:?} vs {}",
        raw.spacing,
        meta["spacing"]
    );
    // pydicom's geometry is patient LPS; bravais' patient frame is RAS+: x and y negated.
    let ras = |v: Vec<f64>| -> Vec<f64> {
        v.iter()
            .enumerate()
            .map(|(i, &c)| if i % 3 == 2 { c } else { -c })
            .collect()
    };
    let placed = raw.space.is_patient();
    let (origin, direction) = if placed {
        (ras(nums(&meta["origin"])), ras(nums(&meta["direction"])))
    } else {
        (nums(&meta["origin"]), nums(&meta["direction"]))
    };
    assert!(
        close(&raw.origin, &origin),
        "{name}: origin {:?} vs LPS {}",
        raw.origin,
        meta["origin"]
    );
    assert!(
        close(raw.direction.as_flattened(), &direction),
        "{name}: direction {:?} vs LPS {}",
        raw.direction,
        meta["direction"]
    );
    let ours = samples(&raw.samples);
    assert_eq!(ours.len(), want.len(), "{name}: sample count");
    if let Some((i, (a, b))) = ours.iter().zip(want).enumerate().find(|(_, (a, b))| a != b) {
        panic!("{name}: sample {i} is {a}, pydicom {b}");
    }
    let want_type = if meta["scaled"] == true {
        VoxelType::F64
    } else {
        match (
            meta["kind"].as_str().unwrap(),
            meta["itemsize"].as_u64().unwrap(),
        ) {
            ("u", 1) => VoxelType::U8,
            ("i", 1) => VoxelType::I8,
            ("u", 2) => VoxelType::U16,
            ("i", 2) => VoxelType::I16,
            ("u", 4) => VoxelType::U32,
            _ => VoxelType::I32,
        }
    };
    assert_eq!(raw.samples.voxel_type(), want_type, "{name}: voxel type");
}

#[test]
fn pydicom_written_series_read_like_pydicom() {
    let test = "pydicom_written_series_read_like_pydicom";
    if !pydicom(test) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let cases: serde_json::Value =
        serde_json::from_slice(&python(&["make", s(dir.path())])).unwrap();
    let cases = cases.as_array().unwrap();
    let good: Vec<&serde_json::Value> = cases.iter().filter(|c| c["error"].is_null()).collect();
    let inputs: Vec<(PathBuf, Option<String>)> = good
        .iter()
        .map(|c| {
            (
                PathBuf::from(c["path"].as_str().unwrap()),
                c["series"].as_str().map(String::from),
            )
        })
        .collect();
    let scratch = tempfile::tempdir().unwrap();
    let dumps = dump(&inputs, scratch.path());
    for (c, (meta, want)) in good.iter().zip(&dumps) {
        let name = c["name"].as_str().unwrap();
        assert!(
            meta["error"].is_null(),
            "{name}: pydicom failed: {}",
            meta["error"]
        );
        compare(
            name,
            Path::new(c["path"].as_str().unwrap()),
            c["series"].as_str(),
            meta,
            want,
        );
    }
    assert!(good.len() >= 7, "the script must write the ordinary cases");
    // The error cases: one line naming the folder, exit 2, on the command line too.
    for c in cases.iter().filter(|c| !c["error"].is_null()) {
        let name = c["name"].as_str().unwrap();
        let path = Path::new(c["path"].as_str().unwrap());
        let needle = c["error"].as_str().unwrap();
        let e = load_raw(path, &opts(c["series"].as_str()))
            .expect_err(name)
            .to_string();
        assert!(e.contains(needle) && !e.contains('\n'), "{name}: {e}");
        let mut args = vec![
            "render",
            s(path),
            "-o",
            "/nonexistent/x.png",
            "--size",
            "8x8",
        ];
        if let Some(series) = c["series"].as_str() {
            args.extend(["--series", series]);
        }
        file_error(&bravais(&args), name, path, needle);
    }
    // `info` lists the series of a folder with several, and opens the one picked.
    let two = dir.path().join("two-series");
    let listing = ok(&bravais(&["info", s(&two)]));
    assert!(
        listing.contains("2 DICOM series")
            && listing.contains("[1]")
            && listing.contains("'second'"),
        "{listing}"
    );
    let one = ok(&bravais(&["info", s(&two), "--series", "1"]));
    assert!(
        one.contains("2 x 4 x 3") && one.contains("series [1]"),
        "{one}"
    );
    // And the multi-frame object renders.
    let png = scratch.path().join("mf.png");
    ok(&bravais(&[
        "render",
        s(&dir.path().join("multiframe/enhanced.dcm")),
        "-o",
        s(&png),
        "--size",
        "16x16",
    ]));
    assert!(png.is_file());
}

/// pydicom's bundled files bravais must read as pydicom does.
const BUNDLED: &[&str] = &[
    "CT_small.dcm",
    "MR_small.dcm",
    "MR_small_RLE.dcm",
    "MR_small_bigendian.dcm",
    "MR_small_expb.dcm",
    "MR_small_implicit.dcm",
    "MR_small_padded.dcm",
    "image_dfl.dcm",
    "rtdose.dcm",
    "rtdose_1frame.dcm",
    // Not "rtdose_rle.dcm": its attributes are stored with VR UN, which dicom-object hands over
    // as raw bytes; bravais then refuses ImageOrientationPatient (one clear line) where pydicom
    // reinterprets UN by the dictionary. A known gap of the reader.
    "rtdose_expb.dcm",
    "examples_overlay.dcm",
];

/// pydicom's bundled files bravais refuses, and a word of the message.
const REFUSED: &[(&str, &str)] = &[
    ("MR_small_jp2klossless.dcm", "JPEG 2000"),
    ("MR_small_jpeg_ls_lossless.dcm", "JPEG-LS"),
    ("SC_rgb_small_odd.dcm", "colour"),
    ("JPGExtended.dcm", "cannot be decoded"),
    ("SC_rgb_rle.dcm", "colour"),
    ("liver_1frame.dcm", "BitsAllocated 1"),
    ("no_meta.dcm", "DICM"),
    ("rtplan.dcm", "without an image"),
];

#[test]
fn pydicom_test_files_read_like_pydicom() {
    let test = "pydicom_test_files_read_like_pydicom";
    if !pydicom(test) {
        return;
    }
    let names: Vec<&str> = BUNDLED
        .iter()
        .copied()
        .chain(REFUSED.iter().map(|r| r.0))
        .collect();
    let mut args = vec!["testdata"];
    args.extend(&names);
    let paths: serde_json::Value = serde_json::from_slice(&python(&args)).unwrap();
    let path = |n: &str| PathBuf::from(paths[n].as_str().unwrap());
    let scratch = tempfile::tempdir().unwrap();
    let inputs: Vec<_> = BUNDLED.iter().map(|n| (path(n), None)).collect();
    for (n, (meta, want)) in BUNDLED.iter().zip(dump(&inputs, scratch.path())) {
        assert!(
            meta["error"].is_null(),
            "{n}: pydicom failed: {}",
            meta["error"]
        );
        compare(n, &path(n), None, &meta, &want);
    }
    for (n, needle) in REFUSED {
        let e = load_raw(&path(n), &ReadOptions::default())
            .expect_err(n)
            .to_string();
        assert!(
            e.contains(needle) && !e.contains('\n') && e.starts_with(s(&path(n))),
            "{n}: {e}"
        );
    }
}
