"""Robust matching against the plain method on the leave-one-task-family-out folds with realistic features (issue
21, item 2; :mod:`inertia.reconstruct.robust`).

Every setting is chosen by **nested cross-validation**: for each outer fold (one held-out family) an inner
leave-one-family-out runs over the *training* families only (each inner family's queries against the database
without the outer and the inner family), the setting with the lowest mean over inner families of e^P is kept, and
the held-out family is scored once with it. The held-out family's rows are neither in an inner database nor among
the inner queries (:func:`choose` is given the training recordings only).

Variants, each against the plain method (γ = 1 for RO, RR, RH) on the same scored frames:

- ``gamma``: (γ^RO, γ^RR, γ^RH) from a grid (eq. 5.29; only ratios matter, so the grid has max γ = 1);
- ``reject``: the range-rejection threshold (m) from a grid (``None``: keep all ranges);
- ``temporal``: the causal re-ranking's ``λ`` from a grid;
- ``combined``: γ chosen first, then the threshold with that γ, then ``λ`` with both.

**Scored frames**: every ``query_every``-th frame of each held-out family (the realistic table's queries). Temporal
consistency needs consecutive frames, so with it *every* frame of the held-out family is reconstructed, in order,
each take a run of its own, and the same every-``query_every``-th frames are scored: the temporal step is the mocap's
(1/30 s), the scores comparable with the other variants'. Inner folds use whole takes too: every
``inner_recordings``-th recording of each inner family (all of it reconstructed for ``λ``, every
``query_every``-th frame of it scored).
"""

from __future__ import annotations

import copy
import itertools
import json
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.atomic import atomic_path
from inertia.core.errors import FileFormatError, ValidationError
from inertia.reconstruct._runtime import Reconstructor
from inertia.reconstruct._search import NeighbourSearch
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.evaluate import score_frames
from inertia.reconstruct.experiments import family_folds
from inertia.reconstruct.features import SENSORS, Features
from inertia.reconstruct.realistic import table_source
from inertia.reconstruct.robust import RobustOptions, candidate_sets, run_starts, select

__all__ = ["GAMMA_VALUES", "THRESHOLDS_M", "TEMPORAL_WEIGHTS", "VARIANTS", "choose", "gamma_grid", "load_table",
           "robust_study", "save_table"]

