"""The path-corrected contact model: the paper's linear law on a foot path corrected within
marker error, tuned against the reactions, the centre of pressure and the joint moments.

[`fit_corrected_contact`][humanbody.tuning.corrected.fit_corrected_contact] runs two stages
on one objective ([`tuning_problem`][humanbody.tuning.problem], weights in
[`CorrectedContactOptions`][humanbody.tuning.corrected.CorrectedContactOptions]):

1. the linear law's constants and sole offsets ([`fit_contact`][humanbody.tuning.fit.fit_contact],
   the pure anchored spring, no friction: linear in K and D) with the moments and the
   centre of pressure in the objective;
2. from its sole points, the foot-path correction with the constants
   ([`fit_path_correction`][humanbody.tuning.path_correction.fit_path_correction]), from
   ``correction_starts`` starts (no correction, then random ones), the lowest objective kept.

The moments in the objective are the right leg's against the reference's by default, or
any legs' over their own samples (``leg_moments``: a trial's both legs, each over its
foot's stance).

Its reactions are then applied as one wrench per foot (the force at its centre of pressure on
the ground line, or a couple where it carries less than 1 N) to
[`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics], whose torques and root
residual are what every other model is measured by. The figures are in docs/inverse.md.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .._validate import float_in_range, nonnegative_float
from ..compare import GaitReference
from ..contact.params import ContactParams
from ..dynamics.inverse import (
    FOOT_SIDES,
    InverseDynamicsResult,
    compute_measured_reactions,
    inverse_dynamics,
)
from ..dynamics.stride_kinematics import StrideKinematics, compute_stride_kinematics
from ..exceptions import InputError
from ..model.load import BodyModel
from ..trial.record import FootReaction
from ..trial.trajectory import Trajectory
from .fit import ContactFit, ContactFitOptions, fit_contact
from .path_correction import PathCorrection, PathCorrectionOptions, fit_path_correction
from .problem import JOINTS, ContactFitProblem, LegMoments
from .search import _MIN_STIFFNESS_N_PER_M

__all__ = [
    "CorrectedContactFit",
    "CorrectedContactOptions",
    "fit_corrected_contact",
    "fit_corrected_geometry",
]

_LOADED_N = 1.0
"""A foot's vertical force above which its reaction is applied at its centre of pressure
[N] (the threshold of [`FootReaction`][humanbody.trial.record.FootReaction])."""


@dataclass(frozen=True)
class CorrectedContactOptions:
    """The objective and the correction of the path-corrected model.

    Attributes:
        moment_weight: Weight w in [0, 1] of the joint moments against the ground
            reactions.
        cop_weight: Weight (>= 0) of the centre-of-pressure rows.
        correction: The correction's shape and fit.
        n_starts: Starts of the linear stage's geometry search.
        correction_starts: Starts (>= 1) of the correction's fit, the lowest objective kept
            (the fit has local minima, docs/inverse.md): no correction, then random ones.
        start_spread: The random starts' coefficients, uniform within ± this fraction of
            their bounds (in (0, 1]).
        seed: Seed (>= 0) of the random starts.

    Examples:
        >>> options = CorrectedContactOptions()
        >>> options.moment_weight, options.cop_weight, options.correction.max_shift_m
        (0.1, 0.1, 0.005)
        >>> options.correction_starts, options.start_spread
        (4, 0.5)
    """

    moment_weight: float = 0.1
    cop_weight: float = 0.1
    correction: PathCorrectionOptions = field(default_factory=PathCorrectionOptions)
    n_starts: int = 3
    correction_starts: int = 4
    start_spread: float = 0.5
    seed: int = 0

    def __post_init__(self) -> None:
        float_in_range("moment_weight", self.moment_weight, 0.0, 1.0)
        nonnegative_float("cop_weight", self.cop_weight)
        if not isinstance(self.correction, PathCorrectionOptions):
            raise InputError(
                f"correction must be PathCorrectionOptions, got {type(self.correction).__name__}"
            )
        for name, least in (("n_starts", 1), ("correction_starts", 1), ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise InputError(f"{name} must be an integer >= {least}, got {value!r}")
        if float_in_range("start_spread", self.start_spread, 0.0, 1.0) == 0.0:
            raise InputError("start_spread must be in (0, 1], got 0")


@dataclass(frozen=True, eq=False)
class CorrectedContactFit:
    """The path-corrected contact and what it gives.

    Attributes:
        params: The linear law's constants (ground at y = 0, no friction).
        sole_offsets_m: (x, y) offsets of the 4 sole points (heel → toe) in the foot SCS [m],
            (4, 2), the same on both feet.
        correction: The fitted foot-path correction.
        start: The linear stage (the same objective, no correction), or ``None`` for
            constants given
            ([`fit_corrected_geometry`][humanbody.tuning.corrected.fit_corrected_geometry]).
        result: Inverse dynamics with the model's reactions.
        cost: The objective at the optimum (without the correction's ridge).
        n_evaluations: Residual evaluations of the correction's least squares, all
            starts: the differences' Jacobian columns included, one per exact Jacobian.
        wall_time_s: Wall-clock time of both stages [s].
        start_costs: The objective reached from each start of the correction's fit
            (``correction_starts``), in order; ``cost`` is the lowest.
    """

    params: ContactParams
    sole_offsets_m: np.ndarray
    correction: PathCorrection
    start: ContactFit | None
    result: InverseDynamicsResult
    cost: float
    n_evaluations: int
    wall_time_s: float
    start_costs: tuple[float, ...] = ()


def _reactions(problem: ContactFitProblem, geo: dict, kd: np.ndarray, kin: StrideKinematics):
    """Each foot's modelled reaction on all n samples as a ``FootReaction``: force at its
    centre of pressure on the ground line (y = 0), or at the world origin with the couple
    where it carries less than ``_LOADED_N``. Samples outside the fit (the closing sample of
    a periodic stride) repeat the first, the point carried along with the foot (one stride
    ahead)."""
    rows, n = problem.rows, kin.n_samples
    reactions = {}
    for side in FOOT_SIDES:
        g = geo[side]
        active = g["touching"] & (kd[2] * g["ay"] + kd[3] * g["by"] >= 0.0)
        fx = np.where(active, kd[0] * g["ax"] + kd[1] * g["bx"], 0.0)
        fy = np.where(active, kd[2] * g["ay"] + kd[3] * g["by"], 0.0)
        force = np.stack([fx.sum(axis=1), fy.sum(axis=1)], axis=1)
        moment = (g["px"] * fy - g["py"] * fx).sum(axis=1)  # about the world origin
        loaded = force[:, 1] > _LOADED_N
        cop_x = np.where(loaded, moment / np.where(loaded, force[:, 1], 1.0), 0.0)
        full = np.zeros((3, n, 3))  # force, point, moment
        full[0, rows, :2] = force
        full[1, rows, 0] = cop_x
        full[2, rows, 2] = np.where(loaded, 0.0, moment)
        if not rows.all():
            if not kin.periodic:
                raise InputError("a recorded stretch must fit every sample")
            full[:, ~rows] = full[:, :1]
            origin = np.asarray(kin.applied_motion[side].origin_m)
            full[1, ~rows, 0] += origin[~rows, 0] - origin[0, 0]
        reactions[side] = FootReaction(full[0], full[1], full[2])
    return reactions


def fit_corrected_contact(
    body: BodyModel,
    trajectory: Trajectory,
    reference: GaitReference,
    measured_reactions: Mapping[str, FootReaction],
    options: CorrectedContactOptions | None = None,
    *,
    left_foot: str = "model",
    kinematics: StrideKinematics | None = None,
    leg_moments: Mapping[str, LegMoments] | None = None,
) -> CorrectedContactFit:
    """Tune the path-corrected contact (module docstring).

    Examples:
        >>> from humanbody import load_model, load_winter, winter_reference, winter_subject
        >>> from humanbody import winter_stride_trajectory
        >>> from humanbody.io.winter import load_winter_trial
        >>> gait, body = load_winter(), load_model(winter_subject())
        >>> stride = winter_stride_trajectory(body, gait)
        >>> quick = CorrectedContactOptions(
        ...     n_starts=1, correction=PathCorrectionOptions(n_nodes=6, max_evaluations=2)
        ... )
        >>> fit = fit_corrected_contact(
        ...     body, stride, winter_reference(gait, stride), load_winter_trial(body).reactions,
        ...     quick, left_foot="shifted_right",
        ... )
        >>> bool(abs(fit.correction.per_sample["right"][:, 0]).max() <= 0.005)
        True

    Args:
        body: A planar model.
        trajectory: The motion (as for ``fit_contact``).
        reference: The reactions and moments on its samples (a
            [`GaitReference`][humanbody.compare.GaitReference]).
        measured_reactions: ``"right"``/``"left"`` → the measured reactions (a trial's
            ``reactions``): their centres of pressure.
        options: The objective and the correction; default ``CorrectedContactOptions()``.
        left_foot: As for ``fit_contact``.
        kinematics: Precomputed kinematics of the motion (its ``left_foot`` wins).
        leg_moments: The legs whose moments enter the objective (a trial's both legs, each
            over its own stance); default the right leg against ``reference``'s moments.

    Returns:
        The fitted model with its inverse dynamics.
    """
    started = time.perf_counter()
    options = _checked(options)
    kin = kinematics or compute_stride_kinematics(body, trajectory, left_foot=left_foot)
    point = compute_measured_reactions(measured_reactions, kin)[1]
    linear = ContactFitOptions(
        moment_weight=options.moment_weight,
        cop_weight=options.cop_weight,
        friction=False,
        n_starts=options.n_starts,
    )
    start = fit_contact(
        body,
        trajectory,
        reference,
        linear,
        kinematics=kin,
        cop_point_m=point,
        leg_moments=leg_moments,
    )
    local = kin.sole_points_m + start.sole_offsets_m
    fitted = _fit(body, kin, reference, point, local, options, None, leg_moments)
    return _result(body, trajectory, kin, start, fitted, started)


def fit_corrected_geometry(
    body: BodyModel,
    trajectory: Trajectory,
    reference: GaitReference,
    measured_reactions: Mapping[str, FootReaction],
    params: ContactParams,
    options: CorrectedContactOptions | None = None,
    *,
    left_foot: str = "model",
    kinematics: StrideKinematics | None = None,
    leg_moments: Mapping[str, LegMoments] | None = None,
) -> CorrectedContactFit:
    """The path-corrected model with given constants (e.g. tuned on another walk): the
    sole points' depths (from the model's own sole put on the floor, x offsets zero) and
    the path correction fitted, K and D held (the cross-validation of docs/inverse.md).

    Args:
        body: A planar model.
        trajectory: The motion.
        reference: Its reactions and moments.
        measured_reactions: Its measured reactions (their centres of pressure).
        params: The constants held (linear law; friction and exponent are not used).
        options: The objective and the correction (``n_starts`` unused).
        left_foot: As for ``fit_contact``.
        kinematics: Precomputed kinematics of the motion.
        leg_moments: As for ``fit_corrected_contact``.

    Returns:
        The model (``start`` is ``None``).
    """
    started = time.perf_counter()
    options = _checked(options)
    if not isinstance(params, ContactParams):
        raise InputError(f"params must be ContactParams, got {type(params).__name__}")
    kin = kinematics or compute_stride_kinematics(body, trajectory, left_foot=left_foot)
    point = compute_measured_reactions(measured_reactions, kin)[1]
    kd = np.array(
        [params.K_x_N_per_m, params.D_x_Ns_per_m, params.K_y_N_per_m, params.D_y_Ns_per_m]
    )
    # Sunk so that two points carry the body weight, within 1 mm–2 cm: a start in contact.
    depth = float(np.clip(reference.body_weight_N / (2.0 * kd[2]), 0.001, 0.02))
    local = _sole_on_the_floor(kin, depth)
    fitted = _fit(body, kin, reference, point, local, options, kd, leg_moments)
    return _result(body, trajectory, kin, None, fitted, started)


def _sole_on_the_floor(kin: StrideKinematics, depth_m: float) -> np.ndarray:
    """The model's sole points (4, 2) in the foot SCS, each moved along the SCS's y so that
    its lowest height over the right foot's motion is ``depth_m`` below the floor (y = 0):
    where the depth search starts when nothing was fitted on this walk (a marker-driven
    sole can float centimetres above its floor)."""
    local = np.array(kin.sole_points_m, dtype=float)
    world_y = kin.contact_motion["right"].points(local)[0][..., 1]  # (n, 4)
    local[:, 1] -= world_y.min(axis=0) + depth_m
    return local


def _checked(options: CorrectedContactOptions | None) -> CorrectedContactOptions:
    options = CorrectedContactOptions() if options is None else options
    if not isinstance(options, CorrectedContactOptions):
        raise InputError(f"options must be CorrectedContactOptions, got {type(options).__name__}")
    return options


def _fit(body, kin, reference, point, local, options, fixed_kd, leg_moments) -> tuple:
    """The correction stage from every start, the lowest objective kept: the problem, the
    correction, kd, the sole points, the geometry, the cost, the residual evaluations and
    the cost of every start."""
    tau_free = {j: kin.tau_free[:, body.v_index(f"right_{j}")] for j in JOINTS}
    cop = {"cop_weight": options.cop_weight, "cop_point_m": point, "leg_moments": leg_moments}
    forces = ContactFitProblem(kin, reference, tau_free, 0.0, 0.0, **cop)
    problem = ContactFitProblem(kin, reference, tau_free, options.moment_weight, 0.0, **cop)
    n_variables = 6 * options.correction.n_nodes + (0 if fixed_kd is None else 4)
    rng = np.random.default_rng(options.seed)
    spread = options.start_spread
    starts = [None] + [
        rng.uniform(-spread, spread, n_variables) for _ in range(options.correction_starts - 1)
    ]
    best, costs, n_evaluations = None, [], 0
    for initial in starts:
        # A continuation: the correction for the reactions and the centre of pressure first
        # (a smooth start), then the whole objective from there.
        if options.moment_weight > 0.0:
            *_, n_first, initial = fit_path_correction(
                forces, kin, local, options.correction, fixed_kd=fixed_kd, initial=initial
            )
            n_evaluations += n_first
        fitted = fit_path_correction(
            problem, kin, local, options.correction, fixed_kd=fixed_kd, initial=initial
        )
        n_evaluations += fitted[5]
        costs.append(fitted[4])
        if best is None or fitted[4] < best[4]:
            best = fitted
    correction, kd, points, geo, cost, _, _ = best
    return problem, correction, kd, points, geo, cost, n_evaluations, tuple(costs)


def _result(body, trajectory, kin, start, fitted, started_s) -> CorrectedContactFit:
    """The fitted model with the inverse dynamics of its reactions."""
    problem, correction, kd, points, geo, cost, n_evaluations, start_costs = fitted
    params = ContactParams(
        K_x_N_per_m=max(float(kd[0]), _MIN_STIFFNESS_N_PER_M),
        K_y_N_per_m=max(float(kd[2]), _MIN_STIFFNESS_N_PER_M),
        D_x_Ns_per_m=float(kd[1]),
        D_y_Ns_per_m=float(kd[3]),
    )
    reactions = _reactions(problem, geo, kd, kin)
    result = inverse_dynamics(
        body, trajectory, measured_grf=reactions, left_foot=kin.left_foot, periodic=kin.periodic
    )
    return CorrectedContactFit(
        params=params,
        sole_offsets_m=points - np.asarray(kin.sole_points_m),
        correction=correction,
        start=start,
        result=result,
        cost=cost,
        n_evaluations=n_evaluations,
        wall_time_s=time.perf_counter() - started_s,
        start_costs=start_costs,
    )
