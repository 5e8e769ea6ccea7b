"""Inverse dynamics of a sagittal motion with ground reactions on both feet.

Pinocchio's recursive Newton-Euler algorithm (``pin.rnea``, over all samples at once, in
[`compute_stride_kinematics`][humanbody.dynamics.stride_kinematics.compute_stride_kinematics])
minus the generalized forces Jᵀf of the ground reactions (computed in numpy for the planar
chain, without Jacobians; the same as ``pin.rnea`` with them as external forces, to rounding)
gives, per sample, the six sagittal joint torques and the generalized force on the planar
root (the *root residual*: the force and moment that would have to act on the pelvis, besides
the ground, to produce the motion). Sign convention: a joint torque is the moment about +Z of
the parent on the child, which is exactly Winter's (1990, table A.5) "moment acting on the
distal segment, counter-clockwise positive": ``right_ankle`` ↔ ``foot_ankle``,
``right_knee`` ↔ ``leg_knee``, ``right_hip`` ↔ ``thigh_hip``.

The ground reactions come from one of:

* the soft contact of [`law`][humanbody.contact.law] (the paper's equations 1 and 2) at the
  four sole points of each foot, optionally displaced in the foot SCS by ``sole_offsets_m``,
  evaluated on the contact motion of
  [`stride_kinematics`][humanbody.dynamics.stride_kinematics] (warm-up stride, left foot);
* a trial's measured ground reactions (``measured_grf``, a
  [`Trial`][humanbody.trial.record.Trial] or its per-foot
  [`FootReaction`][humanbody.trial.record.FootReaction]), each foot's force at its centre of
  pressure with its free moment
  ([`compute_measured_reactions`][humanbody.dynamics.inverse.compute_measured_reactions]),
  which checks the model, the trajectory and the signs independently of any contact model;
* nothing (``contact=None`` and ``measured_grf=None``): the root residual then carries the
  whole ground reaction.

The centre of pressure is reported where the forces act on the model. How a dataset's
reactions are made (Winter's half-stride left foot, for one) is its loader's business
([`winter`][humanbody.io.winter], [`opensim_trial`][humanbody.io.opensim_trial]).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._validate import finite_array, readonly_array, readonly_map
from ..contact.forces import ContactForces, compute_contact_forces
from ..contact.params import ContactParams
from ..exceptions import InputError
from ..model.load import BodyModel, PlanarChain
from ..trial.trajectory import Trajectory
from .stride_kinematics import (
    _ROOT_JOINT_ID,
    FOOT_SIDES,
    JOINT_NAMES,
    StrideKinematics,
    _root_to_world,
    compute_stride_kinematics,
)

if TYPE_CHECKING:
    from ..trial.record import FootReaction, Trial

__all__ = ["InverseDynamicsResult", "compute_measured_reactions", "inverse_dynamics"]

N_SOLE_POINTS = 4
"""Contact points under each foot (heel → toe)."""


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
    from ..trial.record import FootReaction, Trial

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


def _contact_point_forces(
    body: BodyModel, kin: StrideKinematics, contact: ContactParams, local: np.ndarray
) -> tuple[ContactForces, np.ndarray, list[int]]:
    """The contact law at the 8 sole points: its forces (warm-up samples dropped), where they
    act on the model's feet [m] (n, 8, 2), and the joint carrying each point."""
    positions, velocities = zip(
        *(kin.contact_motion[s].points(local) for s in FOOT_SIDES), strict=True
    )
    full = compute_contact_forces(
        np.concatenate(positions, axis=1), np.concatenate(velocities, axis=1), contact
    )
    keep = slice(kin.n_warmup, None)
    forces = ContactForces(
        full.force_N[keep],
        full.in_contact[keep],
        full.anchor_x_m[keep],
        full.unloaded[keep],
        full.slipping[keep],
    )
    point_position = np.concatenate(
        [kin.applied_motion[s].points(local)[0] for s in FOOT_SIDES], axis=1
    )
    chain = body.planar_chain
    carriers = [*chain.contact_joint_ids["right"], *chain.contact_joint_ids["left"]]
    return forces, point_position, carriers


def _foot_reactions(
    point_force: np.ndarray, point_position: np.ndarray, ground_y: float
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Each foot's total reaction [N] (n, 2) and centre-of-pressure x [m] (n,) (NaN where the
    vertical reaction is not positive) from its points' forces, half of the points a foot."""
    n, n_points = point_force.shape[:2]
    per_side = n_points // 2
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
    return grf, cop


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

    Examples:
        >>> from humanbody.contact.params import ContactParams
        >>> from humanbody.io.winter import winter_stride_trajectory
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> body = load_model(winter_subject())
        >>> stride = winter_stride_trajectory(body)
        >>> contact = ContactParams(6.0e3, 1.8e4, 120.0, 60.0)
        >>> result = inverse_dynamics(body, stride, contact, left_foot="shifted_right")
        >>> result.source, result.joint_torque_Nm["right_ankle"].shape
        ('contact', (70,))
        >>> free = inverse_dynamics(body, stride)  # no ground: the root carries the body
        >>> lift_N = free.root_residual_force_in_world_N[:, 1].mean()
        >>> free.source, round(float(lift_N) / (body.body_mass_kg * 9.81), 2)  # body weights
        ('none', 1.01)

    Args:
        body: A planar model (`humanbody.load_model`).
        trajectory: The motion (q, v, a).
        contact: Soft-contact constants; mutually exclusive with ``measured_grf``.
        sole_offsets_m: Offsets of the 4 sole points (heel → toe) in the foot SCS [m],
            shape (4, 2) for (x, y) or (4,) for y only; the same on both feet.
        measured_grf: A trial (its measured reactions) or a mapping ``"right"``/``"left"`` →
            [`FootReaction`][humanbody.trial.record.FootReaction]: apply the measured
            reactions
            ([`compute_measured_reactions`][humanbody.dynamics.inverse.compute_measured_reactions])
            instead of a contact model.
        left_foot: ``"model"`` (default) or ``"shifted_right"``
            ([`stride_kinematics`][humanbody.dynamics.stride_kinematics]).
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
    contact_forces = None
    couple: dict[str, np.ndarray] = {}
    ground_y = 0.0
    if contact is not None:
        source = "contact"
        contact_forces, point_position, carriers = _contact_point_forces(
            body, kin, contact, kin.sole_points_m + offsets
        )
        point_force = contact_forces.force_N  # (n, 8, 2)
        ground_y = contact.ground_height_m
    elif measured_grf is not None:
        source = "measured_grf"
        force, point, couple = compute_measured_reactions(_measured_reactions(measured_grf), kin)
        point_force = np.stack([force["right"], force["left"]], axis=1)  # (n, 2 feet, 2)
        point_position = np.stack([point["right"], point["left"]], axis=1)
        carriers = [model.frames[body.frame_id(f"{s}_foot")].parentJoint for s in FOOT_SIDES]
    else:
        source = "none"
        point_force = np.zeros((n, 0, 2))
        point_position = np.zeros((n, 0, 2))
        carriers = []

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
    grf, cop = _foot_reactions(point_force, point_position, ground_y)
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
