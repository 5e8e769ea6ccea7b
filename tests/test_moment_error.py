"""Tests of the moment-error decomposition (humanbody.tuning.moment_error).

References: identities (the parts sum to the total; the total is the difference of two
inverse-dynamics runs) over seeded random contact models, and analytic cases where the
"measured" reaction is the model's own wrench with one component changed, so that exactly
one part must carry the whole error and the others must vanish.
"""

from __future__ import annotations

import numpy as np
import pytest

from humanbody import (
    ContactParams,
    FootReaction,
    InputError,
    inverse_dynamics,
    load_model,
    load_winter,
    winter_stride_trajectory,
    winter_subject,
)
from humanbody.tuning.moment_error import MOMENT_ERROR_PARTS, compute_moment_error_parts

SIDES = ("right", "left")
JOINTS = tuple(f"{s}_{j}" for s in SIDES for j in ("hip", "knee", "ankle"))
#: Torques are sums of products of forces ~1e3 N and lever arms ~1 m, and each part is a
#: difference of inverse-dynamics runs: rounding is ~1e-13 N·m; 1e-9 N·m is far above it
#: and far below any physical part (the smallest reported are ~1 N·m).
ATOL_NM = 1e-9


@pytest.fixture(scope="module")
def winter():
    body = load_model(winter_subject())
    return body, winter_stride_trajectory(body, load_winter())


def _random_contact(rng: np.random.Generator) -> tuple[ContactParams, np.ndarray]:
    contact = ContactParams(
        K_x_N_per_m=float(rng.uniform(1e3, 5e4)),
        K_y_N_per_m=float(rng.uniform(1e4, 8e4)),
        D_x_Ns_per_m=float(rng.uniform(0.0, 500.0)),
        D_y_Ns_per_m=float(rng.uniform(0.0, 500.0)),
        ground_height_m=float(rng.uniform(-0.01, 0.01)),
    )
    offsets = np.column_stack([rng.uniform(-0.02, 0.02, 4), rng.uniform(-0.05, -0.02, 4)])
    return contact, offsets


def _own_wrench(result, ground_y: float, change=None) -> dict[str, FootReaction]:
    """Each foot's reaction of ``result`` as a measured one, at its centre of pressure on
    its ground line, with ``change(side, force, cop)`` applied in place."""
    reactions = {}
    for side in SIDES:
        n = len(result.time_s)
        force = np.zeros((n, 3))
        force[:, :2] = result.grf_in_world_N[side]
        cop = np.zeros((n, 3))
        cop[:, 0] = np.nan_to_num(result.cop_x_m[side])
        cop[:, 1] = ground_y
        if change is not None:
            change(side, force, cop)
        reactions[side] = FootReaction(force, cop)
    return reactions


@pytest.mark.parametrize("seed", range(6))
def test_parts_sum_to_the_total_and_the_total_is_the_torque_difference(winter, seed):
    body, trajectory = winter
    rng = np.random.default_rng(seed)
    contact, offsets = _random_contact(rng)
    model = inverse_dynamics(body, trajectory, contact, sole_offsets_m=offsets)
    shift = rng.uniform(-0.03, 0.03)

    def perturb(side, force, cop):  # a different "measured" reaction: every part non-zero
        force[:, 0] *= rng.uniform(0.5, 1.5)
        force[:, 1] *= rng.uniform(0.8, 1.2)
        cop[:, 0] += shift

    measured = _own_wrench(model, contact.ground_height_m, perturb)
    parts = compute_moment_error_parts(body, trajectory, model, measured)
    reference = inverse_dynamics(body, trajectory, measured_grf=measured)
    for joint in JOINTS:
        total = parts.total_Nm[joint]
        expected = model.joint_torque_Nm[joint] - reference.joint_torque_Nm[joint]
        np.testing.assert_allclose(total, expected, atol=ATOL_NM)
        summed = sum(parts.parts_Nm[part][joint] for part in MOMENT_ERROR_PARTS)
        np.testing.assert_allclose(summed, total, atol=ATOL_NM)
        assert np.abs(total).max() > 1.0  # the perturbation is visible


def _single_change(winter, change):
    body, trajectory = winter
    contact, offsets = _random_contact(np.random.default_rng(42))
    model = inverse_dynamics(body, trajectory, contact, sole_offsets_m=offsets)
    measured = _own_wrench(model, contact.ground_height_m, change)
    return model, compute_moment_error_parts(body, trajectory, model, measured)


