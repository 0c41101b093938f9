//! The Zarr / OME-Zarr reader against the Python readers: `tests/peers/zarr_dump.py` writes
//! stores with zarr-python (Zarr v2 and v3: zstd, gzip, Blosc, sharding, missing chunks, 4-D) and
//! ome-zarr-py (OME-NGFF 0.4 and 0.5 pyramids with non-unit scales, a t, z, y, x image), reads
//! them back with `zarr.open_array` and `ome_zarr.reader` and dumps every level's values, scales
//! and translations; each level must read value for value, with the spacing and origin of its
//! scale and translation. Then the command line: the default level under a small memory limit
//! (a coarser level, and the note saying so), `--level`, `info`'s pyramid listing.
//!
//! Without python3 and the `zarr`, `ome-zarr` and `numpy` modules the tests skip with a message,
//! except under `CI=true`, where they fail (`.ci/run` installs them).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use bravais::volume::io::{ReadOptions, load_raw};
use serde_json::Value;

mod common;
use common::available;
use common::run::{bravais, error_line, json, ok, s};

/// The folder the script wrote and its manifest, once per test binary; `None` when the peers
/// are missing (see [`available`]).
fn peers(test: &str) -> Option<&'static (PathBuf, Value)> {
    static DUMP: OnceLock<Result<(PathBuf, Value), String>> = OnceLock::new();
    let d = DUMP.get_or_init(|| {
        let probe = Command::new("python3")
            .args(["-c", "import zarr, ome_zarr, numpy"])
            .output();
        match probe {
            Ok(o) if o.status.success() => {}
            _ => return Err("python3 with zarr, ome-zarr and numpy is not installed".into()),
        }
        let dir = tempfile::tempdir().unwrap().keep();
        let out = Command::new("python3")
            .arg(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/tests/peers/zarr_dump.py"
            ))
            .arg(&dir)
            .output()
            .expect("run zarr_dump.py");
        assert!(
            out.status.success(),
            "zarr_dump.py failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let m = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
        Ok((dir, serde_json::from_str(&m).unwrap()))
    });
    let why = d.as_ref().err().cloned().unwrap_or_default();
    available(test, d.is_ok(), &why)
        .then(|| d.as_ref().ok())
        .flatten()
}

fn f64s(v: &Value) -> Option<Vec<f64>> {
    v.as_array()
        .map(|a| a.iter().map(|x| x.as_f64().unwrap()).collect())
}

