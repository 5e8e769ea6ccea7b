"""The path-corrected contact model (humanbody.tuning.path_correction, tuning.corrected) and
the centre-of-pressure rows of the tuning problem: the spline's identities, the wrench route
against the contact law's own inverse dynamics, the centre-of-pressure rows at a model's own
centre of pressure, and a round trip from known constants and a known correction."""

from __future__ import annotations

import numpy as np
import pytest

from humanbody.compare import GaitReference, winter_reference
from humanbody.contact.params import ContactParams
from humanbody.dynamics.inverse import compute_measured_reactions, inverse_dynamics
from humanbody.dynamics.stride_kinematics import FOOT_SIDES, compute_stride_kinematics
from humanbody.exceptions import InputError
from humanbody.io.winter import winter_stride_trajectory
from humanbody.io.winter_tables import load_winter
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.tuning.corrected import _reactions
from humanbody.tuning.path_correction import (
    PathCorrectionOptions,
    correct_problem_motion,
    fit_path_correction,
    spline_basis,
)
from humanbody.tuning.problem import JOINTS, ContactFitProblem

TRUE = ContactParams(3.0e4, 2.0e4, 200.0, 100.0)
KD = np.array([TRUE.K_x_N_per_m, TRUE.D_x_Ns_per_m, TRUE.K_y_N_per_m, TRUE.D_y_Ns_per_m])
# Sole depths on Winter's foot that touch the floor (those of tests/test_fit.py).
OFFSETS = np.array([[0.0, -0.044], [0.0, -0.040], [0.0, -0.033], [0.0, -0.029]])


# --- the spline -----------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("periodic", [True, False])
def test_the_spline_is_bounded_by_its_coefficients_and_its_rate_is_its_slope(seed, periodic):
    rng = np.random.default_rng(seed)
    n_nodes = int(rng.integers(4, 16))
    u = np.sort(rng.uniform(0.0, 1.0, 200))
    coefficients = rng.uniform(-1.0, 1.0, n_nodes)
    basis, rate = spline_basis(u, n_nodes, periodic=periodic)
    values = basis @ coefficients
    # The convex-hull property (1e-12: rounding): bounded coefficients bound the path.
    assert np.all(np.abs(values) <= np.abs(coefficients).max() + 1e-12)
    assert np.all(basis >= 0.0)
    # The rate is the derivative: central differences of step 1e-6 agree to O(h²)·β‴ ≈ 1e-8.
    h = 1e-6
    ahead = spline_basis(u + h, n_nodes, periodic=periodic)[0] @ coefficients
    behind = spline_basis(u - h, n_nodes, periodic=periodic)[0] @ coefficients
    np.testing.assert_allclose(rate @ coefficients, (ahead - behind) / (2 * h), atol=1e-6)
    if periodic:
        # A partition of unity, and one period: u and u + 1 are the same phase.
        np.testing.assert_allclose(basis.sum(axis=1), 1.0, atol=1e-12)
        np.testing.assert_allclose(spline_basis(u + 1.0, n_nodes, periodic=True)[0], basis)


def test_bad_correction_options_name_the_field():
    with pytest.raises(InputError, match="max_shift_m"):
        PathCorrectionOptions(max_shift_m=0.0)
    with pytest.raises(InputError, match="regularization"):
        PathCorrectionOptions(regularization=-1.0)


# --- the problem on Winter's stride -----------------------------------------------------------


def winter_stride() -> tuple:
    """Winter's model, stride, kinematics, right-leg torques without contact and reference."""
    gait = load_winter()
    body = load_model(winter_subject())
    trajectory = winter_stride_trajectory(body, gait)
    kin = compute_stride_kinematics(body, trajectory, left_foot="shifted_right")
    tau_free = {j: kin.tau_free[:, body.v_index(f"right_{j}")] for j in JOINTS}
    return body, trajectory, kin, tau_free, winter_reference(gait, trajectory)


@pytest.fixture(scope="module")
def winter():
    return winter_stride()


def _no_correction(n_nodes: int) -> dict:
    return {side: np.zeros((n_nodes, 3)) for side in FOOT_SIDES}


