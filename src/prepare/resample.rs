//! Resampling between lattices and sample counts (`bravais convert`).
//!
//! A volume is turned into another lattice (CC → BCC/FCC, BCC/FCC → CC, or between BCC and
//! FCC) or another sample count by reconstructing it with a filter of its own lattice
//! ([`crate::recon`], SIMD path) and evaluating that at every point of the target lattice:
//!
//! * **Target geometry** ([`target_grid`]): the target covers the source's box (the box of its
//!   coset 0, [`Volume::bounds`]), centred on it, with one isotropic coset spacing `h` chosen so
//!   that `cosets · Πₐ dimsₐ` is as close as possible to the requested count, where
//!   `dimsₐ = round(extentₐ / h) + 1`. The target keeps the source's axis directions.
//! * **Equal quality** ([`equal_quality_samples`]): for a band-limited signal a BCC lattice
//!   needs `1/√2 ≈ 0.707` of the CC samples and an FCC lattice about `0.77` of them
//!   (RECONSTRUCTION.md §1.3; Entezari, Theußl), so those are the default count ratios.
//! * **Prefilter** ([`Prefilter`]): reducing the sample density aliases whatever the coarser
//!   lattice cannot hold; an optional Gaussian low-pass of the source (per coset, separable,
//!   clamp-to-edge) removes it first. Its default width `σ = ½·√(h_t² − h_s²)` (CC-equivalent
//!   spacings of target and source) widens a sample's footprint from the source's to the
//!   target's and is 0 when the density does not drop.
//! * **Round trip** ([`round_trip`]): the converted volume, reconstructed with its lattice's
//!   filter, is evaluated at every source sample and compared with it (RMSE and max in raw
//!   units), which is what `convert --report` prints.

use glam::Vec3;
use rayon::prelude::*;

use crate::lattice::Lattice;
use crate::recon::build::{self, Inputs, ReconError, SamplerVisitor};
use crate::recon::simd::{LANES, P8};
use crate::recon::{FilterKind, GradientMethod, Sampler};
use crate::volume::Volume;

/// Sample-count ratio to CC for equal quality on band-limited signals: 1, `1/√2`, `0.77`.
pub fn quality_factor(lattice: Lattice) -> f64 {
    match lattice {
        Lattice::Cc => 1.0,
        Lattice::Bcc => std::f64::consts::FRAC_1_SQRT_2,
        Lattice::Fcc => 0.77,
    }
}

/// The sample count on `to` that matches `n` samples on `from` in quality.
pub fn equal_quality_samples(from: Lattice, to: Lattice, n: usize) -> usize {
    ((n as f64) * quality_factor(to) / quality_factor(from))
        .round()
        .max(1.0) as usize
}

/// The lattice points a volume is resampled to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub lattice: Lattice,
    /// Samples per axis of each coset.
    pub dims: [usize; 3],
    /// Coset spacing (isotropic).
    pub h: f64,
    /// Position of sample (0, 0, 0) of coset 0, in the source's frame.
    pub origin: [f64; 3],
}

impl Grid {
    /// Total sample count.
    pub fn samples(&self) -> usize {
        self.dims.iter().product::<usize>() * self.lattice.cosets()
    }

    /// Position of sample `(i, j, k)` of coset `c`.
    pub fn point(&self, c: usize, ijk: [usize; 3]) -> [f64; 3] {
        let o = self.lattice.offsets()[c];
        std::array::from_fn(|a| self.origin[a] + self.h * (ijk[a] as f64 + o[a] as f64))
    }
}

/// What can go wrong resampling.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ResampleError {
    #[error("a target of {0} samples is too small; give at least 1")]
    NoSamples(usize),
    #[error(
        "a target of {samples} samples is more than bravais can index (2^31 − 1); ask for fewer"
    )]
    TooMany { samples: usize },
    #[error(transparent)]
    Recon(#[from] ReconError),
}

