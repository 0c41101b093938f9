#!/usr/bin/env python3
"""Divan cases of one bench binary, interleaved: each round runs every CASE once (a separate
process, `--sample-count 40`), and the median of the rounds' medians (and their minimum) is
printed per case, for the benchmark group GROUP (`simd`, `scalar`, `simd_grad`, …). This VM
runs in slow and fast phases, so cases are only compared within one such run.

    python3 benches/divan_interleave.py BENCH_BINARY ROUNDS GROUP CASE…

e.g. packets along one ray against packets across 8 rays (BENCHMARKS.md §8):

    cargo bench --bench filters --no-run   # prints the binary's path
    python3 benches/divan_interleave.py target/release/deps/filters-… 5 simd \\
        cache/rays/cc/trilinear cache/beams/cc/trilinear
"""

import re
import statistics
import subprocess
import sys

UNIT_US = {"ns": 1e-3, "µs": 1.0, "ms": 1e3, "s": 1e6}


def main() -> None:
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    binary, rounds, group, cases = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4:]
    medians: dict[str, list[float]] = {c: [] for c in cases}
    for _ in range(rounds):
        for case in cases:
            out = subprocess.run(
                [binary, "--bench", "--sample-count", "40", case],
                capture_output=True, text=True, check=True,
            ).stdout
            current = None
            for line in out.splitlines():
                m = re.match(r"^[│ ]*[├╰]─ (\S+)\s*(.*)$", line)
                if not m:
                    continue
                name, rest = m.groups()
                if "/" not in name:
                    current = name
                    continue
                if current == group and name == case:
                    # columns: fastest, slowest, median, mean
                    vals = re.findall(r"([\d.]+) (ns|µs|ms|s)\b", rest)
                    medians[case].append(float(vals[2][0]) * UNIT_US[vals[2][1]])
    for case, v in medians.items():
        if not v:
            print(f"{case:40s} not found in group {group}")
            continue
        print(f"{case:40s} median {statistics.median(v):9.2f} µs  "
              f"min {min(v):9.2f} µs  runs {len(v)}")


if __name__ == "__main__":
    main()
