"""UJIIndoorLoc protocol: fingerprinting on real WiFi fingerprints (Torres-Sospedra et al., IPIN 2014).

Train on ``trainingData.csv``, test on ``validationData.csv`` (disjoint users and phones). Every choice -
representation, distance, k, p_s, zone-first or flat, bin width - is made by cross-validation on the training file
only, folds grouped by (user, phone) (scikit-learn ``GroupKFold``), scoring a seeded subsample of each held-out
fold. The kNN candidates (:class:`FingerprintGrid`) come from the literature, not from the validation file: the
positive, exponential and powed representations and the Euclidean, Manhattan and Sørensen distances of
Torres-Sospedra et al. (2015, Expert Syst. Appl. 42, 9263-9278), k up to 50, Shepard exponents 1-6 (the thesis's
eq. 2.2), and building-and-floor-first (hierarchical) kNN; the distances of a fold are computed once per
representation and metric (:mod:`inertia.posture._knn_search`). Positions are
EPSG:3857 metres (web-Mercator easting/northing, as in the files); ground metres divide by the projection's local
scale ``1 / cos(latitude)`` (about 1.305 on the campus). A reference position of the radio map is a distinct
(building, floor, space, relative position) of the training file, as the dataset defines it (p-kNN's PMFs are per
reference position); the deterministic kNN keeps every training row (``radio_map="rows"``, as the published 1-NN
baseline does). Quirks handled and counted: training rows that hear no access point (left out of the radio map:
they carry no position information), readings of exactly 0 dBm (kept as measured).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.model_selection import GroupKFold
from sklearn.neighbors import KNeighborsRegressor

from inertia.core.errors import DatasetError
from inertia.core.results import ResultMixin
from inertia.datasets import iter_ujiindoorloc
from inertia.posture._fingerprint import KNNFingerprint, ProbabilisticKNN, vote
from inertia.posture._knn_search import grid_errors, sparse_distance_set
from inertia.posture.features import not_heard_value, rssi_representation
from inertia.posture.results import FingerprintBenchmark, FingerprintScore

__all__ = ["EARTH_RADIUS_M", "FingerprintGrid", "cross_validate", "ground_scale", "load_tables",
           "run_fingerprint_benchmark", "training_table"]

EARTH_RADIUS_M = 6378137.0
"""The sphere radius of EPSG:3857 (m)."""

Progress = Callable[[str, int, int], None]


@dataclass(frozen=True)
class FingerprintGrid(ResultMixin):
    """The candidates cross-validation chooses among (the defaults are what ``inertia posture fingerprint`` runs)."""

    representations: tuple[str, ...] = ("positive", "exponential", "powed")
    metrics: tuple[str, ...] = ("euclidean", "manhattan", "sorensen")
    k: tuple[int, ...] = (1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 12, 15, 20, 25, 30, 40, 50)
    p_s: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    zone_first: tuple[bool, ...] = (False, True)
    pknn_bin_db: tuple[float, ...] = (2.0, 4.0, 8.0)
    pknn_k: tuple[int, ...] = (1, 2, 3, 5, 8)
    sklearn_k: tuple[int, ...] = (1, 3, 5, 7)
    floor_dbm: float = -105.0
    n_splits: int = 4
    n_query: int = 500


def ground_scale(northing_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """EPSG:3857 local scale ``1 / cos(latitude)`` at each northing (m): map metres / scale = ground metres."""
    lat = 2.0 * np.arctan(np.exp(np.asarray(northing_m) / EARTH_RADIUS_M)) - np.pi / 2
    return 1.0 / np.cos(lat)


def load_tables(home: Any = None) -> tuple[Any, Any]:
    """The training and validation :class:`~inertia.io.ujiindoorloc.FingerprintTable` of the data home."""
    out = {}
    for split in ("training", "validation"):
        tables = list(iter_ujiindoorloc(home, split=split))
        if len(tables) != 1:
            raise DatasetError(f"ujiindoorloc: expected one {split} file in the data home, found {len(tables)}")
        out[split] = tables[0]
    return out["training"], out["validation"]


def _score(pred: NDArray[np.float64], true: NDArray[np.float64], b_hat: NDArray[np.int64], b: NDArray[np.int64],
           f_hat: NDArray[np.int64], f: NDArray[np.int64], params: dict[str, Any]) -> FingerprintScore:
    err = np.linalg.norm(pred - true, axis=1)
    return FingerprintScore(mean_error_m=float(err.mean()), median_error_m=float(np.median(err)),
                            mean_error_ground_m=float((err / ground_scale(true[:, 1])).mean()),
                            building_hit_rate=float((b_hat == b).mean()),
                            floor_hit_rate=float(((b_hat == b) & (f_hat == f)).mean()), params=params)


def _knn_key(rep: str, metric: str, k: int, p_s: float, zone_first: bool) -> str:
    return f"{rep}|{metric}|{k}|{p_s:g}|{'zone' if zone_first else 'flat'}"


def _folds(groups: NDArray[np.int64], grid: FingerprintGrid, seed: int) -> list[tuple[NDArray, NDArray]]:
    rng = np.random.default_rng(seed)
    out = []
    for tr, te in GroupKFold(n_splits=grid.n_splits).split(np.zeros(len(groups)), groups=groups):
        q = rng.choice(te, size=min(grid.n_query, len(te)), replace=False)
        out.append((tr, np.sort(q)))
    return out


def training_table(home: Any = None) -> tuple[Any, Any, NDArray[np.intp], dict[str, Any]]:
    """The training rows that hear an access point, the validation table, each training row's reference position
    (distinct building, floor, space, relative position) and the quirks' counts."""
    tr_all, va = load_tables(home)
    heard = np.isfinite(tr_all.rssi).any(axis=1)
    tr = tr_all.subset(heard)
    key = np.stack([tr.building, tr.floor, tr.space, tr.relative_position], axis=1)
    _, ref = np.unique(key, axis=0, return_inverse=True)
    ref = np.asarray(ref).ravel()
    counts = {"training_rows": len(tr_all), "training_rows_without_any_wap": int((~heard).sum()),
              "training_zero_dbm_readings": int((tr_all.rssi == 0).sum()),
              "validation_rows": len(va), "validation_rows_without_any_wap": int((~np.isfinite(va.rssi).any(1)).sum()),
              "validation_zero_dbm_readings": int((va.rssi == 0).sum()), "reference_positions": int(ref.max() + 1),
              "cv_groups_user_phone": len(np.unique(tr.user * 1000 + tr.phone))}
    return tr, va, ref, counts


