"""Winter's (1990) Appendix A stride for the model: its trajectory and its Trial.

Everything specific to that recording lives here and nowhere else: only the right leg was
measured, so the left leg's motion and reaction are the right's shifted by half a stride
(bilateral symmetry, [`shift_half_stride`][humanbody.trial.cycle.shift_half_stride]); the
stride runs over Winter's frames 28 → 97 (right heel contact to the next).
[`winter_stride_trajectory`][humanbody.io.winter.winter_stride_trajectory] gives the model's
q, v, a over it; [`load_winter_trial`][humanbody.io.winter.load_winter_trial] the whole
[`Trial`][humanbody.trial.record.Trial] (motion, both feet's reactions, events, Winter's
moments as reference). The tables themselves are read by
[`load_winter`][humanbody.io.winter_tables.load_winter].
"""

from __future__ import annotations

import numpy as np

from ..compare import WINTER_MOMENT_KEYS
from ..exceptions import InputError
from ..model.anthropometry import Subject
from ..model.load import BodyModel, load_model
from ..model.subjects import winter_subject
from ..trial.cycle import shift_half_stride
from ..trial.foot_events import FootEvents
from ..trial.record import FootReaction, Trial
from ..trial.trajectory import Trajectory, planar_root_motion
from ..trial.winter_gait import WinterGait
from .winter_tables import load_winter

__all__ = ["load_winter_trial", "segment_pitches", "winter_stride_trajectory"]


def segment_pitches(body: BodyModel, gait: WinterGait) -> dict[str, np.ndarray]:
    """The world pitch [rad] of the right thigh, shank and foot SCS at every frame, and of
    the pelvis, from Winter's A.3 angles.

    Thigh θ − 90° (hip → knee line), leg θ − 90° (knee → ankle line), and for the foot, whose
    A.3 line runs from MT5 to the ankle, θ minus the angle of that line in the foot SCS (from
    the model's sole geometry); the pelvis is the ½HAT θ − 90° (before the half-stride mean of
    [`winter_stride_trajectory`][humanbody.io.winter.winter_stride_trajectory]).
    """
    subject_foot = _foot_line_angle_in_scs(body)
    seg = gait.segments
    return {
        "pelvis": seg["half_hat"].theta_rad - np.pi / 2,
        "right_thigh": seg["thigh"].theta_rad - np.pi / 2,
        "right_shank": seg["leg"].theta_rad - np.pi / 2,
        "right_foot": seg["foot"].theta_rad - subject_foot,
    }


def _foot_line_angle_in_scs(body: BodyModel) -> float:
    """Angle, in the foot SCS, of the line from the metatarsal heads (MT5) to the ankle."""
    model = body.model
    ball = model.frames[body.frame_id("right_sole_2")].placement.translation
    return float(np.arctan2(-ball[1], -ball[0]))


