//! Spline coefficients: the one-time pass that turns samples into the coefficients a
//! non-interpolating spline reads (RECONSTRUCTION.md §9; Unser, IEEE SPM 1999, §III).
//!
//! A B-spline or box spline `φ` reconstructs `f(p) = Σ_k c_k φ(p − k)`. Sampled at the lattice
//! points, that is a discrete convolution `f_j = Σ_k c_k φ(j − k)`; the prefilter solves it for
//! `c`, so that `f` interpolates the samples and keeps the spline's full approximation order.
//!
//! **Boundary.** Every bravais filter reads indices clamped to the volume (clamp-to-edge), so a
//! coefficient outside the volume is the nearest one inside. The prefilter solves the system
//! *with that same boundary*: `f_j = Σ_k c_{clamp(k)} φ(j − k)` for every sample `j`. The spline
//! then interpolates every sample, up to the faces, with no padding and no extra coefficients;
//! what it gives up is polynomial reproduction within the support of a face (the clamped
//! coefficients make the field's normal derivative small there), so the error between the
//! outermost samples is O(h) instead of O(h^order): order 0.7–1.2 and about 1000× the interior
//! error at h = 1/32 in the test below (`the_clamped_boundary_…`). The study measures inside the
//! volume, where the order is the spline's.
//!
//! * **CC tensor B-splines**: the system is separable, one symmetric tridiagonal Toeplitz
//!   system per line with `φ` at the samples `(1, 4, 1)/6` (cubic) or `(1, 6, 1)/8`
//!   (quadratic); clamping adds the outer weight to the first and last diagonal entry. Each
//!   line is solved exactly by Gaussian elimination without pivoting (Thomas' algorithm: the
//!   matrix is strictly diagonally dominant), the elimination factors shared by all lines of
//!   an axis. This is Unser's recursive filter (pole `√3 − 2`, resp. `√8 − 3`) with the clamped
//!   boundary in place of the mirror one.
//!
//! Samples without data (NaN) are replaced by the mean of the others for the solve, and their
//! own coefficient is NaN afterwards, so every reconstruction that reads it is no data.

use std::time::Instant;

use rayon::prelude::*;

use crate::lattice::Lattice;
use crate::volume::Volume;

/// The interpolation system a prefiltered filter needs solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Prefilter {
    /// CC cubic B-spline: `(1, 4, 1)/6` per axis.
    CubicBSpline,
    /// CC quadratic B-spline: `(1, 6, 1)/8` per axis.
    QuadraticBSpline,
    /// BCC quintic box spline: `2/5` at the point, `1/20` at its 8 first and `1/30` at its 6
    /// second neighbours.
    BccQuintic,
    /// FCC six-direction box spline: `1/2` at the point, `1/24` at its 12 first neighbours.
    FccSix,
}

impl Prefilter {
    /// The lattice it applies to.
    pub fn lattice(self) -> Lattice {
        match self {
            Prefilter::CubicBSpline | Prefilter::QuadraticBSpline => Lattice::Cc,
            Prefilter::BccQuintic => Lattice::Bcc,
            Prefilter::FccSix => Lattice::Fcc,
        }
    }

    /// A short description for reports (`info`, `profile`).
    pub fn describe(self) -> &'static str {
        match self {
            Prefilter::CubicBSpline => {
                "exact cubic B-spline interpolation, (1,4,1)/6 per axis, clamped boundary"
            }
            Prefilter::QuadraticBSpline => {
                "exact quadratic B-spline interpolation, (1,6,1)/8 per axis, clamped boundary"
            }
            Prefilter::BccQuintic => {
                "BCC quintic box-spline interpolation, preconditioned Richardson to 1e-6, clamped boundary"
            }
            Prefilter::FccSix => {
                "FCC six-direction box-spline interpolation, preconditioned Richardson to 1e-6, clamped boundary"
            }
        }
    }
}

