"""``humanbody demo --opensim-setup`` and ``humanbody tune --opensim-setup``: the files, the
numbers they carry, and nothing half-written when interrupted."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from opensim_peer import require_opensim

from humanbody.cli.main import main
from humanbody.exceptions import InputError
from humanbody.io.storage import read_storage

SETUP = (
    Path(__file__).resolve().parents[1]
    / "humanbody"
    / "data"
    / "opensim_subject01_walk1"
    / "subject01_Setup_InverseDynamics.xml"
)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    require_opensim()
    from humanbody.pipeline.trial_demo import run_trial_demo

    out = tmp_path_factory.mktemp("demo") / "trial"
    return out, run_trial_demo(SETUP, out).documents


@pytest.mark.slow
def test_every_file_is_written(report):
    from humanbody.pipeline.trial_demo import TRIAL_DEMO_FILES

    out, _ = report
    for name in TRIAL_DEMO_FILES:
        assert (out / name.format(name="subject01_walk1")).is_file(), name
    # Only the report beside it: no staging folder left in the parent.
    assert sorted(p.name for p in out.parent.iterdir()) == ["trial"]
    assert oct(out.stat().st_mode & 0o777) != oct(0o700)


@pytest.mark.slow
def test_report_carries_the_runs_numbers(report):
    """inverse.json is the inverse dynamics against OpenSim run now; the .sto's knee column
    is the JSON's source; the report shows the same numbers (4 digits)."""
    out, documents = report
    inverse = json.loads((out / "inverse.json").read_text())
    assert inverse["trial"]["reference"].startswith("OpenSim")
    metrics = inverse["metrics_measured_grf"]
    # The targets, met on this trial (tests/test_opensim_trial.py measures them).
    assert metrics["knee_moment_rmse_Nm_per_kg"] <= 0.04
    assert metrics["left_knee_moment_r"] >= 0.99
    assert metrics == pytest.approx(documents["inverse"]["metrics_measured_grf"], rel=1e-5)
    sto = read_storage(out / "moments.sto")
    assert sto.labels[:3] == (
        "hip_flexion_r_moment",
        "knee_angle_r_moment",
        "ankle_angle_r_moment",
    )
    html = (out / "index.html").read_text()
    assert f"{metrics['knee_moment_rmse_Nm_per_kg']:.4g}" in html
    tune = json.loads((out / "tune.json").read_text())
    for key in ("grf_vertical_r", "left_grf_vertical_r", "grf_horizontal_rmse_bw"):
        assert key in tune["metrics"]
    assert "with_trial_sole_at_floor" in tune["cross_trial_winter_contact"]


def test_interrupted_report_leaves_nothing(tmp_path, monkeypatch):
    """Ctrl-C in the middle (while the replay is written): no report folder, no staging."""
    require_opensim()
    import humanbody.replay.html as replay
    from humanbody.pipeline.trial_demo import run_trial_demo

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(replay, "write_replay_html", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_trial_demo(SETUP, tmp_path / "trial")
    assert list(tmp_path.iterdir()) == []


def test_a_non_empty_folder_is_refused(tmp_path):
    from humanbody.pipeline.trial_demo import run_trial_demo

    (tmp_path / "trial").mkdir()
    (tmp_path / "trial" / "mine.txt").write_text("keep")
    with pytest.raises(InputError, match="--force"):
        run_trial_demo(SETUP, tmp_path / "trial")
    assert (tmp_path / "trial" / "mine.txt").read_text() == "keep"


@pytest.mark.slow
def test_cli_tune_on_a_trial(capsys):
    require_opensim()
    assert main(["tune", "--opensim-setup", str(SETUP), "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert set(document) >= {"trial", "params", "metrics", "diagnostics"}
    assert document["params"]["K_y_N_per_m"] > 0
    # A tuned contact carries the body: its vertical reaction follows the plates'.
    assert document["metrics"]["grf_vertical_r"] > 0.8
    assert document["metrics"]["left_grf_vertical_r"] > 0.8
