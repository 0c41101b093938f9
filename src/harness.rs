//! The fuzzing harness: what the cargo-fuzz targets in `fuzz/` run on every input, and what
//! `tests/fuzz_regressions.rs` runs on every input those targets ever crashed on.
//!
//! [`run`] takes arbitrary bytes, turns them into the files one reader opens (or into a scene),
//! runs bravais on them as the command line would, and panics only when bravais breaks one of
//! its promises about bad input (docs/STABILITY.md):
//!
//! - a reader either returns a volume or an error, never panics, and never allocates past the
//!   memory limit (the harness sets [`MAX_BYTES`]; libFuzzer's RSS limit catches a breach);
//! - an error is one line that names the file it was given;
//! - a volume it returns renders (a tiny default-scene frame) with every pixel finite, colour
//!   non-negative and alpha in `[0, 1]`;
//! - a scene either fails to parse or plan with a one-line message, or renders such a frame.
//!
//! Detached formats need two files, so an input that contains [`SPLIT`] is cut there: the bytes
//! before it are the header, the bytes after it the data file `d.raw` (the seed corpus headers
//! name it). A DICOM input is one file, or (first byte odd) a folder of slices cut at every
//! [`SPLIT`]; a Zarr input is a store, each part cut at [`SPLIT`] a relative path, a newline and
//! the file's bytes (`zarr.json`, `c/0/0/0`, `0/.zarray`, …). Gzip variants are made by the harness compressing the fuzzed bytes, so the fuzzer
//! explores the decoder behind the compression rather than the deflate format itself; one mode
//! per reader writes the bytes as they are under a `.gz` name to reach the corrupt-stream path.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::pipeline;
use crate::render::Framebuffer;
use crate::scene::Scene;
use crate::volume::io::{self, Elem, LoadOptions, RawSpec, ReadOptions};
use crate::volume::synth::{self, Signal};
use crate::volume::{Layout, Volume};

/// Memory limit given to the readers under fuzzing (`--max-memory 64M`).
pub const MAX_BYTES: u64 = 64 << 20;

/// Volumes up to this many samples are rendered after they load (larger ones only load).
pub const MAX_RENDER_SAMPLES: usize = 1 << 16;

/// Where an input is cut into header and data file.
pub const SPLIT: &[u8] = b"\n--bravais-fuzz-data--\n";

/// One fuzz target: a reader, or the scene parser and planner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    Nrrd,
    Nifti,
    Vtk,
    Mhd,
    Dat,
    Npy,
    Raw,
    Scene,
    Dicom,
    Zarr,
}

impl Target {
    /// Every target, in the order of `fuzz/Cargo.toml`.
    pub const ALL: [Target; 10] = [
        Target::Nrrd,
        Target::Nifti,
        Target::Vtk,
        Target::Mhd,
        Target::Dat,
        Target::Npy,
        Target::Raw,
        Target::Scene,
        Target::Dicom,
        Target::Zarr,
    ];

    /// The target's name (its binary in `fuzz/`, its folder of regression inputs).
    pub fn name(self) -> &'static str {
        match self {
            Target::Nrrd => "nrrd",
            Target::Nifti => "nifti",
            Target::Vtk => "vtk",
            Target::Mhd => "mhd",
            Target::Dat => "dat",
            Target::Npy => "npy",
            Target::Raw => "raw",
            Target::Scene => "scene",
            Target::Dicom => "dicom",
            Target::Zarr => "zarr",
        }
    }
}

