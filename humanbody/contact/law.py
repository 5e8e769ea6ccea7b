"""Soft ground contact: spring-dampers (linear, as in the paper, by default) at the soles.

Source: "An underactuated model of bipedal gait based on a biomechanical analysis",
equations 1 (vertical) and 2 (horizontal). Each contact point, at world position (x, y)
with velocity (ẋ, ẏ) and the ground at height y_g, feels

    F_y = −K_y·(y − y_g) − D_y·ẏ        while y < y_g, else 0            (eq. 1)
    F_x = −K_x·(x − x₀) − D_x·ẋ         while y < y_g, else 0            (eq. 2)

where x₀ (the anchor) is the point's x at touchdown, the first sample or step with
y < y_g; the anchor is forgotten at lift-off. K and D are the same for every point (as in
the paper): they are **per point**, so a foot flat on the ground with its 4 points has
4·K_y of vertical stiffness.

Decisions beyond the paper (documented here once, tested in ``tests/test_contact.py``):

- Adhesion (``clamp_adhesion=True`` by default). When a point rises fast, −K_y·depth − D_y·ẏ
  turns negative and the raw law would pull the foot into the ground. By default F_y is
  clamped at 0 (the ground can only push) and such an *unloaded* point carries no
  horizontal force either, because a contact without normal load transmits no friction.
  Its anchor is kept while it stays below the ground, so the paper's spring resumes if
  the point is loaded again. ``clamp_adhesion=False`` gives the raw, bilateral law.
- Friction (``friction_coefficient=μ``, default ``None`` = the paper's pure anchored
  spring). A spring anchored at touchdown brakes when the foot rolls over its toes and
  cannot make push-off force; with μ the point slips when |F_x| > μ·max(F_y, 0): then
  F_x = sign(F_x)·μ·max(F_y, 0) and the anchor moves so that the *spring* part alone
  equals that limit, x₀ = x + F_x/K_x, which bounds the stored elastic stretch by
  μ·F_y/K_x. The slip makes the law sequential in time. An unloaded point under friction
  thus has F_x = 0 and its anchor follows it.
- Contact is strict, y < y_g: a point exactly at the ground feels nothing (the forces are
  continuous there anyway, apart from the damper).
- Optional power-law vertical spring (``vertical_exponent=n``, default 1 = the paper's
  eq. 1, whose results are then bit for bit those of the linear law). With the depth
  δ = y_g − y and a reference depth δ₀ (``reference_depth_m``, default 1 cm),

      F_y = K_y·δ₀·(δ/δ₀)ⁿ − D_y·ẏ        while y < y_g, else 0

  δ₀ only sets the scale of K_y, which keeps its unit N/m (the force at depth δ₀ is
  K_y·δ₀, as in the linear law). For a fixed n the law stays linear in (K_y, D_y), so
  the variable-projection fit ([`tuning`][humanbody.dynamics.tuning]) is unchanged, with δ₀·(δ/δ₀)ⁿ
  as K_y's regressor ([`contact_force_basis`][humanbody.contact.law.contact_force_basis]). Caveats:
  this is **not the paper's law**. n < 1 softens the spring with depth, and its stiffness dF/dδ =
  n·K_y·(δ/δ₀)ⁿ⁻¹ is unbounded at touchdown (a stiff start for explicit integrators, which the
  forward simulation's step-size estimate, made for the linear K_y, does not see). On Winter's
  recorded stride n ≈ 0.6 fits the vertical reaction better (docs/inverse.md) because it
  compensates the kinematic errors of the model's rigid foot (millimetre errors in the heights of
  its sole points, [`tuning`][humanbody.dynamics.tuning]), not because it describes the heel pad's
  tissue, which stiffens with depth (its force-deformation curve is convex: Aerts et al. 1995, J.
  Biomech. 28, 1299-1308).

Two implementations share these rules and agree bit for bit on a sampled trajectory:
[`compute_contact_forces`][humanbody.contact.law.compute_contact_forces] (a whole trajectory,
vectorised over frames and points) and
[`step_contact_forces`][humanbody.contact.law.step_contact_forces] (one step of a forward
simulation, plain Python floats). The forward simulation's hot loop uses the same law fused with
the feet's kinematics, compiled (`humanbody.dynamics._kernels`), and so does
[`batch`][humanbody.dynamics.batch] for many rollouts at once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from .._validate import finite_array, finite_float, positive_float
from ..dynamics import _kernels
from ..exceptions import InputError

__all__ = [
    "DEFAULT_REFERENCE_DEPTH_M",
    "ContactBasis",
    "ContactForces",
    "ContactParams",
    "ContactState",
    "compute_contact_forces",
    "contact_force_basis",
    "point_forces_to_joint_forces",
    "step_contact_forces",
]

#: Reference depth δ₀ of the power-law vertical spring [m] (module docstring).
DEFAULT_REFERENCE_DEPTH_M = 0.01
_MAX_VERTICAL_EXPONENT = 3.0


def _vertical_law(exponent: object, reference_depth_m: object) -> tuple[float, float]:
    """Validated (n, δ₀) of the vertical spring: n in (0, 3], δ₀ > 0 [m]."""
    n = positive_float("vertical_exponent", exponent)
    if n > _MAX_VERTICAL_EXPONENT:
        raise InputError(
            f"vertical_exponent must be in (0, {_MAX_VERTICAL_EXPONENT:g}], got {exponent!r}"
        )
    return n, positive_float("reference_depth_m", reference_depth_m, "m")


def _power_spring(depth_m: np.ndarray, exponent: float, reference_depth_m: float) -> np.ndarray:
    """δ₀·(δ/δ₀)ⁿ [m], 0 where δ <= 0: K_y's regressor of the power law."""
    return reference_depth_m * (np.maximum(depth_m, 0.0) / reference_depth_m) ** exponent


