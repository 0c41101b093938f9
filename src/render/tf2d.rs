//! Gradient-aware opacity: a 2D transfer function over (value, gradient magnitude).
//!
//! Kniss, Kindlmann & Hansen ("Multidimensional Transfer Functions for Interactive Volume
//! Rendering", IEEE TVCG 2002): boundaries between materials have large gradient magnitudes,
//! so a function of `(f, |∇f|)` picks out surfaces that a function of `f` alone cannot. In
//! bravais the 2D function *multiplies* the 1D one, channel by channel, straight (not
//! premultiplied) colour:
//!
//! ```text
//! rgba(f, g) = tf(f) ⊙ T(f, g),   g = |∇f|·h_cc
//! ```
//!
//! with `g` the change of the normalised value across one CC-equivalent spacing, so a table
//! reads the same on CC, BCC and FCC volumes of equal sample count. `T` is a table of
//! `w × h` RGBA nodes over `f ∈ [0, 1]` (columns) and `g ∈ [g_lo, g_hi]` (rows, the first at
//! `g_lo`), interpolated bilinearly and clamped outside. A scene gives it as an image (a PNG,
//! bottom row `g_lo`), as boxes painted into a table, or as a ramp in `g` alone (opacity from 0
//! at `g_lo` to 1 at `g_hi`: a `1 × 2`… table, exactly linear in `g`). The opacity is then
//! corrected for the step as any other ([`super::integrate::OpacityCorrection`]).

use crate::recon::simd::F8;

/// A 2D transfer-function table (module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct Tf2d {
    /// Columns (values) and rows (gradient magnitudes), at least 2 each.
    pub width: usize,
    pub height: usize,
    /// Gradient magnitudes of the first and last row.
    pub g_lo: f32,
    pub g_hi: f32,
    /// Straight linear RGBA, row-major from the `g_lo` row.
    pub rgba: Vec<[f32; 4]>,
}

/// A box of a 2D transfer function: values `value[0]..value[1]`, gradient magnitudes
/// `gradient[0]..gradient[1]`, colour `rgba`; later boxes paint over earlier ones.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Box2d {
    pub value: [f32; 2],
    pub gradient: [f32; 2],
    pub rgba: [f32; 4],
}

/// Nodes per side of a table painted from boxes.
pub const BOX_TABLE: usize = 256;

impl Tf2d {
    /// Opacity `0` at `g ≤ g_lo` rising linearly to `1` at `g ≥ g_hi`, white, at every value.
    pub fn ramp(g_lo: f32, g_hi: f32) -> Result<Tf2d, String> {
        if !(g_lo.is_finite() && g_hi.is_finite() && g_lo >= 0.0 && g_hi > g_lo) {
            return Err(format!(
                "gradient ramp [{g_lo}, {g_hi}] must have 0 ≤ low < high (gradient magnitude per CC-equivalent spacing)"
            ));
        }
        let (off, on) = ([1.0, 1.0, 1.0, 0.0], [1.0; 4]);
        Ok(Tf2d {
            width: 2,
            height: 2,
            g_lo,
            g_hi,
            rgba: vec![off, off, on, on],
        })
    }

    /// Boxes painted, in order, into a [`BOX_TABLE`]² table over `g ∈ [0, g_max]`, `g_max` the
    /// largest finite box bound (nodes outside every box are transparent black).
    pub fn boxes(boxes: &[Box2d]) -> Result<Tf2d, String> {
        if boxes.is_empty() {
            return Err("transfer.boxes: no boxes".into());
        }
        for (i, b) in boxes.iter().enumerate() {
            let ok = b.value[0] < b.value[1]
                && b.gradient[0] < b.gradient[1]
                && b.gradient[0] >= 0.0
                && b.value.iter().chain(&b.rgba).all(|x| x.is_finite())
                && b.rgba.iter().all(|c| (0.0..=1.0).contains(c));
            if !ok {
                return Err(format!(
                    "transfer.boxes[{i}]: value and gradient must be increasing ranges (gradient ≥ 0) and rgba within 0..1, got value {:?}, gradient {:?}, rgba {:?}",
                    b.value, b.gradient, b.rgba
                ));
            }
        }
        let g_max = boxes
            .iter()
            .flat_map(|b| b.gradient)
            .filter(|g| g.is_finite())
            .fold(0.0f32, f32::max)
            .max(1e-6);
        let n = BOX_TABLE;
        let mut rgba = vec![[0.0f32; 4]; n * n];
        for (r, row) in rgba.chunks_mut(n).enumerate() {
            let g = g_max * r as f32 / (n - 1) as f32;
            for (c, px) in row.iter_mut().enumerate() {
                let v = c as f32 / (n - 1) as f32;
                for b in boxes {
                    if (b.value[0]..=b.value[1]).contains(&v)
                        && (b.gradient[0]..=b.gradient[1]).contains(&g)
                    {
                        *px = b.rgba;
                    }
                }
            }
        }
        Ok(Tf2d {
            width: n,
            height: n,
            g_lo: 0.0,
            g_hi: g_max,
            rgba,
        })
    }

