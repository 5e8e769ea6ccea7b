"""One trial of a batch: its steps run into its own folder, which appears only complete.

[`run_trial`][humanbody.dataset.trial_job.run_trial] (the Dask task) runs the steps of
``humanbody inverse``, ``tune`` and ``simulate`` (``--opensim-setup``) on one
[`TrialSpec`][humanbody.dataset.manifest.TrialSpec], through the same stage functions
([`run_inverse`][humanbody.pipeline.inverse.run_inverse],
[`run_tune`][humanbody.pipeline.tune.run_tune]), and writes into ``OUT/<trial>/``:
``inverse.json``, ``tune.json``, ``simulate.json`` (the documents of ``--json``, byte for
byte), ``inverse.csv`` (the per-frame table of ``inverse --csv``), ``cycle.json`` (the right
leg's moments and angles over its normalised cycle, for the population figures),
``trial.json`` (status, error, steps, the inputs it was computed from) and ``log.txt``
(whatever the trial's libraries printed, when they printed anything). The folder is built
under a hidden temporary name beside it and renamed when complete
([`staged_folder`][humanbody.staging.staged_folder]): a folder with that name is a
finished trial, whatever stopped the run.

A trial that fails is caught: its folder holds the steps that succeeded and a ``trial.json``
with ``status: error``. A trial is complete when its ``trial.json`` records the same inputs
(the manifest row, the steps, the setup file's size and modification time, the version).
The ``simulate`` step runs ``humanbody simulate --opensim-setup`` as it is, so it takes the
row's ``bsip`` alone.

Examples:
    >>> check_steps("tune, inverse")
    ('inverse', 'tune')
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

from ..exceptions import HumanbodyError, InputError
from .manifest import WINTER, TrialSpec, load_trial

__all__ = [
    "DEFAULT_STEPS",
    "FINISHED",
    "STEPS",
    "check_simulate_rows",
    "check_steps",
    "finished_record",
    "is_complete",
    "one_line",
    "run_trial",
]

STEPS = ("inverse", "tune", "simulate")
"""The steps, in the order they run."""
DEFAULT_STEPS = ("inverse", "tune")
"""The steps run by default (``simulate`` takes tens of seconds a trial)."""
FINISHED = "trial.json"
"""The record a trial's folder holds once its steps are done."""
_JOINTS = ("hip", "knee", "ankle")
_CYCLE_POINTS = 101


def check_steps(steps: Sequence[str] | str) -> tuple[str, ...]:
    """The steps given (a sequence or one comma-separated string), checked, in run order."""
    if isinstance(steps, str):
        steps = [s.strip() for s in steps.split(",") if s.strip()]
    steps = tuple(steps)
    unknown = [s for s in steps if s not in STEPS]
    if unknown or not steps:
        raise InputError(f"steps {','.join(steps) or '(none)'}: choose among {', '.join(STEPS)}")
    if len(set(steps)) != len(steps):
        raise InputError(f"steps {','.join(steps)}: a step is given twice")
    return tuple(s for s in STEPS if s in steps)


def one_line(error: BaseException) -> str:
    """An error as one line: a humanbody error's message, else its type and message."""
    message = " ".join(str(error).split()) or type(error).__name__
    if isinstance(error, HumanbodyError):
        return message
    return f"{type(error).__name__}: {message}"


def _cycle_window(trial) -> tuple[str, float, float] | None:
    """The right leg's normalisation window: heel strike → next heel strike, else the
    longest stance that starts with a heel strike (else the longest stance)."""
    import numpy as np

    t0, t1 = float(trial.time_s[0]), float(trial.time_s[-1])
    strikes = [t for t in np.asarray(trial.events["right"].heel_strike_s) if t0 <= t <= t1]
    if len(strikes) >= 2:
        return "stride", float(strikes[0]), float(strikes[1])
    stances = trial.stance_intervals("right")
    if not stances:
        return None
    bounded = [s for s in stances if any(abs(s[0] - t) < 1e-9 for t in strikes)]
    start, end = max(bounded or stances, key=lambda s: s[1] - s[0])
    return ("stance", float(start), float(end)) if end > start else None


def _cycle_curves(trial, result, body) -> dict:
    """Right-leg moments [N·m/kg] and angles [deg] over the normalised window."""
    import numpy as np

    window = _cycle_window(trial)
    if window is None:
        return {"window": None}
    kind, start, end = window
    time_s = np.asarray(result.time_s, dtype=float)
    at = np.linspace(start, end, _CYCLE_POINTS)
    q = np.asarray(trial.trajectory.q)
    mass = trial.body_mass_kg
    return {
        "window": kind,
        "window_s": [start, end],
        "moment_Nm_per_kg": {
            j: np.interp(at, time_s, result.joint_torque_Nm[f"right_{j}"] / mass).tolist()
            for j in _JOINTS
        },
        "angle_deg": {
            j: np.degrees(np.interp(at, time_s, q[:, body.q_index(f"right_{j}")])).tolist()
            for j in _JOINTS
        },
    }


def _dump(path: Path, document: object, *, indent: int | None = 2) -> None:
    from ..staging import write_new

    write_new(path, (json.dumps(document, indent=indent) + "\n").encode("utf-8"))


