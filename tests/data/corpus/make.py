#!/usr/bin/env python3
"""Writes the malformed-input corpus of tests/corpus.rs into this folder: mutants of the valid
fuzz seeds in fuzz/seeds/ (NRRD, NIfTI, VTK, MetaImage, .dat, npy/npz, raw, scenes) and of small
DICOM files, DICOM folders and Zarr stores written here with pydicom and zarr: truncations at
many offsets, header fields replaced by hostile values (0, -1, 2^31, 2^63, NaN, huge, empty,
non-UTF-8), bytes flipped at fixed positions, wrong magic, and a few hand-made hostile shapes.
Deterministic: every choice comes from a random.Random seeded by the mutant's name.

  python3 tests/data/corpus/make.py                   rewrite the inputs (keeps expected.tsv)
  python3 tests/data/corpus/make.py --record BIN      also run BIN on every input and rewrite
                                                       expected.tsv from what it does

expected.tsv, one row per run: file (relative to this folder), command (`info` or `render`, then
any extra arguments), expected outcome (exit0 or exit2), names (the path the error line must
hold after `bravais: error: `: the file, or the folder of a multi-file input), comment. A row whose run is WRONG
today (panic, signal, time-out past 30 s, memory past the limit + 150 MiB, exit 2 with more than
one line or not naming the file, exit 0 with a non-finite value range, another exit code) is
recorded as exit2 with the comment `failed before the issue-30 fixes: ...`, so that it becomes a regression test once
fixed. `render` rows are recorded for the inputs whose `info` loads (exit0).
"""
import base64, gzip, io, json, os, random, shutil, struct, subprocess, sys, zipfile, zlib

here = os.path.dirname(os.path.abspath(__file__))
seeds = os.path.join(here, "..", "..", "..", "fuzz", "seeds")
SPLIT = b"\n--bravais-fuzz-data--\n"
KEEP = {"make.py", "expected.tsv"}
for f in os.listdir(here):
    if f not in KEEP:
        q = os.path.join(here, f)
        shutil.rmtree(q) if os.path.isdir(q) else os.remove(q)

cases = []      # dicts: file, names, args
seen = set()


