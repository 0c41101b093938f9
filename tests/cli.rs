//! The `bravais` command line as a user meets it: the default render, every bundled scene, the
//! real volumes, JSON output, determinism across thread counts, and clear exit-code-2 errors
//! that leave no output file behind.

use std::path::Path;

mod common;
use common::run::{bravais, error_line, json, ok, png_size, repo, write_u8_nrrd};
use common::shared_data;

/// A failing run: exit code 2, one line on stderr naming the problem, no output file.
fn fails(args: &[&str], out_png: &Path, needle: &str) {
    let what = format!("{args:?}");
    let err = error_line(&bravais(args), &what);
    assert!(
        err.contains(needle),
        "{what}: '{err}' should mention '{needle}'"
    );
    assert!(!out_png.exists(), "{what} left {}", out_png.display());
}

#[test]
fn default_render_needs_no_file_and_reports_json() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("default.png");
    let v = json(&bravais(&["render", "-o", png.to_str().unwrap(), "--json"]));
    assert_eq!(png_size(&png), (512, 512));
    assert_eq!(v["width"], 512);
    assert_eq!(v["height"], 512);
    assert_eq!(v["lattice"], "bcc");
    assert_eq!(v["filter"], "dc-spline");
    assert_eq!(v["mode"], "iso");
    assert_eq!(v["rays"], 512 * 512);
    for k in ["ms", "samples", "gradient_evals"] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k} = {}", v[k]);
    }
    // Shaded iso: one gradient per hit, never one per sample.
    assert!(v["gradient_evals"].as_u64() <= v["rays"].as_u64());
}

#[test]
fn every_bundled_scene_renders() {
    let dir = tempfile::tempdir().unwrap();
    let have_data = shared_data("cli").is_some();
    let mut n = 0;
    for e in std::fs::read_dir(repo("assets/scenes")).unwrap() {
        let scene = e.unwrap().path();
        let text = std::fs::read_to_string(&scene).unwrap();
        if text.contains("shared/data") && !have_data {
            continue;
        }
        let png = dir.path().join(format!("{n}.png"));
        let v = json(&bravais(&[
            "render",
            scene.to_str().unwrap(),
            "--size",
            "96x80",
            "-o",
            png.to_str().unwrap(),
            "--json",
        ]));
        assert_eq!(png_size(&png), (96, 80), "{}", scene.display());
        assert!(v["samples"].as_u64().unwrap() > 0, "{}", scene.display());
        // The effects a scene's tables call for are the effects that ran, each with its work.
        let ran: Vec<&str> = v["effects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e.as_str().unwrap())
            .collect();
        for (table, effect, counter) in [
            ("[clip]", "clipping", "clipped_rays"),
            ("[[lights]]", "lights", "light_evals"),
            ("[shadows]", "shadows", "shadow_lookups"),
            ("[occlusion]", "ambient-occlusion", "ao_lookups"),
            ("boxes = [", "gradient-opacity", "tf2d_lookups"),
        ] {
            let asked = text.lines().any(|l| l.trim_start().starts_with(table));
            assert_eq!(
                ran.contains(&effect),
                asked,
                "{}: {effect}",
                scene.display()
            );
            // (the headlight's evaluations count too where occlusion lights the frame)
            if asked || counter != "light_evals" {
                assert_eq!(
                    v[counter].as_u64().unwrap() > 0,
                    asked,
                    "{}: {counter}",
                    scene.display()
                );
            }
        }
        n += 1;
    }
    assert!(n >= 4, "only {n} scenes rendered");
}

#[test]
fn real_volumes_render_in_every_mode() {
    let Some(data) = shared_data("cli") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let files = [
        "tooth/tooth.nhdr",
        "headsq/quarter.nhdr",
        "mri_t1/T1.nii.gz",
        "avg152t1/avg152T1_RL_nifti.nii.gz",
        "engine/engine.nii.gz",
        "stent/stent.npz",
    ];
    for (i, f) in files.iter().enumerate() {
        let mode = ["dvr", "mip", "iso", "average", "minip", "slice"][i];
        let png = dir.path().join(format!("{i}.png"));
        let path = data.join(f);
        let v = json(&bravais(&[
            "render",
            "--volume",
            path.to_str().unwrap(),
            "--mode",
            mode,
            "--size",
            "64x64",
            "-o",
            png.to_str().unwrap(),
            "--json",
        ]));
        assert_eq!(v["lattice"], "cc");
        // The default scene names no filter, so a CC file gets the CC default.
        assert_eq!(v["filter"], "trilinear");
        assert_eq!(png_size(&png), (64, 64));
    }
}

#[test]
fn output_is_bit_identical_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<Vec<String>> = vec![
        vec!["--size".into(), "160x120".into()],
        vec![
            "--signal".into(),
            "ml".into(),
            "--lattice".into(),
            "fcc".into(),
            "--samples".into(),
            "200000".into(),
            "--mode".into(),
            "dvr".into(),
            "--shading".into(),
            "phong".into(),
            "--jitter".into(),
            "--size".into(),
            "150x100".into(),
        ],
        vec![
            "--signal".into(),
            "sphere".into(),
            "--lattice".into(),
            "cc".into(),
            "--filter".into(),
            "tricubic".into(),
            "--mode".into(),
            "mip".into(),
            "--samples".into(),
            "100000".into(),
            "--size".into(),
            "100x100".into(),
        ],
    ];
    for (i, case) in cases.iter().enumerate() {
        let mut bytes = Vec::new();
        for threads in ["1", "2"] {
            let png = dir.path().join(format!("{i}-{threads}.png"));
            let mut args: Vec<&str> =
                vec!["render", "--threads", threads, "-o", png.to_str().unwrap()];
            args.extend(case.iter().map(String::as_str));
            ok(&bravais(&args));
            bytes.push(std::fs::read(&png).unwrap());
        }
        assert!(bytes[0] == bytes[1], "case {i}: 1 and 2 threads differ");
    }
}

