//! 8-lane packets for the SIMD samplers.
//!
//! A packet is 8 world points (in the renderer: 8 consecutive samples along one ray) evaluated
//! together with [`wide::f32x8`], which compiles to one AVX2 register with the crate's
//! `x86-64-v3` baseline (`.cargo/config.toml`). Zen 4 gathers are microcoded and slow
//! (ANCHORS.md §5), so lattice reads are assembled from scalar loads ([`gather`]).
//!
//! Every packet method has a lane-by-lane default built on the scalar reference, so a sampler
//! without a SIMD kernel is still correct; SIMD kernels are tested equal to it.

use glam::Vec3;
pub use wide::{f32x8 as F8, i32x8 as I8};

/// Lanes per packet.
pub const LANES: usize = 8;

/// Eight points (structure of arrays).
#[derive(Clone, Copy, Debug)]
pub struct P8 {
    pub x: F8,
    pub y: F8,
    pub z: F8,
}

impl P8 {
    /// All lanes at `p`.
    #[inline(always)]
    pub fn splat(p: Vec3) -> P8 {
        P8 {
            x: F8::splat(p.x),
            y: F8::splat(p.y),
            z: F8::splat(p.z),
        }
    }

    /// The points `p[0..8]`.
    #[inline(always)]
    pub fn from_points(p: &[Vec3; LANES]) -> P8 {
        P8 {
            x: F8::new(p.map(|v| v.x)),
            y: F8::new(p.map(|v| v.y)),
            z: F8::new(p.map(|v| v.z)),
        }
    }

    /// `origin + dir · t` for the 8 ray parameters `t`.
    #[inline(always)]
    pub fn along(origin: Vec3, dir: Vec3, t: F8) -> P8 {
        P8 {
            x: F8::splat(origin.x) + F8::splat(dir.x) * t,
            y: F8::splat(origin.y) + F8::splat(dir.y) * t,
            z: F8::splat(origin.z) + F8::splat(dir.z) * t,
        }
    }

    /// Lane `i` as a point.
    #[inline(always)]
    pub fn lane(&self, i: usize) -> Vec3 {
        Vec3::new(
            self.x.as_array()[i],
            self.y.as_array()[i],
            self.z.as_array()[i],
        )
    }

    /// The 8 points.
    #[inline(always)]
    pub fn points(&self) -> [Vec3; LANES] {
        std::array::from_fn(|i| self.lane(i))
    }
}

/// `data[idx[i]]` for each lane, from scalar loads.
///
/// # Safety
/// Every lane of `idx` must be a valid index of `data` (the filters clamp indices first).
#[inline(always)]
pub unsafe fn gather(data: &[f32], idx: I8) -> F8 {
    let i = idx.to_array();
    debug_assert!(i.iter().all(|&k| (k as usize) < data.len()));
    // SAFETY: the caller guarantees every index is in bounds.
    unsafe {
        F8::new([
            *data.get_unchecked(i[0] as usize),
            *data.get_unchecked(i[1] as usize),
            *data.get_unchecked(i[2] as usize),
            *data.get_unchecked(i[3] as usize),
            *data.get_unchecked(i[4] as usize),
            *data.get_unchecked(i[5] as usize),
            *data.get_unchecked(i[6] as usize),
            *data.get_unchecked(i[7] as usize),
        ])
    }
}

/// A scalar function applied lane by lane (the default packet path).
#[inline(always)]
pub fn lanewise(p: &P8, f: impl Fn(Vec3) -> f32) -> F8 {
    F8::new(std::array::from_fn(|i| f(p.lane(i))))
}

/// A scalar vector function applied lane by lane.
#[inline(always)]
pub fn lanewise3(p: &P8, f: impl Fn(Vec3) -> Vec3) -> P8 {
    P8::from_points(&p.points().map(f))
}

