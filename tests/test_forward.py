"""Tests of forward dynamics and simulation (humanbody.dynamics.forward), against analytic
answers."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import scipy.optimize

from humanbody.contact.forces import ContactState, step_contact_forces
from humanbody.contact.joint_forces import point_forces_to_joint_forces
from humanbody.contact.params import ContactParams
from humanbody.dynamics.contact_step import compute_contact_fext
from humanbody.dynamics.drives import (
    ConstantTorque,
    JointDrive,
    PassiveJoint,
    PDTorque,
    StepTorque,
    joint_signal,
    planar_root_pitch,
)
from humanbody.dynamics.forward import INTEGRATORS, forward_dynamics, simulate
from humanbody.exceptions import InputError, SimulationError
from humanbody.model.load import GRAVITY_M_S2, BodyModel, load_model
from humanbody.model.subjects import winter_subject

G = GRAVITY_M_S2


@pytest.fixture(scope="module")
def winter() -> BodyModel:
    return load_model(winter_subject())


def hinge_model(mass_kg: float, com_m, inertia_kg_m2: float, gravity: bool) -> BodyModel:
    """One body on a revolute joint about +Z at the world origin (a pendulum / flywheel)."""
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "hinge")
    rotational = np.diag([inertia_kg_m2, inertia_kg_m2, inertia_kg_m2])
    model.appendBodyToJoint(
        joint, pin.Inertia(mass_kg, np.asarray(com_m, float), rotational), pin.SE3.Identity()
    )
    model.gravity.linear = np.array([0.0, -G, 0.0]) if gravity else np.zeros(3)
    return BodyModel(model, "fixed", "", {}, mass_kg)


def block_model(mass_kg: float) -> BodyModel:
    """A rigid block on a planar root, CoM at its origin, 4 + 4 sole points at its origin's
    height placed symmetrically about the CoM (so a flat drop stays vertical)."""
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(
        joint, pin.Inertia(mass_kg, np.zeros(3), np.diag([0.01, 0.01, 0.02])), pin.SE3.Identity()
    )
    ids = {}
    for side, z in (("right", 0.05), ("left", -0.05)):
        ids[side] = tuple(
            model.addFrame(
                pin.Frame(
                    f"{side}_{i}",
                    joint,
                    0,
                    pin.SE3(np.eye(3), np.array([x, 0.0, z])),
                    pin.FrameType.OP_FRAME,
                )
            )
            for i, x in enumerate((-0.15, -0.05, 0.05, 0.15))
        )
    model.gravity.linear = np.array([0.0, -G, 0.0])
    return BodyModel(model, "planar", "", ids, mass_kg)


def crossing_times_s(time_s: np.ndarray, signal: np.ndarray) -> np.ndarray:
    """Upward zero crossings of a sampled signal, linearly interpolated."""
    i = np.flatnonzero((signal[:-1] < 0.0) & (signal[1:] >= 0.0))
    return time_s[i] - signal[i] * (time_s[i + 1] - time_s[i]) / (signal[i + 1] - signal[i])


# --- free fall, pendulum, springs ----------------------------------------------------------


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_free_fall_before_touchdown(winter, integrator):
    model = winter.model
    q0 = winter.neutral()
    y0 = 2.0  # soles ~0.9 m below the pelvis: 1.1 m above the ground, 0.44 m of fall
    q0[1] = y0
    dt, duration = 1e-3, 0.3
    result = simulate(
        winter,
        q0,
        np.zeros(model.nv),
        duration,
        dt,
        contact=ContactParams(5e4, 5e4, 2e3, 2e3),
        integrator=integrator,
    )
    t = result.time_s
    assert result.steps == 300 and t[-1] == pytest.approx(duration, abs=1e-12)
    np.testing.assert_array_equal(result.contact_force_N, 0.0)  # never touched
    # Uniform gravity and no torques: the body falls as one, without rotating or bending.
    # atol 1e-12: only the rounding of ~300 additions of O(1) numbers.
    np.testing.assert_allclose(result.q[:, [0, 3]], 0.0, atol=1e-12)
    np.testing.assert_allclose(result.q[:, 4:], 0.0, atol=1e-12)
    y = result.q[:, 1]
    exact = y0 - 0.5 * G * t**2
    if integrator == "rk4":
        # RK4 integrates a quadratic exactly: rounding only (1e-12 over 300 steps of O(1)).
        np.testing.assert_allclose(y, exact, atol=1e-12)
        np.testing.assert_allclose(result.v[:, 1], -G * t, atol=1e-12)
    else:
        # Semi-implicit Euler: v_n = −g·n·h, y_n = y₀ − g·h²·n(n+1)/2 exactly (rounding
        # only), i.e. ½·g·h·t below the parabola.
        n = np.round(t / dt)
        np.testing.assert_allclose(y, y0 - G * dt**2 * n * (n + 1) / 2, atol=1e-12)
        np.testing.assert_allclose(y, exact - 0.5 * G * dt * t, atol=1e-12)


def test_pendulum_period_of_a_rigid_body_on_a_hinge():
    # A uniform rod of 1 m hanging from its end: I_hinge = I_c + m·d² (parallel axes).
    mass, length = 2.0, 1.0
    inertia_c = mass * length**2 / 12.0
    d = length / 2.0
    body = hinge_model(mass, [0.0, -d, 0.0], inertia_c, gravity=True)
    period = 2.0 * math.pi * math.sqrt((inertia_c + mass * d**2) / (mass * G * d))
    amplitude = 0.01
    for integrator, dt, tolerance in (
        # RK4: (ωh)⁴ ≈ 1e-12 per period; the amplitude correction θ₀²/16 = 6e-6 dominates.
        ("rk4", 1e-3, 2e-5),
        # Semi-implicit Euler: cos(ω̃h) = 1 − (ωh)²/2, so ω̃/ω − 1 ≈ (ωh)²/24 ≈ 1.3e-6
        # at h = 1e-3, under the same 6e-6 amplitude correction.
        ("semi-implicit-euler", 1e-3, 2e-5),
    ):
        result = simulate(body, [amplitude], [0.0], 4.0 * period, dt, integrator=integrator)
        crossings = crossing_times_s(result.time_s, result.q[:, 0])
        measured = float(np.mean(np.diff(crossings)))
        assert measured == pytest.approx(period, rel=tolerance), integrator


def test_pendulum_period_of_the_leg_from_the_hip():
    # The Winter model on a fixed pelvis with every joint locked but the right hip: the
    # right leg swings as one rigid body. buildReducedModel lumps thigh, shank and foot
    # into the hip's inertia, from which I about the hip axis and m·d follow by the
    # parallel-axis theorem, independently of the ABA that the simulation runs.
    full = load_model(winter_subject(), base="fixed", sagittal=True)
    locked = [full.joint_id(n) for n in full.sagittal_joint_names if n != "right_hip"]
    reduced = pin.buildReducedModel(full.model, locked, full.neutral())
    leg = BodyModel(reduced, "fixed", "", {}, full.body_mass_kg)
    hip = reduced.getJointId("right_hip")
    inertia = reduced.inertias[hip]
    data = reduced.createData()
    pin.forwardKinematics(reduced, data, pin.neutral(reduced))
    rotation = data.oMi[hip].rotation
    np.testing.assert_allclose(rotation[:, 2], [0, 0, 1], atol=1e-12)  # the axis is world Z
    com_world = rotation @ inertia.lever
    lever_m = math.hypot(com_world[0], com_world[1])
    inertia_hip = inertia.inertia[2, 2] + inertia.mass * lever_m**2
    # The CRBA at any angle must give the same single entry of M (one rigid body).
    mass_matrix = pin.crba(reduced, data, pin.neutral(reduced))
    assert mass_matrix[0, 0] == pytest.approx(inertia_hip, rel=1e-12)  # same sum, rounding
    period = 2.0 * math.pi * math.sqrt(inertia_hip / (inertia.mass * G * lever_m))
    # Hanging equilibrium: Rz(θ)·c straight down, c_x·cos θ − c_y·sin θ = 0, c_y < 0.
    rest = math.atan2(-com_world[0], -com_world[1])
    amplitude = 0.01
    result = simulate(leg, [rest + amplitude], [0.0], 4.0 * period, 1e-3, integrator="rk4")
    crossings = crossing_times_s(result.time_s, result.q[:, 0] - rest)
    # rel 2e-5: the amplitude correction θ₀²/16 = 6e-6; RK4 error (ωh)⁴ ~ 1e-11.
    assert float(np.mean(np.diff(crossings))) == pytest.approx(period, rel=2e-5)


def damped_spring_closed_form(t, theta0, inertia, k, d):
    omega0 = math.sqrt(k / inertia)
    zeta = d / (2.0 * math.sqrt(k * inertia))
    omega_d = omega0 * math.sqrt(1.0 - zeta**2)
    return (
        np.exp(-zeta * omega0 * t)
        * theta0
        * (np.cos(omega_d * t) + zeta * omega0 / omega_d * np.sin(omega_d * t))
    )


def test_damped_torsional_spring_decays_as_the_closed_form():
    # No gravity: I·θ″ = −k·(θ − θ₀) − d·θ̇, underdamped (ζ ≈ 0.13).
    inertia, k, d, rest = 0.5, 20.0, 0.8, 0.1
    body = hinge_model(1.0, [0.0, 0.0, 0.0], inertia, gravity=False)
    spring = PassiveJoint(k, d, rest_angle_rad=rest)
    result = simulate(
        body, [rest + 0.3], [0.0], 3.0, 1e-3, drives={"hinge": spring}, integrator="rk4"
    )
    expected = rest + damped_spring_closed_form(result.time_s, 0.3, inertia, k, d)
    # atol 1e-9 rad: RK4 global error ~ t·(ω₀h)⁴/120·θ₀ ≈ 4e-12 rad at ω₀h = 6.3e-3.
    np.testing.assert_allclose(result.q[:, 0], expected, atol=1e-9)
    # The recorded torque is the spring's own law at each recorded state (same formula).
    np.testing.assert_allclose(
        result.tau[:, 0], -k * (result.q[:, 0] - rest) - d * result.v[:, 0], atol=1e-12
    )


def test_pd_on_the_joint_angle_is_the_passive_spring():
    inertia, k, d = 0.5, 20.0, 0.8
    body = hinge_model(1.0, [0.0, 0.0, 0.0], inertia, gravity=False)
    run = {
        name: simulate(body, [0.3], [0.0], 1.0, 1e-3, drives={"hinge": drive})
        for name, drive in (
            ("passive", PassiveJoint(k, d)),
            ("pd", PDTorque(k, d, 0.0, joint_signal(body, "hinge"))),
        )
    }
    # Same arithmetic in the same order: equal to the last bit.
    np.testing.assert_array_equal(run["passive"].q, run["pd"].q)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_step_torque_on_a_flywheel_is_piecewise_quadratic(integrator):
    # I·θ″ = τ(t), switches on step boundaries (a binary step makes them exact).
    inertia, h = 0.25, 2.0**-10
    body = hinge_model(1.0, [0.0, 0.0, 0.0], inertia, gravity=False)
    switches, levels = (100 * h, 300 * h, 600 * h), (2.0, -1.0, 0.5)
    drive = StepTorque(switches, levels)
    result = simulate(body, [0.0], [0.0], 1.0, h, drives={"hinge": drive}, integrator=integrator)
    t = result.time_s
    # The exact solution: v and θ integrate the step function (ramps and parabolas).
    alpha = np.array([drive(ti, None, None) for ti in t]) / inertia
    starts = np.array((0.0, *switches))
    jumps = np.diff(np.array((0.0, 0.0, *levels)) / inertia)  # change of θ″ at each start
    since = np.maximum(t[:, None] - starts[None, :], 0.0)
    v_exact = since @ jumps
    q_exact = 0.5 * since**2 @ jumps
    if integrator == "rk4":
        # RK4's last stage, at t + h, already sees the next level: the step that ends on
        # a switch gains h·Δa/6 of velocity, which then carries on (RK4 is exact on
        # polynomials in between).
        reached = (t[:, None] >= starts[None, :]).astype(float)
        v_expected = v_exact + h / 6.0 * (reached @ jumps)
        q_expected = q_exact + h / 6.0 * (since @ jumps)
    else:
        # v ← v + a(tₖ)·h is exact at the samples; q ← q + h·v_{k+1} is the right Riemann
        # sum of a piecewise-linear v: q_exact + h·v/2, exactly.
        v_expected = v_exact
        q_expected = q_exact + 0.5 * h * v_exact
    # atol 1e-10: rounding over 1024 steps of O(1) values; a one-step timing error would
    # be ≥ h·Δa/6 ≈ 2e-3 rad/s in v.
    np.testing.assert_allclose(result.v[:, 0], v_expected, atol=1e-10)
    np.testing.assert_allclose(result.q[:, 0], q_expected, atol=1e-10)
    np.testing.assert_allclose(result.a[:, 0], alpha, atol=1e-12)


def test_step_and_constant_torque_values():
    drive = StepTorque([0.1, 0.3], [2.0, -1.0])
    assert drive(0.0, None, None) == 0.0  # before the first switch
    assert drive(0.1, None, None) == 2.0  # closed on the left
    assert drive(0.2999, None, None) == 2.0
    assert drive(0.3, None, None) == -1.0
    assert drive(10.0, None, None) == -1.0  # the last level holds
    assert ConstantTorque(3.5)(1.0, None, None) == 3.5


# --- contact: energy, statics, the fast path ---------------------------------------------


def test_undamped_bounce_keeps_its_energy_and_contact_time():
    mass, k = 3.0, 1e4
    body = block_model(mass)
    contact = ContactParams(k, k, 0.0, 0.0)  # undamped: a conservative system
    y0 = 0.05
    q0 = pin.neutral(body.model)
    q0[1] = y0
    omega = math.sqrt(8 * k / mass)  # 8 points, each k: one spring of 8k while flat
    v_impact = math.sqrt(2 * G * y0)
    # Contact phase: y = −δ + A·cos(ωt + φ) with δ = m·g/(8k); it spends
    # (2π − 2·acos(δ/A))/ω below y = 0.
    delta = mass * G / (8 * k)
    amplitude = math.hypot(delta, v_impact / omega)
    contact_time = (2 * math.pi - 2 * math.acos(delta / amplitude)) / omega
    energy0 = mass * G * y0
    for integrator, dt in (("rk4", 5e-5), ("semi-implicit-euler", 1e-4)):
        result = simulate(body, q0, np.zeros(3), 1.0, dt, contact=contact, integrator=integrator)
        y, vy = result.q[:, 1], result.v[:, 1]
        energy = 0.5 * mass * vy**2 + mass * G * y + 8 * 0.5 * k * np.minimum(y, 0.0) ** 2
        error = float(np.max(np.abs(energy - energy0)) / energy0)
        in_contact = y < 0.0
        events = int(np.count_nonzero(in_contact[1:] != in_contact[:-1]))
        assert events >= 8  # at least four bounces in 1 s
        if integrator == "rk4":
            # The force is continuous with a kink at y = 0: RK4 drops to an O((ωh)³)
            # energy error at each touchdown and lift-off (ωh = 8e-3 → 5e-7); 3× that
            # per event for the order-one constant. Between events, (ωh)⁵ is negligible.
            assert error < 3 * events * (omega * dt) ** 3
        else:
            # Symplectic Euler conserves modified energies: E − (h/2)·m·ω²·x·v in
            # contact and E − ½·m·g·h·v in flight, so |ΔE|/E ≤ ωh/2 + h·v_max/(2y₀);
            # 25 % more for the phase changes.
            assert error < 1.25 * (omega * dt / 2 + dt * v_impact / (2 * y0))
        # Contact time of the first bounce, found to within one step at each end.
        start = int(np.argmax(in_contact))
        end = start + int(np.argmax(~in_contact[start:]))
        measured = result.time_s[end] - result.time_s[start]
        assert measured == pytest.approx(contact_time, abs=2 * dt)
        # Symmetric points under a centred CoM: no rotation, no sideways push.
        np.testing.assert_allclose(result.q[:, [0, 3]], 0.0, atol=1e-9)  # rounding


def standing_pose(body: BodyModel, stiffness_N_per_m: float) -> np.ndarray:
    """Legs straight, feet flat, the body leaning at the ankles so that its CoM is over the
    middle of the 8 sole points, sunk by the static depth m·g/(8·K)."""
    model, data = body.model, body.create_data()
    frames = [f for side in ("right", "left") for f in body.contact_frame_ids[side]]

    def pose(lean_rad: float) -> np.ndarray:
        q = body.neutral()
        q[2], q[3] = math.cos(lean_rad), math.sin(lean_rad)
        for side in ("right", "left"):
            q[body.q_index(f"{side}_ankle")] = -lean_rad  # the foot stays flat
        return q

    def com_ahead_of_points_m(lean_rad: float) -> float:
        q = pose(lean_rad)
        pin.centerOfMass(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        return data.com[0][0] - np.mean([data.oMf[f].translation[0] for f in frames])

    q = pose(scipy.optimize.brentq(com_ahead_of_points_m, -0.3, 0.3, xtol=1e-12))
    pin.framesForwardKinematics(model, data, q)
    sole_y = [data.oMf[f].translation[1] for f in frames]
    depth = body.body_mass_kg * G / (8 * stiffness_N_per_m)
    q[1] -= max(sole_y) + depth
    return q


def test_body_stands_still_on_its_contacts(winter):
    # The neutral pose has the CoM 6.8 cm behind the middle of the sole points: the toes
    # unload and the body tips back over its heels. Leaning at the ankles by ~4.8° puts
    # the CoM over the points; the joints are then held there by stiff springs.
    k_y = 5e4
    contact = ContactParams(k_y, k_y, 2e3, 2e3)
    q0 = standing_pose(winter, k_y)
    drives = {
        name: PassiveJoint(2e4, 20.0, rest_angle_rad=q0[winter.q_index(name)])
        for name in winter.sagittal_joint_names
    }
    # dt 4e-5 s: D = 2e3 N·s/m on a foot of 0.57 kg makes the step limit ≈ 6.6e-5 s.
    result = simulate(
        winter,
        q0,
        np.zeros(winter.model.nv),
        1.0,
        4e-5,
        contact=contact,
        drives=drives,
        record_every=25,
    )
    weight_N = winter.body_mass_kg * G
    total = result.total_contact_force_N
    # 1 %: the joints settle under gravity (~1 mrad) and the residual sway is damped.
    assert total[-1, 1] == pytest.approx(weight_N, rel=0.01)
    assert abs(total[-1, 0]) < 0.01 * weight_N
    # A few mm: the gravity deflection of 2e4 N·m/rad springs moves the pelvis ~1.7 mm.
    drift = np.abs(result.q[:, :2] - q0[:2])
    assert drift.max() < 3e-3
    # Both feet carry half the weight (mirror images of each other).
    np.testing.assert_allclose(
        result.foot_force_N("right")[-1], result.foot_force_N("left")[-1], atol=1e-6
    )


def reference_contact_fext(body, data, q, v, params, state):
    """The straightforward path: per-point frame placements and velocities from
    Pinocchio, then point_forces_to_joint_forces."""
    model = body.model
    frames = [f for side in body.contact_frame_ids for f in body.contact_frame_ids[side]]
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    position = np.array([data.oMf[f].translation for f in frames])
    velocity = np.array(
        [pin.getFrameVelocity(model, data, f, pin.LOCAL_WORLD_ALIGNED).linear for f in frames]
    )
    force_xy = step_contact_forces(position[:, :2], velocity[:, :2], params, state)
    force = np.column_stack([force_xy, np.zeros(len(frames))])
    return point_forces_to_joint_forces(model, data, frames, position, force), force_xy


@pytest.mark.parametrize("base", ["planar", "free-flyer"])
def test_fast_contact_path_matches_the_straightforward_one(base):
    body = load_model(winter_subject(), base=base)
    model = body.model
    rng = np.random.default_rng(7)
    pin.seed(7)  # randomConfiguration draws from Pinocchio's own generator
    q = pin.randomConfiguration(model, -0.6 * np.ones(model.nq), 0.6 * np.ones(model.nq))
    if base == "free-flyer":
        q[3:7] = pin.Quaternion(pin.exp3(rng.normal(0.0, 0.3, 3))).coeffs()  # tilted 3-D
    v = rng.normal(0.0, 1.0, model.nv)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    heights = [
        data.oMf[f].translation[1] for s in ("right", "left") for f in body.contact_frame_ids[s]
    ]
    # Ground through the middle of the points: some touch, some do not.
    params = ContactParams(3e4, 5e4, 300.0, 700.0, ground_height_m=float(np.median(heights)))
    state = ContactState.initial(8)
    state.anchor_x_m[:] = rng.normal(0.0, 0.01, 8).tolist()
    state.in_contact[:] = [True] * 8
    reference_state = state.copy()
    fext, force = compute_contact_fext(body, model.createData(), q, v, params, state)
    fext_ref, force_ref = reference_contact_fext(
        body, model.createData(), q, v, params, reference_state
    )
    assert 0 < np.count_nonzero(force[:, 1]) < 8
    # 1e-9: forces of O(1e3) N and moments of O(1e2) N·m computed in two orders differ
    # by rounding only (~1e-12).
    np.testing.assert_allclose(force, force_ref, atol=1e-9)
    for j in range(model.njoints):
        np.testing.assert_allclose(fext[j].vector, fext_ref[j].vector, atol=1e-9)
    assert state == reference_state
    tau = rng.normal(0.0, 5.0, model.nv)
    tau[: 3 if base == "planar" else 6] = 0.0  # the root is not actuated
    a_ref = pin.aba(model, model.createData(), q, v, tau, fext_ref)
    a = forward_dynamics(body, model.createData(), q, v, tau, params, reference_state.copy())
    # 1e-8: the same fext (to 1e-9) through ABA, whose inverse inertias are O(10).
    np.testing.assert_allclose(a, a_ref, atol=1e-8)


def test_forward_dynamics_refuses_root_actuation(winter):
    tau = np.zeros(winter.model.nv)
    tau[2] = 1.0  # a torque on the pelvis rotation of the planar root
    with pytest.raises(InputError, match="floating root"):
        forward_dynamics(winter, winter.create_data(), winter.neutral(), tau * 0.0, tau)


def test_forward_dynamics_without_contact_inverts_rnea(winter):
    model = winter.model
    rng = np.random.default_rng(3)
    pin.seed(3)  # randomConfiguration draws from Pinocchio's own generator
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    v, tau = rng.normal(0.0, 1.0, model.nv), rng.normal(0.0, 5.0, model.nv)
    tau[:3] = 0.0  # the planar root is not actuated
    a = forward_dynamics(winter, winter.create_data(), q, v, tau)
    # 1e-9 N·m: RNEA inverts ABA up to rounding of torques of O(10) N·m.
    np.testing.assert_allclose(pin.rnea(model, model.createData(), q, v, a), tau, atol=1e-9)


# --- convergence order --------------------------------------------------------------------


def test_convergence_order_on_a_smooth_problem(winter):
    # Flight (no contact) with spin, forward and joint velocities, smooth joint springs:
    # the planar root's rotation and translation do not commute, which RK4 must handle
    # on the manifold to keep its order.
    model = winter.model
    q0 = winter.neutral()
    q0[1] = 5.0
    v0 = np.zeros(model.nv)
    v0[:3] = [1.5, 0.5, 3.0]
    v0[3:] = np.linspace(-2.0, 2.0, model.nv - 3)
    drives = {n: PassiveJoint(50.0, 0.5) for n in winter.sagittal_joint_names}
    duration = 0.4

    def final_state(integrator: str, dt: float) -> tuple[np.ndarray, np.ndarray]:
        r = simulate(winter, q0, v0, duration, dt, drives=drives, integrator=integrator)
        return r.q[-1], r.v[-1]

    q_ref, v_ref = final_state("rk4", 2.5e-4)

    def error(integrator: str, dt: float) -> float:
        q, v = final_state(integrator, dt)
        return float(np.linalg.norm(pin.difference(model, q_ref, q)) + np.linalg.norm(v - v_ref))

    euler = [error("semi-implicit-euler", dt) for dt in (4e-3, 2e-3, 1e-3)]
    rk4 = [error("rk4", dt) for dt in (8e-3, 4e-3, 2e-3)]
    euler_ratios = np.array(euler[:-1]) / np.array(euler[1:])
    rk4_ratios = np.array(rk4[:-1]) / np.array(rk4[1:])
    # First order: 2 ± 10 % (the O(h²) term shifts the ratio by O(h): ~1e-3 here).
    assert np.all((euler_ratios > 1.8) & (euler_ratios < 2.2)), euler_ratios
    # Fourth order: 16 ± 25 %; the reference's own error (~(1/8)⁴ of the finest) is
    # 2.5e-4 of the finest error. A naive RK4 ignoring dexp⁻¹ would give ratios near 4.
    assert np.all((rk4_ratios > 12.0) & (rk4_ratios < 20.0)), rk4_ratios


# --- failures and validation ----------------------------------------------------------------


def test_too_large_a_step_for_stiff_contact_raises_naming_the_time(winter):
    k_y = 5e4
    q0 = standing_pose(winter, k_y)
    with pytest.raises(SimulationError, match=r"diverged at t = \d+\.\d+ s.*dt_s=0\.001") as e:
        simulate(
            winter,
            q0,
            np.zeros(winter.model.nv),
            1.0,
            1e-3,
            contact=ContactParams(k_y, k_y, 2e3, 2e3),
        )
    assert "K_y_N_per_m=50000" in str(e.value) and "try dt_s ≤" in str(e.value)


def test_non_finite_actuation_raises_simulation_error():
    body = hinge_model(1.0, [0.0, 0.0, 0.0], 0.5, gravity=False)
    with pytest.raises(SimulationError, match="non-finite torque"):
        simulate(body, [0.0], [0.0], 0.1, 1e-3, drives={"hinge": lambda t, q, v: math.nan})


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"dt_s": 0.0}, "dt_s"),
        ({"dt_s": -1e-3}, "dt_s"),
        ({"duration_s": 0.0}, "duration_s"),
        ({"integrator": "euler"}, "semi-implicit-euler"),
        ({"record_every": 0}, "record_every"),
        ({"drives": {"knee": PassiveJoint(1.0)}}, "knee"),
        ({"drives": {"root_joint": ConstantTorque(1.0)}}, "root_joint"),
        ({"drives": {"right_knee": 3.0}}, "right_knee"),
    ],
)
def test_bad_simulate_inputs_raise_input_error(winter, changes, field):
    args = dict(
        body_model=winter,
        q0=winter.neutral(),
        v0=np.zeros(winter.model.nv),
        duration_s=0.01,
        dt_s=1e-3,
    )
    args.update(changes)
    with pytest.raises(InputError, match=field):
        simulate(**args)


def test_bad_state_raises_input_error_naming_it(winter):
    q0 = winter.neutral()
    q0[5] = math.nan
    with pytest.raises(InputError, match="q0"):
        simulate(winter, q0, np.zeros(winter.model.nv), 0.01, 1e-3)
    with pytest.raises(InputError, match="v0"):
        simulate(winter, winter.neutral(), np.zeros(3), 0.01, 1e-3)


def test_unknown_integrator_lists_the_valid_ones(winter):
    with pytest.raises(InputError, match="'semi-implicit-euler', 'rk4'"):
        simulate(
            winter, winter.neutral(), np.zeros(winter.model.nv), 0.01, 1e-3, integrator="leapfrog"
        )


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: PassiveJoint(-1.0), "stiffness_Nm_per_rad"),
        (lambda: PassiveJoint(1.0, -0.1), "damping_Nms_per_rad"),
        (lambda: PassiveJoint(1.0, 0.0, math.inf), "rest_angle_rad"),
        (lambda: StepTorque([0.2, 0.1], [1.0, 2.0]), "increasing"),
        (lambda: StepTorque([0.1, 0.2], [1.0]), "levels_Nm"),
        (lambda: StepTorque([], []), "times_s"),
        (lambda: ConstantTorque(math.nan), "value_Nm"),
        (lambda: PDTorque(1.0, 1.0, 0.0, planar_root_pitch, sign=2), "sign"),
        (lambda: PDTorque(1.0, 1.0, 0.0, "pitch"), "signal"),
        (lambda: JointDrive(actuation=3.0), "actuation"),
    ],
)
def test_bad_drive_parameters_raise_input_error(make, field):
    with pytest.raises(InputError, match=field):
        make()


def test_result_is_read_only_and_sampled(winter):
    q0 = winter.neutral()
    q0[1] = 2.0
    result = simulate(winter, q0, np.zeros(winter.model.nv), 0.01, 1e-3, record_every=3)
    assert result.steps == 10
    np.testing.assert_allclose(result.time_s, [0.0, 3e-3, 6e-3, 9e-3], atol=1e-15)
    assert result.contact_force_N.shape == (4, 8, 2)
    assert result.q.shape == (4, winter.model.nq) and result.tau.shape == (4, winter.model.nv)
    with pytest.raises(ValueError):
        result.q[0, 0] = 1.0
    with pytest.raises(InputError, match="side"):
        result.foot_force_N("middle")


def test_stance_hip_pd_on_trunk_pitch_fits_the_drive_signature(winter):
    # A PD on the pelvis pitch through the hips' reaction (sign −1) holds the trunk of the
    # body hanging in the air against a forward push of the trunk.
    q0 = winter.neutral()
    q0[1] = 3.0
    v0 = np.zeros(winter.model.nv)
    v0[2] = -1.0  # pitching forward at 1 rad/s
    pd = PDTorque(400.0, 40.0, 0.0, planar_root_pitch, sign=-1)
    drives = {"right_hip": pd, "left_hip": pd}
    result = simulate(winter, q0, v0, 0.3, 1e-3, drives=drives, integrator="rk4")
    pitch = np.arctan2(result.q[:, 3], result.q[:, 2])
    free = simulate(winter, q0, v0, 0.3, 1e-3, integrator="rk4")
    free_pitch = np.arctan2(free.q[:, 3], free.q[:, 2])
    # The legs are light next to the trunk: the PD slows the pitch far below free spin.
    assert abs(pitch[-1]) < 0.5 * abs(free_pitch[-1])
    # The hip torque is the documented law on the root pitch at every sample.
    expected = -(-400.0 * pitch - 40.0 * result.v[:, 2])
    np.testing.assert_allclose(result.tau[:, winter.v_index("right_hip")], expected, atol=1e-9)


def test_power_law_contact_reaches_the_simulation():
    """A power-law vertical spring (n ≠ 1) is not silently run as the linear one: at a
    known depth the simulated contact force is K_y·δ₀·(δ/δ₀)^n, not K_y·δ."""
    from humanbody.contact.params import ContactParams
    from humanbody.model.load import load_model
    from humanbody.model.subjects import winter_subject

    body = load_model(winter_subject())
    q = body.neutral()
    data = body.create_data()
    import pinocchio as pin

    pin.framesForwardKinematics(body.model, data, q)
    lowest = min(
        data.oMf[i].translation[1] for ids in body.contact_frame_ids.values() for i in ids
    )
    depth = 0.004
    q[1] -= lowest + depth  # every sole point 4 mm below y = 0
    params = {"K_x_N_per_m": 5e4, "K_y_N_per_m": 5e4, "D_x_Ns_per_m": 0.0, "D_y_Ns_per_m": 0.0}
    forces = {}
    for n in (1.0, 0.6):
        contact = ContactParams(**params, vertical_exponent=n, reference_depth_m=0.01)
        result = simulate(body, q, np.zeros(body.model.nv), 1e-4, 1e-4, contact=contact)
        forces[n] = result.contact_force_N[0, :, 1]
    # Every point at the same depth, at rest: the law itself, to rounding.
    np.testing.assert_allclose(forces[1.0], 5e4 * depth, rtol=1e-9)
    np.testing.assert_allclose(forces[0.6], 5e4 * 0.01 * (depth / 0.01) ** 0.6, rtol=1e-9)
