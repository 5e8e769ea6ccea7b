"""Forward dynamics of the body with soft ground contact, and fixed-step simulation.

The equations of motion M(q)·a + b(q, v) = τ + Σ Jᵀf are solved for ``a`` by Pinocchio's
articulated-body algorithm (``pin.aba``; Featherstone, *Rigid Body Dynamics Algorithms*,
2008, ch. 7). The contact forces f are the spring-dampers of
[`law`][humanbody.contact.law]
(eqs. 1–2 of the paper) at the sole points; the joint torques τ are the sum of passive
joint springs and prescribed actuation. The floating root (planar or free-flyer) is never
actuated: drives act on named one-DoF (revolute) joints only.

Contact geometry. The contact law is planar: it reads each point's world x and y and
returns forces along world X and Y. In the planar model that is the whole story. For the
free-flyer and fixed bases the same law is applied in the world XY plane: a point's z is
ignored and the ground pushes along Y and pulls along X only (no force along Z).

The hot loop. One step with contact costs one ``pin.forwardKinematics``, one call of the
compiled contact law and one ``pin.aba``; the springs are plain Python scalars, because
from Python the cost of a step is the number of calls into C++ and numpy, not the
arithmetic (``docs/performance.md``). The 8 point positions and velocities come from the
two foot joints' placements ``data.oMi[j]`` and local spatial velocities ``data.v[j]``,
read through numpy views of Pinocchio's own memory, and the points' fixed offsets in the
joint frame; the 4 point forces of a foot are summed into one joint-local wrench (a
``pin.Force`` in ``fext``, written in place). With the rows R₀, R₁ of the joint rotation R
and the offsets pᵢ (joint frame), a world force (fₓ, f_y, 0) at each point gives the
local wrench

    F = (Σ fₓᵢ)·R₀ + (Σ f_yᵢ)·R₁,        τ = (Σ fₓᵢ·pᵢ) × R₀ + (Σ f_yᵢ·pᵢ) × R₁,

which is Rᵀf and Σ pᵢ × Rᵀfᵢ written out (``point_forces_to_joint_forces`` computes the
same from world positions, and ``tests/test_forward.py`` checks the two agree). A body that
moves in the world XY plane (planar root, revolute joints about Z, points at z = 0 of their
joints) takes a planar path with the same arithmetic less its exact zeros: the law and the
kinematics in one pass, a point above the ground costing one height, compiled
(`humanbody.dynamics._kernels`; ``tests/test_kernels.py`` checks it against
[`step_contact_forces`][humanbody.contact.law.step_contact_forces] and ``tests/test_forward.py``
checks the path against the straightforward per-frame one). ABA runs in Pinocchio's WORLD
convention, which gives the same accelerations to rounding and is ≈ 0.3 µs faster per call. Many
rollouts at once: [`simulate_batch`][humanbody.dynamics.batch.simulate_batch].

Integrators (fixed step h, on the configuration manifold with ``pin.integrate``):

* ``"semi-implicit-euler"`` (symplectic Euler): v ← v + a(q, v)·h, then q ← q ⊕ v·h, as in
  Pinocchio's ``examples/simulation-contact-dynamics.py``. First order, energy stays
  bounded on conservative problems.
* ``"rk4"``: classical Runge–Kutta in the Munthe-Kaas form (Munthe-Kaas, "High order
  Runge–Kutta methods on manifolds", *Appl. Numer. Math.* 29, 1999): every stage
  configuration is qᵢ = q ⊕ θᵢ, and the stage slope of θ is dexp⁻¹ of the stage velocity,
  ``pin.dDifference(model, q, qᵢ, ARG1) @ vᵢ``. Without that correction the planar
  root's rotation and translation would not commute and the method would drop to second
  order. Fourth order on smooth problems.

Actuation is evaluated at each stage's own time and state: t for semi-implicit Euler;
t, t + h/2, t + h/2, t + h for RK4, whose last stage therefore already sees a
[`StepTorque`][humanbody.dynamics.forward.StepTorque] switch that falls on the next step boundary
(an O(h) velocity offset of h·Δτ/(6·I) per switch, as for any discontinuity inside a step).

Contact anchors are state (the touchdown x₀ of each point). Both integrators update them
once per step, when the dynamics are evaluated at the step's start (q, v): RK4 evaluates
its three later stages on copies of the contact state, so a trial stage below the ground
never creates or moves an anchor.

Divergence. After each step the velocity is checked: a non-finite value, or a Euclidean
norm of v above [`DIVERGENCE_SPEED`][humanbody.dynamics.forward.DIVERGENCE_SPEED] (m/s and rad/s
together), raises [`SimulationError`][humanbody.exceptions.SimulationError] naming the time, the
offending coordinate and a step size that would likely be stable; a simulation never returns NaN.
"""

from __future__ import annotations

import bisect
import itertools
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import scipy.linalg

from .._validate import finite_array, finite_float, nonnegative_float, one_of, positive_float
from ..contact.law import ContactParams, ContactState, _make_step_law
from ..exceptions import InputError, SimulationError
from ..model.load import BodyModel
from . import _kernels

__all__ = [
    "DIVERGENCE_SPEED",
    "INTEGRATORS",
    "Actuation",
    "ConstantTorque",
    "JointDrive",
    "PDTorque",
    "PassiveJoint",
    "SimulationResult",
    "StepTorque",
    "compute_contact_fext",
    "forward_dynamics",
    "joint_signal",
    "planar_root_pitch",
    "simulate",
]

INTEGRATORS = ("semi-implicit-euler", "rk4")
#: Bound on the Euclidean norm of v [m/s and rad/s mixed] beyond which a simulation is
#: declared diverged: no human segment moves at 1 km/s or spins at 1000 rad/s.
DIVERGENCE_SPEED = 1.0e3

#: A joint torque [N·m] as a function of time [s], configuration and velocity.
Actuation = Callable[[float, np.ndarray, np.ndarray], float]


@dataclass(frozen=True)
class PassiveJoint:
    """A linear torsional spring-damper at a joint: τ = −k·(θ − θ₀) − d·θ̇.

    Attributes:
        stiffness_Nm_per_rad: Stiffness k in [N·m/rad], >= 0.
        damping_Nms_per_rad: Damping d in [N·m·s/rad], >= 0.
        rest_angle_rad: Rest angle θ₀ in [rad].
    """

    stiffness_Nm_per_rad: float
    damping_Nms_per_rad: float = 0.0
    rest_angle_rad: float = 0.0

    def __post_init__(self) -> None:
        checked = {
            "stiffness_Nm_per_rad": nonnegative_float(
                "stiffness_Nm_per_rad", self.stiffness_Nm_per_rad, "N·m/rad"
            ),
            "damping_Nms_per_rad": nonnegative_float(
                "damping_Nms_per_rad", self.damping_Nms_per_rad, "N·m·s/rad"
            ),
            "rest_angle_rad": finite_float("rest_angle_rad", self.rest_angle_rad),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def torque_Nm(self, angle_rad: float, rate_rad_s: float) -> float:
        """The spring-damper torque [N·m] at a joint angle [rad] and rate [rad/s]."""
        return (
            -self.stiffness_Nm_per_rad * (angle_rad - self.rest_angle_rad)
            - self.damping_Nms_per_rad * rate_rad_s
        )


@dataclass(frozen=True)
class ConstantTorque:
    """A constant joint torque.

    Attributes:
        value_Nm: The torque in [N·m].
    """

    value_Nm: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "value_Nm", finite_float("value_Nm", self.value_Nm))

    def __call__(self, t_s: float, q: np.ndarray, v: np.ndarray) -> float:
        return self.value_Nm


