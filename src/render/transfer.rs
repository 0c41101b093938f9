//! The 1D transfer function: scalar value → linear RGBA.
//!
//! Piecewise linear through control points `(v_i, c_i)` sorted by value:
//! for `v_i ≤ v < v_{i+1}`, `tf(v) = c_i + (v − v_i)/(v_{i+1} − v_i) · (c_{i+1} − c_i)`;
//! below the first point `tf(v) = c_0`, above the last `tf(v) = c_{n−1}` (clamped). Two points at
//! the same value make a step; the function is right-continuous there (the later point wins).
//!
//! The alpha channel is the opacity of a slab of thickness equal to the scene's opacity unit
//! (see [`super::integrate::OpacityCorrection`]), not of one ray step.

use glam::Vec4;

use crate::recon::simd::F8;
use thiserror::Error;

/// One control point: at `value` the colour is `rgba` (linear, straight — not premultiplied).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ControlPoint {
    pub value: f32,
    pub rgba: [f32; 4],
}

/// Why a set of control points is not a transfer function.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TfError {
    #[error("transfer function has no control points (give at least one)")]
    Empty,
    #[error("transfer function control point {index} has a non-finite value or colour")]
    NonFinite { index: usize },
    #[error(
        "transfer function control point {index} has a colour component {component} outside [0, 1]"
    )]
    OutOfRange { index: usize, component: f32 },
    #[error(
        "transfer function control points are not sorted by value: point {index} ({value}) comes after {previous}"
    )]
    Unsorted {
        index: usize,
        value: f32,
        previous: f32,
    },
}

/// A validated piecewise-linear transfer function (see the module documentation).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TransferFunction {
    pub points: Vec<ControlPoint>,
}

impl TransferFunction {
    /// Builds a transfer function, rejecting an empty list, non-finite numbers, colour or alpha
    /// outside `[0, 1]`, and values that decrease.
    pub fn new(points: Vec<ControlPoint>) -> Result<Self, TfError> {
        let tf = TransferFunction { points };
        tf.validate()?;
        Ok(tf)
    }

    /// Checks the invariants of [`TransferFunction::new`] (the field is public, so a value built
    /// by hand can be checked before rendering).
    pub fn validate(&self) -> Result<(), TfError> {
        if self.points.is_empty() {
            return Err(TfError::Empty);
        }
        for (index, p) in self.points.iter().enumerate() {
            if !p.value.is_finite() || p.rgba.iter().any(|c| !c.is_finite()) {
                return Err(TfError::NonFinite { index });
            }
            if let Some(&component) = p.rgba.iter().find(|c| !(0.0..=1.0).contains(*c)) {
                return Err(TfError::OutOfRange { index, component });
            }
            if index > 0 && p.value < self.points[index - 1].value {
                return Err(TfError::Unsorted {
                    index,
                    value: p.value,
                    previous: self.points[index - 1].value,
                });
            }
        }
        Ok(())
    }

    /// A grey ramp: transparent black at `lo` to opaque white at `hi`, i.e. `rgba = (s, s, s, s)`
    /// with `s = clamp((v − lo)/(hi − lo), 0, 1)`. `ramp(0, 1)` is the identity on `[0, 1]`.
    pub fn ramp(lo: f32, hi: f32) -> Result<Self, TfError> {
        TransferFunction::new(vec![
            ControlPoint {
                value: lo,
                rgba: [0.0; 4],
            },
            ControlPoint {
                value: hi,
                rgba: [1.0; 4],
            },
        ])
    }

    /// A constant colour for every value.
    pub fn constant(rgba: [f32; 4]) -> Result<Self, TfError> {
        TransferFunction::new(vec![ControlPoint { value: 0.0, rgba }])
    }

    /// `tf(v)` as linear straight RGBA. A NaN value maps to the first point; an empty (invalid)
    /// function to transparent black.
    #[inline]
    pub fn eval(&self, v: f32) -> [f32; 4] {
        self.eval_vec(v).to_array()
    }

