#!/usr/bin/env python3
"""bravais against a real peer: VTK's vtkFixedPointVolumeRayCastMapper, side by side.

Reads bravais DVR scenes (TOML), sets up the same render in VTK (same volume, placement in
world space, camera, transfer function, opacity unit, sample distance, Blinn-Phong headlight,
background, image size, thread count), times both renderers interleaved, writes both images and
prints one JSON object with the timings and the PSNR between the two pictures.

    python3 benches/peers/vtk_peer.py [--scene SCENE.toml ...] [--all] [--runs 5]
                                      [--bravais target/release/bravais] [--out /tmp/vtk_peer]

No --scene: assets/scenes/engine-dvr.toml; --scene may be repeated; --all: engine-dvr.toml and
every scene in benches/peers/scenes/. The scenes run one after the other, each timed VTK,
bravais, VTK, bravais, ... (each bravais time the fastest of 3 frames in one process, `render
--runs 3`: warm, as VTK's repeated renders of one window are). With one scene the JSON object is that scene's result and its images
go to --out; with several the object holds the results in a list under "scenes" and each
scene's images go to --out/<scene file stem>/. A short table of the main numbers goes to stderr.
On engine-dvr.toml, where gcc and ../shared/probes/engine-dvr are present, each round also runs
the straight-loop probe of the same frame (its best of 3 at 4³ occupancy): `probe_ms` and
`bravais_over_probe` in the JSON, two more columns in the table.

Needs: Python >= 3.11 (tomllib), `pip install vtk numpy nibabel`, and an off-screen OpenGL for
VTK's window (the fixed-point mapper casts rays on the CPU, but VTK still draws its image through
an OpenGL window): on Debian `apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri` (EGL,
surfaceless Mesa), or `libosmesa6` (OSMesa). See benches/peers/README.md.

Conventions matched (see src/volume/io/nifti.rs, nrrd.rs, src/volume/frame.rs,
src/render/camera.rs, integrate.rs, shade.rs, film.rs, src/scene/mod.rs):
  * volume: x fastest, as stored. Each file gives a spacing, an origin and the world-space unit
    vector of each axis (NIfTI: the sform when sform_code > 0, else the qform when
    qform_code > 0, else pixdim and no orientation; NRRD: `spacings`, or the `space directions`
    vectors' lengths and directions, and `space origin`).
  * placement: bravais keeps the box [origin, origin + spacing*(dims-1)] axis-aligned in the
    volume's own frame F (the nearest orthogonal matrix to the axis vectors, columns = axes) and
    turns the camera into that frame, which is the same as placing the point p of that box at
    F*p in the world. VTK gets exactly that: the image data has the same origin and spacing, and
    the vtkVolume the user matrix F (no translation).
  * values: bravais normalises by the data's min..max ("data") or the type's range ("type");
    transfer values in "normalized" units are mapped back to raw with that mapping, "raw" ones
    are used as they are.
  * opacity: a bravais alpha is the opacity of a slab `opacity_unit` thick (default h_cc, the
    CC-equivalent spacing) -> VTK SetScalarOpacityUnitDistance(opacity_unit).
  * step: step * h_cc world units -> VTK SetSampleDistance, no automatic adjustment,
    ImageSampleDistance 1 (one ray per pixel).
  * camera, in world space: eye = c + D*R*(cos el cos az, cos el sin az, sin el), c = the box
    centre F*(lo + hi)/2, R = half the box diagonal, focal point = c, view up = bravais's `up`
    (z for roll 0), vertical view angle = fov; orthographic: parallel scale = D*R*tan(fov/2).
  * shading: Blinn-Phong, one headlight of intensity 1 with white ambient/diffuse/specular
    colour, two-sided, the scene's ambient/diffuse/specular/shininess.
  * colour: bravais writes sRGB-encoded 8-bit PNGs, VTK writes its linear values straight to
    8 bit. The PSNR is computed in VTK's space: bravais's sRGB codes are decoded with the exact
    sRGB EOTF and quantised to 8-bit linear, round(255*l). (psnr_srgb_db: the other way round.)
"""

from __future__ import annotations

import argparse
import gzip
import json
import math
import os
import platform
import re
import shutil
import statistics
import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import NamedTuple

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    sys.exit("vtk_peer: needs Python >= 3.11 (tomllib)")

try:
    import numpy as np
except ModuleNotFoundError:
    sys.exit("vtk_peer: numpy is missing (pip install numpy)")

REPO = Path(__file__).resolve().parents[2]
DEFAULT_SCENE = REPO / "assets/scenes/engine-dvr.toml"
PEER_SCENES = REPO / "benches/peers/scenes"

# Keep Mesa's own rasteriser threads (it only draws VTK's finished image as one textured quad)
# to the same budget; set before VTK loads libGL.
os.environ.setdefault("LP_NUM_THREADS", "2")