@dataclass(frozen=True)
class StepTorque:
    """A piecewise-constant joint torque: ``levels_Nm[i]`` on [tᵢ, tᵢ₊₁).

    Zero before ``times_s[0]``; the last level holds after the last time.

    Attributes:
        times_s: Strictly increasing switching times in [s].
        levels_Nm: Torque from each switching time on in [N·m], one per time.
    """

    times_s: tuple[float, ...]
    levels_Nm: tuple[float, ...]

    def __post_init__(self) -> None:
        times = finite_array("times_s", self.times_s, (None,))
        levels = finite_array("levels_Nm", self.levels_Nm, (None,))
        if times.size == 0:
            raise InputError("times_s must hold at least one switching time, got none")
        if levels.shape != times.shape:
            raise InputError(
                f"levels_Nm must have one level per time ({times.size}), got {levels.size}"
            )
        if np.any(np.diff(times) <= 0.0):
            raise InputError(f"times_s must be strictly increasing, got {times.tolist()}")
        object.__setattr__(self, "times_s", tuple(times.tolist()))
        object.__setattr__(self, "levels_Nm", tuple(levels.tolist()))

    def __call__(self, t_s: float, q: np.ndarray, v: np.ndarray) -> float:
        i = bisect.bisect_right(self.times_s, t_s) - 1
        return self.levels_Nm[i] if i >= 0 else 0.0


