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
//! With a [`SkipGrid`] (the `SKIP` kernel bit of `FX`, [`super::effects`]), DVR reconstructs only
//! the samples whose fine macrocell is not empty, packed into full packets (the occupancy stage
//! of [`DvrPacket::integrate`]), and iso skips packets whose samples all lie in cells of known
//! sign. Skipped DVR samples have zero opacity, and DVR composites only its opaque samples, in
//! groups that do not depend on the packets ([`super::composite`]), so a frame with skipping
//! is bit-identical to one without; a skipped iso sample's sign is known, so a crossing into
//! or out of a skipped packet is still bracketed and found by the same bisection. Skipped
//! samples are counted in `Stats::skipped_samples`.

use std::mem::MaybeUninit;

use glam::Vec3;

use super::Stats;
use super::composite::{Compositor, LANE_INDEX, pack};
use super::effects::{LIT, SHADE, SKIP};
use super::integrate::{Integrator, OpacityCorrection, Project, Radiance, Reduction};
use super::iso::{Hit, bisect8, shade_hit};
use super::lighting::Lighting;
use super::march::Segment;
use super::segments::Segments8;
use super::shade::Phong;
use super::skip::{ABOVE, BELOW, STRIDE, SkipGrid};
use super::slice::Slice;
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
    /// Exact classification with the segments in registers ([`Segments8`], at most 8 points):
    /// bit-identical to the scan of `transfer`, which is used when this is `None`.
    pub segments: Option<Segments8>,
    pub termination: f32,
    pub phong: Phong,
    /// Required with the `SKIP` kernel bit.
    pub skip: Option<&'a SkipGrid>,
    /// Required with the `LIT` kernel bit.
    pub lighting: Option<&'a Lighting<'a>>,
    /// The adaptive step (opt-in, `RenderSettings::adaptive_step`): in the skip grid's
    /// [`SPARSE`](super::skip::SPARSE) cells only one sample per group of [`STRIDE`] is
    /// reconstructed, standing for the group's sparse samples ([`stride_groups`]). Needs
    /// `skip`; without it the step is fixed.
    pub adaptive: bool,
}

/// The adaptive step's choice in one run of 8 consecutive samples: of the occupied lanes
/// `occupied`, those in [`SPARSE`](super::skip::SPARSE) cells (`sparse`) are grouped by
/// `STRIDE` consecutive samples, and of each group's sparse lanes only the first is kept, with
/// the weight `w` of how many sparse samples it stands for; every other occupied lane is kept
/// with weight 1. Every non-empty sample is thus accounted for exactly once, and a kept
/// sample's opacity becomes `1 − (1 − a')^w` ([`strided`]): the opacity of `w` steps of its
/// value.
#[inline(always)]
fn stride_groups(occupied: u32, sparse: u32) -> (u32, F8) {
    let s = occupied & sparse;
    if s == 0 {
        return (occupied, F8::ONE);
    }
    let (lo, hi) = ((s & 0xf) as usize, (s >> 4) as usize);
    let keep = (occupied & !s) | GROUP_FIRST[lo] as u32 | (GROUP_FIRST[hi] as u32) << 4;
    let [a, b] = [GROUP_WEIGHTS[lo], GROUP_WEIGHTS[hi]];
    (
        keep,
        F8::new([a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]),
    )
}

// The tables of `stride_groups` are for groups of 4 in runs of 8.
const _: () = assert!(STRIDE == 4 && LANES == 8);

/// Per group mask `s` of sparse lanes (4 bits): the bit of its first lane (0 for none).
const GROUP_FIRST: [u8; 16] = {
    let mut t = [0u8; 16];
    let mut s = 1;
    while s < 16 {
        t[s] = 1 << (s as u8).trailing_zeros();
        s += 1;
    }
    t
};

/// Per group mask `s`: the weight of each of its 4 lanes, `|s|` at its first lane and 1 at
/// the others (a lane that is not kept is never read).
const GROUP_WEIGHTS: [[f32; 4]; 16] = {
    let mut t = [[1.0f32; 4]; 16];
    let mut s = 1;
    while s < 16 {
        t[s][(s as u8).trailing_zeros() as usize] = (s as u8).count_ones() as f32;
        s += 1;
    }
    t
};

