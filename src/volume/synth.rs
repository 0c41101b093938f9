//! Synthetic signals, exactly evaluable (value and gradient), and their sampling onto any lattice.
//!
//! * **Marschner–Lobb** (RECONSTRUCTION.md §6.1):
//!   `ρ(x,y,z) = [1 − sin(πz/2) + α(1 + cos(2π f_M cos(πr/2)))] / (2(1+α))`, `r² = x² + y²`,
//!   `f_M = 6`, `α = 0.25`, on `[−1, 1]³`, range `[0, 1]`, isovalue 0.5. Its gradient is the
//!   closed form of §5.4 (with the 2D radius `r`, not the 3D one — the mkvol bug of §1.4).
//! * **Sphere**: the radial ramp `f = max(0, 1 − |p|)` of mkvol; the 0.5 isosurface is the sphere
//!   of radius ½.
//! * **Ramp**: the linear `f = ½ + (x + y + z)/6`, range `[0, 1]` on the cube. Every filter of
//!   approximation order ≥ 2 must reproduce it exactly.

use std::f64::consts::PI;

use crate::lattice::Lattice;
use crate::named::Named;
use crate::volume::{Layout, Normalize, RawSamples, Volume, VolumeError};

/// An analytic signal on `[−1, 1]³`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Signal {
    /// Marschner–Lobb with frequency `f_m` and amplitude `alpha`.
    MarschnerLobb { f_m: f64, alpha: f64 },
    /// Radial ramp `max(0, 1 − |p|)`.
    Sphere,
    /// Linear ramp `½ + (x + y + z)/6`.
    Ramp,
}

impl Signal {
    /// Marschner–Lobb with the standard parameters `f_M = 6`, `α = 0.25`.
    pub const ML: Signal = Signal::MarschnerLobb {
        f_m: 6.0,
        alpha: 0.25,
    };

    /// The signals by name (Marschner–Lobb with the standard parameters).
    pub const ALL: [Signal; 3] = [Signal::ML, Signal::Sphere, Signal::Ramp];

    /// Parses `ml`, `sphere` or `ramp`.
    pub fn parse(s: &str) -> Result<Signal, String> {
        crate::named::parse(s)
    }

    /// Short name.
    pub fn name(&self) -> &'static str {
        Named::name(*self)
    }
}

impl Named for Signal {
    const WHAT: &'static str = "signal";
    fn all() -> &'static [Self] {
        &Self::ALL
    }
    fn name(self) -> &'static str {
        match self {
            Signal::MarschnerLobb { .. } => "ml",
            Signal::Sphere => "sphere",
            Signal::Ramp => "ramp",
        }
    }
    fn aliases(self) -> &'static [&'static str] {
        match self {
            Signal::MarschnerLobb { .. } => &["marschner-lobb"],
            _ => &[],
        }
    }
    fn help(self) -> &'static str {
        match self {
            Signal::MarschnerLobb { .. } => "Marschner-Lobb (f_M = 6, alpha = 0.25)",
            Signal::Sphere => "radial ramp max(0, 1 - |p|)",
            Signal::Ramp => "linear ramp 1/2 + (x + y + z)/6",
        }
    }
}
crate::named!(Signal);

impl Signal {
    /// The signal's value at `p`.
    pub fn value(&self, p: [f64; 3]) -> f64 {
        let [x, y, z] = p;
        match *self {
            Signal::MarschnerLobb { f_m, alpha } => {
                let r = (x * x + y * y).sqrt();
                let rho_r = (2.0 * PI * f_m * (PI * r / 2.0).cos()).cos();
                (1.0 - (PI * z / 2.0).sin() + alpha * (1.0 + rho_r)) / (2.0 * (1.0 + alpha))
            }
            Signal::Sphere => (1.0 - (x * x + y * y + z * z).sqrt()).max(0.0),
            Signal::Ramp => 0.5 + (x + y + z) / 6.0,
        }
    }