/// A coefficient volume and what it cost.
#[derive(Clone, Debug)]
pub struct Coefficients {
    /// Which system was solved.
    pub prefilter: Prefilter,
    /// The coefficients: the source's geometry and layout, stored as `f32`.
    pub volume: Volume,
    /// Wall time of the solve, in milliseconds.
    pub build_ms: f64,
    /// Corrections the iterative solve made (BCC, FCC); 0 for the exact CC solve.
    pub iterations: usize,
}

impl Coefficients {
    /// Bytes the coefficients take.
    pub fn bytes(&self) -> usize {
        self.volume.storage_bytes()
    }
}

/// Solves `prefilter`'s interpolation system on `vol` (see the module documentation).
///
/// # Panics
/// If `vol` is not on the prefilter's lattice (a caller bug: the filter table pairs them).
pub fn coefficients(vol: &Volume, prefilter: Prefilter) -> Coefficients {
    assert_eq!(
        vol.lattice(),
        prefilter.lattice(),
        "{prefilter:?} on {}",
        vol.lattice()
    );
    let start = Instant::now();
    let mut c = vol.values();
    let holes = fill_holes(&mut c);
    let dims = vol.dims();
    let mut iterations = 0;
    match prefilter {
        Prefilter::CubicBSpline => tensor_solve(&mut c, dims, 4.0 / 6.0, 1.0 / 6.0),
        Prefilter::QuadraticBSpline => tensor_solve(&mut c, dims, 6.0 / 8.0, 1.0 / 8.0),
        Prefilter::BccQuintic | Prefilter::FccSix => {
            (c, iterations) = lattice_solve(&c, dims, prefilter);
        }
    }
    for i in holes {
        c[i] = f32::NAN;
    }
    let [nx, ny, nz] = dims;
    let coset = nx * ny * nz;
    let volume = vol.map_samples(false, |s, i, j, k| {
        c[s * coset + i as usize + nx * (j as usize + ny * k as usize)]
    });
    Coefficients {
        prefilter,
        volume,
        build_ms: start.elapsed().as_secs_f64() * 1e3,
        iterations,
    }
}

/// Half-unit offsets and weights of a stencil (see [`lattice_solve`]).
type Stencil = Vec<([i64; 3], f32)>;

/// The box spline at the lattice points (`S`) and its quasi-interpolant (`Q`), in half-units.
fn stencils(p: Prefilter) -> (Stencil, Stencil) {
    let mut first = Vec::new();
    let mut second = Vec::new();
    match p {
        Prefilter::BccQuintic => {
            for x in [-1, 1] {
                for y in [-1, 1] {
                    for z in [-1, 1] {
                        first.push([x, y, z]);
                    }
                }
            }
            for a in 0..3 {
                for s in [-2, 2] {
                    let mut d = [0; 3];
                    d[a] = s;
                    second.push(d);
                }
            }
            let s = [([0; 3], 2.0 / 5.0)]
                .into_iter()
                .chain(first.iter().map(|&d| (d, 1.0 / 20.0)))
                .chain(second.iter().map(|&d| (d, 1.0 / 30.0)))
                .collect();
            let q = [([0; 3], 5.0 / 3.0)]
                .into_iter()
                .chain(first.iter().map(|&d| (d, -1.0 / 12.0)))
                .collect();
            (s, q)
        }
        Prefilter::FccSix => {
            for a in [-1, 1] {
                for b in [-1, 1] {
                    first.extend([[a, b, 0], [a, 0, b], [0, a, b]]);
                }
            }
            let s = [([0; 3], 0.5)]
                .into_iter()
                .chain(first.iter().map(|&d| (d, 1.0 / 24.0)))
                .collect();
            let q = [([0; 3], 1.5)]
                .into_iter()
                .chain(first.iter().map(|&d| (d, -1.0 / 24.0)))
                .collect();
            (s, q)
        }
        _ => unreachable!("a CC prefilter is separable"),
    }
}

/// The largest number of iterations [`lattice_solve`] runs.
pub const MAX_ITERATIONS: usize = 100;

