#!/usr/bin/env bash
# Frame times of two bravais binaries, interleaved in one run (this VM's timings move 15-25 %
# between runs, so only ratios measured side by side mean anything): the median of N rounds of
# `render --threads 1 --json` per scene, new/old, and whether the two PNGs are identical.
#
#   OLD=/path/to/old/bravais NEW=target/release/bravais N=11 benches/compare_binaries.sh [SCENE...]
set -euo pipefail
cd "$(dirname "$0")/.."
OLD=${OLD:?set OLD to the baseline binary}
NEW=${NEW:-target/release/bravais}
N=${N:-7}
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(assets/scenes/engine-dvr.toml assets/scenes/ml-bcc-iso.toml
  assets/scenes/tooth-dvr.toml assets/scenes/ml-fcc-iso.toml assets/scenes/ml-cc-iso.toml)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
ms() { "$1" render "$2" --threads 1 -o "$3" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["ms"])'; }
median() { sort -n "$1" | sed -n "$(( (N + 1) / 2 ))p"; }
for scene in "${scenes[@]}"; do
  : > "$tmp/old"; : > "$tmp/new"
  for _ in $(seq "$N"); do
    ms "$OLD" "$scene" "$tmp/old.png" >> "$tmp/old"
    ms "$NEW" "$scene" "$tmp/new.png" >> "$tmp/new"
  done
  o=$(median "$tmp/old"); n=$(median "$tmp/new")
  same=$(cmp -s "$tmp/old.png" "$tmp/new.png" && echo "identical PNG" || echo "PNG differs")
  python3 -c "print(f'$scene: old {$o:.1f} ms, new {$n:.1f} ms, new/old {$n/$o:.3f}, $same')"
done
