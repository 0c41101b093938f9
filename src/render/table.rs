//! Classification by table: the transfer function and the frame's opacity correction folded
//! into one premultiplied table, looked up with linear interpolation.
//!
//! Exact DVR classification ([`TransferFunction::eval8`]) scans the control points at every
//! packet (a compare, a select and four blends per point) and then corrects the opacity for the
//! step ([`OpacityCorrection`]). Both depend on the value alone, so once per frame — when the
//! transfer function or the step changes — the plan tabulates, at `N + 1` equally spaced values
//! `v_i = lo + i·(hi − lo)/N` over the control points' span `[lo, hi]`,
//!
//! ```text
//! a'_i = 1 − (1 − a(v_i))^r,   entry_i = (a'_i·r(v_i), a'_i·g(v_i), a'_i·b(v_i), a'_i)
//! ```
//!
//! (premultiplied: interpolating `a'·c` rather than `c` is the interpolation that does not
//! bleed colour out of transparent values). A value `v` is looked up at `x = (v − lo)·N/(hi −
//! lo)` clamped to `[0, N]` (outside the span the transfer function is constant), between
//! entries `i = min(⌊x⌋, N − 1)` and `i + 1` with weight `x − i`.
//!
//! **Error.** Between control points `a'·c` is smooth, and linear interpolation is within
//! `h²/8 · max|f''|` of it; at a control point the slope jumps and the error there is up to
//! `h/4` times the jump of the slope. [`TransferTable::build`] measures the largest difference
//! from the exact evaluation at every control point and every cell midpoint (where those two
//! maxima lie) and keeps the table only when that difference is at most [`TABLE_TOLERANCE`];
//! a transfer function with a step (two points at one value) or one too sharp for `N` cells
//! is evaluated exactly instead, and so is one with fewer than [`TABLE_MIN_POINTS`] points,
//! whose exact scan is no slower than the lookup (BENCHMARKS.md §8; up to 8 points the exact
//! path is cheaper still, its segments held in registers, `super::segments`, §13).

use super::integrate::OpacityCorrection;
use super::transfer::TransferFunction;
use crate::recon::simd::{F8, gather_pairs, gather_quads};

/// Cells of the table (`N`; `N + 1` entries).
pub const TABLE_CELLS: usize = 4096;

/// Fewest control points for which the plan classifies through a table: with fewer, the exact
/// scan of the points is as fast or faster (measured on the engine scene: 6 points 2–10 %
/// slower by table, 21 points 10 % faster; BENCHMARKS.md §8).
pub const TABLE_MIN_POINTS: usize = 12;

/// Largest difference, in any channel (`a'`, `a'·r`, `a'·g`, `a'·b`), between the table and
/// the exact classification that a table may have (measured by [`TransferTable::build`]).
pub const TABLE_TOLERANCE: f32 = 1.0 / 2048.0;

/// A transfer function and opacity correction tabulated for one frame (module documentation).
#[derive(Clone, Debug)]
pub struct TransferTable {
    lo: f32,
    /// `N / (hi − lo)`.
    scale: f32,
    /// `N` as `f32`.
    cells: f32,
    /// `a'_i`, `N + 1` entries.
    alpha: Vec<f32>,
    /// `entry_i` flattened, `4(N + 1)` floats.
    premult: Vec<f32>,
    /// The measured largest difference from the exact classification.
    error: f32,
}

/// The exact premultiplied classification `(a'·r, a'·g, a'·b, a')` of value `v`.
fn exact(tf: &TransferFunction, opacity: &OpacityCorrection, v: f32) -> [f32; 4] {
    let [r, g, b, a] = tf.eval(v);
    let a = opacity.apply(a);
    [a * r, a * g, a * b, a]
}

impl TransferTable {
    /// The table of `tf` under `opacity` with [`TABLE_CELLS`] cells, or `None` when its
    /// measured error exceeds [`TABLE_TOLERANCE`] (or `tf` has no points).
    pub fn build(tf: &TransferFunction, opacity: &OpacityCorrection) -> Option<TransferTable> {
        TransferTable::with_cells(tf, opacity, TABLE_CELLS).filter(|t| t.error <= TABLE_TOLERANCE)
    }

