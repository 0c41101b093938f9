//! Cost of one reconstruction (value only, and value + analytic gradient) per filter, on
//! Marschner–Lobb sampled at about 2 million samples on each lattice, at 4096 random points of
//! `[-0.9, 0.9]³` per iteration (the `bravais accuracy` protocol, timed by divan).
//!
//! `value8` / `gradient8`: the same, through the 8-lane packet paths (`Sampler::value8`,
//! `Sampler::gradient8`), 8 consecutive points per packet; items are samples in both.
//!
//! `scalar` / `simd` (args `scenario/lattice/filter`, value only, and `scalar_grad` /
//! `simd_grad` for value + analytic gradient) measure the scalar and packet paths per sample in
//! two settings, each with points fully random or in 8-point packets along random rays at step
//! ½ h_cc (how the renderer calls them):
//! * `cache`: a volume of about 64³ samples in all (1 MiB), points inside it;
//! * `large`: 512³ = 134 M samples on every lattice (512 MiB of `f32`), built from a cheap
//!   function; the points come from a pool of 2²⁰ (4 MiB of points, touching far more volume
//!   than the L2 holds) and each iteration takes the next 4096;
//! * `large-u8`: the same volume quantised to `u8` (128 MiB, stored compactly and decoded in
//!   registers), rays only;
//! * `large-bricks`: the `f32` volume in 8³ bricks, rays only.
//!
//! `beams` instead of `rays` (`cache` and `large`): packets *across* rays, one sample on each of
//! 8 parallel rays of a 4 × 2 pixel block (lateral spacing ½ h_cc, the engine frame's pixel
//! footprint), packet after packet stepping the 8 rays together by ½ h_cc: the other packet
//! shape of issue 16's item 5, measured on the same kernels (BENCHMARKS.md §8).
//!
//! Run: `cargo bench --bench filters`.

use std::sync::OnceLock;

use bravais::accuracy::SplitMix64;
use bravais::lattice::Lattice;
use bravais::recon::build::{Inputs, SamplerVisitor, dispatch};
use bravais::recon::simd::{F8, P8};
use bravais::recon::{FilterKind, GradientMethod, Sampler};
use bravais::volume::synth::{Signal, sample_cube, sample_fn};
use bravais::volume::{Layout, Normalize, RawSamples, Volume};
use glam::Vec3;

fn main() {
    divan::main();
}

const CASES: [&str; 12] = [
    "cc/nearest",
    "cc/trilinear",
    "cc/tricubic",
    "cc/tricubic-bspline",
    "cc/triquadratic-bspline",
    "bcc/nearest",
    "bcc/dc-spline",
    "bcc/box-spline",
    "bcc/quintic-box-spline",
    "fcc/nearest",
    "fcc/dc-spline",
    "fcc/six-direction-box-spline",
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

/// Points per iteration.
const BATCH: usize = 4096;

struct Run<'a, 'b, 'p> {
    bencher: divan::Bencher<'a, 'b>,
    gradient: bool,
    packets: bool,
    /// A pool of points; each iteration takes the next `BATCH` (cycling).
    pool: &'p [Vec3],
}

impl SamplerVisitor for Run<'_, '_, '_> {
    type Output = ();
    fn visit<S: Sampler>(self, s: &S) {
        let pool = self.pool;
        let (grad, packets) = (self.gradient, self.packets);
        let packed: Vec<P8> = pool
            .chunks_exact(8)
            .map(|c| P8::from_points(c.try_into().unwrap()))
            .collect();
        let mut at = 0usize;
        self.bencher
            .counter(divan::counter::ItemsCount::new(BATCH))
            .bench_local(|| {
                let start = at;
                at = (at + BATCH) % pool.len();
                if packets {
                    let mut acc = F8::ZERO;
                    for p in &packed[start / 8..(start + BATCH) / 8] {
                        acc += if grad {
                            s.gradient8(divan::black_box(p)).x
                        } else {
                            s.value8(divan::black_box(p))
                        };
                    }
                    acc.reduce_add()
                } else {
                    let mut acc = 0.0f32;
                    for &p in &pool[start..start + BATCH] {
                        acc += if grad {
                            s.gradient(divan::black_box(p)).x
                        } else {
                            s.value(divan::black_box(p))
                        };
                    }
                    acc
                }
            });
    }
}

