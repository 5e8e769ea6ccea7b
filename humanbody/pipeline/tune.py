"""The tuning stage: the soft contact fitted to a walk's ground reactions, as ``humanbody
tune`` runs it.

[`run_tune`][humanbody.pipeline.tune.run_tune] takes a
[`TuneOptions`][humanbody.pipeline.tune.TuneOptions] (one field per option of the command)
and returns a [`TuneRun`][humanbody.pipeline.tune.TuneRun]: the fit, and ``document``, the
JSON object that ``humanbody tune --json`` prints. Winter's stride by default
([`fit_contact`][humanbody.tuning.fit.fit_contact]), or an OpenSim trial
([`tune_trial_contact`][humanbody.pipeline.trial.tune_trial_contact], with the cross-trial
test of Winter's contact on it). [`StageOptions`][humanbody.pipeline.tune.StageOptions] holds
what the inverse stage ([`humanbody.pipeline.inverse`][humanbody.pipeline.inverse]) shares.

Examples:
    >>> options = TuneOptions(vertical_exponent=0.6, n_starts=1)
    >>> options.fit_options()["vertical_exponent"], options.fit_options()["n_starts"]
    (0.6, 1)
    >>> TuneOptions(bsip="model")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    humanbody.exceptions.InputError: --bsip model needs --opensim-setup (the .osim model's ...
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

from .._validate import float_in_range, one_of
from ..exceptions import InputError
from .documents import contact_params_document, fit_diagnostics, round_document, trial_summary

if TYPE_CHECKING:
    from ..compare import GaitReference
    from ..model.load import BodyModel
    from ..trial.record import Trial
    from ..trial.trajectory import Trajectory
    from ..trial.winter_gait import WinterGait
    from ..tuning.corrected import CorrectedContactFit
    from ..tuning.fit import ContactFit

__all__ = [
    "BSIP_CHOICES",
    "CONTACT_MODELS",
    "CORRECTION_JACOBIANS",
    "LEFT_FOOT_CHOICES",
    "StageOptions",
    "TuneOptions",
    "TuneRun",
    "WinterWalk",
    "load_stage_trial",
    "load_winter_walk",
    "run_tune",
    "write_tune_plots",
]

BSIP_CHOICES = ("dumas2007", "winter1990", "model")
"""The body's leg segment parameters: Dumas 2007 or Winter 1990 scaled to the subject, or
the .osim model's own (a trial only)."""
LEFT_FOOT_CHOICES = ("shifted_right", "model")
"""Winter's left foot: the right foot's motion half a stride later, or the model's own."""
CONTACT_MODELS = ("linear", "path-corrected")
"""The contact models of ``humanbody tune --contact-model``: the paper's linear law alone
(``"params"``, ``"metrics"``), or with it the path-corrected model
([`fit_corrected_contact`][humanbody.tuning.corrected.fit_corrected_contact]) under the
document's ``"contact_model"`` key."""
CORRECTION_JACOBIANS = ("exact", "finite-difference")
"""The path-corrected model's least-squares Jacobians, those of
[`JACOBIANS`][humanbody.tuning.path_correction.JACOBIANS] (named here too: the command line
imports no tuning module before it runs)."""


