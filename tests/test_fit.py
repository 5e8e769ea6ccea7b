"""Tuning of the soft contact (humanbody.tuning.fit, tuning_problem, tuning_search): the
linear structure it relies on, the exact inner solver, its options, a synthetic round trip, and
what it reaches on Winter's stride."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest
from scipy.optimize import nnls

from humanbody.compare import GaitReference, winter_reference
from humanbody.contact.params import DEFAULT_REFERENCE_DEPTH_M, ContactParams
from humanbody.dynamics.inverse import inverse_dynamics as _inverse_dynamics
from humanbody.dynamics.stride_kinematics import (
    compute_stride_kinematics as _compute_stride_kinematics,
)
from humanbody.exceptions import InputError
from humanbody.io.winter import winter_stride_trajectory
from humanbody.io.winter_tables import load_winter
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.tuning.fit import ContactFitOptions
from humanbody.tuning.fit import fit_contact as _fit_contact
from humanbody.tuning.fit import fit_tradeoff as _fit_tradeoff
from humanbody.tuning.problem import ContactFitProblem, nonnegative_costs

# Winter measured the right leg only: on his stride the left foot's contact is the right
# foot's half a stride later (the library's default, left_foot="model", is for trials
# whose left foot was measured).
inverse_dynamics = partial(_inverse_dynamics, left_foot="shifted_right")
compute_stride_kinematics = partial(_compute_stride_kinematics, left_foot="shifted_right")
fit_contact = partial(_fit_contact, left_foot="shifted_right")
fit_tradeoff = partial(_fit_tradeoff, left_foot="shifted_right")


JOINTS = ("ankle", "knee", "hip")


@pytest.fixture(scope="module")
def setup():
    gait = load_winter()
    body = load_model(winter_subject())
    trajectory = winter_stride_trajectory(body, gait)
    return body, trajectory, winter_reference(gait, trajectory)


def synthetic_reference(reference: GaitReference, result, noise_bw: float, seed: int):
    """Winter's samples with the model's own reactions and torques as the 'measurement'."""
    rng = np.random.default_rng(seed)
    noise = noise_bw * reference.body_weight_N
    grf = {
        side: result.grf_in_world_N[side] + noise * rng.normal(size=(result.n_samples, 2))
        for side in ("right", "left")
    }
    moments = {j: result.joint_torque_Nm[f"right_{j}"] for j in JOINTS}
    return GaitReference(
        reference.cycle_pct,
        grf,
        moments,
        reference.stance,
        reference.fit_samples,
        reference.body_mass_kg,
    )


def test_linear_rows_reproduce_inverse_dynamics(setup):
    """The fit's rows A·[K_x, D_x, K_y, D_y] (τ = τ₀ − Jᵀf by hand, vectorised) give the
    ground reactions, right-leg torques and root residual of inverse_dynamics (RNEA
    with fext) when the clamp's unloaded set is that of the same constants. Rounding of
    1e3-N·m sums: 1e-9."""
    body, trajectory, reference = setup
    params = ContactParams(6.0e3, 1.8e4, 120.0, 60.0)
    offsets = np.array([[0.03, -0.045], [0.06, -0.05], [0.04, -0.031], [0.0, -0.028]])
    result = inverse_dynamics(body, trajectory, params, sole_offsets_m=offsets)
    kin = compute_stride_kinematics(body, trajectory)
    tau_free = {j: kin.tau_free[:, body.v_index(f"right_{j}")] for j in JOINTS}
    problem = ContactFitProblem(kin, reference, tau_free, 0.5, 1.0)
    geo = problem.geometry(kin.sole_points_m + offsets)
    kd = np.array([6.0e3, 120.0, 1.8e4, 60.0])
    rows = problem.point_rows(geo, problem.loaded(geo, kd)).sum(axis=0) @ kd
    blocks = rows.reshape(-1, int(reference.fit_samples.sum()))
    samples = reference.fit_samples
    s_grf, s_moment, s_force, s_root_moment = problem.scales
    for i, (side, axis) in enumerate((("right", 0), ("right", 1), ("left", 0), ("left", 1))):
        np.testing.assert_allclose(
            blocks[i] / s_grf, result.grf_in_world_N[side][samples, axis], atol=1e-9
        )
    for i, joint in enumerate(JOINTS):
        torque = tau_free[joint][samples] - blocks[4 + i] / s_moment
        np.testing.assert_allclose(
            torque, result.joint_torque_Nm[f"right_{joint}"][samples], atol=1e-9
        )
    free_force, free_moment = kin.root_residual_free()
    np.testing.assert_allclose(
        free_force[samples, 0] - blocks[7] / s_force,
        result.root_residual_force_in_world_N[samples, 0],
        atol=1e-9,
    )
    np.testing.assert_allclose(
        free_moment[samples] - blocks[9] / s_root_moment,
        result.root_residual_moment_Nm[samples],
        atol=1e-9,
    )


def test_batched_nonnegative_costs_equal_nnls():
    """The closed-form enumeration of supports equals scipy's active-set NNLS. Both are
    exact; the cost ||b||² − hᵀθ from normal equations cancels, with a relative error
    ~cond(G)·eps: columns scaled over 1e2 give cond(G) ~1e4-1e8, so 1e-7 relative."""
    rng = np.random.default_rng(7)
    matrices = rng.normal(size=(40, 30, 4)) * [1.0, 3.0, 0.2, 1e-2]
    b = rng.normal(size=30)  # one target shared by the batch, as in the fit
    gram = np.einsum("cmi,cmj->cij", matrices, matrices)
    h = np.einsum("cmi,m->ci", matrices, b)
    costs = nonnegative_costs(gram, h, float(b @ b))
    expected = [nnls(m, b)[1] ** 2 for m in matrices]
    np.testing.assert_allclose(costs, expected, rtol=1e-7)


def test_synthetic_round_trip_recovers_the_constants(setup):
    """Reactions made by the contact law itself from known constants and depths, on the
    same kinematics (no noise): the fit recovers K and D within 1 % (it lands on the
    exact optimum: cost ~1e-14; 1 % is the target). Sole depths only: the x
    position of a point that touches only when the foot is flat barely changes the
    reactions, which the xy search cannot always pin (docs/inverse.md)."""
    body, trajectory, reference = setup
    true = ContactParams(3.0e4, 2.0e4, 200.0, 100.0)
    offsets = np.array([[0.0, -0.044], [0.0, -0.040], [0.0, -0.033], [0.0, -0.029]])
    made = inverse_dynamics(body, trajectory, true, sole_offsets_m=offsets)
    fit = fit_contact(
        body,
        trajectory,
        synthetic_reference(reference, made, 0.0, 0),
        ContactFitOptions(friction=False, fit_x_offsets=False),
    )
    for name in ("K_x_N_per_m", "K_y_N_per_m", "D_x_Ns_per_m", "D_y_Ns_per_m"):
        assert getattr(fit.params, name) == pytest.approx(getattr(true, name), rel=0.01), name
    # Depths to 0.01 mm: the refinement's finest step in depth.
    np.testing.assert_allclose(fit.sole_offsets_m, offsets, atol=1e-5)


def test_synthetic_round_trip_with_noise(setup):
    """2 % BW Gaussian noise on the reference reactions (seeded): the stiffnesses stay
    within 2 %, D_x within 5 % and D_y, seen only at touchdown and lift-off, within 20 %
    (measured: 0.02 %, 0.5 %, 1.1 %, 6 %; docs/inverse.md has more seeds)."""
    body, trajectory, reference = setup
    true = ContactParams(3.0e4, 2.0e4, 200.0, 100.0)
    offsets = np.array([[0.0, -0.044], [0.0, -0.040], [0.0, -0.033], [0.0, -0.029]])
    made = inverse_dynamics(body, trajectory, true, sole_offsets_m=offsets)
    fit = fit_contact(
        body,
        trajectory,
        synthetic_reference(reference, made, 0.02, 3),
        ContactFitOptions(friction=False, fit_x_offsets=False),
    )
    for name, tolerance in (
        ("K_x_N_per_m", 0.02),
        ("K_y_N_per_m", 0.02),
        ("D_x_Ns_per_m", 0.05),
        ("D_y_Ns_per_m", 0.2),
    ):
        assert getattr(fit.params, name) == pytest.approx(getattr(true, name), rel=tolerance)


@pytest.fixture(scope="module")
def winter_fit(setup):
    body, trajectory, reference = setup
    return fit_contact(body, trajectory, reference)


def test_winter_fit_reaches_the_targets(winter_fit):
    """Default tuning on Winter's stride, right stance. Measured: vertical 9.0 % BW,
    r 0.942; horizontal 5.7 % BW, r 0.90; ankle r 0.91. The targets (docs/inverse.md) are met
    except vertical r >= 0.96, which this trajectory does not allow (docs/inverse.md);
    the asserted bounds leave ~0.5 % BW and ~0.01 in r for the platform's rounding."""
    m = winter_fit.metrics
    assert m["grf_vertical_rmse_bw"] <= 0.10
    assert m["grf_vertical_r"] >= 0.93
    assert m["grf_horizontal_rmse_bw"] <= 0.06
    assert m["grf_horizontal_r"] >= 0.85
    assert m["ankle_moment_r"] >= 0.9
    # Winter's own reaction leaves 165 N RMS at the root on this trajectory: the contact
    # must not make it much worse.
    assert m["root_residual_rms_N"] <= 190.0
    assert winter_fit.params.friction_coefficient is not None
    assert winter_fit.n_evaluations > 0 and winter_fit.n_iterations > 0
    # Its time is measured by `humanbody bench` (contact_tuning), not asserted here.
    assert winter_fit.wall_time_s > 0.0