fn run_on(
    bencher: divan::Bencher,
    vol: &Volume,
    f: FilterKind,
    pool: &[Vec3],
    gradient: bool,
    packets: bool,
) {
    let inputs = Inputs {
        volume: vol,
        signal: None,
        gradients: None,
        records: None,
        coefficients: None,
    };
    let run = Run {
        bencher,
        gradient,
        packets,
        pool,
    };
    dispatch(&inputs, f, GradientMethod::Filter, run).unwrap();
}

fn parse_case(case: &str) -> (Lattice, FilterKind) {
    let (l, f) = case.split_once('/').unwrap();
    (l.parse().unwrap(), f.parse().unwrap())
}

fn run(bencher: divan::Bencher, case: &str, gradient: bool, packets: bool) {
    let (l, f) = parse_case(case);
    run_on(bencher, volume(l), f, points(), gradient, packets);
}

/// Scenario × case, for the scalar-vs-SIMD benches.
const SCENARIOS: [&str; 68] = [
    "cache/beams/cc/nearest",
    "cache/beams/cc/trilinear",
    "cache/beams/cc/tricubic",
    "cache/beams/bcc/nearest",
    "cache/beams/bcc/dc-spline",
    "cache/beams/bcc/box-spline",
    "cache/beams/fcc/nearest",
    "cache/beams/fcc/dc-spline",
    "large/beams/cc/nearest",
    "large/beams/cc/trilinear",
    "large/beams/cc/tricubic",
    "large/beams/bcc/nearest",
    "large/beams/bcc/dc-spline",
    "large/beams/bcc/box-spline",
    "large/beams/fcc/nearest",
    "large/beams/fcc/dc-spline",
    "large-u8/rays/cc/nearest",
    "large-u8/rays/cc/trilinear",
    "large-u8/rays/cc/tricubic",
    "large-u8/rays/bcc/nearest",
    "large-u8/rays/bcc/dc-spline",
    "large-u8/rays/bcc/box-spline",
    "large-u8/rays/fcc/nearest",
    "large-u8/rays/fcc/dc-spline",
    "large-bricks/rays/cc/nearest",
    "large-bricks/rays/cc/trilinear",
    "large-bricks/rays/cc/tricubic",
    "large-bricks/rays/bcc/nearest",
    "large-bricks/rays/bcc/dc-spline",
    "large-bricks/rays/bcc/box-spline",
    "large-bricks/rays/fcc/nearest",
    "large-bricks/rays/fcc/dc-spline",
    "cache/rays/cc/nearest",
    "cache/rays/cc/trilinear",
    "cache/rays/cc/tricubic",
    "cache/rays/bcc/nearest",
    "cache/rays/bcc/dc-spline",
    "cache/rays/bcc/box-spline",
    "cache/rays/fcc/nearest",
    "cache/rays/fcc/dc-spline",
    "cache/rays/cc/tricubic-bspline",
    "cache/rays/cc/triquadratic-bspline",
    "cache/rays/bcc/quintic-box-spline",
    "cache/rays/fcc/six-direction-box-spline",
    "cache/random/cc/nearest",
    "cache/random/cc/trilinear",
    "cache/random/cc/tricubic",
    "cache/random/bcc/nearest",
    "cache/random/bcc/dc-spline",
    "cache/random/bcc/box-spline",
    "cache/random/fcc/nearest",
    "cache/random/fcc/dc-spline",
    "large/rays/cc/nearest",
    "large/rays/cc/trilinear",
    "large/rays/cc/tricubic",
    "large/rays/bcc/nearest",
    "large/rays/bcc/dc-spline",
    "large/rays/bcc/box-spline",
    "large/rays/fcc/nearest",
    "large/rays/fcc/dc-spline",
    "large/random/cc/nearest",
    "large/random/cc/trilinear",
    "large/random/cc/tricubic",
    "large/random/bcc/nearest",
    "large/random/bcc/dc-spline",
    "large/random/bcc/box-spline",
    "large/random/fcc/nearest",
    "large/random/fcc/dc-spline",
];

