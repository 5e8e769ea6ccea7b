"""Winter's (1990) normal walking trial: loader, gait events, phases and stride helpers.

Source: D. A. Winter, *Biomechanics and Motor Control of Human Movement*, 2nd ed., Wiley,
1990, Appendix A (tables A.1-A.6): one subject (56.7 kg), right side, sagittal plane,
106 frames at 69.9 Hz. The package copy and its provenance are described in
``humanbody/data/README.md``.

Everything returned is in SI units and time-major (one row per frame): angles in [rad],
lengths in [m], forces in [N], moments in [N·m]. The lab frame is Winter's: x forward
(walking direction), y up, counter-clockwise positive seen from the subject's right (+z to
the right), which is the world frame of the project.

Only the right leg was measured. The left leg follows from the usual assumption of
bilateral symmetry: it is the right leg half a stride later
([`shift_half_stride`][humanbody.trial.gait.shift_half_stride]).
"""

from __future__ import annotations

import csv
import functools
import io
import itertools
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from dataclasses import fields as dataclass_fields
from importlib import resources
from pathlib import Path
from types import MappingProxyType

import numpy as np
from scipy.interpolate import CubicSpline

from .._validate import (
    finite_array,
    finite_float,
    float_in_range,
    one_of,
    positive_float,
    readonly_array,
    readonly_map,
)
from ..exceptions import DataError, InputError

try:  # Python >= 3.11
    from importlib.resources.abc import Traversable
except ImportError:  # pragma: no cover - Python 3.10
    from importlib.abc import Traversable

__all__ = [
    "PHASE_NAMES",
    "ROSE_GAMBLE_PHASES",
    "WINTER_BODY_MASS_KG",
    "WINTER_N_FRAMES",
    "WINTER_SAMPLE_RATE_HZ",
    "GaitEvents",
    "GaitPhases",
    "JointKinematics",
    "Reactions",
    "SegmentEnergy",
    "SegmentKinematics",
    "WinterGait",
    "compute_cycle_pct",
    "load_csv_columns",
    "load_winter",
    "phase_mask",
    "resample_cycle",
    "shift_half_stride",
]

WINTER_SAMPLE_RATE_HZ = 69.9
"""Frame rate of Winter's trial [Hz] (Appendix A)."""

WINTER_BODY_MASS_KG = 56.7
"""Body mass of Winter's subject [kg] (A.6 potential energies equal m·g·y with it)."""

WINTER_N_FRAMES = 106
"""Number of frames of every Appendix A table except A.7."""

MARKER_NAMES = ("ribcage", "hip", "knee", "fibula", "ankle", "heel", "mt5", "toe")
FILTERED_MARKER_NAMES = MARKER_NAMES[:6]
SEGMENT_NAMES = ("foot", "leg", "thigh", "half_hat")
JOINT_NAMES = ("ankle", "knee", "hip")
JOINT_FORCE_NAMES = ("foot_ankle", "leg_ankle", "leg_knee", "thigh_knee", "thigh_hip")
PHASE_NAMES = (
    "stance",
    "swing",
    "double_support",
    "first_double_support",
    "single_support",
    "second_double_support",
)

_FILES = {
    "raw": "winter_A1_raw_markers.csv",
    "filtered": "winter_A2_filtered_markers.csv",
    "segments": "winter_A3_segment_kinematics.csv",
    "joints": "winter_A4_joint_angles.csv",
    "reactions": "winter_A5_reaction_forces_moments.csv",
    "energies": "winter_A6_segment_energies.csv",
    "smoothed": "winter_smoothed_markers_with_mt5_toe.csv",
}
# Column prefixes of the files for the names used here.
_SEGMENT_PREFIX = {"foot": "foot", "leg": "leg", "thigh": "thigh", "half_hat": "halfHAT"}
_ENERGY_PREFIX = {"foot": "foot", "leg": "leg", "thigh": "thigh", "half_hat": "HAT"}
_SMOOTHED_PREFIX = {"mt5": "ball_mt5", "toe": "toes"}
_EVENT_LABELS = ("TOR", "HCR")

# Unit suffix of a column name -> (factor to SI, SI unit, plausibility limit in SI, what a
# value beyond the limit suggests). Longest suffixes first: "_rad_s2" must win over "_rad_s".
# The limits sit far above walking (foot ω ≤ 8 rad/s, heel a ≤ 40 m/s² in this trial) and far
# below the same data in the wrong unit (×57.3 for degrees, ×100 for centimetres).
_UNITS: tuple[tuple[str, float, str, float | None, str], ...] = (
    ("_rad_s2", 1.0, "rad/s²", 2000.0, "deg/s² in a rad/s² column"),
    ("_rad_s", 1.0, "rad/s", 50.0, "deg/s in a rad/s column"),
    ("_m_s2", 1.0, "m/s²", 500.0, "cm/s² in a m/s² column"),
    ("_m_s", 1.0, "m/s", 20.0, "cm/s in a m/s column"),
    ("_deg", math.pi / 180.0, "rad", 2.0 * math.pi, "more than a full turn"),
    ("_rad", 1.0, "rad", 2.0 * math.pi, "degrees in a radian column"),
    ("_cm", 0.01, "m", 20.0, "mm in a cm column"),
    ("_Nm", 1.0, "N·m", None, ""),
    ("_N", 1.0, "N", None, ""),
    ("_J", 1.0, "J", None, ""),
    ("_s", 1.0, "s", None, ""),
    ("_m", 1.0, "m", 20.0, "cm or mm in a m column"),
)
# A derivative column must equal the central difference of its parent column to within a
# gain in this band. Winter's tables give gains of 1.000 ± 0.04; a unit slip gives 57.3,
# 1/57.3 or 100.
_DERIVATIVE_GAIN_BAND = (0.5, 2.0)
# Time columns are printed to 1 ms and drift up to 1.15 ms from (frame - 1)/69.9 in the
# book transcription; a 1 % wrong rate would be off by 15 ms at frame 106.
_TIME_TOLERANCE_S = 2e-3
# Boundary tolerance [%] of the phase masks: toe-off at 42/69 of the stride computed two
# ways may differ in the last bit.
_PCT_EPS = 1e-9


