//! Golden renders: every bundled scene and a matrix of command-line renders (each lattice,
//! filter, mode, gradient method, layout, brick size, projection and render switch) must give
//! the same pixels as the hashes in `tests/data/golden.txt`.
//!
//! The hashes were recorded before the table-driven restructuring (issue 15), so they prove
//! that a change of structure changed no image. A change that *means* to change images re-records
//! them with `BRAVAIS_BLESS=1 cargo test --release --test golden` and says why in its commit.
//!
//! The hash is FNV-1a (64 bit) over the width, the height and the decoded 8-bit RGBA pixels, so
//! it does not depend on how the PNG encoder compresses them.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/golden.txt");

/// Synthetic signals at a small sample count and image size: cheap, yet every code path.
const SYNTH: &str = "--samples 20000 --size 40x40";

/// `(name, arguments)` of the command-line matrix.
fn matrix() -> Vec<(String, String)> {
    let mut m = Vec::new();
    let filters: [(&str, &[&str]); 3] = [
        ("cc", &["nearest", "trilinear", "tricubic", "analytic"]),
        ("bcc", &["nearest", "dc-spline", "box-spline", "analytic"]),
        ("fcc", &["nearest", "dc-spline", "analytic"]),
    ];
    // Every lattice x filter x mode; DVR and iso shaded (filter gradients).
    for (lattice, fs) in filters {
        for f in fs {
            for mode in ["dvr", "mip", "minip", "average", "iso", "slice"] {
                let shading = if matches!(mode, "dvr" | "iso") {
                    "phong"
                } else {
                    "none"
                };
                m.push((
                    format!("{lattice}-{f}-{mode}"),
                    format!(
                        "--signal ml --lattice {lattice} --filter {f} --mode {mode} --shading {shading} {SYNTH}"
                    ),
                ));
            }
        }
    }
    // Every gradient method on every lattice filter, in a shaded isosurface and a shaded DVR.
    for (lattice, fs) in filters {
        for f in fs.iter().filter(|f| **f != "analytic") {
            for g in ["central", "precomputed"] {
                for mode in ["iso", "dvr"] {
                    m.push((
                        format!("{lattice}-{f}-{g}-{mode}"),
                        format!(
                            "--signal ml --lattice {lattice} --filter {f} --gradient {g} --mode {mode} --shading phong {SYNTH}"
                        ),
                    ));
                }
            }
        }
    }
    // Storage: both coset layouts and bricks on every lattice.
    for lattice in ["cc", "bcc", "fcc"] {
        for layout in ["separate", "interleaved"] {
            if lattice == "cc" && layout == "interleaved" {
                continue;
            }
            for bricks in [1, 4] {
                m.push((
                    format!("{lattice}-{layout}-bricks{bricks}"),
                    format!(
                        "--signal ml --lattice {lattice} --layout {layout} --bricks {bricks} --mode dvr --shading phong {SYNTH}"
                    ),
                ));
            }
        }
    }
    // Signals, camera and render switches.
    let extra = [
        ("sphere-bcc-iso", "--signal sphere --lattice bcc --mode iso"),
        ("ramp-fcc-dvr", "--signal ramp --lattice fcc --mode dvr"),
        (
            "ortho-roll",
            "--signal ml --lattice cc --projection orthographic --roll 180 --azimuth -40 --elevation 60",
        ),
        (
            "camera-near-wide",
            "--signal ml --lattice fcc --distance 1.5 --fov 70",
        ),
        (
            "jitter-dvr",
            "--signal ml --lattice bcc --mode dvr --jitter",
        ),
        (
            "no-termination",
            "--signal ml --lattice bcc --mode dvr --termination 1",
        ),
        (
            "no-skip-iso",
            "--signal ml --lattice cc --mode iso --no-skip",
        ),
        (
            "reference-dvr",
            "--signal ml --lattice bcc --mode dvr --shading phong --reference",
        ),
        (
            "reference-iso",
            "--signal ml --lattice fcc --mode iso --reference",
        ),
        (
            "fine-step",
            "--signal ml --lattice bcc --mode dvr --step 0.1",
        ),
        ("iso-level", "--signal ml --lattice cc --mode iso --iso 0.3"),
        ("two-threads", "--signal ml --lattice bcc --threads 2"),
    ];
    for (name, args) in extra {
        m.push((name.to_string(), format!("{args} {SYNTH}")));
    }
    m
}

