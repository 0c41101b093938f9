#!/usr/bin/env python3
"""pydicom side of bravais' DICOM cross-check (tests/dicom.rs).

  pydicom_dump.py make OUTDIR     write DICOM series with pydicom into OUTDIR/<case>/ and print
                                  a JSON list of {"name", "path", "series", "frame",
                                  "acquisition", "error"}: the input to open, the --series,
                                  --frame and --acquisition to give (or null), and for the error
                                  cases a word the error message must contain
  pydicom_dump.py testdata NAME…  print a JSON object NAME -> path of pydicom's bundled files
  pydicom_dump.py series ROOT      print a JSON object: the series below ROOT (a folder, walked as
                                  os.walk does, or a DICOMDIR, read with pydicom's FileSet) as
                                  {"folder": [series UID, ...]} for every folder holding images
  pydicom_dump.py dump IN OUT SERIES FRAME ACQ [IN OUT SERIES FRAME ACQ …]
                                  write OUT.json and OUT.f64 for each IN (a folder or a file;
                                  SERIES is a UID, an index or '-'; FRAME the time point from 0
                                  or '-'; ACQ an AcquisitionNumber or '-')

OUT.f64 holds the volume as pydicom reads it: pixel_array of each file (or each frame) with the
Modality LUT applied as `slope * v + intercept` in float64 (per file, or per frame from the
functional groups), times DoseGridScaling for RT Dose (pydicom's `pixel_array * ds.DoseGridScaling`),
stacked in slice order, little-endian float64, x (columns) fastest. With ACQ, only the files of
that AcquisitionNumber; with FRAME (or without, 0 where there are temporal positions), only the frames of the FRAME-th distinct temporal position
(TemporalPositionIdentifier, or an enhanced object's FrameContentSequence TemporalPositionIndex),
else of the FRAME-th AcquisitionNumber. OUT.json
holds dims [columns, rows, slices], spacing [dx, dy, dz], origin, direction (rows: the x, y, z
axes in patient LPS space), whether any slope/intercept is not 1/0, the stored dtype, whether one
slope/intercept holds for every frame ("uniform", so bravais keeps the integers), or
"error" when pydicom cannot decode the pixel data.

The geometry is computed here independently of bravais, from the DICOM rules (PS3.3 C.7.6.2):
x along a row = ImageOrientationPatient[0:3], y down a column = [3:6], n = x × y; slices sorted
by ImagePositionPatient · n; dz = the median step; origin = the first sorted position;
PixelSpacing = [dy, dx]. Enhanced multi-frame objects take positions, orientation, spacing and
rescale from the functional groups; RT Dose places frame k at IPP + (g_k - g_0) n with g the
GridFrameOffsetVector.
"""
import json
import os
import random
import sys

import numpy as np
import pydicom
from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.sequence import Sequence
from pydicom.uid import ExplicitVRLittleEndian, RLELossless, generate_uid


def new_ds(rows, cols, bits, signed, series_uid, sop_class="1.2.840.10008.5.1.4.1.1.2"):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = sop_class
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = Dataset()
    ds.file_meta = meta
    ds.SOPClassUID = sop_class
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.StudyInstanceUID = "1.2.826.0.1.3680043.8.498.1"
    ds.SeriesInstanceUID = series_uid
    ds.Modality = "CT"
    ds.Rows, ds.Columns = rows, cols
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.BitsAllocated = bits
    ds.BitsStored = bits
    ds.HighBit = bits - 1
    ds.PixelRepresentation = 1 if signed else 0
    return ds


def rotation(axis, angle):
    u = np.asarray(axis, float)
    u /= np.linalg.norm(u)
    k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) * np.cos(angle) + np.sin(angle) * k + (1 - np.cos(angle)) * np.outer(u, u)


