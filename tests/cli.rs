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

/// `--runs N` renders the frame N times in one process: `ms_runs` lists each run, `ms` is the
/// fastest, and the image is the one a single run writes (the renderer is deterministic).
#[test]
fn runs_time_several_frames_and_report_the_fastest() {
    let dir = tempfile::tempdir().unwrap();
    let (one, three) = (dir.path().join("one.png"), dir.path().join("three.png"));
    let base = ["render", "--size", "64x48", "--json", "-o"];
    let v1 = json(&bravais(&[&base[..], &[one.to_str().unwrap()]].concat()));
    let v3 = json(&bravais(
        &[&base[..], &[three.to_str().unwrap(), "--runs", "3"]].concat(),
    ));
    assert_eq!(v1["ms_runs"].as_array().unwrap().len(), 1);
    let runs: Vec<f64> = v3["ms_runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(runs.len(), 3);
    let fastest = runs.iter().cloned().fold(f64::INFINITY, f64::min);
    assert_eq!(v3["ms"].as_f64().unwrap(), fastest);
    assert_eq!(v1["samples"], v3["samples"]);
    assert!(std::fs::read(&one).unwrap() == std::fs::read(&three).unwrap());
    let png = dir.path().join("zero.png");
    fails(
        &["render", "--runs", "0", "-o", png.to_str().unwrap()],
        &png,
        "--runs",
    );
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
    // MinIP (skipping by the cells' bounds) and a slice (8 pixels per packet) too.
    let mut cases = cases;
    for mode in ["minip", "slice"] {
        let args = [
            "--signal",
            "ml",
            "--lattice",
            "bcc",
            "--filter",
            "dc-spline",
        ];
        let mut case: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        case.extend(["--mode", mode, "--samples", "100000", "--size", "90x70"].map(String::from));
        cases.push(case);
    }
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

/// Issue 29 item 7: negative numbers in `--crop`, `--clip`, `--slice` (and `--iso`) parse as
/// typed, instead of clap's "use '-- -1'" tip.
#[test]
fn negative_numbers_in_comma_lists_parse() {
    let dir = tempfile::tempdir().unwrap();
    for (i, (args, effect)) in [
        (&["--crop", "-100,-100,-198,0,101,-60"][..], "clipping"),
        (&["--crop", "-1,-1,-1,0,1,0.5"], "clipping"),
        (&["--clip", "-1,0,0,0,0,0"], "clipping"),
        (
            &["--clip", "0,0,-1,0,0,0.2", "--clip", "-1,0,0,0.5,0,0"],
            "clipping",
        ),
        (&["--slice", "-1,0,0"], ""),
        (&["--slice", "-1,-1,0.5", "--filter", "nearest"], ""),
        (&["--iso", "-0.25"], ""),
    ]
    .into_iter()
    .enumerate()
    {
        let png = dir.path().join(format!("{i}.png"));
        let v = json(&bravais(
            &[
                &["render", "--signal", "ml", "--size", "24x20"][..],
                args,
                &["--json", "-o", png.to_str().unwrap()],
            ]
            .concat(),
        ));
        assert_eq!(png_size(&png), (24, 20), "{args:?}");
        if effect.is_empty() {
            continue;
        }
        let ran = v["effects"].as_array().unwrap();
        assert!(ran.iter().any(|e| e == effect), "{args:?}: {ran:?}");
        assert!(v["clipped_rays"].as_u64().unwrap() > 0, "{args:?}");
    }
    let v = json(&bravais(&[
        "render",
        "--signal",
        "ml",
        "--size",
        "24x20",
        "--slice",
        "-1,0,0",
        "--json",
        "-o",
        dir.path().join("s.png").to_str().unwrap(),
    ]));
    assert_eq!(v["mode"], "slice");
    // Still one line when the numbers are wrong.
    let png = dir.path().join("bad.png");
    fails(
        &["render", "--crop", "-1,-1", "-o", png.to_str().unwrap()],
        &png,
        "six numbers",
    );
}

/// Decoded RGB8 pixels and size of the JPEG at `path`.
fn jpeg_pixels(path: &Path) -> (u32, u32, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(
        &bytes[..3],
        &[0xff, 0xd8, 0xff],
        "{} is no JPEG",
        path.display()
    );
    let mut d = jpeg_decoder::Decoder::new(&bytes[..]);
    let px = d.decode().unwrap();
    let info = d.info().unwrap();
    (info.width as u32, info.height as u32, px)
}

/// `-o x.jpg` writes a JPEG (of the same image as the PNG); an extension bravais does not
/// write is refused before anything is read or rendered, never a PNG under another name.
#[test]
fn jpeg_names_get_jpeg_and_other_extensions_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let common = [
        "render", "--signal", "sphere", "--size", "40x30", "--mode", "mip",
    ];
    let png = dir.path().join("a.png");
    ok(&bravais(
        &[&common[..], &["-o", png.to_str().unwrap()]].concat(),
    ));
    let f = std::fs::File::open(&png).unwrap();
    let mut r = png::Decoder::new(std::io::BufReader::new(f))
        .read_info()
        .unwrap();
    let mut want = vec![0; r.output_buffer_size().unwrap()];
    r.next_frame(&mut want).unwrap();
    for name in ["a.jpg", "b.JPEG"] {
        let jpg = dir.path().join(name);
        let v = json(&bravais(
            &[&common[..], &["--json", "-o", jpg.to_str().unwrap()]].concat(),
        ));
        assert_eq!(v["output"], jpg.to_str().unwrap());
        let (w, h, got) = jpeg_pixels(&jpg);
        assert_eq!((w, h), (40, 30));
        let mean = got
            .iter()
            .zip(&want)
            .map(|(a, b)| a.abs_diff(*b) as f64)
            .sum::<f64>()
            / got.len() as f64;
        assert!(mean < 2.0, "{name}: mean difference {mean} from the PNG");
    }
    let tif = dir.path().join("x.tif");
    for args in [
        &common[..],
        &["render", "--volume", "/no/such/volume.nrrd"],
        &["render", "--backend", "both"],
    ] {
        fails(
            &[args, &["-o", tif.to_str().unwrap()]].concat(),
            &tif,
            "PNG or JPEG, not '.tif'",
        );
    }
}

/// A 4D file's frames: the note says how many there are and which renders, unless `--frame`
/// picked one; a channel axis (NRRD kind `RGB-color`) is called a channel in the note, in
/// `info` and in the error for a channel past the last.
#[test]
fn frames_are_noted_unless_picked_and_channels_are_channels() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("t.nrrd");
    write_u8_nrrd(&frames, &[6, 6, 6, 3], |x, y, z, t| {
        (x + y + z + 10 * t) as u8
    });
    let rgb = dir.path().join("rgb.nrrd");
    let mut bytes = b"NRRD0004\ntype: uint8\ndimension: 4\nsizes: 3 6 6 6\nkinds: RGB-color domain domain domain\nencoding: raw\n\n".to_vec();
    bytes.extend((0..3 * 6 * 6 * 6).map(|i| (i % 251) as u8));
    std::fs::write(&rgb, bytes).unwrap();
    let png = dir.path().join("a.png");
    let render = |file: &Path, extra: &[&str]| {
        let out = bravais(
            &[
                &[
                    "render",
                    file.to_str().unwrap(),
                    "--size",
                    "16x16",
                    "--mode",
                    "mip",
                ][..],
                extra,
                &["-o", png.to_str().unwrap()],
            ]
            .concat(),
        );
        ok(&out);
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let err = render(&frames, &[]);
    assert!(
        err.contains("the file holds 3 frames (0 to 2); rendering frame 0"),
        "{err}"
    );
    let err = render(&frames, &["--frame", "1"]);
    assert!(
        !err.contains("holds"),
        "an explicit --frame is not noted: {err}"
    );
    let err = render(&rgb, &[]);
    assert!(
        err.contains("the file holds 3 channels (0 to 2); rendering channel 0"),
        "{err}"
    );
    assert!(
        !err.contains("frames") && !err.contains("rendering frame"),
        "{err}"
    );
    assert!(!render(&rgb, &["--frame", "2"]).contains("holds"));
    let text = ok(&bravais(&["info", rgb.to_str().unwrap()]));
    assert!(
        text.contains("  channels    3 (0 to 2; this is channel 0, --frame N reads another)"),
        "{text}"
    );
    let v = json(&bravais(&["info", rgb.to_str().unwrap(), "--json"]));
    assert_eq!(
        (v["frames"].as_u64(), v["frame_axis"].as_str()),
        (Some(3), Some("channel"))
    );
    let v = json(&bravais(&["info", frames.to_str().unwrap(), "--json"]));
    assert_eq!(v["frame_axis"], "frame");
    let out = dir.path().join("never.png");
    fails(
        &[
            "render",
            rgb.to_str().unwrap(),
            "--frame",
            "3",
            "-o",
            out.to_str().unwrap(),
        ],
        &out,
        "has 3 channel(s), numbered 0 to 2, so there is no channel 3",
    );
}

/// Errors about rendering a volume file given without a scene name that file, not the
/// embedded "default scene" the user never wrote.
#[test]
fn errors_about_a_volume_render_name_the_volume_not_the_default_scene() {
    let dir = tempfile::tempdir().unwrap();
    let nrrd = dir.path().join("ball.nrrd");
    write_u8_nrrd(&nrrd, &[8, 8, 8], |x, y, z, _| (x * y * z) as u8);
    let n = nrrd.to_str().unwrap();
    let png = dir.path().join("never.png");
    let o = png.to_str().unwrap();
    for (args, needle) in [
        (&["--step", "0"][..], "render.step"),
        (&["--filter", "dc-spline"], "dc-spline"),
        (&["--fov", "200"], "camera.fov"),
    ] {
        for how in [&[n][..], &["--volume", n]] {
            let all = [&["render"][..], how, args, &["-o", o]].concat();
            let line = error_line(&bravais(&all), &format!("{all:?}"));
            assert!(
                line.starts_with(&format!("bravais: error: {n}: ")) && line.contains(needle),
                "{line}"
            );
            assert!(!line.contains("default scene"), "{line}");
            assert!(!png.exists());
        }
    }
}

/// `--shadows` on a volume file or the default scene (no `[[lights]]`) casts them from the key
/// light instead of refusing; `--occlusion` needs no light.
#[test]
fn shadows_and_occlusion_work_without_a_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let nrrd = dir.path().join("ball.nrrd");
    write_u8_nrrd(&nrrd, &[12, 12, 12], |x, y, z, _| {
        let r2 = (x - 6).pow(2) + (y - 5).pow(2) + (z - 6).pow(2);
        if r2 < 16 { 200 } else { 10 }
    });
    let n = nrrd.to_str().unwrap();
    for (i, (args, effect, counter)) in [
        (&[n, "--shadows", "volume"][..], "shadows", "shadow_lookups"),
        (
            &[n, "--shadows", "rays", "--mode", "dvr"],
            "shadows",
            "shadow_samples",
        ),
        (
            &["--signal", "sphere", "--shadows", "volume"],
            "shadows",
            "shadow_lookups",
        ),
        (
            &[n, "--occlusion", "volume"],
            "ambient-occlusion",
            "ao_lookups",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let png = dir.path().join(format!("{i}.png"));
        let v = json(&bravais(
            &[
                &[
                    "render",
                    "--size",
                    "24x24",
                    "--json",
                    "-o",
                    png.to_str().unwrap(),
                ][..],
                args,
            ]
            .concat(),
        ));
        let ran = v["effects"].as_array().unwrap();
        assert!(ran.iter().any(|e| e == effect), "{args:?}: {ran:?}");
        assert!(v[counter].as_u64().unwrap() > 0, "{args:?}: {counter}");
        if effect == "shadows" {
            assert!(ran.iter().any(|e| e == "lights"), "{args:?}: {ran:?}");
        }
    }
    // A scene file that asks for shadows names its lights (the key light is the command line's).
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, format!("[volume]\npath = {n:?}\n[shadows]\n")).unwrap();
    let png = dir.path().join("never.png");
    fails(
        &[
            "render",
            scene.to_str().unwrap(),
            "-o",
            png.to_str().unwrap(),
        ],
        &png,
        "no light casts them",
    );
}

