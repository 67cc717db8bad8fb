"""The code keeps DESIGN.md's one-way flow: a module imports only from the rooms upstream of it
(the table below, the same as DESIGN.md's), and no two rooms import each other, directly or in a
cycle. Deprecated shims (modules with ``DEPRECATED_SHIM``) forward to their new homes and are
left out, and so is an import on a line marked ``deprecated shim`` (an old name forwarded to its
new home for one release)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "planner"
BASE = {"errors", "_atomic", "_blas", "_csv", "_json", "_version", "angles", "options", "splines"}

UPSTREAM: dict[str, set[str]] = {
    "_version": set(),
    "errors": set(),
    "_atomic": set(),
    "_blas": set(),
    "_csv": {"errors"},
    "_json": set(),
    "angles": set(),
    "options": set(),
    "splines": set(),
    "problem": {"errors", "options"},
    "_bridge": BASE,
    "codegen": BASE | {"_bridge"},
    "robot": BASE | {"_bridge"},
    "robots": BASE | {"robot", "_bridge"},
    "ocp": BASE | {"codegen"},
    "_mcap": BASE,
    "trajectory": BASE | {"_mcap"},
    "interchange": BASE | {"robot", "robots", "trajectory", "_mcap"},
    "methods": BASE | {"robot", "robots", "trajectory", "codegen"},
    "tasks": BASE | {"problem", "robot", "robots", "ocp"},
    "checking": BASE | {"problem", "robot", "robots", "tasks", "trajectory"},
    "guesses": BASE | {"problem", "robot", "ocp", "tasks", "trajectory", "methods", "sim"},
    "planning": BASE | {"problem", "robot", "ocp", "tasks", "guesses", "trajectory", "checking"},
    "control": BASE | {"robot", "trajectory", "ocp", "codegen"},
    "sim": BASE | {"robot", "trajectory", "control", "_bridge"},
    "metrics": BASE | {"robot", "trajectory", "sim", "control"},
    "closed_loop": BASE
    | {"problem", "robot", "trajectory", "control", "sim", "metrics", "methods", "checking", "tasks"},
    "robustness": BASE | {"problem", "tasks", "planning", "closed_loop"},
    "executors": BASE | {"planning"},
    "sweep": BASE | {"problem", "robots", "tasks", "planning", "closed_loop", "robustness"},
    "plot": BASE,
    "viewer": BASE | {"problem", "robot", "robots", "trajectory", "_mcap"},
    "output": BASE | {"plot", "trajectory", "problem", "viewer", "_mcap"},
    "cli": None,  # the command line may use every room
    "__init__": None,
}
"""Room -> the rooms it may import (None: any)."""


def _room(module: str) -> str:
    parts = module.split(".")
    return "__init__" if len(parts) == 1 else parts[1]


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def imports_of(path: Path) -> list[tuple[str, int]]:
    """(imported planner module, line) for every import in the file, function-local ones too."""
    text = path.read_text()
    tree = ast.parse(text)
    lines = text.splitlines()
    module = _module_name(path)
    package = module if _is_package(path) else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom) and "deprecated shim" in lines[node.lineno - 1]:
            continue
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names if a.name.split(".")[0] == "planner"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "planner":
                continue
            if node.module is None or target == "planner":  # from . import x: x may be a module
                out += [(f"{target}.{a.name}", node.lineno) for a in node.names]
            else:
                out.append((target, node.lineno))
    return out


def _modules() -> dict[str, Path]:
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        if "DEPRECATED_SHIM" in path.read_text():
            continue
        found[_module_name(path)] = path
    return found


def _edges() -> list[tuple[str, str, str]]:
    """(importing room, imported room, where) for every import between rooms."""
    modules = _modules()
    edges = []
    for name, path in modules.items():
        for target, line in imports_of(path):
            a, b = _room(name), _room(target)
            if target == "planner" or b == "__init__":
                b = "__init__"
            if a != b:
                edges.append((a, b, f"{path.relative_to(PACKAGE.parent)}:{line} imports {target}"))
    return edges


def test_every_room_is_in_the_table():
    """A new room must be placed in the flow (here and in DESIGN.md) before it can land."""
    rooms = {_room(m) for m in _modules()}
    assert rooms - set(UPSTREAM) == set()


def test_no_import_runs_back_up_the_flow():
    backward = [where for a, b, where in _edges() if UPSTREAM[a] is not None and b not in UPSTREAM[a]]
    assert backward == []


def test_the_rooms_form_no_cycle():
    graph: dict[str, set[str]] = {}
    for a, b, _ in _edges():
        graph.setdefault(a, set()).add(b)
    cycle = _find_cycle(graph)
    assert cycle is None, " -> ".join(cycle)


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if state.get(nxt) is None and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if state.get(node) is None and (found := visit(node)):
            return found
    return None


def _documented_table() -> dict[str, set[str] | None]:
    """The "may import" column of ARCHITECTURE.md's room table."""
    table: dict[str, set[str] | None] = {}
    for line in (PACKAGE.parent / "ARCHITECTURE.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 5 or cells[0] in ("room", "---") or set(cells[0]) <= {"-"}:
            continue
        names = {c.strip() for c in cells[2].split(",")}
        table[cells[0]] = None if names == {"any"} else names
    return table


def test_the_table_matches_architecture_md():
    """ARCHITECTURE.md (the project's copy of DESIGN.md's stage table) allows exactly what the
    test allows, room by room ("base" stands for the base modules)."""
    documented = _documented_table()
    for room, allowed in documented.items():
        expected = UPSTREAM[room]
        if allowed is not None and "base" in allowed:
            allowed = (allowed - {"base"}) | BASE
        assert allowed == expected, room
    rooms = set(UPSTREAM) - BASE - {"__init__", "_bridge", "codegen", "_mcap"}
    assert rooms - set(documented) == set()


@pytest.mark.parametrize(
    "source, expected",
    [
        ("from ..planning import plan\n", ("tasks", "planning")),
        ("from ..trajectory import Trajectory\n", ("tasks", "trajectory")),
    ],
)
def test_the_check_sees_a_backward_import(tmp_path, source, expected):
    """The scan reads relative imports: a damaged tasks module that imports the pipeline is
    reported as backward; one that imports the trajectory type is too (tasks do not need it)."""
    path = PACKAGE / "tasks" / "_layer_probe.py"
    path.write_text(source)
    try:
        edges = [(a, b) for a, b, _ in _edges()]
    finally:
        path.unlink()
    assert expected in edges
    assert expected[1] not in UPSTREAM[expected[0]]


def test_the_cycle_finder_finds_a_cycle():
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": {"c"}}) is None