def planar_root_pitch(q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """Pitch θ [rad] of the planar root (pelvis/trunk, CCW about +Z) and its rate [rad/s].

    For the planar base, q = [x, y, cos θ, sin θ, …] and v = [vx, vy, ω, …].
    """
    return math.atan2(q[3], q[2]), float(v[2])


def joint_signal(body_model: BodyModel, joint_name: str) -> Callable:
    """The (angle [rad], rate [rad/s]) of a one-DoF joint as a function of (q, v)."""
    iq, iv = _one_dof_indices(body_model, joint_name, "joint_name")

    def signal(q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
        return float(q[iq]), float(v[iv])

    return signal


@dataclass(frozen=True)
class PDTorque:
    """A PD controller on any scalar function of the state.

    τ = sign·(−k_p·(s − s*) − k_d·ṡ), with (s, ṡ) = ``signal(q, v)``. With ``sign = +1`` and
    ``signal`` = the joint's own angle this is a
    [`PassiveJoint`][humanbody.dynamics.forward.PassiveJoint]. A stance-hip PD on trunk pitch uses
    ``signal=planar_root_pitch`` and ``sign=-1``: the hip torque acts on the thigh, its reaction −τ
    on the pelvis.

    Attributes:
        stiffness_Nm_per_rad: Proportional gain k_p in [N·m/rad], >= 0.
        damping_Nms_per_rad: Derivative gain k_d in [N·m·s/rad], >= 0.
        target_rad: Set point s* in [rad].
        signal: ``(q, v) -> (s [rad], ṡ [rad/s])``.
        sign: +1 or −1, see above.
    """

    stiffness_Nm_per_rad: float
    damping_Nms_per_rad: float
    target_rad: float
    signal: Callable[[np.ndarray, np.ndarray], tuple[float, float]]
    sign: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "stiffness_Nm_per_rad",
            nonnegative_float("stiffness_Nm_per_rad", self.stiffness_Nm_per_rad, "N·m/rad"),
        )
        object.__setattr__(
            self,
            "damping_Nms_per_rad",
            nonnegative_float("damping_Nms_per_rad", self.damping_Nms_per_rad, "N·m·s/rad"),
        )
        object.__setattr__(self, "target_rad", finite_float("target_rad", self.target_rad))
        if not callable(self.signal):
            raise InputError(f"signal must be a callable (q, v) -> (s, ṡ), got {self.signal!r}")
        if self.sign not in (1, -1):
            raise InputError(f"sign must be +1 or -1, got {self.sign!r}")
        object.__setattr__(self, "sign", float(self.sign))

    def __call__(self, t_s: float, q: np.ndarray, v: np.ndarray) -> float:
        value, rate = self.signal(q, v)
        return self.sign * (
            -self.stiffness_Nm_per_rad * (value - self.target_rad)
            - self.damping_Nms_per_rad * rate
        )


@dataclass(frozen=True)
class JointDrive:
    """What drives one joint: a passive spring-damper and/or an actuation, torques summed.

    Attributes:
        passive: Spring-damper, or ``None``.
        actuation: ``f(t_s, q, v) -> torque [N·m]``
            ([`StepTorque`][humanbody.dynamics.forward.StepTorque],
            [`ConstantTorque`][humanbody.dynamics.forward.ConstantTorque],
            [`PDTorque`][humanbody.dynamics.forward.PDTorque] or any callable), or ``None``.
    """

    passive: PassiveJoint | None = None
    actuation: Actuation | None = None

    def __post_init__(self) -> None:
        if self.passive is not None and not isinstance(self.passive, PassiveJoint):
            raise InputError(f"passive must be a PassiveJoint or None, got {self.passive!r}")
        if self.actuation is not None and not callable(self.actuation):
            raise InputError(
                f"actuation must be a callable f(t_s, q, v) -> torque or None,"
                f" got {self.actuation!r}"
            )


@dataclass(frozen=True)
class SimulationResult:
    """A simulated trajectory, sampled every ``record_every`` steps, with diagnostics.

    Sample k holds the state at ``time_s[k]`` and what the dynamics gave there: ``a`` the
    acceleration, ``tau`` the joint torques (passive + actuation; 0 on the root), and the
    contact forces.

    Attributes:
        time_s: Sample times in [s], shape (n,).
        q: Configurations, shape (n, nq).
        v: Velocities, shape (n, nv) (Pinocchio's; planar root linear part in the pelvis
            frame).
        a: Accelerations, shape (n, nv).
        tau: Joint torques in [N·m], shape (n, nv).
        contact_force_N: World force [F_x, F_y] of the ground on each contact point in [N],
            shape (n, n_points, 2): the sides in ``contact_sides`` order (right then left),
            each heel → toe. Zeros without contact.
        contact_sides: Side names of the point groups, in order.
        steps: Number of integration steps taken.
        wall_s: Wall-clock time of the integration loop in [s].
        integrator: Name of the integrator.
        dt_s: Step size in [s].
    """

    time_s: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    contact_force_N: np.ndarray
    contact_sides: tuple[str, ...]
    steps: int
    wall_s: float
    integrator: str
    dt_s: float

    def __post_init__(self) -> None:
        n = self.time_s.shape[0]
        nv = self.v.shape[1]
        shapes_ok = (
            self.time_s.ndim == 1
            and self.q.shape[0] == n
            and self.v.shape == (n, nv)
            and self.a.shape == (n, nv)
            and self.tau.shape == (n, nv)
            and self.contact_force_N.ndim == 3
            and self.contact_force_N.shape[0] == n
            and self.contact_force_N.shape[2] == 2
        )
        if not shapes_ok:
            raise InputError(
                f"SimulationResult arrays disagree in shape: time_s {self.time_s.shape},"
                f" q {self.q.shape}, v {self.v.shape}, a {self.a.shape},"
                f" tau {self.tau.shape}, contact_force_N {self.contact_force_N.shape}"
            )
        n_points = self.contact_force_N.shape[1]
        if self.contact_sides and n_points % len(self.contact_sides):
            raise InputError(
                f"{n_points} contact points cannot be split among sides {self.contact_sides}"
            )
        for array in (self.time_s, self.q, self.v, self.a, self.tau, self.contact_force_N):
            array.setflags(write=False)

    @property
    def us_per_step(self) -> float:
        """Mean wall-clock time per step in [µs]."""
        return 1e6 * self.wall_s / max(self.steps, 1)

    @property
    def total_contact_force_N(self) -> np.ndarray:
        """Sum over all points of the world ground force [F_x, F_y] in [N], shape (n, 2)."""
        return self.contact_force_N.sum(axis=1)

    def foot_force_N(self, side: str) -> np.ndarray:
        """Sum of one foot's point forces [F_x, F_y] in [N] (world), shape (n, 2)."""
        one_of("side", side, self.contact_sides)
        per_side = self.contact_force_N.shape[1] // len(self.contact_sides)
        start = self.contact_sides.index(side) * per_side
        return self.contact_force_N[:, start : start + per_side].sum(axis=1)


# --- contact geometry and the fast contact path -------------------------------------------


@dataclass(frozen=True)
class _ContactGeometry:
    """Contact points grouped by their parent joint, offsets in that joint's frame."""

    sides: tuple[str, ...]
    frame_ids: tuple[int, ...]
    # (joint id, ((point index, px, py, pz), ...)) per carrying joint.
    joints: tuple[tuple[int, tuple[tuple[int, float, float, float], ...]], ...]

    @property
    def n_points(self) -> int:
        return len(self.frame_ids)


def _contact_geometry(body_model: BodyModel) -> _ContactGeometry:
    model = body_model.model
    sides = tuple(body_model.contact_frame_ids)
    frame_ids = tuple(int(f) for side in sides for f in body_model.contact_frame_ids[side])
    grouped: dict[int, list[tuple[int, float, float, float]]] = {}
    for index, fid in enumerate(frame_ids):
        frame = model.frames[fid]
        px, py, pz = frame.placement.translation.tolist()
        grouped.setdefault(int(frame.parentJoint), []).append((index, px, py, pz))
    joints = tuple((j, tuple(points)) for j, points in grouped.items())
    return _ContactGeometry(sides, frame_ids, joints)


def _moves_in_the_xy_plane(model: pin.Model, geometry: _ContactGeometry) -> bool:
    """Whether every joint keeps its body in the world XY plane, points included.

    True for a planar (or fixed) root with revolute-Z joints whose placements rotate about
    Z only, and contact points at z = 0 of their joint frames: then every ``data.oMi``
    rotation is exactly [[c, −s, 0], [s, c, 0], [0, 0, 1]] and every local velocity has
    zero z-linear and x, y-angular parts, so the planar contact path, which leaves those
    terms out, gives the general one's forces and wrenches up to rounding.
    """
    for jid in range(1, model.njoints):
        if model.joints[jid].shortname() not in ("JointModelPlanar", "JointModelRZ"):
            return False
        rotation = model.jointPlacements[jid].rotation
        if not (rotation[2, 2] == 1.0 and not rotation[:2, 2].any() and not rotation[2, :2].any()):
            return False
    return all(pz == 0.0 for _, points in geometry.joints for _, _, _, pz in points)


def _make_contact_step(
    model: pin.Model, data: pin.Data, geometry: _ContactGeometry, params: ContactParams
):
    """A closure (q, v, state) -> [(F_x, F_y)] per point, and the ``fext`` it fills.

    The closure runs ``pin.forwardKinematics(q, v)``; all else is Python scalars (see the
    module docstring). It holds numpy views of ``data.oMi[j]``'s translation and rotation,
    of ``data.v[j]`` and of its own ``fext[j]``, which Pinocchio writes and reads in place:
    reading one costs a ``tolist`` (≈ 0.1 µs) where fetching ``data.oMi[j]`` anew costs
    ≈ 0.7 µs and ``.homogeneous`` ≈ 0.9 µs more (``docs/performance.md``). A body that
    moves in the XY plane takes the planar path (`_moves_in_the_xy_plane`).
    """
    order = [i for _, points in geometry.joints for i, *_ in points]
    # The fused planar law is the paper's linear spring; a power-law spring takes the
    # general path, whose law is humanbody.contact.law's own.
    linear = params.vertical_exponent == 1.0
    if (
        linear
        and order == list(range(geometry.n_points))
        and _moves_in_the_xy_plane(model, geometry)
    ):
        return _make_planar_contact_step(model, data, geometry, params)
    return _make_spatial_contact_step(model, data, geometry, params)


def _make_planar_contact_step(model, data, geometry, params):
    """The planar contact step: one ``forwardKinematics``, then the compiled law.

    The law of [`step_contact_forces`][humanbody.contact.law.step_contact_forces], fused with the
    feet's
    kinematics and compiled (`humanbody.dynamics._kernels.planar_feet_contact`). The kernel
    reads the feet's placements and twists straight from Pinocchio's ``data.oMi`` and
    ``data.v`` and writes the feet's wrenches straight into ``fext``, through numpy views
    of their memory (`_FootArrays`). The closure returns the point forces, a copy,
    or ``None`` with ``record=False``: only ``fext`` is needed to step.
    """
    forward_kinematics = pin.forwardKinematics
    law = _kernels.planar_feet_contact()
    fext = _zero_fext(model)
    feet = _FootArrays(data, fext, [j for j, _ in geometry.joints])
    placements, twists, wrenches = feet.placements, feet.twists, feet.wrenches
    offsets_m = np.array([(px, py) for _, pts in geometry.joints for _, px, py, _ in pts])
    first_point = np.cumsum([0] + [len(pts) for _, pts in geometry.joints], dtype=np.int64)
    forces_N = np.zeros((geometry.n_points, 2))
    friction = params.friction_coefficient is not None
    constants = (
        params.K_x_N_per_m,
        params.K_y_N_per_m,
        params.D_x_Ns_per_m,
        params.D_y_Ns_per_m,
        params.ground_height_m,
        params.clamp_adhesion,
        friction,
        params.friction_coefficient if friction else 0.0,
    )
    aliased = feet.aliased

    def contact_step(q, v, state, record=True):
        forward_kinematics(model, data, q, v)
        if not aliased:
            feet.read()
        law(
            placements, twists, offsets_m, first_point, state.anchor_x_m, state.in_contact,
            wrenches, forces_N, *constants,
        )  # fmt: skip
        if not aliased:
            feet.write()
        return forces_N.copy() if record else None

    return contact_step, fext


class _FootArrays:
    """The arrays the compiled contact law reads and writes, over Pinocchio's memory.

    ``placements`` (n_feet, 12): row k is foot joint k's ``data.oMi`` (R column-major,
    then the origin); ``twists`` (n_feet, 6): its ``data.v`` (linear, angular);
    ``wrenches`` (n_feet, 6): its ``fext`` entry (linear, angular). Pinocchio keeps
    ``oMi``, ``v`` and a ``StdVec_Force`` in contiguous std::vectors of SE3 (R then t, 96
    bytes), Motion and Force (48 bytes), so when the foot joints' rows are evenly spaced
    one strided numpy view covers them all and the kernel reads and writes Pinocchio's
    memory with no copy. The layout is checked here against Pinocchio's own per-joint
    views; where it does not hold (``aliased`` is False), `read` and `write`
    copy through buffers instead.
    """

    def __init__(self, data: pin.Data, fext: pin.StdVec_Force, joints: list[int]) -> None:
        self._rotations = [data.oMi[j].rotation for j in joints]
        self._translations = [data.oMi[j].translation for j in joints]
        self._twists = [data.v[j].vector for j in joints]
        self._forces = [fext[j].vector for j in joints]
        placements_fit = all(
            r.flags.f_contiguous and _address(t) == _address(r) + r.nbytes
            for r, t in zip(self._rotations, self._translations, strict=True)
        )
        placements = _strided_rows([r.ravel(order="F") for r in self._rotations], 12)
        twists = _strided_rows(self._twists, 6)
        wrenches = _strided_rows(self._forces, 6)
        self.aliased = placements_fit and all(
            rows is not None for rows in (placements, twists, wrenches)
        )
        if self.aliased:
            self.placements, self.twists, self.wrenches = placements, twists, wrenches
        else:
            n = len(joints)
            self.placements, self.twists, self.wrenches = (
                np.zeros((n, 12)), np.zeros((n, 6)), np.zeros((n, 6))
            )  # fmt: skip

    def read(self) -> None:
        """Copy the feet's placements and twists from ``data`` (buffers only)."""
        for k, (r, t, w) in enumerate(
            zip(self._rotations, self._translations, self._twists, strict=True)
        ):
            self.placements[k, :9] = r.ravel(order="F")
            self.placements[k, 9:] = t
            self.twists[k] = w

    def write(self) -> None:
        """Copy the feet's wrenches into ``fext`` (buffers only)."""
        for k, force in enumerate(self._forces):
            force[:] = self.wrenches[k]


def _address(view: np.ndarray) -> int:
    return view.__array_interface__["data"][0]


def _strided_rows(views: list[np.ndarray], width: int) -> np.ndarray | None:
    """One (len(views), width) view whose row k is ``width`` floats from ``views[k]``'s
    first, or None unless every row is contiguous and the rows are evenly spaced."""
    if not all(view.flags.c_contiguous and view.dtype == np.float64 for view in views):
        return None
    steps = {_address(b) - _address(a) for a, b in itertools.pairwise(views)}
    if len(steps) > 1:
        return None
    step = steps.pop() if steps else 0
    item = views[0].itemsize
    return np.lib.stride_tricks.as_strided(views[0], (len(views), width), (step, item))


def _make_spatial_contact_step(model, data, geometry, params):
    """The general (3-D) contact step: any base, points anywhere on their joints."""
    forward_kinematics = pin.forwardKinematics
    law = _make_step_law(params)
    fext = _zero_fext(model)
    feet = []
    order: list[int] = []
    for j, points in geometry.joints:
        placement = data.oMi[j]
        offsets = tuple((px, py, pz) for _, px, py, pz in points)
        span = (len(order), len(order) + len(points))
        views = (placement.translation, placement.rotation, data.v[j].vector, fext[j].vector)
        feet.append((*views, offsets, span))
        order += [i for i, *_ in points]
    # Points are computed joint by joint; the law and the result use the geometry's order.
    permute = None if order == sorted(order) else order

    def contact_step(q, v, state, record=True):
        forward_kinematics(model, data, q, v)
        points = []
        keep = points.append
        rows = []
        for translation, rotation, velocity, _, offsets, _ in feet:
            ox, oy, _ = translation.tolist()
            (r00, r01, r02), (r10, r11, r12), _ = rotation.tolist()
            l0, l1, l2, w0, w1, w2 = velocity.tolist()
            rows.append((r00, r01, r02, r10, r11, r12))
            # World point velocity Rᵢ·(l + ω × p) = Rᵢ·l + (Rᵢ × ω)·p per world row Rᵢ:
            # affine in the offset p, like the position.
            cx = r00 * l0 + r01 * l1 + r02 * l2
            cy = r10 * l0 + r11 * l1 + r12 * l2
            gx0, gx1, gx2 = r01 * w2 - r02 * w1, r02 * w0 - r00 * w2, r00 * w1 - r01 * w0
            gy0, gy1, gy2 = r11 * w2 - r12 * w1, r12 * w0 - r10 * w2, r10 * w1 - r11 * w0
            for px, py, pz in offsets:
                keep(
                    (
                        ox + r00 * px + r01 * py + r02 * pz,
                        oy + r10 * px + r11 * py + r12 * pz,
                        cx + gx0 * px + gx1 * py + gx2 * pz,
                        cy + gy0 * px + gy1 * py + gy2 * pz,
                    )
                )
        if permute is None:
            forces = law(points, state.anchor_x_m, state.in_contact)
            computed = forces
        else:
            ordered = [None] * len(points)
            for k, i in enumerate(permute):
                ordered[i] = points[k]
            forces = law(ordered, state.anchor_x_m, state.in_contact)
            computed = [forces[i] for i in permute]
        for (_, _, _, wrench, offsets, (start, stop)), (r00, r01, r02, r10, r11, r12) in zip(
            feet, rows, strict=True
        ):
            fx_sum = fy_sum = 0.0
            ax0 = ax1 = ax2 = ay0 = ay1 = ay2 = 0.0  # Σ fₓ·p and Σ f_y·p
            for (fx, fy), (px, py, pz) in zip(computed[start:stop], offsets, strict=True):
                if not (fx or fy):
                    continue
                fx_sum += fx
                fy_sum += fy
                ax0 += fx * px
                ax1 += fx * py
                ax2 += fx * pz
                ay0 += fy * px
                ay1 += fy * py
                ay2 += fy * pz
            wrench[:] = (
                fx_sum * r00 + fy_sum * r10,
                fx_sum * r01 + fy_sum * r11,
                fx_sum * r02 + fy_sum * r12,
                ax1 * r02 - ax2 * r01 + ay1 * r12 - ay2 * r11,
                ax2 * r00 - ax0 * r02 + ay2 * r10 - ay0 * r12,
                ax0 * r01 - ax1 * r00 + ay0 * r11 - ay1 * r10,
            )
        return forces

    return contact_step, fext


def _zero_fext(model: pin.Model) -> pin.StdVec_Force:
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    return fext


def _check_contact_args(
    body_model: BodyModel, contact_params: object, contact_state: object
) -> tuple[_ContactGeometry, ContactState]:
    if not isinstance(contact_params, ContactParams):
        raise InputError(f"contact_params must be a ContactParams, got {contact_params!r}")
    geometry = _contact_geometry(body_model)
    if geometry.n_points == 0:
        raise InputError("contact needs contact points, but body_model.contact_frame_ids is empty")
    if contact_state is None:
        contact_state = ContactState.initial(geometry.n_points)
    if not isinstance(contact_state, ContactState):
        raise InputError(f"contact_state must be a ContactState or None, got {contact_state!r}")
    if len(contact_state.in_contact) != geometry.n_points:
        raise InputError(
            f"contact_state must have {geometry.n_points} points, got"
            f" {len(contact_state.in_contact)}"
        )
    return geometry, contact_state


def _check_state(body_model: BodyModel, q: object, v: object) -> tuple[np.ndarray, np.ndarray]:
    model = body_model.model
    return finite_array("q", q, (model.nq,)), finite_array("v", v, (model.nv,))


def compute_contact_fext(
    body_model: BodyModel,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    contact_params: ContactParams,
    contact_state: ContactState,
) -> tuple[pin.StdVec_Force, np.ndarray]:
    """Contact forces at (q, v) as Pinocchio's joint-local ``fext``; updates the state.

    Runs ``pin.forwardKinematics(model, data, q, v)``. **``contact_state`` is updated in
    place** (anchors at touchdown, as
    [`step_contact_forces`][humanbody.contact.law.step_contact_forces]).

    Args:
        body_model: The body.
        data: Scratch memory of ``body_model.model``.
        q: Configuration, shape (nq,).
        v: Velocity, shape (nv,).
        contact_params: Contact constants.
        contact_state: Anchors and flags of the previous step, one entry per point.

    Returns:
        ``fext`` (``model.njoints`` joint-local forces, one wrench per foot joint) and the
        world force [F_x, F_y] on each point in [N], shape (n_points, 2), sides in
        ``contact_frame_ids`` order, heel → toe.
    """
    q, v = _check_state(body_model, q, v)
    geometry, state = _check_contact_args(body_model, contact_params, contact_state)
    contact_step, fext = _make_contact_step(body_model.model, data, geometry, contact_params)
    return fext, np.array(contact_step(q, v, state)).reshape(geometry.n_points, 2)


def forward_dynamics(
    body_model: BodyModel,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    contact_params: ContactParams | None = None,
    contact_state: ContactState | None = None,
) -> np.ndarray:
    """The acceleration a = ABA(q, v, τ, f_contact) of the body.

    Args:
        body_model: The body.
        data: Scratch memory of ``body_model.model``.
        q: Configuration, shape (nq,).
        v: Velocity, shape (nv,).
        tau: Joint torques in [N·m], shape (nv,); 0 on the floating root, which is not
            actuated.
        contact_params: Contact constants, or ``None`` for no ground.
        contact_state: Anchors of the previous step, **updated in place**; ``None`` starts
            with no point in contact (no anchor), which is only right at touchdown.

    Returns:
        The acceleration, shape (nv,).
    """
    q, v = _check_state(body_model, q, v)
    tau = finite_array("tau", tau, (body_model.model.nv,))
    root = _unactuated_indices(body_model.model)
    if np.any(tau[root] != 0.0):
        raise InputError(
            f"tau must be 0 on the floating root (entries {root}), got {tau[root].tolist()}:"
            " the root is not actuated"
        )
    if contact_params is None:
        return pin.aba(body_model.model, data, q, v, tau)
    fext, _ = compute_contact_fext(body_model, data, q, v, contact_params, contact_state)
    return pin.aba(body_model.model, data, q, v, tau, fext)


def _unactuated_indices(model: pin.Model) -> list[int]:
    """Velocity indices of the multi-DoF (floating root) joints."""
    return [
        joint.idx_v + k
        for joint in list(model.joints)[1:]
        if joint.nv != 1
        for k in range(joint.nv)
    ]


# --- drives --------------------------------------------------------------------------------


def _one_dof_indices(body_model: BodyModel, joint_name: str, field: str) -> tuple[int, int]:
    model = body_model.model
    if not isinstance(joint_name, str) or not model.existJointName(joint_name):
        names = list(model.names)[1:]
        raise InputError(f"{field} {joint_name!r} is not a joint of the model; joints: {names}")
    joint = model.joints[int(model.getJointId(joint_name))]
    if joint.nq != 1 or joint.nv != 1:
        raise InputError(
            f"{field} {joint_name!r} is a {joint.shortname()} joint with nv = {joint.nv}:"
            " only one-DoF (revolute) joints can be driven; the floating root is not actuated"
        )
    return int(joint.idx_q), int(joint.idx_v)


def _compile_drives(body_model: BodyModel, drives: object):
    """(passive terms [(iq, iv, k, d, θ₀)], actuated terms [(iv, f)], PassiveJoint by iv)."""
    if drives is None:
        return [], [], {}
    if not isinstance(drives, Mapping):
        raise InputError(
            f"drives must be a mapping joint name → PassiveJoint | actuation | JointDrive,"
            f" got {type(drives).__name__}"
        )
    passive, actuated, springs = [], [], {}
    for name, drive in drives.items():
        iq, iv = _one_dof_indices(body_model, name, "drives key")
        if isinstance(drive, PassiveJoint):
            drive = JointDrive(passive=drive)
        elif not isinstance(drive, JointDrive):
            if not callable(drive):
                raise InputError(
                    f"drives[{name!r}] must be a PassiveJoint, a JointDrive or a callable"
                    f" f(t_s, q, v) -> torque, got {drive!r}"
                )
            drive = JointDrive(actuation=drive)
        if drive.passive is not None:
            p = drive.passive
            passive.append(
                (iq, iv, p.stiffness_Nm_per_rad, p.damping_Nms_per_rad, p.rest_angle_rad)
            )
            springs[iv] = p
        if drive.actuation is not None:
            actuated.append((iv, drive.actuation))
    return passive, actuated, springs


# --- simulation ----------------------------------------------------------------------------


def _make_dynamics(body_model, data, contact_params, geometry, passive, actuated):
    """A closure (t, q, v, state[, v_list]) -> (a, tau, forces): torques, contact, then ABA.

    ``tau`` is a list of floats and ``forces`` a list of (F_x, F_y) tuples, one per contact
    point: both are stacked into arrays once at the end of a simulation rather than once
    per step, and ``tau`` reaches ABA through one reused buffer. ``v_list`` is
    ``v.tolist()`` when the caller already has it.
    """
    model = body_model.model
    zero_tau = [0.0] * model.nv
    zero_forces = [(0.0, 0.0)] * geometry.n_points
    aba = pin.aba
    # Pinocchio's WORLD-convention ABA gives the same accelerations (to rounding) and is
    # ≈ 0.3 µs faster per call here; fext is joint-local under either convention.
    world = pin.Convention.WORLD
    tau_buffer = np.zeros(model.nv)
    contact_step, fext = (
        _make_contact_step(model, data, geometry, contact_params)
        if contact_params
        else (None, None)
    )
    driven = bool(passive or actuated)
    # −k stored: (−k)·(θ − θ₀) is what −k·(θ − θ₀) computes, one negation fewer per step.
    springs = [(iq, iv, -k, d, rest) for iq, iv, k, d, rest in passive]

    def dynamics(t, q, v, state, v_list=None):
        tau = zero_tau.copy()
        if springs:
            q_list = q.tolist()
            if v_list is None:
                v_list = v.tolist()
            for iq, iv, minus_k, d, rest in springs:
                tau[iv] = minus_k * (q_list[iq] - rest) - d * v_list[iv]
        for iv, actuation in actuated:
            tau[iv] += float(actuation(t, q, v))
        if driven:
            tau_buffer[:] = tau
        if contact_step is None:
            return aba(model, data, q, v, tau_buffer, world), tau, zero_forces
        forces = contact_step(q, v, state)
        return aba(model, data, q, v, tau_buffer, fext, world), tau, forces

    return dynamics


def _velocity_names(model: pin.Model) -> list[tuple[str, str]]:
    """(name, unit) of each velocity coordinate."""
    names: list[tuple[str, str]] = []
    for jid in range(1, model.njoints):
        joint, name = model.joints[jid], model.names[jid]
        kind = joint.shortname()
        if joint.nv == 1:
            names.append((name, "rad/s"))
        elif "Planar" in kind:
            names += [(f"{name} vx", "m/s"), (f"{name} vy", "m/s"), (f"{name} ω", "rad/s")]
        elif "FreeFlyer" in kind:
            names += [(f"{name} v{c}", "m/s") for c in "xyz"]
            names += [(f"{name} ω{c}", "rad/s") for c in "xyz"]
        else:
            names += [(f"{name}[{k}]", "") for k in range(joint.nv)]
    return names


def _stable_step_s(omega2: float, rate: float) -> float:
    """Largest stable h of semi-implicit Euler on x″ = −ω²x − c·ẋ.

    The step map has det = 1 − h·c and trace 2 − h·c − h²ω²; the Jury criterion gives
    h·c < 2 and h²ω² + 2h·c < 4, hence h < (−c + √(c² + 4ω²))/ω² (derived here).
    """
    if omega2 <= 0.0:
        return 2.0 / rate if rate > 0.0 else math.inf
    return (-rate + math.sqrt(rate * rate + 4.0 * omega2)) / omega2


def _step_hint(body_model, q0, contact_params, geometry, springs) -> tuple[float, str]:
    """A likely-stable dt [s] from the stiffest mode at q0, and what makes it stiff.

    Linearises the contact (every point taken as touching) and the passive springs
    about q0: stiffness and damping matrices K = Jᵀ·k·J + diag(kⱼ), D likewise, and the
    largest generalized eigenvalues of (K, M) and (D, M) give ω² and c.
    """
    model = body_model.model
    data = model.createData()
    mass = pin.crba(model, data, q0)
    candidates: list[tuple[float, str]] = []
    if contact_params is not None:
        pin.computeJointJacobians(model, data, q0)
        pin.updateFramePlacements(model, data)
        jac = np.vstack(
            [
                pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)[:2]
                for f in geometry.frame_ids
            ]
        )
        gain = jac.T @ jac
        k = max(contact_params.K_x_N_per_m, contact_params.K_y_N_per_m)
        d = max(contact_params.D_x_Ns_per_m, contact_params.D_y_Ns_per_m)
        g = float(scipy.linalg.eigh(gain, mass, eigvals_only=True)[-1])
        candidates.append(
            (
                _stable_step_s(k * g, d * g),
                f"the contact K_y_N_per_m={contact_params.K_y_N_per_m:g},"
                f" D_y_Ns_per_m={contact_params.D_y_Ns_per_m:g}"
                f" (K_x_N_per_m={contact_params.K_x_N_per_m:g},"
                f" D_x_Ns_per_m={contact_params.D_x_Ns_per_m:g})",
            )
        )
    if springs:
        stiff, damp = np.zeros((model.nv, model.nv)), np.zeros((model.nv, model.nv))
        for iv, spring in springs.items():
            stiff[iv, iv] = spring.stiffness_Nm_per_rad
            damp[iv, iv] = spring.damping_Nms_per_rad
        omega2 = float(scipy.linalg.eigh(stiff, mass, eigvals_only=True)[-1])
        rate = float(scipy.linalg.eigh(damp, mass, eigvals_only=True)[-1])
        iv, spring = max(springs.items(), key=lambda item: item[1].stiffness_Nm_per_rad)
        joint = _velocity_names(model)[iv][0]
        candidates.append(
            (
                _stable_step_s(omega2, rate),
                f"the passive joints (stiffest: {joint} with"
                f" stiffness_Nm_per_rad={spring.stiffness_Nm_per_rad:g},"
                f" damping_Nms_per_rad={spring.damping_Nms_per_rad:g})",
            )
        )
    if not candidates:
        return math.inf, "the actuation (no spring or contact sets a stable step)"
    return min(candidates)


