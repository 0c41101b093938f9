#!/usr/bin/env bash
# Separate vs interleaved coset storage: median render time (ms, the CLI's own timing, 2 threads)
# of 5 frames per case, 512x512, Marschner-Lobb at about 2 million samples.
# Run from the repository root after `cargo build --release`.
set -euo pipefail
B=${BRAVAIS:-target/release/bravais}
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
printf '| lattice | filter | mode | separate ms | interleaved ms | interleaved / separate |\n|---|---|---|---|---|---|\n'
for case in "bcc dc-spline iso" "bcc box-spline iso" "bcc dc-spline mip" "fcc dc-spline iso" "fcc dc-spline mip" "fcc nearest mip"; do
  set -- $case
  row=()
  for layout in separate interleaved; do
    ms=$(for i in 1 2 3 4 5; do
      "$B" render --signal ml --lattice "$1" --filter "$2" --mode "$3" --layout "$layout" \
        --threads 2 -o /tmp/bravais-layout.png --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["ms"])'
    done | median)
    row+=("$ms")
  done
  ratio=$(python3 -c "print(f'{${row[1]}/${row[0]}:.2f}')")
  printf '| %s | %s | %s | %.1f | %.1f | %s |\n' "$1" "$2" "$3" "${row[0]}" "${row[1]}" "$ratio"
done
