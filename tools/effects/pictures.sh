#!/usr/bin/env bash
# The README's effect pictures: each bundled effect scene rendered with its effect on and off,
# 320x320, into docs/effects/. Run from the repository root after `cargo build --release`;
# needs ../shared/data.
set -euo pipefail
B=target/release/bravais
D=docs/effects
S=assets/scenes
mkdir -p "$D"
r() { "$B" render "$S/$1" --size 320x320 -o "$D/$2.png" "${@:3}" >/dev/null; }
r engine-clip.toml clip-on
# the same scene without its [clip] table
sed '/^\[clip\]/,$d' "$S/engine-clip.toml" > "$S/.clip-off.toml"
r .clip-off.toml clip-off
rm "$S/.clip-off.toml"
r tooth-lights.toml lights-on
r tooth-dvr.toml lights-off
r engine-shadows.toml shadows-on
r engine-shadows.toml shadows-off --shadows off
r engine-occlusion.toml occlusion-on
r engine-occlusion.toml occlusion-off --occlusion off
r tooth-gradient.toml gradient-on
sed '/^boxes = \[/,/^\]/d' "$S/tooth-gradient.toml" | sed 's/^\[transfer\]$/[transfer]\npoints = [[0.0, 0.0, 0.0, 0.0, 0.0], [0.40, 0.0, 0.0, 0.0, 0.0], [0.5, 0.95, 0.6, 0.4, 0.12], [0.62, 1.0, 1.0, 0.95, 0.6], [1.0, 1.0, 1.0, 0.95, 0.6]]/' > "$S/.gradient-off.toml"
r .gradient-off.toml gradient-off
rm "$S/.gradient-off.toml"