def _int_at_least(field: str, value: object, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise InputError(f"{field} must be an integer >= {low}, got {value!r}")
    return value


@dataclass(frozen=True)
class StageOptions:
    """What the inverse and tuning stages share: the walk, the body and the tuning.

    Attributes:
        opensim_setup: An OpenSim InverseDynamicsTool setup (its trial), or ``None`` for
            Winter's stride.
        bsip: The leg segment parameters ([`BSIP_CHOICES`][humanbody.pipeline.tune.BSIP_CHOICES];
            ``"model"`` with a setup only).
        moment_weight: Weight in [0, 1] of the joint moments against the ground reactions in
            the tuning; ``None``: the fit's default (the ground reactions alone).
        friction: Slipping anchors (``False``: the paper's pure anchored spring).
        vertical_exponent: Exponent in (0, 3] of a power-law vertical spring; ``None``: the
            paper's linear law (1).
        left_foot: Winter's left foot
            ([`LEFT_FOOT_CHOICES`][humanbody.pipeline.tune.LEFT_FOOT_CHOICES]).
        timing: Also report wall times (not reproducible).

    Raises:
        InputError: A value out of range, or ``bsip="model"`` without a setup.
    """

    opensim_setup: str | os.PathLike[str] | None = None
    bsip: str = "dumas2007"
    moment_weight: float | None = None
    friction: bool = True
    vertical_exponent: float | None = None
    left_foot: str = "shifted_right"
    timing: bool = False

    def __post_init__(self) -> None:
        one_of("bsip", self.bsip, BSIP_CHOICES)
        one_of("left_foot", self.left_foot, LEFT_FOOT_CHOICES)
        if self.moment_weight is not None:
            float_in_range("moment_weight", self.moment_weight, 0.0, 1.0)
        if self.vertical_exponent is not None:
            exponent = float_in_range("vertical_exponent", self.vertical_exponent, 0.0, 3.0)
            if exponent == 0.0:
                raise InputError("vertical_exponent must be in (0, 3], got 0")
        if self.bsip == "model" and self.opensim_setup is None:
            raise InputError("--bsip model needs --opensim-setup (the .osim model's inertials)")

    def fit_options(self) -> dict:
        """The keyword arguments of [`fit_contact`][humanbody.tuning.fit.fit_contact]."""
        from ..tuning.fit import DEFAULT_MOMENT_WEIGHT

        return {
            "moment_weight": DEFAULT_MOMENT_WEIGHT
            if self.moment_weight is None
            else self.moment_weight,
            "friction": self.friction,
            "left_foot": self.left_foot,
            "vertical_exponent": 1.0 if self.vertical_exponent is None else self.vertical_exponent,
        }


@dataclass(frozen=True)
class TuneOptions(StageOptions):
    """The options of ``humanbody tune`` ([`StageOptions`][humanbody.pipeline.tune.StageOptions]
    and these).

    Attributes:
        fit_x_offsets: Fit the sole points' x offsets too (``False``: the depths only).
        n_starts: Starts of the geometry search (each about 0.2 s).
        seed: Seed of the random starts.
        tradeoff: Winter's stride only: also fit each of these moment weights (at least two)
            and report the trade-off.
        contact_model: [`CONTACT_MODELS`][humanbody.pipeline.tune.CONTACT_MODELS]:
            ``"path-corrected"`` also fits that model (and, for a trial, cross-validates it
            with Winter's stride).
        correction_starts: Starts (>= 1) of the path-corrected model's correction fit, the
            lowest objective kept (each about 2 s on Winter's stride).
        correction_jacobian: The Jacobian of the correction's least squares
            ([`CORRECTION_JACOBIANS`][humanbody.pipeline.tune.CORRECTION_JACOBIANS]).
    """

    fit_x_offsets: bool = True
    n_starts: int = 3
    seed: int = 0
    tradeoff: Sequence[float] | None = None
    contact_model: str = "linear"
    correction_starts: int = 4
    correction_jacobian: str = "exact"

    def __post_init__(self) -> None:
        super().__post_init__()
        one_of("contact_model", self.contact_model, CONTACT_MODELS)
        one_of("correction_jacobian", self.correction_jacobian, CORRECTION_JACOBIANS)
        _int_at_least("correction_starts", self.correction_starts, 1)
        _int_at_least("n_starts", self.n_starts, 1)
        _int_at_least("seed", self.seed, 0)
        if self.tradeoff is not None:
            weights = tuple(float_in_range("tradeoff weight", w, 0.0, 1.0) for w in self.tradeoff)
            if len(weights) < 2:
                raise InputError("tradeoff needs at least two moment weights")
            object.__setattr__(self, "tradeoff", weights)

    def corrected_options(self):
        """The [`CorrectedContactOptions`][humanbody.tuning.corrected.CorrectedContactOptions]
        of the path-corrected model."""
        from ..tuning.corrected import CorrectedContactOptions
        from ..tuning.path_correction import PathCorrectionOptions

        return CorrectedContactOptions(
            correction=PathCorrectionOptions(jacobian=self.correction_jacobian),
            correction_starts=self.correction_starts,
        )

    def fit_options(self) -> dict:
        """The keyword arguments of [`fit_contact`][humanbody.tuning.fit.fit_contact]."""
        return {
            **super().fit_options(),
            "fit_x_offsets": self.fit_x_offsets,
            "n_starts": self.n_starts,
            "seed": self.seed,
        }


@dataclass(frozen=True, eq=False)
class TuneRun:
    """What the tuning stage computes.

    Attributes:
        document: The JSON object of ``humanbody tune --json``, rounded as it prints it.
        fit: The [`ContactFit`][humanbody.tuning.fit.ContactFit] (constants, sole
            offsets, the inverse dynamics with them).
        tradeoff_fits: One fit per weight of ``options.tradeoff`` (Winter's stride).
        trial: The trial, or ``None`` for Winter's stride.
        reference: Winter's reference reactions and moments (``None`` for a trial).
        gait: Winter's gait data (``None`` for a trial).
        corrected: The path-corrected model
            ([`CorrectedContactFit`][humanbody.tuning.corrected.CorrectedContactFit]) with
            ``contact_model="path-corrected"``, else ``None``.
    """

    document: dict
    fit: ContactFit
    tradeoff_fits: tuple[ContactFit, ...] = ()
    trial: Trial | None = None
    reference: GaitReference | None = None
    gait: WinterGait | None = None
    corrected: CorrectedContactFit | None = None


class WinterWalk(NamedTuple):
    """Winter's stride on a model: gait data, body, trajectory and reference."""

    gait: WinterGait
    body: BodyModel
    trajectory: Trajectory
    reference: GaitReference


def load_winter_walk(bsip: str = "dumas2007") -> WinterWalk:
    """Winter's gait, his subject's model (with ``bsip``'s leg parameters), his stride and
    its reference reactions and moments."""
    from ..compare import winter_reference
    from ..io.winter import winter_stride_trajectory
    from ..io.winter_tables import load_winter
    from ..model.load import load_model
    from ..model.subjects import winter_subject

    gait = load_winter()
    body = load_model(winter_subject(bsip=bsip))
    trajectory = winter_stride_trajectory(body, gait)
    return WinterWalk(gait, body, trajectory, winter_reference(gait, trajectory))


def load_stage_trial(options: StageOptions) -> Trial:
    """The trial of ``options.opensim_setup`` with ``options.bsip``'s inertials."""
    from ..io.opensim_trial import load_opensim_trial

    return load_opensim_trial(options.opensim_setup, bsip=options.bsip)


def run_tune(
    options: TuneOptions | None = None,
    *,
    trial: Trial | None = None,
    body: BodyModel | None = None,
) -> TuneRun:
    """Tune the contact as ``humanbody tune`` does (module docstring), without printing.

    Args:
        options: The command's options (default: its defaults, Winter's stride).
        trial: A [`Trial`][humanbody.trial.record.Trial] already loaded, tuned instead of
            ``options.opensim_setup``'s.
        body: The trial's model, when already built (else built from its subject).

    Returns:
        The fit and its document ([`TuneRun`][humanbody.pipeline.tune.TuneRun]).

    Raises:
        InputError: ``tradeoff`` with a trial, or a bad trial.
        FitError: The fit fails.
    """
    from ..tuning.fit import ContactFitOptions, fit_contact, fit_tradeoff

    options = TuneOptions() if options is None else options
    if trial is not None or options.opensim_setup is not None:
        if options.tradeoff is not None:
            raise InputError("--tradeoff is for Winter's stride; not with --opensim-setup")
        trial = load_stage_trial(options) if trial is None else trial
        return _run_trial_tune(options, trial, body)
    walk = load_winter_walk(options.bsip)
    fit_options = options.fit_options()
    left_foot = fit_options.pop("left_foot")
    contact_options = ContactFitOptions(**fit_options)
    walk_args = (walk.body, walk.trajectory, walk.reference)
    fit = fit_contact(*walk_args, contact_options, left_foot=left_foot)
    document = {
        "params": contact_params_document(fit.params, fit.sole_offsets_m),
        "metrics": dict(fit.metrics),
        "diagnostics": fit_diagnostics(fit, options.timing),
    }
    corrected = None
    if options.contact_model == "path-corrected":
        document["contact_model"], corrected = _winter_corrected_document(
            walk, options.corrected_options()
        )
    fits = ()
    if options.tradeoff is not None:
        fits = tuple(
            fit_tradeoff(*walk_args, options.tradeoff, contact_options, left_foot=left_foot)
        )
        document["tradeoff"] = [
            {"moment_weight": f.moment_weight, "metrics": dict(f.metrics)} for f in fits
        ]
    return TuneRun(round_document(document), fit, fits, None, walk.reference, walk.gait, corrected)


def _run_trial_tune(options: TuneOptions, trial: Trial, body: BodyModel | None) -> TuneRun:
    from ..model.load import load_model
    from .trial import predict_with_winter_contact, tune_trial_contact

    body = load_model(trial.subject) if body is None else body
    tuning = tune_trial_contact(trial, body=body, **options.fit_options())
    fit = tuning.fit
    document = {
        "trial": trial_summary(trial),
        "params": contact_params_document(fit.params, fit.sole_offsets_m),
        "metrics": dict(tuning.metrics),
        "diagnostics": fit_diagnostics(fit, options.timing),
        "cross_trial_winter_contact": predict_with_winter_contact(trial, body=body),
    }
    if options.contact_model == "path-corrected":
        document["contact_model"], document["cross_validation"] = _trial_corrected_documents(
            trial, body, options.corrected_options()
        )
    return TuneRun(round_document(document), fit, (), trial)


def _corrected_document(fit, metrics: dict, start_metrics: dict | None, options=None) -> dict:
    """The ``"contact_model"`` object of a path-corrected fit: its objective, constants,
    correction, metrics and those of its linear stage (``options``: the fit's, default
    ``CorrectedContactOptions()``)."""
    from ..tuning.corrected import CorrectedContactOptions
    from ..tuning.fit import sole_offset_params

    options = CorrectedContactOptions() if options is None else options
    bounds = options.correction
    document = {
        "name": "path-corrected",
        "objective": {
            "moment_weight": options.moment_weight,
            "cop_weight": options.cop_weight,
            "regularization": bounds.regularization,
            "correction_starts": options.correction_starts,
            "optimizer": bounds.method,
            "jacobian": bounds.jacobian,
        },
        "params": {
            "K_x_N_per_m": fit.params.K_x_N_per_m,
            "K_y_N_per_m": fit.params.K_y_N_per_m,
            "D_x_Ns_per_m": fit.params.D_x_Ns_per_m,
            "D_y_Ns_per_m": fit.params.D_y_Ns_per_m,
            **sole_offset_params(fit.sole_offsets_m),
        },
        "correction": {
            "n_nodes": bounds.n_nodes,
            "bound_shift_m": bounds.max_shift_m,
            "bound_rotation_deg": math.degrees(bounds.max_rotation_rad),
            **fit.correction.max_abs(),
            **fit.correction.rms(),
        },
        "metrics": metrics,
        "diagnostics": {
            "cost": fit.cost,
            "n_evaluations": fit.n_evaluations,
            "start_costs": list(fit.start_costs),
        },
    }
    if start_metrics is not None:
        document["start_metrics"] = start_metrics
    return document


def _winter_corrected_document(walk: WinterWalk, options) -> tuple[dict, CorrectedContactFit]:
    from ..compare import compute_metrics
    from ..io.winter import load_winter_trial
    from ..tuning.corrected import fit_corrected_contact

    reactions = load_winter_trial(walk.body, walk.gait).reactions
    fit = fit_corrected_contact(
        walk.body, walk.trajectory, walk.reference, reactions, options, left_foot="shifted_right"
    )
    document = _corrected_document(
        fit,
        compute_metrics(fit.result, walk.reference),
        compute_metrics(fit.start.result, walk.reference),
        options,
    )
    return document, fit


def _trial_metrics(result, trial: Trial) -> dict:
    """Both feet's reactions and, with reference moments, both legs' moments."""
    from .trial import compute_trial_grf_metrics, compute_trial_moment_metrics

    metrics = compute_trial_grf_metrics(result, trial)
    if trial.reference_moments_Nm is not None:
        metrics.update(compute_trial_moment_metrics(result, trial))
    return metrics


def _trial_leg_moments(trial: Trial, body: BodyModel, kin) -> dict:
    """Both legs' reference moments as rows of the objective, each over its foot's own
    stance (a leg without reference moments is left out)."""
    from ..trial.record import SIDES
    from ..tuning.problem import JOINTS, LegMoments

    moments = trial.reference_moments_Nm or {}
    legs = {}
    for side in SIDES:
        if all(f"{side}_{j}" in moments for j in JOINTS):
            legs[side] = LegMoments(
                {j: kin.tau_free[:, body.v_index(f"{side}_{j}")] for j in JOINTS},
                {j: moments[f"{side}_{j}"] for j in JOINTS},
                trial.phase_mask(side, "stance"),
            )
    return legs


def _trial_corrected_documents(trial: Trial, body: BodyModel, options) -> tuple[dict, dict]:
    """The path-corrected model tuned on the trial (both legs' moments in the objective,
    each over its own stance), and the cross-validation: each walk's constants, scaled by
    body weight, on the other with its sole depths and path correction refitted."""
    from ..compare import compute_metrics
    from ..dynamics.stride_kinematics import compute_stride_kinematics
    from ..io.winter import load_winter_trial
    from ..tuning.corrected import (
        CorrectedContactOptions,
        fit_corrected_contact,
        fit_corrected_geometry,
    )
    from ..tuning.path_correction import PathCorrectionOptions
    from .trial import _inverse_options, scale_contact_to_body_weight, trial_reference

    # The constants carried over fit from one start: the depths' search is slow (76
    # variables) and its spread is not what the cross-validation measures. By differences:
    # a depth moves which samples touch, which the exact Jacobian (for fixed contact sets)
    # does not see; it lands higher there (docs/inverse.md).
    differences = PathCorrectionOptions(jacobian="finite-difference")
    carried = CorrectedContactOptions(correction=differences, correction_starts=1)

    reference = trial_reference(trial)
    kin = compute_stride_kinematics(body, trial.trajectory, **_inverse_options(trial))
    legs = _trial_leg_moments(trial, body, kin)
    own = fit_corrected_contact(
        body,
        trial.trajectory,
        reference,
        trial.reactions,
        options,
        kinematics=kin,
        leg_moments=legs,
    )
    document = _corrected_document(
        own, _trial_metrics(own.result, trial), _trial_metrics(own.start.result, trial), options
    )
    walk = load_winter_walk()
    winter_reactions = load_winter_trial(walk.body, walk.gait).reactions
    winter_args = (walk.body, walk.trajectory, walk.reference, winter_reactions)
    winter = fit_corrected_contact(*winter_args, options, left_foot="shifted_right")
    winter_mass, trial_mass = walk.body.body_mass_kg, body.body_mass_kg
    to_trial = fit_corrected_geometry(
        body,
        trial.trajectory,
        reference,
        trial.reactions,
        scale_contact_to_body_weight(winter.params, winter_mass, trial_mass),
        carried,
        kinematics=kin,
        leg_moments=legs,
    )
    to_winter = fit_corrected_geometry(
        *winter_args,
        scale_contact_to_body_weight(own.params, trial_mass, winter_mass),
        carried,
        left_foot="shifted_right",
    )
    cross = {
        "body_weight_ratio": trial_mass / winter_mass,
        "winter_to_trial": _corrected_document(
            to_trial, _trial_metrics(to_trial.result, trial), None, carried
        ),
        "trial_to_winter": _corrected_document(
            to_winter, compute_metrics(to_winter.result, walk.reference), None, carried
        ),
        "winter_own": _corrected_document(
            winter, compute_metrics(winter.result, walk.reference), None, options
        ),
    }
    return document, cross


def write_tune_plots(run: TuneRun, folder: str | os.PathLike[str]) -> tuple[Path, ...]:
    """The figures of ``humanbody tune --plots`` into ``folder`` (which exists): for
    Winter's stride ``tune_grf.png`` (and ``tune_tradeoff.png`` with a trade-off; with the
    path-corrected model ``tune_grf_path_corrected.png`` and
    ``tune_torques_path_corrected.png``, its torques with the linear law's); a trial's tuning
    draws none here.

    Returns:
        The files written.
    """
    from ..plots import plot_ground_reactions, plot_joint_torques, plot_tradeoff

    if run.trial is not None:
        return ()
    folder = Path(folder)
    fit = run.fit
    written = [
        plot_ground_reactions(
            fit.result,
            run.reference,
            folder / "tune_grf.png",
            measured_phases=run.gait.measured_phases,
            title=f"Ground reactions, tuned contact (moment weight {fit.moment_weight:g})",
        )
    ]
    if run.corrected is not None:
        phases = run.gait.measured_phases
        written.append(
            plot_ground_reactions(
                run.corrected.result,
                run.reference,
                folder / "tune_grf_path_corrected.png",
                measured_phases=phases,
                title="Ground reactions, path-corrected linear law",
            )
        )
        written.append(
            plot_joint_torques(
                {
                    "linear law (tuned, default)": fit.result,
                    "path-corrected": run.corrected.result,
                },
                run.reference,
                folder / "tune_torques_path_corrected.png",
                measured_phases=phases,
                title="Right-leg torques: the linear law and the path-corrected model",
            )
        )
    if run.tradeoff_fits:
        written.append(
            plot_tradeoff(
                [f.moment_weight for f in run.tradeoff_fits],
                [f.metrics for f in run.tradeoff_fits],
                folder / "tune_tradeoff.png",
                chosen=fit.moment_weight,
            )
        )
    return tuple(Path(p) for p in written)