    /// The signal's gradient at `p` (RECONSTRUCTION.md §5.4 for Marschner–Lobb).
    pub fn gradient(&self, p: [f64; 3]) -> [f64; 3] {
        let [x, y, z] = p;
        match *self {
            Signal::MarschnerLobb { f_m, alpha } => {
                let r = (x * x + y * y).sqrt();
                let k = alpha / (2.0 * (1.0 + alpha));
                // dρ/dr = K π² f_M sin(πr/2) sin(2π f_M cos(πr/2)); then dr/dx = x/r.
                // The limit r → 0 is 0 (sin(πr/2)/r stays finite, times x or y → 0).
                let drho_dr_over_r = if r > 1e-12 {
                    k * PI
                        * PI
                        * f_m
                        * (PI * r / 2.0).sin()
                        * (2.0 * PI * f_m * (PI * r / 2.0).cos()).sin()
                        / r
                } else {
                    0.0
                };
                [
                    drho_dr_over_r * x,
                    drho_dr_over_r * y,
                    -(PI / 2.0) * (PI * z / 2.0).cos() / (2.0 * (1.0 + alpha)),
                ]
            }
            Signal::Sphere => {
                let r = (x * x + y * y + z * z).sqrt();
                if !(1e-12..1.0).contains(&r) {
                    [0.0; 3]
                } else {
                    [-x / r, -y / r, -z / r]
                }
            }
            Signal::Ramp => [1.0 / 6.0; 3],
        }
    }
}

/// Lattice geometry for sampling a signal on `[−1, 1]³` at a requested density.
///
/// For a requested sample count `N`: `h_cc = 2 / N^(1/3)`, coset spacing
/// `h = cosets^(1/3) · h_cc` (the equal-density rule), coset-0 origin at `(−1, −1, −1)`, and
/// `n = ⌈2/h⌉ + 1` samples per axis and coset, so that coset 0 covers the whole cube. The actual
/// count `cosets · n³` is therefore slightly above `N`; callers report the actual count.
pub fn cube_geometry(lattice: Lattice, samples: usize) -> (usize, f64) {
    let h_cc = 2.0 / (samples.max(1) as f64).cbrt();
    let h = lattice.coset_spacing_for(h_cc);
    let n = ((2.0 / h) - 1e-9).ceil() as usize + 1;
    (n.max(2), h)
}

/// Samples `signal` on `lattice` over `[−1, 1]³` at about `samples` samples (see
/// [`cube_geometry`]). Values are stored unnormalised (`f32` of the exact signal).
pub fn sample_cube(
    signal: Signal,
    lattice: Lattice,
    samples: usize,
    layout: Layout,
) -> Result<Volume, VolumeError> {
    let (n, h) = cube_geometry(lattice, samples);
    sample_box(signal, lattice, h, [-1.0; 3], [n; 3], layout)
}

/// Samples `signal` on `lattice` with coset spacing `h`, coset-0 origin `origin` and `dims`
/// samples per coset.
pub fn sample_box(
    signal: Signal,
    lattice: Lattice,
    h: f64,
    origin: [f64; 3],
    dims: [usize; 3],
    layout: Layout,
) -> Result<Volume, VolumeError> {
    use rayon::prelude::*;
    let per = dims[0] * dims[1] * dims[2];
    let offsets = lattice.offsets();
    let mut values = vec![0.0f32; per * lattice.cosets()];
    // In parallel, one z-slab of one coset per task; the values land in the storage order of
    // [`sample_fn`] (coset, k, j, i), which calls its `f` serially in that order.
    values
        .par_chunks_mut((dims[0] * dims[1]).max(1))
        .enumerate()
        .for_each(|(s, out)| {
            let (off, k) = (offsets[s / dims[2]], s % dims[2]);
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    out[j * dims[0] + i] = signal.value(world(origin, h, off, [i, j, k])) as f32;
                }
            }
        });
    synthetic(lattice, h, origin, dims, layout, values)
}

/// The world position of sample `[i, j, k]` of the coset at offset `off`.
fn world(origin: [f64; 3], h: f64, off: [f32; 3], ijk: [usize; 3]) -> [f64; 3] {
    std::array::from_fn(|a| origin[a] + h * (ijk[a] as f64 + off[a] as f64))
}

