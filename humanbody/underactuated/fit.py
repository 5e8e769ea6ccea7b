"""The underactuated model of single support (Ramírez 2012, as the paper uses it).

In mid-stance the stance leg's thigh, shank and foot move nearly as one link; Ramírez
models their small relative motions with passive elements. The paper therefore drives
the walk from 12 % to 50 % of the cycle (single support, Rose & Gamble's phases) with

* the **stance** (right) knee and ankle **passive**: linear torsional spring-dampers
  τ = −k·(θ − θ₀) − d·θ̇ ([`PassiveElastic`][humanbody.underactuated.fit.PassiveElastic]);
* the stance hip and the **swing** (left) hip, knee and ankle **actuated** by step torques:
  n constant levels over equal parts of the interval
  ([`StepActuated`][humanbody.underactuated.fit.StepActuated]);

and fits the step levels and the passive k, d, θ₀ by shooting so that the joint angles
follow Winter's. That choice is the default of
[`UnderactuatedConfig`][humanbody.underactuated.fit.UnderactuatedConfig]; any joint can
be made passive or actuated by giving another mapping.

**An addition to the paper's model** (on by default, ``trunk_pd=None`` removes it): the
trunk, two thirds of the body's mass lumped on the pelvis, is an inverted pendulum on the
stance hip, and torques fixed in advance balance it only on a knife edge (the fitted pure
model tracks Winter's trunk, but a 0.1 rad/s error in its initial pitch rate grows to 6°
by 50 %). A PD on the trunk (pelvis) pitch acting through the stance hip,
τ_hip += −(−K_p·(φ − φ*(t)) − K_d·(φ̇ − φ̇*(t))) with φ*(t) Winter's trunk angle (the
minus: the hip torque acts on the thigh, its reaction on the pelvis), K_p = 800 N·m/rad,
K_d = 80 N·m·s/rad ([`TrunkPD`][humanbody.underactuated.fit.TrunkPD]), keeps it upright; the step
torques are fitted on
top of it.

The simulation ([`simulate`][humanbody.dynamics.forward.simulate]) starts from Winter's
state at 12 %
(q, v interpolated in the cycle) with the ground contact on the **stance foot only**
(single support: the swing foot is off the ground by definition; the model's swing foot,
hung from the right hip marker, passes 1 cm *below* the stance foot's level at 30 %, a
skin-marker artefact, see [`inverse`][humanbody.dynamics.inverse]). The contact constants and the
sole
offsets are inputs; [`nominal_contact`][humanbody.underactuated.fit.nominal_contact] gives K =
5·10⁴ N/m and D = 100 N·s/m per point with the ground at the height where the stance foot at 12 %
carries the vertical force Winter measured there.

The fit ([`fit_underactuated`][humanbody.underactuated.fit.fit_underactuated]) is a bounded
least-squares shooting
(``scipy.optimize.least_squares``, trust-region reflective) on the residuals

    r = [θ − θ_W, w_t·(φ − φ_W), w_v·(θ̇ − θ̇_W), w_v·w_t·(φ̇ − φ̇_W)]

over the six joint angles θ and the trunk pitch φ at Winter's samples inside the interval
(w_v = 0.05 s makes 1 rad/s weigh as 0.05 rad; w_t = 2). It starts from inverse-dynamics
torques with Winter's measured ground reaction
([`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics], averaged per step
interval) and passive
constants fitted to them by linear least squares; further starts perturb them. Dampings
are bounded ≥ 0 and below I/h, half the damping the explicit step can take on the segment
of inertia I that the joint moves. The finite-difference Jacobian (one rollout per
parameter) is one [`simulate_batch`][humanbody.dynamics.batch.simulate_batch] call: each
column's parameters
are one rollout, the step levels, springs and trunk PD one vectorised torque function
over the batch. The batch integrates with semi-implicit Euler on a planar body only, and
a batch stops at its first diverged rollout; with ``integrator="rk4"``, a body the batch
does not take, or a Jacobian with a diverged column, the columns run one ``simulate``
each on a process pool instead (the same columns, to rounding).

Beyond the paper,
[`UnderactuatedConfig.stride`][humanbody.underactuated.fit.UnderactuatedConfig.stride] fits the
whole stride with the same machinery (every joint a step torque, knees and ankles with a parallel
spring, both feet in contact, the trunk PD shared by the stance hips) over a growing horizon
(``_fit_by_stages``); see ``docs/forward.md``.

Angles are compared with the model's reference trajectory
([`winter_stride_trajectory`][humanbody.io.winter.winter_stride_trajectory]:
joint angles from Winter's A.3
segment angles, the pelvis pitch symmetrised over the half stride), torques with Winter's
A.5 moments (the right leg; the left leg's are the right's half a stride later). The
paper's figure 6 compares with Chapman (2008), which is not available here.

**Any trial.** Everything above that is Winter's (the measured reactions of the initial
guess and of the nominal ground, the stride's stance gates, the moments of the metrics) is
read from a [`Trial`][humanbody.trial.record.Trial] (``trial=``); without one the functions load
Winter's stride ([`load_winter_trial`][humanbody.io.winter.load_winter_trial]),
and only then.
[`trial_single_support`][humanbody.underactuated.fit.trial_single_support] places a trial's own
single support (the other foot's toe-off to its heel strike) in the stance leg's gait cycle, so
that the same fit runs from the trial's state at the window's start against its angles, velocities
and reference moments (``humanbody simulate --opensim-setup``).
"""

from __future__ import annotations

import bisect
import itertools
import math
import multiprocessing
import os
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pinocchio as pin
import scipy.optimize

from .._validate import finite_float, float_in_range, nonnegative_float, one_of, positive_float
from ..contact.law import ContactParams
from ..dynamics.batch import compute_batch_dynamics, simulate_batch
from ..dynamics.forward import (
    INTEGRATORS,
    JointDrive,
    PassiveJoint,
    SimulationResult,
    StepTorque,
    simulate,
)
from ..exceptions import FitError, InputError, SimulationError
from ..model.load import GRAVITY_M_S2, BodyModel
from ..trial.phases import ROSE_GAMBLE_PHASES
from ..trial.record import Trial
from ..trial.trajectory import Trajectory
from ..trial.winter_gait import WinterGait

__all__ = [
    "ROLES",
    "SIDES",
    "STRIDE_ROLES",
    "UPRIGHT_PELVIS_HEIGHT_M",
    "PassiveElastic",
    "StepActuated",
    "TrialWindow",
    "TrunkPD",
    "UnderactuatedConfig",
    "UnderactuatedParams",
    "UnderactuatedResult",
    "build_contact_body",
    "compute_tracking_metrics",
    "evaluate_underactuated",
    "fit_underactuated",
    "nominal_contact",
    "plot_angles",
    "plot_torques",
    "state_at_cycle",
    "trial_single_support",
]

SIDES = ("right", "left")
_JOINTS = ("hip", "knee", "ankle")
#: Joint roles of single support, named by the leg's phase.
ROLES = tuple(f"{leg}_{j}" for leg in ("stance", "swing") for j in _JOINTS)
#: Joint roles of the whole stride, named by side.
STRIDE_ROLES = tuple(f"{side}_{j}" for side in SIDES for j in _JOINTS)
#: The pelvis origin (lumbar joint centre) counts as upright while it stays this far above
#: the ground [m]: 80 % of its lowest height in Winter's walk (0.89 m above the floor).
UPRIGHT_PELVIS_HEIGHT_M = 0.7
#: Nominal contact constants per point (K [N/m], D [N·s/m]); D is limited by the explicit
#: integrator (docs/forward.md: D = 10³ needs h ≤ 2·10⁻⁴ s on the light foot).
NOMINAL_STIFFNESS_N_PER_M = 5.0e4
NOMINAL_DAMPING_NS_PER_M = 100.0
_DEFAULT_VELOCITY_WEIGHT_S = 0.05
_DEFAULT_TRUNK_WEIGHT = 2.0
# Internal scaling of the fitted parameters (one unit of the search variable).
_SCALE = {"level": 10.0, "stiffness": 100.0, "damping": 1.0, "rest": 0.1}
# Finite-difference step in the scaled variables: 0.1 N·m, 1 N·m/rad, 0.01 N·m·s/rad, 1 mrad.
_FD_STEP = 1.0e-2
# Residual of a diverged rollout [rad]: larger than any tracking error that matters.
_FAILED_RESIDUAL = 10.0


# --- configuration -------------------------------------------------------------------------


@dataclass(frozen=True)
class PassiveElastic:
    """A joint with a passive torsional spring-damper τ = −k·(θ − θ₀) − d·θ̇.

    The values are the fit's start; ``None`` estimates them from the inverse-dynamics
    torques (linear least squares over the interval).

    Attributes:
        stiffness_Nm_per_rad: Start of k [N·m/rad], >= 0, or ``None``.
        damping_Nms_per_rad: Start of d [N·m·s/rad], >= 0, or ``None``.
        rest_angle_rad: Start of θ₀ [rad], or ``None``.
        max_stiffness_Nm_per_rad: Bound on k in the fit [N·m/rad], > 0.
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
            θ₀ = Winter's mean angle over the interval.
    """

    n_levels: int = 8
    max_torque_Nm: float = 400.0
    spring: PassiveElastic | None = None

    def __post_init__(self) -> None:
        if isinstance(self.n_levels, bool) or not isinstance(self.n_levels, int | np.integer):
            raise InputError(f"n_levels must be an integer >= 1, got {self.n_levels!r}")
        if self.n_levels < 1:
            raise InputError(f"n_levels must be >= 1, got {self.n_levels!r}")
        object.__setattr__(self, "n_levels", int(self.n_levels))
        object.__setattr__(
            self, "max_torque_Nm", positive_float("max_torque_Nm", self.max_torque_Nm, "N·m")
        )
        if self.spring is not None and not isinstance(self.spring, PassiveElastic):
            raise InputError(f"spring must be a PassiveElastic or None, got {self.spring!r}")


