"""Tests of humanbody.trial.cycle: the half-stride shift (the other leg) and resampling onto
0-100 % of the cycle, against analytic references (sines, linear functions) and Winter's
stride."""

from __future__ import annotations

import math

import numpy as np
import pytest

from humanbody.exceptions import InputError
from humanbody.io.winter_tables import load_winter
from humanbody.trial.cycle import resample_cycle, shift_half_stride

DT_S = 1.0 / 69.9  # Winter's frame interval [s]


@pytest.fixture(scope="module")
def gait():
    return load_winter()


# --- shift_half_stride ------------------------------------------------------------------

N_STRIDE = 70  # Winter's stride: frames 28..97, 69 intervals
PHASE = np.linspace(0.0, 1.0, N_STRIDE)
SINE = np.sin(2.0 * np.pi * PHASE)
# Periodic cubic spline interpolation error of a unit sine: (5/384)·h⁴·max|f⁗| with
# h = 1/69 of a period and f⁗ = (2π)⁴ → 8.9e-7 per interpolation.
SPLINE_ERROR = 5.0 / 384.0 * (2.0 * np.pi / 69.0) ** 4


def test_spline_shift_half_stride_of_a_sine_is_its_negative():
    assert SPLINE_ERROR == pytest.approx(8.9e-7, rel=0.01)
    np.testing.assert_allclose(shift_half_stride(SINE), -SINE, rtol=0, atol=SPLINE_ERROR)


def test_spline_shift_twice_is_the_identity():
    # Two interpolations: the second interpolates the first result (off by ≤ SPLINE_ERROR,
    # amplified by at most the cubic-spline Lebesgue constant ~1.55) plus its own error.
    twice = shift_half_stride(shift_half_stride(SINE))
    np.testing.assert_allclose(twice, SINE, rtol=0, atol=2.6 * SPLINE_ERROR)
    # One full-stride shift lands back on the samples: identity to float rounding.
    np.testing.assert_allclose(shift_half_stride(SINE, fraction=1.0), SINE, atol=1e-12)


def test_linear_shift_twice_is_a_known_attenuation():
    # At half-sample offsets linear interpolation averages two neighbours: one shift gives
    # −sin(·)·cos(π/69), two give sin(·)·cos²(π/69), exactly (to float rounding).
    damping = math.cos(math.pi / 69.0)
    once = shift_half_stride(SINE, method="linear")
    np.testing.assert_allclose(once, -damping * SINE, atol=1e-12)
    twice = shift_half_stride(once, method="linear")
    np.testing.assert_allclose(twice, damping**2 * SINE, atol=1e-12)


def test_shift_direction_is_forward_in_the_cycle():
    # The result at phase s is the input at s + fraction: sin(2π(s + ¼)) = cos(2πs).
    quarter = shift_half_stride(SINE, fraction=0.25)
    np.testing.assert_allclose(quarter, np.cos(2.0 * np.pi * PHASE), atol=SPLINE_ERROR)


def test_detrend_keeps_the_progression_in_place():
    # A marker x = stride progression + periodic sway: only the sway is shifted.
    ramp = 0.3 + 1.414 * PHASE
    signal = np.column_stack([ramp + 0.05 * SINE, SINE])
    shifted = shift_half_stride(signal)
    assert shifted.shape == signal.shape
    np.testing.assert_allclose(shifted[:, 0], ramp - 0.05 * SINE, atol=0.05 * SPLINE_ERROR)
    np.testing.assert_allclose(shifted[:, 1], -SINE, atol=SPLINE_ERROR)


def test_without_detrend_the_first_sample_closes_the_period():
    broken = SINE.copy()
    broken[-1] = 7.0  # e.g. a GRF sample missing from the force plate
    np.testing.assert_allclose(
        shift_half_stride(broken, detrend=False), shift_half_stride(SINE), atol=1e-12
    )


