"""The learned peer against the nearest-neighbour method on part 1's leave-one-task-family-out folds (issue 21,
item 3): the same folds (:func:`inertia.reconstruct.experiments.family_folds`), the same query frames, the same
features (ideal, or the realistic table of :func:`inertia.reconstruct.realistic.feature_table`, on which the peer
is also *trained*, as a user would), the same metrics (:func:`inertia.reconstruct.evaluate.score_frames`: e^P of
eq. 5.33, e^O of eq. 5.34, the peers' joint position error and jitter).

Hyperparameters: per outer fold, each network of :data:`GRID` is trained on the fold's training families but one
(the largest, the *inner* validation family) for ``select_epochs`` epochs and scored by e^O on that family; the
best is retrained on all the fold's training families (early stopping on a split of their recordings). The
held-out family is never seen before its test. The choice is made on the first input kind (ideal when asked) and
reused for the others.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from sklearn.base import clone

from inertia.reconstruct._runtime import Reconstructor
from inertia.reconstruct._search import NeighbourSearch
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.evaluate import (
    FeatureSource,
    _result,
    evaluate_rows,
    frame_latency_ms,
    ideal_source,
    score_frames,
)
from inertia.reconstruct.experiments import _mean, family_folds
from inertia.reconstruct.features import SENSORS, Features
from inertia.reconstruct.learned import PeerNetwork, train_peer
from inertia.reconstruct.realistic import table_source
from inertia.reconstruct.results import FoldResult, StudyResult

__all__ = ["GRID", "peer_study", "select_network"]

GRID: tuple[dict[str, Any], ...] = ({"width": 128, "depth": 2}, {"width": 256, "depth": 2},
                                    {"width": 256, "depth": 3})
"""The networks compared on the inner split (learning rate 1e-3, batches of 512, Adam)."""

Progress = Callable[[str, int, int], None]


def _families(db: ShapeDatabase, rows: np.ndarray) -> np.ndarray:
    fam = np.array([r["family"] for r in db.recordings])
    return fam[db.recording[rows]]


def select_network(db: ShapeDatabase, train_rows: np.ndarray, source: FeatureSource, base: PeerNetwork,
                   grid: Sequence[Mapping[str, Any]] = GRID, select_epochs: int = 3
                   ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The grid point with the lowest e^O (deg) on the largest family of ``train_rows``, each trained on the
    other families of ``train_rows`` for at most ``select_epochs`` epochs. Returns it and every point's score."""
    fam = _families(db, train_rows)
    names, counts = np.unique(fam, return_counts=True)
    inner = str(names[np.argmax(counts)])
    fit_rows, val_rows = train_rows[fam != inner], train_rows[fam == inner]
    scores = []
    for point in grid:
        net = clone(base).set_params(**point, max_epochs=min(select_epochs, base.max_epochs))
        peer = train_peer(db, fit_rows, features=source(db, fit_rows, SENSORS), network=net)
        q = peer.reconstruct(source(db, val_rows, SENSORS))
        per = score_frames(db, val_rows, q, list(peer.layout.sensor_segments))
        scores.append({**dict(point), "inner_family": inner, "inner_e_o_deg": float(np.degrees(
            per["orientation_error"].mean())), "inner_e_p_cm": float(100 * per["position_error"].mean()),
            "train_s": peer.network.train_s_})
    best = min(range(len(scores)), key=lambda i: scores[i]["inner_e_o_deg"])
    return dict(grid[best]), scores


def _study(name: str, folds: list[FoldResult], settings: dict[str, Any], elapsed: float) -> StudyResult:
    average = _mean([f.evaluation.metrics for f in folds])
    pooled = _mean([f.evaluation.metrics for f in folds], [float(f.evaluation.frames) for f in folds])
    frames = sum(f.evaluation.frames for f in folds)
    t_rec = sum(f.evaluation.frames / f.evaluation.frames_per_s for f in folds)
    for d in (average, pooled):
        d["frames"] = float(frames)
        d["frames_per_s"] = frames / max(t_rec, 1e-9)
    return StudyResult(name, folds, average, pooled, settings, elapsed)


