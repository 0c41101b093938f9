#!/usr/bin/env bash
# Two-thread scaling of the engine-dvr frame, bravais beside the straight-loop probe
# (../shared/probes/engine-dvr), with 1 and 2 threads timed in the same rounds: the VM's
# phases move a frame by up to 2x, so a speed-up taken from rounds of one thread followed by
# rounds of two mixes the phases in. Each round renders with bravais on 1 and 2 threads (its
# frame: the fastest of RUNS=3 in one process, `render --runs`, as the probe's) and runs
# the probe on 1 and 2 (its frame: best of 3, 4³ exact occupancy), in that order; the script
# prints each median and the median and range of the per-round speed-ups `t1/t2`.
#
#   N=9 BIN=target/release/bravais benches/thread_scaling.sh
#
# Needs gcc and ../shared/data/engine.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/bravais}
N=${N:-9}
. benches/probe_env.sh
[ -f "$probe/lean.c" ] || { echo "no probe at $probe" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
probe_raw "$tmp"
probe_build "$tmp/lean"
: > "$tmp/rounds"
for _ in $(seq "$N"); do
  row=""
  for t in 1 2; do
    row="$row $(bravais_frame_ms "$BIN" "$t" "$tmp")"
  done
  for t in 1 2; do
    row="$row $(probe_frame_ms "$tmp" "$t")"
  done
  echo "$row" >> "$tmp/rounds"
done
python3 - "$tmp/rounds" "$BIN" <<'PY'
import statistics as st, sys
rows = [list(map(float, l.split())) for l in open(sys.argv[1]) if l.strip()]
print(f"{len(rows)} rounds")
for name, i in ((sys.argv[2], 0), ("probe (4³)", 2)):
    one, two = [r[i] for r in rows], [r[i + 1] for r in rows]
    s = sorted(a / b for a, b in zip(one, two))
    print(f"  {name}: 1 thread {st.median(one):.1f} ms, 2 threads {st.median(two):.1f} ms, "
          f"speed-up median {st.median(s):.2f} (per round {s[0]:.2f}-{s[-1]:.2f})")
q1 = sorted(r[0] / r[2] for r in rows)
q2 = sorted(r[1] / r[3] for r in rows)
print(f"  bravais/probe: 1 thread {st.median(q1):.2f} ({q1[0]:.2f}-{q1[-1]:.2f}), "
      f"2 threads {st.median(q2):.2f} ({q2[0]:.2f}-{q2[-1]:.2f})")
PY
