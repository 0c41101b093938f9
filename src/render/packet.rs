//! The fast integrators: each ray is marched in packets of 8 consecutive samples.
//!
//! A packet's positions are computed exactly as the scalar marcher computes them
//! ([`Segment::packet`]), reconstructed by the sampler's 8-lane kernel (`value8`, and `gradient8`
//! only when the integrator shades), mapped through the transfer function on 8 lanes, and then
//! composited lane by lane in ray order — so front-to-back compositing, early ray termination and
//! the first isosurface crossing stop at exactly the sample the scalar integrators
//! ([`super::integrate`], [`super::iso`]) stop at. They are the generic reference these kernels are
//! tested against.
//!
//! With a [`SkipGrid`] (`SKIP`), a packet whose samples all lie in cells the grid decides is not
//! reconstructed: in DVR those samples have zero opacity; in iso their sign relative to the
//! isovalue is known, so a crossing into or out of such a packet is still bracketed and found by
//! the same bisection. Skipped samples are counted in `Stats::skipped_samples`.

use glam::Vec3;

use super::Stats;
use super::integrate::{Integrator, OpacityCorrection, Radiance, Reduction};
use super::iso::{Hit, bisect, shade_hit};
use super::march::Segment;
use super::shade::Phong;
use super::skip::{ABOVE, BELOW, EMPTY, SkipGrid};
use super::transfer::TransferFunction;
use crate::recon::Sampler;
use crate::recon::simd::{F8, LANES};

/// Lanes of a packet at `i0` that are real samples of a segment with `n` samples.
#[inline(always)]
fn live(n: u32, i0: u32) -> usize {
    (n - i0).min(LANES as u32) as usize
}

/// Whether every live lane of a packet has class `class`.
#[inline(always)]
fn all_in(grid: &SkipGrid, p: &crate::recon::simd::P8, lanes: usize, class: u8) -> bool {
    grid.classes(p)[..lanes].iter().all(|&c| c == class)
}

/// Packet DVR (see [`super::integrate::Dvr`] for the compositing rule).
pub struct DvrPacket<'a, const SHADE: bool, const SKIP: bool> {
    pub transfer: &'a TransferFunction,
    pub opacity: OpacityCorrection,
    pub termination: f32,
    pub phong: Phong,
    /// Required when `SKIP`.
    pub skip: Option<&'a SkipGrid>,
}

impl<const SHADE: bool, const SKIP: bool> DvrPacket<'_, SHADE, SKIP> {
    /// Composites the packet at `i0`; `true` when the ray terminated.
    #[inline(always)]
    fn packet<S: Sampler>(
        &self,
        sampler: &S,
        seg: &Segment,
        i0: u32,
        lanes: usize,
        acc: &mut Radiance,
        stats: &mut Stats,
    ) -> bool {
        let (_, p) = seg.packet(i0);
        stats.samples += lanes as u64;
        let v = sampler.value8(&p);
        // Opacity first: a packet with no opaque lane needs no colour, correction or gradient.
        if !self.transfer.alpha8(v).simd_gt(F8::ZERO).any() {
            return false;
        }
        let [r, g, b, a] = self.transfer.eval8(v);
        let alpha = self.opacity.apply8(a).to_array();
        if !alpha[..lanes].iter().any(|&x| x > 0.0) {
            return false;
        }
        let [r, g, b] = if SHADE {
            stats.gradient_evals += lanes as u64;
            self.phong
                .headlight8([r, g, b], &sampler.gradient8(&p), seg.to_eye())
        } else {
            [r, g, b]
        };
        let (r, g, b) = (r.to_array(), g.to_array(), b.to_array());
        for l in 0..lanes {
            let a = alpha[l];
            if a > 0.0 {
                acc.color += Vec3::new(r[l], g[l], b[l]) * (acc.transmittance * a);
                acc.transmittance *= 1.0 - a;
                if 1.0 - acc.transmittance >= self.termination {
                    stats.early_terminated += 1;
                    return true;
                }
            }
        }
        false
    }
}

