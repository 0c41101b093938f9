//! The structure docs/ARCHITECTURE.md describes, checked on the source: layers point one way,
//! `main.rs` stays a thin command line, and a filter lives in its module, the filter table and
//! its WGSL function only.

use std::path::{Path, PathBuf};

const SRC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/src");

/// Every `.rs` and `.wgsl` file under `dir`.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(files(&p));
        } else if p.extension().is_some_and(|x| x == "rs" || x == "wgsl") {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// The lines of `path` that are code (not comments).
fn code(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(str::trim)
        .filter(|l| !l.starts_with("//"))
        .map(String::from)
        .collect()
}

#[test]
fn the_volume_layer_imports_nothing_above_it() {
    for f in files(&Path::new(SRC).join("volume")) {
        for l in code(&f) {
            for above in [
                "crate::recon",
                "crate::prepare",
                "crate::render",
                "crate::scene",
                "crate::gpu",
                "crate::study",
                "crate::cmd",
            ] {
                assert!(!l.contains(above), "{} uses {above}: `{l}`", f.display());
            }
        }
    }
}

#[test]
fn main_only_parses_and_dispatches() {
    let n = code(&Path::new(SRC).join("main.rs")).len();
    assert!(n <= 200, "main.rs has {n} lines of code");
}

/// The files that name any of `names` (case-sensitive), relative to `src/`.
fn naming(names: &[&str]) -> Vec<String> {
    files(Path::new(SRC))
        .into_iter()
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            names.iter().any(|n| text.contains(n))
        })
        .map(|f| f.strip_prefix(SRC).unwrap().display().to_string())
        .collect()
}

#[test]
fn each_box_spline_is_named_in_its_module_the_table_and_its_wgsl_function_only() {
    // (its type and module, its WGSL function, its module's file)
    for (rust, wgsl, module) in [
        (
            ["BccBoxSpline", "box_spline::"],
            "bcc_box_spline",
            "recon/box_spline.rs",
        ),
        (
            ["BccQuinticBoxSpline", "box_quintic::"],
            "bcc_quintic_box_spline",
            "recon/box_quintic.rs",
        ),
        (
            ["FccSixBoxSpline", "box_six::"],
            "fcc_six_direction_box_spline",
            "recon/box_six.rs",
        ),
    ] {
        assert_eq!(
            naming(&rust),
            [module, "recon/mod.rs"],
            "{module}: a filter's type is named in its module and the filter table only"
        );
        assert_eq!(
            naming(&[wgsl]),
            ["gpu/shaders/filters.wgsl", "recon/mod.rs"],
            "{wgsl}: a filter's WGSL function is named in filters.wgsl and the filter table only"
        );
    }
}
