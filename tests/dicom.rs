//! The DICOM reader against pydicom, value for value: `tests/peers/pydicom_dump.py` writes
//! series with pydicom (signed and unsigned, oblique, rescaled per slice, RLE, two series in one
//! folder, an enhanced multi-frame object, files out of order and without extension, a gap and
//! uneven spacing) and dumps what pydicom reads, from these and from pydicom's bundled test
//! files: pixel arrays with the rescale applied, and the geometry computed independently from the
//! DICOM rules (see the script). Files pydicom or bravais cannot decode must fail with one clear
//! line. A missing pydicom skips with a message, except under `CI=true`, where it fails.

use std::path::{Path, PathBuf};

use bravais::volume::io::{ReadOptions, load_raw};
use bravais::volume::{RawSamples, VoxelType};

mod common;
use common::available;
use common::run::{bravais, file_error, json, ok, s};

const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/pydicom_dump.py");

fn pydicom(test: &str) -> bool {
    common::python_has(test, "pydicom, numpy", "pip install pydicom numpy")
}

fn python(args: &[&str]) -> Vec<u8> {
    common::peer_script(SCRIPT, args)
}

/// What to open: a folder or file, and the --series, --frame and --acquisition to give.
#[derive(Clone, Debug, Default)]
struct Input {
    path: PathBuf,
    series: Option<String>,
    frame: Option<usize>,
    acquisition: Option<i64>,
}

impl Input {
    fn of(path: PathBuf) -> Input {
        Input {
            path,
            ..Input::default()
        }
    }

    /// A case of `pydicom_dump.py make`.
    fn case(c: &serde_json::Value) -> Input {
        Input {
            path: PathBuf::from(c["path"].as_str().unwrap()),
            series: c["series"].as_str().map(String::from),
            frame: c["frame"].as_u64().map(|f| f as usize),
            acquisition: c["acquisition"].as_i64(),
        }
    }

    fn opts(&self) -> ReadOptions {
        ReadOptions {
            series: self.series.clone(),
            frame: self.frame,
            acquisition: self.acquisition,
            ..ReadOptions::default()
        }
    }

    /// The same options on the command line.
    fn args(&self) -> Vec<String> {
        let mut a = Vec::new();
        if let Some(s) = &self.series {
            a.extend(["--series".to_string(), s.clone()]);
        }
        if let Some(f) = self.frame {
            a.extend(["--frame".to_string(), f.to_string()]);
        }
        if let Some(q) = self.acquisition {
            a.extend(["--acquisition".to_string(), q.to_string()]);
        }
        a
    }
}

fn samples(s: &RawSamples) -> Vec<f64> {
    (0..s.len()).map(|i| s.get(i)).collect()
}

