"""Small validators shared by the value objects: each raises `InputError` naming the
field, the value and what is valid.

A bool is not a number here: ``True`` where a float is expected is refused (Python counts
it as 1, so a JSON ``true`` would otherwise become 1 N/m), and so is a string (``"5e4"``
is text, not a number, even if ``float()`` would read it)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from types import MappingProxyType

import numpy as np

from .exceptions import InputError


def _is_bool(value: object) -> bool:
    return isinstance(value, bool | np.bool_)


def _holds_bool(value: object) -> bool:
    """Whether ``value`` is a bool, a bool array or a (nested) sequence holding a bool."""
    if _is_bool(value):
        return True
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "b":
            return True
        return value.dtype == object and any(_holds_bool(item) for item in value.flat)
    if isinstance(value, list | tuple):
        return any(_holds_bool(item) for item in value)
    return False


def finite_float(field: str, value: object) -> float:
    """Return ``value`` as a finite float, or raise naming ``field``.

    Bools and strings are refused although ``float()`` accepts them."""
    if _is_bool(value) or isinstance(value, str | bytes):
        raise InputError(f"{field} must be a number, got {value!r} ({type(value).__name__})")
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{field} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise InputError(f"{field} must be finite, got {value!r}")
    return number


def positive_float(field: str, value: object, unit: str = "") -> float:
    """Return ``value`` as a finite float > 0."""
    number = finite_float(field, value)
    if number <= 0.0:
        raise InputError(f"{field} must be > 0{(' ' + unit) if unit else ''}, got {value!r}")
    return number


def nonnegative_float(field: str, value: object, unit: str = "") -> float:
    """Return ``value`` as a finite float >= 0."""
    number = finite_float(field, value)
    if number < 0.0:
        raise InputError(f"{field} must be >= 0{(' ' + unit) if unit else ''}, got {value!r}")
    return number


def float_in_range(field: str, value: object, low: float, high: float, unit: str = "") -> float:
    """Return ``value`` as a finite float in [low, high]."""
    number = finite_float(field, value)
    if not low <= number <= high:
        raise InputError(
            f"{field} must be between {low:g} and {high:g}{(' ' + unit) if unit else ''},"
            f" got {value!r}"
        )
    return number


def one_of(field: str, value: object, valid: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``valid``."""
    options = tuple(valid)
    if value not in options:
        raise InputError(f"{field} must be one of {', '.join(map(repr, options))}, got {value!r}")
    return str(value)


def finite_array(field: str, value: object, shape: tuple[int | None, ...] | None = None):
    """Return ``value`` as a float array with only finite entries and the given shape
    (``None`` in ``shape`` matches any length). Bool entries are refused."""
    if _holds_bool(value):
        what = repr(value) if _is_bool(value) else f"a {type(value).__name__} holding bools"
        raise InputError(f"{field} must be an array of numbers, not bools, got {what}")
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{field} must be an array of numbers, got {value!r}") from None
    if shape is not None:
        ok = array.ndim == len(shape) and all(
            want is None or want == have for want, have in zip(shape, array.shape, strict=True)
        )
        if not ok:
            want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            raise InputError(f"{field} must have shape {want}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InputError(f"{field} must contain only finite numbers (no NaN or inf)")
    return array


def readonly_array(array: object, dtype: type | None = float) -> np.ndarray:
    """A read-only copy of ``array`` (as ``dtype``; ``None`` keeps the input's), for the
    fields of frozen value objects: a caller's later writes to its own array cannot reach
    the object, and the object's array cannot be written through."""
    out = np.array(array, dtype=dtype, copy=True)
    out.setflags(write=False)
    return out


def readonly_map(
    items: Mapping[str, object], dtype: type | None = float
) -> Mapping[str, np.ndarray]:
    """``items`` as a read-only mapping of [`readonly_array`][humanbody._validate.readonly_array]
    copies."""
    return MappingProxyType({name: readonly_array(value, dtype) for name, value in items.items()})