def write_series(folder, arrs, positions, iop, spacing, dtype, uid, names=None, rescale=None,
                 description="", number=1, compress=False, stored=None, extra=None):
    os.makedirs(folder, exist_ok=True)
    order = list(range(len(arrs)))
    random.shuffle(order)  # files written and named out of slice order
    for j, i in enumerate(order):
        a = np.asarray(arrs[i]).astype(dtype)
        ds = new_ds(a.shape[0], a.shape[1], a.dtype.itemsize * 8, a.dtype.kind == "i", uid)
        if stored:
            ds.BitsStored, ds.HighBit = stored, stored - 1
        ds.SeriesDescription = description
        ds.SeriesNumber = number
        ds.InstanceNumber = j + 1
        ds.ImagePositionPatient = [float(v) for v in positions[i]]
        ds.ImageOrientationPatient = [float(v) for v in iop]
        ds.PixelSpacing = [float(v) for v in spacing]
        ds.SliceThickness = 9.0  # deliberately unlike the spacing
        if rescale is not None:
            ds.RescaleSlope, ds.RescaleIntercept = rescale[i]
        for k, v in (extra[i] if extra else {}).items():
            setattr(ds, k, v)
        if compress:
            ds.compress(RLELossless, a, encoding_plugin="pydicom")
        else:
            ds.PixelData = a.tobytes()
        name = names[j] if names else f"slice{j:03d}.dcm"
        ds.save_as(os.path.join(folder, name), enforce_file_format=True)


