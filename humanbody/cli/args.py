"""Argument types of the command line: numbers within ranges, each with its reason.

A value out of range is refused by argparse before any work starts, with a message that
names the range and why it is there (exit code 2)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = ["bounded_float", "bounded_int"]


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
