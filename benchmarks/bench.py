"""The speed benchmark from a checkout: the same as ``humanbody bench`` (same options, same
table, same JSON document), whose measurements are in ``benchmarks/humanbody_bench``.

    python benchmarks/bench.py                 # about a minute
    python benchmarks/bench.py --quick         # a few seconds, noisier
    python benchmarks/bench.py --trial-only    # the trial against OpenSim's tool, ~15 s
    python benchmarks/bench.py --json --out bench.json

MuJoCo (``pip install "humanbody[bench]"``) and OpenSim (``pip install
"humanbody[opensim]"``) are optional: without either, its measurements are skipped with a
note. What is measured, and one run's figures: docs/performance.md.
"""

from __future__ import annotations

import sys

from humanbody.cli.bench import main

if __name__ == "__main__":
    sys.exit(main())
