//! Blinn–Phong headlight shading.
//!
//! The light sits at the camera, so the light and view directions coincide: `L = V = −dir`
//! (toward the eye along the ray), and the half vector `H = normalize(L + V) = L`. With the
//! surface normal taken from the field gradient,
//!
//! ```text
//! n = −∇f / |∇f|      (points out of high values, i.e. out of the "object")
//! n ← n · sign(n·V)   (two-sided: flipped toward the viewer, so n·V ≥ 0)
//! c = k_a·base + k_d·max(0, n·L)·base + k_s·max(0, n·H)^shininess · (1, 1, 1)
//! ```
//!
//! Because of the flip and `L = V = H`, `max(0, n·L) = |∇f·V| / |∇f|`. Where the gradient vanishes
//! (or is not finite) there is no normal; the sample is then lit as if facing the light without
//! highlight, `c = (k_a + k_d)·base`, so flat regions keep their unshaded colour.

use glam::Vec3;

use std::ops::Mul;

use wide::f64x4 as F4d;

use crate::recon::simd::{F8, P8};

crate::named_enum! {
    /// The shading model a scene names (`lighting.shading`, `--shading`).
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Shading("shading") {
        /// No lighting: the transfer function's (or the isosurface's) colour as it is.
        None = "none" => "unlit colours",
        /// Blinn–Phong headlight ([`Phong`]).
        Phong = "phong" | "blinn-phong" => "Blinn-Phong headlight (gradients evaluated)",
    }
}

/// Blinn–Phong coefficients for a headlight (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Phong {
    /// Ambient weight `k_a`.
    pub ambient: f32,
    /// Diffuse weight `k_d`.
    pub diffuse: f32,
    /// Specular weight `k_s` (white highlight).
    pub specular: f32,
    /// Specular exponent.
    pub shininess: f32,
}

impl Default for Phong {
    /// `k_a = 0.15, k_d = 0.75, k_s = 0.25, shininess = 32`: what a scene's `[lighting]` gets for
    /// each key it leaves out, and what the viewer lights with when it turns shading on.
    fn default() -> Self {
        Phong {
            ambient: 0.15,
            diffuse: 0.75,
            specular: 0.25,
            shininess: 32.0,
        }
    }
}

impl Phong {
    /// The shaded colour of `base` at a point with field gradient `gradient`, seen along a ray
    /// whose unit vector toward the eye is `to_eye`.
    #[inline]
    pub fn headlight(&self, base: Vec3, gradient: Vec3, to_eye: Vec3) -> Vec3 {
        let len = gradient.length();
        if !(len > 0.0 && len.is_finite()) {
            return base * (self.ambient + self.diffuse);
        }
        // n = −∇f/|∇f| flipped toward the viewer: n·L = |∇f·V|/|∇f|.
        let n_dot_l = (gradient.dot(to_eye) / len).abs().min(1.0);
        base * (self.ambient + self.diffuse * n_dot_l)
            + Vec3::splat(self.specular * self.power().pow(n_dot_l))
    }

    /// How `x^shininess` is evaluated for these coefficients (see [`SpecularPower`]).
    #[inline]
    pub fn power(&self) -> SpecularPower {
        SpecularPower::of(self.shininess)
    }

    /// [`Phong::headlight`] on 8 lanes, with the same [`SpecularPower`] (bit-identical to it for
    /// an integer shininess; otherwise `wide`'s `pow`, within a few ulp of `powf`).
    #[inline]
    pub fn headlight8(&self, base: [F8; 3], g: &P8, to_eye: Vec3) -> [F8; 3] {
        let [lit, spec] = self.light8(g, to_eye);
        base.map(|b| b * lit + spec)
    }

    /// The diffuse factor `lit` and specular term `spec` of [`Phong::headlight8`]
    /// (`colour = base·lit + spec`).
    #[inline(always)]
    fn light8(&self, g: &P8, to_eye: Vec3) -> [F8; 2] {
        let len = (g.x * g.x + g.y * g.y + g.z * g.z).sqrt();
        let dot = g.x * F8::splat(to_eye.x) + g.y * F8::splat(to_eye.y) + g.z * F8::splat(to_eye.z);
        let n_dot_l = (dot / len).abs().min(F8::ONE);
        let degenerate = !(len.simd_gt(F8::ZERO) & len.is_finite());
        let n_dot_l = degenerate.select(F8::ZERO, n_dot_l);
        let spec = F8::splat(self.specular) * self.power().pow8(n_dot_l);
        let spec = degenerate.select(F8::ZERO, spec);
        let lit = degenerate.select(
            F8::splat(self.ambient + self.diffuse),
            F8::splat(self.ambient) + F8::splat(self.diffuse) * n_dot_l,
        );
        [lit, spec]
    }

