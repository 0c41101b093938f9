#!/usr/bin/env python3
"""Writes the seed corpus of every fuzz target into fuzz/seeds/<target>/: small valid files of
each format (and the variants the harness cuts or compresses, see src/harness.rs), made with
numpy and nibabel where those write the format. Run from the repository root:
python3 fuzz/make_seeds.py"""
import gzip, io, os, struct, zlib, glob, shutil
import numpy as np

SPLIT = b"\n--bravais-fuzz-data--\n"
root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "seeds")
shutil.rmtree(root, ignore_errors=True)

def put(target, name, data):
    d = os.path.join(root, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)

rng = np.random.default_rng(7)
vol = (np.arange(4 * 3 * 2) * 9 % 256).astype(np.uint8)  # x fastest: 4 x 3 x 2
u16 = (np.arange(24) * 1000).astype(">u2")
f32 = rng.normal(size=24).astype("<f4")

# NRRD: attached raw, ascii, gzip, big-endian, BCC with bravais keys, detached.
def nrrd(fields, data):
    return ("NRRD0005\n" + "".join(f"{k}{':=' if k.startswith('bravais.') else ': '}{v}\n"
                                   for k, v in fields) + "\n").encode() + data
base = [("type", "uint8"), ("dimension", 3), ("sizes", "4 3 2"), ("spacings", "1 1 2")]
put("nrrd", "raw.nrrd", nrrd(base + [("encoding", "raw")], vol.tobytes()))
put("nrrd", "ascii.nrrd", nrrd(base + [("encoding", "ascii")], " ".join(map(str, vol)).encode()))
put("nrrd", "gzip.nrrd", nrrd(base + [("encoding", "gzip")], gzip.compress(vol.tobytes())))
put("nrrd", "be16.nrrd", nrrd([("type", "ushort"), ("dimension", 3), ("sizes", "2 3 4"),
    ("endian", "big"), ("encoding", "raw"), ("space directions", "(1,0,0) (0,0.5,0) (0,0,2)"),
    ("space origin", "(1,2,3)")], u16.tobytes()))
bcc_keys = [("bravais.version", 1), ("bravais.storage", "separate"), ("bravais.coset_spacing", 2),
            ("bravais.origin", "(0,0,0)")]
put("nrrd", "bcc.nrrd", nrrd([("type", "float"), ("dimension", 4), ("sizes", "2 2 2 2"),
    ("space dimension", 3), ("space directions", "(2,0,0) (0,2,0) (0,0,2) none"),
    ("space origin", "(0,0,0)"), ("kinds", "space space space list"), ("endian", "little"),
    ("encoding", "raw"), ("bravais.lattice", "bcc"), ("bravais.coset_offsets", "(0,0,0) (1,1,1)")]
    + bcc_keys, f32[:16].tobytes()))
put("nrrd", "fcc.nrrd", nrrd([("type", "uchar"), ("dimension", 4), ("sizes", "4 2 2 1"),
    ("space dimension", 3), ("space directions", "none (2,0,0) (0,2,0) (0,0,2)"),
    ("space origin", "(0,0,0)"), ("kinds", "list space space space"), ("endian", "little"),
    ("encoding", "raw"), ("bravais.lattice", "fcc"), ("bravais.storage", "interleaved"),
    ("bravais.coset_offsets", "(0,0,0) (0,1,1) (1,0,1) (1,1,0)"), ("bravais.version", 1),
    ("bravais.coset_spacing", 2), ("bravais.origin", "(0,0,0)")], vol[:16].tobytes()))
put("nrrd", "detached", nrrd(base + [("encoding", "raw"), ("data file", "d.raw")], b"")[:-1]
    + SPLIT + vol.tobytes())

# NIfTI: mode byte (0 .nii, 1 .nii.gz made by the harness, 2 .hdr/.img pair, 3 raw .nii.gz).
try:
    import nibabel as nib
    img = nib.Nifti1Image(f32.reshape(2, 3, 4).T.copy(), np.diag([1.0, 2.0, 0.5, 1.0]))
    nii = img.to_bytes()
    put("nifti", "nii", b"\0" + nii)
    put("nifti", "nii-gz", b"\1" + nii)
    put("nifti", "nii-gz-raw", b"\3" + gzip.compress(nii))
    put("nifti", "nifti2", b"\0" + nib.Nifti2Image(vol.reshape(2, 3, 4).T.copy(), np.eye(4)).to_bytes())
    pair = nib.Nifti1Pair(u16.astype("<i2").reshape(2, 3, 4).T.copy(), np.eye(4))
    hdr = pair.header.binaryblock
    put("nifti", "pair", b"\2" + hdr + SPLIT + pair.get_fdata().astype("<i2").T.tobytes())
