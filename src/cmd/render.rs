//! `bravais render`: renders a scene on the CPU, the GPU or both ([`crate::render_job`]) and
//! prints what it rendered, as text or one JSON object.

use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use super::CmdResult;
use super::args::RenderArgs;
use crate::render_job::{Backend, RenderJob, Rendered};

/// `bravais render`: the render options, the backend and its tolerance.
#[derive(Args)]
pub struct RenderCmd {
    #[command(flatten)]
    pub render: RenderArgs,
    /// Backend: cpu (the reference), gpu (the WGSL twin through wgpu), or both (writes OUT and
    /// OUT-gpu.EXT and a diff heatmap OUT-diff.EXT in OUT's format, prints the comparison of
    /// the 8-bit images, exits 1 beyond --max-abs).
    #[arg(long, default_value = "cpu")]
    pub backend: String,
    /// With --backend both: the largest per-channel difference (0..255) that still passes.
    #[arg(long, value_name = "T", default_value_t = crate::compare::DEFAULT_TOLERANCE)]
    pub max_abs: u8,
    /// Render the CPU frame N times in this process and report the fastest (`ms`; `--json`
    /// also lists every run as `ms_runs`): warm caches and threads, as a frame of an
    /// interactive view is, and the way to time a frame on a noisy machine.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub runs: u32,
}

