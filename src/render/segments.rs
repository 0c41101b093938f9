//! Exact classification of a transfer function of at most 8 control points with its segments in
//! registers: each lane finds its segment once and reads the segment's coefficients by a lane
//! permutation, instead of scanning every control point with a blend per point and channel.
//!
//! For a value `v`, let `m = #{k : x_k ≤ v}` (the control points are sorted, so these are the
//! first `m`). The piecewise-linear function ([`super::transfer`]) is
//!
//! ```text
//! tf(v) = c_0                                         m = 0 (also v NaN)
//! tf(v) = c_{n−1}                                     m = n
//! tf(v) = c_k·(1 − s) + c_{k+1}·s,  k = m − 1,        otherwise,
//!         s = (v − x_k)·(1/(x_{k+1} − x_k))
//! ```
//!
//! which is what [`TransferFunction::eval8`]'s scan leaves in each lane: it overwrites the lane
//! at every point with `x_k ≤ v`, so the last one, `k = m − 1`, wins. Here `m` is counted by
//! `n` comparisons, and `x_k`, the reciprocal width `1/(x_{k+1} − x_k)`, `c_k` and `c_{k+1}` of
//! each channel are one `vpermps` each from a register holding that quantity for all `n ≤ 8`
//! segments. The operations on each lane's operands are the scan's (the same reciprocal, the
//! same products and sum, no fused multiply-add), so the result is bit-identical to
//! [`TransferFunction::eval8`] — tested on every lane of a sweep over each bundled transfer
//! function, at the control points, between them and outside them.
//!
//! On the engine scene (6 points) this replaces about 170 instructions per packet of the scan
//! (two scans: the opacity first, then the colour of packets with an opaque lane) by about 55
//! (BENCHMARKS.md §13).

use crate::recon::simd::{F8, I8};

use super::transfer::TransferFunction;

/// Largest number of control points held in registers (one `f32` lane per segment).
pub const MAX_POINTS: usize = 8;

/// A transfer function of 1 to [`MAX_POINTS`] points, its segments one lane each.
#[derive(Clone, Copy, Debug)]
pub struct Segments8 {
    /// `x_k` (lanes past the last point repeat it).
    x: F8,
    /// `1/(x_{k+1} − x_k)`, 0 for the last point (its lanes are replaced by `c_{n−1}`).
    inv: F8,
    /// `c_k` per channel `[r, g, b, a]`.
    lo: [F8; 4],
    /// `c_{k+1}` per channel (`c_{n−1}` for the last point).
    hi: [F8; 4],
    /// `c_0` and `c_{n−1}` per channel, broadcast.
    first: [F8; 4],
    last: [F8; 4],
    /// `n`.
    n: i32,
}

/// Where each of 8 values lies: its segment `k` (clamped to `0 … n − 1`), its weight `s` and
/// `1 − s`, and the lanes below the first point (`m = 0`) and at or above the last (`m = n`).
#[derive(Clone, Copy, Debug)]
pub struct Located {
    k: I8,
    s: F8,
    one_minus: F8,
    below: F8,
    above: F8,
}

impl Segments8 {
    /// The registers of `tf`, or `None` when it has no points or more than [`MAX_POINTS`].
    pub fn of(tf: &TransferFunction) -> Option<Segments8> {
        let pts = &tf.points;
        let n = pts.len();
        if n == 0 || n > MAX_POINTS {
            return None;
        }
        let lane = |f: &dyn Fn(usize) -> f32| F8::new(std::array::from_fn(|k| f(k.min(n - 1))));
        let channel = |c: usize, next: usize| lane(&|k| pts[(k + next).min(n - 1)].rgba[c]);
        Some(Segments8 {
            x: lane(&|k| pts[k].value),
            // the scan's reciprocal, computed in the same `f32` division
            inv: lane(&|k| match pts.get(k + 1) {
                Some(b) => 1.0 / (b.value - pts[k].value),
                None => 0.0,
            }),
            lo: std::array::from_fn(|c| channel(c, 0)),
            hi: std::array::from_fn(|c| channel(c, 1)),
            first: std::array::from_fn(|c| F8::splat(pts[0].rgba[c])),
            last: std::array::from_fn(|c| F8::splat(pts[n - 1].rgba[c])),
            n: n as i32,
        })
    }

    /// The segments of 8 values (see the module documentation).
    #[inline(always)]
    pub fn locate(&self, v: F8) -> Located {
        // m = Σ_k [x_k ≤ v]: each comparison's all-ones lane is −1 as an integer
        let mut neg_m = I8::ZERO;
        for &x in &self.x.as_array()[..self.n as usize] {
            neg_m += cast_i(v.simd_ge(F8::splat(x)));
        }
        let m = -neg_m;
        let k = (m - I8::ONE).max(I8::ZERO);
        let s = (v - permute(self.x, k)) * permute(self.inv, k);
        Located {
            k,
            s,
            one_minus: F8::ONE - s,
            below: cast_f(m.simd_eq(I8::ZERO)),
            above: cast_f(m.simd_eq(I8::splat(self.n))),
        }
    }