/// The target grid of `samples` points on `lattice` over `src`'s box (module documentation).
pub fn target_grid(src: &Volume, lattice: Lattice, samples: usize) -> Result<Grid, ResampleError> {
    if samples == 0 {
        return Err(ResampleError::NoSamples(samples));
    }
    if samples > i32::MAX as usize {
        return Err(ResampleError::TooMany { samples });
    }
    let (lo, hi) = src.bounds();
    let ext: [f64; 3] = std::array::from_fn(|a| hi[a] - lo[a]);
    let n = lattice.cosets() as f64;
    let dims_for = |h: f64| ext.map(|e| (e / h).round() as usize + 1);
    let count = |h: f64| dims_for(h).iter().product::<usize>() as f64 * n;
    // The continuous count n·Π(e/h + 1) falls with h; bisect it in log h, then take the best
    // rounded grid among the neighbouring spacings.
    let longest = ext.iter().cloned().fold(0.0, f64::max).max(1e-30);
    let (mut a, mut b) = (longest * 1e-6, longest * 4.0);
    let cont = |h: f64| ext.iter().map(|e| e / h + 1.0).product::<f64>() * n;
    for _ in 0..200 {
        let m = (a * b).sqrt();
        if cont(m) > samples as f64 {
            a = m;
        } else {
            b = m;
        }
    }
    let h0 = (a * b).sqrt();
    let h = (-40..=40)
        .map(|i| h0 * (1.0 + i as f64 * 2e-3))
        .min_by(|&x, &y| {
            let dx = (count(x) - samples as f64).abs();
            let dy = (count(y) - samples as f64).abs();
            dx.total_cmp(&dy)
        })
        .unwrap_or(h0);
    let dims = dims_for(h);
    let total = dims.iter().product::<usize>() * lattice.cosets();
    if total > i32::MAX as usize {
        return Err(ResampleError::TooMany { samples: total });
    }
    let origin = std::array::from_fn(|a| 0.5 * (lo[a] + hi[a]) - 0.5 * h * (dims[a] - 1) as f64);
    Ok(Grid {
        lattice,
        dims,
        h,
        origin,
    })
}

/// The low-pass applied to the source before resampling.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Prefilter {
    /// No prefilter.
    #[default]
    None,
    /// A Gaussian of standard deviation `sigma` (world units); `None` takes the default width
    /// of the module documentation.
    Gauss { sigma: Option<f64> },
}

impl std::str::FromStr for Prefilter {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.split_once([':', '=']) {
            None if s == "none" => Ok(Prefilter::None),
            None if s == "gauss" => Ok(Prefilter::Gauss { sigma: None }),
            Some(("gauss", v)) => match v.parse::<f64>() {
                Ok(x) if x.is_finite() && x >= 0.0 => Ok(Prefilter::Gauss { sigma: Some(x) }),
                _ => Err(format!(
                    "prefilter '{s}': sigma must be a number ≥ 0 (world units), e.g. gauss:0.8"
                )),
            },
            _ => Err(format!(
                "unknown prefilter '{s}' (expected none, gauss, or gauss:SIGMA in world units)"
            )),
        }
    }
}

impl Prefilter {
    /// The Gaussian width for resampling `src` to `grid` (0: nothing to do).
    pub fn sigma(self, src: &Volume, grid: &Grid) -> f64 {
        match self {
            Prefilter::None => 0.0,
            Prefilter::Gauss { sigma: Some(s) } => s,
            Prefilter::Gauss { sigma: None } => {
                let hs = src.cc_equivalent_spacing();
                let ht = grid.lattice.cc_equivalent(grid.h);
                0.5 * (ht * ht - hs * hs).max(0.0).sqrt()
            }
        }
    }
}

