"""Tests of the exact derivatives: the contact law's (humanbody.contact.law_derivatives), one
semi-implicit Euler step's (humanbody.dynamics.sensitivity), a whole rollout's and the shooting
residual's (ShootingProblem.residual_jacobian), and the fit that uses them.

Central differences are the independent reference: with a step h their truncation error is
~h²·|f‴|/6 and their rounding error ~eps·|f|/h, so each test states its h and its tolerance
from those two terms. Samples are drawn away from the law's switches (touchdown, lift-off,
clamp, slip), where the law is not differentiable and a difference straddling one measures the
jump, not the derivative.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from humanbody.contact import law
from humanbody.contact.law_derivatives import compute_point_force_derivatives
from humanbody.contact.params import ContactParams
from humanbody.dynamics._kernels import se2_dexp_inv, se2_integrate
from humanbody.dynamics._sensitivity_kernels import se2_dexp_inv_jacobians
from humanbody.dynamics.sensitivity import compute_step_derivatives, simulate_sensitivity
from humanbody.exceptions import InputError
from humanbody.io.winter import load_winter_trial, winter_stride_trajectory
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.underactuated import (
    FitOptions,
    JacobianEvaluator,
    ShootingProblem,
    StepActuated,
    UnderactuatedConfig,
    nominal_contact,
)
from humanbody.underactuated.fit import _initial_params, _solve


@pytest.fixture(scope="module")
def body():
    return load_model(winter_subject())


@pytest.fixture(scope="module")
def stride(body):
    return winter_stride_trajectory(body)


@pytest.fixture(scope="module")
def trial(body):
    return load_winter_trial(body)


# --- the contact law --------------------------------------------------------------------


def _law_args(params: ContactParams) -> tuple:
    friction = params.friction_coefficient is not None
    return (
        params.K_x_N_per_m, params.K_y_N_per_m, params.D_x_Ns_per_m, params.D_y_Ns_per_m,
        params.ground_height_m, params.clamp_adhesion, friction,
        params.friction_coefficient if friction else 0.0, params.vertical_exponent,
        params.reference_depth_m,
    )  # fmt: skip


LAWS = [
    ContactParams(3e4, 5e4, 300.0, 700.0),
    ContactParams(3e4, 5e4, 300.0, 700.0, clamp_adhesion=False),
    ContactParams(2e4, 4e4, 100.0, 200.0, friction_coefficient=0.4),
    ContactParams(3e4, 5e4, 300.0, 700.0, vertical_exponent=0.6),
    ContactParams(2242.0, 19880.0, 0.0, 0.0),  # the tuned contact of Winter's walk
]


@pytest.mark.parametrize("params", LAWS, ids=range(len(LAWS)))
def test_the_law_derivative_is_the_statements_at_random_points(params):
    rng = np.random.default_rng(7)
    constants = _law_args(params)
    h = 1e-7  # [m, m/s]: the law is linear on a branch (power law: |f‴|·h² ~ 1e-9 N)
    checked = 0
    for _ in range(400):
        z = np.array([
            rng.normal(0.0, 0.01), rng.uniform(-0.02, 0.005), rng.normal(0.0, 0.3),
            rng.normal(0.0, 0.3), rng.normal(0.0, 0.01),
        ])  # fmt: skip
        was = bool(rng.random() < 0.7)

        def statement(w, was=was):
            return law.compute_point_force(w[0], w[1], w[2], w[3], w[4], was, *constants)

        out = statement(z)
        # Away from the switches: every perturbed call on the same branch.
        flags = [tuple(statement(z + s * h * e)[3:]) for e in np.eye(5) for s in (-1, 1)]
        if any(f != tuple(out[3:]) for f in flags) or abs(z[1]) < 1e-4:
            continue
        jac = np.zeros((3, 5))
        compute_point_force_derivatives(z[1], was, *out[3:], out[0], out[1], *constants, jac)
        numeric = np.array(
            [
                (np.array(statement(z + h * e)[:3]) - np.array(statement(z - h * e)[:3])) / (2 * h)
                for e in np.eye(5)
            ]
        ).T
        # Rounding: eps·|F|/h ≈ 2e-16·1e3/1e-7 ≈ 2e-6 N/m against stiffnesses ≥ 2e3 N/m.
        np.testing.assert_allclose(jac, numeric, rtol=1e-6, atol=1e-4)
        checked += 1
    assert checked > 200, checked  # most draws are inside a branch


def test_the_law_derivative_sees_the_anchor_set_at_touchdown():
    constants = _law_args(LAWS[0])
    jac = np.zeros((3, 5))
    point = (0.1, -0.01, 0.2, -0.1, 5.0)  # x, y, ẋ, ẏ, a stale anchor
    f_x, f_y, anchor, *flags = law.compute_point_force(*point, False, *constants)
    compute_point_force_derivatives(-0.01, False, *flags, f_x, f_y, *constants, jac)
    # Touchdown: x₀ = x, so F_x = −D_x·ẋ does not move with x, and x₀ follows x, not x₀⁻.
    assert anchor == 0.1
    assert jac[0, 0] == 0.0 and jac[0, 4] == 0.0 and jac[0, 2] == -300.0
    assert jac[2].tolist() == [1.0, 0.0, 0.0, 0.0, 0.0]


# --- one step --------------------------------------------------------------------------


def _tangent_difference(model, q0, q1):
    """q1 ⊖ q0 with the planar root's SE(2) log written out (pin.difference returns 0 for the
    rotation below ~1e-9 rad here, which a central difference of step 1e-6 reaches)."""
    out = pin.difference(model, q0, q1)
    c0, s0, c1, s1 = q0[2], q0[3], q1[2], q1[3]
    angle = math.atan2(c0 * s1 - s0 * c1, c0 * c1 + s0 * s1)
    dx, dy = q1[0] - q0[0], q1[1] - q0[1]
    local = np.array([c0 * dx + s0 * dy, -s0 * dx + c0 * dy])
    if abs(angle) > 1e-12:  # V(θ)⁻¹ of SE(2)'s exponential
        a, b = math.sin(angle) / angle, (1.0 - math.cos(angle)) / angle
        local = np.linalg.solve(np.array([[a, -b], [b, a]]), local)
    out[:2], out[2] = local, angle
    return out


def _linear_torques(nv, n_params, rng):
    """τ = P·θ + springs on the revolute joints, with their exact derivatives."""
    gains = rng.normal(size=(nv, n_params))
    gains[:3] = 0.0  # the root is not actuated

    def torques(t_s, q, v, theta):
        tau = gains @ theta
        d_dq, d_dv = np.zeros((nv, nv)), np.zeros((nv, nv))
        for j in range(3, nv):
            tau[j] += -60.0 * (q[j + 1] - 0.1) - 3.0 * v[j] + 5.0 * t_s
            d_dq[j, j], d_dv[j, j] = -60.0, -3.0
        return tau, d_dq, d_dv, gains

    return torques


def _problem(body, stride, trial, contact=None, levels=8, integrator="semi-implicit-euler"):
    config = UnderactuatedConfig()
    if levels != 8:
        joints = {
            r: (StepActuated(n_levels=levels) if isinstance(s, StepActuated) else s)
            for r, s in config.joints.items()
        }
        config = UnderactuatedConfig(joints=joints)
    if contact is None:
        contact = nominal_contact(body, stride, trial=trial)
    return ShootingProblem(body, stride, config, contact, trial, integrator=integrator)


def _step(setup, delta):
    """One step from the state and parameters of ``setup`` moved by ``delta`` = (δq, δv, δx₀,
    δθ)."""
    sim, q, v, dt_s, contact, torques, theta, anchors, touching, integrator = setup
    model = sim.model
    nv, n_points = model.nv, anchors.size
    d_theta = delta[2 * nv + n_points :]
    return compute_step_derivatives(
        sim, pin.integrate(model, q, delta[:nv]), v + delta[nv : 2 * nv], dt_s, contact,
        lambda t, qq, vv: torques(t, qq, vv, theta + d_theta), 0.25,
        anchors + delta[2 * nv : 2 * nv + n_points], touching, integrator,
    )  # fmt: skip


def _step_state(model, base, step):
    """(δq⁺, v⁺, x₀⁺) of a step, δq⁺ from the base step's q⁺."""
    return np.concatenate(
        [_tangent_difference(model, base.q_next, step.q_next), step.v_next, step.anchor_x_m]
    )


