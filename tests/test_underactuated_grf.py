"""Tests of the shooting objective's ground-reaction and dense-velocity terms
(``ResidualWeights.grf_weight_per_bw``, ``dense_velocity_weight_s``), their exact derivatives,
and the velocity-excess metric (``compute_velocity_excess``).

Central differences are the independent reference of the derivatives, as in
``test_sensitivity.py``: the tuned contact of Winter's walk (springs only, no dampers) is
continuous at touchdown and lift-off, so a small difference does not straddle a jump.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from humanbody.contact.params import ContactParams
from humanbody.dynamics.batch import compute_batch_dynamics
from humanbody.exceptions import InputError
from humanbody.io.winter import load_winter_trial, winter_stride_trajectory
from humanbody.model.load import GRAVITY_M_S2, load_model
from humanbody.model.subjects import winter_subject
from humanbody.underactuated import (
    ResidualWeights,
    ShootingProblem,
    StepActuated,
    UnderactuatedConfig,
    nominal_contact,
)
from humanbody.underactuated.fit import _initial_params
from humanbody.underactuated.metrics import compute_problem_metrics, compute_velocity_excess


@pytest.fixture(scope="module")
def walk():
    """Winter's subject, stride and trial."""
    subject = load_model(winter_subject())
    return subject, winter_stride_trajectory(subject), load_winter_trial(subject)


@pytest.fixture(scope="module")
def body(walk):
    return walk[0]


@pytest.fixture(scope="module")
def stride(walk):
    return walk[1]


@pytest.fixture(scope="module")
def trial(walk):
    return walk[2]


@pytest.fixture(scope="module")
def tuned(body, stride, trial):
    """The tuned contact of Winter's walk: K only, no dampers (continuous at touchdown)."""
    nominal = nominal_contact(body, stride, trial=trial)
    return ContactParams(2242.0, 19880.0, 0.0, 0.0, ground_height_m=nominal.ground_height_m)


NONE = ResidualWeights(grf_weight_per_bw=0.0, dense_velocity_weight_s=0.0)
"""The residual without the two terms."""


def _problem(body, stride, trial, contact, weights, integrator="semi-implicit-euler", start=False):
    config = UnderactuatedConfig()
    joints = {
        r: (StepActuated(n_levels=4) if isinstance(s, StepActuated) else s)
        for r, s in config.joints.items()
    }
    return ShootingProblem(
        body,
        stride,
        UnderactuatedConfig(joints=joints),
        contact,
        trial,
        integrator=integrator,
        weights=weights,
        consistent_start=start,
    )


def _seeded_vector(problem, seed):
    """The fit's start perturbed by a seeded draw, the dampers kept inside their bounds (the
    clamp at 0 would halve a difference)."""
    rng = np.random.default_rng(seed)
    x = problem.vector_from(_initial_params(problem)) / problem.scale
    x = x + rng.uniform(-0.2, 0.2, x.size)
    for j, (_, kind, _) in enumerate(problem.slots):
        if kind == "damping":
            x[j] = max(x[j], 0.5)
    return x


@pytest.mark.parametrize(
    ("seed", "integrator", "start", "eps", "tolerance"),
    [
        (0, "semi-implicit-euler", False, 1e-5, 1e-4),
        (1, "semi-implicit-euler", True, 1e-5, 3e-4),
        (2, "semi-implicit-euler", True, 1e-5, 3e-4),
        (5, "rk4", True, 1e-5, 4e-4),
    ],
)
def test_the_grf_and_dense_velocity_derivatives_match_central_differences(
    body, stride, trial, tuned, seed, integrator, start, eps, tolerance
):
    weights = ResidualWeights(
        grf_weight_per_bw=1.0, dense_velocity_weight_s=0.3, grf_horizontal_share=0.5
    )
    problem = _problem(body, stride, trial, tuned, weights, integrator, start)
    x = _seeded_vector(problem, seed)
    residual, jac = problem.residual_jacobian(x)
    assert residual.size == problem.n_residuals()
    # The sensitivity rollout's residuals are simulate's, to rounding (Jᵀf instead of fext).
    np.testing.assert_allclose(residual, problem.residual(x), rtol=0.0, atol=1e-9)
    numeric = np.column_stack(
        [
            (problem.residual(x + eps * e) - problem.residual(x - eps * e)) / (2 * eps)
            for e in np.eye(x.size)
        ]
    )
    # The new rows: after the old residual's (weights without the two terms); with the
    # consistent start (whose q₀ moves with the parameters) every row.
    old = _problem(body, stride, trial, tuned, NONE, integrator).n_residuals()
    new = slice(0 if start else old, residual.size)
    # Relative to a column's largest entry, seen at seed 0: truncation ~eps²·|r‴| (the swing
    # ankle's levels, whose light foot makes the dense velocity rows large: 2e-4 at eps 1e-4,
    # 2e-6 at 1e-5, falling as eps²) and rounding ~1e-16·|r|/eps (the stance hip's small
    # column: 1.3e-5 at 1e-5); 1e-4 is above both. The consistent start's solves (bisection,
    # Newton) add noise that grows as 1/eps (seed 2, the stance hip's levels: 1.1e-4 at
    # 1e-5), hence 3e-4 there; a larger step straddles a contact switch of the swing ankle's
    # levels at seed 2 (28 % off at 3e-5, 4e-7 at 1e-5, seen). RK4's own small jumps
    # (test_sensitivity.py) take 4e-4, at a seed (5) whose rollout has none within 1e-5
    # (seed 3 has one: a swing ankle level 30 % off).
    scale = np.abs(numeric[new]).max(axis=0)
    assert np.all(scale > 0.0)
    error = np.abs(jac[new] - numeric[new]).max(axis=0) / scale
    assert np.all(error <= tolerance), [
        (problem.slots[j], error[j]) for j in np.argsort(error)[-3:]
    ]


