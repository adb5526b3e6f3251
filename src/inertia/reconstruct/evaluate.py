"""Evaluation of the reconstruction (thesis ch. 5.6): test frames reconstructed against a training database and
scored with :mod:`inertia.reconstruct.metrics`.

The test frames are rows of a :class:`~inertia.reconstruct.database.ShapeDatabase` (a test motion is turned into a
one-recording database first), so the database's own rows can be held out and reconstructed (the
leave-one-task-family-out study of :mod:`inertia.reconstruct.experiments`). Their features come from a *feature
source* (default :func:`ideal_source`: the thesis's ideal features from the mocap), the part that issue 21 replaces
with realistic sensor features.

Relative accuracy needs the best and worst database pose for every test frame (eqs. 5.35-5.38, a pass over all
``N`` rows per frame, heavier than the reconstruction itself); ``bounds_every`` computes them on every n-th test
frame only (the result says on how many).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.body import Motion, pose_positions
from inertia.core.errors import ValidationError
from inertia.reconstruct import metrics as mt
from inertia.reconstruct._runtime import Reconstruction, Reconstructor
from inertia.reconstruct._search import NeighbourSearch
from inertia.reconstruct.database import ShapeDatabase, build_database
from inertia.reconstruct.features import Features
from inertia.reconstruct.results import EvaluationResult

__all__ = ["FeatureSource", "evaluate_motions", "evaluate_rows", "frame_latency_ms", "ideal_source",
           "reconstructed_motion", "score_frames", "summarize"]

FeatureSource = Callable[[ShapeDatabase, NDArray[np.int64], Sequence[str]], Features]
"""``(database, rows, sensors) -> Features`` of those rows."""


def frame_latency_ms(fn: Callable[[Features], Any], feats: Features, n: int) -> dict[str, float]:
    """Online latency of ``fn`` (a reconstruction), one frame per call over the first ``n`` frames of ``feats``:
    ``{"frames", "median_ms", "p99_ms", "frames_per_s_at_median"}`` (ms; frames/s)."""
    lat = []
    for i in range(min(n, feats.n_frames)):
        f1 = feats.slice(i, i + 1)
        t = time.perf_counter()
        fn(f1)
        lat.append(1e3 * (time.perf_counter() - t))
    a = np.array(lat)
    return {"frames": len(lat), "median_ms": float(np.median(a)), "p99_ms": float(np.percentile(a, 99)),
            "frames_per_s_at_median": 1e3 / float(np.median(a))}


def ideal_source(db: ShapeDatabase, rows: NDArray[np.int64], sensors: Sequence[str]) -> Features:
    """The thesis's ideal features (ch. 5.6.1): true sensor-segment orientations, ranges and heights."""
    return db.features(rows, sensors)


def score_frames(query: ShapeDatabase, rows: NDArray[np.int64], q_hat: NDArray[np.float64],
                 sensor_segments: Sequence[int]) -> dict[str, NDArray[np.float64]]:
    """Per-frame e^P (m), e^O (rad; all body segments and non-sensor ones), joint position error (m) of the
    reconstructed orientations ``q_hat`` ``(n, S, 4)`` of ``query`` rows ``rows``; positions by each row's own
    skeleton, pelvis at the origin."""
    ref = query.reference
    segs = mt.body_segments(query.skeleton, ref)
    non_sensor = np.array([s for s in segs if s not in set(sensor_segments) and s != ref], dtype=np.int64)
    q_true = query.global_orientations(rows)
    p_true = query.world_positions(rows)
    p_hat = np.empty_like(p_true)
    rec = query.recording[rows]
    for r in np.unique(rec):
        sel = rec == r
        p_hat[sel] = pose_positions(query.skeleton_of(int(r)), q_hat[sel], ref)
    return {"position_error": mt.position_error(p_hat, p_true, segs),
            "orientation_error": mt.orientation_error(q_hat, q_true, segs),
            "orientation_error_nonsensor": mt.orientation_error(q_hat, q_true, non_sensor),
            "joint_position_error": mt.joint_position_error(p_hat, p_true, segs, ref),
            "_p_hat": p_hat, "_p_true": p_true}


