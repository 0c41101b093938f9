//! The study's renders: one view of the cube, shaded, as an isosurface and as DVR; the
//! `analytic` filter's render is the ground truth, and every method's render is scored against
//! it (RMSE and PSNR of the 8-bit sRGB images) and timed (ms per frame on all cores, best of
//! three).

use std::path::Path;

use super::method::Method;
use crate::compare::{self, Rgb8};
use crate::pipeline;
use crate::profile;
use crate::recon::prefilter::Coefficients;
use crate::recon::simd::P8;
use crate::recon::{FilterKind, GradientMethod};
use crate::scene::{Plan, Scene};
use crate::volume::Volume;
use crate::volume::synth::Signal;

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

/// An image's RMSE and PSNR against the ground truth, and the frame's ms.
pub type Score = (f64, f64, f64);

/// One mode's renders on one volume: the analytic ground truth, then every method.
pub struct ModeResult {
    /// Per method (in order): image RMSE, PSNR, ms per frame.
    pub per_method: Vec<Score>,
    /// The analytic row: re-render vs ground truth, and its ms.
    pub analytic: Score,
    /// The analytic render (the ground truth).
    pub truth: Rgb8,
    /// Per method (in order): its render.
    pub images: Vec<Rgb8>,
    /// Camera-ray packets of this view, when asked for.
    pub packets: Vec<P8>,
    /// The volume and the coefficients its plan solved, handed back for the next mode.
    pub volume: (Volume, Vec<Coefficients>),
}

/// Renders `volume` in `scene` (with the coefficients another plan `solved` for it) with the
/// analytic filter, then with every method (three renders
/// each: the first image, the fastest time, the second image for the analytic determinism row),
/// reporting each through `on` with `unit` of work; `packets`: how many camera-ray packets of
/// the view to keep for the cost probe.
pub fn render_mode(
    scene: &Scene,
    (volume, solved): (Volume, Vec<Coefficients>),
    signal: Signal,
    methods: &[Method],
    packets: Option<usize>,
    on: &mut dyn FnMut(&str, u64),
    unit: u64,
) -> ModeResult {
    let mut plan: Plan = scene
        .plan_volume(volume, Some(signal))
        .expect("the study's scene plans on every lattice");
    plan.add_solved(solved);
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
    let packets = packets.map(|n| profile::camera_packets(plan.domain(), plan.settings(), n));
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
        volume: plan.into_parts(),
    }
}