    /// `tf(v)` as a [`Vec4`] (see [`TransferFunction::eval`]).
    #[inline]
    pub fn eval_vec(&self, v: f32) -> Vec4 {
        let pts = &self.points;
        // i = number of points with value ≤ v: the segment is [i − 1, i].
        let i = pts.partition_point(|p| p.value <= v);
        if i == 0 {
            return pts.first().map_or(Vec4::ZERO, |p| Vec4::from(p.rgba));
        }
        if i == pts.len() {
            return Vec4::from(pts[i - 1].rgba);
        }
        let (a, b) = (&pts[i - 1], &pts[i]);
        // a.value ≤ v < b.value, so the width is positive.
        let s = (v - a.value) / (b.value - a.value);
        Vec4::from(a.rgba).lerp(Vec4::from(b.rgba), s)
    }
}

impl TransferFunction {
    /// [`TransferFunction::eval`] on 8 values, as `[r, g, b, a]` lanes: segment `k` is taken
    /// where `x_k ≤ v` (later segments override earlier ones, so a zero-width step is never
    /// interpolated), then `c_k (1 − s) + c_{k+1} s` with `s = (v − x_k)·(1/(x_{k+1} − x_k))`
    /// (a reciprocal instead of the scalar division: within an ulp of it).
    #[inline]
    pub fn eval8(&self, v: F8) -> [F8; 4] {
        self.eval8_channels::<4>(v)
    }

    /// The opacity channel alone of [`TransferFunction::eval8`].
    #[inline]
    pub fn alpha8(&self, v: F8) -> F8 {
        self.eval8_channels::<1>(v)[0]
    }

    /// The colour channels alone of [`TransferFunction::eval8`], `[r, g, b]`: for a caller that
    /// already has the opacity from [`TransferFunction::alpha8`] (the same lanes, bit for bit:
    /// every channel is interpolated independently with the same segment and weight `s`).
    #[inline]
    pub fn rgb8(&self, v: F8) -> [F8; 3] {
        self.eval8_channels::<3>(v)
    }

    /// Channels of [`TransferFunction::eval8`]: `[r, g, b, a]` when `N = 4`, `[r, g, b]` when
    /// `N = 3`, just `[a]` when `N = 1`.
    #[inline(always)]
    fn eval8_channels<const N: usize>(&self, v: F8) -> [F8; N] {
        let channel = |c: usize| if N == 1 { 3 } else { c };
        let pts = &self.points;
        let Some(first) = pts.first() else {
            return [F8::ZERO; N];
        };
        let mut out: [F8; N] = std::array::from_fn(|c| F8::splat(first.rgba[channel(c)]));
        for (k, a) in pts.iter().enumerate() {
            let take = v.simd_ge(F8::splat(a.value));
            if !take.any() {
                break; // values are sorted: no later point is ≤ v either
            }
            let c: [F8; N] = match pts.get(k + 1) {
                None => std::array::from_fn(|c| F8::splat(a.rgba[channel(c)])),
                Some(b) => {
                    let s = (v - F8::splat(a.value)) * F8::splat(1.0 / (b.value - a.value));
                    let one_minus = F8::ONE - s;
                    std::array::from_fn(|c| {
                        F8::splat(a.rgba[channel(c)]) * one_minus
                            + F8::splat(b.rgba[channel(c)]) * s
                    })
                }
            };
            for i in 0..N {
                out[i] = take.select(c[i], out[i]);
            }
        }
        out
    }
}

impl TryFrom<Vec<ControlPoint>> for TransferFunction {
    type Error = TfError;
    fn try_from(points: Vec<ControlPoint>) -> Result<Self, TfError> {
        TransferFunction::new(points)
    }
}

