"""The shooting problem of the underactuated model: parameters → rollout → residuals.

A [`ShootingProblem`][humanbody.underactuated.shooting.ShootingProblem] holds one configuration
on one reference motion: the initial state, the contact body, the targets at the reference's
samples inside the interval, and the layout of the parameter vector (step levels, then each
spring's k, d, θ₀, with bounds and a scale). Its residuals are

    r = [θ − θ_ref, w_t·(φ − φ_ref), w_v·(θ̇ − θ̇_ref), w_v·w_t·(φ̇ − φ̇_ref), w_h·(y − y_ref),
         w_g·(F − F_ref)/(m·g)]

over the joint angles θ, the trunk pitch φ, (optionally) the pelvis height y and
(optionally) the ground reaction F (world x and y, the total on the feet with contact points,
against the trial's measured one on the same feet, in body weights m·g), with the
weights of [`ResidualWeights`][humanbody.underactuated.shooting.ResidualWeights]. The fit
([`fit_underactuated`][humanbody.underactuated.fit.fit_underactuated]) minimises them; the
metrics ([`compute_tracking_metrics`][humanbody.underactuated.metrics.compute_tracking_metrics])
read the same samples.

Examples:
    >>> from humanbody.model.load import load_model
    >>> from humanbody.model.subjects import winter_subject
    >>> from humanbody.io.winter import winter_stride_trajectory
    >>> from humanbody.io.winter import load_winter_trial
    >>> from humanbody.underactuated import UnderactuatedConfig, nominal_contact
    >>> body = load_model(winter_subject())
    >>> stride = winter_stride_trajectory(body)
    >>> trial = load_winter_trial(body)
    >>> contact = nominal_contact(body, stride, trial=trial)
    >>> problem = ShootingProblem(body, stride, UnderactuatedConfig(), contact, trial)
    >>> problem.steps, problem.samples.size, len(problem.slots)
    (938, 26, 38)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from .._validate import nonnegative_float, one_of, positive_float
from ..contact.params import ContactParams
from ..dynamics.batch import compute_batch_dynamics, simulate_batch
from ..dynamics.forward import INTEGRATORS, PassiveJoint, SimulationResult, simulate
from ..dynamics.sensitivity import compute_acceleration_derivatives, simulate_sensitivity
from ..exceptions import InputError, SimulationError
from ..model.load import GRAVITY_M_S2, BodyModel
from ..trial.record import Trial
from ..trial.trajectory import Trajectory
from .config import (
    DEFAULT_DT_S,
    PassiveElastic,
    StepActuated,
    UnderactuatedConfig,
    UnderactuatedParams,
)
from .contact import build_contact_body, sole_offsets_array
from .drives import (
    UniformTable,
    build_batch_torques,
    build_joint_drives,
    build_torque_derivatives,
    trunk_pd_hips,
)
from .reference import (
    compute_pelvis_pitch_rad,
    state_at_cycle,
    trial_reactions_N,
    trial_vertical_loads_N,
)

__all__ = ["FAILED_RESIDUAL", "PARAMETER_SCALE", "ResidualWeights", "ShootingProblem"]

PARAMETER_SCALE = MappingProxyType(
    {"level": 10.0, "stiffness": 100.0, "damping": 1.0, "rest": 0.1}
)
"""One unit of the search variable per kind of parameter, in its own unit (N·m, N·m/rad,
N·m·s/rad, rad)."""
_NEWTON_ITERATIONS = 30
_MAX_START_SHIFT_RAD = math.radians(30.0)
_MAX_START_DROP_M = 0.03
FAILED_RESIDUAL = 10.0
"""Every residual of a diverged rollout [rad]: larger than any tracking error that matters."""


@dataclass(frozen=True)
class ResidualWeights:
    """Weights of the residuals after the joint angles (which weigh 1).

    Attributes:
        velocity_weight_s: Of the angular velocities [s] (0.05 makes 1 rad/s weigh as
            0.05 rad), >= 0.
        trunk_weight: Of the trunk pitch and its rate, >= 0.
        height_weight_per_m: Of the pelvis height [rad/m] (1 makes 1 cm weigh as 0.01 rad);
            0 leaves it out.
        grf_weight_per_bw: Of the ground reaction [rad per body weight] (0.1 makes 0.1 BW
            weigh as 0.01 rad): the simulated total force on the feet with contact points
            against the trial's measured force on the same feet, x and y; 0 leaves it out.
        dense_velocity_weight_s: Of the joint angular velocities at every integration step
            [s], each step's residual further scaled by √(h/Δt) (h the step, Δt the
            reference's mean sample spacing) so that a smooth error weighs as it would on the
            samples: what sees a spike between two samples; 0 leaves it out.
        grf_horizontal_share: The reaction's horizontal component's weight relative to the
            vertical one's, >= 0.

    Examples:
        >>> ResidualWeights(height_weight_per_m=3.0).trunk_weight
        2.0
        >>> ResidualWeights().grf_weight_per_bw, ResidualWeights().dense_velocity_weight_s
        (1.5, 0.1)
    """

    velocity_weight_s: float = 0.05
    trunk_weight: float = 2.0
    height_weight_per_m: float = 0.0
    grf_weight_per_bw: float = 1.5
    dense_velocity_weight_s: float = 0.1
    grf_horizontal_share: float = 1.0

    def __post_init__(self) -> None:
        for name, unit in (
            ("velocity_weight_s", "s"),
            ("trunk_weight", ""),
            ("height_weight_per_m", "rad/m"),
            ("grf_weight_per_bw", "rad/BW"),
            ("dense_velocity_weight_s", "s"),
            ("grf_horizontal_share", ""),
        ):
            object.__setattr__(self, name, nonnegative_float(name, getattr(self, name), unit))


def _check_inputs(body, trajectory, config, contact) -> None:
    if not isinstance(body, BodyModel):
        raise InputError(f"body must be a humanbody BodyModel, got {type(body).__name__}")
    if body.base != "planar":
        raise InputError(f"body.base must be 'planar', got {body.base!r}")
    if not isinstance(trajectory, Trajectory):
        raise InputError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
    if trajectory.q.shape[1] != body.model.nq:
        raise InputError("trajectory does not belong to this body (q has the wrong width)")
    if not isinstance(config, UnderactuatedConfig):
        raise InputError(f"config must be an UnderactuatedConfig, got {type(config).__name__}")
    if not isinstance(contact, ContactParams):
        raise InputError(f"contact must be a ContactParams, got {type(contact).__name__}")


class ShootingProblem:
    """The rollout and the residuals of one configuration on one reference motion.

    Built once per fit; its state is read-only but for ``last_divergence``, and a process
    pool shares it by fork.

    Args:
        body: The planar model.
        trajectory: The reference motion (its ``cycle_pct`` places the interval).
        config: The configuration.
        contact: The contact constants.
        trial: The trial of ``trajectory`` (its measured vertical reactions gate a stride's
            trunk PD; the metrics read its reference moments).
        sole_offsets_m: Sole point offsets [m]
            ([`build_contact_body`][humanbody.underactuated.contact.build_contact_body]).
        dt_s: Integration step [s].
        integrator: ``"semi-implicit-euler"`` or ``"rk4"``.
        weights: The residual weights.
        consistent_start: Start each rollout from a consistent initial state
            ([`initial_state`][humanbody.underactuated.shooting.ShootingProblem.initial_state]):
            the root's height moved so that the initial vertical contact force is the
            measured one, and the stance ankle's angle so that its initial acceleration is
            the reference's; it does nothing on a stride config.

    Attributes:
        sim_body: The body with the contact points of ``config.contact_sides``.
        sole_offsets_m: The sole offsets [m], (4, 2).
        t0_s: The trajectory's time at ``config.start_pct`` [s].
        duration_s: The interval's duration [s].
        steps: Integration steps over the interval.
        q0: The reference configuration at ``start_pct``, (nq,) (a rollout's start but for
            the consistent start's ankle angle).
        v0: The initial velocity, (nv,).
        samples: The trajectory's samples inside the interval, (m,).
        roles: The configuration's roles in order.
        joint_names: Role → the model's joint.
        slots: The parameter vector's entries, ``(role, kind, index)`` with kind
            ``"level"``, ``"stiffness"``, ``"damping"`` or ``"rest"``.
        lower: Lower bounds of the parameters (physical units), (p,).
        upper: Upper bounds, (p,).
        scale: Physical value of one unit of the search variable, (p,).
        switch_times: Actuated role → its level start times [s].
        last_divergence: The message of the last rollout that diverged, or ``None``.
    """

    def __init__(
        self,
        body: BodyModel,
        trajectory: Trajectory,
        config: UnderactuatedConfig,
        contact: ContactParams,
        trial: Trial,
        *,
        sole_offsets_m: np.ndarray | None = None,
        dt_s: float = DEFAULT_DT_S,
        integrator: str = "semi-implicit-euler",
        weights: ResidualWeights | None = None,
        consistent_start: bool = False,
    ):
        _check_inputs(body, trajectory, config, contact)
        if not isinstance(consistent_start, bool):
            raise InputError(f"consistent_start must be a bool, got {consistent_start!r}")
        self.dt_s = positive_float("dt_s", dt_s, "s")
        self.integrator = one_of("integrator", integrator, INTEGRATORS)
        self.weights = weights if weights is not None else ResidualWeights()
        if not isinstance(self.weights, ResidualWeights):
            raise InputError(f"weights must be ResidualWeights, got {type(weights).__name__}")
        self.body, self.config, self.contact = body, config, contact
        self.trajectory, self.trial = trajectory, trial
        self.sole_offsets_m = sole_offsets_array(sole_offsets_m)
        self.sim_body = build_contact_body(body, config.contact_sides, self.sole_offsets_m)
        self.last_divergence: str | None = None
        self._place_interval()
        self._set_targets()
        self._layout()
        self.start_roles = tuple(
            role
            for role in self.roles
            if consistent_start
            and not config.is_stride
            and role == "stance_ankle"
            and isinstance(config.joints[role], PassiveElastic)
        )
        self.start_q = self._loaded_start() if self.start_roles else self.q0
        pct = np.asarray(trajectory.cycle_pct, dtype=float)
        self.start_acceleration = np.array(
            [
                np.interp(config.start_pct, pct, trajectory.a[:, self.iv[self.roles.index(r)]])
                for r in self.start_roles
            ]
        )

    # --- set-up --------------------------------------------------------------------------

    def _place_interval(self) -> None:
        """The interval in time and steps, the samples inside it and where each falls
        between two steps."""
        config, trajectory, dt_s = self.config, self.trajectory, self.dt_s
        pct = np.asarray(trajectory.cycle_pct, dtype=float)
        if config.start_pct < pct[0] or config.end_pct > pct[-1]:
            raise InputError(
                f"the interval {config.start_pct:g}–{config.end_pct:g} % is outside the"
                f" trajectory's {pct[0]:g}–{pct[-1]:g} %"
            )
        time_s = np.asarray(trajectory.time_s, dtype=float)
        self.t0_s = float(np.interp(config.start_pct, pct, time_s))
        self.duration_s = float(np.interp(config.end_pct, pct, time_s)) - self.t0_s
        self.steps = max(1, math.ceil(self.duration_s / dt_s - 1e-9))
        self.q0, self.v0 = state_at_cycle(self.body, trajectory, config.start_pct)
        self.pct_per_s = (pct[-1] - pct[0]) / (time_s[-1] - time_s[0])
        tol = 1e-9
        self.samples = np.flatnonzero(
            (pct >= config.start_pct - tol) & (pct <= config.end_pct + tol)
        )
        if self.samples.size < 3:
            raise InputError(
                f"the interval {config.start_pct:g}–{config.end_pct:g} % holds"
                f" {self.samples.size} samples of the trajectory; it needs >= 3"
            )
        sample_t = time_s[self.samples] - self.t0_s
        u = np.clip(sample_t / dt_s, 0.0, self.steps)
        self.index = np.minimum(np.floor(u).astype(int), self.steps - 1)
        self.frac = (u - self.index)[:, None]
        # The dense velocity term's scale √(h/Δt) over the samples' mean spacing.
        self.dense_scale = math.sqrt(dt_s * (self.samples.size - 1) / float(np.ptp(sample_t)))

    def _set_targets(self) -> None:
        """The reference at the samples and the trunk PD's reference over time."""
        body, trajectory, config = self.body, self.trajectory, self.config
        self.roles = config.roles
        self.joint_names = {role: config.joint_name(role) for role in self.roles}
        self.iq = [body.q_index(self.joint_names[r]) for r in self.roles]
        self.iv = [body.v_index(self.joint_names[r]) for r in self.roles]
        pitch = compute_pelvis_pitch_rad(trajectory)
        traj_t = np.asarray(trajectory.time_s, dtype=float) - self.t0_s
        self.target_q = trajectory.q[self.samples][:, self.iq]
        self.target_v = trajectory.v[self.samples][:, self.iv]
        self.target_pitch = pitch[self.samples]
        self.target_rate = trajectory.v[self.samples, 2]
        self.target_height = trajectory.q[self.samples, 1]
        step_t = np.arange(self.steps + 1) * self.dt_s
        self.target_v_steps = np.column_stack(
            [np.interp(step_t, traj_t, trajectory.v[:, i]) for i in self.iv]
        )
        self.body_weight_N = body.body_mass_kg * GRAVITY_M_S2
        reactions = trial_reactions_N(self.trial, trajectory)
        self.target_force_N = (
            None
            if reactions is None
            else sum(reactions[side][self.samples] for side in config.contact_sides)
        )
        self.grf_in_residual = bool(self.weights.grf_weight_per_bw) and (
            self.target_force_N is not None
        )
        self.pitch_table = UniformTable(traj_t, pitch)
        self.rate_table = UniformTable(traj_t, trajectory.v[:, 2])
        self.gates = self._stance_gates(traj_t)
        self.pd_hips = trunk_pd_hips(config.trunk_pd, self.gates)

    def _stance_gates(self, traj_t: np.ndarray) -> dict[str, UniformTable]:
        """For the stride PD on the stance hip: the share of each hip, from the trial's
        measured vertical reactions (Winter's: the right foot, left = half a stride later),
        0…1."""
        pd = self.config.trunk_pd
        if pd is None or pd.role != "stance":
            return {}
        pct, loads = trial_vertical_loads_N(self.trial)
        right = np.clip(loads["right"], 0.0, None)
        left = np.clip(loads["left"], 0.0, None)
        total = np.maximum(right + left, 1e-9)
        own = np.interp(self.trajectory.cycle_pct, pct, right / total)
        return {
            "right_hip": UniformTable(traj_t, own),
            "left_hip": UniformTable(traj_t, 1.0 - own),
        }

    def _layout(self) -> None:
        """Slots of the parameter vector: (role, kind, index) with bounds and scale."""
        slots, lower, upper, scale = [], [], [], []
        self.switch_times = {}
        for role in self.roles:
            spec = self.config.joints[role]
            spring = spec.spring if isinstance(spec, StepActuated) else spec
            if isinstance(spec, StepActuated):
                n = spec.n_levels
                self.switch_times[role] = tuple(np.linspace(0.0, self.duration_s, n + 1)[:-1])
                for i in range(n):
                    slots.append((role, "level", i))
                    lower.append(-spec.max_torque_Nm)
                    upper.append(spec.max_torque_Nm)
                    scale.append(PARAMETER_SCALE["level"])
            if spring is None:
                continue
            # Explicit damping is stable for h·d/I < 2: keep a factor 2 below.
            max_damping = self.joint_inertia_kg_m2(role) / self.dt_s
            for kind, lo, hi in (
                ("stiffness", 0.0, spring.max_stiffness_Nm_per_rad),
                ("damping", 0.0, max_damping),
                ("rest", -math.radians(90.0), math.radians(90.0)),
            ):
                slots.append((role, kind, 0))
                lower.append(lo)
                upper.append(hi)
                scale.append(PARAMETER_SCALE[kind])
        self.slots = slots
        self.lower, self.upper = np.array(lower), np.array(upper)
        self.scale = np.array(scale)
        self.passive_roles = tuple(dict.fromkeys(r for r, k, _ in slots if k != "level"))

    def joint_inertia_kg_m2(self, role: str) -> float:
        """Inertia about the joint axis (Z) of the segment a role's joint moves [kg·m²]."""
        model = self.body.model
        inertia = model.inertias[self.body.joint_id(self.joint_names[role])]
        lever = inertia.lever
        return float(inertia.inertia[2, 2] + inertia.mass * (lever[0] ** 2 + lever[1] ** 2))

    # --- parameters <-> vector -----------------------------------------------------------

    def params_from(self, x_phys: np.ndarray) -> UnderactuatedParams:
        """The parameters of a vector in physical units (the slots' order)."""
        levels: dict[str, list[float]] = {}
        passive: dict[str, dict[str, float]] = {}
        for (role, kind, _), value in zip(self.slots, x_phys.tolist(), strict=True):
            if kind == "level":
                levels.setdefault(role, []).append(value)
            else:
                passive.setdefault(role, {})[kind] = value
        return UnderactuatedParams(
            switch_times_s={r: self.switch_times[r] for r in levels},
            levels_Nm={r: tuple(v) for r, v in levels.items()},
            passive={
                r: PassiveJoint(max(p["stiffness"], 0.0), max(p["damping"], 0.0), p["rest"])
                for r, p in passive.items()
            },
        )

    def vector_from(self, params: UnderactuatedParams) -> np.ndarray:
        """The vector in physical units of parameters (the inverse of ``params_from``)."""
        x = []
        for role, kind, i in self.slots:
            if kind == "level":
                x.append(params.levels_Nm[role][i])
            else:
                spring = params.passive[role]
                x.append(
                    {
                        "stiffness": spring.stiffness_Nm_per_rad,
                        "damping": spring.damping_Nms_per_rad,
                        "rest": spring.rest_angle_rad,
                    }[kind]
                )
        return np.array(x, dtype=float)

    def check_params(self, params: UnderactuatedParams) -> None:
        """Raise `InputError` unless ``params`` has this configuration's levels and springs."""
        if not isinstance(params, UnderactuatedParams):
            raise InputError(f"params must be UnderactuatedParams, got {type(params).__name__}")
        want_levels = {r: len(t) for r, t in self.switch_times.items()}
        have_levels = {r: len(v) for r, v in params.levels_Nm.items()}
        want_passive = set(self.passive_roles)
        if have_levels != want_levels or set(params.passive) != want_passive:
            raise InputError(
                f"params do not fit the config: it needs levels {want_levels} and passive"
                f" joints {sorted(want_passive)}, got levels {have_levels} and passive"
                f" {sorted(params.passive)}"
            )

    # --- rollouts ------------------------------------------------------------------------

    def drives(self, params: UnderactuatedParams) -> dict:
        """The joint drives of ``params`` for [`simulate`][humanbody.dynamics.forward.simulate]."""
        return build_joint_drives(
            self.roles,
            self.joint_names,
            params,
            self.config.trunk_pd,
            self.pd_hips,
            self.pitch_table,
            self.rate_table,
            self.config.ramp_s,
        )

    def simulate(self, params: UnderactuatedParams, steps: int | None = None) -> SimulationResult:
        """Roll the model out over the interval, or over its first ``steps`` steps."""
        steps = self.steps if steps is None else steps
        return simulate(
            self.sim_body,
            self.initial_state(params)[0],
            self.v0,
            steps * self.dt_s,
            self.dt_s,
            contact=self.contact,
            drives=self.drives(params),
            integrator=self.integrator,
        )

    def _torque_derivatives(self, params: UnderactuatedParams, steps: int):
        return build_torque_derivatives(
            self.roles,
            self.iq,
            self.iv,
            self.sim_body.model.nv,
            params,
            self.slots,
            self.config.trunk_pd,
            self.pd_hips,
            self.pitch_table,
            self.rate_table,
            self.dt_s,
            steps,
            self.config.ramp_s,
        )

    def _loaded_start(self) -> np.ndarray:
        """q₀ with the root's height moved so that the contact's initial vertical force (its
        points touching down at the reference's q₀, v₀) is the trial's measured one at
        ``start_pct``, by bisection within ±3 cm; q₀ unchanged without a measured reaction.

        Raises:
            InputError: No height within ±3 cm gives the measured force.
        """
        reactions = trial_reactions_N(self.trial, self.trajectory)
        if reactions is None:
            return self.q0
        pct = np.asarray(self.trajectory.cycle_pct, dtype=float)
        measured = sum(
            float(np.interp(self.config.start_pct, pct, reactions[side][:, 1]))
            for side in self.config.contact_sides
        )

        def vertical_N(shift_m: float) -> float:
            q = self.q0.copy()
            q[1] += shift_m
            _, forces = compute_batch_dynamics(
                self.sim_body, q[None], self.v0[None], np.zeros((1, self.v0.size)), self.contact
            )
            return float(forces[0, :, 1].sum())

        low, high = -_MAX_START_DROP_M, _MAX_START_DROP_M  # more force below, less above
        if not vertical_N(low) >= measured >= vertical_N(high):
            raise InputError(
                f"consistent_start: no root height within ±{_MAX_START_DROP_M * 100:g} cm of"
                f" the reference's gives the measured {measured:.0f} N at the start: use"
                " consistent_start=False"
            )
        for _ in range(60):  # 6 cm / 2⁶⁰: below rounding
            middle = 0.5 * (low + high)
            if vertical_N(middle) >= measured:
                low = middle
            else:
                high = middle
        q = self.q0.copy()
        q[1] += 0.5 * (low + high)
        return q

    def initial_state(self, params: UnderactuatedParams) -> tuple[np.ndarray, np.ndarray | None]:
        """A rollout's initial configuration and its derivative with respect to the
        parameters.

        Without ``consistent_start``: the reference's q₀, and ``None`` (it does not move).
        With it: q₀ with the root's height of `_loaded_start` (parameter-free) and the
        stance ankle's angle θ moved by δ so that its initial acceleration a(δ) (the first
        step's: ABA with the drives of ``params`` and the contact of points touching down)
        equals the reference's, by Newton's method on a(δ) − a_ref (∂a/∂θ, the joint's
        stiffness from its spring, the contact and the body, is its slope); and dq₀/dx =
        −(∂a/∂θ)⁻¹·∂a/∂x by the implicit function theorem (x the physical parameters, the
        order of ``slots``). Otherwise the light foot starts far from its balance and spins
        there within a few steps.

        Returns:
            q₀ (nq,) and dδq₀/dx (nv, p) or ``None``.

        Raises:
            SimulationError: Newton's method does not converge (a contact switch in the
                way), or moves the joint by more than 30°.
        """
        if not self.start_roles:
            return self.start_q, None
        k = [self.roles.index(r) for r in self.start_roles]
        iq, iv = [self.iq[i] for i in k], [self.iv[i] for i in k]
        torques = self._torque_derivatives(params, 1)
        q = self.start_q.copy()
        for _ in range(_NEWTON_ITERATIONS):
            a, da_dq, _, da_dp = compute_acceleration_derivatives(
                self.sim_body, q, self.v0, self.contact, torques
            )
            slope = da_dq[np.ix_(iv, iv)]
            try:
                step = np.linalg.solve(slope, a[iv] - self.start_acceleration)
            except np.linalg.LinAlgError:
                break
            shift = np.abs(q[iq] - self.q0[iq]).max()
            if not np.all(np.isfinite(step)) or shift > _MAX_START_SHIFT_RAD:
                break
            q[iq] -= step
            if np.abs(step).max() <= 1e-12:
                dq0 = np.zeros((self.sim_body.model.nv, len(self.slots)))
                dq0[iv] = -np.linalg.solve(slope, da_dp[iv])
                return q, dq0
        raise SimulationError(
            f"no consistent start: the initial angles of {', '.join(self.start_roles)} found"
            f" no balance within {math.degrees(_MAX_START_SHIFT_RAD):g}° of the reference's"
            f" (last shifts {np.round(np.degrees(q[iq] - self.q0[iq]), 3).tolist()}°):"
            " use consistent_start=False"
        )

    def rows_within(self, steps: int | None) -> np.ndarray:
        """The samples a rollout of ``steps`` steps reaches (all for ``None``)."""
        if steps is None or steps >= self.steps:
            return np.arange(self.samples.size)
        return np.flatnonzero(self.index < steps)

    def at_samples(self, values: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Linear interpolation of per-step records at the trajectory's samples."""
        index, frac = self.index, self.frac
        if rows is not None:
            index, frac = index[rows], frac[rows]
        low, high = values[index], values[index + 1]
        return low + frac * (high - low)

    def residual_of(self, result: SimulationResult, steps: int | None = None) -> np.ndarray:
        """The residuals of a rollout (of ``steps`` steps, or the whole interval)."""
        return self._residual_from(result.q, result.v, steps, result.contact_force_N.sum(axis=-2))

    def _residual_from(
        self,
        q_steps: np.ndarray,
        v_steps: np.ndarray,
        steps: int | None,
        force_steps_N: np.ndarray | None = None,
    ) -> np.ndarray:
        """The residuals (module docstring) of per-step records: q, v and the ground's total
        world force on the contact points [N], (n, 2) (needed when ``grf_in_residual``)."""
        rows = self.rows_within(steps)
        q = self.at_samples(q_steps, rows)
        v = self.at_samples(v_steps, rows)
        pitch = np.arctan2(q[:, 3], q[:, 2])
        w = self.weights
        parts = [
            (q[:, self.iq] - self.target_q[rows]).ravel(),
            w.trunk_weight * (pitch - self.target_pitch[rows]),
            w.velocity_weight_s * (v[:, self.iv] - self.target_v[rows]).ravel(),
            w.velocity_weight_s * w.trunk_weight * (v[:, 2] - self.target_rate[rows]),
        ]
        if w.height_weight_per_m:
            parts.append(w.height_weight_per_m * (q[:, 1] - self.target_height[rows]))
        if self.grf_in_residual:
            force = self.at_samples(force_steps_N, rows)
            scale = self._grf_scale()
            parts.append((scale * (force - self.target_force_N[rows])).ravel())
        if w.dense_velocity_weight_s:
            last = self._last_step(steps) + 1
            scale = w.dense_velocity_weight_s * self.dense_scale
            error = v_steps[:last, self.iv] - self.target_v_steps[:last]
            parts.append(scale * error.ravel())
        return np.concatenate(parts)

    def _grf_scale(self) -> np.ndarray:
        """The reaction term's weight per component (x, y) [rad/N]."""
        w = self.weights
        return np.array([w.grf_horizontal_share, 1.0]) * w.grf_weight_per_bw / self.body_weight_N

    def _last_step(self, steps: int | None) -> int:
        return self.steps if steps is None else min(steps, self.steps)

    def n_residuals(self, steps: int | None = None) -> int:
        """The number of residuals of a rollout of ``steps`` steps."""
        per_sample = 2 * (len(self.roles) + 1) + (1 if self.weights.height_weight_per_m else 0)
        per_sample += 2 if self.grf_in_residual else 0
        dense = 0
        if self.weights.dense_velocity_weight_s:
            dense = (self._last_step(steps) + 1) * len(self.iv)
        return self.rows_within(steps).size * per_sample + dense

    def residual(self, x_scaled: np.ndarray, steps: int | None = None) -> np.ndarray:
        """The residuals of a scaled parameter vector; ``FAILED_RESIDUAL`` everywhere when the
        rollout diverges (its message kept in ``last_divergence``)."""
        params = self.params_from(np.asarray(x_scaled) * self.scale)
        try:
            return self.residual_of(self.simulate(params, steps), steps)
        except SimulationError as error:
            # Kept for the fit's own error: the simulation's message says which joint ran
            # away when, and which step size would do.
            self.last_divergence = str(error)
            return np.full(self.n_residuals(steps), FAILED_RESIDUAL)

    # --- batched rollouts ----------------------------------------------------------------

    def batch_supported(self) -> bool:
        """Whether `residuals_batch` applies: semi-implicit Euler on a body that
        [`compute_batch_dynamics`][humanbody.dynamics.batch.compute_batch_dynamics] accepts
        (a planar tree)."""
        return self.integrator == "semi-implicit-euler" and self._batch_body()

    def _batch_body(self) -> bool:
        """Whether the batch's kernels take this body and contact (a planar tree)."""
        try:
            compute_batch_dynamics(
                self.sim_body,
                self.q0[None],
                self.v0[None],
                np.zeros((1, self.sim_body.model.nv)),
                self.contact,
            )
        except InputError:
            return False
        return True

    def residuals_batch(
        self, x_scaled: Sequence[np.ndarray], steps: int | None = None, num_threads: int = 1
    ) -> list[np.ndarray]:
        """The residuals of N scaled parameter vectors from one
        [`simulate_batch`][humanbody.dynamics.batch.simulate_batch] call.

        Raises:
            SimulationError: A rollout diverged (the batch stops there).
        """
        params = [self.params_from(np.asarray(x) * self.scale) for x in x_scaled]
        steps = self.steps if steps is None else steps
        n = len(params)
        torques = build_batch_torques(
            self.roles,
            self.iq,
            self.iv,
            self.sim_body.model.nv,
            params,
            self.config.trunk_pd,
            self.pd_hips,
            self.pitch_table,
            self.rate_table,
            self.config.ramp_s,
        )
        result = simulate_batch(
            self.sim_body,
            np.stack([self.initial_state(p)[0] for p in params]),
            np.tile(self.v0, (n, 1)),
            steps * self.dt_s,
            self.dt_s,
            contact=self.contact,
            torques=torques,
            num_threads=num_threads,
        )
        forces = result.contact_force_N.sum(axis=-2)
        return [self._residual_from(result.q[i], result.v[i], steps, forces[i]) for i in range(n)]

    # --- exact Jacobians -----------------------------------------------------------------

    def exact_supported(self) -> bool:
        """Whether `residual_jacobian` applies: semi-implicit Euler or RK4 on a planar tree
        (the batch's bodies)."""
        return self._batch_body()

    def residual_jacobian(
        self, x_scaled: np.ndarray, steps: int | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The residuals of a scaled parameter vector and their exact Jacobian with respect to
        it, from one rollout with its forward sensitivity
        ([`simulate_sensitivity`][humanbody.dynamics.sensitivity.simulate_sensitivity]).

        A diverged rollout gives ``FAILED_RESIDUAL`` everywhere and a zero Jacobian (its
        message kept in ``last_divergence``), as the finite differences do.

        Returns:
            (residuals (m,), Jacobian (m, p) per unit of the scaled variables).
        """
        x_phys = np.asarray(x_scaled, dtype=float) * self.scale
        params = self.params_from(x_phys)
        steps = self.steps if steps is None else steps
        torques = self._torque_derivatives(params, steps)
        try:
            q0, dq0_dp = self.initial_state(params)
            run = simulate_sensitivity(
                self.sim_body, q0, self.v0, steps * self.dt_s, self.dt_s, self.contact,
                torques, self.integrator, dq0_dp,
            )  # fmt: skip
        except SimulationError as error:
            self.last_divergence = str(error)
            n = self.n_residuals(steps)
            return np.full(n, FAILED_RESIDUAL), np.zeros((n, len(self.slots)))
        residual = self._residual_from(run.q, run.v, steps, run.contact_force_N)
        return residual, self._residual_derivative(run, steps) * self.scale

    def _residual_derivative(self, run, steps: int | None) -> np.ndarray:
        """d(residuals)/d(physical parameters) of a sensitivity rollout, term by term as
        `_residual_from` computes the residuals (module docstring)."""
        rows = self.rows_within(steps)
        index, frac = self.index[rows], self.frac[rows][:, :, None]
        low, high = index, index + 1

        def interpolated(values):
            return values[low] + frac * (values[high] - values[low])

        dq, dv = interpolated(run.dq_dp), interpolated(run.dv_dp)
        # The pitch atan2(s, c) of the interpolated (cos, sin): a tangent δθ turns
        # (c, s) by (−s, c)·δθ.
        q_low, q_high = run.q[low], run.q[high]
        f = self.frac[rows]
        c = q_low[:, 2:3] + f * (q_high[:, 2:3] - q_low[:, 2:3])
        s = q_low[:, 3:4] + f * (q_high[:, 3:4] - q_low[:, 3:4])
        turn_low = (1.0 - f) * (c * q_low[:, 2:3] + s * q_low[:, 3:4])
        turn_high = f * (c * q_high[:, 2:3] + s * q_high[:, 3:4])
        d_pitch = (turn_low * run.dq_dp[low, 2] + turn_high * run.dq_dp[high, 2]) / (c * c + s * s)
        w = self.weights
        n_rows = rows.size
        parts = [
            dq[:, self.iv].reshape(n_rows * len(self.iv), -1),
            w.trunk_weight * d_pitch,
            w.velocity_weight_s * dv[:, self.iv].reshape(n_rows * len(self.iv), -1),
            w.velocity_weight_s * w.trunk_weight * dv[:, 2],
        ]
        if w.height_weight_per_m:
            # The root's height: world y of R·(δx, δy), R = [[c, −s], [s, c]] per step.
            def height(k):
                return run.q[k, 3:4] * run.dq_dp[k, 0] + run.q[k, 2:3] * run.dq_dp[k, 1]

            parts.append(w.height_weight_per_m * ((1.0 - f) * height(low) + f * height(high)))
        if self.grf_in_residual:
            scale = self._grf_scale()[:, None]
            parts.append((scale * interpolated(run.dforce_dp)).reshape(n_rows * 2, -1))
        if w.dense_velocity_weight_s:
            last = self._last_step(steps) + 1
            dense = run.dv_dp[:last][:, self.iv]
            scale = w.dense_velocity_weight_s * self.dense_scale
            parts.append(scale * dense.reshape(last * len(self.iv), -1))
        return np.concatenate(parts)