def winter_stride_trajectory(body: BodyModel, gait: WinterGait | None = None) -> Trajectory:
    """q, v and a of the planar model over Winter's stride (frames 28 → 97).

    From Winter's (1990) Appendix A, frames 28 → 97 (right heel contact to the next, 70
    samples, 69 intervals at 69.9 Hz):

    * **Pelvis**: the right hip joint centre is Winter's hip marker (table A.2 position,
      velocity and acceleration). The pelvis pitch comes from his ½HAT angle (A.3 θ, ω, α,
      the line from the right greater trochanter to the right rib cage): that line swings by
      ±9° once per stride, far more than a trunk pitches, because the pelvis turns about the
      vertical and the trochanter's skin moves with the femur, both in step with the right
      leg. A 2-D model, whose two hips coincide, cannot have that. So the pelvis pitch is
      the mean of the ½HAT angle and the same angle half a stride later, − 90°: this keeps
      the trunk's own twice-per-stride sway (87°–91°) and drops the once-per-stride part
      (odd harmonics). The right hip angle therefore differs from Winter's A.4 hip angle
      (θ_thigh − θ_½HAT) by up to 9°; the thigh's own motion is unchanged. The upper body is
      lumped rigidly on the pelvis. The pelvis origin (lumbar joint centre) is then ``hip +
      R(φ) · (−hip_centre_in_pelvis)``, and the planar joint's velocity is expressed in the
      pelvis frame ([`planar_root_motion`][humanbody.trial.trajectory.planar_root_motion]).
    * **Right leg**: segment pitches from A.3
      ([`segment_pitches`][humanbody.io.winter.segment_pitches]). Joint angles are
      differences of pitches (child − parent), joint velocities and accelerations
      differences of A.3's ω and α. So the velocities and accelerations are Winter's own
      (his finite differences of filtered markers); nothing is smoothed or differentiated
      again here.
    * **Left leg**: the right leg's segment pitches, ω and α shifted by half a stride
      (34.5 frames, periodic cubic spline:
      [`shift_half_stride`][humanbody.trial.cycle.shift_half_stride]), by the usual
      assumption of bilateral symmetry — only the right leg was measured.

    The chain has fixed segment lengths (the medians over the stance, see
    [`subjects`][humanbody.model.subjects]) while the markers' distances vary by skin motion,
    so the model's ankle is not exactly at the ankle marker (a few mm to 2 cm); the contact
    tuning absorbs the feet's height with its sole offsets.

    Examples:
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> stride = winter_stride_trajectory(load_model(winter_subject()))
        >>> stride.n_samples, stride.q.shape[1], float(stride.cycle_pct[-1])
        (70, 10, 100.0)

    Args:
        body: A planar model (`humanbody.load_model` with ``base="planar"``).
        gait: Winter's data; default the packaged copy.

    Returns:
        The trajectory, 70 samples at 69.9 Hz, with the links' world pitches.
    """
    if body.base != "planar":
        raise InputError(f"body.base must be 'planar' for Winter's 2-D data, got {body.base!r}")
    gait = gait or load_winter()
    rows = gait.stride_slice
    seg = gait.segments
    pitch = {k: v[rows] for k, v in segment_pitches(body, gait).items()}
    omega = {
        "pelvis": seg["half_hat"].omega_rad_s[rows],
        "right_thigh": seg["thigh"].omega_rad_s[rows],
        "right_shank": seg["leg"].omega_rad_s[rows],
        "right_foot": seg["foot"].omega_rad_s[rows],
    }
    alpha = {
        "pelvis": seg["half_hat"].alpha_rad_s2[rows],
        "right_thigh": seg["thigh"].alpha_rad_s2[rows],
        "right_shank": seg["leg"].alpha_rad_s2[rows],
        "right_foot": seg["foot"].alpha_rad_s2[rows],
    }
    for table in (pitch, omega, alpha):
        table["pelvis"] = 0.5 * (table["pelvis"] + shift_half_stride(table["pelvis"]))
    for part in ("thigh", "shank", "foot"):
        pitch[f"left_{part}"] = shift_half_stride(pitch[f"right_{part}"])
        omega[f"left_{part}"] = shift_half_stride(omega[f"right_{part}"])
        alpha[f"left_{part}"] = shift_half_stride(alpha[f"right_{part}"])

    n = pitch["pelvis"].shape[0]
    model = body.model
    q = np.tile(body.neutral(), (n, 1))
    v = np.zeros((n, model.nv))
    a = np.zeros((n, model.nv))

    phi, w, dw = pitch["pelvis"], omega["pelvis"], alpha["pelvis"]
    hip = gait.markers_m["hip"][rows]
    hip_v = gait.marker_velocity_m_s["hip"][rows]
    hip_a = gait.marker_acceleration_m_s2["hip"][rows]
    offset = model.jointPlacements[body.joint_id("right_hip")].translation[:2]
    cos, sin = np.cos(phi), np.sin(phi)
    # r = R(φ)·(−offset): from the hip to the pelvis origin, in the world.
    r = np.stack([-(cos * offset[0] - sin * offset[1]), -(sin * offset[0] + cos * offset[1])], 1)
    perp = np.stack([-r[:, 1], r[:, 0]], 1)  # S·r
    origin = hip + r
    origin_v = hip_v + w[:, None] * perp
    origin_a = hip_a + dw[:, None] * perp - (w**2)[:, None] * r
    q[:, 0:2], q[:, 2], q[:, 3] = origin, cos, sin
    v[:, :3], a[:, :3] = planar_root_motion(phi, origin_v, origin_a, w, dw)

    for side in ("right", "left"):
        parent = "pelvis"
        for joint, link in (("hip", "thigh"), ("knee", "shank"), ("ankle", "foot")):
            child = f"{side}_{link}"
            name = f"{side}_{joint}"
            q[:, body.q_index(name)] = pitch[child] - pitch[parent]
            v[:, body.v_index(name)] = omega[child] - omega[parent]
            a[:, body.v_index(name)] = alpha[child] - alpha[parent]
            parent = child

    frames = gait.frame[rows]
    return Trajectory(
        time_s=gait.time_s[rows] - gait.time_s[rows][0],
        q=q,
        v=v,
        a=a,
        cycle_pct=gait.cycle_pct[rows],
        pitch_rad=pitch,
        frame=frames,
    )


def _ankles(body: BodyModel, trajectory) -> dict[str, np.ndarray]:
    from ..dynamics.stride_kinematics import compute_stride_kinematics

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
    """Winter's stride HCR → HCR as a trial.

    The motion is [`winter_stride_trajectory`][humanbody.io.winter.winter_stride_trajectory]'s.
    The events are his table's (right heel contacts at 0 and 100 %, toe-off at 60.87 %) and
    their half-stride shifts for the left foot (heel contact at 50 %, toe-off at 10.87 %).
    The reactions: the right foot's table A.5 force at his centre of pressure on the floor
    (y = 0), the period closed on the first sample (100 % is the next heel contact, whose
    force the table does not have); the left foot's the same force half a stride later,
    applied at the same place relative to the model's left ankle as the right foot's was to
    the model's right ankle.

    Examples:
        >>> trial = load_winter_trial()
        >>> trial.n_samples, round(trial.cycles("right")[0].end_s, 3)
        (70, 0.987)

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
