//! The study's renders: one view of the cube, shaded, as an isosurface and as DVR; the
//! `analytic` filter's render is the ground truth, and every method's render is scored against
//! it (RMSE and PSNR of the 8-bit sRGB images). The frames are timed apart, in interleaved
//! rounds ([`super::timing`]).

use std::path::Path;

use super::method::Method;
use crate::compare::{self, Rgb8};
use crate::lattice::Lattice;
use crate::pipeline;
use crate::profile;
use crate::recon::prefilter::Coefficients;
use crate::recon::simd::P8;
use crate::recon::{FilterKind, GradientMethod};
use crate::scene::{self, Plan, Scene};
use crate::volume::synth::{self, Signal};
use crate::volume::{Layout, Volume};

/// PSNR of a comparison; for identical images, the PSNR of the smallest possible difference
/// (one level in one channel of one pixel): `10 log10(255² · 3N)`.
pub fn psnr_bound(m: &compare::Metrics) -> f64 {
    m.psnr_db
        .unwrap_or_else(|| 10.0 * (255.0f64 * 255.0 * 3.0 * m.pixels as f64).log10())
}

/// The scene of the study's renders: one view of the cube, shaded, in `mode`.
pub fn scene(mode: &str, size: u32) -> Scene {
    let text = format!(
        "[render]\nmode = \"{mode}\"\niso = 0.5\nstep = 0.5\nsize = [{size}, {size}]\n\
         [camera]\nazimuth = 30.0\nelevation = 30.0\ndistance = 2.3\nfov = 40.0\n\
         [lighting]\nshading = \"phong\"\n"
    );
    Scene::parse(&text).expect("the study's scene is valid")
}

/// The study's volume of `signal` on `lattice` with about `count` samples: the lattice's
/// default layout, bricked as a scene would brick it ([`scene::default_bricks`]).
pub fn volume(signal: Signal, lattice: Lattice, count: usize) -> Volume {
    let vol = synth::sample_cube(signal, lattice, count, Layout::default_for(lattice))
        .expect("synthetic cube geometry is always valid");
    match scene::default_bricks(&vol) {
        1 => vol,
        b => vol.with_bricks(b),
    }
}

/// The plan of `scene` on `volume`, with the coefficients another plan `solved` for it.
pub fn plan(scene: &Scene, (volume, solved): (Volume, Vec<Coefficients>), signal: Signal) -> Plan {
    let mut plan: Plan = scene
        .plan_volume(volume, Some(signal))
        .expect("the study's scene plans on every lattice");
    plan.add_solved(solved);
    plan
}

/// One mode's renders on one volume: the analytic ground truth, then every method.
pub struct ModeImages {
    /// Per method (in order): image RMSE and PSNR against the truth.
    pub per_method: Vec<(f64, f64)>,
    /// The analytic row: re-render vs ground truth (the renderer's determinism), and the ms of
    /// the truth's frame (one frame: the ground truth is not timed in rounds).
    pub analytic: (f64, f64, f64),
    /// The analytic render (the ground truth).
    pub truth: Rgb8,
    /// Per method (in order): its render.
    pub images: Vec<Rgb8>,
    /// Camera-ray packets of this view, when asked for.
    pub packets: Vec<P8>,
}

/// Renders `plan` with the analytic filter (twice: the truth, and again for the determinism
/// row), then once with every method, scoring each image against the truth and reporting
/// each through `on` with `unit` of work; `packets`: how many camera-ray packets of the view
/// to keep for the cost probe. Frame times are measured apart, in interleaved rounds
/// ([`super::timing`]).
pub fn render_images(
    plan: &mut Plan,
    methods: &[Method],
    packets: Option<usize>,
    on: &mut dyn FnMut(&str, u64),
    unit: u64,
) -> ModeImages {
    let rgb = |plan: &Plan| {
        let f = pipeline::render_plan(plan);
        let img = Rgb8 {
            width: f.image.width,
            height: f.image.height,
            data: f.image.to_srgb8(),
        };
        (img, f.ms)
    };
    let cmp = |a: &Rgb8, b: &Rgb8| {
        let m = compare::compare(a, Path::new("study"), b, Path::new("study"), 0)
            .expect("the study's renders share one size");
        (m.rmse, psnr_bound(&m))
    };
    plan.set_filter(FilterKind::Analytic, GradientMethod::Filter)
        .expect("analytic exists on every lattice");
    let (truth, ms_a) = rgb(plan);
    let (again, _) = rgb(plan);
    let (ra, pa) = cmp(&again, &truth);
    let packets = packets.map(|n| profile::camera_packets(plan.domain(), plan.settings(), n));
    on("analytic", unit);
    let mut per_method = Vec::new();
    let mut images = Vec::new();
    for m in methods {
        plan.set_filter(m.filter, m.gradient)
            .expect("the method exists on its lattice");
        let (img, _) = rgb(plan);
        per_method.push(cmp(&img, &truth));
        images.push(img);
        on(&m.label(), unit);
    }
    ModeImages {
        per_method,
        analytic: (ra, pa, ms_a),
        truth,
        images,
        packets: packets.unwrap_or_default(),
    }
}
