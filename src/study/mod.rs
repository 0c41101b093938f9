//! `bravais study`: what accuracy costs in time, for every lattice and filter, measured on this
//! machine by one command.
//!
//! For each signal (Marschner–Lobb, the sphere), each sample count of the study (equal-density
//! rule: every lattice gets about the same number of samples over `[−1, 1]³`,
//! [`synth::cube_geometry`]) and each lattice, one volume is sampled; on it every filter of the
//! lattice is measured:
//!
//! * **value error** against the exact signal at random points of `[−0.9, 0.9]³` (RMSE and max,
//!   the protocol of [`crate::accuracy`]), through the 8-lane SIMD kernels the renderer uses;
//! * **gradient error** at the same points, for the gradient the renderer shades with (the
//!   filter's analytic derivative; central differences for nearest neighbour, whose derivative
//!   is zero): RMS angle to the exact gradient in degrees, and the relative RMS magnitude error
//!   `√(Σ(|g| − |g*|)² / Σ|g*|²)`, over the points where `|g*|` is at least 1 % of its RMS
//!   (the angle is undefined where the exact gradient vanishes) — [`measure`];
//! * **cost**: ns per value and per gradient on one thread (best of 7 round-robin passes), on
//!   the 8-sample packets of the study's own camera rays ([`profile::camera_packets`], the
//!   renderer's access pattern), and the bytes the volume occupies;
//! * **image error**: a shaded isosurface and a shaded DVR render of one view, compared with the
//!   same view rendered with the `analytic` filter on the same volume geometry and step (so only
//!   the reconstruction differs): RMSE and PSNR of the 8-bit sRGB images, and ms per frame on
//!   all cores (best of three renders).
//!
//! [`report`] turns the rows into `study.md` and `study.csv`, [`plots`] into charts, and
//! [`grid`] into the side-by-side image grid with error heatmaps.
//!
//! Layers, each using only those above it in this list:
//!
//! * data: [`config`], [`method`], [`error`], [`names`], [`files`], [`fit`],
//!   [`grid_images`], [`results`] (rows, the finished study, the queries over rows);
//! * measurements: [`measure`] (value and gradient errors), [`renders`] (image errors, frame
//!   times);
//! * drawing: [`draw`] (font, plotters buffers, PNG);
//! * outputs, independent of each other: [`report`], [`plots`], [`grid`];
//! * this module: runs the measurements and calls the writers.
//!
//! [`profile::camera_packets`]: crate::profile::camera_packets

pub mod config;
pub mod draw;
pub mod error;
pub mod files;
pub mod fit;
pub mod grid;
pub mod grid_images;
pub mod measure;
pub mod method;
pub mod names;
pub mod plots;
pub mod renders;
pub mod replot;
pub mod report;
pub mod results;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use config::Config;
pub use error::StudyError;
pub use method::Method;
pub use renders::psnr_bound;
pub use results::{Row, Study};

use crate::lattice::Lattice;
use crate::profile::Probe;
use crate::recon::FilterKind;
use crate::recon::build::{Inputs, dispatch};
use crate::scene;
use crate::volume::Layout;
use crate::volume::synth::{self, Signal};
use files::Chart;
use grid_images::GridImages;
use renders::{Score, render_mode};

/// Timed passes over the camera packets per method (round-robin over a lattice's methods).
const COST_PASSES: usize = 7;

/// Progress reports: a message and the work done since the last report, in the units of
/// [`work_total`].
pub type OnProgress<'a> = &'a mut dyn FnMut(&str, u64);

/// The work of a study in progress units: renders dominate, and a frame's cost grows with the
/// steps per ray, `∝ N^(1/3)`.
pub fn work_total(config: &Config) -> u64 {
    let per_count: u64 = Lattice::ALL
        .into_iter()
        .map(|l| 1 + Method::all().iter().filter(|m| m.lattice == l).count() as u64)
        .sum();
    config
        .counts
        .iter()
        .map(|&n| per_count * work_unit(n))
        .sum::<u64>()
        * config.signals.len() as u64
}

fn work_unit(samples: usize) -> u64 {
    (samples as f64).cbrt().round().max(1.0) as u64
}

