"""Tests of the soft ground contact (humanbody.contact) against analytic answers, and of the
compiled law against the independent reference of tests/contact_reference.py."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from contact_reference import reference_contact_forces, reference_step

from humanbody.contact.basis import contact_force_basis
from humanbody.contact.forces import ContactState, compute_contact_forces, step_contact_forces
from humanbody.contact.joint_forces import point_forces_to_joint_forces
from humanbody.contact.params import ContactParams
from humanbody.exceptions import InputError

K_X, K_Y, D_X, D_Y = 3.0e4, 5.0e4, 300.0, 700.0
# One multiply and one subtraction of O(1e3) N values: rounding is far below 1e-9 N.
FORCE_ATOL_N = 1e-9


def params(**changes) -> ContactParams:
    base = dict(K_x_N_per_m=K_X, K_y_N_per_m=K_Y, D_x_Ns_per_m=D_X, D_y_Ns_per_m=D_Y)
    base.update(changes)
    return ContactParams(**base)


def single_point(x, y, vx, vy) -> tuple[np.ndarray, np.ndarray]:
    """(n_frames, 1, 2) position and velocity of one point from 1-D sequences."""
    position = np.stack([np.asarray(x, float), np.asarray(y, float)], axis=-1)[:, None, :]
    velocity = np.stack([np.asarray(vx, float), np.asarray(vy, float)], axis=-1)[:, None, :]
    return position, velocity


def random_trajectory(seed: int, n_frames: int = 69, n_points: int = 8):
    """Points that dip in and out of the ground several times, moving forward and back."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n_frames)[:, None]
    phase = rng.uniform(0, 2 * np.pi, n_points)
    y = 0.01 * np.sin(2 * np.pi * 3 * t + phase) + rng.normal(0, 1e-3, (n_frames, n_points))
    x = 0.3 * t + 0.02 * np.sin(2 * np.pi * 2 * t + phase)
    position = np.stack([x, y], axis=-1)
    velocity = rng.normal(0.0, 0.3, position.shape)
    return position, velocity


def test_no_force_above_ground():
    position, velocity = random_trajectory(0)
    position[..., 1] = np.abs(position[..., 1]) + 0.002 + 0.05  # all above y_g = 0.05
    result = compute_contact_forces(position, velocity, params(ground_height_m=0.05))
    assert not result.in_contact.any()
    np.testing.assert_array_equal(result.force_N, 0.0)  # exactly zero: nothing is computed
    np.testing.assert_array_equal(result.anchor_x_m, 0.0)


def test_spring_at_rest_gives_stiffness_times_depth():
    depth_m = np.array([1e-4, 3e-3, 1.2e-2])
    ground = -0.02
    position, velocity = single_point([0.1] * 3, ground - depth_m, [0.0] * 3, [0.0] * 3)
    result = compute_contact_forces(position, velocity, params(ground_height_m=ground))
    # rtol 1e-12: y − y_g re-derives depth from two O(1e-2) numbers, losing ~1e-16 m.
    np.testing.assert_allclose(result.force_N[:, 0, 1], K_Y * depth_m, rtol=1e-12)
    np.testing.assert_allclose(result.force_N[:, 0, 0], 0.0, atol=FORCE_ATOL_N)  # x = x₀


def test_damper_sign():
    depth_m = 5e-3
    speeds = np.array([-0.2, 0.0, 0.2])  # down, at rest, up (up but not enough to unload)
    position, velocity = single_point([0.0] * 3, [-depth_m] * 3, [0.0] * 3, speeds)
    f_y = compute_contact_forces(position, velocity, params()).force_N[:, 0, 1]
    assert f_y[0] > f_y[1] > f_y[2] > 0.0
    np.testing.assert_allclose(f_y, K_Y * depth_m - D_Y * speeds, atol=FORCE_ATOL_N)


