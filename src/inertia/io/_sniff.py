"""Shared first steps of every reader: a cheap look at a file's first bytes, and reading a whole file guarded.

- :func:`head_bytes` is for ``can_read``: the first bytes of a regular file, or None; it never raises.
- :func:`read_bytes` is for ``read_*``: the whole file, or a :class:`~inertia.core.errors.FileFormatError` naming
  the file and saying why it cannot be read (missing, not a regular file, no permission, ...).
- :func:`require_regular_file` refuses a FIFO, a device, a socket or a directory before a library opens the path.

FIFOs and devices (``/dev/urandom``, or a symbolic link to it named ``x.bvh``) are never read: opening one could
block or never end.
- :func:`resolve_path` is ``Path.resolve()`` with the directory part memoised (for readers that take dataset
  facts from the real path of many files in few directories).

Text readers decode on top of these (:func:`inertia.io._text.sniff_text`, :func:`inertia.io._text.read_text`).
"""

from __future__ import annotations

import os
import stat
from os import PathLike
from pathlib import Path

from inertia.core.errors import FileFormatError

__all__ = ["head_bytes", "read_bytes", "require_regular_file", "resolve_path"]


_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def _kind(mode: int) -> str:
    return next((what for test, what in _KINDS if test(mode)), "not a regular file")


def _not_regular(p: Path, mode: int) -> FileFormatError:
    link = " (a symbolic link to it)" if p.is_symlink() else ""
    return FileFormatError(p, f"not a regular file: it is {_kind(mode)}{link}; expected a data file")


def require_regular_file(path: str | PathLike[str]) -> Path:
    """``path`` as a Path when it names an existing regular file (a symbolic link to one is fine).

    Raises :class:`FileFormatError` at once, without opening it, for a missing file ("no such file") and for a
    FIFO, a device (``/dev/urandom``), a socket or a directory ("not a regular file"): reading those could block
    or never end.
    """
    p = path if isinstance(path, Path) else Path(path)
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        raise FileFormatError(p, "no such file (cannot read it)") from None
    except OSError as exc:
        raise FileFormatError(p, f"cannot read the file: {exc.strerror or exc}") from None
    if not stat.S_ISREG(mode):
        raise _not_regular(p, mode)
    return p


def _open_regular(p: Path) -> int:
    """A file descriptor of ``p`` opened for reading without blocking; FileFormatError unless a regular file.

    ``O_NONBLOCK`` makes opening a FIFO return at once (it would wait for a writer); the kind is then checked on
    the open descriptor, so a file swapped for a FIFO or device between a check and the open is still refused.
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(p, flags)
    except FileNotFoundError:
        raise FileFormatError(p, "no such file (cannot read it)") from None
    except IsADirectoryError:
        raise FileFormatError(p, "not a regular file: it is a directory; expected a data file") from None
    except OSError as exc:
        raise FileFormatError(p, f"cannot read the file: {exc.strerror or exc}") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise _not_regular(p, mode)
    return fd


def head_bytes(path: str | PathLike[str], n: int) -> bytes | None:
    """The first ``n`` bytes of ``path`` (fewer if the file is shorter), or None when ``path`` is not a readable
    regular file (FIFOs and devices are never read). Never raises: for the readers' ``can_read``."""
    try:
        fd = _open_regular(Path(path))
        with os.fdopen(fd, "rb") as fh:
            return fh.read(n)
    except Exception:  # a sniff never raises
        return None


def read_bytes(path: str | PathLike[str]) -> bytes:
    """The whole content of ``path``, a regular file (read up to its size, so it never blocks or grows).

    Raises :class:`FileFormatError` (naming the file) when it does not exist ("no such file"), is not a regular
    file (a directory, FIFO, device or socket: "not a regular file") or cannot be read.
    """
    p = path if isinstance(path, Path) else Path(path)
    fd = _open_regular(p)
    try:
        with os.fdopen(fd, "rb") as fh:
            return fh.read()
    except OSError as exc:
        raise FileFormatError(p, f"cannot read the file: {exc.strerror or exc}") from None


_RESOLVED_DIRS: dict[tuple[str, str], Path] = {}
_MAX_RESOLVED_DIRS = 4096


def resolve_path(path: str | PathLike[str]) -> Path:
    """``Path(path).resolve()``, resolving each directory once per process.

    The file itself is checked on every call (one ``lstat``): a symlinked file is resolved in full. Only the real
    path of its directory is memoised (keyed by the directory as given and, for a relative path, the working
    directory), so a directory symlink re-pointed while the process runs is not seen. Never raises for a
    missing file (like ``resolve()``).
    """
    p = path if isinstance(path, Path) else Path(path)
    name = p.name
    if name in ("", ".", ".."):
        return p.resolve()
    try:
        if p.is_symlink():
            return p.resolve()
        key = ("" if p.is_absolute() else os.getcwd(), str(p.parent))
    except OSError:
        return p.resolve()
    d = _RESOLVED_DIRS.get(key)
    if d is None:
        d = p.parent.resolve()
        if len(_RESOLVED_DIRS) >= _MAX_RESOLVED_DIRS:
            _RESOLVED_DIRS.clear()
        _RESOLVED_DIRS[key] = d
    return d / name
