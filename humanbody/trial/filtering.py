"""Low-pass filtering of coordinates exactly as OpenSim's InverseDynamicsTool does it.

With ``lowpass_cutoff_frequency_for_coordinates`` >= 0 in its setup, OpenSim's
InverseDynamicsTool (``OpenSim/Tools/InverseDynamicsTool.cpp``, ``run``) calls, on the
coordinates storage, ``pad(size/2)`` then ``lowpassIIR(cutoff)``, converts degrees to
radians, and fits quintic GCV splines (``GCVSplineSet(5, ...)``) that the solver evaluates
and differentiates. What these steps do (``OpenSim/Common/Storage.cpp`` and
``OpenSim/Common/Signal.cpp`` of opensim-core, read for this implementation):

1. **Pad** (``Storage::pad`` → ``Signal::Pad``): ``n // 2`` samples are prepended and
   appended by reflecting the signal about its end points and negating it (an odd
   reflection, ``2·x[0] − x[k]`` before and ``2·x[−1] − x[−1−k]`` after), which keeps the
   value and the slope continuous at both ends. The time column is padded the same way, so a
   uniform grid simply continues past both ends.
2. **Resample if not uniform** (``Storage::lowpassIIR``): with ``dt_min`` the smallest
   step and ``dt_avg`` the mean step of the padded time, if ``dt_avg − dt_min`` exceeds
   ``SimTK::Eps`` (2.2e-16, the double epsilon) every column is replaced by its quintic
   *interpolating* natural spline (``Storage::resample(dt_min, 5)``: GCVSPL with zero error
   variance) sampled at ``t0, t0 + dt_min, t0 + 2·dt_min, ...`` (the step added
   repeatedly) up to the last time. Times printed with 8 decimals, as in every OpenSim
   ``.mot``, are never exactly uniform, so this step runs on real files: the filtered
   storage lives on a grid that drifts from the file's times by up to about 1e-6 s. The
   grid is capped at 100 000 steps (``Storage::MAX_RESAMPLE_SIZE``).
3. **Filter** (``Signal::LowpassIIR``): a 3rd-order Butterworth low-pass, designed with the
   bilinear transform and frequency prewarping (``wa = tan(π·fc·dt)``; the same
   coefficients as ``scipy.signal.butter(3, fc / (fs/2))``), run forward over the whole
   padded signal, then backward over the result (zero phase, magnitude ``|H|²`` of the
   3rd-order design, −6 dB at the cutoff). Each pass starts with its first three outputs
   equal to its inputs. OpenSim lowers a cutoff at or above Nyquist to 0.49·fs with a
   warning; here that is an error.

[`pad_and_lowpass_like_opensim`][humanbody.trial.filtering.pad_and_lowpass_like_opensim] returns
steps 1-3: the padded (possibly resampled) grid and the filtered values, what OpenSim's storage
holds afterwards. [`lowpass_like_opensim`][humanbody.trial.filtering.lowpass_like_opensim] returns
the filtered signal at the caller's own times, as OpenSim's quintic coordinate splines give it
(natural quintic interpolation of the filtered grid, exact at the grid's own times).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import make_interp_spline
from scipy.signal import lfilter, lfiltic

from .._validate import positive_float
from ..exceptions import InputError

__all__ = [
    "MIN_SAMPLES",
    "OPENSIM_FILTER_ORDER",
    "butterworth3_coefficients",
    "lowpass_like_opensim",
    "pad_and_lowpass_like_opensim",
]

OPENSIM_FILTER_ORDER = 3
"""Order of OpenSim's ``Signal::LowpassIIR`` Butterworth design (each of its two passes)."""

MIN_SAMPLES = 6
"""Fewest samples accepted: padded to 2·(n//2) + n >= 12, the fewest points OpenSim's
quintic GCV spline accepts (twice its order)."""

_SIMTK_EPS = float(np.finfo(float).eps)  # SimTK::Eps, the uniform-grid test of lowpassIIR
_MAX_RESAMPLE_SIZE = 100_000  # Storage::MAX_RESAMPLE_SIZE
_NYQUIST_SLACK = 1e-9
_QUINTIC = 5
# GCVSPL's natural spline of degree 2m − 1 = 5 has zero derivatives of orders m .. 2m − 2
# (3 and 4) at both ends: it continues as a quadratic outside the data.
_NATURAL_ORDERS = (3, 4)