def test_moment_weight_trades_reactions_for_moments(setup, winter_fit):
    """Weighting the moments makes them fit better and the ground reactions worse: the
    trade-off the docs plot."""
    body, trajectory, reference = setup
    (weighted,) = fit_tradeoff(body, trajectory, reference, [0.3])
    moment_error = [
        sum(f.metrics[f"{j}_moment_rmse_Nm_per_kg"] for j in JOINTS)
        for f in (winter_fit, weighted)
    ]
    assert moment_error[1] < moment_error[0]
    assert weighted.metrics["grf_vertical_rmse_bw"] > winter_fit.metrics["grf_vertical_rmse_bw"]


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"moment_weight": 1.5}, "moment_weight"),
        ({"root_weight": -1.0}, "root_weight"),
        ({"n_starts": 0}, "n_starts"),
        ({"n_starts": True}, "n_starts"),
        ({"max_evaluations": 9}, "max_evaluations"),
        ({"seed": -1}, "seed"),
        ({"friction": "no"}, "friction"),
        ({"fit_x_offsets": 1}, "fit_x_offsets"),
        ({"geometry_horizontal_weight": 2.0}, "geometry_horizontal_weight"),
        ({"vertical_exponent": 0.0}, "vertical_exponent"),
    ],
)
def test_options_are_validated(options, match):
    with pytest.raises(InputError, match=match):
        ContactFitOptions(**options)


