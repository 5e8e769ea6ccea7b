"""The configuration of the underactuated model: which joint is passive or step-actuated, the
trunk PD, the interval simulated, and the fitted parameters.

The default [`UnderactuatedConfig`][humanbody.underactuated.config.UnderactuatedConfig] is the
paper's single support: the stance knee and ankle passive spring-dampers, the stance hip and the
swing leg's joints step torques, plus a trunk PD on the stance hip, from 12 % to 50 % of the
cycle. Joints are named by *role*: by the leg's phase in single support
([`ROLES`][humanbody.underactuated.config.ROLES]), by side over a stride
([`STRIDE_ROLES`][humanbody.underactuated.config.STRIDE_ROLES]).

Examples:
    >>> from humanbody.underactuated.config import StepActuated, UnderactuatedConfig
    >>> config = UnderactuatedConfig()
    >>> config.joint_name("stance_knee"), config.start_pct, config.end_pct
    ('right_knee', 12.0, 50.0)
    >>> changed = {**config.joints, "stance_knee": StepActuated(n_levels=4)}
    >>> UnderactuatedConfig(joints=changed).joints["stance_knee"].n_levels
    4
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from .._validate import finite_float, float_in_range, nonnegative_float, one_of, positive_float
from ..dynamics.drives import PDTorque, planar_root_pitch
from ..dynamics.forward import PassiveJoint
from ..exceptions import InputError
from ..trial.phases import ROSE_GAMBLE_PHASES

__all__ = [
    "DEFAULT_DT_S",
    "ROLES",
    "SIDES",
    "STRIDE_RAMP_S",
    "STRIDE_ROLES",
    "PassiveElastic",
    "StepActuated",
    "TrunkPD",
    "UnderactuatedConfig",
    "UnderactuatedParams",
]

SIDES = ("right", "left")
"""The two legs, in display order."""
DEFAULT_DT_S = 4e-4
"""The integration step [s] of ``humanbody simulate`` (``pipeline.simulate.SimulateOptions``):
the largest step at which the benchmark's drop with the nominal contact neither chatters nor
diverges under semi-implicit Euler (``benchmarks/stable_dt.py``; 0.5 ms chatters there)."""
STRIDE_RAMP_S = 0.03
"""The ramp between two step levels of ``UnderactuatedConfig.stride()`` [s] (its measured
sweep: ``docs/forward.md``, the whole stride)."""
_JOINTS = ("hip", "knee", "ankle")
ROLES = tuple(f"{leg}_{j}" for leg in ("stance", "swing") for j in _JOINTS)
"""Joint roles of single support, named by the leg's phase (``stance_hip`` … ``swing_ankle``)."""
STRIDE_ROLES = tuple(f"{side}_{j}" for side in SIDES for j in _JOINTS)
"""Joint roles of the whole stride, named by side (``right_hip`` … ``left_ankle``)."""


