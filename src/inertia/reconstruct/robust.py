"""Robust matching for the reconstruction under realistic sensor errors (issue 21, item 2): the thesis's runtime
(eqs. 5.22-5.32) with two additions, each off by default and then exactly the plain method.

- **Outlier rejection of ranges.** The UWB range of a path the body blocks is biased long (non-line-of-sight,
  :mod:`inertia.sensors.blocking`). Per frame, the ``k`` neighbours of a first search (all pairs) predict each range
  (their eq.-5.30-weighted mean of the database ranges); a pair whose measured range exceeds the prediction by more
  than ``range_threshold_m`` (one-sided: the bias is positive) is dropped, and the frame is searched again with
  eq. 5.24's distance over the remaining pairs only (eq. 5.18 on a subset). All pairs dropped: RR is left out
  (``γ^RR = 0``) for that frame.
- **Temporal consistency (causal).** The queries of a take are consecutive frames. Per frame the search returns a
  candidate set of ``candidates × k`` rows (nearest first by eq. 5.29's ``d``); each is scored
  ``s_n = (d_n - d_min) / (d_max - d_min) + λ a_n``, the first term eq. 5.29's distance scaled to [0, 1] over the
  candidate set (eq. 5.29's ``d`` has no unit and a spread that varies by orders of magnitude between frames: the
  log of eq. 5.28's linear weights is flat near the best rows), ``a_n`` the mean angle (rad) over the non-reference
  segments between the candidate's shape and the previous frame's reconstructed shape (eq. 5.31's output, pelvis
  frame), ``λ = temporal_weight`` per rad. The ``k`` best by ``s`` are interpolated with eq. 5.30's weights computed
  on ``s`` (eq. 5.28 on ``k``; the same weights as on ``d`` when ``λ = 0``, since they are invariant to a positive
  affine map). Only the previous output is used, so a frame never depends on later ones (online). A run restarts
  (no previous frame) at every ``starts`` frame.
- **Per-feature γ** (eq. 5.29) is the reconstructor's own; :mod:`inertia.reconstruct.robust_study` chooses it by
  nested cross-validation.

Ranking by eq. 5.29 is unchanged when every ``γ`` is multiplied by one constant, and so are eq. 5.30's weights: only
the ratios of the ``γ`` matter.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin
from inertia.reconstruct import _fast
from inertia.reconstruct._fast import FastSearch, _query_arrays
from inertia.reconstruct._kernels import ThesisKernel
from inertia.reconstruct._runtime import Reconstructor, _one_blas_thread, interpolate_shapes
from inertia.reconstruct._search import ExhaustiveSearch, combine, top_k, weights_over_k
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.features import Features, sensor_pairs

__all__ = ["RobustOptions", "RobustReconstruction", "RobustSearch", "candidate_sets", "predicted_ranges",
           "reject_ranges", "robust_reconstruct", "run_starts", "select", "shape_angles"]


@dataclass(frozen=True)
class RobustOptions(ResultMixin):
    """What :func:`robust_reconstruct` adds to the plain method (all off by default).

    Attributes
    ----------
    range_threshold_m : m, a range longer than its prediction by more than this is dropped (None: keep all).
    temporal_weight : ``λ`` per rad of mean segment angle to the previous frame's shape (0: off).
    candidates : the candidate set is ``candidates × k`` rows (temporal consistency only).
    """

    range_threshold_m: float | None = None
    temporal_weight: float = 0.0
    candidates: int = 3

    def __post_init__(self) -> None:
        t = self.range_threshold_m
        if t is not None and not (np.isfinite(t) and t >= 0):
            raise ValidationError(f"range_threshold_m must be >= 0 m or None, got {t!r}")
        if not (np.isfinite(self.temporal_weight) and self.temporal_weight >= 0):
            raise ValidationError(f"temporal_weight must be >= 0, got {self.temporal_weight!r}")
        if isinstance(self.candidates, bool) or not isinstance(self.candidates, int) or self.candidates < 1:
            raise ValidationError(f"candidates must be a positive integer, got {self.candidates!r}")


@dataclass(frozen=True, eq=False)
class RobustReconstruction(ResultMixin):
    """Reconstructed poses and what the robust steps did.

    Attributes
    ----------
    orientations : ``(n, S, 4)`` segment-to-world orientations.
    neighbours : ``(n, k)`` database rows interpolated.
    weights : ``(n, k)`` their weights.
    rejected : ``(n, C(B, 2))`` True where a range was dropped (pairs as :func:`sensor_pairs`).
    """

    orientations: NDArray[np.float64]
    neighbours: NDArray[np.int64]
    weights: NDArray[np.float64]
    rejected: NDArray[np.bool_]


def run_starts(recording: NDArray[np.integer], frame: NDArray[np.integer]) -> NDArray[np.bool_]:
    """``(n,)`` True where a contiguous run starts: the first query, a new recording, or a frame that does not
    follow the previous query's frame."""
    rec, fr = np.asarray(recording), np.asarray(frame)
    out = np.ones(rec.shape, dtype=bool)
    out[1:] = (np.diff(rec) != 0) | (np.diff(fr) != 1)
    return out


