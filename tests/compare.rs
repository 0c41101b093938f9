//! `bravais compare` as a user meets it: exit 0 within tolerance, 1 beyond it (no error line),
//! 2 on bad input with one line naming the problem and no diff file left; the heatmap and JSON;
//! and two real renders compared.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;
use std::process::Output;

mod common;
use common::run::{bravais, error_line, parse_json, s, stdout};

/// Writes an 8-bit RGB PNG of `w`x`h` pixels, all `base` except those in `changes`.
fn write_rgb(path: &Path, w: u32, h: u32, base: [u8; 3], changes: &[(u32, u32, [u8; 3])]) {
    let mut data = base.repeat((w * h) as usize);
    for &(x, y, c) in changes {
        let i = 3 * (y * w + x) as usize;
        data[i..i + 3].copy_from_slice(&c);
    }
    let mut enc = png::Encoder::new(BufWriter::new(File::create(path).unwrap()), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc.write_header().unwrap();
    wr.write_image_data(&data).unwrap();
    wr.finish().unwrap();
}

/// Decodes an RGB8 PNG: (width, height, bytes).
fn read_rgb(path: &Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(File::open(path).unwrap()));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn code(out: &Output) -> Option<i32> {
    out.status.code()
}

/// The JSON object on stdout, whatever the exit code (1 still reports).
fn json(out: &Output) -> serde_json::Value {
    parse_json(&stdout(out))
}

/// A bad-input run: exit 2, one stderr line containing `needle`, nothing on stdout.
fn bad_input(args: &[&str], needle: &str) {
    let what = format!("{args:?}");
    let err = error_line(&bravais(args), &what);
    assert!(
        err.contains(needle),
        "{what}: '{err}' should mention '{needle}'"
    );
}

#[test]
fn identical_images_pass_with_infinite_psnr() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    write_rgb(&a, 8, 6, [10, 20, 30], &[(3, 2, [200, 100, 0])]);
    write_rgb(&b, 8, 6, [10, 20, 30], &[(3, 2, [200, 100, 0])]);
    let out = bravais(&["compare", s(&a), s(&b)]);
    assert_eq!(
        code(&out),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let line = stdout(&out);
    assert_eq!(line.trim().lines().count(), 1, "{line}");
    for needle in [
        "RMSE 0.0000",
        "PSNR inf dB",
        "max abs 0",
        "tolerance 2",
        "within",
    ] {
        assert!(line.contains(needle), "'{line}' lacks '{needle}'");
    }
    assert!(out.stderr.is_empty());

    let v = json(&bravais(&["compare", s(&a), s(&b), "--json"]));
    assert_eq!(v["psnr_db"], serde_json::Value::Null);
    assert_eq!(v["rmse"], 0.0);
    assert_eq!(v["within_tolerance"], true);
}

#[test]
fn tolerance_decides_exit_0_or_1_without_an_error_line() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    write_rgb(&a, 16, 16, [100, 100, 100], &[]);
    // Two pixels off: one by 1 in red, one by 3 in blue.
    write_rgb(
        &b,
        16,
        16,
        [100, 100, 100],
        &[(0, 0, [101, 100, 100]), (5, 9, [100, 100, 97])],
    );
    // Default tolerance 2: max abs 3 is beyond it.
    let out = bravais(&["compare", s(&a), s(&b)]);
    assert_eq!(code(&out), Some(1));
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout(&out).contains("BEYOND tolerance"),
        "{}",
        stdout(&out)
    );
    // --max-abs 3 lets it through; --max-abs 0 does not.
    let out = bravais(&["compare", s(&a), s(&b), "--max-abs", "3"]);
    assert_eq!(code(&out), Some(0), "{}", stdout(&out));
    assert!(stdout(&out).contains("within tolerance"));
    assert_eq!(
        code(&bravais(&["compare", s(&a), s(&b), "--max-abs", "0"])),
        Some(1)
    );

    // The metrics, exactly: 256 pixels, 768 samples, differences 1 and 3.
    let out = bravais(&["compare", s(&a), s(&b), "--json"]);
    assert_eq!(code(&out), Some(1));
    let v = json(&out);
    // (serde_json's default float parsing may be one ulp off: compare to 1e-12.)
    let close = |key: &str, want: f64| {
        let got = v[key].as_f64().unwrap();
        assert!(
            (got - want).abs() < 1e-12 * want.abs().max(1.0),
            "{key}: {got} vs {want}"
        );
    };
    assert_eq!(v["max_abs"], 3);
    close("mean_abs", 4.0 / 768.0);
    close("rmse", (10.0f64 / 768.0).sqrt());
    close("psnr_db", 10.0 * (65_025.0 / (10.0f64 / 768.0)).log10());
    close("over_tolerance", 1.0 / 256.0);
    assert_eq!(v["within_tolerance"], false);
}

#[test]
fn json_has_every_key() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    write_rgb(&a, 5, 3, [0, 0, 0], &[]);
    write_rgb(&b, 5, 3, [0, 0, 0], &[(4, 2, [0, 9, 0])]);
    let out = bravais(&["compare", s(&a), s(&b), "--json"]);
    assert_eq!(code(&out), Some(1));
    assert_eq!(stdout(&out).trim().lines().count(), 1);
    let v = json(&out);
    for key in [
        "rmse",
        "psnr_db",
        "max_abs",
        "mean_abs",
        "over_tolerance",
        "tolerance",
        "pixels",
        "width",
        "height",
        "within_tolerance",
        "diff",
    ] {
        assert!(v.get(key).is_some(), "JSON lacks '{key}': {v}");
    }
    assert_eq!(
        (&v["width"], &v["height"], &v["pixels"], &v["tolerance"]),
        (&5.into(), &3.into(), &15.into(), &2.into())
    );
    assert_eq!(v["diff"], serde_json::Value::Null);
    assert_eq!(v["per_channel"]["g"]["max_abs"], 9);
    assert_eq!(v["per_channel"]["r"]["psnr_db"], serde_json::Value::Null);

    let d = dir.path().join("d.png");
    let v = json(&bravais(&[
        "compare",
        s(&a),
        s(&b),
        "--json",
        "--diff",
        s(&d),
    ]));
    assert_eq!(v["diff"], s(&d));
    assert!(v["diff_legend"].as_str().unwrap().contains("red"));
}

