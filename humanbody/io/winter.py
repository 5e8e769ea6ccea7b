"""Winter's (1990) Appendix A stride as a [`Trial`][humanbody.trial.types.Trial].

Everything specific to that recording lives here and nowhere else: only the right leg was
measured, so the left leg's motion and reaction are the right's shifted by half a stride
(bilateral symmetry, [`shift_half_stride`][humanbody.trial.gait.shift_half_stride]); the
stride runs over
Winter's frames 28 → 97 (right heel contact to the next); the events are his table's
(right heel contacts at 0 and 100 %, toe-off at 60.87 %) and their half-stride shifts for
the left foot (heel contact at 50 %, toe-off at 10.87 %).

The reactions are the ones [`inverse`][humanbody.dynamics.inverse] has always applied to this
stride: the
right foot's table A.5 force at his centre of pressure on the floor (y = 0), the period
closed on the first sample (100 % is the next heel contact, whose force the table does not
have); the left foot's the same force half a stride later, applied at the same place
relative to the model's left ankle as the right foot's was to the model's right ankle.
"""

from __future__ import annotations

import numpy as np

from ..compare import WINTER_MOMENT_KEYS
from ..exceptions import InputError
from ..model.anthropometry import Subject
from ..model.load import BodyModel, load_model
from ..model.subjects import winter_subject
from ..trial.gait import WinterGait, load_winter, shift_half_stride
from ..trial.trajectory import winter_stride_trajectory
from ..trial.types import FootEvents, FootReaction, Trial

__all__ = ["load_winter_trial"]


def _ankles(body: BodyModel, trajectory) -> dict[str, np.ndarray]:
    from ..dynamics.inverse import compute_stride_kinematics

    kin = compute_stride_kinematics(body, trajectory, left_foot="model", periodic=False)
    return {side: np.asarray(kin.applied_motion[side].origin_m) for side in ("right", "left")}


def _reactions(gait: WinterGait, trajectory, ankles: dict) -> dict[str, FootReaction]:
    rows = np.asarray(trajectory.frame, dtype=int) - int(gait.frame[0])
    force = np.array(gait.reactions.grf_in_world_N[rows], dtype=float)
    cop = np.array(gait.reactions.cop_x_m[rows], dtype=float)
    ankle = ankles["right"]
    # 100 % is the next heel contact: the period closes on the first sample, the centre
    # of pressure at the same place under the (displaced) foot.
    force[-1] = force[0]
    cop[-1] = cop[0] + ankle[-1, 0] - ankle[0, 0]
    loaded = force[:, 1] > 0.0
    relative = np.stack([cop - ankle[:, 0], -ankle[:, 1]], axis=1)
    # Hold the edge values so that the linear shift never interpolates towards NaN.
    index = np.maximum.accumulate(np.where(loaded, np.arange(len(cop)), -1))
    index = np.where(index < 0, int(np.argmax(loaded)), index)
    left_force = shift_half_stride(force, method="linear", detrend=False)
    left_relative = shift_half_stride(relative[index], method="linear", detrend=False)
    left_loaded = left_force[:, 1] > 0.0
    left_point = ankles["left"] + left_relative

    def reaction(f: np.ndarray, point_xy: np.ndarray, on: np.ndarray) -> FootReaction:
        zeros = np.zeros((len(f), 1))
        cop_3d = np.where(on[:, None], np.column_stack([point_xy, zeros]), np.nan)
        return FootReaction(np.column_stack([f, zeros]), cop_3d)

    right_point = np.stack([cop, np.zeros_like(cop)], axis=1)
    return {
        "right": reaction(force, right_point, loaded),
        "left": reaction(left_force, left_point, left_loaded),
    }


def load_winter_trial(
    body: BodyModel | None = None,
    gait: WinterGait | None = None,
    *,
    subject: Subject | None = None,
) -> Trial:
    """Winter's stride HCR → HCR as a trial (module docstring).

    Args:
        body: The planar model to build the motion for; default ``load_model(subject)``.
        gait: Winter's tables; default the packaged copy.
        subject: The subject ``body`` was built from; default
            [`winter_subject`][humanbody.model.subjects.winter_subject].

    Returns:
        The trial: 70 samples at 69.9 Hz, both feet's reactions, events, and Winter's
        right-leg moments (table A.5) as reference (the left leg's are his shifted by
        half a stride, periodic spline).
    """
    gait = gait or load_winter()
    subject = subject or winter_subject()
    if body is None:
        body = load_model(subject)
    if not isinstance(body, BodyModel) or body.base != "planar":
        raise InputError("body must be a planar humanbody BodyModel (load_model(..., 'planar'))")
    trajectory = winter_stride_trajectory(body, gait)
    reactions = _reactions(gait, trajectory, _ankles(body, trajectory))
    duration = float(trajectory.time_s[-1])
    phases = gait.measured_phases
    at = duration / 100.0
    events = {
        "right": FootEvents(
            np.array([0.0, duration]), np.array([phases.toe_off_pct * at]), 0.0, True
        ),
        "left": FootEvents(
            np.array([phases.opposite_heel_contact_pct * at]),
            np.array([phases.opposite_toe_off_pct * at]),
            0.0,
            True,
        ),
    }
    rows = np.asarray(trajectory.frame, dtype=int) - int(gait.frame[0])
    moments = {}
    for joint, key in WINTER_MOMENT_KEYS.items():
        right = np.asarray(gait.reactions.joint_moment_Nm[key][rows], dtype=float)
        moments[f"right_{joint}"] = right
        # Moments are smooth: the periodic spline shift (the reactions, which drop to zero
        # at toe-off, are shifted linearly so that they cannot ring).
        moments[f"left_{joint}"] = shift_half_stride(right, detrend=False)
    return Trial(
        name="winter1990",
        subject=subject,
        trajectory=trajectory,
        reactions=reactions,
        events=events,
        reference_moments_Nm=moments,
        reference_name="Winter (1990) table A.5 (left leg: half-stride shift)",
        source=str(gait.source),
        notes={"left_leg": "right leg shifted by half a stride (only the right was measured)"},
    )