/// Round half away from zero, lane by lane: exactly [`f32::round`] (the scalar references' rule,
/// via glam), not the ties-to-even of the hardware rounding mode.
///
/// `trunc(x + copysign(½⁻, x))` with `½⁻ = 0.49999997`, the largest `f32` below ½: for
/// `|x| < 2²²` the sum is exact or rounds up across an integer only when `x` itself is at least
/// `n + ½`; from `2²²` on the spacing is ≥ ½ and the sum rounds to `x + ½` or `x`, which truncate
/// correctly. Four instructions, against eight for `wide`'s general `round`.
#[inline(always)]
pub fn round(x: F8) -> F8 {
    let half = F8::splat(0.5f32.next_down()) | (x & F8::splat(-0.0));
    (x + half).trunc()
}

/// `[f(a₀), f(a₁), f(a₂)]`, written out: `<[T; 3]>::map` goes through a closure per element
/// that the compiler does not always inline in the packet kernels (BENCHMARKS.md §17).
#[inline(always)]
pub fn map3<T, U>([a, b, c]: [T; 3], f: impl Fn(T) -> U) -> [U; 3] {
    [f(a), f(b), f(c)]
}

/// `[f(a₀), …, f(a₃)]`, written out (see [`map3`]).
#[inline(always)]
pub fn map4<T, U>([a, b, c, d]: [T; 4], f: impl Fn(T) -> U) -> [U; 4] {
    [f(a), f(b), f(c), f(d)]
}

/// An `I8` lane mask (all ones / all zeros) as an `F8` mask, for `F8::blend`.
#[inline(always)]
pub fn mask_f(m: I8) -> F8 {
    wide::bytemuck::cast(m)
}

/// An `F8` lane mask as an `I8` mask.
#[inline(always)]
pub fn mask_i(m: F8) -> I8 {
    wide::bytemuck::cast(m)
}

/// `(data[idx[i]], data[idx[i] + 1])` for each lane: the two x-neighbours of a CC row, read with
/// one unaligned 64-bit load per lane and split into two vectors (ANCHORS.md §5: about twice as
/// fast as eight 32-bit loads per lane).
///
/// # Safety
/// Every lane of `idx` must satisfy `idx + 1 < data.len()`.
#[inline(always)]
pub unsafe fn gather_pairs(data: &[f32], idx: I8) -> (F8, F8) {
    // SAFETY: the caller's guarantee, with offset 0.
    unsafe { gather_pairs_at(data, &idx.to_array(), 0) }
}

/// [`gather_pairs`] at `idx[i] + off` for each lane, with the indices already in memory: rows
/// at constant offsets from one index vector are read with one extraction of the indices (the
/// offset folds into each load's address).
///
/// # Safety
/// Every lane must satisfy `idx + off + 1 < data.len()`.
#[inline(always)]
pub unsafe fn gather_pairs_at(data: &[f32], i: &[i32; LANES], off: usize) -> (F8, F8) {
    debug_assert!(i.iter().all(|&k| (k as usize) + off + 1 < data.len()));
    let p = data.as_ptr();
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::*;
        // SAFETY: the caller guarantees both elements of every pair are in bounds (each load
        // reads the 8 bytes of one pair, unaligned); the rest only touches registers, and AVX2
        // is enabled at compile time (the `cfg` above).
        let (lo, hi) = unsafe {
            let at = |k: usize| p.add(i[k] as usize + off) as *const f64;
            // pairs k and l in one 128-bit half: a 64-bit load and a load into the high half
            // (`vmovq` + `vmovhpd`: two instructions where building from integers took three)
            let two = |k: usize, l: usize| _mm_loadh_pd(_mm_load_sd(at(k)), at(l));
            // a = [p0 p1 | p4 p5], b = [p2 p3 | p6 p7] (64-bit pairs), so the in-lane shuffle
            // below yields the lanes in order 0..8.
            let a = _mm256_castpd_ps(_mm256_set_m128d(two(4, 5), two(0, 1)));
            let b = _mm256_castpd_ps(_mm256_set_m128d(two(6, 7), two(2, 3)));
            (
                _mm256_shuffle_ps::<0b10_00_10_00>(a, b),
                _mm256_shuffle_ps::<0b11_01_11_01>(a, b),
            )
        };
        (wide::bytemuck::cast(lo), wide::bytemuck::cast(hi))
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        // SAFETY: the caller guarantees both elements of every pair are in bounds; the reads
        // are unaligned-tolerant.
        let ld = |k: usize| unsafe { (p.add(i[k] as usize + off) as *const u64).read_unaligned() };
        let q: [u64; LANES] = std::array::from_fn(ld);
        (
            F8::new(q.map(|v| f32::from_bits(v as u32))),
            F8::new(q.map(|v| f32::from_bits((v >> 32) as u32))),
        )
    }
}