def predicted_ranges(db_ranges: NDArray[np.float64], rows: NDArray[np.int64],
                     weights: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(n, P)`` m: each frame's ranges as its neighbours ``rows`` ``(n, k)`` predict them (eq.-5.30 weighted
    mean of the database ranges ``db_ranges`` ``(N, P)``)."""
    return np.einsum("qk,qkp->qp", weights, db_ranges[rows])


def reject_ranges(measured: NDArray[np.float64], predicted: NDArray[np.float64],
                  threshold_m: float | None) -> NDArray[np.bool_]:
    """``(n, P)`` True where ``measured - predicted > threshold_m`` (m; one-sided: NLOS makes ranges longer)."""
    if threshold_m is None:
        return np.zeros(np.shape(measured), dtype=bool)
    return (np.asarray(measured) - np.asarray(predicted)) > float(threshold_m)


def shape_angles(candidates: NDArray[np.float64], previous: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(C,)`` rad: mean over segments of the angle between each candidate shape ``(C, S - 1, 4)`` and one shape
    ``(S - 1, 4)``."""
    dot = np.abs(np.einsum("csq,sq->cs", candidates, previous))
    return (2.0 * np.arccos(np.minimum(dot, 1.0))).mean(axis=1)


def _neighbours(search: Any, prepared: Any, n_rows: int, features: Features, k: int, gamma: Mapping[str, float],
                pairs: NDArray[np.bool_] | None = None) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Rows ``(n, k)`` nearest first and their eq.-5.29 distances, with eq. 5.24 over the pairs ``pairs``
    ``(P,)`` only (None: all), by ``search`` (fast or exact) on its ``prepared`` state of ``n_rows`` rows."""
    kk = min(k, n_rows)
    g = dict(gamma)
    if pairs is not None and not pairs.any():
        g["rr"] = 0.0
    if isinstance(search, FastSearch) and isinstance(prepared, _fast.FastPrepared) and prepared.exact is None:
        if pairs is None or not pairs.any():
            return search.neighbours(prepared, features, kk, g)
        which = [f for f in ("ro", "rr", "rh") if g.get(f, 0.0) > 0.0]
        qs = list(_query_arrays(features, which, len(prepared.sensors), prepared.rr.shape[0]))
        qs[1] = np.ascontiguousarray(qs[1][:, pairs])
        sub = _fast.FastPrepared(prepared.sensors, prepared.ro, np.ascontiguousarray(prepared.rr[pairs]), prepared.c,
                           None)
        gv = np.array([float(g.get(f, 0.0)) for f in ("ro", "rr", "rh")])
        use = gv > 0.0
        equal = bool(len(set(gv[use].tolist())) == 1)
        return search._batch(sub, tuple(qs), use, gv, equal, kk)
    if isinstance(search, FastSearch) and isinstance(prepared, _fast.FastPrepared):
        kernel, state = search._exact.kernel, prepared.exact.kernel_state
    elif isinstance(search, ExhaustiveSearch):
        kernel, state = search.kernel, prepared.kernel_state
    else:
        raise ValidationError(f"robust matching needs the fast or the exact search, not {type(search).__name__}")
    if not isinstance(kernel, ThesisKernel):
        raise ValidationError(f"robust matching needs the thesis kernel, not {type(kernel).__name__}")
    which = [f for f in ("ro", "rr", "rh") if g.get(f, 0.0) > 0.0]
    dist = kernel.distances(state, features, [f for f in which if f != "rr" or pairs is None])
    if "rr" in which and pairs is not None:
        q = features.ranges[:, pairs]
        r = state.rr[:, pairs]
        sq = (q * q).sum(axis=1)[:, None] + (r * r).sum(axis=1)[None, :] - 2.0 * (q @ r.T)
        dist["rr"] = np.sqrt(np.maximum(sq, 0.0))
    d = combine({f: dist[f] for f in which}, g)
    idx = top_k(d, kk)
    return idx, np.take_along_axis(d, idx, axis=1)


def _batch_candidates(search: Any, prepared: Any, n_rows: int, db_rr: NDArray[np.float64] | None, fb: Features,
                      k: int, kc: int, gamma: Mapping[str, float], threshold: float | None
                      ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.bool_]]:
    """One batch of :func:`candidate_sets`: the search, then, with a ``threshold``, the rejection and the search
    again of the frames with dropped pairs (grouped by which pairs they keep)."""
    rows, d = _neighbours(search, prepared, n_rows, fb, kc, gamma)
    rej = np.zeros((fb.n_frames, len(sensor_pairs(fb.sensors))), dtype=bool)
    if threshold is None or db_rr is None:
        return rows, d, rej
    pred = predicted_ranges(db_rr, rows[:, :k], weights_over_k(d[:, :k]))
    rej = reject_ranges(fb.ranges, pred, threshold)
    masks, inverse = np.unique(rej, axis=0, return_inverse=True)
    for m_i, mask in enumerate(masks):
        if not mask.any():
            continue
        sel = np.flatnonzero(inverse.reshape(-1) == m_i)
        sub = Features(fb.sensors, fb.orientations[sel], fb.ranges[sel],
                       None if fb.heights is None else fb.heights[sel])
        rows[sel], d[sel] = _neighbours(search, prepared, n_rows, sub, kc, gamma, ~mask)
    return rows, d, rej


def _rerank(d: NDArray[np.float64], ang: NDArray[np.float64], lam: float, k: int
            ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Positions of the ``k`` best candidates by ``s`` (stable) and their ``s``."""
    fin = np.isfinite(d)
    lo = d[fin].min() if fin.any() else 0.0
    hi = d[fin].max() if fin.any() else 1.0
    s = (d - lo) / (hi - lo if hi > lo else 1.0) + lam * ang
    order = np.argsort(s, kind="stable")[:k]
    return order, s[order]