/// A volume of unnormalised `f32` values, stored coset by coset in (k, j, i) order.
fn synthetic(
    lattice: Lattice,
    h: f64,
    origin: [f64; 3],
    dims: [usize; 3],
    layout: Layout,
    values: Vec<f32>,
) -> Result<Volume, VolumeError> {
    Volume::new(
        lattice,
        dims,
        [h; 3],
        origin,
        layout,
        &RawSamples::F32(values),
        Normalize::Fixed(0.0, 1.0),
    )
}

/// Samples any function `f(world point)` on `lattice` (values stored as `f32`, unnormalised).
pub fn sample_fn(
    lattice: Lattice,
    h: f64,
    origin: [f64; 3],
    dims: [usize; 3],
    layout: Layout,
    f: impl Fn([f64; 3]) -> f64,
) -> Result<Volume, VolumeError> {
    let per = dims[0] * dims[1] * dims[2];
    let mut values = Vec::with_capacity(per * lattice.cosets());
    for off in lattice.offsets() {
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    values.push(f(world(origin, h, *off, [i, j, k])) as f32);
                }
            }
        }
    }
    synthetic(lattice, h, origin, dims, layout, values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ml_gradient_matches_finite_differences() {
        let mut worst: f64 = 0.0;
        for s in [Signal::ML, Signal::Sphere, Signal::Ramp] {
            for i in 0..500 {
                let t = i as f64 * 0.618_033_988_7;
                let p = [
                    (t * 1.3).sin() * 0.9,
                    (t * 2.1).cos() * 0.9,
                    (t * 0.7).sin() * 0.9,
                ];
                let g = s.gradient(p);
                let e = 1e-6;
                for k in 0..3 {
                    let mut a = p;
                    let mut b = p;
                    a[k] += e;
                    b[k] -= e;
                    let fd = (s.value(a) - s.value(b)) / (2.0 * e);
                    worst = worst.max((fd - g[k]).abs());
                }
            }
        }
        assert!(worst < 1e-6, "worst gradient error {worst}");
    }

    #[test]
    fn parallel_sampling_stores_what_the_serial_sampler_stores() {
        for l in Lattice::ALL {
            let dims = [7, 5, 6];
            let par = sample_box(
                Signal::ML,
                l,
                0.3,
                [-1.0, -0.9, -0.8],
                dims,
                Layout::Separate,
            )
            .unwrap();
            let ser = sample_fn(l, 0.3, [-1.0, -0.9, -0.8], dims, Layout::Separate, |p| {
                Signal::ML.value(p)
            })
            .unwrap();
            assert_eq!(par.values(), ser.values(), "{l}");
        }
    }

    #[test]
    fn ml_range_and_known_values() {
        // At the origin: r = 0, cos(0) = 1, rho_r = cos(12π) = 1 -> (1 + 0.25*2)/(2.5) = 0.6.
        assert!((Signal::ML.value([0.0; 3]) - 0.6).abs() < 1e-12);
        // At (0, 0, 1): sin(π/2) = 1, so ρ = α(1 + cos(2π f_M cos 0)) / (2(1+α)) = 0.5/2.5.
        assert!((Signal::ML.value([0.0, 0.0, 1.0]) - 0.2).abs() < 1e-12);
        for i in 0..1000 {
            let t = i as f64;
            let p = [(t * 0.37).sin(), (t * 0.91).cos(), (t * 0.13).sin()];
            let v = Signal::ML.value(p);
            assert!((0.0..=1.0).contains(&v));
        }
    }

    #[test]
    fn cube_geometry_covers_the_cube_at_the_requested_density() {
        for l in Lattice::ALL {
            let (n, h) = cube_geometry(l, 2_000_000);
            assert!((n - 1) as f64 * h >= 2.0 - 1e-9);
            assert!((n - 2) as f64 * h < 2.0);
            let hcc = l.cc_equivalent(h);
            assert!((hcc - 2.0 / 2e6f64.cbrt()).abs() < 1e-12);
        }
        // The thesis-era data sets: BCC 2×100³ at h = 0.02 (101 here, to include x = 1).
        let (n, h) = cube_geometry(Lattice::Bcc, 2_000_000);
        assert_eq!(n, 101);
        assert!((h - 0.02).abs() < 1e-12);
    }
}