/// `data[idx[i] + j]` for `j = 0..4` and each lane: four consecutive samples of a CC row, read
/// with one unaligned 128-bit load per lane and transposed into four vectors.
///
/// # Safety
/// Every lane of `idx` must satisfy `idx + 3 < data.len()`.
#[inline(always)]
pub unsafe fn gather_quads(data: &[f32], idx: I8) -> [F8; 4] {
    let i = idx.to_array();
    debug_assert!(i.iter().all(|&k| (k as usize) + 3 < data.len()));
    let p = data.as_ptr();
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::*;
        // SAFETY: the caller guarantees all four elements of every lane are in bounds; the other
        // intrinsics only touch registers, and AVX2 is enabled at compile time (the `cfg` above).
        unsafe { transpose_quads(std::array::from_fn(|k| _mm_loadu_ps(p.add(i[k] as usize)))) }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        // SAFETY: as above.
        let q: [[f32; 4]; LANES] = std::array::from_fn(|k| unsafe {
            (p.add(i[k] as usize) as *const [f32; 4]).read_unaligned()
        });
        std::array::from_fn(|j| F8::new(q.map(|v| v[j])))
    }
}

/// Eight rows of four (`rows[k]` = lane `k`'s four samples) as four 8-lane vectors (vector `j`
/// = element `j` of every lane).
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[inline(always)]
fn transpose_quads(rows: [std::arch::x86_64::__m128; LANES]) -> [F8; 4] {
    use std::arch::x86_64::*;
    // SAFETY: register-only intrinsics; AVX2 is enabled at compile time (the `cfg` above).
    unsafe {
        // r_k = lane k | lane k+4, then a 4×4 transpose inside each 128-bit half.
        let r0 = _mm256_set_m128(rows[4], rows[0]);
        let r1 = _mm256_set_m128(rows[5], rows[1]);
        let r2 = _mm256_set_m128(rows[6], rows[2]);
        let r3 = _mm256_set_m128(rows[7], rows[3]);
        let t0 = _mm256_unpacklo_ps(r0, r1); // a0 b0 a1 b1
        let t1 = _mm256_unpackhi_ps(r0, r1); // a2 b2 a3 b3
        let t2 = _mm256_unpacklo_ps(r2, r3); // c0 d0 c1 d1
        let t3 = _mm256_unpackhi_ps(r2, r3); // c2 d2 c3 d3
        [
            _mm256_shuffle_ps::<0b01_00_01_00>(t0, t2),
            _mm256_shuffle_ps::<0b11_10_11_10>(t0, t2),
            _mm256_shuffle_ps::<0b01_00_01_00>(t1, t3),
            _mm256_shuffle_ps::<0b11_10_11_10>(t1, t3),
        ]
        .map(wide::bytemuck::cast)
    }
}

