"""Posture benchmark (issue 18), printed as JSON.

    PYTHONPATH=src python benchmarks/posture.py [--users 2] [--seed 0]

- ``online_latency_ms_per_packet``: :class:`inertia.posture.online.OnlineEstimator.step` (both targets: kNN with
  Shepard weights, pitch, the recursive chain) over a simulated online session of the thesis preset, per packet;
  its plain baseline: scikit-learn ``KNeighborsRegressor.predict`` on one row per target and packet (the radio part
  alone, through the library's general-purpose entry point).
- ``fusion_latency_ms_per_packet``: :class:`inertia.posture._fusion.ArmFusionFilter.update` per packet.
- ``search_s``: the exhaustive vectorised search (127 anchor subsets x k x p_s x 2 distances, and p-kNN) of
  target 1, hybrid, over ``--users`` users; its plain baseline: one :class:`KNNFingerprint` fit + predict per
  configuration in a Python loop, timed on the first 60 configurations and extrapolated to all of them.
- ``smoother_ms_per_packet``: the offline RTS smoothing of the fusion (:func:`inertia.posture._smoother.smooth_fusion`)
  over the session, per packet.
- ``uji`` (with ``--uji``, when the data home holds UJIIndoorLoc): one cross-validation fold of one representation
  (``positive``, 500 queries) for the three distances: the vectorised search
  (:func:`inertia.posture._knn_search.sparse_distance_set` + ``grid_errors`` over the whole k x p_s x zone grid)
  against its plain baseline, the previous protocol's way (``KNNFingerprint.kneighbors`` with scipy's ``cdist``, one
  call per distance, k and p_s scored from the neighbours, no zone-first).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _common import emit
from sklearn.neighbors import KNeighborsRegressor

from inertia.posture import KNNFingerprint
from inertia.posture._fusion import ArmFusionFilter
from inertia.posture._smoother import smooth_fusion
from inertia.posture.evaluate import search
from inertia.posture.online import OnlineEstimator, train_model
from inertia.posture.simulate import ThesisPreset, simulate_user
from inertia.posture.thesis import session_arrays


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--users", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--uji", action="store_true", help="also time the UJIIndoorLoc search (needs INERTIA_DATA)")
    args = ap.parse_args()
    preset = ThesisPreset()
    pairs = [simulate_user(preset, u, args.seed) for u in range(args.users)]
    model = train_model(pairs)
    on = pairs[0][1]
    names = model.anchor_names
    rss = np.stack([np.column_stack([on[f"T{j}_{a}.rss"] for a in names]) for j in (1, 2)], axis=1)
    acc = np.stack([on[f"T{j}.acc"] for j in (1, 2)], axis=1)
    gyr = np.stack([on[f"T{j}.gyr"] for j in (1, 2)], axis=1)
    n = len(on.time)

    est = OnlineEstimator(model, on.metadata["user"]["name"])
    t0 = time.perf_counter()
    radio = np.stack([est.step(rss[i], acc[i]) for i in range(n)])
    online_ms = (time.perf_counter() - t0) / n * 1e3

    um = model.users[on.metadata["user"]["name"]]
    regs = [KNeighborsRegressor(n_neighbors=min(model.configs[j]["k"], 5)).fit(
        np.asarray(um.fingerprints[j]), np.asarray(um.positions[j])) for j in range(2)]
    filled = np.nan_to_num(rss, nan=-100.0)
    t0 = time.perf_counter()
    for i in range(n):
        for j in range(2):
            regs[j].predict(filled[i, j][None])
    sklearn_ms = (time.perf_counter() - t0) / n * 1e3

    f = ArmFusionFilter(um.segment_lengths_m, um.sensor_distances_m)
    t0 = time.perf_counter()
    for i in range(n):
        f.update(1 / 30, acc[i], gyr[i], radio[i])
    fusion_ms = (time.perf_counter() - t0) / n * 1e3

    t0 = time.perf_counter()
    smooth_fusion(on.time, acc, gyr, radio, um.segment_lengths_m, um.sensor_distances_m)
    smoother_ms = (time.perf_counter() - t0) / n * 1e3

    S1, _ = session_arrays(pairs)
    t0 = time.perf_counter()
    cfg_d, _, _ = search(S1, "deterministic", "hybrid")
    cfg_p, _, _ = search(S1, "probabilistic", "hybrid")
    search_s = time.perf_counter() - t0
    n_cfg = len(cfg_d) + len(cfg_p)

    t0 = time.perf_counter()
    for c in cfg_d[:60]:
        for s in S1:
            ev = s.group >= 0
            m = KNNFingerprint(k=c.k, p_s=c.p_s, metric=c.distance, anchors=[a - 1 for a in c.anchors])
            m.fit(s.fingerprints, s.positions).predict(s.rss[ev])
    loop_s = (time.perf_counter() - t0) / 60 * n_cfg

    emit({"benchmark": "posture", "users": args.users, "packets": n, "seed": args.seed,
          "online_latency_ms_per_packet": online_ms, "online_target_ms": 1.0,
          "baseline_sklearn_knn_ms_per_packet": sklearn_ms, "fusion_latency_ms_per_packet": fusion_ms,
          "search_configs": n_cfg, "search_s": search_s, "baseline_loop_search_s_extrapolated": loop_s,
          "smoother_ms_per_packet": smoother_ms, "uji": _uji() if args.uji else None})


def _uji() -> dict[str, float] | None:
    from inertia.core.errors import DatasetError
    from inertia.posture._knn_search import grid_errors, sparse_distance_set
    from inertia.posture.features import rssi_representation
    from inertia.posture.protocols.ujiindoorloc import FingerprintGrid, _folds, training_table

    try:
        tr, _, _, _ = training_table()
    except DatasetError:
        return None
    grid = FingerprintGrid()
    fit_i, q = _folds(tr.user * 1000 + tr.phone, grid, 0)[0]
    X, pos, zones = rssi_representation(tr.rssi, "positive"), tr.position, tr.building * 10 + tr.floor
    t0 = time.perf_counter()
    n_cand = 0
    for D in sparse_distance_set(X[q], X[fit_i], grid.metrics).values():
        n_cand += len(grid_errors(D, pos[fit_i], pos[q], zones[fit_i], grid.k, grid.p_s, grid.zone_first))
    fast_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    for metric in grid.metrics:
        m = KNNFingerprint(k=max(grid.k), metric=metric, radio_map="rows").fit(X[fit_i], pos[fit_i])
        d, idx = m.kneighbors(X[q])
        for k in grid.k:
            for p_s in grid.p_s:
                w = 1.0 / (d[:, :k] ** p_s + 1e-4)
                np.einsum("qk,qkd->qd", w / w.sum(1, keepdims=True), m.positions_[idx[:, :k]])
    return {"fold_rows": len(fit_i), "queries": len(q), "candidates": n_cand, "vectorised_s": fast_s,
            "baseline_cdist_s": time.perf_counter() - t0}


if __name__ == "__main__":
    main()
