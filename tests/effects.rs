//! The effects a scene can call for, against what they must compute: Beer–Lambert shadows
//! through a uniform slab, the disc a clip plane cuts from a sphere, the ambient visibility of a
//! flat opaque half-space, and counters that move with their effect and nothing else.

use bravais::pipeline::render_plan;
use bravais::recon::Sampler;
use bravais::render::light::{Light, LightKind};
use bravais::render::shadow::LightGrid;
use bravais::render::{
    self, Camera, ControlPoint, Domain, EffectSpec, LightMethod, Mode, OcclusionSpec, Prepared,
    Projection, RenderSettings, Stats, TransferFunction, try_render_with,
};
use bravais::scene::Scene;
use glam::Vec3;

/// A field given by a function, with no gradient.
struct Field(fn(Vec3) -> f32);
impl Sampler for Field {
    fn value(&self, p: Vec3) -> f32 {
        (self.0)(p)
    }
    fn gradient(&self, _: Vec3) -> Vec3 {
        Vec3::ZERO
    }
}

fn cp(value: f32, rgba: [f32; 4]) -> ControlPoint {
    ControlPoint { value, rgba }
}

fn top_camera() -> Camera {
    Camera {
        azimuth_deg: 0.0,
        elevation_deg: 90.0,
        distance: 3.0,
        fov_deg: 30.0,
        projection: Projection::Orthographic,
        roll_deg: 0.0,
    }
}

/// The slab `0 ≤ z ≤ 0.4` of value ½ (opacity 0.1 per 0.1 of length, black) above the opaque
/// white wall `z < −½`, lit from straight above; the camera looks straight down.
#[test]
fn a_uniform_slab_between_a_light_and_a_wall_gives_beer_lambert_transmittance() {
    let field = Field(|p| {
        if p.z < -0.5 {
            1.0
        } else if (0.0..=0.4).contains(&p.z) {
            0.5
        } else {
            0.0
        }
    });
    let domain = Domain::new(Vec3::splat(-1.0), Vec3::splat(1.0), 2.0 / 64.0);
    let tf = TransferFunction::new(vec![
        cp(0.0, [0.0, 0.0, 0.0, 0.0]),
        cp(0.5, [0.0, 0.0, 0.0, 0.1]),
        cp(0.99, [0.0, 0.0, 0.0, 0.1]),
        cp(1.0, [1.0, 1.0, 1.0, 1.0]),
    ])
    .unwrap();
    let mut s = RenderSettings::new(9, 9, tf);
    s.camera = top_camera();
    s.mode = Mode::Dvr;
    s.opacity_unit = Some(0.1);
    // Δs = 0.002: one sample more or less in the slab changes T by 0.2 %
    s.step = 0.002 / domain.h_cc;
    s.termination = 1.0;
    s.table = false;
    s.lights = vec![Light {
        kind: LightKind::Directional {
            direction: -Vec3::Z,
        },
        color: [1.0; 3],
        intensity: 1.0,
    }];
    let exact = 0.9f32.powf(0.4 / 0.1);
    let centre = |s: &RenderSettings, prepared: &Prepared| {
        let (img, stats) = try_render_with(&field, &domain, s, prepared).unwrap();
        (img.pixels[4 * 9 + 4][0], stats)
    };
    // Unlit (shadows off): the pixel is the view's transmittance through the slab times white.
    let (seen, off) = centre(&s, &Prepared::default());
    assert_eq!(off.shadow_lookups + off.shadow_samples, 0);
    let phong = render::Phong::default();
    let (ka, kd) = (phong.ambient, phong.diffuse);
    for (method, resolution) in [(LightMethod::Rays, 0), (LightMethod::Volume, 65)] {
        s.shadows = Some(EffectSpec {
            method,
            resolution: resolution.max(2),
        });
        let clip = s.clip.in_frame(domain.frame, domain.shift);
        let grids: Vec<LightGrid> = if method == LightMethod::Volume {
            let lit = render::lighting_of(&domain, &s, &clip, &Prepared::default()).unwrap();
            lit.shadow_volumes(&field, resolution).0
        } else {
            Vec::new()
        };
        let prepared = Prepared {
            shadows: &grids,
            ..Prepared::default()
        };
        let (lit, stats) = centre(&s, &prepared);
        // unshaded: c = base·(k_a + k_d·S)/(k_a + k_d), seen through the slab
        let shadow = ((lit / seen) * (ka + kd) - ka) / kd;
        assert!(
            (shadow - exact).abs() <= 0.01 * exact,
            "{method}: transmittance {shadow}, Beer-Lambert {exact}"
        );
        assert!(stats.shadow_lookups > 0);
        assert_eq!(stats.shadow_samples > 0, method == LightMethod::Rays);
        assert_eq!(stats.samples, off.samples);
    }
}

