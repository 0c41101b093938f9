//! The fast integrators: each ray is marched in packets of 8 consecutive samples.
//!
//! A packet's positions are computed exactly as the scalar marcher computes them
//! ([`Segment::packet`]), reconstructed by the sampler's 8-lane kernel (`value8`, and `gradient8`
//! only when the integrator shades), mapped through the transfer function on 8 lanes, and then
//! composited in ray order — DVR in registers by a prefix product of the transmittances
//! ([`DvrPacket`]), the isosurface search lane by lane — so front-to-back compositing, early ray
//! termination and the first isosurface crossing stop at the sample the scalar integrators
//! ([`super::integrate`], [`super::iso`]) stop at. They are the generic reference these kernels
//! are tested against.
//!
//! With a [`SkipGrid`] (the `SKIP` kernel bit of `FX`, [`super::effects`]), a packet whose samples all lie in cells the grid decides is not
//! reconstructed: in DVR those samples have zero opacity (and a packet whose first samples do
//! starts after them); in iso their sign relative to the isovalue is known, so a crossing into
//! or out of such a packet is still bracketed and found by the same bisection. Skipped samples
//! are counted in `Stats::skipped_samples`.

use glam::Vec3;

use super::Stats;
use super::effects::{LIT, SHADE, SKIP};
use super::integrate::{Integrator, OpacityCorrection, Project, Radiance, Reduction};
use super::iso::{Hit, bisect8, shade_hit};
use super::lighting::Lighting;
use super::march::Segment;
use super::shade::Phong;
use super::skip::{ABOVE, BELOW, EMPTY, SkipGrid};
use super::table::TransferTable;
use super::transfer::TransferFunction;
use crate::recon::Sampler;
use crate::recon::simd::{F8, LANES, P8};

/// Lanes of a packet at `i0` that are real samples of a segment with `n` samples (at least 1
/// while `i0 < n`).
#[inline(always)]
fn live(n: u32, i0: u32) -> usize {
    (n - i0).min(LANES as u32) as usize
}

/// How many of the first live lanes of a packet (`lanes`, 1 to 8, of them) have class `class`:
/// `lanes` when all do. The 8 class bytes are compared at once as one little-endian `u64` (lane
/// `l` is byte `l`): the bytes equal to `class` become zero, and the count is the number of
/// trailing zero bytes.
#[inline(always)]
fn leading_in(grid: &SkipGrid, p: &P8, lanes: usize, class: u8) -> usize {
    let other = u64::from_le_bytes(grid.classes(p)) ^ (class as u64 * 0x0101_0101_0101_0101);
    let live = u64::MAX >> (8 * (LANES - lanes));
    ((other & live).trailing_zeros() / 8).min(lanes as u32) as usize
}

/// Whether every live lane of a packet has class `class` (see [`leading_in`]).
#[inline(always)]
fn all_in(grid: &SkipGrid, p: &P8, lanes: usize, class: u8) -> bool {
    leading_in(grid, p, lanes, class) == lanes
}

/// Packet DVR (see [`super::integrate::Dvr`] for the compositing rule).
pub struct DvrPacket<'a, const FX: u32> {
    pub transfer: &'a TransferFunction,
    pub opacity: OpacityCorrection,
    /// Classification by table ([`super::table`]) instead of `transfer` and `opacity`: one
    /// branch per packet on a frame constant.
    pub table: Option<&'a TransferTable>,
    pub termination: f32,
    pub phong: Phong,
    /// Required with the `SKIP` kernel bit.
    pub skip: Option<&'a SkipGrid>,
    /// Required with the `LIT` kernel bit.
    pub lighting: Option<&'a Lighting<'a>>,
}