GAMMA_VALUES = (0.25, 0.5, 1.0)
THRESHOLDS_M = (None, 0.1, 0.15, 0.2, 0.3, 0.5)
TEMPORAL_WEIGHTS = (0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
VARIANTS = ("plain", "gamma", "reject", "temporal", "combined")

Gamma = dict[str, float]


def gamma_grid(values: Sequence[float] = GAMMA_VALUES) -> list[Gamma]:
    """Every (γ^RO, γ^RR, γ^RH) from ``values`` with the largest equal to 1 (eq. 5.29 ranks by ratios only)."""
    out = []
    for g in itertools.product(values, repeat=3):
        if max(g) == 1.0:
            out.append(dict(zip(("ro", "rr", "rh"), (float(v) for v in g), strict=True)))
    if not out:
        raise ValidationError(f"the gamma grid needs the value 1.0 among {list(values)}")
    return out


def save_table(table: Features, path: str | Path, summary: dict[str, Any] | None = None) -> None:
    """Write a :func:`~inertia.reconstruct.realistic.feature_table` to ``path`` (.npz) through the atomic writer."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        np.savez(fh, sensors=np.array(table.sensors), orientations=table.orientations, ranges=table.ranges,
                 heights=table.heights, summary=json.dumps(summary or {}, default=float))


def load_table(path: str | Path, n_rows: int | None = None) -> tuple[Features, dict[str, Any]]:
    """A table written by :func:`save_table` (checked against the database's ``n_rows`` when given)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            table = Features(tuple(str(s) for s in z["sensors"]), z["orientations"], z["ranges"], z["heights"])
            summary = json.loads(str(z["summary"]))
    except (OSError, KeyError, ValueError) as e:
        raise FileFormatError(path, f"not a realistic feature table ({e})") from None
    if table.sensors != SENSORS:
        raise FileFormatError(path, f"the table must hold the five sensors {SENSORS}", field="sensors")
    if n_rows is not None and table.n_frames != n_rows:
        raise FileFormatError(path, f"{table.n_frames} rows, the database has {n_rows}", field="orientations")
    return table, summary


def _score(db: ShapeDatabase, rows: NDArray[np.int64], q_hat: NDArray[np.float64],
           sensor_segments: list[int]) -> dict[str, float]:
    per = score_frames(db, rows, q_hat, sensor_segments)
    deg = 180.0 / np.pi
    return {"position_error_cm": 100.0 * float(per["position_error"].mean()),
            "orientation_error_deg": deg * float(per["orientation_error"].mean()),
            "orientation_error_nonsensor_deg": deg * float(per["orientation_error_nonsensor"].mean()),
            "frames": float(len(rows))}


class _Fold:
    """One database and one query set: every frame of ``rows`` reconstructed, every ``every``-th scored."""

    def __init__(self, db: ShapeDatabase, train: ShapeDatabase, rows: NDArray[np.int64], source: Any, k: int,
                 search_of: Callable[[], NeighbourSearch | None], every: int) -> None:
        self.db, self.train, self.rows, self.k, self.search_of = db, train, rows, k, search_of
        self.scored = np.arange(0, len(rows), every)
        self.feats = source(db, rows, SENSORS)
        self.starts = run_starts(db.recording[rows], db.frame[rows])
        self._recons: dict[tuple[float, ...], Reconstructor] = {}

    def recon(self, gamma: Gamma) -> Reconstructor:
        key = tuple(gamma[f] for f in ("ro", "rr", "rh"))
        if key not in self._recons:
            base = next(iter(self._recons.values()), None)
            r = Reconstructor(self.train, k=self.k, gamma=gamma, search=self.search_of(), batch_size=256) \
                if base is None else copy.copy(base)  # the same prepared database with another gamma
            r.gamma = {f: float(gamma[f]) for f in ("ro", "rr", "rh")}
            self._recons[key] = r
        return self._recons[key]

    def evaluate(self, gamma: Gamma, threshold: float | None, weights: Sequence[float]
                 ) -> list[dict[str, Any]]:
        """Scores for each temporal weight in ``weights`` (one search serves them all), with the share of scored
        frames whose range of each pair was dropped."""
        r = self.recon(gamma)
        temporal = any(w > 0 for w in weights)
        feats = self.feats if temporal else _take(self.feats, self.scored)
        opt = RobustOptions(range_threshold_m=threshold, temporal_weight=max(weights) if temporal else 0.0)
        rows, d, rej = candidate_sets(r, feats, opt)
        if temporal:
            rej = rej[self.scored]
        segs = [self.train.sensor_segment(s) for s in r.sensors]
        out = []
        for w in weights:
            nb, wt = select(r, rows, d, w, starts=self.starts if temporal else None)
            q = r.compose(feats, nb, wt)
            res: dict[str, Any] = _score(self.db, self.rows[self.scored], q[self.scored] if temporal else q, segs)
            res["rejected_share"] = [float(v) for v in rej.mean(axis=0)]
            out.append(res)
        return out


def _take(f: Features, idx: NDArray[np.int64]) -> Features:
    return Features(f.sensors, f.orientations[idx], None if f.ranges is None else f.ranges[idx],
                    None if f.heights is None else f.heights[idx])


def _mean(scores: list[dict[str, float]]) -> float:
    return float(np.mean([s["position_error_cm"] for s in scores]))


def choose(db: ShapeDatabase, training: Sequence[tuple[str, list[int]]], source: Any, *, k: int,
           search_of: Callable[[], NeighbourSearch | None], query_every: int, inner_recordings: int,
           gammas: Sequence[Gamma], thresholds: Sequence[float | None], weights: Sequence[float],
           variants: Sequence[str]) -> dict[str, Any]:
    """The settings of each variant, chosen by leave-one-family-out over ``training`` (``[(family, recordings)]``,
    the outer fold's training families only): lowest mean over inner families of e^P. Returns
    ``{variant: {"gamma", "threshold_m", "temporal_weight", "inner": {setting: mean e^P cm}}}``."""
    if len(training) < 2:
        raise ValidationError("nested selection needs at least two training families")
    every_rec = max(1, int(inner_recordings))
    inner = []
    for fam, recs in training:
        others = [r for f2, rs in training if f2 != fam for r in rs]
        keep = recs[::every_rec]
        train = db.subset(np.isin(db.recording, np.asarray(others, dtype=np.int64)))
        inner.append(_Fold(db, train, db.rows_of(keep), source, k, search_of, query_every))
    one = {"ro": 1.0, "rr": 1.0, "rh": 1.0}
    out: dict[str, Any] = {}

    def best_gamma() -> tuple[Gamma, dict[str, float]]:
        table = {json.dumps(g): _mean([fo.evaluate(g, None, [0.0])[0] for fo in inner]) for g in gammas}
        return json.loads(min(table, key=lambda key: table[key])), table

    def best_threshold(g: Gamma) -> tuple[float | None, dict[str, float]]:
        table = {str(t): _mean([fo.evaluate(g, t, [0.0])[0] for fo in inner]) for t in thresholds}
        pick = min(table, key=lambda key: table[key])
        return (None if pick == "None" else float(pick)), table

    def best_weight(g: Gamma, t: float | None) -> tuple[float, dict[str, float]]:
        per = [fo.evaluate(g, t, list(weights)) for fo in inner]
        table = {str(w): _mean([p[i] for p in per]) for i, w in enumerate(weights)}
        return float(min(table, key=lambda key: table[key])), table

    g_star: Gamma | None = None
    if "gamma" in variants or "combined" in variants:
        g_star, tab = best_gamma()
        out["gamma"] = {"gamma": g_star, "threshold_m": None, "temporal_weight": 0.0, "inner": tab}
    if "reject" in variants:
        t, tab = best_threshold(one)
        out["reject"] = {"gamma": one, "threshold_m": t, "temporal_weight": 0.0, "inner": tab}
    if "temporal" in variants:
        w, tab = best_weight(one, None)
        out["temporal"] = {"gamma": one, "threshold_m": None, "temporal_weight": w, "inner": tab}
    if "combined" in variants:
        assert g_star is not None
        t, tab_t = best_threshold(g_star)
        w, tab_w = best_weight(g_star, t)
        out["combined"] = {"gamma": g_star, "threshold_m": t, "temporal_weight": w,
                           "inner": {"threshold": tab_t, "temporal_weight": tab_w}}
    return out


def robust_study(db: ShapeDatabase, table: Features, *, k: int = 33, query_every: int = 6,
                 inner_recordings: int = 8, search_of: Callable[[], NeighbourSearch | None] = lambda: None,
                 gammas: Sequence[Gamma] | None = None, thresholds: Sequence[float | None] = THRESHOLDS_M,
                 weights: Sequence[float] = TEMPORAL_WEIGHTS, variants: Sequence[str] = VARIANTS,
                 families: Sequence[str] | None = None, chosen: Mapping[str, Mapping[str, Any]] | None = None,
                 progress: Callable[[str, int, int], None] | None = None) -> dict[str, Any]:
    """Run the study (module docstring) on the realistic ``table`` (every database row, five sensors).

    ``chosen``: ``{family: {variant: settings}}`` from an earlier run's folds (its nested selection, e.g. on every
    6th frame): no selection is run, the held-out families are only scored with those settings (e.g. on every
    frame, ``query_every=1``).

    Returns ``{"folds": [{"family", "frames", "chosen": {variant: settings}, "scores": {variant: metrics}}],
    "mean": {variant: metrics averaged over families}, ...}``; metrics are e^P (cm), e^O (deg, all body
    segments and non-sensor ones) on the scored frames."""
    bad = [v for v in variants if v not in VARIANTS]
    if bad:
        raise ValidationError(f"unknown variant(s) {bad}: choose from {', '.join(VARIANTS)}")
    if isinstance(query_every, bool) or not isinstance(query_every, int) or query_every < 1:
        raise ValidationError(f"query_every must be a positive integer, got {query_every!r}")
    if table.n_frames != db.n_rows:
        raise ValidationError(f"the feature table has {table.n_frames} rows, the database {db.n_rows}")
    t0 = time.perf_counter()
    grid = gamma_grid() if gammas is None else [dict(g) for g in gammas]
    source = table_source(table)
    all_folds = family_folds(db)
    folds = [f for f in all_folds if families is None or f[0] in families]
    out_folds = []
    for i, (fam, recs) in enumerate(folds):
        if progress is not None:
            progress(fam, i, len(folds))
        training = [(f2, r2) for f2, r2 in all_folds if f2 != fam]
        if chosen is not None:
            missing = [v for v in variants if v != "plain" and v not in chosen.get(fam, {})]
            if missing:
                raise ValidationError(f"the given settings have no {missing} for the held-out family {fam!r}")
            picked = {v: dict(chosen[fam][v]) for v in variants if v != "plain"}
        else:
            picked = choose(db, training, source, k=k, search_of=search_of, query_every=query_every,
                            inner_recordings=inner_recordings, gammas=grid, thresholds=thresholds,
                            weights=weights, variants=[v for v in variants if v != "plain"])
        picked["plain"] = {"gamma": {"ro": 1.0, "rr": 1.0, "rh": 1.0}, "threshold_m": None, "temporal_weight": 0.0}
        outer = _Fold(db, db.without(recs), db.rows_of(recs), source, k, search_of, query_every)
        scores = {}
        for v in variants:
            c = picked[v]
            scores[v] = outer.evaluate(c["gamma"], c["threshold_m"], [c["temporal_weight"]])[0]
        out_folds.append({"family": fam, "frames": len(outer.scored), "train_rows": outer.train.n_rows,
                          "chosen": {v: picked[v] for v in variants}, "scores": scores})
    mean = {v: {key: float(np.mean([f["scores"][v][key] for f in out_folds]))
                for key in ("position_error_cm", "orientation_error_deg", "orientation_error_nonsensor_deg")}
            for v in variants}
    return {"folds": out_folds, "mean": mean, "k": k, "query_every": query_every,
            "inner_recordings": inner_recordings, "gammas": grid, "thresholds_m": list(thresholds),
            "temporal_weights": list(weights), "variants": list(variants), "rows": db.n_rows,
            "pairs": [f"{a}-{b}" for a, b in itertools.combinations(SENSORS, 2)],
            "selection": "given" if chosen is not None else "nested leave-one-family-out",
            "elapsed_s": time.perf_counter() - t0}
