"""Every example runs headless and prints what its docstring promises: its numbers are
read back from stdout and checked, and the files it says it writes exist."""

import os
import re
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("[0-9][0-9]_*.py"))
NUMBER = r"([-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)"


def numbers(pattern: str, text: str) -> list[float]:
    """The numbers of the first line matching ``pattern`` (NUMBER marks each)."""
    found = re.search(pattern.replace("NUMBER", NUMBER), text, re.MULTILINE)
    assert found, f"no line matches {pattern!r} in:\n{text}"
    return [float(g) for g in found.groups()]


def check_build_model(out: str, folder: Path) -> None:
    assert numbers(r"model: NUMBER kg, nq = NUMBER, nv = NUMBER", out) == [56.7, 10, 9]
    masses = [float(m) for m in re.findall(r"^\s+\w+\s+(\d+\.\d+) kg", out, re.MULTILINE)]
    assert len(masses) == 7 and sum(masses) == pytest.approx(56.7, abs=0.03)  # 2-digit print
    joints = out.split("sagittal joints:")[1].split()
    assert [j.strip(",") for j in joints] == [
        f"{s}_{j}" for s in ("right", "left") for j in ("hip", "knee", "ankle")
    ]


def check_winter_stride(out: str, folder: Path) -> None:
    assert numbers(r"NUMBER frames at NUMBER Hz, NUMBER kg", out) == [106, 69.9, 56.7]
    assert numbers(r"stride: NUMBER samples over NUMBER s", out) == [70, 0.987]
    right = numbers(r"right_knee\s+NUMBER° … \s*NUMBER°", out)
    left = numbers(r"left_knee\s+NUMBER° … \s*NUMBER°", out)
    # Winter's knee flexes to about 60° in swing; the left is the right half a stride later.
    assert -65.0 < right[0] < -55.0 and -5.0 < right[1] < 5.0
    assert left == pytest.approx(right, abs=1.0)


def check_inverse_dynamics(out: str, folder: Path) -> None:
    measured = out.split("tuned contact")[0]
    for joint in ("ankle", "knee", "hip"):
        rmse, r = numbers(rf"{joint}\s+moment RMSE NUMBER N·m/kg, r NUMBER", measured)
        # With his own GRF, Winter's moments come back (0.008-0.05 N·m/kg measured).
        assert rmse < 0.1 and r > 0.99, (joint, rmse, r)
    (k_y,) = numbers(r"K_y NUMBER N/m per point", out)
    assert 1e4 < k_y < 3e4  # 18 300 N/m (docs/inverse.md)
    rmse, r = numbers(r"vertical GRF\s+RMSE NUMBER BW, r NUMBER", out)
    assert rmse < 0.15 and r > 0.9


def check_underactuated(out: str, folder: Path) -> None:
    assert "upright: True" in out
    for joint in (*(f"{p}_{j}" for p in ("stance", "swing") for j in ("hip", "knee", "ankle")),):
        angle, r, velocity = numbers(rf"{joint}\s+NUMBER\s+NUMBER\s+NUMBER$", out)
        # A short fit (HUMANBODY_EXAMPLE_QUICK): within a few degrees already (≤ 1° seen).
        assert angle < 5.0 and r > 0.8 and velocity < 2.0, (joint, angle, r, velocity)
    for name in ("underactuated_fig5.png", "underactuated_fig6.png"):
        assert f"wrote {name}" in out
        assert (folder / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def check_replay(out: str, folder: Path) -> None:
    (size_mb,) = numbers(r"wrote winter_stride.html \(NUMBER MB\)", out)
    path = folder / "winter_stride.html"
    assert path.stat().st_size / 1e6 == pytest.approx(size_mb, abs=0.06)
    text = path.read_text(encoding="utf-8")
    assert text.lstrip().lower().startswith("<!doctype html") or "<html" in text[:500]
    assert "http://" not in text.split("<script", 1)[0]  # nothing fetched before the scene


def check_opensim_trial(out: str, folder: Path) -> None:
    assert numbers(r"trial subject01_walk1: NUMBER frames, NUMBER kg", out) == [73, 72.6]
    assert numbers(r"right single support NUMBER–NUMBER s", out) == [0.788, 1.245]
    for side in ("right", "left"):
        for joint in ("hip", "knee", "ankle"):
            pattern = rf"{side}\s+{joint}\s+RMSE NUMBER N·m/kg, r NUMBER"
            rmse, r = numbers(pattern, out)
            # Against OpenSim's own tool on the same setup: 0.012-0.060 N·m/kg measured.
            assert rmse < 0.1 and r > 0.99, (side, joint, rmse, r)
    assert "wrote subject01_moments.sto" in out
    assert "endheader" in (folder / "subject01_moments.sto").read_text(encoding="utf-8")
    (difference,) = numbers(r"moments equal to NUMBER N·m", out)
    assert difference < 1e-9  # the trial from arrays gives the same moments


def check_moment_error(out: str, folder: Path) -> None:
    for title in ("Winter, right", "subject01, right", "subject01, left"):
        for joint in ("hip", "knee", "ankle"):
            pattern = (
                rf"{title}\s+{joint}\s+total NUMBER vertical NUMBER horizontal NUMBER"
                r" point NUMBER"
            )
            total, *parts = numbers(pattern, out)
            # An RMS of a sum is at most the sum of the parts' RMS; each part is an error
            # a tuned contact makes, well above rounding (0.05-0.7 N·m/kg measured).
            assert 0.0 < total <= sum(parts) + 1e-3, (title, joint, total, parts)
    assert (folder / "moment_error_parts.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


CHECKS = {
    "01_build_model.py": check_build_model,
    "02_winter_stride.py": check_winter_stride,
    "03_inverse_dynamics.py": check_inverse_dynamics,
    "04_underactuated_single_support.py": check_underactuated,
    "05_replay.py": check_replay,
    "06_opensim_trial.py": check_opensim_trial,
    "07_moment_error.py": check_moment_error,
}


def test_there_are_examples():
    assert len(EXAMPLES) >= 2


def test_every_example_has_a_check():
    assert {p.name for p in EXAMPLES} == set(CHECKS)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, tmp_path):
    assert runpy.run_path(str(path)).get("__doc__"), "every example starts with a docstring"
    env = {**os.environ, "HUMANBODY_EXAMPLE_QUICK": "1", "MPLBACKEND": "Agg"}
    result = subprocess.run(
        [sys.executable, str(path)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    CHECKS[path.name](result.stdout, tmp_path)
