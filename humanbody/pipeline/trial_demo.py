"""The whole report for a user's own OpenSim trial (``humanbody demo --opensim-setup``).

[`run_trial_demo`][humanbody.pipeline.trial_demo.run_trial_demo] calls the inverse and
tuning stages on the trial and writes, into one folder:

* ``<trial>.urdf`` (+ ``meshes/unit_sphere.obj``): the subject's model;
* ``inverse.json``, ``inverse.csv``, ``moments.sto``: inverse dynamics with each foot's
  measured reaction, compared with OpenSim's own inverse dynamics of the same setup, run in
  the same process
  ([`with_opensim_reference`][humanbody.pipeline.trial.with_opensim_reference]);
* ``tune.json``: the contact tuned on the trial, and the cross-trial test (Winter's tuned
  contact scaled by body weight);
* ``plots/``: the joint moments against OpenSim's, the tuned contact's reactions;
* ``replay.html``: the trial with its measured reactions as arrows (self-contained);
* ``index.html``: a report of the above.

The folder is built under a temporary name beside the target and renamed when complete
([`staged_folder`][humanbody.staging.staged_folder]), so an interruption, a full disk or
a signal leaves no half-written report that looks done, and ``force`` replaces an old
report only once the new one is complete.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TextIO

from .demo import DemoResult
from .progress import StepProgress

__all__ = ["TRIAL_DEMO_FILES", "run_trial_demo"]

TRIAL_DEMO_FILES = (
    "{name}.urdf",
    "meshes/unit_sphere.obj",
    "inverse.json",
    "inverse.csv",
    "moments.sto",
    "tune.json",
    "plots/trial_moments.png",
    "plots/trial_grf.png",
    "replay.html",
    "index.html",
)
"""Every file the trial report writes, relative to its folder (``{name}``: the trial's)."""


def _json(path: Path, document: dict) -> None:
    path.write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")


def run_trial_demo(
    setup_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str] = "humanbody-trial",
    *,
    force: bool = False,
    bsip: str = "dumas2007",
    progress: TextIO | None = None,
) -> DemoResult:
    """Run the pipeline on an OpenSim trial and write its report (module docstring).

    Args:
        setup_path: The InverseDynamicsTool setup .xml.
        out_dir: The folder to write (replaced as a whole with ``force``).
        force: Replace a non-empty folder.
        bsip: Body inertials: ``"dumas2007"``, ``"winter1990"`` or ``"model"``.
        progress: Where the step lines go (e.g. ``sys.stderr``); ``None``: nowhere.

    Returns:
        The folder, its files and the ``inverse`` and ``tune`` documents written.

    Raises:
        InputError: The folder is not empty (without ``force``), or a bad setup.
        MissingDependencyError: ``opensim`` is not installed.
    """
    from ..io.opensim_trial import load_opensim_trial
    from ..io.tables import write_inverse_csv
    from ..model.urdf import write_urdf
    from ..plots import plot_trial_moments, plot_trial_reactions
    from ..replay.html import write_replay_html
    from ..replay.sources import replay_from_inverse
    from ..report.trial_demo import build_trial_report
    from ..staging import staged_folder, write_text_atomic
    from .inverse import run_inverse
    from .trial import with_opensim_reference, write_moments_sto
    from .tune import TuneOptions, run_tune

    out = Path(out_dir)
    steps = StepProgress(progress, 6)
    with staged_folder(out, force=force, what="the trial report") as staging:
        steps.begin("reading the trial (OpenSim setup, model posed with opensim)")
        trial = with_opensim_reference(load_opensim_trial(setup_path, bsip=bsip), setup_path)
        files = tuple(name.format(name=trial.name) for name in TRIAL_DEMO_FILES)
        (staging / "plots").mkdir()
        write_urdf(staging / files[0], trial.subject)

        steps.begin("inverse dynamics with the measured reactions, against OpenSim's")
        inverse_run = run_inverse(trial=trial)
        body = inverse_run.body
        _json(staging / "inverse.json", inverse_run.document)
        write_inverse_csv(staging / "inverse.csv", inverse_run.result)
        write_moments_sto(staging / "moments.sto", inverse_run.result)
        plot_trial_moments(inverse_run.result, trial, staging / "plots" / "trial_moments.png")

        steps.begin("contact tuning on the trial, and Winter's contact on it")
        tune_run = run_tune(TuneOptions(), trial=trial, body=body)
        # The report's tune.json has never carried the fit's diagnostics.
        tune = {k: v for k, v in tune_run.document.items() if k != "diagnostics"}
        _json(staging / "tune.json", tune)
        plot_trial_reactions(
            {"tuned contact": tune_run.fit.result}, trial, staging / "plots" / "trial_grf.png"
        )

        steps.begin("replay of the trial (self-contained HTML)")
        motion = replay_from_inverse(body, trial.trajectory, inverse_run.result)
        write_replay_html(staging / "replay.html", body, motion, overwrite=True)

        steps.begin("report")
        report = build_trial_report(inverse_run.document, tune, files)
        write_text_atomic(staging / "index.html", report)
        missing = [name for name in files if not (staging / name).is_file()]
        if missing:  # a bug of ours, not the user's: say so plainly
            raise RuntimeError(f"the trial report did not write {missing}")
        steps.begin(f"moving the report into {out}/")
    steps.say(
        f"wrote {len(files)} files into {out}/ in {steps.wall_time_s:.0f} s;"
        f" open {out / 'index.html'}"
    )
    documents = {"inverse": inverse_run.document, "tune": tune}
    return DemoResult(out, files, documents, steps.wall_time_s)
