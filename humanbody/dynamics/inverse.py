"""Inverse dynamics of a sagittal motion with ground reactions on both feet.

Pinocchio's recursive Newton-Euler algorithm (``pin.rnea``, over all samples at once with
``pin.rneaInParallel``) minus the generalized forces Jᵀf of the ground reactions (computed
in numpy for the planar chain, without Jacobians; the same as ``pin.rnea`` with them as
external forces, to rounding) gives, per sample, the six sagittal joint torques and the
generalized force on the planar root (the *root residual*: the force and moment that would
have to act on the pelvis, besides the ground, to produce the motion). Sign convention: a
joint torque is the moment about +Z of the parent on the child, which is exactly Winter's
(1990, table A.5) "moment acting on the distal segment, counter-clockwise positive":
``right_ankle`` ↔ ``foot_ankle``, ``right_knee`` ↔ ``leg_knee``, ``right_hip`` ↔
``thigh_hip``.

The ground reactions come from one of:

* the soft contact of [`law`][humanbody.contact.law] (the paper's equations 1 and 2) at
  the four
  sole points of each foot, optionally displaced in the foot SCS by ``sole_offsets_m``;
* a trial's measured ground reactions (``measured_grf``, a [`Trial`][humanbody.trial.types.Trial]
  or its per-foot [`FootReaction`][humanbody.trial.types.FootReaction]), each foot's force at its
  centre of pressure with its free moment
  ([`compute_measured_reactions`][humanbody.dynamics.inverse.compute_measured_reactions]), which
  checks the model, the trajectory and the signs independently of any contact model;
* nothing (``contact=None`` and ``measured_grf=None``): the root residual then carries the
  whole ground reaction.

Two choices beyond the paper, both about the stride being one of a periodic walk
([`compute_stride_kinematics`][humanbody.dynamics.inverse.compute_stride_kinematics]):

* **Warm-up stride.** A contact spring is anchored at touchdown, and the left foot touched
  down before the first sample (at 50 % of the previous stride). When the trajectory spans
  one cycle (0 → 100 %), the contact law is first run over the previous stride, taken as
  the same stride moved back by its own end-to-end displacement, so that every anchor is
  set at its real touchdown.
* **Left foot kinematics.** The trajectory hangs the left leg from the right hip (a planar
  model has one hip point), and Winter's right greater-trochanter marker is not
  symmetric over the stride: half a stride apart it differs by up to 31 mm in height and
  62 mm in x (pelvic list and rotation, skin motion). The model's left foot therefore
  slides about 10 cm forwards during its stance and its heel sinks 16 mm lower than the
  right heel ever goes, just after its heel contact: a stiff contact turns that into
  kilonewtons. With ``left_foot="shifted_right"`` (what Winter's stride is analysed with;
  the default ``"model"`` is for trials whose left foot was measured) the contact law of the left
  foot is evaluated on the right foot's motion shifted by half a stride (bilateral
  symmetry applied to the foot itself) and its forces act on the model's left foot at
  the same points of the foot; lever arms about the left joints are unchanged by that
  rigid translation. ``left_foot="model"`` evaluates it on the model's own left foot.
  The centre of pressure is reported where the forces act on the model.

How a dataset's reactions are made (Winter's half-stride left foot, for one) is its
loader's business ([`winter`][humanbody.io.winter],
[`opensim_trial`][humanbody.io.opensim_trial]).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from .._validate import finite_array, one_of, readonly_array, readonly_map
from ..contact.forces import ContactForces, compute_contact_forces
from ..contact.params import ContactParams
from ..exceptions import InputError, ModelError
from ..model.load import BodyModel, PlanarChain
from ..trial.gait import shift_half_stride
from ..trial.trajectory import Trajectory
from . import _kernels

if TYPE_CHECKING:
    from ..trial.types import FootReaction, Trial

__all__ = [
    "FOOT_SIDES",
    "JOINT_NAMES",
    "LEFT_FOOT_MODES",
    "FootMotion",
    "InverseDynamicsResult",
    "StrideKinematics",
    "compute_measured_reactions",
    "compute_stride_kinematics",
    "inverse_dynamics",
]

FOOT_SIDES = ("right", "left")
#: The sagittal joints, by name (never by index: the model orders the left leg first).
JOINT_NAMES = tuple(f"{s}_{j}" for s in FOOT_SIDES for j in ("hip", "knee", "ankle"))
LEFT_FOOT_MODES = ("shifted_right", "model")
N_SOLE_POINTS = 4
# A trajectory "spans one cycle" when its cycle percentages start at 0 and end at 100.
_CYCLE_TOL_PCT = 1e-6
# Pinocchio numbers the joints from the universe (0); the planar root comes first.
_ROOT_JOINT_ID = 1


@dataclass(frozen=True, eq=False)
class FootMotion:
    """Planar motion of a foot SCS in the world, one row per sample.

    Attributes:
        origin_m: World (x, y) of the SCS origin (ankle joint centre) [m], (n, 2).
        pitch_rad: Rotation of the SCS about +Z [rad], (n,).
        origin_velocity_m_s: World velocity of the origin [m/s], (n, 2).
        angular_velocity_rad_s: Angular velocity about +Z [rad/s], (n,).
    """

    origin_m: np.ndarray
    pitch_rad: np.ndarray
    origin_velocity_m_s: np.ndarray
    angular_velocity_rad_s: np.ndarray

    def __post_init__(self) -> None:
        origin = finite_array("origin_m", self.origin_m, (None, 2))
        n = origin.shape[0]
        object.__setattr__(self, "origin_m", readonly_array(origin))
        object.__setattr__(
            self, "pitch_rad", readonly_array(finite_array("pitch_rad", self.pitch_rad, (n,)))
        )
        object.__setattr__(
            self,
            "origin_velocity_m_s",
            readonly_array(finite_array("origin_velocity_m_s", self.origin_velocity_m_s, (n, 2))),
        )
        object.__setattr__(
            self,
            "angular_velocity_rad_s",
            readonly_array(
                finite_array("angular_velocity_rad_s", self.angular_velocity_rad_s, (n,))
            ),
        )

    @classmethod
    def _derived(
        cls,
        origin_m: np.ndarray,
        pitch_rad: np.ndarray,
        origin_velocity_m_s: np.ndarray,
        angular_velocity_rad_s: np.ndarray,
    ) -> FootMotion:
        """A motion computed here from validated arrays, of consistent shapes and finite by
        construction: the checks of ``__post_init__`` (most of a small motion's cost) are
        skipped, the read-only copies kept."""
        motion = object.__new__(cls)
        for name, value in (
            ("origin_m", origin_m),
            ("pitch_rad", pitch_rad),
            ("origin_velocity_m_s", origin_velocity_m_s),
            ("angular_velocity_rad_s", angular_velocity_rad_s),
        ):
            object.__setattr__(motion, name, readonly_array(value))
        return motion

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.pitch_rad.shape[0])

    def points(self, local_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World positions and velocities of points fixed in the foot SCS.

        Rigid-body kinematics in the plane: p = o + R(θ)·r, ṗ = ȯ + ω·S·R(θ)·r with S the
        90° rotation.

        Args:
            local_m: (x, y) of the points in the foot SCS [m], (n_points, 2).

        Returns:
            Positions [m] and velocities [m/s], each (n_samples, n_points, 2).
        """
        local = np.asarray(local_m, dtype=float)
        cos, sin = np.cos(self.pitch_rad)[:, None], np.sin(self.pitch_rad)[:, None]
        dx = cos * local[:, 0] - sin * local[:, 1]
        dy = sin * local[:, 0] + cos * local[:, 1]
        omega = self.angular_velocity_rad_s[:, None]
        position = np.empty((*dx.shape, 2))
        velocity = np.empty((*dx.shape, 2))
        position[..., 0] = self.origin_m[:, :1] + dx
        position[..., 1] = self.origin_m[:, 1:] + dy
        velocity[..., 0] = self.origin_velocity_m_s[:, :1] - omega * dy
        velocity[..., 1] = self.origin_velocity_m_s[:, 1:] + omega * dx
        return position, velocity


def _shift_motion(motion: FootMotion) -> FootMotion:
    """The motion half a stride later (see shift_half_stride).

    Only x keeps its end-to-end trend (the forward progression: the other foot stays in
    the same lab frame). Height and pitch are shifted as they are, the cycle closing on
    the first sample, exactly as the reference reaction is: a detrended shift would move
    the foot by half of the stride's non-closure (the ankle ends 4 mm higher than it
    starts), which a stiff contact turns into ~100 N.
    """
    # One spline for all columns (the shift works column by column): x's linear trend is
    # taken out here as shift_half_stride's detrend does, and put back in place.
    x = motion.origin_m[:, 0]
    trend = x[0] + np.linspace(0.0, 1.0, motion.n_samples) * (x[-1] - x[0])
    shifted = shift_half_stride(
        np.column_stack(
            [
                x - trend,
                motion.origin_m[:, 1],
                motion.pitch_rad,
                motion.origin_velocity_m_s,
                motion.angular_velocity_rad_s,
            ]
        ),
        detrend=False,
    )
    shifted[:, 0] += trend
    return FootMotion._derived(shifted[:, :2], shifted[:, 2], shifted[:, 3:5], shifted[:, 5])


def _with_previous_stride(values: np.ndarray) -> np.ndarray:
    """Prepend the previous stride: samples 0..n-2 moved back by the end-to-end change."""
    return np.concatenate([values[:-1] - (values[-1] - values[0]), values])


def _extend_motion(motion: FootMotion) -> FootMotion:
    return FootMotion._derived(
        _with_previous_stride(motion.origin_m),
        _with_previous_stride(motion.pitch_rad),
        _with_previous_stride(motion.origin_velocity_m_s),
        _with_previous_stride(motion.angular_velocity_rad_s),
    )


@dataclass(frozen=True, eq=False)
class StrideKinematics:
    """Everything inverse dynamics needs from one forward-kinematics pass over a motion.

    Attributes:
        time_s: Sample times [s], (n,).
        cycle_pct: Percent of the gait cycle [%], (n,).
        contact_motion: ``"right"``/``"left"`` → the foot motion on which the contact law
            is evaluated, ``n_warmup + n`` samples (the warm-up stride first).
        applied_motion: ``"right"``/``"left"`` → the model's own foot motion (forward
            kinematics), where the forces act, n samples.
        n_warmup: Number of warm-up samples leading ``contact_motion`` (0 or n − 1).
        joint_origin_m: Joint name → world (x, y) of the joint centre [m], (n, 2).
        root_origin_m: World (x, y) of the pelvis origin [m], (n, 2).
        root_pitch_rad: Pelvis pitch [rad], (n,).
        tau_free: ``pin.rnea`` without external forces, (n, nv): the generalized forces
            the motion needs if nothing touches the body.
        sole_points_m: (x, y) of the 4 contact frames (heel → toe) in the foot SCS [m].
        left_foot: ``"shifted_right"`` or ``"model"`` (module docstring).
        periodic: Whether the warm-up stride was used.
    """

    time_s: np.ndarray
    cycle_pct: np.ndarray
    contact_motion: Mapping[str, FootMotion]
    applied_motion: Mapping[str, FootMotion]
    n_warmup: int
    joint_origin_m: Mapping[str, np.ndarray]
    root_origin_m: np.ndarray
    root_pitch_rad: np.ndarray
    tau_free: np.ndarray
    sole_points_m: np.ndarray
    left_foot: str
    periodic: bool

    @property
    def n_samples(self) -> int:
        """Number of samples of the motion (without the warm-up)."""
        return int(self.time_s.shape[0])

    def root_residual_free(self) -> tuple[np.ndarray, np.ndarray]:
        """Root residual without external forces: world force [N] (n, 2), moment [N·m] (n,).

        The planar joint's linear generalized force is expressed in the pelvis frame;
        rotated to the world here.
        """
        return _root_to_world(self.tau_free[:, :3], self.root_pitch_rad)


def _root_to_world(tau_root: np.ndarray, pitch_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    cos, sin = np.cos(pitch_rad), np.sin(pitch_rad)
    force = np.stack(
        [cos * tau_root[:, 0] - sin * tau_root[:, 1], sin * tau_root[:, 0] + cos * tau_root[:, 1]],
        axis=1,
    )
    return force, tau_root[:, 2].copy()


def _spans_one_cycle(cycle_pct: np.ndarray) -> bool:
    return bool(abs(cycle_pct[0]) < _CYCLE_TOL_PCT and abs(cycle_pct[-1] - 100.0) < _CYCLE_TOL_PCT)


def _sagittal_chain(body: BodyModel) -> PlanarChain:
    """The structure the kinematics below rely on (that of `load_model`)."""
    chain = body.planar_chain
    missing = [name for name in JOINT_NAMES if name not in chain.joint_ids]
    if missing or len(chain.joint_ids) != len(JOINT_NAMES) + 2:  # + universe and root
        raise ModelError(
            f"the sagittal analysis needs a planar root then the joints {JOINT_NAMES},"
            f" got {list(chain.joint_ids)[1:]}"
        )
    return chain


def _xy(z: np.ndarray) -> np.ndarray:
    # A complex128 array is its (real, imag) float64 pairs in memory: a view, no arithmetic.
    return np.ascontiguousarray(z).view(np.float64).reshape(-1, 2)


def _compute_joint_motion(
    chain: PlanarChain, q: np.ndarray, v: np.ndarray
) -> dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """World motion of every joint frame over all samples: Pinocchio's forward kinematics
    (``data.oMi``, ``getVelocity(..., LOCAL_WORLD_ALIGNED)``) for a planar chain, as one
    compiled loop over the samples (`humanbody.dynamics._kernels.planar_chain_motion`).

    In the plane a point is the complex number x + i·y and a rotation by φ is e^{iφ}. A
    child frame sits at o_child = o_parent + d, d = e^{iφ_parent}·t (t its placement
    translation), and moves at ȯ_child = ȯ_parent + i·ω_parent·d (ω × d in the plane).
    The planar root's rotation is cos θ + i·sin θ taken from q as Pinocchio takes it, and
    its linear velocity is in its own frame. The kernel forms these complex products in
    real pairs.

    Returns:
        Joint id → (origin [m], rotation e^{iφ}, origin velocity [m/s], angular velocity
        about +Z [rad/s]), each (n,), the first three complex.
    """
    n, nj = q.shape[0], chain.parents.shape[0]
    # Every revolute joint's (cos q, sin q) in one numpy pass (rows 0 and 1 unused).
    unit = np.zeros((n, nj, 2))
    revolute = slice(_ROOT_JOINT_ID + 1, None)
    angle = q[:, chain.idx_q[revolute]]
    unit[:, revolute, 0], unit[:, revolute, 1] = np.cos(angle), np.sin(angle)
    origin, rotation, velocity = (np.zeros((n, nj, 2)) for _ in range(3))
    omega = np.zeros((n, nj))
    _kernels.planar_chain_motion()(
        np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(v, dtype=float),
        chain.parents, chain.idx_q, chain.idx_v, chain.offset_m, chain.turn, unit, origin,
        rotation, velocity, omega,
    )  # fmt: skip
    # (re, im) pairs are complex numbers in memory: complex views, no copy.
    origin, rotation, velocity = (
        x.view(np.complex128)[..., 0] for x in (origin, rotation, velocity)
    )
    return {
        j: (origin[:, j], rotation[:, j], velocity[:, j], omega[:, j])
        for j in range(_ROOT_JOINT_ID, nj)
    }


def _generalized_point_forces(
    chain: PlanarChain,
    nv: int,
    joint_origin_m: Mapping[int, np.ndarray],
    root_pitch_rad: np.ndarray,
    parent_joints: list[int],
    position_m: np.ndarray,
    force_N: np.ndarray,
) -> np.ndarray:
    """Jᵀf of world forces at world points of a planar chain, (n, nv), without Jacobians.

    A joint's generalized force is the wrench transmitted across it projected on its motion
    (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, §2.9): a revolute-Z joint k gets
    Σᵢ ((pᵢ − o_k) × fᵢ)_z over the points i of its subtree; the planar root gets Rᵀ·Σfᵢ
    (its linear velocity is in the pelvis frame) and the moment about its origin.

    Args:
        chain: The planar model's structure.
        nv: Its number of velocity coordinates.
        joint_origin_m: Joint id → world (x, y) of its origin [m], (n, 2), every joint.
        root_pitch_rad: Pelvis pitch [rad], (n,).
        parent_joints: Joint id carrying each point.
        position_m: World (x, y) of the points [m], (n, n_points, 2).
        force_N: World (F_x, F_y) on the points [N], (n, n_points, 2).
    """
    tau = np.zeros((position_m.shape[0], nv))
    parents = chain.parents.tolist()
    carriers = [set() for _ in parent_joints]
    for i, joint in enumerate(parent_joints):
        while joint > 0:
            carriers[i].add(joint)
            joint = parents[joint]
    if _ROOT_JOINT_ID in joint_origin_m:
        carried = [i for i, c in enumerate(carriers) if _ROOT_JOINT_ID in c]
        if carried:
            r = position_m[:, carried] - joint_origin_m[_ROOT_JOINT_ID][:, None]
            f = force_N[:, carried]
            total = f.sum(axis=1)
            cos, sin = np.cos(root_pitch_rad), np.sin(root_pitch_rad)
            iv = int(chain.idx_v[_ROOT_JOINT_ID])
            tau[:, iv] = cos * total[:, 0] + sin * total[:, 1]
            tau[:, iv + 1] = -sin * total[:, 0] + cos * total[:, 1]
            tau[:, iv + 2] = (r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]).sum(axis=1)
    joints = [j for j in joint_origin_m if j != _ROOT_JOINT_ID]
    if not joints or not parent_joints:
        return tau
    # The revolute joints all at once, samples last (contiguous): the moment of every point
    # about every joint, times 0 for the points a joint does not carry. The sum over the
    # points then runs in point order, as one joint at a time would (adding an exact 0
    # changes nothing).
    carries = np.array([[j in c for c in carriers] for j in joints], dtype=float)
    point = np.ascontiguousarray(position_m.transpose(2, 1, 0))  # (2, points, n)
    force = np.ascontiguousarray(force_N.transpose(2, 1, 0))
    origin = np.ascontiguousarray(np.array([joint_origin_m[j] for j in joints]).transpose(2, 0, 1))
    r_x = point[0][None] - origin[0][:, None]  # (joints, points, n)
    r_y = point[1][None] - origin[1][:, None]
    moment = r_x * force[1] - r_y * force[0]
    moment *= carries[:, :, None]
    tau[:, chain.idx_v[joints]] = moment.sum(axis=1).T
    return tau


def _carrier_columns(chain: PlanarChain, body: BodyModel, side: str) -> list[int]:
    """Velocity columns of the rotational joints that carry a foot (root rotation too)."""
    joint = body.model.frames[body.frame_id(f"{side}_foot")].parentJoint
    columns = []
    while joint > _ROOT_JOINT_ID:
        columns.append(int(chain.idx_v[joint]))
        joint = int(chain.parents[joint])
    columns.append(int(chain.idx_v[_ROOT_JOINT_ID]) + 2)
    return columns


def _check_inputs(body: BodyModel, trajectory: Trajectory) -> None:
    if not isinstance(body, BodyModel):
        raise InputError(f"body must be a humanbody BodyModel, got {type(body).__name__}")
    if body.base != "planar":
        raise InputError(f"body.base must be 'planar' (sagittal analysis), got {body.base!r}")
    if not isinstance(trajectory, Trajectory):
        raise InputError(
            f"trajectory must be a humanbody Trajectory, got {type(trajectory).__name__}"
        )
    model = body.model
    for name, width in (("q", model.nq), ("v", model.nv), ("a", model.nv)):
        shape = np.shape(getattr(trajectory, name))
        if shape[1] != width:
            raise InputError(
                f"trajectory.{name} has {shape[1]} columns, the model needs {width} ({name})"
            )
    if trajectory.n_samples < 4:
        raise InputError(f"trajectory needs at least 4 samples, got {trajectory.n_samples}")


def compute_stride_kinematics(
    body: BodyModel,
    trajectory: Trajectory,
    *,
    left_foot: str = "model",
    periodic: bool | None = None,
) -> StrideKinematics:
    """Forward kinematics (compiled, the planar chain) and RNEA (batched) over a trajectory.

    See the module docstring.

    Args:
        body: A planar model.
        trajectory: The motion; ``left_foot="shifted_right"`` and ``periodic=True`` need
            one cycle, heel contact to heel contact (cycle 0 → 100 %).
        left_foot: ``"model"`` (default: the model's own left foot) or
            ``"shifted_right"`` (Winter's stride: the right foot half a stride later).
        periodic: Run the contact over a warm-up stride first; default: when the
            trajectory spans one cycle.

    Returns:
        The kinematics.
    """
    _check_inputs(body, trajectory)
    one_of("left_foot", left_foot, LEFT_FOOT_MODES)
    cycle = np.asarray(trajectory.cycle_pct, dtype=float)
    one_cycle = _spans_one_cycle(cycle)
    periodic = one_cycle if periodic is None else bool(periodic)
    if (periodic or left_foot == "shifted_right") and not one_cycle:
        raise InputError(
            "trajectory must span one gait cycle (cycle_pct from 0 to 100) for"
            f" periodic=True or left_foot='shifted_right'; got cycle_pct from {cycle[0]:g}"
            f" to {cycle[-1]:g}; pass periodic=False, left_foot='model'"
        )
    model, chain = body.model, _sagittal_chain(body)
    frames = _compute_joint_motion(chain, trajectory.q, trajectory.v)
    # One C++ call over all samples; a single thread, as the samples are few.
    tau_free = np.empty((model.nv, trajectory.n_samples))
    q_columns, v_columns, a_columns = (
        np.ascontiguousarray(x.T) for x in (trajectory.q, trajectory.v, trajectory.a)
    )
    pin.rneaInParallel(1, pin.ModelPool(model, 1), q_columns, v_columns, a_columns, tau_free)
    tau_free = tau_free.T
    origin, pitch, velocity, omega = {}, {}, {}, {}
    for side in FOOT_SIDES:
        position, rotation, linear, angular = frames[chain.joint_ids[f"{side}_ankle"]]
        origin[side], pitch[side] = _xy(position), np.angle(rotation)
        velocity[side], omega[side] = _xy(linear), angular
    joint_origin = {name: _xy(frames[chain.joint_ids[name]][0]) for name in JOINT_NAMES}
    root_origin, root_rotation = frames[_ROOT_JOINT_ID][:2]
    root_origin, root_pitch = _xy(root_origin), np.angle(root_rotation)
    # One unwrap for the three angles (it works column by column).
    unwrapped = np.unwrap(np.column_stack([pitch["right"], pitch["left"], root_pitch]), axis=0)
    applied = {
        side: FootMotion._derived(origin[side], unwrapped[:, k], velocity[side], omega[side])
        for k, side in enumerate(FOOT_SIDES)
    }
    contact = dict(applied)
    if left_foot == "shifted_right":
        contact["left"] = _shift_motion(applied["right"])
    if periodic:
        contact = {side: _extend_motion(m) for side, m in contact.items()}
    local, local_left = chain.contact_points_m["right"], chain.contact_points_m["left"]
    # np.allclose(local, local_left, atol=1e-12) without its overhead.
    if not (np.abs(local - local_left) <= 1e-12 + 1e-5 * np.abs(local_left)).all():
        raise InputError("the left and right sole points differ in the sagittal plane")
    return StrideKinematics(
        time_s=readonly_array(trajectory.time_s),
        cycle_pct=readonly_array(cycle),
        contact_motion=MappingProxyType(contact),
        applied_motion=MappingProxyType(applied),
        n_warmup=trajectory.n_samples - 1 if periodic else 0,
        joint_origin_m=readonly_map(joint_origin),
        root_origin_m=readonly_array(root_origin),
        root_pitch_rad=readonly_array(unwrapped[:, 2]),
        tau_free=readonly_array(tau_free),
        sole_points_m=readonly_array(local),
        left_foot=left_foot,
        periodic=periodic,
    )


def _sole_offsets(sole_offsets_m: object) -> np.ndarray:
    if sole_offsets_m is None:
        return np.zeros((N_SOLE_POINTS, 2))
    offsets = finite_array("sole_offsets_m", sole_offsets_m)
    if offsets.shape == (N_SOLE_POINTS,):
        return np.stack([np.zeros(N_SOLE_POINTS), offsets], axis=1)
    if offsets.shape != (N_SOLE_POINTS, 2):
        raise InputError(
            "sole_offsets_m must have shape (4,) (y offsets) or (4, 2) ((x, y) offsets in"
            f" the foot SCS, heel → toe) [m], got {offsets.shape}"
        )
    return offsets


@dataclass(frozen=True, eq=False)
class InverseDynamicsResult:
    """Joint torques, root residual and ground reactions over a motion.

    Attributes:
        time_s: Sample times [s], (n,).
        cycle_pct: Percent of the gait cycle [%], (n,).
        tau: The full ``pin.rnea`` output, (n, nv).
        joint_torque_Nm: Joint name → torque about +Z, parent on child [N·m], (n,);
            the sign of Winter's moment on the distal segment.
        joint_power_W: Joint name → τ·q̇ [W], (n,).
        root_residual_force_in_world_N: Generalized force on the planar root, linear part,
            in world axes [N], (n, 2).
        root_residual_moment_Nm: Its moment about +Z at the pelvis origin [N·m], (n,).
        grf_in_world_N: ``"right"``/``"left"`` → ground reaction on the foot [N], (n, 2).
        cop_x_m: ``"right"``/``"left"`` → x where the reaction's line of action crosses
            the ground [m], NaN where the vertical reaction is not positive, (n,).
        source: ``"contact"``, ``"measured_grf"`` or ``"none"``.
        contact: The contact constants (source ``"contact"``), else ``None``.
        sole_offsets_m: (x, y) offsets of the 4 sole points in the foot SCS [m], (4, 2).
        contact_forces: Per-point forces of the contact law (right heel → toe, left heel →
            toe; warm-up samples dropped), else ``None``.
        left_foot: How the left foot's contact was evaluated.
        joint_angle_rad: Joint name → the motion's joint angle [rad], (n,) (hip flexion,
            knee extension and ankle dorsiflexion positive).
    """

    time_s: np.ndarray
    cycle_pct: np.ndarray
    tau: np.ndarray
    joint_torque_Nm: Mapping[str, np.ndarray]
    joint_power_W: Mapping[str, np.ndarray]
    root_residual_force_in_world_N: np.ndarray
    root_residual_moment_Nm: np.ndarray
    grf_in_world_N: Mapping[str, np.ndarray]
    cop_x_m: Mapping[str, np.ndarray]
    source: str
    contact: ContactParams | None
    sole_offsets_m: np.ndarray
    contact_forces: ContactForces | None
    left_foot: str
    joint_angle_rad: Mapping[str, np.ndarray] | None = None

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.time_s.shape[0])