def robust_reconstruct(recon: Reconstructor, features: Features, options: RobustOptions | None = None, *,
                       starts: NDArray[np.bool_] | None = None,
                       progress: Callable[[int, int], None] | None = None) -> RobustReconstruction:
    """Poses for every frame of ``features`` by ``recon``'s database, ``k``, ``γ`` and search, with the robust steps
    of ``options`` (module docstring). ``starts`` ``(n,)``: True at the first frame of each contiguous run
    (default: one run; :func:`run_starts` builds it from recordings and frames); ignored without temporal
    consistency. With default options the neighbours, weights and poses are the plain
    :meth:`Reconstructor.reconstruct`'s."""
    opt = RobustOptions() if options is None else options
    f = features if features.sensors == recon.sensors else features.subset(recon.sensors)
    rows, d, rejected = candidate_sets(recon, f, opt, progress=progress)
    nb, w = select(recon, rows, d, opt.temporal_weight, starts=starts)
    return RobustReconstruction(recon.compose(f, nb, w), nb, w, rejected)


def candidate_sets(recon: Reconstructor, features: Features, options: RobustOptions | None = None, *,
                   progress: Callable[[int, int], None] | None = None
                   ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.bool_]]:
    """The search half of :func:`robust_reconstruct`: per frame the ``candidates × k`` rows (``k`` without temporal
    consistency) nearest first, their eq.-5.29 distances (over the kept pairs) and the rejected ranges
    ``(n, C(B, 2))``. Independent of ``temporal_weight`` beyond whether it is 0, so one call serves a grid of it."""
    opt = RobustOptions() if options is None else options
    f = features if features.sensors == recon.sensors else features.subset(recon.sensors)
    n, k = f.n_frames, min(recon.k, recon.database.n_rows)
    n_p = len(sensor_pairs(recon.sensors))
    reject = opt.range_threshold_m is not None and recon.gamma["rr"] > 0
    if reject and not f.has("rr"):
        raise ValidationError("range rejection needs measured ranges (the features have none)")
    kc = min(k * opt.candidates, recon.database.n_rows) if opt.temporal_weight > 0.0 else k
    rows_all = np.empty((n, kc), dtype=np.int64)
    d_all = np.empty((n, kc))
    rejected = np.zeros((n, n_p), dtype=bool)
    db_rr = recon.database.feature_rr(recon.sensors) if reject else None
    with _one_blas_thread():
        for a in range(0, n, recon.batch_size):
            b = min(a + recon.batch_size, n)
            rows_all[a:b], d_all[a:b], rejected[a:b] = _batch_candidates(
                recon.search, recon._prepared, recon.database.n_rows, db_rr, f.slice(a, b), k, kc, recon.gamma,
                opt.range_threshold_m if reject else None)
            if progress is not None:
                progress(b, n)
    return rows_all, d_all, rejected