/// Runs `target` on `data` (see the module documentation for what it checks).
pub fn run(target: Target, data: &[u8]) {
    let (head, tail) = split(data);
    match target {
        Target::Nrrd => match tail {
            Some(t) => read(&[("v.nhdr", head), ("d.raw", t)], "v.nhdr", None),
            None => read(&[("v.nrrd", data)], "v.nrrd", None),
        },
        Target::Vtk => read(&[("v.vtk", data)], "v.vtk", None),
        Target::Mhd => match tail {
            Some(t) => read(&[("v.mhd", head), ("d.raw", t)], "v.mhd", None),
            None => read(&[("v.mha", data)], "v.mha", None),
        },
        Target::Dat => match tail {
            Some(t) => read(&[("v.dat", head), ("d.raw", t)], "v.dat", None),
            None => read(&[("v.dat", data)], "v.dat", None),
        },
        Target::Nifti => {
            let Some((&mode, rest)) = data.split_first() else {
                return;
            };
            let (head, tail) = split(rest);
            match (mode % 4, tail) {
                (0, _) => read(&[("v.nii", rest)], "v.nii", None),
                (1, _) => read(&[("v.nii.gz", &gzip(rest))], "v.nii.gz", None),
                (2, Some(t)) => read(&[("v.hdr", head), ("v.img", t)], "v.hdr", None),
                (2, None) => read(&[("v.hdr", rest)], "v.hdr", None),
                (_, _) => read(&[("v.nii.gz", rest)], "v.nii.gz", None),
            }
        }
        Target::Npy => {
            let Some((&mode, rest)) = data.split_first() else {
                return;
            };
            match mode % 3 {
                0 => read(&[("v.npy", rest)], "v.npy", None),
                1 => read(&[("v.npz", &npz(rest))], "v.npz", None),
                _ => read(&[("v.npz", rest)], "v.npz", None),
            }
        }
        Target::Raw => {
            let Some((spec, gz, rest)) = raw_spec(data) else {
                return;
            };
            if gz {
                read(&[("v.raw.gz", &gzip(rest))], "v.raw.gz", Some(spec));
            } else {
                read(&[("v.raw", rest)], "v.raw", Some(spec));
            }
        }
        Target::Scene => scene(data),
        Target::Dicom => {
            // first byte even: one file; odd: a folder of slices, the rest cut at every SPLIT
            let Some((&mode, rest)) = data.split_first() else {
                return;
            };
            if mode % 2 == 0 {
                read(&[("v.dcm", rest)], "v.dcm", None);
            } else {
                let names: Vec<String> = (0..parts(rest).len())
                    .map(|i| format!("s/{i}.dcm"))
                    .collect();
                let files: Vec<(&str, &[u8])> =
                    names.iter().map(String::as_str).zip(parts(rest)).collect();
                read(&files, "s", None);
            }
        }
        Target::Zarr => {
            // parts cut at every SPLIT, each `relative/path` then a newline then the bytes,
            // written below `v.zarr/` (names of safe characters only, at most 8 levels)
            let mut files: Vec<(String, &[u8])> = Vec::new();
            for p in parts(data) {
                let Some(nl) = p.iter().position(|&b| b == b'\n') else {
                    continue;
                };
                let name = String::from_utf8_lossy(&p[..nl]).to_string();
                let safe = !name.is_empty()
                    && name.split('/').count() <= 8
                    && name
                        .split('/')
                        .all(|c| !c.is_empty() && c != "." && c != "..")
                    && name
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || "._-/".contains(c));
                if safe {
                    files.push((format!("v.zarr/{name}"), &p[nl + 1..]));
                }
            }
            let files: Vec<(&str, &[u8])> = files.iter().map(|(n, b)| (n.as_str(), *b)).collect();
            read(&files, "v.zarr", None);
        }
    }
}

/// `data` cut at every [`SPLIT`].
fn parts(data: &[u8]) -> Vec<&[u8]> {
    let mut out = Vec::new();
    let mut rest = data;
    while let (head, Some(tail)) = split(rest) {
        out.push(head);
        rest = tail;
    }
    out.push(rest);
    out
}

/// `data` cut at the first [`SPLIT`]: `(head, Some(tail))`, or `(data, None)` without one.
fn split(data: &[u8]) -> (&[u8], Option<&[u8]>) {
    match data.windows(SPLIT.len()).position(|w| w == SPLIT) {
        Some(i) => (&data[..i], Some(&data[i + SPLIT.len()..])),
        None => (data, None),
    }
}

/// `bytes` gzip-compressed in memory (fast level); the reader tests make their `.gz` files
/// with it too.
pub(crate) fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(bytes).expect("gzip into memory");
    e.finish().expect("gzip into memory")
}

/// A zip archive in memory of `members` (name, bytes), each stored or compressed by `method`.
pub(crate) fn zip_of(members: &[(&str, &[u8])], method: zip::CompressionMethod) -> Vec<u8> {
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default().compression_method(method);
    for (name, bytes) in members {
        w.start_file(*name, opts).expect("zip into memory");
        w.write_all(bytes).expect("zip into memory");
    }
    w.finish().expect("zip into memory").into_inner()
}

/// An `.npz` archive holding `bytes` as its member `arr_0.npy` (deflated).
fn npz(bytes: &[u8]) -> Vec<u8> {
    zip_of(&[("arr_0.npy", bytes)], zip::CompressionMethod::Deflated)
}

/// The headerless-raw layout from the first 10 bytes: dims `0..=9` per axis, the element type,
/// byte order, an offset `0..16`, a spacing per axis from a list of good and bad values, and
/// whether the file is gzipped. The rest is the file.
fn raw_spec(data: &[u8]) -> Option<(RawSpec, bool, &[u8])> {
    if data.len() < 10 {
        return None;
    }
    use Elem::*;
    const ELEMS: [Elem; 8] = [U8, I8, U16, I16, U32, I32, F32, F64];
    const SPACINGS: [f64; 8] = [1.0, 0.5, 1e-30, 1e30, 0.0, -1.0, f64::NAN, f64::INFINITY];
    let spec = RawSpec {
        dims: [0, 1, 2].map(|k| (data[k] % 10) as usize),
        elem: ELEMS[(data[3] % 8) as usize],
        big_endian: data[4] & 1 == 1,
        offset: (data[5] % 16) as u64,
        spacing: [6, 7, 8].map(|k| SPACINGS[(data[k] % 8) as usize]),
    };
    Some((spec, data[9] & 1 == 1, &data[10..]))
}

