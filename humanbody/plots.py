"""Every figure of the package, written as PNG with matplotlib's Agg backend (no display).

The paper's figure 2 (ground reactions over the cycle, the phases shaded), the joint torques
against Winter's moments, a trial's moments and reactions over time, the trade-off of the contact
tuning, and the paper's figures 5 and 6 for the underactuated model (angles and torques of a
fit). Each ``plot_*`` function takes results and a path, writes the file atomically and returns
the path. matplotlib is imported on the first figure, not with this module (so they have no
running examples: that import alone takes about a second).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from .compare import GaitReference, check_same_samples
from .dynamics.inverse import InverseDynamicsResult
from .exceptions import InputError
from .model.load import GRAVITY_M_S2, BodyModel
from .trial.phases import ROSE_GAMBLE_PHASES, GaitPhases
from .trial.record import Trial
from .trial.trajectory import Trajectory
from .underactuated.config import PassiveElastic, StepActuated
from .underactuated.metrics import UPRIGHT_PELVIS_HEIGHT_M
from .underactuated.reference import (
    compute_pelvis_pitch_rad,
    resolve_trial,
    trial_moments_Nm,
    trial_reactions_N,
)
from .underactuated.result import UnderactuatedResult

__all__ = [
    "plot_ground_reactions",
    "plot_joint_torques",
    "plot_moment_error_parts",
    "plot_tradeoff",
    "plot_trial_moments",
    "plot_trial_reactions",
    "plot_underactuated_angles",
    "plot_underactuated_torques",
]

_PHASE_COLOURS = ("#d9d9d9", "#c6dbef")
_PHASE_EDGES = ("#737373", "#4292c6")


def _figure(n_rows: int, n_cols: int, size: tuple[float, float]):
    from matplotlib.figure import Figure

    # A bare Figure (no pyplot) renders with Agg, keeps no global state, needs no display.
    figure = Figure(figsize=size, dpi=110, layout="constrained")
    axes = figure.subplots(n_rows, n_cols, squeeze=False)
    return figure, axes


def _shade_phases(axis, phases: Sequence[GaitPhases], with_labels: bool) -> None:
    """Double support shaded for each timing: the first in grey, the second in blue, in
    two bands (upper, lower) so that both stay visible where they overlap."""
    for i, phase in enumerate(phases):
        band = (0.5, 1.0) if i == 0 else (0.0, 0.5)
        for j, (start, end) in enumerate(phase.intervals("double_support")):
            axis.axvspan(
                start,
                end,
                ymin=band[0],
                ymax=band[1],
                color=_PHASE_COLOURS[i % 2],
                alpha=0.8,
                lw=0,
                zorder=0,
                label=f"double support, {phase.name}" if with_labels and j == 0 else None,
            )
        axis.axvline(
            phase.toe_off_pct,
            color=_PHASE_EDGES[i % 2],
            lw=1.0,
            ls="--",
            zorder=0.5,
            label=f"right toe-off, {phase.name}" if with_labels else None,
        )


def _legend_below(figure, axis, n_columns: int = 3) -> None:
    handles, labels = axis.get_legend_handles_labels()
    figure.legend(
        handles, labels, loc="outside lower center", ncol=n_columns, fontsize=8, frameon=False
    )


def _save(figure, path: str | Path) -> Path:
    """Write a figure as PNG through a temporary file renamed into place (an interruption
    or a full disk leaves the old file or none, never a truncated one)."""
    from .staging import staged_file

    target = Path(path)
    if target.parent and not target.parent.exists():
        raise InputError(f"folder {str(target.parent)!r} for the figure does not exist")
    # Fixed metadata: the same inputs give the same bytes.
    try:
        with staged_file(target) as temporary:
            figure.savefig(temporary, format="png", metadata={"Software": None})
    except InputError as error:
        raise InputError(f"figure {error}") from None
    return target


def plot_ground_reactions(
    result: InverseDynamicsResult,
    reference: GaitReference,
    path: str | Path,
    *,
    measured_phases: GaitPhases | None = None,
    title: str = "",
) -> Path:
    """The paper's figure 2: Winter's and the model's ground reactions over the cycle.

    Args:
        result: Inverse dynamics with a contact model.
        reference: Winter's reactions on the same samples.
        path: The PNG file to write.
        measured_phases: The trial's own timing (``gait.measured_phases``), shaded with
            Rose & Gamble's.
        title: Figure title.

    Returns:
        The path written.
    """
    check_same_samples(result, reference)
    phases = [ROSE_GAMBLE_PHASES] + ([measured_phases] if measured_phases is not None else [])
    figure, axes = _figure(2, 1, (7.5, 6.0))
    weight = reference.body_weight_N
    pct = result.cycle_pct
    labels = ("horizontal (x, forward +)", "vertical (y, up +)")
    for row, component in enumerate((1, 0)):
        axis = axes[row, 0]
        _shade_phases(axis, phases, with_labels=row == 0)
        for side, colour in (("right", "tab:red"), ("left", "tab:blue")):
            ref = reference.grf_in_world_N[side][:, component] / weight
            ref_pct = pct
            if side == "right":  # the closing sample repeats 0 %, plotted there only
                ref, ref_pct = ref[:-1], pct[:-1]
            axis.plot(ref_pct, ref, color=colour, lw=1.2, ls="--", label=f"Winter, {side}")
            axis.plot(
                pct,
                result.grf_in_world_N[side][:, component] / weight,
                color=colour,
                lw=2.0,
                label=f"model, {side}",
            )
        axis.axhline(0.0, color="k", lw=0.6)
        axis.set_xlim(0.0, 100.0)
        axis.set_ylabel(f"GRF {labels[component]} [BW]")
        axis.grid(alpha=0.3)
    axes[1, 0].set_xlabel("gait cycle [%] (0 = right heel contact)")
    _legend_below(figure, axes[0, 0])
    figure.suptitle(title or "Ground reactions: Winter (1990) and the model")
    return _save(figure, path)


def plot_joint_torques(
    results: Mapping[str, InverseDynamicsResult],
    reference: GaitReference,
    path: str | Path,
    *,
    measured_phases: GaitPhases | None = None,
    title: str = "",
) -> Path:
    """Right-leg joint torques of one or more runs against Winter's moments.

    Args:
        results: Label → inverse dynamics run (e.g. measured GRF, tuned contact).
        reference: Winter's moments on the same samples.
        path: The PNG file to write.
        measured_phases: The trial's own timing, shaded with Rose & Gamble's.
        title: Figure title.

    Returns:
        The path written.
    """
    if not results:
        raise InputError("results must hold at least one run")
    for result in results.values():
        check_same_samples(result, reference)
    phases = [ROSE_GAMBLE_PHASES] + ([measured_phases] if measured_phases is not None else [])
    figure, axes = _figure(3, 1, (7.5, 8.0))
    mass = reference.body_mass_kg
    colours = ("tab:green", "tab:orange", "tab:purple", "tab:brown")
    for row, joint in enumerate(("hip", "knee", "ankle")):
        axis = axes[row, 0]
        _shade_phases(axis, phases, with_labels=row == 0)
        axis.plot(
            reference.cycle_pct,
            reference.joint_moment_Nm[joint] / mass,
            color="k",
            lw=1.2,
            ls="--",
            label="Winter (A.5)",
        )
        for i, (label, result) in enumerate(results.items()):
            axis.plot(
                result.cycle_pct,
                result.joint_torque_Nm[f"right_{joint}"] / mass,
                color=colours[i % len(colours)],
                lw=1.8,
                label=label,
            )
        axis.axhline(0.0, color="k", lw=0.6)
        axis.set_xlim(0.0, 100.0)
        axis.set_ylabel(f"right {joint} [N·m/kg]")
        axis.grid(alpha=0.3)
    axes[2, 0].set_xlabel("gait cycle [%] (0 = right heel contact)")
    _legend_below(figure, axes[0, 0], n_columns=2)
    figure.suptitle(
        title or "Right-leg joint torques (CCW + on the distal segment) and Winter's moments"
    )
    return _save(figure, path)


def plot_trial_moments(
    result: InverseDynamicsResult,
    trial: Trial,
    path: str | Path,
    *,
    reference: Mapping[str, np.ndarray] | None = None,
    reference_label: str = "",
    title: str = "",
) -> Path:
    """Both legs' sagittal joint moments of a trial over time against its reference
    moments, each foot's stance shaded.

    Args:
        result: Inverse dynamics of the trial.
        trial: The [`Trial`][humanbody.trial.record.Trial] (events, reference moments, mass).
        path: The PNG file to write.
        reference: Joint name → moments [N·m] to draw instead of the trial's own.
        reference_label: Their label; default the trial's ``reference_name``.
        title: Figure title.

    Returns:
        The path written.
    """
    reference = reference if reference is not None else trial.reference_moments_Nm
    mass = trial.body_mass_kg
    time_s = np.asarray(result.time_s)
    figure, axes = _figure(3, 2, (10.0, 8.0))
    for column, side in enumerate(("right", "left")):
        for row, joint in enumerate(("hip", "knee", "ankle")):
            axis = axes[row, column]
            for start, end in trial.stance_intervals(side):
                axis.axvspan(start, end, color=_PHASE_COLOURS[column], alpha=0.8, lw=0, zorder=0)
            name = f"{side}_{joint}"
            if reference is not None and name in reference:
                axis.plot(
                    time_s,
                    reference[name] / mass,
                    color="k",
                    lw=1.2,
                    ls="--",
                    label=reference_label or trial.reference_name or "reference",
                )
            axis.plot(
                time_s, result.joint_torque_Nm[name] / mass, color="tab:green", lw=1.8,
                label="humanbody (measured reactions)",
            )  # fmt: skip
            axis.axhline(0.0, color="k", lw=0.6)
            axis.set_ylabel(f"{side} {joint} [N·m/kg]")
            axis.grid(alpha=0.3)
        axes[2, column].set_xlabel(f"time [s] (shaded: {side} stance)")
    _legend_below(figure, axes[0, 0], n_columns=2)
    figure.suptitle(
        title or f"{trial.name}: joint moments (hip flexion, knee extension, dorsiflexion +)"
    )
    return _save(figure, path)


def plot_trial_reactions(
    results: Mapping[str, InverseDynamicsResult],
    trial: Trial,
    path: str | Path,
    *,
    title: str = "",
) -> Path:
    """Both feet's measured ground reactions over time against one or more runs' (e.g. a
    tuned contact), in body weights, each foot's stance shaded."""
    weight = trial.body_mass_kg * GRAVITY_M_S2
    time_s = np.asarray(trial.time_s)
    figure, axes = _figure(2, 2, (10.0, 6.0))
    colours = ("tab:green", "tab:orange", "tab:purple")
    for column, side in enumerate(("right", "left")):
        measured = trial.reactions[side].force_in_world_N
        for row, (axis_index, label) in enumerate(((1, "vertical"), (0, "horizontal"))):
            axis = axes[row, column]
            for start, end in trial.stance_intervals(side):
                axis.axvspan(start, end, color=_PHASE_COLOURS[column], alpha=0.8, lw=0, zorder=0)
            axis.plot(
                time_s, measured[:, axis_index] / weight, color="k", lw=1.2, ls="--",
                label="measured (force plates)",
            )  # fmt: skip
            for i, (name, result) in enumerate(results.items()):
                axis.plot(
                    time_s,
                    result.grf_in_world_N[side][:, axis_index] / weight,
                    color=colours[i % len(colours)],
                    lw=1.8,
                    label=name,
                )
            axis.axhline(0.0, color="k", lw=0.6)
            axis.set_ylabel(f"{side} {label} GRF [BW]")
            axis.grid(alpha=0.3)
        axes[1, column].set_xlabel(f"time [s] (shaded: {side} stance)")
    _legend_below(figure, axes[0, 0], n_columns=2)
    figure.suptitle(title or f"{trial.name}: ground reactions")
    return _save(figure, path)


