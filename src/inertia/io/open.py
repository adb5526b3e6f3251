"""Open any recording file inertia knows: by a registered suffix, else by asking each reader's ``can_read``.

``open_recording(path)`` returns named streams; ``describe_file(path)`` the JSON summary behind
``inertia info FILE`` (also for files that are not time series, such as UJIIndoorLoc fingerprints).

The table of formats is complete when this module is imported: :data:`FORMATS` (and the two native suffixes)
name every reader, so a file reads the same whatever else was imported before. Every reader is one of
:mod:`inertia.io`: a BVH file gives its channel matrix as a stream (:meth:`inertia.io.bvh.BvhData.to_stream`);
the body model's motion of it is :meth:`inertia.body.motion.Motion.from_bvh` (``io`` does not import ``body``).
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable
from os import PathLike
from pathlib import Path
from typing import Any

from inertia.core.errors import FileFormatError
from inertia.core.recording import Recording
from inertia.core.stream import SensorStream
from inertia.io._sniff import head_bytes, require_regular_file

__all__ = ["FORMATS", "claim_format", "describe_file", "detect_format", "open_recording"]

# (format name, module under inertia.io, reader function); tried in order with the module's can_read(path).
# Specific formats first; the generic table reader is not here (it needs a column mapping).
FORMATS: list[tuple[str, str, str]] = [
    ("broad", "broad", "read_broad_trial"),
    ("qmt-fullbody", "qmt", "read_qmt_fullbody"),
    ("repoimu", "repoimu", "read_repoimu"),
    ("movella-dot", "movella_dot", "read_movella_dot_csv"),
    ("dsads", "dsads", "read_dsads_segment"),
    ("hapt", "hapt", "read_hapt_recording"),
    ("opportunity", "opportunity", "read_opportunity_dat"),
    ("ujiindoorloc", "ujiindoorloc", "read_ujiindoorloc"),
    ("bvh", "bvh", "read_bvh"),
    ("c3d", "c3d", "read_c3d"),
    ("xdf", "xdf", "read_xdf"),
]


def _native(path: Path) -> dict[str, SensorStream]:
    return {"stream": SensorStream.load(path)}


# suffix -> (format name, reader): inertia's own stream files, read by their suffix before any can_read
_BY_SUFFIX: dict[str, tuple[str, Callable[[Path], dict[str, SensorStream]]]] = {
    ".npz": ("npz", _native),
    ".parquet": ("parquet", _native),
}


def _mat_claim(path: Path, head: bytes) -> str | None:
    if not (path.suffix.lower() == ".mat" or head.startswith((b"MATLAB 5.0 MAT-file", b"MATLAB 7.3 MAT-file",
                                                               b"\x89HDF\r\n\x1a\n"))):
        return None
    from inertia.io import broad, qmt

    if broad._NAME_RE.match(path.name):
        return "broad"
    from inertia.io._mat import mat_variables

    names = mat_variables(path)
    return "qmt-fullbody" if "t" in names and any(seg in names for seg in qmt.SEGMENTS) else "mat"


def _name_claim(path: Path, head: bytes) -> str | None:
    """The format a file's extension, name or magic bytes claim (its reader then says what is wrong), or None."""
    name, suffix = path.name, path.suffix.lower()
    if suffix in (".xdf", ".xdfz") or head.startswith(b"XDF:"):
        return "xdf"
    if suffix == ".bvh" or head.lstrip().upper().startswith(b"HIERARCHY"):
        return "bvh"
    if suffix == ".c3d":
        return "c3d"
    if re.match(r"^s\d+\.txt$", name, re.IGNORECASE):
        return "dsads"
    if re.match(r"^(acc|gyro)_exp\d+_user\d+\.txt$", name, re.IGNORECASE):
        return "hapt"
    if re.match(r"^S\d+-(ADL\d+|Drill)\.dat$", name, re.IGNORECASE):
        return "opportunity"
    if suffix == ".csv" and re.match(r"^(TStick|Pendulum)_Test", name, re.IGNORECASE):
        return "repoimu"
    if name.lower() in ("trainingdata.csv", "validationdata.csv"):
        return "ujiindoorloc"
    if suffix == ".csv" and b"PacketCounter" in head:
        return "movella-dot"
    return _mat_claim(path, head)


def _read_unknown_mat(path: Path) -> Any:
    """Load a MATLAB file that no MAT reader claims: its own error when damaged, else what is missing."""
    from inertia.io._mat import MatFile

    mat = MatFile.load(path)
    have = ", ".join(sorted(mat.variables)[:20]) or "no variables"
    raise FileFormatError(path, "a readable MATLAB file, but not one of the layouts inertia knows (BROAD trial "
                                "'NN_(un)disturbed_*.mat', qmt full-body: 't' and 16 segment structs); it holds "
                                f"{have}")


def _reader_of(name: str) -> Callable[[Path], Any]:
    if name == "mat":
        return _read_unknown_mat
    module, func = next((m, f) for n, m, f in FORMATS if n == name)
    return getattr(importlib.import_module(f"inertia.io.{module}"), func)


def _sniffed_format(path: Path) -> tuple[str, Callable[[Path], Any]] | None:
    """The first format of :data:`FORMATS` whose ``can_read`` recognises ``path``, with its reader."""
    for name, module, func in FORMATS:
        try:
            mod = importlib.import_module(f"inertia.io.{module}")
        except ImportError:  # an optional dependency (ezc3d, pyxdf) is not installed
            continue
        if mod.can_read(path):
            return name, getattr(mod, func)
    return None