impl<const FX: u32> DvrPacket<'_, FX> {
    /// Composites the packet at positions `p` (`lanes` of them live); `true` when the ray
    /// terminated.
    ///
    /// Work is done in order of need: the (corrected) opacity first — a packet with no opaque
    /// live lane needs no colour, gradient or compositing — then the colour, the gradient and
    /// shading, and the compositing of all lanes at once ([`DvrPacket::composite`]). Exactly,
    /// the opacity channel of the transfer function is interpolated, then corrected, then the
    /// colour channels are interpolated (the opacity is not interpolated twice); by table, the
    /// corrected opacity and the premultiplied colour are read ([`TransferTable`]). A sampler
    /// whose value and gradient share their loads ([`Sampler::FUSED`], voxel records) is asked
    /// for both at once when the packet shades.
    #[inline(always)]
    fn packet<S: Sampler>(
        &self,
        sampler: &S,
        p: &P8,
        to_eye: Vec3,
        lanes: usize,
        acc: &mut Radiance,
        stats: &mut Stats,
    ) -> bool {
        stats.samples += lanes as u64;
        let fused = S::FUSED && FX & SHADE != 0;
        let (v, g) = if fused {
            let (v, g) = sampler.value_gradient8(p);
            (v, Some(g))
        } else {
            (sampler.value8(p), None)
        };
        // No data (a NaN reconstruction, `Volume::with_no_data`): such a lane is classified at
        // 0 and then given no opacity and no colour, so it composites as a transparent sample.
        // For a volume without no data the mask is all ones and changes no bit.
        let data = v.simd_eq(v);
        let v = data.select(v, F8::ZERO);
        let live = (1u32 << lanes) - 1;
        let opaque = |a: F8| a.simd_gt(F8::ZERO).to_bitmask() & live != 0;
        let (alpha, premult) = if let Some(table) = self.table {
            let alpha = data.select(table.alpha8(v), F8::ZERO);
            if !opaque(alpha) {
                return false;
            }
            (alpha, table.premultiplied8(v))
        } else {
            let a = data.select(self.transfer.alpha8(v), F8::ZERO);
            if !opaque(a) {
                return false;
            }
            let alpha = self.opacity.apply8(a);
            if !opaque(alpha) {
                return false;
            }
            (alpha, self.transfer.rgb8(v).map(|c| alpha * c))
        };
        if FX & LIT != 0 {
            let lit = self.lighting.expect("LIT needs the lighting stages");
            return self.lit_packet(
                sampler,
                lit,
                p,
                (v, g),
                data,
                (alpha, premult),
                to_eye,
                lanes,
                acc,
                stats,
            );
        }
        let premult = premult.map(|c| data.select(c, F8::ZERO));
        let premult = if FX & SHADE != 0 {
            stats.gradient_evals += lanes as u64;
            let g = g.unwrap_or_else(|| sampler.gradient8(p));
            self.phong
                .headlight8_premultiplied(premult, alpha, &g, to_eye)
        } else {
            premult
        };
        self.composite(alpha, premult, lanes, acc, stats)
    }

    /// The rest of [`DvrPacket::packet`] with the lighting stages: the gradient when shading or
    /// the 2D transfer function needs it, gradient-aware classification (the 1D opacity times
    /// the 2D function's, then corrected for the step), lighting with shadows and occlusion,
    /// compositing. `alpha` and `premult` are the 1D classification, corrected (exact: no
    /// table with a 2D function, `render::try_render_with`).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn lit_packet<S: Sampler>(
        &self,
        sampler: &S,
        lit: &Lighting,
        p: &P8,
        (v, g): (F8, Option<P8>),
        data: F8,
        (alpha, premult): (F8, [F8; 3]),
        to_eye: Vec3,
        lanes: usize,
        acc: &mut Radiance,
        stats: &mut Stats,
    ) -> bool {
        let g = if lit.needs_gradient() {
            stats.gradient_evals += lanes as u64;
            g.unwrap_or_else(|| sampler.gradient8(p))
        } else {
            P8::splat(Vec3::ZERO)
        };
        let (alpha, premult) = if lit.tf2d.is_some() {
            let a = data.select(self.transfer.alpha8(v), F8::ZERO);
            let (a, rgb) = lit.classify8(v, &g, a, self.transfer.rgb8(v), lanes, stats);
            let alpha = self.opacity.apply8(a);
            if alpha.simd_gt(F8::ZERO).to_bitmask() & ((1u32 << lanes) - 1) == 0 {
                return false;
            }
            (alpha, rgb.map(|c| alpha * c))
        } else {
            (alpha, premult)
        };
        let premult = premult.map(|c| data.select(c, F8::ZERO));
        let premult = lit.shade8(sampler, premult, alpha, &g, p, to_eye, lanes, stats);
        self.composite(alpha, premult, lanes, acc, stats)
    }

    /// Front-to-back compositing of the first `lanes` lanes of a packet in registers, equal (in
    /// exact arithmetic) to compositing them one by one as [`super::integrate::Dvr`] does.
    /// The colour comes premultiplied, `a_l·c_l`.
    ///
    /// One by one, lane `l` with corrected opacity `a_l` and colour `c_l` does
    /// `C ← C + T·a_l·c_l`, `T ← T·(1 − a_l)`, so with `T` the transmittance before the packet
    /// and the inclusive prefix products `Q_l = Π_{j≤l} (1 − a_j)` (`Q_{−1} = 1`):
    ///
    /// ```text
    /// T_l^after = T·Q_l,   T_l^before = T·Q_{l−1} = T_{l−1}^after,
    /// C ← C + Σ_{l ≤ k} T_l^before · a_l · c_l,   T ← T_k^after
    /// ```
    ///
    /// where `k` is the last lane composited. A lane with `a_l = 0` multiplies by exactly 1 and
    /// adds nothing, as the scalar loop skips it. `Q` is an 8-lane scan: three steps of
    /// `x ← x · (x shifted up by 1, 2, 4 lanes, 1 shifted in)` (Hillis–Steele), and the products
    /// are associated as a tree instead of left to right, which changes `T` by a few ulp.
    ///
    /// Early termination: the scalar loop stops after the first lane with
    /// `1 − T_l^after ≥ termination`; that lane has `a_l > 0` (a lane with `a_l = 0` leaves
    /// `T` as the previous lane left it, and the packet starts below the threshold, since
    /// `termination > 0` and a terminated ray takes no further packet). So `k` is the lowest
    /// live lane of the mask `1 − T·Q_l ≥ termination` if there is one (the ray stops there,
    /// at the same sample as the scalar integrator, and lanes past it are masked out of the
    /// sum), else the last live lane. Dead lanes (past the segment's end) come after every live
    /// one, so they are in no live lane's prefix product and only need masking out of the sum.
    #[inline(always)]
    fn composite(
        &self,
        alpha: F8,
        premult: [F8; 3],
        lanes: usize,
        acc: &mut Radiance,
        stats: &mut Stats,
    ) -> bool {
        let q = inclusive_product(F8::ONE - alpha);
        let t = F8::splat(acc.transmittance);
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
        acc.color += Vec3::new(
            (w * premult[0]).reduce_add(),
            (w * premult[1]).reduce_add(),
            (w * premult[2]).reduce_add(),
        );
        acc.transmittance = after.as_array()[last];
        if stop != 0 {
            stats.early_terminated += 1;
        }
        stop != 0
    }
}

