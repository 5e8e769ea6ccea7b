"""The contact tuning's least-squares problem: linear in K and D once the sole points sit.

Variable projection: once the 4 sole points are placed in the foot SCS, the contact intervals
and the touchdown anchors are fixed and the pure anchored law is linear in (K_x, D_x) and (K_y,
D_y) (as in [`contact_force_basis`][humanbody.contact.basis.contact_force_basis]; for a power-law
vertical spring of fixed exponent n, K_y's regressor is δ₀·(δ/δ₀)ⁿ); so are the joint torques
and the root residual, by the linearity of RNEA in the external forces (τ = τ₀ − Σ Jᵀf).
[`ContactFitProblem`][humanbody.tuning.problem.ContactFitProblem] builds those rows
and solves the inner non-negative least squares for given points;
[`nonnegative_costs`][humanbody.tuning.problem.nonnegative_costs] solves the same
4-variable problem in closed form for a batch of candidates. The search over the points is
[`tuning_search`][humanbody.tuning.search]'s, the fit
[`tuning`][humanbody.tuning.fit]'s.

Objective (all samples of the stride but the closing one):
``(1 − w)·mean((ΔF/BW)²) + w·mean((Δτ/m)²) + w_root·mean((R/BW)² + (M/m)²)
+ w_cop·mean((C/m)²)`` with ΔF the ground-reaction errors of both feet (x and y), Δτ the
ankle, knee and hip torque errors against the reference moments (by default the right leg's
against Winter's on every sample; a trial's both legs, each over its own stance,
[`LegMoments`][humanbody.tuning.problem.LegMoments]), R, M the root residual force and
moment, C the moment of each foot's modelled reaction about the measured centre of pressure
(where the measured foot carries more than ``COP_MIN_LOAD_BW`` of body weight): zero when the
model's reaction passes through the measured point, and F_y·Δx_cop for a force at the ground,
so C/m is the part of the ankle-moment error due to the point, in N·m/kg; BW body weight, m
body mass.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from ..compare import GaitReference
from ..contact.basis import _power_spring
from ..contact.params import DEFAULT_REFERENCE_DEPTH_M, _vertical_law
from ..dynamics.stride_kinematics import FOOT_SIDES, StrideKinematics
from ..exceptions import InputError

__all__ = [
    "COP_MIN_LOAD_BW",
    "JOINTS",
    "ContactFitProblem",
    "LegMoments",
    "batched_nnls",
    "nonnegative_costs",
]

JOINTS = ("ankle", "knee", "hip")
"""The joints of a leg whose torques enter the objective."""
COP_MIN_LOAD_BW = 0.05
"""The measured vertical force above which a foot's centre of pressure enters the objective
[body weights]: below it a force plate's centre of pressure is dominated by noise."""
# Passes of the clamp (unloaded points out) in the inner problem, at most.
_MAX_CLAMP_PASSES = 6


@dataclass(frozen=True, eq=False)
class LegMoments:
    """One leg's joint moments as rows of the objective, over the samples where they count.

    Attributes:
        tau_free: ``JOINTS`` → that leg's ``pin.rnea`` torque without contact [N·m], (n,).
        moment_Nm: ``JOINTS`` → the reference moment on the distal segment [N·m], (n,).
        samples: The samples whose moments enter the objective (e.g. the foot's own
            stance), (n,) bool.

    Examples:
        >>> n = 5
        >>> leg = LegMoments(
        ...     {j: np.zeros(n) for j in JOINTS}, {j: np.ones(n) for j in JOINTS}, np.ones(n, bool)
        ... )
        >>> int(leg.samples.sum())
        5
        >>> LegMoments({}, {}, np.ones(n, bool))
        Traceback (most recent call last):
        ...
        humanbody.exceptions.InputError: tau_free needs the keys ('ankle', 'knee', 'hip'), got []
    """

    tau_free: Mapping[str, np.ndarray]
    moment_Nm: Mapping[str, np.ndarray]
    samples: np.ndarray

    def __post_init__(self) -> None:
        samples = np.asarray(self.samples)
        if samples.dtype != bool or samples.ndim != 1:
            raise InputError(
                f"samples must be a 1-D bool array, got {samples.dtype} {samples.shape}"
            )
        for name in ("tau_free", "moment_Nm"):
            value = getattr(self, name)
            if not isinstance(value, Mapping) or set(value) != set(JOINTS):
                keys = sorted(value) if isinstance(value, Mapping) else value
                raise InputError(f"{name} needs the keys {JOINTS}, got {keys}")
            arrays = {j: np.asarray(value[j], dtype=float) for j in JOINTS}
            if any(a.shape != samples.shape for a in arrays.values()):
                raise InputError(f"{name}'s arrays must have the samples' shape {samples.shape}")
            object.__setattr__(self, name, arrays)
        object.__setattr__(self, "samples", samples.copy())


