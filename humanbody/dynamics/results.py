"""What a forward simulation returns: sampled trajectories with their diagnostics.

[`SimulationResult`][humanbody.dynamics.results.SimulationResult] is one run of
[`simulate`][humanbody.dynamics.forward.simulate];
[`BatchResult`][humanbody.dynamics.results.BatchResult] is N runs of
[`simulate_batch`][humanbody.dynamics.batch.simulate_batch], each array with a leading rollout
axis. Both share their sampled fields (time, state, accelerations, torques, contact forces),
their checks (shapes agree, arrays read-only) and the per-foot sums of the contact forces.

Examples:
    >>> import numpy as np
    >>> zeros = np.zeros((3, 2))
    >>> result = SimulationResult(
    ...     time_s=np.arange(3) * 1e-3, q=zeros, v=zeros, a=zeros, tau=zeros,
    ...     contact_force_N=np.ones((3, 8, 2)), contact_sides=("right", "left"), steps=2,
    ...     wall_s=1e-5, integrator="rk4", dt_s=1e-3,
    ... )
    >>> result.foot_force_N("left")[0].tolist(), round(result.us_per_step, 3)
    ([4.0, 4.0], 5.0)
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .._validate import one_of
from ..exceptions import InputError

__all__ = ["BatchResult", "SimulationResult"]


@dataclass(frozen=True)
class _SampledRun:
    """The fields and checks a single and a batched simulation share.

    The sampled arrays have ``lead`` leading axes (none for one run, the rollout for a
    batch), then the sample axis, then their own.
    """

    time_s: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    contact_force_N: np.ndarray
    contact_sides: tuple[str, ...]
    steps: int
    wall_s: float
    dt_s: float

    def _check_sampled(self, lead: tuple[int, ...], nq: int, nv: int) -> None:
        """Refuse disagreeing shapes, then make every array read-only."""
        n = self.time_s.shape[0]
        force = self.contact_force_N
        shapes_ok = (
            self.time_s.ndim == 1
            and self.q.shape == (*lead, n, nq)
            and self.v.shape == (*lead, n, nv)
            and self.a.shape == (*lead, n, nv)
            and self.tau.shape == (*lead, n, nv)
            and force.ndim == len(lead) + 3
            and force.shape[: len(lead) + 1] == (*lead, n)
            and force.shape[-1] == 2
        )
        if not shapes_ok:
            extra = "".join(
                f", {f.name} {getattr(self, f.name).shape}"
                for f in fields(self)
                if f.name not in _SAMPLED and isinstance(getattr(self, f.name), np.ndarray)
            )
            raise InputError(
                f"{type(self).__name__} arrays disagree in shape: time_s {self.time_s.shape},"
                f" q {self.q.shape}, v {self.v.shape}, a {self.a.shape},"
                f" tau {self.tau.shape}, contact_force_N {force.shape}{extra}"
            )
        n_points = force.shape[-2]
        if self.contact_sides and n_points % len(self.contact_sides):
            raise InputError(
                f"{n_points} contact points cannot be split among sides {self.contact_sides}"
            )
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                value.setflags(write=False)

    @property
    def total_contact_force_N(self) -> np.ndarray:
        """Sum over all points of the world ground force [F_x, F_y] in [N], shape
        (..., n, 2)."""
        return self.contact_force_N.sum(axis=-2)

    def foot_force_N(self, side: str) -> np.ndarray:
        """Sum of one foot's point forces [F_x, F_y] in [N] (world), shape (..., n, 2)."""
        one_of("side", side, self.contact_sides)
        per_side = self.contact_force_N.shape[-2] // len(self.contact_sides)
        start = self.contact_sides.index(side) * per_side
        return self.contact_force_N[..., start : start + per_side, :].sum(axis=-2)


_SAMPLED = ("time_s", "q", "v", "a", "tau", "contact_force_N")


