//! Front-to-back compositing of a ray's opaque samples, eight at a time, in registers.
//!
//! Sample `l` with corrected opacity `a_l` and premultiplied colour `a_l·c_l` does, one by one
//! ([`super::integrate::Dvr`], the scalar reference),
//!
//! ```text
//! C ← C + T·a_l·c_l,   T ← T·(1 − a_l)
//! ```
//!
//! and stops after the first sample with `1 − T ≥ termination`. A sample with `a_l = 0` changes
//! neither, so only the opaque samples need compositing: [`Compositor::push`] appends the opaque
//! lanes of each packet to a short queue in registers (one lane permutation per channel packs
//! them in after the queued ones), and every 8 queued samples are composited as one group
//! ([`Compositor::group`]). With `T` the
//! transmittance before the group and the inclusive prefix products
//! `Q_l = Π_{j≤l} (1 − a_j)` (`Q_{−1} = 1`),
//!
//! ```text
//! T_l^after = T·Q_l,   T_l^before = T·Q_{l−1},
//! C ← C + Σ_{l ≤ k} T_l^before · a_l · c_l,   T ← T_k^after
//! ```
//!
//! where `k` is the lowest lane with `1 − T_l^after ≥ termination` (the ray stops there, at the
//! sample the scalar loop stops at) or the last one. `Q` is an 8-lane scan: three steps of
//! `x ← x · (x shifted up by 1, 2, 4 lanes, 1 shifted in)` (Hillis–Steele), its products
//! associated as a tree rather than left to right (a few ulp of `T`). The colour stays in three
//! lane-wise accumulators, summed once per ray.
//!
//! **The groups do not depend on how the samples were visited.** The `g`-th group holds the
//! opaque samples `8g … 8g + 7` of the ray in ray order, whatever packets they came in: packets
//! of 8 consecutive samples, or packets of the samples empty-space skipping kept, packed
//! (`super::packet`). Skipping only leaves out samples with `a = 0`, so a frame with skipping
//! composites the same groups with the same arithmetic as one without, and the two images are
//! bit-identical. The price is that a ray's termination is seen only when its group is full:
//! up to 7 opaque samples (and the transparent ones between them) are reconstructed past it
//! and then dropped.

use glam::Vec3;

use super::integrate::Radiance;
use crate::recon::simd::{F8, LANES};

/// `0, 1, …, 7`.
pub const LANE_INDEX: [f32; LANES] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];

/// For each 8-bit lane mask, the lane permutation that packs the set lanes to the front, in
/// order (the rest take lane 0).
static PACK: [[i32; LANES]; 256] = {
    let mut t = [[0i32; LANES]; 256];
    let mut m = 0;
    while m < 256 {
        let mut k = 0;
        let mut l = 0;
        while l < LANES {
            if m >> l & 1 == 1 {
                t[m][k] = l as i32;
                k += 1;
            }
            l += 1;
        }
        m += 1;
    }
    t
};

/// The lanes of `x` set in `mask`, packed to the front in lane order (the rest unspecified).
#[inline(always)]
pub fn pack(x: F8, mask: u32) -> F8 {
    let idx = &PACK[(mask & 0xff) as usize];
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::{__m256i, _mm256_loadu_si256, _mm256_permutevar8x32_ps};
        // SAFETY: register intrinsics and an unaligned load of 8 `i32`s from a static table;
        // AVX2 is enabled at compile time (the `cfg` above).
        unsafe {
            let i = _mm256_loadu_si256(idx.as_ptr() as *const __m256i);
            wide::bytemuck::cast(_mm256_permutevar8x32_ps(wide::bytemuck::cast(x), i))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        let x = x.to_array();
        F8::new(std::array::from_fn(|l| x[idx[l] as usize]))
    }
}

