"""A live replay: meshcat's server as a subprocess on this machine only, and the motion played
into it at real speed.

[`serve_replay`][humanbody.replay.server.serve_replay] is the whole job (start, draw, play
until Ctrl-C, SIGTERM or ``duration_s``, stop);
[`start_meshcat_server`][humanbody.replay.server.start_meshcat_server] gives a
[`MeshcatServer`][humanbody.replay.server.MeshcatServer] to draw into yourself (in Jupyter,
say). meshcat alone listens on every interface; this server binds its web page to one host
(127.0.0.1 by default) and its command socket to 127.0.0.1, and never outlives the process
that started it. docs/replay.md says how each way out is handled and tested.

Example::

    from humanbody.io.winter import load_winter_trial
    from humanbody.model.load import load_model
    from humanbody.model.subjects import winter_subject
    from humanbody.replay.server import serve_replay
    from humanbody.replay.sources import replay_from_trial

    body = load_model(winter_subject())
    stride = replay_from_trial(body, load_winter_trial(body))
    serve_replay(body, stride, speed=0.5)  # until Ctrl-C; returns a ServeResult
"""

from __future__ import annotations

import atexit
import contextlib
import os
import queue
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import meshcat
import numpy as np
import zmq
from meshcat.visualizer import ViewerWindow

from .._validate import float_in_range, positive_float
from ..exceptions import InputError, ReplayError
from ..model.load import BodyModel
from ._meshcat_process import FIRST_AUTO_PORT
from .scene import _check_look, build_scene, compute_ground_range_m, draw_frame
from .trajectory import ReplayTrajectory

__all__ = ["MeshcatServer", "ServeResult", "serve_replay", "start_meshcat_server"]

# Live replay redraws at most this often [Hz]: a browser shows 60 frames/s at best.
_LIVE_RATE_HZ = 50.0
_LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")
# The server process runs _meshcat_process.py by its path: the file beside this one.
_SERVER_BOOT = (
    "import runpy, sys; main = runpy.run_path(sys.argv[1])['_run_meshcat_server'];"
    " sys.exit(main(sys.argv[2:]))"
)
_SERVER_SCRIPT = str(Path(__file__).resolve().with_name("_meshcat_process.py"))


class _LoopbackWindow(ViewerWindow):
    """meshcat's client window, connected to a server we started, with timeouts so that a
    dead server gives an error instead of a hang."""

    def __init__(self, zmq_url: str, web_url: str, timeout_ms: int) -> None:
        self.server_proc = None
        self.zmq_url = zmq_url
        self.web_url = web_url
        self._timeout_ms = timeout_ms
        self.connect_zmq()

    def connect_zmq(self) -> None:
        self.zmq_socket = self.context.socket(zmq.REQ)
        self.zmq_socket.setsockopt(zmq.RCVTIMEO, self._timeout_ms)
        self.zmq_socket.setsockopt(zmq.SNDTIMEO, self._timeout_ms)
        self.zmq_socket.setsockopt(zmq.LINGER, 0)
        self.zmq_socket.connect(self.zmq_url)

    def send(self, command) -> None:
        try:
            super().send(command)
        except zmq.ZMQError as error:
            raise ReplayError(f"the meshcat server does not answer ({error})") from error

    def close(self) -> None:
        self.zmq_socket.close(linger=0)


class MeshcatServer:
    """A meshcat server subprocess and a visualizer connected to it.

    Make one with [`start_meshcat_server`][humanbody.replay.server.start_meshcat_server]; stop it
    with `close` or a ``with`` block. It is also stopped at interpreter exit, and it stops by
    itself when the process that started it dies.

    Attributes:
        visualizer: A ``meshcat.Visualizer`` drawing into this server.
        web_url: The page to open in a browser.
        zmq_url: The server's command socket (on 127.0.0.1).
        process: The ``subprocess.Popen`` of the server.
    """

    def __init__(
        self, process: subprocess.Popen, zmq_url: str, web_url: str, log_path: str, timeout_ms: int
    ) -> None:
        self.process = process
        self.zmq_url = zmq_url
        self.web_url = web_url
        self._log_path = log_path
        self.visualizer = meshcat.Visualizer(window=_LoopbackWindow(zmq_url, web_url, timeout_ms))
        atexit.register(self.close)

    @property
    def pid(self) -> int:
        """Process id of the server."""
        return int(self.process.pid)

    @property
    def web_port(self) -> int:
        """TCP port of the web server."""
        return int(self.web_url.rsplit(":", 1)[1].split("/", 1)[0])

    def running(self) -> bool:
        """Whether the server process is alive."""
        return self.process.poll() is None

    def close(self) -> None:
        """Stop the server (SIGTERM, then SIGKILL after 3 s) and release its ports."""
        with contextlib.suppress(Exception):
            self.visualizer.window.close()
        _stop_process(self.process)
        with contextlib.suppress(OSError):
            os.unlink(self._log_path)
        atexit.unregister(self.close)

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