/// Runs the study (progress through `on`).
pub fn run(config: &Config, on: OnProgress<'_>) -> Study {
    let t0 = Instant::now();
    let iso_scene = renders::scene("iso", config.size);
    let dvr_scene = renders::scene("dvr", config.size);
    let points = crate::accuracy::probe_points(config.points, config.seed);
    let mut rows = Vec::new();
    let mut grid = GridImages::default();
    for &sname in &config.signals {
        let signal = Signal::parse(sname).expect("the study's signals exist");
        let exact = measure::Exact::at(signal, &points);
        for &count in &config.counts {
            for lattice in Lattice::ALL {
                let methods: Vec<Method> = Method::all()
                    .into_iter()
                    .filter(|m| m.lattice == lattice)
                    .collect();
                let vol = synth::sample_cube(signal, lattice, count, Layout::default_for(lattice))
                    .expect("synthetic cube geometry is always valid");
                let vol = match scene::default_bricks(&vol) {
                    1 => vol,
                    b => vol.with_bricks(b),
                };
                let unit = work_unit(count) / 2;
                let iso = render_mode(
                    &iso_scene,
                    (vol, Vec::new()),
                    signal,
                    &methods,
                    Some(config.packets),
                    on,
                    unit,
                );
                let dvr = render_mode(&dvr_scene, iso.volume, signal, &methods, None, on, unit);
                // The cost probe follows the iso view's rays.
                let packets = iso.packets;
                // The coefficients each prefilter solved once, for the renders, serve the cost
                // and error probes too.
                let (vol, solved) = dvr.volume;
                let inputs_of = |m: &Method| Inputs {
                    volume: &vol,
                    signal: Some(signal),
                    gradients: None,
                    records: None,
                    coefficients: m
                        .filter
                        .def()
                        .prefilter
                        .and_then(|p| solved.iter().find(|c| c.prefilter == p))
                        .map(|c| &c.volume),
                };
                let mut all: Vec<(Method, Score, Score)> = methods
                    .iter()
                    .zip(iso.per_method.iter().zip(&dvr.per_method))
                    .map(|(m, (i, d))| (*m, *i, *d))
                    .collect();
                all.push((
                    Method::new(lattice, FilterKind::Analytic),
                    iso.analytic,
                    dvr.analytic,
                ));
                // Costs in round-robin passes over the methods, the best pass of each kept: a
                // burst of load on this shared machine then slows every method alike instead
                // of one method's every pass.
                let mut cost = vec![(f64::INFINITY, f64::INFINITY); all.len()];
                for _ in 0..COST_PASSES {
                    for ((m, _, _), c) in all.iter().zip(&mut cost) {
                        let probe = Probe {
                            packets: &packets,
                            passes: 1,
                        };
                        let (v, g) = dispatch(&inputs_of(m), m.filter, m.gradient, probe)
                            .expect("the method exists on its lattice");
                        *c = (c.0.min(v), c.1.min(g));
                    }
                }
                for ((m, (ir, ip, ims), (dr, dp, dms)), (ns_v, ns_g)) in all.into_iter().zip(cost) {
                    let err = dispatch(
                        &inputs_of(&m),
                        m.filter,
                        m.gradient,
                        measure::Errors {
                            points: &points,
                            exact: &exact,
                        },
                    )
                    .expect("the method exists on its lattice");
                    rows.push(Row {
                        signal: signal.name(),
                        lattice,
                        filter: m.filter.name(),
                        method: m.label(),
                        gradient: m.gradient.name(),
                        target_samples: count,
                        samples: vol.sample_count(),
                        spacing: vol.spacing()[0],
                        cc_spacing: vol.cc_equivalent_spacing(),
                        memory_bytes: vol.storage_bytes(),
                        points: points.len(),
                        rmse: err.rmse,
                        max_error: err.max_error,
                        gradient_points: err.gradient_points,
                        gradient_angle_rms_deg: err.angle_rms_deg,
                        gradient_magnitude_rel: err.magnitude_rel,
                        ns_per_sample: ns_v,
                        ns_per_gradient: ns_g,
                        image_size: config.size,
                        iso_rmse: ir,
                        iso_psnr_db: ip,
                        dvr_rmse: dr,
                        dvr_psnr_db: dp,
                        iso_ms: ims,
                        dvr_ms: dms,
                    });
                }
                if signal == Signal::ML && count == config.grid_count {
                    grid.add(
                        lattice, &methods, iso.truth, iso.images, dvr.truth, dvr.images,
                    );
                }
            }
        }
    }
    Study {
        config: config.clone(),
        rows,
        seconds: t0.elapsed().as_secs_f64(),
        grid,
    }
}

/// Creates `dir` when missing and checks that files can be written in it.
pub fn check_output(dir: &Path) -> Result<(), StudyError> {
    let out = |source| StudyError::Output {
        path: dir.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(out)?;
    let probe = dir.join(format!(".bravais-study-{}.check", std::process::id()));
    std::fs::File::create(&probe).map_err(out)?;
    std::fs::remove_file(&probe).map_err(out)
}

/// Writes `study.md`, `study.csv`, the plots and the image grid into `dir` (created when
/// missing). Returns the paths written.
pub fn write(study: &Study, dir: &Path, command: &str) -> Result<Vec<PathBuf>, StudyError> {
    let out = |path: &Path, source| StudyError::Output {
        path: path.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(|e| out(dir, e))?;
    let mut written = Vec::new();
    let csv = dir.join(files::CSV);
    crate::atomic::write(&csv, &report::csv(&study.rows)).map_err(|e| out(&csv, e))?;
    written.push(csv);
    for chart in Chart::ALL {
        let path = dir.join(chart.file());
        plots::draw(chart, &study.rows, &path)?;
        written.push(path);
    }
    if let Some(path) = grid::write(&study.grid, dir, study.config.grid_count)? {
        written.push(path);
    }
    let md = dir.join(files::MARKDOWN);
    let text = report::markdown(study, command);
    crate::atomic::write(&md, text.as_bytes()).map_err(|e| out(&md, e))?;
    written.push(md);
    Ok(written)
}
