//! `bravais profile`: where one scene's frame time goes.
//!
//! Method (all on this machine, in one run):
//! 1. The frame is rendered on a 1-thread and a 2-thread pool (median of `runs` each), giving
//!    ms per frame and the 2-thread speed-up, and the work counters: samples reconstructed,
//!    samples skipped by empty-space skipping, gradients, rays stopped early.
//! 2. The same frame with early termination off (threshold 1.0) counts the samples that early
//!    termination saved.
//! 3. The scene's own sampler is timed in isolation on the 8-sample packets of the scene's own
//!    camera rays (a grid of pixels spread over the image, each ray's packets in order, as the
//!    renderer visits them, skipped or not): ns per value, ns per gradient. Blinn–Phong on 8
//!    lanes is timed on a fixed packet.
//! 4. The frame is rendered once more without shading: the same samples (termination and
//!    skipping depend on opacity only), no gradients. The 1-thread frame time is split into
//!    gradients + shading (the shaded minus the unshaded frame, divided in the ratio of their
//!    isolated costs), sampling (`samples × ns/value`, at most the unshaded frame), and the rest
//!    (marching, skipping tests, transfer function, compositing, tiles, film).
//! 5. Each effect of the lighting stage and clipping the scene calls for is priced by rendering
//!    the frame (1 thread, median of `runs`) without it, in the order shadows, occlusion, 2D
//!    transfer function, lights, clipping, each removal on top of the ones before (shadows need
//!    the lights, so they go first): an effect's price is the frame time it adds (negative for
//!    clipping, which removes work), with the samples it adds and the one-time build of its
//!    light volume. The prices of all effects sum to the frame minus the frame with none.

use std::time::Instant;

use glam::Vec3;
use serde::Serialize;

use crate::pipeline::{self, Frame};
use crate::recon::Sampler;
use crate::recon::build::{Inputs, SamplerVisitor, dispatch};
use crate::recon::simd::{F8, P8};
use crate::render::effects::Effects;
use crate::render::{self, Domain, RenderSettings, Stats};
use crate::scene::Plan;

/// The measured profile of one scene.
#[derive(Clone, Debug, Serialize)]
pub struct Profile {
    pub lattice: String,
    pub filter: String,
    pub gradient: String,
    pub mode: String,
    pub width: u32,
    pub height: u32,
    pub effects: Effects,
    pub ms_1_thread: f64,
    pub ms_2_threads: f64,
    pub speedup_2_threads: f64,
    pub rays: u64,
    pub samples: u64,
    pub samples_per_ray: f64,
    pub skipped_samples: u64,
    /// Skipped / (reconstructed + skipped).
    pub skipped_fraction: f64,
    pub gradient_evals: u64,
    pub early_terminated_rays: u64,
    /// Samples early termination saved (reconstructed or skipped without it, minus with it).
    pub ert_saved_samples: u64,
    /// Saved / march samples without early termination.
    pub ert_saved_fraction: f64,
    pub ns_per_sample: f64,
    pub ns_per_gradient: f64,
    pub ns_per_shade: f64,
    /// Shares of the 1-thread frame time.
    pub share_sampling: f64,
    pub share_gradients: f64,
    pub share_shading: f64,
    pub share_other: f64,
    /// The spline coefficients the filter reads, when it prefilters: solved once per volume,
    /// not per frame.
    pub prefilter: Option<PrefilterCost>,
    /// What each effect the scene calls for adds to the 1-thread frame (step 5).
    pub effect_costs: Vec<EffectCost>,
}

/// What one effect adds to a frame.
#[derive(Clone, Debug, Serialize)]
pub struct EffectCost {
    /// The effect's name, as `render --json` lists it.
    pub effect: String,
    /// Milliseconds it adds to the 1-thread frame (negative: it saves time).
    pub ms: f64,
    /// That time as a share of the frame.
    pub share: f64,
    /// March samples it adds (negative for clipping).
    pub samples: i64,
    /// Its own work in the frame: shadow or occlusion lookups, per-light evaluations, 2D
    /// lookups, clipped rays.
    pub work: u64,
    /// What [`EffectCost::work`] counts.
    pub work_unit: &'static str,
    /// Samples its rays took during the frame (shadow or occlusion rays; 0 with a volume).
    pub ray_samples: u64,
    /// The one-time build of its light volume, milliseconds (rebuilt when the light, transfer
    /// function, step or clip changes).
    pub build_ms: Option<f64>,
}

/// What a filter's coefficients cost: memory and the one-time solve.
#[derive(Clone, Debug, Serialize)]
pub struct PrefilterCost {
    /// How they were solved.
    pub method: String,
    /// Bytes they take (besides the samples).
    pub bytes: usize,
    /// Wall time of the solve, in milliseconds.
    pub build_ms: f64,
    /// Corrections of the iterative BCC/FCC solve (0: the exact CC solve).
    pub iterations: usize,
}

