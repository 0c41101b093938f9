//! Cross-checks of the readers against independent peers, sample by sample:
//!
//! * Teem (`unu`, Debian package `teem-apps`, where the binary may be called `teem-unu`): every
//!   NRRD is converted with `unu convert -t double | unu save -f nrrd -e raw -en little` and
//!   compared with what bravais reads, together with `unu minmax`.
//! * nibabel: `tests/peers/nibabel_dump.py` writes synthetic files with nibabel (NIfTI-1 and
//!   NIfTI-2, single files and `.hdr`/`.img` pairs, plain and gzip, both byte orders, scaled,
//!   oblique, reflected and sheared affines, Analyze 7.5) and dumps `get_fdata()` (scaling
//!   applied), the shape, and spacing, origin and axis directions of the affine bravais must use:
//!   nibabel's `img.affine` (sform when `sform_code > 0`, else qform), or the NIfTI standard's
//!   method 1 where both codes are 0 and for Analyze (see the script).
//!
//! A missing peer skips the test with a message, except under `CI=true`, where it fails.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use bravais::volume::io::{LoadOptions, RawVolume, ReadOptions, load, load_raw};
use bravais::volume::{Normalize, RawSamples, Volume, VoxelType};

mod common;
use common::rng::Rng;
use common::{available, shared_data};

fn load_both(path: &Path) -> (RawVolume, Volume) {
    let raw = load_raw(path, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let opts = LoadOptions {
        normalize: Normalize::Fixed(0.0, 1.0),
        ..LoadOptions::default()
    };
    let vol = load(path, &opts).unwrap_or_else(|e| panic!("{e}"));
    (raw, vol)
}

fn samples(s: &RawSamples) -> Vec<f64> {
    (0..s.len()).map(|i| s.get(i)).collect()
}

// ---------------------------------------------------------------------------------------------
// Teem

/// The `unu` binary, if installed under either name.
fn unu() -> Option<&'static str> {
    ["unu", "teem-unu"].into_iter().find(|b| {
        Command::new(b)
            .arg("minmax")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok()
    })
}

struct TeemDump {
    sizes: Vec<usize>,
    spacing: Vec<f64>,
    data: Vec<f64>,
    min: f64,
    max: f64,
}

