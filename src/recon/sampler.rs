//! What the renderer samples (RECONSTRUCTION.md §5.3): a [`Field`] (a filter's value and its own
//! derivative, scalar and 8-lane) and a [`Sampler`] (a field plus the scene's gradient method).
//!
//! * [`FilterGradient`] — the filter's analytic derivative;
//! * [`CentralDifferences`] — central differences of the *reconstructed* field at
//!   `p ± δ e_k` with `δ` the CC-equivalent spacing (6 extra reconstructions);
//! * [`Precomputed`] — a gradient estimated on the lattice itself (CC central differences, BCC
//!   8-neighbour, FCC 12-neighbour, §5.2) and reconstructed with the same filter.

use glam::Vec3;

use super::simd::{self, F8, P8};

/// A reconstructed scalar field.
pub trait Field: Sync {
    /// Value at world point `p`.
    fn value(&self, p: Vec3) -> f32;
    /// Value and the filter's analytic gradient at `p` (zero for nearest neighbour).
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3);
    /// Values at 8 points (SIMD kernels override the lane-by-lane default).
    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        simd::lanewise(p, |q| self.value(q))
    }
    /// Values and analytic gradients at 8 points.
    #[inline]
    fn value_gradient8(&self, p: &P8) -> (F8, P8) {
        let r = p.points().map(|q| self.value_gradient(q));
        (F8::new(r.map(|v| v.0)), P8::from_points(&r.map(|v| v.1)))
    }
}

/// What the renderer samples: a value, and a gradient by whichever method the scene chose.
pub trait Sampler: Sync {
    /// Value at `p`.
    fn value(&self, p: Vec3) -> f32;
    /// Gradient at `p`.
    fn gradient(&self, p: Vec3) -> Vec3;
    /// Values at 8 points.
    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        simd::lanewise(p, |q| self.value(q))
    }
    /// Gradients at 8 points.
    #[inline]
    fn gradient8(&self, p: &P8) -> P8 {
        simd::lanewise3(p, |q| self.gradient(q))
    }
    /// Whether [`Sampler::value_gradient8`] shares its loads between the value and the gradient
    /// (voxel records): an integrator that may shade then asks for both at once, and leaves
    /// the compiler to drop the gradient's arithmetic where the packet turns out transparent.
    const FUSED: bool = false;
    /// Values and gradients at 8 points (equal to [`Sampler::value8`] and
    /// [`Sampler::gradient8`]).
    #[inline]
    fn value_gradient8(&self, p: &P8) -> (F8, P8) {
        (self.value8(p), self.gradient8(p))
    }
}

/// The `value` and `value8` of a [`Sampler`] whose values are those of its field `self.$f`.
macro_rules! value_from {
    ($f:tt) => {
        #[inline]
        fn value(&self, p: Vec3) -> f32 {
            self.$f.value(p)
        }
        #[inline]
        fn value8(&self, p: &P8) -> F8 {
            self.$f.value8(p)
        }
    };
}

/// A field whose gradient is the filter's analytic derivative.
pub struct FilterGradient<F>(pub F);

impl<F: Field> Sampler for FilterGradient<F> {
    value_from!(0);
    #[inline]
    fn gradient(&self, p: Vec3) -> Vec3 {
        self.0.value_gradient(p).1
    }
    #[inline]
    fn gradient8(&self, p: &P8) -> P8 {
        self.0.value_gradient8(p).1
    }
}

/// A field whose gradient is the central difference of the reconstruction:
/// `g_k = (f(p + δe_k) − f(p − δe_k)) / 2δ`.
pub struct CentralDifferences<F> {
    pub field: F,
    pub delta: f32,
}

