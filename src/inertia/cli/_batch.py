"""The CLI side of :mod:`inertia.batch`: which mode a command line asks for, a rich progress bar, the summary."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import typer
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from inertia.core.errors import ValidationError

BATCH_FORMATS = ("npz", "parquet")


def is_single_file(inputs: Sequence[Path], out: Path) -> bool:
    """One input file and an ``--out`` file name (a suffix, not an existing folder): today's one-file behaviour.

    Several inputs, a folder among them, or an ``--out`` without a suffix (or an existing folder) make a batch.
    """
    return len(inputs) == 1 and not inputs[0].is_dir() and not out.is_dir() and out.suffix != ""


def check_batch_out(out: Path, stream_suffixes: Sequence[str]) -> None:
    """``--out`` of a batch is a folder: refuse a stream file name, which says the user expected one output."""
    if out.suffix in stream_suffixes and not out.is_dir():
        raise ValidationError(f"--out {str(out)!r}: with several inputs or a folder, --out is a folder (one output "
                              "per input); give a folder name")


def check_single_options(**given: Any) -> None:
    """Refuse batch-only options (``--workers``...) on a one-file command line."""
    used = [name for name, value in given.items() if value]
    if used:
        raise ValidationError(f"{', '.join(used)} apply to a batch (several inputs or a folder, --out a folder), "
                              "not to one input file")


def backend_for(workers: int | None, scheduler: str | None, say: Callable[[str], None]) -> dict[str, Any]:
    """``run_batch`` keywords for ``--workers`` / ``--scheduler``.

    ``--workers 1`` runs in this process; without Dask installed and no option given, the files are processed one
    after another with a note; ``--workers N>1`` or ``--scheduler`` without Dask is refused saying what to install.
    """
    from inertia.batch import dask_available

    if workers is not None and scheduler is not None:
        raise ValidationError("--workers starts a local cluster and --scheduler uses a running one: give one of them")
    if workers == 1:
        return {"backend": "sequential"}
    if not dask_available():
        if workers is None and scheduler is None:
            say("note: dask is not installed (pip install 'inertia[batch]'): processing the files one after another")
            return {"backend": "sequential"}
        flag = "--scheduler" if scheduler is not None else f"--workers {workers}"
        raise ValidationError(f"{flag} needs dask.distributed: pip install 'inertia[batch]' (or give --workers 1)")
    return {"backend": "dask", "n_workers": workers, "scheduler": scheduler}


def describe(backend: dict[str, Any]) -> str:
    """``sequential``, ``3 workers``, ``a worker per CPU`` or the scheduler's address, for the progress bar."""
    if backend["backend"] == "sequential":
        return "sequential"
    if backend.get("scheduler"):
        return str(backend["scheduler"])
    n = backend.get("n_workers")
    return f"{n} workers" if n else "a worker per CPU"


def run_with_progress(run: Callable[..., Any], label: str, err_console: Any) -> Any:
    """Call ``run(progress=callback)`` under a rich progress bar on ``err_console``; return its result."""
    from inertia.batch import BatchProgress

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.fields[tally]}"), TimeElapsedColumn(), TimeRemainingColumn(),
                  console=err_console, transient=False) as bar:
        task = bar.add_task(escape(label), total=None, tally="")

        def progress(p: BatchProgress) -> None:
            tally = f"done {p.done}, skipped {p.skipped}, failed {p.failed}"
            bar.update(task, total=p.total, completed=p.finished, tally=tally)

        return run(progress=progress)


def summary_tables(result: Any) -> list[Table]:
    """The counts table, and a table of the failures (input relative to the inputs' folder, error, message)."""
    counts = Table("done", "skipped", "failed", "total", title="inertia batch")
    counts.add_row(str(result.n_done), str(result.n_skipped), str(result.n_failed), str(len(result.outcomes)))
    tables = [counts]
    if result.failures:
        base = Path(result.base)
        failed = Table("input", "error", "message", title=f"failed ({result.n_failed})")
        for f in result.failures:
            p = Path(f.input)
            name = p.relative_to(base).as_posix() if p.is_relative_to(base) else str(p)
            kind = "" if f.error["kind"] == "inertia" else f" ({f.error['kind']})"
            failed.add_row(escape(name), escape(f.error["type"] + kind), escape(f.error["message"]))
        tables.append(failed)
    return tables


def exit_if_failed(result: Any, err_console: Any, *listed_in: str | Path) -> None:
    """Exit with code 1 after an error line when any input of a batch run failed: ``error: F of N inputs failed
    (listed above and in ...)``, naming the files (a manifest, a summary table) that list the failures too."""
    if not result.n_failed:
        return
    where = " and in ".join(str(p) for p in listed_in)
    err_console.print(f"error: {result.n_failed} of {len(result.outcomes)} inputs failed (listed above and in "
                      f"{where})", markup=False, highlight=False)
    raise typer.Exit(code=1)
