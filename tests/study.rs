//! `bravais study --quick` end to end: the relations its measurements must obey.
//!
//! * every filter's error falls as the sample count grows, on both signals;
//! * on Marschner–Lobb (smooth), the slope of log RMSE against log h_cc over the densest half
//!   of the counts is the filter's approximation order within ±0.4 (1 nearest, 2 trilinear,
//!   DC-splines and the box spline, 3 Catmull-Rom);
//! * on the sphere `max(0, 1 − |p|)`, whose kinks cap every filter: a filter of order ≥ 2 is
//!   O(h²) away from the kinks and O(h) within a band of width O(h) around them, so its RMSE
//!   goes as h^1.5 (±0.4); nearest stays at order 1;
//! * nearest neighbour is the least accurate filter on every lattice, at every count;
//! * the analytic filter has no error beyond f32 rounding, and its two renders are identical;
//! * every CSV value is finite, and the report, plots and grid are written.

use std::collections::HashMap;
use std::path::Path;

mod common;
use common::run::{bravais, s};

type Record = HashMap<String, String>;
/// (signal, lattice, filter).
type Key = (String, String, String);

fn num(r: &Record, k: &str) -> f64 {
    r[k].parse()
        .unwrap_or_else(|_| panic!("column {k} is not a number: {:?}", r[k]))
}

fn png_dims(path: &Path) -> (u32, u32) {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let r = png::Decoder::new(std::io::BufReader::new(f))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: not a PNG: {e}", path.display()));
    (r.info().width, r.info().height)
}

