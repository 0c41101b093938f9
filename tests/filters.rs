//! Every reconstruction filter against the mathematics: interpolation at lattice points, exact
//! reproduction of linear functions, continuity across cell / octant / tetrahedron boundaries,
//! Voronoi-nearest neighbours (brute force), convergence order on Marschner–Lobb, analytic
//! gradients equal to the derivative of the filter's own value, and precomputed lattice
//! gradients exact on quadratics.

use bravais::lattice::Lattice;
use bravais::prepare::gradients;
use bravais::recon::build::{Inputs, SamplerVisitor, dispatch};
use bravais::recon::{Derivative, FilterKind, GradientMethod, Sampler};
use bravais::volume::synth::{Signal, sample_box, sample_fn};
use bravais::volume::{Layout, Volume};
use glam::Vec3;

mod common;
use common::rng::Rng;

/// Evaluates value and gradient at each point with whatever sampler `dispatch` builds.
struct Eval<'a>(&'a [Vec3]);
impl SamplerVisitor for Eval<'_> {
    type Output = Vec<(f32, Vec3)>;
    fn visit<S: Sampler>(self, s: &S) -> Self::Output {
        self.0
            .iter()
            .map(|&p| (s.value(p), s.gradient(p)))
            .collect()
    }
}

fn eval(vol: &Volume, filter: FilterKind, pts: &[Vec3]) -> Vec<(f32, Vec3)> {
    let inputs = Inputs {
        volume: vol,
        signal: None,
        gradients: None,
        records: None,
        coefficients: None,
    };
    dispatch(&inputs, filter, GradientMethod::Filter, Eval(pts)).unwrap()
}

/// The lattice filters, with the lattice each runs on.
fn lattice_filters() -> Vec<(Lattice, FilterKind)> {
    let mut v = Vec::new();
    for l in Lattice::ALL {
        for f in FilterKind::on_lattice(l) {
            v.push((l, f));
        }
    }
    v
}

/// A volume of random values in [0,1] with unit coset spacing, origin (0.25, −0.5, 0.125).
fn random_volume(lattice: Lattice, n: usize, layout: Layout, seed: u64) -> Volume {
    let mut rng = Rng::new(seed);
    let vals: Vec<f64> = (0..lattice.cosets() * n * n * n)
        .map(|_| rng.f64())
        .collect();
    let idx = std::cell::Cell::new(0usize);
    sample_fn(lattice, 1.0, [0.25, -0.5, 0.125], [n; 3], layout, |_| {
        let i = idx.get();
        idx.set(i + 1);
        vals[i]
    })
    .unwrap()
}

#[test]
fn interpolating_filters_return_the_samples_at_lattice_points() {
    for (l, f) in lattice_filters() {
        let vol = random_volume(l, 10, Layout::Separate, 7);
        let mut pts = Vec::new();
        let mut want = Vec::new();
        for (c, off) in l.offsets().iter().enumerate() {
            for k in 2..8i64 {
                for j in 2..8i64 {
                    for i in 2..8i64 {
                        let u = Vec3::new(i as f32, j as f32, k as f32) + Vec3::from(*off);
                        pts.push(Vec3::new(0.25, -0.5, 0.125) + u);
                        want.push(vol.at(c, i, j, k));
                    }
                }
            }
        }
        for ((got, _), w) in eval(&vol, f, &pts).iter().zip(&want) {
            assert!((got - w).abs() < 1e-5, "{l} {f}: got {got}, sample {w}");
        }
    }
}

#[test]
fn filters_of_order_two_or_more_reproduce_linear_functions() {
    let mut rng = Rng::new(11);
    for (l, f) in lattice_filters() {
        if f.order() < 2 {
            continue;
        }
        for trial in 0..3 {
            let a = [
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            ];
            let b = rng.range(-0.5, 0.5);
            let lin = |p: [f64; 3]| b + 0.05 * (a[0] * p[0] + a[1] * p[1] + a[2] * p[2]);
            let h = 0.1;
            let vol = sample_fn(l, h, [-1.0; 3], [21; 3], Layout::Separate, lin).unwrap();
            let pts: Vec<Vec3> = (0..4000).map(|_| rng.point(-0.6, 0.6)).collect();
            for (p, (v, g)) in pts.iter().zip(eval(&vol, f, &pts)) {
                let want = lin(p.as_dvec3().to_array());
                assert!(
                    (v as f64 - want).abs() < 1e-5,
                    "{l} {f} trial {trial} at {p}: {v} vs {want}"
                );
                let gw = Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32) * 0.05;
                assert!(
                    (g - gw).abs().max_element() < 1e-4,
                    "{l} {f}: gradient {g} vs {gw}"
                );
            }
        }
    }
}

