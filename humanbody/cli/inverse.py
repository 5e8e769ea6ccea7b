"""The ``humanbody inverse`` and ``humanbody tune`` sub-commands.

``humanbody tune`` fits the soft contact to Winter's stride
([`fit_contact`][humanbody.dynamics.tuning.fit_contact]) and prints the constants and the metrics;
``humanbody inverse`` runs the inverse dynamics with that contact (tuned on the spot, or
read from a ``tune --json`` file with ``--params``) and also with Winter's measured ground
reaction, and can write the per-frame series (``--csv``) and the figures (``--plots``).

For ``cli.py``: `add_inverse_arguments` / `run_inverse` and
`add_tune_arguments` / `run_tune` fill and run an ``argparse`` sub-parser;
`main` runs either on its own. Exit codes: 0 success, 1 an error reported on one
line (bad value, unreadable file, failed fit), 2 bad usage. Output is deterministic: the
same command prints the same bytes (numbers are rounded to 6 significant digits; the wall
time appears only with ``--timing``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..exceptions import InputError
from ..io.tables import INVERSE_CSV_COLUMNS, write_inverse_csv
from .args import bounded_int

# Building the parser imports nothing heavy (``humanbody --help`` stays fast): the numerical
# modules are imported inside the functions that run a command.

__all__ = [
    "CSV_COLUMNS",
    "add_inverse_arguments",
    "add_tune_arguments",
    "main",
    "run_inverse",
    "run_tune",
]

#: Header of ``humanbody inverse --csv``
#: ([`INVERSE_CSV_COLUMNS`][humanbody.io.tables.INVERSE_CSV_COLUMNS]).
CSV_COLUMNS = INVERSE_CSV_COLUMNS
_SIGNIFICANT = 6
#: A fitted sole point stays within the fit's search region, a few cm around the sole;
#: 15 cm is more than half a foot.
_MAX_SOLE_OFFSET_M = 0.15
# humanbody.dynamics.tuning.DEFAULT_MOMENT_WEIGHT, repeated for the help so that building the
# parser does not import the fit (tests/test_cli_first_use.py checks that the two agree).
_DEFAULT_MOMENT_WEIGHT = 0.0


def _round(value: object) -> object:
    """Numbers to 6 significant digits (stable bytes), NaN/inf to None (valid JSON)."""
    if isinstance(value, Mapping):
        return {k: _round(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_round(v) for v in value]
    if isinstance(value, bool | int | str) or value is None:
        return value
    number = float(value)  # type: ignore[arg-type]
    if not math.isfinite(number):
        return None
    return float(f"{number:.{_SIGNIFICANT}g}")


def _weight(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be between 0 and 1, got {text}")
    return value


def _weights(text: str) -> list[float]:
    parts = [p for p in text.split(",") if p.strip()]
    if len(parts) < 2:
        raise argparse.ArgumentTypeError("give at least two comma-separated weights")
    return [_weight(p) for p in parts]


def _exponent(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not 0.0 < value <= 3.0:
        raise argparse.ArgumentTypeError(f"must be in (0, 3], got {text}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--opensim-setup",
        metavar="SETUP.xml",
        default=None,
        help="an OpenSim InverseDynamicsTool setup: run on that trial (its model, coordinates"
        " and external loads) instead of Winter's stride",
    )
    parser.add_argument(
        "--bsip",
        choices=("dumas2007", "winter1990", "model"),
        default="dumas2007",
        help="leg segment parameters of the model (default: Dumas 2007 scaled to the"
        " subject; 'model': the .osim model's own, with --opensim-setup only)",
    )
    parser.add_argument(
        "--moment-weight",
        type=_weight,
        default=None,
        metavar="W",
        help="weight in [0, 1] of the joint moments against the ground reactions in the"
        f" tuning (default {_DEFAULT_MOMENT_WEIGHT:g}: the ground reactions alone)",
    )
    parser.add_argument(
        "--no-friction",
        action="store_true",
        help="the paper's pure anchored spring (no slipping anchor)",
    )
    parser.add_argument(
        "--vertical-exponent",
        type=_exponent,
        default=None,
        metavar="N",
        help="exponent in (0, 3] of a power-law vertical spring K_y·δ₀·(δ/δ₀)^N, δ₀ = 1 cm"
        " (default 1: the paper's linear law; 0.6 fits Winter's vertical reaction better,"
        " see docs/inverse.md)",
    )
    parser.add_argument(
        "--left-foot",
        choices=("shifted_right", "model"),
        default="shifted_right",
        help="left foot contact on the right foot's motion half a stride later (default)"
        " or on the model's own left foot (see docs/inverse.md)",
    )
    parser.add_argument("--plots", metavar="DIR", default=None, help="write PNG figures here")
    parser.add_argument(
        "--timing", action="store_true", help="also report the wall time (not reproducible)"
    )


def add_inverse_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``humanbody inverse``."""
    parser.description = (
        "Inverse dynamics of Winter's (1990) stride with the soft ground contact (tuned"
        " first, or read with --params) and with his measured ground reaction; or, with"
        " --opensim-setup, of your own OpenSim trial with its measured reactions."
    )
    _add_common(parser)
    parser.add_argument(
        "--params",
        metavar="PATH",
        default=None,
        help="JSON file from 'humanbody tune --json': use its contact instead of tuning",
    )
    parser.add_argument("--csv", metavar="PATH", default=None, help="write the per-frame series")
    parser.add_argument(
        "--sto",
        metavar="PATH",
        default=None,
        help="with --opensim-setup: write the joint moments as an OpenSim storage file"
        " (OpenSim's column names and signs)",
    )
    parser.add_argument(
        "--force", action="store_true", help="overwrite existing --csv/--sto files"
    )
    parser.add_argument(
        "--run-opensim",
        action="store_true",
        help="with --opensim-setup: run OpenSim's InverseDynamicsTool on the same setup now and"
        " compare with its moments (default: the setup's stored output, if any)",
    )


