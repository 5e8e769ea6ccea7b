"""How well a simulation of the underactuated model tracks its reference: angle, velocity and
torque errors per joint, the trunk, and whether the body stays upright.

The errors are RMSE and Pearson r ([`rmse`][humanbody.compare.rmse],
[`pearson_r`][humanbody.compare.pearson_r]) over the reference's samples inside the interval,
the simulation read there by linear interpolation between its steps. Torques are compared with
the trial's reference moments (Winter's A.5 for his stride) when it has them on the same
samples.
"""

from __future__ import annotations

import math

import numpy as np

from ..compare import pearson_r, rmse
from ..contact.params import ContactParams
from ..dynamics.forward import SimulationResult
from ..exceptions import InputError
from ..model.load import BodyModel
from ..trial.record import Trial
from ..trial.trajectory import Trajectory
from .config import UnderactuatedConfig
from .reference import resolve_trial, trial_moments_Nm
from .shooting import ShootingProblem

__all__ = ["UPRIGHT_PELVIS_HEIGHT_M", "compute_problem_metrics", "compute_tracking_metrics"]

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
    metrics["steps"] = int(sim.steps)
    metrics["wall_s"] = float(sim.wall_s)
    return metrics
