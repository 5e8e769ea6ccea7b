"""``humanbody inverse``: the inverse dynamics of Winter's stride or of an OpenSim trial.

Parses the options into an [`InverseOptions`][humanbody.pipeline.inverse.InverseOptions],
runs [`run_inverse`][humanbody.pipeline.inverse.run_inverse], writes the per-frame series
(``--csv``), the moments as an OpenSim storage file (``--sto``, a trial) and the figures
(``--plots``), and prints the document. Exit codes: 0 success, 1 an error reported on one
line (bad value, unreadable file, failed fit), 2 bad usage. Output is deterministic: the
same command prints the same bytes (6 significant digits; wall times only with
``--timing``).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..exceptions import InputError
from ..io.tables import INVERSE_CSV_COLUMNS
from .args import add_tuning_arguments, stage_options
from .output import check_output_files, plot_folder, print_document

__all__ = ["CSV_COLUMNS", "add_arguments", "inverse_options", "main", "run"]

CSV_COLUMNS = INVERSE_CSV_COLUMNS
"""Header of ``humanbody inverse --csv``
([`INVERSE_CSV_COLUMNS`][humanbody.io.tables.INVERSE_CSV_COLUMNS])."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``humanbody inverse``."""
    parser.description = (
        "Inverse dynamics of Winter's (1990) stride with the soft ground contact (tuned"
        " first, or read with --params) and with his measured ground reaction; or, with"
        " --opensim-setup, of your own OpenSim trial with its measured reactions."
    )
    add_tuning_arguments(parser)
    parser.add_argument(
        "--params",
        metavar="PATH",
        default=None,
        help="JSON file from 'humanbody tune --json': use its contact instead of tuning",
    )
    parser.add_argument("--csv", metavar="PATH", default=None, help="write the per-frame series")
    parser.add_argument(
        "--sto",
        metavar="PATH",
        default=None,
        help="with --opensim-setup: write the joint moments as an OpenSim storage file"
        " (OpenSim's column names and signs)",
    )
    parser.add_argument(
        "--force", action="store_true", help="overwrite existing --csv/--sto files"
    )
    parser.add_argument(
        "--run-opensim",
        action="store_true",
        help="with --opensim-setup: run OpenSim's InverseDynamicsTool on the same setup now and"
        " compare with its moments (default: the setup's stored output, if any)",
    )


def inverse_options(args: argparse.Namespace):
    """The [`InverseOptions`][humanbody.pipeline.inverse.InverseOptions] of parsed arguments."""
    from ..pipeline.inverse import InverseOptions

    return InverseOptions(
        **stage_options(args), params_path=args.params, run_opensim=args.run_opensim
    )


def run(args: argparse.Namespace) -> int:
    """Run ``humanbody inverse``; returns the exit code."""
    from ..io.tables import write_inverse_csv
    from ..pipeline.inverse import run_inverse, write_inverse_plots

    options = inverse_options(args)
    on_trial = args.opensim_setup is not None
    if args.sto is not None and not on_trial:
        raise InputError("--sto applies with --opensim-setup (a trial's moments) only")
    check_output_files(args, ("--csv", "--sto") if on_trial else ("--csv",))
    folder = plot_folder(args.plots)
    computed = run_inverse(options)
    if args.csv is not None:
        write_inverse_csv(args.csv, computed.result, overwrite=args.force)
    if args.sto is not None:
        from ..pipeline.trial import write_moments_sto

        write_moments_sto(args.sto, computed.result, overwrite=args.force)
    if folder is not None:
        write_inverse_plots(computed, folder)
    if on_trial:
        reference = computed.trial.reference_name or "no reference"
        titles = {
            "metrics_measured_grf": f"measured GRF, each foot's stance ({args.bsip} BSIP)"
            f" vs {reference}",
            "metrics_measured_grf_whole_trial": "the same over the whole trial",
        }
    else:
        other = "winter1990" if args.bsip == "dumas2007" else "dumas2007"
        titles = {
            "params": "contact",
            "metrics": "tuned contact, metrics (right stance)",
            "metrics_measured_grf": f"Winter's measured GRF at his CoP ({args.bsip} BSIP)",
            f"metrics_measured_grf_{other}_bsip": f"Winter's measured GRF ({other} BSIP)",
            "diagnostics": "fit",
        }
    print_document(computed.document, args.json, titles)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``inverse`` or ``tune`` (first argument) on their own (through the ``humanbody``
    command, so errors and exit codes are its own)."""
    from .main import main as humanbody_main

    return humanbody_main(list(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