/// `x` moved up by `K` lanes with ones shifted in: lane `l` holds `x_{l−K}`, or 1 for `l < K`.
#[inline(always)]
pub fn shift_in_ones<const K: usize>(x: F8) -> F8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::{__m256, _mm256_permutevar8x32_ps, _mm256_setr_epi32};
        let i = |l: i32| (l - K as i32).max(0);
        // SAFETY: register-only intrinsics; AVX2 is enabled at compile time (the `cfg` above).
        let moved: __m256 = unsafe {
            let idx = _mm256_setr_epi32(i(0), i(1), i(2), i(3), i(4), i(5), i(6), i(7));
            _mm256_permutevar8x32_ps(wide::bytemuck::cast(x), idx)
        };
        let low = F8::new(LANE_INDEX).simd_lt(F8::splat(K as f32));
        low.select(F8::ONE, wide::bytemuck::cast(moved))
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        let x = x.to_array();
        F8::new(std::array::from_fn(|l| if l < K { 1.0 } else { x[l - K] }))
    }
}

/// Inclusive prefix products `Q_l = Π_{j≤l} x_j` of the 8 lanes, by the Hillis–Steele scan:
/// after the steps `x ← x · shift(x, d)` for `d = 1, 2, 4`, lane `l` holds the product of lanes
/// `max(0, l − 2d + 1) … l`, so after `d = 4` all of `0 … l`.
#[inline(always)]
pub fn inclusive_product(x: F8) -> F8 {
    let x = x * shift_in_ones::<1>(x);
    let x = x * shift_in_ones::<2>(x);
    x * shift_in_ones::<4>(x)
}

/// The lanes of `x` set in `mask`, packed in lane order and then moved up by `at` lanes with
/// wrap-around: lane `l` holds packed lane `(l − at) mod 8`. Placed after `at` queued lanes,
/// the first `8 − at` packed lanes fill the queue's lanes `at … 7`, and the rest land, still in
/// order, in lanes `0 …`: the start of the next queue ([`Compositor::push`]). One permutation
/// per channel (the pack table's entry itself permuted by the rotation, once per packet).
#[inline(always)]
fn pack_after(x: [F8; 4], mask: u32, at: usize) -> [F8; 4] {
    let idx = &PACK[(mask & 0xff) as usize];
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::*;
        // SAFETY: register intrinsics and an unaligned load of 8 `i32`s from a static table;
        // AVX2 is enabled at compile time (the `cfg` above).
        unsafe {
            let packed = _mm256_loadu_si256(idx.as_ptr() as *const __m256i);
            let rot = _mm256_and_si256(
                _mm256_sub_epi32(
                    _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
                    _mm256_set1_epi32(at as i32),
                ),
                _mm256_set1_epi32(7),
            );
            let i = _mm256_permutevar8x32_epi32(packed, rot);
            x.map(|v| wide::bytemuck::cast(_mm256_permutevar8x32_ps(wide::bytemuck::cast(v), i)))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        x.map(|v| {
            let v = v.to_array();
            F8::new(std::array::from_fn(|l| {
                v[idx[(l + LANES - at) % LANES] as usize]
            }))
        })
    }
}

/// One ray's compositing state (module documentation).
pub struct Compositor {
    /// Queued opaque samples in lanes `0 … queued − 1`, in ray order: opacity and premultiplied
    /// colour (the other lanes are unspecified). Registers, not memory: queueing through a
    /// buffer stored 8 lanes at `queued` and reloaded them at 0, a load that no single store
    /// can forward (BENCHMARKS.md §14).
    queue: [F8; 4],
    queued: usize,
    /// Lane-wise colour sums.
    color: [F8; 3],
    transmittance: f32,
    termination: f32,
    terminated: bool,
}

impl Compositor {
    /// A ray with nothing gathered that stops at opacity `termination`.
    #[inline(always)]
    pub fn new(termination: f32) -> Compositor {
        Compositor {
            queue: [F8::ZERO; 4],
            queued: 0,
            color: [F8::ZERO; 3],
            transmittance: 1.0,
            termination,
            terminated: false,
        }
    }