/// `0, 1, …, 7`.
const LANE_INDEX: [f32; LANES] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];

/// `x` moved up by `K` lanes with ones shifted in: lane `l` holds `x_{l−K}`, or 1 for `l < K`.
#[inline(always)]
fn shift_in_ones<const K: usize>(x: F8) -> F8 {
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
fn inclusive_product(x: F8) -> F8 {
    let x = x * shift_in_ones::<1>(x);
    let x = x * shift_in_ones::<2>(x);
    x * shift_in_ones::<4>(x)
}

impl<const FX: u32> Integrator for DvrPacket<'_, FX> {
    /// Every packet in ray order. With skipping, the skip grid's distance field is read at each
    /// packet's first sample ([`SkipGrid::distance_lane0`]), one scalar lookup:
    ///
    /// * distance `d ≥ 2`: the next `⌊(d − 1)·reach⌋` samples ([`SkipGrid::reach`]) all lie in
    ///   empty cells, where `a' = 0` (a sample's value lies in its cell's range, on which the
    ///   opacity is zero), and are skipped in one jump — a whole run of empty cells per lookup;
    /// * `d = 1` (an empty cell next to content): the cells of the packet's 8 positions are
    ///   looked up (`leading_in`); a packet whose live samples are all in empty cells is skipped
    ///   whole, one whose first `k > 0` samples are restarts at sample `i0 + k` (whose cell is
    ///   not empty), so packets begin where the non-empty space begins;
    /// * `d = 0`: the first sample's cell is not empty and the packet is reconstructed.
    ///
    /// Every sample is thus reconstructed or counted skipped exactly once, and every skipped
    /// sample lies in an empty cell, so skipping never changes the image. (Walking cell by cell
    /// to each exit, an earlier scheme, waits about 90 cycles per cell on a chain of dependent
    /// scalar operations; a per-packet lookup of 8 cells, the next, pays that lookup for every
    /// packet of empty space. The distance field jumps runs of cells at one lookup each:
    /// BENCHMARKS.md §8.)
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        let n = seg.count();
        let mut acc = Radiance {
            color: Vec3::ZERO,
            transmittance: 1.0,
        };
        let grid = if FX & SKIP != 0 {
            Some(self.skip.expect("SKIP needs a grid"))
        } else {
            None
        };
        // Samples per cell width along this ray, with a margin for the rounding of positions.
        let reach = grid.map_or(0.0, |g| g.reach(seg.ray.dir, seg.step) * (1.0 - 1e-4));
        let mut i0 = 0;
        while i0 < n {
            let mut lanes = live(n, i0);
            let (_, mut p) = seg.packet(i0);
            if let Some(grid) = grid {
                let d = grid.distance_lane0(&p);
                if d >= 2 {
                    let jump = (((d - 1) as f32 * reach) as u32).clamp(1, n - i0);
                    stats.skipped_samples += jump as u64;
                    i0 += jump;
                    continue;
                }
                if d == 1 {
                    match leading_in(grid, &p, lanes, EMPTY) {
                        k if k == lanes => {
                            stats.skipped_samples += lanes as u64;
                            i0 += LANES as u32;
                            continue;
                        }
                        0 => {}
                        k => {
                            // start the packet at its first sample that matters
                            stats.skipped_samples += k as u64;
                            i0 += k as u32;
                            lanes = live(n, i0);
                            p = seg.packet(i0).1;
                        }
                    }
                }
            }
            i0 += LANES as u32;
            if self.packet(sampler, &p, seg.to_eye(), lanes, &mut acc, stats) {
                break;
            }
        }
        acc
    }
}