def cross_validate(tr: Any, ref: NDArray[np.intp], grid: FingerprintGrid, seed: int = 0,
                   progress: Progress | None = None) -> dict[str, Any]:
    """Every candidate's cross-validated mean error (m) on the training table ``tr`` alone: ``{"knn": {key: m},
    "pknn": {...}, "sklearn_knn": {...}}`` (keys ``rep|metric|k|p_s|flat-or-zone``, ``dbm|bin|k``, ``rep|k``)."""
    folds = _folds(tr.user * 1000 + tr.phone, grid, seed)
    pos = tr.position
    zones = tr.building * 10 + tr.floor
    total = len(grid.representations) * 2 + len(grid.pknn_bin_db)
    done = 0

    def tick(stage: str) -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(stage, done, total)

    cv: dict[str, Any] = {"knn": {}, "pknn": {}, "sklearn_knn": {}}
    for rep in grid.representations:
        X = rssi_representation(tr.rssi, rep, grid.floor_dbm)
        nh = not_heard_value(rep, grid.floor_dbm)
        errs: dict[str, list[float]] = {}
        for fit_i, q in folds:
            for metric, D in sparse_distance_set(X[q], X[fit_i], grid.metrics, nh).items():
                for (k, p_s, zf), e in grid_errors(D, pos[fit_i], pos[q], zones[fit_i], grid.k, grid.p_s,
                                                   grid.zone_first).items():
                    errs.setdefault(_knn_key(rep, metric, k, p_s, zf), []).append(float(e.mean()))
        cv["knn"].update({c: float(np.mean(v)) for c, v in errs.items()})
        tick(f"knn {rep}")
        skl: dict[int, list[float]] = {}
        for fit_i, q in folds:
            r = KNeighborsRegressor(n_neighbors=max(grid.sklearn_k)).fit(X[fit_i], pos[fit_i])
            nb = r.kneighbors(X[q], return_distance=False)  # uniform weights: predict = mean of the k nearest
            for k in grid.sklearn_k:
                e = np.linalg.norm(pos[fit_i][nb[:, :k]].mean(axis=1) - pos[q], axis=1)
                skl.setdefault(k, []).append(float(e.mean()))
        cv["sklearn_knn"].update({f"{rep}|{k}": float(np.mean(v)) for k, v in skl.items()})
        tick(f"sklearn {rep}")
    Xd = rssi_representation(tr.rssi, "dbm", grid.floor_dbm)
    for b in grid.pknn_bin_db:
        errs = {}
        for fit_i, q in folds:
            m = ProbabilisticKNN(k=max(grid.pknn_k), bin_db=b).fit(Xd[fit_i], pos[fit_i], groups=ref[fit_i])
            p, idx = m.kneighbors(Xd[q])
            for k in grid.pknn_k:
                w = p[:, :k] / p[:, :k].sum(axis=1, keepdims=True)
                e = np.linalg.norm(np.einsum("qk,qkd->qd", w, m.positions_[idx[:, :k]]) - pos[q], axis=1)
                errs.setdefault(f"dbm|{b:g}|{k}", []).append(float(e.mean()))
        cv["pknn"].update({c: float(np.mean(v)) for c, v in errs.items()})
        tick(f"pknn bin {b:g} dB")

    return cv