def test_options_defaults_and_the_search_horizontal_weight():
    """The defaults are the documented ones; the geometry search leaves the anchored
    horizontal reaction out only when the friction stage refits it."""
    options = ContactFitOptions()
    assert (options.moment_weight, options.root_weight, options.friction) == (0.0, 0.0, True)
    assert (options.n_starts, options.seed, options.max_evaluations) == (3, 0, 300)
    assert options.search_horizontal_weight == 0.0
    assert ContactFitOptions(friction=False).search_horizontal_weight == 1.0
    assert ContactFitOptions(geometry_horizontal_weight=0.5).search_horizontal_weight == 0.5


def test_fit_rejects_bad_input(setup):
    body, trajectory, reference = setup
    with pytest.raises(InputError, match="GaitReference"):
        fit_contact(body, trajectory, {"grf": None})
    with pytest.raises(InputError, match="ContactFitOptions"):
        fit_contact(body, trajectory, reference, {"friction": False})
    with pytest.raises(InputError, match="initial_offsets_m"):
        fit_contact(body, trajectory, reference, initial_offsets_m=np.zeros(4))
    with pytest.raises(InputError, match="weights"):
        fit_tradeoff(body, trajectory, reference, [])


# ---- Power-law vertical spring (vertical_exponent = n, docs/inverse.md) ----


def test_power_law_rows_reproduce_inverse_dynamics(setup):
    """With n ≠ 1 the fit's K_y column is δ₀·(δ/δ₀)ⁿ: its rows still give the ground
    reactions of inverse_dynamics with the same constants (rounding of 1e3-N sums, 1e-9)."""
    body, trajectory, reference = setup
    params = ContactParams(6.0e3, 1.8e4, 120.0, 60.0, vertical_exponent=0.6)
    offsets = np.array([[0.03, -0.045], [0.06, -0.05], [0.04, -0.031], [0.0, -0.028]])
    result = inverse_dynamics(body, trajectory, params, sole_offsets_m=offsets)
    kin = compute_stride_kinematics(body, trajectory)
    tau_free = {j: kin.tau_free[:, body.v_index(f"right_{j}")] for j in JOINTS}
    problem = ContactFitProblem(kin, reference, tau_free, 0.0, 0.0, vertical_exponent=0.6)
    geo = problem.geometry(kin.sole_points_m + offsets)
    kd = np.array([6.0e3, 120.0, 1.8e4, 60.0])
    rows = problem.point_rows(geo, problem.loaded(geo, kd)).sum(axis=0) @ kd
    blocks = rows.reshape(-1, int(reference.fit_samples.sum()))
    s_grf = problem.scales[0]
    for i, (side, axis) in enumerate((("right", 0), ("right", 1), ("left", 0), ("left", 1))):
        np.testing.assert_allclose(
            blocks[i] / s_grf,
            result.grf_in_world_N[side][reference.fit_samples, axis],
            atol=1e-9,
        )