except ImportError:
    print("nibabel missing: no NIfTI seeds")

# Legacy VTK structured points, binary and ascii.
def vtk(kind, scalars, data):
    return (f"# vtk DataFile Version 3.0\nseed\n{kind}\nDATASET STRUCTURED_POINTS\n"
            f"DIMENSIONS 4 3 2\nSPACING 1 1 2\nORIGIN 0 0 0\nPOINT_DATA 24\n"
            f"SCALARS v {scalars} 1\nLOOKUP_TABLE default\n").encode() + data
put("vtk", "binary.vtk", vtk("BINARY", "unsigned_char", vol.tobytes()))
put("vtk", "ascii.vtk", vtk("ASCII", "float", " ".join(f"{x:.4g}" for x in f32).encode()))
put("vtk", "be16.vtk", vtk("BINARY", "unsigned_short", u16.tobytes()))

# MetaImage: .mha with LOCAL data, zlib-compressed .mha, .mhd with a data file.
def meta(extra, file):
    return ("ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementSpacing = 1 1 2\n"
            + extra + f"ElementDataFile = {file}\n").encode()
put("mhd", "local.mha", meta("ElementType = MET_UCHAR\n", "LOCAL") + vol.tobytes())
put("mhd", "zlib.mha", meta("ElementType = MET_UCHAR\nCompressedData = True\n", "LOCAL")
    + zlib.compress(vol.tobytes()))
put("mhd", "detached", meta("ElementType = MET_FLOAT\nTransformMatrix = 0 1 0 1 0 0 0 0 1\n"
    "Offset = 1 2 3\n", "d.raw") + SPLIT + f32.tobytes())

# Voreen/Inviwo .dat with a data file, and the old volvis binary .dat.
put("dat", "voreen", b"ObjectFileName: d.raw\nResolution: 4 3 2\nSliceThickness: 1 1 2\n"
    b"Format: UCHAR\n" + SPLIT + vol.tobytes())
put("dat", "inviwo", b"RawFile: d.raw\nDimensions: 4 3 2\nFormat: FLOAT32\n"
    b"BasisVector1: 4 0 0\nBasisVector2: 0 3 0\nBasisVector3: 0 0 4\nOffset: 0 0 0\n"
    + SPLIT + f32.tobytes())
put("dat", "volvis.dat", struct.pack("<3H", 4, 3, 2) + (np.arange(24) * 100).astype("<u2").tobytes())

# numpy: mode byte (0 .npy, 1 .npz made by the harness, 2 .npz as it is).
def npy(a, fortran=False):
    b = io.BytesIO()
    np.save(b, np.asfortranarray(a) if fortran else a)
    return b.getvalue()
a3 = f32.reshape(2, 3, 4)
put("npy", "c.npy", b"\0" + npy(a3))
put("npy", "f.npy", b"\0" + npy(vol.reshape(4, 3, 2), fortran=True))
put("npy", "in-npz", b"\1" + npy(u16.astype("<i2").reshape(2, 3, 4)))
b = io.BytesIO(); np.savez_compressed(b, a3); put("npy", "deflated.npz", b"\2" + b.getvalue())
b = io.BytesIO(); np.savez(b, vol=vol.reshape(2, 3, 4)); put("npy", "stored.npz", b"\2" + b.getvalue())

# Headerless raw: 10 spec bytes (dims, type, endian, offset, spacings, gzip) then the file.
put("raw", "u8", bytes([4, 3, 2, 0, 0, 0, 0, 0, 1, 0]) + vol.tobytes())
put("raw", "f32-gz", bytes([2, 3, 4, 6, 0, 0, 0, 0, 0, 1]) + f32.tobytes())
put("raw", "u16-be-offset", bytes([2, 3, 4, 2, 1, 4, 0, 1, 0, 0]) + b"HEAD" + u16.tobytes())