OFFSCREEN_HELP = """\
vtk_peer: VTK cannot render off-screen here ({why}).
The fixed-point mapper casts rays on the CPU but VTK still needs an OpenGL context for its
render window. Without a display, install one of (Debian):
    apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri     # EGL, surfaceless Mesa (llvmpipe)
    apt-get install libosmesa6                               # OSMesa
and, to force a backend, set VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow (or
vtkOSOpenGLRenderWindow). Tried: {tried}"""

WINDOW_PROBE = r"""
import sys, vtk
from vtkmodules.util.numpy_support import vtk_to_numpy
rw = vtk.vtkRenderWindow()
rw.SetOffScreenRendering(1)
rw.SetSize(8, 8)
ren = vtk.vtkRenderer()
ren.SetBackground(0.0, 1.0, 0.0)
rw.AddRenderer(ren)
rw.Render()
w2i = vtk.vtkWindowToImageFilter()
w2i.SetInput(rw)
w2i.SetInputBufferTypeToRGB()
w2i.ReadFrontBufferOff()
w2i.Update()
px = vtk_to_numpy(w2i.GetOutput().GetPointData().GetScalars())
ok = px.shape[0] == 64 and (px[:, 1] == 255).all() and (px[:, 0] == 0).all()
print(rw.GetClassName())
sys.exit(0 if ok else 3)
"""


def pick_offscreen_backend() -> str:
    """Finds a VTK render-window class that renders off-screen, in a child process (a broken GL
    stack may crash the process rather than raise). Sets VTK_DEFAULT_OPENGL_WINDOW to it."""
    user = os.environ.get("VTK_DEFAULT_OPENGL_WINDOW")
    if user:
        candidates = [user]
    elif os.environ.get("DISPLAY"):
        candidates = [None, "vtkEGLRenderWindow", "vtkOSOpenGLRenderWindow"]
    else:
        candidates = ["vtkEGLRenderWindow", "vtkOSOpenGLRenderWindow", None]
    tried = []
    for cand in candidates:
        env = dict(os.environ)
        if cand:
            env["VTK_DEFAULT_OPENGL_WINDOW"] = cand
        try:
            p = subprocess.run([sys.executable, "-c", WINDOW_PROBE], env=env, capture_output=True,
                               text=True, timeout=120)
        except subprocess.TimeoutExpired:
            tried.append(f"{cand or 'default'}: timed out")
            continue
        if p.returncode == 0:
            cls = p.stdout.strip().splitlines()[-1]
            os.environ["VTK_DEFAULT_OPENGL_WINDOW"] = cls
            return cls
        err = re.sub(r"\x1b\[[0-9;]*m", "", p.stderr).strip()
        last = (err.splitlines() or ["no message"])[-1]
        if "No module named 'vtk'" in p.stderr:
            sys.exit("vtk_peer: the vtk module is missing (pip install vtk)")
        tried.append(f"{cand or 'default'}: exit {p.returncode}, {last[:200]}")
    sys.exit(OFFSCREEN_HELP.format(why="no render window passed the probe",
                                   tried="; ".join(tried)))


# ---------------------------------------------------------------------------------------------
# The scene, with bravais's defaults (src/scene/mod.rs)


class SceneError(Exception):
    pass


def load_scene(path: Path) -> dict:
    with open(path, "rb") as f:
        s = tomllib.load(f)
    vol = s.get("volume", {})
    r = s.get("render", {})
    cam = s.get("camera", {})
    lt = s.get("lighting", {})
    tf = s.get("transfer", {})
    if "path" not in vol:
        raise SceneError(f"{path}: volume.path is required (the peer renders files, not signals)")
    vpath = Path(vol["path"])
    if not vpath.is_absolute():
        vpath = path.parent / vpath
    mode = r.get("mode", "iso")
    if mode != "dvr":
        raise SceneError(f"{path}: render.mode is '{mode}'; the peer compares DVR only")
    filt = r.get("filter", "trilinear")
    if filt not in ("trilinear", "nearest"):
        raise SceneError(f"{path}: render.filter '{filt}' has no VTK counterpart "
                         "(vtkFixedPointVolumeRayCastMapper: nearest or linear)")
    if r.get("jitter", False):
        raise SceneError(f"{path}: render.jitter is on; VTK's fixed-point mapper has no "
                         "matching jitter, turn it off for the comparison")
    if "points" not in tf:
        raise SceneError(f"{path}: transfer.points is required (give the transfer function)")
    shading = lt.get("shading", "phong" if mode == "iso" else "none")
    return {
        "volume": vpath,
        "normalize": vol.get("normalize", "data"),
        "filter": filt,
        "values": r.get("values", "normalized"),
        "step": float(r.get("step", 0.5)),
        "size": [int(x) for x in r.get("size", [512, 512])],
        "background": [float(x) for x in r.get("background", [0.0, 0.0, 0.0])],
        "opacity_unit": r.get("opacity_unit"),
        "azimuth": float(cam.get("azimuth", 30.0)),
        "elevation": float(cam.get("elevation", 20.0)),
        "distance": float(cam.get("distance", 3.0)),
        "fov": float(cam.get("fov", 40.0)),
        "projection": cam.get("projection", "perspective"),
        "roll": float(cam.get("roll", 0.0)),
        "points": [[float(x) for x in p] for p in tf["points"]],
        "shading": shading in ("phong", "blinn-phong"),
        "ambient": float(lt.get("ambient", 0.15)),
        "diffuse": float(lt.get("diffuse", 0.75)),
        "specular": float(lt.get("specular", 0.25)),
        "shininess": float(lt.get("shininess", 32.0)),
    }


