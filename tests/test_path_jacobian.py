"""The exact Jacobian of the path-corrected tuning (humanbody.tuning.path_jacobian, and
``PathCorrectionOptions.jacobian``): against central differences of the residual itself at
seeded corrections away from the contact sets' switches, with every row block of the
objective (reactions, both legs' moments, root residual, centre of pressure), the power
law's spring and the fixed constants' depth variables; the variable projection against an
independent derivative of the normal equations."""

from __future__ import annotations

import numpy as np
import pytest
from test_path_correction import KD, OFFSETS, winter_stride

from humanbody.dynamics.inverse import compute_measured_reactions
from humanbody.dynamics.stride_kinematics import FOOT_SIDES
from humanbody.exceptions import InputError
from humanbody.io.winter import load_winter_trial
from humanbody.io.winter_tables import load_winter
from humanbody.tuning.path_correction import PathCorrectionOptions, _Objective
from humanbody.tuning.path_jacobian import projection_tangent
from humanbody.tuning.problem import JOINTS, ContactFitProblem, LegMoments

STEP = 1e-6
"""The central differences' step on the search variables (the correction over its bounds,
of order 1: a relative step of 1e-6, 5 nm of shift)."""


@pytest.fixture(scope="module")
def walk():
    """Winter's stride with its measured centres of pressure and both legs' moments."""
    body, _trajectory, kin, tau_free, reference = winter_stride()
    reactions = load_winter_trial(body, load_winter()).reactions
    point = compute_measured_reactions(reactions, kin)[1]
    left_tau = {j: kin.tau_free[:, body.v_index(f"left_{j}")] for j in JOINTS}
    legs = {
        "right": LegMoments(tau_free, reference.joint_moment_Nm, reference.stance),
        "left": LegMoments(left_tau, reference.joint_moment_Nm, ~reference.stance),
    }
    return kin, tau_free, reference, point, legs


def _problem(walk, exponent: float = 1.0) -> ContactFitProblem:
    """Every row block: reactions, both legs' moments, root residual, centre of pressure."""
    kin, tau_free, reference, point, legs = walk
    return ContactFitProblem(
        kin,
        reference,
        tau_free,
        0.3,
        0.5,
        vertical_exponent=exponent,
        cop_weight=0.2,
        cop_point_m=point,
        leg_moments=legs,
    )


def _masks(objective: _Objective, z: np.ndarray) -> list[np.ndarray]:
    """What the derivative holds fixed at z: the touching points, their touchdown samples
    (through the anchors' x, compared as the sample index), the loaded points and kd's
    support."""
    geo = objective.geometry(z[None])
    _, kd, _, _, active = objective.solve(geo)
    out = [kd[0] != 0.0]
    for side in FOOT_SIDES:
        touching = geo[side]["touching"][0]
        # A touchdown sample moves iff a touching set does, at or before it: covered.
        out += [touching, active[side][0]]
    return out


def _compare(objective: _Objective, seed: int) -> tuple[np.ndarray, np.ndarray, int]:
    """The exact Jacobian at a seeded z and central differences of the residual over the
    columns whose masks are the same at z ± h (the others are dropped: the residual jumps
    there); returns both, the kept columns only, and how many were kept."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(-0.9, 0.9, objective.total)
    exact = objective.exact_jacobian(z)
    here = _masks(objective, z)
    keep = []
    for i in range(objective.total):
        step = np.zeros(objective.total)
        step[i] = STEP
        same = all(
            all(np.array_equal(a, b) for a, b in zip(_masks(objective, z + s), here, strict=True))
            for s in (step, -step)
        )
        keep.append(same)
    keep = np.array(keep)
    steps = np.eye(objective.total)[keep] * STEP
    central = ((objective.residuals(z + steps) - objective.residuals(z - steps)) / (2 * STEP)).T
    return exact[:, keep], central, int(keep.sum())


# Tolerance: 1e-6 of the Jacobian's largest entry. Central differences err by h²/6·r‴ (about
# 1e-12 here) and by rounding, ε·|r|/h: measured 8e-8 of the column's scale at worst,
# 7e-9 of the largest entry with the constants fitted, 4e-9 with the constants fixed (whose
# residuals reach ~10). A dropped term of the chain is 1e-3 to 1 of that scale (measured,
# the report of this change), so the test tells them apart by three orders of magnitude.
RELATIVE_TOLERANCE = 1e-6


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("exponent", [1.0, 0.6])
def test_the_exact_jacobian_is_the_residuals_derivative(walk, seed, exponent):
    kin = walk[0]
    objective = _Objective(
        _problem(walk, exponent),
        kin,
        kin.sole_points_m + OFFSETS,
        PathCorrectionOptions(n_nodes=8),
        None,
    )
    if seed == 3 and exponent == 1.0:
        # This seed's D_y is clamped at 0: the Jacobian holds it there (measured).
        geo = objective.geometry(np.random.default_rng(seed).uniform(-0.9, 0.9, 48)[None])
        assert (objective.solve(geo)[1] == 0.0).any()
    exact, central, kept = _compare(objective, seed)
    # The masks switch at few of the 48 columns' ± 1e-6 steps: most columns are checked.
    assert kept >= 40
    scale = np.abs(central).max()
    np.testing.assert_allclose(exact, central, rtol=0, atol=RELATIVE_TOLERANCE * scale)


@pytest.mark.parametrize("seed", range(3))
def test_the_exact_jacobian_holds_with_fixed_constants_and_fitted_depths(walk, seed):
    """With ``fixed_kd`` the sole points' depths are variables too (4 more columns)."""
    kin = walk[0]
    objective = _Objective(
        _problem(walk),
        kin,
        kin.sole_points_m + OFFSETS,
        PathCorrectionOptions(n_nodes=8),
        KD,
    )
    exact, central, kept = _compare(objective, seed)
    assert kept >= 44  # of 52
    scale = np.abs(central).max()
    np.testing.assert_allclose(exact, central, rtol=0, atol=RELATIVE_TOLERANCE * scale)


