"""The ``humanbody replay`` subcommand: show a walk in meshcat, live or as an HTML file.

Motions (``--motion``), both Winter's (1990) measured stride with its ground reactions as
arrows:

* ``winter``, the stride as recorded
  ([`load_winter_trial`][humanbody.io.winter.load_winter_trial] replayed by
  [`replay_from_trial`][humanbody.replay.sources.replay_from_trial]): the default for
  ``--subject winter``, the only body it fits;
* ``demo``, the stride carried over to the chosen body, its feet kept on the ground and the
  reactions scaled to its weight
  ([`replay_from_scaled_winter_stride`][humanbody.replay.sources.replay_from_scaled_winter_stride]):
  the default for the Dumas subjects.

With ``--opensim-setup SETUP.xml`` the replay is of that OpenSim inverse-dynamics trial
instead: the trial's own body (``--bsip``) and motion
([`load_opensim_trial`][humanbody.io.opensim_trial.load_opensim_trial]), each foot's
measured ground reaction drawn as an arrow from its centre of pressure where that foot is
loaded ([`replay_from_trial`][humanbody.replay.sources.replay_from_trial]). ``--subject``
and ``--motion`` do not apply then.

``--look human`` dresses the body in example-robot-data's human meshes, fitted to the
model's segments and to the subject's stature ([`skin`][humanbody.replay.skin]), instead of
the paper's equivalent ellipsoids (``--look ellipsoids``, the default), for every motion.

Examples::

    humanbody replay --serve                     # http://127.0.0.1:7000/static/, Ctrl-C stops
    humanbody replay --serve --port 7010 --speed 0.5
    humanbody replay --html walk.html [--force]  # one self-contained file, works offline
    humanbody replay --html demo.html --motion demo --subject dumas-male
    humanbody replay --opensim-setup subject01_Setup_InverseDynamics.xml --html trial.html
    humanbody replay --html human.html --look human

Errors of input or of the server print one line ``humanbody replay: error: …`` on stderr
and exit with status 1.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..exceptions import HumanbodyError, InputError

# Building the parser imports neither meshcat nor Pinocchio (``humanbody --help`` stays
# fast): the replay's modules are imported by the functions that run it.
if TYPE_CHECKING:
    from ..model.anthropometry import Subject
    from ..model.load import BodyModel
    from ..replay.trajectory import ReplayTrajectory

__all__ = [
    "MOTIONS",
    "SUBJECTS",
    "add_arguments",
    "main",
    "run",
    "subject_named",
]

#: Subjects selectable with ``--subject``.
SUBJECTS = ("winter", "dumas-female", "dumas-male")
#: Motions selectable with ``--motion``.
MOTIONS = ("winter", "demo")
# humanbody.replay.scene.LOOKS, repeated so that building the parser imports no meshcat (a
# test checks that the two agree).
_LOOKS = ("ellipsoids", "human")
# humanbody.io.opensim_trial.BSIP_CHOICES, repeated so that building the parser imports
# neither the trial loader nor opensim (a test checks that the two agree).
_BSIP_CHOICES = ("dumas2007", "winter1990", "model")


def subject_named(name: str) -> Subject:
    """The subject of a ``--subject`` choice:
    [`winter_subject`][humanbody.model.subjects.winter_subject] or
    [`dumas_mean_subject`][humanbody.model.subjects.dumas_mean_subject]."""
    from ..model.subjects import dumas_mean_subject, winter_subject

    if name == "winter":
        return winter_subject()
    if name in ("dumas-female", "dumas-male"):
        return dumas_mean_subject(name.split("-", 1)[1])
    raise InputError(f"subject must be one of {', '.join(SUBJECTS)}, got {name!r}")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``humanbody replay`` to a parser."""
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument(
        "--serve",
        action="store_true",
        help="serve a live replay in meshcat until Ctrl-C (prints the URL to open)",
    )
    mode.add_argument("--html", metavar="PATH", help="write a self-contained HTML replay to PATH")
    parser.add_argument("--force", action="store_true", help="with --html: replace PATH")
    parser.add_argument(
        "--subject", choices=SUBJECTS, default=None, help="body to draw (default winter)"
    )
    parser.add_argument(
        "--motion",
        choices=MOTIONS,
        default=None,
        help="winter: Winter's recorded stride with his measured ground reactions (default for"
        " --subject winter, the only body it fits); demo: the same stride carried over to the"
        " subject's body, feet on the ground, reactions scaled to its weight (default for the"
        " Dumas subjects)",
    )
    parser.add_argument(
        "--opensim-setup",
        metavar="SETUP.xml",
        default=None,
        help="replay this OpenSim InverseDynamicsTool setup's trial with its measured ground"
        " reactions (needs the opensim package: pip install 'humanbody[opensim]')",
    )
    parser.add_argument(
        "--bsip",
        choices=_BSIP_CHOICES,
        default=None,
        help="with --opensim-setup: body segment inertials, which set the drawn segments"
        " (default dumas2007; model: the .osim's own legs)",
    )
    parser.add_argument(
        "--host",
        default=None,
        help="with --serve: address to serve on (default 127.0.0.1, this machine only)",
    )
    parser.add_argument(
        "--port",
        type=int,
        default=None,
        help="with --serve: web port, 1-65535 (default: the first free from 7000)",
    )
    parser.add_argument(
        "--look",
        choices=_LOOKS,
        default="ellipsoids",
        help="ellipsoids: each segment's equivalent ellipsoid, as in the paper (default);"
        " human: example-robot-data's human meshes fitted to the segments",
    )
    parser.add_argument(
        "--speed", type=float, default=1.0, help="playback speed, 1 = real time (default)"
    )
    parser.add_argument(
        "--duration-s",
        type=float,
        default=None,
        metavar="S",
        help="with --serve: stop after S seconds (default: until Ctrl-C)",
    )


