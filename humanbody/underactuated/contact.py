"""The ground contact of the underactuated model: which feet touch, where their sole points are,
and the nominal contact constants.

The contact law itself is [`humanbody.contact.law`][humanbody.contact.law]; this module only
chooses its inputs. [`build_contact_body`][humanbody.underactuated.contact.build_contact_body]
keeps the contact points of the feet that may touch the ground (the stance foot in single
support) and moves them by the tuned sole offsets;
[`nominal_contact`][humanbody.underactuated.contact.nominal_contact] puts the ground where the
stance foot carries the load the trial measured at the start, so that a simulation starts without
a drop.

Examples:
    >>> from humanbody.model.load import load_model
    >>> from humanbody.model.subjects import winter_subject
    >>> from humanbody.io.winter import winter_stride_trajectory
    >>> body = load_model(winter_subject())
    >>> contact = nominal_contact(body, winter_stride_trajectory(body))
    >>> contact.K_y_N_per_m, contact.D_y_Ns_per_m
    (50000.0, 100.0)
    >>> tuple(build_contact_body(body, ("right",)).contact_frame_ids)
    ('right',)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from .._validate import nonnegative_float, one_of, positive_float
from ..contact.params import ContactParams
from ..exceptions import InputError
from ..model.load import BodyModel
from ..trial.phases import ROSE_GAMBLE_PHASES
from ..trial.record import Trial
from ..trial.trajectory import Trajectory
from .config import SIDES
from .reference import resolve_trial, state_at_cycle, trial_vertical_loads_N

__all__ = [
    "NOMINAL_DAMPING_NS_PER_M",
    "NOMINAL_STIFFNESS_N_PER_M",
    "build_contact_body",
    "nominal_contact",
    "sole_offsets_array",
]

NOMINAL_STIFFNESS_N_PER_M = 5.0e4
"""Nominal contact stiffness K per point [N/m]."""
NOMINAL_DAMPING_NS_PER_M = 100.0
"""Nominal contact damping D per point [N·s/m], limited by the explicit integrator
(``docs/forward.md``: D = 10³ needs h ≤ 2·10⁻⁴ s on the light foot)."""


def sole_offsets_array(sole_offsets_m: object) -> np.ndarray:
    """The (x, y) offsets of the 4 sole points (heel → toe) in the foot SCS [m], (4, 2): from
    ``None`` (zeros), (4,) (y only) or (4, 2).

    Raises:
        InputError: Another shape or a non-finite value.
    """
    if sole_offsets_m is None:
        return np.zeros((4, 2))
    offsets = np.asarray(sole_offsets_m, dtype=float)
    if offsets.shape == (4,):
        offsets = np.stack([np.zeros(4), offsets], axis=1)
    if offsets.shape != (4, 2) or not np.all(np.isfinite(offsets)):
        raise InputError(
            "sole_offsets_m must be finite with shape (4,) (y) or (4, 2) ((x, y) in the foot"
            f" SCS, heel → toe) [m], got shape {offsets.shape}"
        )
    return offsets


def build_contact_body(
    body: BodyModel, sides: Sequence[str] = SIDES, sole_offsets_m: np.ndarray | None = None
) -> BodyModel:
    """A copy of the body whose contact points are those of ``sides``, moved by offsets.

    [`simulate`][humanbody.dynamics.forward.simulate] puts the contact on every point of
    ``body.contact_frame_ids``; this copy keeps only the feet that may touch the ground and
    moves each sole point by its (x, y) offset in the foot SCS (as
    [`fit_contact`][humanbody.tuning.fit.fit_contact] tunes them). The original model is
    not changed.

    Args:
        body: The body.
        sides: Feet that keep their contact points.
        sole_offsets_m: Offsets of the 4 points (heel → toe) [m], (4, 2) or (4,) for y.

    Returns:
        The new body (its own ``pin.Model``).
    """
    if not isinstance(body, BodyModel):
        raise InputError(f"body must be a humanbody BodyModel, got {type(body).__name__}")
    sides = tuple(sides)
    for side in sides:
        if side not in body.contact_frame_ids:
            raise InputError(f"sides must be among {tuple(body.contact_frame_ids)}, got {side!r}")
    offsets = sole_offsets_array(sole_offsets_m)
    model = pin.Model(body.model)
    for side in sides:
        ids = body.contact_frame_ids[side]
        if len(ids) != len(offsets):
            raise InputError(f"the {side} foot has {len(ids)} contact points, offsets 4")
        for fid, (dx, dy) in zip(ids, offsets, strict=True):
            frame = model.frames[fid]
            placement = frame.placement.copy()
            placement.translation = placement.translation + np.array([dx, dy, 0.0])
            frame.placement = placement
            model.frames[fid] = frame
    return BodyModel(
        model,
        body.base,
        body.urdf_text,
        {side: body.contact_frame_ids[side] for side in sides},
        body.body_mass_kg,
    )


def nominal_contact(
    body: BodyModel,
    trajectory: Trajectory,
    *,
    stance_side: str = "right",
    at_pct: float = ROSE_GAMBLE_PHASES.opposite_toe_off_pct,
    trial: Trial | None = None,
    stiffness_N_per_m: float = NOMINAL_STIFFNESS_N_PER_M,
    damping_Ns_per_m: float = NOMINAL_DAMPING_NS_PER_M,
    sole_offsets_m: np.ndarray | None = None,
    friction_coefficient: float | None = None,
) -> ContactParams:
    """A contact whose ground carries, at ``at_pct``, the vertical force the trial measured.

    The ground height y_g solves Σᵢ K·max(y_g − yᵢ, 0) = F_y(at_pct) over the stance foot's
    sole points yᵢ in the trajectory's state there (F_y: the trial's measured vertical force
    on that foot, interpolated in its cycle %; for Winter's stride table A.5, the left foot's
    the right's half a stride later). The foot then "just touches" with the load it has, so
    the simulation starts without a drop.

    Args:
        body: The planar model.
        trajectory: The reference motion (the trial's, or one in the same cycle %).
        stance_side: The loaded foot.
        at_pct: Where [%].
        trial: The trial whose reaction sets the load; default Winter's stride
            ([`load_winter_trial`][humanbody.io.winter.load_winter_trial], loaded only then).
        stiffness_N_per_m: K_x = K_y per point [N/m].
        damping_Ns_per_m: D_x = D_y per point [N·s/m].
        sole_offsets_m: Sole offsets
            ([`build_contact_body`][humanbody.underactuated.contact.build_contact_body]).
        friction_coefficient: μ of the slipping anchor
            ([`ContactParams`][humanbody.contact.params.ContactParams]), or ``None`` for the
            paper's pure anchored spring.

    Returns:
        The contact constants (adhesion clamped).
    """
    one_of("stance_side", stance_side, SIDES)
    k = positive_float("stiffness_N_per_m", stiffness_N_per_m, "N/m")
    d = nonnegative_float("damping_Ns_per_m", damping_Ns_per_m, "N·s/m")
    trial = resolve_trial(body, trial)
    q, _ = state_at_cycle(body, trajectory, at_pct)
    contact_body = build_contact_body(body, (stance_side,), sole_offsets_m)
    model = contact_body.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    heights = np.sort(
        [data.oMf[f].translation[1] for f in contact_body.contact_frame_ids[stance_side]]
    )
    pct, loads = trial_vertical_loads_N(trial)
    load = float(np.interp(at_pct, pct, loads[stance_side]))
    if load <= 0.0:
        raise InputError(
            f"the {stance_side} foot carries no load at {at_pct:g} % of the cycle (F_y ="
            f" {load:.3g} N in trial {trial.name!r}): choose a time in its stance"
        )
    # Piecewise linear in y_g: add the points from the lowest until the load is reached.
    for n in range(1, len(heights) + 1):
        ground = (load / k + heights[:n].sum()) / n
        if n == len(heights) or ground <= heights[n]:
            break
    return ContactParams(
        k, k, d, d, ground_height_m=float(ground), friction_coefficient=friction_coefficient
    )
