"""Many trials: the single-trial pipeline over a manifest, on a Dask cluster.

[`run_batch`][humanbody.dataset.run.run_batch] (and ``humanbody batch``) runs the steps of
``humanbody inverse``, ``tune`` and ``simulate`` (``--opensim-setup``) on every trial of a
manifest, one Dask task per trial, and writes:

* ``OUT/<trial>/``: the files the single-trial commands write, ``inverse.json``,
  ``tune.json``, ``simulate.json`` (the documents of ``--json``, rounded as they round
  them; [`inverse_document`][humanbody.dataset.run.inverse_document],
  [`tune_document`][humanbody.dataset.run.tune_document],
  [`simulate_document`][humanbody.dataset.run.simulate_document]), ``inverse.csv`` (the
  per-frame table of ``inverse --csv``), ``cycle.json`` (the right leg's moments and
  angles over its normalised cycle, for the population figures), ``trial.json`` (status,
  error, steps, the inputs it was computed from) and ``log.txt`` (whatever the trial's
  libraries printed, when they printed anything). The folder is built under a hidden
  temporary name beside it and renamed when complete
  ([`staged_folder`][humanbody.io.staging.staged_folder]): a folder with that name is a
  finished trial, whatever stopped the run.
* ``OUT/summary.csv``: one row per trial of the manifest, in its order: ``trial``,
  ``condition``, ``status`` (``ok`` or ``error``), ``error`` (one line: the step, then the
  message), then every metric of the steps' documents under its own name
  (``metrics_measured_grf`` of ``inverse``, ``metrics`` of ``tune`` and ``simulate``); a
  key that two steps share is prefixed by the step (``inverse_hip_moment_r``,
  ``tune_hip_moment_r``).
* ``OUT/summary.html`` with ``OUT/summary_stride.png`` and ``OUT/summary_stance.png``:
  mean ± SD over the trials of each condition of the right leg's joint moments (N·m/kg)
  and angles (degrees, the model's joint angles) over the normalised cycle: from a right
  heel strike to the next when the trial has both (a stride), else over the right foot's
  stance (heel strike to toe-off); one figure per kind of window.

A trial that fails is caught in its task: its folder holds the steps that succeeded and a
``trial.json`` with ``status: error``; the other trials go on. A worker that dies (killed,
out of memory) has its trial run again on another (``retries``). A re-run skips every trial
whose folder is complete and was computed from the same inputs (the manifest row, the
steps, the setup file's size and modification time), failed ones included; ``force=True``
recomputes them all.

Manifest columns: ``trial`` (a unique id: letters, digits, ``_ - .``, ``/`` for a
sub-folder), ``setup`` (an OpenSim InverseDynamicsTool setup, relative to the manifest, or
``winter`` for Winter's packaged stride), optional ``condition``, and the subject fields
in [`SUBJECT_FIELDS`][humanbody.dataset.run.SUBJECT_FIELDS]: ``body_mass_kg`` replaces the
trial's mass (the model's inertials follow; the Subject checks it is plausible for the
trial's stature), ``bsip`` the segment parameters, ``sex`` and ``height_m`` (a setup only:
Winter's subject is measured) the Dumas table and the stature
([`load_opensim_trial`][humanbody.io.opensim_trial.load_opensim_trial]'s arguments). The
``simulate`` step runs ``humanbody simulate --opensim-setup`` as it is, so it takes
``bsip`` alone. A folder as manifest: every ``*.xml`` under it that is an
InverseDynamicsTool setup, the id its relative path without ``.xml``.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import difflib
import html
import io
import itertools
import json
import math
import os
import re
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..exceptions import HumanbodyError, InputError

__all__ = [
    "DEFAULT_STEPS",
    "MANIFEST_COLUMNS",
    "STEPS",
    "SUBJECT_FIELDS",
    "BatchSummary",
    "TrialSpec",
    "find_setups",
    "inverse_document",
    "load_trial",
    "manifest_specs",
    "read_manifest",
    "run_batch",
    "run_trial",
    "simulate_document",
    "tune_document",
]

#: The steps, in the order they run.
STEPS = ("inverse", "tune", "simulate")
#: The steps run by default (``simulate`` takes tens of seconds a trial).
DEFAULT_STEPS = ("inverse", "tune")
#: Subject fields a manifest may give.
SUBJECT_FIELDS = ("body_mass_kg", "height_m", "sex", "bsip")
#: Every column a manifest may have.
MANIFEST_COLUMNS = ("trial", "setup", "condition", *SUBJECT_FIELDS)
#: The first columns of ``summary.csv``.
SUMMARY_COLUMNS = ("trial", "condition", "status", "error")
#: Where each step's metrics are in its document.
METRICS_SECTION = {"inverse": "metrics_measured_grf", "tune": "metrics", "simulate": "metrics"}
WINTER = "winter"
_ID = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
_RESERVED = ("summary.csv", "summary.html", "summary_stride.png", "summary_stance.png")
_JOINTS = ("hip", "knee", "ankle")
_CYCLE_POINTS = 101
_FINISHED = "trial.json"


@dataclass(frozen=True)
class TrialSpec:
    """One trial of a manifest.

    Attributes:
        trial: Its id (the folder of its outputs, relative to the output folder).
        setup: The setup file, absolute, or ``"winter"``.
        condition: Its condition ("" when none).
        subject: Subject fields that replace the trial's (``SUBJECT_FIELDS``).
    """

    trial: str
    setup: str
    condition: str = ""
    subject: Mapping[str, object] = field(default_factory=dict)

    def as_row(self) -> dict:
        """The manifest row (the setup absolute)."""
        return {
            "trial": self.trial,
            "setup": self.setup,
            "condition": self.condition,
            **self.subject,
        }


@dataclass(frozen=True)
class BatchSummary:
    """What [`run_batch`][humanbody.dataset.run.run_batch] returns: the rows of ``summary.csv``.

    Attributes:
        columns: The columns of ``summary.csv``.
        rows: One mapping per trial, in the manifest's order: ``trial``, ``condition``,
            ``status``, ``error`` and the metrics (numbers as in the JSON files; a metric
            a trial lacks is absent).
        out_dir: The output folder.
        computed: Ids of the trials computed by this run.
        skipped: Ids of the trials found complete and not recomputed.
    """

    columns: tuple[str, ...]
    rows: tuple[Mapping[str, object], ...]
    out_dir: Path
    computed: tuple[str, ...]
    skipped: tuple[str, ...]

    def row(self, trial: str) -> Mapping[str, object]:
        """The row of one trial."""
        for row in self.rows:
            if row["trial"] == trial:
                return row
        raise KeyError(trial)

    @property
    def n_errors(self) -> int:
        """Trials whose status is ``error``."""
        return sum(row["status"] != "ok" for row in self.rows)


# --- the manifest ------------------------------------------------------------------------


def _check_id(trial: str, where: str) -> str:
    parts = trial.split("/")
    if not trial or not all(_ID.fullmatch(p) for p in parts):
        raise InputError(
            f"{where}: trial id {trial!r} must be letters, digits, '_', '-' or '.' (not first),"
            " with '/' between sub-folders"
        )
    if trial in _RESERVED:
        raise InputError(f"{where}: trial id {trial!r} is the name of a summary file")
    return trial


def _subject_fields(row: Mapping[str, object], setup: str, where: str) -> dict:
    out: dict = {}
    for key in SUBJECT_FIELDS:
        value = row.get(key)
        if value is None or (isinstance(value, str) and not value.strip()):
            continue
        text = value.strip() if isinstance(value, str) else value
        if key in ("body_mass_kg", "height_m"):
            low, high, unit = (1.0, 500.0, "kg") if key == "body_mass_kg" else (0.5, 2.5, "m")
            try:
                number = float(text)
            except (TypeError, ValueError):
                raise InputError(f"{where}: {key} {text!r} is not a number") from None
            if not math.isfinite(number) or not low <= number <= high:
                raise InputError(f"{where}: {key} {text!r} must be in {low:g}-{high:g} {unit}")
            out[key] = number
        else:
            valid = ("female", "male") if key == "sex" else ("dumas2007", "winter1990", "model")
            if text not in valid:
                raise InputError(f"{where}: {key} {text!r} must be one of {', '.join(valid)}")
            out[key] = text
    if setup == WINTER:
        fixed = [k for k in ("sex", "height_m") if k in out]
        if fixed:
            raise InputError(
                f"{where}: {', '.join(fixed)} cannot change Winter's measured subject (give"
                " body_mass_kg or bsip)"
            )
        if out.get("bsip") == "model":
            raise InputError(f"{where}: bsip 'model' needs an OpenSim setup, not winter")
    return out


def manifest_specs(
    rows: Sequence[Mapping[str, object]],
    base_dir: str | os.PathLike[str] = ".",
    *,
    source: str = "manifest",
    lines: Sequence[int] | None = None,
) -> tuple[TrialSpec, ...]:
    """Check manifest rows and turn them into trials (paths relative to ``base_dir``).

    Raises:
        InputError: A missing or unknown column, an empty or duplicate id, a setup that
            does not exist, a subject field out of range; one line naming the row.
    """
    if isinstance(rows, str | os.PathLike) or not isinstance(rows, Sequence):
        raise InputError("rows must be a sequence of mappings (or give a manifest path)")
    if not rows:
        raise InputError(f"{source}: no trials")
    base = Path(base_dir)
    specs: list[TrialSpec] = []
    seen: dict[str, str] = {}
    for index, row in enumerate(rows):
        where = f"{source} line {lines[index]}" if lines else f"{source} row {index + 1}"
        if not isinstance(row, Mapping):
            raise InputError(f"{where}: a row must be a mapping, got {type(row).__name__}")
        for key in row:
            if key not in MANIFEST_COLUMNS:
                close = difflib.get_close_matches(str(key), MANIFEST_COLUMNS, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise InputError(
                    f"{where}: unknown column {key!r}{hint} (valid: {', '.join(MANIFEST_COLUMNS)})"
                )
        for key in ("trial", "setup"):
            value = row.get(key)
            if value is None or not str(value).strip():
                raise InputError(f"{where}: the {key!r} column is missing or empty")
        trial = _check_id(str(row["trial"]).strip(), where)
        if trial in seen:
            raise InputError(f"{where}: duplicate trial id {trial!r} (first at {seen[trial]})")
        seen[trial] = where
        setup = str(row["setup"]).strip()
        if setup != WINTER:
            path = (base / setup).resolve()
            if not path.is_file():
                raise InputError(f"{where}: setup {setup!r} does not exist ({path})")
            setup = str(path)
        condition = row.get("condition")
        specs.append(
            TrialSpec(
                trial=trial,
                setup=setup,
                condition="" if condition is None else str(condition).strip(),
                subject=_subject_fields(row, setup, where),
            )
        )
    ids = sorted(seen)
    for a, b in itertools.pairwise(ids):
        if b.startswith(f"{a}/"):
            raise InputError(f"{source}: trial id {a!r} is a folder of trial {b!r}; rename one")
    return tuple(specs)


def _is_setup(path: Path) -> bool:
    if "Setup_InverseDynamics" in path.name:
        return True
    try:
        with open(path, encoding="utf-8", errors="replace") as handle:
            head = handle.read(4096)
    except OSError:
        return False
    return "<InverseDynamicsTool" in head


def find_setups(folder: str | os.PathLike[str]) -> tuple[TrialSpec, ...]:
    """The trials of a folder: every InverseDynamicsTool setup under it (hidden folders
    skipped), the id its relative path without ``.xml``, in sorted order."""
    root = Path(folder)
    found = []
    for path in sorted(root.rglob("*.xml")):
        relative = path.relative_to(root)
        if any(part.startswith(".") for part in relative.parts) or not _is_setup(path):
            continue
        found.append({"trial": relative.with_suffix("").as_posix(), "setup": relative.as_posix()})
    if not found:
        raise InputError(f"manifest folder {str(root)!r} holds no InverseDynamicsTool setup")
    return manifest_specs(found, root, source=f"manifest folder {str(root)!r}")


def read_manifest(path: str | os.PathLike[str]) -> tuple[TrialSpec, ...]:
    """The trials of a manifest: a CSV file (header ``trial,setup[,condition,...]``) or a
    folder searched for setups ([`find_setups`][humanbody.dataset.run.find_setups]).

    Raises:
        InputError: The manifest does not exist or is malformed (one line naming the row).
    """
    path = Path(path)
    if path.is_dir():
        return find_setups(path)
    if not path.is_file():
        raise InputError(f"manifest {str(path)!r} does not exist")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as error:
        raise InputError(f"manifest {str(path)!r} cannot be read: {error.strerror}") from None
    except UnicodeDecodeError:
        raise InputError(f"manifest {str(path)!r} is not UTF-8 text (a CSV)") from None
    reader = csv.reader(io.StringIO(text))
    records = [(reader.line_num, r) for r in reader if any(c.strip() for c in r)]
    if not records:
        raise InputError(f"manifest {str(path)!r} is empty; give a header trial,setup,...")
    header = [h.strip() for h in records[0][1]]
    for column in ("trial", "setup"):
        if column not in header:
            raise InputError(
                f"manifest {str(path)!r} has no {column!r} column (header: {','.join(header)})"
            )
    if len(set(header)) != len(header):
        raise InputError(f"manifest {str(path)!r}: a column appears twice in the header")
    rows, lines = [], []
    for line, record in records[1:]:
        if len(record) != len(header):
            raise InputError(
                f"manifest {str(path)!r} line {line}: {len(record)} fields, the header has"
                f" {len(header)}"
            )
        rows.append(dict(zip(header, record, strict=True)))
        lines.append(line)
    return manifest_specs(rows, path.parent, source=f"manifest {str(path)!r}", lines=lines)


# --- one trial ---------------------------------------------------------------------------


def load_trial(spec: TrialSpec):
    """The [`Trial`][humanbody.trial.record.Trial] of a manifest row, its subject fields
    applied."""
    fields = dict(spec.subject)
    mass = fields.pop("body_mass_kg", None)
    if spec.setup == WINTER:
        from ..io.winter import load_winter_trial
        from ..model.subjects import winter_subject

        trial = load_winter_trial(subject=winter_subject(bsip=fields.get("bsip", "dumas2007")))
    else:
        from ..io.opensim_trial import load_opensim_trial

        trial = load_opensim_trial(spec.setup, **fields)
    if mass is not None:
        # The motion is the same; the model (inertials) is rebuilt from the subject.
        subject = dataclasses.replace(trial.subject, body_mass_kg=mass)
        trial = dataclasses.replace(trial, subject=subject)
    return trial


def _round(document):
    from ..cli.inverse import _round as round_like_the_commands

    return round_like_the_commands(document)


def inverse_document(trial, run=None) -> dict:
    """What ``humanbody inverse --opensim-setup --json`` prints for a trial, unrounded
    (the commands round with ``cli_inverse._round``); ``run`` a
    [`run_trial_inverse`][humanbody.pipeline.trial.run_trial_inverse] result to reuse."""
    from ..cli.inverse import _trial_summary
    from ..pipeline.trial import run_trial_inverse

    run = run if run is not None else run_trial_inverse(trial)
    return {
        "trial": _trial_summary(trial),
        "metrics_measured_grf": dict(run.metrics),
        "metrics_measured_grf_whole_trial": dict(run.metrics_whole_trial),
    }


def _command_args(command: str, argv: Sequence[str]):
    """The parsed options of a single-trial command (its own defaults)."""
    import argparse

    from ..cli import inverse as cli_inverse
    from ..cli import simulate as cli_simulate

    parser = argparse.ArgumentParser(prog=f"humanbody {command}")
    if command == "tune":
        cli_inverse.add_tune_arguments(parser)
    else:
        cli_simulate.add_arguments(parser)
    return parser.parse_args(list(argv))


def tune_document(trial) -> dict:
    """What ``humanbody tune --opensim-setup --json`` prints for a trial, unrounded."""
    from ..cli.inverse import _fit_options, _fit_summary, _params_of, _trial_summary
    from ..pipeline.trial import predict_with_winter_contact, tune_trial_contact

    # The command's options as its parser gives them with no flag.
    tuning = tune_trial_contact(trial, **_fit_options(_command_args("tune", [])))
    fit = tuning.fit
    return {
        "trial": _trial_summary(trial),
        "params": _params_of(fit.params, fit.sole_offsets_m),
        "metrics": dict(tuning.metrics),
        "diagnostics": _fit_summary(fit, False),
        "cross_trial_winter_contact": predict_with_winter_contact(trial),
    }


def simulate_document(spec: TrialSpec, *, workers: int = 1) -> dict:
    """What ``humanbody simulate --opensim-setup SETUP --json`` prints (``humanbody
    simulate --json`` for ``winter``: Winter's own single support), with its defaults.

    Raises:
        InputError: The row changes the subject other than by ``bsip`` (the command loads
            the trial from its setup as it is).
    """
    from ..cli.simulate import build_simulate_options
    from ..pipeline.simulate import run_simulation

    changed = sorted(set(spec.subject) - {"bsip"})
    if changed:
        raise InputError(
            f"simulate runs the trial as its setup gives it; {', '.join(changed)} apply to"
            " inverse and tune only"
        )
    argv = ["--json", "--workers", str(workers)]
    if spec.setup != WINTER:
        argv += ["--opensim-setup", spec.setup]
    if "bsip" in spec.subject:
        argv += ["--bsip", str(spec.subject["bsip"])]
    return run_simulation(build_simulate_options(_command_args("simulate", argv))).document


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
    from ..io.staging import write_new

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


def _one_line(error: BaseException) -> str:
    message = " ".join(str(error).split()) or type(error).__name__
    if isinstance(error, HumanbodyError):
        return message
    return f"{type(error).__name__}: {message}"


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


def _finished(folder: Path) -> dict | None:
    try:
        return json.loads((folder / _FINISHED).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _is_complete(folder: Path, spec: TrialSpec, steps: Sequence[str]) -> bool:
    done = _finished(folder)
    return done is not None and done.get("inputs") == _fingerprint(spec, steps)


def _compute(spec: TrialSpec, steps: Sequence[str], staging: Path) -> tuple[str, str]:
    """Run the steps into ``staging``; returns (status, error)."""
    step = "load"
    try:
        trial = load_trial(spec) if {"inverse", "tune"} & set(steps) else None
        if "inverse" in steps:
            step = "inverse"
            from ..io.tables import write_inverse_csv
            from ..pipeline.trial import run_trial_inverse

            run = run_trial_inverse(trial)
            _dump(staging / "inverse.json", _round(inverse_document(trial, run)))
            write_inverse_csv(staging / "inverse.csv", run.result)
            _dump(staging / "cycle.json", _cycle_curves(trial, run.result, run.body))
        if "tune" in steps:
            step = "tune"
            _dump(staging / "tune.json", _round(tune_document(trial)))
        if "simulate" in steps:
            step = "simulate"
            # As 'humanbody simulate --json' prints it: one line, not rounded.
            _dump(staging / "simulate.json", simulate_document(spec), indent=None)
    except Exception as error:  # one bad trial is reported, the others go on
        return "error", f"{step}: {_one_line(error)}"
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
    from ..io.staging import staged_folder

    out = Path(out_dir) / spec.trial
    if not force and _is_complete(out, spec, steps):
        done = _finished(out) or {}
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
            staging / _FINISHED,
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


# --- the summary -------------------------------------------------------------------------


def _step_metrics(folder: Path, steps: Sequence[str]) -> dict[str, dict]:
    out = {}
    for step in steps:
        try:
            document = json.loads((folder / f"{step}.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        out[step] = dict(document.get(METRICS_SECTION[step]) or {})
    return out


def _summary_rows(
    specs: Sequence[TrialSpec], out: Path, steps: Sequence[str], lost: Mapping[str, str]
) -> tuple[tuple[str, ...], list[dict]]:
    per_trial = []
    keys: dict[str, dict[str, None]] = {step: {} for step in steps}
    for spec in specs:
        folder = out / spec.trial
        done = _finished(folder) if spec.trial not in lost else None
        metrics = _step_metrics(folder, steps) if done is not None else {}
        for step, values in metrics.items():
            keys[step].update(dict.fromkeys(values))
        if done is None:
            status, error = "error", lost.get(spec.trial, "no output (the run was interrupted)")
        else:
            status, error = done.get("status", "error"), done.get("error", "")
        per_trial.append((spec, status, error, metrics))
    counts: dict[str, int] = {}
    for step_keys in keys.values():
        for key in step_keys:
            counts[key] = counts.get(key, 0) + 1

    def column(step: str, key: str) -> str:
        return f"{step}_{key}" if counts[key] > 1 else key

    columns = list(SUMMARY_COLUMNS)
    for step in steps:
        columns += [column(step, key) for key in keys[step]]
    rows = []
    for spec, status, error, metrics in per_trial:
        row = {
            "trial": spec.trial,
            "condition": spec.condition,
            "status": status,
            "error": error or "",
        }
        for step, values in metrics.items():
            row.update({column(step, k): v for k, v in values.items()})
        rows.append(row)
    return tuple(columns), rows


def _csv_text(columns: Sequence[str], rows: Sequence[Mapping[str, object]]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        cells = []
        for key in columns:
            value = row.get(key)
            if value is None:
                cells.append("")
            elif isinstance(value, bool):
                cells.append("true" if value else "false")
            else:
                cells.append(str(value))
        writer.writerow(cells)
    return buffer.getvalue()


def _population(specs: Sequence[TrialSpec], out: Path, statuses: Mapping[str, str]) -> dict:
    """window kind → condition → {"trials", "moment_Nm_per_kg"/"angle_deg": joint →
    (n, 101)}."""
    import numpy as np

    groups: dict[tuple[str, str], dict] = {}
    for spec in specs:
        if statuses.get(spec.trial) != "ok":
            continue
        try:
            curves = json.loads((out / spec.trial / "cycle.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if not curves.get("window"):
            continue
        by_condition = groups.setdefault(curves["window"], {})
        group = by_condition.setdefault(spec.condition, {"trials": []})
        group["trials"].append(spec.trial)
        for quantity in ("moment_Nm_per_kg", "angle_deg"):
            for joint in _JOINTS:
                group.setdefault(quantity, {}).setdefault(joint, []).append(
                    curves[quantity][joint]
                )
    for by_condition in groups.values():
        for group in by_condition.values():
            for quantity in ("moment_Nm_per_kg", "angle_deg"):
                group[quantity] = {j: np.asarray(v) for j, v in group[quantity].items()}
    return groups


_WINDOWS = {
    "stride": (
        "the stride (a right heel strike to the next)",
        "% of stride (right heel strike → next)",
    ),
    "stance": (
        "the right stance (heel strike to toe-off)",
        "% of right stance (heel strike → toe-off)",
    ),
}


def _plot_population(groups: Mapping[str, dict], kind: str, path: Path) -> Path:
    """One window kind's figure: per condition the mean (line) ± SD (band)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    figure, axes = plt.subplots(2, 3, figsize=(12.0, 6.5), sharex=True, constrained_layout=True)
    x = np.linspace(0.0, 100.0, _CYCLE_POINTS)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for index, (condition, group) in enumerate(sorted(groups.items())):
        colour = colours[index % len(colours)]
        n = len(group["trials"])
        for row, (quantity, what, unit) in enumerate(
            (("moment_Nm_per_kg", "moment", "N·m/kg"), ("angle_deg", "angle", "deg"))
        ):
            for column, joint in enumerate(_JOINTS):
                axis = axes[row, column]
                values = group[quantity][joint]
                mean = values.mean(axis=0)
                sd = values.std(axis=0, ddof=1) if n > 1 else np.zeros_like(mean)
                axis.fill_between(x, mean - sd, mean + sd, color=colour, alpha=0.25, lw=0)
                axis.plot(x, mean, color=colour, lw=1.6, label=f"{condition or '(none)'} (n={n})")
                axis.set_title(f"right {joint} {what}")
                axis.set_ylabel(f"{what} [{unit}]")
                axis.set_xlim(0.0, 100.0)
                axis.grid(alpha=0.3)
    for axis in axes[1]:
        axis.set_xlabel(_WINDOWS[kind][1])
    axes[0, 0].legend(fontsize=8, loc="best", title="condition", title_fontsize=8)
    figure.suptitle(
        f"Right leg over {_WINDOWS[kind][0]}: mean ± SD over the trials of each condition"
    )
    figure.savefig(path, dpi=110, format="png")
    plt.close(figure)
    return path


def _html(columns, rows, groups, figures: Mapping[str, str], steps) -> str:
    def cell(value: object) -> str:
        if isinstance(value, float):
            return f"{value:.4g}"
        return html.escape("" if value is None else str(value))

    n_ok = sum(r["status"] == "ok" for r in rows)
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "\n".join(
        "<tr{}>{}</tr>".format(
            "" if r["status"] == "ok" else ' class="error"',
            "".join(f"<td>{cell(r.get(c))}</td>" for c in columns),
        )
        for r in rows
    )
    sections = []
    for kind, name in figures.items():
        listed = "".join(
            f"<li>{html.escape(condition or '(no condition)')}: {len(group['trials'])}"
            f" trial{'' if len(group['trials']) == 1 else 's'}"
            f" ({html.escape(', '.join(group['trials']))})</li>"
            for condition, group in sorted(groups[kind].items())
        )
        sections.append(
            f"<h3>Over {html.escape(_WINDOWS[kind][0])}</h3>\n<ul>{listed}</ul>\n"
            f'<p><img src="{name}" alt="right leg over {kind}" style="max-width:100%"></p>'
        )
    population = "\n".join(sections) or (
        "<p>No figure: no trial has an inverse step with a right stance.</p>"
    )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>humanbody batch</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em; }}