def test_a_zero_correction_is_the_kinematics_path(winter):
    _body, _trajectory, kin, tau_free, reference = winter
    problem = ContactFitProblem(kin, reference, tau_free, 0.3, 0.1)
    local = kin.sole_points_m + OFFSETS
    contact, left_applied, per_sample = correct_problem_motion(problem, kin, _no_correction(8), 8)
    corrected = problem.geometry(local, contact, left_applied)
    plain = problem.geometry(local)
    for side in FOOT_SIDES:
        for key, value in plain[side].items():
            np.testing.assert_array_equal(corrected[side][key], value)
        assert not per_sample[side].any()


@pytest.mark.parametrize("seed", range(3))
def test_the_corrected_velocities_are_the_rates_of_the_corrected_path(winter, seed):
    """The correction's rates enter the points' velocities: against central differences of
    the corrected positions over the samples (16 ms apart on a 12-node spline: the
    difference's error, h²/6·x‴, stays under 4 % of the rate's range)."""
    _body, _trajectory, kin, tau_free, reference = winter
    problem = ContactFitProblem(kin, reference, tau_free, 0.0, 0.0)
    rng = np.random.default_rng(seed)
    bounds = PathCorrectionOptions().bounds
    correction = {side: rng.uniform(-1, 1, (12, 3)) * bounds for side in FOOT_SIDES}
    corrected = correct_problem_motion(problem, kin, correction, 12)[0]
    t = np.asarray(kin.time_s)
    keep = slice(kin.n_warmup, None)
    for side in FOOT_SIDES:
        for position, velocity in ((0, 4), (1, 5)):
            added = corrected[side][position][keep, 0] - problem.contact[side][position][keep, 0]
            rate = corrected[side][velocity][keep, 0] - problem.contact[side][velocity][keep, 0]
            central = (added[2:] - added[:-2]) / (t[2:] - t[:-2])
            span = np.ptp(rate)
            np.testing.assert_allclose(central, rate[1:-1], atol=0.04 * span)
        pitch = np.arctan2(corrected[side][3][keep, 0], corrected[side][2][keep, 0])
        omega = corrected[side][6][keep, 0] - problem.contact[side][6][keep, 0]
        added = np.unwrap(pitch) - np.unwrap(np.asarray(kin.contact_motion[side].pitch_rad)[keep])
        central = (added[2:] - added[:-2]) / (t[2:] - t[:-2])
        np.testing.assert_allclose(central, omega[1:-1], atol=0.04 * np.ptp(omega))


def test_the_wrench_route_is_the_contact_laws_inverse_dynamics(winter):
    """Per-point forces summed into one wrench per foot at its centre of pressure give the
    contact law's own joint torques and root residual (the route the corrected model takes
    to the inverse dynamics)."""
    body, trajectory, kin, tau_free, reference = winter
    problem = ContactFitProblem(kin, reference, tau_free, 0.0, 0.0)
    geo = problem.geometry(kin.sole_points_m + OFFSETS)
    reactions = _reactions(problem, geo, KD, kin)
    route = inverse_dynamics(body, trajectory, measured_grf=reactions, left_foot="shifted_right")
    law = inverse_dynamics(
        body, trajectory, TRUE, sole_offsets_m=OFFSETS, left_foot="shifted_right"
    )
    # On the fitted samples (the closing one repeats the first, which the stride only
    # nearly is; no metric reads it). 1e-6 N·m on torques of ~100 N·m: the same forces
    # summed in another order, their moment taken through the centre of pressure.
    rows = reference.fit_samples
    for joint, torque in law.joint_torque_Nm.items():
        np.testing.assert_allclose(route.joint_torque_Nm[joint][rows], torque[rows], atol=1e-6)
    np.testing.assert_allclose(
        route.root_residual_force_in_world_N[rows],
        law.root_residual_force_in_world_N[rows],
        atol=1e-6,
    )
    for side in FOOT_SIDES:
        np.testing.assert_allclose(
            route.grf_in_world_N[side][rows], law.grf_in_world_N[side][rows], atol=1e-9
        )


