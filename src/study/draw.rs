//! Drawing helpers the charts and the image grid share: the embedded font, plotters over an RGB
//! buffer, and writing the buffer as PNG.
//!
//! Text uses DejaVu Sans, embedded through the `dejavu` crate and registered with plotters'
//! `ab_glyph` backend, so a picture looks the same on any machine (no system fonts are read).

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

use super::error::StudyError;
use crate::compare::Rgb8;

/// The font family the study registers (DejaVu Sans).
pub const FONT: &str = "sans-serif";

/// A plotters drawing area over an RGB buffer.
pub type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Registers [`FONT`] with plotters (once per process).
pub fn fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("the embedded DejaVu Sans is a valid font"));
    });
}

/// Draws text (or anything) onto an existing image with plotters.
pub fn label(
    img: &mut Rgb8,
    draw: impl FnOnce(&Area<'_>) -> Result<(), String>,
) -> Result<(), String> {
    fonts();
    let (w, h) = (img.width, img.height);
    let root = BitMapBackend::with_buffer(&mut img.data, (w, h)).into_drawing_area();
    draw(&root)?;
    root.present().map_err(|e| e.to_string())
}

/// Writes a `w×h` RGB buffer to `path` as PNG.
pub fn write_png(path: &Path, w: u32, h: u32, rgb: &[u8]) -> Result<(), StudyError> {
    crate::render::film::write_rgb8_png(path, w, h, rgb, true).map_err(|e| StudyError::Output {
        path: path.to_path_buf(),
        source: e,
    })
}