/// A sample standing for `w` steps (`w` = 1 … [`STRIDE`] per lane) of the corrected opacity
/// `α` and premultiplied colour `c`: `α_w = 1 − (1 − α)^w = α·r` and `c_w = c·r` with
/// `r = Σ_{j<w} (1 − α)^j` (the colour of the `w` steps composited front to back, each
/// `(1 − α)` behind the one before). Shading is linear in `(c, α)`, so scaling after it is
/// scaling before. For `w = 1`, `r = 1` exactly.
#[inline(always)]
fn strided((alpha, premult): (F8, [F8; 3]), w: F8) -> (F8, [F8; 3]) {
    let q = F8::ONE - alpha;
    let (mut t, mut r) = (F8::ONE, F8::ONE);
    for j in 1..STRIDE {
        t *= q;
        r += w.simd_gt(F8::splat(j as f32)).select(t, F8::ZERO);
    }
    (alpha * r, premult.map(|c| c * r))
}

/// Kept samples reconstructed at once: enough for 8 full packets, few enough that a ray which
/// terminates early has not gathered much past its end.
const KEPT: usize = 64;

/// Positions of the samples the occupancy stage kept, packed, waiting for reconstruction.
///
/// The buffers are not initialised when a ray starts: zeroing them for every ray was 4.5 % of
/// the engine frame's instructions (BENCHMARKS.md §12). Every push writes 8 whole lanes at
/// `n`, so elements `0 … n − 1` are always written, and [`Kept::seal`] writes 8 more at `n`
/// before the packets are read: every element a packet reads (`k … k + 7`, `k < n`) is then
/// initialised.
///
/// The count `n` is the caller's local, passed in and returned: as a field beside buffers that
/// are written through raw pointers it was stored and reloaded on every pass of the occupancy
/// loop (the compiler cannot tell the writes from the count), a chain through memory
/// (BENCHMARKS.md §14).
struct Kept {
    x: MaybeUninit<[f32; KEPT + 2 * LANES]>,
    y: MaybeUninit<[f32; KEPT + 2 * LANES]>,
    z: MaybeUninit<[f32; KEPT + 2 * LANES]>,
    /// The adaptive step's weights ([`stride_groups`]); written and read only by its loop.
    w: MaybeUninit<[f32; KEPT + 2 * LANES]>,
}

impl Kept {
    #[inline(always)]
    fn new() -> Kept {
        Kept {
            x: MaybeUninit::uninit(),
            y: MaybeUninit::uninit(),
            z: MaybeUninit::uninit(),
            w: MaybeUninit::uninit(),
        }
    }

    /// Writes the 8 lanes of `v` at element `at` of `buf` (`at ≤ KEPT + LANES`).
    #[inline(always)]
    fn write(buf: &mut MaybeUninit<[f32; KEPT + 2 * LANES]>, at: usize, v: F8) {
        assert!(at <= KEPT + LANES);
        // SAFETY: `at + 8 ≤ KEPT + 2·LANES` (checked above), so the 8 elements are inside the
        // buffer; writing initialises them.
        unsafe {
            let p = (buf.as_mut_ptr() as *mut f32).add(at) as *mut [f32; LANES];
            p.write_unaligned(v.to_array());
        }
    }

    /// Appends the lanes of `mask` of `p`, in lane order, after the `n < KEPT` kept so far;
    /// returns the new count.
    #[inline(always)]
    fn push(&mut self, n: usize, p: &P8, mask: u32) -> usize {
        Kept::write(&mut self.x, n, pack(p.x, mask));
        Kept::write(&mut self.y, n, pack(p.y, mask));
        Kept::write(&mut self.z, n, pack(p.z, mask));
        n + mask.count_ones() as usize
    }

    /// [`Kept::push`] with each lane's weight (the adaptive step).
    #[inline(always)]
    fn push_weighted(&mut self, n: usize, p: &P8, w: F8, mask: u32) -> usize {
        Kept::write(&mut self.w, n, pack(w, mask));
        self.push(n, p, mask)
    }

    /// [`Kept::seal`] of the weights too (the adaptive step).
    #[inline(always)]
    fn seal_weighted(&mut self, n: usize) {
        Kept::write(&mut self.w, n, F8::ONE);
        self.seal(n);
    }

