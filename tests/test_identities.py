"""Dynamics identities of the inverse dynamics over many seeded, perturbed strides.

Pinocchio's own unit tests check each identity over many seeded random states; one stride
(or one random state) can hide a mistake that cancels there. Here Winter's stride is
perturbed 20 times (seeded): joint angles by ~3°, velocities by ~0.3, accelerations by ~3
(SI units), and each result is checked against Pinocchio sample by sample.
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pinocchio as pin
import pytest

from humanbody.contact.joint_forces import point_forces_to_joint_forces
from humanbody.contact.params import ContactParams
from humanbody.dynamics.inverse import inverse_dynamics as _inverse_dynamics
from humanbody.dynamics.stride_kinematics import (
    compute_stride_kinematics as _compute_stride_kinematics,
)
from humanbody.io.winter import winter_stride_trajectory
from humanbody.model.load import GRAVITY_M_S2, load_model
from humanbody.model.subjects import winter_subject
from humanbody.trial.trajectory import Trajectory

# Winter measured the right leg only: on his stride the left foot's contact is the right
# foot's half a stride later (the library's default, left_foot="model", is for trials
# whose left foot was measured).
inverse_dynamics = partial(_inverse_dynamics, left_foot="shifted_right")
compute_stride_kinematics = partial(_compute_stride_kinematics, left_foot="shifted_right")


N_STRIDES = 20
CONTACT = ContactParams(5.0e3, 2.0e4, 150.0, 80.0, friction_coefficient=0.4)
OFFSETS_M = np.array([[0.02, -0.045], [0.05, -0.05], [0.03, -0.032], [0.0, -0.028]])


@pytest.fixture(scope="module")
def body():
    return load_model(winter_subject())


@pytest.fixture(scope="module")
def stride(body):
    return winter_stride_trajectory(body)


def perturbed(body, stride: Trajectory, seed: int) -> Trajectory:
    """Winter's stride with seeded smooth noise on every joint and the root."""
    rng = np.random.default_rng(seed)
    n, nv = stride.v.shape
    phase = np.linspace(0.0, 2 * np.pi, n)[:, None]

    # Low harmonics with random amplitudes and phases: a motion, not white noise.
    def wave(scale, width):
        k = rng.integers(1, 4, width)
        return scale * rng.normal(size=width) * np.sin(k * phase + rng.uniform(0, 6.3, width))

    q = stride.q.copy()
    q[:, 4:] += wave(np.radians(3.0), q.shape[1] - 4)
    q[:, :2] += wave(0.01, 2)
    pitch = np.arctan2(q[:, 3], q[:, 2]) + wave(np.radians(2.0), 1)[:, 0]
    q[:, 2], q[:, 3] = np.cos(pitch), np.sin(pitch)
    v = stride.v + wave(0.3, nv)
    a = stride.a + wave(3.0, nv)
    return Trajectory(stride.time_s, q, v, a, stride.cycle_pct, frame=stride.frame)


@pytest.mark.parametrize("seed", range(N_STRIDES))
def test_momentum_balance_with_contact_forces(body, stride, seed):
    """Newton for the whole body: Σ ground forces + root residual force = m·(a_com − g),
    with a_com from Pinocchio's own centerOfMass(q, v, a). Forces of ~1e3 N from sums in
    another order: rounding, measured ≤ 6e-13 N over the 20 strides; the bound 1e-8 N is far below
    any physical mistake (a missing point force is ≥ 1 N, a wrong gravity ~500 N)."""
    trajectory = stride if seed == 0 else perturbed(body, stride, seed)
    result = inverse_dynamics(body, trajectory, CONTACT, sole_offsets_m=OFFSETS_M)
    model, data = body.model, body.create_data()
    ground = result.grf_in_world_N["right"] + result.grf_in_world_N["left"]
    assert np.abs(ground).max() > 100.0  # the feet carry load: the identity means something
    lhs = ground + result.root_residual_force_in_world_N
    for k in range(trajectory.n_samples):
        pin.centerOfMass(model, data, trajectory.q[k], trajectory.v[k], trajectory.a[k])
        expected = body.body_mass_kg * (data.acom[0][:2] - np.array([0.0, -GRAVITY_M_S2]))
        np.testing.assert_allclose(lhs[k], expected, rtol=0.0, atol=1e-8)
    # The point forces add up to the per-foot reactions.
    per_foot = result.contact_forces.force_per_foot_N()
    np.testing.assert_allclose(per_foot[:, 0], result.grf_in_world_N["right"], atol=1e-9)
    np.testing.assert_allclose(per_foot[:, 1], result.grf_in_world_N["left"], atol=1e-9)


@pytest.mark.parametrize("seed", range(1, N_STRIDES + 1))
def test_torques_match_per_sample_rnea_with_fext(body, stride, seed):
    """The batched τ = RNEA − Jᵀf against ``pin.rnea(q, v, a, fext)`` sample by sample,
    the points placed by Pinocchio's kinematics; torques of ~1e2-1e3 N·m summed in
    another order: rounding ~1e-12, hence 1e-9 N·m."""
    trajectory = perturbed(body, stride, seed)
    result = inverse_dynamics(body, trajectory, CONTACT, sole_offsets_m=OFFSETS_M)
    model, data = body.model, body.create_data()
    frames = [*body.contact_frame_ids["right"], *body.contact_frame_ids["left"]]
    local = compute_stride_kinematics(body, trajectory).sole_points_m + OFFSETS_M
    local = np.column_stack([np.tile(local, (2, 1)), np.zeros(len(frames))])
    force = result.contact_forces.force_N
    assert np.abs(force).max() > 100.0
    parents = [model.frames[f].parentJoint for f in frames]
    for k in range(trajectory.n_samples):
        q, v, a = trajectory.q[k], trajectory.v[k], trajectory.a[k]
        pin.forwardKinematics(model, data, q)
        point = np.array([data.oMi[j].act(r) for j, r in zip(parents, local, strict=True)])
        fext = point_forces_to_joint_forces(
            model, data, frames, point, np.column_stack([force[k], np.zeros(len(frames))])
        )
        expected = pin.rnea(model, data, q, v, a, fext)
        np.testing.assert_allclose(result.tau[k], expected, rtol=0.0, atol=1e-9)
        # And ABA inverts it: the same accelerations back from the torques and forces.
        np.testing.assert_allclose(
            pin.aba(model, data, q, v, expected, fext), a, rtol=0.0, atol=1e-8
        )
