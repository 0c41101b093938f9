//! Hard cases: one named test per case of docs/STABILITY.md. Each renders on the CPU (the packet
//! kernels, and the scalar reference where the case is about integration), checks that every
//! pixel is finite with colour ≥ 0 and alpha in [0, 1], and then the picture property the case
//! promises. Where the GPU twin draws the same case (every case here: the twin has the whole
//! matrix of tests/gpu.rs), it renders too and must pass the same checks and agree with the CPU
//! (`Gpu::Equal`: tests/gpu.rs's tolerance, 2/255 max; `Gpu::Mean`: cases where a ray may hit or
//! miss by one rounding, mean 0.5/255 and at most 2 % of pixels over 2/255).

use bravais::gpu::Gpu;
use bravais::harness::check_frame;
use bravais::lattice::Lattice;
use bravais::pipeline::render_plan;
use bravais::recon::Field;
use bravais::recon::box_spline::BccBoxSpline;
use bravais::recon::dc_spline::{BccDcSpline, FccDcSpline};
use bravais::recon::simd::P8;
use bravais::recon::trilinear::Trilinear;
use bravais::render::{Framebuffer, MAX_SAMPLES_PER_RAY};
use bravais::scene::{Plan, Scene};
use bravais::volume::synth::sample_fn;
use bravais::volume::{Layout, Normalize, RawSamples, Volume};
use glam::Vec3;

mod common;

/// How the GPU image must compare with the CPU one.
#[derive(Clone, Copy, PartialEq)]
enum GpuCmp {
    Equal,
    Mean,
}

fn gpu(test: &str) -> Option<&'static Gpu> {
    common::gpu(test)
}

/// A volume of `lattice` with `dims` per coset, spacing `h`, origin 0, values `f(coset, i, j, k)`
/// used as they are (normalised range fixed to [0, 1]).
fn volume(
    lattice: Lattice,
    dims: [usize; 3],
    h: [f64; 3],
    f: impl Fn(usize, usize, usize, usize) -> f32,
) -> Volume {
    let mut v = Vec::new();
    for c in 0..lattice.cosets() {
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    v.push(f(c, i, j, k));
                }
            }
        }
    }
    Volume::new(
        lattice,
        dims,
        h,
        [0.0; 3],
        Layout::default_for(lattice),
        &RawSamples::F32(v),
        Normalize::Fixed(0.0, 1.0),
    )
    .expect("test volume")
}

/// A scene from TOML text (with the default scene's tables where the text has none).
fn scene(toml: &str) -> Scene {
    Scene::parse(toml).unwrap_or_else(|e| panic!("test scene: {e}\n{toml}"))
}

fn plan(s: &Scene, v: Volume) -> Plan {
    s.plan_volume(v, None)
        .unwrap_or_else(|e| panic!("test plan: {e}"))
}

/// Renders `plan` on the CPU (and the GPU when one is there, compared as `cmp` says), checks
/// every image, and returns the CPU image.
fn render(test: &str, plan: &Plan, cmp: GpuCmp) -> Framebuffer {
    let cpu = render_plan(plan).image;
    check_frame(&cpu);
    if let Some(g) = gpu(test) {
        let gi = g
            .render(plan)
            .unwrap_or_else(|e| panic!("{test}: GPU: {e}"))
            .image;
        check_frame(&gi);
        let (a, b) = (cpu.to_srgb8(), gi.to_srgb8());
        let max = a
            .iter()
            .zip(&b)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0);
        let mean = a
            .iter()
            .zip(&b)
            .map(|(x, y)| x.abs_diff(*y) as f64)
            .sum::<f64>()
            / a.len().max(1) as f64;
        let over = a
            .chunks(3)
            .zip(b.chunks(3))
            .filter(|(p, q)| p.iter().zip(*q).any(|(x, y)| x.abs_diff(*y) > 2))
            .count() as f64
            / (a.len() / 3).max(1) as f64;
        match cmp {
            GpuCmp::Equal => assert!(
                max <= 2 && mean <= 0.25,
                "{test}: GPU differs from CPU: max {max}/255, mean {mean:.3}/255"
            ),
            GpuCmp::Mean => assert!(
                mean <= 0.5 && over <= 0.02,
                "{test}: GPU differs from CPU: mean {mean:.3}/255, {:.1} % over 2/255",
                100.0 * over
            ),
        }
    }
    cpu
}

/// The CPU image of `plan` with the scalar reference integrators.
fn reference(plan: &mut Plan) -> Framebuffer {
    plan.set_reference(true);
    let fb = render_plan(plan).image;
    plan.set_reference(false);
    check_frame(&fb);
    fb
}

fn max_abs(a: &Framebuffer, b: &Framebuffer) -> f32 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0, f32::max)
}

/// A value per lattice column `(i, j)`, the same along z.
fn column(i: usize, j: usize) -> f32 {
    ((i * 7 + j * 13) % 17) as f32 / 16.0
}

/// MIP through a 9×9×9 CC volume, orthographic down −z, with a 9×9 image whose pixel rays pass
/// exactly through the lattice columns `x, y ∈ {0 … 8}`: the outer rows and columns of rays lie
/// on the faces of the box, the corner rays on its edges.
fn column_plan(extra: &str) -> Plan {
    // R = 4√3; the ortho half-height D·R·tan(fov/2) must be 4.5 (pixel pitch 1 on 9 pixels).
    let r = 4.0 * 3f64.sqrt();
    let fov = 2.0 * (4.5 / (3.0 * r)).atan().to_degrees();
    let s = scene(&format!(
        "[render]\nmode = \"mip\"\nsize = [9, 9]\nfilter = \"trilinear\"\nstep = 0.5\n{extra}\n\
         [camera]\nprojection = \"orthographic\"\nazimuth = 0\nelevation = 90\ndistance = 3\nfov = {fov}\n\
         [transfer]\npoints = [[0.0, 0, 0, 0, 1], [1.0, 1, 1, 1, 1]]\n"
    ));
    plan(
        &s,
        volume(Lattice::Cc, [9, 9, 9], [1.0; 3], |_, i, j, _| column(i, j)),
    )
}

