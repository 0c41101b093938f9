#!/usr/bin/env python3
"""nibabel side of bravais' NIfTI cross-check (tests/peers.rs).

  nibabel_dump.py make OUTDIR          write synthetic NIfTI-1 files with nibabel
  nibabel_dump.py dump IN OUT [IN OUT ...]
                                       write OUT.json and OUT.f64 for each IN.nii[.gz]

OUT.json holds the shape, the zooms (pixdim 1..3), the voxel dtype, the scaling nibabel applied
and the origin by bravais' rule (qoffset if qform_code > 0, else the sform translation if
sform_code > 0, else 0). OUT.f64 holds get_fdata() (scl_slope/scl_inter applied) as
little-endian float64 in x-fastest (Fortran) order.
"""
import json
import sys

import nibabel as nib
import numpy as np


def make(outdir):
    rng = np.random.default_rng(7)
    shape = (7, 5, 6)
    files = []

    def save(name, arr, dtype, endian, affine=None, qform=None, sform=None):
        hdr = nib.Nifti1Header(endianness=endian)
        img = nib.Nifti1Image(arr, np.eye(4) if affine is None else affine, hdr)
        img.set_data_dtype(dtype)
        if qform is not None:
            img.set_qform(qform[0], int(qform[1]))
        if sform is not None:
            img.set_sform(sform[0], int(sform[1]))
        path = f"{outdir}/{name}"
        nib.save(img, path)
        files.append(path)

    aff = np.diag([0.5, 2.0, 1.25, 1.0])
    aff[:3, 3] = [10.0, -20.0, 30.5]
    # big-endian int16 with scaling: float data stored as int16 make nibabel pick slope/inter
    other = aff.copy()
    other[:3, 3] = [1.0, 2.0, 3.0]
    save("be_i16_scaled.nii.gz", rng.uniform(-1000.5, 3000.25, shape), np.int16, ">", aff,
         qform=(aff, 1), sform=(other, 2))
    save("be_u16.nii", rng.integers(0, 65535, shape).astype(np.uint16), np.uint16, ">", aff)
    save("le_f32.nii", rng.normal(0.0, 100.0, shape).astype(np.float32), np.float32, "<")
    save("le_u8_scaled.nii.gz", rng.uniform(-1.0, 1.0, shape), np.uint8, "<", aff)
    save("be_f64.nii.gz", rng.normal(0.0, 1e6, shape), np.float64, ">")
    save("le_i8.nii", rng.integers(-128, 127, shape).astype(np.int8), np.int8, "<")
    save("be_i32.nii", rng.integers(-(2**31), 2**31 - 1, shape).astype(np.int32), np.int32, ">")
    save("le_u32.nii.gz", rng.integers(0, 2**32 - 1, shape).astype(np.uint32), np.uint32, "<")
    # a single time point (dim[0] = 4, dim[4] = 1)
    save("le_i16_4d.nii.gz", rng.integers(-5000, 5000, shape + (1,)).astype(np.int16), np.int16, "<")
    # sform only (qform_code 0): the origin comes from the sform translation
    sf = np.diag([1.5, 1.5, 1.5, 1.0])
    sf[:3, 3] = [-90.0, -126.0, -72.0]
    save("sform_only.nii", rng.integers(0, 255, shape).astype(np.uint8), np.uint8, ">",
         sf, qform=(None, 0), sform=(sf, 4))
    print("\n".join(files))


def dump(path, out):
    img = nib.load(path)
    hdr = img.header
    data = np.asarray(img.get_fdata(dtype=np.float64))
    shape = list(data.shape)
    while len(shape) > 3 and shape[-1] == 1:
        shape.pop()
    data = data.reshape(shape, order="F")
    # nibabel moves the scaling from the header to the array proxy when loading
    slope = float(img.dataobj.slope)
    inter = float(img.dataobj.inter)
    if int(hdr["qform_code"]) > 0:
        origin = [float(hdr["qoffset_x"]), float(hdr["qoffset_y"]), float(hdr["qoffset_z"])]
    elif int(hdr["sform_code"]) > 0:
        origin = [float(hdr["srow_x"][3]), float(hdr["srow_y"][3]), float(hdr["srow_z"][3])]
    else:
        origin = [0.0, 0.0, 0.0]
    meta = {
        "shape": shape,
        "zooms": [float(z) for z in hdr.get_zooms()[:3]],
        "dtype": str(img.get_data_dtype()),
        "kind": img.get_data_dtype().kind,
        "itemsize": int(img.get_data_dtype().itemsize),
        "endianness": hdr.endianness,
        "slope": slope,
        "inter": inter,
        "origin": origin,
        "min": float(data.min()),
        "max": float(data.max()),
    }
    with open(out + ".json", "w") as f:
        json.dump(meta, f)
    data.ravel(order="F").astype("<f8").tofile(out + ".f64")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "make":
        make(sys.argv[2])
    elif len(sys.argv) >= 4 and len(sys.argv) % 2 == 0 and sys.argv[1] == "dump":
        for i in range(2, len(sys.argv), 2):
            dump(sys.argv[i], sys.argv[i + 1])
    else:
        sys.exit(__doc__)