def plot_tradeoff(
    weights: Sequence[float],
    metrics: Sequence[Mapping[str, float]],
    path: str | Path,
    *,
    chosen: float | None = None,
    title: str = "",
) -> Path:
    """The trade-off between the ground-reaction fit and the moment fit over the weight.

    Args:
        weights: The moment weights w of the fits, in [0, 1].
        metrics: The metrics of each fit ([`compute_metrics`][humanbody.compare.compute_metrics]).
        path: The PNG file to write.
        chosen: A weight to mark (the default tuning).
        title: Figure title.

    Returns:
        The path written.
    """
    if len(weights) != len(metrics) or len(weights) < 2:
        raise InputError("weights and metrics must have one equal length >= 2")
    w = np.asarray(weights, dtype=float)
    figure, axes = _figure(1, 2, (10.0, 4.2))
    left, right = axes[0, 0], axes[0, 1]
    series = (
        ("grf_vertical_rmse_bw", "vertical GRF [BW]", "tab:red", "-"),
        ("grf_horizontal_rmse_bw", "horizontal GRF [BW]", "tab:blue", "-"),
        ("ankle_moment_rmse_Nm_per_kg", "ankle [N·m/kg]", "tab:green", "--"),
        ("knee_moment_rmse_Nm_per_kg", "knee [N·m/kg]", "tab:orange", "--"),
        ("hip_moment_rmse_Nm_per_kg", "hip [N·m/kg]", "tab:purple", "--"),
    )
    for key, label, colour, style in series:
        left.plot(
            w, [m[key] for m in metrics], color=colour, ls=style, marker="o", ms=3, label=label
        )
        r_key = key.replace("_rmse_bw", "_r").replace("_rmse_Nm_per_kg", "_r")
        right.plot(
            w, [m[r_key] for m in metrics], color=colour, ls=style, marker="o", ms=3, label=label
        )
    for axis in (left, right):
        if chosen is not None:
            axis.axvline(chosen, color="k", lw=0.8, ls=":")
        # Linear below 0.01, logarithmic above: the small weights are where it turns.
        axis.set_xscale("symlog", linthresh=0.01, linscale=0.5)
        axis.set_xlim(0.0, 1.0)
        axis.set_xlabel("moment weight w (0: ground reactions only, 1: moments only)")
        axis.grid(alpha=0.3)
    left.set_ylabel("RMSE over the right stance")
    right.set_ylabel("Pearson r over the right stance")
    right.set_ylim(-1.0, 1.0)
    left.legend(fontsize=7)
    figure.suptitle(title or "Tuning trade-off: ground-reaction fit against moment fit")
    return _save(figure, path)