class ContactFitProblem:
    """The tuning's weighted least-squares problem on one motion: kinematics and targets.

    Rows: the ground reactions of both feet (x and y), the right ankle, knee and hip torques
    (when ``moment_weight`` > 0) and the root residual (when ``root_weight`` > 0) on the
    reference's fit samples, each block scaled so that the squared residual is the
    objective (module docstring). Every sole point contributes additively to every row, so
    the rows are built per point, shape (n_points, n_rows, 4) over [K_x, D_x, K_y, D_y], and
    summed: the same code serves the 4 points of a candidate sole and a grid of candidate
    points ([`tuning_search`][humanbody.tuning.search]).
    [`solve_local`][humanbody.tuning.problem.ContactFitProblem.solve_local] is the
    inner problem for given points; ``n_evaluations`` counts the objective evaluations.

    Examples:
        >>> from humanbody import load_model, load_winter, winter_reference, winter_subject
        >>> from humanbody import winter_stride_trajectory
        >>> from humanbody.dynamics.stride_kinematics import compute_stride_kinematics
        >>> gait, body = load_winter(), load_model(winter_subject())
        >>> stride = winter_stride_trajectory(body, gait)
        >>> kin = compute_stride_kinematics(body, stride, left_foot="shifted_right")
        >>> tau_free = {j: kin.tau_free[:, body.v_index(f"right_{j}")] for j in JOINTS}
        >>> problem = ContactFitProblem(kin, winter_reference(gait, stride), tau_free, 0.0, 0.0)
        >>> lowered = problem.nominal + [0.0, -0.035]  # the sole 3.5 cm lower: on the floor
        >>> cost, kd = problem.solve_local(lowered)
        >>> bool(cost < 0.1), bool(kd[2] > 0.0), problem.n_evaluations
        (True, True, 1)

    Args:
        kin: The motion's kinematics.
        reference: Winter's reactions and moments on its samples.
        tau_free: Right ankle, knee and hip (``JOINTS``) → ``pin.rnea`` without contact
            [N·m], (n,).
        moment_weight: Weight w in [0, 1] of the torque rows against the reactions.
        root_weight: Weight (>= 0) of the root residual's rows.
        horizontal_weight: Weight in [0, 1] of the horizontal reaction's rows.
        vertical_exponent: Exponent n of the vertical spring (1: the paper's linear law).
        cop_weight: Weight (>= 0) of the centre-of-pressure rows.
        cop_point_m: With ``cop_weight`` > 0: ``"right"``/``"left"`` → the measured
            reaction's world point of application on the model [m], (n, 2)
            ([`compute_measured_reactions`][humanbody.dynamics.inverse.compute_measured_reactions]).
        leg_moments: ``"right"``/``"left"`` → the
            [`LegMoments`][humanbody.tuning.problem.LegMoments] whose torque rows enter the
            objective (e.g. both legs of a trial, each over its own stance); default the right
            leg, ``tau_free`` against the reference's moments on every fit sample.

    Attributes:
        nominal: The model's 4 sole points (heel → toe) in the foot SCS [m], (4, 2).
        rows: The reference's fit samples, (n,) bool.
        target: The weighted target b of A·[K_x, D_x, K_y, D_y] ≈ b, (n_rows,).
        scales: Row weights of the reactions, torques, root force and root moment.
        n_evaluations: Objective evaluations so far (one per candidate point scored).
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
        cop_weight: float = 0.0,
        cop_point_m: Mapping[str, np.ndarray] | None = None,
        leg_moments: Mapping[str, LegMoments] | None = None,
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
        if leg_moments is None:
            every = np.ones(n, dtype=bool)
            leg_moments = {"right": LegMoments(tau_free, reference.joint_moment_Nm, every)}
        # Per leg: the rows that count (0/1), and its torques without contact and reference.
        self.legs = {}
        for side, leg in leg_moments.items():
            if side not in FOOT_SIDES or not isinstance(leg, LegMoments):
                raise InputError(
                    f"leg_moments must map 'right'/'left' to LegMoments, got {side!r}"
                )
            if leg.samples.shape != (n,):
                raise InputError(f"leg_moments[{side!r}] must be on the {n} samples")
            self.legs[side] = (
                leg.samples[rows].astype(float),
                {j: leg.tau_free[j][rows] for j in JOINTS},
                {j: leg.moment_Nm[j][rows] for j in JOINTS},
            )
        n_moment_rows = len(JOINTS) * sum(int(m.sum()) for m, _, _ in self.legs.values())
        s_grf = np.sqrt((1.0 - moment_weight) / (4 * n_rows)) / weight
        s_moment = np.sqrt(moment_weight / max(n_moment_rows, 1)) / mass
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
            for mask, free, moment in self.legs.values():
                self.blocks += [(s_moment, mask * (free[j] - moment[j])) for j in JOINTS]
        if root_weight > 0.0:
            self.blocks += [
                (s_root_force, root_force[rows, 0]),
                (s_root_force, root_force[rows, 1]),
                (s_root_moment, root_moment[rows]),
            ]
        self.cop_weight = cop_weight
        self.cop_rows, self.cop_point = {}, {}
        if cop_weight > 0.0:
            if cop_point_m is None:
                raise InputError("cop_weight > 0 needs cop_point_m, the measured points")
            for side in FOOT_SIDES:
                self.cop_rows[side] = grf[side][:, 1] > COP_MIN_LOAD_BW * weight
                self.cop_point[side] = np.asarray(cop_point_m[side], dtype=float)[rows]
            n_cop = sum(int(m.sum()) for m in self.cop_rows.values())
            self.s_cop = np.sqrt(cop_weight / max(n_cop, 1)) / mass
            self.blocks += [(self.s_cop, np.zeros(n_rows)) for _ in FOOT_SIDES]
        self.target = np.concatenate([scale * value for scale, value in self.blocks])
        self.vertical_rows = np.r_[n_rows : 2 * n_rows, 3 * n_rows : 4 * n_rows]
        self.target_sq = float(self.target @ self.target)
        origin = kin.joint_origin_m
        self.joint_origin = {
            side: {j: origin[f"{side}_{j}"][rows] for j in JOINTS} for side in self.legs
        }
        self.root_origin = kin.root_origin_m[rows]
        self.grf_target = grf
        self.scales = (s_grf, s_moment, s_root_force, s_root_moment)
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

    def geometry(
        self,
        local: np.ndarray,
        contact: Mapping[str, tuple] | None = None,
        left_applied: tuple | None = None,
    ) -> dict:
        """Per-point regressors on the fit samples for points (P, 2) of the foot SCS.

        Every argument may carry leading batch dimensions (…): a batch of candidate paths
        or sole points, evaluated together; the outputs then carry them too.

        Args:
            local: The points in the foot SCS [m], (…, P, 2).
            contact: The feet's motion where the law is evaluated, in the layout of
                ``self.contact`` (a corrected path, (…, n, 1) arrays,
                [`path_correction`][humanbody.tuning.path_correction]); default the
                kinematics'.
            left_applied: The left foot's motion where its forces act, in the layout of
                ``self.left_applied``; default the kinematics'.

        Returns:
            Per foot: ``touching`` (…, n_rows, P) bool, the regressors ``ax``, ``bx``, ``ay``,
            ``by`` of K_x, D_x, K_y, D_y (the anchored law's force is K·a + D·b) and the
            world point ``px``, ``py`` where the force acts on the model (…, n_rows, P).
        """
        local = np.asarray(local, dtype=float)
        lx, ly = local[..., None, :, 0], local[..., None, :, 1]
        out = {}
        fit = self.n_warmup + np.flatnonzero(self.rows)  # the fit samples, warm-up skipped
        n, depth_0 = self.vertical_exponent, self.reference_depth_m
        contact = self.contact if contact is None else contact
        for side in FOOT_SIDES:
            vox, voy, omega = contact[side][4:]
            dx, dy, x, y, touching, start = _foot_points(contact[side], lx, ly)
            anchor = np.take_along_axis(x, start, axis=-2)
            x, y, touching = x[..., fit, :], y[..., fit, :], touching[..., fit, :]
            out[side] = {
                "touching": touching,
                "ax": -(x - anchor[..., fit, :]),
                "bx": -(vox - omega * dy)[..., fit, :],
                # K_y's regressor: the depth, or the power law's δ₀·(δ/δ₀)ⁿ.
                "ay": -y if n == 1.0 else _power_spring(-y, n, depth_0),
                "by": -(voy + omega * dx)[..., fit, :],
                "px": x,
                "py": y,
            }
        ox, oy, cos, sin = self.left_applied if left_applied is None else left_applied
        out["left"]["px"] = ox + cos * lx - sin * ly
        out["left"]["py"] = oy + sin * lx + cos * ly
        return out

    def point_rows(
        self, geo: dict, active: dict, *, summed: bool = False, offset_weight: float = 1.0
    ) -> np.ndarray:
        """Weighted rows of every point, (…, P, n_rows, 4): A = rows.sum(-3),
        A·[K_x, D_x, K_y, D_y] ≈ target; ``active`` (per foot, (…, n_rows, P) bool) are the
        points that carry force. With ``summed``, A itself, (…, n_rows, 4): the points summed
        before the rows are stacked (a batch of candidates at a quarter of the memory).

        Every row is bilinear in the regressors (ax, bx, ay, by) and (w, px, py): a force row
        is w times a regressor, a moment row a regressor times a lever (px − w·o, py − w·o)
        about a fixed point o; ``offset_weight`` is w, 1 for A itself. So A's derivative
        along a change of the geometry is the rows of the regressors' change at w = 1 plus
        those of the points' change (dpx, dpy) with the regressors at w = 0
        ([`path_jacobian`][humanbody.tuning.path_jacobian])."""
        w = offset_weight
        s_grf, s_moment, s_root_force, s_root_moment = self.scales
        regressors = {}
        for side in FOOT_SIDES:
            g, on = geo[side], active[side]
            regressors[side] = [np.where(on, g[k], 0.0) for k in ("ax", "bx", "ay", "by")]
        shape = geo["right"]["ax"].shape
        zero = np.zeros(shape[:-1] if summed else shape)
        per_row = (-1, 1) if summed else (-1, 1, 1)  # a row weight against a block

        def row(*columns: np.ndarray | None) -> np.ndarray:
            picked = [zero if c is None else (c.sum(axis=-1) if summed else c) for c in columns]
            return np.stack(picked, axis=-1)

        blocks = []
        s_horizontal = s_grf * np.sqrt(self.horizontal_weight)
        for side in FOOT_SIDES:
            ax, bx, ay, by = regressors[side]
            blocks.append(row(ax, bx, None, None) * (w * s_horizontal))
            blocks.append(row(None, None, ay, by) * (w * s_grf))
        if self.moment_weight > 0.0:
            for side, (mask, _, _) in self.legs.items():
                ax, bx, ay, by = regressors[side]
                scale = s_moment * mask.reshape(per_row)
                for joint in JOINTS:
                    o = self.joint_origin[side][joint]
                    rx, ry = geo[side]["px"] - w * o[:, :1], geo[side]["py"] - w * o[:, 1:]
                    blocks.append(row(-ry * ax, -ry * bx, rx * ay, rx * by) * scale)
        if self.root_weight > 0.0:
            force_x = force_y = moment = 0.0
            for side in FOOT_SIDES:
                ax, bx, ay, by = regressors[side]
                rx = geo[side]["px"] - w * self.root_origin[:, :1]
                ry = geo[side]["py"] - w * self.root_origin[:, 1:]
                force_x = force_x + w * row(ax, bx, None, None)
                force_y = force_y + w * row(None, None, ay, by)
                moment = moment + row(-ry * ax, -ry * bx, rx * ay, rx * by)
            blocks += [force_x * s_root_force, force_y * s_root_force, moment * s_root_moment]
        if self.cop_weight > 0.0:
            for side in FOOT_SIDES:
                ax, bx, ay, by = regressors[side]
                c, keep = self.cop_point[side], self.cop_rows[side][:, None]
                rx = np.where(keep, geo[side]["px"] - w * c[:, :1], 0.0)
                ry = np.where(keep, geo[side]["py"] - w * c[:, 1:], 0.0)
                blocks.append(row(-ry * ax, -ry * bx, rx * ay, rx * by) * self.s_cop)
        if summed:
            return np.concatenate(blocks, axis=-2)
        # (…, n_samples, P, 4) blocks → (…, P, n_rows, 4)
        return np.moveaxis(np.concatenate(blocks, axis=-3), -2, -3)

    def solve_local(self, local: np.ndarray) -> tuple[float, np.ndarray]:
        """Cost and [K_x, D_x, K_y, D_y] for sole points (4, 2): inner NNLS, clamp passes.

        The clamp unloads the points whose raw vertical force K_y·δ − D_y·ẏ (δ = −y, or the
        power law's δ₀·(δ/δ₀)ⁿ) is negative; those depend on (K_y, D_y). The first guess
        comes from the vertical reactions alone (a few unloaded samples of a rising toe can
        otherwise dominate the torque rows and drive K_y to 0); then the full problem is
        solved with the points unloaded by the previous solution left out, until that set
        stops changing.
        """
        _, kd, _, cost = self.solve_geometry(self.geometry(local))
        return cost, kd

    def solve_geometry(self, geo: dict) -> tuple[np.ndarray, np.ndarray, dict, float]:
        """The inner problem of `solve_local` for a geometry (``geometry``'s output): the
        weighted residual vector A·kd − target (n_rows,), kd = [K_x, D_x, K_y, D_y], the
        points that carry force (per foot, (n_rows, 4) bool) and the cost (the squared
        residual norm)."""
        self.n_evaluations += 1
        touching = {s: geo[s]["touching"] for s in FOOT_SIDES}

        matrix = self.point_rows(geo, touching).sum(axis=0)
        vertical = self.vertical_rows
        k_y, d_y = _scaled_nnls(matrix[vertical][:, 2:], self.target[vertical])[0]
        active = self.loaded(geo, np.array([0.0, 0.0, k_y, d_y]))
        for _ in range(_MAX_CLAMP_PASSES):
            matrix = self.point_rows(geo, active).sum(axis=0)
            kd, cost = _scaled_nnls(matrix, self.target)
            loaded = self.loaded(geo, kd)
            if all(np.array_equal(loaded[s], active[s]) for s in FOOT_SIDES):
                break
            active = loaded
        return matrix @ kd - self.target, kd, active, cost

    def solve_geometry_batch(self, geo: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`solve_geometry` for a batch of C geometries at once (``geometry`` of batched
        paths, arrays (C, n_rows, P)): the residuals (C, n_rows), kd (C, 4) and the costs
        (C,). The same clamp passes, run on the whole batch until no candidate's loaded set
        changes (a candidate whose set has settled gives the same solution again); the
        non-negative least squares by [`batched_nnls`][humanbody.tuning.problem.batched_nnls].
        """
        matrix, kd, cost, _ = self.solve_geometry_rows(geo)
        return (matrix @ kd[..., None])[..., 0] - self.target, kd, cost

    def solve_geometry_rows(self, geo: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
        """`solve_geometry_batch` with what its solution rests on: the rows A (C, n_rows, 4)
        of the points that carry force, kd (C, 4), the costs (C,) and those points (per foot,
        (C, n_rows, P) bool)."""
        self.n_evaluations += geo["right"]["touching"].shape[0]
        touching = {s: geo[s]["touching"] for s in FOOT_SIDES}
        matrix = self.point_rows(geo, touching, summed=True)
        vertical = self.vertical_rows
        first = np.zeros((matrix.shape[0], 4))
        first[:, 2:] = batched_nnls(matrix[:, vertical, 2:], self.target[vertical])[0]
        active = self.loaded(geo, first)
        for _ in range(_MAX_CLAMP_PASSES):
            matrix, rows_of = self.point_rows(geo, active, summed=True), active
            kd, cost = batched_nnls(matrix, self.target)
            loaded = self.loaded(geo, kd)
            if all(np.array_equal(loaded[s], active[s]) for s in FOOT_SIDES):
                break
            active = loaded
        return matrix, kd, cost, rows_of

    @staticmethod
    def loaded(geo: dict, kd: np.ndarray) -> dict:
        """Touching points whose raw vertical force with kd's (K_y, D_y) is not negative
        (kd (…, 4) for a batch of geometries)."""
        k_y, d_y = kd[..., 2, None, None], kd[..., 3, None, None]
        return {
            s: geo[s]["touching"] & (k_y * geo[s]["ay"] + d_y * geo[s]["by"] >= 0.0)
            for s in FOOT_SIDES
        }

    def force_cost(self, geo: dict, force: np.ndarray) -> float:
        """The objective from per-point forces (n_rows, 8, 2) on the fit samples: the same rows
        as the linear system, for a law that is not linear in its constants (friction)."""
        s_grf, s_moment, s_root_force, s_root_moment = self.scales
        per_foot = {"right": force[:, :4], "left": force[:, 4:]}
        total = 0.0
        for side in FOOT_SIDES:
            f = per_foot[side].sum(axis=1)
            total += np.sum(((f - self.grf_target[side]) * s_grf) ** 2)
        if self.moment_weight > 0.0:
            for side, (mask, free, reference) in self.legs.items():
                f = per_foot[side]
                px, py = geo[side]["px"], geo[side]["py"]
                for joint in JOINTS:
                    o = self.joint_origin[side][joint]
                    lever_x, lever_y = px - o[:, :1], py - o[:, 1:]
                    contact_moment = (lever_x * f[..., 1] - lever_y * f[..., 0]).sum(1)
                    error = (free[joint] - contact_moment - reference[joint]) * mask
                    total += np.sum((error * s_moment) ** 2)
        if self.root_weight > 0.0:
            moment = np.zeros(force.shape[0])
            for side in FOOT_SIDES:
                f = per_foot[side]
                rx = geo[side]["px"] - self.root_origin[:, :1]
                ry = geo[side]["py"] - self.root_origin[:, 1:]
                moment += (rx * f[..., 1] - ry * f[..., 0]).sum(1)
            total += np.sum(((self.root_force_free - force.sum(axis=1)) * s_root_force) ** 2)
            total += np.sum(((self.root_moment_free - moment) * s_root_moment) ** 2)
        if self.cop_weight > 0.0:
            for side in FOOT_SIDES:
                f, c, keep = per_foot[side], self.cop_point[side], self.cop_rows[side]
                rx, ry = geo[side]["px"] - c[:, :1], geo[side]["py"] - c[:, 1:]
                moment = (rx * f[..., 1] - ry * f[..., 0]).sum(1)
                total += np.sum((moment[keep] * self.s_cop) ** 2)
        return float(total)


def _foot_points(motion: tuple, lx: np.ndarray, ly: np.ndarray) -> tuple:
    """A foot's points on its contact motion: the lever (dx, dy) from the SCS origin, the
    world (x, y), whether each touches the floor and its touchdown sample.

    Args:
        motion: A foot's contact motion in the layout of ``ContactFitProblem.contact``
            (…, n, 1) arrays.
        lx: The points' x in the foot SCS [m], (…, 1, P).
        ly: Their y [m], (…, 1, P).

    Returns:
        dx, dy, x, y [m], touching (y < 0) and the sample of the current contact interval's
        start (0 outside contact), each (…, n, P).
    """
    ox, oy, cos, sin = motion[:4]
    dx, dy = cos * lx - sin * ly, sin * lx + cos * ly
    x, y = ox + dx, oy + dy
    touching = y < 0.0
    starts = touching.copy()
    starts[..., 1:, :] &= ~touching[..., :-1, :]
    sample = np.arange(x.shape[-2])[:, None]
    # Within an interval the latest start so far is the interval's own touchdown.
    start = np.maximum.accumulate(np.where(starts, sample, 0), axis=-2)
    return dx, dy, x, y, touching, start


def _scaled_nnls(matrix: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, float]:
    """Non-negative least squares with the columns scaled to unit norm (K and D differ
    by orders of magnitude); returns the solution and the squared residual norm."""
    scale = np.linalg.norm(matrix, axis=0)
    scale[scale == 0.0] = 1.0
    solution, residual = nnls(matrix / scale, target)
    return solution / scale, float(residual**2)


def batched_nnls(matrix: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Non-negative least squares min ||A·θ − b||² over θ ≥ 0 for a batch of small problems
    (k ≤ 4 columns), by enumeration of the supports.

    The non-negative optimum is the unconstrained optimum of the problem restricted to its
    support, which is feasible; every other feasible restricted optimum costs at least as
    much. So the cheapest feasible restricted optimum over the 2ᵏ − 1 supports is the
    solution (unique when A has full column rank). Each restricted problem is solved by QR
    with the columns scaled to unit norm (K and D differ by orders of magnitude), its cost
    from its own residual; a support whose columns are dependent is skipped.

    Args:
        matrix: A, (C, m, k).
        target: b, (m,).

    Returns:
        θ (C, k) and the costs ||A·θ − b||² (C,).

    Examples:
        >>> a = np.array([[[1.0, 0.0], [0.0, 1.0]]])  # one candidate
        >>> theta, cost = batched_nnls(a, np.array([2.0, -1.0]))  # θ₁ ≥ 0 cannot follow −1
        >>> theta.tolist(), cost.tolist()
        ([[2.0, 0.0]], [1.0])
    """
    count, _, k = matrix.shape
    scale = np.linalg.norm(matrix, axis=1)
    scale[scale == 0.0] = 1.0
    scaled = matrix / scale[:, None, :]
    best = np.zeros((count, k))
    best_cost = np.full(count, float(target @ target))  # the empty support: θ = 0
    for size in range(1, k + 1):
        for support in itertools.combinations(range(k), size):
            columns = list(support)
            q, r = np.linalg.qr(scaled[:, :, columns])
            diagonal = np.abs(np.diagonal(r, axis1=1, axis2=2))
            # Dependent columns (relative 1e-10: far above rounding, far below any column the
            # data carry) make no restricted optimum of their own.
            independent = np.all(diagonal > 1e-10, axis=1)
            r = np.where(independent[:, None, None], r, np.eye(size))
            restricted = np.linalg.solve(r, (target @ q)[..., None])[..., 0]
            theta = np.zeros((count, k))
            theta[:, columns] = restricted
            residual = (scaled @ theta[..., None])[..., 0] - target
            cost = np.sum(residual**2, axis=1)
            better = independent & np.all(restricted >= 0.0, axis=1) & (cost < best_cost)
            best = np.where(better[:, None], theta, best)
            best_cost = np.where(better, cost, best_cost)
    return best / scale, best_cost


def nonnegative_costs(gram: np.ndarray, h: np.ndarray, b_sq: float) -> np.ndarray:
    """min ||Aθ − b||² over θ ≥ 0 from batched normal equations G = AᵀA (C, 4, 4), h = Aᵀb
    (C, 4) and ||b||².

    On its support S the non-negative optimum is the unconstrained optimum of the
    restricted problem, whose cost is ||b||² − h_Sᵀθ_S; the best feasible support wins
    (supports of 1 and 2 variables in closed form, 3 and 4 by a batched solve).

    Examples:
        >>> a = np.array([[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]])  # one candidate
        >>> b = np.array([2.0, -1.0])  # θ₁ ≥ 0 cannot follow the −1
        >>> nonnegative_costs(a.transpose(0, 2, 1) @ a, a.transpose(0, 2, 1) @ b, b @ b)
        array([1.])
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