/// Image position of lattice column `(i, j)` in [`column_plan`]: looking down −z from azimuth 0,
/// right = +y and up = −x.
fn column_pixel(fb: &Framebuffer, i: usize, j: usize) -> [f32; 4] {
    fb.pixel(j as u32, i as u32)
}

#[test]
fn rays_through_lattice_points_and_planes() {
    let p = column_plan("");
    let fb = render("rays_through_lattice_points_and_planes", &p, GpuCmp::Mean);
    // Every ray runs along a lattice column, where trilinear weights are (1, 0): each sample is
    // the column's value, so the MIP is exactly it (grey ramp transfer function, linear RGB).
    for i in 1..8 {
        for j in 1..8 {
            let px = column_pixel(&fb, i, j);
            assert!(
                (px[0] - column(i, j)).abs() < 1e-4,
                "column ({i}, {j}): {px:?} want {}",
                column(i, j)
            );
        }
    }
}

#[test]
fn rays_grazing_faces_edges_and_corners() {
    let p = column_plan("");
    let fb = render("rays_grazing_faces_edges_and_corners", &p, GpuCmp::Mean);
    // Rows and columns 0 and 8 run on the faces of the box, (0,0), (0,8), (8,0), (8,8) on its
    // edges: the closed box keeps them, so they see their columns like interior rays do.
    for i in 0..9 {
        for j in [0, 8] {
            for (a, b) in [(i, j), (j, i)] {
                let px = column_pixel(&fb, a, b);
                assert!(
                    (px[0] - column(a, b)).abs() < 1e-4 && px[3] == 1.0,
                    "boundary column ({a}, {b}): {px:?} want {}",
                    column(a, b)
                );
            }
        }
    }
    // A 1×1 frame along the body diagonal: its one ray enters the unit box exactly at the corner
    // (1, 1, 1) and leaves at (0, 0, 0); the closed box keeps it, and it crosses the full
    // diagonal √3 of a constant volume.
    let s = scene(
        "[render]\nmode = \"dvr\"\nsize = [1, 1]\ntermination = 1.0\n[camera]\nprojection = \"orthographic\"\n\
         azimuth = 45\nelevation = 35.26439\ndistance = 3\nfov = 1\n\
         [transfer]\npoints = [[0.0, 1, 1, 1, 0.1], [1.0, 1, 1, 1, 0.1]]\n",
    );
    let q = plan(
        &s,
        volume(Lattice::Cc, [2, 2, 2], [1.0; 3], |_, _, _, _| 0.7),
    );
    let a = render("rays_through_corners", &q, GpuCmp::Mean).pixel(0, 0)[3];
    // Midpoint samples t_i = (i + ½)Δs ≤ √3: n of them, each of opacity 1 − 0.9^(Δs/h).
    let ds = q.settings().world_step(q.domain());
    let n = ((3f32.sqrt() / ds - 0.5).floor() + 1.0).max(0.0);
    let want = 1.0 - 0.9f32.powf(n * ds / q.domain().h_cc);
    assert!(
        (a - want).abs() < 1e-4,
        "corner-to-corner ray: alpha {a}, want {want}"
    );
}

#[test]
fn rays_along_the_axes() {
    // Values vary along x only: every ray parallel to x inside the box sees the same samples, so
    // the orthographic view along ±x is one uniform colour over the box's footprint; along y and
    // z each ray sees a single x, so the image is a ramp constant along the image axis that is z
    // or y.
    let v = || {
        volume(Lattice::Cc, [8, 8, 8], [1.0; 3], |_, i, _, _| {
            i as f32 / 7.0
        })
    };
    for (az, el) in [
        (0.0, 0.0),
        (90.0, 0.0),
        (180.0, 0.0),
        (270.0, 0.0),
        (0.0, 90.0),
        (0.0, -90.0),
    ] {
        for proj in ["orthographic", "perspective"] {
            let s = scene(&format!(
                "[render]\nmode = \"mip\"\nsize = [16, 16]\nfilter = \"trilinear\"\n\
                 [camera]\nprojection = \"{proj}\"\nazimuth = {az}\nelevation = {el}\ndistance = 3\nfov = 30\n\
                 [transfer]\npoints = [[0.0, 0, 0, 0, 1], [1.0, 1, 1, 1, 1]]\n"
            ));
            let p = plan(&s, v());
            let name = format!("rays_along_the_axes az {az} el {el} {proj}");
            let fb = render(&name, &p, GpuCmp::Mean);
            let hit: Vec<[f32; 4]> = fb.pixels.iter().copied().filter(|p| p[3] > 0.0).collect();
            assert!(!hit.is_empty(), "{name}: nothing hit");
            if az == 0.0 && el == 0.0 && proj == "orthographic" {
                // Along −x every ray meets the same samples, the first half a step inside the
                // face x = 7, where the field is largest: one uniform value.
                let ds = p.settings().world_step(p.domain());
                let want = (7.0 - 0.5 * ds) / 7.0;
                for px in &hit {
                    assert!((px[0] - want).abs() < 1e-4, "{name}: {px:?}, want {want}");
                }
            }
        }
    }
}

