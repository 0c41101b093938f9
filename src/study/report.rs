//! `study.csv` (every measurement) and `study.md` (the tables a reader needs: measured orders,
//! the fastest method for each accuracy level, equal-quality sample counts, error against cost).

use std::fmt::Write as _;

use super::files::{Chart, GRID};
use super::fit::{densest_half, loglog_at, loglog_reach, pareto_front};
use super::grid_images::HEAT_FULL;
use super::method::Method;
use super::names::{count_label, signal_title};
use super::results::{Row, Study, counts_of, methods_of, order, series};
use crate::recon::FilterKind;

/// One number of a row.
type Metric = fn(&Row) -> f64;

/// Every row as CSV, with a header of the [`Row`] field names.
pub fn csv(rows: &[Row]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).expect("a row serialises to CSV");
    }
    w.into_inner().expect("an in-memory CSV writer")
}

/// The sample count at which `m` reaches `target` of `metric` (interpolated), if measured.
fn samples_for(rows: &[Row], signal: &str, m: &Method, metric: Metric, target: f64) -> Option<f64> {
    let s = series(rows, signal, m);
    let n: Vec<f64> = s.iter().map(|r| r.samples as f64).collect();
    let e: Vec<f64> = s.iter().map(|r| metric(r)).collect();
    loglog_reach(&n, &e, target)
}

fn signals_of(rows: &[Row]) -> Vec<&'static str> {
    let mut s: Vec<&'static str> = Vec::new();
    for r in rows {
        if !s.contains(&r.signal) {
            s.push(r.signal);
        }
    }
    s
}

fn opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map_or("–".into(), f)
}

/// Half-decade error levels (1, 3 × 10ᵏ) between the largest and the smallest measured value.
fn levels(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let v: Vec<f64> = values.filter(|x| *x > 0.0 && x.is_finite()).collect();
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(*x), b.max(*x)));
    let mut out = Vec::new();
    if v.is_empty() {
        return out;
    }
    let mut k = hi.log10().floor() as i32 + 1;
    while k > lo.log10().floor() as i32 - 1 {
        for m in [3.0, 1.0] {
            let x = m * 10f64.powi(k - 1);
            if x < hi && x > lo {
                out.push(x);
            }
        }
        k -= 1;
    }
    out
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{cpu}, {threads} hardware threads")
}