class Volume(NamedTuple):
    """A volume file as bravais reads it (src/volume/io/mod.rs, RawVolume)."""

    data: np.ndarray  # indexed [x, y, z]
    spacing: list[float]
    origin: list[float]
    axes: np.ndarray  # rows: the world-space unit vectors of axes x, y, z (maybe sheared)


def load_volume(path: Path) -> Volume:
    name = path.name.lower()
    if name.endswith((".nii", ".nii.gz")):
        vol = read_nifti(path)
    elif name.endswith((".nrrd", ".nhdr")):
        vol = read_nrrd(path)
    else:
        raise SceneError(f"{path}: the peer reads NIfTI-1 (.nii, .nii.gz) and NRRD (.nrrd, .nhdr)")
    if vol.data.ndim != 3:
        raise SceneError(f"{path}: expected a 3-D volume, got shape {vol.data.shape}")
    if min(vol.data.shape) < 2:
        # bravais renders a single-sample axis as a slab one spacing thick; VTK does not.
        raise SceneError(f"{path}: every axis needs at least 2 samples, got {vol.data.shape}")
    return vol


def quaternion_rotation(b: float, c: float, d: float):
    """The NIfTI qform rotation of the unit quaternion (a, b, c, d),
    a = sqrt(1 - b² - c² - d²)."""
    a = math.sqrt(max(0.0, 1.0 - (b * b + c * c + d * d)))
    return np.array([
        [a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)],
        [2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b)],
        [2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b],
    ])


def read_nifti(path: Path) -> Volume:
    """NIfTI geometry from one affine, as src/volume/io/nifti.rs (and nibabel's img.affine)
    chooses it: the sform when sform_code > 0 (spacing = column lengths, axes = the columns
    normalised, origin = the translation), else the qform when qform_code > 0 (spacing =
    |pixdim[1..3]|, axes = the rotation's columns, z negated when qfac = pixdim[0] < 0, origin =
    qoffset), else |pixdim[1..3]|, no rotation and origin 0."""
    try:
        import nibabel as nib
    except ModuleNotFoundError:
        sys.exit("vtk_peer: nibabel is missing (pip install nibabel)")
    img = nib.load(str(path))
    hdr = img.header
    data = np.asanyarray(img.dataobj)  # applies scl_slope/scl_inter like bravais
    if data.ndim > 3 and all(n == 1 for n in data.shape[3:]):
        data = data.reshape(data.shape[:3])  # one time point, one value per voxel
    pixdim = [abs(float(x)) for x in hdr["pixdim"][1:4]]
    if int(hdr["sform_code"]) > 0:
        affine = hdr.get_sform()
        spacing = np.linalg.norm(affine[:3, :3], axis=0)
        return Volume(data, spacing.tolist(), affine[:3, 3].tolist(),
                      (affine[:3, :3] / spacing).T)
    if int(hdr["qform_code"]) > 0:
        axes = quaternion_rotation(*(float(hdr[k]) for k in ("quatern_b", "quatern_c",
                                                              "quatern_d"))).T
        if float(hdr["pixdim"][0]) < 0:
            axes[2] = -axes[2]
        origin = [float(hdr[k]) for k in ("qoffset_x", "qoffset_y", "qoffset_z")]
        return Volume(data, pixdim, origin, axes)
    return Volume(data, pixdim, [0.0, 0.0, 0.0], np.eye(3))


# NRRD element types, spelled as Teem does, lower case without spaces and underscores.
NRRD_TYPES = {
    **dict.fromkeys(["signedchar", "int8", "int8t"], "i1"),
    **dict.fromkeys(["uchar", "unsignedchar", "uint8", "uint8t"], "u1"),
    **dict.fromkeys(["short", "shortint", "signedshort", "signedshortint", "int16", "int16t"],
                    "i2"),
    **dict.fromkeys(["ushort", "unsignedshort", "unsignedshortint", "uint16", "uint16t"], "u2"),
    **dict.fromkeys(["int", "signedint", "int32", "int32t"], "i4"),
    **dict.fromkeys(["uint", "unsignedint", "uint32", "uint32t"], "u4"),
    "float": "f4",
    "double": "f8",
}


