"""Larger shape databases from a shared one (issue 20, item 3): each training row, its left/right mirror, and
seeded copies of both with small random joint rotations, so that no two rows coincide and the neighbours stay well
defined.

How, exactly, from a database of ``n`` rows to ``n_rows``:

1. the ``n`` rows, unchanged;
2. (``mirror=True``, the default) their ``n`` mirrors (:mod:`inertia.reconstruct.mirror`: reflected across a
   vertical plane in the world, ``_L``/``_R`` segments swapped, ``R'_{σ(s)} = M R_s M K_s``), so ``2n`` base rows;
3. copies ``c = 1, 2, ...`` of all ``2n`` base rows (originals first, then mirrors): each takes the base row's
   segment-to-world orientations, turns them into joint-local rotations (:func:`inertia.body.global_to_local`),
   multiplies the local rotation of **every segment below the pelvis** by ``exp(δ)`` with ``δ ~ N(0, σ² I₃)``
   (rotation vector, rad, drawn per row, segment and copy from ``numpy.random.default_rng(SeedSequence(seed)
   .spawn(...)[c])``; σ = 1° by default: over the chain from the pelvis a segment then moves by ~3° on average) and
   chains them back (:func:`inertia.body.local_to_global`); the pelvis orientation is kept. The last copy is a
   seeded random subset of the ``2n`` base rows, to reach exactly ``n_rows``.

Every mirrored or perturbed row's positions, sensor positions and ranges are recomputed by forward kinematics on the
row's own skeleton, as :func:`inertia.reconstruct.database.build_database` does for a recording. A mirror or copy
keeps its source row's recording and frame, so a fold that holds out a recording (or a task family) holds out its
mirrors and copies too (no leakage between folds). :func:`augmented_chunks` yields the rows in order, chunk by chunk,
for databases too large to hold (10 M rows of the float64 database are 13.4 GiB).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
from numpy.typing import NDArray

from inertia.body import Motion, forward_kinematics, global_to_local, local_to_global
from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.reconstruct.database import ShapeDatabase, _body_rows
from inertia.reconstruct.mirror import MirrorMap, mirror_map, mirror_orientations
from inertia.sensors import thesis_sites

__all__ = ["augmented_chunks", "augmented_database", "database_bytes", "database_mirror_map", "mirrored_rows"]


def database_bytes(db: ShapeDatabase) -> int:
    """Bytes of a database's row arrays (shapes, positions, sensor positions, ranges, absolute, recording, frame)."""
    return int(sum(getattr(db, a).nbytes for a in ("absolute", "shapes", "positions", "sensor_positions", "ranges",
                                                    "recording", "frame")))


def _below(db: ShapeDatabase) -> NDArray[np.int64]:
    return db._below_reference()


_NAMES = ("absolute", "shapes", "positions", "sensor_positions", "ranges", "recording", "frame")


def database_mirror_map(db: ShapeDatabase, *, seed: int = 0, sample: int = 5000) -> MirrorMap:
    """The :class:`~inertia.reconstruct.mirror.MirrorMap` of ``db``'s skeleton, its twist choices settled on a seeded
    sample of up to ``sample`` rows."""
    rows = np.sort(np.random.default_rng(seed).choice(db.n_rows, min(sample, db.n_rows), replace=False))
    return mirror_map(db.skeleton, db.global_orientations(rows), db.reference)


def _copy(db: ShapeDatabase, rows: NDArray[np.int64], rng: np.random.Generator | None, sigma: float,
          mm: MirrorMap | None = None) -> dict[str, NDArray]:
    """Rows ``rows`` of ``db``, mirrored (``mm``) and/or perturbed (``rng``), row order kept."""
    parts: dict[str, list[NDArray]] = {}
    below = _below(db)
    skel_of_rec = np.array([r.get("skeleton", 0) for r in db.recordings], dtype=np.int64)
    sk_rows = skel_of_rec[db.recording[rows]]
    order = []
    for s in np.unique(sk_rows):
        sel = rows[sk_rows == s]
        order.append(sel)
        skel = db.skeletons[int(s)]
        glob = db.global_orientations(sel)
        if mm is not None:
            glob = mirror_orientations(glob, mm)
        if rng is not None:
            local = global_to_local(skel, glob)
            delta = rot.from_rotvec(rng.normal(0.0, sigma, (len(sel), len(below), 3)))
            local[:, below] = rot.multiply(local[:, below], delta)
            glob = local_to_global(skel, local)
        pos = forward_kinematics(skel, glob, anchor=db.reference)
        m = Motion(skel, 30.0, glob, pos)
        out = _body_rows(m, db.reference, thesis_sites(m))  # as build_database: the sites of the row's skeleton
        out["recording"] = db.recording[sel]
        out["frame"] = db.frame[sel]
        for k, v in out.items():
            parts.setdefault(k, []).append(v)
    back = np.argsort(np.concatenate(order), kind="stable")
    return {k: np.concatenate(v)[back].astype(getattr(db, k).dtype, copy=False) for k, v in parts.items()}


