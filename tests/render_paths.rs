//! The fast render path against the generic one: the packet kernels (8 samples at a time, SIMD
//! samplers, empty-space skipping, early termination) must draw the image the scalar reference
//! integrators draw, and must do only the work the scene calls for.

mod common;

use bravais::pipeline::{Frame, render_plan};
use bravais::render::effects::Effect;
use bravais::scene::Scene;
use common::rng::Rng;

fn scene(text: &str) -> Scene {
    Scene::parse(text).unwrap()
}

fn render(text: &str) -> Frame {
    render_plan(&scene(text).plan().unwrap())
}

/// Largest per-channel difference of the two 8-bit images.
fn max_diff(a: &Frame, b: &Frame) -> u8 {
    let (a, b) = (a.image.to_srgb8(), b.image.to_srgb8());
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(&b)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0)
}

const MODES: [&str; 6] = ["dvr", "mip", "minip", "average", "iso", "slice"];

fn synthetic(lattice: &str, filter: &str, signal: &str, mode: &str, extra: &str) -> String {
    sized(lattice, filter, signal, mode, extra, 40_000)
}

fn sized(
    lattice: &str,
    filter: &str,
    signal: &str,
    mode: &str,
    extra: &str,
    samples: usize,
) -> String {
    format!(
        "[volume]\nsignal = \"{signal}\"\nlattice = \"{lattice}\"\nsamples = {samples}\n\
         [render]\nfilter = \"{filter}\"\nmode = \"{mode}\"\nsize = [48, 40]\niso = 0.5\n{extra}\n\
         [transfer]\npoints = [[0.0, 0.0, 0.0, 0.0, 0.0], [0.3, 0.0, 0.0, 0.0, 0.0], [0.6, 0.9, 0.6, 0.3, 0.3], [1.0, 1.0, 1.0, 1.0, 0.9]]\n"
    )
}

/// Every lattice/filter pair of the filter table that reconstructs from samples.
fn filters() -> Vec<(&'static str, &'static str)> {
    bravais::lattice::Lattice::ALL
        .into_iter()
        .flat_map(|l| bravais::recon::FilterKind::on_lattice(l).map(move |f| (l.name(), f.name())))
        .collect()
}

#[test]
fn packet_kernels_draw_the_reference_image() {
    for (lattice, filter) in filters() {
        for mode in MODES {
            for (shading, gradient) in [
                ("none", "filter"),
                ("phong", "filter"),
                ("phong", "central"),
                ("phong", "precomputed"),
            ] {
                if shading == "none" && gradient != "filter" {
                    continue;
                }
                let base = synthetic(
                    lattice,
                    filter,
                    "ml",
                    mode,
                    &format!("gradient = \"{gradient}\""),
                );
                let fast_text = format!("{base}[lighting]\nshading = \"{shading}\"\n");
                let reference_text =
                    fast_text.replace("[render]\n", "[render]\nreference = true\n");
                let fast = render(&fast_text);
                let reference = render(&reference_text);
                let d = max_diff(&fast, &reference);
                assert!(
                    d <= 1,
                    "{lattice} {filter} {mode} {shading}/{gradient}: images differ by {d}/255"
                );
                assert_eq!(fast.stats.rays, reference.stats.rays);
                assert_eq!(
                    fast.stats.iso_hits, reference.stats.iso_hits,
                    "{lattice} {filter} {mode}"
                );
            }
        }
    }
}

/// The image's bits: every channel of every pixel, before the 8-bit conversion.
fn bits(f: &Frame) -> Vec<u32> {
    f.image
        .pixels
        .iter()
        .flat_map(|p| p.map(f32::to_bits))
        .collect()
}

