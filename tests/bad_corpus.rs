//! The malformed-input corpus, end to end: every file under `tests/data/bad/` (volume files of
//! every format and scene files, each wrong in one way; `make.py` there wrote them) goes through
//! the command line, and each run must
//!
//! - exit with code 2, print nothing on stdout and exactly one line on stderr,
//!   `bravais: error: ` and then the file's name (the scene's, or the volume's it names);
//! - say what is wrong (the case's needle, case-insensitive);
//! - never panic, and leave no output file (nor a temporary one) behind.
//!
//! A volume file is tried with `info`, `render` and `convert`; a scene with `render`. Every file
//! in the folder must have a case here, so a new file cannot go unchecked. A folder is a case
//! too (a DICOM series is a folder; so is a Zarr store).

use std::path::{Path, PathBuf};

mod common;
use common::run::{bravais_env, file_error};

/// `(file, file the message names, needle)`: the message must start with the named file and
/// contain `needle`. A detached header's message names the data file that is wrong. Files used
/// as companions (`raw-short.raw`) are inputs too: alone they lack a layout.
const VOLUMES: &[(&str, &str, &str)] = &[
    ("nrrd-magic.nrrd", "nrrd-magic.nrrd", "magic"),
    (
        "nrrd-no-sizes.nrrd",
        "nrrd-no-sizes.nrrd",
        "'sizes' is missing",
    ),
    ("nrrd-short-data.nrrd", "nrrd-short-data.nrrd", "too short"),
    ("nrrd-type.nrrd", "nrrd-type.nrrd", "quaternion"),
    ("nrrd-encoding.nrrd", "nrrd-encoding.nrrd", "encoding"),
    ("nrrd-gzip-corrupt.nrrd", "nrrd-gzip-corrupt.nrrd", "gzip"),
    ("nrrd-dimension-5.nrrd", "nrrd-dimension-5.nrrd", "5D"),
    ("nrrd-negative-size.nrrd", "nrrd-negative-size.nrrd", "'-3'"),
    // a missing NRRD data file: the header's message, naming the data file and the folder
    // searched (as Teem looks it up)
    (
        "nrrd-missing-data.nhdr",
        "nrrd-missing-data.nhdr",
        "'no-such-file.raw' not found in",
    ),
    (
        "nrrd-zero-spacing.nrrd",
        "nrrd-zero-spacing.nrrd",
        "spacing",
    ),
    ("nrrd-huge.nrrd", "nrrd-huge.nrrd", "2147483647"),
    ("nrrd-memory.nrrd", "nrrd-memory.nrrd", "memory"),
    (
        "nrrd-bravais-mismatch.nrrd",
        "nrrd-bravais-mismatch.nrrd",
        "bravais.lattice",
    ),
    ("nifti-truncated.nii", "nifti-truncated.nii", "348 bytes"),
    ("nifti-magic.nii", "nifti-magic.nii", "magic"),
    ("nifti-dim0.nii", "nifti-dim0.nii", "dim[0]"),
    ("nifti-complex.nii", "nifti-complex.nii", "complex64"),
    ("nifti-offset.nii", "nifti-offset.nii", "vox_offset"),
    ("nifti-pixdim.nii", "nifti-pixdim.nii", "pixdim"),
    ("nifti-corrupt.nii.gz", "nifti-corrupt.nii.gz", "gzip"),
    ("nifti-short-data.nii", "nifti-short-data.nii", "too short"),
    ("vtk-polydata.vtk", "vtk-polydata.vtk", "POLYDATA"),
    (
        "vtk-no-dimensions.vtk",
        "vtk-no-dimensions.vtk",
        "DIMENSIONS",
    ),
    ("vtk-short.vtk", "vtk-short.vtk", "too short"),
    ("vtk-type.vtk", "vtk-type.vtk", "bitfield"),
    ("vtk-ascii-word.vtk", "vtk-ascii-word.vtk", "banana"),
    ("vtk-header.vtk", "vtk-header.vtk", "legacy VTK"),
    ("mhd-no-dimsize.mha", "mhd-no-dimsize.mha", "DimSize"),
    ("mhd-type.mha", "mhd-type.mha", "MET_QUATERNION"),
    ("mhd-missing-data.mhd", "no-such-file.raw", "cannot open"),
    ("mhd-ndims-4.mha", "mhd-ndims-4.mha", "4D image"),
    ("mhd-zlib-corrupt.mha", "mhd-zlib-corrupt.mha", "corrupt"),
    ("dat-no-file.dat", "dat-no-file.dat", "ObjectFileName"),
    ("dat-resolution.dat", "dat-resolution.dat", "Resolution"),
    ("dat-format.dat", "dat-format.dat", "COMPLEX"),
    ("dat-short.dat", "raw-short.raw", "too short"),
    ("raw-short.raw", "raw-short.raw", "--dims"),
    ("npy-magic.npy", "npy-magic.npy", "magic"),
    ("npy-not-dict.npy", "npy-not-dict.npy", "not a dict"),
    ("npy-complex.npy", "npy-complex.npy", "complex"),
    ("npy-4d.npy", "npy-4d.npy", "4-D"),
    ("npy-short.npy", "npy-short.npy", "too short"),
    ("npz-empty.npz", "npz-empty.npz", "no array"),
    ("dicom-truncated.dcm", "dicom-truncated.dcm", "truncated"),
    ("dicom-not-dicom.dcm", "dicom-not-dicom.dcm", "DICM"),
    ("dicom-rgb.dcm", "dicom-rgb.dcm", "colour"),
    (
        "dicom-empty-folder",
        "dicom-empty-folder",
        "without DICOM files",
    ),
    (
        "zarr-bad-json.zarr",
        "zarr-bad-json.zarr/.zarray",
        "not valid JSON",
    ),
    ("zarr-2d.zarr", "zarr-2d.zarr", "2-D array"),
    ("zarr-codec.zarr", "zarr-codec.zarr/.zarray", "\"lzma\""),
    (
        "zarr-corrupt.zarr",
        "zarr-corrupt.zarr",
        "chunk 0.0.0 does not decode",
    ),
    ("zarr-dtype.zarr", "zarr-dtype.zarr/zarr.json", "complex64"),
    ("zarr-group.zarr", "zarr-group.zarr", "multiscales"),
];

