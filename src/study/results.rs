//! The study's results: one [`Row`] per method and volume, the finished [`Study`] that holds
//! them, and the queries over rows that several outputs share (a method's series, its measured
//! order, the counts and methods present).

use serde::Serialize;

use super::config::Config;
use super::fit::loglog_slope;
use super::grid_images::GridImages;
use super::method::Method;
use crate::lattice::Lattice;

/// One measurement: one method on one volume. Every field is a column of `study.csv`.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub signal: &'static str,
    pub lattice: Lattice,
    pub filter: &'static str,
    pub method: String,
    pub gradient: &'static str,
    /// The requested sample count.
    pub target_samples: usize,
    /// Samples actually stored (all cosets).
    pub samples: usize,
    /// Coset spacing `h`.
    pub spacing: f64,
    /// CC-equivalent spacing `h_cc` (cube root of the volume per sample).
    pub cc_spacing: f64,
    /// Bytes of sample storage.
    pub memory_bytes: usize,
    pub points: usize,
    pub rmse: f64,
    pub max_error: f64,
    /// Points whose exact gradient is large enough for an angle (≥ 1 % of its RMS).
    pub gradient_points: usize,
    pub gradient_angle_rms_deg: f64,
    pub gradient_magnitude_rel: f64,
    /// ns per value, 8-lane packets on camera rays, one thread.
    pub ns_per_sample: f64,
    /// ns per gradient, the same packets.
    pub ns_per_gradient: f64,
    pub image_size: u32,
    /// Isosurface render vs the analytic one: RMSE over R, G, B (0..255).
    pub iso_rmse: f64,
    /// `10 log10(255²/MSE)`; identical images get the bound of a one-level difference in one
    /// channel of one pixel (see `renders::psnr_bound`), so every value is finite.
    pub iso_psnr_db: f64,
    pub dvr_rmse: f64,
    pub dvr_psnr_db: f64,
    /// Frame time on all cores, ms: the median of the interleaved rounds, phase-corrected by
    /// the metronome ([`super::timing`]); for `analytic` (the ground truth, not timed in
    /// rounds) its one frame.
    pub iso_ms: f64,
    /// The interval of `iso_ms` ([`super::interval`]).
    pub iso_ms_lo: f64,
    pub iso_ms_hi: f64,
    pub dvr_ms: f64,
    pub dvr_ms_lo: f64,
    pub dvr_ms_hi: f64,
    /// Rounds timed (iso, DVR).
    pub iso_rounds: usize,
    pub dvr_rounds: usize,
    /// Counted per reconstructed sample on the reduced frame ([`super::counted`]), on the rows
    /// of the counted sample count and signal: instructions, first-level data misses and
    /// last-level misses, iso and DVR.
    pub iso_instructions: Option<f64>,
    pub iso_d1_misses: Option<f64>,
    pub iso_ll_misses: Option<f64>,
    pub dvr_instructions: Option<f64>,
    pub dvr_d1_misses: Option<f64>,
    pub dvr_ll_misses: Option<f64>,
}

impl Row {
    /// The row's method.
    pub fn method(&self) -> Method {
        Method::new(self.lattice, self.filter.parse().expect("a filter name"))
    }
}

/// A finished study.
pub struct Study {
    pub config: Config,
    pub rows: Vec<Row>,
    /// Wall time of the whole study, seconds.
    pub seconds: f64,
    /// The image grid's renders.
    pub grid: GridImages,
    /// The metronome's median frame, ms: the unit the frame times were corrected to.
    pub metronome_ms: f64,
    /// Why no frame was counted, when none was ([`super::counted`]).
    pub counted_skipped: Option<String>,
}

/// The methods of the rows, in study order ([`Method::all`]).
pub fn methods_of(rows: &[Row]) -> Vec<Method> {
    let mut out: Vec<Method> = Method::all();
    out.retain(|m| rows.iter().any(|r| r.method() == *m));
    out
}

/// The requested sample counts of the rows, ascending.
pub fn counts_of(rows: &[Row]) -> Vec<usize> {
    let mut c: Vec<usize> = rows.iter().map(|r| r.target_samples).collect();
    c.sort_unstable();
    c.dedup();
    c
}

/// One method's rows on one signal, by ascending sample count.
pub fn series<'a>(rows: &'a [Row], signal: &str, m: &Method) -> Vec<&'a Row> {
    let mut s: Vec<&Row> = rows
        .iter()
        .filter(|r| r.signal == signal && r.method() == *m)
        .collect();
    s.sort_by_key(|r| r.samples);
    s
}

/// The measured order of `m` on `signal`: slope of log RMSE against log `h_cc` over the rows
/// whose requested count is in `counts`.
pub fn order(rows: &[Row], signal: &str, m: &Method, counts: &[usize]) -> Option<f64> {
    let s: Vec<&Row> = series(rows, signal, m)
        .into_iter()
        .filter(|r| counts.contains(&r.target_samples))
        .collect();
    let h: Vec<f64> = s.iter().map(|r| r.cc_spacing).collect();
    let e: Vec<f64> = s.iter().map(|r| r.rmse).collect();
    loglog_slope(&h, &e)
}
