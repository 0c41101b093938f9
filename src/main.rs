//! The `bravais` command line: parse, call the library, print. No rendering logic lives here.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use serde_json::json;

use bravais::accuracy;
use bravais::lattice::Lattice;
use bravais::pipeline;
use bravais::recon::FilterKind;
use bravais::scene::Scene;
use bravais::volume::io::{self, LoadOptions};
use bravais::volume::synth::Signal;

#[derive(Parser)]
#[command(
    name = "bravais",
    version,
    about = "Volume raycaster for CC, BCC and FCC lattices"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (or the embedded default: Marschner–Lobb on BCC, DC-spline, shaded iso).
    Render(Box<RenderCmd>),
    /// View a scene or volume interactively in the terminal (keys: `?`).
    View(Box<ViewArgs>),
    /// Measure a filter's error against the exact signal, and its cost per evaluation.
    Accuracy(AccuracyArgs),
    /// Describe a volume file.
    Info(InfoArgs),
    /// Where a scene's frame time goes: per-sample costs, stage shares, skipping, threads.
    Profile(Box<ProfileArgs>),
    /// Compare two PNGs (RMSE, PSNR, max/mean abs difference); exit 1 when beyond --max-abs.
    Compare(CompareArgs),
    /// What accuracy costs in time: every lattice and filter at several sample counts (errors,
    /// costs, renders), written as study.md, study.csv, plots and an image grid.
    Study(StudyArgs),
    /// Resample a volume to another lattice (CC, BCC, FCC) or sample count; writes NRRD.
    Convert(Box<ConvertArgs>),
}

#[derive(Args)]
struct ConvertArgs {
    /// Input volume (any format `bravais info` reads).
    input: PathBuf,
    /// Output NRRD: .nrrd (attached data) or .nhdr (detached, data in NAME.raw[.gz]).
    output: PathBuf,
    /// Target lattice: cc, bcc or fcc (default: the input's).
    #[arg(long)]
    lattice: Option<String>,
    /// Target sample count (default: the equal-quality count, BCC 1/sqrt(2) and FCC 0.77 of
    /// the CC count).
    #[arg(long, conflicts_with = "ratio")]
    samples: Option<usize>,
    /// Target sample count as a multiple of the input's.
    #[arg(long)]
    ratio: Option<f64>,
    /// Reconstruction filter on the input lattice (default: tricubic on CC, dc-spline on
    /// BCC/FCC).
    #[arg(long)]
    filter: Option<String>,
    /// Low-pass before resampling: none, gauss (width from the density change) or gauss:SIGMA
    /// (world units).
    #[arg(long, default_value = "none", value_parser = str::parse::<bravais::prepare::resample::Prefilter>)]
    prefilter: bravais::prepare::resample::Prefilter,
    /// Storage scheme written for BCC/FCC: separate or interleaved.
    #[arg(long)]
    layout: Option<String>,
    /// Voxel type written: u8, i8, u16, i16, u32, i32, f32, f64 (default: the input's;
    /// integers are rounded and clamped).
    #[arg(long, value_name = "T")]
    output_type: Option<String>,
    /// gzip-compress the data.
    #[arg(long)]
    gzip: bool,
    /// Resample the result back to the input's samples and print the round-trip error.
    #[arg(long)]
    report: bool,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    read: ReadArgs,
}

#[derive(Args)]
struct StudyArgs {
    /// The quick study (under a minute: fewer counts, 128x128 renders, fewer points), for CI.
    #[arg(long)]
    quick: bool,
    /// Output directory (created when missing; files in it are replaced).
    #[arg(short, long, default_value = "study")]
    output: PathBuf,
}

#[derive(Args)]
struct RenderCmd {
    #[command(flatten)]
    render: RenderArgs,
    /// Backend: cpu (the reference), gpu (the WGSL twin through wgpu), or both (writes OUT and
    /// OUT-gpu.png and a diff heatmap OUT-diff.png, prints the comparison, exits 1 beyond
    /// --max-abs).
    #[arg(long, default_value = "cpu")]
    backend: String,
    /// With --backend both: the largest per-channel difference (0..255) that still passes.
    #[arg(long, value_name = "T", default_value_t = bravais::compare::DEFAULT_TOLERANCE)]
    max_abs: u8,
}