/// `(scene, file the message names, needle)`.
const SCENES: &[(&str, &str, &str)] = &[
    ("scene-syntax.toml", "scene-syntax.toml", "unclosed table"),
    ("scene-unknown-key.toml", "scene-unknown-key.toml", "modee"),
    ("scene-type.toml", "scene-type.toml", "expected f32"),
    ("scene-mode.toml", "scene-mode.toml", "xray"),
    (
        "scene-filter-lattice.toml",
        "scene-filter-lattice.toml",
        "box-spline",
    ),
    (
        "scene-step-negative.toml",
        "scene-step-negative.toml",
        "render.step",
    ),
    ("scene-step-nan.toml", "scene-step-nan.toml", "render.step"),
    (
        "scene-size-zero.toml",
        "scene-size-zero.toml",
        "render.size",
    ),
    ("scene-fov-180.toml", "scene-fov-180.toml", "camera.fov"),
    (
        "scene-distance.toml",
        "scene-distance.toml",
        "camera.distance",
    ),
    (
        "scene-termination.toml",
        "scene-termination.toml",
        "render.termination",
    ),
    (
        "scene-transfer-order.toml",
        "scene-transfer-order.toml",
        "transfer.points",
    ),
    (
        "scene-transfer-alpha.toml",
        "scene-transfer-alpha.toml",
        "outside [0, 1]",
    ),
    (
        "scene-transfer-empty.toml",
        "scene-transfer-empty.toml",
        "transfer.points",
    ),
    (
        "scene-both-volumes.toml",
        "scene-both-volumes.toml",
        "not both",
    ),
    ("scene-samples.toml", "scene-samples.toml", "volume.samples"),
    (
        "scene-missing-volume.toml",
        "no-such-volume.nrrd",
        "cannot open",
    ),
    ("scene-bad-volume.toml", "nrrd-short-data.nrrd", "too short"),
    (
        "scene-nan-volume.toml",
        "nrrd-nan-values.nrrd",
        "non-finite",
    ),
    ("scene-bricks.toml", "scene-bricks.toml", "volume.bricks"),
    (
        "scene-non-finite.toml",
        "scene-non-finite.toml",
        "volume.non_finite",
    ),
    ("scene-projection.toml", "scene-projection.toml", "fisheye"),
    ("scene-lattice.toml", "scene-lattice.toml", "hcp"),
    ("scene-shading.toml", "scene-shading.toml", "toon"),
    ("scene-not-utf8.toml", "scene-not-utf8.toml", "utf-8"),
];

