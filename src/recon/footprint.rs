//! Which samples a filter reads: its footprint, the exact extent empty-space skipping relies on.
//!
//! Every filter evaluates the field at a point with coset-0 index coordinates `u` from the
//! samples (or coefficients) of every coset whose indices lie, on each axis, in
//! `⌊u⌋ + lo ..= ⌊u⌋ + hi` (RECONSTRUCTION.md §2–§4): trilinear and CC nearest `⌊u⌋ … ⌊u⌋ + 1`,
//! Catmull-Rom and the cubic B-spline `⌊u⌋ − 1 … ⌊u⌋ + 2`, the DC-splines `⌊u⌋ ± 1`, and so on
//! (the filter table, `FilterDef::footprint`). A read counts even where its weight is zero, as
//! some kernels load a fixed block: a sample without data (NaN) there makes the value NaN. A
//! macrocell of the points with
//! `⌊u⌋ ∈ [C·c, C·c + C − 1]` therefore reads exactly the samples with indices in
//! `[C·c + lo, C·c + C − 1 + hi]`, and its value range is the range over those
//! (`prepare::macrocell`). A wider range is still correct but skips less (issue 16 widened every
//! cell by 2 units for every filter); a narrower one would skip samples that matter, so the
//! test below measures each filter's footprint from its own evaluations and holds the table to
//! it, both ways.

/// The indices a filter reads on every axis and coset, relative to `⌊u⌋`: `lo ..= hi`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Footprint {
    /// First index read, relative to `⌊u⌋` (at most 0).
    pub lo: i64,
    /// Last index read, relative to `⌊u⌋` (at least 0).
    pub hi: i64,
}

impl Footprint {
    /// `⌊u⌋ + lo ..= ⌊u⌋ + hi`.
    pub const fn new(lo: i64, hi: i64) -> Footprint {
        Footprint { lo, hi }
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use crate::lattice::Lattice;
    use crate::recon::build::{Inputs, SamplerVisitor};
    use crate::recon::simd::P8;
    use crate::recon::{Bound, FILTERS, GradientMethod, Sampler, dispatch};
    use crate::volume::{Layout, Normalize, RawSamples, Volume};

    /// Edge of the test volume per coset; the cell `⌊u⌋ = (B, B, B)` lies well inside it.
    const N: usize = 20;
    const B: i64 = 9;

    /// A volume of pseudo-random values in `[0.25, 1]`, without data (NaN) outside the index
    /// box `B + lo ..= B + hi` when a box is given (every coset): a read of such a sample shows
    /// even with a zero weight (`0 · NaN` is NaN).
    fn volume(l: Lattice, keep: Option<[[i64; 2]; 3]>) -> Volume {
        let mut s = 0x9e37_79b9_u32;
        let mut v = Vec::with_capacity(l.cosets() * N * N * N);
        for _ in 0..l.cosets() {
            for k in 0..N as i64 {
                for j in 0..N as i64 {
                    for i in 0..N as i64 {
                        s ^= s << 13;
                        s ^= s >> 17;
                        s ^= s << 5;
                        let inside = keep.is_none_or(|b| {
                            [i, j, k]
                                .iter()
                                .zip(b)
                                .all(|(&x, [lo, hi])| (B + lo..=B + hi).contains(&x))
                        });
                        v.push(if inside {
                            0.25 + 0.75 * (s >> 8) as f32 / (1 << 24) as f32
                        } else {
                            f32::NAN
                        });
                    }
                }
            }
        }
        Volume::with_no_data(
            l,
            [N; 3],
            [1.0; 3],
            [0.0; 3],
            Layout::Interleaved,
            &RawSamples::F32(v),
            Normalize::Fixed(0.0, 1.0),
        )
        .unwrap()
    }

    /// Values (scalar and packet) at points with `⌊u⌋ = (B, B, B)`.
    struct Values<'a>(&'a [Vec3]);
    impl SamplerVisitor for Values<'_> {
        type Output = Vec<f32>;
        fn visit<S: Sampler>(self, s: &S) -> Vec<f32> {
            let mut out: Vec<f32> = self.0.iter().map(|&p| s.value(p)).collect();
            for c in self.0.chunks_exact(8) {
                out.extend(s.value8(&P8::from_points(c.try_into().unwrap())).to_array());
            }
            out
        }
    }

    fn points() -> Vec<Vec3> {
        let mut r = crate::test_rng::uniform(12345);
        let mut pts: Vec<Vec3> = (0..2048)
            .map(|_| Vec3::new(r(), r(), r()) + Vec3::splat(B as f32))
            .collect();
        // the cell's corners, edges and faces, where rounding picks a side
        for c in 0..27 {
            let f = |d: usize| [0.0, 0.5, 0.999_999][(c / d) % 3];
            pts.push(Vec3::new(f(1), f(3), f(9)) + Vec3::splat(B as f32));
        }
        while !pts.len().is_multiple_of(8) {
            pts.push(Vec3::splat(B as f32 + 0.25));
        }
        pts
    }

    fn values(l: Lattice, kind: crate::recon::FilterKind, keep: Option<[[i64; 2]; 3]>) -> Vec<f32> {
        let vol = volume(l, keep);
        let mut inputs = Inputs::of(&vol);
        // the volume stands for the filter's coefficients as well, so that the footprint is
        // that of the evaluation itself (the prefilter's spread is a separate matter)
        if kind.def().prefilter.is_some() {
            inputs.coefficients = Some(&vol);
        }
        dispatch(&inputs, kind, GradientMethod::Filter, Values(&points())).unwrap()
    }

    /// Every filter reads exactly its declared footprint: with every sample outside it made
    /// no data, every value (scalar and packet) at every point of the cell keeps its bits, and
    /// with one more layer on either side (on some axis) made no data, some value is NaN (the
    /// footprint is not wider than it need be).
    #[test]
    fn every_filter_reads_exactly_its_footprint() {
        for def in FILTERS.iter().filter(|d| d.bound != Bound::None) {
            for on in def.on {
                let l = on.lattice;
                let fp = def.footprint_on(l);
                let all = values(l, def.kind, None);
                let within = values(l, def.kind, Some([[fp.lo, fp.hi]; 3]));
                let moved = all
                    .iter()
                    .zip(&within)
                    .filter(|(a, b)| a.to_bits() != b.to_bits())
                    .count();
                assert!(
                    moved == 0,
                    "{} on {l}: reads outside {fp:?} ({moved} values change)",
                    def.name
                );
                // one footprint stands for all three axes: each side is read on some axis
                for side in 0..2 {
                    let read = (0..3).any(|axis| {
                        let mut b = [[fp.lo, fp.hi]; 3];
                        b[axis][side] += if side == 0 { 1 } else { -1 };
                        values(l, def.kind, Some(b)).iter().any(|v| v.is_nan())
                    });
                    assert!(
                        read,
                        "{} on {l}: never reads side {side} of {fp:?}",
                        def.name
                    );
                }
            }
        }
    }
}
