"""The ``humanbody`` command line.

Exit codes: 0 success, 1 an error reported to the user (bad value, missing file, failed
fit), 2 bad usage (argparse). A user's mistake prints one line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from .exceptions import HumanbodyError

__all__ = ["main"]

Command = Callable[[argparse.Namespace], int]


def _add_urdf(subparsers) -> None:
    parser = subparsers.add_parser(
        "urdf",
        help="write the URDF of a subject",
        description="Write the URDF of a subject built from the Dumas (2007) tables, with the "
        "unit-sphere mesh of its ellipsoids beside it (meshes/unit_sphere.obj).",
    )
    parser.add_argument("--sex", choices=("female", "male"), default="female")
    parser.add_argument("--mass-kg", type=float, default=56.7, help="body mass [kg]")
    parser.add_argument("--height-m", type=float, default=1.56, help="stature [m]")
    parser.add_argument(
        "--winter",
        action="store_true",
        help="Winter's (1990) subject with segment lengths from his markers "
        "(ignores --sex, --mass-kg, --height-m)",
    )
    parser.add_argument(
        "--upper-body",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="lump head, trunk and arms onto the pelvis (default) or leave them out",
    )
    parser.add_argument("--name", default=None, help="robot name in the URDF")
    parser.add_argument("--out", default="humanbody.urdf", help="output file (.urdf)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing file")
    parser.set_defaults(func=_run_urdf)


def _run_urdf(args: argparse.Namespace) -> int:
    from .anthropometry import Subject, compute_body_segments
    from .model import load_model
    from .subjects import winter_subject
    from .urdf import write_urdf

    if args.winter:
        subject = winter_subject()
    else:
        subject = Subject(
            sex=args.sex,
            body_mass_kg=args.mass_kg,
            height_m=args.height_m,
            name=args.name
            or f"{args.sex}_{args.mass_kg:g}kg_{args.height_m:g}m".replace(".", "p"),
        )
    path = write_urdf(args.out, subject, upper_body=args.upper_body, overwrite=args.force)
    body = load_model(path)
    segments = compute_body_segments(subject, upper_body=args.upper_body)
    print(f"wrote {path} ({subject.sex}, {subject.body_mass_kg:g} kg, {subject.height_m:g} m)")
    print(f"  model mass {body.body_mass_kg:.3f} kg, {body.model.nq} q, {body.model.nv} v")
    for seg in [segments.pelvis, *segments.segments.values()]:
        print(f"  {seg.name:<12} {seg.mass_kg:7.3f} kg  length {seg.length_m:6.3f} m")
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="humanbody",
        description="Human gait dynamics on Pinocchio: body model, contact, inverse and "
        "forward dynamics, replay; of Winter's (1990) walk, or of your own trial "
        "(--opensim-setup SETUP.xml on inverse, tune, simulate, replay and demo).",
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"humanbody {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    _add_urdf(subparsers)
    for name in _COMMANDS:
        _add_module_command(subparsers, name)
    return parser


#: Sub-commands that live in their own modules: name → (module, add, run, help).
_COMMANDS = {
    "inverse": (
        "cli_inverse",
        "add_inverse_arguments",
        "run_inverse",
        "inverse dynamics of Winter's stride or an OpenSim trial (measured and tuned contact)",
    ),
    "tune": (
        "cli_inverse",
        "add_tune_arguments",
        "run_tune",
        "tune the contact constants K and D against a trial's ground reactions",
    ),
    "simulate": (
        "cli_simulate",
        "add_arguments",
        "run",
        "forward simulation of the underactuated model (single support or stride)",
    ),
    "replay": (
        "cli_replay",
        "add_arguments",
        "run",
        "replay a motion in meshcat (live server or self-contained HTML)",
    ),
    "bench": (
        "cli_bench",
        "add_arguments",
        "run",
        "speed benchmark against MuJoCo, the C++ ABA limit and OpenSim's inverse dynamics",
    ),
    "demo": (
        "demo",
        "add_arguments",
        "run",
        "the main job: model, inverse dynamics, tuning, simulation, report",
    ),
}


def _add_module_command(subparsers, name: str) -> None:
    from importlib import import_module

    module_name, add_name, run_name, help_text = _COMMANDS[name]
    module = import_module(f"humanbody.{module_name}")
    parser = subparsers.add_parser(name, help=help_text, description=help_text)
    getattr(module, add_name)(parser)
    parser.set_defaults(func=getattr(module, run_name))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = _parser()
    args = parser.parse_args(argv)
    func: Command = args.func
    try:
        return int(func(args) or 0)
    except HumanbodyError as error:
        print(f"humanbody {args.command}: error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"humanbody {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
