"""Replay a motion of the body in meshcat: as one self-contained HTML file, or live.

One module per concept:

* [`trajectory`][humanbody.replay.trajectory]: the motion shown (``ReplayTrajectory``);
* [`sources`][humanbody.replay.sources]: replays of simulations, inverse-dynamics results,
  recorded trials and Winter's stride on any body, with each foot's ground reaction;
* [`scene`][humanbody.replay.scene]: what is drawn and where it moves (``build_scene``,
  ``draw_frame``, ``build_animation``);
* [`html`][humanbody.replay.html]: the offline file (``write_replay_html``);
* [`server`][humanbody.replay.server]: the live server (``serve_replay``,
  ``start_meshcat_server``);
* [`skin`][humanbody.replay.skin]: the human look (example-robot-data's meshes).

The names below are re-exported here. Importing this package loads meshcat and Pinocchio;
the command line imports it only to run a replay, never for ``--help``. docs/replay.md shows
the pictures and the command line.
"""

from __future__ import annotations

from .html import build_static_visualizer, write_replay_html
from .scene import (
    FORCE_SCALE_M_PER_N,
    LOOKS,
    ReplayScene,
    build_animation,
    build_scene,
    compute_ground_range_m,
    compute_node_poses,
    draw_frame,
    link_ellipsoid,
)
from .server import MeshcatServer, ServeResult, serve_replay, start_meshcat_server
from .skin import SkinPart, human_skin
from .sources import (
    replay_from_inverse,
    replay_from_scaled_winter_stride,
    replay_from_simulation,
    replay_from_trial,
)
from .trajectory import ReplayTrajectory

__all__ = [
    "FORCE_SCALE_M_PER_N",
    "LOOKS",
    "MeshcatServer",
    "ReplayScene",
    "ReplayTrajectory",
    "ServeResult",
    "SkinPart",
    "build_animation",
    "build_scene",
    "build_static_visualizer",
    "compute_ground_range_m",
    "compute_node_poses",
    "draw_frame",
    "human_skin",
    "link_ellipsoid",
    "replay_from_inverse",
    "replay_from_scaled_winter_stride",
    "replay_from_simulation",
    "replay_from_trial",
    "serve_replay",
    "start_meshcat_server",
    "write_replay_html",
]
