"""Reader for C3D motion-capture files (marker trajectories) through ezc3d.

:func:`read_c3d` returns a :class:`MarkerSet`: marker positions in **metres** (converted from the file's
``POINT:UNITS``, usually ``mm``), in the lab frame the file stores (no axis change; Vicon/Qualisys labs are
usually Z up), NaN where a marker is missing (ezc3d's NaN, or a negative residual). ``MarkerSet.to_stream()``
gives a :class:`SensorStream` with one ``"<label>.pos"`` channel per marker.

Before the file is handed to ezc3d, :func:`check_c3d_structure` walks the header, the parameter section and the
size of the data section in Python. ezc3d 1.7.2 loops (practically forever) on truncated files and crashes the
interpreter (segmentation fault) on some corrupt parameter sections, found by fuzzing it in forked processes and
by changing the type/dimension byte of every parameter of an ezc3d-written file. The check refuses: a header
without the 0x50 magic; parameter entries running past their offsets or the declared parameter blocks;
parameters of undefined groups; ``POINT:USED``/``DATA_START``/``FRAMES`` disagreeing with the header; numeric
parameters ezc3d reads (``POINT:RATE``, ``POINT:SCALE``, ``ANALOG:USED``, ...) with another type or no value;
character parameters with 0 or more than 2 dimensions; >= 3-D parameters with an empty dimension; analog data
without ``ANALOG:SCALE``/``OFFSET`` values for every channel or with ``ANALOG:RATE / POINT:RATE`` off the header's
samples per frame; ``ROTATION:RATIO`` outside 0-1000; and a data section shorter than the header's frames need.
Anything the check or ezc3d refuses is a :class:`FileFormatError` naming the file and the header part or
parameter (``"POINT:UNITS"``). The check rejects only what ezc3d cannot read safely; a valid file from another
writer that trips it is a bug here.
"""

from __future__ import annotations

import math
import re
import struct
from collections.abc import Mapping
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core import units
from inertia.core.errors import FileFormatError, UnitError, ValidationError
from inertia.core.results import ResultMixin
from inertia.core.stream import Channel, SensorStream
from inertia.io._checks import check_rate, check_samples, note_missing
from inertia.io._quirks import Quirks
from inertia.io._sniff import head_bytes, read_bytes

__all__ = ["MarkerSet", "can_read", "check_c3d_structure", "read_c3d"]

_BLOCK = 512
_MAGIC = 0x50
_PROCESSORS = {84: "Intel", 85: "DEC", 86: "MIPS"}
_TYPE_SIZES = {-1: 1, 1: 1, 2: 2, 4: 4}
# parameters ezc3d 1.7.2 reads as numbers: with another data type it crashes or loops (probed by changing the type
# byte of each parameter of an ezc3d-written file), so their types are checked first
_FLOAT_PARAMS = frozenset({"POINT:SCALE", "POINT:RATE", "ANALOG:GEN_SCALE", "ANALOG:SCALE", "ANALOG:RATE",
                           "ROTATION:RATE"})
_INT_PARAMS = frozenset({"POINT:USED", "POINT:DATA_START", "POINT:FRAMES", "ANALOG:USED", "FORCE_PLATFORM:USED",
                         "ROTATION:USED", "ROTATION:DATA_START", "ROTATION:RATIO"})
# integer parameters of equipment this reader does not use that ezc3d reads as well when stored as floats (ezc3d's
# own writer stores FORCE_PLATFORM:USED so): tolerated with a quirk note
_FLOAT_TOLERATED = frozenset({"FORCE_PLATFORM:USED"})