/// The study as Markdown; `command` is the command line that ran it.
pub fn markdown(study: &Study, command: &str) -> String {
    let rows = &study.rows;
    let c = &study.config;
    let counts = counts_of(rows);
    let dense = densest_half(&counts);
    let span = |v: &[usize]| match (v.first(), v.last()) {
        (Some(a), Some(b)) => format!("{}–{}", count_label(*a as f64), count_label(*b as f64)),
        _ => "–".into(),
    };
    let mut s = String::new();
    let _ = writeln!(s, "# bravais study ({})\n", c.name);
    let _ = writeln!(
        s,
        "Produced by `{command}` in {:.0} s on {}. {} measurements; every number below is in \
         `study.csv` beside this file.\n",
        study.seconds,
        machine(),
        rows.len()
    );
    let _ = writeln!(
        s,
        "Sample counts {} (equal-density rule: every lattice gets about the same number of samples \
         over [−1, 1]³). Value and gradient errors at {} random points of [−0.9, 0.9]³ (seed {}), \
         through the 8-lane kernels; cost on one thread (best of 7 passes, round-robin over the methods) over {} 8-sample packets of the iso view's \
         camera rays; renders {}×{} (shaded isosurface at 0.5 and shaded DVR, azimuth 30°, \
         elevation 30°, step 0.5 h_cc) compared with the `analytic` render of the same volume \
         geometry. Nearest neighbour shades with central differences; every other filter with its \
         analytic derivative.\n",
        counts
            .iter()
            .map(|n| count_label(*n as f64))
            .collect::<Vec<_>>()
            .join(", "),
        c.points,
        c.seed,
        c.packets,
        c.size,
        c.size
    );

    let r = &c.rounds;
    let rounds = if r.min == r.max {
        format!("{} rounds", r.min)
    } else {
        format!(
            "{} to {} rounds, ending once every median's interval is within ±{:.0} % of it",
            r.min,
            r.max,
            100.0 * r.target
        )
    };
    let _ = writeln!(
        s,
        "Frame times, on all cores: at each count every method of every lattice is timed in the \
         same interleaved rounds ({rounds}; the order reversed every other round), and every frame is divided by a \
         metronome frame (CC trilinear, the iso view of Marschner–Lobb at {}) rendered between \
         the rounds, interpolated to the frame's place in its round, so a phase of the machine \
         that slows every frame alike cancels. Each time is the median of its rounds in ms at \
         the metronome's median frame over the study ({:.2} ms), with its distribution-free \
         interval in brackets (sign-test order statistics, at least 95 % from 6 rounds on; the \
         range below that). The `analytic` rows, the ground truth, are one frame.\n",
        count_label(c.grid_count as f64),
        study.metronome_ms
    );

    // Orders.
    let _ = writeln!(s, "## Measured approximation orders\n");
    let _ = writeln!(
        s,
        "Slope of log RMSE against log h_cc. The fit over the densest half of the counts ({}) is \
         the one to read: at few samples Marschner–Lobb's frequency-6 ring is barely resolved.\n",
        span(&dense)
    );
    let signals = signals_of(rows);
    let mut head = "| method | order | ".to_string();
    for sg in &signals {
        let _ = write!(
            head,
            "{} slope, densest half | {} slope, all counts | ",
            signal_title(sg),
            signal_title(sg)
        );
    }
    let _ = writeln!(s, "{}", head.trim_end());
    let _ = writeln!(s, "|---|---|{}", "---|---|".repeat(signals.len()));
    for m in methods_of(rows) {
        let mut line = format!("| {} | {} | ", m.label(), m.filter.order());
        for sg in &signals {
            let _ = write!(
                line,
                "{} | {} | ",
                opt(order(rows, sg, &m, &dense), |v| format!("{v:.2}")),
                opt(order(rows, sg, &m, &counts), |v| format!("{v:.2}"))
            );
        }
        let _ = writeln!(s, "{}", line.trim_end());
    }
    let _ = writeln!(
        s,
        "\nThe sphere `max(0, 1 − |p|)` has kinks, at the origin and along |p| = 1 (inside the \
         cube's corners). A filter of order 2 or more is O(h²) away from them but only O(h) within \
         a band of width O(h) around them, so its RMSE goes as h^1.5 there; nearest stays at 1.\n"
    );

    claims(&mut s, rows);
    for sg in &signals {
        fastest(&mut s, rows, sg);
        equal_quality(&mut s, rows, sg);
    }
    counted(&mut s, study);
    for sg in &signals {
        table(&mut s, rows, sg);
    }

    let _ = writeln!(s, "## Plots\n");
    for chart in Chart::ALL {
        let name = chart.file();
        let _ = writeln!(s, "![{name}]({name})\n");
    }
    if !study.grid.is_empty() {
        let _ = writeln!(
            s,
            "## Images\n\nMarschner–Lobb at {} samples, every method beside the analytic ground \
             truth; under each render its error heatmap (largest channel difference, black 0, \
             white ≥ {HEAT_FULL} levels of 255, one scale for all).\n\n![grid]({GRID})\n",
            count_label(c.grid_count as f64),
        );
    }
    s
}

/// The CC sample count at which the claims are read (the issue's "the RMSE the CC spline
/// reaches at 8 M samples"), or the densest measured count below it.
const CLAIM_COUNT: usize = 8_000_000;

