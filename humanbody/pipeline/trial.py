"""Inverse dynamics and contact tuning of a recorded trial, with their metrics.

The functions here are what ``humanbody inverse --opensim-setup`` and ``humanbody tune
--opensim-setup`` run; they take any [`Trial`][humanbody.trial.record.Trial].

Metrics of the joint moments (against the trial's reference moments) use the keys of
[`compute_metrics`][humanbody.compare.compute_metrics]: ``{joint}_moment_rmse_Nm_per_kg``
and ``{joint}_moment_r`` for the right leg, the same with a ``left_`` prefix for the left
leg, each over that foot's stance (``phase="stance"``) or over every sample
(``phase="whole_trial"``); and the root residual's RMS. Metrics of the ground reactions
(``grf_vertical_rmse_bw``, ``grf_vertical_r``, ``grf_horizontal_*`` and ``left_*``) are over
each foot's stance, in body weights.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from .._validate import one_of
from ..compare import GaitReference, pearson_r, rmse
from ..contact.params import ContactParams
from ..dynamics.inverse import InverseDynamicsResult, inverse_dynamics
from ..dynamics.stride_kinematics import compute_stride_kinematics
from ..exceptions import InputError
from ..model.load import GRAVITY_M_S2, BodyModel, load_model
from ..trial.record import SIDES, Trial

__all__ = [
    "TrialInverse",
    "TrialTuning",
    "compute_trial_grf_metrics",
    "compute_trial_moment_metrics",
    "predict_trial_reactions",
    "predict_with_winter_contact",
    "run_trial_inverse",
    "scale_contact_to_body_weight",
    "trial_reference",
    "tune_trial_contact",
    "winter_tuned_contact",
    "with_opensim_reference",
    "write_moments_sto",
]

JOINTS = ("ankle", "knee", "hip")
PHASE_CHOICES = ("stance", "whole_trial")


def _prefix(side: str) -> str:
    return "" if side == "right" else "left_"


def _body(trial: Trial, body: BodyModel | None) -> BodyModel:
    if body is None:
        return load_model(trial.subject)
    if not isinstance(body, BodyModel) or body.base != "planar":
        raise InputError("body must be a planar humanbody BodyModel (load_model(..., 'planar'))")
    return body


def _inverse_options(trial: Trial) -> dict:
    """How a trial's feet are evaluated: Winter's half-stride left foot is built into his
    trial's reactions and trajectory; any other trial has both feet on their own motion."""
    one_cycle = abs(trial.trajectory.cycle_pct[0]) < 1e-6 and (
        abs(trial.trajectory.cycle_pct[-1] - 100.0) < 1e-6
    )
    return {"left_foot": "model", "periodic": bool(one_cycle)}


def with_opensim_reference(trial: Trial, setup_path: str | os.PathLike[str]) -> Trial:
    """The trial with OpenSim's own inverse dynamics of its setup as reference moments, run
    now
    ([`run_opensim_inverse_dynamics`][humanbody.io.opensim_tool.run_opensim_inverse_dynamics];
    needs the ``opensim`` package)."""
    from dataclasses import replace

    from ..io.opensim_model import _import_opensim
    from ..io.opensim_tool import run_opensim_inverse_dynamics
    from ..io.opensim_trial import moments_from_storage

    run = run_opensim_inverse_dynamics(setup_path)
    moments = moments_from_storage(
        np.asarray(run.time_s), tuple(run.labels), np.asarray(run.values), trial.time_s,
        f"OpenSim's output for {setup_path}",
    )  # fmt: skip
    version = getattr(_import_opensim("comparing with OpenSim"), "__version__", "")
    return replace(
        trial,
        reference_moments_Nm=moments,
        reference_name=f"OpenSim {version} InverseDynamicsTool, run on the same setup".strip(),
    )


