#!/usr/bin/env python3
"""nibabel side of bravais' NIfTI cross-check (tests/peers.rs).

  nibabel_dump.py make OUTDIR          write synthetic NIfTI-1, NIfTI-2 and Analyze files with
                                       nibabel, print the names to open (both names of a pair)
  nibabel_dump.py dump IN OUT [IN OUT ...]
                                       write OUT.json and OUT.f64 for each IN
  nibabel_dump.py datadir              print the folder of nibabel's bundled test files

OUT.f64 holds get_fdata() (scl_slope/scl_inter applied) as little-endian float64 in x-fastest
(Fortran) order. OUT.json holds the shape, the voxel dtype, the scaling nibabel applied, and the
geometry bravais must report, from one 4x4 affine A:

* sform_code > 0: A = img.affine (nibabel's get_best_affine, which prefers the sform);
* else qform_code > 0: A = the qform (also img.affine unless sform_code < 0);
* else, and for Analyze files: A = diag(zooms), the NIfTI-1 standard's method 1. nibabel's
  img.affine is then its Analyze base affine (x flipped, origin at the centre), which bravais
  deliberately does not use; it is dumped as "nibabel_affine" for reference.

spacing = the lengths of A's first three columns, origin = A[:3, 3], direction = the columns
divided by their lengths (rows of the JSON "direction" = file axes x, y, z).
"""
import json
import os
import sys

import nibabel as nib
import numpy as np


def rotation(axis, angle):
    u = np.asarray(axis, float)
    u /= np.linalg.norm(u)
    k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) * np.cos(angle) + np.sin(angle) * k + (1 - np.cos(angle)) * np.outer(u, u)


def affine(rot, zooms, origin):
    a = np.eye(4)
    a[:3, :3] = rot @ np.diag(zooms)
    a[:3, 3] = origin
    return a


def make(outdir):
    rng = np.random.default_rng(7)
    shape = (7, 5, 6)
    files = []

    def save(name, arr, dtype, endian, aff=None, qform=None, sform=None, kind=nib.Nifti1Image):
        header_class = kind.header_class
        hdr = header_class(endianness=endian)
        img = kind(arr, np.eye(4) if aff is None else aff, hdr)
        img.set_data_dtype(dtype)
        if qform is not None:
            img.set_qform(qform[0], int(qform[1]))
        if sform is not None:
            img.set_sform(sform[0], int(sform[1]))
        path = f"{outdir}/{name}"
        nib.save(img, path)
        if kind in (nib.Nifti1Pair, nib.Nifti2Pair, nib.AnalyzeImage):
            # both names of the pair open it; nibabel names the header .hdr, the image .img
            stem, gz = (path[:-3], ".gz") if path.endswith(".gz") else (path, "")
            stem = stem[:-4]
            for ext in (".hdr", ".img"):
                assert os.path.exists(stem + ext + gz), stem + ext + gz
                files.append(stem + ext + gz)
        else:
            files.append(path)

    aff = np.diag([0.5, 2.0, 1.25, 1.0])
    aff[:3, 3] = [10.0, -20.0, 30.5]
    # big-endian int16 with scaling: float data stored as int16 make nibabel pick slope/inter;
    # qform and sform disagree in the translation, the sform wins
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

    # Orientation. An oblique sform (rotation about a skew axis, anisotropic voxels) with a
    # qform that says something else: the sform is the affine.
    obl = affine(rotation([0.3, -0.5, 1.0], 0.35), [0.9, 1.1, 2.5], [-80.25, 33.5, 12.0])
    qobl = affine(rotation([1.0, 0.2, 0.0], -0.6), [0.9, 1.1, 2.5], [5.0, 6.0, 7.0])
    save("oblique_sform.nii.gz", rng.integers(0, 4000, shape).astype(np.int16), np.int16, "<",
         obl, qform=(qobl, 1), sform=(obl, 2))
    # qform only, with a reflection (qfac = -1) and a rotation
    flip = affine(rotation([0.0, 0.4, 1.0], 1.2), [1.2, 0.7, 3.0], [1.0, -2.0, 50.0])
    flip[:3, 0] *= -1
    save("qform_flip.nii", rng.integers(0, 255, shape).astype(np.uint8), np.uint8, ">",
         flip, qform=(flip, 1), sform=(None, 0))
    # a sheared sform (only the sform can hold shear)
    shear = affine(np.eye(3), [1.0, 2.0, 3.0], [4.0, 5.0, 6.0])
    shear[0, 1] = 0.8
    save("sheared_sform.nii", rng.normal(0.0, 5.0, shape).astype(np.float32), np.float32, "<",
         shear, qform=(None, 0), sform=(shear, 3))
    # no transform at all: method 1
    save("no_transform.nii", rng.integers(0, 255, shape).astype(np.uint8), np.uint8, "<",
         qform=(None, 0), sform=(None, 0))

    # NIfTI-2, both byte orders, single files and a pair; oblique, scaled.
    save("ni2_le_f32.nii", rng.normal(0.0, 100.0, shape).astype(np.float32), np.float32, "<",
         obl, kind=nib.Nifti2Image)
    save("ni2_be_i16_scaled.nii.gz", rng.uniform(-7.5, 99.0, shape), np.int16, ">", obl,
         qform=(qobl, 2), sform=(obl, 1), kind=nib.Nifti2Image)
    save("ni2_be_qform.nii", rng.integers(0, 60000, shape).astype(np.uint16), np.uint16, ">",
         flip, qform=(flip, 1), sform=(None, 0), kind=nib.Nifti2Image)
    save("ni2_pair_u16.hdr", rng.integers(0, 60000, shape).astype(np.uint16), np.uint16, "<",
         obl, kind=nib.Nifti2Pair)
    # NIfTI-1 pairs: big-endian and scaled, and gzip-compressed (x.hdr.gz + x.img.gz)
    save("ni1_pair_be_scaled.img", rng.uniform(-3.0, 3.0, shape), np.int16, ">", aff,
         qform=(qobl, 1), sform=(aff, 2), kind=nib.Nifti1Pair)
    save("ni1_pair_gz.hdr.gz", rng.normal(0.0, 1.0, shape), np.float64, "<", flip,
         kind=nib.Nifti1Pair)
    # Analyze 7.5 (no NIfTI magic): samples and pixdim; geometry by method 1
    save("analyze_i16.hdr", rng.integers(-3000, 3000, shape).astype(np.int16), np.int16, ">",
         aff, kind=nib.AnalyzeImage)
    print("\n".join(files))