    /// [`Phong::headlight8`] of a premultiplied colour `a·base` with opacity `a`: the lit colour
    /// times `a`, `(a·base)·lit + a·spec` (equal in exact arithmetic; the specular highlight is
    /// white, so it is weighted by the opacity alone).
    ///
    /// Inlined into the DVR loop: called for most packets, where its coefficients and the
    /// choice of [`SpecularPower`] are loop-invariant (a call passed its 3 colours and 3
    /// gradient components through memory and re-derived the power at every packet).
    #[inline(always)]
    pub fn headlight8_premultiplied(
        &self,
        premult: [F8; 3],
        alpha: F8,
        g: &P8,
        to_eye: Vec3,
    ) -> [F8; 3] {
        let [lit, spec] = self.light8(g, to_eye);
        let spec = alpha * spec;
        premult.map(|b| b * lit + spec)
    }
}

/// How the specular power `x^n` (`x = max(0, n·H) ∈ [0, 1]`, `n` the shininess) is evaluated,
/// chosen from `n` alone: a few scalar comparisons per call on the scene's constant shininess,
/// so the branch to either form is always predicted.
///
/// An integer exponent `n ≤` [`SpecularPower::MAX_INTEGER`] — the usual case: the default 32,
/// the bundled scenes' 24 — is computed by binary exponentiation: with `n = Σ_i b_i 2^i`,
///
/// ```text
/// x^n = Π_{i : b_i = 1} x^(2^i),   x^(2^(i+1)) = (x^(2^i))²
/// ```
///
/// i.e. `⌊log₂ n⌋` squarings and one product per further set bit (`x²⁴ = x⁸·x¹⁶`: four
/// squarings and one product), instead of a logarithm, an exponential and their range
/// reductions. The chain runs in `f64`: the result is a product of `n` copies of `x` whose
/// roundings, each counted once per factor it feeds, number at most `n − 1`, so its relative
/// error is below `(n − 1)·2⁻⁵³` (Higham's `γ_{n−1}` for a product of `n` numbers; below
/// `1.5·10⁻¹⁴` for `n ≤ 128`), and the one rounding to `f32` at the end makes the result the
/// correctly rounded `x^n` but in near-ties — within an ulp of `powf` (in `f32` each squaring
/// would double the error so far: 9 ulp from `powf` seen for `n = 16`). Subnormal results are
/// off by at most one subnormal step. The scalar and the 8-lane form do the same IEEE
/// operations in the same order, so they are bit-identical. Other exponents use `powf` (scalar)
/// and `wide`'s `powf_simd` (8 lanes, within a few ulp of `powf`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpecularPower {
    /// `x^n` by binary exponentiation.
    Integer(u32),
    /// `x^n` through `powf`.
    Real(f32),
}

impl SpecularPower {
    /// Largest shininess computed by binary exponentiation.
    pub const MAX_INTEGER: u32 = 128;

    /// The evaluation for shininess `n`.
    #[inline]
    pub fn of(n: f32) -> SpecularPower {
        if n >= 0.0 && n <= Self::MAX_INTEGER as f32 && n.fract() == 0.0 {
            SpecularPower::Integer(n as u32)
        } else {
            SpecularPower::Real(n)
        }
    }

    /// `x^n`.
    #[inline]
    pub fn pow(self, x: f32) -> f32 {
        match self {
            SpecularPower::Integer(n) => binary_pow(x as f64, n, 1.0) as f32,
            SpecularPower::Real(n) => x.powf(n),
        }
    }

    /// `x^n` on 8 lanes.
    #[inline(always)]
    pub fn pow8(self, x: F8) -> F8 {
        match self {
            SpecularPower::Integer(n) => {
                let (x, one) = (Halves(widen(x)), Halves([F4d::ONE; 2]));
                // The default and the bundled scenes' exponents with the constant in place:
                // their chains unrolled, no loop (the same products in the same order).
                let r = match n {
                    24 => binary_pow(x, 24, one),
                    32 => binary_pow(x, 32, one),
                    _ => binary_pow(x, n, one),
                };
                narrow(r.0)
            }
            SpecularPower::Real(n) => x.powf_simd(F8::splat(n)),
        }
    }
}

