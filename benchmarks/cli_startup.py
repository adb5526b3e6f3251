"""Start-up time of the ``inertia`` command, next to the plain ``python -c pass`` baseline, as JSON.

Each command runs in a fresh interpreter ``--repeat`` times (default 10, as hyperfine would); the best wall time
counts (the least disturbed by other processes on the machine), the median is shown beside it; beside the
plain interpreter, the floor of a typer app (importing typer), and with typer's rich help formatter. The budget is
0.3 s for ``inertia --help`` and ``inertia --version``. ``imported`` says whether scipy, matplotlib, numpy,
pandas or pyarrow are imported by ``import inertia.cli.main`` (they must not be). Run:
``python benchmarks/cli_startup.py [--repeat N]``; it uses the Python that runs it and the ``inertia`` it imports.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import emit

BUDGET_S = 0.3
HEAVY = ("scipy", "matplotlib", "numpy", "pandas", "pyarrow")

COMMANDS: dict[str, list[str]] = {
    "python -c pass": ["-c", "pass"],
    # the floor of any typer app (plain help): what inertia adds is the difference; rich's help formatter on top
    "import typer": ["-c", "import typer.main"],
    "import typer, rich help": ["-c", "import typer.main, typer.rich_utils"],
    "inertia --version": ["-m", "inertia", "--version"],
    "inertia --help": ["-m", "inertia", "--help"],
    "inertia body --help": ["-m", "inertia", "body", "--help"],
}


def wall_times(args: list[str], repeat: int) -> list[float]:
    """Wall time (s) of ``repeat`` runs of ``python args`` in fresh interpreters (output discarded)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    return times


def heavy_imports() -> dict[str, bool]:
    """Which of :data:`HEAVY` ``import inertia.cli.main`` imports (in a fresh interpreter)."""
    code = ("import sys, inertia.cli.main; "
            f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout.split()
    return {m: m in out for m in HEAVY}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=10, help="runs per command (best counts)")
    args = parser.parse_args()
    rows = {}
    for name, argv in COMMANDS.items():
        times = wall_times(argv, args.repeat)
        rows[name] = {"best_s": round(min(times), 4), "median_s": round(statistics.median(times), 4)}
    base = rows["python -c pass"]["best_s"]
    for row in rows.values():
        row["over_baseline_s"] = round(row["best_s"] - base, 4)
    within = all(rows[c]["best_s"] < BUDGET_S for c in ("inertia --version", "inertia --help"))
    emit({"benchmark": "cli_startup", "repeat": args.repeat, "budget_s": BUDGET_S, "within_budget": within,
          "commands": rows, "imported_by_cli_main": heavy_imports()})


if __name__ == "__main__":
    main()