/// A transfer function of 13 points (enough for the classification table,
/// `render::table::TABLE_MIN_POINTS`), transparent below 0.3.
fn table_transfer() -> String {
    let pts: Vec<String> = (0..13)
        .map(|i| {
            let v = i as f32 / 12.0;
            let a = if v < 0.3 { 0.0 } else { 0.9 * (v - 0.3) / 0.7 };
            format!("[{v}, {}, 0.6, {}, {a}]", 1.0 - v, v)
        })
        .collect();
    format!("points = [{}]\n", pts.join(", "))
}

/// Empty-space skipping changes no bit of any image: for every filter of the table on every
/// lattice and every mode, with and without early termination, with shading, and with the
/// classification table. DVR composites only its opaque samples in groups of 8 that do not
/// depend on how the ray was visited (`render::composite`), and skipping leaves out only
/// samples of zero opacity (or, for iso, of known sign; for MIP and MinIP, samples that cannot
/// change the ray's extremum), so the two frames do the same arithmetic. Skipping also only replaces samples: on rays that do not terminate early, the
/// samples it reconstructs and the ones it skips are exactly the plain frame's.
#[test]
fn skipping_changes_no_bit_of_the_image() {
    let variants = [
        "termination = 1.0",
        "termination = 0.95",
        "termination = 0.95\n[lighting]\nshading = \"phong\"",
        "table",
    ];
    for (lattice, filter) in filters() {
        for mode in MODES {
            let skips = mode == "dvr" || mode == "iso";
            for signal in ["ml", "sphere"] {
                for extra in if skips { &variants[..] } else { &variants[..1] } {
                    // enough samples for several macrocells per axis on every lattice
                    let n = 200_000;
                    let text = |skip: bool| {
                        let t = if *extra == "table" {
                            let t = sized(lattice, filter, signal, mode, "", n);
                            let from = t.find("points = ").unwrap();
                            format!("{}{}", &t[..from], table_transfer())
                        } else {
                            sized(lattice, filter, signal, mode, extra, n)
                        };
                        t.replace("[render]\n", &format!("[render]\nskip = {skip}\n"))
                    };
                    let (a, b) = (render(&text(false)), render(&text(true)));
                    let what = format!("{lattice} {filter} {mode} {signal} ({extra})");
                    assert!(bits(&a) == bits(&b), "{what}: skipping changes the image");
                    assert_eq!(a.stats.skipped_samples, 0, "{what}");
                    if mode == "dvr" {
                        // Rays that reach full opacity stop at the same sample either way; past
                        // it, each frame has visited the rest of a packet (up to 7 samples,
                        // aligned differently), and skipping's occupancy stage has looked ahead.
                        let stopped = a.stats.early_terminated;
                        assert_eq!(stopped, b.stats.early_terminated, "{what}");
                        let visited = b.stats.samples + b.stats.skipped_samples;
                        if stopped == 0 {
                            assert_eq!(a.stats.samples, visited, "{what}: not one for one");
                        } else {
                            let lost = a.stats.samples.saturating_sub(visited);
                            assert!(lost <= 7 * stopped, "{what}: samples lost");
                            assert!(b.stats.samples <= a.stats.samples + 7 * stopped, "{what}");
                        }
                        if signal == "sphere" {
                            assert!(b.stats.skipped_samples > 0, "{what}: nothing skipped");
                        }
                    }
                    if mode == "mip" || mode == "minip" {
                        // The extremum's skipping replaces samples one for one.
                        let visited = b.stats.samples + b.stats.skipped_samples;
                        assert_eq!(a.stats.samples, visited, "{what}: not one for one");
                        if signal == "sphere" {
                            assert!(b.stats.skipped_samples > 0, "{what}: nothing skipped");
                        }
                    }
                    if *extra == "table" && mode == "dvr" {
                        let plan = scene(&text(true)).plan().unwrap();
                        let table = plan.effects().contains(Effect::TransferTable);
                        assert!(table, "{what}: no table");
                    }
                }
            }
        }
    }
}

