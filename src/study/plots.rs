//! The study's charts ([`Chart`]), drawn with plotters into an RGB buffer and written as PNG
//! (text in the embedded font of [`super::draw`]).

use std::path::Path;

use plotters::prelude::*;

use super::draw::{Area, FONT, fonts, write_png};
use super::error::StudyError;
use super::files::Chart;
use super::fit::{densest_half, pareto_front};
use super::method::Method;
use super::names::signal_title;
use super::results::{Row, counts_of, methods_of, order, series};
use crate::lattice::Lattice;

/// A point of a chart from a row.
type XY = fn(&Row) -> (f64, f64);

/// Draws `chart` of the rows into `path`.
pub fn draw(chart: Chart, rows: &[Row], path: &Path) -> Result<(), StudyError> {
    match chart {
        Chart::ErrorVsCost => error_vs_cost(rows, path),
        Chart::ErrorVsSamples => error_vs_samples(rows, path),
        Chart::ErrorVsFrame => error_vs_frame(rows, path),
        Chart::GradientVsSamples => gradient_vs_samples(rows, path),
    }
}

const W: u32 = 1400;
const H: u32 = 800;

/// A colour per method (the study's 8 methods, then a grey).
fn colour(m: &Method) -> RGBColor {
    let i = Method::all()
        .iter()
        .position(|x| x == m)
        .unwrap_or(usize::MAX);
    const C: [RGBColor; 8] = [
        RGBColor(120, 120, 120),
        RGBColor(31, 119, 180),
        RGBColor(23, 190, 207),
        RGBColor(255, 127, 14),
        RGBColor(214, 39, 40),
        RGBColor(227, 119, 194),
        RGBColor(140, 86, 75),
        RGBColor(44, 160, 44),
    ];
    C.get(i).copied().unwrap_or(RGBColor(0, 0, 0))
}

/// A log-scaled range covering `v` with a little room.
fn log_range(v: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = v
        .filter(|x| *x > 0.0 && x.is_finite())
        .fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    if !(lo.is_finite() && hi > 0.0) {
        return 0.1..10.0;
    }
    let (lo, hi) = if hi / lo < 1.5 {
        (lo / 1.5, hi * 1.5)
    } else {
        (lo, hi)
    };
    lo / 1.25..hi * 1.25
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

type LogChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<LogCoord<f64>, LogCoord<f64>>>;

/// One log-log panel with the given axis ranges and labels.
fn panel<'a, 'b: 'a>(
    area: &'a Area<'b>,
    title: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: &str,
    y_desc: &str,
) -> Result<LogChart<'a, 'b>, String> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 21))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x.log_scale(), y.log_scale())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .x_label_formatter(&|v| short(*v))
        .y_label_formatter(&|v| short(*v))
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(chart)
}

/// A log-axis tick label: only mantissas 1, 2 and 5 are labelled (the others stay grid lines).
fn short(v: f64) -> String {
    if v.is_nan() || v <= 0.0 {
        return String::new();
    }
    let e = v.log10().floor();
    let m = (v / 10f64.powf(e)).round();
    if ![1.0, 2.0, 5.0].contains(&m) || (v / 10f64.powf(e) - m).abs() > 0.01 {
        return String::new();
    }
    let (d, suffix) = match v {
        v if v >= 1e6 => (v / 1e6, "M"),
        v if v >= 1e3 => (v / 1e3, "k"),
        v if v < 0.01 => return format!("{m:.0}e{e:.0}"),
        v => (v, ""),
    };
    let n = format!("{d:.2}");
    format!("{}{suffix}", n.trim_end_matches('0').trim_end_matches('.'))
}

/// Draws one method's curve: a line through its points and a marker per point (circle CC,
/// triangle BCC, cross FCC).
fn curve(
    chart: &mut LogChart<'_, '_>,
    m: &Method,
    pts: &[(f64, f64)],
    label: String,
) -> Result<(), String> {
    let c = colour(m);
    let pts: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .collect();
    chart
        .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
    let style = c.filled();
    match m.lattice {
        Lattice::Cc => chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 5, style)))
            .map(|_| ()),
        Lattice::Bcc => chart
            .draw_series(pts.iter().map(|p| TriangleMarker::new(*p, 7, style)))
            .map(|_| ()),
        Lattice::Fcc => chart
            .draw_series(pts.iter().map(|p| Cross::new(*p, 6, c.stroke_width(3))))
            .map(|_| ()),
    }
    .map_err(|e| e.to_string())
}

fn legend<'a, 'b: 'a>(
    chart: &mut LogChart<'a, 'b>,
    pos: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(pos)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

