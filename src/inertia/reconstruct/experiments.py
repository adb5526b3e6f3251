"""The studies of thesis ch. 5.6-5.7 on one shape database: leave-one-task-family-out (issue 19: near-duplicate task
names stay together, :data:`inertia.reconstruct.families.FAMILIES`), and the sweeps over ``k`` (fig. 5.4), the
feature combinations (fig. 5.5) and the 15 sensor configurations (figs. 5.6-5.7), each point on the same folds.

Folds come from the evaluation layer (:class:`inertia.evaluation.folds.FoldRule`, leave-one-group-out by the
``family`` fact of each recording); every fold lists its files. ``query_every`` takes every n-th frame of each
held-out family as a query (1: all; the sweeps use a subsample to fit the machine, and say so), ``bounds_every`` the
frames among those on which relative accuracy is computed.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from inertia.core.errors import ValidationError
from inertia.evaluation.folds import FoldRule
from inertia.reconstruct._search import NeighbourSearch
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.evaluate import FeatureSource, evaluate_rows, ideal_source
from inertia.reconstruct.features import check_features, sensor_configurations
from inertia.reconstruct.results import METRIC_KEYS, FoldResult, StudyResult

__all__ = ["FEATURE_SETS", "K_VALUES", "family_folds", "held_out_poses", "loto", "sweep"]

K_VALUES = (1, 3, 5, 9, 17, 33, 65)
"""The ``k`` of ch. 5.6.1."""

FEATURE_SETS = (("ro",), ("ro", "rh"), ("ro", "rr"), ("ro", "rr", "rh"))
"""The four feature combinations of ch. 5.6.1 (relative orientations always on)."""

Progress = Callable[[str, int, int], None]
"""``(what, done, total)``."""


def family_folds(db: ShapeDatabase, families: Sequence[str] | None = None) -> list[tuple[str, list[int]]]:
    """``[(family, [recording indices])]``: one fold per task family (leave-one-group-out over recordings)."""
    names = [r["name"] for r in db.recordings]
    facts = [{"family": r["family"]} for r in db.recordings]
    splitter, groups = FoldRule("leave_one_group_out", by="family").splitter(names, facts)
    folds = []
    for _train, test in splitter.split(np.zeros(len(names)), groups=groups):
        fam = str(groups[test[0]])
        if families is None or fam in families:
            folds.append((fam, [int(i) for i in test]))
    if families is not None and not folds:
        raise ValidationError(f"no fold for families {list(families)}; the database has "
                              f"{sorted({f['family'] for f in facts})}")
    return folds


def _mean(values: list[dict[str, float]], weights: list[float] | None = None) -> dict[str, float]:
    out = {}
    for key in METRIC_KEYS:
        v = np.array([d[key] for d in values], dtype=float)
        w = np.ones_like(v) if weights is None else np.asarray(weights, dtype=float)
        ok = np.isfinite(v)
        out[key] = float(np.sum(v[ok] * w[ok]) / np.sum(w[ok])) if ok.any() else float("nan")
    return out


def loto(db: ShapeDatabase, *, k: int = 33, sensors: Sequence[str] | str | None = None,
         gamma: Mapping[str, float] | Sequence[str] | str | None = None, search: NeighbourSearch | None = None,
         query_every: int = 1, bounds_every: int = 10, families: Sequence[str] | None = None,
         batch_size: int = 64, progress: Progress | None = None, name: str = "loto",
         source: FeatureSource = ideal_source) -> StudyResult:
    """Leave-one-task-family-out: each family's frames reconstructed against the database without that family.

    ``source`` gives the query features (default the ideal ones; realistic:
    :func:`inertia.reconstruct.realistic.table_source`)."""
    if isinstance(query_every, bool) or not isinstance(query_every, int) or query_every < 1:
        raise ValidationError(f"query_every must be a positive integer, got {query_every!r}")
    t0 = time.perf_counter()
    folds = family_folds(db, families)
    out = []
    for fam, recs in folds:
        rows = db.rows_of(recs)[::query_every]
        train = db.without(recs)

        def step(done: int, total: int, fam: str = fam) -> None:
            if progress is not None:
                progress(fam, done, total)

        res, _ = evaluate_rows(train, db, rows, sensors=sensors, k=k, gamma=gamma, search=search,
                               bounds_every=bounds_every, batch_size=batch_size, progress=step, source=source)
        files = [str(db.recordings[i]["file"] or db.recordings[i]["name"]) for i in recs]
        out.append(FoldResult(fam, files, train.n_rows, res))
    average = _mean([f.evaluation.metrics for f in out])
    pooled = _mean([f.evaluation.metrics for f in out], [float(f.evaluation.frames) for f in out])
    frames = sum(f.evaluation.frames for f in out)
    t_rec = sum(f.evaluation.frames / f.evaluation.frames_per_s for f in out)
    average["frames"] = pooled["frames"] = float(frames)
    average["frames_per_s"] = pooled["frames_per_s"] = frames / max(t_rec, 1e-9)
    settings = {**out[0].evaluation.settings, "query_every": query_every, "bounds_every": bounds_every,
                "rows": db.n_rows, "folds": "leave one task family out"}
    return StudyResult(name, out, average, pooled, settings, time.perf_counter() - t0)


def sweep(db: ShapeDatabase, over: str, *, k: int = 33, sensors: Sequence[str] | str | None = None,
          features: Sequence[str] | str | None = None, query_every: int = 10, bounds_every: int = 0,
          progress: Progress | None = None, **kwargs: Any) -> list[StudyResult]:
    """One :func:`loto` per value of ``over`` (``"k"``: :data:`K_VALUES`; ``"features"``: :data:`FEATURE_SETS`;
    ``"sensors"``: the 15 configurations), the other settings fixed."""
    gamma = list(check_features(features))
    points: list[tuple[str, dict[str, Any]]]
    if over == "k":
        points = [(f"k={v}", {"k": v, "sensors": sensors, "gamma": gamma}) for v in K_VALUES]
    elif over == "features":
        points = [("+".join(f.upper() for f in fs), {"k": k, "sensors": sensors, "gamma": list(fs)})
                  for fs in FEATURE_SETS]
    elif over == "sensors":
        points = [(",".join(c), {"k": k, "sensors": c, "gamma": gamma}) for c in sensor_configurations()]
    else:
        raise ValidationError(f"sweep over 'k', 'features' or 'sensors', not {over!r}")
    out = []
    for label, kw in points:
        def step(fam: str, done: int, total: int, label: str = label) -> None:
            if progress is not None:
                progress(f"{label} {fam}", done, total)

        out.append(loto(db, query_every=query_every, bounds_every=bounds_every, progress=step, name=label,
                        **kw, **kwargs))
    return out



def held_out_poses(db: ShapeDatabase, recording: int, frames: Sequence[int] | np.ndarray, *, k: int = 33,
                   sensors: Sequence[str] | str | None = None,
                   gamma: Mapping[str, float] | Sequence[str] | str | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """True and reconstructed positions ``(n, S, 3)`` (m, pelvis at the origin, world axes) of ``frames`` of one
    recording, reconstructed against the database without the recording's whole task family (as in :func:`loto`)."""
    from inertia.body import pose_positions
    from inertia.reconstruct._runtime import Reconstructor

    fam = db.recordings[recording]["family"]
    same = [i for i, r in enumerate(db.recordings) if r["family"] == fam]
    rows = db.rows_of([recording])[np.asarray(frames, dtype=np.int64)]
    rec = Reconstructor(db.without(same), k=k, sensors=sensors, gamma=gamma).reconstruct(db.features(rows, sensors))
    skel = db.skeleton_of(recording)
    return db.world_positions(rows), pose_positions(skel, rec.orientations, db.reference)