@pytest.mark.parametrize("integrator", ["semi-implicit-euler", "rk4"])
@pytest.mark.parametrize("friction", [None, 0.5])
def test_one_step_jacobians_match_central_differences(body, stride, trial, friction, integrator):
    problem = _problem(body, stride, trial)
    sim, model = problem.sim_body, problem.sim_body.model
    nominal = problem.contact
    contact = ContactParams(
        5e4, 5e4, 100.0, 100.0, ground_height_m=nominal.ground_height_m,
        friction_coefficient=friction,
    )  # fmt: skip
    nv, n_params, n_points = model.nv, 3, 4
    rng = np.random.default_rng(11)
    torques = _linear_torques(nv, n_params, rng)
    theta = np.ones(n_params)
    data = model.createData()
    dt_s = 5e-4
    # RK4's slopes carry the loop's own rounding: Pinocchio's dexp⁻¹ divides by 1 − cos θ at
    # θ = h·ω/2 ~ 1e-4 rad, ~2e-8 relative on the root's slope, ~1e-12 on q⁺ and v⁺; a step
    # 1e-5 keeps that under 1e-7 (1e-6: 5e-7 of a column's scale, seen), truncation
    # h²·|f‴| ~ 1e-10·1e3.
    h_fd = 1e-6 if integrator == "semi-implicit-euler" else 1e-5
    checked = 0
    for _ in range(12):
        q = pin.integrate(model, problem.q0, rng.normal(scale=0.01, size=nv))
        v = problem.v0 + rng.normal(scale=0.1, size=nv)
        pin.framesForwardKinematics(model, data, q)
        xs = [data.oMf[f].translation[0] for f in sim.contact_frame_ids["right"]]
        anchors = np.array(xs) + rng.normal(scale=0.003, size=n_points)
        touching = rng.random(n_points) < 0.5

        setup = (sim, q, v, dt_s, contact, torques, theta, anchors, touching, integrator)
        base = _step(setup, np.zeros(2 * nv + n_points + n_params))
        n_x = 2 * nv + n_points
        columns, same_branch = [], True
        for e in np.eye(n_x + n_params):
            plus, minus = _step(setup, h_fd * e), _step(setup, -h_fd * e)
            same_branch &= np.array_equal(plus.in_contact, base.in_contact)
            same_branch &= np.array_equal(minus.in_contact, base.in_contact)
            columns.append(
                (_step_state(model, base, plus) - _step_state(model, base, minus)) / (2 * h_fd)
            )
        if not same_branch:
            continue
        numeric = np.array(columns).T
        exact = np.hstack([base.state_jacobian, base.parameter_jacobian])
        # Rounding: eps·|x|/h ≈ 2e-16·1/1e-6 ≈ 2e-10 on q, v; the contact forces' (~1e3 N)
        # reach v⁺ through h·M⁻¹ ~ 1e-4: ~1e-9. Truncation h²·|f‴| ≈ 1e-12·1e4. Against
        # entries of order 1 (the identity blocks): 1e-6 of each column's largest entry.
        scale = np.abs(numeric).max(axis=0)
        np.testing.assert_allclose(exact, numeric, rtol=0.0, atol=1e-6 * scale.max())
        assert np.all(np.abs(exact - numeric) <= 1e-5 * scale + 1e-9)
        if integrator == "rk4":
            # dexp⁻¹'s own derivative in ξ is a term of order h·ω: without it a column is off
            # by 2e-5 of its scale (seen), with it within 9e-7 (rounding above, truncation).
            assert np.all(np.abs(exact - numeric) <= 3e-6 * scale + 1e-9)
        checked += 1
    assert checked >= 8, checked


