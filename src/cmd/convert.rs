//! `bravais convert`: resamples a volume to another lattice or sample count
//! ([`crate::convert`]) and writes NRRD, with a progress bar for large outputs.

use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::CmdResult;
use super::args::{ReadArgs, parse_elem};
use crate::convert::{self, ConvertOptions, ConvertReport};
use crate::lattice::Lattice;
use crate::prepare::resample::Prefilter;
use crate::recon::FilterKind;
use crate::volume::Layout;
use crate::volume::VoxelType;
use crate::volume::io::write::{WriteOptions, write_nrrd};
use crate::volume::io::{self, Elem};

/// `bravais convert`: input, output, the target grid and how the output is written.
#[derive(Args)]
pub struct ConvertArgs {
    /// Input volume (any format `bravais info` reads).
    pub input: PathBuf,
    /// Output NRRD: .nrrd (attached data) or .nhdr (detached, data in NAME.raw[.gz]).
    pub output: PathBuf,
    /// Target lattice (default: the input's).
    #[arg(long)]
    pub lattice: Option<Lattice>,
    /// Target sample count (default: the equal-quality count, BCC 1/sqrt(2) and FCC 0.77 of
    /// the CC count).
    #[arg(long, conflicts_with = "ratio")]
    pub samples: Option<usize>,
    /// Target sample count as a multiple of the input's.
    #[arg(long)]
    pub ratio: Option<f64>,
    /// Reconstruction filter on the input lattice (default: the most accurate there, tricubic on
    /// CC, dc-spline on BCC/FCC).
    #[arg(long)]
    pub filter: Option<FilterKind>,
    /// Low-pass before resampling: none, gauss (width from the density change) or gauss:SIGMA
    /// (world units); or a prefiltered spline of the output lattice (CC tricubic-bspline,
    /// triquadratic-bspline; BCC quintic-box-spline; FCC six-direction-box-spline), whose coefficients are then written instead
    /// of samples (as f32 or f64). Give it twice for both.
    #[arg(long, value_name = "P", value_parser = prefilter_arg)]
    pub prefilter: Vec<PrefilterArg>,
    /// Storage scheme written for BCC/FCC.
    #[arg(long)]
    pub layout: Option<Layout>,
    /// Voxel type written: u8, i8, u16, i16, u32, i32, f32, f64 (default: the input's;
    /// integers are rounded and clamped).
    #[arg(long, value_name = "T")]
    pub output_type: Option<String>,
    /// gzip-compress the data.
    #[arg(long)]
    pub gzip: bool,
    /// Resample the result back to the input's samples and print the round-trip error.
    #[arg(long)]
    pub report: bool,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub read: ReadArgs,
}

/// One `--prefilter`: a low-pass before resampling, or the spline whose coefficients are written.
#[derive(Clone, Copy, Debug)]
pub enum PrefilterArg {
    LowPass(Prefilter),
    Spline(FilterKind),
}

