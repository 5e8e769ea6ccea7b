"""``humanbody demo``: the main job into one folder, Winter's walk
([`run_demo`][humanbody.pipeline.demo.run_demo]) or an OpenSim trial with
``--opensim-setup`` ([`run_trial_demo`][humanbody.pipeline.trial_demo.run_trial_demo]); the
steps on standard error, nothing on standard output.
"""

from __future__ import annotations

import argparse
import sys

from ..exceptions import InputError

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``humanbody demo``."""
    parser.description = (
        "The main job: build Winter's subject, run the inverse dynamics and the contact "
        "tuning, fit and simulate the underactuated single support, and write the URDF, "
        "metrics (JSON), plots, a self-contained replay and an index.html report into DIR."
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        default="humanbody-demo",
        help="output folder (default humanbody-demo/)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="replace a non-empty folder (once the new one is complete)",
    )
    parser.add_argument(
        "--opensim-setup",
        metavar="SETUP.xml",
        default=None,
        help="the whole report for your own OpenSim trial (an InverseDynamicsTool setup)"
        " instead of Winter's stride; default folder humanbody-trial/",
    )
    parser.add_argument(
        "--bsip",
        choices=("dumas2007", "winter1990", "model"),
        default="dumas2007",
        help="with --opensim-setup: leg inertials (default Dumas 2007; 'model': the .osim's)",
    )


def run(args: argparse.Namespace) -> int:
    """Run ``humanbody demo``; returns the exit code."""
    if args.opensim_setup is not None:
        from ..pipeline.trial_demo import run_trial_demo

        out = "humanbody-trial" if args.out == "humanbody-demo" else args.out
        run_trial_demo(
            args.opensim_setup, out, force=args.force, bsip=args.bsip, progress=sys.stderr
        )
        return 0
    if args.bsip != "dumas2007":
        raise InputError("--bsip applies to --opensim-setup; Winter's demo uses Dumas 2007")
    from ..pipeline.demo import run_demo

    run_demo(args.out, force=args.force, progress=sys.stderr)
    return 0