/// Solves `S c = f` on a BCC or FCC volume (coset-major, x-fastest, clamped reads) by Richardson
/// iteration preconditioned with the quasi-interpolant `Q`:
///
/// ```text
/// c₀ = τ Q f,   c_{n+1} = c_n + τ Q (f − S c_n),   τ = 2 / (λ_min + λ_max)
/// ```
///
/// `S` is the box spline sampled at the lattice points; `Q = 1/Ŝ` to second order in the
/// frequency (the quasi-interpolant that keeps the spline's order: `5/3, −1/12` on the first
/// neighbours for the BCC quintic, `3/2, −1/24` for the FCC six-direction spline, from the
/// second moments `μ = (2/3)I`, `(1/3)I` of the weights; Condat & Van De Ville, "Quasi-
/// interpolating spline models", IEEE SPL 2007). Over the Brillouin zone `Q̂Ŝ` lies in
/// `[1/3, 1]` (BCC) and `[5/9, 1]` (FCC), so the error shrinks by at least `1/2` and `2/7` per
/// iteration. It stops when the largest residual is below 1e-6 of the data's range (a few
/// f32 ulps), when f32 rounding keeps it from falling by a tenth, or after [`MAX_ITERATIONS`];
/// it returns the coefficients and the corrections it made.
fn lattice_solve(f: &[f32], dims: [usize; 3], p: Prefilter) -> (Vec<f32>, usize) {
    let (s, q) = stencils(p);
    let lo = match p {
        Prefilter::BccQuintic => 1.0f32 / 3.0,
        _ => 5.0 / 9.0,
    };
    let tau = 2.0 / (lo + 1.0);
    let q: Stencil = q.into_iter().map(|(d, w)| (d, w * tau)).collect();
    let range = f
        .iter()
        .filter(|v| v.is_finite())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let tol = 1e-6 * (range.1 - range.0).max(f32::MIN_POSITIVE);
    let lattice = p.lattice();
    let mut c = vec![0.0f32; f.len()];
    apply(f, dims, lattice, &q, &mut c);
    let (mut r, mut dc) = (vec![0.0f32; f.len()], vec![0.0f32; f.len()]);
    let mut best = f32::INFINITY;
    let mut iterations = 0;
    while iterations < MAX_ITERATIONS {
        // r = f − S c, in place of S c, and its largest entry.
        apply(&c, dims, lattice, &s, &mut r);
        let worst = r
            .par_iter_mut()
            .zip(f)
            .map(|(ri, fi)| {
                *ri = fi - *ri;
                ri.abs()
            })
            .reduce(|| 0.0, f32::max);
        // Done at the tolerance, or where f32 rounding stops the residual from falling.
        if worst <= tol || worst > 0.9 * best {
            break;
        }
        best = worst;
        apply(&r, dims, lattice, &q, &mut dc);
        c.par_iter_mut().zip(&dc).for_each(|(ci, di)| *ci += di);
        iterations += 1;
    }
    (c, iterations)
}

