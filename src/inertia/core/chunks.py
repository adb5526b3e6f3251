"""A Parquet stream file (:mod:`inertia.core.parquet`'s layout) read and written in chunks of rows, in bounded memory.

:func:`read_header` validates a file's header and schema exactly as :func:`inertia.core.parquet.read` does, without
reading data; :func:`iter_chunks` then yields its rows in chunks (each checked as that reader checks the whole
table: no nulls, finite and strictly increasing time, also across chunks). :class:`ChunkWriter` writes a file of
that layout chunk by chunk (one row group per chunk), atomically, so a recording larger than memory is written and
read back without ever being whole in memory; ``SensorStream.load`` reads the result as any Parquet stream file.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Iterator, Mapping, Sequence
from os import PathLike
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core import npz, parquet
from inertia.core.atomic import atomic_write
from inertia.core.errors import FileFormatError, ValidationError

__all__ = ["ChunkWriter", "iter_chunks", "read_header"]


def _open(path: Path) -> Any:
    _, pq = parquet._pyarrow()
    try:
        return pq.ParquetFile(path, page_checksum_verification=True)
    except FileNotFoundError:
        raise FileFormatError(path, "no such file (cannot read it)") from None
    except Exception as exc:  # pyarrow raises several unrelated types for a corrupt file
        raise FileFormatError(path, f"not a readable Parquet file: {exc}") from None


def _schema(path: Path, pf: Any) -> tuple[npz.StreamHeader, list[str]]:
    pa, _ = parquet._pyarrow()
    try:
        schema, n_rows = pf.schema_arrow, pf.metadata.num_rows
    except Exception as exc:  # a damaged footer
        raise FileFormatError(path, f"not a readable Parquet file: {exc}") from None
    header = parquet._header(path, dict(schema.metadata or {}))
    return header, parquet._check_schema(path, pa, schema, header, n_rows)


def read_header(path: str | PathLike[str]) -> npz.StreamHeader:
    """The validated header of a Parquet stream file (rate in Hz, channel specs with units and kinds, ``n``)."""
    p = npz.check_regular_file(path)
    pf = _open(p)
    try:
        return _schema(p, pf)[0]
    finally:
        pf.close()


def iter_chunks(path: str | PathLike[str], chunk_rows: int, channels: Sequence[str] | None = None
                ) -> Iterator[tuple[NDArray[np.float64], dict[str, NDArray[Any]]]]:
    """Yield ``(time, {channel: data})`` for consecutive chunks of at most ``chunk_rows`` rows.

    A 2-D channel comes as a column-major ``(k, width)`` array (Parquet stores columns).

    Parameters
    ----------
    path
        A Parquet stream file (written by ``SensorStream.save`` or :class:`ChunkWriter`).
    chunk_rows
        Rows per chunk (>= 1); the last chunk may be shorter.
    channels
        Channel names to read (default: all), each ``(k,)`` or ``(k, width)`` in the file's own unit (see
        :func:`read_header` for the units: convert with ``Channel(...).to_si()``).

    Raises
    ------
    FileFormatError
        A header, schema or chunk that :func:`inertia.core.parquet.read` would refuse, naming the column.
    """
    if isinstance(chunk_rows, bool) or not isinstance(chunk_rows, int | np.integer) or chunk_rows < 1:
        raise ValidationError(f"chunk_rows must be a whole number >= 1, got {chunk_rows!r}")
    p = npz.check_regular_file(path)
    pf = _open(p)
    try:
        header, _ = _schema(p, pf)
        names = list(header.channels) if channels is None else list(channels)
        unknown = [c for c in names if c not in header.channels]
        if unknown:
            raise ValidationError(f"{p}: no channel {unknown[0]!r}; it has {', '.join(header.channels)}")
        cols: dict[str, list[str]] = {}
        for nm in names:
            spec = header.channels[nm]
            width = spec.shape[1] if len(spec.shape) == 2 else 1
            cols[nm] = parquet._columns(nm, width, spec.components, len(spec.shape))
        wanted = ["time"] + [c for cs in cols.values() for c in cs]
        last = -np.inf
        seen = 0
        for t, out in _rechunk(_row_groups(p, pf, wanted, cols, header), int(chunk_rows)):
            npz.check_time(p, t, None)
            if t.size and not t[0] > last:
                raise FileFormatError(p, f"time must be strictly increasing; sample {seen} ({t[0]!r}) follows "
                                         f"{last!r}", field="time")
            last = t[-1] if t.size else last
            seen += t.size
            yield t, out
        if header.n is not None and seen != header.n:
            raise FileFormatError(p, f"the table holds {seen} rows, the header declares {header.n}", field="time")
    finally:
        pf.close()


def _row_groups(p: Path, pf: Any, wanted: list[str], cols: Mapping[str, list[str]], header: npz.StreamHeader
                ) -> Iterator[tuple[NDArray[np.float64], dict[str, NDArray[Any]]]]:
    """One row group at a time (``iter_batches`` keeps what it read in Arrow's pool: memory grows with the file)."""
    for g in range(pf.metadata.num_row_groups):
        try:
            table = pf.read_row_group(g, columns=wanted, use_threads=True)
        except Exception as exc:  # damaged pages: pyarrow raises OSError, ArrowInvalid, ...
            raise FileFormatError(p, f"damaged Parquet data in row group {g}: {exc}") from None
        arrays = {}
        for col in wanted:
            column = table.column(col)
            if column.null_count:
                raise FileFormatError(p, f"{column.null_count} null values (inertia writes missing samples as NaN)",
                                      field=col)
            arrays[col] = column.to_numpy()
        out = {}
        for nm, cs in cols.items():
            spec = header.channels[nm]
            if len(spec.shape) == 1:
                out[nm] = np.asarray(arrays[cs[0]], dtype=spec.dtype)
            else:  # column-major: each column is one contiguous copy, and time-axis filters read it contiguously
                data = np.empty((table.num_rows, len(cs)), dtype=spec.dtype, order="F")
                for k, c in enumerate(cs):
                    data[:, k] = arrays[c]
                out[nm] = data
        yield np.asarray(arrays["time"], dtype=np.float64), out


def _cat(arrays: Sequence[NDArray[Any]]) -> NDArray[Any]:
    """``np.concatenate`` along time, keeping a column-major layout column-major."""
    if arrays[0].ndim == 2 and arrays[0].flags.f_contiguous:
        return np.asfortranarray(np.concatenate([a.T for a in arrays], axis=1).T)
    return np.concatenate(arrays)


def _rechunk(groups: Iterable[tuple[NDArray[np.float64], dict[str, NDArray[Any]]]], rows: int
             ) -> Iterator[tuple[NDArray[np.float64], dict[str, NDArray[Any]]]]:
    """Chunks of exactly ``rows`` rows (the last one shorter) from pieces of any length (views where one piece
    holds the whole chunk)."""
    pending: list[tuple[NDArray[np.float64], dict[str, NDArray[Any]]]] = []
    held = 0

    def take(k: int) -> tuple[NDArray[np.float64], dict[str, NDArray[Any]]]:
        parts = []
        while k:
            t, d = pending[0]
            if t.size <= k:
                parts.append(pending.pop(0))
                k -= t.size
            else:
                parts.append((t[:k], {c: v[:k] for c, v in d.items()}))
                pending[0] = (t[k:], {c: v[k:] for c, v in d.items()})
                k = 0
        if len(parts) == 1:
            return parts[0]
        return np.concatenate([t for t, _ in parts]), {c: _cat([d[c] for _, d in parts]) for c in parts[0][1]}

    for t, d in groups:
        pending.append((t, d))
        held += t.size
        while held >= rows:
            held -= rows
            yield take(rows)
    if held:
        yield take(held)


class ChunkWriter:
    """Write a Parquet stream file chunk by chunk (atomically: the file appears complete at :meth:`close`).

    Parameters
    ----------
    path
        The ``.parquet`` file to write.
    n
        The total number of samples (the header declares every channel's shape up front).
    rate
        Sampling rate (Hz), or None for an irregular stream.
    channels
        ``{name: {"unit", "kind", "frame", "components", "dtype"}}`` (``frame`` defaults to ``"sensor"``,
        ``components`` to x, y, z, ``dtype`` to float64); every channel is ``(n, len(components))``.
    metadata
        The stream's metadata (JSON-able).

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> from inertia.core.chunks import ChunkWriter
    >>> from inertia.core.stream import SensorStream
    >>> path = os.path.join(tempfile.mkdtemp(), "s.parquet")
    >>> with ChunkWriter(path, 4, 50.0, {"thigh.acc": {"unit": "m/s^2", "kind": "acc"}}) as w:
    ...     for i in (0, 2):
    ...         w.write(np.arange(i, i + 2) / 50.0, {"thigh.acc": np.full((2, 3), 9.81)})
    >>> SensorStream.load(path).n
    4
    """

    def __init__(self, path: str | PathLike[str], n: int, rate: float | None,
                 channels: Mapping[str, Mapping[str, Any]], metadata: Mapping[str, Any] | None = None) -> None:
        pa, pq = parquet._pyarrow()
        self.path = Path(path)
        self.n = int(n)
        self._pa = pa
        self._specs: dict[str, dict[str, Any]] = {}
        for nm, spec in channels.items():
            comps = list(spec.get("components", ("x", "y", "z")))
            self._specs[nm] = {"unit": spec["unit"], "frame": spec.get("frame", "sensor"), "components": comps,
                               "kind": spec["kind"], "dtype": np.dtype(spec.get("dtype", np.float64)).str,
                               "shape": [self.n, len(comps)]}
        header = {"format": npz.FORMAT, "version": npz.FORMAT_VERSION, "rate": rate, "channels": self._specs,
                  "intervals": [], "metadata": dict(metadata or {})}
        npz.validate_header(self.path, json.loads(json.dumps(header)))
        raw = json.dumps(header).encode()
        fields = [pa.field("time", pa.float64())]
        arrow_of = {"f": pa.float64(), "i": pa.int64(), "b": pa.bool_()}
        for nm, spec in self._specs.items():
            for col in parquet._columns(nm, len(spec["components"]), tuple(spec["components"]), 2):
                fields.append(pa.field(col, arrow_of[np.dtype(spec["dtype"]).kind]))
        self._schema = pa.schema(fields, metadata={b"inertia": raw, b"inertia.sha256":
                                                   hashlib.sha256(raw).hexdigest().encode()})
        self._ctx = atomic_write(self.path, "wb")
        self._fh = self._ctx.__enter__()
        self._writer = pq.ParquetWriter(self._fh, self._schema, write_page_checksum=True)
        self._written = 0

    def write(self, time: ArrayLike, data: Mapping[str, ArrayLike]) -> None:
        """Append ``time`` ``(k,)`` s and ``{channel: (k, width)}`` (every channel, in the declared units)."""
        t = np.ascontiguousarray(time, dtype=np.float64)
        cols = {"time": self._pa.array(t)}
        for nm, spec in self._specs.items():
            if nm not in data:
                raise ValidationError(f"chunk has no channel {nm!r}; every chunk holds every channel")
            a = np.asarray(data[nm], dtype=spec["dtype"])
            if a.shape != (t.size, len(spec["components"])):
                raise ValidationError(f"channel {nm!r}: chunk of shape {a.shape}, expected "
                                      f"({t.size}, {len(spec['components'])})")
            for k, col in enumerate(parquet._columns(nm, a.shape[1], tuple(spec["components"]), 2)):
                cols[col] = self._pa.array(np.ascontiguousarray(a[:, k]))
        if self._written + t.size > self.n:
            raise ValidationError(f"more than the declared {self.n} samples written")
        self._writer.write_table(self._pa.table(cols, schema=self._schema))
        self._written += t.size

    def close(self) -> None:
        """Finish the file (it must hold the declared ``n`` samples)."""
        self._writer.close()
        if self._written != self.n:
            exc = ValidationError(f"{self._written} samples written, the header declares {self.n}")
            self._ctx.__exit__(type(exc), exc, None)
            raise exc
        self._ctx.__exit__(None, None, None)

    def __enter__(self) -> ChunkWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is None:
            self.close()
        else:
            self._writer.close()
            self._ctx.__exit__(exc_type, exc, tb)
