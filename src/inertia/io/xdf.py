"""Reader for XDF files (Lab Streaming Layer recordings, ``.xdf`` and gzip-compressed ``.xdfz``) through pyxdf.

:func:`read_xdf` returns a :class:`~inertia.core.recording.Recording` with one :class:`SensorStream` per XDF
stream, keyed by the stream name (made a valid channel prefix: characters other than letters, digits, ``_`` and
``-`` become ``_``; a clash gets ``_<stream id>``).

Time
    pyxdf's defaults are applied, as pyxdf documents them: clock offsets are applied (``synchronize_clocks=True``,
    with clock-reset handling) so every stream is on the recording computer's LSL clock (s), and the time stamps
    of regular streams are dejittered (``dejitter_timestamps=True``: a linear fit per segment). Both can be turned
    off. A stream's ``rate`` is its nominal rate when its time stamps lie on that grid (within the container's
    tolerance); otherwise ``rate=None`` (irregular), with ``nominal_srate`` and pyxdf's ``effective_srate`` in
    the metadata.

Numeric streams
    The channels of the stream header's ``desc/channels/channel`` entries are grouped by their ``type`` (one
    :class:`Channel` per run of channels of the same type, named ``"<stream>.<type>"``, e.g. ``"imu.acc"``); a
    stream without channel types gives one channel ``"<stream>.<quantity>"`` from the stream type
    (``Accelerometer`` -> ``acc``, ``Gyroscope`` -> ``gyr``, ``Magnetometer`` -> ``mag``, ``Quaternion`` ->
    ``quat``, otherwise ``data``). Units the header states are converted to SI; a unit inertia does not know, or no
    unit, gives ``"a.u."`` (the original unit strings are in ``metadata["units_in_file"]``). Quaternion channels
    are ``[w, x, y, z]``: when the channel labels name the components in another order (``x, y, z, w``), the
    columns are reordered once here (``metadata["reordered_quaternions"]`` keeps the file's labels); unlabelled
    quaternions are taken as ``[w, x, y, z]``. Frames: acc/gyr/mag ``"sensor"``, quat/pos ``"world"`` (XDF states
    no frame; check what the recording's world is).

String (marker) streams
    Each marker becomes an instant :class:`Interval` (``start == stop``) on track ``"marker"`` with the marker
    text as label, and the stream gets a ``"<stream>.marker"`` channel (kind ``label``) whose codes index
    ``metadata["marker_labels"]``, at the distinct marker times; markers sharing a time stamp are joined with
    ``" | "`` in that channel (each keeps its own interval).

Validation
    With ``strict=True`` (default) the chunk structure is checked in Python before pyxdf sees the file (magic,
    chunk lengths, tags, stream headers, every sample of every Samples chunk): pyxdf tolerates corruption by
    logging an error and skipping to the next boundary chunk, which would hide a damaged file. A problem is a
    :class:`FileFormatError` naming the byte offset and the chunk/stream. ``strict=False`` lets pyxdf recover what
    it can and turns each error it logs into an :class:`InertiaWarning` (recorded in ``metadata["quirks"]``;
    everything pyxdf logs at warning level or above is in the recording's ``metadata["pyxdf_log"]``).
"""

from __future__ import annotations

import gzip
import logging
import re
import struct
import xml.etree.ElementTree as ET
from collections.abc import Callable
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from inertia.core import units
from inertia.core.errors import FileFormatError, UnitError, ValidationError
from inertia.core.recording import Recording
from inertia.core.stream import Channel, Interval, SensorStream
from inertia.io._checks import check_channels
from inertia.io._quirks import Quirks, drop_repeated_times
from inertia.io._sniff import head_bytes, read_bytes

__all__ = ["can_read", "check_xdf_structure", "read_xdf"]

_MAGIC = b"XDF:"
_FORMATS = {"float32": 4, "double64": 8, "int8": 1, "int16": 2, "int32": 4, "int64": 8, "string": 0}
_KIND_WORDS: list[tuple[str, tuple[str, ...]]] = [
    ("acc", ("acc", "accelerometer", "acceleration", "accelerations")),
    ("gyr", ("gyr", "gyro", "gyroscope", "angularvelocity", "angular_velocity", "rateofturn")),
    ("mag", ("mag", "magnetometer", "magneticfield", "magnetic_field")),
    ("quat", ("quat", "quaternion", "orientation", "orientationquaternion")),
    ("pos", ("pos", "position", "mocap", "marker_position")),
]
_FRAME_OF_KIND = {"acc": "sensor", "gyr": "sensor", "mag": "sensor", "quat": "world", "pos": "world"}


