//! The errors of `bravais study`: an output that cannot be written, a chart that cannot be drawn,
//! a study that cannot be read back (`--replot`).

use std::path::PathBuf;

/// Errors of `bravais study`.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("{}: cannot write the study here: {source} (choose another directory with -o DIR)", path.display())]
    Output {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: cannot draw the plot: {message}", path.display())]
    Plot { path: PathBuf, message: String },
    #[error("{}: cannot read the study: {message}", path.display())]
    Input { path: PathBuf, message: String },
}
