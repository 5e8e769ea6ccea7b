"""Inverse dynamics of Winter's stride (humanbody.dynamics.inverse) and the ``inverse``/``tune``
command line (humanbody.cli.inverse): identities, Winter's own moments, bad input."""

from __future__ import annotations

import csv
import json
from functools import partial

import numpy as np
import pinocchio as pin
import pytest

from humanbody.cli.inverse import CSV_COLUMNS, main
from humanbody.compare import MOMENT_KEYS, compute_metrics, winter_reference
from humanbody.contact.joint_forces import point_forces_to_joint_forces
from humanbody.contact.params import ContactParams
from humanbody.dynamics.inverse import inverse_dynamics as _inverse_dynamics
from humanbody.dynamics.stride_kinematics import JOINT_NAMES
from humanbody.dynamics.stride_kinematics import (
    compute_stride_kinematics as _compute_stride_kinematics,
)
from humanbody.exceptions import InputError
from humanbody.io.winter import load_winter_trial, winter_stride_trajectory
from humanbody.io.winter_tables import load_winter
from humanbody.model.load import GRAVITY_M_S2, load_model
from humanbody.model.subjects import winter_subject
from humanbody.trial.cycle import shift_half_stride
from humanbody.trial.trajectory import resample_trajectory

# Winter measured the right leg only: on his stride the left foot's contact is the right
# foot's half a stride later (the library's default, left_foot="model", is for trials
# whose left foot was measured).
inverse_dynamics = partial(_inverse_dynamics, left_foot="shifted_right")
compute_stride_kinematics = partial(_compute_stride_kinematics, left_foot="shifted_right")


# A stiff-enough contact that every foot carries load over its stance (values of the order
# of the tuned ones; the identities below hold for any constants).
CONTACT = ContactParams(5.0e3, 2.0e4, 150.0, 80.0, friction_coefficient=0.4)
OFFSETS_M = np.array([[0.02, -0.045], [0.05, -0.05], [0.03, -0.032], [0.0, -0.028]])


@pytest.fixture(scope="module")
def gait():
    return load_winter()


@pytest.fixture(scope="module")
def setup(gait):
    body = load_model(winter_subject())
    trajectory = winter_stride_trajectory(body, gait)
    return body, trajectory, winter_reference(gait, trajectory)


@pytest.fixture(scope="module")
def winter_bsip(gait):
    body = load_model(winter_subject(bsip="winter1990"))
    trajectory = winter_stride_trajectory(body, gait)
    return body, trajectory, winter_reference(gait, trajectory)


# --- Winter's measured ground reaction at his centre of pressure -----------------------


def test_measured_grf_reproduces_winter_moments_with_his_bsip(gait, winter_bsip):
    """Same segment parameters as Winter's own link-segment analysis: the remaining
    differences are his rounding (moments printed to 0.1 N·m) and filtering, measured
    at 0.007-0.008 N·m/kg; 0.015 leaves room for the platform's rounding, 0.03 is the
    target (docs/inverse.md)."""
    body, trajectory, reference = winter_bsip
    metrics = compute_metrics(
        inverse_dynamics(body, trajectory, measured_grf=load_winter_trial(body, gait)), reference
    )
    for joint in ("ankle", "knee", "hip"):
        assert metrics[f"{joint}_moment_rmse_Nm_per_kg"] <= 0.015, joint
        assert metrics[f"{joint}_moment_r"] >= 0.999, joint


def test_measured_grf_moments_with_dumas_bsip(gait, setup):
    """Dumas's leg masses and inertias differ from Dempster's (thigh 0.146 vs 0.100 of
    body mass for a woman): the ankle (foot only) and knee stay within the target 0.03
    N·m/kg, the hip, which integrates thigh and shank inertia, within 0.06 (0.050
    measured); the shapes agree to r >= 0.995."""
    body, trajectory, reference = setup
    metrics = compute_metrics(
        inverse_dynamics(body, trajectory, measured_grf=load_winter_trial(body, gait)), reference
    )
    assert metrics["ankle_moment_rmse_Nm_per_kg"] <= 0.03
    assert metrics["knee_moment_rmse_Nm_per_kg"] <= 0.03
    assert metrics["hip_moment_rmse_Nm_per_kg"] <= 0.06
    for joint in ("ankle", "knee", "hip"):
        assert metrics[f"{joint}_moment_r"] >= 0.995, joint


