"""An OpenSim trial's inverse dynamics against OpenSim's own InverseDynamicsTool on the same
setup, in the same rounds: from the files to the moments in one process (each stage also
reported on its own), and the core inverse dynamics alone (the trial's q, v, a and
reactions given). Needs ``opensim``: without it nothing is measured and a note says so."""

from __future__ import annotations

import os
import time
from pathlib import Path

import humanbody
from humanbody.exceptions import HumanbodyError

from .timing import FULL, QUICK, Settings, interleaved_rounds, machine, spread, versions

__all__ = [
    "DEFAULT_TRIAL_SETUP",
    "TRIAL_STAGES",
    "TRIAL_TARGETS",
    "run_trial_benchmark",
    "trial_measurements",
    "trial_ratios",
]

DEFAULT_TRIAL_SETUP = str(
    Path(humanbody.__file__).resolve().parent
    / "data"
    / "opensim_subject01_walk1"
    / "subject01_Setup_InverseDynamics.xml"
)
"""The trial measured by default: OpenSim's subject01 walk shipped in humanbody/data."""
TRIAL_TARGETS = {"trial_id_vs_opensim_id_tool": 0.1, "trial_core_id_vs_opensim_id_tool": 0.01}
"""Targets of the trial's ratios (≤)."""
TRIAL_STAGES = ("trial_stage_load_opensim_trial", "trial_stage_load_model", "trial_stage_inverse")
"""The stages of the trial's inverse dynamics from its files, each also reported alone."""


def trial_measurements(
    settings: Settings, notes: list[str], setup: str, strict: bool
) -> tuple[dict, dict[str, list[float]]]:
    """(name → measure() of the trial's inverse dynamics from its files, of the core
    inverse dynamics alone and of OpenSim's InverseDynamicsTool; the per-stage samples of
    the from-files measure, filled as it runs).

    Without ``opensim`` nothing is measured (a note says so). A trial that fails to load
    raises when ``strict`` (a setup the user named), else becomes a note.
    """
    from humanbody.dynamics.inverse import inverse_dynamics
    from humanbody.exceptions import MissingDependencyError
    from humanbody.io.opensim_tool import run_opensim_inverse_dynamics
    from humanbody.io.opensim_trial import load_opensim_trial
    from humanbody.model.load import load_model

    try:
        trial = load_opensim_trial(setup)
        body = load_model(trial.subject)
    except MissingDependencyError as error:
        notes.append(
            f"trial inverse dynamics and OpenSim's InverseDynamicsTool not measured: {error}"
        )
        return {}, {}
    except HumanbodyError as error:
        if strict:
            raise
        notes.append(f"trial inverse dynamics not measured, the trial does not load: {error}")
        return {}, {}
    stages: dict[str, list[float]] = {name: [] for name in TRIAL_STAGES}
    recording = [False]  # the warm-up call is not recorded

    def id_of(body, trial):
        return inverse_dynamics(
            body, trial.trajectory, measured_grf=trial, left_foot="model", periodic=False
        )

    def from_files() -> float:
        start = time.perf_counter()
        loaded = load_opensim_trial(setup)
        loaded_at = time.perf_counter()
        model = load_model(loaded.subject)
        modelled_at = time.perf_counter()
        id_of(model, loaded)
        end = time.perf_counter()
        if recording[0]:
            for name, span in zip(
                TRIAL_STAGES,
                (loaded_at - start, modelled_at - loaded_at, end - modelled_at),
                strict=True,
            ):
                stages[name].append(1e6 * span)
        recording[0] = True
        return 1e6 * (end - start)

    def core() -> float:
        start = time.perf_counter()
        for _ in range(settings.trial_core_calls):
            id_of(body, trial)
        return 1e6 * (time.perf_counter() - start) / settings.trial_core_calls

    def opensim_tool() -> float:
        return 1e6 * run_opensim_inverse_dynamics(setup).wall_s

    notes.append(
        f"trial: {os.path.basename(setup)}, {trial.trajectory.n_samples} frames"
        f" {trial.trajectory.time_s[0]:g}–{trial.trajectory.time_s[-1]:g} s, measured"
        " reactions on both feet; from files = load_opensim_trial + load_model +"
        " inverse_dynamics (no file written); OpenSim = InverseDynamicsTool.run() alone"
        f" (reads, filters, computes, writes its .sto); core: {settings.trial_core_calls}"
        " calls per round"
    )
    measures = {
        "trial_id_from_files": from_files,
        "trial_core_id": core,
        "opensim_id_tool": opensim_tool,
    }
    return measures, stages


def ratio(timings: dict, numerator: str, denominator: str) -> float | None:
    """The ratio of two medians, ``None`` when either was not measured."""
    if numerator in timings and denominator in timings and timings[denominator] > 0.0:
        return timings[numerator] / timings[denominator]
    return None


def trial_ratios(timings: dict) -> dict:
    """The trial's ratios: from files, and the core, against OpenSim's tool."""
    return {
        "trial_id_vs_opensim_id_tool": ratio(timings, "trial_id_from_files", "opensim_id_tool"),
        "trial_core_id_vs_opensim_id_tool": ratio(timings, "trial_core_id", "opensim_id_tool"),
    }


def run_trial_benchmark(setup: str | None = None, quick: bool = False) -> dict:
    """Only the trial's measurements (module docstring), in interleaved rounds.

    Args:
        setup: An OpenSim InverseDynamicsTool setup .xml (default
            `DEFAULT_TRIAL_SETUP`, OpenSim's subject01 walk).
        quick: 2 rounds and 5 core calls per round instead of 5 and 200.

    Returns:
        ``{"machine", "versions", "settings", "timings_us", "spread_us", "ratios",
        "targets", "notes"}`` as `run_benchmark`, with the trial's entries only
        (``timings_us`` and ``ratios`` empty, and a note, without ``opensim``).

    Raises:
        HumanbodyError: The trial cannot be loaded or OpenSim's tool fails on it.
    """
    settings = QUICK if quick else FULL
    notes: list[str] = []
    setup = DEFAULT_TRIAL_SETUP if setup is None else os.fspath(setup)
    measures, stages = trial_measurements(settings, notes, setup, strict=True)
    samples = interleaved_rounds(measures, settings.rounds)
    samples.update({name: values for name, values in stages.items() if values})
    spreads = {name: spread(values) for name, values in samples.items()}
    timings = {name: summary["median"] for name, summary in spreads.items()}
    notes.append(f"{settings.rounds} interleaved rounds after one warm-up call of each")
    return {
        "machine": machine(),
        "versions": versions(),
        "settings": {
            "quick": quick,
            "rounds": settings.rounds,
            "trial_setup": setup,
            "trial_core_calls": settings.trial_core_calls,
        },
        "timings_us": timings,
        "spread_us": spreads,
        "ratios": {k: v for k, v in trial_ratios(timings).items() if v is not None},
        "targets": dict(TRIAL_TARGETS),
        "notes": notes,
    }