def _synthetic(winter, correction: dict | None, n_nodes: int):
    """The contact law's reactions and torques from the true constants on the (corrected)
    path, as a reference, and its reactions (for the centre of pressure)."""
    body, trajectory, kin, tau_free, reference = winter
    problem = ContactFitProblem(kin, reference, tau_free, 0.0, 0.0)
    correction = _no_correction(n_nodes) if correction is None else correction
    contact, left_applied, _ = correct_problem_motion(problem, kin, correction, n_nodes)
    geo = problem.geometry(kin.sole_points_m + OFFSETS, contact, left_applied)
    reactions = _reactions(problem, geo, KD, kin)
    made = inverse_dynamics(body, trajectory, measured_grf=reactions, left_foot="shifted_right")
    synthetic = GaitReference(
        reference.cycle_pct,
        {side: made.grf_in_world_N[side] for side in FOOT_SIDES},
        {j: made.joint_torque_Nm[f"right_{j}"] for j in JOINTS},
        reference.stance,
        reference.fit_samples,
        reference.body_mass_kg,
    )
    return synthetic, reactions


def test_the_cop_rows_vanish_at_the_models_own_centre_of_pressure(winter):
    _body, _trajectory, kin, tau_free, _ = winter
    synthetic, reactions = _synthetic(winter, None, 8)
    point = compute_measured_reactions(reactions, kin)[1]
    problem = ContactFitProblem(
        kin, synthetic, tau_free, 0.3, 0.0, cop_weight=1.0, cop_point_m=point
    )
    _residual, kd, _, cost = problem.solve_geometry(problem.geometry(kin.sole_points_m + OFFSETS))
    # Every row, the centre of pressure's included, is met by the true constants: the inner
    # least squares lands on them with a residual at rounding (1e-12 of ‖target‖²).
    assert cost < 1e-12 * problem.target_sq
    np.testing.assert_allclose(kd, KD, rtol=1e-6)
    assert sum(int(m.sum()) for m in problem.cop_rows.values()) > 30  # the rows are there
    # Moving the measured point 1 cm forward makes the rows the vertical force × 1 cm.
    moved = {side: point[side] + [0.01, 0.0] for side in FOOT_SIDES}
    shifted = ContactFitProblem(
        kin, synthetic, tau_free, 0.3, 0.0, cop_weight=1.0, cop_point_m=moved
    )
    geo = shifted.geometry(kin.sole_points_m + OFFSETS)
    rows = shifted.point_rows(geo, shifted.loaded(geo, KD)).sum(axis=0) @ KD - shifted.target
    n = int(shifted.rows.sum())
    right = rows[-2 * n : -n][shifted.cop_rows["right"]] / shifted.s_cop
    vertical = synthetic.grf_in_world_N["right"][shifted.rows][shifted.cop_rows["right"], 1]
    # 1e-6 N·m: rounding of moments of ~10 N·m.
    np.testing.assert_allclose(right, -0.01 * vertical, atol=1e-6)


@pytest.mark.parametrize("jacobian", ["exact", "finite-difference"])
def test_a_round_trip_recovers_the_constants_and_the_correction(winter, jacobian):
    """Reactions and torques made by the law on a path corrected by a known smooth
    horizontal correction (2 mm): the fit of all three channels, started from no
    correction, finds the constants and the correction. A horizontal correction leaves the
    contact intervals as they are, so the problem is smooth in it; a vertical one or a
    pitch moves touchdowns by whole samples, steps that finite differences cannot follow
    (docs/inverse.md). A ridge of 1e-8 damps the directions the data do not see (a
    constant shift), along which Levenberg-Marquardt otherwise wanders past the bounds.
    Both Jacobians, each with its default optimiser: the exact one in the trust region,
    the differences in Levenberg-Marquardt."""
    _body, _trajectory, kin, tau_free, _reference = winter
    n_nodes = 6
    rng = np.random.default_rng(7)
    scale = np.array([0.002, 0.0, 0.0])
    true = {side: rng.uniform(-1.0, 1.0, (n_nodes, 3)) * scale for side in FOOT_SIDES}
    synthetic, _ = _synthetic(winter, true, n_nodes)
    problem = ContactFitProblem(kin, synthetic, tau_free, 0.0, 0.0)
    start_cost = problem.solve_local(kin.sole_points_m + OFFSETS)[0]
    # A smooth problem: a small difference step (1e-5 of a bound, 50 nm).
    options = PathCorrectionOptions(
        n_nodes=n_nodes,
        regularization=1e-8,
        max_evaluations=40,
        difference_step=1e-5,
        jacobian=jacobian,
    )
    correction, kd, _, _, cost, _, _ = fit_path_correction(
        problem, kin, kin.sole_points_m + OFFSETS, options
    )
    assert cost < 1e-6 * start_cost
    np.testing.assert_allclose(kd[[0, 2]], KD[[0, 2]], rtol=0.02)
    np.testing.assert_allclose(kd[[1, 3]], KD[[1, 3]], rtol=0.05)
    _, _, made = correct_problem_motion(problem, kin, true, n_nodes)
    stance = synthetic.grf_in_world_N["right"][:, 1] > 0.0
    error = correction.per_sample["right"][stance] - made["right"][stance]
    # Up to a constant shift over the stance: a foot moved as a whole while anchored moves
    # its anchors with it, and its lever arms by less than the data can tell (measured: a
    # constant 0.58 mm, the rest within 0.01 mm and 0.01°).
    error -= error.mean(axis=0)
    assert np.abs(error[:, :2]).max() < 1e-4
    assert np.degrees(np.abs(error[:, 2]).max()) < 0.05


