"""The contact law as regressors in its constants: the linear form the tuning fits.

Once the geometry and the contact intervals are fixed, the pure anchored spring of
[`law`][humanbody.contact.law] (no friction) is linear in (K_x, D_x) and (K_y, D_y), for any
fixed vertical exponent n. [`contact_force_basis`][humanbody.contact.basis.contact_force_basis]
gives those regressors along a sampled trajectory, for the variable-projection fit of
[`tuning`][humanbody.tuning.fit]; ``tests/test_contact.py`` checks that they reproduce
[`compute_contact_forces`][humanbody.contact.forces.compute_contact_forces].

Examples:
    >>> import numpy as np
    >>> from humanbody.contact.params import ContactParams
    >>> depth = np.array([[[0.0, 0.01]], [[0.0, -0.01]]])  # one point, above then 1 cm deep
    >>> basis = contact_force_basis(depth, np.zeros_like(depth))
    >>> basis.force_N(ContactParams(3e4, 5e4, 300.0, 700.0))[:, 0].round(6).tolist()
    [[0.0, 0.0], [0.0, 500.0]]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import finite_float
from ..exceptions import InputError
from .forces import _trajectory_inputs
from .params import DEFAULT_REFERENCE_DEPTH_M, ContactParams, _vertical_law

__all__ = ["ContactBasis", "contact_force_basis"]


@dataclass(frozen=True)
class ContactBasis:
    """Regressors of the pure anchored, unclamped law: F_x = x_regressor @ [K_x, D_x] and
    F_y = y_regressor @ [K_y, D_y], each regressor (n_frames, n_points, 2).

    Attributes:
        x_regressor: Columns [−(x − x₀), −ẋ] in [m], [m/s] on active points, 0 elsewhere.
        y_regressor: Columns [−(y − y_g), −ẏ] in [m], [m/s] on active points, 0 elsewhere;
            with a vertical exponent n ≠ 1 the first is δ₀·(δ/δ₀)ⁿ, δ = y_g − y.
        in_contact: Geometric contact y < y_g, which fixes the anchors.
        anchor_x_m: Anchor x₀ in [m] where in contact, 0 elsewhere.
    """

    x_regressor: np.ndarray
    y_regressor: np.ndarray
    in_contact: np.ndarray
    anchor_x_m: np.ndarray

    def force_N(self, params: ContactParams) -> np.ndarray:
        """Forces [F_x, F_y] in [N] of the law with ``params``' K and D (the vertical law
        is the basis's own: ``params.vertical_exponent`` is not read here)."""
        f_x = self.x_regressor @ np.array([params.K_x_N_per_m, params.D_x_Ns_per_m])
        f_y = self.y_regressor @ np.array([params.K_y_N_per_m, params.D_y_Ns_per_m])
        return np.stack([f_x, f_y], axis=-1)


def _power_spring(depth_m: np.ndarray, exponent: float, reference_depth_m: float) -> np.ndarray:
    """δ₀·(δ/δ₀)ⁿ [m], 0 where δ <= 0: K_y's regressor of the power law."""
    return reference_depth_m * (np.maximum(depth_m, 0.0) / reference_depth_m) ** exponent


def _touchdown_anchors(x: np.ndarray, in_contact: np.ndarray) -> np.ndarray:
    """x at the start of the current contact interval (0 outside contact), no frame loop."""
    starts = in_contact.copy()
    starts[1:] &= ~in_contact[:-1]
    start_frame = np.where(starts, np.arange(x.shape[0])[:, None], 0)
    # Within an interval the latest start so far is the interval's own touchdown.
    latest_start = np.maximum.accumulate(start_frame, axis=0)
    return np.where(in_contact, np.take_along_axis(x, latest_start, axis=0), 0.0)


def contact_force_basis(
    position_m: np.ndarray,
    velocity_m_s: np.ndarray,
    ground_height_m: float = 0.0,
    active: np.ndarray | None = None,
    vertical_exponent: float = 1.0,
    reference_depth_m: float = DEFAULT_REFERENCE_DEPTH_M,
) -> ContactBasis:
    """Regressors of eqs. 1–2 in K and D, for a variable-projection fit.

    Clamping adhesion makes the law only piecewise linear: the set of unloaded points
    depends on K and D. Passing ``active = in_contact & ~unloaded`` from a
    [`compute_contact_forces`][humanbody.contact.forces.compute_contact_forces] result
    reproduces the clamped forces of those very K, D exactly, and approximates them
    nearby. Friction is not linear and has no basis.

    Args:
        position_m: World [x, y] of each point in [m], shape (n_frames, n_points, 2).
        velocity_m_s: World [ẋ, ẏ] of each point in [m/s], same shape.
        ground_height_m: Ground height y_g in [m].
        active: Optional bool mask (n_frames, n_points) of the points whose force counts;
            default the geometric contact y < y_g. Anchors always come from geometric
            touchdown.
        vertical_exponent: Exponent n in (0, 3] of the vertical spring (1: eq. 1).
        reference_depth_m: Reference depth δ₀ > 0 of the power law in [m].

    Returns:
        The regressors (see [`ContactBasis`][humanbody.contact.basis.ContactBasis]).
    """
    position, velocity = _trajectory_inputs(position_m, velocity_m_s)
    x, y, vx, vy = position[..., 0], position[..., 1], velocity[..., 0], velocity[..., 1]
    y_g = finite_float("ground_height_m", ground_height_m)
    n, depth_0 = _vertical_law(vertical_exponent, reference_depth_m)
    in_contact = y < y_g
    if active is None:
        active = in_contact
    else:
        active = np.asarray(active)
        if active.dtype != bool or active.shape != in_contact.shape:
            raise InputError(
                f"active must be a bool array of shape {in_contact.shape},"
                f" got {active.dtype} {active.shape}"
            )
    anchor = _touchdown_anchors(x, in_contact)
    on = active[..., None]
    x_regressor = np.where(on, np.stack([-(x - anchor), -vx], axis=-1), 0.0)
    spring = -(y - y_g) if n == 1.0 else _power_spring(y_g - y, n, depth_0)
    y_regressor = np.where(on, np.stack([spring, -vy], axis=-1), 0.0)
    return ContactBasis(x_regressor, y_regressor, in_contact, anchor)
