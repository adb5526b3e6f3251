"""The refinement step of the online phase (thesis ch. 3.2.2, 'Activity Classification') and its grid search.

For one activity's binary detection sequence ``w`` and lengths ``l1, l2, l3`` (samples):

1. every null window (run of 0s) shorter than ``l1`` with an activity window on both sides becomes activity (the
   two neighbours fuse; a null run touching the start or the end of the sequence has no window on one side and
   stays);
2. every activity window shorter than ``l2`` becomes null;
3. step 1 again with ``l3``.

"Shorter than l" is strict, so ``l = 0`` (and 1) leaves the sequence unchanged. :func:`refine` is the plain
reference; :func:`refine_grid_f1` scores every ``(l1, l2, l3)`` of a grid from run lengths and cumulative counts
(the cost per grid point is a few operations per run, not per sample, and step 3 is one sorted cumulative sum
for all ``l3`` at once).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["refine", "refine_grid_counts"]


def _runs(w: NDArray[np.bool_]) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    n = w.shape[0]
    if n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0, bool)
    change = np.flatnonzero(w[1:] != w[:-1]) + 1
    starts = np.concatenate([[0], change]).astype(np.int64)
    lens = np.diff(np.concatenate([starts, [n]])).astype(np.int64)
    return starts, lens, w[starts].copy()


def _merge(starts: NDArray[np.int64], lens: NDArray[np.int64], vals: NDArray[np.bool_]
           ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    if vals.size == 0:
        return starts, lens, vals
    keep = np.concatenate([[True], vals[1:] != vals[:-1]])
    idx = np.flatnonzero(keep)
    return starts[idx], np.add.reduceat(lens, idx), vals[idx]


def _fill(starts: NDArray[np.int64], lens: NDArray[np.int64], vals: NDArray[np.bool_], lmax: int
          ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    flip = ~vals & (lens < lmax)
    if flip.size:
        flip[0] = flip[-1] = False  # a border null run has no activity window on one side
    if not flip.any():
        return starts, lens, vals
    return _merge(starts, lens, vals | flip)


def _drop(starts: NDArray[np.int64], lens: NDArray[np.int64], vals: NDArray[np.bool_], lmax: int
          ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    flip = vals & (lens < lmax)
    if not flip.any():
        return starts, lens, vals
    return _merge(starts, lens, vals & ~flip)


def refine(w: NDArray[np.bool_], l1: int, l2: int, l3: int) -> NDArray[np.bool_]:
    """The refined detection sequence (steps 1-3 above), ``(n,)`` bool; ``l*`` in samples."""
    w = np.asarray(w, dtype=bool)
    s, ln, v = _runs(w)
    s, ln, v = _fill(s, ln, v, l1)
    s, ln, v = _drop(s, ln, v, l2)
    s, ln, v = _fill(s, ln, v, l3)
    return np.repeat(v, ln)


def refine_grid_counts(w: NDArray[np.bool_], pos: NDArray[np.bool_], neg: NDArray[np.bool_],
                       l1: NDArray[np.int64], l2: NDArray[np.int64], l3: NDArray[np.int64]
                       ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """True and false positives of :func:`refine` for every ``(l1, l2, l3)`` of the grid.

    Parameters
    ----------
    w
        ``(n,)`` coarse detections of one activity.
    pos, neg
        ``(n,)`` samples of the activity / of another labelled activity (null samples are neither).
    l1, l2, l3
        Candidate lengths (samples), each ascending.

    Returns
    -------
    tp, fp
        ``(len(l1), len(l2), len(l3))`` counts.
    """
    cp = np.concatenate([[0], np.cumsum(pos, dtype=np.int64)])
    cn = np.concatenate([[0], np.cumsum(neg, dtype=np.int64)])
    tp = np.zeros((l1.size, l2.size, l3.size))
    fp = np.zeros_like(tp)
    s0, n0, v0 = _runs(np.asarray(w, dtype=bool))
    # a step's result changes only where its length passes a run length: each distinct result is computed once
    inner = ~v0
    if inner.size:
        inner[0] = inner[-1] = False
    k1 = np.searchsorted(np.sort(n0[inner]), l1, side="left")
    for key1 in np.unique(k1):
        rows = np.flatnonzero(k1 == key1)
        s1, n1, v1 = _fill(s0, n0, v0, int(l1[rows[0]]))
        k2 = np.searchsorted(np.sort(n1[v1]), l2, side="left")
        for key2 in np.unique(k2):
            cols = np.flatnonzero(k2 == key2)
            t, f = _step3(*_drop(s1, n1, v1, int(l2[cols[0]])), cp, cn, l3)
            tp[np.ix_(rows, cols)] = t
            fp[np.ix_(rows, cols)] = f
    return tp, fp


def _step3(s: NDArray[np.int64], ln: NDArray[np.int64], v: NDArray[np.bool_], cp: NDArray[np.int64],
           cn: NDArray[np.int64], l3: NDArray[np.int64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    e = s + ln
    tp0 = float(np.sum(cp[e[v]] - cp[s[v]]))
    fp0 = float(np.sum(cn[e[v]] - cn[s[v]]))
    interior = ~v.copy()
    if interior.size:
        interior[0] = interior[-1] = False
    g = ln[interior]
    order = np.argsort(g, kind="stable")
    g = g[order]
    gp = np.concatenate([[0], np.cumsum((cp[e[interior]] - cp[s[interior]])[order])])
    gn = np.concatenate([[0], np.cumsum((cn[e[interior]] - cn[s[interior]])[order])])
    k = np.searchsorted(g, l3, side="left")
    return tp0 + gp[k], fp0 + gn[k]