/// `log RMSE` against `log h_cc`, least squares.
fn slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = pts.iter().map(|(h, e)| (h.ln(), e.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

#[test]
fn quick_study_obeys_the_mathematics() {
    let dir = tempfile::tempdir().unwrap();
    let out = bravais(&["study", "--quick", "-o", s(dir.path())]);
    assert!(
        out.status.success(),
        "study failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );

    // The charts are a function of the rows: `--replot` redraws them from study.csv alone, byte
    // for byte.
    let charts = [
        "error-vs-cost.png",
        "error-vs-samples.png",
        "error-vs-frame.png",
        "gradient-vs-samples.png",
    ];
    let drawn: Vec<Vec<u8>> = charts
        .iter()
        .map(|c| std::fs::read(dir.path().join(c)).expect("the study drew its chart"))
        .collect();
    let again = bravais(&["study", "--replot", s(dir.path())]);
    assert!(
        again.status.success(),
        "replot failed: {}",
        String::from_utf8_lossy(&again.stderr)
    );
    for (c, d) in charts.iter().zip(&drawn) {
        assert!(
            std::fs::read(dir.path().join(c)).unwrap() == *d,
            "{c}: --replot drew another chart than the run"
        );
    }

    let mut rd = csv::Reader::from_path(dir.path().join("study.csv")).expect("study.csv");
    let rows: Vec<Record> = rd.deserialize().map(|r| r.expect("a CSV row")).collect();
    assert!(!rows.is_empty());
    let numeric = [
        "target_samples",
        "samples",
        "spacing",
        "cc_spacing",
        "memory_bytes",
        "points",
        "rmse",
        "max_error",
        "gradient_points",
        "gradient_angle_rms_deg",
        "gradient_magnitude_rel",
        "ns_per_sample",
        "ns_per_gradient",
        "image_size",
        "iso_rmse",
        "iso_psnr_db",
        "dvr_rmse",
        "dvr_psnr_db",
        "iso_ms",
        "iso_ms_lo",
        "iso_ms_hi",
        "dvr_ms",
        "dvr_ms_lo",
        "dvr_ms_hi",
        "iso_rounds",
        "dvr_rounds",
    ];
    for r in &rows {
        for k in numeric {
            let v = num(r, k);
            assert!(v.is_finite(), "{k} = {v} in {r:?}");
        }
        assert!(
            num(r, "ns_per_sample") > 0.0 && num(r, "iso_ms") > 0.0,
            "{r:?}"
        );
        // Every median lies in its interval; the analytic rows are one frame, the others the
        // quick study's 3 interleaved rounds.
        for mode in ["iso", "dvr"] {
            let (lo, ms, hi) = (
                num(r, &format!("{mode}_ms_lo")),
                num(r, &format!("{mode}_ms")),
                num(r, &format!("{mode}_ms_hi")),
            );
            assert!(0.0 < lo && lo <= ms && ms <= hi, "{mode}: {r:?}");
            let rounds = if r["filter"] == "analytic" { 1.0 } else { 3.0 };
            assert_eq!(num(r, &format!("{mode}_rounds")), rounds, "{r:?}");
        }
    }
    counted_costs_follow_the_filters(
        &rows,
        &std::fs::read_to_string(dir.path().join("study.md")).expect("study.md"),
    );

    // Series: (signal, lattice, filter) -> [(samples, h_cc, rmse)], by sample count.
    let mut series: HashMap<Key, Vec<(f64, f64, f64)>> = HashMap::new();
    for r in &rows {
        series
            .entry((
                r["signal"].clone(),
                r["lattice"].clone(),
                r["filter"].clone(),
            ))
            .or_default()
            .push((num(r, "samples"), num(r, "cc_spacing"), num(r, "rmse")));
    }
    let mut counts: Vec<u64> = rows
        .iter()
        .map(|r| num(r, "target_samples") as u64)
        .collect();
    counts.sort_unstable();
    counts.dedup();
    assert!(
        counts.len() >= 4,
        "the quick study measures at least 4 counts"
    );
    let dense = counts.len().div_ceil(2);
    for ((signal, lattice, filter), s) in &mut series {
        s.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!(s.len(), counts.len(), "{signal} {lattice} {filter}");
        if filter == "analytic" {
            continue;
        }
        for w in s.windows(2) {
            assert!(
                w[1].2 < w[0].2,
                "{signal} {lattice} {filter}: error does not fall from {} to {} samples ({} -> {})",
                w[0].0,
                w[1].0,
                w[0].2,
                w[1].2
            );
        }
        let tail: Vec<(f64, f64)> = s[s.len() - dense..].iter().map(|p| (p.1, p.2)).collect();
        let k = slope(&tail);
        // The order the filter table declares for it.
        let order = f64::from(
            filter
                .parse::<bravais::recon::FilterKind>()
                .unwrap_or_else(|e| panic!("{e}"))
                .order(),
        );
        let expect = match signal.as_str() {
            "ml" => order,
            "sphere" => f64::min(order, 1.5),
            s => panic!("unknown signal {s}"),
        };
        assert!(
            (k - expect).abs() <= 0.4,
            "{signal} {lattice} {filter}: measured order {k:.2}, expected {expect} ± 0.4"
        );
    }

    // Nearest is the least accurate on every lattice, at every count, on both signals.
    for r in &rows {
        if r["filter"] == "nearest" || r["filter"] == "analytic" {
            continue;
        }
        let n = rows
            .iter()
            .find(|q| {
                q["filter"] == "nearest"
                    && q["signal"] == r["signal"]
                    && q["lattice"] == r["lattice"]
                    && q["target_samples"] == r["target_samples"]
            })
            .expect("nearest measured beside every filter");
        assert!(
            num(n, "rmse") > num(r, "rmse"),
            "{} at {} on {}: nearest {} is not worse than {} {}",
            r["lattice"],
            r["target_samples"],
            r["signal"],
            num(n, "rmse"),
            r["filter"],
            num(r, "rmse")
        );
    }

    // The analytic filter is the signal: f32 rounding of values in [0, 1] is below 6e-8.
    let analytic: Vec<&Record> = rows.iter().filter(|r| r["filter"] == "analytic").collect();
    assert_eq!(analytic.len(), 2 * 3 * counts.len());
    for r in analytic {
        assert!(num(r, "rmse") < 1e-7 && num(r, "max_error") < 1e-7, "{r:?}");
        assert!(num(r, "gradient_angle_rms_deg") < 1e-3, "{r:?}");
        assert_eq!(
            num(r, "iso_rmse"),
            0.0,
            "two analytic renders differ: {r:?}"
        );
        assert_eq!(
            num(r, "dvr_rmse"),
            0.0,
            "two analytic renders differ: {r:?}"
        );
    }

    let md = std::fs::read_to_string(dir.path().join("study.md")).expect("study.md");
    for heading in [
        "## Measured approximation orders",
        "## The higher-order claims (Marschner–Lobb)",
        "## Fastest method for each accuracy level (Marschner–Lobb)",
        "## Equal-quality sample counts (Marschner–Lobb)",
        "## Equal-quality frame times (Marschner–Lobb)",
        "## Error against cost (Marschner–Lobb)",
        "## Error against cost (sphere)",
        "![grid](grid-ml.png)",
    ] {
        assert!(md.contains(heading), "study.md lacks {heading}");
    }
    frame_ratios_follow_from_the_csv(&md, &rows);
    // Both claims are measured: the RMSE, the sample ratio and the frame ratio are numbers.
    for claim in [
        "| BCC quintic box spline (",
        "| FCC six-direction box spline (",
    ] {
        let line = md
            .lines()
            .find(|l| l.starts_with(claim))
            .unwrap_or_else(|| panic!("study.md lacks the claim row {claim}"));
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // The frame ratio carries its interval: `0.93 (0.88–0.97)`.
        for c in &cells[2..5] {
            let first = c.split_whitespace().next().unwrap_or("");
            assert!(
                first.parse::<f64>().is_ok(),
                "claim row without a measurement: {line}"
            );
        }
    }
    // The higher-order splines take the accuracy table down to 1e-5.
    assert!(
        md.lines().any(|l| l.starts_with("| 1e-5 | ")),
        "the fastest-method table does not reach 1e-5"
    );
    for png in [
        "error-vs-cost.png",
        "error-vs-samples.png",
        "error-vs-frame.png",
        "gradient-vs-samples.png",
    ] {
        assert_eq!(png_dims(&dir.path().join(png)), (1400, 800), "{png}");
    }
    let (w, h) = png_dims(&dir.path().join("grid-ml.png"));
    assert!(
        w > 9 * 128 && h > 4 * 128,
        "grid {w}x{h}: 9 columns, 4 rows of tiles"
    );
    // Nothing half-written is left behind.
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            !name.ends_with(".tmp") && !name.ends_with(".check"),
            "{name} left behind"
        );
    }
}

/// Whether `valgrind --version` runs.
fn valgrind_installed() -> bool {
    std::process::Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// The counted columns (valgrind's callgrind on a reduced frame, at the quick study's 500 k
/// samples of Marschner–Lobb): present on exactly those rows when valgrind is installed (CI
/// installs it), and ordered as the filters' footprints are: on every lattice nearest neighbour
/// executes the fewest instructions per sample, and the quintic box spline (125 BCC points per
/// sample) more than the linear box spline and the DC-spline.
fn counted_costs_follow_the_filters(rows: &[Record], md: &str) {
    assert!(md.contains("## Counted frame costs (Marschner–Lobb, 500 k, 32×32)"));
    let valgrind = valgrind_installed();
    if !common::available(
        "counted_costs_follow_the_filters",
        valgrind,
        "valgrind is not installed",
    ) {
        assert!(md.contains("Not counted: valgrind was not found."));
        return;
    }
    let counted = |r: &Record| !r["iso_instructions"].is_empty();
    for r in rows {
        let at = r["signal"] == "ml" && num(r, "target_samples") == 500_000.0;
        assert_eq!(counted(r), at && r["filter"] != "analytic", "{r:?}");
        if counted(r) {
            for k in ["iso", "dvr"] {
                let ir = num(r, &format!("{k}_instructions"));
                let (d1, ll) = (
                    num(r, &format!("{k}_d1_misses")),
                    num(r, &format!("{k}_ll_misses")),
                );
                assert!(
                    ir > 5.0 && (0.0..ir).contains(&d1) && (0.0..=d1).contains(&ll),
                    "{r:?}"
                );
            }
        }
    }
    let ir = |lattice: &str, filter: &str| {
        rows.iter()
            .find(|r| counted(r) && r["lattice"] == lattice && r["filter"] == filter)
            .map(|r| num(r, "iso_instructions"))
            .unwrap_or_else(|| panic!("no counted row for {lattice} {filter}"))
    };
    for lattice in ["cc", "bcc", "fcc"] {
        let nearest = ir(lattice, "nearest");
        for r in rows
            .iter()
            .filter(|r| counted(r) && r["lattice"] == lattice)
        {
            assert!(nearest <= num(r, "iso_instructions"), "{r:?} below nearest");
        }
    }
    assert!(ir("bcc", "quintic-box-spline") > ir("bcc", "box-spline"));
    assert!(ir("bcc", "quintic-box-spline") > ir("bcc", "dc-spline"));
}

/// The counts are deterministic: two runs of the same counted frames under callgrind agree in
/// every event of every dump.
#[test]
fn counted_frames_agree_between_runs() {
    let test = "counted_frames_agree_between_runs";
    let valgrind = valgrind_installed();
    if !common::available(test, valgrind, "valgrind is not installed") {
        return;
    }
    let summaries = || {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("cg");
        let run = std::process::Command::new("valgrind")
            .args([
                "--tool=callgrind",
                "--cache-sim=yes",
                "--I1=32768,8,64",
                "--D1=32768,8,64",
            ])
            .args(["--LL=8388608,16,64", "--toggle-collect=*::render_tile_rows"])
            .arg("--dump-before=*counted_frame*")
            .arg(format!("--callgrind-out-file={}", out.display()))
            .arg(env!("CARGO_BIN_EXE_bravais"))
            .args(["study", "--counted-frames", "ml:bcc:20000:12"])
            .output()
            .expect("run valgrind");
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let mut files: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        // 4 BCC filters (nearest, DC-spline, box spline, quintic box spline) × 2 modes × 2
        // frames, each with a dump before it, and the final dump.
        assert_eq!(files.len(), 4 * 2 * 2 + 1, "{files:?}");
        files
            .iter()
            .map(|f| {
                std::fs::read_to_string(f)
                    .unwrap()
                    .lines()
                    .find(|l| l.starts_with("summary:"))
                    .unwrap_or_else(|| panic!("{}: no summary", f.display()))
                    .to_string()
            })
            .collect::<Vec<_>>()
    };
    let (a, b) = (summaries(), summaries());
    assert_eq!(a, b);
    // The frames were counted: each method's warm frame executed instructions.
    assert!(
        a[2].split_whitespace()
            .nth(1)
            .unwrap()
            .parse::<u64>()
            .unwrap()
            > 1000
    );
}

#[test]
fn an_unwritable_output_directory_is_refused_before_measuring() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("not-a-dir");
    std::fs::write(&file, b"x").unwrap();
    let out = bravais(&["study", "--quick", "-o", s(&file.join("sub"))]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not-a-dir/sub") && err.contains("-o DIR"),
        "unclear error: {err}"
    );
    assert!(out.stdout.is_empty(), "nothing was measured or written");
}

/// `y` of the piecewise log-log line through `pts` (sorted by `x`) at `x`, or `None` outside.
fn loglog(pts: &[(f64, f64)], x: f64) -> Option<f64> {
    pts.windows(2).find_map(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        (x0 <= x && x <= x1).then(|| {
            let t = if x1 > x0 {
                (x / x0).ln() / (x1 / x0).ln()
            } else {
                0.0
            };
            (y0.ln() + t * (y1 / y0).ln()).exp()
        })
    })
}

