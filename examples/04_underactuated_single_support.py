"""The underactuated model of single support, fitted to Winter's walk.

Shows: the paper's configuration (stance knee and ankle passive spring-dampers, the stance
hip and the swing leg's joints step torques, plus a trunk PD on the stance hip), its
least-squares shooting fit from 12 % to 50 % of the cycle, and the comparison with
Winter's joint angles and angular velocities. Prints the parameters and the errors per
joint, and writes the figures 5 and 6 of the paper (PNG) into the current folder.

Set HUMANBODY_EXAMPLE_QUICK=1 for a short fit (one start, three iterations).
"""

import math
import os

from humanbody.io.winter import load_winter_trial, winter_stride_trajectory
from humanbody.io.winter_tables import load_winter
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.plots import plot_underactuated_angles, plot_underactuated_torques
from humanbody.underactuated import FitOptions, UnderactuatedConfig, fit_underactuated


def main() -> None:
    quick = os.environ.get("HUMANBODY_EXAMPLE_QUICK") == "1"
    gait = load_winter()
    body = load_model(winter_subject())
    stride = winter_stride_trajectory(body, gait)
    trial = load_winter_trial(body, gait)
    config = UnderactuatedConfig()  # the paper's choice, with the trunk PD
    options = FitOptions(n_starts=1, max_iterations=3) if quick else FitOptions()
    result = fit_underactuated(body, stride, config, trial=trial, options=options)
    print(
        f"fit: {result.n_starts} start(s), {result.n_iterations} iterations,"
        f" {result.n_evaluations} rollouts in {result.wall_time_s:.1f} s"
    )
    for role, spring in result.params.passive.items():
        print(
            f"  {role:<13} k = {spring.stiffness_Nm_per_rad:7.1f} N·m/rad,"
            f" d = {spring.damping_Nms_per_rad:5.2f} N·m·s/rad,"
            f" θ₀ = {math.degrees(spring.rest_angle_rad):6.1f}°"
        )
    for role, levels in result.params.levels_Nm.items():
        print(f"  {role:<13} steps [N·m]: " + " ".join(f"{x:6.1f}" for x in levels))
    m = result.metrics
    print(f"  {'joint':<13} angle RMSE [°]   r      velocity RMSE [rad/s]")
    for role in config.roles:
        print(
            f"  {role:<13} {m[f'{role}_angle_rmse_deg']:8.2f}   {m[f'{role}_angle_r']:6.3f}"
            f"   {m[f'{role}_velocity_rmse_rad_s']:8.2f}"
        )
    print(f"  trunk pitch RMSE {m['trunk_angle_rmse_deg']:.2f}°, upright: {m['upright']}")
    print(f"  one simulation: {m['steps']} steps in {1e3 * m['wall_s']:.1f} ms")
    for path in (
        plot_underactuated_angles(result, body, stride, "underactuated_fig5.png", trial),
        plot_underactuated_torques(result, body, stride, "underactuated_fig6.png", trial),
    ):
        print(f"  wrote {path}")


if __name__ == "__main__":
    main()