def _trial_motion(setup_path: str, bsip: str) -> tuple[BodyModel, ReplayTrajectory, float]:
    """The body and replay of an OpenSim setup's trial, and its subject's height [m]."""
    from ..io.opensim_trial import load_opensim_trial
    from ..model.load import load_model
    from ..replay.sources import replay_from_trial

    trial = load_opensim_trial(setup_path, bsip=bsip)
    body_model = load_model(trial.subject)
    return body_model, replay_from_trial(body_model, trial), float(trial.subject.height_m)


def _builtin_motion(args: argparse.Namespace) -> tuple[BodyModel, ReplayTrajectory, float]:
    """The body and motion of ``--subject`` and ``--motion``, and the subject's height [m]."""
    from ..model.load import load_model
    from ..replay.sources import replay_from_scaled_winter_stride

    subject = args.subject or "winter"
    motion = args.motion or ("winter" if subject == "winter" else "demo")
    if motion == "winter" and subject != "winter":
        raise InputError(
            f"--motion winter is Winter's recorded stride, which fits --subject winter"
            f" only (the feet of {subject} would miss the ground); use --motion demo"
        )
    person = subject_named(subject)
    body_model = load_model(person)
    if motion == "demo":
        return body_model, replay_from_scaled_winter_stride(body_model), float(person.height_m)
    from ..io.winter import load_winter_trial
    from ..replay.sources import replay_from_trial

    trial = load_winter_trial(body_model, subject=person)
    return body_model, replay_from_trial(body_model, trial), float(person.height_m)


def run(args: argparse.Namespace) -> int:
    """Run ``humanbody replay`` with parsed arguments; returns the exit status."""
    from ..replay.html import write_replay_html
    from ..replay.server import serve_replay

    try:
        if not args.serve:
            for option, value in (
                ("--host", args.host),
                ("--port", args.port),
                ("--duration-s", args.duration_s),
            ):
                if value is not None:
                    raise InputError(f"{option} applies to --serve only, not to --html")
        elif args.force:
            raise InputError("--force applies to --html only, not to --serve")
        if args.opensim_setup is not None:
            for option, value in (("--subject", args.subject), ("--motion", args.motion)):
                if value is not None:
                    raise InputError(
                        f"{option} does not apply with --opensim-setup: the trial brings its"
                        " own body and motion"
                    )
            body_model, trajectory, height_m = _trial_motion(
                args.opensim_setup, args.bsip or "dumas2007"
            )
        elif args.bsip is not None:
            raise InputError("--bsip applies with --opensim-setup only")
        else:
            body_model, trajectory, height_m = _builtin_motion(args)
        # The human look is drawn to the subject's height; the ellipsoids need none.
        look = {"look": "human", "stature_m": height_m} if args.look == "human" else {}
        if args.serve:
            result = serve_replay(
                body_model,
                trajectory,
                host="127.0.0.1" if args.host is None else args.host,
                port=args.port,
                speed=args.speed,
                duration_s=args.duration_s,
                **look,
            )
            print(f"humanbody replay: stopped ({result.stopped_by}) after {result.served_s:.1f} s")
            # The shell's convention for a program ended by a signal, as every command has.
            code = {"interrupt": 130, "terminate": 143}.get(result.stopped_by)
            if code is not None:
                return code
        else:
            path = write_replay_html(
                args.html,
                body_model,
                trajectory,
                overwrite=args.force,
                speed=args.speed,
                **look,
            )
            print(f"humanbody replay: wrote {path}")
    except HumanbodyError as error:
        message = " ".join(str(error).split())
        print(f"humanbody replay: error: {message}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        # Ctrl-C before serving began (while loading): nothing is left running.
        print("humanbody replay: interrupted", file=sys.stderr)
        return 130
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``humanbody replay`` as a stand-alone program (through the
    ``humanbody`` command, so errors and exit codes are its own)."""
    from .main import main as humanbody_main

    return humanbody_main(["replay", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
