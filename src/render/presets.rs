//! Transfer-function presets and the value window that maps them onto the data.
//!
//! Every preset is a piecewise-linear function on the unit interval; a window `[lo, hi]` stretches
//! it onto the normalised data values, point by point: `v ↦ lo + v·(hi − lo)`. The window
//! `[0, 1]` leaves a preset as it is, a narrower one spends the same colours on a smaller value
//! range (the window/level of CT viewers), and moving the window shifts which values are seen.
//! The scene's own transfer function is the first preset, so the window applies to it as well.

use super::transfer::{ControlPoint, TfError, TransferFunction};

fn cp(value: f32, rgba: [f32; 4]) -> ControlPoint {
    ControlPoint { value, rgba }
}

/// The built-in presets, by name (colours are linear RGB, alpha per opacity unit).
pub fn builtin() -> Vec<(&'static str, TransferFunction)> {
    let clear = [0.0; 4];
    let tf = |points| TransferFunction::new(points).expect("built-in presets are valid");
    vec![
        // Transparent black to opaque white.
        ("grey", tf(vec![cp(0.0, clear), cp(1.0, [1.0; 4])])),
        // CT-like: faint soft tissue, then opaque bone.
        (
            "ct",
            tf(vec![
                cp(0.0, clear),
                cp(0.25, clear),
                cp(0.33, [0.85, 0.45, 0.3, 0.03]),
                cp(0.45, [0.9, 0.6, 0.45, 0.03]),
                cp(0.55, [1.0, 0.9, 0.8, 0.0]),
                cp(0.65, [1.0, 0.95, 0.85, 0.5]),
                cp(1.0, [1.0, 1.0, 1.0, 0.9]),
            ]),
        ),
        // Moreland's cool-to-warm diverging map, opacity rising with the value.
        (
            "cool-warm",
            tf(vec![
                cp(0.0, [0.085, 0.133, 0.552, 0.0]),
                cp(0.5, [0.730, 0.730, 0.730, 0.1]),
                cp(1.0, [0.468, 0.001, 0.024, 0.6]),
            ]),
        ),
        // One opaque band in the middle of the window: a soft isosurface in DVR.
        (
            "band",
            tf(vec![
                cp(0.0, clear),
                cp(0.4, clear),
                cp(0.5, [1.0, 0.85, 0.6, 0.9]),
                cp(0.6, clear),
                cp(1.0, clear),
            ]),
        ),
    ]
}

/// `tf` stretched onto the window `[lo, hi]` (`lo < hi`): each control point's value `v`
/// becomes `lo + v·(hi − lo)`, colours unchanged, so the order of the points is kept.
pub fn windowed(tf: &TransferFunction, lo: f32, hi: f32) -> Result<TransferFunction, TfError> {
    let w = hi - lo;
    TransferFunction::new(
        tf.points
            .iter()
            .map(|p| cp(lo + p.value * w, p.rgba))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_window_keeps_a_preset_and_others_stretch_it() {
        for (name, tf) in builtin() {
            assert_eq!(windowed(&tf, 0.0, 1.0).unwrap(), tf, "{name}");
            let w = windowed(&tf, 0.3, 0.5).unwrap();
            for v in [0.0f32, 0.1, 0.25, 0.5, 0.77, 1.0] {
                let (a, b) = (tf.eval(v), w.eval(0.3 + 0.2 * v));
                for c in 0..4 {
                    assert!((a[c] - b[c]).abs() < 1e-5, "{name} at {v}: {a:?} vs {b:?}");
                }
            }
        }
    }

    #[test]
    fn presets_have_distinct_names_and_some_transparency() {
        let p = builtin();
        let mut names: Vec<_> = p.iter().map(|(n, _)| *n).collect();
        names.dedup();
        assert_eq!(names.len(), p.len());
        for (name, tf) in &p {
            assert_eq!(tf.eval(0.0)[3], 0.0, "{name} hides the lowest values");
        }
    }
}