def put(rel, data):
    path = os.path.join(here, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def case(rel, names=None, args="", valid=False):
    """`valid`: a legal file, expected to load and render whatever the binary does today."""
    assert rel not in seen, rel
    seen.add(rel)
    cases.append({"file": rel, "names": names or rel, "args": args, "valid": valid})


def single(rel, data, args="", valid=False):
    if rel.startswith("dicom/"):
        # bravais given one slice file reads its folder for the rest of the series, so each
        # DICOM file is alone in a folder of its own
        multi(rel[:-4], {os.path.basename(rel): data}, os.path.basename(rel), args=args, valid=valid)
        return
    put(rel, data)
    case(rel, args=args, valid=valid)


def multi(folder, files, opens=None, args="", valid=False):
    """A case of several files in `folder`; `opens` (a name in it) is what bravais is given,
    else the folder itself. The error must name something in the folder."""
    for name, data in files.items():
        put(f"{folder}/{name}", data)
    if not files:
        os.makedirs(os.path.join(here, folder), exist_ok=True)
    case(f"{folder}/{opens}" if opens else folder, names=folder, args=args, valid=valid)


def seed(target, name):
    with open(os.path.join(seeds, target, name), "rb") as f:
        return f.read()


def cut(data):
    i = data.index(SPLIT)
    return data[:i], data[i + len(SPLIT):]


# Hostile replacements for a text field's value: (tag for the file name, bytes).
HOSTILE = [("0", b"0"), ("neg1", b"-1"), ("2p31", b"2147483648"), ("2p32", b"4294967296"),
           ("2p63", b"9223372036854775808"), ("nan", b"nan"), ("inf", b"inf"),
           ("1e400", b"1e400"), ("empty", b""), ("nonutf8", b"\xff\xfe\x80")]
TOKEN = [("0", b"0"), ("neg1", b"-1"), ("2p31", b"2147483648"), ("nan", b"nan")]


def rng(name):
    return random.Random("bravais-corpus/" + name)


def truncations(data, extra=()):
    n = len(data)
    offs = {0, 1, 2, 4, 8, n // 4, n // 2, (3 * n) // 4, n - 1, *extra}
    return sorted(o for o in offs if 0 <= o < n)


def flips(data, name, count, lo=0, hi=None):
    """`count` mutants of `data`, each with one byte at a position of [lo, hi) xor-ed."""
    r = rng(name)
    hi = len(data) if hi is None else hi
    out = {}
    while len(out) < min(count, 4 * (hi - lo)):
        i = r.randrange(lo, max(lo + 1, hi))
        m = r.choice([0x01, 0x20, 0x80, 0xFF])
        b = bytearray(data)
        b[i] ^= m
        out[f"{i}x{m:02x}"] = bytes(b)
    return sorted(out.items())


def text_mutants(header, sep, skip_first=True, keys=None, values=HOSTILE):
    """Mutants of a text header of `key SEP value` lines: each field's whole value replaced by
    each hostile value, and the first token of a multi-token value by each of TOKEN."""
    lines = header.split(b"\n")
    out = []
    for i, line in enumerate(lines):
        if (skip_first and i == 0) or sep not in line:
            continue
        k, v = line.split(sep, 1)
        key = k.strip().decode("latin-1")
        if keys is not None and key not in keys:
            continue
        tag = key.replace(" ", "_").replace(".", "_").replace("/", "_")
        for vt, hv in values:
            l2 = list(lines)
            l2[i] = k + sep + hv
            out.append((f"{tag}-{vt}", b"\n".join(l2)))
        toks = v.split()
        if len(toks) > 1:
            for vt, hv in TOKEN:
                l2 = list(lines)
                l2[i] = k + sep + b" ".join([hv] + toks[1:])
                out.append((f"{tag}-first-{vt}", b"\n".join(l2)))
    return out


# ---------------------------------------------------------------------------------------------
# NRRD
for name in ["raw.nrrd", "ascii.nrrd", "gzip.nrrd", "be16.nrrd", "bcc.nrrd", "fcc.nrrd"]:
    data = seed("nrrd", name)
    stem = name[:-5]
    h = data.index(b"\n\n")
    head, body = data[:h], data[h:]
    keys = None
    values = HOSTILE
    if stem in ("ascii", "gzip"):
        keys = {"encoding", "sizes"}
    if stem == "bcc":
        keys = {"sizes", "space directions", "kinds", "bravais.lattice", "bravais.coset_offsets",
                "bravais.coset_spacing", "bravais.storage", "bravais.version"}
    if stem == "fcc":
        keys = {"sizes", "bravais.lattice", "bravais.storage", "bravais.coset_offsets", "kinds"}
        values = HOSTILE[:6]
    for tag, hd in text_mutants(head, b":", keys=keys, values=values):
        single(f"nrrd/{stem}--{tag}.nrrd", hd + body)
    for o in truncations(data, extra=(h - 1, h, h + 1, h + 2)):
        single(f"nrrd/{stem}--cut{o}.nrrd", data[:o])
    for tag, d in flips(data, f"nrrd/{stem}", 8, 0, h + 2):
        single(f"nrrd/{stem}--flip{tag}.nrrd", d)
raw = seed("nrrd", "raw.nrrd")
h = raw.index(b"\n\n")
for tag, magic in [("NRRD0009", b"NRRD0009"), ("NRRD", b"NRRD"), ("lower", b"nrrd0005"), ("none", b"")]:
    single(f"nrrd/raw--magic-{tag}.nrrd", magic + raw[8:])
single("nrrd/raw--crlf.nrrd", raw[:h].replace(b"\n", b"\r\n") + b"\r\n\r\n" + raw[h + 2:])
single("nrrd/raw--no-blank-line.nrrd", raw[:h + 1])
single("nrrd/raw--duplicate-sizes.nrrd", raw[:h] + b"\nsizes: 400 300 200" + raw[h:])
single("nrrd/raw--long-line.nrrd", raw[:h] + b"\ncontent: " + b"x" * 200000 + raw[h:])
single("nrrd/raw--dimension-0-no-sizes.nrrd", raw.replace(b"dimension: 3", b"dimension: 0").replace(b"sizes: 4 3 2", b"sizes:"))
single("nrrd/raw--sizes-many.nrrd", raw.replace(b"sizes: 4 3 2", b"sizes: " + b"1 " * 5000 + b"24"))
single("nrrd/raw--line-skip-huge.nrrd", raw[:h] + b"\nline skip: 2147483647" + raw[h:])
single("nrrd/raw--byte-skip-neg.nrrd", raw[:h] + b"\nbyte skip: -2" + raw[h:])
single("nrrd/raw--byte-skip-2p63.nrrd", raw[:h] + b"\nbyte skip: 9223372036854775807" + raw[h:])
asc = seed("nrrd", "ascii.nrrd")
h = asc.index(b"\n\n")
for tag, tok in [("nan", b"nan"), ("1e400", b"1e400"), ("neg", b"-5"), ("word", b"abc"),
                 ("hex", b"0x10"), ("300", b"300"), ("2p64", b"18446744073709551616")]:
    single(f"nrrd/ascii--token-{tag}.nrrd", asc[:h + 2] + tok + asc[h + 2:].split(b" ", 1)[1])
single("nrrd/ascii--few-tokens.nrrd", asc[:h + 2] + b"1 2 3")
single("nrrd/ascii--many-tokens.nrrd", asc + b" 1" * 100000)
gz = seed("nrrd", "gzip.nrrd")
h = gz.index(b"\n\n") + 2
gzhead, gzbody = gz[:h], gz[h:]
for o in truncations(gzbody):
    single(f"nrrd/gzip--stream-cut{o}.nrrd", gzhead + gzbody[:o])
for tag, d in flips(gzbody, "nrrd/gzip-stream", 6):
    single(f"nrrd/gzip--stream-flip{tag}.nrrd", gzhead + d)
single("nrrd/gzip--two-members.nrrd", gzhead + gzbody + gzbody)
single("nrrd/gzip--trailing-garbage.nrrd", gzhead + gzbody + b"garbage")
single("nrrd/gzip--inflates-to-16MiB.nrrd", gzhead + gzip.compress(bytes(16 << 20), mtime=0))
# detached: header + d.raw in a folder of its own
dh, dd = cut(seed("nrrd", "detached"))
for tag, hd in text_mutants(dh, b":", keys={"sizes", "type", "data file", "encoding"}):
    multi(f"nrrd/detached--{tag}", {"v.nhdr": hd + b"\n", "d.raw": dd}, "v.nhdr")
for o in [0, 1, 12, 23]:
    multi(f"nrrd/detached--data-cut{o}", {"v.nhdr": dh + b"\n", "d.raw": dd[:o]}, "v.nhdr")
multi("nrrd/detached--data-missing", {"v.nhdr": dh + b"\n"}, "v.nhdr")
multi("nrrd/detached--data-longer", {"v.nhdr": dh + b"\n", "d.raw": dd + bytes(1000)}, "v.nhdr")
for tag, df in [("self", b"v.nhdr"), ("dot", b"."), ("dotdot", b".."),
                ("list-empty", b"LIST"), ("printf-2p31", b"d%03d.raw 0 2147483647 1 2"),
                ("printf-step0", b"d%d.raw 0 2 0"), ("printf-neg", b"d%d.raw 5 0 1")]:
    hd = dh.replace(b"data file: d.raw", b"data file: " + df)
    multi(f"nrrd/detached--datafile-{tag}", {"v.nhdr": hd + b"\n", "d.raw": dd}, "v.nhdr")

# ---------------------------------------------------------------------------------------------
# NIfTI-1 (.nii, .nii.gz, .hdr/.img) and NIfTI-2
nii = seed("nifti", "nii")[1:]
N1 = {  # field: (offset, struct format, values)
    "sizeof_hdr": (0, "<i", [0, -1, 540, 2**31 - 1]),
    "dim0": (40, "<h", [0, -1, 4, 8, 32767]),
    "dim1": (42, "<h", [0, -1, 32767]),
    "dim3": (46, "<h", [0, -1, 32767]),
    "dim4": (48, "<h", [0, -1, 32767]),
    "datatype": (70, "<h", [0, 1, 128, 1536, 1792, 2304, -1]),
    "bitpix": (72, "<h", [0, 7, 64, -1]),
    "pixdim0": (76, "<f", [float("nan"), 0.0, -1.0]),
    "pixdim1": (80, "<f", [0.0, -1.0, float("nan"), float("inf"), 3e38, 1e-45]),
    "vox_offset": (108, "<f", [0.0, -1.0, float("nan"), float("inf"), 1e10, 351.0, 2.0**31]),
    "scl_slope": (112, "<f", [0.0, float("nan"), float("inf"), -1.0, 3e38, 1e-45]),
    "scl_inter": (116, "<f", [float("nan"), float("inf"), 3e38]),
    "qform_code": (252, "<h", [1, -1, 32767]),
    "sform_code": (254, "<h", [1, 2, 99, -1]),
    "quatern_b": (256, "<f", [float("nan"), 2.0, float("inf")]),
    "qoffset_x": (268, "<f", [float("nan"), 1e30]),
    "srow_x0": (280, "<f", [0.0, float("nan"), 1e30]),
}


def nifti_mutants(base, fields):
    for field, (off, fmt, vals) in fields.items():
        for v in vals:
            b = bytearray(base)
            struct.pack_into(fmt, b, off, v)
            yield f"{field}-{v!r}".replace("'", ""), bytes(b)


for tag, d in nifti_mutants(nii, N1):
    single(f"nifti/nii--{tag}.nii", d)
single("nifti/nii--sform-all-zero.nii", nii[:254] + struct.pack("<h", 1) + nii[256:280] + bytes(48) + nii[328:])
for tag, magic in [("n+2", b"n+2\0"), ("ni1", b"ni1\0"), ("zero", bytes(4))]:
    single(f"nifti/nii--magic-{tag}.nii", nii[:344] + magic + nii[348:])
single("nifti/nii--big-endian-sizeof.nii", struct.pack(">i", 348) + nii[4:])
for o in truncations(nii, extra=(100, 347, 348, 351, 352, 353)):
    single(f"nifti/nii--cut{o}.nii", nii[:o])
for tag, d in flips(nii, "nifti/nii", 10, 0, 352):
    single(f"nifti/nii--flip{tag}.nii", d)
# .nii.gz: a few header mutants compressed, and the stream itself cut and flipped
for tag, d in list(nifti_mutants(nii, {k: N1[k] for k in ("dim1", "datatype", "vox_offset", "scl_slope")})):
    single(f"nifti/gz--{tag}.nii.gz", gzip.compress(d, mtime=0))
niigz = gzip.compress(nii, mtime=0)
for o in truncations(niigz, extra=(10, 20)):
    single(f"nifti/gz--stream-cut{o}.nii.gz", niigz[:o])
for tag, d in flips(niigz, "nifti/gz", 6):
    single(f"nifti/gz--stream-flip{tag}.nii.gz", d)
single("nifti/gz--not-gzip.nii.gz", nii)
single("nifti/gz--inflates-to-16MiB.nii.gz", gzip.compress(nii + bytes(16 << 20), mtime=0))
# NIfTI-2
n2 = seed("nifti", "nifti2")[1:]
N2 = {
    "sizeof_hdr": (0, "<i", [0, 348, -1]),
    "datatype": (12, "<h", [0, 128, 1792, -1]),
    "dim0": (16, "<q", [0, -1, 8]),
    "dim1": (24, "<q", [0, -1, 2**31, 2**62, 2**63 - 1]),
    "dim4": (48, "<q", [0, -1, 2**40]),
    "pixdim1": (112, "<d", [0.0, float("nan"), float("inf"), 1e308, 5e-324]),
    "vox_offset": (168, "<q", [-1, 0, 2**62, 2**63 - 1]),
    "scl_slope": (176, "<d", [float("nan"), float("inf"), 1e308, 5e-324]),
    "sform_code": (348, "<i", [1, -1]),
}
for tag, d in nifti_mutants(n2, N2):
    single(f"nifti/n2--{tag}.nii", d)
for o in truncations(n2, extra=(539, 540, 544)):
    single(f"nifti/n2--cut{o}.nii", n2[:o])
# .hdr/.img pairs
ph, pi = cut(seed("nifti", "pair")[1:])
for tag, d in nifti_mutants(ph, {k: N1[k] for k in ("dim1", "datatype", "bitpix", "vox_offset")}):
    multi(f"nifti/pair--{tag}", {"v.hdr": d, "v.img": pi}, "v.hdr")
for o in [0, 1, len(pi) // 2, len(pi) - 1]:
    multi(f"nifti/pair--img-cut{o}", {"v.hdr": ph, "v.img": pi[:o]}, "v.hdr")
multi("nifti/pair--img-missing", {"v.hdr": ph}, "v.hdr")
multi("nifti/pair--open-img", {"v.hdr": ph, "v.img": pi[:3]}, "v.img")

# ---------------------------------------------------------------------------------------------
# Legacy VTK
for name in ["binary.vtk", "ascii.vtk", "be16.vtk"]:
    data = seed("vtk", name)
    stem = name[:-4]
    lines = data.split(b"\n")
    h = len(b"\n".join(lines[:10])) + 1          # the 10 header lines
    head, body = data[:h], data[h:]
    out = []
    for i in range(3, 10):
        words = lines[i].split(b" ")
        key = words[0].decode()
        vals = HOSTILE if stem == "binary" else HOSTILE[:5]
        for vt, hv in vals:
            l2 = list(lines)
            l2[i] = b" ".join([words[0]] + [hv] * max(1, len(words) - 1))
            out.append((f"{key}-{vt}", b"\n".join(l2)))
    for tag, d in out:
        single(f"vtk/{stem}--{tag}.vtk", d)
    for o in truncations(data, extra=(h - 1, h, h + 1)):
        single(f"vtk/{stem}--cut{o}.vtk", data[:o])
    for tag, d in flips(data, f"vtk/{stem}", 6, 0, h):
        single(f"vtk/{stem}--flip{tag}.vtk", d)
vb = seed("vtk", "binary.vtk")
single("vtk/binary--version-9.vtk", vb.replace(b"Version 3.0", b"Version 9.9"))
single("vtk/binary--dataset-rectilinear.vtk", vb.replace(b"STRUCTURED_POINTS", b"RECTILINEAR_GRID"))
single("vtk/binary--components-4.vtk", vb.replace(b"SCALARS v unsigned_char 1", b"SCALARS v unsigned_char 4"))
single("vtk/binary--components-2p31.vtk", vb.replace(b"SCALARS v unsigned_char 1", b"SCALARS v unsigned_char 2147483648"))
single("vtk/binary--lookup-table-custom.vtk", vb + b"\nLOOKUP_TABLE custom 2147483647\n")
single("vtk/binary--cell-data.vtk", vb.replace(b"POINT_DATA 24", b"CELL_DATA 6"))
va = seed("vtk", "ascii.vtk")
for tag, tok in [("nan", b"nan"), ("1e400", b"1e400"), ("word", b"x"), ("2p64", b"18446744073709551616")]:
    single(f"vtk/ascii--token-{tag}.vtk", va.replace(b"0.00123", tok))
single("vtk/ascii--many-tokens.vtk", va + b" 1" * 100000)

# ---------------------------------------------------------------------------------------------
# MetaImage
for name in ["local.mha", "zlib.mha"]:
    data = seed("mhd", name)
    stem = name[:-4]
    h = data.index(b"ElementDataFile = LOCAL\n") + len(b"ElementDataFile = LOCAL\n")
    head, body = data[:h], data[h:]
    keys = None if stem == "local" else {"DimSize", "CompressedData", "ElementType"}
    for tag, hd in text_mutants(head, b" = ", skip_first=False, keys=keys):
        single(f"mhd/{stem}--{tag}.mha", hd + body)
    for o in truncations(data, extra=(h - 1, h, h + 1)):
        single(f"mhd/{stem}--cut{o}.mha", data[:o])
    for tag, d in flips(data, f"mhd/{stem}", 6, 0, h):
        single(f"mhd/{stem}--flip{tag}.mha", d)
loc = seed("mhd", "local.mha")
ins = lambda extra: loc.replace(b"ElementDataFile", extra + b"\nElementDataFile")
for tag, line in [("headersize-neg", b"HeaderSize = -1"), ("headersize-2p63", b"HeaderSize = 9223372036854775807"),
                  ("channels-0", b"ElementNumberOfChannels = 0"), ("channels-2p31", b"ElementNumberOfChannels = 2147483648"),
                  ("msb-maybe", b"BinaryDataByteOrderMSB = maybe"), ("transform-nan", b"TransformMatrix = nan 0 0 0 nan 0 0 0 nan"),
                  ("transform-zero", b"TransformMatrix = 0 0 0 0 0 0 0 0 0"), ("offset-1e400", b"Offset = 1e400 0 0"),
                  ("compressedsize-2p63", b"CompressedDataSize = 9223372036854775807"),
                  ("orientation-xxx", b"AnatomicalOrientation = XXX")]:
    single(f"mhd/local--{tag}.mha", ins(line))
zm = seed("mhd", "zlib.mha")
h = zm.index(b"LOCAL\n") + 6
single("mhd/zlib--inflates-to-16MiB.mha", zm[:h] + zlib.compress(bytes(16 << 20)))
mh, md = cut(seed("mhd", "detached"))
for tag, hd in text_mutants(mh, b" = ", skip_first=False, keys={"DimSize", "ElementType", "ElementDataFile"}):
    multi(f"mhd/detached--{tag}", {"v.mhd": hd + b"\n", "d.raw": md}, "v.mhd")
for o in [0, 1, len(md) // 2, len(md) - 1]:
    multi(f"mhd/detached--data-cut{o}", {"v.mhd": mh + b"\n", "d.raw": md[:o]}, "v.mhd")
for tag, df in [("list-2p31", b"LIST 2D\n"), ("printf-2p31", b"d%03d.raw 0 2147483647 1"),
                ("self", b"v.mhd"), ("dotdot", b"..")]:
    multi(f"mhd/detached--datafile-{tag}", {"v.mhd": mh.replace(b"d.raw", df) + b"\n", "d.raw": md}, "v.mhd")

# ---------------------------------------------------------------------------------------------
# .dat (Voreen, Inviwo, old volvis binary)
for name in ["voreen", "inviwo"]:
    hd0, dd = cut(seed("dat", name))
    for tag, hd in text_mutants(hd0, b":", skip_first=False, values=HOSTILE[:7] + HOSTILE[8:]):
        multi(f"dat/{name}--{tag}", {"v.dat": hd + b"\n", "d.raw": dd}, "v.dat")
    for o in [0, 1, len(dd) // 2, len(dd) - 1]:
        multi(f"dat/{name}--data-cut{o}", {"v.dat": hd0 + b"\n", "d.raw": dd[:o]}, "v.dat")
vv = seed("dat", "volvis.dat")
for tag, dims in [("0", (0, 3, 2)), ("65535", (65535, 65535, 65535)), ("1x1x1", (1, 1, 1))]:
    single(f"dat/volvis--dims-{tag}.dat", struct.pack("<3H", *dims) + vv[6:])
for o in truncations(vv, extra=(5, 6, 7)):
    single(f"dat/volvis--cut{o}.dat", vv[:o])

# ---------------------------------------------------------------------------------------------
# numpy: .npy header dict and length field, version; .npz archives
NPY_MAGIC = b"\x93NUMPY"


def npy(descr, shape, fortran="False", body=b"", version=1, hlen=None):
    d = f"{{'descr': {descr}, 'fortran_order': {fortran}, 'shape': {shape}, }}".encode()
    pad = 64 - (10 + len(d) + 1) % 64
    d = d + b" " * pad + b"\n"
    return NPY_MAGIC + bytes([version, 0]) + struct.pack("<H", len(d) if hlen is None else hlen) + d + body


f32 = seed("npy", "c.npy")[1:]
body = f32[f32.index(b"\n") + 1:]
for tag, descr in [("f2", "'<f2'"), ("c8", "'<c8'"), ("b1", "'|b1'"), ("O", "'|O'"), ("U4", "'<U4'"),
                   ("V8", "'|V8'"), ("empty", "''"), ("struct", "[('a', '<f4')]"), ("int", "4"),
                   ("M8", "'<M8[s]'"), ("f16", "'<f16'")]:
    single(f"npy/c--descr-{tag}.npy", npy(descr, "(2, 3, 4)", body=body))
for tag, shape in [("scalar", "()"), ("0", "(0,)"), ("zero-axis", "(2, 0, 4)"), ("neg", "(-1, 3, 4)"),
                   ("2p31", "(2147483648, 1, 1)"), ("2p63", "(9223372036854775808, 1, 1)"),
                   ("product-2p64", "(4294967296, 4294967296, 1)"), ("2p40", "(1, 1, 1099511627776)"),
                   ("5d", "(1, 2, 3, 4, 1)"), ("nan", "(nan, 3, 4)"), ("float", "(2.0, 3, 4)"),
                   ("str", "('2', 3, 4)"), ("unclosed", "(2, 3, 4")]:
    single(f"npy/c--shape-{tag}.npy", npy("'<f4'", shape, body=body))
for tag, fo in [("maybe", "'maybe'"), ("1", "1"), ("None", "None")]:
    single(f"npy/c--fortran-{tag}.npy", npy("'<f4'", "(2, 3, 4)", fortran=fo, body=body))
for tag, v, hl in [("v2", 2, None), ("v3", 3, None), ("v9", 9, None), ("hlen-0", 1, 0), ("hlen-65535", 1, 65535),
                   ("hlen-short", 1, 20)]:
    single(f"npy/c--{tag}.npy", npy("'<f4'", "(2, 3, 4)", body=body, version=v, hlen=hl))
single("npy/c--dict-garbage.npy", NPY_MAGIC + b"\x01\x00\x10\x00" + b"{'descr': '<f\n" + body)
single("npy/c--nested-dict.npy", npy("'<f4'", "(2, 3, 4)", body=body).replace(b"'shape'", b"'x': {'y': [[[[[[[[[[1]]]]]]]]]]}, 'shape'"))
for o in truncations(f32, extra=(6, 8, 10, 127, 128, 129)):
    single(f"npy/c--cut{o}.npy", f32[:o])
for tag, d in flips(f32, "npy/c", 8, 0, 128):
    single(f"npy/c--flip{tag}.npy", d)
single("npy/c--longer.npy", f32 + bytes(100))


def npz(members, method=zipfile.ZIP_DEFLATED):
    b = io.BytesIO()
    with zipfile.ZipFile(b, "w") as z:
        for name, data in members:
            zi = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            zi.compress_type = method
            z.writestr(zi, data)
    return b.getvalue()


good = npz([("a.npy", f32)])
single("npz/member-not-npy.npz", npz([("a.txt", b"hello")]))
single("npz/member-bad-npy.npz", npz([("a.npy", b"\x93NUMPX" + bytes(100))]))
single("npz/member-shape-2p31.npz", npz([("a.npy", npy("'<f4'", "(2147483648, 1, 1)", body=body))]))
single("npz/member-inflates-to-16MiB.npz", npz([("a.npy", f32 + bytes(16 << 20))]))
single("npz/two-members.npz", npz([("a.npy", f32), ("b.npy", f32)]))
single("npz/stored.npz", npz([("a.npy", f32)], zipfile.ZIP_STORED))
single("npz/bzip2.npz", npz([("a.npy", f32)], zipfile.ZIP_BZIP2))
single("npz/lzma.npz", npz([("a.npy", f32)], zipfile.ZIP_LZMA))
single("npz/member-name-dotdot.npz", npz([("../../a.npy", f32)]))
single("npz/empty-file.npz", b"")
for o in truncations(good, extra=(30, 60)):
    single(f"npz/cut{o}.npz", good[:o])
for tag, d in flips(good, "npz/good", 8):
    single(f"npz/flip{tag}.npz", d)
# the central directory's sizes lie
cd = good.rindex(b"PK\x01\x02")
for tag, off, v in [("csize-2p32-1", 20, 0xFFFFFFFF), ("usize-2p32-1", 24, 0xFFFFFFFF), ("usize-0", 24, 0),
                    ("local-offset-huge", 42, 0x7FFFFFFF)]:
    b = bytearray(good)
    struct.pack_into("<I", b, cd + off, v)
    single(f"npz/central-{tag}.npz", bytes(b))

# ---------------------------------------------------------------------------------------------
# Headerless raw: the file, and its layout on the command line
vol = seed("raw", "u8")[10:]
RAWARGS = "--dims 4,3,2 --type u8"
for o in [0, 1, 12, 23]:
    single(f"raw/u8--cut{o}.raw", vol[:o], args=RAWARGS)
single("raw/u8--longer.raw", vol + bytes(10), args=RAWARGS)
single("raw/u8--empty-gz.raw.gz", b"", args=RAWARGS)
single("raw/u8--not-gzip.raw.gz", vol, args=RAWARGS)
single("raw/u8--gz-cut.raw.gz", gzip.compress(vol, mtime=0)[:15], args=RAWARGS)
single("raw/u8--gz-inflates-to-16MiB.raw.gz", gzip.compress(bytes(16 << 20), mtime=0), args=RAWARGS)
for tag, a in [("dims-0", "--dims 0,3,2 --type u8"), ("dims-2p31", "--dims 2147483648,1,1 --type u8"),
               ("dims-2p32", "--dims 4294967296,1,1 --type u8"),
               ("dims-product-2p64", "--dims 4294967296,4294967296,1 --type u8"),
               ("dims-huge", "--dims 99999,99999,99999 --type u8"),
               ("offset-2p63", "--dims 4,3,2 --type u8 --offset 9223372036854775807"),
               ("offset-past-end", "--dims 4,3,2 --type u8 --offset 24"),
               ("spacing-0", "--dims 4,3,2 --type u8 --spacing 0,1,1"),
               ("spacing-nan", "--dims 4,3,2 --type u8 --spacing nan,1,1"),
               ("spacing-inf", "--dims 4,3,2 --type u8 --spacing inf,1,1"),
               ("spacing-neg", "--dims 4,3,2 --type u8 --spacing=-1,1,1"),
               ("spacing-1e-300", "--dims 4,3,2 --type u8 --spacing 1e-300,1,1"),
               ("f64-of-u8", "--dims 4,3,2 --type f64"), ("f32-nan", "--dims 2,1,1 --type f32")]:
    data = vol if tag != "f32-nan" else struct.pack("<2f", float("nan"), float("nan"))
    single(f"raw/u8--{tag}.raw", data, args=a)

# ---------------------------------------------------------------------------------------------
# DICOM: a 3-frame 4x4 CT object and a folder of three slices, written with pydicom
import numpy as np
import pydicom
from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.dataelem import RawDataElement
from pydicom.uid import ExplicitVRLittleEndian
import warnings

warnings.filterwarnings("ignore")

pydicom.config.settings.writing_validation_mode = pydicom.config.IGNORE
UID = "1.2.826.0.1.3680043.10.30"


def dicom(frames=3, z=0.0, instance=1):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = "1.2.840.10008.5.1.4.1.1.2"
    meta.MediaStorageSOPInstanceUID = f"{UID}.1.{instance}"
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    meta.ImplementationClassUID = f"{UID}.0"
    meta.ImplementationVersionName = "BRAVAIS_CORPUS"
    ds = Dataset()
    ds.file_meta = meta
    ds.SOPClassUID = meta.MediaStorageSOPClassUID
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = "CT"
    ds.StudyInstanceUID = f"{UID}.2"
    ds.SeriesInstanceUID = f"{UID}.3"
    ds.InstanceNumber = instance
    ds.ImagePositionPatient = [0.0, 0.0, z]
    ds.ImageOrientationPatient = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    ds.PixelSpacing = [0.5, 0.5]
    ds.SliceThickness = 1.0
    ds.Rows, ds.Columns = 4, 4
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.BitsAllocated, ds.BitsStored, ds.HighBit = 16, 12, 11
    ds.PixelRepresentation = 0
    ds.RescaleSlope, ds.RescaleIntercept = "1", "-1024"
    ds.WindowCenter, ds.WindowWidth = "40", "400"
    n = frames or 1
    if frames:
        ds.NumberOfFrames = frames
    ds.PixelData = ((np.arange(16 * n, dtype="<u2") * 37 + instance * 100) % 4096).astype("<u2").tobytes()
    return ds


def raw_value(ds, kw, v):
    """Sets element `kw` to the string `v` as it is (pydicom would refuse 'abc' for an IS)."""
    e = ds[kw]
    b = v.encode("latin-1")
    b += b" " * (len(b) % 2)
    ds[e.tag] = RawDataElement(e.tag, e.VR, len(b), b, 0, False, True)


def dcm_bytes(ds):
    b = io.BytesIO()
    ds.save_as(b, enforce_file_format=True)
    return b.getvalue()


base = dcm_bytes(dicom())
single("dicom/base.dcm", base)
DC = {
    "Rows": ["0", "1", "65535"], "Columns": ["0", "65535"],
    "BitsAllocated": ["0", "1", "7", "12", "32", "64", "65535"], "BitsStored": ["0", "17", "65535"],
    "HighBit": ["0", "15", "16", "65535"], "PixelRepresentation": ["1", "2"],
    "SamplesPerPixel": ["0", "2", "3", "65535"],
    "NumberOfFrames": ["0", "-1", "2", "4", "2147483648", "4294967296", "abc", "", "1e3"],
    "PixelSpacing": ["0\\0", "nan\\nan", "-1\\-1", "1e400\\1e400", "inf\\1", "", "1"],
    "ImagePositionPatient": ["nan\\0\\0", "1e300\\1e300\\1e300", "", "1\\2"],
    "ImageOrientationPatient": ["0\\0\\0\\0\\0\\0", "1\\0\\0\\1\\0\\0", "nan\\0\\0\\0\\1\\0", "1\\0\\0", ""],
    "RescaleSlope": ["0", "nan", "inf", "-1", "1e308", "1e-320", ""],
    "RescaleIntercept": ["nan", "1e308", "-inf"],
    "WindowCenter": ["nan", "1e308"], "WindowWidth": ["0", "-1", "nan", "1e-320"],
    "PhotometricInterpretation": ["PALETTE COLOR", "RGB", "YBR_FULL", "", "MONOCHROME1"],
    "SliceThickness": ["0", "nan", "-1"],
}
INT_VR = {"Rows", "Columns", "BitsAllocated", "BitsStored", "HighBit", "PixelRepresentation", "SamplesPerPixel"}
for kw, vals in DC.items():
    for v in vals:
        ds = dicom()
        if kw in INT_VR:
            setattr(ds, kw, int(v))
        else:
            raw_value(ds, kw, v)
        tag = v.replace("\\", "_").replace(" ", "_") or "empty"
        single(f"dicom/{kw}-{tag}.dcm", dcm_bytes(ds))
for tag, ts in [("big-endian", "1.2.840.10008.1.2.2"), ("implicit", "1.2.840.10008.1.2"),
                ("deflated", "1.2.840.10008.1.2.1.99"), ("jpeg-baseline", "1.2.840.10008.1.2.4.50"),
                ("jpeg-lossless", "1.2.840.10008.1.2.4.70"), ("jpeg2000", "1.2.840.10008.1.2.4.90"),
                ("jpeg-ls", "1.2.840.10008.1.2.4.80"), ("rle", "1.2.840.10008.1.2.5"), ("unknown", "1.2.3.4"),
                ("empty", "")]:
    # the file as written (explicit VR little endian, native pixels), under another name
    old = b"1.2.840.10008.1.2.1\0"
    i = base.index(old)
    new = (ts.encode() + (b"\0" if len(ts) % 2 else b""))
    b = base[:i - 2] + struct.pack("<H", len(new)) + new + base[i + len(old):]
    gl = base.index(b"\x02\x00\x00\x00UL")      # fix the meta group length
    b = bytearray(b)
    struct.pack_into("<I", b, gl + 8, struct.unpack_from("<I", base, gl + 8)[0] + len(new) - len(old))
    single(f"dicom/transfer-syntax-{tag}.dcm", bytes(b))
for o in truncations(base, extra=(127, 128, 131, 132, 140, len(base) - 96, len(base) - 95, len(base) - 2)):
    single(f"dicom/cut{o}.dcm", base[:o])
for tag, d in flips(base, "dicom/base", 12, 128, len(base) - 96):
    single(f"dicom/flip{tag}.dcm", d)
single("dicom/magic-DICX.dcm", base[:128] + b"DICX" + base[132:])
single("dicom/no-preamble.dcm", base[128:])
gl = base.index(b"\x02\x00\x00\x00UL")
for tag, v in [("0", 0), ("2p32-1", 0xFFFFFFFF), ("short", 10)]:
    b = bytearray(base)
    struct.pack_into("<I", b, gl + 8, v)
    single(f"dicom/meta-length-{tag}.dcm", bytes(b))
px = base.rindex(b"\xe0\x7f\x10\x00")
for tag, v in [("0", 0), ("odd", 95), ("undefined", 0xFFFFFFFF), ("2p31", 0x80000000)]:
    b = bytearray(base)
    struct.pack_into("<I", b, px + 8, v)
    single(f"dicom/pixel-length-{tag}.dcm", bytes(b))
rows = base.index(b"\x28\x00\x10\x00US")
for tag, v in [("0", 0), ("1", 1), ("65535", 65535)]:
    b = bytearray(base)
    struct.pack_into("<H", b, rows + 6, v)
    single(f"dicom/rows-length-{tag}.dcm", bytes(b))
# a sequence nested 5000 deep (undefined lengths) before the pixel data
item = b"\xfe\xff\x00\xe0\xff\xff\xff\xff"
seq = b"\x08\x00\x15\x11SQ\x00\x00\xff\xff\xff\xff"      # (0008,1115) ReferencedSeriesSequence
end = b"\xfe\xff\x0d\xe0\x00\x00\x00\x00" + b"\xfe\xff\xdd\xe0\x00\x00\x00\x00"
deep = (seq + item) * 5000 + end * 5000
single("dicom/sequence-depth-5000.dcm", base[:px] + deep + base[px:])
# folders of slices
sl = [dcm_bytes(dicom(frames=None, z=float(k), instance=k + 1)) for k in range(3)]
multi("dicom/folder--base", {f"s{k}.dcm": s for k, s in enumerate(sl)})


def slice_with(k, **kw):
    ds = dicom(frames=None, z=float(k), instance=k + 1)
    for a, v in kw.items():
        if a in INT_VR:
            setattr(ds, a, v)
        else:
            raw_value(ds, a, v)
    if "Rows" in kw:
        ds.PixelData = bytes(2 * kw["Rows"] * ds.Columns)
    return dcm_bytes(ds)


F = {
    "rows-differ": {"s1.dcm": slice_with(1, Rows=8)},
    "same-position": {"s1.dcm": slice_with(1, ImagePositionPatient="0\\0\\0")},
    "nan-position": {"s1.dcm": slice_with(1, ImagePositionPatient="nan\\nan\\nan")},
    "gap": {"s2.dcm": slice_with(5)},
    "orientation-differs": {"s1.dcm": slice_with(1, ImageOrientationPatient="0\\1\\0\\1\\0\\0")},
    "spacing-differs": {"s1.dcm": slice_with(1, PixelSpacing="0.7\\0.7")},
    "bits-differ": {"s1.dcm": slice_with(1, BitsAllocated=8)},
    "slope-differs": {"s1.dcm": slice_with(1, RescaleSlope="nan")},
    "truncated-slice": {"s1.dcm": sl[1][:300]},
    "empty-slice": {"s1.dcm": b""},
    "text-file": {"s1.dcm": b"not dicom\n" * 40},
    "two-series": {"s1.dcm": slice_with(1, SeriesInstanceUID=f"{UID}.99")},
    "duplicate-instance": {"s1.dcm": sl[0]},
    "dicomdir-garbage": {"DICOMDIR": b"\0" * 128 + b"DICM" + b"\xff" * 64},
}
for tag, change in F.items():
    files = {f"s{k}.dcm": s for k, s in enumerate(sl)}
    files.update(change)
    multi(f"dicom/folder--{tag}", files)
multi("dicom/folder--empty", {})
hostile = dicom(frames=3)
raw_value(hostile, "NumberOfFrames", "2147483648")
multi("dicom/sibling--frames-2p31", {"good.dcm": sl[0], "bad.dcm": dcm_bytes(hostile)}, "good.dcm")
multi("dicom/sibling--truncated", {"good.dcm": sl[0], "bad.dcm": sl[1][:200]}, "good.dcm")
multi("dicom/folder--nested-empty", {"a/b/c/readme.txt": b"nothing\n"})

# ---------------------------------------------------------------------------------------------
# Zarr stores (v2, v3, sharded v3, OME-Zarr 0.4), written with zarr and then mutated
import numcodecs
import zarr

tmp = os.path.join(here, ".zarr-tmp")
shutil.rmtree(tmp, ignore_errors=True)
a = ((np.arange(24) * 9) % 256).astype("u1").reshape(2, 3, 4)


def read_tree(root):
    files = {}
    for d, _, fs in os.walk(root):
        for f in fs:
            q = os.path.join(d, f)
            files[os.path.relpath(q, root)] = open(q, "rb").read()
    return files


def regzip(files):
    """zarr's gzip writes the time into each chunk: rewrite them with mtime 0."""
    return {k: gzip.compress(gzip.decompress(v), mtime=0) if v[:2] == b"\x1f\x8b" else v
            for k, v in files.items()}


zarr.create_array(f"{tmp}/v2", shape=a.shape, chunks=(1, 3, 4), dtype="u1", zarr_format=2,
                  compressors=[numcodecs.Zlib(level=1)])[:] = a
zarr.create_array(f"{tmp}/v2gz", shape=a.shape, chunks=(2, 3, 4), dtype="<u2", zarr_format=2,
                  compressors=[numcodecs.GZip(level=1)])[:] = a.astype("<u2")
zarr.create_array(f"{tmp}/v3", shape=a.shape, chunks=(2, 3, 4), dtype="u1", zarr_format=3,
                  compressors=[zarr.codecs.ZstdCodec(level=1)])[:] = a
zarr.create_array(f"{tmp}/sh", shape=(4, 4, 4), shards=(4, 4, 4), chunks=(2, 2, 2), dtype="<u2",
                  zarr_format=3)[:] = np.arange(64).reshape(4, 4, 4)
g = zarr.open_group(f"{tmp}/ome", mode="w", zarr_format=2)
g.create_array("0", shape=(4, 4, 4), chunks=(4, 4, 4), dtype="u1")[:] = np.arange(64).reshape(4, 4, 4)
g.create_array("1", shape=(2, 2, 2), chunks=(2, 2, 2), dtype="u1")[:] = 7
g.attrs["multiscales"] = [{"version": "0.4", "axes": [{"name": n, "type": "space"} for n in "zyx"],
                           "datasets": [{"path": "0", "coordinateTransformations": [{"type": "scale", "scale": [1, 1, 1]}]},
                                        {"path": "1", "coordinateTransformations": [{"type": "scale", "scale": [2, 2, 2]}]}]}]
stores = {k: regzip(read_tree(f"{tmp}/{k}")) for k in ["v2", "v2gz", "v3", "sh", "ome"]}
shutil.rmtree(tmp)
for k, files in stores.items():
    multi(f"zarr/{k}--base.zarr", files)


def zstore(name, base, meta_name, change=None, files=None):
    fs = dict(stores[base])
    if change is not None:
        m = json.loads(fs[meta_name])
        change(m)
        fs[meta_name] = json.dumps(m, indent=1, allow_nan=True).encode()
    fs.update(files or {})
    fs = {k: v for k, v in fs.items() if v is not None}
    multi(f"zarr/{base}--{name}.zarr", fs)


def setter(path, value):
    def f(m):
        o = m
        for p in path[:-1]:
            o = o[p]
        o[path[-1]] = value
    return f


JV = [("0", 0), ("neg1", -1), ("2p31", 2**31), ("2p63", 2**63), ("nan", float("nan")), ("1e300", 1e300),
      ("str", "x"), ("null", None), ("list", [])]
for field in ["shape", "chunks"]:
    for tag, v in JV:
        zstore(f"{field}-all-{tag}", "v2", ".zarray", setter([field], [v, v, v]))
    for tag, v in [("2d", [2, 3]), ("5d", [1, 1, 2, 3, 4]), ("empty", []), ("str", "2,3,4"),
                   ("first-2p31", [2**31, 3, 4]), ("zero-axis", [2, 0, 4])]:
        zstore(f"{field}-{tag}", "v2", ".zarray", setter([field], v))
for tag, v in [("f2", "<f2"), ("b1", "|b1"), ("c8", "<c8"), ("O", "|O"), ("U4", "<U4"), ("V8", "|V8"),
               ("empty", ""), ("struct", [["a", "<f4"]]), ("S", "|S4"), ("M8", "<M8[s]")]:
    zstore(f"dtype-{tag}", "v2", ".zarray", setter(["dtype"], v))
for tag, v in [("NaN", "NaN"), ("Infinity", "Infinity"), ("str", "abc"), ("2p64", 2**64), ("neg", -1),
               ("1e300", 1e300), ("list", [1])]:
    zstore(f"fill-{tag}", "v2", ".zarray", setter(["fill_value"], v))
for tag, v in [("F", "F"), ("X", "X"), ("null", None)]:
    zstore(f"order-{tag}", "v2", ".zarray", setter(["order"], v))
for tag, v in [("lz4", {"id": "lz4"}), ("level-str", {"id": "zlib", "level": "x"}), ("none", None),
               ("empty", {}), ("gzip", {"id": "gzip"}), ("blosc-zlib", {"id": "blosc", "cname": "zlib", "clevel": 1, "shuffle": 1})]:
    zstore(f"compressor-{tag}", "v2", ".zarray", setter(["compressor"], v))
for tag, v in [("1", 1), ("4", 4), ("str", "2"), ("null", None)]:
    zstore(f"zarr_format-{tag}", "v2", ".zarray", setter(["zarr_format"], v))
for tag, v in [("slash", "/"), ("x", "x"), ("empty", "")]:
    zstore(f"separator-{tag}", "v2", ".zarray", setter(["dimension_separator"], v))
for tag, v in [("delta", [{"id": "delta", "dtype": "|u1"}]), ("unknown", [{"id": "unknown"}]), ("str", "x")]:
    zstore(f"filters-{tag}", "v2", ".zarray", setter(["filters"], v))
za = stores["v2"][".zarray"]
for o in [0, 1, len(za) // 2, len(za) - 1]:
    zstore(f"zarray-cut{o}", "v2", ".zarray", files={".zarray": za[:o]})
zstore("zarray-nonutf8", "v2", ".zarray", files={".zarray": za.replace(b'"C"', b'"\xff\xfe"')})
zstore("zarray-deep", "v2", ".zarray", files={".zarray": za[:-2] + b', "x": ' + b"[" * 100000 + b"]" * 100000 + b"}"})
zstore("zarray-dir", "v2", ".zarray", files={".zarray": None, ".zarray/x": b"{}"})
ch = stores["v2"]["0.0.0"]
for o in [0, 1, len(ch) // 2, len(ch) - 1]:
    zstore(f"chunk-cut{o}", "v2", ".zarray", files={"0.0.0": ch[:o]})
for tag, d in flips(ch, "zarr/v2-chunk", 4):
    zstore(f"chunk-flip{tag}", "v2", ".zarray", files={"0.0.0": d})
zstore("chunk-missing", "v2", ".zarray", files={"0.0.0": None})
zstore("chunk-longer", "v2", ".zarray", files={"0.0.0": zlib.compress(bytes(1000))})
zstore("chunk-inflates-to-16MiB", "v2", ".zarray", files={"0.0.0": zlib.compress(bytes(16 << 20))})
zstore("chunk-outside-grid", "v2", ".zarray", files={"9.9.9": ch})
gch = stores["v2gz"]["0.0.0"]
for o in [0, 10, len(gch) - 4]:
    zstore(f"chunk-cut{o}", "v2gz", ".zarray", files={"0.0.0": gch[:o]})
zstore("chunk-two-members", "v2gz", ".zarray", files={"0.0.0": gch + gch})
# v3
for tag, v in [("shape-2p63", ["shape", [2**63, 3, 4]]), ("shape-neg", ["shape", [-1, 3, 4]]),
               ("shape-2d", ["shape", [3, 4]]), ("node-group", ["node_type", "group"]),
               ("node-x", ["node_type", "x"]), ("dtype-float16", ["data_type", "float16"]),
               ("dtype-bool", ["data_type", "bool"]), ("dtype-x", ["data_type", "x"]),
               ("fill-NaN", ["fill_value", "NaN"]), ("fill-str", ["fill_value", "x"]),
               ("codecs-empty", ["codecs", []]), ("codecs-unknown", ["codecs", [{"name": "bytes"}, {"name": "lz4"}]]),
               ("codecs-two-bytes", ["codecs", [{"name": "bytes"}, {"name": "bytes"}]]),
               ("codecs-transpose", ["codecs", [{"name": "transpose", "configuration": {"order": [2, 1, 0]}}, {"name": "bytes"}]]),
               ("codecs-crc32c", ["codecs", [{"name": "bytes"}, {"name": "crc32c"}]]),
               ("key-encoding-v2", ["chunk_key_encoding", {"name": "v2", "configuration": {"separator": "."}}]),
               ("key-encoding-x", ["chunk_key_encoding", {"name": "x"}]),
               ("grid-x", ["chunk_grid", {"name": "x"}]), ("transformers", ["storage_transformers", [{"name": "x"}]]),
               ("format-2", ["zarr_format", 2])]:
    zstore(tag, "v3", "zarr.json", setter([v[0]], v[1]))
for tag, v in JV:
    zstore(f"chunk_shape-{tag}", "v3", "zarr.json", setter(["chunk_grid", "configuration", "chunk_shape"], [v, v, v]))
c3 = stores["v3"]["c/0/0/0"]
for o in [0, 4, len(c3) - 1]:
    zstore(f"chunk-cut{o}", "v3", "zarr.json", files={"c/0/0/0": c3[:o]})
zstore("chunk-zstd-16MiB", "v3", "zarr.json", files={"c/0/0/0": numcodecs.Zstd(level=1).encode(bytes(16 << 20))})
# sharded: the shard index lies
shard = stores["sh"]["c/0/0/0"]
for o in [0, 16, len(shard) - 20, len(shard) - 1]:
    zstore(f"shard-cut{o}", "sh", "zarr.json", files={"c/0/0/0": shard[:o]})
for tag, v in [("offset-huge", 0x7FFFFFFFFFFFFFF0), ("length-huge", 0x7FFFFFFFFFFFFFF0)]:
    b = bytearray(shard)
    idx = len(b) - 8 * 2 * 8 - 4            # 8 inner chunks x (offset, length), then crc32c
    struct.pack_into("<Q", b, idx + (0 if "offset" in tag else 8), v)
    zstore(f"shard-index-{tag}", "sh", "zarr.json", files={"c/0/0/0": bytes(b)})
zstore("shard-inner-0", "sh", "zarr.json", lambda m: m["codecs"][0]["configuration"].update({"chunk_shape": [0, 0, 0]}))
zstore("shard-inner-2p31", "sh", "zarr.json", lambda m: m["codecs"][0]["configuration"].update({"chunk_shape": [2**31, 1, 1]}))
# OME-Zarr multiscales
ms = lambda f: (lambda m: f(m["multiscales"][0]))
for tag, f in [("datasets-empty", lambda s: s.update(datasets=[])),
               ("path-missing", lambda s: s["datasets"][0].update(path="9")),
               ("path-dotdot", lambda s: s["datasets"][0].update(path="../..")),
               ("path-abs", lambda s: s["datasets"][0].update(path="/etc")),
               ("scale-0", lambda s: s["datasets"][0]["coordinateTransformations"][0].update(scale=[0, 0, 0])),
               ("scale-neg", lambda s: s["datasets"][0]["coordinateTransformations"][0].update(scale=[-1, 1, 1])),
               ("scale-NaN", lambda s: s["datasets"][0]["coordinateTransformations"][0].update(scale=["NaN", 1, 1])),
               ("scale-1e300", lambda s: s["datasets"][0]["coordinateTransformations"][0].update(scale=[1e300, 1, 1])),
               ("scale-2", lambda s: s["datasets"][0]["coordinateTransformations"][0].update(scale=[1, 1])),
               ("translation-1e300", lambda s: s["datasets"][0]["coordinateTransformations"].append({"type": "translation", "translation": [1e300, 0, 0]})),
               ("transform-x", lambda s: s["datasets"][0].update(coordinateTransformations=[{"type": "x"}])),
               ("axes-2", lambda s: s.update(axes=s["axes"][:2])),
               ("axes-6", lambda s: s.update(axes=[{"name": n, "type": "space"} for n in "abcdef"])),
               ("axes-time-channel", lambda s: s.update(axes=[{"name": "t", "type": "time"}, {"name": "c", "type": "channel"}] + s["axes"][1:])),
               ("version-9", lambda s: s.update(version="9.9")),
               ("many-levels", lambda s: s.update(datasets=s["datasets"] * 5000))]:
    zstore(f"ms-{tag}", "ome", ".zattrs", ms(f))
zstore("ms-not-list", "ome", ".zattrs", setter(["multiscales"], {"a": 1}))
zstore("ms-empty", "ome", ".zattrs", setter(["multiscales"], []))

# ---------------------------------------------------------------------------------------------
# Legal files with extreme sample values, in every format that stores floats (and wide ints):
# they must load and render (the value range finite; NaN and infinity are no data).
F32MAX, F64MAX = 3.4028234663852886e38, 1.7976931348623157e308
# 8x8x8 volumes (large enough that the first look is an isosurface, not a slice)
g = np.indices((8, 8, 8)).sum(axis=0).ravel()                   # x + y + z, 0 .. 21
core = np.zeros((8, 8, 8), bool)
core[2:6, 2:6, 2:6] = True
core = core.ravel()
checker = lambda v: np.where(g % 2 == 0, v, -v)
PATTERNS = {  # name: (values, valid)
    "max-checker": (np.where(core, 0.0, checker(F32MAX)), True),
    "max-core": (np.where(core, F32MAX, 0.0), True),
    "subnormal": (g * 1.401298464324817e-45, True),
    "subnormal-and-max": (np.where(core, F32MAX, 1.401298464324817e-45), True),
    "constant": (np.ones(512), True),
    "tiny-range": (1.0 + g * 1.1920929e-07, True),
    "all-nan": (np.full(512, np.nan), False),
    "all-inf": (np.where(core, np.inf, -np.inf), False),
    "one-finite": (np.where(np.arange(512) == 100, 5.0, np.nan), False),
    "nan-outside-core": (np.where(core, g * 1.0, np.nan), True),
}
P64 = {"f64-max-checker": (np.where(core, 0.0, checker(F64MAX)), True),
       "f64-subnormal": (g * 5e-324, True),
       "f64-max-and-subnormal": (np.where(core, F64MAX, 5e-324), True),
       "f64-beyond-f32": (np.where(core, 1e300, -1e300), True)}
INTS = {"i32-extremes": ("<i4", np.where(core, 2**31 - 1, -2**31)), "u32-max": ("<u4", np.where(core, 2**32 - 1, 0)),
        "i64-extremes": ("<i8", np.where(core, 2**63 - 1, -2**63)), "u64-max": ("<u8", np.where(core, 2**64 - 1, 0).astype("<u8"))}
NRRD_T = {"<f4": "float", "<f8": "double", "<i4": "int", "<u4": "uint", "<i8": "int64", "<u8": "uint64"}
NII_T = {"<f4": (16, 32), "<f8": (64, 64), "<i4": (8, 32), "<u4": (768, 32), "<i8": (1024, 64), "<u8": (1280, 64)}
NPY_T = {"<f4": "'<f4'", "<f8": "'<f8'", "<i4": "'<i4'", "<u4": "'<u4'", "<i8": "'<i8'", "<u8": "'<u8'"}
VTK_T = {"<f4": "float", "<f8": "double", "<i4": "int", "<u4": "unsigned_int", "<i8": "long", "<u8": "unsigned_long"}
MET_T = {"<f4": "MET_FLOAT", "<f8": "MET_DOUBLE", "<i4": "MET_INT", "<u4": "MET_UINT", "<i8": "MET_LONG_LONG", "<u8": "MET_ULONG_LONG"}
RAW_T = {"<f4": "f32", "<f8": "f64", "<i4": "i32", "<u4": "u32"}
with np.errstate(over="ignore"):
    values = [(k, "<f4", np.asarray(v).astype("<f4"), ok) for k, (v, ok) in PATTERNS.items()]
values += [(k, "<f8", np.asarray(v, "<f8"), ok) for k, (v, ok) in P64.items()]
values += [(k, t, np.asarray(v).astype(t), True) for k, (t, v) in INTS.items()]
for k, t, arr, ok in values:
    le = arr.astype(t).tobytes()
    single(f"values/nrrd-{k}.nrrd", f"NRRD0004\ntype: {NRRD_T[t]}\ndimension: 3\nsizes: 8 8 8\nendian: little\n"
           "encoding: raw\n\n".encode() + le, valid=ok)
    h = bytearray(nii[:352])
    struct.pack_into("<4h", h, 40, 3, 8, 8, 8)
    struct.pack_into("<hh", h, 70, *NII_T[t])
    struct.pack_into("<ff", h, 112, 0.0, 0.0)               # no scaling
    single(f"values/nifti-{k}.nii", bytes(h) + le, valid=ok)
    single(f"values/npy-{k}.npy", npy(NPY_T[t], "(8, 8, 8)", body=le), valid=ok)
    single(f"values/vtk-{k}.vtk", ("# vtk DataFile Version 3.0\nvalues\nBINARY\nDATASET STRUCTURED_POINTS\n"
           f"DIMENSIONS 8 8 8\nSPACING 1 1 2\nORIGIN 0 0 0\nPOINT_DATA 512\nSCALARS v {VTK_T[t]} 1\n"
           "LOOKUP_TABLE default\n").encode() + arr.astype(">" + t[1:]).tobytes(), valid=ok)
    single(f"values/mhd-{k}.mha", (f"ObjectType = Image\nNDims = 3\nDimSize = 8 8 8\nElementType = {MET_T[t]}\n"
           "ElementDataFile = LOCAL\n").encode() + le, valid=ok)
    if t in RAW_T:
        single(f"values/raw-{k}.raw", le, args=f"--dims 8,8,8 --type {RAW_T[t]}", valid=ok)
    multi(f"values/zarr-{k}.zarr", {".zarray": json.dumps({
        "zarr_format": 2, "shape": [8, 8, 8], "chunks": [8, 8, 8], "dtype": t, "compressor": None,
        "fill_value": 0, "order": "C", "filters": None}).encode(), "0.0.0": le}, valid=ok)

# ---------------------------------------------------------------------------------------------
# Compressed DICOM pixel data that lies (RLE Lossless, JPEG baseline), as fragments by hand
def encapsulated(ds, frames, ts, offset_table=True):
    """The frames as one fragment each after the basic offset table (or an empty one, which
    PS3.5 A.4 allows)."""
    ds.file_meta.TransferSyntaxUID = ts
    item = lambda b: struct.pack("<HHI", 0xFFFE, 0xE000, len(b)) + b
    frames = [f + b"\0" * (len(f) % 2) for f in frames]
    starts = [sum(8 + len(g) for g in frames[:k]) for k in range(len(frames))]
    bot = struct.pack(f"<{len(frames)}I", *starts) if offset_table else b""
    ds.PixelData = item(bot) + b"".join(item(f) for f in frames)
    ds["PixelData"].VR = "OB"
    ds["PixelData"].is_undefined_length = True
    return dcm_bytes(ds)


RLE = "1.2.840.10008.1.2.5"
rle_head = lambda n, offs: struct.pack("<16I", n, *offs, *[0] * (15 - len(offs)))
seg16 = bytes([0xF1, 0x05])                                  # replicate run of 16 bytes of 5
for tag, frame in [
    ("valid", rle_head(2, [64, 66]) + seg16 + seg16),
    ("segments-0", rle_head(0, [])),
    ("segments-1-of-2", rle_head(1, [64]) + seg16),
    ("segments-16", struct.pack("<16I", 16, *[64] * 15) + seg16),
    ("offset-past-end", rle_head(2, [64, 0x7FFFFFFF]) + seg16),
    ("offsets-decreasing", rle_head(2, [66, 64]) + seg16 + seg16),
    ("offset-inside-header", rle_head(2, [4, 64]) + seg16),
    ("literal-overrun", rle_head(2, [64, 66]) + bytes([0x7F, 1, 2]) + seg16),
    ("noop-only", rle_head(2, [64, 70]) + bytes([0x80] * 6) + bytes([0x80] * 6)),
    ("too-much", rle_head(2, [64, 66]) + bytes([0x81, 9]) + bytes([0x81, 9])),
    ("header-short", b"\x02\x00\x00\x00"),
]:
    ds = dicom(frames=1)
    ds.BitsStored, ds.HighBit = 16, 15
    single(f"dicom/rle-{tag}.dcm", encapsulated(ds, [frame], RLE), valid=(tag == "valid"))
    if tag == "valid":
        ds = dicom(frames=1)
        ds.BitsStored, ds.HighBit = 16, 15
        single("dicom/rle-valid-empty-offset-table.dcm", encapsulated(ds, [frame], RLE, offset_table=False), valid=True)
JPEG = base64.b64decode(
    "/9j/4AAQSkZJRgABAQAAAQABAAD/2wBDAAMCAgMCAgMDAwMEAwMEBQgFBQQEBQoHBwYIDAoMDAsKCwsNDhIQDQ4RDgsL"
    "EBYQERMUFRUVDA8XGBYUGBIUFRT/wAALCAAIAAgBAREA/8QAHwAAAQUBAQEBAQEAAAAAAAAAAAECAwQFBgcICQoL/8QA"
    "tRAAAgEDAwIEAwUFBAQAAAF9AQIDAAQRBRIhMUEGE1FhByJxFDKBkaEII0KxwRVS0fAkM2JyggkKFhcYGRolJicoKSo0"
    "NTY3ODk6Q0RFRkdISUpTVFVWV1hZWmNkZWZnaGlqc3R1dnd4eXqDhIWGh4iJipKTlJWWl5iZmqKjpKWmp6ipqrKztLW2"
    "t7i5usLDxMXGx8jJytLT1NXW19jZ2uHi4+Tl5ufo6erx8vP09fb3+Pn6/9oACAEBAAA/AIvDX/BNv7n/ABK//Idf/9k=")
sof = JPEG.index(b"\xff\xc0")
jh = lambda: bytearray(JPEG)
j0 = jh(); j0[sof + 5:sof + 7] = b"\0\0"
j12 = jh(); j12[sof + 4] = 12
for tag, frame in [("valid", JPEG), ("cut-half", JPEG[:len(JPEG) // 2]), ("sof-height-0", bytes(j0)),
                   ("sof-precision-12", bytes(j12))]:
    ds = dicom(frames=1)
    ds.Rows = ds.Columns = 8
    ds.BitsAllocated, ds.BitsStored, ds.HighBit = 8, 8, 7
    del ds.RescaleSlope, ds.RescaleIntercept
    single(f"dicom/jpeg-{tag}.dcm", encapsulated(ds, [frame], "1.2.840.10008.1.2.4.50"), valid=(tag == "valid"))
    if tag == "valid":
        ds = dicom(frames=1)
        ds.Rows = ds.Columns = 8
        ds.BitsAllocated, ds.BitsStored, ds.HighBit = 8, 8, 7
        del ds.RescaleSlope, ds.RescaleIntercept
        single("dicom/jpeg-valid-empty-offset-table.dcm",
               encapsulated(ds, [frame], "1.2.840.10008.1.2.4.50", offset_table=False), valid=True)

# ---------------------------------------------------------------------------------------------
# Decompression bombs past the limit: small files whose streams inflate to 256 MiB (the runs
# have --max-memory 64M; a reader must stop at the bytes the header needs)
def deflate_zeros(n, wbits, prefix=b""):
    """A zlib (wbits 15) or gzip (31) stream of `prefix` and then n zero bytes (n a multiple of
    16 MiB), built from full-flushed segments, the zero ones identical (no n-byte buffer, no
    minutes of compression). wbits -15: the raw deflate stream."""
    step = 16 << 20
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    head = c.compress(prefix) + c.flush(zlib.Z_FULL_FLUSH) if prefix else b""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    seg = c.compress(bytes(step)) + c.flush(zlib.Z_FULL_FLUSH)
    zero = bytes(step)
    crc, adler = zlib.crc32(prefix), zlib.adler32(prefix)
    for _ in range(n // step):
        crc, adler = zlib.crc32(zero, crc), zlib.adler32(zero, adler)
    body = head + seg * (n // step) + b"\x03\x00"
    if wbits == 31:
        return (b"\x1f\x8b\x08\x00\x00\x00\x00\x00\x00\xff" + body
                + struct.pack("<II", crc, (len(prefix) + n) & 0xFFFFFFFF))
    if wbits == 15:
        return b"\x78\xda" + body + struct.pack(">I", adler)
    return body


BOMB = 256 << 20
gzb, zlb = deflate_zeros(BOMB, 31), deflate_zeros(BOMB, 15)
assert zlib.decompressobj(31).decompress(gzb[:4096])[:4] == bytes(4)
single("bombs/nrrd-gzip.nrrd", b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: gzip\n\n" + gzb)
# a whole NIfTI header (4x3x2 f32), then 256 MiB of zeros, in one gzip stream
single("bombs/nifti.nii.gz", deflate_zeros(BOMB, 31, prefix=nii[:352]))
single("bombs/mha-zlib.mha", b"ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementType = MET_UCHAR\n"
       b"CompressedData = True\nElementDataFile = LOCAL\n" + zlb)
single("bombs/raw.raw.gz", gzb, args=RAWARGS)
# an .npz whose one member, said to be 152 bytes, inflates to a .npy header and 256 MiB
hdr = npy("'|u1'", "(2, 3, 4)")
member = deflate_zeros(BOMB, -15, prefix=hdr)
crc = zlib.crc32(hdr)
local = struct.pack("<4sHHHHHIIIHH", b"PK\x03\x04", 20, 0, 8, 0, 0x21, crc, len(member), 24 + len(hdr), 5, 0) + b"a.npy"
central = struct.pack("<4sHHHHHHIIIHHHHHII", b"PK\x01\x02", 20, 20, 0, 8, 0, 0x21, crc, len(member),
                      24 + len(hdr), 5, 0, 0, 0, 0, 0, 0) + b"a.npy"
end = struct.pack("<4sHHHHIIH", b"PK\x05\x06", 0, 0, 1, 1, len(central), len(local) + len(member), 0)
single("bombs/npz-member.npz", local + member + central + end)
multi("bombs/zarr-v2-zlib.zarr", {".zarray": json.dumps({
    "zarr_format": 2, "shape": [2, 3, 4], "chunks": [2, 3, 4], "dtype": "|u1", "compressor": {"id": "zlib", "level": 1},
    "fill_value": 0, "order": "C", "filters": None}).encode(), "0.0.0": zlb})
block = 128 << 10
zsb = (b"\x28\xb5\x2f\xfd\xa0" + struct.pack("<I", BOMB)
       + b"".join(struct.pack("<I", int(i == BOMB // block - 1) | 2 | (block << 3))[:3] + b"\0" for i in range(BOMB // block)))
multi("bombs/zarr-v3-zstd.zarr", {"zarr.json": json.dumps({
    "zarr_format": 3, "node_type": "array", "shape": [2, 3, 4], "data_type": "uint8",
    "chunk_grid": {"name": "regular", "configuration": {"chunk_shape": [2, 3, 4]}},
    "chunk_key_encoding": {"name": "default"}, "fill_value": 0,
    "codecs": [{"name": "bytes"}, {"name": "zstd", "configuration": {"level": 1, "checksum": False}}]}).encode(),
    "c/0/0/0": zsb})
# declared just under the limit (60 MiB), with 24 bytes of data: refused as short, never allocated
single("bombs/nrrd-60MiB-declared.nrrd", b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4096 3840 4\nencoding: raw\n\n" + vol)
single("bombs/npy-60MiB-declared.npy", npy("'|u1'", "(4, 3840, 4096)", body=vol))
single("bombs/vtk-60MiB-declared.vtk", b"# vtk DataFile Version 3.0\nx\nBINARY\nDATASET STRUCTURED_POINTS\n"
       b"DIMENSIONS 4096 3840 4\nPOINT_DATA 62914560\nSCALARS v unsigned_char 1\nLOOKUP_TABLE default\n" + vol)
h = bytearray(nii[:352]); struct.pack_into("<4h", h, 40, 3, 4096, 3840, 4); struct.pack_into("<hh", h, 70, 2, 8)
single("bombs/nifti-60MiB-declared.nii", bytes(h) + vol)
single("bombs/nrrd-gzip-60MiB-declared.nrrd", b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4096 3840 4\nencoding: gzip\n\n" + gzip.compress(vol, mtime=0))

# ---------------------------------------------------------------------------------------------
# Scenes (synthetic signals, so each is whole in one file)
dvr = seed("scene", "small-dvr-cc.toml")
TV = [("0", b"0"), ("neg1", b"-1"), ("2p31", b"2147483648"), ("2p63-1", b"9223372036854775807"),
      ("2p64", b"18446744073709551616"), ("nan", b"nan"), ("inf", b"inf"),
      ("1e39", b"1e39"), ("1e-46", b"1e-46"), ("empty-str", b'""'), ("esc-str", b'"\\u001b[2J"'),
      ("list", b"[]")]
for tag, text in text_mutants(dvr, b" = ", skip_first=False, values=TV):
    single(f"scene/dvr--{tag}.toml", text)
for name in ["small-mip-bcc.toml", "small-iso-fcc.toml", "small-average-bcc.toml"]:
    t = seed("scene", name)
    stem = name[6:-5]
    for tag, text in text_mutants(t, b" = ", skip_first=False, keys={"samples", "filter", "step", "lattice"},
                                  values=[TV[0], TV[3], TV[5], TV[10]]):
        single(f"scene/{stem}--{tag}.toml", text)
    for o in truncations(t, extra=(10, 20, 40)):
        single(f"scene/{stem}--cut{o}.toml", t[:o])
    for tag, d in flips(t, f"scene/{stem}", 4):
        single(f"scene/{stem}--flip{tag}.toml", d)
for o in truncations(dvr, extra=(10, 30, 60, 90, 120)):
    single(f"scene/dvr--cut{o}.toml", dvr[:o])
for tag, d in flips(dvr, "scene/dvr", 8):
    single(f"scene/dvr--flip{tag}.toml", d)
EXTRA = {
    "lights-9": "".join('[[lights]]\ntype = "directional"\ndirection = [0.0, 0.0, -1.0]\n' for _ in range(9)),
    "light-nan": '[[lights]]\ntype = "directional"\ndirection = [nan, 0.0, -1.0]\n',
    "light-zero": '[[lights]]\ntype = "directional"\ndirection = [0.0, 0.0, 0.0]\n',
    "light-point-1e38": '[[lights]]\ntype = "point"\nposition = [3e38, 3e38, 3e38]\n[shadows]\n',
    "light-intensity-inf": '[[lights]]\ntype = "directional"\ndirection = [0.0, 0.0, -1.0]\nintensity = inf\n',
    "light-color-neg": '[[lights]]\ntype = "directional"\ndirection = [0.0, 0.0, -1.0]\ncolor = [-1.0, 0.0, 0.0]\n',
    "light-kind-x": '[[lights]]\ntype = "laser"\n',
    "shadows-no-lights": "[shadows]\n",
    "shadows-res-0": '[[lights]]\ntype = "directional"\ndirection = [0.0, 0.0, -1.0]\n[shadows]\nresolution = 0\n',
    "shadows-res-2p31": '[[lights]]\ntype = "directional"\ndirection = [0.0, 0.0, -1.0]\n[shadows]\nresolution = 2147483648\n',
    "shadows-method-x": '[[lights]]\ntype = "directional"\ndirection = [0.0, 0.0, -1.0]\n[shadows]\nmethod = "x"\n',
    "occlusion-dirs-0": "[occlusion]\ndirections = 0\n",
    "occlusion-dirs-1": "[occlusion]\ndirections = 1\n",
    "occlusion-dirs-2p31": "[occlusion]\ndirections = 2147483648\n",
    "occlusion-radius-nan": "[occlusion]\nradius = nan\n",
    "occlusion-radius-0": "[occlusion]\nradius = 0.0\n",
    "occlusion-radius-1e38": "[occlusion]\nradius = 1e38\n",
    "occlusion-res-1": "[occlusion]\nresolution = 1\n",
    "clip-planes-7": "[clip]\nplanes = [" + ", ".join("{ normal = [1.0, 0.0, 0.0], point = [0.0, 0.0, 0.0] }" for _ in range(7)) + "]\n",
    "clip-plane-nan": "[clip]\nplanes = [{ normal = [nan, 0.0, 0.0], point = [0.0, 0.0, 0.0] }]\n",
    "clip-all-away": "[clip]\nplanes = [{ normal = [1.0, 0.0, 0.0], point = [1e30, 0.0, 0.0] }]\n",
    "clip-box-inverted": "[clip]\nbox = { min = [1.0, 1.0, 1.0], max = [-1.0, -1.0, -1.0] }\n",
    "clip-box-1e38": "[clip]\nbox = { min = [-3e38, -3e38, -3e38], max = [3e38, 3e38, 3e38] }\n",
    "slice-normal-zero": '[slice]\nnormal = [0.0, 0.0, 0.0]\n',
    "slice-normal-nan": '[slice]\nnormal = [nan, 1.0, 0.0]\n',
    "slice-position-1e30": '[slice]\naxis = "z"\nposition = 1e30\n',
    "slice-axis-x": '[slice]\naxis = "w"\n',
    "tf-gradient-nan": "[transfer.x]\n",
    "unknown-table": "[bogus]\nx = 1\n",
}
for tag, extra in EXTRA.items():
    single(f"scene/dvr--add-{tag}.toml", dvr + b"\n" + extra.encode())
base_tf = dvr.split(b"[transfer]")[0]
for tag, tf in [("gradient-nan", "gradient = [nan, 0.05]"), ("gradient-inverted", "gradient = [0.5, 0.1]"),
                ("boxes-nan", "boxes = [{ value = [nan, 0.6], gradient = [0.0, 1.0], rgba = [1.0, 1.0, 1.0, 1.0] }]"),
                ("boxes-many", "boxes = [" + ", ".join("{ value = [0.4, 0.6], gradient = [0.0, 1.0], rgba = [1.0, 1.0, 1.0, 0.1] }" for _ in range(2000)) + "]"),
                ("image-missing", 'image = "no-such.png"'), ("image-dir", 'image = "."'),
                ("image-self", 'image = "dvr--tf-image-self.toml"'),
                ("points-10000", "points = [" + ", ".join(f"[{i / 10000:.6f}, 1, 1, 1, 0.5]" for i in range(10000)) + "]"),
                ("points-nan", "points = [[nan, 0, 0, 0, 0], [1.0, 1, 1, 1, 1]]"),
                ("points-short", "points = [[0.0, 0, 0], [1.0, 1, 1]]"),
                ("points-same-value", "points = [[0.5, 0, 0, 0, 0], [0.5, 1, 1, 1, 1]]")]:
    single(f"scene/dvr--tf-{tag}.toml", base_tf + b"[transfer]\n" + tf.encode() + b"\n")
single("scene/dvr--nonutf8-comment.toml", b"# \xff\xfe\n" + dvr)
single("scene/dvr--bom.toml", b"\xef\xbb\xbf" + dvr)
single("scene/dvr--nul.toml", dvr.replace(b"[render]", b"[render]\x00"))
single("scene/dvr--deep-array.toml", dvr + b"\nx = " + b"[" * 50000 + b"]" * 50000 + b"\n")
single("scene/empty.toml", b"")
# scenes that name a volume: each in a folder with its volume
vraw = seed("nrrd", "raw.nrrd")
for tag, path in [("empty", '""'), ("dot", '"."'), ("self", '"s.toml"'), ("missing", '"no.nrrd"'),
                  ("nul", '"a\\u0000b.nrrd"'), ("frame-2p31", '"v.nrrd"\nframe = 2147483648'),
                  ("frame-neg", '"v.nrrd"\nframe = -1'), ("non-finite-nan", '"v.nrrd"\nnon_finite = nan'),
                  ("normalize-x", '"v.nrrd"\nnormalize = "x"')]:
    multi(f"scene/volume--{tag}", {"s.toml": b"[volume]\npath = " + path.encode() + b"\n", "v.nrrd": vraw}, "s.toml")

# ---------------------------------------------------------------------------------------------
total = 0
for d, _, fs in os.walk(here):
    for f in fs:
        total += os.path.getsize(os.path.join(d, f))
print(f"{len(cases)} inputs, {total / 1e6:.2f} MB in all", file=sys.stderr)
assert len(cases) >= 500

# ---------------------------------------------------------------------------------------------
# --record BIN: run BIN on every input as tests/corpus.rs does, and write expected.tsv
if "--record" in sys.argv:
    sys.path.insert(0, here)
    import threading
    import time
    from concurrent.futures import ThreadPoolExecutor

    binary = os.path.abspath(sys.argv[sys.argv.index("--record") + 1])
    TIMEOUT, SLACK, LIMIT, GUARD = 30, 150 << 20, 64 << 20, 2 << 30
    scratch = os.path.join("/tmp", f"bravais-corpus-{os.getpid()}")

    def rss(pid):
        try:
            for line in open(f"/proc/{pid}/status"):
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
        except OSError:
            pass
        return 0

    def run(argv, cwd):
        env = dict(os.environ, BRAVAIS_MAX_MEMORY="64M")
        env.pop("RUST_BACKTRACE", None)
        t0 = time.time()
        p = subprocess.Popen(argv, cwd=cwd, env=env, stdin=subprocess.DEVNULL,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        got = {}
        ts = [threading.Thread(target=lambda n=n, f=f: got.__setitem__(n, f.read()))
              for n, f in (("out", p.stdout), ("err", p.stderr))]
        for t in ts:
            t.start()
        killed = None
        while True:
            pid, status, ru = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            if time.time() - t0 > TIMEOUT:
                killed = "a time-out past 30 s"
            elif rss(p.pid) > GUARD:
                killed = "memory past 2 GiB (killed)"
            if killed:
                os.kill(p.pid, 9)
                pid, status, ru = os.wait4(p.pid, 0)
                break
            time.sleep(0.005)
        p.returncode = 0
        for t in ts:
            t.join()
        return os.waitstatus_to_exitcode(status), ru.ru_maxrss * 1024, got["out"], got["err"], killed

    def verdict(c, command):
        """(outcome, problem or '') of one run, judged as tests/corpus.rs judges it."""
        path = os.path.join(here, c["file"])
        names = os.path.join(here, c["names"])
        cwd = os.path.join(scratch, c["file"].replace("/", "_"))
        os.makedirs(cwd, exist_ok=True)
        if command == "info":
            argv = [binary, "info", "--json", path]
        else:
            argv = [binary, "render", path, "--size", "8x8", "-o", os.path.join(cwd, "out.png")]
        argv += c["args"].split() + ["--max-memory", "64M"]
        code, peak, out, err, killed = run(argv, cwd)
        shutil.rmtree(cwd, ignore_errors=True)
        e = err.decode("utf-8", "replace")
        panic = next((l for l in e.splitlines() if "panicked at" in l), None)
        if killed:
            return "wrong", killed
        if panic:
            where = panic.split("panicked at", 1)[1].strip().rstrip(":")
            msg = e.split(panic, 1)[1].strip().splitlines()[0] if e.split(panic, 1)[1].strip() else ""
            return "wrong", f"panic at {where}: {msg}"[:160]
        if code < 0:
            return "wrong", f"killed by signal {-code}" + (f" ({e.strip().splitlines()[0][:80]})" if e.strip() else "")
        if peak > LIMIT + SLACK:
            return "wrong", f"peak RSS {peak >> 20} MiB"
        if code == 0:
            if command == "info":
                try:
                    j = json.loads(out)
                except ValueError:
                    return "wrong", "exit 0 without JSON"
                fin = lambda v: isinstance(v, (int, float)) and v == v and abs(v) != float("inf")
                listing = "min" not in j and bool(j.get("series"))   # a folder's series, not a volume
                if not listing and not (fin(j.get("min")) and fin(j.get("max"))):
                    return "wrong", f"exit 0 with value range {j.get('min')} .. {j.get('max')}"
            return "exit0", ""
        if code == 2:
            lines = e.rstrip("\n").split("\n")
            if len(lines) != 1:
                return "wrong", f"exit 2 with {len(lines)} stderr lines: " + " / ".join(l[:60] for l in lines[:3])
            if not lines[0].startswith("bravais: error: ") or names not in lines[0]:
                return "wrong", "exit 2 without naming the file: " + lines[0][:120]
            return "exit2", ""
        return "wrong", f"exit {code}: " + e.strip()[:100]

    def row(c, command):
        outcome, why = verdict(c, command)
        cmd = command + (" " + c["args"] if c["args"] else "")
        want = "exit0" if c["valid"] else "exit2"
        if outcome == "wrong" or (c["valid"] and outcome != "exit0"):
            why = why or f"a legal file refused ({outcome})"
            return [c["file"], cmd, want, c["names"], f"failed before the issue-30 fixes ({command}): " + why.replace("\t", " ").replace("\n", " ")]
        return [c["file"], cmd, outcome, c["names"], ""]

    with ThreadPoolExecutor(2) as pool:
        infos = list(pool.map(lambda c: (c, row(c, "info")), [c for c in cases if not c["file"].startswith("scene/")]))
        renders = list(pool.map(lambda c: row(c, "render"),
                                [c for c, r in infos if r[2] == "exit0" and (c["valid"] or not r[4])]
                                + [c for c in cases if c["file"].startswith("scene/")]))
    shutil.rmtree(scratch, ignore_errors=True)
    rows = [r for _, r in infos] + renders
    rows.sort(key=lambda r: (r[0], r[1].split()[0] != "info"))
    with open(os.path.join(here, "expected.tsv"), "w") as f:
        f.write("# file\tcommand\texpected\tnames\tcomment   (written by make.py --record; see its docstring)\n")
        for r in rows:
            f.write("\t".join(r) + "\n")
    bad = sum(1 for r in rows if r[4])
    print(f"{len(rows)} runs, {bad} fail today", file=sys.stderr)