fn dump(dir: &Path, level: &Value) -> Vec<f64> {
    std::fs::read(dir.join(level["dump"].as_str().unwrap()))
        .unwrap()
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// The last three entries of `v` reversed: array order (…, z, y, x) to bravais x, y, z.
fn xyz(v: &[f64]) -> [f64; 3] {
    let n = v.len();
    [v[n - 1], v[n - 2], v[n - 3]]
}

#[test]
fn every_python_written_level_reads_value_for_value() {
    let Some((dir, m)) = peers("every_python_written_level_reads_value_for_value") else {
        return;
    };
    let cases = m["cases"].as_object().unwrap();
    assert!(cases.len() >= 11, "{cases:?}");
    for (case, c) in cases {
        let store = dir.join(c["store"].as_str().unwrap());
        for (i, level) in c["levels"].as_array().unwrap().iter().enumerate() {
            let shape: Vec<usize> = level["shape"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_u64().unwrap() as usize)
                .collect();
            let n = shape.len();
            let frames = if n == 4 { shape[0] } else { 1 };
            let frame_len: usize = shape[n - 3..].iter().product();
            let want = dump(dir, level);
            assert_eq!(want.len(), frames * frame_len, "{case} level {i}");
            let scale = f64s(&level["scale"]).unwrap_or(vec![1.0; n]);
            let trans = f64s(&level["translation"]).unwrap_or(vec![0.0; n]);
            // The pyramid with --level, and the level's own array path.
            let path = level["path"].as_str().unwrap();
            let mut sources = vec![(store.clone(), Some(i))];
            if !path.is_empty() {
                sources.push((store.join(path), None));
            }
            for (src, lvl) in sources {
                for f in 0..frames {
                    let what = format!("{case} level {i} frame {f} via {}", src.display());
                    let opts = ReadOptions {
                        level: lvl,
                        frame: (frames > 1).then_some(f),
                        ..ReadOptions::default()
                    };
                    let v = load_raw(&src, &opts).unwrap_or_else(|e| panic!("{what}: {e}"));
                    assert_eq!(v.dims, [shape[n - 1], shape[n - 2], shape[n - 3]], "{what}");
                    assert_eq!(v.spacing, xyz(&scale), "{what}: spacing");
                    assert_eq!(v.origin, xyz(&trans), "{what}: origin");
                    let got: Vec<f64> = (0..v.samples.len()).map(|k| v.samples.get(k)).collect();
                    let w = &want[f * frame_len..(f + 1) * frame_len];
                    if let Some(k) = (0..frame_len).find(|&k| got[k] != w[k]) {
                        panic!(
                            "{what}: sample {k} is {} in bravais, {} in Python",
                            got[k], w[k]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn a_small_memory_limit_opens_a_coarser_level_and_says_so() {
    let Some((dir, m)) = peers("a_small_memory_limit_opens_a_coarser_level_and_says_so") else {
        return;
    };
    let store = dir.join("ome05.zarr");
    let levels = m["cases"]["ome05"]["levels"].as_array().unwrap();
    let bytes = |l: &Value| -> u64 {
        l["shape"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .product::<u64>()
            * 2
    };
    // Between level 1 and level 0: level 1 opens.
    let limit = (bytes(&levels[0]) - 1).to_string();
    let out = bravais(&["info", s(&store), "--json", "--max-memory", &limit]);
    let j = json(&out);
    let sh = levels[1]["shape"].as_array().unwrap();
    assert_eq!(j["dims"], serde_json::json!([sh[2], sh[1], sh[0]]), "{j}");
    assert_eq!(j["zarr"]["level"], 1, "{j}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("opened pyramid level 1")
            && err.contains("--level")
            && err.contains("--max-memory"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    // --level 0 asks for more than the limit: refused.
    let out = bravais(&["info", s(&store), "--max-memory", &limit, "--level", "0"]);
    let line = error_line(&out, "--level 0");
    assert!(line.contains("memory"), "{line}");
    // Under the coarsest level: refused, naming it.
    let out = bravais(&["info", s(&store), "--max-memory", "100"]);
    let line = error_line(&out, "tiny limit");
    assert!(line.contains("coarsest pyramid level (2"), "{line}");
    // --level picks one; the default is level 0.
    let j = json(&bravais(&["info", s(&store), "--json", "--level", "2"]));
    assert_eq!(j["zarr"]["level"], 2);
    let sp = f64s(&levels[2]["scale"]).unwrap();
    assert_eq!(j["spacing"], serde_json::json!(xyz(&sp)));
    let out = bravais(&["info", s(&store), "--json"]);
    assert_eq!(json(&out)["zarr"]["level"], 0);
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = bravais(&["info", s(&store), "--level", "3"]);
    let line = error_line(&out, "--level 3");
    assert!(line.contains("3 levels (0 to 2)"), "{line}");
}

#[test]
fn info_lists_the_pyramid_and_the_frames() {
    let Some((dir, _)) = peers("info_lists_the_pyramid_and_the_frames") else {
        return;
    };
    let text = ok(&bravais(&["info", s(&dir.join("ome04.zarr"))]));
    for want in [
        "v2, OME-NGFF 0.4, f32",
        "codecs zstd",
        "z (space), y (space), x (space)",
        "level 0*",
        "level 1 ",
        "spacing 1 1.5 3",
    ] {
        assert!(text.contains(want), "want {want:?} in\n{text}");
    }
    let out = bravais(&["info", s(&dir.join("ome-t.zarr"))]);
    let text = ok(&out);
    assert!(text.contains("frame axis  't' (4 frames)"), "{text}");
    assert!(text.contains("t (time, second)"), "{text}");
    assert!(
        text.contains("time points 4 (0 to 3; this is time point 0"),
        "{text}"
    );
    // Rendering says which frame of how many it shows, once, unless --frame picked it.
    let png = dir.join("ome-t.png");
    let out = bravais(&[
        "render",
        s(&dir.join("ome-t.zarr")),
        "--frame",
        "2",
        "--size",
        "16x16",
        "-o",
        s(&png),
    ]);
    ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("holds"), "{err}");
    let out = bravais(&[
        "render",
        s(&dir.join("ome-t.zarr")),
        "--size",
        "16x16",
        "-o",
        s(&png),
    ]);
    ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err.matches("4 time points (0 to 3); rendering time point 0")
            .count(),
        1,
        "{err}"
    );
    let j = json(&bravais(&["info", s(&dir.join("v3-shard.zarr")), "--json"]));
    assert_eq!(j["zarr"]["levels"][0]["codecs"], "sharding(bytes, zstd)");
    assert_eq!(j["zarr"]["ome"], Value::Null);
    // A pyramid renders like any volume.
    let png = dir.join("ome05.png");
    ok(&bravais(&[
        "render",
        s(&dir.join("ome05.zarr")),
        "--level",
        "1",
        "--size",
        "16x16",
        "-o",
        s(&png),
    ]));
    assert!(png.is_file());
}
