"""Fit the underactuated model by least-squares shooting, or evaluate given parameters.

[`fit_underactuated`][humanbody.underactuated.fit.fit_underactuated] runs a bounded
least-squares shooting (``scipy.optimize.least_squares``, trust-region reflective) on the
residuals of a [`ShootingProblem`][humanbody.underactuated.shooting.ShootingProblem]. It starts
from inverse-dynamics torques with the trial's measured ground reactions, averaged per step
interval, and passive constants fitted to them by linear least squares; further starts perturb
them. A stride is fitted over a growing horizon first (``docs/forward.md``). The options are one
[`FitOptions`][humanbody.underactuated.fit.FitOptions];
[`evaluate_underactuated`][humanbody.underactuated.fit.evaluate_underactuated] simulates given
parameters with the same options and computes the same metrics.

Examples:
    >>> from humanbody.model.load import load_model
    >>> from humanbody.model.subjects import winter_subject
    >>> from humanbody.io.winter import winter_stride_trajectory
    >>> body = load_model(winter_subject())
    >>> stride = winter_stride_trajectory(body)
    >>> quick = FitOptions(n_starts=1, max_iterations=1, n_workers=1)
    >>> result = fit_underactuated(body, stride, options=quick)
    >>> result.n_starts, result.n_iterations, result.metrics["upright"]
    (1, 1, True)
    >>> again = evaluate_underactuated(body, stride, result.params)
    >>> round(again.cost / result.cost, 9)
    1.0
"""

from __future__ import annotations

import itertools
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .._validate import one_of, positive_float
from ..contact.params import ContactParams
from ..dynamics.forward import INTEGRATORS, PassiveJoint
from ..exceptions import FitError, InputError
from ..model.load import BodyModel
from ..trial.record import Trial
from ..trial.trajectory import Trajectory
from .config import (
    DEFAULT_DT_S,
    PassiveElastic,
    StepActuated,
    UnderactuatedConfig,
    UnderactuatedParams,
    positive_int,
)
from .contact import nominal_contact
from .evaluator import JACOBIANS, JacobianEvaluator, forked_pool
from .reference import resolve_trial
from .result import UnderactuatedResult, build_result
from .shooting import FAILED_RESIDUAL, PARAMETER_SCALE, ResidualWeights, ShootingProblem

__all__ = ["FitOptions", "default_weights", "evaluate_underactuated", "fit_underactuated"]


