//! Properties of the renderer over random scenes: random lattice, filter, mode, shading,
//! transfer function, camera, step and jitter, on small random volumes (1 to 6 samples per
//! axis). Each property checks every pixel of a 12×10 frame:
//!
//! 1. every pixel is finite, colour ≥ 0, alpha in [0, 1];
//! 2. the packet (SIMD) kernels draw the scalar reference's image (≤ 2/255 in sRGB);
//! 3. with early termination off, more opacity never lowers a pixel's alpha (DVR);
//! 4. MIP is at least the transfer function of every sample on the ray;
//! 5. images are continuous in the camera: turning it by 10⁻³ degree changes the image by a
//!    mean of at most 2/255 (nearest neighbour and the isosurface have jumps, so the mean, not
//!    the maximum).
//!
//! CI runs 2000 cases per property (10 000 in all, about a second). The long run, 20 000 per
//! property (100 000 in all, about 10 s on this 2-core machine):
//!
//! ```text
//! BRAVAIS_PROPTEST_CASES=20000 cargo test --release --test properties
//! ```

use bravais::harness::check_frame;
use bravais::lattice::Lattice;
use bravais::pipeline::render_plan;
use bravais::recon::build::{Inputs, SamplerVisitor, dispatch};
use bravais::recon::{FilterKind, Sampler};
use bravais::render::{Framebuffer, pixel_segment};
use bravais::scene::{Plan, Scene};
use bravais::volume::{Layout, Normalize, RawSamples, Volume};
use proptest::prelude::*;

mod common;
use common::rng::Rng;

fn cases() -> u32 {
    std::env::var("BRAVAIS_PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2000)
}

/// One random scene and volume.
#[derive(Clone, Debug)]
struct Case {
    lattice: Lattice,
    filter: usize,
    mode: &'static str,
    shading: bool,
    dims: [usize; 3],
    values: Vec<f32>,
    /// Control points `[value, r, g, b, a]`, sorted by value.
    points: Vec<[f32; 5]>,
    azimuth: f32,
    elevation: f32,
    distance: f32,
    fov: f32,
    ortho: bool,
    step: f32,
    jitter: bool,
}

fn case() -> impl Strategy<Value = Case> {
    let lattice = prop_oneof![Just(Lattice::Cc), Just(Lattice::Bcc), Just(Lattice::Fcc)];
    let mode = prop_oneof![
        Just("dvr"),
        Just("mip"),
        Just("minip"),
        Just("average"),
        Just("iso"),
        Just("slice")
    ];
    let dims = [1usize..7, 1usize..7, 1usize..7];
    let point = (
        0.0f32..=1.0,
        0.0f32..=1.0,
        0.0f32..=1.0,
        0.0f32..=1.0,
        0.0f32..=1.0,
    );
    let points = proptest::collection::vec(point, 1..5).prop_map(|v| {
        let mut p: Vec<[f32; 5]> = v
            .into_iter()
            .map(|(a, b, c, d, e)| [a, b, c, d, e])
            .collect();
        p.sort_by(|a, b| a[0].total_cmp(&b[0]));
        p
    });
    (
        (lattice, 0usize..8, mode, any::<bool>(), dims, points),
        (
            -360.0f32..360.0,
            -90.0f32..=90.0,
            0.2f32..10.0,
            1.0f32..170.0,
            any::<bool>(),
            0.1f32..2.0,
            any::<bool>(),
        ),
        any::<u64>(),
    )
        .prop_map(
            |(
                (lattice, filter, mode, shading, dims, points),
                (azimuth, elevation, distance, fov, ortho, step, jitter),
                seed,
            )| {
                let n = dims.iter().product::<usize>() * lattice.cosets();
                let mut rng = Rng::new(seed | 1);
                let values = (0..n).map(|_| rng.f32()).collect();
                Case {
                    lattice,
                    filter,
                    mode,
                    shading,
                    dims,
                    values,
                    points,
                    azimuth,
                    elevation,
                    distance,
                    fov,
                    ortho,
                    step,
                    jitter,
                }
            },
        )
}

impl Case {
    fn filter_name(&self) -> &'static str {
        let names: Vec<&str> = FilterKind::names_for(self.lattice)
            .into_iter()
            .filter(|n| *n != "analytic")
            .collect();
        names[self.filter % names.len()]
    }

    fn volume(&self) -> Volume {
        Volume::new(
            self.lattice,
            self.dims,
            [1.0; 3],
            [0.0; 3],
            Layout::default_for(self.lattice),
            &RawSamples::F32(self.values.clone()),
            Normalize::Fixed(0.0, 1.0),
        )
        .unwrap()
    }

    /// The scene text, with `alpha_scale` applied to every control point's alpha and the camera
    /// turned by `d_azimuth` degrees.
    fn scene(&self, alpha_scale: f32, d_azimuth: f32, termination: f32) -> Scene {
        let pts: Vec<String> = self
            .points
            .iter()
            .map(|p| {
                format!(
                    "[{}, {}, {}, {}, {}]",
                    p[0],
                    p[1],
                    p[2],
                    p[3],
                    (p[4] * alpha_scale).min(1.0)
                )
            })
            .collect();
        let text = format!(
            "[render]\nmode = \"{}\"\nfilter = \"{}\"\nsize = [12, 10]\nstep = {}\njitter = {}\ntermination = {termination}\niso = 0.5\n\
             [camera]\nazimuth = {}\nelevation = {}\ndistance = {}\nfov = {}\nprojection = \"{}\"\n\
             [transfer]\npoints = [{}]\n[lighting]\nshading = \"{}\"\n",
            self.mode,
            self.filter_name(),
            self.step,
            self.jitter,
            self.azimuth + d_azimuth,
            self.elevation,
            self.distance,
            self.fov,
            if self.ortho {
                "orthographic"
            } else {
                "perspective"
            },
            pts.join(", "),
            if self.shading { "phong" } else { "none" },
        );
        Scene::parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"))
    }

    fn plan(&self, alpha_scale: f32, d_azimuth: f32, termination: f32) -> Plan {
        self.scene(alpha_scale, d_azimuth, termination)
            .plan_volume(self.volume(), None)
            .unwrap_or_else(|e| panic!("{e}"))
    }
}