/// The literature's two higher-order claims, each read at the value RMSE its CC spline reaches
/// at [`CLAIM_COUNT`] on Marschner–Lobb: the samples and the iso frame time the non-Cartesian
/// spline needs for it, as fractions of the CC spline's.
fn claims(s: &mut String, rows: &[Row]) {
    use crate::lattice::Lattice::{Bcc, Cc, Fcc};
    let signal = "ml";
    let Some(at) = counts_of(rows)
        .into_iter()
        .filter(|&n| n <= CLAIM_COUNT)
        .max()
    else {
        return;
    };
    let _ = writeln!(
        s,
        "## The higher-order claims (Marschner–Lobb)
"
    );
    let _ = writeln!(
        s,
        "Each claim read at the value RMSE its CC spline reaches at {} samples: the samples and \
         the iso frame time (all cores) the BCC or FCC spline needs for that RMSE, interpolated \
         in log-log between its measured counts, as fractions of the CC spline's (below 1: the \
         claim holds for that measure).\n",
        count_label(at as f64)
    );
    let _ = writeln!(
        s,
        "| claim | CC RMSE at {} | sample ratio | iso frame ratio |",
        count_label(at as f64)
    );
    let _ = writeln!(s, "|---|---|---|---|");
    for (source, l, f, cc) in [
        (
            "BCC quintic box spline (Entezari, Van De Ville, Möller 2008) vs CC tricubic B-spline",
            Bcc,
            FilterKind::QuinticBoxSpline,
            FilterKind::TricubicBSpline,
        ),
        (
            "FCC six-direction box spline (Kim, Entezari, Peters 2008) vs CC triquadratic B-spline",
            Fcc,
            FilterKind::SixDirectionBoxSpline,
            FilterKind::TriquadraticBSpline,
        ),
    ] {
        let (a, b) = (Method::new(l, f), Method::new(Cc, cc));
        let Some(base) = series(rows, signal, &b)
            .into_iter()
            .find(|r| r.target_samples == at)
        else {
            continue;
        };
        let n = samples_for(rows, signal, &a, |r| r.rmse, base.rmse);
        let t = frame_ratio(rows, signal, &a, base);
        let _ = writeln!(
            s,
            "| {source} | {:.2e} | {} | {} |",
            base.rmse,
            opt(n, |n| format!("{:.2}", n / base.samples as f64)),
            t.unwrap_or_else(|| "–".into()),
        );
    }
    let _ = writeln!(
        s,
        "\nVad, Csébfalvi and Gabbouj (EuroVis 2012) found the standard Marschner–Lobb signal \
         biased in favour of FCC: its parameters were chosen for CC grids, and its spectrum sits \
         where the FCC lattice's spectral replicas lie far apart, so FCC reconstructs it better \
         than it would a signal without that alignment. The FCC rows of this study (the \
         six-direction box spline's above, and the DC-spline's and nearest's below) therefore \
         overstate what FCC saves on general data: read them as an upper bound. The sphere \
         rows, whose error comes from the kinks rather than from where the spectrum lies, do \
         not carry that bias.\n"
    );
}

/// Per accuracy level: the method that reaches it with the fastest iso frame.
fn fastest(s: &mut String, rows: &[Row], signal: &str) {
    let ms = methods_of(rows);
    let lv = levels(
        rows.iter()
            .filter(|r| r.signal == signal && r.filter != "analytic")
            .map(|r| r.rmse),
    );
    let _ = writeln!(
        s,
        "## Fastest method for each accuracy level ({})\n",
        signal_title(signal)
    );
    let _ = writeln!(
        s,
        "For each value RMSE, the samples each method needs (interpolated in log-log between the \
         measured counts; – where the measured range does not reach it) and the iso frame time at \
         that count, fastest first.\n"
    );
    let _ = writeln!(
        s,
        "| RMSE | fastest | samples | memory | iso ms/frame | next (iso ms/frame) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for t in lv {
        let mut cands: Vec<(f64, f64, String, f64)> = ms
            .iter()
            .filter_map(|m| {
                let n = samples_for(rows, signal, m, |r| r.rmse, t)?;
                let ser = series(rows, signal, m);
                let xs: Vec<f64> = ser.iter().map(|r| r.samples as f64).collect();
                let ys: Vec<f64> = ser.iter().map(|r| r.iso_ms).collect();
                let bytes: Vec<f64> = ser.iter().map(|r| r.memory_bytes as f64).collect();
                Some((
                    loglog_at(&xs, &ys, n)?,
                    n,
                    m.label(),
                    loglog_at(&xs, &bytes, n)?,
                ))
            })
            .collect();
        if cands.is_empty() {
            continue;
        }
        cands.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (ms0, n0, l0, b0) = &cands[0];
        let next: Vec<String> = cands[1..]
            .iter()
            .take(3)
            .map(|(t, _, l, _)| format!("{l} ({t:.1})"))
            .collect();
        let _ = writeln!(
            s,
            "| {t:.0e} | {l0} | {} | {:.1} MiB | {ms0:.1} | {} |",
            count_label(*n0),
            b0 / (1 << 20) as f64,
            if next.is_empty() {
                "–".into()
            } else {
                next.join(", ")
            }
        );
    }
    let _ = writeln!(s);
}

