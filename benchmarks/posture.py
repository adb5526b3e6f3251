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
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _common import emit
from sklearn.neighbors import KNeighborsRegressor

from inertia.posture import KNNFingerprint
from inertia.posture._fusion import ArmFusionFilter
from inertia.posture.evaluate import search
from inertia.posture.online import OnlineEstimator, train_model
from inertia.posture.simulate import ThesisPreset, simulate_user
from inertia.posture.thesis import session_arrays


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--users", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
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
          "search_configs": n_cfg, "search_s": search_s, "baseline_loop_search_s_extrapolated": loop_s})


if __name__ == "__main__":
    main()
