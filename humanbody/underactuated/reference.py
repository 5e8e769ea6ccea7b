"""What the underactuated model is compared with: the trial's state, its measured reactions and
reference moments at the samples of its trajectory.

Every function takes the [`Trial`][humanbody.trial.record.Trial] explicitly;
[`resolve_trial`][humanbody.underactuated.reference.resolve_trial] turns ``None`` into Winter's
stride ([`load_winter_trial`][humanbody.io.winter.load_winter_trial]), loaded only then.

Examples:
    >>> from humanbody.model.load import load_model
    >>> from humanbody.model.subjects import winter_subject
    >>> from humanbody.io.winter import winter_stride_trajectory
    >>> body = load_model(winter_subject())
    >>> stride = winter_stride_trajectory(body)
    >>> q, v = state_at_cycle(body, stride, 12.0)
    >>> q.shape, v.shape
    ((10,), (9,))
"""

from __future__ import annotations

import math

import numpy as np

from .._validate import float_in_range
from ..exceptions import InputError
from ..model.load import BodyModel
from ..trial.record import Trial
from ..trial.trajectory import Trajectory
from .config import SIDES

__all__ = [
    "compute_pelvis_pitch_rad",
    "resolve_trial",
    "state_at_cycle",
    "trial_moments_Nm",
    "trial_reactions_N",
    "trial_vertical_loads_N",
]


def compute_pelvis_pitch_rad(trajectory: Trajectory) -> np.ndarray:
    """The planar root's angle (trunk pitch, backward +) of each sample, unwrapped [rad], (n,)."""
    return np.unwrap(np.arctan2(trajectory.q[:, 3], trajectory.q[:, 2]))


def state_at_cycle(
    body: BodyModel, trajectory: Trajectory, cycle_pct: float
) -> tuple[np.ndarray, np.ndarray]:
    """The reference state (q, v) at a percentage of the cycle, linearly interpolated.

    The planar root's angle is interpolated as an angle (cos, sin rebuilt).

    Args:
        body: The planar model of the trajectory.
        trajectory: The reference motion.
        cycle_pct: Where [%], inside the trajectory's cycle range.

    Returns:
        q (nq,) and v (nv,).
    """
    pct = np.asarray(trajectory.cycle_pct, dtype=float)
    at = float_in_range("cycle_pct", cycle_pct, float(pct[0]), float(pct[-1]), "%")
    if body.base != "planar" or trajectory.q.shape[1] != body.model.nq:
        raise InputError("state_at_cycle needs the planar model of the trajectory")
    q = np.array([np.interp(at, pct, column) for column in trajectory.q.T])
    angle = float(np.interp(at, pct, compute_pelvis_pitch_rad(trajectory)))
    q[2], q[3] = math.cos(angle), math.sin(angle)
    v = np.array([np.interp(at, pct, column) for column in trajectory.v.T])
    return q, v


def resolve_trial(body: BodyModel, trial: object) -> Trial:
    """The trial to compare with: the one given, else Winter's stride (loaded now).

    Raises:
        InputError: ``trial`` is neither a `Trial` nor ``None``.
    """
    if trial is None:
        from ..io.winter import load_winter_trial

        return load_winter_trial(body)
    if not isinstance(trial, Trial):
        raise InputError(f"trial must be a humanbody Trial or None, got {type(trial).__name__}")
    return trial


def _on_samples(trial: Trial, trajectory: Trajectory) -> bool:
    """Whether the trial's reactions and moments are sampled at the trajectory's samples."""
    return trial.n_samples == trajectory.n_samples and bool(
        np.allclose(trial.time_s, trajectory.time_s, rtol=0.0, atol=1e-9)
    )


def trial_reactions_N(trial: Trial, trajectory: Trajectory) -> dict[str, np.ndarray] | None:
    """The trial's measured ground reaction on each foot at the trajectory's samples [N],
    (n, 2) (x, y); ``None`` when the trajectory is sampled otherwise."""
    if not _on_samples(trial, trajectory):
        return None
    return {side: np.asarray(trial.reactions[side].force_in_world_N[:, :2]) for side in SIDES}


def trial_moments_Nm(trial: Trial, trajectory: Trajectory) -> dict[str, np.ndarray] | None:
    """The trial's reference moment on each joint of the model at the trajectory's samples
    [N·m]; ``None`` without reference moments or when the trajectory is sampled otherwise."""
    moments = trial.reference_moments_Nm
    if not moments or not _on_samples(trial, trajectory):
        return None
    return {name: np.asarray(values) for name, values in moments.items()}


def trial_vertical_loads_N(trial: Trial) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The trial's cycle % and each foot's measured vertical force there [N]."""
    pct = np.asarray(trial.trajectory.cycle_pct, dtype=float)
    loads = {
        side: np.array(trial.reactions[side].force_in_world_N[:, 1], dtype=float) for side in SIDES
    }
    return pct, loads
