"""The one way a reader reports what it tolerated in a file (``docs/reliability.md``, "Readers").

A quirk is something real files do that the reader handles instead of refusing: a repeated time stamp, a missing
unit, NaN samples where the format marks a gap. Every reader collects them in one :class:`Quirks` per file: each
note is an :class:`~inertia.core.errors.InertiaWarning` naming the file and a line of the stream's
``metadata["quirks"]`` (:meth:`Quirks.as_metadata`), once. :func:`drop_repeated_times` is the one implementation of
"a time stamp repeats the previous one: keep the first sample, drop the later".
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Iterator
from os import PathLike
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import FileFormatError, InertiaWarning

__all__ = ["Quirks", "drop_repeated_times"]


class Quirks:
    """The quirks of one file, in the order they were met.

    Parameters
    ----------
    path : the file; warnings start with its name.
    notes : quirks noted (and warned about) earlier, e.g. those of a side file already read; recorded, not warned.
    """

    def __init__(self, path: str | PathLike[str] | None, notes: Iterable[str] = ()) -> None:
        self.path = None if path is None else Path(path)
        self._notes: list[str] = list(dict.fromkeys(notes))

    def note(self, msg: str, *, warn: bool = True, stacklevel: int = 3) -> None:
        """Record ``msg`` and warn with it (``"<file name>: <msg>"``); a message already noted is not repeated.

        ``warn=False`` records a fact of the file's structure that is documented as a fallback and is not worth a
        warning on every read (a leaf without ``End Site``). ``stacklevel`` counts from this method (3: the caller
        of the reader that calls ``note``)."""
        if msg in self._notes:
            return
        self._notes.append(msg)
        if warn:
            where = f"{self.path.name}: " if self.path is not None else ""
            warnings.warn(where + msg, InertiaWarning, stacklevel=stacklevel)

    def extend(self, notes: Iterable[str]) -> None:
        """Record quirks another collector already warned about (a side file's), without warning again."""
        for msg in notes:
            if msg not in self._notes:
                self._notes.append(msg)

    def as_metadata(self) -> list[str]:
        """A new list of the notes, for ``metadata["quirks"]``."""
        return list(self._notes)

    def __iter__(self) -> Iterator[str]:
        return iter(self._notes)

    def __len__(self) -> int:
        return len(self._notes)

    def __repr__(self) -> str:
        return f"Quirks({self.path!s}, {self._notes!r})"


def _places(idx: NDArray[np.intp], first_line: int | None, what: str) -> str:
    shown = [int(i) + first_line if first_line is not None else int(i) for i in idx[:10]]
    unit = "line" if first_line is not None else what
    return f"{unit}(s) {', '.join(map(str, shown))}{' ...' if idx.size > 10 else ''}"


def drop_repeated_times(
    quirks: Quirks,
    time: ArrayLike,
    *,
    field: str = "time",
    first_line: int | None = None,
    what: str = "sample",
    context: str = "",
    hint: str = "",
    refuse: bool = False,
    rows: ArrayLike | None = None,
) -> NDArray[np.intp]:
    """Check a file's time stamps and find the samples to drop: the later one of each repeated time stamp.

    Parameters
    ----------
    quirks : the file's collector (its path names the file in errors); the drop is noted there once.
    time : ``(n,)`` time stamps in file order, s.
    field : the time column or stream (the error's ``field``).
    first_line : 1-based file line of sample 0 when samples are consecutive lines (errors and the note name lines).
    what : what a sample is called (``"row"``, ``"sample"``).
    context : prefix of every message, e.g. ``"stream imu: "``.
    hint : appended to the error for time going back (how to fix it).
    refuse : a repeated time stamp raises instead of being dropped.
    rows : ``(n, ...)`` the samples' values; when given, the note says how many dropped ones equal their
        predecessor.

    Returns
    -------
    ``(k,)`` indices of the samples to drop (empty when no time stamp repeats).

    Raises
    ------
    FileFormatError
        A non-finite time stamp, time going back, or (``refuse``) a repeated time stamp, with its line or sample.
    """
    t = np.asarray(time, dtype=np.float64)
    path = quirks.path

    def line(i: int) -> int | None:
        return None if first_line is None else first_line + i

    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        i = int(bad[0])
        raise FileFormatError(path, f"{context}time must be a finite number, got {float(t[i])} at {what} {i}",
                              line=line(i), field=field)
    d = np.diff(t)
    back = np.flatnonzero(d < 0)
    if back.size:
        i = int(back[0]) + 1
        raise FileFormatError(path, f"{context}time goes back from {float(t[i - 1])!r} s to {float(t[i])!r} s at "
                                    f"{what} {i} ({what}s must be in time order){hint}", line=line(i), field=field)
    dup = (np.flatnonzero(d == 0) + 1).astype(np.intp)
    if not dup.size:
        return dup
    if refuse:
        i = int(dup[0])
        raise FileFormatError(path, f"{context}time stamp {float(t[i])!r} s repeats the previous {what}'s",
                              line=line(i), field=field)
    same = ""
    if rows is not None:
        r = np.asarray(rows)
        same = f" ({int(sum(np.array_equal(r[i], r[i - 1], equal_nan=True) for i in dup))} identical to the " \
               f"{what} before)"
    quirks.note(f"{context}{dup.size} repeated time stamp(s); kept the first {what} and dropped the later one at "
                f"{_places(dup, first_line, what)}{same}", stacklevel=4)
    return dup
