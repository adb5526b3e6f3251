"""The inertia stream file: the header schema shared by ``.npz`` and ``.parquet``, and the ``.npz`` layout.

A stream file holds a JSON *header* (format, version, rate, one spec per channel with unit, frame, components,
kind, dtype and shape, the intervals and the metadata) beside the arrays. Reading is validated from the outside in,
and no data is read before everything that describes it agrees:

1. the header is parsed and checked by :func:`validate_header` (the one schema check of both formats), including
   a bound on the total size it declares (:func:`memory_limit`);
2. in an ``.npz``, the zip central directory must list exactly the members the header names (``header``, ``time``,
   ``ch0`` ... ``chN-1``); each member's ``.npy`` header (checked by :mod:`inertia.core.npzsafe`: size-bounded, no
   pickle, numeric dtypes only, agreeing with the zip directory's sizes, within the deflate ratio and the memory
   bound) must agree with the JSON header;
3. only then is data read, each member to its end so that the zip CRC-32 is checked (a flipped byte is refused,
   never loaded as different data).

Every failure is a :class:`~inertia.core.errors.FileFormatError` naming the file, the field (channel, member or
header key) and what was expected. :func:`memory_limit` and :func:`check_regular_file` are those of
:mod:`inertia.core.npzsafe`, re-exported here.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
from numpy.typing import NDArray

from inertia.core import units
from inertia.core.atomic import atomic_write
from inertia.core.channels import KIND_DTYPES, KINDS, NAME_RE, Channel
from inertia.core.errors import FileFormatError, InertiaWarning, ValidationError
from inertia.core.intervals import Interval
from inertia.core.npzsafe import MAX_JSON_BYTES, Member, NpzArchive, check_regular_file, memory_limit, open_npz
from inertia.core.parts import StreamLike, StreamParts, check_regular
from inertia.core.results import to_jsonable

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "ChannelSpec",
    "StreamHeader",
    "build_parts",
    "check_time",
    "memory_limit",
    "check_regular_file",
    "read",
    "stream_header",
    "validate_header",
    "write",
]

FORMAT = "inertia.SensorStream"
FORMAT_VERSION = 1

_HEADER_KEYS = ("format", "version", "rate", "channels", "intervals", "metadata")
_SPEC_KEYS = ("unit", "frame", "components", "kind", "dtype", "shape")
_MAX_JSON_BYTES = MAX_JSON_BYTES  # also the Parquet header bound (inertia.core.parquet)


@dataclass(frozen=True)
class ChannelSpec:
    """A channel as the header declares it (validated): its shape is ``(n,)`` or ``(n, k)``."""

    unit: str
    frame: str
    components: tuple[str, ...]
    kind: str
    dtype: np.dtype[Any]
    shape: tuple[int, ...]

    @property
    def nbytes(self) -> int:
        """Size of the declared data in bytes (a Python int: no overflow)."""
        return math.prod(self.shape) * self.dtype.itemsize


@dataclass(frozen=True)
class StreamHeader:
    """A validated stream-file header; ``n`` is the number of samples the channels declare (None: no channels)."""

    rate: float | None
    channels: dict[str, ChannelSpec]
    intervals: list[Interval]
    metadata: dict[str, Any]
    n: int | None


def _fail(path: Path | None, reason: str, field: str | None = None) -> NoReturn:
    raise FileFormatError(path, reason, field=field)


# ---- header ---------------------------------------------------------------------------------------------------
def stream_header(stream: StreamLike) -> dict[str, Any]:
    """The JSON header of ``stream`` (a ``SensorStream`` or its :class:`~inertia.core.parts.StreamParts`; what
    :func:`validate_header` accepts back)."""
    return {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "rate": stream.rate,
        "channels": {nm: {"unit": c.unit, "frame": c.frame, "components": list(c.components), "kind": c.kind,
                          "dtype": c.data.dtype.str, "shape": list(c.data.shape)}
                     for nm, c in stream.channels.items()},
        "intervals": [i.to_dict() for i in stream.intervals],
        "metadata": to_jsonable(stream.metadata),
    }


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v: Any) -> bool:
    """A JSON number that is a finite float64 (JSON integers may be arbitrarily large)."""
    if not isinstance(v, int | float) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


def _check_keys(path: Path | None, obj: Mapping[str, Any], keys: Sequence[str], field: str) -> None:
    missing = [k for k in keys if k not in obj]
    if missing:
        _fail(path, f"the header has no {missing[0]!r} (expected keys: {', '.join(keys)})", field)
    extra = sorted(set(obj) - set(keys))
    if extra:
        _fail(path, f"unexpected header key {extra[0]!r} (expected keys: {', '.join(keys)})", field)


def _channel_spec(path: Path | None, name: Any, spec: Any) -> ChannelSpec:
    if not isinstance(name, str) or not NAME_RE.match(name):
        _fail(path, f"channel name {name!r} must be '<sensor>.<quantity>' (letters, digits, '_' or '-')", "channels")
    if not isinstance(spec, dict):
        _fail(path, f"a channel spec must be a JSON object, got {type(spec).__name__}", name)
    _check_keys(path, spec, _SPEC_KEYS, name)
    kind = spec["kind"]
    if kind not in KINDS:
        _fail(path, f"kind {kind!r} is not one of {', '.join(KINDS)}", name)
    unit = spec["unit"]
    if not isinstance(unit, str):
        _fail(path, f"unit must be a string, got {unit!r}", name)
    try:
        unit = units.normalize_unit(unit)
    except ValidationError as exc:
        _fail(path, f"unit: {exc}", name)
    frame = spec["frame"]
    if not isinstance(frame, str) or not frame:
        _fail(path, f"frame must be a non-empty string, got {frame!r}", name)
    comps = spec["components"]
    if not isinstance(comps, list) or not all(isinstance(c, str) for c in comps):
        _fail(path, f"components must be a list of strings, got {comps!r}", name)
    expected = KIND_DTYPES.get(kind, np.dtype(np.float64))
    dtype = _dtype(path, spec["dtype"], name)
    if dtype.kind != expected.kind or dtype.itemsize != expected.itemsize:
        _fail(path, f"dtype {spec['dtype']!r} does not fit kind {kind!r} (expected {expected.name})", name)
    shape = spec["shape"]
    if (not isinstance(shape, list) or len(shape) not in (1, 2) or not all(_is_int(d) and d >= 0 for d in shape)):
        _fail(path, f"shape must be [n] or [n, k] with non-negative integers, got {shape!r}", name)
    if len(shape) == 1 and comps:
        _fail(path, f"a scalar channel (shape [n]) has no components, got {comps!r}", name)
    if len(shape) == 2 and comps and len(comps) != shape[1]:
        _fail(path, f"{len(comps)} components for a channel of width {shape[1]}", name)
    return ChannelSpec(unit, frame, tuple(comps), kind, dtype, tuple(shape))


def _dtype(path: Path | None, descr: Any, field: str) -> np.dtype[Any]:
    if not isinstance(descr, str) or len(descr) > 8:
        _fail(path, f"dtype must be a short numpy type string such as '<f8', got {descr!r}", field)
    try:
        return np.dtype(descr)
    except (TypeError, ValueError, SyntaxError):
        _fail(path, f"dtype {descr!r} is not a numpy type", field)


def _interval(path: Path | None, k: int, d: Any) -> Interval:
    field = f"intervals[{k}]"
    if not isinstance(d, dict):
        _fail(path, f"an interval must be a JSON object, got {type(d).__name__}", field)
    for key in ("start", "stop"):
        if not _is_number(d.get(key)):
            _fail(path, f"{key} must be a finite number of seconds, got {d.get(key)!r}", field)
    for key in ("label", "track"):
        if not isinstance(d.get(key, ""), str):
            _fail(path, f"{key} must be a string, got {d.get(key)!r}", field)
    if not isinstance(d.get("attrs", {}), dict):
        _fail(path, f"attrs must be a JSON object, got {d.get('attrs')!r}", field)
    if "label" not in d:
        _fail(path, "an interval needs a label", field)
    try:
        return Interval.from_dict(d)
    except ValidationError as exc:
        _fail(path, str(exc), field)


def validate_header(path: str | PathLike[str] | None, header: Any) -> StreamHeader:
    """Check a parsed JSON stream header before any data is read; the shared schema of ``.npz`` and ``.parquet``.

    Parameters
    ----------
    path : the file the header comes from (named in errors).
    header : the parsed JSON object.

    Returns
    -------
    StreamHeader
        The header with units normalised, dtypes parsed, intervals built and the sample count ``n``.

    Raises
    ------
    FileFormatError
        Naming the field (header key, channel name, ``intervals[k]``) and what was expected; also when the data it
        declares would exceed :func:`memory_limit`.
    """
    p = None if path is None else Path(path)
    if not isinstance(header, dict):
        _fail(p, f"the header must be a JSON object, got {type(header).__name__}", "header")
    if header.get("format") != FORMAT:
        _fail(p, f"not an inertia stream header (format {header.get('format')!r}, expected {FORMAT!r})", "format")
    version = header.get("version")
    if not _is_int(version) or not 1 <= version <= FORMAT_VERSION:
        _fail(p, f"unsupported format version {version!r} (this inertia reads 1 to {FORMAT_VERSION})", "version")
    _check_keys(p, header, _HEADER_KEYS, "header")
    rate = header["rate"]
    if rate is not None and not (_is_number(rate) and rate > 0):
        _fail(p, f"rate must be null or a positive number of Hz, got {rate!r}", "rate")
    channels = header["channels"]
    if not isinstance(channels, dict):
        _fail(p, f"channels must be a JSON object, got {type(channels).__name__}", "channels")
    specs = {nm: _channel_spec(p, nm, spec) for nm, spec in channels.items()}
    n = None
    for nm, spec in specs.items():
        if n is None:
            n = spec.shape[0]
        elif spec.shape[0] != n:
            _fail(p, f"declares {spec.shape[0]} samples, the channels before it {n}", nm)
    total = sum(s.nbytes for s in specs.values()) + (n or 0) * 8
    if total > memory_limit():
        _fail(p, f"the header declares {total} bytes of data, more than this machine's limit of "
                 f"{memory_limit()} bytes (half its memory): refused before reading", "channels")
    intervals = header["intervals"]
    if not isinstance(intervals, list):
        _fail(p, f"intervals must be a JSON list, got {type(intervals).__name__}", "intervals")
    ivs = [_interval(p, k, d) for k, d in enumerate(intervals)]
    metadata = header["metadata"]
    if not isinstance(metadata, dict):
        _fail(p, f"metadata must be a JSON object, got {type(metadata).__name__}", "metadata")
    return StreamHeader(None if rate is None else float(rate), specs, ivs, metadata, n)


def check_time(path: str | PathLike[str] | None, time: NDArray[Any], n: int | None) -> None:
    """Check the time array read from a file: float64, 1-D, ``n`` samples, finite, strictly increasing."""
    p = None if path is None else Path(path)
    if time.dtype.kind != "f" or time.dtype.itemsize != 8 or time.ndim != 1:
        _fail(p, f"time must be a 1-D float64 array, got {time.dtype} of shape {time.shape}", "time")
    if n is not None and time.size != n:
        _fail(p, f"time has {time.size} samples but the channels declare {n}", "time")
    bad = np.flatnonzero(~np.isfinite(time))
    if bad.size:
        _fail(p, f"time must be finite; sample {int(bad[0])} is {time[bad[0]]}", "time")
    if time.size > 1:
        back = np.flatnonzero(np.diff(time) <= 0)
        if back.size:
            k = int(back[0]) + 1
            _fail(p, f"time must be strictly increasing; sample {k} ({time[k]!r}) follows {time[k - 1]!r}", "time")


def build_parts(path: str | PathLike[str] | None, header: StreamHeader, time: NDArray[Any],
                datas: Sequence[NDArray[Any]]) -> StreamParts:
    """The stream parts of a validated header, its time and one array per channel (in header order, declared
    shapes), checked as the stream's constructor will check them, so that
    :meth:`SensorStream.from_parts <inertia.core.stream.SensorStream.from_parts>` accepts them; every failure is a
    :class:`~inertia.core.errors.FileFormatError` naming the file and the field."""
    p = None if path is None else Path(path)
    check_time(p, time, header.n)
    chans = {}
    for (nm, spec), data in zip(header.channels.items(), datas, strict=True):
        if data.shape != spec.shape or data.dtype.kind != spec.dtype.kind:
            _fail(p, f"data of shape {data.shape} ({data.dtype}), header declares {spec.shape} ({spec.dtype})", nm)
        try:
            chans[nm] = Channel(data, spec.unit, spec.frame, spec.components, spec.kind)
        except ValidationError as exc:
            _fail(p, str(exc), nm)
    _warn_impossible(p, chans)
    if header.rate is not None:
        try:
            check_regular(np.asarray(time, dtype=np.float64), header.rate)
        except ValidationError as exc:
            _fail(p, str(exc), "rate")
    return StreamParts(time, chans, header.rate, header.intervals, header.metadata)


def _warn_impossible(path: Path | None, chans: Mapping[str, Channel]) -> None:
    """Stream files are lossless: values that no measurement can be (``inf``, beyond
    :func:`inertia.core.units.physical_limit`) are kept as they were saved, with one :class:`InertiaWarning`
    naming the channels and the first such sample of each (a foreign reader refuses them: ``inertia.io._checks``).
    No quirk note is added, so that a load returns exactly the stream that was saved."""
    found = {nm: hit for nm, ch in chans.items() if (hit := units.first_impossible(ch.data, ch.unit)) is not None}
    if found:
        listed = ", ".join(f"{nm} sample {r} = {v:.6g} {chans[nm].unit}"
                           for nm, (r, _, v) in list(found.items())[:8])
        warnings.warn(f"{path}: values no measurement can be (inf, or beyond the unit's physical range) kept as "
                      f"saved in {len(found)} channel(s): {listed}", InertiaWarning, stacklevel=4)


# ---- .npz ------------------------------------------------------------------------------------------------------
def write(stream: StreamLike, path: str | PathLike[str]) -> Path:
    """Write ``stream`` (a ``SensorStream`` or its parts) to ``path`` as a compressed ``.npz`` atomically (see
    :mod:`inertia.core.atomic`)."""
    path = Path(path)
    arrays = {"header": np.frombuffer(json.dumps(stream_header(stream)).encode(), dtype=np.uint8),
              "time": stream.time}
    arrays.update({f"ch{k}": c.data for k, c in enumerate(stream.channels.values())})
    with atomic_write(path, "wb") as fh:
        np.savez_compressed(fh, **arrays)
    return path


def _read_archive(z: NpzArchive) -> StreamParts:
    path = z.path
    if "header.npy" not in z.entries:
        _fail(path, "not an inertia stream file: the .npz has no header member "
                    f"(members: {', '.join(z.entries[:5]) or 'none'})", "header")
    header = validate_header(path, z.read_json("header"))
    names = ["time", *(f"ch{k}" for k in range(len(header.channels)))]
    unexpected = sorted(set(z.entries) - {"header.npy", *(f"{nm}.npy" for nm in names)})
    if unexpected:
        _fail(path, f"unexpected member (the header names {', '.join(names)}): not read", unexpected[0])
    for nm in names:
        if nm not in z:
            _fail(path, "member missing", nm)
    fields = dict(zip(names, ["time", *header.channels], strict=True))  # errors name the channel, not "ch3"
    members = {nm: z.member(nm, field=fields[nm]) for nm in names}
    _check_members(path, header, members)
    time = z.read(members["time"])
    check_time(path, time, header.n)
    datas = [z.read(members[f"ch{k}"]) for k in range(len(header.channels))]
    return build_parts(path, header, time, datas)


def _check_members(path: Path, header: StreamHeader, members: Mapping[str, Member]) -> None:
    t = members["time"]
    if len(t.shape) != 1 or t.dtype.kind != "f" or t.dtype.itemsize != 8:
        _fail(path, f"time must be a 1-D float64 array, the member holds {t.dtype} of shape {t.shape}", "time")
    if header.n is not None and t.shape[0] != header.n:
        _fail(path, f"time has {t.shape[0]} samples, the channels declare {header.n}", "time")
    for k, (nm, spec) in enumerate(header.channels.items()):
        m = members[f"ch{k}"]
        if m.shape != spec.shape or m.dtype.kind != spec.dtype.kind or m.dtype.itemsize != spec.dtype.itemsize:
            _fail(path, f"member ch{k} holds {m.dtype} of shape {m.shape}, the header declares {spec.dtype} of "
                        f"shape {spec.shape}", nm)


def read(path: str | PathLike[str]) -> StreamParts:
    """The parts of a stream written by :func:`write` (``SensorStream.load`` assembles them); validated before any
    data is read (see the module docstring)."""
    with open_npz(path, what="an inertia stream file") as z:
        return _read_archive(z)
