"""The searches of the contact tuning: where the sole points sit, then the friction law.

The objective is rough in the points' places: a point entering the ground one sample earlier
moves its anchor and switches its damper on, so the objective jumps, and local searches from
one start (Nelder-Mead or finite-difference trust regions) stop in one of many local minima.
Every point contributes additively to every row of the linear system
([`ContactFitProblem`][humanbody.tuning.problem.ContactFitProblem]), so
[`search_sole_points`][humanbody.tuning.search.search_sole_points] is a coordinate
descent that moves one point at a time to the best of *all* candidate places at once (a grid
of 1 cm along the foot by 2 mm in depth, the 4-variable NNLS solved in closed form per
candidate), from several starts; then the same descent on finer local grids (down to 0.1 mm
by 0.01 mm), then a bounded Nelder-Mead polish.
[`fit_friction`][humanbody.tuning.search.fit_friction] then fits (μ, K_x, D_x) on
the full nonlinear law (a coarse grid, then Nelder-Mead in log space from its two best
points), the geometry and (K_y, D_y) fixed. [`fit_contact`][humanbody.tuning.fit.fit_contact]
runs both.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import MappingProxyType

import numpy as np
from scipy.optimize import minimize

from ..contact.forces import compute_contact_forces
from ..contact.params import ContactParams
from ..dynamics.stride_kinematics import FOOT_SIDES, StrideKinematics
from ..exceptions import FitError
from .problem import ContactFitProblem, nonnegative_costs

__all__ = ["OFFSET_BOUNDS_M", "fit_friction", "search_sole_points"]

OFFSET_BOUNDS_M = MappingProxyType({"x": (-0.06, 0.08), "y": (-0.08, 0.01)})
"""Box of the sole points in the foot SCS, common to all 4 [m]: from the nominal heel's x
plus the first bound to the nominal toe's x plus the second; the same for the sole's y."""
# Physical floor for a stiffness: ContactParams needs K > 0; 1 N/m is no contact at all.
_MIN_STIFFNESS_N_PER_M = 1.0
_GRID_STEP_M = MappingProxyType({"x": 0.01, "y": 0.002})
# The model's flat-foot sole lies at the height of Winter's foot markers, about 3.4 cm
# above his floor: the first guess of the depth of every point.
_START_DEPTH_M = -0.035
# Local grids of the refinement, (x half-width, x step, y half-width, y step) [m]: from the
# coarse grid's cell down to 0.01 mm in depth (1 mm of depth is 20 N at K_y = 2e4 N/m).
_REFINE_LEVELS_M = (
    (0.01, 0.0025, 0.002, 0.0005),
    (0.003, 0.0005, 0.0006, 0.0001),
    (0.0006, 0.0001, 0.0001, 0.00001),
)
# Coarse grid of the friction stage: μ, K_x [N/m], D_x [N·s/m] (walking on a dry floor:
# μ of a shoe or bare foot 0.3-1; K_x from a loose to a stiff anchor).
_FRICTION_GRID = ((0.15, 0.25, 0.4, 0.7), (30.0, 1.0e3, 1.0e4, 1.0e5), (50.0, 150.0, 400.0))
_FRICTION_EVALUATIONS = 120
_FRICTION_STARTS = 2
_FRICTION_BOUNDS = ((0.02, 3.0), (1.0, 1.0e7), (0.1, 1.0e5))


def search_sole_points(
    problem: ContactFitProblem,
    *,
    fit_x_offsets: bool,
    n_starts: int,
    seed: int,
    max_evaluations: int,
    initial_offsets_m: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Where the 4 sole points sit: the outer search of the variable projection.

    Coordinate descent of the 4 points over a grid of candidate points from ``n_starts``
    starts (the first is the nominal sole at the depth of Winter's markers above the floor,
    the others random, seeded), the same on finer local grids (also from
    ``initial_offsets_m`` when given), then a bounded Nelder-Mead polish; the points are
    then ordered heel → toe by x (the law treats them alike).

    Args:
        problem: The objective (its ``n_evaluations`` counts every candidate scored).
        fit_x_offsets: Move the points along the foot too (else their depth only).
        n_starts: Starts of the grid search (>= 1).
        seed: Seed of the random starts.
        max_evaluations: Objective evaluations of the polish.
        initial_offsets_m: Sole offsets (4, 2) [m] of a previous fit, refined as well as
            the grid search's best.

    Returns:
        The points (4, 2) in the foot SCS [m], [K_x, D_x, K_y, D_y] of the anchored law
        there, and the Nelder-Mead iterations.

    Raises:
        FitError: No sole point reaches the ground at the best points.
    """
    nominal = problem.nominal
    candidates, allowed = _candidates(nominal, fit_x_offsets)
    depth = np.array([0.0, _START_DEPTH_M])
    rng = np.random.default_rng(seed)
    candidates, allowed, prepared = _candidate_rows(problem, candidates, allowed)
    best_cost, best_choice = np.inf, None
    for k in range(int(n_starts)):
        if k == 0:
            start = [_nearest(candidates, allowed[i], nominal[i] + depth) for i in range(4)]
        else:
            start = [int(rng.choice(allowed[i])) for i in range(4)]
        choice, cost = _grid_search(problem, prepared, allowed, start)
        if cost < best_cost:
            best_cost, best_choice = cost, choice
    low, high = _region(nominal)
    first, first_cost = _refine(
        problem, candidates[best_choice], fit_x_offsets, _REFINE_LEVELS_M, low, high
    )
    if initial_offsets_m is not None:
        start = np.clip(nominal + initial_offsets_m, low, high)
        if not fit_x_offsets:
            start[:, 0] = nominal[:, 0]
        other, other_cost = _refine(problem, start, fit_x_offsets, _REFINE_LEVELS_M, low, high)
        if other_cost < first_cost:
            first = other
    local, iterations = _polish(problem, first, fit_x_offsets, max_evaluations)
    local = local[np.argsort(local[:, 0], kind="stable")]  # heel → toe (the law is symmetric)
    cost, kd = problem.solve_local(local)
    if kd[2] <= 0.0 or not np.isfinite(cost):
        raise FitError(
            "the contact fit gave K_y = 0: no sole point reaches the ground at the best offsets"
        )
    return local, kd, iterations


