#!/usr/bin/env python3
"""bravais against a real peer: VTK's vtkFixedPointVolumeRayCastMapper, side by side.

Reads one bravais DVR scene (TOML), sets up the same render in VTK (same volume, geometry,
camera, transfer function, opacity unit, sample distance, Blinn-Phong headlight, background,
image size, thread count), times both renderers interleaved in one run, writes both images and
prints one JSON object with the timings and the PSNR between the two pictures.

    python3 benches/peers/vtk_peer.py [--scene assets/scenes/engine-dvr.toml] [--runs 5]
                                      [--bravais target/release/bravais] [--out /tmp/vtk_peer]

Needs: Python >= 3.11 (tomllib), `pip install vtk numpy nibabel`, and an off-screen OpenGL for
VTK's window (the fixed-point mapper casts rays on the CPU, but VTK still draws its image through
an OpenGL window): on Debian `apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri` (EGL,
surfaceless Mesa), or `libosmesa6` (OSMesa). See benches/peers/README.md.

Conventions matched (see src/render/camera.rs, integrate.rs, shade.rs, film.rs, scene.rs):
  * volume: x fastest, axis-aligned; spacing = pixdim[1..3]; origin = qform offset when
    qform_code > 0, else sform translation when sform_code > 0, else 0. The box is the coset-0
    box [origin, origin + spacing*(dims-1)], which is also VTK's image-data bounds.
  * values: bravais normalises by the data's min..max ("data") or the type's range ("type");
    transfer values in "normalized" units are mapped back to raw with that mapping, "raw" ones
    are used as they are.
  * opacity: a bravais alpha is the opacity of a slab `opacity_unit` thick (default h_cc, the
    CC-equivalent spacing) -> VTK SetScalarOpacityUnitDistance(opacity_unit).
  * step: step * h_cc world units -> VTK SetSampleDistance, no automatic adjustment,
    ImageSampleDistance 1 (one ray per pixel).
  * camera: eye = c + D*R*(cos el cos az, cos el sin az, sin el), R = half the box diagonal,
    focal point = box centre, view up = bravais's `up` (z for roll 0), vertical view angle = fov;
    orthographic: parallel scale = D*R*tan(fov/2).
  * shading: Blinn-Phong, one headlight of intensity 1 with white ambient/diffuse/specular
    colour, two-sided, the scene's ambient/diffuse/specular/shininess.
  * colour: bravais writes sRGB-encoded 8-bit PNGs, VTK writes its linear values straight to
    8 bit. The PSNR is computed in VTK's space: bravais's sRGB codes are decoded with the exact
    sRGB EOTF and quantised to 8-bit linear, round(255*l). (psnr_srgb_db: the other way round.)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    sys.exit("vtk_peer: needs Python >= 3.11 (tomllib)")

try:
    import numpy as np
except ModuleNotFoundError:
    sys.exit("vtk_peer: numpy is missing (pip install numpy)")

REPO = Path(__file__).resolve().parents[2]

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

PROBE = r"""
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
            p = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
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


def load_volume(path: Path):
    """The volume as bravais reads it: (array [x, y, z], spacing, origin)."""
    name = path.name.lower()
    if not (name.endswith(".nii") or name.endswith(".nii.gz")):
        raise SceneError(f"{path}: the peer reads NIfTI-1 (.nii, .nii.gz) only")
    try:
        import nibabel as nib
    except ModuleNotFoundError:
        sys.exit("vtk_peer: nibabel is missing (pip install nibabel)")
    img = nib.load(str(path))
    hdr = img.header
    data = np.asanyarray(img.dataobj)  # applies scl_slope/scl_inter like bravais
    if data.ndim != 3:
        raise SceneError(f"{path}: expected a 3-D volume, got shape {data.shape}")
    spacing = [float(x) for x in hdr["pixdim"][1:4]]
    if int(hdr["qform_code"]) > 0:
        origin = [float(hdr["qoffset_x"]), float(hdr["qoffset_y"]), float(hdr["qoffset_z"])]
    elif int(hdr["sform_code"]) > 0:
        origin = [float(hdr["srow_x"][3]), float(hdr["srow_y"][3]), float(hdr["srow_z"][3])]
    else:
        origin = [0.0, 0.0, 0.0]
    return data, spacing, origin


