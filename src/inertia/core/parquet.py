"""Parquet persistence of a :class:`~inertia.core.stream.SensorStream`'s parts (optional: needs ``pyarrow``).

Layout: one column ``time`` and one column per channel component (``"<channel>[<component>]"``, or the bare
channel name for a scalar channel); the stream header (units, frames, kinds, intervals, metadata) is stored as
JSON in the schema metadata under ``b"inertia"``, with its SHA-256 under ``b"inertia.sha256"``. Readable by any
Parquet tool; lossless through inertia.

Reading validates before converting any data: the header JSON against the schema shared with ``.npz``
(:func:`inertia.core.npz.validate_header`) and its checksum, the column names and Arrow types (``time`` float64,
channel columns of the channel's dtype, no nulls) and the row count against the declared shapes. Data pages are
written with CRCs and verified on reading, so a flipped byte is refused rather than loaded as different data.
"""

from __future__ import annotations

import hashlib
import json
from os import PathLike
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from inertia.core import npz
from inertia.core.atomic import atomic_write
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.npzsafe import parse_json
from inertia.core.parts import StreamLike, StreamParts

_HEADER_KEY = b"inertia"
_DIGEST_KEY = b"inertia.sha256"


def _pyarrow() -> tuple[Any, Any]:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:  # pragma: no cover - depends on the environment
        raise ValidationError("Parquet needs pyarrow: pip install 'inertia[parquet]', or save to .npz") from None
    return pa, pq


def _fail(path: Path, reason: str, field: str | None = None) -> NoReturn:
    raise FileFormatError(path, reason, field=field)


def _columns(name: str, width: int, comps: tuple[str, ...], ndim: int) -> list[str]:
    if ndim == 1:
        return [name]
    return [f"{name}[{c}]" for c in (comps or [str(i) for i in range(width)])]


def write(stream: StreamLike, path: str | PathLike[str]) -> Path:
    """Write ``stream`` (a ``SensorStream`` or its parts) to ``path`` as Parquet atomically (see
    :mod:`inertia.core.atomic`)."""
    pa, pq = _pyarrow()
    path = Path(path)
    cols = {"time": stream.time}
    for nm, ch in stream.channels.items():
        data = ch.data
        for k, col in enumerate(_columns(nm, ch.width, ch.components, data.ndim)):
            if col in cols:
                raise ValidationError(f"channel {nm!r} repeats component names {list(ch.components)}: Parquet needs "
                                      "one column per component; rename them or save to .npz")
            cols[col] = data if data.ndim == 1 else data[:, k]
    table = pa.table({k: pa.array(np.ascontiguousarray(v)) for k, v in cols.items()})
    header = json.dumps(npz.stream_header(stream)).encode()
    table = table.replace_schema_metadata({_HEADER_KEY: header,
                                           _DIGEST_KEY: hashlib.sha256(header).hexdigest().encode()})
    with atomic_write(path, "wb") as fh:
        pq.write_table(table, fh, write_page_checksum=True)
    return path


def _header(path: Path, meta: dict[bytes, bytes]) -> npz.StreamHeader:
    if _HEADER_KEY not in meta:
        _fail(path, "Parquet file has no inertia header; read generic tables with inertia.io.tabular",
              "schema metadata")
    raw = meta[_HEADER_KEY]
    digest = meta.get(_DIGEST_KEY)  # absent in files written before it was added
    if digest is not None and digest != hashlib.sha256(raw).hexdigest().encode():
        _fail(path, "the inertia header does not match its SHA-256 (the file is damaged)", "inertia")
    if len(raw) > npz._MAX_JSON_BYTES:
        _fail(path, f"the inertia header has {len(raw)} bytes (at most {npz._MAX_JSON_BYTES})", "inertia")
    return npz.validate_header(path, parse_json(path, raw, field="inertia", what="the inertia header"))


