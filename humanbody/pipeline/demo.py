"""The demo: the main job, end to end, from nothing but the installed package.

[`run_demo`][humanbody.pipeline.demo.run_demo] calls the stages that the commands call, so
that its files are theirs:

1. Winter's subject → ``winter.urdf`` (+ ``meshes/unit_sphere.obj``);
2. the inverse stage ([`run_inverse`][humanbody.pipeline.inverse.run_inverse]: Winter's
   measured ground reaction and the tuned contact) → ``inverse.json``, ``inverse.csv``, the
   paper's figure 2 and the joint torques;
3. the simulate stage (the underactuated single support, fitted by shooting, tuned contact)
   → ``simulate.json`` and the paper's figures 5 and 6;
4. the replay of the simulated single support → ``replay.html`` (self-contained);
5. ``index.html``: a report of all the above, its numbers formatted from the JSON files.

The folder is built under a temporary name beside its target and renamed when complete
([`staged_folder`][humanbody.staging.staged_folder]): Ctrl-C, SIGTERM or a full disk
leaves no partial folder, and the next run needs no ``force``. Only the wall-time entries
of ``simulate.json`` (``wall_s``, ``fit_wall_s``, ``command_wall_s``) differ from one run to
the next; everything else is byte-identical.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from ..staging import staged_folder, write_text_atomic
from .progress import StepProgress

__all__ = ["DEMO_FILES", "DemoResult", "run_demo"]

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
"""Every file the demo writes, relative to its folder."""


@dataclass(frozen=True)
class DemoResult:
    """What a demo wrote ([`run_demo`][humanbody.pipeline.demo.run_demo],
    [`run_trial_demo`][humanbody.pipeline.trial_demo.run_trial_demo]).

    Attributes:
        out_dir: The folder.
        files: Every file written, relative to it.
        documents: The JSON documents written, by name (``"inverse"``, ``"simulate"`` or
            ``"tune"``).
        wall_time_s: Wall time of the whole run [s].
    """

    out_dir: Path
    files: tuple[str, ...]
    documents: Mapping[str, dict]
    wall_time_s: float


def _write_json(path: Path, document: dict) -> None:
    write_text_atomic(path, json.dumps(document, indent=1) + "\n")


def run_demo(
    out_dir: str | os.PathLike[str] = "humanbody-demo",
    *,
    force: bool = False,
    progress: TextIO | None = None,
) -> DemoResult:
    """Run the whole pipeline into ``out_dir`` (module docstring).

    Args:
        out_dir: Folder to write (created); must be empty or absent unless ``force``.
        force: Replace a non-empty folder (as a whole, once the new one is complete).
        progress: Where the step lines go (e.g. ``sys.stderr``; a bar too on a terminal);
            ``None``: nowhere.

    Returns:
        The folder, its files and the ``inverse`` and ``simulate`` documents.

    Raises:
        InputError: The folder is not empty (without ``force``) or cannot be written (the
            message names the path and the system's reason).
    """
    out = Path(out_dir)
    steps = StepProgress(progress, 6)
    try:
        with staged_folder(out, force=force, what="the demo") as staging:
            documents = _build(staging, steps)
            steps.begin(f"moving the demo into {out}/")
    finally:
        steps.close()
    steps.say(
        f"wrote {len(DEMO_FILES)} files into {out}/ in {steps.wall_time_s:.0f} s;"
        f" open {out / 'index.html'}"
    )
    return DemoResult(out, DEMO_FILES, documents, steps.wall_time_s)


def _simulate_stage(plots: Path, steps: StepProgress):
    """The simulate stage as ``humanbody simulate --json --plots PLOTS`` runs it."""
    from .simulate import SimulateOptions, run_simulation

    return run_simulation(SimulateOptions(plots_dir=plots), progress=steps.bar("fit"))


def _build(out: Path, steps: StepProgress) -> dict[str, dict]:
    """Write every file of [`DEMO_FILES`][humanbody.pipeline.demo.DEMO_FILES] into ``out``
    (the staging folder); returns the JSON documents."""
    from ..io.tables import write_inverse_csv
    from ..model.subjects import winter_subject
    from ..model.urdf import write_urdf
    from ..replay.html import write_replay_html
    from ..replay.sources import replay_from_simulation
    from ..report.demo import build_demo_report
    from .inverse import run_inverse, write_inverse_plots

    plots = out / "plots"
    plots.mkdir()

    since = steps.begin("building Winter's subject and its URDF")
    write_urdf(out / "winter.urdf", winter_subject())
    steps.end(since)

    since = steps.begin("inverse dynamics and contact tuning (humanbody inverse)")
    inverse_run = run_inverse()
    write_inverse_csv(out / "inverse.csv", inverse_run.result)
    write_inverse_plots(inverse_run, plots)
    inverse = inverse_run.document
    _write_json(out / "inverse.json", inverse)
    steps.end(since)

    since = steps.begin("underactuated single support: shooting fit (humanbody simulate)")
    computed = _simulate_stage(plots, steps)
    simulate = dict(computed.document)
    simulate["plots"] = [Path(p).relative_to(out).as_posix() for p in simulate["plots"]]
    _write_json(out / "simulate.json", simulate)
    steps.end(since)

    since = steps.begin("replay of the simulation (self-contained HTML)")
    motion = replay_from_simulation(computed.contact_body, computed.result.simulation)
    write_replay_html(out / "replay.html", computed.contact_body, motion, overwrite=True)
    steps.end(since)

    since = steps.begin("report")
    write_text_atomic(out / "index.html", build_demo_report(inverse, simulate))
    steps.end(since)
    missing = [name for name in DEMO_FILES if not (out / name).is_file()]
    if missing:  # a bug of ours, not the user's: say so plainly
        raise RuntimeError(f"demo did not write {missing}")
    return {"inverse": inverse, "simulate": simulate}