def _bounds(train: ShapeDatabase, query: ShapeDatabase, rows: NDArray[np.int64], e_p: NDArray[np.float64],
            e_o: NDArray[np.float64], batch: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Relative position and orientation accuracy (eqs. 5.35-5.40, text version), per frame of ``rows``."""
    ref = train.reference
    segs = mt.body_segments(train.skeleton, ref)
    cols = np.array([int(np.flatnonzero(train.others == s)[0]) for s in segs if s != ref], dtype=np.int64)
    rel_p = np.empty(len(rows))
    rel_o = np.empty(len(rows))
    for a in range(0, len(rows), batch):
        b = min(a + batch, len(rows))
        r = rows[a:b]
        m_p, big_p, m_o, big_o = mt.bounds(query.positions[r], query.shapes[r], train.positions, train.shapes,
                                           segs, cols, len(segs))
        rel_p[a:b] = mt.relative_accuracy(e_p[a:b], m_p, big_p)
        rel_o[a:b] = mt.relative_accuracy(e_o[a:b], m_o, big_o)
    return rel_p, rel_o


def _jitter(query: ShapeDatabase, rows: NDArray[np.int64], p: NDArray[np.float64]) -> float:
    """Frame-weighted mean jerk (m/s³) over the contiguous runs of each recording among ``rows``."""
    segs = mt.body_segments(query.skeleton, query.reference)
    total, n = 0.0, 0
    rec, frame = query.recording[rows], query.frame[rows]
    breaks = np.flatnonzero((np.diff(rec) != 0) | (np.diff(frame) != 1)) + 1
    for run in np.split(np.arange(len(rows)), breaks):
        if len(run) >= 4:
            rate = float(query.recordings[int(rec[run[0]])].get("rate", 30.0))
            total += mt.jitter(p[run], rate, segs) * (len(run) - 3)
            n += len(run) - 3
    return total / n if n else float("nan")


def summarize(per_frame: Mapping[str, NDArray[np.float64]]) -> dict[str, float]:
    """Means over frames in the result units (cm, deg, %); relative accuracy over the frames that have it."""
    def mean(v: NDArray[np.float64]) -> float:
        v = v[np.isfinite(v)]
        return float(v.mean()) if v.size else float("nan")

    deg = 180.0 / np.pi
    rp, ro = per_frame["relative_position"], per_frame["relative_orientation"]
    return {"position_error_cm": 100.0 * mean(per_frame["position_error"]),
            "orientation_error_deg": deg * mean(per_frame["orientation_error"]),
            "orientation_error_nonsensor_deg": deg * mean(per_frame["orientation_error_nonsensor"]),
            "relative_accuracy_pct": mean((rp + ro) / 2.0),
            "relative_position_pct": mean(rp), "relative_orientation_pct": mean(ro),
            "joint_position_error_cm": 100.0 * mean(per_frame["joint_position_error"]),
            "global_angle_error_deg": deg * mean(per_frame["orientation_error"]),
            "jitter": float(per_frame["jitter"][0]), "jitter_truth": float(per_frame["jitter_truth"][0])}


def _frames(train: ShapeDatabase, query: ShapeDatabase, rows: NDArray[np.int64], *, sensors: Any, k: int,
            gamma: Any, search: NeighbourSearch | None, source: FeatureSource, bounds_every: int, batch_size: int,
            progress: Callable[[int, int], None] | None) -> tuple[dict[str, NDArray[np.float64]], Reconstruction,
                                                                 float, Reconstructor]:
    """Per-frame scores of ``rows``, the reconstruction, the reconstruction time (s) and the reconstructor."""
    recon = Reconstructor(train, sensors=sensors, k=k, gamma=gamma, search=search, batch_size=batch_size)
    feats = source(query, rows, recon.sensors)
    t0 = time.perf_counter()
    rec = recon.reconstruct(feats, progress=progress)
    t_rec = time.perf_counter() - t0
    per = score_frames(query, rows, rec.orientations, [train.sensor_segment(s) for s in recon.sensors])
    rel_p = np.full(len(rows), np.nan)
    rel_o = np.full(len(rows), np.nan)
    if bounds_every:
        sel = np.arange(0, len(rows), bounds_every)
        rel_p[sel], rel_o[sel] = _bounds(train, query, rows[sel], per["position_error"][sel],
                                         per["orientation_error"][sel], batch_size)
    per["relative_position"], per["relative_orientation"] = rel_p, rel_o
    return per, rec, t_rec, recon


def _result(query: ShapeDatabase, rows: NDArray[np.int64], per: dict[str, NDArray[np.float64]], t_rec: float,
            settings: dict[str, Any], excluded: list[str], elapsed: float) -> EvaluationResult:
    """Pool per-frame scores into an :class:`EvaluationResult` (overall and per task)."""
    def pooled(sel: NDArray[np.bool_]) -> dict[str, float]:
        sub = {key: v[sel] for key, v in per.items() if not key.startswith("_")}
        sub["jitter"] = np.array([_jitter(query, rows[sel], per["_p_hat"][sel])])
        sub["jitter_truth"] = np.array([_jitter(query, rows[sel], per["_p_true"][sel])])
        return summarize(sub)

    everything = np.ones(len(rows), dtype=bool)
    tasks = np.array([query.recordings[int(r)]["task"] for r in query.recording[rows]])
    per_task = {t: {**pooled(tasks == t), "frames": float((tasks == t).sum())} for t in sorted(set(tasks.tolist()))}
    n_bounds = int(np.isfinite(per["relative_position"]).sum())
    return EvaluationResult(pooled(everything), len(rows), float(len(rows) / max(t_rec, 1e-9)), n_bounds,
                            per_task, settings, excluded, float(elapsed))


def evaluate_rows(train: ShapeDatabase, query: ShapeDatabase, rows: NDArray[np.int64] | None = None, *,
                  sensors: Sequence[str] | str | None = None, k: int = 33,
                  gamma: Mapping[str, float] | Sequence[str] | str | None = None,
                  search: NeighbourSearch | None = None, source: FeatureSource = ideal_source,
                  bounds_every: int = 1, batch_size: int = 64,
                  progress: Callable[[int, int], None] | None = None,
                  ) -> tuple[EvaluationResult, Reconstruction]:
    """Reconstruct ``rows`` of ``query`` (default all) against ``train`` and score them.

    ``bounds_every``: relative accuracy on every n-th frame (0: not at all). Returns the result and the
    reconstruction."""
    t_start = time.perf_counter()
    rows = _check(query, rows, bounds_every)
    per, rec, t_rec, recon = _frames(train, query, rows, sensors=sensors, k=k, gamma=gamma, search=search,
                                     source=source, bounds_every=bounds_every, batch_size=batch_size,
                                     progress=progress)
    return _result(query, rows, per, t_rec, recon.describe(), [], time.perf_counter() - t_start), rec


def _check(query: ShapeDatabase, rows: NDArray[np.int64] | None, bounds_every: int) -> NDArray[np.int64]:
    rows = np.arange(query.n_rows) if rows is None else np.asarray(rows, dtype=np.int64)
    if rows.size == 0:
        raise ValidationError("no test frames to evaluate")
    if isinstance(bounds_every, bool) or not isinstance(bounds_every, int) or bounds_every < 0:
        raise ValidationError(f"bounds_every must be a non-negative integer, got {bounds_every!r}")
    return rows


def evaluate_motions(db: ShapeDatabase, motions: Sequence[Motion], *, sensors: Sequence[str] | str | None = None,
                     k: int = 33, gamma: Mapping[str, float] | Sequence[str] | str | None = None,
                     search: NeighbourSearch | None = None, bounds_every: int = 1, batch_size: int = 64,
                     progress: Callable[[int, int], None] | None = None,
                     features_of: Callable[[int, Motion], Features] | None = None,
                     ) -> tuple[EvaluationResult, list[Motion]]:
    """Reconstruct every motion against ``db`` and score all their frames together.

    ``features_of(i, motion)``: the features of every frame of motion ``i`` (all five sensors; e.g. realistic ones,
    :func:`inertia.reconstruct.realistic.synthesize_features`); default the ideal features.

    A test motion that is also in the database (same file, or same dataset, task, style and take) is never matched
    against itself: its recordings are left out of the database for its queries, and ``excluded`` says so.
    Returns the result and the reconstructed motions (pelvis at the origin)."""
    t_start = time.perf_counter()
    if not motions:
        raise ValidationError("no test motions")
    query = build_database(motions)
    notes: list[str] = []
    pers, rows_all, out = [], [], []
    t_rec = 0.0
    settings: dict[str, Any] = {}
    for i, m in enumerate(motions):
        same = db.find(m)
        train = db.without(same) if same else db
        if same:
            notes.append(f"{query.recordings[i]['name']}: left out of the database for its own queries "
                         f"(recording(s) {', '.join(db.recordings[j]['name'] for j in same)}; "
                         f"{db.n_rows - train.n_rows} rows)")
        rows = _check(query, query.rows_of([i]), bounds_every)
        source: FeatureSource = ideal_source
        if features_of is not None:
            whole = features_of(i, m)

            def source(q: ShapeDatabase, r: NDArray[np.int64], s: Sequence[str], whole: Features = whole
                       ) -> Features:
                fr = q.frame[r]
                return Features(whole.sensors, whole.orientations[fr],
                                None if whole.ranges is None else whole.ranges[fr],
                                None if whole.heights is None else whole.heights[fr]).subset(s)
        per, rec, t, recon = _frames(train, query, rows, sensors=sensors, k=k, gamma=gamma, search=search,
                                     source=source, bounds_every=bounds_every, batch_size=batch_size,
                                     progress=None)
        settings = recon.describe()
        pers.append(per)
        rows_all.append(rows)
        t_rec += t
        out.append(reconstructed_motion(m, rec, query.frame[rows]))
        if progress is not None:
            progress(i + 1, len(motions))
    per_all = {key: np.concatenate([p[key] for p in pers]) for key in pers[0]}
    settings["rows"] = db.n_rows
    return _result(query, np.concatenate(rows_all), per_all, t_rec, settings, notes,
                   time.perf_counter() - t_start), out


def reconstructed_motion(motion: Motion, rec: Reconstruction, frames: NDArray[np.int32] | None = None) -> Motion:
    """A :class:`Motion` of the reconstructed orientations on ``motion``'s skeleton, positions by g^FK with the pelvis
    at its true position (``frames``: the frames of ``motion`` the reconstruction covers, default all)."""
    fr = np.arange(motion.n_frames) if frames is None else np.asarray(frames)
    ref = motion.segment_index("pelvis")
    pos = pose_positions(motion.skeleton, rec.orientations, ref) + motion.positions[fr, ref][:, None, :]
    return Motion(motion.skeleton, motion.rate, rec.orientations, pos, motion.time[fr], motion.source,
                  {**motion.labels, "reconstructed": True})
