#!/usr/bin/env bash
# CPU vs GPU frame times of the bundled synthetic and CT scenes at 256×256, each backend in its
# own process (`bravais render --backend cpu|gpu --json`), on whatever Vulkan adapter wgpu finds
# (Mesa's lavapipe here: a correctness check, not a speed target). The GPU time covers upload,
# dispatch and read-back, not the shader compile when the device opens. Each backend runs three
# times and the fastest run is reported: on this VM single lavapipe frames have now and then
# taken 30 s longer than the others.
#
# Run from the repository root after `cargo build --release`: bash benches/gpu_vs_cpu.sh
set -euo pipefail
bin=./target/release/bravais
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '%-16s %-10s %-4s %-6s %10s %10s %8s\n' scene filter lat mode cpu_ms gpu_ms ratio
for s in ml-cc-iso ml-bcc-iso ml-fcc-iso ml-bcc-box-iso engine-dvr engine-mip; do
  c=""; g=""
  for _ in 1 2 3; do
    c="$c$($bin render "assets/scenes/$s.toml" --size 256x256 --json -o "$out/c.png")"$'\n'
    g="$g$($bin render "assets/scenes/$s.toml" --size 256x256 --backend gpu --json -o "$out/g.png" 2>/dev/null)"$'\n'
  done
  python3 - "$s" "$c" "$g" <<'PY'
import json, sys
s = sys.argv[1]
c = [json.loads(l) for l in sys.argv[2].splitlines() if l]
g = [json.loads(l) for l in sys.argv[3].splitlines() if l]
cm, gm = min(v['ms'] for v in c), min(v['gpu_ms'] for v in g)
v = c[0]
print(f"{s:16} {v['filter']:10} {v['lattice']:4} {v['mode']:6} {cm:10.1f} {gm:10.1f} {gm / cm:8.0f}")
PY
done
echo "adapter: $(echo "$g" | head -1 | python3 -c 'import json,sys; print(json.load(sys.stdin)["adapter"])')"