def test_anchor_sticks_then_releases_and_reanchors():
    # Frames 0-1 in the air, 2-5 on the ground sliding forward, 6-7 in the air,
    # 8-9 on the ground again elsewhere.
    x = [0.00, 0.05, 0.10, 0.11, 0.13, 0.16, 0.20, 0.25, 0.40, 0.42]
    y = [0.02, 0.01, -0.001, -0.003, -0.004, -0.002, 0.01, 0.02, -0.002, -0.004]
    vx = [0.5, 0.5, 0.4, 0.3, 0.2, 0.3, 0.5, 0.5, 0.2, 0.1]
    position, velocity = single_point(x, y, vx, [0.0] * len(x))
    result = compute_contact_forces(position, velocity, params())
    x, vx = np.array(x), np.array(vx)
    expected_anchor = np.array([0, 0, 0.10, 0.10, 0.10, 0.10, 0, 0, 0.40, 0.40])
    np.testing.assert_array_equal(result.anchor_x_m[:, 0], expected_anchor)  # copied, exact
    contact = expected_anchor != 0
    np.testing.assert_array_equal(result.in_contact[:, 0], contact)
    expected_f_x = np.where(contact, -K_X * (x - expected_anchor) - D_X * vx, 0.0)
    np.testing.assert_allclose(result.force_N[:, 0, 0], expected_f_x, atol=FORCE_ATOL_N)


def test_adhesion_is_clamped_by_default_and_optional():
    depth_m, rising_m_s, vx = 1e-3, 0.5, 0.1  # K_y·depth = 50 N < D_y·ẏ = 350 N
    x = [0.0, 0.01]
    position, velocity = single_point(x, [-2e-3, -depth_m], [vx, vx], [0.0, rising_m_s])
    clamped = compute_contact_forces(position, velocity, params())
    assert clamped.unloaded[1, 0] and not clamped.unloaded[0, 0]
    np.testing.assert_array_equal(clamped.force_N[1, 0], [0.0, 0.0])  # set to 0 exactly
    raw = compute_contact_forces(position, velocity, params(clamp_adhesion=False))
    np.testing.assert_allclose(
        raw.force_N[1, 0],
        [-K_X * (x[1] - x[0]) - D_X * vx, K_Y * depth_m - D_Y * rising_m_s],
        atol=FORCE_ATOL_N,
    )
    assert raw.force_N[1, 0, 1] < 0.0  # the raw law pulls the point into the ground
    # The anchor is kept through the unloaded frame.
    np.testing.assert_array_equal(clamped.anchor_x_m[:, 0], [0.0, 0.0])


