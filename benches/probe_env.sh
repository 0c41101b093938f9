# Sourced by the scripts that run the straight-loop probe beside bravais
# (probe_side_by_side.sh, thread_scaling.sh, frame_instructions.sh), from the repository root.
#
#   probe_raw DIR    writes DIR/engine.raw, the engine volume as the probe reads it (256×256×128
#                    u8, from ../shared/data/engine/engine.nii.gz)
#   probe_build OUT [SOURCE]   builds the probe (lean.c, or SOURCE) as the probe's run.sh does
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
