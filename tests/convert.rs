//! `bravais convert` end to end: CC ↔ BCC/FCC round trips on Marschner–Lobb, a real CT on BCC
//! rendered like its CC original, the written BCC/FCC NRRD read by Teem, oriented volumes, and
//! what convert refuses.

use std::path::{Path, PathBuf};
use std::process::Command;

use bravais::lattice::Lattice;
use bravais::volume::io::write::{WriteOptions, write_nrrd};
use bravais::volume::io::{RawVolume, ReadOptions, load_raw};
use bravais::volume::synth::{self, Signal};
use bravais::volume::{Layout, RawSamples};

mod common;
use common::run::{bravais, json, ok, parse_json, refused, s, stdout};
use common::{available, shared_data};

/// Marschner–Lobb on CC over [−1, 1]³ with about `n` samples, written as a float NRRD.
fn ml_cc(dir: &Path, n: usize) -> (PathBuf, RawVolume) {
    let v = synth::sample_cube(Signal::ML, Lattice::Cc, n, Layout::Separate).unwrap();
    let raw = RawVolume::cc(
        v.dims(),
        v.spacing(),
        v.origin(),
        RawSamples::F32(v.values()),
    );
    let p = dir.join("ml.nrrd");
    write_nrrd(&p, &raw, &WriteOptions::default()).unwrap();
    (p, raw)
}

fn rmse(a: &RawSamples, b: &RawSamples) -> f64 {
    assert_eq!(a.len(), b.len());
    let se: f64 = (0..a.len()).map(|i| (a.get(i) - b.get(i)).powi(2)).sum();
    (se / a.len() as f64).sqrt()
}

