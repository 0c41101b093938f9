//! The value histogram of a volume, and the two statistics a first look is chosen from:
//! Otsu's threshold and percentiles.
//!
//! The histogram counts a volume's *normalised* samples (`[0, 1]`, the values the renderer and a
//! scene's default `values = "normalized"` use) in [`Histogram::BINS`] equal bins; no-data
//! samples (NaN) are left out. Integer data of up to 12 bits that spans its range lands one
//! integer level per bin; wider data is quantised to 1/4096 of its range, finer than any
//! isovalue or window a user tells apart by eye.

use super::Volume;

/// Counts of normalised sample values in [`Histogram::BINS`] equal bins over `[0, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    bins: Vec<u64>,
    total: u64,
}

impl Histogram {
    /// Bins over `[0, 1]`.
    pub const BINS: usize = 4096;

    /// The histogram of every sample of `volume` (all cosets), no data left out.
    pub fn of(volume: &Volume) -> Histogram {
        let mut h = Histogram::empty();
        volume.for_each_index(|c, i, j, k| h.add(volume.value(volume.index(c, i, j, k))));
        h
    }

    /// The histogram of `values` (normalised; NaN left out, the rest clamped to `[0, 1]`).
    pub fn from_values(values: impl IntoIterator<Item = f32>) -> Histogram {
        let mut h = Histogram::empty();
        for v in values {
            h.add(v);
        }
        h
    }

    fn empty() -> Histogram {
        Histogram {
            bins: vec![0; Self::BINS],
            total: 0,
        }
    }

    #[inline]
    fn add(&mut self, v: f32) {
        if v.is_nan() {
            return;
        }
        let b = ((v.clamp(0.0, 1.0) * Self::BINS as f32) as usize).min(Self::BINS - 1);
        self.bins[b] += 1;
        self.total += 1;
    }

    /// Samples counted (no data excluded).
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The lower edge of bin `b` as a value.
    fn edge(b: usize) -> f32 {
        b as f32 / Self::BINS as f32
    }

    /// The value below which the fraction `p` (in `[0, 1]`) of the samples lie, linear within
    /// the bin that holds it; `None` for an empty histogram.
    pub fn percentile(&self, p: f64) -> Option<f32> {
        Self::percentile_in(&self.bins, 0, p)
    }

    /// The same percentile over the samples at or above `from` only.
    pub fn percentile_above(&self, from: f32, p: f64) -> Option<f32> {
        let first = ((from.clamp(0.0, 1.0) * Self::BINS as f32) as usize).min(Self::BINS - 1);
        Self::percentile_in(&self.bins[first..], first, p)
    }

    /// The percentile `p` of the samples counted in `bins`, whose first is bin `first`.
    fn percentile_in(bins: &[u64], first: usize, p: f64) -> Option<f32> {
        let total: u64 = bins.iter().sum();
        if total == 0 {
            return None;
        }
        let want = p.clamp(0.0, 1.0) * total as f64;
        let mut below = 0.0;
        for (b, &n) in bins.iter().enumerate() {
            let n = n as f64;
            if n > 0.0 && below + n >= want {
                let within = ((want - below) / n).clamp(0.0, 1.0) as f32;
                return Some(Self::edge(first + b) + within / Self::BINS as f32);
            }
            below += n;
        }
        Some(1.0)
    }

