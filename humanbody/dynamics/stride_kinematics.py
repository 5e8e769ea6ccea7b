"""Forward kinematics and contact-free RNEA of a sagittal motion, in one pass.

[`compute_stride_kinematics`][humanbody.dynamics.stride_kinematics.compute_stride_kinematics]
returns a [`StrideKinematics`][humanbody.dynamics.stride_kinematics.StrideKinematics]: the
world motion of both feet ([`FootMotion`][humanbody.dynamics.stride_kinematics.FootMotion],
from which [`FootMotion.points`][humanbody.dynamics.stride_kinematics.FootMotion.points] gives
any sole point's position and velocity), the joint centres, the pelvis, and ``pin.rnea``
without external forces. The inverse dynamics
([`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics]) and the contact tuning
([`fit_contact`][humanbody.tuning.fit.fit_contact]) take it; the tuning reuses one for
many fits.

Two choices beyond the paper, both about the stride being one of a periodic walk (the
figures behind them are in docs/inverse.md):

* **Warm-up stride** (``periodic``). A contact spring is anchored at touchdown, and the left
  foot touched down before the first sample (at 50 % of the previous stride). When the
  trajectory spans one cycle (0 → 100 %), the contact motion is preceded by the previous
  stride, taken as the same stride moved back by its own end-to-end displacement, so that
  every anchor is set at its real touchdown.
* **Left foot kinematics** (``left_foot``). A planar model has one hip point; when only the
  right leg was measured (Winter's stride) the model's left foot inherits the asymmetry of
  the right trochanter marker half a stride apart and slides and sinks in its stance. With
  ``left_foot="shifted_right"`` the contact law of the left foot is evaluated on the right
  foot's motion shifted by half a stride (bilateral symmetry applied to the foot itself)
  and its forces act on the model's left foot at the same points of the foot (lever arms
  about the left joints are unchanged by that rigid translation). ``left_foot="model"``
  (the default, for trials whose left foot was measured) evaluates it on the model's own
  left foot.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from .._validate import finite_array, one_of, readonly_array, readonly_map
from ..exceptions import InputError, ModelError
from ..model.load import BodyModel, PlanarChain
from ..trial.cycle import shift_half_stride
from ..trial.trajectory import Trajectory
from . import _kernels

__all__ = [
    "FOOT_SIDES",
    "JOINT_NAMES",
    "LEFT_FOOT_MODES",
    "FootMotion",
    "StrideKinematics",
    "compute_stride_kinematics",
]

FOOT_SIDES = ("right", "left")
"""The feet, in the order of every per-side mapping and of the contact points (right first)."""
JOINT_NAMES = tuple(f"{s}_{j}" for s in FOOT_SIDES for j in ("hip", "knee", "ankle"))
"""The sagittal joints, by name (never by index: the model orders the left leg first)."""
LEFT_FOOT_MODES = ("shifted_right", "model")
"""How the left foot's contact motion is made (module docstring)."""
# A trajectory "spans one cycle" when its cycle percentages start at 0 and end at 100.
_CYCLE_TOL_PCT = 1e-6
# Pinocchio numbers the joints from the universe (0); the planar root comes first.
_ROOT_JOINT_ID = 1


@dataclass(frozen=True, eq=False)
class FootMotion:
    """Planar motion of a foot SCS in the world, one row per sample.

    Examples:
        >>> pitch_rad, omega_rad_s = np.array([0.0, np.pi / 2]), np.array([0.0, 1.0])
        >>> turning = FootMotion(np.zeros((2, 2)), pitch_rad, np.zeros((2, 2)), omega_rad_s)
        >>> position, velocity = turning.points(np.array([[0.1, 0.0]]))  # 10 cm ahead
        >>> position.round(3).tolist(), velocity.round(3).tolist()
        ([[[0.1, 0.0]], [[0.0, 0.1]]], [[[0.0, 0.0]], [[-0.1, 0.0]]])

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


def _rnea_without_contact(model: pin.Model, trajectory: Trajectory) -> np.ndarray:
    """``pin.rnea`` over all samples, (n, nv): one C++ call, a single thread (the samples are
    few)."""
    tau_free = np.empty((model.nv, trajectory.n_samples))
    q_columns, v_columns, a_columns = (
        np.ascontiguousarray(x.T) for x in (trajectory.q, trajectory.v, trajectory.a)
    )
    pin.rneaInParallel(1, pin.ModelPool(model, 1), q_columns, v_columns, a_columns, tau_free)
    return tau_free.T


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

    See the module docstring for ``left_foot`` and ``periodic``.

    Examples:
        >>> from humanbody.io.winter import winter_stride_trajectory
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> body = load_model(winter_subject())
        >>> stride = winter_stride_trajectory(body)
        >>> kin = compute_stride_kinematics(body, stride, left_foot="shifted_right")
        >>> kin.n_samples, kin.n_warmup, kin.periodic, kin.tau_free.shape
        (70, 69, True, (70, 9))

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
    chain = _sagittal_chain(body)
    frames = _compute_joint_motion(chain, trajectory.q, trajectory.v)
    tau_free = _rnea_without_contact(body.model, trajectory)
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
