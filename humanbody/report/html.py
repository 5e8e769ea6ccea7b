"""The page of a report: a self-contained HTML document of sections, each with its prose,
a table of metrics against targets, links and figures.

Pure string building (no template engine): the same inputs give the same bytes, and every
number shown is formatted from the dictionaries the caller also writes as JSON, so the
report and the JSON cannot disagree. ``humanbody.report.demo`` and
``humanbody.report.trial_demo`` build the demos' sections.

Examples:
    >>> row = MetricRow("hip moment r", "hip_moment_r", 0.99612, "≥ 0.99", True)
    >>> section = ReportSection("Hip", rows=[row])
    >>> page = build_report_html("Report", "Numbers from run.json.", [section])
    >>> page.startswith("<!DOCTYPE html>"), '<td class="num">0.9961</td>' in page
    (True, True)
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

__all__ = ["MetricRow", "ReportSection", "build_report_html", "format_value"]


@dataclass(frozen=True)
class MetricRow:
    """One line of a metrics table.

    Attributes:
        label: What is measured, for a reader.
        key: The JSON key the value comes from (shown, so the reader can find it).
        value: The measured value.
        target: The target as text (``"≤ 0.03"``), or ``""``.
        met: Whether the target is met (``None`` when there is no target).
        reference: A reference figure as text (e.g. the prototype's), or ``""``.
    """

    label: str
    key: str
    value: float | bool | int | str
    target: str = ""
    met: bool | None = None
    reference: str = ""


@dataclass(frozen=True)
class ReportSection:
    """A titled part of the report: prose, a metrics table and figures."""

    title: str
    text: str = ""
    rows: Sequence[MetricRow] = field(default_factory=tuple)
    figures: Sequence[tuple[str, str]] = field(default_factory=tuple)  # (path, caption)
    links: Sequence[tuple[str, str]] = field(default_factory=tuple)  # (path, label)


def format_value(value: object) -> str:
    """The text a number is shown with: 4 significant digits, booleans as yes/no.

    Examples:
        >>> format_value(0.123456), format_value(True), format_value(70)
        ('0.1235', 'yes', '70')
    """
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }
h1 { font-size: 1.6em; } h2 { margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 1em 0; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.7em; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.met { color: #176f2c; } .missed { color: #b3261e; font-weight: bold; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
code { background: #f4f4f4; padding: 0 0.2em; }
"""


def _table(rows: Sequence[MetricRow]) -> str:
    head = "<tr><th>metric</th><th>JSON key</th><th>value</th><th>target</th>"
    head += "<th>met</th><th>reference</th></tr>"
    lines = [f"<table>{head}"]
    for row in rows:
        if row.met is None:
            met = ""
        else:
            css = "met" if row.met else "missed"
            met = f'<span class="{css}">{"yes" if row.met else "no"}</span>'
        lines.append(
            "<tr>"
            f"<td>{html.escape(row.label)}</td><td><code>{html.escape(row.key)}</code></td>"
            f'<td class="num">{html.escape(format_value(row.value))}</td>'
            f"<td>{html.escape(row.target)}</td><td>{met}</td>"
            f"<td>{html.escape(row.reference)}</td></tr>"
        )
    lines.append("</table>")
    return "\n".join(lines)


def build_report_html(
    title: str,
    intro: str,
    sections: Sequence[ReportSection],
    footer: Mapping[str, str] | None = None,
) -> str:
    """The report as one HTML document (figures referenced by relative path).

    Args:
        title: Page title.
        intro: A paragraph under the title (plain text, escaped).
        sections: The parts of the report.
        footer: Key → value lines printed at the end (e.g. versions).

    Returns:
        The HTML text.
    """
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f"<p>{html.escape(intro)}</p>",
    ]
    for section in sections:
        parts.append(f"<h2>{html.escape(section.title)}</h2>")
        if section.text:
            for paragraph in section.text.split("\n\n"):
                parts.append(f"<p>{html.escape(paragraph)}</p>")
        if section.rows:
            parts.append(_table(section.rows))
        for path, label in section.links:
            parts.append(f'<p><a href="{html.escape(path)}">{html.escape(label)}</a></p>')
        for path, caption in section.figures:
            parts.append(
                f'<figure><img src="{html.escape(path)}" alt="{html.escape(caption)}">'
                f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            )
    if footer:
        parts.append("<h2>Run</h2><table>")
        for key, value in footer.items():
            parts.append(f"<tr><td>{html.escape(key)}</td><td>{html.escape(value)}</td></tr>")
        parts.append("</table>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