def value_range(data, normalize: str):
    if normalize == "type":
        if not np.issubdtype(data.dtype, np.integer):
            raise SceneError("volume.normalize = 'type' needs an integer volume")
        info = np.iinfo(data.dtype)
        return float(info.min), float(info.max)
    return float(data.min()), float(data.max())


def orbit_view(sc: dict, lo, hi):
    """bravais's camera (src/render/camera.rs): eye, focal point, up, and the ortho half-height."""
    c = [(a + b) / 2 for a, b in zip(lo, hi)]
    radius = 0.5 * math.dist(lo, hi)
    az, el, roll = (math.radians(sc[k]) for k in ("azimuth", "elevation", "roll"))
    w = [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]
    fwd = [-x for x in w]
    right0 = [-math.sin(az), math.cos(az), 0.0]
    up0 = [right0[1] * fwd[2] - right0[2] * fwd[1],
           right0[2] * fwd[0] - right0[0] * fwd[2],
           right0[0] * fwd[1] - right0[1] * fwd[0]]
    up = [u * math.cos(roll) - r * math.sin(roll) for u, r in zip(up0, right0)]
    dist = sc["distance"] * radius
    eye = [ci + wi * dist for ci, wi in zip(c, w)]
    half_height = dist * math.tan(math.radians(sc["fov"]) / 2)
    return eye, c, up, half_height


# ---------------------------------------------------------------------------------------------
# VTK


class VtkScene:
    def __init__(self, sc: dict, threads: int):
        import vtk
        from vtkmodules.util.numpy_support import numpy_to_vtk

        self.vtk = vtk
        data, spacing, origin = load_volume(sc["volume"])
        dims = data.shape
        lo = origin
        hi = [o + s * (n - 1) for o, s, n in zip(origin, spacing, dims)]
        h_cc = (spacing[0] * spacing[1] * spacing[2]) ** (1.0 / 3.0)
        vmin, vmax = value_range(data, sc["normalize"])

        image = vtk.vtkImageData()
        image.SetDimensions(*dims)
        image.SetSpacing(*spacing)
        image.SetOrigin(*origin)
        # x fastest, as stored: Fortran order of the [x, y, z] array.
        flat = np.ascontiguousarray(data.ravel(order="F"))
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

        vtk.vtkMultiThreader.SetGlobalMaximumNumberOfThreads(threads)
        vtk.vtkMultiThreader.SetGlobalDefaultNumberOfThreads(threads)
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

        eye, focal, up, half_height = orbit_view(sc, lo, hi)
        cam = vtk.vtkCamera()
        cam.SetPosition(*eye)
        cam.SetFocalPoint(*focal)
        cam.SetViewUp(*up)
        cam.SetViewAngle(sc["fov"])  # vertical (UseHorizontalViewAngle is off)
        if sc["projection"] in ("orthographic", "ortho"):
            cam.ParallelProjectionOn()
            cam.SetParallelScale(half_height)
        ren.SetActiveCamera(cam)
        ren.ResetCameraClippingRange(*[v for pair in zip(lo, hi) for v in pair])

        win = vtk.vtkRenderWindow()
        win.SetOffScreenRendering(1)
        win.SetMultiSamples(0)
        win.SetSize(*sc["size"])
        win.AddRenderer(ren)
        self.win = win
        self.ren = ren
        self.backend = win.GetClassName()
        self.dims = list(dims)
        self.bounds = (lo, hi)
        self.value_range = (vmin, vmax)
        self.camera = {"eye": eye, "focal": focal, "up": up}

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