def test_the_grf_weight_appends_the_reaction_error_in_body_weights(body, stride, trial, tuned):
    plain = _problem(body, stride, trial, tuned, NONE)
    x = _seeded_vector(plain, 4)
    old = plain.residual(x)
    assert not plain.grf_in_residual
    simulation = plain.simulate(plain.params_from(x * plain.scale))
    # The measured and simulated right-foot force at the samples, computed here on their own.
    time_s = np.asarray(stride.time_s)[plain.samples] - plain.t0_s
    foot = simulation.foot_force_N("right")
    simulated = np.column_stack([np.interp(time_s, simulation.time_s, foot[:, i]) for i in (0, 1)])
    measured = trial.reactions["right"].force_in_world_N[plain.samples, :2]
    body_weight_N = body.body_mass_kg * GRAVITY_M_S2
    for w, share in ((0.5, 1.0), (2.0, 1.0), (2.0, 0.25)):
        weights = ResidualWeights(
            grf_weight_per_bw=w, dense_velocity_weight_s=0.0, grf_horizontal_share=share
        )
        residual = _problem(body, stride, trial, tuned, weights).residual(x)
        # Zero weight is the old residual exactly; a weight appends w·(F − F_ref)/(m·g),
        # its x component times the horizontal share.
        np.testing.assert_array_equal(residual[: old.size], old)
        tail = residual[old.size :].reshape(-1, 2)
        expected = w * (simulated - measured) / body_weight_N * [share, 1.0]
        # Interpolation at the samples (frac vs np.interp on times): rounding, 1e-10 of 1 BW.
        np.testing.assert_allclose(tail, expected, rtol=0.0, atol=1e-10)
    zero = _problem(body, stride, trial, tuned, NONE)
    np.testing.assert_array_equal(zero.residual(x), old)


def test_the_dense_velocity_term_is_every_steps_velocity_error(body, stride, trial, tuned):
    plain = _problem(body, stride, trial, tuned, NONE)
    x = _seeded_vector(plain, 5)
    old = plain.residual(x)
    weighted = _problem(
        body,
        stride,
        trial,
        tuned,
        ResidualWeights(grf_weight_per_bw=0.0, dense_velocity_weight_s=0.2),
    )
    residual = weighted.residual(x)
    np.testing.assert_array_equal(residual[: old.size], old)
    simulation = plain.simulate(plain.params_from(x * plain.scale))
    time_s = np.asarray(stride.time_s) - plain.t0_s
    reference = np.column_stack(
        [np.interp(simulation.time_s, time_s, stride.v[:, i]) for i in plain.iv]
    )
    spacing_s = np.ptp(time_s[plain.samples]) / (plain.samples.size - 1)
    expected = 0.2 * math.sqrt(plain.dt_s / spacing_s) * (simulation.v[:, plain.iv] - reference)
    assert residual.size - old.size == (plain.steps + 1) * len(plain.iv)
    # The same interpolation on the same times: rounding only.
    np.testing.assert_allclose(residual[old.size :], expected.ravel(), rtol=0.0, atol=1e-12)