def test_measured_grf_is_applied_where_winter_measured_it(gait, setup):
    body, trajectory, reference = setup
    result = inverse_dynamics(body, trajectory, measured_grf=load_winter_trial(body, gait))
    rows = gait.stride_slice
    stance = reference.stance
    np.testing.assert_array_equal(
        result.grf_in_world_N["right"][stance], gait.reactions.grf_in_world_N[rows][stance]
    )
    # The CoP is recovered from the applied wrench: exact up to rounding (1e-12 m).
    np.testing.assert_allclose(
        result.cop_x_m["right"][stance], gait.reactions.cop_x_m[rows][stance], atol=1e-12
    )
    closed = gait.reactions.grf_in_world_N[rows].copy()
    closed[-1] = closed[0]
    np.testing.assert_allclose(
        result.grf_in_world_N["left"],
        shift_half_stride(closed, method="linear", detrend=False),
        atol=1e-12,
    )


# --- identities -------------------------------------------------------------------------


def test_external_forces_match_jacobian_transpose(setup):
    """fext (joint-local forces) and τ = RNEA(q, v, a) − Σ Jᵀf must agree at every
    sample: contact points at the frames themselves (no offsets, the ground raised to
    the model's sole instead) so that their frame Jacobians apply directly."""
    body, trajectory, _ = setup
    raised = ContactParams(5.0e3, 2.0e4, 150.0, 80.0, ground_height_m=0.04)
    result = inverse_dynamics(body, trajectory, raised)
    model, data = body.model, body.create_data()
    ids = [*body.contact_frame_ids["right"], *body.contact_frame_ids["left"]]
    forces = result.contact_forces.force_N
    assert np.abs(forces).max() > 100.0  # the test means something only under load
    for k in range(trajectory.n_samples):
        q, v, a = trajectory.q[k], trajectory.v[k], trajectory.a[k]
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        tau = pin.rnea(model, data, q, v, a).copy()
        for i, frame in enumerate(ids):
            jacobian = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
            tau -= jacobian[:3].T @ np.r_[forces[k, i], 0.0]
        # Sums of ~1e3 N·m terms: rounding ~1e-10.
        np.testing.assert_allclose(result.tau[k], tau, atol=1e-8)


def test_no_ground_gives_the_momentum_rate_at_the_root(setup):
    """Without external forces the root residual force is the whole body's
    m·(a_com − g) (Newton's law for the system); checked with Pinocchio's own CoM."""
    body, trajectory, _ = setup
    result = inverse_dynamics(body, trajectory)
    model, data = body.model, body.create_data()
    mass = body.body_mass_kg
    for k in range(0, trajectory.n_samples, 7):
        pin.centerOfMass(model, data, trajectory.q[k], trajectory.v[k], trajectory.a[k])
        expected = mass * (data.acom[0][:2] - np.array([0.0, -GRAVITY_M_S2]))
        np.testing.assert_allclose(result.root_residual_force_in_world_N[k], expected, atol=1e-8)


def test_powers_are_torque_times_joint_velocity(setup):
    body, trajectory, _ = setup
    result = inverse_dynamics(body, trajectory, CONTACT, sole_offsets_m=OFFSETS_M)
    for name in JOINT_NAMES:
        velocity = trajectory.v[:, body.v_index(name)]
        np.testing.assert_array_equal(
            result.joint_power_W[name], result.joint_torque_Nm[name] * velocity
        )


def test_left_foot_repeats_the_right_half_a_stride_later(setup):
    """shifted_right: the left contact runs on the right foot's motion shifted by half a
    stride, so its reaction is the right one shifted. They differ where the contact law
    meets the interpolation (kinematics shifted by a spline between samples, forces
    linearly): 1.5 % of body weight RMS measured with the slipping anchor, below 2 %."""
    body, trajectory, reference = setup
    result = inverse_dynamics(body, trajectory, CONTACT, sole_offsets_m=OFFSETS_M)
    shifted = shift_half_stride(result.grf_in_world_N["right"], method="linear", detrend=False)
    difference = result.grf_in_world_N["left"] - shifted
    assert np.sqrt(np.mean(difference**2)) < 0.02 * reference.body_weight_N


