"""The comparison of ``benchmarks/machine_rounding.py`` on made-up fits (the script itself
sets CPU-emulation variables, which the tests never do, so it is not run here)."""

from __future__ import annotations

import machine_rounding


def _fit(folder, rmse_deg: dict, cost: float, motion: bytes) -> dict:
    csv = folder / f"motion-{cost}.csv"
    csv.write_bytes(motion)
    metrics = {f"{role}_angle_rmse_deg": value for role, value in rmse_deg.items()}
    metrics["fit_wall_s"] = 1.0  # not an angle: must not enter the comparison
    return {
        "document": {"metrics": metrics, "params": {"cost": cost, "iterations": 7}},
        "csv": csv,
    }


def test_a_fit_against_itself_is_identical(tmp_path):
    fit = _fit(tmp_path, {"stance_knee": 0.8, "trunk": 0.27}, 0.043, b"t,q\n0,1\n")
    found = machine_rounding.compare(fit, fit)
    assert found["identical_motion"] and found["within_bound"]
    assert found["max_abs_angle_rmse_change_deg"] == 0.0 and found["cost_change"] == 0.0


def test_the_largest_change_in_either_direction_decides(tmp_path):
    reference = _fit(tmp_path, {"stance_knee": 0.8, "trunk": 0.27}, 0.043, b"t,q\n0,1\n")
    # The trunk's RMSE falls by 0.06° (over the 0.05° bound), the knee's rises by 0.01°:
    # the fall decides, by its magnitude.
    other = _fit(tmp_path, {"stance_knee": 0.81, "trunk": 0.21}, 0.044, b"t,q\n0,1.0000001\n")
    found = machine_rounding.compare(reference, other)
    assert not found["identical_motion"]
    assert abs(found["angle_rmse_change_deg"]["trunk"] + 0.06) < 1e-12  # float rounding
    assert abs(found["max_abs_angle_rmse_change_deg"] - 0.06) < 1e-12
    assert not found["within_bound"]
    assert set(found["angle_rmse_change_deg"]) == {"stance_knee", "trunk"}