@dataclass(frozen=True, eq=False)
class MarkerSet(ResultMixin):
    """Marker trajectories of one C3D file.

    Attributes
    ----------
    time : ``(n,)`` s, ``(first_frame + i) / rate`` (``first_frame`` 0-based as ezc3d reports it).
    rate : point frame rate, Hz.
    labels : marker labels, in file order (stripped of padding spaces).
    positions : ``(n, n_markers, 3)`` m, lab frame as stored; NaN where the marker is missing.
    metadata : ``source``, ``format`` ``"c3d"``, ``units_in_file``, ``first_frame``, ``processor``, ``quirks``.
    """

    time: NDArray[np.float64]
    rate: float
    labels: tuple[str, ...]
    positions: NDArray[np.float64]
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        pos = np.asarray(self.positions, dtype=np.float64)
        t = np.asarray(self.time, dtype=np.float64)
        if pos.ndim != 3 or pos.shape[2] != 3:
            raise ValidationError(f"positions must have shape (n, n_markers, 3), got {pos.shape}")
        if t.shape != (pos.shape[0],):
            raise ValidationError(f"time has shape {t.shape}, positions have {pos.shape[0]} frames")
        if len(self.labels) != pos.shape[1]:
            raise ValidationError(f"{len(self.labels)} labels for {pos.shape[1]} markers")
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "labels", tuple(str(x) for x in self.labels))
        object.__setattr__(self, "metadata", dict(self.metadata))

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])

    def marker(self, label: str) -> NDArray[np.float64]:
        """Positions ``(n, 3)`` m of marker ``label``."""
        try:
            return self.positions[:, self.labels.index(label)]
        except ValueError:
            raise ValidationError(f"no marker {label!r}; markers: {', '.join(self.labels)}") from None

    def channel_names(self) -> list[str]:
        """The stream channel name of each marker: ``"<label>.pos"`` with characters other than letters, digits,
        ``_`` and ``-`` replaced by ``_`` (``"marker<k>"`` for an empty label; ``_2``, ``_3`` ... on clashes)."""
        names: list[str] = []
        seen: set[str] = set()
        for k, label in enumerate(self.labels):
            base = re.sub(r"[^A-Za-z0-9_\-]", "_", label.strip()) or f"marker{k}"
            name, i = base, 2
            while name in seen:
                name, i = f"{base}_{i}", i + 1
            seen.add(name)
            names.append(f"{name}.pos")
        return names

    def to_stream(self) -> SensorStream:
        """A :class:`SensorStream` at ``rate`` with one ``"<label>.pos"`` channel (kind ``pos``, m, frame
        ``"world"`` = the lab frame as stored) per marker; ``metadata["labels"]`` keeps the original labels."""
        chans = {nm: Channel(self.positions[:, k], "m", "world", kind="pos")
                 for k, nm in enumerate(self.channel_names())}
        meta = {**self.metadata, "labels": list(self.labels)}
        return SensorStream(self.time, chans, rate=self.rate, metadata=meta)


# ---- sniff ------------------------------------------------------------------------------------------------------
def can_read(path: Path) -> bool:
    """True for a file whose first header bytes look like C3D (byte 2 = 0x50, parameter block >= 2). Never raises."""
    head = head_bytes(path, 2)
    return head is not None and len(head) == 2 and head[1] == _MAGIC and head[0] >= 2


# ---- structural check (guards ezc3d) -------------------------------------------------------------------------------
def _float32(raw: bytes, processor: int) -> float:
    """A 32-bit float as the processor type stores it (Intel/MIPS IEEE little/big endian, DEC VAX F-float)."""
    if processor == 86:
        return float(struct.unpack(">f", raw)[0])
    if processor == 85:  # DEC F-float: 16-bit words swapped relative to IEEE little endian, value = IEEE / 4
        return float(struct.unpack("<f", raw[2:4] + raw[0:2])[0]) / 4.0
    return float(struct.unpack("<f", raw)[0])


