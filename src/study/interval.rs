//! Medians of repeated frame times and their distribution-free confidence intervals.
//!
//! A frame time on a shared VM is not one number: phases of the host move it by 1.5x or more
//! within minutes. The study therefore times every frame several times, interleaved with the
//! other methods it is compared with ([`super::timing`]), and reports the median with a
//! confidence interval that assumes nothing about the distribution of the noise.
//!
//! For `n` independent draws from a continuous distribution with median `m`, the number of
//! draws below `m` is Binomial(n, ½). With the sorted draws `x₍₁₎ ≤ … ≤ x₍ₙ₎`, the interval
//! `[x₍ⱼ₎, x₍ₙ₊₁₋ⱼ₎]` misses `m` only when at most `j − 1` draws fall on one side, so it covers
//! `m` with probability `1 − 2·P(B ≤ j − 1)`, `B ~ Binomial(n, ½)` (the sign-test interval of
//! the median; e.g. Hollander, Wolfe and Chicken, *Nonparametric Statistical Methods*, §3.6).
//! [`order_index`] picks the largest `j` whose coverage is at least [`LEVEL`]; below 6 draws no
//! `j` reaches 95 %, and the interval is the range (`j = 1`, coverage `1 − 2⁻⁽ⁿ⁻¹⁾`).

/// The coverage the intervals aim for.
pub const LEVEL: f64 = 0.95;

/// `P(B ≤ k)` for `B ~ Binomial(n, ½)`.
fn binomial_half_cdf(n: usize, k: usize) -> f64 {
    // C(n, i) / 2ⁿ summed in f64: exact enough for the n ≤ 64 the study uses.
    let mut c = 1.0f64; // C(n, 0)
    let mut sum = 0.0;
    for i in 0..=k.min(n) {
        if i > 0 {
            c = c * (n + 1 - i) as f64 / i as f64;
        }
        sum += c;
    }
    sum / 2f64.powi(n as i32)
}

/// The 1-based order index `j` of the interval `[x₍ⱼ₎, x₍ₙ₊₁₋ⱼ₎]` for `n ≥ 1` draws: the largest
/// `j ≥ 1` with coverage `1 − 2·P(B ≤ j − 1) ≥ LEVEL`, or 1 (the range) when none reaches it.
pub fn order_index(n: usize) -> usize {
    let mut j = 1;
    while j < n.div_ceil(2) && 1.0 - 2.0 * binomial_half_cdf(n, j) >= LEVEL {
        j += 1;
    }
    j
}

/// The coverage of the interval of [`order_index`] for `n` draws.
pub fn coverage(n: usize) -> f64 {
    1.0 - 2.0 * binomial_half_cdf(n, order_index(n) - 1)
}

/// A median and its interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Median {
    pub median: f64,
    pub lo: f64,
    pub hi: f64,
    /// How many draws.
    pub n: usize,
}

impl Median {
    /// The median of `values` (the mean of the middle two for an even count) and its interval;
    /// `None` for no values.
    pub fn of(values: &[f64]) -> Option<Median> {
        if values.is_empty() {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        let j = order_index(n);
        Some(Median {
            median,
            lo: v[j - 1],
            hi: v[n - j],
            n,
        })
    }

    /// Half the interval's width as a fraction of the median.
    pub fn relative_half_width(&self) -> f64 {
        0.5 * (self.hi - self.lo) / self.median
    }

    /// Every value multiplied by `k > 0`.
    pub fn scaled(self, k: f64) -> Median {
        Median {
            median: self.median * k,
            lo: self.lo * k,
            hi: self.hi * k,
            n: self.n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binomial_cdf_is_the_exact_sum() {
        // n = 5: 1, 5, 10, 10, 5, 1 over 32.
        assert_eq!(binomial_half_cdf(5, 0), 1.0 / 32.0);
        assert_eq!(binomial_half_cdf(5, 1), 6.0 / 32.0);
        assert_eq!(binomial_half_cdf(5, 5), 1.0);
        // n = 20, k = 5: 21700 / 2^20 (1 + 20 + 190 + 1140 + 4845 + 15504).
        assert!((binomial_half_cdf(20, 5) - 21700.0 / 1048576.0).abs() < 1e-15);
    }

    #[test]
    fn order_indices_are_the_sign_test_intervals() {
        // Below 6 draws the range is the best interval (n = 5: 1 − 2/32 = 93.75 %).
        for n in 1..=5 {
            assert_eq!(order_index(n), 1, "n = {n}");
        }
        // n = 6: 1 − 2/64 = 96.9 % for j = 1; j = 2 gives 1 − 14/64 = 78 %.
        assert_eq!(order_index(6), 1);
        // n = 9: j = 2 covers 1 − 2·10/512 = 96.1 %, j = 3 only 82 %.
        assert_eq!(order_index(9), 2);
        // n = 20: j = 6 covers 1 − 2·21700/2^20 = 95.9 %, j = 7 only 88.5 %.
        assert_eq!(order_index(20), 6);
        assert!((coverage(9) - (1.0 - 20.0 / 512.0)).abs() < 1e-12);
        for n in 6..=64 {
            assert!(coverage(n) >= LEVEL, "n = {n}");
        }
    }

    #[test]
    fn medians_and_intervals_of_known_draws() {
        let m = Median::of(&[5.0, 1.0, 4.0, 2.0, 3.0]).unwrap();
        assert_eq!((m.median, m.lo, m.hi, m.n), (3.0, 1.0, 5.0, 5));
        let m = Median::of(&[4.0, 1.0, 3.0, 2.0]).unwrap();
        assert_eq!((m.median, m.lo, m.hi), (2.5, 1.0, 4.0));
        let nine: Vec<f64> = (1..=9).map(f64::from).collect();
        let m = Median::of(&nine).unwrap();
        assert_eq!((m.median, m.lo, m.hi), (5.0, 2.0, 8.0));
        assert!((m.relative_half_width() - 0.6).abs() < 1e-12);
        assert_eq!(Median::of(&[]), None);
    }
}