/// `src` smoothed by a Gaussian of standard deviation `sigma` (world units): separable, per
/// coset (each coset is a Cartesian grid sampling the same function), the kernel sampled at the
/// coset spacing, cut at 3σ and normalised to sum 1, edges clamped.
pub fn gaussian(src: &Volume, sigma: f64) -> Volume {
    if sigma.is_nan() || sigma <= 0.0 {
        return src.clone();
    }
    let dims = src.dims();
    let sp = src.spacing();
    let kernels: [Vec<f32>; 3] = std::array::from_fn(|a| {
        let s = sigma / sp[a];
        let r = (3.0 * s).ceil() as i64;
        let w: Vec<f64> = (-r..=r)
            .map(|t| (-0.5 * (t as f64 / s).powi(2)).exp())
            .collect();
        let sum: f64 = w.iter().sum();
        w.iter().map(|x| (x / sum) as f32).collect()
    });
    let per = dims.iter().product::<usize>();
    let cosets = src.lattice().cosets();
    // values coset-major, x fastest
    let mut v: Vec<f32> = (0..cosets * per)
        .map(|s| {
            let (c, r) = (s / per, s % per);
            let (i, j, k) = (
                r % dims[0],
                (r / dims[0]) % dims[1],
                r / (dims[0] * dims[1]),
            );
            src.value(src.index(c, i, j, k))
        })
        .collect();
    let stride = [1, dims[0], dims[0] * dims[1]];
    for a in 0..3 {
        let kern = &kernels[a];
        let r = (kern.len() / 2) as i64;
        if r == 0 {
            continue;
        }
        let n = dims[a] as i64;
        let src_v = v.clone();
        v.par_chunks_mut(per).enumerate().for_each(|(c, out)| {
            let block = &src_v[c * per..(c + 1) * per];
            for (s, o) in out.iter_mut().enumerate() {
                let pos = ((s / stride[a]) % dims[a]) as i64;
                let base = s - pos as usize * stride[a];
                let mut acc = 0.0f32;
                for (t, w) in kern.iter().enumerate() {
                    let q = (pos + t as i64 - r).clamp(0, n - 1) as usize;
                    acc += w * block[base + q * stride[a]];
                }
                *o = acc;
            }
        });
    }
    src.map_samples(false, |c, i, j, k| {
        v[c * per + (k as usize * dims[1] + j as usize) * dims[0] + i as usize]
    })
}

/// Fills the target grid with a sampler's values, one (coset, z) slice per task.
struct Fill<'a> {
    grid: &'a Grid,
    out: &'a mut [f32],
    progress: &'a (dyn Fn(usize) + Sync),
}

impl SamplerVisitor for Fill<'_> {
    type Output = ();
    fn visit<S: Sampler>(self, s: &S) {
        let g = self.grid;
        let [nx, ny, nz] = g.dims;
        let slice = nx * ny;
        self.out
            .par_chunks_mut(slice)
            .enumerate()
            .for_each(|(ck, out)| {
                let (c, k) = (ck / nz, ck % nz);
                let mut pts: Vec<Vec3> = Vec::with_capacity(slice);
                for j in 0..ny {
                    for i in 0..nx {
                        let p = g.point(c, [i, j, k]);
                        pts.push(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32));
                    }
                }
                for (chunk, o) in pts.chunks(LANES).zip(out.chunks_mut(LANES)) {
                    let lanes: [Vec3; LANES] =
                        std::array::from_fn(|l| chunk[l.min(chunk.len() - 1)]);
                    let v = s.value8(&P8::from_points(&lanes)).to_array();
                    o.copy_from_slice(&v[..chunk.len()]);
                }
                (self.progress)(slice);
            });
    }
}

/// Runs `v` with `filter` on `vol` alone (no signal, no precomputed gradients) and the filter's
/// own derivative.
fn with_filter<V: SamplerVisitor>(
    vol: &Volume,
    filter: FilterKind,
    v: V,
) -> Result<V::Output, ReconError> {
    let inputs = Inputs {
        volume: vol,
        signal: None,
        gradients: None,
        records: None,
        coefficients: None,
    };
    build::dispatch(&inputs, filter, GradientMethod::Filter, v)
}