@dataclass(frozen=True)
class TrunkPD:
    """A PD on the trunk (pelvis) pitch through a hip, tracking Winter's trunk angle.

    Attributes:
        stiffness_Nm_per_rad: K_p [N·m/rad], >= 0.
        damping_Nms_per_rad: K_d [N·m·s/rad], >= 0.
        role: The hip that carries it (``"stance_hip"``; in a stride config, ``"stance"``
            means the hip of whichever leg is in stance, both halves in double support).
    """

    stiffness_Nm_per_rad: float = 800.0
    damping_Nms_per_rad: float = 80.0
    role: str = "stance_hip"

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

    The default is the paper's single support: stance knee and ankle passive, the stance
    hip and the swing leg's three joints step-actuated, plus the trunk PD on the stance
    hip (an addition, see the module docstring), from 12 % to 50 % of the cycle with the
    right leg in stance.

    Attributes:
        joints: Role → [`StepActuated`][humanbody.underactuated.fit.StepActuated] or
            [`PassiveElastic`][humanbody.underactuated.fit.PassiveElastic], one entry for
            each of [`ROLES`][humanbody.underactuated.fit.ROLES] (single support) or of
            [`STRIDE_ROLES`][humanbody.underactuated.fit.STRIDE_ROLES] (a stride:
            joints named by side).
        trunk_pd: The trunk PD, or ``None`` for the paper's pure model.
        stance_side: The stance leg of single support, ``"right"`` or ``"left"``.
        start_pct: Start of the interval [% of the cycle].
        end_pct: End of the interval [% of the cycle].
        contact_sides: Feet with ground contact; default the stance foot (single support)
            or both feet (a stride config).
    """

    joints: Mapping[str, StepActuated | PassiveElastic] = field(default_factory=_paper_joints)
    trunk_pd: TrunkPD | None = field(default_factory=TrunkPD)
    stance_side: str = "right"
    start_pct: float = ROSE_GAMBLE_PHASES.opposite_toe_off_pct
    end_pct: float = ROSE_GAMBLE_PHASES.opposite_heel_contact_pct
    contact_sides: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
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
        if self.trunk_pd is not None and not isinstance(self.trunk_pd, TrunkPD):
            raise InputError(f"trunk_pd must be a TrunkPD or None, got {self.trunk_pd!r}")
        one_of("stance_side", self.stance_side, SIDES)
        start = float_in_range("start_pct", self.start_pct, 0.0, 100.0, "%")
        end = float_in_range("end_pct", self.end_pct, 0.0, 100.0, "%")
        if not start < end:
            raise InputError(f"start_pct ({start:g}) must be < end_pct ({end:g})")
        object.__setattr__(self, "start_pct", start)
        object.__setattr__(self, "end_pct", end)
        if self.trunk_pd is not None:
            valid = ("stance_hip", "swing_hip") if not self.is_stride else ("stance", *SIDES)
            role = self.trunk_pd.role
            ok = role in valid or (self.is_stride and role in ("right_hip", "left_hip"))
            if not ok:
                raise InputError(
                    f"trunk_pd.role {role!r} does not fit this config; valid: {list(valid)}"
                    + (" or right_hip, left_hip" if self.is_stride else "")
                )
        sides = self.contact_sides
        if sides is None:
            sides = SIDES if self.is_stride else (self.stance_side,)
        sides = tuple(sides)
        if not sides or any(s not in SIDES for s in sides) or len(set(sides)) != len(sides):
            raise InputError(f"contact_sides must be distinct sides from {SIDES}, got {sides!r}")
        object.__setattr__(self, "contact_sides", sides)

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
    def stride(cls, n_levels: int = 16, trunk_pd: TrunkPD | None = None) -> UnderactuatedConfig:
        """Every joint step-actuated over the whole stride, knees and ankles with a parallel
        spring-damper (without it an unloaded foot under a push-off torque spins), both feet
        in contact, the trunk PD on the stance hip(s) (beyond the paper)."""
        spring = PassiveElastic()
        return cls(
            joints={
                role: StepActuated(n_levels=n_levels, spring=None if "hip" in role else spring)
                for role in STRIDE_ROLES
            },
            trunk_pd=trunk_pd or TrunkPD(role="stance"),
            start_pct=0.0,
            end_pct=100.0,
        )


@dataclass(frozen=True)
class UnderactuatedParams:
    """The fitted parameters of the model.

    Attributes:
        switch_times_s: Start of each step level per actuated role, in simulation time
            (0 at the start of the interval) [s].
        levels_Nm: Actuated role → its step levels [N·m].
        passive: Passive role → its spring-damper.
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


@dataclass(frozen=True, eq=False)
class UnderactuatedResult:
    """A simulation of the underactuated model, its metrics and how it was obtained.

    Attributes:
        params: The model's parameters.
        config: The configuration.
        contact: The contact constants.
        sole_offsets_m: (x, y) offsets of the sole points in the foot SCS [m], (4, 2).
        simulation: The simulated trajectory (time 0 at ``config.start_pct``).
        cycle_pct: Percent of the cycle of each simulation sample [%], (n,).
        joint_torque_Nm: Role → simulated joint torque [N·m] (passive + steps + PD), (n,).
        metrics: Per role ``<role>_angle_rmse_deg``, ``<role>_angle_r``,
            ``<role>_velocity_rmse_rad_s``, ``<role>_velocity_r``,
            ``<role>_torque_rmse_Nm_per_kg``, ``<role>_torque_r``; ``trunk_angle_rmse_deg``,
            ``trunk_angle_r``, ``trunk_velocity_rmse_rad_s``, ``trunk_end_error_deg``,
            ``pelvis_min_height_m`` (above the ground), ``upright``, ``steps``, ``wall_s``
            (the final simulation).
        cost: ½·Σr² of the fit's residuals at the parameters.
        n_iterations: Residual evaluations of the least squares (scipy's ``nfev``), all
            starts and stages; 0 for an evaluation.
        n_evaluations: Rollouts (residuals and Jacobian columns, all starts).
        n_starts: Starts of the fit (0 for an evaluation).
        wall_time_s: Wall-clock time of the fit or evaluation [s].
        start_costs: Final cost of each start.
    """

    params: UnderactuatedParams
    config: UnderactuatedConfig
    contact: ContactParams
    sole_offsets_m: np.ndarray
    simulation: SimulationResult
    cycle_pct: np.ndarray
    joint_torque_Nm: Mapping[str, np.ndarray]
    metrics: Mapping[str, float | bool | int]
    cost: float
    n_iterations: int
    n_evaluations: int
    n_starts: int
    wall_time_s: float
    start_costs: tuple[float, ...] = ()


# --- state, contact and the contact body ------------------------------------------------------


def _pelvis_pitch(trajectory: Trajectory) -> np.ndarray:
    return np.unwrap(np.arctan2(trajectory.q[:, 3], trajectory.q[:, 2]))


def state_at_cycle(
    body: BodyModel, trajectory: Trajectory, cycle_pct: float
) -> tuple[np.ndarray, np.ndarray]:
    """Winter's state (q, v) at a percentage of the cycle, linearly interpolated.

    The planar root's angle is interpolated as an angle (cos, sin rebuilt).

    Args:
        body: The planar model of the trajectory.
        trajectory: The reference motion.
        cycle_pct: Where [%], inside the trajectory's cycle range.

    Returns:
        q (nq,) and v (nv,).
    """
    pct = np.asarray(trajectory.cycle_pct, dtype=float)
    at = float_in_range("cycle_pct", cycle_pct, float(pct[0]), float(pct[-1]), "%")
    if body.base != "planar" or trajectory.q.shape[1] != body.model.nq:
        raise InputError("state_at_cycle needs the planar model of the trajectory")
    q = np.array([np.interp(at, pct, column) for column in trajectory.q.T])
    angle = float(np.interp(at, pct, _pelvis_pitch(trajectory)))
    q[2], q[3] = math.cos(angle), math.sin(angle)
    v = np.array([np.interp(at, pct, column) for column in trajectory.v.T])
    return q, v


def _sole_offsets(sole_offsets_m: object) -> np.ndarray:
    if sole_offsets_m is None:
        return np.zeros((4, 2))
    offsets = np.asarray(sole_offsets_m, dtype=float)
    if offsets.shape == (4,):
        offsets = np.stack([np.zeros(4), offsets], axis=1)
    if offsets.shape != (4, 2) or not np.all(np.isfinite(offsets)):
        raise InputError(
            "sole_offsets_m must be finite with shape (4,) (y) or (4, 2) ((x, y) in the foot"
            f" SCS, heel → toe) [m], got shape {offsets.shape}"
        )
    return offsets


def build_contact_body(
    body: BodyModel, sides: Sequence[str] = SIDES, sole_offsets_m: np.ndarray | None = None
) -> BodyModel:
    """A copy of the body whose contact points are those of ``sides``, moved by offsets.

    [`simulate`][humanbody.dynamics.forward.simulate] puts the contact on every point of
    ``body.contact_frame_ids``; this copy keeps only the feet that may touch the ground
    and moves each sole point by its (x, y) offset in the foot SCS (as
    [`fit_contact`][humanbody.dynamics.tuning.fit_contact] tunes them). The original model is not
    changed.

    Args:
        body: The body.
        sides: Feet that keep their contact points.
        sole_offsets_m: Offsets of the 4 points (heel → toe) [m], (4, 2) or (4,) for y.

    Returns:
        The new body (its own ``pin.Model``).
    """
    if not isinstance(body, BodyModel):
        raise InputError(f"body must be a humanbody BodyModel, got {type(body).__name__}")
    sides = tuple(sides)
    for side in sides:
        if side not in body.contact_frame_ids:
            raise InputError(f"sides must be among {tuple(body.contact_frame_ids)}, got {side!r}")
    offsets = _sole_offsets(sole_offsets_m)
    model = pin.Model(body.model)
    for side in sides:
        ids = body.contact_frame_ids[side]
        if len(ids) != len(offsets):
            raise InputError(f"the {side} foot has {len(ids)} contact points, offsets 4")
        for fid, (dx, dy) in zip(ids, offsets, strict=True):
            frame = model.frames[fid]
            placement = frame.placement.copy()
            placement.translation = placement.translation + np.array([dx, dy, 0.0])
            frame.placement = placement
            model.frames[fid] = frame
    return BodyModel(
        model,
        body.base,
        body.urdf_text,
        {side: body.contact_frame_ids[side] for side in sides},
        body.body_mass_kg,
    )


# --- the trial: reference motion, reactions, moments ---------------------------------------


def _winter_trial(body: BodyModel, gait: WinterGait | None = None) -> Trial:
    """Winter's stride as a trial
    ([`load_winter_trial`][humanbody.io.winter.load_winter_trial]), loaded
    only when no trial is given."""
    from ..io.winter import load_winter_trial

    return load_winter_trial(body, gait)