def _stop_process(process: subprocess.Popen, grace_s: float = 3.0) -> None:
    if process.poll() is None:
        with contextlib.suppress(OSError):
            process.terminate()
        try:
            process.wait(grace_s)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(OSError):
                process.kill()
            process.wait()
    for stream in (process.stdout, process.stderr, process.stdin):
        if stream is not None:
            with contextlib.suppress(OSError):
                stream.close()


def _validated_endpoint(host: object, port: object) -> tuple[str, int]:
    if not isinstance(host, str) or not host:
        raise InputError(f"host must be a host name or IP address, got {host!r}")
    if port is not None:
        if isinstance(port, bool) or not isinstance(port, int) or not 1 <= port <= 65535:
            raise InputError(
                f"port must be an integer from 1 to 65535, got {port!r} (leave it unset to"
                f" take the first free port from {FIRST_AUTO_PORT})"
            )
    try:
        socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as error:
        raise ReplayError(f"host {host!r} cannot be resolved: {error}") from error
    return host, 0 if port is None else int(port)


def start_meshcat_server(
    host: str = "127.0.0.1", port: int | None = None, timeout_s: float = 30.0
) -> MeshcatServer:
    """Start meshcat's server as a subprocess, its web page served on ``host`` only.

    Args:
        host: Address the web server listens on. The default, 127.0.0.1, keeps the page on
            this machine; ``0.0.0.0`` would serve every interface, with no authentication.
            The command socket always listens on 127.0.0.1.
        port: Web port; ``None`` takes the first free one from 7000.
        timeout_s: Longest wait for the server to start, and for any command's answer [s].

    Returns:
        The running server, with a visualizer connected to it.

    Raises:
        InputError: ``port`` is not in 1–65535 or ``host`` is not a string.
        ReplayError: The port is taken, the host cannot be resolved or listened on, or the
            server did not start in time.
    """
    host, port_arg = _validated_endpoint(host, port)
    timeout_s = positive_float("timeout_s", timeout_s, "s")
    log = tempfile.NamedTemporaryFile(prefix="humanbody-meshcat-", suffix=".log", delete=False)
    command = [
        sys.executable,
        "-u",
        "-c",
        _SERVER_BOOT,
        _SERVER_SCRIPT,
        "--host",
        host,
        "--port",
        str(port_arg),
        "--parent-pid",
        str(os.getpid()),
    ]
    try:
        # A session of its own: Ctrl-C in a terminal reaches only us, and we stop it in order.
        process = subprocess.Popen(
            command,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=log,
            start_new_session=True,
        )
    except OSError as error:
        log.close()
        os.unlink(log.name)
        raise ReplayError(f"cannot start the meshcat server: {error}") from error
    finally:
        log.close()
    lines: queue.Queue = queue.Queue()

    def read_lines() -> None:
        # Keeps draining the pipe after the handshake, so the server never blocks on it.
        for raw in process.stdout:  # type: ignore[union-attr]
            lines.put(raw.decode("utf-8", "replace").strip())
        lines.put(None)

    threading.Thread(target=read_lines, daemon=True).start()
    found: dict[str, str] = {}
    deadline = time.monotonic() + timeout_s
    try:
        while "web_url" not in found:
            try:
                line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                raise ReplayError(
                    f"the meshcat server did not start within {timeout_s:g} s"
                ) from None
            if line is None:
                process.wait(5.0)
                raise ReplayError(
                    f"the meshcat server exited with code {process.returncode} before starting:"
                    f" {_log_tail(log.name)}"
                )
            key, _, value = line.partition("=")
            if key == "error":
                raise ReplayError(f"meshcat server: {value}")
            if key in ("zmq_url", "web_url"):
                found[key] = value
        return MeshcatServer(
            process, found["zmq_url"], found["web_url"], log.name, int(timeout_s * 1000)
        )
    except BaseException:
        _stop_process(process)
        with contextlib.suppress(OSError):
            os.unlink(log.name)
        raise


def _log_tail(path: str, n_chars: int = 300) -> str:
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace").strip()
    except OSError:
        return "(no log)"
    return " ".join(text[-n_chars:].split()) or "(empty log)"


@dataclass(frozen=True)
class ServeResult:
    """How a live replay ended.

    Attributes:
        web_url: The page that was served.
        frames_drawn: Number of frames sent to the viewer.
        served_s: Wall-clock time served [s].
        stopped_by: ``"duration"``, ``"interrupt"`` (Ctrl-C) or ``"terminate"`` (SIGTERM).
    """

    web_url: str
    frames_drawn: int
    served_s: float
    stopped_by: str


class _Terminated(Exception):
    """SIGTERM arrived while serving."""