#[test]
fn skipping_on_a_real_ct_scan_keeps_the_image() {
    let Some(data) = common::shared_data("skipping_on_a_real_ct_scan_keeps_the_image") else {
        return;
    };
    let path = data.join("engine/engine.nii.gz");
    let text = |skip: bool| {
        format!(
            "[volume]\npath = \"{}\"\n[render]\nfilter = \"trilinear\"\nmode = \"dvr\"\nsize = [64, 64]\nskip = {skip}\ntermination = 1.0\n\
             [transfer]\npoints = [[0.0, 0.0, 0.0, 0.0, 0.0], [0.25, 0.0, 0.0, 0.0, 0.0], [0.5, 0.4, 0.5, 0.7, 0.05], [1.0, 1.0, 0.6, 0.2, 0.8]]\n\
             [lighting]\nshading = \"phong\"\n",
            path.display()
        )
    };
    let (a, b) = (render(&text(false)), render(&text(true)));
    assert!(bits(&a) == bits(&b), "skipping changes the engine's image");
    assert!(
        b.stats.skipped_samples * 2 > a.stats.samples,
        "the engine is mostly empty: {:?}",
        b.stats
    );
}

#[test]
fn only_the_effects_a_scene_calls_for_do_work() {
    for (lattice, filter) in filters() {
        for mode in MODES {
            let f = render(
                &synthetic(lattice, filter, "ml", mode, "")
                    .replace("[transfer]", "[lighting]\nshading = \"none\"\n[transfer]"),
            );
            assert_eq!(
                f.stats.gradient_evals, 0,
                "{lattice} {filter} {mode} unshaded"
            );
            assert!(f.stats.samples > 0);
            if mode != "dvr" && mode != "iso" {
                // projections and slices never terminate early; the mean and slices read
                // every sample (MIP and MinIP skip what cannot change the extremum)
                assert_eq!(f.stats.early_terminated, 0);
                if mode == "average" || mode == "slice" {
                    assert_eq!(f.stats.skipped_samples, 0, "{lattice} {filter} {mode}");
                }
            }
        }
        // Shading asked for but in MIP: still no gradients.
        let mip = render(
            &synthetic(lattice, filter, "ml", "mip", "")
                .replace("[transfer]", "[lighting]\nshading = \"phong\"\n[transfer]"),
        );
        assert_eq!(mip.stats.gradient_evals, 0);
        // Shaded iso: one gradient per hit.
        let iso = render(&synthetic(lattice, filter, "ml", "iso", ""));
        assert_eq!(iso.stats.gradient_evals, iso.stats.iso_hits);
    }
    // A transfer function with no transparent range builds no skip grid.
    let opaque = scene(
        "[volume]\nsignal = \"ml\"\nsamples = 20000\n[render]\nmode = \"dvr\"\n\
         [transfer]\npoints = [[0.0, 0.1, 0.1, 0.1, 0.01], [1.0, 1.0, 1.0, 1.0, 0.2]]\n",
    )
    .plan()
    .unwrap();
    assert!(opaque.skip().is_none() && !opaque.effects().contains(Effect::EmptySpaceSkipping));
    // MIP skips by the cells' bounds; the mean reads every sample, so it builds no grid.
    let plan = |mode: &str| {
        scene(&format!(
            "[volume]\nsignal = \"ml\"\nsamples = 20000\n[render]\nmode = \"{mode}\"\n"
        ))
        .plan()
        .unwrap()
    };
    let mip = plan("mip");
    assert!(mip.skip().is_some_and(|g| g.is_projection()));
    assert!(mip.effects().contains(Effect::EmptySpaceSkipping));
    assert!(plan("average").macrocells().is_none());
}

#[test]
fn early_termination_threshold_is_honoured() {
    let text = |t: f32| {
        synthetic(
            "bcc",
            "dc-spline",
            "sphere",
            "dvr",
            &format!("termination = {t}"),
        )
        .replace("0.9]]", "1.0]]")
    };
    let loose = render(&text(0.5));
    let strict = render(&text(1.0));
    assert!(loose.stats.early_terminated > 0);
    assert!(loose.stats.samples < strict.stats.samples);
    assert!(Scene::parse(&text(1.5)).unwrap().plan().is_err());
}

