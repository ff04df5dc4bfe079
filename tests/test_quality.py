"""Lint and type checks are part of the test suite: ruff and mypy --strict must be clean; no
import circle among the project's modules, and no test module imported by another module."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import UNIT

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.timeout(600)


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=600 * UNIT)


def test_ruff_lint_is_clean() -> None:
    done = _run(sys.executable, "-m", "ruff", "check", ".")
    assert done.returncode == 0, done.stdout + done.stderr


def test_ruff_format_is_clean() -> None:
    done = _run(sys.executable, "-m", "ruff", "format", "--check", ".")
    assert done.returncode == 0, done.stdout + done.stderr


def test_mypy_strict_is_clean() -> None:
    done = _run(sys.executable, "-m", "mypy", "--strict")
    assert done.returncode == 0, done.stdout + done.stderr


# -- the import graph of the project's own modules ----------------------------------------------
#: the project's top-level packages (its code, its tests, examples, benchmarks and tools)
PACKAGES = (
    "wireformat", "rcll_cli", "field_model", "refbox_emulator", "physics_sim", "match_runner",
    "robot_agent", "teamserver", "examples", "benchmarks", "tools", "tests",
)  # fmt: skip


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    found: dict[str, Path] = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if "_pb2" not in path.name:
                found[_module_name(path)] = path
    return found


def _top_level_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    """Imports that run when the module is imported, and those under ``if TYPE_CHECKING:`` (a
    circle for the type checker is one for the reader too). Imports inside a function are left
    out: they are how a module defers a heavy dependency (dask, matplotlib) to when it is used."""
    found: list[ast.Import | ast.ImportFrom] = []
    pending: list[ast.stmt] = list(tree.body)
    while pending:
        node = pending.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            found.append(node)
        elif isinstance(node, ast.If | ast.Try | ast.With):
            for block in ("body", "orelse", "finalbody", "handlers"):
                for child in getattr(node, block, []):
                    pending.extend(child.body if isinstance(child, ast.ExceptHandler) else [child])
    return found


def _import_graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports (``from a import b`` is ``a.b`` if that is a
    module, else ``a``)."""
    modules = _modules()
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        targets: set[str] = set()
        for node in _top_level_imports(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
                continue
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            for alias in node.names:
                targets.add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base)
        graph[name] = {t for t in targets if t in modules and t != name}
    return graph


def _circles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[frozenset[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph[node]):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(frozenset(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_no_import_circle_among_the_project_modules() -> None:
    circles = [sorted(c) for c in _circles(_import_graph())]
    assert not circles, circles


def test_no_module_imports_a_test_module_and_benchmarks_import_only_the_test_support() -> None:
    graph = _import_graph()
    wrong = []
    for name, targets in sorted(graph.items()):
        for target in sorted(targets):
            is_test = target.rpartition(".")[2].startswith("test_")
            if is_test:
                wrong.append(f"{name} imports the test module {target}")
            outside = target.startswith("tests.") and not target.startswith("tests.support")
            if name.startswith("benchmarks") and outside:
                wrong.append(f"{name} imports {target}, not tests.support")
    assert not wrong, wrong


def test_helper_modules_of_the_tests_live_in_tests_support() -> None:
    """Outside ``tests/support`` a module under ``tests/`` is a test, a conftest or a package."""
    allowed = ("__init__.py", "conftest.py")
    strays = [
        str(path.relative_to(ROOT))
        for path in sorted((ROOT / "tests").rglob("*.py"))
        if "support" not in path.relative_to(ROOT / "tests").parts
        and path.name not in allowed
        and not path.name.startswith("test_")
    ]
    assert not strays, strays


#: the subpackages of match_runner each may import: the shared plumbing (processes, referee) none,
#: the match only the plumbing, the sweep and the drills the match too; the flood needs no match
MATCH_RUNNER_LAYERS = {
    "processes": set(),
    "referee": set(),
    "match": {"processes", "referee"},
    "flood": {"processes", "referee"},
    "drills": {"match", "processes", "referee"},
    "sweep": {"match", "processes", "referee"},
}


def test_match_runner_subpackages_import_only_the_layers_below() -> None:
    wrong = []
    for name, targets in sorted(_import_graph().items()):
        parts = name.split(".")
        if parts[0] != "match_runner" or len(parts) < 3:
            continue
        allowed = {parts[1], *MATCH_RUNNER_LAYERS.get(parts[1], set())}
        for target in sorted(targets):
            other = target.split(".")
            if other[0] == "match_runner" and other[1] not in allowed:
                wrong.append(f"{name} imports {target}")
    assert not wrong, wrong