    /// The weights of [`Kept::packet`]'s samples.
    ///
    /// # Safety
    /// As [`Kept::packet`], with [`Kept::push_weighted`] and [`Kept::seal_weighted`] for the
    /// pushes and the seal.
    #[inline(always)]
    unsafe fn weights(&self, k: usize, n: usize) -> F8 {
        assert!(k < n && n <= KEPT + LANES);
        // SAFETY: as in `packet`: elements `0 … n + 7` of `w` were written.
        F8::new(unsafe {
            ((self.w.as_ptr() as *const f32).add(k) as *const [f32; LANES]).read_unaligned()
        })
    }

    /// Initialises the 8 elements after the last kept sample, so that [`Kept::packet`] reads
    /// written elements only (the values are never used: those lanes repeat sample `k`).
    /// `n` is the count of kept samples.
    #[inline(always)]
    fn seal(&mut self, n: usize) {
        Kept::write(&mut self.x, n, F8::ZERO);
        Kept::write(&mut self.y, n, F8::ZERO);
        Kept::write(&mut self.z, n, F8::ZERO);
    }

    /// The packet of kept samples `k … k + 7` (`lanes` of them real; the rest repeat sample
    /// `k`, a position inside the volume). Only after [`Kept::seal`], with `k < n`.
    ///
    /// # Safety
    /// `n` must be the count returned by the last of a run of pushes that started at 0 (so
    /// every element below `n` is written), and [`Kept::seal`] must have been called with it
    /// since that push.
    #[inline(always)]
    unsafe fn packet(&self, k: usize, lanes: usize, n: usize) -> P8 {
        assert!(k < n && n <= KEPT + LANES);
        let load = |a: &MaybeUninit<[f32; KEPT + 2 * LANES]>| {
            // SAFETY: `k + 8 ≤ n + 7 < KEPT + 2·LANES`, and elements `0 … n + 7` were written
            // by the pushes (`0 … n − 1`) and by `seal` (`n … n + 7`).
            let v = F8::new(unsafe {
                ((a.as_ptr() as *const f32).add(k) as *const [f32; LANES]).read_unaligned()
            });
            if lanes == LANES {
                v
            } else {
                F8::new(LANE_INDEX)
                    .simd_lt(F8::splat(lanes as f32))
                    .select(v, F8::splat(v.as_array()[0]))
            }
        };
        P8 {
            x: load(&self.x),
            y: load(&self.y),
            z: load(&self.z),
        }
    }
}

impl<const FX: u32> DvrPacket<'_, FX> {
    /// Reconstructs, classifies and shades the packet at positions `p` (`lanes` of them live)
    /// and queues its opaque lanes for compositing; `true` when the ray terminated.
    ///
    /// Work is done in order of need: the (corrected) opacity first — a packet with no opaque
    /// live lane needs no colour, gradient or shading — then the colour, the gradient and
    /// shading. Exactly, the opacity channel of the transfer function is interpolated, then
    /// corrected, then the colour channels are interpolated (the opacity is not interpolated
    /// twice); by table, the corrected opacity and the premultiplied colour are read
    /// ([`TransferTable`]). A sampler whose value and gradient share their loads
    /// ([`Sampler::FUSED`], voxel records) is asked for both at once when the packet shades.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn packet<S: Sampler>(
        &self,
        sampler: &S,
        p: &P8,
        w: Option<F8>,
        to_eye: Vec3,
        lanes: usize,
        comp: &mut Compositor,
        stats: &mut Stats,
    ) -> bool {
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
        let opaque = |a: F8| a.simd_gt(F8::ZERO).to_bitmask() & live;
        let (alpha, premult) = if let Some(table) = self.table {
            let alpha = data.select(table.alpha8(v), F8::ZERO);
            if opaque(alpha) == 0 {
                return false;
            }
            (alpha, table.premultiplied8(v))
        } else if let Some(seg) = &self.segments {
            let at = seg.locate(v);
            let a = data.select(seg.channel(&at, 3), F8::ZERO);
            if opaque(a) == 0 {
                return false;
            }
            let alpha = self.opacity.apply8(a);
            if opaque(alpha) == 0 {
                return false;
            }
            let c = |k| alpha * seg.channel(&at, k);
            (alpha, [c(0), c(1), c(2)])
        } else {
            let a = data.select(self.transfer.alpha8(v), F8::ZERO);
            if opaque(a) == 0 {
                return false;
            }
            let alpha = self.opacity.apply8(a);
            if opaque(alpha) == 0 {
                return false;
            }
            (alpha, self.transfer.rgb8(v).map(|c| alpha * c))
        };
        let (alpha, premult) = if FX & LIT != 0 {
            let lit = self.lighting.expect("LIT needs the lighting stages");
            let classified = (alpha, premult);
            match self.lit_packet(
                sampler,
                lit,
                p,
                (v, g),
                data,
                classified,
                to_eye,
                lanes,
                stats,
            ) {
                Some(c) => c,
                None => return false,
            }
        } else {
            let premult = premult.map(|c| data.select(c, F8::ZERO));
            let premult = if FX & SHADE != 0 {
                stats.gradient_evals += lanes as u64;
                let g = g.unwrap_or_else(|| sampler.gradient8(p));
                self.phong
                    .headlight8_premultiplied(premult, alpha, &g, to_eye)
            } else {
                premult
            };
            (alpha, premult)
        };
        // The adaptive step's samples stand for `w` steps each.
        let (alpha, premult) = match w {
            Some(w) => strided((alpha, premult), w),
            None => (alpha, premult),
        };
        comp.push(alpha, premult, opaque(alpha))
    }

    /// The rest of [`DvrPacket::packet`] with the lighting stages: the gradient when shading or
    /// the 2D transfer function needs it, gradient-aware classification (the 1D opacity times
    /// the 2D function's, then corrected for the step), lighting with shadows and occlusion.
    /// `alpha` and `premult` are the 1D classification, corrected (exact: no table with a 2D
    /// function, `render::try_render_with`). `None` when no lane stays opaque.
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
        stats: &mut Stats,
    ) -> Option<(F8, [F8; 3])> {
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
                return None;
            }
            (alpha, rgb.map(|c| alpha * c))
        } else {
            (alpha, premult)
        };
        let premult = premult.map(|c| data.select(c, F8::ZERO));
        let shaded = lit.shade8(sampler, premult, alpha, &g, p, to_eye, lanes, stats);
        Some((alpha, shaded))
    }
}

