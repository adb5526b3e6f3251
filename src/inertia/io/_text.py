"""Shared helpers of the text readers (DSADS, HAPT, OPPORTUNITY, UJIIndoorLoc, Movella DOT, generic tables).

Design: every numeric block is parsed by a **fast path** (``numpy.loadtxt``'s C parser on the whole block); only
when that fails (or gives the wrong shape) does a **slow path** walk the lines one by one to find the first bad
line and raise a :class:`~inertia.core.errors.FileFormatError` naming the file, the 1-based line, the field and
what was expected. Both paths accept the same tokens: decimal numbers (``1``, ``-2.5``, ``.5``, ``3e-4``) and
``NaN`` (any case); ``inf`` is refused (a missing sample is NaN, never infinite).
"""

from __future__ import annotations

import io
import re
from collections.abc import Sequence
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import FileFormatError
from inertia.io._sniff import head_bytes, read_bytes

__all__ = [
    "check_increasing",
    "header_fields",
    "parse_numeric",
    "read_text",
    "require_integral",
    "sniff_text",
    "split_header",
]

_NUMBER_RE = re.compile(r"^[+-]?(?:\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?|nan)$", re.IGNORECASE)
_BLANK_INSIDE_RE = re.compile(r"\n[ \t\r]*\n")
_MAX_INT = 2.0**53


def read_text(path: str | PathLike[str], *, encoding: str = "utf-8") -> str:
    """The whole file decoded as text (a leading BOM dropped).

    Raises :class:`FileFormatError` for a missing/unreadable file, an empty file, or bytes that are not
    ``encoding`` (naming the 1-based line of the first bad byte).
    """
    p = path if isinstance(path, Path) else Path(path)
    raw = read_bytes(p)
    if not raw.strip():
        raise FileFormatError(p, "the file is empty (expected a header and/or data rows)")
    try:
        text = raw.decode(encoding)
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise FileFormatError(
            p, f"byte 0x{raw[exc.start]:02x} at offset {exc.start} is not valid {encoding} text", line=line
        ) from None
    return text.removeprefix("\ufeff")


def sniff_text(path: str | PathLike[str], n_bytes: int = 4096) -> str | None:
    """The first ``n_bytes`` of a file as text (undecodable bytes replaced), or None if it cannot be read.

    Never raises: for the readers' ``can_read``.
    """
    head = head_bytes(path, n_bytes)
    if head is None:
        return None
    return head.decode("utf-8", errors="replace").removeprefix("\ufeff")


def split_header(text: str, n_lines: int) -> tuple[list[str], str]:
    """Split ``text`` into its first ``n_lines`` lines (without line ends) and the rest (the data block)."""
    lines: list[str] = []
    pos = 0
    for _ in range(n_lines):
        nl = text.find("\n", pos)
        if nl < 0:
            lines.append(text[pos:].rstrip("\r"))
            pos = len(text)
            break
        lines.append(text[pos:nl].rstrip("\r"))
        pos = nl + 1
    return lines, text[pos:]


def header_fields(line: str, delimiter: str | None) -> list[str]:
    """The field names of a header line (split on ``delimiter``, or whitespace for None; stripped)."""
    parts = line.split(delimiter) if delimiter is not None else line.split()
    return [p.strip() for p in parts]


def _describe_delim(delimiter: str | None) -> str:
    return {None: "whitespace", ",": "comma", ";": "semicolon", "\t": "tab"}.get(delimiter, repr(delimiter))


def _field_name(names: Sequence[str] | None, j: int) -> str:
    if names is not None and j < len(names):
        return names[j]
    return f"column {j + 1}"


