"""The motion a replay shows: configurations over time and, optionally, each foot's reaction.

[`ReplayTrajectory`][humanbody.replay.trajectory.ReplayTrajectory] is what every drawing
function of the replay takes; any object with ``time_s`` and ``q`` (a
[`Trajectory`][humanbody.trial.trajectory.Trajectory], a
[`SimulationResult`][humanbody.dynamics.results.SimulationResult]) is read into one. The
functions of [`sources`][humanbody.replay.sources] build one with ground reactions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._validate import finite_array, readonly_array
from ..exceptions import InputError
from ..model.load import BodyModel

__all__ = ["ReplayTrajectory"]


@dataclass(frozen=True)
class ReplayTrajectory:
    """A motion to replay, validated (the arrays are read-only copies).

    Attributes:
        time_s: Sample times [s], shape (n,), strictly increasing.
        q: Configurations, shape (n, nq), time-major.
        contact_force_N: Optional ground reaction force on each foot in the world frame
            [N], shape (n, 2, 3), feet ordered right, left.
        cop_m: Optional point of application of each foot's force (centre of pressure) in
            the world frame [m], shape (n, 2, 3); required with ``contact_force_N``.

    Examples:
        >>> import numpy as np
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> body = load_model(winter_subject())
        >>> still = ReplayTrajectory(np.array([0.0, 0.5]), np.tile(body.neutral(), (2, 1)))
        >>> still.duration_s, still.has_forces
        (0.5, False)
    """

    time_s: np.ndarray
    q: np.ndarray
    contact_force_N: np.ndarray | None = None
    cop_m: np.ndarray | None = None

    def __post_init__(self) -> None:
        time_s = finite_array("time_s", self.time_s, (None,))
        if time_s.size < 1:
            raise InputError("time_s must hold at least one sample")
        if np.any(np.diff(time_s) <= 0.0):
            raise InputError("time_s must be strictly increasing")
        q = finite_array("q", self.q, (time_s.size, None))
        force, cop = self.contact_force_N, self.cop_m
        if (force is None) != (cop is None):
            raise InputError("contact_force_N and cop_m must be given together (or neither)")
        if force is not None:
            force = finite_array("contact_force_N", force, (time_s.size, 2, 3))
            cop = finite_array("cop_m", cop, (time_s.size, 2, 3))
        for name, value in (
            ("time_s", time_s),
            ("q", q),
            ("contact_force_N", force),
            ("cop_m", cop),
        ):
            object.__setattr__(self, name, None if value is None else readonly_array(value))

    @classmethod
    def from_trajectory(cls, trajectory: object) -> ReplayTrajectory:
        """Read ``time_s``, ``q`` and the optional ``contact_force_N``, ``cop_m`` of any
        object that has them (a [`ReplayTrajectory`][humanbody.replay.trajectory.ReplayTrajectory]
        is returned as it is).

        Raises:
            InputError: ``time_s`` or ``q`` is missing or invalid.
        """
        if isinstance(trajectory, ReplayTrajectory):
            return trajectory
        missing = [n for n in ("time_s", "q") if not hasattr(trajectory, n)]
        if missing:
            raise InputError(
                f"trajectory must have time_s (n,) and q (n, nq) arrays; "
                f"{type(trajectory).__name__} lacks {', '.join(missing)}"
            )
        return cls(
            np.asarray(trajectory.time_s),  # type: ignore[attr-defined]
            np.asarray(trajectory.q),  # type: ignore[attr-defined]
            getattr(trajectory, "contact_force_N", None),
            getattr(trajectory, "cop_m", None),
        )

    @classmethod
    def for_model(cls, body_model: BodyModel, trajectory: object) -> ReplayTrajectory:
        """[`from_trajectory`][humanbody.replay.trajectory.ReplayTrajectory.from_trajectory],
        checked against a model: ``nq`` columns and a unit-norm root rotation at every
        sample (cos/sin of a planar root or a quaternion off the unit circle would shear the
        drawing).

        Raises:
            InputError: ``body_model`` is not a `BodyModel`, or ``q`` does not fit it.
        """
        if not isinstance(body_model, BodyModel):
            raise InputError(
                "body_model must be a humanbody.model.load.BodyModel,"
                f" got {type(body_model).__name__}"
            )
        traj = cls.from_trajectory(trajectory)
        nq = body_model.model.nq
        if traj.q.shape[1] != nq:
            raise InputError(
                f"q must have nq = {nq} columns for this model, got {traj.q.shape[1]}"
            )
        for i in range(traj.q.shape[0]):
            if not pin.isNormalized(body_model.model, traj.q[i], 1e-6):
                raise InputError(
                    f"q[{i}] is not a valid configuration: its root rotation (cos, sin or"
                    " quaternion) must have unit norm"
                )
        return traj

    @property
    def has_forces(self) -> bool:
        """Whether ground reaction forces are given."""
        return self.contact_force_N is not None

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample [s]."""
        return float(self.time_s[-1] - self.time_s[0])

    def starting_at(self, start_s: float) -> ReplayTrajectory:
        """The samples from the first at or after ``start_s`` [s] (1 ns of slack for times
        computed as k / rate)."""
        first = int(np.searchsorted(self.time_s, start_s - 1e-9))
        return ReplayTrajectory(
            self.time_s[first:],
            self.q[first:],
            None if not self.has_forces else self.contact_force_N[first:],
            None if not self.has_forces else self.cop_m[first:],
        )