#: Plausible ranges of the contact constants, per point, with the physical reason; a value
#: outside is a unit or sign mistake, not a floor (the ``--params`` files, the API).
CONTACT_RANGES = MappingProxyType(
    {
        # 1 N/m is humanbody.dynamics.tuning's floor: a point carrying 1 N per metre of slide is no
        # horizontal contact at all; the Winter fit with friction gives 23 N/m
        # (docs/inverse.md), μ doing the work. K_x = 0 has no slip law (x₀ = x + F_x/K_x).
        "K_x_N_per_m": (1.0, 1.0e7),
        # Below 100 N/m per point the 8 sole points carry a 700 N body only 0.9 m deep (a
        # leg's length): no contact. Above 1e7 N/m 4 points carry body weight less than
        # 0.1 mm deep (18 µm), far below the millimetre accuracy of the model's sole
        # heights: a unit mistake, not a floor (K = 1e12 gave reactions of 4.5e7 BW).
        # The same upper bound for K_x, also humanbody.dynamics.tuning's.
        "K_y_N_per_m": (1.0e2, 1.0e7),
        # 1e5 N·s/m is the critical damping 2·sqrt(K·m) of 250 kg on the stiffest allowed
        # spring (1e7 N/m): more is overdamped whatever K. 0 is valid (the Winter fit's D_y
        # is 0, docs/inverse.md).
        "D_x_Ns_per_m": (0.0, 1.0e5),
        "D_y_Ns_per_m": (0.0, 1.0e5),
        # The floor of the lab, in the world (lab) frame whose origin is on or near it: 10 m
        # away is a unit mistake (millimetres given as metres), not a floor.
        "ground_height_m": (-10.0, 10.0),
        # Wet ice is about 0.02-0.05 and rubber on dry concrete about 1; μ = 0 (no
        # horizontal force at all) is no floor anyone walks on; 3 is humanbody.dynamics.tuning's
        # upper bound.
        "friction_coefficient": (0.01, 3.0),
        # A depth the sole reaches: from 0.1 mm to 10 cm (deeper is sand, not a floor).
        "reference_depth_m": (1.0e-4, 0.1),
    }
)
_UNITS = MappingProxyType(
    {
        "K_x_N_per_m": "N/m",
        "K_y_N_per_m": "N/m",
        "D_x_Ns_per_m": "N·s/m",
        "D_y_Ns_per_m": "N·s/m",
        "ground_height_m": "m",
        "friction_coefficient": "",
        "reference_depth_m": "m",
    }
)
_REASONS = MappingProxyType(
    {
        "K_x_N_per_m": "per point; below 1 N/m is no horizontal contact, above 1e7 N/m a"
        " sole would hold body weight within 0.1 mm",
        "K_y_N_per_m": "per point; below 1e2 N/m the soles would sink a leg's length under"
        " body weight, above 1e7 N/m they would carry it within 0.1 mm",
        "D_x_Ns_per_m": "per point; 1e5 N·s/m overdamps 250 kg on the stiffest allowed spring",
        "D_y_Ns_per_m": "per point; 1e5 N·s/m overdamps 250 kg on the stiffest allowed spring",
        "ground_height_m": "the lab floor in the lab frame; 10 m away is a unit mistake",
        "friction_coefficient": "wet ice is about 0.02, rubber on dry concrete about 1",
        "reference_depth_m": "a depth a sole reaches on a floor",
    }
)