def test_step_arguments_are_checked(body, stride, trial):
    problem = _problem(body, stride, trial)
    with pytest.raises(InputError, match="anchor_x_m and in_contact must have shape"):
        compute_step_derivatives(
            problem.sim_body, problem.q0, problem.v0, 5e-4, problem.contact,
            lambda t, q, v: None, anchor_x_m=np.zeros(3),
        )  # fmt: skip
    with pytest.raises(InputError, match="torques must be a callable"):
        compute_step_derivatives(problem.sim_body, problem.q0, problem.v0, 5e-4, None, 1.0)


# --- a rollout and the shooting residual -------------------------------------------------


def test_a_free_fall_sensitivity_is_analytic(body):
    """No contact, a constant torque θ on one joint: v⁺ = v + h·M⁻¹(θ·e − b) exactly, so
    dv/dθ after one step is h·M⁻¹e (M at q0, v = 0: no Coriolis term)."""
    planar = load_model(winter_subject(), base="planar")
    model = planar.model
    nv = model.nv

    def torques(t_s, q, v):
        d_dp = np.zeros((nv, 1))
        d_dp[5, 0] = 1.0
        zero = np.zeros((nv, nv))
        return 3.0 * d_dp[:, 0], zero, zero, d_dp

    q0 = planar.neutral()
    run = simulate_sensitivity(planar, q0, np.zeros(nv), 1e-3, 1e-3, None, torques)
    minv = np.linalg.inv(pin.crba(model, model.createData(), q0))
    minv = np.triu(minv) + np.triu(minv, 1).T
    np.testing.assert_allclose(run.dv_dp[1, :, 0], 1e-3 * minv[:, 5], rtol=1e-10, atol=1e-14)
    assert np.all(run.dq_dp[0] == 0.0) and np.all(run.dv_dp[0] == 0.0)  # S₀ = 0


