//! Eight pixel rays at once: the camera rays of 8 neighbouring pixels of a row and their box
//! clip, on 8 lanes.
//!
//! Each ray's set-up is a chain of dependent divisions and a square root (the normalisation, the
//! origin's rebase, the slab clip); one ray at a time, that chain waited behind each ray's
//! mispredicted loop exit (BENCHMARKS.md §14). On 8 lanes every step is one vector operation
//! for 8 rays. Every lane does the IEEE operations of the scalar code ([`View::pixel_ray`],
//! [`clip_box`]) in the same order, so each lane is bit-identical to it: `min`/`max` are the
//! `minps`/`maxps` of the scalar code's `Vec3A`, with their operand order (the second operand
//! when the two compare equal, as `±0`, or one is NaN). Tests hold both equal, lane by lane.
//!
//! [`clip_box`]: super::ray::clip_box

use glam::Vec3;

use super::camera::{Projection, View};
use super::ray::Ray;
use crate::recon::simd::{F8, LANES};

/// 8 rays, one per lane: origins and unit directions by component.
pub struct Rays8 {
    pub origin: [F8; 3],
    pub dir: [F8; 3],
}

impl Rays8 {
    /// The ray of lane `l`.
    #[inline]
    pub fn ray(&self, l: usize) -> Ray {
        let c = |v: &[F8; 3]| Vec3::new(v[0].as_array()[l], v[1].as_array()[l], v[2].as_array()[l]);
        Ray {
            origin: c(&self.origin),
            dir: c(&self.dir),
        }
    }
}

/// `maxps(a, b)`: `a > b ? a : b` per lane (so `b` for equal lanes and NaN).
#[inline(always)]
fn maxps(a: F8, b: F8) -> F8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::_mm256_max_ps;
        // SAFETY: a register-only intrinsic; AVX2 is enabled at compile time (the `cfg` above).
        unsafe {
            wide::bytemuck::cast(_mm256_max_ps(
                wide::bytemuck::cast(a),
                wide::bytemuck::cast(b),
            ))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        let (a, b) = (a.to_array(), b.to_array());
        F8::new(std::array::from_fn(
            |l| if a[l] > b[l] { a[l] } else { b[l] },
        ))
    }
}

/// `minps(a, b)`: `a < b ? a : b` per lane (so `b` for equal lanes and NaN).
#[inline(always)]
fn minps(a: F8, b: F8) -> F8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::_mm256_min_ps;
        // SAFETY: a register-only intrinsic; AVX2 is enabled at compile time (the `cfg` above).
        unsafe {
            wide::bytemuck::cast(_mm256_min_ps(
                wide::bytemuck::cast(a),
                wide::bytemuck::cast(b),
            ))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        let (a, b) = (a.to_array(), b.to_array());
        F8::new(std::array::from_fn(
            |l| if a[l] < b[l] { a[l] } else { b[l] },
        ))
    }
}

/// The dot product of `a` with the constant `b` in the scalar order `(a₀b₀ + a₁b₁) + a₂b₂`.
#[inline(always)]
fn dot_const(a: &[F8; 3], b: Vec3) -> F8 {
    a[0] * F8::splat(b.x) + a[1] * F8::splat(b.y) + a[2] * F8::splat(b.z)
}

impl View {
    /// The rays through the centres of pixels `(x0 + l, y)`, `l = 0 … 7`: lane `l` is
    /// [`View::pixel_ray`]`(x0 + l, y)`, bit for bit (module documentation).
    #[inline]
    pub fn pixel_rays8(&self, x0: u32, y: u32) -> Rays8 {
        // ray_through(x + ½, y + ½): u = (2·sx/W − 1)·(W/H), v = 1 − 2·sy/H
        let sx = F8::new(std::array::from_fn(|l| (x0 + l as u32) as f32 + 0.5));
        let sy = y as f32 + 0.5;
        let u = (F8::splat(2.0) * sx / F8::splat(self.width) - F8::ONE) * F8::splat(self.aspect);
        let v = 1.0 - 2.0 * sy / self.height;
        // offset = right·u + up·v
        let offset: [F8; 3] =
            std::array::from_fn(|k| F8::splat(self.right[k]) * u + F8::splat(self.up[k] * v));
        let splat = |p: Vec3| [F8::splat(p.x), F8::splat(p.y), F8::splat(p.z)];
        let dir = match self.projection {
            Projection::Perspective => {
                // (forward + offset·tan_half).normalize(): w · (1 / √(w·w))
                let w: [F8; 3] = std::array::from_fn(|k| {
                    F8::splat(self.forward[k]) + offset[k] * F8::splat(self.tan_half)
                });
                let r = F8::ONE / (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
                w.map(|c| c * r)
            }
            Projection::Orthographic => splat(self.forward),
        };
        let origin = if self.rebase > 0.0 {
            // p − dir·(rebase / dir·forward), p = centre + offset·half_height
            let s = F8::splat(self.rebase) / dot_const(&dir, self.forward);
            std::array::from_fn(|k| {
                let p = F8::splat(self.center[k]) + offset[k] * F8::splat(self.half_height);
                p - dir[k] * s
            })
        } else {
            match self.projection {
                Projection::Perspective => splat(self.eye),
                Projection::Orthographic => std::array::from_fn(|k| {
                    F8::splat(self.eye[k]) + offset[k] * F8::splat(self.half_height)
                }),
            }
        };
        Rays8 { origin, dir }
    }
}

/// [`clip_box`](super::ray::clip_box) of 8 rays: `(t_near, t_far)` per lane and the bit mask of
/// the lanes that hit (lane `l` holds `clip_box(&rays.ray(l), min, max)`, bit for bit, where
/// its bit is set).
#[inline]
pub fn clip_box8(rays: &Rays8, min: Vec3, max: Vec3) -> (F8, F8, u32) {
    let finite = |v: F8| v.abs().simd_lt(F8::splat(f32::INFINITY));
    let (o, d) = (&rays.origin, &rays.dir);
    let mut ok = F8::splat(f32::from_bits(u32::MAX));
    for k in 0..3 {
        ok &= finite(o[k]) & finite(d[k]);
    }
    let (mut t_near, mut t_far) = (F8::ZERO, F8::ZERO);
    for k in 0..3 {
        let (lo, hi) = (F8::splat(min[k]), F8::splat(max[k]));
        let parallel = d[k].simd_eq(F8::ZERO);
        ok &= !(parallel & (o[k].simd_lt(lo) | o[k].simd_gt(hi)));
        let (a, b) = ((lo - o[k]) / d[k], (hi - o[k]) / d[k]);
        let enter = parallel.select(F8::splat(f32::NEG_INFINITY), minps(a, b));
        let exit = parallel.select(F8::splat(f32::INFINITY), maxps(a, b));
        // max_element / min_element: ((x ∘ y) ∘ z), the axes in order
        (t_near, t_far) = if k == 0 {
            (enter, exit)
        } else {
            (maxps(t_near, enter), minps(t_far, exit))
        };
    }
    let t_near = maxps(t_near, F8::ZERO);
    let hit = ok & t_near.simd_le(t_far);
    (t_near, t_far, hit.to_bitmask() & ((1 << LANES) - 1))
}

#[cfg(test)]
mod tests {
    use super::super::camera::Camera;
    use super::super::ray::clip_box;
    use super::*;
    use crate::render::Domain;