def peer_study(db: ShapeDatabase, tables: Mapping[str, Features | None], *, query_every: int = 1, seed: int = 0,
               k: int = 33, search: NeighbourSearch | None = None, network: PeerNetwork | None = None,
               select: bool = True, grid: Sequence[Mapping[str, Any]] = GRID, select_epochs: int = 3,
               latency_frames: int = 20, families: Sequence[str] | None = None,
               progress: Progress | None = None) -> dict[str, Any]:
    """Peer and nearest-neighbour method on the same folds, query frames and features.

    Parameters
    ----------
    db : the database (all families).
    tables : input kind -> the features of every database row (``None``: the ideal ones), e.g.
        ``{"ideal": None, "virtual": feature_table(...)[0]}``.
    query_every : every n-th frame of a held-out family is a query (1: whole folds).
    seed : the networks' seed.
    k, search : the nearest-neighbour method's settings (all features, γ = 1 each, 5 sensors).
    network : the base hyperparameters (default :class:`PeerNetwork`); ``select``: choose width and depth per
        fold on the inner split (module docstring), else use ``network`` as it is.

    Returns ``{"inputs": {kind: {"peer": StudyResult dict, "nearest_neighbour": StudyResult dict, "folds": [per
    fold: train_s, epochs, chosen, selection, latency of both]}}, ...}``.
    """
    base = clone(network if network is not None else PeerNetwork()).set_params(seed=seed)
    t0 = time.perf_counter()
    folds = family_folds(db, families)
    chosen: dict[str, dict[str, Any]] = {}
    out: dict[str, Any] = {}
    for kind, table in tables.items():
        src: FeatureSource = ideal_source if table is None else table_source(table)
        peer_folds, nn_folds, extra = [], [], []
        t_kind = time.perf_counter()
        for j, (fam, recs) in enumerate(folds):
            if progress is not None:
                progress(f"{kind} {fam}", j, len(folds))
            test = np.isin(db.recording, recs)
            train_rows, rows = np.flatnonzero(~test), np.flatnonzero(test)[::query_every]
            train = db.without(recs)
            files = [str(db.recordings[i]["file"] or db.recordings[i]["name"]) for i in recs]
            info: dict[str, Any] = {"family": fam}
            if select and fam not in chosen:
                chosen[fam], info["selection"] = select_network(db, train_rows, src, base, grid, select_epochs)
            params = chosen.get(fam, {})
            info["chosen"] = params
            t_fold = time.perf_counter()
            peer = train_peer(db, train_rows, features=src(db, train_rows, SENSORS),
                              network=clone(base).set_params(**params))
            info.update({"train_s": peer.network.train_s_, "epochs": peer.network.n_epochs_,
                         "best_epoch": peer.network.best_epoch_, "train_rows": int(train_rows.size),
                         "validation_rows": peer.network.n_val_})
            feats = src(db, rows, SENSORS)
            peer.reconstruct(feats.slice(0, 8))  # warm up
            t = time.perf_counter()
            q = peer.reconstruct(feats)
            t_inf = time.perf_counter() - t
            per = score_frames(db, rows, q, list(peer.layout.sensor_segments))
            per["relative_position"] = per["relative_orientation"] = np.full(len(rows), np.nan)
            settings = {"method": "peer", **peer.network.get_params(), "sensors": list(SENSORS),
                        "features": ["ro", "rr", "rh"], "rows": train.n_rows}
            peer_res = _result(db, rows, per, t_inf, settings, [], time.perf_counter() - t_fold)
            peer_folds.append(FoldResult(fam, files, train.n_rows, peer_res))
            nn_res, _ = evaluate_rows(train, db, rows, k=k, search=search, bounds_every=0, batch_size=256,
                                      source=src)
            nn_folds.append(FoldResult(fam, files, train.n_rows, nn_res))
            recon = Reconstructor(train, k=k, search=search, batch_size=256)
            recon.reconstruct(feats.slice(0, 4))
            info["latency"] = {"peer": frame_latency_ms(peer.reconstruct, feats, latency_frames),
                               "nearest_neighbour": frame_latency_ms(recon.reconstruct, feats, latency_frames)}
            extra.append(info)
        elapsed = time.perf_counter() - t_kind
        common = {"query_every": query_every, "rows": db.n_rows, "folds": "leave one task family out",
                  "inputs": kind}
        out[kind] = {"peer": _study(f"peer {kind}", peer_folds, {**common, "seed": seed}, elapsed).to_dict(),
                     "nearest_neighbour": _study(f"nearest neighbour {kind}", nn_folds, {**common, "k": k},
                                                 elapsed).to_dict(),
                     "folds": extra}
    return {"inputs": out, "seed": seed, "k": k, "query_every": query_every, "select": select,
            "grid": [dict(g) for g in grid], "select_epochs": select_epochs, "base": base.get_params(),
            "elapsed_s": time.perf_counter() - t0}

