"""OpenSim storage files (.mot / .sto): read, write, select columns and time windows.

A storage file is a header, the line ``endheader``, a line of column labels (the first one
``time``) and one row of numbers per sample. Two header styles exist in the wild:

* the current one (OpenSim 2.x and later)::

      Coordinates
      version=1
      nRows=73
      nColumns=24
      inDegrees=yes
      free text...
      endheader

* the legacy SIMM / OpenSim 1.x one::

      name Coordinates
      datacolumns 24
      datarows 73
      range 0.4 1.6
      endheader

``nColumns`` and ``datacolumns`` count the time column. Columns are separated by any run
of tabs or spaces. The reader follows OpenSim's own header rules (``Storage::parseHeaders``:
the key is what precedes the first space, tab or ``=``; ``nr``/``nRows``/``datarows`` and
``nc``/``nColumns``/``datacolumns`` are synonyms) and checks far more than OpenSim does:
every row must hold one finite number per label, the counts in the header must match the
data, and time must increase strictly.

Values are kept exactly as in the file, without unit conversion:
``Storage.in_degrees``
says what the header declares. Note that OpenSim itself assumes degrees for a legacy
(version < 1) ``.mot`` file whatever its header says;
``Storage.in_degrees`` does not,
it reports the header (``False`` when the header does not say).
"""

from __future__ import annotations

import difflib
import math
import os
import re
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._validate import finite_float, readonly_array
from ..exceptions import DataError, InputError

__all__ = ["TIME_TOLERANCE_S", "Storage", "read_storage", "write_storage"]

TIME_TOLERANCE_S = 1e-9
"""Slack [s] of [`Storage.between`][humanbody.io.storage.Storage.between] at both ends: times
printed to 8 decimals (OpenSim's
``%.8f``) sit up to 5e-9 s from the instant they stand for, so a window [0.4, 1.6] must keep
the row printed ``0.40000000`` whichever way its last bit was rounded."""

_HEADER_TOKEN = "endheader"
_ROWS_KEYS = ("nr", "nRows", "datarows")
_COLUMNS_KEYS = ("nc", "nColumns", "datacolumns")
_KEY_SPLIT = re.compile(r"[ \t=]")
_DECIMAL_COMMA = re.compile(r"^[+-]?\d*,\d+(?:[eE][+-]?\d+)?$")
# Significant digits written by write_storage: 5e-10 relative rounding, below the 1e-9 that
# a round trip promises, and more than OpenSim's own %.8f for values of order 1.
_WRITE_DIGITS = 10
_MAX_LISTED_LABELS = 12


def _where(source: str) -> str:
    return f"storage file {source}" if source else "storage (built in memory)"


