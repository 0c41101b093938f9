//! Sample storage in the source's own compact type.
//!
//! 8- and 16-bit sources (`u8`, `i8`, `u16`, `i16`) are kept at 1 or 2 bytes per sample and
//! decoded in registers by the filters, so a `u8` CT moves a quarter of the memory an `f32` copy
//! would (the renderer is bound by memory traffic on large volumes, BENCHMARKS.md §1, §6). So
//! are 8- and 16-bit integers with a rescale (`RawSamples::Rescaled`, a DICOM CT's slope and
//! intercept), whose `Decode` then folds the rescale in ([`Decode::for_affine`]). Every other
//! type is stored as normalised `f32`.
//!
//! A compact sample `u` stands for the raw value `raw = u + raw_min` (`raw_min` the data's
//! smallest value, so `u` fits the type's span), and decodes to the normalised value
//!
//! ```text
//! v = u · scale + bias,   scale = 1/(b − a),   bias = (raw_min − a) · scale
//! ```
//!
//! with `[a, b]` the raw range mapped to `[0, 1]` (`Normalize`). Both operations are single
//! `f32` roundings in this order on the scalar and the SIMD path, so the two decode every sample
//! to the same bits. With the default data-range normalisation `bias = 0`, so the smallest
//! sample decodes to exactly 0, and `scale` is chosen among the `f32` neighbours of `1/(b − a)`
//! so that the largest decodes to exactly 1 where one of them does.

use crate::volume::Layout;

/// `d/(b − a)` for finite `a < b` without overflow or underflow of the span: a span beyond
/// `f64::MAX` (ends near ±`f64::MAX`) is taken at half scale, `(d/2)/(b/2 − a/2)`, and a
/// subnormal one (ends within a few `f64::MIN_POSITIVE`, where `1/(b − a)` is infinite) scaled
/// by 2⁶⁰⁰ first. Both scalings are powers of two, exact but for subnormal `d` halved.
pub fn per_span(d: f64, a: f64, b: f64) -> f64 {
    let span = b - a;
    if span.is_finite() && span >= f64::MIN_POSITIVE {
        d / span
    } else if !span.is_finite() {
        (d / 2.0) / (b / 2.0 - a / 2.0)
    } else {
        const K: f64 = 4.149515568880993e180; // 2^600
        (d * K) / (span * K)
    }
}

/// `(x − a)/(b − a)` for finite `a < b`, as [`per_span`] guards it: `x − a` itself overflows
/// for ends at ±`f64::MAX`, so that case takes both at half scale.
pub fn unit_of(x: f64, a: f64, b: f64) -> f64 {
    if (b - a).is_finite() {
        per_span(x - a, a, b)
    } else {
        (x / 2.0 - a / 2.0) / (b / 2.0 - a / 2.0)
    }
}

/// `a + v·(b − a)`, the inverse of [`unit_of`], finite for `v` in `[0, 1]` whatever the span
/// (kept within `[a, b]` there, where rounding at half scale could step past `f64::MAX`).
pub fn from_unit(v: f64, a: f64, b: f64) -> f64 {
    let r = if (b - a).is_finite() {
        a + v * (b - a)
    } else {
        (a / 2.0 + v * (b / 2.0 - a / 2.0)) * 2.0
    };
    if (0.0..=1.0).contains(&v) && a <= b {
        r.clamp(a, b)
    } else {
        r
    }
}

/// The stored samples, in storage order.
#[derive(Clone, Debug)]
pub enum Samples {
    /// Normalised values.
    F32(Vec<f32>),
    /// Offsets from the data minimum of an 8-bit source.
    U8(Vec<u8>),
    /// Offsets from the data minimum of a 16-bit source.
    U16(Vec<u16>),
}

