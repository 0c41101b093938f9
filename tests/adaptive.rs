//! The adaptive step (`--adaptive-step`, `render.adaptive_step`), end to end: off by default
//! and then invisible; exact where the medium is uniform (a sample standing for `w` steps of
//! opacity `α` has opacity `1 − (1 − α)^w`, which is what `w` equal steps composite to);
//! identical to the fixed step where no macrocell is sparse; close to it on Marschner–Lobb, with
//! fewer samples reconstructed; refused where it cannot run.

use std::path::Path;

mod common;
use common::run::{bravais, error_line, json, s};

/// A DVR scene of Marschner–Lobb on `lattice` at 64×64 with the transfer function `points`,
/// unshaded, written into `dir`.
fn scene(dir: &Path, lattice: &str, points: &str, extra: &str) -> String {
    let path = dir.join(format!("{lattice}.toml"));
    std::fs::write(
        &path,
        format!(
            "[volume]\nsignal = \"ml\"\nlattice = \"{lattice}\"\nsamples = 200000\n\
             [render]\nmode = \"dvr\"\nsize = [64, 64]\n{extra}\n\
             [lighting]\nshading = \"none\"\n[transfer]\npoints = {points}\n"
        ),
    )
    .unwrap();
    s(&path).to_string()
}

fn render(scene: &str, png: &Path, args: &[&str]) -> serde_json::Value {
    let mut a = vec!["render", scene, "-o", s(png), "--json"];
    a.extend_from_slice(args);
    json(&bravais(&a))
}

fn has_effect(v: &serde_json::Value, name: &str) -> bool {
    v["effects"].as_array().unwrap().iter().any(|e| e == name)
}

/// A transfer function of one colour and one low opacity (1/200 per h_cc, so 1 − √(1 − 1/200)
/// ≈ 1/400 per step of ½) is a uniform medium whatever the field: every cell is sparse, and the
/// strided frame composites what the fixed one does, up to rounding.
#[test]
fn a_uniform_medium_is_composited_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let tf = "[[0.0, 0.9, 0.6, 0.3, 0.005], [1.0, 0.9, 0.6, 0.3, 0.005]]";
    for lattice in ["cc", "bcc", "fcc"] {
        let sc = scene(dir.path(), lattice, tf, "");
        let v = render(&sc, &dir.path().join("a.png"), &["--adaptive-step"]);
        assert!(has_effect(&v, "adaptive-step"), "{v}");
        let a = &v["adaptive_step"];
        let err = &a["error"];
        assert!(err["max_abs"].as_u64().unwrap() <= 1, "{lattice}: {a}");
        // Three samples in four are strided (less at the ends of rays).
        let (kept, strided) = (
            v["samples"].as_u64().unwrap(),
            v["strided_samples"].as_u64().unwrap(),
        );
        let fixed = a["fixed_samples"].as_u64().unwrap();
        assert_eq!(
            kept + strided,
            fixed,
            "{lattice}: every sample is accounted for: {v}"
        );
        assert!(
            strided as f64 > 0.70 * fixed as f64,
            "{lattice}: {strided} of {fixed} strided"
        );
    }
}

/// Off by default: no effect, no report, no strided sample. On, with a transfer function that
/// is nowhere sparse (a step from zero to opacity 0.5 per h_cc, so a cell's largest opacity is
/// 0 or 0.5), the image is the fixed step's bit for bit.
#[test]
fn without_sparse_cells_nothing_changes() {
    let dir = tempfile::tempdir().unwrap();
    let tf = "[[0.0, 0.0, 0.0, 0.0, 0.0], [0.3, 0.0, 0.0, 0.0, 0.0], [0.3, 1.0, 0.8, 0.5, 0.5], \
              [1.0, 1.0, 1.0, 1.0, 0.5]]";
    let sc = scene(dir.path(), "bcc", tf, "");
    let (off, on) = (dir.path().join("off.png"), dir.path().join("on.png"));
    let v = render(&sc, &off, &[]);
    assert!(!has_effect(&v, "adaptive-step"));
    assert!(v.get("adaptive_step").is_none());
    assert_eq!(v["strided_samples"], 0);
    let w = render(&sc, &on, &["--adaptive-step"]);
    assert!(has_effect(&w, "adaptive-step"));
    assert_eq!(w["strided_samples"], 0, "{w}");
    assert_eq!(w["samples"], v["samples"]);
    assert_eq!(w["adaptive_step"]["error"]["max_abs"], 0);
    assert_eq!(std::fs::read(&off).unwrap(), std::fs::read(&on).unwrap());
}

/// The default DVR ramp on Marschner–Lobb, shaded, from the scene key: fewer samples
/// reconstructed, and the image within 1 % RMSE of the fixed step's.
#[test]
fn marschner_lobb_stays_close_with_fewer_samples() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ml.toml");
    std::fs::write(
        &path,
        "[volume]\nsignal = \"ml\"\nlattice = \"bcc\"\nsamples = 200000\n\
         [render]\nmode = \"dvr\"\nsize = [96, 96]\nadaptive_step = true\n\
         [lighting]\nshading = \"phong\"\n",
    )
    .unwrap();
    let v = render(s(&path), &dir.path().join("ml.png"), &[]);
    let a = &v["adaptive_step"];
    let fixed = a["fixed_samples"].as_u64().unwrap();
    let kept = v["samples"].as_u64().unwrap();
    assert!(kept < fixed, "{v}");
    assert!(v["strided_samples"].as_u64().unwrap() > 0);
    let rmse = a["error"]["rmse"].as_f64().unwrap();
    assert!(rmse < 2.55, "RMSE {rmse} of 255 against the fixed step");
}

#[test]
fn where_it_cannot_run_it_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scene(
        dir.path(),
        "cc",
        "[[0.0, 1.0, 1.0, 1.0, 0.01], [1.0, 1.0, 1.0, 1.0, 0.01]]",
        "",
    );
    let png = dir.path().join("x.png");
    for (args, needle) in [
        (vec!["--mode", "iso"], "applies to mode dvr"),
        (vec!["--no-skip"], "--no-skip"),
        (vec!["--reference"], "--reference"),
        (vec!["--backend", "gpu"], "--backend cpu"),
    ] {
        let mut a = vec!["render", &sc, "-o", s(&png), "--adaptive-step"];
        a.extend_from_slice(&args);
        let line = error_line(&bravais(&a), &format!("{args:?}"));
        assert!(line.contains(needle), "{args:?}: {line}");
        assert!(!png.exists(), "{args:?}: nothing is written");
    }
}