def _expected_columns(path: Path, header: npz.StreamHeader) -> dict[str, tuple[str, np.dtype[Any]]]:
    """Column name -> (channel name, numpy dtype) for every column the header implies, ``time`` first."""
    out: dict[str, tuple[str, np.dtype[Any]]] = {"time": ("time", np.dtype(np.float64))}
    for nm, spec in header.channels.items():
        width = spec.shape[1] if len(spec.shape) == 2 else 1
        for col in _columns(nm, width, spec.components, len(spec.shape)):
            if col in out:
                _fail(path, "two columns of this name (repeated component names)", nm)
            out[col] = (nm, spec.dtype)
    return out


def _check_schema(path: Path, pa: Any, schema: Any, header: npz.StreamHeader, n_rows: int) -> list[str]:
    expected = _expected_columns(path, header)
    names = list(schema.names)
    if len(set(names)) != len(names):
        dup = next(c for c in names if names.count(c) > 1)
        _fail(path, "the table has this column twice", dup)
    extra = [c for c in names if c not in expected]
    if extra:
        _fail(path, f"unexpected column (the header implies {len(expected)} columns: time and the channels'): "
                    "not read", extra[0])
    arrow_of = {"f": pa.float64(), "i": pa.int64(), "b": pa.bool_()}
    for col, (nm, dtype) in expected.items():
        if col not in names:
            _fail(path, "missing column", col)
        want = arrow_of[dtype.kind]
        got = schema.field(col).type
        if got != want:
            of = "" if col == "time" else f" (channel {nm!r}, kind {header.channels[nm].kind})"
            _fail(path, f"column {col!r} has Arrow type {got}, expected {want}{of}", col)
    if header.n is not None and n_rows != header.n:
        _fail(path, f"the table has {n_rows} rows, the header declares {header.n} samples", "channels")
    if n_rows * 8 * len(expected) > npz.memory_limit():
        _fail(path, f"the table declares {n_rows} rows x {len(expected)} columns, more than this machine's limit "
                    f"of {npz.memory_limit()} bytes: refused before reading", "time")
    return list(expected)


def read(path: str | PathLike[str]) -> StreamParts:
    """The parts of a stream written by :func:`write` (``SensorStream.load`` assembles them); validated before any
    data is converted (see the module docstring)."""
    pa, pq = _pyarrow()
    path = npz.check_regular_file(path)
    try:
        pf = pq.ParquetFile(path, page_checksum_verification=True)
    except FileNotFoundError:
        _fail(path, "no such file (cannot read it)")
    except Exception as exc:  # pyarrow raises several unrelated types for a corrupt file
        _fail(path, f"not a readable Parquet file: {exc}")
    try:
        try:
            schema = pf.schema_arrow
            n_rows = pf.metadata.num_rows
        except Exception as exc:  # a damaged footer
            _fail(path, f"not a readable Parquet file: {exc}")
        header = _header(path, dict(schema.metadata or {}))
        columns = _check_schema(path, pa, schema, header, n_rows)
        try:
            table = pf.read(columns=columns)
        except Exception as exc:  # damaged pages: pyarrow raises OSError, ArrowInvalid, ...
            _fail(path, f"damaged Parquet data: {exc}")
    finally:
        pf.close()
    if table.num_rows != n_rows:
        _fail(path, f"the table holds {table.num_rows} rows, its footer declares {n_rows}", "time")
    arrays = {}
    for col in columns:
        column = table.column(col)
        if column.null_count:
            _fail(path, f"{column.null_count} null values (inertia writes missing samples as NaN)", col)
        arrays[col] = column.to_numpy(zero_copy_only=False)
    datas = []
    for nm, spec in header.channels.items():
        width = spec.shape[1] if len(spec.shape) == 2 else 1
        cols = _columns(nm, width, spec.components, len(spec.shape))
        if len(spec.shape) == 1:
            data = arrays[cols[0]]
        else:
            data = np.empty(spec.shape, dtype=spec.dtype)
            for k, col in enumerate(cols):
                data[:, k] = arrays[col]
        datas.append(np.asarray(data, dtype=spec.dtype))
    return npz.build_parts(path, header, arrays["time"], datas)