def compute_trial_moment_metrics(
    result: InverseDynamicsResult, trial: Trial, *, phase: str = "stance"
) -> dict[str, float]:
    """Joint moments against the trial's reference moments (module docstring)."""
    one_of("phase", phase, PHASE_CHOICES)
    if trial.reference_moments_Nm is None:
        raise InputError(f"trial {trial.name!r} has no reference moments to compare with")
    if result.n_samples != trial.n_samples:
        raise InputError(
            f"result ({result.n_samples} samples) and trial ({trial.n_samples}) differ"
        )
    mass = trial.body_mass_kg
    out: dict[str, float] = {}
    for side in SIDES:
        rows = (
            trial.phase_mask(side, "stance")
            if phase == "stance"
            else np.ones(trial.n_samples, dtype=bool)
        )
        for joint in JOINTS:
            name = f"{side}_{joint}"
            if name not in trial.reference_moments_Nm:
                continue
            model = result.joint_torque_Nm[name][rows]
            reference = trial.reference_moments_Nm[name][rows]
            key = f"{_prefix(side)}{joint}_moment"
            out[f"{key}_rmse_Nm_per_kg"] = rmse(model, reference) / mass
            out[f"{key}_r"] = pearson_r(model, reference)
    force, moment = result.root_residual_force_in_world_N, result.root_residual_moment_Nm
    out["root_residual_rms_N"] = float(np.sqrt(np.mean(np.sum(force**2, axis=1))))
    out["root_residual_rms_Nm"] = float(np.sqrt(np.mean(moment**2)))
    return out


def compute_trial_grf_metrics(result: InverseDynamicsResult, trial: Trial) -> dict[str, float]:
    """The model's ground reactions against the trial's measured ones, each foot's stance."""
    weight = trial.body_mass_kg * GRAVITY_M_S2
    out: dict[str, float] = {}
    for side in SIDES:
        rows = trial.phase_mask(side, "stance")
        model = result.grf_in_world_N[side][rows]
        measured = trial.reactions[side].force_in_world_N[rows, :2]
        for axis, label in ((1, "vertical"), (0, "horizontal")):
            key = f"{_prefix(side)}grf_{label}"
            out[f"{key}_rmse_bw"] = rmse(model[:, axis], measured[:, axis]) / weight
            out[f"{key}_r"] = pearson_r(model[:, axis], measured[:, axis])
    return out


@dataclass(frozen=True, eq=False)
class TrialInverse:
    """Inverse dynamics of a trial with its measured reactions.

    Attributes:
        trial: The trial.
        body: Its model.
        result: Torques, root residual, reactions as applied.
        metrics: Moments against the reference over each foot's stance (empty without a
            reference).
        metrics_whole_trial: The same over every sample.
        wall_time_s: Wall time of the inverse dynamics alone [s].
    """

    trial: Trial
    body: BodyModel
    result: InverseDynamicsResult
    metrics: Mapping[str, float]
    metrics_whole_trial: Mapping[str, float]
    wall_time_s: float


def run_trial_inverse(trial: Trial, *, body: BodyModel | None = None) -> TrialInverse:
    """Inverse dynamics of a trial with each foot's measured reaction at its centre of
    pressure, with the free moment
    ([`inverse_dynamics`][humanbody.dynamics.inverse.inverse_dynamics]).

    Args:
        trial: The trial.
        body: Its model, when already built (else built from its subject).

    Returns:
        The result and its metrics against the reference moments
        ([`TrialInverse`][humanbody.pipeline.trial.TrialInverse]).
    """
    if not isinstance(trial, Trial):
        raise InputError(f"trial must be a humanbody Trial, got {type(trial).__name__}")
    body = _body(trial, body)
    started = time.perf_counter()
    result = inverse_dynamics(
        body, trial.trajectory, measured_grf=trial, **_inverse_options(trial)
    )
    wall = time.perf_counter() - started
    if trial.reference_moments_Nm is None:
        stance, whole = {}, {}
    else:
        stance = compute_trial_moment_metrics(result, trial)
        whole = compute_trial_moment_metrics(result, trial, phase="whole_trial")
    return TrialInverse(trial, body, result, stance, whole, wall)


