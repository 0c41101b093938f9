//! The effects a scene can call for, and the set of them a plan runs ("simulate only the effects
//! a scene calls for", DESIGN.md).
//!
//! [`Effect`] is the table: one value per effect, with its name (the `effects` list of
//! `render --json`) in the order that list prints. [`Effects`] is a set of them (one bit each).
//! The effects that change the inner loop are also *kernel bits*: an integrator is compiled once
//! per combination of them as a const parameter `FX` (`DvrPacket<FX>`, tested with
//! `FX & SHADE != 0`), so an effect that is off costs nothing per sample, and
//! [`with_kernel!`](crate::with_kernel) is the one place that turns a runtime set into that
//! constant. The effects of the lighting stage (lights, shadows, ambient occlusion, gradient
//! opacity) share one bit, [`LIT`]: inside it each is a stage chosen per packet from frame
//! constants ([`super::lighting`]), so the kernels do not double with each effect.

use crate::named::Named;

crate::named_enum! {
    /// One effect, named as the `effects` list of `render --json` prints it, in that order.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    #[repr(u32)]
    pub enum Effect("effect") {
        /// Gradients are evaluated (the scene shades in a mode that shades).
        Gradients = "gradients" => "gradients are evaluated",
        /// Blinn–Phong headlight shading.
        Shading = "shading" => "Blinn-Phong headlight shading",
        /// The gradient is precomputed on the lattice before rendering.
        PrecomputedGradients = "precomputed-gradients" => "lattice gradients computed once",
        /// Ray starts jittered by a hash of the pixel.
        Jitter = "jitter" => "ray starts jittered by a hash of the pixel",
        /// Opacity corrected for the step length (DVR).
        OpacityCorrection = "opacity-correction" => "opacity corrected for the step length",
        /// Rays stop at the termination opacity (DVR).
        EarlyTermination = "early-termination" => "rays stop at the termination opacity",
        /// Isosurface crossings refined by bisection.
        Bisection = "bisection" => "isosurface crossings refined by bisection",
        /// Empty-space skipping over macrocells.
        EmptySpaceSkipping = "empty-space-skipping" => "empty space skipped over macrocells",
        /// DVR: one sample in 4 in macrocells of low opacity (opt-in).
        AdaptiveStep = "adaptive-step" => "one sample in 4 where a macrocell's opacity stays low",
        /// Classification through a per-frame table of corrected, premultiplied colour (DVR).
        TransferTable = "transfer-table" => "classification through a per-frame premultiplied table",
        /// Value and precomputed gradient read as one voxel record per corner.
        VoxelRecords = "voxel-records" => "value and gradient packed in one record per voxel",
        /// The filter reads spline coefficients solved once from the samples.
        Prefilter = "prefilter" => "spline coefficients solved once from the samples",
        /// Clip planes or a crop box shorten the rays.
        Clipping = "clipping" => "clip planes and crop box shorten every ray",
        /// Scene lights (directional, point) instead of the headlight.
        Lights = "lights" => "directional and point lights, Blinn-Phong per light",
        /// Shadows through the volume's own opacity.
        Shadows = "shadows" => "light transmittance through the volume's opacity",
        /// Local ambient occlusion from the classified opacity.
        AmbientOcclusion = "ambient-occlusion" => "local ambient occlusion within a radius",
        /// Opacity modulated by a 2D transfer function over (value, gradient magnitude).
        GradientOpacity = "gradient-opacity" => "2D transfer function over value and gradient magnitude",
    }
}

impl Effect {
    /// The effect's bit in an [`Effects`] set (and in a kernel's `FX`).
    pub const fn bit(self) -> u32 {
        1 << self as u32
    }
}

/// Kernel bit: shade (evaluate gradients, light the colour).
pub const SHADE: u32 = Effect::Shading.bit();
/// Kernel bit: skip empty space with a skip grid.
pub const SKIP: u32 = Effect::EmptySpaceSkipping.bit();
/// Kernel bit: run the lighting stages ([`super::lighting`]): scene lights, shadows, ambient
/// occlusion, gradient-aware opacity. One bit for all of them: which stages run is decided
/// per packet from constants of the frame, so a new effect adds a stage, not kernels.
pub const LIT: u32 = Effect::Lights.bit();
/// Every kernel bit.
pub const KERNEL_BITS: u32 = SHADE | SKIP | LIT;

