"""Generic IMU tables (CSV/TSV text or Parquet) read through a declared :class:`ColumnMapping`.

The mapping says which column holds time (and its unit) or the sampling rate, and which columns make each
channel (with the unit they are written in, the kind and the frame). Units convert to SI at load
(``to_si=True``): ``g`` -> m/s^2, ``deg/s`` -> rad/s, ``cm`` -> m; ``a.u.`` stays ``a.u.``.

Text tables: optional preamble lines (``skip_rows``), one header line of column names, then one row per sample;
the delimiter is given or sniffed from the header (tab, ``;``, ``,``, else whitespace). Columns the mapping does
not name may hold anything (text included); mapped columns must be numbers or ``NaN`` (an empty field reads as
NaN for a one-character delimiter). Quoted fields are not supported. Parquet needs ``pyarrow``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core import units
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.results import ResultMixin
from inertia.core.stream import KINDS, Channel, SensorStream
from inertia.io._checks import check_channels
from inertia.io._quirks import Quirks
from inertia.io._sniff import require_regular_file
from inertia.io._text import check_increasing, header_fields, parse_numeric, read_text, sniff_text, split_header

__all__ = ["ChannelSpec", "ColumnMapping", "can_read", "read_imu_table"]

_TEXT_SUFFIXES = (".csv", ".tsv", ".txt")
_NAME_RE = re.compile(r"^[A-Za-z0-9_\-]+\.[A-Za-z0-9_\-]+$")


@dataclass(frozen=True)
class ChannelSpec(ResultMixin):
    """Where one channel comes from: ``columns`` of the table, their ``unit`` (as written in the file),
    ``kind`` (see :data:`inertia.core.stream.KINDS`), ``frame`` and optional component names."""

    columns: tuple[str, ...]
    unit: str = "1"
    kind: str = "other"
    frame: str = "sensor"
    components: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        cols = (self.columns,) if isinstance(self.columns, str) else tuple(self.columns)
        if not cols or not all(isinstance(c, str) for c in cols):
            raise ValidationError(f"a channel needs one or more column names, got {self.columns!r}")
        object.__setattr__(self, "columns", cols)
        object.__setattr__(self, "components", tuple(self.components))
        units.normalize_unit(self.unit)
        if self.kind not in KINDS:
            raise ValidationError(f"unknown channel kind {self.kind!r}; expected one of {', '.join(KINDS)}")

    def to_dict(self) -> dict[str, Any]:
        return {"columns": list(self.columns), "unit": self.unit, "kind": self.kind, "frame": self.frame,
                "components": list(self.components)}


@dataclass(frozen=True)
class ColumnMapping(ResultMixin):
    """How to read a table into a :class:`SensorStream`.

    Parameters
    ----------
    channels : ``{"<sensor>.<quantity>": ChannelSpec | (columns, unit, kind, frame)}``; ``columns`` is a column
        name or a sequence of them (one per component).
    time_column : the column holding the time stamps, or None to use ``rate``.
    time_unit : unit of ``time_column`` (``"s"``, ``"ms"``, ``"us"``, ``"min"``).
    rate : sampling rate (Hz). Without ``time_column`` the samples are at ``t0 + i / rate``; with it, the time
        stamps must be regular at that rate. With neither given the table is refused.
    t0 : start time (s) when the time comes from ``rate``.
    delimiter : field separator of a text table; None sniffs it from the header line.
    skip_rows : lines before the header line (a preamble).
    to_si : convert every channel to SI units at load (default True).
    """

    channels: Mapping[str, Any]
    time_column: str | None = None
    time_unit: str = "s"
    rate: float | None = None
    t0: float = 0.0
    delimiter: str | None = None
    skip_rows: int = 0
    to_si: bool = True
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        specs: dict[str, ChannelSpec] = {}
        if not self.channels:
            raise ValidationError("a ColumnMapping needs at least one channel")
        for name, spec in self.channels.items():
            if not isinstance(name, str) or not _NAME_RE.match(name):
                raise ValidationError(f"channel name {name!r} must be '<sensor>.<quantity>'")
            if isinstance(spec, ChannelSpec):
                specs[name] = spec
            elif isinstance(spec, Mapping):
                specs[name] = ChannelSpec(**spec)
            elif isinstance(spec, Sequence) and not isinstance(spec, str) and 1 <= len(spec) <= 5:
                specs[name] = ChannelSpec(*spec)
            else:
                raise ValidationError(f"channel {name!r}: expected a ChannelSpec or (columns, unit, kind, frame), "
                                      f"got {spec!r}")
        object.__setattr__(self, "channels", specs)
        if self.time_column is None and self.rate is None:
            raise ValidationError("a ColumnMapping needs time_column or rate")
        if self.rate is not None and not (np.isfinite(self.rate) and self.rate > 0):
            raise ValidationError(f"rate must be a positive number of Hz, got {self.rate}")
        if units.si_unit_of(self.time_unit) != "s":
            raise ValidationError(f"time_unit must be a unit of time (s, ms, us, min), got {self.time_unit!r}")
        if self.skip_rows < 0:
            raise ValidationError(f"skip_rows must be >= 0, got {self.skip_rows}")
        if self.delimiter is not None and (not isinstance(self.delimiter, str) or self.delimiter in ("", "\n")):
            raise ValidationError(f"delimiter must be a non-empty string (or None), got {self.delimiter!r}")

    @property
    def columns(self) -> list[str]:
        """Every column the mapping reads (time first), without repeats."""
        cols = [self.time_column] if self.time_column is not None else []
        for spec in self.channels.values():
            cols.extend(spec.columns)
        return list(dict.fromkeys(cols))

    def to_dict(self) -> dict[str, Any]:
        return {"channels": {n: s.to_dict() for n, s in self.channels.items()}, "time_column": self.time_column,
                "time_unit": self.time_unit, "rate": self.rate, "t0": self.t0, "delimiter": self.delimiter,
                "skip_rows": self.skip_rows, "to_si": self.to_si, "metadata": dict(self.metadata)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ColumnMapping:
        return cls(**{k: v for k, v in d.items()})


def can_read(path: Path) -> bool:
    """True for a ``.parquet`` file, or a ``.csv``/``.tsv``/``.txt`` whose first line is a header of names.

    (Reading still needs a :class:`ColumnMapping`.) Never raises.
    """
    try:
        path = Path(path)
        if path.suffix.lower() == ".parquet":
            return path.is_file()
        if path.suffix.lower() not in _TEXT_SUFFIXES:
            return False
        head = sniff_text(path, 4096)
        if not head:
            return False
        first = head.split("\n", 1)[0].strip()
        if first.startswith("#"):
            return False
        names = header_fields(first, _sniff_delimiter(first))
        return len(names) >= 2 and all(n and not _is_number(n) for n in names)
    except Exception:
        return False


def _is_number(tok: str) -> bool:
    try:
        float(tok)
    except ValueError:
        return False
    return True


def _sniff_delimiter(header: str) -> str | None:
    for d in ("\t", ";", ","):
        if d in header:
            return d
    return None


def _read_text_table(p: Path, mapping: ColumnMapping) -> tuple[dict[str, NDArray[np.float64]], int]:
    text = read_text(p)
    lines, body = split_header(text, mapping.skip_rows + 1)
    if len(lines) < mapping.skip_rows + 1 or not lines[-1].strip():
        raise FileFormatError(p, "expected a header line of column names here", line=mapping.skip_rows + 1)
    header = lines[-1]
    delim = mapping.delimiter if mapping.delimiter is not None else _sniff_delimiter(header)
    names = header_fields(header, delim)
    header_line = mapping.skip_rows + 1
    for nm in dict.fromkeys(names):
        if names.count(nm) > 1 and nm in mapping.columns:
            raise FileFormatError(p, f"the header names column {nm!r} twice", line=header_line, field=nm)
    index = {nm: j for j, nm in enumerate(names)}
    missing = [c for c in mapping.columns if c not in index]
    if missing:
        raise FileFormatError(p, f"column {missing[0]!r} named by the mapping is not in the header (it has: "
                              f"{', '.join(names[:30])}{' ...' if len(names) > 30 else ''})", line=header_line,
                              field=missing[0])
    usecols = [index[c] for c in mapping.columns]
    single = delim is not None and len(delim) == 1
    data = parse_numeric(p, body, delimiter=delim, n_columns=len(names), names=names, first_line=header_line + 1,
                         usecols=usecols if single else None, empty_as_nan=single)
    if not single:
        data = data[:, usecols]
    return {c: data[:, k] for k, c in enumerate(mapping.columns)}, header_line + 1


def _read_parquet_table(p: Path, mapping: ColumnMapping) -> tuple[dict[str, NDArray[np.float64]], int]:
    try:
        import pyarrow.parquet as pq
    except ImportError:  # pragma: no cover - depends on the environment
        raise ValidationError("Parquet needs pyarrow: pip install 'inertia[parquet]'") from None
    require_regular_file(p)  # pyarrow would block on a FIFO
    try:
        pf = pq.ParquetFile(p)
        names = pf.schema_arrow.names
    except Exception as exc:  # pyarrow raises several unrelated types for a corrupt file
        raise FileFormatError(p, f"not a readable Parquet file: {exc}") from None
    missing = [c for c in mapping.columns if c not in names]
    if missing:
        raise FileFormatError(p, f"column {missing[0]!r} named by the mapping is not in the file (it has: "
                              f"{', '.join(names[:30])})", field=missing[0])
    try:
        table = pf.read(columns=mapping.columns)
    except Exception as exc:
        raise FileFormatError(p, f"not a readable Parquet file: {exc}") from None
    import pyarrow as pa

    out: dict[str, NDArray[np.float64]] = {}
    for c in mapping.columns:
        col = table.column(c)
        try:
            arr = col.cast(pa.float64()).to_numpy(zero_copy_only=False)
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError, TypeError, ValueError):
            raise FileFormatError(p, f"column {c!r} is not numeric (type {col.type})", field=c) from None
        out[c] = np.asarray(arr, dtype=np.float64)
        bad = np.isinf(out[c])
        if bad.any():
            r = int(np.flatnonzero(bad)[0])
            raise FileFormatError(p, f"row {r}: expected a finite number or NaN, found {out[c][r]}", field=c)
    return out, 1


def read_imu_table(path: str | PathLike[str], mapping: ColumnMapping) -> SensorStream:
    """Read a CSV/TSV/text or Parquet table into a stream as ``mapping`` declares.

    Each channel ``name`` takes the columns of its :class:`ChannelSpec` (shape ``(n,)`` for one column,
    ``(n, k)`` for ``k``), in the declared unit, converted to SI when ``mapping.to_si``. Time: the
    ``time_column`` converted to s (must be finite and strictly increasing; the stream is regular when
    ``mapping.rate`` is given, or when the stamps are regular to 0.1 % of a period, else irregular), or
    ``t0 + i / rate``. ``metadata`` holds source, format, the mapping and the mapping's own metadata.

    Raises :class:`FileFormatError` naming file, line and column for a missing mapped column, a wrong field
    count, a non-numeric or infinite value, a value beyond what its unit can physically be, a
    NaN/duplicate/decreasing time stamp; NaN samples (missing) are kept and counted in an :class:`InertiaWarning`
    and ``metadata["quirks"]``; :class:`ValidationError` when
    the time stamps are not regular at a declared ``rate``.
    """
    if not isinstance(mapping, ColumnMapping):
        raise TypeError(f"mapping must be a ColumnMapping, got {type(mapping).__name__}")
    p = Path(path)
    is_parquet = p.suffix.lower() == ".parquet"
    cols, first_line = (_read_parquet_table if is_parquet else _read_text_table)(p, mapping)
    n = next(iter(cols.values())).shape[0]
    rate = mapping.rate
    if mapping.time_column is not None:
        t_raw = cols[mapping.time_column]
        if np.isnan(t_raw).any():
            r = int(np.flatnonzero(np.isnan(t_raw))[0])
            raise FileFormatError(p, "time stamp is NaN (or empty); expected a number", field=mapping.time_column,
                                  line=None if is_parquet else first_line + r)
        if is_parquet:
            d = np.diff(t_raw)
            if (d <= 0).any():
                r = int(np.flatnonzero(d <= 0)[0]) + 1
                raise FileFormatError(p, f"row {r}: time stamp {'repeats' if d[r - 1] == 0 else 'goes back'}; "
                                      "expected strictly increasing", field=mapping.time_column)
        else:
            check_increasing(p, t_raw, first_line=first_line, field=mapping.time_column)
        time = units.convert(t_raw, mapping.time_unit, "s")
        if rate is None and n > 2:
            est = (n - 1) / float(time[-1] - time[0])
            if np.max(np.abs(time - (time[0] + np.arange(n) / est))) <= 1e-3 / est:
                rate = est
    else:
        time = mapping.t0 + np.arange(n) / float(rate)  # type: ignore[arg-type]
    channels: dict[str, Channel] = {}
    for name, spec in mapping.channels.items():
        vals = np.column_stack([cols[c] for c in spec.columns]) if len(spec.columns) > 1 else cols[spec.columns[0]]
        if spec.kind == "label":
            with np.errstate(invalid="ignore"):
                bad = ~np.isfinite(vals) | (vals != np.round(vals)) | (np.abs(vals) > 2.0**53)
            if bad.any():
                r = int(np.flatnonzero(bad.reshape(n, -1).any(axis=1))[0])
                raise FileFormatError(p, "expected an integer label code", field=spec.columns[0],
                                      line=None if is_parquet else first_line + r)
        elif spec.kind == "mask":
            if not np.isin(vals, (0.0, 1.0)).all():
                raise FileFormatError(p, "expected 0/1 mask values", field=spec.columns[0])
        ch = Channel(vals, spec.unit, frame=spec.frame, components=spec.components, kind=spec.kind)
        channels[name] = ch.to_si() if mapping.to_si else ch
    quirks = Quirks(p, mapping.metadata.get("quirks", ()))
    # a generic table marks a missing sample with NaN (or an empty field): kept and counted
    check_channels(p, channels, missing=True, first_line=None if is_parquet else first_line, quirks=quirks)
    meta = {"source": str(p), "format": "parquet_table" if is_parquet else "text_table", "rows": n,
            "mapping": mapping.to_dict(), **dict(mapping.metadata)}
    meta["quirks"] = quirks.as_metadata()
    return SensorStream(time, channels, rate=rate, metadata=meta)
