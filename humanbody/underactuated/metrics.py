"""How well a simulation of the underactuated model tracks its reference: angle, velocity and
torque errors per joint, the trunk, and whether the body stays upright.

The errors are RMSE and Pearson r ([`rmse`][humanbody.compare.rmse],
[`pearson_r`][humanbody.compare.pearson_r]) over the reference's samples inside the interval,
the simulation read there by linear interpolation between its steps. Torques are compared with
the trial's reference moments (Winter's A.5 for his stride) when it has them on the same
samples.

The largest joint-velocity excursion from the reference
([`compute_velocity_excess`][humanbody.underactuated.metrics.compute_velocity_excess]):
``<role>_velocity_excess_max_rad_s`` per joint and ``velocity_excess_max_rad_s`` over all
joints, the largest |θ̇_sim − θ̇_ref| at the simulation's own steps (every step, not only the
samples: a spike between two samples counts), the reference linearly interpolated between its
samples; ``velocity_excess_pct`` is the cycle % where the largest one sits.

The simulated ground reaction is compared with the trial's measured one
([`compute_grf_agreement`][humanbody.underactuated.metrics.compute_grf_agreement]):
``grf_vertical_r``, ``grf_vertical_rmse_bw``, ``grf_horizontal_r``, ``grf_horizontal_rmse_bw``
over the samples of the interval where the compared foot is measured loaded (the longest such
run): the stance foot in single support, the right foot over its stance in the whole stride.
For the whole stride the vertical peaks too
([`compute_vertical_peaks`][humanbody.underactuated.metrics.compute_vertical_peaks]):
``grf_vertical_peak_bw`` (the simulated right foot's highest vertical force over the stride,
read at every step), ``grf_vertical_first_peak_bw`` and ``grf_vertical_second_peak_bw`` (the
highest in the first and second half of the measured stance, ``None`` where it sits at the
half's edge: no hump), each with its measured counterpart ``..._measured_bw``.

Examples:
    >>> t = np.linspace(0.0, 1.0, 51)
    >>> measured = np.stack([np.sin(2 * np.pi * t), 1 + np.sin(np.pi * t)], axis=1)
    >>> agreement = compute_grf_agreement(2.0 * measured, measured, body_weight_N=1.0)
    >>> round(agreement["grf_vertical_r"], 6), round(agreement["grf_horizontal_r"], 6)
    (1.0, 1.0)
"""

from __future__ import annotations

import math

import numpy as np

from .._validate import finite_array, positive_float
from ..compare import pearson_r, rmse
from ..contact.params import ContactParams
from ..dynamics.forward import SimulationResult
from ..exceptions import InputError
from ..model.load import GRAVITY_M_S2, BodyModel
from ..trial.record import Trial
from ..trial.trajectory import Trajectory
from .config import UnderactuatedConfig
from .reference import resolve_trial, trial_moments_Nm, trial_reactions_N
from .shooting import ShootingProblem

__all__ = [
    "GRF_KEYS",
    "UPRIGHT_PELVIS_HEIGHT_M",
    "compute_grf_agreement",
    "compute_problem_metrics",
    "compute_tracking_metrics",
    "compute_velocity_excess",
    "compute_vertical_peaks",
]

GRF_KEYS = (
    "grf_vertical_r",
    "grf_vertical_rmse_bw",
    "grf_horizontal_r",
    "grf_horizontal_rmse_bw",
)
"""The keys of [`compute_grf_agreement`][humanbody.underactuated.metrics.compute_grf_agreement],
in order."""

UPRIGHT_PELVIS_HEIGHT_M = 0.7
"""The pelvis origin (lumbar joint centre) counts as upright while it stays this far above the
ground [m]: 80 % of its lowest height in Winter's walk (0.89 m above the floor)."""


def compute_tracking_metrics(
    body: BodyModel,
    trajectory: Trajectory,
    simulation: SimulationResult,
    config: UnderactuatedConfig,
    contact: ContactParams,
    trial: Trial | None = None,
) -> dict[str, float | bool | int]:
    """Angle, velocity and torque errors of a simulation against the reference motion and the
    trial's reference moments, over the trajectory's samples inside the interval (the keys of
    [`UnderactuatedResult.metrics`][humanbody.underactuated.result.UnderactuatedResult]).

    Args:
        body: The planar model.
        trajectory: The reference motion.
        simulation: A simulation of ``config`` recorded at every step (time 0 at
            ``config.start_pct``).
        config: Its configuration.
        contact: Its contact (the ground height of ``upright``).
        trial: The trial whose reference moments the torques are compared with (when it is
            sampled as the trajectory); default Winter's stride.

    Returns:
        The metrics.
    """
    trial = resolve_trial(body, trial)
    problem = ShootingProblem(
        body,
        trajectory,
        config,
        contact,
        trial,
        dt_s=simulation.dt_s,
        integrator=simulation.integrator,
    )
    return compute_problem_metrics(problem, simulation)