def positive_int(field: str, value: object) -> int:
    """Return ``value`` as an int >= 1, or raise `InputError` naming ``field`` (bools
    refused)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise InputError(f"{field} must be an integer >= 1, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class PassiveElastic:
    """A joint with a passive torsional spring-damper τ = −k·(θ − θ₀) − d·θ̇.

    The values are the fit's start; ``None`` estimates them from the inverse-dynamics torques
    (linear least squares over the interval).

    Attributes:
        stiffness_Nm_per_rad: Start of k [N·m/rad], >= 0, or ``None``.
        damping_Nms_per_rad: Start of d [N·m·s/rad], >= 0, or ``None``.
        rest_angle_rad: Start of θ₀ [rad], or ``None``.
        max_stiffness_Nm_per_rad: Bound on k in the fit [N·m/rad], > 0.

    Examples:
        >>> PassiveElastic(stiffness_Nm_per_rad=200.0).max_stiffness_Nm_per_rad
        5000.0
    """

    stiffness_Nm_per_rad: float | None = None
    damping_Nms_per_rad: float | None = None
    rest_angle_rad: float | None = None
    max_stiffness_Nm_per_rad: float = 5000.0

    def __post_init__(self) -> None:
        for name in ("stiffness_Nm_per_rad", "damping_Nms_per_rad"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, nonnegative_float(name, value))
        if self.rest_angle_rad is not None:
            object.__setattr__(
                self, "rest_angle_rad", finite_float("rest_angle_rad", self.rest_angle_rad)
            )
        object.__setattr__(
            self,
            "max_stiffness_Nm_per_rad",
            positive_float("max_stiffness_Nm_per_rad", self.max_stiffness_Nm_per_rad),
        )


@dataclass(frozen=True)
class StepActuated:
    """A joint driven by a step torque: ``n_levels`` constant levels over equal intervals,
    optionally in parallel with a passive spring-damper whose k, d, θ₀ are fitted too.

    Attributes:
        n_levels: Number of levels, >= 1.
        max_torque_Nm: Bound on |level| in the fit [N·m], > 0.
        spring: A parallel spring-damper, or ``None``. Its ``None`` start values mean
            k = 200 N·m/rad, critical damping 2·√(k·I) on the segment the joint moves and
            θ₀ = the reference's mean angle over the interval.

    Examples:
        >>> StepActuated(n_levels=4, spring=PassiveElastic()).max_torque_Nm
        400.0
    """

    n_levels: int = 8
    max_torque_Nm: float = 400.0
    spring: PassiveElastic | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_levels", positive_int("n_levels", self.n_levels))
        object.__setattr__(
            self, "max_torque_Nm", positive_float("max_torque_Nm", self.max_torque_Nm, "N·m")
        )
        if self.spring is not None and not isinstance(self.spring, PassiveElastic):
            raise InputError(f"spring must be a PassiveElastic or None, got {self.spring!r}")


@dataclass(frozen=True)
class TrunkPD:
    """A PD on the trunk (pelvis) pitch through a hip, tracking the reference trunk angle.

    τ_hip += −(−K_p·(φ − φ*(t)) − K_d·(φ̇ − φ̇*(t))): the hip torque acts on the thigh, its
    reaction on the pelvis (a [`PDTorque`][humanbody.dynamics.drives.PDTorque] on
    ``planar_root_pitch`` with ``sign=-1`` and a moving set point).

    Attributes:
        stiffness_Nm_per_rad: K_p [N·m/rad], >= 0.
        damping_Nms_per_rad: K_d [N·m·s/rad], >= 0.
        role: The hip that carries it (``"stance_hip"``; in a stride config, ``"stance"``
            means the hip of whichever leg is in stance, both halves in double support).

    Examples:
        >>> TrunkPD().stiffness_Nm_per_rad, TrunkPD().damping_Nms_per_rad
        (800.0, 80.0)
    """

    stiffness_Nm_per_rad: float = 800.0
    damping_Nms_per_rad: float = 80.0
    role: str = "stance_hip"

    def __post_init__(self) -> None:
        # The gains are those of a PD on the trunk pitch: PDTorque's validation, its messages.
        gains = PDTorque(
            self.stiffness_Nm_per_rad, self.damping_Nms_per_rad, 0.0, planar_root_pitch, -1
        )
        object.__setattr__(self, "stiffness_Nm_per_rad", gains.stiffness_Nm_per_rad)
        object.__setattr__(self, "damping_Nms_per_rad", gains.damping_Nms_per_rad)
        one_of("role", self.role, ("stance_hip", "swing_hip", "right_hip", "left_hip", "stance"))


def _paper_joints() -> Mapping[str, StepActuated | PassiveElastic]:
    return MappingProxyType(
        {
            "stance_hip": StepActuated(),
            "stance_knee": PassiveElastic(),
            "stance_ankle": PassiveElastic(),
            "swing_hip": StepActuated(),
            "swing_knee": StepActuated(),
            "swing_ankle": StepActuated(),
        }
    )


@dataclass(frozen=True)
class UnderactuatedConfig:
    """Which joint is actuated or passive, the trunk PD, and the interval simulated.

    The default is the paper's single support: stance knee and ankle passive, the stance hip
    and the swing leg's three joints step-actuated, plus the trunk PD on the stance hip (an
    addition to the paper, see ``docs/forward.md``), from 12 % to 50 % of the cycle with the
    right leg in stance.

    Attributes:
        joints: Role → [`StepActuated`][humanbody.underactuated.config.StepActuated] or
            [`PassiveElastic`][humanbody.underactuated.config.PassiveElastic], one entry for
            each of ``ROLES`` (single support) or of ``STRIDE_ROLES`` (a stride: joints named
            by side).
        trunk_pd: The trunk PD, or ``None`` for the paper's pure model.
        stance_side: The stance leg of single support, ``"right"`` or ``"left"``.
        start_pct: Start of the interval [% of the cycle].
        end_pct: End of the interval [% of the cycle].
        contact_sides: Feet with ground contact; default the stance foot (single support) or
            both feet (a stride config).
        ramp_s: Duration of the linear ramp, centred on each switch, between two step levels
            [s], >= 0 and at most a level's interval; 0 (the default, the paper's model):
            steps ([`RampedStepTorque`][humanbody.underactuated.drives.RampedStepTorque]).

    Examples:
        >>> UnderactuatedConfig().contact_sides
        ('right',)
        >>> UnderactuatedConfig.pure().trunk_pd is None
        True
        >>> UnderactuatedConfig.stride(n_levels=4).roles[:2]
        ('right_hip', 'right_knee')
    """

    joints: Mapping[str, StepActuated | PassiveElastic] = field(default_factory=_paper_joints)
    trunk_pd: TrunkPD | None = field(default_factory=TrunkPD)
    stance_side: str = "right"
    start_pct: float = ROSE_GAMBLE_PHASES.opposite_toe_off_pct
    end_pct: float = ROSE_GAMBLE_PHASES.opposite_heel_contact_pct
    contact_sides: tuple[str, ...] | None = None
    ramp_s: float = 0.0

    def __post_init__(self) -> None:
        self._check_joints()
        object.__setattr__(self, "ramp_s", nonnegative_float("ramp_s", self.ramp_s, "s"))
        if self.trunk_pd is not None and not isinstance(self.trunk_pd, TrunkPD):
            raise InputError(f"trunk_pd must be a TrunkPD or None, got {self.trunk_pd!r}")
        one_of("stance_side", self.stance_side, SIDES)
        start = float_in_range("start_pct", self.start_pct, 0.0, 100.0, "%")
        end = float_in_range("end_pct", self.end_pct, 0.0, 100.0, "%")
        if not start < end:
            raise InputError(f"start_pct ({start:g}) must be < end_pct ({end:g})")
        object.__setattr__(self, "start_pct", start)
        object.__setattr__(self, "end_pct", end)
        self._check_trunk_pd_role()
        sides = self.contact_sides
        if sides is None:
            sides = SIDES if self.is_stride else (self.stance_side,)
        sides = tuple(sides)
        if not sides or any(s not in SIDES for s in sides) or len(set(sides)) != len(sides):
            raise InputError(f"contact_sides must be distinct sides from {SIDES}, got {sides!r}")
        object.__setattr__(self, "contact_sides", sides)

    def _check_joints(self) -> None:
        if not isinstance(self.joints, Mapping):
            raise InputError(
                f"joints must be a mapping role → StepActuated | PassiveElastic,"
                f" got {type(self.joints).__name__}"
            )
        keys = set(self.joints)
        if keys != set(ROLES) and keys != set(STRIDE_ROLES):
            raise InputError(
                f"joints must have exactly the keys {list(ROLES)} (single support) or"
                f" {list(STRIDE_ROLES)} (stride), got {sorted(keys)}"
            )
        for role, spec in self.joints.items():
            if not isinstance(spec, StepActuated | PassiveElastic):
                raise InputError(
                    f"joints[{role!r}] must be a StepActuated or a PassiveElastic, got {spec!r}"
                )
        object.__setattr__(self, "joints", MappingProxyType(dict(self.joints)))

    def _check_trunk_pd_role(self) -> None:
        if self.trunk_pd is None:
            return
        valid = ("stance_hip", "swing_hip") if not self.is_stride else ("stance", *SIDES)
        role = self.trunk_pd.role
        if not (role in valid or (self.is_stride and role in ("right_hip", "left_hip"))):
            raise InputError(
                f"trunk_pd.role {role!r} does not fit this config; valid: {list(valid)}"
                + (" or right_hip, left_hip" if self.is_stride else "")
            )

    @property
    def is_stride(self) -> bool:
        """Whether the joints are named by side (a stride) rather than by phase."""
        return set(self.joints) == set(STRIDE_ROLES)

    @property
    def swing_side(self) -> str:
        """The other leg."""
        return SIDES[1 - SIDES.index(self.stance_side)]

    def joint_name(self, role: str) -> str:
        """The model's joint of a role (``stance_knee`` → ``right_knee``)."""
        leg, joint = role.split("_")
        side = {"stance": self.stance_side, "swing": self.swing_side}.get(leg, leg)
        return f"{side}_{joint}"

    @property
    def roles(self) -> tuple[str, ...]:
        """The roles in display order."""
        return STRIDE_ROLES if self.is_stride else ROLES

    @classmethod
    def pure(cls, **changes) -> UnderactuatedConfig:
        """The paper's model without the trunk PD."""
        return cls(trunk_pd=None, **changes)

    @classmethod
    def stride(
        cls,
        n_levels: int = 16,
        trunk_pd: TrunkPD | None = None,
        ramp_s: float = STRIDE_RAMP_S,
    ) -> UnderactuatedConfig:
        """Every joint step-actuated over the whole stride, knees and ankles with a parallel
        spring-damper (without it an unloaded foot under a push-off torque spins), both feet
        in contact, the trunk PD on the stance hip(s), the levels joined by ramps of
        ``ramp_s`` [s] (beyond the paper)."""
        spring = PassiveElastic()
        return cls(
            joints={
                role: StepActuated(n_levels=n_levels, spring=None if "hip" in role else spring)
                for role in STRIDE_ROLES
            },
            trunk_pd=trunk_pd or TrunkPD(role="stance"),
            start_pct=0.0,
            end_pct=100.0,
            ramp_s=ramp_s,
        )


