"""Motion: per-frame segment orientations and positions of one skeleton (m, world Z up), with labels; its ``.npz``
persistence (:meth:`Motion.save`/:meth:`Motion.load`) and its view as a stream (:meth:`Motion.to_stream`).

BVH in and out (:meth:`Motion.from_bvh`, :meth:`Motion.from_bvh_data`, :meth:`Motion.to_bvh`) are the methods of
:class:`inertia.body.bvh_motion.BvhIO`, where the conversions (cm -> m, Y up -> Z up, Euler channels ->
quaternions, and back) and their documented fallbacks are written once.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.body import kinematics as kin
from inertia.body.bvh_motion import BvhIO
from inertia.body.skeleton import Skeleton
from inertia.core import rotations as rot
from inertia.core.atomic import atomic_write, check_writable
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.npzsafe import Member, NpzArchive, open_npz
from inertia.core.results import dumps
from inertia.core.stream import Channel, SensorStream

__all__ = ["Motion", "example_motion", "read_bvh_streams"]

_MOTION_FORMAT = "inertia.Motion"
_MOTION_VERSION = 1
_MAX_LOAD_BYTES = 1 << 30


def _json_header(z: NpzArchive, name: str) -> dict[str, Any]:
    """The JSON object stored in member ``name`` (UTF-8 bytes in version 1, a string in version 0)."""
    head = z.read_json(name)
    if not isinstance(head, dict):
        raise FileFormatError(z.path, f"{name} must be a JSON object, found {type(head).__name__}", field=name)
    return head


def _check_format(path: Path, head: Mapping[str, Any]) -> None:
    if head.get("format") != _MOTION_FORMAT:
        raise FileFormatError(path, f"not an inertia motion file: format {head.get('format')!r}, expected "
                                    f"{_MOTION_FORMAT!r}", field="format")
    version = head.get("version")
    if isinstance(version, bool) or not isinstance(version, int) or not 1 <= version <= _MOTION_VERSION:
        raise FileFormatError(path, f"unsupported motion file version {version!r} (this inertia reads 0 to "
                                    f"{_MOTION_VERSION})", field="version")


def _count(path: Path, head: Mapping[str, Any], key: str, low: int) -> int:
    v = head.get(key)
    if isinstance(v, bool) or not isinstance(v, int) or v < low:
        raise FileFormatError(path, f"{key} must be an integer >= {low}, found {v!r}", field=key)
    return v


def _skeleton_from(path: Path, head: Mapping[str, Any]) -> Skeleton:
    d = head.get("skeleton")
    try:
        if not isinstance(d, dict):
            raise TypeError(f"expected a JSON object, found {type(d).__name__}")
        return Skeleton.from_dict(d)
    except (ValidationError, KeyError, TypeError, ValueError, IndexError) as exc:
        raise FileFormatError(path, f"invalid skeleton: {type(exc).__name__}: {exc}", field="skeleton") from None


def _leading_count(path: Path, info: Member) -> int:
    if len(info.shape) != 3:
        raise FileFormatError(path, f"orientations must be (n_frames, n_segments, 4), found {info.shape}",
                              field="orientations")
    return info.shape[0]


def _members(path: Path, z: NpzArchive, head: Mapping[str, Any], n_frames: int, n_segments: int) -> dict[str, Member]:
    """Each array's header, checked against the shapes the counts imply (and the header's own list in version 1);
    the archive bounds their total size (``max_bytes``); no data is read."""
    declared = head.get("arrays")
    if "header" in z and not isinstance(declared, dict):
        raise FileFormatError(path, "the header lists no arrays", field="arrays")
    has_tr = ("translations" in declared) if isinstance(declared, dict) else ("translations" in z)
    expect = {"orientations": (n_frames, n_segments, 4), "positions": (n_frames, n_segments, 3), "time": (n_frames,)}
    if has_tr:
        expect["translations"] = (n_frames, n_segments, 3)
    members: dict[str, Member] = {}
    for name, shape in expect.items():
        if isinstance(declared, dict):
            spec = declared.get(name)
            if not isinstance(spec, dict) or spec.get("shape") != list(shape):
                raise FileFormatError(path, f"the header declares {name} as {spec!r}, expected shape {list(shape)}",
                                      field=name)
        m = z.member(name)
        if m.shape != shape or m.dtype.kind != "f":
            raise FileFormatError(path, f"{name} must be floats of shape {shape}, found {m.shape} of {m.dtype}",
                                  field=name)
        members[name] = m
    return members


@dataclass(frozen=True, eq=False)
class Motion(BvhIO):
    """A motion of one skeleton (read from and written to BVH through :class:`~inertia.body.bvh_motion.BvhIO`).

    Attributes
    ----------
    skeleton : the :class:`Skeleton` (m, Z up).
    rate : frame rate, Hz.
    orientations : ``(n_frames, n_segments, 4)`` segment-to-world ``[w, x, y, z]``.
    positions : ``(n_frames, n_segments, 3)`` segment origins (joint positions), m, world Z up.
    time : ``(n_frames,)`` s, ``i / rate`` from 0 by default.
    source : the file read, or None.
    labels : e.g. ``{"dataset": "dataset-1", "content": "walk", "task": "walk", "style": "happy", "take": 1,
        "content_id": 0, "style_id": 1}``.
    translations : ``(n_frames, n_segments, 3)`` per-frame local translations (m, parent frame) when the source
        had position channels on non-root joints, else None; :func:`forward_kinematics` with them is exact.
    metadata : source facts and ``quirks``.
    """

    skeleton: Skeleton
    rate: float
    orientations: NDArray[np.float64]
    positions: NDArray[np.float64]
    time: NDArray[np.float64] | None = None
    source: str | None = None
    labels: dict[str, Any] = field(default_factory=dict)
    translations: NDArray[np.float64] | None = None
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        s = self.skeleton.n_segments
        q = np.asarray(self.orientations, dtype=np.float64)
        p = np.asarray(self.positions, dtype=np.float64)
        if q.ndim != 3 or q.shape[1:] != (s, 4):
            raise ValidationError(f"orientations must have shape (n_frames, {s}, 4), got {q.shape}")
        n = q.shape[0]
        if p.shape != (n, s, 3):
            raise ValidationError(f"positions must have shape ({n}, {s}, 3), got {p.shape}")
        if not (np.isfinite(self.rate) and self.rate > 0):
            raise ValidationError(f"rate must be a positive number of Hz, got {self.rate}")
        t = np.arange(n) / float(self.rate) if self.time is None else np.asarray(self.time, dtype=np.float64)
        if t.shape != (n,):
            raise ValidationError(f"time must have shape ({n},), got {t.shape}")
        if n > 1 and not np.all(np.diff(t) > 0):
            raise ValidationError("time must be strictly increasing")
        tr = self.translations
        if tr is not None:
            tr = np.asarray(tr, dtype=np.float64)
            if tr.shape != (n, s, 3):
                raise ValidationError(f"translations must have shape ({n}, {s}, 3), got {tr.shape}")
        object.__setattr__(self, "orientations", q)
        object.__setattr__(self, "positions", p)
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "translations", tr)
        object.__setattr__(self, "rate", float(self.rate))

    # --- access ---
    @property
    def n_frames(self) -> int:
        return int(self.orientations.shape[0])

    @property
    def n_segments(self) -> int:
        return self.skeleton.n_segments

    @property
    def duration(self) -> float:
        """``n_frames / rate``, s."""
        return self.n_frames / self.rate

    def segment_index(self, name: str | int) -> int:
        """Index of a segment by name (``"Hips"``), body-model name (``"pelvis"``) or index."""
        return self.skeleton.index(name)

    def orientation(self, name: str | int) -> NDArray[np.float64]:
        """``(n_frames, 4)`` segment-to-world orientation of one segment."""
        return self.orientations[:, self.segment_index(name)]

    def position(self, name: str | int) -> NDArray[np.float64]:
        """``(n_frames, 3)`` world position (m) of one segment's origin."""
        return self.positions[:, self.segment_index(name)]

    def valid(self) -> NDArray[np.bool_]:
        """``(n_frames,)`` True where every orientation and position is finite."""
        return np.all(np.isfinite(self.orientations), axis=(1, 2)) & np.all(np.isfinite(self.positions), axis=(1, 2))

    def slice(self, start: int | None = None, stop: int | None = None) -> Motion:
        """Frames ``start:stop`` (time kept)."""
        sl = slice(start, stop)
        return replace(self, orientations=self.orientations[sl], positions=self.positions[sl], time=self.time[sl],
                       translations=None if self.translations is None else self.translations[sl])

    # --- kinematics ---
    def forward_kinematics(self, *, exact: bool = True) -> NDArray[np.float64]:
        """Recompute :attr:`positions` by g^FK from :attr:`orientations` and the root's position.

        ``exact=True`` uses :attr:`translations` when present (reproduces the source to rounding); ``False`` uses
        the skeleton's constant offsets only, anchored at the root - for rigs whose pelvis translates relative to
        the root (Bandai's ``Hips`` under ``joint_Root``) use :meth:`pose_positions` (pelvis-anchored) instead."""
        return kin.forward_kinematics(self.skeleton, self.orientations, self.positions[:, 0],
                                      translations=self.translations if exact else None)

    def pose_shape(self, reference: str | int = "pelvis") -> kin.PoseShape:
        """Thesis eq. 5.8 split: reference absolute orientation + the others relative to it."""
        return kin.split_pose(self.skeleton, self.orientations, reference)

    def pose_positions(self, reference: str | int = "pelvis") -> NDArray[np.float64]:
        """Positions with the reference segment at the origin, from the constant offsets (thesis ch. 5.3)."""
        return kin.pose_positions(self.skeleton, self.orientations, reference)

    def local_rotations(self) -> NDArray[np.float64]:
        """``(n_frames, n_segments, 4)`` joint rotations relative to the parent segment (root: to the world)."""
        return kin.global_to_local(self.skeleton, self.orientations)

    # --- io (BVH: inertia.body.bvh_motion.BvhIO) ---
    def to_stream(self) -> SensorStream:
        """The motion as a :class:`~inertia.core.stream.SensorStream`: per segment ``"<segment>.quat"`` (kind quat,
        frame world, segment-to-world) and ``"<segment>.pos"`` (kind pos, m, world Z up); labels and source in
        metadata. Segment names are the skeleton's (BVH) names; ``metadata["aliases"]`` maps body-model names."""
        chans: dict[str, Channel] = {}
        for i, name in enumerate(self.skeleton.names):
            chans[f"{name}.quat"] = Channel(self.orientations[:, i], "1", frame="world", kind="quat")
            chans[f"{name}.pos"] = Channel(self.positions[:, i], "m", frame="world", kind="pos")
        meta = {k: v for k, v in self.metadata.items() if k != "quirks"}
        meta.update({"source": self.source, "format": meta.get("format", "motion"), "labels": dict(self.labels),
                     "aliases": dict(self.skeleton.aliases), "quirks": list(self.metadata.get("quirks", []))})
        return SensorStream(self.time, chans, rate=self.rate, metadata=meta)

    def save(self, path: str | PathLike[str]) -> Path:
        """Save to a ``.npz`` that :meth:`load` reads back exactly; returns the path.

        Format ``inertia.Motion`` version 1: a ``header`` member (UTF-8 JSON: format, version, ``n_frames``,
        ``n_segments``, rate, source, labels, metadata, the skeleton (m, Z up) and each array's shape and dtype)
        and float64 members ``orientations`` ``(n_frames, n_segments, 4)``, ``positions`` ``(n_frames,
        n_segments, 3)`` m, ``time`` ``(n_frames,)`` s and, when present, ``translations``. Written atomically
        (:mod:`inertia.core.atomic`): concurrent saves leave one complete file; a failed save leaves the previous
        file and no temporary. A missing or unwritable folder raises :class:`ValidationError` first."""
        path = check_writable(path, what="motion file")
        arrays = {"orientations": self.orientations, "positions": self.positions, "time": self.time}
        if self.translations is not None:
            arrays["translations"] = self.translations
        header = {"format": _MOTION_FORMAT, "version": _MOTION_VERSION, "n_frames": self.n_frames,
                  "n_segments": self.n_segments, "rate": self.rate, "source": self.source,
                  "labels": self.labels, "metadata": self.metadata, "skeleton": self.skeleton.to_dict(),
                  "arrays": {k: {"shape": list(a.shape), "dtype": a.dtype.str} for k, a in arrays.items()}}
        raw = np.frombuffer(dumps(header, indent=None).encode("utf-8"), dtype=np.uint8)
        with atomic_write(path, "wb") as fh:
            np.savez_compressed(fh, header=raw, **arrays)
        return path

    @classmethod
    def load(cls, path: str | PathLike[str], *, max_bytes: int = _MAX_LOAD_BYTES) -> Motion:
        """Read a motion written by :meth:`save` (format version 1, or the header-less version 0 of before).

        Everything is validated before the data is read: the header (format, version, counts, skeleton), then
        every member's declared shape and dtype against the header and against the archive's sizes (through
        :mod:`inertia.core.npzsafe`). ``max_bytes`` bounds the memory the arrays may take (default 1 GiB, never
        more than half the machine's memory). Anything wrong - not an npz, truncated, damaged,
        inconsistent, too large - raises :class:`~inertia.core.errors.FileFormatError` naming the file and the
        field (member or header key)."""
        path = Path(path)
        with open_npz(path, what="an inertia motion file", max_bytes=max_bytes) as z:
            if "header" in z:
                head = _json_header(z, "header")
                _check_format(path, head)
                n_frames = _count(path, head, "n_frames", 0)
                n_segments = _count(path, head, "n_segments", 1)
            elif "info" in z:  # version 0: a JSON string member "info", counts from the arrays
                head = _json_header(z, "info")
                n_frames = n_segments = -1
            else:
                raise FileFormatError(path, "not an inertia motion file: no 'header' member "
                                            f"(members: {', '.join(z.names) or 'none'})", field="header")
            skel = _skeleton_from(path, head)
            if n_segments == -1:
                n_segments = skel.n_segments
                n_frames = _leading_count(path, z.member("orientations"))
            if skel.n_segments != n_segments:
                raise FileFormatError(path, f"header says n_segments {n_segments} but the skeleton has "
                                            f"{skel.n_segments}", field="n_segments")
            members = _members(path, z, head, n_frames, n_segments)
            arrays = {name: z.read(m).astype(np.float64, copy=False) for name, m in members.items()}
        rate = head.get("rate")
        if isinstance(rate, bool) or not isinstance(rate, int | float) or not (math.isfinite(rate) and rate > 0):
            raise FileFormatError(path, f"rate must be a positive number of Hz, found {rate!r}", field="rate")
        t = arrays["time"]
        if not np.all(np.isfinite(t)) or (t.size > 1 and not np.all(np.diff(t) > 0)):
            raise FileFormatError(path, "time must be finite and strictly increasing", field="time")
        source, labels, meta = head.get("source"), head.get("labels", {}), head.get("metadata", {})
        for key, val, kind in (("source", source, (str, type(None))), ("labels", labels, dict),
                               ("metadata", meta, dict)):
            if not isinstance(val, kind):
                raise FileFormatError(path, f"{key} has the wrong type ({type(val).__name__})", field=key)
        try:
            return cls(skel, float(rate), arrays["orientations"], arrays["positions"], t, source, labels,
                       arrays.get("translations"), meta)
        except ValidationError as exc:  # pragma: no cover - every shape was checked above
            raise FileFormatError(path, f"inconsistent motion file: {exc}", field="header") from None