/// `Σ_m w_m · v(P + d_m)` at every lattice point `P` of a BCC or FCC volume (coset-major,
/// x-fastest), each neighbour read clamp-to-edge in its own coset like every filter's reads.
///
/// Row by row: each output row gathers every tap's shifted source row while it sits in L1, the
/// interior as a plain shifted slice (vectorised), the one or two clamped ends apart.
fn apply(v: &[f32], dims: [usize; 3], lattice: Lattice, st: &Stencil, out: &mut [f32]) {
    let [nx, ny, nz] = dims;
    let coset = nx * ny * nz;
    let parity: Vec<[i64; 3]> = lattice
        .offsets()
        .iter()
        .map(|o| o.map(|x| (2.0 * x) as i64))
        .collect();
    let coset_of = |e: [i64; 3]| match lattice {
        Lattice::Bcc => e[0] as usize,
        _ => (2 * e[0] + e[1]) as usize,
    };
    debug_assert_eq!(out.len(), v.len());
    out.par_chunks_mut(nx * ny)
        .enumerate()
        .for_each(|(slab, dst)| {
            let (c, k) = (slab / nz, slab % nz);
            let e = parity[c];
            // Per tap: the source coset, its index shift and its weight. The neighbour P + d of
            // sample (i, j, k) of coset c lies in the coset of e + d, its index shifted by
            // ⌊(e + d)/2⌋.
            let taps: Vec<(usize, [i64; 3], f32)> = st
                .iter()
                .map(|&(d, w)| {
                    let sum = [e[0] + d[0], e[1] + d[1], e[2] + d[2]];
                    (
                        coset_of(sum.map(|x| x.rem_euclid(2))),
                        sum.map(|x| x.div_euclid(2)),
                        w,
                    )
                })
                .collect();
            let clamp = |x: i64, n: usize| x.clamp(0, n as i64 - 1) as usize;
            for j in 0..ny {
                let out_row = &mut dst[nx * j..][..nx];
                out_row.fill(0.0);
                for &(c2, sh, w) in &taps {
                    let (jj, kk) = (clamp(j as i64 + sh[1], ny), clamp(k as i64 + sh[2], nz));
                    let row = &v[c2 * coset + nx * (jj + ny * kk)..][..nx];
                    // Interior: i + sh₀ inside the row.
                    let lo = (-sh[0]).clamp(0, nx as i64) as usize;
                    let hi = (nx as i64 - sh[0].max(0)).max(lo as i64) as usize;
                    let from = (lo as i64 + sh[0]) as usize;
                    for (o, x) in out_row[lo..hi].iter_mut().zip(&row[from..]) {
                        *o += w * x;
                    }
                    for i in (0..lo).chain(hi..nx) {
                        out_row[i] += w * row[clamp(i as i64 + sh[0], nx)];
                    }
                }
            }
        });
}

/// Replaces NaN samples by the mean of the others; returns where they were.
fn fill_holes(c: &mut [f32]) -> Vec<usize> {
    let holes: Vec<usize> = (0..c.len()).filter(|&i| c[i].is_nan()).collect();
    if !holes.is_empty() {
        let (sum, n) = c
            .iter()
            .filter(|v| !v.is_nan())
            .fold((0.0f64, 0usize), |(s, n), &v| (s + v as f64, n + 1));
        let mean = if n > 0 { (sum / n as f64) as f32 } else { 0.0 };
        for &i in &holes {
            c[i] = mean;
        }
    }
    holes
}

/// Solves the separable clamped tridiagonal system `(e, d, e)` along x, y and z of a CC volume
/// stored x-fastest in `c`.
fn tensor_solve(c: &mut [f32], dims: [usize; 3], d: f64, e: f64) {
    let [nx, ny, _] = dims;
    // x: each line is contiguous; y: each z-slab holds nx interleaved lines; z: one block of
    // nx·ny interleaved lines.
    let x = Thomas::new(dims[0], d, e);
    c.par_chunks_mut(nx).for_each(|line| x.solve(line, 1));
    let y = Thomas::new(dims[1], d, e);
    c.par_chunks_mut(nx * ny).for_each(|slab| y.solve(slab, nx));
    let z = Thomas::new(dims[2], d, e);
    z.solve(c, nx * ny);
}

/// Gaussian elimination of the `n × n` symmetric tridiagonal Toeplitz matrix with diagonal `d`
/// and off-diagonal `e`, whose first and last diagonal entries are `d + e` (the clamped
/// boundary): the pivots `m_k` and the upper factors `e/m_k`, shared by every line.
struct Thomas {
    inv_m: Vec<f32>,
    upper: Vec<f32>,
    e: f32,
}

impl Thomas {
    fn new(n: usize, d: f64, e: f64) -> Thomas {
        let mut inv_m = Vec::with_capacity(n);
        let mut upper = Vec::with_capacity(n);
        let mut prev = 0.0f64;
        for k in 0..n {
            let mut diag = d;
            if k == 0 {
                diag += e;
            }
            if k == n - 1 {
                diag += e;
            }
            let m = diag - e * prev;
            prev = e / m;
            inv_m.push((1.0 / m) as f32);
            upper.push(prev as f32);
        }
        Thomas {
            inv_m,
            upper,
            e: e as f32,
        }
    }