@dataclass(frozen=True, eq=False)
class Storage:
    """A table of samples in OpenSim's storage layout: one time column, named columns.

    Attributes:
        name: The first header line (e.g. ``"Coordinates"``), or the legacy ``name`` value.
        time_s: Sample times [s], shape (n,), strictly increasing, read-only.
        labels: Column labels without the time column, unique, without whitespace.
        values: Samples, shape (n, len(labels)), finite, read-only, in the file's units (no
            conversion: angles stay in degrees when `in_degrees` is true).
        in_degrees: What the header declares (``inDegrees=yes``); ``False`` when it is silent.
        source: The file path, or ``""`` for a storage built in memory.
    """

    name: str
    time_s: np.ndarray
    labels: tuple[str, ...]
    values: np.ndarray
    in_degrees: bool = False
    source: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or "\n" in self.name or "\r" in self.name:
            raise InputError(f"name must be a one-line string, got {self.name!r}")
        if not isinstance(self.source, str):
            raise InputError(f"source must be a string (a path or ''), got {self.source!r}")
        if not isinstance(self.in_degrees, (bool, np.bool_)):
            raise InputError(f"in_degrees must be True or False, got {self.in_degrees!r}")
        object.__setattr__(self, "in_degrees", bool(self.in_degrees))
        try:
            time_s = np.asarray(self.time_s, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"time_s must be an array of numbers, got {self.time_s!r}") from None
        if time_s.ndim != 1 or time_s.size == 0:
            raise InputError(f"time_s must have shape (n,) with n >= 1, got {time_s.shape}")
        if not np.all(np.isfinite(time_s)):
            raise InputError("time_s must contain only finite numbers (no NaN or inf)")
        steps = np.diff(time_s)
        if np.any(steps <= 0.0):
            i = int(np.argmax(steps <= 0.0))
            raise InputError(
                f"time_s must increase strictly; sample {i + 1} is at {time_s[i + 1]!r} s"
                f" after sample {i} at {time_s[i]!r} s"
            )
        labels = tuple(self.labels) if not isinstance(self.labels, str) else (self.labels,)
        for label in labels:
            if not isinstance(label, str) or not label or re.search(r"\s", label):
                raise InputError(
                    f"labels must be non-empty strings without whitespace, got {label!r}"
                )
        if "time" in labels:
            raise InputError("labels must not include 'time': the time column is time_s")
        _check_unique(labels, lambda message: InputError(f"labels: {message}"))
        try:
            values = np.asarray(self.values, dtype=float)
        except (TypeError, ValueError):
            raise InputError("values must be an array of numbers") from None
        if values.ndim == 1 and len(labels) == 1:
            values = values[:, None]
        if values.shape != (time_s.size, len(labels)):
            raise InputError(
                f"values must have shape (n, len(labels)) = ({time_s.size}, {len(labels)}),"
                f" got {values.shape}"
            )
        if not np.all(np.isfinite(values)):
            raise InputError("values must contain only finite numbers (no NaN or inf)")
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "time_s", readonly_array(time_s))
        object.__setattr__(self, "values", readonly_array(values))

    @property
    def n_rows(self) -> int:
        """Number of samples (rows)."""
        return int(self.time_s.size)

    def has(self, label: str) -> bool:
        """Whether a column named ``label`` exists (exact, case-sensitive match)."""
        return label in self.labels

    def column(self, label: str) -> np.ndarray:
        """The samples of one column, shape (n,), read-only, in the file's units.

        Raises:
            DataError: No column has that label; the message names the file, the label, the
                closest labels and (if few) all labels.
        """
        try:
            index = self.labels.index(label)
        except ValueError:
            close = difflib.get_close_matches(str(label), self.labels, n=3, cutoff=0.6)
            hint = f"; close matches: {', '.join(close)}" if close else ""
            if len(self.labels) <= _MAX_LISTED_LABELS:
                listed = f"; its columns are {', '.join(self.labels)}"
            else:
                listed = f"; it has {len(self.labels)} columns"
            raise DataError(
                f"{_where(self.source)} has no column {label!r}{hint}{listed}"
            ) from None
        return self.values[:, index]

    def between(self, start_s: float, end_s: float) -> Storage:
        """The rows with ``start_s <= t <= end_s`` (each end widened by
        [`TIME_TOLERANCE_S`][humanbody.io.storage.TIME_TOLERANCE_S]).

        Args:
            start_s: First time to keep [s].
            end_s: Last time to keep [s], >= ``start_s``.

        Raises:
            InputError: The bounds are not numbers, are reversed, or keep no row.
        """
        start = finite_float("start_s", start_s)
        end = finite_float("end_s", end_s)
        if end < start:
            raise InputError(f"end_s ({end!r} s) must be >= start_s ({start!r} s)")
        keep = (self.time_s >= start - TIME_TOLERANCE_S) & (self.time_s <= end + TIME_TOLERANCE_S)
        if not np.any(keep):
            raise InputError(
                f"no row of {_where(self.source)} lies between {start:g} s and {end:g} s;"
                f" its time runs from {self.time_s[0]:g} s to {self.time_s[-1]:g} s"
            )
        return Storage(
            name=self.name,
            time_s=self.time_s[keep],
            labels=self.labels,
            values=self.values[keep],
            in_degrees=self.in_degrees,
            source=self.source,
        )


def _check_unique(labels: Sequence[str], error, offset: int = 0) -> None:
    seen: dict[str, int] = {}
    for i, label in enumerate(labels):
        if label in seen:
            raise error(
                f"duplicate label {label!r} in columns {seen[label] + 1 + offset}"
                f" and {i + 1 + offset}; labels must be unique"
            )
        seen[label] = i


# ---------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------