def geometry(img):
    hdr = img.header
    nifti = isinstance(hdr, nib.Nifti1Header)  # Nifti2Header derives from it
    s = int(hdr["sform_code"]) if nifti else 0
    q = int(hdr["qform_code"]) if nifti else 0
    if s > 0:
        a, source = np.asarray(img.affine, float), "sform"
        assert np.array_equal(a, hdr.get_sform())
    elif q > 0:
        a, source = np.asarray(hdr.get_qform(), float), "qform"
    else:
        zooms = [float(z) for z in hdr.get_zooms()[:3]]
        a, source = np.diag(zooms + [1.0]), "method 1"
    cols = a[:3, :3]
    spacing = np.linalg.norm(cols, axis=0)
    return {
        "source": source,
        "nifti2": isinstance(hdr, nib.Nifti2Header),
        "spacing": [float(v) for v in spacing],
        "origin": [float(v) for v in a[:3, 3]],
        "direction": [[float(v) for v in cols[:, i] / spacing[i]] for i in range(3)],
        "nibabel_affine": [[float(v) for v in row] for row in img.affine],
    }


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
    meta = {
        "shape": shape,
        "zooms": [float(z) for z in hdr.get_zooms()[:3]],
        "dtype": str(img.get_data_dtype()),
        "kind": img.get_data_dtype().kind,
        "itemsize": int(img.get_data_dtype().itemsize),
        "endianness": hdr.endianness,
        "slope": slope,
        "inter": inter,
        "min": float(data.min()),
        "max": float(data.max()),
    }
    meta.update(geometry(img))
    with open(out + ".json", "w") as f:
        json.dump(meta, f)
    data.ravel(order="F").astype("<f8").tofile(out + ".f64")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "make":
        make(sys.argv[2])
    elif sys.argv[1:] == ["datadir"]:
        print(os.path.join(os.path.dirname(nib.__file__), "tests", "data"))
    elif len(sys.argv) >= 4 and len(sys.argv) % 2 == 0 and sys.argv[1] == "dump":
        for i in range(2, len(sys.argv), 2):
            dump(sys.argv[i], sys.argv[i + 1])
    else:
        sys.exit(__doc__)