/// This process's scratch folder (removed and made afresh on first use).
fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let base = if Path::new("/dev/shm").is_dir() {
            PathBuf::from("/dev/shm")
        } else {
            std::env::temp_dir()
        };
        let d = base.join(format!("bravais-fuzz-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("fuzz scratch folder");
        d
    })
}

/// Writes `files` into the scratch folder (alone), opens `open` as the CLI would, and checks the
/// outcome.
fn read(files: &[(&str, &[u8])], open: &str, raw: Option<RawSpec>) {
    let dir = scratch();
    for entry in std::fs::read_dir(dir)
        .expect("list fuzz scratch folder")
        .flatten()
    {
        let p = entry.path();
        if p.is_dir() {
            let _ = std::fs::remove_dir_all(&p);
        } else {
            let _ = std::fs::remove_file(&p);
        }
    }
    if files.is_empty() {
        return;
    }
    for (name, bytes) in files {
        let p = dir.join(name);
        if let Some(parent) = p.parent() {
            let _ = std::fs::create_dir_all(parent);
        }
        // a name that is also another file's folder (`c` and `c/0`) is skipped
        let _ = std::fs::write(&p, bytes);
    }
    let path = dir.join(open);
    let opts = LoadOptions {
        read: ReadOptions {
            max_bytes: MAX_BYTES,
            raw,
            non_finite: Default::default(),
            frame: None,
            series: None,
            acquisition: None,
            level: None,
        },
        ..LoadOptions::default()
    };
    match io::load(&path, &opts) {
        Ok(volume) => render_small(volume),
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.contains('\n'), "error spans lines: {msg:?}");
            // It names the file opened, or (detached data) the data file and then that one.
            assert!(
                msg.contains(&dir.display().to_string()),
                "error does not name the file: {msg:?}"
            );
        }
    }
}

/// Renders `volume` with the default scene at 6×6 (small volumes only) and checks the pixels.
fn render_small(volume: Volume) {
    if volume.sample_count() > MAX_RENDER_SAMPLES {
        return;
    }
    let mut scene = Scene::default_scene();
    scene.render.size = Some([6, 6]);
    // the default scene's isovalue is a normalised one (a volume with units would read it in
    // its own values: 0.5 HU, or 0.5 against a range of 10⁻³²¹)
    scene.render.values = Some(crate::scene::Values::Normalized);
    match scene.plan_volume(volume, None) {
        Ok(plan) => check_frame(&pipeline::render_plan(&plan).image),
        Err(e) => panic!("a volume that loaded must plan with the default scene: {e}"),
    }
}

/// Every pixel finite, colour non-negative, alpha in `[0, 1]`.
pub fn check_frame(fb: &Framebuffer) {
    for (i, p) in fb.pixels.iter().enumerate() {
        assert!(
            p.iter().all(|c| c.is_finite()) && p[..3].iter().all(|&c| c >= 0.0),
            "pixel {i} is {p:?}"
        );
        assert!((0.0..=1.0).contains(&p[3]), "pixel {i} alpha {}", p[3]);
    }
}

/// A scene from `data`: parse it; plan it around its own synthetic volume when that is small,
/// else around a small ML volume (files are not opened); render it at most 8×8 with a step of
/// at least 0.1.
fn scene(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let scene = match Scene::parse(text) {
        Ok(s) => s,
        Err(msg) => {
            assert!(!msg.contains('\n'), "parse error spans lines: {msg:?}");
            assert!(!msg.is_empty(), "empty parse error");
            return;
        }
    };
    let small = scene.volume.path.is_none()
        && scene.volume.signal.is_some()
        && scene.volume.samples.is_some_and(|n| n <= 4096);
    let loaded = if small {
        scene.load_volume()
    } else {
        synth::sample_cube(
            Signal::ML,
            crate::lattice::Lattice::Bcc,
            512,
            Layout::Separate,
        )
        .map(|v| (v, Some(Signal::ML)))
        .map_err(Into::into)
    };
    let (volume, signal) = match loaded {
        Ok(v) => v,
        Err(e) => {
            let msg = e.to_string();
            assert!(
                !msg.contains('\n') && !msg.is_empty(),
                "volume error: {msg:?}"
            );
            return;
        }
    };
    match scene.plan_volume(volume, signal) {
        Ok(mut plan) => {
            let s = plan.settings();
            let (w, h, step) = (s.width.min(8), s.height.min(8), s.step.max(0.1));
            plan.set_size(w, h);
            plan.set_step(step);
            check_frame(&pipeline::render_plan(&plan).image);
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(
                !msg.contains('\n') && !msg.is_empty(),
                "plan error: {msg:?}"
            );
        }
    }
}
