"""The planar motion from landmarks: a known motion's forward kinematics, read back."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from humanbody.exceptions import InputError
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.trial.landmarks import (
    compute_foot_geometry,
    compute_segment_lengths,
    trajectory_from_landmarks,
)

JOINTS = [f"{s}_{j}" for s in ("right", "left") for j in ("hip", "knee", "ankle")]


@pytest.fixture(scope="module")
def body():
    return load_model(winter_subject())


def _known_motion(body, seed, n=241, duration_s=1.2):
    """Smooth random sinusoids for the pelvis and every joint, with their exact rates."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, duration_s, n)
    w = 2 * np.pi / duration_s
    amp, phase = rng.uniform(0.05, 0.5, 8), rng.uniform(0, 2 * np.pi, 8)
    angle = amp * np.sin(w * t[:, None] + phase)
    rate = amp * w * np.cos(w * t[:, None] + phase)
    accel = -amp * w**2 * np.sin(w * t[:, None] + phase)
    x = 1.4 * t + 0.02 * np.sin(2 * w * t)
    y = 0.9 + 0.02 * np.cos(2 * w * t)
    return t, x, y, angle, rate, accel


def _forward_landmarks(body, q):
    model, data = body.model, body.create_data()
    names = {
        "hip": "thigh", "knee": "shank", "ankle": "foot",
        "heel": "sole_0_heel", "toe": "sole_3_toe", "mtp": "sole_2",
    }  # fmt: skip
    out = {f"{s}_{k}": [] for s in ("right", "left") for k in names}
    pitch = []
    for row in q:
        pin.framesForwardKinematics(model, data, row)
        pitch.append(np.arctan2(row[3], row[2]))
        for side in ("right", "left"):
            for key, frame in names.items():
                out[f"{side}_{key}"].append(
                    data.oMf[body.frame_id(f"{side}_{frame}")].translation.copy()
                )
    return {k: np.array(v) for k, v in out.items()}, np.array(pitch)


@pytest.mark.parametrize("seed", range(4))
def test_a_known_motion_is_recovered(body, seed):
    """q exactly (the landmarks are the model's own: 1e-9 rad is rounding); v and a to the
    quintic spline's error on 241 samples of a smooth motion, measured ≤ 1e-5 rad/s and
    ≤ 1e-3 rad/s² inside, larger at the ends where a spline has no neighbours: bounds with
    margin, the end samples checked apart at 100× looser."""
    t, x, y, angle, rate, accel = _known_motion(body, seed)
    n = t.size
    q = np.tile(body.neutral(), (n, 1))
    q[:, 0], q[:, 1] = x, y
    q[:, 2], q[:, 3] = np.cos(angle[:, 0]), np.sin(angle[:, 0])
    for k, name in enumerate(JOINTS):
        q[:, body.q_index(name)] = angle[:, 1 + k % 7]
    landmarks, pitch = _forward_landmarks(body, q)
    trajectory, diagnostics = trajectory_from_landmarks(body, t, landmarks, pitch)
    np.testing.assert_allclose(trajectory.q, q, atol=1e-9)
    assert diagnostics["hip_separation_max_m"] < 1e-12  # one hip point in the model
    assert diagnostics["chain_ankle_error_max_m"] < 1e-9
    inner = slice(10, -10)
    for k, name in enumerate(JOINTS):
        iv = body.v_index(name)
        np.testing.assert_allclose(trajectory.v[inner, iv], rate[inner, 1 + k % 7], atol=1e-5)
        np.testing.assert_allclose(trajectory.a[inner, iv], accel[inner, 1 + k % 7], atol=1e-3)
        np.testing.assert_allclose(trajectory.a[:, iv], accel[:, 1 + k % 7], atol=0.1)
    np.testing.assert_allclose(trajectory.v[inner, 2], rate[inner, 0], atol=1e-5)


def test_lengths_and_foot_are_the_models(body):
    t, x, y, angle, _, _ = _known_motion(body, 7, n=60)
    q = np.tile(body.neutral(), (t.size, 1))
    q[:, 0], q[:, 1], q[:, 2], q[:, 3] = x, y, 1.0, 0.0
    for k, name in enumerate(JOINTS):
        q[:, body.q_index(name)] = angle[:, 1 + k % 7]
    landmarks, _ = _forward_landmarks(body, q)
    subject = winter_subject()
    lengths = compute_segment_lengths(landmarks)
    assert lengths["thigh"] == pytest.approx(subject.segment_length_m("thigh"), abs=1e-9)
    assert lengths["shank"] == pytest.approx(subject.segment_length_m("shank"), abs=1e-9)
    foot = compute_foot_geometry(landmarks)
    assert foot.ankle_height_m == pytest.approx(subject.foot.ankle_height_m, abs=1e-9)
    assert foot.heel_behind_ankle_m == pytest.approx(subject.foot.heel_behind_ankle_m, abs=1e-9)
    assert foot.toe_ahead_of_ankle_m == pytest.approx(subject.foot.toe_ahead_of_ankle_m, abs=1e-9)


def test_bad_landmarks(body):
    t = np.linspace(0, 1, 10)
    with pytest.raises(InputError, match="right_hip"):
        trajectory_from_landmarks(body, t, {}, np.zeros(10))
