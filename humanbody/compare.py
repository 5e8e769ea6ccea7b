"""Comparison with Winter's (1990) measurements: metrics and figures.

Metrics ([`compute_metrics`][humanbody.compare.compute_metrics]) are taken over the right foot's
stance (the frames where
Winter's force plate is loaded, 28–69) unless a key says otherwise:

* ``grf_vertical_rmse_bw``, ``grf_vertical_r``, ``grf_horizontal_rmse_bw``,
  ``grf_horizontal_r``: the right foot's ground reaction against table A.5, RMSE in body
  weights and Pearson r;
* ``<joint>_moment_rmse_Nm_per_kg``, ``<joint>_moment_r`` for ``ankle``, ``knee``,
  ``hip``: the right joint torques against Winter's moments on the distal segment (the
  same sign, see [`inverse`][humanbody.dynamics.inverse]), RMSE per kilogram of body mass;
* ``root_residual_rms_N`` (RMS of the magnitude of the root residual force),
  ``root_residual_rms_Nm`` (its moment); ``root_residual_stride_rms_N`` and
  ``root_residual_stride_rms_Nm`` over the whole stride;
* ``left_grf_vertical_rmse_bw`` and ``left_grf_horizontal_rmse_bw``: the left foot over
  the whole stride against the half-stride shift of Winter's reaction.

Pearson r is the sample correlation coefficient; RMSE is sqrt(mean((model − ref)²)).

Figures are written with matplotlib's Agg backend (no display needed): the paper's
figure 2 (ground reactions over the cycle with the phases shaded, Rose & Gamble's and the
trial's own), the joint torques against Winter's moments, and the trade-off between the
ground-reaction fit and the moment fit.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ._validate import finite_array, positive_float
from .dynamics.inverse import InverseDynamicsResult
from .exceptions import InputError
from .model.load import GRAVITY_M_S2
from .trial.cycle import shift_half_stride
from .trial.phases import ROSE_GAMBLE_PHASES, GaitPhases
from .trial.trajectory import Trajectory
from .trial.winter_gait import WinterGait

__all__ = [
    "METRIC_KEYS",
    "MOMENT_KEYS",
    "WINTER_MOMENT_KEYS",
    "GaitReference",
    "compute_metrics",
    "pearson_r",
    "plot_ground_reactions",
    "plot_joint_torques",
    "plot_tradeoff",
    "plot_trial_moments",
    "plot_trial_reactions",
    "rmse",
    "winter_reference",
]

#: Right-leg joints compared with Winter's A.5 moments: joint → A.5 key.
WINTER_MOMENT_KEYS = MappingProxyType(
    {"ankle": "foot_ankle", "knee": "leg_knee", "hip": "thigh_hip"}
)
MOMENT_KEYS = tuple(
    f"{joint}_moment_{stat}" for joint in WINTER_MOMENT_KEYS for stat in ("rmse_Nm_per_kg", "r")
)
METRIC_KEYS = (
    "grf_vertical_rmse_bw",
    "grf_vertical_r",
    "grf_horizontal_rmse_bw",
    "grf_horizontal_r",
    *MOMENT_KEYS,
    "root_residual_rms_N",
    "root_residual_rms_Nm",
    "root_residual_stride_rms_N",
    "root_residual_stride_rms_Nm",
    "left_grf_vertical_rmse_bw",
    "left_grf_horizontal_rmse_bw",
)


def rmse(model: object, reference: object) -> float:
    """Root-mean-square difference sqrt(mean((model − reference)²)).

    Raises:
        InputError: Different shapes, no samples or non-finite values.
    """
    a, b = finite_array("model", model), finite_array("reference", reference)
    if a.shape != b.shape or a.size == 0:
        raise InputError(
            f"model and reference must have one equal, non-empty shape;"
            f" got {a.shape} and {b.shape}"
        )
    return float(np.sqrt(np.mean((a - b) ** 2)))


def pearson_r(model: object, reference: object) -> float:
    """Pearson correlation coefficient of two 1-D samples (NaN if either is constant)."""
    a, b = finite_array("model", model), finite_array("reference", reference)
    if a.ndim != 1 or a.shape != b.shape or a.size < 2:
        raise InputError(
            f"model and reference must be 1-D of one length >= 2; got {a.shape} and {b.shape}"
        )
    da, db = a - a.mean(), b - b.mean()
    denominator = float(np.sqrt(np.sum(da * da) * np.sum(db * db)))
    return float(np.sum(da * db) / denominator) if denominator > 0.0 else float("nan")


@dataclass(frozen=True, eq=False)
class GaitReference:
    """Winter's measurements on the samples of a trajectory, for fits and metrics.

    Attributes:
        cycle_pct: Percent of the cycle of each sample [%], (n,).
        grf_in_world_N: ``"right"``/``"left"`` → ground reaction on the foot [N], (n, 2).
            The right foot is table A.5 with the cycle closed (100 % = 0 %, see
            [`inverse`][humanbody.dynamics.inverse]), the left its half-stride shift.
        joint_moment_Nm: ``"ankle"``, ``"knee"``, ``"hip"`` → Winter's moment on the
            distal segment of the right leg [N·m], (n,).
        stance: Samples of the right foot's stance (force plate loaded), (n,) bool.
        fit_samples: Samples a fit uses, (n,) bool: all but the last, which repeats the
            first phase of the cycle.
        body_mass_kg: Body mass [kg].
    """

    cycle_pct: np.ndarray
    grf_in_world_N: Mapping[str, np.ndarray]
    joint_moment_Nm: Mapping[str, np.ndarray]
    stance: np.ndarray
    fit_samples: np.ndarray
    body_mass_kg: float

    def __post_init__(self) -> None:
        cycle = finite_array("cycle_pct", self.cycle_pct, (None,))
        n = cycle.shape[0]
        grf = {}
        for side in ("right", "left"):
            if side not in self.grf_in_world_N:
                raise InputError(f"grf_in_world_N needs key {side!r}")
            grf[side] = finite_array(
                f"grf_in_world_N[{side!r}]", self.grf_in_world_N[side], (n, 2)
            )
        moments = {}
        for joint in WINTER_MOMENT_KEYS:
            if joint not in self.joint_moment_Nm:
                raise InputError(f"joint_moment_Nm needs key {joint!r}")
            moments[joint] = finite_array(
                f"joint_moment_Nm[{joint!r}]", self.joint_moment_Nm[joint], (n,)
            )
        for name in ("stance", "fit_samples"):
            mask = np.asarray(getattr(self, name))
            if mask.dtype != bool or mask.shape != (n,) or mask.sum() < 2:
                raise InputError(f"{name} must be a bool array of shape ({n},) with >= 2 True")
            object.__setattr__(self, name, mask.copy())
        object.__setattr__(self, "cycle_pct", cycle)
        object.__setattr__(self, "grf_in_world_N", MappingProxyType(grf))
        object.__setattr__(self, "joint_moment_Nm", MappingProxyType(moments))
        object.__setattr__(
            self, "body_mass_kg", positive_float("body_mass_kg", self.body_mass_kg, "kg")
        )

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.cycle_pct.shape[0])

    @property
    def body_weight_N(self) -> float:
        """Body weight m·g [N]."""
        return self.body_mass_kg * GRAVITY_M_S2


def winter_reference(gait: WinterGait, trajectory: Trajectory) -> GaitReference:
    """Winter's reactions and right-leg moments on a trajectory's samples.

    Args:
        gait: Winter's data.
        trajectory: One cycle sampled at Winter's frames (``trajectory.frame``).

    Returns:
        The reference; the body mass is Winter's subject's.
    """
    if trajectory.frame is None:
        raise InputError("trajectory.frame is None: the reference needs Winter's frames")
    rows = np.asarray(trajectory.frame, dtype=int) - int(gait.frame[0])
    if rows.min() < 0 or rows.max() >= gait.n_frames:
        raise InputError(
            f"trajectory.frame {trajectory.frame[0]}..{trajectory.frame[-1]} is outside"
            f" Winter's frames {gait.frame[0]}..{gait.frame[-1]}"
        )
    grf = np.array(gait.reactions.grf_in_world_N[rows], dtype=float)
    stance = grf[:, 1] > 0.0
    stance[-1] = False  # the next stance: not measured
    grf[-1] = grf[0]
    moments = {
        j: gait.reactions.joint_moment_Nm[key][rows] for j, key in WINTER_MOMENT_KEYS.items()
    }
    fit_samples = np.ones(len(rows), dtype=bool)
    fit_samples[-1] = False
    return GaitReference(
        cycle_pct=np.asarray(trajectory.cycle_pct, dtype=float),
        grf_in_world_N={
            "right": grf,
            "left": shift_half_stride(grf, method="linear", detrend=False),
        },
        joint_moment_Nm=moments,
        stance=stance,
        fit_samples=fit_samples,
        body_mass_kg=gait.body_mass_kg,
    )


def _check_match(result: InverseDynamicsResult, reference: GaitReference) -> None:
    if result.n_samples != reference.n_samples or not np.allclose(
        result.cycle_pct, reference.cycle_pct, atol=1e-9
    ):
        raise InputError(
            f"result ({result.n_samples} samples) and reference ({reference.n_samples})"
            " must be on the same samples of the cycle"
        )


def compute_metrics(result: InverseDynamicsResult, reference: GaitReference) -> dict[str, float]:
    """The metrics of the module docstring, as plain floats keyed by
    [`METRIC_KEYS`][humanbody.compare.METRIC_KEYS]."""
    _check_match(result, reference)
    stance = reference.stance
    weight, mass = reference.body_weight_N, reference.body_mass_kg
    model, ref = result.grf_in_world_N["right"], reference.grf_in_world_N["right"]
    out = {
        "grf_vertical_rmse_bw": rmse(model[stance, 1], ref[stance, 1]) / weight,
        "grf_vertical_r": pearson_r(model[stance, 1], ref[stance, 1]),
        "grf_horizontal_rmse_bw": rmse(model[stance, 0], ref[stance, 0]) / weight,
        "grf_horizontal_r": pearson_r(model[stance, 0], ref[stance, 0]),
    }
    for joint in WINTER_MOMENT_KEYS:
        torque = result.joint_torque_Nm[f"right_{joint}"][stance]
        winter = reference.joint_moment_Nm[joint][stance]
        out[f"{joint}_moment_rmse_Nm_per_kg"] = rmse(torque, winter) / mass
        out[f"{joint}_moment_r"] = pearson_r(torque, winter)
    force, moment = result.root_residual_force_in_world_N, result.root_residual_moment_Nm
    every = reference.fit_samples
    out["root_residual_rms_N"] = float(np.sqrt(np.mean(np.sum(force[stance] ** 2, axis=1))))
    out["root_residual_rms_Nm"] = float(np.sqrt(np.mean(moment[stance] ** 2)))
    out["root_residual_stride_rms_N"] = float(np.sqrt(np.mean(np.sum(force[every] ** 2, axis=1))))
    out["root_residual_stride_rms_Nm"] = float(np.sqrt(np.mean(moment[every] ** 2)))
    left, left_ref = result.grf_in_world_N["left"][every], reference.grf_in_world_N["left"][every]
    out["left_grf_vertical_rmse_bw"] = rmse(left[:, 1], left_ref[:, 1]) / weight
    out["left_grf_horizontal_rmse_bw"] = rmse(left[:, 0], left_ref[:, 0]) / weight
    return out


# ---------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------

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
    from .io.staging import staged_file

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
    _check_match(result, reference)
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
        _check_match(result, reference)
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
    trial,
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
    results: Mapping[str, InverseDynamicsResult], trial, path: str | Path, *, title: str = ""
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
