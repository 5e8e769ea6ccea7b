"""Ramped step torques: the three forms of the drives agree, ramp 0 is the step, the ramp is
continuous, the exact level derivative is the finite differences'."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from humanbody.cli import simulate as cli_simulate
from humanbody.dynamics.drives import PassiveJoint, StepTorque
from humanbody.exceptions import InputError
from humanbody.underactuated import UnderactuatedConfig, UnderactuatedParams
from humanbody.underactuated.config import STRIDE_RAMP_S
from humanbody.underactuated.drives import (
    RampedStepTorque,
    UniformTable,
    build_batch_torques,
    build_joint_drives,
    build_torque_derivatives,
    check_ramp,
    ramp_blend,
    ramp_blend_at,
)

DT_S = 1e-3
STEPS = 400  # 0.4 s: the derivative table's horizon
ROLES = ("a_hip", "a_knee", "a_ankle")
IQ, IV, NV = (4, 5, 6), (3, 4, 5), 6  # a planar root (nq 4 + joints, nv 3 + joints)


def _params(rng: np.random.Generator) -> UnderactuatedParams:
    """Uneven switch grids (shortest interval >= 50 ms), random levels, one spring."""
    switches, levels = {}, {}
    for role, n in zip(ROLES, (5, 4, 6), strict=True):
        gaps = rng.uniform(0.05, 0.1, n - 1)
        switches[role] = (0.0, *np.cumsum(gaps).tolist())
        levels[role] = tuple(rng.normal(0.0, 30.0, n).tolist())
    passive = {"a_knee": PassiveJoint(*rng.uniform((50.0, 0.5, -0.3), (400.0, 5.0, 0.3)))}
    return UnderactuatedParams(switches, levels, passive)


def _state(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    pitch = rng.uniform(-0.2, 0.2)
    q = np.concatenate([[0.1, 0.9, np.cos(pitch), np.sin(pitch)], rng.uniform(-1.0, 1.0, 3)])
    return q, rng.normal(0.0, 2.0, NV)


def _tables():
    flat = UniformTable(np.array([0.0, 1.0]), np.array([0.0, 0.0]))
    return flat, flat


def _three_forms(params: UnderactuatedParams, ramp_s: float):
    """The per-joint drives, the batch torques and the derivative tables of ``params``."""
    pitch, rate = _tables()
    names = {role: role for role in ROLES}
    drives = build_joint_drives(ROLES, names, params, None, {}, pitch, rate, ramp_s)
    batch = build_batch_torques(ROLES, IQ, IV, NV, [params], None, {}, pitch, rate, ramp_s)
    slots = [(r, "level", i) for r in ROLES for i in range(len(params.levels_Nm[r]))]
    exact = build_torque_derivatives(
        ROLES, IQ, IV, NV, params, slots, None, {}, pitch, rate, DT_S, STEPS, ramp_s
    )
    return drives, batch, exact, slots


def _per_joint(drives, t, q, v) -> np.ndarray:
    tau = np.zeros(NV)
    for role, iq, iv in zip(ROLES, IQ, IV, strict=True):
        drive = drives[role]
        if drive.passive is not None:
            tau[iv] += drive.passive.torque_Nm(q[iq], v[iv])
        tau[iv] += drive.actuation(t, q, v)
    return tau


def _half_step_times(rng: np.random.Generator, params: UnderactuatedParams, ramp_s: float):
    """Random half-step times plus those nearest to every switch and ramp edge."""
    k = list(rng.integers(0, 2 * STEPS + 1, 60))
    for times in params.switch_times_s.values():
        for s in times:
            for edge in (s - 0.5 * ramp_s, s, s + 0.5 * ramp_s):
                k.append(int(np.clip(round(2.0 * edge / DT_S), 0, 2 * STEPS)))
    return [0.5 * DT_S * kk for kk in k]


@pytest.mark.parametrize("ramp_s", [0.0, 0.01, 0.04])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_three_forms_give_the_same_torque(seed, ramp_s):
    rng = np.random.default_rng(seed)
    params = _params(rng)
    drives, batch, exact, _ = _three_forms(params, ramp_s)
    for t in _half_step_times(rng, params, ramp_s):
        q, v = _state(rng)
        a = _per_joint(drives, t, q, v)
        b = batch(t, q[None], v[None])[0]
        c = exact(t, q, v)[0]
        # The same blend and the same spring formula; the per-joint sum adds the spring and
        # the level in another order: rounding of torques up to ~100 N·m, ~1e-13 N·m.
        np.testing.assert_allclose(b, a, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(c, a, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_ramp_zero_is_the_step_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    params = _params(rng)
    drives, batch, exact, _ = _three_forms(params, 0.0)
    switches = [s for times in params.switch_times_s.values() for s in times]
    times = [
        *_half_step_times(rng, params, 0.0),
        *rng.uniform(-0.05, 0.5, 40).tolist(),
        *switches,  # at a switch the step already holds the new level
    ]
    q, v = _state(rng)
    for role, iv in zip(ROLES, IV, strict=True):
        step = StepTorque(params.switch_times_s[role], params.levels_Nm[role])
        assert isinstance(drives[role].actuation, StepTorque)
        spring = params.passive.get(role)
        for t in times:
            want = step(t, q, v)
            assert drives[role].actuation(t, q, v) == want
            if spring is None:  # the level alone: exactly the step's value
                assert batch(t, q[None], v[None])[0, iv] == want
                if 0.0 <= t <= STEPS * DT_S and abs(2.0 * t / DT_S - round(2.0 * t / DT_S)) < 1e-9:
                    assert exact(t, q, v)[0][iv] == want


@pytest.mark.parametrize("seed", [6, 7])
def test_the_exact_level_derivative_matches_central_differences(seed):
    rng = np.random.default_rng(seed)
    params = _params(rng)
    ramp_s = 0.03
    _, _, exact, slots = _three_forms(params, ramp_s)
    h = 1e-3  # N·m: τ is linear in the levels, so the central difference is exact to rounding
    on_ramp = 0
    for t in _half_step_times(rng, params, ramp_s):
        q, v = _state(rng)
        d_dp = exact(t, q, v)[3].copy()
        for j, (role, _, i) in enumerate(slots):
            levels = list(params.levels_Nm[role])
            columns = []
            for sign in (1.0, -1.0):
                changed = dict(params.levels_Nm)
                changed[role] = tuple([*levels[:i], levels[i] + sign * h, *levels[i + 1 :]])
                moved = UnderactuatedParams(params.switch_times_s, changed, params.passive)
                columns.append(_three_forms(moved, ramp_s)[2](t, q, v)[0].copy())
            fd = (columns[0] - columns[1]) / (2.0 * h)
            # Rounding of ~100 N·m torques over 2h = 2e-3 N·m: ~1e-10.
            np.testing.assert_allclose(d_dp[:, j], fd, rtol=0.0, atol=1e-9)
        nonzero = np.count_nonzero(d_dp, axis=1)
        assert nonzero.max() <= 2  # one level in force, or two blended on a ramp
        on_ramp += int(nonzero.max() == 2)
    assert on_ramp > 0  # the times did visit the ramps


@pytest.mark.parametrize("seed", [8, 9, 10])
def test_a_ramps_torque_is_continuous_at_the_switch(seed):
    rng = np.random.default_rng(seed)
    gaps = rng.uniform(0.05, 0.1, 5)
    times = (0.0, *np.cumsum(gaps).tolist())
    levels = tuple(rng.normal(0.0, 30.0, 6).tolist())
    ramp_s = float(rng.uniform(0.005, 0.05))
    drive = RampedStepTorque(times, levels, ramp_s)
    eps = 1e-9
    for j in range(1, len(times)):
        s, before, after = times[j], levels[j - 1], levels[j]
        # Analytic: half the change at the switch, the levels themselves at the ramp's ends,
        # and a slope of (after − before)/ramp_s in between (rounding: ~1e-12 N·m).
        assert drive(s, None, None) == pytest.approx(0.5 * (before + after), abs=1e-9)
        assert drive(s - 0.5 * ramp_s, None, None) == pytest.approx(before, abs=1e-9)
        assert drive(s + 0.5 * ramp_s, None, None) == pytest.approx(after, abs=1e-9)
        jump = drive(s + eps, None, None) - drive(s - eps, None, None)
        assert jump == pytest.approx(2.0 * eps * (after - before) / ramp_s, abs=1e-9)
        quarter = drive(s + 0.25 * ramp_s, None, None)
        assert quarter == pytest.approx(before + 0.75 * (after - before), abs=1e-9)


def test_the_blend_at_many_times_is_the_scalar_blend():
    rng = np.random.default_rng(11)
    times = (0.0, 0.07, 0.15, 0.21)
    t = np.concatenate([rng.uniform(-0.05, 0.3, 500), times, np.array(times) + 0.01])
    for ramp_s in (0.0, 0.02, 0.06):
        i, w = ramp_blend_at(times, ramp_s, t)
        scalar = [ramp_blend(times, ramp_s, float(x)) for x in t]
        assert i.tolist() == [s[0] for s in scalar]
        assert w.tolist() == [s[1] for s in scalar]  # the same arithmetic: exactly equal


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: check_ramp(-0.01, (0.0, 0.1)), "ramp_s"),
        (lambda: check_ramp(float("nan"), (0.0, 0.1)), "ramp_s"),
        (lambda: check_ramp(0.11, (0.0, 0.1, 0.3), "right_ankle"), "right_ankle"),
        (lambda: RampedStepTorque((0.0, 0.1), (1.0, 2.0), 0.2), "shortest interval"),
        (lambda: UnderactuatedConfig(ramp_s=-1.0), "ramp_s"),
        (lambda: UnderactuatedConfig.stride(ramp_s="x"), "ramp_s"),
    ],
)
def test_bad_ramps_raise_input_error_naming_the_field(make, message):
    with pytest.raises(InputError, match=message):
        make()


def test_the_defaults_are_steps_for_single_support_and_the_sweeps_for_the_stride():
    assert UnderactuatedConfig().ramp_s == 0.0
    assert UnderactuatedConfig.stride().ramp_s == STRIDE_RAMP_S


def test_the_ramp_flag_reaches_the_options_in_seconds():
    parser = argparse.ArgumentParser()
    cli_simulate.add_arguments(parser)
    options = cli_simulate.build_simulate_options(parser.parse_args(["--ramp-ms", "25"]))
    assert options.ramp_s == pytest.approx(0.025)
    assert cli_simulate.build_simulate_options(parser.parse_args([])).ramp_s is None
    with pytest.raises(SystemExit):
        parser.parse_args(["--ramp-ms", "-5"])


# --- through the shooting problem ------------------------------------------------------------


def test_a_ramped_fits_three_rollouts_agree_and_its_jacobian_is_the_differences():
    """Single support with 4 levels (105 ms apart) and 40 ms ramps, the tuned contact of
    Winter's walk (K only: its forces are continuous in the state): the per-joint rollout,
    the batch's and the sensitivity rollout give the same residuals, and the exact Jacobian
    is the central differences'."""
    from humanbody.contact.params import ContactParams
    from humanbody.io.winter import load_winter_trial, winter_stride_trajectory
    from humanbody.model.load import load_model
    from humanbody.model.subjects import winter_subject
    from humanbody.underactuated import ShootingProblem, StepActuated, nominal_contact
    from humanbody.underactuated.fit import _initial_params

    body = load_model(winter_subject())
    stride, trial = winter_stride_trajectory(body), load_winter_trial(body)
    joints = {
        r: (StepActuated(n_levels=4) if isinstance(s, StepActuated) else s)
        for r, s in UnderactuatedConfig().joints.items()
    }
    config = UnderactuatedConfig(joints=joints, ramp_s=0.04)
    ground = nominal_contact(body, stride, trial=trial).ground_height_m
    contact = ContactParams(2242.0, 19880.0, 0.0, 0.0, ground_height_m=ground)
    problem = ShootingProblem(body, stride, config, contact, trial)
    x = problem.vector_from(_initial_params(problem)) / problem.scale
    for j, (_, kind, _) in enumerate(problem.slots):
        if kind == "damping":
            x[j] = max(x[j], 0.5)  # inside its bounds: the clamp at 0 would halve a difference
    residual, jac = problem.residual_jacobian(x)
    stepped = ShootingProblem(body, stride, UnderactuatedConfig(joints=joints), contact, trial)
    # The ramps act: the same parameters with steps roll out elsewhere (by ~1e-3 rad).
    assert np.abs(stepped.residual(x) - residual).max() > 1e-4
    # The same rollouts to rounding (contact as Jᵀf instead of fext): ~1e-12 rad.
    np.testing.assert_allclose(residual, problem.residual(x), rtol=0.0, atol=1e-10)
    np.testing.assert_allclose(
        problem.residuals_batch([x])[0], problem.residual(x), rtol=0.0, atol=1e-10
    )
    eps = 1e-4  # scaled units: 1 mN·m of a level, 10 mN·m/rad of a stiffness, 10 µrad
    numeric = np.column_stack(
        [
            (problem.residual(x + eps * e) - problem.residual(x - eps * e)) / (2 * eps)
            for e in np.eye(x.size)
        ]
    )
    # Truncation ~eps²·|r‴| ≈ 1e-8 per unit, rounding ≈ 1e-12: 1e-4 of each column's largest
    # entry, the tolerance of the step-torque test of the exact Jacobian (test_sensitivity).
    scale = np.abs(numeric).max(axis=0)
    assert np.all(scale > 0.0)
    error = np.abs(jac - numeric).max(axis=0) / scale
    assert np.all(error <= 1e-4), [(problem.slots[j], error[j]) for j in np.argsort(error)[-3:]]


def test_the_json_reports_the_ramp_and_a_too_long_one_is_a_one_line_error(capsys):
    import json

    code = cli_simulate.main(
        ["--json", "--starts", "1", "--max-iterations", "1", "--levels", "4", "--ramp-ms", "20"]
    )
    assert code == 0
    assert json.loads(capsys.readouterr().out)["params"]["ramp_s"] == pytest.approx(0.02)
    # 4 levels over single support's 0.42 s: 105 ms apart, so a 300 ms ramp cannot fit.
    code = cli_simulate.main(["--levels", "4", "--max-iterations", "1", "--ramp-ms", "300"])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1
    assert "ramp_s" in err and "0.3 s" in err and "shortest interval" in err