#[test]
fn rays_along_the_body_diagonals() {
    // A cube-symmetric field (distance from the centre) seen along each of the 8 body diagonals:
    // the view is symmetric under the mirror x ↔ y of the volume, which maps the image onto itself
    // mirrored left–right for the diagonals with azimuth 45° or 225°.
    let c = 3.5f32;
    let v = || {
        volume(Lattice::Cc, [8, 8, 8], [1.0; 3], |_, i, j, k| {
            let d = Vec3::new(i as f32 - c, j as f32 - c, k as f32 - c).length();
            1.0 - d / 6.1
        })
    };
    let el = (1.0f64 / 2f64.sqrt()).atan().to_degrees();
    for az in [45.0, 135.0, 225.0, 315.0] {
        for e in [el, -el] {
            let s = scene(&format!(
                "[render]\nmode = \"mip\"\nsize = [17, 17]\nfilter = \"trilinear\"\n\
                 [camera]\nprojection = \"orthographic\"\nazimuth = {az}\nelevation = {e}\ndistance = 3\nfov = 40\n\
                 [transfer]\npoints = [[0.0, 0, 0, 0, 1], [1.0, 1, 1, 1, 1]]\n"
            ));
            let name = format!("rays_along_the_body_diagonals az {az} el {e:.3}");
            let fb = render(&name, &plan(&s, v()), GpuCmp::Mean);
            // The centre ray passes through the cube's centre, where the field is largest.
            let mid = fb.pixel(8, 8);
            // (the 8 samples around the centre are 0.866 away: 1 − 0.866/6.1 = 0.858)
            assert!(mid[0] > 0.85, "{name}: centre {mid:?}");
            for y in 0..17 {
                for x in 0..17 {
                    let (a, b) = (fb.pixel(x, y), fb.pixel(16 - x, y));
                    assert!(
                        (a[0] - b[0]).abs() < 0.02,
                        "{name}: not mirror-symmetric at ({x}, {y}): {a:?} vs {b:?}"
                    );
                }
            }
        }
    }
}

/// DVR of a constant volume with transfer alpha `a` per spacing: a ray crossing length `L` of
/// it ends with alpha `1 − (1 − a)^(L/h)` up to one step.
fn constant_dvr(extra_camera: &str, size: u32) -> (Plan, f32) {
    let a = 0.05f32;
    let s = scene(&format!(
        "[render]\nmode = \"dvr\"\nsize = [{size}, {size}]\nfilter = \"trilinear\"\nstep = 0.25\ntermination = 1.0\n\
         [camera]\n{extra_camera}\n\
         [transfer]\npoints = [[0.0, 1, 1, 1, {a}], [1.0, 1, 1, 1, {a}]]\n"
    ));
    (
        plan(
            &s,
            volume(Lattice::Cc, [9, 9, 9], [0.25; 3], |_, _, _, _| 0.5),
        ),
        a,
    )
}

#[test]
fn camera_inside_the_volume() {
    // Eye at 0.3 R from the centre: inside the box. Every ray starts inside and must exit.
    let (p, a) = constant_dvr("azimuth = 10\nelevation = 5\ndistance = 0.3\nfov = 90", 15);
    let fb = render("camera_inside_the_volume", &p, GpuCmp::Mean);
    let alphas: Vec<f32> = fb.pixels.iter().map(|p| p[3]).collect();
    assert!(alphas.iter().all(|&x| x > 0.0), "a ray from inside missed");
    // The centre ray: from 0.3 R out through the far side. Its length is at least the distance
    // to the nearest face (1 − 0.3·cos…) and at most the half diagonal plus 0.3 R.
    let r = 0.5 * 2.0f32 * 3f32.sqrt();
    let mid = fb.pixel(7, 7)[3];
    let (lo, hi) = (1.0 - 0.3 * r, 1.3 * r);
    let alpha = |l: f32| 1.0 - (1.0 - a).powf(l / 0.25);
    assert!(
        mid >= alpha(lo - 0.25) && mid <= alpha(hi + 0.25),
        "centre alpha {mid} outside [{}, {}]",
        alpha(lo),
        alpha(hi)
    );
}

#[test]
fn camera_on_the_boundary() {
    // Eye on the face x = max of the box [0, 2]³ (R = √3, distance D = 1/√3 puts it there up to
    // rounding): the centre ray crosses the whole box, length 2.
    let (p, a) = constant_dvr(
        &format!(
            "azimuth = 0\nelevation = 0\ndistance = {}\nfov = 60",
            1.0 / 3f64.sqrt()
        ),
        9,
    );
    let fb = render("camera_on_the_boundary", &p, GpuCmp::Mean);
    let mid = fb.pixel(4, 4)[3];
    let want = 1.0 - (1.0 - a).powf(2.0 / 0.25);
    assert!((mid - want).abs() < 0.02, "centre alpha {mid}, want {want}");
}

#[test]
fn camera_far_away_with_a_tiny_field_of_view() {
    // A perspective eye at 10⁶ R with the field of view that frames the volume like the
    // orthographic view at 3 R: the rays are parallel to within 10⁻⁶, so the images agree. This
    // holds because rays start near the volume (View::rebase), not at the eye.
    let v = || {
        sample_fn(
            Lattice::Bcc,
            0.1,
            [0.0; 3],
            [12, 12, 12],
            Layout::Separate,
            |p| 0.5 + 0.4 * (3.0 * p[0]).sin() * (2.0 * p[1]).cos() * (p[2] - 0.5),
        )
        .unwrap()
    };
    let ortho_fov = 30.0f64;
    let h = 3.0 * (0.5 * ortho_fov.to_radians()).tan(); // ortho half-height in R
    let far = 1e6f64;
    let fov = 2.0 * (h / far).atan().to_degrees();
    let cam = |proj: &str, d: f64, f: f64| {
        scene(&format!(
            "[render]\nmode = \"dvr\"\nsize = [32, 32]\n[camera]\nprojection = \"{proj}\"\nazimuth = 30\nelevation = 20\ndistance = {d}\nfov = {f}\n"
        ))
    };
    let far_img = render(
        "camera_far_away_with_a_tiny_field_of_view",
        &plan(&cam("perspective", far, fov), v()),
        GpuCmp::Equal,
    );
    let ortho = render_plan(&plan(&cam("orthographic", 3.0, ortho_fov), v())).image;
    let d = max_abs(&far_img, &ortho);
    assert!(d < 0.01, "far perspective vs orthographic: {d}");
}

