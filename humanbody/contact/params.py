"""The constants of the contact law, their plausible ranges, and their file form.

[`ContactParams`][humanbody.contact.params.ContactParams] holds the per-point constants of
[`law`][humanbody.contact.law], each checked against
[`CONTACT_RANGES`][humanbody.contact.params.CONTACT_RANGES] (the physical reason of every range
is beside it and in the error message).
[`ContactParams.to_dict`][humanbody.contact.params.ContactParams.to_dict] and
[`ContactParams.from_dict`][humanbody.contact.params.ContactParams.from_dict] are the one
serialisation of the constants: the ``"params"`` object of ``humanbody inverse --json`` and of
``tune --json``, read back by ``humanbody inverse --params``.

Examples:
    >>> p = ContactParams(3e4, 2e4, 200.0, 100.0, friction_coefficient=0.25)
    >>> p.to_dict()["K_y_N_per_m"], ContactParams.from_dict(p.to_dict()) == p
    (20000.0, True)
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from types import MappingProxyType

import numpy as np

from .._validate import finite_float, positive_float
from ..exceptions import InputError

__all__ = [
    "CONTACT_RANGES",
    "DEFAULT_REFERENCE_DEPTH_M",
    "SPRING_DAMPER_KEYS",
    "ContactParams",
]

DEFAULT_REFERENCE_DEPTH_M = 0.01
"""Reference depth δ₀ of the power-law vertical spring [m] ([`law`][humanbody.contact.law])."""
_MAX_VERTICAL_EXPONENT = 3.0
SPRING_DAMPER_KEYS = ("K_x_N_per_m", "K_y_N_per_m", "D_x_Ns_per_m", "D_y_Ns_per_m")
"""The four spring-damper constants, the keys a parameter mapping must hold."""


def _vertical_law(exponent: object, reference_depth_m: object) -> tuple[float, float]:
    """Validated (n, δ₀) of the vertical spring: n in (0, 3], δ₀ > 0 [m]."""
    n = positive_float("vertical_exponent", exponent)
    if n > _MAX_VERTICAL_EXPONENT:
        raise InputError(
            f"vertical_exponent must be in (0, {_MAX_VERTICAL_EXPONENT:g}], got {exponent!r}"
        )
    return n, positive_float("reference_depth_m", reference_depth_m, "m")


CONTACT_RANGES = MappingProxyType(
    {
        # 1 N/m is humanbody.tuning.fit's floor: a point carrying 1 N per metre of slide is no
        # horizontal contact at all; the Winter fit with friction gives 23 N/m
        # (docs/inverse.md), μ doing the work. K_x = 0 has no slip law (x₀ = x + F_x/K_x).
        "K_x_N_per_m": (1.0, 1.0e7),
        # Below 100 N/m per point the 8 sole points carry a 700 N body only 0.9 m deep (a
        # leg's length): no contact. Above 1e7 N/m 4 points carry body weight less than
        # 0.1 mm deep (18 µm), far below the millimetre accuracy of the model's sole
        # heights: a unit mistake, not a floor (K = 1e12 gave reactions of 4.5e7 BW).
        # The same upper bound for K_x, also humanbody.tuning.fit's.
        "K_y_N_per_m": (1.0e2, 1.0e7),
        # 1e5 N·s/m is the critical damping 2·sqrt(K·m) of 250 kg on the stiffest allowed
        # spring (1e7 N/m): more is overdamped whatever K. 0 is valid (the Winter fit's D_y
        # is 0, docs/inverse.md).
        "D_x_Ns_per_m": (0.0, 1.0e5),
        "D_y_Ns_per_m": (0.0, 1.0e5),
        # The floor of the lab, in the world (lab) frame whose origin is on or near it: 10 m
        # away is a unit mistake (millimetres given as metres), not a floor.
        "ground_height_m": (-10.0, 10.0),
        # Wet ice is about 0.02-0.05 and rubber on dry concrete about 1; μ = 0 (no
        # horizontal force at all) is no floor anyone walks on; 3 is
        # humanbody.tuning.fit's upper bound.
        "friction_coefficient": (0.01, 3.0),
        # A depth the sole reaches: from 0.1 mm to 10 cm (deeper is sand, not a floor).
        "reference_depth_m": (1.0e-4, 0.1),
    }
)
"""Plausible ranges of the contact constants, per point: a value outside is a unit or sign
mistake, not a floor (the ``--params`` files, the API)."""
_UNITS = MappingProxyType(
    {
        "K_x_N_per_m": "N/m",
        "K_y_N_per_m": "N/m",
        "D_x_Ns_per_m": "N·s/m",
        "D_y_Ns_per_m": "N·s/m",
        "ground_height_m": "m",
        "friction_coefficient": "",
        "reference_depth_m": "m",
    }
)
_REASONS = MappingProxyType(
    {
        "K_x_N_per_m": "per point; below 1 N/m is no horizontal contact, above 1e7 N/m a"
        " sole would hold body weight within 0.1 mm",
        "K_y_N_per_m": "per point; below 1e2 N/m the soles would sink a leg's length under"
        " body weight, above 1e7 N/m they would carry it within 0.1 mm",
        "D_x_Ns_per_m": "per point; 1e5 N·s/m overdamps 250 kg on the stiffest allowed spring",
        "D_y_Ns_per_m": "per point; 1e5 N·s/m overdamps 250 kg on the stiffest allowed spring",
        "ground_height_m": "the lab floor in the lab frame; 10 m away is a unit mistake",
        "friction_coefficient": "wet ice is about 0.02, rubber on dry concrete about 1",
        "reference_depth_m": "a depth a sole reaches on a floor",
    }
)


def _in_contact_range(field: str, value: object) -> float:
    """``value`` as a float within ``CONTACT_RANGES``, else an error with the reason."""
    low, high = CONTACT_RANGES[field]
    unit = _UNITS[field]
    number = finite_float(field, value)
    if not low <= number <= high:
        raise InputError(
            f"{field} must be between {low:g} and {high:g}{(' ' + unit) if unit else ''}"
            f" ({_REASONS[field]}), got {value!r}"
        )
    return number


@dataclass(frozen=True)
class ContactParams:
    """Constants of the contact law, the same for every point (per point, not per foot).

    Every number is checked against the ranges of
    [`CONTACT_RANGES`][humanbody.contact.params.CONTACT_RANGES] (bools and strings are not
    numbers); the physical reason of each range is in the error message and beside the
    constant.

    Attributes:
        K_x_N_per_m: Horizontal stiffness per point in [N/m], 1 to 1e7.
        K_y_N_per_m: Vertical stiffness per point in [N/m], 1e2 to 1e7.
        D_x_Ns_per_m: Horizontal damping per point in [N·s/m], 0 to 1e5.
        D_y_Ns_per_m: Vertical damping per point in [N·s/m], 0 to 1e5.
        ground_height_m: Height y_g of the ground in the world frame in [m], −10 to 10.
        friction_coefficient: Coulomb coefficient μ (0.01 to 3) of the slipping anchor, or
            ``None`` for the paper's pure anchored spring.
        clamp_adhesion: Clamp F_y at >= 0 and zero F_x of unloaded points.
        vertical_exponent: Exponent n in (0, 3] of the vertical spring; 1 is the paper's
            linear eq. 1, other values the power law of [`law`][humanbody.contact.law] (not
            the paper's law).
        reference_depth_m: Reference depth δ₀ of the power law in [m], 1e-4 to 0.1; it only
            sets the scale of K_y and has no effect when ``vertical_exponent`` is 1.

    Examples:
        >>> ContactParams(5e4, 5e4, 300.0, 300.0).friction_coefficient is None
        True
        >>> ContactParams(5e4, 1e12, 300.0, 300.0)
        Traceback (most recent call last):
        ...
        humanbody.exceptions.InputError: K_y_N_per_m must be between 100 and 1e+07 N/m ...
    """

    K_x_N_per_m: float
    K_y_N_per_m: float
    D_x_Ns_per_m: float
    D_y_Ns_per_m: float
    ground_height_m: float = 0.0
    friction_coefficient: float | None = None
    clamp_adhesion: bool = True
    vertical_exponent: float = 1.0
    reference_depth_m: float = DEFAULT_REFERENCE_DEPTH_M

    def __post_init__(self) -> None:
        checked = {
            name: _in_contact_range(name, getattr(self, name))
            for name in (*SPRING_DAMPER_KEYS, "ground_height_m")
        }
        if self.friction_coefficient is not None:
            checked["friction_coefficient"] = _in_contact_range(
                "friction_coefficient", self.friction_coefficient
            )
        if not isinstance(self.clamp_adhesion, bool | np.bool_):
            raise InputError(f"clamp_adhesion must be True or False, got {self.clamp_adhesion!r}")
        checked["clamp_adhesion"] = bool(self.clamp_adhesion)
        checked["vertical_exponent"], _ = _vertical_law(
            self.vertical_exponent, self.reference_depth_m
        )
        checked["reference_depth_m"] = _in_contact_range(
            "reference_depth_m", self.reference_depth_m
        )
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def to_dict(self) -> dict[str, float | bool | None]:
        """The constants as a JSON-ready mapping, units in the keys.

        The file form read back by [`from_dict`][humanbody.contact.params.ContactParams.from_dict]:
        every field in order, except ``clamp_adhesion``, written only when it is not the
        default ``True``.

        Examples:
            >>> tuple(ContactParams(3e4, 2e4, 200.0, 100.0).to_dict())[4:]
            ('ground_height_m', 'friction_coefficient', 'vertical_exponent', 'reference_depth_m')
        """
        out: dict[str, float | bool | None] = {
            f.name: getattr(self, f.name) for f in fields(self) if f.name != "clamp_adhesion"
        }
        if not self.clamp_adhesion:
            out["clamp_adhesion"] = False
        return out

    @classmethod
    def from_dict(
        cls,
        mapping: Mapping[str, object],
        *,
        source: str = "contact parameters",
        extra_keys: Iterable[str] = (),
    ) -> ContactParams:
        """The constants of a mapping written by
        [`to_dict`][humanbody.contact.params.ContactParams.to_dict] (or by hand).

        The four spring-damper constants are required; ``ground_height_m`` (default 0),
        ``friction_coefficient`` (default ``None``), ``clamp_adhesion`` (default ``True``),
        ``vertical_exponent`` (default 1: files written before the power law have the
        paper's linear law) and ``reference_depth_m`` are optional. Every value is checked
        as the constructor checks it.

        Args:
            mapping: Key → value, as read from JSON.
            source: What the mapping is, for the error messages (e.g. ``"--params file
                'tune.json'"``).
            extra_keys: Keys the caller reads itself: allowed here, and listed among the
                valid keys of the error message for an unknown one.

        Returns:
            The contact constants.

        Raises:
            InputError: A key is missing or unknown (the message suggests the nearest valid
                one), or a value is not valid (the message names the key).

        Examples:
            >>> ContactParams.from_dict({"K_x_N_per_m": 3e4, "K_y_N_per_M": 2e4})
            Traceback (most recent call last):
            ...
            humanbody.exceptions.InputError: contact parameters lacks K_y_N_per_m, ...
        """
        if not isinstance(mapping, Mapping):
            raise InputError(f"{source} must be a mapping of keys to values, got {mapping!r}")
        missing = [k for k in SPRING_DAMPER_KEYS if k not in mapping]
        if missing:
            raise InputError(f"{source} lacks {', '.join(missing)}")
        known = {f.name for f in fields(cls)} | set(extra_keys)
        for key in mapping:
            if key not in known:
                close = difflib.get_close_matches(str(key), sorted(known), n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise InputError(
                    f"{source}: unknown key {key!r}{hint} (valid: {', '.join(sorted(known))})"
                )
        own = {f.name for f in fields(cls)}
        try:
            return cls(**{k: v for k, v in mapping.items() if k in own})
        except InputError as error:
            raise InputError(f"{source}: {error}") from None