/// Renders `draw` into a `W×H` buffer and writes it to `path`.
fn chart_png(
    path: &Path,
    draw: impl FnOnce(&Area<'_>) -> Result<(), String>,
) -> Result<(), StudyError> {
    fonts();
    let mut buf = vec![255u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
        draw(&root).map_err(|e| plot_err(path, e))?;
        root.present().map_err(|e| plot_err(path, e))?;
    }
    write_png(path, W, H, &buf)
}

/// A log-log panel of `signal`'s rows, one curve per method through the points `f(row)`,
/// labelled by `label`.
#[allow(clippy::too_many_arguments)]
fn method_panel<'a, 'b: 'a>(
    area: &'a Area<'b>,
    rows: &[Row],
    signal: &str,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    f: XY,
    label: &dyn Fn(&Method) -> String,
) -> Result<LogChart<'a, 'b>, String> {
    let sig: Vec<&Row> = rows
        .iter()
        .filter(|r| r.signal == signal && r.filter != "analytic")
        .collect();
    let x = log_range(sig.iter().map(|r| f(r).0));
    let y = log_range(sig.iter().map(|r| f(r).1));
    let mut chart = panel(area, title, x, y, x_desc, y_desc)?;
    for m in methods_of(rows) {
        let pts: Vec<(f64, f64)> = series(rows, signal, &m).iter().map(|r| f(r)).collect();
        if !pts.is_empty() {
            curve(&mut chart, &m, &pts, label(&m))?;
        }
    }
    Ok(chart)
}

/// Value RMSE against ns per value (Marschner–Lobb), every method at every count, with the
/// Pareto front over all of them.
fn error_vs_cost(rows: &[Row], path: &Path) -> Result<(), StudyError> {
    chart_png(path, |root| {
        let f: XY = |r| (r.ns_per_sample, r.rmse);
        let mut chart = method_panel(
            root,
            rows,
            "ml",
            "Marschner–Lobb: value error against cost (each point one sample count; ─ ─ Pareto front)",
            "ns per value (8-lane SIMD, one thread, camera-ray packets)",
            "value RMSE",
            f,
            &|m| m.label(),
        )?;
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.signal == "ml" && r.filter != "analytic")
            .map(f)
            .collect();
        let front: Vec<(f64, f64)> = pareto_front(&pts).into_iter().map(|i| pts[i]).collect();
        chart
            .draw_series(DashedLineSeries::new(
                front.iter().copied(),
                8,
                6,
                BLACK.stroke_width(2),
            ))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(
                front
                    .iter()
                    .map(|p| Circle::new(*p, 9, BLACK.stroke_width(2))),
            )
            .map_err(|e| e.to_string())?;
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    })
}

/// Value RMSE against sample count on log-log axes, one panel per signal, each method labelled
/// with its measured order (fitted over the densest half of the counts).
fn error_vs_samples(rows: &[Row], path: &Path) -> Result<(), StudyError> {
    let dense = densest_half(&counts_of(rows));
    chart_png(path, |root| {
        let panels = root.split_evenly((1, 2));
        for (area, sg) in panels.iter().zip(["ml", "sphere"]) {
            if !rows.iter().any(|r| r.signal == sg) {
                continue;
            }
            let title = signal_title(sg);
            let mut chart = method_panel(
                area,
                rows,
                sg,
                &format!("{title}: value RMSE (legend: fitted order vs h)"),
                "samples",
                "value RMSE",
                |r| (r.samples as f64, r.rmse),
                &|m| {
                    let k = order(rows, sg, m, &dense).map_or("–".into(), |v| format!("{v:.2}"));
                    format!("{} ({k})", m.label())
                },
            )?;
            legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
        }
        Ok(())
    })
}

/// Image RMSE against ms per frame (Marschner–Lobb): isosurface and DVR panels.
fn error_vs_frame(rows: &[Row], path: &Path) -> Result<(), StudyError> {
    chart_png(path, |root| {
        let panels = root.split_evenly((1, 2));
        let modes: [(&str, XY); 2] = [
            ("isosurface", |r| (r.iso_ms, r.iso_rmse)),
            ("DVR", |r| (r.dvr_ms, r.dvr_rmse)),
        ];
        let size = rows.first().map_or(0, |r| r.image_size);
        for (area, (mode, f)) in panels.iter().zip(modes) {
            let mut chart = method_panel(
                area,
                rows,
                "ml",
                &format!("Marschner–Lobb {mode}, {size}×{size}: image error vs frame time"),
                "ms per frame (all cores)",
                "image RMSE vs analytic (0..255)",
                f,
                &|m| m.label(),
            )?;
            legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    })
}

/// Gradient RMS angle against sample count (Marschner–Lobb).
fn gradient_vs_samples(rows: &[Row], path: &Path) -> Result<(), StudyError> {
    chart_png(path, |root| {
        let mut chart = method_panel(
            root,
            rows,
            "ml",
            "Marschner–Lobb: gradient direction error (nearest: central differences)",
            "samples",
            "RMS angle to the exact gradient, degrees",
            |r| (r.samples as f64, r.gradient_angle_rms_deg),
            &|m| m.label(),
        )?;
        legend(&mut chart, SeriesLabelPosition::LowerLeft)
    })
}