/// Renders and prints; exit 1 when both backends ran and differ beyond `--max-abs`.
pub fn run(a: RenderCmd) -> CmdResult<ExitCode> {
    let backend: Backend = a.backend.parse()?;
    if backend != Backend::Cpu {
        crate::gpu::quiet_runtime_dir();
    }
    // Before the volume is read: a name bravais cannot write is refused at once.
    crate::render::film::ImageFormat::from_path(&a.render.output)?;
    let scene = a.render.scene()?;
    let job = RenderJob::new(&scene, a.render.threads())?;
    super::warn(&job.plan);
    let r = job.run(backend, &a.render.output, a.max_abs, a.runs as usize)?;
    if a.render.json {
        println!("{}", report_json(&job, &r)?);
    } else {
        print_text(&job, &r);
    }
    Ok(if r.within_tolerance() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// The camera in the file's world coordinates (a volume's local point `q` is the world point
/// `F(q + shift)`, [`crate::render::Domain::shift`]): the eye, the centre it looks at, the unit
/// forward, right and up of the image, the projection and the image's half-height at the centre
/// plane (world units), so that a peer can place every pixel: pixel `(x, y)` of a `W×H`
/// orthographic image sees `center + h·(u·right + v·up)` with `u = (2(x+½)/W − 1)·W/H`,
/// `v = 1 − 2(y+½)/H` ([`crate::render::camera`]).
fn world_view(plan: &crate::scene::Plan) -> serde_json::Value {
    let s = plan.settings();
    let d = plan.domain();
    let v = s.camera.view(d, s.width, s.height);
    let point = |p: glam::Vec3| (d.frame * (p + d.shift)).to_array();
    let dir = |p: glam::Vec3| (d.frame * p).to_array();
    json!({
        "projection": s.camera.projection.name(),
        "eye": point(v.eye),
        "center": point(v.center),
        "forward": dir(v.forward),
        "right": dir(v.right),
        "up": dir(v.up),
        "half_height": v.half_height,
    })
}

/// `--json`: the settings, then the counters of each backend that ran and the comparison.
fn report_json(job: &RenderJob, r: &Rendered) -> CmdResult<serde_json::Value> {
    let plan = &job.plan;
    let s = plan.settings();
    let mut v = json!({
        "backend": r.backend.name(),
        "width": s.width,
        "height": s.height,
        "lattice": plan.volume().lattice(),
        "filter": plan.filter().name(),
        "gradient": plan.gradient().name(),
        "mode": s.mode.name(),
        "layout": plan.volume().layout(),
        "bricks": plan.volume().brick(),
        "volume_samples": plan.volume().sample_count(),
        "step": s.step,
        "effects": plan.effects(),
        "output": r.main_output(),
        "space": plan.volume().space().name(),
        "view": world_view(plan),
    });
    if plan.volume().space().is_patient() {
        let d = plan.domain();
        let view = s.camera.view(d, s.width, s.height);
        v["edges"] = json!(crate::render::anatomy::edge_letters(view.right, view.up, d));
    }
    if let Some(c) = plan.shadow_volume_cost() {
        v["shadow_volume"] = json!(c);
    }
    if let Some(c) = plan.occlusion_volume_cost() {
        v["occlusion_volume"] = json!(c);
    }
    if let Some(f) = &r.cpu {
        let stats = f.stats;
        v["ms"] = json!(f.ms);
        v["ms_runs"] = json!(r.cpu_ms);
        v["threads"] = json!(r.threads);
        v["rays"] = json!(stats.rays);
        v["samples"] = json!(stats.samples);
        v["gradient_evals"] = json!(stats.gradient_evals);
        v["early_terminated_rays"] = json!(stats.early_terminated);
        v["skipped_samples"] = json!(stats.skipped_samples);
        v["iso_hits"] = json!(stats.iso_hits);
        v["clipped_rays"] = json!(stats.clipped_rays);
        v["capped_rays"] = json!(stats.capped_rays);
        v["light_evals"] = json!(stats.light_evals);
        v["shadow_lookups"] = json!(stats.shadow_lookups);
        v["shadow_samples"] = json!(stats.shadow_samples);
        v["ao_lookups"] = json!(stats.ao_lookups);
        v["ao_samples"] = json!(stats.ao_samples);
        v["tf2d_lookups"] = json!(stats.tf2d_lookups);
        v["strided_samples"] = json!(stats.strided_samples);
    }
    if let Some(a) = &r.adaptive {
        v["adaptive_step"] = serde_json::to_value(a)?;
    }
    if let Some(g) = &r.gpu {
        v["adapter"] = json!(g.adapter);
        v["gpu_ms"] = json!(g.frame.ms);
        v["gpu_output"] = json!(r.gpu_output);
    }
    if let Some((diff, report)) = &r.comparison {
        v["diff"] = json!(diff);
        v["comparison"] = serde_json::to_value(&report.metrics)?;
    }
    Ok(v)
}

/// One line per backend that ran, then the comparison.
fn print_text(job: &RenderJob, r: &Rendered) {
    let plan = &job.plan;
    let s = plan.settings();
    let what = format!(
        "{}x{} {} {} on {}",
        s.width,
        s.height,
        s.mode.name(),
        plan.filter(),
        plan.volume().lattice()
    );
    if let Some(f) = &r.cpu {
        let best = match r.cpu_ms.len() {
            0 | 1 => String::new(),
            n => format!(" (fastest of {n})"),
        };
        println!(
            "{}: {what} in {:.1} ms{best} on the CPU ({} rays, {} samples, {} gradients)",
            r.output.display(),
            f.ms,
            f.stats.rays,
            f.stats.samples,
            f.stats.gradient_evals
        );
    }
    if let (Some(f), Some(a)) = (&r.cpu, &r.adaptive) {
        println!(
            "adaptive step: {} of {} samples strided; against the fixed step ({:.1} ms, {} samples): {}",
            f.stats.strided_samples,
            f.stats.samples + f.stats.strided_samples,
            a.fixed_ms,
            a.fixed_samples,
            a.error.summary()
        );
    }
    if let Some(g) = &r.gpu {
        println!(
            "{}: {what} in {:.1} ms on {}",
            r.gpu_output.display(),
            g.frame.ms,
            g.adapter
        );
    }
    if let Some((diff, report)) = &r.comparison {
        println!(
            "cpu vs gpu: {} (heatmap {})",
            report.metrics.summary(),
            diff.display()
        );
    }
}
