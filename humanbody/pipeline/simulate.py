"""The simulate stage: fit and simulate the underactuated model as ``humanbody simulate`` does.

[`run_simulation`][humanbody.pipeline.simulate.run_simulation] takes one
[`SimulateOptions`][humanbody.pipeline.simulate.SimulateOptions] (the command's options) and
returns a [`SimulationRun`][humanbody.pipeline.simulate.SimulationRun]: the JSON document that
``humanbody simulate --json`` prints, and the fit, body, trajectory and contact body behind it.
It loads the walk (Winter's stride, or an OpenSim trial's right single support), builds the
configuration and the contact, runs
[`fit_underactuated`][humanbody.underactuated.fit.fit_underactuated] and writes the figures and
the CSV asked for.

Examples:
    >>> options = SimulateOptions(contact="nominal", n_starts=1, max_iterations=1, n_workers=1)
    >>> run = run_simulation(options)
    >>> sorted(run.document)
    ['metrics', 'params', 'plots']
    >>> run.document["params"]["model"], run.document["params"]["contact"]["source"]
    ('single_support', 'nominal')
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .._validate import nonnegative_float, one_of, positive_float
from ..contact.params import ContactParams
from ..dynamics.forward import INTEGRATORS
from ..exceptions import InputError
from ..model.load import BodyModel, load_model
from ..trial.record import Trial
from ..trial.trajectory import Trajectory
from ..underactuated import (
    UPRIGHT_PELVIS_HEIGHT_M,
    FitOptions,
    PassiveElastic,
    ResidualWeights,
    StepActuated,
    TrialWindow,
    TrunkPD,
    UnderactuatedConfig,
    UnderactuatedResult,
    build_contact_body,
    default_weights,
    fit_underactuated,
    nominal_contact,
    trial_single_support,
)
from ..underactuated.config import DEFAULT_DT_S, positive_int
from ..underactuated.evaluator import JACOBIANS

__all__ = [
    "BSIPS",
    "CONTACTS",
    "STRIDE_FRICTION",
    "SimulateOptions",
    "SimulationRun",
    "run_simulation",
]

CONTACTS = ("nominal", "fitted")
"""The contact choices: the nominal constants, or the contact tuned on the same walk."""
BSIPS = ("dumas2007", "winter1990", "model")
"""The segment inertials of a trial's body."""
STRIDE_FRICTION = 0.8
"""Friction coefficient of the stride's contact (a common value for shoes on a floor)."""


