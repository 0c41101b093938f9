//! The real volumes in `../shared/data` load with their documented geometry, type and range.

use std::path::Path;

use bravais::volume::io::{self, LoadOptions, ReadOptions, load_raw};
use bravais::volume::{Normalize, VoxelType};

mod common;
use common::run::{bravais, ok, s};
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
        Expect {
            // Legacy VTK 1.0, BINARY, ASPECT_RATIO for the spacing, a trailing newline.
            file: "iron_protein/ironProt.vtk",
            dims: [68, 68, 68],
            voxel: VoxelType::U8,
            spacing: [1.0; 3],
            range: (0.0, 255.0),
            origin: Some([0.0; 3]),
        },
        Expect {
            // Inviwo .dat without spacing keys: spacing 1, origin 0.
            file: "hydrogen_atom/hydrogenatom.dat",
            dims: [128, 128, 128],
            voxel: VoxelType::U8,
            spacing: [1.0; 3],
            range: (0.0, 250.0),
            origin: Some([0.0; 3]),
        },
        Expect {
            // numpy C order, shape (256, 128, 128): x = the last axis.
            file: "stent/stent.npz",
            dims: [128, 128, 256],
            voxel: VoxelType::I16,
            spacing: [1.0; 3],
            range: (0.0, 2000.0),
            origin: Some([0.0; 3]),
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

#[test]
fn hydrogen_atom_reads_as_headerless_raw() {
    let Some(dir) = shared_data("hydrogen_atom_reads_as_headerless_raw") else {
        return;
    };
    let path = dir.join("hydrogen_atom/hydrogenatom.raw");
    let read = ReadOptions {
        raw: Some(io::RawSpec {
            dims: [128, 128, 128],
            elem: io::Elem::U8,
            big_endian: false,
            offset: 0,
            spacing: [1.0; 3],
        }),
        ..ReadOptions::default()
    };
    let opts = LoadOptions {
        normalize: Normalize::Fixed(0.0, 1.0),
        read: read.clone(),
        ..LoadOptions::default()
    };
    let v = io::load(&path, &opts).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(v.dims(), [128, 128, 128]);
    assert_eq!(v.voxel_type(), VoxelType::U8);
    assert_eq!(v.data_range(), (0.0, 250.0));
    let bytes = std::fs::read(&path).unwrap();
    let r = load_raw(&path, &read).unwrap();
    for i in [0usize, 1, 128 * 128 * 64 + 64 * 128 + 64, bytes.len() - 1] {
        assert_eq!(r.samples.get(i), bytes[i] as f64, "sample {i}");
    }
}

#[test]
fn every_shared_volume_renders() {
    let Some(dir) = shared_data("every_shared_volume_renders") else {
        return;
    };
    let out = tempfile::tempdir().unwrap();
    let files: [(&str, &[&str]); 9] = [
        ("tooth/tooth.nhdr", &[]),
        ("headsq/quarter.nhdr", &[]),
        ("mri_t1/T1.nii.gz", &[]),
        ("avg152t1/avg152T1_RL_nifti.nii.gz", &[]),
        ("engine/engine.nii.gz", &[]),
        ("iron_protein/ironProt.vtk", &[]),
        ("hydrogen_atom/hydrogenatom.dat", &[]),
        ("stent/stent.npz", &[]),
        (
            "hydrogen_atom/hydrogenatom.raw",
            &["--dims", "128,128,128", "--type", "u8"],
        ),
    ];
    for (i, (f, extra)) in files.iter().enumerate() {
        let png = out.path().join(format!("{i}.png"));
        let input = dir.join(f);
        let rest = ["--mode", "mip", "--size", "40x32", "-o", s(&png)];
        ok(&bravais(&[&["render", s(&input)], *extra, &rest].concat()));
        let img = bravais::compare::read_png(&png).unwrap();
        assert_eq!((img.width, img.height), (40, 32), "{f}");
        let px: Vec<&[u8]> = img.data.chunks(3).collect();
        assert!(
            px.iter().any(|p| *p != px[0]),
            "{f}: the render is one flat colour"
        );
    }
}