/// The pairs of the equal-quality tables: every BCC and FCC filter against the first CC filter
/// of the same order in the filter table that is, like it, prefiltered or not (the CC filter it
/// competes with: the BCC quintic box spline against the tricubic B-spline, the FCC
/// six-direction box spline against the triquadratic B-spline), highest order first.
fn equal_quality_pairs() -> Vec<(Method, Method)> {
    use crate::lattice::Lattice::{Bcc, Cc, Fcc};
    let mut pairs: Vec<(Method, Method)> = [Bcc, Fcc]
        .into_iter()
        .flat_map(|l| {
            FilterKind::on_lattice(l).filter_map(move |f| {
                let spline = |k: FilterKind| k.def().prefilter.is_some();
                FilterKind::on_lattice(Cc)
                    .find(|&c| c.order() == f.order() && spline(c) == spline(f))
                    .or_else(|| FilterKind::on_lattice(Cc).find(|c| c.order() == f.order()))
                    .map(|c| (Method::new(l, f), Method::new(Cc, c)))
            })
        })
        .collect();
    pairs.sort_by_key(|(m, _)| std::cmp::Reverse(m.filter.order()));
    pairs
}

/// Samples needed for equal value RMSE (and equal iso-image RMSE), BCC and FCC against CC, and
/// the iso frame time at equal value RMSE.
fn equal_quality(s: &mut String, rows: &[Row], signal: &str) {
    // Image errors of the sphere are a few pixels along the silhouette (PSNR ≥ 50 dB for the
    // linear filters): too few to rank methods by, so only Marschner–Lobb gets the image table.
    let mut metrics: Vec<(&str, Metric)> = vec![("value RMSE", |r| r.rmse)];
    if signal == "ml" {
        metrics.push(("iso image RMSE", |r| r.iso_rmse));
    }
    let _ = writeln!(
        s,
        "## Equal-quality sample counts ({})\n",
        signal_title(signal)
    );
    let _ = writeln!(
        s,
        "Samples a method needs for the error its CC counterpart has at each measured count, as a \
         fraction of the CC count (below 1: fewer samples for the same quality). Interpolated in \
         log-log; – where the other method's measured range does not reach that error.\n"
    );
    for (mname, metric) in metrics {
        pair_table(s, rows, signal, mname, |a, cc| {
            let n = samples_for(rows, signal, a, metric, metric(cc))?;
            Some(format!("{:.2}", n / cc.samples as f64))
        });
    }
    let _ = writeln!(
        s,
        "## Equal-quality frame times ({})\n",
        signal_title(signal)
    );
    let _ = writeln!(
        s,
        "What the sample saving buys in time: the iso frame time of a method at the samples it \
         needs for the value RMSE of its CC counterpart at each measured count (both interpolated \
         in log-log between its measured counts), as a fraction of the CC method's iso frame at \
         that count (below 1: the same accuracy in less time). In brackets, the ratio's \
         interval: the ends of the two frames' intervals divided crosswise (see the frame \
         times above the tables).\n"
    );
    pair_table(s, rows, signal, "iso frame at equal value RMSE", |a, cc| {
        frame_ratio(rows, signal, a, cc)
    });
}

/// The iso frame time (ms) of method `a` at the samples it needs for the value RMSE of the
/// measured row `cc`, interpolated in log-log; `None` outside `a`'s measured range. `ms` picks
/// the column: the median or one end of its interval.
fn frame_at_equal_error(
    rows: &[Row],
    signal: &str,
    a: &Method,
    cc: &Row,
    ms: fn(&Row) -> f64,
) -> Option<f64> {
    let need = samples_for(rows, signal, a, |r| r.rmse, cc.rmse)?;
    let ser = series(rows, signal, a);
    let xs: Vec<f64> = ser.iter().map(|r| r.samples as f64).collect();
    let ys: Vec<f64> = ser.iter().map(|r| ms(r)).collect();
    loglog_at(&xs, &ys, need)
}

/// The iso frame ratio of `a` at `cc`'s value RMSE to `cc`'s frame, with an interval:
/// `0.93 (0.88–0.97)`. The interval divides the ends of the two frames' intervals crosswise
/// (`a`'s low end by `cc`'s high end, and the other way round), so it holds at least the
/// coverage the two intervals hold together.
fn frame_ratio(rows: &[Row], signal: &str, a: &Method, cc: &Row) -> Option<String> {
    let f = |ms| frame_at_equal_error(rows, signal, a, cc, ms);
    let (mid, lo, hi) = (f(|r| r.iso_ms)?, f(|r| r.iso_ms_lo)?, f(|r| r.iso_ms_hi)?);
    Some(format!(
        "{:.2} ({:.2}–{:.2})",
        mid / cc.iso_ms,
        lo / cc.iso_ms_hi,
        hi / cc.iso_ms_lo
    ))
}