#[test]
fn field_of_view_near_0_and_near_180_degrees() {
    let v = || {
        volume(Lattice::Cc, [6, 6, 6], [1.0; 3], |_, i, j, k| {
            ((i + j + k) % 5) as f32 / 4.0
        })
    };
    // Near 0: the image covers a tiny spot, so it is nearly uniform.
    let s = scene("[render]\nmode = \"mip\"\nsize = [12, 12]\n[camera]\nfov = 0.001\n");
    let fb = render("fov_near_0", &plan(&s, v()), GpuCmp::Equal);
    let c = fb.pixel(6, 6);
    for p in &fb.pixels {
        assert!(
            (p[0] - c[0]).abs() < 1e-3,
            "fov 0.001: {p:?} vs centre {c:?}"
        );
    }
    // Near 180: the volume is a dot smaller than a pixel at the centre (odd size: the centre
    // pixel's ray is the optical axis, which hits it); the others see nothing.
    let s = scene("[render]\nmode = \"mip\"\nsize = [63, 63]\n[camera]\nfov = 179.9\n");
    let fb = render("fov_near_180", &plan(&s, v()), GpuCmp::Mean);
    assert!(fb.pixel(31, 31)[3] > 0.0, "the centre ray missed");
    let hits = fb.pixels.iter().filter(|p| p[3] > 0.0).count();
    assert_eq!(hits, 1, "only the centre pixel sees the volume");
    // 180 itself is refused with a message.
    let e = Scene::parse("[camera]\nfov = 180\n")
        .unwrap()
        .plan_volume(v(), None)
        .err()
        .expect("fov 180 must be refused")
        .to_string();
    assert!(e.contains("camera.fov"), "{e}");
}

/// Renders `v` in DVR (shaded) and iso, from a general direction, and returns the DVR image.
fn degenerate(test: &str, v: impl Fn() -> Volume) -> Framebuffer {
    let dvr = scene(
        "[render]\nmode = \"dvr\"\nsize = [16, 16]\n[lighting]\nshading = \"phong\"\n\
         [transfer]\npoints = [[0.0, 1, 0.5, 0.2, 0.3], [1.0, 1, 1, 1, 0.6]]\n",
    );
    let fb = render(test, &plan(&dvr, v()), GpuCmp::Mean);
    let iso = scene("[render]\nmode = \"iso\"\niso = 0.5\nsize = [16, 16]\n");
    render(test, &plan(&iso, v()), GpuCmp::Mean);
    fb
}

#[test]
fn volume_of_one_sample() {
    // 1×1×1: a cube one spacing wide of its single value (Volume::render_bounds).
    let fb = degenerate("volume_of_one_sample", || {
        volume(Lattice::Cc, [1, 1, 1], [1.0; 3], |_, _, _, _| 0.8)
    });
    assert!(fb.pixel(8, 8)[3] > 0.0, "the one-sample cube is invisible");
}

#[test]
fn volume_of_1x1xn_and_nx1x1() {
    for dims in [[1, 1, 9], [9, 1, 1], [1, 9, 1]] {
        let fb = degenerate("volume_of_1x1xn_and_nx1x1", || {
            volume(Lattice::Cc, dims, [1.0; 3], |_, i, j, k| {
                (i + j + k) as f32 / 8.0
            })
        });
        assert!(
            fb.pixels.iter().any(|p| p[3] > 0.0),
            "{dims:?}: the line volume is invisible"
        );
    }
}

#[test]
fn volume_of_2x2x2_on_every_lattice() {
    for lattice in [Lattice::Cc, Lattice::Bcc, Lattice::Fcc] {
        let fb = degenerate("volume_of_2x2x2", || {
            volume(lattice, [2, 2, 2], [1.0; 3], |c, i, j, k| {
                ((c + i + 2 * j + 3 * k) % 4) as f32 / 3.0
            })
        });
        assert!(fb.pixel(8, 8)[3] > 0.0, "{lattice:?}: 2×2×2 invisible");
    }
}

#[test]
fn extremely_flat_anisotropic_spacing() {
    // A 16×16×2 slab 10⁻⁴ thick: from above, each ray crosses it in under one step, so it takes
    // at most one sample and its alpha is at most one corrected sample's; from the side the rays
    // are long. Shaded: the z gradient is 10⁴ times the others.
    for (el, name) in [(89.0, "above"), (0.0, "side"), (35.0, "oblique")] {
        let s = scene(&format!(
            "[render]\nmode = \"dvr\"\nsize = [16, 16]\nfilter = \"trilinear\"\n[camera]\nelevation = {el}\n\
             [lighting]\nshading = \"phong\"\n[transfer]\npoints = [[0.0, 1, 1, 1, 0.5], [1.0, 1, 1, 1, 0.5]]\n"
        ));
        let v = volume(Lattice::Cc, [16, 16, 2], [1.0, 1.0, 1e-4], |_, i, j, k| {
            ((i + j) % 3) as f32 / 2.0 * k as f32
        });
        let p = plan(&s, v);
        let fb = render(
            &format!("extremely_flat_anisotropic_spacing {name}"),
            &p,
            GpuCmp::Mean,
        );
        if name == "above" {
            let per_sample =
                1.0 - 0.5f32.powf(p.settings().world_step(p.domain()) / p.domain().h_cc);
            for px in &fb.pixels {
                assert!(
                    px[3] <= per_sample + 1e-5,
                    "above: alpha {} > {per_sample}",
                    px[3]
                );
            }
        }
    }
}

