"""``humanbody bench``'s trial measurement (``benchmarks/humanbody_bench/trial.py``): an
OpenSim trial's inverse dynamics (from its files, and the core alone) against OpenSim's
InverseDynamicsTool in the same run; and the command as a thin entry point to the
checkout's benchmarks.

Only the document's shape is tested (keys present, positive finite numbers): speed is
reported by the bench, never asserted by a test.
"""

from __future__ import annotations

import json
import math

import pytest
from humanbody_bench import DEFAULT_TRIAL_SETUP, TRIAL_STAGES, format_report
from humanbody_bench.run import compute_ratios
from opensim_peer import require_opensim

from humanbody.cli import bench as cli_bench

TIMINGS = ("trial_id_from_files", "trial_core_id", "opensim_id_tool", *TRIAL_STAGES)
RATIOS = ("trial_id_vs_opensim_id_tool", "trial_core_id_vs_opensim_id_tool")


def positive_finite(value) -> bool:
    return isinstance(value, float) and math.isfinite(value) and value > 0.0


def test_trial_only_quick_bench_reports_the_trial_keys(capsys):
    require_opensim()
    assert cli_bench.main(["--trial-only", "--quick", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    for name in TIMINGS:
        assert positive_finite(document["timings_us"].get(name)), name
        spread = document["spread_us"][name]
        assert spread["rounds"] == document["settings"]["rounds"] >= 1
        assert spread["min"] <= spread["median"] <= spread["max"]
    for name in RATIOS:
        assert positive_finite(document["ratios"].get(name)), name
        assert name in document["targets"]
    timings = document["timings_us"]
    # The ratios are those of the medians of the same rounds.
    assert document["ratios"]["trial_core_id_vs_opensim_id_tool"] == pytest.approx(
        timings["trial_core_id"] / timings["opensim_id_tool"], rel=1e-12
    )
    assert document["settings"]["trial_setup"] == DEFAULT_TRIAL_SETUP
    report = format_report(document)
    assert "trial_id_vs_opensim_id_tool" in report and "InverseDynamicsTool" in report


def test_full_bench_ratios_include_the_trial():
    timings = {"trial_id_from_files": 2.0, "trial_core_id": 0.5, "opensim_id_tool": 4.0}
    ratios = compute_ratios(timings)
    assert ratios["trial_id_vs_opensim_id_tool"] == 0.5
    assert ratios["trial_core_id_vs_opensim_id_tool"] == 0.125
    assert compute_ratios({})["trial_id_vs_opensim_id_tool"] is None


def test_bad_trial_options_exit_1_with_one_line(tmp_path, capsys):
    cases = [
        (["--no-trial", "--opensim-setup", "setup.xml"], "--no-trial"),
        (["--trial-only", "--opensim-setup", str(tmp_path / "none.xml")], "none.xml"),
    ]
    for argv, message in cases:
        assert cli_bench.main(argv) == 1, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err and "Traceback" not in err, err


def test_the_default_trial_is_the_shipped_one():
    from pathlib import Path

    assert Path(DEFAULT_TRIAL_SETUP).is_file(), DEFAULT_TRIAL_SETUP


def test_without_the_checkout_bench_says_so_in_one_line(tmp_path, monkeypatch, capsys):
    """From an installed wheel (no benchmarks/ beside the package): exit 1, one line."""
    monkeypatch.setattr(cli_bench, "BENCHMARKS_DIR", tmp_path / "benchmarks")
    assert cli_bench.main(["--quick"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "source checkout" in err and "pip install -e ." in err, err
