//! Whole-frame tests of the raycaster against analytic fields.

use glam::Vec3;

use super::*;
use crate::volume::synth::Signal;

/// An analytic signal as a sampler (exact value and gradient).
struct Analytic(Signal);

impl Sampler for Analytic {
    fn value(&self, p: Vec3) -> f32 {
        self.0.value([p.x as f64, p.y as f64, p.z as f64]) as f32
    }
    fn gradient(&self, p: Vec3) -> Vec3 {
        let g = self.0.gradient([p.x as f64, p.y as f64, p.z as f64]);
        Vec3::new(g[0] as f32, g[1] as f32, g[2] as f32)
    }
}

/// A constant field.
struct Constant(f32);

impl Sampler for Constant {
    fn value(&self, _: Vec3) -> f32 {
        self.0
    }
    fn gradient(&self, _: Vec3) -> Vec3 {
        Vec3::ZERO
    }
}

fn cube(h_cc: f32) -> Domain {
    Domain::new(Vec3::splat(-1.0), Vec3::splat(1.0), h_cc)
}

/// Orthographic, looking along −x from +x.
fn axis_view(settings: &mut RenderSettings) {
    settings.camera = Camera {
        azimuth_deg: 0.0,
        elevation_deg: 0.0,
        projection: Projection::Orthographic,
        ..Camera::default()
    };
}

/// A `width` × `height` render in `mode` through the identity transfer function
/// (`rgba = (v, v, v, v)`).
fn identity(width: u32, height: u32, mode: Mode) -> RenderSettings {
    let mut s = RenderSettings::new(width, height, TransferFunction::ramp(0.0, 1.0).unwrap());
    s.mode = mode;
    s
}

/// A transfer function that hides low values: samples below 0.3 have zero opacity.
fn hiding_low_values() -> TransferFunction {
    TransferFunction::new(vec![
        ControlPoint {
            value: 0.3,
            rgba: [0.0, 0.0, 0.0, 0.0],
        },
        ControlPoint {
            value: 0.7,
            rgba: [1.0, 0.6, 0.2, 0.4],
        },
    ])
    .unwrap()
}

#[test]
fn opacity_is_step_independent_and_matches_beer_lambert() {
    let domain = cube(0.1);
    let a = 0.05f32;
    let mut s = RenderSettings::new(
        9,
        9,
        TransferFunction::constant([1.0, 1.0, 1.0, a]).unwrap(),
    );
    axis_view(&mut s);
    // Path length 2 through the cube, opacity unit h_cc = 0.1: T = (1 − a)^(2/0.1).
    let expected = 1.0 - (1.0 - a).powf(2.0 / 0.1);
    let mut alphas = vec![];
    for step in [0.25, 1.0, 0.3] {
        s.step = step;
        let (fb, stats) = render(&Constant(0.5), &domain, &s);
        let p = fb.pixel(4, 4);
        assert_eq!(stats.early_terminated, 0);
        // White emission over black: C = 1 − T in every channel.
        assert!((p[0] - p[3]).abs() < 1e-5);
        alphas.push(p[3]);
    }
    assert!((alphas[0] - alphas[1]).abs() < 1e-3, "{alphas:?}");
    assert!(
        (alphas[0] - expected).abs() < 1e-3,
        "{alphas:?} vs {expected}"
    );
    assert!(
        (alphas[1] - expected).abs() < 1e-3,
        "{alphas:?} vs {expected}"
    );
    // A step that does not divide the path is off by at most half a step of material.
    let half_step = 1.0 - (1.0 - a).powf(0.5 * 0.3);
    assert!((alphas[2] - expected).abs() < half_step, "{alphas:?}");

    // An explicit opacity unit: a = 0.5 per world unit over length 2 gives T = 0.25.
    s.transfer = TransferFunction::constant([1.0, 1.0, 1.0, 0.5]).unwrap();
    s.opacity_unit = Some(1.0);
    for step in [0.25, 1.0] {
        s.step = step;
        let (fb, _) = render(&Constant(0.5), &domain, &s);
        assert!((fb.pixel(4, 4)[3] - 0.75).abs() < 1e-4);
    }
}

#[test]
fn early_termination_happens_and_is_counted() {
    let domain = cube(0.1);
    let mut s = RenderSettings::new(
        9,
        9,
        TransferFunction::constant([1.0, 0.0, 0.0, 0.5]).unwrap(),
    );
    axis_view(&mut s);
    let view = s.camera.view(&domain, s.width, s.height);
    let mut hitting = 0;
    let mut full_samples = 0;
    for y in 0..s.height {
        for x in 0..s.width {
            if let Some(seg) = pixel_segment(&view, &domain, &s, x, y) {
                let n = seg.samples().count() as u64;
                hitting += (n > 0) as u64;
                full_samples += n;
            }
        }
    }
    let (fb, stats) = render(&Constant(0.5), &domain, &s);
    assert!(hitting > 0);
    assert_eq!(stats.rays, 81);
    assert_eq!(stats.early_terminated, hitting);
    assert!(
        stats.samples < full_samples / 2,
        "{} of {full_samples}",
        stats.samples
    );
    let p = fb.pixel(4, 4);
    assert!(p[3] >= EARLY && p[3] < 0.999 && (p[0] - p[3]).abs() < 1e-6);
}