@dataclass(frozen=True)
class SimulateOptions:
    """The options of ``humanbody simulate``, one field per flag.

    Attributes:
        stride: Fit the whole stride (``--stride``) instead of single support.
        trunk_pd: The trunk PD on the stance hip (``--no-pd`` turns it off).
        dt_s: Integration step [s].
        integrator: ``"semi-implicit-euler"`` or ``"rk4"``.
        jacobian: The fit's Jacobian, ``"exact"`` or ``"finite-difference"``; ``None``: exact
            where it applies (semi-implicit Euler and RK4 on a planar body), finite
            differences otherwise.
        contact: ``"nominal"``, ``"fitted"``, or ``None``: fitted for Winter's stride,
            nominal for a trial.
        n_levels: Step levels per joint; ``None``: 8 (single support) or 16 (stride).
        n_starts: Starts of the fit; ``None``: 3 (single support) or 1 (stride).
        max_iterations: Residual evaluations per start; ``None``: 50 or 10 (stride).
        n_workers: Threads or processes of the Jacobian; ``None``: min(2, cpu count).
        opensim_setup: An OpenSim InverseDynamicsTool setup: fit the trial's right single
            support instead of Winter's.
        bsip: With ``opensim_setup``: the segment inertials (``"dumas2007"`` by default,
            ``"winter1990"``, ``"model"``).
        plots_dir: A folder for figures 5 and 6 (PNG), or ``None``.
        csv_path: A file for the simulated motion (per-sample table), or ``None``.
        force: Replace an existing ``csv_path``.
        ramp_s: The ramp between two step levels [s] (``--ramp-ms``); ``None``: steps (0) for
            single support, ``STRIDE_RAMP_S`` for the stride.
        grf_weight_per_bw: The ground reaction's weight in the fit's objective [rad per body
            weight] (``--grf-weight``); ``None``: the fit's default
            ([`default_weights`][humanbody.underactuated.fit.default_weights]: 1.5 in single
            support, 0 on the stride); 0 with ``consistent_start=False`` and
            ``dense_velocity_weight_s=0`` is the objective of the angles alone.
        dense_velocity_weight_s: The weight of the joint velocities at every step [s]
            (``--dense-velocity-weight``); ``None``: the fit's default.
        consistent_start: Start each rollout with the measured load on the stance foot and its
            ankle balanced (``--no-consistent-start`` turns it off).

    Examples:
        >>> SimulateOptions(stride=True).stride, SimulateOptions().dt_s
        (True, 0.0004)
        >>> SimulateOptions(bsip="model")
        Traceback (most recent call last):
        ...
        humanbody.exceptions.InputError: --bsip applies to a trial: give --opensim-setup ...
    """

    stride: bool = False
    trunk_pd: bool = True
    dt_s: float = DEFAULT_DT_S
    integrator: str = "semi-implicit-euler"
    jacobian: str | None = None
    contact: str | None = None
    n_levels: int | None = None
    n_starts: int | None = None
    max_iterations: int | None = None
    n_workers: int | None = None
    opensim_setup: str | os.PathLike[str] | None = None
    bsip: str | None = None
    plots_dir: str | os.PathLike[str] | None = None
    csv_path: str | os.PathLike[str] | None = None
    force: bool = False
    ramp_s: float | None = None
    grf_weight_per_bw: float | None = None
    dense_velocity_weight_s: float | None = None
    consistent_start: bool = True

    def __post_init__(self) -> None:
        for name in ("stride", "trunk_pd", "force", "consistent_start"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"{name} must be True or False, got {getattr(self, name)!r}")
        object.__setattr__(self, "dt_s", positive_float("dt_s", self.dt_s, "s"))
        one_of("integrator", self.integrator, INTEGRATORS)
        if self.jacobian is not None:
            one_of("jacobian", self.jacobian, JACOBIANS)
        for name, unit in (
            ("ramp_s", "s"),
            ("grf_weight_per_bw", "rad/BW"),
            ("dense_velocity_weight_s", "s"),
        ):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, nonnegative_float(name, getattr(self, name), unit))
        if self.contact is not None:
            one_of("contact", self.contact, CONTACTS)
        if self.bsip is not None:
            one_of("bsip", self.bsip, BSIPS)
        for name in ("n_levels", "n_starts", "max_iterations", "n_workers"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, positive_int(name, getattr(self, name)))
        if self.opensim_setup is not None and self.stride:
            raise InputError(
                "--stride fits Winter's whole stride; with --opensim-setup the model is the"
                " trial's single support of the right leg"
            )
        if self.opensim_setup is None and self.bsip is not None:
            raise InputError("--bsip applies to a trial: give --opensim-setup SETUP.xml with it")


@dataclass(frozen=True, eq=False)
class SimulationRun:
    """What the simulate stage computes.

    Attributes:
        document: What ``humanbody simulate --json`` prints: ``"params"`` (settings, contact,
            fitted parameters, and ``"trial"`` for a trial), ``"metrics"`` and ``"plots"``
            (the figures written).
        result: The fit.
        body: The planar model.
        trajectory: The reference motion.
        config: The configuration fitted.
        contact_body: Both feet with their sole points where the contact acts (for drawing
            the replay and the CSV's reactions).
        trial: The trial fitted, or ``None`` for Winter's stride.
        window: The trial's single support, or ``None`` for Winter's stride.
    """

    document: dict
    result: UnderactuatedResult
    body: BodyModel
    trajectory: Trajectory
    config: UnderactuatedConfig
    contact_body: BodyModel
    trial: Trial | None = None
    window: TrialWindow | None = None


def _check_outputs(options: SimulateOptions) -> Path | None:
    """Refuse, before a fit of tens of seconds, outputs that cannot be written; the plots
    folder."""
    if options.csv_path is not None:
        target, shown = Path(options.csv_path), os.fspath(options.csv_path)
        if target.exists() and not options.force:
            raise InputError(f"--csv {shown!r} exists; pass --force to replace it")
        if not target.parent.is_dir():
            raise InputError(f"--csv {shown!r}: the folder does not exist")
    if options.plots_dir is None:
        return None
    plots = Path(options.plots_dir)
    if plots.exists() and not plots.is_dir():
        raise InputError(f"--plots {str(plots)!r} exists and is not a folder")
    probe = plots if plots.is_dir() else plots.parent
    try:
        handle, name = tempfile.mkstemp(prefix=".humanbody-probe-", dir=probe)
    except OSError as error:
        raise InputError(f"--plots {str(plots)!r} cannot take files: {error.strerror}") from None
    os.close(handle)
    os.unlink(name)
    return plots