def claim_format(path: str | PathLike[str]) -> str | None:
    """The format a reader claims ``path`` as (by suffix, by a reader's ``can_read``, or by the file's name or
    magic bytes, so that a damaged file of a known format is claimed), without reading it; None for anything else
    (a MATLAB file of no known layout, a file that is not regular or cannot be opened). Never raises."""
    p = Path(path)
    try:
        if not p.is_file():
            return None
        for suffix, (name, _) in _BY_SUFFIX.items():
            if p.name.lower().endswith(suffix):
                return name
        sniffed = _sniffed_format(p)
        if sniffed is not None:
            return sniffed[0]
        claim = _name_claim(p, head_bytes(p, 128) or b"")
    except (FileFormatError, OSError):
        return None
    return None if claim == "mat" else claim


def detect_format(path: str | PathLike[str]) -> tuple[str, Callable[[Path], Any]]:
    """``(format name, reader)`` for ``path``.

    Raises :class:`FileFormatError` at once for a missing file, one that is not a regular file (a FIFO, a device
    such as ``/dev/urandom`` or a symbolic link to one, a socket, a directory: never opened) and an empty file.
    When the extension, name or magic bytes say which format a file is but that reader's ``can_read`` does not
    recognise it (a damaged file), the reader is run so that its error (truncated at byte N, field X missing, ...)
    reaches the user instead of "no reader recognises this file".
    """
    path = Path(path)
    if not path.exists() and not path.is_symlink():
        raise FileFormatError(path, "no such file")
    require_regular_file(path)
    if path.stat().st_size == 0:
        raise FileFormatError(path, "empty file (0 bytes)")
    for suffix, (name, native) in _BY_SUFFIX.items():
        if path.name.lower().endswith(suffix):
            return name, native
    sniffed = _sniffed_format(path)
    if sniffed is not None:
        return sniffed
    claim = _name_claim(path, head_bytes(path, 128) or b"")
    if claim is not None:
        try:
            reader = _reader_of(claim)
        except ImportError:
            raise FileFormatError(path, f"looks like a {claim} file, but its reader's optional dependency is not "
                                        f"installed (pip install 'inertia[{claim}]')") from None
        reader(path)  # a damaged file: the reader's own error says what is wrong and where
        return claim, reader
    known = ", ".join([*_BY_SUFFIX, *(n for n, _, _ in FORMATS)])
    raise FileFormatError(path, f"no reader recognises this file; known formats: {known} (generic CSV/Parquet "
                          "IMU tables: inertia.io.tabular.read_imu_table with a column mapping)")


def _as_streams(obj: Any) -> dict[str, SensorStream] | None:
    if isinstance(obj, SensorStream):
        return {"stream": obj}
    if isinstance(obj, Recording):
        return dict(obj)
    if isinstance(obj, dict) and all(isinstance(v, SensorStream) for v in obj.values()):
        return obj
    to_stream = getattr(obj, "to_stream", None)
    return {"stream": to_stream()} if callable(to_stream) else None


def open_recording(path: str | PathLike[str]) -> dict[str, SensorStream]:
    """Read ``path`` into named streams (most formats give one stream, ``"stream"``)."""
    name, reader = detect_format(path)
    streams = _as_streams(reader(Path(path)))
    if streams is None:
        raise FileFormatError(path, f"a {name} file is not a time series; use describe_file() or its reader")
    return streams


def _stream_summary(s: SensorStream) -> dict[str, Any]:
    """``s.describe()`` plus what ``inertia info`` states for every stream kind: ``kind`` (``"regular"``,
    ``"irregular"``, ``"markers"`` for an event-marker stream, ``"empty"``), ``n_channels`` and, where the stream
    has them, ``n_markers`` (event markers of an XDF marker stream, or the motion-capture markers of a C3D file)."""
    d = s.describe()
    meta = s.metadata
    is_markers = "markers" in meta and all(ch.kind == "label" for ch in s.channels.values())
    d["kind"] = "empty" if s.n == 0 else "markers" if is_markers else "regular" if s.rate else "irregular"
    d["n_channels"] = len(s.channels)
    if is_markers:
        d["n_markers"] = int(meta["markers"])
    elif meta.get("format") == "c3d" and "labels" in meta:
        d["n_markers"] = len(meta["labels"])
    return d


def describe_file(path: str | PathLike[str]) -> dict[str, Any]:
    """JSON-serialisable summary of any known file: ``{"file", "format", "streams": {name: summary}}`` for time
    series (each summary is :meth:`SensorStream.describe` with ``kind``, ``n_channels`` and ``n_markers``: see
    :func:`_stream_summary`), ``{"file", "format", "summary": ...}`` for other structures."""
    name, reader = detect_format(path)
    obj = reader(Path(path))
    streams = _as_streams(obj)
    if streams is not None:
        return {"file": str(path), "format": name, "streams": {k: _stream_summary(s) for k, s in streams.items()}}
    summary = getattr(obj, "summary", None) or getattr(obj, "describe", None)
    return {"file": str(path), "format": name, "summary": summary() if callable(summary) else repr(obj)}
