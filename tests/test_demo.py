"""`humanbody demo`: every promised file, the report equal to the JSON, determinism."""

import json
import re
from html import unescape

import pytest

from humanbody.cli.main import main
from humanbody.pipeline.demo import DEMO_FILES
from humanbody.report.html import format_value

#: Measurements of the run itself (wall times): the only entries allowed to differ.
TIMING_KEYS = {"wall_s", "fit_wall_s", "command_wall_s"}


@pytest.fixture(scope="module")
def demo_dirs(tmp_path_factory):
    first = tmp_path_factory.mktemp("demo") / "out"
    second = tmp_path_factory.mktemp("demo") / "out"
    assert main(["demo", "--out", str(first)]) == 0
    assert main(["demo", "--out", str(second)]) == 0
    return first, second


def test_every_file_is_written(demo_dirs):
    out, _ = demo_dirs
    for name in DEMO_FILES:
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, name
    for name in ("plots/inverse_grf.png", "plots/single_support_fig5.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    html = (out / "replay.html").read_text()
    assert "http://" not in html.replace("http://www.w3.org", "") and "https://" not in html


def _report_rows(html):
    """(JSON key, shown value) of every metrics row of the report."""
    cells = re.findall(r"<td><code>([^<]+)</code></td><td class=\"num\">([^<]*)</td>", html)
    return [(unescape(k), unescape(v)) for k, v in cells]


def test_report_numbers_equal_the_json(demo_dirs):
    out, _ = demo_dirs
    inverse = json.loads((out / "inverse.json").read_text())
    simulate = json.loads((out / "simulate.json").read_text())
    sources = [
        inverse["metrics_measured_grf"],
        inverse["metrics_measured_grf_winter1990_bsip"],
        inverse["metrics"],
        simulate["metrics"],
    ]
    rows = _report_rows((out / "index.html").read_text())
    assert len(rows) >= 30
    for key, shown in rows:
        candidates = {format_value(source[key]) for source in sources if key in source}
        assert shown in candidates, (key, shown, candidates)


def test_same_command_same_bytes(demo_dirs):
    first, second = demo_dirs
    for name in DEMO_FILES:
        if name.endswith((".png", ".html")) or name == "simulate.json":
            continue
        assert (first / name).read_bytes() == (second / name).read_bytes(), name
    a, b = (json.loads((d / "simulate.json").read_text()) for d in demo_dirs)
    for document in (a, b):
        for key in TIMING_KEYS:
            document["metrics"].pop(key, None)
    assert a == b
    for name in ("plots/inverse_grf.png", "plots/single_support_fig6.png", "index.html"):
        assert (first / name).read_bytes() == (second / name).read_bytes(), name


def test_refuses_a_non_empty_folder(tmp_path, capsys):
    (tmp_path / "keep.txt").write_text("mine")
    assert main(["demo", "--out", str(tmp_path)]) == 1
    assert "--force" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


#: The demo's figures as docs/validation.md reports them, with the band a rerun may move
#: them in. The measured-GRF moments are plain arithmetic on Winter's data (no fit): ±5 %,
#: two-sided, since a lower error would mean the model or the data handling changed too.
#: The tuned contact and the shooting fit are optimisations that rounding can move between
#: nearby minima (docs/forward.md): one-sided bands at about twice the documented value.
MEASURED_GRF_NM_PER_KG = {"ankle": 0.0078, "knee": 0.0140, "hip": 0.0501}
SINGLE_SUPPORT_DEG = {
    "stance_hip": 1.26,
    "stance_knee": 1.49,
    "stance_ankle": 3.01,
    "swing_hip": 0.29,
    "swing_knee": 0.50,
    "swing_ankle": 0.36,
    "trunk": 0.56,
}
#: The simulated ground reaction of single support against Winter's measured one: the
#: targets the objective's reaction term meets (documented 0.872 and 0.081 BW).
SINGLE_SUPPORT_GRF = {"grf_vertical_r": 0.8, "grf_vertical_rmse_bw": 0.12}


def test_figures_stay_where_the_docs_put_them(demo_dirs):
    out, _ = demo_dirs
    inverse = json.loads((out / "inverse.json").read_text())
    simulate = json.loads((out / "simulate.json").read_text())
    measured = inverse["metrics_measured_grf"]
    for joint, value in MEASURED_GRF_NM_PER_KG.items():
        assert measured[f"{joint}_moment_rmse_Nm_per_kg"] == pytest.approx(value, rel=0.05)
    tuned = inverse["metrics"]
    assert tuned["grf_vertical_r"] == pytest.approx(0.942, abs=0.01)
    assert tuned["grf_vertical_rmse_bw"] == pytest.approx(0.090, abs=0.01)
    for role, value in SINGLE_SUPPORT_DEG.items():
        # Twice the documented value, but never beyond the angle targets (docs/validation.md).
        bound = min(2.0 * value + 0.1, {"stance_ankle": 4.5, "trunk": 1.5}.get(role, 99.0))
        assert simulate["metrics"][f"{role}_angle_rmse_deg"] <= bound, role
    assert simulate["metrics"]["grf_vertical_r"] >= SINGLE_SUPPORT_GRF["grf_vertical_r"]
    assert (
        simulate["metrics"]["grf_vertical_rmse_bw"] <= SINGLE_SUPPORT_GRF["grf_vertical_rmse_bw"]
    )
