"""Motion-reconstruction benchmark (issue 19), printed as JSON.

    INERTIA_DATA=DIR python benchmarks/reconstruct.py [--db DB.npz] [--frames 256] [--ref-frames 2]

Throughput of the runtime (thesis eqs. 5.22-5.32; ideal features, 5 sensors, k = 33, all features) on the Bandai
database with the ``running`` family held out, as in its leave-one-task-family-out fold: ``--frames`` query frames
(every 10th running frame) against the other families' rows. The production path
(:class:`inertia.reconstruct.Reconstructor`) is timed next to the plain baseline, the straightforward float64
reference of the tests (``tests/reconstruct/reference.py``: one query and one training row at a time, relative
heights by forward kinematics of every rotated shape), on ``--ref-frames`` of the same queries; the two are also
compared on those frames (same neighbours, largest pose difference). ``--db`` reuses a database built by
``inertia reconstruct build-db``; without it the database is built from the data home first (timed).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from _common import emit

from inertia.reconstruct import Reconstructor
from inertia.reconstruct.database import ShapeDatabase


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--db", type=Path, default=None)
    ap.add_argument("--frames", type=int, default=256)
    ap.add_argument("--ref-frames", type=int, default=2)
    a = ap.parse_args()
    out: dict = {}
    t0 = time.perf_counter()
    if a.db is None:
        from inertia.reconstruct.protocols import bandai_database

        db = bandai_database()
        out["build_s"] = time.perf_counter() - t0
    else:
        db = ShapeDatabase.load(a.db)
        out["load_s"] = time.perf_counter() - t0
    fam = np.array([db.recordings[r]["family"] for r in db.recording])
    train = db.subset(fam != "running")
    rows = np.flatnonzero(fam == "running")[::10][: a.frames]
    feats = db.features(rows)
    recon = Reconstructor(train, k=33)
    t = time.perf_counter()
    rec = recon.reconstruct(feats)
    prod_s = time.perf_counter() - t
    out["database_rows"] = train.n_rows
    out["production"] = {"frames": len(rows), "seconds": prod_s, "frames_per_s": len(rows) / prod_s,
                         "batch_size": recon.batch_size}

    from tests.reconstruct.reference import reconstruct_one

    n_ref = min(a.ref_frames, len(rows))
    t = time.perf_counter()
    same, worst = 0, 0.0
    for i in range(n_ref):
        q, order, _w = reconstruct_one(train, recon.sensors, feats.orientations[i], feats.ranges[i],
                                       feats.heights[i], 33, recon.gamma)
        same += int(order == rec.neighbours[i].tolist())
        sign = np.sign(np.sum(q * rec.orientations[i], axis=1))[:, None]
        worst = max(worst, float(np.abs(rec.orientations[i] * sign - q).max()))
    ref_s = time.perf_counter() - t
    out["reference"] = {"frames": n_ref, "seconds": ref_s, "frames_per_s": n_ref / ref_s}
    out["speedup"] = out["production"]["frames_per_s"] / out["reference"]["frames_per_s"]
    out["agreement"] = {"frames_with_same_neighbours": same, "frames_compared": n_ref,
                        "max_quaternion_difference": worst}
    emit({"benchmark": "reconstruct", **out})


if __name__ == "__main__":
    main()