impl<F: Field> Sampler for CentralDifferences<F> {
    value_from!(field);
    #[inline]
    fn gradient(&self, p: Vec3) -> Vec3 {
        let d = self.delta;
        let f = |q: Vec3| self.field.value(q);
        Vec3::new(
            f(p + Vec3::X * d) - f(p - Vec3::X * d),
            f(p + Vec3::Y * d) - f(p - Vec3::Y * d),
            f(p + Vec3::Z * d) - f(p - Vec3::Z * d),
        ) / (2.0 * d)
    }
    #[inline]
    fn gradient8(&self, p: &P8) -> P8 {
        let d = F8::splat(self.delta);
        let f = |q: P8| self.field.value8(&q);
        // The same operation order as the scalar path: (f(+) − f(−)) / 2δ.
        let two_d = F8::splat(2.0 * self.delta);
        P8 {
            x: (f(P8 { x: p.x + d, ..*p }) - f(P8 { x: p.x - d, ..*p })) / two_d,
            y: (f(P8 { y: p.y + d, ..*p }) - f(P8 { y: p.y - d, ..*p })) / two_d,
            z: (f(P8 { z: p.z + d, ..*p }) - f(P8 { z: p.z - d, ..*p })) / two_d,
        }
    }
}

/// A field whose gradient components are three further fields: a gradient precomputed on the
/// lattice and reconstructed with the same filter as the value.
pub struct Precomputed<F> {
    pub value: F,
    pub components: [F; 3],
}

impl<F: Field> Sampler for Precomputed<F> {
    value_from!(value);
    #[inline]
    fn gradient(&self, p: Vec3) -> Vec3 {
        Vec3::new(
            self.components[0].value(p),
            self.components[1].value(p),
            self.components[2].value(p),
        )
    }
    #[inline]
    fn gradient8(&self, p: &P8) -> P8 {
        P8 {
            x: self.components[0].value8(p),
            y: self.components[1].value8(p),
            z: self.components[2].value8(p),
        }
    }
}

/// [`Sampler`] without its associated constant, so that it can be called through a vtable.
/// Its methods are [`Sampler`]'s, renamed so that the two traits never make a call ambiguous.
pub trait DynSampler: Sync {
    fn dyn_value(&self, p: Vec3) -> f32;
    fn dyn_gradient(&self, p: Vec3) -> Vec3;
    fn dyn_value8(&self, p: &P8) -> F8;
    fn dyn_gradient8(&self, p: &P8) -> P8;
    fn dyn_value_gradient8(&self, p: &P8) -> (F8, P8);
}

impl<S: Sampler> DynSampler for S {
    fn dyn_value(&self, p: Vec3) -> f32 {
        self.value(p)
    }
    fn dyn_gradient(&self, p: Vec3) -> Vec3 {
        self.gradient(p)
    }
    fn dyn_value8(&self, p: &P8) -> F8 {
        self.value8(p)
    }
    fn dyn_gradient8(&self, p: &P8) -> P8 {
        self.gradient8(p)
    }
    fn dyn_value_gradient8(&self, p: &P8) -> (F8, P8) {
        self.value_gradient8(p)
    }
}

/// A sampler behind a vtable: one indirect call per sample or per packet of 8.
///
/// Every renderer, probe and study loop is generic over its sampler, and each sampler type
/// compiles each of them again (the renderer once per mode and effect set). For the filters
/// whose packet costs hundreds of nanoseconds (the prefiltered splines: 27 to 64 coefficient
/// loads per lane), `recon::dispatch` hands this one type over instead, so that twelve
/// combinations of filter and gradient method share one copy of every loop: the indirect call
/// costs a few nanoseconds per packet (BENCHMARKS.md, "Erased samplers"), while twelve more
/// renderers would double the library's build time.
pub struct Erased<'a>(pub &'a dyn DynSampler);

impl Sampler for Erased<'_> {
    #[inline]
    fn value(&self, p: Vec3) -> f32 {
        self.0.dyn_value(p)
    }
    #[inline]
    fn gradient(&self, p: Vec3) -> Vec3 {
        self.0.dyn_gradient(p)
    }
    #[inline]
    fn value8(&self, p: &P8) -> F8 {
        self.0.dyn_value8(p)
    }
    #[inline]
    fn gradient8(&self, p: &P8) -> P8 {
        self.0.dyn_gradient8(p)
    }
    #[inline]
    fn value_gradient8(&self, p: &P8) -> (F8, P8) {
        self.0.dyn_value_gradient8(p)
    }
}