#[test]
fn constant_volume_shades_without_nan() {
    // Zero gradient everywhere: shading takes the unlit ambient + diffuse base colour.
    for lattice in [Lattice::Cc, Lattice::Bcc, Lattice::Fcc] {
        for gradient in ["filter", "central", "precomputed"] {
            let s = scene(&format!(
                "[render]\nmode = \"dvr\"\nsize = [12, 12]\ngradient = \"{gradient}\"\n\
                 [lighting]\nshading = \"phong\"\nambient = 0.2\ndiffuse = 0.5\n\
                 [transfer]\npoints = [[0.0, 1, 1, 1, 1], [1.0, 1, 1, 1, 1]]\n"
            ));
            let v = volume(lattice, [6, 6, 6], [1.0; 3], |_, _, _, _| 0.5);
            let fb = render(
                "constant_volume_shades_without_nan",
                &plan(&s, v),
                GpuCmp::Equal,
            );
            let mid = fb.pixel(6, 6);
            assert!(
                (mid[0] - 0.7).abs() < 1e-4 && mid[3] == 1.0,
                "{lattice:?} {gradient}: {mid:?}, want ambient + diffuse = 0.7"
            );
        }
    }
}

#[test]
fn values_at_f32_extremes_denormals_and_negatives() {
    use bravais::volume::io::{LoadOptions, RawVolume};
    let cases: [(&str, Vec<f32>); 4] = [
        ("extremes", vec![f32::MAX, -f32::MAX, 0.0, f32::MAX]),
        ("denormals", vec![1e-45, 3e-42, 0.0, 1e-40]),
        ("negatives", vec![-5.0, -1.0, -3.0, -2.0]),
        (
            "min positive",
            vec![f32::MIN_POSITIVE, 0.0, 2.0 * f32::MIN_POSITIVE, 0.0],
        ),
    ];
    for (name, pattern) in cases {
        let n = 5usize;
        let samples: Vec<f32> = (0..n * n * n).map(|i| pattern[i % pattern.len()]).collect();
        let raw = RawVolume::cc([n; 3], [1.0; 3], [0.0; 3], RawSamples::F32(samples));
        let v = raw
            .into_volume(std::path::Path::new(name), &LoadOptions::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let vals = v.values();
        assert!(
            vals.iter()
                .all(|x| x.is_finite() && (0.0..=1.0).contains(x)),
            "{name}: normalised values outside [0, 1]"
        );
        let hi = vals.iter().cloned().fold(0.0, f32::max);
        assert_eq!(hi, 1.0, "{name}: the maximum must map to 1");
        degenerate(&format!("values {name}"), || v.clone());
    }
}

#[test]
fn non_finite_voxels_are_refused_or_replaced() {
    use bravais::volume::io::{LoadOptions, NonFinite, RawVolume, ReadOptions};
    let mut s = vec![0.25f32; 27];
    s[5] = f32::NAN;
    s[20] = f32::INFINITY;
    s[21] = f32::NEG_INFINITY;
    let raw = || RawVolume::cc([3; 3], [1.0; 3], [0.0; 3], RawSamples::F32(s.clone()));
    // The default keeps them as no data, out of the value range.
    let v = raw()
        .into_volume(std::path::Path::new("v.nrrd"), &LoadOptions::default())
        .unwrap();
    assert_eq!((v.no_data(), v.data_range()), (3, (0.25, 0.25)));
    let reject = LoadOptions {
        read: ReadOptions {
            non_finite: NonFinite::Reject,
            ..ReadOptions::default()
        },
        ..LoadOptions::default()
    };
    let e = raw()
        .into_volume(std::path::Path::new("v.nrrd"), &reject)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("v.nrrd: ")
            && e.contains("3 non-finite")
            && e.contains("NaN, is sample (2, 1, 0)"),
        "{e}"
    );
    for (how, want) in [
        (NonFinite::Value(0.75), 0.75),
        (NonFinite::Min, 0.25),
        (NonFinite::Max, 0.25),
    ] {
        let opts = LoadOptions {
            normalize: Normalize::Fixed(0.0, 1.0),
            read: ReadOptions {
                non_finite: how,
                ..ReadOptions::default()
            },
            ..LoadOptions::default()
        };
        let v = raw()
            .into_volume(std::path::Path::new("v.nrrd"), &opts)
            .unwrap();
        let vals = v.values();
        for i in [5, 20, 21] {
            assert_eq!(vals[i], want, "{how:?} at {i}");
        }
        degenerate("non_finite_replaced", || v.clone());
    }
}

/// A volume of `lattice` whose samples at normalised x below `cut` are no data (NaN) and the
/// others `f(x, y, z)` (positions in [0, 1]³ of the box).
fn with_holes(lattice: Lattice, cut: f32, f: impl Fn(f32, f32, f32) -> f32) -> Volume {
    let n = 20usize;
    let dims = [n; 3];
    let offsets = lattice.offsets();
    let mut v = Vec::new();
    for o in offsets.iter().take(lattice.cosets()) {
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let p = [i, j, k].map(|a| a as f32 / (n - 1) as f32);
                    let x = p[0] + o[0] / (n - 1) as f32;
                    v.push(if x < cut { f32::NAN } else { f(x, p[1], p[2]) });
                }
            }
        }
    }
    Volume::with_no_data(
        lattice,
        dims,
        [1.0; 3],
        [0.0; 3],
        Layout::default_for(lattice),
        &RawSamples::F32(v),
        Normalize::Fixed(0.0, 1.0),
    )
    .expect("test volume")
}

