//! One patient frame for every format (README "Patient orientation"): the same physical volume,
//! written by nibabel (NIfTI with a permuting, flipping sform), pydicom (an axial series and an
//! oblique one), pynrrd (NRRD in `left-posterior-superior`, z flipped) and SimpleITK (MetaImage),
//! renders to the same image in 3D and in each anatomical slice, and each slice equals what the
//! peer's own array and affine show in the radiological convention (tests/peers/orientation.py
//! computes that orientation itself; it takes only the image's centre and scale from bravais).

use std::path::{Path, PathBuf};

mod common;
use common::run::{bravais, json, ok, s};

const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/peers/orientation.py");
const SIZE: u32 = 96;

fn peers(test: &str) -> bool {
    common::python_has(
        test,
        "nibabel, pydicom, nrrd, SimpleITK, scipy, numpy",
        "pip install nibabel pydicom pynrrd SimpleITK scipy",
    )
}

fn python(args: &[&str]) -> Vec<u8> {
    common::peer_script(SCRIPT, args)
}

/// The five files of one physical volume: (peer format, path).
fn cases(dir: &Path) -> Vec<(String, PathBuf)> {
    let list: serde_json::Value =
        serde_json::from_slice(&python(&["make", s(dir)])).expect("case list");
    list.as_array()
        .expect("a list")
        .iter()
        .map(|c| {
            (
                c["name"].as_str().unwrap().to_string(),
                PathBuf::from(c["path"].as_str().unwrap()),
            )
        })
        .collect()
}

/// A scene of raw values 0..1000 on a grey ramp (slices), or a DVR of the blobs (3D); the
/// camera's field of view is fixed, so every format's box (the oblique one turned about the same
/// centre, with the same diagonal) is drawn at the same scale.
fn scene(dir: &Path) -> PathBuf {
    let p = dir.join("scene.toml");
    std::fs::write(
        &p,
        "[render]\nvalues = \"raw\"\nfilter = \"trilinear\"\nstep = 0.25\n\
         [camera]\nfov = 30\nprojection = \"orthographic\"\n\
         [transfer]\npoints = [[0, 0, 0, 0, 1], [1000, 1, 1, 1, 1]]\n",
    )
    .unwrap();
    p
}

fn dvr_scene(dir: &Path) -> PathBuf {
    let p = dir.join("dvr.toml");
    std::fs::write(
        &p,
        "[render]\nvalues = \"raw\"\nmode = \"dvr\"\nfilter = \"trilinear\"\nstep = 0.25\n\
         [camera]\nfov = 30\n\
         [transfer]\npoints = [[0, 0, 0, 0, 0], [100, 0, 0, 0, 0], [400, 1, 0.5, 0.2, 0.05], [1000, 1, 1, 0.8, 0.3]]\n",
    )
    .unwrap();
    p
}

/// The PNG's channels in linear light (sRGB decoded), one value per pixel (red).
fn linear_red(path: &Path) -> Vec<f64> {
    let img = image::open(path).expect("png").to_rgb8();
    img.pixels()
        .map(|p| {
            let c = p[0] as f64 / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        })
        .collect()
}

fn rgb(path: &Path) -> Vec<u8> {
    image::open(path).expect("png").to_rgb8().into_raw()
}

fn psnr(a: &[u8], b: &[u8]) -> f64 {
    let mse = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| (x as f64 - y as f64).powi(2))
        .sum::<f64>()
        / a.len() as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    }
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

fn render(scene: &Path, file: &Path, extra: &[&str], out: &Path) -> serde_json::Value {
    let size = format!("{SIZE}x{SIZE}");
    let mut args = vec![
        "render",
        s(scene),
        "--volume",
        s(file),
        "--size",
        &size,
        "-o",
        s(out),
        "--json",
    ];
    args.extend_from_slice(extra);
    let o = bravais(&args);
    ok(&o);
    json(&o)
}

