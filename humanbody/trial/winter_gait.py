"""Winter's (1990) normal walking trial as value types: tables A.1-A.6 in SI units.

Source: D. A. Winter, *Biomechanics and Motor Control of Human Movement*, 2nd ed., Wiley,
1990, Appendix A (tables A.1-A.6): one subject (56.7 kg), right side, sagittal plane, 106
frames at 69.9 Hz. The package copy and its provenance are described in
``humanbody/data/README.md``; [`load_winter`][humanbody.io.winter_tables.load_winter] reads it
into a [`WinterGait`][humanbody.trial.winter_gait.WinterGait].

Everything is in SI units and time-major (one row per frame): angles in [rad], lengths in
[m], forces in [N], moments in [N·m]. The lab frame is Winter's: x forward (walking
direction), y up, counter-clockwise positive seen from the subject's right (+z to the right),
which is the world frame of the project. Only the right leg was measured; the left leg
follows by bilateral symmetry ([`shift_half_stride`][humanbody.trial.cycle.shift_half_stride]).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from dataclasses import fields as dataclass_fields
from types import MappingProxyType

import numpy as np

from .._validate import finite_array, positive_float, readonly_array, readonly_map
from ..exceptions import InputError
from .phases import GaitEvents, GaitPhases, compute_cycle_pct

__all__ = [
    "FILTERED_MARKER_NAMES",
    "JOINT_FORCE_NAMES",
    "JOINT_NAMES",
    "MARKER_NAMES",
    "SEGMENT_NAMES",
    "WINTER_BODY_MASS_KG",
    "WINTER_N_FRAMES",
    "WINTER_SAMPLE_RATE_HZ",
    "JointKinematics",
    "Reactions",
    "SegmentEnergy",
    "SegmentKinematics",
    "WinterGait",
]

WINTER_SAMPLE_RATE_HZ = 69.9
"""Frame rate of Winter's trial [Hz] (Appendix A)."""

WINTER_BODY_MASS_KG = 56.7
"""Body mass of Winter's subject [kg] (A.6 potential energies equal m·g·y with it)."""

WINTER_N_FRAMES = 106
"""Number of frames of every Appendix A table except A.7."""

MARKER_NAMES = ("ribcage", "hip", "knee", "fibula", "ankle", "heel", "mt5", "toe")
"""Winter's markers, proximal to distal (tables A.1 and A.2)."""
FILTERED_MARKER_NAMES = MARKER_NAMES[:6]
"""The markers of table A.2 (with velocities and accelerations)."""
SEGMENT_NAMES = ("foot", "leg", "thigh", "half_hat")
"""The segments of tables A.3 and A.6."""
JOINT_NAMES = ("ankle", "knee", "hip")
"""The joints of table A.4."""
JOINT_FORCE_NAMES = ("foot_ankle", "leg_ankle", "leg_knee", "thigh_knee", "thigh_hip")
"""The segment ends of table A.5's joint forces and moments (segment_joint)."""


def _store_readonly(obj: object, names: Sequence[str], shape: tuple) -> None:
    """Store each named field of a frozen dataclass as a read-only finite array of ``shape``."""
    for name in names:
        value = finite_array(name, getattr(obj, name), shape)
        object.__setattr__(obj, name, readonly_array(value))


def _check_map(
    field_name: str, items: Mapping[str, object], keys: Sequence[str], shape: tuple
) -> dict[str, np.ndarray]:
    missing = [k for k in keys if k not in items]
    if missing:
        raise InputError(f"{field_name} lacks {missing}; it needs the keys {list(keys)}")
    return {k: finite_array(f"{field_name}[{k!r}]", v, shape) for k, v in items.items()}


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
        _store_readonly(self, ("theta_rad", "omega_rad_s", "alpha_rad_s2"), (n,))
        _store_readonly(self, ("com_m", "com_velocity_m_s", "com_acceleration_m_s2"), (n, 2))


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
        _store_readonly(self, ("theta_rad", "omega_rad_s", "alpha_rad_s2"), (n,))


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
        _store_readonly(self, ("potential_J", "translational_J", "rotational_J", "total_J"), (n,))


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


@dataclass(frozen=True, eq=False)
class WinterGait:
    """Winter's (1990) Appendix A walking trial in SI units, one row per frame.

    Built by [`load_winter`][humanbody.io.winter_tables.load_winter], which reads and checks
    the tables.

    Examples:
        >>> from humanbody.io.winter_tables import load_winter
        >>> gait = load_winter()
        >>> gait.n_frames, gait.events.right_heel_contact_frames
        (106, (28, 97))
        >>> gait.time_s[gait.stride_slice].shape, round(gait.measured_phases.stance_pct, 2)
        ((70,), 60.87)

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
