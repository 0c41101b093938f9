//! The CC B-splines against scipy.ndimage: a Python snippet writes a random 40³ volume as `.npy`
//! and evaluates `scipy.ndimage.map_coordinates(order=3)` and `order=2` (prefilter on, the
//! exact recursive B-spline prefilter of Unser 1999) at random points; bravais reads the same
//! file and evaluates its tricubic and triquadratic B-splines at the same points.
//!
//! The two differ only in the boundary the prefilter assumes (scipy: mirror, bravais: clamped,
//! `prepare::prefilter`), whose effect decays by the filter's pole (`√3 − 2`, `√8 − 3`) per
//! sample into the volume; 12 samples in, it is below 1e-6 of the data range, so the points are
//! drawn from the inner 16³ and must agree to 1e-5.
//!
//! Without python3, numpy and scipy the test skips with a message, except under `CI=true`,
//! where it fails.

use std::process::{Command, Stdio};

use bravais::recon::FilterKind;
use bravais::recon::build::{Inputs, SamplerVisitor, dispatch};
use bravais::recon::{GradientMethod, Sampler};
use bravais::volume::io::{LoadOptions, load};
use glam::Vec3;

mod common;
use common::available;

const SCRIPT: &str = r#"
import json, sys
import numpy as np
from scipy import ndimage

out = sys.argv[1]
rng = np.random.default_rng(2026)
vol = rng.random((40, 40, 40)).astype(np.float64)   # [z, y, x]
np.save(out + '/vol.npy', vol.astype(np.float32))
pts = rng.uniform(12.0, 28.0, size=(500, 3))          # (x, y, z) index coordinates
coords = pts[:, ::-1].T                                # map_coordinates wants (z, y, x)
res = {'points': pts.tolist()}
for order in (3, 2):
    res[str(order)] = ndimage.map_coordinates(vol.astype(np.float32).astype(np.float64),
                                              coords, order=order, mode='mirror').tolist()
print(json.dumps(res))
"#;

struct Values(Vec<Vec3>);
impl SamplerVisitor for Values {
    type Output = Vec<f32>;
    fn visit<S: Sampler>(self, s: &S) -> Vec<f32> {
        self.0.iter().map(|&p| s.value(p)).collect()
    }
}

#[test]
fn the_cc_b_splines_match_scipy_ndimage_inside_the_volume() {
    let test = "the_cc_b_splines_match_scipy_ndimage_inside_the_volume";
    let ok = Command::new("python3")
        .args(["-c", "import numpy, scipy"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !available(
        test,
        ok,
        "python3 with numpy and scipy is not available (pip install scipy)",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new("python3")
        .arg("-c")
        .arg(SCRIPT)
        .arg(dir.path())
        .stderr(Stdio::inherit())
        .output()
        .expect("run python3");
    assert!(out.status.success(), "the scipy snippet failed");
    let res: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pts: Vec<Vec3> = res["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let p: Vec<f32> = serde_json::from_value(p.clone()).unwrap();
            Vec3::new(p[0], p[1], p[2])
        })
        .collect();
    let opts = LoadOptions {
        normalize: bravais::volume::Normalize::Fixed(0.0, 1.0),
        ..LoadOptions::default()
    };
    let vol = load(&dir.path().join("vol.npy"), &opts).unwrap();
    assert_eq!(vol.dims(), [40, 40, 40]);
    assert_eq!(vol.origin(), [0.0; 3]);
    assert_eq!(vol.spacing(), [1.0; 3]);
    for (order, filter) in [
        ("3", FilterKind::TricubicBSpline),
        ("2", FilterKind::TriquadraticBSpline),
    ] {
        let want: Vec<f64> = serde_json::from_value(res[order].clone()).unwrap();
        let got = dispatch(
            &Inputs::of(&vol),
            filter,
            GradientMethod::Filter,
            Values(pts.clone()),
        )
        .unwrap();
        let worst = got
            .iter()
            .zip(&want)
            .map(|(g, w)| (*g as f64 - w).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "{filter}: largest difference to scipy {worst:.2e} over {} points",
            pts.len()
        );
        assert!(
            worst < 1e-5,
            "{filter}: differs from scipy.ndimage by {worst:.2e}"
        );
    }
}