def test_bad_options_of_the_corrected_model_name_the_field(winter):
    from humanbody.pipeline.tune import TuneOptions
    from humanbody.tuning.corrected import CorrectedContactOptions
    from humanbody.tuning.fit import ContactFitOptions, fit_contact

    with pytest.raises(InputError, match="moment_weight"):
        CorrectedContactOptions(moment_weight=1.5)
    with pytest.raises(InputError, match="cop_weight"):
        ContactFitOptions(cop_weight=-1.0)
    with pytest.raises(InputError, match="difference_step"):
        PathCorrectionOptions(difference_step=0.0)
    with pytest.raises(InputError, match="contact_model"):
        TuneOptions(contact_model="hunt-crossley")
    body, trajectory, kin, _, reference = winter
    with pytest.raises(InputError, match="cop_point_m"):
        fit_contact(body, trajectory, reference, ContactFitOptions(cop_weight=0.1), kinematics=kin)


def test_tune_reports_the_corrected_model_under_its_own_keys(monkeypatch):
    """``humanbody tune --contact-model path-corrected``'s document: the linear law's keys
    as they are, the model's under ``contact_model`` (a quick fit: 6 nodes, 2 iterations)."""
    import humanbody.tuning.corrected as corrected
    from humanbody.compare import METRIC_KEYS
    from humanbody.pipeline.tune import TuneOptions, run_tune

    full = corrected.fit_corrected_contact
    quick = corrected.CorrectedContactOptions(
        n_starts=1, correction=PathCorrectionOptions(n_nodes=6, max_evaluations=2)
    )
    monkeypatch.setattr(
        corrected,
        "fit_corrected_contact",
        lambda *args, **kwargs: full(*args[:4], quick, **kwargs),
    )
    linear = run_tune(TuneOptions(n_starts=1)).document
    document = run_tune(TuneOptions(n_starts=1, contact_model="path-corrected")).document
    assert document["metrics"] == linear["metrics"]  # the paper's law, reported as it is
    model = document["contact_model"]
    assert set(model["metrics"]) == set(METRIC_KEYS) == set(model["start_metrics"])
    assert model["correction"]["max_shift_x_m"] <= model["correction"]["bound_shift_m"]
    assert model["correction"]["max_rotation_deg"] <= model["correction"]["bound_rotation_deg"]
    assert model["params"]["K_y_N_per_m"] > 0.0
    starts = model["diagnostics"]["start_costs"]
    assert len(starts) == model["objective"]["correction_starts"] == 4
    assert model["diagnostics"]["cost"] == min(starts)
    # The Jacobian used, and its optimiser: the exact one by default, differences asked.
    assert (model["objective"]["jacobian"], model["objective"]["optimizer"]) == ("exact", "trf-lm")
    options = TuneOptions(
        n_starts=1, contact_model="path-corrected", correction_jacobian="finite-difference"
    )
    objective = run_tune(options).document["contact_model"]["objective"]
    assert (objective["jacobian"], objective["optimizer"]) == ("finite-difference", "lm")


# --- the batched evaluation of the correction's fit ------------------------------------------


