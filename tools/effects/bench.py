#!/usr/bin/env python3
"""What each effect costs on the engine and tooth scenes (BENCHMARKS.md section 10).

For each base scene (assets/scenes/engine-dvr.toml, tooth-dvr.toml) and each effect, writes the
base scene with the effect's table appended to a temporary file, runs
`bravais profile --json --runs N` on it (the profiler prices every effect the scene calls for by
removing them in turn, on 1 thread) and prints one Markdown row: the frame on 1 thread, what the
effect adds (ms, share, samples), its work and, for shadows and occlusion, the one-time build of
the light volume. The exact-reference rows (method "rays") are one timed 2-thread `render --json`
frame each, not profiled (a profile renders some 20 frames). For shadows and occlusion it also
renders the scene with method "volume" and
with method "rays" (the exact reference) and prints how far the volume's image is from the
reference (`bravais compare --json`: RMSE and largest difference, in 1/255).

With --sweep it prints instead how the light volumes' error against the rays falls with their
resolution, and what each resolution costs: for each scene, shadows and occlusion, the exact
reference (method "rays") is rendered once, then the volume at 32, 64, 128 and 256 nodes along
the longest side, each a 2-thread `render --json` (the build time and size of the volume, the
frame after it) compared with the reference.

Usage: python3 tools/effects/bench.py [--runs 5] [--size 512x512] [--sweep]
Run from the repository root after `cargo build --release`; needs ../shared/data.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

BIN = "target/release/bravais"
SCENES = "assets/scenes"

LIGHT = """
[[lights]]
type = "directional"
direction = [-0.5, -0.6, -0.6]
intensity = 1.1
"""
EFFECTS = {
    "clipping (plane)": "\n[clip]\nplanes = [{ normal = [-1.0, -1.0, 0.0], point = [10.0, 10.0, 0.0] }]\n",
    "lights (1 directional)": LIGHT,
    "shadows (volume 64)": LIGHT + "\n[shadows]\nmethod = \"volume\"\nresolution = 64\n",
    "shadows (rays)": LIGHT + "\n[shadows]\nmethod = \"rays\"\n",
    "occlusion (volume 64, 16 dirs)": "\n[occlusion]\nmethod = \"volume\"\nresolution = 64\n",
    "occlusion (rays, 16 dirs)": "\n[occlusion]\nmethod = \"rays\"\n",
    "2D transfer function (ramp)": None,  # goes into [transfer]
}
RAMP = "gradient = [0.0, 0.05]\n"


def scene_text(base, effect):
    text = open(os.path.join(SCENES, base)).read()
    # the scene's relative volume path must still resolve from the temporary file
    text = text.replace('path = "../../../shared', 'path = "' + os.path.abspath("../shared"))
    body = EFFECTS[effect]
    if body is None:
        return text.replace("[transfer]\n", "[transfer]\n" + RAMP, 1)
    if effect.startswith("clipping") and "tooth" in base:
        body = body.replace("[10.0, 10.0, 0.0]", "[50.0, 45.0, 0.0]")
    return text + body


def run(args):
    out = subprocess.run([BIN] + args, capture_output=True, text=True)
    if out.returncode not in (0, 1):
        sys.exit(f"bravais {' '.join(args)}: {out.stderr}")
    return out.stdout


def sweep(a, tmp):
    """The light volumes' resolution against their error and cost (see the module's text)."""
    print("| scene | effect | resolution | volume build | volume size | frame (2 threads) "
          "| RMSE vs rays (1/255) | largest difference | pixels over 2/255 |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
    path = os.path.join(tmp, "scene.toml")
    for base in ["engine-dvr.toml", "tooth-dvr.toml"]:
        for kind, key in [("shadows", "shadow_volume"), ("occlusion", "occlusion_volume")]:
            rays = next(e for e in EFFECTS if e.startswith(kind) and "rays" in e)
            vol = next(e for e in EFFECTS if e.startswith(kind) and "volume" in e)
            open(path, "w").write(scene_text(base, rays))
            ref = os.path.join(tmp, "ref.png")
            r = json.loads(run(["render", path, "--json", "--size", a.size, "-o", ref]))
            print(f"| {base.split('-')[0]} | {kind} | rays | | | {r['ms']:.0f} ms | 0 | 0 | 0 % |")
            for res in [32, 64, 128, 256]:
                text = scene_text(base, vol).replace("resolution = 64", f"resolution = {res}")
                assert f"resolution = {res}" in text, text
                open(path, "w").write(text)
                png = os.path.join(tmp, "v.png")
                r = json.loads(run(["render", path, "--json", "--size", a.size, "-o", png]))
                c = json.loads(run(["compare", png, ref, "--json"]))
                v = r[key]
                print(f"| {base.split('-')[0]} | {kind} | {res} | {v['ms']:.0f} ms | "
                      f"{v['bytes'] / 2**20:.1f} MiB | {r['ms']:.0f} ms | {c['rmse']:.2f} | "
                      f"{c['max_abs']} | {100 * c['over_tolerance']:.1f} % |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--size", default="512x512")
    ap.add_argument("--sweep", action="store_true")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp()
    if a.sweep:
        sweep(a, tmp)
        return
    print("| scene | effect | frame (1 thread) | effect adds | samples added | work | volume build |")
    print("|---|---|---:|---:|---:|---:|---:|")
    errors = []
    for base in ["engine-dvr.toml", "tooth-dvr.toml"]:
        for effect in EFFECTS:
            path = os.path.join(tmp, "scene.toml")
            open(path, "w").write(scene_text(base, effect))
            if "(rays" in effect:
                # the exact reference: one timed frame (2 threads), not profiled
                r = json.loads(run(["render", path, "--json", "--size", a.size,
                                    "-o", os.path.join(tmp, "r.png")]))
                kind = "shadow" if effect.startswith("shadows") else "ao"
                print(f"| {base.split('-')[0]} | {effect} | {r['ms']:.1f} ms (2 threads, 1 frame) | | | "
                      f"{r[kind + '_lookups']:,} lookups ({r[kind + '_samples']:,} ray samples) | |")
                continue
            p = json.loads(run(["profile", path, "--json", "--runs", str(a.runs), "--size", a.size,
                                "-o", os.path.join(tmp, "p.png")]))
            name = effect.split(" (")[0].replace("2D transfer function", "gradient-opacity")
            key = {"clipping": "clipping", "lights": "lights", "shadows": "shadows",
                   "occlusion": "ambient-occlusion", "gradient-opacity": "gradient-opacity"}[name]
            c = next(c for c in p["effect_costs"] if c["effect"] == key)
            build = f"{c['build_ms']:.0f} ms" if c.get("build_ms") is not None else ""
            work = f"{c['work']:,} {c['work_unit']}"
            if c["ray_samples"]:
                work += f" ({c['ray_samples']:,} ray samples)"
            print(f"| {base.split('-')[0]} | {effect} | {p['ms_1_thread']:.1f} ms | "
                  f"{c['ms']:+.1f} ms ({100 * c['share']:+.0f} %) | {c['samples']:+,} | {work} | {build} |")
            if "(volume" in effect:
                rays = [e for e in EFFECTS if e.startswith(effect.split(" (")[0]) and "rays" in e][0]
                ims = []
                for e in (effect, rays):
                    open(path, "w").write(scene_text(base, e))
                    png = os.path.join(tmp, f"{len(ims)}.png")
                    run(["render", path, "--size", a.size, "-o", png])
                    ims.append(png)
                r = json.loads(run(["compare", ims[0], ims[1], "--json"]))
                errors.append(f"| {base.split('-')[0]} | {effect.split(' (')[0]} | "
                              f"{r['rmse']:.2f} | {r['max_abs']} | {100 * r['over_tolerance']:.1f} % |")
    print()
    print("| scene | effect | volume vs rays: RMSE (1/255) | largest difference | pixels over 2/255 |")
    print("|---|---|---:|---:|---:|")
    print("\n".join(errors))


if __name__ == "__main__":
    main()