def _in_contact_range(field: str, value: object) -> float:
    """``value`` as a float within [`CONTACT_RANGES`][humanbody.contact.law.CONTACT_RANGES], else
    an error with the reason."""
    low, high = CONTACT_RANGES[field]
    unit = _UNITS[field]
    number = finite_float(field, value)
    if not low <= number <= high:
        raise InputError(
            f"{field} must be between {low:g} and {high:g}{(' ' + unit) if unit else ''}"
            f" ({_REASONS[field]}), got {value!r}"
        )
    return number


@dataclass(frozen=True)
class ContactParams:
    """Constants of the contact law, the same for every point (per point, not per foot).

    Every number is checked against the ranges of ``CONTACT_RANGES`` (bools and strings
    are not numbers); the physical reason of each range is in the error message and beside
    the constant.

    Attributes:
        K_x_N_per_m: Horizontal stiffness per point in [N/m], 1 to 1e7.
        K_y_N_per_m: Vertical stiffness per point in [N/m], 1e2 to 1e7.
        D_x_Ns_per_m: Horizontal damping per point in [N·s/m], 0 to 1e5.
        D_y_Ns_per_m: Vertical damping per point in [N·s/m], 0 to 1e5.
        ground_height_m: Height y_g of the ground in the world frame in [m], −10 to 10.
        friction_coefficient: Coulomb coefficient μ (0.01 to 3) of the slipping anchor, or
            ``None`` for the paper's pure anchored spring.
        clamp_adhesion: Clamp F_y at >= 0 and zero F_x of unloaded points.
        vertical_exponent: Exponent n in (0, 3] of the vertical spring; 1 is the paper's
            linear eq. 1, other values the power law of the module docstring (not the
            paper's law).
        reference_depth_m: Reference depth δ₀ of the power law in [m], 1e-4 to 0.1; it only
            sets the scale of K_y and has no effect when ``vertical_exponent`` is 1.
    """

    K_x_N_per_m: float
    K_y_N_per_m: float
    D_x_Ns_per_m: float
    D_y_Ns_per_m: float
    ground_height_m: float = 0.0
    friction_coefficient: float | None = None
    clamp_adhesion: bool = True
    vertical_exponent: float = 1.0
    reference_depth_m: float = DEFAULT_REFERENCE_DEPTH_M

    def __post_init__(self) -> None:
        checked = {
            name: _in_contact_range(name, getattr(self, name))
            for name in (
                "K_x_N_per_m",
                "K_y_N_per_m",
                "D_x_Ns_per_m",
                "D_y_Ns_per_m",
                "ground_height_m",
            )
        }
        if self.friction_coefficient is not None:
            checked["friction_coefficient"] = _in_contact_range(
                "friction_coefficient", self.friction_coefficient
            )
        if not isinstance(self.clamp_adhesion, bool | np.bool_):
            raise InputError(f"clamp_adhesion must be True or False, got {self.clamp_adhesion!r}")
        checked["clamp_adhesion"] = bool(self.clamp_adhesion)
        checked["vertical_exponent"], _ = _vertical_law(
            self.vertical_exponent, self.reference_depth_m
        )
        checked["reference_depth_m"] = _in_contact_range(
            "reference_depth_m", self.reference_depth_m
        )
        for name, value in checked.items():
            object.__setattr__(self, name, value)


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
    """Memory of [`step_contact_forces`][humanbody.contact.law.step_contact_forces]: mutable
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


def _trajectory_inputs(position_m: object, velocity_m_s: object) -> tuple[np.ndarray, ...]:
    position = finite_array("position_m", position_m, (None, None, 2))
    velocity = finite_array("velocity_m_s", velocity_m_s, (None, None, 2))
    if velocity.shape != position.shape:
        raise InputError(
            f"velocity_m_s must have the shape of position_m {position.shape},"
            f" got {velocity.shape}"
        )
    return position[..., 0], position[..., 1], velocity[..., 0], velocity[..., 1]


def _touchdown_anchors(x: np.ndarray, in_contact: np.ndarray) -> np.ndarray:
    """x at the start of the current contact interval (0 outside contact), no frame loop."""
    starts = in_contact.copy()
    starts[1:] &= ~in_contact[:-1]
    start_frame = np.where(starts, np.arange(x.shape[0])[:, None], 0)
    # Within an interval the latest start so far is the interval's own touchdown.
    latest_start = np.maximum.accumulate(start_frame, axis=0)
    return np.where(in_contact, np.take_along_axis(x, latest_start, axis=0), 0.0)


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
        [`ContactForces`][humanbody.contact.law.ContactForces]).
    """
    x, y, vx, vy = _trajectory_inputs(position_m, velocity_m_s)
    y_g, clamp, mu = params.ground_height_m, params.clamp_adhesion, params.friction_coefficient
    in_contact = y < y_g
    n, depth_0 = params.vertical_exponent, params.reference_depth_m
    if n == 1.0:
        spring = -params.K_y_N_per_m * (y - y_g)
    else:
        # The scalar power of the step laws (libm's pow), not numpy's vectorised one, which
        # may differ by an ulp: the two implementations then still agree bit for bit.
        ratio = (y_g - y[in_contact]) / depth_0
        powered = np.zeros_like(y)
        powered[in_contact] = [r**n for r in ratio.tolist()]
        spring = (params.K_y_N_per_m * depth_0) * powered
    f_y = np.where(in_contact, spring - params.D_y_Ns_per_m * vy, 0.0)
    unloaded = f_y < 0.0
    if clamp:
        f_y = np.where(unloaded, 0.0, f_y)
    slipping = np.zeros_like(in_contact)
    if mu is None:
        anchor = _touchdown_anchors(x, in_contact)
        f_x = -params.K_x_N_per_m * (x - anchor) - params.D_x_Ns_per_m * vx
        f_x = np.where(in_contact & ~(clamp & unloaded), f_x, 0.0)
    else:
        anchor, f_x, slipping = _friction_law(x, vx, f_y, in_contact, params)
    return ContactForces(np.stack([f_x, f_y], axis=-1), in_contact, anchor, unloaded, slipping)