#[derive(Args)]
struct ViewArgs {
    #[command(flatten)]
    render: RenderArgs,
    /// Graphics: auto (ask the terminal), halfblock, kitty or sixel.
    #[arg(long, default_value = "auto")]
    graphics: String,
    /// Orbit by itself for N frames, then quit and print what it measured (JSON, on stderr).
    #[arg(long, value_name = "N")]
    benchmark: Option<usize>,
}

#[derive(Args)]
struct ProfileArgs {
    #[command(flatten)]
    render: RenderArgs,
    /// Timed frames per thread count (the median is reported).
    #[arg(long, default_value_t = 3)]
    runs: usize,
}

#[derive(Args, Clone)]
struct RenderArgs {
    /// Scene file (TOML), or a volume file (any format `bravais info` reads) to show with the
    /// default scene's settings; without it the embedded default scene renders.
    scene: Option<PathBuf>,
    /// Volume file (NRRD, NIfTI, VTK, MetaImage, .dat, .npy/.npz, or raw with --dims/--type);
    /// replaces the scene's volume.
    #[arg(long)]
    volume: Option<PathBuf>,
    /// Synthetic signal: ml, sphere or ramp; replaces the scene's volume.
    #[arg(long)]
    signal: Option<String>,
    /// Lattice of a synthetic signal: cc, bcc or fcc.
    #[arg(long)]
    lattice: Option<String>,
    /// Approximate sample count of a synthetic signal.
    #[arg(long)]
    samples: Option<usize>,
    /// Storage scheme: separate or interleaved.
    #[arg(long)]
    layout: Option<String>,
    /// Brick edge in samples (power of two up to 64; 1 = linear storage).
    #[arg(long)]
    bricks: Option<usize>,
    /// Filter: nearest, trilinear, tricubic, dc-spline, box-spline, analytic.
    #[arg(long)]
    filter: Option<String>,
    /// Gradient method: filter, central or precomputed.
    #[arg(long)]
    gradient: Option<String>,
    /// Mode: dvr, mip, minip, average or iso.
    #[arg(long)]
    mode: Option<String>,
    /// Isovalue (in the scene's value units).
    #[arg(long)]
    iso: Option<f64>,
    /// Image size, WxH.
    #[arg(long, value_parser = parse_size)]
    size: Option<[u32; 2]>,
    /// Step length as a fraction of the CC-equivalent spacing.
    #[arg(long)]
    step: Option<f32>,
    /// Camera azimuth, degrees.
    #[arg(long, allow_hyphen_values = true)]
    azimuth: Option<f32>,
    /// Camera elevation, degrees.
    #[arg(long, allow_hyphen_values = true)]
    elevation: Option<f32>,
    /// Camera distance in bounding-sphere radii.
    #[arg(long)]
    distance: Option<f32>,
    /// Field of view, degrees.
    #[arg(long)]
    fov: Option<f32>,
    /// Projection: perspective or orthographic.
    #[arg(long)]
    projection: Option<String>,
    /// Image rotation about the view direction, degrees (180: -z up).
    #[arg(long, allow_hyphen_values = true)]
    roll: Option<f32>,
    /// Shading: none or phong.
    #[arg(long)]
    shading: Option<String>,
    /// Jitter ray starts by a hash of the pixel.
    #[arg(long)]
    jitter: bool,
    /// DVR early ray termination opacity (default 0.99; 1 turns it off).
    #[arg(long)]
    termination: Option<f32>,
    /// Turn empty-space skipping off.
    #[arg(long)]
    no_skip: bool,
    /// Render with the scalar reference integrators (one sample at a time).
    #[arg(long)]
    reference: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output PNG.
    #[arg(short, long, default_value = "bravais.png")]
    output: PathBuf,
    /// Print one JSON object with the render's settings and counters.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    read: ReadArgs,
}