def compute_problem_metrics(
    problem: ShootingProblem, simulation: SimulationResult
) -> dict[str, float | bool | int]:
    """The tracking metrics (those of ``compute_tracking_metrics``) of a simulation of a
    problem's whole interval.

    Raises:
        InputError: The simulation does not record every step of the interval.
    """
    sim = simulation
    if sim.time_s.shape[0] != problem.steps + 1:
        raise InputError("the simulation must record every step (record_every=1)")
    q = problem.at_samples(sim.q)
    v = problem.at_samples(sim.v)
    tau = problem.at_samples(sim.tau)
    metrics: dict[str, float | bool | int] = {}
    moments = trial_moments_Nm(problem.trial, problem.trajectory)
    mass = problem.body.body_mass_kg
    for k, role in enumerate(problem.roles):
        angle, rate = q[:, problem.iq[k]], v[:, problem.iv[k]]
        metrics[f"{role}_angle_rmse_deg"] = math.degrees(rmse(angle, problem.target_q[:, k]))
        metrics[f"{role}_angle_r"] = pearson_r(angle, problem.target_q[:, k])
        metrics[f"{role}_velocity_rmse_rad_s"] = rmse(rate, problem.target_v[:, k])
        metrics[f"{role}_velocity_r"] = pearson_r(rate, problem.target_v[:, k])
        if moments is not None and problem.joint_names[role] in moments:
            ref = moments[problem.joint_names[role]][problem.samples]
            metrics[f"{role}_torque_rmse_Nm_per_kg"] = rmse(tau[:, problem.iv[k]], ref) / mass
            metrics[f"{role}_torque_r"] = pearson_r(tau[:, problem.iv[k]], ref)
    pitch = np.arctan2(q[:, 3], q[:, 2])
    metrics["trunk_angle_rmse_deg"] = math.degrees(rmse(pitch, problem.target_pitch))
    metrics["trunk_angle_r"] = pearson_r(pitch, problem.target_pitch)
    metrics["trunk_velocity_rmse_rad_s"] = rmse(v[:, 2], problem.target_rate)
    final = math.atan2(sim.q[-1, 3], sim.q[-1, 2])
    metrics["trunk_end_error_deg"] = math.degrees(final - problem.pitch_table(problem.duration_s))
    height = float(np.min(sim.q[:, 1]) - problem.contact.ground_height_m)
    metrics["pelvis_min_height_m"] = height
    metrics["upright"] = bool(height >= UPRIGHT_PELVIS_HEIGHT_M)
    metrics.update(_excess_metrics(problem, sim))
    metrics.update(_grf_metrics(problem, sim))
    metrics["steps"] = int(sim.steps)
    metrics["wall_s"] = float(sim.wall_s)
    return metrics


def compute_velocity_excess(
    simulated_time_s: np.ndarray,
    simulated_rad_s: np.ndarray,
    reference_time_s: np.ndarray,
    reference_rad_s: np.ndarray,
) -> tuple[float, float]:
    """The largest |simulated − reference| angular velocity at the simulation's own times,
    the reference linearly interpolated between its samples.

    Args:
        simulated_time_s: The simulation's step times [s], (m,); beyond the reference's
            span (a last step that overshoots its end) the reference's end value holds.
        simulated_rad_s: A joint's simulated angular velocity there [rad/s], (m,).
        reference_time_s: The reference's sample times [s], (n,), increasing.
        reference_rad_s: The reference angular velocity [rad/s], (n,).

    Returns:
        (the largest excess [rad/s], the simulated time where it sits [s]).

    Raises:
        InputError: Mismatched shapes or non-finite values.

    Examples:
        >>> t = np.linspace(0.0, 1.0, 11)
        >>> steps = np.linspace(0.0, 1.0, 1001)
        >>> spike = 2.0 * steps + np.where(np.abs(steps - 0.123) < 1e-9, 3.0, 0.0)
        >>> excess, at = compute_velocity_excess(steps, spike, t, 2.0 * t)
        >>> round(excess, 6), round(at, 3)
        (3.0, 0.123)
    """
    t_sim = finite_array("simulated_time_s", simulated_time_s, (None,))
    w_sim = finite_array("simulated_rad_s", simulated_rad_s, t_sim.shape)
    t_ref = finite_array("reference_time_s", reference_time_s, (None,))
    w_ref = finite_array("reference_rad_s", reference_rad_s, t_ref.shape)
    excess = np.abs(w_sim - np.interp(t_sim, t_ref, w_ref))
    k = int(np.argmax(excess))
    return float(excess[k]), float(t_sim[k])