def read_bvh_streams(path: str | PathLike[str]) -> dict[str, SensorStream]:
    """``{"motion": stream}`` for a BVH file through the body model: segment orientations and joint positions (m,
    Z up), see :meth:`Motion.to_stream`. (``inertia.io.open.open_recording`` gives the file's own channels.)"""
    return {"motion": Motion.from_bvh(path).to_stream()}


def example_motion(n_frames: int = 60, rate: float = 30.0, *, cadence_hz: float = 1.0) -> Motion:
    """A small synthetic humanoid (15 body-model segments, m, Z up, facing +x) swinging arms and legs as in a
    walk on the spot; no dataset needed (demos, tests). Segment names are the body-model names."""
    names = ("pelvis", "chest", "head", "upper_arm_left", "forearm_left", "hand_left", "upper_arm_right",
             "forearm_right", "hand_right", "thigh_left", "shank_left", "foot_left", "thigh_right", "shank_right",
             "foot_right")
    parents = np.array([-1, 0, 1, 1, 3, 4, 1, 6, 7, 0, 9, 10, 0, 12, 13])
    offsets = np.array([
        [0, 0, 0.95], [0, 0, 0.30], [0, 0, 0.25],
        [0, 0.19, 0.20], [0, 0, -0.29], [0, 0, -0.26],
        [0, -0.19, 0.20], [0, 0, -0.29], [0, 0, -0.26],
        [0, 0.09, -0.05], [0, 0, -0.43], [0, 0, -0.42],
        [0, -0.09, -0.05], [0, 0, -0.43], [0, 0, -0.42],
    ])
    ends = np.full((15, 3), np.nan)
    ends[[2]] = [0, 0, 0.2]
    ends[[5, 8]] = [0, 0, -0.18]
    ends[[11, 14]] = [0.2, 0, -0.03]
    skel = Skeleton(names, parents, offsets, ends, {n: n for n in names})
    t = np.arange(n_frames) / rate
    ph = 2 * np.pi * cadence_hz * t
    local = rot.identity((n_frames, 15))
    y = np.array([0.0, 1.0, 0.0])

    def about_y(a: NDArray[np.float64]) -> NDArray[np.float64]:
        return rot.from_axis_angle(y, a)

    swing = 0.45 * np.sin(ph)
    local[:, 0] = rot.from_axis_angle(np.array([0.0, 0.0, 1.0]), 0.1 * np.sin(ph))
    local[:, 3], local[:, 6] = about_y(swing), about_y(-swing)
    local[:, 4], local[:, 7] = about_y(-0.3 - 0.2 * np.sin(ph)), about_y(-0.3 + 0.2 * np.sin(ph))
    local[:, 9], local[:, 12] = about_y(-swing), about_y(swing)
    local[:, 10] = about_y(0.5 * np.clip(np.sin(ph), 0, None))
    local[:, 13] = about_y(0.5 * np.clip(-np.sin(ph), 0, None))
    glob = kin.local_to_global(skel, local)
    root = np.zeros((n_frames, 3))
    root[:, 2] = offsets[0, 2] + 0.02 * np.cos(2 * ph)
    pos = kin.forward_kinematics(skel, glob, root)
    return Motion(skel, rate, glob, pos, t, None, {"content": "walk-in-place", "style": "synthetic"})
