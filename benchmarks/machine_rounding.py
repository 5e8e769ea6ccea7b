"""The underactuated fit on other machines' arithmetic, emulated on this one: does a CPU of
another family find another minimum?

    python benchmarks/machine_rounding.py           # about a minute (longer the first time)
    python benchmarks/machine_rounding.py --json
    python benchmarks/machine_rounding.py --jacobian finite-difference   # the fit of before

Of what ``humanbody simulate`` computes, only three libraries choose their machine code by
the CPU they run on, and each can be told to choose as on another CPU:

* **OpenBLAS** (numpy's and scipy's BLAS and LAPACK: the least-squares step's SVD of the
  fit's Jacobian) picks its kernels at start-up; ``OPENBLAS_CORETYPE`` names another
  family's (``Sandybridge``: AVX without FMA, Intel 2011–2013; ``Prescott``: SSE3 only).
  A CPU runs only the kernels of its own family and older ones, so the newer ones
  (``SkylakeX``: AVX-512) are tried and reported as not runnable where they are not.
* **numpy**'s universal functions dispatch on the CPU's SIMD level;
  ``NPY_DISABLE_CPU_FEATURES=X86_V3`` keeps them at the baseline (SSE4.2, no AVX2/FMA).
* **Numba** compiles the kernels for the host CPU; ``NUMBA_CPU_NAME=nehalem`` compiles them
  for a 2008 CPU without AVX (its own entries in the disk cache: the first run compiles).

Pinocchio's wheel is compiled once for the x86-64 baseline and runs the same code on any
x86-64 CPU. Each configuration runs ``humanbody simulate --json --csv`` in a fresh process
(Winter's single support, the tuned contact, the exact Jacobian, the default step) and is
compared with this CPU's own run: are the simulated motions identical to the last digit
of the CSV (17 significant digits), and by how much do the fit's cost and angle RMSEs
move? The issue's bound on the latter is 0.05°.

Only this script sets these variables, for its own child processes; the tests and CI
never do.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROUNDING_BOUND_DEG = 0.05
"""The largest angle-RMSE change between machines that counts as the same fit [°]."""
MACHINES = {
    "this CPU": {},
    "OpenBLAS Sandybridge kernels": {"OPENBLAS_CORETYPE": "Sandybridge"},
    "OpenBLAS Prescott kernels": {"OPENBLAS_CORETYPE": "Prescott"},
    "OpenBLAS SkylakeX kernels (AVX-512)": {"OPENBLAS_CORETYPE": "SkylakeX"},
    "numpy without AVX2/FMA": {"NPY_DISABLE_CPU_FEATURES": "X86_V3"},
    "Numba for a Nehalem CPU": {"NUMBA_CPU_NAME": "nehalem"},
}
"""Name → the environment variables that emulate that machine's arithmetic."""
TIMEOUT_S = 900.0
"""The longest one fit may take (the Numba recompile included) before it counts as failed."""


def run_fit(environment: dict[str, str], folder: Path, jacobian: str = "exact") -> dict:
    """``humanbody simulate --json --csv --jacobian JACOBIAN`` in a child process with
    ``environment`` added:
    {"status", "document", "csv", "core"}; status "ok", "not runnable" (the CPU refused the
    kernels: a signal) or "failed"."""
    csv = folder / "motion.csv"
    env = {**os.environ, **environment, "OPENBLAS_VERBOSE": "2"}
    command = [sys.executable, "-m", "humanbody", "simulate", "--json", "--csv", str(csv)]
    command += ["--jacobian", jacobian]
    done = subprocess.run(
        command, env=env, capture_output=True, text=True, timeout=TIMEOUT_S, check=False
    )
    cores = [line.split(":", 1)[1].strip() for line in done.stderr.splitlines() if "Core:" in line]
    core = cores[0] if cores else None
    if done.returncode < 0:
        return {"status": "not runnable", "core": core, "signal": -done.returncode}
    if done.returncode != 0:
        return {"status": "failed", "core": core, "error": done.stderr.strip()[-500:]}
    return {"status": "ok", "core": core, "document": json.loads(done.stdout), "csv": csv}


def compare(reference: dict, other: dict) -> dict:
    """How ``other``'s fit differs from ``reference``'s (both from `run_fit`, status ok):
    identical motion, cost change, evaluations, largest angle-RMSE change [°]."""
    ref_metrics, metrics = reference["document"]["metrics"], other["document"]["metrics"]
    ref_cost, cost = reference["document"]["params"]["cost"], other["document"]["params"]["cost"]
    changes = {
        key.removesuffix("_angle_rmse_deg"): metrics[key] - value
        for key, value in ref_metrics.items()
        if key.endswith("_angle_rmse_deg")
    }
    largest = max(abs(change) for change in changes.values())
    return {
        "identical_motion": Path(reference["csv"]).read_bytes() == Path(other["csv"]).read_bytes(),
        "cost": cost,
        "cost_change": cost - ref_cost,
        "iterations": other["document"]["params"]["iterations"],
        "angle_rmse_change_deg": changes,
        "max_abs_angle_rmse_change_deg": largest,
        "within_bound": largest < ROUNDING_BOUND_DEG,
    }


def study(jacobian: str = "exact", progress=print) -> dict:
    """Every machine of `MACHINES`, compared with this CPU's run, with the fit's
    ``jacobian`` (``exact`` or ``finite-difference``)."""
    found: dict = {"bound_deg": ROUNDING_BOUND_DEG, "jacobian": jacobian, "machines": {}}
    with tempfile.TemporaryDirectory(prefix="humanbody-machines-") as tmp:
        runs = {}
        for k, (name, environment) in enumerate(MACHINES.items(), start=1):
            progress(f"[{k}/{len(MACHINES)}] {name}")
            folder = Path(tmp) / f"run{k}"
            folder.mkdir()
            runs[name] = run_fit(environment, folder, jacobian)
        reference = runs["this CPU"]
        if reference["status"] != "ok":
            raise RuntimeError(f"the fit failed on this CPU: {reference.get('error')}")
        for name, run in runs.items():
            entry = {"environment": MACHINES[name], "status": run["status"], "core": run["core"]}
            if run["status"] == "ok":
                entry |= compare(reference, run)
            found["machines"][name] = entry
    return found


def format_table(found: dict) -> str:
    """The study as a Markdown table."""
    lines = [
        "| machine | OpenBLAS core | motion | cost | evaluations"
        " | largest angle-RMSE change [°] |",
        "|---|---|---|---:|---:|---:|",
    ]
    for name, entry in found["machines"].items():
        if entry["status"] != "ok":
            lines.append(f"| {name} | {entry['core'] or '—'} | {entry['status']} | | | |")
            continue
        motion = "identical" if entry["identical_motion"] else "differs"
        lines.append(
            f"| {name} | {entry['core'] or '—'} | {motion} | {entry['cost']:.14g} |"
            f" {entry['iterations']} | {entry['max_abs_angle_rmse_change_deg']:.2g} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--jacobian",
        choices=("exact", "finite-difference"),
        default="exact",
        help="the fit's Jacobian (default: exact; finite-difference: the fit of before)",
    )
    args = parser.parse_args(argv)
    progress = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
    found = study(args.jacobian, progress)
    print(json.dumps(found, indent=2) if args.json else format_table(found))
    ran = [entry for entry in found["machines"].values() if entry["status"] == "ok"]
    return 0 if all(entry["within_bound"] for entry in ran) else 1


if __name__ == "__main__":
    sys.exit(main())
