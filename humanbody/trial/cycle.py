"""Signals over one gait cycle: the other leg by a half-stride shift, and resampling to 0–100 %.

[`shift_half_stride`][humanbody.trial.cycle.shift_half_stride] gives, by bilateral symmetry,
the other leg's signal from the measured one's (a periodic spline or linear interpolation
over the stride); [`resample_cycle`][humanbody.trial.cycle.resample_cycle] puts samples on a
grid of cycle percentages so that strides of different lengths compare point by point.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.interpolate import CubicSpline

from .._validate import finite_array, finite_float, one_of
from ..exceptions import InputError
from .phases import _PCT_EPS

__all__ = ["resample_cycle", "shift_half_stride"]


def shift_half_stride(
    values: object,
    *,
    method: str = "spline",
    detrend: bool = True,
    fraction: float = 0.5,
) -> np.ndarray:
    """Shift a signal sampled over one stride by half a stride (the other leg).

    By bilateral symmetry the left leg at a time t of the right stride is the right leg at
    t + T/2 (T the stride time); a half-period shift is the same forwards or backwards. For
    Winter's stride (69 intervals) that is 34.5 frames, between two samples, so the signal
    is interpolated over the stride as a periodic function.

    Interpolation: ``"spline"`` (default) is a periodic cubic spline (C², error O(h⁴):
    about 1e-6 of the amplitude for the first harmonic of a 70-sample stride). ``"linear"``
    is periodic linear interpolation; at a half-sample offset it is a two-point average that
    damps harmonic k by cos(πk/69) (3 % at k = 5, 10 % at k = 10, where heel-strike
    transients and the foot angle still have content), but it never overshoots: use it for
    signals with corners, such as ground forces that drop to zero, where a spline rings.

    Non-periodic ends: with ``detrend=True`` the end-to-end difference ``values[-1] −
    values[0]`` is treated as a linear trend that stays in place and only the periodic
    remainder is shifted. For a lab-frame position this trend is the forward progression
    (stride length), so the result is the other leg in the same lab frame; for an angle it
    spreads Winter's small non-closure (HAT 1.5°, foot 1.8°) over the stride. With
    ``detrend=False`` the last sample is replaced by the first (the period closes at the
    first sample): use this when the last sample is not the signal's value, e.g. the
    vertical GRF of Winter's frame 97, which is 0 because the next stance was not recorded.

    Examples:
        >>> phase = np.linspace(0.0, 1.0, 70)
        >>> shifted = shift_half_stride(np.sin(2 * np.pi * phase))
        >>> bool(np.allclose(shifted, -np.sin(2 * np.pi * phase), atol=1e-5))
        True

    Args:
        values: Samples at equal time steps from a heel contact to the next one, both
            included (Winter: frames 28..97, 70 samples), shape (n, ...) with n ≥ 4.
        method: ``"spline"`` or ``"linear"``.
        detrend: Keep the end-to-end linear trend in place (see above).
        fraction: Shift as a fraction of the stride; the result at stride phase s is the
            periodic part at s + fraction. 0.5 gives the other leg; 1.0 is the identity.

    Returns:
        Array of the shape of ``values``.

    Raises:
        InputError: Non-finite values, fewer than 4 samples or an unknown method.
    """
    one_of("method", method, ("spline", "linear"))
    shift = finite_float("fraction", fraction)
    y = finite_array("values", values)
    if y.ndim == 0 or y.shape[0] < 4:
        raise InputError(f"values must have at least 4 samples along axis 0, got shape {y.shape}")
    n_samples = y.shape[0]
    flat = y.reshape(n_samples, -1)
    phase = np.linspace(0.0, 1.0, n_samples)
    if detrend:
        trend = flat[0] + np.outer(phase, flat[-1] - flat[0])
    else:
        trend = np.broadcast_to(flat[0], flat.shape)
    periodic = flat - trend
    periodic[-1] = periodic[0]  # exact closure (already so up to rounding when detrending)
    query = np.mod(phase + shift, 1.0)
    if method == "spline":
        # The spline is linear in its samples: one cached matrix per (n, fraction) instead
        # of a spline fit per call; the last sample equals the first and is not read.
        shifted = _spline_shift_matrix(n_samples, shift) @ periodic[:-1]
    else:
        position = query * (n_samples - 1)
        left = np.minimum(np.floor(position).astype(int), n_samples - 2)
        weight = (position - left)[:, None]
        shifted = periodic[left] * (1.0 - weight) + periodic[left + 1] * weight
    if detrend:
        shifted = shifted + trend
    else:
        shifted = shifted + flat[0]
    return shifted.reshape(y.shape)


@functools.lru_cache(maxsize=32)
def _spline_shift_matrix(n_samples: int, fraction: float) -> np.ndarray:
    """(n, n − 1) map from the first n − 1 samples of a periodic signal (the n-th closes
    the period) to its periodic cubic spline at the shifted phases of shift_half_stride."""
    phase = np.linspace(0.0, 1.0, n_samples)
    # Column j: the periodic signal that is 1 at sample j (and at n − 1 when j = 0).
    basis = np.eye(n_samples, n_samples - 1)
    basis[-1, 0] = 1.0
    query = np.mod(phase + fraction, 1.0)
    matrix = CubicSpline(phase, basis, bc_type="periodic", axis=0)(query)
    matrix.setflags(write=False)
    return matrix


def resample_cycle(cycle_pct: object, values: object, n_points: int = 101) -> np.ndarray:
    """Linearly interpolate ``values`` onto the grid ``np.linspace(0, 100, n_points)`` [%].

    Exact for signals linear in the cycle percentage. NaN samples (e.g. the centre of
    pressure off the ground) propagate only to grid points that need them.

    Examples:
        >>> resample_cycle([0.0, 40.0, 100.0], [0.0, 4.0, 10.0], n_points=5).tolist()
        [0.0, 2.5, 5.0, 7.5, 10.0]

    Args:
        cycle_pct: Strictly increasing cycle percentages of the samples [%], shape (n,);
            must cover 0-100 (no extrapolation).
        values: Samples, shape (n, ...).
        n_points: Number of grid points, ≥ 2 (101 gives 1 % steps).

    Returns:
        Array of shape (n_points, ...).

    Raises:
        InputError: Mismatched lengths, non-increasing or too short ``cycle_pct``.
    """
    pct = finite_array("cycle_pct", cycle_pct, (None,))
    if pct.shape[0] < 2 or np.any(np.diff(pct) <= 0.0):
        raise InputError("cycle_pct must have at least 2 strictly increasing samples")
    if pct[0] > _PCT_EPS or pct[-1] < 100.0 - _PCT_EPS:
        raise InputError(
            f"cycle_pct must cover 0 to 100 %, got {pct[0]:g} to {pct[-1]:g} (no extrapolation)"
        )
    if isinstance(n_points, bool) or not isinstance(n_points, int | np.integer) or n_points < 2:
        raise InputError(f"n_points must be an integer >= 2, got {n_points!r}")
    try:
        y = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"values must be an array of numbers, got {values!r}") from None
    if y.ndim == 0 or y.shape[0] != pct.shape[0]:
        raise InputError(
            f"values must have {pct.shape[0]} samples along axis 0 like cycle_pct, got {y.shape}"
        )
    grid = np.linspace(0.0, 100.0, int(n_points))
    right = np.clip(np.searchsorted(pct, grid, side="right"), 1, pct.shape[0] - 1)
    left = right - 1
    weight = (grid - pct[left]) / (pct[right] - pct[left])
    weight = weight.reshape((-1,) + (1,) * (y.ndim - 1))
    low, high = y[left], y[right]
    # Skip the far neighbour when the weight is exactly 0 or 1 so a NaN there stays out.
    blended = np.where(
        weight == 0.0, low, np.where(weight == 1.0, high, low + weight * (high - low))
    )
    return blended