/// A set of effects.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Effects(u32);

impl Effects {
    /// The empty set.
    pub const NONE: Effects = Effects(0);

    /// Whether `e` is in the set.
    pub fn contains(self, e: Effect) -> bool {
        self.0 & e.bit() != 0
    }

    /// Adds or removes `e`.
    pub fn set(&mut self, e: Effect, on: bool) {
        if on {
            self.0 |= e.bit();
        } else {
            self.0 &= !e.bit();
        }
    }

    /// The effects in the set, in [`Effect::ALL`] order.
    pub fn iter(self) -> impl Iterator<Item = Effect> {
        Effect::ALL.into_iter().filter(move |e| self.contains(*e))
    }

    /// Their names, in [`Effect::ALL`] order.
    pub fn names(self) -> Vec<&'static str> {
        self.iter().map(Named::name).collect()
    }

    /// The kernel bits of the set ([`KERNEL_BITS`]): the `FX` of the kernel that runs it.
    pub fn kernel(self) -> u32 {
        let lit = [
            Effect::Lights,
            Effect::Shadows,
            Effect::AmbientOcclusion,
            Effect::GradientOpacity,
        ]
        .into_iter()
        .any(|e| self.contains(e));
        (self.0 & (SHADE | SKIP)) | if lit { LIT } else { 0 }
    }
}

impl FromIterator<Effect> for Effects {
    fn from_iter<I: IntoIterator<Item = Effect>>(it: I) -> Effects {
        let mut s = Effects::NONE;
        for e in it {
            s.set(e, true);
        }
        s
    }
}

impl serde::Serialize for Effects {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.names())
    }
}

/// Runs `$body` with `$fx` (a runtime kernel-bit set, [`Effects::kernel`]) as the constant
/// `$F`: one arm per combination of [`KERNEL_BITS`]. An effect that changes the inner loop adds
/// its bit to `KERNEL_BITS` and its combinations here, and nowhere else.
#[macro_export]
macro_rules! with_kernel {
    ($fx:expr, $F:ident => $body:expr) => {{
        use $crate::render::effects::{LIT, SHADE, SKIP};
        const NONE: u32 = 0;
        const BOTH: u32 = SHADE | SKIP;
        const LIT_SHADE: u32 = LIT | SHADE;
        const LIT_SKIP: u32 = LIT | SKIP;
        const LIT_BOTH: u32 = LIT | SHADE | SKIP;
        match $fx {
            NONE => $crate::kernel_arm!($F = NONE => $body),
            SHADE => $crate::kernel_arm!($F = SHADE => $body),
            SKIP => $crate::kernel_arm!($F = SKIP => $body),
            BOTH => $crate::kernel_arm!($F = BOTH => $body),
            LIT => $crate::kernel_arm!($F = LIT => $body),
            LIT_SHADE => $crate::kernel_arm!($F = LIT_SHADE => $body),
            LIT_SKIP => $crate::kernel_arm!($F = LIT_SKIP => $body),
            LIT_BOTH => $crate::kernel_arm!($F = LIT_BOTH => $body),
            other => unreachable!("kernel bits {other:#x} outside KERNEL_BITS"),
        }
    }};
}

/// One arm of [`with_kernel!`](crate::with_kernel): `$body` with `$F` the constant `$v`.
#[doc(hidden)]
#[macro_export]
macro_rules! kernel_arm {
    ($F:ident = $v:expr => $body:expr) => {{
        const $F: u32 = $v;
        $body
    }};
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effects_are_named_once_and_listed_in_table_order() {
        let all: Effects = Effect::ALL.into_iter().rev().collect();
        assert_eq!(all.names(), crate::named::names::<Effect>());
        let mut s = Effects::NONE;
        s.set(Effect::Jitter, true);
        s.set(Effect::Shading, true);
        assert_eq!(s.names(), ["shading", "jitter"]);
        assert_eq!(s.kernel(), SHADE);
        s.set(Effect::Shading, false);
        assert!(!s.contains(Effect::Shading) && s.kernel() == 0);
    }

    #[test]
    fn every_kernel_combination_has_an_arm() {
        for fx in 0..=KERNEL_BITS {
            if fx & !KERNEL_BITS == 0 {
                assert_eq!(with_kernel!(fx, F => F), fx);
            }
        }
    }
}
