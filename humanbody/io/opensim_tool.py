"""OpenSim's own inverse dynamics, run from Python on an OpenSim setup file.

[`run_opensim_inverse_dynamics`][humanbody.io.opensim_tool.run_opensim_inverse_dynamics] runs
``opensim.InverseDynamicsTool`` on a setup .xml
exactly as OpenSim would, except for where it writes: the results go to a temporary
directory (or a ``work_dir`` the caller chooses), never next to the setup file. The
generalized forces are read back into plain numpy arrays.

Paths in the setup: OpenSim 4.6's InverseDynamicsTool resolves the relative ``model_file``,
``coordinates_file`` and ``external_loads_file`` against the *current working directory*,
not the setup's folder (run from elsewhere, it fails with "Cannot open file
subject01_simbody.osim"). This module therefore sets them on the tool as absolute paths
relative to the setup file's folder, so the result does not depend on the working
directory and no ``chdir`` is needed. The data file named inside the ExternalLoads .xml is
resolved by OpenSim relative to that .xml, as usual.

Console: OpenSim prints a model summary on standard output whatever the log level and its
errors on standard error. Both are captured at the file-descriptor level while the tool
runs (other threads' output to those descriptors is captured too) and quoted in the
error when the run fails. OpenSim's lazy ``opensim.log`` file in the working directory is
switched off for the process (``opensim.Logger.removeFileSink()``), so a run leaves no file
behind; call ``opensim.Logger.addFileSink()`` to have it back.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._validate import finite_array, nonnegative_float
from ..exceptions import DataError, InputError, ModelError
from .opensim_model import _import_opensim, _quiet_opensim

__all__ = ["OpenSimInverseDynamics", "run_opensim_inverse_dynamics"]


@dataclass(frozen=True, eq=False)
class OpenSimInverseDynamics:
    """Generalized forces computed by OpenSim's InverseDynamicsTool.

    Attributes:
        time_s: Times of the rows [s], shape (n,); read-only.
        labels: Column labels as OpenSim writes them (``hip_flexion_r_moment``,
            ``pelvis_tx_force``, ...), time excluded.
        values: Generalized forces, shape (n, len(labels)): [N·m] for ``_moment`` columns
            (rotational coordinates), [N] for ``_force`` columns; read-only.
        wall_s: Wall time of ``InverseDynamicsTool.run()`` alone [s].
        sto_path: The output .sto when it was kept in the caller's ``work_dir``; ``None``
            when it was written to a temporary directory that is gone.
    """

    time_s: np.ndarray
    labels: tuple[str, ...]
    values: np.ndarray
    wall_s: float
    sto_path: str | None = None

    def __post_init__(self) -> None:
        time_s = finite_array("time_s", self.time_s, (None,))
        labels = tuple(self.labels)
        if not all(isinstance(label, str) and label for label in labels):
            raise InputError(f"labels must be non-empty names (str), got {labels!r}")
        duplicates = sorted({label for label in labels if labels.count(label) > 1})
        if duplicates:
            raise InputError(f"labels lists {duplicates} more than once")
        values = finite_array("values", self.values, (time_s.shape[0], len(labels)))
        for name, array in (("time_s", time_s), ("values", values)):
            array = np.array(array, dtype=float, copy=True)
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "wall_s", nonnegative_float("wall_s", self.wall_s, "s"))
        if self.sto_path is not None:
            object.__setattr__(self, "sto_path", str(self.sto_path))

    @property
    def n_frames(self) -> int:
        """Number of rows."""
        return int(self.time_s.shape[0])

    def column(self, label: str) -> np.ndarray:
        """One generalized force over time [N·m or N], shape (n,); read-only.

        Raises:
            InputError: ``label`` is not one of `labels`.
        """
        if label not in self.labels:
            raise InputError(f"no column {label!r}; the columns are {list(self.labels)}")
        return self.values[:, self.labels.index(label)]


def _read_storage(path: Path) -> tuple[np.ndarray, tuple[str, ...], np.ndarray]:
    """Read an OpenSim .sto/.mot text table (header, ``endheader``, labels, rows); kept
    private and self-contained so this module needs no other humanbody reader.

    Args:
        path: The file.

    Returns:
        ``(time_s, labels, values)``: the first column [s] (n,), the other labels, and the
        other columns (n, k), in the file's units.

    Raises:
        DataError: The file is missing ``endheader``, its first column is not ``time``, or a
            row has the wrong number of numbers.
    """
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"cannot read OpenSim table {path}: {exc}") from None
    try:
        end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    except StopIteration:
        raise DataError(f"{path} has no 'endheader' line; it is not an OpenSim table") from None
    if end + 1 >= len(lines):
        raise DataError(f"{path} has no column labels after 'endheader'")
    labels = tuple(lines[end + 1].split())
    if not labels or labels[0].lower() != "time":
        raise DataError(f"{path}: the first column must be 'time', got {labels[:1]}")
    rows = []
    for number, line in enumerate(lines[end + 2 :], start=end + 3):
        if not line.strip():
            continue
        fields = line.split()
        if len(fields) != len(labels):
            raise DataError(
                f"{path} line {number} has {len(fields)} numbers for {len(labels)} columns"
            )
        try:
            rows.append([float(field) for field in fields])
        except ValueError:
            raise DataError(f"{path} line {number} holds a value that is not a number") from None
    table = np.array(rows, dtype=float).reshape(len(rows), len(labels))
    if not np.all(np.isfinite(table)):
        raise DataError(f"{path} holds NaN or infinite values")
    return table[:, 0], labels[1:], table[:, 1:]


@contextlib.contextmanager
def _captured_output(log_path: Path) -> Iterator[None]:
    """Send file descriptors 1 and 2 (C and Python) to ``log_path`` inside the block."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    try:
        with open(log_path, "wb") as sink:
            for fd in saved:
                os.dup2(sink.fileno(), fd)
            try:
                yield
            finally:
                _flush_c_streams()
                sys.stdout.flush()
                sys.stderr.flush()
                for fd, copy in saved.items():
                    os.dup2(copy, fd)
    finally:
        for copy in saved.values():
            os.close(copy)