impl<const FX: u32> DvrPacket<'_, FX> {
    /// [`Integrator::integrate`]'s march with a skip grid (the occupancy stage described
    /// there); with `ADAPT`, the adaptive step: of the sparse samples of each run of 8 only
    /// those [`stride_groups`] picks are kept, each with its weight. The groups are the run's
    /// lanes 0–3 and 4–7, wherever the run starts (aligning runs to the groups' grid along the
    /// ray, an earlier version, shortened the jumps over empty space, and the samples left then
    /// cost more than the strided ones saved: BENCHMARKS.md §15). The samples are those of the
    /// fixed step (`t_i` of the base grid), so the adaptive frame differs from the fixed one
    /// only where sparse cells are. Without `ADAPT` no weight is packed or read, and the frame
    /// is exactly the one without skipping. Returns the reconstructed, skipped and strided
    /// (sparse, not reconstructed) samples.
    #[inline(always)]
    fn skip_march<S: Sampler, const ADAPT: bool>(
        &self,
        sampler: &S,
        seg: &Segment,
        grid: &SkipGrid,
        comp: &mut Compositor,
        stats: &mut Stats,
    ) -> (u64, u64, u64) {
        let n = seg.count();
        let to_eye = seg.to_eye();
        let (mut samples, mut skipped, mut strided) = (0u64, 0u64, 0u64);
        let reach = grid.reach(seg.ray.dir, seg.step);
        let mut kept = Kept::new();
        // the count of kept samples, a local (see `Kept`)
        let mut m = 0;
        let mut i0 = 0;
        'ray: while i0 < n {
            while i0 < n && m < KEPT {
                let lanes = live(n, i0);
                let (_, p) = seg.packet(i0);
                let (d, cells) = grid.locate(&p);
                if d >= 2 {
                    let jump = (((d - 1) as f32 * reach) as u32).clamp(1, n - i0);
                    skipped += jump as u64;
                    i0 += jump;
                    continue;
                }
                let live_mask = (1u32 << lanes) - 1;
                i0 += LANES as u32;
                // (Full runs too go through the buffer: with a packet reconstructed inside
                // this loop, every pass of it reloaded the grid's and the ray's constants after
                // the packet had taken the registers, BENCHMARKS.md §13.)
                if ADAPT {
                    let (occupied, sparse) = grid.occupied_sparse_cells(cells);
                    let occupied = occupied & live_mask;
                    let (keep, w) = stride_groups(occupied, sparse);
                    skipped += (lanes as u32 - occupied.count_ones()) as u64;
                    strided += (occupied.count_ones() - keep.count_ones()) as u64;
                    m = kept.push_weighted(m, &p, w, keep);
                } else {
                    let mask = grid.occupied_cells(cells) & live_mask;
                    skipped += (lanes as u32 - mask.count_ones()) as u64;
                    m = kept.push(m, &p, mask);
                }
            }
            if ADAPT {
                kept.seal_weighted(m);
            } else {
                kept.seal(m);
            }
            let mut k = 0;
            while k < m {
                let lanes = (m - k).min(LANES);
                // SAFETY: `m` is what the pushes returned (weighted ones with `ADAPT`), sealed
                // just above.
                let (p, w) = unsafe {
                    let p = kept.packet(k, lanes, m);
                    (p, ADAPT.then(|| kept.weights(k, m)))
                };
                k += LANES;
                samples += lanes as u64;
                if self.packet(sampler, &p, w, to_eye, lanes, comp, stats) {
                    break 'ray;
                }
            }
            m = 0;
        }
        (samples, skipped, strided)
    }
}