/// The scenes of every mode, on a transfer function opaque at every value (so a no-data
/// sample that were classified would show); DVR also with a 12-point function (the table) and
/// precomputed gradients.
fn every_mode() -> Vec<(&'static str, Scene)> {
    let opaque = "[transfer]\npoints = [[0.0, 1, 0.5, 0.2, 0.4], [1.0, 1, 1, 1, 0.8]]\n";
    let twelve: Vec<String> = (0..12)
        .map(|i| format!("[{}, 1, 1, 1, 0.5]", i as f32 / 11.0))
        .collect();
    let twelve = format!("[transfer]\npoints = [{}]\n", twelve.join(", "));
    let at = |mode: &str| format!("[render]\nmode = \"{mode}\"\nsize = [24, 24]\n");
    vec![
        ("dvr", scene(&format!("{}{opaque}", at("dvr")))),
        (
            "dvr table, precomputed gradients",
            scene(&format!(
                "{}gradient = \"precomputed\"\n[lighting]\nshading = \"phong\"\n{twelve}",
                at("dvr")
            )),
        ),
        ("mip", scene(&format!("{}{opaque}", at("mip")))),
        ("minip", scene(&format!("{}{opaque}", at("minip")))),
        ("average", scene(&format!("{}{opaque}", at("average")))),
        ("iso", scene(&format!("{}iso = 0.5\n", at("iso")))),
        ("slice", scene(&format!("{}{opaque}", at("slice")))),
    ]
}

/// The CPU image, fast and reference paths; they must agree (within the usual packet/scalar
/// rounding) and be finite.
fn render_cpu(test: &str, mut p: Plan) -> Framebuffer {
    let fast = render_plan(&p).image;
    check_frame(&fast);
    let slow = reference(&mut p);
    let d = max_abs(&fast, &slow);
    assert!(d <= 2e-3, "{test}: fast and reference paths differ by {d}");
    fast
}

#[test]
fn no_data_is_transparent_in_every_mode_and_never_a_surface() {
    for lattice in [Lattice::Cc, Lattice::Bcc] {
        // Nothing but no data: every mode shows the background only.
        let none = with_holes(lattice, 2.0, |_, _, _| 0.0);
        assert_eq!(none.no_data(), none.sample_count());
        for (name, s) in every_mode() {
            let test = format!("{lattice} all no data, {name}");
            let fb = render_cpu(&test, plan(&s, none.clone()));
            assert!(
                fb.pixels.iter().all(|p| p[3] == 0.0),
                "{test}: something was drawn"
            );
        }
        // Half no data, the other half below the isovalue: the boundary of no data is no
        // surface, and the half with data shows in the other modes.
        let half = with_holes(lattice, 0.5, |x, y, z| 0.1 + 0.3 * x * y * z);
        for (name, s) in every_mode() {
            let test = format!("{lattice} half no data, {name}");
            let fb = render_cpu(&test, plan(&s, half.clone()));
            let drawn = fb.pixels.iter().filter(|p| p[3] > 0.0).count();
            if name == "iso" {
                assert_eq!(drawn, 0, "{test}: a surface at the edge of no data");
            } else {
                assert!(drawn > 0, "{test}: the data half is not drawn");
            }
        }
    }
}

#[test]
fn step_of_1e_4_voxel_is_capped_with_a_warning() {
    let s = scene("[render]\nmode = \"dvr\"\nstep = 0.0001\nsize = [4, 4]\n");
    let v = volume(Lattice::Cc, [64, 64, 64], [1.0; 3], |_, i, j, k| {
        ((i ^ j ^ k) & 7) as f32 / 7.0
    });
    let p = plan(&s, v);
    let taken = p
        .settings()
        .step_capped(p.domain())
        .expect("step must be capped");
    assert!(taken > 1e-4, "taken step {taken}");
    assert!(
        p.warnings()
            .iter()
            .any(|w| w.contains("render.step") && w.contains("samples per ray")),
        "warnings: {:?}",
        p.warnings()
    );
    let f = render_plan(&p);
    check_frame(&f.image);
    assert!(
        f.stats.samples <= f.stats.rays * (MAX_SAMPLES_PER_RAY as u64 + 1),
        "{} samples for {} rays",
        f.stats.samples,
        f.stats.rays
    );
    // The GPU twin takes the same capped step. It is compared in MIP, whose march costs
    // lavapipe's loop limiter one iteration per sample: DVR passes a few loops per sample, so
    // near the cap of 65 536 samples per ray lavapipe would cut it, and the twin refuses such a
    // frame (GpuError::LoopLimit, docs/STABILITY.md).
    let mut mip = plan(
        &scene("[render]\nmode = \"mip\"\nstep = 0.0001\nsize = [4, 4]\n"),
        volume(Lattice::Cc, [64, 64, 64], [1.0; 3], |_, i, j, k| {
            ((i ^ j ^ k) & 7) as f32 / 7.0
        }),
    );
    assert!(mip.settings().step_capped(mip.domain()).is_some());
    render("step_capped", &mip, GpuCmp::Equal);
    mip.set_reference(true);
    check_frame(&render_plan(&mip).image);
    // A step inside the cap gives no warning.
    let p = plan(
        &scene("[render]\nstep = 0.5\n"),
        volume(Lattice::Cc, [8; 3], [1.0; 3], |_, _, _, _| 0.5),
    );
    assert!(p.warnings().is_empty(), "{:?}", p.warnings());
}

