#!/usr/bin/env python3
"""Peers' side of bravais' orientation cross-check (tests/orientation.rs).

  orientation.py make OUTDIR
      Writes one physical volume (three asymmetric Gaussian blobs in patient space, 0..1000)
      with five peers, each in its own storage order and patient convention, and prints a JSON
      list of {"name", "path"}:
        nifti     nibabel, NIfTI-1 with an sform that permutes and flips the axes (RAS+)
        dicom     pydicom, an axial CT series in patient LPS (rows to the left, columns
                  posterior)
        oblique   pydicom, the same box turned 15 deg about S and 10 deg about R, resampled
        nrrd      pynrrd, space left-posterior-superior, axes permuted and z flipped
        mha       SimpleITK, MetaImage (ITK's LPS)
  orientation.py windowed OUTDIR
      The axial DICOM series of `make` with two display windows (WindowCenter, WindowWidth,
      WindowCenterWidthExplanation); prints {"path", "windows": [{"center", "width",
      "explanation"}]} as pydicom reads them back.
  orientation.py codes FORMAT PATH
      nibabel's axis codes (aff2axcodes) of the peer's RAS affine, e.g. LPS.
  orientation.py expect FORMAT PATH PLANE VIEW.json W H OUT.f64
      The image a viewer shows of PATH at bravais' pixel grid: VIEW.json gives only where the
      image's centre lies and its scale (`center`, `half_height`), and the plane; the image's
      orientation is the radiological convention computed here (axial: patient right on the
      screen's left, anterior up; coronal: right on the left, superior up; sagittal: anterior on
      the left, superior up), and the value at each pixel centre is read from the peer's array
      through the peer's own affine (nibabel's `affine`; for DICOM, NRRD and MetaImage the
      LPS affine from IPP/IOP, `space directions`, GetDirection, negated in x and y), linearly
      interpolated (scipy.ndimage.map_coordinates, order 1). NaN outside the volume. Writes
      H x W float64, row 0 at the top. A tenth argument `voi=K` (DICOM only) passes the values
      through pydicom's apply_voi_lut with window K of the first file, scaled to 0..1 by the
      output range pydicom gives (what a DICOM viewer shows, as a fraction of white).
"""
import json
import os
import sys

import numpy as np

SHAPE = (40, 48, 36)  # samples along R, A, S of the base grid
SPACING = (2.0, 2.0, 2.5)  # mm
CENTER = np.array([4.0, -6.0, 10.0])  # world centre of the box (RAS, mm)
BLOBS = [  # centre (RAS, relative to CENTER), sigma (mm), height
    ((14.0, 0.0, 0.0), 6.0, 1000.0),  # toward the patient's right
    ((0.0, 18.0, 6.0), 5.0, 700.0),  # anterior and a little superior
    ((-8.0, -10.0, 16.0), 7.0, 500.0),  # left, posterior, superior
]


def field(p):
    """The physical signal at RAS points p (..., 3)."""
    v = np.zeros(p.shape[:-1])
    for c, s, h in BLOBS:
        d = p - (CENTER + np.array(c))
        v += h * np.exp(-np.sum(d * d, axis=-1) / (2 * s * s))
    return v


