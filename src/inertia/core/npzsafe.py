"""Safe, bounded reading of ``.npz`` archives (numpy's zip of ``.npy`` members), for any schema built on them.

The one low-level reader of the ``.npz`` files inertia writes (:mod:`inertia.core.npz` for streams,
:meth:`inertia.body.motion.Motion.load` for motions); it knows nothing of what the members mean. Guarantees:

- only regular files are opened (a FIFO or a device, which would block or never end, is refused first);
- the zip directory is checked before any member is opened: no member listed twice, no encryption, only the
  compression numpy writes (stored or deflated), and no member claiming more bytes than its compressed size can
  give (deflate packs at most ~1032:1, so a directory entry claiming more is a zip bomb or a lie);
- :meth:`NpzArchive.member` parses a member's ``.npy`` header only (size-bounded, never unpickled, plain dtypes of
  the kinds asked for), checks it against the size the zip directory gives the member, and counts the declared
  bytes against the archive's budget (``max_bytes``, never more than :func:`memory_limit`), all before any data
  is read;
- :meth:`NpzArchive.read` reads a member to its end, so that zipfile checks its CRC-32: a flipped byte is refused,
  never loaded as other data;
- every failure is a :class:`~inertia.core.errors.FileFormatError` naming the file and the field (the member, or
  the name the caller gives it), and numpy's hint about loading pickles "if you trust the file" never reaches a
  user.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import stat
import struct
import warnings
import zipfile
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
from numpy.lib import format as npy_format
from numpy.typing import NDArray

from inertia.core.errors import FileFormatError, ValidationError

__all__ = [
    "DEFLATE_MAX_RATIO",
    "MAX_JSON_BYTES",
    "NUMERIC_KINDS",
    "Member",
    "NpzArchive",
    "check_regular_file",
    "memory_limit",
    "open_npz",
    "parse_json",
]

DEFLATE_MAX_RATIO = 1100  # deflate's ceiling is ~1032:1
MAX_JSON_BYTES = 64 << 20  # a JSON header member (metadata included); far above any real one
NUMERIC_KINDS = "fiub"  # numpy dtype kinds: float, signed and unsigned int, bool
_MAX_NPY_HEADER = 65536  # numpy writes <= a few hundred bytes; numpy itself refuses > 10000 characters
_CHUNK = 1 << 20  # bytes read at a time into the array's buffer
_SLACK = 4096  # bytes a member may hold beyond ratio x compressed size (.npy header, tiny members)
_ALLOWED_COMPRESSION = (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED)  # what numpy.savez(_compressed) writes
_KIND_WORDS = {"f": "float", "i": "int", "u": "uint", "b": "bool", "U": "str"}

# what zipfile, zlib and struct raise for a damaged archive (zipfile uses NotImplementedError/RuntimeError for odd
# or "encrypted" members)
_ZIP_ERRORS = (OSError, EOFError, ValueError, KeyError, NotImplementedError, RuntimeError, OverflowError,
               SyntaxError, struct.error, zipfile.BadZipFile, zlib.error)


def memory_limit() -> int:
    """The most bytes a file may make inertia allocate: half the machine's physical memory (at least 64 MiB)."""
    try:
        phys = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):  # no sysconf (Windows) or the names are unknown
        phys = 8 << 30
    return max(int(phys) // 2, 64 << 20)


def _fail(path: Path | None, reason: str, field: str | None = None) -> NoReturn:
    raise FileFormatError(path, reason, field=field)


def check_regular_file(path: str | PathLike[str]) -> Path:
    """``path`` if it is a regular file; else a FileFormatError before it is opened.

    A missing path, a folder, a FIFO or a device (which would block or never end) is refused.
    """
    p = Path(path)
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        _fail(p, "no such file (cannot read it)")
    except OSError as exc:
        _fail(p, f"cannot read the file: {exc.strerror or exc}")
    if stat.S_ISDIR(mode):
        _fail(p, "cannot read the file: it is a directory")
    if not stat.S_ISREG(mode):
        _fail(p, "not a regular file (a FIFO, device or socket): refused, it could block or never end")
    return p


def parse_json(path: str | PathLike[str] | None, raw: bytes | str, *, field: str, what: str = "the header") -> Any:
    """``raw`` (UTF-8 bytes or text) parsed as JSON; a FileFormatError naming ``field`` when it is not JSON."""
    try:
        return json.loads(raw.decode("utf-8") if isinstance(raw, bytes) else raw)
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        _fail(None if path is None else Path(path), f"{what} is not valid UTF-8 JSON ({exc})", field)


def _allowed(kinds: str) -> str:
    if set(NUMERIC_KINDS) <= set(kinds):
        strings = " or strings" if "U" in kinds else ""
        return f"only plain numeric arrays (float, int, uint, bool){strings} are read"
    return f"only {' or '.join(_KIND_WORDS.get(k, k) for k in kinds)} arrays are read here"


@dataclass(frozen=True)
class Member:
    """A member's validated ``.npy`` header.

    Attributes
    ----------
    name : the member's name without ``.npy``.
    field : what errors about it name (the member's name unless the caller gave another, e.g. a channel).
    info : its zip directory entry.
    shape, dtype, fortran : the array it declares.
    offset : bytes of ``.npy`` header before the data.
    """

    name: str
    field: str
    info: zipfile.ZipInfo
    shape: tuple[int, ...]
    dtype: np.dtype[Any]
    fortran: bool
    offset: int

    @property
    def nbytes(self) -> int:
        """Size of the declared data in bytes (a Python int: no overflow)."""
        return math.prod(self.shape) * self.dtype.itemsize


class NpzArchive:
    """An open ``.npz`` (from :func:`open_npz`): :meth:`member` reads a member's header, :meth:`read` its data.

    ``entries`` are the zip's member names as stored (``"time.npy"``), ``names`` those of the ``.npy`` members
    without the suffix (``"time"``); ``name in archive`` asks for the latter.
    """

    def __init__(self, path: Path, zf: zipfile.ZipFile, *, max_bytes: int, limit: str) -> None:
        self.path = path
        self._zf = zf
        self._max_bytes = max_bytes
        self._limit = limit
        self._declared: dict[str, int] = {}
        infos: dict[str, zipfile.ZipInfo] = {}
        for info in zf.infolist():
            if info.filename in infos:
                _fail(path, "the archive lists this member twice", info.filename)
            infos[info.filename] = info
        self._infos = infos

    @property
    def entries(self) -> tuple[str, ...]:
        """Every member name as the zip directory lists it."""
        return tuple(self._infos)

    @property
    def names(self) -> tuple[str, ...]:
        """The ``.npy`` members' names without ``.npy``."""
        return tuple(n[:-4] for n in self._infos if n.endswith(".npy"))

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and f"{name}.npy" in self._infos

    @contextlib.contextmanager
    def _damage(self, field: str | None, what: str) -> Iterator[None]:
        """Turn what zipfile/zlib raise for a damaged member into a FileFormatError naming the member."""
        try:
            yield
        except FileFormatError:
            raise
        except MemoryError:
            _fail(self.path, f"not enough memory to read {what}", field)
        except _ZIP_ERRORS as exc:
            _fail(self.path, f"{what} is damaged ({type(exc).__name__}: {exc})", field)

    def member(self, name: str, *, field: str | None = None, kinds: str = NUMERIC_KINDS) -> Member:
        """Member ``name``'s ``.npy`` header, checked against the zip directory and the budget; reads no data.

        Parameters
        ----------
        name : the member without ``.npy``.
        field : what errors name (default ``name``).
        kinds : the numpy dtype kinds accepted (default numeric: ``"fiub"``); object, structured, sub-array and
            void dtypes are always refused.

        Raises
        ------
        FileFormatError
            The member is missing, encrypted, compressed otherwise than numpy does, claims more than its
            compressed size can hold, has a malformed or over-long ``.npy`` header, a dtype not of ``kinds``, a
            zip size other than its header declares, or takes the archive past its ``max_bytes``.
        """
        field = name if field is None else field
        info = self._infos.get(f"{name}.npy")
        if info is None:
            _fail(self.path, f"member {name}.npy is missing (members: {', '.join(self._infos) or 'none'})", field)
        what = f"member {info.filename}"
        self._check_entry(info, field, what)
        shape, fortran, dtype, offset = self._npy_header(info, field, what)
        if dtype.hasobject:
            _fail(self.path, f"{what} holds Python objects (dtype {dtype}), which inertia never loads: "
                             f"{_allowed(kinds)}", field)
        if dtype.fields is not None or dtype.subdtype is not None or dtype.kind not in kinds:
            _fail(self.path, f"{what} holds dtype {dtype}: {_allowed(kinds)}", field)
        if not all(isinstance(d, int) and not isinstance(d, bool) and d >= 0 for d in shape):
            _fail(self.path, f"{what} declares shape {shape}", field)
        m = Member(name, field, info, tuple(shape), dtype, bool(fortran), offset)
        if info.file_size != m.offset + m.nbytes:
            _fail(self.path, f"the zip directory gives {what} {info.file_size} bytes, its .npy header declares "
                             f"{m.offset + m.nbytes} (shape {m.shape}, {dtype})", field)
        self._declared[name] = m.nbytes
        total = sum(self._declared.values())
        if total > self._max_bytes:
            _fail(self.path, f"the members read up to {info.filename} declare {total} bytes, more than "
                             f"{self._limit}: refused before reading", field)
        return m

    def _check_entry(self, info: zipfile.ZipInfo, field: str, what: str) -> None:
        if info.flag_bits & 0x1:
            _fail(self.path, f"{what} is encrypted", field)
        if info.compress_type not in _ALLOWED_COMPRESSION:
            _fail(self.path, f"{what} uses zip compression method {info.compress_type} (expected stored or "
                             "deflated)", field)
        ratio = DEFLATE_MAX_RATIO if info.compress_type == zipfile.ZIP_DEFLATED else 1
        if info.file_size > info.compress_size * ratio + _SLACK:
            _fail(self.path, f"{what} claims {info.file_size} bytes from {info.compress_size} compressed bytes, "
                             "more than its compression can give (damaged or crafted file)", field)

    def _npy_header(self, info: zipfile.ZipInfo, field: str,
                    what: str) -> tuple[tuple[Any, ...], bool, np.dtype[Any], int]:
        """Shape, Fortran order, dtype and header length of a member's ``.npy`` header (bounded, no pickle)."""
        with self._damage(field, what), self._zf.open(info) as fh:
            magic = fh.read(8)
            if len(magic) < 8 or magic[:6] != npy_format.MAGIC_PREFIX:
                _fail(self.path, f"{what} is not a .npy array (no NUMPY magic)", field)
            version = (magic[6], magic[7])
            if version not in ((1, 0), (2, 0)):
                _fail(self.path, f"{what}'s .npy version {version} is not 1.0 or 2.0", field)
            size_fmt = "<H" if version == (1, 0) else "<I"
            raw_len = fh.read(struct.calcsize(size_fmt))
            if len(raw_len) != struct.calcsize(size_fmt):
                _fail(self.path, f"{what}'s .npy header is truncated", field)
            (hlen,) = struct.unpack(size_fmt, raw_len)
            if hlen > _MAX_NPY_HEADER:
                _fail(self.path, f"{what}'s .npy header declares {hlen} bytes (at most {_MAX_NPY_HEADER})", field)
            text = fh.read(hlen)
        if len(text) != hlen:
            _fail(self.path, f"{what}'s .npy header is truncated", field)
        prefix = magic + raw_len + text
        buf = io.BytesIO(prefix)
        try:
            npy_format.read_magic(buf)
            with warnings.catch_warnings():  # numpy warns about headers written by Python 2; the checks decide
                warnings.simplefilter("ignore")
                reader = npy_format.read_array_header_1_0 if version == (1, 0) else npy_format.read_array_header_2_0
                shape, fortran, dtype = reader(buf, max_header_size=_MAX_NPY_HEADER)
        except (ValueError, TypeError, SyntaxError, UnicodeDecodeError, MemoryError, RecursionError):
            # numpy's own message suggests allow_pickle: never shown
            _fail(self.path, f"{what}'s .npy header is malformed (expected shape, fortran_order and a plain descr)",
                  field)
        return shape, fortran, dtype, len(prefix)

    def read(self, m: Member) -> NDArray[Any]:
        """The (writable) array of member ``m`` (from :meth:`member`), read to its end so that its CRC-32 is checked."""
        what = f"member {m.info.filename}"
        with self._damage(m.field, what), self._zf.open(m.info) as fh:
            head = fh.read(m.offset)
            data = bytearray(m.nbytes)
            view, got = memoryview(data), 0
            while got < m.nbytes:  # in chunks: zipfile's readinto goes through a bytes object of the size asked
                n = fh.readinto(view[got : got + _CHUNK])
                if not n:
                    break
                got += n
            rest = fh.read(1)
        if len(head) != m.offset or got != m.nbytes:
            _fail(self.path, f"{what} is truncated ({len(head) + got} of {m.offset + m.nbytes} bytes)", m.field)
        if rest:
            _fail(self.path, f"{what} has bytes after its array", m.field)
        arr = np.frombuffer(data, dtype=m.dtype)
        return arr.reshape(m.shape, order="F" if m.fortran else "C")

    def read_json(self, name: str, *, field: str | None = None, max_bytes: int = MAX_JSON_BYTES) -> Any:
        """The JSON value stored in member ``name``: 1-D ``uint8`` UTF-8 bytes, or a 0-d numpy string.

        At most ``max_bytes`` of JSON are read. Raises FileFormatError naming ``field`` (default ``name``) for
        another dtype or shape, a larger member, or text that is not UTF-8 JSON.
        """
        field = name if field is None else field
        m = self.member(name, field=field, kinds=NUMERIC_KINDS + "U")  # the shape check below says what is wrong
        what = f"member {m.info.filename}"
        if not ((m.dtype == np.dtype(np.uint8) and len(m.shape) == 1) or (m.dtype.kind == "U" and m.shape == ())):
            _fail(self.path, f"{what} must be 1-D uint8 bytes or a string holding JSON, found {m.dtype} of shape "
                             f"{m.shape}", field)
        if m.nbytes > max_bytes:
            _fail(self.path, f"{what} declares {m.nbytes} bytes of JSON (at most {max_bytes})", field)
        arr = self.read(m)
        raw = arr.tobytes() if m.dtype.kind == "u" else str(arr[()])
        return parse_json(self.path, raw, field=field, what=what)


@contextlib.contextmanager
def open_npz(path: str | PathLike[str], *, what: str = "an npz archive",
             max_bytes: int | None = None) -> Iterator[NpzArchive]:
    """Open ``path`` as a zip of ``.npy`` members for bounded, header-first reading.

    Parameters
    ----------
    path : the file (a regular file; a FIFO or device is refused before it is opened).
    what : what the file should be, for the message when it is not a zip (``"an inertia motion file"``).
    max_bytes : the most bytes of array data the members read may declare in total; never more than
        :func:`memory_limit` (the default).

    Raises
    ------
    FileFormatError
        Naming the file when it is missing, not a regular file, not a readable zip, or lists a member twice.
    ValidationError
        ``max_bytes`` is not a whole number >= 0.
    """
    if max_bytes is not None and (isinstance(max_bytes, bool) or not isinstance(max_bytes, int) or max_bytes < 0):
        raise ValidationError(f"max_bytes must be a whole number of bytes >= 0, got {max_bytes!r}")
    p = check_regular_file(path)
    machine = memory_limit()
    if max_bytes is not None and max_bytes <= machine:
        budget, limit = max_bytes, f"max_bytes={max_bytes} (pass a larger max_bytes to read this file)"
    else:
        budget, limit = machine, f"this machine's limit of {machine} bytes (half its memory)"
    try:
        zf = zipfile.ZipFile(p)
    except FileNotFoundError:
        _fail(p, "no such file (cannot read it)")
    except MemoryError:
        _fail(p, f"not {what}: its zip directory does not fit in memory")
    except _ZIP_ERRORS as exc:
        _fail(p, f"not {what}: not a readable .npz (zip) archive ({type(exc).__name__}: {exc})")
    with zf:
        yield NpzArchive(p, zf, max_bytes=budget, limit=limit)
