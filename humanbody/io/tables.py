"""Per-frame tables of results, written atomically (a temporary file in the same folder,
renamed when complete, so an interruption or a full disk leaves no partial file)."""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path

from ..staging import write_text_atomic

__all__ = [
    "INVERSE_CSV_COLUMNS",
    "simulation_csv_columns",
    "write_inverse_csv",
    "write_simulation_csv",
    "write_text_atomic",
]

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
    "right_hip_angle_rad",
    "right_knee_angle_rad",
    "right_ankle_angle_rad",
    "left_hip_angle_rad",
    "left_knee_angle_rad",
    "left_ankle_angle_rad",
)
"""Columns of the inverse-dynamics table. Torques in the model's convention: about +Z, parent on
child, which is Winter's (1990, A.5) moment on the distal segment, CCW +; angles the joints'
(hip flexion, knee extension, ankle dorsiflexion positive)."""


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
        *(
            result.joint_angle_rad[f"{side}_{joint}"]
            for side in ("right", "left")
            for joint in ("hip", "knee", "ankle")
        ),
    ]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(INVERSE_CSV_COLUMNS)
    for row in np.column_stack(columns):
        writer.writerow(["" if not np.isfinite(v) else f"{v:.9g}" for v in row])
    return write_text_atomic(path, buffer.getvalue(), overwrite=overwrite)


def simulation_csv_columns(joint_names, sides) -> tuple[str, ...]:
    """Columns of :func:`write_simulation_csv` for these joints and contact sides."""
    return (
        "time_s",
        "root_x_m",
        "root_y_m",
        "root_pitch_rad",
        *(f"{name}_angle_rad" for name in joint_names),
        "root_vx_in_pelvis_m_s",
        "root_vy_in_pelvis_m_s",
        "root_pitch_rate_rad_s",
        *(f"{name}_velocity_rad_s" for name in joint_names),
        *(f"{name}_torque_Nm" for name in joint_names),
        *(f"{side}_grf_{axis}_N" for side in sides for axis in "xy"),
    )


def write_simulation_csv(
    path: str | os.PathLike[str], simulation, body, *, overwrite: bool = False
) -> Path:
    """The simulated motion, one row per recorded sample: the planar root (x, y, pitch) and
    the sagittal joints' angles, their velocities (the root's linear velocity in the pelvis
    frame, Pinocchio's), the joint torques and each foot's ground reaction (the sum over
    its sole points, world frame)."""
    import numpy as np

    names = list(body.sagittal_joint_names)
    q, v = np.asarray(simulation.q), np.asarray(simulation.v)
    sides = tuple(simulation.contact_sides)
    force = np.asarray(simulation.contact_force_N)
    per_side = force.shape[1] // max(len(sides), 1) if sides else 0
    columns = [
        simulation.time_s,
        q[:, 0],
        q[:, 1],
        np.arctan2(q[:, 3], q[:, 2]),
        *(q[:, body.q_index(n)] for n in names),
        v[:, 0],
        v[:, 1],
        v[:, 2],
        *(v[:, body.v_index(n)] for n in names),
        *(np.asarray(simulation.tau)[:, body.v_index(n)] for n in names),
    ]
    for k, _ in enumerate(sides):
        total = force[:, k * per_side : (k + 1) * per_side].sum(axis=1)
        columns += [total[:, 0], total[:, 1]]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(simulation_csv_columns(names, sides))
    for row in np.column_stack(columns):
        writer.writerow([f"{value:.9g}" for value in row])
    return write_text_atomic(path, buffer.getvalue(), overwrite=overwrite)