def _divergence_error(t, v, a, tau, dt_s, hint) -> SimulationError:
    names = hint["names"]
    if not np.all(np.isfinite(tau)):
        i = int(np.flatnonzero(~np.isfinite(tau))[0])
        what = f"non-finite torque {tau[i]} at {names[i][0]} (an actuation returned it)"
    elif not np.all(np.isfinite(v)):
        i = int(np.flatnonzero(~np.isfinite(v))[0])
        what = f"non-finite velocity of {names[i][0]}"
    else:
        i = int(np.argmax(np.abs(v)))
        what = (
            f"velocity of {names[i][0]} {v[i]:.3g} {names[i][1]}"
            f" (‖v‖ = {np.linalg.norm(v):.3g} > DIVERGENCE_SPEED = {DIVERGENCE_SPEED:g})"
        )
    stable_s, cause = _step_hint(*hint["args"])
    advice = (
        f"dt_s={dt_s:g} is likely too large for {cause}; try dt_s ≤ {0.5 * stable_s:.2g}"
        if math.isfinite(stable_s)
        else f"check {cause}, or reduce dt_s={dt_s:g}"
    )
    return SimulationError(f"state diverged at t = {t:.4f} s: {what}; {advice}")


class _Run(NamedTuple):
    """What both integrator loops take besides the state: the body and its scratch data,
    the steps, the contact and the compiled drives, and the divergence hint."""

    body_model: BodyModel
    data: pin.Data
    steps: int
    dt_s: float
    record_every: int
    contact: ContactParams | None
    geometry: _ContactGeometry
    state: ContactState | None
    passive: list
    actuated: list
    hint: dict


