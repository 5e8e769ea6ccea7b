"""A small mutation check: plant plausible mistakes in a copy of the package and show that
each one fails a test (``python tests/mutation_check.py``; not collected by pytest, its
name does not start with ``test_``).

For each mutation the repository's ``humanbody``, ``tests``, ``examples``, ``urdf`` and
``pyproject.toml`` are copied to a temporary folder, one source line is replaced (the
original must occur exactly once, so a mutation that no longer applies is reported, not
silently skipped), and the relevant test files are run there with that copy first on the
path. A mutation is *caught* when pytest fails; the table lists the failing tests.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COPIED = ("humanbody", "tests", "examples", "urdf", "pyproject.toml")

#: (name, file, original, mutated, test files)
MUTATIONS = (
    (
        "left leg's accelerations not shifted by half a stride",
        "humanbody/io/winter.py",
        'alpha[f"left_{part}"] = shift_half_stride(alpha[f"right_{part}"])',
        'alpha[f"left_{part}"] = alpha[f"right_{part}"].copy()',
        ("tests/test_trajectory.py",),
    ),
    (
        "rmse halved in compare.py",
        "humanbody/compare.py",
        "return float(np.sqrt(np.mean((a - b) ** 2)))",
        "return 0.5 * float(np.sqrt(np.mean((a - b) ** 2)))",
        ("tests/test_compare_metrics.py",),
    ),
    (
        "ContactParams accepts a negative D_y",
        "humanbody/contact/params.py",
        '"D_y_Ns_per_m": (0.0, 1.0e5),',
        '"D_y_Ns_per_m": (-1.0e5, 1.0e5),',
        ("tests/test_contact.py",),
    ),
    (
        "ContactParams accepts K_y = 0",
        "humanbody/contact/params.py",
        '"K_y_N_per_m": (1.0e2, 1.0e7),',
        '"K_y_N_per_m": (0.0, 1.0e7),',
        ("tests/test_contact.py",),
    ),
    (
        "contact law: horizontal damper's sign flipped",
        "humanbody/contact/law.py",
        "f_x = -K_x_N_per_m * (x_m - anchor_x_m) - D_x_Ns_per_m * vx_m_s",
        "f_x = -K_x_N_per_m * (x_m - anchor_x_m) + D_x_Ns_per_m * vx_m_s",
        ("tests/test_contact.py",),
    ),
    (
        "root velocity not rotated into the pelvis frame",
        "humanbody/trial/trajectory.py",
        "            cos * velocity[:, 0] + sin * velocity[:, 1],\n"
        "            -sin * velocity[:, 0] + cos * velocity[:, 1],",
        "            velocity[:, 0],\n            velocity[:, 1],",
        ("tests/test_trajectory.py",),
    ),
    (
        "Dumas' imaginary radius: sign dropped",
        "humanbody/model/anthropometry.py",
        "return -(float(text[:-1]) ** 2)",
        "return float(text[:-1]) ** 2",
        ("tests/test_anthropometry.py", "tests/test_model.py"),
    ),
    (
        "root residual rotated to the world by the transpose",
        "humanbody/dynamics/stride_kinematics.py",
        "[cos * tau_root[:, 0] - sin * tau_root[:, 1],"
        " sin * tau_root[:, 0] + cos * tau_root[:, 1]]",
        "[cos * tau_root[:, 0] + sin * tau_root[:, 1],"
        " -sin * tau_root[:, 0] + cos * tau_root[:, 1]]",
        ("tests/test_identities.py",),
    ),
    (
        "a bool taken as a number (_validate)",
        "humanbody/_validate.py",
        "if _is_bool(value) or isinstance(value, str | bytes):",
        "if isinstance(value, str | bytes):",
        ("tests/test_contact.py",),
    ),
    (
        "load_model does not check the URDF inertials",
        "humanbody/model/load.py",
        "    check_urdf_inertials(text)\n",
        "",
        ("tests/test_model.py",),
    ),
    (
        "Subject's plausibility (BMI) not checked",
        "humanbody/model/anthropometry.py",
        "        if self.check_plausible:\n            _check_plausible_body(",
        "        if False:\n            _check_plausible_body(",
        ("tests/test_anthropometry.py",),
    ),
    (
        "a ramp's level derivatives swapped (drives)",
        "humanbody/underactuated/drives.py",
        "d_dp[level_iv[j], level_columns[j, i]] = 1.0 - w",
        "d_dp[level_iv[j], level_columns[j, i]] = w",
        ("tests/test_ramps.py",),
    ),
    (
        "the batch's torques ignore the ramp",
        "humanbody/underactuated/drives.py",
        "actuation = (1.0 - w) * levels[:, i] + w * levels[:, i + 1]",
        "actuation = levels[:, i]",
        ("tests/test_ramps.py",),
    ),
    (
        "a ramped step torque jumps at the ramp's middle",
        "humanbody/underactuated/drives.py",
        "return (1.0 - w) * self.levels_Nm[i] + w * self.levels_Nm[i + 1]",
        "return self.levels_Nm[i + (w >= 0.5)]",
        ("tests/test_ramps.py",),
    ),
    (
        "ramp 0 built as a ramped step torque",
        "humanbody/underactuated/drives.py",
        "if check_ramp(ramp_s, times, role) > 0.0:",
        "if check_ramp(ramp_s, times, role) >= 0.0:",
        ("tests/test_ramps.py",),
    ),
)


def run(name: str, file: str, original: str, mutated: str, tests: tuple[str, ...]) -> str:
    with tempfile.TemporaryDirectory(prefix="humanbody-mutant-") as folder:
        copy = Path(folder)
        for item in COPIED:
            source = ROOT / item
            if source.is_dir():
                shutil.copytree(source, copy / item, ignore=shutil.ignore_patterns("__pycache__"))
            else:
                shutil.copy2(source, copy / item)
        target = copy / file
        text = target.read_text(encoding="utf-8")
        if text.count(original) != 1:
            return f"NOT APPLIED ({text.count(original)} matches of the original in {file})"
        target.write_text(text.replace(original, mutated), encoding="utf-8")
        env = {**os.environ, "PYTHONPATH": str(copy), "MPLBACKEND": "Agg"}
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        where = subprocess.run(
            [sys.executable, "-c", "import humanbody; print(humanbody.__file__)"],
            cwd=copy,
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        if not where.stdout.strip().startswith(str(copy)):
            return f"NOT RUN (humanbody imported from {where.stdout.strip()!r})"
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "pytest",
                "-q",
                "-rf",
                "-p",
                "no:cacheprovider",
                "-m",
                "not browser",
                *tests,
            ],
            cwd=copy,
            env=env,
            capture_output=True,
            text=True,
            timeout=1800,
        )
        failed = re.findall(r"^FAILED (\S+)", done.stdout, re.MULTILINE)
        if done.returncode == 0:
            return "NOT CAUGHT (every test passed)"
        if not failed:
            return f"ERROR (pytest exit {done.returncode}): {done.stdout[-300:]}"
        shown = ", ".join(f.split("/")[-1] for f in failed[:3])
        more = f" and {len(failed) - 3} more" if len(failed) > 3 else ""
        return f"caught by {len(failed)}: {shown}{more}"


def main() -> int:
    rows = []
    for name, file, original, mutated, tests in MUTATIONS:
        outcome = run(name, file, original, mutated, tests)
        rows.append((name, outcome))
        print(f"{name:<55} {outcome}", flush=True)
    missed = [name for name, outcome in rows if not outcome.startswith("caught")]
    print(f"\n{len(rows) - len(missed)} of {len(rows)} mutations caught")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