def _resolve_trial(body: BodyModel, trial: object, gait: object = None) -> Trial:
    """The trial to compare with: the one given, else Winter's stride (loaded now). A
    [`WinterGait`][humanbody.trial.winter_gait.WinterGait] (as ``gait=`` or in place of the trial)
    is still
    taken, with a `DeprecationWarning`, as ``load_winter_trial(body, gait)``."""
    if isinstance(trial, WinterGait):
        trial, gait = None, trial if gait is None else gait
    if gait is not None:
        if trial is not None:
            raise InputError("give trial or gait (deprecated), not both")
        if not isinstance(gait, WinterGait):
            raise InputError(f"gait must be a WinterGait, got {type(gait).__name__}")
        warnings.warn(
            "gait= is deprecated: pass trial=humanbody.io.winter.load_winter_trial(body, gait)",
            DeprecationWarning,
            stacklevel=3,
        )
        return _winter_trial(body, gait)
    if trial is None:
        return _winter_trial(body)
    if not isinstance(trial, Trial):
        raise InputError(f"trial must be a humanbody Trial or None, got {type(trial).__name__}")
    return trial


def _on_samples(trial: Trial, trajectory: Trajectory) -> bool:
    """Whether the trial's reactions and moments are sampled at the trajectory's samples."""
    return trial.n_samples == trajectory.n_samples and bool(
        np.allclose(trial.time_s, trajectory.time_s, rtol=0.0, atol=1e-9)
    )


def _trial_reactions(trial: Trial, trajectory: Trajectory) -> dict[str, np.ndarray] | None:
    """The trial's measured ground reaction on each foot at the trajectory's samples [N],
    (n, 2) (x, y); ``None`` when the trajectory is sampled otherwise."""
    if not _on_samples(trial, trajectory):
        return None
    return {side: np.asarray(trial.reactions[side].force_in_world_N[:, :2]) for side in SIDES}


def _trial_moments(trial: Trial, trajectory: Trajectory) -> dict[str, np.ndarray] | None:
    """The trial's reference moment on each joint of the model at the trajectory's samples
    [N·m]; ``None`` without reference moments or when the trajectory is sampled otherwise."""
    moments = trial.reference_moments_Nm
    if not moments or not _on_samples(trial, trajectory):
        return None
    return {name: np.asarray(values) for name, values in moments.items()}


