"""``humanbody simulate``: fit and simulate the underactuated model of single support.

Fits the paper's underactuated model ([`fit`][humanbody.underactuated.fit]) to
Winter's walk
and prints the metrics. ``--json`` prints one JSON object with ``"params"`` (the fitted
parameters and the settings) and ``"metrics"`` (per joint ``<joint>_angle_rmse_deg``,
``<joint>_angle_r``, ``<joint>_velocity_rmse_rad_s`` and more; ``upright``, ``steps``,
``wall_s``). ``--stride`` fits the whole stride instead (joints named ``right_``/``left_``).

``--opensim-setup SETUP.xml`` fits the same single-support model to an OpenSim trial
instead
([`load_opensim_trial`][humanbody.io.opensim_trial.load_opensim_trial]):
over the trial's own
single support of the right leg (left toe-off → left heel strike,
[`trial_single_support`][humanbody.underactuated.fit.trial_single_support]),
from the trial's state at the
left toe-off, against the trial's angles, velocities and reference moments, with the same
metric keys; ``"params"`` then also holds ``"trial"`` (its name, the window, the cycle).
The contact of a trial is the nominal one by default (``--contact nominal``: K, D per
point, the ground where the right foot carries the trial's measured load at the window's
start); ``--contact fitted`` tunes it on the trial first
([`tune_trial_contact`][humanbody.pipeline.trial.tune_trial_contact]).

Exit codes: 0 success, 1 an error reported in one line (bad value, diverged fit), 2 bad
usage (argparse).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..exceptions import InputError
from .args import bounded_float, bounded_int

__all__ = ["SimulationRun", "add_arguments", "compute_simulation", "main", "run"]

_CONTACTS = ("nominal", "fitted")
_BSIP_CHOICES = ("dumas2007", "winter1990", "model")
#: Friction coefficient of the stride's contact (a common value for shoes on a floor).
STRIDE_FRICTION = 0.8


#: [`INTEGRATORS`][humanbody.dynamics.forward.INTEGRATORS], repeated so that
#: building the parser imports no dynamics (a test keeps the two equal).
INTEGRATORS = ("semi-implicit-euler", "rk4")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``humanbody simulate`` to a parser."""
    parser.description = (
        "Fit the underactuated model (stance knee and ankle passive, the other joints step"
        " torques, a trunk PD on the stance hip) to Winter's single support (12-50 % of the"
        " cycle), or with --opensim-setup to a trial's own right single support, by"
        " least-squares shooting, and compare it with the reference angles, angular"
        " velocities and moments."
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--opensim-setup",
        metavar="SETUP.xml",
        default=None,
        help="an OpenSim InverseDynamicsTool setup: fit the trial's single support of the"
        " right leg (left toe-off to left heel strike) instead of Winter's",
    )
    parser.add_argument(
        "--bsip",
        choices=_BSIP_CHOICES,
        default=None,
        help="with --opensim-setup: the body's segment inertials (Dumas 2007 or Winter 1990"
        " scaled to the subject, or the .osim model's own)",
    )
    parser.add_argument(
        "--no-pd",
        action="store_true",
        help="the paper's pure step-torque model (no trunk PD on the stance hip)",
    )
    parser.add_argument(
        "--stride",
        action="store_true",
        help="the whole stride (0-100 %%, both feet in contact, every joint step-actuated;"
        " beyond the paper)",
    )
    parser.add_argument(
        "--dt-s",
        type=bounded_float(
            1e-5,
            5e-3,
            "s",
            "semi-implicit Euler diverges above 2 ms on the tuned contact (docs/forward.md);"
            " below 1e-5 s a fit's thousands of rollouts take hours",
        ),
        default=5e-4,
        help="integration step [s] (default 5e-4)",
    )
    parser.add_argument(
        "--integrator", choices=INTEGRATORS, default="semi-implicit-euler", help="integrator"
    )
    parser.add_argument(
        "--contact",
        choices=_CONTACTS,
        default=None,
        help="nominal: K = 5e4 N/m, D = 100 N·s/m per point, ground where the stance foot"
        " carries the measured load at the start; fitted: the contact tuning's K, D"
        " and sole offsets, tuned on the same walk (default: fitted for Winter's stride,"
        " nominal for a trial)",
    )
    parser.add_argument(
        "--levels",
        type=bounded_int(1, 50, "one torque level per 1/levels of the window; 8 fit it"),
        default=None,
        help="step levels per joint",
    )
    parser.add_argument(
        "--starts",
        type=bounded_int(1, 20, "each start is a full least-squares fit, ~10 s"),
        default=None,
        help="starts of the fit (default 3; stride 1)",
    )
    parser.add_argument(
        "--max-iterations",
        type=bounded_int(1, 500, "single support converges within 50"),
        default=None,
        help="residual evaluations per start, at most (default 50, where single support"
        " converges; stride 10)",
    )
    parser.add_argument(
        "--workers",
        type=bounded_int(1, 64, "processes for the Jacobian's rollouts"),
        default=None,
        help="processes for the Jacobian (default 2)",
    )
    parser.add_argument(
        "--plots", metavar="DIR", default=None, help="write figures 5 and 6 (PNG) into DIR"
    )
    parser.add_argument(
        "--csv",
        metavar="PATH",
        default=None,
        help="write the simulated motion (root and joint angles, velocities, torques, each"
        " foot's ground reaction) as a per-sample table",
    )
    parser.add_argument("--force", action="store_true", help="overwrite an existing --csv file")