def _polish(
    problem: ContactFitProblem, first: np.ndarray, fit_x: bool, max_evaluations: int
) -> tuple[np.ndarray, int]:
    """Bounded Nelder-Mead on the points' coordinates (x and y, or y only) with the clamp;
    returns the points (4, 2) and the iterations."""
    nominal = problem.nominal
    low, high = _region(nominal)
    if fit_x:
        bounds = [(low[0], high[0])] * 4 + [(low[1], high[1])] * 4
        x0 = np.clip(np.r_[first[:, 0], first[:, 1]], *np.array(bounds).T)

        def to_local(z: np.ndarray) -> np.ndarray:
            return np.stack([z[:4], z[4:]], axis=1)
    else:
        bounds = [(low[1], high[1])] * 4
        x0 = np.clip(first[:, 1], low[1], high[1])

        def to_local(z: np.ndarray) -> np.ndarray:
            return np.stack([nominal[:, 0], z], axis=1)

    polish = minimize(
        lambda z: problem.solve_local(to_local(z))[0],
        x0,
        method="Nelder-Mead",
        bounds=bounds,
        options={"maxfev": int(max_evaluations), "xatol": 1e-7, "fatol": 1e-14, "adaptive": True},
    )
    return to_local(polish.x), int(polish.nit)


def _candidate_rows(
    problem: ContactFitProblem, candidates: np.ndarray, allowed: Sequence[np.ndarray]
) -> tuple[np.ndarray, list[np.ndarray], tuple[np.ndarray, ...]]:
    """Rows of the candidate points and their Gram products, for `_grid_search`.

    Candidates that never touch the ground on the fit samples have zero rows: all of
    them are the same "unused point", so only one of each point's set is kept.

    Returns:
        The kept candidates (C', 2), each point's allowed indices among them, and the
        rows (C', n_rows, 4), RᵀR (C', 4, 4) and Rᵀb (C', 4).
    """
    geo = problem.geometry(candidates)
    rows = problem.point_rows(geo, {s: geo[s]["touching"] for s in FOOT_SIDES})
    used = np.any(rows != 0.0, axis=(1, 2))
    keep = np.zeros(len(candidates), dtype=bool)
    for options in allowed:
        keep[options[used[options]]] = True
        unused = options[~used[options]]
        if len(unused):
            keep[unused[0]] = True
    index = np.flatnonzero(keep)
    remapped = [np.searchsorted(index, options[keep[options]]) for options in allowed]
    rows = rows[index]
    rows_t = rows.transpose(0, 2, 1)
    return candidates[index], remapped, (rows, rows_t @ rows, rows_t @ problem.target)


