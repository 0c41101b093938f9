//! Cross-check of the numpy reader against numpy itself: a Python snippet writes `.npy` files
//! of every dtype bravais reads (both byte orders, C and Fortran order, format versions 1.0 to
//! 3.0, a 4-D shape with a size-1 axis) and `.npz` archives (`np.savez`, `np.savez_compressed`),
//! and prints, for each file, the dims bravais should report and the samples in x-fastest order
//! as numpy indexes them (`arr[z, y, x]` for C order, `arr[x, y, z]` for Fortran order).
//!
//! Without python3 and numpy the test skips with a message, except under `CI=true`, where it
//! fails.

use std::process::{Command, Stdio};

use bravais::volume::VoxelType;
use bravais::volume::io::{ReadOptions, load_raw};

mod common;
use common::available;

const SCRIPT: &str = r#"
import json, sys
import numpy as np
from numpy.lib import format as npf

out = sys.argv[1]
perm = np.random.default_rng(7).permutation(60)
base = {
    'u1': perm * 4, 'i1': perm - 30,
    'u2': perm * 1000, 'i2': (perm - 30) * 1000,
    'u4': perm * 70000000, 'i4': (perm - 30) * 70000000,
    'u8': perm * 2**50, 'i8': (perm - 30) * 2**50,
    'f4': (perm - 30) * 0.25, 'f8': perm * 0.5 - 7.25,
}
listing = []

def expect(path, arr, fortran):
    if fortran:
        X, Y, Z = arr.shape
        at = lambda x, y, z: arr[x, y, z]
    else:
        Z, Y, X = arr.shape
        at = lambda x, y, z: arr[z, y, x]
    vals = [at(x, y, z).item() for z in range(Z) for y in range(Y) for x in range(X)]
    listing.append({'file': path, 'dims': [X, Y, Z], 'kind': arr.dtype.kind,
                    'itemsize': arr.dtype.itemsize, 'values': vals})

for code, v in base.items():
    for bo in ('|' if code.endswith('1') else '<>'):
        a = v.astype(np.dtype(bo + code)).reshape(5, 4, 3)
        for fortran in (False, True):
            arr = np.asfortranarray(a) if fortran else np.ascontiguousarray(a)
            p = '%s/%s_%s_%s.npy' % (out, code, 'big' if bo == '>' else 'little', 'F' if fortran else 'C')
            np.save(p, arr)
            with open(p, 'rb') as fh:
                npf.read_magic(fh)
                assert npf.read_array_header_1_0(fh)[1] == fortran
            expect(p, arr, fortran)

a = base['i4'].astype('>i4').reshape(5, 4, 3)
for version in ((2, 0), (3, 0)):
    for fortran in (False, True):
        arr = np.asfortranarray(a) if fortran else a
        p = '%s/v%d_%s.npy' % (out, version[0], 'F' if fortran else 'C')
        with open(p, 'wb') as f:
            npf.write_array(f, arr, version=version)
        expect(p, arr, fortran)

a4 = base['f4'].astype('<f4').reshape(1, 5, 4, 3)
p = out + '/four_d.npy'
np.save(p, a4)
expect(p, a4[0], False)

c = base['u2'].astype('<u2').reshape(5, 4, 3)
f = np.asfortranarray(base['f8'].astype('>f8').reshape(5, 4, 3))
p = out + '/compressed.npz'
np.savez_compressed(p, c)
expect(p, c, False)
p = out + '/stored_two.npz'
np.savez(p, f, c)
expect(p, f, True)
p = out + '/named.npz'
np.savez_compressed(p, volume=f)
expect(p, f, True)

print(json.dumps(listing))
"#;

fn numpy_available() -> bool {
    Command::new("python3")
        .args(["-c", "import numpy"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

#[test]
fn numpy_written_arrays_read_like_numpy() {
    let test = "numpy_written_arrays_read_like_numpy";
    if !available(
        test,
        numpy_available(),
        "python3 with numpy is not available (pip install numpy)",
    ) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new("python3")
        .arg("-c")
        .arg(SCRIPT)
        .arg(dir.path())
        .output()
        .expect("run python3");
    assert!(
        out.status.success(),
        "the numpy script failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let listing: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(listing.len(), 44, "files the script wrote");
    for e in &listing {
        let file = e["file"].as_str().unwrap();
        let v = load_raw(file.as_ref(), &ReadOptions::default())
            .unwrap_or_else(|err| panic!("{file}: {err}"));
        let dims: Vec<usize> = e["dims"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d.as_u64().unwrap() as usize)
            .collect();
        assert_eq!(v.dims.to_vec(), dims, "{file}: dims");
        assert_eq!(v.spacing, [1.0; 3], "{file}: spacing");
        assert_eq!(v.origin, [0.0; 3], "{file}: origin");
        let want_type = match (e["kind"].as_str().unwrap(), e["itemsize"].as_u64().unwrap()) {
            ("u", 1) => VoxelType::U8,
            ("i", 1) => VoxelType::I8,
            ("u", 2) => VoxelType::U16,
            ("i", 2) => VoxelType::I16,
            ("u", 4) => VoxelType::U32,
            ("i", 4) => VoxelType::I32,
            ("f", 4) => VoxelType::F32,
            _ => VoxelType::F64,
        };
        assert_eq!(v.samples.voxel_type(), want_type, "{file}: voxel type");
        let want: Vec<f64> = e["values"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let ours: Vec<f64> = (0..v.samples.len()).map(|i| v.samples.get(i)).collect();
        assert_eq!(ours, want, "{file}: samples in x-fastest order");
    }
}
