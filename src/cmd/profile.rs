//! `bravais profile`: where a scene's frame time goes ([`crate::profile`]), as a table or JSON.

use clap::Args;

use super::CmdResult;
use super::args::RenderArgs;

/// `bravais profile`: the render options and the timed runs.
#[derive(Args)]
pub struct ProfileArgs {
    #[command(flatten)]
    pub render: RenderArgs,
    /// Timed frames per thread count (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
}

/// Profiles the scene and prints the measurements.
pub fn run(a: ProfileArgs) -> CmdResult<()> {
    if !(1..=100).contains(&a.runs) {
        return Err(format!("--runs {} is out of range (1 to 100)", a.runs).into());
    }
    let format = crate::render::film::ImageFormat::from_path(&a.render.output)?;
    let scene = a.render.scene()?;
    let mut plan = scene.plan()?;
    super::warn(&plan);
    let p = crate::profile::profile(&mut plan, a.runs);
    // The frame it timed, saved as `render` saves it (`-o`, default bravais.png).
    let frame = crate::pipeline::render_plan(&plan);
    frame
        .image
        .write(&a.render.output, format)
        .map_err(|e| format!("{}: cannot write: {e}", a.render.output.display()))?;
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
        p.effects.names().join(", ")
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
    if !p.effect_costs.is_empty() {
        println!("  effects      each removed in turn (1 thread): what it adds to the frame");
    }
    for c in &p.effect_costs {
        println!(
            "    {:<18} {:+8.2} ms ({:+5.1} %), {:+} samples, {} {}{}{}",
            c.effect,
            c.ms,
            100.0 * c.share,
            c.samples,
            c.work,
            c.work_unit,
            if c.ray_samples > 0 {
                format!(", {} ray samples", c.ray_samples)
            } else {
                String::new()
            },
            c.build_ms.map_or(String::new(), |b| format!(
                "; volume built once in {b:.1} ms"
            ))
        );
    }
    if let Some(c) = &p.prefilter {
        println!(
            "  prefilter    {:.1} MB of coefficients, solved once in {:.1} ms ({}{})",
            c.bytes as f64 / 1e6,
            c.build_ms,
            c.method,
            if c.iterations > 0 {
                format!(", {} iterations", c.iterations)
            } else {
                String::new()
            }
        );
    }
    println!("  saved        {}", a.render.output.display());
    Ok(())
}