def _vertical_loads(trial: Trial) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The trial's cycle % and each foot's measured vertical force there [N]."""
    pct = np.asarray(trial.trajectory.cycle_pct, dtype=float)
    loads = {
        side: np.array(trial.reactions[side].force_in_world_N[:, 1], dtype=float) for side in SIDES
    }
    return pct, loads


@dataclass(frozen=True, eq=False)
class TrialWindow:
    """A trial's single support of one leg, ready for
    [`fit_underactuated`][humanbody.underactuated.fit.fit_underactuated].

    Attributes:
        trial: The trial, its trajectory's ``cycle_pct`` the stance leg's gait cycle (below).
        config: The configuration with ``start_pct``/``end_pct`` at the window.
        window_s: (the other foot's toe-off, its next heel strike) [s].
        cycle_start_s: The stance leg's heel strike at 0 % [s].
        cycle_duration_s: Its cycle's duration [s].
        cycle_source: How the cycle was found (``"heel strikes"``: two heel strikes of the
            stance leg; ``"opposite heel strike at 50 %"``: one, the cycle twice the heel
            strike → opposite heel strike interval; ``"trajectory"``: the trajectory's own).
    """

    trial: Trial
    config: UnderactuatedConfig
    window_s: tuple[float, float]
    cycle_start_s: float
    cycle_duration_s: float
    cycle_source: str


def trial_single_support(
    trial: Trial, config: UnderactuatedConfig | None = None, *, side: str = "right"
) -> TrialWindow:
    """The single support of ``side`` in a trial (``trial.single_support_window(side)``:
    the other foot's toe-off to its heel strike) as the interval of a configuration.

    The interval is given in % of the stance leg's gait cycle, which this defines on the
    trial's samples (linear in time, below 0 before the heel strike and above 100 after
    the cycle): 0 % at the leg's last heel strike before the window; 100 % at its next
    heel strike when the trial has it, else (bilateral symmetry) twice the time from the
    heel strike to the other foot's heel strike that ends the window, which is then at
    50 %. A trial without a heel strike of the leg before the window keeps its
    trajectory's own cycle %.

    Args:
        trial: The trial.
        config: The configuration to place (its joints and trunk PD are kept, its
            ``stance_side`` becomes ``side``); default the paper's.
        side: The stance leg, ``"right"`` or ``"left"``.

    Returns:
        The window.

    Raises:
        DataError: The trial has no single support of ``side``.
        InputError: A bad argument, or a window outside 0–100 % of the trajectory's own
            cycle.
    """
    if not isinstance(trial, Trial):
        raise InputError(f"trial must be a humanbody Trial, got {type(trial).__name__}")
    one_of("side", side, SIDES)
    config = config or UnderactuatedConfig()
    if not isinstance(config, UnderactuatedConfig) or config.is_stride:
        raise InputError("config must be a single-support UnderactuatedConfig")
    start_s, end_s = trial.single_support_window(side)
    strikes = np.asarray(trial.events[side].heel_strike_s, dtype=float)
    before, after = strikes[strikes <= start_s], strikes[strikes > end_s]
    time_s = np.asarray(trial.time_s, dtype=float)
    if before.size:
        origin = float(before[-1])
        if after.size:
            duration, source = float(after[0]) - origin, "heel strikes"
        else:
            duration, source = 2.0 * (end_s - origin), "opposite heel strike at 50 %"
        pct = 100.0 * (time_s - origin) / duration
        trial = replace(trial, trajectory=replace(trial.trajectory, cycle_pct=pct))
    else:
        pct = np.asarray(trial.trajectory.cycle_pct, dtype=float)
        if np.any(np.diff(pct) <= 0.0):
            raise InputError(
                f"trial {trial.name!r} has no {side} heel strike before its single support"
                " and its trajectory's cycle % does not increase: no cycle to place it in"
            )
        origin = float(np.interp(0.0, pct, time_s))
        duration = float((time_s[-1] - time_s[0]) * 100.0 / (pct[-1] - pct[0]))
        source = "trajectory"
    start_pct = float(np.interp(start_s, time_s, pct))
    end_pct = float(np.interp(end_s, time_s, pct))
    if not (0.0 <= start_pct < end_pct <= 100.0):
        raise InputError(
            f"trial {trial.name!r}: the {side} single support {start_s:.3f}–{end_s:.3f} s is at"
            f" {start_pct:.1f}–{end_pct:.1f} % of the cycle ({source}); it must lie in 0–100 %"
        )
    own = config.contact_sides == (config.stance_side,)
    placed = replace(
        config,
        stance_side=side,
        start_pct=start_pct,
        end_pct=end_pct,
        contact_sides=None if own else config.contact_sides,
    )
    return TrialWindow(trial, placed, (start_s, end_s), origin, duration, source)


def nominal_contact(
    body: BodyModel,
    trajectory: Trajectory,
    *,
    stance_side: str = "right",
    at_pct: float = ROSE_GAMBLE_PHASES.opposite_toe_off_pct,
    trial: Trial | None = None,
    stiffness_N_per_m: float = NOMINAL_STIFFNESS_N_PER_M,
    damping_Ns_per_m: float = NOMINAL_DAMPING_NS_PER_M,
    sole_offsets_m: np.ndarray | None = None,
    friction_coefficient: float | None = None,
    gait: WinterGait | None = None,
) -> ContactParams:
    """A contact whose ground carries, at ``at_pct``, the vertical force the trial measured.

    The ground height y_g solves Σᵢ K·max(y_g − yᵢ, 0) = F_y(at_pct) over the stance
    foot's sole points yᵢ in the trajectory's state there (F_y: the trial's measured
    vertical force on that foot, interpolated in its cycle %; for Winter's stride table
    A.5, the left foot's the right's half a stride later). The foot then "just touches"
    with the load it has, so the simulation starts without a drop.

    Args:
        body: The planar model.
        trajectory: The reference motion (the trial's, or one in the same cycle %).
        stance_side: The loaded foot.
        at_pct: Where [%].
        trial: The trial whose reaction sets the load; default Winter's stride
            ([`load_winter_trial`][humanbody.io.winter.load_winter_trial],
            loaded only then).
        stiffness_N_per_m: K_x = K_y per point [N/m].
        damping_Ns_per_m: D_x = D_y per point [N·s/m].
        sole_offsets_m: Sole offsets
            ([`build_contact_body`][humanbody.underactuated.fit.build_contact_body]).
        friction_coefficient: μ of the slipping anchor
            ([`ContactParams`][humanbody.underactuated.fit.ContactParams]), or
            ``None`` for the paper's pure anchored spring.
        gait: Deprecated: Winter's tables, taken as ``load_winter_trial(body, gait)``.

    Returns:
        The contact constants (adhesion clamped).
    """
    one_of("stance_side", stance_side, SIDES)
    k = positive_float("stiffness_N_per_m", stiffness_N_per_m, "N/m")
    d = nonnegative_float("damping_Ns_per_m", damping_Ns_per_m, "N·s/m")
    trial = _resolve_trial(body, trial, gait)
    q, _ = state_at_cycle(body, trajectory, at_pct)
    contact_body = build_contact_body(body, (stance_side,), sole_offsets_m)
    model = contact_body.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    heights = np.sort(
        [data.oMf[f].translation[1] for f in contact_body.contact_frame_ids[stance_side]]
    )
    pct, loads = _vertical_loads(trial)
    load = float(np.interp(at_pct, pct, loads[stance_side]))
    if load <= 0.0:
        raise InputError(
            f"the {stance_side} foot carries no load at {at_pct:g} % of the cycle (F_y ="
            f" {load:.3g} N in trial {trial.name!r}): choose a time in its stance"
        )
    # Piecewise linear in y_g: add the points from the lowest until the load is reached.
    for n in range(1, len(heights) + 1):
        ground = (load / k + heights[:n].sum()) / n
        if n == len(heights) or ground <= heights[n]:
            break
    return ContactParams(
        k, k, d, d, ground_height_m=float(ground), friction_coefficient=friction_coefficient
    )


# --- drives ----------------------------------------------------------------------------------


class _Table:
    """A signal sampled on a uniform time grid, read by linear interpolation (hot loop)."""

    def __init__(self, time_s: np.ndarray, values: np.ndarray, step_s: float = 1e-3):
        grid = np.arange(time_s[0], time_s[-1] + step_s, step_s)
        self.t0, self.step = float(grid[0]), step_s
        self.values = np.interp(grid, time_s, values).tolist()
        self.last = len(self.values) - 2

    def __call__(self, t: float) -> float:
        u = (t - self.t0) / self.step
        i = min(max(int(u), 0), self.last)
        frac = min(max(u - i, 0.0), 1.0)
        return self.values[i] + frac * (self.values[i + 1] - self.values[i])


class _TrunkTracking:
    """τ = step(t) − (−K_p·(φ − φ*(t)) − K_d·(φ̇ − φ̇*(t))) · gate(t) on a hip."""

    def __init__(self, step, kp, kd, target, rate, gate=None):
        self.step, self.kp, self.kd = step, kp, kd
        self.target, self.rate, self.gate = target, rate, gate

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> float:
        pitch = math.atan2(q[3], q[2])
        pd = self.kp * (pitch - self.target(t)) + self.kd * (v[2] - self.rate(t))
        if self.gate is not None:
            pd *= self.gate(t)
        base = self.step(t, q, v) if self.step is not None else 0.0
        return base + pd


# --- the shooting problem ----------------------------------------------------------------------


def _child_inertia_kg_m2(body: BodyModel, joint_name: str) -> float:
    """Inertia about the joint axis (Z) of the joint's own body (the segment it moves)."""
    model = body.model
    inertia = model.inertias[body.joint_id(joint_name)]
    lever = inertia.lever
    return float(inertia.inertia[2, 2] + inertia.mass * (lever[0] ** 2 + lever[1] ** 2))


class _Shooting:
    """The rollout and the residuals of one configuration (picklable state only by fork)."""

    def __init__(
        self,
        body: BodyModel,
        trajectory: Trajectory,
        config: UnderactuatedConfig,
        contact: ContactParams,
        sole_offsets_m: np.ndarray,
        dt_s: float,
        integrator: str,
        velocity_weight_s: float,
        trunk_weight: float,
        height_weight_per_m: float,
        trial: Trial,
    ):
        self.body, self.config, self.contact = body, config, contact
        self.trajectory, self.trial = trajectory, trial
        self.dt_s, self.integrator = dt_s, integrator
        self.sim_body = build_contact_body(body, config.contact_sides, sole_offsets_m)
        pct = np.asarray(trajectory.cycle_pct, dtype=float)
        if config.start_pct < pct[0] or config.end_pct > pct[-1]:
            raise InputError(
                f"the interval {config.start_pct:g}–{config.end_pct:g} % is outside the"
                f" trajectory's {pct[0]:g}–{pct[-1]:g} %"
            )
        time_s = np.asarray(trajectory.time_s, dtype=float)
        self.t0_s = float(np.interp(config.start_pct, pct, time_s))
        self.duration_s = float(np.interp(config.end_pct, pct, time_s)) - self.t0_s
        self.steps = max(1, math.ceil(self.duration_s / dt_s - 1e-9))
        self.q0, self.v0 = state_at_cycle(body, trajectory, config.start_pct)
        self.pct_per_s = (pct[-1] - pct[0]) / (time_s[-1] - time_s[0])
        tol = 1e-9
        self.samples = np.flatnonzero(
            (pct >= config.start_pct - tol) & (pct <= config.end_pct + tol)
        )
        if self.samples.size < 3:
            raise InputError(
                f"the interval {config.start_pct:g}–{config.end_pct:g} % holds"
                f" {self.samples.size} samples of the trajectory; it needs >= 3"
            )
        sample_t = time_s[self.samples] - self.t0_s
        u = np.clip(sample_t / dt_s, 0.0, self.steps)
        self.index = np.minimum(np.floor(u).astype(int), self.steps - 1)
        self.frac = (u - self.index)[:, None]
        self.roles = config.roles
        self.joint_names = {role: config.joint_name(role) for role in self.roles}
        self.iq = [body.q_index(self.joint_names[r]) for r in self.roles]
        self.iv = [body.v_index(self.joint_names[r]) for r in self.roles]
        self.target_q = trajectory.q[self.samples][:, self.iq]
        self.target_v = trajectory.v[self.samples][:, self.iv]
        self.target_pitch = _pelvis_pitch(trajectory)[self.samples]
        self.target_rate = trajectory.v[self.samples, 2]
        self.w_v, self.w_trunk = velocity_weight_s, trunk_weight
        self.w_height = height_weight_per_m
        self.target_height = trajectory.q[self.samples, 1]
        traj_t = time_s - self.t0_s
        self.pitch_table = _Table(traj_t, _pelvis_pitch(trajectory))
        self.rate_table = _Table(traj_t, trajectory.v[:, 2])
        self.gates = self._stance_gates(traj_t, trial)
        self._layout()

    def _stance_gates(self, traj_t: np.ndarray, trial: Trial) -> dict[str, _Table]:
        """For the stride PD on the stance hip: the share of each hip, from the trial's
        measured vertical reactions (Winter's: the right foot, left = half a stride
        later), 0…1."""
        pd = self.config.trunk_pd
        if pd is None or pd.role != "stance":
            return {}
        pct, loads = _vertical_loads(trial)
        right = np.clip(loads["right"], 0.0, None)
        left = np.clip(loads["left"], 0.0, None)
        total = np.maximum(right + left, 1e-9)
        own = np.interp(self.trajectory.cycle_pct, pct, right / total)
        return {
            "right_hip": _Table(traj_t, own),
            "left_hip": _Table(traj_t, 1.0 - own),
        }

    def _layout(self) -> None:
        """Slots of the parameter vector: (role, kind, index) with bounds and scale."""
        slots, lower, upper, scale = [], [], [], []
        self.switch_times = {}
        for role in self.roles:
            spec = self.config.joints[role]
            spring = spec.spring if isinstance(spec, StepActuated) else spec
            if isinstance(spec, StepActuated):
                n = spec.n_levels
                self.switch_times[role] = tuple(np.linspace(0.0, self.duration_s, n + 1)[:-1])
                for i in range(n):
                    slots.append((role, "level", i))
                    lower.append(-spec.max_torque_Nm)
                    upper.append(spec.max_torque_Nm)
                    scale.append(_SCALE["level"])
            if spring is None:
                continue
            inertia = _child_inertia_kg_m2(self.body, self.joint_names[role])
            # Explicit damping is stable for h·d/I < 2: keep a factor 2 below.
            max_damping = inertia / self.dt_s
            for kind, lo, hi in (
                ("stiffness", 0.0, spring.max_stiffness_Nm_per_rad),
                ("damping", 0.0, max_damping),
                ("rest", -math.radians(90.0), math.radians(90.0)),
            ):
                slots.append((role, kind, 0))
                lower.append(lo)
                upper.append(hi)
                scale.append(_SCALE[kind])
        self.slots = slots
        self.lower, self.upper = np.array(lower), np.array(upper)
        self.scale = np.array(scale)
        self.passive_roles = tuple(dict.fromkeys(r for r, k, _ in slots if k != "level"))

    # parameters <-> vector
    def params_from(self, x_phys: np.ndarray) -> UnderactuatedParams:
        levels: dict[str, list[float]] = {}
        passive: dict[str, dict[str, float]] = {}
        for (role, kind, _), value in zip(self.slots, x_phys.tolist(), strict=True):
            if kind == "level":
                levels.setdefault(role, []).append(value)
            else:
                passive.setdefault(role, {})[kind] = value
        return UnderactuatedParams(
            switch_times_s={r: self.switch_times[r] for r in levels},
            levels_Nm={r: tuple(v) for r, v in levels.items()},
            passive={
                r: PassiveJoint(max(p["stiffness"], 0.0), max(p["damping"], 0.0), p["rest"])
                for r, p in passive.items()
            },
        )

    def vector_from(self, params: UnderactuatedParams) -> np.ndarray:
        x = []
        for role, kind, i in self.slots:
            if kind == "level":
                x.append(params.levels_Nm[role][i])
            else:
                spring = params.passive[role]
                x.append(
                    {
                        "stiffness": spring.stiffness_Nm_per_rad,
                        "damping": spring.damping_Nms_per_rad,
                        "rest": spring.rest_angle_rad,
                    }[kind]
                )
        return np.array(x, dtype=float)

    def check_params(self, params: UnderactuatedParams) -> None:
        if not isinstance(params, UnderactuatedParams):
            raise InputError(f"params must be UnderactuatedParams, got {type(params).__name__}")
        want_levels = {r: len(t) for r, t in self.switch_times.items()}
        have_levels = {r: len(v) for r, v in params.levels_Nm.items()}
        want_passive = set(self.passive_roles)
        if have_levels != want_levels or set(params.passive) != want_passive:
            raise InputError(
                f"params do not fit the config: it needs levels {want_levels} and passive"
                f" joints {sorted(want_passive)}, got levels {have_levels} and passive"
                f" {sorted(params.passive)}"
            )

    # rollouts
    def drives(self, params: UnderactuatedParams) -> dict:
        drives = {}
        pd = self.config.trunk_pd
        pd_roles = {}
        if pd is not None:
            if pd.role == "stance":
                pd_roles = {f"{side}_hip": self.gates[f"{side}_hip"] for side in SIDES}
            else:
                pd_roles = {pd.role: None}
        for role in self.roles:
            step = None
            if role in params.levels_Nm:
                step = StepTorque(params.switch_times_s[role], params.levels_Nm[role])
            actuation = step
            if role in pd_roles:
                actuation = _TrunkTracking(
                    step,
                    pd.stiffness_Nm_per_rad,
                    pd.damping_Nms_per_rad,
                    self.pitch_table,
                    self.rate_table,
                    pd_roles[role],
                )
            drives[self.joint_names[role]] = JointDrive(
                passive=params.passive.get(role), actuation=actuation
            )
        return drives

    def simulate(self, params: UnderactuatedParams, steps: int | None = None) -> SimulationResult:
        """Roll the model out over the interval, or over its first ``steps`` steps."""
        steps = self.steps if steps is None else steps
        return simulate(
            self.sim_body,
            self.q0,
            self.v0,
            steps * self.dt_s,
            self.dt_s,
            contact=self.contact,
            drives=self.drives(params),
            integrator=self.integrator,
        )

    def rows_within(self, steps: int | None) -> np.ndarray:
        """The samples a rollout of ``steps`` steps reaches (all for ``None``)."""
        if steps is None or steps >= self.steps:
            return np.arange(self.samples.size)
        return np.flatnonzero(self.index < steps)

    def at_samples(self, values: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Linear interpolation of per-step records at the trajectory's samples."""
        index, frac = self.index, self.frac
        if rows is not None:
            index, frac = index[rows], frac[rows]
        low, high = values[index], values[index + 1]
        return low + frac * (high - low)

    def residual_of(self, result: SimulationResult, steps: int | None = None) -> np.ndarray:
        return self._residual_from(result.q, result.v, steps)

    def _residual_from(self, q_steps: np.ndarray, v_steps: np.ndarray, steps: int | None):
        rows = self.rows_within(steps)
        q = self.at_samples(q_steps, rows)
        v = self.at_samples(v_steps, rows)
        pitch = np.arctan2(q[:, 3], q[:, 2])
        parts = [
            (q[:, self.iq] - self.target_q[rows]).ravel(),
            self.w_trunk * (pitch - self.target_pitch[rows]),
            self.w_v * (v[:, self.iv] - self.target_v[rows]).ravel(),
            self.w_v * self.w_trunk * (v[:, 2] - self.target_rate[rows]),
        ]
        if self.w_height:
            parts.append(self.w_height * (q[:, 1] - self.target_height[rows]))
        return np.concatenate(parts)

    def n_residuals(self, steps: int | None = None) -> int:
        per_sample = 2 * (len(self.roles) + 1) + (1 if self.w_height else 0)
        return self.rows_within(steps).size * per_sample

    def residual(self, x_scaled: np.ndarray, steps: int | None = None) -> np.ndarray:
        params = self.params_from(np.asarray(x_scaled) * self.scale)
        try:
            return self.residual_of(self.simulate(params, steps), steps)
        except SimulationError as error:
            # Kept for the fit's own error: the simulation's message says which joint ran
            # away when, and which step size would do.
            self.last_divergence = str(error)
            return np.full(self.n_residuals(steps), _FAILED_RESIDUAL)

    # batched rollouts
    def batch_supported(self) -> bool:
        """Whether `residuals_batch` applies: semi-implicit Euler on a body that
        [`compute_batch_dynamics`][humanbody.dynamics.batch.compute_batch_dynamics] accepts
        (a planar tree)."""
        if self.integrator != "semi-implicit-euler":
            return False
        try:
            compute_batch_dynamics(
                self.sim_body,
                self.q0[None],
                self.v0[None],
                np.zeros((1, self.sim_body.model.nv)),
                self.contact,
            )
        except InputError:
            return False
        return True

    def _batch_torques(self, params: Sequence[UnderactuatedParams]):
        """The torques of `drives` for N parameter sets as one function
        ``(t, q (N, nq), v (N, nv)) -> (N, nv)``, term for term in ``simulate``'s order
        (spring, then the step level plus the gated trunk PD)."""
        pd = self.config.trunk_pd
        pd_roles: dict = {}
        if pd is not None:
            if pd.role == "stance":
                pd_roles = {f"{side}_hip": self.gates[f"{side}_hip"] for side in SIDES}
            else:
                pd_roles = {pd.role: None}
        terms = []
        for k, role in enumerate(self.roles):
            levels = times = spring = None
            if role in params[0].levels_Nm:
                times = params[0].switch_times_s[role]
                levels = np.array([p.levels_Nm[role] for p in params])
            if role in params[0].passive:
                springs = [p.passive[role] for p in params]
                spring = (
                    np.array([-s.stiffness_Nm_per_rad for s in springs]),
                    np.array([s.damping_Nms_per_rad for s in springs]),
                    np.array([s.rest_angle_rad for s in springs]),
                )
            terms.append((self.iq[k], self.iv[k], times, levels, spring, role in pd_roles))
        n, nv = len(params), self.sim_body.model.nv
        kp = pd.stiffness_Nm_per_rad if pd is not None else 0.0
        kd = pd.damping_Nms_per_rad if pd is not None else 0.0
        gates = {self.iv[self.roles.index(r)]: g for r, g in pd_roles.items() if r in self.roles}

        def torques(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
            tau = np.zeros((n, nv))
            if gates:
                pitch_error = np.arctan2(q[:, 3], q[:, 2]) - self.pitch_table(t)
                rate_error = v[:, 2] - self.rate_table(t)
            for iq, iv, times, levels, spring, tracked in terms:
                actuation = None
                if levels is not None:
                    i = bisect.bisect_right(times, t) - 1
                    actuation = levels[:, i] if i >= 0 else 0.0
                if tracked:
                    feedback = kp * pitch_error + kd * rate_error
                    if gates[iv] is not None:
                        feedback *= gates[iv](t)
                    actuation = feedback if actuation is None else actuation + feedback
                if spring is not None:
                    minus_k, damping, rest = spring
                    tau[:, iv] = minus_k * (q[:, iq] - rest) - damping * v[:, iv]
                if actuation is not None:
                    tau[:, iv] += actuation
            return tau

        return torques

    def residuals_batch(
        self, x_scaled: Sequence[np.ndarray], steps: int | None = None, num_threads: int = 1
    ) -> list[np.ndarray]:
        """The residuals of N parameter vectors from one
        [`simulate_batch`][humanbody.underactuated.fit.simulate_batch] call.

        Raises:
            SimulationError: A rollout diverged (the batch stops there).
        """
        params = [self.params_from(np.asarray(x) * self.scale) for x in x_scaled]
        steps = self.steps if steps is None else steps
        n = len(params)
        result = simulate_batch(
            self.sim_body,
            np.tile(self.q0, (n, 1)),
            np.tile(self.v0, (n, 1)),
            steps * self.dt_s,
            self.dt_s,
            contact=self.contact,
            torques=self._batch_torques(params),
            num_threads=num_threads,
        )
        return [self._residual_from(result.q[i], result.v[i], steps) for i in range(n)]


# Each worker process of the Jacobian pool holds one problem, inherited by fork.
_WORKER: dict = {}


def _worker_init(problem: _Shooting) -> None:
    _WORKER["problem"] = problem


def _worker_residual(task: tuple[np.ndarray, int | None]) -> np.ndarray:
    return _WORKER["problem"].residual(*task)


class _Evaluator:
    """Residuals and forward-difference Jacobians.

    The Jacobian's columns are one batch of rollouts (`_Shooting.residuals_batch`,
    ``n_workers`` ABA threads) when the problem allows it, else, and for a batch with a
    diverged rollout, one ``simulate`` each on a pool of ``n_workers`` processes, started
    on first use.
    """

    def __init__(self, problem: _Shooting, n_workers: int):
        self.problem = problem
        self.n_workers = n_workers
        self.pool = None
        self.n_evaluations = 0
        self._last: tuple[bytes, np.ndarray] | None = None
        self.batched = problem.batch_supported()
        if not self.batched:
            self._start_pool()

    def _start_pool(self) -> None:
        if self.n_workers > 1 and "fork" in multiprocessing.get_all_start_methods():
            context = multiprocessing.get_context("fork")
            self.pool = context.Pool(
                self.n_workers, initializer=_worker_init, initargs=(self.problem,)
            )

    def close(self) -> None:
        if self.pool is not None:
            self.pool.terminate()
            self.pool.join()
            self.pool = None

    def _map(self, tasks: list[tuple[np.ndarray, int | None]]) -> list[np.ndarray]:
        self.n_evaluations += len(tasks)
        if self.pool is None or len(tasks) == 1:
            return [self.problem.residual(*task) for task in tasks]
        return self.pool.map(_worker_residual, tasks, chunksize=max(1, len(tasks) // 8))

    def _columns(self, tasks: list[tuple[np.ndarray, int | None]]) -> list[np.ndarray]:
        """Residuals of the Jacobian's perturbed vectors (all on one horizon)."""
        if self.batched and len(tasks) > 1:
            try:
                columns = self.problem.residuals_batch(
                    [x for x, _ in tasks], tasks[0][1], self.n_workers
                )
            except SimulationError:
                # Some perturbed rollout diverged: evaluate them one by one here, each
                # failure becoming its own penalty column. Not in a forked pool: this
                # process runs threads (Pinocchio's pool, Numba), and a fork taken while one
                # of them holds a lock can hang the child.
                self.n_evaluations += len(tasks)
                return [self.problem.residual(*task) for task in tasks]
            self.n_evaluations += len(tasks)
            return columns
        return self._map(tasks)

    def residual(self, x: np.ndarray, steps: int | None = None) -> np.ndarray:
        key = np.asarray(x, dtype=float).tobytes() + repr(steps).encode()
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        f = self._map([(np.array(x, dtype=float), steps)])[0]
        self._last = (key, f)
        return f

    def jacobian(
        self, x: np.ndarray, free: np.ndarray, upper: np.ndarray, steps: int | None = None
    ) -> np.ndarray:
        """Forward differences in the ``free`` entries of the full vector ``x``."""
        f0 = self.residual(x, steps)
        signs = np.where(x[free] + _FD_STEP <= upper[free], 1.0, -1.0)
        tasks = []
        for j, sign in zip(free, signs, strict=True):
            xj = np.array(x, dtype=float)
            xj[j] += sign * _FD_STEP
            tasks.append((xj, steps))
        columns = self._columns(tasks)
        jac = np.empty((f0.size, free.size))
        for k, (fj, sign) in enumerate(zip(columns, signs, strict=True)):
            failed = np.all(fj == _FAILED_RESIDUAL)
            jac[:, k] = 0.0 if failed else (fj - f0) / (sign * _FD_STEP)
        return jac


# --- initial guess -----------------------------------------------------------------------------


def _initial_params(
    problem: _Shooting, trial: Trial, trajectory: Trajectory
) -> UnderactuatedParams:
    """Inverse-dynamics torques (the trial's measured ground reactions, both feet on their
    own motion) averaged per step, less the springs' torques on the reference motion, and
    passive constants: fitted to those torques by linear least squares for a passive
    joint, the spec's start values (or k = 200 N·m/rad, d = 0, θ₀ = the reference's mean
    angle) for a spring beside a step torque. Zero torques when no measured reaction fits
    the trajectory."""
    from ..dynamics.inverse import inverse_dynamics

    body, config = problem.body, problem.config
    try:
        torques = inverse_dynamics(
            body, trajectory, measured_grf=trial.reactions, left_foot="model", periodic=False
        ).joint_torque_Nm
    except InputError:
        torques = None
    time_s = np.asarray(trajectory.time_s) - problem.t0_s
    rows = problem.samples
    levels, passive = {}, {}
    for role in problem.roles:
        name = problem.joint_names[role]
        spec = config.joints[role]
        tau = np.array(torques[name]) if torques is not None else np.zeros_like(time_s)
        theta_all = trajectory.q[:, body.q_index(name)]
        rate_all = trajectory.v[:, body.v_index(name)]
        spring = spec.spring if isinstance(spec, StepActuated) else spec
        if spring is not None:
            slot = problem.slots.index((role, "damping", 0))
            max_damping = problem.upper[slot]
            if isinstance(spec, PassiveElastic):
                design = np.column_stack([-theta_all[rows], np.ones(rows.size), -rate_all[rows]])
                (k, k_rest, d), *_ = np.linalg.lstsq(design, tau[rows], rcond=None)
                k = float(np.clip(k, 10.0, spring.max_stiffness_Nm_per_rad))
                rest = float(np.clip(k_rest / k, -1.0, 1.0))
                d = float(np.clip(d, 0.0, 0.5 * max_damping))
            else:
                # Critically damped on the segment the joint moves: an unloaded foot rings
                # at √(k/I) ≈ 230 rad/s otherwise.
                k, rest = 200.0, float(np.mean(theta_all[rows]))
                inertia = _child_inertia_kg_m2(body, name)
                d = float(min(2.0 * math.sqrt(k * inertia), 0.5 * max_damping))
            if spring.stiffness_Nm_per_rad is not None:
                k = spring.stiffness_Nm_per_rad
            if spring.damping_Nms_per_rad is not None:
                d = spring.damping_Nms_per_rad
            if spring.rest_angle_rad is not None:
                rest = spring.rest_angle_rad
            passive[role] = PassiveJoint(k, d, rest)
            tau = tau - passive[role].torque_Nm(theta_all, rate_all)
        if isinstance(spec, StepActuated):
            edges = [*problem.switch_times[role], problem.duration_s]
            means = []
            for a, b in itertools.pairwise(edges):
                grid = np.linspace(a, b, 25)
                means.append(float(np.interp(grid, time_s, tau).mean()))
            bound = spec.max_torque_Nm
            levels[role] = tuple(np.clip(means, -bound, bound).tolist())
    return UnderactuatedParams(
        switch_times_s={r: problem.switch_times[r] for r in levels},
        levels_Nm=levels,
        passive=passive,
    )


# --- metrics -----------------------------------------------------------------------------------


def _rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def _pearson(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.std() == 0.0 or b.std() == 0.0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def compute_tracking_metrics(
    body: BodyModel,
    trajectory: Trajectory,
    simulation: SimulationResult,
    config: UnderactuatedConfig,
    contact: ContactParams,
    trial: Trial | None = None,
    *,
    gait: WinterGait | None = None,
) -> dict[str, float | bool | int]:
    """Angle, velocity and torque errors of a simulation against the reference motion and
    the trial's reference moments, over the trajectory's samples inside the interval (the
    keys of [`UnderactuatedResult`][humanbody.underactuated.fit.UnderactuatedResult]).

    Args:
        body: The planar model.
        trajectory: The reference motion.
        simulation: A simulation of ``config`` recorded at every step (time 0 at
            ``config.start_pct``).
        config: Its configuration.
        contact: Its contact (the ground height of ``upright``).
        trial: The trial whose reference moments the torques are compared with (when it
            is sampled as the trajectory); default Winter's stride.
        gait: Deprecated: Winter's tables, taken as ``load_winter_trial(body, gait)``.

    Returns:
        The metrics.
    """
    trial = _resolve_trial(body, trial, gait)
    config, dt_s, integrator = _check_common(
        body, trajectory, config, contact, simulation.dt_s, simulation.integrator
    )
    problem = _make_problem(
        body,
        trajectory,
        config,
        contact,
        None,
        dt_s,
        integrator,
        trial,
        (_DEFAULT_VELOCITY_WEIGHT_S, _DEFAULT_TRUNK_WEIGHT, 0.0),
    )
    return _metrics(problem, simulation)


def _metrics(problem: _Shooting, simulation: SimulationResult):
    trajectory = problem.trajectory
    sim = simulation
    if sim.time_s.shape[0] != problem.steps + 1:
        raise InputError("the simulation must record every step (record_every=1)")
    q = problem.at_samples(sim.q)
    v = problem.at_samples(sim.v)
    tau = problem.at_samples(sim.tau)
    metrics: dict[str, float | bool | int] = {}
    moments = _trial_moments(problem.trial, trajectory)
    mass = problem.body.body_mass_kg
    for k, role in enumerate(problem.roles):
        angle, rate = q[:, problem.iq[k]], v[:, problem.iv[k]]
        metrics[f"{role}_angle_rmse_deg"] = math.degrees(_rmse(angle, problem.target_q[:, k]))
        metrics[f"{role}_angle_r"] = _pearson(angle, problem.target_q[:, k])
        metrics[f"{role}_velocity_rmse_rad_s"] = _rmse(rate, problem.target_v[:, k])
        metrics[f"{role}_velocity_r"] = _pearson(rate, problem.target_v[:, k])
        if moments is not None and problem.joint_names[role] in moments:
            ref = moments[problem.joint_names[role]][problem.samples]
            metrics[f"{role}_torque_rmse_Nm_per_kg"] = _rmse(tau[:, problem.iv[k]], ref) / mass
            metrics[f"{role}_torque_r"] = _pearson(tau[:, problem.iv[k]], ref)
    pitch = np.arctan2(q[:, 3], q[:, 2])
    metrics["trunk_angle_rmse_deg"] = math.degrees(_rmse(pitch, problem.target_pitch))
    metrics["trunk_angle_r"] = _pearson(pitch, problem.target_pitch)
    metrics["trunk_velocity_rmse_rad_s"] = _rmse(v[:, 2], problem.target_rate)
    final = math.atan2(sim.q[-1, 3], sim.q[-1, 2])
    metrics["trunk_end_error_deg"] = math.degrees(final - problem.pitch_table(problem.duration_s))
    height = float(np.min(sim.q[:, 1]) - problem.contact.ground_height_m)
    metrics["pelvis_min_height_m"] = height
    metrics["upright"] = bool(height >= UPRIGHT_PELVIS_HEIGHT_M)
    metrics["steps"] = int(sim.steps)
    metrics["wall_s"] = float(sim.wall_s)
    return metrics


# --- fit and evaluation ------------------------------------------------------------------------


def _check_common(body, trajectory, config, contact, dt_s, integrator):
    if not isinstance(body, BodyModel):
        raise InputError(f"body must be a humanbody BodyModel, got {type(body).__name__}")
    if body.base != "planar":
        raise InputError(f"body.base must be 'planar', got {body.base!r}")
    if not isinstance(trajectory, Trajectory):
        raise InputError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
    if trajectory.q.shape[1] != body.model.nq:
        raise InputError("trajectory does not belong to this body (q has the wrong width)")
    if config is None:
        config = UnderactuatedConfig()
    if not isinstance(config, UnderactuatedConfig):
        raise InputError(f"config must be an UnderactuatedConfig, got {type(config).__name__}")
    if not isinstance(contact, ContactParams):
        raise InputError(f"contact must be a ContactParams, got {type(contact).__name__}")
    dt_s = positive_float("dt_s", dt_s, "s")
    integrator = one_of("integrator", integrator, INTEGRATORS)
    return config, dt_s, integrator


def _result(problem, params, cost, iterations, evaluations, starts, started, costs):
    simulation = problem.simulate(params)
    metrics = _metrics(problem, simulation)
    sim_pct = problem.config.start_pct + simulation.time_s * problem.pct_per_s
    torques = {role: simulation.tau[:, problem.iv[k]] for k, role in enumerate(problem.roles)}
    return UnderactuatedResult(
        params=params,
        config=problem.config,
        contact=problem.contact,
        sole_offsets_m=problem.sole_offsets,
        simulation=simulation,
        cycle_pct=sim_pct,
        joint_torque_Nm=MappingProxyType(torques),
        metrics=MappingProxyType(metrics),
        cost=float(cost),
        n_iterations=int(iterations),
        n_evaluations=int(evaluations),
        n_starts=int(starts),
        wall_time_s=time.perf_counter() - started,
        start_costs=tuple(costs),
    )


def _make_problem(
    body, trajectory, config, contact, sole_offsets_m, dt_s, integrator, trial, weights
):
    offsets = _sole_offsets(sole_offsets_m)
    problem = _Shooting(
        body, trajectory, config, contact, offsets, dt_s, integrator, *weights, trial
    )
    problem.sole_offsets = offsets
    return problem


def _defaults(body, trajectory, config, contact, trial, sole_offsets_m, dt_s, integrator):
    """The defaults shared by the fit and the evaluation (Winter's stride, the paper's
    configuration, the nominal contact), checked; ``trial`` as resolved."""
    config = config or UnderactuatedConfig()
    if contact is None:
        contact = nominal_contact(
            body,
            trajectory,
            stance_side=config.stance_side,
            at_pct=config.start_pct,
            trial=trial,
            sole_offsets_m=sole_offsets_m,
        )
    config, dt_s, integrator = _check_common(body, trajectory, config, contact, dt_s, integrator)
    return config, contact, dt_s, integrator


def evaluate_underactuated(
    body: BodyModel,
    trajectory: Trajectory,
    params: UnderactuatedParams,
    config: UnderactuatedConfig | None = None,
    contact: ContactParams | None = None,
    *,
    sole_offsets_m: np.ndarray | None = None,
    trial: Trial | None = None,
    dt_s: float = 5e-4,
    integrator: str = "semi-implicit-euler",
    gait: WinterGait | None = None,
) -> UnderactuatedResult:
    """Simulate given parameters (no fit) and compute the metrics.

    Args:
        body: The planar model.
        trajectory: The reference motion: Winter's stride
            ([`winter_stride_trajectory`][humanbody.io.winter.winter_stride_trajectory])
            or a trial's
            ([`trial_single_support`][humanbody.underactuated.fit.trial_single_support]).
        params: The parameters (e.g. ``fit_underactuated(...).params``).
        config: The configuration; default the paper's.
        contact: The contact; default
        [`nominal_contact`][humanbody.underactuated.fit.nominal_contact].
        sole_offsets_m: Sole point offsets [m]
            ([`build_contact_body`][humanbody.underactuated.fit.build_contact_body]).
        trial: The trial of ``trajectory`` (its reactions and reference moments); default
            Winter's stride, loaded only then.
        dt_s: Step [s].
        integrator: One of [`INTEGRATORS`][humanbody.dynamics.forward.INTEGRATORS].
        gait: Deprecated: Winter's tables, taken as ``load_winter_trial(body, gait)``.

    Returns:
        The simulation with its metrics (``n_iterations = 0``).
    """
    started = time.perf_counter()
    trial = _resolve_trial(body, trial, gait)
    config, contact, dt_s, integrator = _defaults(
        body, trajectory, config, contact, trial, sole_offsets_m, dt_s, integrator
    )
    problem = _make_problem(
        body,
        trajectory,
        config,
        contact,
        sole_offsets_m,
        dt_s,
        integrator,
        trial,
        (_DEFAULT_VELOCITY_WEIGHT_S, _DEFAULT_TRUNK_WEIGHT, 0.0),
    )
    problem.check_params(params)
    x = problem.vector_from(params) / problem.scale
    cost = 0.5 * float(np.sum(problem.residual(x) ** 2))
    return _result(problem, params, cost, 0, 1, 0, started, ())


def fit_underactuated(
    body: BodyModel,
    trajectory: Trajectory,
    config: UnderactuatedConfig | None = None,
    contact: ContactParams | None = None,
    *,
    sole_offsets_m: np.ndarray | None = None,
    trial: Trial | None = None,
    dt_s: float = 5e-4,
    integrator: str = "semi-implicit-euler",
    n_starts: int = 3,
    max_iterations: int = 50,
    n_workers: int | None = None,
    velocity_weight_s: float = _DEFAULT_VELOCITY_WEIGHT_S,
    trunk_weight: float = _DEFAULT_TRUNK_WEIGHT,
    height_weight_per_m: float = 0.0,
    seed: int = 0,
    initial: UnderactuatedParams | None = None,
    staged: bool | None = None,
    stage_iterations: int = 6,
    progress: Callable[[int, int], None] | None = None,
    gait: WinterGait | None = None,
) -> UnderactuatedResult:
    """Fit the step-torque levels and passive k, d, θ₀ by least-squares shooting.

    Args:
        body: The planar model.
        trajectory: The reference motion: Winter's stride
            ([`winter_stride_trajectory`][humanbody.io.winter.winter_stride_trajectory])
            or a trial's
            ([`trial_single_support`][humanbody.underactuated.fit.trial_single_support]).
        config: The configuration; default the paper's (with the trunk PD).
        contact: The contact; default
        [`nominal_contact`][humanbody.underactuated.fit.nominal_contact].
        sole_offsets_m: Sole point offsets [m]
            ([`build_contact_body`][humanbody.underactuated.fit.build_contact_body]).
        trial: The trial of ``trajectory``: its measured reactions give the initial guess
            (inverse dynamics) and the stride's stance gates, its reference moments the
            torque metrics; default Winter's stride, loaded only then.
        dt_s: Step [s].
        integrator: One of [`INTEGRATORS`][humanbody.dynamics.forward.INTEGRATORS].
        progress: Called as ``progress(done, total)`` after every residual evaluation of
            the final least-squares passes (``total`` = starts × ``max_iterations``, an
            upper bound: a start may converge sooner, and then counts as finished).
        n_starts: Starts (>= 1): the inverse-dynamics guess, then seeded perturbations of
            it (levels ± 10 % ± 5 % of the joint's largest, stiffness × 2^±½, rest ± 2°).
        max_iterations: Residual evaluations of the final (all-parameter, whole-interval)
            least squares per start, at most (scipy's ``max_nfev``; its tolerances stop
            it sooner). The default lets the single-support fit converge (≈ 110–130
            evaluations over 3 starts): a fit cut short lands wherever its last step left
            it, which rounding-level changes move (``docs/validation.md``).
        n_workers: ABA threads of the Jacobian's batch of rollouts, or processes for
            them where the batch does not apply (``_Evaluator``); default
            min(2, cpu count); 1 runs them in this process.
        velocity_weight_s: Weight of the angular-velocity residuals [s].
        trunk_weight: Weight of the trunk pitch (and rate) residuals, >= 0.
        height_weight_per_m: Weight of the pelvis height residual [rad/m] (1 makes 1 cm
            weigh as 0.01 rad); 0 leaves it out.
        seed: Seed of the perturbed starts.
        initial: Start from these parameters instead of the inverse-dynamics guess.
        staged: Fit over a growing horizon first (see ``_fit_by_stages``); default for a
            stride config.
        stage_iterations: Residual evaluations per stage.
        gait: Deprecated: Winter's tables, taken as ``load_winter_trial(body, gait)``.

    Returns:
        The best start's parameters, simulation and metrics.

    Raises:
        InputError: A bad argument. FitError: every start diverged.
    """
    started = time.perf_counter()
    trial = _resolve_trial(body, trial, gait)
    config, contact, dt_s, integrator = _defaults(
        body, trajectory, config, contact, trial, sole_offsets_m, dt_s, integrator
    )
    for name, value in (
        ("n_starts", n_starts),
        ("max_iterations", max_iterations),
        ("stage_iterations", stage_iterations),
    ):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
            raise InputError(f"{name} must be an integer >= 1, got {value!r}")
    if n_workers is None:
        n_workers = min(2, os.cpu_count() or 1)
    if isinstance(n_workers, bool) or not isinstance(n_workers, int | np.integer) or n_workers < 1:
        raise InputError(f"n_workers must be an integer >= 1, got {n_workers!r}")
    weights = (
        nonnegative_float("velocity_weight_s", velocity_weight_s, "s"),
        nonnegative_float("trunk_weight", trunk_weight),
        nonnegative_float("height_weight_per_m", height_weight_per_m, "rad/m"),
    )
    problem = _make_problem(
        body, trajectory, config, contact, sole_offsets_m, dt_s, integrator, trial, weights
    )
    if initial is not None:
        problem.check_params(initial)
        guess = initial
    else:
        guess = _initial_params(problem, trial, trajectory)
    lower, upper = problem.lower / problem.scale, problem.upper / problem.scale
    x_guess = np.clip(problem.vector_from(guess) / problem.scale, lower, upper)
    starts = [x_guess, *_perturbed_starts(problem, x_guess, int(n_starts) - 1, seed)]
    starts = [np.clip(x, lower, upper) for x in starts]
    staged = config.is_stride if staged is None else bool(staged)
    evaluator = _Evaluator(problem, int(n_workers))
    best_x, best_cost, iterations, costs = None, math.inf, 0, []
    budget = len(starts) * int(max_iterations)
    try:
        for index, x0 in enumerate(starts):
            x = x0
            if staged:
                x, n_iter = _fit_by_stages(evaluator, problem, x, lower, upper, stage_iterations)
                iterations += n_iter
            everything = np.arange(x.size)
            done = index * int(max_iterations)
            tick = None if progress is None else (lambda k, done=done: progress(done + k, budget))
            x, found = _solve(evaluator, x, everything, lower, upper, None, max_iterations, tick)
            if progress is not None:
                progress(done + int(max_iterations), budget)
            iterations += int(found.nfev)
            costs.append(float(found.cost))
            if found.cost < best_cost:
                best_x, best_cost = x, float(found.cost)
    finally:
        evaluator.close()
    failed = np.full(problem.n_residuals(), _FAILED_RESIDUAL)
    if best_x is None or best_cost >= 0.5 * float(failed @ failed):
        detail = getattr(problem, "last_divergence", None)
        raise FitError(
            "every start of the underactuated fit diverged"
            + (f"; the last simulation: {detail}" if detail else "")
        )
    params = problem.params_from(best_x * problem.scale)
    return _result(
        problem,
        params,
        best_cost,
        iterations,
        evaluator.n_evaluations,
        len(starts),
        started,
        costs,
    )


def _perturbed_starts(problem: _Shooting, x: np.ndarray, n: int, seed: int) -> list[np.ndarray]:
    """Seeded perturbations of a start: each level × U(0.9, 1.1) + N(0, (5 % of its
    joint's largest level)²), each stiffness × 2^U(−½, ½), each rest angle ± U(2°)."""
    rng = np.random.default_rng(seed)
    size = {}
    for j, (role, kind, _) in enumerate(problem.slots):
        if kind == "level":
            size[role] = max(size.get(role, 0.0), abs(x[j]))
    out = []
    for _ in range(n):
        y = x.copy()
        for j, (role, kind, _) in enumerate(problem.slots):
            if kind == "level":
                y[j] = y[j] * rng.uniform(0.9, 1.1) + rng.normal(0.0, 0.05 * size[role])
            elif kind == "stiffness":
                y[j] *= 2.0 ** rng.uniform(-0.5, 0.5)
            elif kind == "rest":
                y[j] += rng.uniform(-1.0, 1.0) * math.radians(2.0) / _SCALE["rest"]
        out.append(y)
    return out


def _solve(evaluator, x, free, lower, upper, steps, max_nfev, tick=None):
    """least_squares over the ``free`` entries of x, the others held, on a horizon;
    ``tick(k)`` after the k-th residual evaluation."""
    full = np.array(x, dtype=float)
    calls = [0]

    def residual(z: np.ndarray) -> np.ndarray:
        out = evaluator.residual(embed(z), steps)
        calls[0] += 1
        if tick is not None:
            tick(min(calls[0], int(max_nfev)))
        return out

    def embed(z: np.ndarray) -> np.ndarray:
        y = full.copy()
        y[free] = z
        return y

    found = scipy.optimize.least_squares(
        residual,
        full[free],
        jac=lambda z: evaluator.jacobian(embed(z), free, upper, steps),
        bounds=(lower[free], upper[free]),
        method="trf",
        max_nfev=int(max_nfev),
        xtol=1e-6,
        ftol=1e-6,
    )
    return embed(found.x), found


def _fit_by_stages(evaluator, problem, x, lower, upper, stage_iterations):
    """A growing horizon: fit the levels of the last two step intervals on the residuals
    up to one interval past the newer one, then move on by one interval (springs held). A long
    open-loop rollout from the inverse-dynamics guess falls far from Winter's motion,
    where the shooting fit has no useful gradient; growing the horizon keeps every stage
    near its solution."""
    starts = {}
    for j, (role, kind, i) in enumerate(problem.slots):
        if kind == "level":
            starts[j] = problem.switch_times[role][i]
    edges = sorted({*starts.values(), problem.duration_s})
    iterations = 0
    for k in range(1, len(edges)):
        low = edges[max(k - 2, 0)]
        free = np.array([j for j, t in starts.items() if low <= t < edges[k]])
        # One interval of look-ahead: the newest levels act on samples after their own
        # interval too, and would be underdetermined at its end.
        ahead = edges[min(k + 1, len(edges) - 1)]
        horizon = min(problem.steps, math.ceil(ahead / problem.dt_s - 1e-9))
        if free.size == 0 or problem.rows_within(horizon).size == 0:
            continue
        x, found = _solve(evaluator, x, free, lower, upper, horizon, stage_iterations)
        iterations += int(found.nfev)
    return x, iterations


# --- figures -----------------------------------------------------------------------------------

# Anatomical sign of each joint (hip flexion = +q, knee flexion = −q, dorsiflexion = +q).
_ANATOMICAL = {
    "hip": (1.0, "flexion +"),
    "knee": (-1.0, "flexion +"),
    "ankle": (1.0, "dorsiflexion +"),
}


def _figure(n_rows: int, n_cols: int, size: tuple[float, float]):
    from matplotlib.figure import Figure

    figure = Figure(figsize=size, dpi=110, layout="constrained")
    return figure, figure.subplots(n_rows, n_cols, squeeze=False)


def _save(figure, path: str | Path) -> Path:
    # One figure writer for the package: atomic, fixed metadata, OSError as one line.
    from ..compare import _save as save_figure

    return save_figure(figure, path)


def _reference_label(trial: Trial) -> str:
    return "Winter" if trial.name == "winter1990" else trial.name


def _reference_title(trial: Trial, moments: bool = False) -> str:
    if trial.name == "winter1990":
        return "Winter's (1990) moments" if moments else "Winter 1990"
    if moments:
        return trial.reference_name or f"{trial.name}'s reference moments"
    return trial.name


def _reference_curves(result: UnderactuatedResult, trajectory: Trajectory, margin=3.0):
    """Winter's samples to draw: the interval and ``margin`` [%] either side."""
    pct = np.asarray(trajectory.cycle_pct, dtype=float)
    config = result.config
    keep = (pct >= config.start_pct - margin) & (pct <= config.end_pct + margin)
    return pct, keep


def plot_angles(
    result: UnderactuatedResult,
    body: BodyModel,
    trajectory: Trajectory,
    path: str | Path,
    trial: Trial | None = None,
) -> Path:
    """The paper's figure 5: joint angles and angular velocities, the reference (Winter's
    or the trial's) dashed, the simulation solid; the last column: the trunk pitch and its
    rate, the pelvis height and the ground reaction (the measured one dashed). Anatomical
    signs: hip flexion = +q_hip, knee flexion = −q_knee, ankle dorsiflexion = +q_ankle.

    Args:
        result: A fit or evaluation.
        body: The planar model.
        trajectory: The reference motion.
        path: The PNG to write.
        trial: The trial (for the measured ground reaction); default Winter's stride. A
            [`WinterGait`][humanbody.trial.winter_gait.WinterGait] is still taken (deprecated).

    Returns:
        The path written.
    """
    trial = _resolve_trial(body, trial)
    label = _reference_label(trial)
    config = result.config
    roles = config.roles
    legs = (roles[:3], roles[3:])
    sim = result.simulation
    pct_sim = result.cycle_pct
    pct, keep = _reference_curves(result, trajectory)
    figure, axes = _figure(4, 4, (13.0, 10.0))
    colours = ("tab:red", "tab:blue")
    for row_leg, leg_roles in enumerate(legs):
        for col, role in enumerate(leg_roles):
            joint = role.split("_")[1]
            sign, meaning = _ANATOMICAL[joint]
            name = config.joint_name(role)
            iq, iv = body.q_index(name), body.v_index(name)
            colour = colours[row_leg]
            for row, (sim_values, ref_values, unit, scale) in enumerate(
                (
                    (sim.q[:, iq], trajectory.q[:, iq], "°", 180.0 / math.pi),
                    (sim.v[:, iv], trajectory.v[:, iv], "rad/s", 1.0),
                )
            ):
                axis = axes[2 * row + row_leg, col]
                axis.plot(
                    pct[keep],
                    sign * scale * ref_values[keep],
                    "--",
                    color="k",
                    lw=1.2,
                    label=label,
                )
                axis.plot(
                    pct_sim, sign * scale * sim_values, color=colour, lw=1.8, label="simulation"
                )
                quantity = "angle" if row == 0 else "angular velocity"
                axis.set_title(f"{role.replace('_', ' ')} ({name}) {quantity}", fontsize=9)
                axis.set_ylabel(f"{meaning} [{unit}]", fontsize=8)
                axis.grid(alpha=0.3)
    ref_pitch = np.degrees(_pelvis_pitch(trajectory))
    sim_pitch = np.degrees(np.arctan2(sim.q[:, 3], sim.q[:, 2]))
    axis = axes[0, 3]
    axis.plot(pct[keep], ref_pitch[keep], "--", color="k", lw=1.2, label=label)
    axis.plot(pct_sim, sim_pitch, color="tab:green", lw=1.8, label="simulation")
    axis.set_title("trunk (pelvis) pitch", fontsize=9)
    axis.set_ylabel("backward + [°]", fontsize=8)
    axis.grid(alpha=0.3)
    axis = axes[2, 3]
    axis.plot(pct[keep], trajectory.v[keep, 2], "--", color="k", lw=1.2)
    axis.plot(pct_sim, sim.v[:, 2], color="tab:green", lw=1.8)
    axis.set_title("trunk pitch rate", fontsize=9)
    axis.set_ylabel("[rad/s]", fontsize=8)
    axis.grid(alpha=0.3)
    axis = axes[1, 3]
    ground = result.contact.ground_height_m
    axis.plot(pct[keep], trajectory.q[keep, 1] - ground, "--", color="k", lw=1.2)
    axis.plot(pct_sim, sim.q[:, 1] - ground, color="tab:green", lw=1.8)
    axis.axhline(UPRIGHT_PELVIS_HEIGHT_M, color="tab:gray", lw=0.8, ls=":")
    axis.set_title("pelvis height above the ground", fontsize=9)
    axis.set_ylabel("[m]", fontsize=8)
    axis.grid(alpha=0.3)
    axis = axes[3, 3]
    weight = body.body_mass_kg * GRAVITY_M_S2
    measured = _trial_reactions(trial, trajectory)
    for side in sim.contact_sides:
        colour = "tab:red" if side == "right" else "tab:blue"
        force = sim.foot_force_N(side)
        if measured is not None:
            axis.plot(pct[keep], measured[side][keep, 1] / weight, "--", color=colour, lw=1.0)
            axis.plot(pct[keep], measured[side][keep, 0] / weight, "--", color=colour, lw=0.8)
        axis.plot(pct_sim, force[:, 1] / weight, color=colour, lw=1.4, label=f"{side} vertical")
        axis.plot(
            pct_sim,
            force[:, 0] / weight,
            color=colour,
            lw=1.0,
            alpha=0.6,
            label=f"{side} horizontal",
        )
    axis.set_title(f"ground reaction ({label} measured dashed)", fontsize=9)
    axis.set_ylabel("[BW]", fontsize=8)
    axis.legend(fontsize=7)
    axis.grid(alpha=0.3)
    for axis in axes[-1]:
        axis.set_xlabel("gait cycle [%]", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    pd = "with trunk PD" if config.trunk_pd is not None else "pure step torques"
    figure.suptitle(
        f"Underactuated model ({pd}), {config.start_pct:.3g}–{config.end_pct:.3g} % of the"
        f" cycle: simulation (solid) and {_reference_title(trial)} (dashed)"
    )
    return _save(figure, path)


def plot_torques(
    result: UnderactuatedResult,
    body: BodyModel,
    trajectory: Trajectory,
    path: str | Path,
    trial: Trial | None = None,
) -> Path:
    """The paper's figure 6: the simulated joint torques (solid) against the trial's
    reference moments (dashed; Winter's A.5, the left leg's by half a stride shift). The
    paper compares with Chapman (2008), which is not available here.

    Args:
        result: A fit or evaluation.
        body: The planar model.
        trajectory: The reference motion (the trial's samples).
        path: The PNG to write.
        trial: The trial; default Winter's stride. A
            [`WinterGait`][humanbody.trial.winter_gait.WinterGait] is still taken (deprecated).

    Returns:
        The path written.
    """
    config = result.config
    trial = _resolve_trial(body, trial)
    moments = _trial_moments(trial, trajectory)
    pct, keep = _reference_curves(result, trajectory, margin=0.0)
    mass = body.body_mass_kg
    figure, axes = _figure(2, 3, (12.0, 6.5))
    for k, role in enumerate(config.roles):
        axis = axes[k // 3, k % 3]
        name = config.joint_name(role)
        spec = config.joints[role]
        kind = "passive" if isinstance(spec, PassiveElastic) else "step"
        if isinstance(spec, StepActuated) and spec.spring is not None:
            kind += " + spring"
        if (
            config.trunk_pd is not None
            and config.trunk_pd.role in (role, "stance")
            and (role.endswith("hip"))
        ):
            kind += " + trunk PD"
        if moments is not None and name in moments:
            axis.plot(
                pct[keep],
                moments[name][keep] / mass,
                "--",
                color="k",
                lw=1.2,
                label=_reference_title(trial, moments=True),
            )
        axis.plot(
            result.cycle_pct,
            result.joint_torque_Nm[role] / mass,
            color="tab:red" if k < 3 else "tab:blue",
            lw=1.6,
            label=f"simulation ({kind})",
        )
        axis.axhline(0.0, color="k", lw=0.5)
        axis.set_title(f"{role.replace('_', ' ')} ({name})", fontsize=9)
        axis.set_ylabel("torque on the distal segment, CCW + [N·m/kg]", fontsize=7)
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7)
    for axis in axes[-1]:
        axis.set_xlabel("gait cycle [%]", fontsize=8)
    figure.suptitle(
        f"Joint torques of the underactuated model and {_reference_title(trial, moments=True)}"
        " (the paper's figure 6 uses Chapman 2008, not available)"
    )
    return _save(figure, path)