@pytest.mark.parametrize("seed", range(20))
def test_the_batched_nnls_is_scipys_nnls(seed):
    """Random problems of 1-4 columns, some with an optimum on the boundary: the support
    enumeration lands on scipy's (Lawson-Hanson) solution. 1e-9 relative: both solve
    well-conditioned 4-column problems (columns scaled, cond < 1e3) to ~1e-13."""
    from scipy.optimize import nnls

    from humanbody.tuning.problem import batched_nnls

    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 5))
    matrix = rng.normal(size=(6, 40, k)) * 10.0 ** rng.uniform(-3, 3, k)  # columns of all sizes
    target = rng.normal(size=40)
    theta, cost = batched_nnls(matrix, target)
    for a, t, c in zip(matrix, theta, cost, strict=True):
        expected, norm = nnls(a, target)
        np.testing.assert_allclose(
            t * np.linalg.norm(a, axis=0),
            expected * np.linalg.norm(a, axis=0),
            atol=1e-9 * np.linalg.norm(target),
        )
        np.testing.assert_allclose(c, norm**2, rtol=1e-9)
    assert (theta >= 0.0).all()


@pytest.mark.parametrize("seed", range(3))
def test_a_batch_of_corrections_is_each_correction_alone(winter, seed):
    """The batched path (corrected motions, geometry, summed rows, the batched inner problem)
    against the unbatched code and scipy's nnls, candidate by candidate: the same rows to
    rounding and the same constants (1e-9 relative: two exact solvers of one problem)."""
    from humanbody.io.winter import load_winter_trial

    body, _trajectory, kin, tau_free, reference = winter
    point = compute_measured_reactions(load_winter_trial(body).reactions, kin)[1]
    problem = ContactFitProblem(
        kin, reference, tau_free, 0.1, 0.05, cop_weight=0.1, cop_point_m=point
    )
    rng = np.random.default_rng(seed)
    bounds = PathCorrectionOptions().bounds
    batch = {side: rng.uniform(-1, 1, (5, 12, 3)) * bounds for side in FOOT_SIDES}
    local = kin.sole_points_m + OFFSETS
    contact, applied, per_sample = correct_problem_motion(problem, kin, batch, 12)
    geo = problem.geometry(local, contact, applied)
    residual, kd, cost = problem.solve_geometry_batch(geo)
    for i in range(5):
        alone = {side: batch[side][i] for side in FOOT_SIDES}
        one_contact, one_applied, one_sample = correct_problem_motion(problem, kin, alone, 12)
        one = problem.geometry(local, one_contact, one_applied)
        for side in FOOT_SIDES:
            np.testing.assert_array_equal(per_sample[side][i], one_sample[side])
            for key, value in one[side].items():
                np.testing.assert_allclose(geo[side][key][i], value, rtol=0, atol=1e-15)
        active = problem.loaded(one, kd[i])
        rows = problem.point_rows(one, active)
        summed = problem.point_rows(one, active, summed=True)
        np.testing.assert_allclose(summed, rows.sum(axis=0), rtol=1e-12, atol=1e-15)
        expected_r, expected_kd, _, expected_cost = problem.solve_geometry(one)
        np.testing.assert_allclose(kd[i], expected_kd, rtol=1e-9)
        np.testing.assert_allclose(cost[i], expected_cost, rtol=1e-9)
        np.testing.assert_allclose(residual[i], expected_r, atol=1e-9 * np.abs(expected_r).max())


def test_the_batched_jacobian_is_scipys_forward_differences(winter):
    """The correction's Jacobian, all columns in one batch, against scipy's own 2-point
    differences of the same residual (``diff_step``): the same steps, so the same numbers
    (to rounding of the differences)."""
    from scipy.optimize._numdiff import approx_derivative

    import humanbody.tuning.path_correction as module

    _body, _trajectory, kin, tau_free, reference = winter
    problem = ContactFitProblem(kin, reference, tau_free, 0.1, 0.0)
    captured = {}

    def capture(fun, x0, jac=None, **_):
        captured.update(fun=fun, jac=jac)
        raise StopIteration

    original = module.least_squares
    module.least_squares = capture
    try:
        with pytest.raises(StopIteration):
            differences = PathCorrectionOptions(n_nodes=6, jacobian="finite-difference")
            fit_path_correction(problem, kin, kin.sole_points_m + OFFSETS, differences)
    finally:
        module.least_squares = original
    rng = np.random.default_rng(3)
    z = rng.uniform(-1.0, 1.0, 36)
    z[:5] = 0.0  # the step at zero is scipy's √ε
    expected = approx_derivative(captured["fun"], z, rel_step=1e-2, method="2-point")
    np.testing.assert_allclose(
        captured["jac"](z), expected, rtol=0, atol=1e-12 * np.abs(expected).max()
    )


