"""Comparison with Winter's (1990) measurements: the metrics and the reference they use.

Metrics ([`compute_metrics`][humanbody.compare.compute_metrics]) are taken over the right foot's
stance (the frames where Winter's force plate is loaded, 28–69) unless a key says otherwise:

* ``grf_vertical_rmse_bw``, ``grf_vertical_r``, ``grf_horizontal_rmse_bw``,
  ``grf_horizontal_r``: the right foot's ground reaction against table A.5, RMSE in body weights
  and Pearson r;
* ``<joint>_moment_rmse_Nm_per_kg``, ``<joint>_moment_r`` for ``ankle``, ``knee``, ``hip``: the
  right joint torques against Winter's moments on the distal segment (the same sign, see
  [`inverse`][humanbody.dynamics.inverse]), RMSE per kilogram of body mass;
* ``root_residual_rms_N`` (RMS of the magnitude of the root residual force),
  ``root_residual_rms_Nm`` (its moment); ``root_residual_stride_rms_N`` and
  ``root_residual_stride_rms_Nm`` over the whole stride;
* ``left_grf_vertical_rmse_bw`` and ``left_grf_horizontal_rmse_bw``: the left foot over the
  whole stride against the half-stride shift of Winter's reaction.

[`rmse`][humanbody.compare.rmse] and [`pearson_r`][humanbody.compare.pearson_r] are the
package's one definition of the two statistics. Figures are in
[`humanbody.plots`][humanbody.plots].

Examples:
    >>> round(rmse([1.0, 2.0, 3.0], [1.0, 2.0, 5.0]), 4)
    1.1547
    >>> round(pearson_r([1.0, 2.0, 3.0], [2.0, 4.0, 7.0]), 4)
    0.9934
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ._validate import finite_array, positive_float
from .dynamics.inverse import InverseDynamicsResult
from .exceptions import InputError
from .model.load import GRAVITY_M_S2
from .trial.cycle import shift_half_stride
from .trial.trajectory import Trajectory
from .trial.winter_gait import WinterGait

__all__ = [
    "METRIC_KEYS",
    "MOMENT_KEYS",
    "WINTER_MOMENT_KEYS",
    "GaitReference",
    "check_same_samples",
    "compute_metrics",
    "pearson_r",
    "rmse",
    "winter_reference",
]

WINTER_MOMENT_KEYS = MappingProxyType(
    {"ankle": "foot_ankle", "knee": "leg_knee", "hip": "thigh_hip"}
)
"""Right-leg joints compared with Winter's A.5 moments: joint → A.5 key."""
MOMENT_KEYS = tuple(
    f"{joint}_moment_{stat}" for joint in WINTER_MOMENT_KEYS for stat in ("rmse_Nm_per_kg", "r")
)
"""The moment metrics' keys: ``<joint>_moment_rmse_Nm_per_kg`` and ``<joint>_moment_r``."""
METRIC_KEYS = (
    "grf_vertical_rmse_bw",
    "grf_vertical_r",
    "grf_horizontal_rmse_bw",
    "grf_horizontal_r",
    *MOMENT_KEYS,
    "root_residual_rms_N",
    "root_residual_rms_Nm",
    "root_residual_stride_rms_N",
    "root_residual_stride_rms_Nm",
    "left_grf_vertical_rmse_bw",
    "left_grf_horizontal_rmse_bw",
)
"""The keys of [`compute_metrics`][humanbody.compare.compute_metrics], in order."""


def rmse(model: object, reference: object) -> float:
    """Root-mean-square difference sqrt(mean((model − reference)²)).

    Raises:
        InputError: Different shapes, no samples or non-finite values.
    """
    a, b = finite_array("model", model), finite_array("reference", reference)
    if a.shape != b.shape or a.size == 0:
        raise InputError(
            f"model and reference must have one equal, non-empty shape;"
            f" got {a.shape} and {b.shape}"
        )
    return float(np.sqrt(np.mean((a - b) ** 2)))