@contextlib.contextmanager
def _sigterm_raises() -> Iterator[None]:
    """Within the block, SIGTERM raises `_Terminated` (once) in the main thread, so that
    serving stops cleanly; the previous handler is restored after it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_sigterm(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)  # one is enough; finish cleanly
        raise _Terminated

    previous = signal.signal(signal.SIGTERM, on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _announce(server: MeshcatServer, host: str, stream) -> None:
    print(f"humanbody replay: open {server.web_url}  (Ctrl-C to stop)", file=stream, flush=True)
    if host not in _LOOPBACK_HOSTS:
        print(
            f"humanbody replay: warning: serving on {host}, not only this machine: anyone"
            " who can reach it may watch (there is no authentication)",
            file=sys.stderr,
            flush=True,
        )


def _play(
    server: MeshcatServer,
    scene,
    body_model: BodyModel,
    traj: ReplayTrajectory,
    speed: float,
    loop: bool,
    duration_s: float | None,
    counter: list[int],
) -> None:
    """Draw the sample due at each tick of ``_LIVE_RATE_HZ`` until ``duration_s``; counts
    the frames drawn in ``counter[0]`` (kept when an interruption ends the loop)."""
    vis, data = server.visualizer, body_model.create_data()
    start = time.monotonic()
    span = traj.duration_s
    period = 1.0 / _LIVE_RATE_HZ
    while True:
        now = time.monotonic() - start
        if duration_s is not None and now >= duration_s:
            return
        if not server.running():
            raise ReplayError(
                f"the meshcat server exited (code {server.process.returncode}):"
                f" {_log_tail(server._log_path)}"
            )
        played = now * speed
        if span > 0.0:
            played = played % (span + period * speed) if loop else min(played, span)
        k = int(np.searchsorted(traj.time_s, traj.time_s[0] + played, side="right")) - 1
        k = min(max(k, 0), traj.time_s.size - 1)
        force = traj.contact_force_N[k] if traj.has_forces else None
        cop = traj.cop_m[k] if traj.has_forces else None
        draw_frame(vis, scene, body_model, traj.q[k], force, cop, data)
        counter[0] += 1
        time.sleep(max(0.0, period - (time.monotonic() - start - now)))


def serve_replay(
    body_model: BodyModel,
    trajectory: object,
    host: str = "127.0.0.1",
    port: int | None = None,
    speed: float = 1.0,
    loop: bool = True,
    duration_s: float | None = None,
    stream: TextIO | None = None,
    look: str = "ellipsoids",
    stature_m: float | None = None,
) -> ServeResult:
    """Serve a live replay: start meshcat's server, draw the body, play the trajectory.

    The motion plays at ``speed`` × real time (looping, or holding its last frame), for
    every browser that opens the printed URL, until Ctrl-C, SIGTERM or ``duration_s``.
    The server subprocess is stopped on every way out, errors included.

    Args:
        body_model: The model.
        trajectory: ``time_s``, ``q`` and optional ``contact_force_N``, ``cop_m``.
        host: Address the web page is served on (see
            [`start_meshcat_server`][humanbody.replay.server.start_meshcat_server]).
        port: Web port, or ``None`` for the first free one from 7000.
        speed: Playback speed, 1 = real time.
        loop: Repeat the motion.
        duration_s: Stop serving after this long [s] (default: until interrupted).
        stream: Where the URL is printed (default ``sys.stdout``).
        look: ``"ellipsoids"`` or ``"human"`` (see
            [`build_scene`][humanbody.replay.scene.build_scene]).
        stature_m: With ``look="human"``: the subject's height [m] (see
            [`build_scene`][humanbody.replay.scene.build_scene]).

    Returns:
        How it ended.

    Raises:
        InputError: A bad argument.
        ReplayError: The server cannot start (for example the port is taken) or stops
            answering.
    """
    traj = ReplayTrajectory.for_model(body_model, trajectory)
    speed = float_in_range("speed", speed, 0.01, 100.0)
    if duration_s is not None:
        duration_s = positive_float("duration_s", duration_s, "s")
    _check_look(body_model, look, stature_m)  # the meshes found before any server starts
    stream = sys.stdout if stream is None else stream
    frames = [0]
    start = time.monotonic()
    stopped_by = "duration"
    server = None
    with _sigterm_raises():
        try:
            server = start_meshcat_server(host, port)
            scene = build_scene(
                server.visualizer,
                body_model,
                forces=traj.has_forces,
                ground_x_m=compute_ground_range_m(body_model, traj),
                look=look,
                stature_m=stature_m,
            )
            _announce(server, host, stream)
            start = time.monotonic()
            _play(server, scene, body_model, traj, speed, loop, duration_s, frames)
        except KeyboardInterrupt:
            stopped_by = "interrupt"
        except _Terminated:
            stopped_by = "terminate"
        finally:
            if server is not None:
                server.close()
    return ServeResult(
        web_url=server.web_url if server is not None else "",
        frames_drawn=frames[0],
        served_s=time.monotonic() - start,
        stopped_by=stopped_by,
    )