def test_the_model_against_its_own_wrench_has_no_error(winter):
    _, parts = _single_change(winter, None)
    for joint in JOINTS:
        np.testing.assert_allclose(parts.total_Nm[joint], 0.0, atol=ATOL_NM)
        for part in MOMENT_ERROR_PARTS:
            np.testing.assert_allclose(parts.parts_Nm[part][joint], 0.0, atol=ATOL_NM)


@pytest.mark.parametrize(("part", "component"), [("vertical", 1), ("horizontal", 0)])
def test_a_force_component_changed_alone_is_all_in_its_part(winter, part, component):
    def scale(side, force, cop):
        force[:, component] *= 1.3

    _, parts = _single_change(winter, scale)
    for joint in JOINTS:
        assert np.abs(parts.total_Nm[joint]).max() > 1.0
        np.testing.assert_allclose(
            parts.parts_Nm[part][joint], parts.total_Nm[joint], atol=ATOL_NM
        )
        for other in set(MOMENT_ERROR_PARTS) - {part}:
            np.testing.assert_allclose(parts.parts_Nm[other][joint], 0.0, atol=ATOL_NM)


def test_a_shifted_centre_of_pressure_is_all_in_the_point_part(winter):
    """Moving the point of application by Δx changes the moment about every joint of that
    leg by the same Δx·F_y (the lever arm changes by Δx for each of them)."""
    shift_m = 0.02

    def move(side, force, cop):
        if side == "right":
            cop[:, 0] -= shift_m

    model, parts = _single_change(winter, move)
    fy = model.grf_in_world_N["right"][:, 1]
    loaded = fy > 1.0  # where the model has a centre of pressure (the module's rule)
    for joint in JOINTS:
        point = parts.parts_Nm["point"][joint]
        np.testing.assert_allclose(point, parts.total_Nm[joint], atol=ATOL_NM)
        for other in ("vertical", "horizontal"):
            np.testing.assert_allclose(parts.parts_Nm[other][joint], 0.0, atol=ATOL_NM)
        if joint.startswith("right"):
            np.testing.assert_allclose(np.abs(point[loaded]), shift_m * fy[loaded], atol=1e-6)
        else:
            np.testing.assert_allclose(point, 0.0, atol=ATOL_NM)


def test_rms_per_kilogram_and_bad_masks(winter):
    def scale(side, force, cop):
        force[:, 1] *= 1.1

    _, parts = _single_change(winter, scale)
    rms = parts.rms_Nm_per_kg()
    total = parts.total_Nm["right_knee"]
    assert rms["right_knee"]["total"] == pytest.approx(
        np.sqrt(np.mean(total**2)) / parts.body_mass_kg
    )
    assert rms["right_knee"]["vertical"] == pytest.approx(rms["right_knee"]["total"])
    with pytest.raises(InputError, match="mask"):
        parts.rms_Nm_per_kg(np.zeros(len(parts.time_s), dtype=bool))
    with pytest.raises(InputError, match="mask"):
        parts.rms_Nm_per_kg(np.ones(3, dtype=bool))


def test_refuses_a_result_without_a_contact_model_and_missing_feet(winter):
    body, trajectory = winter
    contact, offsets = _random_contact(np.random.default_rng(1))
    model = inverse_dynamics(body, trajectory, contact, sole_offsets_m=offsets)
    measured = _own_wrench(model, contact.ground_height_m)
    plain = inverse_dynamics(body, trajectory, measured_grf=measured)
    with pytest.raises(InputError, match="contact model"):
        compute_moment_error_parts(body, trajectory, plain, measured)
    with pytest.raises(InputError, match="both feet"):
        compute_moment_error_parts(body, trajectory, model, {"right": measured["right"]})


def test_force_and_point_changed_together_are_split_evenly(winter):
    """With the vertical force scaled by s and the point moved by Δx, the point's part is
    Δx times the mean of the two vertical forces (neither order of the swaps favoured),
    not Δx times either one."""
    shift_m, scale = 0.02, 1.5

    def both(side, force, cop):
        if side == "right":
            force[:, 1] *= scale
            cop[:, 0] -= shift_m

    model, parts = _single_change(winter, both)
    fy = model.grf_in_world_N["right"][:, 1]
    loaded = fy > 1.0
    expected = shift_m * 0.5 * (fy + scale * fy)
    for joint in ("right_hip", "right_knee", "right_ankle"):
        point = parts.parts_Nm["point"][joint]
        np.testing.assert_allclose(np.abs(point[loaded]), expected[loaded], atol=1e-6)
        summed = sum(parts.parts_Nm[p][joint] for p in MOMENT_ERROR_PARTS)
        np.testing.assert_allclose(summed, parts.total_Nm[joint], atol=ATOL_NM)
