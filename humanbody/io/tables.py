"""Per-frame tables of results, written atomically (a temporary file in the same folder,
renamed when complete, so an interruption or a full disk leaves no partial file)."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

import numpy as np

from ..exceptions import InputError

__all__ = ["INVERSE_CSV_COLUMNS", "write_inverse_csv", "write_text_atomic"]

#: Columns of the inverse-dynamics table. Torques in the model's convention: about +Z,
#: parent on child, which is Winter's (1990, A.5) moment on the distal segment, CCW +.
INVERSE_CSV_COLUMNS = (
    "time_s",
    "cycle_pct",
    "right_grf_x_N",
    "right_grf_y_N",
    "right_cop_x_m",
    "left_grf_x_N",
    "left_grf_y_N",
    "left_cop_x_m",
    "right_hip_torque_Nm",
    "right_knee_torque_Nm",
    "right_ankle_torque_Nm",
    "left_hip_torque_Nm",
    "left_knee_torque_Nm",
    "left_ankle_torque_Nm",
    "root_residual_x_N",
    "root_residual_y_N",
    "root_residual_z_Nm",
)


def write_text_atomic(path: str | os.PathLike[str], text: str, *, overwrite: bool = False) -> Path:
    """Write ``text`` to ``path`` through a temporary file renamed into place.

    Raises:
        InputError: The path exists (without ``overwrite``), its folder does not, or the
            write fails (the message names the path and the system's reason).
    """
    target = Path(path)
    if target.is_dir():
        raise InputError(f"{str(target)!r} is a folder; give a file name")
    if target.exists() and not overwrite:
        raise InputError(f"{str(target)!r} exists; pass --force to replace it")
    if not target.parent.is_dir():
        raise InputError(f"the folder of {str(target)!r} does not exist")
    temporary = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        temporary.write_text(text, encoding="utf-8")
        os.replace(temporary, target)
    except OSError as error:
        raise InputError(f"{str(target)!r} cannot be written: {error.strerror}") from None
    finally:
        if temporary.exists():
            temporary.unlink()
    return target


def write_inverse_csv(path: str | os.PathLike[str], result, *, overwrite: bool = False) -> Path:
    """The per-frame table of an inverse-dynamics result (:data:`INVERSE_CSV_COLUMNS`); an
    empty cell where the centre of pressure is undefined (foot unloaded)."""
    columns = [
        result.time_s,
        result.cycle_pct,
        *(
            series
            for side in ("right", "left")
            for series in (
                result.grf_in_world_N[side][:, 0],
                result.grf_in_world_N[side][:, 1],
                result.cop_x_m[side],
            )
        ),
        *(
            result.joint_torque_Nm[f"{side}_{joint}"]
            for side in ("right", "left")
            for joint in ("hip", "knee", "ankle")
        ),
        result.root_residual_force_in_world_N[:, 0],
        result.root_residual_force_in_world_N[:, 1],
        result.root_residual_moment_Nm,
    ]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(INVERSE_CSV_COLUMNS)
    for row in np.column_stack(columns):
        writer.writerow(["" if not np.isfinite(v) else f"{v:.9g}" for v in row])
    return write_text_atomic(path, buffer.getvalue(), overwrite=overwrite)