@dataclass(frozen=True)
class FitOptions:
    """How to integrate, weigh and fit: the options of
    [`fit_underactuated`][humanbody.underactuated.fit.fit_underactuated] (and of
    [`evaluate_underactuated`][humanbody.underactuated.fit.evaluate_underactuated], which uses
    ``dt_s``, ``integrator`` and ``weights``).

    Attributes:
        dt_s: Integration step [s], > 0.
        integrator: ``"semi-implicit-euler"`` or ``"rk4"``.
        n_starts: Starts, >= 1: the inverse-dynamics guess, then seeded perturbations of it
            (levels ± 10 % ± 5 % of the joint's largest, stiffness × 2^±½, rest ± 2°).
        max_iterations: Residual evaluations of the final (all-parameter, whole-interval)
            least squares per start, at most (scipy's ``max_nfev``; its tolerances stop it
            sooner). The default lets the single-support fit converge (≈ 110–130 evaluations
            over 3 starts): a fit cut short lands wherever its last step left it, which
            rounding-level changes move (``docs/validation.md``).
        jacobian: ``"exact"`` (the rollout's forward sensitivity), ``"finite-difference"``
            (one rollout per parameter), or ``None``: exact where the problem supports it
            (semi-implicit Euler and RK4 on a planar body), finite differences otherwise
            ([`JacobianEvaluator`][humanbody.underactuated.evaluator.JacobianEvaluator]).
        n_workers: ABA threads of the finite-difference Jacobian's batch of rollouts, or
            processes for them where the batch does not apply
            ([`JacobianEvaluator`][humanbody.underactuated.evaluator.JacobianEvaluator]);
            with the exact Jacobian, forked processes that fit the starts side by side (the
            same fit as one after another); ``None``: min(2, cpu count); 1 runs everything
            in this process.
        weights: The residual weights; ``None``: ``ResidualWeights()`` in single support,
            and for a stride config the same without the ground reaction and the dense
            velocities (``grf_weight_per_bw=0``, ``dense_velocity_weight_s=0``; measured in
            ``docs/forward.md``).
        seed: Seed of the perturbed starts.
        initial: Start from these parameters instead of the inverse-dynamics guess.
        staged: Fit over a growing horizon first; ``None``: for a stride config.
        stage_iterations: Residual evaluations per stage, >= 1.
        progress: Called as ``progress(done, total)`` after every residual evaluation of the
            final least-squares passes (``total`` = starts × ``max_iterations``, an upper
            bound: a start may converge sooner, and then counts as finished).
        consistent_start: Start every rollout with the measured load on the stance foot and
            its ankle balanced
            ([`ShootingProblem.initial_state`][humanbody.underactuated.shooting.ShootingProblem.initial_state]);
            no effect on a stride config.

    Examples:
        >>> FitOptions().n_starts, FitOptions().max_iterations, FitOptions().dt_s
        (3, 50, 0.0004)
        >>> FitOptions(n_starts=0)
        Traceback (most recent call last):
        ...
        humanbody.exceptions.InputError: n_starts must be an integer >= 1, got 0
    """

    dt_s: float = DEFAULT_DT_S
    integrator: str = "semi-implicit-euler"
    jacobian: str | None = None
    n_starts: int = 3
    max_iterations: int = 50
    n_workers: int | None = None
    weights: ResidualWeights | None = None
    seed: int = 0
    initial: UnderactuatedParams | None = None
    staged: bool | None = None
    stage_iterations: int = 6
    progress: Callable[[int, int], None] | None = None
    consistent_start: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "dt_s", positive_float("dt_s", self.dt_s, "s"))
        one_of("integrator", self.integrator, INTEGRATORS)
        if self.jacobian is not None:
            one_of("jacobian", self.jacobian, JACOBIANS)
        for name in ("n_starts", "max_iterations", "stage_iterations"):
            object.__setattr__(self, name, positive_int(name, getattr(self, name)))
        if self.n_workers is not None:
            object.__setattr__(self, "n_workers", positive_int("n_workers", self.n_workers))
        if self.weights is not None and not isinstance(self.weights, ResidualWeights):
            raise InputError(f"weights must be ResidualWeights, got {self.weights!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer):
            raise InputError(f"seed must be an integer, got {self.seed!r}")
        if self.initial is not None and not isinstance(self.initial, UnderactuatedParams):
            raise InputError(f"initial must be UnderactuatedParams or None, got {self.initial!r}")
        if self.staged is not None and not isinstance(self.staged, bool):
            raise InputError(f"staged must be True, False or None, got {self.staged!r}")
        if self.progress is not None and not callable(self.progress):
            raise InputError(f"progress must be a callable (done, total), got {self.progress!r}")
        if not isinstance(self.consistent_start, bool):
            raise InputError(f"consistent_start must be a bool, got {self.consistent_start!r}")

    @property
    def workers(self) -> int:
        """``n_workers``, its default resolved."""
        return self.n_workers if self.n_workers is not None else min(2, os.cpu_count() or 1)


def _problem(
    body, trajectory, config, contact, sole_offsets_m, trial, options, weights
) -> ShootingProblem:
    """The shooting problem with the defaults (Winter's stride, the paper's configuration, the
    nominal contact) filled in."""
    trial = resolve_trial(body, trial)
    config = UnderactuatedConfig() if config is None else config
    if not isinstance(config, UnderactuatedConfig):
        raise InputError(f"config must be an UnderactuatedConfig, got {type(config).__name__}")
    if contact is None:
        contact = nominal_contact(
            body,
            trajectory,
            stance_side=config.stance_side,
            at_pct=config.start_pct,
            trial=trial,
            sole_offsets_m=sole_offsets_m,
        )
    if weights is None:
        weights = default_weights(config)
    return ShootingProblem(
        body,
        trajectory,
        config,
        contact,
        trial,
        sole_offsets_m=sole_offsets_m,
        dt_s=options.dt_s,
        integrator=options.integrator,
        weights=weights,
        consistent_start=options.consistent_start,
    )


def default_weights(config: UnderactuatedConfig) -> ResidualWeights:
    """The fit's residual weights when none are given: ``ResidualWeights()`` in single
    support; on a stride without the ground reaction and the dense velocities, which there
    cost the angles more than they gain (``docs/forward.md``).

    Examples:
        >>> default_weights(UnderactuatedConfig()).grf_weight_per_bw
        1.5
        >>> default_weights(UnderactuatedConfig.stride()).grf_weight_per_bw
        0.0
    """
    if config.is_stride:
        return ResidualWeights(grf_weight_per_bw=0.0, dense_velocity_weight_s=0.0)
    return ResidualWeights()


def evaluate_underactuated(
    body: BodyModel,
    trajectory: Trajectory,
    params: UnderactuatedParams,
    config: UnderactuatedConfig | None = None,
    *,
    contact: ContactParams | None = None,
    sole_offsets_m: np.ndarray | None = None,
    trial: Trial | None = None,
    options: FitOptions | None = None,
) -> UnderactuatedResult:
    """Simulate given parameters (no fit) and compute the metrics.

    Args:
        body: The planar model.
        trajectory: The reference motion: Winter's stride
            ([`winter_stride_trajectory`][humanbody.io.winter.winter_stride_trajectory])
            or a trial's
            ([`trial_single_support`][humanbody.underactuated.window.trial_single_support]).
        params: The parameters (e.g. ``fit_underactuated(...).params``).
        config: The configuration; default the paper's.
        contact: The contact; default
            [`nominal_contact`][humanbody.underactuated.contact.nominal_contact].
        sole_offsets_m: Sole point offsets [m]
            ([`build_contact_body`][humanbody.underactuated.contact.build_contact_body]).
        trial: The trial of ``trajectory`` (its reactions and reference moments); default
            Winter's stride, loaded only then.
        options: ``dt_s``, ``integrator`` and the weights of the cost; default
            ``FitOptions()``.

    Returns:
        The simulation with its metrics (``n_iterations = 0``).
    """
    started = time.perf_counter()
    options = FitOptions() if options is None else options
    problem = _problem(
        body, trajectory, config, contact, sole_offsets_m, trial, options, options.weights
    )
    problem.check_params(params)
    x = problem.vector_from(params) / problem.scale
    cost = 0.5 * float(np.sum(problem.residual(x) ** 2))
    return build_result(
        problem, params, cost, iterations=0, evaluations=1, starts=0, started_s=started
    )


def fit_underactuated(
    body: BodyModel,
    trajectory: Trajectory,
    config: UnderactuatedConfig | None = None,
    *,
    contact: ContactParams | None = None,
    sole_offsets_m: np.ndarray | None = None,
    trial: Trial | None = None,
    options: FitOptions | None = None,
) -> UnderactuatedResult:
    """Fit the step-torque levels and passive k, d, θ₀ by least-squares shooting.

    Args:
        body: The planar model.
        trajectory: The reference motion: Winter's stride
            ([`winter_stride_trajectory`][humanbody.io.winter.winter_stride_trajectory])
            or a trial's
            ([`trial_single_support`][humanbody.underactuated.window.trial_single_support]).
        config: The configuration; default the paper's (with the trunk PD).
        contact: The contact; default
            [`nominal_contact`][humanbody.underactuated.contact.nominal_contact].
        sole_offsets_m: Sole point offsets [m]
            ([`build_contact_body`][humanbody.underactuated.contact.build_contact_body]).
        trial: The trial of ``trajectory``: its measured reactions give the initial guess
            (inverse dynamics) and the stride's stance gates, its reference moments the torque
            metrics; default Winter's stride, loaded only then.
        options: Integration, weights, starts and budget; default ``FitOptions()``.

    Returns:
        The best start's parameters, simulation and metrics.

    Raises:
        InputError: A bad argument.
        FitError: Every start diverged.
    """
    started = time.perf_counter()
    options = FitOptions() if options is None else options
    if not isinstance(options, FitOptions):
        raise InputError(f"options must be FitOptions, got {type(options).__name__}")
    problem = _problem(
        body, trajectory, config, contact, sole_offsets_m, trial, options, options.weights
    )
    if options.initial is not None:
        problem.check_params(options.initial)
        guess = options.initial
    else:
        guess = _initial_params(problem)
    lower, upper = problem.lower / problem.scale, problem.upper / problem.scale
    x_guess = np.clip(problem.vector_from(guess) / problem.scale, lower, upper)
    starts = [x_guess, *_perturbed_starts(problem, x_guess, options.n_starts - 1, options.seed)]
    starts = [np.clip(x, lower, upper) for x in starts]
    with JacobianEvaluator(problem, options.workers, options.jacobian) as evaluator:
        best_x, best_cost, iterations, costs = _fit_starts(evaluator, starts, options)
    failed = np.full(problem.n_residuals(), FAILED_RESIDUAL)
    if best_x is None or best_cost >= 0.5 * float(failed @ failed):
        detail = problem.last_divergence
        raise FitError(
            "every start of the underactuated fit diverged"
            + (f"; the last simulation: {detail}" if detail else "")
        )
    params = problem.params_from(best_x * problem.scale)
    return build_result(
        problem,
        params,
        best_cost,
        iterations=iterations,
        evaluations=evaluator.n_evaluations,
        starts=len(starts),
        started_s=started,
        start_costs=costs,
        jacobian=evaluator.mode,
    )


def _fit_starts(
    evaluator: JacobianEvaluator, starts: list[np.ndarray], options: FitOptions
) -> tuple[np.ndarray | None, float, int, list[float]]:
    """Fit from each start; the best vector, its cost, the residual evaluations of all
    starts and each start's final cost. With the exact Jacobian and more than one worker the
    starts run side by side in forked processes (`_starts_in_parallel`): each start is the
    same computation either way, so the result is too."""
    budget = len(starts) * options.max_iterations
    if _starts_in_parallel(evaluator, starts, options):
        outcomes = _fit_starts_forked(evaluator, starts, options, budget)
    else:
        outcomes = [
            _fit_one_start(evaluator, index, x0, options, budget)
            for index, x0 in enumerate(starts)
        ]
    best_x, best_cost, iterations, costs = None, math.inf, 0, []
    for x, cost, n_iterations, _ in outcomes:  # in the starts' order: the same tie-break
        iterations += n_iterations
        costs.append(cost)
        if cost < best_cost:
            best_x, best_cost = x, cost
    return best_x, best_cost, iterations, costs


def _fit_one_start(
    evaluator: JacobianEvaluator, index: int, x0: np.ndarray, options: FitOptions, budget: int
) -> tuple[np.ndarray, float, int, int]:
    """One start's fit: (vector, cost, residual evaluations, rollouts it took)."""
    problem = evaluator.problem
    lower, upper = problem.lower / problem.scale, problem.upper / problem.scale
    staged = problem.config.is_stride if options.staged is None else options.staged
    progress, max_iterations = options.progress, options.max_iterations
    rollouts_before, iterations, x = evaluator.n_evaluations, 0, x0
    if staged:
        x, iterations = _fit_by_stages(evaluator, x, lower, upper, options.stage_iterations)
    everything = np.arange(x.size)
    done = index * max_iterations
    tick = None if progress is None else (lambda k, done=done: progress(done + k, budget))
    x, found = _solve(evaluator, x, everything, lower, upper, None, max_iterations, tick)
    if progress is not None:
        progress(done + max_iterations, budget)
    rollouts = evaluator.n_evaluations - rollouts_before
    return x, float(found.cost), iterations + int(found.nfev), rollouts


_FORKED: dict = {}
"""What the forked start processes inherit: the evaluator and the options."""


def _starts_in_parallel(
    evaluator: JacobianEvaluator, starts: list[np.ndarray], options: FitOptions
) -> bool:
    """Whether the starts run side by side: the exact Jacobian (the finite differences
    already use the workers inside each Jacobian), more than one start and worker, ``fork``
    available and this process allowed children (a daemon, e.g. a pool's worker, is not)."""
    import multiprocessing

    return (
        evaluator.mode == "exact"
        and options.workers > 1
        and len(starts) > 1
        and "fork" in multiprocessing.get_all_start_methods()
        and not multiprocessing.current_process().daemon
    )


def _start_forked(task: tuple[int, np.ndarray]) -> tuple[int, tuple]:
    evaluator, options, budget = _FORKED["evaluator"], _FORKED["options"], _FORKED["budget"]
    index, x0 = task
    return index, _fit_one_start(evaluator, index, x0, options, budget)


def _fit_starts_forked(
    evaluator: JacobianEvaluator, starts: list[np.ndarray], options: FitOptions, budget: int
) -> list[tuple]:
    """The starts on a pool of forked processes (``options.workers``, at most one per start);
    progress is told as each start ends. Returns the outcomes in the starts' order."""
    import dataclasses

    progress = options.progress
    _FORKED.update(
        evaluator=evaluator, options=dataclasses.replace(options, progress=None), budget=budget
    )
    outcomes: dict[int, tuple] = {}
    try:
        with forked_pool(min(options.workers, len(starts))) as pool:
            for index, outcome in pool.imap_unordered(_start_forked, enumerate(starts)):
                outcomes[index] = outcome
                if progress is not None:
                    progress(len(outcomes) * options.max_iterations, budget)
    finally:
        _FORKED.clear()
    evaluator.n_evaluations += sum(outcome[3] for outcome in outcomes.values())
    return [outcomes[index] for index in range(len(starts))]


def _initial_params(problem: ShootingProblem) -> UnderactuatedParams:
    """Inverse-dynamics torques (the trial's measured ground reactions, both feet on their own
    motion) averaged per step, less the springs' torques on the reference motion, and passive
    constants: fitted to those torques by linear least squares for a passive joint, the spec's
    start values (or k = 200 N·m/rad, critical damping, θ₀ = the reference's mean angle) for a
    spring beside a step torque. Zero torques when no measured reaction fits the trajectory."""
    from ..dynamics.inverse import inverse_dynamics

    body, config, trajectory = problem.body, problem.config, problem.trajectory
    try:
        torques = inverse_dynamics(
            body,
            trajectory,
            measured_grf=problem.trial.reactions,
            left_foot="model",
            periodic=False,
        ).joint_torque_Nm
    except InputError:
        torques = None
    time_s = np.asarray(trajectory.time_s) - problem.t0_s
    levels, passive = {}, {}
    for role in problem.roles:
        name = problem.joint_names[role]
        spec = config.joints[role]
        tau = np.array(torques[name]) if torques is not None else np.zeros_like(time_s)
        theta_all = trajectory.q[:, body.q_index(name)]
        rate_all = trajectory.v[:, body.v_index(name)]
        spring = spec.spring if isinstance(spec, StepActuated) else spec
        if spring is not None:
            passive[role] = _initial_spring(problem, role, spring, tau, theta_all, rate_all)
            tau = tau - passive[role].torque_Nm(theta_all, rate_all)
        if isinstance(spec, StepActuated):
            edges = [*problem.switch_times[role], problem.duration_s]
            means = []
            for a, b in itertools.pairwise(edges):
                grid = np.linspace(a, b, 25)
                means.append(float(np.interp(grid, time_s, tau).mean()))
            bound = spec.max_torque_Nm
            levels[role] = tuple(np.clip(means, -bound, bound).tolist())
    return UnderactuatedParams(
        switch_times_s={r: problem.switch_times[r] for r in levels},
        levels_Nm=levels,
        passive=passive,
    )


def _initial_spring(
    problem: ShootingProblem,
    role: str,
    spring: PassiveElastic,
    tau: np.ndarray,
    theta_all: np.ndarray,
    rate_all: np.ndarray,
) -> PassiveJoint:
    """The start of one spring-damper: fitted to the torques for a passive joint, a critically
    damped k = 200 N·m/rad beside a step torque; the spec's own start values win."""
    rows = problem.samples
    max_damping = problem.upper[problem.slots.index((role, "damping", 0))]
    if isinstance(problem.config.joints[role], PassiveElastic):
        design = np.column_stack([-theta_all[rows], np.ones(rows.size), -rate_all[rows]])
        (k, k_rest, d), *_ = np.linalg.lstsq(design, tau[rows], rcond=None)
        k = float(np.clip(k, 10.0, spring.max_stiffness_Nm_per_rad))
        rest = float(np.clip(k_rest / k, -1.0, 1.0))
        d = float(np.clip(d, 0.0, 0.5 * max_damping))
    else:
        # Critically damped on the segment the joint moves: an unloaded foot rings at
        # √(k/I) ≈ 230 rad/s otherwise.
        k, rest = 200.0, float(np.mean(theta_all[rows]))
        d = float(min(2.0 * math.sqrt(k * problem.joint_inertia_kg_m2(role)), 0.5 * max_damping))
    if spring.stiffness_Nm_per_rad is not None:
        k = spring.stiffness_Nm_per_rad
    if spring.damping_Nms_per_rad is not None:
        d = spring.damping_Nms_per_rad
    if spring.rest_angle_rad is not None:
        rest = spring.rest_angle_rad
    return PassiveJoint(k, d, rest)


def _perturbed_starts(
    problem: ShootingProblem, x: np.ndarray, n: int, seed: int
) -> list[np.ndarray]:
    """Seeded perturbations of a start: each level × U(0.9, 1.1) + N(0, (5 % of its joint's
    largest level)²), each stiffness × 2^U(−½, ½), each rest angle ± U(2°)."""
    rng = np.random.default_rng(seed)
    size = {}
    for j, (role, kind, _) in enumerate(problem.slots):
        if kind == "level":
            size[role] = max(size.get(role, 0.0), abs(x[j]))
    out = []
    for _ in range(n):
        y = x.copy()
        for j, (role, kind, _) in enumerate(problem.slots):
            if kind == "level":
                y[j] = y[j] * rng.uniform(0.9, 1.1) + rng.normal(0.0, 0.05 * size[role])
            elif kind == "stiffness":
                y[j] *= 2.0 ** rng.uniform(-0.5, 0.5)
            elif kind == "rest":
                y[j] += rng.uniform(-1.0, 1.0) * math.radians(2.0) / PARAMETER_SCALE["rest"]
        out.append(y)
    return out


def _solve(evaluator, x, free, lower, upper, steps, max_nfev, tick=None):
    """least_squares over the ``free`` entries of x, the others held, on a horizon of
    ``steps`` steps (``None``: the interval); ``tick(k)`` after the k-th residual
    evaluation."""
    full = np.array(x, dtype=float)
    calls = [0]

    def residual(z: np.ndarray) -> np.ndarray:
        out = evaluator.residual(embed(z), steps)
        calls[0] += 1
        if tick is not None:
            tick(min(calls[0], int(max_nfev)))
        return out

    def embed(z: np.ndarray) -> np.ndarray:
        y = full.copy()
        y[free] = z
        return y

    found = scipy.optimize.least_squares(
        residual,
        full[free],
        jac=lambda z: evaluator.jacobian(embed(z), free, upper, steps),
        bounds=(lower[free], upper[free]),
        method="trf",
        max_nfev=int(max_nfev),
        xtol=1e-6,
        ftol=1e-6,
    )
    return embed(found.x), found


def _fit_by_stages(evaluator, x, lower, upper, stage_iterations):
    """A growing horizon: fit the levels of the last two step intervals on the residuals up
    to one interval past the newer one, then move on by one interval (springs held). A long
    open-loop rollout from the inverse-dynamics guess falls far from the reference motion,
    where the shooting fit has no useful gradient; growing the horizon keeps every stage near
    its solution."""
    problem = evaluator.problem
    starts = {}
    for j, (role, kind, i) in enumerate(problem.slots):
        if kind == "level":
            starts[j] = problem.switch_times[role][i]
    edges = sorted({*starts.values(), problem.duration_s})
    iterations = 0
    for k in range(1, len(edges)):
        low = edges[max(k - 2, 0)]
        free = np.array([j for j, t in starts.items() if low <= t < edges[k]])
        # One interval of look-ahead: the newest levels act on samples after their own
        # interval too, and would be underdetermined at its end.
        ahead = edges[min(k + 1, len(edges) - 1)]
        horizon = min(problem.steps, math.ceil(ahead / problem.dt_s - 1e-9))
        if free.size == 0 or problem.rows_within(horizon).size == 0:
            continue
        x, found = _solve(evaluator, x, free, lower, upper, horizon, stage_iterations)
        iterations += int(found.nfev)
    return x, iterations