fn srgb_max_diff(a: &Framebuffer, b: &Framebuffer) -> u8 {
    a.to_srgb8()
        .iter()
        .zip(b.to_srgb8())
        .map(|(x, y)| x.abs_diff(y))
        .max()
        .unwrap_or(0)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn pixels_are_finite_and_in_range(c in case()) {
        let p = c.plan(1.0, 0.0, 0.99);
        check_frame(&render_plan(&p).image);
    }

    #[test]
    fn simd_draws_the_scalar_reference_image(c in case()) {
        let mut p = c.plan(1.0, 0.0, 0.99);
        let fast = render_plan(&p).image;
        p.set_reference(true);
        let reference = render_plan(&p).image;
        check_frame(&reference);
        let d = srgb_max_diff(&fast, &reference);
        prop_assert!(d <= 2, "packet vs reference: {}/255", d);
    }

    #[test]
    fn more_opacity_never_lowers_alpha(c in case(), k in 1.0f32..8.0) {
        let mut c = c;
        c.mode = "dvr";
        let lo = render_plan(&c.plan(1.0, 0.0, 1.0)).image;
        let hi = render_plan(&c.plan(k, 0.0, 1.0)).image;
        for (i, (a, b)) in lo.pixels.iter().zip(&hi.pixels).enumerate() {
            prop_assert!(b[3] >= a[3] - 1e-5, "pixel {}: alpha {} fell to {} at {}x opacity", i, a[3], b[3], k);
        }
    }

    #[test]
    fn mip_is_at_least_every_sample_on_the_ray(c in case()) {
        let mut c = c;
        c.mode = "mip";
        // A grey ramp: the pixel is the transfer function of the largest sample, so its red is
        // at least every sample's value (clamped to [0, 1]).
        c.points = vec![[0.0, 0.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0, 1.0, 1.0]];
        let p = c.plan(1.0, 0.0, 0.99);
        let image = render_plan(&p).image;
        let inputs = Inputs {
            volume: p.volume(),
            signal: None,
            gradients: None,
            records: None,
            coefficients: p.coefficients(),
        };
        struct Bound<'a>(&'a Plan, &'a Framebuffer);
        impl SamplerVisitor for Bound<'_> {
            type Output = Result<(), String>;
            fn visit<S: Sampler>(self, s: &S) -> Self::Output {
                let (plan, image) = (self.0, self.1);
                let st = plan.settings();
                let d = plan.domain();
                let view = st.camera.view(d, st.width, st.height);
                for y in 0..st.height {
                    for x in 0..st.width {
                        let Some(seg) = pixel_segment(&view, d, st, x, y) else { continue };
                        let px = image.pixel(x, y);
                        for (t, p) in seg.samples() {
                            let v = s.value(p).clamp(0.0, 1.0);
                            if px[0] + 1e-5 < v {
                                return Err(format!("pixel ({x}, {y}): MIP {} below the sample {v} at t = {t}", px[0]));
                            }
                        }
                    }
                }
                Ok(())
            }
        }
        let r = dispatch(&inputs, p.filter(), p.gradient(), Bound(&p, &image)).unwrap();
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// Except slices: a plane seen nearly edge-on moves its ray hits by an unbounded amount per
    /// degree of turn, so a slice image is not continuous in the camera there.
    #[test]
    fn images_are_continuous_in_the_camera(c in case()) {
        prop_assume!(c.mode != "slice");
        let a = render_plan(&c.plan(1.0, 0.0, 0.99)).image;
        let b = render_plan(&c.plan(1.0, 1e-3, 0.99)).image;
        let (x, y) = (a.to_srgb8(), b.to_srgb8());
        let mean = x.iter().zip(&y).map(|(p, q)| p.abs_diff(*q) as f64).sum::<f64>() / x.len() as f64;
        prop_assert!(mean <= 2.0, "a 1e-3 degree turn changed the image by a mean of {:.2}/255", mean);
    }
}
