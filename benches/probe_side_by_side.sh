#!/usr/bin/env bash
# The engine-dvr frame of bravais beside the straight-loop probe (../shared/probes/engine-dvr),
# interleaved round by round in one run (this VM's phases move a frame by up to 2x, so only
# ratios measured side by side mean anything). Each round renders with every binary (its frame:
# the fastest of RUNS=3 in one process, `render --runs`) and runs the probe once (its frame:
# best of 3, 4³ exact occupancy), so both sides time warm frames; the script prints the median
# frame of each and the median, smallest and largest per-round ratio to the probe.
#
#   N=9 THREADS="1 2" OLD=/path/to/old/bravais benches/probe_side_by_side.sh
#
# OLD is optional (a baseline binary rendered in the same rounds); NEW defaults to
# target/release/bravais. Needs gcc and ../shared/data/engine.
set -euo pipefail
cd "$(dirname "$0")/.."
NEW=${NEW:-target/release/bravais}
N=${N:-7}
THREADS=${THREADS:-1 2}
. benches/probe_env.sh
[ -f "$probe/lean.c" ] || { echo "no probe at $probe" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
probe_raw "$tmp"
probe_build "$tmp/lean"
bins=("$NEW")
[ -n "${OLD:-}" ] && bins=("$OLD" "$NEW")
for t in $THREADS; do
  : > "$tmp/rounds"
  for _ in $(seq "$N"); do
    row=""
    for b in "${bins[@]}"; do
      row="$row $(bravais_frame_ms "$b" "$t" "$tmp")"
    done
    echo "$row $(probe_frame_ms "$tmp" "$t")" >> "$tmp/rounds"
  done
  python3 - "$t" "$tmp/rounds" "${bins[@]}" <<'PY'
import statistics as st, sys
t, path, names = sys.argv[1], sys.argv[2], sys.argv[3:]
rows = [list(map(float, l.split())) for l in open(path) if l.strip()]
probe = [r[-1] for r in rows]
print(f"threads {t}, {len(rows)} rounds: probe median {st.median(probe):.1f} ms")
for i, n in enumerate(names):
    ms = [r[i] for r in rows]
    q = sorted(r[i] / r[-1] for r in rows)
    print(f"  {n}: median {st.median(ms):.1f} ms, /probe median {st.median(q):.2f} "
          f"(per round {q[0]:.2f}-{q[-1]:.2f})")
if len(names) == 2:
    q = sorted(r[1] / r[0] for r in rows)
    print(f"  new/old: median {st.median(q):.3f} (per round {q[0]:.3f}-{q[-1]:.3f})")
PY
  echo "  the probe's last round, every occupancy level:"
  sed 's/^/    /' "$tmp/probe"
done
"$NEW" render assets/scenes/engine-dvr.toml -o "$tmp/b.png" > /dev/null
python3 - "$tmp/lean.ppm" "$tmp/lean.png" <<'PY'
import struct, sys, zlib
d = open(sys.argv[1], 'rb').read()
parts = d.split(b'\n', 3)
w, h = map(int, parts[1].split()); px = parts[3]
rows = b''.join(b'\0' + px[y * w * 3:(y + 1) * w * 3] for y in range(h))
def chunk(t, c): return struct.pack('>I', len(c)) + t + c + struct.pack('>I', zlib.crc32(t + c))
open(sys.argv[2], 'wb').write(b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 2, 0, 0, 0))
    + chunk(b'IDAT', zlib.compress(rows, 6)) + chunk(b'IEND', b''))
PY
echo "bravais vs probe image: $("$NEW" compare "$tmp/b.png" "$tmp/lean.png" | tail -1)"