/// Bricked storage reads the same samples, so the image is the same bits as linear storage's,
/// on a `u8` CT (compact samples) and on an FCC signal in interleaved storage. (The CT's linear
/// storage would read voxel records, which bricked storage has not: `--no-records` compares the
/// same gradient arrays.)
#[test]
fn bricked_storage_draws_the_same_image() {
    let dir = tempfile::tempdir().unwrap();
    let mut cases = vec![vec![
        "--signal",
        "ml",
        "--lattice",
        "fcc",
        "--samples",
        "150000",
        "--layout",
        "interleaved",
        "--mode",
        "dvr",
        "--shading",
        "phong",
        "--size",
        "96x80",
    ]];
    let engine = repo("assets/scenes/engine-dvr.toml");
    if shared_data("bricked_storage_draws_the_same_image").is_some() {
        cases.push(vec![engine.as_str(), "--size", "96x96", "--no-records"]);
    }
    for (i, case) in cases.iter().enumerate() {
        let mut bytes = Vec::new();
        for bricks in ["1", "8"] {
            let png = dir.path().join(format!("{i}-{bricks}.png"));
            let mut args = vec!["render", "--bricks", bricks, "-o", png.to_str().unwrap()];
            args.extend(case.iter().copied());
            let out = json(&bravais(&[args.as_slice(), &["--json"]].concat()));
            assert_eq!(out["bricks"], bricks.parse::<u32>().unwrap());
            bytes.push(std::fs::read(&png).unwrap());
        }
        assert!(
            bytes[0] == bytes[1],
            "case {i}: bricked and linear storage differ"
        );
    }
}

