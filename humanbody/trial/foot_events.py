"""A foot's gait events from its vertical ground reaction: heel strikes and toe-offs [s].

[`detect_foot_events`][humanbody.trial.foot_events.detect_foot_events] finds them where the
force crosses a threshold (noise shorter than a walking phase ignored) and returns a
[`FootEvents`][humanbody.trial.foot_events.FootEvents]; a
[`GaitCycle`][humanbody.trial.foot_events.GaitCycle] is one heel strike to the next of the
same foot. A [`Trial`][humanbody.trial.record.Trial] carries the events of both feet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import finite_array, nonnegative_float, positive_float, readonly_array
from ..exceptions import InputError

__all__ = [
    "DEFAULT_EVENT_THRESHOLD_N",
    "DEFAULT_MIN_PHASE_S",
    "FootEvents",
    "GaitCycle",
    "detect_foot_events",
]

DEFAULT_EVENT_THRESHOLD_N = 20.0
"""Vertical force [N] above which a foot is loaded: the usual force-plate threshold."""
DEFAULT_MIN_PHASE_S = 0.05
"""Shortest contact or swing [s] that counts: shorter runs above or below the threshold are
noise (a plate's ringing, a toe's brush), far shorter than any walking phase (≥ 0.1 s)."""


@dataclass(frozen=True, eq=False)
class FootEvents:
    """Heel strikes and toe-offs of one foot [s], each increasing.

    Examples:
        >>> events = FootEvents(np.array([0.1, 1.2]), np.array([0.7]))
        >>> [(float(a), float(b)) for a, b in events.stance_intervals(0.0, 1.5)]
        [(0.1, 0.7), (1.2, 1.5)]

    Attributes:
        heel_strike_s: Times the vertical force rose through the threshold.
        toe_off_s: Times it fell through it.
        threshold_N: The threshold used [N].
        initially_loaded: Whether the foot was loaded at the record's first sample (it
            tells a foot loaded throughout from one never loaded, both without events).
    """

    heel_strike_s: np.ndarray
    toe_off_s: np.ndarray
    threshold_N: float = DEFAULT_EVENT_THRESHOLD_N
    initially_loaded: bool = False

    def __post_init__(self) -> None:
        for name in ("heel_strike_s", "toe_off_s"):
            times = finite_array(name, getattr(self, name), (None,))
            if np.any(np.diff(times) <= 0.0):
                raise InputError(f"{name} must be increasing, got {times.tolist()}")
            object.__setattr__(self, name, readonly_array(times))
        object.__setattr__(
            self, "threshold_N", nonnegative_float("threshold_N", self.threshold_N, "N")
        )

    def stance_intervals(self, start_s: float, end_s: float) -> tuple[tuple[float, float], ...]:
        """The loaded intervals within [start_s, end_s], from the events alone (a foot
        loaded before its first event or after its last is loaded to the edge)."""
        changes = sorted(
            [(t, "hs") for t in self.heel_strike_s] + [(t, "to") for t in self.toe_off_s]
        )
        if not changes:
            return ((start_s, end_s),) if self.initially_loaded else ()
        # Loaded at the start when the first event is a toe-off.
        loaded = changes[0][1] == "to"
        intervals, begin = [], start_s if loaded else None
        for t, kind in changes:
            if kind == "hs" and begin is None:
                begin = t
            elif kind == "to" and begin is not None:
                intervals.append((max(begin, start_s), min(t, end_s)))
                begin = None
        if begin is not None:
            intervals.append((max(begin, start_s), end_s))
        return tuple((a, b) for a, b in intervals if b > a)


@dataclass(frozen=True)
class GaitCycle:
    """One cycle of a side: heel strike to the next heel strike of the same foot [s].

    Attributes:
        side: ``"right"`` or ``"left"``.
        start_s: The heel strike that opens it.
        end_s: The next heel strike.
        toe_off_s: The toe-off between them, or NaN if none was seen.
    """

    side: str
    start_s: float
    end_s: float
    toe_off_s: float


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [start, end) of the True runs of a boolean array."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def detect_foot_events(
    time_s: object,
    vertical_force_N: object,
    *,
    threshold_N: float = DEFAULT_EVENT_THRESHOLD_N,
    min_duration_s: float = DEFAULT_MIN_PHASE_S,
) -> FootEvents:
    """Heel strikes and toe-offs of one foot from its vertical ground reaction.

    The foot is loaded while the force exceeds ``threshold_N``. Loaded runs shorter than
    ``min_duration_s`` are dropped as noise, then unloaded gaps shorter than it are closed,
    so that a plate's ringing or a brief dropout makes no event. Each remaining edge that
    lies inside the record is an event, timed where the force crosses the threshold
    (linear interpolation between the two samples around the crossing).

    Examples:
        >>> time_s = np.linspace(0.0, 1.0, 101)
        >>> force_N = np.where((time_s > 0.2) & (time_s < 0.8), 600.0, 0.0)
        >>> events = detect_foot_events(time_s, force_N)
        >>> events.heel_strike_s.round(3).tolist(), events.toe_off_s.round(3).tolist()
        ([0.2], [0.8])

    Args:
        time_s: Sample times [s], (n,), strictly increasing.
        vertical_force_N: The foot's vertical force [N], (n,).
        threshold_N: Contact threshold [N] (> 0).
        min_duration_s: Shortest contact or swing that counts [s] (≥ 0).

    Returns:
        The events; a contact that is already on at the first sample has no heel strike,
        one still on at the last has no toe-off.
    """
    time = finite_array("time_s", time_s, (None,))
    force = finite_array("vertical_force_N", vertical_force_N, time.shape)
    if time.shape[0] < 2 or np.any(np.diff(time) <= 0.0):
        raise InputError("time_s must hold at least 2 strictly increasing times")
    threshold = positive_float("threshold_N", threshold_N, "N")
    shortest = nonnegative_float("min_duration_s", min_duration_s, "s")
    loaded = force > threshold

    def duration(a: int, b: int) -> float:
        return float(time[min(b, len(time) - 1)] - time[a])

    for value, keep in ((True, False), (False, True)):
        # First drop short loaded runs, then fill short unloaded gaps (not at the edges).
        runs = _runs(loaded if value else ~loaded)
        for a, b in runs:
            at_edge = a == 0 or b == len(loaded)
            if duration(a, b) < shortest and (value or not at_edge):
                loaded[a:b] = keep

    def crossing(i: int) -> float:
        # The force crosses the threshold between samples i − 1 and i.
        f0, f1 = force[i - 1], force[i]
        fraction = 0.5 if f1 == f0 else float(np.clip((threshold - f0) / (f1 - f0), 0.0, 1.0))
        return float(time[i - 1] + fraction * (time[i] - time[i - 1]))

    strikes, offs = [], []
    for a, b in _runs(loaded):
        if a > 0:
            strikes.append(crossing(a))
        if b < len(loaded):
            offs.append(crossing(b))
    return FootEvents(np.array(strikes), np.array(offs), threshold, bool(loaded[0]))