    /// The table with `cells` cells, whatever its error (see [`TransferTable::error`]).
    pub fn with_cells(
        tf: &TransferFunction,
        opacity: &OpacityCorrection,
        cells: usize,
    ) -> Option<TransferTable> {
        let pts = &tf.points;
        let (lo, hi) = (pts.first()?.value, pts.last()?.value);
        let span = if hi > lo { hi - lo } else { 1.0 };
        let at = |i: usize| lo + span * (i as f32 / cells as f32);
        let mut alpha = Vec::with_capacity(cells + 1);
        let mut premult = Vec::with_capacity(4 * (cells + 1));
        for i in 0..=cells {
            let e = exact(tf, opacity, at(i));
            alpha.push(e[3]);
            premult.extend_from_slice(&e);
        }
        let mut table = TransferTable {
            lo,
            scale: cells as f32 / span,
            cells: cells as f32,
            alpha,
            premult,
            error: 0.0,
        };
        let probes = pts
            .iter()
            .map(|p| p.value)
            .chain((0..cells).map(|i| lo + span * ((i as f32 + 0.5) / cells as f32)));
        table.error = probes
            .map(|v| {
                let (t, e) = (table.lookup(v), exact(tf, opacity, v));
                (0..4).map(|c| (t[c] - e[c]).abs()).fold(0.0f32, f32::max)
            })
            .fold(0.0, f32::max);
        Some(table)
    }

    /// The measured largest difference from the exact classification.
    pub fn error(&self) -> f32 {
        self.error
    }

    /// Where `v` falls: entry index `i` (as `f32`) and weight `x − i`.
    #[inline(always)]
    fn locate(&self, v: f32) -> (f32, f32) {
        let x = (v - self.lo) * self.scale;
        // NaN lands on entry 0, like any value below the span.
        let x = if x >= 0.0 { x } else { 0.0 }.min(self.cells);
        let i = x.floor().min(self.cells - 1.0);
        (i, x - i)
    }

    /// `(a'·r, a'·g, a'·b, a')` at `v` (the scalar form of the packet lookups, same operations).
    pub fn lookup(&self, v: f32) -> [f32; 4] {
        let (i, f) = self.locate(v);
        let i = i as usize;
        let e = |k: usize, c: usize| self.premult[4 * k + c];
        std::array::from_fn(|c| {
            let a = if c == 3 { self.alpha[i] } else { e(i, c) };
            let b = if c == 3 {
                self.alpha[i + 1]
            } else {
                e(i + 1, c)
            };
            a + (b - a) * f
        })
    }

    /// Whether every value in `[lo, hi]` looks up `a' = 0` (what empty-space skipping needs of
    /// the classification it stands in for, `render::skip`). [`TransferTable::locate`] is
    /// monotone in `v`, so the values of the interval fall between entries `i(lo)` and
    /// `i(hi) + 1`, and a blend of two zero entries is exactly zero.
    pub fn transparent_on(&self, lo: f32, hi: f32) -> bool {
        if lo.partial_cmp(&hi).is_none_or(|o| o.is_gt()) {
            return false; // empty or NaN range
        }
        let (a, b) = (self.locate(lo).0 as usize, self.locate(hi).0 as usize + 1);
        self.alpha[a..=b].iter().all(|&x| x == 0.0)
    }

    /// The largest corrected opacity the table gives any value of `[lo, hi]`: the largest of
    /// the entries the interval's values blend (as [`TransferTable::transparent_on`]; a blend
    /// of two entries lies between them). 1 for an empty or NaN range.
    pub fn max_alpha_on(&self, lo: f32, hi: f32) -> f32 {
        if lo.partial_cmp(&hi).is_none_or(|o| o.is_gt()) {
            return 1.0;
        }
        let (a, b) = (self.locate(lo).0 as usize, self.locate(hi).0 as usize + 1);
        self.alpha[a..=b].iter().copied().fold(0.0, f32::max)
    }

