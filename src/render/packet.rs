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
use super::iso::{Hit, bisect};
use super::march::Segment;
use super::shade::Phong;
use super::skip::{ABOVE, BELOW, EMPTY, SkipGrid};
use super::transfer::TransferFunction;
use crate::recon::Sampler;
use crate::recon::simd::LANES;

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

impl<const SHADE: bool, const SKIP: bool> Integrator for DvrPacket<'_, SHADE, SKIP> {
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        let n = seg.count();
        let to_eye = seg.to_eye();
        let mut color = Vec3::ZERO;
        let mut transmittance = 1.0f32;
        let mut i0 = 0;
        while i0 < n {
            let lanes = live(n, i0);
            let (_, p) = seg.packet(i0);
            i0 += LANES as u32;
            if SKIP && all_in(self.skip.expect("SKIP needs a grid"), &p, lanes, EMPTY) {
                stats.skipped_samples += lanes as u64;
                continue;
            }
            stats.samples += lanes as u64;
            let [r, g, b, a] = self.transfer.eval8(sampler.value8(&p));
            let a = self.opacity.apply8(a);
            let alpha = a.to_array();
            if !alpha[..lanes].iter().any(|&x| x > 0.0) {
                continue;
            }
            let [r, g, b] = if SHADE {
                stats.gradient_evals += lanes as u64;
                self.phong
                    .headlight8([r, g, b], &sampler.gradient8(&p), to_eye)
            } else {
                [r, g, b]
            };
            let (r, g, b) = (r.to_array(), g.to_array(), b.to_array());
            for l in 0..lanes {
                let a = alpha[l];
                if a > 0.0 {
                    color += Vec3::new(r[l], g[l], b[l]) * (transmittance * a);
                    transmittance *= 1.0 - a;
                    if 1.0 - transmittance >= self.termination {
                        stats.early_terminated += 1;
                        return Radiance {
                            color,
                            transmittance,
                        };
                    }
                }
            }
        }
        Radiance {
            color,
            transmittance,
        }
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
        let Some(hit) = self.first_crossing(sampler, seg, stats) else {
            return Radiance::EMPTY;
        };
        stats.iso_hits += 1;
        let rgb = if SHADE {
            stats.gradient_evals += 1;
            self.phong
                .headlight(self.color, sampler.gradient(hit.point), seg.to_eye())
        } else {
            self.color
        };
        Radiance::straight(rgb, 1.0)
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
        let mut i0 = 0;
        let values = std::iter::from_fn(|| {
            if i0 >= n {
                return None;
            }
            let lanes = live(n, i0);
            let v = sampler.value8(&seg.packet(i0).1).to_array();
            i0 += LANES as u32;
            Some(v.into_iter().take(lanes))
        })
        .flatten();
        let v = R::reduce(values);
        let rgba = self.transfer.eval_vec(v);
        Radiance::straight(rgba.truncate(), rgba.w)
    }
}