/// A plane through the centre of the ball `r ≤ ½` (iso ½ of `1 − r`), keeping `z ≤ 0`, seen from
/// straight above: every hit is a cap on the plane, and the caps fill the same disc the ball's
/// silhouette does.
#[test]
fn a_clip_plane_through_a_sphere_shows_the_disc() {
    let ball = Field(|p| 1.0 - p.length());
    let domain = Domain::new(Vec3::splat(-1.0), Vec3::splat(1.0), 2.0 / 64.0);
    let mut s = RenderSettings::new(64, 64, TransferFunction::ramp(0.0, 1.0).unwrap());
    s.camera = top_camera();
    s.mode = Mode::Iso;
    s.iso = 0.5;
    let (_, whole) = render::try_render(&ball, &domain, &s).unwrap();
    s.clip = render::clip::Clip::new(
        &[render::clip::HalfSpace::through(Vec3::ZERO, -Vec3::Z)],
        None,
    );
    let (img, cut) = render::try_render(&ball, &domain, &s).unwrap();
    assert!(whole.iso_hits > 200 && whole.capped_rays == 0, "{whole:?}");
    assert_eq!(cut.capped_rays, cut.iso_hits, "every hit is on the cap");
    let d = cut.iso_hits.abs_diff(whole.iso_hits);
    assert!(
        d * 100 <= whole.iso_hits,
        "cap disc {} pixels, silhouette {}",
        cut.iso_hits,
        whole.iso_hits
    );
    assert!(
        cut.clipped_rays >= cut.iso_hits,
        "every hit ray starts at the plane"
    );
    for y in 0..64 {
        for x in 0..64 {
            if let Some(h) = render::first_hit(&ball, &domain, &s, x, y) {
                assert!(h.point.z.abs() < 1e-5, "{x},{y}: hit at {}", h.point);
                assert!(h.point.truncate().length() <= 0.5 + 1e-3);
                assert_eq!(h.normal, Some(-Vec3::Z));
                // unshaded cap: the iso colour
                assert_eq!(img.pixels[(y * 64 + x) as usize][0], s.iso_color[0]);
            }
        }
    }
}

/// A point on the face of the opaque half-space `x < 0`, lit only by ambient occlusion: half of
/// the (antipodal) directions are blocked at once, so the visibility is ½.
#[test]
fn occlusion_on_a_flat_opaque_half_space_is_one_half() {
    let wall = Field(|p| if p.x < 0.0 { 1.0 } else { 0.0 });
    let domain = Domain::new(Vec3::splat(-1.0), Vec3::splat(1.0), 2.0 / 64.0);
    let mut s = RenderSettings::new(16, 16, TransferFunction::ramp(0.0, 1.0).unwrap());
    // eye on +x, looking at the face x = 0
    s.camera = Camera {
        elevation_deg: 0.0,
        azimuth_deg: 0.0,
        projection: Projection::Orthographic,
        fov_deg: 20.0,
        ..Camera::default()
    };
    s.mode = Mode::Iso;
    s.iso = 0.5;
    let (flat, _) = render::try_render(&wall, &domain, &s).unwrap();
    for directions in [8, 16, 32] {
        s.occlusion = Some(OcclusionSpec {
            radius: 0.2,
            directions,
            run: EffectSpec {
                method: LightMethod::Rays,
                resolution: 2,
            },
        });
        let (img, stats) = render::try_render(&wall, &domain, &s).unwrap();
        let phong = render::Phong::default();
        let (ka, kd) = (phong.ambient, phong.diffuse);
        for (p, q) in img.pixels.iter().zip(&flat.pixels) {
            // unshaded: c = base·(k_a·A + k_d)/(k_a + k_d)
            let a = ((p[0] / q[0]) * (ka + kd) - kd) / ka;
            assert!((a - 0.5).abs() < 1e-3, "{directions} directions: {a}");
        }
        assert_eq!(stats.ao_lookups, stats.iso_hits);
        // 8 samples per direction, fewer where a direction leaves the domain
        assert!(stats.ao_samples <= stats.iso_hits * 8 * directions as u64);
        assert!(stats.ao_samples > stats.iso_hits * 4 * directions as u64);
    }
}

