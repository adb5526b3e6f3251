"""inertia.batch's floor: above orientation and datasets, below the applications; it never imports the CLI, and
Dask only inside the function that runs it (so ``import inertia.batch`` works without the batch extra)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import inertia

SRC = Path(inertia.__file__).resolve().parent
ALLOWED = {"core", "io", "body", "datasets", "orientation", "batch"}


def _imports(path: Path) -> list[tuple[int, str, bool]]:
    """(line, module, at module level) of every import in ``path``."""
    tree = ast.parse(path.read_text())
    top = {id(n) for n in tree.body}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.append((node.lineno, node.module, id(node) in top))
        elif isinstance(node, ast.Import):
            out.extend((node.lineno, a.name, id(node) in top) for a in node.names)
    return out


def test_batch_imports_only_its_floor_and_below() -> None:
    bad = [f"{p.name}:{line} imports {m}" for p in (SRC / "batch").glob("*.py") for line, m, _ in _imports(p)
           if m.startswith("inertia.") and m.split(".")[1] not in ALLOWED]
    assert not bad, bad


def test_dask_is_imported_lazily() -> None:
    top = [f"{p.name}:{line} imports {m}" for p in (SRC / "batch").glob("*.py") for line, m, at_top in _imports(p)
           if at_top and m.split(".")[0] in ("dask", "distributed")]
    assert not top, top
    code = "import sys, inertia.batch; print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', " \
           "'distributed')))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env={"PYTHONPATH": str(SRC.parent)})
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"