#[test]
fn marschner_lobb_survives_cc_to_bcc_to_cc_at_the_equal_quality_count() {
    let d = tempfile::tempdir().unwrap();
    let (src, orig) = ml_cc(d.path(), 64 * 64 * 64);
    let bcc = d.path().join("ml-bcc.nrrd");
    let back = d.path().join("ml-back.nrrd");
    let n = orig.samples.len();
    // CC -> BCC at the default count (1/sqrt 2), with the round-trip report.
    let r = json(&bravais(&[
        "convert",
        s(&src),
        s(&bcc),
        "--lattice",
        "bcc",
        "--report",
        "--json",
    ]));
    let rep = &r["report"];
    assert_eq!(rep["to_lattice"], "bcc");
    let to = rep["to_samples"].as_u64().unwrap() as f64;
    assert!(
        (to / n as f64 - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.02,
        "{to} of {n}"
    );
    let reported = rep["round_trip"]["rmse"].as_f64().unwrap();
    // The BCC file reads back as BCC and says so.
    let info = json(&bravais(&["info", s(&bcc), "--json"]));
    assert_eq!(info["lattice"], "bcc");
    assert_eq!(info["cosets"], 2);
    // Marschner–Lobb has values in [0, 1]; at 64³ the signal (f_M = 6) is near what the
    // lattice holds, so the error is visible but bounded. The round trip reconstructs the BCC
    // volume with the DC-spline (order 2). Measured (this revision): 0.0229.
    assert!(reported < 0.03, "round-trip RMSE {reported}");
    // BCC -> CC at the original count: a CC grid over the BCC volume's box, as close to the
    // exact signal as the original samples were, within the round trip's loss.
    ok(&bravais(&[
        "convert",
        s(&bcc),
        s(&back),
        "--lattice",
        "cc",
        "--samples",
        &n.to_string(),
    ]));
    let b = load_raw(&back, &ReadOptions::default()).unwrap();
    let rel = (b.samples.len() as f64 - n as f64).abs() / n as f64;
    assert!(rel < 0.05, "{} samples back, {n} asked", b.samples.len());
    let e_back = rmse_to_ml(&b);
    // Measured (this revision): 0.0220.
    assert!(e_back < 0.03, "CC→BCC→CC file RMSE {e_back}");
}

/// RMSE of a volume's samples against Marschner–Lobb at their positions.
fn rmse_to_ml(v: &RawVolume) -> f64 {
    let per = v.dims.iter().product::<usize>();
    let mut se = 0.0;
    for s in 0..v.samples.len() {
        let (c, r) = match v.layout {
            Layout::Separate => (s / per, s % per),
            Layout::Interleaved => (s % v.lattice.cosets(), s / v.lattice.cosets()),
        };
        let ijk = [
            r % v.dims[0],
            (r / v.dims[0]) % v.dims[1],
            r / (v.dims[0] * v.dims[1]),
        ];
        let o = v.lattice.offsets()[c];
        let p: [f64; 3] =
            std::array::from_fn(|a| v.origin[a] + v.spacing[a] * (ijk[a] as f64 + o[a] as f64));
        se += (v.samples.get(s) - Signal::ML.value(p)).powi(2);
    }
    (se / v.samples.len() as f64).sqrt()
}

#[test]
fn fcc_and_interleaved_bcc_round_trip_too() {
    let d = tempfile::tempdir().unwrap();
    let (src, orig) = ml_cc(d.path(), 40 * 40 * 40);
    assert!(rmse_to_ml(&orig) < 1e-6);
    let n = orig.samples.len().to_string();
    for (lattice, layout) in [
        ("fcc", "interleaved"),
        ("fcc", "separate"),
        ("bcc", "interleaved"),
    ] {
        let mid = d.path().join(format!("ml-{lattice}-{layout}.nhdr"));
        let back = d.path().join(format!("ml-{lattice}-{layout}-back.nrrd"));
        ok(&bravais(&[
            "convert",
            s(&src),
            s(&mid),
            "--lattice",
            lattice,
            "--layout",
            layout,
            "--gzip",
        ]));
        let m = load_raw(&mid, &ReadOptions::default()).unwrap();
        assert_eq!(m.lattice.name(), lattice);
        assert_eq!(m.layout.name(), layout);
        ok(&bravais(&[
            "convert",
            s(&mid),
            s(&back),
            "--lattice",
            "cc",
            "--samples",
            &n,
        ]));
        let b = load_raw(&back, &ReadOptions::default()).unwrap();
        let e_mid = rmse_to_ml(&m);
        let e = rmse_to_ml(&b);
        // Measured (this revision): 0.031 / 0.050 (FCC), 0.030 / 0.049 (BCC).
        assert!(
            e_mid < 0.04 && e < 0.065,
            "{lattice} {layout}: RMSE {e_mid}, {e}"
        );
    }
}

#[test]
fn a_ct_on_bcc_renders_like_the_ct_on_cc() {
    let Some(data) = shared_data("a_ct_on_bcc_renders_like_the_ct_on_cc") else {
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let tooth = data.join("tooth/tooth.nhdr");
    let bcc = d.path().join("tooth-bcc.nrrd");
    let out = ok(&bravais(&[
        "convert",
        s(&tooth),
        s(&bcc),
        "--lattice",
        "bcc",
        "--report",
    ]));
    assert!(out.contains("round trip cc -> bcc -> cc"), "{out}");
    let render = |vol: &Path, png: &Path| {
        ok(&bravais(&[
            "render",
            "--volume",
            s(vol),
            "--mode",
            "iso",
            "--iso",
            "0.4",
            "--size",
            "256x256",
            "-o",
            s(png),
        ]));
    };
    let a = d.path().join("cc.png");
    let b = d.path().join("bcc.png");
    render(&tooth, &a);
    render(&bcc, &b);
    let c = bravais(&["compare", s(&a), s(&b), "--json", "--max-abs", "255"]);
    let r = parse_json(&stdout(&c));
    let psnr = r["psnr_db"].as_f64().unwrap();
    // Measured (this revision): 27.8 dB.
    assert!(psnr > 25.0, "PSNR {psnr}");
}

/// The `unu` binary, if installed under either name.
fn unu() -> Option<&'static str> {
    ["unu", "teem-unu"].into_iter().find(|b| {
        Command::new(b)
            .arg("about")
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

#[test]
fn teem_reads_bravais_bcc_and_fcc_files() {
    let unu = unu();
    if !available(
        "teem_reads_bravais_bcc_and_fcc_files",
        unu.is_some(),
        "Teem's unu is not installed (apt-get install teem-apps)",
    ) {
        return;
    }
    let unu = unu.unwrap();
    let d = tempfile::tempdir().unwrap();
    let (src, _) = ml_cc(d.path(), 20 * 20 * 20);
    for (lattice, layout, gz) in [
        ("bcc", "separate", false),
        ("fcc", "interleaved", true),
        ("cc", "separate", true),
    ] {
        let ours = d.path().join(format!("{lattice}.nrrd"));
        let mut args = vec![
            "convert",
            s(&src),
            s(&ours),
            "--lattice",
            lattice,
            "--layout",
            layout,
        ];
        if gz {
            args.push("--gzip");
        }
        ok(&bravais(&args));
        // unu re-saves it (keeping key/value pairs); bravais reads Teem's file as the same volume.
        let teem = d.path().join(format!("{lattice}-teem.nrrd"));
        let o = Command::new(unu)
            .args([
                "save",
                "-f",
                "nrrd",
                "-e",
                "raw",
                "-en",
                "big",
                "-i",
                s(&ours),
                "-o",
                s(&teem),
            ])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "unu save: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let a = load_raw(&ours, &ReadOptions::default()).unwrap();
        let b = load_raw(&teem, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((a.lattice, a.layout, a.dims), (b.lattice, b.layout, b.dims));
        assert_eq!(a.spacing, b.spacing);
        assert_eq!(a.origin, b.origin);
        assert_eq!(rmse(&a.samples, &b.samples), 0.0, "{lattice}");
        // unu's view of the array: 3 or 4 axes, the coset axis where the layout puts it.
        let o = Command::new(unu).args(["head", s(&ours)]).output().unwrap();
        let head = String::from_utf8_lossy(&o.stdout);
        let n = Lattice::ALL
            .iter()
            .find(|l| l.name() == lattice)
            .unwrap()
            .cosets();
        let sizes = head.lines().find(|l| l.starts_with("sizes:")).unwrap();
        let sizes: Vec<usize> = sizes[6..]
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        match (n, layout) {
            (1, _) => assert_eq!(sizes.len(), 3),
            (_, "separate") => assert_eq!(sizes[3], n),
            _ => assert_eq!(sizes[0], n),
        }
    }
}

#[test]
fn oriented_volumes_keep_their_frame_through_convert() {
    let d = tempfile::tempdir().unwrap();
    let (s60, c60) = 60f64.to_radians().sin_cos();
    let v = RawVolume {
        direction: [[c60, s60, 0.0], [-s60, c60, 0.0], [0.0, 0.0, 1.0]],
        ..RawVolume::cc(
            [8, 9, 10],
            [0.5, 0.5, 0.5],
            [1.0, 2.0, 3.0],
            RawSamples::U8((0..720).map(|i| (i % 251) as u8).collect()),
        )
    };
    let p = d.path().join("rot.nrrd");
    write_nrrd(&p, &v, &WriteOptions::default()).unwrap();
    let info = json(&bravais(&["info", s(&p), "--json"]));
    let axes = info["axes"].as_array().unwrap();
    assert!((axes[0][1].as_f64().unwrap() - s60).abs() < 1e-12, "{info}");
    let out = d.path().join("rot-fcc.nrrd");
    ok(&bravais(&["convert", s(&p), s(&out), "--lattice", "fcc"]));
    let f = load_raw(&out, &ReadOptions::default()).unwrap();
    for a in 0..3 {
        for k in 0..3 {
            assert!((f.direction[a][k] - v.direction[a][k]).abs() < 1e-12);
        }
    }
    assert_eq!(f.samples.voxel_type(), bravais::volume::VoxelType::U8);
}

#[test]
fn convert_refuses_what_it_cannot_do_before_writing() {
    let d = tempfile::tempdir().unwrap();
    let (src, _) = ml_cc(d.path(), 1000);
    for (args, needle) in [
        (vec!["out.png"], "name the output .nrrd"),
        (
            vec!["out.nrrd", "--lattice", "hcp"],
            "invalid value 'hcp' for '--lattice",
        ),
        (
            vec!["out.nrrd", "--lattice", "bcc", "--filter", "box-spline"],
            "box-spline",
        ),
        (vec!["out.nrrd", "--samples", "0"], "at least 1"),
        (vec!["out.nrrd", "--ratio=-1"], "positive"),
        (vec!["out.nrrd", "--prefilter", "sinc"], "prefilter"),
        (vec!["out.nrrd", "--output-type", "u3"], "voxel type"),
    ] {
        let out = d.path().join(args[0]);
        let mut full = vec!["convert", s(&src), s(&out)];
        full.extend(&args[1..]);
        let err = refused(&bravais(&full), &format!("{args:?}"));
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} left {}", out.display());
    }
    let leftovers: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "{leftovers:?}");
}

/// `convert --prefilter SPLINE` writes the spline's coefficients: the file renders like the
/// samples rendered with that spline (which solve for the same coefficients on load), names
/// its spline in `info`, and refuses every filter but its own.
#[test]
fn coefficient_files_render_like_their_samples_and_only_with_their_spline() {
    let d = tempfile::tempdir().unwrap();
    let (src, _) = ml_cc(d.path(), 4000);
    for (lattice, spline, other) in [
        ("cc", "tricubic-bspline", "tricubic"),
        ("cc", "triquadratic-bspline", "trilinear"),
        ("bcc", "quintic-box-spline", "dc-spline"),
        ("fcc", "six-direction-box-spline", "dc-spline"),
    ] {
        let samples = d.path().join(format!("{spline}-samples.nrrd"));
        let coeffs = d.path().join(format!("{spline}-coefficients.nrrd"));
        let grid = ["--lattice", lattice, "--ratio", "1"];
        let mut args = vec!["convert", s(&src), s(&samples), "--output-type", "f32"];
        args.extend(grid);
        ok(&bravais(&args));
        let mut args = vec![
            "convert",
            s(&src),
            s(&coeffs),
            "--prefilter",
            spline,
            "--json",
        ];
        args.extend(grid);
        let rep = json(&bravais(&args));
        assert_eq!(rep["report"]["coefficients"], spline, "{rep}");
        assert_eq!(rep["report"]["voxel_type"], "f32", "{rep}");
        let info = json(&bravais(&["info", s(&coeffs), "--json"]));
        assert_eq!(info["coefficients_of"], spline, "{info}");
        assert_eq!(info["coefficients"].as_array().unwrap().len(), 0, "{info}");
        // The coefficients are not the samples (else the test could not fail) ...
        let a = load_raw(&samples, &ReadOptions::default()).unwrap();
        let b = load_raw(&coeffs, &ReadOptions::default()).unwrap();
        assert!(rmse(&a.samples, &b.samples) > 1e-3, "{spline}");
        let range = b.coefficients.as_ref().unwrap().sample_range;
        let (lo, hi) = (0..a.samples.len()).fold((f64::MAX, f64::MIN), |(lo, hi), i| {
            (lo.min(a.samples.get(i)), hi.max(a.samples.get(i)))
        });
        assert!(
            (range.0 - lo).abs() < 1e-6 && (range.1 - hi).abs() < 1e-6,
            "{range:?}"
        );
        // ... yet render the same surface, without a solve.
        let render = |vol: &Path, filter: Option<&str>, png: &Path| {
            let mut args = vec![
                "render",
                "--volume",
                s(vol),
                "--mode",
                "iso",
                "--iso",
                "0.5",
                "--size",
                "48x48",
                "-o",
                s(png),
                "--json",
            ];
            if let Some(f) = filter {
                args.extend(["--filter", f]);
            }
            json(&bravais(&args))
        };
        let (pa, pb) = (d.path().join("a.png"), d.path().join("b.png"));
        let ja = render(&samples, Some(spline), &pa);
        let jb = render(&coeffs, None, &pb);
        assert_eq!(jb["filter"], spline, "{jb}");
        let runs = |j: &serde_json::Value| j["effects"].to_string().contains("prefilter");
        assert!(runs(&ja) && !runs(&jb), "{ja}\n{jb}");
        ok(&bravais(&["compare", s(&pa), s(&pb), "--max-abs", "2"]));
        // Any other filter, or gradients precomputed from coefficients, is refused.
        let bad = d.path().join("bad.png");
        for (extra, needle) in [
            (vec!["--filter", other], "only filter"),
            (vec!["--gradient", "precomputed"], "precomputed"),
        ] {
            let mut args = vec!["render", "--volume", s(&coeffs), "-o", s(&bad)];
            args.extend(&extra);
            let err = refused(&bravais(&args), spline);
            assert!(err.contains(needle) && err.contains(spline), "{err}");
            assert!(!bad.exists());
        }
        let out = d.path().join("again.nrrd");
        let err = refused(
            &bravais(&["convert", s(&coeffs), s(&out), "--report"]),
            "report",
        );
        assert!(err.contains("not samples"), "{err}");
        assert!(!out.exists());
    }
    let out = d.path().join("out.nrrd");
    for (args, needle) in [
        (
            vec!["--prefilter", "tricubic-bspline", "--output-type", "u8"],
            "f32 or f64",
        ),
        (
            vec!["--lattice", "bcc", "--prefilter", "tricubic-bspline"],
            "not a prefiltered spline of the bcc lattice",
        ),
        (
            vec!["--prefilter", "gauss", "--prefilter", "none"],
            "at most one",
        ),
    ] {
        let mut full = vec!["convert", s(&src), s(&out)];
        full.extend(&args);
        let err = refused(&bravais(&full), &format!("{args:?}"));
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists());
    }
}
