#!/usr/bin/env bash
# What the adaptive step (--adaptive-step) buys and costs, per scene: the frame with the fixed
# step and with the adaptive step timed in interleaved rounds (each the fastest of `--runs 3`
# in one process, all cores), their ratio per round (median and range over the rounds), the
# samples each reconstructs, and the adaptive image's error against the fixed step's as
# `render --json` reports it (RMSE and PSNR over 8-bit sRGB, largest channel difference).
#
#   N=9 benches/adaptive_step.sh [SCENE ...]   (default: the engine and tooth DVR scenes, and
#                                              Marschner–Lobb on BCC)
#
# The ratio is the measurement: the VM's phases move both frames of a round alike.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/bravais}
N=${N:-9}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
scenes=("$@")
if [ ${#scenes[@]} -eq 0 ]; then
  # Marschner–Lobb on BCC (2 M samples) with the default DVR ramp, shaded, 512×512.
  printf '[volume]\nsignal = "ml"\nlattice = "bcc"\n[render]\nmode = "dvr"\nsize = [512, 512]\n[lighting]\nshading = "phong"\n' \
    > "$tmp/ml-bcc-dvr.toml"
  scenes=(assets/scenes/engine-dvr.toml assets/scenes/tooth-dvr.toml "$tmp/ml-bcc-dvr.toml")
fi
printf '%-24s %10s %10s %18s %12s %12s %8s %8s %5s\n' scene fixed_ms adaptive_ms "ratio (range)" \
  fixed_samp adapt_samp rmse psnr max
for sc in "${scenes[@]}"; do
  [ -f "$sc" ] || { echo "$sc: absent, skipped"; continue; }
  : > "$tmp/rounds"
  for ((r = 0; r < N; r++)); do
    f=$("$BIN" render "$sc" --runs 3 -o "$tmp/f.png" --json)
    a=$("$BIN" render "$sc" --runs 3 --adaptive-step -o "$tmp/a.png" --json)
    python3 - "$f" "$a" >> "$tmp/rounds" <<'PY'
import json, sys
f, a = json.loads(sys.argv[1]), json.loads(sys.argv[2])
e = a["adaptive_step"]["error"]
print(f["ms"], a["ms"], f["samples"], a["samples"], e["rmse"], e["psnr_db"] or "inf", e["max_abs"])
PY
  done
  python3 - "$sc" "$tmp/rounds" <<'PY'
import statistics as st, sys
rows = [l.split() for l in open(sys.argv[2])]
fx = [float(r[0]) for r in rows]; ad = [float(r[1]) for r in rows]
q = sorted(a / f for f, a in zip(fx, ad))
r = rows[-1]
print(f"{sys.argv[1].split('/')[-1]:<24} {st.median(fx):10.1f} {st.median(ad):10.1f} "
      f"{st.median(q):6.3f} ({q[0]:.3f}–{q[-1]:.3f}) {int(r[2]):12d} {int(r[3]):12d} "
      f"{float(r[4]):8.3f} {float(r[5]):8.1f} {r[6]:>5}")
PY
done