# --- the underactuated model ------------------------------------------------------------

# Anatomical sign of each joint (hip flexion = +q, knee flexion = −q, dorsiflexion = +q).
_ANATOMICAL = {
    "hip": (1.0, "flexion +"),
    "knee": (-1.0, "flexion +"),
    "ankle": (1.0, "dorsiflexion +"),
}


def _reference_label(trial: Trial) -> str:
    return "Winter" if trial.name == "winter1990" else trial.name


def _reference_title(trial: Trial, moments: bool = False) -> str:
    if trial.name == "winter1990":
        return "Winter's (1990) moments" if moments else "Winter 1990"
    if moments:
        return trial.reference_name or f"{trial.name}'s reference moments"
    return trial.name


def _reference_curves(result: UnderactuatedResult, trajectory: Trajectory, margin=3.0):
    """Winter's samples to draw: the interval and ``margin`` [%] either side."""
    pct = np.asarray(trajectory.cycle_pct, dtype=float)
    config = result.config
    keep = (pct >= config.start_pct - margin) & (pct <= config.end_pct + margin)
    return pct, keep


def _plot_trunk_column(axes, result, body, trajectory, trial, label) -> None:
    """Figure 5's last column: the trunk pitch, the pelvis height, the pitch rate and the
    ground reaction (the measured one dashed)."""
    sim, pct_sim = result.simulation, result.cycle_pct
    pct, keep = _reference_curves(result, trajectory)
    ref_pitch = np.degrees(compute_pelvis_pitch_rad(trajectory))
    sim_pitch = np.degrees(np.arctan2(sim.q[:, 3], sim.q[:, 2]))
    axis = axes[0]
    axis.plot(pct[keep], ref_pitch[keep], "--", color="k", lw=1.2, label=label)
    axis.plot(pct_sim, sim_pitch, color="tab:green", lw=1.8, label="simulation")
    axis.set_title("trunk (pelvis) pitch", fontsize=9)
    axis.set_ylabel("backward + [°]", fontsize=8)
    axis.grid(alpha=0.3)
    axis = axes[2]
    axis.plot(pct[keep], trajectory.v[keep, 2], "--", color="k", lw=1.2)
    axis.plot(pct_sim, sim.v[:, 2], color="tab:green", lw=1.8)
    axis.set_title("trunk pitch rate", fontsize=9)
    axis.set_ylabel("[rad/s]", fontsize=8)
    axis.grid(alpha=0.3)
    axis = axes[1]
    ground = result.contact.ground_height_m
    axis.plot(pct[keep], trajectory.q[keep, 1] - ground, "--", color="k", lw=1.2)
    axis.plot(pct_sim, sim.q[:, 1] - ground, color="tab:green", lw=1.8)
    axis.axhline(UPRIGHT_PELVIS_HEIGHT_M, color="tab:gray", lw=0.8, ls=":")
    axis.set_title("pelvis height above the ground", fontsize=9)
    axis.set_ylabel("[m]", fontsize=8)
    axis.grid(alpha=0.3)
    axis = axes[3]
    weight = body.body_mass_kg * GRAVITY_M_S2
    measured = trial_reactions_N(trial, trajectory)
    for side in sim.contact_sides:
        colour = "tab:red" if side == "right" else "tab:blue"
        force = sim.foot_force_N(side)
        if measured is not None:
            axis.plot(pct[keep], measured[side][keep, 1] / weight, "--", color=colour, lw=1.0)
            axis.plot(pct[keep], measured[side][keep, 0] / weight, "--", color=colour, lw=0.8)
        axis.plot(pct_sim, force[:, 1] / weight, color=colour, lw=1.4, label=f"{side} vertical")
        axis.plot(
            pct_sim,
            force[:, 0] / weight,
            color=colour,
            lw=1.0,
            alpha=0.6,
            label=f"{side} horizontal",
        )
    axis.set_title(f"ground reaction ({label} measured dashed)", fontsize=9)
    axis.set_ylabel("[BW]", fontsize=8)
    axis.legend(fontsize=7)
    axis.grid(alpha=0.3)