def add_tune_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``humanbody tune``."""
    parser.description = (
        "Tune the soft contact (K, D, sole offsets, friction) so that the model's ground"
        " reactions (and, weighted, joint moments) match Winter's (1990) stride, or"
        " an OpenSim trial's (--opensim-setup)."
    )
    _add_common(parser)
    parser.add_argument(
        "--y-offsets-only", action="store_true", help="fit the sole depths only (no x offsets)"
    )
    parser.add_argument(
        "--starts",
        type=bounded_int(1, 50, "each start is a full geometry search, ~0.2 s"),
        default=3,
        help="starts of the search (default 3)",
    )
    parser.add_argument(
        "--seed",
        type=bounded_int(0, 2**32 - 1, "numpy's seeds are non-negative"),
        default=0,
        help="seed of the random starts (default 0)",
    )
    parser.add_argument(
        "--tradeoff",
        type=_weights,
        default=None,
        metavar="W1,W2,...",
        help="also fit each moment weight and report (and plot) the trade-off",
    )


def _setup(args: argparse.Namespace):
    from ..compare import winter_reference
    from ..io.winter import winter_stride_trajectory
    from ..io.winter_tables import load_winter
    from ..model.load import load_model
    from ..model.subjects import winter_subject

    gait = load_winter()
    body = load_model(winter_subject(bsip=args.bsip))
    trajectory = winter_stride_trajectory(body, gait)
    return gait, body, trajectory, winter_reference(gait, trajectory)


def _fit_options(args: argparse.Namespace) -> dict:
    from ..dynamics.tuning import DEFAULT_MOMENT_WEIGHT

    options = {
        "moment_weight": DEFAULT_MOMENT_WEIGHT
        if args.moment_weight is None
        else args.moment_weight,
        "friction": not args.no_friction,
        "left_foot": args.left_foot,
        "vertical_exponent": 1.0 if args.vertical_exponent is None else args.vertical_exponent,
    }
    for name, key in (
        ("y_offsets_only", "fit_x_offsets"),
        ("starts", "n_starts"),
        ("seed", "seed"),
    ):
        if hasattr(args, name):
            value = getattr(args, name)
            options[key] = (not value) if name == "y_offsets_only" else value
    return options


def _fit_summary(fit, timing: bool) -> dict:
    diagnostics = {
        "cost": fit.cost,
        "moment_weight": fit.moment_weight,
        "n_evaluations": fit.n_evaluations,
        "n_iterations": fit.n_iterations,
        "n_starts": fit.n_starts,
    }
    if timing:
        diagnostics["wall_time_s"] = fit.wall_time_s
    return diagnostics


def _read_params(path: str):
    """The contact and sole offsets of a ``tune --json`` file."""
    import numpy as np

    from ..contact.params import ContactParams
    from ..model.urdf import CONTACT_POINT_NAMES

    try:
        document = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as error:
        raise InputError(f"--params file {path!r} cannot be read: {error.strerror}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InputError(f"--params file {path!r} is not JSON: {error}") from None
    params = document.get("params") if isinstance(document, dict) else None
    if not isinstance(params, dict):
        raise InputError(f'--params file {path!r} has no "params" object')
    offset_keys = [f"{n}_offset_{a}_m" for n in CONTACT_POINT_NAMES for a in "xy"]
    contact = ContactParams.from_dict(
        params, source=f"--params file {path!r}", extra_keys=offset_keys
    )
    offsets = np.zeros((4, 2))
    for i, name in enumerate(CONTACT_POINT_NAMES):
        for j, axis in enumerate("xy"):
            key = f"{name}_offset_{axis}_m"
            value = params.get(key, 0.0)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(f"--params file {path!r}: {key} must be a number, got {value!r}")
            if not math.isfinite(value) or abs(value) > _MAX_SOLE_OFFSET_M:
                raise InputError(
                    f"--params file {path!r}: {key} = {value!r} m; a sole point moves at most"
                    f" {_MAX_SOLE_OFFSET_M:g} m from the sole (the foot is about 0.25 m long)"
                )
            offsets[i, j] = value
    return contact, offsets


def _params_of(contact, offsets) -> dict:
    """The ``"params"`` object: the constants and the sole offsets, units in the names."""
    from ..dynamics.tuning import sole_offset_params

    out: dict = contact.to_dict()
    out.update(sole_offset_params(offsets))
    return out


def _moment_metrics(metrics: Mapping[str, float]) -> dict:
    from ..compare import MOMENT_KEYS

    keys = (*MOMENT_KEYS, "root_residual_rms_N", "root_residual_rms_Nm")
    return {k: metrics[k] for k in keys}


def _table(sections: Sequence[tuple[str, Mapping[str, object]]]) -> str:
    lines = []
    for title, values in sections:
        lines.append(title)
        for key, value in values.items():
            if isinstance(value, float):
                text = f"{value:.6g}"
            elif isinstance(value, Mapping):
                text = ", ".join(f"{k} {v:.4g}" for k, v in value.items())
            else:
                text = str(value)
            lines.append(f"  {key:<34} {text}")
    return "\n".join(lines)


def _print(document: dict, as_json: bool, titles: Mapping[str, str]) -> None:
    document = _round(document)
    if as_json:
        print(json.dumps(document, indent=2))
        return
    sections = []
    for key, title in titles.items():
        value = document.get(key)
        if isinstance(value, dict):
            sections.append((title, value))
        elif isinstance(value, list):
            for entry in value:
                sections.append(
                    (f"{title}, moment weight {entry['moment_weight']}", entry["metrics"])
                )
    print(_table(sections))


def _plot_dir(path: str | None) -> Path | None:
    if path is None:
        return None
    folder = Path(path)
    if not folder.is_dir():
        raise InputError(f"--plots folder {path!r} does not exist")
    return folder


def _check_outputs(args: argparse.Namespace, options: Sequence[str]) -> None:
    """Refuse, before any work, an output file that exists (without ``--force``), is a
    folder, or whose folder does not exist: the message names the option."""
    for option in options:
        path = getattr(args, option.lstrip("-").replace("-", "_"))
        if path is None:
            continue
        target = Path(path)
        if target.is_dir():
            raise InputError(f"{option} {path!r} is a folder; give a file name")
        if target.exists() and not args.force:
            raise InputError(f"{option} {path!r} exists; pass --force to replace it")
        if not target.parent.is_dir():
            raise InputError(
                f"{option} {path!r}: the folder {str(target.parent)!r} does not exist"
            )


def _write_csv(path: str, result, overwrite: bool) -> None:
    """The per-frame table, atomically (a full disk or Ctrl-C leaves no partial file)."""
    write_inverse_csv(path, result, overwrite=overwrite)


def _load_trial(args: argparse.Namespace):
    from ..io.opensim_trial import load_opensim_trial

    return load_opensim_trial(args.opensim_setup, bsip=args.bsip)


def _trial_summary(trial) -> dict:
    return {
        "name": trial.name,
        "source": trial.source,
        "body_mass_kg": trial.body_mass_kg,
        "n_samples": trial.n_samples,
        "time_s": [float(trial.time_s[0]), float(trial.time_s[-1])],
        "events": {
            side: {
                "heel_strike_s": trial.events[side].heel_strike_s.tolist(),
                "toe_off_s": trial.events[side].toe_off_s.tolist(),
            }
            for side in ("right", "left")
        },
        "reference": trial.reference_name,
        "notes": {k: v for k, v in trial.notes.items() if isinstance(v, int | float)},
    }


def _run_trial_inverse(args: argparse.Namespace) -> int:
    from ..pipeline.trial import run_trial_inverse, write_moments_sto

    if args.params is not None:
        raise InputError(
            "--params applies to Winter's stride; --opensim-setup uses the"
            " trial's measured reactions"
        )
    _check_outputs(args, ("--csv", "--sto"))
    folder = _plot_dir(args.plots)
    trial = _load_trial(args)
    if args.run_opensim:
        from ..pipeline.trial import with_opensim_reference

        trial = with_opensim_reference(trial, args.opensim_setup)
    run = run_trial_inverse(trial)
    document = {
        "trial": _trial_summary(trial),
        "metrics_measured_grf": dict(run.metrics),
        "metrics_measured_grf_whole_trial": dict(run.metrics_whole_trial),
    }
    if args.timing:
        document["timing"] = {"inverse_dynamics_s": run.wall_time_s}
    if args.csv is not None:
        _write_csv(args.csv, run.result, overwrite=args.force)
    if args.sto is not None:
        write_moments_sto(args.sto, run.result, overwrite=args.force)
    if folder is not None:
        from ..plots import plot_trial_moments

        plot_trial_moments(run.result, trial, folder / "inverse_trial_moments.png")
    _print(
        document,
        args.json,
        {
            "metrics_measured_grf": f"measured GRF, each foot's stance ({args.bsip} BSIP)"
            f" vs {trial.reference_name or 'no reference'}",
            "metrics_measured_grf_whole_trial": "the same over the whole trial",
        },
    )
    return 0


def _run_trial_tune(args: argparse.Namespace) -> int:
    from ..pipeline.trial import predict_with_winter_contact, tune_trial_contact

    if args.tradeoff is not None:
        raise InputError("--tradeoff is for Winter's stride; not with --opensim-setup")
    trial = _load_trial(args)
    tuning = tune_trial_contact(trial, **_fit_options(args))
    fit = tuning.fit
    document = {
        "trial": _trial_summary(trial),
        "params": _params_of(fit.params, fit.sole_offsets_m),
        "metrics": dict(tuning.metrics),
        "diagnostics": _fit_summary(fit, args.timing),
        "cross_trial_winter_contact": predict_with_winter_contact(trial),
    }
    cross = document["cross_trial_winter_contact"]
    _print(
        document if args.json else {**document, **cross},
        args.json,
        {
            "params": "tuned contact",
            "metrics": "metrics (each foot's stance)",
            "diagnostics": "fit",
            "with_winter_sole_offsets": "Winter's tuned contact scaled by body weight, his"
            " sole offsets",
            "with_trial_sole_at_floor": "Winter's tuned contact scaled by body weight, the"
            " trial's sole on its floor",
        },
    )
    return 0


def run_tune(args: argparse.Namespace) -> int:
    """Run ``humanbody tune``; returns the exit code."""
    from ..dynamics.tuning import ContactFitOptions, fit_contact, fit_tradeoff
    from ..plots import plot_ground_reactions, plot_tradeoff

    if args.bsip == "model" and args.opensim_setup is None:
        raise InputError("--bsip model needs --opensim-setup (the .osim model's inertials)")
    if args.opensim_setup is not None:
        return _run_trial_tune(args)
    folder = _plot_dir(args.plots)
    gait, body, trajectory, reference = _setup(args)
    options = _fit_options(args)
    left_foot = options.pop("left_foot")
    fit_options = ContactFitOptions(**options)
    fit = fit_contact(body, trajectory, reference, fit_options, left_foot=left_foot)
    document = {
        "params": _params_of(fit.params, fit.sole_offsets_m),
        "metrics": dict(fit.metrics),
        "diagnostics": _fit_summary(fit, args.timing),
    }
    fits = []
    if args.tradeoff is not None:
        fits = fit_tradeoff(
            body, trajectory, reference, args.tradeoff, fit_options, left_foot=left_foot
        )
        document["tradeoff"] = [
            {"moment_weight": f.moment_weight, "metrics": dict(f.metrics)} for f in fits
        ]
    if folder is not None:
        plot_ground_reactions(
            fit.result,
            reference,
            folder / "tune_grf.png",
            measured_phases=gait.measured_phases,
            title=f"Ground reactions, tuned contact (moment weight {fit.moment_weight:g})",
        )
        if fits:
            plot_tradeoff(
                [f.moment_weight for f in fits],
                [f.metrics for f in fits],
                folder / "tune_tradeoff.png",
                chosen=fit.moment_weight,
            )
    _print(
        document,
        args.json,
        {
            "params": "tuned contact",
            "metrics": "metrics (right stance)",
            "diagnostics": "fit",
            "tradeoff": "trade-off",
        },
    )
    return 0


def run_inverse(args: argparse.Namespace) -> int:
    """Run ``humanbody inverse``; returns the exit code."""
    from ..compare import compute_metrics
    from ..dynamics.inverse import inverse_dynamics
    from ..dynamics.tuning import ContactFitOptions, fit_contact
    from ..io.winter import load_winter_trial, winter_stride_trajectory
    from ..model.load import load_model
    from ..model.subjects import winter_subject
    from ..plots import plot_ground_reactions, plot_joint_torques

    if args.bsip == "model" and args.opensim_setup is None:
        raise InputError("--bsip model needs --opensim-setup (the .osim model's inertials)")
    if args.opensim_setup is not None:
        return _run_trial_inverse(args)
    if args.sto is not None:
        raise InputError("--sto applies with --opensim-setup (a trial's moments) only")
    _check_outputs(args, ("--csv",))
    folder = _plot_dir(args.plots)
    if args.params is not None:
        tuning_flags = {
            "--vertical-exponent": args.vertical_exponent is not None,
            "--moment-weight": args.moment_weight is not None,
            "--no-friction": args.no_friction,
        }
        given = [flag for flag, used in tuning_flags.items() if used]
        if given:
            raise InputError(
                f"{', '.join(given)} apply to the tuning; with --params the file's contact is"
                " used as it is (drop them, or drop --params to tune)"
            )
    gait, body, trajectory, reference = _setup(args)
    subject = winter_subject(bsip=args.bsip)
    if args.params is not None:
        contact, offsets = _read_params(args.params)
        fit = None
    else:
        options = _fit_options(args)
        left_foot = options.pop("left_foot")
        fit = fit_contact(
            body, trajectory, reference, ContactFitOptions(**options), left_foot=left_foot
        )
        contact, offsets = fit.params, fit.sole_offsets_m
    result = inverse_dynamics(
        body, trajectory, contact, sole_offsets_m=offsets, left_foot=args.left_foot
    )
    measured = inverse_dynamics(
        body, trajectory, measured_grf=load_winter_trial(body, gait, subject=subject)
    )
    document = {
        "params": _params_of(contact, offsets),
        "metrics": compute_metrics(result, reference),
        "metrics_measured_grf": _moment_metrics(compute_metrics(measured, reference)),
    }
    # Winter's own leg parameters with his measured reaction: the model check of A.5.
    other = "winter1990" if args.bsip == "dumas2007" else "dumas2007"
    other_subject = winter_subject(bsip=other)
    other_body = load_model(other_subject)
    other_run = inverse_dynamics(
        other_body,
        winter_stride_trajectory(other_body, gait),
        measured_grf=load_winter_trial(other_body, gait, subject=other_subject),
    )
    document[f"metrics_measured_grf_{other}_bsip"] = _moment_metrics(
        compute_metrics(other_run, reference)
    )
    if fit is not None:
        document["diagnostics"] = _fit_summary(fit, args.timing)
    if args.csv is not None:
        _write_csv(args.csv, result, overwrite=args.force)
    if folder is not None:
        plot_ground_reactions(
            result,
            reference,
            folder / "inverse_grf.png",
            measured_phases=gait.measured_phases,
        )
        plot_joint_torques(
            {"measured GRF at CoP": measured, "tuned contact": result},
            reference,
            folder / "inverse_torques.png",
            measured_phases=gait.measured_phases,
        )
    _print(
        document,
        args.json,
        {
            "params": "contact",
            "metrics": "tuned contact, metrics (right stance)",
            "metrics_measured_grf": f"Winter's measured GRF at his CoP ({args.bsip} BSIP)",
            f"metrics_measured_grf_{other}_bsip": f"Winter's measured GRF ({other} BSIP)",
            "diagnostics": "fit",
        },
    )
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``inverse`` or ``tune`` (first argument) on their own (through the
    ``humanbody`` command, so errors and exit codes are its own)."""
    from .main import main as humanbody_main

    return humanbody_main(list(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
