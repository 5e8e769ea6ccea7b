"""The timing of a gait cycle: the events that bound a stride and the phases that partition it.

[`GaitEvents`][humanbody.trial.phases.GaitEvents] holds the measured leg's heel contacts and
toe-offs as frame numbers; [`compute_cycle_pct`][humanbody.trial.phases.compute_cycle_pct] turns
frames into percent of the stride. [`GaitPhases`][humanbody.trial.phases.GaitPhases] gives the
phases (stance, swing, double and single support) as intervals of the cycle [%] and
[`phase_mask`][humanbody.trial.phases.phase_mask] selects the samples of one of them;
``ROSE_GAMBLE_PHASES`` are the textbook values, ``WinterGait.measured_phases`` Winter's.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .._validate import finite_array, float_in_range, one_of
from ..exceptions import InputError

__all__ = [
    "PHASE_NAMES",
    "ROSE_GAMBLE_PHASES",
    "GaitEvents",
    "GaitPhases",
    "compute_cycle_pct",
    "phase_mask",
]

PHASE_NAMES = (
    "stance",
    "swing",
    "double_support",
    "first_double_support",
    "single_support",
    "second_double_support",
)
"""The phases of [`GaitPhases.intervals`][humanbody.trial.phases.GaitPhases.intervals]."""

# Boundary tolerance [%] of the phase masks: toe-off at 42/69 of the stride computed two
# ways may differ in the last bit.
_PCT_EPS = 1e-9


@dataclass(frozen=True)
class GaitEvents:
    """Right-foot gait events as frame numbers (1-based, as in Winter's tables).

    Examples:
        >>> events = GaitEvents(right_heel_contact_frames=(28, 97), right_toe_off_frames=(1, 70))
        >>> events.stride_toe_off_frame, round(events.stance_pct, 2)
        (70, 60.87)

    Attributes:
        right_heel_contact_frames: Right heel contacts (HCR), increasing; at least two.
        right_toe_off_frames: Right toe-offs (TOR), increasing; one lies between the first
            two heel contacts.
    """

    right_heel_contact_frames: tuple[int, ...]
    right_toe_off_frames: tuple[int, ...]

    def __post_init__(self) -> None:
        for name in ("right_heel_contact_frames", "right_toe_off_frames"):
            frames = tuple(int(f) for f in getattr(self, name))
            if any(later <= earlier for earlier, later in itertools.pairwise(frames)):
                raise InputError(f"{name} must be strictly increasing, got {frames}")
            object.__setattr__(self, name, frames)
        if len(self.right_heel_contact_frames) < 2:
            raise InputError(
                "right_heel_contact_frames needs two heel contacts to bound a stride, got"
                f" {self.right_heel_contact_frames}"
            )
        start, end = self.stride_start_frame, self.stride_end_frame
        if not any(start < f < end for f in self.right_toe_off_frames):
            raise InputError(
                f"right_toe_off_frames {self.right_toe_off_frames} has no toe-off between the"
                f" heel contacts at frames {start} and {end}"
            )

    @property
    def stride_start_frame(self) -> int:
        """Frame of the heel contact that starts the stride (0 % of the cycle)."""
        return self.right_heel_contact_frames[0]

    @property
    def stride_end_frame(self) -> int:
        """Frame of the next heel contact (100 % of the cycle)."""
        return self.right_heel_contact_frames[1]

    @property
    def stride_toe_off_frame(self) -> int:
        """Frame of the right toe-off inside the stride."""
        start, end = self.stride_start_frame, self.stride_end_frame
        return next(f for f in self.right_toe_off_frames if start < f < end)

    @property
    def stance_pct(self) -> float:
        """Stance duration as a percentage of the stride [%]."""
        start, end = self.stride_start_frame, self.stride_end_frame
        return 100.0 * (self.stride_toe_off_frame - start) / (end - start)


@dataclass(frozen=True)
class GaitPhases:
    """Phases of one gait cycle of the reference leg, as percentages of the stride.

    The cycle starts at the reference heel contact (0 %). Intervals are half-open
    ``[start, end)`` so the phases partition the cycle: first double support ``[0,
    opposite_toe_off)``, single support ``[opposite_toe_off, opposite_heel_contact)``, second
    double support ``[opposite_heel_contact, toe_off)``, stance ``[0, toe_off)``, swing
    ``[toe_off, 100)``.

    Examples:
        >>> phases = GaitPhases("textbook", 12.0, 50.0, 62.0)
        >>> phases.intervals("double_support")
        ((0.0, 12.0), (50.0, 62.0))
        >>> phases.mask([0.0, 30.0, 55.0, 80.0], "stance").tolist()
        [True, True, True, False]

    Attributes:
        name: Where the timing comes from.
        opposite_toe_off_pct: Toe-off of the other foot [%].
        opposite_heel_contact_pct: Heel contact of the other foot [%].
        toe_off_pct: Toe-off of the reference foot = stance duration [%].
    """

    name: str
    opposite_toe_off_pct: float
    opposite_heel_contact_pct: float
    toe_off_pct: float

    def __post_init__(self) -> None:
        names = ("opposite_toe_off_pct", "opposite_heel_contact_pct", "toe_off_pct")
        values = [float_in_range(n, getattr(self, n), 0.0, 100.0, "%") for n in names]
        if not 0.0 < values[0] < values[1] < values[2] < 100.0:
            raise InputError(
                "GaitPhases needs 0 < opposite_toe_off_pct < opposite_heel_contact_pct <"
                f" toe_off_pct < 100 (walking with double support), got {values}"
            )
        for n, v in zip(names, values, strict=True):
            object.__setattr__(self, n, v)

    @classmethod
    def from_events(cls, events: GaitEvents, name: str = "measured") -> GaitPhases:
        """Phases of a trial where only one leg was measured, by half-stride symmetry.

        The other foot repeats the measured one half a stride later: its heel contact is at
        50 % and its toe-off at ``stance − 50 %`` (Winter's trial: 60.87 − 50 = 10.87 %).

        Args:
            events: Measured events of the reference foot.
            name: Label stored in `name`.
        """
        stance = events.stance_pct
        return cls(name, stance - 50.0, 50.0, stance)

    @property
    def stance_pct(self) -> float:
        """Stance duration [%]."""
        return self.toe_off_pct

    @property
    def swing_pct(self) -> float:
        """Swing duration [%]."""
        return 100.0 - self.toe_off_pct

    @property
    def double_support_pct(self) -> float:
        """Total duration of both double supports [%]."""
        return self.opposite_toe_off_pct + self.toe_off_pct - self.opposite_heel_contact_pct

    def intervals(self, phase: str) -> tuple[tuple[float, float], ...]:
        """The half-open intervals ``[start, end)`` [%] that make up ``phase``.

        Args:
            phase: One of ``PHASE_NAMES``.
        """
        one_of("phase", phase, PHASE_NAMES)
        first = (0.0, self.opposite_toe_off_pct)
        second = (self.opposite_heel_contact_pct, self.toe_off_pct)
        return {
            "stance": ((0.0, self.toe_off_pct),),
            "swing": ((self.toe_off_pct, 100.0),),
            "double_support": (first, second),
            "first_double_support": (first,),
            "single_support": ((self.opposite_toe_off_pct, self.opposite_heel_contact_pct),),
            "second_double_support": (second,),
        }[phase]

    def mask(self, cycle_pct: object, phase: str) -> np.ndarray:
        """Boolean mask of ``phase`` over ``cycle_pct``; see
        [`phase_mask`][humanbody.trial.phases.phase_mask]."""
        return phase_mask(self, cycle_pct, phase)


ROSE_GAMBLE_PHASES = GaitPhases("Rose & Gamble", 12.0, 50.0, 62.0)
"""Textbook phases of normal walking: stance 62 %, double support 0-12 % and 50-62 %,
single support 12-50 %, swing 62-100 % (J. Rose, J. G. Gamble (eds.), *Human Walking*,
3rd ed., Lippincott Williams & Wilkins, 2006)."""


def phase_mask(phases: GaitPhases, cycle_pct: object, phase: str) -> np.ndarray:
    """Boolean mask of the samples of ``cycle_pct`` that fall in ``phase``.

    The cycle is periodic: ``cycle_pct`` is taken modulo 100, so a frame before the stride's
    first heel contact (negative %) or after the next one (> 100 %) falls in the phase of
    the neighbouring stride, and 100 % is the next stride's 0 % (first double support).

    Args:
        phases: Timing of the phases.
        cycle_pct: Percent of the gait cycle [%], any shape.
        phase: One of ``PHASE_NAMES``.

    Returns:
        Boolean array of the shape of ``cycle_pct``.
    """
    pct = finite_array("cycle_pct", cycle_pct)
    wrapped = np.mod(pct, 100.0)
    # np.mod can return 100 - 1 ulp for tiny negative inputs; that sample is the cycle start.
    wrapped = np.where(wrapped > 100.0 - _PCT_EPS, wrapped - 100.0, wrapped)
    inside = np.zeros(pct.shape, dtype=bool)
    for start, end in phases.intervals(phase):
        inside |= (wrapped >= start - _PCT_EPS) & (wrapped < end - _PCT_EPS)
    return inside


def compute_cycle_pct(frame: object, events: GaitEvents) -> np.ndarray:
    """Percent of the stride for each frame: 100·(frame − HC₀)/(HC₁ − HC₀) [%].

    Examples:
        >>> events = GaitEvents((28, 97), (1, 70))
        >>> compute_cycle_pct([28.0, 62.5, 97.0], events).tolist()
        [0.0, 50.0, 100.0]

    Args:
        frame: Frame numbers (any shape; fractional frames are allowed).
        events: Events whose first two heel contacts bound the stride.

    Returns:
        Float array of the shape of ``frame``; 0 at the first heel contact, 100 at the next,
        negative before and above 100 after.
    """
    frames = finite_array("frame", frame)
    start, end = events.stride_start_frame, events.stride_end_frame
    return 100.0 * (frames - start) / (end - start)
