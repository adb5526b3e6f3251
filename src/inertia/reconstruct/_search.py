"""Neighbour search of thesis ch. 5.5.3, step 2: per-feature weights (eq. 5.28), their log-combination with
``γ^RO``, ``γ^RR``, ``γ^RH`` (eq. 5.29), the ``k`` nearest rows and the second weighting over them (eq. 5.30 with
eq. 5.28 on ``k`` instead of ``N``).

A search is any object with ``prepare(db, sensors)`` and ``query(prepared, features, k, gamma)`` returning the
neighbour rows ``(n_q, k)`` (nearest first) and their weights ``(n_q, k)`` (the :class:`NeighbourSearch` protocol):
part 2 of the reconstruction (a search for very large databases) replaces :class:`ExhaustiveSearch` without
touching the kernel or the runtime. :class:`ExhaustiveSearch` takes its distances from a
:class:`~inertia.reconstruct._kernels.DistanceKernel` (default :class:`~inertia.reconstruct._kernels.ThesisKernel`).

Degenerate cases the thesis leaves open, decided here: when every distance of a feature is equal (the sum of eq.
5.28 is 0) its weights are uniform (``1/N``); the farthest row gets ``w = 0`` and ``-log 0 = +inf`` (it is never a
neighbour before every finite row); a feature with ``γ = 0`` is not computed. Ties in ``d`` go to the lower row
index (a stable sort). With ``k = 1``, or when all ``k`` distances are equal, the weights are uniform (eq. 5.28 would
be 0/0; ch. 5.6.1: ``k = 1`` is the nearest neighbour, no interpolation).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from inertia.reconstruct._kernels import DistanceKernel, ThesisKernel
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.features import Features

__all__ = ["ExhaustiveSearch", "NeighbourSearch", "combine", "feature_weights", "top_k", "weights_over_k"]


def feature_weights(d: NDArray[np.float64]) -> NDArray[np.float64]:
    """Eq. 5.28 along the last axis: ``w_n = (max d - d_n) / Σ_l (max d - d_l)``; uniform where that sum is 0."""
    mx = d.max(axis=-1, keepdims=True)
    num = mx - d
    den = num.sum(axis=-1, keepdims=True)
    flat = den <= 0
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.where(flat, 1.0 / d.shape[-1], num / np.where(flat, 1.0, den))
    return w


def combine(distances: Mapping[str, NDArray[np.float64]], gamma: Mapping[str, float]) -> NDArray[np.float64]:
    """Eq. 5.29: ``d_n = -Σ_X γ^X log w_n^X`` over the features with ``γ^X > 0``, ``(n_q, N)``.

    Computed as ``Σ_X γ^X (log S^X - log(max d^X - d_n^X))`` (``S^X`` the sum of eq. 5.28), overwriting the
    distance arrays; when all ``γ`` are equal the logs of the features are summed as one log of their product
    (a third of the work). Equal to :func:`feature_weights`-then-log up to rounding."""
    terms = []
    for name, dist in distances.items():
        g = float(gamma.get(name, 0.0))
        if g <= 0.0:
            continue
        n = dist.shape[-1]
        mx = dist.max(axis=-1, keepdims=True)
        t = np.subtract(mx, dist, out=dist)
        s = t.sum(axis=-1, keepdims=True)
        flat = (s <= 0)[:, 0]
        if flat.any():  # all distances equal: uniform weights 1/N
            t[flat] = 1.0
            s[flat] = n
        terms.append((g, t, np.log(s)))
    if not terms:
        raise ValueError("no feature with a positive gamma")  # the runtime refuses this before, by name
    with np.errstate(divide="ignore"):
        if len({g for g, _, _ in terms}) == 1:
            g = terms[0][0]
            prod = terms[0][1]
            for _, t, _ in terms[1:]:
                prod *= t
            d = np.log(prod, out=prod)
            d *= -g
            d += g * sum(ls for _, _, ls in terms)
            return d
        d = np.zeros_like(terms[0][1])
        for g, t, ls in terms:
            lt = np.log(t, out=t)
            lt -= ls
            lt *= -g
            d += lt
        return d


def top_k(d: NDArray[np.float64], k: int) -> NDArray[np.int64]:
    """The ``k`` smallest of each row of ``d`` ``(n_q, N)``, nearest first, ties to the lower index: exactly
    ``np.argsort(d, kind="stable")[:, :k]``, in ``O(N)`` per row."""
    n = d.shape[1]
    if k >= n:
        return np.argsort(d, axis=1, kind="stable")[:, :k]
    part = np.argpartition(d, k - 1, axis=1)[:, :k]
    thr = np.take_along_axis(d, part, axis=1).max(axis=1)
    out = np.empty((d.shape[0], k), dtype=np.int64)
    for i in range(d.shape[0]):
        cand = np.flatnonzero(d[i] <= thr[i])  # every row at or below the k-th value (ties included), index order
        order = np.argsort(d[i, cand], kind="stable")[:k]
        out[i] = cand[order]
    return out


def weights_over_k(d_k: NDArray[np.float64]) -> NDArray[np.float64]:
    """Eq. 5.30 then eq. 5.28 over the ``k`` neighbours' distances ``d'`` ``(n_q, k)``; an infinite ``d'`` (a row
    with zero weight in some feature) gets weight 0, and the finite ones are weighted among themselves."""
    fin = np.isfinite(d_k)
    d = np.where(fin, d_k, np.nan)
    mx = np.nanmax(np.where(fin.any(axis=1, keepdims=True), d, 0.0), axis=1, keepdims=True)
    num = np.where(fin, mx - np.where(fin, d_k, 0.0), 0.0)
    den = num.sum(axis=1, keepdims=True)
    flat = den <= 0
    n_fin = np.maximum(fin.sum(axis=1, keepdims=True), 1)
    uniform = np.where(fin, 1.0 / n_fin, 0.0)
    if not fin.any(axis=1).all():
        uniform = np.where(fin.any(axis=1, keepdims=True), uniform, 1.0 / d_k.shape[1])
    return np.where(flat, uniform, num / np.where(flat, 1.0, den))


class NeighbourSearch(Protocol):
    """What the runtime needs of a search."""

    def prepare(self, db: ShapeDatabase, sensors: Sequence[str]) -> Any: ...

    def query(self, prepared: Any, features: Features, k: int,
              gamma: Mapping[str, float]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Rows ``(n_q, k)`` nearest first and their interpolation weights ``(n_q, k)`` (rows sum to 1)."""
        ...


@dataclass
class _Prepared:
    kernel_state: Any
    n_rows: int


class ExhaustiveSearch:
    """Eqs. 5.28-5.30 over all ``N`` rows, distances from ``kernel``."""

    def __init__(self, kernel: DistanceKernel | None = None) -> None:
        self.kernel = kernel if kernel is not None else ThesisKernel()

    def prepare(self, db: ShapeDatabase, sensors: Sequence[str]) -> _Prepared:
        return _Prepared(self.kernel.prepare(db, sensors), db.n_rows)

    def query(self, prepared: _Prepared, features: Features, k: int,
              gamma: Mapping[str, float]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        which = [f for f in ("ro", "rr", "rh") if float(gamma.get(f, 0.0)) > 0.0]
        dist = self.kernel.distances(prepared.kernel_state, features, which)
        d = combine(dist, gamma)
        idx = top_k(d, min(k, prepared.n_rows))
        return idx, weights_over_k(np.take_along_axis(d, idx, axis=1))
