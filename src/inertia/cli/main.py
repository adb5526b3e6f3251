"""The ``inertia`` command: the root typer app; command groups register themselves in :data:`GROUPS`.

:func:`main` is the only way out to the user: whatever a command raises ends in one line on stderr and an exit
code (:data:`EXIT_ERROR`, :data:`EXIT_BUG`, :data:`EXIT_INTERRUPTED`), never in a Python traceback unless
``--debug`` (or ``INERTIA_DEBUG=1``) asks for it. Warnings become one ``warning: ...`` line each, and a closed
stdout (``inertia datasets list | head -1``) ends the command quietly.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import shlex
import sys
import traceback
import warnings
from collections import Counter
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TextIO

import typer
import typer.main
from typer.core import TyperGroup

import inertia

# re-exported: command modules written before inertia.cli.console import these names from here
from inertia.cli.console import STREAM_SUFFIXES, check_output, err_line, say  # noqa: F401
from inertia.core.errors import InertiaError, InertiaWarning

if TYPE_CHECKING:
    from typer import _click as click

EXIT_ERROR = 1  # an inertia error or an OSError of the environment (no space, no permission): the input's fault
EXIT_BUG = 70  # sysexits' EX_SOFTWARE: anything unexpected; click already uses 2 for a usage error
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports it

# click's base of usage errors, wherever this typer takes click from (vendored since typer 0.2x, a dependency before)
_ClickException: type[Exception] = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")

# (module under inertia.cli, command group name, its one-line help): each module defines `app` (a typer.Typer)
# whose help is the same line (a test checks); a module is imported only when its group runs, so that
# `inertia --help` does not pay for what the groups import
GROUPS: list[tuple[str, str, str]] = [
    ("datasets", "datasets", "The data home ($INERTIA_DATA): list, fetch and verify the known datasets."),
    ("orientation", "orientation", "Orientation estimation (vqf, madgwick, accel_inclination) and its benchmark."),
    ("body", "body", "Body model: stick figures, BVH export, virtual sensors from motion capture."),
    ("activity", "activity", "Activity classification (thesis ch. 3): train, test, classify, evaluate."),
    ("legagility", "legagility", "Leg agility (UPDRS, thesis ch. 4): analyse two thigh IMUs, simulate sessions with "
     "ground truth."),
    ("posture", "posture",
     "Arm posture recognition (thesis ch. 2): simulate, train, run, evaluate; UJIIndoorLoc fingerprints."),
    ("reconstruct", "reconstruct", "Motion reconstruction from 5 sensors by nearest-neighbour search (thesis ch. 5): "
                                   "database, run, evaluate."),
]


class _LazyGroup(TyperGroup):
    """A command group listed by name and help; its module is imported when the group is run or completed."""

    def __init__(self, module: str, name: str, help: str) -> None:
        super().__init__(name=name, help=help)
        self._module = module
        self._real: click.Command | None = None

    def real(self) -> click.Command:
        if self._real is None:
            mod = importlib.import_module(f"inertia.cli.{self._module}")
            self._real = typer.main.get_command(mod.app)
            self._real.name = self.name
        return self._real

    def make_context(self, info_name: str | None, args: list[str], parent: click.Context | None = None,
                     **extra: Any) -> click.Context:
        return self.real().make_context(info_name, args, parent=parent, **extra)


class _RootGroup(TyperGroup):
    """The root command: its own commands plus the lazily imported :data:`GROUPS`."""

    def __init__(self, **attrs: Any) -> None:
        super().__init__(**attrs)
        for module, name, text in GROUPS:
            self.add_command(_LazyGroup(module, name, text), name)


app = typer.Typer(
    name="inertia",
    help="Inertial human-motion analysis (Giuberti 2014 and beyond).",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    cls=_RootGroup,
    rich_markup_mode=None,  # plain click help: starts without rich_utils, keeps [w, x, y, z] literally
)


def __getattr__(name: str) -> Any:
    """``console`` and ``err_console``, still importable from here (they live in :mod:`inertia.cli.console`)."""
    if name in ("console", "err_console"):
        from inertia.cli import console as shared

        return getattr(shared, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class _Session:
    """What one run of :func:`main` knows beyond its arguments."""

    debug = False


def _debug_requested() -> bool:
    return _Session.debug or os.environ.get("INERTIA_DEBUG", "").strip().lower() in ("1", "true", "yes", "on")


def _version(value: bool) -> None:
    if value:
        sys.stdout.write(f"inertia {inertia.__version__}\n")  # no console: --version starts without rich
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
    debug: Annotated[bool, typer.Option("--debug", help="On an unexpected error, show the Python traceback "
                                                        "(also INERTIA_DEBUG=1).")] = False,
) -> None:
    """Inertial human-motion analysis."""
    _Session.debug = _Session.debug or debug


@app.command()
def info(
    file: Annotated[Path, typer.Argument(help="A recording: .npz/.parquet stream, or any file a reader knows.")],
    json_out: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """What a recording holds: sensors, channels, units, rate, duration, labels.

    Reads any file a reader knows and shows it as inertia holds it after the reader's one conversion to SI:
    time in s, acc in m/s^2, gyr in rad/s, mag in uT (or a.u. where the file states no unit), baro in Pa,
    positions in m, quaternions [w, x, y, z] (scalar first, sensor-to-world); each channel's frame (sensor,
    world, segment) as the reader declares it. Writes nothing (--json prints the same summary as JSON).
    """
    from inertia.cli import info as info_cmd

    info_cmd.run(file, json_out=json_out)


@app.command()
def demo(
    out: Annotated[Path, typer.Option("--out", help="Folder for the demo's outputs.")] = Path("demo-output"),
) -> None:
    """Run the demo on generated data and write its outputs to OUT.

    Reads nothing (no dataset needed). Writes figures (stick figures in metres, world Z up; a GIF), stream files
    (.npz: time in s, acc m/s^2, gyr rad/s, mag uT, baro Pa, quat [w, x, y, z] sensor-to-world in a Z-up world),
    orientation results as JSON (errors in degrees, names ending _deg) and demo.json listing every output.
    """
    from inertia.cli import demo as demo_cmd

    demo_cmd.run(out)


# --- warnings: one clean line each ------------------------------------------------------------------------------

class _WarningLines:
    """A ``warnings.showwarning`` hook: ``warning: <message>`` on stderr, each distinct message once.

    Repeats are counted and reported once at the end (:meth:`summary`), so a quirk met in 10,000 files is one line
    plus "repeated 9,999 more times", not a screenful. The library's source file and line are not shown (they
    mean nothing to a user) unless ``--debug`` is on.
    """

    def __init__(self) -> None:
        self.counts: Counter[str] = Counter()

    def show(self, message: Warning | str, category: type[Warning], filename: str, lineno: int,
             file: TextIO | None = None, line: str | None = None) -> None:
        text = " ".join(str(message).splitlines()) or category.__name__
        if not issubclass(category, InertiaWarning) and category is not UserWarning:
            text += f" ({category.__name__})"
        self.counts[text] += 1
        if self.counts[text] == 1:
            where = f" [{filename}:{lineno}]" if _debug_requested() else ""
            err_line(f"warning: {text}{where}")

    def summary(self) -> None:
        for text, n in self.counts.items():
            if n > 1:
                err_line(f"warning: {text} (repeated {n - 1:,} more times)")


@contextlib.contextmanager
def _clean_warnings() -> Iterator[_WarningLines]:
    lines = _WarningLines()
    with warnings.catch_warnings():
        # every occurrence of a data quirk reaches the hook, which counts them (Python's own registry would drop
        # repeats from one line of code silently); other categories keep Python's filters
        warnings.simplefilter("always", InertiaWarning)
        warnings.showwarning = lines.show
        yield lines


# --- the way out: one line per error ----------------------------------------------------------------------------

def _one_line(text: str) -> str:
    return " ".join(str(text).splitlines())


def _named_files(argv: Sequence[str]) -> list[str]:
    """The arguments of the command line that name existing files or folders (what an error is about)."""
    files = []
    for arg in argv:
        value = arg.split("=", 1)[1] if arg.startswith("--") and "=" in arg else arg
        if value and not value.startswith("-") and os.path.exists(value):
            files.append(value)
    return files


def _command_words(argv: Sequence[str]) -> str:
    words = ["inertia"]
    groups = {name for _, name, _ in GROUPS}
    for arg in argv:
        if arg.startswith("-"):
            continue
        words.append(arg)
        if arg not in groups:
            break
    return " ".join(words)


def _describe_os_error(exc: OSError) -> str:
    """``could not write '/x': no space left`` or ``Permission denied: '/x'``: what the OS said, and about what."""
    reason = exc.strerror or str(exc)
    names = [str(n) for n in (exc.filename, exc.filename2) if n is not None]
    return f"{reason}: {' -> '.join(repr(n) for n in names)}" if names else _one_line(reason)


def _bug_message(exc: BaseException, argv: Sequence[str]) -> str:
    files = _named_files(argv)
    about = f" on {', '.join(shlex.quote(f) for f in files)}" if files else ""
    hint = "" if _debug_requested() else "; run it again with --debug (or INERTIA_DEBUG=1) for the traceback"
    return (f"error: unexpected {type(exc).__name__}: {_one_line(str(exc))} while running "
            f"'{_command_words(argv)}'{about}. This is a bug in inertia: please report it with the command "
            f"line{' and the file' if files else ''}{hint}")


def _stdout_closed() -> bool:
    """Whether stdout is a pipe whose reader has gone (``| head``), as opposed to a socket of the library failing."""
    try:
        import select

        fd = sys.__stdout__.fileno() if sys.__stdout__ is not None else 1
        poller = select.poll()
        poller.register(fd, select.POLLOUT)
        return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poller.poll(0))
    except (AttributeError, OSError, ValueError):  # no poll (Windows) or no stdout: trust the exception
        return True


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that what is still buffered, and the flush at exit, cannot fail again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    with contextlib.suppress(AttributeError, OSError, ValueError):
        os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


def _broken_pipe(exc: BrokenPipeError) -> tuple[int, str | None, BaseException | None]:
    if _stdout_closed():  # the reader has all it wanted (``| head``): a success
        _silence_stdout()
        return 0, None, None
    return EXIT_ERROR, f"error: {_describe_os_error(exc)}", exc


def _run(argv: list[str]) -> tuple[int, str | None, BaseException | None]:
    """Run the app; return (exit code, the one line to print, the exception behind it)."""
    try:
        rv = app(args=argv, prog_name="inertia", standalone_mode=False)
    except _ClickException as exc:  # a usage error: the message and code typer gives it
        from typer import rich_utils

        rich_utils.rich_format_error(exc)  # type: ignore[arg-type]
        return int(getattr(exc, "exit_code", 2)), None, None
    except typer.Abort as exc:  # click before typer 0.2x: Ctrl-C; since: end of input at a prompt
        if isinstance(exc.__cause__, KeyboardInterrupt):
            return EXIT_INTERRUPTED, "interrupted", exc
        return EXIT_ERROR, "error: aborted (end of input)", exc
    except InertiaError as exc:
        return EXIT_ERROR, f"error: {exc}", exc
    except BrokenPipeError as exc:
        return _broken_pipe(exc)
    except KeyboardInterrupt as exc:
        return EXIT_INTERRUPTED, "interrupted", exc
    except OSError as exc:
        if exc.errno is None:  # no answer of the operating system: raised by code, so unexpected
            return EXIT_BUG, _bug_message(exc, argv), exc
        # the environment's answer (no space, no permission, a missing folder), not a defect
        return EXIT_ERROR, f"error: {_describe_os_error(exc)}", exc
    except SystemExit as exc:  # sys.exit(...) deep inside: keep its code, say its text
        if isinstance(exc.__context__, BrokenPipeError):  # typer's own answer to EPIPE is sys.exit(1)
            return _broken_pipe(exc.__context__)
        if exc.code is None or isinstance(exc.code, int):
            return exc.code or 0, None, None
        return EXIT_ERROR, f"error: {_one_line(str(exc.code))}", None
    except Exception as exc:
        return EXIT_BUG, _bug_message(exc, argv), exc
    code = rv if isinstance(rv, int) else 0
    # typer turns Ctrl-C inside a command into Exit(130) silently; say what happened
    return code, "interrupted" if code == EXIT_INTERRUPTED else None, None


def _take_debug(args: list[str]) -> tuple[list[str], bool]:
    """``--debug`` anywhere before ``--`` (one appends it to the failing command line), taken out of ``args``."""
    end = args.index("--") if "--" in args else len(args)
    kept = [a for a in args[:end] if a != "--debug"]
    return kept + args[end:], len(kept) < end


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point of ``inertia``: run the command line given (default ``sys.argv[1:]``) and exit.

    Exits 0 on success (also when stdout is closed early by ``| head``), :data:`EXIT_ERROR` with
    ``error: <message>`` for inertia's errors and for OS errors of the environment, :data:`EXIT_BUG` with one
    line naming the command and its files for anything unexpected, :data:`EXIT_INTERRUPTED` on Ctrl-C, click's
    code (2) for a usage error. ``--debug`` (anywhere on the line) or ``INERTIA_DEBUG=1`` adds the traceback.
    """
    args, _Session.debug = _take_debug(list(sys.argv[1:] if argv is None else argv))
    try:
        with _clean_warnings() as lines:
            code, message, exc = _run(args)
            lines.summary()
        if exc is not None and _debug_requested():
            traceback.print_exception(exc, file=sys.stderr)
        if message is not None:
            err_line(message)
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        code = 0
    except KeyboardInterrupt:
        err_line("interrupted")
        code = EXIT_INTERRUPTED
    raise SystemExit(code)

