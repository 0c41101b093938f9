#!/usr/bin/env python3
"""Writes Zarr and OME-Zarr stores with zarr-python and ome-zarr-py, then reads them back with
the same Python readers and dumps what they read, for tests/zarr.rs to compare with bravais.

Usage: zarr_dump.py OUT_DIR

Writes into OUT_DIR:
  v2-zstd.zarr     zarr format 2, int16, zstd (zarr-python's default compressor), edge chunks
  v2-gzip.zarr     zarr format 2, uint16, GZip compressor
  v2-blosc.zarr    zarr format 2, float32, Blosc(lz4, shuffle): what zarr-python 2.x wrote
  v2-missing.zarr  zarr format 2, uint8, fill_value 7, only part written (missing chunks)
  v3-zstd.zarr     zarr format 3, float32, bytes + zstd (the default), edge chunks
  v3-gzip.zarr     zarr format 3, float64, bytes + gzip
  v3-shard.zarr    zarr format 3, uint8, sharded (chunks inside shards)
  v3-4d.zarr       zarr format 3, int32, 4-D (3 frames of z, y, x)
  ome05.zarr       OME-NGFF 0.5 pyramid by ome_zarr.writer.write_image, non-unit scale
  ome04.zarr       OME-NGFF 0.4 pyramid (zarr format 2), non-unit scale, z downsampled too
  ome-t.zarr       OME-NGFF 0.5, axes t, z, y, x (4 time points), with units
and OUT_DIR/manifest.json: for each case the store, and for each array (pyramid level) the
array path, the shape and dtype numpy reports, the OME scale and translation of the level
(from ome_zarr.reader, the datasets' coordinateTransformations), and a dump file of the values
as little-endian float64 in C order, as read by zarr.open_array (plain arrays) or by
ome_zarr.reader (the pyramid levels, dask arrays).
"""
import json
import os
import sys

import numpy as np
import zarr

OUT = sys.argv[1]
os.makedirs(OUT, exist_ok=True)
rng = np.random.default_rng(17)
manifest = {"versions": {"zarr": zarr.__version__, "numpy": np.__version__}, "cases": {}}


def dump(case, store, arrays):
    """arrays: list of (path inside the store, numpy array read by the Python reader, scale,
    translation)."""
    levels = []
    for i, (path, arr, scale, trans) in enumerate(arrays):
        f = f"{case}-{i}.f64"
        np.ascontiguousarray(arr, dtype="<f8").tofile(os.path.join(OUT, f))
        levels.append(
            {
                "path": path,
                "shape": list(arr.shape),
                "dtype": str(arr.dtype),
                "scale": scale,
                "translation": trans,
                "dump": f,
            }
        )
    manifest["cases"][case] = {"store": store, "levels": levels}


def plain(case, zarr_format, data, chunks, **kw):
    store = os.path.join(OUT, case + ".zarr")
    z = zarr.create_array(
        store, shape=data.shape, chunks=chunks, dtype=data.dtype, zarr_format=zarr_format, **kw
    )
    z[...] = data
    back = zarr.open_array(store, mode="r")[...]
    dump(case, case + ".zarr", [("", back, None, None)])
    return z


# --- plain Zarr arrays --------------------------------------------------------------------------
import numcodecs

plain("v2-zstd", 2, rng.integers(-3000, 3000, (13, 11, 9)).astype("<i2"), (4, 5, 4))
plain(
    "v2-gzip",
    2,
    rng.integers(0, 60000, (7, 9, 10)).astype("<u2"),
    (3, 4, 4),
    compressors=numcodecs.GZip(level=5),
)
plain(
    "v2-blosc",
    2,
    rng.standard_normal((6, 10, 12)).astype("<f4"),
    (4, 4, 5),
    compressors=numcodecs.Blosc(cname="lz4", clevel=5, shuffle=numcodecs.Blosc.SHUFFLE),
)
# Missing chunks read as the fill value: only the first z slab is written.
store = os.path.join(OUT, "v2-missing.zarr")
z = zarr.create_array(
    store, shape=(8, 6, 6), chunks=(2, 3, 3), dtype="u1", zarr_format=2, fill_value=7
)
z[0:2, :, :] = rng.integers(0, 255, (2, 6, 6)).astype("u1")
dump("v2-missing", "v2-missing.zarr", [("", zarr.open_array(store, mode="r")[...], None, None)])

