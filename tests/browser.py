"""Headless Chromium for tests: screenshots of pages, read back as pixel arrays.

Chromium renders meshcat's WebGL only with SwiftShader enabled explicitly
(``--enable-unsafe-swiftshader``; ``--use-gl=swiftshader`` alone gives a blank page).
Every run gets a fresh profile folder and runs in a process group of its own, killed
as a whole if it outlives its timeout.

When no browser is found the tests that need one are skipped, except on CI (the ``CI``
environment variable is set), where they fail: a CI job that silently skips them would
test nothing.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

__all__ = [
    "CHROMIUM_CANDIDATES",
    "find_chromium",
    "load_png",
    "network_namespace_prefix",
    "require_chromium",
    "screenshot",
]

CHROMIUM_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--enable-unsafe-swiftshader",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


def find_chromium() -> str | None:
    """Path of a Chromium (or Chrome) executable, ``$CHROMIUM`` first, or ``None``."""
    for name in (os.environ.get("CHROMIUM"), *CHROMIUM_CANDIDATES):
        if name and (path := shutil.which(name)):
            return path
    return None


def require_chromium() -> str:
    """The browser, or skip the test (fail it on CI)."""
    path = find_chromium()
    if path is None:
        message = f"no headless browser found (tried $CHROMIUM, {', '.join(CHROMIUM_CANDIDATES)})"
        if os.environ.get("CI"):
            pytest.fail(message + "; CI must install chromium")
        pytest.skip(message)
    return path


def network_namespace_prefix() -> list[str] | None:
    """A command prefix that runs a program with no network (a fresh network namespace,
    whose only interface is a loopback that is down), or ``None`` if this machine does not
    allow it: ``unshare -n`` as root, ``unshare -rn`` (a user namespace) otherwise."""
    unshare = shutil.which("unshare")
    if unshare is None:
        return None
    prefix = [unshare, "-n"] if os.geteuid() == 0 else [unshare, "-r", "-n"]
    probe = subprocess.run([*prefix, "true"], capture_output=True, timeout=10, check=False)
    return prefix if probe.returncode == 0 else None


def load_png(path: str | Path) -> np.ndarray:
    """An image as an (height, width, 3) uint8 RGB array."""
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB")).copy()


def screenshot(
    url: str,
    out_path: str | Path,
    size: tuple[int, int] = (800, 600),
    virtual_time_budget_ms: int | None = None,
    offline: bool = False,
    timeout_s: float = 60.0,
) -> np.ndarray:
    """Load ``url`` in headless Chromium and screenshot it.

    Args:
        url: The page (``file://`` or ``http://``).
        out_path: Where the PNG goes.
        size: Window (and image) width and height [px].
        virtual_time_budget_ms: Let the page run this much virtual time before the shot,
            animations included; ``None`` shoots after the load event (needed for pages
            fed through a WebSocket, which virtual time never waits for).
        offline: Run the browser with no network at all (see
            :func:`network_namespace_prefix`); skips the test if that is impossible,
            fails it on CI (the ``CI`` environment variable set), like a missing browser.
        timeout_s: Kill the browser after this long [s].

    Returns:
        The screenshot as an (height, width, 3) uint8 array.
    """
    browser = require_chromium()
    out_path = Path(out_path)
    out_path.unlink(missing_ok=True)
    prefix: list[str] = []
    if offline:
        namespace = network_namespace_prefix()
        if namespace is None:
            message = "cannot create a network namespace here (unshare -n is not permitted)"
            if os.environ.get("CI"):
                pytest.fail(message + "; CI must allow it (root, or user namespaces)")
            pytest.skip(message)
        prefix = namespace
    with tempfile.TemporaryDirectory(prefix="humanbody-chromium-") as profile:
        command = [
            *prefix,
            browser,
            *_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            f"--screenshot={out_path}",
        ]
        if virtual_time_budget_ms is not None:
            command.append(f"--virtual-time-budget={int(virtual_time_budget_ms)}")
        command.append(url)
        process = subprocess.Popen(
            command,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )
        try:
            _, stderr = process.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.communicate(timeout=60)
            pytest.fail(f"chromium did not finish within {timeout_s:g} s on {url}")
        finally:
            # Its helper processes share the group; none may outlive the shot.
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
    if process.returncode != 0 or not out_path.is_file():
        tail = stderr.decode("utf-8", "replace")[-800:]
        pytest.fail(f"chromium failed on {url} (exit {process.returncode}): {tail}")
    return load_png(out_path)