def test_friction_limits_force_and_reanchors():
    mu = 0.5
    n = 40
    # A point pressed 4 mm into the ground and dragged forward 5 cm, then held still.
    x = np.concatenate([np.linspace(0.0, 0.05, n // 2), np.full(n // 2, 0.05)])
    vx = np.gradient(x, 0.01)
    position, velocity = single_point(x, np.full(n, -4e-3), vx, np.zeros(n))
    p = params(friction_coefficient=mu)
    result = compute_contact_forces(position, velocity, p)
    f_x, f_y = result.force_N[:, 0, 0], result.force_N[:, 0, 1]
    # 1e-9 N: the limit is μ·F_y computed in floating point, equal up to rounding.
    assert np.all(np.abs(f_x) <= mu * f_y + FORCE_ATOL_N)
    slip = result.slipping[:, 0]
    assert slip.any() and not slip[0]  # the spring alone is within the cone at touchdown
    np.testing.assert_allclose(f_x[slip], -mu * f_y[slip], atol=FORCE_ATOL_N)  # braking
    # After a slip the spring alone carries the limit: x − x₀ = −F_x / K_x.
    spring_stretch_m = x[slip] - result.anchor_x_m[slip, 0]
    np.testing.assert_allclose(spring_stretch_m, -f_x[slip] / K_X, atol=1e-15)  # rounding
    # Held still at the end: the spring holds exactly the last friction limit.
    np.testing.assert_allclose(f_x[-1], -mu * f_y[-1], atol=FORCE_ATOL_N)
    # The pure anchored spring would exceed the cone on the same trajectory.
    pure = compute_contact_forces(position, velocity, params()).force_N[:, 0]
    assert np.abs(pure[:, 0]).max() > 10 * mu * f_y.max()


def test_friction_inside_the_cone_is_the_pure_spring():
    position, velocity = random_trajectory(1)
    # No vertical speed, so no point is unloaded: there the friction model lets the anchor
    # follow a free point, while the pure spring keeps it (see the module docstring).
    velocity[..., 1] = 0.0
    # μ = 3 is the largest allowed: a soft, undamped anchor under a stiff vertical spring
    # keeps every point inside the cone, where the friction law is the pure spring.
    law = dict(K_x_N_per_m=1.0, K_y_N_per_m=1e7, D_x_Ns_per_m=0.0)
    pure = compute_contact_forces(position, velocity, params(**law))
    sticky = compute_contact_forces(position, velocity, params(friction_coefficient=3.0, **law))
    assert sticky.in_contact.any() and not sticky.slipping.any()
    # The loop and the vectorised anchors do the same float operations: bit-identical.
    np.testing.assert_array_equal(sticky.force_N, pure.force_N)
    np.testing.assert_array_equal(sticky.anchor_x_m, pure.anchor_x_m)


def test_shapes_and_per_foot_sum():
    position, velocity = random_trajectory(3, n_frames=69, n_points=8)
    result = compute_contact_forces(position, velocity, params())
    assert result.force_N.shape == (69, 8, 2)
    assert result.in_contact.shape == result.anchor_x_m.shape == (69, 8)
    assert result.in_contact.dtype == bool
    per_foot = result.force_per_foot_N()
    assert per_foot.shape == (69, 2, 2)
    # Sums of four O(1e3) N terms: rounding below 1e-9 N.
    np.testing.assert_allclose(per_foot[:, 0], result.force_N[:, :4].sum(axis=1), atol=1e-9)
    np.testing.assert_allclose(per_foot[:, 1], result.force_N[:, 4:].sum(axis=1), atol=1e-9)
    with pytest.raises(InputError, match="points_per_foot"):
        result.force_per_foot_N(3)


def test_basis_reproduces_the_forces():
    position, velocity = random_trajectory(4)
    ground = 1e-3
    p = params(clamp_adhesion=False, ground_height_m=ground)
    raw = compute_contact_forces(position, velocity, p)
    basis = contact_force_basis(position, velocity, ground)
    # Matrix products may sum in another order than the law: rounding only.
    np.testing.assert_allclose(basis.force_N(p), raw.force_N, atol=FORCE_ATOL_N)
    np.testing.assert_allclose(basis.x_regressor @ [K_X, D_X], raw.force_N[..., 0], atol=1e-9)
    # With the unloaded points switched off, the basis gives the clamped law of these K, D.
    clamped_params = params(ground_height_m=ground)
    clamped = compute_contact_forces(position, velocity, clamped_params)
    assert clamped.unloaded.any()
    active = clamped.in_contact & ~clamped.unloaded
    masked = contact_force_basis(position, velocity, ground, active=active)
    np.testing.assert_allclose(masked.force_N(clamped_params), clamped.force_N, atol=1e-9)


def test_point_mass_settles_at_weight_over_stiffness():
    mass_kg, g = 60.0, 9.81
    p = params(D_y_Ns_per_m=2000.0)  # damping ratio ≈ 0.58
    state = ContactState.initial(1)
    y, vy, dt = 0.0, 0.0, 1e-4
    for _ in range(30_000):  # 3 s
        force = step_contact_forces([[0.0, y]], [[0.0, vy]], p, state)
        vy += dt * (force[0, 1] / mass_kg - g)  # semi-implicit Euler
        y += dt * vy
    # The transient decays as exp(−D·t / 2m) = e^−50 after 3 s, and the fixed point of
    # semi-implicit Euler is the exact static equilibrium: only rounding remains.
    assert -y == pytest.approx(mass_kg * g / K_Y, abs=1e-12)
    assert abs(vy) < 1e-9


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("K_x_N_per_m", 0.0),
        ("K_y_N_per_m", -1.0),
        ("K_y_N_per_m", math.nan),
        ("D_x_Ns_per_m", -1e-3),
        ("D_y_Ns_per_m", math.nan),
        ("ground_height_m", math.inf),
        ("friction_coefficient", -0.1),
        ("friction_coefficient", math.nan),
        ("clamp_adhesion", "yes"),
    ],
)
def test_invalid_params_raise_naming_the_field(field, value):
    with pytest.raises(InputError, match=field):
        params(**{field: value})


#: Every field × {0, negative, NaN, inf, a bool, a string}: the values the law accepts.
#: Damping may be 0 (undamped: the Winter fit's D_y is 0); the ground is any height near
#: the lab origin, 0 and −1 m included; clamp_adhesion is a bool and only a bool.
_BAD_KINDS = {"zero": 0.0, "negative": -1.0, "nan": math.nan, "inf": math.inf}
_BAD_KINDS.update({"bool": True, "string": "abc"})
_VALID = {
    ("D_x_Ns_per_m", "zero"),
    ("D_y_Ns_per_m", "zero"),
    ("ground_height_m", "zero"),
    ("ground_height_m", "negative"),
    ("clamp_adhesion", "bool"),
}
_FIELDS = (
    "K_x_N_per_m",
    "K_y_N_per_m",
    "D_x_Ns_per_m",
    "D_y_Ns_per_m",
    "ground_height_m",
    "friction_coefficient",
    "clamp_adhesion",
    "vertical_exponent",
    "reference_depth_m",
)


def test_every_field_is_covered():
    import dataclasses

    assert {f.name for f in dataclasses.fields(ContactParams)} == set(_FIELDS)


@pytest.mark.parametrize("kind", list(_BAD_KINDS))
@pytest.mark.parametrize("field", _FIELDS)
def test_every_field_against_impossible_values(field, kind):
    value = _BAD_KINDS[kind]
    if (field, kind) in _VALID:
        p = params(**{field: value})
        assert getattr(p, field) == value and type(getattr(p, field)) is type(value)
        return
    with pytest.raises(InputError, match=field) as raised:
        params(**{field: value})
    assert repr(value) in str(raised.value)


@pytest.mark.parametrize(
    ("field", "low", "high", "reason"),
    [
        ("K_x_N_per_m", 1.0, 1e7, "0.1 mm"),
        ("K_y_N_per_m", 1e2, 1e7, "leg's length"),
        ("D_x_Ns_per_m", 0.0, 1e5, "overdamps"),
        ("D_y_Ns_per_m", 0.0, 1e5, "overdamps"),
        ("ground_height_m", -10.0, 10.0, "unit mistake"),
        ("friction_coefficient", 0.01, 3.0, "wet ice"),
        ("reference_depth_m", 1e-4, 0.1, "depth a sole reaches"),
    ],
)
def test_ranges_are_inclusive_and_give_the_physical_reason(field, low, high, reason):
    assert getattr(params(**{field: low}), field) == low
    assert getattr(params(**{field: high}), field) == high
    for value in (low - abs(low) * 1e-3 - 1e-6, high * 1.001, 1e12 if high > 0 else -1e12):
        with pytest.raises(InputError, match=field) as raised:
            params(**{field: value})
        assert reason in str(raised.value) and f"{high:g}" in str(raised.value)


def test_values_the_project_uses_are_valid():
    """The fitted Winter contact (docs/inverse.md), the nominal contact of the forward
    simulation (docs/forward.md) and the extremes the tests and the fit's bounds use."""
    params(K_x_N_per_m=23.0, K_y_N_per_m=18_300.0, D_x_Ns_per_m=171.0, D_y_Ns_per_m=0.0)
    params(K_x_N_per_m=5e4, K_y_N_per_m=5e4, D_x_Ns_per_m=100.0, D_y_Ns_per_m=100.0)
    params(K_x_N_per_m=5e6, K_y_N_per_m=5e6, D_x_Ns_per_m=0.0, D_y_Ns_per_m=0.0)
    params(K_x_N_per_m=1.0, D_x_Ns_per_m=1e5, friction_coefficient=0.02)
    params(K_x_N_per_m=1e7, friction_coefficient=3.0, vertical_exponent=0.6)
    params(ground_height_m=-0.035, reference_depth_m=0.037)


def test_zero_dampers_are_valid():
    p = params(D_x_Ns_per_m=0, D_y_Ns_per_m=0)
    assert p.D_x_Ns_per_m == 0.0 and isinstance(p.D_x_Ns_per_m, float)


def test_invalid_arrays_raise():
    position, velocity = random_trajectory(5)
    with pytest.raises(InputError, match="velocity_m_s"):
        compute_contact_forces(position, velocity[:-1], params())
    with pytest.raises(InputError, match="position_m"):
        compute_contact_forces(position[..., :1], velocity, params())
    with pytest.raises(InputError, match="active"):
        contact_force_basis(position, velocity, active=np.ones((2, 2), bool))
    with pytest.raises(InputError, match="rows"):
        step_contact_forces(position[0], velocity[0], params(), ContactState.initial(3))


def _seed(seed: int) -> np.random.Generator:
    """Seed Pinocchio's generator (pin.Inertia.Random, the random sample models) and
    numpy's legacy one, and return a numpy generator of the same seed."""
    pin.seed(seed)
    np.random.seed(seed)  # noqa: NPY002 - the legacy global generator, for any code using it
    return np.random.default_rng(seed)


#: Seeded random states per identity, as Pinocchio's own unit tests loop over many.
N_STATES = 20


def planar_chain_with_points(seed: int = 6) -> tuple[pin.Model, list[int]]:
    """Planar root (x, y, θ) + 3 revolute links about z, two point frames per link."""
    model = pin.Model()
    rng = _seed(seed)
    parent = model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    frame_ids = []
    for k in range(3):
        placement = pin.SE3(np.eye(3), np.array([0.0, -0.4, 0.0]))
        joint = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint_{k}")
        model.appendBodyToJoint(joint, pin.Inertia.Random(), pin.SE3.Identity())
        for m in range(2):
            offset = pin.SE3(np.eye(3), rng.uniform(-0.2, 0.2, 3))
            frame = pin.Frame(f"point_{k}_{m}", joint, offset, pin.FrameType.OP_FRAME)
            frame_ids.append(model.addFrame(frame))
        parent = joint
    return model, frame_ids


def humanoid_with_points(seed: int = 7) -> tuple[pin.Model, list[int]]:
    rng = _seed(seed)
    model = pin.buildSampleModelHumanoidRandom()
    frame_ids = []
    for joint in (3, 3, 9, 15, 20):  # two points on one joint exercise the per-joint sum
        offset = pin.SE3(np.eye(3), rng.uniform(-0.1, 0.1, 3))
        frame = pin.Frame(f"point_{len(frame_ids)}", joint, offset, pin.FrameType.OP_FRAME)
        frame_ids.append(model.addFrame(frame))
    return model, frame_ids


@pytest.mark.parametrize("seed", range(N_STATES))
@pytest.mark.parametrize("build", [planar_chain_with_points, humanoid_with_points])
def test_joint_forces_match_jacobian_transpose(build, seed):
    """τ(fext) = τ(0) − Σ Jᵀf over 20 seeded random models, states and forces."""
    model, frame_ids = build(seed)
    data = model.createData()
    rng = np.random.default_rng(1000 + seed)
    q = pin.integrate(model, pin.neutral(model), rng.normal(size=model.nv))
    v, a = rng.normal(size=model.nv), rng.normal(size=model.nv)
    force = rng.normal(0.0, 300.0, (len(frame_ids), 3))
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    position = np.array([data.oMf[f].translation for f in frame_ids])
    fext = point_forces_to_joint_forces(model, data, frame_ids, position, force)
    assert len(fext) == model.njoints
    tau_with = pin.rnea(model, data, q, v, a, fext).copy()
    tau_free = pin.rnea(model, data, q, v, a).copy()
    pin.computeJointJacobians(model, data, q)
    jacobian_t_f = sum(
        pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3].T @ f
        for fid, f in zip(frame_ids, force, strict=True)
    )
    # 1e-9: O(1e2) N forces times O(1) m arms through a handful of products; the two
    # routes differ by rounding only.
    np.testing.assert_allclose(tau_with, tau_free - jacobian_t_f, atol=1e-9)