table {{ border-collapse: collapse; font-size: 12px; }}
td, th {{ border: 1px solid #ccc; padding: 2px 5px; white-space: nowrap; }}
tr.error td {{ background: #fdd; }}
.scroll {{ overflow-x: auto; }}
</style></head><body>
<h1>humanbody batch</h1>
<p>{len(rows)} trials, {n_ok} ok, {len(rows) - n_ok} failed; steps: {", ".join(steps)}.
Table: <a href="summary.csv">summary.csv</a>; each trial's files in its folder.</p>
<h2>Population</h2>
<p>Right-leg joint moments (per kg of body mass; inverse dynamics with the measured
reactions) and joint angles (the model's, degrees), each trial resampled at 101 points
over its window: from a right heel strike to the next where the trial has both (a
stride), else over the right foot's stance (heel strike to toe-off). The two kinds of
window are drawn apart. Line: the mean over a condition's trials; band: ± one standard
deviation (none for a single trial).</p>
{population}
<h2>Trials</h2>
<div class="scroll"><table><tr>{head}</tr>
{body}
</table></div>
</body></html>
"""


def _write_summary(specs, out: Path, steps, lost) -> tuple[tuple[str, ...], list[dict]]:
    from ..io.staging import staged_file, write_text_atomic

    columns, rows = _summary_rows(specs, out, steps, lost)
    write_text_atomic(out / "summary.csv", _csv_text(columns, rows), overwrite=True)
    groups = _population(specs, out, {r["trial"]: r["status"] for r in rows})
    figures = {}
    for kind in _WINDOWS:
        name = f"summary_{kind}.png"
        if kind in groups:
            with staged_file(out / name) as temporary:
                _plot_population(groups[kind], kind, temporary)
            figures[kind] = name
        else:
            with contextlib.suppress(OSError):
                (out / name).unlink()  # an older run's, no longer true
    text = _html(columns, rows, groups, figures, steps)
    write_text_atomic(out / "summary.html", text, overwrite=True)
    return columns, rows


# --- the batch ---------------------------------------------------------------------------


def _check_steps(steps: Sequence[str] | str) -> tuple[str, ...]:
    if isinstance(steps, str):
        steps = [s.strip() for s in steps.split(",") if s.strip()]
    steps = tuple(steps)
    unknown = [s for s in steps if s not in STEPS]
    if unknown or not steps:
        raise InputError(f"steps {','.join(steps) or '(none)'}: choose among {', '.join(STEPS)}")
    if len(set(steps)) != len(steps):
        raise InputError(f"steps {','.join(steps)}: a step is given twice")
    return tuple(s for s in STEPS if s in steps)


@contextlib.contextmanager
def _dask_client(n_workers: int, scheduler: str | None) -> Iterator[object]:
    import logging

    try:
        from dask.distributed import Client, LocalCluster
    except ImportError as error:
        from ..exceptions import MissingDependencyError

        raise MissingDependencyError(
            f"humanbody batch needs Dask: pip install 'humanbody[batch]' ({error})"
        ) from None
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as error:
            raise InputError(f"no Dask scheduler at {scheduler!r}: {_one_line(error)}") from None
        with client:
            yield client
        return
    import dask

    # Workers as fast as this process: without the nanny's MALLOC_TRIM_THRESHOLD_ (glibc
    # then returns memory to the system on every large free: these numpy-heavy fits run
    # 1.2-1.4x slower, docs/batch.md) and without the profiler sampling stacks every 10 ms.
    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", default={}) or {})
    environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    settings = {
        "distributed.nanny.pre-spawn-environ": environ,
        "distributed.worker.profile.enabled": False,
    }
    with (
        dask.config.set(settings),
        LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


def run_batch(
    rows_or_manifest: Sequence[Mapping[str, object]] | str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    steps: Sequence[str] | str = DEFAULT_STEPS,
    n_workers: int = 2,
    scheduler: str | None = None,
    force: bool = False,
    retries: int = 2,
    progress: bool | None = None,
) -> BatchSummary:
    """Run the steps on every trial of a manifest, one Dask task per trial (module
    docstring), and write the summary.

    Args:
        rows_or_manifest: Manifest rows (mappings with the manifest's columns; relative
            setup paths from the working directory), a manifest CSV, or a folder of setups.
        out_dir: The output folder (created; trials already complete in it are skipped).
        steps: Among ``"inverse"``, ``"tune"``, ``"simulate"`` (or one comma-separated
            string).
        n_workers: Worker processes of the local cluster (one thread each).
        scheduler: The address of a running Dask scheduler (``tcp://host:8786``) to use
            instead of a local cluster; its workers need ``humanbody`` installed and must
            see the manifest's files and ``out_dir`` at the same paths.
        force: Recompute trials that are complete.
        retries: Times a trial is run again when its worker dies.
        progress: A progress bar on standard error (default: when it is a terminal).

    Returns:
        The summary table ([`BatchSummary`][humanbody.dataset.run.BatchSummary]).

    Raises:
        InputError: A bad manifest, steps or output folder, before any work starts.
    """
    from tqdm import tqdm

    steps = _check_steps(steps)
    if isinstance(n_workers, bool) or not isinstance(n_workers, int) or not 1 <= n_workers <= 256:
        raise InputError(f"n_workers must be an integer in 1-256, got {n_workers!r}")
    if isinstance(rows_or_manifest, str | os.PathLike):
        specs = read_manifest(rows_or_manifest)
    else:
        specs = manifest_specs(rows_or_manifest)
    if "simulate" in steps:
        for spec in specs:
            changed = sorted(set(spec.subject) - {"bsip"})
            if changed:
                raise InputError(
                    f"trial {spec.trial!r}: the simulate step runs the trial as its setup gives"
                    f" it; {', '.join(changed)} apply to inverse and tune only (drop them, or"
                    " run simulate in another batch)"
                )
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"output folder {str(out)!r} exists and is not a folder")
    if not out.parent.resolve().is_dir():
        raise InputError(f"the folder of {str(out)!r} does not exist")
    out.mkdir(exist_ok=True)
    out = out.resolve()
    todo = [s for s in specs if force or not _is_complete(out / s.trial, s, steps)]
    done = {s.trial for s in specs} - {s.trial for s in todo}
    computed: list[str] = []
    lost: dict[str, str] = {}
    if todo:
        from dask.distributed import as_completed

        with _dask_client(n_workers, scheduler) as client:
            stamp = f"{os.getpid()}-{time.time_ns()}"
            futures = {}
            for spec in todo:
                future = client.submit(
                    run_trial,
                    spec,
                    str(out),
                    steps,
                    force,
                    key=f"humanbody-trial-{spec.trial}-{stamp}",
                    pure=False,
                    retries=retries,
                )
                futures[future] = spec
            show = sys.stderr.isatty() if progress is None else progress
            try:
                with tqdm(total=len(futures), unit="trial", disable=not show) as bar:
                    for future in as_completed(futures):
                        spec = futures[future]
                        try:
                            result = future.result()
                        except Exception as error:  # the task itself was lost
                            lost[spec.trial] = f"worker: {_one_line(error)}"
                        else:
                            if result["computed"]:
                                computed.append(spec.trial)
                            else:
                                done.add(spec.trial)
                        bar.update(1)
            except BaseException:
                client.cancel(list(futures))
                raise
    columns, rows = _write_summary(specs, out, steps, lost)
    order = [s.trial for s in specs]
    return BatchSummary(
        columns=columns,
        rows=tuple(rows),
        out_dir=out,
        computed=tuple(t for t in order if t in set(computed)),
        skipped=tuple(t for t in order if t in done),
    )


def _noop(value: object = None) -> object:
    """A trivial task (the engine's round trip, ``benchmarks/batch_trials.py``)."""
    return value