def write_moments_sto(
    path: str | os.PathLike[str], result: InverseDynamicsResult, *, overwrite: bool = False
) -> Path:
    """The sagittal joint moments as an OpenSim storage file, OpenSim's column names and
    signs (``hip_flexion_r_moment``, ``knee_angle_r_moment``, ``ankle_angle_r_moment``,
    ``_l``; N·m), at the result's times, so that it opens in OpenSim and compares column by
    column with its inverse dynamics. Written atomically."""
    from ..io.opensim_trial import OPENSIM_MOMENT_COLUMNS
    from ..io.storage import Storage, write_storage

    joints = list(OPENSIM_MOMENT_COLUMNS)
    storage = Storage(
        name="humanbody inverse dynamics (sagittal)",
        time_s=np.asarray(result.time_s, dtype=float),
        labels=tuple(OPENSIM_MOMENT_COLUMNS[j] for j in joints),
        values=np.column_stack([result.joint_torque_Nm[j] for j in joints]),
        in_degrees=False,
    )
    return write_storage(path, storage, overwrite=overwrite)


def trial_reference(trial: Trial) -> GaitReference:
    """A trial's reactions and right-leg reference moments on its samples, as the contact
    tuning takes them (the right foot's stance for the metrics, every sample fitted)."""
    n = trial.n_samples
    moments = trial.reference_moments_Nm or {}
    return GaitReference(
        cycle_pct=np.asarray(trial.trajectory.cycle_pct, dtype=float),
        grf_in_world_N={s: np.asarray(trial.reactions[s].force_in_world_N[:, :2]) for s in SIDES},
        joint_moment_Nm={
            joint: np.asarray(moments.get(f"right_{joint}", np.zeros(n))) for joint in JOINTS
        },
        stance=trial.phase_mask("right", "stance"),
        fit_samples=np.ones(n, dtype=bool),
        body_mass_kg=trial.body_mass_kg,
    )


@dataclass(frozen=True, eq=False)
class TrialTuning:
    """The contact tuned against a trial's measured reactions.

    Attributes:
        fit: The fit ([`ContactFit`][humanbody.tuning.fit.ContactFit]): constants, sole
            offsets, result.
        metrics: Ground reactions of both feet over their stances
            ([`compute_trial_grf_metrics`][humanbody.pipeline.trial.compute_trial_grf_metrics])
            and, with reference moments, the moments
            ([`compute_trial_moment_metrics`][humanbody.pipeline.trial.compute_trial_moment_metrics]).
    """

    fit: object
    metrics: Mapping[str, float]


def tune_trial_contact(trial: Trial, *, body: BodyModel | None = None, **options) -> TrialTuning:
    """Tune the soft contact ([`fit_contact`][humanbody.tuning.fit.fit_contact]) against
    a trial's measured reactions, both feet on their own motion; ``options`` go to
    ``fit_contact`` (``left_foot`` is ignored: both feet are the trial's)."""
    from ..tuning.fit import ContactFitOptions, fit_contact

    body = _body(trial, body)
    if options.get("moment_weight", 0.0) > 0.0 and trial.reference_moments_Nm is None:
        raise InputError(
            f"moment_weight > 0 needs reference moments; trial {trial.name!r} has none"
        )
    flags = _inverse_options(trial)
    kinematics = compute_stride_kinematics(body, trial.trajectory, **flags)
    options.pop("left_foot", None)
    fit = fit_contact(
        body,
        trial.trajectory,
        trial_reference(trial),
        ContactFitOptions(**options),
        kinematics=kinematics,
    )
    metrics = compute_trial_grf_metrics(fit.result, trial)
    if trial.reference_moments_Nm is not None:
        metrics.update(compute_trial_moment_metrics(fit.result, trial))
    return TrialTuning(fit, metrics)


