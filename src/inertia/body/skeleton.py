"""The skeleton: a tree of rigid segments with constant rest offsets (SI metres, project world Z up).

One segment per BVH joint: segment ``i`` has its origin at joint ``i`` and rotates with joint ``i``'s frame.
``offsets[i]`` is the position of segment ``i``'s origin in its parent's frame at rest (the BVH ``OFFSET``,
converted), so the bone *leading to* joint ``i`` has length ``lengths[i] = |offsets[i]|`` (0 for the root).
``end_offsets[i]`` is the ``End Site`` of a leaf segment in its own frame (NaN where the file gave none).

Units/frames: metres; the axes are the BVH's rotated +90 deg about x, ``(x, y, z) -> (x, -z, y)``, so that
world and segment frames are Z up (``docs/conventions.md``).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["Skeleton", "Y_UP_TO_Z_UP"]

Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""Rotation matrix of +90 deg about x: maps BVH/Y-up coordinates ``(x, y, z)`` to Z-up ``(x, -z, y)``."""

_MAX_DENSE_SEGMENTS = 8192


@dataclass(frozen=True, eq=False)
class Skeleton(ResultMixin):
    """Segments, parent tree, rest offsets and lengths.

    Parameters
    ----------
    names : segment names (the BVH joint names), parents before children.
    parents : parent index per segment, ``-1`` for the single root, shape ``(n_segments,)``.
    offsets : rest offset of each segment's origin in its parent's frame, m, shape ``(n_segments, 3)``
        (the root's is its BVH ``OFFSET``).
    end_offsets : end point of each segment in its own frame, m, ``(n_segments, 3)``; NaN where unknown
        (segments with children, or leaves whose BVH had no ``End Site``). Default all NaN.
    aliases : body-model name -> segment name (``"pelvis" -> "Hips"``), from :mod:`inertia.body.naming`.
    bvh_channels : per segment, the BVH channel names it was read with (kept so the writer can reproduce the
        file's layout); ``None`` for skeletons not read from a BVH.
    metadata : free facts (source, quirks).
    """

    names: tuple[str, ...]
    parents: NDArray[np.int64]
    offsets: NDArray[np.float64]
    end_offsets: NDArray[np.float64] | None = None
    aliases: Mapping[str, str] = field(default_factory=dict)
    bvh_channels: tuple[tuple[str, ...], ...] | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    _index: dict[str, int] = field(init=False, repr=False, default_factory=dict)

    def __post_init__(self) -> None:
        names = tuple(str(n) for n in self.names)
        parents = np.asarray(self.parents, dtype=np.int64).reshape(-1)
        offsets = np.array(self.offsets, dtype=np.float64)
        n = len(names)
        if n == 0:
            raise ValidationError("a skeleton needs at least one segment")
        index = {nm: i for i, nm in enumerate(names)}
        if len(index) != n:
            dup = sorted(x for x, k in Counter(names).items() if k > 1)
            raise ValidationError(f"segment names must be unique, repeated: {dup}")
        if parents.shape != (n,):
            raise ValidationError(f"parents must have shape ({n},), got {parents.shape}")
        if offsets.shape != (n, 3):
            raise ValidationError(f"offsets must have shape ({n}, 3) in m, got {offsets.shape}")
        if not np.all(np.isfinite(offsets)):
            bad = [names[i] for i in np.flatnonzero(~np.all(np.isfinite(offsets), axis=1))]
            raise ValidationError(f"offsets must be finite; not finite for {bad}")
        if parents[0] != -1 or np.count_nonzero(parents == -1) != 1:
            raise ValidationError("the first segment must be the single root (parent -1)")
        idx = np.arange(n)
        if np.any(parents[1:] >= idx[1:]) or np.any(parents[1:] < 0):
            raise ValidationError("parents must precede their children (parents[i] < i for i > 0)")
        ends = np.full((n, 3), np.nan) if self.end_offsets is None else np.array(self.end_offsets, dtype=float)
        if ends.shape != (n, 3):
            raise ValidationError(f"end_offsets must have shape ({n}, 3), got {ends.shape}")
        for a, seg in dict(self.aliases).items():
            if seg not in names:
                raise ValidationError(f"alias {a!r} points to unknown segment {seg!r}")
        if self.bvh_channels is not None and len(self.bvh_channels) != n:
            raise ValidationError(f"bvh_channels must list {n} segments, got {len(self.bvh_channels)}")
        for name, arr in (("parents", parents), ("offsets", offsets), ("end_offsets", ends)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "aliases", dict(self.aliases))
        object.__setattr__(self, "_index", index)

    # --- structure ---
    @property
    def n_segments(self) -> int:
        return len(self.names)

    @property
    def root(self) -> int:
        return 0

    @cached_property
    def lengths(self) -> NDArray[np.float64]:
        """Length (m) of the bone from each segment's parent origin to its own origin, ``|offsets[i]|``; root 0."""
        out = np.linalg.norm(self.offsets, axis=1)
        out[0] = 0.0
        out.setflags(write=False)
        return out

    @cached_property
    def depth(self) -> NDArray[np.int64]:
        """Number of edges from the root, ``(n_segments,)``."""
        par = self.parents.tolist()
        d = [0] * self.n_segments
        for i in range(1, self.n_segments):  # parents precede children: one pass
            d[i] = d[par[i]] + 1
        out = np.array(d, dtype=np.int64)
        out.setflags(write=False)
        return out

    @cached_property
    def levels(self) -> tuple[NDArray[np.int64], ...]:
        """Segment indices grouped by depth (level 0 = root), for level-by-level vectorised traversal.

        Built in ``O(n_segments)`` (one stable sort), however deep or wide the tree."""
        order = np.argsort(self.depth, kind="stable")
        counts = np.bincount(self.depth)
        return tuple(np.split(order, np.cumsum(counts)[:-1]))

    @cached_property
    def child_lists(self) -> tuple[tuple[int, ...], ...]:
        """Children of every segment in index order, ``child_lists[i]`` (built once, ``O(n_segments)``)."""
        out: list[list[int]] = [[] for _ in range(self.n_segments)]
        for i, pa in enumerate(self.parents.tolist()[1:], start=1):
            out[pa].append(i)
        return tuple(tuple(c) for c in out)

    @cached_property
    def ancestor_matrix(self) -> NDArray[np.float64]:
        """``A[i, k] = 1`` when segment ``k`` is ``i`` or one of its ancestors, the root excluded: the sum over
        ``k`` of ``A[i, k] * (world offset of k)`` is the position of ``i`` relative to the root.

        Dense ``(n_segments, n_segments)``: ``8 n^2`` bytes, built on first use only. Nothing in inertia needs it
        (forward kinematics walks :attr:`levels`, linear in the segments); it is kept for callers that want the
        matrix itself, and refused above 8,192 segments (512 MiB) with a :class:`ValidationError`."""
        n = self.n_segments
        if n > _MAX_DENSE_SEGMENTS:
            raise ValidationError(f"ancestor_matrix of {n} segments would need {8 * n * n / 2**30:.1f} GiB; it is "
                                  f"built for at most {_MAX_DENSE_SEGMENTS} segments (walk Skeleton.levels instead)")
        a = np.zeros((n, n))
        for idx in self.levels[1:]:
            a[idx] = a[self.parents[idx]]
            a[idx, idx] = 1.0
        a.setflags(write=False)
        return a

    def children(self, segment: str | int) -> tuple[int, ...]:
        return self.child_lists[self.index(segment)]

    def is_leaf(self, segment: str | int) -> bool:
        return len(self.children(segment)) == 0

    def index(self, name: str | int) -> int:
        """Index of a segment by its name, a body-model alias (``"pelvis"``), or an int index."""
        if isinstance(name, int | np.integer):
            i = int(name)
            if not -self.n_segments <= i < self.n_segments:
                raise ValidationError(f"segment index {i} out of range for {self.n_segments} segments")
            return i % self.n_segments
        index = self._index
        if name in index:
            return index[name]
        if name in self.aliases:
            return index[self.aliases[name]]
        raise ValidationError(
            f"no segment {name!r}; segments: {', '.join(self.names)}"
            + (f"; body-model names: {', '.join(self.aliases)}" if self.aliases else ""))

    def name_of(self, segment: str | int) -> str:
        return self.names[self.index(segment)]

    def zero_length(self, tol: float = 1e-9) -> tuple[str, ...]:
        """Non-root segments whose incoming bone is shorter than ``tol`` m (origin coincides with the parent's)."""
        return tuple(self.names[i] for i in range(1, self.n_segments) if self.lengths[i] < tol)

    def rest_positions(self) -> NDArray[np.float64]:
        """Segment origins at rest (all orientations identity), root at its offset, m, ``(n_segments, 3)``.

        At rest g^FK is the sum of the offsets along the path from the root (parents precede their children)."""
        pos = np.array(self.offsets, dtype=np.float64)
        for i in range(1, self.n_segments):
            pos[i] += pos[self.parents[i]]
        return pos

    def with_aliases(self, aliases: Mapping[str, str]) -> Skeleton:
        return Skeleton(self.names, self.parents, self.offsets, self.end_offsets, aliases, self.bvh_channels,
                        dict(self.metadata))

    # --- construction ---
    @classmethod
    def from_bvh_hierarchy(
        cls,
        names: Sequence[str],
        parents: ArrayLike,
        offsets_cm_y_up: ArrayLike,
        end_sites_cm_y_up: Mapping[int, ArrayLike] | None = None,
        *,
        bvh_channels: tuple[tuple[str, ...], ...] | None = None,
        aliases: Mapping[str, str] | None = None,
        metadata: dict[str, Any] | None = None,
        scale: float = 0.01,
    ) -> Skeleton:
        """Build from BVH numbers in centimetres, Y up: converts to m (``scale``) and Z up."""
        off = np.asarray(offsets_cm_y_up, dtype=np.float64) @ Y_UP_TO_Z_UP.T * scale
        ends = np.full_like(off, np.nan)
        for i, e in (end_sites_cm_y_up or {}).items():
            ends[int(i)] = Y_UP_TO_Z_UP @ np.asarray(e, dtype=np.float64) * scale
        return cls(tuple(names), np.asarray(parents), off, ends, dict(aliases or {}), bvh_channels,
                   dict(metadata or {}))

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable description (m, Z up)."""
        return {
            "names": list(self.names),
            "parents": self.parents.tolist(),
            "offsets": self.offsets.tolist(),
            "end_offsets": [None if not np.all(np.isfinite(e)) else e.tolist() for e in self.end_offsets],
            "aliases": dict(self.aliases),
            "bvh_channels": None if self.bvh_channels is None else [list(c) for c in self.bvh_channels],
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Skeleton:
        ends = np.array([[np.nan] * 3 if e is None else e for e in d["end_offsets"]], dtype=float)
        ch = d.get("bvh_channels")
        return cls(tuple(d["names"]), np.asarray(d["parents"]), np.asarray(d["offsets"], dtype=float), ends,
                   dict(d.get("aliases", {})), None if ch is None else tuple(tuple(c) for c in ch))