fn prefilter_arg(s: &str) -> Result<PrefilterArg, String> {
    if s == "none" || s.starts_with("gauss") {
        return s.parse().map(PrefilterArg::LowPass);
    }
    match crate::named::parse::<FilterKind>(s) {
        Ok(f) if f.def().prefilter.is_some() => Ok(PrefilterArg::Spline(f)),
        _ => Err(format!(
            "'{s}' is neither a low-pass (none, gauss, gauss:SIGMA) nor a prefiltered spline ({})",
            FilterKind::all()
                .filter(|f| f.def().prefilter.is_some())
                .map(FilterKind::name)
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// The low-pass and the spline of the `--prefilter` options (at most one of each).
fn prefilters(args: &[PrefilterArg]) -> Result<(Prefilter, Option<FilterKind>), String> {
    let (mut low, mut spline) = (None, None);
    for a in args {
        match *a {
            PrefilterArg::LowPass(p) if low.is_none() => low = Some(p),
            PrefilterArg::Spline(f) if spline.is_none() => spline = Some(f),
            _ => {
                return Err("--prefilter: give at most one low-pass and one spline".to_string());
            }
        }
    }
    Ok((low.unwrap_or(Prefilter::None), spline))
}

/// Converts, writes the NRRD and prints the report.
pub fn run(a: ConvertArgs) -> CmdResult<()> {
    let ext = a
        .output
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    if !matches!(ext.as_deref(), Some("nrrd" | "nhdr")) {
        return Err(format!(
            "{}: bravais writes NRRD; name the output .nrrd (attached data) or .nhdr (detached)",
            a.output.display()
        )
        .into());
    }
    let voxel_type = a.output_type.as_deref().map(output_type).transpose()?;
    let (prefilter, coefficients) = prefilters(&a.prefilter)?;
    let opts = ConvertOptions {
        lattice: a.lattice,
        samples: a.samples,
        ratio: a.ratio,
        filter: a.filter,
        prefilter,
        layout: a.layout,
        voxel_type,
        report: a.report,
        coefficients,
    };
    let src = io::load(&a.input, &a.read.load_options()?)?;
    let grid = convert::plan(&src, &opts).map_err(|e| format!("{}: {e}", a.input.display()))?;
    let bar = super::progress_bar(grid.samples() as u64, "");
    if grid.samples() < 1 << 20 {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let (out, rep) = convert::convert(&src, &opts, &|n| bar.inc(n as u64))
        .map_err(|e| format!("{}: {e}", a.input.display()))?;
    bar.finish_and_clear();
    write_nrrd(&a.output, &out, &WriteOptions { gzip: a.gzip })?;
    if a.json {
        println!(
            "{}",
            json!({"input": a.input, "output": a.output, "report": rep})
        );
    } else {
        print_text(&a, &rep);
    }
    Ok(())
}

/// `--output-type T`: a voxel type that NRRD output holds (no 64-bit integers).
fn output_type(t: &str) -> Result<VoxelType, String> {
    parse_elem(t).and_then(|e| match e {
        Elem::U64 | Elem::I64 => Err(format!(
            "--output-type {t}: 64-bit integers are not written; use f64"
        )),
        e => Ok(VoxelType::from_elem(e)),
    })
}

/// What was converted into what, the filter and time, and the round trip when measured.
fn print_text(a: &ConvertArgs, rep: &ConvertReport) {
    let d = rep.dims;
    println!(
        "{} ({}, {} samples) -> {} ({}, {}{}x{}x{} = {} samples, coset spacing {:.6}, {} storage, {})",
        a.input.display(),
        rep.from_lattice,
        rep.from_samples,
        a.output.display(),
        rep.to_lattice,
        if rep.to_lattice.cosets() > 1 {
            format!("{} cosets x ", rep.to_lattice.cosets())
        } else {
            String::new()
        },
        d[0],
        d[1],
        d[2],
        rep.to_samples,
        rep.coset_spacing,
        rep.layout,
        rep.voxel_type,
    );
    println!(
        "  filter {}{}, {:.2} s",
        rep.filter,
        if rep.prefilter_sigma > 0.0 {
            format!(", gaussian prefilter sigma {:.4}", rep.prefilter_sigma)
        } else {
            String::new()
        },
        rep.seconds
    );
    if let (Some(c), Some(t), Some(n)) = (rep.coefficients, rep.solve_seconds, rep.solve_iterations)
    {
        println!(
            "  {c} coefficients written (solved in {t:.2} s{}); only --filter {c} renders the file",
            if n > 0 {
                format!(", {n} iterations")
            } else {
                String::new()
            }
        );
    }
    if let (Some(rt), Some(f)) = (rep.round_trip, rep.round_trip_filter) {
        println!(
            "  round trip {} -> {} -> {} ({f}): RMSE {:.6} ({:.3} % of the data range), max {:.6}",
            rep.from_lattice,
            rep.to_lattice,
            rep.from_lattice,
            rt.rmse,
            100.0 * rt.rmse / rt.range.max(f64::MIN_POSITIVE),
            rt.max
        );
    }
}
