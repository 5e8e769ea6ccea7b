"""The sections of a trial report's ``index.html`` (``humanbody demo --opensim-setup``): the
metrics of ``inverse.json`` and ``tune.json`` against the targets for a recorded trial, the
figures and the replay."""

from __future__ import annotations

import platform
from collections.abc import Sequence

from .. import __version__
from .html import MetricRow, ReportSection, build_report_html

__all__ = ["build_trial_report"]

_JOINTS = ("hip", "knee", "ankle")


def _moment_rows(metrics: dict, rmse_target: dict, r_target: float) -> list[MetricRow]:
    rows = []
    for prefix, side in (("", "right"), ("left_", "left")):
        for joint in _JOINTS:
            key = f"{prefix}{joint}_moment"
            rmse, r = metrics.get(f"{key}_rmse_Nm_per_kg"), metrics.get(f"{key}_r")
            limit = rmse_target.get(joint)
            rows.append(
                MetricRow(
                    f"{side} {joint} moment RMSE [N·m/kg]",
                    f"{key}_rmse_Nm_per_kg",
                    rmse if rmse is not None else "n/a",
                    f"≤ {limit:g}" if limit is not None else "",
                    None if limit is None or rmse is None else rmse <= limit,
                )
            )
            rows.append(
                MetricRow(
                    f"{side} {joint} moment r",
                    f"{key}_r",
                    r if r is not None else "n/a",
                    f"≥ {r_target:g}",
                    None if r is None else r >= r_target,
                )
            )
    return rows


def _grf_rows(metrics: dict) -> list[MetricRow]:
    rows = []
    for prefix, side in (("", "right"), ("left_", "left")):
        for label in ("vertical", "horizontal"):
            key = f"{prefix}grf_{label}"
            for stat, unit in (("rmse_bw", " [BW]"), ("r", "")):
                value = metrics.get(f"{key}_{stat}")
                rows.append(
                    MetricRow(
                        f"{side} {label} GRF {stat.split('_')[0].upper()}{unit}",
                        f"{key}_{stat}",
                        value if value is not None else "n/a",
                    )
                )
    return rows


def build_trial_report(inverse: dict, tune: dict, files: Sequence[str]) -> str:
    """The report's HTML (figures and files by relative path)."""
    trial = inverse["trial"]
    events = {
        side: {k: ", ".join(f"{t:.3f} s" for t in v) or "none" for k, v in e.items()}
        for side, e in trial["events"].items()
    }
    intro = (
        f"Trial {trial['name']} ({trial['source']}): {trial['n_samples']} frames,"
        f" {trial['time_s'][0]:.3f}–{trial['time_s'][1]:.3f} s, body mass"
        f" {trial['body_mass_kg']:.1f} kg. Right heel strikes:"
        f" {events['right']['heel_strike_s']}; toe-offs: {events['right']['toe_off_s']}."
        f" Left heel strikes: {events['left']['heel_strike_s']}; toe-offs:"
        f" {events['left']['toe_off_s']} (20 N threshold). Reference: {trial['reference']}."
    )
    sections = [
        ReportSection(
            "Inverse dynamics with the measured reactions, each foot's stance",
            "The planar model's joint moments with each foot's force-plate reaction at its"
            " centre of pressure (with the free moment), against OpenSim's 3-D inverse"
            " dynamics of the same setup. Targets: the trial issue's (r ≥ 0.99; RMSE ≤ 0.04"
            " N·m/kg at knee and ankle, ≤ 0.08 at the hip).",
            rows=_moment_rows(
                inverse["metrics_measured_grf"], {"hip": 0.08, "knee": 0.04, "ankle": 0.04}, 0.99
            ),
            figures=(("plots/trial_moments.png", "Joint moments against OpenSim's"),),
        ),
        ReportSection(
            "The same over the whole trial",
            "Swing included, where the hip moment is the leg's own dynamics and so depends on"
            " the segment inertials (target r ≥ 0.97).",
            rows=_moment_rows(inverse["metrics_measured_grf_whole_trial"], {}, 0.97),
        ),
        ReportSection(
            "Contact tuned on the trial",
            "The paper's spring-dampers, tuned against both feet's measured reactions (each"
            " on its own motion). Over each foot's stance.",
            rows=_grf_rows(tune["metrics"]),
            figures=(("plots/trial_grf.png", "Measured and tuned-contact ground reactions"),),
        ),
        ReportSection(
            "Cross-trial: Winter's tuned contact on this trial",
            "The constants tuned on Winter's (1990) stride, scaled by body weight, predicting"
            " this trial's reactions; with Winter's sole offsets, and with this trial's sole"
            " on its floor.",
            rows=_grf_rows(tune["cross_trial_winter_contact"]["with_trial_sole_at_floor"]),
        ),
        ReportSection(
            "Files",
            links=tuple((name, name) for name in files if name != "index.html"),
        ),
    ]
    footer = {"humanbody": __version__, "python": platform.python_version()}
    return build_report_html(f"humanbody — trial {trial['name']}", intro, sections, footer)
