"""``humanbody urdf``: write the URDF of a subject (sex, mass, stature, or Winter's).

Builds the [`Subject`][humanbody.model.anthropometry.Subject], writes it with
[`write_urdf`][humanbody.model.urdf.write_urdf] (and its sphere mesh) and prints the
model's mass and segments. A subject's error names the options that gave the values.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..exceptions import InputError

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``humanbody urdf``."""
    parser.add_argument("--sex", choices=("female", "male"), default="female", help="sex")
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
        help="lump head, trunk and arms onto the pelvis, or leave them out",
    )
    parser.add_argument(
        "--name",
        default=None,
        help="robot name in the URDF (default: from the sex, mass and stature, e.g."
        " female_56p7kg_1p56m)",
    )
    parser.add_argument(
        "--implausible",
        action="store_true",
        help="accept a body outside the plausible ranges (10-300 kg, BMI 12-60 kg/m²)",
    )
    parser.add_argument("--out", default="humanbody.urdf", help="output file (.urdf)")
    parser.add_argument(
        "--force", action="store_true", help="replace an existing file (and its mesh)"
    )


def _with_flags(message: str, args: argparse.Namespace) -> str:
    """A subject's error with the options that gave the values named in front, and the
    override named as the option it is."""
    flags = [
        f"{flag} {value:g}"
        for flag, key, value in (
            ("--mass-kg", "body_mass_kg", args.mass_kg),
            ("--height-m", "height_m", args.height_m),
        )
        if key in message
    ]
    message = message.replace("pass check_plausible=False", "pass --implausible")
    return f"{', '.join(flags)}: {message}" if flags else message


def run(args: argparse.Namespace) -> int:
    """Run ``humanbody urdf``; returns the exit code."""
    from ..model.anthropometry import Subject, compute_body_segments
    from ..model.load import load_model
    from ..model.subjects import winter_subject
    from ..model.urdf import write_urdf

    out = Path(args.out)
    if out.exists() and not out.is_dir() and not args.force:
        raise InputError(f"--out {args.out!r} exists; pass --force to replace it")
    if args.winter:
        subject = winter_subject()
    else:
        try:
            subject = Subject(
                sex=args.sex,
                body_mass_kg=args.mass_kg,
                height_m=args.height_m,
                name=args.name
                or f"{args.sex}_{args.mass_kg:g}kg_{args.height_m:g}m".replace(".", "p"),
                check_plausible=not args.implausible,
            )
        except InputError as error:
            raise InputError(_with_flags(str(error), args)) from None
    path = write_urdf(args.out, subject, upper_body=args.upper_body, overwrite=args.force)
    body = load_model(path)
    segments = compute_body_segments(subject, upper_body=args.upper_body)
    print(f"wrote {path} ({subject.sex}, {subject.body_mass_kg:g} kg, {subject.height_m:g} m)")
    print(f"  model mass {body.body_mass_kg:.3f} kg, {body.model.nq} q, {body.model.nv} v")
    for seg in [segments.pelvis, *segments.segments.values()]:
        print(f"  {seg.name:<12} {seg.mass_kg:7.3f} kg  length {seg.length_m:6.3f} m")
    return 0