/// A table of [`equal_quality_pairs`] against the CC counts: `cell(method, CC row)` per pair
/// and count, – where it is `None`.
fn pair_table(
    s: &mut String,
    rows: &[Row],
    signal: &str,
    title: &str,
    cell: impl Fn(&Method, &Row) -> Option<String>,
) {
    let counts = counts_of(rows);
    let _ = write!(s, "| {title} | ");
    for n in &counts {
        let _ = write!(s, "CC at {} | ", count_label(*n as f64));
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "|---|{}", "---|".repeat(counts.len()));
    for (a, b) in &equal_quality_pairs() {
        let base = series(rows, signal, b);
        if base.is_empty() || series(rows, signal, a).is_empty() {
            continue;
        }
        let _ = write!(s, "| {} vs {} | ", a.label(), b.label());
        for n in &counts {
            let text = base
                .iter()
                .find(|r| r.target_samples == *n)
                .and_then(|r| cell(a, r))
                .unwrap_or_else(|| "–".into());
            let _ = write!(s, "{text} | ");
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s);
}

/// A frame time and its interval: `12.3 (11.9–12.8)`, or the time alone when the interval is
/// one frame.
fn span_ms(ms: f64, lo: f64, hi: f64) -> String {
    if lo == hi {
        format!("{ms:.1}")
    } else {
        format!("{ms:.1} ({lo:.1}–{hi:.1})")
    }
}

/// The counted frame costs ([`super::counted`]): per method, instructions and simulated cache
/// misses per reconstructed sample, iso and DVR, beside the timed iso frame at that count.
fn counted(s: &mut String, study: &Study) {
    let (count, size) = study.config.counted;
    let _ = writeln!(
        s,
        "## Counted frame costs (Marschner–Lobb, {}, {size}×{size})\n",
        count_label(count as f64)
    );
    if let Some(why) = &study.counted_skipped {
        let _ = writeln!(s, "Not counted: {why}.\n");
        return;
    }
    let _ = writeln!(
        s,
        "Deterministic costs beside the times: one frame of each method at {size}×{size} on one \
         thread, counted by valgrind's callgrind inside the tile loop only (loading, prefilter \
         solves and frame set-up left out), per reconstructed sample: instructions, and misses \
         of a fixed simulated cache (first level 32 KiB 8-way for data, last level 8 MiB \
         16-way; 64-byte lines), so two runs of the study, on any machine, agree on these \
         columns to the count. The second of two frames is counted (warm caches). `Ir ×` is \
         the instructions per sample as a multiple of CC trilinear's.\n"
    );
    let _ = writeln!(
        s,
        "| method | iso Ir/sample | Ir × | iso D1 misses/sample | iso LL misses/sample | DVR Ir/sample | Ir × | DVR D1 misses/sample | DVR LL misses/sample | iso ms ({}, {}×{}) |",
        count_label(count as f64),
        study.config.size,
        study.config.size
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    let at: Vec<&Row> = study
        .rows
        .iter()
        .filter(|r| r.signal == "ml" && r.target_samples == count && r.iso_instructions.is_some())
        .collect();
    let base = at
        .iter()
        .find(|r| r.lattice == crate::lattice::Lattice::Cc && r.filter == "trilinear");
    let f = |v: Option<f64>| opt(v, |v| format!("{v:.1}"));
    // Misses are often far below one per sample: three significant digits.
    let f3 = |v: Option<f64>| opt(v, |v| format!("{v:.3}"));
    let f3 = |v: Option<f64>| match v {
        Some(x) if x != 0.0 && x.abs() < 0.01 => format!("{x:.2e}"),
        _ => f3(v),
    };
    let times =
        |v: Option<f64>, b: Option<f64>| opt(v.zip(b).map(|(v, b)| v / b), |x| format!("{x:.2}"));
    for r in &at {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.method,
            f(r.iso_instructions),
            times(r.iso_instructions, base.and_then(|b| b.iso_instructions)),
            f3(r.iso_d1_misses),
            f3(r.iso_ll_misses),
            f(r.dvr_instructions),
            times(r.dvr_instructions, base.and_then(|b| b.dvr_instructions)),
            f3(r.dvr_d1_misses),
            f3(r.dvr_ll_misses),
            span_ms(r.iso_ms, r.iso_ms_lo, r.iso_ms_hi),
        );
    }
    let _ = writeln!(s);
}

/// Every measurement of one signal.
fn table(s: &mut String, rows: &[Row], signal: &str) {
    let _ = writeln!(s, "## Error against cost ({})\n", signal_title(signal));
    let _ = writeln!(
        s,
        "★: on the Pareto front of (ns per value, RMSE) over all methods and counts of this \
         signal. The analytic rows are the ground truth: their value error is f32 rounding, and \
         their image error compares two renders of the same plan (the renderer's determinism).\n"
    );
    let _ = writeln!(
        s,
        "| method | samples | memory | RMSE | max error | gradient angle | gradient magnitude | ns/value | ns/gradient | iso PSNR | DVR PSNR | iso ms | DVR ms | |"
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let sig: Vec<&Row> = rows.iter().filter(|r| r.signal == signal).collect();
    let pts: Vec<(f64, f64)> = sig
        .iter()
        .map(|r| {
            if r.filter == "analytic" {
                (f64::INFINITY, f64::INFINITY)
            } else {
                (r.ns_per_sample, r.rmse)
            }
        })
        .collect();
    let front = pareto_front(&pts);
    let mut ms = methods_of(rows);
    for l in crate::lattice::Lattice::ALL {
        ms.push(Method::new(l, FilterKind::Analytic));
    }
    for m in ms {
        for r in sig.iter().filter(|r| r.method() == m) {
            let i = sig
                .iter()
                .position(|q| std::ptr::eq(*q, *r))
                .expect("in sig");
            let _ = writeln!(
                s,
                "| {} | {} | {:.1} MiB | {:.3e} | {:.3e} | {:.2}° | {:.4} | {:.2} | {:.2} | {:.1} dB | {:.1} dB | {} | {} | {} |",
                r.method,
                count_label(r.samples as f64),
                r.memory_bytes as f64 / (1 << 20) as f64,
                r.rmse,
                r.max_error,
                r.gradient_angle_rms_deg,
                r.gradient_magnitude_rel,
                r.ns_per_sample,
                r.ns_per_gradient,
                r.iso_psnr_db,
                r.dvr_psnr_db,
                span_ms(r.iso_ms, r.iso_ms_lo, r.iso_ms_hi),
                span_ms(r.dvr_ms, r.dvr_ms_lo, r.dvr_ms_hi),
                if front.contains(&i) { "★" } else { "" }
            );
        }
    }
    let _ = writeln!(s);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Lattice;

    #[test]
    fn equal_quality_pairs_come_from_the_table_orders() {
        let pairs: Vec<(String, String)> = equal_quality_pairs()
            .iter()
            .map(|(a, b)| (a.label(), b.label()))
            .collect();
        // Every BCC and FCC filter from samples has a CC partner of its order, highest first.
        let n: usize = [Lattice::Bcc, Lattice::Fcc]
            .into_iter()
            .map(|l| FilterKind::on_lattice(l).count())
            .sum();
        assert_eq!(pairs.len(), n);
        assert_eq!(
            pairs[0],
            (
                "BCC quintic box spline".into(),
                "CC tricubic B-spline".into()
            )
        );
        assert!(pairs.contains(&(
            "FCC six-direction box spline".into(),
            "CC triquadratic B-spline".into()
        )));
        assert_eq!(
            pairs.last().unwrap(),
            &("FCC nearest".to_string(), "CC nearest".to_string())
        );
        let orders: Vec<u32> = equal_quality_pairs()
            .iter()
            .map(|(a, b)| {
                assert_eq!(a.filter.order(), b.filter.order());
                a.filter.order()
            })
            .collect();
        assert!(orders.windows(2).all(|w| w[0] >= w[1]), "{orders:?}");
    }

    #[test]
    fn levels_are_half_decades_inside_the_range() {
        let l = levels([0.05, 0.0004].into_iter());
        let want = [0.03, 0.01, 0.003, 0.001];
        assert_eq!(l.len(), want.len(), "{l:?}");
        for (a, b) in l.iter().zip(want) {
            assert!((a / b - 1.0).abs() < 1e-12, "{l:?}");
        }
        assert!(levels(std::iter::empty()).is_empty());
    }
}
