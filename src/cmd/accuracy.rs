//! `bravais accuracy`: a filter's error against the exact signal and its cost per evaluation
//! ([`crate::accuracy::measure`]).

use clap::Args;

use super::CmdResult;
use crate::lattice::Lattice;
use crate::recon::FilterKind;
use crate::volume::synth::Signal;

/// `bravais accuracy`: the signal, lattice, filter and probe points.
#[derive(Args)]
pub struct AccuracyArgs {
    /// Signal.
    #[arg(long, default_value = "ml")]
    pub signal: Signal,
    /// Lattice.
    #[arg(long)]
    pub lattice: Lattice,
    /// Filter.
    #[arg(long)]
    pub filter: FilterKind,
    /// Approximate sample count over [-1,1]^3.
    #[arg(long)]
    pub samples: usize,
    /// Random probe points in [-0.9,0.9]^3.
    #[arg(long, default_value_t = 200_000)]
    pub points: usize,
    /// Seed of the probe points.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Time (and measure) the scalar reference instead of the SIMD path.
    #[arg(long)]
    pub scalar: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Measures and prints one line (or one JSON object).
pub fn run(a: AccuracyArgs) -> CmdResult<()> {
    let (signal, lattice, filter) = (a.signal, a.lattice, a.filter);
    if !(64..=200_000_000).contains(&a.samples) {
        return Err(format!("--samples {} is out of range (64 to 200000000)", a.samples).into());
    }
    if a.points == 0 || a.points > 100_000_000 {
        return Err(format!("--points {} is out of range (1 to 100000000)", a.points).into());
    }
    let rep = crate::accuracy::measure(
        signal, lattice, filter, a.samples, a.points, a.seed, a.scalar,
    )?;
    if a.json {
        println!("{}", serde_json::to_string(&rep)?);
    } else {
        println!(
            "{} on {} ({} samples, h = {:.6}, h_cc = {:.6}): RMSE {:.6e}, max error {:.6e}, {:.1} ns/sample ({} points, seed {})",
            rep.filter,
            rep.lattice,
            rep.samples,
            rep.spacing,
            rep.cc_spacing,
            rep.rmse,
            rep.max_error,
            rep.ns_per_sample,
            rep.points,
            rep.seed
        );
    }
    Ok(())
}