/// Packet isosurface search (see [`super::iso`] for the crossing rule and the shading).
pub struct IsoPacket<'a, const FX: u32> {
    pub iso: f32,
    pub color: Vec3,
    pub phong: Phong,
    /// Required with the `SKIP` kernel bit.
    pub skip: Option<&'a SkipGrid>,
    /// Required with the `LIT` kernel bit.
    pub lighting: Option<&'a Lighting<'a>>,
}

impl<const FX: u32> IsoPacket<'_, FX> {
    /// The first crossing along `seg`, as [`super::iso::first_crossing`] finds it.
    #[inline]
    pub fn first_crossing<S: Sampler>(
        &self,
        sampler: &S,
        seg: &Segment,
        stats: &mut Stats,
    ) -> Option<Hit> {
        if let Some(hit) = super::iso::cap(sampler, seg, self.iso, stats) {
            return Some(hit);
        }
        let n = seg.count();
        let mut prev: Option<(f32, bool)> = None;
        let mut i0 = 0;
        while i0 < n {
            let lanes = live(n, i0);
            let (t, p) = seg.packet(i0);
            i0 += LANES as u32;
            let t = t.to_array();
            if FX & SKIP != 0 {
                let grid = self.skip.expect("SKIP needs a grid");
                let known = [BELOW, ABOVE]
                    .into_iter()
                    .find(|&c| all_in(grid, &p, lanes, c));
                if let Some(class) = known {
                    let below = class == BELOW;
                    stats.skipped_samples += lanes as u64;
                    if let Some((t_prev, below_prev)) = prev
                        && below != below_prev
                    {
                        return Some(self.hit(sampler, seg, (t_prev, below_prev), t[0], stats));
                    }
                    prev = Some((t[lanes - 1], below));
                    continue;
                }
            }
            stats.samples += lanes as u64;
            let v = sampler.value8(&p).to_array();
            for l in 0..lanes {
                if v[l].is_nan() {
                    // no data: no crossing into, out of or across it
                    prev = None;
                    continue;
                }
                let below = v[l] - self.iso < 0.0;
                if let Some((t_prev, below_prev)) = prev
                    && below != below_prev
                {
                    return Some(self.hit(sampler, seg, (t_prev, below_prev), t[l], stats));
                }
                prev = Some((t[l], below));
            }
        }
        None
    }

    fn hit<S: Sampler>(
        &self,
        sampler: &S,
        seg: &Segment,
        a: (f32, bool),
        b: f32,
        stats: &mut Stats,
    ) -> Hit {
        let t = bisect8(sampler, seg, self.iso, a, b, stats);
        Hit {
            t,
            point: seg.ray.at(t),
            normal: None,
        }
    }
}

impl<const FX: u32> Integrator for IsoPacket<'_, FX> {
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        match self.first_crossing(sampler, seg, stats) {
            Some(hit) => shade_hit::<FX, S>(
                sampler,
                &hit,
                seg,
                (self.color, &self.phong, self.lighting),
                stats,
            ),
            None => Radiance::EMPTY,
        }
    }
}

/// Packet MIP / MinIP / average: the same projection as [`Project`], 8 samples at a time.
pub struct ProjectPacket<'a, R>(pub Project<'a, R>);

impl<R: Reduction> Integrator for ProjectPacket<'_, R> {
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        let n = seg.count();
        if n == 0 {
            return Radiance::EMPTY;
        }
        stats.samples += n as u64;
        let packets = (0..n)
            .step_by(LANES)
            .map(|i0| (sampler.value8(&seg.packet(i0).1), live(n, i0)));
        let v = R::reduce_packets(packets);
        if !v.is_finite() {
            return Radiance::EMPTY; // every sample was no data
        }
        let rgba = self.0.transfer.eval_vec(v);
        Radiance::straight(rgba.truncate(), rgba.w)
    }
}