/// Four consecutive `u16` at each of the 8 addresses `at` (lane `k`'s row), transposed into four
/// vectors of `f32` (vector `j` = element `j` of every row), with the transpose done on the
/// 16-bit words: rows `0 1 | 4 5` and `2 3 | 6 7` fill two registers (two 64-bit loads per
/// 128-bit half), two rounds of word unpacks put element `j` of rows `0…3` (`4…7`) next to each
/// other in each half, and an unpack with zero widens each group of four to `i32` in lane
/// order: 4 conversions for 32 samples instead of one per row.
///
/// # Safety
/// Each `at[k]` must point to 8 readable bytes.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[inline(always)]
unsafe fn transpose_quads_u16(at: [*const u8; LANES]) -> [F8; 4] {
    use std::arch::x86_64::*;
    // SAFETY: the caller guarantees 8 readable bytes at each address; the rest only touches
    // registers (AVX2 is enabled at compile time).
    unsafe {
        let two = |a: *const u8, b: *const u8| {
            let lo = _mm_loadl_epi64(a as *const __m128i);
            _mm_castpd_si128(_mm_loadh_pd(_mm_castsi128_pd(lo), b as *const f64))
        };
        // words: x0 = [r0 r1 | r4 r5], x1 = [r2 r3 | r6 r7], 4 words per row
        let x0 = _mm256_set_m128i(two(at[4], at[5]), two(at[0], at[1]));
        let x1 = _mm256_set_m128i(two(at[6], at[7]), two(at[2], at[3]));
        // per half: l = [a0 c0 a1 c1 a2 c2 a3 c3], h = [b0 d0 b1 d1 …] (a b c d = rows 0 1 2 3)
        let l = _mm256_unpacklo_epi16(x0, x1);
        let h = _mm256_unpackhi_epi16(x0, x1);
        // m0 = [a0 b0 c0 d0 a1 b1 c1 d1], m1 = [a2 b2 c2 d2 a3 b3 c3 d3]
        let m0 = _mm256_unpacklo_epi16(l, h);
        let m1 = _mm256_unpackhi_epi16(l, h);
        let z = _mm256_setzero_si256();
        [
            _mm256_unpacklo_epi16(m0, z),
            _mm256_unpackhi_epi16(m0, z),
            _mm256_unpacklo_epi16(m1, z),
            _mm256_unpackhi_epi16(m1, z),
        ]
        .map(|e| _mm256_cvtepi32_ps(e))
        .map(wide::bytemuck::cast)
    }
}

/// Compact sample types read by the kernels and widened to `f32` in registers (ANCHORS.md §5:
/// native `u8`/`u16` reads with in-register conversion beat `f32` copies of the volume, which
/// move 2–4× the bytes). The result is the stored integer as `f32`; the caller applies the
/// volume's [`crate::volume::Decode`].
pub trait Compact: Copy {
    /// Bits per sample (8 or 16).
    const BITS: i32;
    /// The sample as `i32`.
    fn widen(self) -> i32;
    /// `data[i] | data[i + 1] << BITS` (one unaligned load).
    ///
    /// # Safety
    /// `i + 1 < data.len()`.
    unsafe fn pair(data: &[Self], i: usize) -> i32;
    /// `data[i..i + 4]`, packed as in [`Compact::pair`] (one unaligned load).
    ///
    /// # Safety
    /// `i + 3 < data.len()`.
    unsafe fn quad(data: &[Self], i: usize) -> u64;
}

/// [`Compact`] for `$t` (`$bits` bits), whose pairs and quads are read as one little-endian
/// `$pair` and `$quad`.
macro_rules! compact {
    ($t:ty, $bits:expr, $pair:ty, $quad:ty) => {
        impl Compact for $t {
            const BITS: i32 = $bits;
            #[inline(always)]
            fn widen(self) -> i32 {
                self as i32
            }
            #[inline(always)]
            unsafe fn pair(data: &[$t], i: usize) -> i32 {
                // SAFETY: the caller guarantees `i + 1 < len`.
                <$pair>::from_le(unsafe { (data.as_ptr().add(i) as *const $pair).read_unaligned() })
                    as i32
            }
            #[inline(always)]
            unsafe fn quad(data: &[$t], i: usize) -> u64 {
                // SAFETY: the caller guarantees `i + 3 < len`.
                <$quad>::from_le(unsafe { (data.as_ptr().add(i) as *const $quad).read_unaligned() })
                    as u64
            }
        }
    };
}
compact!(u8, 8, u16, u32);
compact!(u16, 16, u32, u64);