def read_nrrd(path: Path) -> Volume:
    """The NRRD subset the peer scenes use, read as src/volume/io/nrrd.rs reads it: 3 axes, raw
    or gzip data attached or in detached files (one name, or the form `fmt min max step`),
    spacing = `spacings` (nan = 1) or the `space directions` vectors' lengths, axes = those
    vectors normalised (else none), origin = `space origin` (nan components 0; default 0)."""
    raw = path.read_bytes()
    lines = raw.split(b"\n")
    if not lines[0].startswith(b"NRRD"):
        raise SceneError(f"{path}: not a NRRD file (no NRRD000x magic)")
    fields: dict[str, str] = {}
    offset = len(lines[0]) + 1
    for line in lines[1:]:
        offset += len(line) + 1
        text = line.decode("latin-1").rstrip("\r")
        if not text:
            break
        if text.startswith("#") or ":=" in text:
            continue
        key, _, value = text.partition(":")
        fields[re.sub(r"[\s_]", "", key.lower())] = value.strip()

    def need(key: str) -> str:
        if key not in fields:
            raise SceneError(f"{path}: NRRD field '{key}' is missing")
        return fields[key]

    for key in ("lineskip", "byteskip"):
        if fields.get(key, "0") != "0":
            raise SceneError(f"{path}: NRRD '{key}' is not supported by the peer")
    if need("dimension") != "3":
        raise SceneError(f"{path}: the peer reads 3-D NRRD only")
    dims = [int(x) for x in need("sizes").split()]
    kind = NRRD_TYPES.get(re.sub(r"[\s_]", "", need("type").lower()))
    if kind is None:
        raise SceneError(f"{path}: NRRD type '{fields['type']}' is not supported by the peer")
    order = "<" if kind[1] == "1" or fields.get("endian", "little") == "little" else ">"
    encoding = need("encoding")
    if encoding not in ("raw", "gzip", "gz"):
        raise SceneError(f"{path}: NRRD encoding '{encoding}' is not supported by the peer")

    where = fields.get("datafile")
    if where is None:
        chunks = [raw[offset:]]
    else:
        toks = where.split()
        if toks[0] == "LIST" or len(toks) not in (1, 4, 5):
            raise SceneError(f"{path}: NRRD 'data file: {where}' is not supported by the peer")
        if len(toks) == 1:
            names = toks
        else:
            lo, hi, step = (int(t) for t in toks[1:4])
            names = [toks[0] % i for i in range(lo, hi + (1 if step > 0 else -1), step)]
        chunks = [(path.parent / n).read_bytes() for n in names]
    if encoding != "raw":
        chunks = [gzip.decompress(c) for c in chunks]
    flat = np.frombuffer(b"".join(chunks), dtype=order + kind)
    if flat.size != math.prod(dims):
        raise SceneError(f"{path}: {flat.size} samples in the data, sizes {dims} need "
                         f"{math.prod(dims)}")
    data = flat.reshape(dims[::-1]).T  # x fastest in the file: a [x, y, z] view of it

    spacing, axes = [1.0, 1.0, 1.0], np.eye(3)
    if "spacings" in fields:
        spacing = [1.0 if math.isnan(float(t)) else abs(float(t))
                   for t in fields["spacings"].split()]
    if "spacedirections" in fields:
        vecs = [[float(c) for c in v.split(",")]
                for v in re.findall(r"\(([^)]*)\)", fields["spacedirections"])]
        if len(vecs) != 3 or any(len(v) != 3 for v in vecs):
            raise SceneError(f"{path}: NRRD 'space directions' needs three 3-D vectors")
        spacing = [math.hypot(*v) for v in vecs]
        axes = np.array([[c / n for c in v] for v, n in zip(vecs, spacing)])
    origin = [0.0, 0.0, 0.0]
    if "spaceorigin" in fields:
        origin = [0.0 if math.isnan(float(c)) else float(c)
                  for c in fields["spaceorigin"].strip("() ").split(",")[:3]]
    return Volume(data, spacing, origin, axes)


def nearest_orthogonal(axes):
    """bravais's volume frame (src/volume/frame.rs): the axis vectors scaled to unit length, then
    the nearest orthogonal matrix, the polar factor U*Vt of their SVD (the same matrix as
    bravais's Newton iteration; a reflection stays a reflection). Rows are the axes."""
    unit = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    u, _, vt = np.linalg.svd(unit)
    return u @ vt


def value_range(data, normalize: str):
    if normalize == "type":
        if not np.issubdtype(data.dtype, np.integer):
            raise SceneError("volume.normalize = 'type' needs an integer volume")
        info = np.iinfo(data.dtype)
        return float(info.min), float(info.max)
    return float(data.min()), float(data.max())


def orbit_view(sc: dict, center, radius: float):
    """bravais's camera (src/render/camera.rs) in world space about the box centre `center`:
    eye, focal point, up, and the ortho half-height."""
    az, el, roll = (math.radians(sc[k]) for k in ("azimuth", "elevation", "roll"))
    w = [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]
    fwd = [-x for x in w]
    right0 = [-math.sin(az), math.cos(az), 0.0]
    up0 = [right0[1] * fwd[2] - right0[2] * fwd[1],
           right0[2] * fwd[0] - right0[0] * fwd[2],
           right0[0] * fwd[1] - right0[1] * fwd[0]]
    up = [u * math.cos(roll) - r * math.sin(roll) for u, r in zip(up0, right0)]
    dist = sc["distance"] * radius
    eye = [ci + wi * dist for ci, wi in zip(center, w)]
    half_height = dist * math.tan(math.radians(sc["fov"]) / 2)
    return eye, list(center), up, half_height


