//! ms per frame of the bundled scenes, at 512×512 and at the terminal preview size 160×96, on
//! the default rayon pool (all cores). The volume is loaded and the plan compiled once, outside
//! the timed loop; each iteration renders one whole frame.
//!
//! Run: `cargo bench --bench frames` (scenes that read `../shared/data` are left out when it is
//! absent).

use std::path::Path;

use bravais::pipeline::render_plan;
use bravais::scene::{Plan, Scene};

fn main() {
    divan::main();
}

const SCENES: [&str; 9] = [
    "ml-cc-iso",
    "ml-bcc-iso",
    "ml-fcc-iso",
    "ml-bcc-box-iso",
    "engine-dvr",
    "engine-mip",
    "tooth-dvr",
    "headsq-iso",
    "mri-average",
];

fn plan(name: &str, size: [u32; 2]) -> Option<Plan> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("assets/scenes/{name}.toml"));
    let mut scene = Scene::read(&path).ok()?;
    scene.render.size = Some(size);
    match scene.plan() {
        Ok(p) => Some(p),
        Err(e) => {
            eprintln!("{name}: skipped ({e})");
            None
        }
    }
}

fn bench(bencher: divan::Bencher, name: &str, size: [u32; 2]) {
    let Some(plan) = plan(name, size) else { return };
    bencher.bench_local(|| render_plan(&plan).stats.samples);
}

#[divan::bench(args = SCENES, sample_count = 5, sample_size = 1)]
fn frame_512x512(bencher: divan::Bencher, name: &str) {
    bench(bencher, name, [512, 512]);
}

#[divan::bench(args = SCENES, sample_count = 20, sample_size = 1)]
fn frame_160x96(bencher: divan::Bencher, name: &str) {
    bench(bencher, name, [160, 96]);
}
