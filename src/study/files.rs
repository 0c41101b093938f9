//! The files `bravais study` writes, by name: the one list the writers and the report's links
//! share. A new chart is a variant here and its drawing in `plots`.

/// Every measurement, one row per method and volume (the fields of [`Row`](super::results::Row)).
pub const CSV: &str = "study.csv";
/// The report: tables, links to the charts and the grid.
pub const MARKDOWN: &str = "study.md";
/// The image grid with error heatmaps.
pub const GRID: &str = "grid-ml.png";

/// A chart of the study.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Chart {
    /// Value RMSE against ns per value, with the Pareto front.
    ErrorVsCost,
    /// Value RMSE against sample count, per signal, with measured orders.
    ErrorVsSamples,
    /// Image RMSE against ms per frame, isosurface and DVR.
    ErrorVsFrame,
    /// Gradient RMS angle against sample count.
    GradientVsSamples,
}

impl Chart {
    /// Every chart, in the order they are written and listed.
    pub const ALL: [Chart; 4] = [
        Chart::ErrorVsCost,
        Chart::ErrorVsSamples,
        Chart::ErrorVsFrame,
        Chart::GradientVsSamples,
    ];

    /// The chart's file name.
    pub fn file(self) -> &'static str {
        match self {
            Chart::ErrorVsCost => "error-vs-cost.png",
            Chart::ErrorVsSamples => "error-vs-samples.png",
            Chart::ErrorVsFrame => "error-vs-frame.png",
            Chart::GradientVsSamples => "gradient-vs-samples.png",
        }
    }
}
