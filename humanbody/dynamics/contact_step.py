"""The ground contact of one simulation step, as Pinocchio's ``fext``, behind one interface.

[`build_contact_step`][humanbody.dynamics.contact_step.build_contact_step] returns a
[`ContactStep`][humanbody.dynamics.contact_step.ContactStep]: called with (q, v, state) it runs
``pin.forwardKinematics``, then one compiled kernel of
[`contact.kernels`][humanbody.contact.kernels] that reads the foot joints' placements
``data.oMi[j]`` and local spatial velocities ``data.v[j]``, applies the contact law at their
points, and writes each foot's joint-local wrench into its ``fext`` entry, all through numpy
views of Pinocchio's own memory (`_FootArrays`). With the rows R₀, R₁ of the joint rotation R
and the offsets pᵢ (joint frame), a world force (fₓ, f_y, 0) at each point gives the local
wrench

    F = (Σ fₓᵢ)·R₀ + (Σ f_yᵢ)·R₁,        τ = (Σ fₓᵢ·pᵢ) × R₀ + (Σ f_yᵢ·pᵢ) × R₁,

which is Rᵀf and Σ pᵢ × Rᵀfᵢ written out
([`point_forces_to_joint_forces`][humanbody.contact.joint_forces.point_forces_to_joint_forces]
computes the same from world positions; ``tests/test_forward.py`` checks the two agree).

The contact law is planar: it reads each point's world x and y and returns forces along world
X and Y. A body that moves in the world XY plane (planar or fixed root, revolute joints about
Z, points at z = 0 of their joints) takes the planar kernel, the same arithmetic less its exact
zeros (a point above the ground costs its height); any other (free-flyer, fixed, 3-D points)
the spatial one, where a point's z is ignored and the ground pushes along Y and pulls along X
only. [`compute_contact_fext`][humanbody.dynamics.contact_step.compute_contact_fext] is one
such step from Python.

Examples:
    >>> import numpy as np
    >>> from humanbody.contact.params import ContactParams
    >>> from humanbody.model.load import load_model
    >>> from humanbody.model.subjects import winter_subject
    >>> body = load_model(winter_subject(), base="planar")
    >>> q = body.neutral()
    >>> q[1] -= 0.9  # the soles below the ground
    >>> step = build_contact_step(body, body.create_data(), ContactParams(5e4, 5e4, 0.0, 0.0))
    >>> step.planar, step(q, np.zeros(body.model.nv), step.initial_state()).shape
    (True, (8, 2))
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._validate import finite_array
from ..contact import kernels
from ..contact.forces import ContactState
from ..contact.params import ContactParams
from ..exceptions import InputError
from ..model.load import BodyModel

__all__ = ["ContactStep", "build_contact_step", "compute_contact_fext"]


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
    zero z-linear and x, y-angular parts, so the planar kernel, which leaves those terms
    out, gives the spatial one's forces and wrenches up to rounding.
    """
    for jid in range(1, model.njoints):
        if model.joints[jid].shortname() not in ("JointModelPlanar", "JointModelRZ"):
            return False
        rotation = model.jointPlacements[jid].rotation
        if not (rotation[2, 2] == 1.0 and not rotation[:2, 2].any() and not rotation[2, :2].any()):
            return False
    return all(pz == 0.0 for _, points in geometry.joints for _, _, _, pz in points)


@dataclass(frozen=True)
class ContactStep:
    """The contact of one simulation step: build with
    [`build_contact_step`][humanbody.dynamics.contact_step.build_contact_step].

    Calling it as ``step(q, v, state, record=True)`` runs ``pin.forwardKinematics(model,
    data, q, v)``, updates the [`ContactState`][humanbody.contact.forces.ContactState]
    ``state`` in place (anchors at touchdown) and writes the feet's wrenches into ``fext``;
    it returns the world force [F_x, F_y] on each point in [N], shape (n_points, 2) (a
    copy), or ``None`` with ``record=False``, when only ``fext`` is needed to step.

    Attributes:
        run: The step itself, ``(q, v, state, record=True) -> forces | None``; the
            integrators call it directly (one call fewer than through ``__call__``).
        fext: ``model.njoints`` joint-local forces, Pinocchio's ``fext``, written in place.
        n_points: Number of contact points.
        planar: Whether the planar kernel runs (the body moves in the world XY plane).
    """

    run: Callable[..., np.ndarray | None]
    fext: pin.StdVec_Force
    n_points: int
    planar: bool

    def __call__(self, q, v, state: ContactState, record: bool = True) -> np.ndarray | None:
        return self.run(q, v, state, record)

    def initial_state(self) -> ContactState:
        """A state with no point in contact (no anchor yet)."""
        return ContactState.initial(self.n_points)


def build_contact_step(
    body_model: BodyModel, data: pin.Data, params: ContactParams
) -> ContactStep:
    """The contact step of ``body_model`` on ``data`` with the constants ``params``.

    Args:
        body_model: The body, with its contact points.
        data: Scratch memory of ``body_model.model``, which the step reads and writes.
        params: Contact constants.

    Returns:
        The step (planar kernel for a body moving in the world XY plane, else spatial).
    """
    if not isinstance(params, ContactParams):
        raise InputError(f"contact_params must be a ContactParams, got {params!r}")
    geometry = _contact_geometry(body_model)
    return _build(body_model.model, data, geometry, params)


def _build(model, data, geometry: _ContactGeometry, params: ContactParams) -> ContactStep:
    forward_kinematics = pin.forwardKinematics
    planar = _moves_in_the_xy_plane(model, geometry)
    fext = _zero_fext(model)
    feet = _FootArrays(data, fext, [j for j, _ in geometry.joints])
    placements, twists, wrenches = feet.placements, feet.twists, feet.wrenches
    first_point = np.cumsum([0] + [len(pts) for _, pts in geometry.joints], dtype=np.int64)
    forces_N = np.zeros((geometry.n_points, 2))
    law = kernels.law_constants(params)
    aliased = feet.aliased
    order = [i for _, points in geometry.joints for i, *_ in points]
    if planar and order == list(range(geometry.n_points)):
        kernel = kernels.planar_feet()
        offsets_m = np.array([(px, py) for _, pts in geometry.joints for _, px, py, _ in pts])

        def run(q, v, state, record=True):
            forward_kinematics(model, data, q, v)
            if not aliased:
                feet.read()
            kernel(
                placements, twists, offsets_m, first_point, state.anchor_x_m,
                state.in_contact, wrenches, forces_N, law,
            )  # fmt: skip
            if not aliased:
                feet.write()
            return forces_N.copy() if record else None

        return ContactStep(run, fext, geometry.n_points, True)
    kernel = kernels.spatial_feet()
    offsets_3d = np.array([p[1:] for _, pts in geometry.joints for p in pts], dtype=float)
    offsets_3d = offsets_3d.reshape(geometry.n_points, 3)
    point_index = np.array(order, dtype=np.int64)

    def run(q, v, state, record=True):
        forward_kinematics(model, data, q, v)
        if not aliased:
            feet.read()
        kernel(
            placements, twists, offsets_3d, first_point, point_index, state.anchor_x_m,
            state.in_contact, wrenches, forces_N, law,
        )  # fmt: skip
        if not aliased:
            feet.write()
        return forces_N.copy() if record else None

    return ContactStep(run, fext, geometry.n_points, False)


class _FootArrays:
    """The arrays the compiled contact kernels read and write, over Pinocchio's memory.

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
    [`step_contact_forces`][humanbody.contact.forces.step_contact_forces]).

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
    step = _build(body_model.model, data, geometry, contact_params)
    return step.fext, step(q, v, state)
