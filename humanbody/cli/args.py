"""Argument types and shared options of the command line.

A value out of range is refused by argparse before any work starts, with a message that
names the range and why it is there (exit code 2). Building a parser imports nothing
numerical (``humanbody --help`` stays fast).

Examples:
    >>> parse = bounded_int(1, 50, "each start is a full search")
    >>> parse("3")
    3
    >>> unit_weights("0,0.1,0.3")
    [0.0, 0.1, 0.3]
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = [
    "DEFAULT_MOMENT_WEIGHT",
    "add_tuning_arguments",
    "bounded_float",
    "bounded_int",
    "exponent",
    "stage_options",
    "unit_weight",
    "unit_weights",
]

DEFAULT_MOMENT_WEIGHT = 0.0
"""`humanbody.tuning.fit.DEFAULT_MOMENT_WEIGHT`, repeated for the help so that building
the parser does not import the fit (tests/test_cli_first_use.py checks that the two agree)."""


def bounded_int(low: int, high: int, reason: str) -> Callable[[str], int]:
    """An argparse type: an integer in [low, high]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"must be an integer from {low} to {high:,} ({reason}), got {text}"
            )
        return value

    return parse


def bounded_float(low: float, high: float, unit: str, reason: str) -> Callable[[str], float]:
    """An argparse type: a finite number in [low, high] (in ``unit``)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not math.isfinite(value) or not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"must be from {low:g} to {high:g} {unit} ({reason}), got {text}"
            )
        return value

    return parse


def unit_weight(text: str) -> float:
    """An argparse type: a weight in [0, 1]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be between 0 and 1, got {text}")
    return value


def unit_weights(text: str) -> list[float]:
    """An argparse type: at least two comma-separated weights in [0, 1]."""
    parts = [p for p in text.split(",") if p.strip()]
    if len(parts) < 2:
        raise argparse.ArgumentTypeError("give at least two comma-separated weights")
    return [unit_weight(p) for p in parts]


def exponent(text: str) -> float:
    """An argparse type: an exponent in (0, 3]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 < value <= 3.0:
        raise argparse.ArgumentTypeError(f"must be in (0, 3], got {text}")
    return value


def add_tuning_arguments(parser: argparse.ArgumentParser) -> None:
    """The options ``humanbody inverse`` and ``tune`` share: the walk, the body, the contact
    tuning, the figures and the timing
    ([`StageOptions`][humanbody.pipeline.tune.StageOptions])."""
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--opensim-setup",
        metavar="SETUP.xml",
        default=None,
        help="an OpenSim InverseDynamicsTool setup: run on that trial (its model, coordinates"
        " and external loads) instead of Winter's stride",
    )
    parser.add_argument(
        "--bsip",
        choices=("dumas2007", "winter1990", "model"),
        default="dumas2007",
        help="leg segment parameters of the model (default: Dumas 2007 scaled to the"
        " subject; 'model': the .osim model's own, with --opensim-setup only)",
    )
    parser.add_argument(
        "--moment-weight",
        type=unit_weight,
        default=None,
        metavar="W",
        help="weight in [0, 1] of the joint moments against the ground reactions in the"
        f" tuning (default {DEFAULT_MOMENT_WEIGHT:g}: the ground reactions alone)",
    )
    parser.add_argument(
        "--no-friction",
        action="store_true",
        help="the paper's pure anchored spring (no slipping anchor)",
    )
    parser.add_argument(
        "--vertical-exponent",
        type=exponent,
        default=None,
        metavar="N",
        help="exponent in (0, 3] of a power-law vertical spring K_y·δ₀·(δ/δ₀)^N, δ₀ = 1 cm"
        " (default 1: the paper's linear law; 0.6 fits Winter's vertical reaction better,"
        " see docs/inverse.md)",
    )
    parser.add_argument(
        "--left-foot",
        choices=("shifted_right", "model"),
        default="shifted_right",
        help="left foot contact on the right foot's motion half a stride later (default)"
        " or on the model's own left foot (see docs/inverse.md)",
    )
    parser.add_argument("--plots", metavar="DIR", default=None, help="write PNG figures here")
    parser.add_argument(
        "--timing", action="store_true", help="also report the wall time (not reproducible)"
    )


def stage_options(args: argparse.Namespace) -> dict:
    """The [`StageOptions`][humanbody.pipeline.tune.StageOptions] fields of parsed
    arguments (of [`add_tuning_arguments`][humanbody.cli.args.add_tuning_arguments])."""
    return {
        "opensim_setup": args.opensim_setup,
        "bsip": args.bsip,
        "moment_weight": args.moment_weight,
        "friction": not args.no_friction,
        "vertical_exponent": args.vertical_exponent,
        "left_foot": args.left_foot,
        "timing": args.timing,
    }
