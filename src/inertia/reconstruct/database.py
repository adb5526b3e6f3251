"""The training database of thesis ch. 5.5.3: shapes (eqs. 5.10-5.11), the feature matrix (eq. 5.21: relative
orientations and relative ranges) and what relative heights need, saved as one versioned file.

Each row ``n`` is one training pose, stored as

- ``absolute[n]``: the reference (pelvis) orientation ``q~_n`` (segment-to-world), kept so that the database alone
  can be evaluated (the leave-one-task-family-out study reconstructs its own rows);
- ``shapes[n]``: the shape ``p^{O,~}_n`` (eq. 5.11), the relative orientations ``q~⁻¹ ⊗ q^i`` of every other
  segment (``Motion.pose_shape("pelvis")`` layout, ``others`` order);
- ``positions[n]``: segment-origin positions in the **pelvis frame** (m, pelvis at the origin), so that
  ``g^FK(g^R(q~, p^{O,~}_n)) = R(q~) · positions[n]`` for any newly measured ``q~`` (eq. 5.27);
- ``sensor_positions[n]``: the sensors' positions in the pelvis frame (m). Relative heights (eqs. 5.26-5.27) of all
  shapes for a measured ``q~`` are then one matrix product: ``h̄_n^j = e_zᵀ R(q~) (c_n^j - c_n^~)``, without a
  forward kinematics per shape and per query;
- ``ranges[n]``: the relative ranges of all sensor pairs (eq. 5.17-5.18), invariant to ``q~``, hence in eq. 5.21.

The relative-orientation part of eq. 5.21 is the shapes' columns of the sensor segments (a view, not a copy).
Rows record their recording and frame; :attr:`ShapeDatabase.recordings` names the file, take, task and task family
of each (ch. 5.3.2 footnote 3: new recordings are added with :meth:`ShapeDatabase.extend` without rebuilding the
others).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import combinations
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.body import Motion, Skeleton
from inertia.core import rotations as rot
from inertia.core.atomic import atomic_write, check_writable
from inertia.core.errors import FileFormatError, ValidationError
from inertia.core.npzsafe import open_npz
from inertia.core.results import dumps
from inertia.reconstruct._files import check_header
from inertia.reconstruct.families import task_family
from inertia.reconstruct.features import SENSORS, Features, check_sensors, features_from_positions, sensor_pairs
from inertia.sensors import Placement, sensor_pose, thesis_sites

__all__ = ["DB_FORMAT", "DB_VERSION", "ShapeDatabase", "build_database", "recording_info"]

DB_FORMAT = "inertia.reconstruct.ShapeDatabase"
DB_VERSION = 1
_ARRAYS = ("absolute", "shapes", "positions", "sensor_positions", "ranges", "recording", "frame")
_MAX_LOAD_BYTES = 4 << 30


def recording_info(motion: Motion, name: str | None = None) -> dict[str, Any]:
    """What a database records of one motion: file, name, take, task, task family, dataset, style, frames, rate."""
    lab = dict(motion.labels)
    src = motion.source
    stem = name or (Path(src).stem if src else "motion")
    task = str(lab.get("task", lab.get("content", stem)))
    return {"file": src, "name": stem, "take": lab.get("take"), "task": task, "family": task_family(task),
            "dataset": lab.get("dataset"), "style": lab.get("style"), "n_frames": motion.n_frames,
            "rate": motion.rate}


def _body_rows(motion: Motion, reference: int, placements: Sequence[Placement]) -> dict[str, NDArray[Any]]:
    """The database arrays of one motion (all its finite frames)."""
    ok = motion.valid()
    q = motion.orientations[ok]
    ps = motion.pose_shape(reference)
    q_ref = ps.absolute[ok]
    pos_world = motion.pose_positions(reference)[ok]  # pelvis at the origin, world axes
    pos = rot.rotate_inverse(q_ref[:, None, :], pos_world)
    sens = []
    for p in placements:
        i = motion.segment_index(p.segment)
        sens.append(sensor_pose(pos_world[:, i], q[:, i], p.offset)[0])
    sens_w = np.stack(sens, axis=1)
    sens_p = rot.rotate_inverse(q_ref[:, None, :], sens_w)
    pairs = list(combinations(range(len(placements)), 2))  # eq. 5.17's pairs, SENSORS order
    ranges = np.stack([np.linalg.norm(sens_p[:, a] - sens_p[:, b], axis=1) for a, b in pairs], axis=1)
    return {"absolute": q_ref, "shapes": ps.shape[ok], "positions": pos, "sensor_positions": sens_p,
            "ranges": ranges, "frame": np.flatnonzero(ok).astype(np.int32)}


@dataclass(frozen=True, eq=False)
class ShapeDatabase:
    """Training shapes and features (see the module docstring for the arrays and their frames).

    Attributes
    ----------
    skeleton : the skeleton of the first recording (all recordings share its segment names).
    reference : index of the reference segment (the pelvis).
    placements : the five sensor sites (:data:`inertia.reconstruct.features.SENSORS` order).
    absolute, shapes, positions, sensor_positions, ranges : ``(N, 4)``, ``(N, S - 1, 4)``, ``(N, S, 3)`` m,
        ``(N, 5, 3)`` m, ``(N, 10)`` m.
    recording, frame : ``(N,)`` int32, the row's recording (index into :attr:`recordings`) and frame in it.
    recordings : one dict per recording (:func:`recording_info`, plus ``"skeleton"``: its index in
        :attr:`skeletons`).
    skeletons : the distinct skeletons (same segments, different offsets: Bandai's two parts have two actors);
        each row's positions come from its own recording's skeleton.
    """

    skeleton: Skeleton
    reference: int
    placements: tuple[Placement, ...]
    absolute: NDArray[np.float64]
    shapes: NDArray[np.float64]
    positions: NDArray[np.float64]
    sensor_positions: NDArray[np.float64]
    ranges: NDArray[np.float64]
    recording: NDArray[np.int32]
    frame: NDArray[np.int32]
    recordings: tuple[dict[str, Any], ...] = ()
    metadata: dict[str, Any] = field(default_factory=dict)
    skeletons: tuple[Skeleton, ...] = ()

    def __post_init__(self) -> None:
        n, s = self.absolute.shape[0], self.skeleton.n_segments
        want = {"absolute": (n, 4), "shapes": (n, s - 1, 4), "positions": (n, s, 3),
                "sensor_positions": (n, len(self.placements), 3),
                "ranges": (n, len(self.placements) * (len(self.placements) - 1) // 2), "recording": (n,),
                "frame": (n,)}
        for name, shape in want.items():
            if getattr(self, name).shape != shape:
                raise ValidationError(f"database {name} must have shape {shape}, got {getattr(self, name).shape}")
        if tuple(p.name for p in self.placements) != SENSORS:
            raise ValidationError(f"database placements must be the sensors {SENSORS} in this order")
        if not self.skeletons:
            object.__setattr__(self, "skeletons", (self.skeleton,))
        if n and (self.recording.min() < 0 or self.recording.max() >= len(self.recordings)):
            raise ValidationError("database rows name recordings it does not list")

    # --- access ---
    @property
    def n_rows(self) -> int:
        """N, the number of training poses."""
        return int(self.absolute.shape[0])

    @property
    def others(self) -> NDArray[np.int64]:
        """Skeleton indices of the :attr:`shapes` columns (every segment but the reference)."""
        return np.array([i for i in range(self.skeleton.n_segments) if i != self.reference], dtype=np.int64)

    def sensor_segment(self, sensor: str) -> int:
        """Skeleton index of the segment a sensor is strapped to."""
        return self.skeleton.index(self.placements[SENSORS.index(sensor)].segment)

    def shape_column(self, sensor: str) -> int:
        """Column of :attr:`shapes` holding the sensor's segment (not for the reference sensor)."""
        seg = self.sensor_segment(sensor)
        if seg == self.reference:
            raise ValidationError(f"{sensor} is on the reference segment: it has no shape column")
        return int(np.flatnonzero(self.others == seg)[0])

    def feature_ro(self, sensors: Sequence[str]) -> NDArray[np.float64]:
        """``(N, B - 1, 4)`` the relative-orientation block of eq. 5.21 for the non-reference ``sensors``."""
        return self.shapes[:, [self.shape_column(s) for s in check_sensors(sensors)[1:]]]

    def feature_rr(self, sensors: Sequence[str]) -> NDArray[np.float64]:
        """``(N, C(B, 2))`` m, the relative-range block of eq. 5.21 for ``sensors``."""
        all_pairs = sensor_pairs(SENSORS)
        return self.ranges[:, [all_pairs.index(p) for p in sensor_pairs(check_sensors(sensors))]]

    def relative_sensor_positions(self, sensors: Sequence[str]) -> NDArray[np.float64]:
        """``(N, B - 1, 3)`` m, ``c_n^j - c_n^~`` in the pelvis frame (what eq. 5.26 rotates)."""
        sub = check_sensors(sensors)
        idx = [SENSORS.index(s) for s in sub]
        return self.sensor_positions[:, idx[1:]] - self.sensor_positions[:, idx[:1]]

    def global_orientations(self, rows: Any = slice(None)) -> NDArray[np.float64]:
        """``(n, S, 4)`` segment-to-world orientations of ``rows`` (``q^i = q~ ⊗ q^{i,~}``)."""
        q_ref = self.absolute[rows]
        out = np.empty((q_ref.shape[0], self.skeleton.n_segments, 4))
        out[:, self.reference] = q_ref
        out[:, self.others] = rot.apply_reference(q_ref[:, None, :], self.shapes[rows])
        return out

    def world_positions(self, rows: Any = slice(None)) -> NDArray[np.float64]:
        """``(n, S, 3)`` m, positions with the pelvis at the origin in world axes (g^FK of the stored pose)."""
        return rot.rotate(self.absolute[rows][:, None, :], self.positions[rows])

    def features(self, rows: Any = slice(None), sensors: Sequence[str] | str | None = None) -> Features:
        """Ideal features of ``rows`` (their true sensor orientations, ranges and heights)."""
        sub = check_sensors(sensors)
        q = self.global_orientations(rows)
        quats = np.stack([q[:, self.sensor_segment(s)] for s in sub], axis=1)
        idx = [SENSORS.index(s) for s in sub]
        pos = rot.rotate(self.absolute[rows][:, None, :], self.sensor_positions[rows][:, idx])
        return features_from_positions(sub, quats, pos)

    def rows_of(self, recordings: Iterable[int]) -> NDArray[np.int64]:
        """Row indices of the given recordings (in database order)."""
        return np.flatnonzero(np.isin(self.recording, np.fromiter(recordings, dtype=np.int64)))

    def find(self, motion: Motion) -> list[int]:
        """Recordings that are the same file as ``motion`` or the same take (dataset, task, style, take)."""
        me = recording_info(motion)
        out = []
        for i, r in enumerate(self.recordings):
            same_file = me["file"] is not None and r["file"] is not None and (
                Path(me["file"]).resolve() == Path(r["file"]).resolve())
            same_take = me["take"] is not None and all(me[k] == r[k] for k in ("dataset", "task", "style", "take"))
            if same_file or same_take or (me["file"] is None and me["name"] == r["name"]):
                out.append(i)
        return out

    def subset(self, rows: NDArray[np.int64] | NDArray[np.bool_]) -> ShapeDatabase:
        """A database of ``rows`` only (recordings list kept, so indices stay valid)."""
        r = np.asarray(rows)
        kw = {name: getattr(self, name)[r] for name in _ARRAYS}
        return ShapeDatabase(self.skeleton, self.reference, self.placements, recordings=self.recordings,
                             metadata=dict(self.metadata), skeletons=self.skeletons, **kw)

    def without(self, recordings: Iterable[int]) -> ShapeDatabase:
        """The database without the rows of ``recordings``."""
        return self.subset(~np.isin(self.recording, np.fromiter(recordings, dtype=np.int64)))

    # --- building ---
    def extend(self, motions: Iterable[Motion], *, names: Sequence[str] | None = None,
               progress: Callable[[int, str], None] | None = None) -> ShapeDatabase:
        """A new database with the rows of ``motions`` appended (existing rows are not recomputed)."""
        parts: dict[str, list[NDArray[Any]]] = {k: [getattr(self, k)] for k in _ARRAYS}
        recs = list(self.recordings)
        skels = list(self.skeletons)
        for j, m in enumerate(motions):
            if m.skeleton.names != self.skeleton.names:
                raise ValidationError(f"{m.source or 'motion'}: its skeleton's segments differ from the database's "
                                      f"({len(m.skeleton.names)} vs {len(self.skeleton.names)} segments)")
            placements = thesis_sites(m)
            rows = _body_rows(m, self.reference, placements)
            rows["recording"] = np.full(rows["frame"].shape, len(recs), dtype=np.int32)
            for k in _ARRAYS:
                parts[k].append(rows[k])
            name = names[j] if names is not None else (None if m.source else f"recording-{len(recs)}")
            info = recording_info(m, name)
            below = self._below_reference()
            same = [i for i, sk in enumerate(skels)
                    if np.allclose(sk.offsets[below], m.skeleton.offsets[below], atol=1e-9)]
            if not same:
                skels.append(m.skeleton)
            info["skeleton"] = same[0] if same else len(skels) - 1
            recs.append(info)
            if progress is not None:
                progress(len(recs), recs[-1]["name"])
        kw = {k: np.concatenate(v, axis=0) for k, v in parts.items()}
        return ShapeDatabase(self.skeleton, self.reference, self.placements, recordings=tuple(recs),
                             metadata=dict(self.metadata), skeletons=tuple(skels), **kw)

    def _below_reference(self) -> NDArray[np.int64]:
        """Segments under the reference (the offsets pelvis-anchored kinematics uses)."""
        par = self.skeleton.parents
        out = []
        for i in range(self.skeleton.n_segments):
            p = int(par[i])
            while p >= 0 and p != self.reference:
                p = int(par[p])
            if p == self.reference:
                out.append(i)
        return np.array(out, dtype=np.int64)

    @classmethod
    def empty(cls, skeleton: Skeleton, placements: Sequence[Placement] | None = None,
              reference: str | int = "pelvis") -> ShapeDatabase:
        """A database with no rows for ``skeleton`` (sensor sites default to the thesis's on its rest pose)."""
        s = skeleton.n_segments
        if placements is None:
            rest = Motion(skeleton, 30.0, np.tile(rot.identity((1, s)), (1, 1, 1)), skeleton.rest_positions()[None])
            placements = thesis_sites(rest)
        pl = tuple(placements)
        n_pl = len(pl)
        return cls(skeleton, skeleton.index(reference), pl, np.zeros((0, 4)), np.zeros((0, s - 1, 4)),
                   np.zeros((0, s, 3)), np.zeros((0, n_pl, 3)), np.zeros((0, n_pl * (n_pl - 1) // 2)),
                   np.zeros(0, np.int32), np.zeros(0, np.int32))

    # --- persistence ---
    def save(self, path: str | PathLike[str]) -> Path:
        """Write one ``.npz`` (format ``inertia.reconstruct.ShapeDatabase`` version 1): a ``header`` member (UTF-8
        JSON: format, version, ``n_rows``, the skeleton, reference, placements, recordings, each array's shape and
        dtype) and the arrays of the module docstring. Written atomically."""
        path = check_writable(path, what="shape database")
        arrays = {k: getattr(self, k) for k in _ARRAYS}
        header = {"format": DB_FORMAT, "version": DB_VERSION, "n_rows": self.n_rows,
                  "skeleton": self.skeleton.to_dict(), "skeletons": [sk.to_dict() for sk in self.skeletons],
                  "reference": self.reference,
                  "placements": [p.to_dict() for p in self.placements], "recordings": list(self.recordings),
                  "metadata": self.metadata,
                  "arrays": {k: {"shape": list(a.shape), "dtype": a.dtype.str} for k, a in arrays.items()}}
        raw = np.frombuffer(dumps(header, indent=None).encode("utf-8"), dtype=np.uint8)
        with atomic_write(path, "wb") as fh:
            np.savez(fh, header=raw, **arrays)
        return path

    @classmethod
    def load(cls, path: str | PathLike[str], *, max_bytes: int = _MAX_LOAD_BYTES) -> ShapeDatabase:
        """Read a database written by :meth:`save`; every header field and member shape is checked first, and
        anything wrong raises :class:`~inertia.core.errors.FileFormatError` naming the file and the field."""
        p = Path(path)
        with open_npz(p, what="an inertia shape database", max_bytes=max_bytes) as z:
            if "header" not in z:
                raise FileFormatError(p, "not a shape database: no 'header' member", field="header")
            head = z.read_json("header")
            check_header(p, head, DB_FORMAT, DB_VERSION, "shape database")
            try:
                skel = Skeleton.from_dict(head["skeleton"])
                skels = tuple(Skeleton.from_dict(d) for d in head["skeletons"])
                placements = tuple(Placement.from_dict(d) for d in head["placements"])
                recordings = tuple(dict(r) for r in head["recordings"])
                reference = int(head["reference"])
                declared = head["arrays"]
            except (KeyError, TypeError, ValueError) as exc:
                raise FileFormatError(p, f"bad database header ({exc})", field="header") from None
            arrays = {}
            for name in _ARRAYS:
                if name not in z:
                    raise FileFormatError(p, f"member {name!r} is missing", field=name)
                m = z.member(name)
                want = declared.get(name, {}) if isinstance(declared, Mapping) else {}
                if list(m.shape) != want.get("shape"):
                    raise FileFormatError(p, f"member {name!r} has shape {list(m.shape)}, the header says "
                                             f"{want.get('shape')}", field=name)
                arrays[name] = z.read(m)
        for name in ("recording", "frame"):
            arrays[name] = arrays[name].astype(np.int32, copy=False)
        try:
            return cls(skel, reference, placements, recordings=recordings, metadata=dict(head.get("metadata", {})),
                       skeletons=skels,
                       **{k: (v if k in ("recording", "frame") else v.astype(np.float64, copy=False))
                          for k, v in arrays.items()})
        except ValidationError as exc:
            raise FileFormatError(p, f"inconsistent database: {exc}", field="header") from None

    def skeleton_of(self, recording: int) -> Skeleton:
        """The skeleton a recording was captured with."""
        return self.skeletons[int(self.recordings[recording].get("skeleton", 0))]

    def summary(self) -> dict[str, Any]:
        """Counts: rows, recordings, rows per task family."""
        fam: dict[str, int] = {}
        for r, n in zip(*np.unique(self.recording, return_counts=True), strict=True):
            f = self.recordings[int(r)]["family"]
            fam[f] = fam.get(f, 0) + int(n)
        return {"rows": self.n_rows, "recordings": len(self.recordings), "rows_per_family": dict(sorted(fam.items()))}


def build_database(motions: Iterable[Motion], *, skeleton: Skeleton | None = None,
                   progress: Callable[[int, str], None] | None = None) -> ShapeDatabase:
    """A database of ``motions`` (all their finite frames). The skeleton and sensor sites come from the first."""
    it = iter(motions)
    first = next(it, None)
    if first is None:
        raise ValidationError("build_database needs at least one motion")
    db = ShapeDatabase.empty(skeleton or first.skeleton, thesis_sites(first))
    return db.extend([first], progress=progress).extend(it, progress=progress)

