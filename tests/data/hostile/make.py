#!/usr/bin/env python3
"""Writes the hostile inputs of tests/hostile.rs (issue 30: no panic, no hang, a memory limit
that bounds every decoded byte) into OUTDIR and prints the cases as one JSON list on stdout.

Run: python3 tests/data/hostile/make.py OUTDIR   (needs numpy, pydicom 3, nibabel)

Each case is an object:
  name        unique, short
  args        the bravais argv after the program name (paths inside OUTDIR)
  expect      "exit0": exit 0 (and `creates`/`nrrd` hold);
              "exit2": exit 2 with one stderr line "bravais: error: ..." containing `needle`;
              "clean": either of the two (a hostile but legal input: refusing it with a clear
              line is as good as rendering it, as long as the run is quick and bounded)
  needle      substring of the error line (case-insensitive), for exit2/clean
  max_memory  bytes of the memory limit the run is under: given as --max-memory in `args`
              where the case is about it, and always as BRAVAIS_MAX_MEMORY in `env`
  env         extra environment variables
  creates     files that must exist after an exit 0
  nrrd        an NRRD a successful `convert` wrote: `info --json` on it must succeed with
              finite min/max, and its samples must hold no NaN
Everything is generated here from its description (no binary blobs are committed), so a case
reads as what it tests. The files are small (the largest is a ~1 MB Zarr chunk).
"""
import base64, json, os, struct, sys, zlib

import numpy as np

out = os.path.abspath(sys.argv[1])
os.makedirs(out, exist_ok=True)
MiB = 1 << 20
LIMIT = 64 * MiB          # the memory limit of every case that does not name its own
cases = []


def p(name):
    return os.path.join(out, name)