/// `x^n` by binary exponentiation (see [`SpecularPower`]): the squarings `x^(2^i)` in order,
/// multiplied into the result at each set bit `b_i` of `n`, from the lowest (the first set bit
/// starts the result, so no multiplication by 1). `x⁰ = one`, as `powf`.
///
/// Written as two loops without an optional result (the squarings below the lowest set bit,
/// then the rest), so that the 8-lane form, both `f64` halves in one loop ([`Halves`]), runs
/// one short loop of predictable branches per packet: the same products in the same order.
#[inline(always)]
fn binary_pow<T: Copy + Mul<Output = T>>(x: T, mut n: u32, one: T) -> T {
    if n == 0 {
        return one;
    }
    let mut square = x;
    while n & 1 == 0 {
        square = square * square;
        n >>= 1;
    }
    let mut result = square;
    loop {
        n >>= 1;
        if n == 0 {
            return result;
        }
        square = square * square;
        if n & 1 == 1 {
            result = result * square;
        }
    }
}

/// Lanes 0–3 and 4–7 as `f64`, multiplied half by half: one [`binary_pow`] loop for all 8.
#[derive(Clone, Copy)]
struct Halves([F4d; 2]);

impl Mul for Halves {
    type Output = Halves;
    #[inline(always)]
    fn mul(self, o: Halves) -> Halves {
        Halves([self.0[0] * o.0[0], self.0[1] * o.0[1]])
    }
}

