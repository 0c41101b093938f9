//! `bravais accuracy`: a filter's error against the exact signal, and its cost per evaluation.
//!
//! Protocol (after the Monte-Carlo L2 of sisl and Entezari et al., RECONSTRUCTION.md §6.3): sample
//! the signal on the lattice over `[−1,1]³` at about `N` samples ([`synth::cube_geometry`]:
//! `h_cc = 2/N^(1/3)`, coset-0 origin at `(−1,−1,−1)`), evaluate the filter at `M` uniform random
//! points of `[−0.9, 0.9]³` (a margin that keeps boundary clamping out of the error), and report
//! `RMSE = √(mean (f − g)²)`, the maximum error, and the mean time of one evaluation on one
//! thread (the timed loop evaluates the filter only, never the exact signal): by default through
//! the 8-lane SIMD kernel on packets of 8 consecutive probe points, or the scalar reference.
//! The error is measured on whichever path was timed.

use std::time::Instant;

use glam::Vec3;
use serde::Serialize;

use crate::lattice::Lattice;
use crate::recon::build::{Inputs, ReconError, SamplerVisitor, dispatch};
use crate::recon::simd::{LANES, P8};
use crate::recon::{FilterKind, GradientMethod, Sampler};
use crate::volume::Layout;
use crate::volume::synth::{self, Signal};

/// One accuracy measurement.
#[derive(Clone, Debug, Serialize)]
pub struct AccuracyReport {
    pub signal: &'static str,
    pub lattice: Lattice,
    pub filter: String,
    /// Samples actually stored (all cosets).
    pub samples: usize,
    /// Coset spacing `h`.
    pub spacing: f64,
    /// CC-equivalent spacing.
    pub cc_spacing: f64,
    pub points: usize,
    pub seed: u64,
    pub rmse: f64,
    pub max_error: f64,
    pub ns_per_sample: f64,
    /// `simd` (8-lane packets, the renderer's path) or `scalar` (the reference).
    pub path: &'static str,
}

/// SplitMix64: a small, well-mixed deterministic generator for reproducible probe points.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` uniform random points of `[−0.9, 0.9]³` from `seed` (the probe points of every accuracy
/// measurement: the same seed gives the same points at every sample count and on every lattice).
pub fn probe_points(n: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = SplitMix64(seed);
    (0..n)
        .map(|_| {
            let mut c = || (rng.next_f64() * 1.8 - 0.9) as f32;
            Vec3::new(c(), c(), c())
        })
        .collect()
}

struct Timed<'a> {
    points: &'a [Vec3],
    scalar: bool,
}

impl SamplerVisitor for Timed<'_> {
    type Output = (Vec<f32>, f64);
    fn visit<S: Sampler>(self, s: &S) -> Self::Output {
        let pts = self.points;
        let mut out = vec![0.0f32; pts.len()];
        // one warm-up pass over a slice, so page faults are not timed
        for (o, p) in out.iter_mut().zip(pts).take(1000) {
            *o = s.value(*p);
        }
        let t = Instant::now();
        if self.scalar {
            for (o, p) in out.iter_mut().zip(pts) {
                *o = std::hint::black_box(s.value(std::hint::black_box(*p)));
            }
        } else {
            // 8-lane packets of consecutive probe points; a short tail is padded with its last point
            for (o, p) in out.chunks_mut(LANES).zip(pts.chunks(LANES)) {
                let lanes: [Vec3; LANES] = std::array::from_fn(|i| p[i.min(p.len() - 1)]);
                let v = s.value8(std::hint::black_box(&P8::from_points(&lanes)));
                o.copy_from_slice(&v.to_array()[..o.len()]);
            }
        }
        let ns = t.elapsed().as_nanos() as f64 / pts.len().max(1) as f64;
        (out, ns)
    }
}

/// Measures `filter` on `signal` sampled on `lattice` at about `samples` samples.
pub fn measure(
    signal: Signal,
    lattice: Lattice,
    filter: FilterKind,
    samples: usize,
    points: usize,
    seed: u64,
    scalar: bool,
) -> Result<AccuracyReport, ReconError> {
    crate::recon::build::check(filter, lattice, true)?;
    let vol = synth::sample_cube(signal, lattice, samples, Layout::Separate)
        .expect("synthetic cube geometry is always valid");
    let pts = probe_points(points, seed);
    let inputs = Inputs {
        volume: &vol,
        signal: Some(signal),
        gradients: None,
        records: None,
        coefficients: None,
    };
    let (vals, ns) = dispatch(
        &inputs,
        filter,
        GradientMethod::Filter,
        Timed {
            points: &pts,
            scalar,
        },
    )?;
    let mut se = 0.0f64;
    let mut max_error = 0.0f64;
    for (p, v) in pts.iter().zip(&vals) {
        let e = (*v as f64 - signal.value(p.as_dvec3().to_array())).abs();
        se += e * e;
        max_error = max_error.max(e);
    }
    let h = vol.spacing()[0];
    Ok(AccuracyReport {
        signal: signal.name(),
        lattice,
        filter: filter.name().to_string(),
        samples: vol.sample_count(),
        spacing: h,
        cc_spacing: vol.cc_equivalent_spacing(),
        points,
        seed,
        rmse: (se / points.max(1) as f64).sqrt(),
        max_error,
        ns_per_sample: ns,
        path: if scalar { "scalar" } else { "simd" },
    })
}
