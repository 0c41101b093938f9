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
//!   the reconstruction differs): RMSE and PSNR of the 8-bit sRGB images;
//! * **frame times**: ms per frame on all cores, every method of every lattice at a count timed
//!   in the same interleaved rounds against a metronome frame, as medians with distribution-free
//!   intervals ([`timing`], [`interval`]);
//! * **counted costs**: instructions and simulated cache misses per sample of a reduced frame,
//!   counted by valgrind's callgrind at one count, when valgrind is present ([`counted`]).
//!
//! [`report`] turns the rows into `study.md` and `study.csv`, [`plots`] into charts, and
//! [`grid`] into the side-by-side image grid with error heatmaps.
//!
//! Layers, each using only those above it in this list:
//!
//! * data: [`config`], [`method`], [`error`], [`names`], [`files`], [`fit`], [`interval`],
//!   [`grid_images`], [`results`] (rows, the finished study, the queries over rows);
//! * measurements: [`measure`] (value and gradient errors), [`renders`] (image errors),
//!   [`timing`] (frame times), [`counted`] (counted costs);
//! * drawing: [`draw`] (font, plotters buffers, PNG);
//! * outputs, independent of each other: [`report`], [`plots`], [`grid`];
//! * this module: runs the measurements and calls the writers.
//!
//! [`profile::camera_packets`]: crate::profile::camera_packets

pub mod config;
pub mod counted;
pub mod draw;
pub mod error;
pub mod files;
pub mod fit;
pub mod grid;
pub mod grid_images;
pub mod interval;
pub mod measure;
pub mod method;
pub mod names;
pub mod plots;
pub mod renders;
pub mod replot;
pub mod report;
pub mod results;
pub mod timing;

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
use crate::recon::prefilter::Coefficients;
use crate::scene::Plan;
use crate::volume::Volume;
use crate::volume::synth::Signal;
use files::Chart;
use grid_images::GridImages;
use interval::Median;
use renders::{ModeImages, render_images};
use timing::{Entry, Metronome};

/// An image's RMSE and PSNR against the ground truth, and the frame's ms.
type Score = (f64, f64, f64);

/// Timed passes over the camera packets per method (round-robin over a lattice's methods).
const COST_PASSES: usize = 7;

/// Progress reports: a message and the work done since the last report, in the units of
/// [`work_total`].
pub type OnProgress<'a> = &'a mut dyn FnMut(&str, u64);

