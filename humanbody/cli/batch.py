"""``humanbody batch``: the single-trial steps over a manifest of trials, on Dask.

``humanbody batch MANIFEST --out DIR`` runs ``inverse`` and ``tune`` (``--steps`` adds
``simulate``) on every trial of MANIFEST ([`humanbody.dataset.run`][humanbody.dataset.run]): each
trial's files in ``DIR/<trial>/``, the table ``DIR/summary.csv`` and the page
``DIR/summary.html``. By default on a local cluster of ``--workers`` processes;
``--scheduler tcp://host:8786`` on a running Dask cluster. A re-run skips the trials already
complete; ``--force`` recomputes them.

Exit codes: 0 every trial succeeded, 1 an error before any work (bad manifest, one line)
or at least one trial failed (the summary is written all the same and names it), 2 bad
usage, 130 interrupted (the trials finished so far are kept; a re-run does the rest).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from .args import bounded_int

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``humanbody batch``."""
    parser.description = (
        "Run the single-trial steps (inverse, tune, simulate) on every trial of a manifest,"
        " one Dask task per trial, on this machine or a Dask cluster; write each trial's"
        " files in DIR/<trial>/, and DIR/summary.csv and DIR/summary.html."
    )
    parser.add_argument(
        "manifest",
        metavar="MANIFEST",
        help="a CSV with header trial,setup[,condition,body_mass_kg,height_m,sex,bsip] (setup:"
        " an OpenSim InverseDynamicsTool setup relative to the CSV, or 'winter'), or a folder"
        " searched for setups",
    )
    parser.add_argument("--out", metavar="DIR", required=True, help="output folder")
    parser.add_argument(
        "--steps",
        default="inverse,tune",
        metavar="STEPS",
        help="comma-separated, among inverse, tune, simulate (simulate: tens of seconds a"
        " trial) (default: inverse,tune)",
    )
    parser.add_argument(
        "--workers",
        type=bounded_int(1, 256, "processes of the local cluster"),
        default=2,
        help="worker processes of the local cluster, one thread each",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="a running Dask scheduler (tcp://host:8786) instead of a local cluster; its"
        " workers need humanbody and the same paths to the files",
    )
    parser.add_argument(
        "--force", action="store_true", help="recompute trials that are already complete"
    )
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")


def run(args: argparse.Namespace) -> int:
    """Run ``humanbody batch``; returns the exit code."""
    from ..dataset.run import run_batch

    summary = run_batch(
        args.manifest,
        args.out,
        steps=args.steps,
        n_workers=args.workers,
        scheduler=args.scheduler,
        force=args.force,
    )
    n_errors = summary.n_errors
    if args.json:
        document = {
            "out": str(summary.out_dir),
            "computed": list(summary.computed),
            "skipped": list(summary.skipped),
            "columns": list(summary.columns),
            "rows": [dict(row) for row in summary.rows],
        }
        print(json.dumps(document, indent=2))
    else:
        width = max(len(row["trial"]) for row in summary.rows)
        for row in summary.rows:
            note = f"  {row['error']}" if row["error"] else ""
            print(f"{row['trial']:<{width}}  {row['status']}{note}")
        print(
            f"{len(summary.rows)} trials: {len(summary.computed)} computed,"
            f" {len(summary.skipped)} already complete, {n_errors} failed;"
            f" wrote {summary.out_dir / 'summary.csv'} and {summary.out_dir / 'summary.html'}"
        )
    if n_errors:
        print(
            f"humanbody batch: {n_errors} of {len(summary.rows)} trials failed (see"
            f" {summary.out_dir / 'summary.csv'})",
            file=sys.stderr,
        )
        return 1
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``humanbody batch`` on its own (through the ``humanbody`` command)."""
    from .main import main as humanbody_main

    return humanbody_main(["batch", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