def check_c3d_structure(data: bytes) -> tuple[str | None, str | None, dict[str, Any]]:
    """Check that ``data`` is a structurally sound C3D file; return ``(problem, field, facts)``.

    ``problem`` is None when the file is sound; otherwise it says what is wrong and ``field`` names the header
    word or parameter. ``facts`` holds what was parsed (processor, points, frames, parameters as
    ``{"GROUP:NAME": (type, dims, raw bytes)}``).
    """
    facts: dict[str, Any] = {}
    size = len(data)
    if size < _BLOCK:
        return f"the 512-byte header is truncated ({size} bytes)", "header", facts
    if data[1] != _MAGIC:
        return f"byte 2 is {data[1]:#x}, expected 0x50 (not a C3D file)", "header", facts
    pblock = data[0]
    pstart = (pblock - 1) * _BLOCK
    if pblock < 2 or pstart + 4 > size:
        return f"parameter section at block {pblock} is outside the file ({size} bytes)", "header", facts
    processor = data[pstart + 3]
    if processor not in _PROCESSORS:
        return f"unknown processor type {processor} (expected 84, 85 or 86)", "parameters", facts
    facts["processor"] = _PROCESSORS[processor]
    e = ">" if processor == 86 else "<"
    nblocks = data[pstart + 2]
    if nblocks == 0:
        return "the parameter section declares 0 blocks", "parameters", facts
    pend = pstart + nblocks * _BLOCK
    if pend > size:
        return (f"the parameter section declares {nblocks} blocks but the file ends {pend - size} bytes "
                "early (truncated?)"), "parameters", facts

    w = struct.unpack_from(e + "12H", data, 0)
    n_points, n_analog_words, first, last = w[1], w[2], w[3], w[4]
    scale = _float32(data[12:16], processor)
    data_start = w[8]
    facts.update(points=n_points, first_frame=first, last_frame=last, data_start=data_start)

    groups: dict[int, str] = {}
    params: dict[tuple[int, str], tuple[int, tuple[int, ...], bytes]] = {}
    pos = pstart + 4
    while pos + 2 <= pend:
        nchar = struct.unpack_from("b", data, pos)[0]
        gid = struct.unpack_from("b", data, pos + 1)[0]
        nchar = abs(nchar)
        if nchar == 0 or gid == 0:
            break
        name_end = pos + 2 + nchar
        if name_end + 2 > pend:
            return f"parameter entry at byte {pos} runs past the parameter section", "parameters", facts
        try:
            name = data[pos + 2:name_end].decode("ascii").strip().upper()
        except UnicodeDecodeError:
            return f"non-ASCII group/parameter name at byte {pos}", "parameters", facts
        offset_pos = name_end
        offset = struct.unpack_from(e + "h", data, offset_pos)[0]
        nxt = offset_pos + offset if offset != 0 else pend
        if offset != 0 and (nxt <= offset_pos or nxt > pend):
            return f"entry {name!r} at byte {pos} points to byte {nxt}, outside the parameter section", \
                "parameters", facts
        body = offset_pos + 2
        if gid < 0:
            if body + 1 > pend or body + 1 + data[body] > nxt:
                return f"group {name!r} at byte {pos}: description runs past the entry", "parameters", facts
            groups[-gid] = name
        else:
            if body + 2 > nxt:
                return f"parameter {name!r} at byte {pos} is truncated", "parameters", facts
            ptype = struct.unpack_from("b", data, body)[0]
            ndims = data[body + 1]
            if ptype not in _TYPE_SIZES:
                return f"parameter {name!r}: unknown data type {ptype}", name, facts
            if ndims > 7:
                return f"parameter {name!r}: {ndims} dimensions (at most 7)", name, facts
            dims = tuple(data[body + 2: body + 2 + ndims])
            dstart = body + 2 + ndims
            dlen = _TYPE_SIZES[ptype] * math.prod(dims)
            if dstart + dlen + 1 > nxt:
                return f"parameter {name!r} at byte {pos}: its data runs past the entry", name, facts
            desc_len = data[dstart + dlen]
            if dstart + dlen + 1 + desc_len > nxt:
                return f"parameter {name!r} at byte {pos}: its description runs past the entry", name, facts
            params[(gid, name)] = (ptype, dims, bytes(data[dstart:dstart + dlen]))
        if offset == 0:
            break
        pos = nxt
    named: dict[str, tuple[int, tuple[int, ...], bytes]] = {}
    for (gid, name), value in params.items():
        if gid not in groups:
            return f"parameter {name!r} belongs to group {gid}, which is not defined", name, facts
        named[f"{groups[gid]}:{name}"] = value
    facts["parameters"] = named
    for key, (ptype, dims, _raw) in named.items():
        # shapes ezc3d 1.7.2 crashes or loops on (probed by changing the dimension count of each parameter)
        if ptype == -1 and not 1 <= len(dims) <= 2:
            return f"{key}: a character parameter needs 1 or 2 dimensions, found {len(dims)}", key, facts
        if ptype != -1 and len(dims) >= 3 and 0 in dims:
            return f"{key}: a {len(dims)}-dimensional parameter with an empty dimension {dims}", key, facts
        if (key in _FLOAT_PARAMS or key in _INT_PARAMS) and key != "ANALOG:SCALE" and math.prod(dims) < 1:
            return f"{key} holds no value (dimensions {dims})", key, facts
        if key in _FLOAT_PARAMS and ptype != 4:
            return f"{key} must be a float parameter (type 4), found type {ptype}", key, facts
        if key in _FLOAT_TOLERATED and ptype == 4 and len(_raw) == 4 * math.prod(dims):
            facts.setdefault("quirks", []).append(f"{key} stored as a float (type 4), not an integer; not used")
            continue
        if key in _INT_PARAMS and ptype not in (1, 2):
            return f"{key} must be an integer parameter (type 1 or 2), found type {ptype}", key, facts

    def ints(key: str) -> list[int] | None:
        if key not in named:
            return None
        ptype, _dims, raw = named[key]
        if ptype == 2:
            return list(struct.unpack(e + f"{len(raw) // 2}h", raw))
        if ptype == 1:
            return list(raw)
        if ptype == 4:
            return [int(_float32(raw[i:i + 4], processor)) for i in range(0, len(raw), 4)]
        return None

    used = ints("POINT:USED")
    if used is not None and used and (used[0] & 0xFFFF) != n_points:
        return f"POINT:USED is {used[0]} but the header says {n_points} points", "POINT:USED", facts
    dstart_par = ints("POINT:DATA_START")
    if dstart_par and (dstart_par[0] & 0xFFFF) != data_start:
        return (f"POINT:DATA_START is {dstart_par[0]} but the header says block {data_start}",
                "POINT:DATA_START", facts)
    n_frames = last - first + 1 if last >= first else 0
    frames_par = ints("POINT:FRAMES")
    if frames_par and frames_par[0] & 0xFFFF not in (n_frames & 0xFFFF, 0) and last != 65535:
        return f"POINT:FRAMES is {frames_par[0]} but the header gives {n_frames} frames", "POINT:FRAMES", facts
    if "POINT:LABELS" in named and named["POINT:LABELS"][0] != -1:
        return "POINT:LABELS must be a character array", "POINT:LABELS", facts
    if data_start < 2 or (data_start - 1) * _BLOCK < pstart + 4:
        return f"data section starts at block {data_start}, before the parameter section", "header", facts
    if n_analog_words and (w[9] == 0 or n_analog_words % w[9]):
        return (f"{n_analog_words} analog values per frame is not a multiple of {w[9]} samples per frame",
                "header", facts)
    if n_analog_words:
        # ezc3d indexes ANALOG:SCALE and ANALOG:OFFSET per channel without a bounds check (crash when short)
        per_frame = n_analog_words // w[9]
        a_used = ints("ANALOG:USED")
        if a_used is None or not a_used or a_used[0] != per_frame:
            return (f"ANALOG:USED is {a_used[0] if a_used else 'missing'} but the header gives {per_frame} analog "
                    "channels", "ANALOG:USED", facts)
        for key in ("ANALOG:SCALE", "ANALOG:OFFSET"):
            vals = named.get(key)
            count = 0 if vals is None else len(vals[2]) // _TYPE_SIZES[vals[0]]
            if count < per_frame:
                return f"{key} has {count} value(s) for {per_frame} analog channels", key, facts
        if "ANALOG:GEN_SCALE" not in named:
            return "ANALOG:GEN_SCALE is missing", "ANALOG:GEN_SCALE", facts
        # ezc3d derives the analog sub-frames from the two rates: they must agree with the header
        rates = [_float32(named[k][2][:4], processor) if k in named and len(named[k][2]) >= 4 else float("nan")
                 for k in ("POINT:RATE", "ANALOG:RATE")]
        if not all(math.isfinite(r) and r > 0 for r in rates) or round(rates[1] / rates[0]) != w[9]:
            return (f"ANALOG:RATE {rates[1]:g} Hz / POINT:RATE {rates[0]:g} Hz does not match the header's "
                    f"{w[9]} analog samples per frame", "ANALOG:RATE", facts)
    for key, top in (("ROTATION:USED", 65535), ("ROTATION:RATIO", 1000), ("ROTATION:DATA_START", 65535)):
        # ezc3d's rotation extension: a negative/huge ratio makes ezc3d 1.7.2 loop for a very long time
        vals = ints(key)
        if vals and not 0 <= vals[0] <= top:
            return f"{key} is {vals[0]} (expected 0 to {top})", key, facts
    if frames_par and frames_par[0] < 0:
        frames_par[0] &= 0xFFFF
    if frames_par and frames_par[0] > n_frames:
        n_frames = frames_par[0]
    word = 4 if scale < 0 else 2
    frame_bytes = (4 * n_points + n_analog_words) * word
    need = (data_start - 1) * _BLOCK + n_frames * frame_bytes
    if need > size:
        return (f"the data section needs {need} bytes for {n_frames} frames of {n_points} points and "
                f"{n_analog_words} analog values, the file has {size} (truncated?)"), "data", facts
    facts["frames"] = n_frames
    return None, None, facts


