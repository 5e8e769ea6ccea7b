"""The inverse-dynamics stage, as ``humanbody inverse`` runs it.

[`run_inverse`][humanbody.pipeline.inverse.run_inverse] takes an
[`InverseOptions`][humanbody.pipeline.inverse.InverseOptions] (one field per option of the
command) and returns an [`InverseRun`][humanbody.pipeline.inverse.InverseRun]: the results,
and ``document``, the JSON object that ``humanbody inverse --json`` prints.

* Winter's stride (no setup): the inverse dynamics with the soft contact, tuned on the spot
  ([`fit_contact`][humanbody.tuning.fit.fit_contact]) or read from a ``tune --json``
  file (``params_path``), and with his measured ground reaction, with both leg-parameter
  tables (the model check).
* An OpenSim trial (``opensim_setup``, or a loaded ``trial``): each foot's measured
  reaction ([`run_trial_inverse`][humanbody.pipeline.trial.run_trial_inverse]), against the
  trial's reference moments (OpenSim's, run now, with ``run_opensim``).

The per-frame table is [`write_inverse_csv`][humanbody.io.tables.write_inverse_csv] of
``run.result``; the figures
[`write_inverse_plots`][humanbody.pipeline.inverse.write_inverse_plots].

Examples:
    >>> InverseOptions(params_path="tune.json", moment_weight=0.1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    humanbody.exceptions.InputError: --moment-weight apply to the tuning; with --params ...
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..exceptions import InputError
from .documents import (
    contact_params_document,
    fit_diagnostics,
    read_contact_params,
    round_document,
    trial_summary,
)
from .tune import StageOptions, load_stage_trial, load_winter_walk

if TYPE_CHECKING:
    from ..compare import GaitReference
    from ..dynamics.inverse import InverseDynamicsResult
    from ..model.load import BodyModel
    from ..trial.record import Trial
    from ..trial.winter_gait import WinterGait
    from ..tuning.fit import ContactFit

__all__ = ["InverseOptions", "InverseRun", "run_inverse", "write_inverse_plots"]

_PARAMS_WITH_TRIAL = (
    "--params applies to Winter's stride; --opensim-setup uses the trial's measured reactions"
)


@dataclass(frozen=True)
class InverseOptions(StageOptions):
    """The options of ``humanbody inverse``
    ([`StageOptions`][humanbody.pipeline.tune.StageOptions] and these).

    Attributes:
        params_path: A ``tune --json`` file whose contact is used instead of tuning
            (Winter's stride only; the tuning's options then do not apply).
        run_opensim: With a setup: run OpenSim's InverseDynamicsTool on it now and compare
            with its moments (default: the setup's stored output, if any).

    Raises:
        InputError: ``params_path`` with a setup or with a tuning option.
    """

    params_path: str | os.PathLike[str] | None = None
    run_opensim: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.params_path is None:
            return
        if self.opensim_setup is not None:
            raise InputError(_PARAMS_WITH_TRIAL)
        tuning_flags = {
            "--vertical-exponent": self.vertical_exponent is not None,
            "--moment-weight": self.moment_weight is not None,
            "--no-friction": not self.friction,
        }
        given = [flag for flag, used in tuning_flags.items() if used]
        if given:
            raise InputError(
                f"{', '.join(given)} apply to the tuning; with --params the file's contact is"
                " used as it is (drop them, or drop --params to tune)"
            )


@dataclass(frozen=True, eq=False)
class InverseRun:
    """What the inverse stage computes.

    Attributes:
        document: The JSON object of ``humanbody inverse --json``, rounded as it prints it.
        result: The [`InverseDynamicsResult`][humanbody.dynamics.inverse.InverseDynamicsResult]
            of the per-frame table: Winter's stride with the soft contact, or a trial with
            its measured reactions.
        body: The model it ran on.
        measured: Winter's stride with his measured ground reaction (``None`` for a trial).
        fit: The contact fit (``None`` with ``params_path`` or for a trial).
        trial: The trial (``None`` for Winter's stride).
        reference: Winter's reference reactions and moments (``None`` for a trial).
        gait: Winter's gait data (``None`` for a trial).
    """

    document: dict
    result: InverseDynamicsResult
    body: BodyModel
    measured: InverseDynamicsResult | None = None
    fit: ContactFit | None = None
    trial: Trial | None = None
    reference: GaitReference | None = None
    gait: WinterGait | None = None


def _moment_metrics(metrics: Mapping[str, float]) -> dict:
    from ..compare import MOMENT_KEYS

    keys = (*MOMENT_KEYS, "root_residual_rms_N", "root_residual_rms_Nm")
    return {k: metrics[k] for k in keys}


def run_inverse(
    options: InverseOptions | None = None, *, trial: Trial | None = None
) -> InverseRun:
    """Run the inverse dynamics as ``humanbody inverse`` does (module docstring), without
    printing or writing files.

    Args:
        options: The command's options (default: its defaults, Winter's stride).
        trial: A [`Trial`][humanbody.trial.record.Trial] already loaded, run instead of
            ``options.opensim_setup``'s.

    Returns:
        The results and their document ([`InverseRun`][humanbody.pipeline.inverse.InverseRun]).

    Raises:
        InputError: ``params_path`` with a trial, or a bad trial or params file.
        FitError: The contact tuning fails.
    """
    options = InverseOptions() if options is None else options
    if trial is not None or options.opensim_setup is not None:
        if options.params_path is not None:
            raise InputError(_PARAMS_WITH_TRIAL)
        return _run_trial_inverse(options, load_stage_trial(options) if trial is None else trial)
    return _run_winter_inverse(options)


def _run_winter_inverse(options: InverseOptions) -> InverseRun:
    from ..compare import compute_metrics
    from ..dynamics.inverse import inverse_dynamics
    from ..io.winter import load_winter_trial, winter_stride_trajectory
    from ..model.load import load_model
    from ..model.subjects import winter_subject
    from ..tuning.fit import ContactFitOptions, fit_contact

    walk = load_winter_walk(options.bsip)
    body, trajectory, reference = walk.body, walk.trajectory, walk.reference
    if options.params_path is not None:
        contact, offsets = read_contact_params(options.params_path)
        fit = None
    else:
        fit_options = options.fit_options()
        left_foot = fit_options.pop("left_foot")
        fit = fit_contact(
            body, trajectory, reference, ContactFitOptions(**fit_options), left_foot=left_foot
        )
        contact, offsets = fit.params, fit.sole_offsets_m
    result = inverse_dynamics(
        body, trajectory, contact, sole_offsets_m=offsets, left_foot=options.left_foot
    )
    subject = winter_subject(bsip=options.bsip)
    measured = inverse_dynamics(
        body, trajectory, measured_grf=load_winter_trial(body, walk.gait, subject=subject)
    )
    document = {
        "params": contact_params_document(contact, offsets),
        "metrics": compute_metrics(result, reference),
        "metrics_measured_grf": _moment_metrics(compute_metrics(measured, reference)),
    }
    # Winter's own leg parameters with his measured reaction: the model check of A.5.
    other = "winter1990" if options.bsip == "dumas2007" else "dumas2007"
    other_subject = winter_subject(bsip=other)
    other_body = load_model(other_subject)
    other_run = inverse_dynamics(
        other_body,
        winter_stride_trajectory(other_body, walk.gait),
        measured_grf=load_winter_trial(other_body, walk.gait, subject=other_subject),
    )
    document[f"metrics_measured_grf_{other}_bsip"] = _moment_metrics(
        compute_metrics(other_run, reference)
    )
    if fit is not None:
        document["diagnostics"] = fit_diagnostics(fit, options.timing)
    return InverseRun(
        round_document(document), result, body, measured, fit, None, reference, walk.gait
    )


def _run_trial_inverse(options: InverseOptions, trial: Trial) -> InverseRun:
    from .trial import run_trial_inverse, with_opensim_reference

    if options.run_opensim:
        trial = with_opensim_reference(trial, options.opensim_setup)
    run = run_trial_inverse(trial)
    document = {
        "trial": trial_summary(trial),
        "metrics_measured_grf": dict(run.metrics),
        "metrics_measured_grf_whole_trial": dict(run.metrics_whole_trial),
    }
    if options.timing:
        document["timing"] = {"inverse_dynamics_s": run.wall_time_s}
    return InverseRun(round_document(document), run.result, run.body, trial=trial)


def write_inverse_plots(run: InverseRun, folder: str | os.PathLike[str]) -> tuple[Path, ...]:
    """The figures of ``humanbody inverse --plots`` into ``folder`` (which exists): for
    Winter's stride ``inverse_grf.png`` (the paper's figure 2) and ``inverse_torques.png``;
    for a trial ``inverse_trial_moments.png``.

    Returns:
        The files written.
    """
    from ..plots import plot_ground_reactions, plot_joint_torques, plot_trial_moments

    folder = Path(folder)
    if run.trial is not None:
        path = folder / "inverse_trial_moments.png"
        return (Path(plot_trial_moments(run.result, run.trial, path)),)
    phases = run.gait.measured_phases
    return (
        Path(
            plot_ground_reactions(
                run.result, run.reference, folder / "inverse_grf.png", measured_phases=phases
            )
        ),
        Path(
            plot_joint_torques(
                {"measured GRF at CoP": run.measured, "tuned contact": run.result},
                run.reference,
                folder / "inverse_torques.png",
                measured_phases=phases,
            )
        ),
    )
