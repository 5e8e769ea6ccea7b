"""A recorded walking trial: the one type every algorithm takes, whatever the source.

A [`Trial`][humanbody.trial.record.Trial] holds the planar model's motion
([`Trajectory`][humanbody.trial.trajectory.Trajectory]: q, v, a with **both legs measured
independently**), the subject it was built for, per foot the measured ground reaction in the
world frame ([`FootReaction`][humanbody.trial.record.FootReaction]: force, centre of pressure,
free moment), the events of each foot ([`FootEvents`][humanbody.trial.foot_events.FootEvents],
heel strikes and toe-offs from that foot's vertical force) and, optionally, reference joint
moments to compare with (e.g. OpenSim's own inverse dynamics of the same trial).

Loaders build it: [`load_opensim_trial`][humanbody.io.opensim_trial.load_opensim_trial] from an
OpenSim inverse-dynamics setup, [`load_winter_trial`][humanbody.io.winter.load_winter_trial]
from Winter's (1990) Appendix A, [`Trial.from_arrays`][humanbody.trial.record.Trial.from_arrays]
from a user's own arrays. Nothing downstream knows which.

Phases (per side, from both feet's events): *stance* while the foot is loaded, *swing*
otherwise; *double support* while both feet are loaded, *single support* of a side while that
foot alone is loaded. A *cycle* of a side runs from one of its heel strikes to the next.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from .._validate import finite_array, one_of, readonly_array
from ..exceptions import DataError, InputError
from ..model.anthropometry import Subject
from .foot_events import (
    DEFAULT_EVENT_THRESHOLD_N,
    DEFAULT_MIN_PHASE_S,
    FootEvents,
    GaitCycle,
    detect_foot_events,
)
from .trajectory import Trajectory

__all__ = ["PHASES", "SIDES", "FootPose", "FootReaction", "Trial"]

SIDES = ("right", "left")
"""The feet, in the order every per-side mapping lists them."""
PHASES = ("stance", "swing", "double_support", "single_support")
"""The phases of [`Trial.phase_mask`][humanbody.trial.record.Trial.phase_mask]."""


@dataclass(frozen=True, eq=False)
class FootPose:
    """The measured foot's planar pose, to which a centre of pressure is relative.

    The planar model's foot is not exactly where the measured foot was (fixed segment
    lengths, the sagittal projection): the inverse dynamics places the centre of pressure
    at the same place relative to the model's foot as it was relative to this pose.

    Attributes:
        origin_in_world_m: World (x, y) of the foot SCS origin (ankle joint centre) [m],
            (n, 2).
        pitch_rad: The foot SCS's rotation about +Z [rad], (n,).
    """

    origin_in_world_m: np.ndarray
    pitch_rad: np.ndarray

    def __post_init__(self) -> None:
        origin = finite_array("origin_in_world_m", self.origin_in_world_m, (None, 2))
        n = origin.shape[0]
        object.__setattr__(self, "origin_in_world_m", readonly_array(origin))
        object.__setattr__(
            self, "pitch_rad", readonly_array(finite_array("pitch_rad", self.pitch_rad, (n,)))
        )


@dataclass(frozen=True, eq=False)
class FootReaction:
    """The measured ground reaction on one foot, world frame (X forward, Y up, Z right).

    Attributes:
        force_in_world_N: Force of the ground on the foot [N], (n, 3).
        cop_in_world_m: Centre of pressure [m], (n, 3); may be NaN where the foot is
            unloaded (vertical force ≤ 1 N), finite elsewhere.
        moment_in_world_Nm: Free moment at the centre of pressure [N·m], (n, 3) (a force
            plate's is about the vertical, Y; the sagittal analysis uses its Z part).
        measured_foot: The measured foot's pose the centre of pressure is relative to, or
            ``None`` to apply the reaction at the world centre of pressure as it is.
    """

    force_in_world_N: np.ndarray
    cop_in_world_m: np.ndarray
    moment_in_world_Nm: np.ndarray | None = None
    measured_foot: FootPose | None = None

    def __post_init__(self) -> None:
        force = finite_array("force_in_world_N", self.force_in_world_N, (None, 3))
        n = force.shape[0]
        try:
            cop = np.array(self.cop_in_world_m, dtype=float)
        except (TypeError, ValueError):
            raise InputError("cop_in_world_m must be an array of numbers") from None
        if cop.shape != (n, 3):
            raise InputError(f"cop_in_world_m must have shape ({n}, 3), got {cop.shape}")
        loaded = force[:, 1] > 1.0
        bad = loaded & ~np.all(np.isfinite(cop), axis=1)
        if bad.any():
            raise InputError(
                "cop_in_world_m must be finite where the foot is loaded (vertical force > 1 N);"
                f" sample {int(np.argmax(bad))} is not"
            )
        moment = (
            np.zeros((n, 3))
            if self.moment_in_world_Nm is None
            else finite_array("moment_in_world_Nm", self.moment_in_world_Nm, (n, 3))
        )
        if self.measured_foot is not None:
            if not isinstance(self.measured_foot, FootPose):
                raise InputError(
                    f"measured_foot must be a FootPose, got {type(self.measured_foot).__name__}"
                )
            if self.measured_foot.pitch_rad.shape[0] != n:
                raise InputError(f"measured_foot must have {n} samples")
        object.__setattr__(self, "force_in_world_N", readonly_array(force))
        object.__setattr__(self, "cop_in_world_m", readonly_array(cop))
        object.__setattr__(self, "moment_in_world_Nm", readonly_array(moment))

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.force_in_world_N.shape[0])


@dataclass(frozen=True, eq=False)
class Trial:
    """A recorded trial, ready for the algorithms (module docstring).

    Examples:
        >>> from humanbody.io.winter import load_winter_trial
        >>> trial = load_winter_trial()
        >>> trial.n_samples, round(trial.body_mass_kg, 1)
        (70, 56.7)
        >>> [round(t, 3) for t in trial.single_support_window("right")]
        [0.107, 0.494]

    Attributes:
        name: A label for reports and file names.
        subject: The person; ``load_model(trial.subject)`` is the model ``trajectory``
            was built for.
        trajectory: q, v, a of the planar model at the trial's times (both legs measured).
        reactions: ``"right"``/``"left"`` → the measured ground reaction on that foot at
            ``trajectory.time_s``.
        events: ``"right"``/``"left"`` → that foot's events (from the force at its own
            sample rate, which may be finer than the trajectory's).
        reference_moments_Nm: Optional joint name (``right_hip``, ``left_knee``, ...) →
            reference joint moment [N·m], (n,), in this package's sign convention (about
            +Z, parent on child: hip flexion, knee extension and ankle dorsiflexion
            positive, the signs of OpenSim's coordinates).
        reference_name: Where the reference moments come from.
        source: Where the trial was read from.
        notes: Facts a loader wants reported (e.g. how the two hips were projected).
    """

    name: str
    subject: Subject
    trajectory: Trajectory
    reactions: Mapping[str, FootReaction]
    events: Mapping[str, FootEvents]
    reference_moments_Nm: Mapping[str, np.ndarray] | None = None
    reference_name: str = ""
    source: str = ""
    notes: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.subject, Subject):
            raise InputError(f"subject must be a humanbody Subject, got {self.subject!r}")
        if not isinstance(self.trajectory, Trajectory):
            raise InputError("trajectory must be a humanbody Trajectory")
        n = self.trajectory.n_samples
        time = np.asarray(self.trajectory.time_s, dtype=float)
        if np.any(np.diff(time) <= 0.0):
            raise InputError("trajectory.time_s must be strictly increasing")
        for name, kind in (("reactions", FootReaction), ("events", FootEvents)):
            items = dict(getattr(self, name))
            if set(items) != set(SIDES) or not all(isinstance(v, kind) for v in items.values()):
                raise InputError(f"{name} must map 'right' and 'left' to {kind.__name__}")
            object.__setattr__(self, name, MappingProxyType(items))
        for side, reaction in self.reactions.items():
            if reaction.n_samples != n:
                raise InputError(
                    f"reactions[{side!r}] has {reaction.n_samples} samples, the trajectory {n}"
                )
            weight = self.subject.body_mass_kg * 9.81
            peak = float(np.max(reaction.force_in_world_N[:, 1]))
            # Walking loads a foot with 1–1.5 body weights, running up to 3; more is a unit
            # or column mistake (kgf, N·10, a swapped axis).
            if peak > 4.0 * weight:
                raise DataError(
                    f"reactions[{side!r}]: vertical force peaks at {peak:.0f} N ="
                    f" {peak / weight:.1f} body weights (body mass"
                    f" {self.subject.body_mass_kg:g} kg); walking gives 1–1.5. Check the"
                    " force units and which column is vertical (Y up)"
                )
        if self.reference_moments_Nm is not None:
            moments = {
                k: readonly_array(finite_array(f"reference_moments_Nm[{k!r}]", v, (n,)))
                for k, v in self.reference_moments_Nm.items()
            }
            object.__setattr__(self, "reference_moments_Nm", MappingProxyType(moments))
        object.__setattr__(self, "notes", MappingProxyType(dict(self.notes)))

    @classmethod
    def from_arrays(
        cls,
        name: str,
        subject: Subject,
        trajectory: Trajectory,
        reactions: Mapping[str, FootReaction],
        *,
        events: Mapping[str, FootEvents] | None = None,
        threshold_N: float = DEFAULT_EVENT_THRESHOLD_N,
        min_duration_s: float = DEFAULT_MIN_PHASE_S,
        reference_moments_Nm: Mapping[str, np.ndarray] | None = None,
        reference_name: str = "",
    ) -> Trial:
        """A trial from a user's own arrays; events detected from the reactions when not
        given (at the trajectory's samples)."""
        if events is None:
            events = {
                side: detect_foot_events(
                    trajectory.time_s,
                    reactions[side].force_in_world_N[:, 1],
                    threshold_N=threshold_N,
                    min_duration_s=min_duration_s,
                )
                for side in SIDES
            }
        return cls(
            name,
            subject,
            trajectory,
            reactions,
            events,
            reference_moments_Nm=reference_moments_Nm,
            reference_name=reference_name,
            source="arrays",
        )

    @property
    def time_s(self) -> np.ndarray:
        """Sample times [s], (n,)."""
        return self.trajectory.time_s

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return self.trajectory.n_samples

    @property
    def body_mass_kg(self) -> float:
        """The subject's body mass [kg]."""
        return self.subject.body_mass_kg

    def stance_intervals(self, side: str) -> tuple[tuple[float, float], ...]:
        """Loaded intervals of one foot within the trial's time span [s]."""
        one_of("side", side, SIDES)
        return self.events[side].stance_intervals(float(self.time_s[0]), float(self.time_s[-1]))

    def phase_mask(self, side: str, phase: str) -> np.ndarray:
        """Samples of a side's phase (module docstring), (n,) bool."""
        one_of("side", side, SIDES)
        one_of("phase", phase, PHASES)
        other = "left" if side == "right" else "right"
        own, opposite = (self._loaded_mask(s) for s in (side, other))
        return {
            "stance": own,
            "swing": ~own,
            "double_support": own & opposite,
            "single_support": own & ~opposite,
        }[phase]

    def _loaded_mask(self, side: str) -> np.ndarray:
        time = np.asarray(self.time_s)
        mask = np.zeros(time.shape[0], dtype=bool)
        end = time[-1]
        for a, b in self.stance_intervals(side):
            # Half-open, except a stance still on at the record's end keeps its last sample.
            mask |= (time >= a) & ((time < b) | ((b >= end) & (time <= b)))
        return mask

    def cycles(self, side: str) -> tuple[GaitCycle, ...]:
        """The side's complete cycles (heel strike to heel strike) inside the trial."""
        one_of("side", side, SIDES)
        events = self.events[side]
        out = []
        for a, b in zip(events.heel_strike_s[:-1], events.heel_strike_s[1:], strict=True):
            offs = events.toe_off_s[(events.toe_off_s > a) & (events.toe_off_s < b)]
            out.append(
                GaitCycle(side, float(a), float(b), float(offs[0]) if offs.size else np.nan)
            )
        return tuple(out)

    def single_support_window(self, side: str) -> tuple[float, float]:
        """The first single support of a side inside the trial: the other foot's toe-off to
        its next heel strike [s], both inside the trial.

        Raises:
            DataError: The trial has no such window.
        """
        one_of("side", side, SIDES)
        other = self.events["left" if side == "right" else "right"]
        start, end = float(self.time_s[0]), float(self.time_s[-1])
        for off in other.toe_off_s:
            strikes = other.heel_strike_s[other.heel_strike_s > off]
            if start <= off and strikes.size and strikes[0] <= end:
                return float(off), float(strikes[0])
        raise DataError(
            f"trial {self.name!r} has no single support of the {side} leg inside"
            f" {start:.3f}–{end:.3f} s: it needs a {'left' if side == 'right' else 'right'}"
            f" toe-off followed by its heel strike (toe-offs {other.toe_off_s.tolist()},"
            f" heel strikes {other.heel_strike_s.tolist()})"
        )