def select(recon: Reconstructor, rows: NDArray[np.int64], d: NDArray[np.float64], temporal_weight: float = 0.0, *,
           starts: NDArray[np.bool_] | None = None) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The ``k`` rows to interpolate ``(n, k)`` and their weights from :func:`candidate_sets`' output: the first
    ``k`` with eq. 5.30's weights, or the causal re-ranking with ``λ = temporal_weight`` (module docstring)."""
    n = rows.shape[0]
    k = min(recon.k, recon.database.n_rows)
    if temporal_weight <= 0.0:
        return rows[:, :k], weights_over_k(d[:, :k])
    if starts is None:
        starts = np.zeros(n, dtype=bool)
        starts[:1] = True
    starts = np.asarray(starts, dtype=bool)
    if starts.shape != (n,):
        raise ValidationError(f"starts must have shape ({n},), got {starts.shape}")
    nb, w, _ = _temporal(recon.database.shapes, rows, d, starts, float(temporal_weight), k)
    return nb, w


def _temporal(shapes: NDArray[np.float64], rows: NDArray[np.int64], d: NDArray[np.float64],
              starts: NDArray[np.bool_], lam: float, k: int, prev: NDArray[np.float64] | None = None
              ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64] | None]:
    """The causal re-ranking, frame by frame (module docstring), from the previous shape ``prev`` (None: none);
    returns the rows, weights and the last frame's shape."""
    n = rows.shape[0]
    nb = np.empty((n, k), dtype=np.int64)
    w = np.empty((n, k))
    for t in range(n):
        cand = shapes[rows[t]]
        if starts[t] or prev is None:
            pos, s = np.arange(k), d[t, :k]
        else:
            pos, s = _rerank(d[t], shape_angles(cand, prev), lam, k)
        nb[t] = rows[t, pos]
        w[t] = weights_over_k(s[None])[0]
        prev = interpolate_shapes(cand[pos][None], w[t][None])[0]
    return nb, w, prev


@dataclass(eq=False)
class _RobustPrepared:
    """:class:`RobustSearch`'s state for one database: the base search's, the database ranges and shapes, and the
    last reconstructed shape (the temporal chain; reset by :meth:`RobustSearch.prepare`)."""

    base: Any
    n_rows: int
    ranges: NDArray[np.float64]
    shapes: NDArray[np.float64]
    previous: NDArray[np.float64] | None = None


class RobustSearch:
    """The robust steps as a :class:`~inertia.reconstruct._search.NeighbourSearch`, so that
    ``Reconstructor(db, search=RobustSearch(FastSearch(), options))`` (and ``evaluate_rows``, ``evaluate_motions``,
    ``reconstruct run``) use them.

    Temporal consistency chains every ``query`` call to the previous one: the frames given to one
    :class:`Reconstructor` must be one take, in order (each ``prepare``, i.e. each new ``Reconstructor``, starts a
    new chain). ``search``: the fast (default) or the exact search."""

    def __init__(self, search: Any = None, options: RobustOptions | None = None) -> None:
        self.search = FastSearch() if search is None else search
        self.options = RobustOptions() if options is None else options
        if not isinstance(self.search, FastSearch | ExhaustiveSearch):
            raise ValidationError(f"robust matching needs the fast or the exact search, not "
                                  f"{type(self.search).__name__}")

    def prepare(self, db: ShapeDatabase, sensors: Sequence[str]) -> _RobustPrepared:
        return _RobustPrepared(self.search.prepare(db, sensors), db.n_rows, db.feature_rr(sensors), db.shapes)

    def query(self, prepared: _RobustPrepared, features: Features, k: int,
              gamma: Mapping[str, float]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        opt = self.options
        kk = min(k, prepared.n_rows)
        temporal = opt.temporal_weight > 0.0
        kc = min(kk * opt.candidates, prepared.n_rows) if temporal else kk
        reject = opt.range_threshold_m is not None and float(gamma.get("rr", 0.0)) > 0.0
        rows, d, _ = _batch_candidates(self.search, prepared.base, prepared.n_rows,
                                       prepared.ranges if reject else None, features, kk, kc, gamma,
                                       opt.range_threshold_m if reject else None)
        if not temporal:
            return rows, weights_over_k(d)
        starts = np.zeros(features.n_frames, dtype=bool)
        nb, w, prepared.previous = _temporal(prepared.shapes, rows, d, starts, opt.temporal_weight, kk,
                                             prepared.previous)
        return nb, w
