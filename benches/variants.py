#!/usr/bin/env python3
"""Frame times of render variants, interleaved in one run: each variant is a label, a bravais
binary and extra `render` flags; every round renders SCENE once per variant (`--json`, the
render alone, without loading or planning), and the median and minimum of the rounds are
printed per variant, with the ratio of medians to the first variant. This VM's timings move
15-25 % between runs, so only variants measured side by side in one run are compared.

    python3 benches/variants.py SCENE ROUNDS 'label|BINARY [FLAGS…]' …

e.g. the effects of issue 16, on 1 thread, against a baseline binary:

    python3 benches/variants.py assets/scenes/engine-dvr.toml 9 \\
        'before|/tmp/bravais-base --threads 1' \\
        'exact|target/release/bravais --threads 1 --no-table --no-records' \\
        'all|target/release/bravais --threads 1'
"""

import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path


def main() -> None:
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    scene, rounds = sys.argv[1], int(sys.argv[2])
    variants = [v.split("|", 1) for v in sys.argv[3:]]
    times: dict[str, list[float]] = {label: [] for label, _ in variants}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(rounds):
            for label, cmd in variants:
                binary, *flags = cmd.split()
                out = Path(tmp) / f"{label}.png"
                run = subprocess.run(
                    [binary, "render", scene, *flags, "--json", "-o", str(out)],
                    capture_output=True, text=True, check=True,
                )
                times[label].append(json.loads(run.stdout)["ms"])
    first = statistics.median(times[variants[0][0]])
    for label, t in times.items():
        m = statistics.median(t)
        print(f"{label:24s} median {m:8.2f} ms  min {min(t):8.2f} ms  /{variants[0][0]} {m / first:.3f}")


if __name__ == "__main__":
    main()