def test_the_velocity_excess_finds_a_spike_between_two_samples():
    reference_t = np.linspace(0.0, 0.38, 27)  # samples 14.6 ms apart, as Winter's
    reference = 3.0 * np.sin(2 * np.pi * reference_t / 0.38)
    steps = np.arange(951) * 4e-4
    simulated = np.interp(steps, reference_t, reference) + 0.5
    simulated[30:36] += np.array([1.0, 3.0, 6.0, 9.0, 4.0, 1.0])  # 12–14 ms: no sample there
    excess, at_s = compute_velocity_excess(steps, simulated, reference_t, reference)
    # The spike's top (9) plus the constant offset, at step 33: exact up to rounding.
    assert excess == pytest.approx(9.5, abs=1e-12)
    assert at_s == pytest.approx(33 * 4e-4, abs=1e-15)
    on_samples = np.interp(reference_t, steps, simulated) - reference
    assert np.abs(on_samples).max() < 0.6  # the samples themselves see only the offset
    with pytest.raises(InputError, match="simulated_rad_s"):
        compute_velocity_excess(steps, simulated[:-1], reference_t, reference)


def test_the_metrics_report_the_velocity_excess_of_every_joint(body, stride, trial, tuned):
    problem = _problem(body, stride, trial, tuned, NONE)
    x = _seeded_vector(problem, 6)
    simulation = problem.simulate(problem.params_from(x * problem.scale))
    metrics = compute_problem_metrics(problem, simulation)
    time_s = np.asarray(stride.time_s) - problem.t0_s
    worst = 0.0
    for k, role in enumerate(problem.roles):
        reference = np.interp(simulation.time_s, time_s, stride.v[:, problem.iv[k]])
        excess = np.abs(simulation.v[:, problem.iv[k]] - reference).max()
        assert metrics[f"{role}_velocity_excess_max_rad_s"] == pytest.approx(excess, abs=1e-12)
        worst = max(worst, excess)
    assert metrics["velocity_excess_max_rad_s"] == pytest.approx(worst, abs=1e-12)
    assert 12.0 <= metrics["velocity_excess_pct"] <= 50.0


@pytest.mark.parametrize("seed", [7, 8, 9])
def test_the_consistent_start_balances_the_ankle_and_its_derivative_is_the_differences(
    body, stride, trial, tuned, seed
):
    problem = _problem(body, stride, trial, tuned, NONE, start=True)
    x = _seeded_vector(problem, seed)
    params = problem.params_from(x * problem.scale)
    q0, dq0_dp = problem.initial_state(params)
    assert problem.start_roles == ("stance_ankle",)
    k = [problem.roles.index(role) for role in problem.start_roles]
    iq, iv = [problem.iq[i] for i in k], [problem.iv[i] for i in k]
    # Only the root's height and the stance ankle move, by a few mm and degrees here.
    moved = np.flatnonzero(q0 != problem.q0)
    assert sorted(moved.tolist()) == sorted([1, *iq])
    assert abs(q0[1] - problem.q0[1]) < 0.01
    assert np.abs(q0[iq] - problem.q0[iq]).max() < math.radians(10.0)
    # The root's height: the contact's first vertical force is the measured one at 12 %.
    height_only = problem.start_q  # before the ankle's shift
    _, forces = compute_batch_dynamics(
        problem.sim_body, height_only[None], problem.v0[None], np.zeros((1, 9)), tuned
    )
    measured = np.interp(12.0, stride.cycle_pct, trial.reactions["right"].force_in_world_N[:, 1])
    # Bisection to 6 cm/2⁶⁰, times K_y per point: below 1e-9 N.
    assert forces[0, :, 1].sum() == pytest.approx(measured, abs=1e-6)
    # simulate's own first step (not the sensitivity's dynamics): Δv/h is the initial
    # acceleration, which must be the reference's at start_pct.
    simulation = problem.simulate(params, steps=1)
    first = (simulation.v[1, iv] - simulation.v[0, iv]) / problem.dt_s
    reference = [np.interp(12.0, stride.cycle_pct, stride.a[:, i]) for i in iv]
    # Newton stops at a step of 1e-12 rad; times the joints' stiffness over their inertia
    # (~1e6 1/s²) that leaves ~1e-6 rad/s² against accelerations of ~10-1000 rad/s².
    np.testing.assert_allclose(first, reference, rtol=0.0, atol=1e-4)
    plain = _problem(body, stride, trial, tuned, NONE)
    unbalanced = plain.simulate(params, steps=1)
    off = (unbalanced.v[1, iv] - unbalanced.v[0, iv]) / problem.dt_s - np.array(reference)
    assert np.abs(off).max() > 1.0
    # dq₀/dx against central differences of the Newton solution (step 1e-4 scaled: truncation
    # ~1e-8 of the column, the solve's own tolerance 1e-12 rad / 1e-4 = 1e-8 rad per unit).
    eps = 1e-4
    numeric = []
    for e in np.eye(x.size):
        plus = problem.initial_state(problem.params_from((x + eps * e) * problem.scale))[0]
        minus = problem.initial_state(problem.params_from((x - eps * e) * problem.scale))[0]
        numeric.append((plus[iq] - minus[iq]) / (2 * eps))
    exact = dq0_dp[iv] * problem.scale
    assert np.abs(exact).max() > 0.0
    np.testing.assert_allclose(
        exact, np.array(numeric).T, rtol=0.0, atol=1e-6 * np.abs(exact).max()
    )
    assert np.all(np.delete(dq0_dp, iv, axis=0) == 0.0)


