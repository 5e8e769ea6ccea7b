"""Tests of humanbody.trial.filtering: the coordinates' low-pass filter of OpenSim's
InverseDynamicsTool.

The key reference is OpenSim itself, run in the same session on the same data:
``Storage.pad(size // 2)`` then ``Storage.lowpassIIR(cutoff)`` (the calls of
``InverseDynamicsTool::run``), and ``GCVSplineSet(5, storage)`` for the values at the
file's own times. The analytic references are the digital Butterworth magnitude |H|² of a
forward-backward 3rd-order design, a constant, and a straight line.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import scipy.signal
from opensim_peer import require_opensim

from humanbody.exceptions import InputError
from humanbody.io.storage import Storage, read_storage, write_storage
from humanbody.trial.filtering import (
    MIN_SAMPLES,
    butterworth3_coefficients,
    lowpass_like_opensim,
    pad_and_lowpass_like_opensim,
)

DATA = Path(str(resources.files("humanbody").joinpath("data", "opensim_subject01_walk1")))
IK = DATA / "subject01_walk1_ik.mot"
CUTOFF_HZ = 6.0  # the shipped setup's lowpass_cutoff_frequency_for_coordinates
# Agreement with OpenSim, as a fraction of each column's range (at least 1 unit): the two
# implementations differ only in rounding order (scipy's lfilter state form against
# OpenSim's direct recursion, a banded B-spline solve against GCVSPL), measured 1e-13;
# 1e-8 leaves room for other compilers and BLAS and is still 1e-5 of the 1e-3 error that a
# missed resampling step (1e-6 s time drift × 300 °/s) would make.
OPENSIM_RELATIVE_TOLERANCE = 1e-8
# The pipeline's times are the same IEEE additions in both (2·t0 − t, then t += dt); 1e-12 s
# only allows a compiler's reordering or fused multiply-add.
TIME_TOLERANCE_S = 1e-12


def opensim_columns(opensim, sto):
    times = opensim.ArrayDouble()
    sto.getTimeColumn(times)
    time = np.array([times.get(i) for i in range(times.getSize())])
    n_columns = sto.getColumnLabels().getSize() - 1
    columns = []
    for j in range(n_columns):
        # By index: getDataColumn(label, ...) has a startTime=0 default that drops t < 0,
        # and the padding reaches before t = 0.
        column = opensim.ArrayDouble()
        sto.getDataColumn(j, column)
        columns.append([column.get(i) for i in range(column.getSize())])
    return time, np.array(columns).T


def opensim_filter(opensim, path: Path, cutoff_hz: float):
    """OpenSim's filtered storage (grid time, values) and its quintic splines."""
    sto = opensim.Storage(str(path))
    sto.pad(sto.getSize() // 2)
    sto.lowpassIIR(cutoff_hz)
    time, values = opensim_columns(opensim, sto)
    return time, values, opensim.GCVSplineSet(5, sto)


def scale(values: np.ndarray) -> np.ndarray:
    return np.maximum(np.ptp(values, axis=0), 1.0)


# --- against OpenSim ---------------------------------------------------------------------


def test_shipped_coordinates_match_opensim_filter():
    opensim = require_opensim()
    ik = read_storage(IK)
    their_t, their_values, splines = opensim_filter(opensim, IK, CUTOFF_HZ)

    grid_t, ours = pad_and_lowpass_like_opensim(ik.time_s, ik.values, CUTOFF_HZ)
    # OpenSim resamples this file (its 8-decimal times are not exactly uniform): the same
    # 145-row grid, drifting from the file's times by up to 1e-6 s.
    assert grid_t.shape == their_t.shape == (145,)
    np.testing.assert_allclose(grid_t, their_t, rtol=0, atol=TIME_TOLERANCE_S)
    assert 1e-7 < np.max(np.abs(grid_t[36:109] - ik.time_s)) < 1e-5
    tolerance = OPENSIM_RELATIVE_TOLERANCE * scale(ik.values)
    assert np.all(np.abs(ours - their_values) <= tolerance)
    inside = (their_t >= ik.time_s[0] - 1e-9) & (their_t <= ik.time_s[-1] + 1e-9)
    assert inside.sum() == 72  # the drift pushes t = 0.4 s just before the first sample
    assert np.all(np.abs(ours[inside] - their_values[inside]) <= tolerance)

    # At the file's own times: OpenSim's quintic coordinate splines against ours.
    at_file_times = lowpass_like_opensim(ik.time_s, ik.values, CUTOFF_HZ)
    theirs = np.array(
        [[splines.evaluate(j, 0, t) for j in range(len(ik.labels))] for t in ik.time_s]
    )
    assert np.all(np.abs(at_file_times - theirs) <= tolerance)
    # The filter does something: the knee loses more than 0.01° somewhere.
    knee = ik.labels.index("knee_angle_r")
    assert np.max(np.abs(at_file_times[:, knee] - ik.values[:, knee])) > 0.01


@pytest.mark.parametrize(
    ("seed", "rate_hz", "cutoff_hz", "n", "drop", "resampled"),
    [
        (1, 64.0, 6.0, 80, None, False),  # k/64: exact steps
        (2, 100.0, 3.0, 101, None, False),  # k/100 in decimal: steps 2.1e-16 s apart, < eps
        (3, 100.0, 12.0, 64, None, False),
        (4, 600.0, 20.0, 301, None, True),  # times printed to 10 digits: not uniform
        (5, 60.0, 6.0, 73, 40, True),  # a dropped frame
        (6, 120.0, 30.0, 50, None, True),
    ],
)
def test_random_signals_match_opensim(tmp_path, seed, rate_hz, cutoff_hz, n, drop, resampled):
    opensim = require_opensim()
    rng = np.random.default_rng(seed)
    time_s = 0.25 + np.arange(n) / rate_hz
    values = np.column_stack(
        [np.cumsum(rng.normal(size=n)), rng.normal(size=n), 50.0 * np.sin(3.0 * time_s)]
    )
    if drop is not None:
        time_s, values = np.delete(time_s, drop), np.delete(values, drop, axis=0)
    path = write_storage(tmp_path / "random.sto", Storage("r", time_s, ("a", "b", "c"), values))
    written = read_storage(path)  # the doubles OpenSim reads too
    their_t, their_values, splines = opensim_filter(opensim, path, cutoff_hz)
    grid_t, ours = pad_and_lowpass_like_opensim(written.time_s, written.values, cutoff_hz)
    np.testing.assert_allclose(grid_t, their_t, rtol=0, atol=TIME_TOLERANCE_S)
    m = written.n_rows
    padded = np.r_[2 * written.time_s[0] - written.time_s[m // 2 : 0 : -1], written.time_s]
    assert resampled != (
        grid_t.size == m + 2 * (m // 2) and np.all(grid_t[: padded.size] == padded)
    )
    tolerance = OPENSIM_RELATIVE_TOLERANCE * scale(written.values)
    assert np.all(np.abs(ours - their_values) <= tolerance)
    at_times = lowpass_like_opensim(written.time_s, written.values, cutoff_hz)
    theirs = np.array([[splines.evaluate(j, 0, t) for j in range(3)] for t in written.time_s])
    assert np.all(np.abs(at_times - theirs) <= tolerance)


# --- the design ----------------------------------------------------------------------------


@pytest.mark.parametrize(("cutoff_hz", "rate_hz"), [(6.0, 60.0), (10.0, 600.0), (29.0, 60.0)])
def test_coefficients_are_scipy_butterworth_order_3(cutoff_hz, rate_hz):
    b, a = butterworth3_coefficients(cutoff_hz, 1.0 / rate_hz)
    b_ref, a_ref = scipy.signal.butter(3, cutoff_hz / (rate_hz / 2.0))
    # Coefficients of order 1 computed two ways: a few ulps apart.
    np.testing.assert_allclose(b, b_ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(a, a_ref, rtol=0, atol=1e-14)
    assert b.sum() / a.sum() == pytest.approx(1.0, abs=1e-12)  # unit gain at DC


# --- analytic checks -----------------------------------------------------------------------


def test_constant_passes_unchanged():
    t = np.arange(120) / 100.0
    out = lowpass_like_opensim(t, np.full(120, -3.7), 6.0)
    # Padding a constant gives a constant; DC gain 1 and each pass starts at steady state:
    # only rounding remains.
    np.testing.assert_allclose(out, -3.7, rtol=0, atol=1e-12)


@pytest.mark.parametrize("rate_hz", [60.0, 100.0, 200.0])
@pytest.mark.parametrize("cutoff_hz", [3.0, 6.0, 10.0])
@pytest.mark.parametrize("n", [40, 73, 120])
def test_straight_line_passes_up_to_the_start_transient(rate_hz, cutoff_hz, n):
    # The odd-reflection pad continues a line exactly, and forward-backward filtering has
    # no lag, so a line would pass unchanged but for each pass's start: its first outputs
    # equal its inputs where the steady state lags by slope × 2/ωc (the DC group delay).
    # That error decays as r^k (r the largest pole radius) over the pad's k = n//2 samples;
    # the factor k covers the k·r^k terms of the repeated poles of forward-backward.
    t = np.arange(n) / rate_hz
    slope = 5.0
    line = 2.0 + slope * t
    out = lowpass_like_opensim(t, line, cutoff_hz)
    _, a = butterworth3_coefficients(cutoff_hz, 1.0 / rate_hz)
    radius = np.max(np.abs(np.roots(a)))
    pad = n // 2
    bound = slope * (2.0 / (2.0 * np.pi * cutoff_hz)) * pad * radius**pad + 1e-12
    assert np.max(np.abs(out - line)) <= bound
    # The transient is real and the bound not loose beyond reason (measured 0.087 of it
    # at its tightest case).
    if (n, cutoff_hz, rate_hz) == (40, 3.0, 200.0):
        assert np.max(np.abs(out - line)) > 0.05 * bound


@pytest.mark.parametrize("frequency_hz", [0.5, 1.0, 6.0, 15.0, 20.0, 30.0])
def test_sinusoid_gain_is_butterworth_magnitude_squared(frequency_hz):
    rate_hz, cutoff_hz = 100.0, 6.0
    t = np.arange(400) / rate_hz
    signal = np.sin(2.0 * np.pi * frequency_hz * t)
    out = lowpass_like_opensim(t, signal, cutoff_hz)
    # |H|² of the bilinear 3rd-order Butterworth, prewarped at the cutoff.
    ratio = np.tan(np.pi * frequency_hz / rate_hz) / np.tan(np.pi * cutoff_hz / rate_hz)
    gain = 1.0 / (1.0 + ratio**6)
    middle = slice(100, 300)
    # End effects (the pad is not the sine's continuation) decay by r^100 ≈ 1e-9 one second
    # into the signal, where the window starts; 2e-8 of the unit amplitude covers them.
    np.testing.assert_allclose(out[middle], gain * signal[middle], rtol=0, atol=2e-8)
    if frequency_hz <= 1.0:
        assert gain == pytest.approx(1.0, abs=3e-5)  # far below the cutoff: passes
    if frequency_hz == 6.0:
        assert gain == pytest.approx(0.5)  # -6 dB at the cutoff: forward and backward
    if frequency_hz >= 20.0:
        assert gain < 1e-3  # far above: attenuated


def test_columns_are_filtered_independently():
    rng = np.random.default_rng(11)
    t = np.arange(90) / 60.0
    values = rng.normal(size=(90, 4))
    together = lowpass_like_opensim(t, values, 6.0)
    for j in range(4):
        np.testing.assert_array_equal(together[:, j], lowpass_like_opensim(t, values[:, j], 6.0))
    assert lowpass_like_opensim(t, values[:, 0], 6.0).shape == (90,)


# --- validation ------------------------------------------------------------------------------


def test_cutoff_must_be_below_nyquist():
    t = np.arange(50) / 60.0
    with pytest.raises(InputError) as error:
        lowpass_like_opensim(t, np.zeros(50), 30.0)
    message = str(error.value)
    assert "30 Hz" in message and "60 Hz" in message and "Nyquist" in message
    with pytest.raises(InputError, match="cutoff_hz"):
        lowpass_like_opensim(t, np.zeros(50), 0.0)
    with pytest.raises(InputError, match="cutoff_hz"):
        lowpass_like_opensim(t, np.zeros(50), -6.0)


def test_bad_samples():
    t = np.arange(50) / 60.0
    with pytest.raises(InputError, match=f"at least {MIN_SAMPLES}"):
        lowpass_like_opensim(t[: MIN_SAMPLES - 1], np.zeros(MIN_SAMPLES - 1), 6.0)
    assert lowpass_like_opensim(t[:MIN_SAMPLES], np.ones(MIN_SAMPLES), 6.0).shape == (6,)
    with pytest.raises(InputError, match="increase strictly"):
        lowpass_like_opensim(np.r_[t[:10], t[9:20]], np.zeros(21), 6.0)
    with pytest.raises(InputError, match="shape"):
        lowpass_like_opensim(t, np.zeros(49), 6.0)
    with pytest.raises(InputError, match="finite"):
        lowpass_like_opensim(t, np.r_[np.nan, np.zeros(49)], 6.0)