impl PrefilterCost {
    /// The cost of `c`.
    pub fn of(c: &crate::recon::prefilter::Coefficients) -> PrefilterCost {
        PrefilterCost {
            method: c.prefilter.describe().into(),
            bytes: c.bytes(),
            build_ms: c.build_ms,
            iterations: c.iterations,
        }
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn frames(plan: &Plan, threads: usize, runs: usize) -> (f64, Stats) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a rayon pool");
    let mut ms = Vec::new();
    let mut stats = Stats::default();
    pool.install(|| {
        let _warm: Frame = pipeline::render_plan(plan);
        for _ in 0..runs.max(1) {
            let f = pipeline::render_plan(plan);
            ms.push(f.ms);
            stats = f.stats;
        }
    });
    (median(ms), stats)
}

/// Times a sampler on the calling thread over `packets` (the best of `passes` passes): ns per
/// value and ns per gradient, per sample.
pub struct Probe<'a> {
    pub packets: &'a [P8],
    pub passes: usize,
}

impl SamplerVisitor for Probe<'_> {
    type Output = (f64, f64);
    fn visit<S: Sampler>(self, s: &S) -> (f64, f64) {
        let packets = self.packets;
        let time = |f: &dyn Fn(&P8) -> f32| {
            let mut best = f64::INFINITY;
            for _ in 0..self.passes.max(1) {
                let t = Instant::now();
                let mut acc = 0.0f32;
                for p in packets {
                    acc += f(std::hint::black_box(p));
                }
                std::hint::black_box(acc);
                best = best.min(t.elapsed().as_nanos() as f64 / (packets.len() * 8) as f64);
            }
            best
        };
        let value = time(&|p| s.value8(p).reduce_add());
        // A sampler whose value and gradient share their loads (voxel records) is timed as the
        // renderer calls it: the gradient costs what the fused call adds to the value.
        let grad = if S::FUSED {
            let both = time(&|p| {
                let (v, g) = s.value_gradient8(p);
                v.reduce_add() + g.x.reduce_add()
            });
            (both - value).max(0.0)
        } else {
            time(&|p| s.gradient8(p).x.reduce_add())
        };
        (value, grad)
    }
}

/// Up to `n` packets of 8 consecutive samples along the scene's camera rays, ray after ray, for
/// the pixels of a grid spread over the image (every pixel of small images), so the probe sees
/// the renderer's access pattern and the same parts of the volume.
pub fn camera_packets(domain: &Domain, settings: &RenderSettings, n: usize) -> Vec<P8> {
    let view = settings
        .camera
        .view(domain, settings.width, settings.height);
    let pixels = settings.width as u64 * settings.height as u64;
    let stride = ((pixels / (n as u64 / 16).max(1)) as f64).sqrt().max(1.0) as u32;
    let mut out = Vec::with_capacity(n);
    for y in (0..settings.height).step_by(stride as usize) {
        for x in (0..settings.width).step_by(stride as usize) {
            let Some(seg) = render::pixel_segment(&view, domain, settings, x, y) else {
                continue;
            };
            for i0 in (0..seg.count()).step_by(8) {
                if out.len() == n {
                    return out;
                }
                out.push(seg.packet(i0).1);
            }
        }
    }
    if out.is_empty() {
        out.push(P8::splat(domain.center()));
    }
    out
}

