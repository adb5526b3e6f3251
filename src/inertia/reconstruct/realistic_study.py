"""Ideal versus realistic features on the leave-one-task-family-out folds (issue 21, item 1), with the error
budget: the four feature combinations of ch. 5.6.1 with ideal and with realistic (9D) features, all features with
6D orientations, and all features with one type at a time realistic and the others ideal.

Every point is :func:`inertia.reconstruct.experiments.loto` on the same folds and query frames; the realistic
features of every database row are synthesised once per orientation mode (:func:`feature_table`, seeded).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

from inertia.reconstruct._search import NeighbourSearch
from inertia.reconstruct.evaluate import ideal_source
from inertia.reconstruct.experiments import FEATURE_SETS, loto
from inertia.reconstruct.realistic import RealisticModel, feature_table, table_source

__all__ = ["feature_study"]


def feature_study(db: Any, motion_of: Callable[[int], Any], *, noise: str = "bmi160", seed: int = 0, k: int = 33,
                  query_every: int = 5, search: NeighbourSearch | None = None, budget: bool = True,
                  model: RealisticModel | None = None, feature_sets: Sequence[Sequence[str]] = FEATURE_SETS,
                  progress: Callable[[str, int, int], None] | None = None) -> dict[str, Any]:
    """Run the study; returns ``{"points": [{"inputs", "orientation", "features", "realistic", "study"}], ...}``
    with each point's :class:`~inertia.reconstruct.results.StudyResult` as a dict (per family and averaged).

    ``model``: the error models (its ``orientation`` is set to 9D and 6D in turn; default
    ``RealisticModel(noise=noise)``). The budget has two halves: one type realistic and the others ideal, and one
    type ideal and the others realistic. ``feature_sets``: the combinations compared ideal versus realistic 9D."""
    base = RealisticModel(noise=noise) if model is None else model
    t0 = time.perf_counter()

    def step(what: str) -> Callable[[str, int, int], None]:
        def f(fam: str, done: int, total: int) -> None:
            if progress is not None:
                progress(f"{what} {fam}", done, total)
        return f

    tables, summaries = {}, {}
    for mode in ("9d", "6d"):
        def tp(done: int, total: int, mode: str = mode) -> None:
            if progress is not None:
                progress(f"synthesising {mode}", done, total)
        t1 = time.perf_counter()
        tables[mode], summaries[mode] = feature_table(db, motion_of, replace(base, orientation=mode), seed,
                                                      progress=tp)
        summaries[mode]["synthesis_s"] = time.perf_counter() - t1
    plan: list[tuple[str, str, tuple[str, ...], tuple[str, ...]]] = []
    for fs in (tuple(f) for f in feature_sets):
        plan.append(("ideal", "-", fs, ()))
        plan.append(("virtual", "9d", fs, fs))
    plan.append(("virtual", "6d", ("ro", "rr", "rh"), ("ro", "rr", "rh")))
    if budget:
        for one in ("ro", "rr", "rh"):
            plan.append(("virtual", "9d", ("ro", "rr", "rh"), (one,)))
        for one in ("ro", "rr", "rh"):
            plan.append(("virtual", "9d", ("ro", "rr", "rh"), tuple(f for f in ("ro", "rr", "rh") if f != one)))
    points = []
    for inputs, mode, fs, real in plan:
        name = f"{inputs} {mode} {'+'.join(f.upper() for f in fs)} realistic={'+'.join(real) or '-'}"
        src = ideal_source if inputs == "ideal" else table_source(
            tables[mode], ideal_types=[f for f in ("ro", "rr", "rh") if f not in real])
        res = loto(db, k=k, gamma=list(fs), search=search, query_every=query_every, bounds_every=0,
                   batch_size=256, progress=step(name), name=name, source=src)
        points.append({"inputs": inputs, "orientation": mode, "features": list(fs), "realistic": list(real),
                       "study": res.to_dict()})
    return {"points": points, "synthesis": summaries, "noise": base.noise, "model": base.to_dict(), "seed": seed,
            "k": k,
            "query_every": query_every, "rows": db.n_rows, "elapsed_s": time.perf_counter() - t0}