def test_joint_forces_reject_bad_frame_ids():
    model, frame_ids = planar_chain_with_points()
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    with pytest.raises(InputError, match="frame_ids"):
        point_forces_to_joint_forces(
            model, data, [model.nframes], np.zeros((1, 3)), np.zeros((1, 3))
        )
    with pytest.raises(InputError, match="frame_ids"):
        point_forces_to_joint_forces(
            model, data, frame_ids[:1], np.zeros((2, 3)), np.zeros((2, 3))
        )


# ---- Power-law vertical spring (vertical_exponent ≠ 1) ----

EXPONENT = 0.6  # the value that fits Winter's stride best (docs/inverse.md)


def test_power_law_force_at_depth_at_rest():
    """At rest a point at depth δ feels K_y·δ₀·(δ/δ₀)ⁿ; at δ = δ₀ that is K_y·δ₀ whatever
    n (δ₀ only scales K_y). One pow and two products: relative rounding ~1e-15, 1e-12."""
    depth_0 = 0.012
    depths = np.array([1e-5, 3e-4, 0.004, depth_0, 0.03])
    ground = 0.002
    position, velocity = single_point(np.zeros(5), ground - depths, np.zeros(5), np.zeros(5))
    p = params(vertical_exponent=EXPONENT, reference_depth_m=depth_0, ground_height_m=ground)
    f_y = compute_contact_forces(position, velocity, p).force_N[:, 0, 1]
    np.testing.assert_allclose(f_y, K_Y * depth_0 * (depths / depth_0) ** EXPONENT, rtol=1e-12)
    # The depths are differences y_g − y of O(1e-3) m: an ulp of y_g shifts them by ~4e-19 m.
    assert f_y[3] == pytest.approx(K_Y * depth_0, rel=1e-12)
    # Softening: above the linear law shallower than δ₀, below it deeper.
    linear = K_Y * depths
    assert np.all(f_y[:3] > linear[:3]) and f_y[4] < linear[4]


