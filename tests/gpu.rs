//! The GPU twin against the CPU reference: the same scene rendered at 64×64 by both, compared
//! on the 8-bit sRGB images. Tolerance: at most 2/255 per channel anywhere, and a mean absolute
//! difference of at most 0.25/255. A failing case writes both images and a diff under
//! `target/gpu-mismatch/`.
//!
//! Runs on whatever Vulkan adapter wgpu finds (Mesa's lavapipe in CI, which `.ci/run` installs).
//! Without one the tests skip with the reason, except under `CI=true`, where they fail.

use std::path::PathBuf;

use bravais::gpu::{Fault, Gpu, GpuError};
use bravais::pipeline::render_plan;
use bravais::scene::{Plan, Scene};

mod common;
use common::run::bravais_env;

const MAX_ABS: u8 = 2;
const MEAN_ABS: f64 = 0.25;

fn gpu(test: &str) -> Option<&'static Gpu> {
    common::gpu(test)
}

/// One case of the matrix.
#[derive(Clone, Copy, Debug)]
struct Case {
    lattice: &'static str,
    filter: &'static str,
    mode: &'static str,
    shaded: bool,
    jitter: bool,
    gradient: &'static str,
    /// The step (world units; `None`: the scene's default, 0.5 h_cc).
    step: Option<f32>,
}

impl Case {
    fn name(&self) -> String {
        format!(
            "{}-{}-{}-{}-{}-{}",
            self.lattice,
            self.filter,
            self.mode,
            if self.shaded { "shaded" } else { "flat" },
            if self.jitter { "jitter" } else { "mid" },
            self.gradient
        ) + &self.step.map_or(String::new(), |h| format!("-step{h}"))
    }

    fn plan(&self) -> Plan {
        let mut s = Scene::default_scene();
        s.volume.signal = Some("ml".parse().unwrap());
        s.volume.lattice = Some(self.lattice.parse().unwrap());
        s.volume.samples = Some(24_000);
        s.render.filter = Some(self.filter.parse().unwrap());
        s.render.mode = Some(self.mode.parse().unwrap());
        s.render.gradient = Some(self.gradient.parse().unwrap());
        // A fine step marches some 3 000 samples per ray: 32×32 (the size) keeps the
        // lavapipe run short.
        let n = if self.step.is_some() { 32 } else { 64 };
        s.render.size = Some([n, n]);
        s.render.jitter = Some(self.jitter);
        s.render.step = self.step;
        s.lighting.shading = Some(if self.shaded { "phong" } else { "none" }.parse().unwrap());
        s.plan().unwrap_or_else(|e| panic!("{}: {e}", self.name()))
    }
}

/// How two sRGB8 images differ.
#[derive(Clone, Copy, Debug)]
struct Diff {
    /// Largest absolute channel difference, in 1/255.
    max: u8,
    /// Mean absolute channel difference, in 1/255.
    mean: f64,
    /// Share of pixels with a channel beyond [`MAX_ABS`].
    over: f64,
}

impl Diff {
    fn of(a: &[u8], b: &[u8]) -> Diff {
        let max = a
            .iter()
            .zip(b)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0);
        let sum: u64 = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y) as u64).sum();
        let over = a
            .chunks(3)
            .zip(b.chunks(3))
            .filter(|(p, q)| p.iter().zip(*q).any(|(x, y)| x.abs_diff(*y) > MAX_ABS))
            .count();
        Diff {
            max,
            mean: sum as f64 / a.len().max(1) as f64,
            over: over as f64 / (a.len() / 3).max(1) as f64,
        }
    }

    fn within(&self) -> bool {
        self.max <= MAX_ABS && self.mean <= MEAN_ABS
    }
}

fn mismatch_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/gpu-mismatch");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Renders `case` on both backends; returns how they differ, and writes the images when they
/// differ beyond the tolerance.
fn cross_check(gpu: &Gpu, case: &Case, fault: Fault) -> Diff {
    let plan = case.plan();
    let cpu = render_plan(&plan).image;
    let gpu_img = gpu
        .render_with_fault(&plan, fault)
        .unwrap_or_else(|e| panic!("{}: {e}", case.name()))
        .image;
    let (a, b) = (cpu.to_srgb8(), gpu_img.to_srgb8());
    let d = Diff::of(&a, &b);
    if fault == Fault::None && !d.within() {
        let dir = mismatch_dir();
        let n = case.name();
        cpu.write_png(&dir.join(format!("{n}-cpu.png"))).unwrap();
        gpu_img
            .write_png(&dir.join(format!("{n}-gpu.png")))
            .unwrap();
        let mut heat = bravais::render::Framebuffer::new(cpu.width, cpu.height);
        for (i, p) in heat.pixels.iter_mut().enumerate() {
            let e = (0..3)
                .map(|c| a[3 * i + c].abs_diff(b[3 * i + c]))
                .max()
                .unwrap();
            let v = (e as f32 / 16.0).min(1.0);
            *p = [v, if e > MAX_ABS { 0.0 } else { v }, 0.0, 1.0];
        }
        heat.write_png(&dir.join(format!("{n}-diff.png"))).unwrap();
    }
    d
}