# Scenes: the shipped ones, and small synthetic ones of every mode and lattice.
for p in sorted(glob.glob(os.path.join(os.path.dirname(root), "..", "assets", "scenes", "*.toml"))):
    put("scene", os.path.basename(p), open(p, "rb").read())
for mode, lat, filt in [("dvr", "cc", "trilinear"), ("mip", "bcc", "box-spline"),
                        ("iso", "fcc", "dc-spline"), ("average", "bcc", "nearest")]:
    put("scene", f"small-{mode}-{lat}.toml", f"""[volume]
signal = "ml"
lattice = "{lat}"
samples = 1000

[render]
filter = "{filt}"
mode = "{mode}"
size = [8, 8]
step = 0.3
jitter = true

[camera]
azimuth = 45
elevation = 35.264
fov = 30

[transfer]
points = [[0.0, 0, 0, 0, 0], [0.5, 1, 0.5, 0, 0.5], [1.0, 1, 1, 1, 1]]

[lighting]
shading = "phong"
""".encode())
# DICOM: pydicom's bundled test files (mode byte 0: one file) and a two-slice series written
# with pydicom (mode byte 1: a folder, slices cut at SPLIT).
import pydicom, pydicom.data, tempfile
from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.uid import ExplicitVRLittleEndian, generate_uid
for name in ["CT_small.dcm", "MR_small.dcm", "MR_small_RLE.dcm", "MR_small_bigendian.dcm",
             "MR_small_implicit.dcm", "JPGExtended.dcm", "JPEG-lossy.dcm", "rtdose_1frame.dcm",
             "rtdose_rle_1frame.dcm", "image_dfl.dcm"]:
    path = pydicom.data.get_testdata_file(name)
    if path and os.path.getsize(path) < 60000:
        put("dicom", name, b"\0" + open(path, "rb").read())
slices = []
for k in range(2):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = "1.2.840.10008.5.1.4.1.1.2"
    meta.MediaStorageSOPInstanceUID = "1.2.3.4.%d" % k
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = Dataset()
    ds.file_meta = meta
    ds.SOPClassUID, ds.SOPInstanceUID = meta.MediaStorageSOPClassUID, meta.MediaStorageSOPInstanceUID
    ds.SeriesInstanceUID, ds.Modality = "1.2.3.4", "CT"
    ds.Rows, ds.Columns, ds.SamplesPerPixel = 4, 3, 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 1
    ds.PixelSpacing, ds.ImageOrientationPatient = [1, 1], [1, 0, 0, 0, 1, 0]
    ds.ImagePositionPatient = [0, 0, 2.5 * k]
    ds.RescaleSlope, ds.RescaleIntercept = 1, -1024
    ds.WindowCenter, ds.WindowWidth = [40, 400], [400, 1500]
    ds.PixelData = (np.arange(12, dtype="<i2") * (k + 1) * 100).tobytes()
    buf = io.BytesIO()
    pydicom.dcmwrite(buf, ds, enforce_file_format=True)
    slices.append(buf.getvalue())
put("dicom", "series", b"\1" + SPLIT.join(slices))

# Zarr: stores written by zarr-python, packed as parts `path\nbytes` cut at SPLIT.
import zarr
def pack(store):
    parts = []
    for dirpath, _, files in os.walk(store):
        for f in sorted(files):
            full = os.path.join(dirpath, f)
            rel = os.path.relpath(full, store)
            parts.append(rel.encode() + b"\n" + open(full, "rb").read())
    return SPLIT.join(parts)
tmp = tempfile.mkdtemp()
data = (np.arange(4 * 5 * 6) % 251).astype(np.uint8).reshape(4, 5, 6)
for name, kw in [("v3-gzip", dict(compressors=zarr.codecs.GzipCodec())),
                 ("v3-zstd", dict(compressors=zarr.codecs.ZstdCodec())),
                 ("v3-raw", dict(compressors=None)),
                 ("v2-zlib", dict(zarr_format=2, compressors=None))]:
    path = os.path.join(tmp, name + ".zarr")
    zarr.create_array(path, data=data, chunks=(2, 5, 3), **kw)
    put("zarr", name, pack(path))
shutil.rmtree(tmp)
print("seeds in", root)
