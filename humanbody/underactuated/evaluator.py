"""Residuals and Jacobians of a shooting problem: exact, or by finite differences batched or on a
process pool.

With ``jacobian="exact"`` (where the problem allows it: semi-implicit Euler or RK4 on a planar
body)
the Jacobian is one rollout with its forward sensitivity
([`ShootingProblem.residual_jacobian`][humanbody.underactuated.shooting.ShootingProblem.residual_jacobian]),
and its residuals serve the next residual call at the same point. With
``"finite-difference"`` the Jacobian's columns (one rollout per parameter) are one
[`simulate_batch`][humanbody.dynamics.batch.simulate_batch] call where the problem allows it
(semi-implicit Euler on a planar body); otherwise, and for a batch with a diverged rollout, one
[`simulate`][humanbody.dynamics.forward.simulate] each, on a pool of forked processes that each
hold the problem. Both give the same columns to rounding.

Examples:
    >>> from humanbody.model.load import load_model
    >>> from humanbody.model.subjects import winter_subject
    >>> from humanbody.io.winter import winter_stride_trajectory
    >>> from humanbody.io.winter import load_winter_trial
    >>> from humanbody.underactuated import ShootingProblem, UnderactuatedConfig, nominal_contact
    >>> body = load_model(winter_subject())
    >>> stride = winter_stride_trajectory(body)
    >>> trial = load_winter_trial(body)
    >>> contact = nominal_contact(body, stride, trial=trial)
    >>> problem = ShootingProblem(body, stride, UnderactuatedConfig(), contact, trial)
    >>> x = np.zeros(len(problem.slots))
    >>> upper = problem.upper / problem.scale
    >>> with JacobianEvaluator(problem, 1, jacobian="finite-difference") as evaluator:
    ...     jacobian = evaluator.jacobian(x, np.arange(3), upper, 200)
    >>> evaluator.batched, jacobian.shape, evaluator.n_evaluations  # 201 steps × 6 dense rows
    (True, (1286, 3), 4)
    >>> with JacobianEvaluator(problem, 1) as exact:
    ...     same = exact.jacobian(x, np.arange(3), upper, 200)
    >>> exact.mode, exact.n_evaluations, float(np.abs(same - jacobian).max()) < 0.05
    ('exact', 1, True)
"""

from __future__ import annotations

import multiprocessing
import signal

import numpy as np

from .._validate import one_of
from ..exceptions import InputError, SimulationError
from .shooting import FAILED_RESIDUAL, ShootingProblem

__all__ = ["FD_STEP", "JACOBIANS", "JacobianEvaluator", "forked_pool"]

JACOBIANS = ("exact", "finite-difference")
"""How a Jacobian is computed: the forward sensitivity of the rollout, or forward differences."""

FD_STEP = 1.0e-2
"""Forward-difference step in the scaled variables: 0.1 N·m, 1 N·m/rad, 0.01 N·m·s/rad, 1 mrad."""

# Each worker process of the Jacobian pool holds one problem, inherited by fork.
_WORKER: dict = {}


def _worker_init(problem: ShootingProblem) -> None:
    _WORKER["problem"] = problem


def _worker_residual(task: tuple[np.ndarray, int | None]) -> np.ndarray:
    return _WORKER["problem"].residual(*task)


def forked_pool(n_workers: int, initializer=None, initargs: tuple = ()):
    """A ``multiprocessing`` pool of ``n_workers`` forked processes whose SIGTERM is the
    kernel's default (death) and which ignore Ctrl-C (the parent's to handle); each then runs
    ``initializer(*initargs)``, if given.

    Ending a pool sends SIGTERM to its workers, some of which may be waiting on its queue's
    lock. The parent's Python handler (the command line's), inherited by fork, was seen not
    to run there, and the pool then waited for them forever. So SIGTERM stays blocked while
    the pool forks its workers and starts its threads (which fork the replacements): a child
    inherits the mask, and unblocks SIGTERM only once the default action is back.

    Examples:
        >>> with forked_pool(2) as pool:
        ...     pool.map(abs, [-1, -2, 3])
        [1, 2, 3]
    """
    context = multiprocessing.get_context("fork")
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    try:
        return context.Pool(n_workers, _forked_start, (initializer, initargs))
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


def _forked_start(initializer, initargs: tuple) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})
    if initializer is not None:
        initializer(*initargs)