/// Walks random segments in fine steps: a C⁰ filter changes by at most `L·δ` per step of
/// length `δ`, with `L` bounded by the sample differences; any jump at a cell, octant or
/// tetrahedron boundary the segment crosses would be far larger.
#[test]
fn filters_are_continuous_across_cell_octant_and_tetrahedron_boundaries() {
    let mut rng = Rng::new(23);
    // Piecewise-constant filters (a zero derivative) jump at every cell face.
    for (l, f) in lattice_filters() {
        if f.def().derivative == Derivative::Zero {
            continue;
        }
        let vol = random_volume(l, 12, Layout::Interleaved, 99);
        for _ in 0..12 {
            let a = rng.point(3.0, 8.0);
            let dir = (rng.point(-1.0, 1.0)).normalize();
            let steps = 20_000;
            let len = 3.0f32;
            let pts: Vec<Vec3> = (0..=steps)
                .map(|i| a + dir * (len * i as f32 / steps as f32))
                .collect();
            let vals = eval(&vol, f, &pts);
            let delta = len / steps as f32;
            // Lipschitz bound for samples in [0,1]: |∇f| ≤ 2√3 (DC, box), √3 (trilinear),
            // ≤ 3·1.25·√3 (Catmull-Rom); use a generous common bound.
            let bound = 8.0 * delta;
            for w in vals.windows(2) {
                let jump = (w[1].0 - w[0].0).abs();
                assert!(jump <= bound, "{l} {f}: jump {jump} over a step of {delta}");
            }
        }
    }
}

#[test]
fn nearest_returns_the_voronoi_closest_sample() {
    let mut rng = Rng::new(5);
    for l in Lattice::ALL {
        let vol = random_volume(l, 8, Layout::Separate, 3);
        let origin = Vec3::new(0.25, -0.5, 0.125);
        let pts: Vec<Vec3> = (0..3000).map(|_| origin + rng.point(1.0, 6.0)).collect();
        for (p, (v, g)) in pts.iter().zip(eval(&vol, FilterKind::Nearest, &pts)) {
            // brute force over every sample of every coset
            let mut best = (f32::INFINITY, 0.0f32);
            let mut second = f32::INFINITY;
            for (c, off) in l.offsets().iter().enumerate() {
                for k in 0..8 {
                    for j in 0..8 {
                        for i in 0..8 {
                            let q =
                                origin + Vec3::new(i as f32, j as f32, k as f32) + Vec3::from(*off);
                            let d = q.distance_squared(*p);
                            if d < best.0 {
                                second = best.0;
                                best = (d, vol.at(c, i, j, k));
                            } else if d < second {
                                second = d;
                            }
                        }
                    }
                }
            }
            if second - best.0 > 1e-4 {
                assert_eq!(v, best.1, "{l} nearest at {p}");
            }
            assert_eq!(g, Vec3::ZERO);
        }
    }
}

/// RMSE of `filter` against Marschner–Lobb at random points of a sub-box, for a volume covering
/// that box with CC-equivalent spacing `h_cc`.
fn ml_rmse(l: Lattice, f: FilterKind, h_cc: f64) -> f64 {
    let h = l.coset_spacing_for(h_cc);
    let (lo, hi) = (-0.35, 0.35);
    let origin = [lo - 3.0 * h; 3];
    let n = ((hi - lo + 6.0 * h) / h).ceil() as usize + 1;
    let vol = sample_box(Signal::ML, l, h, origin, [n; 3], Layout::Separate).unwrap();
    let mut rng = Rng::new(77);
    let pts: Vec<Vec3> = (0..40_000).map(|_| rng.point(-0.3, 0.3)).collect();
    let vals = eval(&vol, f, &pts);
    let se: f64 = pts
        .iter()
        .zip(&vals)
        .map(|(p, (v, _))| (*v as f64 - Signal::ML.value(p.as_dvec3().to_array())).powi(2))
        .sum();
    (se / pts.len() as f64).sqrt()
}