def mirrored_rows(db: ShapeDatabase, rows: NDArray[np.int64] | None = None,
                  mm: MirrorMap | None = None) -> ShapeDatabase:
    """A database of the mirrors of ``rows`` (default all), in their order (:mod:`inertia.reconstruct.mirror`)."""
    r = np.arange(db.n_rows) if rows is None else np.asarray(rows, dtype=np.int64)
    part = _copy(db, r, None, 0.0, mm if mm is not None else database_mirror_map(db))
    return ShapeDatabase(db.skeleton, db.reference, db.placements, recordings=db.recordings,
                         metadata=dict(db.metadata), skeletons=db.skeletons, **part)


def _check(db: ShapeDatabase, n_rows: int, sigma_rad: float) -> None:
    if isinstance(n_rows, bool) or not isinstance(n_rows, int | np.integer) or n_rows < db.n_rows or db.n_rows == 0:
        raise ValidationError(f"n_rows must be an integer >= the database's {db.n_rows} rows, got {n_rows!r}")
    if not 0.0 < sigma_rad < 0.5:
        raise ValidationError(f"sigma_rad must be in (0, 0.5) rad, got {sigma_rad!r}")


def augmented_chunks(db: ShapeDatabase, n_rows: int, *, seed: int = 0, sigma_rad: float = float(np.deg2rad(1.0)),
                     mirror: bool = True, chunk: int = 100_000) -> Iterator[dict[str, NDArray]]:
    """The rows of :func:`augmented_database` in order, as dicts of the database arrays of at most ``chunk`` rows
    (the first chunk is ``db``'s own rows, whole)."""
    _check(db, n_rows, sigma_rad)
    n = db.n_rows
    mm = database_mirror_map(db, seed=seed) if mirror else None
    yield {k: getattr(db, k)[: n_rows] for k in _NAMES}
    done = n
    if mirror:
        n_mirror = min(n, n_rows - done)
        for a in range(0, n_mirror, chunk):
            rows = np.arange(a, min(a + chunk, n_mirror))
            yield _copy(db, rows, None, 0.0, mm)
        done = min(n_rows, 2 * n)
    n_base = 2 * n if mirror else n
    n_copies = -(-(n_rows - done) // n_base)
    seeds = np.random.SeedSequence(seed).spawn(n_copies + 1)
    pick = np.random.default_rng(seeds[0])
    for c in range(n_copies):
        want = min(n_base, n_rows - done)
        base = np.arange(n_base) if want == n_base else np.sort(pick.choice(n_base, want, replace=False))
        rng = np.random.default_rng(seeds[c + 1])
        for a in range(0, len(base), chunk):
            b = base[a:a + chunk]
            for is_mirror in (False, True):  # originals then mirrors, both in base order
                sel = b[(b >= n) == is_mirror]
                if len(sel):
                    yield _copy(db, sel - n * is_mirror, rng, sigma_rad, mm if is_mirror else None)
            done += len(b)


def augmented_database(db: ShapeDatabase, n_rows: int, *, seed: int = 0, sigma_rad: float = float(np.deg2rad(1.0)),
                       mirror: bool = True, chunk: int = 100_000,
                       progress: Callable[[int, int], None] | None = None) -> ShapeDatabase:
    """``db``, its mirrors, then perturbed copies of both, up to exactly ``n_rows`` rows (module docstring).

    Parameters
    ----------
    db : the shared database (its rows come first, unchanged).
    n_rows : rows of the result (``>= db.n_rows``).
    seed : the seed of every random draw (and of the rows that settle the mirror's twist choices).
    sigma_rad : standard deviation of each component of a joint's perturbation rotation vector (rad).
    mirror : add the left/right mirrors (step 2 of the module docstring).
    chunk : rows made at once (memory). Where rows come from several skeletons, the order of the draws, hence the
        copies, depends on it: keep it to reproduce a database (:func:`inertia.reconstruct.scale.build_store` uses
        250,000; this function 100,000).
    progress : ``(rows done, n_rows)``.
    """
    arrays: dict[str, list[NDArray]] = {a: [] for a in _NAMES}
    done = 0
    for part in augmented_chunks(db, n_rows, seed=seed, sigma_rad=sigma_rad, mirror=mirror, chunk=chunk):
        for k in _NAMES:
            arrays[k].append(part[k])
        done += len(part["frame"])
        if progress is not None:
            progress(done, n_rows)
    kw = {k: np.concatenate(v) for k, v in arrays.items()}
    n = db.n_rows
    n_base = 2 * n if mirror else n
    meta = {**db.metadata, "augmented": {"from_rows": n, "seed": seed, "sigma_rad": sigma_rad, "mirror": mirror,
                                         "copies": -(-(n_rows - min(n_rows, n_base)) // n_base)}}
    return ShapeDatabase(db.skeleton, db.reference, db.placements, recordings=db.recordings, metadata=meta,
                         skeletons=db.skeletons, **kw)