def _config(options: SimulateOptions) -> UnderactuatedConfig:
    """The configuration of the command: single support or the stride, the levels, the PD."""
    if options.stride:
        ramp = {} if options.ramp_s is None else {"ramp_s": options.ramp_s}
        config = UnderactuatedConfig.stride(
            n_levels=options.n_levels or 16,
            trunk_pd=TrunkPD(role="stance") if options.trunk_pd else None,
            **ramp,
        )
        if not options.trunk_pd:
            config = UnderactuatedConfig(
                joints=config.joints,
                trunk_pd=None,
                start_pct=0.0,
                end_pct=100.0,
                ramp_s=config.ramp_s,
            )
        return config
    changes = {}
    if options.ramp_s is not None:
        changes["ramp_s"] = options.ramp_s
    if options.n_levels is not None:
        changes["joints"] = {
            role: StepActuated(n_levels=options.n_levels)
            if isinstance(spec, StepActuated)
            else spec
            for role, spec in UnderactuatedConfig().joints.items()
        }
    return (
        UnderactuatedConfig(**changes) if options.trunk_pd else UnderactuatedConfig.pure(**changes)
    )


def _contact(body, trajectory, trial, config, source):
    """The contact constants and sole offsets; ``trial`` is the walk (Winter's stride for
    ``None``, whose tuning reads his tables)."""
    # The stride: slipping anchors (μ), since a swing foot that grazes the ground must not be
    # held by it; the ground where the left foot carries its load at 0 %.
    friction = STRIDE_FRICTION if config.is_stride else None
    if source == "nominal":
        side, at = ("left", 0.0) if config.is_stride else (config.stance_side, config.start_pct)
        contact = nominal_contact(
            body,
            trajectory,
            stance_side=side,
            at_pct=at,
            trial=trial,
            friction_coefficient=friction,
        )
        return contact, None
    if trial is not None:
        from .trial import tune_trial_contact

        tuned = tune_trial_contact(trial, body=body, friction=False).fit
    else:
        from ..compare import winter_reference
        from ..io.winter_tables import load_winter
        from ..tuning.fit import ContactFitOptions, fit_contact

        reference = winter_reference(load_winter(), trajectory)
        tuned = fit_contact(
            body,
            trajectory,
            reference,
            ContactFitOptions(friction=False),
            left_foot="shifted_right",
        )
    p = tuned.params
    contact = ContactParams(
        p.K_x_N_per_m,
        p.K_y_N_per_m,
        p.D_x_Ns_per_m,
        p.D_y_Ns_per_m,
        p.ground_height_m,
        friction_coefficient=friction,
    )
    return contact, tuned.sole_offsets_m


def _weights(options: SimulateOptions, config: UnderactuatedConfig) -> ResidualWeights:
    """The fit's residual weights: its defaults for the configuration, with the reaction's
    and the dense velocities' weights given in the options."""
    given = {
        name: getattr(options, name)
        for name in ("grf_weight_per_bw", "dense_velocity_weight_s")
        if getattr(options, name) is not None
    }
    return dataclasses.replace(default_weights(config), **given)