/// A borrowed view of [`Samples`] for the filters.
#[derive(Clone, Copy, Debug)]
pub enum SampleSlice<'a> {
    F32(&'a [f32]),
    U8(&'a [u8]),
    U16(&'a [u16]),
}

/// The affine map from a compact sample to its normalised value (identity for `f32`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decode {
    pub scale: f32,
    pub bias: f32,
}

impl Decode {
    /// The identity (stored values are already normalised).
    pub const IDENTITY: Decode = Decode {
        scale: 1.0,
        bias: 0.0,
    };

    /// The map for compact samples `u = raw − raw_min` when `[a, b]` maps to `[0, 1]`, and
    /// `span = raw_max − raw_min` (see the module notes for the choice of `scale`).
    pub fn for_range(raw_min: f64, span: f64, a: f64, b: f64) -> Decode {
        Decode::for_affine(raw_min, 1.0, span, a, b)
    }

    /// The map for compact samples `u` that stand for the raw value `first + slope·u`
    /// (`0 ≤ u ≤ span`): integers with a rescale (DICOM's Modality LUT) stored as offsets
    /// from their smallest stored value. `scale = slope/(b − a)`, `bias = (first − a)/(b − a)`,
    /// and `scale` is the `f32` neighbour that decodes `u = span` best, as in
    /// [`Decode::for_range`] (which is this map with `slope = 1`).
    pub fn for_affine(first: f64, slope: f64, span: f64, a: f64, b: f64) -> Decode {
        if b.partial_cmp(&a) != Some(std::cmp::Ordering::Greater) {
            return Decode {
                scale: 0.0,
                bias: 0.0,
            };
        }
        // (in f64, guarded against spans that overflow or are subnormal: `per_span`)
        let exact = per_span(slope, a, b);
        let mut scale = exact as f32;
        let bias = unit_of(first, a, b) as f32;
        // The last sample's value in f64, and the candidate that decodes it best.
        let want = unit_of(first + slope * span, a, b) as f32;
        let decode = |s: f32| span as f32 * s + bias;
        if decode(scale) != want {
            let (mut up, mut down) = (scale, scale);
            for _ in 0..2 {
                (up, down) = (up.next_up(), down.next_down());
                if let Some(s) = [up, down].into_iter().find(|&s| decode(s) == want) {
                    scale = s;
                    break;
                }
            }
        }
        Decode { scale, bias }
    }
}

impl SampleSlice<'_> {
    /// Number of stored samples.
    pub fn len(&self) -> usize {
        match self {
            SampleSlice::F32(v) => v.len(),
            SampleSlice::U8(v) => v.len(),
            SampleSlice::U16(v) => v.len(),
        }
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        match self {
            Samples::F32(v) => v.len(),
            Samples::U8(v) => v.len(),
            Samples::U16(v) => v.len(),
        }
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes per stored sample.
    pub fn bytes_per_sample(&self) -> usize {
        match self {
            Samples::F32(_) => 4,
            Samples::U8(_) => 1,
            Samples::U16(_) => 2,
        }
    }

    /// The borrowed view.
    pub fn slice(&self) -> SampleSlice<'_> {
        match self {
            Samples::F32(v) => SampleSlice::F32(v),
            Samples::U8(v) => SampleSlice::U8(v),
            Samples::U16(v) => SampleSlice::U16(v),
        }
    }

    /// Normalised samples at the indices `idx`, the storage type matched once for all of them.
    #[inline(always)]
    pub fn decoded_n<const N: usize>(&self, idx: [usize; N], d: Decode) -> [f32; N] {
        match self {
            Samples::F32(v) => idx.map(|i| v[i]),
            Samples::U8(v) => idx.map(|i| v[i] as f32 * d.scale + d.bias),
            Samples::U16(v) => idx.map(|i| v[i] as f32 * d.scale + d.bias),
        }
    }

    /// Normalised sample `i`.
    #[inline(always)]
    pub fn decoded(&self, i: usize, d: Decode) -> f32 {
        match self {
            Samples::F32(v) => v[i],
            Samples::U8(v) => v[i] as f32 * d.scale + d.bias,
            Samples::U16(v) => v[i] as f32 * d.scale + d.bias,
        }
    }
}

/// Buffers from this many bytes on are asked for 2 MiB pages.
pub const HUGE_PAGES_FROM: usize = 8 << 20;

