//! The study's arithmetic: measured approximation orders, Pareto fronts, and the sample count a
//! method needs for an error level.

/// Least-squares slope of `log y` against `log x` (`None` with fewer than two distinct `x` or a
/// non-positive value).
///
/// For RMSE against spacing `h` this is the measured approximation order: a filter of order `k`
/// has `RMSE ≈ C hᵏ`, so `log RMSE = log C + k log h`.
pub fn loglog_slope(xs: &[f64], ys: &[f64]) -> Option<f64> {
    if xs.len() != ys.len() || xs.iter().chain(ys).any(|v| !(*v > 0.0 && v.is_finite())) {
        return None;
    }
    let lx: Vec<f64> = xs.iter().map(|x| x.ln()).collect();
    let ly: Vec<f64> = ys.iter().map(|y| y.ln()).collect();
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    (sxx > 1e-12).then(|| sxy / sxx)
}

/// The densest half of a study's sample counts: the `⌈n/2⌉` largest (at least two when there
/// are two), the range the approximation order is fitted over.
pub fn densest_half(counts: &[usize]) -> Vec<usize> {
    let mut c = counts.to_vec();
    c.sort_unstable();
    c.dedup();
    let k = c.len().div_ceil(2).max(c.len().min(2));
    c.split_off(c.len() - k)
}

/// Indices of the Pareto-optimal points of `(cost, error)`: those no other point beats in both
/// (lower or equal in both and lower in one), sorted by cost.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len()).collect();
    idx.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for i in idx {
        if points[i].1 < best {
            best = points[i].1;
            front.push(i);
        }
    }
    front
}

/// Where a decreasing curve `y(x)`, given at points sorted by `x`, reaches `target`:
/// interpolated linearly in `(log x, log y)` between the two measured points that bracket it.
/// `None` when no measured interval brackets `target` (no extrapolation).
pub fn loglog_reach(xs: &[f64], ys: &[f64], target: f64) -> Option<f64> {
    if let Some(i) = xs.iter().zip(ys).position(|(_, y)| *y == target) {
        return Some(xs[i]);
    }
    for i in 1..xs.len().min(ys.len()) {
        let (y0, y1) = (ys[i - 1], ys[i]);
        if y0 > target && target > y1 && y1 > 0.0 {
            let t = (target.ln() - y0.ln()) / (y1.ln() - y0.ln());
            return Some((xs[i - 1].ln() + t * (xs[i].ln() - xs[i - 1].ln())).exp());
        }
    }
    None
}

/// `y` at `x` on a curve given at points sorted by `x`, interpolated linearly in log-log;
/// `None` outside the measured range.
pub fn loglog_at(xs: &[f64], ys: &[f64], x: f64) -> Option<f64> {
    for i in 1..xs.len().min(ys.len()) {
        let (x0, x1) = (xs[i - 1], xs[i]);
        if x0 <= x && x <= x1 && x0 > 0.0 && ys[i - 1] > 0.0 && ys[i] > 0.0 {
            let t = if x1 > x0 {
                (x.ln() - x0.ln()) / (x1.ln() - x0.ln())
            } else {
                0.0
            };
            return Some((ys[i - 1].ln() + t * (ys[i].ln() - ys[i - 1].ln())).exp());
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_of_a_power_law_is_its_exponent() {
        let xs = [0.1, 0.05, 0.025, 0.0125];
        let ys: Vec<f64> = xs.iter().map(|x: &f64| 3.0 * x.powf(2.5)).collect();
        assert!((loglog_slope(&xs, &ys).unwrap() - 2.5).abs() < 1e-12);
        assert_eq!(loglog_slope(&[1.0, 1.0], &[1.0, 2.0]), None);
        assert_eq!(loglog_slope(&[1.0, 2.0], &[0.0, 2.0]), None);
    }

    #[test]
    fn densest_half_takes_the_largest_counts() {
        assert_eq!(densest_half(&[1, 2, 4, 8]), vec![4, 8]);
        assert_eq!(densest_half(&[8, 1, 2, 4, 16]), vec![4, 8, 16]);
        assert_eq!(densest_half(&[5, 7]), vec![5, 7]);
    }

    #[test]
    fn pareto_front_keeps_the_undominated() {
        let p = [
            (1.0, 5.0),
            (2.0, 3.0),
            (2.5, 4.0),
            (3.0, 1.0),
            (0.5, 9.0),
            (3.0, 2.0),
        ];
        assert_eq!(pareto_front(&p), vec![4, 0, 1, 3]);
    }

    #[test]
    fn reach_and_at_interpolate_in_log_log() {
        let xs = [1.0, 10.0, 100.0];
        let ys = [1.0, 0.1, 0.01];
        assert!((loglog_reach(&xs, &ys, 0.0316227766).unwrap() - 31.6227766).abs() < 1e-6);
        assert_eq!(loglog_reach(&xs, &ys, 0.001), None);
        assert_eq!(loglog_reach(&xs, &ys, 0.1), Some(10.0));
        assert!((loglog_at(&xs, &ys, 31.6227766).unwrap() - 0.0316227766).abs() < 1e-9);
        assert_eq!(loglog_at(&xs, &ys, 1000.0), None);
    }
}