/// The equal-quality frame-time table of the report, recomputed from `study.csv` for the BCC
/// box spline against CC trilinear (the issue-16 comparison): at each CC count, the box
/// spline's samples for CC's value RMSE (log-log in samples against RMSE), its iso frame time
/// there (log-log in frame time against samples), divided by CC's frame.
fn frame_ratios_follow_from_the_csv(md: &str, rows: &[Record]) {
    let section = md
        .split("## Equal-quality frame times (Marschner–Lobb)")
        .nth(1)
        .expect("the frame-time section");
    let line = section
        .lines()
        .find(|l| l.starts_with("| BCC box spline vs CC trilinear |"))
        .expect("a box-spline row in the frame-time table");
    let cells: Vec<&str> = line.split('|').map(str::trim).skip(2).collect();
    let series = |lattice: &str, filter: &str| {
        let mut v: Vec<&Record> = rows
            .iter()
            .filter(|r| r["signal"] == "ml" && r["lattice"] == lattice && r["filter"] == filter)
            .collect();
        v.sort_by(|a, b| num(a, "samples").total_cmp(&num(b, "samples")));
        v
    };
    let (cc, bx) = (series("cc", "trilinear"), series("bcc", "box-spline"));
    // RMSE falls with samples: interpolate samples as a function of RMSE, ascending in RMSE.
    let mut by_err: Vec<(f64, f64)> = bx
        .iter()
        .map(|r| (num(r, "rmse"), num(r, "samples")))
        .collect();
    by_err.reverse();
    let frames = |col: &str| -> Vec<(f64, f64)> {
        bx.iter()
            .map(|r| (num(r, "samples"), num(r, col)))
            .collect()
    };
    let (mid, lo, hi) = (frames("iso_ms"), frames("iso_ms_lo"), frames("iso_ms_hi"));
    let mut checked = 0;
    for (r, cell) in cc.iter().zip(&cells) {
        // The ratio of the medians, and the ends of the intervals divided crosswise.
        let want = loglog(&by_err, num(r, "rmse")).and_then(|n| {
            Some(format!(
                "{:.2} ({:.2}–{:.2})",
                loglog(&mid, n)? / num(r, "iso_ms"),
                loglog(&lo, n)? / num(r, "iso_ms_hi"),
                loglog(&hi, n)? / num(r, "iso_ms_lo")
            ))
        });
        match want {
            Some(w) => {
                assert_eq!(
                    *cell, w,
                    "box spline vs trilinear at {} samples",
                    r["samples"]
                );
                checked += 1;
            }
            None => assert_eq!(*cell, "–", "at {} samples", r["samples"]),
        }
    }
    assert!(
        checked >= 1,
        "no count where the box spline reaches CC trilinear's error: {line}"
    );
}
