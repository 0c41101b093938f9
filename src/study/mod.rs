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

pub mod fit;
pub mod grid;
pub mod measure;
pub mod plots;
pub mod report;

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::compare::{self, Rgb8};
use crate::lattice::Lattice;
use crate::pipeline;
use crate::profile::{self, Probe};
use crate::recon::build::{Inputs, dispatch};
use crate::recon::simd::P8;
use crate::recon::{Derivative, FilterKind, GradientMethod};
use crate::scene::{self, Plan, Scene};
use crate::volume::synth::{self, Signal};
use crate::volume::{Layout, Volume};

/// Timed passes over the camera packets per method (round-robin over a lattice's methods).
const COST_PASSES: usize = 7;

/// What a study measures, and how finely.
#[derive(Clone, Debug, Serialize)]
pub struct Config {
    /// `quick` or `full`.
    pub name: &'static str,
    /// Requested sample counts (every lattice, equal-density rule), ascending.
    pub counts: Vec<usize>,
    /// Signals by name (`ml`, `sphere`).
    pub signals: Vec<&'static str>,
    /// Side of the square renders, pixels.
    pub size: u32,
    /// Random probe points per accuracy measurement.
    pub points: usize,
    /// 8-sample camera-ray packets per cost measurement.
    pub packets: usize,
    /// The sample count whose Marschner–Lobb renders make the image grid.
    pub grid_count: usize,
    /// Seed of the probe points.
    pub seed: u64,
}

impl Config {
    /// The full study: 0.25 M to 32 M samples (doubling), 512×512 renders, 200 000 points.
    pub fn full() -> Config {
        Config {
            name: "full",
            counts: (0..8).map(|i| 250_000usize << i).collect(),
            signals: vec!["ml", "sphere"],
            size: 512,
            points: 200_000,
            packets: 100_000,
            grid_count: 2_000_000,
            seed: 1,
        }
    }

    /// The quick study for CI: 0.5 M to 32 M samples (×4), 128×128 renders, 20 000 points.
    ///
    /// The densest counts stay high: Catmull-Rom's measured order on Marschner–Lobb is still
    /// above 3 at a few million samples (its `h⁴` term is large for a signal of frequency 6), so
    /// a fit over sparse counts would not show its asymptotic order.
    pub fn quick() -> Config {
        Config {
            name: "quick",
            counts: vec![500_000, 2_000_000, 8_000_000, 32_000_000],
            signals: vec!["ml", "sphere"],
            size: 128,
            points: 20_000,
            packets: 20_000,
            grid_count: 2_000_000,
            seed: 1,
        }
    }
}

/// One reconstruction method of the study: a filter on a lattice, with the gradient the study
/// shades with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Method {
    pub lattice: Lattice,
    pub filter: FilterKind,
    pub gradient: GradientMethod,
}

impl Method {
    /// Every filter on every lattice (without `analytic`, the ground truth), in the order of
    /// [`Lattice::ALL`] and the filter table.
    pub fn all() -> Vec<Method> {
        Lattice::ALL
            .into_iter()
            .flat_map(|lattice| {
                FilterKind::on_lattice(lattice).map(move |filter| Method::new(lattice, filter))
            })
            .collect()
    }

    /// `filter` on `lattice`; a filter whose own derivative is zero (nearest neighbour) shades
    /// with central differences, every other filter with its analytic derivative.
    pub fn new(lattice: Lattice, filter: FilterKind) -> Method {
        let gradient = if filter.def().derivative == Derivative::Zero {
            GradientMethod::Central
        } else {
            GradientMethod::Filter
        };
        Method {
            lattice,
            filter,
            gradient,
        }
    }

    /// A label such as `BCC DC-spline`.
    pub fn label(&self) -> String {
        format!(
            "{} {}",
            self.lattice.to_string().to_uppercase(),
            self.filter.label()
        )
    }
}

