"""A straightforward float64 implementation of thesis eqs. 5.22-5.32, one query and one training row at a time,
written from the thesis text (not from the production code): eq. 5.23 with |w|, eq. 5.26-5.27 by forward kinematics
of every rotated training shape, eq. 5.28 twice, eq. 5.29, a stable sort, eq. 5.31 with the sign of each
neighbour aligned to the nearest one, eq. 5.32, then the sensor segments replaced by their measurements."""

from __future__ import annotations

import math

import numpy as np

from inertia.body import forward_kinematics
from inertia.core import rotations as rot


def alpha(p, q):
    w = rot.multiply(rot.inverse(p), q)[0]
    return 2.0 * math.acos(min(1.0, abs(w)))


def weights(d):
    mx = max(d)
    num = [mx - x for x in d]
    s = sum(num)
    if s <= 0:
        return [1.0 / len(d)] * len(d)
    return [x / s for x in num]


def reconstruct_one(db, sensors, q_sensors, ranges, heights, k, gamma):
    """One frame: q_sensors (B, 4) segment-to-world (pelvis first), ranges (C(B,2),), heights (B-1,)."""
    from inertia.reconstruct.features import SENSORS, sensor_pairs

    n_rows = db.n_rows
    ref = db.reference
    q_ref = q_sensors[0]
    q_rel = [rot.multiply(rot.inverse(q_ref), q_sensors[b]) for b in range(1, len(sensors))]
    cols = [db.shape_column(s) for s in sensors[1:]]
    all_pairs = sensor_pairs(SENSORS)
    pair_cols = [all_pairs.index(p) for p in sensor_pairs(sensors)]
    d_ro, d_rr, d_rh = [], [], []
    for n in range(n_rows):
        d_ro.append(sum(alpha(q_rel[i], db.shapes[n, cols[i]]) for i in range(len(cols))) / len(cols))
        d_rr.append(math.sqrt(sum((ranges[i] - db.ranges[n, c]) ** 2 for i, c in enumerate(pair_cols))))
        # eq. 5.27: rotate the training shape by the measured q~, forward kinematics, sensor positions
        glob = np.empty((db.skeleton.n_segments, 4))
        glob[ref] = q_ref
        for j, o in enumerate(db.others):
            glob[o] = rot.multiply(q_ref, db.shapes[n, j])
        skel = db.skeleton_of(int(db.recording[n]))
        pos = forward_kinematics(skel, glob[None], anchor=ref)[0]
        c = []
        for s in sensors:
            pl = db.placements[SENSORS.index(s)]
            i = skel.index(pl.segment)
            c.append(pos[i] + rot.rotate(glob[i], np.asarray(pl.offset)))
        h_bar = [c[b][2] - c[0][2] for b in range(1, len(sensors))]
        d_rh.append(math.sqrt(sum((heights[i] - h_bar[i]) ** 2 for i in range(len(h_bar)))))
    d = [0.0] * n_rows
    for name, dist in (("ro", d_ro), ("rr", d_rr), ("rh", d_rh)):
        g = gamma.get(name, 0.0)
        if g > 0:
            w = weights(dist)
            d = [d[n] - g * (math.log(w[n]) if w[n] > 0 else -math.inf) for n in range(n_rows)]
    order = sorted(range(n_rows), key=lambda n: (d[n], n))[:k]
    dk = [d[n] for n in order]
    wk = weights(dk) if k > 1 else [1.0]
    first = db.shapes[order[0]]
    shape = np.zeros_like(first)
    for w, n in zip(wk, order, strict=True):
        s = db.shapes[n].copy()
        for j in range(s.shape[0]):
            if float(np.dot(s[j], first[j])) < 0:
                s[j] = -s[j]
        shape += w * s
    shape /= np.linalg.norm(shape, axis=1, keepdims=True)
    out = np.empty((db.skeleton.n_segments, 4))
    out[ref] = q_ref
    for j, o in enumerate(db.others):
        out[o] = rot.multiply(q_ref, shape[j])
    # not in the thesis (one decision of the runtime): segments above the reference (a mocap helper root) are not
    # body segments and are set to the world frame
    p = int(db.skeleton.parents[ref])
    while p >= 0:
        out[p] = [1.0, 0.0, 0.0, 0.0]
        p = int(db.skeleton.parents[p])
    for b, s in enumerate(sensors):
        out[db.sensor_segment(s)] = q_sensors[b]
    return out, order, wk