# ---------------------------------------------------------------------------------------------
# VTK


class VtkScene:
    def __init__(self, sc: dict, threads: int):
        import vtk
        from vtkmodules.util.numpy_support import numpy_to_vtk

        self.vtk = vtk
        vol = load_volume(sc["volume"])
        data, spacing, origin = vol.data, vol.spacing, vol.origin
        dims = data.shape
        # The box in the volume's frame, and the frame (columns: world vectors of the axes).
        lo = np.array(origin)
        hi = lo + np.array(spacing) * (np.array(dims) - 1)
        frame = nearest_orthogonal(vol.axes).T
        h_cc = (spacing[0] * spacing[1] * spacing[2]) ** (1.0 / 3.0)
        vmin, vmax = value_range(data, sc["normalize"])

        image = vtk.vtkImageData()
        image.SetDimensions(*dims)
        image.SetSpacing(*spacing)
        image.SetOrigin(*origin)
        # x fastest, as stored: Fortran order of the [x, y, z] array. VTK copies the bytes as
        # they are, so big-endian samples (tooth.raw) are swapped to the machine's order first.
        flat = np.ascontiguousarray(data.ravel(order="F"), dtype=data.dtype.newbyteorder("="))
        arr = numpy_to_vtk(flat, deep=True)
        arr.SetName("scalars")
        image.GetPointData().SetScalars(arr)
        self._keep = image

        def raw(v):
            if sc["values"] == "raw":
                return v
            return vmin + v * (vmax - vmin)

        ctf = vtk.vtkColorTransferFunction()
        ctf.SetColorSpaceToRGB()
        ctf.ClampingOn()
        otf = vtk.vtkPiecewiseFunction()
        otf.ClampingOn()
        prev = None
        for p in sc["points"]:
            x = raw(p[0])
            # AddRGBPoint/AddPoint at an existing x replace it; bravais's step (two points at one
            # value, the later wins) becomes a step just above that value.
            if prev is not None and x <= prev:
                x = prev + 1e-6 * max(1.0, abs(vmax - vmin))
            ctf.AddRGBPoint(x, p[1], p[2], p[3])
            otf.AddPoint(x, p[4])
            prev = x

        prop = vtk.vtkVolumeProperty()
        prop.SetColor(ctf)
        prop.SetScalarOpacity(otf)
        unit = sc["opacity_unit"] if sc["opacity_unit"] is not None else h_cc
        prop.SetScalarOpacityUnitDistance(float(unit))
        if sc["filter"] == "trilinear":
            prop.SetInterpolationTypeToLinear()
        else:
            prop.SetInterpolationTypeToNearest()
        if sc["shading"]:
            prop.ShadeOn()
            prop.SetAmbient(sc["ambient"])
            prop.SetDiffuse(sc["diffuse"])
            prop.SetSpecular(sc["specular"])
            prop.SetSpecularPower(sc["shininess"])
        else:
            prop.ShadeOff()

        mapper = vtk.vtkFixedPointVolumeRayCastMapper()
        mapper.SetInputData(image)
        mapper.SetNumberOfThreads(threads)
        mapper.SetBlendModeToComposite()
        mapper.SetSampleDistance(sc["step"] * h_cc)
        mapper.SetAutoAdjustSampleDistances(0)
        mapper.SetLockSampleDistanceToInputSpacing(0)
        mapper.SetImageSampleDistance(1.0)
        # No other geometry in either scene: skip reading the depth buffer back every frame.
        mapper.IntermixIntersectingGeometryOff()
        self.mapper = mapper

        volume = vtk.vtkVolume()
        volume.SetMapper(mapper)
        volume.SetProperty(prop)
        # bravais's placement: box point p (volume frame) -> world frame*p. The fixed-point
        # mapper ignores vtkImageData's direction matrix but honours the prop's matrix, and
        # shades in the volume's coordinates with the headlight carried along by it.
        placement = vtk.vtkMatrix4x4()
        for r in range(3):
            for c in range(3):
                placement.SetElement(r, c, float(frame[r, c]))
        volume.SetUserMatrix(placement)

        ren = vtk.vtkRenderer()
        ren.SetBackground(*sc["background"])
        ren.AddVolume(volume)
        ren.AutomaticLightCreationOff()
        ren.RemoveAllLights()
        ren.TwoSidedLightingOn()
        light = vtk.vtkLight()
        light.SetLightTypeToHeadlight()
        light.SetIntensity(1.0)
        # vtkLight's ambient colour defaults to black, which would drop the k_a term.
        light.SetAmbientColor(1.0, 1.0, 1.0)
        light.SetDiffuseColor(1.0, 1.0, 1.0)
        light.SetSpecularColor(1.0, 1.0, 1.0)
        ren.AddLight(light)

        center = frame @ ((lo + hi) / 2)
        radius = 0.5 * float(np.linalg.norm(hi - lo))
        eye, focal, up, half_height = orbit_view(sc, center.tolist(), radius)
        cam = vtk.vtkCamera()
        cam.SetPosition(*eye)
        cam.SetFocalPoint(*focal)
        cam.SetViewUp(*up)
        cam.SetViewAngle(sc["fov"])  # vertical (UseHorizontalViewAngle is off)
        if sc["projection"] in ("orthographic", "ortho"):
            cam.ParallelProjectionOn()
            cam.SetParallelScale(half_height)
        ren.SetActiveCamera(cam)
        ren.ResetCameraClippingRange(volume.GetBounds())

        win = vtk.vtkRenderWindow()
        win.SetOffScreenRendering(1)
        win.SetMultiSamples(0)
        win.SetSize(*sc["size"])
        win.AddRenderer(ren)
        self.win = win
        self.backend = win.GetClassName()
        self.frame = frame

    def render_ms(self) -> tuple[float, float]:
        """One renWin.Render(): wall milliseconds, and the mapper's own TimeToDraw in ms."""
        t = time.perf_counter()
        self.win.Render()
        wall = (time.perf_counter() - t) * 1e3
        return wall, float(self.mapper.GetTimeToDraw()) * 1e3

    def grab(self):
        """The window as RGB8, top row first, (H, W, 3)."""
        from vtkmodules.util.numpy_support import vtk_to_numpy

        w2i = self.vtk.vtkWindowToImageFilter()
        w2i.SetInput(self.win)
        w2i.SetInputBufferTypeToRGB()
        w2i.ReadFrontBufferOff()
        w2i.Update()
        img = w2i.GetOutput()
        w, h, _ = img.GetDimensions()
        px = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)[:, :, :3]
        return np.flipud(px).copy()  # VTK images start at the bottom row

    def close(self) -> None:
        """Releases the window's GL context before the next scene opens its own."""
        self.win.Finalize()