/// The unknown-format message lists every name the readers take, `.zarr` among them.
#[test]
fn the_unknown_format_message_lists_every_reader() {
    let dir = tempfile::tempdir().unwrap();
    let tif = dir.path().join("scan.tif");
    std::fs::write(&tif, b"II*\0").unwrap();
    let line = error_line(&bravais(&["info", tif.to_str().unwrap()]), "info scan.tif");
    for ext in [
        ".nrrd", ".nhdr", ".nii", ".nii.gz", ".hdr", ".img", ".vtk", ".mhd", ".mha", ".dat",
        ".npy", ".npz", ".dcm", ".dicom", ".zarr", ".raw", "--dims",
    ] {
        assert!(line.contains(ext), "{ext} missing from: {line}");
    }
}

/// A file in the scene position that is neither a volume nor a `.toml` scene gets the same
/// list of formats, not a TOML parse error.
#[test]
fn a_positional_file_of_no_known_format_lists_the_formats() {
    let dir = tempfile::tempdir().unwrap();
    let tif = dir.path().join("scan.tif");
    std::fs::write(&tif, b"II*\0").unwrap();
    let png = dir.path().join("never.png");
    for file in [tif.clone(), dir.path().join("missing.tif")] {
        let args = [
            "render",
            file.to_str().unwrap(),
            "-o",
            png.to_str().unwrap(),
        ];
        let line = error_line(&bravais(&args), &format!("{args:?}"));
        assert!(
            line.starts_with(&format!(
                "bravais: error: {}: unknown volume format '.tif'",
                file.display()
            )) && line.contains(".zarr")
                && line.ends_with("a scene file is TOML (.toml)"),
            "{line}"
        );
        assert!(!png.exists());
    }
}