def _check_map(
    field_name: str, items: Mapping[str, object], keys: Sequence[str], shape: tuple
) -> dict[str, np.ndarray]:
    missing = [k for k in keys if k not in items]
    if missing:
        raise InputError(f"{field_name} lacks {missing}; it needs the keys {list(keys)}")
    return {k: finite_array(f"{field_name}[{k!r}]", v, shape) for k, v in items.items()}


# ---------------------------------------------------------------------------------------
# Value objects
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SegmentKinematics:
    """Absolute kinematics of one segment (Winter 1990, table A.3).

    Attributes:
        theta_rad: Absolute angle [rad], counter-clockwise from +x (a vertical segment
            pointing up is π/2), shape (n,).
        omega_rad_s: Angular velocity [rad/s], shape (n,).
        alpha_rad_s2: Angular acceleration [rad/s²], shape (n,).
        com_m: Centre-of-mass position (x, y) in the lab frame [m], shape (n, 2).
        com_velocity_m_s: Centre-of-mass velocity [m/s], shape (n, 2).
        com_acceleration_m_s2: Centre-of-mass acceleration [m/s²], shape (n, 2).
    """

    theta_rad: np.ndarray
    omega_rad_s: np.ndarray
    alpha_rad_s2: np.ndarray
    com_m: np.ndarray
    com_velocity_m_s: np.ndarray
    com_acceleration_m_s2: np.ndarray

    def __post_init__(self) -> None:
        n = finite_array("theta_rad", self.theta_rad, (None,)).shape[0]
        for name in ("theta_rad", "omega_rad_s", "alpha_rad_s2"):
            object.__setattr__(
                self, name, readonly_array(finite_array(name, getattr(self, name), (n,)))
            )
        for name in ("com_m", "com_velocity_m_s", "com_acceleration_m_s2"):
            value = finite_array(name, getattr(self, name), (n, 2))
            object.__setattr__(self, name, readonly_array(value))


@dataclass(frozen=True, eq=False)
class JointKinematics:
    """Joint angle, angular velocity and acceleration (Winter 1990, table A.4).

    Winter's anatomical signs, not the model's joint coordinates: hip = θ_thigh − θ_HAT
    (flexion +, equal to the project's q_hip); knee flexion + (q_knee = −knee); ankle
    dorsiflexion + (its zero is Winter's neutral foot, not θ_foot − θ_leg). The knee and
    ankle use the fibula-head → malleolus line for the leg, so they differ from the A.3
    segment angles by up to about 7°.

    Attributes:
        theta_rad: Joint angle [rad], shape (n,).
        omega_rad_s: Angular velocity [rad/s], shape (n,).
        alpha_rad_s2: Angular acceleration [rad/s²], shape (n,).
    """

    theta_rad: np.ndarray
    omega_rad_s: np.ndarray
    alpha_rad_s2: np.ndarray

    def __post_init__(self) -> None:
        n = finite_array("theta_rad", self.theta_rad, (None,)).shape[0]
        for name in ("theta_rad", "omega_rad_s", "alpha_rad_s2"):
            object.__setattr__(
                self, name, readonly_array(finite_array(name, getattr(self, name), (n,)))
            )


@dataclass(frozen=True, eq=False)
class SegmentEnergy:
    """Mechanical energy of one segment (Winter 1990, table A.6), each shape (n,) [J].

    Attributes:
        potential_J: Potential energy m·g·y_com [J].
        translational_J: Translational kinetic energy ½·m·|v_com|² [J].
        rotational_J: Rotational kinetic energy ½·I·ω² [J].
        total_J: Sum as printed by Winter [J] (equals the three terms to rounding).
    """

    potential_J: np.ndarray
    translational_J: np.ndarray
    rotational_J: np.ndarray
    total_J: np.ndarray

    def __post_init__(self) -> None:
        n = finite_array("potential_J", self.potential_J, (None,)).shape[0]
        for name in ("potential_J", "translational_J", "rotational_J", "total_J"):
            object.__setattr__(
                self, name, readonly_array(finite_array(name, getattr(self, name), (n,)))
            )