    /// A table from an image of `width × height` 8-bit sRGB RGBA pixels, top row first (colour
    /// decoded to linear, alpha as stored): columns are values 0..1, rows from the bottom
    /// gradient magnitudes `0..g_max`.
    pub fn image(
        width: usize,
        height: usize,
        pixels: &[[u8; 4]],
        g_max: f32,
    ) -> Result<Tf2d, String> {
        if !(g_max.is_finite() && g_max > 0.0) {
            return Err(format!(
                "transfer.image_gradient_max: {g_max} must be positive"
            ));
        }
        if width < 2 || height < 2 || pixels.len() != width * height {
            return Err(format!(
                "a 2D transfer function image needs at least 2×2 pixels, got {width}×{height}"
            ));
        }
        let lin = |c: u8| {
            let s = c as f32 / 255.0;
            if s <= 0.04045 {
                s / 12.92
            } else {
                ((s + 0.055) / 1.055).powf(2.4)
            }
        };
        let rgba = (0..height)
            .rev()
            .flat_map(|y| &pixels[y * width..(y + 1) * width])
            .map(|p| [lin(p[0]), lin(p[1]), lin(p[2]), p[3] as f32 / 255.0])
            .collect();
        Ok(Tf2d {
            width,
            height,
            g_lo: 0.0,
            g_hi: g_max,
            rgba,
        })
    }

    /// `T(f, g)`, bilinear, clamped.
    #[inline]
    pub fn eval(&self, f: f32, g: f32) -> [f32; 4] {
        let x = (f.clamp(0.0, 1.0) * (self.width - 1) as f32).min((self.width - 1) as f32);
        let y =
            ((g - self.g_lo) / (self.g_hi - self.g_lo)).clamp(0.0, 1.0) * (self.height - 1) as f32;
        let (x, y) = (
            if x.is_nan() { 0.0 } else { x },
            if y.is_nan() { 0.0 } else { y },
        );
        let (c, r) = (
            (x as usize).min(self.width - 2),
            (y as usize).min(self.height - 2),
        );
        let (u, v) = (x - c as f32, y - r as f32);
        let at = |r: usize, c: usize| self.rgba[r * self.width + c];
        let (a, b, cc, d) = (at(r, c), at(r, c + 1), at(r + 1, c), at(r + 1, c + 1));
        std::array::from_fn(|k| {
            let lo = a[k] + (b[k] - a[k]) * u;
            let hi = cc[k] + (d[k] - cc[k]) * u;
            lo + (hi - lo) * v
        })
    }

    /// [`Tf2d::eval`] on 8 lanes (lane by lane), as `[r, g, b, a]`.
    #[inline]
    pub fn eval8(&self, f: F8, g: F8) -> [F8; 4] {
        let (f, g) = (f.to_array(), g.to_array());
        let t: [[f32; 4]; 8] = std::array::from_fn(|l| self.eval(f[l], g[l]));
        std::array::from_fn(|k| F8::new(std::array::from_fn(|l| t[l][k])))
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        16 * self.rgba.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ramp_is_linear_in_the_gradient_and_constant_in_the_value() {
        let t = Tf2d::ramp(0.1, 0.3).unwrap();
        for f in [0.0, 0.4, 1.0] {
            assert_eq!(t.eval(f, 0.0)[3], 0.0);
            assert!((t.eval(f, 0.2)[3] - 0.5).abs() < 1e-6);
            assert_eq!(t.eval(f, 5.0)[3], 1.0);
            assert_eq!(t.eval(f, 0.2)[..3], [1.0; 3]);
        }
        assert!(Tf2d::ramp(0.3, 0.1).is_err());
    }

    #[test]
    fn boxes_paint_in_order_and_leave_the_rest_transparent() {
        let t = Tf2d::boxes(&[
            Box2d {
                value: [0.2, 0.6],
                gradient: [0.0, 0.5],
                rgba: [1.0, 0.0, 0.0, 0.5],
            },
            Box2d {
                value: [0.4, 0.8],
                gradient: [0.25, 1.0],
                rgba: [0.0, 0.0, 1.0, 1.0],
            },
        ])
        .unwrap();
        assert_eq!(t.eval(0.3, 0.1), [1.0, 0.0, 0.0, 0.5]);
        assert_eq!(t.eval(0.7, 0.5), [0.0, 0.0, 1.0, 1.0]);
        assert_eq!(t.eval(0.1, 0.1)[3], 0.0);
        assert_eq!(t.eval(0.9, 0.1)[3], 0.0);
        let e = t.eval8(F8::splat(0.3), F8::splat(0.1));
        assert_eq!(e[3].as_array()[5], 0.5);
    }
}
