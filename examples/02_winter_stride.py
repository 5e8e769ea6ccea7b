"""Winter's recorded stride as motion of the model.

Shows: Winter's Appendix A trial loaded in SI units, its events and phases, and the
trajectory (q, v, a) of the planar model over one stride (right heel contact to the next).
Prints the events and the range of each sagittal joint angle in degrees.
"""

import numpy as np

from humanbody.io.winter import winter_stride_trajectory
from humanbody.io.winter_tables import load_winter
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject


def main() -> None:
    gait = load_winter()
    print(f"{gait.n_frames} frames at {gait.sample_rate_hz} Hz, {gait.body_mass_kg} kg")
    print(f"stance {gait.events.stance_pct:.1f} % of the stride")
    body = load_model(winter_subject())
    stride = winter_stride_trajectory(body, gait)
    print(f"stride: {stride.n_samples} samples over {stride.time_s[-1]:.3f} s")
    for name in body.sagittal_joint_names:
        angle = np.degrees(stride.q[:, body.q_index(name)])
        print(f"  {name:<12} {angle.min():7.1f}° … {angle.max():6.1f}°")


if __name__ == "__main__":
    main()