/// A vector of `len` copies of `fill`, whose pages the kernel is asked to back with transparent
/// huge pages (`madvise(MADV_HUGEPAGE)`, Linux) before they are first touched, when it is at
/// least [`HUGE_PAGES_FROM`] bytes.
///
/// Rays through a large volume touch a new 4 KiB page every few samples along y or z, so with
/// 4 KiB pages most reads of a 512³ volume also miss the TLB; 2 MiB pages cut the page count
/// 512-fold (BENCHMARKS.md §6). Where the kernel declines, the advice is a no-op.
pub fn page_backed<T: Copy>(len: usize, fill: T) -> Vec<T> {
    let mut v: Vec<T> = Vec::with_capacity(len);
    let bytes = len * std::mem::size_of::<T>();
    #[cfg(target_os = "linux")]
    if bytes >= HUGE_PAGES_FROM && std::env::var_os("BRAVAIS_NO_HUGEPAGES").is_none() {
        let page = 4096usize;
        let start = (v.as_mut_ptr() as usize).next_multiple_of(page);
        let end = (v.as_mut_ptr() as usize + bytes) & !(page - 1);
        if end > start {
            // SAFETY: the range lies inside this vector's own (unused) allocation; the advice
            // changes how the kernel backs the pages, never their contents or validity.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
    let _ = bytes;
    v.resize(len, fill);
    v
}

/// Storage position → source position (coset-major, x-fastest) for `layout`, with `per`
/// samples per coset and `cosets` cosets.
pub fn source_index(layout: Layout, per: usize, cosets: usize) -> impl Fn(usize) -> usize {
    move |s| match layout {
        Layout::Separate => s,
        Layout::Interleaved => (s % cosets) * per + s / cosets,
    }
}

/// Quantises `values` to 16 bits over their own range: `u = round((v − lo)/(hi − lo) · 65535)`,
/// decoding to within `(hi − lo)/131070` of each value. Used for gradients precomputed from
/// 8- and 16-bit sources, whose own quantisation is coarser than that.
pub fn quantize_u16(values: &[f32]) -> (Samples, Decode) {
    let (lo, hi) = values
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if values.is_empty() || hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        let c = if values.is_empty() { 0.0 } else { lo };
        return (
            Samples::U16(vec![0; values.len()]),
            Decode {
                scale: 0.0,
                bias: c,
            },
        );
    }
    let step = (hi as f64 - lo as f64) / 65535.0;
    let u = values
        .iter()
        .map(|&v| ((v as f64 - lo as f64) / step).round().clamp(0.0, 65535.0) as u16)
        .collect();
    (
        Samples::U16(u),
        Decode {
            scale: step as f32,
            bias: lo,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ranges whose span overflows f64 (±f64::MAX) or is subnormal map every sample into
    /// [0, 1], ends exactly, and back.
    #[test]
    fn spans_that_overflow_or_are_subnormal_still_normalise() {
        let (a, b) = (-f64::MAX, f64::MAX);
        assert_eq!(unit_of(a, a, b), 0.0);
        assert_eq!(unit_of(b, a, b), 1.0);
        assert_eq!(unit_of(0.0, a, b), 0.5);
        assert_eq!(from_unit(1.0, a, b), f64::MAX);
        assert_eq!(from_unit(0.5, a, b), 0.0);
        let tiny = f64::from_bits(1); // 5e-324
        let (a, b) = (0.0, 1000.0 * tiny);
        assert!(1.0 / (b - a) == f64::INFINITY, "the case the guard is for");
        assert_eq!(unit_of(b, a, b), 1.0);
        assert_eq!(unit_of(500.0 * tiny, a, b), 0.5);
        assert_eq!(per_span(tiny, a, b), 0.001);
        let d = Decode::for_affine(0.0, tiny, 1000.0, a, b);
        assert!(d.scale.is_finite() && d.bias == 0.0);
        assert_eq!(1000.0 * d.scale + d.bias, 1.0);
    }

    #[test]
    fn data_range_decodes_ends_exactly() {
        let mut exact = 0;
        for span in 1..=2000u32 {
            let d = Decode::for_range(7.0, span as f64, 7.0, 7.0 + span as f64);
            assert_eq!(d.bias, 0.0);
            let top = span as f32 * d.scale + d.bias;
            assert!((top - 1.0).abs() <= f32::EPSILON, "span {span}: {top}");
            exact += (top == 1.0) as u32;
        }
        // Not every span has a scale that lands exactly on 1 (55 does not), most do.
        assert!(
            exact > 1800,
            "{exact} of 2000 spans decode their maximum to exactly 1"
        );
        let d = Decode::for_range(0.0, 65535.0, 0.0, 65535.0);
        assert_eq!(65535.0 * d.scale, 1.0);
    }

    #[test]
    fn fixed_ranges_decode_to_the_normalised_value() {
        // i16 data −100..900 with the type range −32768..32767.
        let d = Decode::for_range(-100.0, 1000.0, -32768.0, 32767.0);
        for u in [0u16, 1, 500, 1000] {
            let want = ((u as f64 - 100.0 + 32768.0) / 65535.0) as f32;
            let got = u as f32 * d.scale + d.bias;
            assert!(
                (got - want).abs() <= 2.0 * f32::EPSILON,
                "{u}: {got} vs {want}"
            );
        }
        let flat = Decode::for_range(5.0, 0.0, 5.0, 5.0);
        assert_eq!(3.0 * flat.scale + flat.bias, 0.0);
    }

    #[test]
    fn quantised_values_are_within_half_a_step() {
        let v: Vec<f32> = (0..1000)
            .map(|i| ((i as f32) * 0.37).sin() * 3.0 - 1.0)
            .collect();
        let (q, d) = quantize_u16(&v);
        let step = (v.iter().cloned().fold(f32::MIN, f32::max)
            - v.iter().cloned().fold(f32::MAX, f32::min))
            / 65535.0;
        for (i, &x) in v.iter().enumerate() {
            assert!((q.decoded(i, d) - x).abs() <= 0.51 * step + 1e-6, "{i}");
        }
        let (c, dc) = quantize_u16(&[2.5; 4]);
        assert_eq!(c.decoded(3, dc), 2.5);
    }
}