/// The first look of a symlinked detached NRRD prints the path as given (absolute, the link
/// kept), so the printed scene reads the same data file, the one beside the link, as Teem does.
#[cfg(unix)]
#[test]
fn the_first_look_of_a_symlinked_header_keeps_the_link() {
    let dir = tempfile::tempdir().unwrap();
    let (real, links) = (dir.path().join("real"), dir.path().join("links"));
    std::fs::create_dir_all(&real).unwrap();
    std::fs::create_dir_all(&links).unwrap();
    let header = real.join("h.nhdr");
    std::fs::write(
        &header,
        "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: raw\ndata file: d.raw\n\n",
    )
    .unwrap();
    std::fs::write(real.join("d.raw"), [9u8; 64]).unwrap();
    std::fs::write(links.join("d.raw"), (0..64u8).collect::<Vec<_>>()).unwrap();
    let link = links.join("h.nhdr");
    std::os::unix::fs::symlink(&header, &link).unwrap();
    let png = dir.path().join("a.png");
    let out = bravais(&[
        "render",
        link.to_str().unwrap(),
        "--size",
        "8x8",
        "-o",
        png.to_str().unwrap(),
    ]);
    ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("path = {:?}", link.to_str().unwrap())),
        "the printed scene must name the link: {err}"
    );
    let v = json(&bravais(&["info", link.to_str().unwrap(), "--json"]));
    assert_eq!(
        (v["min"].as_f64(), v["max"].as_f64()),
        (Some(0.0), Some(63.0))
    );
}