def plot_underactuated_angles(
    result: UnderactuatedResult,
    body: BodyModel,
    trajectory: Trajectory,
    path: str | Path,
    trial: Trial | None = None,
) -> Path:
    """The paper's figure 5: joint angles and angular velocities, the reference (Winter's
    or the trial's) dashed, the simulation solid; the last column: the trunk pitch and its
    rate, the pelvis height and the ground reaction (the measured one dashed). Anatomical
    signs: hip flexion = +q_hip, knee flexion = −q_knee, ankle dorsiflexion = +q_ankle.

    Args:
        result: A fit or evaluation.
        body: The planar model.
        trajectory: The reference motion.
        path: The PNG to write.
        trial: The trial (for the measured ground reaction); default Winter's stride.

    Returns:
        The path written.
    """
    trial = resolve_trial(body, trial)
    label = _reference_label(trial)
    config = result.config
    roles = config.roles
    legs = (roles[:3], roles[3:])
    sim = result.simulation
    pct_sim = result.cycle_pct
    pct, keep = _reference_curves(result, trajectory)
    figure, axes = _figure(4, 4, (13.0, 10.0))
    colours = ("tab:red", "tab:blue")
    for row_leg, leg_roles in enumerate(legs):
        for col, role in enumerate(leg_roles):
            joint = role.split("_")[1]
            sign, meaning = _ANATOMICAL[joint]
            name = config.joint_name(role)
            iq, iv = body.q_index(name), body.v_index(name)
            colour = colours[row_leg]
            for row, (sim_values, ref_values, unit, scale) in enumerate(
                (
                    (sim.q[:, iq], trajectory.q[:, iq], "°", 180.0 / math.pi),
                    (sim.v[:, iv], trajectory.v[:, iv], "rad/s", 1.0),
                )
            ):
                axis = axes[2 * row + row_leg, col]
                axis.plot(
                    pct[keep],
                    sign * scale * ref_values[keep],
                    "--",
                    color="k",
                    lw=1.2,
                    label=label,
                )
                axis.plot(
                    pct_sim, sign * scale * sim_values, color=colour, lw=1.8, label="simulation"
                )
                quantity = "angle" if row == 0 else "angular velocity"
                axis.set_title(f"{role.replace('_', ' ')} ({name}) {quantity}", fontsize=9)
                axis.set_ylabel(f"{meaning} [{unit}]", fontsize=8)
                axis.grid(alpha=0.3)
    _plot_trunk_column(axes[:, 3], result, body, trajectory, trial, label)
    for axis in axes[-1]:
        axis.set_xlabel("gait cycle [%]", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    pd = "with trunk PD" if config.trunk_pd is not None else "pure step torques"
    figure.suptitle(
        f"Underactuated model ({pd}), {config.start_pct:.3g}–{config.end_pct:.3g} % of the"
        f" cycle: simulation (solid) and {_reference_title(trial)} (dashed)"
    )
    return _save(figure, path)


def plot_underactuated_torques(
    result: UnderactuatedResult,
    body: BodyModel,
    trajectory: Trajectory,
    path: str | Path,
    trial: Trial | None = None,
) -> Path:
    """The paper's figure 6: the simulated joint torques (solid) against the trial's
    reference moments (dashed; Winter's A.5, the left leg's by half a stride shift). The
    paper compares with Chapman (2008), which is not available here.

    Args:
        result: A fit or evaluation.
        body: The planar model.
        trajectory: The reference motion (the trial's samples).
        path: The PNG to write.
        trial: The trial; default Winter's stride.

    Returns:
        The path written.
    """
    config = result.config
    trial = resolve_trial(body, trial)
    moments = trial_moments_Nm(trial, trajectory)
    pct, keep = _reference_curves(result, trajectory, margin=0.0)
    mass = body.body_mass_kg
    figure, axes = _figure(2, 3, (12.0, 6.5))
    for k, role in enumerate(config.roles):
        axis = axes[k // 3, k % 3]
        name = config.joint_name(role)
        spec = config.joints[role]
        kind = "passive" if isinstance(spec, PassiveElastic) else "step"
        if isinstance(spec, StepActuated) and spec.spring is not None:
            kind += " + spring"
        if (
            config.trunk_pd is not None
            and config.trunk_pd.role in (role, "stance")
            and (role.endswith("hip"))
        ):
            kind += " + trunk PD"
        if moments is not None and name in moments:
            axis.plot(
                pct[keep],
                moments[name][keep] / mass,
                "--",
                color="k",
                lw=1.2,
                label=_reference_title(trial, moments=True),
            )
        axis.plot(
            result.cycle_pct,
            result.joint_torque_Nm[role] / mass,
            color="tab:red" if k < 3 else "tab:blue",
            lw=1.6,
            label=f"simulation ({kind})",
        )
        axis.axhline(0.0, color="k", lw=0.5)
        axis.set_title(f"{role.replace('_', ' ')} ({name})", fontsize=9)
        axis.set_ylabel("torque on the distal segment, CCW + [N·m/kg]", fontsize=7)
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7)
    for axis in axes[-1]:
        axis.set_xlabel("gait cycle [%]", fontsize=8)
    figure.suptitle(
        f"Joint torques of the underactuated model and {_reference_title(trial, moments=True)}"
        " (the paper's figure 6 uses Chapman 2008, not available)"
    )
    return _save(figure, path)


_PART_STYLES = (
    ("vertical", "vertical force", "#2171b5"),
    ("horizontal", "horizontal force", "#ec7014"),
    ("point", "centre of pressure and free moment", "#238b45"),
)


def plot_moment_error_parts(
    columns: Sequence[tuple[str, object, np.ndarray]], path: str | Path
) -> Path:
    """The parts of tuned contacts' joint-moment errors over a foot's stance, one column
    per (trial, foot), one row per joint (hip, knee, ankle), against the time from the
    stance's first sample (its heel strike).

    Args:
        columns: ``(title, decomposition, stance)`` per column: the title names the trial
            and the foot (``"Winter, right"``; the foot is read from its last word), a
            [`MomentErrorDecomposition`][humanbody.tuning.moment_error.MomentErrorDecomposition]
            and the boolean mask of the samples to show (one stance, from its heel strike).
        path: The PNG file to write.

    Returns:
        The path written.
    """
    if not columns:
        raise InputError("plot_moment_error_parts needs at least one column")
    figure, axes = _figure(3, len(columns), (3.0 * len(columns) + 0.8, 7.0))
    for c, (title, parts, stance) in enumerate(columns):
        side = title.split()[-1]
        mask = np.asarray(stance, dtype=bool)
        time_s = parts.time_s[mask] - parts.time_s[mask][0]
        for r, joint in enumerate(("hip", "knee", "ankle")):
            axis, name = axes[r, c], f"{side}_{joint}"
            scale = 1.0 / parts.body_mass_kg
            axis.axhline(0.0, color="#969696", lw=0.6)
            total = parts.total_Nm[name][mask] * scale
            axis.plot(time_s, total, color="k", lw=1.8, label="total error")
            for part, label, colour in _PART_STYLES:
                values = parts.parts_Nm[part][name][mask] * scale
                axis.plot(time_s, values, color=colour, lw=1.1, label=label)
            if c == 0:
                axis.set_ylabel(f"{joint} moment error [N·m/kg]")
            if r == 0:
                axis.set_title(title, fontsize=9)
            if r == 2:
                axis.set_xlabel("time from heel strike [s]")
    _legend_below(figure, axes[0, 0], n_columns=4)
    return _save(figure, path)
