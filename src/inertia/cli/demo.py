"""``inertia demo``: a tour of what exists, on generated data, writing into one folder."""

from __future__ import annotations

import json
from pathlib import Path

from rich.text import Text

from inertia.cli.console import check_output, console, say
from inertia.core.atomic import write_text
from inertia.core.errors import ValidationError
from inertia.demo import run_demo


def run(out: Path) -> None:
    """Check that ``out`` is (or can become) a writable folder, run the demo into it, write ``demo.json``."""
    _prepare_folder(out)
    outputs = run_demo(out)
    console.print(Text.assemble(("demo done", "bold green"), f": outputs in {out.resolve()}"))
    for name, path in outputs.items():
        say(f"  {name}: {path}")
    write_text(out / "demo.json", json.dumps({k: str(v) for k, v in outputs.items()}, indent=2))


def _prepare_folder(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise ValidationError(f"--out {str(out)!r} is a file: give a folder for the demo's outputs")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValidationError(f"--out {str(out)!r}: cannot create the folder ({exc.strerror or exc})") from None
    check_output(out / "demo.json", "--out")