    /// Otsu's threshold (Otsu 1979, "A threshold selection method from gray-level histograms"):
    /// the split of the bins into a lower class `0..=t` and an upper class `t+1..` that
    /// maximises the between-class variance `σ²_B(t) = ω₀ ω₁ (μ₀ − μ₁)²` (ω the class
    /// weights, μ the class means; the same split minimises the within-class variance). It is
    /// returned as the value between the two classes: the upper edge of bin `t`, so that an
    /// isosurface there separates them. `None` when fewer than two bins are occupied (a
    /// constant volume has no object to separate).
    pub fn otsu(&self) -> Option<f32> {
        let occupied = self.bins.iter().filter(|&&n| n > 0).count();
        if occupied < 2 {
            return None;
        }
        let total = self.total as f64;
        // Bin centres as the class values; sums in f64 (up to 2³¹ samples of up to 4096).
        let centre = |b: usize| (b as f64 + 0.5) / Self::BINS as f64;
        let sum_all: f64 = self
            .bins
            .iter()
            .enumerate()
            .map(|(b, &n)| n as f64 * centre(b))
            .sum();
        let (mut w0, mut sum0) = (0.0f64, 0.0f64);
        let mut best = (f64::NEG_INFINITY, 0usize);
        for (b, &n) in self.bins.iter().enumerate().take(Self::BINS - 1) {
            w0 += n as f64;
            sum0 += n as f64 * centre(b);
            let w1 = total - w0;
            if w0 == 0.0 || w1 == 0.0 {
                continue;
            }
            let (m0, m1) = (sum0 / w0, (sum_all - sum0) / w1);
            let between = w0 * w1 * (m0 - m1) * (m0 - m1);
            // Strictly greater: the first of equal maxima. Over a run of empty bins between the
            // classes σ²_B is flat; the threshold is then moved to the middle of the run below.
            if between > best.0 {
                best = (between, b);
            }
        }
        let t = best.1;
        // The empty bins right above t have the same σ²_B: centre the threshold in that gap.
        let gap = self.bins[t + 1..].iter().take_while(|&&n| n == 0).count();
        Some(Self::edge(t + 1) + 0.5 * gap as f32 / Self::BINS as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic sample of two normal distributions (Box–Muller on a fixed LCG).
    fn two_normals(n0: usize, m0: f32, n1: usize, m1: f32, sd: f32) -> Vec<f32> {
        let mut state = 0x2545F4914F6CDD1Du64;
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let mut normal = || {
            let (u, v) = (uniform(), uniform());
            ((-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()) as f32
        };
        let mut out = Vec::new();
        out.extend((0..n0).map(|_| m0 + sd * normal()));
        out.extend((0..n1).map(|_| m1 + sd * normal()));
        out
    }

    #[test]
    fn otsu_splits_two_equal_normals_at_their_midpoint() {
        // Equal weights and spreads: the optimal split is the midpoint by symmetry.
        let h = Histogram::from_values(two_normals(100_000, 0.3, 100_000, 0.7, 0.05));
        let t = h.otsu().unwrap();
        assert!((t - 0.5).abs() < 0.005, "{t}");
    }

    #[test]
    fn otsu_of_two_levels_lies_between_them_in_the_middle_of_the_gap() {
        // Two exact values: σ²_B is the same for every split between them; the threshold is
        // the middle of the empty run.
        let mut v = vec![0.25f32; 1000];
        v.extend(vec![0.75f32; 10]);
        let t = Histogram::from_values(v).otsu().unwrap();
        assert!((t - 0.5).abs() < 1.0 / 4096.0, "{t}");
    }

    #[test]
    fn otsu_matches_brute_force_on_an_uneven_mixture() {
        let values = two_normals(50_000, 0.1, 5_000, 0.6, 0.08);
        let h = Histogram::from_values(values.iter().copied());
        let t = h.otsu().unwrap();
        // Brute force on the samples themselves (not the bins): between-class variance of
        // the split at each candidate threshold.
        let between = |t: f32| {
            let (lo, hi): (Vec<f32>, Vec<f32>) = values
                .iter()
                .map(|v| v.clamp(0.0, 1.0))
                .partition(|&v| v < t);
            let mean = |x: &[f32]| x.iter().map(|&v| v as f64).sum::<f64>() / x.len() as f64;
            let (w0, w1) = (lo.len() as f64, hi.len() as f64);
            w0 * w1 * (mean(&lo) - mean(&hi)).powi(2)
        };
        let best = (1..200)
            .map(|i| i as f32 / 200.0)
            .max_by(|&a, &b| between(a).total_cmp(&between(b)))
            .unwrap();
        assert!((t - best).abs() <= 0.01, "histogram {t} vs samples {best}");
    }

    #[test]
    fn a_constant_volume_has_no_threshold_and_nan_is_not_counted() {
        let h = Histogram::from_values([0.4f32, 0.4, f32::NAN, 0.4]);
        assert_eq!(h.total(), 3);
        assert_eq!(h.otsu(), None);
        assert_eq!(Histogram::from_values([f32::NAN]).percentile(0.5), None);
    }

    #[test]
    fn percentiles_of_a_uniform_ramp_are_the_fractions() {
        let n = 100_000;
        let h = Histogram::from_values((0..n).map(|i| (i as f32 + 0.5) / n as f32));
        for p in [0.01, 0.25, 0.5, 0.9, 0.995] {
            let v = h.percentile(p).unwrap();
            assert!((v as f64 - p).abs() < 1e-3, "p{p}: {v}");
        }
        // Above 0.5, the median of the upper half is 0.75.
        let v = h.percentile_above(0.5, 0.5).unwrap();
        assert!((v - 0.75).abs() < 1e-3, "{v}");
    }
}
