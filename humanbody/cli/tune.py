"""``humanbody tune``: the soft contact tuned to Winter's stride or to an OpenSim trial.

Parses the options into a [`TuneOptions`][humanbody.pipeline.tune.TuneOptions], runs
[`run_tune`][humanbody.pipeline.tune.run_tune], writes the figures (``--plots``, Winter's
stride) and prints the document, whose ``"params"`` ``humanbody inverse --params`` reads.
Exit codes: 0 success, 1 an error reported on one line, 2 bad usage.
"""

from __future__ import annotations

import argparse

from .args import add_tuning_arguments, bounded_int, stage_options, unit_weights
from .output import plot_folder, print_document

__all__ = ["add_arguments", "run", "tune_options"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``humanbody tune``."""
    parser.description = (
        "Tune the soft contact (K, D, sole offsets, friction) so that the model's ground"
        " reactions (and, weighted, joint moments) match Winter's (1990) stride, or"
        " an OpenSim trial's (--opensim-setup)."
    )
    add_tuning_arguments(parser)
    parser.add_argument(
        "--y-offsets-only", action="store_true", help="fit the sole depths only (no x offsets)"
    )
    parser.add_argument(
        "--starts",
        type=bounded_int(1, 50, "each start is a full geometry search, ~0.2 s"),
        default=3,
        help="starts of the search (default 3)",
    )
    parser.add_argument(
        "--seed",
        type=bounded_int(0, 2**32 - 1, "numpy's seeds are non-negative"),
        default=0,
        help="seed of the random starts (default 0)",
    )
    parser.add_argument(
        "--contact-model",
        choices=("linear", "path-corrected"),
        default="linear",
        help="linear: the paper's law alone (default); path-corrected: also the linear law on"
        " a foot path corrected within marker error (5 mm, 2 degrees), tuned against the"
        " reactions, centres of pressure and moments, under the JSON key 'contact_model' (and"
        " for a trial its cross-validation with Winter's stride, 'cross_validation'; see"
        " docs/inverse.md)",
    )
    parser.add_argument(
        "--correction-starts",
        type=bounded_int(1, 20, "each start is a full correction fit, ~2 s on Winter's stride"),
        default=4,
        help="starts of the path-corrected model's correction fit, the lowest objective kept"
        " (default 4)",
    )
    parser.add_argument(
        "--correction-jacobian",
        choices=("exact", "finite-difference"),
        default="exact",
        help="the path-corrected model's least-squares Jacobian: exact (default, for the"
        " contact sets of each iterate) or finite-difference (scipy's forward differences)",
    )
    parser.add_argument(
        "--tradeoff",
        type=unit_weights,
        default=None,
        metavar="W1,W2,...",
        help="also fit each moment weight and report (and plot) the trade-off",
    )


def tune_options(args: argparse.Namespace):
    """The [`TuneOptions`][humanbody.pipeline.tune.TuneOptions] of parsed arguments."""
    from ..pipeline.tune import TuneOptions

    return TuneOptions(
        **stage_options(args),
        fit_x_offsets=not args.y_offsets_only,
        n_starts=args.starts,
        seed=args.seed,
        tradeoff=args.tradeoff,
        contact_model=args.contact_model,
        correction_starts=args.correction_starts,
        correction_jacobian=args.correction_jacobian,
    )


_CORRECTED_TITLES = {
    "corrected_params": "path-corrected model",
    "corrected_correction": "path-corrected model: correction",
    "corrected_metrics": "path-corrected model: metrics",
}


def _with_corrected_sections(document: dict) -> dict:
    """The document with the path-corrected model's objects as top-level sections (the
    table prints one level)."""
    model = document.get("contact_model")
    if model is None:
        return document
    return {
        **document,
        "corrected_params": model["params"],
        "corrected_correction": model["correction"],
        "corrected_metrics": model["metrics"],
    }


def run(args: argparse.Namespace) -> int:
    """Run ``humanbody tune``; returns the exit code."""
    from ..pipeline.tune import run_tune, write_tune_plots

    options = tune_options(args)
    if args.opensim_setup is not None:
        computed = run_tune(options)
        document = computed.document
        print_document(
            document
            if args.json
            else _with_corrected_sections({**document, **document["cross_trial_winter_contact"]}),
            args.json,
            {
                "params": "tuned contact",
                "metrics": "metrics (each foot's stance)",
                "diagnostics": "fit",
                "with_winter_sole_offsets": "Winter's tuned contact scaled by body weight, his"
                " sole offsets",
                "with_trial_sole_at_floor": "Winter's tuned contact scaled by body weight, the"
                " trial's sole on its floor",
                **_CORRECTED_TITLES,
            },
        )
        return 0
    folder = plot_folder(args.plots)
    computed = run_tune(options)
    if folder is not None:
        write_tune_plots(computed, folder)
    print_document(
        computed.document if args.json else _with_corrected_sections(computed.document),
        args.json,
        {
            "params": "tuned contact",
            "metrics": "metrics (right stance)",
            "diagnostics": "fit",
            "tradeoff": "trade-off",
            **_CORRECTED_TITLES,
        },
    )
    return 0
