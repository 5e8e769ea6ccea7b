"""The sections of the demo's ``index.html``: the metrics of ``inverse.json`` and
``simulate.json`` against the project's targets and the figures of a careful prototype of
the same method, with the plots and a link to the replay.

The paper's own error figures are not available to this project; every comparison here is
with Winter's (1990) data, as in the paper's figures 2, 5 and 6 (figure 6 there uses
Chapman 2008, which is not available: Winter's moments stand in for it).

Examples:
    >>> inverse = {"metrics_measured_grf": {"hip_moment_r": 0.99}, "metrics": {}, "params": {}}
    >>> page = build_demo_report(inverse, {"metrics": {"upright": True}})
    >>> "<td><code>hip_moment_r</code></td>" in page
    True
"""

from __future__ import annotations

import platform

from .. import __version__
from ..contact.params import SPRING_DAMPER_KEYS
from .html import MetricRow, ReportSection, build_report_html

__all__ = ["build_demo_report"]


def _at_most(value: float, limit: float) -> bool:
    return value is not None and value <= limit


def _at_least(value: float, limit: float) -> bool:
    return value is not None and value >= limit


def _row(
    metrics: dict, key: str, label: str, target: str = "", reference: str = "", check=None
) -> MetricRow:
    value = metrics.get(key)
    met = None if check is None else bool(check(value))
    return MetricRow(label, key, value if value is not None else "n/a", target, met, reference)


def _measured_grf_section(inverse: dict) -> ReportSection:
    """Winter's measured reaction: the model and the motion checked without the contact."""
    measured = inverse["metrics_measured_grf"]
    winter_bsip = inverse.get("metrics_measured_grf_winter1990_bsip", {})
    rows = []
    for joint, prototype in (("ankle", ""), ("knee", ""), ("hip", "0.025 / 0.996 (all joints)")):
        rows.append(
            _row(
                measured,
                f"{joint}_moment_rmse_Nm_per_kg",
                f"{joint} moment RMSE [N·m/kg], Dumas BSIP",
                "≤ 0.03",
                prototype,
                lambda v: _at_most(v, 0.03),
            )
        )
        rows.append(
            _row(
                measured,
                f"{joint}_moment_r",
                f"{joint} moment r, Dumas BSIP",
                "≥ 0.99",
                "",
                lambda v: _at_least(v, 0.99),
            )
        )
    for joint in ("ankle", "knee", "hip"):
        rows.append(
            _row(
                winter_bsip,
                f"{joint}_moment_rmse_Nm_per_kg",
                f"{joint} moment RMSE [N·m/kg], Winter's BSIP",
                "≤ 0.03",
                "",
                lambda v: _at_most(v, 0.03),
            )
        )
    return ReportSection(
        "Inverse dynamics with Winter's measured ground reaction",
        "Winter's ground reaction applied at his centre of pressure, RNEA over his stride: "
        "the model, the trajectory and the signs checked independently of the contact model. "
        "Right foot stance. With the Dumas (2007) leg parameters the hip differs from "
        "Winter's moments because Dumas' female thigh is 14.6 % of body mass where "
        "Winter's is 10 %; with Winter's own leg parameters (inverse.json, "
        "metrics_measured_grf_winter1990_bsip) all three joints agree.",
        rows,
    )


def _contact_section(inverse: dict) -> ReportSection:
    """The tuned contact: its ground reactions and moments against Winter's."""
    tuned = inverse["metrics"]
    rows = [
        _row(
            tuned,
            "grf_vertical_rmse_bw",
            "vertical GRF RMSE [BW]",
            "≤ 0.10",
            "0.124",
            lambda v: _at_most(v, 0.10),
        ),
        _row(
            tuned,
            "grf_vertical_r",
            "vertical GRF r",
            "≥ 0.96",
            "0.961",
            lambda v: _at_least(v, 0.96),
        ),
        _row(
            tuned,
            "grf_horizontal_rmse_bw",
            "horizontal GRF RMSE [BW]",
            "≤ 0.06",
            "0.066",
            lambda v: _at_most(v, 0.06),
        ),
        _row(
            tuned,
            "grf_horizontal_r",
            "horizontal GRF r",
            "≥ 0.8",
            "0.75",
            lambda v: _at_least(v, 0.8),
        ),
        _row(tuned, "ankle_moment_r", "ankle moment r", "≥ 0.9", "", lambda v: _at_least(v, 0.9)),
        _row(tuned, "ankle_moment_rmse_Nm_per_kg", "ankle moment RMSE [N·m/kg]"),
        _row(tuned, "knee_moment_rmse_Nm_per_kg", "knee moment RMSE [N·m/kg]", "report", "r < 0"),
        _row(tuned, "knee_moment_r", "knee moment r", "report"),
        _row(tuned, "hip_moment_rmse_Nm_per_kg", "hip moment RMSE [N·m/kg]", "report", "0.74"),
        _row(tuned, "hip_moment_r", "hip moment r", "report"),
        _row(tuned, "root_residual_rms_N", "root residual force RMS [N]", "small"),
    ]
    params = inverse["params"]
    text = ", ".join(
        f"{k} = {params[k]:.4g}"
        for k in SPRING_DAMPER_KEYS
        if isinstance(params.get(k), int | float)
    )
    return ReportSection(
        "Tuned soft contact (the paper's figure 2)",
        f"Spring-dampers at 4 points per sole, tuned against Winter's ground reactions "
        f"(variable projection: K and D by non-negative least squares inside a search over "
        f"the sole offsets). Per point: {text}. Right foot stance. Reference column: a "
        f"prototype of the same method.",
        rows,
        figures=(
            ("plots/inverse_grf.png", "Ground reactions: Winter (dashed) and the tuned contact"),
            ("plots/inverse_torques.png", "Right-leg joint torques against Winter's moments"),
        ),
        links=(("inverse.json", "inverse.json"), ("inverse.csv", "inverse.csv (per frame)")),
    )