#[test]
fn every_format_shows_the_same_patient_the_radiological_way() {
    let test = "every_format_shows_the_same_patient_the_radiological_way";
    if !peers(test) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let files = cases(d.path());
    let slices = scene(d.path());
    let dvr = dvr_scene(d.path());
    let mut first: Vec<(String, Vec<u8>)> = Vec::new();
    let mut report = Vec::new();
    let views: Vec<(String, Vec<&str>)> = ["axial", "coronal", "sagittal"]
        .iter()
        .map(|p| (p.to_string(), vec!["--slice", *p]))
        .chain(
            ["anterior", "left", "superior"]
                .iter()
                .map(|v| (format!("3d-{v}"), vec!["--view", *v])),
        )
        .collect();
    for (k, (name, extra)) in views.iter().enumerate() {
        for (fmt, file) in &files {
            let png = d.path().join(format!("{fmt}-{name}.png"));
            let three_d = name.starts_with("3d");
            let v = render(if three_d { &dvr } else { &slices }, file, extra, &png);
            assert_eq!(v["space"], "patient-ras", "{fmt}: {v}");
            let img = rgb(&png);
            // the same image from every format
            if first.len() <= k {
                first.push((fmt.clone(), img.clone()));
            } else {
                let p = psnr(&first[k].1, &img);
                report.push(format!("{name} {fmt} vs {}: {p:.1} dB", first[k].0));
                assert!(
                    p >= 40.0,
                    "{name}: {fmt} differs from {} by PSNR {p:.1} dB (< 40)",
                    first[k].0
                );
            }
            if three_d {
                continue;
            }
            // the peer's array, displayed radiologically through the peer's affine
            let view = d.path().join(format!("{fmt}-{name}.json"));
            std::fs::write(&view, v["view"].to_string()).unwrap();
            let want = d.path().join(format!("{fmt}-{name}.f64"));
            let size = SIZE.to_string();
            python(&[
                "expect",
                fmt,
                s(file),
                name,
                s(&view),
                &size,
                &size,
                s(&want),
            ]);
            let want: Vec<f64> = std::fs::read(&want)
                .unwrap()
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect();
            let got = linear_red(&png);
            let (a, b): (Vec<f64>, Vec<f64>) = want
                .iter()
                .zip(&got)
                .filter(|(w, _)| w.is_finite())
                .map(|(w, g)| (w / 1000.0, *g))
                .unzip();
            assert!(a.len() > 1000, "{fmt} {name}: the slice covers the image");
            let r = correlation(&a, &b);
            report.push(format!("{name} {fmt} vs its peer: r = {r:.4}"));
            if fmt == "nifti" && name != "sagittal" {
                // the control: mirrored (neurological), the same slice no longer matches
                let mirrored = d.path().join(format!("{fmt}-{name}-neuro.png"));
                let mut more = extra.clone();
                more.push("--neurological");
                render(&slices, file, &more, &mirrored);
                let m = linear_red(&mirrored);
                let (a, b): (Vec<f64>, Vec<f64>) = want
                    .iter()
                    .zip(&m)
                    .filter(|(w, _)| w.is_finite())
                    .map(|(w, g)| (w / 1000.0, *g))
                    .unzip();
                let r = correlation(&a, &b);
                report.push(format!(
                    "{name} {fmt} neurological vs radiological: r = {r:.4}"
                ));
                assert!(
                    r < 0.9,
                    "{name}: the mirrored slice still matches (r = {r:.4})"
                );
            }
            assert!(
                r >= 0.99,
                "{fmt} {name}: correlation {r:.4} with the peer's radiological display (< 0.99)"
            );
        }
    }
    println!("{}", report.join("\n"));
}

#[test]
fn info_names_the_frame_and_the_axis_codes_as_nibabel_does() {
    let test = "info_names_the_frame_and_the_axis_codes_as_nibabel_does";
    if !peers(test) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    for (fmt, file) in cases(d.path()) {
        let o = bravais(&["info", s(&file), "--json"]);
        let v = json(&o);
        let want = String::from_utf8(python(&["codes", &fmt, s(&file)])).unwrap();
        let want = want.trim();
        assert_eq!(v["axis_codes"], want, "{fmt}: {v}");
        assert_eq!(v["space"], "patient-ras", "{fmt}");
        let text = ok(&bravais(&["info", s(&file)]));
        assert!(text.contains("patient RAS+"), "{fmt}: {text}");
        assert!(text.contains(want), "{fmt}: {text}");
        if fmt == "dicom" {
            assert_eq!(want, "LPS", "an axial series' rows run to the left");
        }
    }
}