def _flush_c_streams() -> None:
    """fflush(NULL): push what the C library buffered to the captured descriptors."""
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # pragma: no cover - no C runtime by name
        pass


def _resolve(base: Path, name: str) -> Path:
    path = Path(name.strip())
    return path if path.is_absolute() else base / path


def run_opensim_inverse_dynamics(
    setup_path: str | os.PathLike[str], *, work_dir: str | os.PathLike[str] | None = None
) -> OpenSimInverseDynamics:
    """Run OpenSim's InverseDynamicsTool on a setup file and read its generalized forces.

    The setup's model, coordinates and external-loads files are resolved relative to the
    setup file's folder (whatever the current directory). Everything else in the setup
    (time range, low-pass cut-off, forces excluded) is used as it is.

    Args:
        setup_path: An InverseDynamicsTool setup .xml.
        work_dir: Folder to write the output .sto to (and keep it there). By default a
            temporary directory is used and deleted afterwards. It may not be the setup's
            own folder.

    Returns:
        The generalized forces as OpenSim wrote them, and the wall time of ``run()``.

    Raises:
        MissingDependencyError: ``opensim`` is not installed.
        InputError: ``setup_path`` does not exist, or ``work_dir`` is the setup's folder or
            not a directory.
        ModelError: The setup's model file does not exist.
        DataError: OpenSim cannot read the setup, a data file it names is missing, the run
            fails (OpenSim's messages are quoted), or its output cannot be read.
    """
    setup = Path(setup_path).resolve()
    if not setup.is_file():
        raise InputError(f"setup_path {setup_path} does not exist or is not a file")
    try:
        root = ET.parse(setup).getroot()
    except (ET.ParseError, OSError) as exc:
        raise DataError(f"{setup} is not an XML file OpenSim could read: {exc}") from None
    if root.tag != "InverseDynamicsTool" and root.find("InverseDynamicsTool") is None:
        raise DataError(f"{setup} holds no <InverseDynamicsTool> (root element <{root.tag}>)")
    base = setup.parent
    keep_dir: Path | None = None
    if work_dir is not None:
        keep_dir = Path(work_dir).resolve()
        if not keep_dir.is_dir():
            raise InputError(f"work_dir {work_dir} is not an existing directory")
        if keep_dir == base:
            raise InputError(
                f"work_dir {work_dir} is the setup's own folder; results must go elsewhere"
            )

    opensim = _import_opensim("run_opensim_inverse_dynamics")
    with _quiet_opensim(opensim), tempfile.TemporaryDirectory(prefix="humanbody_id_") as tmp:
        opensim.Logger.removeFileSink()  # no opensim.log in the working directory
        tmp_dir = Path(tmp)
        log_path = tmp_dir / "opensim_console.txt"
        with _captured_output(log_path):
            try:
                tool = opensim.InverseDynamicsTool(str(setup))
            except RuntimeError:
                tool = None
        if tool is None:
            raise DataError(
                f"OpenSim cannot read {setup} as an InverseDynamicsTool setup: " + _tail(log_path)
            )
        model_name = tool.getModelFileName().strip()
        if not model_name or model_name.lower() == "unassigned":
            raise DataError(f"{setup} names no model_file")
        model_file = _resolve(base, model_name)
        if not model_file.is_file():
            raise ModelError(f"the model file {model_file} named by {setup} does not exist")
        tool.setModelFileName(str(model_file))
        for label, getter, setter in (
            ("coordinates_file", tool.getCoordinatesFileName, tool.setCoordinatesFileName),
            ("external_loads_file", tool.getExternalLoadsFileName, tool.setExternalLoadsFileName),
        ):
            name = getter().strip()
            if not name or name.lower() == "unassigned":
                continue
            resolved = _resolve(base, name)
            if not resolved.is_file():
                raise DataError(f"the {label} {resolved} named by {setup} does not exist")
            setter(str(resolved))
        out_dir = keep_dir if keep_dir is not None else tmp_dir / "results"
        out_dir.mkdir(exist_ok=True)
        output_name = Path(tool.getOutputGenForceFileName().strip() or "inverse_dynamics.sto").name
        tool.setResultsDir(str(out_dir))
        tool.setOutputGenForceFileName(output_name)

        with _captured_output(log_path):
            start = time.perf_counter()
            try:
                ok = bool(tool.run())
            except RuntimeError:
                ok = False
            wall_s = time.perf_counter() - start
        if not ok:
            raise DataError(f"OpenSim's InverseDynamicsTool failed on {setup}: {_tail(log_path)}")
        sto = out_dir / output_name
        if not sto.is_file():
            raise DataError(f"OpenSim's InverseDynamicsTool wrote no {output_name} for {setup}")
        time_s, labels, values = _read_storage(sto)
        if keep_dir is None:
            shutil.rmtree(out_dir, ignore_errors=True)
    return OpenSimInverseDynamics(
        time_s=time_s,
        labels=labels,
        values=values,
        wall_s=wall_s,
        sto_path=str(sto) if keep_dir is not None else None,
    )


def _tail(log_path: Path, n_chars: int = 1500) -> str:
    """The end of OpenSim's captured console output, on one line."""
    try:
        text = log_path.read_text(errors="replace")
    except OSError:
        return "(no OpenSim output captured)"
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    errors = [line for line in lines if "error" in line.lower() or "exception" in line.lower()]
    text = " | ".join(errors or lines)
    return text[-n_chars:] if text else "(OpenSim printed nothing)"