/// The property empty-space skipping rests on: wherever a filter reconstructs, the value lies in
/// the range of the macrocell containing the point (checked on random samples, where every
/// footprint matters, including the volume's edges).
#[test]
fn macrocell_ranges_bound_every_filter() {
    use bravais::lattice::Lattice;
    use bravais::prepare::macrocell::MacrocellGrid;
    use bravais::recon::build::{Inputs, SamplerVisitor, dispatch};
    use bravais::recon::{FilterKind, GradientMethod, Sampler};
    use bravais::volume::Layout;
    use bravais::volume::synth::sample_fn;
    use glam::Vec3;

    struct Values<'a>(&'a [Vec3]);
    impl SamplerVisitor for Values<'_> {
        type Output = Vec<f32>;
        fn visit<S: Sampler>(self, s: &S) -> Vec<f32> {
            self.0.iter().map(|&p| s.value(p)).collect()
        }
    }
    let mut rng = Rng::new(0x9e37_79b9);
    for (lattice, filter) in filters() {
        let (l, f): (Lattice, FilterKind) = (lattice.parse().unwrap(), filter.parse().unwrap());
        let vals: Vec<f64> = (0..l.cosets() * 30 * 30 * 30)
            .map(|_| rng.f64().powi(4))
            .collect();
        let k = std::cell::Cell::new(0);
        let vol = sample_fn(l, 0.1, [0.0; 3], [30; 3], Layout::Separate, |_| {
            k.set(k.get() + 1);
            vals[k.get() - 1]
        })
        .unwrap();
        // A prefiltered filter reads its coefficients: the macrocells bound those.
        let coefficients = f
            .def()
            .prefilter
            .map(|p| bravais::recon::prefilter::coefficients(&vol, p).volume);
        let grid = MacrocellGrid::build(
            coefficients.as_ref().unwrap_or(&vol),
            f.def().footprint_on(l),
        );
        let ranges = grid.ranges_for(f);
        let (lo, hi) = vol.bounds();
        let pts: Vec<Vec3> = (0..200_000)
            .map(|_| {
                Vec3::new(
                    rng.range(lo[0], hi[0]) as f32,
                    rng.range(lo[1], hi[1]) as f32,
                    rng.range(lo[2], hi[2]) as f32,
                )
            })
            .collect();
        let inputs = Inputs {
            coefficients: coefficients.as_ref(),
            ..Inputs::of(&vol)
        };
        let values = dispatch(&inputs, f, GradientMethod::Filter, Values(&pts)).unwrap();
        for (p, v) in pts.iter().zip(values) {
            // the cell of the point's ⌊u⌋, u computed as the samplers compute it
            let u = (*p - grid.grid.origin) * grid.grid.inv_h;
            let cell = bravais::prepare::macrocell::CELL as f32;
            let c = (u * (1.0 / cell)).floor().as_ivec3();
            let c = c.clamp(
                glam::IVec3::ZERO,
                glam::UVec3::from(grid.dims).as_ivec3() - 1,
            );
            let r =
                ranges[(c.x + grid.dims[0] as i32 * (c.y + grid.dims[1] as i32 * c.z)) as usize];
            assert!(
                r[0] <= v && v <= r[1],
                "{lattice} {filter} at {p}: {v} outside {r:?}"
            );
        }
    }
}