/// One measurement: one method on one volume. Every field is a column of `study.csv`.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub signal: &'static str,
    pub lattice: Lattice,
    pub filter: &'static str,
    pub method: String,
    pub gradient: &'static str,
    /// The requested sample count.
    pub target_samples: usize,
    /// Samples actually stored (all cosets).
    pub samples: usize,
    /// Coset spacing `h`.
    pub spacing: f64,
    /// CC-equivalent spacing `h_cc` (cube root of the volume per sample).
    pub cc_spacing: f64,
    /// Bytes of sample storage.
    pub memory_bytes: usize,
    pub points: usize,
    pub rmse: f64,
    pub max_error: f64,
    /// Points whose exact gradient is large enough for an angle (≥ 1 % of its RMS).
    pub gradient_points: usize,
    pub gradient_angle_rms_deg: f64,
    pub gradient_magnitude_rel: f64,
    /// ns per value, 8-lane packets on camera rays, one thread.
    pub ns_per_sample: f64,
    /// ns per gradient, the same packets.
    pub ns_per_gradient: f64,
    pub image_size: u32,
    /// Isosurface render vs the analytic one: RMSE over R, G, B (0..255).
    pub iso_rmse: f64,
    /// `10 log10(255²/MSE)`; identical images get the bound of a one-level difference in one
    /// channel of one pixel (see [`psnr_bound`]), so every value is finite.
    pub iso_psnr_db: f64,
    pub dvr_rmse: f64,
    pub dvr_psnr_db: f64,
    /// Frame time, all cores, best of three renders.
    pub iso_ms: f64,
    pub dvr_ms: f64,
}

impl Row {
    /// The row's method.
    pub fn method(&self) -> Method {
        Method::new(self.lattice, self.filter.parse().expect("a filter name"))
    }
}

/// PSNR of a comparison; for identical images, the PSNR of the smallest possible difference
/// (one level in one channel of one pixel): `10 log10(255² · 3N)`.
pub fn psnr_bound(m: &compare::Metrics) -> f64 {
    m.psnr_db
        .unwrap_or_else(|| 10.0 * (255.0f64 * 255.0 * 3.0 * m.pixels as f64).log10())
}

/// A finished study.
pub struct Study {
    pub config: Config,
    pub rows: Vec<Row>,
    /// Wall time of the whole study, seconds.
    pub seconds: f64,
    /// The image grid's renders, for [`grid`].
    pub grid: grid::GridImages,
}

/// Errors of `bravais study`.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("{}: cannot write the study here: {source} (choose another directory with -o DIR)", path.display())]
    Output {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: cannot draw the plot: {message}", path.display())]
    Plot { path: PathBuf, message: String },
}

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

/// The scene of the study's renders: one view of the cube, shaded, in `mode`.
fn scene(mode: &str, size: u32) -> Scene {
    let text = format!(
        "[render]\nmode = \"{mode}\"\niso = 0.5\nstep = 0.5\nsize = [{size}, {size}]\n\
         [camera]\nazimuth = 30.0\nelevation = 30.0\ndistance = 2.3\nfov = 40.0\n\
         [lighting]\nshading = \"phong\"\n"
    );
    Scene::parse(&text).expect("the study's scene is valid")
}

/// An image's RMSE and PSNR against the ground truth, and the frame's ms.
type Score = (f64, f64, f64);

/// One mode's renders on one volume: the analytic ground truth, then every method.
struct ModeResult {
    /// Per method (in order): image RMSE, PSNR, ms per frame.
    per_method: Vec<Score>,
    /// The analytic row: re-render vs ground truth, and its ms.
    analytic: Score,
    truth: Rgb8,
    images: Vec<Rgb8>,
    /// Camera-ray packets of this view, when asked for.
    packets: Vec<P8>,
    volume: Volume,
}