/// The 8 lanes as `f64`, lanes 0–3 and 4–7 (exact).
#[inline(always)]
fn widen(x: F8) -> [F4d; 2] {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    {
        use std::arch::x86_64::*;
        // SAFETY: register-only intrinsics; AVX is enabled at compile time (the `cfg` above).
        unsafe {
            let m: __m256 = wide::bytemuck::cast(x);
            [
                wide::bytemuck::cast(_mm256_cvtps_pd(_mm256_castps256_ps128(m))),
                wide::bytemuck::cast(_mm256_cvtps_pd(_mm256_extractf128_ps::<1>(m))),
            ]
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
    {
        let a = x.to_array().map(|v| v as f64);
        [
            F4d::new([a[0], a[1], a[2], a[3]]),
            F4d::new([a[4], a[5], a[6], a[7]]),
        ]
    }
}

/// [`widen`] undone: each lane rounded to the nearest `f32` (as `as f32`).
#[inline(always)]
fn narrow([lo, hi]: [F4d; 2]) -> F8 {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    {
        use std::arch::x86_64::*;
        // SAFETY: register-only intrinsics; AVX is enabled at compile time (the `cfg` above).
        unsafe {
            let (lo, hi) = (
                _mm256_cvtpd_ps(wide::bytemuck::cast(lo)),
                _mm256_cvtpd_ps(wide::bytemuck::cast(hi)),
            );
            wide::bytemuck::cast(_mm256_set_m128(hi, lo))
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
    {
        let (lo, hi) = (lo.to_array(), hi.to_array());
        F8::new(std::array::from_fn(|l| {
            (if l < 4 { lo[l] } else { hi[l - 4] }) as f32
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: Phong = Phong {
        ambient: 0.2,
        diffuse: 0.5,
        specular: 0.3,
        shininess: 8.0,
    };

    #[test]
    fn facing_the_light_gives_full_diffuse_and_highlight() {
        let base = Vec3::new(0.5, 0.25, 1.0);
        let c = P.headlight(base, Vec3::new(0.0, 0.0, -3.0), Vec3::Z);
        assert!((c - (base * 0.7 + Vec3::splat(0.3))).abs().max_element() < 1e-6);
        // Two-sided: the opposite gradient gives the same colour.
        let c2 = P.headlight(base, Vec3::new(0.0, 0.0, 3.0), Vec3::Z);
        assert_eq!(c, c2);
    }

    #[test]
    fn oblique_and_degenerate_normals() {
        let base = Vec3::ONE;
        // 60° between n and L: n·L = 0.5.
        let g = Vec3::new(3f32.sqrt() / 2.0, 0.0, 0.5);
        let c = P.headlight(base, g, Vec3::Z);
        let e = 0.2 + 0.5 * 0.5 + 0.3 * 0.5f32.powi(8);
        assert!((c - Vec3::splat(e)).abs().max_element() < 1e-6);
        // Grazing: only ambient.
        let c = P.headlight(base, Vec3::X, Vec3::Z);
        assert!((c - Vec3::splat(0.2)).abs().max_element() < 1e-6);
        // No gradient: ambient + diffuse, no highlight, no NaN.
        assert_eq!(P.headlight(base, Vec3::ZERO, Vec3::Z), Vec3::splat(0.7));
        assert_eq!(P.headlight(base, Vec3::NAN, Vec3::Z), Vec3::splat(0.7));
    }

    /// `[0, 1]`: a fine grid, values near 0 and 1, and the clamped extremes.
    fn cosines() -> Vec<f32> {
        let mut v: Vec<f32> = (0..=20_000).map(|i| i as f32 / 20_000.0).collect();
        v.extend((0..60).map(|i| 10f32.powf(-6.0 + i as f32 * 0.1)));
        v.extend([1.0f32.next_down(), 1.0 - 1e-6, f32::MIN_POSITIVE]);
        v
    }

    #[test]
    fn integer_shininess_is_binary_exponentiation_within_its_error_bound() {
        assert_eq!(SpecularPower::of(24.0), SpecularPower::Integer(24));
        assert_eq!(SpecularPower::of(0.0), SpecularPower::Integer(0));
        assert_eq!(SpecularPower::of(128.0), SpecularPower::Integer(128));
        assert_eq!(SpecularPower::of(129.0), SpecularPower::Real(129.0));
        assert_eq!(SpecularPower::of(7.5), SpecularPower::Real(7.5));
        let x = cosines();
        for n in 0..=SpecularPower::MAX_INTEGER {
            let p = SpecularPower::of(n as f32);
            for chunk in x.chunks(8) {
                let mut lanes = [0.5f32; 8];
                lanes[..chunk.len()].copy_from_slice(chunk);
                let packet = p.pow8(F8::new(lanes)).to_array();
                for (l, &x) in chunk.iter().enumerate() {
                    let y = p.pow(x);
                    assert_eq!(packet[l].to_bits(), y.to_bits(), "{x}^{n}: 8 lanes");
                    let exact = (x as f64).powi(n as i32);
                    if exact >= f32::MIN_POSITIVE as f64 {
                        // half an ulp of rounding to f32, plus the f64 chain's γ_{n−1}
                        let rel = (y as f64 - exact).abs() / exact;
                        assert!(
                            rel <= 0.5 * f32::EPSILON as f64 * (1.0 + 1e-6),
                            "{x}^{n}: {rel}"
                        );
                        let ulps = (y.to_bits() as i64 - x.powf(n as f32).to_bits() as i64).abs();
                        assert!(ulps <= 1, "{x}^{n}: {ulps} ulp from powf");
                    } else {
                        // subnormal or zero: one step of the subnormal spacing 2⁻¹⁴⁹
                        assert!((y as f64 - exact).abs() <= 2f64.powi(-149), "{x}^{n} = {y}");
                    }
                }
            }
        }
    }

    #[test]
    fn packet_headlight_is_the_scalar_one() {
        let to_eye = Vec3::new(0.3, -0.4, 0.866).normalize();
        for phong in [
            P,
            Phong::default(),
            Phong {
                shininess: 7.5,
                ..P
            },
        ] {
            let g = P8 {
                x: F8::new([1.0, 0.0, -2.0, 0.3, 0.0, 5.0, f32::NAN, 0.1]),
                y: F8::new([0.0, 0.0, 1.0, -0.7, 2.0, 5.0, 0.0, 0.2]),
                z: F8::new([0.0, 0.0, 0.5, 0.2, -1.0, -5.0, 1.0, 0.9]),
            };
            let base = [F8::splat(0.9), F8::splat(0.5), F8::splat(0.2)];
            let c = phong.headlight8(base, &g, to_eye);
            for l in 0..8 {
                let s = phong.headlight(Vec3::new(0.9, 0.5, 0.2), g.lane(l), to_eye);
                for (ch, e) in c.iter().zip(s.to_array()) {
                    let d = (ch.to_array()[l] - e).abs();
                    assert!(d <= 4.0 * f32::EPSILON, "{phong:?} lane {l}: {d}");
                }
            }
        }
    }
}