def _run_rk4(run: _Run, q: np.ndarray, v: np.ndarray):
    """The RK4 loop (module docstring): ([(t, q, v, a, tau, forces)] per sample, wall [s])."""
    (body_model, data, steps, dt_s, record_every, contact, geometry, state, passive,
     actuated, hint) = run  # fmt: skip
    model = body_model.model
    dynamics = _make_dynamics(body_model, data, contact, geometry, passive, actuated)
    integrate, d_difference = pin.integrate, pin.dDifference
    arg1 = pin.ArgumentPosition.ARG1
    hypot = math.hypot
    half, sixth = 0.5 * dt_s, dt_s / 6.0
    # Lists of the (fresh, never mutated) per-step results, stacked once at the end.
    records: list[tuple] = []
    keep = records.append
    v_list = v.tolist()
    start = time.perf_counter()
    for k in range(steps + 1):
        t = k * dt_s
        a, tau, forces = dynamics(t, q, v, state, v_list)
        if k % record_every == 0:
            keep((t, q, v, a, tau, forces))
        if k == steps:
            break
        # Stages 2–4 on copies of the contact state: anchors move once per step.
        v2 = v + a * half
        q2 = integrate(model, q, v * half)
        a2 = dynamics(t + half, q2, v2, state.copy() if state is not None else None)[0]
        k2 = d_difference(model, q, q2, arg1) @ v2
        v3 = v + a2 * half
        q3 = integrate(model, q, k2 * half)
        a3 = dynamics(t + half, q3, v3, state.copy() if state is not None else None)[0]
        k3 = d_difference(model, q, q3, arg1) @ v3
        v4 = v + a3 * dt_s
        q4 = integrate(model, q, k3 * dt_s)
        a4 = dynamics(t + dt_s, q4, v4, state.copy() if state is not None else None)[0]
        k4 = d_difference(model, q, q4, arg1) @ v4
        q = integrate(model, q, (v + 2.0 * (k2 + k3) + k4) * sixth)
        v = v + (a + 2.0 * (a2 + a3) + a4) * sixth
        v_list = v.tolist()
        # ‖v‖ from the list the next step needs anyway; NaN fails the comparison too.
        if not hypot(*v_list) <= DIVERGENCE_SPEED:
            raise _divergence_error(t + dt_s, v, a, np.array(tau), dt_s, hint)
    return records, time.perf_counter() - start