def _slow_scan(
    path: Path,
    body: str,
    *,
    delimiter: str | None,
    n_columns: int | None,
    names: Sequence[str] | None,
    first_line: int,
    usecols: Sequence[int] | None = None,
    empty_as_nan: bool = False,
    start_row: int = 0,
) -> None:
    """Walk ``body`` line by line and raise FileFormatError at the first malformed line (if any)."""
    lines = body.split("\n")
    if lines and lines[-1].strip() == "":
        lines.pop()  # the final newline
    while lines and lines[-1].strip() == "":
        lines.pop()  # trailing empty lines
    expected = n_columns
    ends_with_newline = body.rstrip(" \t").endswith("\n")
    check = None if usecols is None else set(usecols)
    match = _NUMBER_RE.match
    # loadtxt names the first bad row: start just before it (rows before it have the first row's field count
    # and parse, so only the first row is checked for the expected count)
    start = max(1, min(start_row, len(lines)) - 2)
    for i in (0, *range(start, len(lines))):
        raw = lines[i]
        lineno = first_line + i
        line = raw.rstrip("\r")
        if not line.strip():
            raise FileFormatError(path, f"empty line inside the data (expected {expected or 'the'} "
                                  f"{_describe_delim(delimiter)}-separated values)", line=lineno)
        tokens = line.split(delimiter) if delimiter is not None else line.split()
        if expected is None:
            expected = len(tokens)
        if len(tokens) != expected:
            hint = ""
            if i == len(lines) - 1 and not ends_with_newline:
                hint = " (the file ends inside this line: truncated?)"
            raise FileFormatError(
                path,
                f"found {len(tokens)} {_describe_delim(delimiter)}-separated values, expected {expected}{hint}",
                line=lineno,
            )
        if check is None and all(match(t.strip()) for t in tokens):
            continue
        for j, tok in enumerate(tokens):
            if check is not None and j not in check:
                continue
            t = tok.strip()
            if empty_as_nan and not t:
                continue
            if not _NUMBER_RE.match(t):
                what = "an empty field" if not t else repr(t[:40])
                raise FileFormatError(path, f"expected a number (or NaN), found {what}", line=lineno,
                                      field=_field_name(names, j))


def _field_counts(body: str, delimiter: str) -> NDArray[np.int64]:
    """Number of ``delimiter``-separated fields on each non-empty line of ``body`` (vectorised)."""
    buf = np.frombuffer(body.rstrip().encode("utf-8"), dtype=np.uint8)
    nl = np.flatnonzero(buf == ord("\n"))
    delim = np.flatnonzero(buf == ord(delimiter))
    n_lines = nl.size + 1
    return np.bincount(np.searchsorted(nl, delim), minlength=n_lines) + 1


_EMPTY_FIELD_CACHE: dict[str, re.Pattern[str]] = {}


def _fill_empty(body: str, delimiter: str) -> str:
    """Write ``nan`` into empty (or blank) fields of a ``delimiter``-separated block."""
    rx = _EMPTY_FIELD_CACHE.get(delimiter)
    if rx is None:
        d = re.escape(delimiter)
        rx = re.compile(rf"(?:(?<={d})|(?<=^))[ \t]*(?={d}|\r?$)", re.MULTILINE)
        _EMPTY_FIELD_CACHE[delimiter] = rx
    return rx.sub("nan", body)


def _check_blank(p: Path, body: str, stripped: str, scan: dict) -> None:
    """Raise FileFormatError at the first empty (or blank) line inside ``stripped`` (a block without its end)."""
    blank = _BLANK_INSIDE_RE.search("\n" + stripped)
    if blank is not None:
        _slow_scan(p, body, **scan, start_row=stripped[: blank.start()].count("\n"))
        raise FileFormatError(p, "empty line inside the data", line=scan["first_line"])