fn render_mode(
    scene: &Scene,
    volume: Volume,
    signal: Signal,
    methods: &[Method],
    packets: Option<usize>,
    on: OnProgress<'_>,
    unit: u64,
) -> ModeResult {
    let mut plan: Plan = scene
        .plan_volume(volume, Some(signal))
        .expect("the study's scene plans on every lattice");
    let rgb = |plan: &Plan| {
        let f = pipeline::render_plan(plan);
        let img = Rgb8 {
            width: f.image.width,
            height: f.image.height,
            data: f.image.to_srgb8(),
        };
        (img, f.ms)
    };
    // Three renders: the first image, the fastest time, and the second image.
    let timed = |plan: &Plan| {
        let (img, ms1) = rgb(plan);
        let (again, ms2) = rgb(plan);
        let (_, ms3) = rgb(plan);
        (img, ms1.min(ms2).min(ms3), again)
    };
    let cmp = |a: &Rgb8, b: &Rgb8| {
        let m = compare::compare(a, Path::new("study"), b, Path::new("study"), 0)
            .expect("the study's renders share one size");
        (m.rmse, psnr_bound(&m))
    };
    plan.set_filter(FilterKind::Analytic, GradientMethod::Filter)
        .expect("analytic exists on every lattice");
    // The analytic row compares the second render with the first: the renderer's determinism.
    let (truth, ms_a, again) = timed(&plan);
    let (ra, pa) = cmp(&again, &truth);
    let packets = packets.map(|n| profile::camera_packets(&plan.domain, &plan.settings, n));
    on("analytic", unit);
    let mut per_method = Vec::new();
    let mut images = Vec::new();
    for m in methods {
        plan.set_filter(m.filter, m.gradient)
            .expect("the method exists on its lattice");
        let (img, ms, _) = timed(&plan);
        let (r, p) = cmp(&img, &truth);
        per_method.push((r, p, ms));
        images.push(img);
        on(&m.label(), unit);
    }
    ModeResult {
        per_method,
        analytic: (ra, pa, ms_a),
        truth,
        images,
        packets: packets.unwrap_or_default(),
        volume: plan.volume,
    }
}

/// Runs the study (progress through `on`).
pub fn run(config: &Config, on: OnProgress<'_>) -> Study {
    let t0 = Instant::now();
    let iso_scene = scene("iso", config.size);
    let dvr_scene = scene("dvr", config.size);
    let points = crate::accuracy::probe_points(config.points, config.seed);
    let mut rows = Vec::new();
    let mut grid = grid::GridImages::default();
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
                    vol,
                    signal,
                    &methods,
                    Some(config.packets),
                    on,
                    unit,
                );
                let dvr = render_mode(&dvr_scene, iso.volume, signal, &methods, None, on, unit);
                // The cost probe follows the iso view's rays.
                let packets = iso.packets;
                let vol = dvr.volume;
                let inputs = Inputs {
                    volume: &vol,
                    signal: Some(signal),
                    gradients: None,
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
                        let (v, g) = dispatch(&inputs, m.filter, m.gradient, probe)
                            .expect("the method exists on its lattice");
                        *c = (c.0.min(v), c.1.min(g));
                    }
                }
                for ((m, (ir, ip, ims), (dr, dp, dms)), (ns_v, ns_g)) in all.into_iter().zip(cost) {
                    let err = dispatch(
                        &inputs,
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
    let csv = dir.join("study.csv");
    crate::atomic::write(&csv, &report::csv(&study.rows)).map_err(|e| out(&csv, e))?;
    written.push(csv);
    for (name, draw) in plots::ALL {
        let path = dir.join(name);
        draw(&study.rows, &path)?;
        written.push(path);
    }
    if let Some(path) = study.grid.write(dir, study.config.grid_count)? {
        written.push(path);
    }
    let md = dir.join("study.md");
    let text = report::markdown(study, command);
    crate::atomic::write(&md, text.as_bytes()).map_err(|e| out(&md, e))?;
    written.push(md);
    Ok(written)
}
