#!/usr/bin/env bash
# MIP/MinIP skipping and 8-lane slices (issue 31, item 3), each against the path it replaced,
# in interleaved rounds: a projection frame with its skipping (the cells' bounds,
# `render::skip::SkipGrid::for_extremum`) against the same frame with `--no-skip` (the
# unchanged packet loop over every sample), and a slice on the packet path against
# `--reference` (the scalar integrator, which was the slice's fast path before). Each frame is
# the fastest of `--runs 3` in one process, all cores; the ratio is taken per round (median and
# range over the rounds), with both frames' reconstructed samples and whether the two images
# are byte-identical (`cmp`).
#
#   N=7 benches/modes_on_the_loop.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/bravais}
N=${N:-7}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
ml='--signal ml --samples 2000000 --size 512x512'
cases=(
  "engine-mip|assets/scenes/engine-mip.toml|--no-skip"
  "engine-minip|assets/scenes/engine-mip.toml --mode minip|--no-skip"
  "ml-bcc-dc-mip|$ml --lattice bcc --filter dc-spline --mode mip|--no-skip"
  "ml-fcc-dc-minip|$ml --lattice fcc --filter dc-spline --mode minip|--no-skip"
  "slice-cc-trilinear|$ml --lattice cc --filter trilinear --mode slice|--reference"
  "slice-bcc-dc|$ml --lattice bcc --filter dc-spline --mode slice|--reference"
  "slice-fcc-dc|$ml --lattice fcc --filter dc-spline --mode slice|--reference"
  "slice-bcc-quintic|$ml --lattice bcc --filter quintic-box-spline --mode slice|--reference"
)
printf '%-20s %10s %10s %20s %10s %10s %5s\n' case before_ms now_ms "now/before (range)" \
  before_samp now_samp same
for c in "${cases[@]}"; do
  IFS='|' read -r name args before <<< "$c"
  case "$args" in assets/*) [ -f "${args%% *}" ] && [ -d ../shared/data ] || { echo "$name: no data, skipped"; continue; };; esac
  : > "$tmp/rounds"
  for ((r = 0; r < N; r++)); do
    # shellcheck disable=SC2086
    b=$("$BIN" render $args $before --runs 3 -o "$tmp/b.png" --json)
    # shellcheck disable=SC2086
    n=$("$BIN" render $args --runs 3 -o "$tmp/n.png" --json)
    same=$(cmp -s "$tmp/b.png" "$tmp/n.png" && echo yes || echo no)
    python3 - "$b" "$n" "$same" >> "$tmp/rounds" <<'PY'
import json, sys
b, n = json.loads(sys.argv[1]), json.loads(sys.argv[2])
print(b["ms"], n["ms"], b["samples"], n["samples"], sys.argv[3])
PY
  done
  python3 - "$name" "$tmp/rounds" <<'PY'
import statistics as st, sys
rows = [l.split() for l in open(sys.argv[2])]
b = [float(r[0]) for r in rows]; n = [float(r[1]) for r in rows]
q = sorted(y / x for x, y in zip(b, n))
same = "yes" if all(r[4] == "yes" for r in rows) else "no"
print(f"{sys.argv[1]:<20} {st.median(b):10.2f} {st.median(n):10.2f} {st.median(q):7.3f} "
      f"({q[0]:.3f}–{q[-1]:.3f}) {int(rows[-1][2]):10d} {int(rows[-1][3]):10d} {same:>5}")
PY
done
