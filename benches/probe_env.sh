# Sourced by the scripts that run the straight-loop probe beside bravais
# (probe_side_by_side.sh, thread_scaling.sh, frame_instructions.sh), from the repository root.
#
#   probe_raw DIR    writes DIR/engine.raw, the engine volume as the probe reads it (256×256×128
#                    u8, from ../shared/data/engine/engine.nii.gz)
#   probe_build OUT [SOURCE]   builds the probe (lean.c, or SOURCE) as the probe's run.sh does
#   bravais_frame_ms BIN THREADS DIR   BIN's engine-dvr frame in ms: the fastest of RUNS (default
#                    3) frames in one process (`render --runs`), warm as the probe's frames are
#   probe_frame_ms DIR THREADS   the probe built in DIR (DIR/lean, DIR/engine.raw): its frame in
#                    ms, best of 3 at 4³ exact occupancy (its full output left in DIR/probe)
probe=../shared/probes/engine-dvr
probe_raw() {
  python3 - ../shared/data/engine/engine.nii.gz "$1/engine.raw" <<'PY'
import gzip, struct, sys
b = gzip.open(sys.argv[1]).read()
off = int(struct.unpack('<f', b[108:112])[0])
open(sys.argv[2], 'wb').write(b[off:off + 256 * 256 * 128])
PY
}
probe_build() {
  gcc -O3 -march=x86-64-v3 -fopenmp -o "$1" "${2:-$probe/lean.c}" -lm
}
bravais_frame_ms() {
  "$1" render assets/scenes/engine-dvr.toml --threads "$2" --runs "${RUNS:-3}" -o "$3/b.png" --json |
    python3 -c 'import json,sys; print(json.load(sys.stdin)["ms"])'
}
probe_frame_ms() {
  (cd "$1" && OMP_NUM_THREADS=$2 ENGINE_RAW=engine.raw OUT_PPM=lean.ppm ./lean) > "$1/probe"
  sed -n 's/^fine occupancy 4^3 exact: frame \([0-9.]*\) ms.*/\1/p' "$1/probe"
}
