"""Tuning of the soft contact (K, D and sole offsets) against Winter's ground reactions.

What is fitted, and why:

* ``K_x``, ``K_y``, ``D_x``, ``D_y``: the paper's constants (equations 1 and 2), the same
  for all 8 points.
* **Per-point sole offsets** (x, y) of the 4 sole points in the foot SCS, the same on both
  feet. The model's feet follow a chain with fixed segment lengths driven by skin
  markers, so the sole points do not move as the real sole does: in the stance the
  model's heel point rises 25 mm where Winter's heel marker rises 11 mm, and the ankle is
  8 mm low at heel contact and 5 mm high in mid-stance. With a stiff contact these
  millimetres are the force, so where each point sits on the foot matters more than
  anything else. y offsets set each point's depth; x offsets move it along the foot,
  which changes how its height follows the foot's pitch (p_y = o_y + sin θ·x + cos θ·y).
  With y offsets alone the vertical RMSE is about 14 % BW, with (x, y) about 9 %.
* **No separate ground height.** The ground stays at Winter's floor, y = 0 (his centre
  of pressure lies on it). A ground height and a common sole depth are the same
  parameter up to the factor cos θ of the foot's pitch (1 − cos θ < 7 % over the
  stance), so fitting both is ill-conditioned; the mean y offset (about −3.5 cm, the
  height of Winter's foot markers above the floor where the model's sole is built) plays
  the ground height's role.
* Optionally the **friction coefficient** μ of the slipping anchor
  ([`ContactParams`][humanbody.contact.params.ContactParams]): a spring anchored at touchdown
  cannot push off, a slipping one re-anchors.
* Optionally a **power-law vertical spring** of fixed exponent n (``vertical_exponent``,
  [`ContactParams`][humanbody.contact.params.ContactParams]; default 1, the paper's linear
  eq. 1). n is chosen, not fitted: for a fixed n the law stays linear in (K_y, D_y), K_y's
  regressor becoming δ₀·(δ/δ₀)ⁿ with δ the depth. On Winter's stride n = 0.6 fits the vertical
  reaction better (docs/inverse.md), by compensating the model foot's kinematic errors.

Method: variable projection. Once the sole points are placed, the contact intervals and
the touchdown anchors are fixed and the pure anchored law is linear in (K_x, D_x) and
(K_y, D_y) (as in
[`contact_force_basis`][humanbody.contact.basis.contact_force_basis]); so are the joint
torques
and the root residual, by the linearity of RNEA in the external forces (τ = τ₀ − Σ Jᵀf).
The inner problem is a non-negative linear least squares (``scipy.optimize.nnls``),
repeated with the points that the clamp unloads taken out until that set stops changing.
The outer problem, over where the 4 points sit, is rough: a point entering the ground one
sample earlier moves its anchor and switches its damper on, so the objective jumps, and
local searches from one start (Nelder-Mead or finite-difference trust regions) stop in
one of many local minima. Every point contributes additively to every row of the linear
system, so the search is a coordinate descent that moves one point at a time to the best
of *all* candidate places at once (a grid of 1 cm along the foot by 2 mm in depth, the
4-variable NNLS solved in closed form per candidate), from several starts; then the same
descent on finer local grids (down to 0.1 mm by 0.01 mm), then a bounded Nelder-Mead
polish. The points are then renamed heel → toe by x (the law treats them alike). With
friction a last stage fits (μ, K_x, D_x) on the full nonlinear law (a coarse grid, then
Nelder-Mead in log space from its two best points), the geometry and (K_y, D_y) fixed;
the geometry search then leaves out the anchored law's horizontal reaction
(``geometry_horizontal_weight``).

Objective (all samples of the stride but the closing one):
``(1 − w)·mean((ΔF/BW)²) + w·mean((Δτ/m)²) + w_root·mean((R/BW)² + (M/m)²)`` with ΔF the
ground-reaction errors of both feet (x and y), Δτ the right ankle, knee and hip torque
errors against Winter's moments, R, M the root residual force and moment; BW body
weight, m body mass. The final metrics are computed by
[`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics] itself.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from scipy.optimize import minimize, nnls

from .._validate import finite_array, float_in_range, nonnegative_float
from ..compare import GaitReference, compute_metrics
from ..contact.basis import _power_spring
from ..contact.forces import compute_contact_forces
from ..contact.params import DEFAULT_REFERENCE_DEPTH_M, ContactParams, _vertical_law
from ..exceptions import FitError, InputError
from ..model.load import BodyModel
from ..model.urdf import CONTACT_POINT_NAMES
from ..trial.trajectory import Trajectory
from .inverse import (
    FOOT_SIDES,
    InverseDynamicsResult,
    StrideKinematics,
    compute_stride_kinematics,
    inverse_dynamics,
)

__all__ = [
    "DEFAULT_MOMENT_WEIGHT",
    "OFFSET_BOUNDS_M",
    "ContactFit",
    "fit_contact",
    "fit_tradeoff",
    "sole_offset_params",
]

#: Default weight of the joint moments against the ground reactions (see docs/inverse.md).
DEFAULT_MOMENT_WEIGHT = 0.0
#: Box of the sole points in the foot SCS, common to all 4 [m]: from the nominal heel's x
#: plus the first bound to the nominal toe's x plus the second; the same for the sole's y.
OFFSET_BOUNDS_M = MappingProxyType({"x": (-0.06, 0.08), "y": (-0.08, 0.01)})
_JOINTS = ("ankle", "knee", "hip")
# Physical floor for a stiffness: ContactParams needs K > 0; 1 N/m is no contact at all.
_MIN_STIFFNESS_N_PER_M = 1.0
_MAX_CLAMP_PASSES = 6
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


@dataclass(frozen=True, eq=False)
class ContactFit:
    """A tuned contact and how well it reproduces Winter's measurements.

    Attributes:
        params: The contact constants (ground at y = 0).
        sole_offsets_m: (x, y) offsets of the 4 sole points (heel → toe) in the foot SCS
            [m], (4, 2), the same on both feet.
        metrics: [`compute_metrics`][humanbody.compare.compute_metrics] of the
            tuned contact.
        moment_weight: Weight w of the joint moments in the objective, in [0, 1].
        root_weight: Weight of the root residual.
        cost: The objective at the optimum.
        n_evaluations: Objective evaluations, all stages (one per grid candidate).
        n_iterations: Nelder-Mead iterations, all starts and stages.
        n_starts: Starts of the outer search.
        wall_time_s: Wall-clock time of the fit [s].
        result: The inverse dynamics with the tuned contact.
    """

    params: ContactParams
    sole_offsets_m: np.ndarray
    metrics: Mapping[str, float]
    moment_weight: float
    root_weight: float
    cost: float
    n_evaluations: int
    n_iterations: int
    n_starts: int
    wall_time_s: float
    result: InverseDynamicsResult

    def params_dict(self) -> dict[str, float | bool | None]:
        """The tuned values with their units in the names (as the CLI prints them)."""
        out = self.params.to_dict()
        out.update(sole_offset_params(self.sole_offsets_m))
        return out


class _Problem:
    """Precomputed kinematics and targets; evaluates the variable-projection objective.

    Every sole point contributes additively to every row of the linear system (the
    ground reactions of its foot, the torques, the root residual), so the rows are built
    per point, shape (n_points, n_rows, 4) over [K_x, D_x, K_y, D_y], and summed: the same
    code serves the 4 points of a candidate sole and a grid of candidate points.
    """

    def __init__(
        self,
        kin: StrideKinematics,
        reference: GaitReference,
        tau_free: Mapping[str, np.ndarray],
        moment_weight: float,
        root_weight: float,
        horizontal_weight: float = 1.0,
        vertical_exponent: float = 1.0,
    ) -> None:
        self.vertical_exponent, self.reference_depth_m = _vertical_law(
            vertical_exponent, DEFAULT_REFERENCE_DEPTH_M
        )
        n = kin.n_samples
        if reference.n_samples != n or not np.allclose(reference.cycle_pct, kin.cycle_pct):
            raise InputError(
                f"reference ({reference.n_samples} samples) must be on the trajectory's"
                f" {n} samples of the cycle"
            )
        self.n_warmup = kin.n_warmup
        self.nominal = np.asarray(kin.sole_points_m)
        rows = reference.fit_samples
        self.rows = rows
        n_rows = int(rows.sum())
        weight, mass = reference.body_weight_N, reference.body_mass_kg
        self.moment_weight, self.root_weight = moment_weight, root_weight
        s_grf = np.sqrt((1.0 - moment_weight) / (4 * n_rows)) / weight
        s_moment = np.sqrt(moment_weight / (3 * n_rows)) / mass
        s_root_force = np.sqrt(root_weight / (3 * n_rows)) / weight
        s_root_moment = np.sqrt(root_weight / (3 * n_rows)) / mass
        root_force, root_moment = kin.root_residual_free()
        grf = {s: reference.grf_in_world_N[s][rows] for s in FOOT_SIDES}
        # Row blocks: (scale, target). Torques: τ = τ₀ − Jᵀf, so the contact's share of a
        # torque must be τ₀ − Winter's; the root residual τ₀ − Jᵀf must vanish.
        self.horizontal_weight = horizontal_weight
        s_horizontal = s_grf * np.sqrt(horizontal_weight)
        self.blocks = [
            (s, grf[side][:, c]) for side in FOOT_SIDES for c, s in ((0, s_horizontal), (1, s_grf))
        ]
        if moment_weight > 0.0:
            self.blocks += [
                (s_moment, tau_free[j][rows] - reference.joint_moment_Nm[j][rows]) for j in _JOINTS
            ]
        if root_weight > 0.0:
            self.blocks += [
                (s_root_force, root_force[rows, 0]),
                (s_root_force, root_force[rows, 1]),
                (s_root_moment, root_moment[rows]),
            ]
        self.target = np.concatenate([scale * value for scale, value in self.blocks])
        self.vertical_rows = np.r_[n_rows : 2 * n_rows, 3 * n_rows : 4 * n_rows]
        self.target_sq = float(self.target @ self.target)
        self.joint_origin = {j: kin.joint_origin_m[f"right_{j}"][rows] for j in _JOINTS}
        self.root_origin = kin.root_origin_m[rows]
        self.grf_target = grf
        self.scales = (s_grf, s_moment, s_root_force, s_root_moment)
        self.tau_free = {j: tau_free[j][rows] for j in _JOINTS}
        self.winter_moment = {j: reference.joint_moment_Nm[j][rows] for j in _JOINTS}
        self.root_force_free, self.root_moment_free = root_force[rows], root_moment[rows]
        self.contact = {}
        for side in FOOT_SIDES:
            m = kin.contact_motion[side]
            self.contact[side] = (
                m.origin_m[:, :1],
                m.origin_m[:, 1:],
                np.cos(m.pitch_rad)[:, None],
                np.sin(m.pitch_rad)[:, None],
                m.origin_velocity_m_s[:, :1],
                m.origin_velocity_m_s[:, 1:],
                m.angular_velocity_rad_s[:, None],
            )
        applied = kin.applied_motion["left"]
        self.left_applied = (
            applied.origin_m[rows, :1],
            applied.origin_m[rows, 1:],
            np.cos(applied.pitch_rad)[rows, None],
            np.sin(applied.pitch_rad)[rows, None],
        )
        self.n_evaluations = 0

    def geometry(self, local: np.ndarray) -> dict:
        """Per-point regressors on the fit samples for points (P, 2) of the foot SCS."""
        lx, ly = local[:, 0], local[:, 1]
        out = {}
        keep = slice(self.n_warmup, None)
        n, depth_0 = self.vertical_exponent, self.reference_depth_m
        for side in FOOT_SIDES:
            ox, oy, cos, sin, vox, voy, omega = self.contact[side]
            dx, dy = cos * lx - sin * ly, sin * lx + cos * ly
            x, y = ox + dx, oy + dy
            touching = y < 0.0
            starts = touching.copy()
            starts[1:] &= ~touching[:-1]
            start = np.maximum.accumulate(
                np.where(starts, np.arange(x.shape[0])[:, None], 0), axis=0
            )
            anchor = np.take_along_axis(x, start, axis=0)
            x, y, touching = x[keep][self.rows], y[keep][self.rows], touching[keep][self.rows]
            out[side] = {
                "touching": touching,
                "ax": -(x - anchor[keep][self.rows]),
                "bx": -(vox - omega * dy)[keep][self.rows],
                # K_y's regressor: the depth, or the power law's δ₀·(δ/δ₀)ⁿ.
                "ay": -y if n == 1.0 else _power_spring(-y, n, depth_0),
                "by": -(voy + omega * dx)[keep][self.rows],
                "px": x,
                "py": y,
            }
        ox, oy, cos, sin = self.left_applied
        out["left"]["px"] = ox + cos * lx - sin * ly
        out["left"]["py"] = oy + sin * lx + cos * ly
        return out

    def point_rows(self, geo: dict, active: dict) -> np.ndarray:
        """Weighted rows of every point, (P, n_rows, 4): A = rows.sum(0), A·[K_x, D_x, K_y,
        D_y] ≈ target."""
        s_grf, s_moment, s_root_force, s_root_moment = self.scales
        regressors = {}
        for side in FOOT_SIDES:
            g, on = geo[side], active[side]
            regressors[side] = [np.where(on, g[k], 0.0) for k in ("ax", "bx", "ay", "by")]
        p = geo["right"]["ax"].shape[1]
        zero = np.zeros_like(geo["right"]["ax"])
        blocks = []
        s_horizontal = s_grf * np.sqrt(self.horizontal_weight)
        for side in FOOT_SIDES:
            ax, bx, ay, by = regressors[side]
            blocks.append(np.stack([ax, bx, zero, zero], axis=-1) * s_horizontal)
            blocks.append(np.stack([zero, zero, ay, by], axis=-1) * s_grf)
        if self.moment_weight > 0.0:
            ax, bx, ay, by = regressors["right"]
            for joint in _JOINTS:
                o = self.joint_origin[joint]
                rx, ry = geo["right"]["px"] - o[:, :1], geo["right"]["py"] - o[:, 1:]
                blocks.append(np.stack([-ry * ax, -ry * bx, rx * ay, rx * by], axis=-1) * s_moment)
        if self.root_weight > 0.0:
            force_x = force_y = moment = 0.0
            for side in FOOT_SIDES:
                ax, bx, ay, by = regressors[side]
                rx = geo[side]["px"] - self.root_origin[:, :1]
                ry = geo[side]["py"] - self.root_origin[:, 1:]
                force_x = force_x + np.stack([ax, bx, zero, zero], axis=-1)
                force_y = force_y + np.stack([zero, zero, ay, by], axis=-1)
                moment = moment + np.stack([-ry * ax, -ry * bx, rx * ay, rx * by], axis=-1)
            blocks += [force_x * s_root_force, force_y * s_root_force, moment * s_root_moment]
        # (n_samples, P, 4) blocks → (P, n_rows, 4)
        return np.concatenate(blocks, axis=0).transpose(1, 0, 2).reshape(p, -1, 4)

    def solve_local(self, local: np.ndarray) -> tuple[float, np.ndarray]:
        """Cost and [K_x, D_x, K_y, D_y] for sole points (4, 2): inner NNLS, clamp passes.

        The clamp unloads the points whose raw vertical force K_y·δ − D_y·ẏ (δ = −y, or
        the power law's δ₀·(δ/δ₀)ⁿ) is negative;
        those depend on (K_y, D_y). The first guess comes from the vertical reactions
        alone (a few unloaded samples of a rising toe can otherwise dominate the torque
        rows and drive K_y to 0); then the full problem is solved with the points
        unloaded by the previous solution left out, until that set stops changing.
        """
        self.n_evaluations += 1
        geo = self.geometry(local)
        touching = {s: geo[s]["touching"] for s in FOOT_SIDES}

        matrix = self.point_rows(geo, touching).sum(axis=0)
        vertical = self.vertical_rows
        k_y, d_y = _scaled_nnls(matrix[vertical][:, 2:], self.target[vertical])[0]
        active = self._loaded(geo, np.array([0.0, 0.0, k_y, d_y]))
        for _ in range(_MAX_CLAMP_PASSES):
            matrix = self.point_rows(geo, active).sum(axis=0)
            kd, residual = _scaled_nnls(matrix, self.target)
            loaded = self._loaded(geo, kd)
            if all(np.array_equal(loaded[s], active[s]) for s in FOOT_SIDES):
                break
            active = loaded
        return residual, kd

    @staticmethod
    def _loaded(geo: dict, kd: np.ndarray) -> dict:
        """Touching points whose raw vertical force with kd's (K_y, D_y) is not negative."""
        return {
            s: geo[s]["touching"] & (kd[2] * geo[s]["ay"] + kd[3] * geo[s]["by"] >= 0.0)
            for s in FOOT_SIDES
        }

    def candidate_rows(
        self, candidates: np.ndarray, allowed: Sequence[np.ndarray]
    ) -> tuple[np.ndarray, list[np.ndarray], tuple[np.ndarray, ...]]:
        """Rows of the candidate points and their Gram products, for `grid_search`.

        Candidates that never touch the ground on the fit samples have zero rows: all of
        them are the same "unused point", so only one of each point's set is kept.

        Returns:
            The kept candidates (C', 2), each point's allowed indices among them, and the
            rows (C', n_rows, 4), RᵀR (C', 4, 4) and Rᵀb (C', 4).
        """
        geo = self.geometry(candidates)
        rows = self.point_rows(geo, {s: geo[s]["touching"] for s in FOOT_SIDES})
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
        return candidates[index], remapped, (rows, rows_t @ rows, rows_t @ self.target)

    def grid_search(
        self,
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
            prepared: `candidate_rows` of the candidates.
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
                h = rest.T @ self.target + rtb[options]
                costs = _nonnegative_costs(gram, h, self.target_sq)
                self.n_evaluations += len(options)
                best = int(options[np.argmin(costs)])
                if best != chosen[i] and costs.min() < cost - 1e-15:
                    chosen[i], cost, moved = best, float(costs.min()), True
                else:
                    cost = min(cost, float(costs[np.searchsorted(options, chosen[i])]))
            if not moved:
                break
        return chosen, cost

    def refine(
        self,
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
            The points and the cost (the clamp ignored, as in `grid_search`).
        """
        current = np.array(local, dtype=float)
        cost = np.inf
        for x_half, x_step, y_half, y_step in levels:
            x_offsets = np.arange(-x_half, x_half + 1e-12, x_step) if fit_x else np.zeros(1)
            y_offsets = np.arange(-y_half, y_half + 1e-12, y_step)
            grid = np.stack(np.meshgrid(x_offsets, y_offsets, indexing="ij"), -1).reshape(-1, 2)
            for _ in range(max_sweeps):
                # The clamp's unloaded points from the current (K_y, D_y).
                cost, kd = self.solve_local(current)
                geo = self.geometry(current)
                rows = self.point_rows(geo, self._loaded(geo, kd))
                moved = False
                for i in range(4):
                    options = np.clip(current[i] + grid, low, high)
                    geo = self.geometry(options)
                    candidate = self.point_rows(geo, self._loaded(geo, kd))
                    rest = rows.sum(axis=0) - rows[i]
                    cross = rest.T @ candidate
                    gram = rest.T @ rest + cross + cross.transpose(0, 2, 1)
                    gram = gram + candidate.transpose(0, 2, 1) @ candidate
                    h = rest.T @ self.target + candidate.transpose(0, 2, 1) @ self.target
                    costs = _nonnegative_costs(gram, h, self.target_sq)
                    self.n_evaluations += len(options)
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


def sole_offset_params(sole_offsets_m: np.ndarray) -> dict[str, float]:
    """The sole offsets as named parameters: ``sole_0_heel_offset_x_m``, … (heel to toe)."""
    out = {}
    for i, name in enumerate(CONTACT_POINT_NAMES):
        out[f"{name}_offset_x_m"] = float(sole_offsets_m[i, 0])
        out[f"{name}_offset_y_m"] = float(sole_offsets_m[i, 1])
    return out


def _scaled_nnls(matrix: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float]:
    """Non-negative least squares with the columns scaled to unit norm (K and D differ
    by orders of magnitude); returns the solution and the squared residual norm."""
    scale = np.linalg.norm(matrix, axis=0)
    scale[scale == 0.0] = 1.0
    solution, residual = nnls(matrix / scale, target)
    return solution / scale, float(residual**2)


def _nonnegative_costs(gram: np.ndarray, h: np.ndarray, b_sq: float) -> np.ndarray:
    """min ||Aθ − b||² over θ ≥ 0 from batched normal equations (C, 4, 4), (C, 4).

    On its support S the non-negative optimum is the unconstrained optimum of the
    restricted problem, whose cost is ||b||² − h_Sᵀθ_S; the best feasible support wins
    (supports of 1 and 2 variables in closed form, 3 and 4 by a batched solve).
    """
    best = np.full(gram.shape[0], b_sq)
    tiny = 1e-300  # a candidate that never touches has zero rows: no division by zero

    def keep(theta: np.ndarray, value: np.ndarray) -> None:
        nonlocal best
        feasible = np.all(theta >= 0.0, axis=1)
        best = np.where(feasible & (value < best), value, best)

    for i in range(4):
        g, hi = gram[:, i, i] + tiny, h[:, i]
        keep((hi / g)[:, None], b_sq - hi * hi / g)
    for i in range(4):
        for j in range(i + 1, 4):
            a, b, d = gram[:, i, i], gram[:, i, j], gram[:, j, j]
            det = a * d - b * b
            ok = det > 1e-12 * (a * d + tiny)
            det = np.where(ok, det, 1.0)
            ti = (d * h[:, i] - b * h[:, j]) / det
            tj = (a * h[:, j] - b * h[:, i]) / det
            theta = np.where(ok[:, None], np.stack([ti, tj], axis=1), -1.0)
            keep(theta, b_sq - ti * h[:, i] - tj * h[:, j])
    for support in ([0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3], [0, 1, 2, 3]):
        sub = gram[:, support][:, :, support]
        ridge = 1e-12 * np.trace(sub, axis1=1, axis2=2) + tiny
        sub = sub + ridge[:, None, None] * np.eye(len(support))
        theta = np.linalg.solve(sub, h[:, support][..., None])[..., 0]
        keep(theta, b_sq - np.sum(theta * h[:, support], axis=1))
    return best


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


def _params_from(
    kd: np.ndarray, friction: float | None, vertical_exponent: float
) -> ContactParams:
    return ContactParams(
        K_x_N_per_m=max(float(kd[0]), _MIN_STIFFNESS_N_PER_M),
        K_y_N_per_m=max(float(kd[2]), _MIN_STIFFNESS_N_PER_M),
        D_x_Ns_per_m=float(kd[1]),
        D_y_Ns_per_m=float(kd[3]),
        friction_coefficient=friction,
        vertical_exponent=vertical_exponent,
    )


def _force_cost(problem: _Problem, geo: dict, force: np.ndarray) -> float:
    """The objective from per-point forces (n_rows, 8, 2): the same rows as the linear
    system, for the nonlinear friction law."""
    s_grf, s_moment, s_root_force, s_root_moment = problem.scales
    per_foot = {"right": force[:, :4], "left": force[:, 4:]}
    total = 0.0
    for side in FOOT_SIDES:
        f = per_foot[side].sum(axis=1)
        total += np.sum(((f - problem.grf_target[side]) * s_grf) ** 2)
    if problem.moment_weight > 0.0:
        f = per_foot["right"]
        px, py = geo["right"]["px"], geo["right"]["py"]
        for joint in _JOINTS:
            o = problem.joint_origin[joint]
            contact_moment = ((px - o[:, :1]) * f[..., 1] - (py - o[:, 1:]) * f[..., 0]).sum(1)
            tau = problem.tau_free[joint] - contact_moment
            total += np.sum(((tau - problem.winter_moment[joint]) * s_moment) ** 2)
    if problem.root_weight > 0.0:
        moment = np.zeros(force.shape[0])
        for side in FOOT_SIDES:
            f = per_foot[side]
            rx = geo[side]["px"] - problem.root_origin[:, :1]
            ry = geo[side]["py"] - problem.root_origin[:, 1:]
            moment += (rx * f[..., 1] - ry * f[..., 0]).sum(1)
        total += np.sum(((problem.root_force_free - force.sum(axis=1)) * s_root_force) ** 2)
        total += np.sum(((problem.root_moment_free - moment) * s_root_moment) ** 2)
    return float(total)


def _friction_stage(
    problem: _Problem, kin: StrideKinematics, local: np.ndarray, kd: np.ndarray
) -> tuple[ContactParams, float, int, int]:
    """Fit (μ, K_x, D_x) of the slipping anchor, the geometry and (K_y, D_y) fixed.

    A coarse grid of (μ, K_x, D_x) first (the cost is rough in K_x: slips switch on and
    off), then Nelder-Mead in log space from the best two grid points.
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
        return _force_cost(problem, geo, force[keep][problem.rows])

    grid = np.log(np.array(np.meshgrid(*_FRICTION_GRID, indexing="ij")).reshape(3, -1).T)
    costs = np.array([cost(point) for point in grid])
    best, iterations, evaluations = None, 0, len(grid)
    for start in grid[np.argsort(costs)[:_FRICTION_STARTS]]:
        found = minimize(
            cost,
            start,
            method="Nelder-Mead",
            bounds=np.log(_FRICTION_BOUNDS),
            options={"maxfev": _FRICTION_EVALUATIONS, "xatol": 1e-3, "fatol": 1e-12},
        )
        iterations += int(found.nit)
        evaluations += int(found.nfev)
        if best is None or found.fun < best.fun:
            best = found
    return params_of(best.x), float(best.fun), iterations, evaluations


def fit_contact(
    body: BodyModel,
    trajectory: Trajectory,
    reference: GaitReference,
    *,
    moment_weight: float = DEFAULT_MOMENT_WEIGHT,
    root_weight: float = 0.0,
    friction: bool = True,
    geometry_horizontal_weight: float | None = None,
    fit_x_offsets: bool = True,
    n_starts: int = 3,
    seed: int = 0,
    max_evaluations: int = 300,
    left_foot: str = "model",
    kinematics: StrideKinematics | None = None,
    initial_offsets_m: np.ndarray | None = None,
    vertical_exponent: float = 1.0,
) -> ContactFit:
    """Tune K_x, K_y, D_x, D_y, the sole offsets and optionally μ (module docstring).

    Search (module docstring): coordinate descent of the 4 points over a grid of
    candidate points from ``n_starts`` starts (the first is the nominal sole at the depth
    of Winter's markers above the floor, the others random, seeded), the same on finer
    local grids, a bounded Nelder-Mead polish, then the friction stage.

    Args:
        body: A planar model.
        trajectory: The motion: one stride (cycle 0 → 100 %; a warm-up stride sets the
            touchdown anchors, [`inverse`][humanbody.dynamics.inverse]) or any recorded stretch
            with both
            feet on their own motion (pass ``kinematics`` from
            [`compute_stride_kinematics`][humanbody.dynamics.inverse.compute_stride_kinematics]
            with ``left_foot="model", periodic=False``; a foot already on the ground at the first
            sample is anchored there).
        reference: Winter's reactions and moments on its samples
            ([`winter_reference`][humanbody.compare.winter_reference]).
        moment_weight: w in [0, 1]: 0 fits the ground reactions only, 1 the moments only.
        root_weight: Weight (>= 0) of the root residual.
        friction: Fit the slipping anchor's μ (else the paper's pure anchored spring).
        geometry_horizontal_weight: Weight in [0, 1] of the (anchored) horizontal reaction
            in the geometry search; default 0 with friction (the friction stage refits the
            horizontal law), 1 without. 1 with friction trades about 2 % BW of vertical
            RMSE for 1 % BW of horizontal RMSE on Winter's stride (docs/inverse.md).
        fit_x_offsets: Fit x and y offsets (else y only).
        n_starts: Starts of the grid search (>= 1).
        seed: Seed of the random starts.
        max_evaluations: Objective evaluations of the Nelder-Mead polish.
        left_foot: See [`inverse`][humanbody.dynamics.inverse].
        kinematics: Precomputed
            [`compute_stride_kinematics`][humanbody.dynamics.inverse.compute_stride_kinematics] of
            the same trajectory (saves a pass when fitting many weights); its ``left_foot`` then
            wins over the argument.
        initial_offsets_m: Sole offsets (4, 2) [m] of a previous fit, refined as well as
            the grid search's best (continuation over weights,
            [`fit_tradeoff`][humanbody.dynamics.tuning.fit_tradeoff]).
        vertical_exponent: Fixed exponent n in (0, 3] of the vertical spring, reference
            depth δ₀ =
            [`DEFAULT_REFERENCE_DEPTH_M`][humanbody.contact.params.DEFAULT_REFERENCE_DEPTH_M]
            (module docstring); 1 is the paper's linear law.

    Returns:
        The tuned contact with its metrics and diagnostics.

    Raises:
        InputError: Bad weights or counts. FitError: no sole point reaches the ground.
    """
    started = time.perf_counter()
    w = float_in_range("moment_weight", moment_weight, 0.0, 1.0)
    w_root = nonnegative_float("root_weight", root_weight)
    n = _vertical_law(vertical_exponent, DEFAULT_REFERENCE_DEPTH_M)[0]
    for name, value, least in (
        ("n_starts", n_starts, 1),
        ("max_evaluations", max_evaluations, 10),
    ):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < least:
            raise InputError(f"{name} must be an integer >= {least}, got {value!r}")
    if not isinstance(reference, GaitReference):
        raise InputError(f"reference must be a GaitReference, got {type(reference).__name__}")
    kin = kinematics or compute_stride_kinematics(body, trajectory, left_foot=left_foot)
    tau_free = {j: kin.tau_free[:, body.v_index(f"right_{j}")] for j in _JOINTS}
    problem = _Problem(kin, reference, tau_free, w, w_root, vertical_exponent=n)
    if geometry_horizontal_weight is None:
        # With friction the horizontal law is refitted afterwards: by default the geometry
        # search leaves out the anchored law's horizontal reaction, which it replaces.
        geometry_horizontal_weight = 0.0 if friction else 1.0
    w_h = float_in_range("geometry_horizontal_weight", geometry_horizontal_weight, 0.0, 1.0)
    search = (
        _Problem(kin, reference, tau_free, w, w_root, w_h, vertical_exponent=n)
        if w_h != 1.0
        else problem
    )
    nominal = problem.nominal
    candidates, allowed = _candidates(nominal, fit_x_offsets)
    depth = np.array([0.0, _START_DEPTH_M])
    rng = np.random.default_rng(seed)
    candidates, allowed, prepared = search.candidate_rows(candidates, allowed)
    best_cost, best_choice = np.inf, None
    for k in range(int(n_starts)):
        if k == 0:
            start = [_nearest(candidates, allowed[i], nominal[i] + depth) for i in range(4)]
        else:
            start = [int(rng.choice(allowed[i])) for i in range(4)]
        choice, cost = search.grid_search(prepared, allowed, start)
        if cost < best_cost:
            best_cost, best_choice = cost, choice
    low, high = _region(nominal)
    first, first_cost = search.refine(
        candidates[best_choice], fit_x_offsets, _REFINE_LEVELS_M, low, high
    )
    if initial_offsets_m is not None:
        initial = finite_array("initial_offsets_m", initial_offsets_m, (4, 2))
        start = np.clip(nominal + initial, low, high)
        if not fit_x_offsets:
            start[:, 0] = nominal[:, 0]
        other, other_cost = search.refine(start, fit_x_offsets, _REFINE_LEVELS_M, low, high)
        if other_cost < first_cost:
            first = other
    if fit_x_offsets:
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
        lambda z: search.solve_local(to_local(z))[0],
        x0,
        method="Nelder-Mead",
        bounds=bounds,
        options={"maxfev": int(max_evaluations), "xatol": 1e-7, "fatol": 1e-14, "adaptive": True},
    )
    iterations = int(polish.nit)
    local = to_local(polish.x)
    local = local[np.argsort(local[:, 0], kind="stable")]  # heel → toe (the law is symmetric)
    cost, kd = search.solve_local(local)
    if kd[2] <= 0.0 or not np.isfinite(cost):
        raise FitError(
            "the contact fit gave K_y = 0: no sole point reaches the ground at the best offsets"
        )
    if friction:
        params, cost, n_iter, _ = _friction_stage(problem, kin, local, kd)
        iterations += n_iter
    else:
        cost, kd = problem.solve_local(local)
        params = _params_from(kd, None, n)
    offsets = local - nominal
    result = inverse_dynamics(
        body,
        trajectory,
        params,
        sole_offsets_m=offsets,
        left_foot=kin.left_foot,
        periodic=kin.periodic,
    )
    return ContactFit(
        params=params,
        sole_offsets_m=offsets,
        metrics=MappingProxyType(compute_metrics(result, reference)),
        moment_weight=w,
        root_weight=w_root,
        cost=float(cost),
        n_evaluations=problem.n_evaluations
        + (search.n_evaluations if search is not problem else 0),
        n_iterations=iterations,
        n_starts=int(n_starts),
        wall_time_s=time.perf_counter() - started,
        result=result,
    )


def fit_tradeoff(
    body: BodyModel,
    trajectory: Trajectory,
    reference: GaitReference,
    weights: Sequence[float],
    **options,
) -> list[ContactFit]:
    """One [`fit_contact`][humanbody.dynamics.tuning.fit_contact] per moment weight, in the given
    order.

    The kinematics are computed once, and each fit also refines the previous weight's
    sole offsets (continuation), so that neighbouring weights do not land in unrelated
    local minima of the rough geometry search.
    """
    if len(weights) < 1:
        raise InputError("weights must hold at least one moment weight")
    kin = compute_stride_kinematics(body, trajectory, left_foot=options.pop("left_foot", "model"))
    fits: list[ContactFit] = []
    for w in weights:
        previous = fits[-1].sole_offsets_m if fits else None
        fits.append(
            fit_contact(
                body,
                trajectory,
                reference,
                moment_weight=w,
                kinematics=kin,
                initial_offsets_m=previous,
                **options,
            )
        )
    return fits
