"""The joint torques of the underactuated model: step levels, springs and the trunk PD.

One torque law, τ = spring(q, v) + step(t) + trunk PD(t, q, v)·gate(t), written in two forms
for the two integrators of a rollout: per joint, as the
[`JointDrive`][humanbody.dynamics.drives.JointDrive] mapping
[`simulate`][humanbody.dynamics.forward.simulate] takes
([`build_joint_drives`][humanbody.underactuated.drives.build_joint_drives]), and vectorised over
a batch of parameter sets for [`simulate_batch`][humanbody.dynamics.batch.simulate_batch]
([`build_batch_torques`][humanbody.underactuated.drives.build_batch_torques]), and with its
derivatives with respect to the state and the parameter vector for
[`simulate_sensitivity`][humanbody.dynamics.sensitivity.simulate_sensitivity]
([`build_torque_derivatives`][humanbody.underactuated.drives.build_torque_derivatives]).
``tests/test_underactuated.py`` checks that both give the same Jacobian.

The step levels switch either at once (``ramp_s = 0``, the paper's
[`StepTorque`][humanbody.dynamics.drives.StepTorque]) or along a linear ramp of ``ramp_s``
centred on each switch
([`RampedStepTorque`][humanbody.underactuated.drives.RampedStepTorque],
[`ramp_blend`][humanbody.underactuated.drives.ramp_blend]); the three forms read the same blend.

Examples:
    >>> table = UniformTable(np.array([0.0, 1.0]), np.array([0.0, 2.0]), step_s=0.25)
    >>> table(0.5), table(2.0)
    (1.0, 2.0)
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from .. import _jit
from .._validate import nonnegative_float
from ..dynamics.drives import StepTorque
from ..dynamics.forward import JointDrive
from ..exceptions import InputError
from .config import SIDES, TrunkPD, UnderactuatedParams

__all__ = [
    "RampedStepTorque",
    "TrunkTracking",
    "UniformTable",
    "build_batch_torques",
    "build_joint_drives",
    "build_torque_derivatives",
    "check_ramp",
    "ramp_blend",
    "ramp_blend_at",
    "trunk_pd_hips",
]


class UniformTable:
    """A signal sampled on a uniform time grid, read by linear interpolation (a hot loop:
    cheaper than ``np.interp`` on scalars), held at its ends.

    Args:
        time_s: Sample times [s], increasing, (n,).
        values: Values at those times, (n,).
        step_s: Grid step [s].
    """

    def __init__(self, time_s: np.ndarray, values: np.ndarray, step_s: float = 1e-3):
        grid = np.arange(time_s[0], time_s[-1] + step_s, step_s)
        self.t0, self.step = float(grid[0]), step_s
        self.values = np.interp(grid, time_s, values).tolist()
        self.last = len(self.values) - 2

    def __call__(self, t: float) -> float:
        u = (t - self.t0) / self.step
        i = min(max(int(u), 0), self.last)
        frac = min(max(u - i, 0.0), 1.0)
        return self.values[i] + frac * (self.values[i + 1] - self.values[i])

    def at(self, times_s: np.ndarray) -> np.ndarray:
        """The signal at many times [s], the same arithmetic as a call at each."""
        u = (np.asarray(times_s, dtype=float) - self.t0) / self.step
        i = np.clip(np.trunc(u).astype(int), 0, self.last)
        frac = np.clip(u - i, 0.0, 1.0)
        values = np.asarray(self.values)
        return values[i] + frac * (values[i + 1] - values[i])


def check_ramp(ramp_s: object, times_s: Sequence[float], role: str = "") -> float:
    """Return ``ramp_s`` as a float if the ramps around the switches ``times_s`` fit between
    them (0 <= ramp_s <= the shortest interval between two switches), else raise
    `InputError` naming the field, the value and the bound.

    Args:
        ramp_s: Ramp duration [s].
        times_s: The switching times [s], increasing.
        role: The joint, for the message.

    Examples:
        >>> check_ramp(0.02, (0.0, 0.05, 0.1))
        0.02
    """
    ramp = nonnegative_float("ramp_s", ramp_s, "s")
    gaps = np.diff(np.asarray(times_s, dtype=float))
    if gaps.size and ramp > gaps.min():
        where = f" of {role}" if role else ""
        raise InputError(
            f"ramp_s must be <= the shortest interval between the level switches{where}"
            f" ({gaps.min():g} s), got {ramp:g} s"
        )
    return ramp


def ramp_blend(times_s: Sequence[float], ramp_s: float, t_s: float) -> tuple[int, float]:
    """The level blend of a ramped step torque at t: τ = (1 − w)·L[i] + w·L[i + 1] for w > 0,
    L[i] for w = 0, no torque for i = −1 (before the first switch).

    Each change L[j − 1] → L[j] at a switch t_j (j >= 1) is a linear ramp over
    [t_j − ramp_s/2, t_j + ramp_s/2], w = ½ + (t − t_j)/ramp_s: half the change at the switch
    itself; the first level starts at once (no ramp from zero). The ramps must not overlap
    ([`check_ramp`][humanbody.underactuated.drives.check_ramp]); ``ramp_s = 0`` is the step
    of [`StepTorque`][humanbody.dynamics.drives.StepTorque].

    Args:
        times_s: The switching times [s], increasing.
        ramp_s: Ramp duration [s], >= 0.
        t_s: Time [s].

    Returns:
        (i, w): the lower level's index (−1: none yet) and the weight of the next one.

    Examples:
        >>> ramp_blend((0.0, 0.1), 0.02, 0.1)
        (0, 0.5)
        >>> i, w = ramp_blend((0.0, 0.1), 0.02, 0.105)
        >>> i, round(w, 3)
        (0, 0.75)
        >>> ramp_blend((0.0, 0.1), 0.02, 0.2), ramp_blend((0.0, 0.1), 0.0, 0.1)
        ((1, 0.0), (1, 0.0))
    """
    i = bisect.bisect_right(times_s, t_s) - 1
    if ramp_s > 0.0 and i >= 0:
        half = 0.5 * ramp_s
        if i >= 1 and t_s - times_s[i] < half:
            return i - 1, 0.5 + (t_s - times_s[i]) / ramp_s
        if i + 1 < len(times_s) and times_s[i + 1] - t_s < half:
            return i, 0.5 + (t_s - times_s[i + 1]) / ramp_s
    return i, 0.0


def ramp_blend_at(
    times_s: Sequence[float], ramp_s: float, t_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """[`ramp_blend`][humanbody.underactuated.drives.ramp_blend] at many times, the same
    arithmetic element by element.

    Args:
        times_s: The switching times [s], increasing.
        ramp_s: Ramp duration [s], >= 0.
        t_s: Times [s], (m,).

    Returns:
        (i (m,) int, w (m,)).

    Examples:
        >>> i, w = ramp_blend_at((0.0, 0.1), 0.02, np.array([0.095, 0.1, 0.2]))
        >>> i.tolist(), w.round(3).tolist()
        ([0, 0, 1], [0.25, 0.5, 0.0])
    """
    switch = np.asarray(times_s, dtype=float)
    t = np.asarray(t_s, dtype=float)
    i = np.searchsorted(switch, t, side="right") - 1
    w = np.zeros(t.shape)
    if ramp_s > 0.0:
        half = 0.5 * ramp_s
        at = switch[np.clip(i, 0, None)]
        after = (i >= 1) & (t - at < half)
        upper = switch[np.clip(i + 1, 0, switch.size - 1)]
        before = ~after & (i >= 0) & (i + 1 < switch.size) & (upper - t < half)
        w = np.where(after, 0.5 + (t - at) / ramp_s, w)
        w = np.where(before, 0.5 + (t - upper) / ramp_s, w)
        i = np.where(after, i - 1, i)
    return i, w


class RampedStepTorque:
    """A step torque whose level changes are linear ramps of ``ramp_s`` centred on the
    switches ([`ramp_blend`][humanbody.underactuated.drives.ramp_blend]), a joint actuation
    ``(t, q, v) -> τ`` for [`simulate`][humanbody.dynamics.forward.simulate].

    Args:
        times_s: Strictly increasing switching times [s].
        levels_Nm: The level from each switching time on [N·m], one per time.
        ramp_s: Ramp duration [s], 0 <= ramp_s <= the shortest interval.

    Examples:
        >>> drive = RampedStepTorque((0.0, 0.1), (10.0, -10.0), ramp_s=0.02)
        >>> [round(drive(t, None, None), 3) for t in (0.05, 0.095, 0.1, 0.11)]
        [10.0, 5.0, 0.0, -10.0]
    """

    def __init__(self, times_s: Sequence[float], levels_Nm: Sequence[float], ramp_s: float):
        step = StepTorque(tuple(times_s), tuple(levels_Nm))  # its validation, its messages
        self.times_s, self.levels_Nm = step.times_s, step.levels_Nm
        self.ramp_s = check_ramp(ramp_s, self.times_s)

    def __call__(self, t_s: float, q: np.ndarray, v: np.ndarray) -> float:
        i, w = ramp_blend(self.times_s, self.ramp_s, t_s)
        if i < 0:
            return 0.0
        if w > 0.0:
            return (1.0 - w) * self.levels_Nm[i] + w * self.levels_Nm[i + 1]
        return self.levels_Nm[i]


class TrunkTracking:
    """τ = step(t) − (−K_p·(φ − φ*(t)) − K_d·(φ̇ − φ̇*(t)))·gate(t) on a hip.

    Args:
        step: The hip's step torque ``(t, q, v) -> τ``, or ``None``.
        kp: K_p [N·m/rad].
        kd: K_d [N·m·s/rad].
        target: φ*(t) [rad].
        rate: φ̇*(t) [rad/s].
        gate: The hip's share of the PD (0…1) over time, or ``None`` for all of it.
    """

    def __init__(
        self,
        step: Callable[[float, np.ndarray, np.ndarray], float] | None,
        kp: float,
        kd: float,
        target: UniformTable,
        rate: UniformTable,
        gate: UniformTable | None = None,
    ):
        self.step, self.kp, self.kd = step, kp, kd
        self.target, self.rate, self.gate = target, rate, gate

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> float:
        pitch = math.atan2(q[3], q[2])
        pd = self.kp * (pitch - self.target(t)) + self.kd * (v[2] - self.rate(t))
        if self.gate is not None:
            pd *= self.gate(t)
        base = self.step(t, q, v) if self.step is not None else 0.0
        return base + pd


def trunk_pd_hips(
    trunk_pd: TrunkPD | None, gates: Mapping[str, UniformTable]
) -> dict[str, UniformTable | None]:
    """The roles that carry the trunk PD, each with its gate (``None``: ungated). A stride's
    ``"stance"`` PD is shared by both hips through their stance gates."""
    if trunk_pd is None:
        return {}
    if trunk_pd.role == "stance":
        return {f"{side}_hip": gates[f"{side}_hip"] for side in SIDES}
    return {trunk_pd.role: None}


def build_joint_drives(
    roles: Sequence[str],
    joint_names: Mapping[str, str],
    params: UnderactuatedParams,
    trunk_pd: TrunkPD | None,
    hips: Mapping[str, UniformTable | None],
    pitch: UniformTable,
    rate: UniformTable,
    ramp_s: float = 0.0,
) -> dict[str, JointDrive]:
    """The drives of one parameter set, by joint name, for
    [`simulate`][humanbody.dynamics.forward.simulate].

    Args:
        roles: The roles in order.
        joint_names: Role → the model's joint.
        params: The parameters.
        trunk_pd: The trunk PD, or ``None``.
        hips: [`trunk_pd_hips`][humanbody.underactuated.drives.trunk_pd_hips].
        pitch: The trunk's reference pitch over simulation time [rad].
        rate: Its rate [rad/s].
        ramp_s: Duration of the ramp between two levels [s]; 0: steps
            ([`StepTorque`][humanbody.dynamics.drives.StepTorque]).
    """
    drives = {}
    for role in roles:
        step = None
        if role in params.levels_Nm:
            times, levels = params.switch_times_s[role], params.levels_Nm[role]
            if check_ramp(ramp_s, times, role) > 0.0:
                step = RampedStepTorque(times, levels, ramp_s)
            else:
                step = StepTorque(times, levels)
        actuation = step
        if role in hips:
            actuation = TrunkTracking(
                step,
                trunk_pd.stiffness_Nm_per_rad,
                trunk_pd.damping_Nms_per_rad,
                pitch,
                rate,
                hips[role],
            )
        drives[joint_names[role]] = JointDrive(
            passive=params.passive.get(role), actuation=actuation
        )
    return drives


def build_batch_torques(
    roles: Sequence[str],
    iq: Sequence[int],
    iv: Sequence[int],
    nv: int,
    params: Sequence[UnderactuatedParams],
    trunk_pd: TrunkPD | None,
    hips: Mapping[str, UniformTable | None],
    pitch: UniformTable,
    rate: UniformTable,
    ramp_s: float = 0.0,
) -> Callable[[float, np.ndarray, np.ndarray], np.ndarray]:
    """The torques of [`build_joint_drives`][humanbody.underactuated.drives.build_joint_drives]
    for N parameter sets as one function ``(t, q (N, nq), v (N, nv)) -> (N, nv)``, term for
    term in ``simulate``'s order (spring, then the step level plus the gated trunk PD).

    Args:
        roles: The roles in order.
        iq: Each role's index in q.
        iv: Each role's index in v.
        nv: Size of v.
        params: The N parameter sets (the same layout).
        trunk_pd: The trunk PD, or ``None``.
        hips: [`trunk_pd_hips`][humanbody.underactuated.drives.trunk_pd_hips].
        pitch: The trunk's reference pitch over simulation time [rad].
        rate: Its rate [rad/s].
        ramp_s: Duration of the ramp between two levels [s]; 0: steps.
    """
    terms = []
    for k, role in enumerate(roles):
        levels = times = spring = None
        if role in params[0].levels_Nm:
            times = params[0].switch_times_s[role]
            levels = np.array([p.levels_Nm[role] for p in params])
            ramp_s = check_ramp(ramp_s, times, role)
        if role in params[0].passive:
            springs = [p.passive[role] for p in params]
            spring = (
                np.array([-s.stiffness_Nm_per_rad for s in springs]),
                np.array([s.damping_Nms_per_rad for s in springs]),
                np.array([s.rest_angle_rad for s in springs]),
            )
        terms.append((iq[k], iv[k], times, levels, spring, role in hips))
    n = len(params)
    kp = trunk_pd.stiffness_Nm_per_rad if trunk_pd is not None else 0.0
    kd = trunk_pd.damping_Nms_per_rad if trunk_pd is not None else 0.0
    gates = {iv[roles.index(r)]: g for r, g in hips.items() if r in roles}

    def torques(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        tau = np.zeros((n, nv))
        if gates:
            pitch_error = np.arctan2(q[:, 3], q[:, 2]) - pitch(t)
            rate_error = v[:, 2] - rate(t)
        for iq_k, iv_k, times, levels, spring, tracked in terms:
            actuation = None
            if levels is not None:
                i, w = ramp_blend(times, ramp_s, t)
                if i < 0:
                    actuation = 0.0
                elif w > 0.0:
                    actuation = (1.0 - w) * levels[:, i] + w * levels[:, i + 1]
                else:
                    actuation = levels[:, i]
            if tracked:
                feedback = kp * pitch_error + kd * rate_error
                if gates[iv_k] is not None:
                    feedback *= gates[iv_k](t)
                actuation = feedback if actuation is None else actuation + feedback
            if spring is not None:
                minus_k, damping, rest = spring
                tau[:, iv_k] = minus_k * (q[:, iq_k] - rest) - damping * v[:, iv_k]
            if actuation is not None:
                tau[:, iv_k] += actuation
        return tau

    return torques


def build_torque_derivatives(
    roles: Sequence[str],
    iq: Sequence[int],
    iv: Sequence[int],
    nv: int,
    params: UnderactuatedParams,
    slots: Sequence[tuple[str, str, int]],
    trunk_pd: TrunkPD | None,
    hips: Mapping[str, UniformTable | None],
    pitch: UniformTable,
    rate: UniformTable,
    dt_s: float,
    steps: int,
    ramp_s: float = 0.0,
) -> Callable[[float, np.ndarray, np.ndarray], tuple]:
    """The torques of [`build_joint_drives`][humanbody.underactuated.drives.build_joint_drives]
    with their derivatives at the steps t = k·dt_s of a rollout and halfway between them
    (RK4's middle stages), as one function
    ``(t, q, v) -> (τ, ∂τ/∂δq, ∂τ/∂v, ∂τ/∂x)``
    ([`TorqueDerivatives`][humanbody.dynamics.sensitivity.TorqueDerivatives]), x the
    parameter vector in physical units in the order of ``slots``.

    Per joint: a spring −k·(θ − θ₀) − d·θ̇ gives −k, −d and (−(θ − θ₀), −θ̇, k) in its k, d, θ₀
    slots; the step level in force at t gives 1 in its slot (on a ramp between L[i] and
    L[i + 1], (1 − w)·L[i] + w·L[i + 1] gives 1 − w and w in theirs); the trunk PD
    (K_p·(φ − φ*) + K_d·(φ̇ − φ̇*))·gate gives K_p·gate and K_d·gate in the root's rotation
    (tangent index 2: δφ is the root's δθ). The time tables (levels in force, φ*, φ̇*, the
    gates) are read once for the rollout's steps, the rest is one compiled call
    (`_drive_derivatives`). The returned arrays are rewritten by the next call.

    Args:
        roles: The roles in order.
        iq: Each role's index in q.
        iv: Each role's index in v (and in the tangent δq).
        nv: Size of v.
        params: The parameters.
        slots: The parameter vector's entries ``(role, kind, index)``.
        trunk_pd: The trunk PD, or ``None``.
        hips: [`trunk_pd_hips`][humanbody.underactuated.drives.trunk_pd_hips].
        pitch: The trunk's reference pitch over simulation time [rad].
        rate: Its rate [rad/s].
        dt_s: The rollout's step [s].
        steps: Its steps (times 0 … steps·dt_s).
        ramp_s: Duration of the ramp between two levels [s]; 0: steps.
    """
    column = {slot: j for j, slot in enumerate(slots)}
    # The steps k·h and the half steps k·h + h/2 (RK4's middle stages), as the loops add them.
    at_steps = np.arange(steps + 1) * dt_s
    times = np.empty(2 * steps + 1)
    times[0::2], times[1::2] = at_steps, at_steps[:-1] + 0.5 * dt_s
    springs, spring_columns = [], []
    level_iv, level_values, level_columns, level_index, level_weight = [], [], [], [], []
    for k, role in enumerate(roles):
        if role in params.passive:
            joint = params.passive[role]
            springs.append(
                (iq[k], iv[k], joint.stiffness_Nm_per_rad, joint.damping_Nms_per_rad,
                 joint.rest_angle_rad)
            )  # fmt: skip
            spring_columns.append(
                [column.get((role, kind, 0), -1) for kind in ("stiffness", "damping", "rest")]
            )
        if role in params.levels_Nm:
            levels = params.levels_Nm[role]
            level_iv.append(iv[k])
            level_values.append(levels)
            level_columns.append([column[(role, "level", i)] for i in range(len(levels))])
            switch = params.switch_times_s[role]
            index, weight = ramp_blend_at(switch, check_ramp(ramp_s, switch, role), times)
            level_index.append(index)
            level_weight.append(weight)
    tracked = [(iv[roles.index(r)], g) for r, g in hips.items() if r in roles]
    gates = np.ones((times.size, len(tracked)))
    for j, (_, gate) in enumerate(tracked):
        if gate is not None:
            gates[:, j] = gate.at(times)
    width = max((len(v) for v in level_values), default=1)
    values = np.zeros((len(level_values), width))
    columns = np.full((len(level_values), width), -1, dtype=np.int64)
    for j, (v, c) in enumerate(zip(level_values, level_columns, strict=True)):
        values[j, : len(v)], columns[j, : len(c)] = v, c
    tables = (
        np.array(springs, dtype=float).reshape(-1, 5),
        np.array(spring_columns, dtype=np.int64).reshape(-1, 3),
        np.array(level_iv, dtype=np.int64),
        values,
        columns,
        np.array(level_index, dtype=np.int64).reshape(len(level_iv), times.size).T.copy(),
        np.array(level_weight, dtype=float).reshape(len(level_iv), times.size).T.copy(),
        np.array([i for i, _ in tracked], dtype=np.int64),
        gates,
        pitch.at(times),
        rate.at(times),
        np.array(
            [trunk_pd.stiffness_Nm_per_rad, trunk_pd.damping_Nms_per_rad]
            if trunk_pd is not None
            else [0.0, 0.0]
        ),
    )
    tau, d_dq, d_dv = np.zeros(nv), np.zeros((nv, nv)), np.zeros((nv, nv))
    d_dp = np.zeros((nv, len(slots)))
    kernel = _jit.compile_kernel(_drive_derivatives, _DRIVE_SIGNATURE)

    def torques(t: float, q: np.ndarray, v: np.ndarray) -> tuple:
        k = round(2.0 * t / dt_s)
        if not (0 <= k <= 2 * steps and abs(0.5 * k * dt_s - t) <= 1e-9 * dt_s):
            raise InputError(
                f"t = {t!r} s is not a step or half-step time k·{dt_s:g}/2 s,"
                f" 0 <= k <= {2 * steps}"
            )
        kernel(k, q, v, *tables, tau, d_dq, d_dv, d_dp)
        return tau, d_dq, d_dv, d_dp

    return torques


def _drive_derivatives(k, q, v, springs, spring_columns, level_iv, level_values,
                       level_columns, level_index, level_weight, tracked_iv, gates, pitch,
                       rate, gains, tau, d_dq, d_dv, d_dp):  # fmt: skip
    """The torque law and its derivatives at time k·dt_s/2 (`build_torque_derivatives`).

    Args:
        k: The half step (2·step, +1 halfway to the next).
        q, v: (nq,), (nv,) the state.
        springs: (n_s, 5) each spring's (iq, iv, k, d, θ₀); spring_columns (n_s, 3) the
            parameter columns of its k, d, θ₀ (−1: not fitted).
        level_iv: (n_a,) the v index of each step-actuated joint; level_values,
            level_columns: (n_a, n_levels) its levels [N·m] and their columns;
            level_index: (2·steps + 1, n_a) the level in force at each half step (−1: none
            yet), or the lower one on a ramp; level_weight: (2·steps + 1, n_a) the next
            level's weight w there (0 off the ramps).
        tracked_iv: (n_t,) the hips of the trunk PD; gates: (2·steps + 1, n_t) their share.
        pitch, rate: (2·steps + 1,) φ* [rad], φ̇* [rad/s]; gains: (K_p, K_d).
        tau, d_dq, d_dv, d_dp: written: τ (nv,), ∂τ/∂δq, ∂τ/∂v (nv, nv), ∂τ/∂x (nv, p).
    """
    tau[:] = 0.0
    d_dq[:, :] = 0.0
    d_dv[:, :] = 0.0
    d_dp[:, :] = 0.0
    for j in range(springs.shape[0]):
        i_q, i_v = int(springs[j, 0]), int(springs[j, 1])
        stiffness, damping, rest = springs[j, 2], springs[j, 3], springs[j, 4]
        tau[i_v] = -stiffness * (q[i_q] - rest) - damping * v[i_v]
        d_dq[i_v, i_v], d_dv[i_v, i_v] = -stiffness, -damping
        ck, cd, cr = spring_columns[j, 0], spring_columns[j, 1], spring_columns[j, 2]
        if ck >= 0:
            d_dp[i_v, ck] = rest - q[i_q]
        if cd >= 0:
            d_dp[i_v, cd] = -v[i_v]
        if cr >= 0:
            d_dp[i_v, cr] = stiffness
    for j in range(level_iv.shape[0]):
        i = level_index[k, j]
        w = level_weight[k, j]
        if i >= 0 and w > 0.0:
            tau[level_iv[j]] += (1.0 - w) * level_values[j, i] + w * level_values[j, i + 1]
            d_dp[level_iv[j], level_columns[j, i]] = 1.0 - w
            d_dp[level_iv[j], level_columns[j, i + 1]] = w
        elif i >= 0:
            tau[level_iv[j]] += level_values[j, i]
            d_dp[level_iv[j], level_columns[j, i]] = 1.0
    if tracked_iv.shape[0]:
        pitch_error = math.atan2(q[3], q[2]) - pitch[k]
        rate_error = v[2] - rate[k]
        for j in range(tracked_iv.shape[0]):
            share = gates[k, j]
            tau[tracked_iv[j]] += (gains[0] * pitch_error + gains[1] * rate_error) * share
            d_dq[tracked_iv[j], 2] += gains[0] * share
            d_dv[tracked_iv[j], 2] += gains[1] * share


_A1, _A2, _I1, _I2 = _jit.ARRAY_1D, _jit.ARRAY_2D, _jit.INDICES, "int64[:, :]"
_DRIVE_SIGNATURE = _jit.signature(
    *("int64", _A1, _A1, _A2, _I2, _I1, _A2, _I2, _I2, _A2, _I1, _A2, _A1, _A1, _A1),
    *(_A1, _A2, _A2, _A2),
)