def rotation(axis, deg):
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    i, j = [(1, 2), (0, 2), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def grid(axes, spacing, shape):
    """World origin of sample 0 for a box centred on CENTER whose index axes point along the
    unit RAS vectors `axes` (rows), and the sample positions (shape + (3,))."""
    axes = np.asarray(axes, float)
    extent = (np.array(shape) - 1) * np.array(spacing)
    origin = CENTER - 0.5 * (extent[:, None] * axes).sum(axis=0)
    idx = np.stack(np.meshgrid(*[np.arange(n) for n in shape], indexing="ij"), axis=-1)
    pts = origin + (idx * np.array(spacing)) @ axes
    return origin, pts


LPS = np.diag([-1.0, -1.0, 1.0])


WINDOWS = {  # two display windows on the blobs' 0..1000
    "WindowCenter": [300.0, 40.0],
    "WindowWidth": [600.0, 400.0],
    "WindowCenterWidthExplanation": ["BLOBS", "SOFT TISSUE"],
}


def write_dicom(folder, axes_ras, spacing, shape, windows=None):
    """An axial-ish series: x = columns along axes_ras[0], y = rows along axes_ras[1], slices
    along axes_ras[2]."""
    import pydicom
    from pydicom.dataset import Dataset, FileMetaDataset
    from pydicom.uid import ExplicitVRLittleEndian, generate_uid

    os.makedirs(folder, exist_ok=True)
    origin, pts = grid(axes_ras, spacing, shape)
    vals = np.rint(field(pts)).astype(np.int16)  # [x, y, z]
    row_lps = LPS @ axes_ras[0]
    col_lps = LPS @ axes_ras[1]
    uid = generate_uid()
    for k in range(shape[2]):
        meta = FileMetaDataset()
        meta.MediaStorageSOPClassUID = "1.2.840.10008.5.1.4.1.1.2"
        meta.MediaStorageSOPInstanceUID = generate_uid()
        meta.TransferSyntaxUID = ExplicitVRLittleEndian
        ds = Dataset()
        ds.file_meta = meta
        ds.SOPClassUID = meta.MediaStorageSOPClassUID
        ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
        ds.StudyInstanceUID = "1.2.826.0.1.3680043.8.498.2"
        ds.SeriesInstanceUID = uid
        ds.Modality = "CT"
        ds.PatientPosition = "HFS"
        ds.Rows, ds.Columns = shape[1], shape[0]
        ds.SamplesPerPixel = 1
        ds.PhotometricInterpretation = "MONOCHROME2"
        ds.BitsAllocated, ds.BitsStored, ds.HighBit = 16, 16, 15
        ds.PixelRepresentation = 1
        ds.PixelSpacing = [spacing[1], spacing[0]]
        ds.SliceThickness = spacing[2]
        ds.ImageOrientationPatient = [float(v) for v in np.concatenate([row_lps, col_lps])]
        p = origin + k * spacing[2] * np.asarray(axes_ras[2])
        ds.ImagePositionPatient = [float(v) for v in LPS @ p]
        ds.InstanceNumber = k + 1
        ds.RescaleIntercept, ds.RescaleSlope = 0, 1
        for key, value in (windows or {}).items():
            setattr(ds, key, value)
        ds.PixelData = np.ascontiguousarray(vals[:, :, k].T).tobytes()  # rows of x
        ds.is_little_endian, ds.is_implicit_VR = True, False
        pydicom.dcmwrite(os.path.join(folder, f"im{k:03d}.dcm"), ds, enforce_file_format=True)


def make(out):
    import nibabel as nib
    import nrrd
    import SimpleITK as sitk

    os.makedirs(out, exist_ok=True)
    cases = []
    # NIfTI: i -> anterior, j -> left, k -> superior (an sform that permutes and flips).
    axes = [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]
    shape = (SHAPE[1], SHAPE[0], SHAPE[2])
    spacing = (SPACING[1], SPACING[0], SPACING[2])
    origin, pts = grid(axes, spacing, shape)
    aff = np.eye(4)
    aff[:3, :3] = (np.array(axes, float) * np.array(spacing)[:, None]).T
    aff[:3, 3] = origin
    img = nib.Nifti1Image(np.rint(field(pts)).astype(np.int16), aff)
    img.set_sform(aff, code=1)
    img.set_qform(aff, code=1)
    path = os.path.join(out, "head.nii.gz")
    nib.save(img, path)
    cases.append({"name": "nifti", "path": path})
    # DICOM: the usual axial series (LPS rows left, columns posterior, slices upward).
    axes = [[-1, 0, 0], [0, -1, 0], [0, 0, 1]]
    write_dicom(os.path.join(out, "dicom"), np.array(axes, float), SPACING, SHAPE)
    cases.append({"name": "dicom", "path": os.path.join(out, "dicom")})
    # Oblique DICOM: the same box turned about S then R, about its centre.
    rot = rotation(0, 10) @ rotation(2, 15)
    axes_o = (rot @ np.array(axes, float).T).T
    write_dicom(os.path.join(out, "oblique"), axes_o, SPACING, SHAPE)
    cases.append({"name": "oblique", "path": os.path.join(out, "oblique")})
    # NRRD in LPS: i -> posterior, j -> left, k -> inferior.
    axes = [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
    shape = (SHAPE[1], SHAPE[0], SHAPE[2])
    spacing = (SPACING[1], SPACING[0], SPACING[2])
    origin, pts = grid(axes, spacing, shape)
    dirs = (LPS @ (np.array(axes, float) * np.array(spacing)[:, None]).T).T  # rows, LPS
    hdr = {
        "space": "left-posterior-superior",
        "space directions": dirs,
        "space origin": LPS @ origin,
        "kinds": ["domain"] * 3,
        "encoding": "raw",
    }
    path = os.path.join(out, "head.nrrd")
    nrrd.write(path, np.rint(field(pts)).astype(np.int16), hdr, index_order="F")
    cases.append({"name": "nrrd", "path": path})
    # MetaImage through SimpleITK: LPS identity direction (x left, y posterior, z superior).
    axes = [[-1, 0, 0], [0, -1, 0], [0, 0, 1]]
    origin, pts = grid(axes, SPACING, SHAPE)
    vals = np.rint(field(pts)).astype(np.int16)  # [x, y, z]
    im = sitk.GetImageFromArray(np.ascontiguousarray(vals.transpose(2, 1, 0)))
    im.SetSpacing(SPACING)
    im.SetOrigin([float(v) for v in LPS @ origin])
    im.SetDirection([float(v) for v in (LPS @ np.array(axes, float).T).flatten()])
    path = os.path.join(out, "head.mha")
    sitk.WriteImage(im, path)
    cases.append({"name": "mha", "path": path})
    print(json.dumps(cases))


def windowed(out):
    import pydicom

    folder = os.path.join(out, "windowed")
    write_dicom(folder, np.array([[-1, 0, 0], [0, -1, 0], [0, 0, 1]], float), SPACING, SHAPE,
                WINDOWS)
    ds = pydicom.dcmread(os.path.join(folder, sorted(os.listdir(folder))[0]))
    wins = [{"center": float(c), "width": float(w), "explanation": str(e)}
            for c, w, e in zip(ds.WindowCenter, ds.WindowWidth,
                               ds.WindowCenterWidthExplanation)]
    print(json.dumps({"path": folder, "windows": wins}))


def voi(path, vals, index):
    """pydicom's display of `vals` (Modality LUT output) in window `index`, 0..1."""
    import pydicom
    from pydicom.pixels import apply_voi_lut

    ds = pydicom.dcmread(os.path.join(path, sorted(os.listdir(path))[0]))
    lo, hi = apply_voi_lut(np.array([-1e12, 1e12]), ds, index=index)
    return (apply_voi_lut(vals, ds, index=index) - lo) / (hi - lo)


def peer(fmt, path):
    """The array [i, j, k] and the 4x4 RAS affine (index -> world) as the peer reads it."""
    if fmt == "nifti":
        import nibabel as nib

        img = nib.load(path)
        return np.asarray(img.dataobj, float), img.affine
    if fmt in ("dicom", "oblique"):
        import pydicom

        ds = [pydicom.dcmread(os.path.join(path, f)) for f in sorted(os.listdir(path))]
        iop = np.array(ds[0].ImageOrientationPatient, float)
        row, col = iop[:3], iop[3:]
        n = np.cross(row, col)
        ds.sort(key=lambda d: float(np.dot(n, np.array(d.ImagePositionPatient, float))))
        arr = np.stack([d.pixel_array.T * float(d.RescaleSlope) + float(d.RescaleIntercept)
                        for d in ds], axis=-1)  # [col, row, slice]
        p0 = np.array(ds[0].ImagePositionPatient, float)
        p1 = np.array(ds[-1].ImagePositionPatient, float)
        dy, dx = (float(v) for v in ds[0].PixelSpacing)
        kdir = (p1 - p0) / (len(ds) - 1)
        aff = np.eye(4)
        aff[:3, 0], aff[:3, 1], aff[:3, 2], aff[:3, 3] = row * dx, col * dy, kdir, p0
        return arr, np.diag([-1, -1, 1, 1]) @ aff
    if fmt == "nrrd":
        import nrrd

        arr, h = nrrd.read(path, index_order="F")
        assert h["space"] == "left-posterior-superior"
        aff = np.eye(4)
        aff[:3, :3] = np.asarray(h["space directions"], float).T
        aff[:3, 3] = np.asarray(h["space origin"], float)
        return arr.astype(float), np.diag([-1, -1, 1, 1]) @ aff
    if fmt == "mha":
        import SimpleITK as sitk

        im = sitk.ReadImage(path)
        arr = sitk.GetArrayFromImage(im).transpose(2, 1, 0).astype(float)
        d = np.array(im.GetDirection(), float).reshape(3, 3)
        aff = np.eye(4)
        aff[:3, :3] = d @ np.diag(im.GetSpacing())
        aff[:3, 3] = im.GetOrigin()
        return arr, np.diag([-1, -1, 1, 1]) @ aff
    raise SystemExit(f"unknown format {fmt}")


# Radiological display: (screen right, screen up) in RAS for each plane.
SCREEN = {
    "axial": ((-1, 0, 0), (0, 1, 0)),
    "coronal": ((-1, 0, 0), (0, 0, 1)),
    "sagittal": ((0, -1, 0), (0, 0, 1)),
}


def expect(fmt, path, plane, view, w, h, out, window=None):
    from scipy.ndimage import map_coordinates

    arr, aff = peer(fmt, path)
    v = json.load(open(view))
    right, up = (np.array(a, float) for a in SCREEN[plane])
    center = np.array(v["center"], float)
    hh = float(v["half_height"])
    x = (2 * (np.arange(w) + 0.5) / w - 1) * w / h
    y = 1 - 2 * (np.arange(h) + 0.5) / h
    pts = center + hh * (x[None, :, None] * right + y[:, None, None] * up)  # [h, w, 3]
    inv = np.linalg.inv(aff)
    ijk = pts @ inv[:3, :3].T + inv[:3, 3]
    inside = np.all((ijk >= -1e-6) & (ijk <= np.array(arr.shape) - 1 + 1e-6), axis=-1)
    vals = map_coordinates(arr, ijk.reshape(-1, 3).T, order=1, mode="nearest").reshape(h, w)
    vals[~inside] = np.nan
    if window is not None:
        vals = voi(path, vals, window)
    vals.astype("<f8").tofile(out)


def main():
    if sys.argv[1] == "make":
        make(sys.argv[2])
    elif sys.argv[1] == "codes":
        import nibabel as nib

        _, aff = peer(sys.argv[2], sys.argv[3])
        print("".join(nib.aff2axcodes(aff)))
    elif sys.argv[1] == "expect":
        fmt, path, plane, view, w, h, out = sys.argv[2:9]
        window = next((int(a[4:]) for a in sys.argv[9:] if a.startswith("voi=")), None)
        expect(fmt, path, plane, view, int(w), int(h), out, window)
    elif sys.argv[1] == "windowed":
        windowed(sys.argv[2])
    else:
        raise SystemExit(__doc__)


if __name__ == "__main__":
    main()