def make(out):
    random.seed(3)
    rng = np.random.default_rng(5)
    cases = []

    def case(name, path, series=None, error=None, frame=None, acquisition=None):
        cases.append({"name": name, "path": path, "series": series, "error": error,
                      "frame": frame, "acquisition": acquisition})

    axial = [1, 0, 0, 0, 1, 0]
    # 1. signed 16-bit, axial, files without extension, a README beside them.
    d = f"{out}/axial-i16"
    arrs = [rng.integers(-2000, 2000, (5, 7)) for _ in range(6)]
    pos = [[-10.0, 20.0, 3.5 + 1.25 * k] for k in range(6)]
    write_series(d, arrs, pos, axial, [0.8, 0.6], np.int16, generate_uid(),
                 names=[f"IM{j}" for j in range(6)])
    with open(f"{d}/README.txt", "w") as f:
        f.write("not DICOM\n")
    case("axial-i16", d)
    # 2. oblique, unsigned 12-bit in 16, slope/intercept.
    d = f"{out}/oblique-scaled"
    r = rotation([1, 2, 0.5], 0.6)
    iop = list(r[:, 0]) + list(r[:, 1])
    n = np.cross(r[:, 0], r[:, 1])
    arrs = [rng.integers(0, 4096, (6, 4)) for _ in range(5)]
    pos = [np.array([5.0, -7.0, 12.0]) - 2.0 * k * n for k in range(5)]
    write_series(d, arrs, pos, iop, [1.5, 0.7], np.uint16, generate_uid(),
                 rescale=[(0.5, -1024.0)] * 5, stored=12)
    case("oblique-scaled", d)
    # 3. a different slope per slice.
    d = f"{out}/per-slice-rescale"
    arrs = [rng.integers(0, 1000, (4, 4)) for _ in range(4)]
    pos = [[0.0, 0.0, 2.0 * k] for k in range(4)]
    write_series(d, arrs, pos, axial, [1.0, 1.0], np.uint16, generate_uid(),
                 rescale=[(1.0 + 0.25 * k, -10.0 * k) for k in range(4)])
    case("per-slice-rescale", d)
    # 4. two series in one folder.
    d = f"{out}/two-series"
    ua, ub = generate_uid(), generate_uid()
    write_series(d, [rng.integers(0, 255, (3, 5)) for _ in range(4)],
                 [[0, 0, k] for k in range(4)], axial, [1, 1], np.uint8, ua,
                 names=[f"a{j}.dcm" for j in range(4)], description="first", number=1)
    write_series(d, [rng.integers(-100, 100, (4, 2)) for _ in range(3)],
                 [[3 * k, 0, 0] for k in range(3)], [0, 1, 0, 0, 0, -1], [2, 3], np.int16, ub,
                 names=[f"b{j}.dcm" for j in range(3)], description="second", number=2)
    case("two-series-by-index", d, series="1")
    case("two-series-by-uid", d, series=ua)
    case("two-series-unpicked", d, error="2 series")
    case("two-series-unknown", d, series="1.2.3.4", error="no series")
    # 5. RLE lossless.
    d = f"{out}/rle"
    write_series(d, [rng.integers(0, 60000, (6, 5)) for _ in range(3)],
                 [[1, 2, -1.5 * k] for k in range(3)], axial, [0.5, 0.5], np.uint16,
                 generate_uid(), compress=True)
    case("rle", d)
    # 6. an enhanced multi-frame object, frames stored out of spatial order.
    d = f"{out}/multiframe"
    os.makedirs(d, exist_ok=True)
    nf, rows, cols = 5, 4, 6
    frames = rng.integers(-500, 500, (nf, rows, cols)).astype(np.int16)
    ds = new_ds(rows, cols, 16, True, generate_uid(), "1.2.840.10008.5.1.4.1.1.2.1")
    ds.NumberOfFrames = nf
    shared = Dataset()
    po = Dataset()
    po.ImageOrientationPatient = [0, 1, 0, 0, 0, -1]
    pm = Dataset()
    pm.PixelSpacing = [0.9, 0.4]
    pm.SliceThickness = 5.0
    shared.PlaneOrientationSequence = Sequence([po])
    shared.PixelMeasuresSequence = Sequence([pm])
    ds.SharedFunctionalGroupsSequence = Sequence([shared])
    per = []
    for k, z in enumerate([2, 0, 4, 1, 3]):
        fg = Dataset()
        pp = Dataset()
        pp.ImagePositionPatient = [7.0 + 1.5 * z, -3.0, 11.0]
        fg.PlanePositionSequence = Sequence([pp])
        pv = Dataset()
        pv.RescaleSlope, pv.RescaleIntercept = 1.0 + 0.5 * k, -3.0 * k
        pv.RescaleType = "HU"
        fg.PixelValueTransformationSequence = Sequence([pv])
        per.append(fg)
    ds.PerFrameFunctionalGroupsSequence = Sequence(per)
    ds.PixelData = frames.tobytes()
    ds.save_as(f"{d}/enhanced.dcm", enforce_file_format=True)
    case("multiframe", f"{d}/enhanced.dcm")
    # 7. a missing slice and uneven spacing.
    d = f"{out}/gap"
    write_series(d, [rng.integers(0, 9, (2, 2)) for _ in range(5)],
                 [[0, 0, z] for z in [0, 1, 2, 4, 5]], axial, [1, 1], np.uint8, generate_uid())
    case("gap", d, error="1 missing slice")
    d = f"{out}/uneven"
    write_series(d, [rng.integers(0, 9, (2, 2)) for _ in range(5)],
                 [[0, 0, z] for z in [0, 1, 2, 3.3, 4.3]], axial, [1, 1], np.uint8, generate_uid())
    case("uneven", d, error="uneven slice spacing")
    # 8. typical CT: int16 with slope 1, intercept -1024 (kept as its integers).
    d = f"{out}/ct-hu"
    write_series(d, [rng.integers(-1024, 3000, (6, 5)) for _ in range(4)],
                 [[0, 0, 2.5 * k] for k in range(4)], axial, [0.7, 0.7], np.int16,
                 generate_uid(), rescale=[(1.0, -1024.0)] * 4)
    case("ct-hu", d)
    # 9. PALETTE COLOR: indices into a colour table, refused.
    d = f"{out}/palette"
    write_series(d, [rng.integers(0, 255, (4, 4))], [[0, 0, 0]], axial, [1, 1], np.uint8,
                 generate_uid(), extra=[{"PhotometricInterpretation": "PALETTE COLOR",
                                         "RedPaletteColorLookupTableDescriptor": [256, 0, 8],
                                         "GreenPaletteColorLookupTableDescriptor": [256, 0, 8],
                                         "BluePaletteColorLookupTableDescriptor": [256, 0, 8]}])
    case("palette", d, error="PALETTE COLOR")
    # 10. a series with two temporal positions at the same three locations.
    d = f"{out}/temporal"
    arrs = [rng.integers(0, 1000, (3, 4)) for _ in range(6)]
    pos = [[0, 0, 3.0 * (k % 3)] for k in range(6)]
    write_series(d, arrs, pos, axial, [1, 1], np.uint16, generate_uid(),
                 extra=[{"TemporalPositionIdentifier": 1 + k // 3, "AcquisitionNumber": 1}
                        for k in range(6)])
    case("temporal-frame-0", d)
    case("temporal-frame-1", d, frame=1)
    case("temporal-frame-2", d, frame=2, error="no time point 2")
    # 11. two acquisitions at the same locations (no temporal positions).
    d = f"{out}/acquisitions"
    arrs = [rng.integers(-100, 100, (2, 3)) for _ in range(6)]
    write_series(d, arrs, pos, axial, [1, 1], np.int16, generate_uid(),
                 extra=[{"AcquisitionNumber": 3 + 4 * (k // 3)} for k in range(6)])
    case("acquisitions-unpicked", d, error="2 acquisitions")
    case("acquisitions-7", d, acquisition=7)
    case("acquisitions-frame-0", d, frame=0)
    case("acquisitions-unknown", d, acquisition=5, error="no acquisition 5")
    # 12. an enhanced multi-frame object with two temporal positions of three frames.
    d = f"{out}/multiframe-time"
    os.makedirs(d, exist_ok=True)
    nf, rows, cols = 6, 3, 2
    frames = rng.integers(0, 4000, (nf, rows, cols)).astype(np.uint16)
    ds = new_ds(rows, cols, 16, False, generate_uid(), "1.2.840.10008.5.1.4.1.1.4.1")
    ds.NumberOfFrames = nf
    shared = Dataset()
    po = Dataset()
    po.ImageOrientationPatient = axial
    pm = Dataset()
    pm.PixelSpacing = [1.0, 1.0]
    shared.PlaneOrientationSequence = Sequence([po])
    shared.PixelMeasuresSequence = Sequence([pm])
    ds.SharedFunctionalGroupsSequence = Sequence([shared])
    per = []
    for k in range(nf):
        fg = Dataset()
        pp = Dataset()
        pp.ImagePositionPatient = [0.0, 0.0, 2.0 * (k % 3)]
        fg.PlanePositionSequence = Sequence([pp])
        fc = Dataset()
        fc.TemporalPositionIndex = 1 + k // 3
        fg.FrameContentSequence = Sequence([fc])
        per.append(fg)
    ds.PerFrameFunctionalGroupsSequence = Sequence(per)
    ds.PixelData = frames.tobytes()
    ds.save_as(f"{d}/mf.dcm", enforce_file_format=True)
    case("multiframe-time-1", f"{d}/mf.dcm", frame=1)
    case("multiframe-time-5", f"{d}/mf.dcm", frame=5, error="no time point 5")
    # 13. --frame on a series without a time axis.
    case("no-time-axis", f"{out}/axial-i16", frame=1, error="no time point 1")
    # 14. a study folder: series only in subfolders (patient/study/series), and a DICOMDIR.
    for sub, n in [("SE0001", 3), ("SE0002", 2), ("deeper/SE0003", 2)]:
        write_series(f"{out}/study/{sub}", [rng.integers(0, 9, (2, 2)) for _ in range(n)],
                     [[0, 0, k] for k in range(n)], axial, [1, 1], np.uint8, generate_uid(),
                     description=sub)
    print(json.dumps(cases))


def files_of(path):
    if not os.path.isdir(path):
        return [path]
    out = []
    for f in sorted(os.listdir(path)):
        p = os.path.join(path, f)
        if os.path.isfile(p):
            with open(p, "rb") as fh:
                head = fh.read(132)
            if head[128:132] == b"DICM":
                out.append(p)
    return out


def first(seq_parent, name):
    seq = seq_parent.get(name)
    return seq[0] if seq else None


def group_attr(ds, k, group, attr):
    for fgs in ("PerFrameFunctionalGroupsSequence", "SharedFunctionalGroupsSequence"):
        items = ds.get(fgs)
        if not items:
            continue
        item = items[k] if fgs.startswith("PerFrame") else items[0]
        g = first(item, group)
        if g is not None and attr in g:
            return g[attr].value
    return None


def frame_content(ds, k, attr):
    per = ds.get("PerFrameFunctionalGroupsSequence")
    if not per:
        return None
    fc = first(per[k], "FrameContentSequence")
    return None if fc is None or attr not in fc else int(fc[attr].value)


def dump(path, out, series, frame="-", acq="-"):
    dss = [pydicom.dcmread(f) for f in files_of(path)]
    groups = {}
    for ds in dss:
        sn = ds.get("SeriesNumber")
        key = (int(sn) if sn not in (None, "") else 2**63 - 1, str(ds.get("SeriesInstanceUID", "")))
        groups.setdefault(key, []).append(ds)
    keys = sorted(groups)
    if series not in (None, "-"):
        pick = keys[int(series)] if series.isdigit() else next(k for k in keys if k[1] == series)
    else:
        pick = keys[0]
    dss = groups[pick]
    if acq != "-":
        dss = [ds for ds in dss if int(ds.get("AcquisitionNumber", -1)) == int(acq)]
    keep = None  # frame index of a multi-frame object -> kept
    if frame == "-" and any("TemporalPositionIdentifier" in ds for ds in dss):
        frame = "0"  # the first time point, as bravais reads without --frame
    if frame != "-":
        times = sorted({int(ds.TemporalPositionIdentifier) for ds in dss
                        if "TemporalPositionIdentifier" in ds})
        if times:
            dss = [ds for ds in dss if int(ds.TemporalPositionIdentifier) == times[int(frame)]]
        elif len(dss) == 1 and int(dss[0].get("NumberOfFrames", 1) or 1) > 1:
            nf = int(dss[0].NumberOfFrames)
            t = [frame_content(dss[0], k, "TemporalPositionIndex") for k in range(nf)]
            want = sorted(set(t))[int(frame)]
            keep = [v == want for v in t]
        else:
            acqs = sorted({int(ds.AcquisitionNumber) for ds in dss})
            dss = [ds for ds in dss if int(ds.AcquisitionNumber) == acqs[int(frame)]]
    meta = {}
    try:
        frames = []  # (position or None, slope, intercept, 2-D array)
        for ds in dss:
            arr = ds.pixel_array
            nf = int(ds.get("NumberOfFrames", 1) or 1)
            arr = arr.reshape(nf, ds.Rows, ds.Columns)
            meta["kind"], meta["itemsize"] = arr.dtype.kind, arr.dtype.itemsize
            iop = ds.get("ImageOrientationPatient") or (group_attr(ds, 0, "PlaneOrientationSequence", "ImageOrientationPatient") if nf > 1 else None)
            dose = float(ds.DoseGridScaling) if "DoseGridScaling" in ds else None
            for k in range(nf):
                if keep is not None and not keep[k]:
                    continue
                slope = group_attr(ds, k, "PixelValueTransformationSequence", "RescaleSlope")
                inter = group_attr(ds, k, "PixelValueTransformationSequence", "RescaleIntercept")
                slope = float(slope if slope is not None else ds.get("RescaleSlope", 1.0))
                inter = float(inter if inter is not None else ds.get("RescaleIntercept", 0.0))
                p = group_attr(ds, k, "PlanePositionSequence", "ImagePositionPatient") if nf > 1 else None
                if p is None and "ImagePositionPatient" in ds:
                    p = np.array(ds.ImagePositionPatient, float)
                    if nf > 1:
                        if "GridFrameOffsetVector" in ds and iop is not None:
                            g = [float(v) for v in ds.GridFrameOffsetVector]
                            nrm = np.cross(np.array(iop[:3], float), np.array(iop[3:], float))
                            p = p + (g[k] - g[0]) * nrm / np.linalg.norm(nrm)
                        else:
                            p = None
                frames.append((None if p is None else np.array(p, float), slope, inter, arr[k],
                               dose))
    except Exception as e:  # no decoder for this transfer syntax, etc.
        meta["error"] = f"{type(e).__name__}: {e}"
        with open(out + ".json", "w") as f:
            json.dump(meta, f)
        return
    ds0 = dss[0]
    iop = ds0.get("ImageOrientationPatient") or group_attr(ds0, 0, "PlaneOrientationSequence", "ImageOrientationPatient") or [1, 0, 0, 0, 1, 0]
    row = np.array(iop[:3], float)
    col = np.array(iop[3:], float)
    row /= np.linalg.norm(row)
    col /= np.linalg.norm(col)
    n = np.cross(row, col)
    n /= np.linalg.norm(n)
    ps = ds0.get("PixelSpacing") or group_attr(ds0, 0, "PixelMeasuresSequence", "PixelSpacing") or [1, 1]
    dy, dx = float(ps[0]), float(ps[1])
    thick = ds0.get("SpacingBetweenSlices") or ds0.get("SliceThickness") or group_attr(ds0, 0, "PixelMeasuresSequence", "SliceThickness")
    if len(frames) == 1 or all(f[0] is None for f in frames):
        dz = abs(float(thick)) if thick not in (None, "") and float(thick) != 0 else 1.0
        origin = frames[0][0] if frames[0][0] is not None else np.zeros(3)
        zdir = n
    else:
        frames.sort(key=lambda f: float(np.dot(f[0], n)))
        along = np.array([np.dot(f[0], n) for f in frames])
        step = float(np.median(np.diff(along)))
        zdir = frames[-1][0] - frames[0][0]
        zdir /= np.linalg.norm(zdir)
        dz = step / float(np.dot(zdir, n))
        origin = frames[0][0]
    def values(f):
        v = f[3].astype(np.float64) * f[1] + f[2]
        return v if f[4] is None else v * f[4]  # RT Dose: pixel_array * DoseGridScaling

    vol = np.stack([values(f) for f in frames])
    meta.update({
        "dims": [int(ds0.Columns), int(ds0.Rows), len(frames)],
        "spacing": [dx, dy, dz],
        "origin": [float(v) for v in origin],
        "direction": [[float(v) for v in row], [float(v) for v in col], [float(v) for v in zdir]],
        "scaled": any(f[1] != 1.0 or f[2] != 0.0 or f[4] is not None for f in frames),
        "uniform": len({(f[1], f[2], f[4]) for f in frames}) == 1,
        "min": float(vol.min()),
        "max": float(vol.max()),
    })
    vol.astype("<f8").tofile(out + ".f64")
    with open(out + ".json", "w") as f:
        json.dump(meta, f)


def series_below(root):
    out = {}
    if os.path.isfile(root):
        from pydicom.fileset import FileSet
        fs = FileSet(pydicom.dcmread(root))
        for inst in fs:
            ds = inst.load()
            if "Rows" not in ds:
                continue
            out.setdefault(os.path.dirname(inst.path), set()).add(str(ds.SeriesInstanceUID))
    else:
        for d, _, names in os.walk(root):
            for n in names:
                f = os.path.join(d, n)
                if n.upper().startswith("DICOMDIR") or f not in files_of(d):
                    continue
                ds = pydicom.dcmread(f, stop_before_pixels=True)
                if "Rows" in ds:
                    out.setdefault(d, set()).add(str(ds.SeriesInstanceUID))
    return {d: sorted(u) for d, u in out.items()}


def main():
    if sys.argv[1] == "make":
        make(sys.argv[2])
    elif sys.argv[1] == "testdata":
        from pydicom.data import get_testdata_file
        print(json.dumps({n: get_testdata_file(n) for n in sys.argv[2:]}))
    elif sys.argv[1] == "series":
        print(json.dumps(series_below(sys.argv[2])))
    elif sys.argv[1] == "dump":
        a = sys.argv[2:]
        for i in range(0, len(a), 5):
            dump(*a[i:i + 5])


if __name__ == "__main__":
    main()