def pearson_r(model: object, reference: object) -> float:
    """Pearson correlation coefficient of two 1-D samples (NaN if either is constant)."""
    a, b = finite_array("model", model), finite_array("reference", reference)
    if a.ndim != 1 or a.shape != b.shape or a.size < 2:
        raise InputError(
            f"model and reference must be 1-D of one length >= 2; got {a.shape} and {b.shape}"
        )
    da, db = a - a.mean(), b - b.mean()
    denominator = float(np.sqrt(np.sum(da * da) * np.sum(db * db)))
    return float(np.sum(da * db) / denominator) if denominator > 0.0 else float("nan")


@dataclass(frozen=True, eq=False)
class GaitReference:
    """Winter's measurements on the samples of a trajectory, for fits and metrics.

    Attributes:
        cycle_pct: Percent of the cycle of each sample [%], (n,).
        grf_in_world_N: ``"right"``/``"left"`` → ground reaction on the foot [N], (n, 2).
            The right foot is table A.5 with the cycle closed (100 % = 0 %, see
            [`inverse`][humanbody.dynamics.inverse]), the left its half-stride shift.
        joint_moment_Nm: ``"ankle"``, ``"knee"``, ``"hip"`` → Winter's moment on the
            distal segment of the right leg [N·m], (n,).
        stance: Samples of the right foot's stance (force plate loaded), (n,) bool.
        fit_samples: Samples a fit uses, (n,) bool: all but the last, which repeats the
            first phase of the cycle.
        body_mass_kg: Body mass [kg].
    """

    cycle_pct: np.ndarray
    grf_in_world_N: Mapping[str, np.ndarray]
    joint_moment_Nm: Mapping[str, np.ndarray]
    stance: np.ndarray
    fit_samples: np.ndarray
    body_mass_kg: float

    def __post_init__(self) -> None:
        cycle = finite_array("cycle_pct", self.cycle_pct, (None,))
        n = cycle.shape[0]
        grf = {}
        for side in ("right", "left"):
            if side not in self.grf_in_world_N:
                raise InputError(f"grf_in_world_N needs key {side!r}")
            grf[side] = finite_array(
                f"grf_in_world_N[{side!r}]", self.grf_in_world_N[side], (n, 2)
            )
        moments = {}
        for joint in WINTER_MOMENT_KEYS:
            if joint not in self.joint_moment_Nm:
                raise InputError(f"joint_moment_Nm needs key {joint!r}")
            moments[joint] = finite_array(
                f"joint_moment_Nm[{joint!r}]", self.joint_moment_Nm[joint], (n,)
            )
        for name in ("stance", "fit_samples"):
            mask = np.asarray(getattr(self, name))
            if mask.dtype != bool or mask.shape != (n,) or mask.sum() < 2:
                raise InputError(f"{name} must be a bool array of shape ({n},) with >= 2 True")
            object.__setattr__(self, name, mask.copy())
        object.__setattr__(self, "cycle_pct", cycle)
        object.__setattr__(self, "grf_in_world_N", MappingProxyType(grf))
        object.__setattr__(self, "joint_moment_Nm", MappingProxyType(moments))
        object.__setattr__(
            self, "body_mass_kg", positive_float("body_mass_kg", self.body_mass_kg, "kg")
        )

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.cycle_pct.shape[0])

    @property
    def body_weight_N(self) -> float:
        """Body weight m·g [N]."""
        return self.body_mass_kg * GRAVITY_M_S2