def test_power_law_damper_and_ground_are_unchanged():
    """The damper term −D_y·ẏ and the contact test y < y_g do not depend on n."""
    position, velocity = random_trajectory(11)
    p = params(vertical_exponent=EXPONENT, clamp_adhesion=False, ground_height_m=1e-3)
    still = velocity.copy()
    still[..., 1] = 0.0
    moving = compute_contact_forces(position, velocity, p)
    resting = compute_contact_forces(position, still, p)
    in_contact = moving.in_contact
    assert np.array_equal(in_contact, position[..., 1] < 1e-3)
    # A subtraction of O(1e3) N values: rounding far below 1e-9 N.
    np.testing.assert_allclose(
        moving.force_N[..., 1] - resting.force_N[..., 1],
        np.where(in_contact, -D_Y * velocity[..., 1], 0.0),
        atol=FORCE_ATOL_N,
    )


@pytest.mark.parametrize("friction", [None, 0.6])
@pytest.mark.parametrize("clamp", [True, False])
def test_exponent_one_is_the_linear_law_bit_for_bit(friction, clamp):
    """n = 1 takes the paper's arithmetic: any reference depth, identical floats."""
    position, velocity = random_trajectory(12)
    linear = params(friction_coefficient=friction, clamp_adhesion=clamp, ground_height_m=1e-3)
    explicit = params(
        friction_coefficient=friction,
        clamp_adhesion=clamp,
        ground_height_m=1e-3,
        vertical_exponent=1.0,
        reference_depth_m=0.037,
    )
    a = compute_contact_forces(position, velocity, linear)
    b = compute_contact_forces(position, velocity, explicit)
    np.testing.assert_array_equal(a.force_N, b.force_N)
    np.testing.assert_array_equal(a.anchor_x_m, b.anchor_x_m)
    basis = contact_force_basis(position, velocity, 1e-3)
    other = contact_force_basis(position, velocity, 1e-3, vertical_exponent=1, reference_depth_m=2)
    np.testing.assert_array_equal(basis.y_regressor, other.y_regressor)


