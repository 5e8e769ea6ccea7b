"""Per-frame tables of results, written atomically (a temporary file in the same folder,
renamed when complete, so an interruption or a full disk leaves no partial file)."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from .staging import write_text_atomic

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


def write_inverse_csv(path: str | os.PathLike[str], result, *, overwrite: bool = False) -> Path:
    """The per-frame table of an inverse-dynamics result
    ([`INVERSE_CSV_COLUMNS`][humanbody.io.tables.INVERSE_CSV_COLUMNS]); an
    empty cell where the centre of pressure is undefined (foot unloaded)."""
    import numpy as np  # here, not at the top: the CLI's parser imports this module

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
