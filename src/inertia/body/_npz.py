"""Bounded, header-first reading of ``.npz`` archives (numpy's zip of ``.npy`` members).

Private helper of :mod:`inertia.body.motion` (``Motion.load``); to be unified with the stream reader of
:mod:`inertia.core.stream`. What it guarantees:

- every member's ``.npy`` header (shape, dtype) is read and checked *before* any data, and a member's declared
  shape must agree with the size the zip directory gives it, which in turn must be possible for its compressed size
  (deflate packs at most ~1032:1), so neither header can ask for memory the file does not hold;
- object (pickled) arrays are refused, and numpy's hint about loading them unsafely never reaches a user;
- everything that goes wrong (not a zip, truncated, bad CRC, a bad ``.npy`` header, ...) is a
  :class:`~inertia.core.errors.FileFormatError` naming the file and the member (``field``).
"""

from __future__ import annotations

import contextlib
import math
import zipfile
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import FileFormatError

__all__ = ["MemberInfo", "NpzReader", "open_npz"]

_DEFLATE_MAX_RATIO = 1100  # deflate's ceiling is ~1032:1; a directory entry claiming more is a lie
_MAX_NPY_HEADER = 1 << 16
_READ_ERRORS = (OSError, ValueError, EOFError, KeyError, NotImplementedError, RuntimeError, zipfile.BadZipFile,
                zlib.error, SyntaxError)  # zipfile raises NotImplementedError/RuntimeError for odd or encrypted members


@dataclass(frozen=True)
class MemberInfo:
    """One member's ``.npy`` header: ``shape``, ``dtype`` and the data size ``nbytes`` (bytes)."""

    name: str
    shape: tuple[int, ...]
    dtype: np.dtype[Any]
    nbytes: int


def _reason(exc: BaseException) -> str:
    text = str(exc)
    if "pickle" in text.lower():
        return "it holds Python objects, which inertia never loads"
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


class NpzReader:
    """An open ``.npz``: :meth:`info` reads a member's header only, :meth:`array` its data (after :meth:`info`)."""

    def __init__(self, path: Path, zf: zipfile.ZipFile) -> None:
        self.path = path
        self._zf = zf
        self._members = {zi.filename[:-4]: zi for zi in zf.infolist() if zi.filename.endswith(".npy")}

    @property
    def names(self) -> tuple[str, ...]:
        """Member names without ``.npy``."""
        return tuple(self._members)

    def __contains__(self, name: object) -> bool:
        return name in self._members

    def _error(self, name: str, reason: str) -> FileFormatError:
        return FileFormatError(self.path, reason, field=name)

    def _member(self, name: str) -> zipfile.ZipInfo:
        zi = self._members.get(name)
        if zi is None:
            raise self._error(name, f"member {name!r} is missing (members: {', '.join(self.names) or 'none'})")
        return zi

    def _open(self, name: str) -> IO[bytes]:
        zi = self._member(name)
        try:
            return self._zf.open(zi)
        except _READ_ERRORS as exc:
            raise self._error(name, f"member {name!r} cannot be opened: {_reason(exc)}") from None

    def info(self, name: str) -> MemberInfo:
        """The member's shape, dtype and size, checked against the zip directory; reads no data."""
        zi = self._member(name)
        fh = self._open(name)
        try:
            with fh:
                version = np.lib.format.read_magic(fh)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(fh, max_header_size=_MAX_NPY_HEADER)
                elif version == (2, 0):
                    shape, _, dtype = np.lib.format.read_array_header_2_0(fh, max_header_size=_MAX_NPY_HEADER)
                else:
                    raise self._error(name, f"member {name!r}: unsupported .npy version {version}")
                header_len = fh.tell()
        except FileFormatError:
            raise
        except _READ_ERRORS as exc:
            raise self._error(name, f"member {name!r} has no valid .npy header: {_reason(exc)}") from None
        if dtype.hasobject:
            raise self._error(name, f"member {name!r} holds Python objects (dtype {dtype}), which inertia never "
                                    "loads")
        nbytes = math.prod(shape) * dtype.itemsize
        if zi.file_size != header_len + nbytes:
            raise self._error(name, f"member {name!r} declares shape {tuple(shape)} of {dtype} ({nbytes} bytes) but "
                                    f"the archive gives it {zi.file_size - header_len} data bytes (damaged file)")
        limit = zi.compress_size * (_DEFLATE_MAX_RATIO if zi.compress_type == zipfile.ZIP_DEFLATED else 1) + 4096
        if zi.file_size > limit:
            raise self._error(name, f"member {name!r} claims {zi.file_size} bytes from {zi.compress_size} "
                                    "compressed bytes, more than its compression can give (damaged or crafted file)")
        return MemberInfo(name, tuple(int(x) for x in shape), dtype, nbytes)

    def array(self, info: MemberInfo) -> NDArray[Any]:
        """Read the member described by ``info`` (from :meth:`info`); the CRC is checked."""
        name = info.name
        fh = self._open(name)
        try:
            with fh:
                arr = np.lib.format.read_array(fh, allow_pickle=False, max_header_size=_MAX_NPY_HEADER)
                if fh.read(1):  # reaching the end also makes zipfile check the CRC
                    raise self._error(name, f"member {name!r} has bytes after its data (damaged file)")
        except FileFormatError:
            raise
        except _READ_ERRORS as exc:
            raise self._error(name, f"member {name!r} cannot be read: {_reason(exc)}") from None
        if arr.shape != info.shape or arr.dtype != info.dtype:  # pragma: no cover - same header read twice
            raise self._error(name, f"member {name!r} changed while it was read")
        return arr


@contextlib.contextmanager
def open_npz(path: str | PathLike[str], *, what: str = "npz archive") -> Iterator[NpzReader]:
    """Open ``path`` as a zip of ``.npy`` members; :class:`FileFormatError` naming the file when it is not one."""
    p = Path(path)
    try:
        zf = zipfile.ZipFile(p)
    except FileNotFoundError:
        raise FileFormatError(p, "no such file (cannot read it)") from None
    except IsADirectoryError:
        raise FileFormatError(p, "cannot read the file: it is a directory") from None
    except _READ_ERRORS as exc:
        raise FileFormatError(p, f"not an {what} (a zip of .npy arrays): {_reason(exc)}") from None
    with zf:
        yield NpzReader(p, zf)