def _header_int(path: str, line_no: int, key: str, text: str) -> int:
    tokens = text.split()
    try:
        return int(tokens[0]) if tokens else int(text)
    except ValueError:
        raise DataError(
            f"storage file {path}, line {line_no}: {key} must be a whole number, got {text!r}"
        ) from None


def _bad_number(path: str, line_no: int, label: str, token: str) -> DataError:
    where = f"storage file {path}, line {line_no}, column {label!r}"
    if _DECIMAL_COMMA.match(token):
        return DataError(
            f"{where}: {token!r} has a decimal comma; write numbers with a decimal point"
            f" ({token.replace(',', '.')!r})"
        )
    try:
        number = float(token)
    except ValueError:
        return DataError(f"{where}: {token!r} is not a number")
    kind = "NaN" if math.isnan(number) else "infinite"
    return DataError(f"{where}: {token!r} is {kind}; every value must be a finite number")


@dataclass(frozen=True)
class _Header:
    """What a storage file's header declares, with the lines that declared it."""

    name: str
    in_degrees: bool
    n_rows: tuple[int, int] | None  # (value, line number)
    n_columns: tuple[int, int] | None
    end_index: int  # the index of the ``endheader`` line


def _read_lines(file: Path) -> list[str]:
    """The file's lines, after checking it exists, is a file and is UTF-8 text."""
    name_of_file = str(file)
    if not file.exists():
        raise InputError(f"storage file {name_of_file} does not exist")
    if not file.is_file():
        raise InputError(f"storage file {name_of_file} is not a file")
    try:
        text = file.read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError as error:
        raise DataError(
            f"storage file {name_of_file} is not UTF-8 text (byte {error.start}); is it a"
            " binary file?"
        ) from None
    except OSError as error:
        raise InputError(f"cannot read storage file {name_of_file}: {error.strerror}") from None
    if not text.strip():
        raise DataError(f"storage file {name_of_file} is empty")
    return text.splitlines()


def _parse_header(name_of_file: str, lines: list[str]) -> _Header:
    """The header up to ``endheader``: both OpenSim's current and legacy keys."""
    name = ""
    name_from_key = False
    first = True
    n_rows_declared: tuple[int, int] | None = None
    n_columns_declared: tuple[int, int] | None = None
    in_degrees = False
    version: int | None = None
    angles_line: bool | None = None
    for index, raw in enumerate(lines):
        line = raw.strip()
        if not line:
            continue
        line_no = index + 1
        split = _KEY_SPLIT.search(line)
        key = line[: split.start()] if split else line
        rest = line[split.start() :].lstrip(" \t=").strip() if split else ""
        if key == _HEADER_TOKEN:
            if version is None and angles_line is not None:
                in_degrees = angles_line  # OpenSim honours it only in unversioned files
            return _Header(name, in_degrees, n_rows_declared, n_columns_declared, index)
        if key == "name":
            name, name_from_key = rest, True
        elif key in _ROWS_KEYS:
            n_rows_declared = (_header_int(name_of_file, line_no, key, rest), line_no)
        elif key in _COLUMNS_KEYS:
            n_columns_declared = (_header_int(name_of_file, line_no, key, rest), line_no)
        elif key == "version":
            version = _header_int(name_of_file, line_no, key, rest)
        elif key == "inDegrees":
            in_degrees = _yes_or_no(name_of_file, line_no, rest)
        elif line == "Angles are in degrees.":
            angles_line = True
        elif line == "Angles are in radians.":
            angles_line = False
        elif first and not name_from_key:
            name = line
        first = False
    raise DataError(
        f"storage file {name_of_file} has no line 'endheader'; the header of an OpenSim"
        " storage file must end with it"
    )


def _yes_or_no(name_of_file: str, line_no: int, answer: str) -> bool:
    if answer.lower() not in ("yes", "y", "no", "n"):
        raise DataError(
            f"storage file {name_of_file}, line {line_no}: inDegrees must be yes or"
            f" no, got {answer!r}"
        )
    return answer.lower() in ("yes", "y")