def butterworth3_coefficients(cutoff_hz: float, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients of OpenSim's 3rd-order low-pass Butterworth (``Signal::LowpassIIR``).

    Bilinear transform of ``1 / ((s + 1)(s² + s + 1))`` with the cutoff prewarped:
    ``wa = tan(π·fc·dt)``.

    Args:
        cutoff_hz: Cutoff frequency [Hz], > 0 and below the Nyquist frequency 1/(2·dt).
        dt_s: Sampling interval [s], > 0.

    Returns:
        ``(b, a)`` for ``a[0]·y[i] = Σ b[j]·x[i−j] − Σ_{j>0} a[j]·y[i−j]``, each of length
        4, ``a[0] = 1`` (scipy's naming: ``b`` numerator, ``a`` denominator).

    Raises:
        InputError: A non-positive argument, or a cutoff at or above Nyquist.
    """
    fc = positive_float("cutoff_hz", cutoff_hz, "Hz")
    dt = positive_float("dt_s", dt_s, "s")
    _check_nyquist(fc, 1.0 / dt)
    wa = np.tan(np.pi * fc * dt)  # tan(ωc·T/2) with ωc = 2π·fc
    wa2, wa3 = wa * wa, wa * wa * wa
    denominator = (wa + 1.0) * (wa2 + wa + 1.0)
    b = np.array([wa3, 3.0 * wa3, 3.0 * wa3, wa3]) / denominator
    a = np.array(
        [
            1.0,
            (3.0 * wa3 + 2.0 * wa2 - 2.0 * wa - 3.0) / denominator,
            (3.0 * wa3 - 2.0 * wa2 - 2.0 * wa + 3.0) / denominator,
            (wa - 1.0) * (wa2 - wa + 1.0) / denominator,
        ]
    )
    return b, a


def _check_nyquist(cutoff_hz: float, sample_rate_hz: float) -> None:
    # The slack refuses a cutoff at Nyquist whatever the last bits of the times make of the
    # rate (k/60 s gives steps a few ulps below 1/60 s).
    if cutoff_hz >= 0.5 * sample_rate_hz * (1.0 - _NYQUIST_SLACK):
        raise InputError(
            f"cutoff_hz ({cutoff_hz:g} Hz) must be below the Nyquist frequency"
            f" {0.5 * sample_rate_hz:g} Hz of the sampling rate {sample_rate_hz:g} Hz"
            " (OpenSim would silently lower it to 0.49 × the sampling rate)"
        )


def _validate(time_s: object, values: object) -> tuple[np.ndarray, np.ndarray, bool]:
    try:
        t = np.asarray(time_s, dtype=float)
        x = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError("time_s and values must be arrays of numbers") from None
    if t.ndim != 1:
        raise InputError(f"time_s must have shape (n,), got {t.shape}")
    if t.size < MIN_SAMPLES:
        raise InputError(
            f"time_s has {t.size} samples; OpenSim's filter and splines need at least"
            f" {MIN_SAMPLES}"
        )
    one_d = x.ndim == 1
    if one_d:
        x = x[:, None]
    if x.ndim != 2 or x.shape[0] != t.size:
        raise InputError(
            f"values must have shape (n,) or (n, k) with n = len(time_s) = {t.size},"
            f" got {np.shape(values)}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise InputError("time_s and values must contain only finite numbers (no NaN or inf)")
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        i = int(np.argmax(steps <= 0.0))
        raise InputError(
            f"time_s must increase strictly; sample {i + 1} ({t[i + 1]!r} s) does not come"
            f" after sample {i} ({t[i]!r} s)"
        )
    return t, x, one_d


def _pad(signal: np.ndarray, size: int) -> np.ndarray:
    """Odd reflection about both end points (``Signal::Pad``), along axis 0."""
    before = 2.0 * signal[0] - signal[size:0:-1]
    after = 2.0 * signal[-1] - signal[-2 : -2 - size : -1]
    return np.concatenate([before, signal, after], axis=0)


def _natural_quintic(t: np.ndarray, x: np.ndarray):
    zero = np.zeros(x.shape[1:])
    ends = [(order, zero) for order in _NATURAL_ORDERS]
    return make_interp_spline(t, x, k=_QUINTIC, bc_type=(ends, ends), axis=0)


def _one_pass(b: np.ndarray, a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """One causal pass of the recursion, the first three outputs equal to the inputs."""
    y = np.empty_like(x)
    y[:3] = x[:3]
    state = np.stack([lfiltic(b, a, y[2::-1, j], x[2::-1, j]) for j in range(x.shape[1])], axis=1)
    y[3:], _ = lfilter(b, a, x[3:], axis=0, zi=state)
    return y


def pad_and_lowpass_like_opensim(
    time_s: np.ndarray, values: np.ndarray, cutoff_hz: float
) -> tuple[np.ndarray, np.ndarray]:
    """OpenSim's ``Storage::pad(n/2)`` then ``Storage::lowpassIIR(cutoff_hz)``.

    Args:
        time_s: Sample times [s], shape (n,), strictly increasing, n >=
            [`MIN_SAMPLES`][humanbody.trial.filtering.MIN_SAMPLES].
        values: Samples, shape (n,) or (n, k); columns are filtered independently.
        cutoff_hz: Cutoff [Hz], > 0 and below half the sampling rate 1/dt_min.

    Returns:
        ``(grid_time_s, filtered)``: the padded time (resampled at the smallest step when
        the padded time is not uniform to within 2.2e-16 s, see the module notes), shape
        (m,), and the filtered values on it, shape (m,) or (m, k). This is what OpenSim's
        storage holds after the two calls, padding included.

    Raises:
        InputError: Too few samples, non-finite or non-increasing time, mismatched shapes,
            or a cutoff not in (0, Nyquist).
    """
    t, x, one_d = _validate(time_s, values)
    fc = positive_float("cutoff_hz", cutoff_hz, "Hz")
    pad = t.size // 2
    t_grid = _pad(t, pad)
    x_grid = _pad(x, pad)

    dt_min = float(np.min(np.diff(t_grid)))
    if dt_min < _SIMTK_EPS:
        raise InputError(f"time_s steps of {dt_min!r} s are too small to filter")
    dt_avg = (t_grid[-1] - t_grid[0]) / (t_grid.size - 1)
    _check_nyquist(fc, 1.0 / dt_min)
    if dt_avg - dt_min > _SIMTK_EPS:
        span = t_grid[-1] - t_grid[0]
        if span / dt_min > _MAX_RESAMPLE_SIZE:
            dt_min = span / _MAX_RESAMPLE_SIZE
            _check_nyquist(fc, 1.0 / dt_min)
        # x += dt, repeated: add.accumulate adds in sequence, as OpenSim's loop does.
        count = int(span / dt_min) + 2
        steps = np.full(count, dt_min)
        steps[0] = t_grid[0]
        candidates = np.add.accumulate(steps)
        new_t = candidates[candidates <= t_grid[-1]]
        x_grid = _natural_quintic(t_grid, x_grid)(new_t)
        t_grid = new_t

    b, a = butterworth3_coefficients(fc, dt_min)
    forward = _one_pass(b, a, x_grid)
    filtered = _one_pass(b, a, forward[::-1])[::-1]
    filtered = np.ascontiguousarray(filtered)
    return t_grid, (filtered[:, 0] if one_d else filtered)


def lowpass_like_opensim(time_s: np.ndarray, values: np.ndarray, cutoff_hz: float) -> np.ndarray:
    """Low-pass ``values`` as OpenSim's InverseDynamicsTool does, at the same times.

    Pads, resamples if the time is not uniform, filters with OpenSim's forward-backward
    3rd-order Butterworth
    ([`pad_and_lowpass_like_opensim`][humanbody.trial.filtering.pad_and_lowpass_like_opensim]),
    then evaluates the natural quintic interpolating spline of the filtered grid at ``time_s``: the
    value OpenSim's quintic coordinate spline has at those times. When no resampling was needed the
    grid contains ``time_s`` and the result is the filtered samples themselves.

    Args:
        time_s: Sample times [s], shape (n,), strictly increasing, n >=
            [`MIN_SAMPLES`][humanbody.trial.filtering.MIN_SAMPLES].
        values: Samples, shape (n,) or (n, k), any unit (the filter is linear).
        cutoff_hz: Cutoff [Hz], > 0 and below half the sampling rate.

    Returns:
        The filtered values, the shape of ``values``.

    Raises:
        InputError: As
            [`pad_and_lowpass_like_opensim`][humanbody.trial.filtering.pad_and_lowpass_like_opensim].
    """
    t, x, one_d = _validate(time_s, values)
    grid_t, filtered = pad_and_lowpass_like_opensim(t, x, cutoff_hz)
    pad = t.size // 2
    inside = grid_t[pad : pad + t.size]
    if inside.size == t.size and np.array_equal(inside, t):
        out = filtered[pad : pad + t.size]
    else:
        out = _natural_quintic(grid_t, filtered)(t)
    out = np.array(out, dtype=float)
    return out[:, 0] if one_d else out
