"""Atomic, concurrent-safe file writes: every writer of inertia goes through here.

A write goes to a unique temporary file in the destination's own folder (so the final :func:`os.replace` is a
rename on one file system, atomic on POSIX and Windows), is flushed and fsynced, then replaces the destination in
one step. Two processes writing the same path at once each write their own temporary file; the last rename wins and
the destination is always one complete file, never a mixture or a truncated one. On every error path (an exception
in the caller's code, ``ENOSPC``, ``KeyboardInterrupt``) the temporary file is removed, so nothing is left to fill
the disk for the next write.

:func:`check_writable` checks an output location *before* a long computation, so a wrong ``--out`` fails at once.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from collections.abc import Iterator
from os import PathLike
from pathlib import Path
from typing import IO, Any

from inertia.core.errors import ValidationError

__all__ = ["atomic_path", "atomic_write", "check_writable", "write_bytes", "write_text"]

_TEMP_SUFFIX = ".tmp"


def check_writable(path: str | PathLike[str], *, what: str = "output") -> Path:
    """Check that ``path`` can be written (its folder exists, is a folder, is writable; ``path`` is not a folder).

    Raises :class:`~inertia.core.errors.ValidationError` naming the path and what to change. Call it before the
    work whose result is to be written.
    """
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise ValidationError(f"{what} {str(p)!r} is a folder: give a file name")
    if not parent.exists():
        raise ValidationError(f"{what} {str(p)!r}: the folder {str(parent)!r} does not exist (create it first)")
    if not parent.is_dir():
        raise ValidationError(f"{what} {str(p)!r}: {str(parent)!r} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValidationError(f"{what} {str(p)!r}: the folder {str(parent)!r} is not writable")
    if p.exists() and not os.access(p, os.W_OK):
        raise ValidationError(f"{what} {str(p)!r} exists and is not writable")
    return p


def _temp_in(dest: Path) -> tuple[int, Path]:
    try:
        fd, name = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=_TEMP_SUFFIX, dir=dest.parent)
    except OSError as exc:
        raise _wrap_os_error(exc, dest) from exc
    return fd, Path(name)


def _commit(tmp: Path, dest: Path) -> None:
    # keep the permissions an ordinary open() would have given (mkstemp makes 0600)
    umask = os.umask(0)
    os.umask(umask)
    with contextlib.suppress(OSError):
        os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, dest)


def _wrap_os_error(exc: OSError, dest: Path) -> OSError:
    """An OSError whose message names the destination (ENOSPC, EACCES ... say which file could not be written)."""
    reason = "no space left on the device" if exc.errno == errno.ENOSPC else (exc.strerror or str(exc))
    message = f"could not write {str(dest)!r}: {reason}"
    try:
        return type(exc)(exc.errno, message)
    except TypeError:  # an OSError subclass with another signature
        return OSError(exc.errno, message)


@contextlib.contextmanager
def _replacing(tmp: Path, dest: Path) -> Iterator[None]:
    """Replace ``dest`` by ``tmp`` when the block ends cleanly; remove ``tmp`` on any error (OSError re-raised
    naming ``dest``)."""
    try:
        yield
        _commit(tmp, dest)
    except OSError as exc:
        _unlink_quietly(tmp)
        raise _wrap_os_error(exc, dest) from exc
    except BaseException:
        _unlink_quietly(tmp)
        raise


@contextlib.contextmanager
def atomic_write(path: str | PathLike[str], mode: str = "wb", *, encoding: str | None = None,
                 newline: str | None = None) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` for writing; on a clean exit it replaces ``path`` atomically.

    ``mode`` is ``"wb"`` (default) or ``"w"`` (text; ``encoding`` defaults to UTF-8). On any exception the
    temporary file is removed and ``path`` is left as it was; an ``OSError`` is re-raised naming ``path``.
    """
    if mode not in ("wb", "w"):
        raise ValidationError(f"atomic_write mode must be 'wb' or 'w', not {mode!r}")
    dest = Path(path)
    fd, tmp = _temp_in(dest)
    with _replacing(tmp, dest):
        if mode == "w":
            fh: IO[Any] = os.fdopen(fd, "w", encoding=encoding or "utf-8", newline=newline)
        else:
            fh = os.fdopen(fd, "wb")
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())


@contextlib.contextmanager
def atomic_path(path: str | PathLike[str]) -> Iterator[Path]:
    """A temporary *path* beside ``path`` for libraries that insist on a file name; replaced into ``path`` on exit.

    The temporary name ends in ``.tmp``: pass the format explicitly to a library that infers it from the suffix
    (``fig.savefig(tmp, format="png")``). Removed on every error path.
    """
    dest = Path(path)
    fd, tmp = _temp_in(dest)
    os.close(fd)
    with _replacing(tmp, dest):
        yield tmp


def write_text(path: str | PathLike[str], text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    with atomic_write(path, "w", encoding=encoding) as fh:
        fh.write(text)
    return Path(path)


def write_bytes(path: str | PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_write(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def _unlink_quietly(p: Path) -> None:
    with contextlib.suppress(OSError):
        p.unlink()