#[test]
fn bad_input_exits_2_with_one_clear_line_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("never.png");
    let o = png.to_str().unwrap();
    fails(
        &[
            "render",
            "--lattice",
            "cc",
            "--filter",
            "dc-spline",
            "-o",
            o,
        ],
        &png,
        "dc-spline",
    );
    fails(
        &[
            "render",
            "--lattice",
            "fcc",
            "--filter",
            "box-spline",
            "-o",
            o,
        ],
        &png,
        "fcc",
    );
    fails(&["render", "--filter", "sinc", "-o", o], &png, "sinc");
    fails(
        &["render", "--volume", "/no/such/file.nhdr", "-o", o],
        &png,
        "/no/such/file.nhdr",
    );
    fails(
        &["render", "--volume", "/tmp/x.vol", "-o", o],
        &png,
        "x.vol",
    );
    fails(&["render", "--step", "0", "-o", o], &png, "step");
    fails(&["render", "--samples", "3", "-o", o], &png, "samples");
    fails(&["render", "--mode", "xray", "-o", o], &png, "xray");
    fails(&["render", "--bricks", "6", "-o", o], &png, "bricks");
    let bad = dir.path().join("bad.nhdr");
    std::fs::write(
        &bad,
        "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 4\nencoding: raw\ndata file: x.raw\n\n",
    )
    .unwrap();
    fails(
        &["render", "--volume", bad.to_str().unwrap(), "-o", o],
        &png,
        "bad.nhdr",
    );
    let scene = dir.path().join("typo.toml");
    std::fs::write(&scene, "[render]\nmdoe = \"dvr\"\n").unwrap();
    fails(&["render", scene.to_str().unwrap(), "-o", o], &png, "mdoe");
    fails(&["info", bad.to_str().unwrap()], &png, "bad.nhdr");
    // A failing render never replaces an existing image.
    std::fs::write(&png, b"keep").unwrap();
    let out = bravais(&["render", "--filter", "sinc", "-o", o]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read(&png).unwrap(), b"keep");
}

#[test]
fn analytic_filter_needs_a_synthetic_signal() {
    let Some(data) = shared_data("cli") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("a.png");
    let tooth = data.join("tooth/tooth.nhdr");
    fails(
        &[
            "render",
            "--volume",
            tooth.to_str().unwrap(),
            "--filter",
            "analytic",
            "-o",
            png.to_str().unwrap(),
        ],
        &png,
        "analytic",
    );
}