/// A volume whose file says its x and y axes point along world −x and −y (a 180° turn about z)
/// renders exactly like the same samples mirrored in x and y with world-aligned axes: the
/// renderer honours axis directions by turning the camera into the volume's frame.
#[test]
fn an_oriented_volume_renders_like_its_samples_laid_out_along_the_world_axes() {
    use bravais::lattice::Lattice;
    use bravais::volume::{Layout, Normalize, RawSamples, Volume};
    let [nx, ny, nz] = [24usize, 20, 16];
    // An asymmetric blob, so a wrong orientation shows.
    let f = |i: usize, j: usize, k: usize| {
        let (x, y, z) = (i as f32 / 23.0, j as f32 / 19.0, k as f32 / 15.0);
        (1.0 - ((x - 0.3).powi(2) * 4.0 + (y - 0.7).powi(2) * 9.0 + (z - 0.5).powi(2) * 3.0))
            .max(0.0)
    };
    let mut a = Vec::new();
    let mut b = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                a.push(f(i, j, k));
                b.push(f(nx - 1 - i, ny - 1 - j, k));
            }
        }
    }
    let vol = |v: Vec<f32>| {
        Volume::new(
            Lattice::Cc,
            [nx, ny, nz],
            [1.0, 1.0, 1.5],
            [0.0; 3],
            Layout::Separate,
            &RawSamples::F32(v),
            Normalize::Fixed(0.0, 1.0),
        )
        .unwrap()
    };
    let turned = vol(a).with_frame([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]);
    let mirrored = vol(b);
    let plain = vol((0..nx * ny * nz)
        .map(|s| f(s % nx, (s / nx) % ny, s / (nx * ny)))
        .collect());
    for mode in ["iso", "dvr", "mip"] {
        let sc = scene(&format!(
            "[volume]\nsignal = \"ml\"\n[render]\nmode = \"{mode}\"\niso = 0.5\nsize = [64, 48]\nfilter = \"trilinear\"\n[camera]\nazimuth = 35\nelevation = 25\n[lighting]\nshading = \"phong\"\n"
        ));
        let r = |v: &Volume| render_plan(&sc.plan_volume(v.clone(), None).unwrap());
        let (t, m, p) = (r(&turned), r(&mirrored), r(&plain));
        assert!(
            max_diff(&t, &m) <= 1,
            "{mode}: turned vs mirrored differ by {}",
            max_diff(&t, &m)
        );
        // and the turn is visible: the axis-aligned original looks different
        assert!(max_diff(&t, &p) > 20, "{mode}: the frame changed nothing");
    }
}

/// PSNR of two 8-bit sRGB images, in dB (infinite when they are equal).
fn psnr(a: &Frame, b: &Frame) -> f64 {
    let (a, b) = (a.image.to_srgb8(), b.image.to_srgb8());
    let mse = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (*x as f64 - *y as f64).powi(2))
        .sum::<f64>()
        / a.len() as f64;
    10.0 * (255.0f64.powi(2) / mse).log10()
}

/// `plan` rendered on a pool of `threads` threads.
fn on_threads(plan: &bravais::scene::Plan, threads: usize) -> Frame {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| render_plan(plan))
}