/// Dumps `inputs` with pydicom and returns each dump's JSON and samples.
fn dump(inputs: &[Input], scratch: &Path) -> Vec<(serde_json::Value, Vec<f64>)> {
    let mut args: Vec<String> = vec!["dump".into()];
    let outs: Vec<PathBuf> = (0..inputs.len())
        .map(|i| scratch.join(format!("d{i}")))
        .collect();
    let or_dash = |v: Option<String>| v.unwrap_or("-".into());
    for (i, o) in inputs.iter().zip(&outs) {
        args.push(i.path.display().to_string());
        args.push(o.display().to_string());
        args.push(or_dash(i.series.clone()));
        args.push(or_dash(i.frame.map(|f| f.to_string())));
        args.push(or_dash(i.acquisition.map(|a| a.to_string())));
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

/// Compares what bravais reads from `input` with pydicom's dump.
fn compare(name: &str, input: &Input, meta: &serde_json::Value, want: &[f64]) {
    let raw = load_raw(&input.path, &input.opts()).unwrap_or_else(|e| panic!("{name}: {e}"));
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
    let stored = match (
        meta["kind"].as_str().unwrap(),
        meta["itemsize"].as_u64().unwrap(),
    ) {
        ("u", 1) => VoxelType::U8,
        ("i", 1) => VoxelType::I8,
        ("u", 2) => VoxelType::U16,
        ("i", 2) => VoxelType::I16,
        ("u", 4) => VoxelType::U32,
        _ => VoxelType::I32,
    };
    let scaled = meta["scaled"] == true;
    let want_type = if scaled { VoxelType::F64 } else { stored };
    assert_eq!(raw.samples.voxel_type(), want_type, "{name}: voxel type");
    // One rescale for all frames keeps the integers (and their memory); per-frame rescales
    // are f64 values.
    let held = if scaled && meta["uniform"] != true {
        VoxelType::F64
    } else {
        stored
    };
    assert_eq!(raw.samples.stored_type(), held, "{name}: stored type");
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
    let inputs: Vec<Input> = good.iter().map(|c| Input::case(c)).collect();
    let scratch = tempfile::tempdir().unwrap();
    let dumps = dump(&inputs, scratch.path());
    for ((c, input), (meta, want)) in good.iter().zip(&inputs).zip(&dumps) {
        let name = c["name"].as_str().unwrap();
        assert!(
            meta["error"].is_null(),
            "{name}: pydicom failed: {}",
            meta["error"]
        );
        compare(name, input, meta, want);
    }
    assert!(good.len() >= 7, "the script must write the ordinary cases");
    // The error cases: one line naming the folder, exit 2, on the command line too.
    for c in cases.iter().filter(|c| !c["error"].is_null()) {
        let name = c["name"].as_str().unwrap();
        let path = Path::new(c["path"].as_str().unwrap());
        let needle = c["error"].as_str().unwrap();
        let input = Input::case(c);
        let e = load_raw(path, &input.opts()).expect_err(name).to_string();
        assert!(e.contains(needle) && !e.contains('\n'), "{name}: {e}");
        let extra = input.args();
        let mut args = vec![
            "render",
            s(path),
            "-o",
            "/nonexistent/x.png",
            "--size",
            "8x8",
        ];
        args.extend(extra.iter().map(String::as_str));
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
    // Every attribute stored with VR UN: read by the dictionary's VR, as pydicom does.
    "rtdose_rle.dcm",
    "rtdose_expb.dcm",
    "examples_overlay.dcm",
];

/// pydicom's bundled files bravais refuses, and a word of the message.
const REFUSED: &[(&str, &str)] = &[
    ("MR_small_jp2klossless.dcm", "JPEG 2000"),
    ("MR_small_jpeg_ls_lossless.dcm", "JPEG-LS"),
    ("SC_rgb_small_odd.dcm", "colour"),
    ("SC_rgb_rle.dcm", "colour"),
    ("examples_palette.dcm", "PALETTE COLOR"),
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
    let inputs: Vec<_> = BUNDLED.iter().map(|n| Input::of(path(n))).collect();
    for ((n, input), (meta, want)) in BUNDLED
        .iter()
        .zip(&inputs)
        .zip(dump(&inputs, scratch.path()))
    {
        assert!(
            meta["error"].is_null(),
            "{n}: pydicom failed: {}",
            meta["error"]
        );
        compare(n, input, &meta, &want);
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

/// The `(folder, --series)` pairs of a [`bravais::volume::io::IoError::SeriesBelow`] listing
/// on stderr: one line per series, `bravais render FOLDER [--series i]   # …`.
fn listed(stderr: &str) -> Vec<(String, Option<String>)> {
    stderr
        .lines()
        .skip(1)
        .map(|l| {
            let cmd = l.trim().split("   #").next().unwrap();
            let rest = cmd
                .strip_prefix("bravais render ")
                .unwrap_or_else(|| panic!("not a command: {l}"));
            match rest.split_once(" --series ") {
                Some((p, i)) => (p.to_string(), Some(i.to_string())),
                None => (rest.to_string(), None),
            }
        })
        .collect()
}

/// A study folder (series only in subfolders) and a DICOMDIR list the series below them, one
/// line each with the command that opens it, exit 2; each command opens the series pydicom
/// finds in that folder.
#[test]
fn study_folders_and_dicomdir_list_their_series() {
    let test = "study_folders_and_dicomdir_list_their_series";
    if !pydicom(test) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    python(&["make", s(dir.path())]);
    let paths: serde_json::Value =
        serde_json::from_slice(&python(&["testdata", "DICOMDIR"])).unwrap();
    let dicomdir = PathBuf::from(paths["DICOMDIR"].as_str().unwrap());
    let roots = [
        dir.path().join("study"),
        dicomdir.clone(),
        dicomdir.parent().unwrap().to_path_buf(),
    ];
    for root in &roots {
        let peer: serde_json::Value =
            serde_json::from_slice(&python(&["series", s(root)])).unwrap();
        let mut want: Vec<(String, Option<String>, String)> = Vec::new();
        for (folder, uids) in peer.as_object().unwrap() {
            let uids = uids.as_array().unwrap();
            for (i, u) in uids.iter().enumerate() {
                let pick = (uids.len() > 1).then(|| i.to_string());
                want.push((folder.clone(), pick, u.as_str().unwrap().to_string()));
            }
        }
        for cmd in ["info", "render"] {
            let out = bravais(
                &[cmd, s(root), "-o", "/nonexistent/x.png"][..if cmd == "info" { 2 } else { 4 }],
            );
            assert_eq!(out.status.code(), Some(2), "{cmd} {}", root.display());
            let err = String::from_utf8_lossy(&out.stderr).to_string();
            assert!(
                err.starts_with(&format!("bravais: error: {}: ", root.display()))
                    && err
                        .lines()
                        .next()
                        .unwrap()
                        .contains(&format!("{} series", want.len())),
                "{err}"
            );
            let mut got = listed(&err);
            got.sort();
            let mut expect: Vec<_> = want.iter().map(|w| (w.0.clone(), w.1.clone())).collect();
            expect.sort();
            assert_eq!(got, expect, "{}: {err}", root.display());
        }
        // Each command opens the series pydicom found there (its UID, by `info`).
        for (folder, pick, uid) in &want {
            let mut args = vec!["info", folder.as_str(), "--json"];
            if let Some(i) = pick {
                args.extend(["--series", i]);
            }
            let out = bravais(&args);
            let text = String::from_utf8_lossy(&out.stdout).to_string();
            let err = String::from_utf8_lossy(&out.stderr).to_string();
            // Series whose pixels bravais cannot decode (JPEG 2000 in pydicom's set) still
            // list; the listing's UID is then checked through the error-free listing.
            if out.status.success() {
                let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
                let uids: Vec<&str> = v["series"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|s| s["uid"].as_str().unwrap())
                    .collect();
                assert!(uids.contains(&uid.as_str()), "{folder}: {uids:?} vs {uid}");
            } else {
                assert_eq!(out.status.code(), Some(2), "{folder}: {err}");
                assert_eq!(err.lines().count(), 1, "{folder}: {err}");
            }
        }
    }
}

/// One slice file of a series: the volume opens, with a note that its folder holds the other
/// slices (as many as pydicom finds of that SeriesInstanceUID) and how to open them.
#[test]
fn one_file_of_a_series_says_the_folder_holds_more() {
    let test = "one_file_of_a_series_says_the_folder_holds_more";
    if !pydicom(test) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    python(&["make", s(dir.path())]);
    let folder = dir.path().join("axial-i16");
    let peer: serde_json::Value = serde_json::from_slice(&python(&["series", s(&folder)])).unwrap();
    assert_eq!(peer.as_object().unwrap().len(), 1, "{peer}");
    let slices = std::fs::read_dir(&folder)
        .unwrap()
        .filter(|e| {
            let p = e.as_ref().unwrap().path();
            p.file_name().unwrap().to_str().unwrap().starts_with("IM")
        })
        .count();
    let one = folder.join("IM0");
    let note = format!(
        "{} holds {} more slices of this series",
        folder.display(),
        slices - 1
    );
    let info = ok(&bravais(&["info", s(&one)]));
    assert!(
        info.contains(&note) && info.contains(&format!("bravais render {}", folder.display())),
        "{info}"
    );
    let png = dir.path().join("one.png");
    let out = bravais(&["render", s(&one), "-o", s(&png), "--size", "8x8"]);
    ok(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains(&note));
    // The whole folder has no such note.
    let all = ok(&bravais(&["info", s(&folder)]));
    assert!(!all.contains("more slices"), "{all}");
}

/// A CT series of i16 with slope 1 and intercept −1024 keeps its integers: 2 bytes a sample
/// in memory, and the memory limit counts 2 bytes, not the 8 of f64 values.
#[test]
fn rescaled_ct_keeps_its_integers() {
    let test = "rescaled_ct_keeps_its_integers";
    if !pydicom(test) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    python(&["make", s(dir.path())]);
    let ct = dir.path().join("ct-hu");
    let n = 6 * 5 * 4;
    let raw = load_raw(
        &ct,
        &ReadOptions {
            max_bytes: 2 * n as u64,
            ..ReadOptions::default()
        },
    )
    .unwrap();
    assert_eq!(raw.samples.stored_type(), VoxelType::I16);
    let e = load_raw(
        &ct,
        &ReadOptions {
            max_bytes: 2 * n as u64 - 1,
            ..ReadOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains(&format!("need {} bytes", 2 * n)), "{e}");
    let vol = bravais::volume::io::load(&ct, &bravais::volume::io::LoadOptions::default()).unwrap();
    assert!(vol.is_compact() && vol.storage_bytes() == 2 * n);
    // The samples decode to the normalised values of the f64 values, within f32 rounding.
    let values = RawSamples::F64(samples(&raw.samples));
    let f64_vol = bravais::volume::Volume::new(
        bravais::lattice::Lattice::Cc,
        raw.dims,
        raw.spacing,
        raw.origin,
        bravais::volume::Layout::Separate,
        &values,
        bravais::volume::Normalize::DataRange,
    )
    .unwrap();
    assert!(!f64_vol.is_compact() && f64_vol.storage_bytes() == 4 * n);
    assert_eq!(vol.data_range(), f64_vol.data_range());
    for (i, (a, b)) in vol.values().iter().zip(f64_vol.values()).enumerate() {
        assert!(
            (a - b).abs() <= 2.0 * f32::EPSILON,
            "sample {i}: {a} vs {b}"
        );
    }
    // `info` solves no spline coefficients: it reports what they would take.
    let info = json(&bravais(&["info", s(&ct), "--json"]));
    for c in info["coefficients"].as_array().unwrap() {
        assert!(c.get("build_ms").is_none(), "{c}");
        assert_eq!(c["bytes"], 4 * n, "{c}");
    }
}

/// RT Dose values are DoseGridScaling times the stored integers, in DoseUnits, and `info`
/// says so.
#[test]
fn rt_dose_values_are_scaled_and_say_their_units() {
    let test = "rt_dose_values_are_scaled_and_say_their_units";
    if !pydicom(test) {
        return;
    }
    let paths: serde_json::Value =
        serde_json::from_slice(&python(&["testdata", "rtdose.dcm"])).unwrap();
    let info = ok(&bravais(&["info", paths["rtdose.dcm"].as_str().unwrap()]));
    // pydicom: ds.DoseUnits is RELATIVE in this file.
    assert!(
        info.contains("DoseGridScaling") && info.contains("DoseUnits RELATIVE"),
        "{info}"
    );
}

/// JPEG extended with 12-bit samples (`JPGExtended.dcm`), which jpeg-decoder refuses, decodes
/// as pydicom (with pylibjpeg) decodes it, to within the ±1 by which two conforming inverse
/// DCTs may differ (ITU-T T.83); most samples are equal (98.6 % against pylibjpeg-libjpeg 2.5).
#[test]
fn jpeg_extended_12_bit_decodes_like_pydicom() {
    let test = "jpeg_extended_12_bit_decodes_like_pydicom";
    if !pydicom(test) {
        return;
    }
    let paths: serde_json::Value =
        serde_json::from_slice(&python(&["testdata", "JPGExtended.dcm"])).unwrap();
    let path = PathBuf::from(paths["JPGExtended.dcm"].as_str().unwrap());
    let scratch = tempfile::tempdir().unwrap();
    let (meta, want) = dump(&[Input::of(path.clone())], scratch.path()).remove(0);
    let decodes = meta["error"].is_null();
    if !available(
        test,
        decodes,
        "pydicom cannot decode JPEG extended here (pip install pylibjpeg pylibjpeg-libjpeg)",
    ) {
        return;
    }
    let raw = load_raw(&path, &ReadOptions::default()).unwrap();
    assert_eq!(raw.samples.voxel_type(), VoxelType::U16);
    let ours = samples(&raw.samples);
    assert_eq!(ours.len(), want.len());
    let worst = ours
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let equal = ours.iter().zip(&want).filter(|(a, b)| a == b).count();
    assert!(worst <= 1.0, "largest difference {worst}");
    assert!(
        equal as f64 >= 0.95 * want.len() as f64,
        "{equal} of {} samples equal",
        want.len()
    );
}
