//! Value windows a file recommends for display: DICOM's VOI LUT window (PS3.3 C.11.2.1.2,
//! `WindowCenter` (0028,1050), `WindowWidth` (0028,1051), `WindowCenterWidthExplanation`
//! (0028,1055), `VOILUTFunction` (0028,1056)).
//!
//! A window is given on the Modality LUT's output (HU for CT), the volume's raw values. Its
//! functions map a value `x` onto the display range `[y_min, y_max]`:
//!
//! * `LINEAR` (the default, C.11.2.1.2.1): `y_min` for `x ≤ c − ½ − (w − 1)/2`, `y_max` for
//!   `x > c − ½ + (w − 1)/2`, and between them
//!   `y = ((x − (c − ½)) / (w − 1) + ½)·(y_max − y_min) + y_min`, a straight line over
//!   `[c − ½ − (w − 1)/2, c − ½ + (w − 1)/2]` (the ½ puts the centre between two integer
//!   levels). `w ≥ 1`.
//! * `LINEAR_EXACT` (C.11.2.1.3.2): a straight line over `[c − w/2, c + w/2]`. `w > 0`.
//! * `SIGMOID` (C.11.2.1.3.1): `y = (y_max − y_min) / (1 + exp(−4(x − c)/w)) + y_min`. bravais
//!   draws it as its tangent at the centre, which has slope `1/w` of the range and so is
//!   `LINEAR_EXACT`'s line; [`ValueWindow::describe`] says so.
//!
//! [`ValueWindow::range`] gives the line's ends; a grey ramp stretched onto them
//! ([`crate::render::presets::windowed`]) is the window as DICOM viewers draw it, and is what
//! a first look's slice shows ([`crate::scene::FirstLook`]).

use serde::Serialize;

/// How a window maps values to grey (module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum WindowFunction {
    Linear,
    LinearExact,
    Sigmoid,
}

impl WindowFunction {
    /// The function `VOILUTFunction` names (`LINEAR` when empty), or `None` for a name the
    /// standard does not define.
    pub fn parse(s: &str) -> Option<WindowFunction> {
        match s.trim() {
            "" | "LINEAR" => Some(WindowFunction::Linear),
            "LINEAR_EXACT" => Some(WindowFunction::LinearExact),
            "SIGMOID" => Some(WindowFunction::Sigmoid),
            _ => None,
        }
    }
}

/// One window a file recommends, in raw values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ValueWindow {
    pub center: f64,
    pub width: f64,
    /// The file's explanation (`BONE`, `SOFT TISSUE`; empty when it gives none).
    pub explanation: String,
    pub function: WindowFunction,
}

impl ValueWindow {
    /// A window of `center` and `width`, or `None` when they are not finite or the width is
    /// below what `function` allows (1 for `LINEAR`, above 0 otherwise).
    pub fn new(
        center: f64,
        width: f64,
        explanation: String,
        function: WindowFunction,
    ) -> Option<ValueWindow> {
        let min_ok = match function {
            WindowFunction::Linear => width >= 1.0,
            _ => width > 0.0,
        };
        (center.is_finite() && width.is_finite() && min_ok).then_some(ValueWindow {
            center,
            width,
            explanation,
            function,
        })
    }

    /// The raw values at which the window's line reaches black and white (module
    /// documentation); `lo ≤ hi`, equal for a `LINEAR` window of width 1 (a threshold).
    pub fn range(&self) -> (f64, f64) {
        let (c, w) = (self.center, self.width);
        match self.function {
            WindowFunction::Linear => (c - 0.5 - (w - 1.0) / 2.0, c - 0.5 + (w - 1.0) / 2.0),
            WindowFunction::LinearExact | WindowFunction::Sigmoid => (c - w / 2.0, c + w / 2.0),
        }
    }

    /// The window's name for a person: its explanation, else `window N` (1-based).
    pub fn name(&self, index: usize) -> String {
        if self.explanation.is_empty() {
            format!("window {}", index + 1)
        } else {
            self.explanation.clone()
        }
    }

    /// One line for `info`: centre, width, the raw range drawn, the function.
    pub fn describe(&self, unit: &str) -> String {
        let (lo, hi) = self.range();
        let u = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        let function = match self.function {
            WindowFunction::Linear => "",
            WindowFunction::LinearExact => ", LINEAR_EXACT",
            WindowFunction::Sigmoid => ", SIGMOID drawn as its tangent at the centre",
        };
        format!(
            "centre {} width {} (black at {lo}{u}, white at {hi}{u}{function})",
            self.center, self.width
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(c: f64, w: f64, f: WindowFunction) -> ValueWindow {
        ValueWindow::new(c, w, String::new(), f).unwrap()
    }

    /// The LINEAR window of PS3.3 C.11.2.1.2.1, point by point: with c = 40, w = 400 the line
    /// runs from 39.5 − 199.5 = −160 to 39.5 + 199.5 = 239, and its value at c − ½ is half
    /// the range.
    #[test]
    fn the_linear_window_is_the_standards_line() {
        let win = w(40.0, 400.0, WindowFunction::Linear);
        assert_eq!(win.range(), (-160.0, 239.0));
        let (lo, hi) = win.range();
        let y = |x: f64| ((x - 39.5) / 399.0 + 0.5).clamp(0.0, 1.0);
        assert_eq!(y(lo), 0.0);
        assert_eq!(y(hi), 1.0);
        assert_eq!(y(39.5), 0.5);
        // a width of 1 is a threshold at c − ½
        assert_eq!(w(10.0, 1.0, WindowFunction::Linear).range(), (9.5, 9.5));
    }

    #[test]
    fn exact_and_sigmoid_windows_span_the_width() {
        assert_eq!(
            w(0.0, 2.0, WindowFunction::LinearExact).range(),
            (-1.0, 1.0)
        );
        // the sigmoid's tangent at c: slope 1/w, so it spans c ± w/2
        let s = 1.0 / (1.0 + (-4.0f64 * 1e-6 / 2.0).exp());
        assert!(((s - 0.5) / 1e-6 - 0.5).abs() < 1e-6);
        assert_eq!(w(0.0, 2.0, WindowFunction::Sigmoid).range(), (-1.0, 1.0));
    }

    #[test]
    fn widths_the_standard_forbids_are_refused() {
        assert!(ValueWindow::new(0.0, 0.5, String::new(), WindowFunction::Linear).is_none());
        assert!(ValueWindow::new(0.0, 0.0, String::new(), WindowFunction::LinearExact).is_none());
        assert!(ValueWindow::new(f64::NAN, 5.0, String::new(), WindowFunction::Linear).is_none());
        assert_eq!(
            WindowFunction::parse("SIGMOID"),
            Some(WindowFunction::Sigmoid)
        );
        assert_eq!(WindowFunction::parse(""), Some(WindowFunction::Linear));
        assert_eq!(WindowFunction::parse("GAMMA"), None);
    }
}
