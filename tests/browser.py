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


# --- reading a replay's screenshot ----------------------------------------------------


def project(
    scene, pelvis_x_m: float, points_m: np.ndarray, size: tuple[int, int] = (800, 600)
) -> np.ndarray:
    """Pixel (column, row) of world points for the replay's intended camera: on the +Z
    side at ``camera_distance_m``, looking along −Z at (pelvis x, look height, 0)."""
    import math

    points_m = np.atleast_2d(points_m)
    focal_px = 0.5 * size[1] / math.tan(math.radians(scene.camera_fov_deg) / 2.0)
    depth = scene.camera_distance_m - points_m[:, 2]
    column = 0.5 * size[0] + focal_px * (points_m[:, 0] - pelvis_x_m) / depth
    row = 0.5 * size[1] - focal_px * (points_m[:, 1] - scene.look_height_m) / depth
    return np.column_stack([column, row])


def hsv(image: np.ndarray) -> np.ndarray:
    """An RGB screenshot (uint8) as HSV in [0, 1]."""
    from matplotlib.colors import rgb_to_hsv

    return rgb_to_hsv(image.astype(float) / 255.0)


def hue_mask(image: np.ndarray, rgba, hue_tol: float = 0.045) -> np.ndarray:
    """Pixels with the hue of ``rgba`` and clearly coloured: lighting scales a lit
    material's colour, keeping its hue, and adds a little white, which lowers saturation.
    A right segment and its left twin share a hue (the left is a darker shade)."""
    from matplotlib.colors import rgb_to_hsv

    reference = rgb_to_hsv(np.array(rgba[:3]))
    pixels = hsv(image)
    distance = np.abs(pixels[..., 0] - reference[0])
    distance = np.minimum(distance, 1.0 - distance)
    return (distance < hue_tol) & (pixels[..., 1] > 0.4) & (pixels[..., 2] > 0.1)


def colour_mask(image: np.ndarray, rgba, value_tol: float = 0.22) -> np.ndarray:
    """Pixels of one segment's own colour: its hue, and a brightness within ±22 % of its
    colour's, which tells a right segment from its darker left twin (±22 %: the spread of
    brightness over the camera-facing middle of an ellipsoid under meshcat's lights, seen
    to be ±15 %; the twins' shades differ by 40 % or more)."""
    from matplotlib.colors import rgb_to_hsv

    value = rgb_to_hsv(np.array(rgba[:3]))[2]
    brightness = hsv(image)[..., 2]
    return hue_mask(image, rgba) & (np.abs(brightness - value) < value_tol * value)
