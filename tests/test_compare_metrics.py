"""Known answers of the metrics of humanbody.compare on small hand-computed vectors: a
metric off by a factor (a halved RMSE, an r of the wrong samples) fails here."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from humanbody.compare import METRIC_KEYS, GaitReference, compute_metrics, pearson_r, rmse
from humanbody.exceptions import InputError
from humanbody.model.load import GRAVITY_M_S2


def test_rmse_known_answers():
    # Differences (0, 0, 2): sqrt(4 / 3).
    assert rmse([1.0, 2.0, 3.0], [1.0, 2.0, 5.0]) == pytest.approx(math.sqrt(4.0 / 3.0), rel=1e-15)
    # Differences (3, 4): sqrt(25 / 2); symmetric in its arguments.
    assert rmse([3.0, -4.0], [0.0, 0.0]) == pytest.approx(math.sqrt(12.5), rel=1e-15)
    assert rmse([0.0, 0.0], [3.0, -4.0]) == pytest.approx(math.sqrt(12.5), rel=1e-15)
    # A 2-D array: the mean over every entry, (1, 1, 1, 1) → 1.
    assert rmse(np.ones((2, 2)), np.zeros((2, 2))) == 1.0
    assert rmse([5.0, 5.0], [5.0, 5.0]) == 0.0


def test_pearson_r_known_answers():
    # a − ā = (−1, 0, 1), b − b̄ = (−7, −1, 8)/3: r = 5 / sqrt(2 · 114/9).
    expected = 5.0 / math.sqrt(2.0 * 114.0 / 9.0)
    assert pearson_r([1.0, 2.0, 3.0], [2.0, 4.0, 7.0]) == pytest.approx(expected, rel=1e-14)
    assert pearson_r([1.0, 2.0, 3.0], [30.0, 20.0, 10.0]) == pytest.approx(-1.0, rel=1e-15)
    assert pearson_r([1.0, 2.0, 3.0], [0.5, 1.0, 1.5]) == pytest.approx(1.0, rel=1e-15)
    # Orthogonal deviations: (−1, 0, 1) against (1, −2, 1).
    assert pearson_r([1.0, 2.0, 3.0], [1.0, -2.0, 1.0]) == pytest.approx(0.0, abs=1e-15)
    assert math.isnan(pearson_r([1.0, 2.0, 3.0], [4.0, 4.0, 4.0]))


def test_metrics_refuse_mismatched_input():
    with pytest.raises(InputError, match="shape"):
        rmse([1.0, 2.0], [1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="shape"):
        rmse([], [])
    with pytest.raises(InputError, match="1-D"):
        pearson_r([1.0], [1.0])


def test_compute_metrics_known_answers():
    """Four samples, the right stance the first three, a 10 kg body (98.1 N): every
    metric computed by hand from the differences chosen below."""
    mass = 10.0
    weight = mass * GRAVITY_M_S2
    cycle = np.array([0.0, 25.0, 50.0, 75.0])
    stance = np.array([True, True, True, False])
    every = np.array([True, True, True, True])
    ref_right = np.array([[0.0, 100.0], [10.0, 200.0], [-10.0, 300.0], [0.0, 0.0]])
    ref_left = np.array([[1.0, 50.0], [2.0, 60.0], [3.0, 70.0], [4.0, 80.0]])
    winter = {
        "ankle": np.array([1.0, 2.0, 4.0, 0.0]),
        "knee": np.array([-1.0, 0.0, 2.0, 0.0]),
        "hip": np.array([0.0, 3.0, 1.0, 0.0]),
    }
    reference = GaitReference(
        cycle_pct=cycle,
        grf_in_world_N={"right": ref_right, "left": ref_left},
        joint_moment_Nm=winter,
        stance=stance,
        fit_samples=every,
        body_mass_kg=mass,
    )
    # Right: horizontal off by ±3 N, vertical by (6, −6, 6) N in stance; junk after it.
    model_right = ref_right + np.array([[3.0, 6.0], [-3.0, -6.0], [3.0, 6.0], [50.0, 50.0]])
    # Left: horizontal off by 2 N everywhere, vertical exact.
    model_left = ref_left + np.array([2.0, 0.0])
    # Torques off by (1, −1, 1) N·m in stance on every joint, 2 N·m after it.
    offset = np.array([1.0, -1.0, 1.0, 2.0])
    torques = {f"right_{j}": winter[j] + offset for j in winter}
    residual_force = np.array([[3.0, 4.0], [0.0, 0.0], [6.0, 8.0], [100.0, 100.0]])
    residual_moment = np.array([1.0, -2.0, 2.0, 10.0])
    result = SimpleNamespace(
        n_samples=4,
        cycle_pct=cycle,
        grf_in_world_N={"right": model_right, "left": model_left},
        joint_torque_Nm=torques,
        root_residual_force_in_world_N=residual_force,
        root_residual_moment_Nm=residual_moment,
    )
    metrics = compute_metrics(result, reference)
    assert set(metrics) == set(METRIC_KEYS)
    # Model vertical (106, 194, 306) against (100, 200, 300): deviations (−96, −8, 104)
    # and (−100, 0, 100), r = 20000 / sqrt(20096 · 20000).
    # Model horizontal (3, 7, −7) against (0, 10, −10): deviations (2, 6, −8) and
    # (0, 10, −10), r = 140 / sqrt(104 · 200).
    horizontal_r = 140.0 / math.sqrt(104.0 * 200.0)
    expected = {
        "grf_vertical_rmse_bw": 6.0 / weight,
        "grf_vertical_r": math.sqrt(20000.0 / 20096.0),
        "grf_horizontal_rmse_bw": 3.0 / weight,
        "grf_horizontal_r": horizontal_r,
        "root_residual_rms_N": math.sqrt((25.0 + 0.0 + 100.0) / 3.0),
        "root_residual_rms_Nm": math.sqrt((1.0 + 4.0 + 4.0) / 3.0),
        "root_residual_stride_rms_N": math.sqrt((25.0 + 0.0 + 100.0 + 20000.0) / 4.0),
        "root_residual_stride_rms_Nm": math.sqrt((1.0 + 4.0 + 4.0 + 100.0) / 4.0),
        "left_grf_vertical_rmse_bw": 0.0,
        "left_grf_horizontal_rmse_bw": 2.0 / weight,
    }
    for joint, moment in winter.items():
        expected[f"{joint}_moment_rmse_Nm_per_kg"] = 1.0 / mass
        w = moment[:3] - moment[:3].mean()
        t = moment[:3] + offset[:3]
        t = t - t.mean()
        expected[f"{joint}_moment_r"] = float(w @ t / math.sqrt((w @ w) * (t @ t)))
    for key, value in expected.items():
        assert metrics[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key
    # The samples after the stance were ignored by the stance metrics: a correlation
    # below 1 by the chosen amount, not 1 or the junk's.
    assert 0.99 < metrics["grf_vertical_r"] < 0.999