def test_power_law_basis_reproduces_the_forces():
    """K_y's regressor becomes δ₀·(δ/δ₀)ⁿ: the basis gives the raw law, and with the
    unloaded points masked the clamped law, of the same K, D and n (matrix products sum
    in another order than the law: rounding of O(1e3) N, 1e-9 N)."""
    position, velocity = random_trajectory(4)
    ground, depth_0 = 1e-3, 0.02
    law = dict(vertical_exponent=EXPONENT, reference_depth_m=depth_0, ground_height_m=ground)
    raw = compute_contact_forces(position, velocity, params(clamp_adhesion=False, **law))
    basis = contact_force_basis(
        position, velocity, ground, vertical_exponent=EXPONENT, reference_depth_m=depth_0
    )
    np.testing.assert_allclose(basis.force_N(params(**law)), raw.force_N, atol=FORCE_ATOL_N)
    depth = np.maximum(ground - position[..., 1], 0.0)
    np.testing.assert_allclose(
        basis.y_regressor[..., 0],
        np.where(raw.in_contact, depth_0 * (depth / depth_0) ** EXPONENT, 0.0),
        rtol=1e-13,  # one pow and two products per entry
    )
    clamped = compute_contact_forces(position, velocity, params(**law))
    assert clamped.unloaded.any()
    masked = contact_force_basis(
        position,
        velocity,
        ground,
        active=clamped.in_contact & ~clamped.unloaded,
        vertical_exponent=EXPONENT,
        reference_depth_m=depth_0,
    )
    np.testing.assert_allclose(masked.force_N(params(**law)), clamped.force_N, atol=1e-9)