def _run_semi_implicit_euler(run: _Run, q: np.ndarray, v: np.ndarray):
    """The semi-implicit Euler loop: ([(t, q, v, a, tau, forces)] per sample, wall [s]).

    This is the hot loop of ``humanbody bench``'s single step, written flat: from Python a
    step costs the number of calls into C++ and numpy, not the arithmetic. Per step: one
    ``tolist`` of q and of v, Python floats for the springs written item by item into one
    reused torque buffer (no list → array conversion), the fused contact step (one
    ``forwardKinematics``), one ``aba`` with the preallocated ``fext``, then v ← v + a·h
    and q ← q ⊕ v·h with array-by-array ufuncs into buffers (a Python float operand costs
    numpy ≈ 0.2 µs more per call). The contact forces and copies of the torques are made
    at recorded steps only. The arithmetic is that of `_make_dynamics`, so the
    trajectory is the same to the last bit whatever ``record_every``.
    """
    (body_model, data, steps, dt_s, record_every, contact, geometry, state, passive,
     actuated, hint) = run  # fmt: skip
    model = body_model.model
    nv = model.nv
    aba, integrate, hypot = pin.aba, pin.integrate, math.hypot
    multiply, add = np.multiply, np.add
    world = pin.Convention.WORLD  # see _make_dynamics
    contact_step, fext = (
        _make_contact_step(model, data, geometry, contact) if contact else (None, None)
    )
    zero_forces = [(0.0, 0.0)] * geometry.n_points
    # −k stored, as in _make_dynamics. An actuated joint without a spring gets a zero one so
    # that its torque slot is reset every step before the actuation is added to it.
    springs = [(iq, iv, -k, d, rest) for iq, iv, k, d, rest in passive]
    sprung = {iv for _, iv, *_ in springs}
    for iv, _ in actuated:
        if iv not in sprung:
            iq = next(int(j.idx_q) for j in model.joints if j.nv == 1 and j.idx_v == iv)
            springs.append((iq, iv, 0.0, 0.0, 0.0))
            sprung.add(iv)
    tau = np.zeros(nv)  # 0 on the root for ever; the driven entries rewritten each step
    tau_items = memoryview(tau)  # item writes ≈ 20 ns against numpy's ≈ 33 ns
    h = np.full(nv, dt_s)
    dv, v_step = np.empty(nv), np.empty(nv)
    records: list[tuple] = []
    keep = records.append
    v_list = v.tolist()
    start = time.perf_counter()
    for k in range(steps + 1):
        t = k * dt_s
        record = k % record_every == 0
        if springs:
            q_list = q.tolist()
            for iq, iv, minus_k, d, rest in springs:
                tau_items[iv] = minus_k * (q_list[iq] - rest) - d * v_list[iv]
        for iv, actuation in actuated:
            tau_items[iv] += float(actuation(t, q, v))
        if contact_step is None:
            a = aba(model, data, q, v, tau, world)
            forces = zero_forces
        else:
            forces = contact_step(q, v, state, record)
            a = aba(model, data, q, v, tau, fext, world)
        if record:
            keep((t, q, v, a, tau.tolist(), forces))
        if k == steps:
            break
        # v + a·h into a fresh array (v and q are never mutated: records and actuations
        # may hold them), q ⊕ v·h through a reused buffer.
        v = add(v, multiply(a, h, dv))
        q = integrate(model, q, multiply(v, h, v_step))
        v_list = v.tolist()
        # ‖v‖ from the list the next step needs anyway; NaN fails the comparison too.
        if not hypot(*v_list) <= DIVERGENCE_SPEED:
            raise _divergence_error(t + dt_s, v, a, tau.copy(), dt_s, hint)
    return records, time.perf_counter() - start