    /// [`TransferTable::locate`] on 8 lanes.
    #[inline(always)]
    fn locate8(&self, v: F8) -> (wide::i32x8, F8) {
        let x = (v - F8::splat(self.lo)) * F8::splat(self.scale);
        let x = x
            .simd_ge(F8::ZERO)
            .select(x, F8::ZERO)
            .fast_min(F8::splat(self.cells));
        let i = x.floor().fast_min(F8::splat(self.cells - 1.0));
        (i.round_int(), x - i)
    }

    /// The corrected opacity `a'` of 8 values.
    #[inline(always)]
    pub fn alpha8(&self, v: F8) -> F8 {
        let (i, f) = self.locate8(v);
        // SAFETY: `0 ≤ i ≤ N − 1`, so `i + 1` is within the `N + 1` entries.
        let (a, b) = unsafe { gather_pairs(&self.alpha, i) };
        a + (b - a) * f
    }

    /// The premultiplied colour `(a'·r, a'·g, a'·b)` of 8 values.
    #[inline(always)]
    pub fn premultiplied8(&self, v: F8) -> [F8; 3] {
        let (i, f) = self.locate8(v);
        let i4 = i << 2;
        // SAFETY: entries `i` and `i + 1 ≤ N` are within the table: their last float, at
        // `4(i + 1) + 3 ≤ 4N + 3`, is the table's last.
        let (a, b) = unsafe {
            (
                gather_quads(&self.premult, i4),
                gather_quads(&self.premult, i4 + wide::i32x8::splat(4)),
            )
        };
        std::array::from_fn(|c| a[c] + (b[c] - a[c]) * f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::transfer::fixtures::{engine, tf};

    #[test]
    fn the_measured_error_bounds_the_table_everywhere() {
        let mut rng = 0x9e37_79b9_u32;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 17;
            rng ^= rng << 5;
            rng as f32 / u32::MAX as f32
        };
        for r in [1.0, 0.5, 0.25, 0.3] {
            let op = OpacityCorrection::with_exponent(r);
            let t = engine();
            let table = TransferTable::build(&t, &op).expect("the engine table is accurate");
            assert!(table.error() > 0.0 && table.error() <= TABLE_TOLERANCE);
            for _ in 0..20_000 {
                let v = next() * 1.2 - 0.1;
                let (got, want) = (table.lookup(v), exact(&t, &op, v));
                for c in 0..4 {
                    assert!(
                        (got[c] - want[c]).abs() <= table.error() * 1.001 + 1e-7,
                        "r {r} v {v} channel {c}: {} vs {} (bound {})",
                        got[c],
                        want[c],
                        table.error()
                    );
                }
            }
        }
    }

    #[test]
    fn packets_equal_the_scalar_lookup() {
        let op = OpacityCorrection::with_exponent(0.5);
        let table = TransferTable::build(&engine(), &op).unwrap();
        for k in 0..200 {
            let v: [f32; 8] = std::array::from_fn(|l| (k * 8 + l) as f32 / 1500.0 - 0.05);
            let v8 = F8::new(v);
            let (a, c) = (table.alpha8(v8).to_array(), table.premultiplied8(v8));
            for l in 0..8 {
                let s = table.lookup(v[l]);
                assert_eq!(a[l], s[3]);
                for ch in 0..3 {
                    assert_eq!(c[ch].to_array()[l], s[ch]);
                }
            }
        }
        // NaN and values far outside the span read the end entries.
        let nan = table.alpha8(F8::splat(f32::NAN)).to_array()[0];
        assert_eq!(nan, table.lookup(0.0)[3]);
        assert_eq!(table.lookup(1e30), table.lookup(1.0));
    }

    #[test]
    fn a_step_is_evaluated_exactly_instead() {
        let op = OpacityCorrection::with_exponent(1.0);
        let step = tf(&[
            [0.0, 1.0, 1.0, 1.0, 0.0],
            [0.5, 1.0, 1.0, 1.0, 0.0],
            [0.5, 1.0, 1.0, 1.0, 0.9],
            [1.0, 1.0, 1.0, 1.0, 0.9],
        ]);
        assert!(TransferTable::build(&step, &op).is_none());
        let coarse = TransferTable::with_cells(&step, &op, 16).unwrap();
        assert!(coarse.error() > 0.4);
    }
}
