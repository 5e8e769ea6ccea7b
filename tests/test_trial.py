"""The trial layer: events from a foot's force, phases, the measured reactions applied to
the model (world or relative to the measured foot, with the free moment), Winter's stride
as one trial among others."""

from __future__ import annotations

import numpy as np
import pytest

from humanbody.dynamics.inverse import inverse_dynamics
from humanbody.exceptions import DataError, InputError
from humanbody.io.winter import load_winter_trial
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.trial.foot_events import detect_foot_events
from humanbody.trial.record import FootPose, FootReaction, Trial


def _pulse_force(time_s, on_s, off_s, peak_N=700.0):
    """A smooth stance of known threshold crossings: a half-sine lifted by nothing."""
    force = np.zeros_like(time_s)
    inside = (time_s > on_s) & (time_s < off_s)
    force[inside] = peak_N * np.sin(np.pi * (time_s[inside] - on_s) / (off_s - on_s))
    return force


def _crossings(on_s, off_s, peak_N, threshold_N):
    # sin(π u) = threshold/peak at u = asin(·)/π and 1 − that.
    u = np.arcsin(threshold_N / peak_N) / np.pi
    return on_s + u * (off_s - on_s), off_s - u * (off_s - on_s)


@pytest.mark.parametrize("seed", range(10))
def test_events_at_the_threshold_crossings(seed):
    """Random stances sampled at 600 Hz: events within a sample's linear-interpolation
    error of the analytic 20 N crossings (the half-sine's curvature over 1/600 s: ≪ 1 ms)."""
    rng = np.random.default_rng(seed)
    time = np.arange(0.0, 3.0, 1 / 600)
    first = rng.uniform(0.2, 1.2)
    on = np.array([first, first + rng.uniform(0.9, 1.6)])  # the second may outlast the record
    duration = rng.uniform(0.5, 0.7, 2)
    force = sum(_pulse_force(time, a, a + d) for a, d in zip(on, duration, strict=True))
    events = detect_foot_events(time, force)
    expected = [_crossings(a, a + d, 700.0, 20.0) for a, d in zip(on, duration, strict=True)]
    if on[1] + duration[1] >= 3.0:  # still loaded at the end: no toe-off there
        expected_off = [expected[0][1]]
    else:
        expected_off = [e[1] for e in expected]
    np.testing.assert_allclose(events.heel_strike_s, [e[0] for e in expected], atol=2e-4)
    np.testing.assert_allclose(events.toe_off_s, expected_off, atol=2e-4)
    assert not events.initially_loaded


def test_noise_makes_no_events():
    """A 10 ms spike above the threshold in swing and a 10 ms dropout in stance are shorter
    than the 50 ms minimum: one contact, two events."""
    time = np.arange(0.0, 2.0, 1 / 600)
    force = _pulse_force(time, 0.5, 1.1)
    force[(time > 1.5) & (time < 1.51)] = 60.0
    force[(time > 0.8) & (time < 0.81)] = 5.0
    events = detect_foot_events(time, force)
    assert events.heel_strike_s.size == 1 and events.toe_off_s.size == 1
    # Without the minimum duration the noise makes events: the filter is doing the work.
    raw = detect_foot_events(time, force, min_duration_s=0.0)
    assert raw.heel_strike_s.size == 3


def test_loaded_from_the_start_has_no_heel_strike():
    time = np.linspace(0.0, 1.0, 101)
    force = np.where(time < 0.4, 600.0, 0.0)
    events = detect_foot_events(time, force)
    assert events.heel_strike_s.size == 0 and events.initially_loaded
    # 600 N at 0.39 s, 0 N at 0.40 s: 20 N is crossed 580/600 of the way.
    assert events.toe_off_s == pytest.approx([0.39 + 0.01 * (580 / 600)], abs=1e-12)
    assert events.stance_intervals(0.0, 1.0) == ((0.0, events.toe_off_s[0]),)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"threshold_N": 0.0}, "threshold_N"),
        ({"threshold_N": float("nan")}, "threshold_N"),
        ({"min_duration_s": -1.0}, "min_duration_s"),
    ],
)
def test_event_arguments_are_checked(kwargs, match):
    with pytest.raises(InputError, match=match):
        detect_foot_events([0.0, 1.0], [0.0, 100.0], **kwargs)


def test_event_times_must_increase():
    with pytest.raises(InputError, match="strictly increasing"):
        detect_foot_events([0.0, 0.0, 1.0], [0.0, 50.0, 0.0])


@pytest.fixture(scope="module")
def winter():
    body = load_model(winter_subject())
    return body, load_winter_trial(body)


def test_winter_trial_phases_are_his(winter):
    """Winter's events: right stance 0–60.87 %, left heel contact at 50 %, left toe-off at
    10.87 %; double support is where both are loaded, nowhere else."""
    _, trial = winter
    pct = trial.trajectory.cycle_pct
    right, left = trial.phase_mask("right", "stance"), trial.phase_mask("left", "stance")
    # Frame 70 (60.87 %) is the toe-off itself: phases are half-open, [strike, toe-off).
    toe_off_pct = 100 * (70 - 28) / 69
    np.testing.assert_array_equal(right, pct < toe_off_pct - 1e-9)
    np.testing.assert_array_equal(left, (pct < toe_off_pct - 50 - 1e-9) | (pct >= 50.0))
    np.testing.assert_array_equal(trial.phase_mask("right", "double_support"), right & left)
    single = trial.phase_mask("right", "single_support")
    assert pct[single].min() > 10.8 and pct[single].max() < 50.0
    start, end = trial.single_support_window("right")
    assert 100 * start / trial.time_s[-1] == pytest.approx(10.87, abs=0.01)
    assert 100 * end / trial.time_s[-1] == pytest.approx(50.0, abs=1e-9)
    assert len(trial.cycles("right")) == 1 and trial.cycles("left") == ()


