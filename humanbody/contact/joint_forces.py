"""External forces at world points as Pinocchio's joint-local ``fext``.

[`point_forces_to_joint_forces`][humanbody.contact.joint_forces.point_forces_to_joint_forces]
turns the contact law's point forces (or any world forces at world points) into the ``fext``
list that ``pin.rnea`` and ``pin.aba`` take: one wrench per joint in that joint's LOCAL frame.
``tests/test_contact.py`` checks it against the Jacobian transpose Jᵀf.

Examples:
    >>> import numpy as np, pinocchio as pin
    >>> model = pin.buildSampleModelManipulator()
    >>> data = model.createData()
    >>> pin.forwardKinematics(model, data, pin.neutral(model))
    >>> frame = model.nframes - 1
    >>> fext = point_forces_to_joint_forces(
    ...     model, data, [frame], np.zeros((1, 3)), np.array([[0.0, 0.0, 10.0]])
    ... )
    >>> len(fext) == model.njoints, round(float(np.linalg.norm(fext[-1].linear)), 6)
    (True, 10.0)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from .._validate import finite_array
from ..exceptions import InputError

__all__ = ["point_forces_to_joint_forces"]


def point_forces_to_joint_forces(
    model: pin.Model,
    data: pin.Data,
    frame_ids: Sequence[int],
    position_m: np.ndarray,
    force_N: np.ndarray,
) -> pin.StdVec_Force:
    """External forces at points → the ``fext`` list of ``pin.rnea`` / ``pin.aba``.

    Pinocchio's ``fext`` holds one ``pin.Force`` per joint expressed in that joint's
    LOCAL frame (whatever the convention argument). A force f at world point p on the body
    of joint i (placement oMi = (R, o)) is the local wrench f_local = Rᵀ·f,
    τ_local = Rᵀ·((p − o) × f). The caller must have run ``pin.forwardKinematics`` (and
    ``pin.updateFramePlacements`` if ``position_m`` comes from ``data.oMf``) for the
    current q: ``data.oMi`` is read, not computed.

    Args:
        model: The Pinocchio model (read only).
        data: Its data after forward kinematics.
        frame_ids: Frame of each point; its parent joint carries the force.
        position_m: World position of each point in [m], shape (n_points, 3).
        force_N: World force on each point in [N], shape (n_points, 3).

    Returns:
        ``model.njoints`` joint-local forces, zero on joints without points.
    """
    position = finite_array("position_m", position_m, (None, 3))
    force = finite_array("force_N", force_N, (position.shape[0], 3))
    if len(frame_ids) != position.shape[0]:
        raise InputError(
            f"frame_ids must have one id per point ({position.shape[0]}), got {len(frame_ids)}"
        )
    frames, n_frames = model.frames, model.nframes
    points_of: dict[int, list[int]] = {}
    for i, fid in enumerate(frame_ids):
        if not 0 <= int(fid) < n_frames:
            raise InputError(f"frame_ids must be in [0, {model.nframes}), got {fid!r}")
        points_of.setdefault(int(frames[int(fid)].parentJoint), []).append(i)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    # Plain floats: a handful of 3-vectors per joint, where numpy's per-call cost (np.cross
    # ≈ 15 µs) would dominate. Sums in world axes about the joint origin, then Rᵀ once.
    positions, forces = position.tolist(), force.tolist()
    for j, points in sorted(points_of.items()):
        placement = data.oMi[j]
        ox, oy, oz = placement.translation.tolist()
        f0 = f1 = f2 = t0 = t1 = t2 = 0.0
        for i in points:
            px, py, pz = positions[i]
            fx, fy, fz = forces[i]
            rx, ry, rz = px - ox, py - oy, pz - oz
            f0 += fx
            f1 += fy
            f2 += fz
            t0 += ry * fz - rz * fy
            t1 += rz * fx - rx * fz
            t2 += rx * fy - ry * fx
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = placement.rotation.tolist()
        fext[j] = pin.Force(
            np.array(
                [
                    r00 * f0 + r10 * f1 + r20 * f2,
                    r01 * f0 + r11 * f1 + r21 * f2,
                    r02 * f0 + r12 * f1 + r22 * f2,
                    r00 * t0 + r10 * t1 + r20 * t2,
                    r01 * t0 + r11 * t1 + r21 * t2,
                    r02 * t0 + r12 * t1 + r22 * t2,
                ]
            )
        )
    return fext
