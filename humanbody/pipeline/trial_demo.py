"""The whole report for a user's own OpenSim trial (``humanbody demo --opensim-setup``).

From an InverseDynamicsTool setup it writes, into one folder:

* ``<trial>.urdf`` (+ ``meshes/unit_sphere.obj``): the subject's model;
* ``inverse.json``, ``inverse.csv``, ``moments.sto``: inverse dynamics with each foot's
  measured reaction, compared with OpenSim's own inverse dynamics of the same setup, run
  in the same process
  ([`humanbody.pipeline.trial.with_opensim_reference`][humanbody.pipeline.trial.with_opensim_reference]);
* ``tune.json``: the contact tuned on the trial, and the cross-trial test (Winter's tuned
  contact scaled by body weight);
* ``plots/``: the joint moments against OpenSim's, the tuned contact's reactions;
* ``replay.html``: the trial with its measured reactions as arrows (self-contained);
* ``index.html``: a report of the above.

The folder is built under a temporary name beside the target and renamed when complete
([`staged_folder`][humanbody.io.staging.staged_folder]), so an interruption, a full disk or
a signal leaves no half-written report that looks done, and ``force`` replaces an old
report only once the new one is complete.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

__all__ = ["TRIAL_DEMO_FILES", "run_trial_demo"]

#: Every file the trial report writes, relative to its folder (``{name}``: the trial's).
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


def _json(path: Path, document: dict) -> None:
    from ..cli.inverse import _round

    path.write_text(json.dumps(_round(document), indent=1) + "\n", encoding="utf-8")


def run_trial_demo(
    setup_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str] = "humanbody-trial",
    *,
    force: bool = False,
    bsip: str = "dumas2007",
    stream=None,
) -> dict:
    """Run the pipeline on an OpenSim trial and write its report (module docstring).

    Args:
        setup_path: The InverseDynamicsTool setup .xml.
        out_dir: The folder to write (replaced as a whole with ``force``).
        force: Replace a non-empty folder.
        bsip: Body inertials: ``"dumas2007"``, ``"winter1990"`` or ``"model"``.
        stream: Where progress goes (default stderr).

    Returns:
        ``{"inverse": ..., "tune": ...}``, the JSON documents written.
    """
    from ..cli.inverse import _params_of, _trial_summary
    from ..io.opensim_trial import load_opensim_trial
    from ..io.staging import staged_folder, write_text_atomic
    from ..io.tables import write_inverse_csv
    from ..model.urdf import write_urdf
    from ..plots import plot_trial_moments, plot_trial_reactions
    from ..replay.html import write_replay_html
    from ..replay.sources import replay_from_inverse
    from ..report.trial_demo import build_trial_report
    from .trial import (
        predict_with_winter_contact,
        run_trial_inverse,
        tune_trial_contact,
        with_opensim_reference,
        write_moments_sto,
    )

    stream = stream or sys.stderr
    out = Path(out_dir)
    started = time.perf_counter()
    steps = 6

    def step(k: int, what: str) -> None:
        print(f"[{k}/{steps}] {what} …", file=stream, flush=True)

    with staged_folder(out, force=force, what="the trial report") as staging:
        step(1, "reading the trial (OpenSim setup, model posed with opensim)")
        trial = load_opensim_trial(setup_path, bsip=bsip)
        trial = with_opensim_reference(trial, setup_path)
        files = [name.format(name=trial.name) for name in TRIAL_DEMO_FILES]
        (staging / "plots").mkdir()
        write_urdf(staging / files[0], trial.subject)

        step(2, "inverse dynamics with the measured reactions, against OpenSim's")
        inverse_run = run_trial_inverse(trial)
        inverse = {
            "trial": _trial_summary(trial),
            "metrics_measured_grf": dict(inverse_run.metrics),
            "metrics_measured_grf_whole_trial": dict(inverse_run.metrics_whole_trial),
        }
        _json(staging / "inverse.json", inverse)
        write_inverse_csv(staging / "inverse.csv", inverse_run.result)
        write_moments_sto(staging / "moments.sto", inverse_run.result)
        plot_trial_moments(inverse_run.result, trial, staging / "plots" / "trial_moments.png")

        step(3, "contact tuning on the trial, and Winter's contact on it")
        tuning = tune_trial_contact(trial, body=inverse_run.body)
        tune = {
            "trial": _trial_summary(trial),
            "params": _params_of(tuning.fit.params, tuning.fit.sole_offsets_m),
            "metrics": dict(tuning.metrics),
            "cross_trial_winter_contact": predict_with_winter_contact(
                trial, body=inverse_run.body
            ),
        }
        _json(staging / "tune.json", tune)
        plot_trial_reactions(
            {"tuned contact": tuning.fit.result}, trial, staging / "plots" / "trial_grf.png"
        )

        step(4, "replay of the trial (self-contained HTML)")
        motion = replay_from_inverse(inverse_run.body, trial.trajectory, inverse_run.result)
        write_replay_html(staging / "replay.html", inverse_run.body, motion, overwrite=True)

        step(5, "report")
        write_text_atomic(staging / "index.html", build_trial_report(inverse, tune, files))
        missing = [name for name in files if not (staging / name).is_file()]
        if missing:  # a bug of ours, not the user's: say so plainly
            raise RuntimeError(f"the trial report did not write {missing}")
        step(6, f"moving the report into {out}/")
    print(
        f"wrote {len(files)} files into {out}/ in {time.perf_counter() - started:.0f} s;"
        f" open {out / 'index.html'}",
        file=stream,
    )
    return {"inverse": inverse, "tune": tune}
