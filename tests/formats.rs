//! The real volumes in `../shared/data` load with their documented geometry, type and range.

use std::path::Path;

use bravais::volume::io::{self, LoadOptions, ReadOptions, load_raw};
use bravais::volume::{Normalize, VoxelType};

mod common;
use common::shared_data;

struct Expect {
    file: &'static str,
    dims: [usize; 3],
    voxel: VoxelType,
    spacing: [f64; 3],
    range: (f64, f64),
    origin: Option<[f64; 3]>,
}

fn check(dir: &Path, e: &Expect) {
    let path = dir.join(e.file);
    let opts = LoadOptions {
        normalize: Normalize::Fixed(0.0, 1.0),
        ..LoadOptions::default()
    };
    let v = io::load(&path, &opts).unwrap_or_else(|err| panic!("{err}"));
    assert_eq!(v.dims(), e.dims, "{}", e.file);
    assert_eq!(v.voxel_type(), e.voxel, "{}", e.file);
    for k in 0..3 {
        assert!(
            (v.spacing()[k] - e.spacing[k]).abs() < 1e-5,
            "{}: spacing {:?}, want {:?}",
            e.file,
            v.spacing(),
            e.spacing
        );
    }
    assert_eq!(v.data_range(), e.range, "{}", e.file);
    if let Some(o) = e.origin {
        for (k, want) in o.iter().enumerate() {
            assert!(
                (v.origin()[k] - want).abs() < 1e-4,
                "{}: origin {:?}",
                e.file,
                v.origin()
            );
        }
    }
    // The default load normalises the data range to [0, 1].
    let n = io::load(&path, &LoadOptions::default()).unwrap();
    let (lo, hi) = n
        .values()
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert_eq!((lo, hi), (0.0, 1.0), "{}", e.file);
}

#[test]
fn real_volumes_load_with_documented_geometry() {
    let Some(dir) = shared_data("real_volumes_load_with_documented_geometry") else {
        return;
    };
    let all = [
        Expect {
            file: "tooth/tooth.nhdr",
            dims: [103, 94, 161],
            voxel: VoxelType::U16,
            spacing: [1.0; 3],
            range: (0.0, 1300.0),
            origin: Some([0.0; 3]),
        },
        Expect {
            file: "headsq/quarter.nhdr",
            dims: [64, 64, 93],
            voxel: VoxelType::I16,
            spacing: [3.2, 3.2, 1.5],
            range: (0.0, 3926.0),
            origin: Some([0.0; 3]),
        },
        Expect {
            file: "mri_t1/T1.nii.gz",
            dims: [124, 160, 140],
            voxel: VoxelType::U8,
            // the sform (code 2, slightly oblique): column lengths 1 + 1e-8..3e-8
            spacing: [1.0; 3],
            range: (0.0, 252.0),
            // nibabel's img.affine translation (the sform; the qform has the same offset)
            origin: Some([-64.89823914, -110.43114471, -27.92553902]),
        },
        Expect {
            file: "avg152t1/avg152T1_RL_nifti.nii.gz",
            dims: [91, 109, 91],
            voxel: VoxelType::U8,
            spacing: [2.0; 3],
            range: (0.0, 255.0),
            // qform_code 0, sform_code 4: the sform translation.
            origin: Some([-90.0, -126.0, -72.0]),
        },
        Expect {
            file: "engine/engine.nii.gz",
            dims: [256, 256, 128],
            voxel: VoxelType::U8,
            spacing: [1.0; 3],
            range: (0.0, 255.0),
            origin: Some([-127.0, -127.0, -64.0]),
        },
    ];
    for e in &all {
        check(&dir, e);
    }
}

#[test]
fn tooth_is_big_endian_and_headsq_slices_are_in_order() {
    let Some(dir) = shared_data("tooth_is_big_endian_and_headsq_slices_are_in_order") else {
        return;
    };
    // Tooth: the first samples decoded big-endian, straight from the raw file.
    let raw = std::fs::read(dir.join("tooth/tooth.raw")).unwrap();
    let t = load_raw(&dir.join("tooth/tooth.nhdr"), &ReadOptions::default()).unwrap();
    for i in [0usize, 1, 777, 103 * 94 * 80 + 51, 103 * 94 * 161 - 1] {
        let want = u16::from_be_bytes([raw[2 * i], raw[2 * i + 1]]) as f64;
        assert_eq!(t.samples.get(i), want, "tooth sample {i}");
    }
    // headsq: slice k (0-based) comes from quarter.(k+1), little-endian.
    let h = load_raw(&dir.join("headsq/quarter.nhdr"), &ReadOptions::default()).unwrap();
    for k in [0usize, 9, 10, 92] {
        let s = std::fs::read(dir.join(format!("headsq/quarter.{}", k + 1))).unwrap();
        for i in [0usize, 2080, 4095] {
            let want = i16::from_le_bytes([s[2 * i], s[2 * i + 1]]) as f64;
            assert_eq!(
                h.samples.get(k * 4096 + i),
                want,
                "headsq slice {k} sample {i}"
            );
        }
    }
}