/// `data[idx[i]]` for each lane of a compact array, as `f32`.
///
/// # Safety
/// Every lane of `idx` must be a valid index of `data`.
#[inline(always)]
pub unsafe fn gather_compact<T: Compact>(data: &[T], idx: I8) -> F8 {
    let i = idx.to_array();
    debug_assert!(i.iter().all(|&k| (k as usize) < data.len()));
    // SAFETY: the caller guarantees every index is in bounds.
    let v: [i32; LANES] =
        std::array::from_fn(|k| unsafe { data.get_unchecked(i[k] as usize).widen() });
    I8::new(v).round_float()
}

/// [`gather_pairs`] for a compact array: one 16- or 32-bit load per lane, split by a shift and
/// a mask in registers.
///
/// # Safety
/// Every lane of `idx` must satisfy `idx + 1 < data.len()`.
#[inline(always)]
pub unsafe fn gather_pairs_compact<T: Compact>(data: &[T], idx: I8) -> (F8, F8) {
    let i = idx.to_array();
    debug_assert!(i.iter().all(|&k| (k as usize) + 1 < data.len()));
    // SAFETY: the caller guarantees both elements of every pair are in bounds.
    let w = I8::new(std::array::from_fn(|k| unsafe {
        T::pair(data, i[k] as usize)
    }));
    let mask = I8::splat((1 << T::BITS) - 1);
    (
        (w & mask).round_float(),
        ((w >> T::BITS) & mask).round_float(),
    )
}

/// [`gather_quads`] for a compact array: one 32- or 64-bit load per lane, split in registers.
///
/// # Safety
/// Every lane of `idx` must satisfy `idx + 3 < data.len()`.
#[inline(always)]
pub unsafe fn gather_quads_compact<T: Compact>(data: &[T], idx: I8) -> [F8; 4] {
    let i = idx.to_array();
    debug_assert!(i.iter().all(|&k| (k as usize) + 3 < data.len()));
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::*;
        // SAFETY (both branches): the caller guarantees all four elements of every lane are in
        // bounds, and each load reads exactly those 4 or 8 bytes; the other intrinsics only
        // touch registers (SSE4.1 and AVX2 are enabled at compile time).
        if T::BITS == 16 {
            return unsafe {
                transpose_quads_u16(std::array::from_fn(|k| {
                    data.as_ptr().add(i[k] as usize) as *const u8
                }))
            };
        }
        // 8-bit: one 32-bit load per lane straight into a vector register, zero-extended to
        // four i32 (pmovzx); the integer rows are transposed by the f32 quads' shuffles (pure
        // moves of 32-bit lanes), and each of the four results converted once, 8 lanes at a
        // time, instead of converting every row.
        let rows: [__m128; LANES] = std::array::from_fn(|k| unsafe {
            let at = data.as_ptr().add(i[k] as usize) as *const i32;
            _mm_castsi128_ps(_mm_cvtepu8_epi32(_mm_cvtsi32_si128(at.read_unaligned())))
        });
        transpose_quads(rows).map(|bits| {
            let ints: I8 = wide::bytemuck::cast(bits);
            ints.round_float()
        })
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        // SAFETY: the caller guarantees all four elements of every lane are in bounds.
        let q: [u64; LANES] = std::array::from_fn(|k| unsafe { T::quad(data, i[k] as usize) });
        let bits = T::BITS as u32;
        // Elements 0, 1 in the low 2·BITS bits and 2, 3 above them.
        let lo = I8::new(q.map(|v| v as u32 as i32));
        let hi = I8::new(q.map(|v| (v >> (2 * bits)) as u32 as i32));
        let mask = I8::splat((1 << T::BITS) - 1);
        [
            (lo & mask).round_float(),
            ((lo >> T::BITS) & mask).round_float(),
            (hi & mask).round_float(),
            ((hi >> T::BITS) & mask).round_float(),
        ]
    }
}