def run_bravais(exe: Path, scene: Path, threads: int, out: Path) -> dict:
    cmd = [str(exe), "render", str(scene), "--threads", str(threads), "--json", "-o", str(out)]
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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", type=Path, default=REPO / "assets/scenes/engine-dvr.toml")
    ap.add_argument("--bravais", type=Path, default=REPO / "target/release/bravais")
    ap.add_argument("--runs", type=int, default=5, help="timed renders per side (median)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("/tmp/vtk_peer"))
    args = ap.parse_args()
    if args.runs < 1 or args.threads < 1:
        ap.error("--runs and --threads must be at least 1")
    exe = args.bravais if args.bravais.exists() else shutil.which(str(args.bravais))
    if not exe or not Path(exe).exists():
        sys.exit(f"vtk_peer: no bravais binary at {args.bravais} (cargo build --release)")
    exe = Path(exe)
    scene_path = args.scene.resolve()
    try:
        sc = load_scene(scene_path)
    except (SceneError, OSError, tomllib.TOMLDecodeError) as e:
        sys.exit(f"vtk_peer: {e}")

    backend = pick_offscreen_backend()
    import vtk

    args.out.mkdir(parents=True, exist_ok=True)
    bravais_png = args.out / "bravais.png"
    try:
        vs = VtkScene(sc, args.threads)
    except SceneError as e:
        sys.exit(f"vtk_peer: {e}")

    # Warm-up, both sides: VTK's first render also estimates and encodes the gradients and builds
    # its tables (reported as vtk_first_ms); bravais's run warms the file cache.
    first_wall, _ = vs.render_ms()
    warm = run_bravais(exe, scene_path, args.threads, bravais_png)

    vtk_wall, vtk_draw, bravais_ms = [], [], []
    for _ in range(args.runs):  # interleaved, so both see the same machine load
        wall, draw = vs.render_ms()
        vtk_wall.append(wall)
        vtk_draw.append(draw)
        bravais_ms.append(float(run_bravais(exe, scene_path, args.threads, bravais_png)["ms"]))

    vtk_lin8 = vs.grab()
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

    write_png(args.out / "vtk.png", vtk_lin8)             # what VTK wrote: linear 8-bit
    write_png(args.out / "vtk_srgb.png", vtk_srgb8)       # VTK, sRGB-encoded, to view beside bravais
    write_png(args.out / "bravais_linear.png", bravais_lin8)  # bravais in VTK's space
    diff = np.abs(bravais_lin8.astype(np.int16) - vtk_lin8.astype(np.int16))
    write_png(args.out / "diff_x4.png", np.clip(diff * 4, 0, 255).astype(np.uint8))
    write_png(args.out / "side_by_side.png", np.concatenate([bravais_srgb8, vtk_srgb8], axis=1))

    vtk_ms = statistics.median(vtk_wall)
    br_ms = statistics.median(bravais_ms)
    result = {
        "vtk_ms": round(vtk_ms, 2),
        "bravais_ms": round(br_ms, 2),
        "ratio": round(vtk_ms / br_ms, 3),
        "psnr_db": round(p_all, 2),
        "psnr_foreground_db": round(p_fg, 2),
        "psnr_space": "linear 8-bit (bravais sRGB decoded with the exact EOTF, rounded)",
        "psnr_srgb_db": round(p_srgb, 2),
        "foreground_pixels": n_fg,
        "threads": args.threads,
        "size": f"{w}x{h}",
        "runs": args.runs,
        "vtk_version": vtk.vtkVersion.GetVTKVersion(),
        "vtk_window": backend,
        "vtk_first_ms": round(first_wall, 2),
        "vtk_mapper_ms": round(statistics.median(vtk_draw), 2),
        "vtk_ms_all": [round(x, 2) for x in vtk_wall],
        "bravais_ms_all": [round(x, 2) for x in bravais_ms],
        "bravais_samples": warm.get("samples"),
        "scene": str(scene_path),
        "out": str(args.out),
        "machine": machine(),
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
