"""Small helpers of the CLI tests: run ``main()`` in-process, or ``python -m inertia`` in a subprocess."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import inertia
from inertia.cli import main as cli_main

SRC = Path(inertia.__file__).resolve().parents[1]


def run_main(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """``inertia ARGS`` in-process: (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as exit_info:
        cli_main.main(list(args))
    out, err = capsys.readouterr()
    return int(exit_info.value.code or 0), out, err


def run_python(cwd: Path, *args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """``python ARGS`` in a fresh interpreter importing this checkout's inertia."""
    base = {k: v for k, v in os.environ.items() if k not in ("INERTIA_DEBUG", "FORCE_COLOR", "TTY_COMPATIBLE")}
    base.update(PYTHONPATH=str(SRC), INERTIA_DATA=str(cwd / "home"), **(env or {}))
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, env=base, timeout=120, cwd=cwd)


def flat(text: str) -> str:
    """Help or error text without rich's box characters and line wrapping: words in one line, single spaces."""
    return re.sub(r"\s+", " ", re.sub(r"[│╭╮╰╯─]", " ", text)).strip()
