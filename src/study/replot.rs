//! The charts of a finished study, redrawn from its `study.csv` (`bravais study --replot DIR`):
//! the charts are a function of the rows alone, and the CSV holds every row with every float in
//! its shortest exact form, so the charts come out as the run that measured them drew them —
//! without the minutes of measuring.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::error::StudyError;
use super::files::{self, Chart};
use super::plots;
use super::results::Row;
use crate::lattice::Lattice;
use crate::named::Named;
use crate::recon::{FilterKind, GradientMethod};
use crate::volume::synth::Signal;

/// One CSV record: a [`Row`] with its names as the text they are written as.
#[derive(Deserialize)]
struct Record {
    signal: String,
    lattice: Lattice,
    filter: String,
    method: String,
    gradient: String,
    target_samples: usize,
    samples: usize,
    spacing: f64,
    cc_spacing: f64,
    memory_bytes: usize,
    points: usize,
    rmse: f64,
    max_error: f64,
    gradient_points: usize,
    gradient_angle_rms_deg: f64,
    gradient_magnitude_rel: f64,
    ns_per_sample: f64,
    ns_per_gradient: f64,
    image_size: u32,
    iso_rmse: f64,
    iso_psnr_db: f64,
    dvr_rmse: f64,
    dvr_psnr_db: f64,
    iso_ms: f64,
    dvr_ms: f64,
    // Columns a study before the interleaved frame times did not write.
    #[serde(default)]
    iso_ms_lo: Option<f64>,
    #[serde(default)]
    iso_ms_hi: Option<f64>,
    #[serde(default)]
    dvr_ms_lo: Option<f64>,
    #[serde(default)]
    dvr_ms_hi: Option<f64>,
    #[serde(default)]
    iso_rounds: Option<usize>,
    #[serde(default)]
    dvr_rounds: Option<usize>,
    #[serde(default)]
    iso_instructions: Option<f64>,
    #[serde(default)]
    iso_d1_misses: Option<f64>,
    #[serde(default)]
    iso_ll_misses: Option<f64>,
    #[serde(default)]
    dvr_instructions: Option<f64>,
    #[serde(default)]
    dvr_d1_misses: Option<f64>,
    #[serde(default)]
    dvr_ll_misses: Option<f64>,
}

impl Record {
    /// The row, its names resolved through their tables.
    fn row(self) -> Result<Row, String> {
        Ok(Row {
            signal: crate::named::parse::<Signal>(&self.signal)?.name(),
            lattice: self.lattice,
            filter: Named::name(crate::named::parse::<FilterKind>(&self.filter)?),
            method: self.method,
            gradient: Named::name(crate::named::parse::<GradientMethod>(&self.gradient)?),
            target_samples: self.target_samples,
            samples: self.samples,
            spacing: self.spacing,
            cc_spacing: self.cc_spacing,
            memory_bytes: self.memory_bytes,
            points: self.points,
            rmse: self.rmse,
            max_error: self.max_error,
            gradient_points: self.gradient_points,
            gradient_angle_rms_deg: self.gradient_angle_rms_deg,
            gradient_magnitude_rel: self.gradient_magnitude_rel,
            ns_per_sample: self.ns_per_sample,
            ns_per_gradient: self.ns_per_gradient,
            image_size: self.image_size,
            iso_rmse: self.iso_rmse,
            iso_psnr_db: self.iso_psnr_db,
            dvr_rmse: self.dvr_rmse,
            dvr_psnr_db: self.dvr_psnr_db,
            iso_ms: self.iso_ms,
            iso_ms_lo: self.iso_ms_lo.unwrap_or(self.iso_ms),
            iso_ms_hi: self.iso_ms_hi.unwrap_or(self.iso_ms),
            dvr_ms: self.dvr_ms,
            dvr_ms_lo: self.dvr_ms_lo.unwrap_or(self.dvr_ms),
            dvr_ms_hi: self.dvr_ms_hi.unwrap_or(self.dvr_ms),
            iso_rounds: self.iso_rounds.unwrap_or(1),
            dvr_rounds: self.dvr_rounds.unwrap_or(1),
            iso_instructions: self.iso_instructions,
            iso_d1_misses: self.iso_d1_misses,
            iso_ll_misses: self.iso_ll_misses,
            dvr_instructions: self.dvr_instructions,
            dvr_d1_misses: self.dvr_d1_misses,
            dvr_ll_misses: self.dvr_ll_misses,
        })
    }
}

/// The rows of `dir/study.csv`.
pub fn read_rows(dir: &Path) -> Result<Vec<Row>, StudyError> {
    let path = dir.join(files::CSV);
    let bad = |message: String| StudyError::Input {
        path: path.clone(),
        message,
    };
    let mut reader = csv::Reader::from_path(&path).map_err(|e| bad(e.to_string()))?;
    let mut rows = Vec::new();
    for (i, r) in reader.deserialize::<Record>().enumerate() {
        let r = r.map_err(|e| bad(e.to_string()))?;
        rows.push(r.row().map_err(|e| bad(format!("row {}: {e}", i + 1)))?);
    }
    if rows.is_empty() {
        return Err(bad(
            "no measurements (run `bravais study -o DIR` first)".into()
        ));
    }
    Ok(rows)
}

/// Redraws every chart of the study in `dir` from its CSV; returns the paths written.
pub fn replot(dir: &Path) -> Result<Vec<PathBuf>, StudyError> {
    let rows = read_rows(dir)?;
    let mut written = Vec::new();
    for chart in Chart::ALL {
        let path = dir.join(chart.file());
        plots::draw(chart, &rows, &path)?;
        written.push(path);
    }
    Ok(written)
}