def _friction_law(
    x: np.ndarray, vx: np.ndarray, f_y: np.ndarray, in_contact: np.ndarray, params: ContactParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Anchors [m], F_x [N] and slip flags of the slipping anchor, (n_frames, n_points).

    Slip moves the anchor, which changes later frames: the law is sequential in time. It
    runs point by point over the frames in contact, compiled
    (`humanbody.dynamics._kernels.slipping_anchor`); the products D_x·ẋ and μ·max(F_y, 0) are
    numpy's, the rest the arithmetic of
    [`step_contact_forces`][humanbody.contact.law.step_contact_forces], operation for
    operation, so the two agree bit for bit.
    """
    anchor, f_x = np.zeros_like(x), np.zeros_like(x)
    slipping = np.zeros(x.shape, dtype=bool)
    _kernels.slipping_anchor()(
        x,
        params.D_x_Ns_per_m * vx,
        params.friction_coefficient * np.maximum(f_y, 0.0),
        in_contact,
        params.K_x_N_per_m,
        anchor,
        f_x,
        slipping,
    )
    return anchor, f_x, slipping


def step_contact_forces(
    position_m: np.ndarray | Sequence[Sequence[float]],
    velocity_m_s: np.ndarray | Sequence[Sequence[float]],
    params: ContactParams,
    state: ContactState,
) -> np.ndarray:
    """One step of the contact law for a forward simulation; **updates ``state`` in place**.

    Plain Python floats inside (numpy is slower than scalars for 8 points): two
    ``tolist`` calls in, one array out. Inputs are not checked for NaN here (hot path).

    Args:
        position_m: World [x, y] of each point in [m], shape (n_points, 2).
        velocity_m_s: World [ẋ, ẏ] of each point in [m/s], shape (n_points, 2).
        params: Contact constants.
        state: Anchors and contact flags of the previous step, updated in place.

    Returns:
        Force [F_x, F_y] of the ground on each point in [N], shape (n_points, 2).
    """
    positions = position_m.tolist() if isinstance(position_m, np.ndarray) else position_m
    velocities = velocity_m_s.tolist() if isinstance(velocity_m_s, np.ndarray) else velocity_m_s
    n_points = len(state.in_contact)
    if len(positions) != n_points or len(velocities) != n_points:
        raise InputError(
            f"position_m and velocity_m_s must have {n_points} rows (the state's points),"
            f" got {len(positions)} and {len(velocities)}"
        )
    points = [(x, y, vx, vy) for (x, y), (vx, vy) in zip(positions, velocities, strict=True)]
    return np.array(_make_step_law(params)(points, state.anchor_x_m, state.in_contact))


def _make_step_law(params: ContactParams):
    """The law of [`step_contact_forces`][humanbody.contact.law.step_contact_forces] as a closure
    over ``params``' constants.

    The closure ``law(points, anchors, in_contact) -> [(F_x, F_y), ...]`` takes the points
    as ``(x, y, ẋ, ẏ)`` tuples of floats and updates ``anchors`` and ``in_contact`` (the
    arrays of a [`ContactState`][humanbody.contact.law.ContactState]) in place. It is the hot loop
    of the simulations that do not take the planar path (free-flyer and fixed bases, the power-law
    spring): constants are read once here, not once per point and step.
    """
    k_x, k_y = params.K_x_N_per_m, params.K_y_N_per_m
    d_x, d_y = params.D_x_Ns_per_m, params.D_y_Ns_per_m
    y_g, clamp, mu = params.ground_height_m, params.clamp_adhesion, params.friction_coefficient
    n, depth_0 = params.vertical_exponent, params.reference_depth_m
    power = n != 1.0
    k_y_depth_0 = k_y * depth_0
    copysign = math.copysign
    no_force = (0.0, 0.0)

    def law(points, anchors, contact):
        forces = []
        keep = forces.append
        for i, (x, y, vx, vy) in enumerate(points):
            if not y < y_g:
                anchors[i] = 0.0
                contact[i] = False
                keep(no_force)
                continue
            if not contact[i]:
                anchors[i] = x
                contact[i] = True
            if power:
                f_y = k_y_depth_0 * ((y_g - y) / depth_0) ** n - d_y * vy
            else:
                f_y = -k_y * (y - y_g) - d_y * vy
            unloaded = f_y < 0.0
            if clamp and unloaded:
                f_y = 0.0
            f_x = -k_x * (x - anchors[i]) - d_x * vx
            if mu is not None:
                limit = mu * max(f_y, 0.0)
                if abs(f_x) > limit:
                    f_x = copysign(limit, f_x)
                    anchors[i] = x + f_x / k_x
            elif clamp and unloaded:
                f_x = 0.0
            keep((f_x, f_y))
        return forces

    return law


def contact_force_basis(
    position_m: np.ndarray,
    velocity_m_s: np.ndarray,
    ground_height_m: float = 0.0,
    active: np.ndarray | None = None,
    vertical_exponent: float = 1.0,
    reference_depth_m: float = DEFAULT_REFERENCE_DEPTH_M,
) -> ContactBasis:
    """Regressors of eqs. 1–2 in K and D, for a variable-projection fit.

    Once the geometry and the contact intervals are fixed, the pure anchored spring is
    linear in (K_x, D_x) and (K_y, D_y). Clamping adhesion makes the law only piecewise
    linear: the set of unloaded points depends on K and D. Passing
    ``active = in_contact & ~unloaded`` from a
    [`compute_contact_forces`][humanbody.contact.law.compute_contact_forces] result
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
        The regressors (see [`ContactBasis`][humanbody.contact.law.ContactBasis]).
    """
    x, y, vx, vy = _trajectory_inputs(position_m, velocity_m_s)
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


def point_forces_to_joint_forces(
    model: pin.Model,
    data: pin.Data,
    frame_ids: Sequence[int],
    position_m: np.ndarray,
    force_N: np.ndarray,
) -> pin.StdVec_Force:
    """External forces at points → the ``fext`` list of ``pin.rnea`` / ``pin.aba``.

    Pinocchio's ``fext`` holds one ``pin.Force`` per joint expressed in that joint's
    LOCAL frame (whatever the convention argument). A force f at world point p on the body
    of joint i (placement oMi = (R, o)) is the local wrench f_local = Rᵀ·f,
    τ_local = Rᵀ·((p − o) × f). The caller must have run ``pin.forwardKinematics`` (and
    ``pin.updateFramePlacements`` if ``position_m`` comes from ``data.oMf``) for the
    current q: ``data.oMi`` is read, not computed.

    Args:
        model: The Pinocchio model (read only).
        data: Its data after forward kinematics.
        frame_ids: Frame of each point; its parent joint carries the force.
        position_m: World position of each point in [m], shape (n_points, 3).
        force_N: World force on each point in [N], shape (n_points, 3).

    Returns:
        ``model.njoints`` joint-local forces, zero on joints without points.
    """
    position = finite_array("position_m", position_m, (None, 3))
    force = finite_array("force_N", force_N, (position.shape[0], 3))
    if len(frame_ids) != position.shape[0]:
        raise InputError(
            f"frame_ids must have one id per point ({position.shape[0]}), got {len(frame_ids)}"
        )
    frames, n_frames = model.frames, model.nframes
    points_of: dict[int, list[int]] = {}
    for i, fid in enumerate(frame_ids):
        if not 0 <= int(fid) < n_frames:
            raise InputError(f"frame_ids must be in [0, {model.nframes}), got {fid!r}")
        points_of.setdefault(int(frames[int(fid)].parentJoint), []).append(i)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    # Plain floats: a handful of 3-vectors per joint, where numpy's per-call cost (np.cross
    # ≈ 15 µs) would dominate. Sums in world axes about the joint origin, then Rᵀ once.
    positions, forces = position.tolist(), force.tolist()
    for j, points in sorted(points_of.items()):
        placement = data.oMi[j]
        ox, oy, oz = placement.translation.tolist()
        f0 = f1 = f2 = t0 = t1 = t2 = 0.0
        for i in points:
            px, py, pz = positions[i]
            fx, fy, fz = forces[i]
            rx, ry, rz = px - ox, py - oy, pz - oz
            f0 += fx
            f1 += fy
            f2 += fz
            t0 += ry * fz - rz * fy
            t1 += rz * fx - rx * fz
            t2 += rx * fy - ry * fx
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = placement.rotation.tolist()
        fext[j] = pin.Force(
            np.array(
                [
                    r00 * f0 + r10 * f1 + r20 * f2,
                    r01 * f0 + r11 * f1 + r21 * f2,
                    r02 * f0 + r12 * f1 + r22 * f2,
                    r00 * t0 + r10 * t1 + r20 * t2,
                    r01 * t0 + r11 * t1 + r21 * t2,
                    r02 * t0 + r12 * t1 + r22 * t2,
                ]
            )
        )
    return fext
