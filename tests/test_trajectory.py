"""Winter's stride as model motion: the data's own kinematics come back out of the model."""

import numpy as np
import pinocchio as pin
import pytest

from humanbody.exceptions import InputError
from humanbody.io.winter import winter_stride_trajectory
from humanbody.io.winter_tables import load_winter
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.trial.cycle import shift_half_stride
from humanbody.trial.trajectory import resample_trajectory


@pytest.fixture(scope="module")
def setup():
    body = load_model(winter_subject())
    gait = load_winter()
    return body, gait, winter_stride_trajectory(body, gait)


def test_shape_and_time(setup):
    body, _, traj = setup
    assert traj.q.shape == (70, body.model.nq) and traj.v.shape == (70, body.model.nv)
    # 69 intervals at 69.9 Hz.
    assert traj.time_s[-1] == pytest.approx(69 / 69.9, rel=1e-12)
    assert traj.cycle_pct[0] == 0.0 and traj.cycle_pct[-1] == pytest.approx(100.0)


def test_hip_joint_centre_is_the_hip_marker(setup):
    body, gait, traj = setup
    model, data = body.model, body.create_data()
    hip = gait.markers_m["hip"][gait.stride_slice]
    for k in range(0, traj.n_samples, 7):
        pin.forwardKinematics(model, data, traj.q[k])
        # Built from the marker by one rotation: double-precision rounding.
        np.testing.assert_allclose(
            data.oMi[body.joint_id("right_hip")].translation[:2], hip[k], atol=1e-12
        )


def test_link_pitches_are_winters_angles(setup):
    body, gait, traj = setup
    model, data = body.model, body.create_data()
    thigh = gait.segments["thigh"].theta_rad[gait.stride_slice] - np.pi / 2
    for k in range(0, traj.n_samples, 5):
        pin.forwardKinematics(model, data, traj.q[k])
        rotation = data.oMi[body.joint_id("right_hip")].rotation
        assert np.arctan2(rotation[1, 0], rotation[0, 0]) == pytest.approx(thigh[k], abs=1e-12)


