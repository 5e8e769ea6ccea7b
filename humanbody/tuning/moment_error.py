"""Where a contact model's joint-moment error comes from: its vertical force, its horizontal
force, or where it applies them.

A foot's ground reaction acts on the joints above it through one wrench: a force
F = (F_x, F_y) at a point P with a couple T about +Z. The moment it makes about a joint
centre r is (P − r) × F + T, linear in F for a fixed (P, T). So the difference between the
joint torques of two reactions, a model's (F_t, P_t, T_t) and the measured one
(F_m, P_m, T_m), splits exactly into three parts:

* **the point** (centre of pressure and free moment): ½[τ(F_t, P_t) − τ(F_t, P_m)] +
  ½[τ(F_m, P_t) − τ(F_m, P_m)], the mean over the two orders in which the force and the
  point can be swapped (their Shapley split, so that neither is favoured);
* **the vertical force** and **the horizontal force**: the remaining force part, split by
  the force's components (exact, since the torque is linear in F at either point).

The three parts sum to the total error at every sample to rounding (tested). Every
torque is a [`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics] run with the
reactions given as measured ones, so the decomposition sees exactly what the inverse
dynamics sees. The model's point P_t is its centre of pressure on its ground line where it
pushes (F_y > 1 N); elsewhere P_m with the couple that keeps the wrench exact.

Examples:
    >>> from humanbody.tuning.moment_error import MOMENT_ERROR_PARTS
    >>> MOMENT_ERROR_PARTS
    ('vertical', 'horizontal', 'point')
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .._validate import readonly_map
from ..contact.params import ContactParams
from ..dynamics.inverse import (
    FOOT_SIDES,
    JOINT_NAMES,
    InverseDynamicsResult,
    StrideKinematics,
    compute_measured_reactions,
    compute_stride_kinematics,
    inverse_dynamics,
)
from ..exceptions import InputError
from ..model.load import BodyModel
from ..trial.record import FootReaction
from ..trial.trajectory import Trajectory

__all__ = ["MOMENT_ERROR_PARTS", "MomentErrorDecomposition", "compute_moment_error_parts"]

MOMENT_ERROR_PARTS = ("vertical", "horizontal", "point")
"""The parts of the decomposition, in the order they are reported."""

_VARIANTS = tuple(fx + fy + at for fx in "tm" for fy in "tm" for at in "tm")
"""The force-x, force-y and point sources of each inverse-dynamics run ("t" the model's, "m"
the measured): every combination, the two ends included."""

_LOADED_N = 1.0
"""A vertical force above which a foot's centre of pressure is defined [N]: the threshold
[`FootReaction`][humanbody.trial.record.FootReaction] uses for a finite centre of pressure."""


@dataclass(frozen=True, eq=False)
class MomentErrorDecomposition:
    """A model's joint-torque error against the measured reactions' torques, in parts.

    Attributes:
        time_s: Sample times [s], (n,).
        cycle_pct: Percent of the gait cycle [%], (n,).
        total_Nm: Joint name → τ_model − τ_measured [N·m], (n,).
        parts_Nm: Part name (``MOMENT_ERROR_PARTS``) → joint name → that part of the error
            [N·m], (n,).
        body_mass_kg: The body's mass [kg], to report the parts per kilogram.
    """

    time_s: np.ndarray
    cycle_pct: np.ndarray
    total_Nm: Mapping[str, np.ndarray]
    parts_Nm: Mapping[str, Mapping[str, np.ndarray]]
    body_mass_kg: float

    def rms_Nm_per_kg(self, mask: np.ndarray | None = None) -> dict[str, dict[str, float]]:
        """RMS of the total and of each part over ``mask`` (all samples by default), per
        kilogram of body mass: joint name → {"total", *parts} → value [N·m/kg]."""
        keep = np.ones(len(self.time_s), dtype=bool) if mask is None else np.asarray(mask)
        if keep.shape != self.time_s.shape or keep.dtype != bool or not keep.any():
            raise InputError(
                f"mask must be a boolean array of {len(self.time_s)} samples, not all false"
            )

        def rms(values: np.ndarray) -> float:
            return float(np.sqrt(np.mean(values[keep] ** 2)) / self.body_mass_kg)

        return {
            joint: {
                "total": rms(self.total_Nm[joint]),
                **{part: rms(self.parts_Nm[part][joint]) for part in MOMENT_ERROR_PARTS},
            }
            for joint in self.total_Nm
        }


@dataclass(frozen=True)
class _Wrench:
    """One foot's reaction as the inverse dynamics applies it: force (n, 2) [N] at a
    world point (n, 2) [m], with a couple about +Z (n,) [N·m]."""

    force_N: np.ndarray
    point_m: np.ndarray
    couple_Nm: np.ndarray

    def reaction(self) -> FootReaction:
        n = len(self.force_N)
        zeros = np.zeros((n, 1))
        moment = np.zeros((n, 3))
        moment[:, 2] = self.couple_Nm
        return FootReaction(
            np.hstack([self.force_N, zeros]), np.hstack([self.point_m, zeros]), moment
        )


def _model_wrenches(
    kin: StrideKinematics, model: InverseDynamicsResult, measured: Mapping[str, _Wrench]
) -> dict[str, _Wrench]:
    """The contact model's per-point forces as one wrench per foot: at its centre of
    pressure on its ground line where it pushes, else at the measured point with the
    couple that keeps the moment exact."""
    if model.contact_forces is None or not isinstance(model.contact, ContactParams):
        raise InputError("model must be an inverse_dynamics result of a contact model")
    local = kin.sole_points_m + model.sole_offsets_m
    per_side = model.contact_forces.force_N.shape[1] // 2
    ground_y = model.contact.ground_height_m
    out = {}
    for i, side in enumerate(FOOT_SIDES):
        points = kin.applied_motion[side].points(local)[0]  # (n, 4, 2)
        forces = model.contact_forces.force_N[:, i * per_side : (i + 1) * per_side]
        total = forces.sum(axis=1)
        loaded = total[:, 1] > _LOADED_N
        cop = np.column_stack([model.cop_x_m[side], np.full(len(total), ground_y)])
        point = np.where(loaded[:, None], np.nan_to_num(cop), measured[side].point_m)
        arm = points - point[:, None, :]
        couple = (arm[..., 0] * forces[..., 1] - arm[..., 1] * forces[..., 0]).sum(axis=1)
        out[side] = _Wrench(total, point, couple)
    return out


def compute_moment_error_parts(
    body: BodyModel,
    trajectory: Trajectory,
    model: InverseDynamicsResult,
    measured_reactions: Mapping[str, FootReaction],
    *,
    left_foot: str = "model",
    periodic: bool | None = None,
) -> MomentErrorDecomposition:
    """Split a contact model's joint-torque error into vertical-force, horizontal-force and
    point parts (module docstring).

    Args:
        body: The planar model both results were computed on.
        trajectory: The motion.
        model: [`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics] with the
            contact model (e.g. ``fit_contact(...).result``).
        measured_reactions: ``"right"``/``"left"`` → the measured reaction (a trial's
            ``reactions``).
        left_foot: As for ``inverse_dynamics``; the same as the model's run.
        periodic: As for ``inverse_dynamics``; the same as the model's run.

    Returns:
        The total error and its parts, per joint.

    Raises:
        InputError: ``model`` is not a contact model's result, or the reactions do not
            cover both feet.
    """
    missing = [side for side in FOOT_SIDES if side not in measured_reactions]
    if missing:
        raise InputError(f"measured_reactions needs both feet; {missing} missing")
    flags = {"left_foot": left_foot, "periodic": periodic}
    kin = compute_stride_kinematics(body, trajectory, **flags)
    force, point, couple = compute_measured_reactions(measured_reactions, kin)
    measured = {side: _Wrench(force[side], point[side], couple[side]) for side in FOOT_SIDES}
    modelled = _model_wrenches(kin, model, measured)

    def torques(force_x: str, force_y: str, at: str) -> Mapping[str, np.ndarray]:
        pick = {"t": modelled, "m": measured}
        reactions = {}
        for side in FOOT_SIDES:
            where = pick[at][side]
            f = np.column_stack(
                [pick[force_x][side].force_N[:, 0], pick[force_y][side].force_N[:, 1]]
            )
            reactions[side] = _Wrench(f, where.point_m, where.couple_Nm).reaction()
        run = inverse_dynamics(body, trajectory, measured_grf=reactions, **flags)
        return run.joint_torque_Nm

    tau = {key: torques(*key) for key in _VARIANTS}
    total, parts = {}, {part: {} for part in MOMENT_ERROR_PARTS}
    for joint in JOINT_NAMES:
        t = {key: value[joint] for key, value in tau.items()}
        total[joint] = t["ttt"] - t["mmm"]
        parts["vertical"][joint] = 0.5 * sum(t["mt" + p] - t["mm" + p] for p in "tm")
        parts["horizontal"][joint] = 0.5 * sum(t["tm" + p] - t["mm" + p] for p in "tm")
        parts["point"][joint] = 0.5 * (t["ttt"] - t["ttm"] + t["mmt"] - t["mmm"])
    return MomentErrorDecomposition(
        time_s=np.asarray(model.time_s),
        cycle_pct=np.asarray(model.cycle_pct),
        total_Nm=readonly_map(total),
        parts_Nm={part: readonly_map(values) for part, values in parts.items()},
        body_mass_kg=float(body.body_mass_kg),
    )
