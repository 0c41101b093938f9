#!/usr/bin/env bash
# How far a change that re-records the golden hashes moves each image: every golden case
# (tests/golden.rs) rendered by two builds, compared pixel by pixel with `bravais compare`.
#
#   OLD=/path/to/old/bravais NEW=target/release/bravais benches/golden_diff.sh
#
# Prints one line per case that differs (its largest channel difference and PSNR) and the
# largest difference over all cases; exits 1 when any case differs by more than MAX (default 1,
# the re-record rule of tests/golden.rs: every changed image within 1/255).
set -euo pipefail
cd "$(dirname "$0")/.."
: "${OLD:?OLD=/path/to/the/old/bravais}"
NEW=${NEW:-target/release/bravais}
MAX=${MAX:-1}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cp "$OLD" "$tmp/old"
cp "$NEW" "$tmp/new"
for b in old new; do
  BRAVAIS_GOLDEN_BIN="$tmp/$b" BRAVAIS_GOLDEN_KEEP="$tmp/$b.d" \
    cargo test --release -q --test golden > "$tmp/$b.log" 2>&1 ||
    { cat "$tmp/$b.log" >&2; exit 2; }
done
worst=0
changed=0
total=0
for a in "$tmp"/old.d/*.png; do
  name=$(basename "$a" .png)
  total=$((total + 1))
  j=$("$tmp/new" compare "$a" "$tmp/new.d/$name.png" --max-abs 255 --json)
  read -r mx psnr < <(python3 -c 'import json,sys; d=json.loads(sys.argv[1]); print(d["max_abs"], d["psnr_db"])' "$j")
  if [ "$mx" != 0 ]; then
    changed=$((changed + 1))
    echo "$name: max $mx/255, PSNR $psnr dB"
  fi
  [ "$mx" -gt "$worst" ] && worst=$mx
done
echo "$changed of $total images changed; largest difference $worst/255"
[ "$worst" -le "$MAX" ]