def _finite_or_none(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _params_document(options, config, contact, source, offsets, result, window, bsip) -> dict:
    """The ``"params"`` of the document: the settings, the contact and the fitted values."""
    pd = config.trunk_pd
    params = {
        "model": "stride" if options.stride else "single_support",
        "start_pct": config.start_pct,
        "end_pct": config.end_pct,
        "stance_side": None if options.stride else config.stance_side,
        "passive_joints": [
            r
            for r, s in config.joints.items()
            if isinstance(s, PassiveElastic) or getattr(s, "spring", None) is not None
        ],
        "actuated_joints": [r for r, s in config.joints.items() if isinstance(s, StepActuated)],
        "trunk_pd": None
        if pd is None
        else {
            "role": pd.role,
            "stiffness_Nm_per_rad": pd.stiffness_Nm_per_rad,
            "damping_Nms_per_rad": pd.damping_Nms_per_rad,
        },
        "contact": {
            "source": source,
            # The simulation's law is linear: its exponent and reference depth are not shown.
            **{
                k: v
                for k, v in contact.to_dict().items()
                if k not in ("vertical_exponent", "reference_depth_m")
            },
            "contact_sides": list(config.contact_sides),
            "sole_offsets_m": None if offsets is None else [list(map(float, r)) for r in offsets],
        },
        "dt_s": options.dt_s,
        "ramp_s": config.ramp_s,
        "integrator": options.integrator,
        "n_starts": result.n_starts,
        "jacobian": result.jacobian,
        "iterations": result.n_iterations,
        "rollouts": result.n_evaluations,
        "cost": result.cost,
        **result.params.as_dict(),
    }
    if window is not None:
        trial = window.trial
        params["trial"] = {
            "name": trial.name,
            "source": trial.source,
            "bsip": bsip,
            "window_s": [window.window_s[0], window.window_s[1]],
            "window": "left toe-off to left heel strike (the right leg's single support)",
            "cycle_start_s": window.cycle_start_s,
            "cycle_duration_s": window.cycle_duration_s,
            "cycle": window.cycle_source,
            "reference_moments": trial.reference_name or None,
        }
    return params


def _write_plots(options, plots, result, body, trajectory, trial) -> list[str]:
    """Figures 5 and 6 into the plots folder; the paths written."""
    from ..plots import plot_underactuated_angles, plot_underactuated_torques

    plots.mkdir(parents=True, exist_ok=True)
    stem = "stride" if options.stride else "single_support"
    stem += "" if options.trunk_pd else "_pure"
    if trial is not None:
        stem = f"{trial.name}_{stem}"
    angles = plot_underactuated_angles(result, body, trajectory, plots / f"{stem}_fig5.png", trial)
    torques = plot_underactuated_torques(
        result, body, trajectory, plots / f"{stem}_fig6.png", trial
    )
    return [str(angles), str(torques)]


def run_simulation(
    options: SimulateOptions, progress: Callable[[int, int], None] | None = None
) -> SimulationRun:
    """Fit and simulate as ``humanbody simulate`` does, without printing.

    Args:
        options: The command's options.
        progress: Passed to the fit (``FitOptions.progress``).

    Returns:
        The document and the objects behind it.

    Raises:
        InputError: An output that cannot be written, or a bad value.
        DataError: A trial without a right single support.
        FitError: Every start of the fit diverged.
    """
    if not isinstance(options, SimulateOptions):
        raise InputError(f"options must be SimulateOptions, got {type(options).__name__}")
    started = time.perf_counter()
    plots = _check_outputs(options)
    config = _config(options)
    window = trial = None
    bsip = None
    if options.opensim_setup is not None:
        from ..io.opensim_trial import load_opensim_trial

        bsip = options.bsip or "dumas2007"
        loaded = load_opensim_trial(options.opensim_setup, bsip=bsip)
        body = load_model(loaded.subject)
        # A trial without a right single support stops here (DataError, one line).
        window = trial_single_support(loaded, config, side="right")
        trial, config, trajectory = window.trial, window.config, window.trial.trajectory
    else:
        from ..io.winter import winter_stride_trajectory
        from ..io.winter_tables import load_winter
        from ..model.subjects import winter_subject

        # Winter's stride: trial None, the underactuated model loads it.
        body = load_model(winter_subject())
        trajectory = winter_stride_trajectory(body, load_winter())
    source = options.contact or ("fitted" if trial is None else "nominal")
    contact, offsets = _contact(body, trajectory, trial, config, source)
    weights = _weights(options, config)
    fit_options = FitOptions(
        weights=weights,
        consistent_start=options.consistent_start,
        dt_s=options.dt_s,
        integrator=options.integrator,
        jacobian=options.jacobian,
        n_starts=options.n_starts or (1 if options.stride else 3),
        max_iterations=options.max_iterations or (10 if options.stride else 50),
        n_workers=options.n_workers,
        progress=progress,
    )
    result = fit_underactuated(
        body,
        trajectory,
        config,
        contact=contact,
        sole_offsets_m=offsets,
        trial=trial,
        options=fit_options,
    )
    written = (
        [] if plots is None else _write_plots(options, plots, result, body, trajectory, trial)
    )
    params = _params_document(options, config, contact, source, offsets, result, window, bsip)
    params["objective"] = {
        **dataclasses.asdict(weights),
        "consistent_start": options.consistent_start,
    }
    metrics = {k: _finite_or_none(v) for k, v in result.metrics.items()}
    metrics["upright_min_height_m"] = UPRIGHT_PELVIS_HEIGHT_M
    metrics["fit_wall_s"] = result.wall_time_s
    metrics["command_wall_s"] = time.perf_counter() - started
    run = SimulationRun(
        document={"params": params, "metrics": metrics, "plots": written},
        result=result,
        body=body,
        trajectory=trajectory,
        config=config,
        # Both feet, their sole points where the contact acts (for drawing the replay).
        contact_body=build_contact_body(body, ("right", "left"), offsets),
        trial=trial,
        window=window,
    )
    if options.csv_path is not None:
        from ..io.tables import write_simulation_csv

        write_simulation_csv(options.csv_path, result.simulation, run.contact_body, overwrite=True)
    return run
