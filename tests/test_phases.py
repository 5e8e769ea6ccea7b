"""Tests of humanbody.trial.phases: the events that bound a stride, the phases that partition
it, and the percent of the cycle (on Winter's trial, whose timing is documented in
humanbody/data/README.md)."""

from __future__ import annotations

import numpy as np
import pytest

from humanbody.exceptions import InputError
from humanbody.io.winter_tables import load_winter
from humanbody.trial.phases import (
    PHASE_NAMES,
    ROSE_GAMBLE_PHASES,
    GaitEvents,
    GaitPhases,
    compute_cycle_pct,
    phase_mask,
)


@pytest.fixture(scope="module")
def gait():
    return load_winter()


def test_cycle_pct_and_stride_slice(gait):
    pct = gait.cycle_pct
    assert pct[27] == 0.0  # frame 28
    assert pct[96] == pytest.approx(100.0, abs=1e-12)  # frame 97
    np.testing.assert_allclose(np.diff(pct), 100.0 / 69.0, rtol=1e-12)
    assert np.all(pct[:27] < 0.0) and np.all(pct[97:] > 100.0)
    frames = gait.frame[gait.stride_slice]
    assert (frames[0], frames[-1], frames.size) == (28, 97, 70)
    assert np.diff(gait.time_s[gait.stride_slice]).size == 69
    np.testing.assert_allclose(compute_cycle_pct([28.0, 62.5, 97.0], gait.events), [0, 50, 100])


def test_gait_events_validation():
    with pytest.raises(InputError, match="two heel contacts"):
        GaitEvents((28,), (70,))
    with pytest.raises(InputError, match="no toe-off between"):
        GaitEvents((28, 97), (1, 100))
    with pytest.raises(InputError, match="strictly increasing"):
        GaitEvents((97, 28), (70,))


# --- phases -----------------------------------------------------------------------------


def test_rose_gamble_phase_fractions():
    # Half-open intervals on a 0.001 % grid: each duration is hit to one grid step.
    grid = np.linspace(0.0, 100.0, 100_001)[:-1]
    expected = {
        "stance": 62.0,
        "swing": 38.0,
        "double_support": 24.0,
        "first_double_support": 12.0,
        "single_support": 38.0,
        "second_double_support": 12.0,
    }
    for phase in PHASE_NAMES:
        share = 100.0 * ROSE_GAMBLE_PHASES.mask(grid, phase).mean()
        assert share == pytest.approx(expected[phase], abs=2e-3), phase
    assert ROSE_GAMBLE_PHASES.double_support_pct == pytest.approx(24.0)


@pytest.mark.parametrize("phases", [ROSE_GAMBLE_PHASES, GaitPhases("x", 10.0, 50.0, 60.0)])
def test_phases_partition_the_cycle(phases):
    pct = np.linspace(-150.0, 250.0, 4001)
    parts = [phase_mask(phases, pct, p) for p in PHASE_NAMES[3:]] + [phases.mask(pct, "swing")]
    np.testing.assert_array_equal(np.sum(parts, axis=0), 1)
    np.testing.assert_array_equal(phases.mask(pct, "stance"), np.any(parts[:3], axis=0))
    np.testing.assert_array_equal(phases.mask(pct, "double_support"), parts[0] | parts[2])


def test_measured_phases_by_half_stride_symmetry(gait):
    phases = gait.measured_phases
    assert phases.toe_off_pct == pytest.approx(100.0 * 42 / 69, abs=1e-12)
    assert phases.opposite_heel_contact_pct == 50.0
    assert phases.opposite_toe_off_pct == pytest.approx(100.0 * 42 / 69 - 50.0, abs=1e-12)
    assert phases.opposite_toe_off_pct == pytest.approx(10.87, abs=0.005)  # README rounding


def test_stance_mask_is_where_the_force_plate_is_loaded(gait):
    # Frames 1..96: the stance mask over the measured timing must coincide with a nonzero
    # vertical GRF (first at frame 28, last at 69). Frame 97 starts the next stance, which
    # missed the force plate, so it is left out. Frame 1 (−39.1 %) wraps to toe-off.
    stance = gait.measured_phases.mask(gait.cycle_pct, "stance")
    np.testing.assert_array_equal(stance[:96], gait.reactions.force_plate_loaded[:96])


def test_gait_phases_validation():
    with pytest.raises(InputError, match="opposite_toe_off_pct <"):
        GaitPhases("bad", 50.0, 12.0, 62.0)
    with pytest.raises(InputError, match="toe_off_pct"):
        GaitPhases("bad", 12.0, 50.0, 120.0)
    with pytest.raises(InputError, match="phase"):
        ROSE_GAMBLE_PHASES.mask([0.0], "flight")