def _contact(args, body, trajectory, trial, config, contact_source):
    """The contact constants and sole offsets; ``trial`` is the walk (Winter's stride for
    ``None``, whose tuning reads his tables)."""
    from ..contact.law import ContactParams
    from ..underactuated.fit import nominal_contact

    # The stride: slipping anchors (μ), since a swing foot that grazes the ground must
    # not be held by it; the ground where the left foot carries its load at 0 %.
    friction = STRIDE_FRICTION if config.is_stride else None
    if contact_source == "nominal":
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
        try:
            from ..pipeline.trial import tune_trial_contact
        except ImportError as error:
            raise InputError(
                f"--contact fitted on a trial needs humanbody.pipeline.trial: {error}"
            ) from error
        tuned = tune_trial_contact(trial, body=body, friction=False).fit
    else:
        try:
            from ..compare import winter_reference
            from ..dynamics.tuning import ContactFitOptions, fit_contact
            from ..io.winter_tables import load_winter
        except ImportError as error:
            raise InputError(
                f"--contact fitted needs humanbody.dynamics.tuning: {error}"
            ) from error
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


def _finite_or_none(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


@dataclass(frozen=True)
class SimulationRun:
    """What ``humanbody simulate`` computes: the JSON document and the objects behind it
    (used by ``humanbody demo`` to replay the simulation)."""

    document: dict
    result: object
    body: object
    trajectory: object
    config: object
    contact_body: object


def _check_writable(folder: Path) -> None:
    """Refuse, before a fit of tens of seconds, a --plots folder that cannot take files."""
    import os
    import tempfile

    target = folder if folder.is_dir() else folder.parent
    try:
        handle, name = tempfile.mkstemp(prefix=".humanbody-probe-", dir=target)
    except OSError as error:
        raise InputError(f"--plots {str(folder)!r} cannot take files: {error.strerror}") from None
    os.close(handle)
    os.unlink(name)


def compute_simulation(args: argparse.Namespace, progress=None) -> SimulationRun:
    """Fit and simulate as ``humanbody simulate`` does, without printing; ``progress`` is
    passed to
    [`fit_underactuated`][humanbody.underactuated.fit.fit_underactuated]."""
    from ..model.load import load_model
    from ..underactuated.fit import (
        UPRIGHT_PELVIS_HEIGHT_M,
        PassiveElastic,
        StepActuated,
        UnderactuatedConfig,
        fit_underactuated,
        plot_angles,
        plot_torques,
    )

    started = time.perf_counter()
    plots = None
    if args.plots is not None:
        plots = Path(args.plots)
        if plots.exists() and not plots.is_dir():
            raise InputError(f"--plots {str(plots)!r} exists and is not a folder")
        _check_writable(plots)
    setup = getattr(args, "opensim_setup", None)
    if setup is not None and args.stride:
        raise InputError(
            "--stride fits Winter's whole stride; with --opensim-setup the model is the"
            " trial's single support of the right leg"
        )
    bsip = getattr(args, "bsip", None)
    if setup is None and bsip is not None:
        raise InputError("--bsip applies to a trial: give --opensim-setup SETUP.xml with it")
    window = trial = None
    if setup is not None:
        from ..io.opensim_trial import load_opensim_trial

        bsip = bsip or "dumas2007"
        loaded = load_opensim_trial(setup, bsip=bsip)
    else:
        from ..io.winter import winter_stride_trajectory
        from ..io.winter_tables import load_winter
        from ..model.subjects import winter_subject

        # Winter's stride: trial None, the underactuated module loads it.
        body = load_model(winter_subject())
        trajectory = winter_stride_trajectory(body, load_winter())
    if args.stride:
        from ..underactuated.fit import TrunkPD

        config = UnderactuatedConfig.stride(
            n_levels=args.levels or 16, trunk_pd=None if args.no_pd else TrunkPD(role="stance")
        )
        if args.no_pd:
            config = UnderactuatedConfig(
                joints=config.joints, trunk_pd=None, start_pct=0.0, end_pct=100.0
            )
    else:
        joints = None
        if args.levels is not None:
            joints = {
                role: StepActuated(n_levels=args.levels)
                if isinstance(spec, StepActuated)
                else spec
                for role, spec in UnderactuatedConfig().joints.items()
            }
        changes = {"joints": joints} if joints is not None else {}
        config = (
            UnderactuatedConfig.pure(**changes) if args.no_pd else UnderactuatedConfig(**changes)
        )
    if setup is not None:
        from ..underactuated.fit import trial_single_support

        body = load_model(loaded.subject)
        # A trial without a right single support stops here (DataError, one line).
        window = trial_single_support(loaded, config, side="right")
        trial, config = window.trial, window.config
        trajectory = trial.trajectory
    contact_source = args.contact or ("fitted" if trial is None else "nominal")
    contact, offsets = _contact(args, body, trajectory, trial, config, contact_source)
    result = fit_underactuated(
        body,
        trajectory,
        config,
        contact,
        sole_offsets_m=offsets,
        trial=trial,
        dt_s=args.dt_s,
        integrator=args.integrator,
        n_starts=args.starts if args.starts is not None else (1 if args.stride else 3),
        max_iterations=(
            args.max_iterations if args.max_iterations is not None else (10 if args.stride else 50)
        ),
        n_workers=args.workers,
        progress=progress,
    )
    written = []
    if plots is not None:
        plots.mkdir(parents=True, exist_ok=True)
        stem = "stride" if args.stride else "single_support"
        stem += "_pure" if args.no_pd else ""
        if trial is not None:
            stem = f"{trial.name}_{stem}"
        written.append(
            str(plot_angles(result, body, trajectory, plots / f"{stem}_fig5.png", trial))
        )
        written.append(
            str(plot_torques(result, body, trajectory, plots / f"{stem}_fig6.png", trial))
        )
    pd = config.trunk_pd
    params = {
        "model": "stride" if args.stride else "single_support",
        "start_pct": config.start_pct,
        "end_pct": config.end_pct,
        "stance_side": None if args.stride else config.stance_side,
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
            "source": contact_source,
            "K_x_N_per_m": contact.K_x_N_per_m,
            "K_y_N_per_m": contact.K_y_N_per_m,
            "D_x_Ns_per_m": contact.D_x_Ns_per_m,
            "D_y_Ns_per_m": contact.D_y_Ns_per_m,
            "ground_height_m": contact.ground_height_m,
            "friction_coefficient": contact.friction_coefficient,
            "contact_sides": list(config.contact_sides),
            "sole_offsets_m": None if offsets is None else [list(map(float, r)) for r in offsets],
        },
        "dt_s": args.dt_s,
        "integrator": args.integrator,
        "n_starts": result.n_starts,
        "iterations": result.n_iterations,
        "rollouts": result.n_evaluations,
        "cost": result.cost,
        **result.params.as_dict(),
    }
    if window is not None:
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
    metrics = {k: _finite_or_none(v) for k, v in result.metrics.items()}
    metrics["upright_min_height_m"] = UPRIGHT_PELVIS_HEIGHT_M
    metrics["fit_wall_s"] = result.wall_time_s
    metrics["command_wall_s"] = time.perf_counter() - started
    from ..underactuated.fit import build_contact_body

    return SimulationRun(
        document={"params": params, "metrics": metrics, "plots": written},
        result=result,
        body=body,
        trajectory=trajectory,
        config=config,
        # Both feet, their sole points where the contact acts (for drawing the replay).
        contact_body=build_contact_body(body, ("right", "left"), offsets),
    )


