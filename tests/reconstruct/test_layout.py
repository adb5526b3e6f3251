"""Only ``inertia.reconstruct.protocols`` imports ``inertia.datasets`` (docs/architecture.md rule 7)."""

from __future__ import annotations

import ast
from pathlib import Path

import inertia.reconstruct

ROOT = Path(inertia.reconstruct.__file__).parent


def test_only_protocols_import_datasets():
    offenders = []
    for path in ROOT.rglob("*.py"):
        if "protocols" in path.relative_to(ROOT).parts:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else (
                [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            offenders += [f"{path.name}: {n}" for n in names if n.startswith("inertia.datasets")]
    assert offenders == []
