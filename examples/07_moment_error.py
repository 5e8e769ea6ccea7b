"""Where the tuned contact's joint-moment error comes from, on Winter's stride and on
OpenSim's subject01 walk.

Shows: the soft contact tuned to each walk's measured ground reactions, then the difference
between its joint torques and those of the measured reactions split into the parts due to
the vertical force, the horizontal force and the point of application (centre of pressure
and free moment), each part an inverse-dynamics run
(``humanbody.tuning.moment_error.compute_moment_error_parts``). Prints, per walk and foot,
each joint's RMS of the total error and of each part over the foot's stance (from its
heel strike to its toe-off, or to the trial's end) [N·m/kg], and
writes the figure ``moment_error_parts.png`` (into the folder given, default the current
one).
"""

import sys
from importlib import resources
from pathlib import Path

from humanbody.compare import winter_reference
from humanbody.io.opensim_trial import load_opensim_trial
from humanbody.io.winter import load_winter_trial, winter_stride_trajectory
from humanbody.io.winter_tables import load_winter
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.pipeline.trial import tune_trial_contact
from humanbody.plots import plot_moment_error_parts
from humanbody.tuning.fit import fit_contact
from humanbody.tuning.moment_error import MOMENT_ERROR_PARTS, compute_moment_error_parts


def _stance(trial, side):
    """The samples of a foot's first stance that starts in the trial: from its first heel
    strike to the next toe-off (or the trial's end)."""
    time_s, events = trial.trajectory.time_s, trial.events[side]
    start = events.heel_strike_s[0]
    later = events.toe_off_s[events.toe_off_s > start]
    end = later[0] if later.size else time_s[-1]
    return (time_s >= start) & (time_s <= end)


def main(out_dir: str) -> None:
    gait = load_winter()
    body = load_model(winter_subject())
    stride = winter_stride_trajectory(body, gait)
    tuned = fit_contact(body, stride, winter_reference(gait, stride), left_foot="shifted_right")
    winter = load_winter_trial(body, gait)
    winter_parts = compute_moment_error_parts(
        body, stride, tuned.result, winter.reactions, left_foot="shifted_right"
    )
    setup = resources.files("humanbody") / "data/opensim_subject01_walk1"
    trial = load_opensim_trial(Path(str(setup)) / "subject01_Setup_InverseDynamics.xml")
    tuning = tune_trial_contact(trial)
    trial_parts = compute_moment_error_parts(
        load_model(trial.subject), trial.trajectory, tuning.fit.result, trial.reactions
    )
    columns = [("Winter, right", winter_parts, _stance(winter, "right"))]
    columns += [
        (f"subject01, {side}", trial_parts, _stance(trial, side)) for side in ("right", "left")
    ]
    print(
        "RMS over the stance [N·m/kg]: total and its parts (" + ", ".join(MOMENT_ERROR_PARTS) + ")"
    )
    for title, parts, stance in columns:
        side = title.split()[-1]
        rms = parts.rms_Nm_per_kg(stance)
        for joint in ("hip", "knee", "ankle"):
            values = rms[f"{side}_{joint}"]
            cells = " ".join(f"{part} {values[part]:.3f}" for part in MOMENT_ERROR_PARTS)
            print(f"  {title:<17} {joint:<5} total {values['total']:.3f} {cells}")
    path = plot_moment_error_parts(columns, Path(out_dir) / "moment_error_parts.png")
    print(f"wrote {path.name}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else ".")
