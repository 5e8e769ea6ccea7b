"""Speed benchmark of humanbody against MuJoCo and the C++ ABA limit (issue 6), and of an
OpenSim trial's inverse dynamics against OpenSim's InverseDynamicsTool (issue 11).

Runs the same measurements as ``humanbody bench`` (see :mod:`humanbody.cli.bench` for
what is measured and how), in one process, and prints the table; ``--json`` prints the
JSON document and ``--out FILE`` writes it too. MuJoCo is optional
(``pip install "humanbody[bench]"``), and so is OpenSim (``pip install
"humanbody[opensim]"``): without either, its measurements are skipped with a note.

    python benchmarks/bench.py                 # about a minute
    python benchmarks/bench.py --quick         # a few seconds, noisier
    python benchmarks/bench.py --trial-only    # the trial against OpenSim's tool, ~15 s
"""

from __future__ import annotations

import sys

from humanbody.cli.bench import main

if __name__ == "__main__":
    sys.exit(main())