def _measured_reactions(measured_grf: object) -> Mapping[str, FootReaction]:
    from ..trial.types import FootReaction, Trial

    if isinstance(measured_grf, Trial):
        return measured_grf.reactions
    if isinstance(measured_grf, Mapping) and all(
        isinstance(measured_grf.get(side), FootReaction) for side in FOOT_SIDES
    ):
        return measured_grf
    hint = (
        "; Winter's tables become a trial with humanbody.load_winter_trial()"
        if type(measured_grf).__name__ == "WinterGait"
        else ""
    )
    raise InputError(
        "measured_grf must be a humanbody Trial or a mapping 'right'/'left' → FootReaction,"
        f" got {type(measured_grf).__name__}{hint}"
    )


def compute_measured_reactions(
    reactions: Mapping[str, FootReaction], kinematics: StrideKinematics
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Where and what each foot's measured reaction acts on the model.

    The force is applied as measured (its x and y). The point: the world centre of
    pressure, or, when the reaction carries the measured foot's pose, the point at the same
    place relative to the model's foot as the centre of pressure was relative to the
    measured foot (p = o + R(θ)·R(θ_measured)ᵀ·(cop − o_measured)): the planar model's
    foot, on a chain of fixed lengths, is not exactly where the measured one was, and the
    lever arms about the joints are what the moments are made of. The free moment's Z part
    acts on the foot as a couple.

    Args:
        reactions: ``"right"``/``"left"`` → the measured reaction, one row per sample.
        kinematics: The motion's kinematics (the model's feet).

    Returns:
        Per foot: the world force [N] (n, 2), its world point of application [m] (n, 2)
        (the foot's origin where unloaded, with a zero force) and the couple about +Z
        [N·m] (n,).
    """
    n = kinematics.n_samples
    force, point, couple = {}, {}, {}
    for side in FOOT_SIDES:
        reaction = reactions[side]
        if reaction.n_samples != n:
            raise InputError(
                f"measured_grf[{side!r}] has {reaction.n_samples} samples, the motion {n}"
            )
        f = np.array(reaction.force_in_world_N[:, :2])
        cop = np.array(reaction.cop_in_world_m[:, :2])
        foot = kinematics.applied_motion[side]
        unloaded = ~np.all(np.isfinite(cop), axis=1)
        cop[unloaded] = foot.origin_m[unloaded]
        if reaction.measured_foot is not None:
            measured = reaction.measured_foot
            turn = foot.pitch_rad - measured.pitch_rad
            r = cop - measured.origin_in_world_m
            cos, sin = np.cos(turn), np.sin(turn)
            cop = foot.origin_m + np.stack(
                [cos * r[:, 0] - sin * r[:, 1], sin * r[:, 0] + cos * r[:, 1]], axis=1
            )
            cop[unloaded] = foot.origin_m[unloaded]
        f[unloaded] = 0.0
        force[side], point[side] = f, cop
        couple[side] = np.where(unloaded, 0.0, reaction.moment_in_world_Nm[:, 2])
    return force, point, couple


def inverse_dynamics(
    body: BodyModel,
    trajectory: Trajectory,
    contact: ContactParams | None = None,
    *,
    sole_offsets_m: np.ndarray | None = None,
    measured_grf: Trial | Mapping[str, FootReaction] | None = None,
    left_foot: str = "model",
    periodic: bool | None = None,
) -> InverseDynamicsResult:
    """Joint torques and root residual of a motion, with ground reactions on both feet.

    Args:
        body: A planar model (`humanbody.load_model`).
        trajectory: The motion (q, v, a).
        contact: Soft-contact constants; mutually exclusive with ``measured_grf``.
        sole_offsets_m: Offsets of the 4 sole points (heel → toe) in the foot SCS [m],
            shape (4, 2) for (x, y) or (4,) for y only; the same on both feet.
        measured_grf: A trial (its measured reactions) or a mapping ``"right"``/``"left"`` →
            [`FootReaction`][humanbody.trial.types.FootReaction]: apply the measured reactions
            ([`compute_measured_reactions`][humanbody.dynamics.inverse.compute_measured_reactions])
            instead of a contact model.
        left_foot: ``"model"`` (default) or ``"shifted_right"`` (module docstring).
        periodic: Warm-up stride for the contact anchors; default when the trajectory
            spans one cycle.

    Returns:
        Torques, powers, root residual, ground reactions and centres of pressure.

    Raises:
        InputError: Wrong model base, trajectory shape, both force sources given, ...
    """
    if contact is not None and measured_grf is not None:
        raise InputError("give either contact or measured_grf, not both")
    if contact is not None and not isinstance(contact, ContactParams):
        raise InputError(f"contact must be a ContactParams, got {type(contact).__name__}")
    offsets = _sole_offsets(sole_offsets_m)
    kin = compute_stride_kinematics(body, trajectory, left_foot=left_foot, periodic=periodic)
    n = kin.n_samples
    model, chain = body.model, body.planar_chain
    local = kin.sole_points_m + offsets
    contact_forces = None
    couple: dict[str, np.ndarray] = {}
    if contact is not None:
        source = "contact"
        positions, velocities = zip(
            *(kin.contact_motion[s].points(local) for s in FOOT_SIDES), strict=True
        )
        full = compute_contact_forces(
            np.concatenate(positions, axis=1), np.concatenate(velocities, axis=1), contact
        )
        keep = slice(kin.n_warmup, None)
        contact_forces = ContactForces(
            full.force_N[keep],
            full.in_contact[keep],
            full.anchor_x_m[keep],
            full.unloaded[keep],
            full.slipping[keep],
        )
        point_force = contact_forces.force_N  # (n, 8, 2)
        point_position = np.concatenate(
            [kin.applied_motion[s].points(local)[0] for s in FOOT_SIDES], axis=1
        )
        carriers = [*chain.contact_joint_ids["right"], *chain.contact_joint_ids["left"]]
        ground_y = contact.ground_height_m
    elif measured_grf is not None:
        source = "measured_grf"
        force, point, couple = compute_measured_reactions(_measured_reactions(measured_grf), kin)
        point_force = np.stack([force["right"], force["left"]], axis=1)  # (n, 2 feet, 2)
        point_position = np.stack([point["right"], point["left"]], axis=1)
        carriers = [model.frames[body.frame_id(f"{s}_foot")].parentJoint for s in FOOT_SIDES]
        ground_y = 0.0
    else:
        source = "none"
        point_force = np.zeros((n, 0, 2))
        point_position = np.zeros((n, 0, 2))
        carriers = []
        ground_y = 0.0

    origins = {_ROOT_JOINT_ID: kin.root_origin_m}
    origins.update({chain.joint_ids[name]: kin.joint_origin_m[name] for name in JOINT_NAMES})
    # τ = RNEA(q, v, a) − Jᵀf: the same as pin.rnea with the forces as fext (tested).
    tau = kin.tau_free - _generalized_point_forces(
        chain, model.nv, origins, kin.root_pitch_rad, carriers, point_position, point_force
    )
    for side, value in couple.items():
        # A couple about +Z on the foot is the same generalized force on every joint that
        # carries the foot, the planar root's rotation included.
        tau[:, _carrier_columns(chain, body, side)] -= value[:, None]
    n_points = len(carriers)

    per_side = n_points // 2 if n_points else 0
    grf, cop = {}, {}
    for i, side in enumerate(FOOT_SIDES):
        if per_side:
            f = point_force[:, i * per_side : (i + 1) * per_side]
            p = point_position[:, i * per_side : (i + 1) * per_side]
            total = f.sum(axis=1)
            moment = (p[..., 0] * f[..., 1] - (p[..., 1] - ground_y) * f[..., 0]).sum(axis=1)
        else:
            total, moment = np.zeros((n, 2)), np.zeros(n)
        grf[side] = total
        with np.errstate(divide="ignore", invalid="ignore"):
            cop[side] = np.where(total[:, 1] > 0.0, moment / total[:, 1], np.nan)
    index = {name: int(chain.idx_v[chain.joint_ids[name]]) for name in JOINT_NAMES}
    torque = {name: tau[:, index[name]] for name in JOINT_NAMES}
    power = {name: torque[name] * trajectory.v[:, index[name]] for name in JOINT_NAMES}
    root_force, root_moment = _root_to_world(tau[:, :3], kin.root_pitch_rad)
    return InverseDynamicsResult(
        time_s=kin.time_s,
        cycle_pct=kin.cycle_pct,
        tau=readonly_array(tau),
        joint_torque_Nm=readonly_map(torque),
        joint_power_W=readonly_map(power),
        root_residual_force_in_world_N=readonly_array(root_force),
        root_residual_moment_Nm=readonly_array(root_moment),
        grf_in_world_N=readonly_map(grf),
        cop_x_m=readonly_map(cop),
        source=source,
        contact=contact,
        sole_offsets_m=readonly_array(offsets),
        contact_forces=contact_forces,
        left_foot=left_foot,
        joint_angle_rad=readonly_map(
            {name: trajectory.q[:, body.q_index(name)] for name in JOINT_NAMES}
        ),
    )