impl<const FX: u32> Integrator for DvrPacket<'_, FX> {
    /// Every sample in ray order, 8 at a time. Without skipping, packets of 8 consecutive
    /// samples are reconstructed. With skipping, an occupancy stage first decides which samples
    /// to reconstruct, a run of 8 consecutive samples at a time:
    ///
    /// * the distance field is read at the run's first sample ([`SkipGrid::distance_at`], one
    ///   scalar lookup, found from the run's fine cells by [`SkipGrid::locate`]); at distance
    ///   `d ≥ 2` the next `⌊(d − 1)·reach⌋` samples ([`SkipGrid::reach`]) all lie in empty
    ///   cells, where `a' = 0` (a sample's value lies in its cell's range, on which the
    ///   opacity is zero), and are passed in one jump — a whole run of empty coarse cells per
    ///   lookup;
    /// * otherwise the fine cells of the 8 samples are looked up ([`SkipGrid::occupied`]) and
    ///   the samples in cells that are not empty are kept, packed ([`pack`]) into a buffer of
    ///   positions, which is reconstructed in full packets once it holds [`KEPT`] (or the ray
    ///   ends).
    ///
    /// Every sample is thus reconstructed or counted skipped exactly once (until the ray
    /// terminates), and every skipped sample lies in an empty cell, so skipping never changes
    /// the image: compositing sees the same opaque samples in the same order
    /// ([`super::composite`]). (Walking cell by cell to each exit, an earlier scheme, waits
    /// about 90 cycles per cell on a chain of dependent scalar operations; the distance field
    /// jumps runs of cells at one lookup each, and the packing keeps the reconstruction's
    /// packets full next to content: BENCHMARKS.md §8.)
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        let n = seg.count();
        let to_eye = seg.to_eye();
        let mut comp = Compositor::new(self.termination);
        // counted per ray, added once
        let (mut samples, mut skipped) = (0u64, 0u64);
        match self.skip.filter(|_| FX & SKIP != 0) {
            None => {
                let mut i0 = 0;
                while i0 < n {
                    let lanes = live(n, i0);
                    let (_, p) = seg.packet(i0);
                    i0 += LANES as u32;
                    samples += lanes as u64;
                    if self.packet(sampler, &p, None, to_eye, lanes, &mut comp, stats) {
                        break;
                    }
                }
            }
            Some(grid) => {
                let strided;
                (samples, skipped, strided) = if self.adaptive {
                    self.skip_march::<S, true>(sampler, seg, grid, &mut comp, stats)
                } else {
                    self.skip_march::<S, false>(sampler, seg, grid, &mut comp, stats)
                };
                stats.strided_samples += strided;
            }
        }
        stats.samples += samples;
        stats.skipped_samples += skipped;
        let (radiance, terminated) = comp.finish();
        stats.early_terminated += terminated as u64;
        radiance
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
pub struct ProjectPacket<'a, R> {
    pub project: Project<'a, R>,
    /// MIP and MinIP only ([`SkipGrid::for_extremum`]): the packets that cannot change the
    /// extremum are passed without reconstructing them. Ignored by the mean.
    pub skip: Option<&'a SkipGrid>,
}