def test_a_foot_under_1_N_gets_its_reaction_as_a_force_at_the_origin_and_a_couple(winter):
    """Constants so soft (K_y 200 N/m per point) that a foot carries a few newtons, so that
    the loading and unloading samples fall under the 1 N threshold of the centre of
    pressure: there the reaction is the force at the world origin with its moment about the
    origin as a couple, and the wrench route still gives the law's own torques."""
    body, trajectory, kin, tau_free, reference = winter
    soft = ContactParams(30.0, 200.0, 0.2, 0.1)
    kd = np.array([soft.K_x_N_per_m, soft.D_x_Ns_per_m, soft.K_y_N_per_m, soft.D_y_Ns_per_m])
    problem = ContactFitProblem(kin, reference, tau_free, 0.0, 0.0)
    geo = problem.geometry(kin.sole_points_m + OFFSETS)
    reactions = _reactions(problem, geo, kd, kin)
    rows = reference.fit_samples
    for side in FOOT_SIDES:
        reaction = reactions[side]
        force = reaction.force_in_world_N[rows]
        light = (np.abs(force).sum(axis=1) > 0.0) & (force[:, 1] <= 1.0)
        assert light.sum() >= 3 and (force[:, 1] > 1.0).sum() >= 3  # both branches
        g = geo[side]
        active = g["touching"] & (kd[2] * g["ay"] + kd[3] * g["by"] >= 0.0)
        fx = np.where(active, kd[0] * g["ax"] + kd[1] * g["bx"], 0.0)
        fy = np.where(active, kd[2] * g["ay"] + kd[3] * g["by"], 0.0)
        about_origin = (g["px"] * fy - g["py"] * fx).sum(axis=1)
        # The couple is the forces' moment about the origin, where the force is applied.
        # 1e-12 N·m: rounding of the same sums.
        np.testing.assert_allclose(reaction.cop_in_world_m[rows][light], 0.0, atol=0.0)
        np.testing.assert_allclose(
            reaction.moment_in_world_Nm[rows][light, 2], about_origin[light], atol=1e-12
        )
        np.testing.assert_array_equal(reaction.moment_in_world_Nm[rows][~light, 2], 0.0)
    route = inverse_dynamics(body, trajectory, measured_grf=reactions, left_foot="shifted_right")
    law = inverse_dynamics(
        body, trajectory, soft, sole_offsets_m=OFFSETS, left_foot="shifted_right"
    )
    # 1e-9 N·m: the same forces summed in another order (torques of ~100 N·m).
    for joint, torque in law.joint_torque_Nm.items():
        np.testing.assert_allclose(route.joint_torque_Nm[joint][rows], torque[rows], atol=1e-9)