# RK4's rollout has jumps of its own (seen: 4e-4 in one residual between +3e-5 and +1e-4 of a
# hip level with the continuous tuned contact), so its differences take the step 1e-5; there
# the nominal contact's stage switches (a point touching down in one of the three later
# stages, the force jumping by D·ẏ) leave a noise that grows as 1/eps (1e-3 of a column's
# scale at 1e-5, 1e-2 at 1e-6, 8e-2 at 1e-7, seen), the tuned one's 1.4e-4.
@pytest.mark.parametrize(
    ("contact_kind", "eps", "integrator", "tolerance"),
    [
        ("nominal", 1e-5, "semi-implicit-euler", 1e-4),
        ("tuned", 1e-4, "semi-implicit-euler", 1e-4),
        ("nominal", 1e-5, "rk4", 3e-3),
        ("tuned", 1e-5, "rk4", 4e-4),
    ],
)
def test_the_residual_jacobian_matches_central_differences(
    body, stride, trial, contact_kind, eps, integrator, tolerance
):
    contact = None
    if contact_kind == "tuned":  # the tuned contact of Winter's walk: K only, no dampers
        nominal = nominal_contact(body, stride, trial=trial)
        contact = ContactParams(2242.0, 19880.0, 0.0, 0.0, ground_height_m=nominal.ground_height_m)
    problem = _problem(body, stride, trial, contact, levels=4, integrator=integrator)
    assert problem.exact_supported()
    x = problem.vector_from(_initial_params(problem)) / problem.scale
    for j, (_, kind, _) in enumerate(problem.slots):
        if kind == "damping":
            x[j] = max(x[j], 0.5)  # inside its bounds: the clamp at 0 would halve a difference
    steps = None  # the whole interval: every level acts
    residual, jac = problem.residual_jacobian(x, steps)
    # The same rollout as simulate's, to rounding (contact as Jᵀf instead of fext).
    np.testing.assert_allclose(residual, problem.residual(x, steps), rtol=0.0, atol=1e-10)
    # eps in scaled units (1e-4: 1 mN·m of a level, 10 mN·m/rad of a stiffness, 10 µrad).
    numeric = np.column_stack(
        [
            (problem.residual(x + eps * e, steps) - problem.residual(x - eps * e, steps))
            / (2 * eps)
            for e in np.eye(x.size)
        ]
    )
    # Rounding: eps_machine·|r|/eps ≈ 2e-16·0.3/1e-5 ≈ 1e-11; truncation ~eps²·|r‴| ≈ 1e-8
    # per unit. The contact's switches inside the rollout (points touching down or lifting
    # off) are continuous in the tuned contact; in the nominal one the force jumps by D·ẏ
    # there, and a difference of step 1e-4 straddles such a jump (the stance knee's rest
    # angle: 20 % off at 1e-4, 4e-7 at 1e-5): the smaller step there. 1e-4 of each
    # column's largest entry.
    scale = np.abs(numeric).max(axis=0)
    assert np.all(scale > 0.0)
    error = np.abs(jac - numeric).max(axis=0) / scale
    assert np.all(error <= tolerance), [
        (problem.slots[j], error[j]) for j in np.argsort(error)[-3:]
    ]


