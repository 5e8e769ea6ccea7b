"""A small, smooth, bounded correction of each foot's prescribed path, fitted with the contact
constants: the contact model that reduces the residuals as residual-reduction tools do.

The model's feet follow a chain of fixed segment lengths driven by skin markers, which the
contact law reads to the millimetre: a foot whose markers hardly slide leaves a spring
anchored at touchdown with almost no displacement, so the anchored law cannot brake in
loading response (docs/inverse.md). Residual-reduction tools (OpenSim's RRA) move the
kinematics within their measurement error until the dynamics agree; here the correction moves
the **contact points** only: each foot's SCS (its origin and pitch) is displaced, where the
contact law is evaluated and where its forces act, by

    Δx(u), Δy(u), Δθ(u) = Σₖ cₖ·β₃(N·u − k)

with u the phase of the motion in [0, 1], β₃ the cardinal cubic B-spline and N
(``n_nodes``) coefficients per channel and foot: periodic over the stride for a cyclic
motion (the warm-up stride sees the same correction), open for a recorded stretch. A cubic
B-spline lies within the hull of its coefficients, so bounding the coefficients bounds the
correction: |Δx|, |Δy| ≤ ``max_shift_m`` (a few millimetres, the size of skin-marker error at
the foot) and |Δθ| ≤ ``max_rotation_rad`` (a degree or two), everywhere. Its rates enter the
points' velocities (Δẋ = Σ cₖ·β₃′·N/T, T the motion's duration). The segments' kinematics
are left as measured, so the joint torques see the corrected reactions at the corrected
points: the correction is an error of the foot's path as the contact sees it, not a new
motion.

[`fit_path_correction`][humanbody.tuning.path_correction.fit_path_correction] fits the
coefficients with the constants by variable projection: for given coefficients the sole
points' regressors are those of [`ContactFitProblem`][humanbody.tuning.problem.ContactFitProblem]
on the corrected path and (K_x, D_x, K_y, D_y) come from its non-negative least squares; the
coefficients, scaled by their bounds, by a least squares plus a ridge ``regularization`` ·
mean((c/bound)²) that keeps the correction as small as the fit allows. Its Jacobian
(``jacobian``) is by default exact for the contact sets of the iterate
([`path_jacobian`][humanbody.tuning.path_jacobian]: which points touch, their touchdown
samples, which carry force and kd's support held fixed), or scipy's forward differences.
The optimiser (``method``, [`METHODS`][humanbody.tuning.path_correction.METHODS]):
Levenberg-Marquardt with the bounds as a steep penalty on the excess, then a clip; scipy's
bounded trust region on the bounds themselves; or that trust region, then
Levenberg-Marquardt from where it stops (the default with the exact Jacobian). With the
exact Jacobian Levenberg-Marquardt alone stops on a kink of the piecewise-smooth objective
(a touchdown that moves by a sample) at a higher objective, where the trust region goes on
(docs/inverse.md); the trust region alone stalls on the nearly collinear x and pitch
channels of the smooth round trip of ``tests/test_path_correction.py``, where
Levenberg-Marquardt's damping does not, hence the two in turn. With differences
Levenberg-Marquardt is the default: their 1 % step sees the trend through the objective's
steps. The differences' columns, scipy's own steps, are evaluated in one batch: the
corrected paths, their geometry, the rows summed over the sole points and the inner
problems of all the columns at once
([`solve_geometry_batch`][humanbody.tuning.problem.ContactFitProblem.solve_geometry_batch]).

Examples:
    >>> basis, rate = spline_basis(np.array([0.0, 0.25, 0.5]), 4, periodic=True)
    >>> basis.sum(axis=1).round(12).tolist()  # a partition of unity on the period
    [1.0, 1.0, 1.0]
    >>> rate.sum(axis=1).round(12).tolist()  # so a constant correction has no rate
    [0.0, 0.0, 0.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .._validate import float_in_range, nonnegative_float, one_of, positive_float
from ..dynamics.stride_kinematics import FOOT_SIDES, StrideKinematics
from ..exceptions import InputError
from .path_jacobian import geometry_tangent, projection_tangent, rows_tangent
from .problem import ContactFitProblem

__all__ = [
    "CHANNELS",
    "JACOBIANS",
    "METHODS",
    "SOLE_DEPTH_RANGE_M",
    "PathCorrection",
    "PathCorrectionOptions",
    "correct_problem_motion",
    "fit_path_correction",
    "spline_basis",
]

_SQRT_EPS = float(np.sqrt(np.finfo(float).eps))
"""scipy's default relative difference step, where a relative step of |z| vanishes."""
_BOUND_PENALTY = 10.0
"""Weight of the excess of a coefficient over its bound in the least squares: a 1 % excess
costs 1e-2², as much as a 1 % BW error of every reaction."""
METHODS = ("lm", "trf", "trf-lm")
"""The optimisers of the correction: Levenberg-Marquardt with the bounds as a penalty,
scipy's bounded trust region (``"trf"``) on the bounds themselves, or the trust region and
then Levenberg-Marquardt from its end (``"trf-lm"``)."""
JACOBIANS = ("exact", "finite-difference")
"""The Jacobians of the correction's least squares: the exact derivative for the contact
sets of the point
([`path_jacobian`][humanbody.tuning.path_jacobian]), or scipy's forward differences."""
CHANNELS = ("x", "y", "pitch")
"""The corrected coordinates of a foot's SCS: its origin's world x and y, and its pitch."""
SOLE_DEPTH_RANGE_M = 0.03
"""How far the sole points' depths may move from their start when the constants are held
fixed [m]: the spread of the depths the linear fits find on Winter's and subject01's feet."""


