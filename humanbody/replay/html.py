"""A replay as one self-contained HTML file, written with no server, no port and no network.

[`write_replay_html`][humanbody.replay.html.write_replay_html] draws the scene and its
animation into [`build_static_visualizer`][humanbody.replay.html.build_static_visualizer],
meshcat's own server logic (its scene tree and ``static_html()``) run in this process, and
writes meshcat's page: the viewer's JavaScript and every keyframe, checked to fetch nothing.

Example::

    from humanbody.io.winter import load_winter_trial
    from humanbody.model.load import load_model
    from humanbody.model.subjects import winter_subject
    from humanbody.replay.html import write_replay_html
    from humanbody.replay.sources import replay_from_trial

    body = load_model(winter_subject())
    stride = replay_from_trial(body, load_winter_trial(body))
    write_replay_html("stride.html", body, stride, overwrite=True)
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import meshcat
import umsgpack
from meshcat.servers.tree import SceneTree
from meshcat.servers.zmqserver import ZMQWebSocketBridge

from .._validate import float_in_range
from ..exceptions import InputError, ReplayError
from ..model.load import BodyModel
from ..staging import write_text_atomic
from .scene import build_animation, build_scene, compute_ground_range_m, draw_frame
from .trajectory import ReplayTrajectory

__all__ = ["build_static_visualizer", "write_replay_html"]


class _Mailbox:
    """Stands in for the zmq socket of meshcat's bridge: keeps its last reply."""

    reply: bytes = b""

    def send(self, message: bytes) -> None:
        self.reply = message


class _InProcessWindow:
    """meshcat's server logic (scene tree and ``static_html``) run in this process: the
    bridge's own command handler, fed directly instead of through zmq, so no process and no
    port are needed to write a file."""

    web_url = None

    def __init__(self) -> None:
        bridge = ZMQWebSocketBridge.__new__(ZMQWebSocketBridge)
        bridge.tree = SceneTree()
        bridge.websocket_pool = set()
        bridge.zmq_socket = _Mailbox()
        self._bridge = bridge

    def send(self, command) -> None:
        lowered = command.lower()
        frames = [
            lowered["type"].encode("utf-8"),
            lowered["path"].encode("utf-8"),
            umsgpack.packb(lowered),
        ]
        self._bridge.handle_zmq(frames)
        if self._bridge.zmq_socket.reply != b"ok":
            raise ReplayError(
                f"meshcat refused a {lowered['type']} command: {self._bridge.zmq_socket.reply!r}"
            )

    def get_scene(self) -> str:
        self._bridge.handle_zmq([b"get_scene"])
        return self._bridge.zmq_socket.reply.decode("utf-8")


def build_static_visualizer() -> meshcat.Visualizer:
    """A ``meshcat.Visualizer`` that draws into a scene held in this process, with no server:
    its ``static_html()`` is the self-contained page of everything drawn.

    Examples:
        >>> vis = build_static_visualizer()
        >>> vis["box"].set_object(__import__("meshcat").geometry.Box([1.0, 1.0, 1.0]))
        >>> "<html" in vis.static_html()
        True
    """
    return meshcat.Visualizer(window=_InProcessWindow())


_FETCHED_URL = re.compile(
    r"""(?:\b(?:src|href|action|poster|data)\s*=\s*["']?|url\(\s*["']?|"""
    r"""\b(?:fetch|import)\s*\(\s*["']|@import\s+["']?)(?:https?:)?//""",
    re.IGNORECASE,
)


def _check_self_contained(html: str) -> None:
    match = _FETCHED_URL.search(html)
    if match:
        excerpt = html[max(0, match.start() - 40) : match.end() + 40].replace("\n", " ")
        raise ReplayError(f"the replay HTML would fetch from the network: …{excerpt}…")