def run(args: argparse.Namespace) -> int:
    """Run ``humanbody simulate`` with parsed arguments; returns the exit code."""
    from ..underactuated.fit import UPRIGHT_PELVIS_HEIGHT_M

    csv_path = getattr(args, "csv", None)
    if csv_path is not None:
        target = Path(csv_path)
        if target.exists() and not args.force:
            raise InputError(f"--csv {csv_path!r} exists; pass --force to replace it")
        if not target.parent.is_dir():
            raise InputError(f"--csv {csv_path!r}: the folder does not exist")
    computed = compute_simulation(args)
    if csv_path is not None:
        from ..io.tables import write_simulation_csv

        write_simulation_csv(
            csv_path, computed.result.simulation, computed.contact_body, overwrite=True
        )
    if args.json:
        print(json.dumps(computed.document))
        return 0
    result, config = computed.result, computed.config
    metrics, written = computed.document["metrics"], computed.document["plots"]
    title = "whole stride" if args.stride else "single support 12-50 %"
    trial = computed.document["params"].get("trial")
    if trial is not None:
        start, end = trial["window_s"]
        title = (
            f"trial {trial['name']}, right single support {start:.3f}-{end:.3f} s"
            f" ({config.start_pct:.1f}-{config.end_pct:.1f} % of the cycle)"
        )
    print(f"underactuated model, {title}, {'pure step torques' if args.no_pd else 'trunk PD'}")
    print(
        f"  fit: {result.n_starts} starts, {result.n_iterations} iterations,"
        f" {result.n_evaluations} rollouts, {result.wall_time_s:.1f} s"
    )
    print(f"  {'joint':<13}{'angle RMSE [°]':>15}{'r':>8}{'velocity RMSE [rad/s]':>23}")
    for role in config.roles:
        print(
            f"  {role:<13}{metrics[f'{role}_angle_rmse_deg']:>15.2f}"
            f"{metrics[f'{role}_angle_r'] or float('nan'):>8.3f}"
            f"{metrics[f'{role}_velocity_rmse_rad_s']:>23.2f}"
        )
    print(
        f"  trunk angle RMSE {metrics['trunk_angle_rmse_deg']:.2f}°, upright"
        f" {metrics['upright']} (pelvis ≥ {metrics['pelvis_min_height_m']:.3f} m above the"
        f" ground; threshold {UPRIGHT_PELVIS_HEIGHT_M} m)"
    )
    print(f"  simulation: {metrics['steps']} steps in {metrics['wall_s'] * 1e3:.1f} ms")
    for path in written:
        print(f"  wrote {path}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``humanbody simulate`` as a stand-alone program (through the
    ``humanbody`` command, so errors and exit codes are its own)."""
    from .main import main as humanbody_main

    return humanbody_main(["simulate", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