def scale_contact_to_body_weight(
    contact: ContactParams, from_mass_kg: float, to_mass_kg: float
) -> ContactParams:
    """Contact constants for another body weight: stiffnesses and dampings scaled by the
    ratio of masses (the same sinking under the same share of body weight).

    Examples:
        >>> scaled = scale_contact_to_body_weight(ContactParams(5e4, 4e4, 300.0, 200.0), 50, 75)
        >>> scaled.K_x_N_per_m, scaled.D_y_Ns_per_m
        (75000.0, 300.0)
    """
    from dataclasses import replace

    ratio = float(to_mass_kg) / float(from_mass_kg)
    return replace(
        contact,
        K_x_N_per_m=contact.K_x_N_per_m * ratio,
        K_y_N_per_m=contact.K_y_N_per_m * ratio,
        D_x_Ns_per_m=contact.D_x_Ns_per_m * ratio,
        D_y_Ns_per_m=contact.D_y_Ns_per_m * ratio,
    )


@cache
def winter_tuned_contact() -> tuple[ContactParams, np.ndarray, float]:
    """The contact tuned on Winter's stride by the default tuning (his subject, Dumas'
    inertials, the left foot half a stride later): constants, sole offsets (a read-only
    (4, 2) array) and his body mass [kg]. Computed once per process: it depends on the
    packaged data alone."""
    from ..compare import winter_reference
    from ..io.winter import winter_stride_trajectory
    from ..io.winter_tables import load_winter
    from ..model.subjects import winter_subject
    from ..tuning.fit import fit_contact

    gait = load_winter()
    subject = winter_subject()
    winter_body = load_model(subject)
    stride = winter_stride_trajectory(winter_body, gait)
    fit = fit_contact(
        winter_body, stride, winter_reference(gait, stride), left_foot="shifted_right"
    )
    offsets = np.array(fit.sole_offsets_m)
    offsets.flags.writeable = False
    return fit.params, offsets, subject.body_mass_kg


def predict_with_winter_contact(trial: Trial, *, body: BodyModel | None = None) -> dict:
    """The cross-trial test: the contact tuned on Winter's stride
    ([`winter_tuned_contact`][humanbody.pipeline.trial.winter_tuned_contact]), scaled by
    body weight, predicting the trial's reactions; once with Winter's sole offsets as tuned
    (they also absorb his markers' height above his floor), once with the trial's own sole
    on its floor (offsets zero, the ground at the plates' height)."""
    from dataclasses import replace

    params, offsets, winter_mass_kg = winter_tuned_contact()
    scaled = scale_contact_to_body_weight(params, winter_mass_kg, trial.body_mass_kg)
    floor = float(trial.notes.get("floor_height_m", 0.0))
    _, as_tuned = predict_trial_reactions(trial, scaled, offsets, body=body)
    _, at_floor = predict_trial_reactions(
        trial, replace(scaled, ground_height_m=floor), np.zeros((4, 2)), body=body
    )
    return {
        "winter_params_scaled": {
            "K_x_N_per_m": scaled.K_x_N_per_m,
            "K_y_N_per_m": scaled.K_y_N_per_m,
            "D_x_Ns_per_m": scaled.D_x_Ns_per_m,
            "D_y_Ns_per_m": scaled.D_y_Ns_per_m,
            "body_weight_ratio": trial.body_mass_kg / winter_mass_kg,
        },
        "with_winter_sole_offsets": as_tuned,
        "with_trial_sole_at_floor": at_floor,
    }


def predict_trial_reactions(
    trial: Trial,
    contact: ContactParams,
    sole_offsets_m: np.ndarray,
    *,
    body: BodyModel | None = None,
) -> tuple[InverseDynamicsResult, dict[str, float]]:
    """The ground reactions a given contact produces on a trial's motion, with their
    metrics against the measured ones (e.g. constants tuned on another trial)."""
    body = _body(trial, body)
    result = inverse_dynamics(
        body, trial.trajectory, contact, sole_offsets_m=sole_offsets_m, **_inverse_options(trial)
    )
    return result, compute_trial_grf_metrics(result, trial)