/// Every lattice/filter pair of the filter table that the GPU twin evaluates.
fn pairs() -> Vec<(&'static str, &'static str)> {
    use bravais::lattice::Lattice;
    use bravais::recon::FilterKind;
    let pairs: Vec<_> = Lattice::ALL
        .into_iter()
        .flat_map(|l| {
            FilterKind::all()
                .filter(move |f| bravais::gpu::codes::filter_code(*f, l).is_ok())
                .map(move |f| (l.name(), f.name()))
        })
        .collect();
    assert!(pairs.len() >= 11, "the GPU twin lost filters: {pairs:?}");
    pairs
}

/// Every lattice/filter pair in every mode, with and without jitter; DVR and iso also shaded.
fn matrix() -> Vec<Case> {
    let mut v = Vec::new();
    for (lattice, filter) in pairs() {
        for mode in ["dvr", "mip", "minip", "average", "iso", "slice"] {
            // A slice takes one sample where the ray meets the plane: jitter does not move it.
            let jitters: &[bool] = if mode == "slice" {
                &[false]
            } else {
                &[false, true]
            };
            for &jitter in jitters {
                let shades: &[bool] = if matches!(mode, "dvr" | "iso") {
                    &[false, true]
                } else {
                    &[false]
                };
                for &shaded in shades {
                    v.push(Case {
                        lattice,
                        filter,
                        mode,
                        shaded,
                        jitter,
                        gradient: "filter",
                        step: None,
                    });
                }
            }
        }
    }
    v
}

/// Checks `cases`; those for which `discontinuous` holds need only keep the mean and the share
/// of pixels over the tolerance below [`DISCONTINUOUS_SHARE`].
fn run(test: &str, cases: &[Case], discontinuous: impl Fn(&Case) -> bool) {
    let Some(gpu) = gpu(test) else { return };
    println!("{test}: adapter {}", gpu.adapter);
    let mut bad = Vec::new();
    for c in cases {
        let d = cross_check(gpu, c, Fault::None);
        let ok = if discontinuous(c) {
            d.mean <= MEAN_ABS && d.over <= DISCONTINUOUS_SHARE
        } else {
            d.within()
        };
        if !ok {
            bad.push(format!(
                "{}: max {}/255, mean {:.3}/255, {:.2} % of pixels over {MAX_ABS}/255",
                c.name(),
                d.max,
                d.mean,
                100.0 * d.over
            ));
        }
    }
    assert!(
        bad.is_empty(),
        "{} of {} cases differ beyond the tolerance (images in target/gpu-mismatch/):\n{}",
        bad.len(),
        cases.len(),
        bad.join("\n")
    );
}

#[test]
fn every_filter_and_mode_matches_the_cpu() {
    run("gpu matrix", &matrix(), |c| {
        c.filter == "nearest" || (c.filter == "box-spline" && c.shaded)
    });
}

/// DVR at a fine step: 0.01 h_cc (the default is 0.5; issue 19: effects that integrate along
/// rays need the twin to hold there). Every lattice's default filter, flat and shaded.
///
/// The divergence issue 19 reported (mean 10/255 at `--step 0.01`) was lavapipe's loop limiter:
/// llvmpipe ends all loops of an invocation after 65 535 iterations of all its loops together,
/// and the transfer function's search looped once per point per sample, so rays stopped after
/// about 1 500 samples (render.wgsl, LOOP_PROBE). The march now has no runtime-bounded loop
/// inside it.
#[test]
fn dvr_at_a_fine_step_matches_the_cpu() {
    let cases: Vec<Case> = [
        ("cc", "trilinear"),
        ("bcc", "dc-spline"),
        ("fcc", "dc-spline"),
    ]
    .into_iter()
    .flat_map(|(lattice, filter)| {
        [false, true].map(|shaded| Case {
            lattice,
            filter,
            mode: "dvr",
            shaded,
            jitter: false,
            gradient: "filter",
            step: Some(0.01),
        })
    })
    .collect();
    run("gpu fine step", &cases, |_| false);
}