# ---------------------------------------------------------------------------------------------
# PNG in and out (through VTK, already a dependency), colour spaces, PSNR


def write_png(path: Path, rgb) -> None:
    import vtk
    from vtkmodules.util.numpy_support import numpy_to_vtk

    h, w, _ = rgb.shape
    img = vtk.vtkImageData()
    img.SetDimensions(w, h, 1)
    arr = numpy_to_vtk(np.ascontiguousarray(np.flipud(rgb)).reshape(-1, 3), deep=True,
                       array_type=vtk.VTK_UNSIGNED_CHAR)
    img.GetPointData().SetScalars(arr)
    wr = vtk.vtkPNGWriter()
    wr.SetFileName(str(path))
    wr.SetInputData(img)
    wr.Write()


def read_png(path: Path):
    import vtk
    from vtkmodules.util.numpy_support import vtk_to_numpy

    rd = vtk.vtkPNGReader()
    if not rd.CanReadFile(str(path)):
        raise RuntimeError(f"{path}: not a PNG VTK can read")
    rd.SetFileName(str(path))
    rd.Update()
    img = rd.GetOutput()
    w, h, _ = img.GetDimensions()
    px = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)[:, :, :3]
    return np.flipud(px).copy()


def srgb_to_linear8(s8):
    s = s8.astype(np.float64) / 255.0
    lin = np.where(s <= 0.04045, s / 12.92, ((s + 0.055) / 1.055) ** 2.4)
    return np.clip(np.rint(255.0 * lin), 0, 255).astype(np.uint8)


def linear_to_srgb8(l8):
    lin = l8.astype(np.float64) / 255.0
    s = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)
    return np.clip(np.rint(255.0 * s), 0, 255).astype(np.uint8)


def psnr(a, b, mask=None) -> float:
    d = a.astype(np.float64) - b.astype(np.float64)
    if mask is not None:
        d = d[mask]
    if d.size == 0:
        return float("nan")
    mse = float(np.mean(d * d))
    return float("inf") if mse == 0 else 10.0 * math.log10(255.0 ** 2 / mse)


def compare(bravais_lin8, vtk_lin8, bg_lin8):
    """PSNR over all pixels and over the pixels where either image is not the background."""
    fg = np.any(bravais_lin8 != bg_lin8, axis=2) | np.any(vtk_lin8 != bg_lin8, axis=2)
    return psnr(bravais_lin8, vtk_lin8), psnr(bravais_lin8, vtk_lin8, fg), int(fg.sum())


# ---------------------------------------------------------------------------------------------


def run_bravais(exe: Path, scene: Path, threads: int, out: Path, frames: int = 1) -> dict:
    """One `bravais render --json`; with `frames` > 1 it renders that many frames in its process
    and reports the fastest as `ms` (`render --runs`), warm as VTK's repeated renders of one
    window and the probe's best of 3 are."""
    cmd = [str(exe), "render", str(scene), "--threads", str(threads), "--runs", str(frames),
           "--json", "-o", str(out)]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"vtk_peer: bravais failed (exit {p.returncode}): {' '.join(cmd)}\n"
                 f"{p.stderr.strip()}")
    return json.loads(p.stdout)


