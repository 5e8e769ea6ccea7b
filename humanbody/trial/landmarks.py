"""The planar model's motion and the subject's lengths from joint centres and foot
landmarks seen in the sagittal plane.

Input, per frame, in the world (X forward, Y up; the sagittal plane is the world's XY):
the hip, knee and ankle joint centres of each leg, the heel and the toe tip, the
metatarsophalangeal joint, and the pelvis's pitch.

* **Segment pitches.** A thigh or shank SCS has its Y axis from the distal to the proximal
  joint centre (Dumas 2007), so its pitch is the angle of that line in the plane − 90°.
  The foot SCS of this package has its X axis along the sole (heel → toe,
  [`FootGeometry`][humanbody.model.anthropometry.FootGeometry]), so the foot's pitch is the angle
  of the heel → toe line.
* **The two hips.** The planar model has one hip point for both legs; in a 3-D trial the
  two hip centres project to different sagittal points as the pelvis tilts, lists and
  turns. The model's hip is their midpoint, and each leg hangs from it at its own measured
  angles, so each leg's chain is displaced by half the hips' separation (reported as
  ``hip_separation_m``); the measured reactions are applied relative to the measured feet
  ([`FootPose`][humanbody.trial.record.FootPose]), so the lever arms about the joints do not carry
  that displacement.
* **Lengths.** Thigh and shank lengths are the medians over the frames of the projected
  joint-centre distances, so that the planar chain reaches where the projected joints
  were; the foot length is the median ankle → metatarsophalangeal distance (3-D).
* **Derivatives.** q is a smooth function of (filtered) coordinates; v and a are the first
  and second derivatives of quintic interpolating splines through q's components (angles
  unwrapped; the root's origin in the world, then v = Rᵀ ṗ, a = Rᵀ (p̈ − ω S ṗ) in the
  pelvis frame, Pinocchio's convention for the planar joint), as OpenSim's inverse
  dynamics differentiates its coordinates with quintic splines.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.interpolate import make_interp_spline

from .._validate import finite_array
from ..exceptions import DataError, InputError
from ..model.anthropometry import FootGeometry
from ..model.load import BodyModel
from .trajectory import Trajectory, planar_root_motion

__all__ = [
    "LANDMARKS",
    "compute_foot_geometry",
    "compute_segment_lengths",
    "compute_segment_pitches",
    "trajectory_from_landmarks",
]

SIDES = ("right", "left")
#: Per-side landmarks needed, in the world's sagittal plane (x, y).
LANDMARKS = ("hip", "knee", "ankle", "heel", "toe", "mtp")


def _check_landmarks(landmarks_m: Mapping[str, np.ndarray]) -> int:
    n = None
    for side in SIDES:
        for name in LANDMARKS:
            key = f"{side}_{name}"
            if key not in landmarks_m:
                raise InputError(f"landmarks_m needs {key!r}; has {sorted(landmarks_m)}")
            value = finite_array(f"landmarks_m[{key!r}]", landmarks_m[key])
            if value.ndim != 2 or value.shape[1] not in (2, 3):
                raise InputError(
                    f"landmarks_m[{key!r}] must be (n, 2) or (n, 3), got {value.shape}"
                )
            if n is not None and value.shape[0] != n:
                raise InputError(f"landmarks_m[{key!r}] has {value.shape[0]} frames, others {n}")
            n = value.shape[0]
    return int(n or 0)


def _xy(landmarks_m: Mapping[str, np.ndarray], key: str) -> np.ndarray:
    return np.asarray(landmarks_m[key], dtype=float)[:, :2]


def _angle(vector: np.ndarray) -> np.ndarray:
    return np.arctan2(vector[:, 1], vector[:, 0])


def _sole_angles(sole_line_angle_rad: Mapping[str, float] | None) -> dict[str, float]:
    given = dict(sole_line_angle_rad or {})
    return {side: float(given.get(side, 0.0)) for side in SIDES}


def compute_segment_pitches(
    landmarks_m: Mapping[str, np.ndarray],
    sole_line_angle_rad: Mapping[str, float] | None = None,
) -> dict[str, np.ndarray]:
    """World pitch [rad] of each leg's thigh, shank and foot SCS per frame (unwrapped).

    Args:
        landmarks_m: The landmarks (module docstring).
        sole_line_angle_rad: Per side, the angle of the heel → toe line above the sole
            (foot SCS X) [rad]; default 0 (the two points lie on the sole).
    """
    _check_landmarks(landmarks_m)
    angles = _sole_angles(sole_line_angle_rad)
    out = {}
    for side in SIDES:
        hip, knee, ankle = (_xy(landmarks_m, f"{side}_{k}") for k in ("hip", "knee", "ankle"))
        heel, toe = _xy(landmarks_m, f"{side}_heel"), _xy(landmarks_m, f"{side}_toe")
        out[f"{side}_thigh"] = np.unwrap(_angle(hip - knee) - np.pi / 2)
        out[f"{side}_shank"] = np.unwrap(_angle(knee - ankle) - np.pi / 2)
        out[f"{side}_foot"] = np.unwrap(_angle(toe - heel) - angles[side])
    return out


def compute_segment_lengths(landmarks_m: Mapping[str, np.ndarray]) -> dict[str, float]:
    """Thigh, shank and foot lengths [m] (module docstring), the mean of the two legs."""
    _check_landmarks(landmarks_m)
    lengths = {"thigh": [], "shank": [], "foot": []}
    for side in SIDES:
        hip, knee, ankle = (_xy(landmarks_m, f"{side}_{k}") for k in ("hip", "knee", "ankle"))
        lengths["thigh"].append(np.median(np.linalg.norm(hip - knee, axis=1)))
        lengths["shank"].append(np.median(np.linalg.norm(knee - ankle, axis=1)))
        mtp = np.asarray(landmarks_m[f"{side}_mtp"], dtype=float)
        ankle_3d = np.asarray(landmarks_m[f"{side}_ankle"], dtype=float)
        lengths["foot"].append(np.median(np.linalg.norm(mtp - ankle_3d, axis=1)))
    return {k: float(np.mean(v)) for k, v in lengths.items()}


def compute_foot_geometry(
    landmarks_m: Mapping[str, np.ndarray],
    *,
    sole_line_angle_rad: Mapping[str, float] | None = None,
    ankle_height_m: float | None = None,
) -> FootGeometry:
    """The sole in the foot SCS from the ankle, heel, metatarsophalangeal joint and toe
    (medians over frames and both feet): X along the sole (the heel → toe line turned by
    ``sole_line_angle_rad``), the along-sole distances from the ankle, and the ankle's
    height above the sole: ``ankle_height_m`` when the floor is known (e.g. from a flat
    foot's stance on a force plate), else its distance from the heel → toe line."""
    _check_landmarks(landmarks_m)
    angles = _sole_angles(sole_line_angle_rad)
    values = {"height": [], "heel": [], "ball": [], "toe": []}
    for side in SIDES:
        ankle, heel, toe, mtp = (
            _xy(landmarks_m, f"{side}_{k}") for k in ("ankle", "heel", "toe", "mtp")
        )
        line = _angle(toe - heel) - angles[side]
        axis = np.stack([np.cos(line), np.sin(line)], axis=1)
        normal = np.stack([-axis[:, 1], axis[:, 0]], axis=1)

        def along(point: np.ndarray, a=ankle, u=axis) -> np.ndarray:
            return np.sum((point - a) * u, axis=1)

        values["height"].append(np.sum((ankle - heel) * normal, axis=1))
        values["heel"].append(-along(heel))
        values["ball"].append(along(mtp))
        values["toe"].append(along(toe))
    medians = {k: float(np.median(np.concatenate(v))) for k, v in values.items()}
    if ankle_height_m is not None:
        medians["height"] = float(ankle_height_m)
    try:
        return FootGeometry(medians["height"], medians["heel"], medians["ball"], medians["toe"])
    except InputError as error:
        raise DataError(
            f"the foot landmarks do not make a foot (heel behind, toe ahead of the ankle,"
            f" the ankle above the heel → toe line): {error}"
        ) from None


def _spline_derivatives(time_s: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    k = 5 if time_s.shape[0] > 5 else 3
    spline = make_interp_spline(time_s, values, k=k, axis=0)
    return spline.derivative(1)(time_s), spline.derivative(2)(time_s)


def trajectory_from_landmarks(
    body: BodyModel,
    time_s: object,
    landmarks_m: Mapping[str, np.ndarray],
    pelvis_pitch_rad: object,
    *,
    cycle_pct: object | None = None,
    sole_line_angle_rad: Mapping[str, float] | None = None,
) -> tuple[Trajectory, dict[str, float]]:
    """q, v and a of the planar model from per-frame landmarks (module docstring).

    Args:
        body: A planar model (`humanbody.load_model`), built with the lengths the
            landmarks give
            ([`compute_segment_lengths`][humanbody.trial.landmarks.compute_segment_lengths]).
        time_s: Frame times [s], (n,), strictly increasing.
        landmarks_m: ``{side}_{hip,knee,ankle,heel,toe,mtp}`` → world positions [m],
            (n, 2) or (n, 3) (only x and y are used).
        pelvis_pitch_rad: The pelvis SCS's rotation about +Z [rad], (n,).
        cycle_pct: Percent of the gait cycle of each frame; default time as a percent of
            the record (0 → 100).
        sole_line_angle_rad: As
            [`compute_segment_pitches`][humanbody.trial.landmarks.compute_segment_pitches].
    Returns:
        The trajectory (with the links' world pitches) and diagnostics:
        ``hip_separation_max_m`` (the largest distance between the two hips' projections)
        and ``chain_ankle_error_max_m`` (the largest distance between a model ankle and
        the measured one relative to its own hip: what the fixed lengths cost).
    """
    if not isinstance(body, BodyModel) or body.base != "planar":
        raise InputError("body must be a planar humanbody BodyModel (load_model(..., 'planar'))")
    n = _check_landmarks(landmarks_m)
    time = finite_array("time_s", time_s, (n,))
    if n < 4 or np.any(np.diff(time) <= 0.0):
        raise InputError("time_s must hold at least 4 strictly increasing times")
    pelvis = np.unwrap(finite_array("pelvis_pitch_rad", pelvis_pitch_rad, (n,)))
    pitch = compute_segment_pitches(landmarks_m, sole_line_angle_rad)
    pitch["pelvis"] = pelvis
    model = body.model
    hips = [_xy(landmarks_m, f"{side}_hip") for side in SIDES]
    hip = 0.5 * (hips[0] + hips[1])
    offset = model.jointPlacements[body.joint_id("right_hip")].translation[:2]
    thigh = float(-model.jointPlacements[body.joint_id("right_knee")].translation[1])
    shank = float(-model.jointPlacements[body.joint_id("right_ankle")].translation[1])
    cos, sin = np.cos(pelvis), np.sin(pelvis)
    origin = hip - np.stack(
        [cos * offset[0] - sin * offset[1], sin * offset[0] + cos * offset[1]], axis=1
    )
    q = np.tile(body.neutral(), (n, 1))
    q[:, 0:2], q[:, 2], q[:, 3] = origin, cos, sin
    angles = {}
    for side in SIDES:
        parent = "pelvis"
        for joint, link in (("hip", "thigh"), ("knee", "shank"), ("ankle", "foot")):
            child = f"{side}_{link}"
            angles[f"{side}_{joint}"] = pitch[child] - pitch[parent]
            parent = child
    names = list(angles)
    columns = np.column_stack([origin, pelvis, *(angles[k] for k in names)])
    rate, acceleration = _spline_derivatives(time, columns)
    origin_v, origin_a = rate[:, :2], acceleration[:, :2]
    w, dw = rate[:, 2], acceleration[:, 2]
    v = np.zeros((n, model.nv))
    a = np.zeros((n, model.nv))
    v[:, :3], a[:, :3] = planar_root_motion(pelvis, origin_v, origin_a, w, dw)
    for k, name in enumerate(names):
        q[:, body.q_index(name)] = angles[name]
        v[:, body.v_index(name)] = rate[:, 3 + k]
        a[:, body.v_index(name)] = acceleration[:, 3 + k]
    if cycle_pct is None:
        cycle = 100.0 * (time - time[0]) / (time[-1] - time[0])
    else:
        cycle = finite_array("cycle_pct", cycle_pct, (n,))
    trajectory = Trajectory(
        time_s=time, q=q, v=v, a=a, cycle_pct=cycle, pitch_rad={k: p for k, p in pitch.items()}
    )
    ankle_error = 0.0
    for side in SIDES:
        t, s = pitch[f"{side}_thigh"], pitch[f"{side}_shank"]
        # Y of a thigh/shank SCS points proximally: the distal joint is at −L·Y.
        knee = hip + thigh * np.stack([np.sin(t), -np.cos(t)], axis=1)
        ankle = knee + shank * np.stack([np.sin(s), -np.cos(s)], axis=1)
        own = _xy(landmarks_m, f"{side}_ankle") - hips[SIDES.index(side)] + hip
        error = np.linalg.norm(ankle - own, axis=1)
        ankle_error = max(ankle_error, float(error.max()))
    diagnostics = {
        "hip_separation_max_m": float(np.max(np.linalg.norm(hips[0] - hips[1], axis=1))),
        "chain_ankle_error_max_m": ankle_error,
    }
    return trajectory, diagnostics
