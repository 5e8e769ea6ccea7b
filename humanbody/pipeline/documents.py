"""The JSON documents of the stages: numbers rounded, a trial summarised, the tuned contact as
its ``"params"`` object and read back from a ``tune --json`` file.

``humanbody inverse``, ``tune``, ``demo`` and ``batch`` all write their documents through
these functions, so that a stage run from Python, from the command line or in a batch
writes the same bytes.

Examples:
    >>> round_document({"r": 0.123456789, "n": 3, "pair": (1.0, float("nan"))})
    {'r': 0.123457, 'n': 3, 'pair': [1.0, None]}
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from ..exceptions import InputError

if TYPE_CHECKING:
    import numpy as np

    from ..contact.params import ContactParams
    from ..trial.record import Trial
    from ..tuning.fit import ContactFit

__all__ = [
    "SIGNIFICANT_DIGITS",
    "contact_params_document",
    "fit_diagnostics",
    "read_contact_params",
    "round_document",
    "trial_summary",
]

SIGNIFICANT_DIGITS = 6
"""Significant digits of every number in a document (the same command prints the same
bytes)."""

_MAX_SOLE_OFFSET_M = 0.15
"""A fitted sole point stays within the fit's search region, a few cm around the sole;
15 cm is more than half a foot."""


def round_document(value: object) -> object:
    """A document with its numbers to 6 significant digits, NaN and infinities as ``None``
    (valid JSON) and tuples as lists.

    Args:
        value: A number, string, ``None``, or a mapping or sequence of them (nested).

    Returns:
        The same structure, rounded; mappings become dicts.
    """
    if isinstance(value, Mapping):
        return {k: round_document(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [round_document(v) for v in value]
    if isinstance(value, bool | int | str) or value is None:
        return value
    number = float(value)  # type: ignore[arg-type]
    if not math.isfinite(number):
        return None
    return float(f"{number:.{SIGNIFICANT_DIGITS}g}")


def trial_summary(trial: Trial) -> dict:
    """The ``"trial"`` object of a trial's documents: name, source, mass, samples, time
    span [s], the feet's events [s], the reference moments' name and the numeric notes.

    Args:
        trial: A [`Trial`][humanbody.trial.record.Trial].
    """
    return {
        "name": trial.name,
        "source": trial.source,
        "body_mass_kg": trial.body_mass_kg,
        "n_samples": trial.n_samples,
        "time_s": [float(trial.time_s[0]), float(trial.time_s[-1])],
        "events": {
            side: {
                "heel_strike_s": trial.events[side].heel_strike_s.tolist(),
                "toe_off_s": trial.events[side].toe_off_s.tolist(),
            }
            for side in ("right", "left")
        },
        "reference": trial.reference_name,
        "notes": {k: v for k, v in trial.notes.items() if isinstance(v, int | float)},
    }


def contact_params_document(contact: ContactParams, sole_offsets_m: np.ndarray) -> dict:
    """The ``"params"`` object: the contact constants and the sole offsets, units in the
    names.

    Args:
        contact: The [`ContactParams`][humanbody.contact.params.ContactParams].
        sole_offsets_m: The (4, 2) sole offsets [m].

    Examples:
        >>> import numpy as np
        >>> from humanbody.contact.params import ContactParams
        >>> contact = ContactParams(5e4, 5e4, 300.0, 300.0)
        >>> params = contact_params_document(contact, np.zeros((4, 2)))
        >>> params["K_y_N_per_m"], params["vertical_exponent"], len(params)
        (50000.0, 1.0, 16)
    """
    from ..tuning.fit import sole_offset_params

    out: dict = contact.to_dict()
    out.update(sole_offset_params(sole_offsets_m))
    return out


def read_contact_params(path: str | os.PathLike[str]) -> tuple[ContactParams, np.ndarray]:
    """The contact and sole offsets of a ``tune --json`` file (its ``"params"`` object).

    The messages name ``--params``, the option that gives the file on the command line;
    the constants are read and checked by
    [`ContactParams.from_dict`][humanbody.contact.params.ContactParams.from_dict].

    Args:
        path: The JSON file.

    Returns:
        ``(ContactParams, (4, 2) sole offsets [m])``.

    Raises:
        InputError: The file cannot be read, is not JSON, lacks a constant, has an unknown
            key or a sole offset beyond 0.15 m.
    """
    import numpy as np

    from ..contact.params import ContactParams
    from ..model.urdf import CONTACT_POINT_NAMES

    path = os.fspath(path)
    try:
        document = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as error:
        raise InputError(f"--params file {path!r} cannot be read: {error.strerror}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InputError(f"--params file {path!r} is not JSON: {error}") from None
    params = document.get("params") if isinstance(document, dict) else None
    if not isinstance(params, dict):
        raise InputError(f'--params file {path!r} has no "params" object')
    offset_keys = [f"{n}_offset_{a}_m" for n in CONTACT_POINT_NAMES for a in "xy"]
    contact = ContactParams.from_dict(
        params, source=f"--params file {path!r}", extra_keys=offset_keys
    )
    offsets = np.zeros((4, 2))
    for i, name in enumerate(CONTACT_POINT_NAMES):
        for j, axis in enumerate("xy"):
            key = f"{name}_offset_{axis}_m"
            value = params.get(key, 0.0)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(f"--params file {path!r}: {key} must be a number, got {value!r}")
            if not math.isfinite(value) or abs(value) > _MAX_SOLE_OFFSET_M:
                raise InputError(
                    f"--params file {path!r}: {key} = {value!r} m; a sole point moves at most"
                    f" {_MAX_SOLE_OFFSET_M:g} m from the sole (the foot is about 0.25 m long)"
                )
            offsets[i, j] = value
    return contact, offsets


def fit_diagnostics(fit: ContactFit, timing: bool = False) -> dict:
    """The ``"diagnostics"`` object of a contact fit: cost, moment weight, evaluations,
    iterations, starts, and with ``timing`` the wall time [s] (not reproducible).

    Args:
        fit: A [`ContactFit`][humanbody.tuning.fit.ContactFit].
        timing: Include ``wall_time_s``.
    """
    diagnostics = {
        "cost": fit.cost,
        "moment_weight": fit.moment_weight,
        "n_evaluations": fit.n_evaluations,
        "n_iterations": fit.n_iterations,
        "n_starts": fit.n_starts,
    }
    if timing:
        diagnostics["wall_time_s"] = fit.wall_time_s
    return diagnostics