plain("v3-zstd", 3, rng.standard_normal((13, 11, 9)).astype("<f4"), (4, 5, 4))
plain(
    "v3-gzip",
    3,
    rng.standard_normal((5, 7, 9)),
    (2, 3, 4),
    compressors=zarr.codecs.GzipCodec(level=6),
)
plain("v3-shard", 3, rng.integers(0, 255, (8, 10, 12)).astype("u1"), (4, 5, 4), shards=(8, 10, 8))
plain("v3-4d", 3, rng.integers(-10**6, 10**6, (3, 5, 6, 7)).astype("<i4"), (1, 3, 4, 4))

# --- OME-Zarr pyramids written by ome-zarr ------------------------------------------------------
import ome_zarr
import ome_zarr.format
import ome_zarr.io
import ome_zarr.reader
import ome_zarr.writer

manifest["versions"]["ome-zarr"] = ome_zarr.__version__


def ome(case, data, axes, fmt, scale_factors, scale, units=None):
    path = os.path.join(OUT, case + ".zarr")
    loc = ome_zarr.io.parse_url(path, mode="w", fmt=fmt)
    root = zarr.group(store=loc.store, zarr_format=fmt.zarr_format)
    ome_zarr.writer.write_image(
        data,
        group=root,
        axes=axes,
        fmt=fmt,
        scale_factors=scale_factors,
        scale=scale,
        axes_units=units,
        storage_options=dict(chunks=tuple(min(8, s) for s in data.shape)),
    )
    # Read back with ome-zarr's reader: the first node is the image, its data the levels.
    reader = ome_zarr.reader.Reader(ome_zarr.io.parse_url(path))
    node = list(reader())[0]
    ms = node.metadata
    paths = [d["path"] for d in node.zarr.root_attrs.get("ome", node.zarr.root_attrs)["multiscales"][0]["datasets"]]
    arrays = []
    for i, level in enumerate(node.data):
        tr = ms["coordinateTransformations"][i]
        sc = next(t["scale"] for t in tr if t["type"] == "scale")
        tl = next((t["translation"] for t in tr if t["type"] == "translation"), None)
        arrays.append((paths[i], np.asarray(level), sc, tl))
    dump(case, case + ".zarr", arrays)
    manifest["cases"][case]["axes"] = [a["name"] if isinstance(a, dict) else a for a in ms["axes"]]


vol = (rng.random((12, 20, 24)) * 4000).astype("<u2")
ome("ome05", vol, "zyx", ome_zarr.format.FormatV05(), (2, 4), {"z": 2.0, "y": 0.5, "x": 0.25})
ome(
    "ome04",
    rng.random((16, 16, 20)).astype("<f4"),
    "zyx",
    ome_zarr.format.FormatV04(),
    [{"z": 2, "y": 2, "x": 2}],
    {"z": 1.5, "y": 0.75, "x": 0.5},
)
ome(
    "ome-t",
    (rng.random((4, 6, 8, 10)) * 200).astype("u1"),
    "tzyx",
    ome_zarr.format.FormatV05(),
    (2,),
    {"z": 3.0, "y": 1.0, "x": 1.0},
    units={"t": "second", "z": "micrometer", "y": "micrometer", "x": "micrometer"},
)

with open(os.path.join(OUT, "manifest.json"), "w") as f:
    json.dump(manifest, f, indent=1)
print("wrote", len(manifest["cases"]), "cases to", OUT)
