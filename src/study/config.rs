//! What a study measures, and how finely: the `quick` and `full` configurations.

use serde::Serialize;

/// What a study measures, and how finely.
#[derive(Clone, Debug, Serialize)]
pub struct Config {
    /// `quick` or `full`.
    pub name: &'static str,
    /// Requested sample counts (every lattice, equal-density rule), ascending.
    pub counts: Vec<usize>,
    /// Signals by name (`ml`, `sphere`).
    pub signals: Vec<&'static str>,
    /// Side of the square renders, pixels.
    pub size: u32,
    /// Random probe points per accuracy measurement.
    pub points: usize,
    /// 8-sample camera-ray packets per cost measurement.
    pub packets: usize,
    /// The sample count whose Marschner–Lobb renders make the image grid.
    pub grid_count: usize,
    /// Seed of the probe points.
    pub seed: u64,
    /// How the frames are timed ([`super::timing`]).
    pub rounds: Rounds,
    /// The sample count and the frame side of the counted (callgrind) frames
    /// ([`super::counted`]), on Marschner–Lobb.
    pub counted: (usize, u32),
}

impl Config {
    /// The full study: 0.25 M to 32 M samples (doubling), 512×512 renders, 200 000 points.
    pub fn full() -> Config {
        Config {
            name: "full",
            counts: (0..8).map(|i| 250_000usize << i).collect(),
            signals: vec!["ml", "sphere"],
            size: 512,
            points: 200_000,
            packets: 100_000,
            grid_count: 2_000_000,
            seed: 1,
            rounds: Rounds {
                min: 5,
                max: 11,
                target: 0.05,
            },
            counted: (2_000_000, 64),
        }
    }

    /// The quick study for CI: 0.5 M to 32 M samples (×4), 128×128 renders, 20 000 points.
    ///
    /// The densest counts stay high: Catmull-Rom's measured order on Marschner–Lobb is still
    /// above 3 at a few million samples (its `h⁴` term is large for a signal of frequency 6), so
    /// a fit over sparse counts would not show its asymptotic order.
    pub fn quick() -> Config {
        Config {
            name: "quick",
            counts: vec![500_000, 2_000_000, 8_000_000, 32_000_000],
            signals: vec!["ml", "sphere"],
            size: 128,
            points: 20_000,
            packets: 20_000,
            grid_count: 2_000_000,
            seed: 1,
            rounds: Rounds {
                min: 3,
                max: 3,
                target: 1.0,
            },
            counted: (500_000, 32),
        }
    }
}

/// How many rounds of frame times ([`super::timing`]), and when to stop.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Rounds {
    /// At least this many rounds.
    pub min: usize,
    /// At most this many.
    pub max: usize,
    /// Stop once every median's interval has a half-width at most this fraction of it.
    pub target: f64,
}
