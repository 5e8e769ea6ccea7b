"""OpenSim, the peer humanbody's results are compared with, for the tests.

A test that needs it skips when the ``opensim`` package is missing, except on CI (the
``CI`` environment variable is set), where it fails: a CI job that silently skipped the
comparisons with OpenSim would compare nothing.
"""

from __future__ import annotations

import os

import pytest


def require_opensim():
    """The ``opensim`` module; skip without it, fail on CI."""
    if os.environ.get("CI"):
        import opensim

        return opensim
    return pytest.importorskip("opensim")