def _grid_search(
    problem: ContactFitProblem,
    prepared: tuple[np.ndarray, ...],
    allowed: Sequence[np.ndarray],
    start: Sequence[int],
    max_sweeps: int = 8,
) -> tuple[list[int], float]:
    """Coordinate descent over a grid of candidate points, one point at a time.

    Each step moves one of the 4 points to the candidate that minimises the cost with
    the other three fixed, for all candidates at once: with A = A_rest + R_c the
    normal equations are G_c = (A_rest + R_c)ᵀ(A_rest + R_c), h_c = (A_rest + R_c)ᵀb,
    and the non-negative 4-variable problem is solved exactly by enumerating the 15
    supports. The clamp of unloaded points is ignored here (the polish restores it).

    Args:
        prepared: `_candidate_rows` of the candidates.
        allowed: For each of the 4 points, the indices of the candidates it may take.
        start: Starting candidate index of each point.
        max_sweeps: Sweeps over the 4 points at most.

    Returns:
        Indices of the 4 chosen candidates and the cost.
    """
    rows, rtr, rtb = prepared
    chosen = list(start)
    cost = np.inf
    for _ in range(max_sweeps):
        moved = False
        for i in range(4):
            options = allowed[i]
            rest = rows[[c for j, c in enumerate(chosen) if j != i]].sum(axis=0)
            cross = rest.T @ rows[options]  # A_restᵀ R_c, (C, 4, 4)
            gram = rest.T @ rest + cross + cross.transpose(0, 2, 1) + rtr[options]
            h = rest.T @ problem.target + rtb[options]
            costs = nonnegative_costs(gram, h, problem.target_sq)
            problem.n_evaluations += len(options)
            best = int(options[np.argmin(costs)])
            if best != chosen[i] and costs.min() < cost - 1e-15:
                chosen[i], cost, moved = best, float(costs.min()), True
            else:
                cost = min(cost, float(costs[np.searchsorted(options, chosen[i])]))
        if not moved:
            break
    return chosen, cost


def _refine(
    problem: ContactFitProblem,
    local: np.ndarray,
    fit_x: bool,
    levels: Sequence[tuple[float, float, float, float]],
    low: np.ndarray,
    high: np.ndarray,
    max_sweeps: int = 4,
) -> tuple[np.ndarray, float]:
    """Coordinate descent of the 4 points over shrinking local grids around them.

    Args:
        local: Starting points (4, 2) in the foot SCS [m].
        fit_x: Move the points along x too (else only in y).
        levels: (x half-width, x step, y half-width, y step) [m] of each level.
        low, high: Box of the points (2,) [m].
        max_sweeps: Sweeps over the 4 points per level at most.

    Returns:
        The points and the cost (the clamp ignored, as in `_grid_search`).
    """
    current = np.array(local, dtype=float)
    cost = np.inf
    for x_half, x_step, y_half, y_step in levels:
        x_offsets = np.arange(-x_half, x_half + 1e-12, x_step) if fit_x else np.zeros(1)
        y_offsets = np.arange(-y_half, y_half + 1e-12, y_step)
        grid = np.stack(np.meshgrid(x_offsets, y_offsets, indexing="ij"), -1).reshape(-1, 2)
        for _ in range(max_sweeps):
            # The clamp's unloaded points from the current (K_y, D_y).
            cost, kd = problem.solve_local(current)
            geo = problem.geometry(current)
            rows = problem.point_rows(geo, problem.loaded(geo, kd))
            moved = False
            for i in range(4):
                options = np.clip(current[i] + grid, low, high)
                geo = problem.geometry(options)
                candidate = problem.point_rows(geo, problem.loaded(geo, kd))
                rest = rows.sum(axis=0) - rows[i]
                cross = rest.T @ candidate
                gram = rest.T @ rest + cross + cross.transpose(0, 2, 1)
                gram = gram + candidate.transpose(0, 2, 1) @ candidate
                h = rest.T @ problem.target + candidate.transpose(0, 2, 1) @ problem.target
                costs = nonnegative_costs(gram, h, problem.target_sq)
                problem.n_evaluations += len(options)
                best = int(np.argmin(costs))
                if costs[best] < cost * (1.0 - 1e-12):
                    moved = moved or not np.allclose(options[best], current[i], atol=1e-12)
                    current[i], rows[i], cost = (
                        options[best],
                        candidate[best],
                        float(costs[best]),
                    )
            if not moved:
                break
    return current, cost