@dataclass(frozen=True)
class UnderactuatedParams:
    """The fitted parameters of the model.

    Attributes:
        switch_times_s: Start of each step level per actuated role, in simulation time (0 at
            the start of the interval) [s].
        levels_Nm: Actuated role → its step levels [N·m].
        passive: Passive role → its spring-damper.

    Examples:
        >>> params = UnderactuatedParams(
        ...     {"swing_knee": (0.0, 0.1)},
        ...     {"swing_knee": (5.0, -2.5)},
        ...     {"stance_knee": PassiveJoint(200.0, 0.5, -0.2)},
        ... )
        >>> params.as_dict()["swing_knee_levels_Nm"]
        [5.0, -2.5]
    """

    switch_times_s: Mapping[str, tuple[float, ...]]
    levels_Nm: Mapping[str, tuple[float, ...]]
    passive: Mapping[str, PassiveJoint]

    def __post_init__(self) -> None:
        if set(self.switch_times_s) != set(self.levels_Nm):
            raise InputError("switch_times_s and levels_Nm must have the same roles")
        for role, levels in self.levels_Nm.items():
            if len(levels) != len(self.switch_times_s[role]):
                raise InputError(f"levels_Nm[{role!r}] needs one level per switching time")
        for role, spring in self.passive.items():
            if not isinstance(spring, PassiveJoint):
                raise InputError(f"passive[{role!r}] must be a PassiveJoint, got {spring!r}")
        object.__setattr__(
            self,
            "switch_times_s",
            MappingProxyType({k: tuple(map(float, v)) for k, v in self.switch_times_s.items()}),
        )
        object.__setattr__(
            self,
            "levels_Nm",
            MappingProxyType({k: tuple(map(float, v)) for k, v in self.levels_Nm.items()}),
        )
        object.__setattr__(self, "passive", MappingProxyType(dict(self.passive)))

    def __reduce__(self):
        # Mapping proxies do not pickle: rebuild from plain dicts.
        return (
            UnderactuatedParams,
            (dict(self.switch_times_s), dict(self.levels_Nm), dict(self.passive)),
        )

    def as_dict(self) -> dict:
        """Plain values with units in the names (for JSON)."""
        out: dict = {}
        for role, levels in self.levels_Nm.items():
            out[f"{role}_levels_Nm"] = [round(x, 4) for x in levels]
        for role, spring in self.passive.items():
            out[f"{role}_stiffness_Nm_per_rad"] = round(spring.stiffness_Nm_per_rad, 4)
            out[f"{role}_damping_Nms_per_rad"] = round(spring.damping_Nms_per_rad, 5)
            out[f"{role}_rest_angle_deg"] = round(math.degrees(spring.rest_angle_rad), 4)
        return out
