//! `bravais compare`: how far one PNG is from another ([`crate::compare`]), with an optional
//! heatmap of the differences.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use super::CmdResult;

/// `bravais compare`: the two PNGs, the heatmap and the tolerance.
#[derive(Args)]
pub struct CompareArgs {
    /// Reference PNG.
    pub a: PathBuf,
    /// PNG to check against it (same size).
    pub b: PathBuf,
    /// Write a heatmap PNG of each pixel's largest channel difference.
    #[arg(long, value_name = "PNG")]
    pub diff: Option<PathBuf>,
    /// Tolerance T: the largest per-channel absolute difference (0..255) that still passes.
    #[arg(long, value_name = "T", default_value_t = crate::compare::DEFAULT_TOLERANCE)]
    pub max_abs: u8,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Exit 0 within tolerance, 1 beyond it (no error line); bad input is an error (exit 2).
pub fn run(a: CompareArgs) -> CmdResult<ExitCode> {
    let r = crate::compare::compare_files(&a.a, &a.b, a.max_abs, a.diff.as_deref())?;
    let m = &r.metrics;
    if a.json {
        let mut v = serde_json::to_value(m)?;
        v["diff"] = json!(a.diff);
        v["diff_legend"] = json!(r.legend);
        println!("{v}");
    } else {
        println!(
            "{} vs {} ({}x{}): {}",
            a.a.display(),
            a.b.display(),
            m.width,
            m.height,
            m.summary()
        );
        if let (Some(d), Some(l)) = (&a.diff, &r.legend) {
            println!("{}: {l}", d.display());
        }
    }
    Ok(ExitCode::from(if m.within_tolerance { 0 } else { 1 }))
}