class JacobianEvaluator:
    """Residuals and forward-difference Jacobians of a
    [`ShootingProblem`][humanbody.underactuated.shooting.ShootingProblem].

    The Jacobian's columns are one batch of rollouts (``problem.residuals_batch``,
    ``n_workers`` ABA threads) when the problem allows it, else one rollout each on a pool of
    ``n_workers`` processes, started at construction (``n_workers`` 1: in this process). A
    context manager: leaving it closes the pool.

    Args:
        problem: The problem.
        n_workers: Threads of the batch, or processes of the pool, >= 1.
        jacobian: ``"exact"`` or ``"finite-difference"``
            ([`JACOBIANS`][humanbody.underactuated.evaluator.JACOBIANS]); ``None``: exact
            where the problem supports it (``problem.exact_supported()``), else finite
            differences.

    Attributes:
        mode: The Jacobian in use, ``"exact"`` or ``"finite-difference"``.
        batched: Whether the Jacobian's columns run as one batch.
        pool: The process pool, or ``None``.
        n_evaluations: Rollouts so far (residuals and Jacobian columns; an exact Jacobian is
            one).

    Raises:
        InputError: ``jacobian="exact"`` on a problem that does not support it.
    """

    def __init__(self, problem: ShootingProblem, n_workers: int, jacobian: str | None = None):
        self.problem = problem
        self.n_workers = n_workers
        self.pool = None
        self.n_evaluations = 0
        self._last: tuple[bytes, np.ndarray] | None = None
        self._last_jacobian: np.ndarray | None = None
        exact = problem.exact_supported()
        if jacobian is None:
            jacobian = "exact" if exact else "finite-difference"
        self.mode = one_of("jacobian", jacobian, JACOBIANS)
        if self.mode == "exact" and not exact:
            raise InputError(
                "jacobian='exact' differentiates semi-implicit Euler and RK4 on a planar body"
                f" with the linear or power-law contact; this problem ({problem.integrator!r})"
                " is not one: use jacobian='finite-difference'"
            )
        self.batched = self.mode == "finite-difference" and problem.batch_supported()
        if self.mode == "finite-difference" and not self.batched:
            self.start_pool()

    def __enter__(self) -> JacobianEvaluator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start_pool(self) -> None:
        """Start the process pool (with more than one worker, where ``fork`` exists)."""
        if self.n_workers > 1 and "fork" in multiprocessing.get_all_start_methods():
            self.pool = forked_pool(self.n_workers, _worker_init, (self.problem,))

    def close(self) -> None:
        """Stop the process pool, if any."""
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()
            self.pool = None

    def _map(self, tasks: list[tuple[np.ndarray, int | None]]) -> list[np.ndarray]:
        self.n_evaluations += len(tasks)
        if self.pool is None or len(tasks) == 1:
            return [self.problem.residual(*task) for task in tasks]
        return self.pool.map(_worker_residual, tasks, chunksize=max(1, len(tasks) // 8))

    def _columns(self, tasks: list[tuple[np.ndarray, int | None]]) -> list[np.ndarray]:
        """Residuals of the Jacobian's perturbed vectors (all on one horizon)."""
        if self.batched and len(tasks) > 1:
            try:
                columns = self.problem.residuals_batch(
                    [x for x, _ in tasks], tasks[0][1], self.n_workers
                )
            except SimulationError:
                # Some perturbed rollout diverged: evaluate them one by one here, each
                # failure becoming its own penalty column. Not in a forked pool: this
                # process runs threads (Pinocchio's pool, Numba), and a fork taken while one
                # of them holds a lock can hang the child.
                self.n_evaluations += len(tasks)
                return [self.problem.residual(*task) for task in tasks]
            self.n_evaluations += len(tasks)
            return columns
        return self._map(tasks)

    def residual(self, x: np.ndarray, steps: int | None = None) -> np.ndarray:
        """The residuals of the scaled vector ``x`` over ``steps`` steps (the last one
        cached). With the exact Jacobian the rollout carries its sensitivity too: the
        least squares asks for the Jacobian at the point it has just evaluated unless it
        rejects the step, so one rollout serves both."""
        key = np.asarray(x, dtype=float).tobytes() + repr(steps).encode()
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        if self.mode == "exact":
            f, self._last_jacobian = self.problem.residual_jacobian(np.array(x, float), steps)
            self.n_evaluations += 1
        else:
            f = self._map([(np.array(x, dtype=float), steps)])[0]
        self._last = (key, f)
        return f

    def jacobian(
        self, x: np.ndarray, free: np.ndarray, upper: np.ndarray, steps: int | None = None
    ) -> np.ndarray:
        """The Jacobian in the ``free`` entries of the full scaled vector ``x``: exact, or
        forward differences (backward where the step would cross the scaled upper bound
        ``upper``); a column whose rollout diverged is zero (all of an exact one)."""
        if self.mode == "exact":
            self.residual(x, steps)  # the rollout of x, if not the last one evaluated
            return self._last_jacobian[:, free]
        f0 = self.residual(x, steps)
        signs = np.where(x[free] + FD_STEP <= upper[free], 1.0, -1.0)
        tasks = []
        for j, sign in zip(free, signs, strict=True):
            xj = np.array(x, dtype=float)
            xj[j] += sign * FD_STEP
            tasks.append((xj, steps))
        columns = self._columns(tasks)
        jac = np.empty((f0.size, free.size))
        for k, (fj, sign) in enumerate(zip(columns, signs, strict=True)):
            failed = np.all(fj == FAILED_RESIDUAL)
            jac[:, k] = 0.0 if failed else (fj - f0) / (sign * FD_STEP)
        return jac