fn run(cmd: &mut Command) -> Vec<u8> {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// What Teem reads from `input`: converted to double, saved raw little-endian to `out`.
fn teem_dump(unu: &str, input: &Path, out: &Path) -> TeemDump {
    let mut convert = Command::new(unu)
        .args(["convert", "-t", "double", "-i"])
        .arg(input)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let piped = convert.stdout.take().unwrap();
    let save = Command::new(unu)
        .args(["save", "-f", "nrrd", "-e", "raw", "-en", "little", "-o"])
        .arg(out)
        .stdin(piped)
        .output()
        .unwrap();
    let conv = convert.wait_with_output().unwrap();
    assert!(
        conv.status.success() && save.status.success(),
        "unu failed on {}: {}{}",
        input.display(),
        String::from_utf8_lossy(&conv.stderr),
        String::from_utf8_lossy(&save.stderr)
    );
    let bytes = std::fs::read(out).unwrap();
    let end = bytes
        .windows(2)
        .position(|w| w == b"\n\n")
        .expect("unu output has a header")
        + 2;
    let header = String::from_utf8_lossy(&bytes[..end]).into_owned();
    let field = |name: &str| {
        header
            .lines()
            .find_map(|l| l.strip_prefix(name).map(|v| v.trim().to_string()))
    };
    let sizes: Vec<usize> = field("sizes:")
        .expect("sizes")
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    let spacing: Vec<f64> = if let Some(s) = field("spacings:") {
        s.split_whitespace()
            .map(|t| t.parse::<f64>().unwrap())
            .map(|v| if v.is_nan() { 1.0 } else { v.abs() })
            .collect()
    } else if let Some(d) = field("space directions:") {
        d.split_whitespace()
            .map(|t| {
                if t == "none" {
                    return 1.0;
                }
                let inner = t.trim_start_matches('(').trim_end_matches(')');
                inner
                    .split(',')
                    .map(|c| c.parse::<f64>().unwrap().powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect()
    } else {
        vec![1.0; sizes.len()]
    };
    let data: Vec<f64> = bytes[end..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(data.len() * 8, bytes.len() - end, "unu output size");
    let mm = String::from_utf8(run(Command::new(unu).arg("minmax").arg(input))).unwrap();
    let get = |k: &str| -> f64 {
        mm.lines()
            .find_map(|l| l.strip_prefix(k))
            .unwrap_or_else(|| panic!("unu minmax printed {mm}"))
            .trim()
            .parse()
            .unwrap()
    };
    TeemDump {
        sizes,
        spacing,
        min: get("min:"),
        max: get("max:"),
        data,
    }
}

/// Compares bravais with Teem on one NRRD file.
fn compare_with_teem(unu: &str, input: &Path, scratch: &Path) {
    let name = input.display().to_string();
    let t = teem_dump(unu, input, &scratch.join("teem_out.nrrd"));
    let (raw, vol) = load_both(input);
    // A 4D array with a first or last axis of size 1 is the 3D volume bravais keeps.
    let (mut sizes, mut spacing) = (t.sizes.clone(), t.spacing.clone());
    if sizes.len() == 4 {
        let drop = if sizes[0] == 1 { 0 } else { 3 };
        sizes.remove(drop);
        spacing.remove(drop);
    }
    assert_eq!(sizes, raw.dims.to_vec(), "{name}: dims");
    for k in 0..3 {
        assert!(
            (spacing[k] - raw.spacing[k]).abs() <= 1e-12 * spacing[k],
            "{name}: spacing {:?} (Teem) vs {:?}",
            spacing,
            raw.spacing
        );
    }
    let ours = samples(&raw.samples);
    assert_eq!(ours.len(), t.data.len(), "{name}: sample count");
    let mismatch = ours.iter().zip(&t.data).position(|(a, b)| a != b);
    assert_eq!(mismatch, None, "{name}: first differing sample");
    for (i, (&v, &b)) in vol.values().iter().zip(&t.data).enumerate() {
        assert_eq!(v, b as f32, "{name}: normalised sample {i}");
    }
    let (lo, hi) = vol.data_range();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-5 * a.abs().max(b.abs()).max(1.0);
    assert!(
        close(lo, t.min) && close(hi, t.max),
        "{name}: range {lo}..{hi}, unu minmax {}..{}",
        t.min,
        t.max
    );
}

/// A detached header reached through a symlink reads its relative data file from the link's
/// folder, as Teem does (`nrrdLoad` resolves it against the path as given): bravais and unu read
/// the same samples, and both refuse when that folder has no data, bravais naming the folder.
#[cfg(unix)]
#[test]
fn a_symlinked_nhdr_finds_its_data_where_teem_does() {
    let test = "a_symlinked_nhdr_finds_its_data_where_teem_does";
    let unu = unu();
    if !available(
        test,
        unu.is_some(),
        "Teem's unu is not installed (apt-get install teem-apps)",
    ) {
        return;
    }
    let unu = unu.unwrap();
    let scratch = tempfile::tempdir().unwrap();
    let (real, links) = (scratch.path().join("real"), scratch.path().join("links"));
    std::fs::create_dir_all(&real).unwrap();
    std::fs::create_dir_all(&links).unwrap();
    let header = real.join("h.nhdr");
    std::fs::write(
        &header,
        "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: d.raw\n\n",
    )
    .unwrap();
    std::fs::write(real.join("d.raw"), [1u8, 2, 3, 4, 5, 6, 7, 8]).unwrap();
    std::fs::write(links.join("d.raw"), [11u8, 12, 13, 14, 15, 16, 17, 18]).unwrap();
    let link = links.join("h.nhdr");
    std::os::unix::fs::symlink(&header, &link).unwrap();
    for path in [&header, &link] {
        let teem = teem_dump(unu, path, &scratch.path().join("dump.nrrd"));
        let ours = load_raw(path, &ReadOptions::default()).unwrap();
        assert_eq!(samples(&ours.samples), teem.data, "{}", path.display());
    }
    assert_eq!(
        samples(&load_raw(&link, &ReadOptions::default()).unwrap().samples)[0],
        11.0
    );
    // No data beside the link: Teem refuses too, and bravais names the folder it looked in.
    std::fs::remove_file(links.join("d.raw")).unwrap();
    let teem = Command::new(unu)
        .args(["minmax"])
        .arg(&link)
        .output()
        .unwrap();
    // (unu reports the trouble on stderr and still exits 0)
    assert!(
        !teem.status.success() || String::from_utf8_lossy(&teem.stderr).contains("couldn't open"),
        "unu read {} without its data",
        link.display()
    );
    let out = Command::new(env!("CARGO_BIN_EXE_bravais"))
        .arg("info")
        .arg(&link)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.lines().count() == 1
            && err.contains(&format!(
                "data file 'd.raw' not found in {}",
                links.display()
            )),
        "{err}"
    );
}

#[test]
fn teem_reads_the_shared_nrrds_like_bravais() {
    let test = "teem_reads_the_shared_nrrds_like_bravais";
    let unu = unu();
    if !available(
        test,
        unu.is_some(),
        "Teem's unu is not installed (apt-get install teem-apps)",
    ) {
        return;
    }
    let Some(dir) = shared_data(test) else {
        return;
    };
    let scratch = tempfile::tempdir().unwrap();
    for f in ["tooth/tooth.nhdr", "headsq/quarter.nhdr"] {
        compare_with_teem(unu.unwrap(), &dir.join(f), scratch.path());
    }
}

fn gz(b: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(b).unwrap();
    e.finish().unwrap()
}

/// `n` pseudo-random 64-bit words from `seed` (non-zero).
fn noise(n: usize, seed: u64) -> Vec<u64> {
    let mut rng = Rng::new(seed);
    (0..n).map(|_| rng.next_u64()).collect()
}

/// Synthetic NRRDs in the forms bravais reads; returns the header paths.
fn synthetic_nrrds(dir: &Path) -> Vec<PathBuf> {
    let w = |name: &str, b: &[u8]| {
        let p = dir.join(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).unwrap();
        }
        std::fs::write(&p, b).unwrap();
        p
    };
    let mut out = Vec::new();

    // Big-endian int16, gzip, attached, rotated space directions and an origin.
    let v: Vec<u8> = noise(7 * 5 * 6, 1)
        .iter()
        .flat_map(|&x| (x as i16).to_be_bytes())
        .collect();
    let mut b = b"NRRD0004\n# synthetic\ntype: short\ndimension: 3\nsizes: 7 5 6\nspace: right-anterior-superior\nspace directions: (0,0.6,0.8) (-3,0,0) (0,0,1.5)\nspace origin: (1.5,-2,7)\nendian: big\nencoding: gzip\ncomment:=kept as key/value\n\n".to_vec();
    b.extend(gz(&v));
    out.push(w("be_gzip_attached.nrrd", &b));

    // float32 LE, LIST of three slice files in a subfolder, spacings.
    let mut h = "NRRD0005\ntype: float\ndimension: 3\nsizes: 4 3 3\nspacings: 0.5 1 2\nendian: little\nencoding: raw\ndata file: LIST\n".to_string();
    for k in 0..3 {
        let s: Vec<u8> = noise(12, 10 + k)
            .iter()
            .flat_map(|&x| ((x >> 40) as f32 / 7.0 - 1e5).to_le_bytes())
            .collect();
        w(&format!("slices/f{k}.raw"), &s);
        h.push_str(&format!("slices/f{k}.raw\n"));
    }
    out.push(w("list.nhdr", h.as_bytes()));

    // int16 LE, `LIST 3`: two files, each a slab of 3 of the 6 slices (Teem splits the
    // slowest axis into equal slabs when subdim is the dimension); and the printf form of the
    // same with three slabs of 2 slices, gzip.
    let v: Vec<u8> = noise(4 * 3 * 6, 30)
        .iter()
        .flat_map(|&x| (x as i16).to_le_bytes())
        .collect();
    let half = v.len() / 2;
    w("slabs/a.raw", &v[..half]);
    w("slabs/b.raw", &v[half..]);
    out.push(w(
        "list3.nhdr",
        b"NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 6\nendian: little\nencoding: raw\ndata file: LIST 3\nslabs/a.raw\nslabs/b.raw\n",
    ));
    let third = v.len() / 3;
    for k in 0..3 {
        w(
            &format!("slabs/t{k}.raw.gz"),
            &gz(&v[k * third..(k + 1) * third]),
        );
    }
    out.push(w(
        "slabs3.nhdr",
        b"NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 6\nendian: little\nencoding: gzip\ndata file: slabs/t%d.raw.gz 0 2 1 3\n",
    ));

    // uint16 BE, printf form counting in steps of 2, each file gzip.
    for k in [0, 2, 4] {
        let s: Vec<u8> = noise(20, 20 + k)
            .iter()
            .flat_map(|&x| (x as u16).to_be_bytes())
            .collect();
        w(&format!("p/s{k:03}.raw.gz"), &gz(&s));
    }
    out.push(w(
        "printf.nhdr",
        b"NRRD0004\ntype: unsigned short\ndimension: 3\nsizes: 5 4 3\nendian: big\nencoding: gzip\ndata file: p/s%03d.raw.gz 0 4 2\n",
    ));

    // int32 LE, raw with a line skip and a byte skip.
    let mut s = b"first line\nsecond line\n12345".to_vec();
    s.extend(noise(60, 3).iter().flat_map(|&x| (x as i32).to_le_bytes()));
    w("skips.raw", &s);
    out.push(w(
        "skips.nhdr",
        b"NRRD0004\ntype: int\ndimension: 3\nsizes: 3 4 5\nendian: little\nencoding: raw\nline skip: 2\nbyte skip: 5\ndata file: skips.raw\n",
    ));

    // signed char, byte skip -1 (the data are the file's last bytes).
    let mut s = b"any preamble".to_vec();
    s.extend(noise(27, 4).iter().map(|&x| x as u8));
    w("tail.raw", &s);
    out.push(w(
        "tail.nhdr",
        b"NRRD0004\ntype: signed char\ndimension: 3\nsizes: 3 3 3\nencoding: raw\nbyte skip: -1\ndata file: tail.raw\n",
    ));

    // double LE, attached, 4D with a first axis of size 1.
    let mut b = b"NRRD0004\ntype: double\ndimension: 4\nsizes: 1 3 4 5\nspace dimension: 3\nspace directions: none (2,0,0) (0,2,0) (0,0,2)\nendian: little\nencoding: raw\n\n".to_vec();
    b.extend(
        noise(60, 5)
            .iter()
            .flat_map(|&x| ((x >> 11) as f64 * 1e-9 - 4e6).to_le_bytes()),
    );
    out.push(w("fourd.nrrd", &b));

    // uint32, ascii.
    let text: Vec<String> = noise(24, 6)
        .iter()
        .map(|&x| (x as u32).to_string())
        .collect();
    let b = format!(
        "NRRD0004\ntype: uint\ndimension: 3\nsizes: 2 3 4\nencoding: ascii\n\n{}\n",
        text.join(" ")
    );
    out.push(w("ascii.nrrd", b.as_bytes()));

    // unsigned char, gzip, detached single file.
    w(
        "u8.raw.gz",
        &gz(&noise(64, 7).iter().map(|&x| x as u8).collect::<Vec<_>>()),
    );
    out.push(w(
        "u8.nhdr",
        b"NRRD0001\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: gz\ndata file: ./u8.raw.gz\n",
    ));
    out
}

#[test]
fn teem_reads_synthetic_nrrds_like_bravais() {
    let test = "teem_reads_synthetic_nrrds_like_bravais";
    let unu = unu();
    if !available(
        test,
        unu.is_some(),
        "Teem's unu is not installed (apt-get install teem-apps)",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    for p in synthetic_nrrds(dir.path()) {
        compare_with_teem(unu.unwrap(), &p, dir.path());
    }
}

// ---------------------------------------------------------------------------------------------
// nibabel

const NIB_SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/nibabel_dump.py");

fn nibabel_available() -> bool {
    Command::new("python3")
        .args(["-c", "import nibabel, numpy"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Dumps every file with nibabel (one Python run) and compares each with bravais.
fn compare_with_nibabel(files: &[PathBuf], scratch: &Path) {
    let mut cmd = Command::new("python3");
    cmd.arg(NIB_SCRIPT).arg("dump");
    let outs: Vec<PathBuf> = (0..files.len())
        .map(|i| scratch.join(format!("nib{i}")))
        .collect();
    for (f, o) in files.iter().zip(&outs) {
        cmd.arg(f).arg(o);
    }
    run(&mut cmd);
    for (f, o) in files.iter().zip(&outs) {
        let name = f.display().to_string();
        let meta: serde_json::Value =
            serde_json::from_slice(&std::fs::read(o.with_extension("json")).unwrap()).unwrap();
        let nums = |k: &str| -> Vec<f64> {
            meta[k]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        };
        let bytes = std::fs::read(o.with_extension("f64")).unwrap();
        let want: Vec<f64> = bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let (raw, vol) = load_both(f);
        let shape: Vec<usize> = nums("shape").iter().map(|&v| v as usize).collect();
        assert_eq!(shape, raw.dims.to_vec(), "{name}: dims");
        // JSON number parsing may be off by one ulp, hence a tolerance; the qform of a NIfTI-1
        // file is computed by nibabel partly in float32, hence a larger one there.
        let tol = if meta["source"] == "qform" && meta["nifti2"] == false {
            1e-6
        } else {
            1e-12
        };
        let within = |a: &[f64], b: &[f64]| {
            a.len() == b.len()
                && a.iter()
                    .zip(b)
                    .all(|(x, y)| (x - y).abs() <= tol * x.abs().max(1.0))
        };
        assert!(
            within(&nums("spacing"), &raw.spacing),
            "{name}: spacing {:?} vs {:?} ({})",
            raw.spacing,
            meta["spacing"],
            meta["source"]
        );
        assert!(
            within(&nums("origin"), &raw.origin),
            "{name}: origin {:?} vs {:?} ({})",
            raw.origin,
            meta["origin"],
            meta["source"]
        );
        let direction: Vec<f64> = meta["direction"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|r| r.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()))
            .collect();
        assert!(
            within(&direction, raw.direction.as_flattened()),
            "{name}: direction {:?} vs {:?} ({})",
            raw.direction,
            meta["direction"],
            meta["source"]
        );
        let ours = samples(&raw.samples);
        assert_eq!(ours.len(), want.len(), "{name}: sample count");
        let worst = ours
            .iter()
            .zip(&want)
            .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
            .fold(0.0f64, f64::max);
        assert!(
            worst <= 1e-12,
            "{name}: samples differ from nibabel by up to {worst:e} (relative)"
        );
        // Scaled samples become f64; unscaled ones keep the stored type.
        let scaled = meta["slope"].as_f64() != Some(1.0) || meta["inter"].as_f64() != Some(0.0);
        let want_type = if scaled {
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
                ("i", 4) => VoxelType::I32,
                ("f", 4) => VoxelType::F32,
                _ => VoxelType::F64,
            }
        };
        assert_eq!(
            raw.samples.voxel_type(),
            want_type,
            "{name}: voxel type ({})",
            meta["dtype"]
        );
        assert_eq!(vol.voxel_type(), want_type, "{name}: volume voxel type");
        let (lo, hi) = vol.data_range();
        assert!(
            (lo - meta["min"].as_f64().unwrap()).abs() <= 1e-9 * lo.abs().max(1.0)
                && (hi - meta["max"].as_f64().unwrap()).abs() <= 1e-9 * hi.abs().max(1.0),
            "{name}: range {lo}..{hi}, nibabel {}..{}",
            meta["min"],
            meta["max"]
        );
        for (i, (&v, &b)) in vol.values().iter().zip(&want).enumerate() {
            assert!(
                (v as f64 - b).abs() <= 1e-6 * b.abs().max(1.0),
                "{name}: normalised sample {i}: {v} vs {b}"
            );
        }
    }
}

/// The folder of nibabel's bundled test files, or `None` (skipped, see [`available`]) without
/// nibabel.
fn nibabel_data(test: &str) -> Option<PathBuf> {
    if !available(
        test,
        nibabel_available(),
        "python3 with nibabel and numpy is not available (pip install nibabel numpy)",
    ) {
        return None;
    }
    let dir = run(Command::new("python3").arg(NIB_SCRIPT).arg("datadir"));
    Some(PathBuf::from(String::from_utf8(dir).unwrap().trim()))
}

/// nibabel's own 4D example files: every frame bravais reads (`ReadOptions::frame`) equals
/// nibabel's `get_fdata()[..., k]`, a frame past the end is a clear error, and `info` and
/// `render` say how many frames there are.
#[test]
fn nibabel_bundled_4d_files_read_frame_by_frame() {
    let Some(dir) = nibabel_data("nibabel_bundled_4d_files_read_frame_by_frame") else {
        return;
    };
    let scratch = tempfile::tempdir().unwrap();
    let names = [
        "functional.nii",
        "example4d.nii.gz",
        "example_nifti2.nii.gz",
    ];
    let mut cmd = Command::new("python3");
    cmd.arg(NIB_SCRIPT).arg("dump");
    for (i, n) in names.iter().enumerate() {
        cmd.arg(dir.join(n))
            .arg(scratch.path().join(format!("f{i}")));
    }
    run(&mut cmd);
    for (i, n) in names.iter().enumerate() {
        let path = dir.join(n);
        let out = scratch.path().join(format!("f{i}"));
        let meta: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.with_extension("json")).unwrap()).unwrap();
        let shape: Vec<usize> = meta["shape"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        assert_eq!(shape.len(), 4, "{n}: nibabel shape {shape:?}");
        let want: Vec<f64> = std::fs::read(out.with_extension("f64"))
            .unwrap()
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        let per = shape[0] * shape[1] * shape[2];
        let frames = shape[3];
        for k in [0, 1, frames - 1] {
            let opts = ReadOptions {
                frame: Some(k),
                ..ReadOptions::default()
            };
            let raw = load_raw(&path, &opts).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(raw.dims.to_vec(), shape[..3].to_vec(), "{n}: dims");
            assert_eq!((raw.frames.count, raw.frames.index), (frames, k), "{n}");
            let ours = samples(&raw.samples);
            let block = &want[k * per..(k + 1) * per];
            let worst = ours
                .iter()
                .zip(block)
                .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
                .fold(0.0f64, f64::max);
            assert!(worst <= 1e-12, "{n} frame {k}: off by {worst:e}");
        }
        let past = ReadOptions {
            frame: Some(frames),
            ..ReadOptions::default()
        };
        let m = load_raw(&path, &past).unwrap_err().to_string();
        assert!(
            m.contains(&format!("has {frames} time point(s)")) && m.contains("--frame"),
            "{m}"
        );
    }
    let path = dir.join("example4d.nii.gz");
    let info = Command::new(env!("CARGO_BIN_EXE_bravais"))
        .arg("info")
        .arg(&path)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(
        text.contains("time points 2 (0 to 1; this is time point 0"),
        "{text}"
    );
    let png = scratch.path().join("f1.png");
    let r = Command::new(env!("CARGO_BIN_EXE_bravais"))
        .args(["render", "--size", "32x32", "--frame", "1", "-o"])
        .arg(&png)
        .arg(&path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    // The frame asked for is not noted; without --frame, the note says which renders.
    assert!(!err.contains("holds"), "{err}");
    let r = Command::new(env!("CARGO_BIN_EXE_bravais"))
        .args(["render", "--size", "32x32", "-o"])
        .arg(&png)
        .arg(&path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("holds 2 time points (0 to 1); rendering time point 0"),
        "{err}"
    );
    let r = Command::new(env!("CARGO_BIN_EXE_bravais"))
        .args(["render", "--size", "32x32", "--frame", "2", "-o"])
        .arg(scratch.path().join("f2.png"))
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("no time point 2") && err.lines().count() == 1,
        "{err}"
    );
}

/// nibabel's resampled MRI (NaN outside the field of view, as resampling tools write): it opens
/// without options, its NaN are no data (counted once on stderr, out of the value range, which
/// equals numpy's `nanmin`/`nanmax`), and `--non-finite error` still refuses it.
#[test]
fn nibabel_bundled_nan_file_opens_as_no_data() {
    let Some(dir) = nibabel_data("nibabel_bundled_nan_file_opens_as_no_data") else {
        return;
    };
    let path = dir.join("resampled_anat_moved.nii");
    let py = run(Command::new("python3").arg("-c").arg(format!(
        "import nibabel, numpy; a = nibabel.load({:?}).get_fdata(); print(int(numpy.isnan(a).sum()), a.size, numpy.nanmin(a), numpy.nanmax(a))",
        path.display().to_string()
    )));
    let py = String::from_utf8(py).unwrap();
    let w: Vec<&str> = py.split_whitespace().collect();
    let (nan, size): (usize, usize) = (w[0].parse().unwrap(), w[1].parse().unwrap());
    let (lo, hi): (f64, f64) = (w[2].parse().unwrap(), w[3].parse().unwrap());
    assert!(nan > 0, "{py}");
    let info = Command::new(env!("CARGO_BIN_EXE_bravais"))
        .args(["info", "--json"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        info.status.success(),
        "{}",
        String::from_utf8_lossy(&info.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.abs().max(1.0);
    assert!(
        close(j["min"].as_f64().unwrap(), lo) && close(j["max"].as_f64().unwrap(), hi),
        "{j} vs nibabel {lo}..{hi}"
    );
    assert_eq!(j["no_data"].as_u64(), Some(nan as u64), "{j}");
    let scratch = tempfile::tempdir().unwrap();
    for mode in ["dvr", "mip", "iso"] {
        let png = scratch.path().join(format!("{mode}.png"));
        let r = Command::new(env!("CARGO_BIN_EXE_bravais"))
            .args(["render", "--size", "32x32", "--mode", mode, "-o"])
            .arg(&png)
            .arg(&path)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(r.status.success() && png.is_file(), "{mode}: {err}");
        let note = format!("{nan} of {size} samples are NaN or infinite");
        assert_eq!(err.matches(&note).count(), 1, "{mode}: {err}");
    }
    let r = Command::new(env!("CARGO_BIN_EXE_bravais"))
        .args(["info", "--non-finite", "error"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("non-finite"));
}

#[test]
fn nibabel_reads_the_shared_niftis_like_bravais() {
    let test = "nibabel_reads_the_shared_niftis_like_bravais";
    if !available(
        test,
        nibabel_available(),
        "python3 with nibabel and numpy is not available (pip install nibabel numpy)",
    ) {
        return;
    }
    let Some(dir) = shared_data(test) else {
        return;
    };
    let files: Vec<PathBuf> = [
        "mri_t1/T1.nii.gz",
        "avg152t1/avg152T1_RL_nifti.nii.gz",
        "engine/engine.nii.gz",
    ]
    .iter()
    .map(|f| dir.join(f))
    .collect();
    let scratch = tempfile::tempdir().unwrap();
    compare_with_nibabel(&files, scratch.path());
}

#[test]
fn nibabel_written_niftis_read_like_nibabel() {
    let test = "nibabel_written_niftis_read_like_nibabel";
    if !available(
        test,
        nibabel_available(),
        "python3 with nibabel and numpy is not available (pip install nibabel numpy)",
    ) {
        return;
    }
    let scratch = tempfile::tempdir().unwrap();
    let made = scratch.path().join("made");
    std::fs::create_dir(&made).unwrap();
    let listing = run(Command::new("python3")
        .arg(NIB_SCRIPT)
        .arg("make")
        .arg(&made));
    let files: Vec<PathBuf> = String::from_utf8(listing)
        .unwrap()
        .lines()
        .map(PathBuf::from)
        .collect();
    assert!(files.len() >= 25, "the script made {files:?}");
    for kind in [".nii", ".nii.gz", ".hdr", ".img", ".hdr.gz", ".img.gz"] {
        assert!(
            files.iter().any(|f| f.to_string_lossy().ends_with(kind)),
            "no {kind} among {files:?}"
        );
    }
    compare_with_nibabel(&files, scratch.path());
}