def test_both_legs_moments_enter_the_objective_over_their_own_samples(winter):
    """Reactions and both legs' torques made by the law from the true constants: with both
    legs' rows the true constants meet every row; a reference moment moved outside a leg's
    samples changes nothing, inside them it costs exactly its weighted square."""
    from humanbody.tuning.problem import LegMoments

    body, trajectory, kin, tau_free, _reference = winter
    synthetic, reactions = _synthetic(winter, None, 8)
    made = inverse_dynamics(body, trajectory, measured_grf=reactions, left_foot="shifted_right")
    stance = {side: synthetic.grf_in_world_N[side][:, 1] > 0.0 for side in FOOT_SIDES}

    def legs(shift_Nm: float, where: str) -> dict:
        out = {}
        for side in FOOT_SIDES:
            moved = np.where(stance[side] == (where == "inside"), shift_Nm, 0.0)
            out[side] = LegMoments(
                {j: kin.tau_free[:, body.v_index(f"{side}_{j}")] for j in JOINTS},
                {j: made.joint_torque_Nm[f"{side}_{j}"] + moved for j in JOINTS},
                stance[side],
            )
        return out

    local = kin.sole_points_m + OFFSETS
    exact = ContactFitProblem(kin, synthetic, tau_free, 0.5, 0.0, leg_moments=legs(0.0, "inside"))
    assert set(exact.legs) == {"right", "left"}
    _, kd, _, cost = exact.solve_geometry(exact.geometry(local))
    # Every row met by the true constants (rounding: 1e-12 of ‖target‖²).
    assert cost < 1e-12 * exact.target_sq
    np.testing.assert_allclose(kd, KD, rtol=1e-6)
    outside = ContactFitProblem(
        kin, synthetic, tau_free, 0.5, 0.0, leg_moments=legs(10.0, "outside")
    )
    geo = outside.geometry(local)
    r = outside.point_rows(geo, outside.loaded(geo, KD)).sum(axis=0) @ KD - outside.target
    assert r @ r < 1e-12 * exact.target_sq
    inside = ContactFitProblem(
        kin, synthetic, tau_free, 0.5, 0.0, leg_moments=legs(10.0, "inside")
    )
    r = inside.point_rows(geo, inside.loaded(geo, KD)).sum(axis=0) @ KD - inside.target
    n_rows = sum(int(stance[s][inside.rows].sum()) for s in FOOT_SIDES) * len(JOINTS)
    s_moment = inside.scales[1]
    # 1e-9 relative: the same sums of squares.
    np.testing.assert_allclose(r @ r, n_rows * (10.0 * s_moment) ** 2, rtol=1e-9)
    assert s_moment == pytest.approx(np.sqrt(0.5 / n_rows) / synthetic.body_mass_kg)


def test_several_starts_keep_the_lowest_objective(winter):
    """A quick fit (6 nodes, 2 iterations) from 3 starts: the cost kept is the lowest of the
    starts', and the correction stays within its bounds."""
    from humanbody.io.winter import load_winter_trial
    from humanbody.tuning.corrected import CorrectedContactOptions, fit_corrected_contact

    body, trajectory, kin, _, reference = winter
    quick = PathCorrectionOptions(n_nodes=6, max_evaluations=2)
    options = CorrectedContactOptions(n_starts=1, correction=quick, correction_starts=3)
    fit = fit_corrected_contact(
        body, trajectory, reference, load_winter_trial(body).reactions, options, kinematics=kin
    )
    assert len(fit.start_costs) == 3 and len(set(fit.start_costs)) == 3  # distinct starts
    assert fit.cost == min(fit.start_costs)
    peak = fit.correction.max_abs()
    assert max(peak["max_shift_x_m"], peak["max_shift_y_m"]) <= quick.max_shift_m


def test_the_trust_region_keeps_the_correction_within_its_bounds(winter):
    """scipy's bounded trust region on the bounds themselves, from a start at the bounds'
    corners: the correction never leaves them (1e-12: the clip's rounding)."""
    _body, _trajectory, kin, tau_free, reference = winter
    problem = ContactFitProblem(kin, reference, tau_free, 0.1, 0.0)
    options = PathCorrectionOptions(n_nodes=4, max_evaluations=1, method="trf")
    start = np.where(np.arange(24) % 2 == 0, 1.0, -1.0)
    correction, *_, z = fit_path_correction(
        problem, kin, kin.sole_points_m + OFFSETS, options, initial=start
    )
    assert np.all(np.abs(z) <= 1.0)
    for side in FOOT_SIDES:
        shift = np.abs(correction.per_sample[side])
        assert np.all(shift[:, :2] <= options.max_shift_m + 1e-12)
        assert np.all(shift[:, 2] <= options.max_rotation_rad + 1e-12)


def test_bad_start_options_name_the_field():
    from humanbody.cli.main import main
    from humanbody.pipeline.tune import TuneOptions
    from humanbody.tuning.corrected import CorrectedContactOptions

    with pytest.raises(InputError, match="correction_starts"):
        CorrectedContactOptions(correction_starts=0)
    with pytest.raises(InputError, match="start_spread"):
        CorrectedContactOptions(start_spread=0.0)
    with pytest.raises(InputError, match="method"):
        PathCorrectionOptions(method="nelder-mead")
    with pytest.raises(InputError, match="correction_jacobian"):
        TuneOptions(correction_jacobian="analytic")
    with pytest.raises(InputError, match="correction_starts"):
        TuneOptions(correction_starts=0)
    with pytest.raises(SystemExit) as exit_:  # bad usage, before any work
        main(["tune", "--correction-starts", "0"])
    assert exit_.value.code == 2