def machine() -> dict:
    model = platform.processor() or "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": model, "nproc": os.cpu_count(), "system": platform.platform()}


ENGINE_PROBE = REPO.parent / "shared/probes/engine-dvr"


class Probe:
    """The straight-loop engine-dvr probe (../shared/probes/engine-dvr/lean.c), built once with
    gcc: the same frame as assets/scenes/engine-dvr.toml written as one AVX2 loop, timed beside
    VTK and bravais so that the three frames of a round see the same machine. None of it runs
    without gcc, the probe or the engine volume (`Probe.build` returns None)."""

    def __init__(self, work: Path):
        self.work = work

    @staticmethod
    def build(scene_path: Path) -> "Probe | None":
        if scene_path.resolve() != DEFAULT_SCENE.resolve():
            return None  # the probe renders the engine frame only
        src, vol = ENGINE_PROBE / "lean.c", REPO.parent / "shared/data/engine/engine.nii.gz"
        if not (src.exists() and vol.exists() and shutil.which("gcc")):
            return None
        import tempfile
        work = Path(tempfile.mkdtemp(prefix="vtk_peer_probe_"))
        b = gzip.open(vol).read()
        off = int(struct.unpack("<f", b[108:112])[0])
        (work / "engine.raw").write_bytes(b[off:off + 256 * 256 * 128])
        subprocess.run(["gcc", "-O3", "-march=x86-64-v3", "-fopenmp", "-o", str(work / "lean"),
                        str(src), "-lm"], check=True)
        return Probe(work)

    def frame_ms(self, threads: int) -> float:
        """One run of the probe: its best of 3 frames with 4³ occupancy (bravais's level)."""
        env = {**os.environ, "OMP_NUM_THREADS": str(threads), "ENGINE_RAW": "engine.raw",
               "OUT_PPM": "lean.ppm"}
        text = subprocess.run([str(self.work / "lean")], cwd=self.work, env=env, check=True,
                              capture_output=True, text=True).stdout
        m = re.search(r"^fine occupancy 4\^3 exact: frame ([0-9.]+) ms", text, re.M)
        if not m:
            sys.exit(f"vtk_peer: the probe printed no 4^3 frame:\n{text}")
        return float(m.group(1))

    def close(self) -> None:
        shutil.rmtree(self.work, ignore_errors=True)


def compare_scene(scene_path: Path, sc: dict, exe: Path, runs: int, threads: int,
                  out: Path) -> dict:
    """Times one scene on both sides, interleaved, writes the images to `out` and returns the
    scene's part of the JSON result."""
    out.mkdir(parents=True, exist_ok=True)
    bravais_png = out / "bravais.png"
    try:
        vs = VtkScene(sc, threads)
    except SceneError as e:
        sys.exit(f"vtk_peer: {e}")

    # Warm-up, both sides: VTK's first render also estimates and encodes the gradients and builds
    # its tables (reported as vtk_first_ms); bravais's run warms the file cache.
    first_wall, _ = vs.render_ms()
    warm = run_bravais(exe, scene_path, threads, bravais_png)

    probe = Probe.build(scene_path)
    vtk_wall, vtk_draw, bravais_ms, probe_ms = [], [], [], []
    for _ in range(runs):  # interleaved, so all see the same machine load
        wall, draw = vs.render_ms()
        vtk_wall.append(wall)
        vtk_draw.append(draw)
        bravais_ms.append(float(run_bravais(exe, scene_path, threads, bravais_png, 3)["ms"]))
        if probe:
            probe_ms.append(probe.frame_ms(threads))
    if probe:
        probe.close()

    vtk_lin8 = vs.grab()
    vs.close()
    h, w, _ = vtk_lin8.shape
    if [w, h] != sc["size"]:
        sys.exit(f"vtk_peer: VTK produced {w}x{h}, expected {sc['size'][0]}x{sc['size'][1]}")
    bravais_srgb8 = read_png(bravais_png)
    if bravais_srgb8.shape != vtk_lin8.shape:
        sys.exit(f"vtk_peer: bravais image is {bravais_srgb8.shape}, VTK's {vtk_lin8.shape}")

    bg = np.array(sc["background"], dtype=np.float64)
    bg_lin8 = np.clip(np.rint(255.0 * bg), 0, 255).astype(np.uint8)
    bravais_lin8 = srgb_to_linear8(bravais_srgb8)
    vtk_srgb8 = linear_to_srgb8(vtk_lin8)
    p_all, p_fg, n_fg = compare(bravais_lin8, vtk_lin8, bg_lin8)
    p_srgb = psnr(bravais_srgb8, vtk_srgb8)

    write_png(out / "vtk.png", vtk_lin8)             # what VTK wrote: linear 8-bit
    write_png(out / "vtk_srgb.png", vtk_srgb8)       # VTK, sRGB-encoded, to view beside bravais
    write_png(out / "bravais_linear.png", bravais_lin8)  # bravais in VTK's space
    diff = np.abs(bravais_lin8.astype(np.int16) - vtk_lin8.astype(np.int16))
    write_png(out / "diff_x4.png", np.clip(diff * 4, 0, 255).astype(np.uint8))
    write_png(out / "side_by_side.png", np.concatenate([bravais_srgb8, vtk_srgb8], axis=1))

    vtk_ms = statistics.median(vtk_wall)
    br_ms = statistics.median(bravais_ms)
    return {
        "scene": str(scene_path),
        "vtk_ms": round(vtk_ms, 2),
        "bravais_ms": round(br_ms, 2),
        "ratio": round(vtk_ms / br_ms, 3),
        "psnr_db": round(p_all, 2),
        "psnr_foreground_db": round(p_fg, 2),
        "psnr_srgb_db": round(p_srgb, 2),
        "foreground_pixels": n_fg,
        "size": f"{w}x{h}",
        "frame": [[round(float(v), 6) for v in row] for row in vs.frame],
        "vtk_first_ms": round(first_wall, 2),
        "vtk_mapper_ms": round(statistics.median(vtk_draw), 2),
        "vtk_ms_all": [round(x, 2) for x in vtk_wall],
        "bravais_ms_all": [round(x, 2) for x in bravais_ms],
        "bravais_samples": warm.get("samples"),
        # the straight-loop probe of the same frame (engine-dvr only, where gcc is present)
        "probe_ms": round(statistics.median(probe_ms), 2) if probe_ms else None,
        "bravais_over_probe": round(br_ms / statistics.median(probe_ms), 3) if probe_ms else None,
        "probe_ms_all": [round(x, 2) for x in probe_ms],
        "out": str(out),
    }