def test_power_law_point_mass_settles_at_its_static_depth():
    """A mass m at rest on one point sinks to δ with K_y·δ₀·(δ/δ₀)ⁿ = m·g, i.e.
    δ = δ₀·(m·g / (K_y·δ₀))^(1/n). Transient decays as e^(−D·t/2m) = e^−50 in 3 s and
    semi-implicit Euler's fixed point is the exact equilibrium: rounding only."""
    mass_kg, g, depth_0 = 60.0, 9.81, 0.01
    p = params(D_y_Ns_per_m=2000.0, vertical_exponent=EXPONENT, reference_depth_m=depth_0)
    state = ContactState.initial(1)
    y, vy, dt = 0.0, 0.0, 1e-4
    for _ in range(30_000):
        force = step_contact_forces([[0.0, y]], [[0.0, vy]], p, state)
        vy += dt * (force[0, 1] / mass_kg - g)
        y += dt * vy
    expected = depth_0 * (mass_kg * g / (K_Y * depth_0)) ** (1.0 / EXPONENT)
    assert -y == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("vertical_exponent", 0.0),
        ("vertical_exponent", -0.5),
        ("vertical_exponent", 3.5),
        ("vertical_exponent", math.nan),
        ("reference_depth_m", 0.0),
        ("reference_depth_m", -0.01),
        ("reference_depth_m", math.inf),
    ],
)
def test_invalid_vertical_law_raises_naming_the_field(field, value):
    with pytest.raises(InputError, match=field):
        params(**{field: value})
    if field == "vertical_exponent":
        position, velocity = random_trajectory(5)
        with pytest.raises(InputError, match=field):
            contact_force_basis(position, velocity, vertical_exponent=value)


def test_vertical_exponent_bounds_are_valid():
    assert params(vertical_exponent=3).vertical_exponent == 3.0
    assert isinstance(params(vertical_exponent=1).vertical_exponent, float)


@pytest.mark.parametrize("clamp", [True, False])
@pytest.mark.parametrize("exponent", [1.0, 0.6])
def test_friction_law_matches_a_frame_by_frame_reference(clamp, exponent):
    # An independent, vectorised-over-points statement of the module docstring's friction
    # rules, one frame at a time: the point-by-point loop must give the same anchors,
    # forces and slip flags, bit for bit (same IEEE operations, same order).
    position, velocity = random_trajectory(3)
    p = params(
        friction_coefficient=0.3,
        clamp_adhesion=clamp,
        ground_height_m=1e-3,
        vertical_exponent=exponent,
    )
    result = compute_contact_forces(position, velocity, p)
    x, vx = position[..., 0], velocity[..., 0]
    f_y = result.force_N[..., 1]
    assert result.in_contact[0].any()  # a contact already running at the first frame
    assert result.slipping.any() and (result.in_contact & ~result.slipping).any()
    held = np.zeros(x.shape[1])
    previous = np.zeros(x.shape[1], dtype=bool)
    for i in range(x.shape[0]):
        touching = result.in_contact[i]
        held = np.where(touching & ~previous, x[i], np.where(touching, held, 0.0))
        trial = -p.K_x_N_per_m * (x[i] - held) - p.D_x_Ns_per_m * vx[i]
        limit = p.friction_coefficient * np.maximum(f_y[i], 0.0)
        slip = touching & (np.abs(trial) > limit)
        limited = np.copysign(limit, trial)
        held = np.where(slip, x[i] + limited / p.K_x_N_per_m, held)
        np.testing.assert_array_equal(result.slipping[i], slip)
        np.testing.assert_array_equal(result.anchor_x_m[i], held)
        expected = np.where(slip, limited, np.where(touching, trial, 0.0))
        np.testing.assert_array_equal(result.force_N[i, :, 0], expected)
        previous = touching