    /// Queues the lanes of `opaque` (a bit mask, lane order) of a packet's opacity and
    /// premultiplied colour, and composites a group when 8 are queued; `true` when the ray
    /// terminated (then nothing more may be pushed).
    ///
    /// With `q` samples queued and `k` new ones, the new lanes are packed and moved up by `q`
    /// ([`pack_after`]); lanes below `q` keep the queue. When `q + k ≥ 8` those 8 lanes are a
    /// full group, and the moved lanes below `q + k − 8` are the samples left over, already at
    /// the bottom: they are the new queue.
    #[inline(always)]
    pub fn push(&mut self, alpha: F8, premult: [F8; 3], opaque: u32) -> bool {
        if opaque == 0 {
            return false;
        }
        if opaque == 0xff && self.queued == 0 {
            // a whole group in registers, in order: no queueing (the common case inside
            // opaque matter)
            return self.group(alpha, premult, LANES);
        }
        let q = self.queued;
        let moved = pack_after([alpha, premult[0], premult[1], premult[2]], opaque, q);
        let old = F8::new(LANE_INDEX).simd_lt(F8::splat(q as f32));
        let joined: [F8; 4] = std::array::from_fn(|c| old.select(self.queue[c], moved[c]));
        let total = q + opaque.count_ones() as usize;
        if total < LANES {
            self.queue = joined;
            self.queued = total;
            return false;
        }
        let [a, r, g, b] = joined;
        self.queue = moved;
        self.queued = total - LANES;
        self.group(a, [r, g, b], LANES)
    }

    /// Composites the first `lanes` lanes as one group (module documentation); `true` when the
    /// ray terminated in it.
    #[inline(always)]
    fn group(&mut self, alpha: F8, premult: [F8; 3], lanes: usize) -> bool {
        let q = inclusive_product(F8::ONE - alpha);
        let t = F8::splat(self.transmittance);
        let after = t * q;
        let before = t * shift_in_ones::<1>(q);
        let live = (1u32 << lanes) - 1;
        let stop = (F8::ONE - after)
            .simd_ge(F8::splat(self.termination))
            .to_bitmask()
            & live;
        let last = if stop != 0 {
            stop.trailing_zeros() as usize
        } else {
            lanes - 1
        };
        let kept = F8::new(LANE_INDEX).simd_le(F8::splat(last as f32));
        let w = kept.select(before, F8::ZERO);
        for (c, p) in self.color.iter_mut().zip(premult) {
            *c = w.mul_add(p, *c);
        }
        self.transmittance = after.as_array()[last];
        self.terminated = stop != 0;
        self.terminated
    }