@pytest.mark.parametrize("seed", range(5))
def test_the_projection_is_the_normal_equations_derivative(seed):
    """Golub-Pereyra's dr = P⊥·dA·kd − (A⁺)ᵀ·dAᵀ·r against an independent route: kd's
    derivative from the normal equations AᵀA·kd = Aᵀb differentiated, dr = dA·kd + A·dkd,
    with one clamped component (held at 0: its column drops out of both)."""
    rng = np.random.default_rng(seed)
    m, k, v = 30, 4, 3
    a = rng.normal(size=(m, k)) * np.array([1.0, 1e3, 1e-2, 10.0])  # K and D's scales
    b = rng.normal(size=m)
    d_a = rng.normal(size=(v, m, k)) * np.array([1.0, 1e3, 1e-2, 10.0])
    free = np.array([True, True, False, True])
    kd = np.zeros(k)
    kd[free] = np.linalg.lstsq(a[:, free], b, rcond=None)[0]
    r = a @ kd - b
    a_f, kd_f = a[:, free], kd[free]
    expected = []
    for d in d_a[..., free]:
        d_kd = np.linalg.solve(a_f.T @ a_f, d.T @ (b - a_f @ kd_f) - a_f.T @ d @ kd_f)
        expected.append(d @ kd_f + a_f @ d_kd)
    # 1e-10 of |dr|: two well-conditioned routes (condition ~1e3 after the scales).
    got = projection_tangent(a, kd, r, d_a)
    np.testing.assert_allclose(got, np.array(expected), rtol=0, atol=1e-10 * np.abs(got).max())
    # kd = 0 (every component clamped): r = −b whatever A.
    assert not projection_tangent(a, np.zeros(k), -b, d_a).any()


def test_both_jacobians_reach_a_fit_and_the_option_names_the_field(walk):
    """A few iterations of either Jacobian lower the objective from no correction; a bad
    name is refused naming the field and the valid ones."""
    from humanbody.tuning.path_correction import fit_path_correction

    kin, tau_free, reference, _, _ = walk
    problem = ContactFitProblem(kin, reference, tau_free, 0.1, 0.0)
    local = kin.sole_points_m + OFFSETS
    start = problem.solve_local(local)[0]
    for jacobian in ("exact", "finite-difference"):
        options = PathCorrectionOptions(n_nodes=6, max_evaluations=3, jacobian=jacobian)
        cost = fit_path_correction(problem, kin, local, options)[4]
        assert cost < start
    with pytest.raises(InputError, match="jacobian must be one of 'exact', 'finite-difference'"):
        PathCorrectionOptions(jacobian="analytic")


def test_the_command_line_offers_the_fits_jacobians(capsys):
    """The pipeline names the Jacobians without importing the fit: the same names; the
    command line refuses another before any work."""
    from humanbody.cli.main import main
    from humanbody.pipeline.tune import CORRECTION_JACOBIANS
    from humanbody.tuning.path_correction import JACOBIANS

    assert CORRECTION_JACOBIANS == JACOBIANS
    with pytest.raises(SystemExit) as exit_:
        main(["tune", "--correction-jacobian", "analytic"])
    assert exit_.value.code == 2
    assert "'exact', 'finite-difference'" in capsys.readouterr().err
