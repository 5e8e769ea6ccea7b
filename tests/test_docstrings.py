"""The examples in the package's docstrings run, and print what they say (as pyomeca's
``tests/test_docstrings.py`` does).

Every module of the package is imported and its doctests run with ``ELLIPSIS`` and
``NORMALIZE_WHITESPACE``. A module whose optional dependency is missing here is refused
in CI (it must run there) and skipped elsewhere.
"""

from __future__ import annotations

import doctest
import importlib
import os
import pkgutil

import pytest

import humanbody

_OPTIONAL = {"opensim", "mujoco", "dask", "distributed"}


def _modules() -> list[str]:
    names = [humanbody.__name__]
    for info in pkgutil.walk_packages(humanbody.__path__, prefix="humanbody."):
        if info.name != "humanbody.__main__":
            names.append(info.name)
    return sorted(names)


@pytest.mark.parametrize("name", _modules())
def test_docstring_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # an example that writes a file writes it here
    try:
        module = importlib.import_module(name)
    except ImportError as error:
        if error.name and error.name.split(".")[0] in _OPTIONAL and not os.environ.get("CI"):
            pytest.skip(f"{name} needs {error.name}")
        raise
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, name):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


def test_the_package_has_examples():
    """Catches the runner finding nothing (a broken finder would pass every module)."""
    finder = doctest.DocTestFinder(exclude_empty=True)
    count = 0
    for name in _modules():
        try:
            module = importlib.import_module(name)
        except ImportError:
            continue
        count += sum(len(t.examples) for t in finder.find(module, name))
    assert count >= 300, count  # 379 when written: a broken finder finds none