#[derive(Args)]
struct AccuracyArgs {
    /// Signal: ml or sphere (ramp too).
    #[arg(long, default_value = "ml")]
    signal: String,
    /// Lattice: cc, bcc or fcc.
    #[arg(long)]
    lattice: String,
    /// Filter.
    #[arg(long)]
    filter: String,
    /// Approximate sample count over [-1,1]^3.
    #[arg(long)]
    samples: usize,
    /// Random probe points in [-0.9,0.9]^3.
    #[arg(long, default_value_t = 200_000)]
    points: usize,
    /// Seed of the probe points.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Time (and measure) the scalar reference instead of the SIMD path.
    #[arg(long)]
    scalar: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct CompareArgs {
    /// Reference PNG.
    a: PathBuf,
    /// PNG to check against it (same size).
    b: PathBuf,
    /// Write a heatmap PNG of each pixel's largest channel difference.
    #[arg(long, value_name = "PNG")]
    diff: Option<PathBuf>,
    /// Tolerance T: the largest per-channel absolute difference (0..255) that still passes.
    #[arg(long, value_name = "T", default_value_t = bravais::compare::DEFAULT_TOLERANCE)]
    max_abs: u8,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct InfoArgs {
    /// Volume file.
    file: PathBuf,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    read: ReadArgs,
}

/// How volume files are read: the memory limit, and headerless raw data.
#[derive(Args, Clone, Debug, Default)]
struct ReadArgs {
    /// Most memory one volume's samples may take (e.g. 4G, 512M); checked against the file's
    /// declared sizes before reading. Default: BRAVAIS_MAX_MEMORY, else half the physical memory.
    #[arg(long, value_name = "BYTES", value_parser = io::parse_bytes)]
    max_memory: Option<u64>,
    /// Headerless raw data: samples per axis, x fastest (e.g. 256,256,128).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple::<usize>)]
    dims: Option<[usize; 3]>,
    /// Headerless raw data: voxel type (u8, i8, u16, i16, u32, i32, f32, f64).
    #[arg(long = "type", value_name = "T", value_parser = parse_elem)]
    elem: Option<io::Elem>,
    /// Headerless raw data: byte order of multi-byte voxels (little or big).
    #[arg(long, value_name = "little|big", value_parser = ["little", "big"])]
    endian: Option<String>,
    /// Headerless raw data: bytes to skip at the start of the file.
    #[arg(long, value_name = "BYTES")]
    offset: Option<u64>,
    /// Headerless raw data: sample spacing per axis (default 1,1,1).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_triple::<f64>)]
    spacing: Option<[f64; 3]>,
    /// NaN and infinite samples: error (the default: refuse the file, naming the first), or
    /// replace them with zero, min or max (of the finite samples) or a number.
    #[arg(long, value_name = "POLICY", value_parser = str::parse::<io::NonFinite>)]
    non_finite: Option<io::NonFinite>,
}

impl ReadArgs {
    /// The reader options these flags ask for; raw-layout flags without `--dims --type` are an
    /// error rather than silently ignored.
    fn options(&self) -> Result<io::ReadOptions, String> {
        let mut o = io::ReadOptions::default();
        if let Some(m) = self.max_memory {
            o.max_bytes = m;
        }
        if let Some(n) = self.non_finite {
            o.non_finite = n;
        }
        o.raw = match (self.dims, self.elem) {
            (Some(dims), Some(elem)) => Some(io::RawSpec {
                dims,
                elem,
                big_endian: self.endian.as_deref() == Some("big"),
                offset: self.offset.unwrap_or(0),
                spacing: self.spacing.unwrap_or([1.0; 3]),
            }),
            (None, None) => {
                if self.endian.is_some() || self.offset.is_some() || self.spacing.is_some() {
                    return Err("--endian, --offset and --spacing describe headerless raw data; give --dims X,Y,Z and --type T with them".into());
                }
                None
            }
            _ => {
                return Err("headerless raw data needs both --dims X,Y,Z and --type T".into());
            }
        };
        Ok(o)
    }
}

fn parse_triple<T: std::str::FromStr>(s: &str) -> Result<[T; 3], String> {
    let v: Vec<T> = s
        .split(',')
        .map(|p| p.trim().parse::<T>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' must be three comma-separated numbers, e.g. 256,256,128"))?;
    <[T; 3]>::try_from(v).map_err(|_| format!("'{s}' must be exactly three numbers X,Y,Z"))
}

fn parse_elem(s: &str) -> Result<io::Elem, String> {
    io::Elem::parse(s).ok_or_else(|| {
        format!("unknown voxel type '{s}' (expected u8, i8, u16, i16, u32, i32, f32 or f64)")
    })
}

fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size '{s}' must be WxH, e.g. 512x512"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("size '{s}' must be WxH with positive integers"))
    };
    Ok([p(w)?, p(h)?])
}

type CliResult<T> = Result<T, Box<dyn std::error::Error>>;

/// bravais is built for x86-64-v3 (AVX2 + FMA, `.cargo/config.toml`); say so instead of dying on
/// an illegal instruction on an older CPU.
fn check_cpu() -> Result<(), String> {
    #[cfg(target_arch = "x86_64")]
    if !(std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")) {
        return Err(
            "this CPU lacks AVX2/FMA, which this build of bravais requires (x86-64-v3); \
             rebuild with RUSTFLAGS=\"-C target-cpu=native\" cargo build --release"
                .into(),
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    if let Err(e) = check_cpu() {
        eprintln!("bravais: error: {e}");
        return ExitCode::from(2);
    }
    let cli = Cli::parse();
    // Ctrl-C removes half-written outputs (the viewer restores the terminal itself).
    if !matches!(cli.command, Command::View(_))
        && let Err(e) = bravais::atomic::clean_up_on_interrupt()
    {
        eprintln!("bravais: error: cannot install the interrupt handler: {e}");
        return ExitCode::from(2);
    }
    let r = match cli.command {
        Command::Render(a) => match render(*a) {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
        Command::View(a) => view(*a),
        Command::Accuracy(a) => accuracy_cmd(a),
        Command::Info(a) => info(a),
        Command::Profile(a) => profile_cmd(*a),
        Command::Study(a) => study_cmd(a),
        Command::Convert(a) => convert_cmd(*a),
        Command::Compare(a) => match compare_cmd(a) {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bravais: error: {e}");
            ExitCode::from(2)
        }
    }
}

fn view(a: ViewArgs) -> CliResult<()> {
    use std::io::IsTerminal;
    let graphics: bravais::tui::graphics::Choice = a.graphics.parse()?;
    if a.benchmark == Some(0) || a.benchmark.is_some_and(|n| n > 1_000_000) {
        return Err("--benchmark takes a frame count from 1 to 1000000".into());
    }
    // Refuse before loading anything when there is no terminal to draw on.
    if !std::io::stdout().is_terminal() {
        return Err(bravais::tui::ViewError::NotATerminal.into());
    }
    let scene = build_scene(&a.render)?;
    let plan = scene.plan()?;
    let opts = bravais::tui::Options {
        graphics,
        benchmark: a.benchmark,
    };
    if let Some(report) = bravais::tui::run(plan, opts)? {
        eprintln!("{}", serde_json::to_string(&report)?);
    }
    Ok(())
}

fn render(a: RenderCmd) -> CliResult<ExitCode> {
    let (cpu, gpu) = match a.backend.as_str() {
        "cpu" => (true, false),
        "gpu" => (false, true),
        "both" => (true, true),
        b => return Err(format!("unknown backend '{b}'; use cpu, gpu or both").into()),
    };
    let scene = build_scene(&a.render)?;
    render_scene(scene, &a.render, cpu, gpu, a.max_abs)
}

/// Prints the plan's warnings on stderr.
fn warn(plan: &bravais::scene::Plan) {
    for w in &plan.warnings {
        eprintln!("bravais: warning: {w}");
    }
}

/// `path` with `-suffix` before its extension (`out.png` → `out-gpu.png`).
fn with_suffix(path: &std::path::Path, suffix: &str) -> PathBuf {
    let stem = path.file_stem().unwrap_or_default().to_string_lossy();
    let ext = path
        .extension()
        .map_or(String::new(), |e| format!(".{}", e.to_string_lossy()));
    path.with_file_name(format!("{stem}-{suffix}{ext}"))
}

/// The scene file (or the default) with the command line's overrides applied.
fn build_scene(a: &RenderArgs) -> CliResult<Scene> {
    let mut a = a.clone();
    // A positional volume file is `--volume` on the default scene.
    let raw = a.read.dims.is_some();
    if let Some(p) = a
        .scene
        .take_if(|p| raw || io::Format::from_path(p).is_some())
    {
        if a.volume.is_some() {
            return Err(format!(
                "{} is a volume file; give it or --volume, not both",
                p.display()
            )
            .into());
        }
        a.volume = Some(p);
    }
    let mut scene = match &a.scene {
        Some(p) => Scene::read(p)?,
        None => Scene::default_scene(),
    };
    if a.volume.is_some() && a.signal.is_some() {
        return Err("give either --volume or --signal, not both".into());
    }
    if let Some(v) = a.volume {
        scene.volume.path = Some(v);
        scene.volume.signal = None;
        scene.volume.lattice = None;
        scene.volume.samples = None;
    }
    if let Some(s) = a.signal {
        scene.volume.signal = Some(s);
        scene.volume.path = None;
    }
    if a.lattice.is_some() || a.samples.is_some() {
        if scene.volume.path.is_some() {
            return Err(
                "--lattice and --samples apply to synthetic signals; a file brings its own lattice"
                    .into(),
            );
        }
        scene.volume.lattice = a.lattice.or(scene.volume.lattice);
        scene.volume.samples = a.samples.or(scene.volume.samples);
    }
    let r = &mut scene.render;
    macro_rules! set {
        ($dst:expr, $src:expr) => {
            if let Some(v) = $src {
                $dst = Some(v);
            }
        };
    }
    set!(scene.volume.layout, a.layout);
    set!(scene.volume.bricks, a.bricks);
    set!(r.filter, a.filter);
    set!(r.gradient, a.gradient);
    set!(r.mode, a.mode);
    set!(r.iso, a.iso);
    set!(r.size, a.size);
    set!(r.step, a.step);
    if a.jitter {
        r.jitter = Some(true);
    }
    set!(r.termination, a.termination);
    if a.no_skip {
        r.skip = Some(false);
    }
    if a.reference {
        r.reference = Some(true);
    }
    let c = &mut scene.camera;
    set!(c.azimuth, a.azimuth);
    set!(c.elevation, a.elevation);
    set!(c.distance, a.distance);
    set!(c.fov, a.fov);
    set!(c.projection, a.projection);
    set!(c.roll, a.roll);
    set!(scene.lighting.shading, a.shading);
    scene.read = a.read.options()?;
    if a.read.non_finite.is_some() {
        // The command line wins over the scene's `volume.non_finite`.
        scene.volume.non_finite = None;
    }
    Ok(scene)
}

fn render_scene(
    scene: Scene,
    a: &RenderArgs,
    on_cpu: bool,
    on_gpu: bool,
    max_abs: u8,
) -> CliResult<ExitCode> {
    let threads = a.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start {threads} worker threads: {e}"))?;
    let plan = pool.install(|| scene.plan())?;
    warn(&plan);
    // Open the GPU before anything is written, so that a missing adapter leaves no output.
    let gpu = on_gpu.then(bravais::gpu::Gpu::new).transpose()?;
    let write = |image: &bravais::render::Framebuffer, path: &std::path::Path| {
        image
            .write_png(path)
            .map_err(|e| format!("{}: cannot write PNG: {e}", path.display()))
    };
    let frame = on_cpu.then(|| pool.install(|| pipeline::render_plan(&plan)));
    let gpu_out = if on_cpu {
        with_suffix(&a.output, "gpu")
    } else {
        a.output.clone()
    };
    let gpu_frame = match &gpu {
        Some(g) => Some(g.render(&plan)?),
        None => None,
    };
    if let Some(f) = &frame {
        write(&f.image, &a.output)?;
    }
    if let Some(f) = &gpu_frame {
        write(&f.image, &gpu_out)?;
    }
    let diff_out = with_suffix(&a.output, "diff");
    let report = if on_cpu && on_gpu {
        Some(bravais::compare::compare_files(
            &a.output,
            &gpu_out,
            max_abs,
            Some(&diff_out),
        )?)
    } else {
        None
    };
    let s = &plan.settings;
    let stats = frame.as_ref().map(|f| f.stats).unwrap_or_default();
    if a.json {
        let mut v = json!({
            "backend": match (on_cpu, on_gpu) { (true, true) => "both", (false, true) => "gpu", _ => "cpu" },
            "width": s.width,
            "height": s.height,
            "lattice": plan.volume.lattice(),
            "filter": plan.filter.name(),
            "gradient": plan.gradient.name(),
            "mode": s.mode.name(),
            "layout": plan.volume.layout(),
            "bricks": plan.volume.brick(),
            "volume_samples": plan.volume.sample_count(),
            "step": s.step,
            "effects": plan.effects,
            "output": if on_cpu { &a.output } else { &gpu_out },
        });
        if let Some(f) = &frame {
            v["ms"] = json!(f.ms);
            v["threads"] = json!(pool.current_num_threads());
            v["rays"] = json!(stats.rays);
            v["samples"] = json!(stats.samples);
            v["gradient_evals"] = json!(stats.gradient_evals);
            v["early_terminated_rays"] = json!(stats.early_terminated);
            v["skipped_samples"] = json!(stats.skipped_samples);
            v["iso_hits"] = json!(stats.iso_hits);
        }
        if let (Some(g), Some(f)) = (&gpu, &gpu_frame) {
            v["adapter"] = json!(g.adapter);
            v["gpu_ms"] = json!(f.ms);
            v["gpu_output"] = json!(gpu_out);
        }
        if let Some(r) = &report {
            v["diff"] = json!(diff_out);
            v["comparison"] = serde_json::to_value(&r.metrics)?;
        }
        println!("{v}");
    } else {
        let what = format!(
            "{}x{} {} {} on {}",
            s.width,
            s.height,
            s.mode.name(),
            plan.filter,
            plan.volume.lattice()
        );
        if let Some(f) = &frame {
            println!(
                "{}: {what} in {:.1} ms on the CPU ({} rays, {} samples, {} gradients)",
                a.output.display(),
                f.ms,
                stats.rays,
                stats.samples,
                stats.gradient_evals
            );
        }
        if let (Some(g), Some(f)) = (&gpu, &gpu_frame) {
            println!(
                "{}: {what} in {:.1} ms on {}",
                gpu_out.display(),
                f.ms,
                g.adapter
            );
        }
        if let Some(r) = &report {
            println!(
                "cpu vs gpu: {} (heatmap {})",
                r.metrics.summary(),
                diff_out.display()
            );
        }
    }
    Ok(match &report {
        Some(r) if !r.metrics.within_tolerance => ExitCode::from(1),
        _ => ExitCode::SUCCESS,
    })
}

fn profile_cmd(a: ProfileArgs) -> CliResult<()> {
    if !(1..=100).contains(&a.runs) {
        return Err(format!("--runs {} is out of range (1 to 100)", a.runs).into());
    }
    let scene = build_scene(&a.render)?;
    let mut plan = scene.plan()?;
    warn(&plan);
    let p = bravais::profile::profile(&mut plan, a.runs);
    if a.render.json {
        println!("{}", serde_json::to_string(&p)?);
        return Ok(());
    }
    println!(
        "{}x{} {} {} ({} gradients) on {}; effects: {}",
        p.width,
        p.height,
        p.mode,
        p.filter,
        p.gradient,
        p.lattice,
        p.effects.join(", ")
    );
    println!(
        "  frame        {:.2} ms on 1 thread, {:.2} ms on 2 threads ({:.2}x)",
        p.ms_1_thread, p.ms_2_threads, p.speedup_2_threads
    );
    println!(
        "  rays         {} ({:.1} samples per ray)",
        p.rays, p.samples_per_ray
    );
    println!(
        "  samples      {} reconstructed, {} skipped by empty-space skipping ({:.1} %)",
        p.samples,
        p.skipped_samples,
        100.0 * p.skipped_fraction
    );
    println!(
        "  termination  {} rays stopped early, saving {} samples ({:.1} %)",
        p.early_terminated_rays,
        p.ert_saved_samples,
        100.0 * p.ert_saved_fraction
    );
    println!("  gradients    {}", p.gradient_evals);
    println!(
        "  cost         {:.2} ns/sample, {:.2} ns/gradient, {:.2} ns/shade (8-lane packets along rays)",
        p.ns_per_sample, p.ns_per_gradient, p.ns_per_shade
    );
    println!(
        "  1-thread time: sampling {:.0} %, gradients {:.0} %, shading {:.0} %, marching/transfer/compositing {:.0} %",
        100.0 * p.share_sampling,
        100.0 * p.share_gradients,
        100.0 * p.share_shading,
        100.0 * p.share_other
    );
    Ok(())
}

fn accuracy_cmd(a: AccuracyArgs) -> CliResult<()> {
    let signal = Signal::parse(&a.signal)?;
    let lattice: Lattice = a.lattice.parse()?;
    let filter: FilterKind = a.filter.parse()?;
    if !(64..=200_000_000).contains(&a.samples) {
        return Err(format!("--samples {} is out of range (64 to 200000000)", a.samples).into());
    }
    if a.points == 0 || a.points > 100_000_000 {
        return Err(format!("--points {} is out of range (1 to 100000000)", a.points).into());
    }
    let rep = accuracy::measure(
        signal, lattice, filter, a.samples, a.points, a.seed, a.scalar,
    )?;
    if a.json {
        println!("{}", serde_json::to_string(&rep)?);
    } else {
        println!(
            "{} on {} ({} samples, h = {:.6}, h_cc = {:.6}): RMSE {:.6e}, max error {:.6e}, {:.1} ns/sample ({} points, seed {})",
            rep.filter,
            rep.lattice,
            rep.samples,
            rep.spacing,
            rep.cc_spacing,
            rep.rmse,
            rep.max_error,
            rep.ns_per_sample,
            rep.points,
            rep.seed
        );
    }
    Ok(())
}

fn info(a: InfoArgs) -> CliResult<()> {
    let opts = LoadOptions {
        read: a.read.options()?,
        ..LoadOptions::default()
    };
    let vol = io::load(&a.file, &opts)?;
    let (lo, hi) = vol.data_range();
    if a.json {
        let v = json!({
            "file": a.file,
            "lattice": vol.lattice(),
            "dims": vol.dims(),
            "cosets": vol.lattice().cosets(),
            "voxel_type": vol.voxel_type(),
            "spacing": vol.spacing(),
            "origin": vol.origin(),
            "axes": vol.frame(),
            "min": lo,
            "max": hi,
            "bytes": vol.source_bytes(),
            "stored_bytes": vol.storage_bytes(),
            "samples": vol.sample_count(),
        });
        println!("{v}");
    } else {
        let d = vol.dims();
        let s = vol.spacing();
        let o = vol.origin();
        println!("{}", a.file.display());
        println!(
            "  lattice     {} ({} coset{})",
            vol.lattice(),
            vol.lattice().cosets(),
            if vol.lattice().cosets() > 1 { "s" } else { "" }
        );
        println!(
            "  dims        {} x {} x {}{}",
            d[0],
            d[1],
            d[2],
            if vol.lattice().cosets() > 1 {
                " per coset"
            } else {
                ""
            }
        );
        println!("  voxel type  {}", vol.voxel_type());
        println!("  spacing     {} {} {}", s[0], s[1], s[2]);
        println!("  origin      {} {} {}", o[0], o[1], o[2]);
        let f = vol.frame();
        if !bravais::volume::frame::is_identity(&f) {
            let v = |a: [f64; 3]| format!("({:.4}, {:.4}, {:.4})", a[0], a[1], a[2]);
            println!("  axes        x {}  y {}  z {}", v(f[0]), v(f[1]), v(f[2]));
        }
        println!("  value range {lo} .. {hi}");
        println!(
            "  bytes       {} ({} in memory)",
            vol.source_bytes(),
            vol.storage_bytes()
        );
    }
    Ok(())
}

/// Exit 0 within tolerance, 1 beyond it (no error line); bad input is an error (exit 2).
fn compare_cmd(a: CompareArgs) -> CliResult<ExitCode> {
    let r = bravais::compare::compare_files(&a.a, &a.b, a.max_abs, a.diff.as_deref())?;
    let m = &r.metrics;
    if a.json {
        let mut v = serde_json::to_value(m)?;
        v["diff"] = json!(a.diff);
        v["diff_legend"] = json!(r.legend);
        println!("{v}");
    } else {
        println!(
            "{} vs {} ({}x{}): {}",
            a.a.display(),
            a.b.display(),
            m.width,
            m.height,
            m.summary()
        );
        if let (Some(d), Some(l)) = (&a.diff, &r.legend) {
            println!("{}: {l}", d.display());
        }
    }
    Ok(ExitCode::from(if m.within_tolerance { 0 } else { 1 }))
}

fn study_cmd(a: StudyArgs) -> CliResult<()> {
    use bravais::study;
    use indicatif::{ProgressBar, ProgressStyle};
    let config = if a.quick {
        study::Config::quick()
    } else {
        study::Config::full()
    };
    // Refuse an unwritable directory before minutes of measuring, not after.
    study::check_output(&a.output)?;
    let bar = ProgressBar::new(study::work_total(&config));
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{wide_bar}] {percent:>3}% ETA {eta_precise} {msg}",
        )
        .expect("a valid progress template")
        .progress_chars("=> "),
    );
    let s = study::run(&config, &mut |msg, done| {
        bar.set_message(msg.to_string());
        bar.inc(done);
    });
    bar.finish_and_clear();
    let command = format!(
        "bravais study{} -o {}",
        if a.quick { " --quick" } else { "" },
        a.output.display()
    );
    let written = study::write(&s, &a.output, &command)?;
    println!(
        "study ({}): {} measurements in {:.1} s, written to {}:",
        config.name,
        s.rows.len(),
        s.seconds,
        a.output.display()
    );
    for p in written {
        println!("  {}", p.display());
    }
    Ok(())
}

fn convert_cmd(a: ConvertArgs) -> CliResult<()> {
    use bravais::convert::{self, ConvertOptions};
    use bravais::volume::io::write::{WriteOptions, write_nrrd};
    use indicatif::{ProgressBar, ProgressStyle};
    let ext = a
        .output
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    if !matches!(ext.as_deref(), Some("nrrd" | "nhdr")) {
        return Err(format!(
            "{}: bravais writes NRRD; name the output .nrrd (attached data) or .nhdr (detached)",
            a.output.display()
        )
        .into());
    }
    let voxel_type = match a.output_type.as_deref() {
        None => None,
        Some(t) => Some(parse_elem(t).and_then(|e| match e {
            io::Elem::U64 | io::Elem::I64 => Err(format!(
                "--output-type {t}: 64-bit integers are not written; use f64"
            )),
            e => Ok(bravais::volume::VoxelType::from_elem(e)),
        })?),
    };
    let opts = ConvertOptions {
        lattice: a.lattice.as_deref().map(str::parse).transpose()?,
        samples: a.samples,
        ratio: a.ratio,
        filter: a.filter.as_deref().map(str::parse).transpose()?,
        prefilter: a.prefilter,
        layout: a.layout.as_deref().map(str::parse).transpose()?,
        voxel_type,
        report: a.report,
    };
    let load = LoadOptions {
        read: a.read.options()?,
        ..LoadOptions::default()
    };
    let src = io::load(&a.input, &load)?;
    let grid = convert::plan(&src, &opts)?;
    let bar = ProgressBar::new(grid.samples() as u64);
    if grid.samples() < 1 << 20 {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{wide_bar}] {percent:>3}% ETA {eta_precise}",
        )
        .expect("a valid progress template")
        .progress_chars("=> "),
    );
    let (out, rep) = convert::convert(&src, &opts, &|n| bar.inc(n as u64))?;
    bar.finish_and_clear();
    write_nrrd(&a.output, &out, &WriteOptions { gzip: a.gzip })?;
    if a.json {
        println!(
            "{}",
            json!({"input": a.input, "output": a.output, "report": rep})
        );
        return Ok(());
    }
    let d = rep.dims;
    println!(
        "{} ({}, {} samples) -> {} ({}, {}{}x{}x{} = {} samples, coset spacing {:.6}, {} storage, {})",
        a.input.display(),
        rep.from_lattice,
        rep.from_samples,
        a.output.display(),
        rep.to_lattice,
        if rep.to_lattice.cosets() > 1 {
            format!("{} cosets x ", rep.to_lattice.cosets())
        } else {
            String::new()
        },
        d[0],
        d[1],
        d[2],
        rep.to_samples,
        rep.coset_spacing,
        rep.layout,
        rep.voxel_type,
    );
    println!(
        "  filter {}{}, {:.2} s",
        rep.filter,
        if rep.prefilter_sigma > 0.0 {
            format!(", gaussian prefilter sigma {:.4}", rep.prefilter_sigma)
        } else {
            String::new()
        },
        rep.seconds
    );
    if let (Some(rt), Some(f)) = (rep.round_trip, rep.round_trip_filter) {
        println!(
            "  round trip {} -> {} -> {} ({f}): RMSE {:.6} ({:.3} % of the data range), max {:.6}",
            rep.from_lattice,
            rep.to_lattice,
            rep.from_lattice,
            rt.rmse,
            100.0 * rt.rmse / rt.range.max(f64::MIN_POSITIVE),
            rt.max
        );
    }
    Ok(())
}