def _parse_labels(name_of_file: str, lines: list[str], header: _Header) -> tuple[list[str], int]:
    """The column labels after the header (``time`` first) and their line number."""
    index = header.end_index + 1
    while index < len(lines) and not lines[index].strip():
        index += 1
    if index >= len(lines):
        raise DataError(
            f"storage file {name_of_file} has no column labels after 'endheader'"
            f" (line {header.end_index + 1})"
        )
    labels_line_no = index + 1
    all_labels = lines[index].split()
    if all_labels[0] != "time":
        raise DataError(
            f"storage file {name_of_file}, line {labels_line_no}: the first column label must"
            f" be 'time', got {all_labels[0]!r}"
        )

    def duplicate(message: str) -> DataError:
        return DataError(f"storage file {name_of_file}, line {labels_line_no}: {message}")

    _check_unique(all_labels, duplicate, offset=0)
    if header.n_columns is not None and header.n_columns[0] != len(all_labels):
        value, line_no = header.n_columns
        raise DataError(
            f"storage file {name_of_file}, line {line_no}: the header declares {value} columns"
            f" (time included) but line {labels_line_no} has {len(all_labels)} labels"
        )
    return all_labels, labels_line_no


def _parse_rows(
    name_of_file: str, lines: list[str], all_labels: list[str], labels_line_no: int
) -> tuple[np.ndarray, list[int]]:
    """The data rows as one finite float table, and the line number of each row."""
    n_columns = len(all_labels)
    tokens_of_rows: list[list[str]] = []
    row_lines: list[int] = []
    for index in range(labels_line_no, len(lines)):
        tokens = lines[index].split()
        if not tokens:
            continue
        if len(tokens) != n_columns:
            is_last = not any(s.strip() for s in lines[index + 1 :])
            fewer = len(tokens) < n_columns
            hint = " (truncated file?)" if fewer and is_last else ""
            raise DataError(
                f"storage file {name_of_file}, line {index + 1}: {len(tokens)} values but"
                f" {n_columns} labels (time included){hint}"
            )
        tokens_of_rows.append(tokens)
        row_lines.append(index + 1)
    try:
        # All numbers converted at once (in C); a failure is located row by row below.
        table = np.array(tokens_of_rows, dtype=float).reshape(len(tokens_of_rows), n_columns)
    except ValueError:
        table = None
    if table is None or not np.all(np.isfinite(table)):
        for tokens, line_no in zip(tokens_of_rows, row_lines, strict=True):
            for token, label in zip(tokens, all_labels, strict=True):
                try:
                    ok = math.isfinite(float(token))
                except ValueError:
                    ok = False
                if not ok:
                    raise _bad_number(name_of_file, line_no, label, token)
    if not tokens_of_rows:
        raise DataError(
            f"storage file {name_of_file} has no data rows after the labels"
            f" (line {labels_line_no})"
        )
    return table, row_lines


def read_storage(path: str | os.PathLike[str]) -> Storage:
    """Read an OpenSim storage file (.mot or .sto), current or legacy header.

    Args:
        path: The file.

    Returns:
        The storage, values exactly as written in the file (no unit conversion).

    Raises:
        InputError: The path does not exist or is not a file.
        DataError: The file is empty or malformed: no ``endheader``; no labels or a first
            label other than ``time``; duplicate labels; a row with fewer or more numbers than
            labels; a NaN, inf, text or decimal comma where a number must be; ``nRows`` /
            ``datarows`` or ``nColumns`` / ``datacolumns`` disagreeing with the data; time not
            strictly increasing; no data rows. Each message names the file and the line
            (1-based) or column.
    """
    file = Path(path)
    name_of_file = str(file)
    lines = _read_lines(file)
    header = _parse_header(name_of_file, lines)
    all_labels, labels_line_no = _parse_labels(name_of_file, lines, header)
    table, row_lines = _parse_rows(name_of_file, lines, all_labels, labels_line_no)
    if header.n_rows is not None and header.n_rows[0] != len(table):
        value, line_no = header.n_rows
        raise DataError(
            f"storage file {name_of_file}, line {line_no}: the header declares {value} rows"
            f" but the file has {len(table)} data rows (lines {row_lines[0]}-{row_lines[-1]})"
        )
    time_s = table[:, 0]
    steps = np.diff(time_s)
    if np.any(steps <= 0.0):
        i = int(np.argmax(steps <= 0.0))
        raise DataError(
            f"storage file {name_of_file}: time must increase strictly, but line"
            f" {row_lines[i + 1]} (t = {time_s[i + 1]!r} s) does not come after line"
            f" {row_lines[i]} (t = {time_s[i]!r} s)"
        )
    return Storage(
        name=header.name,
        time_s=time_s,
        labels=tuple(all_labels[1:]),
        values=table[:, 1:],
        in_degrees=header.in_degrees,
        source=name_of_file,
    )


