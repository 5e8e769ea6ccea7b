"""The layout stays what docs/architecture.md says it is.

Read statically from the source (``ast``): every module of the package is listed in the
page's table and every listed module exists; a package imports only from the packages
before it in the page's chain; no module grows past the size bounds that made the layout
(about 900 lines a module, 120 a function).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "humanbody"
PAGE = ROOT / "docs" / "architecture.md"

#: The chain of docs/architecture.md, upstream first.
CHAIN = (
    "model",
    "trial",
    "contact",
    "dynamics",
    "compare",
    "io",
    "tuning",
    "underactuated",
    "plots",
    "replay",
    "report",
    "pipeline",
    "dataset",
    "cli",
)
#: Modules at the package's root that everything may use.
BASE = {"staging", "exceptions", "_validate", "_jit", "humanbody"}
#: The one import against the chain that the page names (module → package it imports).
EXCEPTIONS = {("humanbody.model.subjects", "io")}
MAX_MODULE_LINES = 900
MAX_FUNCTION_LINES = 120


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _group(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "humanbody"


def _imports(module: str, path: Path) -> set[str]:
    """The package modules ``module`` imports, anywhere in it (functions included)."""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.add(target)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
    return {name for name in found if name == "humanbody" or name.startswith("humanbody.")}


def test_every_module_is_in_the_page_and_every_listed_module_exists():
    listed = set()
    for package, module in re.findall(
        r"^\| (`\w+/`|\(root\)) \| `(\w+)` \|", PAGE.read_text(), re.M
    ):
        prefix = "humanbody" if package == "(root)" else f"humanbody.{package.strip('`/')}"
        listed.add(f"{prefix}.{module}")
    actual = {m for m, path in _modules().items() if path.name != "__init__.py"}
    assert actual - listed == set(), "modules missing from docs/architecture.md"
    assert listed - actual == set(), "docs/architecture.md lists modules that do not exist"


@pytest.mark.parametrize("module", sorted(_modules()))
def test_imports_flow_down_the_chain(module):
    own = _group(module)
    if own in BASE or own == "__main__":
        allowed = set(BASE) | ({"cli"} if own == "__main__" else set())
    else:
        allowed = set(BASE) | set(CHAIN[: CHAIN.index(own) + 1])
    if module == "humanbody":  # the public API re-exports every stage
        return
    against = {
        _group(target)
        for target in _imports(module, _modules()[module])
        if _group(target) not in allowed and (module, _group(target)) not in EXCEPTIONS
    }
    assert against == set(), f"{module} imports downstream packages {sorted(against)}"


@pytest.mark.parametrize("module", sorted(_modules()))
def test_modules_and_functions_stay_small(module):
    path = _modules()[module]
    text = path.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= MAX_MODULE_LINES
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            length = node.end_lineno - node.lineno + 1
            assert length <= MAX_FUNCTION_LINES, f"{node.name} is {length} lines"