def parse_numeric(
    path: str | PathLike[str],
    body: str,
    *,
    delimiter: str | None,
    n_columns: int | None = None,
    names: Sequence[str] | None = None,
    first_line: int = 1,
    allow_nan: bool = True,
    usecols: Sequence[int] | None = None,
    empty_as_nan: bool = False,
) -> NDArray[np.float64]:
    """Parse a block of numeric text rows into a float64 array ``(n_rows, n_columns)``.

    ``delimiter`` is the field separator (None: any whitespace); ``n_columns`` the expected number of fields
    per row (None: that of the first row); ``names`` field names for error messages; ``first_line`` the 1-based
    line number of the block's first line in the file. Empty lines at the end are ignored; an empty line inside
    the block, a wrong field count, a non-numeric or infinite field raise :class:`FileFormatError` with the line.
    NaN fields stay NaN (or are refused with ``allow_nan=False``).

    ``usecols`` (needs a one-character ``delimiter`` and ``n_columns``): only these columns must be numeric and
    are returned (other columns may hold text; every line must still have ``n_columns`` fields).
    ``empty_as_nan``: an empty field reads as NaN (one-character ``delimiter`` only).
    """
    p = path if isinstance(path, Path) else Path(path)
    stripped = body.rstrip()
    if not stripped:
        raise FileFormatError(p, "no data rows after the header (truncated?)", line=first_line)
    scan = {"delimiter": delimiter, "n_columns": n_columns, "names": names, "first_line": first_line,
            "usecols": usecols, "empty_as_nan": empty_as_nan}
    # an empty line inside the block: loadtxt either fails on it or skips it (so it returns fewer rows than the
    # block has lines), never parses it as a row -- except after ``_fill_empty``; with ``usecols`` the field-count
    # check below would see it first, so those two cases check up front (as every case did before)
    early_blank_check = empty_as_nan or usecols is not None
    if early_blank_check:
        _check_blank(p, body, stripped, scan)
    if usecols is not None and (delimiter is None or len(delimiter) != 1 or n_columns is None):
        raise ValueError("usecols needs a one-character delimiter and n_columns")
    if usecols is not None:
        counts = _field_counts(body, delimiter)  # type: ignore[arg-type]
        if (counts != n_columns).any():
            r = int(np.flatnonzero(counts != n_columns)[0])
            _slow_scan(p, body, **scan, start_row=r)
            raise FileFormatError(p, f"found {counts[r]} fields, expected {n_columns}", line=first_line + r)
    text = body
    if empty_as_nan and delimiter is not None and len(delimiter) == 1:
        text = _fill_empty(stripped, delimiter) + "\n"
    # an ASCII block with a one-character delimiter goes in as bytes: loadtxt splits the same lines (at "\n" only,
    # as from the StringIO) and reads them about 5 % faster (DSADS segment: 546 vs 576 us)
    source: io.StringIO | io.BytesIO
    if delimiter is not None and len(delimiter) == 1 and text.isascii():
        source = io.BytesIO(text.encode("ascii"))
    else:
        source = io.StringIO(text)
    try:
        data = np.loadtxt(source, delimiter=delimiter, comments=None, ndmin=2, dtype=np.float64, usecols=usecols,
                          encoding="ascii" if isinstance(source, io.BytesIO) else None)
    except (ValueError, TypeError, IndexError) as exc:
        _check_blank(p, body, stripped, scan)
        m = re.search(r"at row (\d+)", str(exc))
        _slow_scan(p, body, **scan, start_row=int(m.group(1)) if m else 0)
        raise FileFormatError(p, f"not a numeric {_describe_delim(delimiter)}-separated table: {exc}") from None
    if not early_blank_check and data.shape[0] != stripped.count("\n") + 1:
        _check_blank(p, body, stripped, scan)
    want = len(usecols) if usecols is not None else n_columns
    if want is not None and data.shape[1] != want:
        _slow_scan(p, body, **scan)
        raise FileFormatError(p, f"found {data.shape[1]} columns, expected {n_columns}", line=first_line)
    bad = np.isinf(data) if allow_nan else ~np.isfinite(data)
    if bad.any():
        r, c = (int(v) for v in np.argwhere(bad)[0])
        c_file = usecols[c] if usecols is not None else c
        allowed = "a finite number or NaN" if allow_nan else "a finite number"
        raise FileFormatError(p, f"expected {allowed}, found {data[r, c]}", line=first_line + r,
                              field=_field_name(names, c_file))
    return data


def check_increasing(
    path: str | PathLike[str],
    values: NDArray[np.float64],
    *,
    first_line: int,
    field: str,
    what: str = "time stamp",
) -> None:
    """Raise :class:`FileFormatError` at the first row where ``values`` (one per data line) does not increase.

    ``first_line`` is the 1-based file line of ``values[0]`` (rows are consecutive lines).
    """
    if values.size < 2:
        return
    d = np.diff(values)
    bad = np.flatnonzero(~(d > 0))
    if bad.size:
        i = int(bad[0])
        line = first_line + i + 1
        if d[i] == 0:
            reason = (f"duplicate {what} {float(values[i + 1])!r} (same as line {line - 1}); expected strictly "
                      "increasing")
        elif np.isnan(d[i]):
            reason = f"{what} is NaN; expected a number"
            line = line - 1 if np.isnan(values[i]) else line
        else:
            reason = (f"{what} goes back from {float(values[i])!r} (line {line - 1}) to {float(values[i + 1])!r}; "
                      "expected strictly increasing")
        raise FileFormatError(path, reason, line=line, field=field)


def require_integral(
    path: str | PathLike[str],
    values: NDArray[np.float64],
    *,
    first_line: int,
    names: Sequence[str] | None = None,
    columns: Sequence[int] | None = None,
) -> None:
    """Raise :class:`FileFormatError` at the first non-integer (or NaN) value of 2-D ``values``.

    ``columns`` are the column indices of ``values`` in the file (for the field name); default ``0..k-1``.
    """
    v = values.reshape(values.shape[0], -1)
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(v) | (v != np.round(v)) | (np.abs(v) > _MAX_INT)
    if bad.any():
        r, c = (int(x) for x in np.argwhere(bad)[0])
        col = columns[c] if columns is not None else c
        raise FileFormatError(path, f"expected an integer (|n| <= 2^53), found {v[r, c]}", line=first_line + r,
                              field=_field_name(names, col))