/// The classification table and voxel records against the exact evaluation (`table = false`,
/// `records = false`): each on its own and both together stay within PSNR 45 dB of the exact
/// image (the bound BENCHMARKS.md §7 documents), and every variant draws bit-identical pixels on
/// 1 and 2 threads. On synthetic DVR scenes of every filter (table only: their samples are
/// `f32`) and, where `../shared` is present, on the 8-bit engine CT (4-byte records) and the
/// 16-bit tooth CT (8-byte records).
#[test]
fn tables_and_records_keep_the_image_within_their_bound_on_any_thread_count() {
    // Transfer functions of enough points for the plan to use a table (TABLE_MIN_POINTS).
    let ramp = |from: f32, rgba: [f32; 4]| {
        let n = bravais::render::table::TABLE_MIN_POINTS;
        let points: Vec<String> = (0..=n)
            .map(|i| {
                let t = i as f32 / n as f32;
                let v = from + (1.0 - from) * t;
                let [r, g, b, a] = rgba;
                format!(
                    "[{v}, {}, {g}, {}, {}]",
                    r * (0.5 + 0.5 * t),
                    b * (1.0 - 0.5 * t),
                    a * t * t
                )
            })
            .collect();
        format!(
            "[transfer]\npoints = [[0.0, 0.0, 0.0, 0.0, 0.0], {}]\n",
            points.join(", ")
        )
    };
    let mut scenes: Vec<(String, String)> = filters()
        .into_iter()
        .map(|(lattice, filter)| {
            let base = sized(
                lattice,
                filter,
                "ml",
                "dvr",
                "gradient = \"precomputed\"",
                60_000,
            );
            let base = base.split("[transfer]").next().unwrap().to_string();
            let tf = ramp(0.3, [1.0, 0.8, 0.6, 0.9]);
            (
                format!("{lattice} {filter}"),
                format!("{base}{tf}[lighting]\nshading = \"phong\"\n"),
            )
        })
        .collect();
    let real = common::shared_data("tables_and_records_keep_the_image");
    if let Some(data) = &real {
        for (name, path, from) in [
            ("engine", "engine/engine.nii.gz", 0.25),
            ("tooth", "tooth/tooth.nhdr", 0.3),
        ] {
            let text = format!(
                "[volume]\npath = \"{}\"\n[render]\nfilter = \"trilinear\"\nmode = \"dvr\"\ngradient = \"precomputed\"\nsize = [96, 80]\n\
                 {}[lighting]\nshading = \"phong\"\n",
                data.join(path).display(),
                ramp(from, [1.0, 0.7, 0.4, 0.8])
            );
            scenes.push((name.to_string(), text));
        }
    }
    for (name, text) in &scenes {
        let variant = |table: bool, records: bool| {
            let t = text.replace(
                "[render]\n",
                &format!("[render]\ntable = {table}\nrecords = {records}\n"),
            );
            scene(&t).plan().unwrap()
        };
        let exact = variant(false, false);
        assert!(!exact.effects().contains(Effect::TransferTable));
        let reference = on_threads(&exact, 2);
        for (table, records) in [(true, false), (false, true), (true, true)] {
            let plan = variant(table, records);
            assert_eq!(
                plan.effects().contains(Effect::TransferTable),
                table,
                "{name}"
            );
            if real.is_some() && !name.contains(' ') {
                assert_eq!(
                    plan.effects().contains(Effect::VoxelRecords),
                    records,
                    "{name}"
                );
            }
            let (one, two) = (on_threads(&plan, 1), on_threads(&plan, 2));
            assert_eq!(
                one.image.pixels, two.image.pixels,
                "{name}: 1 and 2 threads differ"
            );
            assert_eq!(one.stats, two.stats, "{name}");
            let p = psnr(&two, &reference);
            assert!(
                p >= 45.0,
                "{name} table {table} records {records}: PSNR {p:.1} dB"
            );
        }
    }
}

/// The shared volumes, by the file a user would give.
const SHARED_VOLUMES: [&str; 8] = [
    "hydrogen_atom/hydrogenatom.dat",
    "iron_protein/ironProt.vtk",
    "tooth/tooth.nhdr",
    "stent/stent.npz",
    "headsq/quarter.nhdr",
    "mri_t1/T1.nii.gz",
    "avg152t1/avg152T1_RL_nifti.nii.gz",
    "engine/engine.nii.gz",
];

/// The share of the volume's screen footprint that `plan`'s image covers: pixels its render
/// draws over those an opaque white MIP of the same view draws (every ray that meets the box).
fn foreground_share(plan: &mut bravais::scene::Plan) -> f64 {
    use bravais::render::{ControlPoint, Mode, TransferFunction};
    let drawn = |f: &Frame| {
        (0..f.image.height)
            .flat_map(|y| (0..f.image.width).map(move |x| (x, y)))
            .filter(|&(x, y)| f.image.pixel(x, y)[3] > 0.05)
            .count()
    };
    let shown = drawn(&render_plan(plan));
    let white = ControlPoint {
        value: 0.0,
        rgba: [1.0; 4],
    };
    let opaque = TransferFunction::new(vec![
        white,
        ControlPoint {
            value: 1.0,
            ..white
        },
    ])
    .unwrap();
    plan.change(|s| {
        s.mode = Mode::Mip;
        s.transfer = opaque;
    });
    let footprint = drawn(&render_plan(plan));
    assert!(footprint > 0, "the box covers no pixel");
    shown as f64 / footprint as f64
}