fn corpus() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bad"))
}

/// Runs bravais with `args` in a fresh output folder and checks the failure (module doc).
fn expect_failure(args: &[&str], names: &Path, needle: &str, out: &Path) {
    let what = format!("bravais {}", args.join(" "));
    let run = bravais_env(args, &[("BRAVAIS_MAX_MEMORY", "256M")]);
    file_error(&run, &what, names, needle);
    let left: Vec<_> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "{what}: left files behind: {left:?}");
}

/// Files that are valid but refused on request: `(file, extra arguments, needle)`. NaN samples
/// are no data by default; `--non-finite error` refuses them.
const REFUSED_ON_REQUEST: &[(&str, &[&str], &str)] = &[(
    "nrrd-nan-values.nrrd",
    &["--non-finite", "error"],
    "non-finite",
)];

#[test]
fn every_file_in_the_corpus_has_a_case() {
    let mut listed: Vec<&str> = VOLUMES.iter().map(|c| c.0).collect();
    listed.extend(REFUSED_ON_REQUEST.iter().map(|c| c.0));
    // Files only scenes name.
    listed.extend(SCENES.iter().map(|c| c.0));
    let mut missing = Vec::new();
    for e in std::fs::read_dir(corpus()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if name != "make.py" && !listed.contains(&name.as_str()) {
            missing.push(name);
        }
    }
    assert!(
        missing.is_empty(),
        "corpus files without a case: {missing:?}"
    );
    assert!(
        listed.len() >= 40,
        "the corpus must hold at least 40 inputs"
    );
    for name in listed {
        assert!(corpus().join(name).exists(), "case without a file: {name}");
    }
}

#[test]
fn malformed_volume_files_fail_cleanly_everywhere() {
    for (file, names, needle) in VOLUMES {
        let path = corpus().join(file);
        let p = path.to_str().unwrap();
        let out = tempfile::tempdir().unwrap();
        let png = out.path().join("out.png");
        let nrrd = out.path().join("out.nrrd");
        let names = corpus().join(names);
        expect_failure(&["info", p], &names, needle, out.path());
        expect_failure(
            &["render", p, "-o", png.to_str().unwrap(), "--size", "8x8"],
            &names,
            needle,
            out.path(),
        );
        expect_failure(
            &["convert", p, nrrd.to_str().unwrap(), "--lattice", "bcc"],
            &names,
            needle,
            out.path(),
        );
    }
}

#[test]
fn files_refused_on_request_fail_cleanly_and_load_without_it() {
    for (file, extra, needle) in REFUSED_ON_REQUEST {
        let path = corpus().join(file);
        let p = path.to_str().unwrap();
        let out = tempfile::tempdir().unwrap();
        let png = out.path().join("out.png");
        let nrrd = out.path().join("out.nrrd");
        expect_failure(&[&["info", p], *extra].concat(), &path, needle, out.path());
        expect_failure(
            &[
                &["render", p, "-o", png.to_str().unwrap(), "--size", "8x8"],
                *extra,
            ]
            .concat(),
            &path,
            needle,
            out.path(),
        );
        expect_failure(
            &[
                &["convert", p, nrrd.to_str().unwrap(), "--lattice", "bcc"],
                *extra,
            ]
            .concat(),
            &path,
            needle,
            out.path(),
        );
        // Without the request the file opens: its NaN and infinity are no data.
        let run = bravais_env(&["info", p], &[]);
        assert!(
            run.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
}

#[test]
fn malformed_scene_files_fail_cleanly() {
    for (file, names, needle) in SCENES {
        let path = corpus().join(file);
        let out = tempfile::tempdir().unwrap();
        let png = out.path().join("out.png");
        expect_failure(
            &[
                "render",
                path.to_str().unwrap(),
                "-o",
                png.to_str().unwrap(),
            ],
            &corpus().join(names),
            needle,
            out.path(),
        );
    }
}
