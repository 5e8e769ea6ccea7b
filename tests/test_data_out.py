"""Data out: the per-frame inverse-dynamics table carries the joint angles, and
``humanbody simulate --csv`` writes the simulated motion, both read back equal to what
the API computed."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from humanbody.cli.main import main
from humanbody.dynamics.inverse import inverse_dynamics
from humanbody.dynamics.stride_kinematics import JOINT_NAMES
from humanbody.io.tables import INVERSE_CSV_COLUMNS, write_inverse_csv
from humanbody.io.winter import load_winter_trial
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject


def _read(path):
    with open(path, encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    return header, np.array([[float(x) if x else np.nan for x in row] for row in rows[1:]])


def test_inverse_csv_carries_the_joint_angles(tmp_path):
    """Each angle column is the trajectory's own joint coordinate (9 significant digits
    written: 1e-8 relative)."""
    body = load_model(winter_subject())
    trial = load_winter_trial(body)
    result = inverse_dynamics(body, trial.trajectory, measured_grf=trial)
    path = write_inverse_csv(tmp_path / "frames.csv", result)
    header, table = _read(path)
    assert tuple(header) == INVERSE_CSV_COLUMNS
    for name in JOINT_NAMES:
        column = table[:, header.index(f"{name}_angle_rad")]
        expected = trial.trajectory.q[:, body.q_index(name)]
        np.testing.assert_allclose(column, expected, rtol=1e-8, atol=1e-12)
    # The knee flexes in swing (negative: knee_angle, extension +), to about −60°.
    assert np.degrees(table[:, header.index("right_knee_angle_rad")].min()) < -50.0


def test_simulate_csv_is_the_simulation(tmp_path, capsys):
    """A short fit's simulated motion: time, root, angles, velocities, torques and the
    stance foot's reaction; the torque columns integrate nothing, they are the record.
    Refused when the file exists (no --force), before any work."""
    path = tmp_path / "motion.csv"
    argv = ["simulate", "--starts", "1", "--max-iterations", "1", "--csv", str(path)]
    assert main(argv) == 0
    header, table = _read(path)
    assert header[:4] == ["time_s", "root_x_m", "root_y_m", "root_pitch_rad"]
    for name in JOINT_NAMES:
        assert f"{name}_angle_rad" in header and f"{name}_torque_Nm" in header
    assert "right_grf_y_N" in header
    time = table[:, 0]
    assert np.all(np.diff(time) > 0) and time[0] == 0.0
    # The angle's finite differences are its velocity column (semi-implicit Euler at 0.5 ms:
    # q_{k+1} = q_k + dt·v_{k+1}, so the backward difference is the next velocity).
    angle = table[:, header.index("right_knee_angle_rad")]
    rate = table[:, header.index("right_knee_velocity_rad_s")]
    np.testing.assert_allclose(np.diff(angle) / np.diff(time), rate[1:], rtol=1e-5, atol=1e-5)
    # The stance foot carries the body: a vertical reaction near its weight on average.
    weight = winter_subject().body_mass_kg * 9.81
    assert 0.7 * weight < table[:, header.index("right_grf_y_N")].mean() < 1.3 * weight
    capsys.readouterr()
    assert main(argv) == 1
    assert "--force" in capsys.readouterr().err


@pytest.mark.parametrize("flag", ["--csv"])
def test_simulate_csv_into_a_missing_folder_is_refused_at_once(tmp_path, capsys, flag):
    assert main(["simulate", flag, str(tmp_path / "nowhere" / "m.csv")]) == 1
    assert "does not exist" in capsys.readouterr().err