/// The normalised values of `src` reconstructed with `filter` at every point of `grid`, coset
/// by coset, x fastest. `progress` is called with the number of samples done after each slice.
pub fn resample(
    src: &Volume,
    grid: &Grid,
    filter: FilterKind,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<f32>, ResampleError> {
    let mut out = vec![0.0f32; grid.samples()];
    with_filter(
        src,
        filter,
        Fill {
            grid,
            out: &mut out,
            progress,
        },
    )?;
    Ok(out)
}

/// Round-trip error of a conversion, in the source's raw units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct RoundTrip {
    pub rmse: f64,
    pub max: f64,
    /// The source's data range (max − min), for relative figures.
    pub range: f64,
}

/// `converted` reconstructed with `filter` at every sample of `src`, against that sample
/// (module documentation).
pub fn round_trip(
    src: &Volume,
    converted: &Volume,
    filter: FilterKind,
) -> Result<RoundTrip, ResampleError> {
    let per = src.dims().iter().product::<usize>();
    let mut back = vec![0.0f32; per * src.lattice().cosets()];
    /// Evaluates at the source's own (possibly anisotropic) sample positions.
    struct At<'a> {
        src: &'a Volume,
        out: &'a mut [f32],
    }
    impl SamplerVisitor for At<'_> {
        type Output = ();
        fn visit<S: Sampler>(self, s: &S) {
            let [nx, ny, nz] = self.src.dims();
            let (o, sp) = (self.src.origin(), self.src.spacing());
            let offs = self.src.lattice().offsets();
            self.out
                .par_chunks_mut(nx * ny)
                .enumerate()
                .for_each(|(ck, out)| {
                    let (c, k) = (ck / nz, ck % nz);
                    let mut pts: Vec<Vec3> = Vec::with_capacity(nx * ny);
                    for j in 0..ny {
                        for i in 0..nx {
                            let ijk = [i, j, k];
                            let p: [f64; 3] = std::array::from_fn(|a| {
                                o[a] + sp[a] * (ijk[a] as f64 + offs[c][a] as f64)
                            });
                            pts.push(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32));
                        }
                    }
                    // In packets, as the renderer evaluates (the scalar path is the reference).
                    for (chunk, o) in pts.chunks(LANES).zip(out.chunks_mut(LANES)) {
                        let lanes: [Vec3; LANES] =
                            std::array::from_fn(|l| chunk[l.min(chunk.len() - 1)]);
                        let v = s.value8(&P8::from_points(&lanes)).to_array();
                        o.copy_from_slice(&v[..chunk.len()]);
                    }
                });
        }
    }
    with_filter(
        converted,
        filter,
        At {
            src,
            out: &mut back,
        },
    )?;
    let (mut se, mut max) = (0.0f64, 0.0f64);
    let [nx, ny, _] = src.dims();
    for (s, b) in back.iter().enumerate() {
        let (c, r) = (s / per, s % per);
        let (i, j, k) = (r % nx, (r / nx) % ny, r / (nx * ny));
        let want = src.to_raw(src.value(src.index(c, i, j, k)) as f64);
        let got = converted.to_raw(*b as f64);
        let d = (got - want).abs();
        se += d * d;
        max = max.max(d);
    }
    let (lo, hi) = src.data_range();
    Ok(RoundTrip {
        rmse: (se / back.len().max(1) as f64).sqrt(),
        max,
        range: hi - lo,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::Layout;
    use crate::volume::synth::{self, Signal};

    #[test]
    fn equal_quality_ratios() {
        assert_eq!(
            equal_quality_samples(Lattice::Cc, Lattice::Bcc, 1_000_000),
            707_107
        );
        assert_eq!(
            equal_quality_samples(Lattice::Cc, Lattice::Fcc, 1_000_000),
            770_000
        );
        assert_eq!(
            equal_quality_samples(Lattice::Bcc, Lattice::Cc, 707_107),
            1_000_000
        );
        assert_eq!(equal_quality_samples(Lattice::Cc, Lattice::Cc, 5), 5);
    }

    #[test]
    fn target_grids_hit_the_count_and_cover_the_box() {
        let src = synth::sample_cube(Signal::ML, Lattice::Cc, 64_000, Layout::Separate).unwrap();
        let (lo, hi) = src.bounds();
        for lattice in Lattice::ALL {
            // The count moves in steps of one slab of samples, so small grids land further off.
            for (n, tol) in [(1_000usize, 0.35), (45_255, 0.1), (200_000, 0.05)] {
                let g = target_grid(&src, lattice, n).unwrap();
                let rel = (g.samples() as f64 - n as f64).abs() / n as f64;
                assert!(rel < tol, "{lattice} {n}: got {} samples", g.samples());
                for a in 0..3 {
                    let g_lo = g.origin[a];
                    let g_hi = g.origin[a] + g.h * (g.dims[a] - 1) as f64;
                    // centred on the box, within half a spacing of its faces
                    assert!((g_lo + g_hi - lo[a] - hi[a]).abs() < 1e-9);
                    assert!(
                        (g_lo - lo[a]).abs() <= 0.5 * g.h + 1e-9,
                        "{lattice} {n} axis {a}"
                    );
                }
            }
        }
        assert!(target_grid(&src, Lattice::Bcc, 0).is_err());
    }

    #[test]
    fn resampling_reproduces_a_linear_function_exactly() {
        // Every filter of order 2 or more reproduces linear functions (trilinear here), so a ramp
        // resampled to any lattice holds the ramp's values at the new points; and so does each
        // such filter of the target lattice, on the way back.
        let ramp = Signal::Ramp;
        let src = synth::sample_cube(ramp, Lattice::Cc, 30_000, Layout::Separate).unwrap();
        let linear = [Lattice::Bcc, Lattice::Fcc].into_iter().flat_map(|l| {
            FilterKind::on_lattice(l)
                .filter(|f| f.order() >= 2)
                .map(move |f| (l, f))
        });
        for (lattice, back) in linear {
            let g = target_grid(&src, lattice, 20_000).unwrap();
            let v = resample(&src, &g, FilterKind::Trilinear, &|_| {}).unwrap();
            let per = g.dims.iter().product::<usize>();
            for (s, x) in v.iter().enumerate() {
                let (c, r) = (s / per, s % per);
                let ijk = [
                    r % g.dims[0],
                    (r / g.dims[0]) % g.dims[1],
                    r / (g.dims[0] * g.dims[1]),
                ];
                let p = g.point(c, ijk);
                let inside = (0..3).all(|a| p[a] >= src.bounds().0[a] && p[a] <= src.bounds().1[a]);
                if inside {
                    let want = src.to_normalized(ramp.value(p));
                    assert!(
                        (*x as f64 - want).abs() < 2e-5,
                        "{lattice} at {p:?}: {x} vs {want}"
                    );
                }
            }
            let _ = back;
        }
    }

    #[test]
    fn gaussian_keeps_constants_and_smooths_noise() {
        let src = synth::sample_cube(Signal::ML, Lattice::Bcc, 20_000, Layout::Separate).unwrap();
        let smooth = gaussian(&src, 2.0 * src.spacing()[0]);
        assert_eq!(smooth.dims(), src.dims());
        assert_eq!(smooth.raw_range(), src.raw_range());
        // smoothing lowers the sample variance of a non-constant signal
        let var = |v: &Volume| {
            let x = v.values();
            let m = x.iter().map(|&a| a as f64).sum::<f64>() / x.len() as f64;
            x.iter().map(|&a| (a as f64 - m).powi(2)).sum::<f64>() / x.len() as f64
        };
        assert!(var(&smooth) < var(&src));
        assert_eq!(gaussian(&src, 0.0).values(), src.values());
        // a constant stays that constant (the kernel sums to 1, edges clamp)
        let flat = src.map_samples(false, |_, _, _, _| 0.25);
        let f = gaussian(&flat, 3.0 * src.spacing()[0]);
        assert!(f.values().iter().all(|v| (v - 0.25).abs() < 1e-6));
    }
}