impl<R: Reduction> ProjectPacket<'_, R> {
    /// The extremum `σ · max_i σ f(t_i)` with the projection bounds of `grid`: lane-wise in
    /// registers as [`Reduction::reduce_packets`] does (dead and no-data lanes at `−∞`). Before
    /// a packet, the running `best = max σ f` so far is taken across the lanes: a packet whose
    /// cells' bounds are all at most `best` cannot raise it and is passed, and once `best`
    /// reaches the largest bound in the volume no sample can, so the ray stops. The result is
    /// bit for bit the one without skipping, whichever packets are tested.
    ///
    /// Where the bounds do not stop a ray (a smooth signal whose maxima are everywhere), the
    /// test is pure overhead, so after a test that fails the next one waits 1, 2, 4, then 8
    /// packets, and a test that passes tests every packet again (BENCHMARKS.md §17).
    #[inline(always)]
    fn extremum<S: Sampler>(
        &self,
        sampler: &S,
        seg: &Segment,
        grid: &SkipGrid,
        stats: &mut Stats,
    ) -> f32 {
        const MAX_WAIT: u32 = 8;
        let n = seg.count();
        let floor = F8::splat(f32::NEG_INFINITY);
        let mut acc = floor;
        let (mut wait, mut backoff) = (0u32, 1u32);
        let mut skipped = 0u64;
        for i0 in (0..n).step_by(LANES) {
            let lanes = live(n, i0);
            let p = seg.packet(i0).1;
            if wait == 0 {
                let best = lanes_max(acc);
                if best >= grid.bound_max() {
                    skipped += (n - i0) as u64;
                    break;
                }
                if grid.cannot_exceed(&p, best) {
                    skipped += lanes as u64;
                    backoff = 1;
                    continue;
                }
                wait = backoff;
                backoff = (2 * backoff).min(MAX_WAIT);
            } else {
                wait -= 1;
            }
            let v = sampler.value8(&p);
            let v = if R::SIGN < 0.0 { -v } else { v };
            // live lanes with data (NaN is no data)
            let keep = F8::new(LANE_INDEX).simd_lt(F8::splat(lanes as f32)) & v.simd_eq(v);
            acc = acc.max(keep.select(v, floor));
        }
        stats.samples += n as u64 - skipped;
        stats.skipped_samples += skipped;
        let best = lanes_max(acc);
        if R::SIGN < 0.0 { -best } else { best }
    }
}

impl<R: Reduction> Integrator for ProjectPacket<'_, R> {
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        let n = seg.count();
        if n == 0 {
            return Radiance::EMPTY;
        }
        let v = match self.skip {
            Some(grid) if R::SIGN != 0.0 => self.extremum(sampler, seg, grid, stats),
            _ => R::reduce_packets({
                stats.samples += n as u64;
                (0..n)
                    .step_by(LANES)
                    .map(|i0| (sampler.value8(&seg.packet(i0).1), live(n, i0)))
            }),
        };
        if !v.is_finite() {
            return Radiance::EMPTY; // every sample was no data
        }
        let rgba = self.project.transfer.eval_vec(v);
        Radiance::straight(rgba.truncate(), rgba.w)
    }
}

/// The largest of the 8 lanes of `v` (none NaN): three halvings in registers, the same value as
/// a fold of the lanes (the maximum is exact in any order).
#[inline(always)]
fn lanes_max(v: F8) -> f32 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    {
        use std::arch::x86_64::*;
        let v: __m256 = wide::bytemuck::cast(v);
        // SAFETY: AVX is enabled at compile time (the `cfg` above).
        unsafe {
            let m = _mm_max_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v));
            let m = _mm_max_ps(m, _mm_movehl_ps(m, m));
            _mm_cvtss_f32(_mm_max_ss(m, _mm_shuffle_ps::<1>(m, m)))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
    {
        v.to_array().into_iter().fold(f32::NEG_INFINITY, f32::max)
    }
}

/// Packet slices: the points where 8 rays of a row meet the plane ([`Slice::hit`], the
/// scalar integrator's points bit for bit) are reconstructed as one packet by the sampler's
/// 8-lane kernel, which its tests hold equal to the scalar one to rounding
/// (`tests/simd.rs`). Lanes whose ray misses take the packet's first hit point and are not
/// counted.
pub struct SlicePacket<'a>(pub Slice<'a>);

