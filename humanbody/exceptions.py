"""The exception tree of humanbody.

Every error that the package raises on purpose is a
[`HumanbodyError`][humanbody.exceptions.HumanbodyError]. Messages name
the field, the value received and what is valid, so that the caller can fix the input
without reading the source.
"""

from __future__ import annotations

__all__ = [
    "DataError",
    "FitError",
    "HumanbodyError",
    "InputError",
    "MissingDependencyError",
    "ModelError",
    "ReplayError",
    "SimulationError",
]


class HumanbodyError(Exception):
    """Base class of every error raised by humanbody."""


class InputError(HumanbodyError, ValueError):
    """A parameter given by the caller is out of its valid range or of the wrong kind."""


class ModelError(HumanbodyError):
    """A URDF or Pinocchio model is missing, malformed or lacks a link, joint or frame."""


class DataError(HumanbodyError):
    """A gait data file or table is malformed (missing column, NaN, wrong length or unit)."""


class SimulationError(HumanbodyError):
    """A simulation diverged or produced non-finite values."""


class FitError(HumanbodyError):
    """An optimisation could not be set up or failed to produce a usable result."""


class ReplayError(HumanbodyError):
    """The meshcat replay could not be served or written."""


class MissingDependencyError(HumanbodyError, ImportError):
    """An optional package that a feature needs is not installed; the message says what
    to install."""