def _region(nominal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Box of the sole points in the foot SCS [m]: low (2,), high (2,)."""
    low = np.array(
        [
            nominal[:, 0].min() + OFFSET_BOUNDS_M["x"][0],
            nominal[:, 1].min() + OFFSET_BOUNDS_M["y"][0],
        ]
    )
    high = np.array(
        [
            nominal[:, 0].max() + OFFSET_BOUNDS_M["x"][1],
            nominal[:, 1].max() + OFFSET_BOUNDS_M["y"][1],
        ]
    )
    return low, high


def _candidates(nominal: np.ndarray, fit_x: bool) -> tuple[np.ndarray, list[np.ndarray]]:
    """A grid of candidate points and which of them each sole point may take."""
    low, high = _region(nominal)
    ys = np.arange(low[1], high[1] + 1e-9, _GRID_STEP_M["y"])
    if fit_x:
        xs = np.arange(low[0], high[0] + 1e-9, _GRID_STEP_M["x"])
        grid = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
        return grid, [np.arange(len(grid))] * 4
    grid = np.concatenate([np.stack([np.full_like(ys, x), ys], axis=1) for x in nominal[:, 0]])
    return grid, [np.arange(i * len(ys), (i + 1) * len(ys)) for i in range(4)]


def _nearest(candidates: np.ndarray, allowed: np.ndarray, point: np.ndarray) -> int:
    return int(allowed[np.argmin(np.sum((candidates[allowed] - point) ** 2, axis=1))])


def fit_friction(
    problem: ContactFitProblem, kin: StrideKinematics, local: np.ndarray, kd: np.ndarray
) -> tuple[ContactParams, float, int]:
    """Fit (μ, K_x, D_x) of the slipping anchor on the full nonlinear law, the geometry and
    (K_y, D_y) fixed.

    A coarse grid of (μ, K_x, D_x) first (the cost is rough in K_x: slips switch on and
    off), then Nelder-Mead in log space from the best two grid points.

    Args:
        problem: The problem whose objective is minimised (its ``n_evaluations`` counts).
        kin: The kinematics it was built on.
        local: The sole points (4, 2) in the foot SCS [m].
        kd: [K_x, D_x, K_y, D_y] of the anchored law at those points (K_y, D_y are kept).

    Returns:
        The contact constants, the objective and the Nelder-Mead iterations.
    """
    positions, velocities = zip(
        *(kin.contact_motion[s].points(local) for s in FOOT_SIDES), strict=True
    )
    position, velocity = np.concatenate(positions, 1), np.concatenate(velocities, 1)
    geo = problem.geometry(local)
    keep = slice(kin.n_warmup, None)
    k_y = max(float(kd[2]), _MIN_STIFFNESS_N_PER_M)

    def params_of(log_params: np.ndarray) -> ContactParams:
        mu, k_x, d_x = np.exp(log_params)
        return ContactParams(
            k_x,
            k_y,
            d_x,
            float(kd[3]),
            friction_coefficient=mu,
            vertical_exponent=problem.vertical_exponent,
        )

    def cost(log_params: np.ndarray) -> float:
        problem.n_evaluations += 1
        force = compute_contact_forces(position, velocity, params_of(log_params)).force_N
        return problem.force_cost(geo, force[keep][problem.rows])

    grid = np.log(np.array(np.meshgrid(*_FRICTION_GRID, indexing="ij")).reshape(3, -1).T)
    costs = np.array([cost(point) for point in grid])
    best, iterations = None, 0
    for start in grid[np.argsort(costs)[:_FRICTION_STARTS]]:
        found = minimize(
            cost,
            start,
            method="Nelder-Mead",
            bounds=np.log(_FRICTION_BOUNDS),
            options={"maxfev": _FRICTION_EVALUATIONS, "xatol": 1e-3, "fatol": 1e-12},
        )
        iterations += int(found.nit)
        if best is None or found.fun < best.fun:
            best = found
    return params_of(best.x), float(best.fun), iterations