def test_a_fit_with_exact_jacobians_recovers_a_synthetic_simulations_parameters(
    body, stride, trial
):
    """The targets replaced by a simulation of known parameters: from a perturbed start, the
    exact-Jacobian least squares finds them again (the residuals are then exactly 0)."""
    problem = _problem(body, stride, trial, levels=4)
    truth = np.clip(
        problem.vector_from(_initial_params(problem)) / problem.scale,
        problem.lower / problem.scale,
        problem.upper / problem.scale,
    )
    for j, (_, kind, _) in enumerate(problem.slots):
        if kind == "damping":
            truth[j] = max(truth[j], 1.0)
    simulation = problem.simulate(problem.params_from(truth * problem.scale))
    q, v = problem.at_samples(simulation.q), problem.at_samples(simulation.v)
    problem.target_q, problem.target_v = q[:, problem.iq], v[:, problem.iv]
    problem.target_pitch, problem.target_rate = np.arctan2(q[:, 3], q[:, 2]), v[:, 2]
    # The default weights' ground reaction and every step's velocities too.
    assert problem.grf_in_residual and problem.weights.dense_velocity_weight_s > 0.0
    problem.target_force_N = problem.at_samples(simulation.contact_force_N.sum(axis=1))
    problem.target_v_steps = simulation.v[:, problem.iv]
    assert np.abs(problem.residual(truth)).max() < 1e-12
    rng = np.random.default_rng(3)
    start = truth * (1.0 + 0.05 * rng.uniform(-1.0, 1.0, truth.size))
    lower, upper = problem.lower / problem.scale, problem.upper / problem.scale
    with JacobianEvaluator(problem, 1, jacobian="exact") as evaluator:
        start_cost = 0.5 * float(np.sum(evaluator.residual(start) ** 2))
        found, result = _solve(evaluator, start, np.arange(truth.size), lower, upper, None, 60)
    assert start_cost > 1e-3
    # The residuals of the recovered parameters vanish, which pins the parameters down to
    # the model's sensitivity to them: the step levels within 0.01 N·m (1e-3 scaled).
    # The fit stops on scipy's ftol = 1e-6 (a relative decrease of the cost), here after 6
    # evaluations at 1e-6 of the start's cost; the parameters are then within 5e-3 scaled
    # units of the truth (0.05 N·m, 0.5 N·m/rad, 5 mN·m·s/rad, 0.5 mrad; found within 3e-3),
    # the step levels within 1e-3 (found within 4e-4).
    assert result.cost < 1e-5 * start_cost, (start_cost, result.cost)
    np.testing.assert_allclose(found, truth, rtol=0.0, atol=5e-3)
    levels = [j for j, (_, kind, _) in enumerate(problem.slots) if kind == "level"]
    np.testing.assert_allclose(found[levels], truth[levels], rtol=0.0, atol=1e-3)
    assert np.abs(start - truth).max() > 2e-2  # the start was away from the truth


