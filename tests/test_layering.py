"""The layers of the project, checked on the sources and in a fresh interpreter.

* ``releq_gym`` (core and environments) imports nothing of the upper layer (``agents``,
  ``experiments``), at module level or inside functions;
* the math core (``releq_gym.lie``, ``.mechanics``, ``.control``, ``.systems``, ``.validation``)
  imports no Gymnasium;
* ``agents`` imports nothing of ``experiments``;
* ``import releq_gym`` loads no Stable-Baselines3, torch or matplotlib;
* no import cycle between the project's modules (imports anywhere in a module count);
* no tracked file points outside the repository.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("releq_gym", "agents", "experiments")
CORE = ("releq_gym/lie", "releq_gym/mechanics", "releq_gym/control")
CORE_FILES = ("releq_gym/systems.py", "releq_gym/validation.py")


def _sources(*folders: str) -> list[Path]:
    files: list[Path] = []
    for folder in folders:
        path = ROOT / folder
        files.extend([path] if path.is_file() else sorted(path.rglob("*.py")))
    return files


def _module_name(file: Path) -> str:
    parts = list(file.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _runtime_nodes(tree: ast.Module) -> Iterator[ast.AST]:
    """Every node of ``tree`` except those under ``if TYPE_CHECKING:`` (never executed)."""
    todo: list[ast.AST] = [tree]
    while todo:
        node = todo.pop()
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            todo.extend(node.orelse)
            continue
        yield node
        todo.extend(ast.iter_child_nodes(node))


def _imports(file: Path) -> Iterator[str]:
    """Absolute names of the modules ``file`` imports anywhere (relative imports resolved)."""
    tree = ast.parse(file.read_text(encoding="utf-8"), filename=str(file))
    package = _module_name(file).split(".")
    if file.name != "__init__.py":
        package = package[:-1]
    for node in _runtime_nodes(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
                if node.module is None:
                    for alias in node.names:
                        yield f"{module}.{alias.name}"
                    continue
                yield module
            elif node.module:
                yield node.module


def _offenders(files: list[Path], forbidden: tuple[str, ...]) -> list[str]:
    out = []
    for file in files:
        for name in _imports(file):
            if name.split(".")[0] in forbidden or name in forbidden:
                out.append(f"{file.relative_to(ROOT)} imports {name}")
    return out


def test_core_package_imports_no_upper_layer() -> None:
    assert _offenders(_sources("releq_gym"), ("agents", "experiments")) == []


def test_math_core_imports_no_gymnasium() -> None:
    offenders = _offenders(_sources(*CORE, *CORE_FILES), ("gymnasium", "gym"))
    assert offenders == []


def test_agents_import_no_experiments() -> None:
    assert _offenders(_sources("agents"), ("experiments",)) == []


def test_no_heavy_module_on_import() -> None:
    code = (
        "import sys, releq_gym, gymnasium as gym; gym.make('ReleqSatellite-v0').reset(seed=0); "
        "bad = sorted(m for m in ('stable_baselines3', 'torch', 'matplotlib', 'agents', "
        "'experiments', 'ray', 'optuna') if m in sys.modules); print(','.join(bad))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert out.stdout.strip() == ""


def test_no_import_cycles() -> None:
    files = _sources(*PACKAGES)
    modules = {_module_name(f): f for f in files}
    graph: dict[str, set[str]] = {}
    for name, file in modules.items():
        targets = set()
        for imported in _imports(file):
            # ``from pkg import mod`` names a module; ``from mod import func`` names its module
            while imported and imported not in modules:
                imported = imported.rpartition(".")[0]
            if imported and imported != name and not name.startswith(imported + "."):
                targets.add(imported)
        graph[name] = targets
    cycles: list[list[str]] = []
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt) :] + [nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node)
    assert cycles == []


# spelled in parts, so that this file does not itself contain what it looks for
@pytest.mark.parametrize("needle", ["shared" + "/design", "ALGORITHM" + "_NOTES", "../" + "shared"])
def test_no_file_points_outside_the_repository(needle: str) -> None:
    out = subprocess.run(
        ["git", "grep", "-l", "-F", needle, "--", "."],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    if out.returncode not in (0, 1):
        pytest.skip("not a git checkout")
    assert out.stdout.split() == []
