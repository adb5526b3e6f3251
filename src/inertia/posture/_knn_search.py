"""Vectorised cross-validation of kNN fingerprinting on sparse WiFi fingerprints (the UJIIndoorLoc protocol's engine).

A WiFi fingerprint hears a few of hundreds of access points; in the ``positive``, ``exponential`` and ``powed``
representations an access point not heard takes one constant value ``c`` and every heard one is larger. With
``x0 = x - c >= 0`` (zero where not heard):

- Manhattan: ``Σ|x - y| = Σx0 + Σy0 - 2 Σ min(x0, y0)``, the last sum over the access points both hear;
- Sørensen (Bray-Curtis, eq. of Torres-Sospedra et al. 2015): ``Σ|x - y| / Σ(x + y)``;
- Euclidean: ``|x0|² + |y0|² - 2 x0·y0`` (BLAS).

so one distance matrix per fold, representation and metric is computed once and every k, Shepard exponent p_s
(eqs. 2.1-2.2) and the zone-first variant (building and floor voted first, then the k nearest of that zone) is
scored from its sorted neighbours. :class:`~inertia.posture._fingerprint.KNNFingerprint` gives the same
neighbours (``tests/posture/test_knn_search.py``); this module is only the search's shortcut.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from inertia.core.errors import ValidationError
from inertia.posture._fingerprint import shepard_weights, sorted_neighbours, vote

__all__ = ["grid_errors", "sparse_distance_set", "sparse_distances"]

_CHUNK = 64


def sparse_distances(Q: NDArray[np.float64], T: NDArray[np.float64], metric: str, not_heard: float = 0.0
                     ) -> NDArray[np.float64]:
    """``(n_q, n_t)`` distances between query rows ``Q`` and training rows ``T`` (same representation, every value
    ``>= not_heard``, which marks an access point not heard)."""
    return sparse_distance_set(Q, T, (metric,), not_heard)[metric]


def sparse_distance_set(Q: NDArray[np.float64], T: NDArray[np.float64], metrics: Sequence[str],
                        not_heard: float = 0.0) -> dict[str, NDArray[np.float64]]:
    """:func:`sparse_distances` for several metrics at once (Manhattan and Sørensen share ``Σ min(x0, y0)``)."""
    bad = [m for m in metrics if m not in ("euclidean", "manhattan", "sorensen")]
    if bad or not metrics:
        raise ValidationError(f"metrics must be among euclidean, manhattan, sorensen, got {list(metrics)!r}")
    q0, t0 = np.asarray(Q, dtype=np.float64) - not_heard, np.asarray(T, dtype=np.float64) - not_heard
    if q0.min(initial=0.0) < -1e-12 or t0.min(initial=0.0) < -1e-12:
        raise ValidationError(f"every value must be >= the not-heard value {not_heard}")
    out: dict[str, NDArray[np.float64]] = {}
    if "euclidean" in metrics:
        sq = (q0 ** 2).sum(1)[:, None] + (t0 ** 2).sum(1)[None, :] - 2.0 * (q0 @ t0.T)
        out["euclidean"] = np.sqrt(np.maximum(sq, 0.0))
    if "manhattan" in metrics or "sorensen" in metrics:
        tf = np.asfortranarray(t0)
        m = np.empty((len(q0), len(t0)))
        for i, row in enumerate(q0):
            cols = np.flatnonzero(row)
            m[i] = np.minimum(tf[:, cols], row[cols]).sum(axis=1) if cols.size else 0.0
        sums = q0.sum(1)[:, None] + t0.sum(1)[None, :]
        l1 = np.maximum(sums - 2.0 * m, 0.0)
        del m
        if "sorensen" in metrics:
            den = sums + 2.0 * q0.shape[1] * not_heard
            with np.errstate(invalid="ignore", divide="ignore"):
                out["sorensen"] = np.where(den > 0, l1 / np.where(den > 0, den, 1.0), 0.0)
        if "manhattan" in metrics:
            out["manhattan"] = l1
    return {m: out[m] for m in metrics}


def grid_errors(D: NDArray[np.float64], pos_t: NDArray[np.float64], pos_q: NDArray[np.float64],
                zones_t: NDArray[np.int64], k_grid: Sequence[int], ps_grid: Sequence[float],
                zone_first: Sequence[bool] = (False,)) -> dict[tuple[int, float, bool], NDArray[np.float64]]:
    """Per-query position errors (m) of every (k, p_s, zone_first) from one distance matrix ``D`` ``(n_q, n_t)``.

    ``zone_first``: the zone (e.g. building and floor) is the Shepard-weighted vote of the k nearest rows, and the
    position is interpolated from the k nearest rows *of that zone*. ``p_s`` is skipped for k = 1 (no effect)."""
    kmax = max(k_grid)
    d_all, i_all = sorted_neighbours(D, kmax)
    zone_ids = np.unique(zones_t)
    tops = {}
    if any(zone_first):
        for z in zone_ids:
            cols = np.flatnonzero(zones_t == z)
            dz, iz = sorted_neighbours(D[:, cols], kmax)
            if dz.shape[1] < kmax:  # a zone smaller than kmax: repeat its nearest, as KNNFingerprint does
                pad = kmax - dz.shape[1]
                dz, iz = np.hstack([dz, np.repeat(dz[:, :1], pad, 1)]), np.hstack([iz, np.repeat(iz[:, :1], pad, 1)])
            tops[int(z)] = (dz, cols[iz])
    out: dict[tuple[int, float, bool], NDArray[np.float64]] = {}
    rows = np.arange(len(D))
    for k in k_grid:
        for p_s in (ps_grid if k > 1 else ps_grid[:1]):
            w = shepard_weights(d_all[:, :k], p_s)
            for zf in zone_first:
                if not zf:
                    d, idx = d_all[:, :k], i_all[:, :k]
                else:
                    z = vote(zones_t, i_all[:, :k], w)
                    d = np.empty((len(D), k))
                    idx = np.empty((len(D), k), dtype=np.intp)
                    for zz in np.unique(z):
                        sel = rows[z == zz]
                        d[sel], idx[sel] = tops[int(zz)][0][sel, :k], tops[int(zz)][1][sel, :k]
                wz = shepard_weights(d, p_s)
                pred = np.einsum("qk,qkd->qd", wz, pos_t[idx])
                out[(k, float(p_s), bool(zf))] = np.linalg.norm(pred - pos_q, axis=1)
    return out