def test_the_batch_and_single_rollouts_give_the_same_new_residuals(body, stride, trial, tuned):
    """The finite-difference path's batch reads the reaction and every step's velocity from
    its own records, and starts each rollout where ``initial_state`` puts it."""
    weights = ResidualWeights(grf_weight_per_bw=1.0, dense_velocity_weight_s=0.3)
    problem = _problem(body, stride, trial, tuned, weights, start=True)
    assert problem.batch_supported()
    vectors = [_seeded_vector(problem, seed) for seed in (10, 11, 12)]
    batch = problem.residuals_batch(vectors)
    for x, residual in zip(vectors, batch, strict=True):
        single = problem.residual(x)
        assert single.size == problem.n_residuals() > NONE_SIZE
        # The same step as simulate's (Jᵀf instead of fext in one place): rounding only.
        np.testing.assert_allclose(residual, single, rtol=0.0, atol=1e-9)


NONE_SIZE = 26 * 14  # the angle fit's residuals: 26 samples × (7 angles + 7 rates)


def test_the_fits_default_weights_have_the_reaction_in_single_support_only(body, stride, trial):
    from humanbody.underactuated.fit import FitOptions, _problem

    single = _problem(body, stride, None, None, None, trial, FitOptions(), None)
    assert single.grf_in_residual and single.weights == ResidualWeights()
    assert single.start_roles == ("stance_ankle",)
    whole = _problem(
        body, stride, UnderactuatedConfig.stride(), None, None, trial, FitOptions(), None
    )
    assert not whole.grf_in_residual and whole.weights.dense_velocity_weight_s == 0.0
    assert whole.start_roles == ()
    chosen = ResidualWeights(grf_weight_per_bw=0.7)
    options = FitOptions(weights=chosen)
    assert (
        _problem(body, stride, None, None, None, trial, options, options.weights).weights == chosen
    )


def test_the_objective_flags_reach_the_fit_and_the_json(capsys):
    """--grf-weight, --dense-velocity-weight and --no-consistent-start are the weights and
    start the fit used (``params.objective``); without them, the fit's defaults; a negative
    weight is a one-line error naming the field."""
    import json

    from humanbody.cli import simulate as cli_simulate
    from humanbody.underactuated import UnderactuatedConfig, default_weights

    quick = ["--json", "--starts", "1", "--max-iterations", "1", "--levels", "4"]
    flags = ["--grf-weight", "0.25", "--dense-velocity-weight", "0", "--no-consistent-start"]
    assert cli_simulate.main(quick + flags) == 0
    objective = json.loads(capsys.readouterr().out)["params"]["objective"]
    assert objective["grf_weight_per_bw"] == 0.25
    assert objective["dense_velocity_weight_s"] == 0.0
    assert objective["consistent_start"] is False
    # The fit itself uses them: the same one-evaluation fit with the reaction weighed 40
    # times more ends at a larger cost (equal costs: the weight never reached the fit).
    assert cli_simulate.main(quick + flags[2:] + ["--grf-weight", "10"]) == 0
    heavier = json.loads(capsys.readouterr().out)["params"]
    assert cli_simulate.main(quick + flags) == 0
    lighter = json.loads(capsys.readouterr().out)["params"]
    assert heavier["cost"] > 2.0 * lighter["cost"]
    assert cli_simulate.main(quick) == 0
    objective = json.loads(capsys.readouterr().out)["params"]["objective"]
    default = default_weights(UnderactuatedConfig())
    assert objective["grf_weight_per_bw"] == default.grf_weight_per_bw > 0.0
    assert objective["dense_velocity_weight_s"] == default.dense_velocity_weight_s > 0.0
    assert objective["consistent_start"] is True
    assert cli_simulate.main(["--grf-weight", "-1", "--max-iterations", "1"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "grf_weight_per_bw" in err and "-1" in err