@dataclass(frozen=True, eq=False)
class Reactions:
    """Ground reaction and joint reactions of the right leg (Winter 1990, table A.5).

    Every force and moment acts **on the named segment** (``"leg_knee"``: the force of the
    thigh on the leg at the knee), counter-clockwise positive, not normalised by body mass.
    Action equals reaction: ``joint_force_N["foot_ankle"] == -joint_force_N["leg_ankle"]``.
    Anatomically: ankle moment on the foot < 0 is plantarflexor, knee moment on the leg > 0
    is extensor, hip moment on the thigh < 0 is extensor; ground RX < 0 brakes.

    The centre of pressure is NaN wherever the vertical ground force is zero (the CSV holds
    0 there, which is a valid lab x): NaN rather than a masked array so that any accidental
    use shows up as NaN downstream, while numpy, scipy and Pinocchio code keeps working on
    plain arrays. `force_plate_loaded` gives the mask. Winter's table has no force
    after frame 69, also after the heel contact at frame 97 (the next stance is not in it).

    Attributes:
        grf_in_world_N: Ground reaction on the foot (RX, RY) in the lab frame [N], (n, 2).
        cop_x_m: Centre-of-pressure x in the lab frame [m], NaN where unloaded, (n,).
        joint_force_N: Joint reaction forces (x, y) [N], keys ``foot_ankle``,
            ``leg_ankle``, ``leg_knee``, ``thigh_knee``, ``thigh_hip``, each (n, 2).
        joint_moment_Nm: Joint moments [N·m] with the same keys, each (n,).
    """

    grf_in_world_N: np.ndarray
    cop_x_m: np.ndarray
    joint_force_N: Mapping[str, np.ndarray]
    joint_moment_Nm: Mapping[str, np.ndarray]

    def __post_init__(self) -> None:
        grf = finite_array("grf_in_world_N", self.grf_in_world_N, (None, 2))
        n = grf.shape[0]
        try:
            cop = np.asarray(self.cop_x_m, dtype=float)
        except (TypeError, ValueError):
            raise InputError(
                f"cop_x_m must be an array of numbers, got {self.cop_x_m!r}"
            ) from None
        if cop.shape != (n,):
            raise InputError(f"cop_x_m must have shape ({n},), got {cop.shape}")
        loaded = grf[:, 1] != 0.0
        if not np.all(np.isfinite(cop[loaded])) or not np.all(np.isnan(cop[~loaded])):
            raise InputError(
                "cop_x_m must be finite where the vertical ground force is nonzero and NaN"
                " where it is zero"
            )
        forces = _check_map("joint_force_N", self.joint_force_N, JOINT_FORCE_NAMES, (n, 2))
        moments = _check_map("joint_moment_Nm", self.joint_moment_Nm, JOINT_FORCE_NAMES, (n,))
        object.__setattr__(self, "grf_in_world_N", readonly_array(grf))
        object.__setattr__(self, "cop_x_m", readonly_array(cop))
        object.__setattr__(self, "joint_force_N", readonly_map(forces))
        object.__setattr__(self, "joint_moment_Nm", readonly_map(moments))

    @property
    def force_plate_loaded(self) -> np.ndarray:
        """Frames with a nonzero vertical ground force, boolean (n,)."""
        return self.grf_in_world_N[:, 1] != 0.0


@dataclass(frozen=True)
class GaitEvents:
    """Right-foot gait events as frame numbers (1-based, as in Winter's tables).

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
    ``[start, end)`` so the phases partition the cycle:
    first double support ``[0, opposite_toe_off)``, single support
    ``[opposite_toe_off, opposite_heel_contact)``, second double support
    ``[opposite_heel_contact, toe_off)``, stance ``[0, toe_off)``, swing ``[toe_off, 100)``.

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
            phase: One of [`PHASE_NAMES`][humanbody.trial.gait.PHASE_NAMES].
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
        [`phase_mask`][humanbody.trial.gait.phase_mask]."""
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
        phase: One of [`PHASE_NAMES`][humanbody.trial.gait.PHASE_NAMES].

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