/// FNV-1a over the image's size and RGBA8 pixels.
fn pixel_hash(path: &Path) -> u64 {
    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path).expect("the render wrote its PNG"),
    ));
    let mut r = dec.read_info().expect("a PNG");
    let mut buf = vec![0; r.output_buffer_size().expect("a sized PNG")];
    let info = r.next_frame(&mut buf).expect("PNG pixels");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |b: u8| {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    };
    for b in info
        .width
        .to_le_bytes()
        .into_iter()
        .chain(info.height.to_le_bytes())
    {
        eat(b);
    }
    let bytes = &buf[..info.buffer_size()];
    let channels = info.color_type.samples();
    assert_eq!(info.bit_depth, png::BitDepth::Eight, "{}", path.display());
    for px in bytes.chunks_exact(channels) {
        let rgba = match channels {
            4 => [px[0], px[1], px[2], px[3]],
            3 => [px[0], px[1], px[2], 255],
            _ => panic!("{}: unexpected colour type", path.display()),
        };
        rgba.into_iter().for_each(&mut eat);
    }
    h
}

/// The binary under test: this build's, or `BRAVAIS_GOLDEN_BIN` (an older build, to keep its
/// renders for `benches/golden_diff.sh`).
fn binary() -> PathBuf {
    std::env::var_os("BRAVAIS_GOLDEN_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_bravais")))
}

fn render(dir: &Path, name: &str, args: &[String]) -> u64 {
    let out = dir.join(format!("{name}.png"));
    let run = std::process::Command::new(binary())
        .arg("render")
        .args(args)
        .arg("-o")
        .arg(&out)
        .output()
        .expect("run bravais");
    assert!(
        run.status.success(),
        "{name}: bravais render {args:?} failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    pixel_hash(&out)
}

/// Every case: the matrix, and each bundled scene (the real-data ones when `../shared/data` is
/// there).
fn cases() -> Vec<(String, Vec<String>)> {
    let mut cases: Vec<(String, Vec<String>)> = matrix()
        .into_iter()
        .map(|(n, a)| (n, a.split_whitespace().map(String::from).collect()))
        .collect();
    let scenes = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenes"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(&scenes)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let data = common::shared_data("golden renders of the real-data scenes").is_some();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        if text.contains("shared/data") && !data {
            continue;
        }
        let name = format!("scene-{}", f.file_stem().unwrap().to_string_lossy());
        cases.push((name, vec![f.display().to_string()]));
    }
    cases
}

#[test]
fn renders_match_the_recorded_hashes() {
    let cases = cases();
    assert!(
        cases.len() >= 40 + 5,
        "the matrix shrank: {} cases",
        cases.len()
    );
    // `BRAVAIS_GOLDEN_KEEP=DIR`: render every case into DIR and compare nothing (the renders of
    // two builds side by side, `benches/golden_diff.sh`, show how far a re-record moves them).
    let keep = std::env::var_os("BRAVAIS_GOLDEN_KEEP").map(PathBuf::from);
    let tmp = tempfile::tempdir().unwrap();
    let dir = match &keep {
        Some(k) => {
            std::fs::create_dir_all(k).unwrap();
            k.clone()
        }
        None => tmp.path().to_path_buf(),
    };
    // Two at a time: each render is one process that uses every core itself.
    let got: BTreeMap<String, u64> = std::thread::scope(|s| {
        let chunks: Vec<_> = cases.chunks(cases.len().div_ceil(2)).collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                let dir = dir.as_path();
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|(n, a)| (n.clone(), render(dir, n, a)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    if let Some(k) = keep {
        println!("kept {} renders in {}", got.len(), k.display());
        return;
    }
    if std::env::var("BRAVAIS_BLESS").as_deref() == Ok("1") {
        let text: String = got.iter().map(|(n, h)| format!("{n} {h:016x}\n")).collect();
        std::fs::write(GOLDEN, text).unwrap();
        println!("recorded {} hashes in {GOLDEN}", got.len());
        return;
    }
    let want: BTreeMap<String, u64> = std::fs::read_to_string(GOLDEN)
        .expect("tests/data/golden.txt (record it with BRAVAIS_BLESS=1)")
        .lines()
        .map(|l| {
            let (n, h) = l.split_once(' ').expect("NAME HASH");
            (
                n.to_string(),
                u64::from_str_radix(h, 16).expect("a hex hash"),
            )
        })
        .collect();
    let mut wrong = Vec::new();
    for (n, h) in &got {
        match want.get(n) {
            Some(w) if w == h => {}
            Some(w) => wrong.push(format!("{n}: {h:016x}, recorded {w:016x}")),
            None => wrong.push(format!("{n}: no recorded hash")),
        }
    }
    assert!(
        wrong.is_empty(),
        "{} of {} renders changed:\n{}",
        wrong.len(),
        got.len(),
        wrong.join("\n")
    );
}
