//! The renders the study collects for its image grid (Marschner–Lobb at the grid's count, every
//! method beside the analytic ground truth), and the heatmap scale the grid and the report
//! share. The `grid` writer draws them.

use super::method::Method;
use crate::compare::Rgb8;
use crate::lattice::Lattice;

/// The difference (levels of 255) at which the heatmap saturates to white.
pub const HEAT_FULL: u8 = 32;

/// One column of the grid: a method's isosurface and DVR renders, and the ground truth of its
/// lattice (none for the ground-truth column itself).
pub struct Column {
    pub label: String,
    pub iso: Rgb8,
    pub iso_truth: Option<Rgb8>,
    pub dvr: Rgb8,
    pub dvr_truth: Option<Rgb8>,
}

/// The renders collected for the grid.
#[derive(Default)]
pub struct GridImages {
    columns: Vec<Column>,
}

impl GridImages {
    /// Whether nothing was collected.
    pub fn is_empty(&self) -> bool {
        self.columns.is_empty()
    }

    /// The columns, ground truth first.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Adds one lattice's renders: its methods' images and the ground truth on its geometry (the
    /// first lattice added also gives the ground-truth column).
    pub fn add(
        &mut self,
        _lattice: Lattice,
        methods: &[Method],
        iso_truth: Rgb8,
        iso: Vec<Rgb8>,
        dvr_truth: Rgb8,
        dvr: Vec<Rgb8>,
    ) {
        if self.columns.is_empty() {
            self.columns.push(Column {
                label: "analytic (truth)".into(),
                iso: iso_truth.clone(),
                iso_truth: None,
                dvr: dvr_truth.clone(),
                dvr_truth: None,
            });
        }
        for ((m, i), d) in methods.iter().zip(iso).zip(dvr) {
            self.columns.push(Column {
                label: m.label(),
                iso: i,
                iso_truth: Some(iso_truth.clone()),
                dvr: d,
                dvr_truth: Some(dvr_truth.clone()),
            });
        }
    }
}