def test_model_left_foot_sinks_without_the_symmetric_hip(setup):
    """The documented reason for shifted_right: hung from the right trochanter marker,
    the model's own left heel sinks > 1 cm lower than the right heel ever does (16 mm)."""
    body, trajectory, _ = setup
    kin = compute_stride_kinematics(body, trajectory, left_foot="model")
    heel = kin.sole_points_m[:1]
    left = kin.contact_motion["left"].points(heel)[0][kin.n_warmup :, 0, 1]
    right = kin.contact_motion["right"].points(heel)[0][kin.n_warmup :, 0, 1]
    assert right.min() - left.min() > 0.01


def test_warm_up_anchors_the_left_foot_before_the_first_sample(setup):
    """At 0 % the left foot has been on the ground since 50 % of the previous stride:
    its anchors come from that touchdown, not from the first sample."""
    body, trajectory, _ = setup
    result = inverse_dynamics(
        body, trajectory, ContactParams(5e3, 2e4, 0.0, 0.0), sole_offsets_m=OFFSETS_M
    )
    forces = result.contact_forces
    left = slice(4, 8)
    touching = forces.in_contact[0, left]
    assert touching.any()
    kin = compute_stride_kinematics(body, trajectory)
    x0 = kin.contact_motion["left"].points(kin.sole_points_m + OFFSETS_M)[0][kin.n_warmup, :, 0]
    assert np.all(np.abs(forces.anchor_x_m[0, left][touching] - x0[touching]) > 1e-3)


# --- bad input --------------------------------------------------------------------------


def test_bad_inputs_raise_input_errors(gait, setup):
    body, trajectory, _ = setup
    with pytest.raises(InputError, match="either contact or measured_grf"):
        inverse_dynamics(body, trajectory, CONTACT, measured_grf=load_winter_trial(body, gait))
    with pytest.raises(InputError, match="sole_offsets_m"):
        inverse_dynamics(body, trajectory, CONTACT, sole_offsets_m=np.zeros(3))
    with pytest.raises(InputError, match="left_foot"):
        inverse_dynamics(body, trajectory, CONTACT, left_foot="mirror")
    with pytest.raises(InputError, match="contact must be"):
        inverse_dynamics(body, trajectory, {"K": 1.0})
    with pytest.raises(InputError, match="has 70 samples, the motion 101"):
        inverse_dynamics(
            body, resample_trajectory(trajectory), measured_grf=load_winter_trial(body, gait)
        )
    with pytest.raises(InputError, match="load_winter_trial"):
        inverse_dynamics(body, trajectory, measured_grf=gait)
    free = load_model(winter_subject(), base="free-flyer")
    with pytest.raises(InputError, match="planar"):
        inverse_dynamics(free, trajectory)
    part = type(trajectory)(
        trajectory.time_s[:30],
        trajectory.q[:30],
        trajectory.v[:30],
        trajectory.a[:30],
        trajectory.cycle_pct[:30],
    )
    with pytest.raises(InputError, match="one gait cycle"):
        inverse_dynamics(body, part, CONTACT)
    # A part of a stride works without the stride's assumptions.
    result = inverse_dynamics(body, part, CONTACT, left_foot="model", periodic=False)
    assert result.n_samples == 30


# --- command line -----------------------------------------------------------------------


