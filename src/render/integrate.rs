//! Integrators: what a ray computes from its samples (DVR, MIP, MinIP, average).
//! The isosurface integrator lives in [`super::iso`].
//!
//! Every integrator returns a [`Radiance`]: the premultiplied colour `C` gathered along the ray
//! and the transmittance `T` left over; the film composites it over the background
//! (`C + T·bg`, alpha `1 − T`).
//!
//! Integrators are generic over the effects they simulate (`Dvr<FX>`, `Project<Max>`, …):
//! each scene runs one monomorphised loop, and an effect the scene does not name (a gradient,
//! shading) is not in that loop at all — no per-sample test of the settings.

use glam::Vec3;

use super::Stats;
use super::effects::{LIT, SHADE};
use super::march::Segment;
use super::shade::Phong;
use super::transfer::TransferFunction;
use crate::recon::Sampler;

/// Accumulated opacity at which a DVR ray stops (early ray termination).
pub const EARLY_TERMINATION_OPACITY: f32 = 0.99;

use crate::recon::simd::F8;

crate::named_enum! {
    /// The rendering mode: what an integrator does with the samples along a ray. The GPU codes
    /// are its discriminants (`gpu::codes`).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
    #[repr(u32)]
    pub enum Mode("mode") {
        /// Direct volume rendering: front-to-back emission–absorption compositing.
        #[default]
        Dvr = "dvr" => "direct volume rendering (emission-absorption)",
        /// Maximum intensity projection.
        Mip = "mip" => "maximum intensity projection",
        /// Minimum intensity projection.
        Minip = "minip" => "minimum intensity projection",
        /// Mean value along the ray.
        Average = "average" => "mean value along the ray",
        /// First isosurface hit.
        Iso = "iso" => "first hit of the isosurface",
        /// The reconstruction on one plane (`render::slice`).
        Slice = "slice" => "the reconstruction on one plane (slice.axis or slice.normal, slice.position)",
    }
}

impl Mode {
    /// Whether the mode shades (and so evaluates gradients when the scene turns shading on).
    pub fn shades(self) -> bool {
        matches!(self, Mode::Dvr | Mode::Iso)
    }

    /// Whether a scene in this mode shades when it does not say (isosurfaces do).
    pub fn shaded_by_default(self) -> bool {
        self == Mode::Iso
    }

    /// Whether the mode can skip samples (DVR: transparent cells; iso: cells on one side of
    /// the isovalue; MIP and MinIP: cells that cannot change the ray's extremum). The mean
    /// and slices read every sample they take.
    pub fn skips(self) -> bool {
        matches!(self, Mode::Dvr | Mode::Iso | Mode::Mip | Mode::Minip)
    }
}

/// What a ray gathered: premultiplied colour `C` and remaining transmittance `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Radiance {
    pub color: Vec3,
    pub transmittance: f32,
}

impl Radiance {
    /// Nothing gathered: the background shows through unchanged.
    pub const EMPTY: Radiance = Radiance {
        color: Vec3::ZERO,
        transmittance: 1.0,
    };

    /// A straight colour `rgb` with opacity `a`, as premultiplied radiance `(a·rgb, 1 − a)`.
    #[inline]
    pub fn straight(rgb: Vec3, a: f32) -> Radiance {
        Radiance {
            color: rgb * a,
            transmittance: 1.0 - a,
        }
    }
}

/// An integrator: turns the samples of one clipped ray into [`Radiance`], counting its work.
pub trait Integrator: Sync {
    /// Integrates `seg`, adding its samples, gradient evaluations, … to `stats`
    /// (but not the ray itself; the caller counts rays).
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance;

    /// Integrates the rays of one tile row (`None` for a ray that misses), handing each
    /// pixel's radiance to `emit` with its index in `segments`. By default one ray after
    /// another; an integrator that takes one sample per ray (slices) takes 8 rays' samples at
    /// once.
    #[inline(always)]
    fn integrate_row<S: Sampler>(
        &self,
        sampler: &S,
        segments: &[Option<Segment>],
        stats: &mut Stats,
        mut emit: impl FnMut(usize, Radiance),
    ) {
        for (i, seg) in segments.iter().enumerate() {
            let radiance = match seg {
                Some(seg) => self.integrate(sampler, seg, stats),
                None => Radiance::EMPTY,
            };
            emit(i, radiance);
        }
    }
}