def _excess_metrics(problem: ShootingProblem, sim: SimulationResult) -> dict[str, float]:
    """The velocity excess of every joint role and the largest (the module docstring's
    keys)."""
    trajectory = problem.trajectory
    time_s = np.asarray(trajectory.time_s, dtype=float) - problem.t0_s
    out: dict[str, float] = {}
    worst, worst_t = -1.0, 0.0
    for k, role in enumerate(problem.roles):
        excess, at_s = compute_velocity_excess(
            sim.time_s, sim.v[:, problem.iv[k]], time_s, trajectory.v[:, problem.iv[k]]
        )
        out[f"{role}_velocity_excess_max_rad_s"] = excess
        if excess > worst:
            worst, worst_t = excess, at_s
    out["velocity_excess_max_rad_s"] = worst
    out["velocity_excess_pct"] = problem.config.start_pct + worst_t * problem.pct_per_s
    return out


def compute_grf_agreement(
    simulated_in_world_N: np.ndarray, measured_in_world_N: np.ndarray, body_weight_N: float
) -> dict[str, float]:
    """Pearson r and RMSE of a simulated ground reaction against the measured one, on the same
    samples (the keys of [`GRF_KEYS`][humanbody.underactuated.metrics.GRF_KEYS]).

    Args:
        simulated_in_world_N: Simulated force of the ground on the foot, world (x, y) [N],
            (n, 2).
        measured_in_world_N: Measured force on the same samples [N], (n, 2).
        body_weight_N: Body weight m·g [N]: the RMSE's unit.

    Returns:
        ``grf_vertical_r``, ``grf_vertical_rmse_bw`` (in body weights), ``grf_horizontal_r``,
        ``grf_horizontal_rmse_bw``.

    Examples:
        >>> measured = np.array([[0.0, 1.0], [-1.0, 3.0], [1.0, 2.0]])
        >>> out = compute_grf_agreement(measured + [0.0, 0.5], measured, body_weight_N=2.0)
        >>> out["grf_vertical_r"], out["grf_vertical_rmse_bw"], out["grf_horizontal_rmse_bw"]
        (1.0, 0.25, 0.0)
    """
    simulated = finite_array("simulated_in_world_N", simulated_in_world_N, (None, 2))
    measured = finite_array("measured_in_world_N", measured_in_world_N, simulated.shape)
    weight = positive_float("body_weight_N", body_weight_N, "N")
    return {
        "grf_vertical_r": pearson_r(simulated[:, 1], measured[:, 1]),
        "grf_vertical_rmse_bw": rmse(simulated[:, 1], measured[:, 1]) / weight,
        "grf_horizontal_r": pearson_r(simulated[:, 0], measured[:, 0]),
        "grf_horizontal_rmse_bw": rmse(simulated[:, 0], measured[:, 0]) / weight,
    }


def _stance_run(vertical_N: np.ndarray) -> np.ndarray:
    """The longest run of consecutive samples with a positive force, as a mask (n,)."""
    loaded = np.concatenate([[False], vertical_N > 0.0, [False]])
    edges = np.flatnonzero(np.diff(loaded.astype(int)))
    starts, ends = edges[::2], edges[1::2]
    mask = np.zeros(vertical_N.shape[0], dtype=bool)
    if starts.size:
        k = int(np.argmax(ends - starts))
        mask[starts[k] : ends[k]] = True
    return mask


def _hump(time_s: np.ndarray, force_N: np.ndarray, start_s: float, end_s: float):
    """The highest force inside [start, end] [N], or ``None`` when it sits at an edge of the
    window (the curve rises or falls through it: no hump)."""
    inside = np.flatnonzero((time_s >= start_s) & (time_s <= end_s))
    if inside.size < 3:
        return None
    k = int(np.argmax(force_N[inside]))
    if k in (0, inside.size - 1):
        return None
    return float(force_N[inside[k]])


