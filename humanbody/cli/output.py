"""What ``humanbody inverse`` and ``tune`` share around their stage: the output files checked
before any work, and the document printed (one JSON object, or a table).

Examples:
    >>> print_document({"metrics": {"hip_moment_r": 0.99123}}, False, {"metrics": "metrics"})
    metrics
      hip_moment_r                       0.99123
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..exceptions import InputError

__all__ = ["check_output_files", "plot_folder", "print_document"]


def _table(sections: Sequence[tuple[str, Mapping[str, object]]]) -> str:
    lines = []
    for title, values in sections:
        lines.append(title)
        for key, value in values.items():
            if isinstance(value, float):
                text = f"{value:.6g}"
            elif isinstance(value, Mapping):
                text = ", ".join(f"{k} {v:.4g}" for k, v in value.items())
            else:
                text = str(value)
            lines.append(f"  {key:<34} {text}")
    return "\n".join(lines)


def print_document(document: Mapping, as_json: bool, titles: Mapping[str, str]) -> None:
    """Print a stage's (rounded) document: as JSON, or the sections named in ``titles``
    (key → title; a list section, the trade-off, one table per entry)."""
    if as_json:
        print(json.dumps(document, indent=2))
        return
    sections = []
    for key, title in titles.items():
        value = document.get(key)
        if isinstance(value, dict):
            sections.append((title, value))
        elif isinstance(value, list):
            for entry in value:
                sections.append(
                    (f"{title}, moment weight {entry['moment_weight']}", entry["metrics"])
                )
    print(_table(sections))


def plot_folder(path: str | None) -> Path | None:
    """The ``--plots`` folder, which must exist (``None`` when not given)."""
    if path is None:
        return None
    folder = Path(path)
    if not folder.is_dir():
        raise InputError(f"--plots folder {path!r} does not exist")
    return folder


def check_output_files(args: argparse.Namespace, options: Sequence[str]) -> None:
    """Refuse, before any work, an output file that exists (without ``--force``), is a
    folder, or whose folder does not exist: the message names the option."""
    for option in options:
        path = getattr(args, option.lstrip("-").replace("-", "_"))
        if path is None:
            continue
        target = Path(path)
        if target.is_dir():
            raise InputError(f"{option} {path!r} is a folder; give a file name")
        if target.exists() and not args.force:
            raise InputError(f"{option} {path!r} exists; pass --force to replace it")
        if not target.parent.is_dir():
            raise InputError(
                f"{option} {path!r}: the folder {str(target.parent)!r} does not exist"
            )