/// In-cache volumes: about 64³ samples in all, on [−1, 1]³.
fn cache_volume(l: Lattice) -> &'static Volume {
    static V: [OnceLock<Volume>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    V[l as usize]
        .get_or_init(|| sample_cube(Signal::ML, l, 64 * 64 * 64, Layout::Separate).unwrap())
}

/// Large volumes: 512³ = 134 M samples on every lattice (CC 512³, BCC 2 × 406³, FCC 4 × 323³ at
/// the equal-density spacing) of a cheap function over [−1, 1]³.
fn large_volume(l: Lattice) -> &'static Volume {
    static V: [OnceLock<Volume>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    V[l as usize].get_or_init(|| {
        let per_coset = (512.0f64.powi(3) / l.cosets() as f64).cbrt().round() as usize;
        let h = 2.0 / (per_coset - 1) as f64;
        sample_fn(l, h, [-1.0; 3], [per_coset; 3], Layout::Separate, |p| {
            let s = 3.1 * p[0] + 1.7 * p[1] - 2.3 * p[2];
            s - s.floor()
        })
        .unwrap()
    })
}

/// [`large_volume`] quantised to `u8` over its range.
fn large_u8_volume(l: Lattice) -> &'static Volume {
    static V: [OnceLock<Volume>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    V[l as usize].get_or_init(|| {
        let f = large_volume(l);
        let raw = RawSamples::U8(
            f.values()
                .iter()
                .map(|&v| (v * 255.0).round() as u8)
                .collect(),
        );
        let v = Volume::new(
            l,
            f.dims(),
            f.spacing(),
            f.origin(),
            f.layout(),
            &raw,
            Normalize::DataRange,
        )
        .unwrap();
        assert!(v.is_compact());
        v
    })
}

/// [`large_volume`] in 8³ bricks.
fn large_bricked_volume(l: Lattice) -> &'static Volume {
    static V: [OnceLock<Volume>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    V[l as usize].get_or_init(|| large_volume(l).with_bricks(8))
}

/// How the points of a pool are arranged into 8-point packets.
#[derive(Clone, Copy, PartialEq)]
enum Pattern {
    /// Fully random points.
    Random,
    /// 8 consecutive samples along one ray.
    Rays,
    /// One sample on each of 8 parallel rays of a 4 × 2 pixel block.
    Beams,
}

/// Pools of points in `vol`'s box: fully random, 8-point packets along random rays at step
/// ½ h_cc (rays of 512 samples from random points in random directions), or packets across
/// 8 parallel rays ([`Pattern::Beams`]: 64 steps of a 4 × 2 block of rays ½ h_cc apart, step-major);
/// every sample is folded into the box by reflection so it stays inside.
fn pool(vol: &Volume, pattern: Pattern, count: usize, seed: u64) -> Vec<Vec3> {
    let (lo, hi) = vol.bounds();
    let (lo, hi) = (
        Vec3::from_array(lo.map(|v| v as f32)),
        Vec3::from_array(hi.map(|v| v as f32)),
    );
    let mut r = SplitMix64(seed);
    let mut rnd = |a: f32, b: f32| a + (b - a) * r.next_f64() as f32;
    let mut out = Vec::with_capacity(count);
    let step = 0.5 * vol.cc_equivalent_spacing() as f32;
    while out.len() < count {
        let p = Vec3::new(rnd(lo.x, hi.x), rnd(lo.y, hi.y), rnd(lo.z, hi.z));
        if pattern == Pattern::Random {
            out.push(p);
            continue;
        }
        // reflect into the box
        let fold = |q: Vec3| {
            let w = hi - lo;
            let m = (q - lo).rem_euclid(2.0 * w);
            lo + Vec3::select(m.cmpgt(w), 2.0 * w - m, m)
        };
        let d = Vec3::new(rnd(-1.0, 1.0), rnd(-1.0, 1.0), rnd(-1.0, 1.0)).normalize_or(Vec3::X);
        match pattern {
            Pattern::Random => unreachable!("pushed above"),
            Pattern::Rays => out.extend((0..512).map(|k| fold(p + d * (k as f32 * step)))),
            Pattern::Beams => {
                // Two directions across the ray: the pixel grid's axes.
                let (u, v) = d.any_orthonormal_pair();
                for k in 0..64 {
                    for lane in 0..8 {
                        let (i, j) = ((lane % 4) as f32, (lane / 4) as f32);
                        out.push(fold(p + (d * k as f32 + u * i + v * j) * step));
                    }
                }
            }
        }
    }
    out.truncate(count);
    out
}