def _shifted_reactions(trial, offset_m):
    """The same reactions with each CoP and its measured foot moved rigidly by offset_m."""
    out = {}
    for side, r in trial.reactions.items():
        out[side] = FootReaction(
            r.force_in_world_N,
            r.cop_in_world_m + np.r_[offset_m, 0.0],
            r.moment_in_world_Nm,
            FootPose(np.zeros((trial.n_samples, 2)) + offset_m, np.zeros(trial.n_samples)),
        )
    return out


def test_relative_cop_is_invariant_to_where_the_measured_foot_was(winter):
    """Moving the measured foot and its CoP together must not change the moments, since the
    CoP is applied relative to the model's foot; the world CoP (no measured foot) does
    change them. Relative to a measured foot at the model's own pose, the point is the
    world CoP again: 1e-9 N·m is rounding of ~1e2 N·m sums."""
    body, trial = winter
    from humanbody.dynamics.stride_kinematics import compute_stride_kinematics

    kin = compute_stride_kinematics(body, trial.trajectory, left_foot="model", periodic=False)
    own = {}
    for side, r in trial.reactions.items():
        foot = kin.applied_motion[side]
        own[side] = FootReaction(
            r.force_in_world_N,
            r.cop_in_world_m,
            None,
            FootPose(foot.origin_m, foot.pitch_rad),
        )
    world = inverse_dynamics(body, trial.trajectory, measured_grf=trial, left_foot="model")
    same = inverse_dynamics(body, trial.trajectory, measured_grf=own, left_foot="model")
    for name, torque in world.joint_torque_Nm.items():
        np.testing.assert_allclose(same.joint_torque_Nm[name], torque, atol=1e-9)
    a = inverse_dynamics(
        body, trial.trajectory, measured_grf=_shifted_reactions(trial, np.r_[0.3, 0.1])
    )
    b = inverse_dynamics(
        body, trial.trajectory, measured_grf=_shifted_reactions(trial, np.r_[-0.2, 0.05])
    )
    for name in a.joint_torque_Nm:
        np.testing.assert_allclose(a.joint_torque_Nm[name], b.joint_torque_Nm[name], atol=1e-9)
    assert (
        np.max(np.abs(a.joint_torque_Nm["right_ankle"] - world.joint_torque_Nm["right_ankle"]))
        > 1.0
    )


@pytest.mark.parametrize("seed", range(5))
def test_free_moment_is_a_couple_on_the_foot(winter, seed):
    """A moment M_z on the foot equals a force pair (+F, −F) a distance d apart with
    F·d = M_z: every joint carrying the foot, and the root, feel M_z; the other leg's
    joints nothing. 1e-9 N·m: rounding."""
    body, trial = winter
    rng = np.random.default_rng(seed)
    n = trial.n_samples
    moment = rng.normal(0.0, 5.0, n)
    with_couple = {
        side: FootReaction(
            r.force_in_world_N,
            r.cop_in_world_m,
            np.column_stack(
                [np.zeros(n), rng.normal(0, 3, n), moment if side == "right" else 0 * moment]
            ),
        )
        for side, r in trial.reactions.items()
    }
    base = inverse_dynamics(body, trial.trajectory, measured_grf=trial)
    loaded = np.all(np.isfinite(trial.reactions["right"].cop_in_world_m), axis=1)
    result = inverse_dynamics(body, trial.trajectory, measured_grf=with_couple)
    for joint in ("hip", "knee", "ankle"):
        delta = result.joint_torque_Nm[f"right_{joint}"] - base.joint_torque_Nm[f"right_{joint}"]
        np.testing.assert_allclose(delta, np.where(loaded, -moment, 0.0), atol=1e-9)
        other = result.joint_torque_Nm[f"left_{joint}"] - base.joint_torque_Nm[f"left_{joint}"]
        np.testing.assert_allclose(other, 0.0, atol=1e-9)
    np.testing.assert_allclose(
        result.root_residual_moment_Nm - base.root_residual_moment_Nm,
        np.where(loaded, -moment, 0.0),
        atol=1e-9,
    )


def test_reaction_checks(winter):
    _, trial = winter
    n = trial.n_samples
    force = np.zeros((n, 3))
    force[:, 1] = 500.0
    cop = np.full((n, 3), np.nan)
    with pytest.raises(InputError, match="cop_in_world_m must be finite where the foot"):
        FootReaction(force, cop)
    with pytest.raises(InputError, match=r"force_in_world_N must have shape \(n, 3\)"):
        FootReaction(force[:, :2], cop)
    heavy = {
        side: FootReaction(r.force_in_world_N * 9.81, r.cop_in_world_m)
        for side, r in trial.reactions.items()
    }
    # Newtons read as kilogram-force × 9.81 again: ~10 body weights, refused.
    with pytest.raises(DataError, match="body weights"):
        Trial.from_arrays("x", trial.subject, trial.trajectory, heavy)


def test_from_arrays_detects_events(winter):
    _, trial = winter
    built = Trial.from_arrays("mine", trial.subject, trial.trajectory, trial.reactions)
    # Winter's left toe-off is at 10.87 % of the cycle, sampled at 1.43 %: one sample.
    assert built.events["left"].toe_off_s[0] == pytest.approx(
        trial.events["left"].toe_off_s[0], abs=trial.time_s[1]
    )