def winter_reference(gait: WinterGait, trajectory: Trajectory) -> GaitReference:
    """Winter's reactions and right-leg moments on a trajectory's samples.

    Args:
        gait: Winter's data.
        trajectory: One cycle sampled at Winter's frames (``trajectory.frame``).

    Returns:
        The reference; the body mass is Winter's subject's.
    """
    if trajectory.frame is None:
        raise InputError("trajectory.frame is None: the reference needs Winter's frames")
    rows = np.asarray(trajectory.frame, dtype=int) - int(gait.frame[0])
    if rows.min() < 0 or rows.max() >= gait.n_frames:
        raise InputError(
            f"trajectory.frame {trajectory.frame[0]}..{trajectory.frame[-1]} is outside"
            f" Winter's frames {gait.frame[0]}..{gait.frame[-1]}"
        )
    grf = np.array(gait.reactions.grf_in_world_N[rows], dtype=float)
    stance = grf[:, 1] > 0.0
    stance[-1] = False  # the next stance: not measured
    grf[-1] = grf[0]
    moments = {
        j: gait.reactions.joint_moment_Nm[key][rows] for j, key in WINTER_MOMENT_KEYS.items()
    }
    fit_samples = np.ones(len(rows), dtype=bool)
    fit_samples[-1] = False
    return GaitReference(
        cycle_pct=np.asarray(trajectory.cycle_pct, dtype=float),
        grf_in_world_N={
            "right": grf,
            "left": shift_half_stride(grf, method="linear", detrend=False),
        },
        joint_moment_Nm=moments,
        stance=stance,
        fit_samples=fit_samples,
        body_mass_kg=gait.body_mass_kg,
    )


def check_same_samples(result: InverseDynamicsResult, reference: GaitReference) -> None:
    """Raise `InputError` unless a result and a reference are on the same samples of the
    cycle."""
    if result.n_samples != reference.n_samples or not np.allclose(
        result.cycle_pct, reference.cycle_pct, atol=1e-9
    ):
        raise InputError(
            f"result ({result.n_samples} samples) and reference ({reference.n_samples})"
            " must be on the same samples of the cycle"
        )


def compute_metrics(result: InverseDynamicsResult, reference: GaitReference) -> dict[str, float]:
    """The metrics of the module docstring, as plain floats keyed by
    [`METRIC_KEYS`][humanbody.compare.METRIC_KEYS]."""
    check_same_samples(result, reference)
    stance = reference.stance
    weight, mass = reference.body_weight_N, reference.body_mass_kg
    model, ref = result.grf_in_world_N["right"], reference.grf_in_world_N["right"]
    out = {
        "grf_vertical_rmse_bw": rmse(model[stance, 1], ref[stance, 1]) / weight,
        "grf_vertical_r": pearson_r(model[stance, 1], ref[stance, 1]),
        "grf_horizontal_rmse_bw": rmse(model[stance, 0], ref[stance, 0]) / weight,
        "grf_horizontal_r": pearson_r(model[stance, 0], ref[stance, 0]),
    }
    for joint in WINTER_MOMENT_KEYS:
        torque = result.joint_torque_Nm[f"right_{joint}"][stance]
        winter = reference.joint_moment_Nm[joint][stance]
        out[f"{joint}_moment_rmse_Nm_per_kg"] = rmse(torque, winter) / mass
        out[f"{joint}_moment_r"] = pearson_r(torque, winter)
    force, moment = result.root_residual_force_in_world_N, result.root_residual_moment_Nm
    every = reference.fit_samples
    out["root_residual_rms_N"] = float(np.sqrt(np.mean(np.sum(force[stance] ** 2, axis=1))))
    out["root_residual_rms_Nm"] = float(np.sqrt(np.mean(moment[stance] ** 2)))
    out["root_residual_stride_rms_N"] = float(np.sqrt(np.mean(np.sum(force[every] ** 2, axis=1))))
    out["root_residual_stride_rms_Nm"] = float(np.sqrt(np.mean(moment[every] ** 2)))
    left, left_ref = result.grf_in_world_N["left"][every], reference.grf_in_world_N["left"][every]
    out["left_grf_vertical_rmse_bw"] = rmse(left[:, 1], left_ref[:, 1]) / weight
    out["left_grf_horizontal_rmse_bw"] = rmse(left[:, 0], left_ref[:, 0]) / weight
    return out