# ---- reading ------------------------------------------------------------------------------------------------------
def _param(c: Any, group: str, name: str) -> Any:
    try:
        return c["parameters"][group][name]["value"]
    except (KeyError, TypeError, IndexError):
        return None


def read_c3d(path: str | PathLike[str]) -> MarkerSet:
    """Read the marker trajectories of a C3D file (see the module docstring).

    Positions are converted to m from ``POINT:UNITS`` (``mm``, ``cm``, ``m``); a file without ``POINT:UNITS`` is
    read as ``mm`` (the C3D default) with an :class:`InertiaWarning`. Residuals < 0 mark a missing sample: NaN
    (counted per marker in an :class:`InertiaWarning` and ``metadata["quirks"]``). A position that is inf or beyond
    1e8 m (damaged data) is a :class:`FileFormatError` naming the marker and the frame (0-based ``sample``).
    """
    path = Path(path)
    raw = read_bytes(path)
    problem, where, facts = check_c3d_structure(raw)
    if problem is not None:
        raise FileFormatError(path, problem, field=where)
    try:
        import ezc3d
    except ImportError:  # pragma: no cover - optional dependency
        raise FileFormatError(path, "reading C3D needs ezc3d (pip install 'inertia[c3d]')") from None
    try:
        c = ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises RuntimeError, IndexError, ... on files it refuses
        raise FileFormatError(path, f"ezc3d cannot read the file ({type(exc).__name__}: {exc})") from None

    quirks = Quirks(path)
    rate_val = _param(c, "POINT", "RATE")
    try:
        rate = float(np.asarray(rate_val, dtype=np.float64).ravel()[0])
    except (TypeError, ValueError, IndexError):
        rate = float(c["header"]["points"].get("frame_rate", 0.0))
    if not (math.isfinite(rate) and rate > 0):
        raise FileFormatError(path, f"point frame rate must be positive, got {rate}", field="POINT:RATE")
    check_rate(path, "POINT:RATE", rate)

    points = np.asarray(c["data"]["points"], dtype=np.float64)
    if points.ndim != 3 or points.shape[0] < 3:
        raise FileFormatError(path, f"unexpected point array of shape {points.shape}", field="POINT")
    n_markers, n_frames = points.shape[1], points.shape[2]
    xyz = np.transpose(points[:3], (2, 1, 0)).copy()  # (frames, markers, 3)
    try:
        resid = np.asarray(c["data"]["meta_points"]["residuals"], dtype=np.float64)
        if resid.shape == (1, n_markers, n_frames):
            xyz[(resid[0] < 0).T] = np.nan
    except (KeyError, TypeError, ValueError):
        pass

    unit_val = _param(c, "POINT", "UNITS")
    unit_str = str(unit_val[0]).strip() if unit_val else ""
    if not unit_str:
        unit_str = "mm"
        quirks.note("POINT:UNITS missing; positions read as mm (the C3D default)")
    try:
        u = units.normalize_unit(unit_str)
        if units.si_unit_of(u) != "m":
            raise UnitError(f"{unit_str!r} is not a length")
    except UnitError as exc:
        raise FileFormatError(path, f"POINT:UNITS {unit_str!r} is not a length unit ({exc})",
                              field="POINT:UNITS") from None
    xyz = units.convert(xyz, u, "m")
    for msg in facts.get("quirks", []):  # parameters the structure check found odd but not needed
        quirks.note(msg, warn=False)

    labels_raw: list[str] = []
    for key in ("LABELS", "LABELS2", "LABELS3", "LABELS4"):
        v = _param(c, "POINT", key)
        if v:
            labels_raw.extend(str(x).strip() for x in v)
    if len(labels_raw) < n_markers:
        missing = n_markers - len(labels_raw)
        quirks.note(f"{missing} marker(s) without a label named marker<k>", warn=False)
        labels_raw.extend(f"marker{k}" for k in range(len(labels_raw), n_markers))
    labels = tuple(labels_raw[:n_markers])
    # NaN is a missing marker sample (the format's residual < 0): kept and counted; inf or |x| > 1e8 m is damage
    counts = {f"POINT:{lb or k}": check_samples(path, f"POINT:{lb or k}", xyz[:, k], "m", missing=True)
              for k, lb in enumerate(labels)}
    note_missing(quirks, counts)

    first = int(c["header"]["points"].get("first_frame", 0))
    time = (first + np.arange(n_frames)) / rate
    meta = {"source": str(path), "format": "c3d", "units_in_file": unit_str, "first_frame": first,
            "processor": facts.get("processor"), "quirks": quirks.as_metadata()}
    return MarkerSet(time, rate, labels, xyz, meta)
