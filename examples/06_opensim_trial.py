"""Your own trial: OpenSim's subject01 walk through humanbody, from its setup file.

Shows: an OpenSim InverseDynamicsTool setup read as a trial (the model posed with the
``opensim`` package, both feet's force plates, events from each foot's force), its
inverse dynamics with the measured reactions against OpenSim's own inverse dynamics run on
the same setup, the moments written as an OpenSim storage file, and the same trial rebuilt
from plain arrays (what a user without OpenSim files does).
Prints the events, each joint's moment RMSE and r over its foot's stance, and the path of
the storage file it writes (into the folder given, default the current one).
"""

import sys
from importlib import resources
from pathlib import Path

from humanbody.io.opensim_trial import load_opensim_trial
from humanbody.pipeline.trial import run_trial_inverse, with_opensim_reference, write_moments_sto
from humanbody.trial.record import Trial


def main(out_dir: str) -> None:
    setup = resources.files("humanbody") / "data/opensim_subject01_walk1"
    setup = Path(str(setup)) / "subject01_Setup_InverseDynamics.xml"
    trial = load_opensim_trial(setup)
    print(f"trial {trial.name}: {trial.n_samples} frames, {trial.body_mass_kg:.1f} kg")
    for side in ("right", "left"):
        events = trial.events[side]
        print(
            f"  {side:<5} heel strikes {', '.join(f'{t:.3f}' for t in events.heel_strike_s)} s;"
            f" toe-offs {', '.join(f'{t:.3f}' for t in events.toe_off_s)} s"
        )
    start, end = trial.single_support_window("right")
    print(f"right single support {start:.3f}–{end:.3f} s")

    trial = with_opensim_reference(trial, setup)  # runs OpenSim's own tool on the setup
    run = run_trial_inverse(trial)
    print(f"against {trial.reference_name}, each foot's stance:")
    for prefix, side in (("", "right"), ("left_", "left")):
        for joint in ("hip", "knee", "ankle"):
            rmse = run.metrics[f"{prefix}{joint}_moment_rmse_Nm_per_kg"]
            r = run.metrics[f"{prefix}{joint}_moment_r"]
            print(f"  {side:<5} {joint:<5} RMSE {rmse:.3f} N·m/kg, r {r:.4f}")
    path = write_moments_sto(Path(out_dir) / "subject01_moments.sto", run.result, overwrite=True)
    print(f"wrote {path}")

    # The same trial from plain arrays: a subject, a trajectory, per-foot reactions.
    mine = Trial.from_arrays("mine", trial.subject, trial.trajectory, trial.reactions)
    again = run_trial_inverse(mine)
    same = max(
        abs(again.result.joint_torque_Nm[k] - run.result.joint_torque_Nm[k]).max()
        for k in run.result.joint_torque_Nm
    )
    print(f"from arrays: events detected at the frames, moments equal to {same:.1e} N·m")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else ".")