@dataclass(frozen=True, eq=False)
class WinterGait:
    """Winter's (1990) Appendix A walking trial in SI units, one row per frame.

    Markers (``markers_m``) for ribcage, hip (greater trochanter), knee (lateral femoral
    epicondyle), fibula (head), ankle (lateral malleolus) and heel are Winter's filtered
    table A.2, which also gives their velocities and accelerations. Table A.2(d) (MT5 and
    toe) is in no digital source, so ``"mt5"`` and ``"toe"`` come from the smoothed
    8-marker file of the same trial (BMClab ``wn35b.txt``, another, undocumented filter;
    within 4 mm in x and 8 mm in y of A.2 on the common markers). That file's time column
    steps by 0.0143 s; its rows are aligned to frames by index (0-based row i is frame
    i + 1). Those two markers have no velocities or accelerations here.

    Known anomalies are kept as published: the A.3 thigh centre-of-mass vy at frame 69
    (+0.085 m/s where the neighbours give about −0.08, a lost sign).

    Attributes:
        frame: Frame numbers 1..106 (int).
        time_s: Time (frame − 1)/69.9 [s] (the tables' own time column is rounded).
        sample_rate_hz: Frame rate [Hz].
        body_mass_kg: Body mass of the subject [kg].
        events: Right-foot gait events from the tables' ``event`` columns.
        markers_m: Marker positions (x, y) [m], keys ``ribcage``, ``hip``, ``knee``,
            ``fibula``, ``ankle``, ``heel``, ``mt5``, ``toe``; each (n, 2).
        marker_velocity_m_s: Marker velocities [m/s] of the six A.2 markers, (n, 2).
        marker_acceleration_m_s2: Marker accelerations [m/s²] of the six A.2 markers.
        raw_markers_m: Raw (unfiltered) markers of table A.1, all eight keys [m].
        segments: Table A.3, keys ``foot``, ``leg``, ``thigh``, ``half_hat`` (Winter's
            ½HAT: head, arms and trunk with half their mass counted for the right side;
            A.6 uses 0.339 of body mass for it).
        joints: Table A.4, keys ``ankle``, ``knee``, ``hip``.
        reactions: Table A.5.
        energies: Table A.6, keys as ``segments`` (the potential energies equal m·g·y with
            Winter's ½HAT mass for ``half_hat``).
        source: Directory the tables were read from.
    """

    frame: np.ndarray
    time_s: np.ndarray
    sample_rate_hz: float
    body_mass_kg: float
    events: GaitEvents
    markers_m: Mapping[str, np.ndarray]
    marker_velocity_m_s: Mapping[str, np.ndarray]
    marker_acceleration_m_s2: Mapping[str, np.ndarray]
    raw_markers_m: Mapping[str, np.ndarray]
    segments: Mapping[str, SegmentKinematics]
    joints: Mapping[str, JointKinematics]
    reactions: Reactions
    energies: Mapping[str, SegmentEnergy]
    source: str = field(default="")

    def __post_init__(self) -> None:
        frame = np.asarray(self.frame)
        if frame.ndim != 1 or not np.issubdtype(frame.dtype, np.integer):
            raise InputError(f"frame must be a 1-D integer array, got {frame.dtype} {frame.shape}")
        n = frame.shape[0]
        if n < 2 or np.any(np.diff(frame) != 1):
            raise InputError("frame must hold at least 2 consecutive frame numbers")
        if not isinstance(self.events, GaitEvents) or not isinstance(self.reactions, Reactions):
            raise InputError("events must be a GaitEvents and reactions a Reactions")
        object.__setattr__(self, "frame", readonly_array(frame, None))
        object.__setattr__(
            self, "time_s", readonly_array(finite_array("time_s", self.time_s, (n,)))
        )
        object.__setattr__(
            self, "sample_rate_hz", positive_float("sample_rate_hz", self.sample_rate_hz, "Hz")
        )
        object.__setattr__(
            self, "body_mass_kg", positive_float("body_mass_kg", self.body_mass_kg, "kg")
        )
        last = self.events.stride_end_frame
        if not (frame[0] <= self.events.stride_start_frame and last <= frame[-1]):
            raise InputError(f"events {self.events} lie outside frames {frame[0]}..{frame[-1]}")
        for name, keys in (
            ("markers_m", MARKER_NAMES),
            ("marker_velocity_m_s", FILTERED_MARKER_NAMES),
            ("marker_acceleration_m_s2", FILTERED_MARKER_NAMES),
            ("raw_markers_m", MARKER_NAMES),
        ):
            object.__setattr__(
                self, name, readonly_map(_check_map(name, getattr(self, name), keys, (n, 2)))
            )
        for name, keys, kind in (
            ("segments", SEGMENT_NAMES, SegmentKinematics),
            ("joints", JOINT_NAMES, JointKinematics),
            ("energies", SEGMENT_NAMES, SegmentEnergy),
        ):
            items = dict(getattr(self, name))
            missing = [k for k in keys if k not in items]
            if missing or not all(isinstance(v, kind) for v in items.values()):
                raise InputError(f"{name} must map {list(keys)} to {kind.__name__}")
            # The first field of each value object is a per-frame array.
            lengths = {
                k: getattr(v, dataclass_fields(v)[0].name).shape[0] for k, v in items.items()
            }
            if any(length != n for length in lengths.values()):
                raise InputError(f"{name} must have {n} frames each, got {lengths}")
            object.__setattr__(self, name, MappingProxyType(items))
        if self.reactions.grf_in_world_N.shape[0] != n:
            raise InputError(f"reactions must have {n} frames")

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.frame.shape[0])

    @property
    def cycle_pct(self) -> np.ndarray:
        """Percent of the stride HCR → HCR for every frame [%] (0 at frame 28, 100 at 97;
        frames outside the stride fall below 0 or above 100)."""
        return compute_cycle_pct(self.frame, self.events)

    @property
    def stride_slice(self) -> slice:
        """Row slice of one stride, both heel contacts included (frames 28..97: 70 samples,
        69 intervals), for use as ``gait.time_s[gait.stride_slice]``."""
        first = int(self.frame[0])
        return slice(
            self.events.stride_start_frame - first, self.events.stride_end_frame - first + 1
        )

    @property
    def measured_phases(self) -> GaitPhases:
        """The trial's own phase timing by half-stride symmetry (stance 60.87 %, double
        support 0-10.87 % and 50-60.87 %)."""
        return GaitPhases.from_events(self.events, name="Winter (1990) trial, symmetric")