def compute_vertical_peaks(
    simulated_time_s: np.ndarray,
    simulated_vertical_N: np.ndarray,
    measured_time_s: np.ndarray,
    measured_vertical_N: np.ndarray,
    body_weight_N: float,
) -> dict[str, float | None]:
    """The vertical force's peaks over one foot's stance, simulated and measured, in body
    weights.

    The stance is the longest run of samples where the measured force is positive; its halves
    in time hold the double hump's first (loading) and second (push-off) peaks. A half's peak
    is ``None`` when its highest value sits at the half's edge.

    Args:
        simulated_time_s: Times of the simulated force [s], (m,) (every step, say).
        simulated_vertical_N: Simulated vertical force on the foot [N], (m,).
        measured_time_s: Times of the measured force [s], (n,), on the same clock.
        measured_vertical_N: Measured vertical force [N], (n,).
        body_weight_N: Body weight m·g [N].

    Returns:
        ``grf_vertical_peak_bw`` (simulated, the whole simulation: a spike anywhere counts),
        ``grf_vertical_peak_measured_bw`` (the measured stance's), ``grf_vertical_first_peak_bw``,
        ``grf_vertical_first_peak_measured_bw``, ``grf_vertical_second_peak_bw``,
        ``grf_vertical_second_peak_measured_bw``.

    Examples:
        >>> t = np.linspace(0.0, 1.0, 101)
        >>> hump = np.sin(np.pi * t) + 0.3 * np.sin(3 * np.pi * t)
        >>> peaks = compute_vertical_peaks(t, 1.1 * hump, t, hump, body_weight_N=1.0)
        >>> first = peaks["grf_vertical_first_peak_bw"]
        >>> round(first / peaks["grf_vertical_first_peak_measured_bw"], 6)
        1.1
    """
    t_sim = finite_array("simulated_time_s", simulated_time_s, (None,))
    f_sim = finite_array("simulated_vertical_N", simulated_vertical_N, t_sim.shape)
    t_ref = finite_array("measured_time_s", measured_time_s, (None,))
    f_ref = finite_array("measured_vertical_N", measured_vertical_N, t_ref.shape)
    weight = positive_float("body_weight_N", body_weight_N, "N")
    loaded = np.flatnonzero(_stance_run(f_ref))
    if loaded.size < 3:
        raise InputError("measured_vertical_N must be positive on >= 3 samples (a stance)")
    start, end = float(t_ref[loaded[0]]), float(t_ref[loaded[-1]])
    middle = 0.5 * (start + end)
    out: dict[str, float | None] = {
        "grf_vertical_peak_bw": float(np.max(f_sim)) / weight,
        "grf_vertical_peak_measured_bw": float(np.max(f_ref[loaded])) / weight,
    }
    for name, (lo, hi) in (("first", (start, middle)), ("second", (middle, end))):
        for suffix, (t, f) in (("", (t_sim, f_sim)), ("_measured", (t_ref, f_ref))):
            peak = _hump(t, f, lo, hi)
            out[f"grf_vertical_{name}_peak{suffix}_bw"] = None if peak is None else peak / weight
    return out


def _grf_metrics(problem: ShootingProblem, sim: SimulationResult) -> dict[str, float | None]:
    """The simulated reaction against the measured one (the module docstring's keys); none
    when the trial is sampled otherwise than the trajectory."""
    reactions = trial_reactions_N(problem.trial, problem.trajectory)
    if reactions is None:
        return {}
    config = problem.config
    side = "right" if config.is_stride else config.stance_side
    if side not in sim.contact_sides:
        return {}
    measured = reactions[side][problem.samples]
    simulated = problem.at_samples(sim.foot_force_N(side))
    loaded = _stance_run(measured[:, 1])
    if loaded.sum() < 3:
        return {}
    weight = problem.body.body_mass_kg * GRAVITY_M_S2
    out: dict[str, float | None] = dict(
        compute_grf_agreement(simulated[loaded], measured[loaded], weight)
    )
    if config.is_stride:
        time_s = np.asarray(problem.trajectory.time_s, dtype=float)[problem.samples]
        out.update(
            compute_vertical_peaks(
                sim.time_s + problem.t0_s,
                sim.foot_force_N(side)[:, 1],
                time_s,
                measured[:, 1],
                weight,
            )
        )
    return out
