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
            settings: plan.settings(),
            prepared: plan.prepared(),
        },
    )
    .expect("the plan checked the filter against the lattice")
}