def run_fingerprint_benchmark(home: Any = None, grid: FingerprintGrid | None = None, seed: int = 0,
                              progress: Progress | None = None) -> FingerprintBenchmark:
    """Run the protocol of the module docstring; returns our kNN, p-kNN and scikit-learn kNN on the validation file.

    ``progress(stage, done, total)`` is called after each cross-validation candidate (the library never prints).
    """
    grid = grid or FingerprintGrid()
    tr, va, ref, counts = training_table(home)
    counts.update(cv_folds=grid.n_splits, cv_queries_per_fold=grid.n_query)
    pos = tr.position
    zones = tr.building * 10 + tr.floor
    cv = cross_validate(tr, ref, grid, seed, progress)

    # the choices, made on the training file only
    best = min(cv["knn"], key=cv["knn"].get)
    rep, metric, k, p_s, zf = best.split("|")
    k, p_s, zf = int(k), float(p_s), zf == "zone"
    Xtr, Xva = rssi_representation(tr.rssi, rep, grid.floor_dbm), rssi_representation(va.rssi, rep, grid.floor_dbm)
    knn = KNNFingerprint(k=k, p_s=p_s, metric=metric, radio_map="rows", zone_first=zf).fit(Xtr, pos, zones=zones)
    zone_hat = knn.predict_zone(Xva)
    knn_score = _score(knn.predict(Xva), va.position, zone_hat // 10, va.building, zone_hat % 10, va.floor,
                       {"representation": rep, "metric": metric, "k": k, "p_s": p_s, "zone_first": zf,
                        "zone": "building * 10 + floor", "radio_map": "rows", "floor_dbm": grid.floor_dbm,
                        "cv_mean_error_m": cv["knn"][best], "cv_candidates": len(cv["knn"])})

    _, b, pk = min(cv["pknn"], key=cv["pknn"].get).split("|")
    b, pk = float(b), int(pk)
    pm = ProbabilisticKNN(k=pk, bin_db=b).fit(rssi_representation(tr.rssi, "dbm", grid.floor_dbm), pos, groups=ref)
    Xvd = rssi_representation(va.rssi, "dbm", grid.floor_dbm)
    p, idx = pm.kneighbors(Xvd)
    ref_b = np.zeros(ref.max() + 1, dtype=np.int64)
    ref_f = np.zeros_like(ref_b)
    ref_b[ref], ref_f[ref] = tr.building, tr.floor
    wp = p / p.sum(axis=1, keepdims=True)
    pknn_score = _score(pm.predict(Xvd), va.position, vote(ref_b, idx, wp), va.building,
                        vote(ref_f * 10 + ref_b, idx, wp) // 10, va.floor,
                        {"representation": "dbm", "bin_db": b, "k": pk, "pmf_floor": pm.pmf_floor,
                         "radio_map": "reference positions", "cv_mean_error_m": cv["pknn"][f"dbm|{b:g}|{pk}"]})

    srep, sk = min(cv["sklearn_knn"], key=cv["sklearn_knn"].get).split("|")
    sk = int(sk)
    Str, Sva = rssi_representation(tr.rssi, srep, grid.floor_dbm), rssi_representation(va.rssi, srep, grid.floor_dbm)
    sr = KNeighborsRegressor(n_neighbors=sk).fit(Str, pos)
    sd, sidx = sr.kneighbors(Sva)
    sw = np.ones_like(sd) / sk
    skl_score = _score(sr.predict(Sva), va.position, vote(tr.building, sidx, sw), va.building,
                       vote(tr.floor * 10 + tr.building, sidx, sw) // 10, va.floor,
                       {"representation": srep, "n_neighbors": sk, "weights": "uniform", "metric": "minkowski p=2",
                        "cv_mean_error_m": cv["sklearn_knn"][f"{srep}|{sk}"]})

    # correctness: our kNN equals scikit-learn's on identical settings (Euclidean, k=3, Shepard p_s=2, every row),
    # on the validation rows whose 3rd and 4th neighbours are not tied (a tie lets either library pick either row)
    same = KNNFingerprint(k=3, p_s=2.0, metric="euclidean", radio_map="rows").fit(Str, pos)
    d4, _ = same.kneighbors(Sva, n_neighbors=4)
    untied = d4[:, 2] < d4[:, 3] * (1 - 1e-9)
    ref_model = KNeighborsRegressor(n_neighbors=3, weights=lambda dd: 1.0 / (dd ** 2.0 + 1e-4),
                                    algorithm="brute").fit(Str, pos)
    diff = float(np.abs(same.predict(Sva[untied]) - ref_model.predict(Sva[untied])).max())
    counts["sklearn_equal_rows_compared"] = int(untied.sum())
    counts["sklearn_equal_rows_tied_left_out"] = int((~untied).sum())
    return FingerprintBenchmark(knn=knn_score, pknn=pknn_score, sklearn_knn=skl_score, sklearn_equal_max_diff_m=diff,
                                counts=counts, cv=cv)