/// Profiles `plan` (`runs` timed frames per thread count).
pub fn profile(plan: &mut Plan, runs: usize) -> Profile {
    let (ms1, stats) = frames(plan, 1, runs);
    let (ms2, _) = frames(plan, 2, runs);
    let termination = plan.settings().termination;
    plan.set_termination(1.0);
    let (_, no_ert) = frames(plan, 1, 1);
    plan.set_termination(termination);
    // The same samples without gradients and shading (early termination and skipping depend
    // on opacity alone, so the sample set is unchanged).
    let shading = plan.settings().shading;
    plan.set_shading(None);
    let (ms_unshaded, _) = frames(plan, 1, runs);
    plan.set_shading(shading);

    let inputs = Inputs {
        volume: plan.volume(),
        signal: plan.signal(),
        gradients: plan.gradients(),
        records: plan.records(),
        coefficients: plan.coefficients(),
    };
    let (ns_value, ns_grad) = dispatch(
        &inputs,
        plan.filter(),
        plan.gradient(),
        Probe {
            packets: &camera_packets(plan.domain(), plan.settings(), 100_000),
            passes: 3,
        },
    )
    .expect("the plan checked the filter");
    let ns_shade = {
        let phong = plan.settings().shading.unwrap_or_default();
        let g = P8::splat(Vec3::new(0.3, -0.5, 0.8));
        let base = [F8::splat(0.8), F8::splat(0.6), F8::splat(0.4)];
        let n = 200_000;
        let t = Instant::now();
        let mut acc = F8::ZERO;
        for i in 0..n {
            let eye = Vec3::new(1.0, (i & 7) as f32 * 0.1, 0.2);
            acc += phong.headlight8(base, std::hint::black_box(&g), eye)[0];
        }
        std::hint::black_box(acc);
        t.elapsed().as_nanos() as f64 / (n * 8) as f64
    };

    let visited = |s: &Stats| s.samples + s.skipped_samples;
    let saved = visited(&no_ert).saturating_sub(visited(&stats));
    let ns_frame = ms1 * 1e6;
    // Gradients + shading: the measured difference between the shaded and unshaded frames,
    // split in the ratio of their isolated costs. Sampling: samples × isolated cost, at most
    // the unshaded frame. The rest is marching, transfer function and compositing.
    let lit = ((ms1 - ms_unshaded) * 1e6).max(0.0);
    let (g, sh) = (
        stats.gradient_evals as f64 * ns_grad,
        stats.gradient_evals as f64 * ns_shade,
    );
    let gradients = if g + sh > 0.0 {
        lit * g / (g + sh)
    } else {
        0.0
    };
    let shading = lit - gradients;
    let sampling = (stats.samples as f64 * ns_value).min(ms_unshaded * 1e6);
    let share = |x: f64| (x / ns_frame).clamp(0.0, 1.0);
    let (s_samp, s_grad, s_shade) = (share(sampling), share(gradients), share(shading));
    Profile {
        lattice: plan.volume().lattice().to_string(),
        filter: plan.filter().name().into(),
        gradient: plan.gradient().name().into(),
        mode: plan.settings().mode.name().into(),
        width: plan.settings().width,
        height: plan.settings().height,
        effects: plan.effects(),
        ms_1_thread: ms1,
        ms_2_threads: ms2,
        speedup_2_threads: ms1 / ms2,
        rays: stats.rays,
        samples: stats.samples,
        samples_per_ray: stats.samples as f64 / stats.rays.max(1) as f64,
        skipped_samples: stats.skipped_samples,
        skipped_fraction: stats.skipped_samples as f64 / visited(&stats).max(1) as f64,
        gradient_evals: stats.gradient_evals,
        early_terminated_rays: stats.early_terminated,
        ert_saved_samples: saved,
        ert_saved_fraction: saved as f64 / visited(&no_ert).max(1) as f64,
        ns_per_sample: ns_value,
        ns_per_gradient: ns_grad,
        ns_per_shade: ns_shade,
        share_sampling: s_samp,
        share_gradients: s_grad,
        share_shading: s_shade,
        share_other: (1.0 - s_samp - s_grad - s_shade).max(0.0),
        prefilter: plan.prefiltered().map(PrefilterCost::of),
        effect_costs: effect_costs(plan, ms1, stats, runs),
    }
}

/// Step 5 of the method (module documentation).
fn effect_costs(plan: &mut Plan, ms_all: f64, all: Stats, runs: usize) -> Vec<EffectCost> {
    use crate::render::effects::Effect;
    let saved = plan.settings().clone();
    let effects = plan.effects();
    let builds = (plan.shadow_volume_cost(), plan.occlusion_volume_cost());
    type Off = fn(&mut RenderSettings);
    let order: [(Effect, Off); 5] = [
        (Effect::Shadows, |s| s.shadows = None),
        (Effect::AmbientOcclusion, |s| s.occlusion = None),
        (Effect::GradientOpacity, |s| s.tf2d = None),
        (Effect::Lights, |s| s.lights.clear()),
        (Effect::Clipping, |s| s.clip = Default::default()),
    ];
    let work = |e: Effect, s: &Stats| match e {
        Effect::Shadows => (s.shadow_lookups, s.shadow_samples, "shadow lookups"),
        Effect::AmbientOcclusion => (s.ao_lookups, s.ao_samples, "occlusion lookups"),
        Effect::GradientOpacity => (s.tf2d_lookups, 0, "2D lookups"),
        Effect::Lights => (s.light_evals, 0, "light evaluations"),
        _ => (s.clipped_rays, 0, "clipped rays"),
    };
    let mut out = Vec::new();
    let (mut ms_before, mut before) = (ms_all, all);
    for (e, off) in order {
        if !effects.contains(e) {
            continue;
        }
        plan.change(off);
        let (ms, stats) = frames(plan, 1, runs);
        let (w, r, unit) = work(e, &before);
        out.push(EffectCost {
            effect: crate::named::Named::name(e).to_string(),
            ms: ms_before - ms,
            share: (ms_before - ms) / ms_all,
            samples: before.samples as i64 - stats.samples as i64,
            work: w,
            work_unit: unit,
            ray_samples: r,
            build_ms: match e {
                Effect::Shadows => builds.0.map(|b| b.ms),
                Effect::AmbientOcclusion => builds.1.map(|b| b.ms),
                _ => None,
            },
        });
        (ms_before, before) = (ms, stats);
    }
    plan.change(|s| *s = saved);
    out
}
