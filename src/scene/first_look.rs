//! A first look at a volume opened without a scene: isovalue, value window and transfer
//! function chosen from the volume's histogram ([`Histogram`]), and the scene that reproduces
//! them, printed so that it can be pasted into a file and changed.
//!
//! The rules (on normalised values, no data left out):
//!
//! * **isovalue** `t`: Otsu's threshold, the split of the histogram into background and object
//!   with the largest between-class variance. CT air against tissue, a skull-stripped MRI
//!   against its zero background, an engine block against air all split there; a fixed 0.5 of
//!   the range does not (the shared stent CT holds 90 % of its samples below 0.07 of its range).
//! * **top** `p`: the 99.5th percentile of the samples at or above `t`, a maximum that a few hot
//!   voxels (metal, noise) do not move.
//! * **window** (the value range a transfer function is stretched onto,
//!   [`presets::windowed`]): DVR and iso `(t − (p − t)/4, p)`, so that the default DVR
//!   function, transparent over the first fifth of its window, turns opaque from `t` on; MIP
//!   `(t, p)`, background black; MinIP, average and slices `(q₀.₅, q₉₉.₅)`, the 0.5th and 99.5th
//!   percentiles of all samples. A file that recommends display windows (DICOM
//!   WindowCenter/WindowWidth, [`crate::volume::window`]) gives slices its first instead, as a
//!   DICOM viewer opens the file.
//! * **transfer function**: the mode's default stretched onto its window (for iso, DVR's,
//!   which the viewer shows when it switches to DVR).
//!
//! A volume whose samples are all equal (or all no data) has no threshold, and keeps the
//! defaults.

use std::path::Path;

use crate::render::{Mode, TransferFunction, presets};
use crate::volume::Volume;
use crate::volume::histogram::Histogram;
use crate::volume::window::ValueWindow;

/// What a first look chose from the histogram (normalised values).
#[derive(Clone, Debug, PartialEq)]
pub struct FirstLook {
    /// Otsu's threshold: the isovalue.
    pub iso: f32,
    /// The 99.5th percentile of the samples at or above [`FirstLook::iso`].
    pub top: f32,
    /// The 0.5th and 99.5th percentiles of all samples.
    pub spread: (f32, f32),
    /// The first display window the file recommends, normalised ([`Volume::windows`]).
    pub file_window: Option<(f32, f32)>,
}

/// The narrowest window a first look gives (one histogram bin).
const MIN_WIDTH: f32 = 1.0 / Histogram::BINS as f32;

impl FirstLook {
    /// The first look at `volume`, or `None` when its histogram has no threshold. For integer
    /// samples the isovalue is moved to the nearest half-integer raw value (the middle between
    /// two levels, which is also where the histogram's split lies up to a bin).
    pub fn of(volume: &Volume) -> Option<FirstLook> {
        let mut f = FirstLook::from_histogram(&Histogram::of(volume))?;
        if volume.voxel_type().type_range().is_some() {
            let (lo, hi) = volume.data_range();
            let raw = (volume.to_raw(f.iso as f64).floor() + 0.5).clamp(lo, hi);
            f.iso = volume.to_normalized(raw) as f32;
        }
        f.file_window = volume
            .windows()
            .first()
            .map(|w| normalized_window(volume, w));
        Some(f)
    }

    /// The transfer-function shape on `[0, 1]` a first look stretches onto its window: the
    /// mode's default ([`super::default_transfer`]); for iso, which shows none, DVR's, so that
    /// the viewer switching to DVR shows the object.
    pub fn shape(mode: Mode) -> TransferFunction {
        let m = if mode == Mode::Iso { Mode::Dvr } else { mode };
        TransferFunction::new(super::default_transfer(m))
            .expect("the default transfer functions are valid")
    }

    /// The first look a histogram gives (module documentation).
    pub fn from_histogram(h: &Histogram) -> Option<FirstLook> {
        let iso = h.otsu()?;
        let top = h
            .percentile_above(iso, 0.995)
            .unwrap_or(1.0)
            .max(iso + MIN_WIDTH);
        let lo = h.percentile(0.005)?;
        let hi = h.percentile(0.995)?.max(lo + MIN_WIDTH);
        Some(FirstLook {
            iso,
            top,
            spread: (lo, hi),
            file_window: None,
        })
    }

    /// The value window for `mode` (module documentation); `lo < hi`.
    pub fn window(&self, mode: Mode) -> (f32, f32) {
        match mode {
            Mode::Dvr | Mode::Iso => (self.iso - (self.top - self.iso) / 4.0, self.top),
            Mode::Mip => (self.iso, self.top),
            Mode::Slice => self.file_window.unwrap_or(self.spread),
            Mode::Minip | Mode::Average => self.spread,
        }
    }