def _beta3(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cardinal cubic B-spline β₃(t) (support [−2, 2]) and its derivative."""
    a = np.abs(t)
    inner, outer = a < 1.0, (a >= 1.0) & (a < 2.0)
    value = np.where(inner, 2.0 / 3.0 - a**2 + 0.5 * a**3, 0.0)
    value = np.where(outer, (2.0 - a) ** 3 / 6.0, value)
    slope = np.where(inner, -2.0 * t + 1.5 * t * a, 0.0)
    slope = np.where(outer, -np.sign(t) * (2.0 - a) ** 2 / 2.0, slope)
    return value, slope


def spline_basis(
    phase: np.ndarray, n_nodes: int, *, periodic: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Uniform cubic B-spline basis at phases u in [0, 1], and its derivative d/du.

    Args:
        phase: Phases u [-], (n,).
        n_nodes: Coefficients N (>= 4).
        periodic: Nodes k/N on a period of 1 (u and u + 1 alike); else nodes k/(N − 1)
            spanning [0, 1].

    Returns:
        Basis (n, N) and its derivative with respect to u (n, N).
    """
    u = np.asarray(phase, dtype=float)[:, None]
    k = np.arange(n_nodes)[None, :]
    if periodic:
        t = n_nodes * u - k
        t = (t + n_nodes / 2.0) % n_nodes - n_nodes / 2.0  # the nearest period
        value, slope = _beta3(t)
        return value, slope * n_nodes
    value, slope = _beta3((n_nodes - 1) * u - k)
    return value, slope * (n_nodes - 1)


@dataclass(frozen=True)
class PathCorrectionOptions:
    """How the foot-path correction is shaped and fitted.

    Attributes:
        n_nodes: B-spline coefficients per channel and foot (>= 4); over a 1.1 s stride 12
            nodes are 90 ms apart, slower than the loading response's 100 ms.
        max_shift_m: Bound of the origin's correction in x and y [m].
        max_rotation_rad: Bound of the pitch correction [rad].
        regularization: Weight (>= 0) of mean((c/bound)²) added to the objective.
        max_evaluations: Iterations of the least squares (>= 1): scipy's ``max_nfev`` (its
            residual evaluations, the Jacobian's columns not counted) is this times the
            number of variables + 1.
        difference_step: Relative finite-difference step of the Jacobian (in (0, 0.1]),
            scipy's ``diff_step`` rule: the step of a search variable z (the correction over
            its bound) is this times |z|, and √ε·max(1, |z|) at z = 0. The default 1 %
            (up to 50 µm near the bounds) spans several samples' worth of the touchdowns
            that a vertical correction moves, so the Jacobian sees the trend through the
            cost's steps; a smooth problem takes a smaller one. (A step of 1 % of the
            bounds at every z instead stops early, at twice the cost, on Winter's stride.)
        method: The optimiser ([`METHODS`][humanbody.tuning.path_correction.METHODS]);
            default (``None``) the one that reaches deeper minima with ``jacobian``: the
            bounded trust region then Levenberg-Marquardt (``"trf-lm"``) with the exact
            Jacobian, Levenberg-Marquardt with differences (docs/inverse.md).
        jacobian: The least squares' Jacobian
            ([`JACOBIANS`][humanbody.tuning.path_correction.JACOBIANS]); ``difference_step``
            serves ``"finite-difference"`` only.

    Examples:
        >>> options = PathCorrectionOptions()
        >>> options.n_nodes, options.max_shift_m, round(math.degrees(options.max_rotation_rad), 3)
        (12, 0.005, 2.0)
        >>> PathCorrectionOptions(n_nodes=2)
        Traceback (most recent call last):
        ...
        humanbody.exceptions.InputError: n_nodes must be an integer >= 4, got 2
    """

    n_nodes: int = 12
    max_shift_m: float = 0.005
    max_rotation_rad: float = math.radians(2.0)
    regularization: float = 1e-4
    max_evaluations: int = 60
    difference_step: float = 1e-2
    method: str | None = None
    jacobian: str = "exact"

    def __post_init__(self) -> None:
        for name, least in (("n_nodes", 4), ("max_evaluations", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < least:
                raise InputError(f"{name} must be an integer >= {least}, got {value!r}")
        object.__setattr__(self, "max_shift_m", positive_float("max_shift_m", self.max_shift_m))
        object.__setattr__(
            self, "max_rotation_rad", positive_float("max_rotation_rad", self.max_rotation_rad)
        )
        object.__setattr__(
            self, "regularization", nonnegative_float("regularization", self.regularization)
        )
        object.__setattr__(
            self,
            "difference_step",
            float_in_range("difference_step", self.difference_step, 0.0, 0.1),
        )
        if self.difference_step == 0.0:
            raise InputError("difference_step must be in (0, 0.1], got 0")
        one_of("jacobian", self.jacobian, JACOBIANS)
        if self.method is None:
            object.__setattr__(self, "method", "trf-lm" if self.jacobian == "exact" else "lm")
        one_of("method", self.method, METHODS)

    @property
    def bounds(self) -> np.ndarray:
        """The bound of each channel ([`CHANNELS`][humanbody.tuning.path_correction.CHANNELS]):
        [m, m, rad], (3,)."""
        return np.array([self.max_shift_m, self.max_shift_m, self.max_rotation_rad])


@dataclass(frozen=True, eq=False)
class PathCorrection:
    """A fitted foot-path correction on a motion's samples.

    Attributes:
        coefficients: ``"right"``/``"left"`` → B-spline coefficients (n_nodes, 3): Δx [m],
            Δy [m], Δθ [rad].
        periodic: Whether the spline is periodic over the stride.
        per_sample: ``"right"``/``"left"`` → the correction (Δx [m], Δy [m], Δθ [rad]) at the
            motion's samples, (n, 3).
    """

    coefficients: dict
    periodic: bool
    per_sample: dict

    def max_abs(self) -> dict[str, float]:
        """The largest correction over the samples and both feet: ``max_shift_x_m``,
        ``max_shift_y_m``, ``max_rotation_deg`` (degrees: an output)."""
        stacked = np.abs(np.concatenate([self.per_sample[s] for s in FOOT_SIDES]))
        peak = stacked.max(axis=0)
        return {
            "max_shift_x_m": float(peak[0]),
            "max_shift_y_m": float(peak[1]),
            "max_rotation_deg": math.degrees(float(peak[2])),
        }

    def rms(self) -> dict[str, float]:
        """The RMS correction over the samples and both feet: ``rms_shift_x_m``,
        ``rms_shift_y_m``, ``rms_rotation_deg``."""
        stacked = np.concatenate([self.per_sample[s] for s in FOOT_SIDES])
        value = np.sqrt(np.mean(stacked**2, axis=0))
        return {
            "rms_shift_x_m": float(value[0]),
            "rms_shift_y_m": float(value[1]),
            "rms_rotation_deg": math.degrees(float(value[2])),
        }


def _phases(kin: StrideKinematics) -> tuple[np.ndarray, np.ndarray, float, bool]:
    """Phase u of every contact-motion sample (warm-up first) and of every motion sample,
    the motion's duration T [s] and whether it is periodic."""
    time_s = np.asarray(kin.time_s, dtype=float)
    duration = float(time_s[-1] - time_s[0])
    u = (time_s - time_s[0]) / duration
    if kin.n_warmup:
        # The warm-up stride is the stride without its closing sample, one stride earlier.
        return np.concatenate([u[: kin.n_warmup], u]), u, duration, True
    return u, u, duration, False


def _path_bases(kin: StrideKinematics, n_nodes: int) -> tuple:
    """The spline's basis and rate at the contact motion's samples, its basis at the
    motion's samples, and the motion's duration T [s]: fixed for a motion, so computed once
    per fit."""
    u_contact, u_samples, duration, periodic = _phases(kin)
    basis, rate = spline_basis(u_contact, n_nodes, periodic=periodic)
    basis_samples = spline_basis(u_samples, n_nodes, periodic=periodic)[0]
    return basis, rate, basis_samples, duration


def _shifts(coefficients: np.ndarray, bases: tuple) -> tuple:
    """A foot's correction (…, n_contact, 3) and its rate on the contact motion's samples,
    and the correction on the motion's samples, from its coefficients (…, n_nodes, 3)."""
    basis, rate, basis_samples, duration = bases
    c = np.asarray(coefficients, dtype=float)
    return basis @ c, rate @ c / duration, basis_samples @ c


def correct_problem_motion(
    problem: ContactFitProblem,
    kin: StrideKinematics,
    coefficients: dict,
    n_nodes: int,
    *,
    bases: tuple | None = None,
) -> tuple[dict, tuple, dict]:
    """The feet's corrected motion in the layouts of ``problem.contact`` and
    ``problem.left_applied`` (for ``problem.geometry``), and the correction per sample.

    Args:
        problem: The tuning problem of ``kin``.
        kin: The motion's kinematics.
        coefficients: ``"right"``/``"left"`` → (…, n_nodes, 3) coefficients [m, m, rad]
            (leading dimensions: a batch of corrections, carried by every output).
        n_nodes: Coefficients per channel.
        bases: ``_path_bases(kin, n_nodes)``, when already computed.

    Returns:
        The contact motion per foot, the left foot's applied motion, and per foot the
        correction at the motion's samples (…, n, 3).
    """
    bases = _path_bases(kin, n_nodes) if bases is None else bases
    contact, per_sample = {}, {}
    for side in FOOT_SIDES:
        shift, shift_rate, per_sample[side] = _shifts(coefficients[side], bases)
        m = kin.contact_motion[side]
        pitch = np.asarray(m.pitch_rad) + shift[..., 2]
        contact[side] = (
            m.origin_m[:, :1] + shift[..., :1],
            m.origin_m[:, 1:] + shift[..., 1:2],
            np.cos(pitch)[..., None],
            np.sin(pitch)[..., None],
            m.origin_velocity_m_s[:, :1] + shift_rate[..., :1],
            m.origin_velocity_m_s[:, 1:] + shift_rate[..., 1:2],
            (np.asarray(m.angular_velocity_rad_s) + shift_rate[..., 2])[..., None],
        )
    rows = problem.rows
    applied = kin.applied_motion["left"]
    shift = per_sample["left"][..., rows, :]
    pitch = np.asarray(applied.pitch_rad)[rows] + shift[..., 2]
    left_applied = (
        applied.origin_m[rows, :1] + shift[..., :1],
        applied.origin_m[rows, 1:] + shift[..., 1:2],
        np.cos(pitch)[..., None],
        np.sin(pitch)[..., None],
    )
    return contact, left_applied, per_sample


def _difference_steps(z: np.ndarray, relative_step: float) -> np.ndarray:
    """The forward-difference steps of scipy's ``least_squares`` with ``diff_step``
    (``scipy.optimize._numdiff``'s 2-point rule): ``relative_step``·|z| signed as z (+ at
    0), or √ε·max(1, |z|) where that step vanishes; returned as the steps actually taken,
    (z + h) − z, which the differences divide by."""
    sign = np.where(z >= 0.0, 1.0, -1.0)
    h = relative_step * sign * np.abs(z)
    h = np.where((z + h) - z == 0.0, _SQRT_EPS * sign * np.maximum(1.0, np.abs(z)), h)
    return (z + h) - z


class _Objective:
    """The least squares of ``fit_path_correction`` on one problem: the residuals of a batch
    of search variables z (the correction over its bounds, then with ``fixed_kd`` the sole
    depths over ``SOLE_DEPTH_RANGE_M``) and their Jacobian, exact or by differences."""

    def __init__(self, problem, kin, local, options, fixed_kd) -> None:
        self.problem, self.kin, self.local, self.options = problem, kin, local, options
        self.fixed_kd = fixed_kd
        self.n, self.bounds = options.n_nodes, options.bounds
        self.size = 2 * self.n * 3
        self.n_depths = 0 if fixed_kd is None else 4
        self.total = self.size + self.n_depths
        self.ridge = math.sqrt(options.regularization / self.size)
        self.bases = _path_bases(kin, self.n)

    def unpack(self, z: np.ndarray) -> tuple[dict, np.ndarray]:
        """Coefficients per foot (C, n, 3) and sole points ((4, 2), or (C, 4, 2) when
        fitted) of a batch of search variables (C, total)."""
        c = z[:, : self.size].reshape(-1, 2, self.n, 3) * self.bounds
        points = self.local
        if self.n_depths:
            points = np.repeat(self.local[None], z.shape[0], axis=0)
            points[..., 1] += z[:, self.size :] * SOLE_DEPTH_RANGE_M
        return {side: c[:, i] for i, side in enumerate(FOOT_SIDES)}, points

    def motion(self, z: np.ndarray) -> tuple:
        """The sole points, the contact motion and the left foot's applied motion of z."""
        coefficients, points = self.unpack(z)
        contact, left_applied, _ = correct_problem_motion(
            self.problem, self.kin, coefficients, self.n, bases=self.bases
        )
        return points, contact, left_applied

    def geometry(self, z: np.ndarray) -> dict:
        return self.problem.geometry(*self.motion(z))

    def solve(self, geo: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Residuals (C, m), kd (C, 4), costs (C,), the rows A (C, m, 4) and the points that
        carry force (per foot, (C, n_rows, P))."""
        problem = self.problem
        if self.fixed_kd is None:
            matrix, kd, cost, active = problem.solve_geometry_rows(geo)
        else:
            problem.n_evaluations += geo["right"]["touching"].shape[0]
            active = problem.loaded(geo, self.fixed_kd)
            matrix = problem.point_rows(geo, active, summed=True)
            kd = np.broadcast_to(self.fixed_kd, (matrix.shape[0], 4))
            r = matrix @ self.fixed_kd - problem.target
            return r, kd, np.sum(r**2, axis=1), matrix, active
        r = (matrix @ kd[..., None])[..., 0] - problem.target
        return r, kd, cost, matrix, active

    def penalties(self, z: np.ndarray) -> np.ndarray:
        beyond = _BOUND_PENALTY * np.maximum(np.abs(z) - 1.0, 0.0)
        return np.concatenate([self.ridge * z[:, : self.size], beyond], axis=1)

    def residuals(self, z: np.ndarray) -> np.ndarray:
        """The residual vectors of a batch of search variables (C, total) → (C, m)."""
        return np.concatenate([self.solve(self.geometry(z))[0], self.penalties(z)], axis=1)

    def difference_jacobian(self, z: np.ndarray) -> np.ndarray:
        """scipy's forward differences (``diff_step``), every column evaluated in one
        batch with the point itself."""
        step = _difference_steps(z, self.options.difference_step)
        values = self.residuals(np.vstack([z, z + np.diag(step)]))
        return (values[1:] - values[0]).T / step

    def directions(self) -> tuple[dict, tuple, np.ndarray | None]:
        """The changes of the contact motion, of the left foot's applied motion and of the
        sole depths per unit change of each search variable (V = total directions)."""
        eye = np.eye(self.total)
        unit = eye[:, : self.size].reshape(self.total, 2, self.n, 3) * self.bounds
        d_contact, per_sample = {}, {}
        for i, side in enumerate(FOOT_SIDES):
            shift, rate, per_sample[side] = _shifts(unit[:, i], self.bases)
            d_contact[side] = tuple(shift[..., j : j + 1] for j in range(3)) + tuple(
                rate[..., j : j + 1] for j in range(3)
            )
        left = per_sample["left"][:, self.problem.rows]
        d_left = tuple(left[..., j : j + 1] for j in range(3))
        d_depth = eye[:, self.size :] * SOLE_DEPTH_RANGE_M if self.n_depths else None
        return d_contact, d_left, d_depth

    def exact_jacobian(self, z: np.ndarray) -> np.ndarray:
        """The Jacobian at one z, (m, total): the chain of ``path_jacobian`` with the
        contact sets, the loaded points and kd's support of z held fixed."""
        z = z[None]
        points, contact, left_applied = self.motion(z)
        geo = self.problem.geometry(points, contact, left_applied)
        r, kd, _, matrix, active = self.solve(geo)
        d_contact, d_left, d_depth = self.directions()
        d_geo = geometry_tangent(
            self.problem, points, contact, left_applied, d_contact, d_left, d_depth
        )
        d_matrix = rows_tangent(self.problem, geo, d_geo, active)
        if self.fixed_kd is None:
            d_r = projection_tangent(matrix[0], kd[0], r[0], d_matrix)
        else:
            d_r = d_matrix @ self.fixed_kd
        d_ridge = self.ridge * np.eye(self.size, self.total)
        beyond = np.abs(z[0]) > 1.0
        d_beyond = np.diag(np.where(beyond, _BOUND_PENALTY * np.sign(z[0]), 0.0))
        return np.concatenate([d_r.T, d_ridge, d_beyond])


def fit_path_correction(
    problem: ContactFitProblem,
    kin: StrideKinematics,
    local: np.ndarray,
    options: PathCorrectionOptions | None = None,
    *,
    fixed_kd: np.ndarray | None = None,
    initial: np.ndarray | None = None,
) -> tuple[PathCorrection, np.ndarray, np.ndarray, dict, float, int, np.ndarray]:
    """Fit the correction's coefficients with (K_x, D_x, K_y, D_y) for fixed sole points
    (module docstring), or, with ``fixed_kd``, with the sole points' depths for fixed
    constants (constants carried over from another walk).

    Args:
        problem: The tuning problem (its weights are the objective's).
        kin: Its kinematics.
        local: The sole points in the foot SCS [m], (4, 2) (e.g. a linear fit's).
        options: The correction's shape and fit; default ``PathCorrectionOptions()``.
        fixed_kd: [K_x, D_x, K_y, D_y] held fixed; the 4 sole points' y in the foot SCS
            are then fitted too, within ``SOLE_DEPTH_RANGE_M`` of ``local``'s.
        initial: The search variables to start from (a previous call's last output, for a
            continuation over weights); default zeros (no correction).

    Returns:
        The correction, kd = [K_x, D_x, K_y, D_y], the sole points (4, 2) [m], the geometry
        on the corrected path (``problem.geometry``'s output), the objective without the
        ridge, the residual evaluations (a differences' Jacobian counts its columns, an
        exact Jacobian one: its solve at the point) and the search
        variables (the correction over its bounds, in [−1, 1]).
    """
    options = PathCorrectionOptions() if options is None else options
    if not isinstance(options, PathCorrectionOptions):
        raise InputError(f"options must be PathCorrectionOptions, got {type(options).__name__}")
    local = np.asarray(local, dtype=float)
    if fixed_kd is not None:
        fixed_kd = np.asarray(fixed_kd, dtype=float)
        if fixed_kd.shape != (4,) or not np.all(np.isfinite(fixed_kd)) or (fixed_kd < 0).any():
            raise InputError(f"fixed_kd must be 4 finite values >= 0, got {fixed_kd!r}")
    objective = _Objective(problem, kin, local, options, fixed_kd)
    jacobian = {
        "exact": objective.exact_jacobian,
        "finite-difference": objective.difference_jacobian,
    }[options.jacobian]
    total = objective.total
    start = np.zeros(total) if initial is None else np.asarray(initial, dtype=float)
    if start.shape != (total,):
        raise InputError(f"initial must have {total} values, got shape {start.shape}")
    before = problem.n_evaluations
    z = start
    for method in options.method.split("-"):
        bounded = {} if method == "lm" else {"bounds": (-1.0, 1.0)}
        z = least_squares(
            lambda z: objective.residuals(z[None])[0],
            np.clip(z, -1.0, 1.0) if bounded else z,
            jac=jacobian,
            # Counts the residual evaluations, not the Jacobian's columns.
            max_nfev=options.max_evaluations * (total + 1),
            method=method,
            **bounded,
        ).x
    z = np.clip(z, -1.0, 1.0)  # the bounds exactly (the penalty leaves a sliver)
    geo = objective.geometry(z[None])
    _, kd, cost, _, _ = objective.solve(geo)
    n_evaluations = problem.n_evaluations - before
    coefficients, points = objective.unpack(z[None])
    coefficients = {side: c[0] for side, c in coefficients.items()}
    points = points[0] if objective.n_depths else points
    geo = {side: {key: value[0] for key, value in g.items()} for side, g in geo.items()}
    per_sample = correct_problem_motion(
        problem, kin, coefficients, options.n_nodes, bases=objective.bases
    )[2]
    correction = PathCorrection(coefficients, bool(kin.n_warmup), per_sample)
    return correction, kd[0].copy(), points, geo, float(cost[0]), n_evaluations, z