const EARLY: f32 = integrate::EARLY_TERMINATION_OPACITY;

#[test]
fn mip_of_the_sphere_is_its_maximum_along_the_ray() {
    let domain = cube(2.0 / 64.0);
    let sphere = Analytic(Signal::Sphere);
    let s = identity(31, 21, Mode::Mip);
    let (fb, stats) = render(&sphere, &domain, &s);
    assert_eq!(stats.gradient_evals, 0);
    let view = s.camera.view(&domain, s.width, s.height);
    for (x, y) in [(15, 10), (12, 8), (20, 14)] {
        let seg = pixel_segment(&view, &domain, &s, x, y).unwrap();
        let max = seg
            .samples()
            .map(|(_, p)| sphere.value(p))
            .fold(f32::NEG_INFINITY, f32::max);
        let p = fb.pixel(x, y);
        // Identity TF: rgba = (v, v, v, v); over black the pixel is (v², v², v², v).
        assert_eq!(p[3], max);
        assert!((p[0] - max * max).abs() < 1e-6);
    }
    // The centre ray passes through the origin: its maximum is within half a step of 1.
    let centre = fb.pixel(15, 10)[3];
    assert!(
        centre > 1.0 - 0.5 * s.world_step(&domain) - 1e-4,
        "{centre}"
    );
}

#[test]
fn minip_and_average_of_a_linear_ramp() {
    let domain = cube(0.1);
    let mut s = identity(9, 9, Mode::Average);
    axis_view(&mut s);
    // Along the centre ray (y = z = 0, x from 1 down to −1): f = ½ + x/6.
    let (fb, _) = render(&Analytic(Signal::Ramp), &domain, &s);
    assert!((fb.pixel(4, 4)[3] - 0.5).abs() < 1e-5);
    s.mode = Mode::Minip;
    let (fb, _) = render(&Analytic(Signal::Ramp), &domain, &s);
    let last_x = -1.0 + 0.5 * s.world_step(&domain);
    assert!((fb.pixel(4, 4)[3] - (0.5 + last_x / 6.0)).abs() < 1e-5);
}

#[test]
fn iso_hits_lie_on_the_sphere() {
    let domain = cube(2.0 / 64.0);
    let sphere = Analytic(Signal::Sphere);
    let mut s = identity(33, 33, Mode::Iso);
    s.iso = 0.5;
    s.background = [0.1, 0.2, 0.3];
    let (fb, stats) = render(&sphere, &domain, &s);
    let mut hits = 0;
    for y in 0..s.height {
        for x in 0..s.width {
            match first_hit(&sphere, &domain, &s, x, y) {
                Some(hit) => {
                    hits += 1;
                    assert!((hit.point.length() - 0.5).abs() < 1e-3, "{hit:?}");
                    assert_eq!(fb.pixel(x, y), [0.85, 0.85, 0.85, 1.0]);
                }
                None => assert_eq!(fb.pixel(x, y), [0.1, 0.2, 0.3, 0.0]),
            }
        }
    }
    assert!(hits > 50, "{hits}");
    assert_eq!(stats.iso_hits, hits);
    assert_eq!(stats.gradient_evals, 0);
    // The centre ray hits the sphere's near pole: depth from the eye = eye distance − ½ (the
    // ray starts nearer than the eye, camera.rs "Far cameras", so depth is measured from the
    // hit point, not taken from `t`).
    let hit = first_hit(&sphere, &domain, &s, 16, 16).unwrap();
    let eye = s.camera.eye(&domain);
    let depth = (hit.point - eye).length();
    assert!(
        (depth - (eye.length() - 0.5)).abs() < 1e-3,
        "{} vs {}",
        depth,
        eye.length() - 0.5
    );

    // Shaded: one gradient per hit.
    s.shading = Some(Phong::default());
    let (_, shaded) = render(&sphere, &domain, &s);
    assert_eq!(shaded.iso_hits, hits);
    assert_eq!(shaded.gradient_evals, hits);
}