#[test]
fn diff_writes_a_heatmap_of_the_right_size() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    write_rgb(&a, 7, 5, [50, 60, 70], &[]);
    write_rgb(
        &b,
        7,
        5,
        [50, 60, 70],
        &[
            (1, 1, [51, 60, 70]),
            (2, 3, [50, 60, 90]),
            (6, 4, [50, 62, 70]),
        ],
    );
    let d = dir.path().join("diff.png");
    let out = bravais(&["compare", s(&a), s(&b), "--diff", s(&d)]);
    assert_eq!(code(&out), Some(1));
    let text = stdout(&out);
    assert_eq!(text.trim().lines().count(), 2, "{text}");
    assert!(
        text.contains("1..2 dim to full blue, 3 yellow .. 20 red"),
        "{text}"
    );
    let (w, h, px) = read_rgb(&d);
    assert_eq!((w, h), (7, 5));
    let at = |x: u32, y: u32| {
        let i = 3 * (y * w + x) as usize;
        [px[i], px[i + 1], px[i + 2]]
    };
    assert_eq!(at(0, 0), [0, 0, 0]);
    assert_eq!(at(1, 1), [0, 0, 160]);
    assert_eq!(at(6, 4), [0, 0, 255]);
    assert_eq!(at(2, 3), [255, 0, 0]);
    // Only the three inputs/outputs: no temporary file left.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
}

#[test]
fn bad_input_exits_2_with_one_line_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("small.png"));
    write_rgb(&a, 8, 8, [1, 2, 3], &[]);
    write_rgb(&b, 8, 7, [1, 2, 3], &[]);
    let d = dir.path().join("diff.png");

    bad_input(
        &["compare", s(&a), s(&b), "--diff", s(&d)],
        "image sizes differ",
    );
    bad_input(&["compare", s(&a), s(&b), "--json"], "small.png is 8x7");
    let missing = dir.path().join("missing.png");
    bad_input(
        &["compare", s(&a), s(&missing), "--diff", s(&d)],
        "missing.png: cannot read",
    );
    bad_input(&["compare", s(&missing), s(&a)], "missing.png");
    let text = dir.path().join("notes.png");
    std::fs::write(&text, "hello").unwrap();
    bad_input(
        &["compare", s(&text), s(&a), "--diff", s(&d)],
        "notes.png: not a PNG",
    );
    let truncated = dir.path().join("cut.png");
    let bytes = std::fs::read(&a).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    bad_input(&["compare", s(&a), s(&truncated)], "cut.png");
    // A diff named for a format bravais does not write is refused before anything is read.
    bad_input(
        &[
            "compare",
            s(&a),
            s(&missing),
            "--diff",
            s(&dir.path().join("d.tif")),
        ],
        "PNG or JPEG, not '.tif'",
    );
    // The diff may not overwrite an input.
    bad_input(&["compare", s(&a), s(&a), "--diff", s(&a)], "refusing");
    assert_eq!(read_rgb(&a).0, 8);
    // A diff into a missing directory: exit 2, and no stray file anywhere.
    let nowhere = dir.path().join("no/such/dir/d.png");
    bad_input(
        &["compare", s(&a), s(&a), "--diff", s(&nowhere)],
        "cannot write diff PNG",
    );

    assert!(!d.exists(), "a failed compare left {}", d.display());
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["a.png", "cut.png", "notes.png", "small.png"]);
}

#[test]
fn jittered_and_plain_renders_compare_consistently() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.png");
    let again = dir.path().join("again.png");
    let jitter = dir.path().join("jitter.png");
    for (out, extra) in [(&plain, None), (&again, None), (&jitter, Some("--jitter"))] {
        let mut args = vec!["render", "--size", "64x64", "-o", s(out)];
        args.extend(extra);
        let r = bravais(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    // The same render twice is bit-identical.
    let v = json(&bravais(&["compare", s(&plain), s(&again), "--json"]));
    assert_eq!(
        (v["max_abs"].as_u64(), &v["psnr_db"]),
        (Some(0), &serde_json::Value::Null)
    );

    // Jitter moves ray starts: the exit code follows max_abs against the tolerance, whatever
    // the tolerance.
    for t in ["0", "2", "8", "255"] {
        let out = bravais(&["compare", s(&plain), s(&jitter), "--json", "--max-abs", t]);
        let v = json(&out);
        let (max, tol) = (
            v["max_abs"].as_u64().unwrap(),
            v["tolerance"].as_u64().unwrap(),
        );
        assert_eq!(tol.to_string(), t);
        let expect = if max > tol { 1 } else { 0 };
        assert_eq!(
            code(&out),
            Some(expect),
            "max_abs {max}, tolerance {tol}: {v}"
        );
        assert_eq!(v["within_tolerance"], max <= tol);
        assert_eq!(
            (v["width"].as_u64(), v["pixels"].as_u64()),
            (Some(64), Some(4096))
        );
        if t == "0" {
            assert!(max > 0, "jitter should change some pixel");
        }
    }
}