def test_velocity_matches_the_data_and_differences(setup):
    """The hip marker velocity (A.2) equals the model's hip joint-centre velocity, and v agrees
    with central differences of q on the manifold."""
    body, gait, traj = setup
    model, data = body.model, body.create_data()
    hip_v = gait.marker_velocity_m_s["hip"][gait.stride_slice]
    for k in range(1, traj.n_samples - 1, 4):
        pin.forwardKinematics(model, data, traj.q[k], traj.v[k])
        vel = pin.getVelocity(model, data, body.joint_id("right_hip"), pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(vel.linear[:2], hip_v[k], atol=1e-12)
        dt = traj.time_s[k + 1] - traj.time_s[k - 1]
        diff = pin.difference(model, traj.q[k - 1], traj.q[k + 1]) / dt
        # Winter's velocities are his own differences of filtered data, angles rounded to
        # 0.1°: a central difference agrees to ~0.4 rad/s on the fastest (foot) joints.
        np.testing.assert_allclose(diff, traj.v[k], atol=0.45)


def test_left_leg_is_the_right_half_a_stride_later(setup):
    body, _, traj = setup
    right, left = traj.q[:, body.q_index("right_knee")], traj.q[:, body.q_index("left_knee")]
    # Knee angles differ pitch by pitch; at 50 % of the stride the left knee has the right
    # knee's angle at 0 % to within the stride's non-closure (~2°).
    assert left[0] == pytest.approx(right[35] - (right[35] - right[34]) / 2, abs=np.radians(3))
    assert np.corrcoef(np.roll(right, -35)[:-1], left[:-1])[0, 1] > 0.98


# Worst |difference − Winter| over the interior samples, measured per degree of freedom
# (q, v, a of Winter's stride, 69.9 Hz). Winter's ω and α are his own differences of
# filtered data, his angles published rounded to 0.1°, and the pelvis and the left leg are
# shifted by half a stride (a spline between samples, applied to θ, ω and α each on its
# own), so they are not central differences of the q here: the left ankle's α differs by
# 8 rad/s². The bound is 2.5 × the measured worst (the test prints the measured values).
MEASURED_V_ERROR = {  # [m/s] for the root's vx, vy, [rad/s] for the rest
    "root_vx": 0.0165,
    "root_vy": 0.0062,
    "root_omega": 0.124,
    "left_hip": 0.095,
    "left_knee": 0.242,
    "left_ankle": 0.258,
    "right_hip": 0.161,
    "right_knee": 0.078,
    "right_ankle": 0.081,
}
MEASURED_A_ERROR = {  # [m/s²] for the root's ax, ay, [rad/s²] for the rest
    "root_vx": 0.38,
    "root_vy": 0.39,
    "root_omega": 0.53,
    "left_hip": 1.04,
    "left_knee": 1.87,
    "left_ankle": 8.2,
    "right_hip": 0.73,
    "right_knee": 0.47,
    "right_ankle": 0.56,
}
FACTOR = 2.5


def _differences(body, traj):
    """Central differences of q (as v: the root's world velocity rotated into the pelvis
    frame, Pinocchio's planar convention) and of v (as a), interior samples, by DoF."""
    step = float(np.mean(np.diff(traj.time_s)))
    np.testing.assert_allclose(np.diff(traj.time_s), step, rtol=1e-9)  # uniform samples
    q, v, a = traj.q, traj.v, traj.a
    pitch = np.unwrap(np.arctan2(q[:, 3], q[:, 2]))
    inner = slice(1, -1)
    world = (q[2:, :2] - q[:-2, :2]) / (2 * step)
    cos, sin = np.cos(pitch[inner]), np.sin(pitch[inner])
    v_of_q = {
        "root_vx": cos * world[:, 0] + sin * world[:, 1],
        "root_vy": -sin * world[:, 0] + cos * world[:, 1],
        "root_omega": (pitch[2:] - pitch[:-2]) / (2 * step),
    }
    index_v = {"root_vx": 0, "root_vy": 1, "root_omega": 2}
    for name in body.sagittal_joint_names:
        j = body.q_index(name)
        v_of_q[name] = (q[2:, j] - q[:-2, j]) / (2 * step)
        index_v[name] = body.v_index(name)
    assert set(index_v.values()) == set(range(body.model.nv))  # every degree of freedom
    v_error = {n: np.abs(d - v[inner, index_v[n]]).max() for n, d in v_of_q.items()}
    a_of_v = (v[2:] - v[:-2]) / (2 * step)
    a_error = {n: np.abs(a_of_v[:, i] - a[inner, i]).max() for n, i in index_v.items()}
    return v_error, a_error


def test_v_and_a_agree_with_differences_for_every_dof(setup):
    """v against central differences of q and a against those of v, every degree of
    freedom, within 2.5 × the measured worst disagreement with Winter's own derivatives."""
    body, _, traj = setup
    v_error, a_error = _differences(body, traj)
    print("worst |Δq/Δt − v|:", {k: f"{e:.4g}" for k, e in v_error.items()})
    print("worst |Δv/Δt − a|:", {k: f"{e:.4g}" for k, e in a_error.items()})
    assert set(v_error) == set(MEASURED_V_ERROR) == set(a_error)
    for name, error in v_error.items():
        assert error <= FACTOR * MEASURED_V_ERROR[name], (name, error)
    for name, error in a_error.items():
        assert error <= FACTOR * MEASURED_A_ERROR[name], (name, error)


def test_left_joints_are_the_right_shifted_half_a_stride(setup):
    """q, v and a of each left joint are the right one's :func:`shift_half_stride`. Knee
    and ankle are differences of two shifted pitches: equal to rounding (1e-9). The hip's
    parent, the pelvis, is averaged with its own shift, and two spline shifts by half a
    stride are the identity only to the spline's error: measured 3.1e-4 rad, 1.1e-3 rad/s,
    0.091 rad/s² (bounds 3 ×), against differences of 0.6 rad, 6 rad/s and 50 rad/s²
    between the legs."""
    body, _, traj = setup
    tolerance = {
        "hip": (1e-3, 3e-3, 0.3),
        "knee": (1e-9, 1e-9, 1e-9),
        "ankle": (1e-9, 1e-9, 1e-9),
    }
    for joint, bounds in tolerance.items():
        for values, index, bound in zip(
            (traj.q, traj.v, traj.a),
            (body.q_index, body.v_index, body.v_index),
            bounds,
            strict=True,
        ):
            right = values[:, index(f"right_{joint}")]
            left = values[:, index(f"left_{joint}")]
            np.testing.assert_allclose(left, shift_half_stride(right), rtol=0, atol=bound)
            assert np.abs(left - right).max() > 100 * bound  # the shift is not vacuous


def test_resampled_cycle(setup):
    _, _, traj = setup
    cycle = resample_trajectory(traj, 101)
    assert cycle.q.shape[0] == 101
    np.testing.assert_allclose(cycle.q[:, 2] ** 2 + cycle.q[:, 3] ** 2, 1.0, atol=1e-12)
    np.testing.assert_allclose(cycle.q[0], traj.q[0], atol=1e-12)


def test_needs_a_planar_model():
    with pytest.raises(InputError, match="planar"):
        winter_stride_trajectory(load_model(winter_subject(), base="fixed"))
