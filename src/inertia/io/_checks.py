"""The one sample-value policy of every reader (``docs/reliability.md``, "Readers").

- ``+inf``/``-inf`` is refused: a :class:`~inertia.core.errors.FileFormatError` naming the file, the field or
  channel, the first bad sample (0-based) and, for text files, its line.
- A finite value beyond what its unit can physically be (:func:`inertia.core.units.physical_limit`: 1e4 m/s^2,
  1e3 rad/s, 1e8 m, ...) is refused the same way: it is damaged data (a flipped exponent byte gives 1e34), not a
  measurement. A channel without a physical unit (``"a.u."``, ``"1"``) is bounded by 1e15, above any raw count of
  a sensor's converter.
- A declared sampling rate outside :data:`inertia.core.units.RATE_RANGE_HZ` (1e-6 to 1e7 Hz) is refused
  (:func:`check_rate`).
- NaN is kept only where the format uses it for a missing sample (the reader says so with ``missing``); the
  NaN samples are counted per channel in one note of the file's :class:`~inertia.io._quirks.Quirks` (an
  :class:`~inertia.core.errors.InertiaWarning` and a line of ``metadata["quirks"]``). Elsewhere NaN is refused like inf.

Readers call :func:`check_channels` on the channels they built (or :func:`check_samples` on one array) just before
making the stream: one implementation, no copies.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from os import PathLike

import numpy as np
from numpy.typing import ArrayLike

from inertia.core import units
from inertia.core.errors import FileFormatError
from inertia.core.stream import Channel
from inertia.io._quirks import Quirks

__all__ = ["check_channels", "check_rate", "check_samples", "note_missing"]


def _where(row: int, col: int, width: int, first_line: int | None) -> tuple[str, int | None]:
    comp = f", component {col}" if width > 1 else ""
    return f"sample {row}{comp}", None if first_line is None else first_line + row


def check_samples(
    path: str | PathLike[str] | None,
    name: str,
    values: ArrayLike,
    unit: str,
    *,
    missing: bool = False,
    first_line: int | None = None,
) -> int:
    """Apply the policy of the module docstring to one array; return its number of samples holding NaN.

    Parameters
    ----------
    path : the file (for the error message).
    name : the field or channel (the error's ``field``).
    values : ``(n,)`` or ``(n, ...)`` numbers in ``unit``; axis 0 is the sample.
    unit : the unit of ``values`` (any spelling :func:`inertia.core.units.normalize_unit` knows).
    missing : True where the format marks a missing sample with NaN (kept, counted); False refuses NaN.
    first_line : 1-based file line of sample 0 for a text file with one sample per line (the error's ``line``).

    Raises
    ------
    FileFormatError
        At the first sample (in file order) holding inf, NaN (``missing=False``) or a value beyond the unit's
        physical limit.
    """
    arr = np.asarray(values)
    if arr.dtype.kind not in "fc" or arr.size == 0:
        return 0
    flat = arr.reshape(arr.shape[0], -1) if arr.ndim else arr.reshape(1, 1)
    found = units.first_impossible(flat, unit, nan_allowed=missing)
    if found is not None:
        row, col, v = found
        where, line = _where(row, col, flat.shape[1], first_line)
        if np.isnan(v):
            reason = f"{where} is NaN; expected a number (this format has no missing samples)"
        elif np.isinf(v):
            reason = f"{where} is {v}; expected a finite number" + (" (a missing sample is NaN)" if missing else "")
        else:
            limit = units.physical_limit(unit)
            reason = (f"{where} is {v:.6g} {unit}, beyond what it can physically be (|value| <= {limit:.3g} "
                      f"{unit}): damaged data?")
        raise FileFormatError(path, reason, line=line, field=name)
    nan = np.isnan(flat)
    return int(nan.any(axis=1).sum())


def note_missing(quirks: Quirks, counts: Mapping[str, int], *, stacklevel: int = 4) -> None:
    """One note in ``quirks`` (an :class:`~inertia.core.errors.InertiaWarning` and a ``metadata["quirks"]`` line)
    for the NaN (missing) samples of ``counts`` (``{channel: samples}``; channels without NaN are left out).
    Nothing when no channel has any."""
    kept = {k: v for k, v in counts.items() if v}
    if not kept:
        return
    listed = ", ".join(f"{k} {v}" for k, v in list(kept.items())[:8]) + (" ..." if len(kept) > 8 else "")
    quirks.note(f"NaN (missing) samples kept in {len(kept)} channel(s): {listed}", stacklevel=stacklevel)


def check_channels(
    path: str | PathLike[str],
    channels: Mapping[str, Channel],
    *,
    missing: bool | Collection[str] = False,
    first_line: int | None = None,
    quirks: Quirks | None = None,
    stacklevel: int = 5,
) -> dict[str, int]:
    """:func:`check_samples` for every floating-point channel (label and mask channels are the reader's own).

    ``missing`` is True (NaN marks a missing sample in every channel), False (in none) or the channel names where
    it does. Returns ``{channel: NaN samples}``; with ``quirks`` given, :func:`note_missing` reports them.
    """
    counts: dict[str, int] = {}
    for name, ch in channels.items():
        if ch.kind in ("label", "mask"):
            continue
        ok = missing if isinstance(missing, bool) else name in missing
        counts[name] = check_samples(path, name, ch.data, ch.unit, missing=ok, first_line=first_line)
    if quirks is not None:
        note_missing(quirks, counts, stacklevel=stacklevel)
    return counts


def check_rate(path: str | PathLike[str] | None, field: str, rate: float, *, line: int | None = None) -> float:
    """``rate`` (Hz, as the file declares it) when it is a finite number within
    :data:`inertia.core.units.RATE_RANGE_HZ`; otherwise a :class:`FileFormatError` naming ``field``."""
    lo, hi = units.RATE_RANGE_HZ
    r = float(rate)
    if not (lo <= r <= hi):
        raise FileFormatError(path, f"sampling rate {r:g} Hz is outside what a recording can have "
                              f"({lo:g} to {hi:g} Hz): damaged data?", line=line, field=field)
    return r
