"""``humanbody demo``: the main job, end to end, from nothing but the installed package.

It runs, in one process, what the other commands run, so that its outputs are theirs:

1. ``humanbody urdf --winter`` → ``winter.urdf`` (+ ``meshes/unit_sphere.obj``);
2. ``humanbody inverse --json --csv --plots`` (inverse dynamics with Winter's measured
   ground reaction and with the tuned contact) → ``inverse.json``, ``inverse.csv`` and the
   paper's figure 2 and the joint torques;
3. ``humanbody simulate --json --plots`` (the underactuated single support, fitted by
   shooting, tuned contact) → ``simulate.json`` and the paper's figures 5 and 6;
4. the replay of the simulated single support → ``replay.html`` (self-contained);
5. ``index.html``: a report of all the above, its numbers formatted from the JSON files.

The folder is built under a temporary name beside its target and renamed when complete
(`humanbody.io.staging.staged_folder`): Ctrl-C, SIGTERM or a full disk leaves no
partial folder, and the next run needs no ``--force``.

Only the wall-time entries of ``simulate.json`` (``wall_s``, ``fit_wall_s``,
``command_wall_s``) differ from one run to the next; everything else is byte-identical.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

from ..exceptions import InputError
from ..io.staging import staged_folder, write_text_atomic

__all__ = ["DEMO_FILES", "add_arguments", "run", "run_demo"]

#: Every file the demo writes, relative to its folder.
DEMO_FILES = (
    "winter.urdf",
    "meshes/unit_sphere.obj",
    "inverse.json",
    "inverse.csv",
    "simulate.json",
    "plots/inverse_grf.png",
    "plots/inverse_torques.png",
    "plots/single_support_fig5.png",
    "plots/single_support_fig6.png",
    "replay.html",
    "index.html",
)


class _Progress:
    """Step lines on a stream (stderr by default) and, on a terminal only, a progress bar
    (tqdm): in a log file only the step lines appear, no carriage-return updates."""

    def __init__(self, stream, n_steps: int) -> None:
        self.stream, self.n_steps, self.step = stream, n_steps, 0
        self.started = time.perf_counter()
        self._bars: list = []

    def begin(self, what: str) -> float:
        self.step += 1
        print(f"[{self.step}/{self.n_steps}] {what} …", file=self.stream, flush=True)
        return time.perf_counter()

    def end(self, since: float) -> None:
        self.close()
        print(f"      done in {time.perf_counter() - since:.1f} s", file=self.stream, flush=True)

    def bar(self, label: str) -> Callable[[int, int], None]:
        """A ``progress(done, total)`` callback drawing a bar (nothing off a terminal)."""
        from tqdm import tqdm

        bar = tqdm(
            total=1,
            desc=f"      {label}",
            file=self.stream,
            disable=None,  # off when the stream is not a terminal
            leave=True,
            dynamic_ncols=True,
            bar_format="{desc} {bar} {n_fmt}/{total_fmt}",
        )
        self._bars.append(bar)

        def show(done: int, total: int) -> None:
            if bar.disable:
                return
            if bar.total != total:
                bar.total = total
            bar.n = min(done, total)
            bar.refresh()

        return show

    def close(self) -> None:
        for bar in self._bars:
            bar.close()
        self._bars.clear()


def _write_json(path: Path, document: dict) -> None:
    write_text_atomic(path, json.dumps(document, indent=1) + "\n")


def _captured_json(run: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> dict:
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        run(args)
    return json.loads(buffer.getvalue())


def run_demo(out_dir: str | Path = "humanbody-demo", force: bool = False, stream=None) -> dict:
    """Run the whole pipeline into ``out_dir``; returns the combined JSON documents.

    The folder is built under a temporary name beside ``out_dir`` and renamed when
    complete (`humanbody.io.staging.staged_folder`): an interruption, a full disk or
    a failed step leaves no partial folder, and ``force`` replaces an old folder only once
    the new one is complete.

    Args:
        out_dir: Folder to write (created); must be empty or absent unless ``force``.
        force: Replace a non-empty folder (as a whole, once the new one is complete).
        stream: Where progress goes (default stderr).

    Raises:
        InputError: The folder is not empty (without ``force``) or cannot be written (the
            message names the path and the system's reason).
    """
    stream = stream or sys.stderr
    out = Path(out_dir)
    progress = _Progress(stream, 6)
    try:
        with staged_folder(out, force=force, what="the demo") as staging:
            inverse, simulate = _build(staging, progress)
            progress.begin(f"moving the demo into {out}/")
    finally:
        progress.close()
    total = time.perf_counter() - progress.started
    print(
        f"wrote {len(DEMO_FILES)} files into {out}/ in {total:.0f} s; open {out / 'index.html'}",
        file=stream,
    )
    return {"inverse": inverse, "simulate": simulate}


def _build(out: Path, progress: _Progress) -> tuple[dict, dict]:
    """Write every file of [`DEMO_FILES`][humanbody.pipeline.demo.DEMO_FILES] into ``out`` (the
    staging folder)."""
    from ..cli import inverse as cli_inverse
    from ..cli import simulate as cli_simulate
    from ..model.subjects import winter_subject
    from ..model.urdf import write_urdf
    from ..replay.html import write_replay_html
    from ..replay.sources import replay_from_simulation
    from ..report.demo import build_demo_report
    from .simulate import run_simulation

    plots = out / "plots"
    plots.mkdir()

    since = progress.begin("building Winter's subject and its URDF")
    write_urdf(out / "winter.urdf", winter_subject())
    progress.end(since)

    since = progress.begin("inverse dynamics and contact tuning (humanbody inverse)")
    parser = argparse.ArgumentParser()
    cli_inverse.add_inverse_arguments(parser)
    args = parser.parse_args(["--json", "--csv", str(out / "inverse.csv"), "--plots", str(plots)])
    inverse = _captured_json(cli_inverse.run_inverse, args)
    _write_json(out / "inverse.json", inverse)
    progress.end(since)

    since = progress.begin("underactuated single support: shooting fit (humanbody simulate)")
    parser = argparse.ArgumentParser()
    cli_simulate.add_arguments(parser)
    args = parser.parse_args(["--json", "--plots", str(plots)])
    computed = run_simulation(cli_simulate.build_simulate_options(args), progress.bar("fit"))
    simulate = dict(computed.document)
    simulate["plots"] = [Path(p).relative_to(out).as_posix() for p in simulate["plots"]]
    _write_json(out / "simulate.json", simulate)
    progress.end(since)

    since = progress.begin("replay of the simulation (self-contained HTML)")
    motion = replay_from_simulation(computed.contact_body, computed.result.simulation)
    write_replay_html(out / "replay.html", computed.contact_body, motion, overwrite=True)
    progress.end(since)

    since = progress.begin("report")
    write_text_atomic(out / "index.html", build_demo_report(inverse, simulate))
    progress.end(since)
    missing = [name for name in DEMO_FILES if not (out / name).is_file()]
    if missing:  # a bug of ours, not the user's: say so plainly
        raise RuntimeError(f"demo did not write {missing}")
    return inverse, simulate


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``humanbody demo``."""
    parser.description = (
        "The main job: build Winter's subject, run the inverse dynamics and the contact "
        "tuning, fit and simulate the underactuated single support, and write the URDF, "
        "metrics (JSON), plots, a self-contained replay and an index.html report into DIR."
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        default="humanbody-demo",
        help="output folder (default humanbody-demo/)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="replace a non-empty folder (once the new one is complete)",
    )
    parser.add_argument(
        "--opensim-setup",
        metavar="SETUP.xml",
        default=None,
        help="the whole report for your own OpenSim trial (an InverseDynamicsTool setup)"
        " instead of Winter's stride; default folder humanbody-trial/",
    )
    parser.add_argument(
        "--bsip",
        choices=("dumas2007", "winter1990", "model"),
        default="dumas2007",
        help="with --opensim-setup: leg inertials (default Dumas 2007; 'model': the .osim's)",
    )


def run(args: argparse.Namespace) -> int:
    """Run ``humanbody demo``; returns the exit code."""
    if args.opensim_setup is not None:
        from .trial_demo import run_trial_demo

        out = "humanbody-trial" if args.out == "humanbody-demo" else args.out
        run_trial_demo(args.opensim_setup, out, force=args.force, bsip=args.bsip)
        return 0
    if args.bsip != "dumas2007":
        raise InputError("--bsip applies to --opensim-setup; Winter's demo uses Dumas 2007")
    run_demo(args.out, force=args.force)
    return 0