const BASE: &str = r#"
[volume]
signal = "ml"
lattice = "bcc"
samples = 24000
[render]
size = [32, 32]
"#;

fn stats(text: &str) -> (Stats, Vec<String>) {
    let plan = Scene::parse(&format!("{BASE}{text}"))
        .unwrap()
        .plan()
        .unwrap_or_else(|e| panic!("{text}: {e}"));
    let names = plan
        .effects()
        .names()
        .into_iter()
        .map(String::from)
        .collect();
    (render_plan(&plan).stats, names)
}

/// The counters of the effects themselves (zero when they are off).
fn effect_counters(s: &Stats) -> [u64; 8] {
    [
        s.clipped_rays,
        s.capped_rays,
        s.light_evals,
        s.shadow_lookups,
        s.shadow_samples,
        s.ao_lookups,
        s.ao_samples,
        s.tf2d_lookups,
    ]
}

/// Everything else a frame counts.
fn march_counters(s: &Stats) -> [u64; 6] {
    [
        s.rays,
        s.samples,
        s.gradient_evals,
        s.early_terminated,
        s.skipped_samples,
        s.iso_hits,
    ]
}

#[test]
fn turning_an_effect_on_moves_its_counters_and_nothing_else() {
    let light = "[[lights]]\ntype = \"directional\"\ndirection = [-0.5, -0.3, -1.0]\n";
    for mode in ["dvr", "iso"] {
        let head = format!("mode = \"{mode}\"\n[lighting]\nshading = \"phong\"\n");
        let (base, names) = stats(&head);
        assert_eq!(effect_counters(&base), [0; 8], "{mode}: {names:?}");
        for e in ["lights", "shadows", "ambient-occlusion", "clipping"] {
            assert!(!names.contains(&e.to_string()));
        }
        // a light instead of the headlight
        let (lit, names) = stats(&format!("{head}{light}"));
        assert!(names.contains(&"lights".into()));
        assert!(lit.light_evals > 0);
        assert_eq!(march_counters(&lit), march_counters(&base), "{mode} lights");
        assert_eq!(effect_counters(&lit)[3..], [0; 5]);
        // shadows from it, both methods
        for method in ["volume", "rays"] {
            let (sh, names) = stats(&format!(
                "{head}{light}[shadows]\nmethod = \"{method}\"\nresolution = 16\n"
            ));
            assert!(names.contains(&"shadows".into()), "{names:?}");
            assert!(sh.shadow_lookups > 0);
            assert_eq!(sh.shadow_samples > 0, method == "rays");
            assert_eq!(march_counters(&sh), march_counters(&base), "{mode} shadows");
            assert_eq!(sh.light_evals, lit.light_evals);
            assert_eq!(effect_counters(&sh)[5..], [0; 3]);
            // occlusion, on the headlight
            let (ao, names) = stats(&format!(
                "{head}[occlusion]\nmethod = \"{method}\"\nresolution = 16\nradius = 0.2\ndirections = 4\n"
            ));
            assert!(names.contains(&"ambient-occlusion".into()));
            assert!(ao.ao_lookups > 0);
            assert_eq!(ao.ao_samples > 0, method == "rays");
            assert_eq!(
                march_counters(&ao),
                march_counters(&base),
                "{mode} occlusion"
            );
            assert_eq!(effect_counters(&ao)[..2], [0; 2]);
            assert_eq!(effect_counters(&ao)[3..5], [0; 2]);
        }
        // clipping shortens the rays: fewer samples, the clipped rays counted
        let (cut, names) = stats(&format!(
            "{head}[clip]\nplanes = [{{ normal = [1.0, 0.0, 0.0], point = [0.2, 0.0, 0.0] }}]\n"
        ));
        assert!(names.contains(&"clipping".into()));
        assert!(
            cut.clipped_rays > 0
                && cut.samples + cut.skipped_samples < base.samples + base.skipped_samples
        );
        assert_eq!(effect_counters(&cut)[2..], [0; 6]);
    }
    // the 2D transfer function (DVR): its lookups, and gradients even unshaded
    let (flat, _) = stats("mode = \"dvr\"\n[lighting]\nshading = \"none\"\n");
    assert_eq!(flat.gradient_evals, 0);
    let (g, names) = stats(
        "mode = \"dvr\"\n[lighting]\nshading = \"none\"\n[transfer]\ngradient = [0.0, 0.3]\n",
    );
    assert!(names.contains(&"gradient-opacity".into()));
    assert!(g.tf2d_lookups > 0 && g.gradient_evals > 0);
    assert_eq!(effect_counters(&g)[..7], [0; 7]);
}