/// Opacity correction for the actual step length.
///
/// A transfer-function alpha `a` is the opacity of a slab of thickness `unit`. By Beer–Lambert the
/// transmittance of a homogeneous slab is `(1 − a)^(length/unit)`, so one step of length `Δs`
/// has opacity
///
/// ```text
/// a' = 1 − (1 − a)^r,   r = Δs/unit
/// ```
///
/// How `a'` is evaluated is chosen once, from `r`, when the correction is built ([`OpacityForm`]):
/// the exponents the renderer actually produces (`r = 1`, and `r = ½` for the default step of
/// half the opacity unit) have closed forms that are cheaper than, and at least as accurate as,
/// the general `−expm1(r · ln1p(−a))`. The scalar [`OpacityCorrection::apply`] and the 8-lane
/// [`OpacityCorrection::apply8`] use the same form, so the reference and the packet integrators
/// agree. Rendering the same field with any step converges to the same picture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpacityCorrection {
    /// `Δs / unit`.
    exponent: f32,
    /// How `1 − (1 − a)^exponent` is evaluated (derived from `exponent`).
    form: OpacityForm,
}

/// The evaluation of `a' = 1 − (1 − a)^r` for `0 < a < 1`, chosen from `r` (exactly equal to a
/// special value, or else [`OpacityForm::General`]). All forms are the same function; they
/// differ in cost and rounding only (within `1e-6` absolute of each other, tested).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpacityForm {
    /// `r = 1`: `a' = a`, exactly.
    Identity,
    /// `r = 2`: `a' = 1 − (1 − a)² = a(2 − a)` (no cancellation: both factors are computed
    /// from `a` itself, two roundings).
    Square,
    /// `r = 2⁻ᵏ`, `1 ≤ k ≤` [`OpacityForm::MAX_HALVINGS`]: with `u = 1 − a` and `s_j = u^(2⁻ʲ)`
    /// (`s_0 = u`, `s_j = √s_{j−1}`), the identity `1 − s_{j−1} = 1 − s_j² = (1 − s_j)(1 + s_j)`
    /// telescopes to
    ///
    /// ```text
    /// a' = 1 − s_k = (1 − s_0) / Π_{j=1..k} (1 + s_j) = a / Π_{j=1..k} (1 + s_j)
    /// ```
    ///
    /// For `k = 1` (`r = ½`): `a' = 1 − √(1 − a) = a / (1 + √(1 − a))`. The numerator is `a`
    /// exactly and every factor of the denominator lies in `[1, 2]`, so, unlike `1 − s_k`, the
    /// quotient keeps full relative precision for small `a` (relative error about `(3k + 1)`
    /// half-ulps: correctly rounded square roots, additions, products and one division). The
    /// square root and division are IEEE operations on 8 lanes as on one, so the two paths are
    /// bit-identical here.
    Root(u8),
    /// Any other `r`: `a' = −expm1(r · ln1p(−a))`, which keeps full relative precision for the
    /// small opacities of fine steps (`wide`'s 8-lane `ln_1p`/`exp_m1` are within a few ulp of
    /// the scalar ones).
    General,
}

impl OpacityForm {
    /// Largest `k` for which `r = 2⁻ᵏ` takes [`OpacityForm::Root`] (`r = 1/16`).
    pub const MAX_HALVINGS: u8 = 4;

    /// The form for exponent `r`.
    pub fn of(r: f32) -> OpacityForm {
        if r == 1.0 {
            return OpacityForm::Identity;
        }
        if r == 2.0 {
            return OpacityForm::Square;
        }
        (1..=OpacityForm::MAX_HALVINGS)
            .find(|&k| r == 0.5f32.powi(k as i32))
            .map_or(OpacityForm::General, OpacityForm::Root)
    }
}

impl OpacityCorrection {
    /// The correction for world step `step` and opacity unit `unit`.
    pub fn new(step: f32, unit: f32) -> Self {
        OpacityCorrection::with_exponent(step / unit)
    }

    /// The correction `a' = 1 − (1 − a)^exponent`.
    pub fn with_exponent(exponent: f32) -> Self {
        OpacityCorrection {
            exponent,
            form: OpacityForm::of(exponent),
        }
    }

    /// The exponent `r = Δs/unit`.
    pub fn exponent(&self) -> f32 {
        self.exponent
    }

    /// How `a'` is evaluated (see [`OpacityForm`]).
    pub fn form(&self) -> OpacityForm {
        self.form
    }