    /// Solves the `stride` interleaved lines of `block` (`block.len() = n · stride`) in place.
    fn solve(&self, block: &mut [f32], stride: usize) {
        let n = self.inv_m.len();
        for b in &mut block[..stride] {
            *b *= self.inv_m[0];
        }
        for k in 1..n {
            let (done, rest) = block.split_at_mut(k * stride);
            let prev = &done[(k - 1) * stride..];
            let row = &mut rest[..stride];
            let (e, inv) = (self.e, self.inv_m[k]);
            for (r, p) in row.iter_mut().zip(prev) {
                *r = (*r - e * *p) * inv;
            }
        }
        for k in (0..n.saturating_sub(1)).rev() {
            let (head, tail) = block.split_at_mut((k + 1) * stride);
            let row = &mut head[k * stride..];
            let next = &tail[..stride];
            let u = self.upper[k];
            for (r, x) in row.iter_mut().zip(next) {
                *r -= u * *x;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::{Layout, Normalize, RawSamples};

    fn cc(dims: [usize; 3], f: impl Fn(usize, usize, usize) -> f32) -> Volume {
        let mut v = Vec::new();
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    v.push(f(i, j, k));
                }
            }
        }
        Volume::new(
            Lattice::Cc,
            dims,
            [1.0; 3],
            [0.0; 3],
            Layout::Separate,
            &RawSamples::F32(v),
            Normalize::Fixed(0.0, 1.0),
        )
        .unwrap()
    }

