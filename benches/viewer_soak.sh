#!/usr/bin/env bash
# Viewer soak (docs/STABILITY.md "Long sessions"): `bravais view` on a 4D scene with a light,
# shadows, occlusion and a clip plane, playing its frames, while filters, presets, modes,
# effects, the window and the camera cycle (about 20 keys every 4 s); the viewer's resident
# memory (VmRSS) is sampled every 30 s. Needs tmux and python3 with numpy.
#
#   benches/viewer_soak.sh [SECONDS (default 3600)] [BIN (default target/release/bravais)]
#
# Prints "seconds RSS_KiB" lines; the last one is taken as the viewer quits.
set -euo pipefail
secs=${1:-3600}
bin=$(realpath "${2:-target/release/bravais}")
dir=$(mktemp -d)
trap 'tmux kill-session -t "$s" 2>/dev/null || true; rm -rf "$dir"' EXIT
cd "$dir"
python3 - <<'PY'
import numpy as np
n, f = 32, 4
x, y, z = np.meshgrid(*[np.arange(n)] * 3, indexing="ij")
r = np.sqrt((x - 16) ** 2 + (y - 16) ** 2 + (z - 16) ** 2)
data = np.stack([((r < 6 + 2 * k) * 200 + 10).astype(np.uint8) for k in range(f)], axis=-1)
hdr = f"NRRD0004\ntype: uchar\ndimension: 4\nsizes: {n} {n} {n} {f}\nencoding: raw\n\n"
open("grow.nrrd", "wb").write(hdr.encode() + np.ascontiguousarray(data.transpose(3, 2, 1, 0)).tobytes())
open("soak.toml", "w").write("""[volume]
path = "grow.nrrd"
[render]
mode = "dvr"
size = [96, 64]
[transfer]
points = [[0.0, 0, 0, 0, 0], [1.0, 1, 0.8, 0.6, 0.6]]
[[lights]]
type = "directional"
direction = [-0.5, -0.6, -0.6]
[shadows]
[occlusion]
[clip]
planes = [{ normal = [1, 0, 0], point = [20, 0, 0] }]
""")
PY
s=bravais-soak-$$
tmux new-session -d -s "$s" -x 120 -y 40 "$bin view soak.toml --graphics halfblock; sleep 5"
sleep 3
pid=$(pgrep -n -f "$bin view soak.toml")
rss() { awk '/VmRSS/{print $2}' "/proc/$pid/status"; }
tmux send-keys -t "$s" Space
start=$(date +%s)
last=-30
while :; do
  el=$(( $(date +%s) - start ))
  [ "$el" -ge "$secs" ] && break
  if [ $((el - last)) -ge 30 ]; then echo "$el $(rss)"; last=$el; fi
  for k in f t m Right Up L O C S G f t '[' ']' '{' '}' Left Down w; do
    tmux send-keys -t "$s" "$k"; sleep 0.2
  done
done
echo "$(( $(date +%s) - start )) $(rss)"
tmux send-keys -t "$s" q
