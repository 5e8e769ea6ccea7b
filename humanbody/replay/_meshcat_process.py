"""meshcat's server as a process of its own, its web page on one host only.

[`start_meshcat_server`][humanbody.replay.server.start_meshcat_server] runs this file by its
path (``runpy``), not as a module of the package: the process imports only meshcat, tornado
and zmq, starts in a fraction of a second, and runs the very file of this install whatever
``sys.path`` says. So it imports nothing from humanbody.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import os
from collections.abc import Sequence

import tornado.ioloop
import zmq
from meshcat.servers.zmqserver import ZMQWebSocketBridge

FIRST_AUTO_PORT = 7000
"""The first web port tried when none is given."""
AUTO_PORT_ATTEMPTS = 100
"""How many ports from ``FIRST_AUTO_PORT`` are tried."""


def _run_meshcat_server(argv: Sequence[str]) -> int:
    """Entry point of the server subprocess: meshcat's bridge, its web server bound to
    ``--host`` only and its zmq socket to 127.0.0.1 on a port the system picks.

    Prints ``zmq_url=…`` and ``web_url=…`` (or ``error=…``) on stdout, then serves until
    killed or until the process ``--parent-pid`` is gone.
    """
    parser = argparse.ArgumentParser(prog="humanbody-meshcat-server")
    parser.add_argument("--host", required=True)
    parser.add_argument("--port", type=int, default=0, help="0: the first free from 7000")
    parser.add_argument("--parent-pid", type=int, required=True)
    args = parser.parse_args(argv)
    chosen: list[int] = []

    class LoopbackBridge(ZMQWebSocketBridge):
        # meshcat's bridge calls app.listen(port) with no address, i.e. every interface.
        def make_app(self):
            app = super().make_app()
            listen = app.listen

            def listen_on_host(port: int, **kwargs):
                candidates = (
                    [args.port]
                    if args.port
                    else range(FIRST_AUTO_PORT, FIRST_AUTO_PORT + AUTO_PORT_ATTEMPTS)
                )
                for candidate in candidates:
                    try:
                        server = listen(candidate, address=args.host, **kwargs)
                    except OSError as error:
                        if error.errno == errno.EADDRINUSE and not args.port:
                            continue
                        raise
                    chosen.append(candidate)
                    return server
                raise OSError(
                    errno.EADDRINUSE,
                    f"no free port from {FIRST_AUTO_PORT} to"
                    f" {FIRST_AUTO_PORT + AUTO_PORT_ATTEMPTS - 1}",
                )

            app.listen = listen_on_host
            return app

    try:
        bridge = LoopbackBridge(
            zmq_url="tcp://127.0.0.1:*", host=args.host, port=args.port or FIRST_AUTO_PORT
        )
    except (OSError, zmq.ZMQError) as error:
        where = f"port {args.port}" if args.port else "a port"
        reason = getattr(error, "strerror", None) or str(error)
        print(f"error=cannot listen on {where} of {args.host}: {reason}", flush=True)
        return 2
    host = f"[{args.host}]" if ":" in args.host else args.host
    bridge.web_url = f"http://{host}:{chosen[0]}/static/"
    zmq_url = bridge.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)
    print(f"zmq_url={zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)

    def exit_if_orphaned() -> None:
        if os.getppid() != args.parent_pid:
            tornado.ioloop.IOLoop.current().stop()

    tornado.ioloop.PeriodicCallback(exit_if_orphaned, 250).start()
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()
    return 0
