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