#: The most steps [`simulate`][humanbody.dynamics.forward.simulate] takes unless told otherwise:
#: 2·10⁷ steps are about 2–3 minutes of a planar model with contact (10⁴ s of walking at
#: dt = 0.5 ms).
MAX_STEPS = 20_000_000
#: The largest record [`simulate`][humanbody.dynamics.forward.simulate] keeps unless told otherwise
#: [bytes]: 2 GiB, a tenth of this project's machines' memory.
MAX_RECORD_BYTES = 2 * 1024**3


def _check_budget(
    steps: int, record_every: int, model, n_points: int, max_steps: int, max_bytes: float
) -> None:
    """Refuse, before the first step, a run that would take too long or too much memory."""
    if isinstance(max_steps, bool) or not isinstance(max_steps, int | np.integer):
        raise InputError(f"max_steps must be an integer, got {max_steps!r}")
    if steps > max_steps:
        raise InputError(
            f"duration_s/dt_s asks for {steps:,} steps, more than max_steps={max_steps:,}"
            " (about 7 µs each): shorten the duration, enlarge dt_s, or raise max_steps"
        )
    records = steps // record_every + 2
    # time, q, v, a, tau and the contact forces, float64, plus Python's per-record tuple.
    per_record = 8 * (1 + model.nq + 3 * model.nv + 2 * n_points) + 200
    estimate = records * per_record
    if estimate > float(max_bytes):
        raise InputError(
            f"the record of {records:,} samples would take about {estimate / 1024**3:.1f} GiB,"
            f" more than max_memory_bytes={float(max_bytes) / 1024**3:.1f} GiB: keep every"
            " n-th step (record_every), or shorten the run"
        )


