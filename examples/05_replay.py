"""Replay a motion in meshcat: Winter's stride, and a motion of your own, as HTML files.

Shows: the planar model of Winter's subject driven by his recorded stride with his measured
ground reactions (`load_winter_trial`, `replay_from_trial`), written with `write_replay_html`
as one HTML file that plays offline (no server, no network); then a motion made from scratch, a
synthetic walk with made-up ground reactions on Dumas' mean male, which is all a replay
needs: times, configurations and, if you have them, each foot's force and centre of
pressure (`ReplayTrajectory`). Prints each file's path and size.

In Jupyter, draw into a loopback server and end the cell with meshcat's notebook cell::

    import math
    from humanbody.replay import build_animation, build_scene, start_meshcat_server

    server = start_meshcat_server()  # 127.0.0.1 only; server.close() stops it
    scene = build_scene(server.visualizer, body, forces=True)
    server.visualizer.set_animation(build_animation(scene, body, stride),
                                    repetitions=math.inf)
    server.visualizer.jupyter_cell()
"""

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from humanbody.io.winter import load_winter_trial
from humanbody.model.load import GRAVITY_M_S2, load_model
from humanbody.model.subjects import dumas_mean_subject, winter_subject
from humanbody.replay import ReplayTrajectory, replay_from_trial, write_replay_html

SIDES = ("right", "left")


def synthetic_walk(body, speed_m_s=1.4, stride_time_s=1.1, sample_rate_hz=100.0):
    """One stride of a made-up walk with made-up ground reactions: none of it is measured.

    The pelvis moves forward at ``speed_m_s`` and stays upright; each joint follows a
    sinusoid with roughly the amplitudes of normal walking (hip 30° flexion to 10°
    extension, knee 5° to 60° flexion, ankle ±10°), the left leg half a stride behind the
    right. The pelvis height puts the lowest sole point on the ground at every sample. The
    body weight is shared between the feet in proportion to their sole points within 1 cm of
    the ground; each foot's force acts at the mean of those points and points at the pelvis
    (an inverted pendulum's reaction: braking ahead of it, propelling behind).
    """
    n = round(stride_time_s * sample_rate_hz) + 1
    time_s = np.arange(n) / sample_rate_hz
    q = np.tile(body.neutral(), (n, 1))
    q[:, 0] = speed_m_s * time_s
    for side, shift in zip(SIDES, (0.0, 0.5), strict=True):
        phase = (time_s / stride_time_s + shift) % 1.0  # 0 → 1 over the stride
        hip, knee, ankle = (body.q_index(f"{side}_{joint}") for joint in ("hip", "knee", "ankle"))
        q[:, hip] = np.radians(10.0 + 20.0 * np.cos(2.0 * np.pi * phase))
        q[:, knee] = -np.radians(32.5 - 27.5 * np.cos(2.0 * np.pi * (phase - 0.22)))
        q[:, ankle] = np.radians(10.0 * np.sin(2.0 * np.pi * (phase - 0.2)))
    data = body.create_data()
    soles = np.empty((n, 2, 4, 3))
    for k in range(n):
        pin.framesForwardKinematics(body.model, data, q[k])
        for s, side in enumerate(SIDES):
            for p, frame in enumerate(body.contact_frame_ids[side]):
                soles[k, s, p] = data.oMf[frame].translation
    lift_m = -soles[..., 1].min(axis=(1, 2))
    q[:, 1] += lift_m
    soles[..., 1] += lift_m[:, None, None]
    touching = soles[..., 1] < 0.01
    count = touching.sum(axis=2)
    cop = (soles * touching[..., None]).sum(axis=2) / np.maximum(count, 1)[..., None]
    cop[..., 1] = 0.0
    force = np.zeros((n, 2, 3))
    # The lowest sole point is on the ground at every sample, so the total count is >= 1.
    force[..., 1] = body.body_mass_kg * GRAVITY_M_S2 * count / count.sum(axis=1, keepdims=True)
    force[..., 0] = force[..., 1] * (q[:, [0]] - cop[..., 0]) / q[:, [1]]
    return ReplayTrajectory(time_s, q, force, cop)


def main(out: str = "winter_stride.html", own: str = "synthetic_walk.html") -> None:
    body = load_model(winter_subject())
    stride = replay_from_trial(body, load_winter_trial(body))
    path = write_replay_html(Path(out), body, stride, overwrite=True)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB): open it in a browser")
    male = load_model(dumas_mean_subject("male"))
    path = write_replay_html(Path(own), male, synthetic_walk(male), overwrite=True)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB): a motion of your own")
    print("live instead: humanbody replay --serve  (prints a 127.0.0.1 URL; Ctrl-C stops it)")
    print("in Jupyter: see docs/replay.md (meshcat's jupyter_cell)")


if __name__ == "__main__":
    main(*sys.argv[1:])
