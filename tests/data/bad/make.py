#!/usr/bin/env python3
"""Writes the malformed-input corpus of tests/bad_corpus.rs into this folder: volume files of
every format and scene files, each wrong in one way. Run: python3 tests/data/bad/make.py"""
import gzip, os, shutil, struct, zlib

here = os.path.dirname(os.path.abspath(__file__))
for f in os.listdir(here):
    if f != "make.py":
        p = os.path.join(here, f)
        shutil.rmtree(p) if os.path.isdir(p) else os.remove(p)
def put(name, data):
    os.makedirs(os.path.dirname(os.path.join(here, name)), exist_ok=True)
    with open(os.path.join(here, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())

def nrrd(fields, data=b""):
    return ("NRRD0005\n" + "".join(f"{k}: {v}\n" for k, v in fields) + "\n").encode() + data
ok = [("type", "uint8"), ("dimension", 3), ("sizes", "4 3 2"), ("encoding", "raw")]
vox = bytes(range(24))
# NRRD
put("nrrd-magic.nrrd", b"NRRX0005\ntype: uint8\n\n" + vox)
put("nrrd-no-sizes.nrrd", nrrd([("type", "uint8"), ("dimension", 3), ("encoding", "raw")], vox))
put("nrrd-short-data.nrrd", nrrd(ok, vox[:10]))
put("nrrd-type.nrrd", nrrd([("type", "quaternion")] + ok[1:], vox))
put("nrrd-encoding.nrrd", nrrd(ok[:3] + [("encoding", "zip")], vox))
put("nrrd-gzip-corrupt.nrrd", nrrd(ok[:3] + [("encoding", "gzip")], b"\x1f\x8b\x08\x00garbage" + vox))
put("nrrd-dimension-5.nrrd", nrrd([("type", "uint8"), ("dimension", 5), ("sizes", "2 2 2 2 2"), ("encoding", "raw")], vox))
put("nrrd-negative-size.nrrd", nrrd([("type", "uint8"), ("dimension", 3), ("sizes", "4 -3 2"), ("encoding", "raw")], vox))
put("nrrd-missing-data.nhdr", nrrd(ok + [("data file", "no-such-file.raw")]))
put("nrrd-zero-spacing.nrrd", nrrd(ok + [("spacings", "1 0 1")], vox))
put("nrrd-huge.nrrd", nrrd([("type", "float"), ("dimension", 3), ("sizes", "4096 4096 4096"), ("encoding", "raw")], vox))
put("nrrd-memory.nrrd", nrrd([("type", "float"), ("dimension", 3), ("sizes", "1024 1024 256"), ("encoding", "raw")], vox))
put("nrrd-bravais-mismatch.nrrd", "NRRD0005\ntype: uint8\ndimension: 4\nsizes: 2 2 2 2\n"
    "kinds: space space space list\nencoding: raw\nbravais.version:=1\nbravais.lattice:=fcc\n"
    "bravais.storage:=separate\n\n".encode() + bytes(16))
put("nrrd-nan-values.nrrd", nrrd([("type", "float"), ("dimension", 3), ("sizes", "2 2 2"), ("encoding", "raw"), ("endian", "little")],
    struct.pack("<8f", 0, 1, float("nan"), 2, 3, float("inf"), 4, 5)))
# NIfTI
hdr = bytearray(348)
struct.pack_into("<i", hdr, 0, 348)
struct.pack_into("<8h", hdr, 40, 3, 4, 3, 2, 1, 1, 1, 1)
struct.pack_into("<hh", hdr, 70, 2, 8)          # datatype uint8, bitpix 8
struct.pack_into("<8f", hdr, 76, 1, 1, 1, 1, 1, 1, 1, 1)
struct.pack_into("<f", hdr, 108, 352.0)         # vox_offset
hdr[344:348] = b"n+1\0"
good = bytes(hdr) + bytes(4) + vox
put("nifti-truncated.nii", good[:200])
bad = bytearray(good); bad[344:348] = b"xyz\0"; put("nifti-magic.nii", bytes(bad))
bad = bytearray(good); struct.pack_into("<h", bad, 40, 0); put("nifti-dim0.nii", bytes(bad))
bad = bytearray(good); struct.pack_into("<hh", bad, 70, 32, 64); put("nifti-complex.nii", bytes(bad))
bad = bytearray(good); struct.pack_into("<f", bad, 108, 1e6); put("nifti-offset.nii", bytes(bad))
bad = bytearray(good); struct.pack_into("<f", bad, 80, 0.0); put("nifti-pixdim.nii", bytes(bad))
put("nifti-corrupt.nii.gz", gzip.compress(good)[:40])
put("nifti-short-data.nii", good[:-8])
# VTK
vhead = "# vtk DataFile Version 3.0\nbad\nBINARY\n"
put("vtk-polydata.vtk", vhead + "DATASET POLYDATA\nPOINTS 0 float\n")
put("vtk-no-dimensions.vtk", vhead + "DATASET STRUCTURED_POINTS\nSPACING 1 1 1\nPOINT_DATA 24\nSCALARS v unsigned_char 1\nLOOKUP_TABLE default\n")
put("vtk-short.vtk", (vhead + "DATASET STRUCTURED_POINTS\nDIMENSIONS 4 3 2\nPOINT_DATA 24\nSCALARS v unsigned_char 1\nLOOKUP_TABLE default\n").encode() + vox[:5])
put("vtk-type.vtk", (vhead + "DATASET STRUCTURED_POINTS\nDIMENSIONS 4 3 2\nPOINT_DATA 24\nSCALARS v bitfield 1\nLOOKUP_TABLE default\n").encode() + vox)
put("vtk-ascii-word.vtk", "# vtk DataFile Version 3.0\nbad\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 1 1\nPOINT_DATA 2\nSCALARS v float 1\nLOOKUP_TABLE default\n1.0 banana\n")
put("vtk-header.vtk", "# not vtk at all\n")
# MetaImage
meta = "ObjectType = Image\nNDims = 3\nElementType = MET_UCHAR\n"
put("mhd-no-dimsize.mha", (meta + "ElementDataFile = LOCAL\n").encode() + vox)
put("mhd-type.mha", ("ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementType = MET_QUATERNION\nElementDataFile = LOCAL\n").encode() + vox)
put("mhd-missing-data.mhd", meta + "DimSize = 4 3 2\nElementDataFile = no-such-file.raw\n")
put("mhd-ndims-4.mha", ("ObjectType = Image\nNDims = 4\nDimSize = 2 2 2 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n").encode() + vox)
put("mhd-zlib-corrupt.mha", (meta + "DimSize = 4 3 2\nCompressedData = True\nElementDataFile = LOCAL\n").encode() + b"\x78\x9cnot zlib")
# .dat
put("dat-no-file.dat", "Resolution: 4 3 2\nFormat: UCHAR\n")
put("dat-resolution.dat", "ObjectFileName: raw-short.raw\nResolution: four 3 2\nFormat: UCHAR\n")
put("dat-format.dat", "ObjectFileName: raw-short.raw\nResolution: 4 3 2\nFormat: COMPLEX\n")
put("dat-short.dat", "ObjectFileName: raw-short.raw\nResolution: 4 3 2\nFormat: USHORT\n")
put("raw-short.raw", vox[:20])
# numpy
npy_head = lambda d: b"\x93NUMPY\x01\x00" + struct.pack("<H", len(d)) + d
pad = lambda s: (s + " " * (64 - 10 - len(s) - 1) + "\n").encode()
put("npy-magic.npy", b"\x93NUMPX\x01\x00" + bytes(60))
put("npy-not-dict.npy", npy_head(pad("[1, 2, 3]")) + vox)
put("npy-complex.npy", npy_head(pad("{'descr': '<c8', 'fortran_order': False, 'shape': (3, 1, 1), }")) + bytes(24))
put("npy-4d.npy", npy_head(pad("{'descr': '|u1', 'fortran_order': False, 'shape': (2, 3, 2, 2), }")) + vox)
put("npy-short.npy", npy_head(pad("{'descr': '<f4', 'fortran_order': False, 'shape': (4, 3, 2), }")) + vox)
put("npz-empty.npz", b"PK\x05\x06" + bytes(18))
# DICOM (Part 10, explicit VR little endian, written by hand: no pydicom needed here)
def elem(group, el, vr, value):
    if isinstance(value, str):
        value = value.encode()
        if len(value) % 2:
            value += b"\0" if vr == "UI" else b" "
    head = struct.pack("<HH", group, el) + vr.encode()
    if vr in ("OB", "OW", "SQ", "UN", "UT"):
        return head + b"\0\0" + struct.pack("<I", len(value)) + value
    return head + struct.pack("<H", len(value)) + value
def dicom(samples_per_pixel=1, pixels=bytes(2 * 2 * 2 * 2), declared=None):
    meta = (elem(2, 1, "OB", b"\0\1") + elem(2, 2, "UI", "1.2.840.10008.5.1.4.1.1.2")
            + elem(2, 3, "UI", "1.2.3.4") + elem(2, 0x10, "UI", "1.2.840.10008.1.2.1"))
    meta = elem(2, 0, "UL", struct.pack("<I", len(meta))) + meta
    us = lambda v: struct.pack("<H", v)
    body = (elem(0x8, 0x60, "CS", "CT") + elem(0x20, 0xE, "UI", "1.2.3.5")
            + elem(0x28, 2, "US", us(samples_per_pixel))
            + elem(0x28, 4, "CS", "MONOCHROME2" if samples_per_pixel == 1 else "RGB")
            + elem(0x28, 0x10, "US", us(2)) + elem(0x28, 0x11, "US", us(2))
            + elem(0x28, 0x100, "US", us(16)) + elem(0x28, 0x101, "US", us(16))
            + elem(0x28, 0x102, "US", us(15)) + elem(0x28, 0x103, "US", us(0)))
    px = elem(0x7FE0, 0x10, "OW", pixels)
    if declared is not None:  # a length that promises more bytes than follow
        px = px[:8] + struct.pack("<I", declared) + px[12:]
    return bytes(128) + b"DICM" + meta + body + px
put("dicom-truncated.dcm", dicom(declared=4096))
put("dicom-not-dicom.dcm", "this is a text file with a .dcm name\n" * 8)
put("dicom-rgb.dcm", dicom(samples_per_pixel=3, pixels=bytes(2 * 2 * 3 * 2)))
os.mkdir(os.path.join(here, "dicom-empty-folder"))
put("dicom-empty-folder/notes.txt", "a folder without DICOM files\n")
# Zarr stores (directories)
zarray = lambda shape, dtype="|u1", comp="null": ('{"zarr_format": 2, "shape": %s, "chunks": %s, "dtype": "%s", '
    '"compressor": %s, "fill_value": 0, "order": "C", "filters": null}' % (shape, shape, dtype, comp))
put("zarr-bad-json.zarr/.zarray", '{"zarr_format": 2, "shape": [4, 3')
put("zarr-2d.zarr/.zarray", zarray("[4, 3]"))
put("zarr-codec.zarr/.zarray", zarray("[2, 3, 4]", comp='{"id": "lzma"}'))
put("zarr-corrupt.zarr/.zarray", zarray("[2, 3, 4]", comp='{"id": "zstd", "level": 0}'))
put("zarr-corrupt.zarr/0.0.0", b"\x28\xb5\x2f\xfdnot zstd at all")
put("zarr-dtype.zarr/zarr.json", '{"zarr_format": 3, "node_type": "array", "shape": [2, 3, 4], "data_type": "complex64", '
    '"chunk_grid": {"name": "regular", "configuration": {"chunk_shape": [2, 3, 4]}}, '
    '"chunk_key_encoding": {"name": "default"}, "fill_value": [0, 0], "codecs": [{"name": "bytes"}]}')
put("zarr-group.zarr/.zgroup", '{"zarr_format": 2}')
# Scenes
def scene(name, text):
    put(name, text)
scene("scene-syntax.toml", "[render\nmode = \"dvr\"\n")
scene("scene-unknown-key.toml", "[volume]\nsignal = \"ml\"\n[render]\nmodee = \"dvr\"\n")
scene("scene-type.toml", "[volume]\nsignal = \"ml\"\n[render]\nstep = \"small\"\n")
scene("scene-mode.toml", "[volume]\nsignal = \"ml\"\n[render]\nmode = \"xray\"\n")
scene("scene-filter-lattice.toml", "[volume]\nsignal = \"ml\"\nlattice = \"cc\"\nsamples = 4096\n[render]\nfilter = \"box-spline\"\n")
scene("scene-step-negative.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\n[render]\nstep = -0.5\n")
scene("scene-step-nan.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\n[render]\nstep = nan\n")
scene("scene-size-zero.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\n[render]\nsize = [0, 0]\n")
scene("scene-fov-180.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\n[camera]\nfov = 180\n")
scene("scene-distance.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\n[camera]\ndistance = -1\n")
scene("scene-termination.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\n[render]\ntermination = 0\n")
scene("scene-transfer-order.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\n[transfer]\npoints = [[0.8, 1, 1, 1, 1], [0.2, 0, 0, 0, 0]]\n")
scene("scene-transfer-alpha.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\n[transfer]\npoints = [[0.0, 1, 1, 1, 2.5], [1.0, 0, 0, 0, 0]]\n")
scene("scene-transfer-empty.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\n[transfer]\npoints = []\n")
scene("scene-both-volumes.toml", "[volume]\nsignal = \"ml\"\npath = \"nrrd-magic.nrrd\"\n")
scene("scene-samples.toml", "[volume]\nsignal = \"ml\"\nsamples = 10\n")
scene("scene-missing-volume.toml", "[volume]\npath = \"no-such-volume.nrrd\"\n")
scene("scene-bad-volume.toml", "[volume]\npath = \"nrrd-short-data.nrrd\"\n")
scene("scene-nan-volume.toml", "[volume]\npath = \"nrrd-nan-values.nrrd\"\nnon_finite = \"error\"\n")
scene("scene-bricks.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\nbricks = 3\n")
scene("scene-non-finite.toml", "[volume]\npath = \"nrrd-nan-values.nrrd\"\nnon_finite = \"sometimes\"\n")
scene("scene-projection.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\n[camera]\nprojection = \"fisheye\"\n")
scene("scene-lattice.toml", "[volume]\nsignal = \"ml\"\nlattice = \"hcp\"\n")
scene("scene-shading.toml", "[volume]\nsignal = \"ml\"\nsamples = 4096\n[lighting]\nshading = \"toon\"\n")
put("scene-not-utf8.toml", b"[volume]\nsignal = \"\xff\xfe\"\n")
print(len([f for f in os.listdir(here) if f != "make.py"]), "files and folders")