#[test]
fn effects_a_scene_cannot_run_are_refused_or_warned() {
    let plan = |t: &str| Scene::parse(&format!("{BASE}{t}")).unwrap().plan();
    let err = plan("mode = \"dvr\"\n[shadows]\n")
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("no light casts them"), "{err}");
    let err = plan("[clip]\nplanes = [{ normal = [0.0, 0.0, 0.0], point = [0.0, 0.0, 0.0] }]\n")
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("clip.planes[0]"), "{err}");
    let err = plan("[[lights]]\ntype = \"spot\"\n")
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("unknown light type 'spot'"), "{err}");
    let err = plan("[occlusion]\ndirections = 3\n")
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("must be even"), "{err}");
    let err = plan("[transfer]\ngradient = [0.1, 0.2]\nboxes = [{ value = [0.0, 1.0], gradient = [0.0, 1.0], rgba = [1.0, 1.0, 1.0, 1.0] }]\n")
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("give one of gradient, boxes and image"),
        "{err}"
    );
    let p = plan("mode = \"mip\"\n[occlusion]\n").unwrap();
    assert!(
        p.warnings()
            .iter()
            .any(|w| w.contains("occlusion: mode mip is not lit"))
    );
    assert!(p.effects().names().is_empty() || !p.effects().names().contains(&"ambient-occlusion"));
}

#[test]
fn profile_prices_each_effect_and_restores_the_plan() {
    let text = format!(
        "{BASE}mode = \"dvr\"\n[lighting]\nshading = \"phong\"\n[[lights]]\ntype = \"point\"\nposition = [2.0, 2.0, 2.0]\n[shadows]\nresolution = 16\n[clip]\nbox = {{ min = [-0.8, -0.8, -0.8], max = [0.8, 0.8, 0.5] }}\n"
    );
    let mut plan = Scene::parse(&text).unwrap().plan().unwrap();
    let before = plan.effects();
    let image = render_plan(&plan).image;
    let p = bravais::profile::profile(&mut plan, 1);
    let names: Vec<&str> = p.effect_costs.iter().map(|c| c.effect.as_str()).collect();
    assert_eq!(names, ["shadows", "lights", "clipping"]);
    let clip = &p.effect_costs[2];
    assert!(clip.samples < 0 && clip.work > 0, "{clip:?}");
    assert!(p.effect_costs[0].build_ms.is_some() && p.effect_costs[0].work > 0);
    assert_eq!(plan.effects(), before);
    assert_eq!(render_plan(&plan).image.pixels, image.pixels);
}
