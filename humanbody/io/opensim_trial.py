"""An OpenSim inverse-dynamics setup as a [`Trial`][humanbody.trial.record.Trial].

From the setup file
([`read_inverse_dynamics_setup`][humanbody.io.opensim_setup.read_inverse_dynamics_setup]) the
loader reads what OpenSim's ``InverseDynamicsTool`` reads, and prepares it the same way:

1. the coordinates (.mot/.sto), degrees turned into radians for the rotational coordinates
   when the header says ``inDegrees=yes``, low-passed as OpenSim does when the setup asks
   ([`lowpass_like_opensim`][humanbody.trial.filtering.lowpass_like_opensim]), then
   kept inside the setup's time
   range;
2. the ``.osim`` model posed at every frame with the ``opensim`` package
   ([`compute_osim_poses`][humanbody.io.opensim_model.compute_osim_poses]): hip, knee and ankle
   joint
   centres, heel, toe tip and metatarsophalangeal joint of both legs, and the pelvis's
   orientation; from them the planar model's motion, lengths and sole
   ([`landmarks`][humanbody.trial.landmarks]);
3. the ExternalLoads' force, centre of pressure and free moment on each foot, in ground,
   sampled at the coordinates' times (linear interpolation of the plates' own rate), each
   reaction relative to the measured foot ([`FootPose`][humanbody.trial.record.FootPose]); each
   foot's events from its own vertical force at the plates' rate (threshold 20 N);
4. on a treadmill (the feet move backwards while flat on the belts), everything is
   expressed in the frame moving with the belts: a Galilean change of frame, which leaves
   every force and moment as it is and makes the feet stand still while loaded, as the
   contact law's touchdown anchors assume (``notes["belt_velocity_m_s"]``);
5. optionally reference joint moments: OpenSim's own output for the setup (a storage with
   ``hip_flexion_r_moment``, ``knee_angle_r_moment``, ``ankle_angle_r_moment`` and ``_l``).

Body inertials: Dumas (2007) scaled to the subject (mass from the model, segment lengths
from the posed joint centres, stature estimated from the legs' lengths), or with
``bsip="model"`` the model's own leg segments (femur; tibia; talus + calcaneus + toes),
expressed in this package's segment frames at the model's default pose.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .._validate import one_of
from ..exceptions import DataError, InputError
from ..model.anthropometry import (
    REFERENCE_HEIGHT_M,
    SegmentInertia,
    Subject,
    load_dumas_table,
)
from ..model.load import load_model
from ..trial.filtering import lowpass_like_opensim
from ..trial.foot_events import (
    DEFAULT_EVENT_THRESHOLD_N,
    DEFAULT_MIN_PHASE_S,
    FootEvents,
    detect_foot_events,
)
from ..trial.landmarks import (
    compute_foot_geometry,
    compute_segment_lengths,
    compute_segment_pitches,
    trajectory_from_landmarks,
)
from ..trial.record import SIDES, FootPose, FootReaction, Trial
from .opensim_model import compute_osim_inertials, compute_osim_poses, read_osim_info
from .opensim_setup import (
    InverseDynamicsSetup,
    check_external_loads_columns,
    read_external_loads,
    read_inverse_dynamics_setup,
)
from .storage import Storage, read_storage

__all__ = [
    "BSIP_CHOICES",
    "OPENSIM_MOMENT_COLUMNS",
    "load_opensim_trial",
    "moments_from_storage",
    "opensim_moment_column",
]

BSIP_CHOICES = ("dumas2007", "winter1990", "model")
OPENSIM_MOMENT_COLUMNS = {
    f"{side}_{joint}": f"{coordinate}_{side[0]}_moment"
    for side in SIDES
    for joint, coordinate in (
        ("hip", "hip_flexion"),
        ("knee", "knee_angle"),
        ("ankle", "ankle_angle"),
    )
}
"""This package's joint → OpenSim's generalized-force column (gait2354/2392, Rajagopal). The signs
agree: hip flexion, knee extension and ankle dorsiflexion are positive in both (every sagittal
joint here turns about +Z, and OpenSim's knee_angle is + in extension)."""
FOOT_BODIES = {side: tuple(f"{b}_{side[0]}" for b in ("talus", "calcn", "toes")) for side in SIDES}
"""Bodies of each foot, by OpenSim's usual names (gait2354, gait2392, Rajagopal 2015)."""
# A walking joint angle stays within ±180°; a column declared in radians whose values reach
# 4 rad (229°) is degrees.
_MAX_PLAUSIBLE_RAD = 4.0
# Force data must cover the kinematics to within a fraction of one plate sample.
_COVER_TOL_S = 1e-6


def opensim_moment_column(joint: str) -> str:
    """OpenSim's column name of a joint's moment (``right_knee`` → ``knee_angle_r_moment``)."""
    one_of("joint", joint, tuple(OPENSIM_MOMENT_COLUMNS))
    return OPENSIM_MOMENT_COLUMNS[joint]


def moments_from_storage(
    time_s: np.ndarray, labels: tuple[str, ...], values: np.ndarray, at_s: np.ndarray, source: str
) -> dict[str, np.ndarray]:
    """Sagittal joint moments [N·m] from an OpenSim generalized-force table, at ``at_s``."""
    out = {}
    for joint, column in OPENSIM_MOMENT_COLUMNS.items():
        if column not in labels:
            raise DataError(f"{source}: no column {column!r} (the {joint} moment)")
        out[joint] = np.interp(at_s, time_s, values[:, labels.index(column)])
    if at_s[0] < time_s[0] - _COVER_TOL_S or at_s[-1] > time_s[-1] + _COVER_TOL_S:
        raise DataError(
            f"{source} covers {time_s[0]:.4f}–{time_s[-1]:.4f} s, the trial"
            f" {at_s[0]:.4f}–{at_s[-1]:.4f} s"
        )
    return out


def _coordinates(setup: InverseDynamicsSetup, info) -> tuple[np.ndarray, list[str], np.ndarray]:
    storage = read_storage(setup.coordinates_file)
    source = str(setup.coordinates_file)
    names = [label for label in storage.labels if label in info.coordinates]
    unknown = [label for label in storage.labels if label not in info.coordinates]
    if not names:
        raise DataError(
            f"{source}: none of its columns {list(storage.labels)[:6]}... is a coordinate of"
            f" the model {setup.model_file} (coordinates: {list(info.coordinates)[:8]}...)"
        )
    if unknown and len(unknown) == len(storage.labels):
        raise DataError(f"{source}: columns {unknown} are not coordinates of the model")
    values = np.column_stack([storage.column(label) for label in names])
    rotational = np.array([label in info.rotational for label in names])
    if storage.in_degrees:
        values[:, rotational] = np.radians(values[:, rotational])
    elif rotational.any():
        peak = np.abs(values[:, rotational]).max(axis=0)
        worst = int(np.argmax(peak))
        if peak[worst] > _MAX_PLAUSIBLE_RAD:
            label = np.array(names)[rotational][worst]
            raise DataError(
                f"{source}: column {label!r} reaches {peak[worst]:.1f}, declared in radians"
                f" (inDegrees=no): no walking joint turns {np.degrees(peak[worst]):.0f}°;"
                " if the values are degrees, say inDegrees=yes in the header"
            )
    time = np.asarray(storage.time_s, dtype=float)
    if setup.lowpass_cutoff_hz is not None:
        values = lowpass_like_opensim(time, values, setup.lowpass_cutoff_hz)
    start, end = setup.time_range_s
    rows = (time >= start - 1e-9) & (time <= end + 1e-9)
    if rows.sum() < 4:
        raise DataError(
            f"{source}: {int(rows.sum())} rows inside the setup's time range"
            f" {start:g}–{end:g} s (the file covers {time[0]:g}–{time[-1]:g} s); need >= 4"
        )
    return time[rows], names, values[rows]


def _side_of(body: str, bodies: tuple[str, ...], source: str, force: str) -> str:
    if body not in bodies:
        raise DataError(
            f"{source}: force {force!r} is applied to body {body!r}, which the model lacks"
            f" (bodies: {', '.join(bodies)})"
        )
    for side, names in FOOT_BODIES.items():
        if body in names:
            return side
    raise DataError(
        f"{source}: force {force!r} is applied to {body!r}, not a foot body"
        f" ({', '.join(n for names in FOOT_BODIES.values() for n in names)})"
    )


def _reactions(
    setup: InverseDynamicsSetup, info, time_s: np.ndarray
) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Per foot: force, CoP and moment at ``time_s``; and (time, vertical force) at the
    plates' own rate over the trial, for the events."""
    if setup.external_loads_file is None:
        raise DataError(f"{setup.source}: the setup has no external_loads_file")
    loads = read_external_loads(setup.external_loads_file)
    source = str(setup.external_loads_file)
    if loads.data_file is None:
        raise DataError(f"{source}: no <datafile> with the force data")
    data: Storage = read_storage(loads.data_file)
    check_external_loads_columns(loads, data)
    plate_time = np.asarray(data.time_s, dtype=float)
    if plate_time[0] > time_s[0] + _COVER_TOL_S or plate_time[-1] < time_s[-1] - _COVER_TOL_S:
        raise DataError(
            f"{loads.data_file}: the force data cover {plate_time[0]:g}–{plate_time[-1]:g} s,"
            f" the kinematics {time_s[0]:g}–{time_s[-1]:g} s; the forces must cover them"
        )
    inside = (plate_time >= time_s[0] - _COVER_TOL_S) & (plate_time <= time_s[-1] + _COVER_TOL_S)
    sums = {s: {"force": 0.0, "moment": 0.0, "cop_weighted": 0.0, "n": 0} for s in SIDES}
    raw = {s: np.zeros(int(inside.sum())) for s in SIDES}
    for spec in loads.forces:
        side = _side_of(spec.applied_to_body, info.bodies, source, spec.name)
        for frame, what in (
            (spec.force_expressed_in_body, "force"),
            (spec.point_expressed_in_body, "point"),
        ):
            if frame != "ground":
                raise DataError(
                    f"{source}: force {spec.name!r} has its {what} expressed in {frame!r};"
                    " humanbody reads forces and points expressed in ground only"
                )
        force = np.column_stack([data.column(c) for c in spec.force_labels()])
        point = np.column_stack([data.column(c) for c in spec.point_labels()])
        torque = (
            np.column_stack([data.column(c) for c in spec.torque_labels()])
            if spec.torque_labels()
            else np.zeros_like(force)
        )
        raw[side] += force[inside, 1]
        resampled = [
            np.column_stack([np.interp(time_s, plate_time, x[:, k]) for k in range(3)])
            for x in (force, point, torque)
        ]
        f, p, m = resampled
        entry = sums[side]
        entry["force"] = entry["force"] + f
        # Several plates under one foot: the combined centre of pressure weights each by
        # its vertical force; their free moments add.
        entry["cop_weighted"] = entry["cop_weighted"] + p * np.maximum(f[:, 1:2], 0.0)
        entry["moment"] = entry["moment"] + m
        entry["n"] += 1
    missing = [s for s in SIDES if sums[s]["n"] == 0]
    if missing:
        raise DataError(f"{source}: no force is applied to the {' or '.join(missing)} foot")
    out = {}
    for side in SIDES:
        entry = sums[side]
        force = np.asarray(entry["force"], dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            cop = entry["cop_weighted"] / np.maximum(force[:, 1:2], 0.0)
        unloaded = force[:, 1] <= 1.0
        cop[unloaded] = np.nan
        out[side] = {"force": force, "cop": cop, "moment": np.asarray(entry["moment"], float)}
    events_input = {s: (plate_time[inside], raw[s]) for s in SIDES}
    return out, events_input


def _scs_inertia(
    segment, origin: np.ndarray, axes_in_ground: np.ndarray, name: str, length: float
) -> SegmentInertia:
    """A segment's inertial in a frame given by its origin and axes (columns) in ground."""
    com = axes_in_ground.T @ (segment.com_in_ground_m - origin)
    inertia = axes_in_ground.T @ segment.inertia_about_com_in_ground_kg_m2 @ axes_in_ground
    return SegmentInertia(name, float(segment.mass_kg), com, 0.5 * (inertia + inertia.T), length)


def _frame(y_axis: np.ndarray | None = None, x_axis: np.ndarray | None = None) -> np.ndarray:
    """Right-handed axes (columns) with the given Y (or X) and Z as close to ground Z."""
    z = np.array([0.0, 0.0, 1.0])
    if y_axis is not None:
        y = y_axis / np.linalg.norm(y_axis)
        z = z - (z @ y) * y
        z /= np.linalg.norm(z)
        return np.column_stack([np.cross(y, z), y, z])
    x = x_axis / np.linalg.norm(x_axis)
    z = z - (z @ x) * x
    z /= np.linalg.norm(z)
    return np.column_stack([x, np.cross(z, x), z])


def _model_leg_inertias(model_file: Path) -> dict[str, SegmentInertia]:
    """The .osim model's right leg in this package's segment frames (module docstring)."""
    inertials = compute_osim_inertials(model_file)
    mark, seg = inertials.landmarks_in_ground_m, inertials.segments
    hip, knee, ankle = (mark[f"right_{k}"] for k in ("hip", "knee", "ankle"))
    heel, toe = mark["right_heel"], mark["right_toe"]
    return {
        "thigh": _scs_inertia(seg["right_thigh"], hip, _frame(hip - knee), "thigh", 0.0),
        "shank": _scs_inertia(seg["right_shank"], knee, _frame(knee - ankle), "shank", 0.0),
        "foot": _scs_inertia(seg["right_foot"], ankle, _frame(x_axis=toe - heel), "foot", 0.0),
    }


def _stature_m(sex: str, lengths: Mapping[str, float]) -> float:
    """Stature scaled from the legs: the Dumas mean stature × (thigh + shank) / the means'."""
    table = load_dumas_table(sex)
    reference = table["thigh"].mean_length_m + table["shank"].mean_length_m
    return REFERENCE_HEIGHT_M[sex] * (lengths["thigh"] + lengths["shank"]) / reference


_FLAT_FOOT_FRACTIONS = (0.25, 0.45)
"""The part of each stance, as fractions of it, where the foot is flat on the floor: after the
loading response, before the heel rises (Perry's mid-stance, 10–30 % of the cycle, is 1/6 to 1/2
of a 60 % stance)."""


def _flat_frames(events, time_s: np.ndarray) -> dict[str, np.ndarray]:
    """Per side, the frames of the flat part of each complete stance (bool, (n,))."""
    out = {}
    for side in SIDES:
        flat = np.zeros(time_s.shape[0], dtype=bool)
        strikes, offs = events[side].heel_strike_s, events[side].toe_off_s
        for strike in strikes:
            later = offs[offs > strike]
            if later.size:
                a, b = strike + np.array(_FLAT_FOOT_FRACTIONS) * (later[0] - strike)
                flat |= (time_s >= a) & (time_s <= b)
        out[side] = flat
    return out


_BELT_SPEED_MIN_M_S = 0.2
"""A foot flat on the ground that moves faster than this is on a moving belt: walking overground, a
flat foot's ankle moves by a few cm/s at most."""


def _belt_velocity(
    landmarks: Mapping[str, np.ndarray], flat: Mapping[str, np.ndarray], time_s: np.ndarray
) -> float:
    """The belts' velocity [m/s] (0 overground): the median forward velocity of the ankles
    while their feet are flat on the ground."""
    speeds = [
        np.gradient(np.asarray(landmarks[f"{side}_ankle"])[:, 0], time_s)[flat[side]]
        for side in SIDES
    ]
    speeds = np.concatenate(speeds)
    if speeds.size < 2:
        return 0.0
    velocity = float(np.median(speeds))
    return velocity if abs(velocity) > _BELT_SPEED_MIN_M_S else 0.0


def _to_belt_frame(
    landmarks: dict, reactions: Mapping[str, dict], belt_m_s: float, time_s: np.ndarray
) -> None:
    """Express every point in the frame moving with the belts (x − v·(t − t₀)): a Galilean
    change of frame, so forces, moments and the joint moments they make are unchanged,
    and the feet stand still while on the belts, as overground (the contact law's anchors
    need that)."""
    shift = belt_m_s * (time_s - time_s[0])
    for key, value in landmarks.items():
        moved = np.array(value, dtype=float)
        moved[:, 0] -= shift
        landmarks[key] = moved
    for reaction in reactions.values():
        reaction["cop"] = np.array(reaction["cop"], dtype=float)
        reaction["cop"][:, 0] -= shift


def _flat_foot(
    landmarks: Mapping[str, np.ndarray],
    reactions: Mapping[str, Mapping[str, np.ndarray]],
    flat_frames: Mapping[str, np.ndarray],
) -> tuple[dict[str, float], float | None]:
    """Where the sole is, from the feet standing flat on the plates: per side the angle of
    the heel → toe line above the floor, and the ankle's height above the floor (the
    centre of pressure's height, the plates' surface), medians over each stance's flat
    part."""
    angles, heights = {}, []
    for side in SIDES:
        heel = np.asarray(landmarks[f"{side}_heel"])[:, :2]
        toe = np.asarray(landmarks[f"{side}_toe"])[:, :2]
        ankle = np.asarray(landmarks[f"{side}_ankle"])[:, :2]
        floor = reactions[side]["cop"][:, 1]
        flat = flat_frames[side] & np.isfinite(floor)
        if flat.sum() < 2:
            continue
        line = np.arctan2(toe[flat, 1] - heel[flat, 1], toe[flat, 0] - heel[flat, 0])
        angles[side] = float(np.median(line))
        heights.append(ankle[flat, 1] - floor[flat])
    height = float(np.median(np.concatenate(heights))) if heights else None
    # A foot without a complete stance in the trial takes the other's (mirror images), or
    # none (the heel → toe line is the sole).
    fallback = float(np.mean(list(angles.values()))) if angles else 0.0
    return {side: angles.get(side, fallback) for side in SIDES}, height


def _floor_height(reactions: Mapping[str, Mapping[str, np.ndarray]]) -> float:
    """The plates' surface: the median height of both feet's centres of pressure [m]."""
    heights = np.concatenate([reactions[s]["cop"][:, 1] for s in SIDES])
    heights = heights[np.isfinite(heights)]
    return float(np.median(heights)) if heights.size else 0.0


def _cycle_pct(time_s: np.ndarray, strikes: np.ndarray) -> np.ndarray:
    if strikes.size >= 2:
        return 100.0 * (time_s - strikes[0]) / (strikes[1] - strikes[0])
    return 100.0 * (time_s - time_s[0]) / (time_s[-1] - time_s[0])


def _foot_events(
    setup, plate_force: dict, time_s: np.ndarray, threshold_N: float, min_phase_s: float
) -> dict[str, FootEvents]:
    """Each foot's events from its plate's vertical force; a foot never loaded is refused
    (its reaction is unknown, not zero)."""
    events = {
        side: detect_foot_events(
            *plate_force[side], threshold_N=threshold_N, min_duration_s=min_phase_s
        )
        for side in SIDES
    }
    for side in SIDES:
        e = events[side]
        if not (e.heel_strike_s.size or e.toe_off_s.size or e.initially_loaded):
            raise DataError(
                f"{setup.external_loads_file}: the {side} foot's vertical force never exceeds"
                f" {threshold_N:g} N in {time_s[0]:g}–{time_s[-1]:g} s; humanbody needs"
                " each foot's measured reaction over a stance (a foot off the plates has an"
                " unknown, not a zero, reaction)"
            )
    return events


def load_opensim_trial(
    setup_path: str | os.PathLike[str],
    *,
    bsip: str = "dumas2007",
    sex: str = "male",
    height_m: float | None = None,
    name: str | None = None,
    reference_moments: str | os.PathLike[str] | None = None,
    event_threshold_N: float = DEFAULT_EVENT_THRESHOLD_N,
    min_phase_s: float = DEFAULT_MIN_PHASE_S,
    treadmill: str = "auto",
) -> Trial:
    """A trial from an OpenSim InverseDynamicsTool setup (module docstring).

    Args:
        setup_path: The setup .xml; its paths are relative to its folder.
        bsip: Body inertials: ``"dumas2007"`` (default), ``"winter1990"`` (the legs') or
            ``"model"`` (the .osim model's own legs).
        sex: Which Dumas table scales the subject (the .osim does not say).
        height_m: Stature [m]; default estimated from the legs' lengths.
        name: The trial's label; default the setup's ``name``.
        reference_moments: An OpenSim generalized-force storage (.sto) to compare with;
            default the setup's own output file if it exists in the setup's results
            directory or beside the setup, else none.
        event_threshold_N: Vertical force threshold of the events [N].
        min_phase_s: Shortest contact or swing that makes events [s].
        treadmill: ``"auto"`` (default): when the feet move backwards while flat on the
            ground (a treadmill's belts), express the trial in the belts' frame (module
            docstring); ``"no"``: keep the lab frame.

    Returns:
        The trial, with ``notes``: the largest distance between the two hips' sagittal
        projections, the planar chain's largest ankle error, the filter's cutoff.

    Raises:
        InputError: A setup that names files that do not exist, a bad argument.
        DataError: Malformed or inconsistent files (each message names the file and the
            row or column).
        MissingDependencyError: ``opensim`` is not installed.
    """
    one_of("bsip", bsip, BSIP_CHOICES)
    setup = read_inverse_dynamics_setup(setup_path)
    info = read_osim_info(setup.model_file)
    time_s, names, values = _coordinates(setup, info)
    poses = compute_osim_poses(setup.model_file, names, values)
    landmarks = dict(poses.landmarks_in_ground_m)
    # The planar pelvis carries the lumped upper body (two thirds of the mass) rigidly, so
    # it is turned like the trunk: the torso's orientation where the model has one (its
    # lumbar joint bends 18-20° on subject01), else the pelvis's. The hips stay where they
    # were measured either way.
    trunk = poses.torso_rotation_in_ground
    rotation = np.asarray(trunk if trunk is not None else poses.pelvis_rotation_in_ground)
    pelvis_pitch = np.arctan2(rotation[:, 1, 0], rotation[:, 0, 0])
    lengths = compute_segment_lengths(landmarks)
    reactions, plate_force = _reactions(setup, info, time_s)
    events = _foot_events(setup, plate_force, time_s, event_threshold_N, min_phase_s)
    one_of("treadmill", treadmill, ("auto", "no"))
    flat = _flat_frames(events, time_s)
    belt = _belt_velocity(landmarks, flat, time_s) if treadmill == "auto" else 0.0
    if belt != 0.0:
        _to_belt_frame(landmarks, reactions, belt, time_s)
    sole_angles, ankle_height = _flat_foot(landmarks, reactions, flat)
    foot = compute_foot_geometry(
        landmarks, sole_line_angle_rad=sole_angles, ankle_height_m=ankle_height
    )
    label = name or setup.name or Path(setup_path).stem
    safe = "".join(c if c.isalnum() or c in "_-" else "_" for c in label) or "trial"
    subject = Subject(
        sex,
        info.body_mass_kg,
        height_m if height_m is not None else _stature_m(sex, lengths),
        segment_lengths_m=lengths,
        foot=foot,
        name=safe,
        bsip=bsip,
        leg_inertias=_model_leg_inertias(setup.model_file) if bsip == "model" else None,
    )
    body = load_model(subject)
    trajectory, diagnostics = trajectory_from_landmarks(
        body,
        time_s,
        landmarks,
        pelvis_pitch,
        cycle_pct=_cycle_pct(time_s, events["right"].heel_strike_s),
        sole_line_angle_rad=sole_angles,
    )
    pitch = compute_segment_pitches(landmarks, sole_angles)
    foot_reactions = {
        side: FootReaction(
            reactions[side]["force"],
            reactions[side]["cop"],
            reactions[side]["moment"],
            FootPose(np.asarray(landmarks[f"{side}_ankle"])[:, :2], pitch[f"{side}_foot"]),
        )
        for side in SIDES
    }
    moments, reference_name = _reference(setup, reference_moments, time_s)
    return Trial(
        name=safe,
        subject=subject,
        trajectory=trajectory,
        reactions=foot_reactions,
        events=events,
        reference_moments_Nm=moments,
        reference_name=reference_name,
        source=str(setup.source),
        notes={
            **diagnostics,
            "lowpass_cutoff_hz": setup.lowpass_cutoff_hz,
            "ankle_height_m": foot.ankle_height_m,
            "floor_height_m": _floor_height(reactions),
            "belt_velocity_m_s": belt,
            **{f"sole_line_angle_{k}_rad": v for k, v in sole_angles.items()},
            "model_file": str(setup.model_file),
            "bsip": bsip,
        },
    )


def _reference(
    setup: InverseDynamicsSetup, path: str | os.PathLike[str] | None, time_s: np.ndarray
) -> tuple[dict[str, np.ndarray] | None, str]:
    if path is None:
        folder = Path(setup.source).parent if setup.source else Path.cwd()
        candidates = [setup.results_directory / setup.output_gen_force_file]
        candidates.append(folder / setup.output_gen_force_file)
        found = [c for c in candidates if c.is_file()]
        if not found:
            return None, ""
        path = found[0]
    path = Path(path)
    if not path.is_file():
        raise InputError(f"reference_moments {str(path)!r} does not exist")
    storage = read_storage(path)
    moments = moments_from_storage(
        np.asarray(storage.time_s),
        tuple(storage.labels),
        np.asarray(storage.values),
        time_s,
        str(path),
    )
    return moments, f"OpenSim inverse dynamics ({path.name})"