    /// Every lane is `pixel_ray` of its pixel, bit for bit, over random cameras, both
    /// projections, near eyes and far ones (with the rebase), odd image sizes.
    #[test]
    fn eight_rays_are_the_scalar_rays() {
        let mut r = crate::test_rng::uniform(11);
        let domain = Domain::new(Vec3::new(-1.0, -0.5, 0.0), Vec3::new(2.0, 1.5, 0.7), 0.05);
        for case in 0..400 {
            let cam = Camera {
                azimuth_deg: 360.0 * r(),
                elevation_deg: 170.0 * r() - 85.0,
                roll_deg: 40.0 * r() - 20.0,
                fov_deg: 10.0 + 80.0 * r(),
                distance: [0.3, 1.2, 2.2, 7.0][case % 4],
                projection: if case % 3 == 0 {
                    Projection::Orthographic
                } else {
                    Projection::Perspective
                },
            };
            let (w, h) = (1 + (r() * 700.0) as u32, 1 + (r() * 500.0) as u32);
            let view = cam.view(&domain, w, h);
            let (x0, y) = ((r() * w as f32) as u32, (r() * h as f32) as u32);
            let rays = view.pixel_rays8(x0, y);
            for l in 0..LANES {
                let (a, b) = (rays.ray(l), view.pixel_ray(x0 + l as u32, y));
                assert_eq!(
                    (
                        a.origin.to_array().map(f32::to_bits),
                        a.dir.to_array().map(f32::to_bits)
                    ),
                    (
                        b.origin.to_array().map(f32::to_bits),
                        b.dir.to_array().map(f32::to_bits)
                    ),
                    "case {case}, lane {l}"
                );
            }
        }
    }

    /// Every lane is `clip_box` of its ray, bit for bit, on random rays and on rays with zero,
    /// negative-zero, subnormal, infinite and NaN components and origins on the faces.
    #[test]
    fn the_eight_lane_clip_is_the_scalar_clip() {
        let mut r = crate::test_rng::uniform(12);
        let (min, max) = (Vec3::splat(-1.0), Vec3::new(1.0, 2.0, 0.5));
        let specials = [0.0, -0.0, 1e-40, -1e-40, 1.0, -1.0, f32::NAN, f32::INFINITY];
        for case in 0..20_000 {
            let mut o = [[0.0f32; 3]; LANES];
            let mut d = [[0.0f32; 3]; LANES];
            for l in 0..LANES {
                o[l] = [r(), r(), r()].map(|v| v * 6.0 - 3.0);
                d[l] = [r(), r(), r()].map(|v| v * 2.0 - 1.0);
                let s = (case + l) % 11;
                if s < 3 {
                    d[l][s] = specials[(case / 3 + l) % specials.len()];
                }
                if s == 4 {
                    o[l][(case + l) % 3] = if l % 2 == 0 {
                        max[(case + l) % 3]
                    } else {
                        -1.0
                    };
                }
                if s == 5 {
                    o[l][l % 3] = specials[(case + l) % specials.len()];
                }
                if s == 6 {
                    d[l] = [0.0, d[l][1], -0.0];
                }
            }
            let lanes = |v: &[[f32; 3]; LANES], k: usize| F8::new(std::array::from_fn(|l| v[l][k]));
            let rays = Rays8 {
                origin: [0, 1, 2].map(|k| lanes(&o, k)),
                dir: [0, 1, 2].map(|k| lanes(&d, k)),
            };
            let (t_near, t_far, hit) = clip_box8(&rays, min, max);
            for l in 0..LANES {
                let want =
                    clip_box(&rays.ray(l), min, max).map(|(a, b)| (a.to_bits(), b.to_bits()));
                let got = (hit >> l & 1 == 1).then(|| {
                    (
                        t_near.as_array()[l].to_bits(),
                        t_far.as_array()[l].to_bits(),
                    )
                });
                assert_eq!(got, want, "case {case}, lane {l}: {:?}", rays.ray(l));
            }
        }
    }
}
