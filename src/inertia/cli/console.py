"""What every command module shares: the two rich consoles, literal printing, output checks, progress bars.

Command modules import from here, never from :mod:`inertia.cli.main` (which imports them to run them). This
module imports nothing heavy: rich itself is imported when a console is first used, its progress module when a bar
is made.
"""

from __future__ import annotations

import errno
import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from inertia.core.atomic import check_writable
from inertia.core.errors import ValidationError

if TYPE_CHECKING:
    from rich.console import Console
    from rich.progress import Progress

# wide enough that no table cell, path or message a file or a pipe receives is ever hard-wrapped
_PIPE_WIDTH = 100_000

STREAM_SUFFIXES = (".npz", ".parquet")  # what SensorStream.save writes

_CONSOLES = {"console": False, "err_console": True}  # name: on stderr
"""``console`` (results: tables, JSON, "wrote ...") and ``err_console`` (progress, warnings, errors), made on
first use (``from inertia.cli.console import console``), so that ``inertia --version`` does not import rich."""


def _make_console(*, stderr: bool) -> Console:
    from rich.console import Console

    class _Console(Console):
        """A rich Console that leaves a closed pipe to :func:`inertia.cli.main.main` (rich itself would exit 1)."""

        def on_broken_pipe(self) -> None:
            self.quiet = True
            raise BrokenPipeError(errno.EPIPE, os.strerror(errno.EPIPE))

    c = _Console(stderr=stderr, soft_wrap=True)
    if not c.is_terminal:
        c.width = _PIPE_WIDTH
    return c


def __getattr__(name: str) -> Console:
    if name in _CONSOLES:
        made = globals()[name] = _make_console(stderr=_CONSOLES[name])
        return made
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _get(name: str) -> Console:
    return globals().get(name) or __getattr__(name)


def say(text: str, *, style: str | None = None) -> None:
    """Print ``text`` on stdout literally (a ``[`` in a path is not rich markup) and never hard-wrapped."""
    _get("console").print(text, markup=False, style=style)


def err_line(text: str) -> None:
    """Print ``text`` on stderr literally, as one line."""
    _get("err_console").print(text, markup=False, highlight=False)


def check_output(path: Path, option: str = "--out", *, suffixes: Sequence[str] | None = None) -> Path:
    """Check the output ``path`` given to ``option`` before any work: its folder exists and is writable.

    ``suffixes`` (e.g. ``(".npz", ".parquet")``) also checks the file name's suffix. Raises
    :class:`~inertia.core.errors.ValidationError` naming the option, the path and what to change.
    """
    check_writable(path, what=option)
    if suffixes is not None and path.suffix not in suffixes:
        raise ValidationError(f"{option} {str(path)!r}: the file name must end in {' or '.join(suffixes)}")
    return path


def positive_hz(value: float | None) -> float | None:
    """A typer callback: a rate option must be a finite number of Hz above 0 (click's message names the flag)."""
    import math

    import typer

    if value is not None and not (math.isfinite(value) and value > 0):
        raise typer.BadParameter(f"must be a finite number of Hz above 0, got {value:g}")
    return value


def count_bar() -> Progress:
    """A progress bar on stderr for a job of counted steps: ``label ━━━━━━ 12/40 0:00:07 0:00:16``.

    Use it as a context manager; the bar stays on screen when the job ends (a record of what ran). On a
    stderr that is not a terminal (a log file, a pipe) rich draws it once at the end instead of animating it.
    """
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    TimeRemainingColumn(), console=_get("err_console"), transient=False)


@contextmanager
def counted(label: str) -> Iterator[Callable[[int, int], None]]:
    """A counted progress bar on stderr, as a ``progress(done, total)`` callback for the library.

    Yields the callback: each call moves the bar to ``done`` of ``total`` steps. The bar appears with the first
    call, so that a job refused before its first step (a bad input) prints its error alone.
    """
    from rich.markup import escape

    bar: Progress | None = None
    task = None

    def progress(done: int, total: int) -> None:
        nonlocal bar, task
        if bar is None:
            bar = count_bar()
            bar.start()
            task = bar.add_task(escape(label), total=total)
        bar.update(task, completed=done, total=total)  # type: ignore[arg-type]

    try:
        yield progress
    finally:
        if bar is not None:
            bar.stop()
