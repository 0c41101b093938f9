//! Cost of one reconstruction (value only, and value + analytic gradient) per filter, on
//! Marschner–Lobb sampled at about 2 million samples on each lattice, at 4096 random points of
//! `[-0.9, 0.9]³` per iteration (the `bravais accuracy` protocol, timed by divan).
//!
//! Run: `cargo bench --bench filters`.

use std::sync::OnceLock;

use bravais::accuracy::SplitMix64;
use bravais::lattice::Lattice;
use bravais::recon::build::{Inputs, SamplerVisitor, dispatch};
use bravais::recon::{FilterKind, GradientMethod, Sampler};
use bravais::volume::synth::{Signal, sample_cube};
use bravais::volume::{Layout, Volume};
use glam::Vec3;

fn main() {
    divan::main();
}

const CASES: [&str; 8] = [
    "cc/nearest",
    "cc/trilinear",
    "cc/tricubic",
    "bcc/nearest",
    "bcc/dc-spline",
    "bcc/box-spline",
    "fcc/nearest",
    "fcc/dc-spline",
];

fn volume(l: Lattice) -> &'static Volume {
    static V: [OnceLock<Volume>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    V[l as usize].get_or_init(|| sample_cube(Signal::ML, l, 2_000_000, Layout::Separate).unwrap())
}

fn points() -> &'static [Vec3] {
    static P: OnceLock<Vec<Vec3>> = OnceLock::new();
    P.get_or_init(|| {
        let mut r = SplitMix64(1);
        (0..4096)
            .map(|_| {
                let mut c = || (r.next_f64() * 1.8 - 0.9) as f32;
                Vec3::new(c(), c(), c())
            })
            .collect()
    })
}

struct Run<'a, 'b> {
    bencher: divan::Bencher<'a, 'b>,
    gradient: bool,
}

impl SamplerVisitor for Run<'_, '_> {
    type Output = ();
    fn visit<S: Sampler>(self, s: &S) {
        let pts = points();
        let grad = self.gradient;
        self.bencher
            .counter(divan::counter::ItemsCount::new(pts.len()))
            .bench_local(|| {
                let mut acc = 0.0f32;
                for &p in pts {
                    acc += if grad {
                        s.gradient(divan::black_box(p)).x
                    } else {
                        s.value(divan::black_box(p))
                    };
                }
                acc
            });
    }
}

fn run(bencher: divan::Bencher, case: &str, gradient: bool) {
    let (l, f) = case.split_once('/').unwrap();
    let (l, f): (Lattice, FilterKind) = (l.parse().unwrap(), f.parse().unwrap());
    let inputs = Inputs {
        volume: volume(l),
        signal: None,
        gradients: None,
    };
    dispatch(
        &inputs,
        f,
        GradientMethod::Filter,
        Run { bencher, gradient },
    )
    .unwrap();
}

#[divan::bench(args = CASES)]
fn value(bencher: divan::Bencher, case: &str) {
    run(bencher, case, false);
}

#[divan::bench(args = CASES)]
fn gradient(bencher: divan::Bencher, case: &str) {
    run(bencher, case, true);
}
