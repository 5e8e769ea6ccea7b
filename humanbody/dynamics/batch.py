"""Batched forward simulation: N rollouts of the planar body advanced together.

[`simulate_batch`][humanbody.dynamics.batch.simulate_batch] integrates N copies of the body
(different initial states, contact constants or torques) with the semi-implicit Euler step of
[`simulate`][humanbody.dynamics.forward.simulate], and gives the same trajectories as N calls
of it (to rounding; ``tests/test_batch.py``), as a
[`BatchResult`][humanbody.dynamics.results.BatchResult]. It is for the many rollouts of a
shooting fit or of a finite-difference Jacobian, where a Python loop over single steps spends
its time in Python-to-C++ calls (``docs/performance.md``).
[`compute_batch_dynamics`][humanbody.dynamics.batch.compute_batch_dynamics] is one such step's
dynamics, the batched [`forward_dynamics`][humanbody.dynamics.forward.forward_dynamics].

How a step is computed, for the N states at once, every state quantity a (k, N) array (one
contiguous row per coordinate, so that numpy loops over the rollouts):

* **ABA in C++ threads.** ``pin.abaInParallel(num_threads, pool, q, v, τ, a)`` over a
  ``pin.ModelPool`` holding one ``Data`` per thread. Its matrices hold one state per column;
  eigenpy takes the (k, N) rows as they are (checked once per simulation against the
  column-major path, which is the fallback).
* **Contact forces as generalized forces.** ``abaInParallel`` takes no ``fext``, so the ground
  forces enter as τ_c = Jᵀf. For a body that moves in the world XY plane (planar root,
  revolute joints about Z) Jᵀf needs no Jacobian: a revolute joint k gets
  τ_k = Σᵢ ((pᵢ − o_k) × fᵢ)_z over the points i it carries, and the planar root (x, y, θ)
  Rᵀ·Σfᵢ (its velocity is in the pelvis frame) and the moment about its origin (Featherstone,
  *Rigid Body Dynamics Algorithms*, 2008, §2.9: a joint's generalized force is the wrench
  transmitted across it projected on its motion).
* **Kinematics, contact law and Jᵀf compiled**, one pass over the rollouts
  ([`contact.kernels`][humanbody.contact.kernels]' `planar_tree`): per rollout the joints'
  world poses and velocities down the tree, the sole points', the contact law
  ([`compute_point_force`][humanbody.contact.law.compute_point_force]) and the sums up the
  chains; far cheaper than numpy calls on (k, N) rows or per-state Jacobians (the figures are
  in ``docs/performance.md``).
* **Integration** v ← v + a·h, q ← q ⊕ v·h with ``pin.integrate``'s arithmetic, operation for
  operation: q + v·h on a revolute joint, Pinocchio's SE(2) exponential
  (``SpecialEuclideanOperationTpl<2>::integrate``) on the planar root; compiled
  (`humanbody.dynamics._kernels.semi_implicit_euler`) with the divergence check.

Drives are those of [`simulate`][humanbody.dynamics.forward.simulate] and apply to every
rollout: passive joints, [`ConstantTorque`][humanbody.dynamics.drives.ConstantTorque] and
[`StepTorque`][humanbody.dynamics.drives.StepTorque] are vectorised, so is a
[`PDTorque`][humanbody.dynamics.drives.PDTorque] on
[`planar_root_pitch`][humanbody.dynamics.drives.planar_root_pitch]; any other actuation
callable is called once per rollout and step (correct, slow). Per-rollout torques come as
``torques``: an (N, nv) array or a callable ``(t_s, q (N, nq), v (N, nv)) -> (N, nv)``. The
integrator is semi-implicit Euler only. The contact law must be the paper's linear one
(``vertical_exponent`` 1).

Examples:
    >>> import numpy as np
    >>> from humanbody.model.load import load_model
    >>> from humanbody.model.subjects import winter_subject
    >>> body = load_model(winter_subject(), base="planar")
    >>> q0 = np.tile(body.neutral(), (3, 1))
    >>> result = simulate_batch(body, q0, np.zeros((3, body.model.nv)), 0.01, 1e-3)
    >>> result.n_rollouts, result.q.shape[1], round(float(result.v_final[0, 1]), 4)
    (3, 11, -0.0981)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._validate import finite_array, positive_float
from ..contact import kernels
from ..contact.params import ContactParams
from ..exceptions import InputError, SimulationError
from ..model.load import BodyModel
from . import _kernels
from .contact_step import _contact_geometry, _moves_in_the_xy_plane
from .drives import (
    Actuation,
    ConstantTorque,
    JointDrive,
    PassiveJoint,
    PDTorque,
    StepTorque,
    _compile_drives,
    planar_root_pitch,
)
from .integrators import DIVERGENCE_SPEED, _divergence_error, _velocity_names
from .results import BatchResult

__all__ = [
    "BatchContactState",
    "BatchTorques",
    "compute_batch_dynamics",
    "simulate_batch",
]

#: Per-rollout joint torques [N·m] as a function of time [s] and the batch state:
#: ``(t_s, q (N, nq), v (N, nv)) -> (N, nv)``, 0 on the floating root.
BatchTorques = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


@dataclass(slots=True)
class BatchContactState:
    """Contact memory of N rollouts: mutable scratch space, like ``pin.Data``.

    The batched counterpart of [`ContactState`][humanbody.contact.forces.ContactState],
    updated in place.

    Attributes:
        anchor_x_m: Anchor x₀ per rollout and point in [m] (0 when not in contact),
            shape (N, n_points).
        in_contact: Whether each point was below the ground at the last step, same shape.
    """

    anchor_x_m: np.ndarray
    in_contact: np.ndarray

    def __post_init__(self) -> None:
        if self.anchor_x_m.shape != self.in_contact.shape or self.anchor_x_m.ndim != 2:
            raise InputError(
                f"anchor_x_m {self.anchor_x_m.shape} and in_contact {self.in_contact.shape}"
                " must both have shape (N, n_points)"
            )

    @classmethod
    def initial(cls, n_rollouts: int, n_points: int) -> BatchContactState:
        """State with no point in contact (no anchor yet)."""
        return cls(np.zeros((n_rollouts, n_points)), np.zeros((n_rollouts, n_points), bool))

    def copy(self) -> BatchContactState:
        """Independent copy of the state."""
        return BatchContactState(self.anchor_x_m.copy(), self.in_contact.copy())


# --- the planar tree ---------------------------------------------------------------------


@dataclass(frozen=True)
class _PlanarTree:
    """A planar-root body with revolute-Z joints and contact points, as the arrays of
    `humanbody.contact.kernels.planar_tree` (from ``BodyModel.planar_chain``;
    points in the geometry's order)."""

    parents: np.ndarray  # (njoints,) model.parents
    idx_q: np.ndarray  # (njoints,) first index in q of each joint
    idx_v: np.ndarray  # (njoints,) first index in v
    offset_m: np.ndarray  # (njoints, 2) joint placement translations (x, y)
    point_joint: np.ndarray  # (n_points,) joint carrying each point
    point_offset_m: np.ndarray  # (n_points, 2) point (x, y) in its joint's frame

    @property
    def n_points(self) -> int:
        """Number of contact points."""
        return int(self.point_joint.shape[0])


def _index(values: list[int]) -> slice | np.ndarray:
    """A slice when the indices follow one another (a view instead of a gather)."""
    array = np.array(values, dtype=int)
    if array.size and np.array_equal(array, np.arange(array[0], array[0] + array.size)):
        return slice(int(array[0]), int(array[0]) + array.size)
    return array


def _planar_tree(body_model: BodyModel) -> _PlanarTree:
    model = body_model.model
    geometry = _contact_geometry(body_model)
    planar_root = model.njoints > 1 and model.joints[1].shortname() == "JointModelPlanar"
    if not (planar_root and _moves_in_the_xy_plane(model, geometry)):
        raise InputError(
            "simulate_batch needs a body on a planar root with revolute joints about Z"
            f" (load_model(..., base='planar')); got base {body_model.base!r} with joints"
            f" {[model.joints[j].shortname() for j in range(1, model.njoints)]}"
        )
    if any(model.joints[j].shortname() == "JointModelPlanar" for j in range(2, model.njoints)):
        raise InputError("simulate_batch needs exactly one planar joint, the root")
    # The kernel composes the frames' rotations from the joint angles alone.
    turned = [
        str(model.names[j])
        for j in range(1, model.njoints)
        if not np.array_equal(model.jointPlacements[j].rotation, np.eye(3))
    ]
    if turned:
        raise InputError(
            f"simulate_batch needs joint placements without rotation; these have one: {turned}"
        )
    chain = body_model.planar_chain  # the model's structure, read once per body
    return _PlanarTree(
        parents=chain.parents,
        idx_q=chain.idx_q,
        idx_v=chain.idx_v,
        offset_m=chain.offset_m,
        point_joint=np.array(
            [j for side in geometry.sides for j in chain.contact_joint_ids[side]], dtype=np.int64
        ),
        point_offset_m=np.concatenate([chain.contact_points_m[s] for s in geometry.sides]),
    )


# --- contact constants per rollout -------------------------------------------------------


def _batch_contact(contact: object, n_rollouts: int) -> np.ndarray | None:
    """Each rollout's law constants, (N, 10) (``contact.kernels.LAW_CONSTANTS``), or None."""
    if contact is None:
        return None
    if isinstance(contact, ContactParams):
        params = [contact] * n_rollouts
    elif isinstance(contact, Sequence) and not isinstance(contact, str):
        params = list(contact)
        if len(params) != n_rollouts or not all(isinstance(p, ContactParams) for p in params):
            raise InputError(
                f"contact must be a ContactParams or a sequence of {n_rollouts} (one per"
                f" rollout), got {len(params)} items of types"
                f" {sorted({type(p).__name__ for p in params})}"
            )
    else:
        raise InputError(
            f"contact must be a ContactParams, a sequence of them or None, got {contact!r}"
        )
    if any(p.vertical_exponent != 1.0 for p in params):
        raise InputError(
            "contact.vertical_exponent must be 1 (the paper's linear spring) in simulate_batch;"
            " simulate() runs the power-law spring"
        )
    return np.array([kernels.law_constants(p) for p in params])


@dataclass(slots=True)
class _PointState:
    """Contact memory in the step's layout: (n_points, N)."""

    anchor_x_m: np.ndarray
    in_contact: np.ndarray


# --- the batched step --------------------------------------------------------------------


def _aba_reads_row_blocks(model: pin.Model, pool: pin.ModelPool, num_threads: int) -> bool:
    """Whether ``abaInParallel`` takes (k, N) row-major arrays as they are.

    Its matrices are column-major, one state per column; eigenpy maps (or converts) a
    row-major block and writes the result back into one, which saves four transposed
    copies per step. Checked once against the column-major path, on 3 states.
    """
    n = 3
    q = np.tile(pin.neutral(model), (n, 1))
    q[:, -model.nv + 3 :] += np.linspace(-0.5, 0.5, n * (model.nv - 3)).reshape(n, -1)
    v = np.linspace(-1.0, 1.0, n * model.nv).reshape(n, -1)
    tau = np.zeros((n, model.nv))
    expected = np.empty((n, model.nv))
    pin.abaInParallel(num_threads, pool, q.T, v.T, tau.T, expected.T)
    got = np.empty((model.nv, n))
    try:
        pin.abaInParallel(
            num_threads,
            pool,
            np.ascontiguousarray(q.T),
            np.ascontiguousarray(v.T),
            tau.T.copy(),
            got,
        )
    except (TypeError, ValueError, RuntimeError):
        return False
    return bool(np.array_equal(got, expected.T))


class _BatchStep:
    """Contact, Jᵀf and ABA for N states; built once per simulation (index tables, pool).

    States are (k, N) rows: every row a contiguous vector over the rollouts, one state
    per column as ``abaInParallel`` reads them.
    """

    def __init__(self, body_model: BodyModel, contact: np.ndarray | None, num_threads: int):
        self.model = body_model.model
        self.tree = _planar_tree(body_model)
        self.contact = contact
        self.num_threads = num_threads
        self.pool = pin.ModelPool(self.model, num_threads)
        self.direct = _aba_reads_row_blocks(self.model, self.pool, num_threads)
        self.contact_forces = kernels.planar_tree()
        revolute = range(2, self.model.njoints)
        self.rev_q = np.array([self.model.joints[j].idx_q for j in revolute], dtype=np.int64)
        self.rev_v = np.array([self.model.joints[j].idx_v for j in revolute], dtype=np.int64)

    def aba(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """ABA of the (k, N) states on the pool's threads; accelerations (nv, N)."""
        a = np.empty((self.model.nv, q.shape[1]))
        if self.direct:
            pin.abaInParallel(self.num_threads, self.pool, q, v, tau, a)
            return a
        rows = [np.ascontiguousarray(x.T) for x in (q, v, tau)]
        a_rows = np.empty((q.shape[1], self.model.nv))
        pin.abaInParallel(self.num_threads, self.pool, *(x.T for x in rows), a_rows.T)
        a[...] = a_rows.T
        return a

    def __call__(self, q, v, tau, state):
        """(a, F_x, F_y): accelerations (nv, N), point forces (n_points, N) each.

        ``q``, ``v``, ``tau`` are (k, N); points (forces and ``state``) in the geometry's
        order. The contact and its Jᵀf are one compiled pass over the rollouts
        (`humanbody.contact.kernels.planar_tree`), ABA runs in C++ threads.
        """
        n = q.shape[1]
        tree = self.tree
        f_x, f_y = np.zeros((tree.n_points, n)), np.zeros((tree.n_points, n))
        if self.contact is None or tree.n_points == 0:
            return self.aba(q, v, tau), f_x, f_y
        total = tau.copy()
        self.contact_forces(
            q, v, total, tree.parents, tree.idx_q, tree.idx_v, tree.offset_m,
            tree.point_joint, tree.point_offset_m, self.contact,
            state.anchor_x_m, state.in_contact, f_x, f_y,
        )  # fmt: skip
        return self.aba(q, v, total), f_x, f_y


# --- drives ------------------------------------------------------------------------------


def _make_batch_drives(body_model, drives, torques, n_rollouts):
    """A closure (t, q, v) -> joint torques (nv, N) of the (k, N) states: drives and
    ``torques``. Callables that take one rollout's (q, v), or the (N, k) batch, get
    transposed copies, made only for them."""
    model = body_model.model
    passive, actuated, _ = _compile_drives(body_model, drives)
    nv = model.nv
    root = [0, 1, 2]  # the planar root's (vx, vy, ω), checked by _planar_tree
    spring_q = _index([iq for iq, *_ in passive])
    spring_v = _index([iv for _, iv, *_ in passive])
    minus_stiffness = np.array([[-k] for _, _, k, _, _ in passive])  # −k·(θ − θ₀), as one
    damping = np.array([[d] for _, _, _, d, _ in passive])
    rest = np.array([[r] for *_, r in passive])
    timed, pitch_pd, per_rollout = [], [], []
    for iv, actuation in actuated:
        if isinstance(actuation, ConstantTorque | StepTorque):
            timed.append((iv, actuation))
        elif isinstance(actuation, PDTorque) and actuation.signal is planar_root_pitch:
            pitch_pd.append((iv, actuation))
        else:
            per_rollout.append((iv, actuation))
    if torques is None or callable(torques):
        extra = torques
    else:
        fixed = finite_array("torques", torques, (n_rollouts, nv))
        if np.any(fixed[:, root] != 0.0):
            raise InputError(
                f"torques must be 0 on the floating root (columns {root}): the root is not"
                " actuated"
            )
        extra = np.ascontiguousarray(fixed.T)

    def joint_torques(t, q, v):
        tau = np.zeros((nv, q.shape[1]))
        if per_rollout or callable(extra):
            q_rows, v_rows = np.ascontiguousarray(q.T), np.ascontiguousarray(v.T)
        if passive:
            tau[spring_v] = minus_stiffness * (q[spring_q] - rest) - damping * v[spring_v]
        for iv, actuation in timed:
            tau[iv] += actuation(t, q[:, 0], v[:, 0])  # a function of time only
        if pitch_pd:
            pitch, rate = np.arctan2(q[3], q[2]), v[2]
            for iv, pd in pitch_pd:
                tau[iv] += pd.sign * (
                    -pd.stiffness_Nm_per_rad * (pitch - pd.target_rad)
                    - pd.damping_Nms_per_rad * rate
                )
        for iv, actuation in per_rollout:
            tau[iv] += [float(actuation(t, qi, vi)) for qi, vi in zip(q_rows, v_rows, strict=True)]
        if extra is None:
            return tau
        if isinstance(extra, np.ndarray):
            tau += extra
            return tau
        more = np.asarray(extra(t, q_rows, v_rows), dtype=float)
        if more.shape != (q.shape[1], nv):
            raise InputError(
                f"torques(t, q, v) must return shape {(q.shape[1], nv)}, got {more.shape}"
            )
        if np.any(more[:, root] != 0.0):
            raise InputError(
                f"torques(t, q, v) must be 0 on the floating root (columns {root}) at"
                f" t = {t:.4f} s: the root is not actuated"
            )
        tau += more.T
        return tau

    return joint_torques


def _check_batch_state(body_model: BodyModel, q: object, v: object, names=("q0", "v0")):
    model = body_model.model
    q = finite_array(names[0], q, (None, model.nq))
    if q.shape[0] == 0:
        raise InputError(f"{names[0]} must hold at least one rollout, got shape (0, nq)")
    v = finite_array(names[1], v, (q.shape[0], model.nv))
    return np.ascontiguousarray(q), np.ascontiguousarray(v)


def _check_threads(num_threads: object) -> int:
    if isinstance(num_threads, bool) or not isinstance(num_threads, int | np.integer):
        raise InputError(f"num_threads must be an integer >= 1, got {num_threads!r}")
    if num_threads < 1:
        raise InputError(f"num_threads must be >= 1, got {num_threads}")
    return int(num_threads)


# --- public functions --------------------------------------------------------------------


def compute_batch_dynamics(
    body_model: BodyModel,
    q: np.ndarray,
    v: np.ndarray,
    tau: np.ndarray,
    contact: ContactParams | Sequence[ContactParams] | None = None,
    contact_state: BatchContactState | None = None,
    num_threads: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations and contact forces of N states: one batched dynamics evaluation.

    The batched [`forward_dynamics`][humanbody.dynamics.forward.forward_dynamics], as
    [`simulate_batch`][humanbody.dynamics.batch.simulate_batch]
    evaluates it at every step (module docstring).

    Args:
        body_model: A planar body (``load_model(..., base="planar")``).
        q: Configurations, shape (N, nq).
        v: Velocities, shape (N, nv).
        tau: Joint torques in [N·m], shape (N, nv); 0 on the root.
        contact: Contact constants (shared, or one per rollout), or ``None``.
        contact_state: Anchors of the previous step, **updated in place**; ``None``
            starts with no point in contact.
        num_threads: Threads of ``pin.abaInParallel``, >= 1.

    Returns:
        Accelerations (N, nv) and the world force [F_x, F_y] on each contact point in
        [N], shape (N, n_points, 2).
    """
    if not isinstance(body_model, BodyModel):
        raise InputError(f"body_model must be a humanbody BodyModel, got {body_model!r}")
    q, v = _check_batch_state(body_model, q, v, ("q", "v"))
    tau = finite_array("tau", tau, v.shape)
    if np.any(tau[:, :3] != 0.0):
        raise InputError("tau must be 0 on the floating root (columns 0-2): it is not actuated")
    n = q.shape[0]
    step = _BatchStep(body_model, _batch_contact(contact, n), _check_threads(num_threads))
    n_points = step.tree.n_points
    if contact_state is None:
        contact_state = BatchContactState.initial(n, n_points)
    if not isinstance(contact_state, BatchContactState):
        raise InputError(f"contact_state must be a BatchContactState, got {contact_state!r}")
    if contact_state.anchor_x_m.shape != (n, n_points):
        raise InputError(
            f"contact_state must have shape ({n}, {n_points}), got"
            f" {contact_state.anchor_x_m.shape}"
        )
    state = _PointState(contact_state.anchor_x_m.T.copy(), contact_state.in_contact.T.copy())
    a, f_x, f_y = step(np.ascontiguousarray(q.T), np.ascontiguousarray(v.T), tau.T.copy(), state)
    contact_state.anchor_x_m[...] = state.anchor_x_m.T
    contact_state.in_contact[...] = state.in_contact.T
    return a.T.copy(), np.stack([f_x.T, f_y.T], axis=-1)


def simulate_batch(
    body_model: BodyModel,
    q0: np.ndarray,
    v0: np.ndarray,
    duration_s: float,
    dt_s: float,
    contact: ContactParams | Sequence[ContactParams] | None = None,
    drives: Mapping[str, PassiveJoint | JointDrive | Actuation] | None = None,
    torques: np.ndarray | BatchTorques | None = None,
    num_threads: int = 1,
    record_every: int | None = 1,
) -> BatchResult:
    """Integrate N rollouts together with the semi-implicit Euler step of ``simulate``.

    Rollout i is [`simulate`][humanbody.dynamics.forward.simulate] from ``(q0[i], v0[i])``
    with
    ``contact`` (or ``contact[i]``), ``drives`` and the extra joint torques ``torques``
    (module docstring), with ``integrator="semi-implicit-euler"``.

    Args:
        body_model: A planar body (``load_model(..., base="planar")``).
        q0: Initial configurations, shape (N, nq).
        v0: Initial velocities, shape (N, nv).
        duration_s: Simulated time in [s], > 0 (steps as in ``simulate``).
        dt_s: Step size in [s], > 0.
        contact: Ground contact constants, shared or one per rollout, or ``None``. Every
            point starts out of contact.
        drives: Joint drives as in ``simulate``, the same for every rollout.
        torques: Per-rollout joint torques in [N·m] added to the drives: an (N, nv) array
            or ``(t_s, q (N, nq), v (N, nv)) -> (N, nv)``; 0 on the root.
        num_threads: Threads of ``pin.abaInParallel``, >= 1.
        record_every: Keep every n-th step (including step 0) as ``simulate`` does, or
            ``None`` to keep only the final states (``q_final``, ``v_final``).

    Returns:
        The sampled trajectories and final states, with timings.

    Raises:
        InputError: An argument is invalid (the message names it).
        SimulationError: A rollout diverged; the message names it and says what
            ``simulate`` would.
    """
    if not isinstance(body_model, BodyModel):
        raise InputError(f"body_model must be a humanbody BodyModel, got {body_model!r}")
    model = body_model.model
    q_rows, v_rows = _check_batch_state(body_model, q0, v0)
    n_rollouts = q_rows.shape[0]
    duration_s = positive_float("duration_s", duration_s, "s")
    dt_s = positive_float("dt_s", dt_s, "s")
    num_threads = _check_threads(num_threads)
    if record_every is not None and (
        isinstance(record_every, bool)
        or not isinstance(record_every, int | np.integer)
        or record_every < 1
    ):
        raise InputError(f"record_every must be an integer >= 1 or None, got {record_every!r}")
    step = _BatchStep(body_model, _batch_contact(contact, n_rollouts), num_threads)
    joint_torques = _make_batch_drives(body_model, drives, torques, n_rollouts)
    geometry = _contact_geometry(body_model)
    n_points = step.tree.n_points
    state = _PointState(np.zeros((n_points, n_rollouts)), np.zeros((n_points, n_rollouts), bool))
    steps = max(1, math.ceil(duration_s / dt_s - 1e-9))
    q_start = q_rows.copy()
    q, v = np.ascontiguousarray(q_rows.T), np.ascontiguousarray(v_rows.T)
    del q_rows, v_rows
    bound2 = DIVERGENCE_SPEED**2
    advance = _kernels.semi_implicit_euler()
    records: list[tuple] = []
    keep = records.append
    start = time.perf_counter()
    for k in range(steps + 1):
        t = k * dt_s
        tau = joint_torques(t, q, v)
        a, f_x, f_y = step(q, v, tau, state)
        if record_every is not None and k % record_every == 0:
            keep((t, q, v, a, tau, f_x, f_y))
        if k == steps:
            break
        # Fresh arrays every step: the records hold the previous ones.
        q_next, v_next = np.empty_like(q), np.empty_like(v)
        i = advance(q, v, a, dt_s, step.rev_q, step.rev_v, bound2, q_next, v_next)
        q, v = q_next, v_next
        if i >= 0:  # ‖v‖ over the bound, or NaN
            raise _batch_divergence(
                body_model,
                (contact, drives, geometry),
                q_start[i],
                (t + dt_s, i, v[:, i], a[:, i], tau[:, i], dt_s),
            )
    wall_s = time.perf_counter() - start
    return _batch_result(
        records,
        (n_rollouts, model.nq, model.nv, n_points),
        q,
        v,
        {
            "contact_sides": geometry.sides,
            "steps": steps,
            "wall_s": wall_s,
            "dt_s": dt_s,
            "num_threads": num_threads,
        },
    )


def _batch_result(records, sizes, q, v, extra) -> BatchResult:
    """Stack the (k, N) records into (N, n, k) trajectories."""
    n_rollouts, nq, nv, n_points = sizes
    n = len(records)

    def stacked(column: int, width: int) -> np.ndarray:
        if not n:
            return np.zeros((n_rollouts, 0, width))
        return np.ascontiguousarray(np.stack([r[column] for r in records]).transpose(2, 0, 1))

    forces = np.zeros((n_rollouts, n, n_points, 2))
    if n:
        for axis, column in enumerate((5, 6)):
            stack = np.stack([r[column] for r in records])
            forces[..., axis] = stack.transpose(2, 0, 1)
    return BatchResult(
        time_s=np.array([r[0] for r in records], dtype=float),
        q=stacked(1, nq),
        v=stacked(2, nv),
        a=stacked(3, nv),
        tau=stacked(4, nv),
        contact_force_N=forces,
        q_final=np.ascontiguousarray(q.T),
        v_final=np.ascontiguousarray(v.T),
        **extra,
    )


def _batch_divergence(body_model, setup, q0, where) -> SimulationError:
    """The ``simulate`` divergence error of one rollout, naming the rollout."""
    contact, drives, geometry = setup
    t, index, v, a, tau, dt_s = where
    params = contact[index] if isinstance(contact, Sequence) else contact
    _, _, springs = _compile_drives(body_model, drives)
    hint = {
        "names": _velocity_names(body_model.model),
        "args": (body_model, q0, params, geometry, springs),
    }
    error = _divergence_error(t, v, a, tau, dt_s, hint)
    return SimulationError(f"rollout {index}: {error}")
