#!/usr/bin/env bash
# Fuzzes every target (or those named) for SECS seconds each (default 600), one after another,
# on the seed corpus plus what earlier runs found, and records the executions each reached in
# fuzz/logs/record.txt. Crash inputs land in fuzz/artifacts/TARGET/; copy each one into
# tests/data/fuzz/TARGET/ (tests/fuzz_regressions.rs runs them all) once it is fixed.
#
#   cargo +nightly fuzz build -O      # once (needs `cargo install cargo-fuzz`), or
#   fuzz/build.sh                     # the same build without cargo-fuzz
#   fuzz/run.sh [SECS] [TARGET...]
#
# The binaries are run directly (not through `cargo fuzz run`), so editing bravais while a run
# goes on does not rebuild them half-way.
set -euo pipefail
cd "$(dirname "$0")"
secs=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(nrrd nifti vtk mhd dat npy raw scene dicom zarr)
bin=target/x86_64-unknown-linux-gnu/release
mkdir -p corpus logs
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t" "artifacts/$t"
  start=$(date -u +%FT%TZ)
  # Fork mode keeps going after a crash, timeout or out-of-memory and saves each input.
  "$bin/$t" "corpus/$t" "seeds/$t" -max_total_time="$secs" -fork=1 -ignore_crashes=1 \
    -ignore_timeouts=1 -ignore_ooms=1 -rss_limit_mb=1024 -timeout=10 -max_len=65536 \
    -artifact_prefix="artifacts/$t/" >"logs/$t.log" 2>&1 || true
  last=$(grep -E '^#[0-9]+:' "logs/$t.log" | tail -1)
  crashes=$(find "artifacts/$t" -type f | wc -l)
  echo "$start $t ${secs}s: ${last:-no progress line} artifacts: $crashes" | tee -a logs/record.txt
  # Remove the scratch folders of finished processes only (another run may be going on).
  for d in /dev/shm/bravais-fuzz-*; do
    [ -d "$d" ] && ! kill -0 "${d##*-}" 2>/dev/null && rm -rf "$d"
  done
done
