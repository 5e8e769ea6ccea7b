"""The motion of the whole sagittal model over one of Winter's strides.

From Winter's (1990) Appendix A, frames 28 → 97 (right heel contact to the next, 70
samples, 69 intervals at 69.9 Hz):

* **Pelvis**: the right hip joint centre is Winter's hip marker (table A.2 position,
  velocity and acceleration). The pelvis pitch comes from his ½HAT angle (A.3 θ, ω, α, the
  line from the right greater trochanter to the right rib cage): that line swings by ±9°
  once per stride, far more than a trunk pitches, because the pelvis turns about the
  vertical and the trochanter's skin moves with the femur, both in step with the right
  leg. A 2-D model, whose two hips coincide, cannot have that. So the pelvis pitch is the
  mean of the ½HAT angle and the same angle half a stride later, − 90°: this keeps the
  trunk's own twice-per-stride sway (87°–91°) and drops the once-per-stride part (odd
  harmonics). The right hip angle therefore differs from Winter's A.4 hip angle
  (θ_thigh − θ_½HAT) by up to 9°; the thigh's own motion is unchanged. The upper body is
  lumped rigidly on the pelvis. The pelvis origin (lumbar joint centre) is then
  ``hip + R(φ) · (−hip_centre_in_pelvis)``, and the planar joint's velocity is expressed in
  the pelvis frame (Pinocchio's convention): ``v = Rᵀ ṗ``, ``a = Rᵀ (p̈ − ω S ṗ)`` with S
  the 90° rotation.
* **Right leg**: segment pitches from A.3: thigh θ − 90° (hip → knee line), leg θ − 90°
  (knee → ankle line), and for the foot, whose A.3 line runs from MT5 to the ankle, θ minus
  the angle of that line in the foot SCS (from the model's sole geometry). Joint angles are
  differences of pitches (child − parent), joint velocities and accelerations differences
  of A.3's ω and α. So the velocities and accelerations are Winter's own (his finite
  differences of filtered markers); nothing is smoothed or differentiated again here.
* **Left leg**: the right leg's segment pitches, ω and α shifted by half a stride
  (34.5 frames, periodic cubic spline:
  [`shift_half_stride`][humanbody.trial.gait.shift_half_stride]), by the
  usual assumption of bilateral symmetry — only the right leg was measured.

The chain has fixed segment lengths (the medians over the stance, see
[`subjects`][humanbody.model.subjects]) while the markers' distances vary by skin motion, so
the model's
ankle is not exactly at the ankle marker (a few mm to 2 cm); the contact tuning absorbs the
feet's height with its ground height and sole offsets.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..exceptions import InputError
from ..model.load import BodyModel
from .gait import WinterGait, load_winter, resample_cycle, shift_half_stride

__all__ = [
    "Trajectory",
    "planar_root_motion",
    "resample_trajectory",
    "segment_pitches",
    "winter_stride_trajectory",
]


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A motion of the model: time-major q, v, a.

    Attributes:
        time_s: Sample times [s], (n,).
        q: Configurations, (n, nq).
        v: Velocities, (n, nv) (planar base: pelvis-frame linear velocity).
        a: Accelerations, (n, nv).
        cycle_pct: Percent of the gait cycle of each sample, (n,).
        pitch_rad: Absolute pitch of each link in the world, by link name, each (n,).
        frame: Winter's frame number of each sample (``None`` for resampled cycles).
    """

    time_s: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    cycle_pct: np.ndarray
    pitch_rad: dict = field(default_factory=dict)
    frame: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = np.shape(self.time_s)[0]
        for name in ("q", "v", "a"):
            value = np.asarray(getattr(self, name))
            if value.ndim != 2 or value.shape[0] != n:
                raise InputError(f"{name} must have shape (n_samples={n}, ·), got {value.shape}")
            if not np.all(np.isfinite(value)):
                raise InputError(f"{name} must be finite")

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(np.shape(self.time_s)[0])


def planar_root_motion(
    pitch_rad: np.ndarray,
    origin_velocity_m_s: np.ndarray,
    origin_acceleration_m_s2: np.ndarray,
    angular_velocity_rad_s: np.ndarray,
    angular_acceleration_rad_s2: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The planar root joint's v and a, (n, 3) each, from the pelvis origin's world motion.

    Pinocchio's planar joint has its linear velocity in the pelvis frame: v = Rᵀ ṗ, and its
    acceleration a = Rᵀ (p̈ − ω S ṗ) (the time derivative of Rᵀ ṗ is Rᵀ p̈ − ω S Rᵀ ṗ, S the
    90° rotation), followed by ω and ω̇.
    """
    cos, sin = np.cos(pitch_rad), np.sin(pitch_rad)
    velocity, acceleration = origin_velocity_m_s, origin_acceleration_m_s2
    omega = angular_velocity_rad_s
    s_v = np.stack([-velocity[:, 1], velocity[:, 0]], 1)
    acc = acceleration - omega[:, None] * s_v
    v = np.stack(
        [
            cos * velocity[:, 0] + sin * velocity[:, 1],
            -sin * velocity[:, 0] + cos * velocity[:, 1],
            omega,
        ],
        axis=1,
    )
    a = np.stack(
        [
            cos * acc[:, 0] + sin * acc[:, 1],
            -sin * acc[:, 0] + cos * acc[:, 1],
            angular_acceleration_rad_s2,
        ],
        axis=1,
    )
    return v, a


def segment_pitches(body: BodyModel, gait: WinterGait) -> dict[str, np.ndarray]:
    """The world pitch [rad] of the right thigh, shank and foot SCS at every frame, and of
    the pelvis, from Winter's A.3 angles (see the module docstring)."""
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


def resample_trajectory(trajectory: Trajectory, n_points: int = 101) -> Trajectory:
    """The trajectory on a 0–100 % cycle grid (linear interpolation of q, v, a; the planar
    angle is interpolated as an angle and cos/sin rebuilt)."""
    angle = np.arctan2(trajectory.q[:, 3], trajectory.q[:, 2])
    q = resample_cycle(trajectory.cycle_pct, trajectory.q, n_points)
    theta = resample_cycle(trajectory.cycle_pct, np.unwrap(angle), n_points)
    q[:, 2], q[:, 3] = np.cos(theta), np.sin(theta)
    pct = np.linspace(0.0, 100.0, n_points)
    duration = trajectory.time_s[-1] - trajectory.time_s[0]
    return Trajectory(
        time_s=pct / 100.0 * duration,
        q=q,
        v=resample_cycle(trajectory.cycle_pct, trajectory.v, n_points),
        a=resample_cycle(trajectory.cycle_pct, trajectory.a, n_points),
        cycle_pct=pct,
        pitch_rad={
            k: resample_cycle(trajectory.cycle_pct, p, n_points)
            for k, p in trajectory.pitch_rad.items()
        },
    )
