"""Databases too large to hold as a :class:`~inertia.reconstruct.database.ShapeDatabase` (issue 20, item 4: N = 10 M):
the rows of :func:`inertia.reconstruct.augment.augmented_database` built chunk by chunk, keeping only what the
searches and the reconstruction read.

10 M rows of the float64 database are 13.4 GiB (shapes and positions of every row, sensor positions, ranges). A
search reads only the features of eq. 5.21 and the sensor positions of eq. 5.26; the reconstruction (eqs. 5.31-5.32)
reads the shapes of the k winners. So :func:`build_store` keeps, per row,

- the features in :class:`~inertia.reconstruct._fast.FastSearch`'s float32 feature-major layout (152 bytes: 16
  relative-orientation components, 10 ranges, 12 relative sensor positions), which
  :class:`~inertia.reconstruct.approx.ApproxSearch` reads too, through transposed views (no second copy);
- the rows' own relative heights (float32, 16 bytes), for the approximate index's embedding;
- the shapes (float32, 84 bytes for Bandai's 21 non-reference segments) in a ``.npy`` file written by plain file
  writes (not through a memory map, which would keep the written pages in the process), read back memory-mapped
  (:func:`numpy.lib.format.open_memmap`), so only the pages of the winners' rows are touched.

Positions are not kept (they are only needed for the metrics against the database's own rows). The float32 shapes
differ from the float64 ones by < 6e-8 per component, below what the interpolation of eq. 5.31 resolves.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
from numpy.lib.format import open_memmap
from numpy.typing import NDArray

from inertia.core.atomic import check_writable
from inertia.core.errors import ValidationError
from inertia.reconstruct import _fast
from inertia.reconstruct.approx import _own_heights
from inertia.reconstruct.augment import augmented_chunks
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.features import SENSORS, Features

__all__ = ["Prebuilt", "ScaleStore", "build_store"]


class ScaleStore:
    """What :func:`build_store` keeps of ``n_rows`` rows (module docstring).

    Attributes
    ----------
    fast : the float32 features, :class:`~inertia.reconstruct._fast.FastPrepared` (all five sensors).
    heights : ``(N, 4)`` float32 m, each row's own relative heights (eq. 5.26 with its own pelvis orientation).
    shapes : ``(N, S - 1, 4)`` float32, memory-mapped read-only from :attr:`shapes_path`.
    database : a :class:`~inertia.reconstruct.database.ShapeDatabase` over :attr:`shapes` for
        :class:`~inertia.reconstruct.Reconstructor` (its other row arrays are read-only zero views: use it with a
        :class:`Prebuilt` search only, never for features or metrics).
    """

    def __init__(self, fast: _fast.FastPrepared, heights: NDArray[np.float32], shapes_path: Path,
                 template: ShapeDatabase, metadata: dict[str, Any]) -> None:
        self.fast = fast
        self.heights = heights
        self.shapes_path = shapes_path
        self.shapes = open_memmap(shapes_path, mode="r")
        self.metadata = metadata
        n, t = self.shapes.shape[0], template
        zeros = {"absolute": (n, 4), "positions": (n, t.skeleton.n_segments, 3),
                 "sensor_positions": (n, len(t.placements), 3), "ranges": (n, t.ranges.shape[1])}
        kw: dict[str, Any] = {k: np.broadcast_to(np.zeros(1), shp) for k, shp in zeros.items()}
        kw.update(recording=np.broadcast_to(np.zeros(1, np.int32), (n,)),
                  frame=np.broadcast_to(np.zeros(1, np.int32), (n,)))
        self.database = ShapeDatabase(t.skeleton, t.reference, t.placements, shapes=self.shapes,
                                      recordings=t.recordings[:1], metadata=metadata, skeletons=t.skeletons, **kw)

    @property
    def n_rows(self) -> int:
        return int(self.heights.shape[0])

    def approx_arrays(self) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]:
        """``ro`` ``(N, 4, 4)``, ``rr`` ``(N, 10)``, ``c`` ``(N, 4, 3)``: row-major views of :attr:`fast`."""
        return self.fast.ro.transpose(2, 0, 1), self.fast.rr.T, self.fast.c.transpose(2, 0, 1)

    def nbytes(self) -> dict[str, int]:
        """Bytes of each part: features and heights in memory, shapes on disk."""
        return {"features_float32": self.fast.nbytes, "heights_float32": int(self.heights.nbytes),
                "shapes_float32_on_disk": int(self.shapes.nbytes)}


def build_store(db: ShapeDatabase, n_rows: int, out_dir: str | PathLike[str], *, seed: int = 0,
                sigma_rad: float = float(np.deg2rad(1.0)), mirror: bool = True, chunk: int = 250_000,
                progress: Callable[[int, int], None] | None = None) -> ScaleStore:
    """The rows of ``augmented_database(db, n_rows, seed=seed, sigma_rad=sigma_rad, mirror=mirror)``, kept as the
    module docstring says; the shapes go to ``out_dir/shapes.npy``.

    Parameters
    ----------
    db : the shared database (its rows come first).
    n_rows : rows to build.
    out_dir : folder of the shapes file (created).
    seed, sigma_rad, mirror : as :func:`inertia.reconstruct.augment.augmented_database`.
    chunk : rows made at once (the transient memory: about 4 kB per row).
    progress : ``(rows done, n_rows)``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = check_writable(out / "shapes.npy")
    n_seg = db.shapes.shape[1]
    sensors = SENSORS
    nb = len(sensors) - 1
    ro = np.empty((nb, 4, n_rows), np.float32)
    rr = np.empty((db.ranges.shape[1], n_rows), np.float32)
    c = np.empty((nb, 3, n_rows), np.float32)
    h = np.empty((n_rows, nb), np.float32)
    head = open_memmap(path, mode="w+", dtype=np.float32, shape=(n_rows, n_seg, 4))
    offset = head.offset
    del head
    done = 0
    with open(path, "r+b") as fh:
        for part in augmented_chunks(db, n_rows, seed=seed, sigma_rad=sigma_rad, mirror=mirror, chunk=chunk):
            m = len(part["frame"])
            view = ShapeDatabase(db.skeleton, db.reference, db.placements, recordings=db.recordings,
                                 skeletons=db.skeletons, **part)
            e = slice(done, done + m)
            ro[:, :, e] = view.feature_ro(sensors).transpose(1, 2, 0)
            rr[:, e] = view.feature_rr(sensors).T
            cs = view.relative_sensor_positions(sensors)
            c[:, :, e] = cs.transpose(1, 2, 0)
            h[e] = _own_heights(view.absolute, cs)
            fh.seek(offset + done * n_seg * 4 * 4)
            fh.write(np.ascontiguousarray(part["shapes"], dtype=np.float32).tobytes())
            done += m
            if progress is not None:
                progress(done, n_rows)
    if done != n_rows:
        raise ValidationError(f"built {done} rows, expected {n_rows}")
    meta = {**db.metadata, "augmented": {"from_rows": db.n_rows, "seed": seed, "sigma_rad": sigma_rad,
                                         "mirror": mirror, "rows": n_rows}}
    return ScaleStore(_fast.FastPrepared(sensors, ro, rr, c, None), h, path, db, meta)


class Prebuilt:
    """A :class:`~inertia.reconstruct._search.NeighbourSearch` whose ``prepare`` returns a state built beforehand
    (a :class:`ScaleStore`'s features, an index over them), so that ``Reconstructor(store.database, ...)`` never
    reads the rows' features itself."""

    def __init__(self, search: Any, prepared: Any) -> None:
        self.search = search
        self.prepared = prepared

    def prepare(self, db: ShapeDatabase, sensors: Sequence[str]) -> Any:
        if tuple(sensors) != tuple(self.prepared.sensors):
            raise ValidationError(f"this prebuilt search holds the sensors {tuple(self.prepared.sensors)}, "
                                  f"not {tuple(sensors)}")
        return self.prepared

    def query(self, prepared: Any, features: Features, k: int,
              gamma: Mapping[str, float]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        return self.search.query(prepared, features, k, gamma)

    def neighbours(self, prepared: Any, features: Features, k: int,
                   gamma: Mapping[str, float]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        return self.search.neighbours(prepared, features, k, gamma)
