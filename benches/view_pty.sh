#!/usr/bin/env bash
# `bravais view --benchmark` through a real pty: a detached tmux session runs the viewer on the
# engine CT scene (assets/scenes/engine-dvr.toml: shaded DVR) while it orbits by itself, and
# each run prints the viewer's own JSON report (fps, ms per frame for render, encode and draw,
# bytes written to the pty per frame).
#
#   half blocks, 160×48 cells (160×96 px) — the issue-4 target size
#   kitty and sixel, 40×13 cells; tmux reports 16×32 px cells, so 640×416 px
#
# tmux swallows the kitty commands (no passthrough) and, without sixel support, the sixels, so
# the pixel runs measure what bravais does and writes, not a terminal's decoding.
#
# Run from the repository root after `cargo build --release`: bash benches/view_pty.sh [FRAMES]
set -euo pipefail
frames=${1:-300}
bin=$(pwd)/target/release/bravais
scene=$(pwd)/assets/scenes/engine-dvr.toml
command -v tmux >/dev/null || { echo "tmux is not installed" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"; tmux kill-session -t bravais-bench 2>/dev/null || true' EXIT
run() { # cols rows graphics
  local f="$out/$3.json"
  tmux new-session -d -s bravais-bench -x "$1" -y "$2" \
    "COLORTERM=truecolor $bin view $scene --graphics $3 --benchmark $frames 2> $f"
  for _ in $(seq 1 1200); do [ -s "$f" ] && break; sleep 0.1; done
  tmux kill-session -t bravais-bench 2>/dev/null || true
  cat "$f"
}
run 160 49 halfblock
run 40 14 kitty
run 40 14 sixel