#[test]
fn step_larger_than_the_volume() {
    let s = scene(
        "[render]\nmode = \"dvr\"\nstep = 100\nsize = [9, 9]\n[camera]\nprojection = \"orthographic\"\n\
         [transfer]\npoints = [[0.0, 1, 1, 1, 0.2], [1.0, 1, 1, 1, 0.2]]\n",
    );
    let p = plan(&s, volume(Lattice::Cc, [8; 3], [1.0; 3], |_, _, _, _| 0.5));
    assert!(
        p.warnings()
            .iter()
            .any(|w| w.contains("longer than the volume")),
        "{:?}",
        p.warnings()
    );
    let f = render_plan(&p);
    check_frame(&f.image);
    assert!(
        f.stats.samples <= f.stats.rays,
        "more than one sample per ray"
    );
    render("step_larger_than_the_volume", &p, GpuCmp::Equal);
}

#[test]
fn opacity_1_and_1e_7_at_extreme_step_ratios() {
    // The corrected opacity a' = 1 − (1 − a)^r for r = Δs/unit from 10⁻⁴ to 10⁴: a = 1 stays 1
    // (no NaN from 0^r), and a = 10⁻⁷ keeps its relative precision (a' ≈ r·a, no underflow to 0
    // from 1 − (1 − a)^r in f32, where 1 − 10⁻⁷ rounds to 1 − 1.19·10⁻⁷).
    for (step, unit) in [(0.01f32, 100.0f32), (0.01, 1.0), (1.0, 1.0), (16.0, 0.001)] {
        for a in [1.0f32, 1e-7] {
            let s = scene(&format!(
                "[render]\nmode = \"dvr\"\nsize = [6, 6]\nstep = {step}\nopacity_unit = {unit}\ntermination = 1.0\n\
                 [camera]\nprojection = \"orthographic\"\nazimuth = 0\nelevation = 0\n\
                 [transfer]\npoints = [[0.0, 1, 1, 1, {a}], [1.0, 1, 1, 1, {a}]]\n"
            ));
            let mut p = plan(&s, volume(Lattice::Cc, [8; 3], [1.0; 3], |_, _, _, _| 0.5));
            let fb = render(
                &format!("opacity {a} step {step} unit {unit}"),
                &p,
                GpuCmp::Equal,
            );
            let r = fb.pixel(3, 3);
            // The centre ray crosses x ∈ [0, 7]: n samples of step Δs.
            let ds = f64::from(p.settings().world_step(p.domain()));
            let n = ((7.0 / ds - 0.5).floor() + 1.0).max(0.0);
            let exact = 1.0 - (1.0 - a as f64).powf(n * ds / unit as f64);
            let got = r[3] as f64;
            if a == 1.0 {
                assert_eq!(got, if n > 0.0 { 1.0 } else { 0.0 }, "a = 1, step {step}");
            } else {
                // Each corrected opacity a' keeps full precision (OpacityCorrection), but the
                // transmittance T ← T·(1 − a') is f32: each step may round by 2⁻²⁴, and an a'
                // below that is lost whole. So the bound is n·2⁻²⁴ absolute.
                let bound = n * 2f64.powi(-24) + 1e-3 * exact;
                assert!(
                    (got - exact).abs() <= bound,
                    "a = 1e-7, step {step}, unit {unit}: alpha {got:e}, exact {exact:e}, bound {bound:e}"
                );
            }
            let reference = reference(&mut p);
            assert!(
                max_abs(&fb, &reference) <= 1e-6 + 1e-3 * r[3].abs(),
                "reference differs"
            );
        }
    }
}

#[test]
fn isovalue_at_a_plateau_the_minimum_and_the_maximum() {
    // Half the volume at exactly 0.5 (a plateau), the other half ramps from 0 to 1.
    let v = || {
        volume(Lattice::Cc, [9, 9, 9], [1.0; 3], |_, i, _, _| {
            if i < 4 { 0.5 } else { (i - 4) as f32 / 4.0 }
        })
    };
    for iso in [0.5, 0.0, 1.0] {
        let s = scene(&format!(
            "[render]\nmode = \"iso\"\niso = {iso}\nsize = [16, 16]\nfilter = \"trilinear\"\n\
             [camera]\nazimuth = 180\nelevation = 10\n"
        ));
        let fb = render(&format!("isovalue {iso}"), &plan(&s, v()), GpuCmp::Mean);
        // d = 0 counts as above: at iso = min every sample is above, so no crossing (the ray
        // starts inside); at the plateau the crossing is where the ramp falls below 0.5.
        let hits = fb.pixels.iter().filter(|p| p[3] > 0.0).count();
        if iso == 0.0 {
            assert_eq!(hits, 0, "iso = min: the whole volume is inside");
        } else if iso == 0.5 {
            assert!(hits > 0, "iso at the plateau: nothing hit");
        }
    }
}