#[test]
fn accuracy_reports_the_protocol_and_ranks_filters() {
    let run = |lattice: &str, filter: &str| {
        json(&bravais(&[
            "accuracy",
            "--signal",
            "ml",
            "--lattice",
            lattice,
            "--filter",
            filter,
            "--samples",
            "250000",
            "--points",
            "20000",
            "--json",
        ]))
    };
    let dc = run("bcc", "dc-spline");
    for k in ["rmse", "max_error", "ns_per_sample", "samples", "spacing"] {
        assert!(dc[k].is_number(), "{k}");
    }
    // h_cc = 2 / 250000^(1/3) = 0.031748; BCC h = 2^(1/3) h_cc = 0.04; n = 51 per axis and coset.
    assert!((dc["spacing"].as_f64().unwrap() - 0.04).abs() < 1e-9);
    assert_eq!(dc["samples"], 2 * 51 * 51 * 51);
    let nn = run("bcc", "nearest");
    assert!(dc["rmse"].as_f64() < nn["rmse"].as_f64());
    assert!(dc["max_error"].as_f64() >= dc["rmse"].as_f64());
    let exact = run("fcc", "analytic");
    assert!(exact["rmse"].as_f64().unwrap() < 1e-6);
    let out = bravais(&[
        "accuracy",
        "--lattice",
        "cc",
        "--filter",
        "box-spline",
        "--samples",
        "1000",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn info_describes_a_volume() {
    let Some(data) = shared_data("cli") else {
        return;
    };
    let v = json(&bravais(&[
        "info",
        data.join("tooth/tooth.nhdr").to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(v["lattice"], "cc");
    assert_eq!(v["dims"], serde_json::json!([103, 94, 161]));
    assert_eq!(v["cosets"], 1);
    assert_eq!(v["voxel_type"], "u16");
    assert_eq!(v["spacing"], serde_json::json!([1.0, 1.0, 1.0]));
    assert_eq!(v["min"], 0.0);
    assert_eq!(v["max"], 1300.0);
    assert_eq!(v["bytes"], 103 * 94 * 161 * 2);
    let text = ok(&bravais(&[
        "info",
        data.join("headsq/quarter.nhdr").to_str().unwrap(),
    ]));
    assert!(text.contains("64 x 64 x 93"), "{text}");
}

#[test]
fn a_volume_file_in_the_scene_position_is_shown_like_volume() {
    let dir = tempfile::tempdir().unwrap();
    let nrrd = dir.path().join("ball.nrrd");
    write_u8_nrrd(&nrrd, &[12, 12, 12], |x, y, z, _| {
        let r2 = (x - 6).pow(2) + (y - 5).pow(2) + (z - 6).pow(2);
        (255 - 7 * r2).max(0) as u8
    });
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    let n = nrrd.to_str().unwrap();
    let common = ["--mode", "mip", "--size", "48x40"];
    let va = json(&bravais(
        &[
            &["render", n, "--json", "-o", a.to_str().unwrap()],
            &common[..],
        ]
        .concat(),
    ));
    assert_eq!(va["lattice"], "cc");
    assert_eq!(va["volume_samples"], 12 * 12 * 12);
    ok(&bravais(
        &[
            &["render", "--volume", n, "-o", b.to_str().unwrap()],
            &common[..],
        ]
        .concat(),
    ));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let c = dir.path().join("c.png");
    fails(
        &["render", n, "--volume", n, "-o", c.to_str().unwrap()],
        &c,
        "not both",
    );
}

#[test]
fn a_file_without_a_scene_prints_its_first_look_as_a_scene() {
    let dir = tempfile::tempdir().unwrap();
    let nrrd = dir.path().join("ball.nrrd");
    // A ball of 200 in a background of 10: Otsu's threshold lies between them (at a half
    // integer, the samples being integers).
    write_u8_nrrd(&nrrd, &[16, 16, 16], |x, y, z, _| {
        let r2 = (x - 8).pow(2) + (y - 8).pow(2) + (z - 8).pow(2);
        if r2 < 25 { 200 } else { 10 }
    });
    let png = dir.path().join("a.png");
    let out = bravais(&[
        "render",
        nrrd.to_str().unwrap(),
        "--size",
        "32x32",
        "-o",
        png.to_str().unwrap(),
    ]);
    ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    let text = &err[err.find("[volume]").expect("the scene is printed")..];
    let text = &text[..text.find("\n/").unwrap_or(text.len())];
    let iso: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("iso = "))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no iso line in:\n{text}"));
    assert!(iso > 10.0 && iso < 200.0 && iso.fract() == 0.5, "{iso}");
    // It parses as a scene and renders.
    let scene = dir.path().join("look.toml");
    std::fs::write(&scene, text).unwrap();
    ok(&bravais(&[
        "render",
        scene.to_str().unwrap(),
        "--size",
        "32x32",
        "-o",
        dir.path().join("b.png").to_str().unwrap(),
    ]));
    // `info` says the same.
    let v = json(&bravais(&["info", nrrd.to_str().unwrap(), "--json"]));
    assert_eq!(v["first_look"]["iso"].as_f64(), Some(iso));
    // A scene file, or --iso, is not second-guessed: no first look is printed.
    let out = bravais(&[
        "render",
        nrrd.to_str().unwrap(),
        "--iso",
        "100",
        "--size",
        "32x32",
        "-o",
        png.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("iso = "), "{err}");
}

#[test]
fn slices_render_and_bad_planes_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (i, args) in [
        &["--slice", "z"][..],
        &["--slice", "x", "--slice-at", "0"],
        &["--slice", "1,1,0", "--filter", "nearest"],
        &["--mode", "slice"],
    ]
    .iter()
    .enumerate()
    {
        let png = dir.path().join(format!("{i}.png"));
        let v = json(&bravais(
            &[
                &[
                    "render",
                    "--signal",
                    "ml",
                    "--lattice",
                    "bcc",
                    "--size",
                    "40x30",
                ][..],
                args,
                &["--json", "-o", png.to_str().unwrap()],
            ]
            .concat(),
        ));
        assert_eq!(v["mode"], "slice", "{args:?}");
        assert_eq!(png_size(&png), (40, 30));
    }
    let png = dir.path().join("bad.png");
    let p = png.to_str().unwrap();
    fails(&["render", "--slice", "w", "-o", p], &png, "x, y or z");
    fails(&["render", "--slice", "0,0,0", "-o", p], &png, "non-zero");
    fails(
        &["render", "--slice-at", "1.5", "-o", p],
        &png,
        "within 0..1",
    );
    fails(
        &["render", "--slice", "z", "--mode", "dvr", "-o", p],
        &png,
        "--mode slice",
    );
}