# ---------------------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------------------


def _format_times(time_s: np.ndarray) -> list[str]:
    """Times with 10 significant digits, or 17 when 10 would merge two samples."""
    text = [f"{t:.{_WRITE_DIGITS}g}" for t in time_s]
    if np.all(np.diff(np.array([float(t) for t in text])) > 0.0):
        return text
    return [f"{t:.17g}" for t in time_s]


def write_storage(
    path: str | os.PathLike[str], storage: Storage, *, overwrite: bool = False
) -> Path:
    """Write a storage file in OpenSim's current header style, atomically.

    The header is the name line, ``version=1``, ``nRows``, ``nColumns`` (time included),
    ``inDegrees`` and ``endheader``; then the tab-separated labels and rows, each number with
    10 significant digits (5e-10 relative rounding; times get 17 digits if 10 would merge
    two samples). The text goes to a temporary file in the same folder which then replaces
    ``path`` in one step (``os.replace``), so a reader never sees half a file; on any
    failure, KeyboardInterrupt included, the temporary file is removed. A new file gets mode
    0644; an overwritten one keeps its mode.

    Args:
        path: Destination (.sto or .mot).
        storage: The table; its ``name`` must not be empty (OpenSim reads the first header
            line as the name).
        overwrite: Replace an existing file.

    Returns:
        The path written.

    Raises:
        InputError: ``storage`` is not a [`Storage`][humanbody.io.storage.Storage] or has an empty
            name; ``path``
            exists and ``overwrite`` is false, or is a folder; the file cannot be written
            (the message names the path and the system's reason).

    Examples:
        A written table reads back with the same labels and values:

        >>> import tempfile, pathlib
        >>> import numpy as np
        >>> table = Storage("Coordinates", np.array([0.0, 0.01]), ("knee_angle_r",),
        ...                 np.array([[5.0], [6.5]]), in_degrees=True)
        >>> path = pathlib.Path(tempfile.mkdtemp()) / "knee.mot"
        >>> back = read_storage(write_storage(path, table))
        >>> back.labels, back.values[:, 0].tolist(), back.in_degrees
        (('knee_angle_r',), [5.0, 6.5], True)
    """
    if not isinstance(storage, Storage):
        raise InputError(f"storage must be a Storage, got {type(storage).__name__}")
    if not storage.name.strip():
        raise InputError(
            "storage.name must not be empty: OpenSim reads the first header line as the name"
        )
    target = Path(path)
    if target.is_dir():
        raise InputError(f"cannot write storage file {target}: it is a folder")
    if target.exists() and not overwrite:
        raise InputError(
            f"storage file {target} exists; pass overwrite=True (on the command line --force)"
            " to replace it"
        )
    mode = (target.stat().st_mode & 0o7777) if target.exists() else 0o644

    header = [
        storage.name.strip(),
        "version=1",
        f"nRows={storage.n_rows}",
        f"nColumns={len(storage.labels) + 1}",
        f"inDegrees={'yes' if storage.in_degrees else 'no'}",
        _HEADER_TOKEN,
        "\t".join(("time", *storage.labels)),
    ]
    times = _format_times(storage.time_s)

    folder = target.parent if str(target.parent) else Path(".")
    temporary: str | None = None
    try:
        descriptor, temporary = tempfile.mkstemp(
            prefix=f".{target.name}.", suffix=".tmp", dir=folder
        )
        with os.fdopen(descriptor, "w", encoding="utf-8", newline="\n") as stream:
            stream.write("\n".join(header) + "\n")
            for t, row in zip(times, storage.values, strict=True):
                stream.write(t + "\t" + "\t".join(f"{x:.{_WRITE_DIGITS}g}" for x in row) + "\n")
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(temporary, mode)
        os.replace(temporary, target)
        temporary = None
    except OSError as error:
        reason = error.strerror or str(error)
        raise InputError(f"cannot write storage file {target}: {reason}") from None
    finally:
        if temporary is not None:
            try:
                os.unlink(temporary)
            except OSError:
                pass
    return target