def test_exact_is_the_default_jacobian_of_a_fit(body, stride, trial):
    assert FitOptions().jacobian is None  # exact where it applies
    for integrator in ("semi-implicit-euler", "rk4"):
        problem = _problem(body, stride, trial, integrator=integrator)
        with JacobianEvaluator(problem, 1) as evaluator:
            assert evaluator.mode == "exact", integrator
    with pytest.raises(InputError, match="jacobian must be one of"):
        FitOptions(jacobian="adjoint")


def test_the_planar_roots_integration_jacobians_are_pinocchios():
    """The assembly writes pin.dIntegrate of the planar root out (its closed form, a Taylor
    series below |w| = 1e-2): both equal Pinocchio's at random increments and points."""
    from humanbody.dynamics._sensitivity_kernels import _se2_integrate_jacobians

    model = pin.Model()
    model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "root")
    rng = np.random.default_rng(5)
    for w in (0.0, 1e-5, 3e-3, 9.9e-3, 1.01e-2, 0.3, -1.2):
        xi = np.array([*rng.normal(size=2), w])
        q = pin.integrate(model, pin.neutral(model), rng.normal(size=3))
        d0, d1 = np.zeros((3, 3)), np.zeros((3, 3))
        _se2_integrate_jacobians(xi[0], xi[1], xi[2], d0, d1, 0)
        # Pinocchio's exponential divides by w down to 1e-14 (cancellation ~eps/w, 1e-11
        # at w = 1e-5); the series' truncation at 1e-2 is w⁶/5040 ≈ 2e-16.
        for ours, arg in ((d0, pin.ArgumentPosition.ARG0), (d1, pin.ArgumentPosition.ARG1)):
            np.testing.assert_allclose(ours, pin.dIntegrate(model, q, xi, arg), atol=1e-10)


def test_the_slopes_dexp_inverse_and_its_derivative_are_the_loops():
    """Jr(ξ)⁻¹·v is the loop's slope dDifference(q, q ⊕ ξ, ARG1)·v, and its derivative in ξ
    matches central differences, on both sides of the series' threshold (|w| = 0.1)."""
    rng = np.random.default_rng(5)
    for w in [0.0, 1e-9, 1e-5, 3e-3, 0.0999, 0.1001, 0.5, -1.3, 2.5]:
        u0, u1 = rng.normal(size=2)
        v0, v1, omega = rng.normal(size=3)
        c0, s0 = math.cos(0.3), math.sin(0.3)
        jinv, d_xi = np.empty((3, 3)), np.empty((3, 3))
        se2_dexp_inv_jacobians(u0, u1, w, v0, v1, omega, jinv, d_xi)
        q1 = se2_integrate(0.2, -0.1, c0, s0, u0, u1, w)
        slope = se2_dexp_inv(0.2, -0.1, c0, s0, *q1, v0, v1, omega)
        # The loop's arithmetic (Pinocchio's) loses digits for small w: its exp divides
        # a difference ~u·w by w (eps/|w|: 4e-8 seen at 1e-9), its log takes 1 − cos w
        # (eps/(1 − cos w) above 1e-4); Jr⁻¹ is computed without either cancellation.
        if w == 0.0 or abs(w) >= 1e-3:
            tolerance = 1e-12 + (4e-16 / (1.0 - math.cos(w)) if w else 0.0)
            np.testing.assert_allclose(jinv @ [v0, v1, omega], slope, rtol=0.0, atol=tolerance)
        h = 1e-6  # Jr⁻¹ is smooth: rounding eps/h ~ 2e-10, truncation h²·|f‴| ~ 1e-12

        def product(xi, speed=(v0, v1, omega)):
            out = np.empty((3, 3))
            se2_dexp_inv_jacobians(*xi, *speed, out, np.empty((3, 3)))
            return out @ speed

        xi = np.array([u0, u1, w])
        numeric = np.column_stack(
            [(product(xi + h * e) - product(xi - h * e)) / (2 * h) for e in np.eye(3)]
        )
        np.testing.assert_allclose(d_xi, numeric, rtol=0.0, atol=1e-8)