    /// `a'` for transfer-function alpha `a` (clamped to `[0, 1]`).
    #[inline]
    pub fn apply(&self, a: f32) -> f32 {
        if a.is_nan() || a <= 0.0 {
            0.0
        } else if a >= 1.0 {
            1.0
        } else {
            match self.form {
                OpacityForm::Identity => a,
                OpacityForm::Square => a * (2.0 - a),
                OpacityForm::Root(k) => {
                    let (mut s, mut d) = (1.0 - a, 1.0f32);
                    for _ in 0..k {
                        s = s.sqrt();
                        d *= 1.0 + s;
                    }
                    a / d
                }
                OpacityForm::General => -(self.exponent * (-a).ln_1p()).exp_m1(),
            }
        }
    }

    /// [`OpacityCorrection::apply`] on 8 lanes, in the same [`OpacityForm`] (bit-identical to it
    /// but for [`OpacityForm::General`], where `wide`'s `ln_1p`/`exp_m1` are within a few ulp of
    /// the scalar ones). Lanes with `a ≤ 0` or NaN give 0, lanes with `a ≥ 1` give 1.
    #[inline(always)]
    pub fn apply8(&self, a: F8) -> F8 {
        let inside = match self.form {
            OpacityForm::Identity => a,
            OpacityForm::Square => a * (F8::splat(2.0) - a),
            OpacityForm::Root(k) => {
                let (mut s, mut d) = (F8::ONE - a, F8::ONE);
                for _ in 0..k {
                    s = s.sqrt();
                    d *= F8::ONE + s;
                }
                a / d
            }
            OpacityForm::General => -(F8::splat(self.exponent) * (-a).ln_1p()).exp_m1(),
        };
        let zero = !a.simd_gt(F8::ZERO); // also NaN
        let one = a.simd_ge(F8::ONE);
        zero.select(F8::ZERO, one.select(F8::ONE, inside))
    }
}

/// Direct volume rendering, front to back:
///
/// ```text
/// C ← C + T·a'·rgb,   T ← T·(1 − a'),   C₀ = 0, T₀ = 1
/// ```
///
/// with `(rgb, a) = tf(f(t_i))` and `a'` the [`OpacityCorrection`]. The ray stops early once
/// `1 − T ≥ termination` (default 0.99, [`EARLY_TERMINATION_OPACITY`]), counted in
/// `stats.early_terminated`.
///
/// With the `SHADE` kernel bit, `rgb` is replaced by its [`Phong`] headlight colour; the gradient is evaluated
/// only for samples with `a' > 0` (the others contribute nothing). Without it no gradient is
/// ever evaluated.
pub struct Dvr<'a, const FX: u32> {
    pub transfer: &'a TransferFunction,
    pub opacity: OpacityCorrection,
    /// Accumulated opacity at which a ray stops ([`EARLY_TERMINATION_OPACITY`] by default).
    pub termination: f32,
    /// Used only with the `SHADE` kernel bit.
    pub phong: Phong,
    /// Required with the `LIT` kernel bit: the lighting stages ([`super::lighting`]).
    pub lighting: Option<&'a super::lighting::Lighting<'a>>,
}

impl<const FX: u32> Integrator for Dvr<'_, FX> {
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        let to_eye = seg.to_eye();
        let mut color = Vec3::ZERO;
        let mut transmittance = 1.0f32;
        for (_, p) in seg.samples() {
            stats.samples += 1;
            let v = sampler.value(p);
            if v.is_nan() {
                continue; // no data: transparent
            }
            let mut rgba = self.transfer.eval_vec(v);
            if FX & LIT != 0 {
                let lit = self.lighting.expect("LIT needs the lighting stages");
                if rgba.w <= 0.0 {
                    continue;
                }
                let g = if lit.needs_gradient() {
                    stats.gradient_evals += 1;
                    sampler.gradient(p)
                } else {
                    Vec3::ZERO
                };
                rgba = lit.classify(v, g, rgba, stats);
                let a = self.opacity.apply(rgba.w);
                if a > 0.0 {
                    let rgb = lit.shade(sampler, rgba.truncate(), g, p, to_eye, stats);
                    color += rgb * (transmittance * a);
                    transmittance *= 1.0 - a;
                    if 1.0 - transmittance >= self.termination {
                        stats.early_terminated += 1;
                        break;
                    }
                }
                continue;
            }
            let a = self.opacity.apply(rgba.w);
            if a > 0.0 {
                let mut rgb = rgba.truncate();
                if FX & SHADE != 0 {
                    stats.gradient_evals += 1;
                    rgb = self.phong.headlight(rgb, sampler.gradient(p), to_eye);
                }
                color += rgb * (transmittance * a);
                transmittance *= 1.0 - a;
                if 1.0 - transmittance >= self.termination {
                    stats.early_terminated += 1;
                    break;
                }
            }
        }
        Radiance {
            color,
            transmittance,
        }
    }
}