def simulate(
    body_model: BodyModel,
    q0: np.ndarray,
    v0: np.ndarray,
    duration_s: float,
    dt_s: float,
    contact: ContactParams | None = None,
    drives: Mapping[str, PassiveJoint | JointDrive | Actuation] | None = None,
    integrator: str = "semi-implicit-euler",
    record_every: int = 1,
    max_steps: int = MAX_STEPS,
    max_memory_bytes: float = MAX_RECORD_BYTES,
) -> SimulationResult:
    """Integrate the body's forward dynamics with a fixed step.

    Args:
        body_model: The body (any base; contact acts in the world XY plane).
        q0: Initial configuration, shape (nq,).
        v0: Initial velocity, shape (nv,).
        duration_s: Simulated time in [s], > 0; the number of steps is
            ⌈duration_s/dt_s⌉ (a hair of rounding tolerated), the last sample time steps·dt_s
            if it falls on a recorded step.
        dt_s: Step size in [s], > 0.
        contact: Ground contact constants, or ``None`` for no ground. Every point starts
            out of contact (no anchor).
        drives: Joint name → [`PassiveJoint`][humanbody.dynamics.forward.PassiveJoint], an
            actuation ``f(t_s, q, v) -> τ`` ([`StepTorque`][humanbody.dynamics.forward.StepTorque],
            [`ConstantTorque`][humanbody.dynamics.forward.ConstantTorque],
            [`PDTorque`][humanbody.dynamics.forward.PDTorque], …) or a
            [`JointDrive`][humanbody.dynamics.forward.JointDrive] with both. Joints not listed get
            zero torque. One-DoF joints only: the root is never actuated.
        integrator: One of [`INTEGRATORS`][humanbody.dynamics.forward.INTEGRATORS].
        record_every: Keep every n-th step (including step 0), >= 1.
        max_steps: Refuse more steps than this
            ([`MAX_STEPS`][humanbody.dynamics.forward.MAX_STEPS]): a bound on the run time (about 7
            µs a step), checked before the first step.
        max_memory_bytes: Refuse a record estimated larger than this
            ([`MAX_RECORD_BYTES`][humanbody.dynamics.forward.MAX_RECORD_BYTES]); ``record_every``
            thins it.

    Returns:
        The sampled trajectory with timings.

    Raises:
        InputError: An argument is invalid (the message names it).
        SimulationError: The state diverged (non-finite, or ‖v‖ > DIVERGENCE_SPEED).
    """
    if not isinstance(body_model, BodyModel):
        raise InputError(f"body_model must be a humanbody BodyModel, got {body_model!r}")
    model = body_model.model
    q = finite_array("q0", q0, (model.nq,)).copy()
    v = finite_array("v0", v0, (model.nv,)).copy()
    duration_s = positive_float("duration_s", duration_s, "s")
    dt_s = positive_float("dt_s", dt_s, "s")
    integrator = one_of("integrator", integrator, INTEGRATORS)
    if isinstance(record_every, bool) or not isinstance(record_every, int | np.integer):
        raise InputError(f"record_every must be an integer >= 1, got {record_every!r}")
    if record_every < 1:
        raise InputError(f"record_every must be >= 1, got {record_every!r}")
    geometry = _contact_geometry(body_model)
    state = None
    if contact is not None:
        geometry, state = _check_contact_args(body_model, contact, None)
    passive, actuated, springs = _compile_drives(body_model, drives)

    steps = max(1, math.ceil(duration_s / dt_s - 1e-9))
    _check_budget(steps, record_every, model, geometry.n_points, max_steps, max_memory_bytes)
    hint = {
        "names": _velocity_names(model),
        "args": (body_model, q.copy(), contact, geometry, springs),
    }
    data = model.createData()
    loop = _run_rk4 if integrator == "rk4" else _run_semi_implicit_euler
    setup = _Run(
        body_model, data, steps, dt_s, record_every, contact, geometry, state, passive,
        actuated, hint,
    )  # fmt: skip
    records, wall_s = loop(setup, q, v)
    time_s, q_rec, v_rec, a_rec, tau_rec, force_rec = (
        np.array(c) for c in zip(*records, strict=True)
    )
    return SimulationResult(
        time_s=time_s,
        q=q_rec,
        v=v_rec,
        a=a_rec,
        tau=tau_rec,
        contact_force_N=force_rec.reshape(len(records), geometry.n_points, 2).astype(float),
        contact_sides=geometry.sides,
        steps=steps,
        wall_s=wall_s,
        integrator=integrator,
        dt_s=dt_s,
    )