    /// The ray's radiance: the queued samples composited (unless the ray terminated), the
    /// colour sums added up.
    #[inline(always)]
    pub fn finish(mut self) -> (Radiance, bool) {
        if !self.terminated && self.queued > 0 {
            let [a, r, g, b] = self.queue;
            let live = F8::new(LANE_INDEX).simd_lt(F8::splat(self.queued as f32));
            let [a, r, g, b] = [a, r, g, b].map(|x| live.select(x, F8::ZERO));
            self.group(a, [r, g, b], self.queued);
        }
        let [r, g, b] = self.color.map(|c| c.reduce_add());
        (
            Radiance {
                color: Vec3::new(r, g, b),
                transmittance: self.transmittance,
            },
            self.terminated,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sample's opacity and premultiplied colour.
    type Sample = (f32, [f32; 3]);

    /// The scalar loop of the module documentation.
    fn scalar(samples: &[Sample], termination: f32) -> (Vec3, f32, bool) {
        let (mut c, mut t) = (Vec3::ZERO, 1.0f32);
        for &(a, rgb) in samples {
            if a == 0.0 {
                continue;
            }
            c += t * Vec3::from(rgb);
            t *= 1.0 - a;
            if 1.0 - t >= termination {
                return (c, t, true);
            }
        }
        (c, t, false)
    }

    #[test]
    fn packing_keeps_the_set_lanes_in_order() {
        let x = F8::new(LANE_INDEX);
        for m in 0..256u32 {
            let p = pack(x, m).to_array();
            let set: Vec<f32> = (0..8)
                .filter(|l| m >> l & 1 == 1)
                .map(|l| l as f32)
                .collect();
            assert_eq!(&p[..set.len()], &set[..], "mask {m:#010b}");
        }
    }

    #[test]
    fn packing_after_the_queue_rotates_the_packed_lanes() {
        let x = F8::new(LANE_INDEX);
        let y = x + F8::splat(10.0);
        for m in 0..256u32 {
            let packed = pack(x, m).to_array();
            let k = m.count_ones() as usize;
            for at in 0..LANES {
                let [p, q, _, _] = pack_after([x, y, x, x], m, at).map(|v| v.to_array());
                for l in 0..LANES {
                    let j = (l + LANES - at) % LANES;
                    if j < k {
                        assert_eq!(p[l], packed[j], "mask {m:#010b}, at {at}, lane {l}");
                        assert_eq!(q[l], packed[j] + 10.0, "mask {m:#010b}, at {at}");
                    }
                }
            }
        }
    }

    /// Any split of a ray's samples into packets, with any transparent samples left in or out,
    /// composites to the same bits, within a few ulp of the scalar loop, and stops at the same
    /// sample.
    #[test]
    fn groups_do_not_depend_on_the_packets_and_match_the_scalar_loop() {
        let mut r = crate::test_rng::uniform(7);
        for case in 0..300 {
            let n = 1 + (r() * 90.0) as usize;
            let termination = if case % 3 == 0 { 1.0 } else { 0.5 + 0.49 * r() };
            let samples: Vec<Sample> = (0..n)
                .map(|_| {
                    let a = if r() < 0.4 { 0.0 } else { 0.2 * r() };
                    (a, [a * r(), a * r(), a * r()])
                })
                .collect();
            let run = |opaque_only: bool, offset: usize| {
                let kept: Vec<_> = samples
                    .iter()
                    .filter(|s| !opaque_only || s.0 > 0.0)
                    .collect();
                let mut comp = Compositor::new(termination);
                let mut i = 0;
                let mut width = 1 + offset % 8;
                while i < kept.len() {
                    let lanes = width.min(kept.len() - i);
                    let lane = |f: &dyn Fn(&Sample) -> f32| {
                        F8::new(std::array::from_fn(|l| {
                            if l < lanes { f(kept[i + l]) } else { 0.0 }
                        }))
                    };
                    let a = lane(&|s| s.0);
                    let rgb = [lane(&|s| s.1[0]), lane(&|s| s.1[1]), lane(&|s| s.1[2])];
                    let opaque = a.simd_gt(F8::ZERO).to_bitmask() & ((1 << lanes) - 1);
                    i += lanes;
                    width = 8;
                    if comp.push(a, rgb, opaque) {
                        break;
                    }
                }
                comp.finish()
            };
            let (a, ta) = run(false, 7);
            let (b, tb) = run(true, 3);
            let (c, tc) = run(false, case);
            assert_eq!(
                (a.color.to_array(), a.transmittance, ta),
                (b.color.to_array(), b.transmittance, tb)
            );
            assert_eq!(
                (a.color.to_array(), a.transmittance, ta),
                (c.color.to_array(), c.transmittance, tc)
            );
            let (sc, st, stop) = scalar(&samples, termination);
            assert_eq!(ta, stop, "case {case}");
            assert!(
                (a.transmittance - st).abs() <= 1e-5 && (a.color - sc).abs().max_element() <= 1e-5,
                "case {case}"
            );
        }
    }
}