/// Nearest neighbour is discontinuous across Voronoi faces: where a point lies within rounding of
/// a face, one ulp decides which sample it takes, and the box spline's gradient jumps across its
/// tetrahedron faces. The two backends compute sample positions from the same formulas, but the
/// ray origin of a camera farther than 2R is itself computed (camera.rs, "Far cameras"), where
/// the GPU compiler may fuse a multiply-add the CPU rounds twice: positions then differ by an
/// ulp, and those cases may differ at isolated pixels (one in 16 384 in the matrix).
const DISCONTINUOUS_SHARE: f64 = 0.01;

#[test]
fn central_and_precomputed_gradients_match_the_cpu() {
    let mut cases = Vec::new();
    for (lattice, filter) in pairs().into_iter().filter(|p| p.1 != "analytic") {
        for gradient in ["central", "precomputed"] {
            for mode in ["dvr", "iso"] {
                cases.push(Case {
                    lattice,
                    filter,
                    mode,
                    shaded: true,
                    jitter: false,
                    gradient,
                    step: None,
                });
            }
        }
    }
    run("gpu gradients", &cases, |c| c.filter == "nearest");
}

/// The cross-check can fail: a coset read one sample off, or a doubled opacity exponent, in the
/// GPU path is caught by the same comparison.
#[test]
fn injected_gpu_faults_are_caught() {
    let Some(gpu) = gpu("gpu faults") else { return };
    for (case, fault) in [
        (
            Case {
                lattice: "bcc",
                filter: "dc-spline",
                mode: "iso",
                shaded: true,
                jitter: false,
                gradient: "filter",
                step: None,
            },
            Fault::CosetOffset,
        ),
        (
            Case {
                lattice: "fcc",
                filter: "dc-spline",
                mode: "mip",
                shaded: false,
                jitter: false,
                gradient: "filter",
                step: None,
            },
            Fault::CosetOffset,
        ),
        (
            Case {
                lattice: "cc",
                filter: "trilinear",
                mode: "dvr",
                shaded: false,
                jitter: false,
                gradient: "filter",
                step: None,
            },
            Fault::OpacityExponent,
        ),
    ] {
        assert!(
            cross_check(gpu, &case, Fault::None).within(),
            "{}: the clean case must pass",
            case.name()
        );
        let d = cross_check(gpu, &case, fault);
        assert!(
            !d.within(),
            "{}: {fault:?} went unnoticed ({d:?})",
            case.name()
        );
    }
}

