#!/usr/bin/env bash
# Instructions executed by one engine-dvr frame, bravais beside the straight-loop probe
# (../shared/probes/engine-dvr), counted by valgrind's callgrind: deterministic, so two runs
# agree to the instruction however noisy the VM's timings are (BENCHMARKS.md §12).
#
#   BINS="/path/to/old/bravais target/release/bravais" benches/frame_instructions.sh
#
# For each binary: the instructions of the frame alone (callgrind collects inside
# `render_tile_rows` only, so loading, gradients and PNG encoding are left out; the pattern
# `*::render_tile_rows` matches the function and not its closure, which would toggle collection
# off again where the closure is not inlined), the reconstructed samples (`render --json`) and
# their ratio. The probe is built from lean.c reduced to one frame at 4³ occupancy and counted
# inside its `render`. One thread each. Needs valgrind and, for the probe, gcc and ../shared/data/engine. About a minute per binary.
set -euo pipefail
cd "$(dirname "$0")/.."
BINS=${BINS:-target/release/bravais}
scene=assets/scenes/engine-dvr.toml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
count() { # callgrind output file -> collected instructions
  sed -n 's/^summary: //p' "$1"
}
for b in $BINS; do
  samples=$("$b" render "$scene" --threads 1 -o "$tmp/b.png" --json |
    python3 -c 'import json,sys; print(json.load(sys.stdin)["samples"])')
  valgrind --tool=callgrind --callgrind-out-file="$tmp/cg" --toggle-collect='*::render_tile_rows' \
    "$b" render "$scene" --threads 1 -o "$tmp/b.png" > /dev/null 2>&1
  ir=$(count "$tmp/cg")
  python3 -c "print(f'$b: {$ir/1e6:.1f} M instructions, {$samples/1e6:.3f} M samples, {$ir/$samples:.1f} per sample')"
done
. benches/probe_env.sh
if [ -f "$probe/lean.c" ] && command -v gcc > /dev/null; then
  probe_raw "$tmp"
  sed -e 's/int fines\[3\]={8,4,2};/int fines[3]={4,4,4};/' \
    -e 's/for(int fi=0;fi<3;fi++)/for(int fi=0;fi<1;fi++)/' \
    -e 's/for(int r=0;r<3;r++)/for(int r=0;r<1;r++)/' "$probe/lean.c" > "$tmp/lean1.c"
  probe_build "$tmp/lean1" "$tmp/lean1.c"
  (cd "$tmp" && OMP_NUM_THREADS=1 ENGINE_RAW=engine.raw OUT_PPM=lean.ppm \
    valgrind --tool=callgrind --callgrind-out-file=cg.probe --toggle-collect='render*' ./lean1 \
    > probe.txt 2> /dev/null)
  ir=$(count "$tmp/cg.probe")
  samples=$(sed -n 's/.* \([0-9]*\) reconstructed samples.*/\1/p' "$tmp/probe.txt")
  python3 -c "print(f'probe (4³): {$ir/1e6:.1f} M instructions, {$samples/1e6:.3f} M samples, {$ir/$samples:.1f} per sample')"
fi