    /// The clamped system applied to the solution gives back the samples, on every line of
    /// every axis, for both B-splines and for lines of 1, 2 and many samples.
    #[test]
    fn the_coefficients_solve_the_clamped_system() {
        for dims in [[7, 5, 4], [1, 2, 9], [16, 3, 1]] {
            let vol = cc(dims, |i, j, k| {
                ((i * 7 + j * 13 + k * 29) % 11) as f32 * 0.1
            });
            let f = vol.values();
            for (p, (d, e)) in [
                (Prefilter::CubicBSpline, (4.0 / 6.0, 1.0 / 6.0)),
                (Prefilter::QuadraticBSpline, (6.0 / 8.0, 1.0 / 8.0)),
            ] {
                let c = coefficients(&vol, p).volume;
                let at = |i: i64, j: i64, k: i64| c.at(0, i, j, k) as f64;
                let w = [e, d, e];
                for k in 0..dims[2] as i64 {
                    for j in 0..dims[1] as i64 {
                        for i in 0..dims[0] as i64 {
                            let mut s = 0.0;
                            for (a, wa) in w.iter().enumerate() {
                                for (b, wb) in w.iter().enumerate() {
                                    for (cc, wc) in w.iter().enumerate() {
                                        s += wa
                                            * wb
                                            * wc
                                            * at(
                                                i + a as i64 - 1,
                                                j + b as i64 - 1,
                                                k + cc as i64 - 1,
                                            );
                                    }
                                }
                            }
                            let want =
                                f[i as usize + dims[0] * (j as usize + dims[1] * k as usize)];
                            assert!(
                                (s - want as f64).abs() < 2e-6,
                                "{p:?} {dims:?} ({i},{j},{k}): {s} vs {want}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// The clamped boundary's price, measured (module documentation): on a field that varies
    /// along x only, sampled at coset spacings 1/16 and 1/32, each spline's error within one
    /// coset spacing of an x face falls at a lower order than inside, where it falls at the
    /// spline's order. (A field constant along y and z has coefficients constant along them, so
    /// the y and z faces cost nothing here.) Prints the errors and orders it asserts on.
    #[test]
    fn the_clamped_boundary_lowers_the_order_only_within_the_support_of_a_face() {
        use crate::recon::build::{Inputs, SamplerVisitor, dispatch};
        use crate::recon::{FilterKind, GradientMethod, Sampler};
        use glam::Vec3;
        fn g(x: f64) -> f64 {
            (6.0 * x + 0.3).sin() + 0.5 * (9.0 * x).cos()
        }
        struct Rms<'a> {
            points: &'a [f64],
            yz: f32,
        }
        impl SamplerVisitor for Rms<'_> {
            type Output = f64;
            fn visit<S: Sampler>(self, s: &S) -> f64 {
                let se: f64 = self
                    .points
                    .iter()
                    .map(|&x| {
                        (s.value(Vec3::new(x as f32, self.yz, self.yz)) as f64 - g(x)).powi(2)
                    })
                    .sum();
                (se / self.points.len() as f64).sqrt()
            }
        }
        for (filter, order) in [
            (FilterKind::TricubicBSpline, 4.0),
            (FilterKind::TriquadraticBSpline, 3.0),
            (FilterKind::QuinticBoxSpline, 4.0),
            (FilterKind::SixDirectionBoxSpline, 3.0),
        ] {
            let prefilter = filter.def().prefilter.unwrap();
            let lattice = prefilter.lattice();
            // RMS error within one coset spacing of the low and the high x face, and inside.
            let errors = |n: usize| -> [f64; 3] {
                let h = 1.0 / n as f64;
                let dims = [n, 8, 8];
                let zero = Volume::new(
                    lattice,
                    dims,
                    [h; 3],
                    [0.0; 3],
                    Layout::Separate,
                    &RawSamples::F32(vec![0.0; n * 64 * lattice.cosets()]),
                    Normalize::Fixed(0.0, 1.0),
                )
                .unwrap();
                let offsets = lattice.offsets();
                let vol = zero.map_samples(false, |c, i, _, _| {
                    g(h * (i as f64 + offsets[c][0] as f64)) as f32
                });
                let c = coefficients(&vol, prefilter).volume;
                let inputs = Inputs {
                    coefficients: Some(&c),
                    ..Inputs::of(&vol)
                };
                let top = h * (n - 1) as f64;
                let rms = |a: f64, b: f64| {
                    let points: Vec<f64> = (0..400)
                        .map(|i| a + (b - a) * (i as f64 + 0.5) / 400.0)
                        .collect();
                    let yz = (3.5 * h) as f32;
                    dispatch(
                        &inputs,
                        filter,
                        GradientMethod::Filter,
                        Rms {
                            points: &points,
                            yz,
                        },
                    )
                    .unwrap()
                };
                [rms(0.0, h), rms(top - h, top), rms(0.3 * top, 0.7 * top)]
            };
            let (coarse, fine) = (errors(16), errors(32));
            let slope: Vec<f64> = (0..3).map(|r| (coarse[r] / fine[r]).log2()).collect();
            println!(
                "{}: RMSE at h = 1/32: low face {:.2e}, high face {:.2e}, inside {:.2e}; orders {:.2} {:.2} {:.2}",
                filter.name(),
                fine[0],
                fine[1],
                fine[2],
                slope[0],
                slope[1],
                slope[2]
            );
            assert!(
                (slope[2] - order).abs() < 0.5,
                "{filter:?} inside: {slope:?}"
            );
            for face in 0..2 {
                assert!(
                    slope[face] < slope[2] - 0.8,
                    "{filter:?} face {face}: {slope:?}"
                );
                assert!(
                    fine[face] > 3.0 * fine[2],
                    "{filter:?} face {face}: {fine:?}"
                );
            }
        }
    }

    #[test]
    fn a_sample_without_data_has_a_nan_coefficient_and_the_rest_stay_finite() {
        let mut vol_vals: Vec<f32> = (0..64).map(|i| i as f32 / 64.0).collect();
        vol_vals[21] = f32::NAN;
        let vol = Volume::with_no_data(
            Lattice::Cc,
            [4, 4, 4],
            [1.0; 3],
            [0.0; 3],
            Layout::Separate,
            &RawSamples::F32(vol_vals),
            Normalize::Fixed(0.0, 1.0),
        )
        .unwrap();
        let c = coefficients(&vol, Prefilter::CubicBSpline).volume.values();
        assert!(c[21].is_nan());
        assert_eq!(c.iter().filter(|v| v.is_nan()).count(), 1);
    }
}