def put(name, data):
    os.makedirs(os.path.dirname(p(name)), exist_ok=True)
    with open(p(name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())
    return p(name)


def case(name, args, expect, needle="", max_memory=LIMIT, memory_arg=False, env=None,
         creates=(), nrrd=None):
    args = [str(a) for a in args]
    if memory_arg:
        args += ["--max-memory", str(max_memory)]
    e = {"BRAVAIS_MAX_MEMORY": str(max_memory)}
    e.update(env or {})
    cases.append({"name": name, "args": args, "expect": expect, "needle": needle,
                  "max_memory": max_memory, "env": e, "creates": list(creates), "nrrd": nrrd})


def render(path, *extra, size="32x32", png=None):
    png = png or p("out.png")
    return ["render", path, "--size", size, "-o", png, *extra]


# ---------------------------------------------------------------------------------------------
# DICOM, written with pydicom (fixed UIDs, so the files are the same on every run)
import pydicom
from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.uid import ExplicitVRLittleEndian, RLELossless, JPEGBaseline8Bit


def dicom(rows, cols, frames=None, bits=16, ts=ExplicitVRLittleEndian):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = "1.2.840.10008.5.1.4.1.1.2"   # CT Image Storage
    meta.MediaStorageSOPInstanceUID = "1.2.826.0.1.3680043.10.30.1"
    meta.TransferSyntaxUID = ts
    ds = Dataset()
    ds.file_meta = meta
    ds.SOPClassUID = meta.MediaStorageSOPClassUID
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = "CT"
    ds.StudyInstanceUID = "1.2.826.0.1.3680043.10.30.2"
    ds.SeriesInstanceUID = "1.2.826.0.1.3680043.10.30.3"
    ds.Rows, ds.Columns = rows, cols
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.BitsAllocated, ds.BitsStored, ds.HighBit = bits, bits, bits - 1
    ds.PixelRepresentation = 0
    if frames is not None:
        ds.NumberOfFrames = frames
    return ds


def save(ds, name):
    """Writes `name` into a folder of its own: bravais given one slice file looks at the other
    files of its folder (the rest of the series), so cases must not share one."""
    path = p(f"{name[:-4]}/{name}")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    ds.save_as(path, enforce_file_format=True)
    return path


def encapsulated(ds, frames, offset_table=True):
    """Pixel data as fragments, by hand (pydicom's encapsulate refuses an empty frame): the
    basic offset table (or an empty one, which PS3.5 A.4 allows), one item per frame; pydicom
    appends the sequence delimiter."""
    item = lambda b: struct.pack("<HHI", 0xFFFE, 0xE000, len(b)) + b
    frames = [f + b"\0" * (len(f) % 2) for f in frames]
    starts = [sum(8 + len(g) for g in frames[:k]) for k in range(len(frames))]
    bot = struct.pack(f"<{len(frames)}I", *starts) if offset_table else b""
    ds.PixelData = item(bot) + b"".join(item(f) for f in frames)
    ds["PixelData"].VR = "OB"
    ds["PixelData"].is_undefined_length = True
    return ds


# RLE Lossless: a valid one (the control), then a frame that is empty, garbage, truncated.
ds = dicom(16, 16, 2)
ds.compress(RLELossless, (np.arange(512, dtype="<u2") * 7).reshape(2, 16, 16))
case("dicom-rle-valid", ["info", save(ds, "rle-valid.dcm")], "exit0")
rle_header = lambda offsets: struct.pack("<16I", len(offsets), *offsets, *[0] * (15 - len(offsets)))
for kind, frame in [
    ("empty", b""),
    # a header claiming 0xDEADBEEF segments at offsets past the end, then noise
    ("garbage", struct.pack("<16I", 0xDEADBEEF, *range(0xFFFFFF00, 0xFFFFFF0F)) + bytes(range(64))),
    # 16-bit samples need two segments of 256 bytes; these stop a few bytes into the first.
    # The replicate run (-127: 128 copies) repeats until the data runs out.
    ("truncated", rle_header([64, 64 + 6]) + bytes([0x81, 0x00, 0x81, 0x00, 0x7F, 0x01])),
]:
    ds = encapsulated(dicom(16, 16, 1, ts=RLELossless), [frame])
    case(f"dicom-rle-{kind}", ["info", save(ds, f"rle-{kind}.dcm")], "exit2", needle="rle-")

# JPEG baseline: an 8x8 8-bit grey JPEG (PIL wrote it; base64 so the file needs no PIL), as a
# control, then with its SOF0 claiming 65535 x 65535 inside an 8x8 DICOM, then stored in a DICOM
# that says BitsAllocated 16 (pydicom refuses it: the JPEG's precision is 8).
JPEG = base64.b64decode(
    "/9j/4AAQSkZJRgABAQAAAQABAAD/2wBDAAMCAgMCAgMDAwMEAwMEBQgFBQQEBQoHBwYIDAoMDAsKCwsNDhIQDQ4RDgsL"
    "EBYQERMUFRUVDA8XGBYUGBIUFRT/wAALCAAIAAgBAREA/8QAHwAAAQUBAQEBAQEAAAAAAAAAAAECAwQFBgcICQoL/8QA"
    "tRAAAgEDAwIEAwUFBAQAAAF9AQIDAAQRBRIhMUEGE1FhByJxFDKBkaEII0KxwRVS0fAkM2JyggkKFhcYGRolJicoKSo0"
    "NTY3ODk6Q0RFRkdISUpTVFVWV1hZWmNkZWZnaGlqc3R1dnd4eXqDhIWGh4iJipKTlJWWl5iZmqKjpKWmp6ipqrKztLW2"
    "t7i5usLDxMXGx8jJytLT1NXW19jZ2uHi4+Tl5ufo6erx8vP09fb3+Pn6/9oACAEBAAA/AIvDX/BNv7n/ABK//Idf/9k=")
sof = JPEG.index(b"\xff\xc0")
assert JPEG[sof + 4] == 8 and JPEG[sof + 5:sof + 9] == b"\x00\x08\x00\x08"


def jpeg_dicom(name, jpeg, bits):
    ds = encapsulated(dicom(8, 8, 1, bits=bits, ts=JPEGBaseline8Bit), [jpeg])
    ds.BitsStored, ds.HighBit = 8, 7
    return save(ds, name)


case("dicom-jpeg-valid", ["info", jpeg_dicom("jpeg-valid.dcm", JPEG, 8)], "exit0")
huge = bytearray(JPEG)
huge[sof + 5:sof + 9] = struct.pack(">HH", 65535, 65535)
case("dicom-jpeg-sof-65535", ["info", jpeg_dicom("jpeg-huge-sof.dcm", bytes(huge), 8)], "exit2",
     needle="jpeg-huge-sof.dcm")
case("dicom-jpeg8-in-16bit", ["info", jpeg_dicom("jpeg8-bits16.dcm", JPEG, 16)], "exit2",
     needle="jpeg8-bits16.dcm")

# NumberOfFrames far past the pixel data, on a 1x1 16-bit image (native, explicit VR LE).
for name, frames in [("frames-4294967295", 2**32 - 1), ("frames-100000000", 10**8)]:
    ds = dicom(1, 1, frames)
    ds.PixelData = b"\x01\x00"
    case(f"dicom-{name}", ["info", save(ds, f"{name}.dcm"), "--max-memory", LIMIT], "exit2",
         needle=f"{name}.dcm")

# RescaleSlope 1e-320 (a subnormal f64): the values collapse to a few subnormals.
ds = dicom(8, 8, 4)
ds.PixelData = (np.arange(256, dtype="<u2") * 9).tobytes()
ds.RescaleSlope = "1e-320"
ds.RescaleIntercept = "0"
slope = save(ds, "slope-subnormal.dcm")

# PixelData claiming 0xFFFFFFF0 bytes in a file of a few hundred bytes, written by hand.
def elem(group, el, vr, value):
    if isinstance(value, str):
        value = value.encode()
        if len(value) % 2:
            value += b"\0" if vr == "UI" else b" "
    head = struct.pack("<HH", group, el) + vr.encode()
    if vr in ("OB", "OW", "SQ", "UN", "UT"):
        return head + b"\0\0" + struct.pack("<I", len(value)) + value
    return head + struct.pack("<H", len(value)) + value


us = lambda v: struct.pack("<H", v)
meta = (elem(2, 1, "OB", b"\0\1") + elem(2, 2, "UI", "1.2.840.10008.5.1.4.1.1.2")
        + elem(2, 3, "UI", "1.2.826.0.1.3680043.10.30.9") + elem(2, 0x10, "UI", "1.2.840.10008.1.2.1"))
meta = elem(2, 0, "UL", struct.pack("<I", len(meta))) + meta
body = (elem(8, 0x16, "UI", "1.2.840.10008.5.1.4.1.1.2") + elem(8, 0x18, "UI", "1.2.826.0.1.3680043.10.30.9")
        + elem(8, 0x60, "CS", "CT") + elem(0x20, 0xD, "UI", "1.2.826.0.1.3680043.10.30.2")
        + elem(0x20, 0xE, "UI", "1.2.826.0.1.3680043.10.30.3")
        + elem(0x28, 2, "US", us(1)) + elem(0x28, 4, "CS", "MONOCHROME2")
        + elem(0x28, 0x10, "US", us(512)) + elem(0x28, 0x11, "US", us(512))
        + elem(0x28, 0x100, "US", us(16)) + elem(0x28, 0x101, "US", us(16))
        + elem(0x28, 0x102, "US", us(15)) + elem(0x28, 0x103, "US", us(0)))
pixel_head = struct.pack("<HH", 0x7FE0, 0x10) + b"OW\0\0" + struct.pack("<I", 0xFFFFFFF0)
lying = bytes(128) + b"DICM" + meta + body + pixel_head + bytes(range(256)) * 2 + bytes(range(0, 256, 2))
lying = lying[:800]
assert len(lying) == 800
case("dicom-pixeldata-0xfffffff0", ["info", put("pixel-length/pixel-length.dcm", lying)], "exit2",
     needle="pixel-length.dcm")

# Found by the dicom fuzz target: an element with an unknown VR ('ss': dicom-rs reads it as UN,
# with a 32-bit length) claiming 0x73737373 bytes, in a deflated data set (PS3.5 A.5) and in a
# plain one. dicom-object allocated the claim first: 1.9 GB of RSS.
claim = struct.pack("<HH", 0x7373, 0x7373) + b"ss\0\0" + struct.pack("<I", 0x73737373) + bytes(64)
meta_ts = lambda ts: (lambda m: elem(2, 0, "UL", struct.pack("<I", len(m))) + m)(
    elem(2, 1, "OB", b"\0\1") + elem(2, 2, "UI", "1.2.840.10008.5.1.4.1.1.2")
    + elem(2, 3, "UI", "1.2.826.0.1.3680043.10.30.9") + elem(2, 0x10, "UI", ts))
z = zlib.compressobj(9, zlib.DEFLATED, -15)
deflated = z.compress(body + claim) + z.flush()
case("dicom-deflated-unknown-vr-claim",
     ["info", put("deflated-claim/deflated-claim.dcm",
                  bytes(128) + b"DICM" + meta_ts("1.2.840.10008.1.2.1.99") + deflated)],
     "exit2", needle="deflated-claim.dcm")
case("dicom-unknown-vr-claim",
     ["info", put("unknown-vr/unknown-vr.dcm",
                  bytes(128) + b"DICM" + meta_ts("1.2.840.10008.1.2.1") + body + claim)],
     "exit2", needle="unknown-vr.dcm")

# ---------------------------------------------------------------------------------------------
# Extreme floats: DICOM slope 1e-320, NIfTI f64 at +-f64::MAX, NIfTI f64 subnormals. Through
# render (first look, mip, slice), profile and convert; convert's NRRD must be finite.
import nibabel as nib

F64_MAX = np.finfo(np.float64).max
g = np.indices((8, 8, 8)).sum(axis=0)
vol_max = np.where(g % 2 == 0, F64_MAX, -F64_MAX).astype("<f8")
vol_max[2:6, 2:6, 2:6] = 0.0
vol_sub = (g.astype("<f8") * 5e-324)            # 0 .. 21 * 2^-1074, every value subnormal
for name, a in [("nifti-f64-max", vol_max), ("nifti-f64-subnormal", vol_sub)]:
    img = nib.Nifti1Image(a, np.eye(4))
    img.header.set_data_dtype(np.float64)
    nib.save(img, p(f"{name}.nii"))
    assert np.array_equal(np.asarray(nib.load(p(f"{name}.nii")).dataobj), a)
for name, path, expect in [("dicom-slope-1e-320", slope, "clean"),
                           ("nifti-f64-max", p("nifti-f64-max.nii"), "exit0"),
                           ("nifti-f64-subnormal", p("nifti-f64-subnormal.nii"), "exit0")]:
    needle = os.path.basename(path)
    png = p(f"{name}.png")
    case(f"{name}-render", render(path, png=png), expect, needle, creates=[png])
    case(f"{name}-mip", render(path, "--mode", "mip", png=png), expect, needle, creates=[png])
    case(f"{name}-slice", render(path, "--mode", "slice", png=png), expect, needle, creates=[png])
    case(f"{name}-profile", ["profile", path, "--runs", "1", "--size", "32x32", "-o", png],
         expect, needle, creates=[png])
    nr = p(f"{name}-converted.nrrd")
    case(f"{name}-convert", ["convert", path, nr], expect, needle, creates=[nr], nrrd=nr)

# ---------------------------------------------------------------------------------------------
# Zarr decompression bombs, written by hand: ~1 MB on disk, 1 GiB decoded.
GiB = 1 << 30


def gzip_zeros(n):
    """A one-member gzip stream of n zero bytes (n a multiple of 16 MiB), built from identical
    full-flushed deflate segments so that it costs no 1 GiB buffer and no minutes here."""
    seg_len = 16 * MiB
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    seg = c.compress(bytes(seg_len)) + c.flush(zlib.Z_FULL_FLUSH)  # byte-aligned, not final
    crc = 0
    zero = bytes(seg_len)
    for _ in range(n // seg_len):
        crc = zlib.crc32(zero, crc)
    return (b"\x1f\x8b\x08\x00\x00\x00\x00\x00\x00\xff" + seg * (n // seg_len)
            + b"\x03\x00" + struct.pack("<II", crc, n & 0xFFFFFFFF))


def zstd_zeros(n):
    """A zstd frame of n zero bytes (n a multiple of 128 KiB) as RLE blocks (RFC 8878 3.1.1.2):
    4 bytes per 128 KiB, the frame content size in the header."""
    block = 128 << 10
    head = b"\x28\xb5\x2f\xfd" + bytes([0xA0]) + struct.pack("<I", n)   # FCS 4 bytes, single segment
    blocks = [struct.pack("<I", (int(i == n // block - 1)) | (1 << 1) | (block << 3))[:3] + b"\0"
              for i in range(n // block)]
    return head + b"".join(blocks)


def zarr3(store, shape, chunks, codec):
    put(f"{store}/zarr.json", json.dumps({
        "zarr_format": 3, "node_type": "array", "shape": shape, "data_type": "uint8",
        "chunk_grid": {"name": "regular", "configuration": {"chunk_shape": chunks}},
        "chunk_key_encoding": {"name": "default", "configuration": {"separator": "/"}},
        "fill_value": 0, "codecs": [{"name": "bytes", "configuration": {"endian": "little"}}] + codec,
        "attributes": {}}))
    return p(store)


gz = gzip_zeros(GiB)
zs = zstd_zeros(GiB)
GZIP = [{"name": "gzip", "configuration": {"level": 9}}]
ZSTD = [{"name": "zstd", "configuration": {"level": 1, "checksum": False}}]
for codec, stream, cfg in [("gzip", gz, GZIP), ("zstd", zs, ZSTD)]:
    # the array says 1 GiB: refused on its declared size
    s = zarr3(f"bomb-{codec}-declared.zarr", [1024, 1024, 1024], [1024, 1024, 1024], cfg)
    put(f"bomb-{codec}-declared.zarr/c/0/0/0", stream)
    case(f"zarr-{codec}-1GiB-declared", ["info", s], "exit2", "memory", memory_arg=True)
    # the array says 64^3 = 256 KiB, its one chunk inflates to 1 GiB: the decoder must stop
    s = zarr3(f"bomb-{codec}-small.zarr", [64, 64, 64], [64, 64, 64], cfg)
    put(f"bomb-{codec}-small.zarr/c/0/0/0", stream)
    case(f"zarr-{codec}-1GiB-in-small-chunk", ["info", s], "exit2", "bomb-" + codec, memory_arg=True)
# Zarr v2, gzip, the same bomb behind a 64^3 .zarray
put("bomb-v2.zarr/.zarray", json.dumps({
    "zarr_format": 2, "shape": [64, 64, 64], "chunks": [64, 64, 64], "dtype": "|u1",
    "compressor": {"id": "gzip", "level": 9}, "fill_value": 0, "order": "C", "filters": None}))
put("bomb-v2.zarr/0.0.0", gz)
case("zarr-v2-gzip-1GiB-in-small-chunk", ["info", p("bomb-v2.zarr")], "exit2", "bomb-v2",
     memory_arg=True)
# 4D: one chunk spans all 256 frames of 1 MiB each (256 MiB decoded); frame 0 fits in 2M.
s = zarr3("frames-256.zarr", [256, 16, 256, 256], [256, 16, 256, 256], GZIP)
put("frames-256.zarr/c/0/0/0/0", gzip_zeros(256 * MiB))
for cmd in (["info", s], render(s)):
    case(f"zarr-4d-one-chunk-256-frames-{cmd[0]}", cmd, "clean", "memory", max_memory=2 * MiB,
         memory_arg=True)

# ---------------------------------------------------------------------------------------------
# Scenes and options that ask for too much work or memory.
def nrrd_u8(name, n):
    z, y, x = np.indices((n, n, n))
    r = np.sqrt((x - n / 2) ** 2 + (y - n / 2) ** 2 + (z - n / 2) ** 2)
    data = np.clip(255 - r * 255 / (n / 2), 0, 255).astype(np.uint8)
    return put(name, f"NRRD0004\ntype: uint8\ndimension: 3\nsizes: {n} {n} {n}\nencoding: raw\n\n".encode()
               + data.tobytes())


nrrd_u8("ball27.nrrd", 27)
DVR = '[volume]\npath = "ball27.nrrd"\n[render]\nmode = "dvr"\nsize = [32, 32]\n' \
      '[transfer]\npoints = [[0.0, 0, 0, 0, 0], [1.0, 1, 1, 1, 0.5]]\n'
case("scene-point-light-1e20-shadows", ["render", put("light-1e20.toml", DVR +
     '[[lights]]\ntype = "point"\nposition = [1e20, 1e20, 1e20]\n[shadows]\n'), "-o", p("out.png")],
     "clean", "lights[0]", creates=[p("out.png")])
case("threads-4294967296", render(p("ball27.nrrd"), "--threads", "4294967296"), "clean", "threads")
case("threads-0", render(p("ball27.nrrd"), "--threads", "0"), "clean", "threads")
case("size-16384x16384-max-memory-64M", render(p("ball27.nrrd"), size="16384x16384"), "exit2",
     "memory", memory_arg=True)
case("occlusion-resolution-512-on-27^3", ["render", put("occlusion-512.toml", DVR +
     '[occlusion]\nresolution = 512\n'), "-o", p("out.png")], "clean", "occlusion.resolution",
     memory_arg=True, creates=[p("out.png")])
eight = "".join(f'[[lights]]\ntype = "directional"\ndirection = [{(i % 3) - 1}.0, {(i // 3) % 3 - 1}.5, -1.0]\n'
                for i in range(8))
case("eight-lights-shadows-resolution-512", ["render", put("lights-8-512.toml", DVR + eight +
     '[shadows]\nresolution = 512\n'), "-o", p("out.png")], "clean", "shadows.resolution",
     memory_arg=True, creates=[p("out.png")])
case("shadow-rays-step-0.001", ["render", put("shadow-rays.toml", DVR +
     '[[lights]]\ntype = "directional"\ndirection = [-0.5, -0.6, -0.6]\n[shadows]\nmethod = "rays"\n'),
     "--step", "0.001", "-o", p("out.png")], "clean", "step", creates=[p("out.png")])

# ---------------------------------------------------------------------------------------------
# FIFOs (nothing ever writes to them: opening one for reading blocks forever).
os.makedirs(p("fifo-dcm"))
os.mkfifo(p("fifo-dcm/x.dcm"))
case("fifo-x.dcm", ["info", p("fifo-dcm/x.dcm")], "exit2", "x.dcm")
# a good slice file whose folder also holds a FIFO, or a slice claiming 2^31-1 frames: opening
# the good one looks at its siblings (the rest of the series) and must neither block nor crash
ds = dicom(4, 4)
ds.PixelData = (np.arange(16, dtype="<u2") * 9).tobytes()
good = save(ds, "sibling-fifo.dcm")
os.mkfifo(p("sibling-fifo/y.dcm"))
case("dicom-slice-beside-fifo", ["info", good], "clean", "y.dcm")
good = save(ds, "sibling-frames.dcm")
bad = dicom(4, 4, 2**31 - 1)
bad.SOPInstanceUID = bad.file_meta.MediaStorageSOPInstanceUID = "1.2.826.0.1.3680043.10.30.7"
bad.PixelData = bytes(32)
bad.save_as(p("sibling-frames/z.dcm"), enforce_file_format=True)
case("dicom-slice-beside-2^31-frames", ["info", good], "clean", "z.dcm")
os.makedirs(p("fifo-meta.zarr"))
os.mkfifo(p("fifo-meta.zarr/zarr.json"))
case("fifo-zarr.json", ["info", p("fifo-meta.zarr")], "exit2", "fifo-meta.zarr")
zarr3("fifo-chunk.zarr", [2, 3, 4], [2, 3, 4], [])
os.makedirs(p("fifo-chunk.zarr/c/0/0"))
os.mkfifo(p("fifo-chunk.zarr/c/0/0/0"))
case("fifo-zarr-chunk", ["info", p("fifo-chunk.zarr")], "exit2", "fifo-chunk.zarr")
os.mkfifo(p("tf2d.png"))
case("fifo-transfer-image", ["render", put("fifo-tf.toml", '[volume]\npath = "ball27.nrrd"\n'
     '[render]\nmode = "dvr"\nsize = [16, 16]\n[transfer]\nimage = "tf2d.png"\nimage_gradient_max = 0.2\n'), "-o", p("out.png")],
     "exit2", "tf2d.png")

# ---------------------------------------------------------------------------------------------
# Terminal control bytes in a value that reaches the error line (tests/hostile.rs checks every
# error line for them): raw in a TOML string (a parse error), as TOML escapes in a mode name, and
# in a volume path that does not exist.
OSC = "\x1b]0;pwned\x07\x1b[2J"
case("control-bytes-raw-in-toml", ["render", put("ctl-raw.toml", f'[render]\nmode = "{OSC}"\n'),
     "-o", p("out.png")], "exit2", "ctl-raw.toml")
case("control-bytes-escaped-mode", ["render", put("ctl-mode.toml",
     '[volume]\nsignal = "sphere"\nsamples = 4096\n[render]\nmode = "\\u001b]0;pwned\\u0007\\u001b[2J"\n'),
     "-o", p("out.png")], "exit2", "ctl-mode.toml")
case("control-bytes-volume-path", ["render", put("ctl-path.toml",
     '[volume]\npath = "\\u001b]0;pwned\\u0007\\u001b[2J.nrrd"\n'), "-o", p("out.png")], "exit2", "pwned")

# ---------------------------------------------------------------------------------------------
case("profile-o-writes-png", ["profile", "--signal", "sphere", "--samples", "4096", "--runs", "1",
     "--size", "16x16", "-o", p("p.png")], "exit0", creates=[p("p.png")])

json.dump(cases, sys.stdout, indent=1)
print()
