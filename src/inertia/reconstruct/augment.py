"""Larger shape databases from a shared one (issue 20, item 3): seeded copies of every pose with small random joint
rotations, so that no two rows coincide and the neighbours stay well defined.

How, exactly: copy ``c = 1, 2, ...`` of row ``n`` takes the row's segment-to-world orientations (eq. 5.11's shape on
its pelvis orientation), turns them into joint-local rotations (:func:`inertia.body.global_to_local`), multiplies the
local rotation of **every segment below the pelvis** by ``exp(δ)`` with ``δ ~ N(0, σ² I₃)`` (rotation vector, rad,
drawn per row, segment and copy from ``numpy.random.default_rng(SeedSequence(seed).spawn(...))``; σ = 1° by
default: over the chain from the pelvis a segment then moves by ~3° on average), chains them back
(:func:`inertia.body.local_to_global`) and recomputes positions, sensor positions and ranges by forward kinematics
on the row's own skeleton, as :func:`inertia.reconstruct.database.build_database` does for a recording. The pelvis
orientation is kept. A copy row keeps its source row's recording and frame, so a fold that holds out a recording (or
a task family) holds out its copies too (no leakage between folds). The last copy is a seeded random subset of the
rows, to reach exactly ``n_rows``. Not done: left/right mirroring. Bandai's joint-local frames are not mirror images
of each other (e.g. the rest offsets of ``UpperLeg_L``/``_R`` differ in z, of ``Shoulder_L``/``_R`` in y, of
``Foot_L``/``_R`` in x), so a mirrored pose needs each segment's own local reflection; random rotations alone
already make every row distinct.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from inertia.body import Motion, forward_kinematics, global_to_local, local_to_global
from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.reconstruct.database import ShapeDatabase, _body_rows
from inertia.sensors import thesis_sites

__all__ = ["augmented_database", "database_bytes"]


def database_bytes(db: ShapeDatabase) -> int:
    """Bytes of a database's row arrays (shapes, positions, sensor positions, ranges, absolute, recording, frame)."""
    return int(sum(getattr(db, a).nbytes for a in ("absolute", "shapes", "positions", "sensor_positions", "ranges",
                                                    "recording", "frame")))


def _below(db: ShapeDatabase) -> NDArray[np.int64]:
    return db._below_reference()


def _copy(db: ShapeDatabase, rows: NDArray[np.int64], rng: np.random.Generator, sigma: float) -> dict[str, NDArray]:
    """Perturbed copies of ``rows`` (the database arrays), row order kept."""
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
        local = global_to_local(skel, glob)
        delta = rot.from_rotvec(rng.normal(0.0, sigma, (len(sel), len(below), 3)))
        local[:, below] = rot.multiply(local[:, below], delta)
        glob2 = local_to_global(skel, local)
        pos = forward_kinematics(skel, glob2, anchor=db.reference)
        m = Motion(skel, 30.0, glob2, pos)
        out = _body_rows(m, db.reference, thesis_sites(m))  # as build_database: the sites of the row's skeleton
        out["recording"] = db.recording[sel]
        out["frame"] = db.frame[sel]
        for k, v in out.items():
            parts.setdefault(k, []).append(v)
    back = np.argsort(np.concatenate(order), kind="stable")
    return {k: np.concatenate(v)[back] for k, v in parts.items()}


def augmented_database(db: ShapeDatabase, n_rows: int, *, seed: int = 0, sigma_rad: float = float(np.deg2rad(1.0)),
                       chunk: int = 100_000, progress: Callable[[int, int], None] | None = None) -> ShapeDatabase:
    """``db`` followed by perturbed copies of its rows up to exactly ``n_rows`` rows (module docstring).

    Parameters
    ----------
    db : the shared database (its rows come first, unchanged).
    n_rows : rows of the result (``>= db.n_rows``).
    seed : the seed of every random draw.
    sigma_rad : standard deviation of each component of a joint's perturbation rotation vector (rad).
    chunk : rows perturbed at once (memory).
    progress : ``(rows done, n_rows)``.
    """
    if isinstance(n_rows, bool) or not isinstance(n_rows, int | np.integer) or n_rows < db.n_rows or db.n_rows == 0:
        raise ValidationError(f"n_rows must be an integer >= the database's {db.n_rows} rows, got {n_rows!r}")
    if not 0.0 < sigma_rad < 0.5:
        raise ValidationError(f"sigma_rad must be in (0, 0.5) rad, got {sigma_rad!r}")
    n = db.n_rows
    n_copies = -(-(n_rows - n) // n)
    seeds = np.random.SeedSequence(seed).spawn(n_copies + 1)
    pick = np.random.default_rng(seeds[0])
    names = ("absolute", "shapes", "positions", "sensor_positions", "ranges", "recording", "frame")
    arrays = {a: [getattr(db, a)] for a in names}
    done = n
    for c in range(n_copies):
        want = min(n, n_rows - done)
        rows = np.arange(n) if want == n else np.sort(pick.choice(n, want, replace=False))
        rng = np.random.default_rng(seeds[c + 1])
        for a in range(0, len(rows), chunk):
            part = _copy(db, rows[a:a + chunk], rng, sigma_rad)
            for k in names:
                arrays[k].append(part[k].astype(getattr(db, k).dtype, copy=False))
            done += len(rows[a:a + chunk])
            if progress is not None:
                progress(done, n_rows)
    kw = {k: np.concatenate(v) for k, v in arrays.items()}
    meta = {**db.metadata, "augmented": {"from_rows": n, "seed": seed, "sigma_rad": sigma_rad, "copies": n_copies}}
    return ShapeDatabase(db.skeleton, db.reference, db.placements, recordings=db.recordings, metadata=meta,
                         skeletons=db.skeletons, **kw)