fn scenario(bencher: divan::Bencher, arg: &str, gradient: bool, packets: bool) {
    let mut it = arg.splitn(3, '/');
    let (where_, kind, case) = (it.next().unwrap(), it.next().unwrap(), it.next().unwrap());
    let (l, f) = parse_case(case);
    let pattern = match kind {
        "rays" => Pattern::Rays,
        "beams" => Pattern::Beams,
        _ => Pattern::Random,
    };
    let (vol, count) = match where_ {
        "cache" => (cache_volume(l), BATCH),
        "large-u8" => (large_u8_volume(l), 1 << 20),
        "large-bricks" => (large_bricked_volume(l), 1 << 20),
        _ => (large_volume(l), 1 << 20),
    };
    let pts = pool(vol, pattern, count, 7);
    run_on(bencher, vol, f, &pts, gradient, packets);
}

#[divan::bench(args = SCENARIOS)]
fn scalar(bencher: divan::Bencher, arg: &str) {
    scenario(bencher, arg, false, false);
}

#[divan::bench(args = SCENARIOS)]
fn simd(bencher: divan::Bencher, arg: &str) {
    scenario(bencher, arg, false, true);
}

#[divan::bench(args = SCENARIOS)]
fn scalar_grad(bencher: divan::Bencher, arg: &str) {
    scenario(bencher, arg, true, false);
}

#[divan::bench(args = SCENARIOS)]
fn simd_grad(bencher: divan::Bencher, arg: &str) {
    scenario(bencher, arg, true, true);
}

/// CC filters behind the vtable that the prefiltered splines reach every loop through
/// (`recon::sampler::Erased`), on the `cache/rays` points: against `simd` of the same case, what
/// one indirect call per packet costs.
#[divan::bench(args = ["cc/trilinear", "cc/tricubic"])]
fn simd_erased(bencher: divan::Bencher, case: &str) {
    use bravais::recon::sampler::Erased;
    use bravais::recon::{FilterGradient, cubic::Tricubic, trilinear::Trilinear};
    let (l, f) = parse_case(case);
    let vol = cache_volume(l);
    let pts = pool(vol, Pattern::Rays, BATCH, 7);
    let run = Run {
        bencher,
        gradient: false,
        packets: true,
        pool: &pts,
    };
    match f {
        FilterKind::Trilinear => run.visit(&Erased(&FilterGradient(Trilinear::new(vol)))),
        _ => run.visit(&Erased(&FilterGradient(Tricubic::new(vol)))),
    }
}

#[divan::bench(args = CASES)]
fn value8(bencher: divan::Bencher, case: &str) {
    run(bencher, case, false, true);
}

#[divan::bench(args = CASES)]
fn gradient8(bencher: divan::Bencher, case: &str) {
    run(bencher, case, true, true);
}

#[divan::bench(args = CASES)]
fn value(bencher: divan::Bencher, case: &str) {
    run(bencher, case, false, false);
}

#[divan::bench(args = CASES)]
fn gradient(bencher: divan::Bencher, case: &str) {
    run(bencher, case, true, false);
}