def test_power_law_synthetic_round_trip_recovers_the_constants(setup):
    """Reactions of the n = 0.6 law from known constants, fitted with the same n and no
    noise: K and D within 1 % (the target; the fit lands on the exact optimum,
    as in the linear round trip), depths to the refinement's finest step."""
    body, trajectory, reference = setup
    true = ContactParams(3.0e4, 2.0e4, 200.0, 100.0, vertical_exponent=0.6)
    offsets = np.array([[0.0, -0.044], [0.0, -0.040], [0.0, -0.033], [0.0, -0.029]])
    made = inverse_dynamics(body, trajectory, true, sole_offsets_m=offsets)
    fit = fit_contact(
        body,
        trajectory,
        synthetic_reference(reference, made, 0.0, 0),
        ContactFitOptions(friction=False, fit_x_offsets=False, vertical_exponent=0.6),
    )
    assert fit.params.vertical_exponent == 0.6
    for name in ("K_x_N_per_m", "K_y_N_per_m", "D_x_Ns_per_m", "D_y_Ns_per_m"):
        assert getattr(fit.params, name) == pytest.approx(getattr(true, name), rel=0.01), name
    np.testing.assert_allclose(fit.sole_offsets_m, offsets, atol=1e-5)


def test_power_law_winter_fit_reaches_the_vertical_targets(setup, winter_fit):
    """n = 0.6 on Winter's stride, default options. Measured: vertical 6.85 % BW, r 0.967
    (linear: 9.0 %, 0.942); horizontal 5.8 % BW, r 0.892. It meets the vertical
    targets (r >= 0.96, RMSE <= 10 %), which the linear law misses; the bounds leave
    ~0.005 in r and ~1 % BW for the platform's rounding of this rough search. The
    horizontal reaction is not what n changes: it only has to stay as good within
    rounding (5.7 % → 5.8 %)."""
    body, trajectory, reference = setup
    fit = fit_contact(body, trajectory, reference, ContactFitOptions(vertical_exponent=0.6))
    m, linear = fit.metrics, winter_fit.metrics
    assert m["grf_vertical_r"] >= 0.96
    assert m["grf_vertical_rmse_bw"] <= 0.08
    assert m["grf_vertical_rmse_bw"] < linear["grf_vertical_rmse_bw"] - 0.01
    assert m["grf_horizontal_rmse_bw"] <= 0.065
    assert m["grf_horizontal_r"] >= 0.87
    assert m["ankle_moment_r"] >= 0.9
    assert m["root_residual_rms_N"] <= 190.0
    assert fit.params.vertical_exponent == 0.6
    assert fit.params_dict()["vertical_exponent"] == 0.6
    assert fit.params_dict()["reference_depth_m"] == DEFAULT_REFERENCE_DEPTH_M


def test_power_law_cli_options_and_params_file(tmp_path):
    """``--vertical-exponent`` reaches the fit options; the JSON "params" carries the
    exponent and the reference depth, and reading it back gives the same contact. Files
    without them (written before the power law) read as the paper's linear law."""
    import argparse
    import json

    from humanbody.cli.inverse import main
    from humanbody.cli.tune import add_arguments as add_tune_arguments
    from humanbody.cli.tune import tune_options
    from humanbody.pipeline.documents import contact_params_document as _params_of
    from humanbody.pipeline.documents import read_contact_params as _read_params

    parser = argparse.ArgumentParser()
    add_tune_arguments(parser)
    assert tune_options(parser.parse_args([])).fit_options()["vertical_exponent"] == 1.0
    assert tune_options(parser.parse_args(["--vertical-exponent", "0.6"])).fit_options()[
        "vertical_exponent"
    ] == pytest.approx(0.6)
    for bad in ("0", "3.5", "soft"):
        with pytest.raises(SystemExit):  # argparse: exit code 2, bad usage
            parser.parse_args(["--vertical-exponent", bad])
    contact = ContactParams(3.0e4, 2.0e4, 200.0, 100.0, vertical_exponent=0.6)
    params = _params_of(contact, np.zeros((4, 2)))
    assert params["vertical_exponent"] == 0.6 and params["reference_depth_m"] == 0.01
    path = tmp_path / "tune.json"
    path.write_text(json.dumps({"params": params}), encoding="utf-8")
    assert _read_params(str(path))[0] == contact
    for key in ("vertical_exponent", "reference_depth_m"):
        del params[key]
    path.write_text(json.dumps({"params": params}), encoding="utf-8")
    assert _read_params(str(path))[0].vertical_exponent == 1.0
    # The file's law wins with --params; asking for another one is an error (exit 1).
    assert main(["inverse", "--params", str(path), "--vertical-exponent", "0.6"]) == 1