/// Checks that `f` interpolates at every lattice point of a small volume and is continuous
/// across planes through lattice points (octant and tetrahedron faces), scalar and 8-lane.
fn check_filter(name: &str, v: &Volume, f: &dyn Field, faces: &[Vec3]) {
    let h = v.spacing()[0] as f32;
    let offsets = v.lattice().offsets();
    let vals = v.values();
    let [nx, ny, nz] = v.dims();
    let mut idx = 0;
    for (c, off) in offsets.iter().enumerate() {
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let p = Vec3::new(
                        (i as f32 + off[0]) * h,
                        (j as f32 + off[1]) * h,
                        (k as f32 + off[2]) * h,
                    );
                    let want = vals[idx];
                    idx += 1;
                    let inside =
                        (i > 0 && j > 0 && k > 0) && (i + 1 < nx && j + 1 < ny && k + 1 < nz);
                    if !inside {
                        continue;
                    }
                    let got = f.value(p);
                    assert!(
                        (got - want).abs() < 1e-5,
                        "{name}: coset {c} ({i},{j},{k}): {got} want {want}"
                    );
                    let lanes = f.value8(&P8::from_points(&[p; 8])).to_array();
                    assert!(
                        lanes.iter().all(|&x| x == got),
                        "{name}: SIMD {lanes:?} vs {got}"
                    );
                    // Across each face plane through the point: continuous, finite.
                    for n in faces {
                        for t in [0.25f32, 0.5] {
                            let q = p + *n * (t * h);
                            let e = 1e-4 * h;
                            let (a, b, m) = (f.value(q - *n * e), f.value(q + *n * e), f.value(q));
                            assert!(a.is_finite() && b.is_finite() && m.is_finite());
                            assert!(
                                (a - m).abs() < 1e-2 && (b - m).abs() < 1e-2,
                                "{name}: jump across {n:?} at {q:?}: {a} {m} {b}"
                            );
                            let l = f.value8(&P8::from_points(&[q; 8])).to_array();
                            assert!(
                                (l[0] - m).abs() < 1e-5,
                                "{name}: SIMD {} vs {m} at {q:?}",
                                l[0]
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn spline_evaluation_on_octant_and_tetrahedron_boundaries_and_lattice_points() {
    let rnd = |c: usize, i: usize, j: usize, k: usize| {
        ((c * 31 + i * 7 + j * 13 + k * 19) % 23) as f32 / 22.0
    };
    let axes = [Vec3::X, Vec3::Y, Vec3::Z];
    let diag = [
        Vec3::new(1.0, 1.0, 0.0).normalize(),
        Vec3::new(1.0, -1.0, 0.0).normalize(),
        Vec3::new(0.0, 1.0, 1.0).normalize(),
        Vec3::new(1.0, 0.0, -1.0).normalize(),
    ];
    let bcc = volume(Lattice::Bcc, [6; 3], [1.0; 3], rnd);
    let fcc = volume(Lattice::Fcc, [6; 3], [1.0; 3], rnd);
    let cc = volume(Lattice::Cc, [6; 3], [1.0; 3], rnd);
    check_filter("bcc dc-spline", &bcc, &BccDcSpline::new(&bcc), &axes);
    check_filter("bcc box-spline", &bcc, &BccBoxSpline::new(&bcc), &diag);
    check_filter("fcc dc-spline", &fcc, &FccDcSpline::new(&fcc), &axes);
    check_filter("cc trilinear", &cc, &Trilinear::new(&cc), &axes);
}

#[test]
fn large_lattices_keep_index_precision_near_4096_per_axis() {
    // A linear ramp along x over 4096 samples per coset: every interpolating filter reproduces
    // linear functions, so f(p) = x/(4095 h) wherever p is, up to f32 position rounding
    // (x ≈ 4096 has ulp 2⁻¹¹ h, a relative error of 1.2·10⁻⁷ in the value).
    let n = 4096;
    for lattice in [Lattice::Cc, Lattice::Bcc, Lattice::Fcc] {
        let v = sample_fn(lattice, 1.0, [0.0; 3], [n, 2, 2], Layout::Separate, |p| {
            p[0] / (n - 1) as f64
        })
        .unwrap();
        let f: Box<dyn Field> = match lattice {
            Lattice::Cc => Box::new(Trilinear::new(&v)),
            Lattice::Bcc => Box::new(BccDcSpline::new(&v)),
            Lattice::Fcc => Box::new(FccDcSpline::new(&v)),
        };
        for x in [4000.25f32, 4094.5, 4094.9375, 4095.0, 2048.125, 1.5] {
            let p = Vec3::new(x, 0.5, 0.5);
            let got = f.value(p) as f64;
            let want = x as f64 / (n - 1) as f64;
            assert!(
                (got - want).abs() < 1e-6,
                "{lattice:?} at x = {x}: {got} want {want}"
            );
        }
        // And rendered along the long axis: finite, and the MIP is the ramp's top.
        let s = scene(
            "[render]\nmode = \"mip\"\nsize = [4, 4]\n[camera]\nprojection = \"orthographic\"\nazimuth = 0\nelevation = 0\nfov = 0.01\n\
             [transfer]\npoints = [[0.0, 0, 0, 0, 1], [1.0, 1, 1, 1, 1]]\n",
        );
        drop(f);
        let fb = render("large_lattices", &plan(&s, v), GpuCmp::Equal);
        assert!(
            fb.pixel(2, 2)[0] > 0.99,
            "{lattice:?}: {:?}",
            fb.pixel(2, 2)
        );
    }
}

#[test]
fn image_sizes_1x1_and_16384x1_and_0x0_refused() {
    let v = || {
        volume(Lattice::Bcc, [6; 3], [1.0; 3], |c, i, j, k| {
            ((c + i + j + k) % 3) as f32 / 2.0
        })
    };
    for (w, h) in [(1, 1), (16384, 1), (1, 16384)] {
        // The field of view is vertical: a tiny one frames the volume across the long side
        // (16384 · tan(0.0025°) ≈ 0.7 of the distance), a normal one across the short side.
        let fov = if h > w {
            40.0
        } else if w > h {
            0.005
        } else {
            40.0
        };
        let s = scene(&format!(
            "[render]\nmode = \"dvr\"\nsize = [{w}, {h}]\n[camera]\nfov = {fov}\n"
        ));
        let fb = render(&format!("image {w}x{h}"), &plan(&s, v()), GpuCmp::Mean);
        assert_eq!(
            (fb.width, fb.height, fb.pixels.len()),
            (w, h, (w * h) as usize)
        );
        assert!(
            fb.pixels.iter().any(|p| p[3] > 0.0),
            "{w}x{h}: nothing drawn"
        );
    }
    for (w, h) in [(0, 0), (0, 5), (16385, 1)] {
        let e = scene(&format!("[render]\nsize = [{w}, {h}]\n"))
            .plan_volume(v(), None)
            .err()
            .unwrap_or_else(|| panic!("{w}x{h} must be refused"))
            .to_string();
        assert!(
            e.contains("render.size") && e.contains("out of range"),
            "{e}"
        );
    }
}