def compute_cycle_pct(frame: object, events: GaitEvents) -> np.ndarray:
    """Percent of the stride for each frame: 100·(frame − HC₀)/(HC₁ − HC₀) [%].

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


# ---------------------------------------------------------------------------------------
# Stride helpers
# ---------------------------------------------------------------------------------------


def shift_half_stride(
    values: object,
    *,
    method: str = "spline",
    detrend: bool = True,
    fraction: float = 0.5,
) -> np.ndarray:
    """Shift a signal sampled over one stride by half a stride (the other leg).

    By bilateral symmetry the left leg at a time t of the right stride is the right leg at
    t + T/2 (T the stride time); a half-period shift is the same forwards or backwards. For
    Winter's stride (69 intervals) that is 34.5 frames, between two samples, so the signal
    is interpolated over the stride as a periodic function.

    Interpolation: ``"spline"`` (default) is a periodic cubic spline (C², error O(h⁴):
    about 1e-6 of the amplitude for the first harmonic of a 70-sample stride). ``"linear"``
    is periodic linear interpolation; at a half-sample offset it is a two-point average that
    damps harmonic k by cos(πk/69) (3 % at k = 5, 10 % at k = 10, where heel-strike
    transients and the foot angle still have content), but it never overshoots: use it for
    signals with corners, such as ground forces that drop to zero, where a spline rings.

    Non-periodic ends: with ``detrend=True`` the end-to-end difference ``values[-1] −
    values[0]`` is treated as a linear trend that stays in place and only the periodic
    remainder is shifted. For a lab-frame position this trend is the forward progression
    (stride length), so the result is the other leg in the same lab frame; for an angle it
    spreads Winter's small non-closure (HAT 1.5°, foot 1.8°) over the stride. With
    ``detrend=False`` the last sample is replaced by the first (the period closes at the
    first sample): use this when the last sample is not the signal's value, e.g. the
    vertical GRF of Winter's frame 97, which is 0 because the next stance was not recorded.

    Args:
        values: Samples at equal time steps from a heel contact to the next one, both
            included (Winter: frames 28..97, 70 samples), shape (n, ...) with n ≥ 4.
        method: ``"spline"`` or ``"linear"``.
        detrend: Keep the end-to-end linear trend in place (see above).
        fraction: Shift as a fraction of the stride; the result at stride phase s is the
            periodic part at s + fraction. 0.5 gives the other leg; 1.0 is the identity.

    Returns:
        Array of the shape of ``values``.

    Raises:
        InputError: Non-finite values, fewer than 4 samples or an unknown method.
    """
    one_of("method", method, ("spline", "linear"))
    shift = finite_float("fraction", fraction)
    y = finite_array("values", values)
    if y.ndim == 0 or y.shape[0] < 4:
        raise InputError(f"values must have at least 4 samples along axis 0, got shape {y.shape}")
    n_samples = y.shape[0]
    flat = y.reshape(n_samples, -1)
    phase = np.linspace(0.0, 1.0, n_samples)
    if detrend:
        trend = flat[0] + np.outer(phase, flat[-1] - flat[0])
    else:
        trend = np.broadcast_to(flat[0], flat.shape)
    periodic = flat - trend
    periodic[-1] = periodic[0]  # exact closure (already so up to rounding when detrending)
    query = np.mod(phase + shift, 1.0)
    if method == "spline":
        # The spline is linear in its samples: one cached matrix per (n, fraction) instead
        # of a spline fit per call; the last sample equals the first and is not read.
        shifted = _spline_shift_matrix(n_samples, shift) @ periodic[:-1]
    else:
        position = query * (n_samples - 1)
        left = np.minimum(np.floor(position).astype(int), n_samples - 2)
        weight = (position - left)[:, None]
        shifted = periodic[left] * (1.0 - weight) + periodic[left + 1] * weight
    if detrend:
        shifted = shifted + trend
    else:
        shifted = shifted + flat[0]
    return shifted.reshape(y.shape)


@functools.lru_cache(maxsize=32)
def _spline_shift_matrix(n_samples: int, fraction: float) -> np.ndarray:
    """(n, n − 1) map from the first n − 1 samples of a periodic signal (the n-th closes
    the period) to its periodic cubic spline at the shifted phases of shift_half_stride."""
    phase = np.linspace(0.0, 1.0, n_samples)
    # Column j: the periodic signal that is 1 at sample j (and at n − 1 when j = 0).
    basis = np.eye(n_samples, n_samples - 1)
    basis[-1, 0] = 1.0
    query = np.mod(phase + fraction, 1.0)
    matrix = CubicSpline(phase, basis, bc_type="periodic", axis=0)(query)
    matrix.setflags(write=False)
    return matrix


def resample_cycle(cycle_pct: object, values: object, n_points: int = 101) -> np.ndarray:
    """Linearly interpolate ``values`` onto the grid ``np.linspace(0, 100, n_points)`` [%].

    Exact for signals linear in the cycle percentage. NaN samples (e.g. the centre of
    pressure off the ground) propagate only to grid points that need them.

    Args:
        cycle_pct: Strictly increasing cycle percentages of the samples [%], shape (n,);
            must cover 0-100 (no extrapolation).
        values: Samples, shape (n, ...).
        n_points: Number of grid points, ≥ 2 (101 gives 1 % steps).

    Returns:
        Array of shape (n_points, ...).

    Raises:
        InputError: Mismatched lengths, non-increasing or too short ``cycle_pct``.
    """
    pct = finite_array("cycle_pct", cycle_pct, (None,))
    if pct.shape[0] < 2 or np.any(np.diff(pct) <= 0.0):
        raise InputError("cycle_pct must have at least 2 strictly increasing samples")
    if pct[0] > _PCT_EPS or pct[-1] < 100.0 - _PCT_EPS:
        raise InputError(
            f"cycle_pct must cover 0 to 100 %, got {pct[0]:g} to {pct[-1]:g} (no extrapolation)"
        )
    if isinstance(n_points, bool) or not isinstance(n_points, int | np.integer) or n_points < 2:
        raise InputError(f"n_points must be an integer >= 2, got {n_points!r}")
    try:
        y = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"values must be an array of numbers, got {values!r}") from None
    if y.ndim == 0 or y.shape[0] != pct.shape[0]:
        raise InputError(
            f"values must have {pct.shape[0]} samples along axis 0 like cycle_pct, got {y.shape}"
        )
    grid = np.linspace(0.0, 100.0, int(n_points))
    right = np.clip(np.searchsorted(pct, grid, side="right"), 1, pct.shape[0] - 1)
    left = right - 1
    weight = (grid - pct[left]) / (pct[right] - pct[left])
    weight = weight.reshape((-1,) + (1,) * (y.ndim - 1))
    low, high = y[left], y[right]
    # Skip the far neighbour when the weight is exactly 0 or 1 so a NaN there stays out.
    blended = np.where(
        weight == 0.0, low, np.where(weight == 1.0, high, low + weight * (high - low))
    )
    return blended


# ---------------------------------------------------------------------------------------
# Reading the tables
# ---------------------------------------------------------------------------------------


def load_csv_columns(
    path: str | os.PathLike[str] | Traversable,
    numeric: Sequence[str],
    *,
    text: Sequence[str] = (),
    n_rows: int | None = None,
) -> dict[str, np.ndarray]:
    """Read named columns of a CSV file with a header row, checking them.

    Generic: works on any CSV with a header (the package data or a user's copy). No unit
    conversion is done here.

    Args:
        path: The file (a path or an ``importlib.resources`` traversable).
        numeric: Columns that must parse as finite floats.
        text: Columns returned as strings (empty cells allowed).
        n_rows: Required number of data rows, or ``None`` for any.

    Returns:
        Column name → float array (numeric) or string array (text), each shape (n_rows,).

    Raises:
        DataError: Missing file or column, wrong number of rows, a short row, an empty,
            non-numeric, NaN or infinite cell; the message names the file and the column.
    """
    name = str(path)
    source = Path(path) if isinstance(path, str | os.PathLike) else path
    try:
        # utf-8-sig: a byte-order mark (as spreadsheet programs write) is dropped, not read
        # into the first column's name.
        content = source.read_text(encoding="utf-8-sig")
    except OSError as error:
        raise DataError(f"{name}: cannot read the file ({error})") from error
    except UnicodeDecodeError as error:
        raise DataError(f"{name}: not UTF-8 text ({error.reason} at byte {error.start})") from None
    rows = list(csv.reader(io.StringIO(content)))
    if not rows:
        raise DataError(f"{name}: the file is empty; expected a header row")
    header = [cell.strip() for cell in rows[0]]
    if len(header) == 1 and ";" in header[0]:
        raise DataError(
            f"{name}: the header is one cell with ';' in it: the file is separated by"
            " semicolons (a spreadsheet's export with decimal commas?); save it with commas"
            " between columns and points for decimals"
        )
    data = [row for row in rows[1:] if any(cell.strip() for cell in row)]
    for line, row in enumerate(data, start=2):
        if len(row) > len(header):
            raise DataError(
                f"{name}: line {line} has {len(row)} cells, the header {len(header)}: a decimal"
                " comma (1,5 for 1.5) splits a number in two; use points for decimals"
            )
    wanted = [*numeric, *text]
    missing = [col for col in wanted if col not in header]
    if missing:
        raise DataError(f"{name}: missing column(s) {missing}; the header has {header}")
    if n_rows is not None and len(data) != n_rows:
        raise DataError(f"{name}: {len(data)} data rows, expected {n_rows} (one per frame)")
    out: dict[str, np.ndarray] = {}
    for col in wanted:
        index = header.index(col)
        cells = []
        for line, row in enumerate(data, start=2):
            if index >= len(row):
                raise DataError(f"{name}: line {line} is truncated, column {col!r} is missing")
            cells.append(row[index].strip())
        if col in text:
            out[col] = np.array(cells, dtype=str)
            continue
        values = np.empty(len(cells))
        for i, cell in enumerate(cells):
            try:
                values[i] = float(cell)
            except ValueError:
                raise DataError(
                    f"{name}: column {col!r}, line {i + 2}: {cell!r} is not a number"
                ) from None
            if not math.isfinite(values[i]):
                raise DataError(f"{name}: column {col!r}, line {i + 2}: {cell!r} is not finite")
        out[col] = values
    return out


def _unit(column: str) -> tuple[float, str, float | None, str]:
    for suffix, factor, unit, limit, hint in _UNITS:
        if column.endswith(suffix):
            return factor, unit, limit, hint
    return 1.0, "", None, ""


class _Table:
    """One validated table: SI columns keyed by the file's column names."""

    def __init__(
        self,
        root: Path | Traversable,
        filename: str,
        numeric: Sequence[str],
        *,
        text: Sequence[str] = (),
        frame_column: str | None = "frame",
    ) -> None:
        self.name = str(root / filename)
        columns = [*numeric] if frame_column is None else [frame_column, *numeric]
        raw = load_csv_columns(root / filename, columns, text=text, n_rows=WINTER_N_FRAMES)
        self.text = {col: raw[col] for col in text}
        if frame_column is not None:
            frames = raw[frame_column]
            expected = np.arange(1, WINTER_N_FRAMES + 1)
            if not np.array_equal(frames, expected):
                bad = int(np.flatnonzero(frames != expected)[0])
                raise DataError(
                    f"{self.name}: column {frame_column!r} must count frames 1..{WINTER_N_FRAMES}"
                    f" in order; line {bad + 2} has {frames[bad]:g}"
                )
        self.si: dict[str, np.ndarray] = {}
        for col in numeric:
            factor, unit, limit, hint = _unit(col)
            values = raw[col] * factor
            if limit is not None and np.max(np.abs(values)) > limit:
                peak = float(np.max(np.abs(values)))
                raise DataError(
                    f"{self.name}: column {col!r} reaches {peak:.4g} {unit}, beyond the plausible"
                    f" {limit:.4g} {unit} for walking ({hint}?)"
                )
            self.si[col] = values

    def check_time(self, column: str, dt_s: float) -> None:
        time = self.si[column]
        expected = np.arange(time.shape[0]) * dt_s
        error = float(np.max(np.abs(time - expected)))
        if error > _TIME_TOLERANCE_S:
            raise DataError(
                f"{self.name}: column {column!r} departs from row/{1 / dt_s:g} Hz by up to"
                f" {error * 1e3:.3g} ms (tolerance {_TIME_TOLERANCE_S * 1e3:g} ms): another"
                " sample rate or misaligned rows"
            )

    def check_derivative(self, parent: str, child: str, dt_s: float) -> None:
        x, v = self.si[parent], self.si[child]
        slope = (x[2:] - x[:-2]) / (2.0 * dt_s)
        power = float(slope @ slope)
        if power == 0.0:
            return
        gain = float(v[1:-1] @ slope) / power
        low, high = _DERIVATIVE_GAIN_BAND
        if not low <= gain <= high:
            raise DataError(
                f"{self.name}: column {child!r} is {gain:.3g} times the central-difference time"
                f" derivative of column {parent!r} at {1 / dt_s:g} Hz (expected about 1): one"
                " of them is in the wrong unit (degrees vs radians, cm vs m) or time base"
            )

    def xy(self, x: str, y: str) -> np.ndarray:
        return np.column_stack([self.si[x], self.si[y]])


def _kinematic_columns(prefix: str, x: str, y: str) -> list[str]:
    return [
        f"{prefix}_{x}_m",
        f"{prefix}_v{x}_m_s",
        f"{prefix}_a{x}_m_s2",
        f"{prefix}_{y}_m",
        f"{prefix}_v{y}_m_s",
        f"{prefix}_a{y}_m_s2",
    ]


def _check_chains(table: _Table, columns: Sequence[str], dt_s: float) -> None:
    """Check consecutive (value, first derivative, second derivative) column triples."""
    for start in range(0, len(columns), 3):
        value, velocity, acceleration = columns[start : start + 3]
        table.check_derivative(value, velocity, dt_s)
        table.check_derivative(velocity, acceleration, dt_s)


def _read_events(tables: Sequence[_Table]) -> GaitEvents:
    found: dict[str, tuple[tuple[int, ...], tuple[int, ...]]] = {}
    for table in tables:
        labels = table.text["event"]
        for line, label in enumerate(labels.tolist(), start=2):
            if label and label not in _EVENT_LABELS:
                raise DataError(
                    f"{table.name}: column 'event', line {line}: unknown event {label!r}; valid"
                    f" are {list(_EVENT_LABELS)} or empty"
                )
        frames = np.arange(1, labels.shape[0] + 1)
        found[table.name] = (
            tuple(int(f) for f in frames[labels == "HCR"]),
            tuple(int(f) for f in frames[labels == "TOR"]),
        )
    reference_name, reference = next(iter(found.items()))
    for name, events in found.items():
        if events != reference:
            raise DataError(
                f"column 'event' disagrees: {name} has HCR {events[0]}, TOR {events[1]} but"
                f" {reference_name} has HCR {reference[0]}, TOR {reference[1]}"
            )
    try:
        return GaitEvents(*reference)
    except InputError as error:
        raise DataError(f"{reference_name}: column 'event': {error}") from error


#: Peak vertical ground reaction of walking, in body weights: 1.0–1.5 (Winter's 1.10).
#: Outside 0.8–2.0 the forces are in another unit (kgf gives 0.11) or the axes swapped
#: (the horizontal reaction peaks near 0.2).
_VERTICAL_PEAK_BW = (0.8, 2.0)
#: A segment's centre of mass lies on the line of its two markers, between them: within
#: 4 cm of the line (the markers sit on the skin, a few cm lateral of the bone) and 10–70 %
#: of the way. A column of another segment is tens of centimetres off.
_COM_OFF_LINE_M = 0.04
_COM_ALONG = (0.1, 0.7)
#: A segment's angle (A.3 θ) and the direction of its marker line agree to within 10°:
#: Winter's A.3 angles are those lines' own (the foot's runs MT5 → ankle).
_ANGLE_TOLERANCE_RAD = np.radians(10.0)
_SEGMENT_MARKERS = {"thigh": ("hip", "knee"), "leg": ("knee", "ankle"), "foot": ("ankle", "mt5")}


def _check_ground_reaction(name: str, grf: np.ndarray) -> None:
    weight = WINTER_BODY_MASS_KG * 9.81
    peak = float(np.max(grf[:, 1])) / weight
    low, high = _VERTICAL_PEAK_BW
    if not low <= peak <= high:
        raise DataError(
            f"{name}: the vertical ground reaction (column 'foot_ground_RY_N') peaks at"
            f" {peak:.3g} body weights ({WINTER_BODY_MASS_KG} kg); walking gives 1.0–1.5."
            " Forces in kgf, or the horizontal and vertical columns swapped?"
        )


def _check_segments(table: _Table, columns: Mapping[str, Sequence[str]], markers) -> None:
    """Each segment's centre of mass on its marker line and its angle along it."""
    for segment, (proximal, distal) in _SEGMENT_MARKERS.items():
        cols = columns[segment]
        com = table.xy(cols[3], cols[6])
        a, b = markers[proximal], markers[distal]
        line = b - a
        length = np.linalg.norm(line, axis=1)
        along = np.sum((com - a) * line, axis=1) / length**2
        off = np.abs(line[:, 0] * (com - a)[:, 1] - line[:, 1] * (com - a)[:, 0]) / length
        fraction, distance = float(np.median(along)), float(np.median(off))
        if distance > _COM_OFF_LINE_M or not _COM_ALONG[0] <= fraction <= _COM_ALONG[1]:
            raise DataError(
                f"{table.name}: the {segment}'s centre of mass (columns {cols[3]!r},"
                f" {cols[6]!r}) is not on the {proximal} → {distal} marker line (median"
                f" {distance * 100:.1f} cm off it, {fraction * 100:.0f} % along it; expected"
                f" ≤ {_COM_OFF_LINE_M * 100:g} cm, 10–70 %): columns of another segment?"
            )
        # θ is counter-clockwise from +x of the distal → proximal line (a vertical segment
        # is 90°), except the foot's, which runs MT5 → ankle.
        direction = a - b
        angle = np.arctan2(direction[:, 1], direction[:, 0])
        error = np.angle(np.exp(1j * (table.si[cols[0]] - angle)))
        worst = float(np.median(np.abs(error)))
        if worst > _ANGLE_TOLERANCE_RAD:
            raise DataError(
                f"{table.name}: the {segment}'s angle (column {cols[0]!r}) differs by"
                f" {np.degrees(worst):.0f}° (median) from its {distal} → {proximal} marker line;"
                " expected ≤ 10°: columns of another segment, or another angle convention?"
            )


def load_winter(directory: str | os.PathLike[str] | Traversable | None = None) -> WinterGait:
    """Load Winter's (1990) Appendix A tables A.1-A.6 and the MT5/toe markers.

    Converts to SI (degrees → radians, centimetres → metres), reads the gait events from
    the ``event`` columns of A.2-A.5 (they must agree) and validates every table: each
    needed column present, 106 rows, frames 1..106, finite numbers, magnitudes plausible
    for walking in the expected unit, and every velocity/acceleration column consistent
    with the central-difference derivative of its parent column at 69.9 Hz (this catches a
    column in degrees where radians are expected, or centimetres for metres).

    Args:
        directory: Folder with the files named as in ``humanbody/data/winter1990/``
            (``winter_A1_raw_markers.csv``, ...); ``None`` for the package copy.

    Returns:
        The trial; see [`WinterGait`][humanbody.trial.gait.WinterGait].

    Raises:
        DataError: A file or column missing or malformed; the message names both.
    """
    if directory is None:
        root: Path | Traversable = resources.files("humanbody").joinpath("data", "winter1990")
    else:
        root = Path(directory) if isinstance(directory, str | os.PathLike) else directory
    dt_s = 1.0 / WINTER_SAMPLE_RATE_HZ

    raw_columns = [f"{m}_{c}_cm" for m in MARKER_NAMES for c in "xy"]
    raw = _Table(root, _FILES["raw"], ["time_s", *raw_columns])

    filtered_columns = {m: _kinematic_columns(m, "x", "y") for m in FILTERED_MARKER_NAMES}
    filtered = _Table(
        root,
        _FILES["filtered"],
        ["time_s", *(c for cols in filtered_columns.values() for c in cols)],
        text=("event",),
    )
    for cols in filtered_columns.values():
        _check_chains(filtered, cols, dt_s)

    smoothed_columns = [f"{_SMOOTHED_PREFIX[m]}_{c}_m" for m in ("mt5", "toe") for c in "xy"]
    smoothed = _Table(root, _FILES["smoothed"], ["time_s", *smoothed_columns], frame_column=None)

    segment_columns = {
        s: [
            f"{p}_theta_deg",
            f"{p}_omega_rad_s",
            f"{p}_alpha_rad_s2",
            *_kinematic_columns(f"{p}_com", "x", "y"),
        ]
        for s, p in _SEGMENT_PREFIX.items()
    }
    segments_table = _Table(
        root,
        _FILES["segments"],
        ["time_s", *(c for cols in segment_columns.values() for c in cols)],
        text=("event",),
    )
    for cols in segment_columns.values():
        _check_chains(segments_table, cols, dt_s)

    joint_columns = {
        j: [f"{j}_theta_deg", f"{j}_omega_rad_s", f"{j}_alpha_rad_s2"] for j in JOINT_NAMES
    }
    joints_table = _Table(
        root,
        _FILES["joints"],
        ["time_s", *(c for cols in joint_columns.values() for c in cols)],
        text=("event",),
    )
    for cols in joint_columns.values():
        _check_chains(joints_table, cols, dt_s)

    force_columns = {j: (f"{j}_RX_N", f"{j}_RY_N") for j in JOINT_FORCE_NAMES}
    moment_columns = {j: f"{j}_moment_Nm" for j in JOINT_FORCE_NAMES}
    reactions_table = _Table(
        root,
        _FILES["reactions"],
        [
            "time_s",
            "foot_ground_RX_N",
            "foot_ground_RY_N",
            "ground_CofP_X_m",
            *(c for pair in force_columns.values() for c in pair),
            *moment_columns.values(),
        ],
        text=("event",),
    )

    energy_columns = {
        s: [f"{p}_PE_J", f"{p}_TKE_J", f"{p}_RKE_J", f"{p}_total_J"]
        for s, p in _ENERGY_PREFIX.items()
    }
    energies_table = _Table(
        root,
        _FILES["energies"],
        ["time_s", *(c for cols in energy_columns.values() for c in cols)],
    )

    for table in (
        raw,
        filtered,
        smoothed,
        segments_table,
        joints_table,
        reactions_table,
        energies_table,
    ):
        table.check_time("time_s", dt_s)

    events = _read_events((filtered, segments_table, joints_table, reactions_table))

    markers = {m: filtered.xy(f"{m}_x_m", f"{m}_y_m") for m in FILTERED_MARKER_NAMES}
    for m, prefix in _SMOOTHED_PREFIX.items():
        markers[m] = smoothed.xy(f"{prefix}_x_m", f"{prefix}_y_m")

    grf = reactions_table.xy("foot_ground_RX_N", "foot_ground_RY_N")
    _check_ground_reaction(reactions_table.name, grf)
    cop = np.where(grf[:, 1] != 0.0, reactions_table.si["ground_CofP_X_m"], np.nan)
    _check_segments(segments_table, segment_columns, markers)

    frame = np.arange(1, WINTER_N_FRAMES + 1)
    return WinterGait(
        frame=frame,
        time_s=(frame - 1) * dt_s,
        sample_rate_hz=WINTER_SAMPLE_RATE_HZ,
        body_mass_kg=WINTER_BODY_MASS_KG,
        events=events,
        markers_m=markers,
        marker_velocity_m_s={
            m: filtered.xy(f"{m}_vx_m_s", f"{m}_vy_m_s") for m in FILTERED_MARKER_NAMES
        },
        marker_acceleration_m_s2={
            m: filtered.xy(f"{m}_ax_m_s2", f"{m}_ay_m_s2") for m in FILTERED_MARKER_NAMES
        },
        raw_markers_m={m: raw.xy(f"{m}_x_cm", f"{m}_y_cm") for m in MARKER_NAMES},
        segments={
            s: SegmentKinematics(
                theta_rad=segments_table.si[cols[0]],
                omega_rad_s=segments_table.si[cols[1]],
                alpha_rad_s2=segments_table.si[cols[2]],
                com_m=segments_table.xy(cols[3], cols[6]),
                com_velocity_m_s=segments_table.xy(cols[4], cols[7]),
                com_acceleration_m_s2=segments_table.xy(cols[5], cols[8]),
            )
            for s, cols in segment_columns.items()
        },
        joints={
            j: JointKinematics(*(joints_table.si[c] for c in cols))
            for j, cols in joint_columns.items()
        },
        reactions=Reactions(
            grf_in_world_N=grf,
            cop_x_m=cop,
            joint_force_N={j: reactions_table.xy(*pair) for j, pair in force_columns.items()},
            joint_moment_Nm={j: reactions_table.si[c] for j, c in moment_columns.items()},
        ),
        energies={
            s: SegmentEnergy(*(energies_table.si[c] for c in cols))
            for s, cols in energy_columns.items()
        },
        source=str(root),
    )
