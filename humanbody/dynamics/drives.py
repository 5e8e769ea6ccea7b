"""What drives a joint in a simulation: passive spring-dampers and prescribed actuations.

[`simulate`][humanbody.dynamics.forward.simulate] and
[`simulate_batch`][humanbody.dynamics.batch.simulate_batch] take ``drives``: a mapping joint
name → [`PassiveJoint`][humanbody.dynamics.drives.PassiveJoint] (τ = −k·(θ − θ₀) − d·θ̇), an
actuation ``f(t_s, q, v) -> τ`` ([`ConstantTorque`][humanbody.dynamics.drives.ConstantTorque],
[`StepTorque`][humanbody.dynamics.drives.StepTorque],
[`PDTorque`][humanbody.dynamics.drives.PDTorque] on any scalar signal of the state, or any
callable) or a [`JointDrive`][humanbody.dynamics.drives.JointDrive] with both. One-DoF joints
only: the floating root is never actuated.

Examples:
    >>> drive = JointDrive(PassiveJoint(220.0, 4.0, -0.21), StepTorque((0.0, 0.2), (15.0, -10.0)))
    >>> round(drive.passive.torque_Nm(0.0, 1.0), 3), drive.actuation(0.3, None, None)
    (-50.2, -10.0)
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from .._validate import finite_array, finite_float, nonnegative_float
from ..exceptions import InputError
from ..model.load import BodyModel

__all__ = [
    "Actuation",
    "ConstantTorque",
    "JointDrive",
    "PDTorque",
    "PassiveJoint",
    "StepTorque",
    "joint_signal",
    "planar_root_pitch",
]

Actuation = Callable[[float, np.ndarray, np.ndarray], float]
"""A joint torque [N·m] as a function of time [s], configuration and velocity."""


@dataclass(frozen=True)
class PassiveJoint:
    """A linear torsional spring-damper at a joint: τ = −k·(θ − θ₀) − d·θ̇.

    Attributes:
        stiffness_Nm_per_rad: Stiffness k in [N·m/rad], >= 0.
        damping_Nms_per_rad: Damping d in [N·m·s/rad], >= 0.
        rest_angle_rad: Rest angle θ₀ in [rad].
    """

    stiffness_Nm_per_rad: float
    damping_Nms_per_rad: float = 0.0
    rest_angle_rad: float = 0.0

    def __post_init__(self) -> None:
        checked = {
            "stiffness_Nm_per_rad": nonnegative_float(
                "stiffness_Nm_per_rad", self.stiffness_Nm_per_rad, "N·m/rad"
            ),
            "damping_Nms_per_rad": nonnegative_float(
                "damping_Nms_per_rad", self.damping_Nms_per_rad, "N·m·s/rad"
            ),
            "rest_angle_rad": finite_float("rest_angle_rad", self.rest_angle_rad),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def torque_Nm(self, angle_rad: float, rate_rad_s: float) -> float:
        """The spring-damper torque [N·m] at a joint angle [rad] and rate [rad/s]."""
        return (
            -self.stiffness_Nm_per_rad * (angle_rad - self.rest_angle_rad)
            - self.damping_Nms_per_rad * rate_rad_s
        )


@dataclass(frozen=True)
class ConstantTorque:
    """A constant joint torque.

    Attributes:
        value_Nm: The torque in [N·m].
    """

    value_Nm: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "value_Nm", finite_float("value_Nm", self.value_Nm))

    def __call__(self, t_s: float, q: np.ndarray, v: np.ndarray) -> float:
        return self.value_Nm


@dataclass(frozen=True)
class StepTorque:
    """A piecewise-constant joint torque: ``levels_Nm[i]`` on [tᵢ, tᵢ₊₁).

    Zero before ``times_s[0]``; the last level holds after the last time.

    Attributes:
        times_s: Strictly increasing switching times in [s].
        levels_Nm: Torque from each switching time on in [N·m], one per time.
    """

    times_s: tuple[float, ...]
    levels_Nm: tuple[float, ...]

    def __post_init__(self) -> None:
        times = finite_array("times_s", self.times_s, (None,))
        levels = finite_array("levels_Nm", self.levels_Nm, (None,))
        if times.size == 0:
            raise InputError("times_s must hold at least one switching time, got none")
        if levels.shape != times.shape:
            raise InputError(
                f"levels_Nm must have one level per time ({times.size}), got {levels.size}"
            )
        if np.any(np.diff(times) <= 0.0):
            raise InputError(f"times_s must be strictly increasing, got {times.tolist()}")
        object.__setattr__(self, "times_s", tuple(times.tolist()))
        object.__setattr__(self, "levels_Nm", tuple(levels.tolist()))

    def __call__(self, t_s: float, q: np.ndarray, v: np.ndarray) -> float:
        i = bisect.bisect_right(self.times_s, t_s) - 1
        return self.levels_Nm[i] if i >= 0 else 0.0


def planar_root_pitch(q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """Pitch θ [rad] of the planar root (pelvis/trunk, CCW about +Z) and its rate [rad/s].

    For the planar base, q = [x, y, cos θ, sin θ, …] and v = [vx, vy, ω, …].
    """
    return math.atan2(q[3], q[2]), float(v[2])


def joint_signal(body_model: BodyModel, joint_name: str) -> Callable:
    """The (angle [rad], rate [rad/s]) of a one-DoF joint as a function of (q, v)."""
    iq, iv = _one_dof_indices(body_model, joint_name, "joint_name")

    def signal(q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
        return float(q[iq]), float(v[iv])

    return signal


@dataclass(frozen=True)
class PDTorque:
    """A PD controller on any scalar function of the state.

    τ = sign·(−k_p·(s − s*) − k_d·ṡ), with (s, ṡ) = ``signal(q, v)``. With ``sign = +1`` and
    ``signal`` = the joint's own angle this is a
    [`PassiveJoint`][humanbody.dynamics.drives.PassiveJoint]. A stance-hip PD on trunk pitch uses
    ``signal=planar_root_pitch`` and ``sign=-1``: the hip torque acts on the thigh, its reaction −τ
    on the pelvis.

    Attributes:
        stiffness_Nm_per_rad: Proportional gain k_p in [N·m/rad], >= 0.
        damping_Nms_per_rad: Derivative gain k_d in [N·m·s/rad], >= 0.
        target_rad: Set point s* in [rad].
        signal: ``(q, v) -> (s [rad], ṡ [rad/s])``.
        sign: +1 or −1, see above.
    """

    stiffness_Nm_per_rad: float
    damping_Nms_per_rad: float
    target_rad: float
    signal: Callable[[np.ndarray, np.ndarray], tuple[float, float]]
    sign: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "stiffness_Nm_per_rad",
            nonnegative_float("stiffness_Nm_per_rad", self.stiffness_Nm_per_rad, "N·m/rad"),
        )
        object.__setattr__(
            self,
            "damping_Nms_per_rad",
            nonnegative_float("damping_Nms_per_rad", self.damping_Nms_per_rad, "N·m·s/rad"),
        )
        object.__setattr__(self, "target_rad", finite_float("target_rad", self.target_rad))
        if not callable(self.signal):
            raise InputError(f"signal must be a callable (q, v) -> (s, ṡ), got {self.signal!r}")
        if self.sign not in (1, -1):
            raise InputError(f"sign must be +1 or -1, got {self.sign!r}")
        object.__setattr__(self, "sign", float(self.sign))

    def __call__(self, t_s: float, q: np.ndarray, v: np.ndarray) -> float:
        value, rate = self.signal(q, v)
        return self.sign * (
            -self.stiffness_Nm_per_rad * (value - self.target_rad)
            - self.damping_Nms_per_rad * rate
        )


@dataclass(frozen=True)
class JointDrive:
    """What drives one joint: a passive spring-damper and/or an actuation, torques summed.

    Attributes:
        passive: Spring-damper, or ``None``.
        actuation: ``f(t_s, q, v) -> torque [N·m]``
            ([`StepTorque`][humanbody.dynamics.drives.StepTorque],
            [`ConstantTorque`][humanbody.dynamics.drives.ConstantTorque],
            [`PDTorque`][humanbody.dynamics.drives.PDTorque] or any callable), or ``None``.
    """

    passive: PassiveJoint | None = None
    actuation: Actuation | None = None

    def __post_init__(self) -> None:
        if self.passive is not None and not isinstance(self.passive, PassiveJoint):
            raise InputError(f"passive must be a PassiveJoint or None, got {self.passive!r}")
        if self.actuation is not None and not callable(self.actuation):
            raise InputError(
                f"actuation must be a callable f(t_s, q, v) -> torque or None,"
                f" got {self.actuation!r}"
            )


def _one_dof_indices(body_model: BodyModel, joint_name: str, field: str) -> tuple[int, int]:
    model = body_model.model
    if not isinstance(joint_name, str) or not model.existJointName(joint_name):
        names = list(model.names)[1:]
        raise InputError(f"{field} {joint_name!r} is not a joint of the model; joints: {names}")
    joint = model.joints[int(model.getJointId(joint_name))]
    if joint.nq != 1 or joint.nv != 1:
        raise InputError(
            f"{field} {joint_name!r} is a {joint.shortname()} joint with nv = {joint.nv}:"
            " only one-DoF (revolute) joints can be driven; the floating root is not actuated"
        )
    return int(joint.idx_q), int(joint.idx_v)


def _compile_drives(body_model: BodyModel, drives: object):
    """(passive terms [(iq, iv, k, d, θ₀)], actuated terms [(iv, f)], PassiveJoint by iv)."""
    if drives is None:
        return [], [], {}
    if not isinstance(drives, Mapping):
        raise InputError(
            f"drives must be a mapping joint name → PassiveJoint | actuation | JointDrive,"
            f" got {type(drives).__name__}"
        )
    passive, actuated, springs = [], [], {}
    for name, drive in drives.items():
        iq, iv = _one_dof_indices(body_model, name, "drives key")
        if isinstance(drive, PassiveJoint):
            drive = JointDrive(passive=drive)
        elif not isinstance(drive, JointDrive):
            if not callable(drive):
                raise InputError(
                    f"drives[{name!r}] must be a PassiveJoint, a JointDrive or a callable"
                    f" f(t_s, q, v) -> torque, got {drive!r}"
                )
            drive = JointDrive(actuation=drive)
        if drive.passive is not None:
            p = drive.passive
            passive.append(
                (iq, iv, p.stiffness_Nm_per_rad, p.damping_Nms_per_rad, p.rest_angle_rad)
            )
            springs[iv] = p
        if drive.actuation is not None:
            actuated.append((iv, drive.actuation))
    return passive, actuated, springs
