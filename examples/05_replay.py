"""Replay a motion in meshcat: Winter's recorded stride as a self-contained HTML file.

Shows: the planar model of Winter's subject driven by his recorded stride, written with
`write_replay_html` as one HTML file that plays offline (no server, no network), and how to
serve the same motion live instead. Prints the file's path and size.

In Jupyter, draw into a loopback server and end the cell with meshcat's notebook cell::

    import math
    from humanbody.replay.scene import build_animation, build_scene, start_meshcat_server

    server = start_meshcat_server()  # 127.0.0.1 only; server.close() stops it
    scene = build_scene(server.visualizer, body, forces=False)
    server.visualizer.set_animation(build_animation(scene, body, stride),
                                    repetitions=math.inf)
    server.visualizer.jupyter_cell()
"""

import sys
from pathlib import Path

from humanbody.io.winter import winter_stride_trajectory
from humanbody.model.load import load_model
from humanbody.model.subjects import winter_subject
from humanbody.replay.scene import write_replay_html


def main(out: str = "winter_stride.html") -> None:
    body = load_model(winter_subject())
    stride = winter_stride_trajectory(body)
    path = write_replay_html(Path(out), body, stride, overwrite=True)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB): open it in a browser")
    print("live instead: humanbody replay --serve  (prints a 127.0.0.1 URL; Ctrl-C stops it)")
    print("in Jupyter: see docs/replay.md (meshcat's jupyter_cell)")


if __name__ == "__main__":
    main(*sys.argv[1:])