def test_shift_rejects_bad_input():
    with pytest.raises(InputError, match="method"):
        shift_half_stride(SINE, method="cubic")
    with pytest.raises(InputError, match="at least 4"):
        shift_half_stride([1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="finite"):
        shift_half_stride(np.r_[SINE[:-1], np.nan])


def test_left_hip_from_the_data(gait):
    # At right heel contact the left leg is at mid-stride: its hip is extended while the
    # right hip is flexed.
    hip = gait.joints["hip"].theta_rad[gait.stride_slice]
    left = shift_half_stride(hip)
    assert left[0] < 0.0 < hip[0]
    # With detrending, left[0] = hip(T/2) − (hip[-1] − hip[0])/2. hip(T/2) lies between
    # samples 34 and 35; their mean differs from it by ≤ h²/8·max|α| (0.056° here).
    closure = hip[-1] - hip[0]
    curvature = DT_S**2 / 8.0 * np.max(np.abs(gait.joints["hip"].alpha_rad_s2))
    assert left[0] == pytest.approx(hip[34:36].mean() - closure / 2.0, abs=curvature)


# --- resample_cycle ---------------------------------------------------------------------


def test_resample_cycle_is_exact_on_linear_functions():
    rng = np.random.default_rng(1990)
    pct = np.sort(np.r_[-10.0, 110.0, rng.uniform(-10.0, 110.0, 40)])
    values = np.column_stack([2.5 - 0.03 * pct, 1.0 + 4.0 * pct])
    out = resample_cycle(pct, values, n_points=51)
    grid = np.linspace(0.0, 100.0, 51)
    # Linear interpolation reproduces lines up to float rounding of values ~400.
    np.testing.assert_allclose(
        out, np.column_stack([2.5 - 0.03 * grid, 1.0 + 4.0 * grid]), rtol=0, atol=1e-12 * 400
    )


def test_resample_cycle_on_the_stride(gait):
    s = gait.stride_slice
    out = resample_cycle(gait.cycle_pct[s], gait.time_s[s])
    # Time is linear in cycle percent: t = t_HC + T·pct/100.
    expected = gait.time_s[27] + 69 * DT_S * np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(out, expected, atol=1e-12)
    cop = resample_cycle(gait.cycle_pct[s], gait.reactions.cop_x_m[s])
    # The NaN (off-plate) samples reach only grid points between or on them.
    assert np.isfinite(cop[0]) and np.isnan(cop[-1])
    assert np.all(np.isfinite(cop[: int(100 * 41 / 69) + 1]))


def test_resample_cycle_rejects_bad_input():
    with pytest.raises(InputError, match="cover 0 to 100"):
        resample_cycle([10.0, 100.0], [1.0, 2.0])
    with pytest.raises(InputError, match="increasing"):
        resample_cycle([0.0, 50.0, 50.0, 100.0], [1.0, 2.0, 3.0, 4.0])
    with pytest.raises(InputError, match="samples along axis 0"):
        resample_cycle([0.0, 100.0], [1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="n_points"):
        resample_cycle([0.0, 100.0], [1.0, 2.0], n_points=1)


@pytest.mark.parametrize("n_samples", [4, 70, 101])
@pytest.mark.parametrize("fraction", [0.5, 0.25, 1.0])
def test_spline_shift_is_the_periodic_cubic_spline(n_samples, fraction):
    # The shift is applied as a cached linear map of the samples; it must be the periodic
    # cubic spline itself, to rounding: 1e-12 on O(1) random data allows ~1e3 ulp for the
    # different order of the same sums.
    from scipy.interpolate import CubicSpline

    rng = np.random.default_rng(7)
    values = rng.normal(size=(n_samples, 3)) + np.linspace(0.0, 2.0, n_samples)[:, None]
    phase = np.linspace(0.0, 1.0, n_samples)
    for detrend in (True, False):
        trend = values[0] + np.outer(phase, values[-1] - values[0]) if detrend else values[0]
        periodic = values - trend
        periodic[-1] = periodic[0]
        spline = CubicSpline(phase, periodic, bc_type="periodic", axis=0)
        expected = spline(np.mod(phase + fraction, 1.0)) + trend
        shifted = shift_half_stride(values, fraction=fraction, detrend=detrend)
        np.testing.assert_allclose(shifted, expected, rtol=0, atol=1e-12)