def _checked_path(path: str | Path, overwrite: bool) -> Path:
    path = Path(path)
    if path.is_dir():
        raise InputError(f"html path {str(path)!r} is a folder; give a file name ending in .html")
    if path.exists() and not overwrite:
        raise InputError(
            f"html path {str(path)!r} exists; pass overwrite=True (--force) to replace it"
        )
    if not path.parent.is_dir():
        raise InputError(f"html path {str(path)!r}: folder {str(path.parent)!r} does not exist")
    return path


def write_replay_html(
    path: str | Path,
    body_model: BodyModel,
    trajectory: object,
    overwrite: bool = False,
    autoplay: bool = True,
    loop: bool = True,
    speed: float = 1.0,
    start_s: float | None = None,
    max_fps: float = 60.0,
    look: str = "ellipsoids",
    stature_m: float | None = None,
) -> Path:
    """Write a replay as one self-contained HTML file (meshcat ``static_html()``).

    The file carries meshcat's viewer and the animation and fetches nothing: it works
    offline and can be mailed or archived. The scene starts at the first keyframe; open the
    viewer's "Animations" controls to pause, scrub or change speed.

    Args:
        path: The ``.html`` file to write.
        body_model: The model.
        trajectory: ``time_s``, ``q`` and optional ``contact_force_N``, ``cop_m``.
        overwrite: Replace an existing file.
        autoplay: Start playing on load; if false the page shows the first frame still.
        loop: Repeat forever (else play once and stop on the last frame).
        speed: Playback speed, 1 = real time.
        start_s: Begin the replay at this trajectory time [s] (default: its first sample).
        max_fps: Most keyframes per second of motion [Hz].
        look: ``"ellipsoids"`` or ``"human"`` (see
            [`build_scene`][humanbody.replay.scene.build_scene]).
        stature_m: With ``look="human"``: the subject's height [m] (see
            [`build_scene`][humanbody.replay.scene.build_scene]).

    Returns:
        The path written.

    Raises:
        InputError: The path is a folder, its folder does not exist, or the file exists
            and ``overwrite`` is false; or the trajectory is invalid.
        ReplayError: The file cannot be written.

    Examples:
        >>> import tempfile
        >>> from pathlib import Path
        >>> import numpy as np
        >>> from humanbody.model.load import load_model
        >>> from humanbody.model.subjects import winter_subject
        >>> body = load_model(winter_subject())
        >>> still = ReplayTrajectory(np.array([0.0, 1.0]), np.tile(body.neutral(), (2, 1)))
        >>> with tempfile.TemporaryDirectory() as folder:
        ...     path = write_replay_html(Path(folder) / "still.html", body, still)
        ...     path.name, path.stat().st_size > 500_000
        ('still.html', True)
    """
    path = _checked_path(path, overwrite)
    traj = ReplayTrajectory.for_model(body_model, trajectory)
    if start_s is not None:
        start_s = float_in_range(
            "start_s", start_s, float(traj.time_s[0]), float(traj.time_s[-1]), "s"
        )
        traj = traj.starting_at(start_s)
    vis = build_static_visualizer()
    scene = build_scene(
        vis,
        body_model,
        forces=traj.has_forces,
        ground_x_m=compute_ground_range_m(body_model, traj),
        look=look,
        stature_m=stature_m,
    )
    first_force = traj.contact_force_N[0] if traj.has_forces else None
    first_cop = traj.cop_m[0] if traj.has_forces else None
    draw_frame(vis, scene, body_model, traj.q[0], first_force, first_cop)
    if traj.time_s.size > 1:
        animation = build_animation(scene, body_model, traj, speed=speed, max_fps=max_fps)
        # three.js counts repetitions; Infinity (msgpack float) is its "loop forever".
        vis.set_animation(animation, play=bool(autoplay), repetitions=math.inf if loop else 1)
    html = vis.static_html()
    _check_self_contained(html)
    try:
        write_text_atomic(path, html, overwrite=True)
    except InputError as error:  # the checks above passed: the system refused the write
        raise ReplayError(str(error)) from error
    return path
