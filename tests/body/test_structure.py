"""The import structure of io, body and datasets, read from the source (every import, also inside functions):
no circle between body modules, io never imports body or datasets, body never imports datasets."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import inertia

SRC = Path(inertia.__file__).parent


def _module(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """The inertia modules ``path`` imports (``from inertia.body import kinematics`` -> ``inertia.body.kinematics``
    when that is a module, else the package)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("inertia")}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("inertia"):
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                is_mod = (SRC.parent / Path(*sub.split("."))).with_suffix(".py").is_file()
                out.add(sub if is_mod else node.module)
    return out


def _graph(package: str) -> dict[str, set[str]]:
    files = sorted((SRC / package).rglob("*.py"))
    mods = {_module(f): f for f in files}
    return {m: {i for i in _imports(f) if i in mods and i != m} for m, f in mods.items()}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == 1:
                return [*stack[stack.index(n):], n]
            if n not in state and (c := visit(n)):
                return c
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (c := visit(m)):
            return c
    return None


@pytest.mark.parametrize("package", ["io", "body", "datasets"])
def test_no_circle_between_modules(package):
    graph = _graph(package)
    graph.pop(f"inertia.{package}", None)  # the package's __init__ re-exports its modules
    assert _cycle(graph) is None


def test_the_motion_module_and_the_bvh_module_import_one_way():
    graph = _graph("body")
    assert "inertia.body.bvh_motion" in graph["inertia.body.motion"]
    assert "inertia.body.motion" not in graph["inertia.body.bvh_motion"]
    assert not (SRC / "body" / "bvh_writer.py").exists()


@pytest.mark.parametrize(("package", "forbidden"), [
    ("io", ("inertia.body", "inertia.datasets", "inertia.sensors", "inertia.orientation", "inertia.cli")),
    ("body", ("inertia.datasets", "inertia.orientation", "inertia.cli")),
    ("datasets", ("inertia.orientation", "inertia.cli")),
])
def test_no_import_runs_up_a_floor(package, forbidden):
    bad = {(_module(f), i) for f in (SRC / package).rglob("*.py") for i in _imports(f) if i.startswith(forbidden)}
    assert bad == set()