@contextlib.contextmanager
def _captured_output(path: Path) -> Iterator[None]:
    """Standard output and error (the file descriptors: C++ libraries print there too) to
    ``path`` for the block; the file removed when nothing was printed."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    saved = []
    try:
        with open(path, "wb") as sink:
            for fd in (1, 2):
                try:
                    saved.append((fd, os.dup(fd)))
                    os.dup2(sink.fileno(), fd)
                except OSError:
                    pass
            try:
                yield
            finally:
                for stream in (sys.stdout, sys.stderr):
                    with contextlib.suppress(Exception):
                        stream.flush()
                for fd, copy in saved:
                    os.dup2(copy, fd)
                    os.close(copy)
    finally:
        with contextlib.suppress(OSError):
            if path.stat().st_size == 0:
                path.unlink()


def _fingerprint(spec: TrialSpec, steps: Sequence[str]) -> dict:
    from .. import __version__

    stat = None
    if spec.setup != WINTER:
        with contextlib.suppress(OSError):
            info = os.stat(spec.setup)
            stat = [info.st_size, info.st_mtime_ns]
    return {
        "row": spec.as_row(),
        "steps": list(steps),
        "setup_size_mtime_ns": stat,
        "humanbody": __version__,
    }


def finished_record(folder: Path) -> dict | None:
    """The ``trial.json`` of a trial's folder (``None`` when absent or unreadable)."""
    try:
        return json.loads((folder / FINISHED).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def is_complete(folder: Path, spec: TrialSpec, steps: Sequence[str]) -> bool:
    """Whether the folder holds the trial computed from the same inputs (failed or not)."""
    done = finished_record(folder)
    return done is not None and done.get("inputs") == _fingerprint(spec, steps)


def check_simulate_rows(specs: Sequence[TrialSpec]) -> None:
    """Refuse a trial whose row changes the subject other than by ``bsip`` when the
    simulate step runs: it loads the trial as its setup gives it."""
    for spec in specs:
        changed = sorted(set(spec.subject) - {"bsip"})
        if changed:
            raise InputError(
                f"trial {spec.trial!r}: the simulate step runs the trial as its setup gives"
                f" it; {', '.join(changed)} apply to inverse and tune only (drop them, or"
                " run simulate in another batch)"
            )


def _simulate_stage(spec: TrialSpec, *, workers: int = 1) -> dict:
    """The simulate step as ``humanbody simulate --json [--opensim-setup SETUP] [--bsip B]``
    runs it, with its defaults (Winter's own single support for ``winter``)."""
    from ..pipeline.simulate import SimulateOptions, run_simulation

    options = SimulateOptions(
        n_workers=workers,
        opensim_setup=None if spec.setup == WINTER else spec.setup,
        bsip=spec.subject.get("bsip"),
    )
    return run_simulation(options).document


def _compute(spec: TrialSpec, steps: Sequence[str], staging: Path) -> tuple[str, str]:
    """Run the steps into ``staging``; returns (status, error)."""
    step = "load"
    try:
        trial = load_trial(spec) if {"inverse", "tune"} & set(steps) else None
        if "inverse" in steps:
            step = "inverse"
            from ..io.tables import write_inverse_csv
            from ..pipeline.inverse import run_inverse

            run = run_inverse(trial=trial)
            _dump(staging / "inverse.json", run.document)
            write_inverse_csv(staging / "inverse.csv", run.result)
            _dump(staging / "cycle.json", _cycle_curves(trial, run.result, run.body))
        if "tune" in steps:
            step = "tune"
            from ..pipeline.tune import run_tune

            _dump(staging / "tune.json", run_tune(trial=trial).document)
        if "simulate" in steps:
            step = "simulate"
            check_simulate_rows([spec])
            # As 'humanbody simulate --json' prints it: one line, not rounded.
            _dump(staging / "simulate.json", _simulate_stage(spec), indent=None)
    except Exception as error:  # one bad trial is reported, the others go on
        return "error", f"{step}: {one_line(error)}"
    return "ok", ""


def run_trial(
    spec: TrialSpec,
    out_dir: str | os.PathLike[str],
    steps: Sequence[str] = DEFAULT_STEPS,
    force: bool = False,
) -> dict:
    """Compute one trial into ``out_dir/<trial>/`` (the Dask task; also usable alone).

    A trial's own failure is caught and recorded in its ``trial.json``; the folder appears
    only complete. Returns ``{"trial", "status", "error", "computed", "wall_s"}``.
    """
    from ..staging import staged_folder

    out = Path(out_dir) / spec.trial
    if not force and is_complete(out, spec, steps):
        done = finished_record(out) or {}
        return {
            "trial": spec.trial,
            "status": done.get("status"),
            "error": done.get("error"),
            "computed": False,
            "wall_s": 0.0,
        }
    started, cpu = time.perf_counter(), time.process_time()
    out.parent.mkdir(parents=True, exist_ok=True)
    with staged_folder(out, force=True, what=f"trial {spec.trial!r}") as staging:
        with _captured_output(staging / "log.txt"):
            status, error = _compute(spec, steps, staging)
        wall = time.perf_counter() - started
        _dump(
            staging / FINISHED,
            {
                "trial": spec.trial,
                "condition": spec.condition,
                "status": status,
                "error": error,
                "steps": list(steps),
                "inputs": _fingerprint(spec, steps),
                "wall_s": round(wall, 3),
                "cpu_s": round(time.process_time() - cpu, 3),
            },
        )
    return {
        "trial": spec.trial,
        "status": status,
        "error": error,
        "computed": True,
        "wall_s": wall,
        "cpu_s": time.process_time() - cpu,
    }