/// A reduction of the sampled values along a ray, for the projection modes. No-data samples
/// (NaN) are left out; a ray with no other sample reduces to a non-finite value (the identity
/// of max or min, or `0/0` for the mean), which the projection shows as nothing.
pub trait Reduction: Sync {
    /// For an extremum, `σ` with the reduction `σ · max_i σ f(t_i)`: 1 for the maximum, −1 for
    /// the minimum; 0 for a reduction that needs every sample. A packet that cannot raise the
    /// running `max σ f` is skipped ([`super::skip::SkipGrid::for_extremum`]).
    const SIGN: f32 = 0.0;
    /// The reduced value of the finite `values`, as `f32` (non-finite when there are none).
    fn reduce(values: impl Iterator<Item = f32>) -> f32;
    /// The reduction of 8-lane packets (`lanes` live lanes in the last one): by default the
    /// lanes in ray order through [`Reduction::reduce`], no-data lanes left out.
    #[inline]
    fn reduce_packets(packets: impl Iterator<Item = (F8, usize)>) -> f32 {
        Self::reduce(
            packets
                .flat_map(|(v, lanes)| v.to_array().into_iter().take(lanes))
                .filter(|v| !v.is_nan()),
        )
    }
}

/// Max and min are exact in any order (the samples are finite), so they reduce lane-wise in
/// registers, with dead lanes set to the identity, and once across lanes at the end.
macro_rules! lanewise_extremum {
    ($ty:ty, $sign:expr, $identity:expr, $op:ident) => {
        impl Reduction for $ty {
            const SIGN: f32 = $sign;
            #[inline]
            fn reduce(values: impl Iterator<Item = f32>) -> f32 {
                values.fold($identity, f32::$op)
            }
            #[inline]
            fn reduce_packets(packets: impl Iterator<Item = (F8, usize)>) -> f32 {
                let lane = F8::new([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
                let acc = packets.fold(F8::splat($identity), |acc, (v, lanes)| {
                    // live lanes with data (NaN is no data)
                    let live = lane.simd_lt(F8::splat(lanes as f32)) & v.simd_eq(v);
                    acc.$op(live.select(v, F8::splat($identity)))
                });
                acc.to_array().into_iter().fold($identity, f32::$op)
            }
        }
    };
}

/// Maximum: `max_i f(t_i)`.
pub struct Max;
/// Minimum: `min_i f(t_i)`.
pub struct Min;
/// Mean: `(1/n) Σ_i f(t_i)`, summed in `f64`.
pub struct Mean;

lanewise_extremum!(Max, 1.0, f32::NEG_INFINITY, max);
lanewise_extremum!(Min, -1.0, f32::INFINITY, min);

impl Reduction for Mean {
    #[inline]
    fn reduce(values: impl Iterator<Item = f32>) -> f32 {
        let (sum, n) = values.fold((0.0f64, 0u64), |(s, n), v| (s + v as f64, n + 1));
        (sum / n as f64) as f32
    }
}

/// A projection mode (MIP, MinIP, average): the reduction `R` of the sampled values, mapped
/// through the transfer function, `(rgb, a) = tf(R_i f(t_i))`, as straight colour with opacity
/// `a` (no opacity correction: the value is one number per ray, not a slab). A ray with no
/// samples gathers nothing. No gradients.
pub struct Project<'a, R> {
    pub transfer: &'a TransferFunction,
    pub reduction: std::marker::PhantomData<R>,
}

impl<'a, R> Project<'a, R> {
    pub fn new(transfer: &'a TransferFunction) -> Self {
        Project {
            transfer,
            reduction: std::marker::PhantomData,
        }
    }
}

impl<R: Reduction> Integrator for Project<'_, R> {
    #[inline]
    fn integrate<S: Sampler>(&self, sampler: &S, seg: &Segment, stats: &mut Stats) -> Radiance {
        let mut n = 0u64;
        let v = R::reduce(
            seg.samples()
                .map(|(_, p)| {
                    n += 1;
                    sampler.value(p)
                })
                .filter(|v| !v.is_nan()),
        );
        stats.samples += n;
        if n == 0 || !v.is_finite() {
            // no sample, or none with data
            return Radiance::EMPTY;
        }
        let rgba = self.transfer.eval_vec(v);
        Radiance::straight(rgba.truncate(), rgba.w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mode_names_round_trip() {
        for m in Mode::ALL {
            assert_eq!(m.name().parse::<Mode>(), Ok(m));
        }
        assert!("volume".parse::<Mode>().unwrap_err().contains("dvr, mip"));
    }

    #[test]
    fn opacity_correction_composes_like_beer_lambert() {
        // Two half steps equal one full step: 1 − (1 − a'_½)² = a'_1.
        for a in [0.001f32, 0.1, 0.5, 0.9, 0.999] {
            let half = OpacityCorrection::new(0.5, 1.0).apply(a);
            let full = OpacityCorrection::new(1.0, 1.0).apply(a);
            assert!((1.0 - (1.0 - half) * (1.0 - half) - full).abs() < 1e-6);
            assert!((full - a).abs() < 1e-6);
        }
        let c = OpacityCorrection::new(0.25, 1.0);
        assert_eq!(
            (c.apply(0.0), c.apply(-1.0), c.apply(1.0), c.apply(f32::NAN)),
            (0.0, 0.0, 1.0, 0.0)
        );
        // Small opacities keep their precision: a' ≈ a·Δs for a ≪ 1.
        let tiny = OpacityCorrection::new(0.01, 1.0).apply(1e-6);
        assert!((tiny / 1e-8 - 1.0).abs() < 1e-4);
    }

    /// Opacities to check a correction on: a uniform grid of `(0, 1)`, small values down to
    /// `1e-9`, values next to 1, and the clamped ends.
    fn alphas() -> Vec<f32> {
        let mut v: Vec<f32> = (1..100_000).map(|i| i as f32 / 100_000.0).collect();
        v.extend((0..90).map(|i| 10f32.powf(-9.0 + i as f32 * 0.1)));
        v.extend([1.0f32.next_down(), 1.0 - 1e-6, 1.0 - 1e-4, 0.5f32.next_up()]);
        v.extend([0.0, -0.5, 1.0, 2.0, f32::NAN, f32::INFINITY]);
        v
    }

    /// `1 − (1 − a)^r` in `f64` (as `−expm1(r·ln1p(−a))`, accurate for small `a` too).
    fn exact(r: f32, a: f32) -> f64 {
        -(r as f64 * (-(a as f64)).ln_1p()).exp_m1()
    }

    #[test]
    fn special_forms_are_the_general_formula() {
        assert_eq!(OpacityForm::of(0.3), OpacityForm::General);
        assert_eq!(OpacityForm::of(0.5f32.next_up()), OpacityForm::General);
        assert_eq!(OpacityForm::of(1.0 / 32.0), OpacityForm::General);
        assert_eq!(OpacityForm::of(3.0), OpacityForm::General);
        assert_eq!(
            OpacityCorrection::new(0.5 * 0.137, 0.137).form(),
            OpacityForm::Root(1)
        );
        let cases = [
            (1.0, OpacityForm::Identity),
            (2.0, OpacityForm::Square),
            (0.5, OpacityForm::Root(1)),
            (0.25, OpacityForm::Root(2)),
            (0.125, OpacityForm::Root(3)),
            (0.0625, OpacityForm::Root(4)),
        ];
        for (r, form) in cases {
            let c = OpacityCorrection::with_exponent(r);
            assert_eq!((c.form(), c.exponent()), (form, r));
            let general = OpacityCorrection {
                exponent: r,
                form: OpacityForm::General,
            };
            // relative error of the closed form: a few half-ulps per square root (Root), two
            // roundings (Square), none (Identity)
            let k = match form {
                OpacityForm::Root(k) => k as f64,
                _ => 0.0,
            };
            let tolerance = (3.0 * k + 2.0) * f32::EPSILON as f64 / 2.0;
            let a = alphas();
            for chunk in a.chunks(8) {
                let mut lanes = [0.0f32; 8];
                lanes[..chunk.len()].copy_from_slice(chunk);
                let packet = c.apply8(F8::new(lanes)).to_array();
                for (l, &a) in chunk.iter().enumerate() {
                    let (x, y) = (c.apply(a), general.apply(a));
                    assert!(
                        (x - y).abs() <= 1e-6,
                        "r = {r}, a = {a}: {x} vs general {y}"
                    );
                    assert_eq!(
                        packet[l].to_bits(),
                        x.to_bits(),
                        "r = {r}, a = {a}: 8 lanes"
                    );
                    if a > 0.0 && a < 1.0 {
                        let e = exact(r, a);
                        assert!(
                            ((x as f64 - e) / e).abs() <= tolerance,
                            "r = {r}, a = {a}: {x} vs exact {e}"
                        );
                    }
                }
            }
        }
    }
}