impl<const SHADE: bool, const SKIP: bool> Integrator for DvrPacket<'_, SHADE, SKIP> {
    /// Without skipping, every packet in ray order. With skipping, the ray walks the macrocells
    /// it crosses: from sample `i`, the cell containing it and the parameter where the ray leaves
    /// that cell give the run of samples inside; an empty cell's run is skipped whole, any other
    /// run is composited packet by packet (a packet that runs past the cell is simply evaluated).
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        let n = seg.count();
        let mut acc = Radiance {
            color: Vec3::ZERO,
            transmittance: 1.0,
        };
        let mut i0 = 0;
        if !SKIP {
            while i0 < n {
                if self.packet(sampler, seg, i0, live(n, i0), &mut acc, stats) {
                    break;
                }
                i0 += LANES as u32;
            }
            return acc;
        }
        let grid = self.skip.expect("SKIP needs a grid");
        let inv_dir = seg.ray.dir.recip();
        let inv_step = 1.0 / seg.step;
        while i0 < n {
            let (class, t_exit) = grid.cell_exit(&seg.ray, inv_dir, seg.t(i0));
            // first sample index at or past the exit, rounded down so that no sample beyond
            // the cell (bar rounding, which the margin covers) is counted inside; at least one
            let run = ((t_exit - seg.t_near) * inv_step - seg.offset).floor();
            let end = if run.is_finite() && run > i0 as f32 {
                (run as u32).min(n)
            } else {
                i0 + 1
            }
            .max(i0 + 1)
            .min(n);
            if class == EMPTY {
                stats.skipped_samples += (end - i0) as u64;
                i0 = end;
                continue;
            }
            while i0 < end {
                if self.packet(sampler, seg, i0, live(n, i0), &mut acc, stats) {
                    return acc;
                }
                i0 += LANES as u32;
            }
        }
        acc
    }
}

/// Packet isosurface search (see [`super::iso`] for the crossing rule and the shading).
pub struct IsoPacket<'a, const SHADE: bool, const SKIP: bool> {
    pub iso: f32,
    pub color: Vec3,
    pub phong: Phong,
    /// Required when `SKIP`.
    pub skip: Option<&'a SkipGrid>,
}

impl<const SHADE: bool, const SKIP: bool> IsoPacket<'_, SHADE, SKIP> {
    /// The first crossing along `seg`, as [`super::iso::first_crossing`] finds it.
    #[inline]
    pub fn first_crossing<S: Sampler>(
        &self,
        sampler: &S,
        seg: &Segment,
        stats: &mut Stats,
    ) -> Option<Hit> {
        let n = seg.count();
        let mut prev: Option<(f32, bool)> = None;
        let mut i0 = 0;
        while i0 < n {
            let lanes = live(n, i0);
            let (t, p) = seg.packet(i0);
            i0 += LANES as u32;
            let t = t.to_array();
            if SKIP {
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
        let t = bisect(sampler, seg, self.iso, a, b, stats);
        Hit {
            t,
            point: seg.ray.at(t),
        }
    }
}

impl<const SHADE: bool, const SKIP: bool> Integrator for IsoPacket<'_, SHADE, SKIP> {
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        match self.first_crossing(sampler, seg, stats) {
            Some(hit) => shade_hit::<SHADE, S>(sampler, &hit, seg, self.color, &self.phong, stats),
            None => Radiance::EMPTY,
        }
    }
}

/// Packet MIP / MinIP / average (see [`super::integrate::Project`]).
pub struct ProjectPacket<'a, R> {
    pub transfer: &'a TransferFunction,
    pub reduction: std::marker::PhantomData<R>,
}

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
        let rgba = self.transfer.eval_vec(v);
        Radiance::straight(rgba.truncate(), rgba.w)
    }
}
