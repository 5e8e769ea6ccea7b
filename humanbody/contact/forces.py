"""The contact law applied: along a sampled trajectory, or one step of a simulation.

[`compute_contact_forces`][humanbody.contact.forces.compute_contact_forces] runs the law of
[`law`][humanbody.contact.law] over a whole trajectory (every point starting out of contact) and
returns the forces with their contact masks and anchors
([`ContactForces`][humanbody.contact.forces.ContactForces]);
[`step_contact_forces`][humanbody.contact.forces.step_contact_forces] is one step of a forward
simulation, with the anchors kept in a [`ContactState`][humanbody.contact.forces.ContactState].
Both are compiled loops over the one statement
([`compute_point_force`][humanbody.contact.law.compute_point_force]).

Examples:
    >>> import numpy as np
    >>> from humanbody.contact.params import ContactParams
    >>> params = ContactParams(3e4, 5e4, 300.0, 700.0)
    >>> depth = np.array([[[0.0, 0.01]], [[0.0, -0.01]], [[0.0, -0.02]]])  # one point sinks
    >>> compute_contact_forces(depth, np.zeros_like(depth), params).force_N[:, 0, 1].round(6)
    array([   0.,  500., 1000.])
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._validate import finite_array
from ..exceptions import InputError
from . import kernels
from .params import ContactParams

__all__ = ["ContactForces", "ContactState", "compute_contact_forces", "step_contact_forces"]


@dataclass(frozen=True)
class ContactForces:
    """Contact forces over a trajectory; arrays are (n_frames, n_points[, 2]), world frame.

    Attributes:
        force_N: Force [F_x, F_y] of the ground on each point in [N].
        in_contact: Whether the point is below the ground (y < y_g).
        anchor_x_m: Anchor x₀ in [m] where in contact, 0 elsewhere.
        unloaded: In contact with a raw vertical force < 0 (where the clamp acts).
        slipping: Friction limited the horizontal force (always False without μ).
    """

    force_N: np.ndarray
    in_contact: np.ndarray
    anchor_x_m: np.ndarray
    unloaded: np.ndarray
    slipping: np.ndarray

    def __post_init__(self) -> None:
        shape = self.in_contact.shape
        if self.force_N.shape != (*shape, 2) or any(
            a.shape != shape for a in (self.anchor_x_m, self.unloaded, self.slipping)
        ):
            raise InputError(
                f"ContactForces arrays disagree in shape: in_contact {shape},"
                f" force_N {self.force_N.shape}"
            )

    def force_per_foot_N(self, points_per_foot: int = 4) -> np.ndarray:
        """Sum the forces of consecutive groups of points (right heel→toe, left heel→toe).

        Returns:
            Force per foot in [N], shape (n_frames, n_feet, 2).
        """
        n_frames, n_points = self.in_contact.shape
        if points_per_foot < 1 or n_points % points_per_foot:
            raise InputError(
                f"points_per_foot must be >= 1 and divide n_points = {n_points},"
                f" got {points_per_foot!r}"
            )
        return self.force_N.reshape(n_frames, -1, points_per_foot, 2).sum(axis=2)


@dataclass(slots=True)
class ContactState:
    """Memory of [`step_contact_forces`][humanbody.contact.forces.step_contact_forces]: mutable
    scratch space, like ``pin.Data``.

    ``step_contact_forces`` updates it in place. Take a `copy` before the stages of a
    multi-stage integrator so that the anchors advance once per step. Sequences given are
    stored as numpy arrays, which the compiled simulation step updates in place.

    Attributes:
        anchor_x_m: Anchor x₀ per point in [m] (0 when not in contact), float array.
        in_contact: Whether each point was below the ground at the last step, bool array.
    """

    anchor_x_m: np.ndarray
    in_contact: np.ndarray

    def __post_init__(self) -> None:
        self.anchor_x_m = np.array(self.anchor_x_m, dtype=float)
        self.in_contact = np.array(self.in_contact, dtype=bool)
        if self.anchor_x_m.ndim != 1 or self.anchor_x_m.shape != self.in_contact.shape:
            raise InputError(
                f"anchor_x_m (shape {self.anchor_x_m.shape}) and in_contact (shape"
                f" {self.in_contact.shape}) must be 1-D with one entry per point"
            )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ContactState):
            return NotImplemented
        return np.array_equal(self.anchor_x_m, other.anchor_x_m) and np.array_equal(
            self.in_contact, other.in_contact
        )

    __hash__ = None  # mutable

    @classmethod
    def initial(cls, n_points: int) -> ContactState:
        """State with no point in contact (no anchor yet)."""
        return cls(np.zeros(n_points), np.zeros(n_points, dtype=bool))

    def copy(self) -> ContactState:
        """Independent copy of the state."""
        return ContactState(self.anchor_x_m, self.in_contact)


def _trajectory_inputs(position_m: object, velocity_m_s: object) -> tuple[np.ndarray, np.ndarray]:
    """Validated (n_frames, n_points, 2) positions [m] and velocities [m/s]."""
    position = finite_array("position_m", position_m, (None, None, 2))
    velocity = finite_array("velocity_m_s", velocity_m_s, (None, None, 2))
    if velocity.shape != position.shape:
        raise InputError(
            f"velocity_m_s must have the shape of position_m {position.shape},"
            f" got {velocity.shape}"
        )
    return position, velocity


def compute_contact_forces(
    position_m: np.ndarray, velocity_m_s: np.ndarray, params: ContactParams
) -> ContactForces:
    """Contact forces along a sampled trajectory, every point starting out of contact.

    Args:
        position_m: World [x, y] of each point in [m], shape (n_frames, n_points, 2).
        velocity_m_s: World [ẋ, ẏ] of each point in [m/s], same shape.
        params: Contact constants.

    Returns:
        Forces, contact masks and anchors (see
        [`ContactForces`][humanbody.contact.forces.ContactForces]).
    """
    position, velocity = _trajectory_inputs(position_m, velocity_m_s)
    shape = position.shape[:2]
    force = np.zeros((*shape, 2))
    in_contact, unloaded, slipping = (np.zeros(shape, dtype=bool) for _ in range(3))
    anchor = np.zeros(shape)
    kernels.trajectory()(
        position, velocity, kernels.law_constants(params), force, in_contact, anchor, unloaded,
        slipping,
    )  # fmt: skip
    return ContactForces(force, in_contact, anchor, unloaded, slipping)


def step_contact_forces(
    position_m: np.ndarray | Sequence[Sequence[float]],
    velocity_m_s: np.ndarray | Sequence[Sequence[float]],
    params: ContactParams,
    state: ContactState,
) -> np.ndarray:
    """One step of the contact law for a forward simulation; **updates ``state`` in place**.

    Inputs are not checked for NaN here (a point at NaN is out of contact).

    Args:
        position_m: World [x, y] of each point in [m], shape (n_points, 2).
        velocity_m_s: World [ẋ, ẏ] of each point in [m/s], shape (n_points, 2).
        params: Contact constants.
        state: Anchors and contact flags of the previous step, updated in place.

    Returns:
        Force [F_x, F_y] of the ground on each point in [N], shape (n_points, 2).

    Examples:
        >>> state = ContactState.initial(1)
        >>> params = ContactParams(3e4, 5e4, 300.0, 700.0)
        >>> round(float(step_contact_forces([[0.0, -0.01]], [[0.0, 0.0]], params, state)[0, 1]), 6)
        500.0
        >>> step_contact_forces([[0.002, -0.01]], [[0.0, 0.0]], params, state).round(6).tolist()
        [[-60.0, 500.0]]
    """
    position = np.asarray(position_m, dtype=float)
    velocity = np.asarray(velocity_m_s, dtype=float)
    n_points = len(state.in_contact)
    if position.shape != (n_points, 2) or velocity.shape != (n_points, 2):
        raise InputError(
            f"position_m and velocity_m_s must have {n_points} rows (the state's points)"
            f" of [x, y], got shapes {position.shape} and {velocity.shape}"
        )
    forces = np.zeros((n_points, 2))
    kernels.step_points()(
        position, velocity, state.anchor_x_m, state.in_contact, forces,
        kernels.law_constants(params),
    )  # fmt: skip
    return forces