    /// Channel `c` (`0 … 3` = r, g, b, a) at the located values: bit-identical to that channel
    /// of [`TransferFunction::eval8`].
    #[inline(always)]
    pub fn channel(&self, at: &Located, c: usize) -> F8 {
        let inside = permute(self.lo[c], at.k) * at.one_minus + permute(self.hi[c], at.k) * at.s;
        at.below
            .select(self.first[c], at.above.select(self.last[c], inside))
    }
}

#[inline(always)]
fn cast_i(m: F8) -> I8 {
    wide::bytemuck::cast(m)
}

#[inline(always)]
fn cast_f(m: I8) -> F8 {
    wide::bytemuck::cast(m)
}

/// Lane `k_l` of `table` in each lane `l` (`0 ≤ k_l < 8`).
#[inline(always)]
fn permute(table: F8, k: I8) -> F8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::_mm256_permutevar8x32_ps;
        // SAFETY: a register-only intrinsic; AVX2 is enabled at compile time (the `cfg` above).
        unsafe {
            wide::bytemuck::cast(_mm256_permutevar8x32_ps(
                wide::bytemuck::cast(table),
                wide::bytemuck::cast(k),
            ))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        let (t, k) = (table.to_array(), k.to_array());
        F8::new(std::array::from_fn(|l| t[(k[l] & 7) as usize]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::transfer::fixtures::{engine, tf};

    /// Values at, between, just beside and outside every control point, plus NaN and ±∞.
    fn sweep(t: &TransferFunction) -> Vec<f32> {
        let mut v = vec![
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -1.0,
            2.0,
            0.0,
            1.0,
        ];
        for p in &t.points {
            let x = p.value;
            v.extend([x, x.next_up(), x.next_down(), x - 0.01, x + 0.01]);
        }
        let mut r = crate::test_rng::uniform(11);
        v.extend((0..4000).map(|_| r() * 1.4 - 0.2));
        v
    }

    fn assert_equal_to_the_scan(t: &TransferFunction) {
        let seg = Segments8::of(t).expect("at most 8 points");
        for chunk in sweep(t).chunks(8) {
            let mut lanes = [0.5f32; 8];
            lanes[..chunk.len()].copy_from_slice(chunk);
            let v = F8::new(lanes);
            let scan = t.eval8(v);
            let at = seg.locate(v);
            for (c, scan_c) in scan.iter().enumerate() {
                let (a, b) = (seg.channel(&at, c).to_array(), scan_c.to_array());
                for l in 0..8 {
                    assert_eq!(
                        a[l].to_bits(),
                        b[l].to_bits(),
                        "channel {c} at v = {} ({} points): {} against the scan's {}",
                        lanes[l],
                        t.points.len(),
                        a[l],
                        b[l]
                    );
                }
            }
        }
    }

    #[test]
    fn the_registers_equal_the_scan_bit_for_bit() {
        assert_equal_to_the_scan(&engine());
        // one point, two, a step (two points at one value), a ramp not starting at 0, eight
        assert_equal_to_the_scan(&tf(&[[0.3, 0.1, 0.2, 0.3, 0.4]]));
        assert_equal_to_the_scan(&TransferFunction::ramp(0.2, 0.7).unwrap());
        assert_equal_to_the_scan(&tf(&[
            [0.1, 0.0, 0.0, 0.0, 0.0],
            [0.5, 0.2, 0.2, 0.2, 0.1],
            [0.5, 0.9, 0.1, 0.1, 0.9],
            [0.8, 1.0, 1.0, 1.0, 1.0],
        ]));
        let eight: Vec<[f32; 5]> = (0..8)
            .map(|k| {
                let x = k as f32 / 7.0;
                [x, x, 1.0 - x, (x * 3.0).fract(), x * x]
            })
            .collect();
        assert_equal_to_the_scan(&tf(&eight));
    }

    #[test]
    fn the_bundled_presets_equal_the_scan() {
        let mut n = 0;
        for (_, t) in crate::render::presets::builtin() {
            if t.points.len() <= MAX_POINTS {
                assert_equal_to_the_scan(&t);
                n += 1;
            }
        }
        assert!(n > 0, "no preset of at most {MAX_POINTS} points");
    }

    #[test]
    fn more_than_eight_points_or_none_are_not_held() {
        let nine: Vec<[f32; 5]> = (0..9)
            .map(|k| [k as f32 / 8.0, 0.0, 0.0, 0.0, 0.5])
            .collect();
        assert!(Segments8::of(&tf(&nine)).is_none());
        assert!(Segments8::of(&TransferFunction { points: Vec::new() }).is_none());
    }
}