@pytest.mark.parametrize("exponent", [1.0, 0.6])
@pytest.mark.parametrize("friction", [None, 0.6])
@pytest.mark.parametrize("clamp", [True, False])
def test_compiled_law_is_the_reference_bit_for_bit(exponent, friction, clamp):
    """The trajectory and the step forms of the compiled statement against the independent
    restatement (vectorised NumPy, plain Python step): every force, anchor and flag equal to
    the last bit (the same IEEE operations in the same order, libm's pow on both sides)."""
    position, velocity = random_trajectory(9)
    p = params(
        friction_coefficient=friction,
        clamp_adhesion=clamp,
        ground_height_m=1e-3,
        vertical_exponent=exponent,
    )
    compiled = compute_contact_forces(position, velocity, p)
    reference = reference_contact_forces(position, velocity, p)
    for field in ("force_N", "in_contact", "anchor_x_m", "unloaded", "slipping"):
        np.testing.assert_array_equal(getattr(compiled, field), getattr(reference, field))
    assert compiled.in_contact.any() and (~compiled.in_contact).any()
    assert compiled.unloaded.any() and (friction is None) != compiled.slipping.any()
    state = ContactState.initial(position.shape[1])
    anchors, touching = np.zeros(position.shape[1]), np.zeros(position.shape[1], bool)
    for k in range(position.shape[0]):
        points = np.concatenate([position[k], velocity[k]], axis=1).tolist()
        expected = reference_step(points, anchors, touching, p)
        np.testing.assert_array_equal(
            step_contact_forces(position[k], velocity[k], p, state), expected
        )
        np.testing.assert_array_equal(state.anchor_x_m, anchors)
        np.testing.assert_array_equal(state.in_contact, touching)


def test_params_round_trip_through_their_file_form():
    """to_dict writes the "params" keys of the tune files in their order (clamp_adhesion
    only when it is not the default), and from_dict reads back the same constants."""
    for p in (
        params(),
        params(friction_coefficient=0.25, vertical_exponent=0.6, reference_depth_m=0.02),
        params(clamp_adhesion=False, ground_height_m=-0.01),
    ):
        written = p.to_dict()
        assert list(written)[:8] == [
            "K_x_N_per_m",
            "K_y_N_per_m",
            "D_x_Ns_per_m",
            "D_y_Ns_per_m",
            "ground_height_m",
            "friction_coefficient",
            "vertical_exponent",
            "reference_depth_m",
        ]
        assert ("clamp_adhesion" in written) == (not p.clamp_adhesion)
        assert ContactParams.from_dict(written) == p
    # Files written before the power law and friction read as the paper's linear law.
    old = {"K_x_N_per_m": K_X, "K_y_N_per_m": K_Y, "D_x_Ns_per_m": D_X, "D_y_Ns_per_m": D_Y}
    assert ContactParams.from_dict(old) == params()


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        (
            {"K_y_N_per_M": 1.0},
            "tune.json: unknown key 'K_y_N_per_M'; did you mean 'K_y_N_per_m'?",
        ),
        ({"sole_0_offset_x_m": 0.0}, "unknown key 'sole_0_offset_x_m'"),
        ({"K_y_N_per_m": True}, "tune.json: K_y_N_per_m must be a number, got True"),
        ({"D_y_Ns_per_m": -5.0}, "tune.json: D_y_Ns_per_m must be between 0 and"),
        ({"friction_coefficient": "0.3"}, "friction_coefficient must be a number"),
        ({"clamp_adhesion": 1}, "clamp_adhesion must be True or False"),
    ],
)
def test_params_from_a_bad_mapping_name_the_key(changes, words):
    mapping = {**params().to_dict(), **changes}
    with pytest.raises(InputError) as error:
        ContactParams.from_dict(mapping, source="tune.json")
    assert words in str(error.value)
    with pytest.raises(InputError, match="lacks K_x_N_per_m"):
        ContactParams.from_dict({"K_y_N_per_m": K_Y}, source="tune.json")
    with pytest.raises(InputError, match="must be a mapping"):
        ContactParams.from_dict([1.0, 2.0])
    # Keys the caller reads itself are allowed, and listed among the valid ones.
    extra = {**params().to_dict(), "sole_0_offset_x_m": 0.0}
    assert ContactParams.from_dict(extra, extra_keys=["sole_0_offset_x_m"]) == params()
