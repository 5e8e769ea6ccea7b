"""The manifest of a batch: its trials, checked before any work.

A manifest is a CSV file ([`read_manifest`][humanbody.dataset.manifest.read_manifest]), rows
given from Python ([`manifest_specs`][humanbody.dataset.manifest.manifest_specs]) or a folder
searched for setups ([`find_setups`][humanbody.dataset.manifest.find_setups]); each row
becomes a [`TrialSpec`][humanbody.dataset.manifest.TrialSpec], and
[`load_trial`][humanbody.dataset.manifest.load_trial] loads its trial.

Columns: ``trial`` (a unique id: letters, digits, ``_ - .``, ``/`` for a sub-folder),
``setup`` (an OpenSim InverseDynamicsTool setup, relative to the manifest, or ``winter`` for
Winter's packaged stride), optional ``condition``, and the subject fields in
[`SUBJECT_FIELDS`][humanbody.dataset.manifest.SUBJECT_FIELDS]: ``body_mass_kg`` replaces the
trial's mass (the model's inertials follow; the Subject checks it is plausible for the
trial's stature), ``bsip`` the segment parameters, ``sex`` and ``height_m`` (a setup only:
Winter's subject is measured) the Dumas table and the stature
([`load_opensim_trial`][humanbody.io.opensim_trial.load_opensim_trial]'s arguments). A
folder as manifest: every ``*.xml`` under it that is an InverseDynamicsTool setup, the id
its relative path without ``.xml``.

Examples:
    >>> specs = manifest_specs([{"trial": "w", "setup": "winter", "body_mass_kg": "70"}])
    >>> specs[0].trial, specs[0].setup, dict(specs[0].subject)
    ('w', 'winter', {'body_mass_kg': 70.0})
"""

from __future__ import annotations

import csv
import dataclasses
import difflib
import io
import itertools
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..exceptions import InputError

__all__ = [
    "MANIFEST_COLUMNS",
    "SUBJECT_FIELDS",
    "SUMMARY_FILES",
    "WINTER",
    "TrialSpec",
    "find_setups",
    "load_trial",
    "manifest_specs",
    "read_manifest",
]

SUBJECT_FIELDS = ("body_mass_kg", "height_m", "sex", "bsip")
"""Subject fields a manifest may give."""
MANIFEST_COLUMNS = ("trial", "setup", "condition", *SUBJECT_FIELDS)
"""Every column a manifest may have."""
WINTER = "winter"
"""The setup that names Winter's packaged stride."""
SUMMARY_FILES = ("summary.csv", "summary.html", "summary_stride.png", "summary_stance.png")
"""The batch's own files in its output folder: names no trial id may take."""
_ID = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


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


def _check_id(trial: str, where: str) -> str:
    parts = trial.split("/")
    if not trial or not all(_ID.fullmatch(p) for p in parts):
        raise InputError(
            f"{where}: trial id {trial!r} must be letters, digits, '_', '-' or '.' (not first),"
            " with '/' between sub-folders"
        )
    if trial in SUMMARY_FILES:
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
    folder searched for setups ([`find_setups`][humanbody.dataset.manifest.find_setups]).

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
