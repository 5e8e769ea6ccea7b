"""The forked pools of the underactuated fit (its parallel starts and finite-difference
Jacobians): their workers die by SIGTERM without Python's help, so that ending a pool never
waits on a worker stuck on the pool's queue lock, and the parent keeps its own handlers."""

from __future__ import annotations

import os
import signal

import pytest

from humanbody.underactuated.evaluator import forked_pool

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="fork-only pools")


def _worker_signals(_: int) -> tuple:
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, set())
    return (
        signal.getsignal(signal.SIGTERM) is signal.SIG_DFL,
        signal.getsignal(signal.SIGINT) is signal.SIG_IGN,
        signal.SIGTERM not in blocked,
        _INITIALIZED.get("value"),
    )


_INITIALIZED: dict = {}


def _initialize(value: str) -> None:
    _INITIALIZED["value"] = value


def _parents_handler(signum, frame) -> None:  # the command line's kind: a Python handler
    raise AssertionError("a worker ran its parent's SIGTERM handler")


def test_workers_take_sigterm_from_the_kernel_and_the_parent_keeps_its_handler():
    previous = signal.signal(signal.SIGTERM, _parents_handler)
    try:
        with forked_pool(2, _initialize, ("given",)) as pool:
            seen = pool.map(_worker_signals, range(8))
        # Every worker: default SIGTERM, Ctrl-C ignored, SIGTERM not blocked, its own
        # initializer run after these.
        assert seen == [(True, True, True, "given")] * 8
        # The parent: its handler and its signal mask as before.
        assert signal.getsignal(signal.SIGTERM) is _parents_handler
        assert signal.SIGTERM not in signal.pthread_sigmask(signal.SIG_BLOCK, set())
    finally:
        signal.signal(signal.SIGTERM, previous)


_ENDING = """
import signal, sys, time
from humanbody.underactuated.evaluator import forked_pool


def handler(signum, frame):  # the command line's kind: a Python handler
    raise SystemExit(143)


def wait(_):
    time.sleep(60.0)


signal.signal(signal.SIGTERM, handler)
with forked_pool(2) as pool:
    pool.map_async(wait, [0])
    time.sleep(0.5)  # the task reaches a worker; the other waits on the queue's lock
print("ended")
"""


def test_ending_a_pool_of_busy_and_waiting_workers_does_not_wait_for_them():
    """One worker sleeps in a task, the other waits for the next on the queue's lock, which
    the pool's end holds: both must die by its SIGTERM, with a Python handler in the parent
    (without ``forked_pool``'s mask and initializer the pool waits for them forever). Run in
    a child process, so that a regression fails here instead of hanging the suite."""
    import subprocess
    import sys

    child = subprocess.Popen(
        [sys.executable, "-c", _ENDING], stdout=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        # The workers sleep 60 s: a pool that outlived its end would wait for them that
        # long, while one that kills them ends within a second or two, seconds under load.
        out, _ = child.communicate(timeout=30.0)
    except subprocess.TimeoutExpired:
        os.killpg(child.pid, signal.SIGKILL)
        child.communicate()
        pytest.fail("ending the forked pool waited for its workers (SIGTERM did not kill them)")
    assert child.returncode == 0 and out.strip() == "ended"