@dataclass(frozen=True)
class SimulationResult(_SampledRun):
    """A simulated trajectory, sampled every ``record_every`` steps, with diagnostics.

    Sample k holds the state at ``time_s[k]`` and what the dynamics gave there: ``a`` the
    acceleration, ``tau`` the joint torques (passive + actuation; 0 on the root), and the
    contact forces.

    Attributes:
        time_s: Sample times in [s], shape (n,).
        q: Configurations, shape (n, nq).
        v: Velocities, shape (n, nv) (Pinocchio's; planar root linear part in the pelvis
            frame).
        a: Accelerations, shape (n, nv).
        tau: Joint torques in [N·m], shape (n, nv).
        contact_force_N: World force [F_x, F_y] of the ground on each contact point in [N],
            shape (n, n_points, 2): the sides in ``contact_sides`` order (right then left),
            each heel → toe. Zeros without contact.
        contact_sides: Side names of the point groups, in order.
        steps: Number of integration steps taken.
        wall_s: Wall-clock time of the integration loop in [s].
        dt_s: Step size in [s].
        integrator: Name of the integrator.
    """

    integrator: str

    def __post_init__(self) -> None:
        self._check_sampled((), self.q.shape[-1], self.v.shape[-1])

    @property
    def us_per_step(self) -> float:
        """Mean wall-clock time per step in [µs]."""
        return 1e6 * self.wall_s / max(self.steps, 1)


@dataclass(frozen=True, kw_only=True)
class BatchResult(_SampledRun):
    """N simulated trajectories sampled every ``record_every`` steps, with diagnostics.

    Rollout i's sample k is what
    [`SimulationResult`][humanbody.dynamics.results.SimulationResult] holds at ``time_s[k]``;
    `rollout` returns it as one.

    Attributes:
        time_s: Sample times in [s], shape (n,) (n = 0 when nothing was recorded).
        q: Configurations, shape (N, n, nq).
        v: Velocities, shape (N, n, nv).
        a: Accelerations, shape (N, n, nv).
        tau: Joint torques (drives and ``torques``; 0 on the root) in [N·m], (N, n, nv).
        contact_force_N: World force [F_x, F_y] on each contact point in [N],
            shape (N, n, n_points, 2), points as in ``SimulationResult``.
        contact_sides: Side names of the point groups, in order.
        steps: Number of integration steps taken.
        wall_s: Wall-clock time of the integration loop in [s], all rollouts.
        dt_s: Step size in [s].
        q_final: Configuration after the last step, shape (N, nq).
        v_final: Velocity after the last step, shape (N, nv).
        num_threads: Threads of ``pin.abaInParallel``.
    """

    q_final: np.ndarray
    v_final: np.ndarray
    num_threads: int

    def __post_init__(self) -> None:
        if (
            self.q_final.ndim != 2
            or self.v_final.ndim != 2
            or (self.v_final.shape[0] != self.q_final.shape[0])
        ):
            raise InputError(
                f"BatchResult arrays disagree in shape: q_final {self.q_final.shape},"
                f" v_final {self.v_final.shape}"
            )
        self._check_sampled(self.q_final.shape[:1], self.q_final.shape[1], self.v_final.shape[1])

    @property
    def n_rollouts(self) -> int:
        """Number of rollouts N."""
        return self.q_final.shape[0]

    @property
    def us_per_state_step(self) -> float:
        """Mean wall-clock time per rollout and step in [µs]."""
        return 1e6 * self.wall_s / max(self.steps * self.n_rollouts, 1)

    def rollout(self, index: int) -> SimulationResult:
        """Rollout ``index`` as a [`SimulationResult`][humanbody.dynamics.results.SimulationResult]
        (wall time: the batch's / N)."""
        if isinstance(index, bool) or not isinstance(index, int | np.integer):
            raise InputError(f"index must be an integer, got {index!r}")
        if not -self.n_rollouts <= index < self.n_rollouts:
            raise InputError(f"index must be in [0, {self.n_rollouts}), got {index}")
        return SimulationResult(
            time_s=self.time_s.copy(),
            q=self.q[index].copy(),
            v=self.v[index].copy(),
            a=self.a[index].copy(),
            tau=self.tau[index].copy(),
            contact_force_N=self.contact_force_N[index].copy(),
            contact_sides=self.contact_sides,
            steps=self.steps,
            wall_s=self.wall_s / self.n_rollouts,
            integrator="semi-implicit-euler",
            dt_s=self.dt_s,
        )