def test_tune_and_inverse_cli(tmp_path, capsys):
    assert main(["tune", "--json", "--plots", str(tmp_path)]) == 0
    first = capsys.readouterr().out
    document = json.loads(first)
    params = document["params"]
    assert params["K_x_N_per_m"] > 0.0 and params["K_y_N_per_m"] > 0.0
    assert params["D_x_Ns_per_m"] >= 0.0 and params["D_y_Ns_per_m"] >= 0.0
    # docs/inverse.md's tuned contact (K_y 18 312 N/m, D_x 171 N·s/m); 5 %: the geometry
    # search's grid may land a neighbouring cell on another platform's rounding.
    assert params["K_y_N_per_m"] == pytest.approx(18_312.0, rel=0.05)
    assert params["D_x_Ns_per_m"] == pytest.approx(171.4, rel=0.05)
    ContactParams(
        *(params[k] for k in ("K_x_N_per_m", "K_y_N_per_m", "D_x_Ns_per_m", "D_y_Ns_per_m"))
    )
    assert "sole_0_heel_offset_y_m" in document["params"]
    expected = {
        "grf_vertical_rmse_bw",
        "grf_vertical_r",
        "grf_horizontal_rmse_bw",
        "grf_horizontal_r",
        *MOMENT_KEYS,
        "root_residual_rms_N",
    }
    assert expected <= set(document["metrics"])
    assert (tmp_path / "tune_grf.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    params = tmp_path / "tune.json"
    params.write_text(first, encoding="utf-8")

    csv_path = tmp_path / "series.csv"
    assert main(["inverse", "--json", "--params", str(params), "--csv", str(csv_path)]) == 0
    inverse = json.loads(capsys.readouterr().out)
    assert expected <= set(inverse["metrics"])
    assert set(MOMENT_KEYS) <= set(inverse["metrics_measured_grf"])
    assert set(MOMENT_KEYS) <= set(inverse["metrics_measured_grf_winter1990_bsip"])
    # The same contact read back: the metrics of the tuning, to their printed digits.
    for key in ("grf_vertical_rmse_bw", "ankle_moment_r"):
        assert inverse["metrics"][key] == pytest.approx(document["metrics"][key], rel=1e-4)
    with csv_path.open(encoding="utf-8") as handle:
        rows = list(csv.reader(handle))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert len(rows) == 1 + 70

    # Deterministic: the same bytes twice.
    assert main(["inverse", "--params", str(params)]) == 0
    table = capsys.readouterr().out
    assert main(["inverse", "--params", str(params)]) == 0
    assert capsys.readouterr().out == table
    assert "ankle_moment_rmse_Nm_per_kg" in table


def test_cli_errors_are_one_line(tmp_path, capsys):
    assert main(["inverse", "--params", str(tmp_path / "missing.json")]) == 1
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "missing.json" in error and "Traceback" not in error
    bad = tmp_path / "bad.json"
    bad.write_text('{"params": {"K_x_N_per_m": 1}}', encoding="utf-8")
    assert main(["inverse", "--params", str(bad)]) == 1
    assert "lacks" in capsys.readouterr().err
    assert main(["tune", "--plots", str(tmp_path / "nowhere")]) == 1
    assert "does not exist" in capsys.readouterr().err
    with pytest.raises(SystemExit) as usage:
        main(["tune", "--moment-weight", "2"])
    assert usage.value.code == 2


# --- the vectorised path against Pinocchio, sample by sample -----------------------------


def test_kinematics_match_pinocchio_per_sample(setup):
    """compute_stride_kinematics does the chain compiled and RNEA batched; a plain loop
    of forwardKinematics, getVelocity and rnea must give the same numbers. Positions of
    ~1 m, angles, velocities of ~5 m/s and torques of ~1e3 N·m (the root's) computed in
    a different order: rounding ~1e-13, hence 1e-9."""
    body, trajectory, _ = setup
    kin = compute_stride_kinematics(body, trajectory, left_foot="model", periodic=False)
    model, data = body.model, body.create_data()
    pitch = {side: np.empty(trajectory.n_samples) for side in ("right", "left")}
    for k in range(trajectory.n_samples):
        q, v, a = trajectory.q[k], trajectory.v[k], trajectory.a[k]
        np.testing.assert_allclose(
            kin.tau_free[k], pin.rnea(model, data, q, v, a), rtol=0.0, atol=1e-9
        )
        pin.forwardKinematics(model, data, q, v)
        for name in JOINT_NAMES:
            placement = data.oMi[body.joint_id(name)]
            np.testing.assert_allclose(
                kin.joint_origin_m[name][k], placement.translation[:2], rtol=0.0, atol=1e-9
            )
        for side in ("right", "left"):
            j = body.joint_id(f"{side}_ankle")
            motion = kin.applied_motion[side]
            np.testing.assert_allclose(
                motion.origin_m[k], data.oMi[j].translation[:2], rtol=0.0, atol=1e-9
            )
            twist = pin.getVelocity(model, data, j, pin.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(
                motion.origin_velocity_m_s[k], twist.linear[:2], rtol=0.0, atol=1e-9
            )
            assert motion.angular_velocity_rad_s[k] == pytest.approx(twist.angular[2], abs=1e-9)
            rotation = data.oMi[j].rotation
            pitch[side][k] = np.arctan2(rotation[1, 0], rotation[0, 0])
        np.testing.assert_allclose(
            kin.root_origin_m[k], data.oMi[1].translation[:2], rtol=0.0, atol=1e-9
        )
    for side in ("right", "left"):
        np.testing.assert_allclose(
            kin.applied_motion[side].pitch_rad, np.unwrap(pitch[side]), rtol=0.0, atol=1e-9
        )


@pytest.mark.parametrize("source", ["contact", "measured_grf"])
def test_torques_match_rnea_with_external_forces(gait, setup, source):
    """The generalized contact forces computed in numpy (τ = RNEA − Jᵀf) against
    ``pin.rnea`` with the same point forces as ``fext``, sample by sample, the points
    placed by Pinocchio's own kinematics. Torques of ~1e2-1e3 N·m summed in a different
    order: rounding ~1e-12, hence 1e-9."""
    body, trajectory, _ = setup
    model, data = body.model, body.create_data()
    if source == "contact":
        result = inverse_dynamics(body, trajectory, CONTACT, sole_offsets_m=OFFSETS_M)
        frames = [*body.contact_frame_ids["right"], *body.contact_frame_ids["left"]]
        local = compute_stride_kinematics(body, trajectory).sole_points_m + OFFSETS_M
        local = np.column_stack([np.tile(local, (2, 1)), np.zeros(len(frames))])
        force = result.contact_forces.force_N
    else:
        result = inverse_dynamics(body, trajectory, measured_grf=load_winter_trial(body, gait))
        frames = [body.frame_id("right_foot"), body.frame_id("left_foot")]
        force = np.stack([result.grf_in_world_N[s] for s in ("right", "left")], axis=1)
        # A force slid along its line of action to the ground (x = CoP, y = 0) has the
        # same wrench as where it was applied.
        cop = np.stack([result.cop_x_m[s] for s in ("right", "left")], axis=1)
        force = np.where(np.isnan(cop)[..., None], 0.0, force)
    parents = [model.frames[f].parentJoint for f in frames]
    for k in range(trajectory.n_samples):
        q, v, a = trajectory.q[k], trajectory.v[k], trajectory.a[k]
        pin.forwardKinematics(model, data, q)
        if source == "contact":
            point = np.array([data.oMi[j].act(r) for j, r in zip(parents, local, strict=True)])
        else:
            z = [data.oMi[j].translation[2] for j in parents]
            point = np.column_stack([np.nan_to_num(cop[k]), np.zeros(2), z])
        fext = point_forces_to_joint_forces(
            model, data, frames, point, np.column_stack([force[k], np.zeros(len(frames))])
        )
        np.testing.assert_allclose(
            result.tau[k], pin.rnea(model, data, q, v, a, fext), rtol=0.0, atol=1e-9
        )


def test_left_contact_motion_is_the_right_one_shifted_field_by_field(setup):
    """The shifted right foot is built with one spline over all its fields; each field
    shifted on its own (x with its trend kept, the rest closing on the first sample)
    must give the same motion. Values of ~1 m and ~5 m/s: rounding ~1e-15, hence 1e-9."""
    body, trajectory, _ = setup
    kin = compute_stride_kinematics(body, trajectory)
    right, left = kin.applied_motion["right"], kin.contact_motion["left"]
    stride = slice(kin.n_warmup, None)
    expected = {
        "x": shift_half_stride(right.origin_m[:, 0]),
        "y": shift_half_stride(right.origin_m[:, 1], detrend=False),
        "pitch": shift_half_stride(right.pitch_rad, detrend=False),
        "velocity": shift_half_stride(right.origin_velocity_m_s, detrend=False),
        "omega": shift_half_stride(right.angular_velocity_rad_s, detrend=False),
    }
    got = {
        "x": left.origin_m[stride, 0],
        "y": left.origin_m[stride, 1],
        "pitch": left.pitch_rad[stride],
        "velocity": left.origin_velocity_m_s[stride],
        "omega": left.angular_velocity_rad_s[stride],
    }
    for name, values in expected.items():
        np.testing.assert_allclose(got[name], values, rtol=0.0, atol=1e-9, err_msg=name)
