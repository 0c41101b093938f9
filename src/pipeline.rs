//! Runs a compiled [`Plan`]: builds the sampler its filter and gradient method name, and renders.

use std::time::Instant;

use crate::recon::Sampler;
use crate::recon::build::{Inputs, SamplerVisitor, dispatch};
use crate::render::{self, Domain, Framebuffer, Prepared, RenderSettings, Stats};
use crate::scene::Plan;

/// A rendered frame with its counters and wall time.
pub struct Frame {
    pub image: Framebuffer,
    pub stats: Stats,
    /// Wall time of the render itself (not of loading the volume), milliseconds.
    pub ms: f64,
}

struct Render<'a> {
    domain: &'a Domain,
    settings: &'a RenderSettings,
    prepared: Prepared<'a>,
}

impl SamplerVisitor for Render<'_> {
    type Output = Frame;
    fn visit<S: Sampler>(self, s: &S) -> Frame {
        let t = Instant::now();
        let (image, stats) = render::try_render_with(s, self.domain, self.settings, &self.prepared)
            .unwrap_or_else(|e| panic!("the plan validated its settings: {e}"));
        Frame {
            image,
            stats,
            ms: t.elapsed().as_secs_f64() * 1e3,
        }
    }
}

/// Renders `plan` on the current rayon pool.
pub fn render_plan(plan: &Plan) -> Frame {
    render_plan_as(plan, plan.settings())
}

/// [`render_plan`] with the adaptive step off: the fixed-step frame an adaptive one is measured
/// against. The plan's skip grid serves it unchanged (its sparse cells count as occupied
/// without the adaptive step), so it is the frame the plan would render had the step never
/// been adaptive.
pub fn render_plan_fixed_step(plan: &Plan) -> Frame {
    let mut settings = plan.settings().clone();
    settings.adaptive_step = false;
    render_plan_as(plan, &settings)
}

fn render_plan_as(plan: &Plan, settings: &RenderSettings) -> Frame {
    let inputs = Inputs {
        volume: plan.volume(),
        signal: plan.signal(),
        gradients: plan.gradients(),
        records: plan.records(),
        coefficients: plan.coefficients(),
    };
    dispatch(
        &inputs,
        plan.filter(),
        plan.gradient(),
        Render {
            domain: plan.domain(),
            settings,
            prepared: plan.prepared(),
        },
    )
    .expect("the plan checked the filter against the lattice")
}