#[test]
fn render_backend_both_writes_both_images_and_compares_them() {
    if gpu("render --backend both").is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f.png");
    let o = bravais_env(
        &[
            "render",
            "--signal",
            "ml",
            "--lattice",
            "fcc",
            "--samples",
            "20000",
            "--mode",
            "mip",
            "--size",
            "64x48",
            "--backend",
            "both",
            "--json",
            "-o",
            out.to_str().unwrap(),
        ],
        &[],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["backend"], "both");
    assert!(v["adapter"].as_str().is_some_and(|a| !a.is_empty()));
    assert!(v["ms"].as_f64().is_some() && v["gpu_ms"].as_f64().is_some());
    assert_eq!(v["comparison"]["within_tolerance"], true);
    for f in ["f.png", "f-gpu.png", "f-diff.png"] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
    // -o f.jpg: all three images are JPEGs named .jpg, and the comparison is the same (it is of
    // the 8-bit images, before the JPEG's loss).
    let jpg = dir.path().join("f.jpg");
    let args: Vec<&str> = [
        "render",
        "--signal",
        "ml",
        "--lattice",
        "fcc",
        "--samples",
        "20000",
        "--mode",
        "mip",
        "--size",
        "64x48",
        "--backend",
        "both",
        "--json",
        "-o",
    ]
    .into_iter()
    .chain([jpg.to_str().unwrap()])
    .collect();
    let o = bravais_env(&args, &[]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let w: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(w["comparison"], v["comparison"]);
    assert_eq!(
        w["gpu_output"],
        dir.path().join("f-gpu.jpg").to_str().unwrap()
    );
    for f in ["f.jpg", "f-gpu.jpg", "f-diff.jpg"] {
        let b = std::fs::read(dir.path().join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(&b[..3], &[0xff, 0xd8, 0xff], "{f} is not a JPEG");
    }
    // --backend gpu alone writes -o.
    let g = dir.path().join("g.png");
    let o = bravais_env(
        &[
            "render",
            "--size",
            "32x32",
            "--backend",
            "gpu",
            "-o",
            g.to_str().unwrap(),
        ],
        &[],
    );
    assert!(
        o.status.success() && g.is_file(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn no_adapter_and_unknown_backends_are_one_line_errors_and_leave_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = out.to_str().unwrap();
    // A Vulkan loader pointed at no driver finds no adapter.
    let no_driver = [
        ("VK_ICD_FILENAMES", "/nonexistent.json"),
        ("VK_DRIVER_FILES", "/nonexistent.json"),
    ];
    for (args, envs, needle) in [
        (
            vec!["render", "--backend", "gpu", "--size", "16x16", "-o", o],
            &no_driver[..],
            "no GPU adapter",
        ),
        (
            vec!["render", "--backend", "both", "--size", "16x16", "-o", o],
            &no_driver[..],
            "no GPU adapter",
        ),
        (
            vec!["render", "--backend", "quantum", "-o", o],
            &[][..],
            "unknown backend 'quantum'",
        ),
    ] {
        let r = bravais_env(&args, envs);
        let err = String::from_utf8_lossy(&r.stderr);
        let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("bravais:")).collect();
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(lines.len(), 1, "{args:?}: {err}");
        assert!(lines[0].contains(needle), "{args:?}: {err}");
        assert!(!out.exists() && !dir.path().join("x-gpu.png").exists());
    }
}

/// Every effect a scene can call for, alone and together, on the GPU twin against the CPU
/// (BCC DC-spline on Marschner–Lobb at 64×64, the matrix's tolerance): clip planes and crop box
/// with iso caps, scene lights, shadows and occlusion by light volume and by rays, the 2D
/// transfer function as a ramp and as boxes.
#[test]
fn every_effect_matches_the_cpu() {
    let Some(gpu) = gpu("gpu effects") else {
        return;
    };
    let (light, clip) = (LIGHTS, CLIP);
    let mut cases: Vec<(String, String)> = Vec::new();
    for mode in ["dvr", "iso"] {
        for shading in ["phong", "none"] {
            let head = format!("mode = \"{mode}\"\n[lighting]\nshading = \"{shading}\"\n");
            let mut add = |what: &str, text: String| {
                cases.push((format!("{mode}-{shading}-{what}"), format!("{head}{text}")));
            };
            add("clip", clip.to_string());
            add("lights", light.to_string());
            for m in ["volume", "rays"] {
                add(&format!("shadows-{m}"), format!("{light}{}", shadows(m)));
                add(&format!("occlusion-{m}"), occlusion(m));
            }
            add("all", all_effects());
        }
        let _ = mode;
    }
    let tf2d = [
        ("tf2d-ramp", "[transfer]\ngradient = [0.0, 0.4]\n"),
        (
            "tf2d-boxes",
            "[transfer]\nboxes = [{ value = [0.3, 0.7], gradient = [0.05, 2.0], rgba = [1.0, 0.6, 0.3, 0.2] }]\n",
        ),
    ];
    for (name, t) in tf2d {
        for shading in ["phong", "none"] {
            cases.push((
                format!("dvr-{shading}-{name}"),
                format!("mode = \"dvr\"\n[lighting]\nshading = \"{shading}\"\n{t}"),
            ));
        }
    }
    let bad: Vec<String> = cases
        .iter()
        .filter_map(|(name, text)| {
            effect_mismatch(gpu, "effect", name, &effect_plan(name, 64, text))
        })
        .collect();
    assert!(
        bad.is_empty(),
        "{} of {} effect cases differ beyond the tolerance:\n{}",
        bad.len(),
        cases.len(),
        bad.join("\n")
    );
}

/// An `n`×`n` BCC DC-spline Marschner–Lobb scene with `text` appended.
fn effect_plan(name: &str, n: u32, text: &str) -> Plan {
    let scene = format!(
        "[volume]\nsignal = \"ml\"\nlattice = \"bcc\"\nsamples = 24000\n[render]\nsize = [{n}, {n}]\n{text}"
    );
    Scene::parse(&scene)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .plan()
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Two scene lights: a directional one and a coloured point light.
const LIGHTS: &str = "[[lights]]\ntype = \"directional\"\ndirection = [-0.5, -0.3, -1.0]\n[[lights]]\ntype = \"point\"\nposition = [2.0, -1.0, 1.5]\ncolor = [0.4, 0.6, 1.0]\n";
/// A clip plane and a crop box.
const CLIP: &str = "[clip]\nplanes = [{ normal = [-1.0, -1.0, 0.0], point = [0.1, 0.1, 0.0] }]\nbox = { min = [-0.9, -0.9, -0.9], max = [0.9, 0.9, 0.6] }\n";

fn shadows(method: &str) -> String {
    format!("[shadows]\nmethod = \"{method}\"\nresolution = 24\n")
}

fn occlusion(method: &str) -> String {
    format!("[occlusion]\nmethod = \"{method}\"\nresolution = 24\nradius = 0.25\ndirections = 8\n")
}

/// Every effect at once, shadows and occlusion by light volume.
fn all_effects() -> String {
    format!("{CLIP}{LIGHTS}{}{}", shadows("volume"), occlusion("volume"))
}

/// Renders `plan` on both backends; when they differ beyond the tolerance, writes both images
/// as `target/gpu-mismatch/{prefix}-{name}-{cpu,gpu}.png` and says how far apart they are.
fn effect_mismatch(gpu: &Gpu, prefix: &str, name: &str, plan: &Plan) -> Option<String> {
    let cpu = render_plan(plan).image;
    let g = gpu
        .render(plan)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .image;
    let d = Diff::of(&cpu.to_srgb8(), &g.to_srgb8());
    if d.within() {
        return None;
    }
    let dir = mismatch_dir();
    cpu.write_png(&dir.join(format!("{prefix}-{name}-cpu.png")))
        .unwrap();
    g.write_png(&dir.join(format!("{prefix}-{name}-gpu.png")))
        .unwrap();
    Some(format!("{name}: max {}/255, mean {:.3}/255", d.max, d.mean))
}

/// Shadows and occlusion are read at every sample of a fine march: the twin holds at step
/// 0.01 h_cc (32×32) with every effect on (clip plane and crop box, two lights, shadow and occlusion volumes), in DVR and
/// iso, and with the 2D transfer function.
#[test]
fn effects_at_a_fine_step_match_the_cpu() {
    let Some(gpu) = gpu("gpu effects fine step") else {
        return;
    };
    let cases = [
        (
            "dvr-all",
            format!("step = 0.01\nmode = \"dvr\"\n{}", all_effects()),
        ),
        (
            "iso-all",
            format!("step = 0.01\nmode = \"iso\"\n{}", all_effects()),
        ),
        (
            "dvr-tf2d",
            "step = 0.01\nmode = \"dvr\"\n[transfer]\ngradient = [0.0, 0.4]\n".to_string(),
        ),
    ];
    let bad: Vec<String> = cases
        .iter()
        .filter_map(|(name, text)| effect_mismatch(gpu, "fine", name, &effect_plan(name, 32, text)))
        .collect();
    assert!(
        bad.is_empty(),
        "fine-step effect cases differ:\n{}",
        bad.join("\n")
    );
}

/// Where the driver's loop limit cuts rays (lavapipe ends an invocation's loops after 65 535
/// iterations of all of them), the twin refuses the frame rather than return a wrong image:
/// exact shadow rays at step 0.01 march some thousand steps per lit sample. On a driver without
/// the limit the same frame renders.
#[test]
fn a_frame_the_driver_loop_limit_cuts_is_an_error() {
    let Some(gpu) = gpu("gpu loop limit") else {
        return;
    };
    let text = "step = 0.01\nmode = \"dvr\"\n[[lights]]\ntype = \"directional\"\ndirection = [-0.5, -0.3, -1.0]\n[shadows]\nmethod = \"rays\"\n";
    let plan = effect_plan("loop limit", 16, text);
    let r = gpu.render(&plan);
    if gpu.adapter.contains("llvmpipe") {
        match r {
            Err(e @ GpuError::LoopLimit { rays, of }) => {
                assert!(rays > 0 && rays <= of && of == 256, "{e}");
                assert!(e.to_string().contains("--step"), "{e}");
            }
            Err(e) => panic!("expected the loop-limit error, got: {e}"),
            Ok(_) => panic!("lavapipe rendered a frame its loop limit must cut"),
        }
    } else {
        r.unwrap_or_else(|e| panic!("{}: {e}", gpu.adapter));
    }
}