/// The work of a study in progress units: renders dominate, and a frame's cost grows with the
/// steps per ray, `∝ N^(1/3)`. Each method is rendered once for its images and at least
/// `rounds.min` times for its frame times, in each of the two modes.
pub fn work_total(config: &Config) -> u64 {
    let methods = Method::all().len() as u64;
    let per_count = Lattice::ALL.len() as u64 + methods * (1 + config.rounds.min as u64);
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
    let scenes = [
        renders::scene("iso", config.size),
        renders::scene("dvr", config.size),
    ];
    let mut metronome = Metronome::new(&scenes[0], config.grid_count);
    let points = crate::accuracy::probe_points(config.points, config.seed);
    let mut rows = Vec::new();
    // Per row: its frame times in metronome units (iso, DVR), scaled to ms at the end.
    let mut normalised: Vec<Option<[Median; 2]>> = Vec::new();
    let mut grid = GridImages::default();
    for &sname in &config.signals {
        let signal = Signal::parse(sname).expect("the study's signals exist");
        let exact = measure::Exact::at(signal, &points);
        for &count in &config.counts {
            let unit = work_unit(count) / 2;
            let methods: Vec<Vec<Method>> = Lattice::ALL
                .into_iter()
                .map(|l| {
                    Method::all()
                        .into_iter()
                        .filter(|m| m.lattice == l)
                        .collect()
                })
                .collect();
            let mut parts: Vec<(Volume, Vec<Coefficients>)> = Lattice::ALL
                .into_iter()
                .map(|l| (renders::volume(signal, l, count), Vec::new()))
                .collect();
            // Every method of every lattice at this count is timed in the same rounds.
            let entries: Vec<Entry> = methods
                .iter()
                .enumerate()
                .flat_map(|(p, ms)| ms.iter().map(move |m| (p, *m)))
                .collect();
            let mut images: Vec<Vec<ModeImages>> =
                Lattice::ALL.iter().map(|_| Vec::new()).collect();
            let mut times = Vec::new();
            for (mode, scene) in scenes.iter().enumerate() {
                let mut plans: Vec<Plan> = parts
                    .into_iter()
                    .map(|p| renders::plan(scene, p, signal))
                    .collect();
                for (l, plan) in plans.iter_mut().enumerate() {
                    // The cost probe follows the iso view's rays.
                    let packets = (mode == 0).then_some(config.packets);
                    images[l].push(render_images(plan, &methods[l], packets, on, unit));
                }
                times.push(timing::interleaved(
                    &mut plans,
                    &entries,
                    &mut metronome,
                    config.rounds,
                    on,
                    unit,
                ));
                parts = plans.into_iter().map(Plan::into_parts).collect();
            }
            for (l, lattice) in Lattice::ALL.into_iter().enumerate() {
                let [iso, dvr] = [&images[l][0], &images[l][1]];
                // The coefficients each prefilter solved once, for the renders, serve the cost
                // and error probes too.
                let (vol, solved) = &parts[l];
                let inputs_of = |m: &Method| Inputs {
                    volume: vol,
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
                let first = entries.iter().position(|e| e.0 == l).unwrap_or(0);
                let mut all: Vec<(Method, Score, Score, Option<[Median; 2]>)> = methods[l]
                    .iter()
                    .enumerate()
                    .map(|(k, m)| {
                        let t = [&times[0], &times[1]].map(|t| t.per_entry[first + k]);
                        let (i, d) = (iso.per_method[k], dvr.per_method[k]);
                        (*m, (i.0, i.1, 0.0), (d.0, d.1, 0.0), Some(t))
                    })
                    .collect();
                all.push((
                    Method::new(lattice, FilterKind::Analytic),
                    iso.analytic,
                    dvr.analytic,
                    None,
                ));
                // Costs in round-robin passes over the methods, the best pass of each kept: a
                // burst of load on this shared machine then slows every method alike instead
                // of one method's every pass.
                let packets = &iso.packets;
                let mut cost = vec![(f64::INFINITY, f64::INFINITY); all.len()];
                for _ in 0..COST_PASSES {
                    for ((m, _, _, _), c) in all.iter().zip(&mut cost) {
                        let probe = Probe { packets, passes: 1 };
                        let (v, g) = dispatch(&inputs_of(m), m.filter, m.gradient, probe)
                            .expect("the method exists on its lattice");
                        *c = (c.0.min(v), c.1.min(g));
                    }
                }
                for ((m, (ir, ip, ims), (dr, dp, dms), t), (ns_v, ns_g)) in
                    all.into_iter().zip(cost)
                {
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
                        iso_ms_lo: ims,
                        iso_ms_hi: ims,
                        dvr_ms: dms,
                        dvr_ms_lo: dms,
                        dvr_ms_hi: dms,
                        iso_rounds: t.map_or(1, |_| times[0].rounds),
                        dvr_rounds: t.map_or(1, |_| times[1].rounds),
                        iso_instructions: None,
                        iso_d1_misses: None,
                        iso_ll_misses: None,
                        dvr_instructions: None,
                        dvr_d1_misses: None,
                        dvr_ll_misses: None,
                    });
                    normalised.push(t);
                }
                if signal == Signal::ML && count == config.grid_count {
                    let [iso, dvr] = std::mem::take(&mut images[l])
                        .try_into()
                        .unwrap_or_else(|_| unreachable!("two modes"));
                    grid.add(
                        lattice,
                        &methods[l],
                        iso.truth,
                        iso.images,
                        dvr.truth,
                        dvr.images,
                    );
                }
            }
        }
    }
    // Frame times in ms at the metronome's median phase.
    let metronome_ms = metronome.median();
    for (r, t) in rows.iter_mut().zip(normalised) {
        if let Some([i, d]) = t {
            let (i, d) = (i.scaled(metronome_ms), d.scaled(metronome_ms));
            (r.iso_ms, r.iso_ms_lo, r.iso_ms_hi) = (i.median, i.lo, i.hi);
            (r.dvr_ms, r.dvr_ms_lo, r.dvr_ms_hi) = (d.median, d.lo, d.hi);
        }
    }
    let (count, size) = config.counted;
    let counted_skipped = match counted::measure(Signal::ML, count, size) {
        Ok(counts) => {
            for r in rows
                .iter_mut()
                .filter(|r| r.signal == Signal::ML.name() && r.target_samples == count)
            {
                if let Some(c) = counts.iter().find(|c| c.method == r.method()) {
                    r.iso_instructions = Some(c.iso.instructions);
                    r.iso_d1_misses = Some(c.iso.d1_misses);
                    r.iso_ll_misses = Some(c.iso.ll_misses);
                    r.dvr_instructions = Some(c.dvr.instructions);
                    r.dvr_d1_misses = Some(c.dvr.d1_misses);
                    r.dvr_ll_misses = Some(c.dvr.ll_misses);
                }
            }
            None
        }
        Err(why) => Some(why),
    };
    on("counted frames", 0);
    Study {
        config: config.clone(),
        rows,
        seconds: t0.elapsed().as_secs_f64(),
        grid,
        metronome_ms,
        counted_skipped,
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