/// Item 5 of the first-look issue: every shared volume, opened without a scene, shows an object
/// that covers between 10 % and 90 % of the volume's footprint on screen: neither a few specks
/// (at the old fixed isovalue, ½ of the range, the stent covered 5 % and the hydrogen atom
/// nothing; `--nocapture` prints every share) nor the whole box.
/// DVR from the first look must show something too (over 5 %).
#[test]
fn the_first_look_shows_the_object_of_every_shared_volume() {
    use bravais::scene::overrides::Overrides;
    let Some(dir) = common::shared_data("the_first_look_shows_the_object_of_every_shared_volume")
    else {
        return;
    };
    let plan_for = |file: &str, mode: Option<bravais::render::Mode>, iso: Option<f64>| {
        Overrides {
            scene: Some(dir.join(file)),
            size: Some([96, 96]),
            mode,
            iso,
            ..Overrides::default()
        }
        .build_scene()
        .unwrap()
        .plan()
        .unwrap()
    };
    let mut report = Vec::new();
    for file in SHARED_VOLUMES {
        let mut plan = plan_for(file, None, None);
        assert!(plan.first_look().is_some(), "{file}: no first look");
        let iso = foreground_share(&mut plan);
        let dvr = foreground_share(&mut plan_for(file, Some(bravais::render::Mode::Dvr), None));
        let old = foreground_share(&mut plan_for(file, None, Some(0.5)));
        report.push(format!(
            "{file}: iso {:.0} %, dvr {:.0} % (fixed iso 0.5: {:.0} %)",
            100.0 * iso,
            100.0 * dvr,
            100.0 * old
        ));
        assert!(
            (0.10..=0.90).contains(&iso),
            "{file}: the isosurface covers {iso:.3}"
        );
        assert!(dvr > 0.05, "{file}: DVR covers {dvr:.3}");
    }
    println!("{}", report.join("\n"));
}

/// The scene a first look prints renders the image the first look rendered.
#[test]
fn the_printed_first_look_scene_renders_the_same_image() {
    use bravais::scene::overrides::Overrides;
    let Some(dir) = common::shared_data("the_printed_first_look_scene_renders_the_same_image")
    else {
        return;
    };
    for (file, mode) in [
        ("stent/stent.npz", "iso"),
        ("headsq/quarter.nhdr", "dvr"),
        ("mri_t1/T1.nii.gz", "mip"),
    ] {
        let mode: bravais::render::Mode = mode.parse().unwrap();
        let o = Overrides {
            scene: Some(dir.join(file)),
            size: Some([64, 64]),
            mode: Some(mode),
            ..Overrides::default()
        };
        let plan = o.clone().build_scene().unwrap().plan().unwrap();
        let (_, text) = plan.first_look().expect("a first look").clone();
        // The printed scene, with the size asked for and the default scene's camera and
        // lighting (what a user pasting it into a scene file of their own would keep).
        let default = bravais::scene::DEFAULT_SCENE;
        let view = &default[default.find("[camera]").unwrap()..];
        let pasted = text.replacen("[render]\n", "[render]\nsize = [64, 64]\n", 1) + view;
        let again = render_plan(&scene(&pasted).plan().unwrap());
        let first = render_plan(&plan);
        assert_eq!(
            max_diff(&first, &again),
            0,
            "{file} {mode}: the pasted scene differs:\n{pasted}"
        );
    }
}