_SIMULATION_TARGETS = (
    ("stance_hip", 3.5, "3.9"),
    ("stance_knee", 6.0, "7.2"),
    ("stance_ankle", 4.5, "4.7"),
    ("swing_hip", 2.5, "2.2"),
    ("swing_knee", 2.5, "2.5"),
    ("swing_ankle", 6.0, "6.9"),
)


def _simulation_section(simulate: dict) -> ReportSection:
    m = simulate["metrics"]
    rows = []
    for role, limit, prototype in _SIMULATION_TARGETS:
        rows.append(
            _row(
                m,
                f"{role}_angle_rmse_deg",
                f"{role.replace('_', ' ')} angle RMSE [°]",
                f"≤ {limit:g}",
                prototype,
                lambda v, limit=limit: _at_most(v, limit),
            )
        )
        if role == "stance_knee":
            rows.append(
                _row(
                    m,
                    "stance_knee_angle_r",
                    "stance knee angle r",
                    "≥ 0.5",
                    "< 0",
                    lambda v: _at_least(v, 0.5),
                )
            )
        if role != "swing_ankle":
            rows.append(
                _row(
                    m,
                    f"{role}_velocity_rmse_rad_s",
                    f"{role.replace('_', ' ')} velocity RMSE [rad/s]",
                    "≤ 1.5",
                    "",
                    lambda v: _at_most(v, 1.5),
                )
            )
    rows.append(
        _row(
            m,
            "trunk_angle_rmse_deg",
            "trunk angle RMSE [°]",
            "≤ 1.5",
            "0.94",
            lambda v: _at_most(v, 1.5),
        )
    )
    rows.append(
        _row(m, "upright", "pelvis upright the whole time", "yes", "", lambda v: v is True)
    )
    rows += [
        _row(
            m,
            "grf_vertical_r",
            "stance foot's vertical reaction r (simulated vs measured)",
            "≥ 0.8",
            check=lambda v: _at_least(v, 0.8),
        ),
        _row(
            m,
            "grf_vertical_rmse_bw",
            "stance foot's vertical reaction RMSE [BW]",
            "≤ 0.12",
            check=lambda v: _at_most(v, 0.12),
        ),
        _row(m, "grf_horizontal_r", "stance foot's horizontal reaction r"),
        _row(m, "grf_horizontal_rmse_bw", "stance foot's horizontal reaction RMSE [BW]"),
        _row(
            m,
            "velocity_excess_max_rad_s",
            "largest joint velocity error at any step [rad/s]",
            "≤ 2",
            check=lambda v: _at_most(v, 2.0),
        ),
    ]
    rows.append(_row(m, "steps", "simulation steps"))
    return ReportSection(
        "Underactuated single support, 12–50 % of the cycle (the paper's figures 5 and 6)",
        "Stance knee and ankle passive torsional spring-dampers, stance hip and swing-leg "
        "joints step torques (Ramirez 2012 as the paper uses it), plus a trunk PD on the "
        "stance hip (an addition to the paper's model), fitted by least-squares shooting "
        "from Winter's state at 12 %, with the tuned contact; angles compared with the "
        "model's reference trajectory from Winter's segment angles. Reference column: a "
        "prototype of the same method.",
        rows,
        figures=(
            ("plots/single_support_fig5.png", "Angles and angular velocities (figure 5)"),
            ("plots/single_support_fig6.png", "Torques against Winter's moments (figure 6)"),
        ),
        links=(
            ("replay.html", "replay of the simulation (self-contained, opens offline)"),
            ("simulate.json", "simulate.json"),
        ),
    )


def build_demo_report(inverse: dict, simulate: dict) -> str:
    """The report HTML from the two JSON documents the demo writes."""
    sections = [
        _measured_grf_section(inverse),
        _contact_section(inverse),
        _simulation_section(simulate),
    ]
    return build_report_html(
        "humanbody demo: Winter's walk on Pinocchio",
        "Winter's (1990) subject (female, 56.7 kg) built from the Dumas (2007) tables, "
        "her recorded stride, inverse dynamics with a soft ground contact tuned to her "
        "ground reactions, and the underactuated model of single support. Every number "
        "below is read from inverse.json and simulate.json in this folder. The paper's own "
        "error figures are not available to this project: the comparisons are with "
        "Winter's data, and 'reference' gives a prototype's figures where the issues give "
        "them.",
        sections,
        footer={"humanbody": __version__, "python": platform.python_version()},
    )
