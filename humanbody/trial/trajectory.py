"""The motion of the whole sagittal model: time-major q, v, a over a trial's samples.

A [`Trajectory`][humanbody.trial.trajectory.Trajectory] is what every algorithm takes as the
motion (Pinocchio's names and conventions: the planar root's linear velocity in the pelvis
frame, [`planar_root_motion`][humanbody.trial.trajectory.planar_root_motion]).
[`resample_trajectory`][humanbody.trial.trajectory.resample_trajectory] puts one cycle on a
0–100 % grid. Loaders build trajectories: Winter's stride
([`winter_stride_trajectory`][humanbody.io.winter.winter_stride_trajectory]), landmarks
([`trajectory_from_landmarks`][humanbody.trial.landmarks.trajectory_from_landmarks]).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..exceptions import InputError
from .cycle import resample_cycle

__all__ = ["Trajectory", "planar_root_motion", "resample_trajectory"]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A motion of the model: time-major q, v, a.

    Examples:
        >>> import numpy as np
        >>> n = 5
        >>> motion = Trajectory(
        ...     np.linspace(0.0, 0.4, n), np.zeros((n, 10)), np.zeros((n, 9)),
        ...     np.zeros((n, 9)), np.linspace(0.0, 100.0, n),
        ... )
        >>> motion.n_samples
        5

    Attributes:
        time_s: Sample times [s], (n,).
        q: Configurations, (n, nq).
        v: Velocities, (n, nv) (planar base: pelvis-frame linear velocity).
        a: Accelerations, (n, nv).
        cycle_pct: Percent of the gait cycle of each sample, (n,).
        pitch_rad: Absolute pitch of each link in the world, by link name, each (n,).
        frame: The source's frame number of each sample (Winter's for his stride; ``None``
            for resampled cycles).
    """

    time_s: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    cycle_pct: np.ndarray
    pitch_rad: dict = field(default_factory=dict)
    frame: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = np.shape(self.time_s)[0]
        for name in ("q", "v", "a"):
            value = np.asarray(getattr(self, name))
            if value.ndim != 2 or value.shape[0] != n:
                raise InputError(f"{name} must have shape (n_samples={n}, ·), got {value.shape}")
            if not np.all(np.isfinite(value)):
                raise InputError(f"{name} must be finite")

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(np.shape(self.time_s)[0])


def planar_root_motion(
    pitch_rad: np.ndarray,
    origin_velocity_m_s: np.ndarray,
    origin_acceleration_m_s2: np.ndarray,
    angular_velocity_rad_s: np.ndarray,
    angular_acceleration_rad_s2: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The planar root joint's v and a, (n, 3) each, from the pelvis origin's world motion.

    Pinocchio's planar joint has its linear velocity in the pelvis frame: v = Rᵀ ṗ, and its
    acceleration a = Rᵀ (p̈ − ω S ṗ) (the time derivative of Rᵀ ṗ is Rᵀ p̈ − ω S Rᵀ ṗ, S the
    90° rotation), followed by ω and ω̇.
    """
    cos, sin = np.cos(pitch_rad), np.sin(pitch_rad)
    velocity, acceleration = origin_velocity_m_s, origin_acceleration_m_s2
    omega = angular_velocity_rad_s
    s_v = np.stack([-velocity[:, 1], velocity[:, 0]], 1)
    acc = acceleration - omega[:, None] * s_v
    v = np.stack(
        [
            cos * velocity[:, 0] + sin * velocity[:, 1],
            -sin * velocity[:, 0] + cos * velocity[:, 1],
            omega,
        ],
        axis=1,
    )
    a = np.stack(
        [
            cos * acc[:, 0] + sin * acc[:, 1],
            -sin * acc[:, 0] + cos * acc[:, 1],
            angular_acceleration_rad_s2,
        ],
        axis=1,
    )
    return v, a


def resample_trajectory(trajectory: Trajectory, n_points: int = 101) -> Trajectory:
    """The trajectory on a 0–100 % cycle grid (linear interpolation of q, v, a; the planar
    angle is interpolated as an angle and cos/sin rebuilt).

    Examples:
        >>> from humanbody.io.winter import winter_stride_trajectory
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> stride = winter_stride_trajectory(load_model(winter_subject()))
        >>> resample_trajectory(stride, 101).cycle_pct[:3].tolist()
        [0.0, 1.0, 2.0]
    """
    angle = np.arctan2(trajectory.q[:, 3], trajectory.q[:, 2])
    q = resample_cycle(trajectory.cycle_pct, trajectory.q, n_points)
    theta = resample_cycle(trajectory.cycle_pct, np.unwrap(angle), n_points)
    q[:, 2], q[:, 3] = np.cos(theta), np.sin(theta)
    pct = np.linspace(0.0, 100.0, n_points)
    duration = trajectory.time_s[-1] - trajectory.time_s[0]
    return Trajectory(
        time_s=pct / 100.0 * duration,
        q=q,
        v=resample_cycle(trajectory.cycle_pct, trajectory.v, n_points),
        a=resample_cycle(trajectory.cycle_pct, trajectory.a, n_points),
        cycle_pct=pct,
        pitch_rad={
            k: resample_cycle(trajectory.cycle_pct, p, n_points)
            for k, p in trajectory.pitch_rad.items()
        },
    )
