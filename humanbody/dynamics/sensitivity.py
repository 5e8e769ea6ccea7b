"""Exact derivatives of the integrator step (semi-implicit Euler, RK4), and the forward
sensitivity of a rollout.

The step of [`simulate`][humanbody.dynamics.forward.simulate] (``integrator=
"semi-implicit-euler"``) maps the state X = (q, v, x₀) (x₀ the contact anchors) and the
parameters θ of the joint torques to the next state:

    τ_c = Σᵢ Jᵢᵀ fᵢ(pᵢ, ṗᵢ, x₀ᵢ⁻)        a = ABA(q, v, τ(t, q, v, θ) + τ_c)
    v⁺ = v + h·a                          q⁺ = q ⊕ h·v⁺            x₀⁺ = law's anchor

Differentiated in the tangent space of q (δq as ``pin.integrate``'s), with
``pin.computeABADerivatives`` (∂a/∂q, ∂a/∂v at fixed τ and M⁻¹ = ∂a/∂τ; Carpentier & Mansard,
"Analytical derivatives of rigid body dynamics algorithms", RSS 2018):

    ∂a/∂q = ∂ABA/∂q + M⁻¹(∂τ/∂q + ∂τ_c/∂q)      ∂a/∂v = ∂ABA/∂v + M⁻¹(∂τ/∂v + ∂τ_c/∂v)
    ∂a/∂x₀⁻ = M⁻¹·∂τ_c/∂x₀⁻                      ∂a/∂θ = M⁻¹·∂τ/∂θ
    δv⁺ = δv + h·δa                               δq⁺ = D₀·δq + D₁·h·δv⁺

with D₀, D₁ = ``pin.dIntegrate`` (ARG0, ARG1) at (q, h·v⁺), written out for the planar root
(identity on the revolute joints). The contact's τ_c and its
derivatives (the points' Jacobians, the change of Jᵀ with q at fixed f, the law's own derivative
with respect to position, velocity and anchor) are one compiled pass
([`planar_tree_derivatives`][humanbody.contact.kernels.planar_tree_derivatives]); the law's
switches (touchdown, lift-off, clamp, slip) are taken as the statement takes them and not
differentiated ([`law_derivatives`][humanbody.contact.law_derivatives]).
[`compute_step_derivatives`][humanbody.dynamics.sensitivity.compute_step_derivatives] returns
one step's Jacobians;
[`simulate_sensitivity`][humanbody.dynamics.sensitivity.simulate_sensitivity] carries
S = dX/dθ along a rollout, S⁺ = A·S + B, at the cost of about one rollout
(``docs/performance.md``). A planar tree (``load_model(..., base="planar")``) with the linear
or power-law contact. ``integrator="rk4"`` differentiates ``simulate``'s RK4 step instead,
through its four stages (``dynamics._rk4_sensitivity``); its
torques are then also asked for at the half steps.

Examples:
    >>> import numpy as np
    >>> from humanbody.model.load import load_model
    >>> from humanbody.model.subjects import winter_subject
    >>> body = load_model(winter_subject(), base="planar")
    >>> def torques(t_s, q, v):  # a constant torque θ₀ on the first joint after the root
    ...     d_dp = np.zeros((body.model.nv, 1))
    ...     d_dp[3] = 1.0
    ...     zero = np.zeros((body.model.nv, body.model.nv))
    ...     return d_dp[:, 0] * 2.0, zero, zero, d_dp
    >>> run = simulate_sensitivity(body, body.neutral(), np.zeros(9), 0.01, 1e-3, None, torques)
    >>> run.dv_dp.shape, bool(run.dv_dp[-1, 3, 0] > 0)
    ((11, 9, 1), True)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._validate import finite_array, one_of, positive_float
from ..contact import kernels
from ..contact.params import ContactParams
from ..exceptions import InputError
from ..model.load import BodyModel
from . import _kernels, _rk4_sensitivity, _sensitivity_kernels
from .batch import _planar_tree
from .contact_step import _contact_geometry
from .forward import INTEGRATORS
from .integrators import DIVERGENCE_SPEED, _divergence_error, _velocity_names

_SPEED_LIMIT_2 = DIVERGENCE_SPEED**2

__all__ = [
    "SensitivityResult",
    "StepDerivatives",
    "TorqueDerivatives",
    "compute_acceleration_derivatives",
    "compute_step_derivatives",
    "simulate_sensitivity",
]

TorqueDerivatives = Callable[
    [float, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
]
"""Joint torques and their derivatives: ``(t_s, q, v) -> (τ (nv,), ∂τ/∂δq (nv, nv),
∂τ/∂v (nv, nv), ∂τ/∂θ (nv, p))`` [N·m and N·m per unit of θ], 0 on the floating root; δq
in the tangent space of q (``pin.integrate``'s)."""


@dataclass(frozen=True)
class StepDerivatives:
    """One semi-implicit Euler step and its Jacobians, state X = (δq, v, x₀) of size
    2·nv + n_points.

    Attributes:
        q_next: q⁺, (nq,).
        v_next: v⁺, (nv,).
        anchor_x_m: The new anchors x₀⁺ [m], (n_points,).
        in_contact: Whether each point is in contact, (n_points,).
        state_jacobian: ∂X⁺/∂X, (2·nv + n_points, 2·nv + n_points).
        parameter_jacobian: ∂X⁺/∂θ, (2·nv + n_points, p).
    """

    q_next: np.ndarray
    v_next: np.ndarray
    anchor_x_m: np.ndarray
    in_contact: np.ndarray
    state_jacobian: np.ndarray
    parameter_jacobian: np.ndarray

    def __post_init__(self) -> None:
        n = self.state_jacobian.shape[0]
        if self.state_jacobian.shape != (n, n) or self.parameter_jacobian.shape[0] != n:
            raise InputError(
                f"state_jacobian {self.state_jacobian.shape} and parameter_jacobian"
                f" {self.parameter_jacobian.shape} must be (n, n) and (n, p)"
            )


@dataclass(frozen=True)
class SensitivityResult:
    """A rollout with its forward sensitivity to the torque parameters θ, every step kept.

    Attributes:
        time_s: Step times [s], (n,).
        q: Configurations, (n, nq).
        v: Velocities, (n, nv).
        dq_dp: dδq/dθ in the tangent space of q, (n, nv, p).
        dv_dp: dv/dθ, (n, nv, p).
        steps: Integration steps.
        wall_s: Wall time of the loop [s].
        contact_force_N: The ground's total force on all contact points at each step, world
            (x, y) [N], (n, 2): the one ``simulate`` records there (from (q, v) and the
            previous step's anchors); zeros without contact.
        dforce_dp: Its derivative d(contact_force_N)/dθ, (n, 2, p).
    """

    time_s: np.ndarray
    q: np.ndarray
    v: np.ndarray
    dq_dp: np.ndarray
    dv_dp: np.ndarray
    steps: int
    wall_s: float
    contact_force_N: np.ndarray | None = None
    dforce_dp: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = self.time_s.shape[0]
        if not (self.q.shape[0] == self.v.shape[0] == self.dq_dp.shape[0] == n):
            raise InputError("SensitivityResult arrays must all have one row per step")
        if self.dq_dp.shape != self.dv_dp.shape:
            raise InputError(f"dq_dp {self.dq_dp.shape} and dv_dp {self.dv_dp.shape} differ")
        if self.contact_force_N is not None and (
            self.contact_force_N.shape != (n, 2)
            or self.dforce_dp is None
            or self.dforce_dp.shape != (n, 2, self.dq_dp.shape[2])
        ):
            raise InputError(
                "contact_force_N must be (n, 2) with dforce_dp (n, 2, p), got"
                f" {self.contact_force_N.shape} and"
                f" {None if self.dforce_dp is None else self.dforce_dp.shape}"
            )


class _Stepper:
    """The derivative of one step: index tables, the compiled contact pass, scratch arrays."""

    def __init__(
        self,
        body_model: BodyModel,
        contact: ContactParams | None,
        dt_s: float,
        integrator: str = "semi-implicit-euler",
    ):
        if not isinstance(body_model, BodyModel):
            raise InputError(f"body_model must be a humanbody BodyModel, got {body_model!r}")
        if contact is not None and not isinstance(contact, ContactParams):
            raise InputError(f"contact must be a ContactParams or None, got {contact!r}")
        self.model = body_model.model
        self.data = self.model.createData()
        self.tree = _planar_tree(body_model)
        self.dt_s = positive_float("dt_s", dt_s, "s")
        self.rk4 = one_of("integrator", integrator, INTEGRATORS) == "rk4"
        nv, n_points = self.model.nv, self.tree.n_points
        self.n_points = n_points if contact is not None else 0
        self.law = kernels.law_constants(contact) if contact is not None else None
        self.kernel = kernels.planar_tree_derivatives() if contact is not None else None
        self.forces = np.zeros((n_points, 2))
        self.dtau_dq, self.dtau_dv = np.zeros((nv, nv)), np.zeros((nv, nv))
        self.dtau_danchor = np.zeros((nv, n_points))
        self.danchor_dstate = np.zeros((n_points, 2 * nv))
        self.danchor_danchor = np.zeros(n_points)
        self.chain = np.zeros(self.model.njoints, dtype=np.int64)
        self.jac = np.zeros((3, 5))
        self.assemble = _sensitivity_kernels.step_jacobians()
        self.advance = _kernels.semi_implicit_euler()
        revolute = range(2, self.model.njoints)
        self.rev_q = np.array([self.model.joints[j].idx_q for j in revolute], dtype=np.int64)
        self.rev_v = np.array([self.model.joints[j].idx_v for j in revolute], dtype=np.int64)
        self.root = int(self.model.joints[1].idx_v)
        self.diverged = False
        self.total = np.zeros(nv)
        self.a_x = np.zeros((2 * nv + self.n_points, 2 * nv + self.n_points))
        self.b: np.ndarray | None = None
        self.n_params: int | None = None
        # The step's recorded force (its first evaluation's) and dF/dX, written by `evaluate`
        # while ``capture`` is set.
        self.capture = False
        self.force_N = np.zeros(2)
        self.dforce_dstate = np.zeros((2, 2 * nv + self.n_points))

    def evaluate(self, t_s, q, v, anchors, in_contact, torques):
        """One dynamics evaluation with its parts' derivatives: the drives' torques, the
        contact's (its derivatives into ``dtau_*`` and ``danchor_*``; ``anchors`` and
        ``in_contact`` updated in place) and ABA's (``data.ddq`` the accelerations).

        Returns:
            (∂ABA/∂q, ∂ABA/∂v, M⁻¹, ∂τ/∂δq, ∂τ/∂v, ∂τ/∂θ) of the drives.
        """
        tau, tq, tv, tp = torques(t_s, q, v)
        total = self.total
        total[:] = tau
        if self.kernel is not None:
            tree = self.tree
            self.kernel(
                q[:, None], v[:, None], total, tree.parents, tree.idx_q, tree.idx_v,
                tree.offset_m, tree.point_joint, tree.point_offset_m, self.law, anchors,
                in_contact, self.forces, self.dtau_dq, self.dtau_dv, self.dtau_danchor,
                self.danchor_dstate, self.danchor_danchor, self.chain, self.jac,
            )  # fmt: skip
        if self.capture and self.kernel is not None:
            self._record_force(q)
        self.capture = False
        da_dq, da_dv, minv = pin.computeABADerivatives(self.model, self.data, q, v, total)
        return da_dq, da_dv, minv, tq, tv, tp

    def _record_force(self, q) -> None:
        """The ground's total world force F = Σ fᵢ and dF/dX from the contact pass.

        The root's translational rows of τ_c are Rᵀ·F (R the root's rotation, ``q[2:4]`` =
        (cos, sin)), so F = R·τ_c[root] and dF/dX = R·dτ_c[root]/dX, plus (dR/dδθ)·Rᵀ·F =
        (−F_y, F_x) in the root rotation's column."""
        nv, r = self.model.nv, self.root
        rows = slice(r, r + 2)
        rotation = np.array([[q[2], -q[3]], [q[3], q[2]]])
        self.force_N[:] = self.forces.sum(axis=0)
        d = self.dforce_dstate
        d[:, :nv] = rotation @ self.dtau_dq[rows]
        d[:, nv : 2 * nv] = rotation @ self.dtau_dv[rows]
        d[:, 2 * nv :] = rotation @ self.dtau_danchor[rows, : self.n_points]
        d[0, r + 2] -= self.force_N[1]
        d[1, r + 2] += self.force_N[0]

    def step(self, t_s, q, v, anchors, in_contact, torques, q_next, v_next):
        """A and B of one step from (q, v), q⁺ and v⁺ written into ``q_next`` and ``v_next``
        ((nq,), (nv,)); ``anchors`` and ``in_contact`` updated in place. A and B are
        rewritten by the next call; ``diverged`` tells whether ‖v⁺‖ is over the bound."""
        self.capture = True
        if self.rk4:
            return _rk4_sensitivity.rk4_step(
                self, t_s, q, v, anchors, in_contact, torques, q_next, v_next
            )
        da_dq, da_dv, minv, tq, tv, tp = self.evaluate(t_s, q, v, anchors, in_contact, torques)
        q_col, v_col = q[:, None], v[:, None]
        # v⁺ = v + h·a, q⁺ = q ⊕ h·v⁺ with pin.integrate's arithmetic (simulate_batch's step).
        self.diverged = self.advance(
            q_col, v_col, self.data.ddq[:, None], self.dt_s, self.rev_q, self.rev_v,
            _SPEED_LIMIT_2, q_next[:, None], v_next[:, None],
        ) >= 0  # fmt: skip
        if self.b is None or self.b.shape[1] != tp.shape[1]:
            self.b = np.zeros((self.a_x.shape[0], tp.shape[1]))
        self.assemble(
            da_dq, da_dv, minv, tq, self.dtau_dq, tv, self.dtau_dv, tp, self.dtau_danchor,
            self.danchor_dstate, self.danchor_danchor, self.n_points, v_next, self.root,
            self.dt_s, self.a_x, self.b,
        )  # fmt: skip
        return self.a_x, self.b


def _check_run(body_model, q, v, torques):
    model = body_model.model
    q = finite_array("q", q, (model.nq,)).astype(float)
    v = finite_array("v", v, (model.nv,)).astype(float)
    if not callable(torques):
        raise InputError(f"torques must be a callable (t_s, q, v) -> derivatives, got {torques!r}")
    return q, v


def compute_step_derivatives(
    body_model: BodyModel,
    q: np.ndarray,
    v: np.ndarray,
    dt_s: float,
    contact: ContactParams | None,
    torques: TorqueDerivatives,
    t_s: float = 0.0,
    anchor_x_m: np.ndarray | None = None,
    in_contact: np.ndarray | None = None,
    integrator: str = "semi-implicit-euler",
) -> StepDerivatives:
    """One semi-implicit Euler step from (q, v) and its exact Jacobians (module docstring).

    Args:
        body_model: A planar body (``load_model(..., base="planar")``).
        q: Configuration, (nq,).
        v: Velocity, (nv,).
        dt_s: Step size h [s], > 0.
        contact: Contact constants, or ``None`` for no ground.
        torques: The joint torques and their derivatives
            ([`TorqueDerivatives`][humanbody.dynamics.sensitivity.TorqueDerivatives]).
        t_s: Time of the step [s].
        anchor_x_m: The previous step's anchors [m], (n_points,); ``None``: no point in
            contact.
        in_contact: The previous step's contact flags, (n_points,).
        integrator: ``"semi-implicit-euler"`` or ``"rk4"`` (``simulate``'s).

    Returns:
        The next state and the Jacobians with respect to (δq, v, x₀⁻) and θ.
    """
    q, v = _check_run(body_model, q, v, torques)
    stepper = _Stepper(body_model, contact, dt_s, integrator)
    n_points = stepper.tree.n_points
    anchors = np.zeros(n_points) if anchor_x_m is None else np.array(anchor_x_m, dtype=float)
    touching = np.zeros(n_points, bool) if in_contact is None else np.array(in_contact, dtype=bool)
    if anchors.shape != (n_points,) or touching.shape != (n_points,):
        raise InputError(
            f"anchor_x_m and in_contact must have shape ({n_points},), got {anchors.shape}"
            f" and {touching.shape}"
        )
    q_next, v_next = np.empty_like(q), np.empty_like(v)
    a_x, b = stepper.step(float(t_s), q, v, anchors, touching, torques, q_next, v_next)
    return StepDerivatives(q_next, v_next, anchors, touching, a_x.copy(), b.copy())


def compute_acceleration_derivatives(
    body_model: BodyModel,
    q: np.ndarray,
    v: np.ndarray,
    contact: ContactParams | None,
    torques: TorqueDerivatives,
    t_s: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The accelerations of a state with no point yet in contact (a rollout's first step) and
    their derivatives: a = ABA(q, v, τ(t, q, v, θ) + τ_c).

    Args:
        body_model: A planar body (``load_model(..., base="planar")``).
        q: Configuration, (nq,).
        v: Velocity, (nv,).
        contact: Contact constants, or ``None``.
        torques: The joint torques and their derivatives.
        t_s: Time [s].

    Returns:
        a (nv,), da/dδq (nv, nv), da/dv (nv, nv), da/dθ (nv, p).

    Examples:
        >>> import numpy as np
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> body = load_model(winter_subject(), base="planar")
        >>> def torques(t_s, q, v):
        ...     zero = np.zeros((9, 9))
        ...     return np.zeros(9), zero, zero, np.eye(9)[:, 3:4]
        >>> a, da_dq, da_dv, da_dp = compute_acceleration_derivatives(
        ...     body, body.neutral(), np.zeros(9), None, torques
        ... )
        >>> round(float(a[1]), 2), da_dp.shape  # free fall: the root falls at g
        (-9.81, (9, 1))
    """
    q, v = _check_run(body_model, q, v, torques)
    stepper = _Stepper(body_model, contact, 1.0)
    n_points = stepper.tree.n_points
    anchors, touching = np.zeros(n_points), np.zeros(n_points, bool)
    da_dq, da_dv, minv, tq, tv, tp = stepper.evaluate(float(t_s), q, v, anchors, touching, torques)
    contact_q = stepper.dtau_dq if stepper.kernel is not None else 0.0
    contact_v = stepper.dtau_dv if stepper.kernel is not None else 0.0
    return (
        stepper.data.ddq.copy(),
        da_dq + minv @ (tq + contact_q),
        da_dv + minv @ (tv + contact_v),
        minv @ tp,
    )


def simulate_sensitivity(
    body_model: BodyModel,
    q0: np.ndarray,
    v0: np.ndarray,
    duration_s: float,
    dt_s: float,
    contact: ContactParams | None,
    torques: TorqueDerivatives,
    integrator: str = "semi-implicit-euler",
    dq0_dp: np.ndarray | None = None,
) -> SensitivityResult:
    """A semi-implicit Euler rollout with its forward sensitivity dX/dθ (X₀ fixed: S₀ = 0,
    unless ``dq0_dp`` says how q₀ moves with θ).

    Args:
        body_model: A planar body (``load_model(..., base="planar")``).
        q0: Initial configuration, (nq,).
        v0: Initial velocity, (nv,).
        duration_s: Simulated time [s], > 0 (steps as in ``simulate``).
        dt_s: Step size [s], > 0.
        contact: Contact constants, or ``None``; every point starts out of contact.
        torques: The joint torques and their derivatives (for RK4 also at the half steps).
        integrator: ``"semi-implicit-euler"`` or ``"rk4"`` (``simulate``'s).
        dq0_dp: dδq₀/dθ in the tangent space of q₀, (nv, p), when the initial configuration
            depends on θ; ``None``: it does not.

    Returns:
        Every step's state and sensitivity.

    Raises:
        SimulationError: The state diverged (non-finite, or ‖v‖ > DIVERGENCE_SPEED).
    """
    q, v = _check_run(body_model, q0, v0, torques)
    q_start = q.copy()
    duration_s = positive_float("duration_s", duration_s, "s")
    stepper = _Stepper(body_model, contact, dt_s, integrator)
    nv, n_points = stepper.model.nv, stepper.tree.n_points
    steps = max(1, math.ceil(duration_s / dt_s - 1e-9))
    anchors, touching = np.zeros(n_points), np.zeros(n_points, bool)
    n_params = torques(0.0, q, v)[3].shape[1]
    # Every step's state and S = dX/dθ, written in place.
    qs, vs = np.empty((steps + 1, q.size)), np.empty((steps + 1, nv))
    qs[0], vs[0] = q, v
    sens = np.zeros((steps + 1, 2 * nv + stepper.n_points, n_params))
    if dq0_dp is not None:
        sens[0, :nv] = finite_array("dq0_dp", dq0_dp, (nv, n_params))
    forces, dforce = np.zeros((steps + 1, 2)), np.zeros((steps + 1, 2, n_params))
    start = time.perf_counter()
    for k in range(steps):
        t_s = k * dt_s
        a_x, b = stepper.step(t_s, qs[k], vs[k], anchors, touching, torques, qs[k + 1], vs[k + 1])
        if stepper.n_points:
            forces[k] = stepper.force_N
            np.matmul(stepper.dforce_dstate, sens[k], out=dforce[k])
        if stepper.diverged:
            hint = {
                "names": _velocity_names(stepper.model),
                "args": (body_model, q_start, contact, _contact_geometry(body_model), {}),
            }
            v = vs[k + 1]
            raise _divergence_error(t_s + dt_s, v, stepper.data.ddq, np.zeros_like(v), dt_s, hint)
        np.matmul(a_x, sens[k], out=sens[k + 1])
        sens[k + 1] += b
    if stepper.n_points:  # the last record's force, as simulate's final evaluation
        stepper.capture = True
        stepper.evaluate(steps * dt_s, qs[-1], vs[-1], anchors, touching, torques)
        forces[-1] = stepper.force_N
        np.matmul(stepper.dforce_dstate, sens[-1], out=dforce[-1])
    return SensitivityResult(
        time_s=np.arange(steps + 1) * dt_s,
        q=qs,
        v=vs,
        dq_dp=sens[:, :nv],
        dv_dp=sens[:, nv : 2 * nv],
        steps=steps,
        wall_s=time.perf_counter() - start,
        contact_force_N=forces,
        dforce_dp=dforce,
    )