#[test]
fn marschner_lobb_error_falls_at_the_filter_order() {
    for (l, f) in lattice_filters() {
        // order 4 reaches f32 rounding (RMSE ~1e-7) at the finer pair: measure it coarser
        let h = if f.order() >= 4 { 0.02 } else { 0.01 };
        let coarse = ml_rmse(l, f, h);
        let fine = ml_rmse(l, f, h / 2.0);
        let order = (coarse / fine).log2();
        let want = f.order() as f64;
        eprintln!("{l} {f}: RMSE {coarse:.3e} -> {fine:.3e}, order {order:.2}");
        assert!(
            (want - 0.35..=want + 0.6).contains(&order),
            "{l} {f}: RMSE {coarse:.3e} -> {fine:.3e}, measured order {order:.2}, expected {want}"
        );
    }
}

#[test]
fn analytic_gradients_are_the_derivative_of_the_filter() {
    let mut rng = Rng::new(41);
    // Piecewise-constant filters (a zero derivative) jump at every cell face.
    for (l, f) in lattice_filters() {
        if f.def().derivative == Derivative::Zero {
            continue;
        }
        let vol = sample_box(
            Signal::ML,
            l,
            l.coset_spacing_for(0.05),
            [-1.0; 3],
            [41; 3],
            Layout::Separate,
        )
        .unwrap();
        let pts: Vec<Vec3> = (0..2000).map(|_| rng.point(-0.7, 0.7)).collect();
        let eps = 2e-5f32; // probes straddle a piece boundary for ~0.1 % of points at this spacing
        let mut probe = Vec::new();
        for p in &pts {
            for k in 0..3 {
                let mut e = Vec3::ZERO;
                e[k] = eps;
                probe.push(*p + e);
                probe.push(*p - e);
            }
        }
        let base = eval(&vol, f, &pts);
        let fd = eval(&vol, f, &probe);
        let mut bad = 0;
        for (i, (_, g)) in base.iter().enumerate() {
            let num = Vec3::new(
                (fd[6 * i].0 - fd[6 * i + 1].0) / (2.0 * eps),
                (fd[6 * i + 2].0 - fd[6 * i + 3].0) / (2.0 * eps),
                (fd[6 * i + 4].0 - fd[6 * i + 5].0) / (2.0 * eps),
            );
            if (num - *g).abs().max_element() > 0.02 * (1.0 + g.abs().max_element()) {
                bad += 1; // the probe straddled a piece boundary, where the derivative jumps
            }
        }
        assert!(
            bad * 100 < pts.len(),
            "{l} {f}: {bad} of {} gradients disagree",
            pts.len()
        );
    }
}

#[test]
fn precomputed_lattice_gradients_are_exact_on_quadratics() {
    let q = |p: [f64; 3]| {
        0.3 + 0.1 * p[0] * p[0] - 0.2 * p[1] * p[1] + 0.05 * p[2] * p[2] + 0.1 * p[0] * p[1]
            - 0.07 * p[2]
    };
    let dq = |p: [f64; 3]| {
        [
            0.2 * p[0] + 0.1 * p[1],
            -0.4 * p[1] + 0.1 * p[0],
            0.1 * p[2] - 0.07,
        ]
    };
    for l in Lattice::ALL {
        let h = 0.1;
        let vol = sample_fn(l, h, [-1.0; 3], [21; 3], Layout::Interleaved, q).unwrap();
        let g = gradients::precompute(&vol);
        for (c, off) in l.offsets().iter().enumerate() {
            for k in 2..18 {
                for j in 2..18 {
                    for i in 2..18 {
                        let p = [i, j, k].map(|x| x as f64);
                        let p = [0, 1, 2].map(|a| -1.0 + h * (p[a] + off[a] as f64));
                        let want = dq(p);
                        for a in 0..3 {
                            let got = g[a].at(c, i, j, k) as f64;
                            assert!(
                                (got - want[a]).abs() < 2e-5,
                                "{l} axis {a} at {p:?}: {got} vs {}",
                                want[a]
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn separate_and_interleaved_storage_reconstruct_identically() {
    let mut rng = Rng::new(8);
    let pts: Vec<Vec3> = (0..2000)
        .map(|_| Vec3::new(0.25, -0.5, 0.125) + rng.point(0.0, 9.0))
        .collect();
    for (l, f) in lattice_filters() {
        let sep = random_volume(l, 9, Layout::Separate, 1);
        let int = sep.with_layout(Layout::Interleaved);
        assert_eq!(eval(&sep, f, &pts), eval(&int, f, &pts), "{l} {f}");
    }
}