/// The f64 image `expect` wrote.
fn read_f64(path: &Path) -> Vec<f64> {
    std::fs::read(path)
        .unwrap()
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// A DICOM series' own display windows (WindowCenter/WindowWidth with their explanations):
/// `info` lists them as pydicom reads them, a slice's first look is drawn in the first, and
/// the printed first-look scene (raw values) reproduces it; each drawn slice equals pydicom's
/// `apply_voi_lut` of the peer's array in that window (grey as a fraction of white, sRGB
/// decoded), and a scene on the second window's black and white points equals window 2.
#[test]
fn a_dicom_series_opens_in_its_own_window_as_pydicom_draws_it() {
    let test = "a_dicom_series_opens_in_its_own_window_as_pydicom_draws_it";
    if !peers(test) {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let made: serde_json::Value =
        serde_json::from_slice(&python(&["windowed", s(d.path())])).expect("json");
    let series = PathBuf::from(made["path"].as_str().unwrap());
    let info = json(&bravais(&["info", s(&series), "--json"]));
    let windows = info["windows"].as_array().expect("windows listed");
    let want = made["windows"].as_array().unwrap();
    assert_eq!(windows.len(), want.len(), "{info}");
    for (got, want) in windows.iter().zip(want) {
        for key in ["center", "width", "explanation"] {
            assert_eq!(got[key], want[key], "{key}: {got} against pydicom's {want}");
        }
    }
    let text = ok(&bravais(&["info", s(&series)]));
    assert!(
        text.contains("BLOBS: centre 300 width 600") && text.contains("SOFT TISSUE"),
        "{text}"
    );
    // The first look of a slice, and a scene on window 2's black and white points.
    let size = format!("{SIZE}x{SIZE}");
    let first = d.path().join("first.png");
    let o = bravais(&[
        "render",
        s(&series),
        "--slice",
        "axial",
        "--filter",
        "trilinear",
        "--size",
        &size,
        "-o",
        s(&first),
        "--json",
    ]);
    ok(&o);
    let printed = String::from_utf8_lossy(&o.stderr).to_string();
    let v = json(&o);
    let second = d.path().join("second.png");
    let scene = d.path().join("window2.toml");
    let (black, white) = (
        windows[1]["black"].as_f64().unwrap(),
        windows[1]["white"].as_f64().unwrap(),
    );
    std::fs::write(
        &scene,
        format!(
            "[render]\nvalues = \"raw\"\nmode = \"slice\"\nfilter = \"trilinear\"\n\
             [transfer]\npoints = [[{black}, 0, 0, 0, 1], [{white}, 1, 1, 1, 1]]\n"
        ),
    )
    .unwrap();
    let v2 = render(&scene, &series, &["--slice", "axial"], &second);
    // the scene the first look printed, pasted, draws the same image
    let pasted = d.path().join("pasted.toml");
    let body = printed
        .find("[volume]")
        .map(|i| &printed[i..])
        .expect("the first look prints its scene");
    std::fs::write(&pasted, body).unwrap();
    let again = d.path().join("again.png");
    ok(&bravais(&[
        "render",
        s(&pasted),
        "--slice",
        "axial",
        "--filter",
        "trilinear",
        "--size",
        &size,
        "-o",
        s(&again),
    ]));
    assert_eq!(
        rgb(&first),
        rgb(&again),
        "the printed scene reproduces the window"
    );
    for (k, (png, view)) in [(&first, &v), (&second, &v2)].into_iter().enumerate() {
        let vj = d.path().join(format!("view{k}.json"));
        std::fs::write(&vj, view["view"].to_string()).unwrap();
        let out = d.path().join(format!("want{k}.f64"));
        let n = SIZE.to_string();
        let voi = format!("voi={k}");
        python(&[
            "expect",
            "dicom",
            s(&series),
            "axial",
            s(&vj),
            &n,
            &n,
            s(&out),
            &voi,
        ]);
        let (a, b): (Vec<f64>, Vec<f64>) = read_f64(&out)
            .into_iter()
            .zip(linear_red(png))
            .filter(|(w, _)| w.is_finite())
            .unzip();
        assert!(a.len() > 1000, "the slice covers the image");
        let r = correlation(&a, &b);
        let mean = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum::<f64>() / a.len() as f64;
        println!(
            "window {}: r = {r:.4}, mean |grey − pydicom| = {mean:.4}",
            k + 1
        );
        assert!(
            r >= 0.99,
            "window {}: r = {r:.4} with pydicom's display",
            k + 1
        );
        assert!(
            mean <= 0.02,
            "window {}: mean difference {mean:.4} of white from pydicom's display",
            k + 1
        );
    }
}