    /// `shape` (a transfer function on `[0, 1]`, the mode's default) stretched onto the window
    /// of `mode`.
    pub fn transfer(&self, mode: Mode, shape: &TransferFunction) -> TransferFunction {
        let (lo, hi) = self.window(mode);
        presets::windowed(shape, lo, hi).unwrap_or_else(|_| shape.clone())
    }

    /// A scene that renders what this first look chose: the volume `path`, the mode, and the
    /// isovalue (iso) or transfer function `tf` (the other modes) in the file's own values
    /// (`values = "raw"`), each
    /// number printed with the fewest digits that read back to the same normalised `f32`, so
    /// that the pasted scene renders the same image.
    pub fn scene_text(
        &self,
        volume: &Volume,
        path: &Path,
        mode: Mode,
        tf: &TransferFunction,
    ) -> String {
        let raw = |x: f32| shortest_raw(volume, x);
        // Absolute, but symlinks kept: a linked NRRD header finds its data beside the link.
        let shown = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let mut s = String::new();
        s.push_str("[volume]\n");
        s.push_str(&format!(
            "path = {}\n",
            toml::Value::String(shown.display().to_string())
        ));
        s.push_str("[render]\n");
        s.push_str(&format!("mode = \"{mode}\"\n"));
        s.push_str("values = \"raw\"\n");
        if mode == Mode::Iso {
            s.push_str(&format!("iso = {}  # Otsu's threshold\n", raw(self.iso)));
            return s;
        }
        s.push_str("[transfer]\n");
        if let (Mode::Slice, Some(_), Some(w)) = (mode, self.file_window, volume.windows().first())
        {
            s.push_str(&format!(
                "# the file's display window {}: centre {} width {}\n",
                w.name(0),
                w.center,
                w.width
            ));
        }
        s.push_str("points = [\n");
        for p in &tf.points {
            let [r, g, b, a] = p.rgba;
            s.push_str(&format!("  [{}, {r}, {g}, {b}, {a}],\n", raw(p.value)));
        }
        s.push_str("]\n");
        s
    }
}

/// A file's display window on normalised values: the ends of its line
/// ([`ValueWindow::range`]), `lo < hi` (a threshold, `LINEAR` of width 1, is a step of 10⁻⁶).
pub fn normalized_window(volume: &Volume, w: &ValueWindow) -> (f32, f32) {
    let (lo, hi) = w.range();
    let lo = volume.to_normalized(lo) as f32;
    (lo, (volume.to_normalized(hi) as f32).max(lo + 1e-6))
}

/// The raw value of normalised `x`, printed with the fewest decimals (up to 17) that map back
/// to `x` exactly as a scene's `values = "raw"` maps it (`to_normalized`, then `f32`).
pub fn shortest_raw(volume: &Volume, x: f32) -> String {
    let v = volume.to_raw(x as f64);
    for decimals in 0..=17 {
        let text = format!("{v:.decimals$}");
        if let Ok(back) = text.parse::<f64>()
            && volume.to_normalized(back) as f32 == x
        {
            // TOML floats need a fractional part or exponent.
            return if text.contains('.') {
                text
            } else {
                format!("{text}.0")
            };
        }
    }
    format!("{v:?}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_put_the_threshold_where_each_mode_starts_to_show() {
        let f = FirstLook {
            iso: 0.2,
            top: 0.6,
            spread: (0.01, 0.7),
            file_window: None,
        };
        let (lo, hi) = f.window(Mode::Dvr);
        // The default DVR function is transparent over the first fifth of its window.
        assert!((lo + 0.2 * (hi - lo) - 0.2).abs() < 1e-6);
        assert_eq!(f.window(Mode::Mip), (0.2, 0.6));
        assert_eq!(f.window(Mode::Average), (0.01, 0.7));
        assert_eq!(f.window(Mode::Slice), (0.01, 0.7));
        // a file's own window is the slices' first look, and only theirs
        let g = FirstLook {
            file_window: Some((0.3, 0.4)),
            ..f
        };
        assert_eq!(g.window(Mode::Slice), (0.3, 0.4));
        assert_eq!(g.window(Mode::Average), (0.01, 0.7));
    }

    #[test]
    fn a_bimodal_histogram_gives_a_threshold_between_the_modes() {
        let mut v = vec![0.05f32; 9000];
        v.extend((0..1000).map(|i| 0.5 + 0.4 * i as f32 / 1000.0));
        let f = FirstLook::from_histogram(&Histogram::from_values(v)).unwrap();
        assert!(f.iso > 0.05 && f.iso < 0.5, "{f:?}");
        assert!(f.top > 0.88 && f.top <= 0.9, "{f:?}");
        assert!(FirstLook::from_histogram(&Histogram::from_values([0.3f32; 10])).is_none());
    }
}
