"""``humanbody simulate``: fit and simulate the underactuated model of single support.

A shell over [`run_simulation`][humanbody.pipeline.simulate.run_simulation]: parse the flags
into [`SimulateOptions`][humanbody.pipeline.simulate.SimulateOptions], run, print. ``--json``
prints one JSON object with ``"params"`` (the fitted parameters and the settings),
``"metrics"`` (per joint ``<joint>_angle_rmse_deg``, ``<joint>_angle_r``,
``<joint>_velocity_rmse_rad_s`` and more; ``upright``, ``steps``, ``wall_s``) and ``"plots"``.
``--stride`` fits the whole stride instead (joints named ``right_``/``left_``).
``--opensim-setup SETUP.xml`` fits the same model to an OpenSim trial's own right single
support; ``"params"`` then also holds ``"trial"`` (its name, the window, the cycle).

Exit codes: 0 success, 1 an error reported in one line (bad value, diverged fit), 2 bad usage
(argparse).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from .args import bounded_float, bounded_int

if TYPE_CHECKING:
    from ..pipeline.simulate import SimulateOptions

__all__ = ["add_arguments", "build_simulate_options", "main", "run"]

# The choices of humanbody.pipeline.simulate and humanbody.dynamics.forward, repeated so that
# building the parser imports no dynamics (tests keep them equal).
_CONTACTS = ("nominal", "fitted")
_BSIP_CHOICES = ("dumas2007", "winter1990", "model")
_JACOBIANS = ("exact", "finite-difference")
INTEGRATORS = ("semi-implicit-euler", "rk4")
"""The integrators of ``humanbody.dynamics.forward``, for the parser."""
DEFAULT_DT_S = 4e-4
"""``humanbody.underactuated.config.DEFAULT_DT_S``, for the parser."""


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
        default=DEFAULT_DT_S,
        help=f"integration step [s] (default {DEFAULT_DT_S:g}: 5e-4 chatters on the nominal"
        " contact's drop, docs/performance.md)",
    )
    parser.add_argument(
        "--integrator", choices=INTEGRATORS, default="semi-implicit-euler", help="integrator"
    )
    parser.add_argument(
        "--jacobian",
        choices=_JACOBIANS,
        default=None,
        help="the fit's Jacobian: exact (the rollout's forward sensitivity, one rollout) or"
        " finite-difference (one rollout per parameter) (default: exact)",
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
        "--ramp-ms",
        type=bounded_float(0.0, 500.0, "ms", "at most one level's interval"),
        default=None,
        help="join two step levels by a linear ramp of this duration, centred on the switch"
        " [ms] (default: 0, steps, for single support; the stride's default, see"
        " docs/forward.md)",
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
    _add_objective_arguments(parser)


def _add_objective_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of the fit's objective: the reaction's and dense velocities' weights, the
    consistent start."""
    parser.add_argument(
        "--grf-weight",
        type=float,
        default=None,
        metavar="W",
        help="weight of the ground reaction in the fit's objective [rad per body weight]"
        " (default 1.5 in single support, 0 on the stride; 0 with --dense-velocity-weight 0"
        " and --no-consistent-start: the angles alone, as the paper)",
    )
    parser.add_argument(
        "--dense-velocity-weight",
        type=float,
        default=None,
        metavar="S",
        help="weight of the joint velocities at every step [s] (default 0.1 in single"
        " support, 0 on the stride)",
    )
    parser.add_argument(
        "--no-consistent-start",
        action="store_true",
        help="start from the reference's state as it is (default: the stance foot loaded"
        " with the measured force and its ankle balanced)",
    )


def build_simulate_options(args: argparse.Namespace) -> SimulateOptions:
    """The [`SimulateOptions`][humanbody.pipeline.simulate.SimulateOptions] of parsed
    arguments."""
    from ..pipeline.simulate import SimulateOptions

    return SimulateOptions(
        stride=args.stride,
        trunk_pd=not args.no_pd,
        dt_s=args.dt_s,
        integrator=args.integrator,
        jacobian=args.jacobian,
        contact=args.contact,
        n_levels=args.levels,
        n_starts=args.starts,
        max_iterations=args.max_iterations,
        n_workers=args.workers,
        opensim_setup=args.opensim_setup,
        bsip=args.bsip,
        plots_dir=args.plots,
        csv_path=args.csv,
        force=args.force,
        ramp_s=None if args.ramp_ms is None else 1e-3 * args.ramp_ms,
        grf_weight_per_bw=args.grf_weight,
        dense_velocity_weight_s=args.dense_velocity_weight,
        consistent_start=not args.no_consistent_start,
    )


def run(args: argparse.Namespace) -> int:
    """Run ``humanbody simulate`` with parsed arguments; returns the exit code."""
    from ..pipeline.simulate import run_simulation

    computed = run_simulation(build_simulate_options(args))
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
        f" ground; threshold {metrics['upright_min_height_m']} m)"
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