impl Integrator for SlicePacket<'_> {
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        self.0.integrate(sampler, seg, stats)
    }

    #[inline]
    fn integrate_row<S: Sampler>(
        &self,
        sampler: &S,
        segments: &[Option<Segment>],
        stats: &mut Stats,
        mut emit: impl FnMut(usize, Radiance),
    ) {
        for (c, chunk) in segments.chunks(LANES).enumerate() {
            let mut points = [Vec3::ZERO; LANES];
            let mut hit = 0u32;
            for (l, seg) in chunk.iter().enumerate() {
                if let Some(seg) = seg
                    && let Some(t) = self.0.hit(seg)
                {
                    points[l] = seg.ray.at(t);
                    hit |= 1 << l;
                }
            }
            if hit == 0 {
                (0..chunk.len()).for_each(|l| emit(c * LANES + l, Radiance::EMPTY));
                continue;
            }
            let first = points[hit.trailing_zeros() as usize];
            for (l, p) in points.iter_mut().enumerate() {
                if hit >> l & 1 == 0 {
                    *p = first;
                }
            }
            stats.samples += hit.count_ones() as u64;
            let v = sampler.value8(&P8::from_points(&points)).to_array();
            for (l, &v) in v.iter().enumerate().take(chunk.len()) {
                let r = if hit >> l & 1 == 1 {
                    self.0.color(v)
                } else {
                    Radiance::EMPTY
                };
                emit(c * LANES + l, r);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stride_groups_keep_one_sample_per_group_of_sparse_ones() {
        // All sparse: lanes 0 and 4, each standing for its group of 4.
        let (keep, w) = stride_groups(0xff, 0xff);
        assert_eq!(keep, 0x11);
        assert_eq!(w.to_array(), [4.0, 1.0, 1.0, 1.0, 4.0, 1.0, 1.0, 1.0]);
        // Lanes 1, 2 and 5, 6 sparse, the others occupied: every non-sparse lane kept, and the
        // first sparse lane of each group with weight 2.
        let (keep, w) = stride_groups(0xff, 0b0110_0110);
        assert_eq!(keep, 0b1011_1011);
        assert_eq!(w.to_array()[1], 2.0);
        assert_eq!(w.to_array()[5], 2.0);
        // Empty lanes are neither kept nor counted, even in a sparse cell's mask.
        let (keep, w) = stride_groups(0b0000_1100, 0b0000_1111);
        assert_eq!(keep, 0b0000_0100);
        assert_eq!(w.to_array()[2], 2.0);
        // No sparse lane: the occupancy as it is.
        assert_eq!(stride_groups(0b1010_0101, 0).0, 0b1010_0101);
        // Every occupied lane is accounted for exactly once.
        for occ in 0..=255u32 {
            for sparse in [0u32, 0xff, 0x0f, 0x3c, 0b1001_0110] {
                let (keep, w) = stride_groups(occ, sparse);
                let total: f32 = (0..8)
                    .filter(|l| keep >> l & 1 == 1)
                    .map(|l| w.to_array()[l])
                    .sum();
                assert_eq!(total, occ.count_ones() as f32, "{occ:#x} {sparse:#x}");
            }
        }
    }

    #[test]
    fn a_strided_sample_composites_as_its_steps_would() {
        let a = F8::new([0.0, 0.01, 0.1, 0.5, 0.9, 1.0, 0.25, 0.0025]);
        let c = [a * F8::splat(0.7), a * F8::splat(0.2), a];
        for w in 1..=STRIDE {
            let (aw, cw) = strided((a, c), F8::splat(w as f32));
            for l in 0..8 {
                let (al, cl) = (a.to_array()[l], c[0].to_array()[l]);
                // w equal steps front to back: opacity 1 − (1 − α)^w, colour Σ (1 − α)^j c.
                let want_a = 1.0 - (1.0 - al).powi(w as i32);
                let want_c: f32 = (0..w).map(|j| (1.0 - al).powi(j as i32) * cl).sum();
                assert!((aw.to_array()[l] - want_a).abs() < 1e-6, "w {w} α {al}");
                assert!((cw[0].to_array()[l] - want_c).abs() < 1e-6, "w {w} α {al}");
            }
        }
        // w = 1 changes no bit.
        let (a1, c1) = strided((a, c), F8::ONE);
        assert_eq!(a1.to_array(), a.to_array());
        assert_eq!(c1[2].to_array(), c[2].to_array());
    }
}