def print_table(results: list[dict]) -> None:
    """The scenes' main numbers, for a reader, on stderr (stdout holds the JSON)."""
    rows = [("scene", "vtk ms", "bravais ms", "vtk/bravais", "PSNR dB", "fg PSNR dB",
             "probe ms", "bravais/probe")]
    rows += [(Path(r["scene"]).name, f"{r['vtk_ms']:.1f}", f"{r['bravais_ms']:.1f}",
              f"{r['ratio']:.3f}", f"{r['psnr_db']:.2f}", f"{r['psnr_foreground_db']:.2f}",
              f"{r['probe_ms']:.1f}" if r["probe_ms"] else "-",
              f"{r['bravais_over_probe']:.3f}" if r["bravais_over_probe"] else "-")
             for r in results]
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    for row in rows:
        print("  ".join([row[0].ljust(widths[0])] +
                        [c.rjust(wd) for c, wd in zip(row[1:], widths[1:])]), file=sys.stderr)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", type=Path, action="append",
                    help="a bravais DVR scene; repeat for several (default: engine-dvr.toml)")
    ap.add_argument("--all", action="store_true",
                    help="engine-dvr.toml and every scene in benches/peers/scenes/")
    ap.add_argument("--bravais", type=Path, default=REPO / "target/release/bravais")
    ap.add_argument("--runs", type=int, default=5, help="timed renders per side (median)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("/tmp/vtk_peer"),
                    help="output folder (with several scenes: one subfolder per scene)")
    args = ap.parse_args()
    if args.runs < 1 or args.threads < 1:
        ap.error("--runs and --threads must be at least 1")
    if args.all and args.scene:
        ap.error("--all and --scene exclude each other")
    if args.all:
        paths = [DEFAULT_SCENE, *sorted(PEER_SCENES.glob("*.toml"))]
    else:
        paths = args.scene or [DEFAULT_SCENE]
    paths = [p.resolve() for p in paths]
    stems = [p.stem for p in paths]
    if len(set(stems)) != len(stems):
        ap.error(f"two scenes share a file name (their output folders would collide): {stems}")
    exe = args.bravais if args.bravais.exists() else shutil.which(str(args.bravais))
    if not exe or not Path(exe).exists():
        sys.exit(f"vtk_peer: no bravais binary at {args.bravais} (cargo build --release)")
    exe = Path(exe)
    try:
        scenes = [load_scene(p) for p in paths]
    except (SceneError, OSError, tomllib.TOMLDecodeError) as e:
        sys.exit(f"vtk_peer: {e}")

    backend = pick_offscreen_backend()
    import vtk

    vtk.vtkMultiThreader.SetGlobalMaximumNumberOfThreads(args.threads)
    vtk.vtkMultiThreader.SetGlobalDefaultNumberOfThreads(args.threads)
    single = len(paths) == 1
    results = [compare_scene(p, sc, exe, args.runs, args.threads,
                             args.out if single else args.out / p.stem)
               for p, sc in zip(paths, scenes)]

    shared = {
        "psnr_space": "linear 8-bit (bravais sRGB decoded with the exact EOTF, rounded)",
        "threads": args.threads,
        "runs": args.runs,
        "vtk_version": vtk.vtkVersion.GetVTKVersion(),
        "vtk_window": backend,
        "machine": machine(),
    }
    print_table(results)
    if single:
        print(json.dumps({**results[0], **shared}))
    else:
        print(json.dumps({"scenes": results, **shared, "out": str(args.out)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