/// Transfer functions for the tests of the modules that classify with them.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::{ControlPoint, TransferFunction};

    /// The function of rows `[value, r, g, b, a]`.
    pub fn tf(points: &[[f32; 5]]) -> TransferFunction {
        TransferFunction::new(
            points
                .iter()
                .map(|p| ControlPoint {
                    value: p[0],
                    rgba: [p[1], p[2], p[3], p[4]],
                })
                .collect(),
        )
        .unwrap()
    }

    /// The engine scene's 6 points (`assets/scenes/engine-dvr.toml`).
    pub fn engine() -> TransferFunction {
        tf(&[
            [0.0, 0.0, 0.0, 0.0, 0.0],
            [0.25, 0.0, 0.0, 0.0, 0.0],
            [0.45, 0.40, 0.55, 0.85, 0.01],
            [0.57, 0.70, 0.80, 0.95, 0.04],
            [0.75, 1.0, 0.70, 0.35, 0.30],
            [1.0, 1.0, 0.95, 0.80, 0.80],
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cp(value: f32, rgba: [f32; 4]) -> ControlPoint {
        ControlPoint { value, rgba }
    }

    #[test]
    fn interpolates_linearly_and_clamps_outside() {
        let tf = TransferFunction::new(vec![
            cp(0.2, [1.0, 0.0, 0.0, 0.0]),
            cp(0.6, [0.0, 1.0, 0.0, 0.5]),
            cp(1.0, [0.0, 0.0, 1.0, 1.0]),
        ])
        .unwrap();
        assert_eq!(tf.eval(-5.0), [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(tf.eval(0.2), [1.0, 0.0, 0.0, 0.0]);
        let m = tf.eval(0.4);
        for (x, e) in m.iter().zip([0.5, 0.5, 0.0, 0.25]) {
            assert!((x - e).abs() < 1e-6);
        }
        assert_eq!(tf.eval(0.6), [0.0, 1.0, 0.0, 0.5]);
        let m = tf.eval(0.9);
        for (x, e) in m.iter().zip([0.0, 0.25, 0.75, 0.875]) {
            assert!((x - e).abs() < 1e-6);
        }
        assert_eq!(tf.eval(1.0), [0.0, 0.0, 1.0, 1.0]);
        assert_eq!(tf.eval(7.0), [0.0, 0.0, 1.0, 1.0]);
        let ramp = TransferFunction::ramp(0.0, 1.0).unwrap();
        assert_eq!(ramp.eval(0.25), [0.25; 4]);
        assert_eq!(
            TransferFunction::constant([0.1; 4]).unwrap().eval(3.0),
            [0.1; 4]
        );
    }

    #[test]
    fn duplicate_values_make_a_right_continuous_step() {
        let tf = TransferFunction::new(vec![
            cp(0.0, [0.0; 4]),
            cp(0.5, [0.0; 4]),
            cp(0.5, [1.0; 4]),
            cp(1.0, [1.0; 4]),
        ])
        .unwrap();
        assert_eq!(tf.eval(0.499), [0.0; 4]);
        assert_eq!(tf.eval(0.5), [1.0; 4]);
    }

    #[test]
    fn packet_channels_are_the_full_packet() {
        let tf = TransferFunction::new(vec![
            cp(0.1, [0.2, 0.0, 0.4, 0.0]),
            cp(0.5, [0.9, 0.3, 0.1, 0.6]),
            cp(0.5, [0.1, 0.8, 0.7, 0.2]),
            cp(0.9, [1.0, 1.0, 0.0, 1.0]),
        ])
        .unwrap();
        let v = F8::new([-1.0, 0.1, 0.3, 0.5, 0.7, 0.9, 2.0, f32::NAN]);
        let [r, g, b, a] = tf.eval8(v);
        let bits = |x: F8| x.to_array().map(f32::to_bits);
        assert_eq!(tf.rgb8(v).map(bits), [r, g, b].map(bits));
        assert_eq!(bits(tf.alpha8(v)), bits(a));
    }

    #[test]
    fn rejects_bad_points() {
        assert_eq!(TransferFunction::new(vec![]), Err(TfError::Empty));
        assert_eq!(
            TransferFunction::new(vec![cp(0.0, [0.0; 4]), cp(f32::NAN, [0.0; 4])]),
            Err(TfError::NonFinite { index: 1 })
        );
        assert_eq!(
            TransferFunction::new(vec![cp(0.0, [0.0, 0.0, f32::INFINITY, 0.0])]),
            Err(TfError::NonFinite { index: 0 })
        );
        assert!(matches!(
            TransferFunction::new(vec![cp(0.0, [0.0, 0.0, 0.0, 1.5])]),
            Err(TfError::OutOfRange { index: 0, .. })
        ));
        let e = TransferFunction::new(vec![cp(0.5, [0.0; 4]), cp(0.2, [0.0; 4])]).unwrap_err();
        assert!(matches!(e, TfError::Unsorted { index: 1, .. }));
        assert!(e.to_string().contains("not sorted"));
    }
}