# ---- sniff ------------------------------------------------------------------------------------------------------
def can_read(path: Path) -> bool:
    """True for a file starting with the XDF magic ``XDF:`` (also inside gzip for ``.xdfz``). Never raises."""
    try:
        head = head_bytes(path, 4)
        if head is None:
            return False
        if head == _MAGIC:
            return True
        if head[:2] == b"\x1f\x8b":
            with gzip.open(path, "rb") as gz:
                return gz.read(4) == _MAGIC
        return False
    except Exception:
        return False


# ---- structural check -------------------------------------------------------------------------------------------
class _Bad(Exception):
    def __init__(self, reason: str, field: str | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.field = field


def _varlen(data: bytes, pos: int, end: int, what: str) -> tuple[int, int]:
    if pos >= end:
        raise _Bad(f"truncated {what} at byte {pos}")
    width = data[pos]
    if width not in (1, 4, 8):
        raise _Bad(f"{what} at byte {pos} has length width {width} (expected 1, 4 or 8)")
    if pos + 1 + width > end:
        raise _Bad(f"truncated {what} at byte {pos}")
    value = int.from_bytes(data[pos + 1:pos + 1 + width], "little")
    return value, pos + 1 + width


def _xml(raw: bytes, where: str) -> ET.Element:
    try:
        return ET.fromstring(raw.decode("utf-8"))
    except (ET.ParseError, UnicodeDecodeError, ValueError) as exc:
        raise _Bad(f"{where}: invalid XML ({exc})") from None


def check_xdf_structure(data: bytes) -> dict[int, dict[str, Any]]:
    """Check the chunk structure of XDF bytes (uncompressed); return ``{stream id: header facts}``.

    Raises :class:`_Bad` (converted to :class:`FileFormatError` by :func:`read_xdf`) with the byte offset of the
    first problem.
    """
    if data[:4] != _MAGIC:
        raise _Bad(f"missing the XDF magic 'XDF:' (found {data[:4]!r})", "magic")
    size = len(data)
    pos = 4
    streams: dict[int, dict[str, Any]] = {}
    n_chunk = 0
    while pos < size:
        n_chunk += 1
        start = pos
        length, pos = _varlen(data, pos, size, f"chunk {n_chunk} length")
        if length < 2:
            raise _Bad(f"chunk {n_chunk} at byte {start} has length {length} (at least 2 for the tag)")
        end = pos + length
        if end > size:
            raise _Bad(f"chunk {n_chunk} at byte {start} declares {length} bytes but only {size - pos} remain "
                       "(truncated file?)")
        tag = struct.unpack_from("<H", data, pos)[0]
        body = pos + 2
        if n_chunk == 1 and tag != 1:
            raise _Bad(f"the first chunk must be the FileHeader (tag 1), found tag {tag}", "FileHeader")
        if tag == 1:
            _xml(data[body:end], f"FileHeader chunk at byte {start}")
        elif tag == 5:
            if end - body != 16:
                raise _Bad(f"Boundary chunk at byte {start} has {end - body} bytes (expected 16)")
        elif tag in (2, 3, 4, 6):
            if end - body < 4:
                raise _Bad(f"chunk {n_chunk} (tag {tag}) at byte {start} is too short for a stream id")
            sid = struct.unpack_from("<I", data, body)[0]
            body += 4
            if tag == 2:
                if sid in streams:
                    raise _Bad(f"stream {sid} has a second StreamHeader at byte {start}", f"stream {sid}")
                root = _xml(data[body:end], f"StreamHeader of stream {sid} at byte {start}")
                streams[sid] = _stream_header(root, sid)
            elif sid not in streams:
                raise _Bad(f"chunk {n_chunk} (tag {tag}) at byte {start} refers to stream {sid}, which has no "
                           "StreamHeader before it", f"stream {sid}")
            elif tag == 3:
                _samples(data, body, end, streams[sid], start)
            elif tag == 4 and end - body != 16:
                raise _Bad(f"ClockOffset chunk at byte {start} has {end - body} bytes (expected 16)", f"stream {sid}")
            elif tag == 6:
                _xml(data[body:end], f"StreamFooter of stream {sid} at byte {start}")
        else:
            raise _Bad(f"unknown chunk tag {tag} at byte {start} (expected 1-6)")
        pos = end
    if n_chunk == 0:
        raise _Bad("the file holds no chunks (not even a FileHeader)", "FileHeader")
    return streams


def _stream_header(root: ET.Element, sid: int) -> dict[str, Any]:
    def text(name: str) -> str | None:
        el = root.find(name)
        return None if el is None or el.text is None else el.text.strip()

    fmt = text("channel_format")
    if fmt not in _FORMATS:
        raise _Bad(f"stream {sid}: channel_format {fmt!r} is not one of {', '.join(_FORMATS)}",
                   f"stream {sid} channel_format")
    try:
        nch = int(text("channel_count") or "")
    except ValueError:
        raise _Bad(f"stream {sid}: channel_count {text('channel_count')!r} is not an integer",
                   f"stream {sid} channel_count") from None
    if not 0 < nch <= 100_000:
        raise _Bad(f"stream {sid}: channel_count {nch} is out of range", f"stream {sid} channel_count")
    try:
        srate = float(text("nominal_srate") or "0")
    except ValueError:
        raise _Bad(f"stream {sid}: nominal_srate {text('nominal_srate')!r} is not a number",
                   f"stream {sid} nominal_srate") from None
    if not (np.isfinite(srate) and srate >= 0):
        raise _Bad(f"stream {sid}: nominal_srate {srate} must be >= 0", f"stream {sid} nominal_srate")
    lo, hi = units.RATE_RANGE_HZ
    if srate and not lo <= srate <= hi:  # 0 is XDF's irregular stream
        raise _Bad(f"stream {sid}: nominal_srate {srate:g} Hz is outside what a recording can have ({lo:g} to "
                   f"{hi:g} Hz, or 0 for an irregular stream): damaged data?", f"stream {sid} nominal_srate")
    if text("name") is None:  # pyxdf cannot read such a stream either
        raise _Bad(f"stream {sid}: the StreamHeader has no name", f"stream {sid} name")
    return {"format": fmt, "channels": nch, "srate": srate}


def _samples(data: bytes, pos: int, end: int, hdr: dict[str, Any], start: int) -> None:
    n, pos = _varlen(data, pos, end, f"sample count of the Samples chunk at byte {start}")
    nch, item = hdr["channels"], _FORMATS[hdr["format"]]
    min_bytes = 1 + (nch * item if item else nch * 2)
    if n * min_bytes > end - pos:
        raise _Bad(f"Samples chunk at byte {start} declares {n} samples, which cannot fit in {end - pos} bytes")
    for k in range(n):
        if pos >= end:
            raise _Bad(f"Samples chunk at byte {start}: sample {k + 1} of {n} is missing")
        flag = data[pos]
        if flag not in (0, 8):
            raise _Bad(f"Samples chunk at byte {start}: sample {k + 1} has time stamp width {flag} (expected 0 "
                       "or 8)")
        pos += 1 + flag
        if item:
            pos += nch * item
        else:
            for _ in range(nch):
                ln, pos = _varlen(data, pos, end, f"string length in the Samples chunk at byte {start}")
                pos += ln
        if pos > end:
            raise _Bad(f"Samples chunk at byte {start}: sample {k + 1} of {n} runs past the chunk end")
    if pos != end:
        raise _Bad(f"Samples chunk at byte {start}: {end - pos} bytes left after its {n} samples")


# ---- reading ------------------------------------------------------------------------------------------------------
def _first(d: Any, key: str, default: Any = None) -> Any:
    if not isinstance(d, dict):
        return default
    v = d.get(key)
    if isinstance(v, list):
        return v[0] if v else default
    return default if v is None else v


def _safe_name(name: str, fallback: str) -> str:
    s = re.sub(r"[^A-Za-z0-9_\-]", "_", (name or "").strip())
    return s or fallback


def _kind_of(word: str | None) -> str:
    w = re.sub(r"[\s\-]", "", (word or "").lower())
    for kind, words in _KIND_WORDS:
        if w in words:
            return kind
    return "other"


def _channel_descs(info: dict[str, Any], nch: int) -> list[dict[str, str | None]]:
    """label/unit/type of each channel from ``desc/channels/channel`` (all None when absent or miscounted)."""
    channels = _first(_first(info, "desc"), "channels")
    entries = channels.get("channel", []) if isinstance(channels, dict) else []
    out: list[dict[str, str | None]] = []
    for e in entries if isinstance(entries, list) else []:
        out.append({k: (v.strip() if isinstance(v := _first(e, k), str) else None) for k in ("label", "unit", "type")})
    if len(out) != nch:
        return [{"label": None, "unit": None, "type": None} for _ in range(nch)]
    return out


def _unit(unit: str | None) -> tuple[str, float]:
    """(SI unit, factor) for a unit string, or ('a.u.', 1) when absent/unknown."""
    if not unit:
        return "a.u.", 1.0
    try:
        u = units.normalize_unit(unit)
    except UnitError:
        return "a.u.", 1.0
    si = units.si_unit_of(u)
    return si, float(units.convert(1.0, u, si))


def _quat_order(labels: tuple[str, ...]) -> tuple[int, ...] | None:
    """Column indices giving ``[w, x, y, z]`` when the four labels name the components (``"qx"``, ``"Quat_W"``,
    ``"w"`` ...: the last letter), else None (the file's order is taken as ``[w, x, y, z]``)."""
    last = [lb.strip().lower()[-1:] for lb in labels]
    if sorted(last) != ["w", "x", "y", "z"]:
        return None
    return tuple(last.index(c) for c in "wxyz")


def _numeric_stream(path: Path, key: str, s: dict[str, Any], meta: dict[str, Any], quirks: Quirks) -> SensorStream:
    info = s["info"]
    ts = np.asarray(s["time_stamps"], dtype=np.float64)
    values = np.asarray(s["time_series"], dtype=np.float64)
    nch = int(_first(info, "channel_count", "1"))
    values = values.reshape(ts.size, nch) if values.size or ts.size == 0 else values
    descs = _channel_descs(info, nch)
    stype = _first(info, "type", "") or ""
    groups: list[tuple[str, list[int]]] = []
    if any(d["type"] for d in descs):
        for j, d in enumerate(descs):
            q = _safe_name((d["type"] or "data").lower(), "data")
            if groups and groups[-1][0] == q:
                groups[-1][1].append(j)
            else:
                groups.append((q, [j]))
    else:
        kind = _kind_of(stype)
        groups.append((kind if kind != "other" else "data", list(range(nch))))
    chans: dict[str, Channel] = {}
    units_in_file: dict[str, list[str | None]] = {}
    seen: dict[str, int] = {}
    for q, idx in groups:
        seen[q] = seen.get(q, 0) + 1
        name = f"{key}.{q}" if seen[q] == 1 else f"{key}.{q}_{seen[q]}"
        file_units = [descs[j]["unit"] for j in idx]
        uniq = set(file_units)
        unit, factor = _unit(file_units[0]) if len(uniq) == 1 else ("a.u.", 1.0)
        kind = _kind_of(q)
        data = values[:, idx] * factor
        if kind == "quat" and len(idx) != 4:
            kind = "other"
        if kind == "quat":
            unit = "1"
        labels = tuple(descs[j]["label"] or str(j) for j in idx)
        if len(set(labels)) != len(labels):
            labels = tuple(str(j) for j in idx)
        if kind == "quat":
            order = _quat_order(labels)
            if order is not None and order != (0, 1, 2, 3):
                data = data[:, list(order)]
                meta.setdefault("reordered_quaternions", {})[name] = list(labels)
            if order is not None:
                labels = ("w", "x", "y", "z")
        comps = labels if len(idx) > 1 else ()
        chans[name] = Channel(data if len(idx) > 1 else data[:, 0], unit, _FRAME_OF_KIND.get(kind, "none"),
                              comps, kind)
        units_in_file[name] = file_units
    meta["units_in_file"] = units_in_file
    # NaN is how LSL outlets send a missing value: kept and counted; inf or an impossible value is damage
    check_channels(path, chans, missing=True, quirks=quirks, stacklevel=6)
    dup = drop_repeated_times(quirks, ts, field=f"stream {key}", context=f"stream {key}: ",
                              hint="; try dejitter_timestamps/synchronize_clocks settings")
    if dup.size:
        meta["duplicate_time_samples"] = [int(i) for i in dup]
        ts = np.delete(ts, dup)
        chans = {nm: ch.replace(data=np.delete(ch.data, dup, axis=0)) for nm, ch in chans.items()}
    meta["quirks"] = quirks.as_metadata()
    return SensorStream(ts, chans, rate=_rate(ts, meta), metadata=meta)


def _rate(ts: np.ndarray, meta: dict[str, Any]) -> float | None:
    nominal = meta.get("nominal_srate") or 0.0
    if nominal <= 0 or ts.size < 2:
        return None if nominal <= 0 else float(nominal)
    err = float(np.max(np.abs(ts - (ts[0] + np.arange(ts.size) / nominal))))
    if err <= 1e-3 / nominal + 1e-9 * abs(ts[-1]):
        return float(nominal)
    meta["rate_note"] = (f"time stamps are off the nominal {nominal:g} Hz grid by up to {err:.3g} s; "
                         "read as irregular")
    return None


def _marker_stream(path: Path, key: str, s: dict[str, Any], meta: dict[str, Any], quirks: Quirks) -> SensorStream:
    ts = np.asarray(s["time_stamps"], dtype=np.float64)
    texts = [" | ".join(str(v) for v in row) if len(row) != 1 else str(row[0]) for row in s["time_series"]]
    if ts.size and not np.all(np.isfinite(ts)):
        raise FileFormatError(path, "marker time stamps must be finite", field=f"stream {key}")
    order = np.argsort(ts, kind="stable")
    if np.any(np.diff(ts) < 0):
        quirks.note(f"stream {key}: marker time stamps are not in time order; markers sorted by time", stacklevel=5)
    intervals = [Interval(float(ts[i]), float(ts[i]), texts[i], track="marker",
                          attrs={"stream": key, "index": int(i)}) for i in order]
    at_time: dict[float, list[str]] = {}
    for i in order:
        at_time.setdefault(float(ts[i]), []).append(texts[i])
    times = np.array(list(at_time), dtype=np.float64)
    joined = [" | ".join(v) for v in at_time.values()]
    labels = sorted(set(joined))
    codes = np.array([labels.index(j) for j in joined], dtype=np.int64)
    meta["marker_labels"] = labels
    meta["markers"] = len(texts)
    meta["quirks"] = quirks.as_metadata()
    chans = {f"{key}.marker": Channel(codes, "1", "none", kind="label")}
    return SensorStream(times, chans, rate=None, intervals=intervals, metadata=meta)


def _note_unusual(quirks: Quirks, key: str, name: str, s: dict[str, Any], meta: dict[str, Any]) -> None:
    """Warn about and note what a valid file may hold but a user should know: a stream without a name (named
    ``stream<id>``) or without samples (kept, empty). A stream without a nominal rate is XDF's irregular stream
    (marker streams are); it is only described (``metadata["rate_note"]``)."""
    notes = []
    if not name.strip():
        notes.append(f"stream {meta['stream_id']} has no name; called {key!r}")
    if len(s.get("time_stamps", [])) == 0:
        notes.append(f"stream {key!r} holds no samples; kept as an empty stream")
    if not meta["nominal_srate"]:
        meta["rate_note"] = "no nominal rate (an irregular stream in XDF's terms): rate=None"
    for note in notes:
        quirks.note(note, stacklevel=5)


class _Collect(logging.Handler):
    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.records: list[tuple[int, str]] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append((record.levelno, record.getMessage().split("\n", 1)[0]))


def read_xdf(
    path: str | PathLike[str],
    *,
    synchronize_clocks: bool = True,
    dejitter_timestamps: bool = True,
    strict: bool = True,
) -> Recording:
    """Read an XDF file into a :class:`Recording` of one :class:`SensorStream` per XDF stream.

    ``synchronize_clocks`` and ``dejitter_timestamps`` are passed to :func:`pyxdf.load_xdf` (pyxdf's defaults:
    clock offsets applied, regular streams dejittered). See the module docstring for channel naming, units, marker
    streams and what ``strict`` checks. Raises :class:`FileFormatError` for a malformed file or one without streams.
    """
    path = Path(path)
    raw = read_bytes(path)
    try:
        if raw[:2] == b"\x1f\x8b":
            raw = gzip.decompress(raw)
    except (OSError, EOFError, gzip.BadGzipFile) as exc:
        raise FileFormatError(path, f"cannot read the file: {exc}") from None
    except MemoryError:
        raise FileFormatError(path, "corrupt gzip: decompresses to more than fits in memory") from None
    if raw[:4] != _MAGIC:
        raise FileFormatError(path, f"not an XDF file: missing the magic 'XDF:' (found {raw[:4]!r})", field="magic")
    if strict:
        try:
            check_xdf_structure(raw)
        except _Bad as bad:
            raise FileFormatError(path, bad.reason, field=bad.field) from None
    try:
        import pyxdf
    except ImportError:  # pragma: no cover - optional dependency
        raise FileFormatError(path, "reading XDF needs pyxdf (pip install 'inertia[xdf]')") from None
    handler = _Collect()
    log = logging.getLogger("pyxdf.pyxdf")
    log.addHandler(handler)
    try:
        streams, header = pyxdf.load_xdf(str(path), synchronize_clocks=synchronize_clocks,
                                         dejitter_timestamps=dejitter_timestamps)
    except MemoryError:
        raise FileFormatError(path, "corrupt XDF: it declares more data than fits in memory") from None
    except Exception as exc:  # pyxdf raises ValueError, KeyError, struct.error, ParseError, ... on corrupt files
        raise FileFormatError(path, f"pyxdf cannot read the file ({type(exc).__name__}: {exc})") from None
    finally:
        log.removeHandler(handler)
    errors = [m for level, m in handler.records if level >= logging.ERROR]
    quirks = Quirks(path)
    for m in errors:
        quirks.note(f"pyxdf reported: {m}")
    if not streams:
        raise FileFormatError(path, "the file holds no streams")
    out: dict[str, SensorStream] = {}
    for s in streams:
        info = s.get("info", {})
        sid = int(_first(info, "stream_id", len(out)))
        name = str(_first(info, "name", "") or "")
        key = _safe_name(name, f"stream{sid}")
        if key in out:
            key = f"{key}_{sid}"
        fmt = _first(info, "channel_format", "")
        try:
            nominal = float(_first(info, "nominal_srate", 0) or 0)
        except (TypeError, ValueError):
            nominal = 0.0
        meta: dict[str, Any] = {
            "source": str(path), "format": "xdf", "stream_id": sid, "name": name,
            "type": _first(info, "type"), "source_id": _first(info, "source_id"),
            "hostname": _first(info, "hostname"), "channel_format": fmt, "nominal_srate": nominal,
            "effective_srate": float(info.get("effective_srate") or 0.0),
            "clock_offsets": len(s.get("clock_times", []) or []),
            "clock": ("LSL clock of the recording host, clock offsets applied by pyxdf" if synchronize_clocks
                      else "the stream's own LSL clock (clock offsets not applied)"),
            "dejittered": bool(dejitter_timestamps),
        }
        stream_quirks = Quirks(path)
        _note_unusual(stream_quirks, key, name, s, meta)
        reader: Callable[[Path, str, dict[str, Any], dict[str, Any], Quirks], SensorStream]
        reader = _marker_stream if fmt == "string" else _numeric_stream
        try:
            out[key] = reader(path, key, s, meta, stream_quirks)
        except (ValidationError, ValueError, TypeError) as exc:
            if isinstance(exc, FileFormatError):
                raise
            raise FileFormatError(path, f"stream {name!r}: {exc}", field=f"stream {key}") from None
    rec_meta = {"source": str(path), "format": "xdf", "quirks": quirks.as_metadata(),
                "pyxdf_log": [m for _, m in handler.records],
                "clock_sync": {"synchronize_clocks": synchronize_clocks, "dejitter_timestamps": dejitter_timestamps,
                               "handle_clock_resets": True},
                "file_header": {k: _first(header.get("info", {}) if isinstance(header, dict) else {}, k)
                                for k in ("version", "datetime")}}
    return Recording(out, metadata=rec_meta)