#[test]
fn gradients_are_evaluated_only_when_shading_asks_for_them() {
    let domain = cube(2.0 / 32.0);
    let ml = Analytic(Signal::ML);
    let mut s = RenderSettings::new(24, 20, hiding_low_values());
    for mode in Mode::ALL {
        s.mode = mode;
        let (_, stats) = render(&ml, &domain, &s);
        assert_eq!(stats.gradient_evals, 0, "{mode}");
        assert!(stats.samples > 0, "{mode}");
    }
    s.mode = Mode::Dvr;
    s.shading = Some(Phong::default());
    let (_, stats) = render(&ml, &domain, &s);
    assert!(stats.gradient_evals > 0);
    // Transparent samples (values below 0.3) are never shaded.
    assert!(stats.gradient_evals < stats.samples, "{stats:?}");
    for mode in [Mode::Mip, Mode::Minip, Mode::Average] {
        s.mode = mode;
        assert_eq!(render(&ml, &domain, &s).1.gradient_evals, 0, "{mode}");
    }
}

fn shaded_jittered_ml() -> (Analytic, Domain, RenderSettings) {
    let mut s = RenderSettings::new(37, 29, hiding_low_values());
    s.shading = Some(Phong::default());
    s.jitter = true;
    s.frame = 7;
    s.background = [0.05, 0.05, 0.1];
    (Analytic(Signal::ML), cube(2.0 / 32.0), s)
}

fn bits(fb: &Framebuffer) -> Vec<u32> {
    fb.pixels.iter().flatten().map(|v| v.to_bits()).collect()
}

#[test]
fn images_are_bit_identical_for_any_thread_count() {
    let (ml, domain, s) = shaded_jittered_ml();
    let on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render(&ml, &domain, &s))
    };
    let (a, sa) = on(1);
    for threads in [2, 3] {
        let (b, sb) = on(threads);
        assert_eq!(bits(&a), bits(&b), "{threads} threads");
        assert_eq!(sa, sb);
    }
}

#[test]
fn jitter_changes_the_image_deterministically() {
    let (ml, domain, mut s) = shaded_jittered_ml();
    let (a, sa) = render(&ml, &domain, &s);
    let (b, sb) = render(&ml, &domain, &s);
    assert_eq!(a.to_srgb8(), b.to_srgb8());
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(sa, sb);
    s.frame = 8;
    let (c, _) = render(&ml, &domain, &s);
    assert_ne!(bits(&a), bits(&c));
    s.jitter = false;
    let (d, _) = render(&ml, &domain, &s);
    assert_ne!(bits(&a), bits(&d));
    // Without jitter the frame number does not matter.
    s.frame = 0;
    assert_eq!(bits(&d), bits(&render(&ml, &domain, &s).0));
}

#[test]
fn missing_rays_show_the_background_and_take_no_samples() {
    let domain = cube(0.1);
    let mut s = RenderSettings::new(
        20,
        10,
        TransferFunction::constant([1.0, 0.0, 0.0, 0.2]).unwrap(),
    );
    s.camera.fov_deg = 120.0;
    s.background = [0.2, 0.4, 0.6];
    let (fb, stats) = render(&Constant(0.5), &domain, &s);
    assert_eq!(stats.rays, 200);
    assert_eq!(fb.pixel(0, 0), [0.2, 0.4, 0.6, 0.0]);
    assert_eq!(fb.pixel(19, 9), [0.2, 0.4, 0.6, 0.0]);
    let view = s.camera.view(&domain, s.width, s.height);
    let expected: u64 = (0..10)
        .flat_map(|y| (0..20).map(move |x| (x, y)))
        .filter_map(|(x, y)| pixel_segment(&view, &domain, &s, x, y))
        .map(|seg| seg.samples().count() as u64)
        .sum();
    assert_eq!(stats.samples, expected);
    // The PNG bytes of a background pixel are its sRGB encoding.
    let rgb = fb.to_srgb8();
    assert_eq!(
        &rgb[..3],
        &[film::srgb8(0.2), film::srgb8(0.4), film::srgb8(0.6)]
    );
}

#[test]
fn invalid_settings_are_errors_not_hangs() {
    let domain = cube(0.1);
    let good = RenderSettings::new(4, 4, TransferFunction::ramp(0.0, 1.0).unwrap());
    let mut s = good.clone();
    s.step = 0.0;
    assert!(matches!(
        try_render(&Constant(0.5), &domain, &s),
        Err(SettingsError::Value { .. })
    ));
    let mut s = good.clone();
    s.transfer.points.reverse();
    assert!(matches!(
        try_render(&Constant(0.5), &domain, &s),
        Err(SettingsError::Transfer(TfError::Unsorted { .. }))
    ));
    let mut s = good.clone();
    s.width = 0;
    assert!(try_render(&Constant(0.5), &domain, &s).is_err());
    let flat = Domain::new(Vec3::ONE, Vec3::ONE, 0.1);
    assert!(matches!(
        try_render(&Constant(0.5), &flat, &good),
        Err(SettingsError::Domain(_))
    ));
    assert!(try_render(&Constant(0.5), &domain, &good).is_ok());
}
